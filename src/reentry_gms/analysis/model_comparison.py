"""model: thesis vs model: consistent along an entry, with the consistent model run once per aero
extension variant (the band), and model: sixdof (the 6-DOF Jacobian, the advisory's default): P,
modal roots and Levels side by side (issues 11, 21; report section and docs/stability.md "Model
variants", "Model sixdof").

    python -m reentry_gms.analysis.model_comparison [TRAJECTORY.csv]   # the numbers as JSON
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass

import numpy as np

from reentry_gms.io.trajectory_file import Trajectory, load_trajectory
from reentry_gms.stability.aero_extension import REPORT_VARIANTS
from reentry_gms.stability.model import StabilityModel, TrajectoryAnalysis
from reentry_gms.stability.modes import MODE_NAMES

LEVEL_NAMES = {1: "L1", 2: "L2", 3: "L3", 4: "worse"}


@dataclass
class Comparison:
    """thesis: the thesis model; runs: aero variant name -> consistent-model analysis
    (``primary`` is the consistent model of the advisory)."""

    thesis: TrajectoryAnalysis
    runs: dict[str, TrajectoryAnalysis]
    sixdof: TrajectoryAnalysis | None = None

    @property
    def consistent(self) -> TrajectoryAnalysis:
        return self.runs["primary"]

    def p_band(self) -> tuple[np.ndarray, np.ndarray]:
        """Per sample, min and max of P over the consistent model's aero variants."""
        p = np.array([a.p for a in self.runs.values()])
        return np.nanmin(p, axis=0), np.nanmax(p, axis=0)


def compare(traj: Trajectory) -> Comparison:
    """Analyse the trajectory with the thesis model and each consistent-model aero variant."""
    thesis = StabilityModel.default(model="thesis").analyze(traj)
    runs = {
        name: StabilityModel.default(model="consistent", aero_variant=v).analyze(traj)
        for name, v in REPORT_VARIANTS.items()
    }
    sixdof = StabilityModel.default(model="sixdof").analyze(traj)
    return Comparison(thesis, runs, sixdof)


def _share(levels: np.ndarray, valid: np.ndarray) -> dict[str, float]:
    lv = np.asarray(levels)[valid]
    return {LEVEL_NAMES[k]: float((lv == k).mean()) for k in (1, 2, 3, 4) if (lv == k).any()}


def _range(x) -> list[float]:
    """[min, max] of the finite values ([nan, nan] if none)."""
    x = np.asarray(x, dtype=float)
    f = x[np.isfinite(x)]
    return [float(f.min()), float(f.max())] if f.size else [math.nan, math.nan]


def figures_of_merit(a: TrajectoryAnalysis) -> dict:
    """The numbers of the thesis-findings table for one analysis."""
    ok = a.valid
    pmin, tmin = a.p_minimum()
    sp = a.results[0].modes["short_period"]
    cap = np.array([r.modes["short_period"].criteria.get("cap", math.nan) for r in a.results])
    tr = a.mode_array("roll", "time_constant")
    t2 = a.mode_array("spiral", "time_to_double")
    roll_root = a.mode_roots("roll")[:, 0].real
    spiral_root = a.mode_roots("spiral")[:, 0].real
    return {
        "model": a.model.model_name,
        "aero_method": a.model.aero_method,
        "p_min": pmin,
        "p_min_t_s": tmin,
        "p_entry": float(a.p[0]),
        "p_range": _range(a.p),
        "p_all_positive": bool((a.p[ok] > 0).all()),
        "cap_entry": float(sp.criteria.get("cap", math.nan)),
        "cap_range": _range(cap),
        "sp_zeta_range": _range(a.mode_array("short_period", "zeta")),
        "roll_stable_everywhere": bool((roll_root[ok] < 0).all()),
        "spiral_unstable_everywhere": bool((spiral_root[ok] > 0).all()),
        "roll_time_constant_s": _range(tr),
        "spiral_time_to_double_s": _range(t2),
        "turning_points": [
            (e.mode, round(float(e.t), 1)) for e in a.turning_points if e.mode == "phugoid"
        ],
        "level_share": {
            **{m: _share(a.mode_array(m, "level"), ok) for m in MODE_NAMES},
            "overall": _share(a.overall_level, ok),
        },
        "aero_outside_validity_share": float(a.aero_outside_validity[ok].mean()),
        "untrimmable_share": float(
            np.mean([r.sixdof.trim != "trimmed" for r in a.results if r.valid])
            if a.model.model_name == "sixdof"
            else 0.0
        ),
    }


def summary(comp: Comparison) -> dict:
    """All numbers: per run, and the P band of the consistent model over its aero variants."""
    lo, hi = comp.p_band()
    return {
        "thesis": figures_of_merit(comp.thesis),
        "consistent": {name: figures_of_merit(a) for name, a in comp.runs.items()},
        **({"sixdof": figures_of_merit(comp.sixdof)} if comp.sixdof is not None else {}),
        "p_band_max_width": float(np.nanmax(hi - lo)),
        "p_band_at_entry": [float(lo[0]), float(hi[0])],
    }


def figures(comp: Comparison, save) -> None:
    """P, roots and Levels along the entry, thesis vs consistent (band over the aero variants);
    save(fig, name) writes one figure."""
    import matplotlib.pyplot as plt

    th, co = comp.thesis, comp.consistent
    lo, hi = comp.p_band()
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(th.t, th.p, label="thesis (App. A as printed, least-squares fits)")
    ax.plot(co.t, co.p, label="consistent (impact-theory extension, primary)")
    ax.fill_between(co.t, lo, hi, alpha=0.3, label="consistent: band over the aero variants")
    ax.set_xlabel("mission time [s]")
    ax.set_ylabel("P, Eq. 4.29 [-]")
    ax.set_title("P along the entry: thesis vs consistent model")
    ax.legend(fontsize=8)
    save(fig, "model_comparison_p.png")

    fig, axes = plt.subplots(len(MODE_NAMES), 2, figsize=(12, 13), sharex=True)
    for row, mode in enumerate(MODE_NAMES):
        ax_r, ax_l = axes[row]
        for name, a, style in (("thesis", th, "-"), ("consistent", co, "-")):
            r = a.mode_roots(mode)[:, 0]
            ax_r.plot(a.t, r.real, style, label=f"{name} Re k")
            if mode in ("short_period", "phugoid", "dutch_roll"):
                ax_r.plot(a.t, np.abs(r.imag), ":", label=f"{name} |Im k|")
            ax_l.plot(a.t, a.mode_array(mode, "level"), style, label=name)
        for name, a in comp.runs.items():
            if name != "primary":
                ax_l.plot(a.t, a.mode_array(mode, "level"), lw=0.6, alpha=0.6, label=name)
        ax_r.set_yscale("symlog", linthresh=1e-4)
        ax_r.set_ylabel(f"{mode} [1/s]")
        ax_l.set_ylabel(f"{mode} Level")
        ax_l.set_yticks([0, 1, 2, 3, 4], ["n/a", "1", "2", "3", "worse"])
        if row == 0:
            ax_r.legend(fontsize=7)
            ax_l.legend(fontsize=6)
    axes[-1][0].set_xlabel("mission time [s]")
    axes[-1][1].set_xlabel("mission time [s]")
    fig.suptitle("Roots and MIL-F-8785C Levels: thesis vs consistent (and its aero variants)")
    save(fig, "model_comparison_roots_levels.png")


def section(comp: Comparison) -> str:
    """The report's markdown section (numbers from summary())."""
    s = summary(comp)

    six = [s["sixdof"]] if "sixdof" in s else []

    def row(label, f):
        cells = [f(s["thesis"])] + [f(v) for v in six] + [f(v) for v in s["consistent"].values()]
        return f"| {label} | " + " | ".join(cells) + " |"

    names = list(s["consistent"])
    six_head = ["sixdof (6-DOF Jacobian)"] if six else []
    lines = [
        "\n## Model variants: thesis vs consistent (issue 11)\n",
        "Consistent model (actual qbar, trimmed Cm, V^2/r, Ixz, CAP with g0) with each aero "
        "extension variant; the band of P is the spread over the variants "
        f"(max width {s['p_band_max_width']:.3g}). docs/stability.md explains every choice.\n",
        f"Models: thesis = `{s['thesis']['aero_method']}`; "
        + "; ".join(f"{n} = `{v['aero_method']}`" for n, v in s["consistent"].items())
        + "\n",
        "| | thesis | " + " | ".join(six_head + [f"consistent: {n}" for n in names]) + " |",
        "|---|---|" + "---|" * (len(names) + len(six)),
        row("P min (t)", lambda v: f"{v['p_min']:.3f} ({v['p_min_t_s']:.0f} s)"),
        row("P at entry", lambda v: f"{v['p_entry']:.3f}"),
        row("CAP at entry", lambda v: f"{v['cap_entry']:.3g}"),
        row("roll T_R [s]", lambda v: "{:.3g}..{:.3g}".format(*v["roll_time_constant_s"])),
        row("spiral T2 [s]", lambda v: "{:.3g}..{:.3g}".format(*v["spiral_time_to_double_s"])),
        row("untrimmable, no Level", lambda v: f"{100 * v['untrimmable_share']:.0f} %"),
    ]
    for mode in (*MODE_NAMES, "overall"):
        lines.append(
            row(
                f"{mode} Levels",
                lambda v, m=mode: ", ".join(
                    f"{100 * x:.0f} % {k}" for k, x in v["level_share"][m].items()
                ),
            )
        )
    lines.append("\n![P](model_comparison_p.png)\n\n![roots](model_comparison_roots_levels.png)\n")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    from reentry_gms.paths import default_trajectory

    argv = sys.argv[1:] if argv is None else argv
    traj = load_trajectory(argv[0] if argv else default_trajectory())
    print(json.dumps(summary(compare(traj)), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
