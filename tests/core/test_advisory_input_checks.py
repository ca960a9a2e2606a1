"""Flight-state checks (reentry_gms.advisory.input_checks) without ROS: plausibility of the SI
fields and the stamp/sequence gate."""

from __future__ import annotations

import math

import numpy as np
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
    """With /clock known, a far-future stamp: the bad state alone is lost."""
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
    """A far-future stamp when nothing bounds it: the gate resynchronises after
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
    """A sequence jump of ~2^32 is not added to states_missing."""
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


def test_clock_gate_refuses_negative_malformed_and_out_of_plan_counts_backwards():
    """A /clock as sec/nanosec (builtin_interfaces/Time): sec < 0 is what killed rclpy's time
    source; the gate refuses it before any conversion."""
    from reentry_gms.advisory.input_checks import PLAN_MARGIN_S, ClockGate

    g = ClockGate()
    assert g.check(-1, 0).key == "rejected_clock_negative"
    assert g.check(-5000, 999_999_999).key == "rejected_clock_negative"
    assert g.check(3, 1_000_000_000).key == "rejected_clock_malformed"
    assert g.latest is None  # nothing refused becomes the clock
    v = g.check(1_000_000, 0)  # no plan yet: nothing bounds it
    assert v.accept and v.t == 1e6
    g.set_plan_span(0.0, 1964.0)
    for sec in (int(1964 + PLAN_MARGIN_S) + 1, 1_000_000, 2**31 - 1):
        v = g.check(sec, 0)
        assert not v.accept and v.key == "rejected_clock_outside_plan", sec
    v = g.check(300, 500_000_000)
    assert v.accept and v.t == 300.5 and v.key == "clock_backwards"  # after 1e6: a seek back
    v = g.check(300, 700_000_000)
    assert v.accept and v.key == "" and abs(g.latest - 300.7) < 1e-12
    assert g.check(200, 0).key == "clock_backwards" and g.latest == 200.0


def test_negative_stamp_is_rejected_without_a_plan():
    g = StampGate()
    v = g.check(-5000.0, 0)
    assert not v.accept and v.key == "rejected_negative_stamp"
    assert g.check(0.0, 1).accept


def test_hq_problem_names_levels_and_regions():
    from reentry_gms.advisory.input_checks import hq_problem

    levels = [{"name": "phugoid", "level": 1}, {"name": "dutch_roll", "level": 4}]
    region = {"mode": "overall", "level": 3, "start_time": 10.0, "end_time": 20.0}
    assert hq_problem(5.0, 4, levels, [region]) == ""
    cases = [
        ((5.0, 4, [{"name": "bogus", "level": 1}], []), "unknown"),
        ((5.0, 4, levels + [{"name": "phugoid", "level": 1}], []), "repeated"),
        ((5.0, 4, [{"name": "roll", "level": 5}], []), "outside 0..4"),
        ((5.0, -3, levels, []), "overall level"),
        ((float("nan"), 4, levels, []), "mission_time"),
        ((5.0, 4, levels, [{**region, "mode": "bogus"}]), "unknown mode"),
        ((5.0, 4, levels, [{**region, "level": 9}]), "outside 0..4"),
        ((5.0, 4, levels, [{**region, "start_time": float("nan")}]), "start"),
        ((5.0, 4, levels, [{**region, "start_time": 30.0}]), "start"),
    ]
    for args, words in cases:
        assert words in hq_problem(*args), args


def test_advisory_problem_lengths_and_finite_values():
    from reentry_gms.advisory.input_checks import advisory_problem

    n = 91
    w = {
        "window_time": np.arange(n) - 30.0,
        "window_p": np.full(n, 0.8),
        "window_valid": [True] * n,
    }
    assert advisory_problem(1.0, 2.0, True, 0.8, w) == ""
    assert "unequal" in advisory_problem(1.0, 2.0, True, 0.8, {**w, "window_valid": [True] * 5})
    band = {
        "window_p_low": np.zeros(n),
        "window_p_high": np.zeros(n),
        "window_band_valid": [True] * n,
    }
    assert advisory_problem(1.0, 2.0, True, 0.8, {**w, **band}) == ""
    low = np.zeros(n)
    low[3] = np.nan
    assert "window_p_low" in advisory_problem(
        1.0, 2.0, True, 0.8, {**w, **band, "window_p_low": low}
    )
    flags = [True] * n
    flags[3] = False  # a NaN where the band is not valid is not used
    ok = {**w, **band, "window_p_low": low, "window_band_valid": flags}
    assert advisory_problem(1.0, 2.0, True, 0.8, ok) == ""
    assert "valid P" in advisory_problem(1.0, 2.0, True, float("inf"), w)
    assert advisory_problem(1.0, 2.0, False, float("inf"), w) == ""
    assert "xi" in advisory_problem(1.0, float("nan"), True, 0.8, w)
    late = np.arange(n) - 30.0
    late[-1] = np.inf
    assert "window time" in advisory_problem(1.0, 2.0, True, 0.8, {**w, "window_time": late})
    p = np.full(n, 0.8)
    p[0] = np.nan
    assert "valid window_p" in advisory_problem(1.0, 2.0, True, 0.8, {**w, "window_p": p})


def test_clock_tolerance_follows_the_clock_cadence():
    """A stamp 9.5 s ahead of /clock passed the fixed 10 s; with the player's /clock every 0.2 s
    (5x, one per state) the tolerance is 1 s, at 1 s steps (100x) 2 s; a seek resets it."""
    from reentry_gms.advisory.input_checks import (
        CLOCK_TOLERANCE_S,
        MIN_CLOCK_TOLERANCE_S,
        ClockGate,
    )

    c = ClockGate()
    assert c.tolerance == CLOCK_TOLERANCE_S
    for k in range(20):
        c.check(300 + k // 5, (k % 5) * 200_000_000)  # every 0.2 s
    assert c.tolerance == MIN_CLOCK_TOLERANCE_S
    g = StampGate()
    for k in range(10):
        assert g.check(300.0 + 0.2 * k, k, 300.0 + 0.2 * k, c.tolerance).accept
    v = g.check(301.8 + 9.5, 10, 301.8, c.tolerance)
    assert not v.accept and v.key == "rejected_future_stamp"
    assert g.check(302.0, 10, 302.0, c.tolerance).accept  # the next real state: not lost
    for t in range(310, 320):
        c.check(t, 0)
    assert c.tolerance == 2.0
    c.check(100, 0)  # seek back
    assert c.tolerance == CLOCK_TOLERANCE_S


def test_header_stamp_must_be_the_mission_time():
    """The gate judges a message's header stamp, the analysis its mission_time: a state whose
    two disagree (or whose mission time no trajectory file could hold) is answered invalid."""
    from reentry_gms.advisory.input_checks import modes_problem, stamp_problem

    traj = load_trajectory(default_trajectory())
    good = {k: float(v[500]) for k, v in traj.data.items()}
    t = good["t"]
    assert input_problem({**good, "stamp": t + 4e-10}) == ("", "")  # conversions.stamp: 1 ns
    key, reason = input_problem({**good, "stamp": t - 1.0})
    assert key == "invalid_absurd" and "header stamp" in reason
    assert "outside [0, 10000]" in stamp_problem(-5.0, -5.0)
    assert "outside [0, 10000]" in stamp_problem(2e4, 2e4)
    assert modes_problem(5000.0, 1.0, [], stamp=101.3).startswith("header stamp")
    assert modes_problem(101.3, 1.0, [], stamp=101.3) == ""


def test_per_mode_look_ahead_probabilities_are_checked():
    from reentry_gms.advisory.input_checks import mode_peaks_problem

    ok = [True, True, False, True, True]
    assert mode_peaks_problem([0.2, 1.0, 0.0, 0.0, 0.5], [810.0] * 5, ok) == ""
    assert "4/5/5 elements, not 5" in mode_peaks_problem([0.2] * 4, [1.0] * 5, ok)
    assert mode_peaks_problem([0.2, 1.5, 0.0, 0.0, 0.5], [1.0] * 5, ok).startswith("phugoid:")
    assert mode_peaks_problem([0.2, 0.2, 7.0, 0.0, 0.5], [1.0] * 5, ok) == ""  # roll: not valid
    assert "dutch_roll" in mode_peaks_problem([0.2] * 5, [1.0] * 4 + [float("nan")], ok)
