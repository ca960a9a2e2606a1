"""GHAME as a point mass for the entry 3-DOF: its longitudinally trimmed lift and drag.

Trim (the 6-DOF model's rule, longitudinal part, quasi-static): the elevon balances the pitching
moment, delta_e_needed = -Cm(alpha, M) / CMDE(alpha, M); the applied elevon is that value clipped
to +-``elevon_limit`` (the GHAME simulation's +-20 deg, ``rigid_body.ELEVON_LIMIT``); beyond it
the rest of the moment is held by reaction control (as ``rigid_body`` does) and the sample is
flagged. The trimmed coefficients are

    CL_trim = CL(alpha, M) + CLDE(alpha, M) * delta_e,   CD_trim = CD(alpha, M)

(the deck has no CDDE). Against the full 6-DOF trim (rate terms Cm_q q c/2V, gyroscopic moments of
the steady body rates, the deck's bilinear control tables) delta_e_needed agrees within 3 % where
the aerodynamic moment dominates (0.4 deg of -18 deg at 1700-1760 s on the Orbiter path), not at
near-vacuum dynamic pressure (-20.0 against -21.8 deg at 300 s on ghame_min_heat, qbar a few Pa).

The coefficients come from the project's deck (``RigidBody.default()``: GhameAero with the
high-alpha extension and the control tables), tabulated on a fixed (alpha, Mach) grid and
represented by CasADi cubic B-spline interpolants, so that the same functions serve the
collocation NLP (exact first and second derivatives) and every numerical integration. Mach comes
from the USSA76 speed of sound at the altitude (a B-spline on the atmosphere's nodes).

Heating: Betts' Orbiter stagnation-point fit (``orbiter_aero.py``) for both vehicles, so the heat
loads compare like for like (no GHAME heating data exists: stated in docs/trajectory.md).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from reentry_gms.trajectory.orbiter_aero import OrbiterModel
from reentry_gms.units import DEG, G0

#: the grid the trimmed deck is tabulated on: alpha [deg], Mach [-]
ALPHA_GRID_DEG = np.arange(-4.0, 60.01, 0.5)
MACH_GRID = np.arange(1.0, 34.01, 0.5)
ELEVON_LIMIT = 20.0 * DEG  # [rad] (= rigid_body.ELEVON_LIMIT)


@functools.lru_cache(maxsize=4)
def _tables(vehicle_path: str | None, elevon_limit: float):
    """CasADi B-splines (alpha [rad], Mach) -> CL_trim, CD, delta_e_needed, and h -> a [m/s];
    the vehicle mass [kg] and reference area [m^2]."""
    from reentry_gms.atmosphere import GAMMA_AIR, R_AIR, _ussa76_nodes
    from reentry_gms.stability.rigid_body import RigidBody

    rb = RigidBody.default(vehicle_path)
    a_rad = ALPHA_GRID_DEG * DEG
    aa, mm = np.meshgrid(a_rad, MACH_GRID, indexing="ij")
    c = rb.deck(aa.ravel(), mm.ravel())
    de_needed = -c["cm"] / c["CMDE"]
    de = np.clip(de_needed, -elevon_limit, elevon_limit)
    cl_trim = c["cl"] + c["CLDE"] * de
    grid = [a_rad.tolist(), MACH_GRID.tolist()]

    def spline(name, values):
        return ca.interpolant(
            name, "bspline", grid, np.asarray(values).reshape(aa.shape).ravel(order="F").tolist()
        )

    h, _, temp, _ = _ussa76_nodes()
    sound = ca.interpolant(
        "ussa76_speed_of_sound", "bspline", [h.tolist()], np.sqrt(GAMMA_AIR * R_AIR * temp).tolist()
    )
    cl_fn, cd_fn = spline("ghame_cl_trim", cl_trim), spline("ghame_cd", c["cd"])
    x = ca.SX.sym("x", 4)  # rho, V, alpha, h -> L / (qbar S), D / (qbar S) in one call
    mach = x[1] / sound(x[3])
    point = ca.Function(
        "ghame_point",
        [x],
        [ca.vertcat(cl_fn(ca.vertcat(x[2], mach)), cd_fn(ca.vertcat(x[2], mach)))],
    )
    return (
        point,
        cl_fn,
        cd_fn,
        spline("ghame_delta_e_needed", de_needed),
        sound,
        rb.vehicle.mass,
        rb.vehicle.reference_area,
    )


@dataclass(frozen=True)
class TrimmedCoefficients:
    """Arrays over samples: cl (trimmed), cd [-], elevon_needed, elevon (clipped) [rad],
    trimmable (|elevon_needed| <= limit)."""

    cl: np.ndarray
    cd: np.ndarray
    elevon_needed: np.ndarray
    elevon: np.ndarray
    trimmable: np.ndarray


class GhamePointMass:
    """GHAME's trimmed point-mass aerodynamics (module docstring); the OrbiterModel interface
    (forces, load_factor, heat_rate) with the altitude as an extra argument (Mach needs it).

    Works on floats, numpy arrays (numerical paths) and CasADi expressions (the NLP)."""

    name = "ghame_trimmed"

    def __init__(self, vehicle_path: str | None = None, elevon_limit: float = ELEVON_LIMIT):
        t = _tables(None if vehicle_path is None else str(vehicle_path), float(elevon_limit))
        self._point, self._cl, self._cd, self._de, self._sound, self.mass, self.reference_area = t
        self.elevon_limit = float(elevon_limit)
        self._heating = OrbiterModel(self.mass, self.reference_area)
        self._maps: dict[tuple[str, int], ca.Function] = {}

    # -- numeric helpers ------------------------------------------------------------------------
    def _eval(self, fn: ca.Function, *args) -> np.ndarray:
        x = np.vstack([np.atleast_1d(np.asarray(a, float)).ravel() for a in args])
        n = x.shape[1]
        key = (fn.name(), n)
        if key not in self._maps:
            self._maps[key] = fn.map(n)
        return np.asarray(self._maps[key](x)).ravel()

    def speed_of_sound(self, altitude):
        """[m/s] USSA76 at altitude [m] (B-spline through the atmosphere's nodes)."""
        if isinstance(altitude, ca.SX | ca.MX | ca.DM):
            return self._sound(altitude)
        return self._eval(self._sound, altitude).reshape(np.shape(altitude))

    def trimmed(self, alpha, mach) -> TrimmedCoefficients:
        """The trimmed coefficients at arrays of alpha [rad], Mach (numeric)."""
        alpha, mach = np.broadcast_arrays(np.asarray(alpha, float), np.asarray(mach, float))
        shape = alpha.shape
        cl, cd, de = (
            self._eval(f, alpha, mach).reshape(shape) for f in (self._cl, self._cd, self._de)
        )
        lim = self.elevon_limit
        return TrimmedCoefficients(cl, cd, de, np.clip(de, -lim, lim), np.abs(de) <= lim)

    # -- the OrbiterModel interface --------------------------------------------------------------
    def _coefficients(self, alpha, mach):
        if isinstance(alpha, ca.SX | ca.MX) or isinstance(mach, ca.SX | ca.MX):
            x = ca.vertcat(alpha, mach)
            return self._cl(x), self._cd(x)
        tc = self.trimmed(alpha, mach)
        return tc.cl, tc.cd

    def elevon_needed(self, alpha, mach):
        """delta_e [rad] that trims Cm = 0 (before the limits); CasADi or numeric."""
        if isinstance(alpha, ca.SX | ca.MX) or isinstance(mach, ca.SX | ca.MX):
            return self._de(ca.vertcat(alpha, mach))
        return self.trimmed(alpha, mach).elevon_needed

    def forces(self, density, speed, alpha, altitude):
        """(lift [N], drag [N]) trimmed, at density [kg/m^3], speed [m/s], alpha [rad], h [m]."""
        if all(isinstance(a, float) for a in (density, speed, alpha, altitude)):
            c = self._point([density, speed, alpha, altitude]).full().ravel()  # one call (ODEs)
            cl, cd = float(c[0]), float(c[1])
        else:
            mach = speed / self.speed_of_sound(altitude)
            cl, cd = self._coefficients(alpha, mach)
        qbar_s = 0.5 * density * speed * speed * self.reference_area
        return qbar_s * cl, qbar_s * cd

    def load_factor(self, density, speed, alpha, altitude):
        """Aerodynamic acceleration / g0 [-]."""
        lift, drag = self.forces(density, speed, alpha, altitude)
        return (lift * lift + drag * drag) ** 0.5 / (self.mass * G0)

    def heat_rate(self, density, speed, alpha, altitude=None):
        """Stagnation heat flux [W/m^2]: Betts' Orbiter fit (module docstring)."""
        return self._heating.heat_rate(density, speed, alpha)
