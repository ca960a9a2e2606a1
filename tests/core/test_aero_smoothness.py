"""The extended deck (model: consistent) is C2 in alpha and Mach for every coefficient: no jump
of the first or second derivative at any Mach column, table node, the 21 deg seam or a blend
knot; the thesis' deck (model: thesis, linear in Mach as printed) keeps its slope jumps. The
modal roots, smooth functions of the coefficients away from repeated roots, then show no jump
at a Mach column either."""

from __future__ import annotations

import numpy as np
import pytest

from reentry_gms.io.trajectory_file import load_trajectory
from reentry_gms.paths import default_trajectory
from reentry_gms.stability.aero_extension import FIELD, SLOPE_FIELD
from reentry_gms.stability.model import StabilityModel
from reentry_gms.stability.modes import MODE_NAMES as MODES

D2R = np.pi / 180.0
VALUE_FIELDS = tuple(FIELD.values())
SLOPES = tuple(SLOPE_FIELD.values())


@pytest.fixture(scope="module")
def ext():
    return StabilityModel.default(model="consistent").aero


@pytest.fixture(scope="module")
def thesis():
    return StabilityModel.default(model="thesis").aero


def _jumps(f, x0: float, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One-sided first and second differences of f (-> (nq, n) arrays) left and right of x0:
    (jump of f', jump of f'', scale of f'')."""
    x = x0 + h * np.array([-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0])
    y = f(x)  # (nq, 7)
    d1_l = (3 * y[:, 3] - 4 * y[:, 2] + y[:, 1]) / (2 * h)  # second-order one-sided
    d1_r = (-3 * y[:, 3] + 4 * y[:, 4] - y[:, 5]) / (2 * h)
    d2_l = (2 * y[:, 3] - 5 * y[:, 2] + 4 * y[:, 1] - y[:, 0]) / h**2
    d2_r = (2 * y[:, 3] - 5 * y[:, 4] + 4 * y[:, 5] - y[:, 6]) / h**2
    return np.abs(d1_r - d1_l), np.abs(d2_r - d2_l), np.maximum(np.abs(d2_l), np.abs(d2_r))


def _noise(f, x0: float, spacing: float = 1e-7) -> np.ndarray:
    """The rounding noise of each quantity near x0 (-> (nq,)), measured: fourth differences of f
    over 12 points spaced ``spacing`` apart on each side of x0 (never across it), where a smooth
    function's own fourth difference is ~spacing^4 times its fourth derivative (nothing); for
    independent noise of rms d the fourth difference has rms sqrt(70) d. A quantity computed
    through an eigenvalue solver and a trim iteration carries their noise (about eps |A|, not
    eps |f|: a small root of a matrix with large entries has a large relative error), and that
    differs between CPUs and BLAS builds."""
    k = np.arange(12.0)
    sides = [f(x0 - 1e-6 - spacing * k), f(x0 + 1e-6 + spacing * k)]
    d4 = np.concatenate([np.diff(y, n=4, axis=1) for y in sides], axis=1)
    return np.sqrt(np.mean(d4**2, axis=1) / 70.0)


def _kinks(f, x0: float, h: float, names, curvature: bool = True) -> list[str]:
    """Quantities whose first or second derivative jumps at x0. One-sided differences of a C2
    function differ across x0 only by their truncation, O(h^2) for the slope and O(h) for the
    curvature, which halving h reduces 4x and 2x; a real jump stays. Flagged: not reduced
    (ratio above 0.5 for the slope, 0.75 for the curvature) and above the floor: rounding
    (1e-12 |f| / h and 1e-10 |f| / h^2), ten times the measured noise d of f (``_noise``) carried
    through the stencils at h/2 (rms sqrt(70) d / h for the slope jump, sqrt(84) d / (h/2)^2 for
    the curvature jump), and 1e-3 of the curvature, ten times below the 0.7-2.2 % the issue
    measured."""
    j1a, j2a, s2 = _jumps(f, x0, h)
    j1b, j2b, _ = _jumps(f, x0, h / 2)
    scale = np.abs(f(np.array([x0])))[:, 0] + 1e-9
    d = _noise(f, x0)
    floor1 = 1e-12 * scale / h + 10 * np.sqrt(70) * d / h + 1e-9 * s2 * h
    floor2 = 1e-10 * scale / h**2 + 10 * np.sqrt(84) * d / (h / 2) ** 2 + 1e-3 * s2
    bad1 = (j1b > 0.5 * j1a) & (j1b > floor1)
    bad2 = (j2b > 0.75 * j2a) & (j2b > floor2) & curvature
    return [n for n, b1, b2 in zip(names, bad1, bad2, strict=True) if b1 or b2]


def _stack(c, names) -> np.ndarray:
    return np.stack([np.asarray(getattr(c, n), dtype=float) for n in names])


@pytest.mark.parametrize("alpha_deg", [10.0, 19.0, 25.0, 45.0])
def test_c2_across_every_mach_column(ext, thesis, alpha_deg):
    names = VALUE_FIELDS + SLOPES
    gaps = np.diff(ext.mach)
    for j, m0 in enumerate(ext.mach[1:], start=1):
        right = gaps[j] if j < gaps.size else 1.0
        h = min(0.01, 0.05 * min(gaps[j - 1], right))  # the stencil inside the cells

        def f(m):
            return _stack(ext.coefficients(np.full(m.size, alpha_deg * D2R), m), names)

        assert _kinks(f, float(m0), h, names) == [], m0

    # the thesis' deck is linear in Mach: its Mach slope jumps at the columns (issue: dP/dMach
    # -0.027 -> -0.010 at Mach 12), found by the same check
    def g(m):
        return _stack(thesis.coefficients(np.full(m.size, alpha_deg * D2R), m), ("cl", "cm"))

    assert _kinks(g, 12.0, 0.01, ("cl", "cm")) != []


@pytest.mark.parametrize("mach", [3.5, 6.0, 9.0, 18.0, 24.0, 28.5])
def test_c2_across_every_alpha_knot_and_the_21_deg_seam(ext, mach):
    # issue: Cm_q, CY_beta, Cl_beta, Cn_beta, Cl_p, Cl_r, Cn_p, Cn_r had curvature jumps of
    # 0.7-2.2 % at the blend's knots (cubic Hermite pieces on 2 deg knots); the h taper is now
    # evaluated exactly, so the curvature is continuous at every knot and at 21 deg
    knots = np.concatenate([ext.alpha_deg[1:], np.arange(23.0, 60.0, 2.0)])
    for a0 in knots:

        def f(a_deg):
            return _stack(ext.coefficients(a_deg * D2R, np.full(a_deg.size, mach)), VALUE_FIELDS)

        assert _kinks(f, float(a0), 0.01, VALUE_FIELDS) == [], a0


def test_roots_have_no_jump_at_a_mach_column():
    # A flight state of the entry (t = 1358 s: Mach 11.8, next to the Mach-12 column where the
    # issue saw the consistent phugoid real part jump 2.3x in one second) moved in Mach across
    # each column 3, 6, 12, 24 with everything else held. Bound: the roots are smooth functions
    # of the coefficients (no repeated root here); the coefficients are C2 in Mach, their Mach
    # slopes (in M_V) C1, so the roots are C1: no jump of their Mach slope, by the same
    # step-halving check as the coefficients' (the one-sided differences' mismatch falls with
    # h; a kink's does not). Their curvature may jump (a cubic spline's third derivative does).
    # The thesis' deck (linear in Mach) fails the slope check.
    entry = load_trajectory(default_trajectory())
    i = int(np.searchsorted(entry.t, 1358.0))
    base = {k: float(v[i]) for k, v in entry.data.items()}

    def roots(model):
        def f(mach):
            rows = []
            for m in mach:
                r = model.evaluate({**base, "mach": float(m)})
                assert r.valid
                k = [np.sort_complex(np.asarray(r.modes[n].roots))[-1] for n in sorted(r.modes)]
                rows.append(np.concatenate([np.real(k), np.imag(k)]))
            return np.asarray(rows).T

        return f

    names = [f"{n}.{p}" for p in ("re", "im") for n in sorted(MODES)]
    cons = roots(StabilityModel.default(model="consistent"))
    for col in (3.0, 6.0, 12.0, 24.0):
        assert _kinks(cons, col, 0.02, names, curvature=False) == [], col
    th = roots(StabilityModel.default(model="thesis"))
    assert _kinks(th, 12.0, 0.02, names, curvature=False) != []


def test_trimmed_sixdof_roots_have_no_jump_at_a_mach_column():
    # The same state and check for model sixdof: its roots also depend on the trim (elevon
    # CMDE, CLDE; aileron and rudder), so the control-derivative tables must be C2 in Mach
    # too (bilinear tables kink the trimmed roots at every column). Step 0.01 (0.02 for the
    # 4-state roots): the 9x9 eigenvalues' rounding and the trim iterations leave a ~1e-9 slope
    # mismatch (1e-6 of the slope) that halving 0.02 -> 0.01 reduces only 1.8x, 0.01 -> 0.005
    # 3.1x; the bilinear tables' kinks (e.g. at Mach 3) do not fall with h.
    entry = load_trajectory(default_trajectory())
    i = int(np.searchsorted(entry.t, 1358.0))
    base = {k: float(v[i]) for k, v in entry.data.items()}
    model = StabilityModel.default(model="sixdof")

    def f(mach):
        rows = []
        for m in mach:
            r = model.evaluate({**base, "mach": float(m)})
            assert r.valid and r.sixdof is not None
            lam = np.asarray(r.sixdof.eigenvalues)
            k = np.sort_complex(lam[lam.imag >= 0])
            rows.append(np.concatenate([np.real(k), np.imag(k), r.sixdof.controls]))
        return np.asarray(rows).T

    probe = f(np.array([base["mach"]]))
    names = [f"row{j}" for j in range(probe.shape[0])]
    for col in (3.0, 6.0, 12.0, 24.0):
        assert _kinks(f, col, 0.01, names, curvature=False) == [], col
