"""One flight state with a far-future stamp must not silence the analyzer.

Before the fix: the far-future stamp became the analyzer's latest and every later state was
dropped as out of order (1,033 of 1,501 in a live launch). Now: judged against /clock and the
plan it is rejected and costs only itself; with neither known the analyzer resynchronises after
RESYNC_STATES consecutive states and the bad stamp costs at most RESYNC_STATES - 1 others."""

from __future__ import annotations

import math

from reentry_gms.advisory.input_checks import RESYNC_STATES
from tests.ros import suite


def _publisher(ros):
    from reentry_advisory.ros import qos
    from reentry_msgs.msg import FlightState

    return ros.node.create_publisher(FlightState, "/reentry/flight_state", qos.STREAM)


def _wait_analyzer(ros, pub, analyzer):
    suite.wait_readers(ros, pub, "gms_analyzer")
    assert ros.spin_until(lambda: ros.node.count_publishers("/reentry/stability") > 0, 30), (
        analyzer.output
    )


def test_far_future_stamp_in_a_live_run_costs_only_itself(ros, domain_id):
    """Player at 5x with /clock and the plan; the test injects one state stamped 1e6 s, one
    10 min ahead (inside the plan) and one 9.5 s ahead (inside the old fixed 10 s tolerance;
    the clock's cadence, 0.2 s here, makes it 1 s) between the player's. Every player state is
    answered, none of the three."""
    from reentry_advisory.ros import conversions
    from std_srvs.srv import Trigger

    c = suite.collect(ros)
    analyzer = suite.node("gms_analyzer", domain_id)
    player = suite.node(
        "trajectory_player",
        domain_id,
        "start_time:=300.0",
        "real_time_factor:=5.0",
        "start_paused:=true",
    )
    try:
        pub = _publisher(ros)
        suite.wait_plan_analysed(analyzer)
        _wait_analyzer(ros, pub, analyzer)
        assert suite.call(ros, Trigger, "/trajectory_player/resume").success
        assert ros.spin_until(lambda: len(c.states) >= 20, 30)
        last = c.states[-1]
        bad = []
        for stamp in (1e6, last.mission_time + 600.0, last.mission_time + 9.5):
            m = conversions.flight_state_msg(
                {f: getattr(last, conversions.FIELD[f]) for f in conversions.FIELD},
                last.reference_length,
                last.sequence + 1,
            )
            m.header.stamp = conversions.stamp(stamp)
            m.mission_time = stamp
            bad.append(m)
            pub.publish(m)
        n0 = len(c.states)
        assert ros.spin_until(lambda: len(c.states) >= n0 + 40, 30)
        assert suite.call(ros, Trigger, "/trajectory_player/pause").success
        suite.spin_for(ros, 2.0)
        sent = [
            m
            for m in c.states
            if m.mission_time < 1e5 and m.mission_time not in {b.mission_time for b in bad}
        ]
        answered = {(m.sequence, round(m.mission_time, 6)) for m in c.stability}
        unanswered = [
            m.sequence for m in sent if (m.sequence, round(m.mission_time, 6)) not in answered
        ]
        k = suite.counters(c, "gms_analyzer")
        rejected = int(k.get("rejected_outside_plan", 0)) + int(k.get("rejected_future_stamp", 0))
        print(
            f"sent {len(sent)} player states + {len(bad)} bad; answered {len(c.stability)}; "
            f"rejected {rejected}; unanswered player states {unanswered}"
        )
        assert rejected == 3, k
        assert unanswered == []
        assert all(m.mission_time < 1e5 for m in c.stability)
        assert all(math.isfinite(m.p) for m in c.stability)
    finally:
        player.stop()
        analyzer.stop()


def test_without_clock_or_plan_the_analyzer_resynchronises(ros, domain_id):
    """No /clock (wall time) and no plan: nothing bounds a stamp, so the outlier is accepted;
    the states after it cost at most RESYNC_STATES - 1, then the analyzer follows again."""
    from reentry_advisory.ros import conversions

    from reentry_gms.io.trajectory_file import load_trajectory
    from reentry_gms.paths import default_trajectory

    c = suite.collect(ros)
    analyzer = suite.node("gms_analyzer", domain_id, "use_sim_time:=false")
    try:
        pub = _publisher(ros)
        _wait_analyzer(ros, pub, analyzer)
        traj = load_trajectory(default_trajectory())
        sent = []
        for k in range(40):
            t = 400.0 + 0.2 * k
            m = conversions.flight_state_msg(traj.at(t), traj.reference_length, k)
            if k == 10:
                m.header.stamp = conversions.stamp(1e9)
            sent.append(m)
            pub.publish(m)
            suite.spin_for(ros, 0.02)
        assert ros.spin_until(lambda: c.stability and c.stability[-1].sequence == 39, 20), [
            m.sequence for m in c.stability
        ]
        suite.spin_for(ros, 1.5)
        got = [m.sequence for m in c.stability]
        lost = sorted(set(range(40)) - set(got))
        k = suite.counters(c, "gms_analyzer")
        print(f"sent {len(sent)}; answered {len(got)}; lost {lost}; counters {k}")
        assert len(lost) <= RESYNC_STATES - 1, lost
        assert lost == list(range(11, 11 + len(lost)))
        assert k.get("resyncs") == "1" and int(k.get("dropped_out_of_order", 0)) == len(lost)
        assert k.get("states_missing", "0") == "0"  # dropped here is not missing upstream
    finally:
        analyzer.stop()
