"""The node suite as real processes over DDS: no loss, live P equal to the batch analysis, HQ
regions equal to the batch intervals, the cockpit window built as documented."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tests.ros import suite
from tests.ros.harness import RosTestContext, new_domain_id

WINDOW = (200.0, 300.0)  # [s] of the Orbiter 049 path; at 5 Hz and 100x: 501 states, ~5 s
RATE = 5.0  # [Hz] config/advisory.yaml
N = int(round((WINDOW[1] - WINDOW[0]) * RATE)) + 1


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    """One flight of a window of the embedded entry at the params file's default rate and
    real-time factor: player (paused until both nodes analysed the plan), analyzer, monitor
    (debounce 0, summary file); the test process collects every stream. The monitor is stopped
    at the end so that its summary is written."""
    from std_srvs.srv import Trigger

    domain_id = new_domain_id()
    ros = RosTestContext(domain_id)
    summary = tmp_path_factory.mktemp("hq") / "hq.json"
    c = suite.collect(ros)
    analyzer = suite.node("gms_analyzer", domain_id)
    monitor = suite.node("hq_monitor", domain_id, "debounce_s:=0.0", f"summary_file:={summary}")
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
        ok = ros.spin_until(lambda: len(c.hq) >= N and len(c.states) >= N, 60)
        suite.spin_for(ros, 0.5)  # anything extra would arrive now
        assert ok, "\n".join(p.output[-2000:] for p in procs)
        assert monitor.stop() == 0
        yield c, json.loads(summary.read_text())
    finally:
        for p in procs:
            p.stop()
        ros.close()


def test_every_state_answered_once_and_p_equals_batch(flown):
    c, _ = flown
    n = N

    seqs = [m.sequence for m in c.states]
    assert seqs == list(range(n))
    for stream in (c.stability, c.modes, c.hq):
        assert [m.sequence for m in stream] == seqs  # exactly one each, in order, no loss

    # Live P == batch analysis of the same samples (core contract: analyze == evaluate).
    batch = suite.model().analyze(suite.states_trajectory(c.states))
    live_p = np.array([m.p for m in c.stability])
    live_valid = np.array([m.valid for m in c.stability])
    assert np.array_equal(live_valid, batch.valid)
    assert np.all(np.abs(live_p[batch.valid] - batch.p[batch.valid]) <= 1e-9)
    assert batch.valid.sum() > 0.9 * n
    for m in c.stability:
        assert all(math.isfinite(x) for x in [m.p, *m.window_p, m.window_min_p])
        # no dispersion_summary: no band (flag false, arrays empty, numbers 0)
        assert not m.has_dispersion and m.dispersion_draws == 0 and m.level3_probability_ahead == 0
        n = len(m.window_time)
        assert list(m.window_p_low) == list(m.window_p_high) == [0.0] * n
        assert list(m.window_level3_probability) == [0.0] * n
        assert not any(m.window_band_valid) and len(m.window_band_valid) == n
    for m in [*c.stability, *c.hq]:  # per mode: the fixed five elements, 0 and not valid
        assert list(m.level3_probability_ahead_mode) == [0.0] * 5
        assert list(m.level3_probability_ahead_mode_time) == [0.0] * 5
        assert list(m.level3_probability_ahead_mode_valid) == [False] * 5
    assert not any(h.has_dispersion or h.level3_probability_ahead for h in c.hq)

    # Modes: the same roots as the batch (conjugates listed once).
    for m, r in zip(c.modes[::50], batch.results[::50], strict=True):
        got = {x.name: x for x in m.modes}
        assert set(got) == set(r.modes)
        for name, mode in r.modes.items():
            want = sorted((z.real, z.imag) for z in (complex(q) for q in mode.roots) if z.imag >= 0)
            have = sorted(zip(got[name].roots_real, got[name].roots_imag, strict=True))
            assert np.allclose(have, want, rtol=0, atol=1e-12)
            assert got[name].level == mode.level

    # HQ flags per sample (debounce 0) == batch per-sample levels; regions == batch intervals.
    for hq, r in zip(c.hq, batch.results, strict=True):
        assert hq.overall_level == r.overall_level
        assert hq.level3_or_worse == (r.overall_level >= 3)
        for ml in hq.modes:
            lv = r.modes[ml.name].level if ml.name in r.modes else 0
            assert ml.level == lv and ml.level3_or_worse == (lv >= 3)
    # 200-300 s: qbar 0.5-40 Pa, below 10 psf: reaction control, no Level, the reason stated;
    # a root diverges (sixdof: the split dutch roll; consistent: the spiral), so the verdict
    # (from the roots) is unstable, naming the fastest-diverging mode as the core does
    for modes, hq, r in zip(c.modes, c.hq, batch.results, strict=True):
        assert not modes.hq_assessed and modes.hq_reason == r.hq_reason
        assert modes.hq_reason.startswith("not assessed: reaction-control regime")
        assert modes.dynamic_pressure == pytest.approx(r.dynamic_pressure, rel=1e-12)
        assert not hq.assessed and hq.not_assessed_reason == r.hq_reason
        assert hq.overall_level == 0 and all(ml.level == 0 for ml in hq.modes)
        assert all(ml.reason == r.hq_reason for ml in hq.modes)
        assert hq.unstable and r.verdict.unstable and hq.verdict == r.verdict.text
        assert hq.unstable_mode == r.verdict.fastest.mode
        assert hq.unstable_time_to_double == pytest.approx(r.verdict.fastest.time_to_double)
    intervals = batch.level3_or_worse_intervals()
    for mode, spans in intervals.items():
        for start, _end in spans:
            first = next(h for h in c.hq if h.mission_time == start)
            if mode == "overall":
                assert first.region_start_time == start
            else:
                ml = next(x for x in first.modes if x.name == mode)
                assert ml.in_region and ml.region_start_time == start


def test_monitor_summary_regions_equal_batch_intervals(flown):
    """The regions the monitor reports at exit (debounce 0) are the batch analysis' intervals."""
    c, doc = flown
    batch = suite.model().analyze(suite.states_trajectory(c.states))
    want = batch.level3_or_worse_intervals()
    got = {
        m: [(r["start"], r["end"]) for r in spans]
        for m, spans in doc["level3_or_worse_regions"].items()
    }
    assert got == want
    assert doc["handled"] == N


def test_window_bars_history_now_and_plan(flown):
    """Bars every 1 s from -30 to +60 s; past bars are the node's own live P, the future is the
    plan's batch P interpolated linearly, bar 0 is P now."""
    from reentry_advisory.nodes.gms_analyzer import SeriesP
    from reentry_advisory.ros import conversions
    from reentry_msgs.msg import StabilityAdvisory as SA

    from reentry_gms.io.trajectory_file import load_trajectory
    from reentry_gms.paths import default_trajectory

    c, _ = flown
    plan = load_trajectory(default_trajectory())
    plan_p = SeriesP.from_analysis(
        suite.model().analyze(conversions.plan_trajectory(conversions.plan_msg(plan)))
    )
    live = {round(m.mission_time, 6): m for m in c.stability}
    rel = np.arange(-30.0, 61.0)
    for m in c.stability[::40]:
        assert np.array_equal(np.asarray(m.window_time), rel)
        now = m.mission_time
        src = np.asarray(m.window_source)
        assert src[30] == SA.SOURCE_NOW and m.window_p[30] == m.p
        fut_p, fut_valid = plan_p.at(now + rel[31:])
        assert np.all(src[31:] == SA.SOURCE_PLAN)
        assert np.array_equal(np.asarray(m.window_valid[31:]), fut_valid)
        assert np.allclose(np.asarray(m.window_p[31:]), fut_p, rtol=0, atol=1e-9)
        for i in range(30):
            t = round(now + rel[i], 6)
            if t >= WINDOW[0]:  # flown in this run: our own sample
                assert src[i] == SA.SOURCE_HISTORY
                assert m.window_p[i] == live[t].p
            else:  # before the run started: rebuilt from the plan
                assert src[i] == SA.SOURCE_PLAN
        valid = np.asarray(m.window_valid)
        wp = np.asarray(m.window_p)
        assert m.window_min_p == wp[valid].min()
        assert m.window_min_time == rel[valid][np.argmin(wp[valid])]
