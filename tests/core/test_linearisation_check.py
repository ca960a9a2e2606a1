"""The implemented second-order alpha model (Eqs. 4.8-4.11, StabilityModel.coefficients) against
numerical integration of the nonlinear planar equations (Eqs. 4.1-4.6) with the same GHAME
aerodynamics (reentry_gms.validation.linearisation_check; method and numbers in docs/stability.md).

Bounds are the measured values (docs/stability.md, "Linear model vs nonlinear planar simulation")
with a margin; the negative checks show that a 20 % error in omega0 (or 20 % in omega1) breaks them.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from reentry_gms.io.trajectory_file import load_trajectory
from reentry_gms.paths import default_trajectory
from reentry_gms.stability.model import StabilityModel
from reentry_gms.validation.linearisation_check import (
    ENVELOPE_FLOOR,
    PlanarEntryModel,
    check_window,
    compare_responses,
    linear_envelope,
    linear_response,
    zero_crossings,
)

D = (0.1 * math.pi / 180.0, 0.01 * math.pi / 180.0)


@pytest.fixture(scope="module")
def planar():
    return PlanarEntryModel(StabilityModel.default(), load_trajectory(default_trajectory()))


@pytest.fixture(scope="module")
def late(planar):
    """Mid-to-late entry, 1200-1280 s: ~1.7 cycles of the short-period-like alpha oscillation."""
    return check_window(planar, 1200.0, 80.0, D)


@pytest.fixture(scope="module")
def early(planar):
    """Near 225 s: density 4e-8 kg/m^3, period ~3000 s; 150 s of slow pitch motion."""
    return check_window(planar, 225.0, 150.0, D[-1:])


def _metrics(w, omega1, omega0):
    """Linear solution for given coefficients on the window's grid, compared with the window's
    nonlinear difference (smallest perturbation)."""
    a, da = linear_response(w.xi, omega1, omega0)
    k = (-omega1 + np.sqrt((omega1**2 - 4.0 * omega0).astype(complex))) / 2.0
    k = np.where(k.imag < 0, np.conj(k), k)
    return compare_responses(w.t, w.nonlinear[-1], a, w.period, linear_envelope(a, da, k))


# -- oracles for the numerical pieces --------------------------------------------------------
def test_linear_response_matches_exact_damped_cosine():
    xi = np.linspace(0.0, 400.0, 2001)
    w1, w0 = 0.02, 0.01  # a'' + 0.02 a' + 0.01 a = 0, a(0)=1, a'(0)=0
    a, da = linear_response(xi, np.full_like(xi, w1), np.full_like(xi, w0))
    s, w = -w1 / 2.0, math.sqrt(w0 - w1**2 / 4.0)
    exact = np.exp(s * xi) * (np.cos(w * xi) - s / w * np.sin(w * xi))
    assert np.max(np.abs(a - exact)) < 1e-8
    env = linear_envelope(a, da, np.full(xi.size, complex(s, w)))
    assert np.allclose(env * np.exp(-s * xi), env[0] * np.ones_like(xi), rtol=1e-7)


def test_zero_crossings_and_metrics_on_known_functions():
    t = np.linspace(0.0, 10.0, 4001)
    y = np.cos(t)
    z = zero_crossings(t, y)
    assert np.allclose(z, [math.pi / 2, 3 * math.pi / 2, 5 * math.pi / 2], atol=1e-5)
    period = np.full_like(t, 2 * math.pi)
    c = compare_responses(t, np.cos(t - 0.1), y, period, np.ones_like(t))
    assert np.allclose(c.crossing_error, 0.1 / (2 * math.pi), atol=1e-5)
    assert c.same_crossing_count
    assert abs(c.max_abs_error - 2 * math.sin(0.05)) < 1e-4
    # below the envelope floor crossings are not counted
    c2 = compare_responses(t, y, y, period, np.full_like(t, ENVELOPE_FLOOR / 2))
    assert c2.crossings_linear.size == 0 and math.isnan(c2.max_crossing_error)


# -- the check itself ------------------------------------------------------------------------
def test_nominal_run_holds_the_reference_schedule(late, early):
    for w in (late, early):
        assert w.nominal_alpha_error < 1e-7  # rad (measured <= 2e-8)
        assert w.initial_slope < 1e-9  # a'(xi0) = 0 by construction (measured <= 3e-13)
    assert late.nominal_altitude_drift < 100.0  # m (measured 2 m; 17 m over 1200-1500 s)


def test_late_window_agrees_with_nonlinear_simulation(late):
    """1200-1280 s, d = 0.01 deg: measured max error 2.06e-2, RMS 1.13e-2 of the initial
    perturbation, 3 zero crossings within 0.002 of a local period."""
    c = late.comparisons[-1]
    assert c.max_abs_error < 0.03
    assert c.rms_error < 0.02
    assert c.same_crossing_count and c.crossings_linear.size >= 2
    assert c.max_crossing_error < 0.02
    # linearity: 0.1 deg and 0.01 deg differences agree per unit perturbation (measured 9.8e-4)
    assert late.linearity < 3e-3
    assert late.comparisons[0].max_abs_error < 0.03


def test_early_window_agrees_with_nonlinear_simulation(early):
    """225-375 s: measured max error 1.9e-4 of the initial perturbation (no zero crossing:
    the local period is ~3000 s)."""
    assert early.comparisons[-1].max_abs_error < 2e-3


def test_comparison_detects_omega0_off_by_20_percent(late, early):
    """Measured with 1.2 omega0: late max error 0.30, crossings off by 0.11 period; early 1.2e-2."""
    good = _metrics(late, late.omega1, late.omega0)
    bad = _metrics(late, late.omega1, 1.2 * late.omega0)
    assert good.max_abs_error < 0.03 and good.max_crossing_error < 0.02
    assert bad.max_abs_error > 0.03 and bad.max_crossing_error > 0.02
    bad_early = _metrics(early, early.omega1, 1.2 * early.omega0)
    assert bad_early.max_abs_error > 2e-3


def test_comparison_detects_omega1_off_by_20_percent(late):
    """Measured with 1.2 omega1: late max error 5.2e-2."""
    bad = _metrics(late, 1.2 * late.omega1, late.omega0)
    assert bad.max_abs_error > 0.03
