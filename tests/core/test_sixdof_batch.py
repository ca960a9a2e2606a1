"""Model sixdof array-at-a-time (analyze_batch: the dispersion on the default model) equals
evaluate() per sample and draw: validity, every mode's roots and figures, Levels, P."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reentry_gms.io.trajectory_file import Trajectory, load_trajectory
from reentry_gms.paths import default_trajectory
from reentry_gms.stability.model import StabilityModel
from reentry_gms.stability.modes import MODE_NAMES
from reentry_gms.stability.perturbation import Perturbation

N_DRAWS = 3


@pytest.fixture(scope="module")
def case():
    traj = load_trajectory(default_trajectory())
    idx = np.arange(0, len(traj), 61)  # ~33 samples over the whole entry
    sub = Trajectory(
        {k: np.asarray(v)[idx] for k, v in traj.data.items()},
        traj.reference_length,
        traj.source,
        dict(traj.meta),
    )
    rng = np.random.default_rng(7)
    params = Perturbation(
        factor={
            k: 1.0 + 0.1 * rng.normal(size=N_DRAWS)
            for k in ("cl_alpha", "cd", "cm_alpha", "cm_q", "cn_beta", "cl_beta", "mass", "iyy")
        },
        offset={"cg_x": 0.1 * rng.normal(size=N_DRAWS)},
    )
    model = StabilityModel.default(model="sixdof")
    return model, sub, params


def _close(a, b, rel=1e-9):
    if isinstance(a, complex) or isinstance(b, complex):
        if not (math.isfinite(abs(a)) or math.isfinite(abs(b))):
            return True
        return abs(complex(a) - complex(b)) <= rel * max(abs(a), abs(b), 1e-300)
    if math.isnan(a) and math.isnan(b):
        return True
    return abs(a - b) <= rel * max(abs(a), abs(b), 1e-300)


def test_batch_equals_evaluate_per_sample_and_draw(case):
    model, traj, params = case
    b = model.analyze_batch(traj, params)
    n = len(traj.t)
    assert b.valid.shape == (N_DRAWS, n)
    assert b.valid.sum() > 0.5 * b.valid.size
    checked = 0
    for j in range(N_DRAWS):
        m = StabilityModel.default(model="sixdof", perturbation=params.take(j))
        for i in range(n):
            r = m.evaluate({k: float(v[i]) for k, v in traj.data.items()})
            assert bool(b.valid[j, i]) == r.valid, (j, i, r.reasons)
            if not r.valid:
                continue
            checked += 1
            assert _close(b.p[j, i], r.p)
            assert int(b.overall_level[j, i]) == r.overall_level
            assert bool(b.hq_assessed[j, i]) == r.hq_assessed
            for name in MODE_NAMES:
                mr, ma = r.modes[name], b.modes[name]
                assert int(b.levels[name][j, i]) == mr.level, (name, j, i)
                roots = [x for x in ma.roots[j, i] if not np.isnan(x)]
                assert len(roots) == len(mr.roots), (name, j, i)
                for x, y in zip(roots, mr.roots, strict=True):
                    assert _close(complex(x), complex(y)), (name, j, i, x, y)
                for f in ("zeta", "omega_n", "time_constant", "time_to_double"):
                    assert _close(float(getattr(ma, f)[j, i]), float(getattr(mr, f))), (f, name)
            np.testing.assert_allclose(
                b.w_lon[j, i], r.longitudinal_polynomial, rtol=1e-9, atol=1e-15
            )
    assert checked > 0.5 * b.valid.size


def test_dispersion_changes_the_rigid_body_modes(case):
    """A draw's perturbation reaches the 6-DOF Jacobian (mass, Iyy, Cm_alpha, cg): the short
    period differs between draws where the nominal one is oscillatory."""
    model, traj, params = case
    b = model.analyze_batch(traj, params)
    nominal = model.analyze_batch(traj)
    sp = b.modes["short_period"].omega_n
    ok = b.valid.all(axis=0) & nominal.valid[0]
    rel = np.abs(sp[:, ok] - nominal.modes["short_period"].omega_n[0, ok]) / np.abs(
        nominal.modes["short_period"].omega_n[0, ok]
    )
    assert np.nanmedian(rel) > 1e-3


def test_array_naming_equals_identify_on_every_state_of_the_entry(monkeypatch):
    """sixdof_modes.identify_names (the batch's eigenvalue names) equals identify() per state on
    every state of the entry, nominal and under three dispersed draws, and names array-at-a-time
    every root structure the entry has, a longitudinal pair past its turning point included
    (two real roots: 1 pair + 3 real longitudinal roots); identify() per state for < 1 %."""
    from reentry_gms.stability import sixdof_modes
    from reentry_gms.stability.perturbation import NOMINAL

    traj = load_trajectory(default_trajectory())
    model = StabilityModel.default(model="sixdof")
    rng = np.random.default_rng(11)
    params = Perturbation(
        factor={k: 1.0 + 0.1 * rng.normal(size=3) for k in ("cm_alpha", "cm_q", "cl_alpha")}
    )
    cols = model._columns(traj)
    lams, parts = [], []
    for p, n_draws in ((NOMINAL, 1), (params, 3)):
        d = model._derived(cols, [], traj.reference_length, p)
        idx = np.array([i for i, r in enumerate(d.reasons) if not r])
        la = model._sixdof_linear(d, cols, cols["bank"], idx, p, n_draws)
        lams.append(la.eigenvalues)
        parts.append(la.participation)
    lam, part = np.concatenate(lams), np.concatenate(parts)
    per_state = sixdof_modes.identify
    fallback = []

    def counted(*args, **kwargs):
        fallback.append(1)
        return per_state(*args, **kwargs)

    monkeypatch.setattr(sixdof_modes, "identify", counted)
    names = sixdof_modes.identify_names(lam, part)
    monkeypatch.setattr(sixdof_modes, "identify", per_state)
    lon = np.isin(names, ("short_period", "phugoid", "height"))
    lon_pairs = (lon & (lam.imag > 0)).sum(axis=1)
    assert (lon_pairs == 1).sum() > 50  # the structure is there, and named array-at-a-time
    assert len(fallback) < 0.01 * lam.shape[0], len(fallback)
    for i in range(lam.shape[0]):
        assert tuple(names[i]) == per_state(lam[i], part[i])[1], i
