"""A hostile /clock. ``Clock(clock=Time(sec=-1))`` published once by any local
process killed trajectory_player, gms_analyzer, hq_monitor and rerun_recorder in rclpy's time
source (``ValueError: Seconds value must not be negative``); the run stopped at 64 of 501 states.

Now every node takes its mission time from its own validated /clock (mission_clock.py, the
core's ClockGate): a negative, malformed or out-of-plan /clock is counted and dropped, a
backwards one counted; the run's answers stay complete."""

from __future__ import annotations

import json

from tests.ros.test_run_accounting import _start_launch, _summary, _wait_output

# (label, sec, nanosec, the counter it must land in)
BAD_CLOCKS = [
    ("negative", -1, 0, "rejected_clock_negative"),
    ("-5000 s", -5000, 0, "rejected_clock_negative"),
    ("nanosec 2e9", 250, 2_000_000_000, "rejected_clock_malformed"),
    ("1e6 s, beyond the plan", 1_000_000, 0, "rejected_clock_outside_plan"),
]
ROUNDS = 12  # each bad clock this often, one every 0.12 s: a depth-1 reader (rclpy's QoS) keeps
# only the latest /clock, so a node busy when the player's next /clock arrives misses that one
WINDOW = ("--start-time", "200", "--end-time", "270", "--rtf", "4")  # 351 states, ~18 s
STATES = 351
STREAMS = (
    "/reentry/flight_state",
    "/reentry/fix",
    "/reentry/stability",
    "/reentry/modes",
    "/reentry/handling_qualities",
)


def _node_counters(out) -> dict[str, dict]:
    """The clock counters every node reported at exit (summaries the launcher collects)."""

    def read(name):
        return json.loads((out / name).read_text())

    return {
        "trajectory_player": read("logs/trajectory_player_summary.json")["counters"],
        "gms_analyzer": read("analyzer_summary.json")["counters"],
        "hq_monitor": read("hq_summary.json")["counters"],
        "mcap_recorder": read("logs/mcap_recorder_summary.json")["clock"],
        "rerun_recorder": read("logs/rerun_recorder_summary.json")["clock"],
    }


def test_negative_and_absurd_clock_mid_run_are_counted_and_the_run_completes(
    ros, domain_id, tmp_path
):
    from builtin_interfaces.msg import Time
    from reentry_advisory.ros import qos
    from rosgraph_msgs.msg import Clock

    out = tmp_path / "run"
    pub = ros.node.create_publisher(Clock, "/clock", qos.CLOCK)
    p = _start_launch(out, domain_id, *WINDOW)
    lines: list[str] = []
    sent = 0
    try:
        _wait_output(p, "; playing", lines, 400)
        for _ in range(ROUNDS):
            for _label, sec, nsec, _key in BAD_CLOCKS:
                pub.publish(Clock(clock=Time(sec=sec, nanosec=nsec)))
                sent += 1
                ros.spin_until(lambda: False, 0.12)
        rest, _ = p.communicate(timeout=600)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    text = "".join(lines) + rest
    assert "must not be negative" not in text and "Traceback" not in text, text
    assert p.returncode == 0 and "LOSS" not in text and "FAILED" not in text, text
    doc = _summary(out)
    assert doc["complete"] and doc["states"] == STATES, doc
    rows = {row["topic"]: row for row in doc["rows"]}
    for topic in STREAMS:  # every state answered, every answer recorded in the bag and .rrd
        row = rows[topic]
        assert row["published"] == STATES, row
        assert all(row[c] in (None, STATES) for c in ("analyzer", "monitor", "bag", "rrd")), row
    # The bag holds what was on /clock, the foreign messages too (the evidence).
    clock = rows["/clock"]
    assert clock["published"] <= clock["bag"] <= clock["published"] + sent, clock
    counters = _node_counters(out)
    print(
        f"bad /clock messages sent: {sent} ({ROUNDS} x {len(BAD_CLOCKS)}); player's "
        f"{clock['published']}; in the bag {clock['bag']}; states {STATES}: all answered"
    )
    counted = dict.fromkeys({b[3] for b in BAD_CLOCKS}, 0)
    for node, k in counters.items():
        keys = set(counted)
        if node.endswith("_recorder"):  # no plan span: 1e6 s is a clock, then one backwards
            keys.discard("rejected_clock_outside_plan")
            assert int(k.get("clock_backwards", 0)) >= 1, (node, k)
        got = {key: int(k.get(key, 0)) for key in sorted(keys)}
        print(f"{node}: /clock received {k.get('clock_received', '-')}, rejected {got}")
        for key, n in got.items():
            assert n <= ROUNDS * sum(b[3] == key for b in BAD_CLOCKS), (node, key, k)
            counted[key] += n
        assert got["rejected_clock_negative"] >= 1, (node, k)  # what killed it before
    assert all(counted.values()), counted  # each kind reached some node


def test_each_node_on_sim_time_survives_a_negative_clock_and_still_answers(ros, domain_id):
    """gms_analyzer and hq_monitor alone (use_sim_time, params file): one good /clock, then the
    bad ones, then a flight state: both still run, count each bad clock on /diagnostics, answer
    the state, and ``use_sim_time`` still reads true (rclpy's TimeSource keeps the parameter)."""
    from builtin_interfaces.msg import Time
    from rcl_interfaces.srv import GetParameters
    from reentry_advisory.ros import conversions, qos
    from reentry_advisory.ros.readiness import node_subscribed
    from reentry_msgs.msg import FlightState
    from rosgraph_msgs.msg import Clock

    from reentry_gms.io.trajectory_file import load_trajectory
    from reentry_gms.paths import default_trajectory
    from tests.ros import suite

    c = suite.collect(ros)
    analyzer = suite.node("gms_analyzer", domain_id, "diagnostics_period_s:=0.2")
    monitor = suite.node("hq_monitor", domain_id, "diagnostics_period_s:=0.2")
    try:
        n = ros.node
        clock_pub = n.create_publisher(Clock, "/clock", qos.CLOCK)
        state_pub = n.create_publisher(FlightState, "/reentry/flight_state", qos.STREAM)
        suite.wait_readers(ros, clock_pub, "gms_analyzer", "hq_monitor")
        suite.wait_readers(ros, state_pub, "gms_analyzer")
        assert ros.spin_until(
            lambda: node_subscribed(n, "hq_monitor", "/", "/reentry/modes"), 30
        ), analyzer.output + monitor.output
        clock_pub.publish(Clock(clock=conversions.stamp(500.0)))
        suite.spin_for(ros, 0.3)
        for _label, sec, nsec, _key in BAD_CLOCKS:
            clock_pub.publish(Clock(clock=Time(sec=sec, nanosec=nsec)))
            suite.spin_for(ros, 0.3)  # one at a time: the depth-1 reader takes each
        traj = load_trajectory(default_trajectory())
        state_pub.publish(conversions.flight_state_msg(traj.at(500.0), traj.reference_length, 0))
        assert ros.spin_until(lambda: c.stability and c.hq, 30), analyzer.output + monitor.output
        want = {"rejected_clock_negative": 2, "rejected_clock_malformed": 1}  # no plan: no span

        def counted(name):
            k = suite.counters(c, name)
            return all(int(k.get(key, 0)) == v for key, v in want.items())

        assert ros.spin_until(lambda: counted("gms_analyzer") and counted("hq_monitor"), 20), (
            suite.counters(c, "gms_analyzer"),
            suite.counters(c, "hq_monitor"),
        )
        assert analyzer.proc.poll() is None and monitor.proc.poll() is None
        assert "must not be negative" not in analyzer.output + monitor.output
        assert c.stability[0].valid and c.stability[0].mission_time == 500.0
        req = GetParameters.Request(names=["use_sim_time"])
        res = suite.call(ros, GetParameters, "/gms_analyzer/get_parameters", req)
        assert res.values[0].bool_value is True
        print(
            f"sent 1 good + {len(BAD_CLOCKS)} bad /clock, 1 state; analyzer "
            f"{suite.counters(c, 'gms_analyzer')}"
        )
    finally:
        analyzer.stop()
        monitor.stop()
