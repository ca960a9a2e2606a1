"""The plan's flyability as the live player publishes it: GHAME's 6-DOF trim and lift residual
on each shipped path (path_following.flyability with the rigid body), between the plan's samples
(Flyability.at) and the warning line naming the first and worst samples."""

from __future__ import annotations

import numpy as np
import pytest

from reentry_gms.io.trajectory_file import load_trajectory, resolve_trajectory
from reentry_gms.paths import ADVISORY_TRAJECTORY, THESIS_TRAJECTORY, advisory_trajectory
from reentry_gms.trajectory.path_following import ELEVON_LIMIT_BIT, LIFT_BIT, flyability


@pytest.fixture(scope="module")
def rigid_body():
    from reentry_gms.stability.rigid_body import RigidBody

    return RigidBody.default()


@pytest.fixture(scope="module")
def orbiter(rigid_body):
    traj = load_trajectory(resolve_trajectory(THESIS_TRAJECTORY))
    return traj, flyability(traj, rigid_body=rigid_body)


def test_the_orbiter_path_at_1200_s_needs_an_elevon_beyond_its_limit_and_less_lift(orbiter):
    # the defect: GHAME at the Orbiter's alpha makes L/m 13.1 m/s^2 where the path needs ~8.6
    traj, fy = orbiter
    i = int(np.searchsorted(traj.t, 1200.0))
    assert not fy.flyable[i]
    assert fy.code[i] & ELEVON_LIMIT_BIT and fy.code[i] & LIFT_BIT
    assert np.degrees(fy.elevon[i]) == pytest.approx(-20.0, abs=1e-9)  # held at the limit
    assert np.degrees(fy.elevon_needed[i]) < -40.0
    assert 2.0 < fy.lift_residual[i] < 6.0  # a surplus, at the held elevon's CLDE increment
    assert fy.reasons[i].startswith("plan not flyable: elevon") and "lift surplus" in fy.reasons[i]
    assert fy.flyable.sum() == 0


def test_the_warning_names_the_first_and_worst_samples(orbiter):
    traj, fy = orbiter
    doc = fy.summary(traj.t)
    line = fy.warning(traj.t, "orbiter049_min_heat.csv")
    assert line.startswith("warning: orbiter049_min_heat.csv: GHAME cannot fly 1966 of 1966")
    first, worst = doc["first"], doc["worst"]
    assert f"first t = {first['t']:.0f} s ({first['lift_residual']:+.2f} m/s^2)" in line
    assert f"worst t = {worst['t']:.0f} s ({worst['lift_residual']:+.2f}" in line
    over = np.abs(fy.lift_residual) > fy.tolerance
    assert doc["first"]["t"] == traj.t[np.argmax(over)]
    assert abs(doc["worst"]["lift_residual"]) == np.max(np.abs(fy.lift_residual))


def test_between_samples_continuous_fields_interpolate_and_flags_combine(rigid_body):
    traj = load_trajectory(resolve_trajectory("ghame_orbiter049"))
    fy = flyability(traj, rigid_body=rigid_body)
    # the last untrimmable sample before the trimmed end of the entry
    edge = int(np.flatnonzero(fy.code & ELEVON_LIMIT_BIT)[-1])
    assert fy.flyable[edge + 1] or not fy.code[edge + 1] & ELEVON_LIMIT_BIT
    t = traj.t
    times = np.array([t[edge], 0.5 * (t[edge] + t[edge + 1]), t[edge + 1], t[-1] + 5.0])
    at = fy.at(t, times)
    assert at.code[0] == fy.code[edge] and at.code[2] == fy.code[edge + 1]
    assert at.code[1] == fy.code[edge] | fy.code[edge + 1] and not at.flyable[1]
    for field in ("elevon", "elevon_needed", "lift_residual", "drag_residual"):
        x = getattr(fy, field)
        mid = 0.5 * (x[edge] + x[edge + 1])
        assert getattr(at, field)[1] == pytest.approx(mid, rel=1e-12, abs=1e-15)
        assert getattr(at, field)[3] == x[-1]  # clipped to the plan's span
    assert at.reasons[1].startswith("plan not flyable: elevon")
    assert at.reasons[2] == fy.reasons[edge + 1]


def test_the_advisory_default_is_the_path_ghame_flies_trimmed(rigid_body):
    # where the aerodynamic moment can be trimmed at all (qbar >= 10 psf) every sample of the
    # default trims and its lift residual is within tolerance; the thesis keeps the Orbiter's
    assert advisory_trajectory().stem == ADVISORY_TRAJECTORY == "ghame_min_heat"
    assert THESIS_TRAJECTORY == "orbiter049_min_heat"
    traj = load_trajectory(advisory_trajectory())
    fy = flyability(traj, rigid_body=rigid_body)
    aero = traj.dynamic_pressure >= 479.0
    assert fy.flyable[aero].all()
    assert np.max(np.abs(fy.lift_residual)) < fy.tolerance
    assert fy.flyable.mean() > 0.8


def test_a_plan_the_six_dof_trim_cannot_handle_falls_back_to_the_point_mass(orbiter, rigid_body):
    # the loader accepts a Mach column of 0 (its speed/Mach check is for Mach >= 1); the 6-DOF
    # Jacobian is then not finite: the point mass's moment balance, said so, never a crash
    from reentry_gms.io.trajectory_file import Trajectory
    from reentry_gms.trajectory.path_following import plan_flyability

    traj, _ = orbiter
    data = {k: v.copy() for k, v in traj.data.items()}
    data["mach"][:] = 0.0
    fy, note = plan_flyability(Trajectory(data, traj.reference_length), rigid_body)
    assert note.startswith("the 6-DOF trim failed on this plan")
    assert np.isfinite(fy.lift_residual).all() and np.isfinite(fy.elevon_needed).all()
    fy6, note6 = plan_flyability(traj, rigid_body)
    assert note6 == "" and np.array_equal(fy6.code, flyability(traj, rigid_body=rigid_body).code)
