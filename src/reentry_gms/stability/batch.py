"""The batch analysis: many flight states under many dispersed parameter sets at once.

:meth:`StabilityModel.analyze_batch` computes the derived quantities with the model's own
elementwise formulas (:class:`DerivedArrays`, shape (n_draws, n_samples)), then here: the roots
of both quartics in closed form (:mod:`quartic`), the modes (:mod:`mode_arrays`), their Levels
(:mod:`level_arrays`). Every number equals :meth:`StabilityModel.evaluate` of the same state and
parameter set to ~1e-15 relative (tests/core/test_stability_batch.py, the whole entry).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reentry_gms.stability import level_arrays
from reentry_gms.stability.ghame_aero import AeroCoefficients
from reentry_gms.stability.lateral import LateralDerivatives
from reentry_gms.stability.longitudinal import LongitudinalDerivatives, SecondOrderCoefficients
from reentry_gms.stability.mode_arrays import ModeArrays, identify, separation
from reentry_gms.stability.quartic import quartic_roots

NAN = np.nan


@dataclass
class DerivedArrays:
    """The model's intermediate results for a set of states (StabilityModel._derived):
    reasons (per sample, input checks), bad (per sample), xi [-], aero, second order, App. A
    derivatives, the quartic coefficients w_lon, w_lat (..., 4) [1/s^k], dynamic_pressure [Pa]
    (per sample: where the handling-quality criteria apply)."""

    reasons: list[list[str]]
    bad: np.ndarray
    xi: np.ndarray
    aero: AeroCoefficients
    so: SecondOrderCoefficients
    ld: LongitudinalDerivatives
    latd: LateralDerivatives
    w_lon: np.ndarray
    w_lat: np.ndarray
    dynamic_pressure: np.ndarray


@dataclass(frozen=True)
class BatchAnalysis:
    """Results over (n_draws, n_samples) (n_draws = 1 without dispersion).

    t [s], xi [-] (n_samples,); valid (bool); p, p_damping, omega1, omega0 [-] (Eqs. 4.29,
    4.9-4.10, per xi); clock_roots (..., 2) [1/s] (k1, k2 per second); n_alpha [g/rad];
    w_lon, w_lat (..., 4) and roots_lon, roots_lat (..., 4) [1/s]; modes: name -> ModeArrays;
    levels: name -> int8 (1, 2, 3, 4 = worse than Level 3, 0 = not assessed); overall_level;
    hq_assessed (the criteria apply: qbar >= the spec's minimum, else every Level 0);
    turning_point (any pair or the clock roots near one); aero_extrapolated (n_samples,).
    Where not valid: floats nan, levels 0."""

    t: np.ndarray
    xi: np.ndarray
    valid: np.ndarray
    p: np.ndarray
    p_damping: np.ndarray
    omega1: np.ndarray
    omega0: np.ndarray
    clock_roots: np.ndarray
    n_alpha: np.ndarray
    w_lon: np.ndarray
    w_lat: np.ndarray
    roots_lon: np.ndarray
    roots_lat: np.ndarray
    modes: dict[str, ModeArrays]
    levels: dict[str, np.ndarray]
    overall_level: np.ndarray
    hq_assessed: np.ndarray
    turning_point: np.ndarray
    aero_extrapolated: np.ndarray

    @property
    def n_draws(self) -> int:
        return self.valid.shape[0]

    def level3_or_worse(self, mode: str = "overall") -> np.ndarray:
        """(n_draws, n_samples) bool: the mode's (or the overall) Level is 3 or 4."""
        lv = self.overall_level if mode == "overall" else self.levels[mode]
        return lv >= 3


def assemble(
    d: DerivedArrays,
    t: np.ndarray,
    shape: tuple[int, int],
    cl_min: float | None,
    tol: float,
    spec,
) -> BatchAnalysis:
    """BatchAnalysis from the derived arrays, broadcast to ``shape`` = (n_draws, n_samples).

    cl_min: the CL below which App. A's g/CL makes a state invalid (None: not applicable)."""
    so, aero = d.so, d.aero

    def full(x):
        return np.broadcast_to(np.asarray(x, dtype=float), shape)

    w_lon = np.broadcast_to(d.w_lon, (*shape, 4))
    w_lat = np.broadcast_to(d.w_lat, (*shape, 4))
    with np.errstate(all="ignore"):
        ok = np.broadcast_to(~d.bad, shape).copy()
        if cl_min is not None:
            ok &= full(aero.cl) >= cl_min
        ok &= np.isfinite(w_lon).all(axis=-1) & np.isfinite(w_lat).all(axis=-1)
        ok &= np.isfinite(full(so.omega1)) & np.isfinite(full(so.omega0)) & np.isfinite(full(so.p))
        roots = quartic_roots(
            np.where(ok[..., None], np.concatenate([w_lon, w_lat], -1), 0.0).reshape(*shape, 2, 4)
        )
        roots_lon, roots_lat = roots[..., 0, :], roots[..., 1, :]
        modes = identify(roots_lon, roots_lat, tol)
        n_alpha = full(d.ld.n_alpha)
        qbar = full(d.dynamic_pressure)
        levels = level_arrays.rate_modes(modes, n_alpha, spec, qbar)
        overall = level_arrays.overall_level(levels, spec)

    return masked_batch(
        ok,
        t=t,
        xi=d.xi,
        so=so,
        n_alpha=n_alpha,
        w=(w_lon, w_lat),
        roots=(roots_lon, roots_lat),
        modes=modes,
        levels=levels,
        overall=overall,
        assessed=level_arrays.assessed(qbar, spec),
        tol=tol,
        extrapolated=aero.extrapolated,
    )


def masked_batch(
    ok: np.ndarray,
    *,
    t,
    xi,
    so,
    n_alpha,
    w: tuple[np.ndarray, np.ndarray],
    roots: tuple[np.ndarray, np.ndarray],
    modes: dict[str, ModeArrays],
    levels: dict[str, np.ndarray],
    overall: np.ndarray,
    assessed: np.ndarray,
    tol: float,
    extrapolated,
) -> BatchAnalysis:
    """The BatchAnalysis of the valid states ``ok`` (n_draws, n_samples); elsewhere NaN (complex
    NaN for roots), Level 0, not assessed. so: the second-order solution (P, omega1, omega0, the
    clock roots); w, roots: (longitudinal, lateral) quartic coefficients and roots."""
    shape = ok.shape
    # a turning point: the clock roots (Eq. 4.9-4.10) or a mode's pair within tol of each other
    k1, k2 = np.broadcast_to(so.k1, shape), np.broadcast_to(so.k2, shape)
    with np.errstate(all="ignore"):
        turning_point = np.abs(separation(k1, k2)) < tol
    for m in modes.values():
        turning_point = turning_point | m.near_turning_point

    def masked(x):
        return np.where(ok, np.broadcast_to(np.asarray(x, dtype=float), shape), NAN)

    bad_c = complex(NAN, NAN)
    clock = np.stack([np.broadcast_to(so.k1_per_s, shape), np.broadcast_to(so.k2_per_s, shape)], -1)
    ok3 = ok[..., None]
    return BatchAnalysis(
        t=np.asarray(t, dtype=float),
        xi=np.asarray(xi, dtype=float),
        valid=ok,
        p=masked(so.p),
        p_damping=masked(so.p_damping),
        omega1=masked(so.omega1),
        omega0=masked(so.omega0),
        clock_roots=np.where(ok3, clock, bad_c),
        n_alpha=masked(n_alpha),
        w_lon=np.where(ok3, w[0], NAN),
        w_lat=np.where(ok3, w[1], NAN),
        roots_lon=np.where(ok3, roots[0], bad_c),
        roots_lat=np.where(ok3, roots[1], bad_c),
        modes={k: _mask_mode(m, ok) for k, m in modes.items()},
        levels={k: np.where(ok, lv, 0).astype(np.int8) for k, lv in levels.items()},
        overall_level=np.where(ok, overall, 0).astype(np.int8),
        hq_assessed=ok & assessed,
        turning_point=turning_point & ok,
        aero_extrapolated=np.asarray(extrapolated, dtype=bool),
    )


def _mask_mode(m: ModeArrays, ok: np.ndarray) -> ModeArrays:
    nan_c = complex(NAN, NAN)
    return ModeArrays(
        m.name,
        np.where(ok, m.kind, -1).astype(np.int8),
        np.where(ok[..., None], m.roots, nan_c),
        *(
            np.where(ok, getattr(m, f), NAN)
            for f in (
                "zeta",
                "omega_n",
                "zeta_omega_n",
                "time_constant",
                "time_to_double",
                "separation",
            )
        ),
        m.near_turning_point & ok,
    )
