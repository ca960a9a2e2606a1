"""model: thesis (reproduction, equal to the outputs captured before the consistent model)
and model: consistent (actual qbar, trim, V^2/r, Ixz, CAP one way): the thesis model's measured
defects reproduced, the consistent roots equal to the eigenvalues of its own state matrices."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from reentry_gms.io.trajectory_file import Trajectory, load_trajectory
from reentry_gms.paths import config_dir
from reentry_gms.stability import consistent
from reentry_gms.stability import handling_qualities as hq
from reentry_gms.stability.ghame_aero import GhameAero
from reentry_gms.stability.model import StabilityModel
from reentry_gms.stability.modes import MODE_NAMES

GOLDEN = json.loads(
    (config_dir().parent / "tests" / "data" / "stability_thesis_golden.json").read_text()
)


@pytest.fixture(scope="module")
def traj():
    full = load_trajectory(config_dir() / "trajectories" / "orbiter049_min_heat.csv")
    idx = np.asarray(GOLDEN["index"])
    return Trajectory({k: np.asarray(v)[idx] for k, v in full.data.items()}, full.reference_length)


@pytest.fixture(scope="module")
def thesis(traj):
    return StabilityModel.default(model="thesis").analyze(traj)


@pytest.fixture(scope="module")
def cons(traj):
    return StabilityModel.default(model="consistent").analyze(traj)


@pytest.fixture(scope="module")
def cons_thesis_aero(traj):
    """The consistent equations on the thesis' deck (isolates the equations from the aero)."""
    base = StabilityModel.default()
    m = StabilityModel(base.vehicle, base.aero, base.spec, model="consistent")
    return m.analyze(traj)


def _rated_everywhere(**kw) -> StabilityModel:
    """The thesis model as printed, rating every sample as the thesis does (Sec. 7.2): the
    outputs captured before the consistent model had no handling-quality applicability limit."""
    base = StabilityModel.default(model="thesis", **kw)
    return StabilityModel(base.vehicle, base.aero, hq.rating_everywhere(base.spec), **kw)


def _outputs(a):
    c = a.coefficients
    out = {k: getattr(a, k) for k in ("p", "p_damping", "omega1", "omega0", "n_alpha")}
    out["overall_level"] = a.overall_level
    out["lon_w"], out["lat_w"] = c.longitudinal.w, c.lateral.w
    for mode in MODE_NAMES:
        out[f"{mode}_level"] = a.mode_array(mode, "level")
        r = a.mode_roots(mode).ravel()
        out[f"{mode}_roots"] = np.stack([r.real, r.imag], axis=-1)
    out["sp_cap"] = [r.modes["short_period"].criteria.get("cap", math.nan) for r in a.results]
    return out


@pytest.mark.parametrize(
    "name,kw",
    [("default", {}), ("dp_trim", {"force_scale": "dynamic_pressure", "a6_cm": "trim"})],
)
def test_thesis_model_equals_outputs_before_issue_11(traj, name, kw):
    a = _rated_everywhere(**kw).analyze(traj)
    gold = GOLDEN[name]
    for key, val in _outputs(a).items():
        np.testing.assert_allclose(
            np.asarray(val, dtype=float),
            np.asarray(gold[key], dtype=float),
            rtol=1e-12,
            atol=0,
            err_msg=key,
            equal_nan=True,
        )
    for key, vals in gold["derivatives"].items():
        ours = [r.derivatives[key] for r in a.results]
        np.testing.assert_allclose(ours, vals, rtol=1e-12, atol=0, err_msg=key)


@pytest.mark.parametrize(
    "name,kw",
    [("default", {}), ("dp_trim", {"force_scale": "dynamic_pressure", "a6_cm": "trim"})],
)
def test_thesis_model_levels_only_in_aerodynamic_flight(traj, name, kw):
    # the same Levels as the captured outputs where qbar >= 10 psf; below it none (reaction control)
    a = StabilityModel.default(model="thesis", **kw).analyze(traj)
    gold = GOLDEN[name]
    qbar = 0.5 * traj.data["density"] * traj.data["speed"] ** 2
    aero_flight = qbar >= 10.0 * 47.880258980
    assert 0 < aero_flight.sum() < len(qbar)
    for mode in MODE_NAMES:
        lv = a.mode_array(mode, "level")
        assert (lv[~aero_flight] == 0).all(), mode
        np.testing.assert_array_equal(
            lv[aero_flight], np.asarray(gold[f"{mode}_level"])[aero_flight]
        )
    assert (a.overall_level[~aero_flight] == 0).all()
    np.testing.assert_array_equal(
        a.overall_level[aero_flight], np.asarray(gold["overall_level"])[aero_flight]
    )


def test_consistent_roots_are_eigenvalues_of_its_state_matrices(traj, cons):
    c = cons.coefficients
    ld, latd = c.longitudinal.derivatives, c.lateral.derivatives
    x = traj.data
    lift = consistent.lift_acceleration(cons.model.vehicle, x["density"], x["speed"], c.aero.cl)
    a_lon = consistent.longitudinal_matrix(
        ld, x["speed"], x["altitude"], x["flight_path_angle"], lift
    )
    a_lat = consistent.lateral_matrix(latd)
    for a, roots in ((a_lon, c.longitudinal.roots), (a_lat, c.lateral.roots)):
        eig = np.linalg.eigvals(a)
        for i in range(len(roots)):
            e, r = np.sort_complex(eig[i]), np.sort_complex(roots[i])
            scale = np.abs(e).max()
            assert np.abs(e - r).max() <= 1e-7 * scale, (i, e, r)


def test_cap_computed_one_way(traj, cons):
    # CAP = omega_n^2 / (n/alpha), omega_n of the model's own short-period roots, n/alpha =
    # qbar S CL_alpha / (m g0) with the ACTUAL qbar (recomputed here from the raw inputs)
    m = cons.model
    x = traj.data
    aero = cons.coefficients.aero
    qbar = 0.5 * x["density"] * x["speed"] ** 2
    n_alpha = qbar * m.vehicle.reference_area * aero.cl_alpha / (m.vehicle.mass * consistent.G0)
    for i, r in enumerate(cons.results):
        sp = r.modes["short_period"]
        assert r.n_alpha == pytest.approx(n_alpha[i], rel=1e-12)
        if sp.kind == "oscillatory":
            assert sp.criteria["cap"] == pytest.approx(sp.omega_n**2 / n_alpha[i], rel=1e-12)


def test_issue_cap_mixes_scalings_in_the_thesis(thesis, cons_thesis_aero):
    # issue: CAP 11.5 at entry (omega from the 1-g M_alpha, n/alpha from the actual qbar) against a
    # consistent 0.0032 (same deck); spurious Level-1 CAP verdicts 67..786 s in the thesis model
    cap_t = thesis.results[0].modes["short_period"].criteria["cap"]
    cap_c = cons_thesis_aero.results[0].modes["short_period"].criteria["cap"]
    assert cap_t == pytest.approx(11.07, rel=0.05)
    # ours 0.0048 (the issue's 0.0032 is 0.634 |Cm_a|/CL_a, the -M_alpha approximation of
    # omega_n^2; the quartic's short-period root at qbar = 0.5 Pa also holds M_q and the path terms)
    assert 0.002 < cap_c < 0.008

    # measured on the full entry: CAP Level 1 321-718 s, Level 2 52-784 s in the thesis model
    def good(a):
        return [
            r.t for r in a.results if r.modes["short_period"].criteria.get("cap_level") in (1, 2)
        ]

    assert good(thesis) and 45 <= min(good(thesis)) <= 70 and 770 <= max(good(thesis)) <= 800
    assert not good(cons_thesis_aero)


def test_issue_one_g_scaling_early_in_the_entry(thesis, cons_thesis_aero):
    # issue: early in the entry the 1-g short-period frequency is ~60x the actual-qbar one and the
    # roll time constant ~6000x shorter
    wt = thesis.results[0].modes["short_period"].omega_n
    wc = cons_thesis_aero.results[0].modes["short_period"].omega_n
    assert 40 < wt / wc < 80
    tt = thesis.results[0].modes["roll"].time_constant
    tc = cons_thesis_aero.results[0].modes["roll"].time_constant
    assert 3000 < tc / tt < 10000


def test_issue_v2_over_r_relief_at_entry(traj):
    # issue: g - V^2/R = 0.08 m/s^2 against g = 9.45 at entry
    from reentry_gms.stability.longitudinal import EARTH_RADIUS, gravity

    g = float(gravity(traj.data["altitude"][0]))
    relief = g - traj.data["speed"][0] ** 2 / (EARTH_RADIUS + traj.data["altitude"][0])
    assert g == pytest.approx(9.45, abs=0.01)
    assert relief == pytest.approx(0.08, abs=0.02)


def test_issue_trimmed_cm_makes_the_phugoid_level_1(traj):
    # issue: the phugoid Level depends on the untrimmed deck Cm in A.6; trimmed, Level 1 everywhere
    # (rated at every sample, as the thesis does)
    deck = _rated_everywhere().analyze(traj)
    trim = _rated_everywhere(a6_cm="trim").analyze(traj)
    assert (deck.mode_array("phugoid", "level") >= 3).mean() > 0.9
    assert (trim.mode_array("phugoid", "level") == 1).all()


def test_issue_ixz_moves_the_lateral_roots(traj):
    # issue: Ixz/Ixx = 0.32; roll and spiral roots move 14-18 %, the dutch-roll real part 32-34 %.
    # Ours (consistent equations, thesis deck), median over the entry: roll 9.8 % (3-31 %),
    # spiral 9.4 % (3-42 %), dutch-roll real part 30 % (9-41 %)
    base = StabilityModel.default()
    v = base.vehicle
    assert v.ixz / v.ixx == pytest.approx(0.32, abs=0.005)
    m = StabilityModel(base.vehicle, base.aero, base.spec, model="consistent")
    a = m.analyze(traj)
    import dataclasses

    m0 = StabilityModel(dataclasses.replace(v, ixz=0.0), base.aero, base.spec, model="consistent")
    a0 = m0.analyze(traj)
    for mode, lo, hi in (("roll", 0.05, 0.2), ("spiral", 0.05, 0.2)):
        k, k0 = a.mode_array(mode, "omega_n"), a0.mode_array(mode, "omega_n")
        ok = np.isfinite(k) & np.isfinite(k0)
        move = np.median(np.abs(k[ok] / k0[ok] - 1))
        assert lo < move < hi, (mode, move)
    zw = a.mode_array("dutch_roll", "zeta_omega_n")
    zw0 = a0.mode_array("dutch_roll", "zeta_omega_n")
    move = np.median(np.abs(zw / zw0 - 1))
    assert 0.2 < move < 0.45, move


def test_thesis_p_jumps_at_the_table_edge_consistent_does_not():
    # issue: P jumps by about 0.06 at the 21 deg table edge in the thesis model (spline slope vs
    # fit slope); the extended deck is C2 there, so P is continuous
    eps = 1e-6
    a = np.radians(21.0) + np.array([-eps, eps])
    rows = {
        "t": np.zeros(2),
        "xi": np.zeros(2),
        "altitude": np.full(2, 70_000.0),
        "speed": np.full(2, 6500.0),
        "flight_path_angle": np.full(2, -0.01),
        "alpha": a,
        "mach": np.full(2, 22.0),
        "density": np.full(2, 1e-4),
    }
    tr = Trajectory(rows, 71.14032)
    pt = StabilityModel.default().analyze(tr).p
    pc = StabilityModel.default(model="consistent").analyze(tr).p
    assert abs(pt[1] - pt[0]) > 0.02
    assert abs(pc[1] - pc[0]) < 1e-5


def test_consistent_records_its_choices(cons):
    assert cons.model.model_name == "consistent"
    assert cons.model.force_scale == "dynamic_pressure" and cons.model.a6_cm == "trim"
    assert "newtonian" in cons.model.aero_method
    assert cons.aero_outside_validity.dtype == bool


def test_consistent_vectorised_equals_per_sample(traj, cons):
    m = cons.model
    for i in (0, 60, 150, 280):
        s = {k: float(v[i]) for k, v in traj.data.items()}
        r = m.evaluate(s)
        assert r.p == pytest.approx(cons.p[i], rel=1e-12)
        for mode in MODE_NAMES:
            assert r.modes[mode].level == cons.results[i].modes[mode].level
            np.testing.assert_allclose(
                r.modes[mode].roots, cons.results[i].modes[mode].roots, rtol=1e-9
            )


def test_thesis_aero_in_consistent_model_uses_fits():
    m = StabilityModel(*_parts(), model="consistent")
    assert isinstance(m.aero, GhameAero)


def _parts():
    b = StabilityModel.default()
    return b.vehicle, b.aero, b.spec


def test_model_comparison_section_and_band(tmp_path):
    from reentry_gms.analysis import model_comparison

    full = load_trajectory(config_dir() / "trajectories" / "orbiter049_min_heat.csv")
    tr = full.window(0.0, 60.0)
    comp = model_comparison.compare(tr)
    lo, hi = comp.p_band()
    assert (lo <= comp.consistent.p + 1e-15).all() and (comp.consistent.p <= hi + 1e-15).all()
    assert np.nanmax(hi - lo) > 0  # the aero variants differ at alpha 45 deg
    text = model_comparison.section(comp)
    assert "thesis vs consistent" in text and "consistent: prandtl_meyer_lee" in text
    saved = []
    model_comparison.figures(comp, lambda fig, name: saved.append(name))
    assert saved == ["model_comparison_p.png", "model_comparison_roots_levels.png"]
    s = model_comparison.summary(comp)
    assert s["thesis"]["model"] == "thesis" and s["consistent"]["primary"]["model"] == "consistent"


def test_consistent_batch_path_equals_analyze(traj, cons):
    # the dispersion path (analyze_batch, array-at-a-time) runs the consistent equations too
    b = cons.model.analyze_batch(traj)
    np.testing.assert_allclose(b.p[0], cons.p, rtol=1e-12)
    for mode in MODE_NAMES:
        np.testing.assert_array_equal(b.levels[mode][0], cons.mode_array(mode, "level"))
    np.testing.assert_array_equal(b.overall_level[0], cons.overall_level)


@pytest.mark.parametrize("seam", ["alpha21", "mach24"])
def test_p_is_c1_across_the_seams(seam):
    # P (which holds the alpha slopes) C1 across alpha = 21 deg and Mach 24 in
    # the consistent model, by finite differences on both sides of the seam
    eps = 1e-4
    offs = np.array([-2 * eps, -eps, eps, 2 * eps])
    n = offs.size
    if seam == "alpha21":
        alpha, mach = np.radians(21.0 + offs), np.full(n, 22.0)
    else:
        alpha, mach = np.full(n, np.radians(40.0)), 24.0 + offs
    rows = {
        "t": np.zeros(n),
        "xi": np.zeros(n),
        "altitude": np.full(n, 70_000.0),
        "speed": np.full(n, 6500.0),
        "flight_path_angle": np.full(n, -0.01),
        "alpha": alpha,
        "mach": mach,
        "density": np.full(n, 1e-4),
    }
    p = StabilityModel.default(model="consistent").analyze(Trajectory(rows, 71.14032)).p
    left, right = (p[1] - p[0]) / eps, (p[3] - p[2]) / eps
    assert abs(p[2] - (p[1] + 2 * eps * left)) < 1e-7 * abs(p[1])  # no jump
    assert abs(right - left) < 1e-3 * max(abs(left), 1e-2)  # no kink
