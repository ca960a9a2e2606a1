"""readiness.Drain: the one "drained" rule of the player, the supervisor and the recorders'
wait (done when nothing is behind, stalled when what is behind has not moved for stall_s)."""

from __future__ import annotations

from reentry_advisory.ros.readiness import Drain


class _Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_drain_is_done_waiting_or_stalled():
    clock = _Clock()
    d = Drain(10.0, clock=clock)
    assert d.update({"gms_analyzer": 5}) == "waiting"
    clock.t = 9.9
    assert d.update({"gms_analyzer": 5}) == "waiting"  # not yet 10 s without progress
    clock.t = 15.0
    assert d.update({"gms_analyzer": 7}) == "waiting"  # progress restarts the stall clock
    clock.t = 25.0
    assert d.update({"gms_analyzer": 7}) == "waiting"
    clock.t = 25.1
    assert d.update({"gms_analyzer": 7}) == "stalled"
    assert d.update({}) == "done"


def test_a_count_met_by_the_tests_own_collector_is_not_the_analyzer_subscribed(ros, domain_id):
    """Found: tests waited for ``get_subscription_count() >= 1`` on /reentry/flight_state while
    their own collector read that topic, so the wait ended before gms_analyzer had subscribed
    and the one state sent was never answered (CI: "assert []" after 30 s). suite.wait_readers
    waits for the named node in the graph and every reader matched."""
    import pytest
    from reentry_advisory.ros import qos
    from reentry_msgs.msg import FlightState

    from tests.ros import suite

    suite.collect(ros)
    pub = ros.node.create_publisher(FlightState, "/reentry/flight_state", qos.STREAM)
    assert ros.spin_until(lambda: pub.get_subscription_count() >= 1, 10)  # no analyzer running
    with pytest.raises(AssertionError, match="gms_analyzer not subscribed"):
        suite.wait_readers(ros, pub, "gms_analyzer", timeout=2.0)
    analyzer = suite.node("gms_analyzer", domain_id, "use_sim_time:=false")
    try:
        suite.wait_readers(ros, pub, "gms_analyzer")
        assert pub.get_subscription_count() >= 2, analyzer.output
    finally:
        analyzer.stop()


def test_a_recorder_on_sim_time_is_subscribed_only_with_its_streams(ros):
    """A node started with use_sim_time is in the graph with its /clock subscription from its
    first moment. "Any subscription" was the launch's rule for the recorders, met before they had
    subscribed to what they record (test_run_accounting: a late-subscribing rerun_recorder lost
    every state). Each recorder is subscribed once the graph shows all its SUBSCRIBED_TO topics,
    and those are the streams it records."""
    import rclpy
    from rclpy.parameter import Parameter
    from reentry_advisory.recorders.rerun_recorder import RerunRecorder
    from reentry_advisory.recorders.runtime import SUITE_TOPICS
    from reentry_advisory.ros import qos
    from reentry_advisory.ros.readiness import SUBSCRIBED_TO, node_subscribed

    streams = {t for t, (_, _, profile) in SUITE_TOPICS.items() if profile is qos.STREAM}
    assert set(SUBSCRIBED_TO["mcap_recorder"]) == streams  # mcap_recorder records every suite topic
    assert RerunRecorder.TOPICS == SUBSCRIBED_TO["rerun_recorder"]

    rec = rclpy.create_node(
        "rerun_recorder",
        context=ros.node.context,
        parameter_overrides=[Parameter("use_sim_time", value=True)],
    )
    try:
        graph = ros.node

        def subs() -> set[str]:
            try:
                return {
                    t for t, _ in graph.get_subscriber_names_and_types_by_node(rec.get_name(), "/")
                }
            except Exception:  # noqa: BLE001 (not in the graph yet)
                return set()

        assert ros.spin_until(lambda: subs() == {"/clock"}, 10), subs()
        assert not node_subscribed(graph, "rerun_recorder", "/")
        assert node_subscribed(graph, "rerun_recorder", "/", "/clock")
        for topic in RerunRecorder.TOPICS:
            msg_type = SUITE_TOPICS[topic][0]
            rec.create_subscription(msg_type, topic, lambda _m: None, qos.STREAM)
        assert ros.spin_until(lambda: node_subscribed(graph, "rerun_recorder", "/"), 10), subs()
    finally:
        rec.destroy_node()


def test_writers_matched_waits_for_the_named_readers_in_the_nodes_own_graph(ros):
    """The producers' rule before their first message (player) or their ``ready`` (analyzer,
    monitor): the named recorders in this node's own graph subscribed, and every reader its
    writers' topics show there matched. Found without it: a player that started with 3 of the
    4 flight-state readers it matched later, the rerun_recorder 7 states short, and an hq_monitor
    whose first 10 answers that recorder never got."""
    import rclpy
    from reentry_advisory.recorders.runtime import SUITE_TOPICS
    from reentry_advisory.ros import qos
    from reentry_advisory.ros.readiness import SUBSCRIBED_TO, WritersMatched
    from reentry_msgs.msg import HandlingQualities

    hq = ros.node.create_publisher(HandlingQualities, "/reentry/handling_qualities", qos.STREAM)
    gate = WritersMatched(ros.node, [hq], ["rerun_recorder", ""], grace_s=3.0)
    assert gate.names == ["rerun_recorder"]
    ros.spin_until(lambda: False, timeout=0.3)
    assert gate.pending() == ["rerun_recorder"] and not gate()
    rec = rclpy.create_node("rerun_recorder", context=ros.node.context)
    try:
        for topic in SUBSCRIBED_TO["rerun_recorder"]:
            rec.create_subscription(SUITE_TOPICS[topic][0], topic, lambda _m: None, qos.STREAM)
        assert ros.spin_until(gate, 10), (gate.pending(), hq.get_subscription_count())
        assert hq.get_subscription_count() == 1  # matched, not the grace
    finally:
        rec.destroy_node()


def test_ready_when_is_reported_from_the_first_status_at_which_it_holds(ros):
    from reentry_advisory.ros.diagnostics import NodeDiagnostics, status_values

    diag = NodeDiagnostics(ros.node, 60.0)
    holds = [False]
    diag.ready(when=lambda: holds[0])
    assert "ready" not in status_values(diag.publish().status[0])
    holds[0] = True
    assert status_values(diag.publish().status[0])["ready"] == "true"
    holds[0] = False  # once reported, ready stays
    assert status_values(diag.publish().status[0])["ready"] == "true"
