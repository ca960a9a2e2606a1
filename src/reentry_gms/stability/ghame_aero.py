"""GHAME aerodynamics: interpolation of the built-up coefficient tables in (alpha, Mach), with the
least-squares extrapolation in alpha that the entry's large angles of attack need (thesis Sec. 4.3).

Built-up totals (facts note section 10, [ZIP, PRT]), alpha in degrees, delta_e = 0 (untrimmed
deck; the thesis gives no elevon data and none is used):

    CL = CL0(alpha, M) + CLA(alpha, M) * alpha,  CD = CD0 + CDA * alpha,  Cm = CM0 + CMA * alpha

Cm is referenced to the chord c; CMQ is per radian of q c / (2V); CLLP, CLLR, CNP, CNR per radian of
p b / (2V), r b / (2V); CYB, CLLB, CNB are per degree in the tables and per radian here.

Slopes come from the TOTALS (CL_alpha = dCL/dalpha, ...), not from the CLA/CMA tables, which are
not local slopes because CL0 and CM0 vary with alpha (the facts note measured about a factor 2).

Interpolation, per quantity Q (the three totals and the eight dynamic derivatives):

* in alpha, for each tabulated Mach column j: inside -3..21 deg the natural cubic spline through the
  9 tabulated values; outside, the least-squares polynomial p_j of degree d_Q (config) fitted to all
  9 values, anchored to the edge value so that Q is continuous at the table edge:

      Q_j(alpha) = Q_j(alpha_e) + p_j(alpha) - p_j(alpha_e),  alpha_e = 21 deg (or -3 deg below)

  (the slope changes at alpha_e from the spline's end slope to p_j'; fit_report() gives the fit
  residuals and the slope change);
* in Mach, linear between the columns; above Mach 24 and below Mach 0.4 the edge column is held
  (hypersonic Mach independence: the deck's lateral derivatives are already identical at Mach 12
  and 24). dQ/dMach is the slope of the Mach segment, 0 where held.

Every value computed outside the tabulated alpha or Mach range is flagged (``extrapolated``).
"""

from __future__ import annotations

import bisect
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline

RAD_PER_DEG = math.pi / 180.0
DEG_PER_RAD = 180.0 / math.pi

#: quantity -> (how to build it from the deck, per-degree static derivative?)
TOTALS = {"CL": ("CL0", "CLA"), "CD": ("CD0", "CDA"), "CM": ("CM0", "CMA")}
DERIVATIVES = ("CMQ", "CYB", "CLLB", "CNB", "CLLP", "CLLR", "CNP", "CNR")
PER_DEGREE = ("CYB", "CLLB", "CNB")
QUANTITIES = tuple(TOTALS) + DERIVATIVES
EDGE_TOL = 1e-9  # [deg or Mach] a value this close to the table edge is not flagged (rad<->deg)


class AeroDeckError(ValueError):
    pass


@dataclass(frozen=True)
class AeroCoefficients:
    """GHAME coefficients at arrays of (alpha, Mach); every field an array of the input's shape.

    Totals: cl, cd, cm (Cm on c) [-]; alpha slopes cl_alpha, cd_alpha, cm_alpha [1/rad];
    Mach slopes cl_mach, cd_mach, cm_mach [-]; cm_q [per rad of qc/2V]; cy_beta, cl_beta, cn_beta
    [1/rad]; cl_p, cl_r, cn_p, cn_r [per rad of pb/2V, rb/2V].
    alpha_extrapolated, mach_extrapolated, extrapolated: bool flags (outside the tables).
    outside_validity: bool, outside the validity of the extension used (aero_extension.py; the
    thesis' fits have none: False); band: the extension's uncertainty band (aero_extension.AeroBand)
    or None."""

    cl: np.ndarray
    cd: np.ndarray
    cm: np.ndarray
    cl_alpha: np.ndarray
    cd_alpha: np.ndarray
    cm_alpha: np.ndarray
    cl_mach: np.ndarray
    cd_mach: np.ndarray
    cm_mach: np.ndarray
    cm_q: np.ndarray
    cy_beta: np.ndarray
    cl_beta: np.ndarray
    cn_beta: np.ndarray
    cl_p: np.ndarray
    cl_r: np.ndarray
    cn_p: np.ndarray
    cn_r: np.ndarray
    alpha_extrapolated: np.ndarray
    mach_extrapolated: np.ndarray
    extrapolated: np.ndarray
    outside_validity: np.ndarray | bool = False
    band: Any = None


@dataclass(frozen=True)
class FitColumn:
    """One least-squares fit: quantity, Mach column, degree, coefficients of p(alpha_deg)
    (highest power first, numpy.polyfit order), rms and max |residual| over the 9 table points,
    and the slope of Q [per deg] just inside (spline) and just outside (fit) alpha = 21 deg."""

    quantity: str
    mach: float
    degree: int
    coefficients: tuple[float, ...]
    rms_residual: float
    max_residual: float
    slope_table_edge: float
    slope_fit_edge: float


class GhameAero:
    """The GHAME deck with precomputed piecewise-cubic representations (fast per-sample calls)."""

    def __init__(self, deck_path: Path | str, fit_degree: dict[str, int] | None = None):
        deck_path = Path(deck_path)
        doc = json.loads(deck_path.read_text())
        self.source = str(deck_path)
        self.alpha_deg = np.asarray(doc["alpha_deg"], dtype=float)
        self.mach = np.asarray(doc["mach"], dtype=float)
        tables = {k: np.asarray(v["values"], dtype=float) for k, v in doc["tables"].items()}
        shape = (self.alpha_deg.size, self.mach.size)
        for k, v in tables.items():
            if v.shape != shape:
                raise AeroDeckError(f"{deck_path}: table {k} has shape {v.shape}, expected {shape}")
        deg = {"CL": 2, "CD": 2, "CM": 1, "derivatives": 1}
        deg.update(fit_degree or {})
        a = self.alpha_deg
        values: dict[str, np.ndarray] = {}
        for q, (base, slope) in TOTALS.items():
            values[q] = tables[base] + tables[slope] * a[:, None]
        for q in DERIVATIVES:
            scale = DEG_PER_RAD if q in PER_DEGREE else 1.0
            values[q] = tables[q] * scale
        self.table_values = values  # quantity -> (9, 13) [per rad for static derivatives]
        self.fit_degree = {q: int(deg.get(q, deg["derivatives"])) for q in QUANTITIES}
        na = a.size
        # Piecewise cubic per (quantity, Mach column, alpha interval); interval 0 is below -3 deg,
        # 1..8 the table's cells, 9 above 21 deg. Local variable u = alpha - left edge [deg].
        self._edges = np.concatenate([[a[0]], a[:-1], [a[-1]]])  # left edge of each interval
        coef = np.zeros((len(QUANTITIES), self.mach.size, na + 1, 4))
        # one natural spline through every (quantity, column) at once: each column is solved on
        # its own, so the pieces are those of one spline per column
        spline = CubicSpline(
            a, np.stack([values[q] for q in QUANTITIES], axis=1), bc_type="natural"
        )
        coef[:, :, 1:na, :] = spline.c[::-1].transpose(2, 3, 1, 0)  # ascending powers
        edge_value = {0: spline(a[0]), na: spline(a[-1])}  # (nq, nj)
        end_slope = spline(a[-1], 1)
        fits: list[FitColumn] = []
        for iq, q in enumerate(QUANTITIES):
            d = self.fit_degree[q]
            for j in range(self.mach.size):
                y = values[q][:, j]
                p = np.polyfit(a, y, d)
                res = y - np.polyval(p, a)
                for idx, edge in ((0, a[0]), (na, a[-1])):
                    # Taylor coefficients of p about the edge; constant term = table edge value
                    c = [edge_value[idx][iq, j]] + [
                        np.polyval(np.polyder(p, k), edge) / math.factorial(k) for k in (1, 2, 3)
                    ]
                    coef[iq, j, idx, :] = c
                fits.append(
                    FitColumn(
                        q,
                        float(self.mach[j]),
                        d,
                        tuple(float(x) for x in p),
                        float(np.sqrt(np.mean(res**2))),
                        float(np.max(np.abs(res))),
                        float(end_slope[iq, j]),
                        float(np.polyval(np.polyder(p), a[-1])),
                    )
                )
        self._coef = coef
        self._scalar_tables: tuple | None = None  # _coef etc. as Python lists, on first use
        self.fits = fits

    # ------------------------------------------------------------------------------------------
    def coefficients(self, alpha: np.ndarray | float, mach: np.ndarray | float) -> AeroCoefficients:
        """Coefficients at angle of attack alpha [rad] and Mach number (arrays broadcast).

        Python floats in give numpy float64 scalars out (the fast per-sample path, same formula)."""
        if isinstance(alpha, float) and isinstance(mach, float):
            return self._coefficients_scalar(alpha, mach)
        alpha_deg, m = np.broadcast_arrays(
            np.asarray(alpha, dtype=float) * DEG_PER_RAD, np.asarray(mach, dtype=float)
        )
        shape = alpha_deg.shape
        ad = alpha_deg.ravel()
        mm = m.ravel()
        a = self.alpha_deg
        ia = np.searchsorted(a, ad, side="right")  # 0 below, 1..8 inside, 9 at/above 21 deg
        ia = np.where(ad == a[-1], a.size, ia)
        u = ad - self._edges[ia]
        mg = self.mach
        jm = np.clip(np.searchsorted(mg, mm, side="right") - 1, 0, mg.size - 2)
        dm = mg[jm + 1] - mg[jm]
        w_raw = (mm - mg[jm]) / dm
        w = np.clip(w_raw, 0.0, 1.0)
        held = (w_raw < 0.0) | (w_raw > 1.0)
        c_lo = self._coef[:, jm, ia, :]  # (nq, N, 4)
        c_hi = self._coef[:, jm + 1, ia, :]

        def horner(c):
            val = c[..., 0] + u * (c[..., 1] + u * (c[..., 2] + u * c[..., 3]))
            der = c[..., 1] + u * (2.0 * c[..., 2] + 3.0 * u * c[..., 3])
            return val, der

        v_lo, d_lo = horner(c_lo)
        v_hi, d_hi = horner(c_hi)
        val = v_lo + w * (v_hi - v_lo)
        dalpha = (d_lo + w * (d_hi - d_lo)) * DEG_PER_RAD  # per rad
        dmach = np.where(held, 0.0, (v_hi - v_lo) / dm)
        q = {name: val[i].reshape(shape) for i, name in enumerate(QUANTITIES)}
        qa = {name: dalpha[i].reshape(shape) for i, name in enumerate(TOTALS)}
        qm = {name: dmach[i].reshape(shape) for i, name in enumerate(TOTALS)}
        a_ext = ((ad < a[0] - EDGE_TOL) | (ad > a[-1] + EDGE_TOL)).reshape(shape)
        m_ext = ((mm < mg[0] - EDGE_TOL) | (mm > mg[-1] + EDGE_TOL)).reshape(shape)
        return AeroCoefficients(
            cl=q["CL"],
            cd=q["CD"],
            cm=q["CM"],
            cl_alpha=qa["CL"],
            cd_alpha=qa["CD"],
            cm_alpha=qa["CM"],
            cl_mach=qm["CL"],
            cd_mach=qm["CD"],
            cm_mach=qm["CM"],
            cm_q=q["CMQ"],
            cy_beta=q["CYB"],
            cl_beta=q["CLLB"],
            cn_beta=q["CNB"],
            cl_p=q["CLLP"],
            cl_r=q["CLLR"],
            cn_p=q["CNP"],
            cn_r=q["CNR"],
            alpha_extrapolated=a_ext,
            mach_extrapolated=m_ext,
            extrapolated=a_ext | m_ext,
        )

    def _coefficients_scalar(self, alpha: float, mach: float) -> AeroCoefficients:
        # Pure-Python floats through exactly the operations (and order) of the vectorised path
        # above, so the numbers are bit-identical; ~10x cheaper than numpy on (11, 2, 4) arrays.
        if self._scalar_tables is None:
            self._scalar_tables = (
                self.alpha_deg.tolist(),
                self.mach.tolist(),
                self._edges.tolist(),
                self._coef.tolist(),
            )
        a, mg, edges, coef = self._scalar_tables
        ad = alpha * DEG_PER_RAD
        ia = len(a) if ad >= a[-1] else bisect.bisect_right(a, ad)
        u = ad - edges[ia]
        jm = min(max(bisect.bisect_right(mg, mach) - 1, 0), len(mg) - 2)
        dm = mg[jm + 1] - mg[jm]
        w_raw = (mach - mg[jm]) / dm
        w = min(max(w_raw, 0.0), 1.0)
        held = w_raw < 0.0 or w_raw > 1.0
        val, dal, dma = [], [], []
        for iq, cq in enumerate(coef):
            c0, c1, c2, c3 = cq[jm][ia]
            v_lo = c0 + u * (c1 + u * (c2 + u * c3))
            d_lo = c1 + u * (2.0 * c2 + 3.0 * u * c3)
            c0, c1, c2, c3 = cq[jm + 1][ia]
            v_hi = c0 + u * (c1 + u * (c2 + u * c3))
            d_hi = c1 + u * (2.0 * c2 + 3.0 * u * c3)
            val.append(v_lo + w * (v_hi - v_lo))
            if iq < 3:  # the totals CL, CD, CM: alpha and Mach slopes too
                dal.append((d_lo + w * (d_hi - d_lo)) * DEG_PER_RAD)
                dma.append(0.0 if held else (v_hi - v_lo) / dm)
        a_ext = bool(ad < a[0] - EDGE_TOL or ad > a[-1] + EDGE_TOL)
        m_ext = bool(mach < mg[0] - EDGE_TOL or mach > mg[-1] + EDGE_TOL)
        f = np.float64
        return AeroCoefficients(
            *(f(x) for x in val[:3]),
            *(f(x) for x in dal),
            *(f(x) for x in dma),
            *(f(x) for x in val[3:]),
            alpha_extrapolated=a_ext,
            mach_extrapolated=m_ext,
            extrapolated=a_ext or m_ext,
        )

    def fit_report(self) -> list[dict]:
        """The least-squares fits as plain dicts (for docs and the analyze summary)."""
        return [f.__dict__.copy() for f in self.fits]
