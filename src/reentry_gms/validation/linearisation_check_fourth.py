"""The consistent fourth-order longitudinal model (stability/consistent.py) checked against the
nonlinear planar simulation of :mod:`reentry_gms.validation.linearisation_check` (Eqs. 4.1-4.6,
same GHAME aerodynamics as the model, trimmed by the control coefficient, flight path held by the
time-only normal force; the perturbed copies fly free: the time-only inputs drop out of the
perturbation equations).

Per window: one nominal and one copy with alpha + d (q raised so that alpha' is the nominal's);
the nonlinear perturbation x_nl(t) = (dV, dalpha, dtheta, dq) / d; the linear model x' = A(t) x
with A(t) = consistent.longitudinal_matrix on the NOMINAL run's states (every 0.25 s, linear in
time between), from x_nl(t0), by DOP853 (rtol 1e-10). Metrics: max |dalpha_nl/d - x_alpha| and
max |dV_nl/d - x_V| / max |dV_nl/d| over the window.

    python -m reentry_gms.validation.linearisation_check_fourth   # the table of docs/stability.md
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from reentry_gms.stability import consistent
from reentry_gms.stability.model import StabilityModel
from reentry_gms.validation.linearisation_check import (
    PlanarEntryModel,
    _trajectory_from_states,
)

WINDOWS: tuple[tuple[float, float], ...] = (
    (225.0, 300.0),
    (600.0, 300.0),
    (900.0, 200.0),
    (1200.0, 150.0),
    (1600.0, 150.0),
)
D_DEG = 0.01


@dataclass(frozen=True)
class FourthOrderWindow:
    """t [s]; nonlinear and linear perturbations (4, N) per unit d [m/s/rad, -, -, 1/s];
    alpha_max_error [-, relative to d]; speed_relative_error [-]; linearity [-]: max |dalpha/d|
    difference between d and 10 d."""

    t0: float
    duration: float
    t: np.ndarray
    nonlinear: np.ndarray
    linear: np.ndarray
    alpha_max_error: float
    alpha_rms_error: float
    speed_relative_error: float
    linearity: float

    def summary(self) -> dict[str, float]:
        return {
            "t0": self.t0,
            "duration": self.duration,
            "alpha_max_error": self.alpha_max_error,
            "alpha_rms_error": self.alpha_rms_error,
            "speed_relative_error": self.speed_relative_error,
            "linearity": self.linearity,
        }


def check_window(
    planar: PlanarEntryModel, t0: float, duration: float, d_deg: float = D_DEG
) -> FourthOrderWindow:
    """One window (module docstring); planar.model must be a ``model="consistent"`` model."""
    d = math.radians(d_deg)
    t, y, _ = planar.simulate(t0, duration, (d, 10.0 * d))
    V, gam, h, q, al, xi = y
    th = gam + al
    x_nl = np.stack([V[1] - V[0], al[1] - al[0], th[1] - th[0], q[1] - q[0]]) / d
    x_nl10 = np.stack([V[2] - V[0], al[2] - al[0], th[2] - th[0], q[2] - q[0]]) / (10.0 * d)
    Vn, hn = V[0], h[0]
    rho = planar.density(hn)
    nom = _trajectory_from_states(
        t, xi[0], Vn, gam[0], hn, al[0], planar.mach(Vn, hn), rho, planar.l
    )
    c = planar.model.coefficients(nom)
    lift = consistent.lift_acceleration(planar.model.vehicle, rho, Vn, c.aero.cl)
    a = consistent.longitudinal_matrix(c.longitudinal.derivatives, Vn, hn, gam[0], lift)
    flat = a.reshape(len(t), 16)

    def rhs(s, x):
        m = np.array([np.interp(s, t, flat[:, k]) for k in range(16)]).reshape(4, 4)
        return m @ x

    sol = solve_ivp(rhs, (t[0], t[-1]), x_nl[:, 0], method="DOP853", rtol=1e-10, t_eval=t)
    if not sol.success:
        raise RuntimeError(f"linear run failed at t0={t0}: {sol.message}")
    lin = sol.y
    err = np.abs(x_nl[1] - lin[1])
    v_scale = np.abs(x_nl[0]).max()
    return FourthOrderWindow(
        t0=float(t0),
        duration=float(duration),
        t=t,
        nonlinear=x_nl,
        linear=lin,
        alpha_max_error=float(err.max()),
        alpha_rms_error=float(np.sqrt(np.mean(err**2))),
        speed_relative_error=float(np.abs(x_nl[0] - lin[0]).max() / v_scale),
        linearity=float(np.abs(x_nl[1] - x_nl10[1]).max()),
    )


def run(windows: Sequence[tuple[float, float]] = WINDOWS) -> list[FourthOrderWindow]:
    from reentry_gms.io.trajectory_file import load_trajectory
    from reentry_gms.paths import default_trajectory

    planar = PlanarEntryModel(
        StabilityModel.default(model="consistent"), load_trajectory(default_trajectory())
    )
    return [check_window(planar, t0, T) for t0, T in windows]


def main() -> int:
    print("| window [s] | max err alpha | RMS err alpha | max err V (rel.) | linearity |")
    print("|---|---|---|---|---|")
    for w in run():
        s = w.summary()
        print(
            f"| {s['t0']:.0f}-{s['t0'] + s['duration']:.0f} | {s['alpha_max_error']:.2e} | "
            f"{s['alpha_rms_error']:.2e} | {s['speed_relative_error']:.2e} | "
            f"{s['linearity']:.1e} |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
