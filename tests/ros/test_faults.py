"""Faults: bad flight states, killed and restarted nodes, bad files; player services."""

from __future__ import annotations

import math
import re
import time

import numpy as np
import pytest

from tests.ros import suite


def _wait_counter(ros, c, name, key, value, timeout=15.0):
    return ros.spin_until(lambda: suite.counters(c, name).get(key) == str(value), timeout)


def test_bad_flight_states_are_counted_and_never_published_as_nan(ros, domain_id):
    """NaN/inf/absurd states: answered invalid with P = 0 (no NaN anywhere); duplicate and
    out-of-order stamps: dropped; all counted on /diagnostics; the analyzer keeps running."""
    from reentry_advisory.ros import conversions, qos
    from reentry_msgs.msg import FlightState

    from reentry_gms.io.trajectory_file import load_trajectory
    from reentry_gms.paths import default_trajectory

    c = suite.collect(ros)
    analyzer = suite.node("gms_analyzer", domain_id, "use_sim_time:=false")
    try:
        pub = ros.node.create_publisher(FlightState, "/reentry/flight_state", qos.STREAM)
        n = ros.node
        suite.wait_readers(ros, pub, "gms_analyzer")
        assert ros.spin_until(
            lambda: all(n.count_publishers(t) for t in ("/reentry/stability", "/reentry/modes")),
            30,
        ), analyzer.output
        traj = load_trajectory(default_trajectory())

        def state(t, seq, **bad):
            m = conversions.flight_state_msg(traj.at(t), traj.reference_length, seq)
            for k, v in bad.items():
                setattr(m, k, v)
            return m

        sent = [
            state(100.0, 0),
            state(100.2, 1, speed=math.nan),
            state(100.4, 2, density=math.inf),
            state(100.6, 3, alpha=10.0),  # rad: degrees written as radians
            state(100.6, 4),  # duplicate stamp
            state(100.0, 5),  # older stamp
            state(100.8, 6, altitude=-5e6),
            state(101.0, 7),
        ]
        for m in sent:
            pub.publish(m)
        assert ros.spin_until(lambda: len(c.stability) >= 6 and len(c.modes) >= 6, 20), (
            [m.sequence for m in c.stability],
            analyzer.output,
        )
        suite.spin_for(ros, 1.5)
        assert [m.sequence for m in c.stability] == [0, 1, 2, 3, 6, 7]
        assert [m.sequence for m in c.modes] == [0, 1, 2, 3, 6, 7]
        assert [m.valid for m in c.stability] == [True, False, False, False, False, True]
        for m in c.stability:
            floats = [m.p, m.mission_time, m.xi, m.window_min_p, m.window_min_time, *m.window_p]
            assert all(math.isfinite(x) for x in floats)
            if not m.valid:
                assert m.p == 0.0 and m.invalid_reason and m.window_valid[30] is False
        for m in c.modes:
            for mode in m.modes:
                assert all(math.isfinite(x) for x in (*mode.roots_real, *mode.roots_imag))
        assert "speed" in c.stability[1].invalid_reason
        want = {
            "invalid_nonfinite": "2",
            "invalid_absurd": "2",
            "dropped_duplicate": "1",
            "dropped_out_of_order": "1",
        }
        assert ros.spin_until(
            lambda: all(suite.counters(c, "gms_analyzer").get(k) == v for k, v in want.items()), 10
        ), suite.counters(c, "gms_analyzer")
        status = c.diagnostics["gms_analyzer"]
        assert status.message  # WARN message names the last bad input (or ok after a period)
        assert analyzer.proc.poll() is None  # still running
    finally:
        analyzer.stop()


RESTART_ANSWER_S = 8.0  # [s] mission time, from the new process' 'ready' to its first answer


def _restart(ros, domain_id, c, procs, victim_name, stream):
    """kill -9 the victim mid-entry and restart it; returns (mission time at which the new
    process was ready, its first answer, mission time by which it had analysed the plan)."""
    procs[victim_name].kill()
    suite.spin_for(ros, 1.0)  # what it published before the kill (a busy test process lags)
    n_before = len(stream)
    suite.spin_for(ros, 1.0)
    assert len(stream) == n_before  # the victim is gone
    restarted = suite.node(victim_name, domain_id)
    procs[victim_name] = restarted
    ros.spin_until(lambda: any("ready" in line for line in restarted.lines), 30)
    t_ready = c.states[-1].mission_time
    assert ros.spin_until(lambda: len(stream) > n_before, 10), restarted.output
    first = stream[n_before]
    # The plan is re-received (latched) and re-analysed by the new process.
    restarted.wait_for_line(lambda line: "plan analysed" in line, timeout=30)
    # wait_for_line does not spin: take what arrived meanwhile, so that the last state is one
    # published after the line (a stale one let the plan-bar check look before the analysis).
    suite.spin_for(ros, 1.0)
    t_plan = c.states[-1].mission_time
    suite.spin_for(ros, 2.0)  # and it keeps answering
    return t_ready, first, t_plan


@pytest.mark.slow
def test_killed_analyzer_and_monitor_restarted_cold_rebuild_their_window(ros, domain_id):
    """At 1x: kill -9 the analyzer mid-entry and restart it as a new process, then the monitor;
    each publishes again soon after its restart is up, with the plan re-received and the window
    rebuilt (the past it never saw from the plan, then its own samples again). The 2 s target
    from the kill is the launcher's warm standby's (test_launcher_faults.py); this is the cold
    path, and its bound (RESTART_ANSWER_S) allows for a busy test process reading stale states
    (5.2 s was seen once at load 16; 0.2-1.5 s is usual)."""
    from reentry_msgs.msg import StabilityAdvisory as SA
    from std_srvs.srv import Trigger

    c = suite.collect(ros)
    procs = {
        "gms_analyzer": suite.node("gms_analyzer", domain_id),
        "hq_monitor": suite.node("hq_monitor", domain_id),
        "trajectory_player": suite.node(
            "trajectory_player",
            domain_id,
            "start_time:=300.0",
            "real_time_factor:=1.0",
            "start_paused:=true",
        ),
    }
    try:
        suite.wait_plan_analysed(procs["gms_analyzer"], procs["hq_monitor"])
        assert suite.call(ros, Trigger, "/trajectory_player/resume").success
        assert ros.spin_until(lambda: len(c.hq) >= 10, 20)

        t_ready, first, t_plan = _restart(ros, domain_id, c, procs, "gms_analyzer", c.stability)
        assert first.mission_time - t_ready <= RESTART_ANSWER_S, (t_ready, first.mission_time)
        assert first.valid and math.isfinite(first.p)
        assert all(math.isfinite(x) for x in first.window_p)  # never NaN, even before the plan
        # Once the re-received plan is analysed (on a busy machine that can take longer than the
        # first answer's 1.5 s) the window's past it never saw comes from the plan.
        after = max(first.mission_time + 1.5, t_plan + 0.5)
        later = [m for m in c.stability if m.mission_time > after]
        assert later, "no advisory after the restart"
        src = np.asarray(later[0].window_source)
        assert src[29] == SA.SOURCE_HISTORY  # -1 s: its own live sample again
        assert src[0] == SA.SOURCE_PLAN and later[0].window_valid[0]  # -30 s: from the plan
        assert later[0].window_valid[90] and src[90] == SA.SOURCE_PLAN  # +60 s: plan again

        t_ready, first, _ = _restart(ros, domain_id, c, procs, "hq_monitor", c.hq)
        assert first.mission_time - t_ready <= RESTART_ANSWER_S, (t_ready, first.mission_time)
        assert len(first.modes) == 5
        if first.assessed:  # rated; here (~320 s, qbar < 10 psf) usually not, with the reason
            assert first.overall_level in (1, 2, 3, 4)
        else:
            assert first.overall_level == 0 and "reaction-control" in first.not_assessed_reason
        # the re-received plan re-analysed: its Level-3-or-worse regions found again (they lie
        # later than this window's 60 s look-ahead: aerodynamic flight starts at 857 s)
        analysed = re.findall(r"plan analysed: (\d+) Level-3", procs["hq_monitor"].output)
        assert analysed and int(analysed[-1]) >= 1, procs["hq_monitor"].output[-2000:]
    finally:
        for p in procs.values():
            p.stop()


def test_pause_resume_seek_as_documented(ros, domain_id):
    from reentry_msgs.srv import Seek
    from std_srvs.srv import Trigger

    c = suite.collect(ros)
    player = suite.node(
        "trajectory_player", domain_id, "start_time:=100.0", "real_time_factor:=10.0"
    )
    try:
        assert ros.spin_until(lambda: len(c.states) >= 20, 20), player.output
        r = suite.call(ros, Trigger, "/trajectory_player/pause")
        assert r.success
        suite.spin_for(ros, 0.3)
        n_paused = len(c.states)
        last = c.states[-1]
        suite.spin_for(ros, 1.0)
        assert len(c.states) == n_paused  # nothing while paused
        # Seek while paused stays paused; the next sample is at the target, sequence 0.
        r = suite.call(ros, Seek, "/trajectory_player/seek", Seek.Request(mission_time=250.0))
        assert r.success, r.message
        suite.spin_for(ros, 0.5)
        assert len(c.states) == n_paused
        bad = suite.call(ros, Seek, "/trajectory_player/seek", Seek.Request(mission_time=1e6))
        assert not bad.success and "outside" in bad.message
        assert suite.call(ros, Trigger, "/trajectory_player/resume").success
        assert ros.spin_until(lambda: len(c.states) >= n_paused + 10, 10)
        after = c.states[n_paused]
        assert after.mission_time == 250.0 and after.sequence == 0
        seqs = [m.sequence for m in c.states[n_paused : n_paused + 10]]
        assert seqs == list(range(10))
        # Pause then resume without seek: continues with the next sample, none repeated/skipped.
        assert suite.call(ros, Trigger, "/trajectory_player/pause").success
        suite.spin_for(ros, 0.3)
        k = len(c.states)
        before = c.states[-1]
        assert suite.call(ros, Trigger, "/trajectory_player/resume").success
        assert ros.spin_until(lambda: len(c.states) >= k + 3, 10)
        nxt = c.states[k]
        assert nxt.sequence == before.sequence + 1
        assert abs(nxt.mission_time - (before.mission_time + 0.2)) < 1e-9  # 5 Hz
        assert last.mission_time < 250.0
        assert ros.spin_until(
            lambda: suite.counters(c, "trajectory_player").get("state") == "playing", 5
        )
    finally:
        player.stop()


def test_malformed_trajectory_file_exits_nonzero_naming_the_file(domain_id, tmp_path):
    bad = tmp_path / "broken.csv"
    bad.write_text("t,xi,altitude\n0,0,1\n1,nope,2\n")
    p = suite.node("trajectory_player", domain_id, f"trajectory_file:={bad}")
    assert p.wait(timeout=30) == 2
    assert str(bad) in p.output
    assert sum("error" in line.lower() for line in p.lines) == 1  # one clear line, no traceback
    assert "Traceback" not in p.output


def test_missing_or_malformed_params_file_exits_2_naming_it(domain_id, tmp_path):
    from tests.ros.harness import NodeProcess

    missing = tmp_path / "none.yaml"
    broken = tmp_path / "broken.yaml"
    broken.write_text("gms_analyzer:\n  ros__parameters:\n    window_past_s: [1, 2\n")
    for exe, path in (("gms_analyzer", missing), ("hq_monitor", broken)):
        p = NodeProcess(exe, "--params-file", str(path), domain_id=domain_id)
        assert p.wait(timeout=30) == 2
        assert str(path) in p.output and "Traceback" not in p.output
    wrong_type = tmp_path / "wrong.yaml"
    wrong_type.write_text("gms_analyzer:\n  ros__parameters:\n    window_step_s: fast\n")
    p = NodeProcess("gms_analyzer", "--params-file", str(wrong_type), domain_id=domain_id)
    assert p.wait(timeout=30) == 2
    assert "window_step_s" in p.output and "Traceback" not in p.output
    start = time.monotonic()
    p = suite.node("gms_analyzer", domain_id, "look_ahead:=crystal_ball")
    assert p.wait(timeout=30) == 2 and "look_ahead" in p.output
    assert time.monotonic() - start < 30
