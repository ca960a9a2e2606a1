"""The static geometry of the review's roots view, in complex-plane units [1/s] (upper
half-plane) and view coordinates: the axes, constant-damping rays, the MIL-F-8785C Level
boundaries of the short period and the dutch roll, the tick marks and the key."""

from __future__ import annotations

import math

import numpy as np

from reentry_gms.review.style import (
    MODE_COLORS,
    MODE_LABELS,
    MODES,
    ROOT_IM_RANGE,
    ROOT_RE_RANGE,
    ROOT_RE_STRETCH,
    root_xy,
)


def _ray(zeta: float, r_max: float) -> np.ndarray:
    """Upper half of the constant-damping line zeta: k = wn (-zeta + i sqrt(1 - zeta^2))."""
    wn = np.array([0.0, r_max])
    return np.c_[-zeta * wn, wn * math.sqrt(max(1.0 - zeta * zeta, 0.0))]


def _clip(seg: np.ndarray) -> np.ndarray:
    """A 2-point segment from the origin clipped to the fixed axes (complex-plane units)."""
    (x0, y0), (x1, y1) = seg
    s = 1.0
    for v0, v1, lo, hi in ((x0, x1, *ROOT_RE_RANGE), (y0, y1, *ROOT_IM_RANGE)):
        d = v1 - v0
        if d > 0:
            s = min(s, (hi - v0) / d)
        elif d < 0:
            s = min(s, (lo - v0) / d)
    return np.array([[x0, y0], [x0 + s * (x1 - x0), y0 + s * (y1 - y0)]])


BOUNDARY_COLORS = {1: (46, 125, 50), 2: (249, 168, 37), 3: (229, 57, 53)}


DAMPING_GRID = (0.1, 0.5, 0.7)


def root_grid(spec=None) -> dict[str, tuple[list[np.ndarray], tuple]]:
    """The static roots-view geometry in complex-plane units [1/s], upper half-plane:
    entity -> (line strips, colour). Axes, constant-damping lines (zeta 0.1, 0.5, 0.7, grey),
    and the MIL-F-8785C boundaries (Class III, Cat. B, config/handling_qualities/
    mil_f_8785c.yaml; green Level 1, amber Level 2, red Level 3) of the short period (zeta
    minimum: a constant-damping line) and the dutch roll (zeta minimum; zeta*omega_n minimum:
    a vertical line; omega_n minimum: a half circle)."""
    from reentry_gms.stability.handling_qualities import load_spec

    spec = spec or load_spec()
    (x0, x1), (y0, y1) = ROOT_RE_RANGE, ROOT_IM_RANGE
    r = 2 * max(abs(x0), abs(x1), abs(y0), abs(y1))
    out: dict[str, tuple[list[np.ndarray], tuple]] = {
        "axes": ([np.array([[x0, 0.0], [x1, 0.0]]), np.array([[0.0, y0], [0.0, y1]])], (200,) * 3),
        "damping": ([_clip(_ray(z, r)) for z in DAMPING_GRID], (110, 110, 110)),
    }
    sp, dr = spec["short_period"]["zeta"], spec["dutch_roll"]
    for lv in (1, 2, 3):
        zs = sp[f"level{lv}"]["min"]
        if zs:
            out[f"short_period_level{lv}"] = ([_clip(_ray(zs, r))], BOUNDARY_COLORS[lv])
        d = dr[f"level{lv}"]
        strips = [_clip(_ray(d["zeta_min"], r))] if d.get("zeta_min") else []
        if d.get("zeta_omega_n_min"):
            x = -float(d["zeta_omega_n_min"])
            strips.append(np.array([[x, y0], [x, y1]]))
        if d.get("omega_n_min") and lv == 1:  # the same omega_n floor for every Level
            th = np.linspace(math.pi / 2, math.pi, 31)
            strips.append(float(d["omega_n_min"]) * np.c_[np.cos(th), np.sin(th)])
        if strips:
            out[f"dutch_roll_level{lv}"] = (strips, BOUNDARY_COLORS[lv])
    return out


def ticks() -> tuple[np.ndarray, list[str]]:
    xs = np.arange(ROOT_RE_RANGE[0], ROOT_RE_RANGE[1] + 1e-9, 0.1)
    ys = np.arange(0.25, ROOT_IM_RANGE[1] + 1e-9, 0.25)
    pts = [root_xy(x, -0.04)[0] for x in xs] + [root_xy(0.0, y)[0] for y in ys]
    labels = [f"{x:+.1f}" for x in xs] + [f"{y:.2f}i" for y in ys]
    return np.array(pts), labels


def root_legend() -> tuple[np.ndarray, list[str], list]:
    """The key of the roots view, left of the plane: modes, then boundary colours."""
    labels = [MODE_LABELS[m] for m in MODES] + [
        "Level-1 boundary",
        "Level-2 boundary",
        "Level-3 boundary",
        "zeta 0.1 / 0.5 / 0.7",
        "(SP: zeta rays; DR: zeta,",
        " zeta wn lines, wn circle)",
    ]
    colors = [MODE_COLORS[m] for m in MODES] + [BOUNDARY_COLORS[i] for i in (1, 2, 3)]
    colors += [(110, 110, 110), (200, 200, 200), (200, 200, 200)]
    x = ROOT_RE_STRETCH * ROOT_RE_RANGE[0] - 0.45
    pos = np.array([[x, -ROOT_IM_RANGE[1] + 0.08 * i] for i in range(len(labels))])
    return pos, labels, colors
