"""The compiled linearisation (stability/compiled.py) against CasADi's virtual machine, and the
surface's analytic slopes against central differences of the same surface."""

from __future__ import annotations

import numpy as np
import pytest

from reentry_gms.io.trajectory_file import load_trajectory
from reentry_gms.paths import default_trajectory
from reentry_gms.stability.compiled import ColumnFunction, compiler
from reentry_gms.stability.rigid_body import REFERENCE_FIELDS, RigidBody


@pytest.fixture(scope="module")
def setup():
    rb = RigidBody.default()
    traj = load_trajectory(default_trajectory())
    idx = np.arange(0, len(traj), 37)
    cols = {k: np.asarray(traj.data[k], dtype=float)[idx] for k in (*REFERENCE_FIELDS, "bank")}
    return rb, cols


@pytest.mark.skipif(compiler() is None, reason="no C compiler on this machine")
def test_compiled_equals_virtual_machine(setup, tmp_path, monkeypatch):
    rb, cols = setup
    monkeypatch.setenv("REENTRY_GMS_CACHE", str(tmp_path))
    compiled = ColumnFunction(rb._fn)
    assert compiled.backend == "c"
    assert list(tmp_path.glob("*.so")), "the shared library is cached"
    vm = ColumnFunction(rb._fn, compile=False)
    assert vm.backend == "casadi"
    ref, atm, coef = rb.reference_inputs(cols)
    inp = np.vstack([ref, atm, coef, rb.mass_rows(n=ref.shape[1])])
    a, b = compiled(inp), vm(inp)
    assert a.shape == b.shape == (vm.n_out, ref.shape[1])
    scale = np.abs(b).max(axis=1, keepdims=True) + 1e-300
    assert np.max(np.abs(a - b) / scale) < 1e-12
    one = compiled(inp[:, :1])
    np.testing.assert_allclose(one[:, 0], a[:, 0], rtol=0, atol=1e-12 * float(scale.max()))


def test_no_compiler_falls_back(setup, monkeypatch):
    rb, cols = setup
    monkeypatch.setenv("REENTRY_GMS_NO_COMPILE", "1")
    assert compiler() is None
    fn = ColumnFunction(rb._fn)
    assert fn.backend == "casadi"
    ref, atm, coef = rb.reference_inputs(cols)
    assert np.isfinite(fn(np.vstack([ref, atm, coef, rb.mass_rows(n=ref.shape[1])]))).all()


def test_surface_slopes_match_central_differences(setup):
    rb, cols = setup
    alpha, mach = cols["alpha"], cols["mach"]
    analytic = rb.coefficient_matrix(alpha, mach)
    rows = np.vstack(rb._difference_rows(alpha, mach))
    n = rows.shape[0]
    scale = np.abs(rows).max(axis=1, keepdims=True) + 1e-300
    err = (np.abs(analytic[:n] - rows) / scale).reshape(-1, 3, alpha.size)
    assert err[:, 0].max() == 0.0  # the values are the same evaluation
    # central differences (1e-4 rad, 1e-3 Mach) of a C2 surface: truncation ~1e-6
    assert err[:, 1:].max() < 1e-5
    single = np.hstack([rb.coefficient_matrix(alpha[i : i + 1], mach[i : i + 1]) for i in [0, 5]])
    np.testing.assert_allclose(single, analytic[:, [0, 5]], rtol=1e-12, atol=1e-15)
