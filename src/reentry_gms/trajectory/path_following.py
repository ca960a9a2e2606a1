"""A vehicle on a given entry path: what the path demands, what the vehicle gives, and the
controls with which GHAME flies another vehicle's path.

**Demand** of a sampled path (:func:`path_demand`), from the 3-DOF equations of ``dynamics.py``
solved for the aerodynamic accelerations, with the rates of V, gamma and heading from the samples
(second-order central differences, one-sided at the ends):

    a_D = -(V' + g sin(gamma))                                          drag / m       [m/s^2]
    a_v = V gamma' - cos(gamma) (V^2/r - g)                             L cos(bank) / m
    a_h = V cos(gamma) (psi' - (V/r) cos(gamma) sin(psi) tan(lat))     L sin(bank) / m

**Flyability** (:func:`flyability`): the vehicle's trimmed lift and drag at the file's own alpha
(``ghame_point_mass``), against that demand. lift_residual = L/m - sqrt(a_v^2 + a_h^2) (positive:
lift surplus), drag_residual = D/m - a_D. A sample is flyable when the elevon trims within its
limits, alpha lies in the aero deck's range, and both residuals are within ``RESIDUAL_TOLERANCE``.

**Path following** (:func:`follow_path`): GHAME's own alpha, bank and elevon such that its trimmed
forces reproduce a_D and a_v. The deck has no CDDE, so drag alone sets alpha (CD(alpha, M) = a_D m
/(qbar S), bisection on [alpha_min, alpha_max]); the elevon trims Cm = 0 at that alpha (clipped at
its limits: the sample is then untrimmable, the rest held by reaction control); the vertical lift
sets cos(bank) = a_v m / L, with the sign of the path's own bank, |bank| <= 90 deg. Heading and
crossrange follow from that bank (GHAME's lift differs from the path vehicle's, so a_h is not
reproduced). Infeasible samples: alpha at its limit (drag deficit or surplus), cos(bank) > 1
(bank 0, lift deficit) or < 0 (bank 90 deg, lift surplus), elevon beyond its limit; each flagged
(``code`` bits) with its amount.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from reentry_gms.atmosphere import USSA76
from reentry_gms.io.trajectory_file import OPTIONAL_COLUMNS, Trajectory
from reentry_gms.trajectory.dynamics import (
    EARTH_MU,
    EARTH_RADIUS,
    STATE_NAMES,
    build_trajectory,
    equations_of_motion,
    track_ranges,
)
from reentry_gms.trajectory.ghame_point_mass import GhamePointMass, TrimmedCoefficients
from reentry_gms.units import DEG

#: [m/s^2] a lift or drag residual beyond this marks a sample "not flyable" (0.05 g)
RESIDUAL_TOLERANCE = 0.5
#: [rad] the angle-of-attack range of path following (the Orbiter problem's [0, 45] deg)
ALPHA_LIMITS = (0.0, 45.0 * DEG)
#: [rad] |bank| limit of path following (the Orbiter problem's [-90, 90] deg)
BANK_LIMIT = 90.0 * DEG
#: per-sample reason bits (the ``unflyable_code`` column)
ELEVON_LIMIT_BIT, ALPHA_LIMIT_BIT, LIFT_BIT, DRAG_BIT = 1, 2, 4, 8
#: the trajectory columns of flyability (trajectory_file.OPTIONAL_COLUMNS)
FLYABILITY_COLUMNS = OPTIONAL_COLUMNS


@dataclass(frozen=True)
class PathDemand:
    """Aerodynamic accelerations a sampled path needs (module docstring) [m/s^2], arrays."""

    drag: np.ndarray
    lift_vertical: np.ndarray
    lift_horizontal: np.ndarray

    @property
    def lift(self) -> np.ndarray:
        """|L| / m the path needs [m/s^2]."""
        return np.hypot(self.lift_vertical, self.lift_horizontal)


def path_demand(traj: Trajectory) -> PathDemand:
    """a_D, a_v, a_h of every sample of ``traj`` (module docstring)."""
    t = traj.t
    v, gam, psi, lat, h = (
        traj.speed,
        traj.flight_path_angle,
        traj.heading,
        traj.latitude,
        traj.altitude,
    )
    order = 2 if len(t) > 2 else 1
    dv, dgam, dpsi = (np.gradient(x, t, edge_order=order) for x in (v, gam, psi))
    r = EARTH_RADIUS + h
    g = EARTH_MU / (r * r)
    a_d = -(dv + g * np.sin(gam))
    a_v = v * dgam - np.cos(gam) * (v * v / r - g)
    a_h = v * np.cos(gam) * (dpsi - v / r * np.cos(gam) * np.sin(psi) * np.tan(lat))
    return PathDemand(a_d, a_v, a_h)


def reason(code: int, elevon_needed: float, lift_residual: float, drag_residual: float) -> str:
    """One line saying why a sample is not flyable ("" when code is 0)."""
    parts = []
    if code & ELEVON_LIMIT_BIT:
        parts.append(f"elevon {math.degrees(elevon_needed):.1f} deg needed (limits +-20 deg)")
    if code & ALPHA_LIMIT_BIT:
        parts.append("alpha at its limit")
    if code & LIFT_BIT:
        word = "surplus" if lift_residual > 0 else "deficit"
        parts.append(f"lift {word} {abs(lift_residual):.2f} m/s^2")
    if code & DRAG_BIT:
        word = "surplus" if drag_residual > 0 else "deficit"
        parts.append(f"drag {word} {abs(drag_residual):.2f} m/s^2")
    return ("plan not flyable: " + ", ".join(parts)) if parts else ""


@dataclass(frozen=True)
class Flyability:
    """Per sample: elevon (applied) and elevon_needed [rad], lift_residual and drag_residual
    [m/s^2], flyable (bool), code (reason bits), reasons (str, "" when flyable); tolerance
    [m/s^2]. ``columns()`` gives FLYABILITY_COLUMNS as float arrays."""

    elevon: np.ndarray
    elevon_needed: np.ndarray
    lift_residual: np.ndarray
    drag_residual: np.ndarray
    flyable: np.ndarray
    code: np.ndarray
    reasons: list[str]
    tolerance: float

    def columns(self) -> dict[str, np.ndarray]:
        return {
            "elevon": self.elevon,
            "elevon_needed": self.elevon_needed,
            "lift_residual": self.lift_residual,
            "drag_residual": self.drag_residual,
            "flyable": self.flyable.astype(float),
            "unflyable_code": self.code.astype(float),
        }

    def summary(self, t: np.ndarray) -> dict:
        """Counts and the first and worst samples beyond the lift tolerance (for warnings)."""
        over = np.abs(self.lift_residual) > self.tolerance
        out = {
            "samples": int(self.flyable.size),
            "flyable": int(self.flyable.sum()),
            "untrimmable": int(np.count_nonzero(self.code & ELEVON_LIMIT_BIT)),
            "alpha_at_limit": int(np.count_nonzero(self.code & ALPHA_LIMIT_BIT)),
            "lift_beyond_tolerance": int(over.sum()),
            "drag_beyond_tolerance": int(np.count_nonzero(self.code & DRAG_BIT)),
            "tolerance_m_s2": self.tolerance,
        }
        if over.any():
            first = int(np.argmax(over))
            worst = int(np.argmax(np.abs(self.lift_residual)))
            out["first"] = {"t": float(t[first]), "lift_residual": float(self.lift_residual[first])}
            out["worst"] = {"t": float(t[worst]), "lift_residual": float(self.lift_residual[worst])}
        return out

    def warning(self, t: np.ndarray, source: str, vehicle: str = "GHAME") -> str:
        """One warning line naming the first and worst samples beyond the lift tolerance and the
        untrimmable count; "" when every sample trims and no lift residual is beyond it."""
        doc = self.summary(t)
        if "first" not in doc and doc["untrimmable"] == 0:
            return ""
        line = (
            f"warning: {source}: {vehicle} cannot fly {doc['samples'] - doc['flyable']} of "
            f"{doc['samples']} samples ({doc['untrimmable']} untrimmable within +-20 deg elevon"
        )
        if "first" in doc:
            f, w = doc["first"], doc["worst"]
            line += (
                f"; lift residual beyond {doc['tolerance_m_s2']:g} m/s^2 at "
                f"{doc['lift_beyond_tolerance']} samples, first t = {f['t']:.0f} s "
                f"({f['lift_residual']:+.2f} m/s^2), worst "
                f"t = {w['t']:.0f} s ({w['lift_residual']:+.2f} m/s^2): a plan for another vehicle?"
            )
        return line + ")"

    def at(self, t: np.ndarray, times: np.ndarray) -> Flyability:
        """The flyability at mission times ``times`` [s] between the plan's samples ``t`` [s]
        (clipped to its span): elevons and residuals interpolated linearly, the reason bits of
        both neighbouring samples combined (a time next to an unflyable sample is not flyable),
        the reason lines rebuilt from the interpolated amounts."""
        tt = np.clip(np.asarray(times, dtype=float), t[0], t[-1])
        hi = np.clip(np.searchsorted(t, tt, side="left"), 0, len(t) - 1)
        lo = np.where(t[hi] > tt, np.maximum(hi - 1, 0), hi)
        code = (self.code[lo] | self.code[hi]).astype(int)
        needed, lift, drag = (
            np.interp(tt, t, x)
            for x in (self.elevon_needed, self.lift_residual, self.drag_residual)
        )
        reasons = [
            reason(int(c), float(e), float(lr), float(dr)) if c else ""
            for c, e, lr, dr in zip(code, needed, lift, drag, strict=True)
        ]
        return Flyability(
            np.interp(tt, t, self.elevon),
            needed,
            lift,
            drag,
            code == 0,
            code,
            reasons,
            self.tolerance,
        )


def _residual_flags(tc, alpha, lift_res, drag_res, tol) -> Flyability:
    code = np.where(tc.trimmable, 0, ELEVON_LIMIT_BIT)
    code = code | np.where(
        (alpha < ALPHA_LIMITS[0] - 1e-9) | (alpha > ALPHA_LIMITS[1] + 1e-9), ALPHA_LIMIT_BIT, 0
    )
    code = code | np.where(np.abs(lift_res) > tol, LIFT_BIT, 0)
    code = code | np.where(np.abs(drag_res) > tol, DRAG_BIT, 0)
    code = code.astype(int)
    reasons = [
        reason(int(c), float(e), float(lr), float(dr))
        for c, e, lr, dr in zip(code, tc.elevon_needed, lift_res, drag_res, strict=True)
    ]
    return Flyability(
        tc.elevon, tc.elevon_needed, lift_res, drag_res, code == 0, code, reasons, tol
    )


def flyability(
    traj: Trajectory,
    model: GhamePointMass | None = None,
    tolerance: float = RESIDUAL_TOLERANCE,
    rigid_body=None,
) -> Flyability:
    """How well the vehicle flies ``traj`` at the file's own alpha (module docstring).

    rigid_body: a ``stability.rigid_body.RigidBody``: the elevon columns and the trim flag come
    from its full 6-DOF trim (steady body rates, gyroscopic moments, aileron and rudder too:
    what model sixdof rates), the lift and drag from its deck at the file's Mach with that
    elevon's CLDE increment (the point mass is not built); default: the point mass's moment
    balance."""
    demand = path_demand(traj)
    if rigid_body is not None:
        ref = rigid_body.reference(traj.data)
        c = rigid_body.deck(traj.alpha, traj.mach)
        applied = ref.controls[:, 0]
        tc = TrimmedCoefficients(
            c["cl"] + c["CLDE"] * applied,
            c["cd"],
            ref.controls_needed[:, 0],
            applied,
            ref.trim == "trimmed",
        )
        mass, area = rigid_body.vehicle.mass, rigid_body.vehicle.reference_area
    else:
        model = model or GhamePointMass()
        mach = traj.speed / model.speed_of_sound(traj.altitude)
        tc = model.trimmed(traj.alpha, mach)
        mass, area = model.mass, model.reference_area
    qs_m = traj.dynamic_pressure * area / mass
    lift_res = tc.cl * qs_m - demand.lift
    drag_res = tc.cd * qs_m - demand.drag
    return _residual_flags(tc, traj.alpha, lift_res, drag_res, tolerance)


def plan_flyability(traj: Trajectory, rigid_body) -> tuple[Flyability, str]:
    """(flyability with the rigid body's full 6-DOF trim, note): where that trim cannot be
    computed on this plan (non-finite Jacobians, e.g. a file whose Mach column is 0 at orbital
    speed), the point mass's moment balance instead and a note saying why ("" otherwise)."""
    try:
        with np.errstate(all="ignore"):
            fy = flyability(traj, rigid_body=rigid_body)
        if all(
            np.isfinite(x).all() for x in (fy.elevon_needed, fy.lift_residual, fy.drag_residual)
        ):
            return fy, ""
        why = "not finite"
    except (np.linalg.LinAlgError, ValueError, FloatingPointError) as exc:
        why = str(exc)
    with np.errstate(all="ignore"):
        fy = flyability(traj)
    return fy, f"the 6-DOF trim failed on this plan ({why}): flyability from the point mass"


@dataclass(frozen=True)
class PathFollowing:
    """GHAME's controls on a path, per sample: alpha, bank [rad], the cos(bank) the vertical lift
    needs (|.| > 1: infeasible), the trimmed coefficients at that alpha, the flags (Flyability,
    with the residuals of the forces actually available), and the bank reversals [s]."""

    t: np.ndarray
    alpha: np.ndarray
    bank: np.ndarray
    cos_bank_needed: np.ndarray
    flags: Flyability
    reversals: np.ndarray


def follow_path(
    traj: Trajectory,
    model: GhamePointMass | None = None,
    alpha_limits: tuple[float, float] = ALPHA_LIMITS,
    tolerance: float = RESIDUAL_TOLERANCE,
) -> PathFollowing:
    """GHAME's alpha, bank and elevon on ``traj`` (module docstring), every sample."""
    model = model or GhamePointMass()
    demand = path_demand(traj)
    mach = traj.speed / model.speed_of_sound(traj.altitude)
    qs_m = traj.dynamic_pressure * model.reference_area / model.mass
    cd_needed = demand.drag / np.maximum(qs_m, 1e-300)
    lo = np.full(len(traj), alpha_limits[0])
    hi = np.full(len(traj), alpha_limits[1])
    cd_lo = model.trimmed(lo, mach).cd
    cd_hi = model.trimmed(hi, mach).cd
    for _ in range(48):  # bisection: CD rises with alpha on [0, 45] deg at every Mach
        mid = 0.5 * (lo + hi)
        above = model.trimmed(mid, mach).cd > cd_needed
        hi = np.where(above, mid, hi)
        lo = np.where(above, lo, mid)
    alpha = np.where(
        cd_needed <= cd_lo, alpha_limits[0], np.where(cd_needed >= cd_hi, alpha_limits[1], lo)
    )
    tc = model.trimmed(alpha, mach)
    lift = tc.cl * qs_m
    cos_needed = demand.lift_vertical / np.where(np.abs(lift) > 0, lift, np.nan)
    cos_needed = np.nan_to_num(cos_needed, nan=2.0)
    sign = np.sign(traj.bank)
    for i in range(sign.size):  # a path bank of exactly 0 keeps the previous side
        if sign[i] == 0:
            sign[i] = sign[i - 1] if i else 1.0
    bank = sign * np.arccos(np.clip(cos_needed, math.cos(BANK_LIMIT), 1.0))
    lift_res = lift * np.cos(bank) - demand.lift_vertical  # the gamma-rate error x V
    # the drag residual of the controls actually flown (nonzero where alpha is at its limit)
    drag_res = tc.cd * qs_m - demand.drag
    flags = _residual_flags(tc, alpha, lift_res, drag_res, tolerance)
    flips = np.flatnonzero(np.diff(sign) != 0)
    return PathFollowing(
        traj.t.copy(), alpha, bank, cos_needed, flags, 0.5 * (traj.t[flips] + traj.t[flips + 1])
    )


@dataclass(frozen=True)
class PathResimulation:
    """The 3-DOF (solve_ivp) flown open loop under the path-following controls: the trajectory
    flown (all CSV columns) and its final errors against the path: altitude [m], speed [m/s],
    flight-path angle [rad], downrange and crossrange [m]."""

    trajectory: Trajectory
    final_error: dict[str, float]


def resimulate_path(
    traj: Trajectory,
    following: PathFollowing,
    model: GhamePointMass | None = None,
    rtol: float = 1e-9,
) -> PathResimulation:
    """Fly GHAME's controls (cubic interpolation of alpha and bank in time) through the 3-DOF
    from the path's first state; compare at the path's final time."""
    from scipy.integrate import solve_ivp
    from scipy.interpolate import CubicSpline

    model = model or GhamePointMass()
    atm = USSA76()
    t = traj.t
    a_of, b_of = CubicSpline(t, following.alpha), CubicSpline(t, following.bank)

    def rhs(ti, x):
        return equations_of_motion(
            x, (float(a_of(ti)), float(b_of(ti))), model, float(atm.density(x[0]))
        )

    x0 = np.array([traj.data[n][0] for n in STATE_NAMES])
    scale = np.array([1.0, 1e-6, 1e-6, 1e-3, 1e-7, 1e-7])
    sol = solve_ivp(
        rhs, (t[0], t[-1]), x0, method="DOP853", t_eval=t, rtol=rtol, atol=rtol * scale * 1e3
    )
    flown = build_trajectory(
        sol.t, sol.y, a_of(sol.t), b_of(sol.t), model, atm, traj.reference_length, source=""
    )
    lat0, lon0, psi0 = traj.latitude[0], traj.longitude[0], traj.heading[0]
    d_path, c_path = track_ranges(traj.latitude[-1], traj.longitude[-1], lat0, lon0, psi0)
    d_fly, c_fly = track_ranges(flown.latitude[-1], flown.longitude[-1], lat0, lon0, psi0)
    err = {
        "altitude_m": float(flown.altitude[-1] - traj.altitude[-1]),
        "speed_m_s": float(flown.speed[-1] - traj.speed[-1]),
        "flight_path_angle_rad": float(flown.flight_path_angle[-1] - traj.flight_path_angle[-1]),
        "downrange_m": float(d_fly - d_path),
        "crossrange_m": float(c_fly - c_path),
    }
    return PathResimulation(flown, err)


def _spans(t: np.ndarray, mask: np.ndarray) -> list[list[float]]:
    """[start, end] times [s] of the runs where mask is true."""
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return []
    breaks = np.flatnonzero(np.diff(idx) > 1)
    starts = np.concatenate([[idx[0]], idx[breaks + 1]])
    ends = np.concatenate([idx[breaks], [idx[-1]]])
    return [[float(t[a]), float(t[b])] for a, b in zip(starts, ends, strict=True)]


def ghame_on_path(path: Trajectory, model: GhamePointMass | None = None):
    """(trajectory GHAME flies, sidecar dict): path following on ``path``, flown through the
    3-DOF; the flown states with the flyability columns, and where and by how much the path
    could not be followed."""
    model = model or GhamePointMass()
    pf = follow_path(path, model)
    rs = resimulate_path(path, pf, model)
    flown = rs.trajectory
    fy = flyability(flown, model)
    flown.data.update(fy.columns())
    f = pf.flags
    t = path.t
    beyond = np.abs(f.lift_residual) > f.tolerance
    low = beyond & (pf.cos_bank_needed > 1.0)
    high = beyond & (pf.cos_bank_needed < math.cos(BANK_LIMIT))
    untrim = (f.code & ELEVON_LIMIT_BIT) != 0
    info = {
        "format": "reentry-gms trajectory sidecar v1",
        "problem": "path following: GHAME on " + (path.source or "a path"),
        "method": "trajectory/path_following.py: alpha from drag, elevon from Cm = 0, bank from "
        "the vertical lift; flown open loop (solve_ivp DOP853) through the 3-DOF",
        "vehicle": {
            "model": model.name,
            "mass_kg": model.mass,
            "reference_area_m2": model.reference_area,
        },
        "samples": len(flown),
        "trimmable_fraction": float(1.0 - untrim.mean()),
        "untrimmable_spans_s": _spans(t, untrim),
        "elevon_needed_deg_range": [
            float(np.degrees(f.elevon_needed.min())),
            float(np.degrees(f.elevon_needed.max())),
        ],
        "lift_deficit_spans_s": _spans(t, low),
        "lift_deficit_max_m_s2": float(np.max(np.abs(f.lift_residual), initial=0.0, where=low)),
        "lift_surplus_spans_s": _spans(t, high),
        "lift_surplus_max_m_s2": float(np.max(np.abs(f.lift_residual), initial=0.0, where=high)),
        "alpha_at_limit_samples": int(np.count_nonzero(f.code & ALPHA_LIMIT_BIT)),
        "bank_reversals_s": pf.reversals.tolist(),
        "resimulation_final_error_vs_path": rs.final_error,
        "flyability_of_the_flown_file": fy.summary(flown.t),
        "reference_length_m": flown.reference_length,
        "dynamics_atmosphere": "ussa76",
    }
    return flown, info


def main(argv: list[str] | None = None) -> int:
    """Write config/trajectories/ghame_orbiter049.csv (+ sidecar) from the Orbiter 049 path."""
    import argparse
    import json

    from reentry_gms.io.trajectory_file import load_trajectory, save_sidecar, save_trajectory
    from reentry_gms.paths import config_dir

    ap = argparse.ArgumentParser(description=main.__doc__)
    ap.add_argument("--path", default=str(config_dir() / "trajectories/orbiter049_min_heat.csv"))
    ap.add_argument("--out", default=str(config_dir() / "trajectories/ghame_orbiter049.csv"))
    args = ap.parse_args(argv)
    path = load_trajectory(args.path)
    path.source = "orbiter049_min_heat"
    flown, info = ghame_on_path(path)
    info["csv"] = Path(args.out).name
    save_trajectory(flown, args.out, {"source": info["problem"]}, significant_digits=10)
    save_sidecar(args.out, info)
    print(
        json.dumps(
            {k: info[k] for k in ("trimmable_fraction", "resimulation_final_error_vs_path")},
            indent=1,
        )
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
