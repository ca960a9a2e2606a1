"""MIL-F-8785C Levels array-at-a-time: the rules of :mod:`handling_qualities` (same spec file,
same inclusive limits, 4 = worse than Level 3, 0 = not assessed) applied elementwise to
:class:`~reentry_gms.stability.mode_arrays.ModeArrays` (equality with the per-sample
``rate_modes`` / ``overall_level`` tested over the whole entry and dispersed draws)."""

from __future__ import annotations

import numpy as np

from reentry_gms.stability.handling_qualities import (
    LEVEL_NOT_ASSESSED,
    NOT_ASSESSED,
    WORSE_THAN_3,
    HqSpec,
)
from reentry_gms.stability.mode_arrays import KIND_CODES, ModeArrays
from reentry_gms.stability.modes import LN2


def _first_level(passes: list[np.ndarray]) -> np.ndarray:
    """1, 2 or 3 for the first Level whose test passes, else 4 (worse than Level 3)."""
    out = np.full(passes[0].shape, WORSE_THAN_3, dtype=np.int8)
    for level in (3, 2, 1):
        out = np.where(passes[level - 1], level, out)
    return out


def _within(x: np.ndarray, lim: dict) -> np.ndarray:
    lo, hi = lim.get("min"), lim.get("max")
    ok = np.ones(x.shape, dtype=bool)
    if lo is not None:
        ok &= x >= lo
    if hi is not None:
        ok &= x <= hi
    return ok


def _band_level(x: np.ndarray, spec: dict) -> np.ndarray:
    with np.errstate(invalid="ignore"):
        level = _first_level([_within(x, spec[f"level{k}"]) for k in (1, 2, 3)])
    return np.where(np.isfinite(x) | (x == np.inf), level, WORSE_THAN_3)


def short_period_level(m: ModeArrays, n_alpha: np.ndarray, spec: HqSpec) -> np.ndarray:
    sp = spec["short_period"]
    level = _band_level(m.zeta, sp["zeta"])
    with np.errstate(invalid="ignore", divide="ignore"):
        cap_ok = np.isfinite(n_alpha) & (n_alpha > 0) & np.isfinite(m.omega_n)
        cap = m.omega_n**2 / np.where(cap_ok, n_alpha, 1.0)
    level = np.where(cap_ok, np.maximum(level, _band_level(cap, sp["cap"])), level)
    return np.where(np.isfinite(m.zeta), level, WORSE_THAN_3)


def dutch_roll_level(m: ModeArrays, spec: HqSpec) -> np.ndarray:
    dr = spec["dutch_roll"]
    zeta, wn = m.zeta, m.omega_n
    zw = zeta * wn
    passes = []
    with np.errstate(invalid="ignore"):
        for k in (1, 2, 3):
            lim = dr[f"level{k}"]
            ok = np.ones(zeta.shape, dtype=bool)
            for key, x in (("zeta_min", zeta), ("zeta_omega_n_min", zw), ("omega_n_min", wn)):
                if lim.get(key) is not None:
                    ok &= x >= lim[key]
            passes.append(ok)
    return np.where(np.isfinite(zeta) & np.isfinite(wn), _first_level(passes), WORSE_THAN_3)


def roll_level(m: ModeArrays, spec: HqSpec) -> np.ndarray:
    lim = spec["roll"]["time_constant_max_s"]
    root = m.roots[..., 0].real
    with np.errstate(invalid="ignore", divide="ignore"):
        tr = -1.0 / root
        level = _first_level([tr <= lim[f"level{k}"] for k in (1, 2, 3)])
    return np.where(root < 0, level, WORSE_THAN_3)


def spiral_level(m: ModeArrays, spec: HqSpec) -> np.ndarray:
    lim = spec["spiral"]["time_to_double_min_s"]
    root = m.roots[..., 0].real
    with np.errstate(invalid="ignore", divide="ignore"):
        t2 = LN2 / root
        level = _first_level([t2 >= lim[f"level{k}"] for k in (1, 2, 3)])
    return np.where(root <= 0, 1, level)


def phugoid_level(m: ModeArrays, spec: HqSpec) -> np.ndarray:
    ph = spec["phugoid"]
    growth = np.max(m.roots.real, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        t2 = np.where(growth > 0, LN2 / growth, np.inf)
        z = np.where(np.isfinite(m.zeta), m.zeta, 1.0)
        stable = np.where(z >= ph["level1"]["zeta_min"], 1, 2)
        osc2 = (m.kind == KIND_CODES["oscillatory"]) & (m.zeta >= ph["level2"]["zeta_min"])
        divergent = np.where(
            osc2, 2, np.where(t2 >= ph["level3"]["time_to_double_min_s"], 3, WORSE_THAN_3)
        )
    return np.where(growth <= 0, stable, divergent).astype(np.int8)


def assessed(dynamic_pressure: np.ndarray, spec: HqSpec) -> np.ndarray:
    """Where the criteria apply: qbar [Pa] >= the spec's minimum (handling_qualities.assessment)."""
    with np.errstate(invalid="ignore"):
        return np.asarray(dynamic_pressure) >= spec.min_dynamic_pressure


def rate_modes(
    modes: dict[str, ModeArrays], n_alpha: np.ndarray, spec: HqSpec, dynamic_pressure: np.ndarray
) -> dict:
    """name -> Level array (int8) for each mode (handling_qualities.rate_modes elementwise;
    LEVEL_NOT_ASSESSED where the dynamic pressure [Pa] is below the spec's minimum)."""
    applies = assessed(dynamic_pressure, spec)
    out = {}
    for name, m in modes.items():
        if name == "short_period":
            level = short_period_level(m, n_alpha, spec)
        elif name == "dutch_roll":
            level = dutch_roll_level(m, spec)
        elif name == "roll":
            level = roll_level(m, spec)
        elif name == "spiral":
            level = spiral_level(m, spec)
        elif name == "phugoid":
            level = phugoid_level(m, spec)
        else:
            level = np.full(m.kind.shape, NOT_ASSESSED)
        if name in ("roll", "spiral"):
            level = np.where(m.kind == KIND_CODES["real"], level, NOT_ASSESSED)
        out[name] = np.where(applies, level, LEVEL_NOT_ASSESSED).astype(np.int8)
    return out


def overall_level(levels: dict[str, np.ndarray], spec: HqSpec) -> np.ndarray:
    """Worst assessed Level (handling_qualities.overall_level elementwise; 0 = none)."""
    include_ph = bool((spec.doc.get("overall") or {}).get("include_phugoid_in_overall", False))
    used = [lv for n, lv in levels.items() if include_ph or n != "phugoid"]
    return np.max(np.stack(used), axis=0).astype(np.int8)
