"""The Rerun review's blueprint: its views, titled with quantity and unit (the roots view's
geometry is in ``reentry_gms.review.geometry``)."""

from __future__ import annotations

import rerun.blueprint as rrb

from reentry_gms.advisory.bar_graph import P_REF, check_p_ref
from reentry_gms.review.style import (
    COCKPIT_SCALE,
    FLIGHT_SERIES,
    ROOT_IM_RANGE,
    ROOT_RE_RANGE,
    ROOT_RE_STRETCH,
    SECONDS_TIMELINE,
    flight_view,
)


def _view_titles(p_ref: float = P_REF) -> dict[str, str]:
    return {
        "cockpit": (
            f"Cockpit: bar = P - {p_ref:.2f} vs s from now | red band 0 < P < {p_ref:.2f}, "
            "bottom edge P = 0 (Eq. 4.29 second-order boundary) | amber: window min"
        ),
        "p": "P [-] (Eq. 4.29) vs T+ [s] (timeline xi: vs vehicle lengths)",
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
    trail = [
        rrb.VisibleTimeRange(
            SECONDS_TIMELINE,
            start=rrb.TimeRangeBoundary.cursor_relative(seq=-30),
            end=rrb.TimeRangeBoundary.cursor_relative(),
        ),
        rrb.VisibleTimeRange(
            "mission_time",
            start=rrb.TimeRangeBoundary.cursor_relative(seconds=-30.0),
            end=rrb.TimeRangeBoundary.cursor_relative(),
        ),
    ]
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
            origin="/" + flight_view(key),
            name=f"{label} [{unit}]" if key != "alpha" else "alpha, bank [deg] (orange, cyan)",
            axis_x=whole,
            plot_legend=rrb.PlotLegend(visible=False),  # the y-range pins have no name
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
            row_shares=[3.1, 2.8, 4.1],
        ),
        rrb.TimePanel(timeline=SECONDS_TIMELINE, play_state="following", state="collapsed"),
        collapse_panels=True,
    )
