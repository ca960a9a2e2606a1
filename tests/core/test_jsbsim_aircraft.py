"""The generated JSBSim aircraft: it loads in real JSBSim, and JSBSim's coefficients, forces, mass
properties and gravity at a state equal the project's (to the tables' interpolation accuracy)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reentry_gms.stability.longitudinal import EARTH_MU, EARTH_RADIUS
from reentry_gms.stability.rigid_body import RigidBody
from reentry_gms.units import FT, LBF, SLUG_FT2
from reentry_gms.validation.jsbsim_aircraft import (
    CONTROL_TABLES,
    TABLES,
    AircraftSpecError,
    bilinear,
    coefficient_tables,
    tabulation_error,
    write_aircraft,
)
from reentry_gms.validation.jsbsim_run import BodyState, JsbsimGhame

ALPHA = np.arange(14.0, 46.0 + 1e-9, 0.5)
MACH = np.arange(10.0, 26.0 + 1e-9, 0.5)


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    model = RigidBody.default()
    root = tmp_path_factory.mktemp("jsbsim_root")
    files = write_aircraft(root, model.vehicle, model.aero, ALPHA, MACH, controls=model.controls)
    return model, files, JsbsimGhame(files)


def test_written_only_under_the_root(setup):
    _, files, _ = setup
    written = [p for p in files.root.rglob("*") if p.is_file()]
    assert written == [files.root / "aircraft" / "GHAME" / "GHAME.xml"]


@pytest.mark.parametrize(
    "alpha_deg, mach", [(14.2, 10.3), (21.0, 12.0), (31.6, 15.05), (40.1, 22.7), (45.0, 25.3)]
)
def test_coefficients_equal_the_projects(setup, alpha_deg, mach):
    model, files, sim = setup
    h = 58_000.0
    speed = mach * float(model.atmosphere(h).speed_of_sound[0])
    a = math.radians(alpha_deg)
    x0 = (speed, 0.0, h, a, 0.0, -0.5, 0.0, 0.001, 0.0)
    sim.set_state(BodyState.from_reference(x0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)))
    f = sim.fdm
    # JSBSim's gas constant for air (1716.56 ft lbf/(slug R)) is the project's to 3e-6
    assert f["velocities/mach"] == pytest.approx(mach, rel=3e-6)
    mach = f["velocities/mach"]
    assert f["aero/alpha-deg"] == pytest.approx(alpha_deg, rel=1e-12)
    exact = model.aero.coefficients(a, mach)
    tables = coefficient_tables(model.aero, files.alpha_deg, files.mach, model.controls)
    err = tabulation_error(model.aero, files.alpha_deg, files.mach)
    for name, field in TABLES.items():
        got = f[f"aero/coefficient/{name}"]
        # JSBSim's lookup is the bilinear interpolant of the tables (to rounding) ...
        lin = bilinear(tables[name], files.alpha_deg, files.mach, alpha_deg, mach)
        assert got == pytest.approx(lin, rel=1e-9, abs=1e-13), name
        # ... which is the project's coefficient to the interpolation error measured on the grid
        tol = 1.05 * err[name]["max_abs"] + 1e-12
        assert abs(got - float(getattr(exact, field))) <= tol, name
    # the control derivatives: JSBSim's lookup is the bilinear interpolant of the tables, which
    # hold rigid_body.ControlTables (a C2 surface) at the nodes; between them the two differ by
    # the interpolation error, bounded by the spread of the surrounding nodes
    ctl = model.controls.evaluate(np.array(a), np.array(mach))
    ia = int(np.clip(np.searchsorted(files.alpha_deg, alpha_deg) - 1, 0, files.alpha_deg.size - 2))
    im = int(np.clip(np.searchsorted(files.mach, mach) - 1, 0, files.mach.size - 2))
    for name in CONTROL_TABLES:
        got = f[f"aero/coefficient/{name}"]
        lin = bilinear(tables[name], files.alpha_deg, files.mach, alpha_deg, mach)
        assert got == pytest.approx(lin, rel=1e-9, abs=1e-13), name
        cell = tables[name][ia : ia + 2, im : im + 2]
        assert abs(got - float(ctl[name][0])) <= np.ptp(cell) + 1e-12, name
    # the normal force is -qbar S (CD sin a + CL cos a) with the project's density
    qbar = 0.5 * float(model.atmosphere(h).density[0]) * speed**2
    cl, cd = f["aero/coefficient/CL"], f["aero/coefficient/CD"]
    fz = (f["aero/force-moment/z-drag"] + f["aero/force-moment/z-lift"]) * LBF
    s = model.vehicle.reference_area
    assert fz == pytest.approx(-qbar * s * (cd * math.sin(a) + cl * math.cos(a)), rel=1e-6)


def test_tabulation_error_is_small(setup):
    """On 0.5 deg x 0.5 Mach cells. Measured with the C2 deck: CL 7.0e-5, Cm 2.6e-4 (at 46 deg
    between Mach 10 and 11, where Cm changes from -0.067 to -0.050: curvature in Mach, which the
    deck linear in Mach did not have and bilinear tables reproduced exactly: CL 2.5e-5, Cm 1e-5),
    every table < 4e-3 of its largest value; the check itself uses 0.1 x 0.1 cells."""
    model, files, _ = setup
    err = tabulation_error(model.aero, files.alpha_deg, files.mach)
    assert err["CL"]["max_abs"] < 1e-4
    assert err["CM"]["max_abs"] < 4e-4
    for name, e in err.items():
        assert e["max_abs"] < 5e-3 * e["scale"], name


def test_mass_properties_and_planet(setup):
    model, _, sim = setup
    veh = model.vehicle
    x0 = (5000.0, -0.01, 60_000.0, 0.6, 0.0, -0.7, 0.0, 0.0, 0.0)
    sim.set_state(BodyState.from_reference(x0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), heading=1.0))
    f = sim.fdm
    assert f["inertia/ixx-slugs_ft2"] * SLUG_FT2 == pytest.approx(veh.ixx, rel=1e-6)
    assert f["inertia/izz-slugs_ft2"] * SLUG_FT2 == pytest.approx(veh.izz, rel=1e-6)
    # JSBSim reports the tensor's element J13 = -integral(x z dm): the vehicle file's Ixz, negated
    assert f["inertia/ixz-slugs_ft2"] * SLUG_FT2 == pytest.approx(-veh.ixz, rel=1e-6)
    assert f["inertial/sea-level-radius_ft"] * FT == pytest.approx(EARTH_RADIUS, rel=1e-8)
    g = EARTH_MU / (EARTH_RADIUS + 60_000.0) ** 2
    assert f["accelerations/gravity-ft_sec2"] * FT == pytest.approx(g, rel=1e-6)


def test_bad_breakpoints(tmp_path, setup):
    model, _, _ = setup
    with pytest.raises(AircraftSpecError, match="alpha_deg"):
        write_aircraft(tmp_path, model.vehicle, model.aero, np.array([5.0, 3.0]), MACH)
    with pytest.raises(AircraftSpecError, match="moment_frame"):
        write_aircraft(tmp_path, model.vehicle, model.aero, ALPHA, MACH, moment_frame="WIND")
