"""gms_analyzer: the live stability advisory (thesis Sec. 4.5) over the core's StabilityModel.

Subscribes ``/reentry/flight_state`` (qos.STREAM) and ``/reentry/plan`` (qos.LATCHED). For every
flight state it publishes exactly one ``/reentry/stability`` (StabilityAdvisory) and one
``/reentry/modes`` (ModalState) carrying the state's stamp and sequence:

- P now (Eq. 4.29) and the modal roots/figures from ``StabilityModel.evaluate(sample)``.
- The cockpit window (``reentry_gms.advisory.window.CockpitWindow``): bars at relative times
  ``-window_past_s .. +window_future_s`` every ``window_step_s`` (default -30 .. +60 s: 91 bars).
  Past bars are this node's own P of the states received (rebuilt from the plan where there is
  none: after a start, restart or seek). Future bars come from the plan (``look_ahead: plan``, the
  thesis' assumption), analysed once on receipt (``model.analyze(plan)``, in a worker thread, so
  states keep flowing). With ``look_ahead: predictor`` they come from
  ``reentry_gms.trajectory.dynamics.predict`` (3-DOF dynamics from the current state, flown with
  the plan's alpha/bank schedule), evaluated by the same model, refreshed at most every
  ``predictor_period_s`` of mission time; until a prediction covers a bar, the plan fills it.

Bad input (``reentry_gms.advisory.input_checks``; never published as NaN; counted on /diagnostics):
- a state with a NaN/inf field or an absurd value (speed <= 0, negative density, altitude or
  angles outside the trajectory loader's limits): answered with valid=false, P=0, no modes;
  counted as ``invalid_nonfinite`` / ``invalid_absurd``; not used in the history.
- a stamp equal to (``dropped_duplicate``) or older than (``dropped_out_of_order``) the previous
  state's: dropped, nothing published. Sequence 0 starts a new epoch (player start, seek, loop):
  the history is cleared and any stamp is accepted.
"""

from __future__ import annotations

import math
import sys
import threading
import time

from reentry_msgs.msg import FlightState, ModalState, StabilityAdvisory, TrajectoryPlan

from reentry_advisory.ros import conversions, parameters, qos, standby
from reentry_advisory.ros.batching import deep_stream, take_more
from reentry_advisory.ros.diagnostics import NodeDiagnostics, report_summary
from reentry_advisory.ros.mission_clock import MissionClock
from reentry_advisory.ros.plan_intake import take_plan
from reentry_advisory.ros.readiness import WritersMatched
from reentry_advisory.ros.run_guard import RUN_ID_SPEC, RunGuard
from reentry_advisory.ros.suite_node import SuiteNode
from reentry_gms.advisory.dispersion_band import DispersionBand
from reentry_gms.advisory.evaluation import evaluate_samples, prediction_series
from reentry_gms.advisory.input_checks import StampGate, input_problem
from reentry_gms.advisory.window import CockpitWindow, SeriesP
from reentry_gms.io.trajectory_file import Trajectory
from reentry_gms.stability.model import DEFAULT_MODEL, MODELS

LOOK_AHEAD = ("plan", "predictor")
__all__ = ["GmsAnalyzer", "SeriesP", "main"]


RO = {"read_only": True}  # read once at start: a change at runtime could not take effect
Spec = parameters.Spec
PARAMETERS = {
    "look_ahead": Spec("plan", "source of the future bars", choices=LOOK_AHEAD, **RO),
    # the window's bounds are checked together (at most 10000 bars: CockpitWindow)
    "window_past_s": Spec(30.0, "[s] the bar graph's past", (0.0, 3600.0), **RO),
    "window_future_s": Spec(60.0, "[s] the bar graph's future", (0.0, 3600.0), **RO),
    "window_step_s": Spec(1.0, "[s] bar spacing", (0.001, 3600.0), **RO),
    "predictor_period_s": Spec(
        1.0, "[s] at most one prediction per this mission time", (0.0, 3600.0), **RO
    ),
    "predictor_dt_s": Spec(
        1.0, "[s] output spacing of the predicted trajectory", (0.001, 60.0), **RO
    ),
    "max_batch": Spec(100, "[states] analysed in one batch when behind", (1, 100000), **RO),
    "queue_depth": Spec(10000, "[messages] flight-state reader queue", (1, 1000000), **RO),
    "summary_file": parameters.SUMMARY_FILE,
    "diagnostics_period_s": parameters.DIAGNOSTICS_PERIOD,
    "model": Spec(
        DEFAULT_MODEL,
        "stability model: sixdof, consistent, thesis (docs/stability.md)",
        choices=MODELS,
        **RO,
    ),
    "dispersion_summary": Spec(
        "",
        "summary.json of `reentry-gms dispersion` of the plan: P band and P(Level >= 3) per bar "
        "('' = none)",
        **RO,
    ),
    "run_id": RUN_ID_SPEC,
    "wait_for_subscribed": parameters.WAIT_FOR_SUBSCRIBED,  # before it reports ready
    "test_delay_s": parameters.TEST_DELAY,  # per state
}


class GmsAnalyzer(SuiteNode):
    # A warm standby (standby.py) builds the models before it is promoted.
    prepare = staticmethod(standby.prepare_stability_models)

    def __init__(self) -> None:
        super().__init__("gms_analyzer")
        p = parameters.declare(self, PARAMETERS)
        self.max_batch = max(1, p["max_batch"])
        self.summary_file = p["summary_file"]
        self.test_delay_s = p["test_delay_s"]
        self.p_min, self.p_min_time = math.inf, 0.0
        self.look_ahead = p["look_ahead"]
        self.window = CockpitWindow(p["window_past_s"], p["window_future_s"], p["window_step_s"])
        self._rel_seq = conversions.float64_seq(self.window.rel)
        self.predictor_period = p["predictor_period_s"]
        self.predictor_dt = p["predictor_dt_s"]

        self.model = standby.stability_model(p["model"])  # InputError if the vehicle data is bad
        # the plan's dispersion: loaded and its model checked now (InputError: one
        # line, exit 2); applied only while the plan received is the trajectory dispersed
        self.band_file = DispersionBand.for_model(p["dispersion_summary"], self.model.model_name)
        self.band: DispersionBand | None = None
        if self.look_ahead == "predictor":
            from reentry_gms.trajectory import dynamics as entry_dynamics

            self.predict = entry_dynamics.predict

        self.history = self.window.history()
        self.gate = StampGate()
        self.plan: Trajectory | None = None  # the latest valid plan
        self.plan_series: SeriesP | None = None
        self.prediction: SeriesP | None = None
        self._epoch = 0  # incremented by every new epoch (player start, seek, loop)
        self._plan_generation = 0
        # held while a prediction runs in its worker thread: at most one at a time
        self._predicting = threading.Lock()
        self._next_predict_t = -math.inf

        self.diag = NodeDiagnostics(self, p["diagnostics_period_s"])
        self.diag.set("look_ahead", self.look_ahead)
        self.diag.set("model", f"{self.model.model_name}; aero: {self.model.aero_method}")
        self.diag.set("plan", "none")
        # /clock validated; woken: its wake readies the process for the state (mission_clock.py)
        self.mission = MissionClock(self, self.diag, polled=False)
        self.runs = RunGuard(self, self.diag, p["run_id"])
        self.diag.set("dispersion", self.band_file.describe() if self.band_file else "none")
        self.stability_pub = self.create_publisher(
            StabilityAdvisory, "reentry/stability", qos.STREAM
        )
        self.modes_pub = self.create_publisher(ModalState, "reentry/modes", qos.STREAM)
        # ready once the plan is analysed and a first answer would reach every reader
        self._writers = WritersMatched(
            self, [self.stability_pub, self.modes_pub], p["wait_for_subscribed"]
        )
        self.create_subscription(TrajectoryPlan, "reentry/plan", self._on_plan, qos.LATCHED)
        self.state_sub = self.create_subscription(
            FlightState,
            "reentry/flight_state",
            self._on_state,
            deep_stream(p["queue_depth"]),
        )
        self.get_logger().info(
            f"ready: window {-self.window.past_s:g}..+{self.window.future_s:g} s every "
            f"{self.window.step:g} s, look-ahead {self.look_ahead}"
        )

    # ---- plan ---------------------------------------------------------------------------------
    def _on_plan(self, msg: TrajectoryPlan, info: dict) -> None:
        traj = take_plan(self, msg, info)
        if traj is None:
            return
        self.plan = traj
        self._plan_generation += 1
        generation = self._plan_generation
        self.diag.set("plan", f"received ({len(msg.mission_time)} samples), analysing")
        threading.Thread(target=self._analyse_plan, args=(traj, generation), daemon=True).start()

    def _analyse_plan(self, traj: Trajectory, generation: int) -> None:
        t0 = time.monotonic()
        try:
            series = SeriesP.from_analysis(self.model.analyze(traj))
        except Exception as exc:  # a plan the model cannot analyse: report, keep running
            self.diag.error(f"plan analysis failed: {exc}")
            self.get_logger().error(f"plan analysis failed: {exc}")
            return
        if generation != self._plan_generation:
            return
        self.plan_series = series
        self.diag.set("plan", f"{series.t.size} samples analysed in {time.monotonic() - t0:.2f} s")
        self.diag.ready(when=self._writers)
        self.get_logger().info(
            f"plan analysed: {series.t.size} samples, t {series.t[0]:.1f}..{series.t[-1]:.1f} s "
            f"({time.monotonic() - t0:.2f} s)"
        )

    # ---- flight states ------------------------------------------------------------------------
    def _on_state(self, msg: FlightState) -> None:
        # A node that fell behind takes what is queued and analyses it in one batch: the array
        # path (analyze_states) gives the numbers of evaluate() sample by sample, far cheaper.
        self.diag.count("wakes")  # executor callbacks: a run's CPU per state follows them
        self._handle([msg, *take_more(self.state_sub, self.max_batch - 1)])

    def _handle(self, msgs: list[FlightState]) -> None:
        msgs = [m for m in msgs if self.runs.own("/reentry/flight_state", m.run_id)]
        self.diag.count("states_received", len(msgs))
        # (state, its sample as the core takes it, new epoch, input problem)
        accepted: list[tuple[FlightState, dict[str, float], bool, str]] = []
        clock = self.mission.now()  # with every /clock that came before this input
        for msg in msgs:
            stamp = conversions.seconds(msg.header.stamp)
            verdict = self.gate.check(stamp, msg.sequence, clock, self.mission.tolerance)
            if not verdict.accept:
                self.diag.problem(verdict.key, f"state {msg.sequence}: {verdict.reason}")
                continue
            if verdict.resync:
                self.diag.count("resyncs")
            if verdict.gap:  # states lost upstream (not by this node)
                self.diag.problem("sequence_gaps", f"state {msg.sequence} {verdict.reason}")
                self.diag.count("states_missing", verdict.missing)
            epoch = verdict.epoch
            sample = conversions.flight_state_dict(msg)
            key, reason = input_problem(
                {**sample, "reference_length": msg.reference_length, "stamp": stamp}
            )
            if key:
                self.diag.problem(key, f"state {msg.sequence}: {reason}")
            accepted.append((msg, sample, epoch, reason))
        it = iter(self._evaluate([(m, s) for m, s, _, reason in accepted if not reason]))
        results = [None if reason else next(it) for _, _, _, reason in accepted]
        self.diag.heartbeat()
        # Every answer's modes first, as one burst: the monitor (the latency-critical path) needs
        # only them, and a burst it takes in one wake or two.
        for (msg, _, _, reason), result in zip(accepted, results, strict=True):
            self.modes_pub.publish(conversions.modal_state_msg(msg, result, reason))
            self.diag.heartbeat()  # a long catch-up batch is heard as work, not as a hang
        for (msg, sample, epoch, reason), result in zip(accepted, results, strict=True):
            if epoch:
                self._new_epoch()
            if reason:
                self._publish(msg, None, reason)
                continue
            if not result.valid:
                self.diag.count("model_invalid")
            self.history.add(result.t, result.p, result.valid)
            if result.valid and result.p < self.p_min:
                self.p_min, self.p_min_time = float(result.p), float(msg.mission_time)
                # also in the status: a process killed before its summary still tells its minimum
                self.diag.set("p_min", self.p_min)
                self.diag.set("p_min_time", self.p_min_time)
            if self.look_ahead == "predictor":
                self._maybe_predict(sample)
            self._publish(msg, result, "")

    def _evaluate(self, states: list[tuple[FlightState, dict[str, float]]]) -> list:
        """SampleResults of the states, in order (one by one, or one batch: the core's call)."""
        if not states:
            return []
        if len(states) > 1:
            self.diag.count("batches")
        samples = [sample for _, sample in states]
        return evaluate_samples(self.model, samples, [m.reference_length for m, _ in states])

    def _new_epoch(self) -> None:
        if len(self.history):
            self.diag.count("epochs")
        self.history.clear()
        self.prediction = None
        self._next_predict_t = -math.inf
        self._epoch += 1  # a prediction still running from before this point is discarded

    def _publish(self, msg: FlightState, result, reason: str) -> None:
        if self.test_delay_s > 0:
            time.sleep(self.test_delay_s)  # test only: an analyzer slower than the stream
        now = float(msg.mission_time) if math.isfinite(msg.mission_time) else 0.0
        p_now = float(result.p) if result is not None and result.valid else None
        pred = self.prediction  # read once: the predictor thread may replace it meanwhile
        bars = self.window.bars(now, p_now, self.history, self.plan_series, pred)
        band = self.band  # read once (the plan callback may replace it)
        at_bars = None if band is None else self._band_at_bars(band, now, bars.source)
        adv = conversions.stability_advisory_msg(
            msg, result, reason, self.look_ahead, self._rel_seq, bars, at_bars
        )
        adv.replans = self.runs.gate.replans
        self.stability_pub.publish(adv)
        self.diag.count("published")
        self.diag.set("last_sequence", msg.sequence)
        self.diag.set("last_mission_time", now)
        self.diag.heartbeat()  # a long catch-up batch is heard as work, not as a hang

    def _band_at_bars(self, band: DispersionBand, now: float, source) -> conversions.BandAtBars:
        """The dispersion's 5-95 % P band and P(Level >= 3) at the bar times (none at a bar from
        the predictor: DispersionBand.at_bars), its peak ahead overall and per mode."""
        times = now + self.window.rel
        low, high, ok = band.at_bars(times, source)
        prob, _ = band.level3_probability(times)
        ahead, ahead_t = band.level3_peak(now, self.window.future_s)
        modes = band.mode_peak_arrays(now, self.window.future_s)
        return conversions.BandAtBars(band.draws, low, high, ok, prob, ahead, ahead_t, modes)

    def summary(self) -> dict:
        ok = math.isfinite(self.p_min)
        return {
            "p_min": self.p_min if ok else None,
            "p_min_time": self.p_min_time if ok else None,
            "counters": dict(self.diag.counters),
            **self.runs.summary(),
        }

    def close(self) -> None:
        """At exit: the entry's P minimum (of the states received) as JSON to summary_file."""
        self.mission.take()  # the counts of every /clock received
        report_summary(self, self.summary(), self.summary_file)

    # ---- optional predictor look-ahead --------------------------------------------------------
    def _maybe_predict(self, sample: dict[str, float]) -> None:
        if self.plan is None or sample["t"] < self._next_predict_t:
            return
        if not self._predicting.acquire(blocking=False):
            return
        self._next_predict_t = sample["t"] + self.predictor_period
        plan = self.plan
        args = (dict(sample), plan, self._epoch)
        try:
            threading.Thread(target=self._run_predictor, args=args, daemon=True).start()
        except RuntimeError:  # no thread to be had: no prediction this time
            self._predicting.release()

    def _run_predictor(self, sample: dict[str, float], plan: Trajectory, epoch: int) -> None:
        try:
            horizon = self.window.future_s + self.predictor_period
            series = prediction_series(
                self.model, self.predict, sample, plan, horizon, self.predictor_dt
            )
            if epoch == self._epoch:  # not from before a seek/restart of the player
                self.prediction = series
                self.diag.count("predictions")
        except Exception as exc:  # a failed prediction falls back to the plan for that bar
            self.diag.problem("predictor_failed", f"predictor at t = {sample['t']:.1f} s: {exc}")
        finally:
            self._predicting.release()


def main(args: list[str] | None = None) -> int:
    from reentry_advisory.ros.run import run_node

    return run_node(GmsAnalyzer, args)


if __name__ == "__main__":
    sys.exit(main())
