"""mcap_recorder: records every suite topic into a rosbag2-compatible MCAP bag folder.

Raw (serialized CDR) subscriptions, so messages are stored byte for byte as they travelled. A
channel is created at a topic's first message with the QoS its publishers offer (queried from the
ROS graph, as rosbag2 does) and the type hash of the installed type description. Log time is the
reception time rmw reports, publish time the source timestamp. The chunk in progress is finished
and flushed every ``flush_interval`` s; SIGINT/SIGTERM finish the file (summary, rosbag2 metadata
record, metadata.yaml).

An unwritable output folder or a full disk does not stop the node (nor the suite): it logs the
error, publishes it on /diagnostics (level ERROR, with a dropped-message counter) once a second
and keeps spinning.

Parameters: output_path (bag folder, default bags/reentry_advisory), flush_interval [s] (1.0),
topics (default: all suite topics and /rosout), compression (zstd|lz4|none), chunk_size [bytes],
overwrite.

A name in ``topics`` that is not a suite topic is an extra topic: its type comes from the ROS
graph (its publishers, polled every EXTRA_POLL_S until one appears) and it is recorded only if
that type is a message of a known interface package (KNOWN_INTERFACE_PACKAGES) installed in the
ament index (interface_types: nothing is imported by a name the graph gives); otherwise one
warning line and the topic is not recorded (the summary's ``not_recorded`` says why).
"""

from __future__ import annotations

import sys
import time
from collections import Counter
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)

from reentry_advisory.bag.interface_types import UnknownTypeError, message_class
from reentry_advisory.bag.mcap_bag import BagWriter
from reentry_advisory.bag.run_identity import identity as peek_identity
from reentry_advisory.recorders.runtime import (
    CHATTER,
    IDENTITY_TOPICS,
    MAX_BATCH,
    SEQUENCED_TOPICS,
    SUITE_TOPICS,
    recording_qos,
    report_sequences,
    run_recorder,
    sequence_values,
)
from reentry_advisory.ros import parameters, qos
from reentry_advisory.ros.batching import POLL_S, Polled, take_waiting
from reentry_advisory.ros.diagnostics import report_summary
from reentry_advisory.ros.mission_clock import MissionClock
from reentry_advisory.ros.names import relative_name
from reentry_advisory.ros.run_guard import RUN_ID_SPEC
from reentry_advisory.ros.suite_node import SuiteNode
from reentry_gms.advisory.run_identity import RunFilter
from reentry_gms.advisory.sequences import SequenceAudit
from reentry_gms.errors import InputError

COMPRESSIONS = ("zstd", "lz4", "none")  # BagWriter's chunk compressions
# Interface packages whose messages an extra topic may have (data types; not rmw/graph internals
# such as rmw_dds_common or type_description_interfaces). The package must also be installed.
KNOWN_INTERFACE_PACKAGES = frozenset(
    (
        "actionlib_msgs", "builtin_interfaces", "diagnostic_msgs", "geometry_msgs",
        "lifecycle_msgs", "nav_msgs", "rcl_interfaces", "reentry_msgs", "rosgraph_msgs",
        "sensor_msgs", "shape_msgs", "std_msgs", "stereo_msgs", "tf2_msgs", "trajectory_msgs",
        "unique_identifier_msgs", "visualization_msgs",
    )
)  # fmt: skip
EXTRA_POLL_S = 0.5  # [s wall] graph look-up of extra topics not yet subscribed


def extra_topic_type(types: list[str]) -> str:
    """The one accepted message type of an extra topic, from the types its publishers offer;
    UnknownTypeError (one line, why) for anything else."""
    if len(set(types)) != 1:
        raise UnknownTypeError(f"publishers offer {len(set(types))} types ({', '.join(types)})")
    type_name = types[0]
    pkg = type_name.split("/")[0]
    if pkg not in KNOWN_INTERFACE_PACKAGES:
        raise UnknownTypeError(
            f"type {type_name}: {pkg} is not a known interface package "
            f"({', '.join(sorted(KNOWN_INTERFACE_PACKAGES))})"
        )
    return type_name


def _qos_time(d) -> QosTime:
    sec, nsec = divmod(int(d.nanoseconds), 1_000_000_000)
    return QosTime(sec, nsec)


def to_bag_qos(p: QoSProfile) -> Qos:
    """rclpy QoSProfile -> the rosbags Qos stored in offered_qos_profiles."""
    return Qos(
        QosHistory(int(p.history)),
        int(p.depth),
        QosReliability(int(p.reliability)),
        QosDurability(int(p.durability)),
        _qos_time(p.deadline),
        _qos_time(p.lifespan),
        QosLiveliness(int(p.liveliness)),
        _qos_time(p.liveliness_lease_duration),
        bool(p.avoid_ros_namespace_conventions),
    )


def offered_profile(profiles: list[QoSProfile]) -> QoSProfile:
    """A subscription profile every offered one is compatible with (as rosbag2 adapts): reliable
    and transient-local only if all publishers offer that."""
    reliable = all(p.reliability == ReliabilityPolicy.RELIABLE for p in profiles)
    latched = all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in profiles)
    return QoSProfile(
        depth=1000,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def _hash_string(h) -> str:
    """TopicEndpointInfo.topic_type_hash -> "RIHS01_<hex>" (it is a TypeHash or a dict)."""
    if h is None:
        return ""
    if isinstance(h, str):
        return h
    version = getattr(h, "version", None)
    value = getattr(h, "value", None)
    if isinstance(h, dict):
        version, value = h.get("version"), h.get("value")
    if version != 1 or not value:
        return ""
    return "RIHS01_" + bytes(value).hex()


Spec = parameters.Spec
PARAMETERS = {
    "output_path": Spec("bags/reentry_advisory", "the bag folder (rosbag2 layout)", read_only=True),
    "flush_interval": Spec(
        1.0, "[s wall] chunk finished and file flushed this often", (0.001, 3600.0), read_only=True
    ),
    "topics": Spec(
        list(SUITE_TOPICS), "topics recorded (suite topics and any other)", read_only=True
    ),  # fmt: skip
    "compression": Spec("zstd", "chunk compression", choices=COMPRESSIONS, read_only=True),
    "chunk_size": Spec(
        1 << 20,
        "[bytes] uncompressed size of a chunk before it is written",
        (1, 1 << 30),
        read_only=True,
    ),
    "overwrite": Spec(True, "replace a bag already in output_path", read_only=True),
    "summary_file": parameters.SUMMARY_FILE,
    "diagnostics_period_s": parameters.DIAGNOSTICS_PERIOD,
    "test_delay_s": parameters.TEST_DELAY,
    "run_id": RUN_ID_SPEC,
}


class McapRecorder(SuiteNode):
    def __init__(self) -> None:
        super().__init__("mcap_recorder")
        p = parameters.declare(self, PARAMETERS)
        self.output = Path(p["output_path"]).expanduser()
        self.flush_interval = p["flush_interval"]
        chunk_size = p["chunk_size"]
        self.summary_file = p["summary_file"]
        self.test_delay_s = p["test_delay_s"]
        self.hurry = False  # set by run_recorder on a second stop signal
        topics = [str(t) for t in p["topics"]]
        self.received: Counter[str] = Counter()  # per topic, as delivered by DDS
        self.dropped: Counter[str] = Counter()  # received but not written (the file had failed)
        self.on_disk: Counter[str] = Counter()  # per topic, in chunks flushed to the file
        self.runs = RunFilter(p["run_id"])  # another run's messages: counted, not written
        self.audit = SequenceAudit()  # the run's own sequenced messages taken
        self.last_rx = time.monotonic()
        self.error = ""
        self.stopped_at = ""  # where writing stopped, after a failure
        self.finished = False
        self.writer: BagWriter | None = None
        try:
            self.writer = BagWriter(
                self.output,
                flush_interval=self.flush_interval,
                chunk_size=chunk_size,
                compression=p["compression"],
                overwrite=p["overwrite"],
            )
        except (OSError, InputError) as exc:  # InputError: a link planted in the output path
            self._fail(f"cannot open bag {self.output}: {getattr(exc, 'strerror', None) or exc}")

        self.diag_pub = self.create_publisher(DiagnosticArray, "diagnostics", qos.DIAGNOSTICS)
        self.mission = MissionClock(self)  # the node clock from a validated /clock
        self.subs = {}
        self.streams = Polled()  # taken by _poll, never waited on
        self.types: dict[str, tuple[str, QoSProfile]] = {}  # topic -> (type name, default QoS)
        self.pending: list[str] = []  # extra topics not in the graph yet
        self.not_recorded: dict[str, str] = {}  # extra topic -> why
        for topic in dict.fromkeys(topics):
            if topic in SUITE_TOPICS:
                msg_type, type_name, profile = SUITE_TOPICS[topic]
                self._subscribe(topic, relative_name(topic), msg_type, type_name, profile)
            else:
                self.pending.append(topic)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if self.pending:
            self._find_extra_topics()
            self.create_timer(EXTRA_POLL_S, self._find_extra_topics, clock=steady)
        self.create_timer(POLL_S, self._poll, clock=steady)
        self.create_timer(self.flush_interval, self._flush, clock=steady)
        self.create_timer(
            parameters.check_range(
                "parameter diagnostics_period_s",
                p["diagnostics_period_s"],
                0.1,
                3600.0,
                low_open=False,
            ),
            self._publish_diagnostics,
            clock=steady,
        )
        if self.writer is not None:
            self.get_logger().info(
                f"recording {len(self.subs)} topics to {self.writer.mcap_path} "
                f"(flush every {self.flush_interval:g} s)"
                + (f"; waiting for {', '.join(self.pending)} in the graph" if self.pending else "")
            )

    # ---- subscriptions ----------------------------------------------------------------------
    def _subscribe(self, topic, name, msg_type, type_name, profile) -> None:
        self.types[topic] = (type_name, profile)
        self.subs[topic] = self.create_subscription(
            msg_type,
            name,
            lambda _data: None,  # never called: taken by _poll (batching.Polled)
            recording_qos(profile),
            raw=True,
            callback_group=self.streams,
        )

    def _find_extra_topics(self) -> None:
        """Subscribe each extra topic once a publisher shows its type in the graph."""
        for topic in list(self.pending):
            try:
                name = self.resolve_topic_name(topic)
            except Exception as exc:  # noqa: BLE001 (rclpy's InvalidTopicNameException)
                self._refuse(topic, f"not a valid topic name ({exc})")
                continue
            infos = self.get_publishers_info_by_topic(name)
            if not infos:
                continue
            try:
                type_name = extra_topic_type([i.topic_type for i in infos])
                msg_type = message_class(type_name)
            except UnknownTypeError as exc:
                self._refuse(topic, str(exc))
                continue
            self.pending.remove(topic)
            self._subscribe(
                topic, name, msg_type, type_name, offered_profile([i.qos_profile for i in infos])
            )
            self.get_logger().info(f"{topic}: recording ({type_name})")

    def _refuse(self, topic: str, why: str) -> None:
        self.pending.remove(topic)
        self.not_recorded[topic] = why
        self.get_logger().warning(f"{topic}: {why}; not recorded")

    # ---- recording ------------------------------------------------------------------------------
    def _fail(self, message: str) -> None:
        """Stop writing: what was accepted but not yet flushed is lost with the writer."""
        self.error = message
        if self.writer is not None:
            for name, t in self.writer.topics.items():
                self.dropped[name] += t.message_count - self.on_disk[name]
            self.writer.abort()
            self.writer = None
        written = sum(self.on_disk.values())
        self.stopped_at = f"after {written} messages in flushed chunks"
        self.get_logger().error(f"{message}; not recording (the suite keeps running)")

    def _offered_qos(self, topic: str) -> tuple[list[Qos], str]:
        infos = self.get_publishers_info_by_topic(self.subs[topic].topic_name)
        profiles = [to_bag_qos(i.qos_profile) for i in infos]
        hashes = [_hash_string(getattr(i, "topic_type_hash", None)) for i in infos]
        if not profiles:
            profiles = [to_bag_qos(self.types[topic][1])]
        return profiles, next((h for h in hashes if h), "")

    def _poll(self) -> None:
        """Every stream's waiting messages, in order (batching.Polled)."""
        self.mission.take()
        for topic, queued in take_waiting(self.subs, MAX_BATCH).items():
            self._take(topic, queued)

    def _take(self, topic: str, taken: list) -> None:
        for d, i in taken:
            if self.hurry:
                break  # a second stop signal: finish the file now (the rest counts as missing)
            self._record(topic, d, i)
        if topic not in CHATTER:  # status and log chatter never end; the drain waits for data only
            self.last_rx = time.monotonic()

    def _record(self, topic: str, data: bytes, info: dict) -> None:
        self.received[topic] += 1
        if topic in IDENTITY_TOPICS and not self._own(topic, data):
            return
        if self.test_delay_s > 0 and not self.hurry:
            time.sleep(self.test_delay_s)  # test only: a recorder slower than the suite
        if self.writer is None:
            self.dropped[topic] += 1
            return
        accepted = -1
        try:
            if topic not in self.writer.topics:
                profiles, graph_hash = self._offered_qos(topic)
                self.writer.add_topic(
                    topic, self.types[topic][0], profiles, type_hash_=graph_hash or None
                )
            log_ns = int(info.get("received_timestamp") or 0) or time.time_ns()
            pub_ns = int(info.get("source_timestamp") or 0) or log_ns
            flushes, accepted = self.writer.flushes, self.writer.topics[topic].message_count
            self.writer.write(
                topic, data, log_ns, pub_ns, int(info.get("publication_sequence_number") or 0)
            )
            if self.writer.flushes != flushes:
                self._flushed()
        except OSError as exc:
            info = self.writer.topics.get(topic)
            if info is None or info.message_count == accepted:
                self.dropped[topic] += 1  # not taken by the writer
            self._fail(f"writing {self.output} failed: {exc.strerror or exc}")

    def _own(self, topic: str, data: bytes) -> bool:
        """The message (CDR) is of this run (its sequence then audited); another run's, or
        undecodable, is counted. run_id and sequence are read without decoding the message
        (bag/run_identity.py); bytes it cannot read there are decoded whole, as rclpy would."""
        ident = peek_identity(data, SUITE_TOPICS[topic][1])
        if ident is None:
            try:
                m = deserialize_message(data, SUITE_TOPICS[topic][0])
                ident = m.run_id, getattr(m, "sequence", None)
            except Exception:  # noqa: BLE001 (rclpy raises its own types for bad CDR)
                ident = "<undecodable>", None
        if not self.runs.own(topic, ident[0]):
            return False
        if topic in SEQUENCED_TOPICS and ident[1] is not None:
            self.audit.add(topic, ident[1])
        return True

    def _flushed(self) -> None:
        for name, t in self.writer.topics.items():
            self.on_disk[name] = t.message_count

    def _flush(self) -> None:
        self._poll()
        if self.writer is None:
            return
        try:
            self.writer.flush()
            self._flushed()
        except OSError as exc:
            self._fail(f"flushing {self.output} failed: {exc.strerror or exc}")

    def written(self) -> dict[str, int]:
        """Per topic: in the file (flushed chunks; after close, everything accepted)."""
        return {t: self.on_disk[t] for t in self.received}

    def _publish_diagnostics(self) -> None:
        status = DiagnosticStatus()
        status.name = "reentry_advisory: mcap_recorder"
        status.hardware_id = str(self.output)
        accepted = self.writer.message_count if self.writer else sum(self.on_disk.values())
        if self.error:
            status.level = DiagnosticStatus.ERROR
            status.message = f"{self.error}; writing stopped {self.stopped_at}"
        else:
            status.level = DiagnosticStatus.OK
            status.message = f"recording: {accepted} messages"
        status.values = [
            KeyValue(key="output_path", value=str(self.output)),
            KeyValue(key="received", value=str(sum(self.received.values()))),
            KeyValue(key="written", value=str(accepted)),
            KeyValue(key="flushed", value=str(sum(self.on_disk.values()))),
            KeyValue(key="dropped", value=str(sum(self.dropped.values()))),
            KeyValue(key="foreign", value=self.runs.describe()),
        ]
        status.values += [
            KeyValue(key=f"received {t}", value=str(n)) for t, n in self.received.items()
        ]
        status.values += [KeyValue(key=k, value=str(n)) for k, n in self.mission.counters.items()]
        status.values += sequence_values(self.audit)
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = [status]
        self.diag_pub.publish(arr)

    def summary(self) -> dict:
        return {
            "file": str(self.writer.mcap_path if self.writer else self.output),
            "finished": self.finished,
            "received": dict(self.received),
            "written": self.written(),
            "dropped": dict(self.dropped),
            "not_recorded": {
                **self.not_recorded,
                **dict.fromkeys(self.pending, "no publisher appeared in the ROS graph"),
            },
            "error": self.error,
            "stopped_at": self.stopped_at,
            "run_id": self.runs.run_id,
            "foreign": dict(self.runs.foreign),
            "clock": dict(self.mission.counters),
            "sequences": self.audit.counts(),
        }

    def close(self) -> None:
        """Finish the bag (called by run_recorder on shutdown) and report what it holds."""
        self.mission.take()
        if self.writer is not None:
            try:
                s = self.writer.close()
                self.on_disk = Counter(s.counts)  # everything accepted is in the file now
                self.finished = True
                self.get_logger().info(
                    f"wrote {s.message_count} messages on {len(s.counts)} topics to {s.mcap_path}"
                )
            except OSError as exc:
                self.writer.abort()
                self.error = f"finishing {self.output} failed: {exc.strerror or exc}"
                self.stopped_at = f"after {sum(self.on_disk.values())} messages flushed"
                self.get_logger().error(self.error)
            self.writer = None
        report_sequences(self, self.audit)
        report_summary(self, self.summary(), self.summary_file)


def main(args: list[str] | None = None) -> int:
    return run_recorder(McapRecorder, args)


if __name__ == "__main__":
    sys.exit(main())
