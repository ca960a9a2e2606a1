"""trajectory_player: plays an entry trajectory file as live flight states.

Publishes ``/clock`` (the mission time as ROS time, so every other node can run with
use_sim_time), the whole plan on ``/reentry/plan`` (latched) and one ``/reentry/flight_state`` per
step (its position also on ``/reentry/fix`` as sensor_msgs/NavSatFix, for map panels), plus its
health on ``/diagnostics``. Flight states are interpolated from the file at ``rate_hz`` samples
per mission second; ``real_time_factor`` mission seconds pass per wall second.

Services (documented behaviour, tested in tests/ros/test_faults_player.py):

- ``~/pause`` (std_srvs/Trigger): stop after the last published sample; /clock stops too.
- ``~/resume`` (std_srvs/Trigger): continue with the next sample (none skipped or repeated; the
  sequence number continues).
- ``~/seek`` (reentry_msgs/Seek): the next sample is at the requested mission time; the sequence
  restarts at 0 (as on loop). A seek while paused stays paused. Outside the trajectory: refused.

Each flight state carries what GHAME must do on the plan (its 6-DOF trim's elevon, the lift and
drag residuals, flyable with a reason code and text), computed once per plan by the core
(``path_following.plan_flyability``); a plan GHAME cannot fly everywhere is a warning naming the
first and worst samples and a WARN status "trajectory_player: plan flyability" on /diagnostics.

Before the first sample (and after every resume) the player holds until its flight-state
publisher is matched with every subscriber the graph knows of and at least ``min_subscribers``,
so a reliable subscriber that is starting up never misses the first states.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from reentry_msgs.msg import FlightState, TrajectoryPlan
from reentry_msgs.srv import Seek
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import NavSatFix
from std_srvs.srv import Trigger

from reentry_advisory.ros import conversions, parameters, qos
from reentry_advisory.ros.diagnostics import NodeDiagnostics, report_summary
from reentry_advisory.ros.mission_clock import MissionClock
from reentry_advisory.ros.readiness import Drain, WritersMatched
from reentry_advisory.ros.run import AckWait, wait_acked
from reentry_advisory.ros.run_guard import RUN_ID_SPEC
from reentry_advisory.ros.suite_node import SuiteNode
from reentry_gms.errors import InputError
from reentry_gms.io.trajectory_file import (
    MAX_TIME_S,
    check_play_window,
    load_trajectory,
    resolve_trajectory,
)
from reentry_gms.trajectory.path_following import plan_flyability

# Relative names: a namespaced suite (__ns:=/vehicle1) has its own topics. The clock too, so two
# suites in one domain do not share a time; in the root namespace it is /clock. Nodes in a
# namespace that use sim time take it with the remap /clock:=clock (the launch file does that).
STATE_TOPIC = "reentry/flight_state"
CLOCK_TOPIC = "clock"
# exit_at_end waits for the wait_for_ready nodes to answer every state, unless they stall this long.
DRAIN_STALL_S = 10.0
# [s wall] The loop timer's period while it waits for its readers: how soon it notices them.
TICK_S = 0.01
# Bursts, once more than one state falls due per TICK_S (why and how long: tick_period).
BURST_TICK_S = 0.04  # [s wall] the shortest burst period
BURST_STATES = 20  # states a burst holds at least ...
MAX_BURST_TICK_S = 0.1  # [s wall] ... unless that would hold a due state back longer than this
DUE_SLACK = 1e-3  # [sample intervals] how early a sample may go out


def tick_period(states_per_s: float) -> float:
    """[s wall] The loop timer's period while playing ``states_per_s`` (rate_hz x
    real_time_factor).

    - States falling due less often than every TICK_S: one tick per state, its period the state
      interval (the timer restarts when the play's clock does, so each tick falls when its state
      is due). An rclpy executor's wake-up costs about as much CPU as publishing a state
      (0.6-0.9 ms here), so a fixed 10 ms tick at 1x and 5 Hz spent 20 wakes per state: 88 ms of
      CPU per second for 5 states.
    - More often: bursts of every state that is due, BURST_STATES of them a tick where that
      takes between BURST_TICK_S and MAX_BURST_TICK_S (40 ms = 4 s of mission time at 5 Hz and
      100x, 80 ms = 4 s at 50x; 10-20 states every 100 ms between 100 and 200 states per second).
      The suite's CPU per state falls with the burst (the analyzer analyses each as a batch:
      docs/stability.md, "A few states at a time"): at 5 Hz and 50x, 80 ms instead of 40 cost
      3-11 % less in each of six alternated whole entries (docs/nodes.md)."""
    if states_per_s * TICK_S <= 1.0:
        return 1.0 / states_per_s
    return min(MAX_BURST_TICK_S, max(BURST_TICK_S, BURST_STATES / states_per_s))


RO = {"read_only": True}  # read once at start: a change at runtime could not take effect
Spec = parameters.Spec
# rate_hz, real_time_factor and loop change at runtime (_on_set_parameters). The params file sets
# 100x for make run; a player started by hand plays at 1x.
PARAMETERS = {
    "trajectory_file": Spec(
        "",
        "trajectory CSV, or a shipped one by name (ghame_min_heat, ghame_orbiter049, "
        "orbiter049_min_heat); '' = ghame_min_heat",
        **RO,
    ),
    "rate_hz": Spec(
        5.0, "[1/s mission] flight states per mission second", (0.1, parameters.MAX_RATE_HZ)
    ),
    "real_time_factor": Spec(
        1.0, "[-] mission seconds per wall second", (0.01, parameters.MAX_RTF)
    ),
    "start_time": Spec(0.0, "[s] first mission time played", (0.0, MAX_TIME_S), **RO),
    "end_time": Spec(
        -1.0, "[s] last mission time played (-1 = end of file)", (-1.0, MAX_TIME_S), **RO
    ),
    "loop": Spec(False, "start again at start_time after the end"),
    "start_paused": Spec(False, "wait for ~/resume before the first state", **RO),
    "exit_at_end": Spec(False, "exit 0 after the last state", **RO),
    "min_subscribers": Spec(
        0,
        "[subscribers] hold the first state until this many flight-state subscribers match",
        (0, 100),
        **RO,
    ),
    "clock_max_hz": Spec(
        100.0,
        "[1/s wall] most clock messages per wall second (0 = one per state)",
        (0.0, 10000.0),
        **RO,
    ),
    "diagnostics_period_s": parameters.DIAGNOSTICS_PERIOD,
    "summary_file": parameters.SUMMARY_FILE,
    "end_ack_timeout_s": Spec(
        30.0,
        "[s wall] at the end, wait this long for readers to acknowledge",
        (0.0, 86400.0),
        **RO,
    ),
    "wait_for_ready": Spec(
        [""],
        "hold the first state until these nodes (in this namespace) report ready: true on "
        "diagnostics (gms_analyzer, hq_monitor: plan analysed)",
        **RO,
    ),
    "wait_for_subscribed": parameters.WAIT_FOR_SUBSCRIBED,
    "run_id": RUN_ID_SPEC,
}


class TrajectoryPlayer(SuiteNode):
    def __init__(self) -> None:
        super().__init__("trajectory_player")
        p = parameters.declare(self, PARAMETERS)
        path = str(resolve_trajectory(p["trajectory_file"]))
        self.traj = load_trajectory(path)  # InputError -> main() logs it and exits 2
        # what GHAME must do on this plan (its 6-DOF trim, the lift residual), once per plan
        self.flyability, note = plan_flyability(self.traj, _rigid_body())
        self.unflyable_published = 0  # flight states published with flyable false
        self.rate_hz = parameters.check_rate("parameter rate_hz", p["rate_hz"])
        self.rtf = parameters.check_rtf("parameter real_time_factor", p["real_time_factor"])
        t_first, t_last = float(self.traj.t[0]), float(self.traj.t[-1])
        self.t_begin, self.t_end = check_play_window(  # InputError: one line, exit 2
            t_first, t_last, p["start_time"], p["end_time"]
        )
        self.loop = p["loop"]
        self.exit_at_end = p["exit_at_end"]
        self.paused = p["start_paused"]
        self.min_subscribers = p["min_subscribers"]
        self.wait_ready = {n for n in p["wait_for_ready"] if n}
        self.ready_nodes: set[str] = set()
        self.node_published: dict[str, int] = {}
        self._drain: Drain | None = None  # exit_at_end: analyzer and monitor catching up
        self._last_wait_log = time.monotonic()
        clock_hz = p["clock_max_hz"]
        self.clock_min_wall_s = 1.0 / clock_hz if clock_hz > 0 else 0.0
        self.finished = False
        self.seq = 0  # sequence of the next state; 0 after a seek or loop
        self.published = 0  # states published in total
        self.clock_published = 0
        self.plan_published = 0
        self.fix_published = 0
        self.summary_file = p["summary_file"]
        self.end_ack_timeout_s = p["end_ack_timeout_s"]
        self.end_ack: AckWait | None = None
        self.max_behind = 0  # most samples that were due at one wake-up (lag)
        self._last_clock_wall = -1e9

        self.clock_pub = self.create_publisher(ClockMsg, CLOCK_TOPIC, qos.CLOCK)
        self.plan_pub = self.create_publisher(TrajectoryPlan, "reentry/plan", qos.LATCHED)
        self.state_pub = self.create_publisher(FlightState, STATE_TOPIC, qos.STREAM)
        self._writers = WritersMatched(self, [self.state_pub], p["wait_for_subscribed"])
        # The same position as sensor_msgs/NavSatFix: map panels (Foxglove, Rerun) take it as is.
        self.fix_pub = self.create_publisher(NavSatFix, "reentry/fix", qos.STREAM)
        self.create_service(Trigger, "~/pause", self._on_pause)
        self.create_service(Trigger, "~/resume", self._on_resume)
        self.create_service(Seek, "~/seek", self._on_seek)
        self.diag = NodeDiagnostics(self, p["diagnostics_period_s"])
        self.diag.set("trajectory_file", path)
        self.diag.extra = self._flyability_status
        if note:
            self.get_logger().warning(f"{path}: {note}")
        self._flyability_summary = self.flyability.summary(self.traj.t)
        self._flyability_warning = self.flyability.warning(self.traj.t, path)
        if self._flyability_warning:
            self.get_logger().warning(self._flyability_warning)
        # its own clock (diagnostics stamps) from a validated /clock: another publisher's too
        self.mission = MissionClock(self, self.diag)
        self.mission.set_plan_span(t_first, t_last)
        if self.wait_ready:
            self.create_subscription(
                DiagnosticArray, "diagnostics", self._on_diagnostics, qos.DIAGNOSTICS
            )
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self.run_id = p["run_id"]
        plan = conversions.plan_msg(self.traj, source=path, run_id=self.run_id)
        self.plan_digest = plan.plan_digest
        self.diag.set("run_id", self.run_id or "none")
        self.diag.set("plan_digest", self.plan_digest)
        self.plan_pub.publish(plan)
        self.plan_published += 1
        # The loop timer runs on wall (steady) time, never on /clock, which this node drives itself;
        # it publishes every sample that is due, so a slow wake-up never drops a sample (it only
        # delays it). Its period: _restart and _start_clock.
        self.timer = self.create_timer(
            TICK_S, self._tick, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )
        self._restart(self.t_begin)
        self.paused_at = self.t_begin
        self._update_diag()
        self.get_logger().info(
            f"playing {path}: t {self.t_begin:.1f}..{self.t_end:.1f} s at {self.rate_hz:g} Hz, "
            f"real-time factor {self.rtf:g}{' (paused)' if self.paused else ''}"
        )

    # ---- timing -------------------------------------------------------------------------------
    def _restart(self, t0: float) -> None:
        """The next sample is at t0; samples then follow at 1/rate_hz, due on the wall clock."""
        self.k = 0  # samples published since t0
        self.t0 = t0
        self.wall0: float | None = None  # set when the subscribers are matched (_start_clock)
        self.timer.timer_period_ns = round(TICK_S * 1e9)
        self.timer.reset()  # a new period takes effect at once only through a reset
        # Every sample from t0 to the end, interpolated at once (np.interp, the same numbers as
        # Trajectory.at(t) one by one, without its per-call cost at high real-time factors).
        n = int(math.floor((self.t_end - t0) * self.rate_hz + 1e-6)) + 1
        times = t0 + np.arange(n) / self.rate_hz
        block = self.traj.at(times)
        block["t"] = times
        block.update(self.flyability.at(self.traj.t, times).columns())
        self._block = block

    def _start_clock(self) -> None:
        """Sample k is due k / (rate_hz x real_time_factor) of wall time from now; the loop
        timer restarts now at its playing period, so its ticks fall when samples are due."""
        self.wall0 = time.monotonic()
        self.timer.timer_period_ns = math.ceil(tick_period(self.rate_hz * self.rtf) * 1e9)
        self.timer.reset()

    def _mission_time(self, k: int) -> float:
        return self.t0 + k / self.rate_hz

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name in self.wait_ready and any(
                kv.key == "ready" and kv.value == "true" for kv in status.values
            ):
                self.ready_nodes.add(status.name)
            if status.name in self.wait_ready:
                for kv in status.values:
                    if kv.key == "published" and kv.value.isdigit():
                        self.node_published[status.name] = int(kv.value)

    def _pending_nodes(self) -> list[str]:
        """The nodes of wait_for_ready / wait_for_subscribed that are not ready yet."""
        return sorted(self.wait_ready - self.ready_nodes) + self._writers.pending()

    def _subscribers_ready(self) -> bool:
        pending = self._pending_nodes()
        if pending:
            now = time.monotonic()
            if now - self._last_wait_log > 10.0:
                self._last_wait_log = now
                self.get_logger().info(f"waiting for {', '.join(pending)} to be ready")
            return False
        if self.state_pub.get_subscription_count() < self.min_subscribers:
            return False
        return self._writers.matched()  # its pending() was part of _pending_nodes

    def _tick(self) -> None:
        self.mission.take()
        if self.paused or self.finished:
            return
        if self.wall0 is None:
            if not self._subscribers_ready():
                self.diag.set("state", "waiting for subscribers")
                return
            self._start_clock()
            self.get_logger().info(
                f"started at t = {self.t0:.3f} s with {self.state_pub.get_subscription_count()} "
                "flight-state subscriber(s)"
            )
        # (DUE_SLACK: a tick at the instant a sample falls due publishes it, rounding aside)
        due = int((time.monotonic() - self.wall0) * self.rtf * self.rate_hz + DUE_SLACK) + 1
        self.max_behind = max(self.max_behind, due - self.k)
        burst = []
        while self.k < due and (t := self._mission_time(self.k)) <= self.t_end + 1e-9:
            burst.append(self._publish(t))
            self.k += 1
        # The burst's fixes after its states: the analyzer, woken by the first state, then finds
        # more of the burst waiting (fewer, larger batches).
        for state in burst:
            self.fix_pub.publish(conversions.nav_sat_fix(state))
        self.fix_published += len(burst)
        if self.k < due:  # stopped short of what is due: past the end
            self._at_end()
            return
        self._update_diag()

    def _publish(self, t: float) -> FlightState:
        """The flight state at mission time ``t`` [s] (a /clock before it when due), published."""
        now = time.monotonic()
        if self.k == 0 or now - self._last_clock_wall >= self.clock_min_wall_s:
            clock = ClockMsg()
            clock.clock = conversions.stamp(t)
            self.clock_pub.publish(clock)
            self.clock_published += 1
            self._last_clock_wall = now
        if self.k < len(self._block["t"]):
            sample = {c: v[self.k] for c, v in self._block.items()}
        else:
            sample = self.traj.at(t)
            one = self.flyability.at(self.traj.t, np.array([t])).columns()
            sample.update({c: v[0] for c, v in one.items()})
        state = conversions.flight_state_msg(
            sample, self.traj.reference_length, self.seq, self.run_id, self.plan_digest
        )
        self.unflyable_published += not state.flyable
        self.state_pub.publish(state)
        self.seq += 1
        self.published += 1
        return state

    def _update_diag(self) -> None:
        state = "finished" if self.finished else "paused" if self.paused else "playing"
        self.diag.set("state", state)
        self.diag.set("published", self.published)
        for topic, n in self.published_counts().items():
            self.diag.set(f"published {topic}", n)
        self.diag.set("sequence", self.seq)
        self.diag.set("mission_time", round(self._mission_time(max(self.k - 1, 0)), 6))
        self.diag.set("max_samples_due_at_once", self.max_behind)
        self.diag.set("unflyable_states_published", self.unflyable_published)

    def _flyability_status(self) -> list[DiagnosticStatus]:
        """The plan's flyability for GHAME, its own status: WARN (with the first and worst
        samples beyond the lift tolerance) while the plan has samples GHAME cannot fly."""
        doc = self._flyability_summary
        values = {k: doc[k] for k in ("samples", "flyable", "untrimmable", "lift_beyond_tolerance")}
        values["tolerance_m_s2"] = doc["tolerance_m_s2"]
        for which in ("first", "worst"):
            if which in doc:
                values[f"{which}_lift_residual_t_s"] = doc[which]["t"]
                values[f"{which}_lift_residual_m_s2"] = round(doc[which]["lift_residual"], 4)
        values["unflyable_states_published"] = self.unflyable_published
        unflyable = doc["flyable"] < doc["samples"]
        return [
            DiagnosticStatus(
                level=DiagnosticStatus.WARN if unflyable else DiagnosticStatus.OK,
                name=f"{self.get_name()}: plan flyability",
                message=self._flyability_warning
                or f"plan flyable by GHAME at all {doc['samples']} samples",
                hardware_id=self.diag.hardware_id,
                values=[KeyValue(key=k, value=str(v)) for k, v in values.items()],
            )
        ]

    def _at_end(self) -> None:
        if self.loop:
            self.seq = 0
            self._restart(self.t_begin)
            self._start_clock()
            return
        self.finished = True
        self._update_diag()
        self.diag.publish()  # "finished" with the final count, before the wait below
        # Reliable delivery of the last states before this process may exit: what a lagging
        # reader (a starved recorder) has not acknowledged dies with this writer.
        self.end_ack = wait_acked(self.state_pub, self.end_ack_timeout_s)
        quiet = self.end_ack.acked and not self.end_ack.readers_left
        log = self.get_logger().info if quiet else self.get_logger().warning
        log(
            f"end of trajectory at t = {self._mission_time(self.k - 1):.2f} s "
            f"({self.published} states); {self.end_ack.describe()}"
        )
        if self.exit_at_end:
            if not self.wait_ready:
                raise SystemExit(0)
            self._drain = Drain(DRAIN_STALL_S)
            self._drain_timer = self.create_timer(
                0.1, self._exit_when_drained, clock=Clock(clock_type=ClockType.STEADY_TIME)
            )

    def _exit_when_drained(self) -> None:
        """exit_at_end with wait_for_ready: exit once those nodes report on diagnostics as many
        messages published as this player published states (so a launch that ends with the
        player has every state answered), or when their counts stop moving for DRAIN_STALL_S."""
        counts = {n: self.node_published.get(n, 0) for n in sorted(self.wait_ready)}
        behind = {n: c for n, c in counts.items() if c < self.published}
        if self._drain.update(behind) == "waiting":
            return
        if behind:
            self.get_logger().warning(
                f"exiting with {', '.join(f'{n} at {c}' for n, c in behind.items())} of "
                f"{self.published} states answered (no progress for {DRAIN_STALL_S:g} s)"
            )
        else:
            self.get_logger().info(f"{', '.join(counts)} answered all {self.published} states")
        raise SystemExit(0)

    # ---- parameters changed at runtime (ros2 param set) ---------------------------------------
    def _on_set_parameters(self, params) -> SetParametersResult:
        """rate_hz, real_time_factor and loop take effect at the next sample (the descriptors
        have already rejected out-of-range values; the others are read-only)."""
        changed = {p.name: p.value for p in params}
        try:
            for name, check in (
                ("rate_hz", parameters.check_rate),
                ("real_time_factor", parameters.check_rtf),
            ):
                if name in changed:
                    changed[name] = check(f"parameter {name}", float(changed[name]))
        except (InputError, TypeError, ValueError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        if "loop" in changed:
            self.loop = bool(changed["loop"])
        if {"rate_hz", "real_time_factor"} & changed.keys():
            t_next = self._mission_time(self.k) if self.wall0 is not None else self.t0
            self.rate_hz = float(changed.get("rate_hz", self.rate_hz))
            self.rtf = float(changed.get("real_time_factor", self.rtf))
            started = self.wall0 is not None
            self._restart(min(t_next, self.t_end))
            if started:
                self._start_clock()
            if not self.paused:
                self.paused_at = self.t0
            self.get_logger().info(
                f"now {self.rate_hz:g} Hz at real-time factor {self.rtf:g} from t = {self.t0:.3f} s"
            )
        return SetParametersResult(successful=True)

    def published_counts(self) -> dict[str, int]:
        """Messages published per topic so far (the launcher's accounting compares these with
        what every subscriber and recorder got)."""
        return {
            "/reentry/plan": self.plan_published,
            "/clock": self.clock_published,
            "/reentry/flight_state": self.published,
            "/reentry/fix": self.fix_published,
        }

    def close(self) -> None:
        """At exit (end of trajectory or a stop signal): the final counts to summary_file."""
        self.mission.take()
        doc = {
            "published": self.published_counts(),
            "first_mission_time": self.t_begin,
            "rate_hz": self.rate_hz,
            "real_time_factor": self.rtf,
            "last_mission_time": self._mission_time(max(self.k - 1, 0)),
            "finished": self.finished,
            "counters": dict(self.diag.counters),
            "run_id": self.run_id,
            "plan_digest": self.plan_digest,
            "plan_flyability": self._flyability_summary,
            "unflyable_states_published": self.unflyable_published,
            # the wait at the end for every flight-state reader's acknowledgement (AckWait)
            "end_ack": dataclasses.asdict(self.end_ack) if self.end_ack else None,
        }
        report_summary(self, doc, self.summary_file)

    # ---- services -----------------------------------------------------------------------------
    def _on_pause(self, _req, resp):
        if not self.paused:
            self.paused = True
            self.paused_at = self._mission_time(self.k)
            self._update_diag()
        resp.success, resp.message = True, f"paused at t = {self.paused_at:.3f} s"
        self.get_logger().info(resp.message)
        return resp

    def _on_resume(self, _req, resp):
        if self.paused:
            self.paused = False
            self._restart(self.paused_at)
            self._update_diag()
        resp.success, resp.message = True, f"resumed at t = {self.t0:.3f} s"
        self.get_logger().info(resp.message)
        return resp

    def _on_seek(self, req, resp):
        t = float(req.mission_time)
        if not (self.traj.t[0] <= t <= self.t_end):
            resp.success = False
            resp.message = (
                f"mission_time {t} s is outside the trajectory [{self.traj.t[0]}, {self.t_end}] s"
            )
            return resp
        self.finished = False
        self.seq = 0
        self._restart(t)
        self.paused_at = t
        resp.success, resp.message = True, f"seeked to t = {t:.3f} s"
        self.get_logger().info(resp.message)
        return resp


def _rigid_body():
    """GHAME's 6-DOF rigid body (what model sixdof rates): the trim the plan is checked with."""
    from reentry_gms.stability.rigid_body import RigidBody

    return RigidBody.default()


def main(args: list[str] | None = None) -> int:
    from reentry_advisory.ros.run import run_node

    return run_node(TrajectoryPlayer, args)


if __name__ == "__main__":
    sys.exit(main())
