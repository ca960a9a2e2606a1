"""The Rerun review's fixed look: mode labels and colours, Level states and colours, the fixed
scales of the cockpit and the roots view, the flight-context series."""

from __future__ import annotations

import math

import numpy as np

from reentry_gms.advisory.bar_graph import P_RANGE
from reentry_gms.stability import verdict
from reentry_gms.stability.handling_qualities import LEVEL_TEXT
from reentry_gms.stability.modes import MODE_NAMES

MODES = MODE_NAMES


MODE_LABELS = {**verdict.MODE_LABELS, "overall": "overall"}


MODE_COLORS = {
    "short_period": (31, 119, 180),
    "phugoid": (255, 127, 14),
    "roll": (44, 160, 44),
    "spiral": (148, 103, 189),
    "dutch_roll": (214, 39, 40),
}


# the state timeline heads its lanes by entity path (no lane name in Rerun 0.41): the states
# carry the mode's name (hq_state_labels)
HQ_ENTITY = {m: f"hq/{m}" for m in MODE_LABELS}


LEVEL_STATES = ("L1", "L2", "L3", "worse than L3", "not assessed")


LEVEL_COLORS = (0x2E7D32FF, 0xF9A825FF, 0xE53935FF, 0xC2185BFF, 0x9E9E9EFF)


MIN_COLOR = (255, 170, 0)


BOUNDARY_BAND_COLOR = (229, 57, 53, 60)  # the band 0 < P < p_ref of the bar graph


COCKPIT_SCALE = P_RANGE  # [-] fixed P scale of the bars and the P plot


P_MEANING = (
    "Eq. 4.29 second-order parameter: > 0, the second-order alpha motion decays; "
    "not the verdict, which is from the roots"
)
# rcl_interfaces/msg/Log levels -> Rerun TextLog levels
ROS_LOG_LEVELS = {10: "DEBUG", 20: "INFO", 30: "WARN", 40: "ERROR", 50: "CRITICAL"}


WINDOW_SPAN = (-30.5, 60.5)  # [s] the bar graph's x extent (the default 91-bar window)


ROOT_RE_RANGE = (-0.3, 0.1)  # [1/s] fixed real-axis range of the roots view


ROOT_IM_RANGE = (0.0, 1.0)  # [1/s] fixed imaginary-axis range: the upper half-plane


ROOT_RE_STRETCH = 5.0  # the real axis drawn this much longer (lightly damped roots)


SECONDS_TIMELINE = "T+ [s]"
"""The review's default timeline: whole seconds of mission time (a sequence, so the plots' time
axes read T+ seconds, where the ``mission_time`` duration timeline reads "+10m"); every row
carries it, ``mission_time`` keeps the exact time."""


TRACK_PERIOD_S = 10.0  # [s] mission time between points of the flown ground track


# (entity, label, factor from SI, unit); the view title carries label and unit
FLIGHT_SERIES = (
    ("altitude", "altitude", 1e-3, "km"),
    ("speed", "speed", 1e-3, "km/s"),
    ("flight_path_angle", "flight-path angle", 180.0 / math.pi, "deg"),
    ("mach", "Mach", 1.0, "-"),
    ("dynamic_pressure", "dynamic pressure", 1e-3, "kPa"),
    ("alpha", "alpha", 180.0 / math.pi, "deg"),
    ("bank", "bank", 180.0 / math.pi, "deg"),
    ("load_factor", "load factor", 1.0, "g"),
    ("heat_rate", "stagnation heat rate", 1e-3, "kW/m^2"),
)


def flight_view(key: str) -> str:
    """The entity path heading the plot of a FLIGHT_SERIES key (alpha and bank share one)."""
    return "flight/angles" if key in ("alpha", "bank") else f"flight/{key}"


def flight_entity(key: str) -> str:
    """The entity path of a FLIGHT_SERIES key's series."""
    return f"flight/angles/{key}" if key in ("alpha", "bank") else f"flight/{key}"


FLIGHT_COLORS = {
    "altitude": (31, 119, 180),
    "speed": (44, 160, 44),
    "flight_path_angle": (127, 127, 127),
    "mach": (148, 103, 189),
    "dynamic_pressure": (140, 86, 75),
    "alpha": (255, 127, 14),
    "bank": (23, 190, 207),
    "load_factor": (188, 189, 34),
    "heat_rate": (214, 39, 40),
}


def bar_width(abscissa: np.ndarray) -> float:
    """[s] A cockpit bar's width: 0.9 of the window's bar spacing (1 s for a lone bar)."""
    d = np.diff(abscissa)
    return 0.9 * (float(np.median(d)) if d.size else 1.0)


def level_state(level: int) -> str:
    """State label of a MIL-F-8785C level (1..3, 4 = worse than Level 3, 0 = not assessed)."""
    return {1: "L1", 2: "L2", 3: "L3", 4: "worse than L3"}.get(int(level), "not assessed")


def level_color(level: int) -> int:
    return LEVEL_COLORS[LEVEL_STATES.index(level_state(level))]


def hq_state_labels(mode: str) -> list[str]:
    """The state timeline's label per LEVEL_STATES entry: 'short period: L3', ..."""
    return [f"{MODE_LABELS[mode]}: {state}" for state in LEVEL_STATES]


def level_text(level: int) -> str:
    """A Level as words (LEVEL_TEXT; anything else is "not assessed")."""
    return LEVEL_TEXT.get(int(level), LEVEL_TEXT[0])


def root_xy(re: np.ndarray, im: np.ndarray) -> np.ndarray:
    """View coordinates of complex-plane points: (ROOT_RE_STRETCH Re, -Im) (2D view: y down)."""
    return np.column_stack((ROOT_RE_STRETCH * np.asarray(re, float), -np.asarray(im, float)))


def pair_xy(roots) -> np.ndarray:
    """root_xy (n, 2) of a mode's roots [1/s] (Python complex numbers), each conjugate pair's
    upper member (Im >= 0) for both."""
    roots = list(roots)
    return root_xy([r.real for r in roots], [abs(r.imag) for r in roots])
