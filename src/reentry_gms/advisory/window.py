"""The cockpit window (thesis Sec. 4.5, Figs. 4-17 to 4-19): P bars at relative times
``-past .. +future`` every ``step`` around mission time now.

Past bars are the node's own P of the received state nearest to ``now + r`` (within a quarter
step), rebuilt from the plan where there is no live sample; the bar at 0 is P now; future bars
come from the plan, or from a prediction where it covers them. Each bar carries its source
(``SOURCE_*``, equal to the StabilityAdvisory message's constants).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from reentry_gms.errors import InputError

# Bar sources: the values of StabilityAdvisory.SOURCE_* (reentry_msgs).
SOURCE_HISTORY = 0  # computed live from a received flight state
SOURCE_NOW = 1  # the current sample
SOURCE_PLAN = 2  # taken from the plan's analysis
SOURCE_PREDICTOR = 3  # from the 3-DOF predictor

TOLERANCE_STEPS = 0.25  # a past bar takes a live sample within this many steps of its time
MAX_BARS = 10_000  # bars in one window (91 by default; each message carries them all)


@dataclass
class SeriesP:
    """P of an analysed trajectory (the plan or a prediction), for linear interpolation."""

    t: np.ndarray  # [s] mission time
    p: np.ndarray  # [-] P (0 where invalid)
    valid: np.ndarray  # bool

    @classmethod
    def from_analysis(cls, analysis) -> SeriesP:
        """From a StabilityModel.analyze() or .p_along() result (fields t, p, valid)."""
        t = np.asarray(analysis.t, dtype=float)
        valid = np.asarray(analysis.valid, dtype=bool) & np.isfinite(np.asarray(analysis.p, float))
        return cls(t, np.where(valid, np.asarray(analysis.p, float), 0.0), valid)

    def at(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """P and validity at mission times [s]: linear between rows, valid if both rows are
        (or the time is a valid row's own)."""
        times = np.asarray(times, dtype=float)
        inside = (times >= self.t[0]) & (times <= self.t[-1])
        if self.t.size < 2:
            hit = inside & np.isclose(times, self.t[0])
            return np.where(hit, self.p[0], 0.0), hit & self.valid[0]
        # The invalid rows' indicator interpolated is exactly 0 only where both neighbouring
        # rows are valid, or on a valid row itself (np.interp returns a row's value at its time).
        valid = inside & (np.interp(times, self.t, self._invalid) == 0.0)
        return np.where(valid, np.interp(times, self.t, self.p), 0.0), valid

    @functools.cached_property
    def _invalid(self) -> np.ndarray:
        return (~np.asarray(self.valid, dtype=bool)).astype(float)

    def covers(self, times: np.ndarray) -> np.ndarray:
        """Which mission times [s] lie within the series' time span."""
        times = np.asarray(times, dtype=float)
        return (times >= self.t[0]) & (times <= self.t[-1])


class History:
    """The live P samples (mission time order) kept for the window's past bars: arrays ``t``
    [s], ``p`` [-] and ``valid``, a bit more than ``keep_s`` seconds before the latest sample.

    Held in preallocated arrays, trimmed in chunks (amortised O(1) per sample), so a window
    reads them without a conversion."""

    def __init__(self, keep_s: float) -> None:
        self.keep_s = float(keep_s)
        self._t = np.empty(256)
        self._p = np.empty(256)
        self._valid = np.empty(256, dtype=bool)
        self._n = 0

    @property
    def t(self) -> np.ndarray:
        return self._t[: self._n]

    @property
    def p(self) -> np.ndarray:
        return self._p[: self._n]

    @property
    def valid(self) -> np.ndarray:
        return self._valid[: self._n]

    def add(self, t: float, p: float, valid: bool) -> None:
        """One sample; an invalid or non-finite P is stored as 0, not valid."""
        ok = bool(valid) and math.isfinite(p)
        n, horizon = self._n, float(t) - self.keep_s
        if n >= 64 and self._t[32] < horizon:
            cut = int(np.searchsorted(self._t[:n], horizon))
            n -= cut
            for a in (self._t, self._p, self._valid):
                a[:n] = a[cut : cut + n]
        if n == self._t.size:  # more than keep_s holds at this rate: grow
            self._t, self._p, self._valid = (
                np.concatenate([a, np.empty_like(a)]) for a in (self._t, self._p, self._valid)
            )
        self._t[n], self._p[n], self._valid[n] = float(t), float(p) if ok else 0.0, ok
        self._n = n + 1

    def clear(self) -> None:
        self._n = 0

    def __len__(self) -> int:
        return self._n


@dataclass(frozen=True)
class Bars:
    """One window: per bar P [-], validity and source; the minimum valid P and its relative time
    [s] (0, 0 when no bar is valid)."""

    p: np.ndarray
    valid: np.ndarray
    source: np.ndarray  # uint8, SOURCE_*
    min_p: float
    min_time: float


class CockpitWindow:
    """Bars at ``rel`` = ``step * (-n_past .. n_future)`` [s] around now."""

    def __init__(self, past_s: float, future_s: float, step_s: float) -> None:
        finite = all(math.isfinite(x) for x in (past_s, future_s, step_s))
        if not (finite and past_s >= 0 and future_s >= 0 and step_s > 0):
            raise InputError(
                "parameters window_past_s, window_future_s >= 0 and window_step_s > 0, finite"
            )
        bars = (past_s + future_s) / step_s + 1
        if bars > MAX_BARS:
            raise InputError(
                f"parameters window_past_s {past_s:g}, window_future_s {future_s:g}, window_step_s "
                f"{step_s:g}: {bars:.3g} bars, at most {MAX_BARS}"
            )
        n_past, n_future = int(round(past_s / step_s)), int(round(future_s / step_s))
        self.past_s, self.future_s, self.step = float(past_s), float(future_s), float(step_s)
        self.rel = step_s * np.arange(-n_past, n_future + 1, dtype=float)  # [s]
        self.i_now = n_past
        self.tolerance = TOLERANCE_STEPS * step_s

    def history(self) -> History:
        """A History that keeps what the past bars need (the past plus two steps)."""
        return History(self.past_s + 2.0 * self.step)

    def bars(
        self,
        now: float,
        p_now: float | None,
        history: History,
        plan: SeriesP | None,
        prediction: SeriesP | None = None,
    ) -> Bars:
        """The window at mission time now [s]; ``p_now`` None (or non-finite) = no valid P now."""
        n, i_now = self.rel.size, self.i_now
        times = now + self.rel
        if plan is not None:
            p, valid = plan.at(times)  # new arrays: filled in place below
        else:
            p, valid = np.zeros(n), np.zeros(n, dtype=bool)
        source = np.full(n, SOURCE_PLAN, dtype=np.uint8)
        if len(history) and i_now:
            self._past_from_history(times[:i_now], history, p, valid, source)
        ok = p_now is not None and math.isfinite(p_now)
        p[i_now], valid[i_now] = (float(p_now), True) if ok else (0.0, False)
        source[i_now] = SOURCE_NOW
        if prediction is not None:
            fut = slice(i_now + 1, n)
            pp, pv = prediction.at(times[fut])
            covered = prediction.covers(times[fut])
            p[fut] = np.where(covered, pp, p[fut])
            valid[fut] = np.where(covered, pv, valid[fut])
            source[fut] = np.where(covered, SOURCE_PREDICTOR, source[fut])
        min_p = min_time = 0.0
        if valid.any():
            i = int(np.argmin(np.where(valid, p, np.inf)))
            min_p, min_time = float(p[i]), float(self.rel[i])
        return Bars(p, valid, source, min_p, min_time)

    def _past_from_history(self, target, history, p, valid, source) -> None:
        """Past bars (in place) from the live sample nearest each target time, where one lies
        within the tolerance."""
        ht = history.t
        if ht.size == 1:
            nearest = np.zeros(target.size, dtype=int)
            dist = np.abs(ht[0] - target)
        else:
            hi = np.clip(np.searchsorted(ht, target), 1, ht.size - 1)
            lo = hi - 1
            d_hi, d_lo = np.abs(ht[hi] - target), np.abs(ht[lo] - target)
            nearest = np.where(d_hi < d_lo, hi, lo)
            dist = np.minimum(d_hi, d_lo)
        found = dist <= self.tolerance
        if found.any():
            k = self.i_now
            idx = nearest[found]
            p[:k][found] = history.p[idx]
            valid[:k][found] = history.valid[idx]
            source[:k][found] = SOURCE_HISTORY
