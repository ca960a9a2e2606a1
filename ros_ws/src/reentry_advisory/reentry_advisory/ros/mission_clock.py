"""The node's mission time from its own validated /clock subscription, never from rclpy's.

rclpy's TimeSource (``use_sim_time``) subscribes ``/clock`` itself and converts every message
with ``rclpy.time.Time``, which raises ``ValueError`` for ``sec < 0``: one negative /clock from
any local process killed every node on sim time. :class:`MissionClock` detaches that
subscription (rclpy's TimeSource still owns the node's clock and the ``use_sim_time`` parameter:
``ros2 param get`` and ``set`` behave as before) and subscribes ``/clock`` under the same topic
name (so a remap ``/clock:=clock`` applies alike), best effort as rclpy does. Each message
passes the core's ``input_checks.ClockGate`` (negative, malformed, outside the plan: counted and
dropped; backwards: counted), and only an accepted one becomes the node clock's ROS time
override.

Usage in a node (after ``super().__init__``)::

    self.mission = MissionClock(self, self.diag)  # refused: diag.problem; backwards: diag.count
    self.mission.set_plan_span(t0, t_end)    # when a plan arrives
    self.mission.counters                    # for a node's own diagnostics (the recorders)
    MissionClock(self, on_accept=f)          # f(ns) with every accepted /clock [ns]

Every /clock is checked, in order: the reader keeps CLOCK_DEPTH messages (a best-effort
reader's own depth: nothing changes for the writer; rclpy's depth 1 kept only the latest of what
came while the node was busy) and ``take()`` drains it. Polled (the default; the player, the
recorders): the executor never wakes the node for /clock (batching.Polled); the node takes before
it reads its clock (each loop tick, each poll; ``now()`` takes first) and its NodeDiagnostics
before every status.
Woken (``polled=False``; the analyzer, the monitor, the Foxglove bridge): each wake takes what
waits. The player publishes a /clock just before each state: polled, the analyzer and the monitor
answered 0.4-0.6 ms later at 1x (median, three alternated bench pairs): that wake readies the
process before its state arrives. They also take before each input, so a state is never checked
against an older clock than the one that came before it.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable

from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.time import Time
from rclpy.time_source import TimeSource
from rosgraph_msgs.msg import Clock as ClockMsg

from reentry_advisory.ros import conversions
from reentry_advisory.ros.batching import Polled, take_more
from reentry_gms.advisory.input_checks import ClockGate

CLOCK_TOPIC = "/clock"  # rclpy's own name (a launch remap of /clock applies to this one too)
CLOCK_DEPTH = 1000  # [messages] the reader's queue (rclpy's: 1): what may come between two takes
CLOCK_QOS = QoSProfile(depth=CLOCK_DEPTH, reliability=ReliabilityPolicy.BEST_EFFORT)


def _is_time_source_subscription(sub) -> bool:
    return isinstance(getattr(sub.callback, "__self__", None), TimeSource)


def detach_rclpy_time_source(node: Node) -> None:
    """Remove rclpy's own /clock subscription of ``node`` (its TimeSource keeps the clock and
    the use_sim_time parameter, and toggles sim time as before). RuntimeError if one remains (an
    rclpy whose TimeSource works differently: the node must not start unshielded)."""
    source = getattr(node, "_time_source", None)  # Jazzy: no public accessor
    if source is not None:
        source.detach_node()
    for sub in [s for s in node.subscriptions if _is_time_source_subscription(s)]:
        node.destroy_subscription(sub)
    if any(_is_time_source_subscription(s) for s in node.subscriptions):
        raise RuntimeError("rclpy's /clock subscription could not be detached")


class MissionClock:
    """A node's validated /clock: counters of what was refused, the latest accepted time."""

    def __init__(
        self,
        node: Node,
        diag=None,
        on_accept: Callable[[int], None] | None = None,
        polled: bool = True,
    ) -> None:
        detach_rclpy_time_source(node)
        self.node = node
        self.gate = ClockGate()
        self.counters: Counter[str] = Counter()
        self.last_problem = ""
        self._diag = diag  # NodeDiagnostics, or None (a recorder reports self.counters itself)
        self._on_accept = on_accept
        self._clock = node.get_clock()
        self.sub = node.create_subscription(
            ClockMsg,
            CLOCK_TOPIC,
            self._on_wake,
            CLOCK_QOS,
            callback_group=Polled() if polled else None,
        )
        if diag is not None:
            diag.before_publish.append(self.take)

    @property
    def latest(self) -> float | None:
        """[s] the latest accepted /clock (None before the first)."""
        return self.gate.latest

    @property
    def tolerance(self) -> float:
        """[s] How far a stamp may lie ahead of this clock (ClockGate.tolerance)."""
        return self.gate.tolerance

    def set_plan_span(self, t0: float, t_end: float) -> None:
        self.gate.set_plan_span(t0, t_end)

    def now(self) -> float | None:
        """[s] The node's mission time once every waiting /clock is taken (None before the first
        accepted one: wall time says nothing about mission time)."""
        self.take()
        return conversions.mission_clock(self.node)

    def take(self) -> None:
        """Every /clock waiting, in order, checked and applied."""
        for msg in take_more(self.sub, CLOCK_DEPTH):
            self._on_clock(msg)

    def _on_wake(self, msg: ClockMsg) -> None:
        self._on_clock(msg)
        self.take()

    def _on_clock(self, msg: ClockMsg) -> None:
        self.counters["clock_received"] += 1
        v = self.gate.check(int(msg.clock.sec), int(msg.clock.nanosec))
        if v.key:
            self.counters[v.key] += 1
            self.last_problem = v.reason
        if self._diag is not None:
            self._diag.count("clock_received")
        if self._diag is not None and v.key:
            if v.accept:
                self._diag.count(v.key)
            else:
                self._diag.problem(v.key, v.reason)
        if v.accept:
            ns = int(msg.clock.sec) * 1_000_000_000 + int(msg.clock.nanosec)
            self._clock.set_ros_time_override(
                Time(nanoseconds=ns, clock_type=self._clock.clock_type)
            )
            if self._on_accept is not None:
                self._on_accept(ns)

    @property
    def rejected(self) -> int:
        """How many /clock messages were refused."""
        return sum(n for k, n in self.counters.items() if k.startswith("rejected_"))
