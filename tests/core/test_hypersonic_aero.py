"""Hypersonic panel method (Newtonian limits, held-out checks) and the extended GHAME deck
(C1 seams at 21 deg and Mach 24, overlap error within the band, validity flags)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from reentry_gms.stability import hypersonic_aero as ha
from reentry_gms.stability.aero_extension import (
    FIELD,
    SLOPE_FIELD,
    ExtendedGhameAero,
    panel_shapes,
)
from reentry_gms.stability.ghame_aero import QUANTITIES, GhameAero
from reentry_gms.stability.vehicle import load_vehicle
from reentry_gms.units import FT

D2R = math.pi / 180


@pytest.fixture(scope="module")
def ext():
    return ExtendedGhameAero(load_vehicle().aero_deck)


@pytest.fixture(scope="module")
def table():
    return GhameAero(load_vehicle().aero_deck)


def _geometry(centroid, area_normal):
    return ha.PanelGeometry(
        centroid, area_normal, np.array(["x"] * len(centroid)), 1.0, 1.0, 1.0, 1.0
    )


def test_cp_max_normal_shock_limits():
    # Rayleigh pitot: continuous with the isentropic value at M = 1, 1.839 as M -> inf (gamma 1.4)
    assert ha.cp_max(1.0 + 1e-9) == pytest.approx(ha.cp_max(1.0 - 1e-9), rel=1e-6)
    assert ha.cp_max(1e5) == pytest.approx(1.8394, abs=2e-4)
    assert ha.cp_max(6.0) < ha.cp_max(24.0) < ha.cp_max(1e5)
    assert ha.cp_max_mach_slope(24.0) > 0


@pytest.mark.parametrize("method", ["newtonian", "modified_newtonian"])
def test_flat_plate_normal_force_is_cp_max_sin2_alpha(method):
    # held out: a unit flat plate (both faces) in the x-y plane; CN = Cp_max sin^2 alpha, CA = 0
    c, an = ha.flat_plate_two_sided(
        np.stack([*np.meshgrid([0.0, -1.0], [0.0, 1.0], indexing="ij"), np.zeros((2, 2))], -1), 2
    )
    geom = _geometry(c, an)
    alpha = np.radians(np.array([0.0, 5.0, 21.0, 45.0, 70.0, 90.0]))
    mach = 12.0
    f = ha.panel_forces(geom, alpha, mach, method)
    cpm = 2.0 if method == "newtonian" else float(ha.cp_max(mach))
    np.testing.assert_allclose(-f.cz, cpm * np.sin(alpha) ** 2, atol=1e-14)
    np.testing.assert_allclose(f.cx, 0.0, atol=1e-14)


def test_cone_against_newtonian_closed_form():
    # held out: a sharp 10 deg cone, fully wetted (alpha <= delta): CN (base area) = Cp_max cos^2
    # delta sin alpha cos alpha, CA = Cp_max (sin^2 delta cos^2 alpha + 0.5 sin^2 alpha cos^2 delta)
    delta = 10 * D2R
    length = 5.0
    xs = -np.linspace(0.0, length, 200)
    c, an = ha.body_of_revolution(xs, -xs * math.tan(delta), 720)
    geom = _geometry(c, an)
    base = math.pi * (length * math.tan(delta)) ** 2
    alpha = np.radians(np.array([0.0, 3.0, 7.0, 10.0]))
    f = ha.panel_forces(geom, alpha, 20.0, "newtonian")
    cn = 2.0 * math.cos(delta) ** 2 * np.sin(alpha) * np.cos(alpha)
    ca = 2.0 * (
        math.sin(delta) ** 2 * np.cos(alpha) ** 2 + 0.5 * np.sin(alpha) ** 2 * math.cos(delta) ** 2
    )
    np.testing.assert_allclose(-f.cz / base, cn, rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(-f.cx / base, ca, rtol=1e-4)


def test_prandtl_meyer_expansion():
    # M 2 turned 10 deg: nu 26.38 -> 36.38 deg, M2 = 2.385 (NACA 1135 tables); vacuum beyond nu_max
    assert math.degrees(float(ha.prandtl_meyer(np.array(2.0)))) == pytest.approx(26.38, abs=0.01)
    cp = float(ha.expansion_cp(np.array(2.0), np.array(10 * D2R)))
    p_ratio = ((1 + 0.2 * 4.0) / (1 + 0.2 * 2.385**2)) ** 3.5
    assert cp == pytest.approx(2 / (1.4 * 4.0) * (p_ratio - 1), rel=2e-3)
    assert float(ha.expansion_cp(np.array(24.0), np.array(1.0))) == pytest.approx(-2 / (1.4 * 576))


def test_geometry_matches_table_2_1():
    # 120 ft cylinder + two 10 deg half cones on a 20 ft diameter = the vehicle's l = 233.4 ft
    g = ha.ghame_geometry()
    assert g.length == pytest.approx(load_vehicle().length / FT, abs=0.05)
    wing = g.component == "wing"
    assert g.area[wing].sum() / 2 < 6000.0  # exposed part of the 6000 ft^2 planform
    assert abs(g.area_normal.sum(axis=0)).max() < 1e-9  # closed surface + two-sided plates


def test_issue_measured_facts(table):
    # at 21 deg, Mach 6 modified Newtonian CL ~0.98x the table's, CL_alpha ~1.06x;
    # Newtonian CL_alpha rises ~8 % to a maximum near 27-30 deg, ~0.6x the 21 deg value at 45 deg
    g = ha.ghame_geometry(n_axial=20, n_azimuth=32)
    a = np.radians(np.arange(19.0, 50.5, 0.5))
    f = ha.panel_forces(g, a, 6.0, "modified_newtonian")
    s = CubicSpline(np.degrees(a), f.cl_lift)
    t = table.coefficients(21 * D2R, 6.0)
    assert s(21.0) / t.cl == pytest.approx(0.98, abs=0.01)
    slope21 = s(21.0, 1) / D2R
    assert 1.0 < slope21 / t.cl_alpha < 1.15  # ours: 1.11
    grid = np.arange(21.0, 50.0, 0.1)
    d = s(grid, 1) / D2R
    assert 26.0 <= grid[np.argmax(d)] <= 30.0
    assert d.max() / slope21 == pytest.approx(1.08, abs=0.02)
    assert s(45.0, 1) / D2R / slope21 == pytest.approx(0.6, abs=0.05)


def _field_values(c):
    return {
        name: np.asarray(getattr(c, name))
        for name in list(FIELD.values()) + list(SLOPE_FIELD.values())
    }


@pytest.mark.parametrize("mach", [3.5, 6.0, 9.0, 18.0, 24.0, 28.5])
def test_c1_across_alpha_21(ext, mach):
    eps = 1e-4  # [deg]
    a = np.radians(21.0 + np.array([-2 * eps, -eps, eps, 2 * eps]))
    c = _field_values(ext.coefficients(a, np.full(4, mach)))
    for name, v in c.items():  # the alpha slopes too: every quantity C2, P C1
        scale = max(abs(v[1]), 1e-3)
        left, right = (v[1] - v[0]) / eps, (v[3] - v[2]) / eps
        # value: the right point from the left side's slope (a jump would show here)
        assert abs(v[2] - (v[1] + 2 * eps * left)) < 1e-7 * scale, name
        assert abs(right - left) < 2e-3 * max(abs(left), scale), name  # slope [per deg]
    # the returned slopes are the derivatives of the values
    fd = (c["cl"][2] - c["cl"][1]) / (2 * eps * D2R)
    assert c["cl_alpha"][1] == pytest.approx(fd, rel=1e-4)


@pytest.mark.parametrize("alpha_deg", [10.0, 21.0, 30.0, 45.0])
def test_c1_across_mach_24(ext, alpha_deg):
    eps = 1e-4
    m = 24.0 + np.array([-2 * eps, -eps, eps, 2 * eps])
    co = ext.coefficients(np.full(4, alpha_deg * D2R), m)
    for name, v in _field_values(co).items():
        scale = max(abs(v[1]), 1e-3)
        left, right = (v[1] - v[0]) / eps, (v[3] - v[2]) / eps
        assert abs(v[2] - (v[1] + 2 * eps * left)) < 1e-7 * scale, name
        assert abs(right - left) < 1e-3 * max(abs(left), scale) + 1e-8, name
    for q in ("cl", "cd", "cm"):  # the returned Mach slope is continuous and is the derivative
        dm = np.asarray(getattr(co, f"{q}_mach"))
        assert dm[2] == pytest.approx(dm[1], rel=1e-3, abs=1e-9)


def test_inside_tables_through_the_deck(ext, table):
    # at the table's nodes the deck's values; between them the C2 surface (alpha spline with the
    # blend's end curvature on every column, cubic spline in 1/Mach) differs from the thesis'
    # natural-spline, linear-Mach deck by at most the amounts stated in docs/stability.md;
    # band 0 inside
    a_n, m_n = np.meshgrid(np.radians(table.alpha_deg), table.mach, indexing="ij")
    e, t = ext.coefficients(a_n.ravel(), m_n.ravel()), table.coefficients(a_n.ravel(), m_n.ravel())
    for name in FIELD.values():
        np.testing.assert_allclose(getattr(e, name), getattr(t, name), rtol=1e-12, atol=1e-15)
    rng = np.random.default_rng(3)
    a = np.radians(rng.uniform(-3.0, 21.0, 400))
    m = rng.uniform(0.4, 24.0, 400)
    e, t = ext.coefficients(a, m, band=True), table.coefficients(a, m)
    # measured 0.0185, 0.0072, 3.2e-4 (Mach interpolation); on the Mach columns 2.5e-3, 1.6e-3,
    # 3.0e-4 (the end curvature at 21 deg, now on the columns below Mach 3 too)
    for name, tol in (("cl", 0.02), ("cd", 8e-3), ("cm", 4e-4)):
        assert np.abs(getattr(e, name) - getattr(t, name)).max() < tol, name
    on_columns = rng.choice(table.mach, 400)
    e_c, t_c = ext.coefficients(a, on_columns), table.coefficients(a, on_columns)
    for name, tol in (("cl", 3e-3), ("cd", 2e-3), ("cm", 4e-4)):
        assert np.abs(getattr(e_c, name) - getattr(t_c, name)).max() < tol, name
    for name in _field_values(t):
        np.testing.assert_array_equal(getattr(e.band, name), 0.0)
    assert not np.asarray(e.outside_validity).any()


def test_validity_flags(ext):
    a = np.radians(np.array([45.0, 45.0, 65.0, 20.0, -5.0, 30.0]))
    m = np.array([6.0, 4.0, 20.0, 2.0, 10.0, 41.0])
    c = ext.coefficients(a, m)
    assert np.asarray(c.outside_validity).tolist() == [False, True, True, False, True, True]
    assert np.asarray(c.extrapolated).tolist() == [True, True, True, False, True, True]


def test_held_out_overlap_error_within_band(ext, table):
    # Pretend the tables ended at 15 deg: anchor the same slope-scaled panel shape there (value and
    # spline slope at 15 deg), predict 18 and 21 deg, compare with the tables. The error must lie
    # within the band the extension states at the same distance past its own edge (21 + 3, 21 + 6).
    g = ha.ghame_geometry(n_axial=20, n_azimuth=32)
    for mach in (6.0, 12.0, 24.0):
        x_ref = float(panel_shapes(ext.source, "modified_newtonian").x_ref_ft[-1])
        grid = np.arange(13.0, 23.5, 0.5)
        shapes = ha.derivative_shapes(g, np.radians(grid), mach, "modified_newtonian", x_ref)
        band = ext.coefficients(np.radians([24.0, 27.0]), np.full(2, mach), band=True).band
        for q in ("CL", "CD", "CM"):
            n = CubicSpline(grid, shapes[q])
            t15 = table.coefficients(15 * D2R, mach)
            f = FIELD[q]
            q15 = float(getattr(t15, f))
            s15 = float(getattr(t15, SLOPE_FIELD[q])) * D2R
            pred = q15 + s15 / n(15.0, 1) * (n(np.array([18.0, 21.0])) - n(15.0))
            truth = np.array(
                [float(getattr(table.coefficients(x * D2R, mach), f)) for x in (18.0, 21.0)]
            )
            err = np.abs(pred - truth)
            assert (err <= np.asarray(getattr(band, f)) + 1e-4).all(), (
                q,
                mach,
                err,
                getattr(band, f),
            )


def test_array_and_scalar_agree(ext):
    a = np.radians([30.0, 45.0, 10.0, 21.0, 50.0, 62.0, -4.0])
    m = np.array([20.0, 27.0, 0.3, 24.0, 3.0, 12.0, 30.0])
    c = ext.coefficients(a, m)
    for i in range(a.size):
        s = ext.coefficients(float(a[i]), float(m[i]))
        for name in _field_values(c):
            assert float(getattr(s, name)) == pytest.approx(float(getattr(c, name)[i]), rel=1e-12)
        assert s.outside_validity == bool(c.outside_validity[i])
        assert s.extrapolated == bool(c.extrapolated[i])


def test_quantities_have_fields():
    assert set(FIELD) == set(QUANTITIES)
