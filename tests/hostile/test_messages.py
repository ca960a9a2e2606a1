"""Every node validates every message it consumes, and counts what it drops. Malformed plans,
flight states and modal states sent straight to gms_analyzer and hq_monitor are counted and
dropped (or answered invalid); the nodes keep running and never publish NaN."""

from __future__ import annotations

import math

import numpy as np

from tests.ros import suite


def _plan_msgs():
    from reentry_advisory.ros import conversions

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
    from reentry_advisory.ros import conversions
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
    from reentry_advisory.ros import conversions, qos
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
            _modes(8, 101.3, mission_time=5000.0),  # stamp 101.3 s, mission time 5000 s
        ]
        for m in [_modes(0, 99.8), *bad_modes, _modes(9, 101.4)]:
            modes_pub.publish(m)
        assert ros.spin_until(lambda: len(c.hq) >= 2, 20), monitor.output
        suite.spin_for(ros, 1.5)
        assert [m.sequence for m in c.hq] == [0, 9]
        hq_direct = len(c.hq)

        # Flight states with a bad reference length: answered invalid, P = 0, never NaN.
        traj = load_trajectory(default_trajectory())
        refs = [traj.reference_length, math.inf, math.nan, 1e9, -3.0, traj.reference_length]
        for k, ref in enumerate(refs):
            state_pub.publish(conversions.flight_state_msg(traj.at(500.0 + k), ref, k + 10))
        # a stamp that is not its mission time (the gate reads one, the analysis the other)
        odd = conversions.flight_state_msg(traj.at(510.0), traj.reference_length, 16)
        odd.mission_time = 1500.0
        state_pub.publish(odd)
        refs.append(traj.reference_length)
        assert ros.spin_until(lambda: len(c.stability) >= len(refs), 20), analyzer.output
        suite.spin_for(ros, 1.5)
        assert [m.valid for m in c.stability] == [True, False, False, False, False, True, False]
        assert all("reference_length" in m.invalid_reason for m in c.stability[1:5])
        assert "header stamp" in c.stability[6].invalid_reason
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
        # + the analyzer's answer to the odd state (its stamp and mission time disagree too)
        assert km.get("dropped_malformed") == str(len(bad_modes) + 1)
        assert ka.get("invalid_nonfinite") == "2" and ka.get("invalid_absurd") == "3"
        assert analyzer.proc.poll() is None and monitor.proc.poll() is None
    finally:
        analyzer.stop()
        monitor.stop()


def _hq(seq, **edit):
    from reentry_msgs.msg import HandlingQualities, HqRegion, ModeLevel

    m = HandlingQualities(sequence=seq, mission_time=200.0 + 0.2 * seq, overall_level=1)
    m.modes = [ModeLevel(name=n, level=1) for n in ("short_period", "phugoid", "dutch_roll")]
    m.predicted = [HqRegion(mode="dutch_roll", level=3, start_time=210.0, end_time=220.0)]
    for k, v in edit.items():
        if k == "mode_name":
            m.modes[0].name = v
        elif k == "mode_level":
            m.modes[1].level = v
        elif k.startswith("region_"):
            setattr(m.predicted[0], k[len("region_") :], v)
        else:
            setattr(m, k, v)
    return m


def test_rerun_recorder_counts_and_skips_bad_fields_of_every_topic(ros, domain_id, tmp_path):
    """One HandlingQualities with a mode named "bogus" killed the rerun_recorder
    (KeyError in rerun_review.log_hq, exit 1). Every field the recorder uses is checked by the
    core (input_checks: names, Levels, array lengths, finite numbers): bad messages on every
    topic are counted per topic and skipped, the good ones around them are in the .rrd."""
    from reentry_advisory.ros import conversions, qos
    from reentry_msgs.msg import (
        FlightState,
        HandlingQualities,
        ModalState,
        StabilityAdvisory,
        TrajectoryPlan,
    )

    from reentry_gms.io.trajectory_file import load_trajectory
    from reentry_gms.paths import default_trajectory
    from reentry_gms.review.recording import rows_per_entity
    from tests.ros.harness import NodeProcess

    path = tmp_path / "bad.rrd"
    node = NodeProcess(
        "rerun_recorder", "-p", f"output_path:={path}", "-p", "diagnostics_period_s:=0.2",
        domain_id=domain_id,
    )  # fmt: skip
    try:
        node.wait_for_line(lambda ln: "logging the review" in ln, timeout=60)
        c = suite.collect(ros)
        n = ros.node
        pubs = {
            "/reentry/handling_qualities": n.create_publisher(
                HandlingQualities, "/reentry/handling_qualities", qos.STREAM
            ),
            "/reentry/modes": n.create_publisher(ModalState, "/reentry/modes", qos.STREAM),
            "/reentry/stability": n.create_publisher(
                StabilityAdvisory, "/reentry/stability", qos.STREAM
            ),
            "/reentry/flight_state": n.create_publisher(
                FlightState, "/reentry/flight_state", qos.STREAM
            ),
            "/reentry/plan": n.create_publisher(TrajectoryPlan, "/reentry/plan", qos.LATCHED),
        }
        assert ros.spin_until(lambda: all(p.get_subscription_count() for p in pubs.values()), 30)
        traj = load_trajectory(default_trajectory())

        def adv(k, **kw):
            m = StabilityAdvisory(
                sequence=k, mission_time=200.0 + k, xi=10.0 * k, valid=True, p=0.8,
                window_time=np.arange(-30.0, 61.0), window_p=np.full(91, 0.8),
                window_valid=[True] * 91, window_source=[0] * 91,
            )  # fmt: skip
            for key, v in kw.items():
                setattr(m, key, v)
            return m

        def state(k, **kw):
            m = conversions.flight_state_msg(traj.at(200.0 + k), traj.reference_length, k)
            for key, v in kw.items():
                setattr(m, key, v)
            return m

        plan = conversions.plan_msg(traj)
        short_lat = conversions.plan_msg(traj)
        short_lat.latitude = np.asarray(short_lat.latitude)[:10]
        sent = {  # topic -> (messages in order, how many are bad)
            "/reentry/handling_qualities": [
                _hq(0),
                _hq(1, mode_name="bogus"),  # the finding
                _hq(2, mode_level=9),
                _hq(3, overall_level=-3),
                _hq(4, region_mode="bogus"),
                _hq(5, region_start_time=math.nan),
                _hq(6, mission_time=math.inf),
                _hq(7),
            ],
            "/reentry/modes": [
                _modes(0, 200.0),
                _modes(1, 200.2, name="bogus"),
                _modes(2, 200.4, level=7),
                _modes(3, 200.6, roots_real=[-0.1, -0.2]),
                _modes(4, 200.8),
            ],
            "/reentry/stability": [
                adv(0),
                adv(
                    1,
                    has_dispersion=True,
                    window_p_low=np.zeros(3),
                    window_p_high=np.zeros(91),
                    window_band_valid=[True] * 91,
                ),  # fmt: skip
                adv(2, window_valid=[True] * 90),
                adv(
                    3,
                    has_dispersion=True,
                    window_p_low=np.zeros(91),
                    window_p_high=np.zeros(91),
                    window_band_valid=[True] * 91,
                    level3_probability_ahead_mode=[0.0, 0.25, 1.5, 0.0, 1.0],
                    level3_probability_ahead_mode_valid=[True] * 5,
                ),  # fmt: skip
                adv(4),
            ],
            "/reentry/flight_state": [state(0), state(1, latitude=math.nan), state(2)],
            "/reentry/plan": [short_lat, plan],
        }
        bad = {"/reentry/handling_qualities": 6, "/reentry/modes": 3, "/reentry/stability": 3}
        bad |= {"/reentry/flight_state": 1, "/reentry/plan": 1}
        for topic, msgs in sent.items():
            for m in msgs:
                pubs[topic].publish(m)
                suite.spin_for(ros, 0.05)
        name = "reentry_advisory: rerun_recorder"

        def done():
            k = suite.counters(c, name)
            return all(k.get(f"received {t}") == str(len(sent[t])) for t in sent)

        assert ros.spin_until(done, 30), suite.counters(c, name)
        suite.spin_for(ros, 0.5)
        k = suite.counters(c, name)
        for topic in sent:
            print(
                f"{topic}: sent {len(sent[topic])}, bad {bad[topic]}: received "
                f"{k.get(f'received {topic}')}, malformed {k.get(f'malformed {topic}')}, "
                f"logged {k.get(f'logged {topic}', '-')}"
            )
            assert k.get(f"malformed {topic}") == str(bad[topic]), (topic, k)
            if topic != "/reentry/plan":
                assert k.get(f"logged {topic}") == str(len(sent[topic]) - bad[topic]), (topic, k)
        assert node.proc.poll() is None, node.output  # still running
    finally:
        rc = node.stop(timeout=20)
    assert rc == 0 and "Traceback" not in node.output, node.output
    rows = rows_per_entity(path)
    for topic in ("/reentry/handling_qualities", "/reentry/modes", "/reentry/stability"):
        assert rows[f"/recorder{topic}"] == len(sent[topic]) - bad[topic], (topic, rows)
    assert not any("bogus" in e for e in rows), rows
