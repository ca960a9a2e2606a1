"""Message <-> core conversions. No computation here beyond copying and unit-free reshaping."""

from __future__ import annotations

import array
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Time
from reentry_msgs.msg import (
    FlightState,
    HandlingQualities,
    HqRegion,
    ModalState,
    Mode,
    ModeLevel,
    StabilityAdvisory,
    TrajectoryPlan,
)
from sensor_msgs.msg import NavSatFix, NavSatStatus
from std_msgs.msg import Header

from reentry_gms.advisory.dispersion_band import ModePeaks
from reentry_gms.advisory.run_identity import plan_digest
from reentry_gms.io.trajectory_file import COLUMNS, Trajectory
from reentry_gms.trajectory.path_following import reason

# FlightState / TrajectoryPlan field for each trajectory column (t is mission_time).
FIELD = {c: ("mission_time" if c == "t" else c) for c in COLUMNS}
# FlightState fields of the plan's flyability (path_following.Flyability.columns(); same names)
FLYABILITY_FLOATS = ("elevon", "elevon_needed", "lift_residual", "drag_residual")


def stamp(t: float) -> Time:
    """ROS Time for a mission time t [s] (mission time starts at ROS time 0)."""
    sec = math.floor(t)
    nsec = int(round((t - sec) * 1e9))
    if nsec >= 1_000_000_000:
        sec, nsec = sec + 1, nsec - 1_000_000_000
    return Time(sec=int(sec), nanosec=nsec)


# REP 105 frame names: the vehicle (flight states and everything that answers them) and the Earth
# (the plan's geodetic positions).
VEHICLE_FRAME = "base_link"
EARTH_FRAME = "earth"


def header(t: float, frame_id: str = VEHICLE_FRAME) -> Header:
    """std_msgs/Header at mission time t [s] in frame_id."""
    return Header(stamp=stamp(t), frame_id=frame_id)


def seconds(time_msg: Time) -> float:
    """[s] of a builtin_interfaces/Time."""
    return time_msg.sec + time_msg.nanosec * 1e-9


def mission_clock(node) -> float | None:
    """The latest /clock [s] of a node on sim time once one arrived; None otherwise (wall time
    says nothing about mission time)."""
    clock = node.get_clock()
    ns = clock.now().nanoseconds if clock.ros_time_is_active else 0
    return ns * 1e-9 if ns > 0 else None


class MessageFields(Mapping):
    """A received message's fields as a read-only mapping, without copying them (the core's
    input checks read a few fields of every message: building a dict per message cost more
    than the checks)."""

    __slots__ = ("_msg",)

    def __init__(self, msg) -> None:
        self._msg = msg

    def __getitem__(self, key: str):
        try:
            return getattr(self._msg, key)
        except AttributeError:
            raise KeyError(key) from None

    def __iter__(self):
        return iter(self._msg.get_fields_and_field_types())

    def __len__(self) -> int:
        return len(self._msg.get_fields_and_field_types())


def flight_state_msg(
    sample: Mapping[str, float],
    reference_length: float,
    sequence: int,
    run_id: str = "",
    plan_digest: str = "",
) -> FlightState:
    """FlightState from one interpolated trajectory sample (a mapping column -> value, SI),
    of run ``run_id`` flying the plan ``plan_digest`` (reentry_gms.advisory.run_identity),
    with the plan's flyability when the sample has its columns (else flyable, residuals 0)."""
    msg = FlightState()
    msg.header = header(float(sample["t"]))
    msg.sequence = int(sequence) & 0xFFFFFFFF
    msg.reference_length = float(reference_length)
    msg.run_id, msg.plan_digest = run_id, plan_digest
    for column, field in FIELD.items():
        setattr(msg, field, float(sample[column]))
    if "unflyable_code" in sample:
        for field in FLYABILITY_FLOATS:
            setattr(msg, field, finite(sample[field]))
        code = int(sample["unflyable_code"])
        msg.unflyable_code = code
        msg.flyable = code == 0
        msg.unflyable_reason = reason(code, msg.elevon_needed, msg.lift_residual, msg.drag_residual)
    else:
        msg.flyable = True
    return msg


def nav_sat_fix(state: FlightState) -> NavSatFix:
    """The flight state's position as sensor_msgs/NavSatFix (degrees, metres; same header), so
    map panels (Foxglove, Rerun) show the ground track without a converter. Altitude is above
    the model's spherical Earth (radius 6371.2 km), not the WGS84 ellipsoid NavSatFix specifies
    (-7.0 km at the equator to +14.4 km at the poles apart); no covariance is known."""
    fix = NavSatFix()
    fix.header = state.header
    fix.status.status = NavSatStatus.STATUS_FIX
    fix.status.service = 0  # not a GNSS receiver: the trajectory's own position
    fix.latitude = math.degrees(state.latitude)
    fix.longitude = math.degrees(state.longitude)
    fix.altitude = float(state.altitude)
    fix.position_covariance_type = NavSatFix.COVARIANCE_TYPE_UNKNOWN
    return fix


def flight_state_dict(msg: FlightState) -> dict[str, float]:
    """The trajectory-column mapping of a FlightState (inverse of flight_state_msg)."""
    return {column: float(getattr(msg, field)) for column, field in FIELD.items()}


def plan_msg(traj: Trajectory, source: str = "", run_id: str = "") -> TrajectoryPlan:
    """The whole trajectory as TrajectoryPlan of run ``run_id``, with its digest."""
    msg = TrajectoryPlan()
    msg.header = header(float(traj.t[0]), EARTH_FRAME)
    msg.source = source or traj.source
    msg.reference_length = float(traj.reference_length)
    for column, field in FIELD.items():
        setattr(msg, field, np.asarray(traj.data[column], dtype=float))
    msg.run_id = run_id
    msg.plan_digest = plan_digest(traj.data, traj.reference_length)
    return msg


def plan_trajectory(msg: TrajectoryPlan) -> Trajectory:
    data = {column: np.asarray(getattr(msg, field), dtype=float) for column, field in FIELD.items()}
    return Trajectory(data, float(msg.reference_length), source=msg.source)


# ---- analysis results -> messages (gms_analyzer) ---------------------------------------------
# Messages never carry NaN/inf: an unusable figure is 0 and the matching valid flag is false.

MODE_KIND = {"oscillatory": 0, "real": 1, "real_pair": 2}  # Mode.KIND_*


def finite(x: float) -> float:
    """x as a float, or 0.0 when it is NaN/inf (the message convention)."""
    x = float(x)
    return x if math.isfinite(x) else 0.0


def finite_array(a) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    return np.where(np.isfinite(a), a, 0.0)


def float64_seq(a) -> array.array:
    """A float64[] message field from an array: array.array('d') built from the raw bytes
    (~1 us; rclpy's setter would convert a numpy array element by element, ~30 us for 91)."""
    return array.array("d", np.ascontiguousarray(a, dtype=np.float64).tobytes())


def uint8_seq(a) -> array.array:
    """A uint8[] message field from an array (raw bytes, as float64_seq)."""
    return array.array("B", np.ascontiguousarray(a, dtype=np.uint8).tobytes())


def mode_msg(mode) -> Mode:
    """Mode from a core ModeResult (reentry_gms.stability.model). Conjugate roots are listed once
    (imaginary part >= 0); roots [1/s], omega_n [rad/s], time constants [s]."""
    roots = [complex(r) for r in mode.roots]
    roots = [r for r in roots if r.imag >= 0.0]
    # All fields in the constructor: each is set once (a default-constructed Mode sets them all
    # and the assignments afterwards would set them again).
    return Mode(
        name=str(mode.name),
        kind=MODE_KIND.get(str(mode.kind), 0),
        roots_real=[finite(r.real) for r in roots],
        roots_imag=[finite(r.imag) for r in roots],
        zeta=finite(mode.zeta),
        omega_n=finite(mode.omega_n),
        zeta_omega_n=finite(mode.zeta_omega_n),
        time_constant=finite(mode.time_constant),
        time_to_double=finite(mode.time_to_double),
        near_turning_point=bool(mode.near_turning_point),
        level=int(mode.level),
    )


def modal_state_msg(state: FlightState, result, invalid_reason: str = "") -> ModalState:
    """ModalState answering ``state`` from a core SampleResult (None: input rejected)."""
    msg = ModalState()
    msg.header = state.header
    msg.sequence = state.sequence
    msg.run_id, msg.plan_digest = state.run_id, state.plan_digest
    msg.mission_time = finite(state.mission_time)
    msg.xi = finite(state.xi)
    if result is None:
        msg.valid, msg.invalid_reason = False, invalid_reason
        return msg
    msg.valid = bool(result.valid)
    msg.invalid_reason = invalid_reason or "; ".join(result.reasons)
    msg.modes = [mode_msg(m) for m in result.modes.values()]
    names, roots = result.named_roots
    msg.root_modes = list(names)
    msg.all_roots_real = [finite(r.real) for r in roots]
    msg.all_roots_imag = [finite(r.imag) for r in roots]
    msg.dynamic_pressure = finite(result.dynamic_pressure)
    msg.hq_assessed = bool(result.valid and result.hq_assessed)
    msg.hq_reason = str(result.hq_reason)
    return msg


def named_roots(msg: ModalState) -> tuple[list[str], list[complex]]:
    """A received ModalState's every root [1/s] and the mode of each (checked by
    input_checks.roots_problem); a message without them (an older bag): the modes' roots."""
    if msg.root_modes:
        return list(msg.root_modes), [
            complex(re, im) for re, im in zip(msg.all_roots_real, msg.all_roots_imag, strict=True)
        ]
    pairs = [(m.name, complex(re, im)) for m in msg.modes
             for re, im in zip(m.roots_real, m.roots_imag, strict=True)]  # fmt: skip
    return [n for n, _ in pairs], [r for _, r in pairs]


@dataclass(frozen=True)
class BandAtBars:
    """The dispersion band at the cockpit window's bars (reentry_gms.advisory.dispersion_band):
    5 % and 95 % P, where valid, P(Level 3 or worse) per bar, its peak ahead [-, s], and the
    peak ahead per mode."""

    draws: int
    low: np.ndarray
    high: np.ndarray
    valid: np.ndarray
    level3_probability: np.ndarray
    ahead: float
    ahead_time: float
    modes: ModePeaks


def stability_advisory_msg(
    state: FlightState,
    result,
    invalid_reason: str,
    look_ahead: str,
    window_time: array.array,
    bars,
    band: BandAtBars | None = None,
) -> StabilityAdvisory:
    """StabilityAdvisory answering ``state``: P now from a core SampleResult (None: input
    rejected, with ``invalid_reason``), the cockpit window's bars (advisory.window.Bars) at the
    relative times ``window_time`` [s], and the dispersion band where there is one."""
    adv = StabilityAdvisory()
    adv.header = state.header
    adv.sequence = state.sequence
    adv.run_id, adv.plan_digest = state.run_id, state.plan_digest
    adv.mission_time = finite(state.mission_time)
    adv.xi = finite(state.xi)
    adv.look_ahead = look_ahead
    if result is None:
        adv.valid, adv.invalid_reason, adv.p = False, invalid_reason, 0.0
    else:
        adv.valid = bool(result.valid) and math.isfinite(result.p)
        adv.invalid_reason = "" if adv.valid else "; ".join(result.reasons) or "model: not valid"
        adv.p = float(result.p) if adv.valid else 0.0
        adv.aero_extrapolated = bool(result.aero_extrapolated)
        adv.turning_point = bool(result.turning_point)
    adv.window_time = window_time  # array.array('d'): the setter copies it
    adv.window_p = float64_seq(finite_array(bars.p))
    adv.window_valid = bars.valid.tolist()
    adv.window_source = uint8_seq(bars.source)
    adv.window_min_p, adv.window_min_time = bars.min_p, bars.min_time
    n = len(adv.window_time)
    if band is None:  # never empty: rmw_fastrtps sizes an empty float64[] 8 bytes long
        adv.window_p_low = adv.window_p_high = adv.window_level3_probability = [0.0] * n
        adv.window_band_valid = [False] * n
        return adv
    adv.has_dispersion = True
    adv.dispersion_draws = band.draws
    adv.window_p_low = float64_seq(finite_array(band.low))
    adv.window_p_high = float64_seq(finite_array(band.high))
    adv.window_band_valid = np.asarray(band.valid, bool).tolist()
    adv.window_level3_probability = float64_seq(finite_array(band.level3_probability))
    adv.level3_probability_ahead_valid = math.isfinite(band.ahead)
    adv.level3_probability_ahead = band.ahead if math.isfinite(band.ahead) else 0.0
    adv.level3_probability_ahead_time = band.ahead_time if math.isfinite(band.ahead) else 0.0
    _set_mode_peaks(adv, band.modes)
    return adv


def _set_mode_peaks(msg, peaks: ModePeaks) -> None:
    """The per-mode look-ahead fields (StabilityAdvisory and HandlingQualities: float64[5] in
    MODE_NAMES order, 0 where not valid)."""
    msg.level3_probability_ahead_mode = float64_seq(peaks.prob)
    msg.level3_probability_ahead_mode_time = float64_seq(peaks.time)
    msg.level3_probability_ahead_mode_valid = np.asarray(peaks.valid, bool).tolist()


def mode_peaks(msg) -> ModePeaks | None:
    """The per-mode look-ahead of a StabilityAdvisory / HandlingQualities with a dispersion
    (None without one, or from a bag recorded before the fields existed)."""
    if not getattr(msg, "has_dispersion", False) or not hasattr(
        msg, "level3_probability_ahead_mode_valid"
    ):
        return None
    return ModePeaks(
        np.asarray(msg.level3_probability_ahead_mode, dtype=float),
        np.asarray(msg.level3_probability_ahead_mode_time, dtype=float),
        np.asarray(msg.level3_probability_ahead_mode_valid, dtype=bool),
    )


def hq_region_msg(r) -> HqRegion:
    """HqRegion of a predicted Level-3-or-worse region (advisory.hq_regions.PredictedRegion)."""
    return HqRegion(
        mode=r.mode,
        level=r.level,
        predicted=True,
        start_time=r.start,
        end_time=r.end,
        open_ended=r.open_ended,
    )


def mode_level_msg(name: str, level: int, reason: str, tracker=None) -> ModeLevel:
    """ModeLevel of one mode: its Level, the figures behind it, and whether it is in a
    Level-3-or-worse region (advisory.hq_regions.RegionTracker; None: not tracked)."""
    ml = ModeLevel(name=name, level=int(level), reason=reason)
    if tracker is not None:
        ml.level3_or_worse = ml.in_region = tracker.in_region
        ml.region_start_time = tracker.start if tracker.in_region else 0.0
    return ml


def handling_qualities_msg(
    modes: ModalState,
    mode_levels: list[ModeLevel],
    overall_level: int,
    overall,
    predicted: list | None = None,
    level3_ahead: tuple[int, float, float, ModePeaks] | None = None,
    verdict=None,
) -> HandlingQualities:
    """HandlingQualities answering ``modes``: the Level per mode, the overall Level and its
    Level-3-or-worse region (``overall``: the RegionTracker), whether the criteria apply (and
    why not), the stability verdict from the roots (stability.verdict.StabilityVerdict; None
    for an invalid state), the predicted regions ahead, and (draws, P(Level 3 or worse) ahead
    [-], its time [s], the same per mode) where a dispersion band is loaded."""
    hq = HandlingQualities()
    hq.header, hq.sequence, hq.mission_time = modes.header, modes.sequence, modes.mission_time
    hq.run_id, hq.plan_digest = modes.run_id, modes.plan_digest
    hq.modes = mode_levels
    hq.overall_level = int(overall_level)
    hq.assessed = bool(modes.valid and modes.hq_assessed)
    hq.not_assessed_reason = "" if hq.assessed else (modes.hq_reason or "state not valid")
    if verdict is None:
        hq.verdict = "no verdict: state not valid"
    else:
        hq.unstable, hq.verdict = verdict.unstable, verdict.text
        if verdict.fastest is not None:
            hq.unstable_mode = verdict.fastest.mode
            hq.unstable_time_to_double = finite(verdict.fastest.time_to_double)
    hq.level3_or_worse = overall.in_region
    hq.region_start_time = overall.start if overall.in_region else 0.0
    if predicted is not None:
        hq.predicted = [hq_region_msg(r) for r in predicted]
    if level3_ahead is not None:
        draws, prob, when, per_mode = level3_ahead
        _set_mode_peaks(hq, per_mode)
        hq.has_dispersion = True
        hq.dispersion_draws = draws
        hq.level3_probability_valid = math.isfinite(prob)
        if hq.level3_probability_valid:
            hq.level3_probability_ahead, hq.level3_probability_ahead_time = prob, when
    return hq
