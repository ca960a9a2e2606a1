"""Monte Carlo dispersion: the dispersion file's validation, distribution sanity
(zero width = nominal exactly; a linear case has the analytic variance), reproducibility across
chunk sizes and subsets, the CLI's outputs. The Dask runs are in test_dispersion_dask.py."""

from __future__ import annotations

import json
import math

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml

from reentry_gms.cli import main
from reentry_gms.dispersion.config import DispersionFileError, combine, load_config
from reentry_gms.dispersion.run import run_dispersion
from reentry_gms.dispersion.sampling import draws
from reentry_gms.dispersion.summary import gms_percentiles
from reentry_gms.gms import second_order
from reentry_gms.io.trajectory_file import Trajectory, load_trajectory
from reentry_gms.paths import config_dir, default_trajectory
from reentry_gms.stability.model import StabilityModel

CONFIG = config_dir() / "dispersions" / "ghame_aero_mass.yaml"
AERO_BAND = config_dir() / "dispersions" / "ghame_aero_band.yaml"


@pytest.fixture(scope="module")
def model():
    return StabilityModel.default(model="consistent")  # the dispersion's default model


@pytest.fixture(scope="module")
def entry():
    return load_trajectory(default_trajectory())


@pytest.fixture(scope="module")
def short(entry):
    """Every 10th sample of the entry (197 samples): the same physics, 10x cheaper."""
    return Trajectory({k: v[::10].copy() for k, v in entry.data.items()}, entry.reference_length)


def _write(tmp_path, doc, name="d.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def _param(dist="normal", kind="multiplicative", **kw):
    return {"distribution": dist, "kind": kind, "source": "test", **kw}


# ---- validation ---------------------------------------------------------------------------
BAD = [
    ({"cl_beta_typo": _param(sd=0.1)}, "parameters.cl_beta_typo: unknown parameter"),
    ({"cl": _param(sd=-0.1)}, "parameters.cl.sd: must be >= 0"),
    ({"cl": _param("uniform", half_width=-1)}, "parameters.cl.half_width: must be >= 0"),
    ({"mass": _param(sd=0.01)}, "parameters.mass: can make mass non-positive (an untruncated"),
    ({"iyy": _param(sd=0.5, truncate_sd=3)}, "parameters.iyy: can make iyy non-positive"),
    ({"ixx": _param("uniform", half_width=1.0)}, "parameters.ixx: can make ixx non-positive"),
    ({"izz": _param(kind="additive", sd=1e9, truncate_sd=3)}, "parameters.izz: can make izz"),
    ({"cl": {**_param(sd=0.1), "source": ""}}, "parameters.cl.source: required"),
    ({"cl": {**_param(sd=0.1), "sigma": 1}}, "parameters.cl.sigma: unknown key"),
    ({"cl": _param("gamma", sd=0.1)}, "parameters.cl.distribution: must be one of"),
    ({"cg_x": _param(sd=0.1)}, "parameters.cg_x.kind: a CG shift [m] must be additive"),
    ({"cl": _param(sd="a lot")}, "parameters.cl.sd: not a number"),
]


@pytest.mark.parametrize("params, message", BAD, ids=[m.split(":")[1].strip() for _, m in BAD])
def test_bad_dispersion_file_is_one_line_naming_file_and_key_exit_2(
    tmp_path, capsys, params, message
):
    path = _write(tmp_path, {"parameters": params})
    code = main(
        ["dispersion", str(default_trajectory()), "--config", str(path), "--draws", "2"]
        + ["--out", str(tmp_path / "o"), "--workers", "0", "--no-progress"]
    )
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1, err
    assert str(path) in err and message in err, err
    assert not (tmp_path / "o").exists()


def test_bad_correlations_are_rejected(tmp_path, model):
    params = {"cl": _param(sd=0.1), "cd": _param(sd=0.1), "cm": _param(kind="additive", sd=0.01)}
    cases = [
        ([{"between": ["cl", "cd"], "rho": 1.5, "source": "t"}], "correlations[0].rho"),
        ([{"between": ["cl", "cm_q"], "rho": 0.5, "source": "t"}], "'cm_q' is not a parameter"),
        (
            [
                {"between": ["cl", "cd"], "rho": 0.9, "source": "t"},
                {"between": ["cd", "cm"], "rho": 0.9, "source": "t"},
                {"between": ["cl", "cm"], "rho": -0.9, "source": "t"},
            ],
            "not positive definite",
        ),
    ]
    for corr, message in cases:
        path = _write(tmp_path, {"parameters": params, "correlations": corr})
        with pytest.raises(Exception, match=message.replace("[", r"\[").replace("]", r"\]")):
            load_config(path, model.vehicle)


def test_the_shipped_file_loads_with_a_source_per_parameter(model):
    cfg = load_config(CONFIG, model.vehicle)
    assert len(cfg.parameters) >= 15
    assert all(p.source for p in cfg.parameters)
    assert {"mass", "ixx", "iyy", "izz", "cg_x", "cm_alpha", "cn_beta"} <= set(cfg.names)


# ---- distribution sanity ------------------------------------------------------------------
def test_zero_width_dispersion_gives_the_nominal_exactly(tmp_path, model, short):
    params = {n: _param(sd=0.0) for n in ("cl", "cd", "cl_alpha", "cm_q", "cn_beta", "cl_p")}
    params["iyy"] = _param(sd=0.0, truncate_sd=3)
    params["cg_x"] = _param(kind="additive", sd=0.0)
    params["cm_alpha"] = _param("uniform", kind="additive", half_width=0.0)
    cfg = load_config(_write(tmp_path, {"parameters": params}), model.vehicle)
    r = run_dispersion(short, cfg, 6, seed=3, chunk_size=4, workers=0, gms=True, keep_draws=True)
    nominal = model.analyze_batch(short)
    assert np.array_equal(r.p, np.broadcast_to(nominal.p.astype(np.float32), r.p.shape))
    i = int(np.nanargmin(nominal.p[0]))
    assert np.all(r.p_min == nominal.p[0, i]) and np.all(r.p_min_t == short.data["t"][i])
    for k, count in r.level3_count.items():
        assert np.array_equal(count, 6 * r.nominal_level3[k]), k
    for band in r.p_hist.percentiles((5, 50, 95)).values():  # all 6 draws in the nominal's bin
        ok = np.isfinite(nominal.p[0])
        assert np.all(np.abs(band[ok] - nominal.p[0][ok]) < r.p_hist.width)
    # and P per sample equals the per-sample evaluate() of the nominal model
    s = {c: float(v[40]) for c, v in short.data.items()}
    assert r.p[0, 40] == np.float32(model.evaluate(s).p)
    # the per-draw GMS solutions (--gms) are the nominal's, and so is their envelope; the
    # nominal is second_order's solution on the nominal's coefficients
    g = r.gms_grid
    assert g.all() and np.isfinite(r.nominal_gms).sum() > 20
    assert np.array_equal(
        r.gms_y, np.broadcast_to(r.nominal_gms.astype(np.float32), r.gms_y.shape), equal_nan=True
    )
    one = second_order(short.xi, nominal.omega1[0], nominal.omega0[0], 1.0, 0.0)
    assert np.array_equal(np.isfinite(r.nominal_gms), one.valid)
    assert np.nanmax(np.abs(r.nominal_gms - one.y)) <= 1e-12 * np.nanmax(np.abs(one.y))
    for band in gms_percentiles(r).values():
        assert np.array_equal(band, r.nominal_gms.astype(np.float32), equal_nan=True)


def test_linear_case_has_the_analytic_variance(tmp_path, model, short):
    """P = CL_a - CD - sigma Cm_a c/l (Eq. 4.29) is linear in additive CD and Cm_alpha changes:
    dP = -x_cd - b x_cma, b = sigma c/l; with correlation rho the variance is
    s1^2 + b^2 s2^2 + 2 b rho s1 s2 at every sample. Checked with 600 draws against the
    chi-square sampling error of a variance (relative sd sqrt(2/(N-1)) = 5.8 %, 4 sigma)."""
    s1, s2, rho, n = 0.01, 0.004, 0.6, 600
    doc = {
        "parameters": {
            "cd": _param(kind="additive", sd=s1),
            "cm_alpha": _param(kind="additive", sd=s2),
        },
        "correlations": [{"between": ["cd", "cm_alpha"], "rho": rho, "source": "test"}],
    }
    cfg = load_config(_write(tmp_path, doc), model.vehicle)
    r = run_dispersion(short, cfg, n, seed=11, chunk_size=100, workers=0, keep_draws=True)
    veh = model.vehicle
    b = veh.sigma * veh.chord / veh.length
    var = s1**2 + b**2 * s2**2 + 2 * b * rho * s1 * s2
    p = r.p.astype(float)
    dp = p - r.nominal_p[None, :]
    # exactly linear per draw: dP = -x1 - b x2 (float32 storage of P: 1e-7)
    expected = -r.values[:, [0]] - b * r.values[:, [1]]
    assert np.max(np.abs(dp - expected)) < 2e-6
    rel = np.var(dp, axis=0, ddof=1) / var - 1.0
    assert np.all(np.abs(rel) < 4 * math.sqrt(2 / (n - 1))), (rel.min(), rel.max())
    assert abs(np.mean(dp)) < 4 * math.sqrt(var / n)
    # the sample correlation of the two draws is the stated rho (Fisher z, 4 sigma)
    z = np.arctanh(np.corrcoef(r.values.T)[0, 1]) - np.arctanh(rho)
    assert abs(z) < 4 / math.sqrt(n - 3)


def test_uniform_and_truncated_normal_stay_in_their_support(tmp_path, model):
    doc = {
        "parameters": {
            "cl": _param("uniform", half_width=0.2, mean=0.05),
            "mass": _param(sd=0.1, truncate_sd=2),
        }
    }
    cfg = load_config(_write(tmp_path, doc), model.vehicle)
    x = draws(cfg, 5, range(4000)).values
    assert x[:, 0].min() >= -0.15 and x[:, 0].max() <= 0.25
    assert abs(x[:, 0].mean() - 0.05) < 0.01 and abs(x[:, 0].std() - 0.4 / math.sqrt(12)) < 0.01
    assert x[:, 1].min() >= -0.2 and x[:, 1].max() <= 0.2
    # truncated N(0, 0.1) at 2 sd: sd = 0.1 sqrt(1 - 2 phi(2) / (Phi(2) - Phi(-2))) = 0.0880
    assert abs(x[:, 1].std() - 0.0880) < 0.004


# ---- reproducibility ------------------------------------------------------------------------
def test_draws_depend_only_on_seed_and_index(model):
    cfg = load_config(CONFIG, model.vehicle)
    mach = np.array([5.0, 25.0])
    full = draws(cfg, 42, range(30), mach)
    part = draws(cfg, 42, [29, 3, 17], mach)
    assert np.array_equal(part.values, full.values[[29, 3, 17]])
    for name, f in part.perturbation.factor.items():
        assert np.array_equal(f, np.asarray(full.perturbation.factor[name])[[29, 3, 17]])
    assert not np.array_equal(draws(cfg, 43, range(30), mach).values, full.values)
    # cn_beta's magnitude grows x1.5 from Mach 6 to 24 (scale_vs_mach): per-sample factors
    cnb = full.perturbation.factor["cn_beta"]
    assert cnb.shape == (30, 2) and np.allclose(cnb[:, 1] - 1, 1.5 * (cnb[:, 0] - 1) / 1.0)


def test_results_are_identical_whatever_the_chunk_size(model, short):
    cfg = load_config(CONFIG, model.vehicle)
    a = run_dispersion(short, cfg, 23, seed=7, chunk_size=23, workers=0, gms=True, keep_draws=True)
    b = run_dispersion(short, cfg, 23, seed=7, chunk_size=4, workers=0, gms=True, keep_draws=True)
    c = run_dispersion(short, cfg, 23, seed=7, chunk_size=1, workers=0, gms=True, keep_draws=True)
    assert np.nanstd(a.gms_y[:, -1]) > 0  # the draws' GMS solutions differ
    for other in (b, c):
        assert np.array_equal(a.p, other.p, equal_nan=True)
        assert np.array_equal(a.p_hist.counts, other.p_hist.counts)
        assert np.array_equal(a.gms_y, other.gms_y, equal_nan=True)
        assert np.array_equal(a.p_min, other.p_min) and np.array_equal(a.values, other.values)
        for k in a.level3_count:
            assert np.array_equal(a.level3_count[k], other.level3_count[k])
            assert np.array_equal(a.level3_fraction[k], other.level3_fraction[k])


# ---- several files combined --------------------------------------------------------------
def test_combined_files_apply_each_change_after_the_previous_one(tmp_path, model):
    """cd in both files: file A multiplicative, file B additive -> cd (1 + xA) + xB; the
    reverse order -> (cd + xB) (1 + xA); each file's parameters keep their own streams."""
    a = load_config(
        _write(tmp_path, {"parameters": {"cd": _param("uniform", half_width=0.1)}}, "a.yaml"),
        model.vehicle,
    )
    b_doc = {
        "parameters": {
            "cd": _param(kind="additive", sd=0.01),
            "cm": _param(kind="additive", sd=0.002),
        },
        "correlations": [{"between": ["cd", "cm"], "rho": -0.5, "source": "t"}],
    }
    b = load_config(_write(tmp_path, b_doc, "b.yaml"), model.vehicle)
    ab, ba = combine([a, b], model.vehicle), combine([b, a], model.vehicle)
    assert ab.names == ("cd@a", "cd@b", "cm")
    assert ba.names == ("cd@b", "cm", "cd@a")
    assert np.array_equal(ab.correlation, [[1, 0, 0], [0, 1, -0.5], [0, -0.5, 1]])
    assert ab.source == f"{a.source} + {b.source}"
    d = draws(ab, 3, range(200))
    xa, xb = d.values[:, 0], d.values[:, 1]
    assert np.array_equal(d.perturbation.factor["cd"], 1 + xa)
    assert np.array_equal(d.perturbation.offset["cd"], xb)
    r = draws(ba, 3, range(200))
    xb, xa = r.values[:, 0], r.values[:, 2]
    assert np.array_equal(r.perturbation.factor["cd"], 1 + xa)
    assert np.array_equal(r.perturbation.offset["cd"], xb * (1 + xa))
    # a file combined with itself: two independent draws of the same parameter
    twice = draws(combine([a, a], model.vehicle), 3, range(2000)).values
    assert twice.shape == (2000, 2) and abs(np.corrcoef(twice.T)[0, 1]) < 4 / math.sqrt(2000)


def test_combined_files_that_together_reach_a_non_positive_mass_are_refused(tmp_path, model):
    m = model.vehicle.mass
    half = {"mass": _param("uniform", kind="additive", half_width=0.6 * m)}
    a = load_config(_write(tmp_path, {"parameters": half}, "a.yaml"), model.vehicle)
    b = load_config(_write(tmp_path, {"parameters": half}, "b.yaml"), model.vehicle)
    with pytest.raises(DispersionFileError, match=r"a\.yaml \+ .*b\.yaml: parameters\.mass: can"):
        combine([a, b], model.vehicle)


def test_the_aero_band_and_the_mass_property_files_combine(model, short):
    """The shipped files together: the method band after the wind-tunnel-to-flight
    magnitudes. The first file's draws are those of the file alone (its normals come first in
    each draw's stream); P is close to additive in the two files' changes (Eq. 4.29 is linear
    in CL_alpha, CD and Cm_alpha), so with independent files the variances of P add: checked
    at the median over the entry with 200 draws (sampling sd of a variance 10 %; 30 %)."""
    one = [load_config(f, model.vehicle) for f in (CONFIG, AERO_BAND)]
    both = combine(one, model.vehicle)
    assert len(both.names) == len(set(both.names)) == sum(len(c.names) for c in one)
    assert "cm_alpha@ghame_aero_band" in both.names and "mass" in both.names
    var = {}
    for name, cfg in (("mass", one[0]), ("band", one[1]), ("both", both)):
        r = run_dispersion(short, cfg, 200, seed=4, chunk_size=100, workers=0, keep_draws=True)
        var[name] = np.var(r.p.astype(float), axis=0, ddof=1)
        if name == "mass":
            first = r.values
        if name == "both":
            assert np.array_equal(r.values[:, : len(one[0].names)], first)
    ratio = np.nanmedian(var["both"] / (var["mass"] + var["band"]))
    assert 0.7 < ratio < 1.3, ratio


# ---- the command ----------------------------------------------------------------------------
def test_cli_writes_summary_parquet_and_figures(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(
        ["dispersion", str(default_trajectory()), "--config", str(CONFIG), "--draws", "40"]
        + ["--out", str(out), "--workers", "0", "--seed", "5", "--chunk", "20", "--no-progress"]
        + ["--gms"]
    )
    assert code == 0, capsys.readouterr().err
    doc = json.loads((out / "summary.json").read_text())
    assert doc["draws"] == 40 and doc["seed"] == 5
    pct = doc["p_percentiles"]
    p5, p50, p95 = (np.array(pct[k], dtype=float) for k in ("p5", "p50", "p95"))
    assert np.all(p5 <= p50) and np.all(p50 <= p95) and np.nanmax(p95 - p5) > 0.01
    assert doc["p_min"]["n"] == 40 and doc["p_min"]["p5"] <= doc["p_min"]["p95"]
    prob = doc["probability_level3_or_worse"]
    assert len(prob["dutch_roll"]) == len(pct["t_s"])
    assert prob["max"]["dutch_roll"] == 1.0  # Level 3 at every sample nominally (docs)
    sens = doc["sensitivity"]["p_min"]
    assert sens[0]["parameter"] in ("cm_alpha", "cg_x", "cl_alpha", "iyy")  # P's own terms
    assert sens[0]["significant"]
    table = pq.read_table(out / "draws.parquet")
    assert table.num_rows == 40 and "x_cm_alpha" in table.column_names
    assert table.column("draw").to_pylist() == list(range(40))
    # the client kept histograms of P, not the draws (--keep-draws not given)
    assert pct["method"]["name"] == "per-sample histogram" and pct["method"]["bin_width"] == 0.002
    assert not (out / "p_draws.npy").exists()
    for f in ("p_band.png", "p_min.png", "level3_probability.png", "gms_envelope.png"):
        assert (out / f).stat().st_size > 10_000
    # --gms: the envelope of the draws' alpha-mode GMS solutions
    env = doc["gms_alpha"]
    g5, g50, g95 = (np.array(env[k], dtype=float) for k in ("p5", "p50", "p95"))
    ok = np.isfinite(g5)
    assert ok.sum() > 100 and np.all(g5[ok] <= g50[ok]) and np.all(g50[ok] <= g95[ok])
    assert np.nanmax(g95 - g5) > 0.01 and max(env["valid_draws"]) == 40
    assert env["nominal"][0] == 1.0 and len(env["t_s"]) == len(env["nominal"]) == g5.size
    y = np.load(out / "gms_draws.npy")
    assert y.shape == (40, g5.size) and y.dtype == np.float32
    frac = table.column("gms_valid_fraction").to_numpy()
    assert np.allclose(frac, np.isfinite(y).mean(axis=1))


def test_cli_combines_repeated_config_files(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(
        ["dispersion", str(default_trajectory()), "--config", str(CONFIG)]
        + ["--config", str(AERO_BAND), "--draws", "6", "--out", str(out), "--workers", "0"]
        + ["--no-progress", "--keep-draws"]
    )
    assert code == 0, capsys.readouterr().err
    doc = json.loads((out / "summary.json").read_text())
    assert doc["config"] == f"{CONFIG} + {AERO_BAND}"
    names = [p["name"] for p in doc["parameters"]]
    assert "cm_alpha@ghame_aero_mass" in names and "cm_alpha@ghame_aero_band" in names
    assert {p["parameter"] for p in doc["parameters"] if p["name"].startswith("cm_alpha")} == {
        "cm_alpha"
    }
    assert "x_cm_alpha@ghame_aero_band" in pq.read_table(out / "draws.parquet").column_names
    # --keep-draws: every draw's P, and the percentiles are the exact ones
    assert np.load(out / "p_draws.npy").shape == (6, len(doc["p_percentiles"]["t_s"]))
    assert doc["p_percentiles"]["method"]["name"].startswith("exact")
