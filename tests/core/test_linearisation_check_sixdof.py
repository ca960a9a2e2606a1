"""The 6-DOF Jacobian against the nonlinear 6-DOF simulation (solve_ivp, DOP853, rtol 1e-11):
one reference time, small alpha and beta perturbations (the full table: docs/stability.md)."""

from __future__ import annotations

import numpy as np
import pytest

from reentry_gms.io.trajectory_file import load_trajectory, resolve_trajectory
from reentry_gms.paths import default_trajectory
from reentry_gms.stability.rigid_body import RigidBody
from reentry_gms.validation.linearisation_check_sixdof import check


@pytest.fixture(scope="module")
def sample():
    traj = load_trajectory(default_trajectory())
    i = int(np.argmin(np.abs(np.asarray(traj.data["t"]) - 1700.0)))
    return {c: float(np.asarray(v)[i]) for c, v in traj.data.items()}


@pytest.fixture(scope="module")
def rb():
    return RigidBody.default()


@pytest.mark.parametrize("state", ["alpha", "beta"])
def test_linear_model_predicts_the_nonlinear_response(rb, sample, state):
    r = check(rb, sample, state, window=30.0, n_out=301)
    assert r.trim == "trimmed"
    # the Jacobian along the simulated path: error within the response's own nonlinearity
    # (d vs 10 d differ by r.linearity ~ 10x the nonlinearity at d)
    assert r.error_along < 2e-3
    assert r.error_along < 0.3 * r.linearity
    # the frozen model: the short-period (alpha) / dutch-roll (beta) frequency within 7 %; the
    # GHAME climbs away from the Orbiter's path (gamma' = +3.4e-3 rad/s here), so the mean
    # frequency over 30 s falls below the reference's (measured: 3.8 % alpha, 5.5 % beta)
    assert r.omega_fit_frozen == pytest.approx(r.omega_fit_nonlinear, rel=0.07)


def test_frozen_model_holds_over_ten_seconds(rb, sample):
    r = check(rb, sample, "alpha", window=10.0, n_out=201)
    # measured 1.3 % with the C2 deck (0.9 % with the deck linear in Mach); a 10 % error in one
    # entry of A gives 14 % (below)
    assert r.error_frozen < 2e-2


def test_a_wrong_jacobian_is_detected(rb, sample, monkeypatch):
    """The check can fail: a 10 % error in the pitch stiffness entry of A makes the frozen
    prediction miss the 10 s response by far more than its tolerance."""
    lin = rb.linearise(sample)
    a = lin.a.copy()
    a[7, 3] *= 1.1
    original = rb.linearise

    def wrong(s):
        out = original(s)
        object.__setattr__(out, "a", a)
        return out

    monkeypatch.setattr(rb, "linearise", wrong)
    r = check(rb, sample, "alpha", window=10.0, n_out=201)
    assert r.error_frozen > 3e-2


def test_linear_model_predicts_a_200_s_window_on_a_flyable_path(rb):
    """On GHAME's own entry (ghame_min_heat: trimmed, an equilibrium of the path) the Jacobian
    integrated along the simulated reference predicts the nonlinear alpha response over 200 s
    (measured 9.9e-4 of the response, a tenth of its d-vs-10 d nonlinearity 8.8e-3); the frozen
    exp(A t) does not hold that long on an entry (measured 0.30: the air thins and thickens)."""
    traj = load_trajectory(resolve_trajectory("ghame_min_heat"))
    i = int(np.argmin(np.abs(np.asarray(traj.data["t"]) - 1500.0)))
    s = {c: float(np.asarray(v)[i]) for c, v in traj.data.items()}
    r = check(rb, s, "alpha", window=200.0, n_out=201)
    assert r.trim == "trimmed"
    assert r.error_along < 5e-3 and r.error_along < 0.3 * r.linearity
    assert r.error_frozen > 10 * r.error_along  # the time variation is what matters over 200 s
