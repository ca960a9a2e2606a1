"""The 6-DOF linear model against the nonlinear 6-DOF simulation (``model: sixdof``).

At a reference time of the entry: the trimmed reference (rigid_body.RigidBody.linearise) is
flown by the nonlinear equations (scipy solve_ivp, DOP853, rtol 1e-11) twice, once as is and once
with a small perturbation of one state; their difference is the nonlinear perturbation response.
It is compared with two linear predictions:

* ``frozen``: exp(A t) dx0 with the Jacobian A of the reference (the advisory's linear model;
  frozen coefficients, so it drifts as the entry moves V, gamma, h away from the reference);
* ``along``: dx' = A(x_ref(t)) dx integrated with the Jacobian evaluated along the simulated
  reference (the same linearisation, time-varying): it isolates the linearisation itself from
  the frozen-coefficient assumption.

Errors are max |dx_nl - dx_lin| of the perturbed state's own component over the window,
relative to max |dx_nl| of that component; ``linearity`` compares the responses to d and 10 d.
``omega_fit``: the oscillation frequency of each response from its zero crossings (mean over
the window) [rad/s], the frozen model's against the nonlinear one's.
``python -m reentry_gms.validation.linearisation_check_sixdof`` prints the table of
docs/stability.md (a few minutes); tests/core/test_linearisation_check_sixdof.py runs one case.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from reentry_gms.io.trajectory_file import load_trajectory, resolve_trajectory
from reentry_gms.paths import default_trajectory
from reentry_gms.stability.rigid_body import STATE_NAMES, RigidBody

RTOL, ATOL_SCALE = 1e-11, 1e-13
#: state -> perturbation size [rad or rad/s]
PERTURBATIONS = {"alpha": 1e-4, "beta": 1e-4, "p": 1e-5}
TIMES = (300.0, 715.0, 1000.0, 1200.0, 1700.0)


@dataclass(frozen=True)
class CheckResult:
    """One case: reference time t0 [s], perturbed state and size, window [s]; errors relative
    to the nonlinear response (frozen, along), linearity (d vs 10 d), the trim state; t [s] and
    the perturbed component's responses (nonlinear, frozen, along) for plots."""

    t0: float
    state: str
    size: float
    window: float
    error_frozen: float
    error_along: float
    linearity: float
    trim: str
    omega_fit_nonlinear: float
    omega_fit_frozen: float
    t: np.ndarray
    nonlinear: np.ndarray
    frozen: np.ndarray
    along: np.ndarray


def zero_crossing_frequency(t: np.ndarray, y: np.ndarray) -> float:
    """[rad/s] pi (n - 1) / (t_n - t_1) over the n sign changes of y (linearly located); nan
    with fewer than three."""
    s = np.flatnonzero(np.sign(y[:-1]) * np.sign(y[1:]) < 0)
    if s.size < 3:
        return float("nan")
    tc = t[s] - y[s] * (t[s + 1] - t[s]) / (y[s + 1] - y[s])
    return float(np.pi * (tc.size - 1) / (tc[-1] - tc[0]))


def _simulate(rb: RigidBody, ref, x0: np.ndarray, t_eval: np.ndarray) -> np.ndarray:
    scale = np.maximum(np.abs(x0), [1.0, 1e-3, 1.0, 1e-3, 1e-3, 1e-3, 1e-4, 1e-4, 1e-4])
    sol = solve_ivp(
        rb.rhs,
        (0.0, float(t_eval[-1])),
        x0,
        method="DOP853",
        t_eval=t_eval,
        rtol=RTOL,
        atol=ATOL_SCALE * scale,
        args=(ref,),
        dense_output=True,
    )
    if not sol.success:
        raise RuntimeError(f"solve_ivp: {sol.message}")
    return sol


def check(
    rb: RigidBody,
    sample: dict[str, float],
    state: str = "alpha",
    size: float | None = None,
    window: float = 100.0,
    n_out: int = 401,
) -> CheckResult:
    """Nonlinear perturbation response at one reference state against both linear predictions
    (module docstring)."""
    k = STATE_NAMES.index(state)
    size = PERTURBATIONS.get(state, 1e-4) if size is None else size
    lin = rb.linearise(sample)
    ref = lin.reference
    x0 = np.asarray(ref.x0, dtype=float)
    t = np.linspace(0.0, window, n_out)
    base = _simulate(rb, ref, x0, t)
    dx0 = np.zeros(9)
    dx0[k] = size
    pert = _simulate(rb, ref, x0 + dx0, t)
    big = _simulate(rb, ref, x0 + 10.0 * dx0, t)
    d_nl = (pert.y - base.y)[k]
    d_big = (big.y - base.y)[k] / 10.0
    frozen = np.array([(expm(lin.a * ti) @ dx0)[k] for ti in t])

    def ltv(ti, d):
        return rb.jacobian_at(base.sol(ti), ref) @ d

    sol = solve_ivp(ltv, (0.0, window), dx0, method="DOP853", t_eval=t, rtol=1e-10, atol=1e-16)
    along = sol.y[k]
    scale = np.abs(d_nl).max()
    return CheckResult(
        t0=float(sample["t"]),
        state=state,
        size=size,
        window=window,
        error_frozen=float(np.abs(d_nl - frozen).max() / scale),
        error_along=float(np.abs(d_nl - along).max() / scale),
        linearity=float(np.abs(d_nl - d_big).max() / scale),
        trim=str(ref.trim),
        omega_fit_nonlinear=zero_crossing_frequency(t, d_nl),
        omega_fit_frozen=zero_crossing_frequency(t, frozen),
        t=t,
        nonlinear=d_nl,
        frozen=frozen,
        along=along,
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--window", type=float, default=100.0, help="[s] (100-300)")
    ap.add_argument("--times", type=float, nargs="*", default=list(TIMES))
    ap.add_argument(
        "--trajectory", default=str(default_trajectory()), help="embedded name or CSV path"
    )
    args = ap.parse_args(argv)
    traj = load_trajectory(resolve_trajectory(args.trajectory))
    rb = RigidBody.default()
    t_all = np.asarray(traj.data["t"])
    head = "| t0 [s] | trim | state (d) | window [s] | frozen A: max err | along: max err "
    print(head + "| linearity | omega fit: nonlinear / frozen [rad/s] |")
    print("|---|---|---|---|---|---|---|---|")
    for t0 in args.times:
        i = int(np.argmin(np.abs(t_all - t0)))
        sample = {c: float(np.asarray(v)[i]) for c, v in traj.data.items()}
        for state in PERTURBATIONS:
            try:
                r = check(rb, sample, state, window=args.window)
            except RuntimeError as exc:  # a divergent mode leaves the linear range
                print(f"| {t0:.0f} | | {state} | {args.window:.0f} | not run: {exc} | | | |")
                continue
            print(
                f"| {r.t0:.0f} | {r.trim} | {state} ({r.size:g}) | {r.window:.0f} | "
                f"{r.error_frozen:.2e} | {r.error_along:.2e} | {r.linearity:.2e} | "
                f"{r.omega_fit_nonlinear:.4g} / {r.omega_fit_frozen:.4g} |",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
