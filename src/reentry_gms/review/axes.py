"""Plot y ranges that carry tick labels at the review's plot sizes.

Rerun's time-series plots label only grid lines at powers of ten, and only those at least
about 40 px apart: a flight-context plot about 120 px high over 58..72 km of altitude (grid
lines 1 km, 9 px apart; 10 km, one in range) showed no altitude value at all. The review pins
each plot's y range to ``readable_range`` of the data: the smallest power-of-ten step ``s``
for which the data fits in at most ``max_steps`` steps, the range rounded out to multiples of
``s`` (so 2 to ``max_steps`` + 1 labelled lines, at least H / max_steps apart).
"""

from __future__ import annotations

import math

MAX_STEPS = 4  # labelled grid intervals per plot: >= 30 px each at 120 px of plot height


def readable_range(lo: float, hi: float, max_steps: int = MAX_STEPS) -> tuple[float, float]:
    """(low, high) around [lo, hi] (any units), both multiples of a power of ten ``s`` with
    (high - low) / s <= max_steps, ``s`` the smallest such; a constant gets one step around it.
    Non-finite input: (lo, hi) unchanged."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return lo, hi
    lo, hi = min(lo, hi), max(lo, hi)
    span = hi - lo if hi > lo else max(abs(hi), 1.0) * 0.1
    k = math.floor(math.log10(span / max_steps))
    while True:
        s = 10.0**k
        a, b = math.floor(lo / s + 1e-9) * s, math.ceil(hi / s - 1e-9) * s
        if b <= a:
            a, b = a - s / 2, b + s / 2
        if (b - a) / s <= max_steps + 1e-9:
            return a, b
        k += 1
