"""The docs/trajectory.md tables of the three shipped paths, generated so they cannot drift:

    python -m reentry_gms.commands.path_tables            # rewrites the marked block in the docs

1. the paths side by side (heat load, downrange, crossrange, peak heating, peak g, duration,
   GHAME's flyability of each: trimmable and flyable fractions, worst lift residual);
2. the stability analysis on each, per model (thesis, consistent, sixdof): P minimum and its
   time, the Level-3-or-worse intervals, the fraction of samples the 6-DOF trim can trim;
3. the modes on each, per model: how long each mode is Level 3 or worse and when first.
"""

from __future__ import annotations

import functools
import re

import numpy as np

from reentry_gms.commands.analyze import trim_counts
from reentry_gms.io.trajectory_file import load_trajectory, resolve_trajectory
from reentry_gms.paths import config_dir
from reentry_gms.stability.handling_qualities import load_spec
from reentry_gms.stability.model import MODE_NAMES, MODELS, StabilityModel
from reentry_gms.trajectory.dynamics import track_ranges
from reentry_gms.trajectory.path_following import flyability
from reentry_gms.units import BTU_PER_FT2_S, NMI

PATHS = ("orbiter049_min_heat", "ghame_orbiter049", "ghame_min_heat")
BEGIN, END = "<!-- path_tables:begin -->", "<!-- path_tables:end -->"


def _intervals(iv) -> str:
    if not iv:
        return "none"
    spans = [f"{a:.0f}-{b:.0f}" for a, b in iv]
    total = sum(b - a for a, b in iv)
    head = ", ".join(spans[:4]) + (f", ... ({len(spans)} intervals)" if len(spans) > 4 else "")
    return f"{head} s ({total:.0f} s in all)"


def _reversals(tr) -> str:
    """Times [s] where the bank changes sign (midpoint of the two samples)."""
    sign = np.sign(tr.bank)
    k = np.flatnonzero(sign[:-1] * sign[1:] < 0)
    return ", ".join(f"{0.5 * (tr.t[i] + tr.t[i + 1]):.0f}" for i in k) or "none"


def path_rows() -> list[str]:
    head = (
        "| path | heat load [BTU/ft^2] | downrange [nmi] | crossrange [nmi] | peak heating "
        "[BTU/ft^2/s] (t) | peak g (t) | duration [s] | GHAME: trimmable / flyable | worst "
        "lift residual [m/s^2] (t) | bank reversals [s] |"
    )
    out = [head, "|" + "---|" * 10]
    for name in PATHS:
        tr = load_trajectory(resolve_trajectory(name))
        q = tr.heat_rate / BTU_PER_FT2_S
        load = float(np.trapezoid(q, tr.t))
        d, c = track_ranges(
            tr.latitude[-1], tr.longitude[-1], tr.latitude[0], tr.longitude[0], tr.heading[0]
        )
        iq, ig = int(np.argmax(q)), int(np.argmax(tr.load_factor))
        fy = flyability(tr)
        trim = float(np.mean((fy.code & 1) == 0))
        iw = int(np.argmax(np.abs(fy.lift_residual)))
        out.append(
            f"| {name} | {load:,.0f} | {d / NMI:,.1f} | {c / NMI:,.1f} | {q[iq]:.1f} "
            f"({tr.t[iq]:.0f} s) | {tr.load_factor[ig]:.3f} ({tr.t[ig]:.0f} s) | "
            f"{tr.duration:.1f} | {100 * trim:.1f} % / {100 * fy.flyable.mean():.1f} % | "
            f"{fy.lift_residual[iw]:+.2f} ({tr.t[iw]:.0f} s) | {_reversals(tr)} |"
        )
    return out


@functools.cache
def _analysis(name: str, model: str):
    """(trajectory, the model's analysis of it), once per path and model."""
    tr = load_trajectory(resolve_trajectory(name))
    return tr, StabilityModel.default(model=model).analyze(tr)


def stability_rows() -> list[str]:
    out = [
        "| path | model | P min (t) | Level 3 or worse (overall) | 6-DOF trim: trimmed, all / "
        "where qbar >= 479 Pa |",
        "|---|---|---|---|---|",
    ]
    for name in PATHS:
        for m in MODELS:
            tr, a = _analysis(name, m)
            pmin, tmin = a.p_minimum()
            trim = "-"
            if m == "sixdof" and trim_counts(a):
                ok = np.array(
                    [r.sixdof is not None and r.sixdof.trim == "trimmed" for r in a.results]
                )
                aero = tr.dynamic_pressure >= load_spec().min_dynamic_pressure
                trim = f"{100 * ok.mean():.1f} % / {100 * ok[aero].mean():.1f} %"
            out.append(
                f"| {name} | {m} | {pmin:.3f} ({tmin:.0f} s) | "
                f"{_intervals(a.level3_or_worse_intervals()['overall'])} | {trim} |"
            )
    return out


def mode_rows() -> list[str]:
    """Per path and model: seconds of Level 3 or worse per mode (sum of the sampled runs) and
    the first such time; "-" where the mode is never Level 3 or worse."""
    out = [
        "| path | model | " + " | ".join(f"{m}: L3+ [s] (first)" for m in MODE_NAMES) + " |",
        "|---|---|" + "---|" * len(MODE_NAMES),
    ]
    for name in PATHS:
        for m in MODELS:
            _, a = _analysis(name, m)
            iv = a.level3_or_worse_intervals()
            cells = [
                f"{sum(b - t0 for t0, b in iv[mode]):.0f} ({iv[mode][0][0]:.0f} s)"
                if iv[mode]
                else "-"
                for mode in MODE_NAMES
            ]
            out.append(f"| {name} | {m} | " + " | ".join(cells) + " |")
    return out


def block() -> str:
    return "\n".join([BEGIN, "", *path_rows(), "", *stability_rows(), "", *mode_rows(), "", END])


def main() -> int:
    doc = config_dir().parent / "docs" / "trajectory.md"
    text = doc.read_text()
    new = block()
    if BEGIN in text:
        text = re.sub(re.escape(BEGIN) + ".*?" + re.escape(END), lambda _: new, text, flags=re.S)
    else:
        text = text.rstrip("\n") + "\n\n" + new + "\n"
    doc.write_text(text)
    print(new)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
