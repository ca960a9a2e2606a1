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


@dataclass(frozen=True)
class ModeFit:
    """One fitted mode: kind "oscillatory" (root sigma0 +- i omega0) or "real" (root sigma0) at
    the window's start [1/s], their drift rates sigma1, omega1 [1/s^2] (the root moves as the
    reference does), and the standard errors of sigma0 and omega0 [1/s] (Gauss-Newton
    covariance scaled by the residual: the resolution the data give, model error included)."""

    name: str
    kind: str
    root: complex
    sigma1: float
    omega1: float
    sigma0_stderr: float
    omega0_stderr: float


@dataclass(frozen=True)
class DriftFit:
    """fit_modes result: modes (name -> ModeFit), fit_residual [-] (relative RMS), the window
    [s], dt [s] and the background polynomial degree."""

    modes: dict[str, ModeFit]
    fit_residual: float
    window: float
    dt: float
    poly_degree: int


def _basis(t: np.ndarray, theta: np.ndarray, kinds: list[str], poly_degree: int) -> np.ndarray:
    cols = []
    k = 0
    for kind in kinds:
        if kind == "oscillatory":
            s0, s1, w0, w1 = theta[k : k + 4]
            k += 4
            env = np.exp(s0 * t + 0.5 * s1 * t * t)
            ph = w0 * t + 0.5 * w1 * t * t
            cols += [env * np.cos(ph), env * np.sin(ph)]
        else:
            cols.append(np.exp(theta[k] * t))
            k += 1
    tau = t / t[-1]
    cols += [tau**d for d in range(poly_degree + 1)]
    return np.column_stack(cols)


def fit_modes(
    t: np.ndarray,
    responses: list[np.ndarray],
    guesses: dict[str, complex],
    poly_degree: int = 3,
) -> DriftFit:
    """Least-squares fit of modes whose roots drift linearly in time to free responses.

    Every channel of every experiment (``responses``: arrays (n_samples, n_channels), each
    channel scaled by its largest magnitude over all experiments) is modelled as the same
    modes with its own amplitudes, plus a polynomial of ``poly_degree`` (the modes slower
    than the window):

        oscillatory: exp(s0 t + s1 t^2/2) [a cos(w0 t + w1 t^2/2) + b sin(...)]
        real:        exp(s0 t) c      (no drift: a real mode is fitted only in a window
                                        of a few of its time constants)

    The amplitudes are solved linearly inside the residual (variable projection); the roots
    and drifts by scipy.optimize.least_squares from ``guesses`` (name -> root at t = 0; a
    root with Im > 0 is an oscillatory mode). Returned roots are those at t = 0."""
    from scipy.optimize import least_squares

    t = np.asarray(t, dtype=float)
    stack = np.stack([np.asarray(r, dtype=float) for r in responses])  # (m, N, n_ch)
    scale = np.max(np.abs(stack), axis=(0, 1))  # per channel over every run: a weakly excited
    scale[scale == 0.0] = 1.0  # channel of one run keeps its small weight
    y = np.concatenate(list(stack / scale), axis=1)
    names = list(guesses)
    kinds = ["oscillatory" if guesses[n].imag > 0 else "real" for n in names]
    theta0 = []
    for n, kind in zip(names, kinds, strict=True):
        g = guesses[n]
        theta0 += [g.real, 0.0, g.imag, 0.0] if kind == "oscillatory" else [g.real]
    theta0 = np.array(theta0)

    def residual(theta):
        phi = _basis(t, theta, kinds, poly_degree)
        coef, *_ = np.linalg.lstsq(phi, y, rcond=None)
        return (y - phi @ coef).ravel()

    # scale the unknowns: roots by 1/window, drifts by 1/window^2
    w = t[-1]
    x_scale = np.concatenate(
        [[1 / w, 1 / w**2, 1 / w, 1 / w**2] if k == "oscillatory" else [1 / w] for k in kinds]
    )
    sol = least_squares(residual, theta0, x_scale=x_scale, method="lm", xtol=1e-12, ftol=1e-12)
    r = sol.fun
    dof = max(r.size - sol.x.size, 1)
    sigma2 = float(r @ r) / dof
    try:
        cov = np.linalg.inv(sol.jac.T @ sol.jac) * sigma2
        err = np.sqrt(np.abs(np.diag(cov)))
    except np.linalg.LinAlgError:
        err = np.full(sol.x.size, np.nan)
    modes = {}
    k = 0
    for n, kind in zip(names, kinds, strict=True):
        if kind == "oscillatory":
            s0, s1, w0, w1 = sol.x[k : k + 4]
            modes[n] = ModeFit(n, kind, complex(s0, abs(w0)), s1, w1, err[k], err[k + 2])
            k += 4
        else:
            modes[n] = ModeFit(n, kind, complex(sol.x[k], 0.0), 0.0, 0.0, err[k], 0.0)
            k += 1
    resid = float(np.sqrt(np.mean(r**2)) / np.sqrt(np.mean(y**2)))
    return DriftFit(modes, resid, float(w), float(t[1] - t[0]), poly_degree)
