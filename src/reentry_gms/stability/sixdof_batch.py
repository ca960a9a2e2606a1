"""Model sixdof array-at-a-time: the modes, Levels and verdict of many linear models (states x
dispersed draws) from their eigenvalues and the mode name of each (sixdof_modes.identify), with
the elementwise figures of mode_arrays and the Levels of level_arrays: the numbers of
StabilityModel.evaluate per state and draw (tests/core/test_sixdof_batch.py).

    modes = mode_arrays_of(eigenvalues, names, tol)   # (N, 9) complex, (N, 9) str
    modes["height"], modes["short_period"], ...       # ModeArrays over N

Where a state's reference cannot be trimmed no mode gets a Level (as evaluate).
"""

from __future__ import annotations

import numpy as np

from reentry_gms.stability import level_arrays
from reentry_gms.stability.batch import BatchAnalysis, masked_batch
from reentry_gms.stability.handling_qualities import NOT_ASSESSED
from reentry_gms.stability.mode_arrays import (
    _FIELDS,
    ModeArrays,
    pair_figures,
    separation,
    single_figures,
)
from reentry_gms.stability.modes import MODE_NAMES
from reentry_gms.stability.sixdof_modes import SIXDOF_MODE_NAMES

NAN = np.nan
PAIR_MODES = ("short_period", "phugoid", "dutch_roll")


def root_columns(names: np.ndarray) -> dict[str, np.ndarray]:
    """mode -> (N, k) column indices of its roots in each state's eigenvalues (pairs k = 2,
    height 1; roll and spiral 1 each, or both the two roots of a "roll_spiral" pair, -1 when
    absent)."""
    n = names.shape[0]
    out = {}
    for mode in (*PAIR_MODES, "height", "roll", "spiral", "roll_spiral"):
        hit = names == mode
        k = 2 if mode in PAIR_MODES or mode == "roll_spiral" else 1
        cols = np.full((n, k), -1, dtype=int)
        rank = np.cumsum(hit, axis=1)  # the j-th hit of a row: hit and rank j
        ok = rank[:, -1] == k
        for j in range(k):
            cols[ok, j] = np.argmax(hit & (rank == j + 1), axis=1)[ok]
        out[mode] = cols
    return out


def mode_arrays_of(eigenvalues: np.ndarray, names: np.ndarray, tol: float) -> dict[str, ModeArrays]:
    """The six modes (SIXDOF_MODE_NAMES) over N states: eigenvalues (N, 9) [1/s], names (N, 9)
    (the mode of each eigenvalue)."""
    lam = np.asarray(eigenvalues, dtype=complex)
    cols = root_columns(np.asarray(names))
    nan_c = np.full(lam.shape[0], complex(NAN, NAN))

    def pick(mode: str, j: int) -> np.ndarray:
        c = cols[mode][:, j]
        return np.where(c >= 0, np.take_along_axis(lam, np.maximum(c, 0)[:, None], 1)[:, 0], nan_c)

    modes = {m: pair_figures(m, pick(m, 0), pick(m, 1), tol) for m in PAIR_MODES}
    h = pick("height", 0).real
    modes["height"] = single_figures(
        "height", h, np.zeros(h.shape, dtype=bool), np.full(h.shape, NAN)
    )
    k_roll, k_spiral = pick("roll", 0).real, pick("spiral", 0).real
    sep = separation(k_roll + 0j, k_spiral + 0j)
    near = np.abs(sep) < tol
    roll = single_figures("roll", k_roll, near, sep)
    spiral = single_figures("spiral", k_spiral, near, sep)
    coupled = cols["roll_spiral"][:, 0] >= 0
    if coupled.any():
        rs = pair_figures("roll", pick("roll_spiral", 0), pick("roll_spiral", 1), tol)
        roll = rs.where(coupled, roll)
        spiral = rs.renamed("spiral").where(coupled, spiral)
    modes["roll"], modes["spiral"] = roll, spiral
    return {k: modes[k] for k in SIXDOF_MODE_NAMES}


def quartic_roots(modes: dict[str, ModeArrays]) -> tuple[np.ndarray, np.ndarray]:
    """(N, 4) longitudinal roots (short period, phugoid) and lateral roots (dutch roll, roll,
    spiral; a coupled roll-spiral pair once), as evaluate's r_lon, r_lat."""
    lon = np.concatenate([modes["short_period"].roots, modes["phugoid"].roots], axis=-1)
    roll = modes["roll"]
    coupled = roll.kind != 1
    single = np.stack([roll.roots[:, 0], modes["spiral"].roots[:, 0]], axis=-1)
    rest = np.where(coupled[:, None], roll.roots, single)
    return lon, np.concatenate([modes["dutch_roll"].roots, rest], axis=-1)


def monic(roots: np.ndarray) -> np.ndarray:
    """[w3, w2, w1, w0] of prod (s - k) over the last axis (4 roots) (real parts)."""
    c = np.zeros((*roots.shape[:-1], 5), dtype=complex)
    c[..., 0] = 1.0
    for j in range(roots.shape[-1]):
        k = roots[..., j : j + 1]
        c[..., 1:] = c[..., 1:] - k * c[..., :-1]
    return c[..., 1:].real


def growth(eigenvalues: np.ndarray) -> np.ndarray:
    """The largest Re over every eigenvalue of each state [1/s] (the verdict: unstable > 0)."""
    return np.max(np.asarray(eigenvalues).real, axis=-1)


def _reshape(m: ModeArrays, shape: tuple[int, int]) -> ModeArrays:
    vals = [getattr(m, f) for f in _FIELDS]
    return ModeArrays(m.name, *(v.reshape(*shape, *v.shape[1:]) for v in vals))


def assemble(d, t, sample_ok, eigenvalues, names, trimmed, tol: float, spec) -> BatchAnalysis:
    """BatchAnalysis over (n_draws, n_samples) from the derived arrays d (P, derivatives, qbar:
    StabilityModel._derived), sample_ok (n_samples,) (the input checks), the eigenvalues
    (n_draws, n_samples, 9) and their mode names, and whether each reference is trimmed."""
    shape = eigenvalues.shape[:2]
    so = d.so

    def full(x):
        return np.broadcast_to(np.asarray(x, dtype=float), shape)

    with np.errstate(all="ignore"):
        ok = np.broadcast_to(sample_ok, shape).copy()
        ok &= np.isfinite(full(so.omega1)) & np.isfinite(full(so.omega0)) & np.isfinite(full(so.p))
        ok &= np.isfinite(eigenvalues).all(axis=-1) & (names != "").all(axis=-1)
        flat = mode_arrays_of(eigenvalues.reshape(-1, 9), names.reshape(-1, 9), tol)
        modes = {k: _reshape(m, shape) for k, m in flat.items()}
        rated = {k: modes[k] for k in MODE_NAMES}
        n_alpha = full(d.ld.n_alpha)
        qbar = full(d.dynamic_pressure)
        applies = level_arrays.assessed(qbar, spec) & trimmed
        levels = level_arrays.rate_modes(rated, n_alpha, spec, qbar)
        levels = {
            k: np.where(applies, lv, NOT_ASSESSED).astype(np.int8) for k, lv in levels.items()
        }
        overall = level_arrays.overall_level(levels, spec)
        lon, lat = quartic_roots(flat)
        roots_lon, roots_lat = lon.reshape(*shape, 4), lat.reshape(*shape, 4)
        w_lon, w_lat = monic(roots_lon), monic(roots_lat)

    return masked_batch(
        ok,
        t=t,
        xi=d.xi,
        so=so,
        n_alpha=n_alpha,
        w=(w_lon, w_lat),
        roots=(roots_lon, roots_lat),
        modes=rated,
        levels=levels,
        overall=overall,
        assessed=applies,
        tol=tol,
        extrapolated=d.aero.extrapolated,
    )
