"""Checks of the flight states a live advisory receives, before any analysis.

- ``input_problem``: a state's fields (SI, keyed by trajectory column) are finite and physically
  plausible, with the trajectory loader's limits (``reentry_gms.io.trajectory_file``).
- ``modes_problem``: a received modal state (roots, figures, Levels) is complete and finite.
- ``StampGate``: a state's stamp and sequence against the previous ones: a duplicate or older
  stamp is dropped, a jump in the sequence is a gap (states lost upstream), sequence 0 starts a
  new epoch (player start, seek, loop) in which any stamp is accepted.
- ``ClockGate``: a received ``/clock`` (sec, nanosec) before it becomes a node's mission time:
  negative, malformed or outside the plan is rejected, backwards is counted.
- ``advisory_problem``, ``hq_problem``: a received StabilityAdvisory / HandlingQualities (as
  plain values) before a consumer (the recorders, a display) uses a field: names known, enums in
  range, array lengths equal, numbers finite; ``mode_peaks_problem`` their per-mode look-ahead
  probabilities.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from reentry_gms.advisory.hq_regions import OVERALL
from reentry_gms.advisory.sequences import SEQUENCE_MOD, SequenceTracker
from reentry_gms.io.trajectory_file import (
    COLUMNS,
    MAX_ABS_ANGLE_RAD,
    MAX_ALTITUDE_M,
    MAX_SPEED_M_S,
    MAX_TIME_S,
    MIN_ALTITUDE_M,
    REFERENCE_LENGTH_RANGE_M,
)
from reentry_gms.stability.handling_qualities import NOT_ASSESSED, WORSE_THAN_3
from reentry_gms.stability.modes import MODE_NAMES


def input_problem(state: Mapping[str, float]) -> tuple[str, str]:
    """('', '') for a usable flight state, else (counter key, reason); ``state`` maps each
    trajectory column (t [s], altitude [m], speed [m/s], angles [rad], density [kg/m^3], ...) to
    its value, optionally ``reference_length`` [m] (0: the vehicle's own) and ``stamp`` [s] (the
    message's header stamp, which must be its mission time t within STAMP_MATCH_S). Keys:
    ``invalid_nonfinite`` (a NaN/inf field), ``invalid_absurd`` (a value outside the plausible
    range: a unit mistake or a corrupt message)."""
    for column in COLUMNS:
        v = state[column]
        if not math.isfinite(v):
            return "invalid_nonfinite", f"{column} is {v}"
    problem = stamp_problem(state.get("stamp", state["t"]), state["t"])
    if problem:
        return "invalid_absurd", problem
    speed = state["speed"]
    if not speed > 0 or speed > MAX_SPEED_M_S:
        return "invalid_absurd", f"speed {speed} m/s outside (0, {MAX_SPEED_M_S}]"
    if state["density"] < 0:
        return "invalid_absurd", f"density {state['density']} kg/m^3 < 0"
    if state["mach"] < 0:
        return "invalid_absurd", f"mach {state['mach']} < 0"
    if not MIN_ALTITUDE_M <= state["altitude"] <= MAX_ALTITUDE_M:
        return (
            "invalid_absurd",
            f"altitude {state['altitude']} m outside [{MIN_ALTITUDE_M:g}, {MAX_ALTITUDE_M}]",
        )
    for column, limit in MAX_ABS_ANGLE_RAD.items():
        if abs(state[column]) > limit + 1e-9:
            return "invalid_absurd", f"|{column}| {abs(state[column])} rad > {limit:.4f}"
    ref = state.get("reference_length", 0.0)
    lo, hi = REFERENCE_LENGTH_RANGE_M
    if not math.isfinite(ref):
        return "invalid_nonfinite", f"reference_length is {ref}"
    if ref != 0.0 and not lo <= ref <= hi:
        return "invalid_absurd", f"reference_length {ref} m outside [{lo:g}, {hi:g}] (0: default)"
    return "", ""


STAMP_MATCH_S = 1e-6  # [s] header stamp against mission_time (conversions.stamp: 1 ns)


def stamp_problem(stamp: float, mission_time: float) -> str:
    """'' if a message's mission time [s] lies in the trajectory loader's range [0, MAX_TIME_S]
    and its header stamp [s] is that mission time (within STAMP_MATCH_S), else the reason: the
    stamp gate judges the stamp, the analysis uses the mission time, so they must agree."""
    if not 0.0 <= mission_time <= MAX_TIME_S:
        return f"mission_time {mission_time} s outside [0, {MAX_TIME_S:g}] s"
    if not abs(stamp - mission_time) <= STAMP_MATCH_S:
        return f"header stamp {stamp:.9f} s is not the mission_time {mission_time:.9f} s"
    return ""


# Stamp limits (mission seconds). A state is judged against the mission clock (the latest /clock)
# and the plan's time span before it may become the latest; the limits are generous: they catch
# a corrupt or hostile stamp, not jitter (at 100x the player's /clock comes every 1 s of mission
# time and may arrive after the state it goes with).
CLOCK_TOLERANCE_S = 10.0  # a stamp more than this ahead of the latest /clock is rejected
# Once the clock's cadence is known (ClockGate.tolerance): ahead by more than twice the largest of
# its recent steps, at least MIN_CLOCK_TOLERANCE_S (a state's /clock may arrive after the state,
# never more than one clock step late). At the 100x default the player's /clock steps 1 s of
# mission time (clock_max_hz 100): 2 s; at 5x with a /clock per state (0.2 s): 1 s.
MIN_CLOCK_TOLERANCE_S = 1.0
CLOCK_STEPS = 8  # recent forward /clock steps that set the cadence
PLAN_MARGIN_S = 60.0  # a stamp more than this outside the plan's [t0, t_end] is rejected
RESYNC_STATES = 3  # this many consecutive states older than the latest, consistent among
# themselves (stamps and sequences increasing), replace the latest: the latest was the outlier


@dataclass(frozen=True)
class Verdict:
    """The gate's answer for one state."""

    accept: bool
    epoch: bool = False  # sequence 0: a new epoch starts with this state
    key: str = ""  # counter of a refused state (dropped_duplicate, dropped_out_of_order,
    # rejected_future_stamp, rejected_outside_plan, rejected_negative_stamp)
    reason: str = ""  # what was wrong (refused state or gap), for a diagnostic
    gap: bool = False  # the sequence does not follow the previous one
    missing: int = 0  # states missing before this one (a gap forward), 0 if none
    resync: bool = False  # accepted although older than the latest (RESYNC_STATES agreed)


class StampGate:
    """Orders the states of one stream by stamp [s] and sequence (uint32).

    - A stamp that jumps more than the clock tolerance (CLOCK_TOLERANCE_S, or the clock's own
      cadence: ClockGate.tolerance) ahead of both the latest stamp and the mission clock, or
      lies outside the plan's span by more than PLAN_MARGIN_S, is rejected and never becomes
      the latest (checks apply once the clock / the plan is known: ``clock``
      argument of check(), ``set_plan_span``). A negative stamp is rejected always (mission
      time starts at ROS time 0).
    - A stamp equal to or older than the latest is dropped, unless RESYNC_STATES consecutive
      such states agree with each other (increasing stamps and consecutive sequences): then the
      latest was an outlier and the newest of them is accepted (``resync``). So a bad stamp that
      passed the checks costs at most RESYNC_STATES - 1 dropped states.
    - Sequence 0 starts a new epoch (player start, seek, loop): any stamp within the limits.
    - A forward jump of the sequence counts the states between as missing, a longer jump or a
      step back is a gap with none missing (sequences.py). Refused states are not missing: they
      were received.
    """

    def __init__(self) -> None:
        self.last_stamp: float | None = None
        self.sequence = SequenceTracker()
        self.plan_span: tuple[float, float] | None = None
        self._run: list[tuple[float, int]] = []  # consecutive older states that agree

    def set_plan_span(self, t0: float, t_end: float) -> None:
        """The plan's mission-time span [s] (None-equivalent: not called)."""
        self.plan_span = (float(t0), float(t_end))

    def check(
        self,
        stamp: float,
        sequence: int,
        clock: float | None = None,
        tolerance: float = CLOCK_TOLERANCE_S,
    ) -> Verdict:
        """Judge one state (``clock``: the latest mission clock [s], None if unknown;
        ``tolerance`` [s]: how far ahead of it a stamp may jump, ClockGate.tolerance); an
        accepted state becomes the latest."""
        limit = self._limit_problem(stamp, clock, tolerance)
        if limit:
            self._saw_sequence(sequence)
            return Verdict(False, key=limit[0], reason=limit[1])
        epoch = sequence == 0
        last = self.last_stamp
        resync = False
        if not epoch and last is not None and stamp <= last:
            if stamp == last:
                self._saw_sequence(sequence)
                return Verdict(False, key="dropped_duplicate", reason=f"stamp {stamp:.6f} s again")
            if not self._agrees(stamp, sequence):
                self._saw_sequence(sequence)
                return Verdict(
                    False,
                    key="dropped_out_of_order",
                    reason=f"stamp {stamp:.6f} s after {last:.6f} s",
                )
            resync = True
        self._run.clear()
        self.last_stamp = stamp
        missing, gap = self.sequence.gap(sequence)
        self.sequence.last = sequence
        reason = f"resynchronised after the latest stamp {last:.6f} s; {gap}" if resync else gap
        return Verdict(
            True, epoch=epoch, reason=reason, gap=bool(gap), missing=missing, resync=resync
        )

    def _limit_problem(
        self, stamp: float, clock: float | None, tol: float
    ) -> tuple[str, str] | None:
        if not math.isfinite(stamp):
            return "rejected_outside_plan", f"stamp {stamp}"
        # Against the clock only a stamp that jumps ahead of the latest: a reader that fell behind
        # takes queued states ahead of the /clock messages still queued behind them.
        jumps = self.last_stamp is None or stamp > self.last_stamp + tol
        if clock is not None and jumps and stamp > clock + tol:
            return (
                "rejected_future_stamp",
                f"stamp {stamp:.6f} s ahead of /clock {clock:.6f} s by more than {tol:g} s",
            )
        if self.plan_span is not None:
            t0, t1 = self.plan_span
            if not t0 - PLAN_MARGIN_S <= stamp <= t1 + PLAN_MARGIN_S:
                return (
                    "rejected_outside_plan",
                    f"stamp {stamp:.6f} s outside the plan's {t0:g}..{t1:g} s "
                    f"(+-{PLAN_MARGIN_S:g} s)",
                )
        if stamp < 0.0:  # mission time starts at ROS time 0 (a trajectory file starts at t >= 0)
            return "rejected_negative_stamp", f"stamp {stamp:.6f} s < 0"
        return None

    def _agrees(self, stamp: float, sequence: int) -> bool:
        """Extend the run of older states; True once RESYNC_STATES of them agree."""
        if self._run:
            s0, q0 = self._run[-1]
            if not (stamp > s0 and sequence == (q0 + 1) % SEQUENCE_MOD):
                self._run.clear()
        self._run.append((stamp, sequence))
        return len(self._run) >= RESYNC_STATES

    def _saw_sequence(self, sequence: int) -> None:
        """A refused state was still received: a following state is not a gap because of it."""
        if sequence == 0 or self.sequence.forward(sequence) == 1:
            self.sequence.last = sequence


NSEC_PER_S = 1_000_000_000


@dataclass(frozen=True)
class ClockVerdict:
    """The clock gate's answer for one /clock message."""

    accept: bool
    t: float = math.nan  # [s] the clock's mission time (NaN if malformed)
    key: str = ""  # counter: rejected_clock_negative, rejected_clock_malformed,
    # rejected_clock_outside_plan (refused), clock_backwards (accepted: a seek or loop)
    reason: str = ""


class ClockGate:
    """Judges every received /clock before it becomes a node's mission time (the time rclpy's own
    time source would have taken unchecked: ``builtin_interfaces/Time`` with ``sec < 0`` raises
    in ``rclpy.time.Time`` and kills the node).

    - ``sec < 0`` (mission time starts at ROS time 0) or ``nanosec >= 1e9``: rejected.
    - Once the plan is known (``set_plan_span``): a time more than PLAN_MARGIN_S outside the
      plan's span is rejected (nothing flies there).
    - A time older than the latest accepted one is accepted (the player seeks and loops back)
      and counted as ``clock_backwards``.
    """

    def __init__(self) -> None:
        self.latest: float | None = None
        self.plan_span: tuple[float, float] | None = None
        self.steps: list[float] = []  # the last CLOCK_STEPS forward steps [s]

    def set_plan_span(self, t0: float, t_end: float) -> None:
        """The plan's mission-time span [s]."""
        self.plan_span = (float(t0), float(t_end))

    @property
    def tolerance(self) -> float:
        """[s] How far a flight state's stamp may lie ahead of the latest /clock (StampGate):
        twice the largest recent forward step of the clock, at least MIN_CLOCK_TOLERANCE_S;
        CLOCK_TOLERANCE_S until two clocks have been seen."""
        if not self.steps:
            return CLOCK_TOLERANCE_S
        return max(MIN_CLOCK_TOLERANCE_S, 2.0 * max(self.steps))

    def check(self, sec: int, nanosec: int) -> ClockVerdict:
        """Judge one /clock (``sec`` int32, ``nanosec`` uint32 as in builtin_interfaces/Time)."""
        if not 0 <= nanosec < NSEC_PER_S:
            return ClockVerdict(False, key="rejected_clock_malformed", reason=f"nanosec {nanosec}")
        if sec < 0:
            return ClockVerdict(
                False, key="rejected_clock_negative", reason=f"/clock {sec} s {nanosec} ns < 0"
            )
        t = sec + nanosec * 1e-9
        if self.plan_span is not None:
            t0, t1 = self.plan_span
            if not t0 - PLAN_MARGIN_S <= t <= t1 + PLAN_MARGIN_S:
                return ClockVerdict(
                    False,
                    t,
                    "rejected_clock_outside_plan",
                    f"/clock {t:.6f} s outside the plan's {t0:g}..{t1:g} s (+-{PLAN_MARGIN_S:g} s)",
                )
        back = self.latest is not None and t < self.latest
        reason = f"/clock {t:.6f} s after {self.latest:.6f} s" if back else ""
        if back:  # a seek or loop: a new cadence
            self.steps.clear()
        elif self.latest is not None and t > self.latest:
            self.steps = [*self.steps[-(CLOCK_STEPS - 1) :], t - self.latest]
        self.latest = t
        return ClockVerdict(True, t, "clock_backwards" if back else "", reason)


MODE_KINDS = (0, 1, 2)  # oscillatory, real, real pair (ModalState Mode.KIND_*)
LEVELS = range(NOT_ASSESSED, WORSE_THAN_3 + 1)  # 0 not assessed, 1..3, 4 worse than Level 3
MODE_FIGURES = ("zeta", "omega_n", "zeta_omega_n", "time_constant", "time_to_double")
MAX_ROOTS = 4  # per mode (the lateral-directional quartic)


def modes_problem(
    mission_time: float, xi: float, modes: Sequence[Mapping], stamp: float | None = None
) -> str:
    """'' for a usable modes message (ModalState as mappings: per mode name, kind, level,
    roots_real, roots_imag and the MODE_FIGURES), else the reason. Checked: mission time and xi
    finite; with ``stamp`` (the header's [s]) the mission time in range and equal to it
    (stamp_problem);
    each mode named once among MODE_NAMES, a known kind, Level 0..4, figures finite, as many
    imaginary as real root parts (at most MAX_ROOTS), all finite."""
    for name, v in (("mission_time", mission_time), ("xi", xi)):
        if not math.isfinite(v):
            return f"{name} is {v}"
    if stamp is not None and (problem := stamp_problem(stamp, mission_time)):
        return problem
    if len(modes) > len(MODE_NAMES):
        return f"{len(modes)} modes, at most {len(MODE_NAMES)}"
    seen: set[str] = set()
    for m in modes:
        name = m["name"]
        if name not in MODE_NAMES or name in seen:
            return f"mode {name!r} unknown or repeated"
        seen.add(name)
        if m["kind"] not in MODE_KINDS:
            return f"{name}: kind {m['kind']} not one of {MODE_KINDS}"
        if m["level"] not in LEVELS:
            return f"{name}: level {m['level']} outside {LEVELS[0]}..{LEVELS[-1]}"
        for f in MODE_FIGURES:
            if not math.isfinite(m[f]):
                return f"{name}: {f} is {m[f]}"
        re, im = m["roots_real"], m["roots_imag"]
        if len(re) != len(im) or len(re) > MAX_ROOTS:
            return f"{name}: {len(re)} real and {len(im)} imaginary root parts"
        if not all(math.isfinite(x) for x in (*re, *im)):
            return f"{name}: a root is not finite"
    return ""


MAX_MODEL_ROOTS = 9  # the 6-DOF Jacobian's states


def roots_problem(names: Sequence[str], real: Sequence[float], imag: Sequence[float]) -> str:
    """'' for a usable list of a linear model's roots (ModalState root_modes, all_roots_real,
    all_roots_imag), else the reason: equal lengths, at most MAX_MODEL_ROOTS, every part finite,
    names at most 40 characters."""
    if not len(names) == len(real) == len(imag):
        return f"{len(names)} root modes, {len(real)} real and {len(imag)} imaginary parts"
    if len(names) > MAX_MODEL_ROOTS:
        return f"{len(names)} roots, at most {MAX_MODEL_ROOTS}"
    if not all(math.isfinite(x) for x in (*real, *imag)):
        return "a root is not finite"
    if any(len(n) > 40 for n in names):
        return "a root's mode name is longer than 40 characters"
    return ""


def _finite(*values: float) -> bool:
    return all(math.isfinite(float(v)) for v in values)


def advisory_problem(
    mission_time: float,
    xi: float,
    valid: bool,
    p: float,
    window: Mapping[str, Sequence],
) -> str:
    """'' for a usable StabilityAdvisory, else the reason. ``window`` maps the message's window
    arrays by field name: window_time, window_p, window_valid (required) and, with a dispersion,
    window_p_low, window_p_high, window_band_valid. Checked: mission time and xi finite, P
    finite when valid, every window array as long as window_time, the times finite and every
    value flagged valid finite."""
    if not _finite(mission_time, xi):
        return f"mission_time {mission_time} / xi {xi} not finite"
    if valid and not _finite(p):
        return f"valid P = {p}"
    arrays = {k: np.asarray(v) for k, v in window.items()}
    n = len(arrays["window_time"])
    lengths = {k: len(v) for k, v in arrays.items()}
    if any(m != n for m in lengths.values()):
        return "window arrays of unequal length: " + ", ".join(
            f"{k} {m}" for k, m in lengths.items()
        )
    if not np.isfinite(arrays["window_time"].astype(float)).all():
        return "non-finite window time"
    pairs = [("window_p", "window_valid"), ("window_p_low", "window_band_valid")]
    pairs.append(("window_p_high", "window_band_valid"))
    for values, flags in pairs:
        if values in arrays:
            valid = arrays[values].astype(float)[arrays[flags].astype(bool)]
            if not np.isfinite(valid).all():
                return f"non-finite valid {values}"
    return ""


def mode_peaks_problem(prob: Sequence[float], time: Sequence[float], valid: Sequence[bool]) -> str:
    """'' for usable per-mode look-ahead probabilities (the messages'
    level3_probability_ahead_mode, _mode_time, _mode_valid: one element per MODE_NAMES), else
    the reason: each array that long, every valid probability in 0..1 and its time finite."""
    lengths = (len(prob), len(time), len(valid))
    if any(n != len(MODE_NAMES) for n in lengths):
        return f"per-mode arrays of {'/'.join(map(str, lengths))} elements, not {len(MODE_NAMES)}"
    for name, p, t, ok in zip(MODE_NAMES, prob, time, valid, strict=True):
        if ok and not (_finite(p, t) and 0.0 <= p <= 1.0):
            return f"{name}: valid P(Level 3 or worse) {p} at {t} s: not in 0..1 or not finite"
    return ""


def hq_problem(
    mission_time: float,
    overall_level: int,
    levels: Sequence[Mapping],
    predicted: Sequence[Mapping],
) -> str:
    """'' for a usable HandlingQualities, else the reason. ``levels``: per ModeLevel its name and
    level; ``predicted``: per HqRegion its mode, level, start_time and end_time. Checked: mission
    time finite; every mode named once among MODE_NAMES; every Level (the overall one too) in
    LEVELS; every region of a known mode (or OVERALL) with a Level in LEVELS and finite
    start <= end."""
    if not _finite(mission_time):
        return f"mission_time {mission_time} not finite"
    if overall_level not in LEVELS:
        return f"overall level {overall_level} outside {LEVELS[0]}..{LEVELS[-1]}"
    seen: set[str] = set()
    for m in levels:
        name = m["name"]
        if name not in MODE_NAMES or name in seen:
            return f"mode {name!r:.40} unknown or repeated"
        seen.add(name)
        if m["level"] not in LEVELS:
            return f"{name}: level {m['level']} outside {LEVELS[0]}..{LEVELS[-1]}"
    for r in predicted:
        mode = r["mode"]
        if mode not in MODE_NAMES and mode != OVERALL:
            return f"predicted region of unknown mode {mode!r:.40}"
        if r["level"] not in LEVELS:
            return f"predicted {mode}: level {r['level']} outside {LEVELS[0]}..{LEVELS[-1]}"
        if not (_finite(r["start_time"], r["end_time"]) and r["start_time"] <= r["end_time"]):
            return f"predicted {mode}: start {r['start_time']}, end {r['end_time']}"
    return ""
