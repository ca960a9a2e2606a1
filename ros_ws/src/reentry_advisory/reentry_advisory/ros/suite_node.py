"""SuiteNode: the rclpy Node every node and recorder of the suite is.

rclpy gives each publisher and subscription two default QoS event handlers (incompatible QoS,
incompatible type) that only log a warning, and puts every one of them into every executor wait:
about half of a node's wait-set entities, and the executor rebuilds its wait set in Python at
each wake. A SuiteNode's endpoints have none (``use_default_callbacks=False``); at 10x the
whole entry then costs 15.8 ms of CPU per flight state instead of 19.7-21.4 ms (docs/nodes.md).
The warning they gave is kept by a graph check instead (``check_qos``, on a steady timer):
each endpoint's peers on its topic are compared with ``rclpy.qos.qos_check_compatible``, and a
peer that can never be matched is logged once, as rclpy would have.
"""

from __future__ import annotations

from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import QoSCompatibility, qos_check_compatible

QOS_CHECK_PERIOD_S = 2.0  # [s] wall; two graph queries per topic, ~0.1 ms each


class SuiteNode(Node):
    def __init__(self, node_name: str, **kwargs) -> None:
        self.__qos_reported: set[tuple[str, str, bytes]] = set()
        super().__init__(node_name, **kwargs)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(QOS_CHECK_PERIOD_S, self.check_qos, clock=steady)

    def create_publisher(self, msg_type, topic, qos_profile, **kwargs):
        kwargs.setdefault("event_callbacks", PublisherEventCallbacks(use_default_callbacks=False))
        return super().create_publisher(msg_type, topic, qos_profile, **kwargs)

    def create_subscription(self, msg_type, topic, callback, qos_profile, **kwargs):
        kwargs.setdefault(
            "event_callbacks", SubscriptionEventCallbacks(use_default_callbacks=False)
        )
        return super().create_subscription(msg_type, topic, callback, qos_profile, **kwargs)

    def check_qos(self) -> list[str]:
        """Log (once per peer) every endpoint on one of this node's topics whose QoS can never
        match its own; returns the lines logged this time. Both sides are compared as the graph
        reports them: an endpoint's own profile says 0 for an unspecified deadline, lease or
        lifespan where the graph says infinite, and rclpy's check takes 0 against infinite for a
        mismatch."""
        said = []
        reads = {sub.topic_name for sub in self.subscriptions}
        writes = {pub.topic_name for pub in self.publishers}
        for topic in sorted(reads | writes):  # two graph queries per topic
            writers = self.get_publishers_info_by_topic(topic)
            readers = self.get_subscriptions_info_by_topic(topic)
            if topic in reads:
                for own in self.__own_qos(readers):
                    for peer in writers:
                        said += self.__compare(topic, peer, peer.qos_profile, own, "offers")
            if topic in writes:
                for own in self.__own_qos(writers):
                    for peer in readers:
                        said += self.__compare(topic, peer, own, peer.qos_profile, "requests")
        return said

    def __own_qos(self, endpoints) -> list:
        """The QoS profiles of this node's endpoints among a topic's graph entries."""
        me = (self.get_name(), self.get_namespace())
        return [e.qos_profile for e in endpoints if (e.node_name, e.node_namespace) == me]

    def __compare(self, topic: str, peer, pub_qos, sub_qos, verb: str) -> list[str]:
        key = (topic, verb, bytes(peer.endpoint_gid))
        if key in self.__qos_reported:
            return []
        compatibility, reason = qos_check_compatible(pub_qos, sub_qos)
        if compatibility != QoSCompatibility.ERROR:
            return []
        self.__qos_reported.add(key)
        who = f"{peer.node_namespace.rstrip('/')}/{peer.node_name}"
        line = (
            f"incompatible QoS on {topic}: {who} {verb} a QoS this node cannot match, no "
            f"messages between them ({reason.strip().rstrip(';')})"
        )
        self.get_logger().warning(line)
        return [line]
