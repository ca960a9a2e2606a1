"""model: sixdof in StabilityModel and the CLI: the issue's findings 1-4 reproduced against the
old 4-state model, trim flagged and counted, no Level where untrimmed, bad vehicle files."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from reentry_gms.cli import main
from reentry_gms.io.trajectory_file import Trajectory, load_trajectory
from reentry_gms.paths import config_dir
from reentry_gms.stability.longitudinal import gravity
from reentry_gms.stability.model import StabilityModel
from reentry_gms.stability.modes import MODE_NAMES
from reentry_gms.stability.rigid_body import ControlTables, RigidBody


@pytest.fixture(scope="module")
def traj():
    return load_trajectory(config_dir() / "trajectories" / "orbiter049_min_heat.csv")


@pytest.fixture(scope="module")
def sixdof():
    return StabilityModel.default(model="sixdof")


@pytest.fixture(scope="module")
def consistent():
    return StabilityModel.default(model="consistent")


def sample_at(traj, t: float) -> dict[str, float]:
    i = int(np.argmin(np.abs(np.asarray(traj.data["t"]) - t)))
    return {k: float(np.asarray(v)[i]) for k, v in traj.data.items()}


def test_phugoid_has_the_altitude_state(traj, sixdof, consistent):
    """Finding 2: with h a state the density gradient sets the phugoid, omega_n =
    sqrt(L cos(mu)/(m H) + 2 (g/V)^2) (H = -1/(d ln rho/dh)); measured: 0.4 % at 1700 s, 2.0 % at
    1800 s (the approximation neglects the drag and Mach terms); the 4-state model is ~10x low."""
    for t in (1700.0, 1800.0):
        s = sample_at(traj, t)
        r = sixdof.evaluate(s)
        assert r.sixdof.trim == "trimmed"
        rb = sixdof.rigid_body
        lin = rb.linearise(s)
        ref = lin.reference
        cl = rb.deck(np.array([s["alpha"]]), np.array([s["mach"]]))
        lift = ref.qbar * rb.vehicle.reference_area / rb.vehicle.mass
        lift *= float(cl["cl"][0] + cl["CLDE"][0] * ref.controls[0])
        g, v = float(gravity(s["altitude"])), s["speed"]
        approx = math.sqrt(lift * math.cos(s["bank"]) * -ref.dlnrho_dh + 2.0 * (g / v) ** 2)
        assert r.modes["phugoid"].omega_n == pytest.approx(approx, rel=0.03)
        assert consistent.evaluate(s).modes["phugoid"].omega_n < 0.2 * approx


def test_bank_couples_longitudinal_and_lateral(traj, sixdof):
    """Finding 3: L cos(mu) in the path equation: the banked reference's phugoid differs from the
    wings-level one by more than 5 % at 1200 s (bank -45 deg), and lateral states participate in
    the longitudinal modes."""
    s = sample_at(traj, 1200.0)
    assert abs(math.degrees(s["bank"])) > 40.0
    rb = sixdof.rigid_body
    banked, level = rb.linearise(s), rb.linearise(dict(s, bank=0.0))
    w_b, w_l = banked.modes["phugoid"].omega_n, level.modes["phugoid"].omega_n
    assert abs(w_b / w_l - 1.0) > 0.05
    ph = [i for i, n in enumerate(banked.mode_of_eigenvalue) if n == "phugoid"]
    lateral = banked.participation[[4, 5, 6, 8]][:, ph].sum(axis=0)
    assert (lateral > 1e-3).all()
    ph_level = [i for i, n in enumerate(level.mode_of_eigenvalue) if n == "phugoid"]
    assert (level.participation[[4, 5, 6, 8]][:, ph_level].sum(axis=0) < 1e-9).all()


def test_trim_is_modelled_and_untrimmable_samples_are_not_rated(traj, sixdof):
    """Finding 4: the elevon trims Cm (with its CL increment) where it can within +-20 deg; the
    rest is flagged, counted and gets no Level (the reason: untrimmable in aerodynamic flight,
    the reaction-control regime below the spec's dynamic pressure, where the trim is moot)."""
    sub = Trajectory({k: np.asarray(v)[::15] for k, v in traj.data.items()}, traj.reference_length)
    a = sixdof.analyze(sub)
    trims = [r.sixdof.trim for r in a.results]
    assert "trimmed" in trims and "untrimmable" in trims
    for r in a.results:
        if r.sixdof.trim == "trimmed":
            assert abs(r.sixdof.controls_needed[0]) <= math.radians(20.0)
            assert r.sixdof.controls == pytest.approx(r.sixdof.controls_needed, abs=1e-12)
        else:
            assert r.overall_level == 0
            assert all(r.modes[m].level == 0 for m in MODE_NAMES)
            assert not r.hq_assessed
            if r.dynamic_pressure >= 478.8:
                assert "untrimmable" in r.hq_reason
                assert all("untrimmable" in r.modes[m].reason for m in MODE_NAMES)
            else:
                assert "reaction-control regime" in r.hq_reason
            assert abs(r.sixdof.controls[0]) == pytest.approx(math.radians(20.0))
            assert r.sixdof.trim_reason.startswith("untrimmable: delta_e")


def test_a_deck_without_cmde_reports_trim_impossible(tmp_path, traj, sixdof):
    doc = json.loads((config_dir() / "aero" / "ghame_aero_tables.json").read_text())
    del doc["tables"]["CMDE"]
    deck = tmp_path / "deck.json"
    deck.write_text(json.dumps(doc))
    rb = RigidBody(sixdof.vehicle, sixdof.aero, ControlTables(deck))
    lin = rb.linearise(sample_at(traj, 1700.0))
    assert str(lin.reference.trim) == "impossible"
    assert "CMDE" in lin.reference.trim_reason[0]
    assert lin.reference.controls[0] == 0.0
    assert np.isfinite(lin.eigenvalues).all()


def test_evaluate_equals_analyze(traj, sixdof):
    sub = Trajectory({k: np.asarray(v)[::97] for k, v in traj.data.items()}, traj.reference_length)
    a = sixdof.analyze(sub)
    for i, r in enumerate(a.results):
        e = sixdof.evaluate({k: float(np.asarray(v)[i]) for k, v in sub.data.items()})
        assert e.valid == r.valid
        for m in MODE_NAMES:
            np.testing.assert_allclose(e.modes[m].roots, r.modes[m].roots, rtol=1e-9, atol=1e-12)
            assert e.modes[m].level == r.modes[m].level
        assert e.p == pytest.approx(r.p, rel=1e-12)


def test_analyze_names_and_modes_every_state_as_evaluate(traj, sixdof):
    """analyze() names the eigenvalues array-at-a-time (sixdof_modes.identify_names) and
    builds the figures from the names; evaluate() runs identify() on one state: on every sample
    of the entry the same names, kinds, roots, separations, turning-point flags and Levels."""
    a = sixdof.analyze(traj)
    checked = 0
    for i, r in enumerate(a.results):
        e = sixdof.evaluate({k: float(np.asarray(v)[i]) for k, v in traj.data.items()})
        assert e.valid == r.valid, i
        if not e.valid:
            continue
        checked += 1
        # one state and the array path form the Jacobian with different roundings: the
        # eigenvalues agree to rounding of the spectrum's scale (measured 4e-15 1/s of 0.13),
        # LAPACK may list them in another order (at 1309 s), each under the same name
        ev, rv = np.array(e.sixdof.eigenvalues), np.array(r.sixdof.eigenvalues)
        scale = 1e-10 * np.abs(ev).max()
        match = np.abs(ev[:, None] - rv[None, :]).argmin(axis=1)
        np.testing.assert_allclose(ev, rv[match], rtol=0, atol=scale)
        names = [r.sixdof.mode_of_eigenvalue[j] for j in match]
        assert list(e.sixdof.mode_of_eigenvalue) == names, i
        for m in MODE_NAMES:
            em, rm = e.modes[m], r.modes[m]
            assert (em.kind, em.level, em.near_turning_point) == (rm.kind, rm.level,
                    rm.near_turning_point), (i, m)  # fmt: skip
            np.testing.assert_allclose(em.roots, rm.roots, rtol=0, atol=scale)
            assert em.separation == pytest.approx(rm.separation, rel=1e-6, abs=1e-9)
        assert e.turning_point == r.turning_point, i
    assert checked > 0.9 * len(a.results)


def test_missing_bank_is_a_reason_not_a_crash(traj, sixdof):
    s = sample_at(traj, 1700.0)
    del s["bank"]
    r = sixdof.evaluate(s)
    assert not r.valid and "missing field 'bank'" in r.reasons


def _vehicle_file(tmp_path, **inertia) -> str:
    src = (config_dir() / "vehicles" / "ghame.yaml").read_text()
    deck = (config_dir() / "aero" / "ghame_aero_tables.json").resolve()
    lines = []
    for line in src.splitlines():
        key = line.strip().split(":")[0]
        if key in inertia:
            if inertia[key] is not None:
                lines.append(f"  {key}: {inertia[key]}")
            continue
        if line.strip().startswith("deck:"):
            line = f"  deck: {deck}"
        lines.append(line)
    path = tmp_path / "vehicle.yaml"
    path.write_text("\n".join(lines) + "\n")
    return str(path)


@pytest.mark.parametrize(
    ("inertia", "field"),
    [({"ixz": None}, "inertia_slug_ft2.ixz"), ({"ixz": "4.0e6"}, "inertia_slug_ft2.ixz")],
)
def test_bad_inertia_exit_2(tmp_path, synthetic_trajectory_csv, capsys, inertia, field):
    """A vehicle file without Ixz, or with a tensor that is not positive definite (Ixx Izz <
    Ixz^2): one line naming the file and the field, exit code 2."""
    vehicle = _vehicle_file(tmp_path, **inertia)
    code = main(
        [
            "analyze",
            str(synthetic_trajectory_csv),
            "--out",
            str(tmp_path / "o"),
            "--vehicle",
            vehicle,
        ]
    )
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1
    assert "vehicle.yaml" in err and field in err


def test_report_section_has_the_sixdof_column(traj):
    from reentry_gms.analysis import model_comparison

    comp = model_comparison.compare(traj.window(1650.0, 1700.0))
    text = model_comparison.section(comp)
    assert "sixdof (6-DOF Jacobian)" in text and "untrimmable, no Level" in text
    s = model_comparison.summary(comp)
    assert s["sixdof"]["model"] == "sixdof"
    assert 0.0 <= s["sixdof"]["untrimmable_share"] < 1.0


def test_analyze_defaults_to_sixdof(synthetic_trajectory_csv, tmp_path):
    assert main(["analyze", str(synthetic_trajectory_csv), "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "summary.json").read_text())
    assert doc["model"]["model"] == "sixdof"
    assert sum(doc["trim"].values()) == doc["valid_samples"]
    header = (tmp_path / "stability.csv").read_text().splitlines()
    assert any(line.startswith("# model: sixdof") for line in header)


@pytest.mark.parametrize(
    "change",
    [{"density": 0.0}, {"bank": float("nan")}, {"bank": "x"}, {"speed": 1e-3}, {"density": 10.0}],
)
def test_hostile_states_give_a_reason_or_finite_roots(traj, sixdof, change):
    r = sixdof.evaluate(dict(sample_at(traj, 1700.0), **change))
    if not r.valid:
        assert r.reasons and r.modes == {}
        return
    assert all(np.isfinite(z) for m in r.modes.values() for z in m.roots)
    assert all(np.isfinite(z) for z in r.sixdof.eigenvalues)
    if r.sixdof.trim != "trimmed":
        assert r.overall_level == 0


@pytest.mark.parametrize("name", ["thesis", "consistent", "sixdof"])
def test_p_along_equals_analyze(traj, name):
    """The predictor's P-only path gives analyze()'s P and validity (every model)."""
    sub = Trajectory({k: np.asarray(v)[::25] for k, v in traj.data.items()}, traj.reference_length)
    model = StabilityModel.default(model=name)
    a, pa = model.analyze(sub), model.p_along(sub)
    np.testing.assert_array_equal(pa.valid, a.valid)
    np.testing.assert_array_equal(pa.p[a.valid], a.p[a.valid])


def test_a_few_states_take_the_per_state_paths_with_the_array_paths_numbers(
    traj, sixdof, monkeypatch
):
    """Batches of at most FEW_STATES build the coefficients state by state and of at most
    FEW_NAMED_STATES name the eigenvalues with identify() per state (cheaper than the array
    paths' fixed cost): the same coefficients to rounding and the same names and Levels as the
    same states inside a long batch."""
    import reentry_gms.stability.model as model_module
    from reentry_gms.stability.model import FEW_NAMED_STATES
    from reentry_gms.stability.rigid_body import FEW_STATES

    rb = sixdof.rigid_body
    calls = {"column": 0, "identify": 0}
    column, identify = rb._surface_column, model_module.identify_sixdof

    def count(key, f):
        def counted(*a, **k):
            calls[key] += 1
            return f(*a, **k)

        return counted

    monkeypatch.setattr(rb, "_surface_column", count("column", column))
    monkeypatch.setattr(model_module, "identify_sixdof", count("identify", identify))
    rows = np.flatnonzero(np.asarray(traj.data["t"]) >= 600.0)[:40]
    alpha, mach = (np.asarray(traj.data[k])[rows] for k in ("alpha", "mach"))
    long = rb.coefficient_matrix(alpha, mach)
    assert calls["column"] == 0  # 40 states: the array path
    for n in (2, FEW_STATES):
        few = rb.coefficient_matrix(alpha[:n], mach[:n])
        np.testing.assert_allclose(few, long[:, :n], rtol=1e-12, atol=1e-15)
    assert calls["column"] == 2 + FEW_STATES
    data = {k: np.asarray(v)[rows] for k, v in traj.data.items()}
    batch = sixdof.analyze(Trajectory(data, traj.reference_length)).results
    assert calls["identify"] == 0
    n = FEW_NAMED_STATES
    few = sixdof.analyze(
        Trajectory({k: v[:n] for k, v in data.items()}, traj.reference_length)
    ).results
    assert calls["identify"] == n
    for a, b in zip(few, batch[:n], strict=True):
        assert a.valid and b.valid
        assert a.sixdof.mode_of_eigenvalue == b.sixdof.mode_of_eigenvalue
        assert {m: r.level for m, r in a.modes.items()} == {m: r.level for m, r in b.modes.items()}
        assert a.p == pytest.approx(b.p, rel=1e-12)
