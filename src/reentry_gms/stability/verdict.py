"""The stability verdict of one flight state, from the roots of the linear model.

"Unstable" wherever any root of the linear model has a positive real part (the longitudinal or
lateral characteristic polynomial, Eqs. 5.24, 6.16, or the consistent model's state matrices;
model sixdof: every eigenvalue of its 9-state Jacobian, the height mode included): the linearised
airframe diverges, and the verdict names each diverging mode with its time to double
ln 2 / Re k [s], fastest first. "Stable" only when every root has Re k <= 0.

P (Eq. 4.29) is not the verdict: it is the thesis' second-order parameter, P > 0 meaning that
the amplitude of the second-order (alpha, q) GMS solution decays along xi. It contains neither
the phugoid nor the lateral modes, and Cm_alpha enters it multiplied by sigma (a few hundredths
of CL_alpha), so P can be +0.9 while the short period itself diverges (Cm_alpha > 0).

The verdict and the MIL-F-8785C Level answer different questions. The verdict says whether the
open-loop linear model diverges; the Level says whether a pilot can fly the mode. The
specification accepts a slow divergence: a spiral that doubles in 20 s or more is Level 1, a
phugoid doubling in 55 s or more Level 3. So a state can be "unstable (spiral, time to double
300 s)" and Level 1 at once; both are shown, neither replaces the other.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

LN2 = math.log(2.0)
MODE_LABELS = {
    "short_period": "short period",
    "phugoid": "phugoid",
    "height": "height mode",
    "roll": "roll",
    "spiral": "spiral",
    "dutch_roll": "dutch roll",
    "roll_spiral": "roll-spiral oscillation",
}


@dataclass(frozen=True)
class Divergence:
    """One diverging mode: name, growth rate max Re k [1/s] > 0, time to double ln 2 / Re k [s]."""

    mode: str
    growth_rate: float
    time_to_double: float


@dataclass(frozen=True)
class StabilityVerdict:
    """unstable: any root with Re k > 0; divergences: one per diverging mode, fastest first;
    text: the readout line, e.g. "unstable: short period diverges (time to double 14.2 s)"."""

    unstable: bool
    divergences: tuple[Divergence, ...]
    text: str

    @property
    def fastest(self) -> Divergence | None:
        """The divergence with the shortest time to double (None when stable)."""
        return self.divergences[0] if self.divergences else None


def _label(mode: str) -> str:
    return MODE_LABELS.get(mode, mode)


def verdict_text(divergences: tuple[Divergence, ...]) -> str:
    """The readout line for these divergences (fastest first)."""
    if not divergences:
        return "stable: every root of the linear model has Re <= 0"
    if len(divergences) == 1:
        d = divergences[0]
        return f"unstable: {_label(d.mode)} diverges (time to double {d.time_to_double:.3g} s)"
    parts = ", ".join(f"{_label(d.mode)} {d.time_to_double:.3g} s" for d in divergences)
    return f"unstable: {len(divergences)} modes diverge (time to double: {parts})"


def stability_verdict(roots: Mapping[str, Iterable[complex]]) -> StabilityVerdict:
    """The verdict from mode name -> its roots [1/s] (conjugates may be listed once or twice).

    A mode reported twice with the same roots (a coupled roll-spiral oscillation appears as both
    "roll" and "spiral") is one divergence, "roll_spiral". Non-finite roots are ignored (an
    invalid state has no verdict: see ``SampleResult.valid``)."""
    seen: dict[tuple, str] = {}
    growth: dict[str, float] = {}
    for mode, rs in roots.items():
        rs = tuple(complex(r) for r in rs)
        key = tuple(sorted((r.real, abs(r.imag)) for r in rs))
        if key in seen:  # the same pair under a second name: one mode
            if {seen[key], mode} == {"roll", "spiral"}:
                growth["roll_spiral"] = growth.pop(seen[key], math.nan)
            continue
        seen[key] = mode
        growth[mode] = max((r.real for r in rs if math.isfinite(r.real)), default=math.nan)
    out = [Divergence(mode, g, LN2 / g) for mode, g in growth.items() if g > 0]
    out.sort(key=lambda d: d.time_to_double)
    divergences = tuple(out)
    return StabilityVerdict(bool(divergences), divergences, verdict_text(divergences))


def verdict_of_eigenvalues(
    eigenvalues: Sequence[complex], mode_of_eigenvalue: Sequence[str]
) -> StabilityVerdict:
    """The verdict from every eigenvalue of a linear model [1/s] and the mode name of each
    (sixdof_modes.identify; "roll_spiral" for a coupled roll-spiral pair; a root without a
    name is "unnamed root"): no root is left out, the height mode included."""
    roots: dict[str, list[complex]] = {}
    for lam, name in zip(eigenvalues, mode_of_eigenvalue, strict=True):
        roots.setdefault(name or "unnamed root", []).append(complex(lam))
    return stability_verdict(roots)
