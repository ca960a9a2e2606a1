"""/diagnostics for the suite's nodes: one DiagnosticStatus per node with counters, published
periodically on wall time (so a paused replay still reports health) and on demand.

Usage in a node::

    self.diag = NodeDiagnostics(self, period_s=1.0)
    self.diag.count("states_received")
    self.diag.problem("dropped_nonfinite", "flight state 17: speed is nan")  # counted + WARN
    self.diag.set("plan", "1901 samples")
    self.diag.ready()                        # "ready: true" (trajectory_player's wait_for_ready)
    self.diag.extra = lambda: [hq_status, ...]   # more DiagnosticStatus entries per publish

Level of the node's status: ERROR if ``error()`` was called and not cleared, WARN if any problem
was counted since the previous publish, else OK. Every counter is a KeyValue (decimal text), so a
test or the launcher reads them with :func:`status_values`.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from reentry_advisory.ros import qos
from reentry_gms.errors import InputError
from reentry_gms.io import safe_paths

OK = DiagnosticStatus.OK
MIN_PERIOD_S, MAX_PERIOD_S = 0.1, 3600.0  # [s wall] /diagnostics at most 10 Hz per node
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR


def level_value(level: bytes | int) -> int:
    """A message's byte field (DiagnosticStatus.level, Log.level) as an int (rclpy gives byte
    fields as bytes)."""
    return level[0] if isinstance(level, bytes | bytearray) else int(level)


def status_values(status: DiagnosticStatus) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


class NodeDiagnostics:
    """Counters and key values of one node, published as ``<node name>`` on /diagnostics."""

    def __init__(self, node: Node, period_s: float = 1.0, hardware_id: str = "reentry_advisory"):
        if not (math.isfinite(period_s) and MIN_PERIOD_S <= period_s <= MAX_PERIOD_S):
            raise InputError(
                f"parameter diagnostics_period_s {period_s}: must be in "
                f"[{MIN_PERIOD_S:g}, {MAX_PERIOD_S:g}] s (0 would publish without pause)"
            )
        self.node = node
        self.name = node.get_name()
        self.hardware_id = hardware_id
        self.counters: Counter[str] = Counter()
        self.values: dict[str, str] = {}
        self.extra: Callable[[], list[DiagnosticStatus]] | None = None
        self.before_publish: list[Callable[[], None]] = []  # e.g. a polled clock's take
        self._ready_when: Callable[[], bool] | None = None
        self.last_problem = ""
        self._problems_since_publish = 0
        self._error = ""
        self._started = time.monotonic()
        self.period_s = period_s
        self._published_at = self._started
        # Relative: a namespaced suite reports on <ns>/diagnostics (/diagnostics in the root).
        self.pub = node.create_publisher(DiagnosticArray, "diagnostics", qos.DIAGNOSTICS)
        # Wall (steady) time: the nodes run on sim time, which stops while the replay is paused.
        self.timer = node.create_timer(
            period_s, self.publish, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )

    def count(self, key: str, n: int = 1) -> None:
        self.counters[key] += n

    def set(self, key: str, value: object) -> None:
        self.values[key] = (
            value
            if isinstance(value, str)
            else repr(value)
            if isinstance(value, float)
            else str(value)
        )

    def ready(self, when: Callable[[], bool] | None = None) -> None:
        """Report ``ready: true`` from the next status on (the player's wait_for_ready: a node
        whose start-up work is done, e.g. the plan analysed), or from the first status at which
        ``when()`` holds (checked in the executor's thread). Safe to call from any thread."""
        if when is None:
            self.values["ready"] = "true"
        else:
            self._ready_when = when

    def problem(self, key: str, message: str) -> None:
        """Count a bad input or recoverable fault; the next status is WARN with this message."""
        self.counters[key] += 1
        self._problems_since_publish += 1
        self.last_problem = message

    def error(self, message: str) -> None:
        """A persistent fault (status ERROR until clear_error())."""
        self._error = message

    def clear_error(self) -> None:
        self._error = ""

    def status(self) -> DiagnosticStatus:
        s = DiagnosticStatus()
        s.name = self.name
        s.hardware_id = self.hardware_id
        if self._error:
            s.level, s.message = ERROR, self._error
        elif self._problems_since_publish:
            s.level = WARN
            s.message = f"{self._problems_since_publish} bad input(s); last: {self.last_problem}"
        else:
            s.level, s.message = OK, "ok"
        kv = [KeyValue(key=k, value=str(v)) for k, v in sorted(self.counters.items())]
        kv += [KeyValue(key=k, value=v) for k, v in self.values.items()]
        kv.append(KeyValue(key="last_problem", value=self.last_problem))
        kv.append(KeyValue(key="uptime_s", value=f"{time.monotonic() - self._started:.1f}"))
        s.values = kv
        return s

    def heartbeat(self) -> None:
        """Publish now if a period has passed since the last status: called from long work (a
        catch-up batch), so that a node that is working is heard as working. The statuses are
        the supervisor's liveness signal (stall_watch.py); a batch that outlasts the stall
        timeout on a CPU-starved machine was taken for a hung node, killed, and lost its queue."""
        if time.monotonic() - self._published_at >= self.period_s:
            self.publish()

    def publish(self) -> DiagnosticArray:
        for refresh in self.before_publish:
            refresh()
        # Counted before the status is built, so the last message states its own number: the
        # launcher's accounting compares it with the /diagnostics messages of this node recorded.
        self.counters["diagnostics_published"] += 1
        when = self._ready_when
        if when is not None and when():
            self.values["ready"], self._ready_when = "true", None
        msg = DiagnosticArray()
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.status = [self.status()] + (self.extra() if self.extra is not None else [])
        self._problems_since_publish = 0
        self.pub.publish(msg)
        self._published_at = time.monotonic()
        return msg


def write_json(path: Path, doc: dict) -> bool:
    """A node's exit summary as JSON, written atomically (a reader never sees half a file) and
    never through a link (reentry_gms.io.safe_paths).

    A full or unwritable disk is reported on stderr (False), not raised: it must not crash a
    node at shutdown, which would also lose the summary it prints. A planted link is refused
    (UnsafeOutputError, raised)."""
    try:
        safe_paths.write_text(path, json.dumps(doc, indent=2))
    except OSError as exc:
        print(f"error: cannot write {path}: {exc.strerror or exc}", file=sys.stderr, flush=True)
        return False
    return True


SUMMARY_LINE = "summary: "


def report_summary(node, doc: dict, path: str = "") -> None:
    """A node's final counts: one ``summary: {json}`` line through its rclpy logger (console
    ``[INFO] [time] [name]: summary: {...}`` and /rosout; the node's close() runs before the
    context shuts down: run_node and run_recorder install no rclpy signal handler), which the
    launcher reads from the log even when no file can be written; and, if ``path``, the same
    as JSON. ``cpu_s``: the process' CPU time so far (user + system, all threads) [s], from which
    the launcher states what a flight state costs each node."""
    doc = {**doc, "cpu_s": round(time.process_time(), 3)}
    node.get_logger().info(f"{SUMMARY_LINE}{json.dumps(doc)}")
    if path:
        write_json(Path(path), doc)
