"""`reentry-gms report`: the thesis' analyses re-done on a trajectory, as PNG figures and a
Markdown report with the validation metrics and the comparison with the thesis' conclusions.

Everything is computed here from the stability model (reentry_gms.stability.model), the GMS
solutions (gms, analysis.gms_entry), the sensitivities (gms.sensitivity) and the Sec. 7.3 study
(analysis.root_paths); nothing is tuned to the thesis' numbers. Figures are named after the thesis
figures they correspond to (fig_4_1... ) and listed in ``ReportResult.figures``.

The thesis' analyses run on the thesis model (``model="thesis"``: App. A as printed); the live
advisory and ``reentry-gms analyze`` default to ``DEFAULT_MODEL``. Every figure carries the name
of the model it shows (``ReportResult.models``), every section of report.md says which model its
numbers are of, and where the two models differ (P minimum, cockpit display, Levels) both are
shown side by side.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from reentry_gms.advisory.bar_graph import P_RANGE, P_REF, bar_graph  # noqa: E402
from reentry_gms.analysis import gms_entry as gt  # noqa: E402
from reentry_gms.analysis import model_comparison  # noqa: E402
from reentry_gms.analysis import root_paths as rps  # noqa: E402
from reentry_gms.analysis.report_figures import (  # noqa: E402
    ALPHA_PARAM_LABEL,
    COCKPIT_AHEAD,
    COCKPIT_PAST,
    COCKPIT_TIMES,
    ENTRY_MARK_STEP,
    MODEL_STAMPS,
    STAMP_NO_MODEL,
    STAMP_STUDY,
    STUDY_MARK_STEP,
    THESIS_MODEL,
    FigureList,
    model_stamp,
    plot_dense,
    save,
    time_marks,
)
from reentry_gms.analysis.report_markdown import markdown  # noqa: E402
from reentry_gms.analysis.report_results import (  # noqa: E402
    AlphaSensitivity,
    Entry,
    HandlingQualitySummary,
    LateralSensitivity,
    PMinimum,
    ReportData,
    ReportResult,
)
from reentry_gms.gms import polynomial_roots  # noqa: E402
from reentry_gms.gms import sensitivity as sens  # noqa: E402
from reentry_gms.io import safe_paths  # noqa: E402
from reentry_gms.io.trajectory_file import Trajectory, load_trajectory  # noqa: E402
from reentry_gms.stability.model import DEFAULT_MODEL, TrajectoryAnalysis  # noqa: E402


def _progress(total: int):
    """A tqdm bar on stderr over the report's stages; returns step(description)."""
    bar = tqdm(total=total, desc="report", unit="stage", file=sys.stderr, dynamic_ncols=True)

    def step(what: str) -> None:
        bar.set_postfix_str(what, refresh=False)
        bar.update(1)
        if bar.n >= bar.total:
            bar.close()

    return step


def build_report(
    traj: Trajectory | str | Path, out_dir: str | Path, *, window=None
) -> ReportResult:
    """Run every analysis on the trajectory and write figures + report.md into out_dir.

    window: optional (t_start, t_end) [s] to analyse a part of the trajectory only (tests)."""
    t_start = time.perf_counter()
    if not isinstance(traj, Trajectory):
        traj = load_trajectory(Path(traj))
    if window is not None:
        traj = traj.window(*window) if hasattr(traj, "window") else traj
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figs = FigureList()
    step = _progress(14)
    comp = model_comparison.compare(traj)
    entry = _entry(traj, comp)
    step("stability analysis (thesis, consistent, sixdof)")
    _coefficient_figures(entry, out, figs)
    step("Figs. 4-1..4-3")
    cases = _alpha_case_figures(entry, out, figs)
    step("Figs. 4-4, 4-5")
    alpha = _alpha_sensitivity_figure(entry, cases, out, figs)
    step("Figs. 4-6..4-14")
    p_minima = (PMinimum.of(entry.an), PMinimum.of(entry.default))
    _p_figure(entry, out, figs)
    _cockpit_figure(entry, out, figs)
    step("Figs. 4-15..4-19")
    _longitudinal_root_figure(entry, out, figs)
    step("Figs. 5-8, 5-9")
    lat_o = _lateral_root_figure(entry, out, figs)
    step("Figs. 6-8..6-10")
    cases.update(_short_period_figure(entry, out, figs))
    step("Figs. 5-10..5-13")
    cases.update(_lateral_motion_figure(entry, out, figs))
    step("Figs. 6-11..6-16")
    lat_peak = _lateral_sensitivity_figure(entry, lat_o, out, figs)
    step("Figs. 6-17..6-44")
    lateral = LateralSensitivity(
        lat_peak, *_root_derivative_checks(entry, lat_o), _full_lateral_check(entry, lat_o)
    )
    step("sensitivity cross-checks")
    _hq_figure(entry, out, figs)
    hq = _handling_qualities(entry.an, entry.ok)
    step("Figs. 7-1, 7-2")
    study = rps.run_study()
    _root_path_figures(study, out, figs)
    _trajectory_figure(traj, out, figs)
    step("Figs. 7-3..7-10, 2-2")
    model_comparison.figures(
        comp, lambda fig, name: save(fig, out, name, figs, model_stamp(*_compared(comp)))
    )
    data = ReportData(
        entry, comp, cases, alpha, lateral, hq, study, p_minima,
        _metrics(entry, cases, alpha, lateral, p_minima),
    )  # fmt: skip
    md = markdown(data) + model_comparison.section(comp)
    report = safe_paths.write_text(out / "report.md", md, root=out)
    step("report.md")
    return ReportResult(
        out, report, list(figs), data.metrics, time.perf_counter() - t_start, figs.axes,
        figs.models,
    )  # fmt: skip


def _compared(comp: model_comparison.Comparison) -> tuple[str, ...]:
    """The models model_comparison's figures show."""
    return ("thesis", "consistent", *(("sixdof",) if comp.sixdof is not None else ()))


def _entry(traj: Trajectory, comp: model_comparison.Comparison) -> Entry:
    """The thesis model's analysis on its valid samples, and the default model's analysis."""
    an = comp.thesis
    default = {"thesis": comp.thesis, "consistent": comp.consistent, "sixdof": comp.sixdof}[
        DEFAULT_MODEL
    ]
    c = an.coefficients
    ok = gt._valid_grid(c)
    return Entry(traj, an, default, ok, np.asarray(c.t)[ok], np.asarray(c.xi)[ok])


def _metrics(e: Entry, cases, alpha: AlphaSensitivity, lateral: LateralSensitivity, p_minima):
    """ReportResult.metrics: the report's numbers as plain values."""
    t = e.t
    ip = int(np.argmin(np.asarray(e.an.p)[e.ok]))
    tps = e.an.turning_points
    return {
        "trajectory": str(getattr(e.traj, "source", "")),
        "samples": int(e.ok.sum()),
        "t_range": (float(t[0]), float(t[-1])),
        "model": THESIS_MODEL,
        "default_model": DEFAULT_MODEL,
        "p_min": (float(np.asarray(e.an.p)[e.ok][ip]), float(t[ip]), float(e.xi[ip])),
        "p_min_by_model": {m.model: (m.p, m.t) for m in p_minima},
        "turning_points": [(x.mode, float(x.t)) for x in tps] if tps else [],
        "cases": {k: {m: v.as_dict() for m, v in cs.metrics.items()} for k, cs in cases.items()},
        "alpha_ratios": alpha.ratios,
        "alpha_fd": alpha.fd_checks,
        "alpha_peak_t": alpha.peak_t,
        "alpha_peak": alpha.peak,
        "lateral_peak": lateral.peak,
        "appendix_b_max_rel_error": lateral.appendix_b_max_rel_error,
        "root_fd_max_rel_error": lateral.root_fd_max_rel_error,
        "lateral_full_fd_rel_error": lateral.full_fd_rel_error,
    }


THESIS_STAMP = MODEL_STAMPS[THESIS_MODEL]


def _coefficient_figures(e: Entry, out: Path, figs: FigureList) -> None:
    """Figs. 4-1..4-3: the coefficients of Eq. 4.8 and its clock roots along xi."""
    so, ok, xi = e.so, e.ok, e.xi
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    ax[0].semilogy(xi, np.abs(so.omega1[ok]))
    ax[0].set_ylabel("|omega1| [-]")
    ax[0].set_xlabel("xi [vehicle lengths]")
    ax[0].set_title("Fig. 4-1: omega1 along the trajectory (per xi)")
    ax[1].semilogy(xi, np.abs(so.omega0[ok]))
    ax[1].set_ylabel("|omega0| [-]")
    ax[1].set_xlabel(f"xi [vehicle lengths, l = {e.c.reference_length:.2f} m]")
    ax[1].set_title("Fig. 4-2: omega0")
    save(fig, out, "fig_4_1_4_2_coefficients.png", figs, THESIS_STAMP)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.semilogy(xi, np.abs(so.k1[ok].real), label="|k_r|")
    ax.semilogy(xi, np.abs(so.k1[ok].imag), label="k_i")
    ax.set_xlabel("xi [vehicle lengths]")
    ax.set_ylabel("clock root [1/xi]")
    ax.legend()
    ax.set_title("Fig. 4-3: clock roots k = k_r +- i k_i of Eq. 4.8")
    save(fig, out, "fig_4_3_clock_roots.png", figs, THESIS_STAMP)


def _alpha_case_figures(e: Entry, out: Path, figs: FigureList) -> dict:
    """Figs. 4-4, 4-5: the sine- and cosine-like alpha solutions; returns the cases by name."""
    cases = {}
    for case in gt.alpha_cases(e.c):
        cases[case.name] = case
        fig, ax = plt.subplots(figsize=(8, 4))
        ax.plot(case.x, case.numerical, "k-", lw=2, label="numerical (DOP853)")
        ax.plot(case.x, case.gms, "r--", label="GMS")
        ax.plot(case.x, case.fast, "b:", label="GMS fast only")
        ax.plot(case.x, case.frozen, "g-.", label="frozen at xi0")
        ax.set_ylim(-1.6, 1.6)
        ax.set_xlabel("xi [vehicle lengths]")
        ax.set_ylabel("alpha perturbation [-] (unit initial condition)")
        ax.legend(fontsize=8)
        ax.set_title(case.title)
        name = f"fig_4_{4 if case.name.endswith('_sine') else 5}_{case.name}.png"
        save(fig, out, name, figs, THESIS_STAMP)
    return cases


def _alpha_sensitivity_figure(e: Entry, cases: dict, out: Path, figs: FigureList):
    """Figs. 4-6..4-14: d alpha / dp (Eq. 4.14) of both cases and of the slow solution per
    parameter, against finite differences of the formula and of the numerical solution."""
    so, ok, xi, t = e.so, e.ok, e.xi, e.t
    w1, w0 = so.omega1[ok], so.omega0[ok]
    alpha_sens: dict = {}
    fd_checks: dict = {}
    fig, axes = plt.subplots(3, 3, figsize=(12, 8), sharex=True)
    for col, p in enumerate(sens.ALPHA_PARAMETERS):
        d1 = np.asarray(getattr(so, f"d_omega1_d_{p}"))[ok]
        d0 = np.asarray(getattr(so, f"d_omega0_d_{p}"))[ok]
        D = 4 * w0 - w1 * w1
        dD = 4 * d0 - 2 * w1 * d1
        h = 1e-4 * float(np.min(D / np.maximum(np.abs(dD), 1e-300)))
        for name, case in (("sine", cases["alpha_sine"]), ("cosine", cases["alpha_cosine"])):
            form = sens.alpha_form(xi, w1, w0, *case.ics)
            s = sens.alpha_sensitivity(form, w1, w0, d1, d0, p)
            alpha_sens[(p, name)] = s
            scale = float(np.max(np.abs(s.d_alpha)))
            fdf = sens.alpha_sensitivity_fd_formula(xi, w1, w0, d1, d0, form, h)
            fdn = sens.alpha_sensitivity_fd_numerical(xi, w1, w0, d1, d0, form, h)
            fd_checks[(p, name)] = (
                float(np.max(np.abs(fdf - s.d_alpha)) / scale),
                float(np.max(np.abs(fdn - s.d_alpha)) / scale),
            )
            row = 1 if name == "sine" else 2
            axes[row, col].plot(xi, s.d_alpha, "r-", lw=1, label="GMS (Eq. 4.14)")
            axes[row, col].plot(xi, fdn, "k:", lw=1, label="FD of numerical")
            axes[row, col].set_title(f"{name}-like, d alpha / d {ALPHA_PARAM_LABEL[p]}", fontsize=9)
            axes[row, col].set_ylabel(f"d alpha / d {ALPHA_PARAM_LABEL[p]} [-]", fontsize=8)
        axes[0, col].plot(xi, alpha_sens[(p, "sine")].d_slow)
        axes[0, col].set_title(f"slow solution, d s / d {ALPHA_PARAM_LABEL[p]}", fontsize=9)
        axes[0, col].set_ylabel(f"d s / d {ALPHA_PARAM_LABEL[p]} [-]", fontsize=8)
    axes[1, 0].legend(fontsize=7)
    for a in axes.ravel():
        a.set_xlabel("xi [vehicle lengths]", fontsize=8)
    fig.suptitle("Figs. 4-6..4-14: sensitivity of the alpha perturbation")
    save(fig, out, "fig_4_6_to_4_14_alpha_sensitivity.png", figs, THESIS_STAMP)
    peak = {k: float(np.max(np.abs(v.d_alpha))) for k, v in alpha_sens.items()}
    peak_slow = {
        p: float(np.max(np.abs(alpha_sens[(p, "sine")].d_slow))) for p in sens.ALPHA_PARAMETERS
    }
    peak_t = {k: float(t[int(np.argmax(np.abs(v.d_alpha)))]) for k, v in alpha_sens.items()}
    ratios = {
        name: (
            peak[("cm_alpha", name)] / peak[("cm_q", name)],
            peak[("cm_alpha", name)] / peak[("cl_alpha", name)],
        )
        for name in ("sine", "cosine")
    }
    ratios["slow"] = (
        peak_slow["cm_alpha"] / peak_slow["cm_q"],
        peak_slow["cm_alpha"] / peak_slow["cl_alpha"],
    )
    return AlphaSensitivity(peak, peak_t, fd_checks, ratios)


def _p_figure(e: Entry, out: Path, figs: FigureList) -> None:
    """Figs. 4-15, 4-16: P (Eq. 4.29) against xi and t, the thesis model and, against t, the
    advisory's default model beside it (each with its minimum marked)."""
    P = np.asarray(e.an.p)[e.ok]
    fig, ax = plt.subplots(2, 1, figsize=(7, 6))
    ax[0].plot(e.xi, P, label=MODEL_STAMPS[THESIS_MODEL])
    ax[0].set_xlabel(f"xi [vehicle lengths, l = {e.c.reference_length:.2f} m]")
    ax[0].set_ylabel("P [-] (Eq. 4.29)")
    ax[0].set_title("Fig. 4-15: stability parameter vs vehicle lengths")
    ax[0].legend(fontsize=7)
    for a, style in ((e.an, "-"), (e.default, "--")):
        m = PMinimum.of(a)
        label = f"{MODEL_STAMPS.get(m.model, m.model)}: min {m.p:.3f} at {m.t:.0f} s"
        (line,) = ax[1].plot(a.t[a.valid], np.asarray(a.p)[a.valid], style, label=label)
        ax[1].plot([m.t], [m.p], "v", color=line.get_color())
    ax[1].set_xlabel("t [s]")
    ax[1].set_ylabel("P [-] (Eq. 4.29)")
    ax[1].set_title("Fig. 4-16: stability parameter vs time")
    ax[1].legend(fontsize=7)
    save(fig, out, "fig_4_15_4_16_stability_parameter.png", figs,
          model_stamp(THESIS_MODEL, DEFAULT_MODEL))  # fmt: skip


def _longitudinal_root_figure(e: Entry, out: Path, figs: FigureList) -> None:
    """Figs. 5-8, 5-9: short-period and phugoid roots in the complex plane, coloured by t."""
    t = e.t
    sp = e.an.mode_roots("short_period")[e.ok]
    ph = e.an.mode_roots("phugoid")[e.ok]
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    sc = ax[0].scatter(sp.real.ravel(), sp.imag.ravel(), c=np.repeat(t, 2), s=3, cmap="viridis")
    ax[0].set_title("Fig. 5-8: short-period roots (colour: t)")
    ax[1].scatter(ph.real.ravel(), ph.imag.ravel(), c=np.repeat(t, 2), s=3, cmap="viridis")
    ax[1].set_title("Fig. 5-9: phugoid roots (colour: t)")
    for a in ax:
        a.set_xlabel("Re k [1/s]")
        a.set_ylabel("Im k [1/s]")
        a.axvline(0, color="k", lw=0.5)
    fig.colorbar(sc, ax=list(ax), label="mission time t [s]")
    save(fig, out, "fig_5_8_5_9_longitudinal_roots.png", figs, THESIS_STAMP, tight=False)


def _lateral_root_figure(e: Entry, out: Path, figs: FigureList) -> np.ndarray:
    """Figs. 6-8..6-10: the lateral quartic's roots; returns them ordered (roll, spiral, dutch
    roll pair) on the valid samples."""
    t = e.t
    lat_o = sens.order_lateral(np.asarray(e.c.lateral.roots)[e.ok])
    fig, ax = plt.subplots(1, 3, figsize=(13, 4))
    sc = ax[0].scatter(lat_o.real.ravel(), lat_o.imag.ravel(), c=np.repeat(t, 4), s=3)
    fig.colorbar(sc, ax=ax[0], label="mission time t [s]")
    ax[0].set_title("Fig. 6-8: lateral roots (colour: t)")
    ax[0].set_xlabel("Re k [1/s]")
    ax[0].set_ylabel("Im k [1/s]")
    ax[1].plot(t, lat_o[:, 0].real)
    ax[1].set_title("Fig. 6-9: roll root vs time")
    ax[2].plot(t, lat_o[:, 1].real)
    ax[2].set_title("Fig. 6-10: spiral root vs time")
    for a in ax[1:]:
        a.set_xlabel("t [s]")
        a.set_ylabel("k [1/s]")
    save(fig, out, "fig_6_8_to_6_10_lateral_roots.png", figs, THESIS_STAMP)
    return lat_o


def _short_period_figure(e: Entry, out: Path, figs: FigureList) -> dict:
    """Figs. 5-10..5-13: the short-period motions, GMS vs numerical; returns the cases."""
    cases = {}
    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for a, case in zip(ax, gt.short_period_cases(e.c), strict=True):
        cases[case.name] = case
        a.plot(case.x, case.numerical, "k-", lw=1.5, label="numerical (same modes at t0)")
        a.plot(case.x, case.gms, "r--", lw=1, label="GMS")
        a.plot(case.x, case.fast, "b:", lw=1, label="GMS fast only")
        a.set_title(case.title, fontsize=9)
        a.axvline(case.x[0] + gt.MODAL_WINDOW, color="grey", lw=0.5)
        a.set_xlabel("t [s]")
        a.set_ylabel("short-period response [-]")
    ax[0].legend(fontsize=7)
    save(fig, out, "fig_5_10_to_5_13_short_period.png", figs, THESIS_STAMP)
    return cases


def _lateral_motion_figure(e: Entry, out: Path, figs: FigureList) -> dict:
    """Figs. 6-11..6-16: the lateral modal and full motions; returns the cases."""
    cases = {}
    fig, ax = plt.subplots(3, 2, figsize=(11, 9), sharex=True)
    for a, case in zip(ax.ravel(), gt.lateral_cases(e.c), strict=True):
        cases[case.name] = case
        plot_dense(a, case.x, case.numerical, "k-", lw=1.5, label="numerical")
        plot_dense(a, case.x, case.gms, "r--", lw=1, label="GMS (valid)")
        if case.gms_unflagged is not None:
            beyond = ~case.valid
            a.plot(case.x[beyond], case.gms_unflagged[beyond], "m--", lw=1, label="GMS, eta > cut")
        plot_dense(a, case.x, case.fast, "b:", lw=1, label="fast only")
        a.set_title(case.title, fontsize=9)
        a.set_xlabel("t [s]")
        a.set_ylabel("lateral response [-]")
        a.legend(fontsize=6)
    save(fig, out, "fig_6_11_to_6_16_lateral_motions.png", figs, THESIS_STAMP)
    return cases


def _lateral_sensitivity_figure(e: Entry, lat_o: np.ndarray, out: Path, figs: FigureList):
    """Figs. 6-17..6-44: the lateral modal sensitivities per derivative; returns per derivative
    the peak |dy/dp| of roll, spiral and dutch roll (SI)."""
    t, ok = e.t, e.ok
    partials = e.c.lateral.partials
    wlat = np.asarray(e.c.lateral.w)[ok]
    lat_sens = {}
    fig, axes = plt.subplots(4, 7, figsize=(18, 9), sharex=True)
    for j, p in enumerate(sens.LATERAL_PARAMETERS):
        dk = sens.root_derivatives(lat_o, wlat, np.asarray(partials[p])[ok])
        s = sens.modal_sensitivity(t, lat_o, dk, p)
        lat_sens[p] = s
        for i, (lab, arr) in enumerate(
            (
                ("roll", s.roll),
                ("spiral", s.spiral),
                ("DR sine", s.dutch_roll_sine),
                ("DR cosine", s.dutch_roll_cosine),
            )
        ):
            plot_dense(axes[i, j], t, arr, lw=0.8)
            axes[i, j].set_title(f"{lab} / {p}", fontsize=8)
            axes[i, j].set_xlabel("t [s]", fontsize=6, labelpad=1)
            axes[i, j].set_ylabel(f"dy/d{p} [SI]", fontsize=6, labelpad=1)
            axes[i, j].tick_params(labelsize=6)
    fig.suptitle(
        "Figs. 6-17..6-44: sensitivity of the lateral modal motions (per unit of each "
        "derivative, SI; dense oscillations drawn as their envelope)"
    )
    fig.subplots_adjust(left=0.04, right=0.99, bottom=0.05, top=0.92, wspace=0.35, hspace=0.4)
    save(fig, out, "fig_6_17_to_6_44_lateral_sensitivity.png", figs, THESIS_STAMP, tight=False)
    return {
        p: {
            "roll": float(np.max(np.abs(s.roll))),
            "spiral": float(np.max(np.abs(s.spiral))),
            "dutch_roll": float(
                max(np.max(np.abs(s.dutch_roll_sine)), np.max(np.abs(s.dutch_roll_cosine)))
            ),
        }
        for p, s in lat_sens.items()
    }


def _root_derivative_checks(e: Entry, lat_o: np.ndarray) -> tuple[float, float]:
    """(App. B's chain, FD of the roots): the largest relative error against dk/dp =
    -(dP/dp)(k)/P_s(k) on 5 samples x 7 derivatives x 4 roots."""
    ok = e.ok
    partials = e.c.lateral.partials
    wlat = np.asarray(e.c.lateral.w)[ok]
    ab_err, fd_err = [], []
    for i in np.linspace(0, e.t.size - 1, 5).astype(int):
        w3, w2, w1_, w0_ = wlat[i]
        ab = sens.appendix_b_root_derivatives(w3, w2, w1_, w0_)
        for p in sens.LATERAL_PARAMETERS:
            dwp = np.asarray(partials[p])[ok][i]
            dk = sens.root_derivatives(lat_o[i : i + 1], wlat[i : i + 1], dwp[None, :])[0]
            # chain: dk/dp = sum_n dk/dw_n dw_n/dp; App. B's columns are w0..w3, dwp is w3..w0
            chain = [ab.d_roots[int(np.argmin(np.abs(ab.roots - k)))] @ dwp[::-1] for k in lat_o[i]]
            ab_err.append(
                float(np.max(np.abs(np.array(chain) - dk) / np.maximum(np.abs(dk), 1e-300)))
            )
            hstep = 1e-6 * max(
                float(np.max(np.abs(wlat[i]) / np.maximum(np.abs(dwp), 1e-300))), 1e-12
            )
            hstep = min(hstep, 1e-6)
            kp = sens.order_lateral(polynomial_roots((wlat[i] + hstep * dwp)[None, ::-1].T.copy()))
            km = sens.order_lateral(polynomial_roots((wlat[i] - hstep * dwp)[None, ::-1].T.copy()))
            fd = (kp[0] - km[0]) / (2 * hstep)
            fd_err.append(float(np.max(np.abs(fd - dk) / np.maximum(np.abs(dk), 1e-300))))
    return max(ab_err), max(fd_err)


def _full_lateral_check(e: Entry, lat_o: np.ndarray) -> float:
    """Eq. 6.27 (N_v, y'''(0) = 1, first 600 s) against FD of the numerical solution of the
    perturbed quartic: max |error| / max |sensitivity|."""
    t, ok = e.t, e.ok
    wlat = np.asarray(e.c.lateral.w)[ok]
    win = t - t[0] <= 600.0
    Cf = sens.fast_lateral_constants(lat_o[0], [0.0, 0.0, 0.0, 1.0])
    dwp = np.asarray(e.c.lateral.partials["N_v"])[ok][win]
    sw = sens.modal_sensitivity(
        t[win], lat_o[win], sens.root_derivatives(lat_o[win], wlat[win], dwp), "N_v"
    )
    ana = sens.full_lateral_sensitivity(sw, Cf)
    hN = 1e-6 * float(np.max(np.abs(np.asarray(e.c.lateral.derivatives.N_v)[ok])))
    fdn = sens.lateral_fd_numerical(t[win], wlat[win], dwp, Cf, hN)
    return float(np.max(np.abs(fdn - ana)) / np.max(np.abs(ana)))


def _hq_figure(e: Entry, out: Path, figs: FigureList) -> None:
    """Figs. 7-1, 7-2: omega_n against zeta of the short period and the dutch roll along the
    entry with the MIL-F-8785C Level boundaries, the thesis model and the advisory's default
    model, both paths marked every ENTRY_MARK_STEP s of mission time."""
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    models = ((e.an, ".-", "tab:blue"), (e.default, "-", "tab:orange"))
    for a, mode, title in (
        (ax[0], "short_period", "Fig. 7-1: short period"),
        (ax[1], "dutch_roll", "Fig. 7-2: dutch roll"),
    ):
        for an, style, color in models:
            z = an.mode_array(mode, "zeta")[an.valid]
            wn = an.mode_array(mode, "omega_n")[an.valid]
            label = MODEL_STAMPS.get(an.model.model_name, an.model.model_name)
            a.plot(z, wn, style, ms=2, lw=0.8, color=color, label=label)
            time_marks(a, an.t[an.valid], z, wn, ENTRY_MARK_STEP, color=color)
        a.set_xlabel("zeta [-]")
        a.set_ylabel("omega_n [rad/s]")
        a.set_title(f"{title} (marks: mission time)")
    for zb, lab in ((0.30, "L1"), (0.20, "L2"), (0.15, "L3")):
        ax[0].axvline(zb, color="r", lw=0.8, ls="--")
        ax[0].text(zb, ax[0].get_ylim()[1] * 0.95, lab, color="r", fontsize=8)
    ax[0].legend(fontsize=7, loc="lower right")
    zz = np.linspace(1e-3, 1.0, 200)
    for zmin, zw, col, lab in ((0.08, 0.15, "g", "Level 1"), (0.02, 0.05, "orange", "Level 2")):
        ax[1].axvline(zmin, color=col, ls="--", lw=0.8)
        ax[1].plot(zz, zw / zz, color=col, lw=0.8, label=f"{lab}: zeta >= {zmin}, zeta wn >= {zw}")
    ax[1].axhline(0.4, color="k", lw=0.5)
    wn_max = max(
        float(np.nanmax(an.mode_array("dutch_roll", "omega_n")[an.valid])) for an, *_ in models
    )
    ax[1].set_ylim(0, max(2.0, wn_max * 1.1))
    left = -0.05  # the Level boundaries stay readable; a path beyond is named, not squeezed in
    ax[1].set_xlim(left, 0.2)
    for k, (an, _, color) in enumerate(models):
        z = an.mode_array("dutch_roll", "zeta")[an.valid]
        if np.nanmin(z) < left:
            share = float(np.mean(z < left))
            ax[1].text(0.02, 0.60 - 0.06 * k, f"{an.model.model_name}: zeta down to "
                       f"{np.nanmin(z):.2f}, {share:.0%} of samples left of the axis",
                       transform=ax[1].transAxes, fontsize=7, color=color)  # fmt: skip
    ax[1].legend(fontsize=7)
    save(fig, out, "fig_7_1_7_2_hq.png", figs, model_stamp(THESIS_MODEL, DEFAULT_MODEL))


def _handling_qualities(an: TrajectoryAnalysis, ok: np.ndarray) -> HandlingQualitySummary:
    """Sec. 7.2's numbers of one analysis on the samples ``ok``."""
    return HandlingQualitySummary(
        {
            m: np.asarray(an.mode_array(m, "level"))[ok]
            for m in ("short_period", "dutch_roll", "roll", "spiral")
        },
        an.mode_array("roll", "time_constant")[ok],
        an.mode_array("spiral", "time_to_double")[ok],
    )


def _root_path_figures(study: list, out: Path, figs: FigureList) -> None:
    """Figs. 7-3, 7-7, 7-9: the root paths of Cases 6, 10-12 (marked every STUDY_MARK_STEP s);
    Figs. 7-4..7-10: the GMS and numerical responses of every case."""
    fig, ax = plt.subplots(figsize=(6, 5))
    for r in study:
        if r.spec.number in (6, 10, 11, 12):
            (line,) = ax.plot(r.k.real, r.k.imag, label=f"Case {r.spec.number}")
            time_marks(ax, r.t, r.k.real, r.k.imag, STUDY_MARK_STEP, color=line.get_color())
    ax.plot([rps.K0.real], [rps.K0.imag], "ko")
    ax.plot([rps.K1.real], [rps.K1.imag], "k^")
    ax.set_xlabel("k_r [1/s]")
    ax.set_ylabel("k_i [1/s]")
    ax.legend()
    ax.set_title("Figs. 7-3, 7-7, 7-9: root paths (Level 2 -> Level 1; marks: t)")
    save(fig, out, "fig_7_3_7_7_7_9_root_paths.png", figs, STAMP_STUDY)
    groups = (
        ("7-4", (5, 6, 7)),
        ("7-5", (1, 8, 9)),
        ("7-6", (2, 3, 4)),
        ("7-8", (5, 10)),
        ("7-10", (6, 11, 12)),
    )
    fig, axes = plt.subplots(len(groups), 1, figsize=(9, 12), sharex=True)
    by = {r.spec.number: r for r in study}
    for a, (fname, nums) in zip(axes, groups, strict=True):
        for n in nums:
            a.plot(by[n].t, by[n].gms, lw=1, label=f"Case {n} GMS")
            a.plot(by[n].t, by[n].numerical, "k:", lw=0.7)
        a.set_title(f"Fig. {fname}: GMS solutions (dotted: numerical)", fontsize=9)
        a.legend(fontsize=7, loc="upper right")
        a.set_xlabel("t [s]")
        a.set_ylabel("y [-]")
    save(fig, out, "fig_7_4_to_7_10_root_path_responses.png", figs, STAMP_STUDY)


def _trajectory_figure(traj: Trajectory, out: Path, figs: list[Path]) -> None:
    """Fig. 2-2: the entry flown (altitude, speed, flight-path angle, alpha, bank) against
    mission time and against xi."""
    d = traj.data
    rows = (
        ("altitude", 1e-3, "altitude [km]"),
        ("speed", 1e-3, "speed [km/s]"),
        ("flight_path_angle", 180 / math.pi, "flight-path angle [deg]"),
        ("alpha", 180 / math.pi, "alpha [deg]"),
        ("bank", 180 / math.pi, "bank [deg]"),
    )
    fig, ax = plt.subplots(len(rows), 2, figsize=(11, 11))
    for i, (key, f, label) in enumerate(rows):
        for j, (xkey, xlabel) in enumerate((("t", "t [s]"), ("xi", "xi [vehicle lengths]"))):
            ax[i, j].plot(d[xkey], f * np.asarray(d[key]), lw=1)
            ax[i, j].set_xlabel(xlabel)
            ax[i, j].set_ylabel(label)
            ax[i, j].grid(alpha=0.3)
            ax[i, j].ticklabel_format(axis="y", useOffset=False)
    ax[0, 0].set_title("Fig. 2-2: the entry against mission time")
    ax[0, 1].set_title("... and against vehicle lengths flown (Eq. 4.7)")
    save(fig, out, "fig_2_2_trajectory.png", figs, STAMP_NO_MODEL)


def _cockpit_figure(e: Entry, out: Path, figs: list[Path]) -> None:
    """Figs. 4-17..4-19: the cockpit display (thesis Sec. 4.5) at COCKPIT_TIMES: P over the last
    30 s and the next 60 s at 1 s spacing (P interpolated on the analysed grid), drawn as the
    live cockpit draws it (advisory.bar_graph: bars of P - p_ref from the base p_ref = P_REF,
    the fixed scale P_RANGE, the band 0 < P < p_ref, the boundary P = 0, the window minimum).
    Top row the thesis model, bottom row the advisory's default model (what the live cockpit
    shows)."""
    rows = (e.an, e.default)
    fig, axes = plt.subplots(len(rows), len(COCKPIT_TIMES), figsize=(15, 7.5), squeeze=False)
    for row, an in zip(axes, rows, strict=True):
        t, P = an.t[an.valid], np.asarray(an.p)[an.valid]
        for k, (a, now) in enumerate(zip(row, COCKPIT_TIMES, strict=True)):
            _cockpit_panel(a, t, P, now)
            label = MODEL_STAMPS.get(an.model.model_name, an.model.model_name)
            a.set_title(f"Fig. 4-{17 + k}, {label}:\n{a.get_title()}", fontsize=8)
    fig.suptitle(
        "Cockpit display: past 30 s (blue), now (red), window minimum (orange), next 60 s (grey);"
        " bars from the base p_ref, as in the live cockpit"
    )
    save(fig, out, "fig_4_17_to_4_19_cockpit_display.png", figs,
          model_stamp(THESIS_MODEL, DEFAULT_MODEL))  # fmt: skip


def _cockpit_panel(a, t: np.ndarray, P: np.ndarray, now: float) -> None:
    """One cockpit display at mission time ``now`` [s] of P(t) on the axes ``a``."""
    lo, hi = P_RANGE
    colors = {"past": "tab:blue", "now": "red", "min": "orange", "ahead": "0.6"}
    rel = np.arange(-COCKPIT_PAST, COCKPIT_AHEAD + 1.0)
    tt = now + rel
    inside = (tt >= t[0]) & (tt <= t[-1])
    g = bar_graph(rel, np.where(inside, np.interp(tt, t, P), np.nan), inside, P_REF)
    for group, color in colors.items():
        m = g.members(group) & g.valid
        a.bar(g.rel[m], g.height[m], bottom=g.p_ref, width=0.9, color=color)
    if g.i_min >= 0:
        p_min = g.p_ref + g.height[g.i_min]
        a.annotate(
            f"min {p_min:+.3f}", (g.rel[g.i_min], p_min), xytext=(0, 12),
            textcoords="offset points", ha="center", fontsize=8, color="darkorange",
        )  # fmt: skip
        state = f"P now = {np.interp(now, t, P):+.3f}" if t[0] <= now <= t[-1] else ""
    else:
        state = "outside the analysed window"
    a.axhspan(0.0, g.p_ref, color="red", alpha=0.1, lw=0)  # as /cockpit/boundary
    a.axhline(0.0, color="k", lw=1)
    a.axhline(g.p_ref, color="0.4", lw=0.8, ls=":")
    a.text(-29, 0.03, "P = 0: stability boundary", fontsize=7)
    a.text(-29, g.p_ref - 0.07, f"bar base p_ref = {g.p_ref:.2f}", fontsize=7, color="0.3")
    a.set_ylim(lo, hi)
    a.set_xlim(-COCKPIT_PAST - 1, COCKPIT_AHEAD + 1)
    a.set_xlabel("time from now [s]")
    a.set_ylabel("P [-] (Eq. 4.29)")
    a.set_title(f"ELAPSED TIME: {now:.0f} sec   {state}")
