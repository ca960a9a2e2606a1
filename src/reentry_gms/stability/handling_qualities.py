"""Handling-quality Levels, MIL-F-8785C Class III Category B (thesis Sec. 7.2), from
config/handling_qualities/mil_f_8785c.yaml (each number sourced in that file).

Levels: 1, 2, 3, and 4 = "worse than Level 3" (a distinct result, not Level 3); 0 = not assessed.
Limits are inclusive: a value equal to a Level's minimum (or maximum) meets that Level.

Applicability: below the spec's minimum dynamic pressure (``applicability`` in the spec file,
10 psf = 478.8 Pa) the vehicle flies on reaction control and no mode gets a Level
(:func:`assessment`): every mode is LEVEL_NOT_ASSESSED with REACTION_CONTROL_REASON.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from reentry_gms import units
from reentry_gms.errors import InputError
from reentry_gms.io.yaml_file import YamlFileError, read_yaml
from reentry_gms.paths import config_dir
from reentry_gms.stability.modes import ModeResult

WORSE_THAN_3 = 4
NOT_ASSESSED = 0
LEVEL_NOT_ASSESSED = NOT_ASSESSED  # the messages' Mode.LEVEL_NOT_ASSESSED
REACTION_CONTROL_REASON = "not assessed: reaction-control regime"
LEVEL_TEXT = {0: "not assessed", 1: "Level 1", 2: "Level 2", 3: "Level 3", 4: "worse than Level 3"}


class HandlingQualitiesSpecError(InputError):
    pass


@dataclass(frozen=True)
class HqSpec:
    """The parsed spec file (plain nested dicts, as in the YAML)."""

    doc: dict[str, Any]
    source: str

    def __getitem__(self, key: str) -> Any:
        return self.doc[key]

    @property
    def min_dynamic_pressure(self) -> float:
        """[Pa] the dynamic pressure below which no mode is rated (applicability section)."""
        return float(self.doc["applicability"]["min_dynamic_pressure_psf"]) * units.PSF


@dataclass(frozen=True)
class Assessment:
    """Whether the criteria apply at a flight state: assessed (bool), reason ("" when assessed,
    else REACTION_CONTROL_REASON with the numbers), dynamic_pressure and threshold [Pa]."""

    assessed: bool
    reason: str
    dynamic_pressure: float
    threshold: float


def assessment(dynamic_pressure: float, spec: HqSpec) -> Assessment:
    """The criteria apply where qbar [Pa] >= the spec's minimum (aerodynamic flight)."""
    q, q_min = float(dynamic_pressure), spec.min_dynamic_pressure
    if q >= q_min:
        return Assessment(True, "", q, q_min)
    why = (
        f"{REACTION_CONTROL_REASON} (qbar {q:.4g} Pa < {q_min:.4g} Pa = {q_min / units.PSF:g} psf)"
    )
    return Assessment(False, why, q, q_min)


def default_spec_path() -> Path:
    return config_dir() / "handling_qualities" / "mil_f_8785c.yaml"


def load_spec(path: Path | str | None = None) -> HqSpec:
    path = Path(path) if path is not None else default_spec_path()
    if not path.is_file():
        raise HandlingQualitiesSpecError(f"{path}: no such handling-qualities file")
    try:
        doc = read_yaml(path)
    except YamlFileError as exc:
        raise HandlingQualitiesSpecError(str(exc)) from None
    for key in ("applicability", "short_period", "dutch_roll", "roll", "spiral", "phugoid"):
        if not isinstance(doc, dict) or key not in doc:
            raise HandlingQualitiesSpecError(f"{path}: missing section '{key}'")
    q_min = (doc["applicability"] or {}).get("min_dynamic_pressure_psf")
    if isinstance(q_min, bool) or not isinstance(q_min, int | float) or not q_min >= 0:
        raise HandlingQualitiesSpecError(
            f"{path}: applicability.min_dynamic_pressure_psf must be a number >= 0 (got {q_min!r})"
        )
    return HqSpec(doc, str(path))


def _within(x: float, lim: dict) -> bool:
    lo, hi = lim.get("min"), lim.get("max")
    return (lo is None or x >= lo) and (hi is None or x <= hi)


def _band_level(x: float, spec: dict) -> int:
    if not math.isfinite(x) and not (x == math.inf):
        return WORSE_THAN_3
    for level in (1, 2, 3):
        if _within(x, spec[f"level{level}"]):
            return level
    return WORSE_THAN_3


def short_period_level(zeta: float, omega_n: float, n_alpha: float, spec: HqSpec) -> tuple:
    """(level, criteria, reason) from the damping ratio and CAP = omega_n^2 / (n/alpha).

    n_alpha [g/rad] > 0; n_alpha <= 0 or nan makes CAP unassessable (criterion skipped, stated)."""
    sp = spec["short_period"]
    if not math.isfinite(zeta):
        return WORSE_THAN_3, {"zeta": math.nan}, "no damping ratio: divergent real root"
    lz = _band_level(zeta, sp["zeta"])
    crit: dict[str, Any] = {"zeta": zeta, "zeta_level": lz}
    reasons = [f"zeta {zeta:.3g} -> {LEVEL_TEXT[lz]}"]
    level = lz
    if math.isfinite(n_alpha) and n_alpha > 0 and math.isfinite(omega_n):
        cap = omega_n**2 / n_alpha
        lc = _band_level(cap, sp["cap"])
        crit.update(cap=cap, cap_level=lc, n_alpha=n_alpha)
        reasons.append(f"CAP {cap:.3g} 1/(g s^2) -> {LEVEL_TEXT[lc]}")
        level = max(level, lc)
    else:
        crit.update(cap=math.nan, cap_level=NOT_ASSESSED, n_alpha=n_alpha)
        reasons.append("CAP not assessed (n/alpha <= 0)")
    return level, crit, "; ".join(reasons)


def dutch_roll_level(zeta: float, omega_n: float, spec: HqSpec) -> tuple:
    dr = spec["dutch_roll"]
    if not (math.isfinite(zeta) and math.isfinite(omega_n)):
        return WORSE_THAN_3, {"zeta": zeta, "omega_n": omega_n}, "divergent real root"
    zw = zeta * omega_n
    crit = {"zeta": zeta, "omega_n": omega_n, "zeta_omega_n": zw}
    for level in (1, 2, 3):
        lim = dr[f"level{level}"]
        ok = (
            (lim.get("zeta_min") is None or zeta >= lim["zeta_min"])
            and (lim.get("zeta_omega_n_min") is None or zw >= lim["zeta_omega_n_min"])
            and (lim.get("omega_n_min") is None or omega_n >= lim["omega_n_min"])
        )
        if ok:
            return level, crit, f"zeta {zeta:.3g}, zeta*omega_n {zw:.3g}, omega_n {omega_n:.3g}"
    return WORSE_THAN_3, crit, f"zeta {zeta:.3g}, omega_n {omega_n:.3g} below Level 3 minima"


def roll_level(root: float, spec: HqSpec) -> tuple:
    lim = spec["roll"]["time_constant_max_s"]
    if not root < 0:
        return WORSE_THAN_3, {"time_constant": math.nan}, f"roll root {root:.3g} 1/s not convergent"
    tr = -1.0 / root
    crit = {"time_constant": tr}
    for level in (1, 2, 3):
        if tr <= lim[f"level{level}"]:
            return level, crit, f"T_R {tr:.4g} s"
    return WORSE_THAN_3, crit, f"T_R {tr:.4g} s > {lim['level3']} s"


def spiral_level(root: float, spec: HqSpec) -> tuple:
    lim = spec["spiral"]["time_to_double_min_s"]
    if root <= 0:
        return 1, {"time_to_double": math.nan}, "spiral convergent (meets all Levels)"
    t2 = math.log(2.0) / root
    crit = {"time_to_double": t2}
    for level in (1, 2, 3):
        if t2 >= lim[f"level{level}"]:
            return level, crit, f"T2 {t2:.4g} s"
    return WORSE_THAN_3, crit, f"T2 {t2:.4g} s < {lim['level3']} s"


def phugoid_level(mode: ModeResult, spec: HqSpec) -> tuple:
    ph = spec["phugoid"]
    growth = max(r.real for r in mode.roots)
    t2 = math.log(2.0) / growth if growth > 0 else math.inf
    crit = {"zeta": mode.zeta, "time_to_double": t2}
    if growth <= 0:
        # stable: oscillatory zeta >= 0 by construction; a stable real pair has zeta >= 1
        z = mode.zeta if math.isfinite(mode.zeta) else 1.0
        level = 1 if z >= ph["level1"]["zeta_min"] else 2
        return level, crit, f"zeta {z:.3g}"
    if mode.kind == "oscillatory" and mode.zeta >= ph["level2"]["zeta_min"]:
        return 2, crit, f"zeta {mode.zeta:.3g}"
    if t2 >= ph["level3"]["time_to_double_min_s"]:
        return 3, crit, f"divergent, T2 {t2:.4g} s"
    return (
        WORSE_THAN_3,
        crit,
        f"divergent, T2 {t2:.4g} s < {ph['level3']['time_to_double_min_s']} s",
    )


def rate_modes(
    modes: dict[str, ModeResult], n_alpha: float, spec: HqSpec, dynamic_pressure: float
) -> dict[str, ModeResult]:
    """Each mode with its level, reason and criteria filled in (in place; returned as a dict).

    dynamic_pressure [Pa]: below the spec's minimum every mode is LEVEL_NOT_ASSESSED with the
    reaction-control reason (:func:`assessment`); its criteria still hold the figures and the
    per-criterion levels (what each number would meet), for analysis, never as its Level."""
    out: dict[str, ModeResult] = {}
    applies = assessment(dynamic_pressure, spec)
    for name, m in modes.items():
        if name in ("roll", "spiral") and m.kind != "real":
            m.level, m.reason = NOT_ASSESSED, "coupled roll-spiral oscillation"
            out[name] = m
            continue
        if name == "short_period":
            level, crit, why = short_period_level(m.zeta, m.omega_n, n_alpha, spec)
        elif name == "dutch_roll":
            level, crit, why = dutch_roll_level(m.zeta, m.omega_n, spec)
        elif name == "roll":
            level, crit, why = roll_level(m.roots[0].real, spec)
        elif name == "spiral":
            level, crit, why = spiral_level(m.roots[0].real, spec)
        elif name == "phugoid":
            level, crit, why = phugoid_level(m, spec)
        else:
            level, crit, why = NOT_ASSESSED, {}, "no requirement"
        if not applies.assessed:
            level, why = LEVEL_NOT_ASSESSED, applies.reason
        m.level, m.reason, m.criteria = level, why, crit
        out[name] = m
    return out


def rating_everywhere(spec: HqSpec) -> HqSpec:
    """The spec with no applicability limit (min_dynamic_pressure_psf 0): every sample rated,
    as the thesis does (Sec. 7.2); for reproducing the thesis' findings, not for the cockpit."""
    doc = dict(spec.doc)
    doc["applicability"] = {**(doc.get("applicability") or {}), "min_dynamic_pressure_psf": 0.0}
    return HqSpec(doc, f"{spec.source} (applicability off)")


def include_phugoid_in_overall(spec: HqSpec) -> bool:
    """The spec's overall.include_phugoid_in_overall (default False, as the thesis)."""
    return bool((spec.doc.get("overall") or {}).get("include_phugoid_in_overall", False))


def overall_level(modes: dict[str, ModeResult], spec: HqSpec) -> int:
    """Worst assessed Level (facts note sec. 7: a convention); the phugoid only if configured."""
    include_ph = include_phugoid_in_overall(spec)
    levels = [m.level for n, m in modes.items() if m.level > 0 and (include_ph or n != "phugoid")]
    return max(levels) if levels else NOT_ASSESSED
