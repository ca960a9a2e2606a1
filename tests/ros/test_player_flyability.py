"""What the vehicle must do on the plan, as the real trajectory_player publishes it over DDS: each
FlightState carries GHAME's trim (elevon), the lift residual and whether the sample is flyable
(reason code and text), computed once per plan by the core (path_following.flyability with the
6-DOF trim); a plan made for another vehicle is a warning naming the first and worst samples and
a WARN status on /diagnostics, never a crash; shipped plans by name; the default plan."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.ros import suite
from tests.ros.harness import RosTestContext, new_domain_id

FLYABILITY = "trajectory_player: plan flyability"


def _play(name_param: list[str], t0: float, t1: float):
    """Play [t0, t1] at 5 Hz (x10) with the test's subscriber matched first; (states, diagnostic
    statuses by name, player output, exit code)."""
    domain_id = new_domain_id()
    ros = RosTestContext(domain_id)
    c = suite.collect(ros)
    player = suite.node(
        "trajectory_player", domain_id, *name_param, f"start_time:={t0}", f"end_time:={t1}",
        "real_time_factor:=10.0", "min_subscribers:=1", "exit_at_end:=true",
        "end_ack_timeout_s:=5.0", "diagnostics_period_s:=0.2",
    )  # fmt: skip
    n = int(round((t1 - t0) * 5)) + 1
    try:
        ok = ros.spin_until(lambda: len(c.states) >= n and FLYABILITY in c.diagnostics, 90)
        assert ok, player.output
        rc = player.wait(30)
        suite.spin_for(ros, 0.3)
        return c.states, c.diagnostics, player.output, rc
    finally:
        player.stop()
        ros.close()


def _values(status) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


@pytest.fixture(scope="module")
def rigid_body():
    from reentry_gms.stability.rigid_body import RigidBody

    return RigidBody.default()


def test_the_orbiter_plan_by_name_says_ghame_cannot_fly_it(rigid_body):
    """The defect: on the Orbiter's path at 1200 s GHAME at the Orbiter's alpha has a lift
    surplus and an elevon far beyond its limit; the cockpit's source said nothing of it."""
    from diagnostic_msgs.msg import DiagnosticStatus

    from reentry_gms.io.trajectory_file import load_trajectory, resolve_trajectory
    from reentry_gms.trajectory.path_following import ELEVON_LIMIT_BIT, LIFT_BIT, flyability

    states, diag, out, rc = _play(["trajectory_file:=orbiter049_min_heat"], 1195.0, 1205.0)
    assert rc == 0, out
    traj = load_trajectory(resolve_trajectory("orbiter049_min_heat"))
    fy = flyability(traj, rigid_body=rigid_body)
    times = np.array([s.mission_time for s in states])
    want = fy.at(traj.t, times)
    assert len(states) == 51
    for s, i in zip(states, range(len(states)), strict=True):
        assert not s.flyable
        assert s.unflyable_code & ELEVON_LIMIT_BIT and s.unflyable_code & LIFT_BIT
        assert s.unflyable_code == want.code[i]
        assert s.unflyable_reason == want.reasons[i]
        assert s.unflyable_reason.startswith("plan not flyable: elevon")
        assert "lift surplus" in s.unflyable_reason
        assert s.lift_residual == pytest.approx(want.lift_residual[i], rel=1e-12, abs=1e-12)
        assert s.lift_residual > 1.0  # [m/s^2] a surplus: GHAME's wing loading is a quarter
        assert s.elevon == pytest.approx(math.radians(-20.0), rel=1e-12)  # held at the limit
        assert s.elevon_needed == pytest.approx(want.elevon_needed[i], rel=1e-12)
        assert s.elevon_needed < math.radians(-40.0)
        fields = [s.elevon, s.elevon_needed, s.lift_residual, s.drag_residual]
        assert all(math.isfinite(x) for x in fields)
    # one warning line naming the first and worst samples beyond the tolerance
    doc = fy.summary(traj.t)
    warning = next(line for line in out.splitlines() if "GHAME cannot fly" in line)
    assert "WARN" in warning and "1966 of 1966 samples" in warning
    assert f"first t = {doc['first']['t']:.0f} s" in warning
    assert f"worst t = {doc['worst']['t']:.0f} s" in warning
    # /diagnostics: its own status, WARN, with the first and worst samples
    status = diag[FLYABILITY]
    assert status.level == DiagnosticStatus.WARN
    v = _values(status)
    assert float(v["first_lift_residual_t_s"]) == doc["first"]["t"]
    assert float(v["worst_lift_residual_t_s"]) == doc["worst"]["t"]
    assert float(v["worst_lift_residual_m_s2"]) == pytest.approx(
        doc["worst"]["lift_residual"], abs=1e-4
    )
    assert int(v["flyable"]) == 0 and int(v["untrimmable"]) == doc["untrimmable"]
    assert int(v["unflyable_states_published"]) == 51
    assert int(_values(diag["trajectory_player"])["unflyable_states_published"]) == 51


def test_the_default_plan_is_ghame_s_own_entry_and_flyable_where_it_trims(rigid_body):
    from diagnostic_msgs.msg import DiagnosticStatus

    from reentry_gms.paths import advisory_trajectory

    states, diag, out, rc = _play([], 1000.0, 1004.0)
    assert rc == 0, out
    assert f"playing {advisory_trajectory()}" in out
    assert "GHAME cannot fly" in out  # the near-vacuum start does not trim (6-DOF)
    assert diag[FLYABILITY].level == DiagnosticStatus.WARN
    assert int(_values(diag[FLYABILITY])["lift_beyond_tolerance"]) == 0
    for s in states:  # qbar ~ 10 kPa: trimmed, lift and drag as the path needs
        assert s.flyable and s.unflyable_code == 0 and s.unflyable_reason == ""
        assert abs(s.lift_residual) < 0.5 and abs(s.drag_residual) < 0.5
        assert math.radians(-20.0) <= s.elevon == s.elevon_needed <= math.radians(20.0)


def test_an_unknown_trajectory_name_is_one_line_and_exit_2():
    domain_id = new_domain_id()
    player = suite.node("trajectory_player", domain_id, "trajectory_file:=no_such_entry")
    try:
        assert player.wait(60) == 2
    finally:
        player.stop()
    assert "no_such_entry: no such file or shipped trajectory" in player.output
    assert "ghame_min_heat" in player.output and "Traceback" not in player.output
