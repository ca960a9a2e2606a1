"""GHAME on another vehicle's path: the demand, the flyability check, path following, and the
embedded ghame_orbiter049 trajectory flown through the 3-DOF (trajectory/path_following.py)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from reentry_gms.io.trajectory_file import load_trajectory
from reentry_gms.paths import config_dir
from reentry_gms.trajectory.ghame_point_mass import GhamePointMass
from reentry_gms.trajectory.orbiter_aero import OrbiterModel
from reentry_gms.trajectory.path_following import (
    ELEVON_LIMIT_BIT,
    RESIDUAL_TOLERANCE,
    flyability,
    follow_path,
    path_demand,
    resimulate_path,
)

TRAJ = config_dir() / "trajectories"


@pytest.fixture(scope="module")
def model():
    return GhamePointMass()


@pytest.fixture(scope="module")
def orbiter():
    return load_trajectory(TRAJ / "orbiter049_min_heat.csv")


def test_demand_of_the_orbiter_path_is_the_orbiter_s_own_lift_and_drag(orbiter):
    # the path was flown by Betts' Orbiter: the demand must equal its forces (1 s differences)
    d = path_demand(orbiter)
    veh = OrbiterModel()
    lift, drag = veh.forces(
        orbiter.dynamic_pressure * 2 / orbiter.speed**2, orbiter.speed, orbiter.alpha
    )
    i = slice(5, -5)
    np.testing.assert_allclose(d.drag[i], (drag / veh.mass)[i], atol=2e-3 * drag.max() / veh.mass)
    np.testing.assert_allclose(d.lift[i], (lift / veh.mass)[i], atol=2e-3 * lift.max() / veh.mass)


def test_the_issue_s_finding_at_1200_s_the_orbiter_path_is_not_ghame_s(orbiter, model):
    # at the Orbiter's alpha GHAME makes L/m = 13.1 m/s^2 where the path needs ~6.1
    # (vertical); and no elevon within +-20 deg holds its Cm
    fy = flyability(orbiter, model)
    i = int(np.searchsorted(orbiter.t, 1200.0))
    d = path_demand(orbiter)
    lift = fy.lift_residual[i] + d.lift[i]
    assert lift == pytest.approx(12.5, abs=0.4)  # the issue's 13.1 was on the deck linear in Mach
    assert d.lift_vertical[i] == pytest.approx(6.1, abs=0.2)
    assert not fy.flyable[i] and fy.code[i] & ELEVON_LIMIT_BIT
    assert "plan not flyable" in fy.reasons[i] and "lift surplus" in fy.reasons[i]
    s = fy.summary(orbiter.t)
    assert s["flyable"] == 0 and s["lift_beyond_tolerance"] > 1000
    assert s["first"]["t"] < s["worst"]["t"] or s["first"]["t"] == s["worst"]["t"]


def test_trim_agrees_with_the_six_dof_trim(orbiter, model):
    from reentry_gms.stability.rigid_body import RigidBody

    rb = RigidBody.default()
    sub = orbiter.window(1700.0, 1760.0)
    ref = rb.reference(sub.data)
    tc = model.trimmed(sub.alpha, sub.mach)
    np.testing.assert_allclose(tc.elevon_needed, ref.controls_needed[:, 0], rtol=4e-2, atol=2e-4)


def test_follow_path_reproduces_the_demanded_forces_on_a_subsample(orbiter, model):
    sub = orbiter.window(1000.0, 1800.0)
    pf = follow_path(sub, model)
    d = path_demand(sub)
    mach = sub.speed / model.speed_of_sound(sub.altitude)
    tc = model.trimmed(pf.alpha, mach)
    qs_m = sub.dynamic_pressure * model.reference_area / model.mass
    ok = np.abs(pf.cos_bank_needed) <= 1
    assert ok.mean() > 0.95
    np.testing.assert_allclose((tc.cd * qs_m)[ok], d.drag[ok], rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(
        (tc.cl * qs_m * np.cos(pf.bank))[ok], d.lift_vertical[ok], rtol=1e-8, atol=1e-8
    )
    # the elevon is the trim's: trimmable where |needed| <= 20 deg, and only after ~1480 s
    trimmable = (pf.flags.code & ELEVON_LIMIT_BIT) == 0
    assert np.array_equal(trimmable, np.abs(pf.flags.elevon_needed) <= math.radians(20) + 1e-12)
    assert not trimmable[sub.t < 1400].any() and trimmable[sub.t > 1500].all()


def test_embedded_ghame_orbiter049_is_flown_and_stated(orbiter, model):
    flown = load_trajectory(TRAJ / "ghame_orbiter049.csv")
    info = json.loads((TRAJ / "ghame_orbiter049.json").read_text())
    assert "elevon" in flown.data and "lift_residual" in flown.data
    # the file is GHAME's own trajectory: its forces are its demand except where stated
    fy = flyability(flown, model)
    np.testing.assert_allclose(fy.lift_residual, flown.lift_residual, atol=1e-4)  # 10 digits
    bad = np.abs(fy.lift_residual) > RESIDUAL_TOLERANCE
    assert flown.t[bad].min() >= info["lift_deficit_spans_s"][0][0] - 10
    assert info["trimmable_fraction"] == pytest.approx(
        np.mean(fy.code & ELEVON_LIMIT_BIT == 0), abs=0.01
    )
    # open loop it stays near the Orbiter's V, gamma, h until the lift runs out near the end
    # (measured: 201 m, 32 m/s, 0.08 deg before 1840 s; 93 m, 7 m/s up to 1000 s)
    i = flown.t < 1840
    assert np.max(np.abs(flown.altitude[i] - orbiter.altitude[i])) < 300.0
    assert np.max(np.abs(flown.speed[i] - orbiter.speed[i])) < 40.0
    assert (
        np.max(np.abs(flown.flight_path_angle[i] - orbiter.flight_path_angle[i]))
        < 0.2 * math.pi / 180
    )
    err = info["resimulation_final_error_vs_path"]
    assert abs(err["altitude_m"]) < 500 and abs(err["speed_m_s"]) < 30


def test_resimulation_of_a_window_follows_the_path(orbiter, model):
    sub = orbiter.window(1500.0, 1800.0)  # trimmable, lift enough: the path is flown
    pf = follow_path(sub, model)
    rs = resimulate_path(sub, pf, model)
    assert abs(rs.final_error["altitude_m"]) < 20.0
    assert abs(rs.final_error["speed_m_s"]) < 0.5
    assert abs(rs.final_error["flight_path_angle_rad"]) < 1e-3


def test_check_warns_on_a_plan_for_another_vehicle_and_does_not_fail(capsys):
    from reentry_gms.cli import main

    assert main(["trajectory", "check", "orbiter049_min_heat", "--vehicle", "ghame"]) == 0
    err = capsys.readouterr().err
    # measured on the C2 deck with C2 control surfaces (1913 s and 1704 with bilinear controls)
    assert "warning:" in err and "first t = 876 s" in err and "worst t = 1911 s" in err
    assert "1699 untrimmable" in err


def test_an_unknown_trajectory_name_is_one_line_exit_2(capsys):
    from reentry_gms.cli import main

    assert main(["trajectory", "check", "no_such_path"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "known: " in err[0] and "ghame_orbiter049" in err[0]


def test_ghame_min_heat_is_flown_trimmed_and_resimulates():
    # the shipped GHAME minimum-heat entry: trimmable at every sample, constraints held, and
    # its controls flown through the 3-DOF with GHAME's trimmed aero reach its final state
    from reentry_gms.trajectory.dynamics import predict, track_ranges
    from reentry_gms.units import FT, NMI

    tr = load_trajectory(TRAJ / "ghame_min_heat.csv")
    fy = flyability(tr)
    # enforced at the collocation nodes; between them (1 s samples) up to 0.15 deg over
    assert np.abs(fy.elevon_needed).max() <= math.radians(20.5)
    info = json.loads((TRAJ / "ghame_min_heat.json").read_text())
    margin = info["solver"]["path_constraint_margin"]
    assert margin["load_factor"] <= 1e-6 and margin["elevon_over_limit"] <= 1e-6  # at the nodes
    assert tr.load_factor.max() <= 3.01  # between the nodes (docs: 3.003)
    assert tr.altitude[-1] == pytest.approx(100_000 * FT, abs=1.0)
    d, c = track_ranges(tr.latitude[-1], tr.longitude[-1], 0.0, 0.0, tr.heading[0])
    assert d / NMI == pytest.approx(5400, abs=0.5) and c / NMI == pytest.approx(1100, abs=0.5)
    state = {k: tr.data[k][0] for k in tr.data}
    flown = predict(
        state,
        tr.duration,
        1.0,
        lambda t: float(np.interp(t, tr.t, tr.alpha)),
        lambda t: float(np.interp(t, tr.t, tr.bank)),
        vehicle=GhamePointMass(),
        rtol=1e-9,
    )
    n = min(len(flown), len(tr)) - 1
    assert abs(flown.altitude[n] - tr.altitude[n]) < 500.0
    assert abs(flown.speed[n] - tr.speed[n]) < 5.0


@pytest.mark.parametrize(
    ("edit", "key"),
    [
        (("model: ghame_trimmed", "model: ghame_untrimmed"), "vehicle.model"),
        (("mass: 120000 lb", "mass: 130000 lb"), "vehicle.mass"),
    ],
)
def test_a_bad_ghame_problem_names_the_key(tmp_path, edit, key):
    from reentry_gms.trajectory.problems import ProblemFileError, load_problem

    text = (TRAJ / "ghame_min_heat.yaml").read_text().replace(*edit)
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    with pytest.raises(ProblemFileError, match=f"key '{key}'"):
        load_problem(bad)


def test_elevon_margin_is_refused_for_the_orbiter(tmp_path):
    from reentry_gms.trajectory.problems import ProblemFileError, load_problem

    text = (
        (TRAJ / "orbiter049_min_heat.yaml")
        .read_text()
        .replace("  load_factor_max: 3 g", "  load_factor_max: 3 g\n  elevon_margin: 1 deg")
    )
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    with pytest.raises(ProblemFileError, match="path_constraints.elevon_margin"):
        load_problem(bad)


def test_analyze_takes_a_shipped_trajectory_by_name(tmp_path, capsys):
    from reentry_gms.cli import main

    out = tmp_path / "out"
    assert main(["analyze", "ghame_orbiter049", "--model", "thesis", "--out", str(out)]) == 0
    doc = json.loads((out / "summary.json").read_text())
    assert doc["trajectory"].endswith("ghame_orbiter049.csv")
    fly = doc["flyability_ghame"]
    sidecar = json.loads((TRAJ / "ghame_orbiter049.json").read_text())  # written by ghame_on_path
    stated = sidecar["flyability_of_the_flown_file"]
    assert fly["samples"] == 1966 and fly["untrimmable"] == stated["untrimmable"]
    assert "warning:" in capsys.readouterr().err


def test_mesh_warm_start_must_be_coarser_than_the_mesh(tmp_path):
    from reentry_gms.trajectory.problems import ProblemFileError, load_problem

    assert load_problem("ghame_min_heat").mesh_warm_start == 80
    text = (TRAJ / "ghame_min_heat.yaml").read_text().replace("warm_start: 80", "warm_start: 160")
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    with pytest.raises(ProblemFileError, match="key 'mesh.warm_start'"):
        load_problem(bad)


def test_the_docs_path_table_is_the_script_s():
    # docs/trajectory.md's side-by-side table is generated (commands/path_tables.py): no drift
    from reentry_gms.commands.path_tables import path_rows

    docs = (config_dir().parent / "docs" / "trajectory.md").read_text()
    for row in path_rows():
        assert row in docs, row


def test_flyability_with_the_six_dof_trim_flags_what_model_sixdof_flags(model):
    from reentry_gms.stability.rigid_body import RigidBody

    rb = RigidBody.default()
    tr = load_trajectory(TRAJ / "ghame_min_heat.csv").window(200.0, 1400.0)
    fy6 = flyability(tr, model, rigid_body=rb)
    ref = rb.reference(tr.data)
    assert np.array_equal((fy6.code & ELEVON_LIMIT_BIT) == 0, ref.trim == "trimmed")
    aero = tr.dynamic_pressure >= 479.0
    assert ((fy6.code & ELEVON_LIMIT_BIT) == 0)[aero].all()  # trimmed wherever qbar >= 10 psf
    fy = flyability(tr, model)
    # where both trim, the lift residuals differ only by CLDE x the elevon difference
    both = ((fy.code | fy6.code) & ELEVON_LIMIT_BIT) == 0
    assert np.max(np.abs(fy6.lift_residual - fy.lift_residual)[both]) < 0.05


@pytest.mark.slow
def test_the_docs_mode_table_is_the_script_s_and_overall_covers_every_mode():
    # nine analyses (~1 min): the per-mode table in docs/trajectory.md is generated, and no
    # mode is Level 3 or worse longer than the overall verdict (overall = the worst mode)
    from reentry_gms.commands.path_tables import PATHS, _analysis, mode_rows
    from reentry_gms.stability.model import MODE_NAMES, MODELS

    docs = (config_dir().parent / "docs" / "trajectory.md").read_text()
    for row in mode_rows():
        assert row in docs, row
    for name in PATHS:
        for m in MODELS:
            _, a = _analysis(name, m)
            overall = a.overall_level >= 3
            for mode in MODE_NAMES:
                assert not np.any((a.mode_array(mode, "level") >= 3) & ~overall), (name, m, mode)
