"""Flight-state checks (reentry_gms.advisory.input_checks) without ROS: plausibility of the SI
fields and the stamp/sequence gate."""

from __future__ import annotations

import math

import pytest

from reentry_gms.advisory.input_checks import StampGate, input_problem
from reentry_gms.io.trajectory_file import load_trajectory
from reentry_gms.paths import default_trajectory


@pytest.fixture(scope="module")
def good():
    return dict(load_trajectory(default_trajectory()).at(300.0))


def test_a_real_state_passes(good):
    assert input_problem(good) == ("", "")


@pytest.mark.parametrize(
    "field,value,key,words",
    [
        ("speed", math.nan, "invalid_nonfinite", "speed is nan"),
        ("density", math.inf, "invalid_nonfinite", "density is inf"),
        ("t", -math.inf, "invalid_nonfinite", "t is -inf"),
        ("speed", 0.0, "invalid_absurd", "speed 0.0 m/s"),
        ("speed", 7.4e3 * 3.28084, "invalid_absurd", "speed"),  # ft/s
        ("density", -1e-6, "invalid_absurd", "density"),
        ("mach", -1.0, "invalid_absurd", "mach"),
        ("altitude", 80_000.0 * 3.28084, "invalid_absurd", "altitude"),  # ft
        ("altitude", -5e6, "invalid_absurd", "altitude"),
        ("alpha", 40.0, "invalid_absurd", "|alpha|"),  # degrees
        ("flight_path_angle", -2.0, "invalid_absurd", "|flight_path_angle|"),
        ("bank", 4.0, "invalid_absurd", "|bank|"),
    ],
)
def test_each_problem_is_named(good, field, value, key, words):
    state = {**good, field: value}
    got_key, reason = input_problem(state)
    assert got_key == key and words in reason


def test_gate_drops_duplicates_and_older_stamps_and_counts_gaps():
    g = StampGate()
    v = g.check(10.0, 0)
    assert v.accept and v.epoch and not v.gap
    v = g.check(10.0, 1)
    assert not v.accept and v.key == "dropped_duplicate"
    v = g.check(9.0, 2)
    assert not v.accept and v.key == "dropped_out_of_order"
    assert g.last_stamp == 10.0  # a dropped state does not become the latest
    v = g.check(10.2, 3)
    assert v.accept and not v.gap  # 1 and 2 were received (dropped here), not missing
    v = g.check(10.4, 7)
    assert v.accept and v.gap and v.missing == 3 and "3 missing" in v.reason
    v = g.check(10.6, 8)
    assert v.accept and not v.gap and v.missing == 0


def test_gate_sequence_zero_is_a_new_epoch_accepting_any_stamp():
    g = StampGate()
    g.check(500.0, 0)
    g.check(500.2, 1)
    v = g.check(100.0, 0)  # seek back / loop
    assert v.accept and v.epoch and not v.gap
    assert g.check(100.2, 1).accept
    v = g.check(100.4, 1)  # a backwards sequence (not 0) is a gap with nothing missing
    assert v.accept and v.gap and v.missing == 0


def _play(gate, states):
    """Feed (stamp, sequence) pairs (no clock); the verdicts."""
    return [gate.check(s, q) for s, q in states]


def test_far_future_stamp_ahead_of_the_clock_is_rejected_and_not_the_latest():
    """Issue 16 case 1 with /clock known: the bad state alone is lost."""
    from reentry_gms.advisory.input_checks import CLOCK_TOLERANCE_S

    g = StampGate()
    states = [(100.0 + 0.2 * k, k) for k in range(20)]
    states[5] = (1e6, 5)  # far future
    states[9] = (states[9][0] + CLOCK_TOLERANCE_S + 1.0, 9)  # just beyond the tolerance
    verdicts = [g.check(s, q, clock=100.0 + 0.2 * q) for s, q in states]  # the player's /clock
    refused = [q for (s, q), v in zip(states, verdicts, strict=True) if not v.accept]
    assert refused == [5, 9]
    assert {verdicts[5].key, verdicts[9].key} == {"rejected_future_stamp"}
    assert not any(v.gap for v in verdicts)  # the rejected ones were received, not missing
    assert g.last_stamp == states[-1][0]


def test_stamp_outside_the_plan_is_rejected():
    from reentry_gms.advisory.input_checks import PLAN_MARGIN_S

    g = StampGate()
    g.set_plan_span(0.0, 1964.0)
    assert g.check(100.0, 0).accept
    for bad in (-PLAN_MARGIN_S - 1.0, 1964.0 + PLAN_MARGIN_S + 1.0, 1e12, float("nan")):
        v = g.check(bad, 1)
        assert not v.accept and v.key == "rejected_outside_plan", bad
    v = g.check(5e6, 0)  # a new epoch is judged too
    assert not v.accept and v.key == "rejected_outside_plan"
    assert g.check(100.2, 1).accept and g.last_stamp == 100.2


def test_without_clock_or_plan_a_future_stamp_costs_at_most_resync_states():
    """Issue 16 case 1 when nothing bounds the stamp: the gate resynchronises after
    RESYNC_STATES consecutive states that agree with each other and not with the latest."""
    from reentry_gms.advisory.input_checks import RESYNC_STATES

    g = StampGate()
    sent = [(100.0 + 0.2 * k, k) for k in range(30)]
    sent[10] = (1e9, 10)
    verdicts = _play(g, sent)
    lost = [q for (s, q), v in zip(sent, verdicts, strict=True) if not v.accept]
    assert lost == list(range(11, 11 + RESYNC_STATES - 1)), lost
    assert verdicts[10 + RESYNC_STATES].resync
    assert all(v.accept for v in verdicts[11 + RESYNC_STATES :])
    assert g.last_stamp == sent[-1][0]
    # sent 30, accepted 30 - (RESYNC_STATES - 1): the outlier itself was accepted (nothing
    # bounded it), the states after it cost RESYNC_STATES - 1
    assert sum(v.accept for v in verdicts) == 30 - (RESYNC_STATES - 1)


def test_a_replayed_old_burst_does_not_resync_unless_it_agrees():
    """Old states that do not form a consecutive run (a replay attack of scattered states) keep
    being dropped."""
    g = StampGate()
    for k in range(10):
        assert g.check(200.0 + k, k).accept
    olds = [(50.0, 3), (20.0, 7), (60.0, 2), (61.0, 9), (30.0, 1)]
    assert not any(v.accept for v in _play(g, olds))
    assert g.last_stamp == 209.0


def test_sequence_wrap_counts_the_states_between_and_a_huge_jump_counts_none():
    """Issue 16 case 11: a sequence jump of ~2^32 is not added to states_missing."""
    g = StampGate()
    g.check(1.0, 0)
    g.check(1.1, 2**32 - 2)  # a jump of 2^32 - 3 forward: not plausible as lost states
    v = g.check(1.2, 2**32 - 1)
    assert v.accept and not v.gap
    v = g.check(1.3, 1)  # wraps: 0 missing in between
    assert v.accept and v.gap and v.missing == 1
    g2 = StampGate()
    g2.check(1.0, 0)
    g2.check(1.1, 1)
    v = g2.check(1.2, 4_000_000_000)
    assert v.accept and v.gap and v.missing == 0 and "jump" in v.reason


def _mode(**edit):
    m = {
        "name": "phugoid",
        "kind": 0,
        "level": 1,
        "roots_real": [-0.01],
        "roots_imag": [0.05],
        "zeta": 0.2,
        "omega_n": 0.05,
        "zeta_omega_n": 0.01,
        "time_constant": 0.0,
        "time_to_double": 0.0,
    }
    m.update(edit)
    return m


@pytest.mark.parametrize(
    "t,xi,modes,words",
    [
        (math.nan, 1.0, [_mode()], "mission_time"),
        (1.0, math.inf, [_mode()], "xi"),
        (1.0, 1.0, [_mode(level=5)], "level 5"),
        (1.0, 1.0, [_mode(level=-1)], "level -1"),
        (1.0, 1.0, [_mode(kind=3)], "kind 3"),
        (1.0, 1.0, [_mode(name="x")], "'x'"),
        (1.0, 1.0, [_mode(), _mode()], "repeated"),
        (1.0, 1.0, [_mode(omega_n=math.nan)], "omega_n"),
        (1.0, 1.0, [_mode(roots_imag=[])], "root parts"),
        (1.0, 1.0, [_mode(roots_real=[1.0] * 5, roots_imag=[0.0] * 5)], "root parts"),
        (1.0, 1.0, [_mode(roots_real=[math.inf])], "not finite"),
        (1.0, 1.0, [_mode()] * 6, "at most 5"),
    ],
)
def test_malformed_modes_are_named(t, xi, modes, words):
    from reentry_gms.advisory.input_checks import modes_problem

    assert words in modes_problem(t, xi, modes)


def test_good_modes_pass():
    from reentry_gms.advisory.input_checks import modes_problem

    names = ("short_period", "phugoid", "roll", "spiral", "dutch_roll")
    assert modes_problem(1.0, 2.0, [_mode(name=n) for n in names]) == ""
    assert modes_problem(1.0, 2.0, []) == ""


@pytest.mark.parametrize("ref,key", [(math.inf, "invalid_nonfinite"), (1e9, "invalid_absurd")])
def test_reference_length_is_checked(good, ref, key):
    assert input_problem({**good, "reference_length": ref})[0] == key
    assert input_problem({**good, "reference_length": 0.0}) == ("", "")
    assert input_problem({**good, "reference_length": 71.1}) == ("", "")
