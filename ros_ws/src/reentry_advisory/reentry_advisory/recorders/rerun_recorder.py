"""rerun_recorder: the suite's topics logged headless into a Rerun recording (.rrd) for review.

Subscribes /reentry/stability, /reentry/modes, /reentry/handling_qualities,
/reentry/flight_state, /reentry/plan (latched: the planned ground track), /diagnostics and
/rosout (every node's log lines, in the advisory text log as ``[node] message`` at their level,
at the mission time of the latest advisory; counted under /recorder/rosout like the streams) and
hands each message, converted, to the core's ``reentry_gms.review.recording.ReviewRecording``
(views and blueprint there), with its ROS reception time (rmw ``received_timestamp``, the clock
of the bag's log time) for the .rrd's ``log_time`` timeline.
SIGINT/SIGTERM finish the file (footer written). An unwritable output is logged and reported on
/diagnostics; the node keeps running.

Nothing is dropped for being late: the reader queues are deep (recording_qos), and a timer takes
what waits in them every POLL_S, in batches (``batching.Polled``: the executor never wakes for a
stream message), logged in mission-time order (``in_mission_order``: every view moves forward
together); a recorder that fell behind finishes after the player (it is a listener).
A malformed message (non-finite time, xi or valid P, window arrays of unequal length) is counted
(``malformed <topic>``) and dropped, never logged and never a crash. Every message logged is also
marked under ``/recorder/<topic>`` (its sequence number against mission time, not in any view):
the launcher counts those rows in the file to prove what the .rrd holds.

Parameters: output_path (default bags/reentry_advisory.rrd), recording_id ("" = a fresh UUID per
run, so two runs opened together stay two recordings), cockpit_period_s (1.0: cockpit
bars/readout once per mission second; 0 = every step), cockpit_p_ref (0.5: the bar graph's base
P, bars are P - cockpit_p_ref; 0 <= value < 1.25, else exit 2), flush_interval [s wall] (1.0:
buffered series are sent to the file at least this often), summary_file (JSON counts at exit),
diagnostics_period_s [s wall], test_delay_s (tests only: extra seconds per message),
test_start_delay_s (tests only: extra seconds between opening the file and subscribing),
live_url ('': none; a ``rerun+http://127.0.0.1:PORT/proxy`` URL streams the same recording,
blueprint included, to a Rerun server/web viewer as well: ``reentry-advisory launch --view``).
Like mcap_recorder, the first SIGINT/SIGTERM drains what is queued, then finishes the file.
"""

from __future__ import annotations

import collections
import dataclasses
import math
import sys
import time
import uuid
from collections import Counter
from pathlib import Path

import numpy as np
import rerun as rr
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import Log
from rclpy.clock import Clock, ClockType
from reentry_msgs.msg import (
    FlightState,
    HandlingQualities,
    ModalState,
    StabilityAdvisory,
    TrajectoryPlan,
)

from reentry_advisory.recorders.runtime import (
    MAX_BATCH,
    SEQUENCED_TOPICS,
    recording_qos,
    report_sequences,
    run_recorder,
    sequence_values,
)
from reentry_advisory.ros import conversions, parameters, qos
from reentry_advisory.ros.batching import POLL_S, Polled, in_mission_order, take_waiting
from reentry_advisory.ros.diagnostics import level_value, report_summary
from reentry_advisory.ros.mission_clock import MissionClock
from reentry_advisory.ros.names import relative_name
from reentry_advisory.ros.readiness import SUBSCRIBED_TO
from reentry_advisory.ros.run_guard import RUN_ID_SPEC
from reentry_advisory.ros.suite_node import SuiteNode
from reentry_gms.advisory import input_checks as checks
from reentry_gms.advisory.bar_graph import P_RANGE, P_REF, check_p_ref
from reentry_gms.advisory.liveness import STALL_RANGE_S, STALL_S, overdue
from reentry_gms.advisory.run_identity import RunFilter
from reentry_gms.advisory.sequences import SequenceAudit
from reentry_gms.errors import InputError
from reentry_gms.io.trajectory_file import check_trajectory
from reentry_gms.review.recording import ReviewRecording
from reentry_gms.review.steps import (
    AdvisoryStep,
    FlightStep,
    HqRegion,
    HqStep,
    ModeRoots,
    ModesStep,
)


def received_ns(info) -> int | None:
    """The rmw reception time [ns since epoch] of a message (None when rmw gives none)."""
    ns = int((info or {}).get("received_timestamp") or 0)
    return ns or None


def advisory_step(m: StabilityAdvisory, log_time_ns: int | None = None) -> AdvisoryStep:
    return AdvisoryStep(
        mission_time=float(m.mission_time),
        xi=float(m.xi),
        p=float(m.p),
        valid=bool(m.valid),
        window_time=np.asarray(m.window_time, dtype=float),
        window_p=np.asarray(m.window_p, dtype=float),
        window_valid=np.asarray(m.window_valid, dtype=bool),
        invalid_reason=str(m.invalid_reason),
        turning_point=bool(m.turning_point),
        aero_extrapolated=bool(m.aero_extrapolated),
        log_time_ns=log_time_ns,
        replans=int(getattr(m, "replans", 0)),
        **_band(m),
    )


def _band(m: StabilityAdvisory) -> dict:
    """The dispersion band fields of AdvisoryStep (none without a dispersion)."""
    if not getattr(m, "has_dispersion", False):
        return {}
    peaks = conversions.mode_peaks(m)
    return {
        "band_low": np.asarray(m.window_p_low, dtype=float),
        "band_high": np.asarray(m.window_p_high, dtype=float),
        "band_valid": np.asarray(m.window_band_valid, dtype=bool),
        "level3_probability_ahead": (
            float(m.level3_probability_ahead) if m.level3_probability_ahead_valid else None
        ),
        "level3_probability_ahead_time": (
            float(m.level3_probability_ahead_time) if m.level3_probability_ahead_valid else None
        ),
        "dispersion_draws": int(m.dispersion_draws),
        "level3_by_mode": None if peaks is None else peaks.as_dict(),
    }


def modes_step(m: ModalState, log_time_ns: int | None = None) -> ModesStep:
    modes = [
        ModeRoots(
            mode.name,
            np.asarray(mode.roots_real, dtype=float)
            + 1j * np.asarray(mode.roots_imag, dtype=float),
            int(mode.level),
        )
        for mode in m.modes
    ]
    return ModesStep(float(m.mission_time), float(m.xi), bool(m.valid), modes, log_time_ns)


def hq_step(m: HandlingQualities, log_time_ns: int | None = None) -> HqStep:
    return HqStep(
        mission_time=float(m.mission_time),
        levels={ml.name: int(ml.level) for ml in m.modes},
        level3_or_worse={ml.name: bool(ml.level3_or_worse) for ml in m.modes},
        overall_level=int(m.overall_level),
        overall_level3=bool(m.level3_or_worse),
        reasons={ml.name: str(ml.reason) for ml in m.modes},
        assessed=bool(m.assessed),
        not_assessed_reason=str(m.not_assessed_reason),
        unstable=bool(m.unstable),
        unstable_mode=str(m.unstable_mode),
        verdict=str(m.verdict),
        predicted=[
            HqRegion(
                r.mode,
                int(r.level),
                float(r.start_time),
                float(r.end_time),
                bool(r.open_ended),
                bool(r.predicted),
            )
            for r in m.predicted
        ],  # fmt: skip
        log_time_ns=log_time_ns,
    )


def flight_step(m: FlightState, log_time_ns: int | None = None) -> FlightStep:
    return FlightStep(
        **{f: float(getattr(m, f)) for f in FlightStep.__dataclass_fields__ if f != "log_time_ns"},
        log_time_ns=log_time_ns,
    )


WINDOW_FIELDS = ("window_time", "window_p", "window_valid")
BAND_FIELDS = ("window_p_low", "window_p_high", "window_band_valid")


def advisory_problem(m: StabilityAdvisory) -> str:
    """Why a StabilityAdvisory cannot be logged ('' if it can): the core's checks."""
    fields = WINDOW_FIELDS + (BAND_FIELDS if m.has_dispersion else ())
    window = {f: np.asarray(getattr(m, f)) for f in fields}
    peaks = conversions.mode_peaks(m)
    return checks.advisory_problem(m.mission_time, m.xi, m.valid, m.p, window) or (
        "" if peaks is None else checks.mode_peaks_problem(peaks.prob, peaks.time, peaks.valid)
    )


def modes_problem(m: ModalState) -> str:
    modes = [conversions.MessageFields(x) for x in m.modes]
    return checks.modes_problem(m.mission_time, m.xi, modes)


def hq_problem(m: HandlingQualities) -> str:
    levels = [conversions.MessageFields(x) for x in m.modes]
    predicted = [conversions.MessageFields(r) for r in m.predicted]
    return checks.hq_problem(m.mission_time, int(m.overall_level), levels, predicted)


def flight_problem(m: FlightState) -> str:
    used = [getattr(m, f) for f in FlightStep.__dataclass_fields__ if f != "log_time_ns"]
    return "" if all(math.isfinite(float(v)) for v in used) else "a field is not finite"


def plan_problem(m: TrajectoryPlan) -> str:
    """The nodes' plan checks (lengths, finite, plausible): the ground track is drawn from it."""
    try:
        traj = conversions.plan_trajectory(m)
        check_trajectory("/reentry/plan", traj.data, traj.reference_length)
    except InputError as exc:
        return str(exc)
    return ""


ROSOUT = "/rosout"
MAX_OWED = 20000  # flight states waiting for their advisory, kept for the stale/late marks


Spec = parameters.Spec
PARAMETERS = {
    "output_path": Spec("bags/reentry_advisory.rrd", "the .rrd file", read_only=True),
    "recording_id": Spec("", "Rerun recording id ('' = a fresh UUID)", read_only=True),
    "cockpit_period_s": Spec(
        1.0,
        "[s mission] cockpit bars and readout at most this often (0 = every step)",
        (0.0, 3600.0),
        read_only=True,
    ),
    "cockpit_p_ref": Spec(
        P_REF, "[-] bar graph base: bars show P - cockpit_p_ref", (0.0, P_RANGE[1]), read_only=True
    ),  # fmt: skip
    "flush_interval": Spec(
        1.0,
        "[s wall] buffered series sent to the .rrd this often",
        (0.001, 3600.0),
        read_only=True,
    ),
    "summary_file": parameters.SUMMARY_FILE,
    "stall_timeout_s": Spec(
        STALL_S,
        "[s wall] an advisory this long after its flight state is late; none for this long: stale",
        STALL_RANGE_S,
        read_only=True,
    ),
    "diagnostics_period_s": parameters.DIAGNOSTICS_PERIOD,
    "test_delay_s": parameters.TEST_DELAY,
    "test_start_delay_s": parameters.TEST_START_DELAY,
    "live_url": Spec(
        "", "gRPC URL of a Rerun viewer to stream to as well ('' = none)", read_only=True
    ),  # fmt: skip
    "run_id": RUN_ID_SPEC,
}


class RerunRecorder(SuiteNode):
    TOPICS = SUBSCRIBED_TO["rerun_recorder"]  # what the launch waits for before it plays

    def __init__(self) -> None:
        super().__init__("rerun_recorder")
        p = parameters.declare(self, PARAMETERS)
        self.last_rx = time.monotonic()
        self.output = Path(p["output_path"]).expanduser()
        self.summary_file = p["summary_file"]
        self.test_delay_s = p["test_delay_s"]
        self.hurry = False  # set by run_recorder on a second stop signal
        self.recording_id = p["recording_id"] or str(uuid.uuid4())
        self.review: ReviewRecording | None = None
        self.error = ""
        self.received: Counter[str] = Counter()
        self.logged: Counter[str] = Counter()
        self.malformed: Counter[str] = Counter()
        self.runs = RunFilter(p["run_id"])  # another run's messages: counted, not logged
        self.audit = SequenceAudit()  # the run's own sequenced messages taken
        self.last_problem = ""
        self._marks: dict[str, tuple[list[float], list[int]]] = {
            t: ([], []) for t in (*self.TOPICS, ROSOUT)
        }
        self._t = 0.0
        self._early_logs: list[tuple[str, str, int]] = []  # /rosout lines before any advisory
        self._early_diag: list[tuple[str, int, str]] = []  # /diagnostics before any advisory
        self.cockpit_period_s = p["cockpit_period_s"]
        self.stall_s = p["stall_timeout_s"]
        # flight states not answered yet: mission time -> reception [ns]; stale/late marks
        self._owed: collections.OrderedDict[float, int] = collections.OrderedDict()
        self._stale = False
        self._last_answered: float | None = None
        self.stale_marks = self.late_answers = 0
        p_ref = check_p_ref(p["cockpit_p_ref"])  # InputError: exit 2
        try:
            self.review = ReviewRecording(
                self.output,
                recording_id=self.recording_id,
                cockpit_period_s=self.cockpit_period_s,
                p_ref=p_ref,
                live_url=p["live_url"] or None,
            )
        except Exception as exc:  # noqa: BLE001 (rerun raises its own types for I/O errors)
            self.error = f"cannot open {self.output}: {exc}"
            self.get_logger().error(f"{self.error}; not recording (the suite keeps running)")
        if p["test_start_delay_s"] > 0:
            time.sleep(p["test_start_delay_s"])  # test only: a slow start, file open, no reader
        deep = recording_qos(qos.STREAM)
        handlers = (
            (FlightState, flight_problem, self._log_flight),
            (StabilityAdvisory, advisory_problem, self._log_stability),
            (ModalState, modes_problem, self._log_modes),
            (HandlingQualities, hq_problem, self._log_hq),
        )
        polled = Polled()
        self.subs = {}
        self._handlers = {}
        for topic, (msg_type, check, log) in zip(self.TOPICS, handlers, strict=True):
            self._handlers[topic] = (check, log)
            self.subs[topic] = self.create_subscription(
                msg_type,
                relative_name(topic),  # a recorder in a namespace records that namespace's suite
                lambda _m: None,  # never called: taken by _poll (batching.Polled)
                deep,
                callback_group=polled,
            )
        self.create_subscription(TrajectoryPlan, "reentry/plan", self._on_plan, qos.LATCHED)
        self.create_subscription(DiagnosticArray, "diagnostics", self._on_diag, qos.DIAGNOSTICS)
        self.create_subscription(Log, ROSOUT, self._on_rosout, qos.ROSOUT)  # global, as rcl's
        self.diag_pub = self.create_publisher(DiagnosticArray, "diagnostics", qos.DIAGNOSTICS)
        self.mission = MissionClock(self)  # the node clock from a validated /clock
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(
            p["diagnostics_period_s"],
            self._publish_diagnostics,
            clock=steady,
        )
        self.create_timer(POLL_S, self._poll, clock=steady)
        self.create_timer(p["flush_interval"], self._flush, clock=steady)
        if self.review is not None:
            self.get_logger().info(
                f"logging the review to {self.output} (recording_id {self.recording_id})"
            )

    def _flush(self) -> None:
        self._poll()
        if not self.review:
            return
        rec = self.review.rec
        for topic, (ts, seqs) in self._marks.items():
            if ts:
                rec.send_columns(
                    f"recorder{topic}",
                    indexes=[rr.TimeColumn("mission_time", duration=np.asarray(ts))],
                    columns=rr.Scalars.columns(scalars=np.asarray(seqs, dtype=float)),
                )
                ts.clear()
                seqs.clear()
        self.review.flush()

    def _poll(self) -> None:
        """Every stream's waiting messages, in mission-time order (batching.Polled,
        in_mission_order): counted, checked and logged."""
        self.mission.take()
        queued = take_waiting(self.subs, MAX_BATCH)
        for topic, m, info in in_mission_order(queued):
            if self.hurry:
                break  # a second stop signal: finish the file now (the rest counts as missing)
            self._take(topic, m, info)
        if queued:
            self.last_rx = time.monotonic()

    def _take(self, topic: str, m, info) -> None:
        check, log = self._handlers[topic]
        self.received[topic] += 1
        if not self.runs.own(topic, m.run_id):
            return
        if topic in SEQUENCED_TOPICS:
            self.audit.add(topic, m.sequence)
        if self.test_delay_s > 0:
            time.sleep(self.test_delay_s)  # test only: a recorder slower than the suite
        problem = check(m)
        if problem:
            self.malformed[topic] += 1
            self.last_problem = f"{topic} {m.sequence}: {problem}"
            return
        if self.review is None:
            return
        log(m, received_ns(info))
        self.logged[topic] += 1
        ts, seqs = self._marks[topic]
        ts.append(float(m.mission_time))
        seqs.append(int(m.sequence))

    def _log_stability(self, m: StabilityAdvisory, ns: int | None) -> None:
        self._t = float(m.mission_time)
        step = advisory_step(m, ns)
        rx = self._owed.pop(self._t, None)
        while self._owed and next(iter(self._owed)) < self._t:  # never answered: not owed now
            self._owed.popitem(last=False)
        if rx is not None and ns is not None and overdue(rx * 1e-9, ns * 1e-9, self.stall_s):
            step = dataclasses.replace(step, late_s=(ns - rx) * 1e-9)
            self.late_answers += 1
        self._stale = step.late_s > 0  # a late answer does not end the stale display
        self._last_answered = self._t
        self.review.log_advisory(step)
        if self._early_logs or self._early_diag:  # only before the first advisory
            self._log_early()

    def _log_modes(self, m: ModalState, ns: int | None) -> None:
        self.review.log_modes(modes_step(m, ns))

    def _log_hq(self, m: HandlingQualities, ns: int | None) -> None:
        self.review.log_hq(hq_step(m, ns))

    def _log_flight(self, m: FlightState, ns: int | None) -> None:
        self.review.log_flight(flight_step(m, ns))
        if ns is None:
            return
        self._owed[float(m.mission_time)] = ns
        while len(self._owed) > MAX_OWED:
            self._owed.popitem(last=False)
        oldest = next(iter(self._owed.values()))
        if not self._stale and overdue(oldest * 1e-9, ns * 1e-9, self.stall_s):
            self._stale = True
            self.stale_marks += 1
            self.review.mark_stale(float(m.mission_time), self._last_answered, (ns - oldest) * 1e-9)

    def _on_plan(self, m: TrajectoryPlan) -> None:
        topic = "/reentry/plan"
        self.received[topic] += 1
        if not self.runs.own(topic, m.run_id):
            return
        problem = plan_problem(m)
        if problem:
            self.malformed[topic] += 1
            self.last_problem = f"{topic}: {problem}"
            return
        if self.review:
            self.review.log_plan(np.asarray(m.latitude), np.asarray(m.longitude))

    def _on_rosout(self, m: Log) -> None:
        self.received[ROSOUT] += 1
        if not self.review:
            return
        self._early_logs.append((m.name, m.msg, level_value(m.level)))
        if self.logged["/reentry/stability"]:  # _t is an advisory's mission time
            self._log_early()

    def _log_early(self) -> None:
        """The log lines and statuses held so far, at the current mission time (what came before
        the first advisory waits for it: mission time 0 would stretch the timeline to T+0)."""
        for name, level, message in self._early_diag:
            self.review.diagnostic(self._t, name, level, message)
        self._early_diag.clear()
        ts, seqs = self._marks[ROSOUT]
        for name, msg, level in self._early_logs:
            self.review.ros_log(self._t, name, msg, level)
            self.logged[ROSOUT] += 1
            ts.append(self._t)
            seqs.append(self.logged[ROSOUT])
        self._early_logs.clear()

    def _on_diag(self, m: DiagnosticArray) -> None:
        """The suite's /diagnostics go to the advisory text log when a status changes level."""
        if not self.review:
            return
        for s in m.status:
            if s.name != "reentry_advisory: rerun_recorder":
                self._early_diag.append((s.name, level_value(s.level), s.message))
        if self.logged["/reentry/stability"]:
            self._log_early()

    def _publish_diagnostics(self) -> None:
        st = DiagnosticStatus(name="reentry_advisory: rerun_recorder", hardware_id=str(self.output))
        bad = sum(self.malformed.values())
        st.level = (
            DiagnosticStatus.ERROR
            if self.error
            else DiagnosticStatus.WARN
            if bad
            else DiagnosticStatus.OK
        )
        st.message = self.error or (
            f"logging: {self.logged['/reentry/stability']} advisory steps"
            + (f"; {bad} malformed dropped, last: {self.last_problem}" if bad else "")
        )
        st.values = [KeyValue(key=f"received {t}", value=str(n)) for t, n in self.received.items()]
        st.values += [KeyValue(key=f"logged {t}", value=str(n)) for t, n in self.logged.items()]
        st.values += [
            KeyValue(key=f"malformed {t}", value=str(n)) for t, n in self.malformed.items()
        ]
        st.values += [KeyValue(key=k, value=str(n)) for k, n in self.mission.counters.items()]
        st.values.append(KeyValue(key="foreign", value=self.runs.describe()))
        st.values += sequence_values(self.audit)
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(arr)

    def summary(self) -> dict:
        return {
            "file": str(self.output),
            "recording_id": self.recording_id,
            "received": dict(self.received),
            "written": dict(self.logged),
            "malformed": dict(self.malformed),
            "run_id": self.runs.run_id,
            "foreign": dict(self.runs.foreign),
            "cockpit_frames": self.review.cockpit_updates if self.review else 0,
            "stale_marks": self.stale_marks,
            "late_answers": self.late_answers,
            "cockpit_period_s": self.cockpit_period_s,
            "compaction": self.review.compaction if self.review else {},
            "error": self.error,
            "clock": dict(self.mission.counters),
            "sequences": self.audit.counts(),
        }

    def close(self) -> None:
        self.mission.take()
        if self.review is not None:
            try:
                self._log_early()  # lines and statuses still waiting for a first advisory
                self._flush()
                self.review.close()
            except Exception as exc:  # noqa: BLE001 (rerun's I/O errors: report, do not crash)
                self.error = f"finishing {self.output} failed: {exc}"
            self.get_logger().info(
                f"wrote {self.output}: " + ", ".join(f"{v} {k}" for k, v in self.logged.items())
            )
        report_sequences(self, self.audit)
        report_summary(self, self.summary(), self.summary_file)
        self.review = None


def main(args: list[str] | None = None) -> int:
    return run_recorder(RerunRecorder, args)


if __name__ == "__main__":
    sys.exit(main())
