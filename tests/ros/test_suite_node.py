"""SuiteNode: the suite's endpoints carry no rclpy default QoS event handlers (each was two more
entities in every executor wait), and the warning those gave, a peer whose QoS can never match,
is still logged, by the graph check."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from reentry_advisory.ros import qos
from reentry_advisory.ros.suite_node import SuiteNode
from reentry_msgs.msg import FlightState


def _suite_node(ros, name: str = "suite_node_probe", **kwargs) -> SuiteNode:
    node = SuiteNode(name, context=ros.context, **kwargs)
    ros.executor.add_node(node)
    return node


def test_every_endpoint_of_a_suite_node_is_without_event_handlers(ros):
    from rclpy.parameter import Parameter

    node = _suite_node(ros, parameter_overrides=[Parameter("use_sim_time", value=True)])
    try:
        node.create_publisher(FlightState, "/probe/out", qos.STREAM)
        node.create_subscription(FlightState, "/probe/in", lambda _m: None, qos.STREAM)
        topics = {e.topic_name for e in (*node.publishers, *node.subscriptions)}
        # rclpy's own: /parameter_events (publisher) and, on sim time, /clock (subscription)
        assert {"/probe/out", "/probe/in", "/parameter_events", "/clock"} <= topics
        assert all(e.event_handlers == [] for e in (*node.publishers, *node.subscriptions))
        # the plain rclpy node beside it has two per endpoint: what the suite no longer waits on
        plain = ros.node.create_publisher(FlightState, "/probe/plain", qos.STREAM)
        assert len(plain.event_handlers) == 2
    finally:
        node.destroy_node()


def test_a_peer_whose_qos_cannot_match_is_logged_once_either_way(ros):
    node = _suite_node(ros)
    reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    try:
        node.create_subscription(FlightState, "/probe/requests_reliable", lambda _m: None, reliable)
        node.create_publisher(FlightState, "/probe/offers_volatile", reliable)
        node.create_subscription(FlightState, "/probe/fine", lambda _m: None, best_effort)
        node.create_publisher(FlightState, "/probe/fine_out", qos.STREAM)
        # the peers: a best-effort writer (a reliable reader gets nothing from it), a
        # transient-local reader (a volatile writer cannot serve it), and a matching writer
        ros.node.create_publisher(FlightState, "/probe/requests_reliable", best_effort)
        ros.node.create_subscription(
            FlightState, "/probe/offers_volatile", lambda _m: None, latched
        )
        ros.node.create_publisher(FlightState, "/probe/fine", reliable)
        # a peer reader of the same profile: compatible, never reported (the graph says
        # "infinite" where the publisher's own profile says 0 for an unset deadline and lease,
        # which rclpy's check took for a mismatch: every publisher's every peer was reported)
        ros.node.create_subscription(FlightState, "/probe/fine_out", lambda _m: None, qos.STREAM)
        said: list[str] = []
        ros.spin_until(lambda: len(said.extend(node.check_qos()) or said) >= 2, 10)
        assert len(said) == 2, said
        by_topic = {line.split()[3].rstrip(":"): line for line in said}
        assert set(by_topic) == {"/probe/requests_reliable", "/probe/offers_volatile"}, said
        assert "/test_probe offers" in by_topic["/probe/requests_reliable"]
        assert "/test_probe requests" in by_topic["/probe/offers_volatile"]
        # rclpy's reason: "Best effort publisher and reliable subscription", and so on
        assert "best effort publisher" in by_topic["/probe/requests_reliable"].lower(), said
        assert "transient local subscription" in by_topic["/probe/offers_volatile"].lower()
        ros.spin_until(lambda: node.get_subscriptions_info_by_topic("/probe/fine_out"), 10)
        ros.spin_until(lambda: False, 0.5)
        assert node.get_subscriptions_info_by_topic("/probe/fine_out")  # the peer is seen
        assert node.check_qos() == []  # once per peer, and nothing about the compatible ones
    finally:
        node.destroy_node()


SUITE_CLASSES = (
    "reentry_advisory.nodes.trajectory_player:TrajectoryPlayer",
    "reentry_advisory.nodes.gms_analyzer:GmsAnalyzer",
    "reentry_advisory.nodes.hq_monitor:HqMonitor",
    "reentry_advisory.nodes.bag_replay:BagReplay",
    "reentry_advisory.nodes.foxglove_bridge:FoxgloveBridge",
    "reentry_advisory.recorders.mcap_recorder:McapRecorder",
    "reentry_advisory.recorders.rerun_recorder:RerunRecorder",
)


def test_no_suite_node_shadows_what_suite_node_holds():
    """Found in the bench: SuiteNode's graph check got a helper ``_own`` and McapRecorder has a
    method of that name, so every mcap_recorder died 2 s after its start (TypeError in
    check_qos). SuiteNode's helpers are name-mangled; no node class redefines a name SuiteNode
    defines (its endpoint factories and check_qos included)."""
    import importlib

    mine = {n for n in vars(SuiteNode) if not (n.startswith("__") and n.endswith("__"))}
    assert mine >= {"check_qos", "create_publisher", "create_subscription"}
    for spec in SUITE_CLASSES:
        module, _, name = spec.partition(":")
        cls = getattr(importlib.import_module(module), name)
        assert issubclass(cls, SuiteNode), spec
        assert not (mine & set(vars(cls))), (spec, mine & set(vars(cls)))


def test_the_recorders_run_the_graph_check(domain_id, tmp_path):
    """The same as a run shows it: the real recorders in this process, their check_qos called
    as their timer calls it."""
    import rclpy
    from reentry_advisory.recorders.mcap_recorder import McapRecorder
    from reentry_advisory.recorders.rerun_recorder import RerunRecorder

    args = ["--ros-args", "-p", f"output_path:={tmp_path / 'out'}"]
    for cls in (McapRecorder, RerunRecorder):
        rclpy.init(args=args, domain_id=domain_id)
        try:
            node = cls()
            assert isinstance(node.check_qos(), list)
            node.close()
            node.destroy_node()
        finally:
            rclpy.try_shutdown()
