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
    (high - low) / s <= max_steps, ``s`` the smallest such; where that leaves only the two
    ends labelled (one step) and the next finer step needs at most ``max_steps`` + 1, the finer
    one (0..42.6 -> 0..50, not 0..100); a constant gets one step around it, then a margin of
    PAD of the range on each side so that the end labels are drawn inside the plot.
    Non-finite input: (lo, hi) unchanged."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return lo, hi
    lo, hi = min(lo, hi), max(lo, hi)
    span = hi - lo if hi > lo else max(abs(hi), 1.0) * 0.1
    k = math.floor(math.log10(span / max_steps))

    def fit(k: int) -> tuple[float, float, float]:
        s = 10.0**k
        a, b = math.floor(lo / s + 1e-9) * s, math.ceil(hi / s - 1e-9) * s
        if b <= a:
            a, b = a - s / 2, b + s / 2
        return a, b, (b - a) / s

    while fit(k)[2] > max_steps + 1e-9:
        k += 1
    a, b, n = fit(k)
    finer = fit(k - 1)
    if n <= 1 + 1e-9 and finer[2] <= max_steps + 1 + 1e-9:
        a, b = finer[0], finer[1]
    pad = PAD * (b - a)
    return a - pad, b + pad


PAD = 0.03  # [-] margin beyond the end labels, as a fraction of the range
