"""The GHAME deck extended beyond its tables with hypersonic impact theory.

Inside the tables (alpha -3..21 deg, Mach 0.4..24) the numbers are those of
:class:`~reentry_gms.stability.ghame_aero.GhameAero` (natural cubic spline in alpha, linear in
Mach, built-up totals). Outside, instead of the least-squares polynomials:

**alpha > 21 deg** (per tabulated Mach column j >= 3, the hypersonic columns), with N(alpha) the
panel method's value of the same quantity on the GHAME-like geometry
(:mod:`reentry_gms.stability.hypersonic_aero`), Q_e, Q_e' the table's value and end slope at
alpha_e = 21 deg, and h(alpha) = tau (1 - exp(-(alpha - alpha_e)/tau)), tau = 5 deg (h(alpha_e) = 0,
h'(alpha_e) = 1, h -> tau):

* ``slope`` (CL, CD, Cm): Q = Q_e + (Q_e'/N_e') (N - N_e), the panel shape scaled to the table's
  slope (no offset); value and slope continuous at 21 deg. For Cm the moment reference of N is
  the point x* at which the panel method's Cm slope, scaled by the CN slope ratio
  k = CN_table'/CN_panel', equals the table's Cm slope: the deck's (unknown) moment reference
  expressed as a static margin, so that Q_e'/N_e' = k for Cm as for CN (an additive blend, or
  a fixed reference, would make the Cm shape depend on an arbitrary point);
* ``value`` (CMQ, CYB, CLLP, CNR: the derivatives the panel method produces): Q = Q_e N/N_e +
  (Q_e' - Q_e N_e'/N_e) h, the panel shape scaled to the table's value, the slope mismatch tapered;
* ``taper`` (CLLB, CLLR, CNP, CNB, and every quantity on the columns below Mach 3):
  Q = Q_e + Q_e' h.
  Newtonian impact gives these nothing to scale: zero for a symmetric wing without dihedral
  (CLLB, CLLR, CNP), and a thin fin at beta = 0 has zero incidence, so the panel CNB is the body's
  destabilising moment only, of the opposite sign to the table's. Held with a C1 taper.

The alternative forms (``value`` for CL and CD, ``taper`` for Cm and the panel derivatives, the
thesis' least-squares ``fit`` for the taper quantities) and the Prandtl-Meyer lee side give the
uncertainty band (below). (Cm's ``value`` form is ill-conditioned: the panel Cm about x* passes
near zero.)

**Mach > 24** (per alpha): Q(alpha, M) = Q(alpha, 24) + s(alpha) g(M), s = the table's Mach slope
of the 12-24 segment at that alpha, and g(M) = (Cp_max(M) - Cp_max(24)) / Cp_max'(24)
(``cpmax``: Newtonian Mach dependence, which decays as 1/M^2 towards Mach independence); value and
slope continuous at Mach 24. Alternatives for the band: ``taper`` g = (M-24) - (M-24)^2/16 up to
Mach 32 then 4, and ``hold`` g = 0 (the thesis' held column, slope discontinuous).

Classical (Cp_max = 2) and modified Newtonian give the same extended coefficients: the blends use
the panel method's shape only, and Cp_max (a constant factor at one Mach) cancels. They differ in
the raw comparison with the table (docs/stability.md) and above Mach 24 (classical = ``hold``).

**Band** (``AeroCoefficients.band``, a field per coefficient): max |Q_variant - Q| over every
combination of lee-side law x alpha form x Mach form of that quantity. Zero inside the tables.

**Validity** (``outside_validity``): alpha above 60 deg or below -3 deg (polynomial fit, as the
thesis), Mach above 40, or alpha above 21 deg at Mach below 5 (Newtonian impact theory is a
hypersonic approximation): flagged per sample, values still given.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, make_dataclass, replace
from functools import lru_cache
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from reentry_gms.stability import hypersonic_aero as ha
from reentry_gms.stability.aero_surface import BicubicSurface, mach_basis, taper
from reentry_gms.stability.ghame_aero import (
    DEG_PER_RAD,
    EDGE_TOL,
    QUANTITIES,
    TOTALS,
    AeroCoefficients,
    GhameAero,
)

ALPHA_EDGE_DEG = 21.0
ALPHA_MAX_DEG = 60.0
MACH_MIN_NEWTONIAN = 5.0
MACH_MAX = 40.0
HYPERSONIC_MACH = 3.0  # columns from this Mach on get panel shapes
TAU_DEG = 5.0
MACH_TAPER = 8.0
SHAPE_ALPHA_DEG = np.arange(17.0, 63.0, 2.0)
LEE_METHODS = ("modified_newtonian", "modified_newtonian_pm")
MACH_FORMS = ("cpmax", "taper", "hold")
PRIMARY_FORM = {
    "CL": "slope",
    "CD": "slope",
    "CM": "slope",
    "CMQ": "value",
    "CYB": "value",
    "CLLP": "value",
    "CNR": "value",
    "CLLB": "taper",
    "CLLR": "taper",
    "CNP": "taper",
    "CNB": "taper",
}
ALTERNATIVE_FORM = {
    q: {"slope": "value", "value": "taper", "taper": "fit"}[f] for q, f in PRIMARY_FORM.items()
}
# Cm's value form divides by the panel Cm about x*, which passes near zero (x* is where the panel
# slope matches the nearly neutral table): ill-conditioned, it flips the sign of Cm_alpha. The
# alternative is the table's own slope tapered (no impact-theory information).
ALTERNATIVE_FORM["CM"] = "taper"
#: AeroCoefficients field of each deck quantity (values) and of the totals' alpha slopes
FIELD = {
    "CL": "cl",
    "CD": "cd",
    "CM": "cm",
    "CMQ": "cm_q",
    "CYB": "cy_beta",
    "CLLB": "cl_beta",
    "CNB": "cn_beta",
    "CLLP": "cl_p",
    "CLLR": "cl_r",
    "CNP": "cn_p",
    "CNR": "cn_r",
}
SLOPE_FIELD = {"CL": "cl_alpha", "CD": "cd_alpha", "CM": "cm_alpha"}
MACH_FIELD = {"CL": "cl_mach", "CD": "cd_mach", "CM": "cm_mach"}


@dataclass(frozen=True)
class AeroVariant:
    """One choice of the extension: lee-side law, alpha form (``primary`` or ``alternative``
    per quantity, see the module docstring) and Mach form."""

    lee: str = "modified_newtonian"
    alpha_forms: str = "primary"
    mach_form: str = "cpmax"

    @property
    def label(self) -> str:
        return f"{self.lee}/{self.alpha_forms}/{self.mach_form}"


PRIMARY = AeroVariant()
#: the variants the report runs the whole model with (one change from PRIMARY each)
REPORT_VARIANTS = {
    "primary": PRIMARY,
    "prandtl_meyer_lee": AeroVariant(lee="modified_newtonian_pm"),
    "alternative_alpha_forms": AeroVariant(alpha_forms="alternative"),
    "mach_taper": AeroVariant(mach_form="taper"),
    "mach_hold": AeroVariant(mach_form="hold"),
}


def _h(alpha_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The taper h(alpha) [deg] and h' [-] of the module docstring."""
    e = np.exp(-(alpha_deg - ALPHA_EDGE_DEG) / TAU_DEG)
    return TAU_DEG * (1.0 - e), e


def _cpmax_g_spline() -> CubicSpline:
    """g(M) = (Cp_max(M) - Cp_max(24)) / Cp_max'(24) as a cubic spline through its values every
    0.01 Mach, g'(24) = 1 imposed (C2, so the Mach continuation is C2; 1e-9 relative)."""
    m = np.linspace(24.0, 60.0, 3601)
    s24 = ha.cp_max_mach_slope(24.0)
    return CubicSpline(m, (ha.cp_max(m) - ha.cp_max(24.0)) / s24, bc_type=((1, 1.0), "natural"))


_G_SPLINE = _cpmax_g_spline()
_G_LISTS = (_G_SPLINE.x.tolist(), _G_SPLINE.c.T.tolist())
#: g'' at Mach 24 of the cpmax form (the Mach spline's end curvature matches it: C2 at 24)
_G_CPMAX_CURVATURE = float(_G_SPLINE(24.0, 2))
_TAPER = taper(ALPHA_EDGE_DEG, TAU_DEG)


def _mach_g_scalar(mach: float, form: str) -> tuple[float, float]:
    """_mach_g for one Mach number above 24 (pure Python)."""
    if form == "cpmax":
        ms, cs = _G_LISTS
        i = min(max(bisect.bisect_right(ms, mach) - 1, 0), len(ms) - 2)
        u = mach - ms[i]
        c3, c2, c1, c0 = cs[i]
        return c0 + u * (c1 + u * (c2 + u * c3)), c1 + u * (2.0 * c2 + 3.0 * u * c3)
    if form == "taper":
        d = min(mach - 24.0, MACH_TAPER)
        return d - d * d / (2.0 * MACH_TAPER), 1.0 - d / MACH_TAPER
    return 0.0, 0.0


def _mach_g(mach: np.ndarray, form: str) -> tuple[np.ndarray, np.ndarray]:
    """g(M), g'(M) of the Mach extension (0 at and below Mach 24)."""
    m24 = 24.0
    dm = np.maximum(mach - m24, 0.0)
    if form == "cpmax":
        m = np.clip(mach, 24.0, None)
        return _G_SPLINE(m), _G_SPLINE(m, 1)
    if form == "taper":
        d = np.minimum(dm, MACH_TAPER)
        return d - d * d / (2.0 * MACH_TAPER), 1.0 - d / MACH_TAPER
    if form == "hold":
        return np.zeros_like(dm), np.zeros_like(dm)
    raise ValueError(f"unknown Mach form {form!r}; known: {', '.join(MACH_FORMS)}")


@dataclass(frozen=True)
class PanelShapes:
    """Panel-method values N of every deck quantity on SHAPE_ALPHA_DEG, per hypersonic column:
    spline (alpha_deg -> (nq, nj)), x_ref_ft (nj,) the moment reference x* per column."""

    spline: CubicSpline
    x_ref_ft: np.ndarray
    mach: np.ndarray


@lru_cache(maxsize=8)
def panel_shapes(deck_path: str, lee: str) -> PanelShapes:
    """Panel shapes for the deck's hypersonic columns (cached per process: ~1 s)."""
    deck = GhameAero(deck_path)
    geom = ha.ghame_geometry(n_axial=20, n_azimuth=32)
    cols = np.flatnonzero(deck.mach >= HYPERSONIC_MACH)
    a_rad = np.radians(SHAPE_ALPHA_DEG)
    ae = math.radians(ALPHA_EDGE_DEG)
    out = np.zeros((SHAPE_ALPHA_DEG.size, len(QUANTITIES), len(cols)))
    xref = np.zeros(len(cols))
    for k, j in enumerate(cols):
        mj = float(deck.mach[j])
        # x*: static forces about the nose, the table's slopes at 21 deg
        f0 = ha.panel_forces(geom, np.array([ae - 1e-4, ae + 1e-4]), mj, lee)
        cn_p = f0.cl_lift * np.cos([ae - 1e-4, ae + 1e-4]) + f0.cd * np.sin([ae - 1e-4, ae + 1e-4])
        dcn_p = (cn_p[1] - cn_p[0]) / 2e-4
        dcm_nose = (f0.cm[1] - f0.cm[0]) / 2e-4
        t = deck.coefficients(ae, mj)
        dcn_t = (
            t.cl_alpha * math.cos(ae)
            - t.cl * math.sin(ae)
            + t.cd_alpha * math.sin(ae)
            + t.cd * math.cos(ae)
        )
        ratio = dcn_t / dcn_p
        # Cm about x (aft of the nose) = Cm_nose + (x / c) CN  (moment of the normal force)
        xref[k] = (t.cm_alpha / ratio - dcm_nose) * geom.chord / dcn_p
        s = ha.derivative_shapes(geom, a_rad, mj, lee, xref[k])
        for iq, q in enumerate(QUANTITIES):
            out[:, iq, k] = s[q]
    return PanelShapes(CubicSpline(SHAPE_ALPHA_DEG, out, axis=0), xref, deck.mach[cols])


@dataclass(frozen=True)
class _Blend:
    """Per variant, Q(alpha) = A + B N(alpha) + D h(alpha) + poly(alpha - 21 deg) on each column:
    the cubic part A + B N + poly stored exactly as cubic pieces on the knots (21, 23, ... 61
    deg; N is a cubic spline on the same knots, so the Hermite form of its values and slopes is
    exact): coef (nq, nj, nknots - 1, 4) ascending powers of alpha - knot [deg]; and taper D
    (nq, nj), the h term evaluated exactly (aero_surface), so each column is C2 beyond 21 deg."""

    knots: np.ndarray
    coef: np.ndarray
    taper: np.ndarray


class ExtendedGhameAero(GhameAero):
    """The GHAME deck + the hypersonic extension of the module docstring (``variant``)."""

    def __init__(self, deck_path: Path | str, variant: AeroVariant = PRIMARY, fit_degree=None):
        super().__init__(deck_path, fit_degree)
        for name, choices in (("lee", LEE_METHODS), ("mach_form", MACH_FORMS)):
            if getattr(variant, name) not in choices:
                raise ValueError(f"unknown {name} {getattr(variant, name)!r}; known: {choices}")
        if variant.alpha_forms not in ("primary", "alternative"):
            raise ValueError("alpha_forms must be 'primary' or 'alternative'")
        self.variant = variant
        self.method = f"ghame_tables+newtonian_extension({variant.label})"
        self._match_curvature()
        na = self.alpha_deg.size
        # the table's value and end slope [per deg] at 21 deg, per quantity and column
        self._edge_value = self._coef[:, :, na, 0]
        u = self.alpha_deg[-1] - self._edges[na - 1]
        c = self._coef[:, :, na - 1, :]
        self._edge_slope = c[..., 1] + u * (2.0 * c[..., 2] + 3.0 * u * c[..., 3])
        self._blends: dict[tuple[str, str], _Blend] = {}
        self._surfaces: dict[tuple[str, str], BicubicSurface] = {}
        # in Mach: the cardinal spline, C2 into the Newtonian continuation above Mach 24 (the
        # primary cpmax form's g''; the same basis for every variant, so the tables agree)
        self._mach_basis = mach_basis(self.mach, _G_CPMAX_CURVATURE)
        self._alpha_range = (float(self.alpha_deg[0]), float(self.alpha_deg[-1]))
        self._mach_range = (float(self.mach[0]), float(self.mach[-1]))

    def _match_curvature(self) -> None:
        """Refit the table's splines (natural at -3 deg) with the end curvature at 21 deg that the
        PRIMARY blend has there, so that every quantity is C2 at the seam (P, which holds alpha
        slopes, is then C1), on every column (below Mach 3 the taper's curvature).
        The blend's curvature is linear in the end slope s, c2 = ca s + cb, and the spline's end
        slope linear in its end curvature; solved exactly, per column."""
        shapes = panel_shapes(self.source, LEE_METHODS[0])
        n0, n1, n2 = (shapes.spline(ALPHA_EDGE_DEG, k) for k in (0, 1, 2))
        first = self.mach.size - shapes.mach.size
        a, na = self.alpha_deg, self.alpha_deg.size
        y = np.stack([self.table_values[q] for q in QUANTITIES], axis=1)  # (na, nq, nj)
        ca = np.full(y.shape[1:], -1.0 / TAU_DEG)  # below Mach 3 (no panel shape): the taper's
        cb = np.zeros(y.shape[1:])
        for iq, q in enumerate(QUANTITIES):
            if PRIMARY_FORM[q] == "slope":
                ca[iq, first:] = n2[iq] / n1[iq]
            elif PRIMARY_FORM[q] == "value":
                b = y[-1, iq, first:] / n0[iq]
                cb[iq, first:] = b * (n2[iq] + n1[iq] / TAU_DEG)
        # the spline is linear in its end curvature: two solves give the slope's dependence
        s0, s1 = (
            CubicSpline(a, y, bc_type=("natural", (2, np.full(ca.shape, c))))(a[-1], 1)
            for c in (0.0, 1.0)
        )
        c2 = (ca * s0 + cb) / (1.0 - ca * (s1 - s0))
        spline = CubicSpline(a, y, bc_type=("natural", (2, c2)))
        self._coef[:, :, 1:na, :] = spline.c[::-1].transpose(2, 3, 1, 0)

    def _blend(self, lee: str, forms: str) -> _Blend:
        """The blend of one lee-side law and alpha-form set (built on first use)."""
        if (lee, forms) in self._blends:
            return self._blends[(lee, forms)]
        shapes = panel_shapes(self.source, lee)
        nq, nj = len(QUANTITIES), self.mach.size
        A, B, D = np.zeros((nq, nj)), np.zeros((nq, nj)), np.zeros((nq, nj))
        poly = np.zeros((nq, nj, 4))
        N = shapes.spline(ALPHA_EDGE_DEG)
        dN = shapes.spline(ALPHA_EDGE_DEG, 1)
        first = nj - shapes.mach.size  # hypersonic columns are the last ones
        for iq, q in enumerate(QUANTITIES):
            form = PRIMARY_FORM[q] if forms == "primary" else ALTERNATIVE_FORM[q]
            for j in range(nj):
                qe, qs = self._edge_value[iq, j], self._edge_slope[iq, j]
                f = form if j >= first or form == "fit" else "taper"
                if f == "slope":
                    b = qs / dN[iq, j - first]
                    A[iq, j], B[iq, j] = qe - b * N[iq, j - first], b
                elif f == "value":
                    b = qe / N[iq, j - first]
                    B[iq, j], D[iq, j] = b, qs - b * dN[iq, j - first]
                elif f == "taper":
                    A[iq, j], D[iq, j] = qe, qs
                else:  # the thesis' least-squares fit, Taylor cubic about 21 deg
                    poly[iq, j, :] = self._coef[iq, j, self.alpha_deg.size, :]
        knots = SHAPE_ALPHA_DEG[SHAPE_ALPHA_DEG >= ALPHA_EDGE_DEG - 1e-9]
        ue = knots - ALPHA_EDGE_DEG
        Nv = np.zeros((nq, nj, knots.size))
        Nd = np.zeros((nq, nj, knots.size))
        Nv[:, first:, :] = np.moveaxis(shapes.spline(knots), 0, -1)
        Nd[:, first:, :] = np.moveaxis(shapes.spline(knots, 1), 0, -1)
        p = poly[..., None, :]
        y = A[..., None] + B[..., None] * Nv
        y = y + p[..., 0] + ue * (p[..., 1] + ue * (p[..., 2] + ue * p[..., 3]))
        d = B[..., None] * Nd
        d = d + p[..., 1] + ue * (2.0 * p[..., 2] + 3.0 * ue * p[..., 3])
        dx = np.diff(knots)
        y0, y1, d0, d1 = y[..., :-1], y[..., 1:], d[..., :-1], d[..., 1:]
        secant = (y1 - y0) / dx
        coef = np.stack(
            [y0, d0, (3.0 * secant - 2.0 * d0 - d1) / dx, (d0 + d1 - 2.0 * secant) / dx**2], axis=-1
        )
        self._blends[(lee, forms)] = _Blend(knots, coef, D)
        return self._blends[(lee, forms)]

    # ------------------------------------------------------------------------------------------
    def _surface(self, lee: str, forms: str) -> BicubicSurface:
        """The C2 (alpha, Mach) surface of one blend: the deck's cells below -3 deg and inside
        the table, the blend's beyond 21 deg, the cardinal Mach spline (built on first use)."""
        key = (lee, forms)
        if key not in self._surfaces:
            blend = self._blend(lee, forms)
            na = self.alpha_deg.size
            knots = blend.knots
            edges = np.concatenate([self._edges[:na], knots[:-1]])
            bounds = np.concatenate([self.alpha_deg, knots[1:-1]])
            coef = np.concatenate([self._coef[:, :, :na, :], blend.coef], axis=2)
            self._surfaces[key] = BicubicSurface(
                edges, bounds, coef, blend.taper, na, _TAPER, self.mach, self._mach_basis
            )
        return self._surfaces[key]

    def _evaluate(self, ad, mm, lee: str, forms: str, mach_form: str):
        """(values, alpha slopes per deg, Mach slopes), each (nq, n)."""
        e = self._surface(lee, forms).evaluate(ad, mm, lambda m: _mach_g(m, mach_form))
        return e.value, e.d_alpha, e.d_mach

    def coefficients(self, alpha, mach, band: bool = False) -> AeroCoefficients:
        """Coefficients at alpha [rad], Mach (arrays broadcast), with ``outside_validity`` and,
        if ``band``, the uncertainty band (AeroCoefficients.band). Python floats in (without
        band): numpy float64 scalars out by a pure-Python path of the same formulas."""
        if isinstance(alpha, float) and isinstance(mach, float) and not band:
            return self._extended_scalar(alpha, mach)
        alpha_deg, m = np.broadcast_arrays(
            np.asarray(alpha, dtype=float) * DEG_PER_RAD, np.asarray(mach, dtype=float)
        )
        shape = alpha_deg.shape
        ad, mm = alpha_deg.ravel(), m.ravel()
        var = self.variant
        v, d, dm = self._evaluate(ad, mm, var.lee, var.alpha_forms, var.mach_form)
        res = self._result(v, d, dm, ad, mm, shape)
        if not band:
            return res
        spread = {name: np.zeros(ad.size) for name in BAND_FIELDS}
        for key in ((lee, forms) for lee in LEE_METHODS for forms in ("primary", "alternative")):
            for mf in MACH_FORMS:
                if (key, mf) == ((var.lee, var.alpha_forms), var.mach_form):
                    continue
                vv, dd, _ = self._evaluate(ad, mm, *key, mf)
                for iq, q in enumerate(QUANTITIES):
                    spread[FIELD[q]] = np.maximum(spread[FIELD[q]], np.abs(vv[iq] - v[iq]))
                    if q in SLOPE_FIELD:
                        dev = np.abs(dd[iq] - d[iq]) * DEG_PER_RAD
                        spread[SLOPE_FIELD[q]] = np.maximum(spread[SLOPE_FIELD[q]], dev)
        return replace(res, band=AeroBand(**{k: x.reshape(shape) for k, x in spread.items()}))

    def all_slopes(self, alpha, mach):
        """(values, d/dalpha [per rad], d/dMach) of every deck quantity (QUANTITIES order, the
        AeroCoefficients units) at alpha [rad], Mach: the surface's own derivatives, one cell
        evaluation. Python floats in: three lists; arrays (n,): three (nq, n) arrays."""
        var = self.variant
        if isinstance(alpha, float) and isinstance(mach, float):
            v, d, dm = self._scalar_slopes(alpha, mach)
            return v, [x * DEG_PER_RAD for x in d], dm
        ad = np.asarray(alpha, dtype=float).ravel() * DEG_PER_RAD
        v, d, dm = self._evaluate(
            ad, np.asarray(mach, dtype=float).ravel(), var.lee, var.alpha_forms, var.mach_form
        )
        return v, d * DEG_PER_RAD, dm

    def _scalar_slopes(self, alpha: float, mach: float) -> tuple:
        """The surface at one (alpha [rad], Mach), every slope (per deg), Python lists; the
        last state is kept, so coefficients() and all_slopes() of the same state (the sixdof
        model asks for both) cost one evaluation."""
        var = self.variant
        key = (alpha, mach, var)
        memo = getattr(self, "_memo", None)
        if memo is not None and memo[0] == key:
            return memo[1]
        surface = self._surface(var.lee, var.alpha_forms)
        out = surface.evaluate_scalar(
            alpha * DEG_PER_RAD,
            mach,
            lambda m: _mach_g_scalar(m, var.mach_form),
            len(QUANTITIES),
        )
        self._memo = (key, out)
        return out

    def _extended_scalar(self, alpha: float, mach: float) -> AeroCoefficients:
        # the operations of BicubicSurface.evaluate on Python floats (same numbers to rounding)
        ad = alpha * DEG_PER_RAD
        v, d, dmach = self._scalar_slopes(alpha, mach)
        f = np.float64
        kw = {FIELD[q]: f(v[iq]) for iq, q in enumerate(QUANTITIES)}
        for iq, q in enumerate(TOTALS):
            kw[SLOPE_FIELD[q]] = f(d[iq] * DEG_PER_RAD)
            kw[MACH_FIELD[q]] = f(dmach[iq])
        a, mg = self._alpha_range, self._mach_range
        a_ext = ad < a[0] - EDGE_TOL or ad > a[1] + EDGE_TOL
        m_ext = mach < mg[0] - EDGE_TOL or mach > mg[1] + EDGE_TOL
        return AeroCoefficients(
            **kw,
            alpha_extrapolated=a_ext,
            mach_extrapolated=m_ext,
            extrapolated=a_ext or m_ext,
            outside_validity=_outside(ad, mach, a[0], a[1]),
        )

    def _result(self, v, d, dm, ad, mm, shape) -> AeroCoefficients:
        kw = {FIELD[q]: v[iq].reshape(shape) for iq, q in enumerate(QUANTITIES)}
        for iq, q in enumerate(TOTALS):
            kw[SLOPE_FIELD[q]] = (d[iq] * DEG_PER_RAD).reshape(shape)
            kw[MACH_FIELD[q]] = dm[iq].reshape(shape)
        a, mg = self.alpha_deg, self.mach
        a_ext = ((ad < a[0] - EDGE_TOL) | (ad > a[-1] + EDGE_TOL)).reshape(shape)
        m_ext = ((mm < mg[0] - EDGE_TOL) | (mm > mg[-1] + EDGE_TOL)).reshape(shape)
        outside = _outside(ad, mm, a[0], a[-1]).reshape(shape)
        return AeroCoefficients(
            **kw,
            alpha_extrapolated=a_ext,
            mach_extrapolated=m_ext,
            extrapolated=a_ext | m_ext,
            outside_validity=outside,
        )


def _outside(ad, mm, a_min: float, a_max: float):
    """Outside the extension's validity (module docstring); arrays or floats."""
    return (
        (ad > ALPHA_MAX_DEG + EDGE_TOL)
        | (ad < a_min - EDGE_TOL)
        | (mm > MACH_MAX + EDGE_TOL)
        | ((ad > a_max + EDGE_TOL) & (mm < MACH_MIN_NEWTONIAN))
    )


#: the AeroCoefficients fields that carry a band: every value and alpha slope (not Mach slopes)
BAND_FIELDS = (*FIELD.values(), *SLOPE_FIELD.values())
AeroBand = make_dataclass("AeroBand", [(n, np.ndarray) for n in BAND_FIELDS], frozen=True)
AeroBand.__doc__ = """Half-width of the uncertainty band of each coefficient (the AeroCoefficients
field of the same name and units): max |Q_variant - Q| over the extension's variants (module
docstring); 0 inside the tables."""
