"""second_order_rows (the alpha-mode GMS solution of many dispersed draws at once) against
second_order row by row, on the omega1, omega0 of dispersed draws of the embedded entry."""

from __future__ import annotations

import numpy as np
import pytest

from reentry_gms.dispersion.config import load_config
from reentry_gms.dispersion.sampling import draws
from reentry_gms.gms import second_order
from reentry_gms.gms.second_order_solution import second_order_rows
from reentry_gms.io.trajectory_file import load_trajectory
from reentry_gms.paths import config_dir, default_trajectory
from reentry_gms.stability.model import StabilityModel


@pytest.fixture(scope="module")
def rows():
    model = StabilityModel.default(model="thesis")  # complex clock roots all along (docs)
    traj = load_trajectory(default_trajectory())
    cfg = load_config(config_dir() / "dispersions" / "ghame_aero_mass.yaml", model.vehicle)
    d = draws(cfg, 4, range(6), np.asarray(traj.data["mach"], dtype=float))
    b = model.analyze_batch(traj, d.perturbation)
    ok = b.valid.all(axis=0)
    return b.xi[ok], b.omega1[:, ok], b.omega0[:, ok]


@pytest.mark.parametrize("ics", [(1.0, 0.0), (0.0, 1e-3)], ids=["cosine", "sine"])
def test_rows_equal_second_order_per_row(rows, ics):
    xi, w1, w0 = rows
    r = second_order_rows(xi, w1, w0, *ics)
    assert r.y.shape == w1.shape
    # every kind of row is exercised: complex clock roots all along, real roots at the start
    # (a statically unstable start: two real modes), a complex start turning real later
    disc = w1 * w1 - 4.0 * w0
    real_start = disc[:, 0] >= 0
    assert 0 < len(r.general_rows) < w1.shape[0], r.general_rows
    assert real_start.any() and ((disc >= 0).any(axis=1) & ~real_start).any()
    for i in range(w1.shape[0]):
        one = second_order(xi, w1[i], w0[i], *ics)
        assert np.array_equal(r.valid[i], one.valid)
        scale = np.nanmax(np.abs(one.y))
        assert np.nanmax(np.abs(r.y[i] - one.y)) <= 1e-12 * scale
        assert np.nanmax(np.abs(r.fast[i] - one.fast)) <= 1e-12 * np.nanmax(np.abs(one.fast))
        assert np.nanmax(np.abs(r.dy[i] - one.dy)) <= 1e-12 * np.nanmax(np.abs(one.dy))
        v = one.valid
        assert np.allclose(r.slowness[i][v], one.slowness[v], rtol=1e-12, atol=0)
        assert np.allclose(r.coefficients[i], one.coefficients, rtol=1e-12, atol=0)
    assert np.nanstd(r.y[:, -1]) > 0  # the draws differ


def test_spline_slopes_equal_the_lapack_path(rows):
    """The compiled spline slopes of second_order_rows are those second_order uses, exactly."""
    from reentry_gms.gms.numerics import fast_spline_derivative_rows
    from reentry_gms.gms.rows_kernel import spline_slopes_rows

    xi, w1, w0 = rows
    Y = np.concatenate([w1, w0])
    assert np.array_equal(spline_slopes_rows(xi, Y), fast_spline_derivative_rows(xi, Y))
    back = spline_slopes_rows(xi[::-1], Y[:, ::-1])
    assert np.array_equal(back, fast_spline_derivative_rows(xi[::-1], Y[:, ::-1]))


def test_rows_bad_shapes(rows):
    xi, w1, w0 = rows
    with pytest.raises(ValueError, match="omega1, omega0: expected"):
        second_order_rows(xi, w1[:, :-1], w0, 1.0, 0.0)
