"""Per-sample percentiles of P over many draws without holding every draw's time series in the
client: a fixed-bin histogram per sample, filled chunk by chunk as the chunks come back.

Bins of ``BIN_WIDTH`` = 0.002 over P in ``P_RANGE`` = [-2, 4) (3,000 bins; uint32 counts, so the
client holds 1966 x 3000 x 4 B = 24 MB for the embedded entry whatever the number of draws,
against 7.9 MB per 1,000 draws for the float32 P table). Values outside the range are counted
apart (``below``, ``above``); a percentile whose order statistics fall there is NaN, and the
counts are in summary.json. The counts are integers summed in any order, so the percentiles do
not depend on the number of workers, the chunk size or the order the chunks finish in.

A percentile is numpy's default ("linear") definition on the sorted values, h = (n - 1) q,
x_(floor h) + (h - floor h) (x_(floor h + 1) - x_(floor h)), with each order statistic x_(k)
placed inside its bin as if the bin's c values were spread evenly, at (r + 1/2)/c of the bin for
the bin's r-th value. The true order statistic is in the same bin, so the error is below one
bin width (0.002 in P; tested against the exact percentiles).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

P_RANGE = (-2.0, 4.0)
BIN_WIDTH = 0.002


@dataclass
class SampleHistogram:
    """counts (n_samples, n_bins) of the finite values per sample and bin; below/above
    (n_samples,): finite values outside [lo, lo + n_bins width)."""

    counts: np.ndarray
    below: np.ndarray
    above: np.ndarray
    lo: float
    width: float

    @classmethod
    def empty(
        cls, n_samples: int, value_range: tuple[float, float] = P_RANGE, width: float = BIN_WIDTH
    ) -> SampleHistogram:
        n_bins = int(round((value_range[1] - value_range[0]) / width))
        return cls(
            np.zeros((n_samples, n_bins), dtype=np.uint32),
            np.zeros(n_samples, dtype=np.int64),
            np.zeros(n_samples, dtype=np.int64),
            float(value_range[0]),
            float(width),
        )

    @property
    def n_bins(self) -> int:
        return self.counts.shape[1]

    @property
    def n(self) -> np.ndarray:
        """Finite values per sample (n_samples,)."""
        return self.counts.sum(axis=1, dtype=np.int64) + self.below + self.above

    def add(self, values: np.ndarray) -> None:
        """Count values (n_draws, n_samples); NaN and inf are not counted."""
        v = np.asarray(values, dtype=np.float64)
        ok = np.isfinite(v)
        b = np.floor((np.where(ok, v, self.lo) - self.lo) / self.width).astype(np.int64)
        self.below += (ok & (b < 0)).sum(axis=0)
        self.above += (ok & (b >= self.n_bins)).sum(axis=0)
        inside = ok & (b >= 0) & (b < self.n_bins)
        cols = np.broadcast_to(np.arange(v.shape[1]), v.shape)[inside]
        np.add.at(self.counts, (cols, b[inside]), 1)

    def percentiles(self, qs) -> dict[float, np.ndarray]:
        """Per sample the q-th percentile (q in percent) of the counted values (module
        docstring); NaN where fewer than 2 values or an order statistic is out of range."""
        n = self.n
        out = {float(q): np.full(n.size, np.nan) for q in qs}
        for j in np.flatnonzero(n >= 2):
            cum = self.below[j] + np.cumsum(self.counts[j], dtype=np.int64)
            for q in qs:
                h = float(q) / 100.0 * (n[j] - 1)
                k = int(np.floor(h))
                a = self._order_statistic(j, cum, k)
                b = self._order_statistic(j, cum, min(k + 1, n[j] - 1))
                out[float(q)][j] = a + (h - k) * (b - a)
        return out

    def _order_statistic(self, j: int, cum: np.ndarray, k: int) -> float:
        """The k-th smallest (0-based) value of sample j, placed within its bin."""
        if k < self.below[j] or k >= cum[-1]:
            return np.nan
        b = int(np.searchsorted(cum, k, side="right"))  # the first bin with cum > k
        c = int(self.counts[j, b])
        r = k - (cum[b] - c)
        return self.lo + self.width * (b + (r + 0.5) / c)
