"""bag_replay: republishes an MCAP recording on its topics (the "MCAP replay of the reentry").

The recording is input from outside: it is read through once and checked before anything is
published (mcap_bag.open_bag: CRCs, record and message size limits, schemas, the bag folder), and
its message types are resolved through the ament index only (interface_types), never imported
by the name the bag gives.

Messages go out byte for byte (serialized CDR) in log-time order, paced by their recorded log
times divided by ``rate``. ``/clock`` is republished as recorded, so nodes running with
use_sim_time see the recorded mission time; a bag without ``/clock`` gets one generated from the
log times (as ``ros2 bag play --clock`` does). Latched topics (offered transient-local, e.g.
``/reentry/plan``, ``/rosout``) are published first, every recorded message of them in log-time
order, before the timed stream, so a fresh analyzer has the plan before the first state; their
publishers keep all of them (up to MAX_LATCHED_DEPTH) for late joiners; then the node waits for
``wait_for_subscribers`` matched subscriptions on every replayed non-clock topic, and every
/clock reader in the ROS graph matched (at most ``wait_timeout`` s), and ``start_delay`` s.

Parameters: bag (folder or .mcap), rate (1.0), topics (empty: all), exclude_topics, loop (false),
wait_for_subscribers (0), wait_timeout [s] (10), start_delay [s] (0), exit_at_end (true),
linger [s] (1: keep the publishers alive after the end so reliable readers get the tail).
"""

from __future__ import annotations

import sys
import time

from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import QosDurability, QosReliability
from rosgraph_msgs.msg import Clock as ClockMsg

from reentry_advisory.bag.interface_types import message_class
from reentry_advisory.bag.mcap_bag import BagMessage, BagReader, TopicInfo, open_bag
from reentry_advisory.ros import parameters, qos
from reentry_advisory.ros.names import relative_name
from reentry_advisory.ros.readiness import readers_matched
from reentry_advisory.ros.suite_node import SuiteNode
from reentry_gms.errors import InputError

# A transient-local topic's publisher keeps this many of its messages for late joiners at most.
MAX_LATCHED_DEPTH = 10_000


def replay_qos(info: TopicInfo) -> QoSProfile:
    """Publisher QoS from the recorded offered profile: its reliability/durability, deep queue.
    A stream keeps qos.STREAM's depth of unacknowledged samples (with 1000, a starved reader lost
    the overwritten ones: tests/ros/test_recording.py, the stopped reader). A transient-local
    topic keeps every message the recording holds of it (at most MAX_LATCHED_DEPTH), so a
    late-joining reader gets all of them, not only the last."""
    offered = info.offered_qos[0] if info.offered_qos else None
    if info.name == "/clock":
        base = qos.CLOCK
    elif offered is None:
        base = qos.STREAM
    else:
        base = QoSProfile(
            depth=1,
            reliability=(
                ReliabilityPolicy.BEST_EFFORT
                if offered.reliability == QosReliability.BEST_EFFORT
                else ReliabilityPolicy.RELIABLE
            ),
            durability=(
                DurabilityPolicy.TRANSIENT_LOCAL
                if offered.durability == QosDurability.TRANSIENT_LOCAL
                else DurabilityPolicy.VOLATILE
            ),
        )
    latched = base.durability == DurabilityPolicy.TRANSIENT_LOCAL
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=min(max(info.message_count, 1), MAX_LATCHED_DEPTH) if latched else qos.STREAM.depth,
        reliability=base.reliability,
        durability=base.durability,
    )


RO = {"read_only": True}  # read once at start
Spec = parameters.Spec
PARAMETERS = {
    "bag": Spec("", "the recording: a bag folder or an .mcap file", **RO),
    "rate": Spec(1.0, "[-] replay speed (1 = as recorded)", (0.001, 10000.0), **RO),
    "topics": Spec([""], "topics replayed ([''] = all in the recording)", **RO),
    "exclude_topics": Spec([""], "topics not replayed", **RO),
    "loop": Spec(False, "start again at the end", **RO),
    "wait_for_subscribers": Spec(
        0, "[subscribers] hold the first message until this many match each topic", (0, 1000), **RO
    ),
    "wait_timeout": Spec(10.0, "[s wall] at most this long for them", (0.0, 86400.0), **RO),
    "start_delay": Spec(0.0, "[s wall] before the first message", (0.0, 86400.0), **RO),
    "exit_at_end": Spec(True, "exit 0 after the last message", **RO),
    "linger": Spec(
        1.0, "[s wall] stay after the end (latched topics reach late readers)", (0.0, 86400.0), **RO
    ),  # fmt: skip
}


class BagReplay(SuiteNode):
    def __init__(self) -> None:
        super().__init__("bag_replay")
        p = parameters.declare(self, PARAMETERS)
        path = p["bag"]
        if not path:
            raise InputError("parameter bag: no recording given")
        self.rate = p["rate"]
        self.bag: BagReader = open_bag(path)
        wanted = [t for t in p["topics"] if t] or list(self.bag.topics)
        excluded = {t for t in p["exclude_topics"] if t}
        unknown = [t for t in wanted if t not in self.bag.topics]
        if unknown:
            raise InputError(
                f"{self.bag.mcap_path}: no topic {', '.join(unknown)} in the recording"
            )
        self.topics = [t for t in wanted if t not in excluded]
        self.loop = p["loop"]
        self.exit_at_end = p["exit_at_end"]
        self.linger = p["linger"]
        self.ack_timeout = 10.0  # [s] at exit, per topic (see _tick's "done")
        self.wait_for = p["wait_for_subscribers"]
        self.wait_timeout = p["wait_timeout"]
        self.start_delay = p["start_delay"]

        self.pubs = {}
        self.latched: list[str] = []
        for t in self.topics:
            info = self.bag.topics[t]
            profile = replay_qos(info)
            self.pubs[t] = self.create_publisher(
                message_class(info.type), relative_name(t), profile
            )
            if profile.durability == DurabilityPolicy.TRANSIENT_LOCAL:
                self.latched.append(t)
        self.generate_clock = "/clock" not in self.bag.topics
        if self.generate_clock:
            self.clock_pub = self.create_publisher(ClockMsg, "clock", qos.CLOCK)
        self.published = dict.fromkeys(self.topics, 0)
        self.state = "waiting"
        self.t_wait = time.monotonic()
        self._pending: BagMessage | None = None
        self._last_clock_ns = -(10**18)
        self._publish_latched()
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.timer = self.create_timer(0.005, self._tick, clock=self._steady)
        n = sum(self.bag.counts.get(t, 0) for t in self.topics)
        self.get_logger().info(
            f"replaying {n} messages on {len(self.topics)} topics from {self.bag.mcap_path} "
            f"at rate {self.rate:g}"
        )

    # ---- playback -------------------------------------------------------------------------------
    def _publish_latched(self) -> None:
        """Latched topics go out first: every recorded message, in log-time order (they are the
        state a reader needs before the stream, e.g. the plan, not paced with it); the
        publisher's depth holds them all for late joiners (beyond MAX_LATCHED_DEPTH only the
        last ones, said in one warning)."""
        if not self.latched:
            return
        for t in self.latched:
            n = self.bag.counts.get(t, 0)
            if n > MAX_LATCHED_DEPTH:
                self.get_logger().warning(
                    f"{t}: {n} transient-local messages; all are republished, a reader that "
                    f"joins later gets the last {MAX_LATCHED_DEPTH} only"
                )
        for m in self.bag.messages(self.latched):
            self.pubs[m.topic].publish(m.data)
            self.published[m.topic] += 1

    def _start(self) -> None:
        timed = [t for t in self.topics if t not in self.latched]
        self._iter = self.bag.messages(timed)
        self._pending = next(self._iter, None)
        self.t0_log = self._pending.log_time_ns if self._pending else 0
        self.t0_wall = time.monotonic()
        self.state = "playing"

    def _matched(self) -> bool:
        if self.wait_for <= 0:
            return True
        for t, pub in self.pubs.items():
            if t == "/clock":
                # every /clock reader the graph knows (sim-time nodes; there may be none) must be
                # matched, or the first recorded times go to nobody: /clock is volatile, a
                # reader matched late misses what was published before (most of it on a busy
                # machine)
                if not readers_matched(self, pub):
                    return False
            elif pub.get_subscription_count() < self.wait_for:
                return False
        return True

    def _tick(self) -> None:
        now = time.monotonic()
        if self.state == "waiting":
            timed_out = now - self.t_wait > self.wait_timeout
            if self._matched() or timed_out:
                if timed_out:
                    self.get_logger().warning("starting without all subscribers matched")
                self.state = "delay"
                self.t_delay = now
            return
        if self.state == "delay":
            if now - self.t_delay >= self.start_delay:
                self._start()
            return
        if self.state == "done":
            if now - self.t_done >= self.linger:
                # Reliable readers (latched ones above all: the plan reaches a late joiner only
                # while this publisher lives) get everything before the process exits.
                for t, pub in self.pubs.items():
                    if not pub.wait_for_all_acked(Duration(seconds=self.ack_timeout)):
                        self.get_logger().warning(f"{t}: not all readers acknowledged")
                total = sum(self.published.values())
                per_topic = ", ".join(f"{t} {n}" for t, n in self.published.items())
                self.get_logger().info(
                    f"end of recording: {total} messages republished ({per_topic})"
                )
                self.timer.cancel()
                if self.exit_at_end:
                    raise SystemExit(0)
            return
        due_ns = self.t0_log + int((now - self.t0_wall) * self.rate * 1e9)
        while self._pending is not None and self._pending.log_time_ns <= due_ns:
            m = self._pending
            if self.generate_clock and m.log_time_ns - self._last_clock_ns >= 10_000_000:
                clock = ClockMsg()
                clock.clock.sec, clock.clock.nanosec = divmod(m.log_time_ns, 1_000_000_000)
                self.clock_pub.publish(clock)
                self._last_clock_ns = m.log_time_ns
            self.pubs[m.topic].publish(m.data)
            self.published[m.topic] += 1
            self._pending = next(self._iter, None)
        if self._pending is None:
            if self.loop:
                self._start()
            else:
                self.state = "done"
                self.t_done = now


def main(args: list[str] | None = None) -> int:
    from reentry_advisory.ros.run import run_node

    return run_node(BagReplay, args)


if __name__ == "__main__":
    sys.exit(main())
