"""Entry trajectory optimisation by direct collocation: CasADi + IPOPT.

Transcription: Legendre-Gauss-Radau collocation of degree d on N uniform mesh intervals of
normalised time tau in [0, 1], t = tau * tf, free final time tf. In each interval the states are
the degree-d Lagrange polynomial through the interval start and the d Radau points; the
dynamics hold exactly at the Radau points (the last of which is the next interval's start, so
states are continuous). The objective is integrated by the Radau quadrature.

Smooth controls: alpha and bank are STATES; the NLP controls are their rates, piecewise constant
per interval (bounded as the problem says, optionally penalised). alpha(t) and bank(t) are
therefore continuous and piecewise linear, and re-simulation uses exactly those functions.

Scaling: every decision variable is scaled by a fixed reference (altitude 1e5 m, speed 1e4 m/s,
angles 1 rad, tf by its guess); the defects are divided by the same references. Exact first and
second derivatives come from CasADi's algorithmic differentiation.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from reentry_gms.atmosphere import get_atmosphere
from reentry_gms.io.trajectory_file import Trajectory
from reentry_gms.trajectory.dynamics import (
    STATE_NAMES,
    build_trajectory,
    equations_of_motion,
    track_ranges,
)
from reentry_gms.trajectory.ghame_point_mass import GhamePointMass
from reentry_gms.trajectory.orbiter_aero import OrbiterModel
from reentry_gms.trajectory.problems import EntryProblem
from reentry_gms.units import BTU_PER_FT2_S

ALL_STATES = (*STATE_NAMES, "alpha", "bank")  # NLP states: 6 dynamics + 2 controls
STATE_SCALE = np.array([1e5, 1.0, 1.0, 1e4, 0.1, 1.0, 1.0, 1.0])
HEAT_LOAD_REF = 1e4  # [BTU/ft^2] reference for the min-heat-load objective


@dataclass
class OcpSolution:
    """A solved (or failed) collocation NLP. Times [s], states SI (ALL_STATES order)."""

    problem: EntryProblem
    success: bool
    status: str
    iterations: int
    solve_time: float  # [s] wall time of IPOPT
    objective: float  # problem units: heat load [J/m^2] or final latitude [rad]
    objective_name: str
    final_time: float  # [s]
    mesh_intervals: int
    mesh_degree: int
    t_nodes: np.ndarray  # all mesh + collocation times, shape (N*d + 1,)
    x_nodes: np.ndarray  # (8, N*d + 1)
    rates: np.ndarray  # (2, N) alpha', bank' per interval [rad/s]
    max_constraint_violation: float  # scaled NLP constraint violation (IPOPT's measure)
    path_violation: dict[str, float] = field(default_factory=dict)  # physical, >0 = violated
    tau: np.ndarray = field(default_factory=lambda: np.zeros(0))  # local nodes in [0,1]

    @property
    def final_state(self) -> dict[str, float]:
        return {n: float(self.x_nodes[i, -1]) for i, n in enumerate(ALL_STATES)}

    def interpolate(self, t: np.ndarray) -> np.ndarray:
        """States (8, len(t)) at times t [s] from the collocation polynomials."""
        t = np.clip(np.asarray(t, float), 0.0, self.final_time)
        n, d = self.mesh_intervals, self.mesh_degree
        h = self.final_time / n
        k = np.minimum((t / h).astype(int), n - 1)
        s = t / h - k  # local tau in [0, 1]
        basis = _lagrange_basis(self.tau, s)  # (d+1, len(t))
        out = np.zeros((self.x_nodes.shape[0], t.size))
        for r in range(d + 1):
            out += self.x_nodes[:, k * d + r] * basis[r]
        return out

    def control_functions(self) -> tuple[Callable[[float], float], Callable[[float], float]]:
        """alpha(t), bank(t) [rad]: the optimiser's continuous piecewise-linear controls."""
        n = self.mesh_intervals
        t_mesh = np.linspace(0.0, self.final_time, n + 1)
        a = self.x_nodes[6, :: self.mesh_degree]
        b = self.x_nodes[7, :: self.mesh_degree]
        return (lambda t: float(np.interp(t, t_mesh, a))), (
            lambda t: float(np.interp(t, t_mesh, b))
        )

    def sample(self, dt: float | None = None, reference_length: float | None = None) -> Trajectory:
        """The trajectory every dt seconds (default: the problem's output.dt), all CSV columns."""
        p = self.problem
        dt = dt or p.output_dt
        n = int(math.floor(self.final_time / dt + 1e-9))
        t = dt * np.arange(n + 1)
        if self.final_time - t[-1] > 1e-6 * dt:
            t = np.append(t, self.final_time)
        x = self.interpolate(t)
        return build_trajectory(
            t,
            x[:6],
            x[6],
            x[7],
            vehicle_of(p),
            get_atmosphere(p.atmosphere),
            reference_length or p.reference_length,
            source=p.name,
        )


def vehicle_of(problem: EntryProblem) -> OrbiterModel | GhamePointMass:
    """The problem's 3-DOF vehicle model (``vehicle.model`` of the YAML)."""
    if problem.vehicle_model == "ghame_trimmed":
        return GhamePointMass()
    return OrbiterModel(mass=problem.mass, reference_area=problem.reference_area)


def _lagrange_basis(nodes: np.ndarray, s: np.ndarray) -> np.ndarray:
    s = np.atleast_1d(s)
    out = np.ones((nodes.size, s.size))
    for r in range(nodes.size):
        for m in range(nodes.size):
            if m != r:
                out[r] *= (s - nodes[m]) / (nodes[r] - nodes[m])
    return out


def _collocation_matrices(d: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Radau nodes tau (d+1, incl. 0), derivative matrix C[r, j] = dL_r/dtau(tau_j), weights B."""
    tau = np.append(0.0, ca.collocation_points(d, "radau"))
    C = np.zeros((d + 1, d + 1))
    B = np.zeros(d + 1)
    for r in range(d + 1):
        coeff = np.array([1.0])
        for m in range(d + 1):
            if m != r:
                coeff = np.convolve(coeff, [1.0, -tau[m]]) / (tau[r] - tau[m])
        poly = np.poly1d(coeff)
        dpoly = np.polyder(poly)
        for j in range(d + 1):
            C[r, j] = dpoly(tau[j])
        ipoly = np.polyint(poly)
        B[r] = ipoly(1.0) - ipoly(0.0)
    return tau, C, B


def _point_functions(problem: EntryProblem):
    """CasADi functions of ONE point: f(x8, u2) -> x8' (SI), path(x8) -> [n, q], cost(x8, u2)."""
    veh = vehicle_of(problem)
    atm = get_atmosphere(problem.atmosphere)
    x = ca.SX.sym("x", 8)
    u = ca.SX.sym("u", 2)
    rho = atm.casadi_density(x[0])
    xdot6 = equations_of_motion(x[:6], (x[6], x[7]), veh, rho, ops=ca)
    f = ca.Function("f", [x, u], [ca.vertcat(*xdot6, u[0], u[1])])
    n = veh.load_factor(rho, x[3], x[6], x[0])
    q = veh.heat_rate(rho, x[3], x[6], x[0])
    extra = []
    if isinstance(veh, GhamePointMass):  # trim inside the elevon limits: |delta_e| / limit <= 1
        de = veh.elevon_needed(x[6], x[3] / veh.speed_of_sound(x[0]))
        extra = [de / (veh.elevon_limit - problem.elevon_margin)]
    path = ca.Function("path", [x], [ca.vertcat(n, q, *extra)])
    c = problem.controls
    run = 0 * x[0]
    if problem.objective == "min_heat_load":
        run = run + q / BTU_PER_FT2_S / HEAT_LOAD_REF
    if c.rate_penalty > 0:
        run = (
            run
            + c.rate_penalty
            * ((u[0] / c.rate_reference) ** 2 + (u[1] / c.rate_reference) ** 2)
            / problem.guess_final_time
        )
    cost = ca.Function("cost", [x, u], [run])
    return f, path, cost


def initial_guess(problem: EntryProblem, t_nodes_norm: np.ndarray) -> np.ndarray:
    """Linear interpolation from the initial state to guess.final (8 x len), SI."""
    s = t_nodes_norm
    x = np.zeros((8, s.size))
    for i, name in enumerate(STATE_NAMES):
        lo, hi = problem.initial[name]
        x0 = 0.5 * (lo + hi)
        if name in problem.guess_final:
            x1 = problem.guess_final[name]
        elif name in problem.final and np.isfinite(problem.final[name]).all():
            x1 = 0.5 * sum(problem.final[name])
        else:
            x1 = x0
        x[i] = x0 + (x1 - x0) * s
    x[6] = problem.guess_alpha[0] + (problem.guess_alpha[1] - problem.guess_alpha[0]) * s
    x[7] = problem.guess_bank[0] + (problem.guess_bank[1] - problem.guess_bank[0]) * s
    return x


def solve(
    problem: EntryProblem,
    mesh_intervals: int | None = None,
    warm_start: OcpSolution | None = None,
    iteration_callback: Callable[[int, float], None] | None = None,
    ipopt_print_level: int = 0,
) -> OcpSolution:
    """Transcribe and solve ``problem`` (mesh_intervals overrides the YAML's mesh.intervals).

    warm_start: a previous solution to interpolate as the initial guess (for mesh refinement);
    otherwise the problem's own linear guess. iteration_callback(iter, scaled objective) is
    called by IPOPT every iteration. Never raises on solver failure: check ``success``."""
    N = int(mesh_intervals or problem.mesh_intervals)
    d = problem.mesh_degree
    tau, C, B = _collocation_matrices(d)
    f, path, cost = _point_functions(problem)
    npts = N * d + 1
    S = ca.DM(STATE_SCALE)
    tf_ref = problem.guess_final_time

    opti = ca.Opti()
    Xs = opti.variable(8, npts)
    Us = opti.variable(2, N)
    Ts = opti.variable()
    X = ca.repmat(S, 1, npts) * Xs
    tf = tf_ref * Ts
    h = 1.0 / N

    coll = [k * d + j for k in range(N) for j in range(1, d + 1)]
    ucoll = [k for k in range(N) for _ in range(1, d + 1)]
    fmap = f.map(len(coll))
    Xc = X[:, coll]
    Uc = Us[:, ucoll]
    F = fmap(Xc, Uc)
    # Xdot approximation at collocation points: sum_r C[r, j] X[k*d + r]
    for j in range(1, d + 1):
        deriv = 0
        for r in range(d + 1):
            deriv = deriv + C[r, j] * Xs[:, [k * d + r for k in range(N)]]
        Fj = F[:, [k * d + j - 1 for k in range(N)]]  # column of point (k, j) in coll
        opti.subject_to(deriv == h * tf * Fj / ca.repmat(S, 1, N))
    # Objective: Radau quadrature of the running cost (+ Mayer term)
    cmap = cost.map(len(coll))
    Lc = cmap(Xc, Uc)
    Bw = np.tile(B[1:], N)
    J = h * tf * ca.mtimes(Lc, ca.DM(Bw))
    if problem.objective == "max_final_latitude":
        J = J - X[2, -1]
    opti.minimize(J * problem.objective_scale)

    # Bounds on states (scaled), controls and their rates
    bounds = dict(problem.state_bounds)
    bounds["alpha"] = problem.controls.alpha
    bounds["bank"] = problem.controls.bank
    for i, name in enumerate(ALL_STATES):
        if name in bounds:
            lo, hi = bounds[name]
            opti.subject_to(opti.bounded(lo / STATE_SCALE[i], Xs[i, :], hi / STATE_SCALE[i]))
    for i, rmax in enumerate((problem.controls.alpha_rate_max, problem.controls.bank_rate_max)):
        if math.isfinite(rmax):
            opti.subject_to(opti.bounded(-rmax, Us[i, :], rmax))
    opti.subject_to(
        opti.bounded(problem.final_time[0] / tf_ref, Ts, problem.final_time[1] / tf_ref)
    )
    # Boundary conditions
    for i, name in enumerate(STATE_NAMES):
        lo, hi = problem.initial[name]
        if lo == hi:
            opti.subject_to(Xs[i, 0] == lo / STATE_SCALE[i])
        else:
            opti.subject_to(opti.bounded(lo / STATE_SCALE[i], Xs[i, 0], hi / STATE_SCALE[i]))
        if name in problem.final:
            lo, hi = problem.final[name]
            if lo == hi:
                opti.subject_to(Xs[i, -1] == lo / STATE_SCALE[i])
            else:
                opti.subject_to(opti.bounded(lo / STATE_SCALE[i], Xs[i, -1], hi / STATE_SCALE[i]))
    lat0, lon0, psi0 = (0.5 * sum(problem.initial[k]) for k in ("latitude", "longitude", "heading"))
    if "downrange" in problem.final or "crossrange" in problem.final:
        down, cross = track_ranges(X[2, -1], X[1, -1], lat0, lon0, psi0, ops=ca)
        for key, expr in (("downrange", down), ("crossrange", cross)):
            if key in problem.final:
                lo, hi = problem.final[key]
                if lo == hi:
                    opti.subject_to(expr / 1e6 == lo / 1e6)
                else:
                    opti.subject_to(opti.bounded(lo / 1e6, expr / 1e6, hi / 1e6))
    # Path constraints at every node
    pmap = path.map(npts)
    P = pmap(X)
    if problem.load_factor_max is not None:
        opti.subject_to(P[0, :] <= problem.load_factor_max)
    if problem.heat_rate_max is not None:
        opti.subject_to(P[1, :] / problem.heat_rate_max <= 1.0)
    if P.shape[0] > 2:  # GHAME: the elevon trims within its limits at every node
        opti.subject_to(opti.bounded(-1.0, P[2, :], 1.0))

    # Initial guess
    t_norm = np.concatenate([(k + tau[:-1]) / N for k in range(N)] + [np.array([1.0])])
    if warm_start is not None:
        x_guess = warm_start.interpolate(t_norm * warm_start.final_time)
        tf_guess = warm_start.final_time
        k_mid = (np.arange(N) + 0.5) / N * warm_start.final_time
        kw = np.minimum(
            (k_mid / (warm_start.final_time / warm_start.mesh_intervals)).astype(int),
            warm_start.mesh_intervals - 1,
        )
        u_guess = warm_start.rates[:, kw]
    else:
        x_guess = initial_guess(problem, t_norm)
        tf_guess = problem.guess_final_time
        u_guess = np.vstack(
            [
                np.full(N, (problem.guess_alpha[1] - problem.guess_alpha[0]) / tf_guess),
                np.full(N, (problem.guess_bank[1] - problem.guess_bank[0]) / tf_guess),
            ]
        )
    opti.set_initial(Xs, x_guess / STATE_SCALE[:, None])
    opti.set_initial(Us, u_guess)
    opti.set_initial(Ts, tf_guess / tf_ref)

    opts = {
        "ipopt.print_level": ipopt_print_level,
        "print_time": False,
        "ipopt.sb": "yes",
        "ipopt.max_iter": 3000,
        "ipopt.tol": 1e-8,
        "ipopt.constr_viol_tol": 1e-8,
    }
    opts.update({f"ipopt.{k}": v for k, v in problem.ipopt.items()})
    opti.solver("ipopt", opts)
    if iteration_callback is not None:
        opti.callback(lambda i: iteration_callback(int(i), float(opti.debug.value(J))))
    t0 = time.perf_counter()
    try:
        value = opti.solve_limited().value
    except RuntimeError:  # IPOPT failed (e.g. infeasible): keep its last iterate for the report
        value = opti.debug.value
    solve_time = time.perf_counter() - t0
    stats = opti.stats()
    xs = np.array(value(Xs)).reshape(8, npts) * STATE_SCALE[:, None]
    us = np.array(value(Us)).reshape(2, N)
    tfv = float(value(tf))
    g = np.array(value(opti.g)).ravel()
    lbg = np.array(value(opti.lbg)).ravel()
    ubg = np.array(value(opti.ubg)).ravel()
    viol = float(np.max(np.concatenate([[0.0], lbg - g, g - ubg])))
    Pv = np.array(pmap(ca.DM(xs)).full())  # [n, q] at every node
    path_violation = {}
    if problem.load_factor_max is not None:
        path_violation["load_factor"] = float(np.max(Pv[0]) - problem.load_factor_max)
    if problem.heat_rate_max is not None:
        path_violation["heat_rate_W_m2"] = float(np.max(Pv[1]) - problem.heat_rate_max)
    if Pv.shape[0] > 2:
        path_violation["elevon_over_limit"] = float(np.max(np.abs(Pv[2])) - 1.0)
    if problem.objective == "min_heat_load":
        # the physical heat load (Radau quadrature of q, without the rate penalty) [J/m^2]
        objective = float(h * tfv * np.dot(Pv[1, coll], Bw))
        name = "heat_load_J_per_m2"
    else:
        objective = float(xs[2, -1])
        name = "final_latitude_rad"
    t_nodes = t_norm * tfv
    return OcpSolution(
        problem=problem,
        success=bool(stats.get("success", False)),
        status=str(stats.get("return_status", "unknown")),
        iterations=int(stats.get("iter_count", -1)),
        solve_time=solve_time,
        objective=objective,
        objective_name=name,
        final_time=tfv,
        mesh_intervals=N,
        mesh_degree=d,
        t_nodes=t_nodes,
        x_nodes=xs,
        rates=us,
        max_constraint_violation=viol,
        path_violation=path_violation,
        tau=tau,
    )


def sidecar_info(solution: OcpSolution, trajectory: Trajectory, csv_name: str = "") -> dict:
    """The JSON sidecar of a generated trajectory: problem, objective, solver statistics, mesh."""
    p = solution.problem
    fs = solution.final_state
    lat0, lon0, psi0 = (0.5 * sum(p.initial[k]) for k in ("latitude", "longitude", "heading"))
    down, cross = track_ranges(fs["latitude"], fs["longitude"], lat0, lon0, psi0)
    return {
        "format": "reentry-gms trajectory sidecar v1",
        "csv": csv_name,
        "problem": p.name,
        "problem_file": str(p.path),
        "description": p.description,
        "objective": {
            "name": solution.objective_name,
            "value": solution.objective,
            "sense": "minimize" if p.objective == "min_heat_load" else "maximize",
        },
        "final_time_s": solution.final_time,
        "final_state_SI": fs,
        "final_downrange_m": float(down),
        "final_crossrange_m": float(cross),
        "solver": {
            "name": "IPOPT via CasADi " + ca.__version__,
            "status": solution.status,
            "success": solution.success,
            "iterations": solution.iterations,
            "solve_time_s": solution.solve_time,
            "max_constraint_violation_scaled": solution.max_constraint_violation,
            "path_constraint_margin": solution.path_violation,
        },
        "mesh": {
            "method": "Legendre-Gauss-Radau collocation",
            "intervals": solution.mesh_intervals,
            "degree": solution.mesh_degree,
            "spacing": "uniform",
        },
        "controls": "alpha, bank continuous, piecewise linear (rates constant per interval)",
        "vehicle": {
            "model": (
                "GHAME trimmed (ghame_point_mass.py: deck + elevon, Betts' heating fit)"
                if p.vehicle_model == "ghame_trimmed"
                else "Betts Orbiter (Example 6.1)"
            ),
            "vehicle_model": p.vehicle_model,
            "mass_kg": p.mass,
            "reference_area_m2": p.reference_area,
        },
        "dynamics_atmosphere": p.atmosphere,
        "csv_density_and_mach_atmosphere": "ussa76 (pyatmos coesa76)",
        "csv_dynamic_pressure_heat_rate_load_factor_atmosphere": p.atmosphere,
        "reference_length_m": trajectory.reference_length,
        "sample_dt_s": p.output_dt,
        "samples": len(trajectory),
    }
