"""The stability verdict from the roots, through the real node processes: where the advisory
model's short-period root diverges while P stays near +0.8 (after 1828 s of the embedded entry),
the HQ message says "unstable" with the mode and its time to double, and the Rerun review built
from those messages says so in its readout and its advisory log."""

from __future__ import annotations

import numpy as np
import pytest

from tests.ros import suite
from tests.ros.harness import RosTestContext, new_domain_id

WINDOW = (1825.0, 1875.0)  # [s] contains the short-period divergence (from 1828 s)
RATE = 5.0  # [Hz] config/advisory.yaml
N = int(round((WINDOW[1] - WINDOW[0]) * RATE)) + 1


@pytest.fixture(scope="module")
def flown():
    from std_srvs.srv import Trigger

    domain_id = new_domain_id()
    ros = RosTestContext(domain_id)
    c = suite.collect(ros)
    analyzer = suite.node("gms_analyzer", domain_id)
    monitor = suite.node("hq_monitor", domain_id, "debounce_s:=0.0")
    player = suite.node(
        "trajectory_player",
        domain_id,
        "trajectory_file:=orbiter049_min_heat",  # by name: the window's physics are this path's
        f"start_time:={WINDOW[0]}",
        f"end_time:={WINDOW[1]}",
        "start_paused:=true",
    )
    procs = [player, analyzer, monitor]
    try:
        suite.wait_plan_analysed(analyzer, monitor)
        assert suite.call(ros, Trigger, "/trajectory_player/resume").success
        ok = ros.spin_until(lambda: len(c.hq) >= N and len(c.modes) >= N, 60)
        assert ok, "\n".join(p.output[-2000:] for p in procs)
        yield c
    finally:
        for p in procs:
            p.stop()
        ros.close()


def test_divergent_short_period_is_unstable_in_the_hq_message(flown):
    c = flown
    batch = suite.model().analyze(suite.states_trajectory(c.states))
    hq_by_seq = {h.sequence: h for h in c.hq}
    p_by_seq = {m.sequence: m.p for m in c.stability}
    divergent = fastest_sp = 0
    for state, r in zip(c.states, batch.results, strict=True):
        hq = hq_by_seq[state.sequence]
        sp_growth = max(z.real for z in r.modes["short_period"].roots)
        assert hq.assessed and hq.not_assessed_reason == ""  # qbar ~ 9 kPa: aerodynamic flight
        assert hq.unstable == r.verdict.unstable and hq.verdict == r.verdict.text
        fastest = r.verdict.fastest  # the HQ message names the fastest-diverging mode
        if fastest is not None:
            assert hq.unstable_mode == fastest.mode
            assert hq.unstable_time_to_double == pytest.approx(fastest.time_to_double, rel=1e-9)
        if sp_growth > 0:
            divergent += 1
            assert p_by_seq[state.sequence] > 0.75  # P says nothing of it
            t2 = np.log(2) / sp_growth
            assert "short period" in hq.verdict and f"{t2:.3g} s" in hq.verdict
            sp = next(ml for ml in hq.modes if ml.name == "short_period")
            assert sp.level == 4  # worse than Level 3: a pitch divergence
            fastest_sp += hq.unstable_mode == "short_period"
        else:
            assert "short period" not in hq.verdict
    assert divergent >= 5 * 27  # > 27 s of it at 5 Hz
    assert fastest_sp >= 5 * 20  # and mostly the fastest divergence (T2 7-64 s)


def test_review_readout_and_log_say_unstable(flown, tmp_path):
    from reentry_advisory.recorders.rerun_recorder import advisory_step, hq_step

    from reentry_gms.advisory.bar_graph import bar_graph
    from reentry_gms.review.readout import readout_text, window_arrays
    from reentry_gms.review.recording import ReviewRecording

    c = flown
    review = ReviewRecording(tmp_path / "review.rrd")
    texts: list[tuple[float, str]] = []
    review.text = lambda t, message, level="INFO": texts.append((t, message))  # the log's lines
    hq_by_seq = {h.sequence: h for h in c.hq}
    readouts = {}
    for adv in c.stability:
        review.log_hq(hq_step(hq_by_seq[adv.sequence]))
        step = advisory_step(adv)
        wt, wp, wv = window_arrays(step)
        i_min = bar_graph(wt, wp, wv, review.p_ref).i_min
        text = readout_text(step, review._hq, "", review.p_ref, i_min)
        readouts[round(adv.mission_time, 3)] = text
    review.close()
    at = readouts[1850.0]
    assert "**UNSTABLE: " in at and "short period" in at
    assert "not the verdict" in at  # P is stated as the second-order parameter
    sp_lines = [m for t, m in texts if "short period" in m and m.startswith("unstable")]
    first = min(h.mission_time for h in c.hq if h.unstable_mode == "short_period")
    assert sp_lines and min(t for t, m in texts if m in sp_lines) == pytest.approx(first)
