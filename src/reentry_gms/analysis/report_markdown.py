"""report.md of `reentry-gms report`: one function per section, each naming the model its numbers
are of, from a ``ReportData``; the thesis' statements and the stated bounds they are compared
with."""

from __future__ import annotations

import math

import numpy as np

from reentry_gms.advisory.bar_graph import P_RANGE, P_REF
from reentry_gms.analysis import gms_entry as gt
from reentry_gms.analysis import model_comparison
from reentry_gms.analysis.report_figures import (
    ALPHA_PARAM_LABEL,
    COCKPIT_TIMES,
    ENTRY_MARK_STEP,
    STUDY_MARK_STEP,
    THESIS_MODEL,
)
from reentry_gms.analysis.report_results import ReportData
from reentry_gms.gms import sensitivity as sens
from reentry_gms.stability.model import DEFAULT_MODEL

# thesis statements compared in the report
THESIS_RATIO_CMA_CMQ = 2000.0
THESIS_RATIO_CMA_CLA = 500.0
THESIS_P_MIN_T = 225.0  # [s]
THESIS_SENS_PEAK_XI = (50_000.0, 60_000.0)  # Orbiter lengths, ~ 200-225 s (design note)
# stated bounds (docs/gms.md): GMS vs numerical, max |error| / max |reference|
# second order: the alpha clock roots lie near the real axis early in the entry (eta up to 0.32;
# Airy calibration: local error ~0.4 eta), which costs the cosine-like case phase (docs/gms.md).
BOUND_SECOND_ORDER = 0.25
BOUND_FULL_QUARTIC = 0.10
BOUND_MODAL_WINDOW = 0.20


def _level_label(level: int) -> str:
    """A Level as the report states it (0: not assessed, 4: worse than Level 3)."""
    return {0: "not assessed", 4: "worse than Level 3"}.get(level, f"Level {level}")


def _fmt(v, nd=3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a" if v is None or math.isnan(v) else ("inf" if v > 0 else "-inf")
    return f"{v:.{nd}g}"


def _case_rows(cases, names, bound) -> list[str]:
    rows = [
        "| solution | valid share | max eta | max err | RMS err | max amp err | max crossing "
        "err [period] | "
        "fast-only max err | bound | within |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for n in names:
        cs = cases[n]
        g, f = cs.metrics["gms"], cs.metrics["fast"]
        rows.append(
            f"| {cs.title} | {cs.valid.mean():.2f} | {cs.slowness_max:.3f} | {_fmt(g.max_error)} | "
            f"{_fmt(g.rms_error)} | {_fmt(g.max_amplitude_error)} | {_fmt(g.max_crossing_error)} | "
            f"{_fmt(f.max_error)} | {bound} | {'yes' if g.max_error <= bound else 'NO'} |"
        )
    return rows


def markdown(d: ReportData) -> str:
    """report.md: the sections in the thesis' order, each naming the model of its numbers."""
    sections = (
        _md_header,
        _md_models,
        _md_alpha,
        _md_alpha_sensitivity,
        _md_modal,
        _md_lateral_sensitivity,
        _md_handling_qualities,
        _md_root_paths,
    )
    return "\n".join(line for section in sections for line in section(d)) + "\n"


def _md_header(d: ReportData) -> list[str]:
    e, M = d.entry, d.metrics
    return [
        "# GMS analysis of the GHAME entry (thesis re-analysis)\n",
        f"Trajectory: `{M['trajectory']}`, {M['samples']} valid samples, t = "
        f"{M['t_range'][0]:.0f}..{M['t_range'][1]:.0f} s. xi uses the vehicle's l = "
        f"{e.c.reference_length:.3f} m (GHAME), not the Orbiter length the thesis' xi axis "
        "implies (design note): compare times, not xi.\n",
        "![](fig_2_2_trajectory.png)\n",
        "Numbers below are computed, nothing is tuned to the thesis. Bounds are stated in "
        "docs/gms.md.\n",
        f"**Model.** Sections 1-5 re-do the thesis' analyses with the **{THESIS_MODEL}** "
        "stability model (App. A as printed); the live advisory and `reentry-gms "
        f"analyze` default to the **{DEFAULT_MODEL}** model, so their P and Levels differ from "
        "these. Every figure names its model at its bottom right; where the two differ the "
        "report shows both (the table below, Figs. 4-16..4-19, 7-1, 7-2, the last section).\n",
    ]


def _md_models(d: ReportData) -> list[str]:
    """The thesis (its text), the thesis model and the advisory's default model side by side."""
    th, df = d.p_minima
    fth = model_comparison.figures_of_merit(d.entry.an)
    fdf = model_comparison.figures_of_merit(d.entry.default)

    def levels(f, mode):
        return ", ".join(f"{100 * x:.0f} % {k}" for k, x in f["level_share"][mode].items())

    rows = [
        ("P minimum (Eq. 4.29)", f"at ~{THESIS_P_MIN_T:.0f} s", f"{th.p:.3f} at {th.t:.0f} s",
         f"{df.p:.3f} at {df.t:.0f} s"),
        ("P at entry", "", f"{fth['p_entry']:.3f}", f"{fdf['p_entry']:.3f}"),
        ("roll time constant [s]", "~750 (worse than Level 3)",
         "{:.3g}..{:.3g}".format(*fth["roll_time_constant_s"]),
         "{:.3g}..{:.3g}".format(*fdf["roll_time_constant_s"])),
        ("spiral time to double [s]", "~300 (Level 1)",
         "{:.3g}..{:.3g}".format(*fth["spiral_time_to_double_s"]),
         "{:.3g}..{:.3g}".format(*fdf["spiral_time_to_double_s"])),
        *((f"{m.replace('_', ' ')} Levels", "", levels(fth, m), levels(fdf, m))
          for m in ("short_period", "dutch_roll", "overall")),
    ]  # fmt: skip
    head = f"| | thesis (text) | model: {THESIS_MODEL} | model: {DEFAULT_MODEL} (advisory) |"
    lines = [
        "## Thesis, thesis model and the advisory's default model\n",
        head,
        "|---|---|---|---|",
    ]
    lines += [f"| {r[0]} | {r[1]} | {r[2]} | {r[3]} |" for r in rows]
    lines.append(
        f"\nThe cockpit and `reentry-gms analyze` show the {DEFAULT_MODEL} column; the "
        f"sections below the {THESIS_MODEL} column. Why the models differ: docs/stability.md "
        "'Model variants'.\n"
    )
    return lines


def _md_alpha(d: ReportData) -> list[str]:
    cases = d.cases
    L = [f"## 1. Second-order alpha perturbation (Sec. 4.3; model: {THESIS_MODEL})\n"]
    L += _case_rows(cases, ("alpha_sine", "alpha_cosine"), BOUND_SECOND_ORDER)
    L.append("")
    for n in ("alpha_sine", "alpha_cosine"):
        fz = cases[n].metrics["frozen"]
        L.append(
            f"- {cases[n].title}: the frozen solution diverges after "
            f"{_fmt(fz.divergence_cycles)} cycles (first half-cycle with amplitude error > 25 % "
            f"or crossing error > 1/8 period); its max error {_fmt(fz.max_error)}. Thesis: "
            "'quite invalid after approximately half a cycle'."
        )
    amp = cases["alpha_cosine"].metrics["fast"].max_amplitude_error
    L.append(
        "- The fast-only solution keeps the zero crossings but overshoots the amplitude (max "
        f"amplitude error {_fmt(amp)} cosine-like), as the thesis says.\n"
    )
    L.append("![](fig_4_1_4_2_coefficients.png)\n![](fig_4_3_clock_roots.png)\n")
    L.append("![](fig_4_4_alpha_sine.png)\n![](fig_4_5_alpha_cosine.png)\n")
    return L


def _md_alpha_sensitivity(d: ReportData) -> list[str]:
    a = d.alpha
    th, df = d.p_minima
    L = [f"## 2. Alpha sensitivities (Sec. 4.4, Eqs. 4.14-4.28; model: {THESIS_MODEL})\n"]
    L.append(
        "| parameter | case | max abs d alpha/dp | at t [s] | vs FD of formula | vs FD of "
        "numerical |"
    )
    L.append("|---|---|---|---|---|---|")
    for (p, name), (e1, e2) in a.fd_checks.items():
        L.append(
            f"| {ALPHA_PARAM_LABEL[p]} | {name} | {_fmt(a.peak[(p, name)])} | "
            f"{a.peak_t[(p, name)]:.0f} | {_fmt(e1)} | {_fmt(e2)} |"
        )
    r = a.ratios
    L.append("")
    L.append("| ratio of peak sensitivities | sine-like | cosine-like | slow solution | thesis |")
    L.append("|---|---|---|---|---|")
    for label, i, thesis in (
        ("Cm_alpha / Cm_q", 0, THESIS_RATIO_CMA_CMQ),
        ("Cm_alpha / CL_alpha", 1, THESIS_RATIO_CMA_CLA),
    ):
        L.append(
            f"| {label} | {_fmt(r['sine'][i])} | {_fmt(r['cosine'][i])} | "
            f"{_fmt(r['slow'][i])} | ~{thesis:.0f} |"
        )
    L.append(
        "\nParameters in the Vinh-Laitone normalisation of longitudinal.py (CL_a per rad; Cm "
        "on l; Cm_q per rad of q l/V). The ratios depend on that normalisation. Tolerances: "
        "formula FD <= 1e-4 (algebra of Eqs. 4.14-4.22); numerical FD: stated bound 0.5 of the "
        "peak (the sensitivity of a first-order GMS solution carries its O(eta) error, eta up "
        "to ~0.3 early on this trajectory).\n"
    )
    L.append(
        f"Sensitivity peaks at t = {min(a.peak_t.values()):.0f}..{max(a.peak_t.values()):.0f} s; "
        "the thesis puts the peak at 50,000-60,000 (Orbiter) lengths, about 200-225 s, "
        f"coinciding with the P minimum. Here P is minimal at t = {th.t:.0f} s (P = {th.p:.3f}, "
        f"model: {th.model}; thesis ~{THESIS_P_MIN_T:.0f} s); with the advisory's default model "
        f"at t = {df.t:.0f} s (P = {df.p:.3f}, model: {df.model}).\n"
    )
    L.append(
        "![](fig_4_6_to_4_14_alpha_sensitivity.png)\n![](fig_4_15_4_16_stability_parameter.png)\n"
    )
    L.append(
        "Cockpit display (Sec. 4.5, Figs. 4-17..4-19, at the thesis' elapsed times "
        f"{', '.join(f'{x:.0f}' for x in COCKPIT_TIMES)} s), drawn as the live cockpit draws "
        f"them: bars of P - {P_REF:.2f} from the base P = {P_REF:.2f} (a display reference, not "
        f"a criterion; docs/recording.md), on the fixed P scale "
        f"{P_RANGE[0]:+.2f}..{P_RANGE[1]:+.2f}; top row model {THESIS_MODEL}, bottom row model "
        f"{DEFAULT_MODEL} (what the live cockpit shows):\n"
    )
    L.append("![](fig_4_17_to_4_19_cockpit_display.png)\n")
    return L


def _md_modal(d: ReportData) -> list[str]:
    cases = d.cases
    L = [
        "## 3. Short period (Sec. 5.4) and lateral-directional motion (Sec. 6.4; model: "
        f"{THESIS_MODEL})\n",
        f"Modal motions are compared within the first {gt.MODAL_WINDOW:.0f} s (see MODAL_WINDOW "
        "in analysis/gms_entry.py: the numerical reference started from the mode's own initial "
        "state also carries O(eta) of the other modes, which grow relative to a decaying mode); "
        "full solutions over their whole valid range.\n",
    ]
    modal = ("short_period_sine", "short_period_cosine", "roll", "spiral", "dutch_roll_sine",
             "dutch_roll_cosine")  # fmt: skip
    L += _case_rows(cases, modal, BOUND_MODAL_WINDOW)
    L += _case_rows(cases, ("lateral_full_1", "lateral_full_2"), BOUND_FULL_QUARTIC)[2:]
    L.append("")
    for n in ("lateral_full_1", "lateral_full_2", "roll", "short_period_cosine",
              "dutch_roll_cosine"):  # fmt: skip
        cs = cases[n]
        gu = cs.metrics.get("gms_unflagged")
        gf = cs.metrics.get("gms_full_range")
        L.append(
            f"- {cs.title}: whole range {_fmt(gf.max_error) if gf else 'n/a'}; without the eta "
            f"cut (eta <= {cs.slowness_max:.2f} kept, beyond shown magenta) "
            f"{_fmt(gu.max_error) if gu else 'n/a'}. "
            + (f"Notes: {'; '.join(cs.notes)}" if cs.notes else "")
        )
    L.append(
        f"\nTurning points found by the stability model ({THESIS_MODEL}): "
        f"{d.metrics['turning_points'] or 'none'}.\n"
    )
    L.append("![](fig_5_8_5_9_longitudinal_roots.png)\n![](fig_5_10_to_5_13_short_period.png)\n")
    L.append("![](fig_6_8_to_6_10_lateral_roots.png)\n![](fig_6_11_to_6_16_lateral_motions.png)\n")
    return L


def _md_lateral_sensitivity(d: ReportData) -> list[str]:
    lat = d.lateral
    L = [f"## 4. Lateral sensitivities (Sec. 6.5, Eqs. 6.23-6.27, App. B; model: {THESIS_MODEL})\n"]
    L.append("| derivative | roll | spiral | dutch roll |")
    L.append("|---|---|---|---|")
    for p, v in lat.peak.items():
        L.append(f"| {p} | {_fmt(v['roll'])} | {_fmt(v['spiral'])} | {_fmt(v['dutch_roll'])} |")
    order = sorted(lat.peak, key=lambda p: -lat.peak[p]["spiral"])
    L.append(
        "\nPeak |dy/dp| per unit of each dimensional derivative (SI). Ranking by the spiral: "
        f"{', '.join(order)}. Thesis: N_v most, then L_v; L_p, Y_v, N_p least; spiral most "
        "sensitive, dutch roll least. Note the derivatives have different units (N_v, L_v per "
        "m/s of side velocity), so a ranking per unit is unit-dependent, as in the thesis.\n"
    )
    L.append(
        "Root derivatives dk/dp = -(dP/dp)(k)/P_s(k) vs FD of the roots: max rel. error "
        f"{_fmt(lat.root_fd_max_rel_error)} (5 samples x 7 derivatives x 4 roots; bound 1e-2, "
        "FD step limited). App. B's chain (implemented independently, typos corrected: "
        f"{len(sens.APPENDIX_B_TYPOS)} listed in sensitivity.APPENDIX_B_TYPOS) on the same "
        f"samples: max rel. error {_fmt(lat.appendix_b_max_rel_error)}; on a well-conditioned "
        "quartic it agrees to 1e-8 (tests), on the GHAME quartic (roots over 3 decades) "
        "Ferrari's closed form loses digits to cancellation, which is why the implicit form "
        "is used.\n"
    )
    L.append(
        "Full sensitivity Eq. 6.27 (N_v, y'''(0) = 1, first 600 s) vs FD of the numerical "
        f"solution of the perturbed quartic: max rel. error {_fmt(lat.full_fd_rel_error)} "
        "(bound 0.3: Eqs. 6.23-6.26 differentiate the fast forms only, as the thesis does).\n"
    )
    L.append("![](fig_6_17_to_6_44_lateral_sensitivity.png)\n")
    return L


def _md_handling_qualities(d: ReportData) -> list[str]:
    hq = d.hq
    L = [f"## 5. Handling qualities (Sec. 7.2; model: {THESIS_MODEL})\n"]
    for m, lev in hq.levels.items():
        vals, counts = np.unique(lev, return_counts=True)
        share = ", ".join(
            f"{_level_label(int(v))}: {cnt / lev.size:.0%}"
            for v, cnt in zip(vals, counts, strict=True)
        )
        L.append(f"- {m}: {share}")
    L.append(
        "- not assessed = below 10 psf (reaction-control regime: the Levels do not apply, "
        "docs/stability.md 'Handling-quality applicability'); the stability verdict is from the "
        "roots, not from P (docs/stability.md 'The stability verdict comes from the roots')."
    )
    tc, t2 = hq.roll_time_constant, hq.spiral_time_to_double
    L.append(
        f"- roll time constant {np.nanmin(tc):.0f}..{np.nanmax(tc):.0f} s (thesis ~750 s, worse "
        f"than Level 3); spiral time to double {np.nanmin(t2):.0f}..{np.nanmax(t2):.0f} s "
        "(thesis ~300 s, Level 1).\n"
    )
    L.append(
        f"Figs. 7-1, 7-2 draw the paths of both models ({THESIS_MODEL} and {DEFAULT_MODEL}), "
        f"marked every {ENTRY_MARK_STEP:.0f} s of mission time:\n"
    )
    L.append("![](fig_7_1_7_2_hq.png)\n")
    return L


def _md_root_paths(d: ReportData) -> list[str]:
    L = [
        "## 6. Generic second-order root paths (Sec. 7.3; no vehicle model)\n",
        "Response y(0) = 1, y'(0) = 0 over 0..100 s; Case 10: constant acceleration from Case "
        "5's speed, Cases 11/12: quarter ellipses inside the end-point rectangle (our choices, "
        "figures lost). Assessment from the numerical response (GMS figures agree except Case "
        f"9). The root paths are marked every {STUDY_MARK_STEP:.0f} s.\n",
        "| case | path | GMS max err | max eta | equiv. zeta | equiv. omega_n | equiv. Level "
        "| 5% settling [s] | roots Level 1 from [s] | between Cases 1, 2 |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in d.study:
        L.append(
            f"| {r.spec.number} | {r.spec.description} | {_fmt(r.gms_error)} | "
            f"{r.max_slowness:.3f} | {r.equivalent_zeta:.3f} | {r.equivalent_omega_n:.3f} | "
            f"{r.equivalent_level} | {r.settling_time:.1f} | {_fmt(r.time_at_level1)} | "
            f"{'yes' if r.between_cases_1_and_2 else 'no'} |"
        )
    L.append(
        "\nThesis: responses always fall between the constant Cases 1 and 2; faster roots "
        "approach Case 1, slower Case 2; Case 10 higher frequency and damping than Case 5; "
        "Case 11 higher frequency, less damping than Case 6; Case 12 the opposite. 'between' = "
        "settling time, equivalent zeta and omega_n all within the Case 1-2 range.\n"
    )
    L.append("![](fig_7_3_7_7_7_9_root_paths.png)\n![](fig_7_4_to_7_10_root_path_responses.png)\n")
    return L
