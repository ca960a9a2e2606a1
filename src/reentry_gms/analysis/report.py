"""`reentry-gms report`: the thesis' analyses re-done on a trajectory, as PNG figures and a
Markdown report with the validation metrics and the comparison with the thesis' conclusions.

Everything is computed here from the stability model (reentry_gms.stability.model), the GMS
solutions (gms, analysis.gms_entry), the sensitivities (gms.sensitivity) and the Sec. 7.3 study
(analysis.root_paths);
nothing is tuned to the thesis' numbers. Figures are named after the thesis figures they
correspond to (fig_4_1... ) and listed in ``ReportResult.figures``.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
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
from reentry_gms.gms import polynomial_roots  # noqa: E402
from reentry_gms.gms import sensitivity as sens  # noqa: E402
from reentry_gms.io import safe_paths  # noqa: E402
from reentry_gms.io.trajectory_file import Trajectory, load_trajectory  # noqa: E402
from reentry_gms.stability.model import StabilityModel  # noqa: E402

# thesis statements compared in the report
THESIS_RATIO_CMA_CMQ = 2000.0
THESIS_RATIO_CMA_CLA = 500.0
THESIS_P_MIN_T = 225.0  # [s]
THESIS_SENS_PEAK_XI = (50_000.0, 60_000.0)  # Orbiter lengths, ~ 200-225 s (design note)
ALPHA_PARAM_LABEL = {"cl_alpha": "C_L_alpha", "cm_alpha": "C_m_alpha", "cm_q": "C_m_q"}
ALPHA_PARAM_FIELD = {"cl_alpha": "cl_alpha", "cm_alpha": "cm_alpha_l", "cm_q": "cm_q_l"}

# stated bounds (docs/gms.md): GMS vs numerical, max |error| / max |reference|
# second order: the alpha clock roots lie near the real axis early in the entry (eta up to 0.32;
# Airy calibration: local error ~0.4 eta), which costs the cosine-like case phase (docs/gms.md).
BOUND_SECOND_ORDER = 0.25
BOUND_FULL_QUARTIC = 0.10
BOUND_MODAL_WINDOW = 0.20


COCKPIT_TIMES = (30.0, 200.0, 400.0)  # [s] thesis Figs. 4-17..4-19
COCKPIT_PAST, COCKPIT_AHEAD = 30.0, 60.0  # [s] the display's window (thesis Sec. 4.5)
DENSE_CROSSINGS = 40  # more zero crossings than this in a panel (20 cycles): plot its envelope


@dataclass(frozen=True)
class AxesLabels:
    """What one Matplotlib axes of a report figure says (checked by the tests)."""

    title: str
    xlabel: str
    ylabel: str


class FigureList(list):
    """The figure paths written, with the labels of every axes of each (colour bars apart)."""

    def __init__(self) -> None:
        super().__init__()
        self.axes: dict[str, list[AxesLabels]] = {}


@dataclass
class ReportResult:
    out_dir: Path
    report: Path
    figures: list[Path] = field(default_factory=list)
    metrics: dict = field(default_factory=dict)
    seconds: float = 0.0
    axes: dict[str, list[AxesLabels]] = field(default_factory=dict)


def _save(fig, out: Path, name: str, figs: list[Path], tight: bool = True) -> None:
    p = out / name
    if isinstance(figs, FigureList):
        figs.axes[name] = [
            AxesLabels(a.get_title() or fig.get_suptitle(), _shared_xlabel(a), a.get_ylabel())
            for a in fig.axes
            if a.get_label() != "<colorbar>"
        ]
    if tight:
        fig.tight_layout()
    with safe_paths.open_output(p, "wb", root=out) as f:
        fig.savefig(f, dpi=80, format=p.suffix.lstrip("."))
    plt.close(fig)
    figs.append(p)


def _shared_xlabel(ax) -> str:
    """The x label of an axes, or of the axes it shares its x axis with (sharex=True panels
    carry the label once, under the bottom one)."""
    return ax.get_xlabel() or next(
        (a.get_xlabel() for a in ax.get_shared_x_axes().get_siblings(ax) if a.get_xlabel()), ""
    )


def _plot_dense(ax, x, y, *args, **kw) -> None:
    """Plot y(x); a fast oscillation over a long span (more than DENSE_CROSSINGS zero
    crossings, a solid fill at figure resolution) is drawn as its envelope instead: the max and
    min of y in 300 bins of x, the label marked "(envelope)"."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    crossings = int(np.count_nonzero(np.diff(np.signbit(y[np.isfinite(y)]))))
    if crossings <= DENSE_CROSSINGS or x.size < 600:
        ax.plot(x, y, *args, **kw)
        return
    edges = np.linspace(x[0], x[-1], 301)
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, 299)
    hi = np.full(300, np.nan)
    lo = np.full(300, np.nan)
    np.fmax.at(hi, idx, y)
    np.fmin.at(lo, idx, y)
    xc = 0.5 * (edges[1:] + edges[:-1])
    label = kw.pop("label", None)
    ax.plot(xc, hi, *args, label=f"{label} (envelope)" if label else None, **kw)
    ax.plot(xc, lo, *args, **kw)


def _progress(total: int):
    """A tqdm bar on stderr over the report's stages; returns step(description)."""
    bar = tqdm(total=total, desc="report", unit="stage", file=sys.stderr, dynamic_ncols=True)

    def step(what: str) -> None:
        bar.set_postfix_str(what, refresh=False)
        bar.update(1)
        if bar.n >= bar.total:
            bar.close()

    return step


def _level_label(level: int) -> str:
    """A Level as the report states it (0: not assessed, 4: worse than Level 3)."""
    return {0: "not assessed", 4: "worse than Level 3"}.get(level, f"Level {level}")


def _fmt(v, nd=3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a" if v is None or math.isnan(v) else ("inf" if v > 0 else "-inf")
    return f"{v:.{nd}g}"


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
    model = StabilityModel.default()
    an = model.analyze(traj)
    step("stability analysis")
    c = an.coefficients
    so = c.second_order
    ok = gt._valid_grid(c)
    t, xi = np.asarray(c.t)[ok], np.asarray(c.xi)[ok]
    M: dict = {"trajectory": str(getattr(traj, "source", "")), "samples": int(ok.sum())}
    M["t_range"] = (float(t[0]), float(t[-1]))

    # --- Figs. 4-1..4-3: coefficients and clock roots ----------------------------------------
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    ax[0].semilogy(xi, np.abs(so.omega1[ok]))
    ax[0].set_ylabel("|omega1| [-]")
    ax[0].set_xlabel("xi [vehicle lengths]")
    ax[0].set_title("Fig. 4-1: omega1 along the trajectory (per xi)")
    ax[1].semilogy(xi, np.abs(so.omega0[ok]))
    ax[1].set_ylabel("|omega0| [-]")
    ax[1].set_xlabel(f"xi [vehicle lengths, l = {c.reference_length:.2f} m]")
    ax[1].set_title("Fig. 4-2: omega0")
    _save(fig, out, "fig_4_1_4_2_coefficients.png", figs)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.semilogy(xi, np.abs(so.k1[ok].real), label="|k_r|")
    ax.semilogy(xi, np.abs(so.k1[ok].imag), label="k_i")
    ax.set_xlabel("xi [vehicle lengths]")
    ax.set_ylabel("clock root [1/xi]")
    ax.legend()
    ax.set_title("Fig. 4-3: clock roots k = k_r +- i k_i of Eq. 4.8")
    _save(fig, out, "fig_4_3_clock_roots.png", figs)
    step("Figs. 4-1..4-3")

    # --- Figs. 4-4, 4-5: alpha solutions -----------------------------------------------------
    cases = {}
    for case in gt.alpha_cases(c):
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
        _save(fig, out, f"fig_4_{4 if case.name.endswith('_sine') else 5}_{case.name}.png", figs)

    step("Figs. 4-4, 4-5")

    # --- Figs. 4-6..4-14: alpha sensitivities ------------------------------------------------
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
    _save(fig, out, "fig_4_6_to_4_14_alpha_sensitivity.png", figs)
    step("Figs. 4-6..4-14")
    peak = {k: float(np.max(np.abs(v.d_alpha))) for k, v in alpha_sens.items()}
    peak_slow = {
        p: float(np.max(np.abs(alpha_sens[(p, "sine")].d_slow))) for p in sens.ALPHA_PARAMETERS
    }
    peak_t = {k: float(t[int(np.argmax(np.abs(v.d_alpha)))]) for k, v in alpha_sens.items()}
    ratios = {}
    for name in ("sine", "cosine"):
        ratios[name] = (
            peak[("cm_alpha", name)] / peak[("cm_q", name)],
            peak[("cm_alpha", name)] / peak[("cl_alpha", name)],
        )
    ratios["slow"] = (
        peak_slow["cm_alpha"] / peak_slow["cm_q"],
        peak_slow["cm_alpha"] / peak_slow["cl_alpha"],
    )

    # --- Figs. 4-15, 4-16: P -----------------------------------------------------------------
    P = np.asarray(an.p)[ok]
    fig, ax = plt.subplots(2, 1, figsize=(7, 6))
    ax[0].plot(xi, P)
    ax[0].set_xlabel(f"xi [vehicle lengths, l = {c.reference_length:.2f} m]")
    ax[0].set_ylabel("P [-] (Eq. 4.29)")
    ax[0].set_title("Fig. 4-15: stability parameter vs vehicle lengths")
    ax[1].plot(t, P)
    ax[1].set_xlabel("t [s]")
    ax[1].set_ylabel("P [-] (Eq. 4.29)")
    ax[1].set_title("Fig. 4-16: stability parameter vs time")
    _save(fig, out, "fig_4_15_4_16_stability_parameter.png", figs)
    _cockpit_figure(t, P, out, figs)
    step("Figs. 4-15..4-19")
    ip = int(np.argmin(P))
    M["p_min"] = (float(P[ip]), float(t[ip]), float(xi[ip]))

    # --- Figs. 5-8, 5-9, 6-8..6-10: roots ----------------------------------------------------
    lat_roots = np.asarray(c.lateral.roots)[ok]
    sp = an.mode_roots("short_period")[ok]
    ph = an.mode_roots("phugoid")[ok]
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
    _save(fig, out, "fig_5_8_5_9_longitudinal_roots.png", figs, tight=False)
    step("Figs. 5-8, 5-9")
    lat_o = sens.order_lateral(lat_roots)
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
    _save(fig, out, "fig_6_8_to_6_10_lateral_roots.png", figs)
    step("Figs. 6-8..6-10")
    tps = an.turning_points
    M["turning_points"] = [(e.mode, float(e.t)) for e in tps] if tps else []

    # --- Figs. 5-10..5-13: short period ------------------------------------------------------
    spc = gt.short_period_cases(c)
    lac = gt.lateral_cases(c)
    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for a, case in zip(ax, spc, strict=True):
        cases[case.name] = case
        a.plot(case.x, case.numerical, "k-", lw=1.5, label="numerical (same modes at t0)")
        a.plot(case.x, case.gms, "r--", lw=1, label="GMS")
        a.plot(case.x, case.fast, "b:", lw=1, label="GMS fast only")
        a.set_title(case.title, fontsize=9)
        a.axvline(case.x[0] + gt.MODAL_WINDOW, color="grey", lw=0.5)
        a.set_xlabel("t [s]")
        a.set_ylabel("short-period response [-]")
    ax[0].legend(fontsize=7)
    _save(fig, out, "fig_5_10_to_5_13_short_period.png", figs)
    step("Figs. 5-10..5-13")

    # --- Figs. 6-11..6-16: lateral -----------------------------------------------------------
    fig, ax = plt.subplots(3, 2, figsize=(11, 9), sharex=True)
    for a, case in zip(ax.ravel(), lac, strict=True):
        cases[case.name] = case
        _plot_dense(a, case.x, case.numerical, "k-", lw=1.5, label="numerical")
        _plot_dense(a, case.x, case.gms, "r--", lw=1, label="GMS (valid)")
        if case.gms_unflagged is not None:
            beyond = ~case.valid
            a.plot(case.x[beyond], case.gms_unflagged[beyond], "m--", lw=1, label="GMS, eta > cut")
        _plot_dense(a, case.x, case.fast, "b:", lw=1, label="fast only")
        a.set_title(case.title, fontsize=9)
        a.set_xlabel("t [s]")
        a.set_ylabel("lateral response [-]")
        a.legend(fontsize=6)
    _save(fig, out, "fig_6_11_to_6_16_lateral_motions.png", figs)
    step("Figs. 6-11..6-16")

    # --- Figs. 6-17..6-44: lateral sensitivities ---------------------------------------------
    partials = c.lateral.partials
    wlat = np.asarray(c.lateral.w)[ok]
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
            _plot_dense(axes[i, j], t, arr, lw=0.8)
            axes[i, j].set_title(f"{lab} / {p}", fontsize=8)
            axes[i, j].set_xlabel("t [s]", fontsize=6, labelpad=1)
            axes[i, j].set_ylabel(f"dy/d{p} [SI]", fontsize=6, labelpad=1)
            axes[i, j].tick_params(labelsize=6)
    fig.suptitle(
        "Figs. 6-17..6-44: sensitivity of the lateral modal motions (per unit of each "
        "derivative, SI; dense oscillations drawn as their envelope)"
    )
    fig.subplots_adjust(left=0.04, right=0.99, bottom=0.04, top=0.92, wspace=0.35, hspace=0.4)
    _save(fig, out, "fig_6_17_to_6_44_lateral_sensitivity.png", figs, tight=False)
    step("Figs. 6-17..6-44")
    lat_peak = {
        p: {
            "roll": float(np.max(np.abs(s.roll))),
            "spiral": float(np.max(np.abs(s.spiral))),
            "dutch_roll": float(
                max(np.max(np.abs(s.dutch_roll_sine)), np.max(np.abs(s.dutch_roll_cosine)))
            ),
        }
        for p, s in lat_sens.items()
    }
    # root-derivative cross-checks on a few samples: App. B chain and FD of the roots
    idx = np.linspace(0, t.size - 1, 5).astype(int)
    ab_err, fd_err = [], []
    for i in idx:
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
            kp = sens.order_lateral(polynomial_roots((wlat[i] + hstep * dwp)[None, ::-1].T.copy()))[
                0
            ]
            km = sens.order_lateral(polynomial_roots((wlat[i] - hstep * dwp)[None, ::-1].T.copy()))[
                0
            ]
            fd = (kp - km) / (2 * hstep)
            fd_err.append(float(np.max(np.abs(fd - dk) / np.maximum(np.abs(dk), 1e-300))))
    # full lateral sensitivity (Eq. 6.27) vs FD of the numerical solution, N_v, first 600 s
    win = t - t[0] <= 600.0
    Cf = sens.fast_lateral_constants(lat_o[0], [0.0, 0.0, 0.0, 1.0])
    tw = t[win]
    dwp = np.asarray(partials["N_v"])[ok][win]
    sw = sens.modal_sensitivity(
        tw, lat_o[win], sens.root_derivatives(lat_o[win], wlat[win], dwp), "N_v"
    )
    ana = sens.full_lateral_sensitivity(sw, Cf)
    hN = 1e-6 * float(np.max(np.abs(np.asarray(c.lateral.derivatives.N_v)[ok])))
    fdn = sens.lateral_fd_numerical(tw, wlat[win], dwp, Cf, hN)
    lat_full_fd = float(np.max(np.abs(fdn - ana)) / np.max(np.abs(ana)))
    step("sensitivity cross-checks")

    # --- Figs. 7-1, 7-2: omega_n vs zeta with Level boundaries -------------------------------
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    for a, mode, title in (
        (ax[0], "short_period", "Fig. 7-1: short period"),
        (ax[1], "dutch_roll", "Fig. 7-2: dutch roll"),
    ):
        z = an.mode_array(mode, "zeta")[ok]
        wn = an.mode_array(mode, "omega_n")[ok]
        a.plot(z, wn, "b.-", ms=2)
        a.set_xlabel("zeta [-]")
        a.set_ylabel("omega_n [rad/s]")
        a.set_title(title)
    for zb, lab in ((0.30, "L1"), (0.20, "L2"), (0.15, "L3")):
        ax[0].axvline(zb, color="r", lw=0.8, ls="--")
        ax[0].text(zb, ax[0].get_ylim()[1] * 0.95, lab, color="r", fontsize=8)
    zz = np.linspace(1e-3, 1.0, 200)
    for zmin, zw, col, lab in ((0.08, 0.15, "g", "Level 1"), (0.02, 0.05, "orange", "Level 2")):
        ax[1].axvline(zmin, color=col, ls="--", lw=0.8)
        ax[1].plot(zz, zw / zz, color=col, lw=0.8, label=f"{lab}: zeta >= {zmin}, zeta wn >= {zw}")
    ax[1].axhline(0.4, color="k", lw=0.5)
    ax[1].set_ylim(0, max(2.0, float(np.nanmax(an.mode_array("dutch_roll", "omega_n")[ok])) * 1.1))
    ax[1].set_xlim(0, 0.2)
    ax[1].legend(fontsize=7)
    _save(fig, out, "fig_7_1_7_2_hq.png", figs)
    step("Figs. 7-1, 7-2")
    levels = {
        m: np.asarray(an.mode_array(m, "level"))[ok]
        for m in ("short_period", "dutch_roll", "roll", "spiral")
    }
    tc_roll = an.mode_array("roll", "time_constant")[ok]
    t2_spiral = an.mode_array("spiral", "time_to_double")[ok]

    # --- Figs. 7-3..7-10: root-path study ----------------------------------------------------
    study = rps.run_study()
    fig, ax = plt.subplots(figsize=(6, 5))
    for r in study:
        if r.spec.number in (6, 10, 11, 12):
            ax.plot(r.k.real, r.k.imag, label=f"Case {r.spec.number}")
    ax.plot([rps.K0.real], [rps.K0.imag], "ko")
    ax.plot([rps.K1.real], [rps.K1.imag], "k^")
    ax.set_xlabel("k_r [1/s]")
    ax.set_ylabel("k_i [1/s]")
    ax.legend()
    ax.set_title("Figs. 7-3, 7-7, 7-9: root paths (Level 2 -> Level 1)")
    _save(fig, out, "fig_7_3_7_7_7_9_root_paths.png", figs)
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
    _save(fig, out, "fig_7_4_to_7_10_root_path_responses.png", figs)
    _trajectory_figure(traj, out, figs)
    step("Figs. 7-3..7-10, 2-2")

    # --- report ------------------------------------------------------------------------------
    M.update(
        cases={k: {m: v.as_dict() for m, v in cs.metrics.items()} for k, cs in cases.items()},
        alpha_ratios=ratios,
        alpha_fd=fd_checks,
        alpha_peak_t=peak_t,
        alpha_peak=peak,
        lateral_peak=lat_peak,
        appendix_b_max_rel_error=max(ab_err),
        root_fd_max_rel_error=max(fd_err),
        lateral_full_fd_rel_error=lat_full_fd,
    )
    comp = model_comparison.compare(traj)  # thesis vs consistent, aero band (issue 11)
    model_comparison.figures(comp, lambda fig, name: _save(fig, out, name, figs))
    md = _markdown(M, cases, an, c, ok, t, xi, study, levels, tc_roll, t2_spiral, figs, out)
    md += model_comparison.section(comp)
    report = safe_paths.write_text(out / "report.md", md, root=out)
    step("report.md")
    return ReportResult(out, report, list(figs), M, time.perf_counter() - t_start, figs.axes)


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
    _save(fig, out, "fig_2_2_trajectory.png", figs)


def _cockpit_figure(t: np.ndarray, P: np.ndarray, out: Path, figs: list[Path]) -> None:
    """Figs. 4-17..4-19: the cockpit display (thesis Sec. 4.5) at COCKPIT_TIMES: P over the last
    30 s and the next 60 s at 1 s spacing (P interpolated on the analysed grid), drawn as the
    live cockpit draws it (advisory.bar_graph: bars of P - p_ref from the base p_ref = P_REF,
    the fixed scale P_RANGE, the band 0 < P < p_ref, the boundary P = 0, the window minimum)."""
    lo, hi = P_RANGE
    colors = {"past": "tab:blue", "now": "red", "min": "orange", "ahead": "0.6"}
    fig, axes = plt.subplots(1, len(COCKPIT_TIMES), figsize=(15, 4))
    rel = np.arange(-COCKPIT_PAST, COCKPIT_AHEAD + 1.0)
    for k, (a, now) in enumerate(zip(axes, COCKPIT_TIMES, strict=True)):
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
        a.set_title(f"Fig. 4-{17 + k}: ELAPSED TIME: {now:.0f} sec   {state}", fontsize=9)
    fig.suptitle(
        "Cockpit display: past 30 s (blue), now (red), window minimum (orange), next 60 s (grey);"
        " bars from the base p_ref, as in the live cockpit"
    )
    _save(fig, out, "fig_4_17_to_4_19_cockpit_display.png", figs)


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


def _markdown(M, cases, an, c, ok, t, xi, study, levels, tc_roll, t2_spiral, figs, out) -> str:
    L = []
    L.append("# GMS analysis of the GHAME entry (thesis re-analysis)\n")
    L.append(
        f"Trajectory: `{M['trajectory']}`, {M['samples']} valid samples, t = {M['t_range'][0]:.0f}.."  # noqa: E501
        f"{M['t_range'][1]:.0f} s. xi uses the vehicle's l = {c.reference_length:.3f} m (GHAME), "
        "not the Orbiter length the thesis' xi axis implies (design note): compare times, not xi.\n"
    )
    L.append("![](fig_2_2_trajectory.png)\n")
    L.append(
        "Numbers below are computed, nothing is tuned to the thesis. Bounds are stated in "
        "docs/gms.md.\n"
    )
    L.append("## 1. Second-order alpha perturbation (Sec. 4.3)\n")
    L += _case_rows(cases, ("alpha_sine", "alpha_cosine"), BOUND_SECOND_ORDER)
    L.append("")
    for n in ("alpha_sine", "alpha_cosine"):
        fz = cases[n].metrics["frozen"]
        L.append(
            f"- {cases[n].title}: the frozen solution diverges after {_fmt(fz.divergence_cycles)} cycles "  # noqa: E501
            f"(first half-cycle with amplitude error > 25 % or crossing error > 1/8 period); its max error "  # noqa: E501
            f"{_fmt(fz.max_error)}. Thesis: 'quite invalid after approximately half a cycle'."
        )
    L.append(
        "- The fast-only solution keeps the zero crossings but overshoots the amplitude (max "
        "amplitude "
        f"error {_fmt(cases['alpha_cosine'].metrics['fast'].max_amplitude_error)} cosine-like), as the thesis says.\n"  # noqa: E501
    )
    L.append("![](fig_4_1_4_2_coefficients.png)\n![](fig_4_3_clock_roots.png)\n")
    L.append("![](fig_4_4_alpha_sine.png)\n![](fig_4_5_alpha_cosine.png)\n")
    L.append("## 2. Alpha sensitivities (Sec. 4.4, Eqs. 4.14-4.28)\n")
    L.append(
        "| parameter | case | max abs d alpha/dp | at t [s] | vs FD of formula | vs FD of "
        "numerical |"
    )
    L.append("|---|---|---|---|---|---|")
    for (p, name), (e1, e2) in M["alpha_fd"].items():
        L.append(
            f"| {ALPHA_PARAM_LABEL[p]} | {name} | {_fmt(M['alpha_peak'][(p, name)])} | "
            f"{M['alpha_peak_t'][(p, name)]:.0f} | {_fmt(e1)} | {_fmt(e2)} |"
        )
    r = M["alpha_ratios"]
    L.append("")
    L.append("| ratio of peak sensitivities | sine-like | cosine-like | slow solution | thesis |")
    L.append("|---|---|---|---|---|")
    L.append(
        f"| Cm_alpha / Cm_q | {_fmt(r['sine'][0])} | {_fmt(r['cosine'][0])} | {_fmt(r['slow'][0])} | ~{THESIS_RATIO_CMA_CMQ:.0f} |"  # noqa: E501
    )
    L.append(
        f"| Cm_alpha / CL_alpha | {_fmt(r['sine'][1])} | {_fmt(r['cosine'][1])} | {_fmt(r['slow'][1])} | ~{THESIS_RATIO_CMA_CLA:.0f} |"  # noqa: E501
    )
    L.append(
        "\nParameters in the Vinh-Laitone normalisation of longitudinal.py (CL_a per rad; Cm "
        "on l; Cm_q per "
        "rad of q l/V). The ratios depend on that normalisation. Tolerances: formula FD <= "
        "1e-4 (algebra "
        "of Eqs. 4.14-4.22); numerical FD: stated bound 0.5 of the peak (the sensitivity of a "
        "first-order "
        "GMS solution carries its O(eta) error, eta up to ~0.3 early on this trajectory).\n"
    )
    pk = max(M["alpha_peak_t"].values())
    L.append(
        f"Sensitivity peaks at t = {min(M['alpha_peak_t'].values()):.0f}..{pk:.0f} s; the thesis puts the peak at "  # noqa: E501
        f"50,000-60,000 (Orbiter) lengths, about 200-225 s, coinciding with the P minimum. "
        f"Here P is minimal at t = {M['p_min'][1]:.0f} s (P = {M['p_min'][0]:.3f}; thesis ~{THESIS_P_MIN_T:.0f} s).\n"  # noqa: E501
    )
    L.append(
        "![](fig_4_6_to_4_14_alpha_sensitivity.png)\n![](fig_4_15_4_16_stability_parameter.png)\n"
    )
    L.append(
        "Cockpit display (Sec. 4.5, Figs. 4-17..4-19, at the thesis' elapsed times "
        f"{', '.join(f'{x:.0f}' for x in COCKPIT_TIMES)} s), drawn as the live cockpit draws "
        f"them: bars of P - {P_REF:.2f} from the base P = {P_REF:.2f} (a display reference, not "
        f"a criterion; docs/recording.md), on the fixed P scale "
        f"{P_RANGE[0]:+.2f}..{P_RANGE[1]:+.2f}:\n"
    )
    L.append("![](fig_4_17_to_4_19_cockpit_display.png)\n")
    L.append("## 3. Short period (Sec. 5.4) and lateral-directional motion (Sec. 6.4)\n")
    L.append(
        f"Modal motions are compared within the first {gt.MODAL_WINDOW:.0f} s (see MODAL_WINDOW in "
        "analysis/gms_entry.py: the numerical reference started from the mode's own initial state "
        "also carries "
        "O(eta) of the other modes, which grow relative to a decaying mode); full solutions "
        "over their "
        "whole valid range.\n"
    )
    L += _case_rows(
        cases,
        (
            "short_period_sine",
            "short_period_cosine",
            "roll",
            "spiral",
            "dutch_roll_sine",
            "dutch_roll_cosine",
        ),
        BOUND_MODAL_WINDOW,
    )
    L += _case_rows(cases, ("lateral_full_1", "lateral_full_2"), BOUND_FULL_QUARTIC)[2:]
    L.append("")
    for n in (
        "lateral_full_1",
        "lateral_full_2",
        "roll",
        "short_period_cosine",
        "dutch_roll_cosine",
    ):
        cs = cases[n]
        gu = cs.metrics.get("gms_unflagged")
        gf = cs.metrics.get("gms_full_range")
        L.append(
            f"- {cs.title}: whole range {_fmt(gf.max_error) if gf else 'n/a'}; without the eta cut "
            f"(eta <= {cs.slowness_max:.2f} kept, beyond shown magenta) {_fmt(gu.max_error) if gu else 'n/a'}. "  # noqa: E501
            + (f"Notes: {'; '.join(cs.notes)}" if cs.notes else "")
        )
    L.append(f"\nTurning points found by the stability model: {M['turning_points'] or 'none'}.\n")
    L.append("![](fig_5_8_5_9_longitudinal_roots.png)\n![](fig_5_10_to_5_13_short_period.png)\n")
    L.append("![](fig_6_8_to_6_10_lateral_roots.png)\n![](fig_6_11_to_6_16_lateral_motions.png)\n")
    L.append("## 4. Lateral sensitivities (Sec. 6.5, Eqs. 6.23-6.27, App. B)\n")
    L.append("| derivative | roll | spiral | dutch roll |")
    L.append("|---|---|---|---|")
    for p, v in M["lateral_peak"].items():
        L.append(f"| {p} | {_fmt(v['roll'])} | {_fmt(v['spiral'])} | {_fmt(v['dutch_roll'])} |")
    order = sorted(M["lateral_peak"], key=lambda p: -M["lateral_peak"][p]["spiral"])
    L.append(
        f"\nPeak |dy/dp| per unit of each dimensional derivative (SI). Ranking by the spiral: {', '.join(order)}. "  # noqa: E501
        "Thesis: N_v most, then L_v; L_p, Y_v, N_p least; spiral most sensitive, dutch roll least. "
        "Note the derivatives have different units (N_v, L_v per m/s of side velocity), so a "
        "ranking per unit "
        "is unit-dependent, as in the thesis.\n"
    )
    L.append(
        f"Root derivatives dk/dp = -(dP/dp)(k)/P_s(k) vs FD of the roots: max rel. error "
        f"{_fmt(M['root_fd_max_rel_error'])} (5 samples x 7 derivatives x 4 roots; bound 1e-2, FD step limited). "  # noqa: E501
        f"App. B's chain (implemented independently, typos corrected: {len(sens.APPENDIX_B_TYPOS)} listed in "  # noqa: E501
        f"sensitivity.APPENDIX_B_TYPOS) on the same samples: max rel. error {_fmt(M['appendix_b_max_rel_error'])}; "  # noqa: E501
        "on a well-conditioned quartic it agrees to 1e-8 (tests), on the GHAME quartic (roots "
        "over 3 decades) "
        "Ferrari's closed form loses digits to cancellation, which is why the implicit form "
        "is used.\n"
    )
    L.append(
        f"Full sensitivity Eq. 6.27 (N_v, y'''(0) = 1, first 600 s) vs FD of the numerical solution of the "  # noqa: E501
        f"perturbed quartic: max rel. error {_fmt(M['lateral_full_fd_rel_error'])} (bound 0.3: Eqs. 6.23-6.26 "  # noqa: E501
        "differentiate the fast forms only, as the thesis does).\n"
    )
    L.append("![](fig_6_17_to_6_44_lateral_sensitivity.png)\n")
    L.append("## 5. Handling qualities (Sec. 7.2)\n")
    for m, lev in levels.items():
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
    L.append(
        f"- roll time constant {np.nanmin(tc_roll):.0f}..{np.nanmax(tc_roll):.0f} s (thesis ~750 s, worse than Level 3); "  # noqa: E501
        f"spiral time to double {np.nanmin(t2_spiral):.0f}..{np.nanmax(t2_spiral):.0f} s (thesis ~300 s, Level 1).\n"  # noqa: E501
    )
    L.append("![](fig_7_1_7_2_hq.png)\n")
    L.append("## 6. Generic second-order root paths (Sec. 7.3)\n")
    L.append(
        "Response y(0) = 1, y'(0) = 0 over 0..100 s; Case 10: constant acceleration from Case "
        "5's speed, "
        "Cases 11/12: quarter ellipses inside the end-point rectangle (our choices, figures lost). "
        "Assessment from the numerical response (GMS figures agree except Case 9).\n"
    )
    L.append(
        "| case | path | GMS max err | max eta | equiv. zeta | equiv. omega_n | equiv. Level "
        "| 5% settling [s] | roots Level 1 from [s] | between Cases 1, 2 |"
    )
    L.append("|---|---|---|---|---|---|---|---|---|---|")
    for r in study:
        L.append(
            f"| {r.spec.number} | {r.spec.description} | {_fmt(r.gms_error)} | {r.max_slowness:.3f} | "  # noqa: E501
            f"{r.equivalent_zeta:.3f} | {r.equivalent_omega_n:.3f} | {r.equivalent_level} | {r.settling_time:.1f} | "  # noqa: E501
            f"{_fmt(r.time_at_level1)} | {'yes' if r.between_cases_1_and_2 else 'no'} |"
        )
    L.append(
        "\nThesis: responses always fall between the constant Cases 1 and 2; faster roots "
        "approach Case 1, "
        "slower Case 2; Case 10 higher frequency and damping than Case 5; Case 11 higher "
        "frequency, less "
        "damping than Case 6; Case 12 the opposite. 'between' = settling time, equivalent "
        "zeta and omega_n "
        "all within the Case 1-2 range.\n"
    )
    L.append("![](fig_7_3_7_7_7_9_root_paths.png)\n![](fig_7_4_to_7_10_root_path_responses.png)\n")
    return "\n".join(L) + "\n"
