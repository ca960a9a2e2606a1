"""The cockpit bar graph's geometry (thesis Sec. 4.5, Figs. 4-17..4-19) on a fixed, stated scale.

P (Eq. 4.29) moves slowly: over the Orbiter 049 entry it stays within 0.60..1.18 and changes by
about 0.02 (median) within the 90 s window, so bars drawn from P = 0 all look alike. The bars are
therefore drawn from a stated reference ``p_ref`` (a display choice, not a stability criterion:
the rerun_recorder's parameter ``cockpit_p_ref``, default ``P_REF``): a bar's height is
``P - p_ref``, up where P is above the reference, down where it is below. The scale is fixed
at P = ``P_RANGE`` (bar coordinates ``P_RANGE - p_ref``); the band between P = 0 and P = p_ref
is marked, its lower edge is the stability boundary P = 0. The window minimum is drawn apart.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from reentry_gms.errors import InputError

P_RANGE = (-0.25, 1.25)  # [-] fixed P range of the bar graph and of the P plots
P_REF = 0.5  # [-] default bar base (display reference)
GROUPS = ("past", "now", "min", "ahead")  # drawing groups, each in its own colour


def check_p_ref(p_ref: float) -> float:
    """The bar base as a float; InputError unless 0 <= p_ref < P_RANGE[1] (finite)."""
    p = float(p_ref)
    if not (math.isfinite(p) and 0.0 <= p < P_RANGE[1]):
        raise InputError(
            f"parameter cockpit_p_ref {p_ref!r}: the bar base P, 0 <= P < {P_RANGE[1]:g}"
        )
    return p


@dataclass(frozen=True)
class BarGraph:
    """One window drawn: per bar its time from now [s], height P - p_ref [-] (0, i.e. no bar,
    where P is not valid), validity and group (``GROUPS``); the window minimum's index (-1:
    no valid bar)."""

    rel: np.ndarray
    height: np.ndarray
    valid: np.ndarray
    group: np.ndarray  # str, one of GROUPS
    i_min: int
    p_ref: float

    @property
    def scale(self) -> tuple[float, float]:
        """The fixed scale in bar coordinates: P_RANGE - p_ref."""
        return P_RANGE[0] - self.p_ref, P_RANGE[1] - self.p_ref

    @property
    def boundary(self) -> float:
        """Bar coordinate of the stability boundary P = 0: -p_ref."""
        return -self.p_ref

    def members(self, group: str) -> np.ndarray:
        """Mask of the bars of one group."""
        return self.group == group


def bar_graph(rel, p, valid, p_ref: float = P_REF) -> BarGraph:
    """The bar graph of a cockpit window: ``rel`` [s] relative times (0 = now), ``p`` [-] P per
    bar, ``valid`` per bar; ``p_ref`` [-] the bar base (``check_p_ref``)."""
    p_ref = check_p_ref(p_ref)
    rel = np.asarray(rel, dtype=float)
    valid = np.asarray(valid, dtype=bool) & np.isfinite(np.asarray(p, dtype=float))
    pv = np.where(valid, np.asarray(p, dtype=float), p_ref)
    i_min = int(np.argmin(np.where(valid, pv, np.inf))) if valid.any() else -1
    now = np.abs(rel) <= 1e-9
    group = np.where(rel < 0, "past", "ahead").astype(object)
    if i_min >= 0:
        group[i_min] = "min"
    group[now] = "now"  # the minimum at now stays the red bar 'now'
    return BarGraph(rel, pv - p_ref, valid, group.astype(str), i_min, p_ref)
