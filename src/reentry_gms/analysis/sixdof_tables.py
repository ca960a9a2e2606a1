"""The numbers of docs/stability.md "model: sixdof", regenerated: ``python -m
reentry_gms.analysis.sixdof_tables`` prints the Markdown tables (trim along the entry, the modes
at a few times against the old 4-state consistent model, App. A derivatives against the Jacobian's
entries, Levels, turning points, the I_xz sign); ``--write-docs docs/stability.md`` puts them
between the page's MARKERS, and tests/core/test_docs_numbers.py checks the page equals them."""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import replace

import numpy as np

from reentry_gms.io.trajectory_file import Trajectory, load_trajectory
from reentry_gms.paths import default_trajectory
from reentry_gms.stability.model import StabilityModel, TrajectoryAnalysis
from reentry_gms.stability.modes import MODE_NAMES
from reentry_gms.stability.rigid_body import STATE_NAMES, RigidBody

TIMES = (300.0, 715.0, 1000.0, 1200.0, 1500.0, 1700.0, 1800.0, 1900.0)
S = {n: i for i, n in enumerate(STATE_NAMES)}
#: App. A derivative (consistent model, stability/longitudinal.py, lateral.py) -> the Jacobian
#: entry that is its counterpart (row state, column state, factor): same units after the factor
JACOBIAN_COUNTERPART = {
    "D_V": ("V", "V", -1.0),
    "L_alpha_V": ("gamma", "alpha", 1.0),
    "M_alpha": ("q", "alpha", 1.0),
    "M_q": ("q", "q", 1.0),
    "Y_v": ("beta", "beta", 1.0),
    "L_p": ("p", "p", 1.0),
    "L_r": ("p", "r", 1.0),
    "N_p": ("r", "p", 1.0),
    "N_r": ("r", "r", 1.0),
}


def _row(traj: Trajectory, t: float) -> int:
    return int(np.argmin(np.abs(np.asarray(traj.data["t"]) - t)))


def _fmt(x: float, digits: int = 3) -> str:
    return "" if not math.isfinite(x) else f"{x:.{digits}g}"


def _mode_cell(m) -> str:
    if m.kind == "oscillatory":
        return f"{_fmt(m.omega_n)} rad/s, zeta {_fmt(m.zeta, 2)}"
    return ", ".join(_fmt(k.real) for k in m.roots) + " 1/s"


def trim_table(a: TrajectoryAnalysis) -> list[str]:
    six = [(r.t, r.sixdof) for r in a.results if r.valid and r.sixdof]
    counts = Counter(s.trim for _, s in six)
    trimmed = [t for t, s in six if s.trim == "trimmed"]
    need = np.degrees([s.controls_needed[0] for _, s in six])
    out = [
        "| samples | trimmed | untrimmable | impossible | trimmed from..to [s] "
        "| elevon needed [deg] |",
        "|---|---|---|---|---|---|",
        f"| {len(six)} | {counts['trimmed']} | {counts['untrimmable']} | {counts['impossible']} | "
        f"{min(trimmed):.0f}..{max(trimmed):.0f} | {need.min():.0f}..{need.max():.0f} |"
        if trimmed
        else f"| {len(six)} | 0 | {counts['untrimmable']} | {counts['impossible']} | - | - |",
    ]
    return out


def modes_table(traj, six: StabilityModel, cons: StabilityModel) -> list[str]:
    names = ("short_period", "phugoid", "roll", "spiral", "dutch_roll")
    out = [
        "| t [s] | model | trim | " + " | ".join(names) + " | height |",
        "|---|---|---|" + "---|" * (len(names) + 1),
    ]
    for t in TIMES:
        s = {k: float(np.asarray(v)[_row(traj, t)]) for k, v in traj.data.items()}
        r6, rc = six.evaluate(s), cons.evaluate(s)
        cells6 = [f"{_mode_cell(r6.modes[n])} (L{r6.modes[n].level})" for n in names]
        cellsc = [f"{_mode_cell(rc.modes[n])} (L{rc.modes[n].level})" for n in names]
        h = r6.sixdof.height.roots[0].real
        out.append(
            f"| {t:.0f} | sixdof | {r6.sixdof.trim} | " + " | ".join(cells6) + f" | {_fmt(h)} |"
        )
        out.append(f"| {t:.0f} | consistent | - | " + " | ".join(cellsc) + " | - |")
    return out


def derivative_table(traj, six: StabilityModel) -> list[str]:
    rb = six.rigid_body
    out = [
        "| t [s] | " + " | ".join(f"{k}: App. A / Jacobian" for k in JACOBIAN_COUNTERPART) + " |",
        "|---|" + "---|" * len(JACOBIAN_COUNTERPART),
    ]
    for t in (300.0, 1000.0, 1200.0, 1700.0):
        s = {k: float(np.asarray(v)[_row(traj, t)]) for k, v in traj.data.items()}
        r = six.evaluate(s)
        lin = rb.linearise(s)
        cells = []
        for name, (row, col, f) in JACOBIAN_COUNTERPART.items():
            app = r.derivatives[name]
            jac = f * lin.a[S[row], S[col]]
            cells.append(f"{app:.3g} / {jac:.3g}")
        out.append(f"| {t:.0f} | " + " | ".join(cells) + " |")
    return out


def levels_table(a6: TrajectoryAnalysis, ac: TrajectoryAnalysis) -> list[str]:
    out = ["| mode | sixdof: L0/L1/L2/L3/worse | consistent: L0/L1/L2/L3/worse |", "|---|---|---|"]
    for name in (*MODE_NAMES, "overall"):
        cols = []
        for a in (a6, ac):
            lv = a.overall_level if name == "overall" else a.mode_array(name, "level")
            c = Counter(np.asarray(lv, dtype=int)[a.valid].tolist())
            cols.append("/".join(str(c.get(k, 0)) for k in (0, 1, 2, 3, 4)))
        out.append(f"| {name} | {cols[0]} | {cols[1]} |")
    return out


def ixz_table(traj, rb: RigidBody) -> list[str]:
    flipped = RigidBody(replace(rb.vehicle, ixz=-rb.vehicle.ixz), rb.aero, rb.controls)
    out = ["| t [s] | mode | Ixz = +0.28e6 slug ft^2 | Ixz = -0.28e6 |", "|---|---|---|---|"]
    for t in (715.0, 1000.0, 1700.0):
        s = {k: float(np.asarray(v)[_row(traj, t)]) for k, v in traj.data.items()}
        a, b = rb.linearise(s), flipped.linearise(s)
        for name in ("roll", "spiral", "dutch_roll"):
            out.append(
                f"| {t:.0f} | {name} | {_mode_cell(a.modes[name])} | {_mode_cell(b.modes[name])} |"
            )
    return out


MARKERS = (
    "<!-- generated by python -m reentry_gms.analysis.sixdof_tables: begin -->",
    "<!-- generated by python -m reentry_gms.analysis.sixdof_tables: end -->",
)


def docs_tables() -> str:
    """The Markdown of the page's generated sixdof section (the embedded entry)."""
    traj = load_trajectory(default_trajectory())
    six = StabilityModel.default(model="sixdof")
    cons = StabilityModel.default(model="consistent")
    a6, ac = six.analyze(traj), cons.analyze(traj)
    parts = [
        ("Trim along the entry", trim_table(a6)),
        ("Modes at a few times (sixdof against the old 4-state consistent model)",
         modes_table(traj, six, cons)),
        ("App. A derivatives (actual qbar) against the Jacobian's entries",
         derivative_table(traj, six)),
        ("Levels over the entry (valid samples)", levels_table(a6, ac)),
        ("Turning points (sixdof)",
         [f"- {e.mode}: {e.t:.1f} s, {e.direction}" for e in a6.turning_points]),
        ("The sign of I_xz", ixz_table(traj, six.rigid_body)),
    ]  # fmt: skip
    return "\n".join(f"#### {title}\n\n" + "\n".join(lines) + "\n" for title, lines in parts)


def main(argv: list[str] | None = None) -> int:
    import argparse

    from reentry_gms.analysis.model_comparison import write_docs

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--write-docs", metavar="PAGE", help="replace the page's generated section")
    args = p.parse_args(argv)
    text = docs_tables()
    if args.write_docs:
        write_docs(args.write_docs, text, MARKERS)
    else:
        print(text, end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
