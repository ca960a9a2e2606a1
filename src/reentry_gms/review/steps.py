"""What one step of the Rerun review holds (advisory, modes, handling qualities, flight
context) as plain data, without ROS; the next predicted Level-3 region; a synthetic sequence
for tests and benchmarks."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from reentry_gms.review.style import (
    MODE_LABELS,
    level_text,
)


@dataclass
class AdvisoryStep:
    """One StabilityAdvisory: P now and the cockpit window (relative times [s], P [-])."""

    mission_time: float  # [s]
    xi: float  # [-]
    p: float
    valid: bool
    window_time: np.ndarray  # [s] relative to now, -30..+60
    window_p: np.ndarray
    window_valid: np.ndarray
    invalid_reason: str = ""
    turning_point: bool = False
    aero_extrapolated: bool = False
    log_time_ns: int | None = None  # ROS reception time at the recorder [ns since epoch]
    # dispersion band (None without one): per bar 5 % / 95 % P, validity, and the
    # largest probability of overall Level 3 or worse in the look-ahead
    band_low: np.ndarray | None = None
    band_high: np.ndarray | None = None
    band_valid: np.ndarray | None = None
    level3_probability_ahead: float | None = None
    level3_probability_ahead_time: float | None = None  # [s] mission time of that largest value
    dispersion_draws: int = 0
    level3_by_mode: dict[str, tuple[float, float]] | None = None  # mode -> (peak [-], at [s])
    replans: int = 0  # re-plans from the run's own player so far (the look-ahead's plan changed)
    late_s: float = 0.0  # [s wall] > 0: arrived this long after its state (liveness.overdue)


@dataclass
class ModeRoots:
    name: str
    roots: np.ndarray  # complex [1/s]; conjugates listed once (Im >= 0)
    level: int = 0


@dataclass
class ModesStep:
    mission_time: float
    xi: float
    valid: bool
    modes: list[ModeRoots]
    log_time_ns: int | None = None


@dataclass
class HqRegion:
    """A (predicted) Level-3-or-worse interval of one mode, mission times [s]."""

    mode: str
    level: int
    start_time: float
    end_time: float
    open_ended: bool = False
    predicted: bool = True


@dataclass
class HqStep:
    """One HandlingQualities: level per mode (1..4, 0 n/a), debounced level3 flags; assessed
    (false: the Levels do not apply, not_assessed_reason says why, e.g. reaction control);
    the stability verdict from the roots (unstable, verdict: its text, from the core)."""

    mission_time: float
    levels: dict[str, int]
    level3_or_worse: dict[str, bool]
    overall_level: int
    overall_level3: bool
    reasons: dict[str, str] = field(default_factory=dict)
    predicted: list[HqRegion] = field(default_factory=list)
    log_time_ns: int | None = None
    assessed: bool = True
    not_assessed_reason: str = ""
    unstable: bool = False
    unstable_mode: str = ""
    verdict: str = ""


@dataclass
class FlightStep:
    """One FlightState, SI (REP 103): the flight context of the review."""

    mission_time: float  # [s]
    xi: float  # [-]
    altitude: float  # [m]
    speed: float  # [m/s]
    flight_path_angle: float  # [rad] gamma, positive climbing
    mach: float  # [-]
    dynamic_pressure: float  # [Pa]
    alpha: float  # [rad]
    bank: float  # [rad]
    load_factor: float  # [-] aerodynamic acceleration / g0
    heat_rate: float  # [W/m^2]
    latitude: float  # [rad]
    longitude: float  # [rad]
    log_time_ns: int | None = None
    # the plan's flyability for GHAME (FlightState; path_following.reason makes the text)
    elevon_needed: float = 0.0  # [rad]
    lift_residual: float = 0.0  # [m/s^2]
    drag_residual: float = 0.0  # [m/s^2]
    unflyable_code: float = 0.0  # reason bits, 0 = flyable


def next_level3(predicted: Sequence[HqRegion], now: float) -> HqRegion | None:
    """The predicted Level-3-or-worse region that starts first after ``now`` (or is under way)."""
    ahead = [r for r in predicted if r.end_time >= now and r.mode != "overall"]
    return min(ahead, key=lambda r: (r.start_time, -r.level)) if ahead else None


def next_level3_text(region: HqRegion | None, now: float) -> str:
    """'in 42 s: dutch roll Level 3', 'short period worse than Level 3 now, until T+ 130 s'
    (a region under way), or none predicted."""
    if region is None:
        return "no Level-3 region predicted in the look-ahead"
    what = f"{MODE_LABELS.get(region.mode, region.mode)} {level_text(region.level)}"
    dt = region.start_time - now
    if dt > 0.5:
        return f"in {dt:.0f} s: {what}"
    until = "open-ended" if region.open_ended else f"until T+ {region.end_time:.0f} s"
    return f"{what} now, {until}"


def synthetic_steps(
    n: int, dt: float = 0.5
) -> Sequence[tuple[AdvisoryStep, ModesStep, HqStep, FlightStep]]:
    """A deterministic advisory sequence for tests and benchmarks (not physics): P dips below 0,
    one window sample is invalid, the phugoid pair crosses into Level 3 and back, a dutch-roll
    Level-3 region is predicted ahead, the vehicle descends along a great circle."""
    out = []
    wt = np.arange(-30.0, 61.0)
    for k in range(n):
        t = k * dt
        p = np.cos(2 * np.pi * t / 60.0) + 0.3
        valid = not (40 <= k < 44)
        window = np.cos(2 * np.pi * (t + wt) / 60.0) + 0.3
        wv = np.ones(wt.size, dtype=bool)
        wv[0] = k % 2 == 0
        adv = AdvisoryStep(t, 100.0 * t, p, valid, wt, window, wv, "" if valid else "test gap")
        zeta = 0.3 * np.cos(2 * np.pi * t / 40.0)
        wn = 0.05
        ph = complex(-zeta * wn, wn * np.sqrt(max(1 - zeta**2, 0.0)))
        modes = [
            ModeRoots("short_period", np.array([complex(-0.06, 0.2)]), 1),
            ModeRoots("phugoid", np.array([ph]), 1 if zeta > 0.04 else 3),
            ModeRoots("roll", np.array([complex(-0.03, 0)]), 1),
            ModeRoots("spiral", np.array([complex(0.005, 0)]), 2),
            ModeRoots("dutch_roll", np.array([complex(-0.01, 0.8)]), 1),
        ]
        levels = {m.name: m.level for m in modes}
        hq = HqStep(
            t,
            levels,
            {m: lv >= 3 for m, lv in levels.items()},
            max(levels.values()),
            max(levels.values()) >= 3,
            {"phugoid": f"zeta {zeta:.3f}"},
            [HqRegion("dutch_roll", 3, 80.0, 95.0)] if t < 95.0 else [],
        )
        flight = FlightStep(
            t, 100.0 * t, 120e3 - 50.0 * t, 7500.0 - 2.0 * t,
            math.radians(-1.0 + 0.5 * math.sin(t / 30.0)),
            25.0 - 0.007 * t, 2e3 + 10.0 * t,
            math.radians(40.0), math.radians(60.0 * math.sin(t / 50.0)), 1.0 + 0.001 * t,
            4e5 * math.exp(-t / 300.0), math.radians(-20.0 + 0.02 * t),
            math.radians(150.0 + 0.05 * t),
        )  # fmt: skip
        out.append((adv, ModesStep(t, 100.0 * t, True, modes), hq, flight))
    return out
