"""The cockpit window (thesis Sec. 4.5, Figs. 4-17 to 4-19): P bars at relative times
``-past .. +future`` every ``step`` around mission time now.

Past bars are the node's own P of the received state nearest to ``now + r`` (within a quarter
step), rebuilt from the plan where there is no live sample; the bar at 0 is P now; future bars
come from the plan, or from a prediction where it covers them. Each bar carries its source
(``SOURCE_*``, equal to the StabilityAdvisory message's constants).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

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
        """P and validity at mission times [s]: linear between rows, valid if both rows are."""
        times = np.asarray(times, dtype=float)
        inside = (times >= self.t[0]) & (times <= self.t[-1])
        if self.t.size < 2:
            hit = inside & np.isclose(times, self.t[0])
            return np.where(hit, self.p[0], 0.0), hit & self.valid[0]
        hi = np.clip(np.searchsorted(self.t, times, side="left"), 1, self.t.size - 1)
        lo = hi - 1
        exact_lo = times == self.t[lo]
        valid = inside & ((self.valid[lo] & self.valid[hi]) | (exact_lo & self.valid[lo]))
        valid |= inside & (times == self.t[hi]) & self.valid[hi]
        p = np.interp(times, self.t, self.p)
        return np.where(valid, p, 0.0), valid

    def covers(self, times: np.ndarray) -> np.ndarray:
        """Which mission times [s] lie within the series' time span."""
        times = np.asarray(times, dtype=float)
        return (times >= self.t[0]) & (times <= self.t[-1])


@dataclass
class History:
    """The live P samples (mission time order) kept for the window's past bars.

    Keeps a bit more than ``keep_s`` seconds before the latest sample; trims in chunks
    (amortised O(1) per sample)."""

    keep_s: float  # [s]
    t: list[float] = field(default_factory=list)
    p: list[float] = field(default_factory=list)
    valid: list[bool] = field(default_factory=list)

    def add(self, t: float, p: float, valid: bool) -> None:
        """One sample; an invalid or non-finite P is stored as 0, not valid."""
        ok = bool(valid) and math.isfinite(p)
        self.t.append(float(t))
        self.p.append(float(p) if ok else 0.0)
        self.valid.append(ok)
        horizon = float(t) - self.keep_s
        if len(self.t) > 64 and self.t[32] < horizon:
            cut = bisect.bisect_left(self.t, horizon)
            del self.t[:cut], self.p[:cut], self.valid[:cut]

    def clear(self) -> None:
        self.t.clear()
        self.p.clear()
        self.valid.clear()

    def __len__(self) -> int:
        return len(self.t)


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
        p = np.zeros(n)
        valid = np.zeros(n, dtype=bool)
        source = np.full(n, SOURCE_PLAN, dtype=np.uint8)
        times = now + self.rel
        if plan is not None:
            p[:], valid[:] = plan.at(times)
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
        ht = np.asarray(history.t)
        hi = np.clip(np.searchsorted(ht, target), 1, max(ht.size - 1, 1))
        lo = hi - 1
        if ht.size == 1:
            hi = lo = np.zeros_like(hi)
        nearest = np.where(np.abs(ht[hi] - target) < np.abs(ht[lo] - target), hi, lo)
        found = np.abs(ht[nearest] - target) <= self.tolerance
        if found.any():
            k = self.i_now
            idx = nearest[found]
            p[:k][found] = np.asarray(history.p)[idx]
            valid[:k][found] = np.asarray(history.valid)[idx]
            source[:k][found] = SOURCE_HISTORY
