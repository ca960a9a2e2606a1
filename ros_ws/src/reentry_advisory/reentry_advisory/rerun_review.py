"""The Rerun review of an entry (no ROS): advisory steps logged headless into a .rrd + blueprint.

Views (``blueprint()``), every one titled with its quantity and unit:
- Cockpit advisory (thesis Sec. 4.5, Figs. 4-17..4-19): the P bar graph over the last 30 s and
  the next 60 s on a FIXED, stated scale (P -0.25..+1.25, ``COCKPIT_SCALE``), drawn from a
  stated base P = p_ref (bar height P - p_ref; parameter ``cockpit_p_ref``, default 0.5; see
  ``reentry_gms.advisory.bar_graph``), the band 0 < P < p_ref shaded (``/cockpit/boundary``: its
  lower edge is P = 0, the stability boundary), the current instant in red, the window minimum
  in amber (``/cockpit/past|now|min|ahead``; ``/cockpit/scale`` holds two invisible bars that
  pin the scale), and the readout (``/cockpit/readout``, markdown): elapsed time, P and its
  margin, the window minimum, the next predicted Level-3-or-worse region ("in 42 s: dutch roll
  Level 3").
- Levels now (``/levels``): the current MIL-F-8785C Level per mode as coloured labels (green L1,
  amber L2, red L3, dark red worse than L3, grey not assessed) and the next predicted region.
- P (Eq. 4.29), the window minimum, P = 0 and the bar base P = p_ref against mission time on
  the same fixed scale, whole entry (``/stability``; with the timeline set to ``xi`` the same
  view plots P against xi, Eq. 4.7).
- Roots on the complex plane [1/s] with fixed axes, constant-damping lines and the MIL-F-8785C
  Level boundaries of the short period and the dutch roll (``/roots/grid/**``, static, so they
  never leave the 30 s trail window), one trail per mode (``/roots/<mode>``, both conjugates).
  Rerun's 2D view has y pointing down and equal axis scales: points are drawn at
  (ROOT_RE_STRETCH * Re, -Im), the tick labels give the true values (stated on the view).
- Handling-quality Level per mode and overall (``/hq/<mode>``, a state timeline; Rerun 0.41
  heads a lane with its entity path only, so every state is labelled with the mode's name:
  "short period: L3", ``StateConfiguration.labels``).
- Flight context (``/flight/<quantity>``): altitude [km], speed [km/s], Mach [-], dynamic
  pressure [kPa], alpha and bank [deg], load factor [g], stagnation heat rate [kW/m^2] on the
  mission-time and xi timelines; the ground track on a map (``/flight/map``: the planned track,
  the flown track, the current position; latitude/longitude in degrees as GeoPoints).
- Text log of advisories (``/advisory``).

Timelines: ``mission_time`` (duration, s since entry interface; = the messages' stamp, which is
the bag's publish time), ``xi`` (sequence, integer vehicle lengths) and, where the recorder
passes it, ``log_time`` (timestamp: the ROS reception time of the message at the recorder, the
clock the bag's log time uses). Rerun's own log_time (the time of the logging call, which the
column batching shifts) is disabled, so a re-run gives the same file content.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from reentry_gms.advisory.bar_graph import P_RANGE, P_REF, bar_graph, check_p_ref
from reentry_gms.advisory.dispersion_band import level3_ahead_text
from reentry_gms.io import safe_paths
from reentry_gms.stability.handling_qualities import LEVEL_TEXT
from reentry_gms.stability.modes import MODE_NAMES

MODES = MODE_NAMES
MODE_LABELS = {
    "short_period": "short period",
    "phugoid": "phugoid",
    "roll": "roll",
    "spiral": "spiral",
    "dutch_roll": "dutch roll",
    "overall": "overall",
}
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
PAST_COLOR, NOW_COLOR, AHEAD_COLOR = (90, 140, 200), (230, 30, 30), (150, 150, 150)
MIN_COLOR = (255, 170, 0)
BOUNDARY_BAND_COLOR = (229, 57, 53, 60)  # the band 0 < P < p_ref of the bar graph
COCKPIT_SCALE = P_RANGE  # [-] fixed P scale of the bars and the P plot
ROS_LOG_LEVELS = {10: "DEBUG", 20: "INFO", 30: "WARN", 40: "ERROR", 50: "CRITICAL"}
"""rcl_interfaces/msg/Log levels -> Rerun TextLog levels."""
WINDOW_SPAN = (-30.5, 60.5)  # [s] the bar graph's x extent (the default 91-bar window)
ROOT_RE_RANGE = (-0.3, 0.1)  # [1/s] fixed real-axis range of the roots view
ROOT_IM_RANGE = (0.0, 1.0)  # [1/s] fixed imaginary-axis range: the upper half-plane
ROOT_RE_STRETCH = 5.0  # the real axis drawn this much longer (lightly damped roots)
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


def _bar_widths(abscissa: np.ndarray) -> np.ndarray:
    """Bar widths: the abscissa spacing (1 s for the default window; a lone bar gets 1)."""
    d = np.diff(abscissa)
    w = float(np.median(d)) if d.size else 1.0
    return np.full(abscissa.size, 0.9 * w, dtype=np.float32)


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
    return np.c_[ROOT_RE_STRETCH * np.asarray(re, float), -np.asarray(im, float)]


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
    # dispersion band (issue 14; None without one): per bar 5 % / 95 % P, validity, and the
    # largest probability of overall Level 3 or worse in the look-ahead
    band_low: np.ndarray | None = None
    band_high: np.ndarray | None = None
    band_valid: np.ndarray | None = None
    level3_probability_ahead: float | None = None
    level3_probability_ahead_time: float | None = None  # [s] mission time of that largest value
    dispersion_draws: int = 0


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
    """One HandlingQualities: level per mode (1..4, 0 n/a), debounced level3 flags."""

    mission_time: float
    levels: dict[str, int]
    level3_or_worse: dict[str, bool]
    overall_level: int
    overall_level3: bool
    reasons: dict[str, str] = field(default_factory=dict)
    predicted: list[HqRegion] = field(default_factory=list)
    log_time_ns: int | None = None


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


def next_level3(predicted: Sequence[HqRegion], now: float) -> HqRegion | None:
    """The predicted Level-3-or-worse region that starts first after ``now`` (or is under way)."""
    ahead = [r for r in predicted if r.end_time >= now and r.mode != "overall"]
    return min(ahead, key=lambda r: (r.start_time, -r.level)) if ahead else None


def next_level3_text(region: HqRegion | None, now: float) -> str:
    """'in 42 s: dutch roll Level 3' (or 'now: ...', or none predicted)."""
    if region is None:
        return "no Level-3 region predicted in the look-ahead"
    what = f"{MODE_LABELS.get(region.mode, region.mode)} {level_text(region.level)}"
    dt = region.start_time - now
    return f"in {dt:.0f} s: {what}" if dt > 0.5 else f"now: {what}"


def _view_titles(p_ref: float = P_REF) -> dict[str, str]:
    lo, hi = COCKPIT_SCALE
    return {
        "cockpit": (
            f"Cockpit P: bar = P - {p_ref:.2f} | red band: 0 < P < {p_ref:.2f}, bottom edge "
            f"P = 0 (stability boundary) | amber: window min | x: s from now | fixed P "
            f"{lo:+.2f}..{hi:+.2f}"
        ),
        "p": "P [-] (Eq. 4.29) vs mission time (timeline xi: vs vehicle lengths)",
        "roots": (
            f"Roots [1/s]: Re (x, drawn {ROOT_RE_STRETCH:g}x) vs Im (y, up); "
            "MIL-F-8785C Level boundaries"
        ),
    }


_TEXT_LOG_COLUMNS = tuple(rrb.encodings.TextLogColumnKind)
_ENTITY_COLUMN = rrb.encodings.TextLogColumnKind.EntityPath


def blueprint(p_ref: float = P_REF) -> rrb.Blueprint:
    """The review layout: cockpit row, analysis row, flight-context row (``p_ref``: the bar
    graph's base P, stated in its title)."""
    trail = rrb.VisibleTimeRange(
        "mission_time",
        start=rrb.TimeRangeBoundary.cursor_relative(seconds=-30.0),
        end=rrb.TimeRangeBoundary.cursor_relative(),
    )
    whole = rrb.TimeAxis(
        view_range=rrb.TimeRange(
            start=rrb.TimeRangeBoundary.infinite(), end=rrb.TimeRangeBoundary.infinite()
        )
    )
    titles = _view_titles(check_p_ref(p_ref))
    lo, hi = COCKPIT_SCALE
    re0, re1 = (ROOT_RE_STRETCH * x for x in ROOT_RE_RANGE)
    flight = [
        rrb.TimeSeriesView(
            origin=f"/flight/{key}" if key not in ("alpha", "bank") else "/flight/angles",
            name=f"{label} [{unit}]" if key not in ("alpha", "bank") else "alpha, bank [deg]",
            axis_x=whole,
            plot_legend=rrb.PlotLegend(visible=key in ("alpha", "bank")),
        )
        for key, label, _f, unit in FLIGHT_SERIES
        if key != "bank"
    ]
    return rrb.Blueprint(
        rrb.Vertical(
            rrb.Horizontal(
                rrb.TextDocumentView(origin="/cockpit/readout", name="Elapsed time, P, ahead"),
                rrb.Spatial2DView(
                    origin="/levels",
                    name="Level now per mode (MIL-F-8785C)",
                    visual_bounds=rrb.VisualBounds2D(x_range=[-0.3, 4.0], y_range=[-0.6, 6.6]),
                ),
                rrb.BarChartView(
                    origin="/cockpit",
                    contents=[
                        f"/cockpit/{k}"
                        for k in ("boundary", "past", "now", "min", "ahead", "scale")
                    ],
                    name=titles["cockpit"],
                    plot_legend=rrb.PlotLegend(visible=False),
                ),
                rrb.TextLogView(
                    origin="/advisory",
                    name="Advisories (text log)",
                    columns=rrb.TextLogColumns(
                        text_log_columns=[
                            rrb.encodings.TextLogColumn(kind, visible=kind != _ENTITY_COLUMN)
                            for kind in _TEXT_LOG_COLUMNS
                        ]
                    ),
                ),
                column_shares=[1.3, 1.2, 3, 1.8],
            ),
            rrb.Horizontal(
                rrb.TimeSeriesView(
                    origin="/stability",
                    name=titles["p"],
                    axis_x=whole,
                    axis_y=rrb.ScalarAxis(range=(lo, hi)),
                    plot_legend=rrb.PlotLegend(rrb.Corner2D.LeftBottom),
                ),
                rrb.Spatial2DView(
                    origin="/roots",
                    name=titles["roots"],
                    time_ranges=trail,
                    visual_bounds=rrb.VisualBounds2D(
                        x_range=[re0 - 0.9, re1 + 0.15],
                        y_range=[-ROOT_IM_RANGE[1] - 0.05, -ROOT_IM_RANGE[0] + 0.12],
                    ),
                ),
                rrb.StateTimelineView(
                    origin="/hq", name="Handling-quality Level per mode", time_view=whole
                ),
                column_shares=[1.8, 2, 1.8],
            ),
            rrb.Horizontal(
                rrb.Grid(*flight, grid_columns=4),
                rrb.MapView(origin="/flight/map", name="Ground track (lat/lon [deg])", zoom=2.0),
                column_shares=[4, 1.3],
            ),
            row_shares=[3.4, 3.3, 3],
        ),
        rrb.TimePanel(timeline="mission_time", play_state="following", state="collapsed"),
        collapse_panels=True,
    )


def _ray(zeta: float, r_max: float) -> np.ndarray:
    """Upper half of the constant-damping line zeta: k = wn (-zeta + i sqrt(1 - zeta^2))."""
    wn = np.array([0.0, r_max])
    return np.c_[-zeta * wn, wn * math.sqrt(max(1.0 - zeta * zeta, 0.0))]


def _clip(seg: np.ndarray) -> np.ndarray:
    """A 2-point segment from the origin clipped to the fixed axes (complex-plane units)."""
    (x0, y0), (x1, y1) = seg
    s = 1.0
    for v0, v1, lo, hi in ((x0, x1, *ROOT_RE_RANGE), (y0, y1, *ROOT_IM_RANGE)):
        d = v1 - v0
        if d > 0:
            s = min(s, (hi - v0) / d)
        elif d < 0:
            s = min(s, (lo - v0) / d)
    return np.array([[x0, y0], [x0 + s * (x1 - x0), y0 + s * (y1 - y0)]])


BOUNDARY_COLORS = {1: (46, 125, 50), 2: (249, 168, 37), 3: (229, 57, 53)}
DAMPING_GRID = (0.1, 0.5, 0.7)


def root_grid(spec=None) -> dict[str, tuple[list[np.ndarray], tuple]]:
    """The static roots-view geometry in complex-plane units [1/s], upper half-plane:
    entity -> (line strips, colour). Axes, constant-damping lines (zeta 0.1, 0.5, 0.7, grey),
    and the MIL-F-8785C boundaries (Class III, Cat. B, config/handling_qualities/
    mil_f_8785c.yaml; green Level 1, amber Level 2, red Level 3) of the short period (zeta
    minimum: a constant-damping line) and the dutch roll (zeta minimum; zeta*omega_n minimum:
    a vertical line; omega_n minimum: a half circle)."""
    from reentry_gms.stability.handling_qualities import load_spec

    spec = spec or load_spec()
    (x0, x1), (y0, y1) = ROOT_RE_RANGE, ROOT_IM_RANGE
    r = 2 * max(abs(x0), abs(x1), abs(y0), abs(y1))
    out: dict[str, tuple[list[np.ndarray], tuple]] = {
        "axes": ([np.array([[x0, 0.0], [x1, 0.0]]), np.array([[0.0, y0], [0.0, y1]])], (200,) * 3),
        "damping": ([_clip(_ray(z, r)) for z in DAMPING_GRID], (110, 110, 110)),
    }
    sp, dr = spec["short_period"]["zeta"], spec["dutch_roll"]
    for lv in (1, 2, 3):
        zs = sp[f"level{lv}"]["min"]
        if zs:
            out[f"short_period_level{lv}"] = ([_clip(_ray(zs, r))], BOUNDARY_COLORS[lv])
        d = dr[f"level{lv}"]
        strips = [_clip(_ray(d["zeta_min"], r))] if d.get("zeta_min") else []
        if d.get("zeta_omega_n_min"):
            x = -float(d["zeta_omega_n_min"])
            strips.append(np.array([[x, y0], [x, y1]]))
        if d.get("omega_n_min") and lv == 1:  # the same omega_n floor for every Level
            th = np.linspace(math.pi / 2, math.pi, 31)
            strips.append(float(d["omega_n_min"]) * np.c_[np.cos(th), np.sin(th)])
        if strips:
            out[f"dutch_roll_level{lv}"] = (strips, BOUNDARY_COLORS[lv])
    return out


def _ticks() -> tuple[np.ndarray, list[str]]:
    xs = np.arange(ROOT_RE_RANGE[0], ROOT_RE_RANGE[1] + 1e-9, 0.1)
    ys = np.arange(0.25, ROOT_IM_RANGE[1] + 1e-9, 0.25)
    pts = [root_xy(x, -0.04)[0] for x in xs] + [root_xy(0.0, y)[0] for y in ys]
    labels = [f"{x:+.1f}" for x in xs] + [f"{y:.2f}i" for y in ys]
    return np.array(pts), labels


def _root_legend() -> tuple[np.ndarray, list[str], list]:
    """The key of the roots view, left of the plane: modes, then boundary colours."""
    labels = [MODE_LABELS[m] for m in MODES] + [
        "Level-1 boundary",
        "Level-2 boundary",
        "Level-3 boundary",
        "zeta 0.1 / 0.5 / 0.7",
        "(SP: zeta rays; DR: zeta,",
        " zeta wn lines, wn circle)",
    ]
    colors = [MODE_COLORS[m] for m in MODES] + [BOUNDARY_COLORS[i] for i in (1, 2, 3)]
    colors += [(110, 110, 110), (200, 200, 200), (200, 200, 200)]
    x = ROOT_RE_STRETCH * ROOT_RE_RANGE[0] - 0.45
    pos = np.array([[x, -ROOT_IM_RANGE[1] + 0.08 * i] for i in range(len(labels))])
    return pos, labels, colors


class ReviewRecording:
    """Logs advisory, modal, handling-quality and flight steps into a .rrd file (file sink, and
    optionally a live gRPC sink for a viewer).

    Cost control (a live entry runs at up to 1000 steps per wall second): per-step series (P,
    the window minimum, the P = 0 line, the roots, the flight context) are buffered and sent as
    columns every ``batch_steps`` steps (``flush()``; about 3 us per row against 60-240 us per
    ``log`` call); the cockpit bars, readout and Levels (about 3 ms per update, BarChart
    tensors) are logged at most once per ``cockpit_period_s`` of mission time (0: every step)
    and always for the last step at ``close()``. Text-log entries and Level changes are logged
    at once."""

    def __init__(
        self,
        path: str | Path,
        *,
        recording_id: str = "reentry_advisory",
        application_id: str = "reentry_advisory",
        cockpit_period_s: float = 1.0,
        batch_steps: int = 200,
        live_url: str | None = None,
        p_ref: float = P_REF,
    ) -> None:
        self.path = Path(path)
        self.p_ref = check_p_ref(p_ref)
        # Rerun opens the file itself: checked just before (a planted link is refused).
        safe_paths.check_output(self.path)
        self.cockpit_period_s = float(cockpit_period_s)
        self.batch_steps = int(batch_steps)
        self.rec = rr.RecordingStream(application_id, recording_id=recording_id)
        self.rec.set_log_time_enabled(False)
        if live_url:
            self.rec.set_sinks(
                rr.FileSink(self.path),
                rr.GrpcSink(live_url),
                default_blueprint=blueprint(self.p_ref),
            )
        else:
            self.rec.save(self.path, default_blueprint=blueprint(self.p_ref))
        self.events = 0
        self.cockpit_updates = 0
        self._xi = 0.0
        self._log_ns: int | None = None
        self._last_adv: AdvisoryStep | None = None
        self._cockpit_t = -np.inf  # mission time of the last cockpit update
        self._cockpit_pending: AdvisoryStep | None = None
        self._neg_ahead = False
        self._levels: dict[str, int] = {}
        self._hq: HqStep | None = None
        self._track: list[tuple[float, float]] = []  # flown ground track [deg]
        self._track_t = -np.inf
        # entity -> (mission times, xi, log times, values); roots: values are (n, 2) blocks
        self._series: dict[str, tuple[list, list, list, list]] = {}
        self._pending_rows = 0
        self._static()

    def _static(self) -> None:
        log = self.rec.log
        for entity, color, width, name in (
            ("stability/p", [255, 80, 0], 2.0, "P now"),
            ("stability/p_min_ahead", [120, 120, 120], 1.0, "min P in the next 60 s"),
            ("stability/zero", [0, 0, 0], 0.5, "P = 0 (stability boundary)"),
            ("stability/p_ref", [229, 57, 53], 0.5, f"P = {self.p_ref:.2f} (cockpit bar base)"),
            ("stability/p_band_5", [70, 130, 200], 1.0, "P 5 % (dispersion)"),
            ("stability/p_band_95", [70, 130, 200], 1.0, "P 95 % (dispersion)"),
        ):
            log(entity, rr.SeriesLines(colors=color, widths=width, names=name), static=True)
        for key, label, _f, unit in FLIGHT_SERIES:
            entity = f"flight/angles/{key}" if key in ("alpha", "bank") else f"flight/{key}"
            log(
                entity,
                rr.SeriesLines(colors=FLIGHT_COLORS[key], widths=1.5, names=f"{label} [{unit}]"),
                static=True,
            )
        for mode in (*MODES, "overall"):
            log(
                HQ_ENTITY[mode],
                rr.StateConfiguration(
                    values=list(LEVEL_STATES),
                    labels=hq_state_labels(mode),
                    colors=list(LEVEL_COLORS),
                ),
                static=True,
            )
        for mode, color in MODE_COLORS.items():
            log(f"roots/{mode}", rr.Points2D.from_fields(colors=color, radii=-3.0), static=True)
        # bars that pin the fixed cockpit scale (transparent, outside the window), and the band
        # 0 < P < p_ref (one bar from the base P = p_ref down to P = 0 across the window)
        span = np.array(WINDOW_SPAN)
        log(
            "cockpit/scale",
            rr.BarChart(
                np.array(COCKPIT_SCALE) - self.p_ref,
                abscissa=span,
                color=(0, 0, 0, 0),
                widths=np.array([1e-6, 1e-6], dtype=np.float32),
            ),
            static=True,
        )
        log(
            "cockpit/boundary",
            rr.BarChart(
                np.array([-self.p_ref]),
                abscissa=span[:1],  # Rerun 0.41 draws a bar from its abscissa to the right
                color=BOUNDARY_BAND_COLOR,
                widths=np.array([span[1] - span[0]], dtype=np.float32),
            ),
            static=True,
        )
        for name, (strips, color) in root_grid().items():
            log(
                f"roots/grid/{name}",
                rr.LineStrips2D([root_xy(p[:, 0], p[:, 1]) for p in strips], colors=color),
                static=True,
            )
        pts, labels = _ticks()
        log(
            "roots/grid/ticks",
            rr.Points2D(pts, labels=labels, radii=-1.0, colors=(200, 200, 200), show_labels=True),
            static=True,
        )
        pos, labels, colors = _root_legend()
        log(
            "roots/grid/legend",
            rr.Points2D(pos, colors=colors, labels=labels, radii=-4.0, show_labels=True),
            static=True,
        )

    def _time(self, mission_time: float, xi: float | None = None) -> None:
        if xi is not None:
            self._xi = float(xi)
        self.rec.set_time("mission_time", duration=float(mission_time))
        self.rec.set_time("xi", sequence=int(round(self._xi)))
        if self._log_ns is not None:
            self.rec.set_time("log_time", timestamp=np.datetime64(int(self._log_ns), "ns"))

    def _row(self, entity: str, t: float, value) -> None:
        ts, xs, ls, vs = self._series.setdefault(entity, ([], [], [], []))
        ts.append(float(t))
        xs.append(int(round(self._xi)))
        ls.append(self._log_ns)
        vs.append(value)
        self._pending_rows += 1

    def text(self, mission_time: float, message: str, level: str = "INFO") -> None:
        """An advisory entry in the text log."""
        self._time(mission_time)
        self.rec.log("advisory", rr.TextLog(message, level=level))
        self.events += 1

    def ros_log(self, mission_time: float, node: str, message: str, level: int) -> None:
        """A node's log line (/rosout, rcl_interfaces/Log ``level``) in the same text log view,
        entity ``advisory/ros``, at the mission time of the latest advisory step."""
        self._time(mission_time)
        text = f"[{node}] {message}"
        self.rec.log("advisory/ros", rr.TextLog(text, level=ROS_LOG_LEVELS.get(level, "INFO")))

    def flush(self) -> None:
        """Send the buffered per-step rows as columns."""
        for entity, (ts, xs, ls, vs) in self._series.items():
            if not ts:
                continue
            indexes = [
                rr.TimeColumn("mission_time", duration=np.asarray(ts)),
                rr.TimeColumn("xi", sequence=np.asarray(xs, dtype=np.int64)),
            ]
            if all(v is not None for v in ls):
                indexes.append(
                    rr.TimeColumn("log_time", timestamp=np.asarray(ls, dtype="datetime64[ns]"))
                )
            if entity.startswith("roots/"):
                cols = rr.Points2D.columns(positions=np.concatenate(vs)).partition(
                    [len(v) for v in vs]
                )
            elif entity == "flight/map/position":
                cols = rr.GeoPoints.columns(positions=np.asarray(vs, dtype=float))
            else:
                cols = rr.Scalars.columns(scalars=np.asarray(vs, dtype=float))
            self.rec.send_columns(entity, indexes=indexes, columns=cols)
            for buf in (ts, xs, ls, vs):
                buf.clear()
        self._pending_rows = 0

    def _maybe_flush(self) -> None:
        if self._pending_rows >= self.batch_steps * 4:
            self.flush()

    # ---- steps ----------------------------------------------------------------------------------
    def log_advisory(self, s: AdvisoryStep) -> None:
        self._xi = float(s.xi)
        self._log_ns = s.log_time_ns
        wt, wp, wv = self._window(s)
        if s.valid:
            self._row("stability/p", s.mission_time, float(s.p))
        self._row("stability/zero", s.mission_time, 0.0)
        self._row("stability/p_ref", s.mission_time, self.p_ref)
        ahead = wv & (wt > 1e-9)
        min_ahead, t_min = np.nan, np.nan
        if ahead.any():
            i = int(np.argmin(wp[ahead]))
            min_ahead, t_min = float(wp[ahead][i]), float(wt[ahead][i])
            self._row("stability/p_min_ahead", s.mission_time, min_ahead)
        now = self._band_now(s)
        if now is not None:  # the dispersion's 5-95 % P band beside P on the P plot
            self._row("stability/p_band_5", s.mission_time, now[0])
            self._row("stability/p_band_95", s.mission_time, now[1])
        if s.mission_time - self._cockpit_t >= self.cockpit_period_s - 1e-9:
            self._log_cockpit(s)
            self._cockpit_pending = None
        else:
            self._cockpit_pending = s
        self._advisory_events(s, min_ahead, t_min)
        self._last_adv = s
        self._maybe_flush()

    @staticmethod
    def _band_now(s: AdvisoryStep) -> tuple[float, float] | None:
        """(5 %, 95 %) P of the dispersion at the bar 'now', or None."""
        if s.band_valid is None or s.band_low is None or s.band_high is None:
            return None
        wt = np.asarray(s.window_time, dtype=float)
        i = np.flatnonzero(np.abs(wt) <= 1e-9)
        if not i.size or not bool(np.asarray(s.band_valid)[i[0]]):
            return None
        return float(s.band_low[i[0]]), float(s.band_high[i[0]])

    @staticmethod
    def _window(s: AdvisoryStep) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Window times [s], P (invalid samples as 0, never NaN) and validity."""
        wt = np.asarray(s.window_time, dtype=float)
        wv = np.asarray(s.window_valid, dtype=bool)
        wp = np.where(wv, np.asarray(s.window_p, dtype=float), 0.0)
        return wt, wp, wv

    def _log_cockpit(self, s: AdvisoryStep) -> None:
        """The cockpit bar graph (past | now | window minimum | ahead: P - p_ref, see
        ``bar_graph``), the readout, the Levels."""
        wt, wp, wv = self._window(s)
        self._log_ns = s.log_time_ns
        self._time(s.mission_time, s.xi)
        self._cockpit_t = s.mission_time
        self.cockpit_updates += 1
        log = self.rec.log
        bars = bar_graph(wt, wp, wv, self.p_ref)
        colors = {"past": PAST_COLOR, "now": NOW_COLOR, "min": MIN_COLOR, "ahead": AHEAD_COLOR}
        for name, color in colors.items():
            m = bars.members(name)
            log(
                f"cockpit/{name}",
                rr.BarChart(bars.height[m], abscissa=wt[m], color=color, widths=_bar_widths(wt[m])),
            )
        log(
            "cockpit/readout",
            rr.TextDocument(
                self._readout(s, wt, wp, wv, bars.i_min), media_type=rr.MediaType.MARKDOWN
            ),
        )
        self._log_levels(s.mission_time)

    def _readout(self, s: AdvisoryStep, wt, wp, wv, i_min: int) -> str:
        lo, hi = COCKPIT_SCALE
        if s.valid:
            state = (
                f"**P = {s.p:+.4f}**: margin {s.p:+.4f} above P = 0 (stable); "
                f"bar {s.p - self.p_ref:+.4f} from the base P = {self.p_ref:.2f}"
            )
            if s.p <= 0:
                state = f"**P = {s.p:+.4f}: UNSTABLE** (P <= 0)"
        else:
            state = f"**P invalid** ({s.invalid_reason or 'no reason given'})"
        lines = [
            f"### ELAPSED TIME T+\u00a0{s.mission_time:.1f}\u00a0s",
            f"xi = {s.xi:,.0f} vehicle lengths",
            state,
        ]
        if i_min >= 0:
            lines.append(f"window min P = {wp[i_min]:+.4f} at {wt[i_min]:+.0f} s (amber bar)")
        hq = self._hq
        if hq is not None:
            lines.append(
                f"**{next_level3_text(next_level3(hq.predicted, s.mission_time), s.mission_time)}**"
            )
        band = self._band_now(s)
        if band is not None:
            lines.append(f"dispersion: P 5-95 % now {band[0]:+.4f} .. {band[1]:+.4f}")
        if s.band_valid is not None:  # a dispersion of the plan: how likely Level 3 ahead
            prob = s.level3_probability_ahead
            when = s.level3_probability_ahead_time
            text = level3_ahead_text(
                math.nan if prob is None else prob,
                math.nan if when is None else when,
                float(wt.max()),
                s.dispersion_draws,
            )
            lines.append(f"**{text}**")
        if s.turning_point:
            lines.append("turning point: GMS slow factor not valid")
        if s.aero_extrapolated:
            lines.append("aerodynamics extrapolated")
        lines.append(
            f"bars: blue past 30 s, red now, amber window minimum, grey next 60 s; "
            f"height P - {self.p_ref:.2f} (up: above, down: below); scale fixed P "
            f"{lo:+.2f}..{hi:+.2f}; red band: 0 < P < {self.p_ref:.2f}, its lower edge P = 0; "
            "invalid samples: no bar"
        )
        return lines[0] + "\n\n" + "  \n".join(lines[1:])  # markdown hard line breaks

    def _log_levels(self, now: float) -> None:
        """The Levels-now readout: one coloured label per mode, overall, and the next region."""
        hq = self._hq
        names = [*MODES, "overall"]
        levels = [
            (hq.overall_level if m == "overall" else hq.levels.get(m, 0)) if hq else 0
            for m in names
        ]
        labels = [
            f"{MODE_LABELS[m]}: {level_text(lv)}" for m, lv in zip(names, levels, strict=True)
        ]
        region = next_level3(hq.predicted, now) if hq else None
        labels.append("next: " + next_level3_text(region, now))
        colors = [level_color(lv) for lv in levels] + [
            level_color(region.level) if region else level_color(1)
        ]
        pos = np.array([[1.8, float(i)] for i in range(len(labels))])
        self.rec.log(
            "levels/now",
            rr.Points2D(pos, colors=colors, labels=labels, radii=-8.0, show_labels=True),
        )

    def _advisory_events(self, s: AdvisoryStep, min_ahead: float, t_min: float) -> None:
        prev = self._last_adv
        t = s.mission_time
        if prev is None:
            self.text(t, f"advisory started at T+ {t:.1f} s (xi = {s.xi:,.0f})")
        if prev is None or prev.valid != s.valid:
            if not s.valid:
                self.text(t, f"P invalid: {s.invalid_reason or 'no reason given'}", "WARN")
            elif prev is not None:
                self.text(t, f"P valid again: {s.p:+.4f}")
        if s.valid and prev is not None and prev.valid and (prev.p > 0) != (s.p > 0):
            if s.p <= 0:
                self.text(t, f"P = {s.p:+.4f} <= 0: unstable (GMS, Eq. 4.29)", "ERROR")
            else:
                self.text(t, f"P = {s.p:+.4f} > 0 again: stable")
        neg = bool(np.isfinite(min_ahead) and min_ahead <= 0)
        if neg and not self._neg_ahead:
            self.text(t, f"P <= 0 ahead: {min_ahead:+.4f} at +{t_min:.0f} s", "WARN")
        self._neg_ahead = neg
        if s.turning_point and (prev is None or not prev.turning_point):
            self.text(t, "modal turning point: GMS slow factor not valid here", "WARN")

    def log_modes(self, s: ModesStep) -> None:
        self._xi = float(s.xi)
        self._log_ns = s.log_time_ns
        for m in s.modes:
            r = np.asarray(m.roots, dtype=complex).ravel()
            r = np.where(r.imag < 0, np.conj(r), r)  # the upper half-plane member of a pair
            self._row(f"roots/{m.name}", s.mission_time, root_xy(r.real, r.imag))
        self._maybe_flush()

    def log_hq(self, s: HqStep) -> None:
        self._log_ns = s.log_time_ns
        self._time(s.mission_time)
        prev = self._hq
        self._hq = s
        items = [*s.levels.items(), ("overall", s.overall_level)]
        for mode, level in items:
            level = int(level)
            old = self._levels.get(mode)
            if old == level:
                continue
            self.rec.log(HQ_ENTITY[mode], rr.StateChange(state=level_state(level)))
            self._levels[mode] = level
            bad, was_bad = level >= 3, (old or 0) >= 3
            reason = s.reasons.get(mode, "")
            if bad and not was_bad:
                msg = f"{mode}: {level_state(level)} region entered" + (
                    f" ({reason})" if reason else ""
                )
                self.text(s.mission_time, msg, "ERROR" if level == 4 else "WARN")
            elif was_bad and not bad:
                self.text(s.mission_time, f"{mode}: back to {level_state(level)}")
        nxt = next_level3(s.predicted, s.mission_time)
        old = next_level3(prev.predicted, prev.mission_time) if prev else None
        if nxt is not None and nxt.start_time > s.mission_time + 0.5:
            if old is None or (old.mode, old.level) != (nxt.mode, nxt.level):
                self.text(
                    s.mission_time, f"predicted: {next_level3_text(nxt, s.mission_time)}", "WARN"
                )

    def log_flight(self, s: FlightStep) -> None:
        """The flight context (SI in, display units out: see FLIGHT_SERIES) and the ground track."""
        self._xi = float(s.xi)
        self._log_ns = s.log_time_ns
        for key, _label, factor, _unit in FLIGHT_SERIES:
            entity = f"flight/angles/{key}" if key in ("alpha", "bank") else f"flight/{key}"
            self._row(entity, s.mission_time, factor * float(getattr(s, key)))
        latlon = (math.degrees(s.latitude), math.degrees(s.longitude))
        self._row("flight/map/position", s.mission_time, latlon)
        if s.mission_time - self._track_t >= TRACK_PERIOD_S - 1e-9:
            self._track_t = s.mission_time
            self._track.append(latlon)
            if len(self._track) >= 2:
                self._time(s.mission_time, s.xi)
                self.rec.log(
                    "flight/map/flown",
                    rr.GeoLineStrings(lat_lon=[self._track], colors=(230, 30, 30), radii=-2.0),
                )
        self._maybe_flush()

    def log_plan(self, latitude: np.ndarray, longitude: np.ndarray) -> None:
        """The planned ground track [rad], static (the thesis assumes it known before flight)."""
        ll = np.c_[
            np.degrees(np.asarray(latitude, float)), np.degrees(np.asarray(longitude, float))
        ]
        ll = ll[np.isfinite(ll).all(axis=1)]
        if len(ll) >= 2:
            step = max(1, len(ll) // 500)
            self.rec.log(
                "flight/map/planned",
                rr.GeoLineStrings(lat_lon=[ll[::step]], colors=(120, 120, 120), radii=-1.5),
                static=True,
            )

    def close(self) -> None:
        """Log the last cockpit state, send buffered rows, finish the file (footer)."""
        if self._cockpit_pending is not None:
            self._log_cockpit(self._cockpit_pending)
            self._cockpit_pending = None
        self.flush()
        self.rec.flush()
        self.rec.disconnect()


def rows_per_entity(path: str | Path) -> dict[str, int]:
    """Row counts per entity of a .rrd read back with Rerun's own reader (footerless files too)."""
    from rerun.chunk import RrdReader

    rows: dict[str, int] = {}
    for ch in RrdReader(str(path)).stream():
        rows[ch.entity_path] = rows.get(ch.entity_path, 0) + ch.num_rows
    return rows


def record_steps(path: str | Path, steps, **kw) -> ReviewRecording:
    """A finished review of ``steps`` ((advisory, modes, hq, flight) tuples, e.g.
    ``synthetic_steps``) at ``path``; ``kw`` go to ReviewRecording (``live_url``, ...)."""
    review = ReviewRecording(path, **kw)
    for adv, modes, hq, flight in steps:
        review.log_flight(flight)
        review.log_advisory(adv)
        review.log_modes(modes)
        review.log_hq(hq)
    review.close()
    return review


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
            t, 100.0 * t, 120e3 - 50.0 * t, 7500.0 - 2.0 * t, math.radians(-1.0),
            25.0 - 0.007 * t, 2e3 + 10.0 * t,
            math.radians(40.0), math.radians(60.0 * math.sin(t / 50.0)), 1.0 + 0.001 * t,
            4e5 * math.exp(-t / 300.0), math.radians(-20.0 + 0.02 * t),
            math.radians(150.0 + 0.05 * t),
        )  # fmt: skip
        out.append((adv, ModesStep(t, 100.0 * t, True, modes), hq, flight))
    return out
