"""How the report draws and records its figures: the model stamp every figure carries, mission-time
marks along paths, dense oscillations drawn as envelopes, and the list of figures written with the
labels of their axes (what tests/core/test_report.py checks)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from reentry_gms.io import safe_paths  # noqa: E402

ALPHA_PARAM_LABEL = {"cl_alpha": "C_L_alpha", "cm_alpha": "C_m_alpha", "cm_q": "C_m_q"}
ALPHA_PARAM_FIELD = {"cl_alpha": "cl_alpha", "cm_alpha": "cm_alpha_l", "cm_q": "cm_q_l"}

COCKPIT_TIMES = (30.0, 200.0, 400.0)  # [s] thesis Figs. 4-17..4-19
COCKPIT_PAST, COCKPIT_AHEAD = 30.0, 60.0  # [s] the display's window (thesis Sec. 4.5)
DENSE_CROSSINGS = 40  # more zero crossings than this in a panel (20 cycles): plot its envelope
ENTRY_MARK_STEP = 250.0  # [s] time marks along the entry's paths (Figs. 7-1, 7-2)
STUDY_MARK_STEP = 25.0  # [s] time marks along the Sec. 7.3 root paths (0..100 s)

#: the model the thesis' analyses are re-done with
THESIS_MODEL = "thesis"
#: what each figure's model stamp says, by the model's name
MODEL_STAMPS = {
    "thesis": "thesis (App. A as printed)",
    "consistent": "consistent",
    "sixdof": "sixdof (6-DOF Jacobian, the advisory's default)",
}
STAMP_NO_MODEL = "none (the trajectory flown)"
STAMP_STUDY = "none (generic second-order roots of Sec. 7.3)"


def model_stamp(*models: str) -> str:
    """The model line of a figure: the stamps of ``models`` joined by " vs "."""
    return " vs ".join(MODEL_STAMPS.get(m, m) for m in models)


@dataclass(frozen=True)
class TimeMark:
    """A mission-time mark drawn on a path: t [s] and the point (x, y) in the axes' units."""

    t: float
    x: float
    y: float


@dataclass(frozen=True)
class AxesLabels:
    """What one Matplotlib axes of a report figure says (checked by the tests)."""

    title: str
    xlabel: str
    ylabel: str
    time_marks: tuple[TimeMark, ...] = ()


class FigureList(list):
    """The figure paths written, with the labels of every axes of each (colour bars apart) and
    the model each shows (its stamp)."""

    def __init__(self) -> None:
        super().__init__()
        self.axes: dict[str, list[AxesLabels]] = {}
        self.models: dict[str, str] = {}


def save(fig, out: Path, name: str, figs: list[Path], model: str, tight: bool = True) -> None:
    """Write the figure, stamped with the model it shows (bottom right), and record its axes'
    labels and time marks and the stamp in ``figs``."""
    p = out / name
    fig.text(0.995, 0.003, f"stability model: {model}", ha="right", va="bottom", fontsize=7,
             color="0.25")  # fmt: skip
    if isinstance(figs, FigureList):
        figs.axes[name] = [
            AxesLabels(
                a.get_title() or fig.get_suptitle(),
                shared_xlabel(a),
                a.get_ylabel(),
                tuple(getattr(a, "report_time_marks", ())),
            )
            for a in fig.axes
            if a.get_label() != "<colorbar>"
        ]
        figs.models[name] = model
    if tight:
        fig.tight_layout(rect=(0, 0.02, 1, 1))
    with safe_paths.open_output(p, "wb", root=out) as f:
        fig.savefig(f, dpi=80, format=p.suffix.lstrip("."))
    plt.close(fig)
    figs.append(p)


def shared_xlabel(ax) -> str:
    """The x label of an axes, or of the axes it shares its x axis with (sharex=True panels
    carry the label once, under the bottom one)."""
    return ax.get_xlabel() or next(
        (a.get_xlabel() for a in ax.get_shared_x_axes().get_siblings(ax) if a.get_xlabel()), ""
    )


def time_marks(ax, t, x, y, step: float, fmt: str = "{:.0f} s", **style) -> tuple[TimeMark, ...]:
    """Mark the path (x(t), y(t)) at every multiple of ``step`` [s] inside t's span (at the
    sample nearest each, skipped where the point is not finite or outside the axes' limits when
    they are set later): a dot and the time as text. Returns the marks (also kept on the axes
    as ``report_time_marks`` for the figure list)."""
    t, x, y = (np.asarray(v, float) for v in (t, x, y))
    marks = []
    finite = np.isfinite(t)
    if finite.any():
        t0, t1 = float(np.nanmin(t)), float(np.nanmax(t))
        for tm in np.arange(math.ceil(t0 / step) * step, t1 + 1e-9, step):
            i = int(np.nanargmin(np.where(finite, np.abs(t - tm), np.inf)))
            if np.isfinite(x[i]) and np.isfinite(y[i]):
                marks.append(TimeMark(float(t[i]), float(x[i]), float(y[i])))
    color = style.pop("color", "k")
    if marks:
        ax.plot([m.x for m in marks], [m.y for m in marks], "o", color=color, ms=3, zorder=3)
    for m in marks:
        ax.annotate(fmt.format(m.t), (m.x, m.y), xytext=(3, 3), textcoords="offset points",
                    fontsize=6, color=color, annotation_clip=True)  # fmt: skip
    ax.report_time_marks = (*getattr(ax, "report_time_marks", ()), *marks)
    return tuple(marks)


def plot_dense(ax, x, y, *args, **kw) -> None:
    """Plot y(x); a fast oscillation over a long span (more than DENSE_CROSSINGS zero
    crossings, a solid fill at figure resolution) is drawn as its envelope instead: the max and
    min of y in 300 bins of x, the label marked "(envelope)"."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    crossings = int(np.count_nonzero(np.diff(np.signbit(y[np.isfinite(y)]))))
    if crossings <= DENSE_CROSSINGS or x.size < 600:
        ax.plot(x, y, *args, **kw)
        return
    edges = np.linspace(x[0], x[-1], 301)
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, 299)
    hi = np.full(300, np.nan)
    lo = np.full(300, np.nan)
    np.fmax.at(hi, idx, y)
    np.fmin.at(lo, idx, y)
    xc = 0.5 * (edges[1:] + edges[:-1])
    label = kw.pop("label", None)
    ax.plot(xc, hi, *args, label=f"{label} (envelope)" if label else None, **kw)
    ax.plot(xc, lo, *args, **kw)
