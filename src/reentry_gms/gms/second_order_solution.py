"""The second-order GMS solution (Eqs. 3.1-3.5, 4.8, 4.12): the specialised n = 2 path and
the general-path reference it is tested against."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reentry_gms.gms.grid import _check_scalar, check_grid, check_samples
from reentry_gms.gms.modal_solution import (
    DEFAULT_MAX_SLOWNESS,
    _assemble,
    _modal_core,
    _select_modes,
    _valid_prefix,
)
from reentry_gms.gms.numerics import (
    _unwrap,
    fast_cumulative_integral,
    fast_spline_derivative_rows,
    spline_derivative,
)
from reentry_gms.gms.results import ModalGMS, ModeSolution, SecondOrderGMS
from reentry_gms.gms.roots import (
    _quadratic_roots,
    find_turning_points,
    poly_derivative_coefficients,
)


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
    k_ = _oscillatory_kernel(tt, w1, w0, dw1, dw0, disc, ic)
    half, kr, eta, slow, slow_phase_raw = k_.half, k_.kr, k_.eta, k_.slow, k_.slow_phase_raw
    u_r, u_i, uf_r, uf_i, M, C, Cf = k_.u_r, k_.u_i, k_.uf_r, k_.uf_i, k_.M, k_.C, k_.Cf
    y, dy, fast, dfast = k_.y, k_.dy, k_.fast, k_.dfast
    K = np.empty((N, 2), dtype=complex)
    K[:, 0].real = kr
    K[:, 0].imag = half
    K[:, 1].real = -0.5 * w1 - 0.0
    K[:, 1].imag = 0.0 - half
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


@dataclass
class _Oscillatory:
    """The oscillatory n = 2 solution's arrays (leading axes: rows of coefficient sets)."""

    half: np.ndarray
    kr: np.ndarray
    eta: np.ndarray
    slow: np.ndarray
    slow_phase_raw: np.ndarray
    u_r: np.ndarray
    u_i: np.ndarray
    uf_r: np.ndarray
    uf_i: np.ndarray
    M: np.ndarray
    C: np.ndarray
    Cf: np.ndarray
    y: np.ndarray
    dy: np.ndarray
    fast: np.ndarray
    dfast: np.ndarray


def _oscillatory_g(w1, dw1, dw0, disc):
    """sqrt(-disc), k_i, k_r, k' (Re, Im) and k + A'/A (Re, Im) of the upper root of a complex
    pair (see :func:`_second_order_oscillatory`), elementwise."""
    sq = np.sqrt(-disc)
    half = 0.5 * sq
    kr = -0.5 * w1 + 0.0
    pss = _PSS_QUADRATIC
    Dr = dw1 * kr + dw0
    Di = dw1 * half
    kdot_r = -Di / sq
    kdot_i = Dr / sq
    g_r = kr - 0.5 * pss * kdot_i / sq  # k + A'/A
    g_i = half + 0.5 * pss * kdot_r / sq
    return sq, half, kr, kdot_r, kdot_i, g_r, g_i


def _oscillatory_kernel(tt, w1, w0, dw1, dw0, disc, ic) -> _Oscillatory:
    """The formulas of :func:`_second_order_oscillatory` on (N,) coefficients (elementwise
    along the grid; one Simpson pass; the 2x2 fit in closed form)."""
    sq, half, kr, kdot_r, kdot_i, g_r, g_i = _oscillatory_g(w1, dw1, dw0, disc)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        eta = np.hypot(kdot_r, kdot_i) / sq**2
    eta = np.where(np.isfinite(eta), eta, np.inf)
    rows = (kr, half, -dw1 / sq)
    ints = fast_cumulative_integral(tt, np.concatenate([np.atleast_2d(r) for r in rows]))
    i_kr, i_ki, i_ph = (x.reshape(kr.shape) for x in np.split(ints, 3))
    slow_phase_raw = 0.5 * i_ph
    log_amp = -0.5 * (np.log(sq) - np.log(sq[..., :1]))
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
    c0, c1, cf0, cf1 = C[0], C[1], Cf[0], Cf[1]
    with np.errstate(invalid="ignore", over="ignore"):
        y = u_r * c0 + u_i * c1
        dy = (g_r * u_r - g_i * u_i) * c0 + (g_r * u_i + g_i * u_r) * c1
        fast = uf_r * cf0 + uf_i * cf1
        dfast = (kr * uf_r - half * uf_i) * cf0 + (kr * uf_i + half * uf_r) * cf1
    return _Oscillatory(
        half, kr, eta, slow, slow_phase_raw, u_r, u_i, uf_r, uf_i, M, C, Cf, y, dy, fast, dfast
    )


@dataclass(frozen=True)
class SecondOrderRows:
    """:func:`second_order_rows`: per row (coefficient set) on the common grid t: y, dy, fast
    (R, N) (NaN where not valid), valid (R, N) (a prefix per row: eta <= max_slowness and finite),
    slowness eta (R, N), the fitted constants coefficients (R, 2), and general_rows: the rows
    with real clock roots somewhere (at t0 or after a turning point)."""

    t: np.ndarray
    y: np.ndarray
    dy: np.ndarray
    fast: np.ndarray
    valid: np.ndarray
    slowness: np.ndarray
    coefficients: np.ndarray
    general_rows: np.ndarray


def second_order_rows(
    t,
    omega1,
    omega0,
    y0: float,
    dy0: float,
    *,
    max_slowness: float = DEFAULT_MAX_SLOWNESS,
) -> SecondOrderRows:
    """:func:`second_order` for many coefficient sets at once: omega1, omega0 (R, N) on the grid
    t (N,), the same initial conditions y0, dy0 for every row. One compiled loop over the rows
    (:mod:`reentry_gms.gms.rows_kernel`, numba): the general path's formulas per sample
    (reducing to the oscillatory path's real ones where the roots are a complex pair), two real
    modes for a row whose roots are real at t0 (a draw that starts statically unstable), the
    valid prefix cut at the first turning point; each row equals ``second_order`` of that row
    to round-off (tests/core/test_gms_rows.py). Coefficient derivatives: the cubic-spline
    derivatives per row. general_rows: the rows with real clock roots somewhere."""
    tt = check_grid(t)
    N = tt.size
    w1 = np.asarray(omega1, dtype=float)
    w0 = np.asarray(omega0, dtype=float)
    if w1.ndim != 2 or w1.shape[1] != N or w0.shape != w1.shape:
        raise ValueError(f"omega1, omega0: expected (R, {N}) arrays, got {w1.shape}, {w0.shape}")
    if not (np.isfinite(w1).all() and np.isfinite(w0).all()):
        raise ValueError("omega1, omega0: must be finite")
    ic = (_check_scalar(y0, "y0"), _check_scalar(dy0, "dy0"))
    general = (w1 * w1 - 4.0 * w0 >= 0).any(axis=1)  # real clock roots somewhere
    from reentry_gms.gms.rows_kernel import rows_solution, spline_slopes_rows  # numba

    R = w1.shape[0]
    d = spline_slopes_rows(tt, np.concatenate([w1, w0]))
    dw1, dw0 = d[:R], d[R:]
    C, Cf = _start_constants(w1[:, 0], w0[:, 0], dw1[:, 0], dw0[:, 0], general, ic)
    y, dy, fast, valid, eta = rows_solution(tt, w1, w0, dw1, dw0, C, Cf, float(max_slowness))
    return SecondOrderRows(
        t=tt,
        y=y,
        dy=dy,
        fast=fast,
        valid=valid,
        slowness=eta,
        coefficients=C,
        general_rows=np.flatnonzero(general),
    )


def _start_constants(w1, w0, dw1, dw0, general, ic):
    """The constants C (of y, dy) and Cf (of the fast-only solution), (R, 2), fitted to the
    initial conditions ic from the rows' first samples (R,) as ``second_order`` fits them: in
    closed form where the roots are a complex pair on the whole row (its oscillatory path), by
    ``np.linalg.solve`` of the general path's 2x2 system elsewhere (two real modes when the
    roots are real at t0, one oscillatory mode when they are a complex pair there)."""
    R = w1.size
    y0, dy0 = ic
    C, Cf = np.empty((R, 2)), np.empty((R, 2))
    osc = ~general
    if osc.any():
        disc = w1[osc] * w1[osc] - 4.0 * w0[osc]
        _, half, kr, _, _, g_r, g_i = _oscillatory_g(w1[osc], dw1[osc], dw0[osc], disc)
        C[osc, 0] = Cf[osc, 0] = y0  # [[1, 0], [a, b]] C = ics; b = Im(k + A'/A) or k_i > 0
        C[osc, 1] = (dy0 - g_r * y0) / g_i
        Cf[osc, 1] = (dy0 - kr * y0) / half
    if general.any():
        K = _quadratic_roots(w1[general], w0[general])
        w1_, dw1_, dw0_ = w1[general, None], dw1[general, None], dw0[general, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            kdot = -(dw1_ * K + dw0_) / (2.0 * K + w1_)
            g = K - 0.5 * (_PSS_QUADRATIC + 0j) * kdot / (2.0 * K + w1_)
        real = K[:, 0].imag == 0
        ics = np.broadcast_to(np.asarray(ic, dtype=float), (K.shape[0], 2))[..., None]
        for out, gg in ((C, g), (Cf, K)):
            M = np.empty((K.shape[0], 2, 2))
            M[:, 0] = np.where(real[:, None], 1.0, [1.0, 0.0])
            M[:, 1, 0] = gg[:, 0].real
            M[:, 1, 1] = np.where(real, gg[:, 1].real, gg[:, 0].imag)
            out[general] = np.linalg.solve(M, ics)[..., 0]
    return C, Cf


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
