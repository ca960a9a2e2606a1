"""`reentry-gms trajectory`: generate an entry trajectory by optimal control, or check a CSV.

reentry-gms trajectory generate PROBLEM --out FILE.csv   # PROBLEM: a name or a YAML path
reentry-gms trajectory check FILE.csv                     # validate a trajectory file
reentry-gms trajectory list                               # shipped problems
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser("trajectory", help="generate (optimal control) or check entry trajectories")
    tsub = p.add_subparsers(dest="trajectory_command", metavar="ACTION", required=True)

    g = tsub.add_parser("generate", help="solve a problem YAML with CasADi/IPOPT, write CSV + JSON")
    g.add_argument("problem", help="problem name (config/trajectories/<name>.yaml) or YAML path")
    g.add_argument(
        "--out", type=Path, required=True, help="output CSV (a .json sidecar is written next to it)"
    )
    g.add_argument(
        "--intervals", type=int, default=None, help="mesh intervals (default: the YAML's)"
    )
    g.add_argument(
        "--dt", type=float, default=None, help="output spacing [s] (default: the YAML's)"
    )
    g.add_argument(
        "--digits", type=int, default=10, help="significant digits in the CSV (default 10)"
    )
    g.add_argument("--ipopt-output", action="store_true", help="show IPOPT's own iteration log")
    g.set_defaults(func=_generate)

    c = tsub.add_parser("check", help="validate a trajectory CSV (exit 2 on a bad file)")
    c.add_argument("csv", type=Path, help="trajectory CSV, or a shipped one by name")
    c.add_argument(
        "--vehicle",
        choices=("ghame",),
        help="also check that this vehicle can fly it (trim, lift and drag residuals): a warning",
    )
    c.set_defaults(func=_check)

    ls = tsub.add_parser("list", help="list the shipped problems")
    ls.set_defaults(func=_list)


def _generate(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from reentry_gms.errors import InputError
    from reentry_gms.io.trajectory_file import save_sidecar, save_trajectory, sidecar_path
    from reentry_gms.trajectory.optimal_control import sidecar_info, solve
    from reentry_gms.trajectory.problems import load_problem

    if args.intervals is not None and args.intervals < 2:
        raise InputError(f"--intervals must be >= 2, got {args.intervals}")
    if args.dt is not None and not args.dt > 0:
        raise InputError(f"--dt must be > 0, got {args.dt}")
    problem = load_problem(args.problem)
    n = args.intervals or problem.mesh_intervals
    print(
        f"{problem.name}: {problem.objective}, {n} x degree-{problem.mesh_degree} Radau "
        f"intervals, atmosphere {problem.atmosphere}",
        file=sys.stderr,
    )
    if args.ipopt_output:
        first = None
        if 0 < problem.mesh_warm_start < n:
            first = solve(problem, mesh_intervals=problem.mesh_warm_start, ipopt_print_level=5)
        solution = solve(
            problem,
            mesh_intervals=n,
            warm_start=first if first and first.success else None,
            ipopt_print_level=5,
        )
    else:
        bar = tqdm(desc="IPOPT", unit=" it", file=sys.stderr, dynamic_ncols=True)

        def on_iteration(i: int, objective: float) -> None:
            bar.update(i + 1 - bar.n)
            bar.set_postfix_str(f"objective {objective:.6g}")

        try:
            first = None
            if 0 < problem.mesh_warm_start < n:
                first = solve(
                    problem,
                    mesh_intervals=problem.mesh_warm_start,
                    iteration_callback=on_iteration,
                )
                if not first.success:
                    first = None
            solution = solve(
                problem, mesh_intervals=n, warm_start=first, iteration_callback=on_iteration
            )
        finally:
            bar.close()
    if not solution.success:
        print(
            f"reentry-gms: IPOPT did not solve {problem.name}: status {solution.status} after "
            f"{solution.iterations} iterations (constraint violation "
            f"{solution.max_constraint_violation:.3g}). No output written.",
            file=sys.stderr,
        )
        return 1
    traj = solution.sample(args.dt)
    out = Path(args.out)
    for stale in (out, sidecar_path(out)):
        stale.unlink(missing_ok=True)
    info = sidecar_info(solution, traj, out.name)
    save_trajectory(
        traj,
        out,
        comments={
            "problem": problem.name,
            "generator": "reentry-gms trajectory generate (CasADi/IPOPT, Radau collocation)",
            "objective": f"{solution.objective_name} = {solution.objective:.10g}",
            "solver_status": solution.status,
            "dynamics_atmosphere": problem.atmosphere,
            "density_mach_atmosphere": "ussa76",
        },
        significant_digits=args.digits,
    )
    save_sidecar(out, info)
    print(
        f"{solution.status}: {solution.iterations} iterations, {solution.solve_time:.2f} s; "
        f"{solution.objective_name} = {solution.objective:.8g}; tf = {solution.final_time:.2f} s; "
        f"wrote {out} ({len(traj)} rows) and {sidecar_path(out)}",
        file=sys.stderr,
    )
    return 0


def flyability_lines(traj) -> tuple[dict, str]:
    """(summary dict, warning line or "") of GHAME's flyability of ``traj``
    (trajectory/path_following.flyability): first and worst samples beyond the lift tolerance."""
    from reentry_gms.trajectory.path_following import flyability

    fy = flyability(traj)
    return fy.summary(traj.t), fy.warning(traj.t, traj.source)


def _check(args: argparse.Namespace) -> int:
    from reentry_gms.io.trajectory_file import load_trajectory, resolve_trajectory

    traj = load_trajectory(resolve_trajectory(args.csv))
    print(
        f"{args.csv}: OK, {len(traj)} samples, {traj.duration:.1f} s, "
        f"reference length {traj.reference_length:.4f} m"
    )
    if args.vehicle:
        doc, warning = flyability_lines(traj)
        print(f"{args.vehicle}: flyable at {doc['flyable']} of {doc['samples']} samples")
        if warning:
            print(warning, file=sys.stderr)
    return 0


def _list(args: argparse.Namespace) -> int:
    from reentry_gms.trajectory.problems import list_problems

    for name in list_problems():
        print(name)
    return 0
