"""The second-order alpha-perturbation model (thesis Eqs. 4.8-4.11, as implemented in
:mod:`reentry_gms.stability.longitudinal` and returned by ``StabilityModel.coefficients``)
checked against numerical integration of the nonlinear planar equations it is derived from
(Eqs. 4.1-4.6).

Nonlinear planar model (SI, time t [s]; GHAME of ``config/vehicles/ghame.yaml``, GHAME aero deck
with the model's least-squares extrapolation, USSA76 atmosphere, Betts' spherical Earth)::

    V'     = -qbar S CD / m - g sin(gamma)                                      (4.1)
    gamma' = qbar S CL / (m V) - (g / V - V / R) cos(gamma) + F_n(t) / V        (4.2)
    q'     = qbar S c [Cm + Cm_q q c / (2V) + Cm_ctrl(t)] / Iyy
             - (3 g / 2R) nu sin(2 theta)                                        (4.3)
    theta' = q + (V / R) cos(gamma),  R' = h' = V sin(gamma),  theta = gamma + alpha (4.4-4.6)

with qbar = rho V^2 / 2, g = mu / R^2, CL, CD, Cm (on c), Cm_q (per rad of q c / 2V) the built-up
GHAME coefficients at (alpha, Mach), nu = (Ixx - Izz)/Iyy as in the linear model, and alpha
integrated as a state (alpha' = theta' - gamma').

Two time-only inputs hold the unperturbed run on the reference trajectory's schedules; they do not
depend on the state, so they drop out of the perturbation equations at first order:

* ``Cm_ctrl(t)`` (pitch control, "trim by a control surface"): the moment coefficient that makes
  the nominal follow the reference alpha(t) exactly, Cm_ctrl = Iyy (q_n' + (3g/2R) nu sin 2theta) /
  (qbar S c) - Cm - Cm_q q_n c/2V along the nominal, q_n = alpha_ref' + gamma_n' - (V/R) cos gamma.
  The Vinh-Laitone linearisation expands Cm about alpha_0 with no Cm(alpha_0) forcing, i.e. about a
  trimmed nominal; a control coefficient (scaled by the actual qbar) keeps the nominal's total Cm
  at the small value the schedule needs, so a perturbed qbar adds no untrimmed moment.
  ``control="moment"`` instead adds the fixed moment M_ctrl(t) = qbar_n S c Cm_ctrl(t) (then a qbar
  perturbation meets the untrimmed deck Cm); both are reported.
* ``F_n(t)`` (normal force per unit mass, ``hold_flight_path=True``): holds gamma(t) on the
  reference's gamma(t). The reference was flown by another vehicle (Betts' Orbiter aero) with bank
  angles down to -90 deg, out of the plane; a planar GHAME with full lift up would skip out within
  the window. F_n = V gamma_ref' - qbar S CL / m + (g - V^2/R) cos(gamma) along the nominal.
  V is NOT forced: the nominal decelerates with GHAME's own drag, so V'/V of the linear model
  (Eq. 4.1 with GHAME CD) is that of the nominal. ``hold_flight_path=False``: Eqs. 4.1-4.6
  without F_n.

Procedure per window [t0, t0 + duration]:

1. Nominal translational run: V, h, xi (and gamma without the hold) with alpha = alpha_ref(t)
   (cubic spline of the CSV's alpha), from the CSV state at t0 (scipy DOP853, rtol 1e-10); the
   time-only inputs above are tabulated on a 0.02 s grid from it (cubic splines).
2. One DOP853 integration (rtol 1e-10) of the full 6-state system for the nominal and each
   perturbed copy side by side (uncoupled copies, one step sequence: the same equations as
   separate runs, without step-sequence noise in their difference). A perturbed copy starts with
   alpha = alpha_ref(t0) + d and q raised by (rho S V / 2m)(CL(alpha+d) - CL(alpha)), so that
   alpha'(t0) equals the nominal's: the cosine-like initial condition of thesis Sec. 4.3,
   a(xi0) = 1, a'(xi0) = 0 (per unit d).
3. The linear model's omega1, omega0 from ``StabilityModel.coefficients`` on the NOMINAL RUN's
   states (t, xi, h, V, gamma, alpha, Mach, rho on a 0.25 s grid), and a'' + omega1 a' + omega0 a
   = 0 solved with DOP853 (rtol 1e-10) on the same xi grid, same initial conditions.
4. Compare the nonlinear difference (alpha_pert - alpha_nom) / d with a at the same time: max and
   RMS of the difference (relative to the initial perturbation), zero-crossing times (where the
   linear solution's envelope is above ``ENVELOPE_FLOOR``) as a fraction of the local period
   2 pi / Im k, and the linearity of the nonlinear difference (largest vs smallest perturbation).
   Secondary: the same linear equation with coefficients evaluated on the reference CSV itself
   (what the advisory uses) against the same nonlinear difference.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline, make_interp_spline

from reentry_gms.io.trajectory_file import Trajectory
from reentry_gms.stability.longitudinal import EARTH_MU, EARTH_RADIUS
from reentry_gms.stability.model import StabilityModel

RAD_PER_DEG = math.pi / 180.0
CONTROLS = ("coefficient", "moment")
#: (t0 [s], duration [s]) of the windows: entry, near 225 s, mid-entry (three), late
DEFAULT_WINDOWS: tuple[tuple[float, float], ...] = (
    (0.0, 900.0),
    (225.0, 600.0),
    (600.0, 300.0),
    (900.0, 300.0),
    (1200.0, 300.0),
    (1600.0, 300.0),
)
DEFAULT_PERTURBATIONS_DEG = (0.1, 0.01)
#: zero crossings count only where the linear envelope is above this fraction of the initial
#: perturbation: 10x the largest amplitude error measured (2.5 %), so that a crossing time
#: measures the phase of the oscillation, not the slow path-coupled residual it rides on
ENVELOPE_FLOOR = 0.1
RTOL = 1e-10
OUTPUT_STEP = 0.25  # [s] comparison grid
FORCING_STEP = 0.02  # [s] tabulation of the time-only inputs


# ----------------------------------------------------------------------------------------------
# Result objects
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ResponseComparison:
    """A nonlinear response against a linear one on the same time grid (both per unit initial
    perturbation, so errors are relative to it).

    max_abs_error, rms_error [-]: max and RMS of |nonlinear - linear| over the window;
    crossings_nonlinear, crossings_linear [s]: zero-crossing times where the linear envelope is
    above the floor; crossing_error [-]: (t_nonlinear - t_linear) / local period for each linear
    crossing matched to the nearest nonlinear one; max_crossing_error [-] (nan if no crossing);
    same_crossing_count: both responses cross zero equally often there."""

    max_abs_error: float
    rms_error: float
    crossings_nonlinear: np.ndarray
    crossings_linear: np.ndarray
    crossing_error: np.ndarray
    max_crossing_error: float
    same_crossing_count: bool


@dataclass(frozen=True)
class WindowResult:
    """One window. t [s], xi [-] (GHAME l), the comparison grid; perturbations [rad];
    nonlinear (n_pert, N): (alpha_pert - alpha_nom) / d; linear (N,): a of Eq. 4.8 with the
    coefficients of the nominal run; linear_envelope (N,) [-]; omega1, omega0 (N,) [-, per xi];
    k_per_s (N,) complex clock root [1/s]; period (N,) [s] = 2 pi / Im k;
    comparisons: one ResponseComparison per perturbation (nominal-run coefficients);
    reference_comparisons: the same with the coefficients evaluated on the reference CSV;
    linearity [-]: max |nonlinear[0] - nonlinear[-1]| (largest vs smallest d);
    nominal_alpha_error [rad]: max |alpha_nom - alpha_ref| (how well the control holds the
    schedule); nominal_altitude_drift [m], nominal_speed_drift [-]: max |h_nom - h_ref| and
    max |V_nom / V_ref - 1| (the nominal flies GHAME drag, the reference Orbiter drag);
    density_ratio (min, max) of rho_nom / rho_ref; cycles [-]: linear phase advance / 2 pi;
    decay [-]: linear envelope at the end; initial_slope [-]: max |a'(xi0)| per unit d of the
    nonlinear copies relative to |k(xi0)| (0 by construction, measured)."""

    t0: float
    duration: float
    control: str
    hold_flight_path: bool
    t: np.ndarray
    xi: np.ndarray
    perturbations: tuple[float, ...]
    nonlinear: np.ndarray
    linear: np.ndarray
    linear_envelope: np.ndarray
    omega1: np.ndarray
    omega0: np.ndarray
    k_per_s: np.ndarray
    period: np.ndarray
    comparisons: tuple[ResponseComparison, ...]
    reference_comparisons: tuple[ResponseComparison, ...]
    linearity: float
    nominal_alpha_error: float
    nominal_altitude_drift: float
    nominal_speed_drift: float
    density_ratio: tuple[float, float]
    cycles: float
    decay: float
    initial_slope: float

    def summary(self) -> dict[str, float | int | str | bool]:
        """Plain numbers (smallest perturbation, nominal-run coefficients unless named)."""
        c = self.comparisons[-1]
        r = self.reference_comparisons[-1]
        return {
            "t0_s": self.t0,
            "duration_s": self.duration,
            "control": self.control,
            "hold_flight_path": self.hold_flight_path,
            "cycles": self.cycles,
            "decay": self.decay,
            "max_abs_error": c.max_abs_error,
            "rms_error": c.rms_error,
            "max_abs_error_large_d": self.comparisons[0].max_abs_error,
            "n_crossings": int(c.crossings_linear.size),
            "same_crossing_count": c.same_crossing_count,
            "max_crossing_error": c.max_crossing_error,
            "linearity": self.linearity,
            "reference_max_abs_error": r.max_abs_error,
            "reference_max_crossing_error": r.max_crossing_error,
            "nominal_alpha_error_deg": math.degrees(self.nominal_alpha_error),
            "altitude_drift_m": self.nominal_altitude_drift,
            "speed_drift": self.nominal_speed_drift,
            "density_ratio_min": self.density_ratio[0],
            "density_ratio_max": self.density_ratio[1],
        }


@dataclass(frozen=True)
class LinearisationCheck:
    """All windows of one configuration (perturbations in rad)."""

    windows: tuple[WindowResult, ...]
    perturbations: tuple[float, ...]
    control: str
    hold_flight_path: bool

    def table(self) -> list[dict[str, float | int | str | bool]]:
        return [w.summary() for w in self.windows]


@dataclass(frozen=True)
class NominalHold:
    """The nominal of one window: time-only inputs (cubic splines on ``t``) and the state at t0.

    t [s] tabulation grid; forcing(t) -> (F_n [m/s^2], Cm_ctrl [-], M_ctrl [N m]);
    speed [m/s], altitude [m], flight_path_angle [rad], alpha [rad], pitch_rate [rad/s],
    xi [-] on ``t`` (the intended nominal)."""

    t: np.ndarray
    speed: np.ndarray
    altitude: np.ndarray
    flight_path_angle: np.ndarray
    alpha: np.ndarray
    pitch_rate: np.ndarray
    xi: np.ndarray
    _forcing: CubicSpline

    def forcing(self, t: float) -> np.ndarray:
        return self._forcing(t)


# ----------------------------------------------------------------------------------------------
# Nonlinear planar model (Eqs. 4.1-4.6)
# ----------------------------------------------------------------------------------------------
class PlanarEntryModel:
    """GHAME planar equations of motion about a reference trajectory (see module docstring)."""

    def __init__(self, model: StabilityModel, reference: Trajectory):
        self.model = model
        v = model.vehicle
        self.S, self.m, self.c, self.l = v.reference_area, v.mass, v.chord, v.length
        self.iyy, self.nu = v.iyy, v.nu
        self.reference = reference
        t = np.asarray(reference.t, dtype=float)
        # quintic interpolating splines: the CSV's alpha is piecewise linear in t (collocation
        # controls); a C4 schedule keeps alpha_ref'' (in Cm_ctrl) smooth for the integrator
        self.alpha_ref = make_interp_spline(t, reference.alpha, k=5)
        self.gamma_ref = make_interp_spline(t, reference.flight_path_angle, k=5)
        self._atm = model.atmosphere
        self._h_grid = np.arange(-1_000.0, 200_001.0, 50.0)
        self._a_grid = self._atm(self._h_grid).speed_of_sound
        # the reference's xi rescaled to the vehicle's l (contract: the model uses its own l)
        self._xi_ref = np.asarray(reference.xi) * reference.reference_length / self.l

    # -- pieces ---------------------------------------------------------------------------------
    def mach(self, speed, altitude):
        return speed / np.interp(altitude, self._h_grid, self._a_grid)

    def density(self, altitude):
        return self._atm.density(altitude)

    def _aero(self, alpha: np.ndarray, mach: np.ndarray):
        """(CL, CD, Cm on c, Cm_q) arrays; Python-float fast path for the few copies of the RHS."""
        if alpha.size > 8:
            a = self.model.aero.coefficients(alpha, mach)
            return a.cl, a.cd, a.cm, a.cm_q
        out = np.empty((4, alpha.size))
        for i in range(alpha.size):
            a = self.model.aero.coefficients(float(alpha[i]), float(mach[i]))
            out[:, i] = (a.cl, a.cd, a.cm, a.cm_q)
        return out

    def _translational(self, V, gam, h, alpha, fn):
        """(V', gamma', h', qbar, g, R, CL, CD, Cm, Cm_q) of Eqs. 4.1, 4.2, 4.5."""
        R = EARTH_RADIUS + h
        g = EARTH_MU / R**2
        rho = self.density(h)
        cl, cd, cm, cmq = self._aero(np.atleast_1d(alpha), np.atleast_1d(self.mach(V, h)))
        qbar = 0.5 * rho * V**2
        V_t = -qbar * self.S * cd / self.m - g * np.sin(gam)
        gam_t = qbar * self.S * cl / (self.m * V) - (g / V - V / R) * np.cos(gam) + fn / V
        return V_t, gam_t, V * np.sin(gam), qbar, g, R, cl, cd, cm, cmq

    # -- step 1: the nominal and its time-only inputs -----------------------------------------
    def nominal_hold(self, t0: float, t1: float, hold_flight_path: bool = True) -> NominalHold:
        ref = self.reference.at(t0)
        V0, h0 = float(ref["speed"]), float(ref["altitude"])
        g0_ = float(self.gamma_ref(t0))
        xi0 = float(np.interp(t0, self.reference.t, self._xi_ref))

        if hold_flight_path:

            def rhs(t, y):
                V, h = y[0], y[1]
                gam = float(self.gamma_ref(t))
                V_t, _, h_t, *_ = self._translational(
                    np.array([V]), gam, np.array([h]), float(self.alpha_ref(t)), 0.0
                )
                return [V_t[0], h_t[0], V / self.l]

            y0 = [V0, h0, xi0]
        else:

            def rhs(t, y):
                V, gam, h = y[0], y[1], y[2]
                V_t, gam_t, h_t, *_ = self._translational(
                    np.array([V]), np.array([gam]), np.array([h]), float(self.alpha_ref(t)), 0.0
                )
                return [V_t[0], gam_t[0], h_t[0], V / self.l]

            y0 = [V0, g0_, h0, xi0]
        sol = solve_ivp(rhs, (t0, t1), y0, method="DOP853", rtol=RTOL, atol=1e-9, dense_output=True)
        if not sol.success:
            raise RuntimeError(f"nominal run failed at t0={t0}: {sol.message}")
        tg = np.linspace(t0, t1, int(round((t1 - t0) / FORCING_STEP)) + 1)
        ys = sol.sol(tg)
        al = self.alpha_ref(tg)
        if hold_flight_path:
            V, h, xi = ys
            gam = self.gamma_ref(tg)
            gam_t_ref = self.gamma_ref(tg, 1)
        else:
            V, gam, h, xi = ys
        V_t, gam_t0, h_t, qbar, g, R, cl, cd, cm, cmq = self._translational(V, gam, h, al, 0.0)
        if hold_flight_path:
            fn = V * gam_t_ref - V * gam_t0  # normal force per mass that gives gamma_ref'
            gam_t = gam_t_ref
        else:
            fn = np.zeros_like(V)
            gam_t = gam_t0
        big_gamma = gam_t - V / R * np.cos(gam)
        q_n = self.alpha_ref(tg, 1) + big_gamma
        q_n_t = self.alpha_ref(tg, 2) + CubicSpline(tg, big_gamma)(tg, 1)
        gg = 1.5 * g / R * self.nu * np.sin(2.0 * (gam + al))
        cm_needed = self.iyy * (q_n_t + gg) / (qbar * self.S * self.c)
        cm_ctrl = cm_needed - cm - cmq * q_n * self.c / (2.0 * V)
        m_ctrl = qbar * self.S * self.c * cm_ctrl
        forcing = CubicSpline(tg, np.stack([fn, cm_ctrl, m_ctrl], axis=1))
        return NominalHold(tg, V, h, gam, al, q_n, xi, forcing)

    # -- step 2: nominal + perturbed copies -------------------------------------------------
    def _rhs(
        self, t: float, y: np.ndarray, hold: NominalHold, control: str, freeze: bool = False
    ) -> np.ndarray:
        n = y.size // 6
        V, gam, h, q, al, _ = y.reshape(6, n)
        if freeze:  # diagnostic: every copy flies the nominal copy's V, gamma, h
            V, gam, h = np.full(n, V[0]), np.full(n, gam[0]), np.full(n, h[0])
        fn, cm_ctrl, m_ctrl = hold.forcing(t)
        V_t, gam_t, h_t, qbar, g, R, cl, cd, cm, cmq = self._translational(V, gam, h, al, fn)
        cm_tot = cm + cmq * q * self.c / (2.0 * V)
        if control == "coefficient":
            moment = qbar * self.S * self.c * (cm_tot + cm_ctrl)
        else:
            moment = qbar * self.S * self.c * cm_tot + m_ctrl
        q_t = moment / self.iyy - 1.5 * g / R * self.nu * np.sin(2.0 * (gam + al))
        al_t = q + V / R * np.cos(gam) - gam_t
        if freeze:
            V_t, gam_t, h_t = np.full(n, V_t[0]), np.full(n, gam_t[0]), np.full(n, h_t[0])
        return np.concatenate([V_t, gam_t, h_t, q_t, al_t, V / self.l])

    def simulate(
        self,
        t0: float,
        duration: float,
        perturbations: Sequence[float],
        control: str = "coefficient",
        hold_flight_path: bool = True,
        freeze_translation: bool = False,
    ):
        """(t grid, states (6, 1 + n_pert, N), NominalHold): nominal copy first, then one copy
        per alpha perturbation [rad]. freeze_translation (diagnostic): the perturbed copies fly
        the nominal's V, gamma, h (their own alpha, q and lift), i.e. the short-period
        assumption of the second-order model without the slow path coupling."""
        if control not in CONTROLS:
            raise ValueError(f"control must be one of {CONTROLS}")
        t1 = t0 + duration
        hold = self.nominal_hold(t0, t1, hold_flight_path)
        V0, h0, g0_, a0 = hold.speed[0], hold.altitude[0], hold.flight_path_angle[0], hold.alpha[0]
        q0 = hold.pitch_rate[0]
        rho0 = float(self.density(h0))
        mach0 = float(self.mach(V0, h0))
        cl0 = self._aero(np.array([a0]), np.array([mach0]))[0][0]
        copies = [(a0, q0)]
        for d in perturbations:
            cld = self._aero(np.array([a0 + d]), np.array([mach0]))[0][0]
            copies.append((a0 + d, q0 + rho0 * self.S * V0 / (2.0 * self.m) * (cld - cl0)))
        n = len(copies)
        y0 = np.concatenate(
            [
                np.full(n, V0),
                np.full(n, g0_),
                np.full(n, h0),
                [c[1] for c in copies],
                [c[0] for c in copies],
                np.full(n, hold.xi[0]),
            ]
        )
        atol = np.repeat([1e-8, 1e-13, 1e-7, 1e-15, 1e-13, 1e-7], n)
        t_out = np.linspace(t0, t1, int(round(duration / OUTPUT_STEP)) + 1)
        sol = solve_ivp(
            self._rhs,
            (t0, t1),
            y0,
            method="DOP853",
            rtol=RTOL,
            atol=atol,
            t_eval=t_out,
            args=(hold, control, freeze_translation),
        )
        if not sol.success:
            raise RuntimeError(f"perturbed runs failed at t0={t0}: {sol.message}")
        return sol.t, sol.y.reshape(6, n, -1), hold


# ----------------------------------------------------------------------------------------------
# Linear model and metrics
# ----------------------------------------------------------------------------------------------
def linear_response(
    xi: np.ndarray,
    omega1: np.ndarray,
    omega0: np.ndarray,
    a0: float = 1.0,
    da0: float = 0.0,
    rtol: float = RTOL,
) -> tuple[np.ndarray, np.ndarray]:
    """Solve a'' + omega1(xi) a' + omega0(xi) a = 0 (Eq. 4.8; d/dxi) with DOP853 on the grid xi
    (coefficients as cubic splines through the grid values). Returns (a, a') on xi."""
    w1 = CubicSpline(xi, omega1)
    w0 = CubicSpline(xi, omega0)

    def f(s, y):
        return [y[1], -w1(s) * y[1] - w0(s) * y[0]]

    scale = max(float(np.sqrt(np.max(np.abs(omega0)))), 1e-12)
    sol = solve_ivp(
        f,
        (xi[0], xi[-1]),
        [a0, da0],
        method="DOP853",
        rtol=rtol,
        atol=[1e-13, 1e-13 * scale],
        t_eval=xi,
    )
    if not sol.success:
        raise RuntimeError(f"linear solve failed: {sol.message}")
    return sol.y[0], sol.y[1]


def linear_envelope(a: np.ndarray, da: np.ndarray, k: np.ndarray) -> np.ndarray:
    """Local amplitude sqrt(a^2 + ((a' - Re k a) / Im k)^2) of a damped oscillation with clock
    root k (per xi); exact for constant coefficients."""
    return np.sqrt(a**2 + ((da - k.real * a) / k.imag) ** 2)


def zero_crossings(t: np.ndarray, y: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    """Times [s] where y changes sign between grid points (linear interpolation), optionally only
    in intervals whose both ends have mask True."""
    s = np.signbit(y)
    idx = np.flatnonzero(s[1:] != s[:-1])
    if mask is not None:
        idx = idx[mask[idx] & mask[idx + 1]]
    y0, y1 = y[idx], y[idx + 1]
    return t[idx] + (t[idx + 1] - t[idx]) * y0 / (y0 - y1)


def compare_responses(
    t: np.ndarray,
    nonlinear: np.ndarray,
    linear: np.ndarray,
    period: np.ndarray,
    envelope: np.ndarray,
    floor: float = ENVELOPE_FLOOR,
) -> ResponseComparison:
    """Amplitude and zero-crossing agreement of two responses per unit initial perturbation."""
    err = nonlinear - linear
    mask = envelope >= floor
    zl = zero_crossings(t, linear, mask)
    zn = zero_crossings(t, nonlinear, mask)
    if zl.size and zn.size:
        j = np.abs(zn[None, :] - zl[:, None]).argmin(axis=1)
        ce = (zn[j] - zl) / np.interp(zl, t, period)
    else:
        ce = np.zeros(0)
    return ResponseComparison(
        max_abs_error=float(np.max(np.abs(err))),
        rms_error=float(np.sqrt(np.mean(err**2))),
        crossings_nonlinear=zn,
        crossings_linear=zl,
        crossing_error=ce,
        max_crossing_error=float(np.max(np.abs(ce))) if ce.size else math.nan,
        same_crossing_count=bool(zl.size == zn.size),
    )


# ----------------------------------------------------------------------------------------------
# Driver
# ----------------------------------------------------------------------------------------------
def _trajectory_from_states(t, xi, V, gam, h, al, mach, rho, length: float) -> Trajectory:
    data = {
        "t": t,
        "xi": xi,
        "altitude": h,
        "speed": V,
        "flight_path_angle": gam,
        "alpha": al,
        "mach": mach,
        "density": rho,
    }
    return Trajectory(data, length, source="planar nominal run")


def check_window(
    planar: PlanarEntryModel,
    t0: float,
    duration: float,
    perturbations: Sequence[float] = tuple(d * RAD_PER_DEG for d in DEFAULT_PERTURBATIONS_DEG),
    control: str = "coefficient",
    hold_flight_path: bool = True,
    omega0_scale: float = 1.0,
    freeze_translation: bool = False,
    omega0_offset=None,
) -> WindowResult:
    """One window (see the module docstring). perturbations [rad]; omega0_scale multiplies the
    implemented omega0 before the linear solve (1.0 for the check; != 1 only to show that the
    comparison detects a wrong coefficient); omega0_offset(so, nominal) -> array added to omega0
    (diagnostics of single terms; None for the check); freeze_translation: see simulate()."""
    t, y, hold = planar.simulate(
        t0, duration, perturbations, control, hold_flight_path, freeze_translation
    )
    V, gam, h, q, al, xi = y
    d = np.asarray(perturbations, dtype=float)
    nonlinear = (al[1:] - al[0]) / d[:, None]
    # the linear model on the nominal run's own states
    Vn, hn = V[0], h[0]
    nom = _trajectory_from_states(
        t, xi[0], Vn, gam[0], hn, al[0], planar.mach(Vn, hn), planar.density(hn), planar.l
    )
    so = planar.model.coefficients(nom).second_order
    w1, w0 = so.omega1, so.omega0 * omega0_scale
    if omega0_offset is not None:
        w0 = w0 + omega0_offset(so, nom)
    k = (-w1 + np.sqrt((w1**2 - 4.0 * w0).astype(complex))) / 2.0
    k = np.where(k.imag < 0, np.conj(k), k)
    # initial a'(xi0) per unit d of each copy: 0 by construction; measured from the RHS
    al_t = planar._rhs(t0, y[:, :, 0].ravel(), hold, control).reshape(6, -1)[4]
    slope0 = (al_t[1:] - al_t[0]) / d * planar.l / Vn[0]
    a, da = linear_response(xi[0], w1, w0, 1.0, 0.0)
    env = linear_envelope(a, da, k)
    k_per_s = k * Vn / planar.l
    period = 2.0 * math.pi / k_per_s.imag
    comps = tuple(compare_responses(t, nonlinear[i], a, period, env) for i in range(d.size))
    # secondary: coefficients on the reference CSV (the advisory's numbers), mapped to time
    ref = planar.reference.window(t0 - 2.0, t0 + duration + 2.0)
    so_ref = planar.model.coefficients(ref).second_order
    xi_ref = np.asarray(ref.xi) * ref.reference_length / planar.l
    xi_r = np.interp(t, ref.t, xi_ref)
    a_r, _ = linear_response(
        xi_r, np.interp(t, ref.t, so_ref.omega1), np.interp(t, ref.t, so_ref.omega0 * omega0_scale)
    )
    comps_ref = tuple(compare_responses(t, nonlinear[i], a_r, period, env) for i in range(d.size))
    href = np.interp(t, planar.reference.t, planar.reference.altitude)
    vref = np.interp(t, planar.reference.t, planar.reference.speed)
    rho_ratio = planar.density(hn) / planar.density(href)
    phase = np.concatenate(
        [[0.0], np.cumsum(np.diff(t) * 0.5 * (k_per_s.imag[1:] + k_per_s.imag[:-1]))]
    )
    return WindowResult(
        t0=float(t0),
        duration=float(duration),
        control=control,
        hold_flight_path=hold_flight_path,
        t=t,
        xi=xi[0],
        perturbations=tuple(float(x) for x in d),
        nonlinear=nonlinear,
        linear=a,
        linear_envelope=env,
        omega1=w1,
        omega0=w0,
        k_per_s=k_per_s,
        period=period,
        comparisons=comps,
        reference_comparisons=comps_ref,
        linearity=float(np.max(np.abs(nonlinear[0] - nonlinear[-1]))),
        nominal_alpha_error=float(np.max(np.abs(al[0] - planar.alpha_ref(t)))),
        nominal_altitude_drift=float(np.max(np.abs(hn - href))),
        nominal_speed_drift=float(np.max(np.abs(Vn / vref - 1.0))),
        density_ratio=(float(rho_ratio.min()), float(rho_ratio.max())),
        cycles=float(phase[-1] / (2.0 * math.pi)),
        decay=float(env[-1]),
        initial_slope=float(np.max(np.abs(slope0)) / abs(k[0])),
    )


def run_check(
    windows: Sequence[tuple[float, float]] = DEFAULT_WINDOWS,
    perturbations_deg: Sequence[float] = DEFAULT_PERTURBATIONS_DEG,
    control: str = "coefficient",
    hold_flight_path: bool = True,
    freeze_translation: bool = False,
    model: StabilityModel | None = None,
    reference: Trajectory | None = None,
) -> LinearisationCheck:
    """All windows for one configuration (default model and reference trajectory)."""
    from reentry_gms.io.trajectory_file import load_trajectory
    from reentry_gms.paths import default_trajectory

    model = model or StabilityModel.default()
    reference = reference or load_trajectory(default_trajectory())
    planar = PlanarEntryModel(model, reference)
    d = tuple(x * RAD_PER_DEG for x in perturbations_deg)
    results = tuple(
        check_window(planar, t0, T, d, control, hold_flight_path, 1.0, freeze_translation)
        for t0, T in windows
    )
    return LinearisationCheck(results, d, control, hold_flight_path)


def drag_in_bracket_and_v_prime(so, nominal: Trajectory) -> np.ndarray:
    """+delta^2 CL_a CD: removes from omega0 the bracket's delta^2 CL_a CD0, which the implemented
    omega0 also contains inside delta (V'/V) CL_a (V'/V = -delta CD - g l sin(gamma) / V^2)."""
    return so.delta**2 * so.cl_alpha * so.cd


def drag_perturbation_terms(so, nominal: Trajectory) -> np.ndarray:
    """+delta^2 CL0 CD_a + delta (g l / V^2) CD_a cos(gamma): the omega0 terms that come from the
    drag perturbation of V (absent when the translation is frozen)."""
    from reentry_gms.stability.longitudinal import gravity

    glv2 = gravity(nominal.altitude) * nominal.reference_length / nominal.speed**2
    return so.delta**2 * so.cl * so.cd_alpha + so.delta * glv2 * so.cd_alpha * np.cos(
        nominal.flight_path_angle
    )


def _row(w: WindowResult) -> str:
    s = w.summary()
    return (
        f"| {s['t0_s']:.0f}-{s['t0_s'] + s['duration_s']:.0f} | {s['cycles']:.2f} | "
        f"{s['decay']:.3g} | {s['max_abs_error']:.2e} | {s['rms_error']:.2e} | "
        f"{s['max_abs_error_large_d']:.2e} | {s['n_crossings']}"
        f"{'' if s['same_crossing_count'] else ' (count differs)'} | "
        f"{s['max_crossing_error']:.3f} | {s['linearity']:.1e} | "
        f"{s['reference_max_abs_error']:.2e} | {s['nominal_alpha_error_deg']:.1e} | "
        f"{s['altitude_drift_m']:.0f} | {100 * s['speed_drift']:.1f} | "
        f"{s['density_ratio_min']:.2f}-{s['density_ratio_max']:.2f} |"
    )


HEADER = (
    "| window [s] | cycles | envelope at end | max err | RMS err | max err (0.1 deg) | crossings |"
    " max crossing err / period | linearity | max err, CSV coeffs | nominal alpha err [deg] |"
    " h drift [m] | V drift [%] | rho_nom/rho_ref |\n|" + "---|" * 14
)


def main(argv: Sequence[str] | None = None) -> int:
    """Print the comparison tables of docs/stability.md (about 5-10 min on the shared machine)."""
    import argparse

    p = argparse.ArgumentParser(prog="python -m reentry_gms.validation.linearisation_check")
    p.add_argument(
        "--config",
        action="append",
        default=None,
        help="coefficient|moment|nohold|frozen|terms (repeatable; default: all)",
    )
    args = p.parse_args(argv)
    configs = args.config or ["coefficient", "frozen", "moment", "nohold", "terms"]
    model = StabilityModel.default()
    from reentry_gms.io.trajectory_file import load_trajectory
    from reentry_gms.paths import default_trajectory

    ref = load_trajectory(default_trajectory())
    planar = PlanarEntryModel(model, ref)
    d = tuple(x * RAD_PER_DEG for x in DEFAULT_PERTURBATIONS_DEG)
    settings = {
        "coefficient": ("coefficient", True, False),
        "frozen": ("coefficient", True, True),
        "moment": ("moment", True, False),
        "nohold": ("coefficient", False, False),
    }
    for name in configs:
        if name == "terms":
            print("\n### omega0 terms, frozen translation (d = 0.01 deg)")
            print("| window [s] | implemented | - d^2 CLa CD | - d^2 CLa CD - drag-pert. terms |")
            print("|---|---|---|---|")
            for t0, T in ((1200.0, 100.0), (1600.0, 100.0), (1800.0, 100.0)):
                errs = []
                for off in (
                    None,
                    drag_in_bracket_and_v_prime,
                    lambda so, n: (
                        drag_in_bracket_and_v_prime(so, n) + drag_perturbation_terms(so, n)
                    ),
                ):
                    w = check_window(planar, t0, T, d[-1:], "coefficient", True, 1.0, True, off)
                    errs.append(w.comparisons[-1].max_abs_error)
                print(f"| {t0:.0f}-{t0 + T:.0f} | " + " | ".join(f"{e:.2e}" for e in errs) + " |")
            continue
        control, hold, freeze = settings[name]
        print(f"\n### {name}: control={control}, hold_flight_path={hold}, freeze={freeze}")
        print(HEADER)
        for t0, T in DEFAULT_WINDOWS:
            try:
                w = check_window(planar, t0, T, d, control, hold, 1.0, freeze)
            except (RuntimeError, ValueError) as exc:
                print(f"| {t0:.0f}-{t0 + T:.0f} | failed: {exc} |")
                continue
            print(_row(w), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
