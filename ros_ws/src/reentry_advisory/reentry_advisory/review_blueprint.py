"""The Rerun review's blueprint (its views, titled with quantity and unit) and the static
geometry of the roots view: constant-damping rays and the MIL-F-8785C Level boundaries."""

from __future__ import annotations

import math

import numpy as np
import rerun.blueprint as rrb

from reentry_advisory.review_style import (
    COCKPIT_SCALE,
    FLIGHT_SERIES,
    MODE_COLORS,
    MODE_LABELS,
    MODES,
    ROOT_IM_RANGE,
    ROOT_RE_RANGE,
    ROOT_RE_STRETCH,
    root_xy,
)
from reentry_gms.advisory.bar_graph import P_REF, check_p_ref


def _view_titles(p_ref: float = P_REF) -> dict[str, str]:
    lo, hi = COCKPIT_SCALE
    return {
        "cockpit": (
            f"Cockpit P: bar = P - {p_ref:.2f} | red band: 0 < P < {p_ref:.2f}, bottom edge "
            f"P = 0 (Eq. 4.29 second-order boundary) | amber: window min | x: s from now | fixed P "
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
