"""Atmosphere models: USSA76 (pyatmos coesa76) spline and its d rho/dh; Betts' exponential."""

from __future__ import annotations

import numpy as np
import pytest

from reentry_gms.atmosphere import (
    BETTS_RHO0,
    BETTS_SCALE_HEIGHT,
    USSA76,
    BettsExponential,
    coesa76_raw,
    get_atmosphere,
    ussa76,
)
from reentry_gms.units import FT, G0

R_AIR = 287.05287
EARTH_R0 = 6_356_766.0  # [m] USSA76 effective Earth radius for geopotential altitude


def test_ussa76_matches_pyatmos_between_nodes_over_whole_entry():
    # random altitudes (not on the 250 m nodes), 0 .. 450,000 ft (entry starts at 400,000 ft)
    h = np.random.default_rng(1).uniform(0.0, 450_000 * FT, 400)
    rho, temp, p = coesa76_raw(h)
    s = ussa76(h)
    assert np.max(np.abs(s.density / rho - 1)) < 1e-3
    assert np.max(np.abs(s.temperature - temp)) < 0.1
    assert np.max(np.abs(s.pressure / p - 1)) < 1e-3
    assert np.all(np.isfinite(s.speed_of_sound)) and np.all(s.speed_of_sound > 250)


def test_ussa76_sea_level_and_400kft():
    s = ussa76([0.0, 400_000 * FT])
    assert s.density[0] == pytest.approx(1.225, rel=1e-4)
    assert s.temperature[0] == pytest.approx(288.15, abs=1e-6)
    assert s.pressure[0] == pytest.approx(101_325.0, rel=1e-6)
    assert s.speed_of_sound[0] == pytest.approx(340.294, abs=1e-2)
    assert 1e-8 < s.density[1] < 3e-8  # 121.9 km


def test_density_gradient_is_hydrostatic_in_isothermal_layer():
    # 11..20 km: T = 216.65 K, d ln rho / dz = -g0 (r0 / (r0 + z))^2 / (R T) exactly
    z = np.array([12_000.0, 15_000.0, 18_500.0])
    s = ussa76(z)
    exact = -G0 * (EARTH_R0 / (EARTH_R0 + z)) ** 2 / (R_AIR * 216.65)
    assert np.allclose(s.density_gradient / s.density, exact, rtol=2e-3)


def test_density_gradient_matches_finite_difference_of_pyatmos():
    h = np.array([30_000.0, 50_000.0, 70_000.0, 95_000.0, 121_920.0])
    dh = 50.0
    fd = (coesa76_raw(h + dh)[0] - coesa76_raw(h - dh)[0]) / (2 * dh)
    assert np.allclose(USSA76().density_gradient(h), fd, rtol=2e-2)


def test_betts_exponential_is_exact():
    atm = get_atmosphere("betts_exponential")
    h = np.array([0.0, 80_000 * FT, 260_000 * FT])
    s = atm(h)
    assert s.density[0] == pytest.approx(0.002378 * 515.378818, rel=1e-6)  # slug/ft^3 -> kg/m^3
    assert np.allclose(s.density, BETTS_RHO0 * np.exp(-h / BETTS_SCALE_HEIGHT), rtol=1e-14)
    assert np.allclose(s.density_gradient, -s.density / BETTS_SCALE_HEIGHT, rtol=1e-14)


@pytest.mark.parametrize("model", [USSA76(), BettsExponential()])
def test_casadi_density_equals_numpy_density(model):
    import casadi as ca

    x = ca.SX.sym("h")
    f = ca.Function("rho", [x], [model.casadi_density(x)])
    h = np.linspace(1_000.0, 140_000.0, 37)
    got = np.array([float(f(v)) for v in h])
    assert np.allclose(got, model.density(h), rtol=1e-10)


def test_unknown_atmosphere_named():
    with pytest.raises(ValueError, match="nrlmsise"):
        get_atmosphere("nrlmsise")


def test_ussa76_does_not_import_pyatmos_heavy_models():
    """Found: building a StabilityModel imported all of pyatmos (astropy, pandas, numba for its
    NRLMSISE-00/JB2008 models: 7-16 s of every node's start on the loaded machine). Only its
    coesa76 module is imported now, and removed after, so a full ``import pyatmos`` would run."""
    _in_a_fresh_interpreter(
        "import sys\n"
        "from reentry_gms.atmosphere import USSA76\n"
        "rho = USSA76()(80_000.0).density[0]\n"
        "heavy = sorted({m.split('.')[0] for m in sys.modules} & {'astropy', 'pandas', 'numba'})\n"
        "assert not heavy and 'pyatmos' not in sys.modules, heavy\n"
        "assert 1e-5 < rho < 3e-5, rho\n"
    )


def test_coesa76_finds_its_data_without_importing_pkg_resources():
    """pkg_resources took 0.3-0.5 s of every model build (it scans every installed
    distribution) for one ``resource_filename('pyatmos', 'data/')``: that call is answered from
    the package's directory, the same path pkg_resources gives, and nothing is left registered
    (a later ``import pkg_resources`` is the real one). With pkg_resources imported first, it is
    the one used, and the densities are the same."""
    _in_a_fresh_interpreter(
        "import sys\n"
        "from reentry_gms.atmosphere import _package_file, coesa76_raw\n"
        "rho = coesa76_raw([80_000.0, 300_000.0])[0]\n"
        "assert 'pkg_resources' not in sys.modules and 'pyatmos' not in sys.modules\n"
        "import pkg_resources\n"
        "assert hasattr(pkg_resources, 'working_set')  # the real one\n"
        "real = pkg_resources.resource_filename('pyatmos', 'data/')\n"
        "ours = _package_file('pyatmos', 'data/')\n"
        "assert ours == real, (ours, real)\n"
        "assert (coesa76_raw([80_000.0, 300_000.0])[0] == rho).all()\n"
    )


def _in_a_fresh_interpreter(code: str) -> None:
    """Run ``code`` in a new Python (what it imports is not this test process's)."""
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
