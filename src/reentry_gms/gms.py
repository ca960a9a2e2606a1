"""Generalized Multiple Scales (GMS) solutions of slowly varying linear ODEs (thesis Ch. 3).

For ``y^(n) + w_{n-1}(t) y^(n-1) + ... + w_0(t) y = 0`` with slowly varying ``w`` and the
characteristic polynomial ``P(s, t) = s^n + w_{n-1} s^(n-1) + ... + w_0``, every simple root
``k_j(t)`` of ``P`` (a "clock" root) gives the first-order GMS (WKB) factor

    u_j(t) = exp( integral k_j dt ) * exp( -1/2 integral P_ss(k_j) k_j' / P_s(k_j) dt )     (*)

(``P_s``, ``P_ss``: first and second s-derivatives of ``P``). The first exponential is the fast
solution, the second the slow one. (*) replaces the thesis' garbled Eq. 3.10; it follows from
substituting ``y = A exp(integral k)`` and keeping the O(epsilon) terms:
``P_s(k) A' + 1/2 P_ss(k) k' A = 0``. Numerically the slow factor is evaluated in the
equivalent closed form

    A_j = P_s(k_j)^(-1/2) * exp( 1/2 integral (d_t P_s)(k_j) / P_s(k_j) dt ),

where ``d_t P_s(s) = sum_m m w_m'(t) s^(m-1)`` only differentiates the coefficients. For n = 2
this is the thesis' slow solution ``|w1^2 - 4 w0|^(-1/4)`` (Eqs. 3.4, 4.21) times
``exp(1/2 integral w1' / (2k + w1))``, a pure phase correction in the oscillatory case.
The root motion is ``k_j' = -(d_t P)(k_j) / P_s(k_j)`` (implicit differentiation).

Real solutions: a real root gives one basis function ``u_j``; a complex pair ``k, conj(k)`` gives
``Re u`` and ``Im u`` (Eqs. 3.5, 3.11). The solution is the linear combination of the selected
basis functions whose value and first ``m-1`` derivatives at ``t[0]`` equal the given initial
conditions exactly (m = number of selected roots); derivatives of each basis function are
those of the formula itself, ``u' = (k + A'/A) u`` and so on.

Validity: the first-order factor is an asymptotic result. Its local small parameter is the
slowness ``eta_j = |k_j'| / min_{i != j} |k_j - k_i|^2`` (for n = 2 the classical WKB measure
``|k'| / |k1 - k2|^2``). At a turning point two roots coalesce (``P_s(k) -> 0``), ``eta -> inf``
and (*) blows up; the constants fitted at ``t[0]`` also do not carry across a turning point
(a connection problem). Samples from the first one where ``eta`` exceeds ``max_slowness``, or from
the first sample past a turning point of a selected root, to the end are therefore marked
invalid and their values are NaN. Validity is thus a prefix of the grid.

The independent variable is anything (time in s, or vehicle lengths xi); coefficient units are
the matching inverse powers. No ROS import here.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from itertools import permutations

import numpy as np
from scipy.integrate import cumulative_simpson
from scipy.interpolate import CubicSpline
from scipy.linalg.lapack import dgtsv

DEFAULT_MAX_SLOWNESS = 0.5
"""Default threshold on eta = |k'|/|k_j - k_i|^2 above which a sample is declared invalid.

Calibrated on Airy's equation approaching its turning point (tests/core/test_gms.py): the error
relative to the local amplitude is about 0.4 eta there (eta 0.1: 3 %, 0.2: 9.5 %, 0.5: 20 %).
Beyond eta = 0.5 the first-order formula is not trusted; at the turning point eta -> inf."""


@dataclass(frozen=True)
class TurningPoint:
    """A change between a complex-conjugate pair and two real roots (Sec. 5.4 'turning point').

    t: location on the grid variable, linearly interpolated where the squared root separation
    ``(k_a - k_b)^2`` (negative for a complex pair, positive for two real roots) crosses zero.
    index: first sample after the crossing. roots: the two tracked root indices involved.
    kind: "complex_to_real" or "real_to_complex" in grid order.
    """

    t: float
    index: int
    roots: tuple[int, int]
    kind: str


@dataclass(frozen=True)
class ModeSolution:
    """One mode of a modal GMS solution: a real root or a complex pair (upper root ``root``).

    basis: (N, 1) for a real root [u], (N, 2) for a pair [Re u, Im u]; full GMS (fast * slow),
    normalised so that u(t0) = 1. fast_basis: the same for exp(integral k) alone.
    slow: |A(t)/A(t0)|, the slow amplitude factor. slow_phase: arg(A(t)/A(t0)) [rad].
    slowness: eta of the root, (N,).
    """

    kind: str  # "real" | "oscillatory"
    root: int
    basis: np.ndarray
    fast_basis: np.ndarray
    slow: np.ndarray
    slow_phase: np.ndarray
    slowness: np.ndarray


@dataclass(frozen=True)
class ModalGMS:
    """Result of :func:`modal`.

    t: grid (N,). y, dy: full GMS solution and its derivative (NaN where not valid).
    fast, dfast: the fast-only solution (exp(integral k) basis, no slow factor), fitted to the
    same initial conditions (the thesis' 'fast scale solution', Figs. 4-4, 4-5, 5-10).
    k: tracked clock roots (N, n), complex. selected: indices of the roots used.
    modes: one ModeSolution per real root / complex pair used. coefficients: the real constants
    C multiplying the concatenated mode bases (order of ``modes``); fast_coefficients likewise.
    initial_state: y, y', ..., y^(n-1) of the GMS formula at t0 (n = equation order): equal to
    ``ics`` for the given orders, the formula's own values beyond (use it to start a numerical
    reference of a modal solution in the same modes).
    slowness: max eta over the selected roots (N,). valid: per-sample validity mask (a prefix).
    turning_points: every turning point among all roots on the grid.
    """

    t: np.ndarray
    y: np.ndarray
    dy: np.ndarray
    fast: np.ndarray
    dfast: np.ndarray
    k: np.ndarray
    selected: tuple[int, ...]
    modes: tuple[ModeSolution, ...]
    coefficients: np.ndarray
    fast_coefficients: np.ndarray
    initial_state: np.ndarray
    slowness: np.ndarray
    valid: np.ndarray
    turning_points: tuple[TurningPoint, ...]
    max_slowness: float
    notes: tuple[str, ...] = field(default=())


@dataclass(frozen=True)
class SecondOrderGMS:
    """Result of :func:`second_order` for y'' + omega1 y' + omega0 y = 0 (Eqs. 3.1-3.5, 4.12).

    t: grid. y: full GMS solution (slow * fast), dy its derivative. fast: the fast-only solution
    exp(integral k_r)(C1 sin integral k_i + C2 cos integral k_i) with C1, C2 fitted to the same
    initial conditions (Eq. 3.5). slow: slow amplitude factor |A(t)/A(t0)|; in the oscillatory
    case exactly (|omega1^2 - 4 omega0|(t) / |omega1^2 - 4 omega0|(t0))^(-1/4) (Eq. 3.4).
    slow_phase: the phase correction arg(A/A0) [rad]. k: (N, 2) clock roots
    (-omega1 +- sqrt(omega1^2 - 4 omega0))/2; column 0 is the upper (Im >= 0) root.
    discriminant: omega1^2 - 4 omega0 (negative = oscillatory). slowness: eta (N,).
    valid: per-sample mask (prefix), y/dy/fast/slow are NaN where False. turning_points: where
    the discriminant changes sign.
    """

    t: np.ndarray
    y: np.ndarray
    dy: np.ndarray
    fast: np.ndarray
    slow: np.ndarray
    slow_phase: np.ndarray
    k: np.ndarray
    discriminant: np.ndarray
    slowness: np.ndarray
    valid: np.ndarray
    turning_points: tuple[TurningPoint, ...]
    coefficients: np.ndarray
    fast_coefficients: np.ndarray
    max_slowness: float
    modal: ModalGMS

    @property
    def k_upper(self) -> np.ndarray:
        """The root with Im k >= 0 (k_r + i k_i of Eqs. 3.5, 4.16-4.17)."""
        return self.k[:, 0]


# ---------------------------------------------------------------------------------------------
# input checks


def check_grid(t, name: str = "t") -> np.ndarray:
    """A finite, 1-D, strictly monotonic grid of at least 3 samples, else ValueError naming it."""
    a = np.asarray(t, dtype=float)
    if a.ndim != 1:
        raise ValueError(f"{name}: must be 1-D, got shape {a.shape}")
    if a.size < 3:
        raise ValueError(f"{name}: needs at least 3 samples, got {a.size}")
    d = np.diff(a)
    if np.isfinite(a).all() and ((d > 0).all() if d[0] > 0 else (d < 0).all()):
        return a  # the common case; the checks below only name what is wrong
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise ValueError(f"{name}: non-finite value {a[bad[0]]!r} at index {bad[0]}")
    sign = np.sign(d[0])
    wrong = np.flatnonzero(np.sign(d) != sign) if sign != 0 else np.array([0])
    if wrong.size:
        i = int(wrong[0])
        raise ValueError(
            f"{name}: not strictly monotonic at index {i + 1} ({a[i]!r} -> {a[i + 1]!r})"
        )
    return a


def check_samples(values, n: int, name: str) -> np.ndarray:
    """A finite real 1-D array of length n, else ValueError naming it."""
    a = np.asarray(values, dtype=float)
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.ndim != 1:
        raise ValueError(f"{name}: must be 1-D, got shape {a.shape}")
    if a.size != n:
        raise ValueError(f"{name}: length {a.size} does not match the grid length {n}")
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise ValueError(f"{name}: non-finite value {a[bad[0]]!r} at index {bad[0]}")
    return a


def _check_scalar(value, name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be a real number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name}: must be finite, got {v!r}")
    return v


# ---------------------------------------------------------------------------------------------
# numerical helpers on a monotonic grid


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


def _simpson_pieces(x21, x32, f1, f2, f3):
    """Integral over the interval of length x21 from three samples (scipy's eq. 8, same ops)."""
    x31 = x21 + x32
    x21_x31 = x21 / x31
    x21x21_x31x32 = x21_x31 * (x21 / x32)
    coeff1 = 3 - x21_x31
    coeff2 = 3 + x21x21_x31x32 + x21_x31
    coeff3 = -x21x21_x31x32
    return x21 / 6 * (coeff1 * f1 + coeff2 * f2 + coeff3 * f3)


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


def _polyval_rows(c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """sum_m c[m, i] s[i]^m for each sample i (c ascending powers, shape (M, N))."""
    out = np.zeros_like(s, dtype=complex)
    for m in range(c.shape[0] - 1, -1, -1):
        out = out * s + c[m]
    return out


def poly_derivative_coefficients(w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ascending coefficients (incl. the leading 1) of P_s and P_ss from w (n, N)."""
    n, N = w.shape
    full = np.vstack([w, np.ones((1, N))])  # P coefficients, ascending, degree n
    m = np.arange(n + 1)[:, None]
    ps = (m * full)[1:]  # degree n-1
    pss = (m[:-1] * ps)[1:] if n >= 2 else np.zeros((1, N))
    return ps, pss


# ---------------------------------------------------------------------------------------------
# roots


def polynomial_roots(w: np.ndarray) -> np.ndarray:
    """Roots (N, n) of s^n + w_{n-1} s^{n-1} + ... + w_0 per sample (companion eigenvalues).

    w: (n, N), w[m] the coefficient of s^m. Real roots come out with exactly zero imaginary part
    (LAPACK dgeev), which the turning-point detection relies on. Unordered.
    """
    n, N = w.shape
    if n == 1:
        return (-w[0]).astype(complex)[:, None]
    if n == 2:
        return _quadratic_roots(w[1], w[0])
    comp = np.zeros((N, n, n))
    comp[:, 0, :] = -w[::-1].T  # first row: -w_{n-1} ... -w_0
    comp[:, np.arange(1, n), np.arange(n - 1)] = 1.0
    return np.linalg.eigvals(comp).astype(complex)


def _quadratic_roots(w1: np.ndarray, w0: np.ndarray) -> np.ndarray:
    """(N, 2) roots of s^2 + w1 s + w0; column 0 has Im >= 0 (or is the larger real root)."""
    disc = w1 * w1 - 4.0 * w0
    sq = np.sqrt(np.abs(disc))
    k = np.empty((w1.size, 2), dtype=complex)
    osc = disc < 0
    if osc.all():  # the same values as the general branch below, without the real-pair work
        half = 0.5 * sq
        k[:, 0].real = -0.5 * w1 + 0.0
        k[:, 0].imag = half
        k[:, 1].real = -0.5 * w1 - 0.0
        k[:, 1].imag = 0.0 - half
        return k
    # real pair: stable form avoiding cancellation
    q = -0.5 * (w1 + np.where(w1 >= 0, 1.0, -1.0) * sq)
    with np.errstate(divide="ignore", invalid="ignore"):
        r_other = np.where(q != 0, w0 / np.where(q != 0, q, 1.0), 0.0)
    hi = np.maximum(q, r_other)
    lo = np.minimum(q, r_other)
    k[:, 0] = np.where(osc, -0.5 * w1 + 0.5j * sq, hi)
    k[:, 1] = np.where(osc, -0.5 * w1 - 0.5j * sq, lo)
    return k


def track_roots(k: np.ndarray) -> np.ndarray:
    """Reorder the columns of k (N, n) so that each column is a continuous root branch.

    Fast path: a canonical order (complex upper roots, their conjugates, real roots by value)
    is accepted when no root jumps more than a third of its distance to the nearest other root
    between samples. Otherwise roots are matched sample to sample by minimal total distance.
    """
    N, n = k.shape
    if n == 1:
        return k.copy()
    canon = _canonical_order(k)
    if _is_continuous(canon):
        return canon
    out = np.empty_like(k)
    out[0] = canon[0]
    perms = np.array(list(permutations(range(n)))) if n <= 6 else None
    for i in range(1, N):
        prev, cur = out[i - 1], k[i]
        if perms is not None:
            cost = np.abs(cur[perms] - prev[None, :]).sum(axis=1)
            out[i] = cur[perms[int(np.argmin(cost))]]
        else:  # pragma: no cover - large n
            from scipy.optimize import linear_sum_assignment

            rows, cols = linear_sum_assignment(np.abs(prev[:, None] - cur[None, :]))
            out[i, rows] = cur[cols]
    return out


def _canonical_order(k: np.ndarray) -> np.ndarray:
    key_real = np.where(k.imag == 0, 0, 1)
    # order: complex with Im>0 by descending |Im|, then their conjugates, then reals descending
    grp = np.where(k.imag > 0, 0, np.where(k.imag < 0, 1, 2))
    sec = np.where(key_real == 1, -np.abs(k.imag), -k.real)
    idx = np.lexsort((sec, grp), axis=1)
    return np.take_along_axis(k, idx, axis=1)


def _is_continuous(k: np.ndarray) -> bool:
    if k.shape[0] < 2:
        return True
    jump = np.abs(np.diff(k, axis=0))
    sep = _separation(k)
    lim = np.minimum(sep[1:], sep[:-1])
    return bool(np.all(jump <= lim / 3.0 + 1e-300))


def _separation(k: np.ndarray) -> np.ndarray:
    """min_{i != j} |k_j - k_i| per sample and root, (N, n)."""
    n = k.shape[1]
    d = np.abs(k[:, :, None] - k[:, None, :])
    d[:, np.arange(n), np.arange(n)] = np.inf
    return d.min(axis=2)


def find_turning_points(t: np.ndarray, k: np.ndarray) -> tuple[TurningPoint, ...]:
    """Turning points between tracked root columns: a conjugate pair becoming two real roots."""
    N, n = k.shape
    is_real = k.imag == 0
    events: list[TurningPoint] = []
    for i in np.flatnonzero(np.any(is_real[1:] != is_real[:-1], axis=1)) + 1:
        changed = np.flatnonzero(is_real[i] != is_real[i - 1])
        used: set[int] = set()
        for a in changed:
            if a in used:
                continue
            # its partner: the other changed root nearest to it at the sample after/before
            others = [b for b in changed if b != a and b not in used]
            if not others:
                continue
            b = min(others, key=lambda j: abs(k[i, j] - k[i, a]) + abs(k[i - 1, j] - k[i - 1, a]))
            used.update((a, b))
            d0 = ((k[i - 1, a] - k[i - 1, b]) ** 2).real
            d1 = ((k[i, a] - k[i, b]) ** 2).real
            frac = d0 / (d0 - d1) if d0 != d1 else 0.5
            tc = float(t[i - 1] + frac * (t[i] - t[i - 1]))
            kind = "complex_to_real" if is_real[i, a] else "real_to_complex"
            events.append(TurningPoint(t=tc, index=int(i), roots=(int(a), int(b)), kind=kind))
    return tuple(events)


# ---------------------------------------------------------------------------------------------
# the modal GMS solution


@dataclass(frozen=True)
class _RootFactor:
    log_fast: np.ndarray  # integral k dt
    log_slow: np.ndarray  # ln A - ln A(t0)
    g: np.ndarray  # k + A'/A
    kdot: np.ndarray  # k'
    slowness: np.ndarray


def _root_factor(t, w, dw, kj, k_all, j, ps_c, pss_c) -> _RootFactor:
    n = w.shape[0]
    ps = _polyval_rows(ps_c, kj)
    pss = _polyval_rows(pss_c, kj) if n >= 2 else np.zeros_like(kj)
    dtP = _polyval_rows(dw, kj)  # sum_m w_m' k^m
    m = np.arange(n)[:, None]
    dtPs = _polyval_rows((m * dw)[1:], kj) if n >= 2 else np.zeros_like(kj)
    with np.errstate(divide="ignore", invalid="ignore"):
        kdot = -dtP / ps
        a = -0.5 * pss * kdot / ps
        both = cumulative_integral(t, np.stack([kj, np.where(ps != 0, dtPs / ps, np.nan)]))
    log_fast, corr = both[0], both[1]
    with np.errstate(divide="ignore", invalid="ignore"):
        log_ps = np.log(np.abs(ps)) + 1j * np.unwrap(np.angle(ps))
        log_slow = -0.5 * (log_ps - log_ps[0]) + 0.5 * corr
    others = np.delete(k_all, j, axis=1)
    sep = np.min(np.abs(others - kj[:, None]), axis=1) if n > 1 else np.full(kj.shape, np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        eta = np.abs(kdot) / sep**2
    eta = np.where(np.isfinite(eta), eta, np.inf)
    return _RootFactor(log_fast, log_slow, kj + a, kdot, eta)


def _bell_derivatives(gders: Sequence[complex], order: int) -> list[complex]:
    """u^(m)(t0)/u(t0), m = 0..order, for u = exp(phi) with phi' = g; gders = g, g', g'', ..."""
    # polynomials in the derivatives of g: B_0 = 1, B_{m+1} = B_m' + g B_m. Represent B_m as a
    # function of (g, g', ...) evaluated symbolically through a small recursion on dicts.
    # monomial: tuple of exponents e with e[r] the power of g^(r).
    R = max(order, 1)
    polys: list[dict[tuple[int, ...], float]] = [{(0,) * R: 1.0}]
    for _ in range(order):
        p = polys[-1]
        nxt: dict[tuple[int, ...], float] = {}
        for mono, c in p.items():
            # times g
            e = list(mono)
            e[0] += 1
            nxt[tuple(e)] = nxt.get(tuple(e), 0.0) + c
            # derivative: d/dt (g^(r))^e = e (g^(r))^(e-1) g^(r+1)
            for r, er in enumerate(mono):
                if er == 0 or r + 1 >= R:
                    continue
                e = list(mono)
                e[r] -= 1
                e[r + 1] += 1
                nxt[tuple(e)] = nxt.get(tuple(e), 0.0) + c * er
        polys.append(nxt)
    vals = list(gders) + [0.0] * (R - len(gders))
    out = []
    for p in polys:
        s = 0.0 + 0.0j
        for mono, c in p.items():
            term = c
            for r, er in enumerate(mono):
                if er:
                    term = term * vals[r] ** er
            s += term
        out.append(s)
    return out


def _select_modes(k0: np.ndarray, select: Sequence[int]) -> list[tuple[str, int]]:
    """Group selected root indices into ('real', j) and ('oscillatory', j_upper) entries."""
    spec: list[tuple[str, int]] = []
    chosen = list(dict.fromkeys(int(j) for j in select))
    used: set[int] = set()
    for j in chosen:
        if j in used:
            continue
        if k0[j].imag == 0:
            spec.append(("real", j))
            used.add(j)
            continue
        partner = [i for i in chosen if i != j and i not in used and k0[i].imag != 0]
        if not partner:
            raise ValueError(
                f"select: complex root {j} ({k0[j]:.4g}) needs its conjugate selected too"
            )
        p = min(partner, key=lambda i: abs(k0[i] - np.conj(k0[j])))
        if abs(k0[p] - np.conj(k0[j])) > 1e-9 * max(1.0, abs(k0[j])):
            raise ValueError(f"select: root {j} ({k0[j]:.4g}) has no conjugate among the selection")
        upper = j if k0[j].imag > 0 else p
        spec.append(("oscillatory", upper))
        used.update((j, p))
    return spec


def modal(
    t,
    w: Sequence,
    ics: Sequence[float],
    *,
    select: Sequence[int] | Callable[[np.ndarray], Sequence[int]] | None = None,
    dw: Sequence | None = None,
    roots: np.ndarray | None = None,
    max_slowness: float = DEFAULT_MAX_SLOWNESS,
) -> ModalGMS:
    """n-th order modal GMS solution of y^(n) + w_{n-1} y^(n-1) + ... + w_0 y = 0 (Sec. 3.3).

    t: grid (strictly monotonic). w: n arrays, w[m] the coefficient of y^(m) on the grid
    (units 1/[t]^(n-m)). ics: y(t0), y'(t0), ..., y^(r-1)(t0) where r = number of selected
    roots (all n by default: the full solution; fewer for a modal solution, e.g. the short
    period pair of Eq. 5.23 with y(0), y'(0)). select: root indices into the tracked ``k`` (see
    :func:`clock_roots`) or a callable taking the roots at t0 (n,) and returning indices.
    dw: coefficient derivatives dw_m/dt on the grid (default: cubic-spline derivative of w).
    roots: precomputed tracked roots (N, n) (default: companion eigenvalues, tracked).
    max_slowness: eta threshold of the validity mask.
    Returns :class:`ModalGMS`. Raises ValueError naming the bad argument.
    """
    tt = check_grid(t)
    N = tt.size
    n = len(w)
    if n < 1:
        raise ValueError("w: needs at least one coefficient array")
    W = np.vstack([check_samples(w[m], N, f"w[{m}]") for m in range(n)])
    if dw is None:
        DW = np.vstack([spline_derivative(tt, W[m]) for m in range(n)])
    else:
        if len(dw) != n:
            raise ValueError(f"dw: needs {n} arrays, got {len(dw)}")
        DW = np.vstack([check_samples(dw[m], N, f"dw[{m}]") for m in range(n)])
    if roots is None:
        K = track_roots(polynomial_roots(W))
    else:
        K = np.asarray(roots, dtype=complex)
        if K.shape != (N, n):
            raise ValueError(f"roots: shape {K.shape} does not match ({N}, {n})")
    if callable(select):
        sel = tuple(int(j) for j in select(K[0].copy()))
    elif select is None:
        sel = tuple(range(n))
    else:
        sel = tuple(int(j) for j in select)
    if any(j < 0 or j >= n for j in sel):
        raise ValueError(f"select: root indices must be in 0..{n - 1}, got {sel}")
    ic = [_check_scalar(v, f"ics[{i}]") for i, v in enumerate(ics)]
    if len(ic) != len(sel):
        raise ValueError(
            f"ics: {len(sel)} initial conditions needed for roots {sel}, got {len(ic)}"
        )
    return _modal_core(tt, W, DW, K, sel, ic, float(max_slowness))


def _modal_core(tt, W, DW, K, sel, ic, max_slowness) -> ModalGMS:
    ps_c, pss_c = poly_derivative_coefficients(W)
    spec = _select_modes(K[0], sel)
    factors = {}
    for _, j in spec:
        factors[j] = _root_factor(tt, W, DW, K[:, j], K, j, ps_c, pss_c)
    C, B, dB, state0 = _fit_all(tt, factors, K, spec, ic, use_slow=True)
    Cf, Bf, dBf, _ = _fit_all(tt, factors, K, spec, ic, use_slow=False)
    tps = find_turning_points(tt, K)
    involved = set(sel) | {int(np.argmin(np.abs(K[0] - np.conj(K[0, j])))) for j in sel}
    return _assemble(
        tt,
        K,
        tuple(sel),
        spec,
        [factors[j].log_slow for _, j in spec],
        [factors[j].slowness for _, j in spec],
        (B, dB, Bf, dBf),
        (C, Cf, state0),
        tps,
        [tp.index for tp in tps if set(tp.roots) & involved],
        max_slowness,
    )


def _assemble(
    tt, K, sel, spec, log_slow, slowness, bases, constants, tps, cut_at, max_slowness
) -> ModalGMS:
    """The modal result from the fitted bases: y = B C (and its derivative, the fast-only
    solution), valid as a prefix (slowness <= max_slowness, finite, before the turning points at
    ``cut_at``), NaN where invalid. bases = (B, dB, Bf, dBf), (N, m) each; constants = (C, Cf,
    initial state); log_slow, slowness: per mode of ``spec``."""
    B, dB, Bf, dBf = bases
    C, Cf, state0 = constants
    y = B @ C
    dy = dB @ C
    eta_sel = np.max(np.stack(slowness), axis=0)
    valid, _, notes = _valid_prefix(
        tt, np.isfinite(y) & np.isfinite(dy) & (eta_sel <= max_slowness), cut_at
    )
    invalid = ~valid
    modes = []
    col = 0
    for r, (kind, j) in enumerate(spec):
        width = 1 if kind == "real" else 2
        slow_c = np.exp(log_slow[r])
        modes.append(
            ModeSolution(
                kind=kind,
                root=j,
                basis=_nan_where(B[:, col : col + width], invalid),
                fast_basis=_nan_where(Bf[:, col : col + width], invalid),
                slow=_nan_where(np.abs(slow_c), invalid),
                slow_phase=_nan_where(_unwrap(np.angle(slow_c)), invalid),
                slowness=slowness[r],
            )
        )
        col += width
    return ModalGMS(
        t=tt,
        y=_nan_where(y, invalid),
        dy=_nan_where(dy, invalid),
        fast=_nan_where(Bf @ Cf, invalid),
        dfast=_nan_where(dBf @ Cf, invalid),
        k=K,
        selected=sel,
        modes=tuple(modes),
        coefficients=C,
        fast_coefficients=Cf,
        initial_state=state0,
        slowness=eta_sel,
        valid=valid,
        turning_points=tps,
        max_slowness=max_slowness,
        notes=notes,
    )


def _fit_all(tt, factors, K, spec, ics, use_slow: bool):
    """Real constants C with sum_j C_j basis_j^(r)(t0) = ics[r]; also the full initial state.

    Returns (C, bases (N, m), dbases (N, m), state (n,)) where state[r] = y^(r)(t0) of the fitted
    combination for r = 0..n-1 (n = equation order).
    """
    m = len(ics)
    n = K.shape[1]
    rows, bases, dbases = [], [], []
    for kind, j in spec:
        f = factors[j]
        if use_slow:
            logu, g = f.log_fast + f.log_slow, f.g
        else:
            logu, g = f.log_fast, K[:, j]
        u = np.exp(logu)
        du = g * u
        if n >= 3:
            gders = _derivatives_at_start(tt, g, n - 2)
        else:
            gders = [complex(g[0])]
        d0 = np.asarray(_bell_derivatives(gders, n - 1))
        if kind == "real":
            bases.append(u.real[:, None])
            dbases.append(du.real[:, None])
            rows.append(d0.real[:, None])
        else:
            bases.append(np.stack([u.real, u.imag], axis=1))
            dbases.append(np.stack([du.real, du.imag], axis=1))
            rows.append(np.stack([d0.real, d0.imag], axis=1))
    M = np.hstack(rows)  # (n, m): row r = r-th derivative at t0
    C = np.linalg.solve(M[:m], np.asarray(ics, dtype=float))
    return C, np.hstack(bases), np.hstack(dbases), M @ C


def _valid_prefix(tt: np.ndarray, valid: np.ndarray, cut_at) -> tuple[np.ndarray, int, tuple]:
    """Make ``valid`` (modified in place) a prefix: False from its first False sample and from
    the first index in ``cut_at`` (turning points) on. Returns (valid, stop index, notes)."""
    n = tt.size
    bad = np.flatnonzero(~valid)
    stop = min([int(bad[0]) if bad.size else n, *cut_at])
    notes = []
    if stop < n:
        valid[stop:] = False
        notes.append(f"invalid from sample {stop} (t = {tt[stop]:.6g}) on")
    if stop == 0:
        notes.append("the initial point itself violates the validity condition")
    return valid, stop, tuple(notes)


def _nan_where(a: np.ndarray, mask: np.ndarray) -> np.ndarray:
    out = np.array(a, dtype=float, copy=True)
    out[mask] = np.nan
    return out


def clock_roots(t, w: Sequence) -> np.ndarray:
    """Tracked roots (N, n) of s^n + ... + w_0 on a grid: the indices :func:`modal` selects."""
    tt = check_grid(t)
    W = np.vstack([check_samples(w[m], tt.size, f"w[{m}]") for m in range(len(w))])
    return track_roots(polynomial_roots(W))


# ---------------------------------------------------------------------------------------------
# second order (Eqs. 3.1-3.5, 4.8, 4.12)


def second_order(
    t,
    omega1,
    omega0,
    y0: float,
    dy0: float,
    *,
    domega1=None,
    domega0=None,
    max_slowness: float = DEFAULT_MAX_SLOWNESS,
) -> SecondOrderGMS:
    """First-order GMS solution of y'' + omega1(t) y' + omega0(t) y = 0 on the grid t.

    t: strictly monotonic grid of the independent variable (s, or vehicle lengths xi).
    omega1 [1/[t]], omega0 [1/[t]^2]: coefficients sampled on t (Eqs. 4.9-4.10 when t = xi).
    y0, dy0: y(t[0]) and y'(t[0]), honoured exactly by y and dy (and by ``fast`` with its own
    derivative). domega1, domega0: optional exact coefficient derivatives on the grid
    (default: cubic-spline derivatives). max_slowness: validity threshold on eta.
    Returns :class:`SecondOrderGMS`; ValueError naming the argument on bad input.

    The n = 2 case of :func:`modal` written out with the quadratic's closed forms (P_s = 2k +
    omega1, d_t P_s = omega1') and vectorised numpy only; :func:`second_order_general` is the
    same computation through the generic machinery (the reference of the equivalence test).
    """
    tt = check_grid(t)
    N = tt.size
    w1 = check_samples(omega1, N, "omega1")
    w0 = check_samples(omega0, N, "omega0")
    y0f = _check_scalar(y0, "y0")
    dy0f = _check_scalar(dy0, "dy0")
    if domega1 is None or domega0 is None:
        both = fast_spline_derivative_rows(tt, np.vstack([w1, w0]))
    dw1 = both[0] if domega1 is None else check_samples(domega1, N, "domega1")
    dw0 = both[1] if domega0 is None else check_samples(domega0, N, "domega0")
    return _second_order_core(tt, w1, w0, dw1, dw0, (y0f, dy0f), float(max_slowness))


def _second_order_core(tt, w1, w0, dw1, dw0, ic, max_slowness) -> SecondOrderGMS:
    """:func:`_modal_core` for n = 2 with the roots of :func:`_quadratic_roots` (see there)."""
    N = tt.size
    disc = w1 * w1 - 4.0 * w0
    if disc.max() < 0:
        return _second_order_oscillatory(tt, w1, w0, dw1, dw0, disc, ic, max_slowness)
    K = _quadratic_roots(w1, w0)
    _, pss_c = poly_derivative_coefficients(np.vstack([w0, w1]))
    pss_row = pss_c[0]  # P_ss as the generic path evaluates it (a constant for n = 2)
    spec = _select_modes(K[0], (0, 1))
    roots = [j for _, j in spec]
    nr = len(roots)
    kj = K[:, roots].T  # (nr, N)
    k_other = K[:, [1 - j for j in roots]].T
    with np.errstate(divide="ignore", invalid="ignore"):
        ps = 2.0 * kj + w1
        pss = pss_row + 0j
        kdot = -(dw1 * kj + dw0) / ps
        a = -0.5 * pss * kdot / ps
        q = np.where(ps != 0, dw1 / ps, np.nan)
    # one Simpson pass over all real rows: Re/Im of k_j and of (d_t P_s)/P_s per root
    rows = np.empty((4 * nr, N))
    rows[0:nr], rows[nr : 2 * nr] = kj.real, kj.imag
    rows[2 * nr : 3 * nr], rows[3 * nr :] = q.real, q.imag
    ints = fast_cumulative_integral(tt, rows)
    log_fast = ints[0:nr] + 1j * ints[nr : 2 * nr]
    corr = ints[2 * nr : 3 * nr] + 1j * ints[3 * nr :]
    with np.errstate(divide="ignore", invalid="ignore"):
        phase = np.angle(ps)
        for r in range(nr):
            phase[r] = _unwrap(phase[r])
        log_ps = np.log(np.abs(ps)) + 1j * phase
        log_slow = -0.5 * (log_ps - log_ps[:, :1]) + 0.5 * corr
        eta = np.abs(kdot) / np.abs(k_other - kj) ** 2
    eta = np.where(np.isfinite(eta), eta, np.inf)
    g = kj + a

    def fit(logu, gg):
        u = np.exp(logu)
        du = gg * u
        g0 = gg[:, 0]
        if spec[0][0] == "oscillatory":
            B = np.stack([u[0].real, u[0].imag], axis=1)
            dB = np.stack([du[0].real, du[0].imag], axis=1)
            M = np.array([[1.0, 0.0], [g0[0].real, g0[0].imag]])
        else:
            B = u.real.T
            dB = du.real.T
            M = np.array([[1.0, 1.0], [g0[0].real, g0[1].real]])
        C = np.linalg.solve(M, np.asarray(ic, dtype=float))
        return C, B, dB, M @ C

    C, B, dB, state0 = fit(log_fast + log_slow, g)
    Cf, Bf, dBf, _ = fit(log_fast, kj)
    real0 = K[:, 0].imag == 0  # for n = 2 both roots change kind together
    tps = () if real0.all() or not real0.any() else find_turning_points(tt, K)
    res = _assemble(
        tt,
        K,
        (0, 1),
        spec,
        log_slow,
        eta,
        (B, dB, Bf, dBf),
        (C, Cf, state0),
        tps,
        [tp.index for tp in tps],  # both roots are involved in a turning point for n = 2
        max_slowness,
    )
    return _as_second_order(res, w1 * w1 - 4.0 * w0)


def _second_order_oscillatory(tt, w1, w0, dw1, dw0, disc, ic, max_slowness) -> SecondOrderGMS:
    """:func:`_second_order_core` when the roots are a complex pair on the whole grid.

    The same formulas in real arithmetic: with k = k_r + i k_i, k_r = -omega1/2,
    k_i = sqrt(-disc)/2, P_s(k) = 2 i k_i, so (with s = 2 k_i, D = omega1' k + omega0')
    k' = (-Im D + i Re D)/s, A'/A = -1/2 P_ss k'/P_s, the slow factor
    A/A0 = (s/s0)^(-1/2) exp(-i/2 integral omega1'/s) (Eq. 3.4 times the phase correction) and
    u = exp(integral k) A/A0; no turning point, no root tracking. Agrees with the complex path
    to round-off (tests/core/test_gms_fast_path.py).
    """
    N = tt.size
    sq = np.sqrt(-disc)
    half = 0.5 * sq
    kr = -0.5 * w1 + 0.0
    K = np.empty((N, 2), dtype=complex)
    K[:, 0].real = kr
    K[:, 0].imag = half
    K[:, 1].real = -0.5 * w1 - 0.0
    K[:, 1].imag = 0.0 - half
    pss = _PSS_QUADRATIC
    Dr = dw1 * kr + dw0
    Di = dw1 * half
    kdot_r = -Di / sq
    kdot_i = Dr / sq
    g_r = kr - 0.5 * pss * kdot_i / sq  # k + A'/A
    g_i = half + 0.5 * pss * kdot_r / sq
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        eta = np.hypot(kdot_r, kdot_i) / sq**2
    eta = np.where(np.isfinite(eta), eta, np.inf)
    ints = fast_cumulative_integral(tt, np.vstack([kr, half, -dw1 / sq]))
    i_kr, i_ki = ints[0], ints[1]
    slow_phase_raw = 0.5 * ints[2]
    log_amp = -0.5 * (np.log(sq) - np.log(sq[0]))
    with np.errstate(over="ignore", invalid="ignore"):
        slow = np.exp(log_amp)
        env = np.exp(i_kr + log_amp)
        env_f = np.exp(i_kr)
    phi = i_ki + slow_phase_raw
    u_r, u_i = env * np.cos(phi), env * np.sin(phi)
    uf_r, uf_i = env_f * np.cos(i_ki), env_f * np.sin(i_ki)
    M = np.array([[1.0, 0.0], [g_r[0], g_i[0]]])
    C = _solve_unit_lower(M, ic)
    Cf = _solve_unit_lower(np.array([[1.0, 0.0], [kr[0], half[0]]]), ic)
    with np.errstate(invalid="ignore", over="ignore"):
        y = u_r * C[0] + u_i * C[1]
        dy = (g_r * u_r - g_i * u_i) * C[0] + (g_r * u_i + g_i * u_r) * C[1]
        fast = uf_r * Cf[0] + uf_i * Cf[1]
        dfast = (kr * uf_r - half * uf_i) * Cf[0] + (kr * uf_i + half * uf_r) * Cf[1]
    if np.all(np.abs(np.diff(slow_phase_raw)) < np.pi):
        slow_phase = slow_phase_raw  # what unwrap(angle(exp(i phase))) returns then
    else:
        slow_phase = np.unwrap(np.angle(np.exp(1j * slow_phase_raw)))

    valid, stop, notes = _valid_prefix(
        tt, np.isfinite(y) & np.isfinite(dy) & (eta <= max_slowness), ()
    )
    basis = np.empty((N, 2))
    basis[:, 0], basis[:, 1] = u_r, u_i
    fast_basis = np.empty((N, 2))
    fast_basis[:, 0], fast_basis[:, 1] = uf_r, uf_i
    slow_phase = np.array(slow_phase, copy=True)
    # every array below is this call's own: NaN in place where invalid
    for a in (y, dy, fast, dfast, slow, slow_phase, basis, fast_basis):
        a[stop:] = np.nan
    mode = ModeSolution(
        kind="oscillatory",
        root=0,
        basis=basis,
        fast_basis=fast_basis,
        slow=slow,
        slow_phase=slow_phase,
        slowness=eta,
    )
    res = ModalGMS(
        t=tt,
        y=y,
        dy=dy,
        fast=fast,
        dfast=dfast,
        k=K,
        selected=(0, 1),
        modes=(mode,),
        coefficients=C,
        fast_coefficients=Cf,
        initial_state=M @ C,
        slowness=eta,
        valid=valid,
        turning_points=(),
        max_slowness=max_slowness,
        notes=notes,
    )
    return _as_second_order(res, disc)


_PSS_QUADRATIC = float(poly_derivative_coefficients(np.zeros((2, 1)))[1][0, 0])
"""P_ss of s^2 + w1 s + w0 as the generic path evaluates it (a constant), for the n = 2 paths."""


def _solve_unit_lower(M: np.ndarray, ics) -> np.ndarray:
    """Solve [[1, 0], [a, b]] C = ics in closed form (np.linalg.solve when b == 0: it raises)."""
    if M[1, 1] == 0:
        return np.linalg.solve(M, np.asarray(ics, dtype=float))
    c0 = float(ics[0])
    return np.array([c0, (float(ics[1]) - M[1, 0] * c0) / M[1, 1]])


def second_order_general(
    t,
    omega1,
    omega0,
    y0: float,
    dy0: float,
    *,
    domega1=None,
    domega0=None,
    max_slowness: float = DEFAULT_MAX_SLOWNESS,
) -> SecondOrderGMS:
    """Reference implementation of :func:`second_order` through the generic modal machinery.

    Same arguments and result (to round-off, asserted by tests/core/test_gms_fast_path.py);
    several times slower. Kept as the reference the specialised path is checked against.

    t: strictly monotonic grid of the independent variable (s, or vehicle lengths xi).
    omega1 [1/[t]], omega0 [1/[t]^2]: coefficients sampled on t (Eqs. 4.9-4.10 when t = xi).
    y0, dy0: y(t[0]) and y'(t[0]), honoured exactly by y and dy (and by ``fast`` with its own
    derivative). domega1, domega0: optional exact coefficient derivatives on the grid
    (default: cubic-spline derivatives). max_slowness: validity threshold on eta.
    Returns :class:`SecondOrderGMS`; ValueError naming the argument on bad input.
    """
    tt = check_grid(t)
    N = tt.size
    w1 = check_samples(omega1, N, "omega1")
    w0 = check_samples(omega0, N, "omega0")
    y0f = _check_scalar(y0, "y0")
    dy0f = _check_scalar(dy0, "dy0")
    if domega1 is None or domega0 is None:
        both = spline_derivative(tt, np.stack([w1, w0], axis=-1))
    dw1 = both[:, 0] if domega1 is None else check_samples(domega1, N, "domega1")
    dw0 = both[:, 1] if domega0 is None else check_samples(domega0, N, "domega0")
    K = _quadratic_roots(w1, w0)
    W = np.vstack([w0, w1])
    DW = np.vstack([dw0, dw1])
    res = _modal_core(tt, W, DW, K, (0, 1), [y0f, dy0f], float(max_slowness))
    return _as_second_order(res, w1 * w1 - 4.0 * w0)


def _as_second_order(res: ModalGMS, discriminant: np.ndarray) -> SecondOrderGMS:
    """The n = 2 view of a modal result; ``slow`` is the first mode's (the oscillatory pair's,
    or the dominant real root's when both roots are real at t0)."""
    return SecondOrderGMS(
        t=res.t,
        y=res.y,
        dy=res.dy,
        fast=res.fast,
        slow=res.modes[0].slow,
        slow_phase=res.modes[0].slow_phase,
        k=res.k,
        discriminant=discriminant,
        slowness=res.slowness,
        valid=res.valid,
        turning_points=res.turning_points,
        coefficients=res.coefficients,
        fast_coefficients=res.fast_coefficients,
        max_slowness=res.max_slowness,
        modal=res,
    )
