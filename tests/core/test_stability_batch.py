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
# model sixdof: its roots are eigenvalues of the 9x9 Jacobian (the quartics' coefficients are
# formed from them), which the batch and evaluate() form in two calls of the compiled function
# (a batch of states and one state); rounding differences of A at eps ||A|| move an eigenvalue by
# its condition number times that (non-normal A: measured up to 2.5e-12 of the mode's scale on
# this entry on an AMD EPYC, against 1e-12 for the closed-form quartics). SIXDOF_EIG_TOL allows
# condition numbers up to ~4e5 and still catches a 1e-8 change of a root.
SIXDOF_EIG_TOL = 1e-10
# zeta, the separations and (time constants)^-1 = -Re k are compared on the scale of the mode's
# roots |k| (they are differences of root components: ill-conditioned relative to themselves
# where Re k << |k|, e.g. the consistent model's phugoid, Re k = -2e-7, |k| = 1.7e-3 1/s)
FIGURES = ("zeta", "omega_n", "zeta_omega_n", "time_constant", "time_to_double", "separation")
LONGITUDINAL = ("short_period", "phugoid")  # roots of the longitudinal quartic; the rest lateral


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


def root_slack(w: np.ndarray, ref: tuple, roots) -> float:
    """[1/s] How far the roots of the quartic ``w`` may lie from those of ``ref`` (both [w3..w0]
    of s^4 + w3 s^3 + ... + w0) because the coefficients differ, to first order (Wilkinson):
    sum_j |w_j - ref_j| |k|^(3-j) / |p'(k)| at each reference root k, the largest; 0 for equal
    coefficients. The two paths form the coefficients in a different order (the batch: arrays;
    evaluate: one sample): w0 = det A carries cancellation (3e-12 relative at t = 968 s of the
    consistent entry on an AMD EPYC, 0 elsewhere), and 1/|p'(k)| is a root's sensitivity to it
    (large near a double root). This is the part of a root's difference its conditioning
    explains; whatever else differs must stay within TOL of the roots' own scale."""
    a = np.r_[1.0, np.asarray(ref, dtype=float)]
    dw = np.abs(np.asarray(w, dtype=float) - a[1:])
    if not dw.any():
        return 0.0
    out = 0.0
    for k in roots:
        dp = abs(np.polyval(np.polyder(a), k))
        out = max(out, float(np.sum(dw * np.abs(k) ** np.arange(3, -1, -1))) / dp)
    return out


def figure_allowance(f: str, slack: float, scale: float, omega_n: float) -> float:
    """What a root slack [1/s] allows a mode figure to differ by (first order in the roots):
    Re k (zeta*omega_n, 1/time constants) by the slack, omega_n by slack*|k|/omega_n, zeta by
    2*slack*|k|/omega_n^2, the dimensionless separation by 4*slack/|k|."""
    w = omega_n if math.isfinite(omega_n) and omega_n > 0 else scale
    return {
        "zeta": 2 * slack * scale / w**2,
        "omega_n": slack * scale / w,
        "separation": 4 * slack / scale,
    }.get(f, slack)


def _same_roots(roots, ref_roots, scale: float, slack: float) -> bool:
    """Each root equal to TOL of the mode's scale, plus what the coefficients' difference moves it
    by (root_slack, twice the first-order bound: second-order terms near a double root)."""
    tol = TOL * scale + 2 * slack
    return all(abs(x - y) <= tol for x, y in zip(roots, ref_roots, strict=True))


def _same_figure(f: str, x: float, y: float, scale: float, slack: float, omega_n: float) -> bool:
    if f in ("time_constant", "time_to_double"):  # 1/Re k: compare Re k on |k|'s scale
        x, y, s = 1.0 / x, 1.0 / y, scale
    else:  # zeta, separation: dimensionless O(1); zeta*omega_n: on |k|'s scale
        s = {"zeta": 1.0, "separation": 1.0, "zeta_omega_n": scale}.get(f, 0.0)
    if math.isnan(y):
        return math.isnan(x)
    return abs(x - y) <= TOL * max(abs(y), s) + 2 * figure_allowance(f, slack, scale, omega_n)


def _assert_same(b, d: int, i: int, r) -> None:
    """Draw d, sample i of the batch equals the per-sample SampleResult r."""
    where = f"draw {d} sample {i} t={r.t}"
    assert bool(b.valid[d, i]) == r.valid, where
    if not r.valid:
        assert math.isnan(b.p[d, i]) and b.overall_level[d, i] == 0, where
        return
    for name in ("p", "p_damping", "omega1", "omega0", "n_alpha"):
        assert _close(b.__dict__[name][d, i], getattr(r, name), 0.0), (where, name)
    eig_tol = SIXDOF_EIG_TOL if r.sixdof is not None else 0.0
    for w, ref in ((b.w_lon, r.longitudinal_polynomial), (b.w_lat, r.lateral_polynomial)):
        scale = max(abs(v) for v in ref)
        assert all(_close(w[d, i, j], ref[j], scale) or abs(w[d, i, j] - ref[j]) <= eig_tol * scale
                   for j in range(4)), where  # fmt: skip
    for k, ref in zip(b.clock_roots[d, i], r.clock_roots_per_s, strict=True):
        per_s = r.clock_roots_per_s[0] / r.clock_roots[0] if r.clock_roots[0] else 1.0
        assert abs(k - ref) <= TOL * abs(ref), where
        assert per_s != 0
    for name, m in r.modes.items():
        a = b.modes[name]
        scale = max(abs(k) for k in m.roots)
        assert a.kind[d, i] == KIND_CODES[m.kind], (where, name)
        roots = a.roots[d, i, : len(m.roots)]
        lon = name in LONGITUDINAL
        w, ref = (b.w_lon, r.longitudinal_polynomial) if lon else (b.w_lat, r.lateral_polynomial)
        slack = root_slack(w[d, i], ref, m.roots) + eig_tol * scale
        assert _same_roots(roots, m.roots, scale, slack), (where, name, roots, m.roots, slack)
        for f in FIGURES:
            x, y = float(getattr(a, f)[d, i]), float(getattr(m, f))
            assert _same_figure(f, x, y, scale, slack, m.omega_n), (where, name, f, x, y)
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
    eig_tol = SIXDOF_EIG_TOL if r.sixdof is not None else 0.0
    for w, ref in (
        (a.longitudinal_polynomial, r.longitudinal_polynomial),
        (a.lateral_polynomial, r.lateral_polynomial),
    ):
        scale = max(abs(v) for v in ref)
        assert all(_close(x, y, scale) or abs(x - y) <= eig_tol * scale
                   for x, y in zip(w, ref, strict=True)), where  # fmt: skip
    assert a.derivatives.keys() == r.derivatives.keys()
    for name, y in r.derivatives.items():
        assert _close(a.derivatives[name], y, 0.0), (where, name)
    assert list(a.modes) == list(r.modes), where
    for name, m in r.modes.items():
        x = a.modes[name]
        scale = max(abs(k) for k in m.roots)
        assert (x.name, x.kind, len(x.roots)) == (m.name, m.kind, len(m.roots)), (where, name)
        lon = name in LONGITUDINAL
        w, ref = (
            (a.longitudinal_polynomial, r.longitudinal_polynomial)
            if lon
            else (a.lateral_polynomial, r.lateral_polynomial)
        )
        slack = root_slack(np.asarray(w), ref, m.roots) + eig_tol * scale
        assert _same_roots(x.roots, m.roots, scale, slack), (where, name, x.roots, m.roots)
        for f in FIGURES:
            p, q = float(getattr(x, f)), float(getattr(m, f))
            assert _same_figure(f, p, q, scale, slack, m.omega_n), (where, name, f, p, q)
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


def test_root_tolerance_follows_conditioning_at_the_sample_that_failed_on_epyc(entry):
    """t = 968 s of the consistent entry: on an AMD EPYC the batch's w0 (det A, by cancellation)
    differed from evaluate()'s by 3.05e-12 relative and the phugoid roots by 1.74e-12 of |k|,
    beyond TOL * |k|. Reconstructed here on any machine from evaluate()'s polynomial with that
    w0: the old bound rejects it, the conditioned one accepts it (the difference is what w0's
    difference explains); a root error the coefficients do not explain and a perturbed
    coefficient are still rejected."""
    model = StabilityModel.default(model="consistent")
    i = int(np.flatnonzero(entry.t == 968.0)[0])
    r = model.evaluate(_samples(entry)[i])
    ref = np.asarray(r.longitudinal_polynomial)
    phugoid = r.modes["phugoid"].roots
    scale = max(abs(k) for k in phugoid)

    w = ref.copy()
    w[3] *= 1 + 3.05e-12  # what the EPYC's batch computed
    four = quartic_roots(w)
    got = np.array([four[np.argmin(np.abs(four - k))] for k in phugoid])  # the phugoid pair
    diff = max(abs(x - y) for x, y in zip(got, phugoid, strict=True)) / scale
    slack = root_slack(w, tuple(ref), phugoid)
    print(f"t = 968 s: phugoid difference {diff:.3g} of |k|; slack {slack / scale:.3g} of |k|")
    assert 1e-12 < diff < 3e-12  # the finding, reproduced: beyond TOL * |k|
    assert not _same_roots(got, phugoid, scale, 0.0)  # the old bound
    assert _same_roots(got, phugoid, scale, slack)  # the conditioned one
    assert all(_close(w[j], ref[j], max(abs(ref))) for j in range(4))  # w passes as it did

    # A root error the coefficients do not explain: rejected.
    off = np.array(phugoid) * (1 + 1e-10)
    assert not _same_roots(off, phugoid, scale, root_slack(ref, tuple(ref), phugoid))
    assert not _same_roots(got * (1 + 1e-10), phugoid, scale, slack)
    # A perturbed coefficient (1e-9 of w2): its roots move consistently, the coefficient
    # comparison rejects it.
    bad = ref.copy()
    bad[1] *= 1 + 1e-9
    assert not all(_close(bad[j], ref[j], max(abs(ref))) for j in range(4))
