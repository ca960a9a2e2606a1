"""MIL-F-8785C Class III Cat B Levels, worked by hand from the spec tables (facts note), with the
boundaries (inclusive limits) and "worse than Level 3" as its own result (4)."""

from __future__ import annotations

import math

import pytest

from reentry_gms.stability import handling_qualities as hq
from reentry_gms.stability.modes import pair_figures, single_figures


@pytest.fixture(scope="module")
def spec():
    return hq.load_spec()


@pytest.mark.parametrize(
    "zeta, omega_n, n_alpha, level",
    [
        (0.30, 1.0, 1.0, 1),  # zeta at the L1 minimum; CAP 1.0 inside 0.085..3.6
        (0.2999, 1.0, 1.0, 2),  # just below -> L2
        (0.20, 1.0, 1.0, 2),  # L2 boundary
        (0.15, 1.0, 1.0, 3),  # L3 boundary
        (0.1499, 1.0, 1.0, 4),  # worse than Level 3
        (2.0, 1.0, 1.0, 1),  # upper zeta boundary for L1/L2
        (2.01, 1.0, 1.0, 3),  # above 2.0: only L3 has no max
        (0.5, 0.3, 1.0, 1),  # CAP 0.09 >= 0.085 -> L1
        (0.5, 0.2915, 1.0, 2),  # CAP 0.0850 - -> L2 (0.08497)
        (0.5, 1.0, 0.1, 2),  # CAP 10 = the L2 maximum, inclusive
        (0.5, 1.0, 0.09, 3),  # CAP 11.1 > 10: Level 3 (no upper line)
        (0.5, 0.1, 10.0, 4),  # CAP 0.001 < 0.038 -> worse than Level 3
    ],
)
def test_short_period(spec, zeta, omega_n, n_alpha, level):
    got, crit, reason = hq.short_period_level(zeta, omega_n, n_alpha, spec)
    assert got == level, reason


def test_short_period_cap_boundary_exact(spec):
    # CAP = 0.038 exactly (omega^2 = 0.038, n/alpha = 1): Level 2 minimum, inclusive
    assert hq.short_period_level(0.5, math.sqrt(0.038) * (1 + 1e-12), 1.0, spec)[0] == 2
    assert hq.short_period_level(0.5, math.sqrt(0.038) * (1 - 1e-9), 1.0, spec)[0] == 4


@pytest.mark.parametrize(
    "zeta, omega_n, level",
    [
        (0.08, 1.875, 1),  # zeta 0.08, zeta*omega 0.15: both at L1 minima
        (0.08, 1.8, 2),  # zeta*omega 0.144 < 0.15 -> L2 (>= 0.05)
        (0.02, 2.5, 2),  # zeta 0.02, zeta*omega 0.05: L2 minima
        (0.019, 5.0, 3),  # zeta < 0.02 but >= 0 with omega >= 0.4 -> L3
        (0.0, 0.4, 3),  # L3 boundary
        (0.5, 0.39, 4),  # omega below 0.4 -> fails every Level
        (-0.01, 1.0, 4),  # unstable
    ],
)
def test_dutch_roll(spec, zeta, omega_n, level):
    assert hq.dutch_roll_level(zeta, omega_n, spec)[0] == level


@pytest.mark.parametrize(
    "tr, level", [(1.4, 1), (1.41, 2), (3.0, 2), (3.01, 3), (10.0, 3), (10.01, 4), (750.0, 4)]
)
def test_roll_time_constant(spec, tr, level):
    assert hq.roll_level(-1.0 / tr, spec)[0] == level


def test_divergent_roll_is_worse_than_level_3(spec):
    assert hq.roll_level(0.01, spec)[0] == 4


@pytest.mark.parametrize(
    "t2, level", [(20.0, 1), (19.9, 2), (8.0, 2), (7.9, 3), (4.0, 3), (3.9, 4), (300.0, 1)]
)
def test_spiral_time_to_double(spec, t2, level):
    assert hq.spiral_level(math.log(2) / t2, spec)[0] == level


def test_stable_spiral_meets_level_1(spec):
    assert hq.spiral_level(-0.01, spec)[0] == 1


def test_phugoid(spec):
    def rate(k1, k2):
        return hq.phugoid_level(pair_figures("phugoid", k1, k2, 0.01), spec)[0]

    w, z = 0.05, 0.04  # zeta exactly 0.04: the L1 minimum
    k = complex(-z * w, w * math.sqrt(1 - z**2))
    assert rate(k, k.conjugate()) == 1
    assert rate(complex(-0.001, 0.05), complex(-0.001, -0.05)) == 2  # zeta 0.02 < 0.04
    s = math.log(2) / 55.0
    assert rate(complex(s, 0.05), complex(s, -0.05)) == 3  # T2 = 55 s exactly
    assert rate(complex(1.01 * s, 0.05), complex(1.01 * s, -0.05)) == 4
    assert rate(complex(-0.01), complex(-0.02)) == 1  # stable real pair (zeta >= 1)
    assert rate(complex(0.5 * s), complex(-0.02)) == 3  # one divergent real root, T2 110 s


def test_overall_is_worst_and_phugoid_excluded_by_default(spec):
    modes = {
        "short_period": pair_figures("short_period", -0.5 + 1j, -0.5 - 1j, 0.01),
        "phugoid": pair_figures("phugoid", 0.1 + 0.1j, 0.1 - 0.1j, 0.01),
        "roll": single_figures("roll", -1.0, False, 1.0),
        "spiral": single_figures("spiral", -0.01, False, 1.0),
        "dutch_roll": pair_figures("dutch_roll", -0.1 + 1j, -0.1 - 1j, 0.01),
    }
    rated = hq.rate_modes(modes, 20.0, spec, 5e3)  # CAP 1.25/20 = 0.0625 -> SP L2
    assert rated["short_period"].level == 2
    assert rated["phugoid"].level == 4
    assert rated["roll"].level == 1 and rated["spiral"].level == 1
    assert rated["dutch_roll"].level == 2  # zeta 0.0995, zeta*omega 0.1 < 0.15
    assert hq.overall_level(rated, spec) == 2
    assert "CAP" in rated["short_period"].reason
