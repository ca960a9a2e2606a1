"""Modes from free responses: the eigensystem realization algorithm (ERA; Juang and Pappa, J.
Guidance 8(5), 1985) on sampled state histories of several perturbed runs.

Each experiment j gives the response y_j(t_k) (n_out channels) of the perturbation equations to
its own initial perturbation; for a linear time-invariant system y_j(t_k) = C Phi^k x0_j, so the
block Hankel matrices H0[i, l] = Y_(i+l), H1[i, l] = Y_(i+l+1) of Y_k = [y_1(t_k) .. y_m(t_k)]
factor as O Phi^(i) R. With H0 = U S V^T truncated to the order n:

    Phi = S^(-1/2) U_n^T H1 V_n S^(-1/2),   s = ln(eig(Phi)) / dt        (continuous roots, 1/s)

The channels are scaled by their largest magnitude first (so that no unit dominates the SVD).
``fit_residual`` is the relative RMS difference between the responses and those of the
identified model from the same first sample (how well order n describes the data); the roots of
a time-varying or nonlinear response are an average over the window, which is what this states.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import svd


@dataclass(frozen=True)
class EraResult:
    """roots [1/s] (continuous, order n), singular_values of H0 (scaled data), fit_residual [-]
    (relative RMS), the sample interval dt [s], the window [s] and the order n."""

    roots: np.ndarray
    singular_values: np.ndarray
    fit_residual: float
    dt: float
    window: float
    order: int


def era(responses: list[np.ndarray], dt: float, order: int, rows: int | None = None) -> EraResult:
    """ERA roots of free responses: ``responses`` a list (one per experiment) of arrays
    (n_samples, n_out) sampled every dt [s]; ``order`` the model order; ``rows`` block rows of
    the Hankel matrix (default: a third of the samples)."""
    y = np.stack([np.asarray(r, dtype=float) for r in responses], axis=-1)  # (N, n_out, m)
    n_samples, n_out, m = y.shape
    scale = np.max(np.abs(y), axis=(0, 2))
    scale[scale == 0.0] = 1.0
    y = y / scale[None, :, None]
    r = rows or max(order, n_samples // 3)
    c = n_samples - r - 1
    if c < order:
        raise ValueError(f"{n_samples} samples are too few for order {order}")
    h0 = np.empty((r * n_out, c * m))
    h1 = np.empty_like(h0)
    for i in range(r):
        h0[i * n_out : (i + 1) * n_out, :] = y[i : i + c].transpose(1, 0, 2).reshape(n_out, c * m)
        h1[i * n_out : (i + 1) * n_out, :] = (
            y[i + 1 : i + 1 + c].transpose(1, 0, 2).reshape(n_out, c * m)
        )
    u, sv, vt = svd(h0, full_matrices=False)
    un, sn, vn = u[:, :order], sv[:order], vt[:order].T
    w = 1.0 / np.sqrt(sn)
    phi = (w[:, None] * (un.T @ h1 @ vn)) * w[None, :]
    z = np.linalg.eigvals(phi)
    roots = np.log(z.astype(complex)) / dt
    # reconstruction: C = first block row of U_n S^(1/2), x0_j = columns of S^(1/2) V_n^T
    cmat = un[:n_out, :] * np.sqrt(sn)[None, :]
    x0 = np.sqrt(sn)[:, None] * vt[:order, :m]
    est = np.empty_like(y)
    x = x0
    for k in range(n_samples):
        est[k] = cmat @ x
        x = phi @ x
    resid = float(np.sqrt(np.mean((est - y) ** 2)) / np.sqrt(np.mean(y**2)))
    return EraResult(roots, sv, resid, dt, (n_samples - 1) * dt, order)
