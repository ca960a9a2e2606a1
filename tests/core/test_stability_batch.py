"""The array-at-a-time batch (StabilityModel.analyze_batch: closed-form quartic roots, mode
identification and Levels on arrays) against the per-sample evaluate() over the whole embedded
entry, nominal and dispersed (one draw's parameters given to evaluate as scalars)."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from reentry_gms.io.trajectory_file import Trajectory, load_trajectory
from reentry_gms.paths import default_trajectory
from reentry_gms.stability.mode_arrays import KIND_CODES
from reentry_gms.stability.model import BATCH_MODELS, StabilityModel
from reentry_gms.stability.perturbation import Perturbation
from reentry_gms.stability.quartic import quartic_roots

TOL = 1e-12
# zeta, the separations and (time constants)^-1 = -Re k are compared on the scale of the mode's
# roots |k| (they are differences of root components: ill-conditioned relative to themselves
# where Re k << |k|, e.g. the consistent model's phugoid, Re k = -2e-7, |k| = 1.7e-3 1/s)
FIGURES = ("zeta", "omega_n", "zeta_omega_n", "time_constant", "time_to_double", "separation")


@pytest.fixture(scope="module", params=BATCH_MODELS)
def model(request):
    return StabilityModel.default(model=request.param)


@pytest.fixture(scope="module")
def entry():
    return load_trajectory(default_trajectory())


def _samples(traj):
    return [{k: float(v[i]) for k, v in traj.data.items()} for i in range(len(traj))]


def _close(x: float, y: float, scale: float) -> bool:
    if math.isnan(y):
        return math.isnan(x)
    return abs(x - y) <= TOL * max(abs(y), scale)


def _assert_same(b, d: int, i: int, r) -> None:
    """Draw d, sample i of the batch equals the per-sample SampleResult r."""
    where = f"draw {d} sample {i} t={r.t}"
    assert bool(b.valid[d, i]) == r.valid, where
    if not r.valid:
        assert math.isnan(b.p[d, i]) and b.overall_level[d, i] == 0, where
        return
    for name in ("p", "p_damping", "omega1", "omega0", "n_alpha"):
        assert _close(b.__dict__[name][d, i], getattr(r, name), 0.0), (where, name)
    for w, ref in ((b.w_lon, r.longitudinal_polynomial), (b.w_lat, r.lateral_polynomial)):
        scale = max(abs(v) for v in ref)
        assert all(_close(w[d, i, j], ref[j], scale) for j in range(4)), where
    for k, ref in zip(b.clock_roots[d, i], r.clock_roots_per_s, strict=True):
        per_s = r.clock_roots_per_s[0] / r.clock_roots[0] if r.clock_roots[0] else 1.0
        assert abs(k - ref) <= TOL * abs(ref), where
        assert per_s != 0
    for name, m in r.modes.items():
        a = b.modes[name]
        scale = max(abs(k) for k in m.roots)
        assert a.kind[d, i] == KIND_CODES[m.kind], (where, name)
        roots = a.roots[d, i, : len(m.roots)]
        assert all(abs(x - y) <= TOL * scale for x, y in zip(roots, m.roots, strict=True)), (
            where,
            name,
            roots,
            m.roots,
        )
        for f in FIGURES:
            x, y = float(getattr(a, f)[d, i]), float(getattr(m, f))
            if f in ("time_constant", "time_to_double"):  # 1/Re k: compare Re k on |k|'s scale
                x, y, s = 1.0 / x, 1.0 / y, scale
            else:  # zeta, separation: dimensionless O(1); zeta*omega_n: on |k|'s scale
                s = {"zeta": 1.0, "separation": 1.0, "zeta_omega_n": scale}.get(f, 0.0)
            assert _close(x, y, s), (where, name, f, x, y)
        assert bool(a.near_turning_point[d, i]) == m.near_turning_point, (where, name)
        assert b.levels[name][d, i] == m.level, (where, name, m.reason)
    assert b.overall_level[d, i] == r.overall_level, where
    assert bool(b.turning_point[d, i]) == r.turning_point, where


def test_nominal_batch_equals_evaluate_at_every_sample_of_the_entry(model, entry):
    b = model.analyze_batch(entry)
    assert b.valid.shape == (1, len(entry))
    for i, s in enumerate(_samples(entry)):
        _assert_same(b, 0, i, model.evaluate(s))
    levels = {k: set(np.unique(v)) for k, v in b.levels.items()}
    assert {3, 4} <= levels["short_period"] | levels["dutch_roll"]  # the entry rates Level 3/4


def _draws(n: int, n_samples: int | None = None, seed: int = 7) -> Perturbation:
    rng = np.random.default_rng(seed)
    shape = (n,) if n_samples is None else (n, n_samples)
    return Perturbation(
        factor={
            "cl_alpha": 1 + 0.1 * rng.normal(size=shape),
            "cm_alpha": 1 + 0.5 * rng.normal(size=shape),
            "cm_q": 1 + 0.3 * rng.normal(size=shape),
            "cn_beta": 1 + 0.5 * rng.normal(size=shape),
            "cl_p": 1 + 0.3 * rng.normal(size=shape),
            "cd": 1 + 0.1 * rng.normal(size=shape),
            "mass": 1 + 0.05 * rng.normal(size=shape),
            "iyy": 1 + 0.1 * rng.normal(size=shape),
            "izz": 1 + 0.1 * rng.normal(size=shape),
        },
        offset={"cg_x": 0.3 * rng.normal(size=shape), "cm": 0.002 * rng.normal(size=shape)},
    )


@pytest.mark.parametrize("per_sample", [False, True], ids=["per_draw", "per_sample"])
def test_dispersed_batch_equals_evaluate_of_each_draw(model, entry, per_sample):
    n = 4
    params = _draws(n, len(entry) if per_sample else None)
    b = model.analyze_batch(entry, params)
    assert b.valid.shape == (n, len(entry))
    samples = _samples(entry)
    m = copy.copy(model)  # the same model with one draw's parameters (scalars) for evaluate()
    for d in range(n):
        for i in range(d, len(entry), 47 if per_sample else 23):
            m.perturbation = params.take(d, i)
            _assert_same(b, d, i, m.evaluate(samples[i]))
    # the draws really differ from the nominal and from each other
    assert np.nanstd(b.p[:, 500]) > 1e-3


def test_batch_marks_bad_rows_only(model, entry):
    data = {k: v[:50].copy() for k, v in entry.data.items()}
    data["speed"][7] = -1.0
    data["alpha"][9] = math.nan
    b = model.analyze_batch(Trajectory(data, entry.reference_length), _draws(3))
    assert not b.valid[:, [7, 9]].any() and b.valid[:, :7].all()
    assert np.isnan(b.p[:, 7]).all() and (b.overall_level[:, 9] == 0).all()
    assert np.isfinite(b.p[:, 10:]).all()


def test_quartic_roots_against_companion_eigenvalues():
    rng = np.random.default_rng(3)
    n = 4000
    # roots over several orders of magnitude, real and complex pairs
    re = rng.normal(size=(n, 2)) * 10.0 ** rng.uniform(-4, 1, (n, 2))
    im = np.where(rng.random((n, 2)) < 0.5, 0.0, 10.0 ** rng.uniform(-4, 1, (n, 2)))
    roots = np.concatenate([re + 1j * im, re - 1j * im], axis=1)
    real = im == 0
    roots[:, 2:][real] = rng.normal(size=real.sum()) * 10.0 ** rng.uniform(-4, 1, real.sum())
    w = np.array([np.poly(r).real[1:] for r in roots])
    w = np.vstack([w, [[0, 2, 0, 1]], [[0, -5, 0, 4]], [[1, 0, 0, 0]], [[0, 0, 0, 0]]])
    got = quartic_roots(w)
    comp = np.zeros((len(w), 4, 4))
    comp[:, 0, :] = -w
    comp[:, 1, 0] = comp[:, 2, 1] = comp[:, 3, 2] = 1.0
    ref = np.linalg.eigvals(comp)
    # residual small relative to the polynomial's scale at the root (backward error)
    for g, r, c in zip(got, ref, w, strict=True):
        scale = max(1.0, *np.abs(r)) ** 4
        assert np.all(np.abs(np.polyval(np.r_[1.0, c], g)) <= 1e-11 * scale), (c, g, r)
        nearest = np.min(np.abs(g[:, None] - r[None, :]), axis=1)  # double roots: sqrt(eps)
        assert np.all(nearest <= 1e-6 * np.abs(g) + 1e-7), (c, g, r)
    # conjugate pairs exactly conjugate, real roots exactly real
    up, lo = got[:, 0::2], got[:, 1::2]
    cplx = up.imag != 0
    assert np.array_equal(lo[cplx], np.conj(up[cplx])) and (lo.imag[~cplx] == 0).all()


def test_perturbation_rejects_unknown_names_and_factor_on_cg():
    with pytest.raises(ValueError, match="unknown parameter 'cl_beta_typo'"):
        Perturbation(factor={"cl_beta_typo": 1.0})
    with pytest.raises(ValueError, match="cg_x"):
        Perturbation(factor={"cg_x": 1.0})
    with pytest.raises(ValueError, match="n_draws"):
        _ = Perturbation(factor={"cl": np.ones(3), "cd": np.ones(4)}).n_draws


def assert_same_result(a, r) -> None:
    """SampleResult a (the array path, analyze_states) equals r (evaluate) to TOL: validity and
    reasons, P and the figures, clock roots, polynomials, derivatives, every mode's kind, roots,
    figures, turning-point flag and Level, the overall Level."""
    where = f"t={r.t}"
    assert a.valid == r.valid and a.reasons == r.reasons, where
    assert a.t == r.t or (math.isnan(a.t) and math.isnan(r.t)), where
    if not r.valid:
        assert a.modes == {} and a.overall_level == 0 and math.isnan(a.p), where
        return
    for name in ("xi", "p", "p_damping", "omega1", "omega0", "n_alpha"):
        assert _close(getattr(a, name), getattr(r, name), 0.0), (where, name)
    for x, y in zip(
        (*a.clock_roots, *a.clock_roots_per_s), (*r.clock_roots, *r.clock_roots_per_s), strict=True
    ):
        assert abs(x - y) <= TOL * abs(y), where
    for w, ref in (
        (a.longitudinal_polynomial, r.longitudinal_polynomial),
        (a.lateral_polynomial, r.lateral_polynomial),
    ):
        scale = max(abs(v) for v in ref)
        assert all(_close(x, y, scale) for x, y in zip(w, ref, strict=True)), where
    assert a.derivatives.keys() == r.derivatives.keys()
    for name, y in r.derivatives.items():
        assert _close(a.derivatives[name], y, 0.0), (where, name)
    assert list(a.modes) == list(r.modes), where
    for name, m in r.modes.items():
        x = a.modes[name]
        scale = max(abs(k) for k in m.roots)
        assert (x.name, x.kind, len(x.roots)) == (m.name, m.kind, len(m.roots)), (where, name)
        assert all(abs(p - q) <= TOL * scale for p, q in zip(x.roots, m.roots, strict=True))
        for f in FIGURES:
            p, q = float(getattr(x, f)), float(getattr(m, f))
            if f in ("time_constant", "time_to_double"):
                p, q, s = 1.0 / p, 1.0 / q, scale
            else:
                s = {"zeta": 1.0, "separation": 1.0, "zeta_omega_n": scale}.get(f, 0.0)
            assert _close(p, q, s), (where, name, f, p, q)
        assert x.near_turning_point == m.near_turning_point and x.level == m.level, (where, name)
    assert a.overall_level == r.overall_level and a.turning_point == r.turning_point, where
    assert a.aero_extrapolated == r.aero_extrapolated, where
    assert a.aero_outside_validity == r.aero_outside_validity, where


def test_analyze_states_equals_evaluate_at_every_sample(model, entry):
    """The live analyzer's catch-up path: SampleResults from the array path, bad rows included."""
    data = {k: v.copy() for k, v in entry.data.items()}
    data["speed"][7] = -1.0
    data["alpha"][9] = math.nan
    traj = Trajectory(data, entry.reference_length)
    got = model.analyze_states(traj)
    assert len(got) == len(entry) and not got[7].valid and not got[9].valid
    for a, s in zip(got, _samples(traj), strict=True):
        assert_same_result(a, model.evaluate(s, entry.reference_length))
