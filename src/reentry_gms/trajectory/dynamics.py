"""3-DOF point-mass entry dynamics over a spherical, non-rotating Earth (Betts' form, SI).

State (SI): altitude h [m], longitude phi [rad], latitude theta [rad], speed v [m/s],
flight-path angle gamma [rad], heading psi [rad] (azimuth from north, positive east).
Controls: angle of attack alpha [rad], bank angle beta [rad].

    h'     = v sin(gamma)
    phi'   = (v / r) cos(gamma) sin(psi) / cos(theta)
    theta' = (v / r) cos(gamma) cos(psi)
    v'     = -D / m - g sin(gamma)
    gamma' = L cos(beta) / (m v) + cos(gamma) (v / r - g / v)
    psi'   = L sin(beta) / (m v cos(gamma)) + (v / r) cos(gamma) sin(psi) tan(theta)

r = Re + h, g = mu / r^2 (Betts Sec. 6.1; Re = 20,902,900 ft, mu = 0.14076539e17 ft^3/s^2).

The same equations serve the optimiser (CasADi expressions, ``ops=casadi``) and every numerical
integration (numpy, ``ops=numpy``): :func:`predict` is the live analyzer's look-ahead.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from types import ModuleType

import numpy as np

from reentry_gms.atmosphere import USSA76, Atmosphere
from reentry_gms.io.trajectory_file import Trajectory, xi_from_speed
from reentry_gms.trajectory.orbiter_aero import OrbiterModel
from reentry_gms.units import FT

EARTH_RADIUS = 20_902_900.0 * FT  # [m] Betts' spherical Earth
EARTH_MU = 0.14076539e17 * FT**3  # [m^3/s^2]
GHAME_LENGTH = 233.4 * FT  # [m] default l of xi (GHAME body length, thesis Table 2.1)

STATE_NAMES: tuple[str, ...] = (
    "altitude",
    "longitude",
    "latitude",
    "speed",
    "flight_path_angle",
    "heading",
)
CONTROL_NAMES: tuple[str, ...] = ("alpha", "bank")


def equations_of_motion(x, u, vehicle: OrbiterModel, density, ops: ModuleType = np):
    """State derivative [h', phi', theta', v', gamma', psi'] (SI) as a list.

    x: the 6 states (indexable), u: (alpha, bank) [rad], density: rho [kg/m^3] at x[0];
    ops: ``numpy`` or ``casadi`` (for sin/cos)."""
    h, _, theta, v, gamma, psi = (x[i] for i in range(6))
    alpha, bank = u[0], u[1]
    r = EARTH_RADIUS + h
    g = EARTH_MU / (r * r)
    lift, drag = vehicle.forces(density, v, alpha, h)
    m = vehicle.mass
    sg, cg = ops.sin(gamma), ops.cos(gamma)
    sp, cp = ops.sin(psi), ops.cos(psi)
    ct = ops.cos(theta)
    return [
        v * sg,
        v / r * cg * sp / ct,
        v / r * cg * cp,
        -drag / m - g * sg,
        lift * ops.cos(bank) / (m * v) + cg * (v / r - g / v),
        lift * ops.sin(bank) / (m * v * cg) + v / r * cg * sp * ops.sin(theta) / ct,
    ]


def track_ranges(latitude, longitude, lat0: float, lon0: float, heading0: float, ops=np):
    """(downrange, crossrange) [m] of a point relative to the initial great circle.

    The reference track is the great circle through the initial point (lat0, lon0) along the
    initial heading psi0. Downrange = Re * along-track angle to the foot of the perpendicular,
    crossrange = Re * angular distance from that great circle, positive to the LEFT of the
    track (north for an eastbound start). For lat0 = lon0 = 0, psi0 = 90 deg these reduce to
    downrange = Re * longitude and crossrange = Re * latitude."""
    c0, s0 = np.cos(lat0), np.sin(lat0)
    p0 = np.array([c0 * np.cos(lon0), c0 * np.sin(lon0), s0])
    east = np.array([-np.sin(lon0), np.cos(lon0), 0.0])
    north = np.array([-s0 * np.cos(lon0), -s0 * np.sin(lon0), c0])
    d0 = np.sin(heading0) * east + np.cos(heading0) * north
    n = np.cross(p0, d0)
    cl = ops.cos(latitude)
    p = [cl * ops.cos(longitude), cl * ops.sin(longitude), ops.sin(latitude)]
    dot = lambda a: a[0] * p[0] + a[1] * p[1] + a[2] * p[2]  # noqa: E731
    down = ops.arctan2(dot(d0), dot(p0)) if ops is np else ops.atan2(dot(d0), dot(p0))
    cross = ops.arcsin(dot(n)) if ops is np else ops.asin(dot(n))
    return EARTH_RADIUS * down, EARTH_RADIUS * cross


def build_trajectory(
    t: np.ndarray,
    states: np.ndarray,
    alpha: np.ndarray,
    bank: np.ndarray,
    vehicle: OrbiterModel,
    dynamics_atmosphere: Atmosphere,
    reference_length: float = GHAME_LENGTH,
    xi0: float = 0.0,
    source: str = "",
    meta: dict[str, str] | None = None,
) -> Trajectory:
    """A Trajectory (all CSV columns, SI) from sampled states (6 x n) and controls.

    mach and density columns: US Standard Atmosphere 1976. dynamic_pressure, heat_rate and
    load_factor: the atmosphere the dynamics used (identical for USSA76 problems)."""
    t = np.asarray(t, float)
    h, lon, lat, v, gamma, psi = (np.asarray(s, float) for s in states)
    std = USSA76()(h)
    rho_dyn = dynamics_atmosphere.density(h)
    data = {
        "t": t,
        "xi": xi0 + xi_from_speed(t, v, reference_length),
        "altitude": h,
        "speed": v,
        "flight_path_angle": gamma,
        "heading": psi,
        "latitude": lat,
        "longitude": lon,
        "alpha": np.asarray(alpha, float),
        "bank": np.asarray(bank, float),
        "mach": v / std.speed_of_sound,
        "density": std.density,
        "dynamic_pressure": 0.5 * rho_dyn * v * v,
        "heat_rate": vehicle.heat_rate(rho_dyn, v, alpha, h),
        "load_factor": vehicle.load_factor(rho_dyn, v, alpha, h),
    }
    return Trajectory(data, reference_length, source=source, meta=dict(meta or {}))


def predict(
    state: Mapping[str, float],
    horizon: float,
    dt: float,
    alpha_of_t: Callable[[float], float],
    bank_of_t: Callable[[float], float],
    vehicle: OrbiterModel | None = None,
    atmosphere: Atmosphere | None = None,
    reference_length: float = GHAME_LENGTH,
    rtol: float = 1e-9,
) -> Trajectory:
    """Integrate the entry dynamics from ``state`` for ``horizon`` seconds (scipy solve_ivp).

    state: mapping with the trajectory column names (SI): t, altitude, speed, flight_path_angle,
    heading, latitude, longitude (xi optional, default 0). alpha_of_t, bank_of_t: controls [rad]
    as functions of MISSION time [s]. Output every ``dt`` seconds from state['t'] on the CSV
    columns; the integration stops early if the vehicle reaches the ground. Atmosphere: USSA76
    unless given; vehicle: Betts' Orbiter unless given."""
    from scipy.integrate import solve_ivp

    vehicle = vehicle or OrbiterModel()
    atmosphere = atmosphere or USSA76()
    if not (horizon > 0 and dt > 0):
        raise ValueError(f"horizon and dt must be > 0 (got {horizon}, {dt})")
    t0 = float(state["t"])
    x0 = np.array([float(state[name]) for name in STATE_NAMES])
    if not np.all(np.isfinite(x0)) or x0[3] <= 0:
        raise ValueError(f"predict needs a finite state with speed > 0, got {dict(state)}")

    def rhs(t, x):
        u = (float(alpha_of_t(t)), float(bank_of_t(t)))
        return equations_of_motion(x, u, vehicle, float(atmosphere.density(x[0])))

    def ground(t, x):
        return x[0]

    ground.terminal = True
    n = int(np.floor(horizon / dt + 1e-9))
    t_eval = t0 + dt * np.arange(n + 1)
    scale = np.array([1.0, 1e-6, 1e-6, 1e-3, 1e-7, 1e-7])
    sol = solve_ivp(
        rhs,
        (t0, t_eval[-1]),
        x0,
        method="DOP853",
        t_eval=t_eval,
        rtol=rtol,
        atol=rtol * scale * 1e3,
        events=ground,
    )
    t = sol.t
    alpha = np.array([alpha_of_t(ti) for ti in t], float)
    bank = np.array([bank_of_t(ti) for ti in t], float)
    xi0 = float(state.get("xi", 0.0))
    return build_trajectory(
        t,
        sol.y,
        alpha,
        bank,
        vehicle,
        atmosphere,
        reference_length,
        xi0,
        source="entry_dynamics.predict",
    )
