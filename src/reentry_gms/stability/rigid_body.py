"""GHAME as a nonlinear six-degree-of-freedom rigid body, and its linear model: the exact Jacobian
of those equations about the reference state as flown (``model: sixdof``).

Public API (stable)::

    from reentry_gms.stability.rigid_body import RigidBody, STATE_NAMES, STATE_UNITS
    rb = RigidBody.default()              # GHAME (config/vehicles/ghame.yaml), extended deck
    lin = rb.linearise(sample)            # one trajectory row: column names, SI, incl. "bank"
    lin.reference.x0                      # (9,) trimmed reference state, STATE_NAMES order
    lin.reference.controls                # (delta_e, delta_a, delta_r) [rad]
    lin.reference.trim                    # "trimmed" | "untrimmable" | "impossible"; .trim_reason
    lin.a                                 # (9, 9) A = df/dx at x0 [1/s, SI per STATE_UNITS]
    lin.eigenvalues                       # (9,) complex [1/s]
    lin.modes                             # name -> ModeResult (modes.py fields): short_period,
                                          #   phugoid, height, roll, spiral, dutch_roll
    lin.participation                     # (9 states, 9 eigenvalues) participation factors
    batch = rb.linearise_arrays(cols)     # the same for arrays of samples (a: (N, 9, 9), ...)
    rb.rhs(t, x, lin.reference)           # the nonlinear dx/dt, for scipy.integrate.solve_ivp

State x = [V, gamma, h, alpha, beta, mu, p, q, r]: speed [m/s], flight-path angle [rad], altitude
[m], angle of attack, sideslip, bank angle about the velocity vector [rad], body rates [rad/s].
Heading, latitude and longitude are left out: over a non-rotating spherical Earth nothing in
these nine equations depends on them (the rotation of the local vertical frame about itself moves
heading and body yaw together; the transport rate about the horizontal is V cos(gamma)/r).

**Earth**: spherical (Betts' radius, the trajectory's), gravity mu/r^2, NOT rotating (Coriolis and
centrifugal terms of the Earth's rotation are left out, as in Betts' entry problem the trajectory
was generated with: shared/reference/shuttle-entry-problem.md).

**Frames** (all right-handed): G = local ground-track frame (x along the horizontal velocity, z
down), V = path frame (G turned by gamma about y), W = wind frame (V turned by the bank mu about
the velocity: mu > 0 right wing down), B = body frame (x forward, y right, z down; W turned by
-beta about z, then alpha about y). The trajectory's bank column is mu; the eigenvalues do not
depend on its sign (the vehicle is mirror-symmetric).

**Axes of the deck** (shared/reference/handling-qualities-and-ghame-facts.md sec. 10, from
Zipfel's GHAME6, whose tables ours are): CL, CD (and CY) are stability-axis coefficients, turned
into body axes with alpha only (CX = -CD cos(alpha) + CL sin(alpha), CZ = -CD sin(alpha) -
CL cos(alpha)); the moment coefficients Cl, Cm, Cn and the rate derivatives (p, q, r in p b/2V,
q c/2V, r b/2V) are BODY-axis: GHAME6 applies its moment build-up as body moments without a
rotation, and the facts note gives a rotation for the forces only. Decided from that note;
everything here uses body axes for moments and rates, and the equations are written so that
no axis rotation of any derivative is needed (tests: the eigenvalues do not change when the same
equations are written with stability-axis rates and inertias).

**Inertia**: tensor J = [[Ixx, 0, -Ixz], [0, Iyy, 0], [-Ixz, 0, Izz]] in body axes about the c.g.,
with Ixz = integral of x z dm (Etkin's product of inertia) = the vehicle file's ``ixz``
(vehicle.py states the sign), Euler's equations J w' = M - w x J w.

**Controls**: elevon delta_e (CLDE, CMDE; the deck has no CDDE, so trim does not change CD),
aileron delta_a and rudder delta_r (CYDA, CLLDA, CNDA, CYDR, CLLDR, CNDR), per degree in the deck,
C2 surfaces in (alpha, Mach) through the deck's tables (ControlTables), held beyond alpha 21 deg
and continued linearly above Mach 24 (ASSUMED, the deck says nothing there). Limits +-20 deg
(the GHAME simulation's actuator limit, ``ELEVON_LIMIT``).

**Reference state as flown**: V, gamma, h, alpha, mu from the trajectory row, beta = 0; the body
rates are those that hold alpha, beta, mu steady while the path turns (the vehicle follows its
flight path); the controls balance the three moments (w' = 0). A sample whose controls would
exceed the limits is ``untrimmable``: the surfaces are held at their limits and the remaining
moment is a constant (reaction-control) moment, which does not enter the Jacobian; a deck without
the needed control derivative gives ``impossible`` (controls 0, the whole moment constant). The
translational states are not in equilibrium (the entry decelerates and turns): the Jacobian is
the frozen-coefficient linear model of the motion about that moving reference.

**Jacobian**: CasADi, symbolically, of the same equations (:func:`equations`, written once for
numpy arrays, Python numbers and CasADi symbols), with the aerodynamic coefficients and the
atmosphere replaced by their first-order expansions about the reference (values and slopes of
the deck's interpolant: exact for a first derivative). The alpha and Mach slopes of CL, CD, Cm are
the interpolant's own (GhameAero); those of the damping derivatives (they multiply the reference
rates, ~1e-6 of the total) by central differences of the interpolant. The trim (fixed-point
iterations with the limits, closed form in each step) is part of the same CasADi function.
"""

from __future__ import annotations

import bisect
import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import SimpleNamespace

import casadi as ca
import numpy as np
from scipy.interpolate import CubicSpline

from reentry_gms.atmosphere import get_atmosphere
from reentry_gms.stability.aero_extension import FIELD
from reentry_gms.stability.aero_surface import BicubicSurface, mach_basis, taper
from reentry_gms.stability.compiled import ColumnFunction
from reentry_gms.stability.ghame_aero import (
    DEG_PER_RAD,
    QUANTITIES,
    AeroCoefficients,
    GhameAero,
)
from reentry_gms.stability.longitudinal import EARTH_MU, EARTH_RADIUS
from reentry_gms.stability.modes import ModeResult
from reentry_gms.stability.vehicle import Vehicle, load_vehicle

STATE_NAMES = ("V", "gamma", "h", "alpha", "beta", "mu", "p", "q", "r")
STATE_UNITS = ("m/s", "rad", "m", "rad", "rad", "rad", "rad/s", "rad/s", "rad/s")
N_STATES = 9
FEW_STATES = 8
"""Up to this many states a batch's coefficients are built state by state (Python floats): the
array path's fixed cost is about 0.3 ms, one state's column 15-35 us (measured here; the two
paths agree to rounding)."""
#: [rad] control-surface deflection limit: the GHAME simulation's actuator limit (20 deg,
#: github.com/ThomasHaraldMueller/Hypersonic_Simulation_GHAME, Initialize_Simulation.m)
ELEVON_LIMIT = math.radians(20.0)
CONTROL_TABLES = ("CLDE", "CMDE", "CYDA", "CYDR", "CLLDA", "CLLDR", "CNDA", "CNDR")
TOTAL_FIELDS = ("cl", "cd", "cm")
DAMPING_FIELDS = ("cm_q", "cl_p", "cl_r", "cn_p", "cn_r")
STATIC_FIELDS = ("cy_beta", "cl_beta", "cn_beta")
DECK_FIELDS = TOTAL_FIELDS + STATIC_FIELDS + DAMPING_FIELDS
COEFFICIENT_NAMES = DECK_FIELDS + CONTROL_TABLES
#: index of each deck field in ghame_aero.QUANTITIES (the surface's order)
_QUANTITY_OF = {FIELD[q]: k for k, q in enumerate(QUANTITIES)}
TRIM_ITERATIONS = 4
TRIM_STATES = ("trimmed", "untrimmable", "impossible")
#: central-difference steps for the damping derivatives' slopes [rad], [-]
SLOPE_STEP_ALPHA, SLOPE_STEP_MACH = 1e-4, 1e-3
#: the trajectory columns a reference needs (bank: 0 when absent)
REFERENCE_FIELDS = ("speed", "flight_path_angle", "altitude", "alpha", "density", "mach")

NP = SimpleNamespace(sin=np.sin, cos=np.cos, tan=np.tan, exp=np.exp, fmin=np.fmin, fmax=np.fmax)
PY = SimpleNamespace(sin=math.sin, cos=math.cos, tan=math.tan, exp=math.exp, fmin=min, fmax=max)
CA = SimpleNamespace(sin=ca.sin, cos=ca.cos, tan=ca.tan, exp=ca.exp, fmin=ca.fmin, fmax=ca.fmax)


# ----------------------------------------------------------------------------------------------
# control derivatives
# ----------------------------------------------------------------------------------------------
class ControlTables:
    """The deck's control derivatives, per radian of deflection, as C2 surfaces in (alpha [deg],
    Mach): per Mach column the cubic spline through the table in alpha (not-a-knot), in Mach the
    cardinal cubic spline of aero_surface.py (abscissa -1/M, as the deck's other quantities),
    one bicubic cell per sample (aero_surface.BicubicSurface). Outside the grid: alpha clamped
    with zero alpha slope (held, C0 at the alpha edges, as before), Mach held below the first
    column (C1) and continued linearly above the last (C2; ``_continued``). ``available``: the
    tables present in the deck."""

    def __init__(self, deck_path: Path | str):
        doc = json.loads(Path(deck_path).read_text())
        self.alpha_deg = np.asarray(doc["alpha_deg"], dtype=float)
        self.mach = np.asarray(doc["mach"], dtype=float)
        tables = doc.get("tables", {})
        self.values = {
            k: np.asarray(tables[k]["values"], dtype=float) * DEG_PER_RAD
            for k in CONTROL_TABLES
            if k in tables
        }
        self.available = frozenset(self.values)
        self._names = [k for k in CONTROL_TABLES if k in self.values]
        self._surface = self._build() if self._names else None

    def _build(self) -> BicubicSurface:
        a = self.alpha_deg
        nq, nj, ncell = len(self._names), self.mach.size, a.size - 1
        coef = np.zeros((nq, nj, ncell, 4))
        for iq, k in enumerate(self._names):
            spline = CubicSpline(a, self.values[k], axis=0)  # (na, nj) -> per column
            coef[iq] = np.moveaxis(spline.c[::-1], 0, -1).transpose(1, 0, 2)
        return BicubicSurface(
            a[:-1],
            a[1:-1],
            coef,
            np.zeros((nq, nj)),
            ncell,
            taper(float(a[-1]), 1.0),
            self.mach,
            mach_basis(self.mach, 0.0),
        )

    def _continued(self, mach):
        """Continuation above the last Mach column M_end: linear in Mach with the slope there
        (g = M - M_end, g' = 1, g'' = 0: C2 with mach_basis(., 0)); ASSUMED, the deck says
        nothing above it (the entry starts near Mach 27)."""
        m_end = float(self.mach[-1])
        if isinstance(mach, float):
            return max(mach - m_end, 0.0), 1.0
        m = np.asarray(mach, dtype=float)
        return np.maximum(m - m_end, 0.0), np.ones(m.shape)

    def evaluate_scalar(self, alpha: float, mach: float) -> dict[str, tuple[float, float, float]]:
        """evaluate() for one (alpha [rad], Mach): the same bicubic cell, the eight tables at
        once (one small matrix product instead of the surface's per-quantity Python loop)."""
        out = dict.fromkeys(CONTROL_TABLES, (0.0, 0.0, 0.0))
        sf = self._surface
        if sf is None:
            return out
        if not hasattr(self, "_grid_lists"):
            self._grid_lists = (sf.bounds.tolist(), sf.edges.tolist(), sf.mach.tolist(),
                                sf.x.tolist())  # fmt: skip
        bounds, edges, mg, xg = self._grid_lists
        ad = alpha * DEG_PER_RAD
        inside = edges[0] <= ad <= self.alpha_deg[-1]
        a = min(max(ad, edges[0]), float(self.alpha_deg[-1]))
        i = bisect.bisect_left(bounds, a)
        u = a - edges[i]
        m = min(max(mach, mg[0]), mg[-1])
        x = -1.0 / m
        k = min(max(bisect.bisect_right(xg, x) - 1, 0), len(mg) - 2)
        v = x - xg[k]
        pu = np.array([[1.0, u, u * u, u * u * u], [0.0, 1.0, 2.0 * u, 3.0 * u * u]])
        pv = np.array([[1.0, v, v * v, v * v * v], [0.0, 1.0, 2.0 * v, 3.0 * v * v]])
        # r[q, s, t] = sum_pr pv[s, p] G[q, k, i, p, r] pu[t, r]: s, t = value or derivative
        r = ((pv @ sf.G[:, k, i]) @ pu.T).tolist()
        x_m = 1.0 / (m * m)
        gv, gp = self._continued(mach) if mach > mg[-1] else (0.0, 0.0)
        for iq, name in enumerate(self._names):
            (val, da), (dm, dam) = r[iq]
            dm, dam = dm * x_m, dam * x_m
            if mach < mg[0]:
                dm = 0.0
            if mach > mg[-1]:
                val += dm * gv
                da += dam * gv
                dm *= gp
            out[name] = (val, da * DEG_PER_RAD if inside else 0.0, dm)
        return out

    def evaluate(self, alpha, mach) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """name -> (value, d/dalpha [per rad], d/dMach) at alpha [rad], Mach (arrays); the
        tables the deck lacks give zeros."""
        ad = np.asarray(alpha, dtype=float) * DEG_PER_RAD
        m = np.asarray(mach, dtype=float)
        shape = np.broadcast(ad, m).shape
        zero = np.zeros(shape)
        out = dict.fromkeys(CONTROL_TABLES, (zero, zero, zero))
        if self._surface is None:
            return out
        ad, m = (np.broadcast_to(x, shape).ravel() for x in (ad, m))
        lo, hi = self.alpha_deg[0], self.alpha_deg[-1]
        e = self._surface.evaluate(np.clip(ad, lo, hi), m, self._continued)
        inside = (ad >= lo) & (ad <= hi)
        for iq, k in enumerate(self._names):
            out[k] = (
                e.value[iq].reshape(shape),
                np.where(inside, e.d_alpha[iq] * DEG_PER_RAD, 0.0).reshape(shape),
                e.d_mach[iq].reshape(shape),
            )
        return out


# ----------------------------------------------------------------------------------------------
# the equations of motion, written once: numpy arrays, Python numbers or CasADi symbols
# (vectors are 3-tuples of components, so that every backend runs the same lines)
# ----------------------------------------------------------------------------------------------
def _r2(c, s, v):  # frame rotation about y (components in the new frame)
    return (c * v[0] - s * v[2], v[1], s * v[0] + c * v[2])


def _r2t(c, s, v):
    return (c * v[0] + s * v[2], v[1], -s * v[0] + c * v[2])


def _r1(c, s, v):
    return (v[0], c * v[1] + s * v[2], -s * v[1] + c * v[2])


def _r1t(c, s, v):
    return (v[0], c * v[1] - s * v[2], s * v[1] + c * v[2])


def _r3(c, s, v):
    return (c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2])


def _r3t(c, s, v):
    return (c * v[0] - s * v[1], s * v[0] + c * v[1], v[2])


@dataclass(frozen=True)
class _Trig:
    ca: object
    sa: object
    cb: object
    sb: object
    cm: object
    sm: object
    cg: object
    sg: object


def _trig(x, xp) -> _Trig:
    _, gam, _, alpha, beta, mu = x[:6]
    return _Trig(
        xp.cos(alpha), xp.sin(alpha), xp.cos(beta), xp.sin(beta),
        xp.cos(mu), xp.sin(mu), xp.cos(gam), xp.sin(gam),
    )  # fmt: skip


def body_from_path(tr: _Trig, v):
    """C_BV v: path-frame components -> body (bank mu, then -beta about z, then alpha)."""
    return _r2(tr.ca, tr.sa, _r3(tr.cb, -tr.sb, _r1(tr.cm, tr.sm, v)))


def path_from_body(tr: _Trig, v):
    """C_BV^T v: body components -> path frame."""
    return _r1t(tr.cm, tr.sm, _r3t(tr.cb, -tr.sb, _r2t(tr.ca, tr.sa, v)))


@dataclass(frozen=True)
class Forces:
    """What :func:`forces` computes: qbar [Pa], the aerodynamic force in the path frame f_v
    (3-tuple) [N], the body moment (3-tuple) [N m], gamma_dot [rad/s], omega_z [rad/s] (turn
    rate of the ground-track frame about the local vertical) and the steady body rates
    (3-tuple) [rad/s] that hold alpha, beta, mu at these forces."""

    qbar: object
    f_v: tuple
    moment: tuple
    gamma_dot: object
    omega_z: object
    steady_rates: tuple


def forces(
    x, controls, coeffs_fn: Callable, atmosphere_fn: Callable, vehicle: Vehicle, xp, tr=None
):
    """Aerodynamics and path kinematics at the states x (9 components, any backend).

    controls (delta_e, delta_a, delta_r) [rad]; coeffs_fn(alpha, mach) -> mapping of
    COEFFICIENT_NAMES [per rad]; atmosphere_fn(h) -> (rho [kg/m^3], speed of sound [m/s])."""
    v, gam, h, alpha, beta, mu, p, q, r = x
    de, da, dr = controls
    tr = tr or _trig(x, xp)
    rho, a_sound = atmosphere_fn(h)
    c = coeffs_fn(alpha, v / a_sound)
    qbar = 0.5 * rho * v * v
    b, cbar, s_ref, m = vehicle.span, vehicle.chord, vehicle.reference_area, vehicle.mass
    ph, qh, rh = p * b / (2.0 * v), q * cbar / (2.0 * v), r * b / (2.0 * v)
    cl_t = c["cl"] + c["CLDE"] * de
    cd_t = c["cd"]  # the deck has no CDDE
    cy = c["cy_beta"] * beta + c["CYDA"] * da + c["CYDR"] * dr
    roll = c["cl_beta"] * beta + c["CLLDA"] * da + c["CLLDR"] * dr + c["cl_p"] * ph + c["cl_r"] * rh
    pitch = c["cm"] + c["CMDE"] * de + c["cm_q"] * qh
    yaw = c["cn_beta"] * beta + c["CNDA"] * da + c["CNDR"] * dr + c["cn_p"] * ph + c["cn_r"] * rh
    k = qbar * s_ref
    f_b = (k * (-cd_t * tr.ca + cl_t * tr.sa), k * cy, k * (-cd_t * tr.sa - cl_t * tr.ca))
    moment = (k * b * roll, k * cbar * pitch, k * b * yaw)
    f_v = path_from_body(tr, f_b)
    rad = EARTH_RADIUS + h
    g = EARTH_MU / (rad * rad)
    gamma_dot = (-f_v[2] / m - g * tr.cg) / v + v * tr.cg / rad
    omega_z = f_v[1] / (m * v * tr.cg)
    # the ground-track frame turns at (0, -V cos(gamma)/r, omega_z); the path frame adds gamma_dot
    w_v = (-tr.sg * omega_z, -v * tr.cg / rad + gamma_dot, tr.cg * omega_z)
    return Forces(qbar, f_v, moment, gamma_dot, omega_z, body_from_path(tr, w_v))


def euler_rates(w, moment, vehicle: Vehicle):
    """J w' = M - w x J w solved for w' (3-tuple), J of inertia_tensor()."""
    p, q, r = w
    ixx, iyy, izz, ixz = vehicle.ixx, vehicle.iyy, vehicle.izz, vehicle.ixz
    h = (ixx * p - ixz * r, iyy * q, izz * r - ixz * p)
    rx = moment[0] - (q * h[2] - r * h[1])
    ry = moment[1] - (r * h[0] - p * h[2])
    rz = moment[2] - (p * h[1] - q * h[0])
    det = ixx * izz - ixz * ixz
    return ((izz * rx + ixz * rz) / det, ry / iyy, (ixz * rx + ixx * rz) / det)


def gyroscopic(w, vehicle: Vehicle):
    """w x J w (3-tuple) [N m]: the moment a steady rotation at w needs."""
    p, q, r = w
    ixx, iyy, izz, ixz = vehicle.ixx, vehicle.iyy, vehicle.izz, vehicle.ixz
    h = (ixx * p - ixz * r, iyy * q, izz * r - ixz * p)
    return (q * h[2] - r * h[1], r * h[0] - p * h[2], p * h[1] - q * h[0])


def equations(x, controls, moment_rcs, coeffs_fn, atmosphere_fn, vehicle: Vehicle, xp=NP):
    """dx/dt (9-tuple) of the rigid body; moment_rcs (3-tuple) [N m] a constant body moment
    (the reaction control of an untrimmable reference; 0 when trimmed)."""
    v, gam, h, alpha, beta, mu, p, q, r = x
    tr = _trig(x, xp)
    fr = forces(x, controls, coeffs_fn, atmosphere_fn, vehicle, xp, tr)
    rad = EARTH_RADIUS + h
    v_dot = fr.f_v[0] / vehicle.mass - EARTH_MU / (rad * rad) * tr.sg
    moment = tuple(fr.moment[i] + moment_rcs[i] for i in range(3))
    w_dot = euler_rates((p, q, r), moment, vehicle)
    # alpha, beta, mu move with the body rate the frames' own rotation does not explain
    res = (p - fr.steady_rates[0], q - fr.steady_rates[1], r - fr.steady_rates[2])
    bx, by, bz = _r2t(tr.ca, tr.sa, res)
    mu_dot = bx / tr.cb
    alpha_dot = by - bx * xp.tan(beta)
    return (v_dot, fr.gamma_dot, v * tr.sg, alpha_dot, -bz, mu_dot, *w_dot)


def inertia_tensor(vehicle: Vehicle) -> np.ndarray:
    """(3, 3) J [kg m^2], body axes, Ixz = integral x z dm (module docstring)."""
    return np.array(
        [
            [vehicle.ixx, 0.0, -vehicle.ixz],
            [0.0, vehicle.iyy, 0.0],
            [-vehicle.ixz, 0.0, vehicle.izz],
        ]
    )


# ----------------------------------------------------------------------------------------------
# trim and Jacobian: one CasADi function of the reference, its atmosphere and its coefficients
# ----------------------------------------------------------------------------------------------
#: the vehicle's mass properties: inputs of the linearisation (dispersed per draw)
MASS_FIELDS = ("mass", "ixx", "iyy", "izz", "ixz")
N_REF, N_ATM, N_COEF, N_MASS = 5, 4, 3 * len(COEFFICIENT_NAMES), len(MASS_FIELDS)


def _local_models(ref, atm, coef, xp):
    """coeffs_fn and atmosphere_fn: first-order expansions about the reference (any backend).
    ref = (V, gamma, h, alpha, mu); atm = (rho, a, dln rho/dh, dln a/dh); coef = per name in
    COEFFICIENT_NAMES (value, d/dalpha, d/dMach)."""
    h0, alpha0 = ref[2], ref[3]
    mach0 = ref[0] / atm[1]

    def coeffs_fn(alpha, mach):
        da, dm = alpha - alpha0, mach - mach0
        return {
            n: coef[3 * k] + coef[3 * k + 1] * da + coef[3 * k + 2] * dm
            for k, n in enumerate(COEFFICIENT_NAMES)
        }

    def atmosphere_fn(h):
        dh = h - h0
        return atm[0] * xp.exp(atm[2] * dh), atm[1] * (1.0 + atm[3] * dh)

    return coeffs_fn, atmosphere_fn


def trim(
    ref, coeffs_fn, atmosphere_fn, vehicle: Vehicle, limit: float, lon_ok: bool, lat_ok: bool, xp
):
    """The reference as flown (module docstring): steady body rates and the controls that
    balance the moments, the surfaces clipped at +-limit. Returns (x0 9-tuple, controls,
    needed, moment_rcs, qbar); needed = the unclipped deflections [rad]."""
    v, gam, h, alpha, mu = ref
    zero = 0.0 * v
    w = (zero, zero, zero)
    ctl = (zero, zero, zero)
    needed = ctl
    b, cbar, s_ref = vehicle.span, vehicle.chord, vehicle.reference_area
    c = coeffs_fn(alpha, v / atmosphere_fn(h)[1])
    for _ in range(TRIM_ITERATIONS):
        w = forces(
            (v, gam, h, alpha, zero, mu, *w), ctl, coeffs_fn, atmosphere_fn, vehicle, xp
        ).steady_rates
        x = (v, gam, h, alpha, zero, mu, *w)
        fr0 = forces(x, (zero, zero, zero), coeffs_fn, atmosphere_fn, vehicle, xp)
        gy = gyroscopic(w, vehicle)
        m_req = tuple(gy[i] - fr0.moment[i] for i in range(3))
        k = fr0.qbar * s_ref
        de = m_req[1] / (k * cbar * c["CMDE"]) if lon_ok else zero
        if lat_ok:
            m11, m12 = k * b * c["CLLDA"], k * b * c["CLLDR"]
            m21, m22 = k * b * c["CNDA"], k * b * c["CNDR"]
            det = m11 * m22 - m12 * m21
            da = (m22 * m_req[0] - m12 * m_req[2]) / det
            dr = (-m21 * m_req[0] + m11 * m_req[2]) / det
        else:
            da = dr = zero
        needed = (de, da, dr)
        ctl = tuple(xp.fmin(xp.fmax(d, -limit), limit) for d in needed)
    for _ in range(2):
        x = (v, gam, h, alpha, zero, mu, *w)
        fr = forces(x, ctl, coeffs_fn, atmosphere_fn, vehicle, xp)
        w = fr.steady_rates
    x = (v, gam, h, alpha, zero, mu, *w)
    fr = forces(x, ctl, coeffs_fn, atmosphere_fn, vehicle, xp)
    gy = gyroscopic(w, vehicle)
    moment_rcs = tuple(gy[i] - fr.moment[i] for i in range(3))
    return x, ctl, needed, moment_rcs, fr.qbar


_SYMBOLIC: dict[tuple, tuple[ca.Function, ca.Function, ColumnFunction]] = {}


def _symbolic(vehicle: Vehicle, limit: float, lon_ok: bool, lat_ok: bool):
    """CasADi functions (x, u, m, ref, atm, coef, mass) -> A (the Jacobian at any state with the
    expansions about ref) and (ref, atm, coef, mass) -> one column of (x0, controls, needed,
    moment_rcs, qbar, A) (OUTPUT_ROWS) at the trimmed reference, the latter also as compiled C
    over many columns (compiled.py); mass = MASS_FIELDS of the vehicle (inputs, so that
    dispersed draws share the function); built once per geometry and trim options (~0.3 s, and
    ~1 s for the C build the first time on a machine)."""
    key = (vehicle.span, vehicle.chord, vehicle.reference_area, limit, lon_ok, lat_ok)
    if key not in _SYMBOLIC:
        jac, one = _build_symbolic(vehicle, limit, lon_ok, lat_ok)
        _SYMBOLIC[key] = (jac, one, ColumnFunction(one))
    return _SYMBOLIC[key]


def _build_symbolic(vehicle: Vehicle, limit: float, lon_ok: bool, lat_ok: bool):
    ref = ca.SX.sym("ref", N_REF)
    atm = ca.SX.sym("atm", N_ATM)
    coef = ca.SX.sym("coef", N_COEF)
    mass = ca.SX.sym("mass", N_MASS)
    veh = replace(vehicle, **{n: mass[k] for k, n in enumerate(MASS_FIELDS)})
    r = [ref[i] for i in range(N_REF)]
    cf, af = _local_models(r, [atm[i] for i in range(N_ATM)], [coef[i] for i in range(N_COEF)], CA)
    x0, ctl, needed, m_rcs, qbar = trim(r, cf, af, veh, limit, lon_ok, lat_ok, CA)
    xs = ca.SX.sym("x", N_STATES)
    us = ca.SX.sym("u", 3)
    ms = ca.SX.sym("m", 3)
    f = equations(
        [xs[i] for i in range(N_STATES)],
        [us[i] for i in range(3)],
        [ms[i] for i in range(3)],
        cf,
        af,
        veh,
        CA,
    )
    jac = ca.Function(
        "sixdof_jacobian",
        [xs, us, ms, ref, atm, coef, mass],
        [ca.jacobian(ca.vertcat(*f), xs)],
    )
    x0v, uv, mv = ca.vertcat(*x0), ca.vertcat(*ctl), ca.vertcat(*m_rcs)
    a = jac(x0v, uv, mv, ref, atm, coef, mass)
    out = ca.vertcat(x0v, uv, ca.vertcat(*needed), mv, qbar, ca.reshape(a.T, N_STATES**2, 1))
    full = ca.Function("sixdof_linearisation_parts", [ref, atm, coef, mass], [out])
    n_in = N_REF + N_ATM + N_COEF + N_MASS
    x = ca.SX.sym("inp", n_in)  # one input column: one numpy -> DM conversion
    k1, k2, k3 = N_REF, N_REF + N_ATM, N_REF + N_ATM + N_COEF
    one = ca.Function(
        "sixdof_linearisation",
        [x],
        [ca.densify(full(x[:k1], x[k1:k2], x[k2:k3], x[k3:]))],
        ["inp"],
        ["out"],
    )
    return jac, one


#: the rows of the linearisation function's single output
OUTPUT_ROWS = {"x0": 9, "controls": 3, "needed": 3, "moment_rcs": 3, "qbar": 1, "a": 81}


# ----------------------------------------------------------------------------------------------
# results
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Reference:
    """The trimmed reference (arrays over N samples; one sample: (9,), (3,), scalars):
    x0 (..., 9) in STATE_NAMES order; controls (..., 3) = (delta_e, delta_a, delta_r) [rad];
    controls_needed (..., 3) [rad] (before the limits); moment_rcs (..., 3) [N m] the constant
    body moment an untrimmable reference needs; trim (str per sample, TRIM_STATES);
    trim_reason (str per sample, "" when trimmed); qbar [Pa]; mach [-]; rho [kg/m^3];
    speed_of_sound [m/s]; dlnrho_dh, dlna_dh [1/m] (the atmosphere's local expansion)."""

    x0: np.ndarray
    controls: np.ndarray
    controls_needed: np.ndarray
    moment_rcs: np.ndarray
    trim: np.ndarray
    trim_reason: list[str]
    qbar: np.ndarray
    mach: np.ndarray
    rho: np.ndarray
    speed_of_sound: np.ndarray
    dlnrho_dh: np.ndarray
    dlna_dh: np.ndarray

    def sample(self, i: int) -> Reference:
        """One sample's reference."""
        return Reference(
            self.x0[i],
            self.controls[i],
            self.controls_needed[i],
            self.moment_rcs[i],
            np.asarray(self.trim[i]),
            [self.trim_reason[i]],
            self.qbar[i],
            self.mach[i],
            self.rho[i],
            self.speed_of_sound[i],
            self.dlnrho_dh[i],
            self.dlna_dh[i],
        )


@dataclass(frozen=True)
class Linearisation:
    """The linear model at one reference: a (9, 9) [SI, STATE_NAMES order]; eigenvalues (9,)
    [1/s]; right eigenvectors (9, 9) (columns); participation (9 states, 9 eigenvalues) [-],
    each column summing to 1; modes: name -> ModeResult (sixdof_modes.py); reference;
    mode_of_eigenvalue: the mode name of each eigenvalue."""

    a: np.ndarray
    eigenvalues: np.ndarray
    right: np.ndarray
    participation: np.ndarray
    modes: dict[str, ModeResult]
    reference: Reference
    mode_of_eigenvalue: tuple[str, ...] = field(default_factory=tuple)


@dataclass(frozen=True)
class LinearisationArrays:
    """linearise_arrays over N samples: a (N, 9, 9), eigenvalues (N, 9), right (N, 9, 9),
    participation (N, 9, 9), reference (arrays)."""

    a: np.ndarray
    eigenvalues: np.ndarray
    right: np.ndarray
    participation: np.ndarray
    reference: Reference


try:  # the gufuncs behind np.linalg.eig / inv (same LAPACK, same numbers) without the
    # wrappers' per-call checks, which cost more than a 9x9 eigenproblem
    from numpy.linalg._umath_linalg import eig as _geev
    from numpy.linalg._umath_linalg import inv as _inv
except ImportError:  # pragma: no cover - a numpy without them: the public functions
    _geev = _inv = None


def eig(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (..., 9) and right eigenvectors (..., 9, 9) (columns), complex."""
    if _geev is not None:
        lam, right = _geev(a, signature="d->DD")
        if np.isfinite(lam).all():
            return lam, right
    lam, right = np.linalg.eig(a)
    return lam.astype(complex), right.astype(complex)


def participation_factors(right: np.ndarray) -> np.ndarray:
    """Participation |l_ik r_ki| (left eigenvectors = rows of right^-1), normalised to sum 1
    over the states, for (..., 9, 9) right eigenvectors (columns): scale-invariant."""
    right = np.asarray(right, dtype=complex)
    left = _inv(right, signature="D->D") if _inv is not None else np.linalg.inv(right)
    part = np.abs(np.swapaxes(left, -1, -2) * right)
    return part / part.sum(axis=-2, keepdims=True)


# ----------------------------------------------------------------------------------------------
class RigidBody:
    """GHAME's rigid-body equations with the deck (GhameAero or its extension) and the controls.

    vehicle: SI vehicle data; aero: the coefficient interpolant (GhameAero API); controls:
    ControlTables of the same deck; control_limit [rad]; atmosphere: its name (density gradient
    and speed of sound of the local expansion, and the simulation's atmosphere)."""

    def __init__(
        self,
        vehicle: Vehicle,
        aero: GhameAero,
        controls: ControlTables | None = None,
        control_limit: float = ELEVON_LIMIT,
        atmosphere: str = "ussa76",
    ):
        self.vehicle = vehicle
        self.aero = aero
        self.controls = controls if controls is not None else ControlTables(vehicle.aero_deck)
        self.control_limit = float(control_limit)
        self.atmosphere = get_atmosphere(atmosphere)
        have = self.controls.available
        self.lon_trim = "CMDE" in have
        self.lat_trim = {"CLLDA", "CLLDR", "CNDA", "CNDR"} <= have
        missing = [
            n
            for n, ok in (("CMDE", self.lon_trim), ("CLLDA, CLLDR, CNDA, CNDR", self.lat_trim))
            if not ok
        ]
        self.trim_impossible_reason = (
            f"trim impossible: the deck has no {' or '.join(missing)}" if missing else ""
        )
        self._mass_column = np.array([[float(getattr(vehicle, f))] for f in MASS_FIELDS])
        self._jac, self._fn, self._columns = _symbolic(
            vehicle, self.control_limit, self.lon_trim, self.lat_trim
        )
        grid = np.concatenate(
            [np.arange(-1_000.0, 200_000.0, 50.0), np.arange(200_000.0, 1_000_001.0, 1_000.0)]
        )
        st = self.atmosphere(grid)
        self._h_grid = grid
        self._dlnrho = st.density_gradient / st.density
        self._a_grid = st.speed_of_sound
        self._lnrho_grid = np.log(st.density)
        self._dlna = np.gradient(np.log(st.speed_of_sound), grid)

    @classmethod
    def default(cls, vehicle_path: Path | str | None = None, **kwargs) -> RigidBody:
        """GHAME from config/vehicles/ghame.yaml with the deck extended by impact theory."""
        from reentry_gms.stability.aero_extension import PRIMARY, ExtendedGhameAero

        vehicle = load_vehicle(vehicle_path)
        fit = vehicle.aero_options.get("fit_degree")
        aero = ExtendedGhameAero(vehicle.aero_deck, kwargs.pop("aero_variant", PRIMARY), fit)
        return cls(vehicle, aero, **kwargs)

    # ------------------------------------------------------------------------------------------
    def deck(self, alpha, mach) -> dict[str, np.ndarray]:
        """Nonlinear coefficients (COEFFICIENT_NAMES [per rad]) at alpha [rad], Mach: the
        full deck, for the simulation."""
        ac = self.aero.coefficients(np.asarray(alpha, float), np.asarray(mach, float))
        out = {f: getattr(ac, f) for f in DECK_FIELDS}
        out.update({k: v[0] for k, v in self.controls.evaluate(alpha, mach).items()})
        return out

    def coefficient_matrix(
        self, alpha: np.ndarray, mach: np.ndarray, aero: AeroCoefficients | None = None
    ) -> np.ndarray:
        """(3 * len(COEFFICIENT_NAMES), N): value, d/dalpha, d/dMach per name (module
        docstring) at (alpha [rad], mach). A deck with its own derivatives (``all_slopes``: the
        C2 surface) gives every slope analytically from one evaluation; else the totals' slopes
        are the interpolant's and the others central differences (aero: the deck's
        AeroCoefficients at (alpha, mach), when known)."""
        n = alpha.size
        slopes = getattr(self.aero, "all_slopes", None)
        if n == 1:
            if slopes is not None:
                return self._surface_column(float(alpha[0]), float(mach[0]))
            return self._coefficient_column(float(alpha[0]), float(mach[0]), aero)
        if slopes is not None and n <= FEW_STATES:
            pairs = zip(alpha.tolist(), mach.tolist(), strict=True)
            return np.hstack([self._surface_column(a, m) for a, m in pairs])
        if slopes is not None:
            val, d_a, d_m = slopes(alpha, mach)
            rows = []
            for f in DECK_FIELDS:
                k = _QUANTITY_OF[f]
                rows += [val[k], d_a[k], d_m[k]]
        else:
            rows = self._difference_rows(alpha, mach)
        ctl = self.controls.evaluate(alpha, mach)
        for name in CONTROL_TABLES:
            rows += list(np.broadcast_arrays(*ctl[name], alpha)[:3])
        return np.vstack(rows)

    def perturbed_coefficients(self, coef: np.ndarray, aero, perturbation, n_draws: int):
        """(57, n_draws * n) coefficient rows (draw-major) from the nominal rows coef (57, n) and
        the dispersed deck ``aero`` (AeroCoefficients broadcasting to (n_draws, n), as
        Perturbation.aero gives them): the totals and their slopes, and every value, from aero;
        the slopes of the damping and static derivatives scaled by their factor
        (Perturbation.slope_factor); the control derivatives nominal."""
        n = coef.shape[1]
        out = np.broadcast_to(coef[:, None, :], (coef.shape[0], n_draws, n)).copy()
        for k, f in enumerate(DECK_FIELDS):
            out[3 * k] = np.broadcast_to(getattr(aero, f), (n_draws, n))
            if f in TOTAL_FIELDS:
                out[3 * k + 1] = np.broadcast_to(getattr(aero, f + "_alpha"), (n_draws, n))
                out[3 * k + 2] = np.broadcast_to(getattr(aero, f + "_mach"), (n_draws, n))
            else:
                scale = np.broadcast_to(perturbation.slope_factor(f), (n_draws, n))
                out[3 * k + 1] *= scale
                out[3 * k + 2] *= scale
        return out.reshape(coef.shape[0], n_draws * n)

    def _difference_rows(self, alpha: np.ndarray, mach: np.ndarray) -> list[np.ndarray]:
        n = alpha.size
        da, dm = SLOPE_STEP_ALPHA, SLOPE_STEP_MACH
        a4 = np.concatenate([alpha, alpha + da, alpha - da, alpha, alpha])
        m4 = np.concatenate([mach, mach, mach, mach + dm, np.maximum(mach - dm, 0.0)])
        ac = self.aero.coefficients(a4, m4)
        dmm = mach + dm - np.maximum(mach - dm, 0.0)
        rows = []
        for f in DECK_FIELDS:
            val = np.asarray(getattr(ac, f))
            v0 = val[:n]
            if f in TOTAL_FIELDS:
                rows += [
                    v0,
                    np.asarray(getattr(ac, f + "_alpha"))[:n],
                    np.asarray(getattr(ac, f + "_mach"))[:n],
                ]
            else:
                rows += [
                    v0,
                    (val[n : 2 * n] - val[2 * n : 3 * n]) / (2 * da),
                    (val[3 * n : 4 * n] - val[4 * n :]) / dmm,
                ]
        return rows

    def _surface_column(self, alpha: float, mach: float) -> np.ndarray:
        """coefficient_matrix of one state from the surface's derivatives (Python floats)."""
        val, d_a, d_m = self.aero.all_slopes(alpha, mach)
        rows = []
        for f in DECK_FIELDS:
            k = _QUANTITY_OF[f]
            rows += (val[k], d_a[k], d_m[k])
        ctl = self.controls.evaluate_scalar(alpha, mach)
        for name in CONTROL_TABLES:
            rows += ctl[name]
        return np.array(rows, dtype=float)[:, None]

    def _coefficient_column(self, alpha: float, mach: float, ac: AeroCoefficients | None = None):
        """coefficient_matrix of one state through the Python-float paths of a deck without
        its own derivatives."""
        da, dm = SLOPE_STEP_ALPHA, SLOPE_STEP_MACH
        aero = self.aero.coefficients
        ac = aero(alpha, mach) if ac is None else ac
        pa, ma = aero(alpha + da, mach), aero(alpha - da, mach)
        m_lo = max(mach - dm, 0.0)
        pm, mm = aero(alpha, mach + dm), aero(alpha, m_lo)
        rows = []
        for f in DECK_FIELDS:
            if f in TOTAL_FIELDS:
                rows += [getattr(ac, f), getattr(ac, f + "_alpha"), getattr(ac, f + "_mach")]
            else:
                rows += [
                    getattr(ac, f),
                    (getattr(pa, f) - getattr(ma, f)) / (2 * da),
                    (getattr(pm, f) - getattr(mm, f)) / (mach + dm - m_lo),
                ]
        ctl = self.controls.evaluate_scalar(alpha, mach)
        for name in CONTROL_TABLES:
            rows += ctl[name]
        return np.array(rows, dtype=float)[:, None]

    def reference_inputs(
        self, cols: Mapping[str, np.ndarray], aero: AeroCoefficients | None = None
    ):
        """(ref (5, N), atm (4, N), coef (57, N)) of the trajectory columns (arrays, SI; bank
        0 when absent)."""
        one = self._one_sample(cols)
        if one is not None:
            return one[0], one[1], self.coefficient_matrix(one[2], one[3], aero)
        v = np.atleast_1d(np.asarray(cols["speed"], dtype=float))
        mu = cols.get("bank")
        mu = np.zeros_like(v) if mu is None else np.atleast_1d(np.asarray(mu, dtype=float))
        h = np.atleast_1d(np.asarray(cols["altitude"], dtype=float))
        alpha = np.atleast_1d(np.asarray(cols["alpha"], dtype=float))
        mach = np.atleast_1d(np.asarray(cols["mach"], dtype=float))
        gam = np.atleast_1d(np.asarray(cols["flight_path_angle"], dtype=float))
        rho = np.atleast_1d(np.asarray(cols["density"], dtype=float))
        ref = np.vstack(np.broadcast_arrays(v, gam, h, alpha, mu))
        atm = np.vstack(
            [
                rho,
                v / mach,
                np.interp(h, self._h_grid, self._dlnrho),
                np.interp(h, self._h_grid, self._dlna),
            ]
        )
        return ref, atm, self.coefficient_matrix(alpha, mach, aero)

    def _one_sample(self, cols: Mapping[str, np.ndarray]):
        """(ref, atm, alpha, mach) of reference_inputs for a single sample, from Python floats
        (the same operations: numpy on (1,) arrays costs ~100 us more per sample); None when
        the columns hold more than one sample."""
        vals = []
        for k in (*REFERENCE_FIELDS, "bank"):
            x = cols.get(k)
            x = [0.0] if x is None else np.asarray(x, dtype=float).reshape(-1).tolist()
            if len(x) != 1:
                return None
            vals.append(x[0])
        v, gam, h, alpha, rho, mach, mu = vals
        ref = np.array([[v], [gam], [h], [alpha], [mu]])
        dlnrho = np.interp(h, self._h_grid, self._dlnrho)
        a_sound = np.divide(v, mach)  # numpy semantics (Mach 0: inf, not ZeroDivisionError)
        atm = np.array([[rho], [a_sound], [dlnrho], [np.interp(h, self._h_grid, self._dlna)]])
        return ref, atm, np.array([alpha]), np.array([mach])

    def mass_rows(self, vehicle: Vehicle | None = None, n: int = 1) -> np.ndarray:
        """(N_MASS, n): the MASS_FIELDS of vehicle (default this one's; fields scalars or
        arrays broadcasting to (n,))."""
        if vehicle is None or vehicle is self.vehicle:  # frozen: its column computed once
            col = self._mass_column
            return np.repeat(col, n, axis=1) if n != 1 else col.copy()
        return np.vstack(
            [np.broadcast_to(np.asarray(getattr(vehicle, f), float), (n,)) for f in MASS_FIELDS]
        )

    def _call(self, ref, atm, coef, mass=None) -> dict[str, np.ndarray]:
        if mass is None:
            mass = self.mass_rows(n=ref.shape[1])
        out = self._columns(np.vstack([ref, atm, coef, mass]))
        parts, k = {}, 0
        for name, rows in OUTPUT_ROWS.items():
            parts[name] = out[k : k + rows]
            k += rows
        return parts

    def linearise_arrays(
        self, cols: Mapping[str, np.ndarray], aero: AeroCoefficients | None = None
    ) -> LinearisationArrays:
        """References, Jacobians, eigen-decompositions and participation factors of N samples
        (trajectory columns, SI; aero: the deck at their alpha and Mach, when known)."""
        ref, atm, coef = self.reference_inputs(cols, aero)
        return self.linearise_inputs(ref, atm, coef)

    def linearise_inputs(self, ref, atm, coef, mass=None) -> LinearisationArrays:
        """linearise_arrays from reference_inputs() (mass: mass_rows(), default this
        vehicle's)."""
        out = self._call(ref, atm, coef, mass)
        n = ref.shape[1]
        a = out["a"].T.reshape(n, N_STATES, N_STATES)
        lam, right = eig(a)
        return LinearisationArrays(
            a, lam, right, participation_factors(right), self._reference(out, ref, atm)
        )

    def _reference(self, out, ref, atm) -> Reference:
        needed = out["needed"].T
        lim = self.control_limit
        n = needed.shape[0]
        trim = np.full(n, "trimmed", dtype=object)
        reasons = [""] * n
        names = ("delta_e", "delta_a", "delta_r")
        if self.trim_impossible_reason:
            trim[:] = "impossible"
            reasons = [self.trim_impossible_reason] * n
        elif not (within := np.abs(needed) <= lim).all():
            rows = np.flatnonzero(~within.all(axis=1))
            trim[rows] = "untrimmable"
            need = needed[rows]
            worst = np.where(np.isfinite(need), np.abs(need), np.inf).argmax(axis=1).tolist()
            limits = f"limits +-{math.degrees(lim):.0f} deg"
            for i, w, nd in zip(rows.tolist(), worst, need.tolist(), strict=True):
                reasons[i] = (
                    f"untrimmable: {names[w]} {math.degrees(nd[w]):.1f} deg needed, {limits}"
                )
        return Reference(
            x0=out["x0"].T,
            controls=out["controls"].T,
            controls_needed=needed,
            moment_rcs=out["moment_rcs"].T,
            trim=trim,
            trim_reason=reasons,
            qbar=out["qbar"].ravel(),
            mach=ref[0] / atm[1],
            rho=atm[0],
            speed_of_sound=atm[1],
            dlnrho_dh=atm[2],
            dlna_dh=atm[3],
        )

    def reference(self, cols: Mapping[str, np.ndarray]) -> Reference:
        """The trimmed references of N samples (trajectory columns, SI)."""
        return self.linearise_arrays(cols).reference

    def linearise(self, sample: Mapping[str, float]) -> Linearisation:
        """The linear model of one flight state (trajectory column names, SI, incl. bank)."""
        from reentry_gms.stability.sixdof_modes import identify

        cols = {k: np.atleast_1d(np.asarray(sample[k], dtype=float)) for k in REFERENCE_FIELDS}
        if "bank" in sample:
            cols["bank"] = np.atleast_1d(np.asarray(sample["bank"], dtype=float))
        la = self.linearise_arrays(cols)
        modes, names = identify(la.eigenvalues[0], la.participation[0])
        return Linearisation(
            la.a[0],
            la.eigenvalues[0],
            la.right[0],
            la.participation[0],
            modes,
            la.reference.sample(0),
            names,
        )

    # ------------------------------------------------------------------------------------------
    def deck_scalar(self, alpha: float, mach: float) -> dict[str, float]:
        """deck() for one state, Python floats (the simulation's fast path)."""
        ac = self.aero.coefficients(float(alpha), float(mach))
        out = {f: float(getattr(ac, f)) for f in DECK_FIELDS}
        out.update({k: v[0] for k, v in self.controls.evaluate_scalar(alpha, mach).items()})
        return out

    def _atmosphere_scalar(self, reference: Reference):
        h0 = float(np.asarray(reference.x0)[2])
        lnrho = self._lnrho_grid
        k_rho = float(reference.rho) / math.exp(float(np.interp(h0, self._h_grid, lnrho)))
        k_a = float(reference.speed_of_sound) / float(np.interp(h0, self._h_grid, self._a_grid))

        def fn(h):
            rho = k_rho * math.exp(float(np.interp(h, self._h_grid, lnrho)))
            return rho, k_a * float(np.interp(h, self._h_grid, self._a_grid))

        return fn, k_rho, k_a

    def rhs(self, t: float, x: np.ndarray, reference: Reference) -> np.ndarray:
        """Nonlinear dx/dt at state x (9,) [STATE_NAMES] with the reference's controls and
        constant moment, the full deck and the model atmosphere (ln rho and the speed of sound
        interpolated on the 50 m grid, scaled to the reference sample's values): solve_ivp's
        f(t, x)."""
        if getattr(self, "_sim_ref", None) is not reference:
            self._sim_ref, self._sim_atm = reference, self._atmosphere_scalar(reference)[0]
        f = equations(
            tuple(float(xi) for xi in x),
            tuple(float(c) for c in np.ravel(reference.controls)),
            tuple(float(m) for m in np.ravel(reference.moment_rcs)),
            self.deck_scalar,
            self._sim_atm,
            self.vehicle,
            PY,
        )
        return np.array(f, dtype=float)

    def jacobian_at(self, x: np.ndarray, reference: Reference) -> np.ndarray:
        """(9, 9) df/dx at any state x with the reference's controls and constant moment (the
        linear time-varying model along a simulated path; same atmosphere as rhs())."""
        _, k_rho, k_a = self._atmosphere_scalar(reference)
        x = np.asarray(x, dtype=float)
        v, h, alpha = x[0], x[2], x[3]
        a_sound = k_a * float(np.interp(h, self._h_grid, self._a_grid))
        rho = k_rho * math.exp(float(np.interp(h, self._h_grid, self._lnrho_grid)))
        ref = np.array([v, x[1], h, alpha, x[5]])
        atm = np.array(
            [
                rho,
                a_sound,
                float(np.interp(h, self._h_grid, self._dlnrho)),
                float(np.interp(h, self._h_grid, self._dlna)),
            ]
        )
        coef = self.coefficient_matrix(np.array([alpha]), np.array([v / a_sound]))
        ctl = np.ravel(reference.controls)
        m = np.ravel(reference.moment_rcs)
        return self._jac(x, ctl, m, ref, atm, coef, self.mass_rows()).full()
