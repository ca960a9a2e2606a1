"""The dispersion band for the cockpit (issue 14): the 5 %-95 % band of P and the probability
of Level 3 or worse, read from a `reentry-gms dispersion` summary.json of the plan, at the
window's bar times.

The band belongs to the plan's trajectory (a dispersion is of one trajectory): a bar at mission
time t takes the band at t (linear between the dispersion's samples, valid inside its time span
where both neighbours are finite); a bar from the predictor has none (``at_bars``).
``level3_ahead`` is the largest probability of overall Level 3 or worse over [now, now +
future]: "how likely is the next minute to be Level 3 or worse" (the plan's, whatever the bars'
source).

The summary names its trajectory by ``trajectory_digest`` (``Trajectory.digest()``):
``check_plan`` refuses a plan that is not the trajectory dispersed, ``check_model`` a stability
model other than the dispersion's (either would put another entry's or model's band beside the
advisory's P).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from reentry_gms.advisory.window import SOURCE_PREDICTOR
from reentry_gms.errors import InputError
from reentry_gms.io.trajectory_file import Trajectory


class DispersionSummaryError(InputError):
    """A dispersion summary that cannot be used; str() names the file and the key."""


#: the dispersion models a node's stability model accepts
ACCEPTED_DISPERSION = {"sixdof": ("sixdof", "consistent")}


@dataclass(frozen=True)
class DispersionBand:
    """t [s] mission time of the dispersion's samples; p_low, p_high [-] the 5 % and 95 % P;
    level3 [-] per sample the fraction of draws with overall Level 3 or worse; draws; source."""

    t: np.ndarray
    p_low: np.ndarray
    p_high: np.ndarray
    level3: np.ndarray
    draws: int
    model: dict
    source: str
    trajectory_digest: str = ""
    trajectory: str = ""  # the trajectory file the dispersion was run on (as it says)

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
        if np.any((l3 < 0) | (l3 > 1)):
            raise DispersionSummaryError(
                f"{path}: probability_level3_or_worse.overall: not in 0..1"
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
        return cls(t, low, high, l3, draws, dict(model), str(path), digest, trajectory)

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
        if not math.isfinite(now):
            return math.nan, math.nan
        inner = self.t[(self.t >= now) & (self.t <= now + future_s)]
        times = np.concatenate([[now], inner, [now + future_s]])
        prob, ok = self.level3_probability(times)
        if not ok.any():
            return math.nan, math.nan
        prob = np.where(ok, prob, -1.0)
        i = int(np.argmax(prob))  # the first of equal maxima: the earliest time
        return float(prob[i]), float(times[i])


def level3_ahead_text(prob: float, when: float, horizon: float, draws: int) -> str:
    """The line for the pilot: 'P(Level 3 or worse) within 60 s: 23 % (peak at t = 812.0 s;
    200 draws)' (prob [-], when and horizon [s]; prob nan: not covered)."""
    if not math.isfinite(prob):
        return f"P(Level 3 or worse) within {horizon:g} s: not covered by the dispersion"
    return (
        f"P(Level 3 or worse) within {horizon:g} s: {100.0 * prob:.0f} % "
        f"(peak at t = {when:.1f} s; {draws} draws)"
    )
