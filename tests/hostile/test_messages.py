"""Issue 16 case 7 (node side) and case 11 (counters): every node validates every message it
consumes. Malformed plans, flight states and modal states sent straight to gms_analyzer and
hq_monitor are counted and dropped (or answered invalid); the nodes keep running and never
publish NaN."""

from __future__ import annotations

import math

import numpy as np

from tests.ros import suite


def _plan_msgs():
    from reentry_advisory import conversions

    from reentry_gms.io.trajectory_file import load_trajectory
    from reentry_gms.paths import default_trajectory

    traj = load_trajectory(default_trajectory())
    good = conversions.plan_msg(traj)

    def bad(edit):
        m = conversions.plan_msg(traj)
        edit(m)
        return m

    def short_speed(m):
        m.speed = np.asarray(m.speed)[:5]

    def nan_alpha(m):
        a = np.asarray(m.alpha).copy()
        a[100] = math.nan
        m.alpha = a

    def time_back(m):
        t = np.asarray(m.mission_time).copy()
        t[50] = t[10]
        m.mission_time = t

    def inf_ref(m):
        m.reference_length = math.inf

    return good, [bad(short_speed), bad(nan_alpha), bad(time_back), bad(inf_ref)]


def _modes(seq, t, **edit):
    from reentry_advisory import conversions
    from reentry_msgs.msg import ModalState, Mode

    m = ModalState(sequence=seq, mission_time=t, xi=1.0, valid=True)
    m.header.stamp = conversions.stamp(t)
    mode = Mode(
        name="phugoid",
        kind=0,
        roots_real=[-0.01],
        roots_imag=[0.05],
        zeta=0.2,
        omega_n=0.05,
        zeta_omega_n=0.01,
        level=1,
    )
    for k, v in edit.items():
        if k == "mission_time":
            m.mission_time = v
        else:
            setattr(mode, k, v)
    m.modes = [mode]
    return m


def test_malformed_plans_states_and_modes_are_counted_and_dropped(ros, domain_id):
    from reentry_advisory import conversions, qos
    from reentry_msgs.msg import FlightState, ModalState, TrajectoryPlan

    from reentry_gms.io.trajectory_file import load_trajectory
    from reentry_gms.paths import default_trajectory

    c = suite.collect(ros)
    analyzer = suite.node("gms_analyzer", domain_id, "use_sim_time:=false")
    monitor = suite.node("hq_monitor", domain_id, "use_sim_time:=false")
    try:
        n = ros.node
        plan_pub = n.create_publisher(TrajectoryPlan, "/reentry/plan", qos.LATCHED)
        state_pub = n.create_publisher(FlightState, "/reentry/flight_state", qos.STREAM)
        modes_pub = n.create_publisher(ModalState, "/reentry/modes", qos.STREAM)
        assert ros.spin_until(
            lambda: (
                plan_pub.get_subscription_count() >= 2
                and state_pub.get_subscription_count() >= 1
                and modes_pub.get_subscription_count() >= 1
                and n.count_publishers("/reentry/handling_qualities") > 0
            ),
            40,
        ), analyzer.output + monitor.output
        suite.spin_for(ros, 0.5)
        good, bad_plans = _plan_msgs()
        for m in bad_plans:
            plan_pub.publish(m)
            suite.spin_for(ros, 0.3)
        plan_pub.publish(good)
        suite.wait_plan_analysed(analyzer, monitor)

        # Modal states straight to the monitor (the analyzer stays quiet: no flight states yet).
        bad_modes = [
            _modes(1, 100.0, mission_time=math.nan),
            _modes(2, 100.2, level=7),
            _modes(3, 100.4, name="not_a_mode"),
            _modes(4, 100.6, roots_real=[math.inf]),
            _modes(5, 100.8, roots_real=[-0.1, -0.2]),
            _modes(6, 101.0, zeta=math.nan),
            _modes(7, 101.2, kind=9),
        ]
        for m in [_modes(0, 99.8), *bad_modes, _modes(8, 101.4)]:
            modes_pub.publish(m)
        assert ros.spin_until(lambda: len(c.hq) >= 2, 20), monitor.output
        suite.spin_for(ros, 1.5)
        assert [m.sequence for m in c.hq] == [0, 8]
        hq_direct = len(c.hq)

        # Flight states with a bad reference length: answered invalid, P = 0, never NaN.
        traj = load_trajectory(default_trajectory())
        refs = [traj.reference_length, math.inf, math.nan, 1e9, -3.0, traj.reference_length]
        for k, ref in enumerate(refs):
            state_pub.publish(conversions.flight_state_msg(traj.at(500.0 + k), ref, k + 10))
        assert ros.spin_until(lambda: len(c.stability) >= len(refs), 20), analyzer.output
        suite.spin_for(ros, 1.5)
        assert [m.valid for m in c.stability] == [True, False, False, False, False, True]
        assert all("reference_length" in m.invalid_reason for m in c.stability[1:5])
        for m in c.stability:
            assert all(math.isfinite(x) for x in (m.p, m.mission_time, *m.window_p))
        for h in c.hq:
            assert math.isfinite(h.mission_time)

        ka, km = suite.counters(c, "gms_analyzer"), suite.counters(c, "hq_monitor")
        print(
            f"plans sent {len(bad_plans) + 1} (bad {len(bad_plans)}): analyzer rejected "
            f"{ka.get('plans_rejected')}, monitor rejected {km.get('plans_rejected')}; "
            f"modes sent {len(bad_modes) + 2}, published {hq_direct}, "
            f"malformed {km.get('dropped_malformed')}; states sent {len(refs)}, answered "
            f"{len(c.stability)}, invalid {sum(not m.valid for m in c.stability)}"
        )
        assert ka.get("plans_rejected") == km.get("plans_rejected") == str(len(bad_plans))
        assert ka.get("plans_received") == km.get("plans_received") == "1"
        assert km.get("dropped_malformed") == str(len(bad_modes))
        assert ka.get("invalid_nonfinite") == "2" and ka.get("invalid_absurd") == "2"
        assert analyzer.proc.poll() is None and monitor.proc.poll() is None
    finally:
        analyzer.stop()
        monitor.stop()
