"""Numerical helpers on a monotonic grid: cumulative Simpson integrals, spline derivatives."""

from __future__ import annotations

import numpy as np
from scipy.integrate import cumulative_simpson
from scipy.interpolate import CubicSpline
from scipy.linalg.lapack import dgtsv


def cumulative_integral(t: np.ndarray, f: np.ndarray) -> np.ndarray:
    """integral_{t[0]}^{t[i]} f dt along the last axis (composite Simpson; complex allowed)."""
    if t[-1] > t[0]:
        return cumulative_simpson(f, x=t, initial=0.0, axis=-1)
    return -cumulative_simpson(f, x=-t, initial=0.0, axis=-1)


def spline_derivative(t: np.ndarray, f: np.ndarray, order: int = 1) -> np.ndarray:
    """d^order f / dt^order on the grid from a not-a-knot cubic spline along axis 0 (complex
    allowed)."""
    if t[-1] > t[0]:
        return CubicSpline(t, f).derivative(order)(t)
    return CubicSpline(t[::-1], f[::-1]).derivative(order)(t[::-1])[::-1]


def _derivatives_at_start(t: np.ndarray, f: np.ndarray, max_order: int) -> list[complex]:
    """f(t0), f'(t0), ..., f^(max_order)(t0) of a sampled function (cubic spline)."""
    out = [complex(f[0])]
    if max_order <= 0:
        return out
    if t[-1] > t[0]:
        s = CubicSpline(t, f)
    else:
        s = CubicSpline(t[::-1], f[::-1])
    for j in range(1, max_order + 1):
        out.append(complex(s.derivative(j)(t[0])))
    return out


def _simpson_coefficients(x21, x32):
    """(x21/6, coeff1, coeff2, coeff3) of the interval of length x21 next to x32 (scipy's eq. 8)."""
    x31 = x21 + x32
    x21_x31 = x21 / x31
    x21x21_x31x32 = x21_x31 * (x21 / x32)
    coeff1 = 3 - x21_x31
    coeff2 = 3 + x21x21_x31x32 + x21_x31
    coeff3 = -x21x21_x31x32
    return x21 / 6, coeff1, coeff2, coeff3


def _simpson_pieces(x21, x32, f1, f2, f3):
    """Integral over the interval of length x21 from three samples (scipy's eq. 8, same ops)."""
    h6, coeff1, coeff2, coeff3 = _simpson_coefficients(x21, x32)
    return h6 * (coeff1 * f1 + coeff2 * f2 + coeff3 * f3)


def simpson_weights(t: np.ndarray):
    """The per-interval form of :func:`fast_cumulative_integral` on the grid t (N >= 3):
    (h6, c1, c2, c3, idx, sign) with interval i's integral h6[i] (c1[i] f[idx[i, 0]] +
    c2[i] f[idx[i, 1]] + c3[i] f[idx[i, 2]]) (the same operations and sub-intervals as
    :func:`_simpson_increasing`), the cumulative integral = sign times their running sum."""
    sign = 1.0 if t[-1] > t[0] else -1.0
    x = t if sign > 0 else -t
    N = x.size
    dx = np.diff(x)
    i = np.arange(N - 1)
    odd = i % 2 == 1
    if N % 2 == 0:  # the last interval (N-2) is even: scipy takes the backward formula there
        odd[-1] = True
    x32 = np.where(odd, dx[np.maximum(i - 1, 0)], dx[np.minimum(i + 1, N - 2)])
    h6, c1, c2, c3 = _simpson_coefficients(dx, x32)
    idx = np.where(odd[:, None], i[:, None] + [1, 0, -1], i[:, None] + [0, 1, 2])
    return h6, c1, c2, c3, np.ascontiguousarray(idx, dtype=np.int64), sign


def _simpson_increasing(x: np.ndarray, F: np.ndarray) -> np.ndarray:
    """cumulative_simpson(F, x=x, initial=0, axis=-1) for increasing x and real F (R, N).

    The same composite rule and the same floating-point operations as scipy's
    ``_cumulative_simpson_unequal_intervals`` (eq. 8 of Cartwright), evaluated only on the
    sub-intervals scipy keeps (the forward formula on even intervals, the backward one on odd
    intervals and on the last), with strided slices instead of scipy's generic array-API path.
    Equality with scipy: tests/core/test_gms_fast_path.py.
    """
    dx = np.diff(x)
    R, N = F.shape
    sub = np.empty((R, N - 1))
    # forward formula (points i, i+1, i+2) on even intervals i = 0, 2, ... <= N-3
    sub[:, 0 : N - 2 : 2] = _simpson_pieces(
        dx[0 : N - 2 : 2], dx[1 : N - 1 : 2], F[:, 0 : N - 2 : 2], F[:, 1 : N - 1 : 2], F[:, 2::2]
    )
    # backward formula (points i+1, i, i-1) on odd intervals i = 1, 3, ... <= N-2
    sub[:, 1::2] = _simpson_pieces(
        dx[1::2], dx[0 : N - 2 : 2], F[:, 2::2], F[:, 1 : N - 1 : 2], F[:, 0 : N - 2 : 2]
    )
    if N % 2 == 0:  # the last interval (N-2) is even: scipy takes the backward formula there
        sub[:, -1:] = _simpson_pieces(
            dx[-1:], dx[-2:-1], F[:, N - 1 :], F[:, N - 2 : N - 1], F[:, N - 3 : N - 2]
        )
    out = np.empty((R, N))
    out[:, 0] = 0.0
    np.cumsum(sub, axis=-1, out=out[:, 1:])
    return out


def fast_cumulative_integral(t: np.ndarray, F: np.ndarray) -> np.ndarray:
    """:func:`cumulative_integral` of real rows F (R, N) (same composite Simpson, less overhead)."""
    if t.size < 3:
        return cumulative_integral(t, F)
    if t[-1] > t[0]:
        return _simpson_increasing(t, F)
    return -_simpson_increasing(-t, F)


def _spline_slopes_rows(x: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """CubicSpline(x, Y.T).derivative()(x).T for increasing x and real rows Y (m, N), N >= 4.

    Builds the same not-a-knot tridiagonal system as scipy's CubicSpline (same element-wise
    operations) and solves it with the same LAPACK routine (gtsv); the last knot is evaluated
    on the last cubic piece as PPoly does. Equality with scipy: tests/core/test_gms_fast_path.py.
    """
    dx = np.diff(x)
    slope = np.diff(Y, axis=1) / dx
    n = x.size
    d = np.empty(n)
    d[1:-1] = 2 * (dx[:-1] + dx[1:])
    d[0] = dx[1]
    d[-1] = dx[-2]
    du = np.empty(n - 1)
    du[1:] = dx[:-1]
    du[0] = x[2] - x[0]
    dl = np.empty(n - 1)
    dl[:-1] = dx[1:]
    dl[-1] = x[-1] - x[-3]
    b = np.empty_like(Y)
    b[:, 1:-1] = 3 * (dx[1:] * slope[:, :-1] + dx[:-1] * slope[:, 1:])
    dd = x[2] - x[0]
    b[:, 0] = ((dx[0] + 2 * dd) * dx[1] * slope[:, 0] + dx[0] ** 2 * slope[:, 1]) / dd
    dd = x[-1] - x[-3]
    b[:, -1] = (dx[-1] ** 2 * slope[:, -2] + (2 * dd + dx[-1]) * dx[-2] * slope[:, -1]) / dd
    _, _, _, sT, info = dgtsv(dl, d, du, b.T, 1, 1, 1, 1)  # b.T is Fortran-ordered (N, m)
    if info != 0:  # singular system: let scipy deal with it (and raise its own error)
        return CubicSpline(x, Y.T).derivative(1)(x).T
    s = sT.T
    # PPoly evaluates the derivative at x[-1] on the last piece (Horner order as in scipy)
    h = dx[-1]
    tq = (s[:, -2] + s[:, -1] - 2 * slope[:, -1]) / h
    c0 = tq / h
    c1 = (slope[:, -1] - s[:, -2]) / h - tq
    out = np.array(s, copy=True)
    out[:, -1] = s[:, -2] + (2.0 * c1) * h + (3.0 * c0) * (h * h)
    return out


def fast_spline_derivative_rows(t: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """:func:`spline_derivative` (order 1) of each real row of Y (m, N) on the grid t."""
    Y = np.asarray(Y, dtype=float)
    if t.size < 4:
        return spline_derivative(t, Y.T).T
    if t[-1] > t[0]:
        return _spline_slopes_rows(t, Y)
    return _spline_slopes_rows(t[::-1], Y[:, ::-1])[:, ::-1]


def fast_spline_derivative(t: np.ndarray, f: np.ndarray) -> np.ndarray:
    """:func:`spline_derivative` (order 1) of real f (N,) or (N, m), without scipy's overhead."""
    f = np.asarray(f, dtype=float)
    if f.ndim == 1:
        return fast_spline_derivative_rows(t, f[None, :])[0]
    return fast_spline_derivative_rows(t, f.T).T


def _unwrap(p: np.ndarray) -> np.ndarray:
    """np.unwrap(p), skipping the work when no step reaches pi (then unwrap returns p itself)."""
    if p.size < 2 or np.all(np.abs(np.diff(p)) < np.pi):
        return p
    return np.unwrap(p)
