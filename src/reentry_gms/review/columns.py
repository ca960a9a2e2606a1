"""The review's buffered cockpit frames sent to Rerun as columns (no ROS).

A cockpit frame is eight rows (six bar charts, the readout, the Levels now). Logged row by row
with ``rr.log`` it cost about 5 ms (Rerun converts each bar chart's tensors in Python, one per
call); buffered and sent here as one chunk per entity it costs a fraction of that, with the
same rows: timelines as ``ReviewRecording._time`` sets them, components as Rerun's own
conversion makes them (tests/ros/test_rerun_arrays.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import rerun as rr

from reentry_gms.review.rerun_arrays import color, repeat, tensors_f64
from reentry_gms.review.style import BOUNDARY_BAND_COLOR, MIN_COLOR, SECONDS_TIMELINE

PAST_COLOR, NOW_COLOR, AHEAD_COLOR = (90, 140, 200), (230, 30, 30), (150, 150, 150)
"""The cockpit bars: the past, the current instant, the look-ahead (the minimum: MIN_COLOR)."""
BAR_GROUPS = ("past", "now", "min", "ahead")  # bar_graph's members, one entity each
CHART_COLORS = {
    name: color(c)
    for name, c in (
        ("scale", (0, 0, 0, 0)),  # two transparent bars that pin the y range
        ("boundary", BOUNDARY_BAND_COLOR),
        ("past", PAST_COLOR),
        ("now", NOW_COLOR),
        ("min", MIN_COLOR),
        ("ahead", AHEAD_COLOR),
    )
}
"""Bar chart -> its colour, packed as Rerun packs it."""
SCALE_WIDTHS = np.array([1e-6, 1e-6])  # [s] the scale bars: invisible
COCKPIT_ENTITIES = (*(f"cockpit/{k}" for k in (*CHART_COLORS, "readout")), "levels/now")
_WIDTHS = "BarChart:widths"


@dataclass
class CockpitFrame:
    """One cockpit update: per bar chart (CHART_COLORS' names) its values (P - p_ref),
    abscissa [s from now] and widths [s]; the readout markdown; the Levels-now labels and
    colours (packed RGBA)."""

    mission_time: float  # [s]
    xi: int  # [-] vehicle lengths, rounded (the xi timeline)
    log_ns: int | None  # ROS reception time [ns since epoch], None without one
    charts: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]
    readout: str
    labels: list[str]
    colors: list[int]


def time_columns(ts, xs, ls) -> list[rr.TimeColumn]:
    """Index columns of buffered rows: mission time [s], whole seconds, xi and, when every
    row has one, the reception time [ns since epoch] (the timelines ``_time`` sets)."""
    ts = np.asarray(ts, dtype=float)
    indexes = [
        rr.TimeColumn("mission_time", duration=ts),
        rr.TimeColumn(SECONDS_TIMELINE, sequence=np.floor(ts).astype(np.int64)),
        rr.TimeColumn("xi", sequence=np.asarray(xs, dtype=np.int64)),
    ]
    if all(v is not None for v in ls):
        indexes.append(rr.TimeColumn("log_time", timestamp=np.asarray(ls, dtype="datetime64[ns]")))
    return indexes


def send_cockpit(rec: rr.RecordingStream, frames: list[CockpitFrame]) -> None:
    """``frames`` as one column chunk per cockpit entity (a row per frame)."""
    indexes = time_columns(
        [f.mission_time for f in frames], [f.xi for f in frames], [f.log_ns for f in frames]
    )
    for name, packed in CHART_COLORS.items():
        values, abscissa, widths = zip(*(f.charts[name] for f in frames), strict=True)
        cols = rr.BarChart.columns(
            values=tensors_f64(values),
            abscissa=tensors_f64(abscissa),
            color=repeat(packed, len(frames)),
            widths=np.concatenate(widths).astype(np.float32),
        )
        n_bars = [len(w) for w in widths]  # widths: one per bar, the rest one per frame
        cols = [
            c.partition(n_bars) if c.component_descriptor().component == _WIDTHS else c
            for c in cols
        ]
        rec.send_columns(f"cockpit/{name}", indexes=indexes, columns=cols)
    rec.send_columns(
        "cockpit/readout",
        indexes=indexes,
        columns=rr.TextDocument.columns(
            text=[f.readout for f in frames],
            media_type=[rr.MediaType.MARKDOWN] * len(frames),
        ),
    )
    n = [len(f.labels) for f in frames]
    pos = np.concatenate([np.c_[np.full(k, 1.8), np.arange(k, dtype=float)] for k in n])
    points = rr.Points2D.columns(
        positions=pos,
        colors=np.concatenate([np.asarray(f.colors, dtype=np.uint32) for f in frames]),
        labels=[label for f in frames for label in f.labels],
    ).partition(n)
    once = rr.Points2D.columns(radii=[-8.0] * len(frames), show_labels=[True] * len(frames))
    rec.send_columns("levels/now", indexes=indexes, columns=[*points, *once])
