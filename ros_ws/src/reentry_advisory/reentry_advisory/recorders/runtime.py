"""What the suite's recorders share: the topics they record, the QoS they subscribe with and
their process main, which drains what is queued before the file is finished.

mcap_recorder, rerun_recorder and foxglove_bridge run on it.
"""

from __future__ import annotations

import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, KeyValue
from rcl_interfaces.msg import Log
from rclpy.exceptions import ParameterException
from rclpy.qos import QoSProfile
from reentry_msgs.msg import (
    FlightState,
    HandlingQualities,
    ModalState,
    StabilityAdvisory,
    TrajectoryPlan,
)
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import NavSatFix

from reentry_advisory.ros import qos
from reentry_gms.advisory.sequences import SequenceAudit

# topic -> (message class, type name, the suite's QoS profile for it)
SUITE_TOPICS: dict[str, tuple[type, str, QoSProfile]] = {
    "/clock": (ClockMsg, "rosgraph_msgs/msg/Clock", qos.CLOCK),
    "/reentry/plan": (TrajectoryPlan, "reentry_msgs/msg/TrajectoryPlan", qos.LATCHED),
    "/reentry/flight_state": (FlightState, "reentry_msgs/msg/FlightState", qos.STREAM),
    "/reentry/stability": (StabilityAdvisory, "reentry_msgs/msg/StabilityAdvisory", qos.STREAM),
    "/reentry/modes": (ModalState, "reentry_msgs/msg/ModalState", qos.STREAM),
    "/reentry/handling_qualities": (
        HandlingQualities,
        "reentry_msgs/msg/HandlingQualities",
        qos.STREAM,
    ),
    "/diagnostics": (DiagnosticArray, "diagnostic_msgs/msg/DiagnosticArray", qos.DIAGNOSTICS),
    "/reentry/fix": (NavSatFix, "sensor_msgs/msg/NavSatFix", qos.STREAM),
    # every node's log (the rclpy logger publishes there; global, also for a namespaced suite)
    "/rosout": (Log, "rcl_interfaces/msg/Log", qos.ROSOUT),
}
# Topics whose traffic never ends (status, log lines): they do not hold the shutdown drain up.
CHATTER = ("/diagnostics", "/rosout")
# Topics whose messages carry run_id: only the run's own are written (the rest counted as foreign).
IDENTITY_TOPICS = (
    "/reentry/plan",
    "/reentry/flight_state",
    "/reentry/stability",
    "/reentry/modes",
    "/reentry/handling_qualities",
)
# The streams of one message per flight state, each with the state's sequence: a recorder
# audits what it took of them (sequences.SequenceAudit).
SEQUENCED_TOPICS = tuple(t for t in IDENTITY_TOPICS if t != "/reentry/plan")

# Reader-side queue of the recorders: a backlog of up to this many messages per topic waits in
# DDS instead of being overwritten (at 1000 steps per wall second the recorders can lag).
RECORDER_DEPTH = 20000
# Messages taken from one subscription per callback when the recorder has fallen behind.
MAX_BATCH = 200
# Scheduling niceness of the recorder processes (run_recorder).
RECORDER_NICE = 5


def sequence_values(audit: SequenceAudit) -> list[KeyValue]:
    """A recorder's /diagnostics values of its SequenceAudit: messages missing per stream."""
    return [
        KeyValue(key=f"missing {t}", value=str(c["missing"])) for t, c in audit.counts().items()
    ]


def report_sequences(node, audit: SequenceAudit) -> None:
    """At the end of a recording: a warning per stream with messages missing between the
    sequence numbers taken (what a standalone replay or run has no launcher to count)."""
    short = audit.shortfall()
    for line in short:
        node.get_logger().warning(f"sequence gaps: {line} (lost, or never answered)")
    if not short and audit.counts():
        node.get_logger().info(f"sequence numbers without gaps on {', '.join(audit.counts())}")


def recording_qos(p: QoSProfile) -> QoSProfile:
    """The subscription profile: the publisher's reliability/durability, a deep queue."""
    return QoSProfile(
        history=p.history,
        depth=max(int(p.depth), RECORDER_DEPTH),
        reliability=p.reliability,
        durability=p.durability,
    )


def run_recorder(
    factory, args: list[str] | None = None, drain_idle_s: float = 0.5, drain_max_s: float = 30.0
) -> int:
    """Spin a recorder node; on SIGINT/SIGTERM drain first, then finish its file.

    Unlike the suite's run_node, the first signal does not shut the context down at once: the
    node keeps taking what is already queued until no suite data has arrived for
    ``drain_idle_s`` (recording only listens, so a slow recorder has a backlog when the launcher
    stops it last), for at most ``drain_max_s`` (a producer that keeps publishing does not hold
    a Ctrl-C up). A second signal ends the drain. Either way ``node.close()`` finishes the file.
    Returns the exit code (2 for bad input)."""
    import os
    import signal

    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    from reentry_advisory.ros.lifeline import die_with_parent
    from reentry_advisory.ros.run import check_unknown_parameters, init_node_process, print_help
    from reentry_gms.errors import InputError

    die_with_parent()
    # A listener yields the CPU to the live chain (analyzer, monitor): on a starved machine it
    # lags (deep queues, the launcher waits for it) instead of delaying the cockpit advisory.
    try:
        os.nice(RECORDER_NICE)
    except OSError:
        pass
    argv = sys.argv if args is None else args
    if print_help(os.path.basename(argv[0]) if argv else "recorder", factory, argv):
        return 0
    docs = init_node_process(os.path.basename(argv[0]) if argv else "recorder", argv)
    if docs is None:
        return 2
    signals = []
    node, code = None, 0

    def on_signal(num, _frame):
        signals.append(num)
        if len(signals) >= 2 and node is not None:
            node.hurry = True  # a second signal: no test delays, finish the file now

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)
    try:
        node = factory()
        check_unknown_parameters(node, docs)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while not signals:
            executor.spin_once(timeout_sec=0.1)
        drain_end = time.monotonic() + drain_max_s
        while len(signals) < 2 and time.monotonic() - node.last_rx < drain_idle_s:
            if time.monotonic() > drain_end:
                node.get_logger().warning(
                    f"data still arriving {drain_max_s:g} s after the stop signal; "
                    "finishing the file"
                )
                break
            executor.spin_once(timeout_sec=0.05)
    except InputError as exc:
        print(f"[{getattr(factory, '__name__', 'recorder')}] error: {exc}", file=sys.stderr)
        code = exc.exit_code
    except ParameterException as exc:  # a value outside its descriptor's range (run.run_node)
        print(
            f"[{getattr(factory, '__name__', 'recorder')}] error: parameter: {exc}", file=sys.stderr
        )
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 0
    finally:
        if node is not None:
            node.close()
            node.destroy_node()
        rclpy.try_shutdown()
    return code
