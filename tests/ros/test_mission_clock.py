"""A polled MissionClock (the player's and the recorders'): the executor never wakes the node for
/clock, and a take (each loop tick or poll, each status) checks every /clock that came since the
last one, in order. With rclpy's depth-1 reader a node kept only the latest of the messages that
came while it was busy (in tests/hostile/test_clock.py the player, then woken so, counted 46 of
the 48 bad clocks; now every node counts 48)."""

from __future__ import annotations

from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from reentry_advisory.ros import conversions, qos
from reentry_advisory.ros.diagnostics import NodeDiagnostics
from reentry_advisory.ros.mission_clock import MissionClock
from reentry_advisory.ros.suite_node import SuiteNode
from rosgraph_msgs.msg import Clock as ClockMsg

from tests.ros import suite

SECONDS = (10, 11, -1, 12)  # one negative among them


def _clock(sec: int) -> ClockMsg:
    msg = ClockMsg()
    msg.clock.sec = sec
    return msg


def test_a_polled_clock_is_never_woken_for_and_checks_every_clock_it_takes(ros):
    node = SuiteNode(
        "clock_probe",
        context=ros.context,
        parameter_overrides=[Parameter("use_sim_time", value=True)],
    )
    ros.executor.add_node(node)
    diag = NodeDiagnostics(node, 3600.0)  # its timer never fires here: publish() is called below
    mission = MissionClock(node, diag, polled=True)
    seen: list[int] = []  # a plain reader in the test's node: when the messages have arrived
    ros.node.create_subscription(
        ClockMsg,
        "/clock",
        lambda m: seen.append(m.clock.sec),
        QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT),
    )
    pub = ros.node.create_publisher(ClockMsg, "/clock", qos.CLOCK)
    try:
        assert ros.spin_until(lambda: pub.get_subscription_count() >= 2, 20)
        for sec in SECONDS:
            pub.publish(_clock(sec))
        assert ros.spin_until(lambda: len(seen) == len(SECONDS), 20), seen
        suite.spin_for(ros, 0.3)  # the executor spins the node too: nothing is called
        assert mission.counters["clock_received"] == 0
        assert conversions.mission_clock(node) is None

        mission.take()
        assert mission.counters["clock_received"] == len(SECONDS)
        assert mission.counters["rejected_clock_negative"] == 1
        assert diag.counters["rejected_clock_negative"] == 1
        assert conversions.mission_clock(node) == 12.0  # the latest accepted, in order

        pub.publish(_clock(13))
        assert ros.spin_until(lambda: len(seen) == len(SECONDS) + 1, 20), seen
        diag.publish()  # a status takes first: its counts are current
        assert mission.counters["clock_received"] == len(SECONDS) + 1
        assert conversions.mission_clock(node) == 13.0
    finally:
        node.destroy_node()
