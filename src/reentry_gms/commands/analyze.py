"""`reentry-gms analyze TRAJECTORY.csv --out DIR`: the stability model over a whole trajectory.

Writes DIR/stability.csv (one row per sample; columns in ``COLUMN_DOC``, documented in
docs/stability.md) and DIR/summary.json (P minimum and its time, turning points, Level-3-or-worse
intervals per mode and overall, Level histograms, the model settings and the aero fit residuals).
"""

from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path

import numpy as np

from reentry_gms.errors import InputError
from reentry_gms.io import safe_paths
from reentry_gms.io.trajectory_file import load_trajectory
from reentry_gms.stability import handling_qualities as hq
from reentry_gms.stability.longitudinal import FORCE_SCALES, VARIANTS
from reentry_gms.stability.model import (
    DEFAULT_MODEL,
    MODELS,
    StabilityModel,
    TrajectoryAnalysis,
)
from reentry_gms.stability.modes import MODE_NAMES

MODE_FIELDS = (
    ("kind", "-", "oscillatory | real | real_pair"),
    ("root1_re", "1/s", "first root, real part (Im >= 0 member of a complex pair)"),
    ("root1_im", "1/s", "first root, imaginary part"),
    ("root2_re", "1/s", "second root (pairs only; empty for roll and spiral)"),
    ("root2_im", "1/s", "second root, imaginary part"),
    ("zeta", "-", "damping ratio -Re k/|k| (pairs)"),
    ("omega_n", "rad/s", "natural frequency |k| (pairs), |k| for a single real root"),
    ("zeta_omega_n", "1/s", "-Re k"),
    ("time_constant", "s", "-1/k of the slowest stable root"),
    ("time_to_double", "s", "ln2/k of the fastest divergent root"),
    ("near_turning_point", "-", "1 when |separation| < tolerance"),
    ("separation", "-", "(k1-k2)^2/(|k1|+|k2|)^2: < 0 complex, > 0 real"),
    ("level", "-", "1, 2, 3, 4 = worse than Level 3, 0 = not assessed"),
)
BASE_COLUMNS = (
    ("t", "s", "mission time"),
    ("xi", "-", "vehicle lengths flown, GHAME l = 71.14 m"),
    ("valid", "-", "1 valid, 0 invalid (see reasons)"),
    ("reasons", "-", "why invalid, '; '-separated"),
    ("p", "-", "stability parameter P, Eq. 4.29"),
    ("p_damping", "-", "CL_a - CD - sigma Cm_q,l (comparison)"),
    ("omega1", "-", "Eq. 4.9 (per xi)"),
    ("omega0", "-", "Eq. 4.10 (per xi)"),
    ("clock_k1_re", "-", "second-order clock root k1 (per xi), real part"),
    ("clock_k1_im", "-", "imaginary part"),
    ("clock_k2_re", "-", "k2, real part"),
    ("clock_k2_im", "-", "imaginary part"),
    ("aero_extrapolated", "-", "1 when alpha or Mach is outside the GHAME tables"),
    ("aero_outside_validity", "-", "1 when outside the aero extension's validity (consistent)"),
    ("turning_point", "-", "1 when any mode is near a turning point"),
    ("overall_level", "-", "worst assessed Level (phugoid excluded by default)"),
    ("dynamic_pressure", "Pa", "0.5 rho V^2"),
    ("hq_assessed", "-", "1 when the Levels apply (qbar >= the spec's minimum, 10 psf)"),
    ("hq_reason", "-", "why not assessed: 'not assessed: reaction-control regime (...)'"),
    ("unstable", "-", "1 when any root of the linear model has Re > 0 (the stability verdict)"),
    ("verdict", "-", "the verdict: each diverging mode and its time to double"),
    ("unstable_mode", "-", "the fastest-diverging mode (empty when stable)"),
    ("unstable_time_to_double", "s", "its ln 2 / Re k"),
    ("n_alpha", "g/rad", "normal load factor per radian of alpha (CAP)"),
    ("sp_cap", "1/(g s^2)", "short-period CAP = omega_n^2/(n/alpha)"),
    ("trim", "-", "model sixdof: trimmed | untrimmable | impossible (no Level unless trimmed)"),
    ("delta_e", "rad", "model sixdof: elevon of the reference (held at the limit if untrimmable)"),
    ("delta_e_needed", "rad", "model sixdof: elevon for Cm = 0 before the limits"),
    ("qbar", "Pa", "model sixdof: dynamic pressure of the reference"),
    ("height_root", "1/s", "model sixdof: the height (altitude) mode's real root"),
    ("lon_w3", "1/s", "longitudinal quartic s^4 + w3 s^3 + w2 s^2 + w1 s + w0"),
    ("lon_w2", "1/s^2", ""),
    ("lon_w1", "1/s^3", ""),
    ("lon_w0", "1/s^4", ""),
    ("lat_w3", "1/s", "lateral quartic, Eqs. 6.12-6.15"),
    ("lat_w2", "1/s^2", ""),
    ("lat_w1", "1/s^3", ""),
    ("lat_w0", "1/s^4", ""),
)
COLUMN_DOC = BASE_COLUMNS + tuple(
    (f"{m}_{f}", unit, text) for m in MODE_NAMES for f, unit, text in MODE_FIELDS
)


def add_parser(sub) -> None:
    p = sub.add_parser(
        "analyze",
        help="stability along a trajectory: P, roots, modal figures, handling-quality Levels",
        description=__doc__.split("\n\n")[0],
    )
    p.add_argument(
        "trajectory",
        type=Path,
        help="trajectory CSV (reentry-gms format), or a shipped one by name (ghame_orbiter049)",
    )
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument(
        "--model",
        choices=MODELS,
        default=DEFAULT_MODEL,
        help="sixdof (default: modes from the Jacobian of the nonlinear 6-DOF rigid body about "
        "the trimmed, banked reference), consistent (the 4-state models with the actual dynamic "
        "pressure, trim by decree, V^2/r, Ixz) or thesis (App. A as printed, the thesis' fits); "
        "docs/stability.md",
    )
    p.add_argument(
        "--variant",
        choices=VARIANTS,
        default="derived",
        help="second-order coefficients: derived (default) or as printed in the thesis",
    )
    p.add_argument(
        "--force-scale",
        choices=FORCE_SCALES,
        default="thesis_1g",
        help="App. A qbar S/m (model thesis): thesis_1g = g/CL (default) or dynamic_pressure",
    )
    p.add_argument(
        "--a6-cm",
        choices=("deck", "trim"),
        default="deck",
        help="Cm in App. A.6 (model thesis): deck value at delta_e = 0 (as printed, default) or 0",
    )
    p.add_argument("--vehicle", type=Path, default=None, help="vehicle YAML (default GHAME)")
    p.set_defaults(func=run)


def _fmt(x) -> str:
    if isinstance(x, bool | np.bool_):
        return "1" if x else "0"
    if isinstance(x, str):
        return x
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return ""
    if isinstance(x, int | np.integer):
        return str(int(x))
    return repr(float(x))


def rows(analysis: TrajectoryAnalysis):
    """One dict per sample with the COLUMN_DOC keys."""
    for r in analysis.results:
        row = {
            "t": r.t,
            "xi": r.xi,
            "valid": r.valid,
            "reasons": "; ".join(r.reasons),
            "p": r.p,
            "p_damping": r.p_damping,
            "omega1": r.omega1,
            "omega0": r.omega0,
            "clock_k1_re": r.clock_roots[0].real,
            "clock_k1_im": r.clock_roots[0].imag,
            "clock_k2_re": r.clock_roots[1].real,
            "clock_k2_im": r.clock_roots[1].imag,
            "aero_extrapolated": r.aero_extrapolated,
            "aero_outside_validity": r.aero_outside_validity,
            "turning_point": r.turning_point,
            "overall_level": r.overall_level,
            "dynamic_pressure": r.dynamic_pressure,
            "hq_assessed": r.hq_assessed,
            "hq_reason": r.hq_reason,
            "n_alpha": r.n_alpha,
        }
        verdict = r.verdict if r.valid else None
        fastest = verdict.fastest if verdict else None
        row["unstable"] = bool(verdict and verdict.unstable)
        row["verdict"] = verdict.text if verdict else ""
        row["unstable_mode"] = fastest.mode if fastest else ""
        row["unstable_time_to_double"] = fastest.time_to_double if fastest else math.nan
        sp = r.modes.get("short_period")
        row["sp_cap"] = sp.criteria.get("cap", math.nan) if sp else math.nan
        six = r.sixdof
        row["trim"] = six.trim if six else ""
        row["delta_e"] = six.controls[0] if six else math.nan
        row["delta_e_needed"] = six.controls_needed[0] if six else math.nan
        row["qbar"] = six.qbar if six else math.nan
        row["height_root"] = six.height.roots[0].real if six else math.nan
        for k, v in zip(("w3", "w2", "w1", "w0"), r.longitudinal_polynomial, strict=True):
            row[f"lon_{k}"] = v
        for k, v in zip(("w3", "w2", "w1", "w0"), r.lateral_polynomial, strict=True):
            row[f"lat_{k}"] = v
        for name in MODE_NAMES:
            m = r.modes.get(name)
            if m is None:
                for f, _, _ in MODE_FIELDS:
                    row[f"{name}_{f}"] = 0 if f == "level" else math.nan
                continue
            k1 = m.roots[0]
            k2 = m.roots[1] if len(m.roots) > 1 else complex(math.nan, math.nan)
            row.update(
                {
                    f"{name}_kind": m.kind,
                    f"{name}_root1_re": k1.real,
                    f"{name}_root1_im": k1.imag,
                    f"{name}_root2_re": k2.real,
                    f"{name}_root2_im": k2.imag,
                    f"{name}_zeta": m.zeta,
                    f"{name}_omega_n": m.omega_n,
                    f"{name}_zeta_omega_n": m.zeta_omega_n,
                    f"{name}_time_constant": m.time_constant,
                    f"{name}_time_to_double": m.time_to_double,
                    f"{name}_near_turning_point": m.near_turning_point,
                    f"{name}_separation": m.separation,
                    f"{name}_level": m.level,
                }
            )
        yield row


def trim_counts(analysis: TrajectoryAnalysis) -> dict[str, int] | None:
    """model sixdof: valid samples per trim state (trimmed, untrimmable, impossible)."""
    six = [r.sixdof for r in analysis.results if r.valid and r.sixdof is not None]
    if not six:
        return None
    return {k: sum(1 for x in six if x.trim == k) for k in ("trimmed", "untrimmable", "impossible")}


def summary(analysis: TrajectoryAnalysis, source: str) -> dict:
    """The summary JSON document."""
    model = analysis.model
    valid = analysis.valid
    pmin, tmin = analysis.p_minimum() if valid.any() else (math.nan, math.nan)
    imin = int(np.argmin(np.where(valid, analysis.p, np.inf))) if valid.any() else 0

    def hist(levels) -> dict[str, int]:
        lv = np.asarray(levels)[valid]
        return {str(k): int((lv == k).sum()) for k in (0, 1, 2, 3, 4)}

    fits: dict[str, dict] = {}
    for f in model.aero.fit_report():
        q = fits.setdefault(
            f["quantity"], {"degree": f["degree"], "max_rms_residual": 0.0, "max_abs_residual": 0.0}
        )
        q["max_rms_residual"] = max(q["max_rms_residual"], f["rms_residual"])
        q["max_abs_residual"] = max(q["max_abs_residual"], f["max_residual"])
    return {
        "trajectory": source,
        "samples": len(analysis),
        "valid_samples": int(valid.sum()),
        "trim": trim_counts(analysis),
        "t_range_s": [float(analysis.t[0]), float(analysis.t[-1])],
        "model": {
            "model": model.model_name,
            "aero_method": model.aero_method,
            "vehicle": model.vehicle.name,
            "reference_length_m": model.vehicle.length,
            "second_order_variant": model.variant,
            "force_scale": model.force_scale,
            "a6_cm": model.a6_cm,
            "atmosphere_for_dlnrho_dh": model.atmosphere_name,
            "handling_qualities": "MIL-F-8785C Class III Category B",
            "turning_point_tolerance": model.tp_tol,
        },
        "p_minimum": {"value": pmin, "t_s": tmin, "xi": float(analysis.xi[imin])},
        "p_all_positive": bool((analysis.p[valid] > 0).all()) if valid.any() else None,
        "hq_applicability": {
            "min_dynamic_pressure_pa": model.spec.min_dynamic_pressure,
            "not_assessed_samples": int(
                sum(r.valid and not r.hq_assessed for r in analysis.results)
            ),
            "reason": hq.REACTION_CONTROL_REASON,
        },
        "unstable_samples": {
            m: int(
                sum(
                    r.valid and any(d.mode == m for d in r.verdict.divergences)
                    for r in analysis.results
                )
            )
            for m in (*MODE_NAMES, "roll_spiral")
        },
        "aero_extrapolated_fraction": float(analysis.aero_extrapolated[valid].mean())
        if valid.any()
        else None,
        "aero_outside_validity_fraction": float(analysis.aero_outside_validity[valid].mean())
        if valid.any()
        else None,
        "turning_points": [e.__dict__ for e in analysis.turning_points],
        "level3_or_worse_intervals_s": analysis.level3_or_worse_intervals(),
        "level_histogram": {
            **{m: hist(analysis.mode_array(m, "level")) for m in MODE_NAMES},
            "overall": hist(analysis.overall_level),
        },
        "aero_fit_residuals": fits,
    }


def run(args) -> int:
    from reentry_gms.commands.trajectory import flyability_lines
    from reentry_gms.io.trajectory_file import resolve_trajectory

    args.trajectory = resolve_trajectory(args.trajectory)
    traj = load_trajectory(args.trajectory)
    try:
        model = StabilityModel.default(
            vehicle_path=args.vehicle,
            variant=args.variant,
            force_scale=args.force_scale,
            a6_cm=args.a6_cm,
            model=args.model,
        )
    except OSError as exc:
        raise InputError(f"cannot load the stability model: {exc}") from None
    analysis = model.analyze(traj)
    out: Path = args.out
    inputs = [p for p in (args.trajectory, args.vehicle) if p]
    for name in ("stability.csv", "summary.json"):
        safe_paths.refuse_same_file(out / name, inputs)
    names = [c for c, _, _ in COLUMN_DOC]
    with safe_paths.open_output(out / "stability.csv", "w", root=out, newline="") as f:
        f.write(f"# source: {traj.source}\n")
        f.write(f"# model: {model.model_name}; aero: {model.aero_method}\n")
        f.write("# units: " + " ".join(f"{c}[{u}]" for c, u, _ in COLUMN_DOC) + "\n")
        w = csv.writer(f)
        w.writerow(names)
        for row in rows(analysis):
            w.writerow([_fmt(row[c]) for c in names])
    doc = summary(analysis, traj.source)
    fly_doc, warning = flyability_lines(traj)
    doc["flyability_ghame"] = fly_doc
    safe_paths.write_text(out / "summary.json", json.dumps(doc, indent=2, allow_nan=True), root=out)
    print(f"analyzed {doc['samples']} samples ({doc['valid_samples']} valid) -> {out}")
    print(
        f"P minimum {doc['p_minimum']['value']:.4g} at t = {doc['p_minimum']['t_s']:.0f} s; "
        f"{len(doc['turning_points'])} turning point(s)"
    )
    if warning:
        print(warning, file=sys.stderr)
    return 0
