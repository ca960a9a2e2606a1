"""A deck quantity as a C2 surface in (alpha, Mach): the tensor product of piecewise cubics in
alpha (per Mach column) and the cardinal cubic spline in Mach, stored as bicubic cells.

Per quantity q and Mach column j the alpha function is, on alpha cell i (left edge e_i, u = alpha
- e_i [deg]),

    Q_j(alpha) = sum_r C[q, j, i, r] u^r + D[q, j] h(alpha) [cell i in the taper region],

h(alpha) = tau (1 - exp(-(alpha - alpha_h)/tau)) evaluated exactly (not approximated by cubics,
so the sum is C2 wherever the cubic pieces are). In Mach, Q(alpha, M) = sum_j w_j(M) Q_j(alpha),
w_j the cardinal functions of the cubic spline through the Mach columns (``mach_basis``): C2 in
Mach, equal to the columns at the nodes, in the abscissa x = -1/M (hypersonic similarity: the
coefficients flatten as M grows, nearly linearly in 1/M, and the 13 columns 0.4..24 are far
more evenly spaced in 1/M than in M: a spline in M rings between Mach 6, 12 and 24, e.g. CL at
Mach 18, 10 deg below both nodes). On interval k (v = x - x_k) w_j = sum_p W[k, p, j] v^p,
so each (k, i) cell is a bicubic with G[q, k, i, p, r] = sum_j W[k, p, j] C[q, j, i, r] and the
taper part h(alpha) sum_p E[q, k, p] v^p, E = W D: a sample costs one cell, not every column.

Beyond the last Mach node the surface is continued as Q(alpha, M_end) + S(alpha) g(M), S the
Mach slope at M_end, g(M_end) = 0, g'(M_end) = 1 (given by the caller); below the first node it
is held (the basis has zero slope there, so held is C1).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline


def mach_abscissa(mach):
    """x = -1/M, the spline's abscissa in Mach (increasing with M)."""
    return -1.0 / mach


def mach_basis(mach: np.ndarray, end_g_curvature: float) -> np.ndarray:
    """Cardinal cubic-spline weights W[k, p, j] (ascending powers of x - x_k, x = -1/M) through
    the Mach nodes: zero slope at the first node (held below it: C1); at the last node the
    curvature that makes the continuation Q_end + S g(M), S = dQ/dM there, g' = 1 and
    g'' = end_g_curvature [1/Mach], C2 in M: d2Q/dx2 = (dQ/dx) (g'' M^2 + 2 M). Exact: the
    end-curvature spline is superposed on the one with zero end curvature."""
    n = mach.size
    x = mach_abscissa(np.asarray(mach, dtype=float))
    eye = np.eye(n)
    zeros = np.zeros(n)
    s0 = CubicSpline(x, eye, bc_type=((1, zeros), (2, zeros)), axis=0)
    s1 = CubicSpline(x, np.zeros(n), bc_type=((1, 0.0), (2, 1.0)))
    m_end = float(mach[-1])
    ratio = float(end_g_curvature) * m_end**2 + 2.0 * m_end
    c = ratio * s0(x[-1], 1) / (1.0 - ratio * float(s1(x[-1], 1)))  # (n,)
    coef = s0.c + s1.c[..., None] * c  # (4, n - 1, n), descending powers
    return np.ascontiguousarray(np.moveaxis(coef[::-1], 0, 1))  # (n - 1, 4, n)


@dataclass(frozen=True)
class Evaluation:
    """values, alpha slopes [per deg], Mach slopes [per unit Mach], each (nq, n)."""

    value: np.ndarray
    d_alpha: np.ndarray
    d_mach: np.ndarray


class BicubicSurface:
    """Every deck quantity on one (alpha, Mach) grid of bicubic cells (module docstring).

    edges (ncell,) the left alpha edge of each cell [deg], bounds (ncell - 1,) the cell limits
    (a sample at a bound takes the cell below; below the first bound cell 0, above the last the
    last cell); coef C (nq, nj, ncell, 4); taper D (nq, nj) and taper_from: the first cell with
    the h term; h(alpha) -> (h, h'); mach nodes; continuation g(M) -> (g, g') above the last."""

    def __init__(
        self,
        edges: np.ndarray,
        bounds: np.ndarray,
        coef: np.ndarray,
        taper: np.ndarray,
        taper_from: int,
        h: Callable,
        mach: np.ndarray,
        basis: np.ndarray,
    ):
        self.edges = np.asarray(edges, dtype=float)
        self.bounds = np.asarray(bounds, dtype=float)
        self.taper_from = int(taper_from)
        self.h = h
        self.mach = np.asarray(mach, dtype=float)
        self.x = mach_abscissa(self.mach)
        self.G = np.einsum("kpj,qjir->qkipr", basis, coef)  # (nq, nk, ncell, 4, 4)
        self.E = np.einsum("kpj,qj->qkp", basis, taper)  # (nq, nk, 4)
        self._lists: tuple | None = None

    # -- vectorised ---------------------------------------------------------------------------
    def _cells(self, ad: np.ndarray, mm: np.ndarray):
        """Alpha cell, u [deg], Mach interval, v [in x], dx/dM [1/Mach] (Mach held in range)."""
        i = np.searchsorted(self.bounds, ad, side="left")
        mg = self.mach
        m = np.clip(mm, mg[0], mg[-1])
        x = mach_abscissa(m)
        k = np.clip(np.searchsorted(self.x, x, side="right") - 1, 0, mg.size - 2)
        return i, ad - self.edges[i], k, x - self.x[k], 1.0 / (m * m)

    def evaluate(self, ad: np.ndarray, mm: np.ndarray, g: Callable) -> Evaluation:
        """Values and slopes at alpha_deg ad (n,), Mach mm (n,); g(M) -> (g, g') the
        continuation above the last Mach node (arrays)."""
        i, u, k, v, x_m = self._cells(ad, mm)
        G = self.G[:, k, i]  # (nq, n, 4, 4) [p, r]
        # Horner in u per power of v, then in v: the operations of evaluate_scalar, so the two
        # paths give the same numbers bit for bit
        c = [[G[:, :, p, r] for r in range(4)] for p in range(4)]
        t = [cp[0] + u * (cp[1] + u * (cp[2] + u * cp[3])) for cp in c]
        dt = [cp[1] + u * (2.0 * cp[2] + 3.0 * u * cp[3]) for cp in c]
        val = t[0] + v * (t[1] + v * (t[2] + v * t[3]))
        da = dt[0] + v * (dt[1] + v * (dt[2] + v * dt[3]))
        dm = t[1] + v * (2.0 * t[2] + 3.0 * v * t[3])
        dam = dt[1] + v * (2.0 * dt[2] + 3.0 * v * dt[3])
        tap = i >= self.taper_from
        if tap.any():
            h, hp = self.h(np.where(tap, ad, self.edges[self.taper_from]))
            h, hp = np.where(tap, h, 0.0), np.where(tap, hp, 0.0)
            ep = [self.E[:, k, p] for p in range(4)]  # (nq, n) each
            ev = ep[0] + v * (ep[1] + v * (ep[2] + v * ep[3]))
            edv = ep[1] + v * (2.0 * ep[2] + 3.0 * v * ep[3])
            val = np.where(tap, val + h * ev, val)
            da = np.where(tap, da + hp * ev, da)
            dm = np.where(tap, dm + h * edv, dm)
            dam = np.where(tap, dam + hp * edv, dam)
        dm, dam = dm * x_m, dam * x_m  # per unit Mach
        mg = self.mach
        dm = np.where(mm < mg[0], 0.0, dm)
        above = mm > mg[-1]
        if above.any():
            gv, gp = g(mm)
            val = np.where(above, val + dm * gv, val)
            da = np.where(above, da + dam * gv, da)
            dm = np.where(above, dm * gp, dm)
        return Evaluation(val, da, dm)

    # -- one sample, pure Python (same operations) --------------------------------------------
    def evaluate_scalar(self, ad: float, mach: float, g: Callable, n_slopes: int) -> tuple:
        """(values, alpha slopes, Mach slopes) as lists for one sample; slopes for the first
        n_slopes quantities only; g(M) -> (g, g') for one Mach number above the last node."""
        if self._lists is None:
            self._lists = (
                self.bounds.tolist(),
                self.edges.tolist(),
                self.mach.tolist(),
                self.x.tolist(),
                self.G.tolist(),
                self.E.tolist(),
            )
        bounds, edges, mg, xg, G, E = self._lists
        i = bisect.bisect_left(bounds, ad)
        u = ad - edges[i]
        m = min(max(mach, mg[0]), mg[-1])
        x = -1.0 / m
        k = min(max(bisect.bisect_right(xg, x) - 1, 0), len(mg) - 2)
        v = x - xg[k]
        x_m = 1.0 / (m * m)
        below, above = mach < mg[0], mach > mg[-1]
        tap = i >= self.taper_from
        h = hp = 0.0
        if tap:
            e = self.h(ad)
            h, hp = float(e[0]), float(e[1])
        gv = gp = 0.0
        if above:
            gv, gp = g(mach)
        vals, das, dms = [], [], []
        for iq, Gq in enumerate(G):
            cell = Gq[k][i]
            t = [c[0] + u * (c[1] + u * (c[2] + u * c[3])) for c in cell]
            val = t[0] + v * (t[1] + v * (t[2] + v * t[3]))
            ep = E[iq][k]
            if tap:
                val += h * (ep[0] + v * (ep[1] + v * (ep[2] + v * ep[3])))
            if iq >= n_slopes:
                if above:
                    dm = t[1] + v * (2.0 * t[2] + 3.0 * v * t[3])
                    if tap:
                        dm += h * (ep[1] + v * (2.0 * ep[2] + 3.0 * v * ep[3]))
                    val += dm * x_m * gv
                vals.append(val)
                continue
            dt = [c[1] + u * (2.0 * c[2] + 3.0 * u * c[3]) for c in cell]
            da = dt[0] + v * (dt[1] + v * (dt[2] + v * dt[3]))
            dm = t[1] + v * (2.0 * t[2] + 3.0 * v * t[3])
            dam = dt[1] + v * (2.0 * dt[2] + 3.0 * v * dt[3])
            if tap:
                ev = ep[0] + v * (ep[1] + v * (ep[2] + v * ep[3]))
                edv = ep[1] + v * (2.0 * ep[2] + 3.0 * v * ep[3])
                da += hp * ev
                dm += h * edv
                dam += hp * edv
            dm, dam = dm * x_m, dam * x_m
            if below:
                dm = 0.0
            if above:
                val += dm * gv
                da += dam * gv
                dm *= gp
            vals.append(val)
            das.append(da)
            dms.append(dm)
        return vals, das, dms


def taper(alpha_edge_deg: float, tau_deg: float) -> Callable:
    """h(alpha) = tau (1 - exp(-(alpha - alpha_edge)/tau)) and h' (arrays or floats)."""

    def h(alpha_deg):
        if isinstance(alpha_deg, float):
            e = math.exp(-(alpha_deg - alpha_edge_deg) / tau_deg)
        else:
            e = np.exp(-(np.asarray(alpha_deg) - alpha_edge_deg) / tau_deg)
        return tau_deg * (1.0 - e), e

    return h
