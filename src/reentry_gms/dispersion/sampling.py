"""Seeded, reproducible draws: draw i's random numbers depend only on (seed, i), never on which
worker or chunk computes it (numpy ``SeedSequence(seed, spawn_key=(i,))``, the key numpy's own
``spawn`` would give child i).

Per draw: k independent standard normals z (k = number of parameters, file order), correlated
by the Cholesky factor L of the file's correlation matrix (u = L z: a Gaussian copula; the
stated rho is the correlation of the underlying normals, equal to the Pearson correlation of two
untruncated normal parameters), then mapped to each parameter's distribution:
normal x = mean + sd u (truncated: x = mean + sd Phi^-1(Phi(-k) + Phi(u) (Phi(k) - Phi(-k))),
which keeps the copula), uniform x = mean + half_width (2 Phi(u) - 1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr, ndtri

from reentry_gms.dispersion.config import DispersionConfig
from reentry_gms.stability.perturbation import Perturbation


def standard_normals(seed: int, indices: np.ndarray, k: int) -> np.ndarray:
    """(len(indices), k) independent N(0, 1), row i from SeedSequence(seed, spawn_key=(i,))."""
    out = np.empty((len(indices), k))
    for row, i in enumerate(indices):
        rng = np.random.Generator(
            np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(int(i),)))
        )
        out[row] = rng.standard_normal(k)
    return out


def parameter_values(config: DispersionConfig, z: np.ndarray) -> np.ndarray:
    """(n, k) values x of each parameter (before the per-Mach scale) from independent normals."""
    chol = np.linalg.cholesky(config.correlation)
    # u = z L^T as explicit sums in a fixed order: BLAS (z @ L.T) may sum a 1-row and a
    # 100-row product differently, which would make a draw depend on its chunk size
    u = np.zeros_like(z)
    for j in range(z.shape[1]):
        for k in range(j + 1):
            if chol[j, k] != 0.0:
                u[:, j] += chol[j, k] * z[:, k]
    x = np.empty_like(u)
    for j, p in enumerate(config.parameters):
        if p.distribution == "uniform":
            x[:, j] = p.mean + p.width * (2.0 * ndtr(u[:, j]) - 1.0)
        elif p.truncate_sd is None:
            x[:, j] = p.mean + p.width * u[:, j]
        else:
            lo, hi = ndtr(-p.truncate_sd), ndtr(p.truncate_sd)
            x[:, j] = p.mean + p.width * ndtri(lo + ndtr(u[:, j]) * (hi - lo))
    return x


@dataclass(frozen=True)
class Draws:
    """Draws ``indices`` of a dispersion: values (n, k) of x per parameter (file order) and the
    Perturbation (factors 1 + x or offsets x, per-sample arrays where a parameter's magnitude
    varies with Mach along the entry)."""

    indices: np.ndarray
    values: np.ndarray
    perturbation: Perturbation


def draws(config: DispersionConfig, seed: int, indices, mach: np.ndarray | None = None) -> Draws:
    """The draws ``indices`` (any subset, any order: each is the same wherever it is computed).

    mach: the trajectory's Mach numbers, for parameters with scale_vs_mach."""
    indices = np.asarray(indices, dtype=np.int64)
    values = parameter_values(config, standard_normals(seed, indices, len(config.parameters)))
    factor, offset = {}, {}
    for j, p in enumerate(config.parameters):
        x = values[:, j]
        if p.scale_vs_mach is not None:
            if mach is None:
                raise ValueError(f"{p.name}: scale_vs_mach needs the trajectory's Mach numbers")
            m, s = np.array(p.scale_vs_mach).T
            scale = np.interp(mach, m, s)  # held beyond the table's ends
            x = p.mean + (x - p.mean)[:, None] * scale[None, :]
        # a parameter in several combined files: each file's change after the previous one's,
        # (value f_A + o_A) f_B = value f_A f_B + o_A f_B
        if p.kind == "multiplicative":
            f = 1.0 + x
            factor[p.name] = _product(factor[p.name], f) if p.name in factor else f
            if p.name in offset:
                offset[p.name] = _product(offset[p.name], f)
        else:
            offset[p.name] = _sum(offset[p.name], x) if p.name in offset else x
    return Draws(indices, values, Perturbation(factor, offset))


def _rows(a: np.ndarray, like: np.ndarray) -> np.ndarray:
    """a, (n,) or (n, n_samples), shaped to broadcast against ``like``."""
    return a[:, None] if a.ndim < like.ndim else a


def _product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return _rows(a, b) * _rows(b, a)


def _sum(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return _rows(a, b) + _rows(b, a)
