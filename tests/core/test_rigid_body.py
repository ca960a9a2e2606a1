"""The 6-DOF rigid body (stability/rigid_body.py): its Jacobian against finite differences of the
nonlinear equations, the trimmed reference, the named modes from the eigenvectors."""

from __future__ import annotations

import numpy as np
import pytest

from reentry_gms.io.trajectory_file import load_trajectory
from reentry_gms.paths import config_dir
from reentry_gms.stability.rigid_body import N_STATES, STATE_NAMES, RigidBody
from reentry_gms.stability.sixdof_modes import SIXDOF_MODE_NAMES

TIMES = (300.0, 715.0, 1000.0, 1200.0, 1700.0)


@pytest.fixture(scope="module")
def traj():
    return load_trajectory(config_dir() / "trajectories" / "orbiter049_min_heat.csv")


@pytest.fixture(scope="module")
def rb():
    return RigidBody.default()


def sample_at(traj, t: float) -> dict[str, float]:
    i = int(np.argmin(np.abs(np.asarray(traj.data["t"]) - t)))
    return {k: float(np.asarray(v)[i]) for k, v in traj.data.items()}


def fd_jacobian(rb: RigidBody, ref) -> np.ndarray:
    """Central differences of the nonlinear rhs (full deck, model atmosphere), steps ~1e-5 of
    each state's scale: truncation O(h^2) ~ 1e-10, rounding ~ 1e-11 relative."""
    x0 = np.asarray(ref.x0)
    scale = np.array([x0[0], 1e-2, 1e3, 1e-2, 1e-2, 1e-2, 1e-3, 1e-3, 1e-3])
    a = np.zeros((N_STATES, N_STATES))
    for j in range(N_STATES):
        e = np.zeros(N_STATES)
        e[j] = 1e-5 * scale[j]
        a[:, j] = (rb.rhs(0.0, x0 + e, ref) - rb.rhs(0.0, x0 - e, ref)) / (2.0 * e[j])
    return a


def eigenvalue_condition(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues and their condition numbers 1/|l_i r_i| (unit left and right vectors): a
    perturbation dA moves eigenvalue i by at most about cond_i ||dA||_2 (first order)."""
    lam, right = np.linalg.eig(a)
    left = np.linalg.inv(right)
    rn = right / np.linalg.norm(right, axis=0)
    ln = left / np.linalg.norm(left, axis=1)[:, None]
    cond = 1.0 / np.abs(np.einsum("ij,ji->i", ln, rn))
    return lam, cond


@pytest.mark.parametrize("t", TIMES)
def test_jacobian_equals_finite_differences(traj, rb, t):
    lin = rb.linearise(sample_at(traj, t))
    a_fd = fd_jacobian(rb, lin.reference)
    scale = np.abs(lin.a).max()
    assert np.abs(a_fd - lin.a).max() <= 1e-8 * scale
    # eigenvalues: 1e-6 relative, or the first-order bound cond_i ||dA|| where a near-double
    # root makes the eigenvalue ill-conditioned (cond up to ~1e3 along this entry)
    lam, cond = eigenvalue_condition(lin.a)
    lam_fd = np.linalg.eigvals(a_fd)
    d_a = np.linalg.norm(a_fd - lin.a, 2)
    for k in range(N_STATES):
        err = np.abs(lam_fd - lam[k]).min()
        assert err <= max(1e-6 * abs(lam[k]), 4.0 * cond[k] * d_a), (t, k, lam[k], err)


@pytest.mark.parametrize("t", TIMES)
def test_reference_is_a_rotational_equilibrium(traj, rb, t):
    """alpha, beta, mu and the body rates are steady at the trimmed reference (the surfaces at
    their limits plus a constant moment when untrimmable); V, gamma, h move as the entry."""
    lin = rb.linearise(sample_at(traj, t))
    f = rb.rhs(0.0, np.asarray(lin.reference.x0), lin.reference)
    assert np.abs(f[3:6]).max() < 1e-12
    assert np.abs(f[6:]).max() < 1e-12
    assert str(lin.reference.trim) in ("trimmed", "untrimmable")
    if str(lin.reference.trim) == "trimmed":
        assert np.abs(lin.reference.moment_rcs).max() < 1e-6 * lin.reference.qbar


def test_every_eigenvalue_is_named_once(traj, rb):
    for t in TIMES:
        lin = rb.linearise(sample_at(traj, t))
        assert set(lin.modes) == set(SIXDOF_MODE_NAMES)
        assert all(lin.mode_of_eigenvalue)
        counts = {n: lin.mode_of_eigenvalue.count(n) for n in set(lin.mode_of_eigenvalue)}
        assert counts.get("short_period") == counts.get("phugoid") == 2
        assert counts.get("height") == 1
        assert len(STATE_NAMES) == N_STATES == len(lin.eigenvalues)
