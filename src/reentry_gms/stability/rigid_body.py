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
centrifugal terms of the Earth's rotation are left out; the trajectory generator does the same).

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
bilinear in (alpha, Mach) on its grid and held beyond it (alpha > 21 deg, Mach > 24: ASSUMED, the
deck says nothing there). Limits +-20 deg (the GHAME simulation's actuator limit, ``ELEVON_LIMIT``).

**Reference state as flown**: V, gamma, h, alpha, mu from the trajectory row, beta = 0; the body
rates are those that hold alpha, beta, mu steady while the path turns (the vehicle follows its
flight path); the controls balance the three moments (w' = 0). A sample whose controls would
exceed the limits is ``untrimmable``: the surfaces are held at their limits and the remaining
moment is a constant (reaction-control) moment, which does not enter the Jacobian; a deck without
the needed control derivative gives ``impossible`` (controls 0, the whole moment constant). The
translational states are not in equilibrium (the entry decelerates and turns): the Jacobian is
the frozen-coefficient linear model of the motion about that moving reference.

**Jacobian**: complex step through the same equations (:func:`equations`), with the aerodynamic
coefficients and the atmosphere replaced by their first-order expansions about the reference
(values and slopes of the deck's interpolant: exact to rounding for a first derivative). The
alpha and Mach slopes of CL, CD, Cm are the interpolant's own (GhameAero); those of the damping
derivatives (they multiply the reference rates, ~1e-6 of the total) by central differences.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from reentry_gms.atmosphere import get_atmosphere
from reentry_gms.stability.ghame_aero import DEG_PER_RAD, AeroCoefficients, GhameAero
from reentry_gms.stability.longitudinal import EARTH_MU, EARTH_RADIUS
from reentry_gms.stability.modes import ModeResult
from reentry_gms.stability.vehicle import Vehicle, load_vehicle

STATE_NAMES = ("V", "gamma", "h", "alpha", "beta", "mu", "p", "q", "r")
STATE_UNITS = ("m/s", "rad", "m", "rad", "rad", "rad", "rad/s", "rad/s", "rad/s")
N_STATES = 9
#: [rad] control-surface deflection limit: the GHAME simulation's actuator limit (20 deg,
#: github.com/ThomasHaraldMueller/Hypersonic_Simulation_GHAME, Initialize_Simulation.m)
ELEVON_LIMIT = math.radians(20.0)
CONTROL_TABLES = ("CLDE", "CMDE", "CYDA", "CYDR", "CLLDA", "CLLDR", "CNDA", "CNDR")
#: the deck quantities the equations use besides the controls (GhameAero field names)
DAMPING_FIELDS = ("cm_q", "cl_p", "cl_r", "cn_p", "cn_r")
STATIC_FIELDS = ("cy_beta", "cl_beta", "cn_beta")
COMPLEX_STEP = 1e-30
TRIM_ITERATIONS = 6
TRIM_STATES = ("trimmed", "untrimmable", "impossible")


# ----------------------------------------------------------------------------------------------
# control derivatives
# ----------------------------------------------------------------------------------------------
class ControlTables:
    """The deck's control derivatives, per radian of deflection, bilinear in (alpha [deg], Mach)
    on the deck's grid and held outside it. ``available``: the tables present in the deck."""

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

    def _cell(self, grid: np.ndarray, x: np.ndarray):
        xc = np.clip(x, grid[0], grid[-1])
        i = np.clip(np.searchsorted(grid, xc, side="right") - 1, 0, grid.size - 2)
        w = (xc - grid[i]) / (grid[i + 1] - grid[i])
        inside = (x >= grid[0]) & (x <= grid[-1])
        return i, w, inside, grid[i + 1] - grid[i]

    def evaluate(self, alpha, mach) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """name -> (value, d/dalpha [per rad], d/dMach) at alpha [rad], Mach (arrays)."""
        ad = np.asarray(alpha, dtype=float) * DEG_PER_RAD
        m = np.asarray(mach, dtype=float)
        ia, wa, in_a, da = self._cell(self.alpha_deg, ad)
        im, wm, in_m, dm = self._cell(self.mach, m)
        out = {}
        for k, t in self.values.items():
            c00, c10 = t[ia, im], t[ia + 1, im]
            c01, c11 = t[ia, im + 1], t[ia + 1, im + 1]
            lo = c00 + wa * (c10 - c00)
            hi = c01 + wa * (c11 - c01)
            val = lo + wm * (hi - lo)
            d_a = ((c10 - c00) + wm * ((c11 - c01) - (c10 - c00))) / da * DEG_PER_RAD
            d_m = (hi - lo) / dm
            out[k] = (val, np.where(in_a, d_a, 0.0), np.where(in_m, d_m, 0.0))
        return out


# ----------------------------------------------------------------------------------------------
# the equations of motion, written once (real for simulation, complex for the Jacobian)
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Coefficients:
    """What the equations need from the deck at (alpha, Mach): totals cl, cd, cm; cy_beta,
    cl_beta, cn_beta [1/rad]; damping cm_q, cl_p, cl_r, cn_p, cn_r; control derivatives by deck
    name [1/rad] (0 where the deck has none)."""

    cl: np.ndarray
    cd: np.ndarray
    cm: np.ndarray
    cy_beta: np.ndarray
    cl_beta: np.ndarray
    cn_beta: np.ndarray
    cm_q: np.ndarray
    cl_p: np.ndarray
    cl_r: np.ndarray
    cn_p: np.ndarray
    cn_r: np.ndarray
    control: dict[str, np.ndarray]


def _rotation(rows):
    """(..., 3, 3) from three rows of three broadcastable arrays."""
    return np.stack([np.stack(np.broadcast_arrays(*row), -1) for row in rows], -2)


def _r2(a):
    """Frame rotation about y by a (components in the new frame = R @ old)."""
    c, s = np.cos(a), np.sin(a)
    z, o = np.zeros_like(c), np.ones_like(c)
    return _rotation(((c, z, -s), (z, o, z), (s, z, c)))


def _r1(a):
    """Frame rotation about x by a."""
    c, s = np.cos(a), np.sin(a)
    z, o = np.zeros_like(c), np.ones_like(c)
    return _rotation(((o, z, z), (z, c, s), (z, -s, c)))


def _r3(a):
    """Frame rotation about z by a."""
    c, s = np.cos(a), np.sin(a)
    z, o = np.zeros_like(c), np.ones_like(c)
    return _rotation(((c, s, z), (-s, c, z), (z, z, o)))


def _mv(m, v):
    return np.einsum("...ij,...j->...i", m, v)


def _mtv(m, v):
    return np.einsum("...ji,...j->...i", m, v)


@dataclass(frozen=True)
class Forces:
    """Intermediate results of :func:`equations` (arrays): qbar [Pa], the aerodynamic force in
    the path frame f_v (..., 3) [N], the body moment (..., 3) [N m], gamma_dot [rad/s] and the
    turn rate of the ground-track frame about the vertical omega_z [rad/s]."""

    qbar: np.ndarray
    f_v: np.ndarray
    moment: np.ndarray
    gamma_dot: np.ndarray
    omega_z: np.ndarray
    c_bv: np.ndarray
    c_bg: np.ndarray


def inertia_tensor(vehicle: Vehicle) -> np.ndarray:
    """(3, 3) J [kg m^2], body axes, Ixz = integral x z dm (module docstring)."""
    return np.array(
        [
            [vehicle.ixx, 0.0, -vehicle.ixz],
            [0.0, vehicle.iyy, 0.0],
            [-vehicle.ixz, 0.0, vehicle.izz],
        ]
    )


def forces(x, controls, coeffs_fn, atmosphere_fn, vehicle: Vehicle) -> Forces:
    """Aerodynamic force and moment, gamma_dot and the frame's turn rate at the states x
    (sequence of 9 arrays, broadcastable, real or complex); controls (delta_e, delta_a, delta_r)
    [rad]; coeffs_fn(alpha, mach) -> Coefficients; atmosphere_fn(h) -> (rho, speed of sound)."""
    v, gam, h, alpha, beta, mu, p, q, r = x
    de, da, dr = controls
    rho, a_sound = atmosphere_fn(h)
    mach = v / a_sound
    c = coeffs_fn(alpha, mach)
    ctl = c.control
    qbar = 0.5 * rho * v * v
    b, cbar, s_ref = vehicle.span, vehicle.chord, vehicle.reference_area
    ph, qh, rh = p * b / (2.0 * v), q * cbar / (2.0 * v), r * b / (2.0 * v)
    cl_t = c.cl + ctl["CLDE"] * de
    cd_t = c.cd
    cy = c.cy_beta * beta + ctl["CYDA"] * da + ctl["CYDR"] * dr
    roll = c.cl_beta * beta + ctl["CLLDA"] * da + ctl["CLLDR"] * dr + c.cl_p * ph + c.cl_r * rh
    pitch = c.cm + ctl["CMDE"] * de + c.cm_q * qh
    yaw = c.cn_beta * beta + ctl["CNDA"] * da + ctl["CNDR"] * dr + c.cn_p * ph + c.cn_r * rh
    ca, sa = np.cos(alpha), np.sin(alpha)
    f_b = (
        qbar[..., None]
        * s_ref
        * np.stack(np.broadcast_arrays(-cd_t * ca + cl_t * sa, cy, -cd_t * sa - cl_t * ca), -1)
    )
    m_b = (
        qbar[..., None] * s_ref * np.stack(np.broadcast_arrays(b * roll, cbar * pitch, b * yaw), -1)
    )
    c_bw = _r2(alpha) @ _r3(-beta)
    c_bv = c_bw @ _r1(mu)
    c_bg = c_bv @ _r2(gam)
    f_v = _mtv(c_bv, f_b)
    m = vehicle.mass
    rad = EARTH_RADIUS + h
    g = EARTH_MU / rad**2
    gamma_dot = (-f_v[..., 2] / m - g * np.cos(gam)) / v + v * np.cos(gam) / rad
    omega_z = f_v[..., 1] / (m * v * np.cos(gam))
    return Forces(qbar, f_v, m_b, gamma_dot, omega_z, c_bv, c_bg)


def steady_rates(x, fr: Forces) -> np.ndarray:
    """(..., 3) body rates [rad/s] that hold alpha, beta, mu steady at x (given the forces)."""
    v, gam, h = x[0], x[1], x[2]
    z = np.zeros_like(fr.gamma_dot)
    w_gi = np.stack(np.broadcast_arrays(z, -v * np.cos(gam) / (EARTH_RADIUS + h), fr.omega_z), -1)
    w_gam = np.stack(np.broadcast_arrays(z, fr.gamma_dot, z), -1)
    return _mv(fr.c_bg, w_gi) + _mv(fr.c_bv, w_gam)


def equations(x, controls, moment_rcs, coeffs_fn, atmosphere_fn, vehicle: Vehicle, j_inv):
    """dx/dt (tuple of 9 arrays) of the rigid body; moment_rcs (..., 3) [N m] a constant body
    moment (the reaction control of an untrimmable reference; 0 when trimmed); j_inv = J^-1."""
    v, gam, h, alpha, beta, mu, p, q, r = x
    fr = forces(x, controls, coeffs_fn, atmosphere_fn, vehicle)
    m = vehicle.mass
    g = EARTH_MU / (EARTH_RADIUS + h) ** 2
    v_dot = fr.f_v[..., 0] / m - g * np.sin(gam)
    h_dot = v * np.sin(gam)
    w = np.stack(np.broadcast_arrays(p, q, r), -1)
    jt = inertia_tensor(vehicle)
    w_dot = _mv(j_inv, fr.moment + moment_rcs - np.cross(w, _mv(jt, w)))
    # rates of alpha, beta, mu: the body rate not explained by the frames' own rotation
    b_res = w - steady_rates(x, fr)
    ca, sa = np.cos(alpha), np.sin(alpha)
    bx = ca * b_res[..., 0] + sa * b_res[..., 2]
    by = b_res[..., 1]
    bz = -sa * b_res[..., 0] + ca * b_res[..., 2]
    mu_dot = bx / np.cos(beta)
    alpha_dot = by - bx * np.tan(beta)
    beta_dot = -bz
    return (
        v_dot,
        fr.gamma_dot,
        h_dot,
        alpha_dot,
        beta_dot,
        mu_dot,
        w_dot[..., 0],
        w_dot[..., 1],
        w_dot[..., 2],
    )


# ----------------------------------------------------------------------------------------------
# results
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Reference:
    """The trimmed reference (arrays over samples, or one sample): x0 (..., 9) in STATE_NAMES
    order; controls (..., 3) = (delta_e, delta_a, delta_r) [rad]; controls_needed (..., 3) [rad]
    (before the limits); moment_rcs (..., 3) [N m] the constant moment an untrimmable reference
    needs; trim (array of str, TRIM_STATES); trim_reason (str per sample, "" when trimmed);
    qbar [Pa]; mach [-]; rho [kg/m^3] and the local expansions dlnrho_dh, dlna_dh [1/m] the
    Jacobian used."""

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
        """One sample's reference (scalars / 1-d rows)."""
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
    each column summing to 1; modes: name -> ModeResult (sixdof_modes.py); reference."""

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


def participation_factors(right: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(left eigenvectors as rows of right^-1, participation |l_ik r_ki| normalised per
    eigenvalue) for (..., 9, 9) right eigenvectors (columns): scale-invariant in the states."""
    left = np.linalg.inv(right)
    part = np.abs(np.swapaxes(left, -1, -2) * right)
    part /= part.sum(axis=-2, keepdims=True)
    return left, part


# ----------------------------------------------------------------------------------------------
class RigidBody:
    """GHAME's rigid-body equations with the deck (GhameAero or its extension) and the controls.

    vehicle: SI vehicle data; aero: the coefficient interpolant (GhameAero API); controls:
    ControlTables of the same deck; control_limit [rad]; atmosphere: its name (density gradient
    and speed of sound of the reference's local expansion and of the simulation)."""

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
        self.j = inertia_tensor(vehicle)
        self.j_inv = np.linalg.inv(self.j)
        grid = np.concatenate(
            [np.arange(-1_000.0, 200_000.0, 50.0), np.arange(200_000.0, 1_000_001.0, 1_000.0)]
        )
        st = self.atmosphere(grid)
        self._h_grid = grid
        self._dlnrho = st.density_gradient / st.density
        # speed of sound: central differences of the model's (piecewise-linear T) profile
        a = st.speed_of_sound
        self._a_grid = a
        self._dlna = np.gradient(np.log(a), grid)

    @classmethod
    def default(cls, vehicle_path: Path | str | None = None, **kwargs) -> RigidBody:
        """GHAME from config/vehicles/ghame.yaml with the deck extended by impact theory."""
        from reentry_gms.stability.aero_extension import PRIMARY, ExtendedGhameAero

        vehicle = load_vehicle(vehicle_path)
        fit = vehicle.aero_options.get("fit_degree")
        aero = ExtendedGhameAero(vehicle.aero_deck, kwargs.pop("aero_variant", PRIMARY), fit)
        return cls(vehicle, aero, **kwargs)

    # ------------------------------------------------------------------------------------------
    def _deck(self, alpha, mach) -> tuple[Coefficients, dict[str, tuple], AeroCoefficients]:
        """Nonlinear coefficients (real arrays), the control tables' (value, slopes) and the
        deck interpolant's own result (with the slopes of the totals)."""
        ac = self.aero.coefficients(np.asarray(alpha, float), np.asarray(mach, float))
        ctl = self.controls.evaluate(alpha, mach)
        zero = np.zeros_like(np.asarray(ac.cl, dtype=float))
        control = {k: ctl[k][0] if k in ctl else zero for k in CONTROL_TABLES}
        coeffs = Coefficients(
            ac.cl,
            ac.cd,
            ac.cm,
            ac.cy_beta,
            ac.cl_beta,
            ac.cn_beta,
            ac.cm_q,
            ac.cl_p,
            ac.cl_r,
            ac.cn_p,
            ac.cn_r,
            control,
        )
        return coeffs, ctl, ac

    def coefficients_fn(self):
        """coeffs_fn for :func:`equations`: the full (nonlinear) deck."""
        return lambda alpha, mach: self._deck(alpha, mach)[0]

    def atmosphere_fn(self, reference: Reference | None = None):
        """atmosphere_fn for :func:`equations`: the model's density and speed of sound, scaled
        so that they equal the reference sample's own values at its altitude."""
        atm = self.atmosphere
        k_rho, k_a = 1.0, 1.0
        if reference is not None:
            h0 = float(np.asarray(reference.x0)[2])
            k_rho = float(reference.rho) / float(atm.density(h0))
            k_a = float(reference.speed_of_sound) / float(np.interp(h0, self._h_grid, self._a_grid))

        def fn(h):
            return k_rho * atm.density(h), k_a * np.interp(h, self._h_grid, self._a_grid)

        return fn

    def _local(self, alpha0, mach0, h0, rho0, a0, dlnrho, dlna):
        """First-order expansions about (alpha0, Mach0, h0) (complex-capable): coeffs_fn and
        atmosphere_fn of the Jacobian. Arrays (N,) broadcast against (N, 9) perturbations."""
        coeffs, ctl, ac = self._deck(alpha0, mach0)
        da, dm = 1e-4, 1e-3  # central differences for the damping/static derivatives' slopes
        plus_a = self.aero.coefficients(alpha0 + da, mach0)
        minus_a = self.aero.coefficients(alpha0 - da, mach0)
        plus_m = self.aero.coefficients(alpha0, mach0 + dm)
        minus_m = self.aero.coefficients(np.asarray(alpha0), np.maximum(mach0 - dm, 0.0))
        dmm = mach0 + dm - np.maximum(mach0 - dm, 0.0)

        def col(x):
            return np.asarray(x, dtype=float)[..., None]

        lin = {
            "cl": (ac.cl, ac.cl_alpha, ac.cl_mach),
            "cd": (ac.cd, ac.cd_alpha, ac.cd_mach),
            "cm": (ac.cm, ac.cm_alpha, ac.cm_mach),
        }
        for f in DAMPING_FIELDS + STATIC_FIELDS:
            lin[f] = (
                getattr(ac, f),
                (getattr(plus_a, f) - getattr(minus_a, f)) / (2.0 * da),
                (getattr(plus_m, f) - getattr(minus_m, f)) / dmm,
            )
        zero = np.zeros_like(np.asarray(ac.cl, dtype=float))
        lin_ctl = {k: ctl.get(k, (zero, zero, zero)) for k in CONTROL_TABLES}
        a0c, m0c = col(alpha0), col(mach0)

        def expand(v, sa, sm, alpha, mach):
            return col(v) + col(sa) * (alpha - a0c) + col(sm) * (mach - m0c)

        def coeffs_fn(alpha, mach):
            vals = {k: expand(*t, alpha, mach) for k, t in lin.items()}
            control = {k: expand(*t, alpha, mach) for k, t in lin_ctl.items()}
            return Coefficients(**vals, control=control)

        rho0c, a0cc, h0c = col(rho0), col(a0), col(h0)

        def atmosphere_fn(h):
            dh = h - h0c
            return rho0c * np.exp(col(dlnrho) * dh), a0cc * (1.0 + col(dlna) * dh)

        return coeffs_fn, atmosphere_fn

    # ------------------------------------------------------------------------------------------
    def reference(self, cols: Mapping[str, np.ndarray]) -> Reference:
        """The trimmed reference of each sample (module docstring). cols: trajectory columns
        (arrays, SI): speed, flight_path_angle, altitude, alpha, bank, density, mach."""
        v = np.atleast_1d(np.asarray(cols["speed"], dtype=float))
        gam = np.atleast_1d(np.asarray(cols["flight_path_angle"], dtype=float))
        h = np.atleast_1d(np.asarray(cols["altitude"], dtype=float))
        alpha = np.atleast_1d(np.asarray(cols["alpha"], dtype=float))
        mu = np.atleast_1d(np.asarray(cols.get("bank", np.zeros_like(v)), dtype=float))
        rho = np.atleast_1d(np.asarray(cols["density"], dtype=float))
        mach = np.atleast_1d(np.asarray(cols["mach"], dtype=float))
        n = v.size
        a_sound = v / mach
        veh = self.vehicle
        zero = np.zeros(n)
        coeffs, ctl, _ = self._deck(alpha, mach)

        def cfn(_a, _m):
            return coeffs

        def afn(_h):
            return rho, a_sound

        have = self.controls.available
        lon_ok = {"CMDE"} <= have
        lat_ok = {"CLLDA", "CLLDR", "CNDA", "CNDR"} <= have
        controls = np.zeros((n, 3))
        needed = np.zeros((n, 3))
        w = np.zeros((n, 3))
        qbar = 0.5 * rho * v * v
        s_ref, b, cbar = veh.reference_area, veh.span, veh.chord
        lim = self.control_limit
        for _ in range(TRIM_ITERATIONS):
            x = (v, gam, h, alpha, zero, mu, w[:, 0], w[:, 1], w[:, 2])
            fr = forces(x, controls.T, cfn, afn, veh)
            w = steady_rates(x, fr)
            x = (v, gam, h, alpha, zero, mu, w[:, 0], w[:, 1], w[:, 2])
            # moment without the controls
            fr0 = forces(x, (zero, zero, zero), cfn, afn, veh)
            m_req = np.cross(w, w @ self.j.T) - fr0.moment  # J w' = 0
            k = qbar * s_ref
            if lon_ok:
                needed[:, 0] = m_req[:, 1] / (k * cbar * coeffs.control["CMDE"])
            if lat_ok:
                c = coeffs.control
                m11, m12 = k * b * c["CLLDA"], k * b * c["CLLDR"]
                m21, m22 = k * b * c["CNDA"], k * b * c["CNDR"]
                det = m11 * m22 - m12 * m21
                needed[:, 1] = (m22 * m_req[:, 0] - m12 * m_req[:, 2]) / det
                needed[:, 2] = (-m21 * m_req[:, 0] + m11 * m_req[:, 2]) / det
            controls = np.clip(needed, -lim, lim)
        x = (v, gam, h, alpha, zero, mu, w[:, 0], w[:, 1], w[:, 2])
        fr = forces(x, controls.T, cfn, afn, veh)
        w = steady_rates(x, fr)
        x = (v, gam, h, alpha, zero, mu, w[:, 0], w[:, 1], w[:, 2])
        fr = forces(x, controls.T, cfn, afn, veh)
        moment_rcs = np.cross(w, w @ self.j.T) - fr.moment
        trim = np.full(n, "trimmed", dtype=object)
        reasons = [""] * n
        over = (np.abs(needed) > lim).any(axis=1) | ~np.isfinite(needed).all(axis=1)
        names = ("delta_e", "delta_a", "delta_r")
        for i in np.flatnonzero(over):
            trim[i] = "untrimmable"
            worst = int(np.nanargmax(np.abs(np.nan_to_num(needed[i], nan=np.inf))))
            reasons[i] = (
                f"untrimmable: {names[worst]} {math.degrees(needed[i, worst]):.1f} deg needed, "
                f"limits +-{math.degrees(lim):.0f} deg"
            )
        missing = [t for t, ok in (("CMDE", lon_ok), ("CLLDA/CLLDR/CNDA/CNDR", lat_ok)) if not ok]
        if missing:
            trim[:] = "impossible"
            reasons = [f"trim impossible: the deck has no {', '.join(missing)}"] * n
        dlnrho = np.interp(h, self._h_grid, self._dlnrho)
        dlna = np.interp(h, self._h_grid, self._dlna)
        x0 = np.stack([v, gam, h, alpha, zero, mu, w[:, 0], w[:, 1], w[:, 2]], axis=-1)
        return Reference(
            x0, controls, needed, moment_rcs, trim, reasons, qbar, mach, rho, a_sound, dlnrho, dlna
        )

    def jacobian(self, ref: Reference) -> np.ndarray:
        """(N, 9, 9) A = df/dx at the references (complex step, module docstring)."""
        x0 = np.atleast_2d(ref.x0)
        n = x0.shape[0]
        alpha0, mach0 = x0[:, 3], np.atleast_1d(ref.mach)
        coeffs_fn, atm_fn = self._local(
            alpha0,
            mach0,
            x0[:, 2],
            np.atleast_1d(ref.rho),
            np.atleast_1d(ref.speed_of_sound),
            np.atleast_1d(ref.dlnrho_dh),
            np.atleast_1d(ref.dlna_dh),
        )
        eye = np.eye(N_STATES) * (1j * COMPLEX_STEP)
        x = tuple(x0[:, k][:, None] + eye[k][None, :] for k in range(N_STATES))  # (N, 9) each
        controls = tuple(np.atleast_2d(ref.controls)[:, k][:, None] for k in range(3))
        m_rcs = np.atleast_2d(ref.moment_rcs)[:, None, :]
        f = equations(x, controls, m_rcs, coeffs_fn, atm_fn, self.vehicle, self.j_inv)
        a = np.empty((n, N_STATES, N_STATES))
        for k in range(N_STATES):
            a[:, k, :] = np.broadcast_to(f[k], (n, N_STATES)).imag / COMPLEX_STEP
        return a

    def linearise_arrays(self, cols: Mapping[str, np.ndarray]) -> LinearisationArrays:
        """References, Jacobians, eigen-decompositions and participation factors of N samples."""
        ref = self.reference(cols)
        a = self.jacobian(ref)
        lam, right = np.linalg.eig(a)
        _, part = participation_factors(right)
        return LinearisationArrays(a, lam, right, part, ref)

    def linearise(self, sample: Mapping[str, float]) -> Linearisation:
        """The linear model of one flight state (trajectory column names, SI, incl. bank)."""
        from reentry_gms.stability.sixdof_modes import identify

        cols = {k: np.atleast_1d(np.asarray(sample[k], dtype=float)) for k in _REF_FIELDS}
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

    def rhs(self, t: float, x: np.ndarray, reference: Reference) -> np.ndarray:
        """Nonlinear dx/dt at state x (9,) with the reference's controls and constant moment
        (the full deck, the model atmosphere through the reference's density): solve_ivp's f."""
        xs = tuple(np.asarray([xi]) for xi in x)
        ctl = tuple(np.asarray([c]) for c in np.ravel(reference.controls))
        f = equations(
            xs,
            ctl,
            np.atleast_2d(reference.moment_rcs),
            self.coefficients_fn(),
            self.atmosphere_fn(reference),
            self.vehicle,
            self.j_inv,
        )
        return np.array([float(np.real(fi[0])) for fi in f])


_REF_FIELDS = ("speed", "flight_path_angle", "altitude", "alpha", "density", "mach")
