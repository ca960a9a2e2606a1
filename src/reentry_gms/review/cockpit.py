"""The review's cockpit frame: when one is drawn, and the bar graph's y range.

The bars are P - p_ref (``reentry_gms.advisory.bar_graph``). Their y range follows the window
(``cockpit_range``): rounded out to ``COCKPIT_STEP`` around the bars and the base, so the
differences between the last 30 s and the next 60 s fill the view and carry several ticks (on
the fixed P -0.25..+1.25 scale a window with P 0.60..0.65 drew a thin strip with one "0" tick),
and the range does not jitter with every small change of P.
"""

from __future__ import annotations

import math

import numpy as np

COCKPIT_STEP = 0.05  # [-] the y range of the bars is a multiple of this
COCKPIT_MARGIN = 0.01  # [-] at least this much room above and below the bars


def cockpit_due(t: float, last_t: float, period_s: float) -> bool:
    """A cockpit frame at mission time ``t`` [s]: ``period_s`` or more after the last frame
    (``last_t``), or mission time went back (a seek or loop of the player: the cockpit shows
    the new time at once instead of waiting until ``t`` passes ``last_t`` again)."""
    return t - last_t >= period_s - 1e-9 or t < last_t


def cockpit_frames_expected(times: np.ndarray, period_s: float) -> int:
    """Cockpit frames a review draws for advisory steps at ``times`` [s] (``cockpit_due``), plus
    the last step, drawn at close when it was not a frame."""
    last, frames = -np.inf, 0
    ts = np.asarray(times, dtype=float)
    for t in ts:
        if cockpit_due(float(t), last, period_s):
            frames, last = frames + 1, float(t)
    if ts.size and last != float(ts[-1]):
        frames += 1
    return frames


def cockpit_range(heights: np.ndarray, step: float = COCKPIT_STEP) -> tuple[float, float]:
    """(low, high) [-] of the bar graph's y axis (bar heights P - p_ref): the bars and 0 (the
    base) with at least COCKPIT_MARGIN around them, rounded out to multiples of ``step``."""
    h = np.asarray(heights, dtype=float)
    h = h[np.isfinite(h)]
    lo = min(float(h.min()) if h.size else 0.0, 0.0) - COCKPIT_MARGIN
    hi = max(float(h.max()) if h.size else 0.0, 0.0) + COCKPIT_MARGIN
    return math.floor(lo / step) * step, math.ceil(hi / step) * step
