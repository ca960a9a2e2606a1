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
    # rounding: 1e-11 rad/s (rad/s^2) is 1e-8 of the reference rates (~1e-3 rad/s)
    assert np.abs(f[3:6]).max() < 1e-11
    assert np.abs(f[6:]).max() < 1e-11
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


def _r2t(a: float) -> np.ndarray:
    """R2(a)^T: body components -> stability axes (C_BS = R2(alpha))."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def stability_axis_rhs(rb: RigidBody, ref):
    """The same vehicle written in stability axes (x along the velocity's projection on the
    plane of symmetry): rates w_s = R^T w_b, inertia J_s = R^T J R, moments M_s = R^T M_b, and
    Euler's equation in the frame S, which turns with w - alpha' y relative to the air:
    J_s w_s' = M_s - (w_s - alpha' e_y) x J_s w_s - (dJ_s/dalpha) alpha' w_s."""
    from reentry_gms.stability.rigid_body import PY, forces, inertia_tensor

    j_b = inertia_tensor(rb.vehicle)
    ctl = tuple(float(c) for c in np.ravel(ref.controls))
    m_rcs = np.ravel(ref.moment_rcs)
    atm = rb._atmosphere_scalar(ref)[0]

    def f(_t, xs):
        alpha = xs[3]
        rt = _r2t(alpha)
        w_s = xs[6:]
        x = np.concatenate([xs[:6], rt.T @ w_s])
        base = rb.rhs(0.0, x, ref)  # translational and attitude kinematics (frame-free)
        alpha_dot = base[3]
        fr = forces(tuple(x), ctl, rb.deck_scalar, atm, rb.vehicle, PY)
        m_s = rt @ (np.asarray(fr.moment) + m_rcs)
        j_s = rt @ j_b @ rt.T
        h = 1e-7
        dj = (
            _r2t(alpha + h) @ j_b @ _r2t(alpha + h).T - _r2t(alpha - h) @ j_b @ _r2t(alpha - h).T
        ) / (2 * h)
        w_frame = w_s - alpha_dot * np.array([0.0, 1.0, 0.0])
        rhs = m_s - np.cross(w_frame, j_s @ w_s) - dj @ w_s * alpha_dot
        return np.concatenate([base[:6], np.linalg.solve(j_s, rhs)])

    return f


@pytest.mark.parametrize("t", (1000.0, 1200.0, 1700.0))
def test_eigenvalues_do_not_depend_on_the_axes(traj, rb, t):
    """Body axes (rigid_body.py) and stability axes (rotated rates, inertia and moments, Euler's
    equation in the turning frame) give the same eigenvalues: 1e-6 relative or the condition
    bound (finite-difference Jacobians of both). The issue's defect, body-axis inertia or
    moments with stability-axis rates, fails this test (checked by editing either line)."""
    lin = rb.linearise(sample_at(traj, t))
    ref = lin.reference
    x0 = np.asarray(ref.x0)
    xs0 = np.concatenate([x0[:6], _r2t(x0[3]) @ x0[6:]])
    f = stability_axis_rhs(rb, ref)
    assert np.abs(f(0.0, xs0)[3:]).max() < 1e-10  # the same equilibrium
    scale = np.array([x0[0], 1e-2, 1e3, 1e-2, 1e-2, 1e-2, 1e-3, 1e-3, 1e-3])
    a_s = np.zeros((N_STATES, N_STATES))
    for j in range(N_STATES):
        e = np.zeros(N_STATES)
        e[j] = 1e-5 * scale[j]
        a_s[:, j] = (f(0.0, xs0 + e) - f(0.0, xs0 - e)) / (2.0 * e[j])
    lam, cond = eigenvalue_condition(lin.a)
    lam_s = np.linalg.eigvals(a_s)
    # a_s ~ T A T^-1 (+ FD error): the eigenvalues move by at most cond * ||dA|| of the FD error
    d_a = 1e-8 * np.abs(lin.a).max() * N_STATES
    for k in range(N_STATES):
        err = np.abs(lam_s - lam[k]).min()
        assert err <= max(1e-6 * abs(lam[k]), 4.0 * cond[k] * d_a), (t, k, lam[k], err)
    # and the rates really are different numbers in the two axes (alpha 21-45 deg)
    assert np.abs(xs0[6:] - x0[6:]).max() > 0.1 * np.abs(x0[6:]).max()


@pytest.mark.parametrize("t", (715.0, 1200.0, 1700.0))
def test_mirror_bank_gives_the_same_eigenvalues(traj, rb, t):
    """GHAME is symmetric about its x-z plane: banked left or right, the same eigenvalues, and
    the lateral trim controls change sign (the elevon does not)."""
    s = sample_at(traj, t)
    a, b = rb.linearise(s), rb.linearise(dict(s, bank=-s["bank"]))
    for lam in a.eigenvalues:
        assert np.abs(b.eigenvalues - lam).min() <= 1e-9 * abs(lam)
    ca, cb = np.asarray(a.reference.controls), np.asarray(b.reference.controls)
    assert cb[0] == pytest.approx(ca[0], rel=1e-12)
    np.testing.assert_allclose(cb[1:], -ca[1:], rtol=1e-9)
