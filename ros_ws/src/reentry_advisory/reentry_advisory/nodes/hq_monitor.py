"""hq_monitor: handling-quality Levels (MIL-F-8785C Class III Cat B), debounced Level-3-or-worse
regions now, and the regions predicted ahead from the plan.

Subscribes ``/reentry/modes`` (qos.STREAM: per-mode Level computed by the core in gms_analyzer)
and ``/reentry/plan`` (qos.LATCHED). (Not /reentry/stability: the P minimum of the summary is the
analyzer's; one stream less keeps the monitor ahead of the analyzer at 100x.) Publishes one
``/reentry/handling_qualities`` per modes message and its verdicts on ``/diagnostics``.

The logic is the core's ``reentry_gms.advisory.hq_regions``: debounced regions (parameter
``debounce_s``, mission seconds, default in config/advisory.yaml; with 0 the regions are exactly the
batch analysis' ``level3_or_worse_intervals``) and, from the plan analysed once on receipt
(``model.analyze(plan)``, worker thread), ``predicted``: per mode and "overall" the first plan
interval that ends after now and starts within ``look_ahead_s``. Stamps and sequences pass the
core's ``input_checks.StampGate`` (duplicate and older stamps dropped, sequence 0 a new epoch).

With ``dispersion_summary`` (a `reentry-gms dispersion` summary.json of the plan) each
message also says how likely Level 3 or worse is within ``look_ahead_s`` given the aero and
mass-property uncertainty: the largest fraction of the dispersion's draws with overall Level 3
or worse over now .. now + look_ahead_s and when it is reached (``level3_probability_ahead``,
``..._time``); /diagnostics adds it to the verdict line. The Level and regions above stay the
nominal model's: the probability informs, it does not change a Level.

At exit (SIGINT/SIGTERM) the monitor logs a summary and writes it as JSON to ``summary_file``
(if set): the Level-3-or-worse regions per mode and its message counts.
"""

from __future__ import annotations

import math
import sys
import threading

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from reentry_msgs.msg import (
    HandlingQualities,
    ModalState,
    TrajectoryPlan,
)

from reentry_advisory.ros import conversions, parameters, qos, standby
from reentry_advisory.ros.batching import deep_stream, take_more
from reentry_advisory.ros.diagnostics import OK, WARN, NodeDiagnostics, report_summary
from reentry_advisory.ros.mission_clock import MissionClock
from reentry_advisory.ros.plan_intake import take_plan
from reentry_advisory.ros.readiness import WritersMatched
from reentry_advisory.ros.run_guard import RUN_ID_SPEC, RunGuard
from reentry_advisory.ros.suite_node import SuiteNode
from reentry_gms.advisory.dispersion_band import DispersionBand, ModePeaks, level3_ahead_text
from reentry_gms.advisory.hq_regions import (
    MODE_NAMES,
    OVERALL,
    LiveRegions,
    PlanRegions,
    plan_regions,
)
from reentry_gms.advisory.input_checks import StampGate, modes_problem, roots_problem
from reentry_gms.io.trajectory_file import Trajectory
from reentry_gms.stability.model import DEFAULT_MODEL, MODELS
from reentry_gms.stability.verdict import StabilityVerdict, verdict_of_eigenvalues

MAX_BATCH = 200  # messages taken per callback when the monitor has fallen behind


RO = {"read_only": True}  # read once at start: a change at runtime could not take effect
Spec = parameters.Spec
PARAMETERS = {
    "debounce_s": Spec(1.0, "[s] a Level-3-or-worse change needs this long", (0.0, 3600.0), **RO),
    "look_ahead_s": Spec(60.0, "[s] predicted regions within this horizon", (0.0, 3600.0), **RO),
    "summary_file": parameters.SUMMARY_FILE,
    "queue_depth": Spec(10000, "[messages] modes reader queue", (1, 1000000), **RO),
    "diagnostics_period_s": parameters.DIAGNOSTICS_PERIOD,
    "model": Spec(
        DEFAULT_MODEL,
        "stability model: sixdof, consistent, thesis (docs/stability.md)",
        choices=MODELS,
        **RO,
    ),
    "dispersion_summary": Spec(
        "",
        "summary.json of `reentry-gms dispersion` of the plan: P(Level >= 3) ahead ('' = none)",
        **RO,
    ),
    "run_id": RUN_ID_SPEC,
    "wait_for_subscribed": parameters.WAIT_FOR_SUBSCRIBED,  # before it reports ready
}


class HqMonitor(SuiteNode):
    # A warm standby (standby.py) builds the models before it is promoted.
    prepare = staticmethod(standby.prepare_stability_models)

    def __init__(self) -> None:
        super().__init__("hq_monitor")
        p = parameters.declare(self, PARAMETERS)
        self.debounce = p["debounce_s"]
        self.horizon = p["look_ahead_s"]
        self.summary_file = p["summary_file"]

        from reentry_gms.stability.handling_qualities import include_phugoid_in_overall

        self.model = standby.stability_model(p["model"])
        # InputError (one line, exit 2) for a bad summary or one of another model
        self.band_file = DispersionBand.for_model(p["dispersion_summary"], self.model.model_name)
        self.band: DispersionBand | None = None  # applied while the plan is the one dispersed
        self.level3_ahead = (float("nan"), float("nan"))  # the last (probability, time)
        self.level3_modes: dict[str, tuple[float, float]] = {}  # the same per mode
        self.regions = LiveRegions(self.debounce, include_phugoid_in_overall(self.model.spec))
        self.trackers = self.regions.trackers
        self.levels: dict[str, int] = dict.fromkeys(MODE_NAMES, 0)
        self.reasons: dict[str, str] = dict.fromkeys(MODE_NAMES, "")
        self.plan_regions: PlanRegions | None = None
        self._plan_generation = 0
        self.gate = StampGate()
        self.last_time = 0.0
        self.handled = 0
        self.verdict: StabilityVerdict | None = None

        self.diag = NodeDiagnostics(self, p["diagnostics_period_s"])
        self.diag.extra = self._verdicts
        # /clock validated; woken: its wake readies the process for the state (mission_clock.py)
        self.mission = MissionClock(self, self.diag, polled=False)
        self.runs = RunGuard(self, self.diag, p["run_id"])
        self.diag.set("model", f"{self.model.model_name}; aero: {self.model.aero_method}")
        self.diag.set("dispersion", self.band_file.describe() if self.band_file else "none")
        self.hq_pub = self.create_publisher(
            HandlingQualities, "reentry/handling_qualities", qos.STREAM
        )
        # ready once the plan is analysed and a first answer would reach every reader
        self._writers = WritersMatched(self, [self.hq_pub], p["wait_for_subscribed"])
        self.create_subscription(TrajectoryPlan, "reentry/plan", self._on_plan, qos.LATCHED)
        self.modes_sub = self.create_subscription(
            ModalState,
            "reentry/modes",
            self._on_modes,
            deep_stream(p["queue_depth"]),
        )
        self.get_logger().info(
            f"ready: debounce {self.debounce:g} s, look-ahead {self.horizon:g} s"
        )

    # ---- plan ---------------------------------------------------------------------------------
    def _on_plan(self, msg: TrajectoryPlan, info: dict) -> None:
        traj = take_plan(self, msg, info)
        if traj is None:
            return
        self._plan_generation += 1
        threading.Thread(
            target=self._analyse_plan, args=(traj, self._plan_generation), daemon=True
        ).start()

    def _analyse_plan(self, traj: Trajectory, generation: int) -> None:
        try:
            regions = plan_regions(self.model.analyze(traj))
        except Exception as exc:
            self.diag.error(f"plan analysis failed: {exc}")
            self.get_logger().error(f"plan analysis failed: {exc}")
            return
        if generation == self._plan_generation:
            self.plan_regions = regions
            n = regions.count()
            self.diag.set("plan", f"analysed: {n} Level-3-or-worse interval(s)")
            self.diag.ready(when=self._writers)
            self.get_logger().info(f"plan analysed: {n} Level-3-or-worse interval(s)")

    # ---- inputs -------------------------------------------------------------------------------
    def _on_modes(self, msg: ModalState) -> None:
        # Take what is queued in one go (see batching.py): same order, fewer executor wake-ups.
        self.diag.count("wakes")  # executor callbacks: a run's CPU per state follows them
        for m in (msg, *take_more(self.modes_sub, MAX_BATCH - 1)):
            self._handle_modes(m)
            self.diag.heartbeat()  # a long batch is heard as work (NodeDiagnostics.heartbeat)

    def _handle_modes(self, msg: ModalState) -> None:
        if not self.runs.own("/reentry/modes", msg.run_id):
            return
        self.diag.count("modes_received")
        modes = [conversions.MessageFields(m) for m in msg.modes]
        stamp = conversions.seconds(msg.header.stamp)
        problem = modes_problem(msg.mission_time, msg.xi, modes, stamp) or roots_problem(
            msg.root_modes, msg.all_roots_real, msg.all_roots_imag
        )
        if problem:  # malformed: counted and dropped, nothing published
            self.diag.problem("dropped_malformed", f"modes {msg.sequence}: {problem}")
            return
        first = self.gate.last_stamp is None
        clock = self.mission.now()  # with every /clock that came before this input
        verdict = self.gate.check(stamp, msg.sequence, clock, self.mission.tolerance)
        if not verdict.accept:
            self.diag.problem(verdict.key, f"modes {msg.sequence}: {verdict.reason}")
            return
        if verdict.epoch:
            if not first:
                self.diag.count("epochs")
            self.regions.close()
        t = float(msg.mission_time)  # validated finite
        self.last_time = t

        self.levels = dict.fromkeys(MODE_NAMES, 0)
        self.reasons = dict.fromkeys(MODE_NAMES, "not assessed")
        verdict = None
        if msg.valid:
            for m in msg.modes:  # validated: known names, Levels 0..4
                self.levels[m.name] = int(m.level)
                self.reasons[m.name] = _describe(m) if msg.hq_assessed else msg.hq_reason
            names, roots = conversions.named_roots(msg)
            verdict = verdict_of_eigenvalues(roots, names)
        else:
            self.diag.count("modes_invalid")
        self.verdict = verdict
        overall = self.regions.update(t, self.levels)
        levels = [
            conversions.mode_level_msg(n, lv, self.reasons[n], self.trackers.get(n))
            for n, lv in self.levels.items()
        ]
        ahead = None if self.plan_regions is None else self.plan_regions.ahead(t, self.horizon)
        self.hq_pub.publish(
            conversions.handling_qualities_msg(
                msg, levels, overall, self.trackers[OVERALL], ahead, self._level3_ahead(t), verdict
            )
        )
        self.handled += 1
        self.diag.count("published")
        self.diag.set("last_sequence", msg.sequence)
        self.diag.set("last_mission_time", t)

    def _level3_ahead(self, t: float) -> tuple[int, float, float, ModePeaks] | None:
        """(draws, P(Level 3 or worse) within the horizon, its time, the same per mode) of the
        dispersion band."""
        band = self.band  # read once (the plan callback may replace it)
        if band is None:
            self.level3_ahead, self.level3_modes = (math.nan, math.nan), {}
            return None
        self.level3_ahead = band.level3_peak(t, self.horizon)
        self.level3_modes = band.mode_peaks(t, self.horizon)
        return (band.draws, *self.level3_ahead, ModePeaks.from_peaks(self.level3_modes))

    # ---- verdicts and summary -----------------------------------------------------------------
    def _verdicts(self) -> list[DiagnosticStatus]:
        s = DiagnosticStatus()
        s.name = f"{self.get_name()}: handling qualities"
        s.hardware_id = "reentry_advisory"
        bad = [m for m, tr in self.trackers.items() if tr.in_region and m != OVERALL]
        s.level = WARN if bad else OK
        s.message = (
            f"Level 3 or worse: {', '.join(bad)} (t = {self.last_time:.1f} s)"
            if bad
            else "Level 1-2"
        )
        if self.verdict is not None:
            s.message += f"; {self.verdict.text}"
        kv = [KeyValue(key="mission_time", value=f"{self.last_time:.3f}")]
        if self.band is not None:
            s.message += "; " + level3_ahead_text(
                *self.level3_ahead, self.horizon, self.band.draws, self.level3_modes
            )
            prob, when = self.level3_ahead
            kv.append(KeyValue(key="dispersion.draws", value=str(self.band.draws)))
            kv.append(
                KeyValue(
                    key="dispersion.level3_probability_ahead",
                    value=f"{prob:.4f}" if math.isfinite(prob) else "not covered",
                )
            )
            if math.isfinite(prob):
                kv.append(KeyValue(key="dispersion.level3_probability_time", value=f"{when:.3f}"))
            for m, (p_mode, _) in self.level3_modes.items():
                value = f"{p_mode:.4f}" if math.isfinite(p_mode) else "not covered"
                kv.append(KeyValue(key=f"dispersion.level3_probability_ahead.{m}", value=value))
        for m in MODE_NAMES:
            tr = self.trackers[m]
            kv.append(KeyValue(key=f"{m}.level", value=str(self.levels[m])))
            kv.append(KeyValue(key=f"{m}.in_region", value=str(tr.in_region)))
            kv.append(KeyValue(key=f"{m}.regions", value=str(len(tr.regions) + tr.in_region)))
        s.values = kv
        return [s]

    def summary(self) -> dict:
        return {
            "level3_or_worse_regions": self.regions.summary(),
            "debounce_s": self.debounce,
            "last_mission_time": self.last_time,
            "handled": self.handled,
            "counters": dict(self.diag.counters),
            **self.runs.summary(),
        }

    def close(self) -> None:
        self.mission.take()  # the counts of every /clock received
        report_summary(self, self.summary(), self.summary_file)


def _describe(mode) -> str:
    """The figures behind a mode's Level, for ModeLevel.reason."""
    if mode.kind == mode.KIND_OSCILLATORY:
        text = f"zeta {mode.zeta:.3f}, omega_n {mode.omega_n:.3f} rad/s"
    elif mode.time_to_double > 0:
        text = f"time to double {mode.time_to_double:.2f} s"
    else:
        text = f"time constant {mode.time_constant:.2f} s"
    return f"Level {mode.level}: {text}" if mode.level else f"not assessed: {text}"


def main(args: list[str] | None = None) -> int:
    from reentry_advisory.ros.run import run_node

    return run_node(HqMonitor, args)


if __name__ == "__main__":
    sys.exit(main())
