"""The n = 2 GMS solution of many coefficient rows in one compiled loop (numba): the kernel of
:func:`reentry_gms.gms.second_order_solution.second_order_rows`.

The formulas are those of the general (complex-root) path of ``second_order`` (Eqs. 3.1-3.5,
4.8, 4.12) sample by sample: the roots of s^2 + omega1 s + omega0 (the closed forms of
``_quadratic_roots``), per mode P_s = 2 k + omega1, k' = -(omega1' k + omega0')/P_s,
A'/A = -1/2 P_ss k'/P_s, the slow factor exp(-1/2 (ln P_s - ln P_s(t0)) + 1/2 integral
omega1'/P_s), eta = |k'|/|k_other - k|^2, the composite Simpson rule of ``numerics`` (the same
per-interval operations as scipy's cumulative_simpson), the validity prefix cut at the first
turning point. One row at a time: every temporary is a few (N,) arrays that stay in cache,
instead of ~60 numpy passes over (rows x samples) temporaries. Where the roots are a complex
pair the complex formulas reduce exactly to the real ones of the oscillatory path (P_s is
purely imaginary), which are used there.

Compiled on first use and cached on disk (``cache=True``); numba is imported only by this
module, which ``second_order_rows`` imports when called.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from reentry_gms.gms.numerics import fast_spline_derivative_rows, simpson_weights

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_BLOCK = 8  # rows per block of the spline kernel


@njit(cache=True, error_model="numpy")
def _unwrap_inplace(p):
    """np.unwrap of a 1-D array, in place (the same operations: mod(dd + pi, 2 pi) - pi)."""
    cum = 0.0
    prev = p[0]
    for i in range(1, p.size):
        cur = p[i]
        dd = cur - prev
        prev = cur
        if abs(dd) >= _PI:
            ddmod = (dd + _PI) % _TWO_PI - _PI
            if ddmod == -_PI and dd > 0:
                ddmod = _PI
            cum += ddmod - dd
        p[i] = cur + cum


@njit(cache=True, error_model="numpy")
def _cumulative_simpson(h6, c1, c2, c3, idx, sign, f, out):
    """out = integral of f from t0 (numerics.fast_cumulative_integral of one row)."""
    acc = 0.0
    out[0] = 0.0
    for i in range(h6.size):
        acc += h6[i] * (c1[i] * f[idx[i, 0]] + c2[i] * f[idx[i, 1]] + c3[i] * f[idx[i, 2]])
        out[i + 1] = sign * acc


@njit(cache=True, error_model="numpy")
def _rows_kernel(h6, c1, c2, c3, idx, sign, w1, w0, dw1, dw0, C, Cf, ms, y, dy, fast, eta):
    """Fill y, dy, fast (NaN from the first invalid sample on) and eta per row; returns the
    stop index per row (the valid prefix is [0, stop)). C, Cf: the fitted constants (R, 2)."""
    R, N = w1.shape
    F = np.empty((8, N))  # per mode m: Re k, Im k, Re q, Im q (q = omega1'/P_s) at rows 4m..
    ints = np.empty((8, N))
    g_r = np.empty((2, N))  # k + A'/A per mode (Re, Im)
    g_i = np.empty((2, N))
    lps = np.empty((2, N))  # ln |P_s|
    ang = np.empty((2, N))  # arg P_s (unwrapped)
    stops = np.empty(R, dtype=np.int64)
    for r in range(R):
        real_start = w1[r, 0] * w1[r, 0] - 4.0 * w0[r, 0] >= 0
        nr = 2 if real_start else 1
        cut = N
        osc_prev = not real_start
        eta_ok = N  # first sample with eta > ms
        for i in range(N):
            a1 = w1[r, i]
            d1 = dw1[r, i]
            d0 = dw0[r, i]
            disc = a1 * a1 - 4.0 * w0[r, i]
            osc = disc < 0
            if osc != osc_prev and cut == N:
                cut = i
            osc_prev = osc
            sq = math.sqrt(abs(disc))
            e = 0.0
            if osc:  # P_s = i sq for the upper root: the oscillatory path's real formulas
                half = 0.5 * sq
                kr = -0.5 * a1 + 0.0
                kdr = -(d1 * half) / sq
                kdi = (d1 * kr + d0) / sq
                for m in range(nr):
                    s = 1.0 if m == 0 else -1.0  # the lower root (m = 1): the conjugate
                    F[4 * m, i] = kr
                    F[4 * m + 1, i] = s * half
                    F[4 * m + 2, i] = 0.0
                    F[4 * m + 3, i] = -s * d1 / sq
                    # A'/A = -k'/P_s with P_s = i s sq; k' = s (kdr, kdi) conj for m = 1
                    g_r[m, i] = kr - kdi / sq
                    g_i[m, i] = s * (half + kdr / sq)
                    lps[m, i] = math.log(sq)
                    ang[m, i] = s * 0.5 * _PI
                    em = math.hypot(kdr, kdi) / (sq * sq)
                    e = max(e, em if math.isfinite(em) else math.inf)
            else:
                sgn = 1.0 if a1 >= 0 else -1.0
                q = -0.5 * (a1 + sgn * sq)
                other = w0[r, i] / q if q != 0 else 0.0
                hi, lo = max(q, other), min(q, other)
                for m in range(nr):
                    kj = hi if m == 0 else lo
                    sep = hi - lo
                    ps = 2.0 * kj + a1
                    F[4 * m, i] = kj
                    F[4 * m + 1, i] = 0.0
                    F[4 * m + 3, i] = 0.0
                    if ps != 0:
                        kd = -(d1 * kj + d0) / ps
                        F[4 * m + 2, i] = d1 / ps
                        g_r[m, i] = kj - kd / ps
                        g_i[m, i] = 0.0
                        lps[m, i] = math.log(abs(ps))
                        ang[m, i] = 0.0 if ps > 0 else _PI
                        em = abs(kd) / (sep * sep)
                    else:
                        F[4 * m + 2, i] = math.nan
                        g_r[m, i] = math.nan
                        g_i[m, i] = math.nan
                        lps[m, i] = -math.inf
                        ang[m, i] = 0.0
                        em = math.inf
                    e = max(e, em if math.isfinite(em) else math.inf)
            eta[r, i] = e
            if e > ms and eta_ok == N:
                eta_ok = i
        # the valid prefix ends at the first turning point or eta > ms at the latest (the
        # integrals are taken over the whole row: Simpson's formula looks one sample ahead)
        stop = min(cut, eta_ok)
        last = min(stop + 1, N)
        for m in range(nr):
            _unwrap_inplace(ang[m, :last])
            for j in range(4):
                _cumulative_simpson(h6, c1, c2, c3, idx, sign, F[4 * m + j], ints[4 * m + j])
        c0, c1r = C[r, 0], C[r, 1]
        f0, f1 = Cf[r, 0], Cf[r, 1]
        for i in range(stop):
            yy = 0.0
            dyy = 0.0
            ff = 0.0
            for m in range(nr):
                lr = -0.5 * (lps[m, i] - lps[m, 0]) + 0.5 * ints[4 * m + 2, i]
                li = -0.5 * (ang[m, i] - ang[m, 0]) + 0.5 * ints[4 * m + 3, i]
                ea = math.exp(ints[4 * m, i] + lr)
                pa = ints[4 * m + 1, i] + li
                u_r, u_i = ea * math.cos(pa), ea * math.sin(pa)
                du_r = g_r[m, i] * u_r - g_i[m, i] * u_i
                du_i = g_r[m, i] * u_i + g_i[m, i] * u_r
                ef = math.exp(ints[4 * m, i])
                pf = ints[4 * m + 1, i]
                uf_r, uf_i = ef * math.cos(pf), ef * math.sin(pf)
                if real_start:
                    cm = c0 if m == 0 else c1r
                    cfm = f0 if m == 0 else f1
                    yy += u_r * cm
                    dyy += du_r * cm
                    ff += uf_r * cfm
                else:
                    yy = u_r * c0 + u_i * c1r
                    dyy = du_r * c0 + du_i * c1r
                    ff = uf_r * f0 + uf_i * f1
            if not (math.isfinite(yy) and math.isfinite(dyy)):
                stop = i
                break
            y[r, i] = yy
            dy[r, i] = dyy
            fast[r, i] = ff
        for i in range(stop, N):
            y[r, i] = math.nan
            dy[r, i] = math.nan
            fast[r, i] = math.nan
        stops[r] = stop
    return stops


@njit(cache=True, error_model="numpy")
def _spline_slopes_kernel(x, Y, out):
    """numerics._spline_slopes_rows (not-a-knot cubic-spline slopes at the knots of increasing
    x) of each row of Y into out: the same system and the same elimination as LAPACK's dgtsv
    (partial pivoting), which that function calls; the matrix is the same for every row, so it
    is eliminated once and each row's right-hand side follows the recorded steps."""
    m, n = Y.shape
    dx = np.empty(n - 1)
    for i in range(n - 1):
        dx[i] = x[i + 1] - x[i]
    d = np.empty(n)
    du = np.empty(n - 1)
    dl = np.empty(n - 1)
    for i in range(1, n - 1):
        d[i] = 2 * (dx[i - 1] + dx[i])
        du[i] = dx[i - 1]
        dl[i - 1] = dx[i]
    d[0] = dx[1]
    d[n - 1] = dx[n - 3]
    du[0] = x[2] - x[0]
    dl[n - 2] = x[n - 1] - x[n - 3]
    fact = np.empty(n - 1)
    swap = np.zeros(n - 1, dtype=np.bool_)
    for i in range(n - 1):  # dgtsv's elimination (the last step without the fill-in)
        if abs(d[i]) >= abs(dl[i]):
            if d[i] == 0:
                raise ZeroDivisionError("singular spline system")
            fact[i] = dl[i] / d[i]
            d[i + 1] = d[i + 1] - fact[i] * du[i]
            if i < n - 2:
                dl[i] = 0.0
        else:
            swap[i] = True
            fact[i] = d[i] / dl[i]
            d[i] = dl[i]
            temp = d[i + 1]
            d[i + 1] = du[i] - fact[i] * temp
            if i < n - 2:
                dl[i] = du[i + 1]
                du[i + 1] = -fact[i] * dl[i]
            du[i] = temp
    if d[n - 1] == 0:
        raise ZeroDivisionError("singular spline system")
    # blocks of rows, the row axis innermost: each step a short vector over independent rows
    # (a single row's elimination is a chain of dependent operations), in cache
    S = np.empty((n - 1, _BLOCK))
    B = np.empty((n, _BLOCK))
    d0 = x[2] - x[0]
    d1 = x[n - 1] - x[n - 3]
    h = dx[n - 2]
    for r0 in range(0, m, _BLOCK):
        nb = min(_BLOCK, m - r0)
        for i in range(n - 1):
            for r in range(nb):
                S[i, r] = (Y[r0 + r, i + 1] - Y[r0 + r, i]) / dx[i]
        for r in range(nb):
            B[0, r] = ((dx[0] + 2 * d0) * dx[1] * S[0, r] + dx[0] ** 2 * S[1, r]) / d0
            B[n - 1, r] = (h**2 * S[n - 3, r] + (2 * d1 + h) * dx[n - 3] * S[n - 2, r]) / d1
        for i in range(1, n - 1):
            for r in range(nb):
                B[i, r] = 3 * (dx[i] * S[i - 1, r] + dx[i - 1] * S[i, r])
        for i in range(n - 1):
            f = fact[i]
            if swap[i]:
                for r in range(nb):
                    temp = B[i, r]
                    B[i, r] = B[i + 1, r]
                    B[i + 1, r] = temp - f * B[i + 1, r]
            else:
                for r in range(nb):
                    B[i + 1, r] = B[i + 1, r] - f * B[i, r]
        for r in range(nb):
            B[n - 1, r] = B[n - 1, r] / d[n - 1]
            B[n - 2, r] = (B[n - 2, r] - du[n - 2] * B[n - 1, r]) / d[n - 2]
        for i in range(n - 3, -1, -1):
            for r in range(nb):
                B[i, r] = (B[i, r] - du[i] * B[i + 1, r] - dl[i] * B[i + 2, r]) / d[i]
        for r in range(nb):
            for i in range(n - 1):
                out[r0 + r, i] = B[i, r]
            # the last knot on the last cubic piece, as PPoly evaluates it
            tq = (B[n - 2, r] + B[n - 1, r] - 2 * S[n - 2, r]) / h
            cc0 = tq / h
            cc1 = (S[n - 2, r] - B[n - 2, r]) / h - tq
            out[r0 + r, n - 1] = B[n - 2, r] + (2.0 * cc1) * h + (3.0 * cc0) * (h * h)


def spline_slopes_rows(t, Y):
    """numerics.fast_spline_derivative_rows of the rows Y (m, N) on the grid t, exactly."""
    Y = np.asarray(Y, dtype=float)
    if t.size < 4:
        return fast_spline_derivative_rows(t, Y)
    out = np.empty_like(Y)
    if t[-1] > t[0]:
        _spline_slopes_kernel(np.ascontiguousarray(t), np.ascontiguousarray(Y), out)
        return out
    _spline_slopes_kernel(np.ascontiguousarray(t[::-1]), np.ascontiguousarray(Y[:, ::-1]), out)
    return out[:, ::-1]


def rows_solution(tt, w1, w0, dw1, dw0, C, Cf, max_slowness):
    """y, dy, fast (R, N) (NaN where not valid), valid (R, N) (a prefix per row) and eta
    (R, N) of the rows (see the module docstring); C, Cf (R, 2): the fitted constants."""
    h6, c1, c2, c3, idx, sign = simpson_weights(tt)
    R, N = w1.shape
    y, dy, fast, eta = (np.empty((R, N)) for _ in range(4))
    stops = _rows_kernel(
        h6,
        c1,
        c2,
        c3,
        idx,
        sign,
        np.ascontiguousarray(w1),
        np.ascontiguousarray(w0),
        np.ascontiguousarray(dw1),
        np.ascontiguousarray(dw0),
        np.ascontiguousarray(C, dtype=float),
        np.ascontiguousarray(Cf, dtype=float),
        float(max_slowness),
        y,
        dy,
        fast,
        eta,
    )
    valid = np.arange(N) < stops[:, None]
    return y, dy, fast, valid, eta
