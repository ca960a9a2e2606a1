"""The dispersion band for the cockpit: the 5 %-95 % band of P and the probability of Level 3
or worse (overall and per mode), read from a `reentry-gms dispersion` summary.json of the plan,
at the window's bar times.

The band belongs to the plan's trajectory (a dispersion is of one trajectory): a bar at mission
time t takes the band at t (linear between the dispersion's samples, valid inside its time span
where both neighbours are finite); a bar from the predictor has none (``at_bars``).
``level3_ahead`` is the largest probability of overall Level 3 or worse over [now, now +
future]: "how likely is the next minute to be Level 3 or worse" (the plan's, whatever the bars'
source); ``mode_peaks`` the same per mode. The overall Level is the worst mode's, so where one
mode is Level 3 or worse in every draw (the GHAME roll mode on this entry) the overall probability
is 1 everywhere and says nothing: the per-mode probabilities are what the pilot reads.

The summary names its trajectory by ``trajectory_digest`` (``Trajectory.digest()``):
``check_plan`` refuses a plan that is not the trajectory dispersed, ``check_model`` a stability
model other than the dispersion's (either would put another entry's or model's band beside the
advisory's P).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from reentry_gms.advisory.window import SOURCE_PREDICTOR
from reentry_gms.errors import InputError
from reentry_gms.io.trajectory_file import Trajectory
from reentry_gms.stability.modes import MODE_NAMES


class DispersionSummaryError(InputError):
    """A dispersion summary that cannot be used; str() names the file and the key."""


#: the dispersion models a node's stability model accepts
ACCEPTED_DISPERSION = {"sixdof": ("sixdof", "consistent")}


@dataclass(frozen=True)
class DispersionBand:
    """t [s] mission time of the dispersion's samples; p_low, p_high [-] the 5 % and 95 % P;
    level3 [-] per sample the fraction of draws with overall Level 3 or worse; draws; source;
    level3_by_mode [-] the same per mode (the modes the summary gives)."""

    t: np.ndarray
    p_low: np.ndarray
    p_high: np.ndarray
    level3: np.ndarray
    draws: int
    model: dict
    source: str
    trajectory_digest: str = ""
    trajectory: str = ""  # the trajectory file the dispersion was run on (as it says)
    level3_by_mode: dict[str, np.ndarray] = field(default_factory=dict)

    @classmethod
    def load(cls, path: str | Path) -> DispersionBand:
        path = Path(path)
        try:
            doc = json.loads(path.read_text())
        except OSError as exc:
            raise DispersionSummaryError(f"{path}: cannot read ({exc.strerror or exc})") from None
        except ValueError as exc:
            raise DispersionSummaryError(f"{path}: not JSON ({exc})") from None

        def series(section: str, key: str) -> np.ndarray:
            try:
                values = doc[section][key]
                a = np.array([np.nan if v is None else v for v in values], dtype=float)
            except (KeyError, TypeError, ValueError):
                raise DispersionSummaryError(
                    f"{path}: {section}.{key}: missing or not numbers"
                ) from None
            if a.ndim != 1:
                raise DispersionSummaryError(f"{path}: {section}.{key}: not a list of numbers")
            return a

        if not isinstance(doc, dict):
            raise DispersionSummaryError(f"{path}: not a dispersion summary (no mapping)")
        t = series("p_percentiles", "t_s")
        low, high = series("p_percentiles", "p5"), series("p_percentiles", "p95")
        l3 = series("probability_level3_or_worse", "overall")
        if not (t.size == low.size == high.size == l3.size) or t.size < 2:
            raise DispersionSummaryError(f"{path}: p_percentiles/probability lengths differ or < 2")
        if not (np.all(np.isfinite(t)) and np.all(np.diff(t) > 0)):
            raise DispersionSummaryError(f"{path}: p_percentiles.t_s: not increasing finite times")
        by_mode = {
            m: series("probability_level3_or_worse", m)
            for m in MODE_NAMES
            if m in (doc.get("probability_level3_or_worse") or {})
        }
        for key, a in {"overall": l3, **by_mode}.items():
            if a.size != t.size:
                raise DispersionSummaryError(
                    f"{path}: probability_level3_or_worse.{key}: {a.size} values, {t.size} times"
                )
            if np.any((a < 0) | (a > 1)):
                raise DispersionSummaryError(
                    f"{path}: probability_level3_or_worse.{key}: not in 0..1"
                )
        draws = doc.get("draws")
        if not isinstance(draws, int) or isinstance(draws, bool) or draws < 1:
            raise DispersionSummaryError(f"{path}: draws: missing or < 1")
        digest = doc.get("trajectory_digest")
        if not isinstance(digest, str) or len(digest) != 64:
            raise DispersionSummaryError(
                f"{path}: trajectory_digest: missing or not a SHA-256 (a summary from before "
                "the cockpit band: run reentry-gms dispersion again)"
            )
        model = doc.get("model") or {}
        if not isinstance(model, dict):
            raise DispersionSummaryError(f"{path}: model: not a mapping")
        trajectory = str(doc.get("trajectory") or "")
        return cls(t, low, high, l3, draws, dict(model), str(path), digest, trajectory, by_mode)

    @classmethod
    def for_model(cls, path: str | Path, model_name: str) -> DispersionBand | None:
        """A node's ``dispersion_summary`` parameter: None for '', else the band loaded and
        checked against the node's stability model (DispersionSummaryError: one line)."""
        if not str(path):
            return None
        band = cls.load(path)
        band.check_model(model_name)
        return band

    def describe(self) -> str:
        """One line for /diagnostics: file, draws, trajectory and model of the dispersion."""
        return (
            f"{self.source}: {self.draws} draws of {self.trajectory or '?'} "
            f"({self.model.get('model', '?')} model)"
        )

    def check_plan(self, plan: Trajectory, where: str = "the plan") -> None:
        """DispersionSummaryError (naming the file and key) unless ``plan`` is the trajectory
        this dispersion was run on (same digest)."""
        digest = plan.digest()
        if digest != self.trajectory_digest:
            raise DispersionSummaryError(
                f"{self.source}: trajectory_digest: a dispersion of another trajectory "
                f"({self.trajectory or '?'}, {self.trajectory_digest[:12]}...), not of {where} "
                f"({digest[:12]}...)"
            )

    def check_model(self, model_name: str) -> None:
        """DispersionSummaryError unless the dispersion ran the stability model ``model_name``
        ("thesis" | "consistent"; a summary that does not say is accepted). A ``sixdof`` node
        takes a ``consistent`` dispersion: the dispersion has no 6-DOF batch path, and its P
        band is the same Eq. 4.29 (describe() names the model the band came from)."""
        ran = self.model.get("model")
        if ran is not None and ran not in ACCEPTED_DISPERSION.get(model_name, (model_name,)):
            raise DispersionSummaryError(
                f"{self.source}: model.model: the dispersion ran the {ran!r} model, "
                f"this node runs {model_name!r}"
            )

    def _interp(self, values: np.ndarray, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        times = np.asarray(times, dtype=float)
        inside = (times >= self.t[0]) & (times <= self.t[-1])
        hi = np.clip(np.searchsorted(self.t, times, side="left"), 1, self.t.size - 1)
        lo = hi - 1
        ok = inside & np.isfinite(values[lo]) & np.isfinite(values[hi])
        v = np.interp(times, self.t, np.where(np.isfinite(values), values, 0.0))
        return np.where(ok, v, 0.0), ok

    def at(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(p_low, p_high, valid) at mission times [s]; 0 where not valid."""
        low, ok_l = self._interp(self.p_low, times)
        high, ok_h = self._interp(self.p_high, times)
        ok = ok_l & ok_h
        return np.where(ok, low, 0.0), np.where(ok, high, 0.0), ok

    def at_bars(
        self, times: np.ndarray, source: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`at` for the cockpit's bars, ``source`` per bar (``window.SOURCE_*``): a bar
        from the predictor (``look_ahead: predictor``) has no band (not valid, 0): the
        dispersion is of the plan, and a predicted P is not the plan's."""
        low, high, ok = self.at(times)
        ok = ok & (np.asarray(source) != SOURCE_PREDICTOR)
        return np.where(ok, low, 0.0), np.where(ok, high, 0.0), ok

    def level3_probability(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(probability of overall Level 3 or worse, valid) at mission times [s]."""
        return self._interp(self.level3, times)

    def level3_ahead(self, now: float, future_s: float) -> float:
        """Largest probability of overall Level 3 or worse over [now, now + future_s] (nan when
        the dispersion does not cover any of it): its samples in the span and both ends."""
        return self.level3_peak(now, future_s)[0]

    def level3_peak(self, now: float, future_s: float) -> tuple[float, float]:
        """(largest probability of overall Level 3 or worse over [now, now + future_s], the
        mission time [s] where it is first reached); (nan, nan) when not covered."""
        return self._peak(self.level3, now, future_s)

    def mode_peaks(self, now: float, future_s: float) -> dict[str, tuple[float, float]]:
        """Per mode of the summary, :meth:`level3_peak` of that mode's probability."""
        return {m: self._peak(v, now, future_s) for m, v in self.level3_by_mode.items()}

    def mode_peak_arrays(self, now: float, future_s: float) -> ModePeaks:
        """:meth:`mode_peaks` as arrays in MODE_NAMES order (the messages' fixed-size per-mode
        fields): a mode the summary lacks, or a look-ahead not covered, is 0 and not valid."""
        return ModePeaks.from_peaks(self.mode_peaks(now, future_s))

    def _peak(self, values: np.ndarray, now: float, future_s: float) -> tuple[float, float]:
        if not math.isfinite(now):
            return math.nan, math.nan
        inner = self.t[(self.t >= now) & (self.t <= now + future_s)]
        times = np.concatenate([[now], inner, [now + future_s]])
        prob, ok = self._interp(values, times)
        if not ok.any():
            return math.nan, math.nan
        prob = np.where(ok, prob, -1.0)
        i = int(np.argmax(prob))  # the first of equal maxima: the earliest time
        return float(prob[i]), float(times[i])


@dataclass(frozen=True)
class ModePeaks:
    """Per mode, in MODE_NAMES order: prob [-] the look-ahead peak of P(mode at Level 3 or
    worse), time [s] the mission time where it is first reached, valid (the summary gives the
    mode and covers some of the look-ahead); 0 where not valid, never NaN."""

    prob: np.ndarray
    time: np.ndarray
    valid: np.ndarray

    @classmethod
    def from_peaks(cls, peaks: dict[str, tuple[float, float]]) -> ModePeaks:
        """From :meth:`DispersionBand.mode_peaks` (mode -> (peak, time), nan: not covered)."""
        got = [peaks.get(m, (math.nan, math.nan)) for m in MODE_NAMES]
        prob = np.array([p for p, _ in got], dtype=float)
        time = np.array([t for _, t in got], dtype=float)
        valid = np.isfinite(prob) & np.isfinite(time)
        return cls(np.where(valid, prob, 0.0), np.where(valid, time, 0.0), valid)

    def as_dict(self) -> dict[str, tuple[float, float]]:
        """mode -> (peak [-], time [s]) of the valid modes, in MODE_NAMES order: what
        :func:`level3_ahead_text` takes."""
        return {
            m: (float(p), float(t))
            for m, p, t, ok in zip(MODE_NAMES, self.prob, self.time, self.valid, strict=True)
            if ok
        }


def level3_ahead_text(
    prob: float,
    when: float,
    horizon: float,
    draws: int,
    modes: dict[str, tuple[float, float]] | None = None,
) -> str:
    """The line for the pilot (prob [-], when and horizon [s]; prob nan: not covered). Without
    ``modes``: 'P(Level 3 or worse) within 60 s: 23 % (peak at t = 812.0 s; 200 draws)'. With
    ``modes`` (mode -> (prob, when), :meth:`DispersionBand.mode_peaks`) the per-mode
    probabilities first, then the overall: 'P(Level 3 or worse) within 60 s: short period 23 %
    (peak at t = 812.0 s), phugoid 0 %, roll 100 %, ...; overall 100 % (peak at t = 790.0 s;
    200 draws)'."""
    head = f"P(Level 3 or worse) within {horizon:g} s"
    if not math.isfinite(prob):
        return f"{head}: not covered by the dispersion"
    overall = f"{100.0 * prob:.0f} % (peak at t = {when:.1f} s; {draws} draws)"
    if not modes:
        return f"{head}: {overall}"
    per_mode = ", ".join(f"{m.replace('_', ' ')} {_percent(p, w)}" for m, (p, w) in modes.items())
    return f"{head}: {per_mode}; overall {overall}"


def _percent(prob: float, when: float) -> str:
    """'23 % (peak at t = 812.0 s)'; a probability of 0 or 1 (the same over the whole look-ahead
    or not) without its time; 'not covered' for nan."""
    if not math.isfinite(prob):
        return "not covered"
    if prob in (0.0, 1.0):
        return f"{100.0 * prob:.0f} %"
    return f"{100.0 * prob:.0f} % (peak at t = {when:.1f} s)"
