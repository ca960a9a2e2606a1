"""The alpha-mode GMS solution of 10,000 dispersed draws at once (``second_order_rows``) vs
solve_ivp per draw at matched accuracy.

Coefficients: omega1, omega0 (Eqs. 4.9-4.10, per xi, 1966 samples) of 100 draws of
config/dispersions/ghame_aero_mass.yaml analysed by ``analyze_batch`` (thesis model), each
repeated 100 times with omega1 and omega0 scaled by independent factors 1 + 0.02 z (so the
10,000 rows differ; the stability analysis of 10,000 draws is not what is timed here). The
cosine-like case y(0) = 1, y'(0) = 0. GMS: all 10,000 rows, in blocks of 500 rows (the
compiled kernel of ``second_order_rows``; rows with real clock roots somewhere included, their
number is reported); one warm-up call first (numba loads or compiles the kernel once per
process, timed and reported apart). Reference: solve_ivp on a subset of 20 rows, timed per row;
its tolerance is the loosest rtol (RK45 or DOP853, atol = 1e-3 rtol, half-decade grid, as
bench_gms) whose max error against a tight solution (DOP853 rtol 1e-10) is at most the median
GMS max error of the subset. The two are timed alternately (each repetition: all GMS rows, then
the 20 reference rows), so both see the same machine load. Ratio = median solve_ivp time per
row / median (GMS time of all rows / 10,000). Machine load recorded.
"""

from __future__ import annotations

import os
import time

import numpy as np
from bench_gms import RTOLS
from run import summarize

from reentry_gms.dispersion.config import load_config
from reentry_gms.dispersion.sampling import draws
from reentry_gms.gms.reference import compare, numerical
from reentry_gms.gms.second_order_solution import second_order_rows
from reentry_gms.io.trajectory_file import load_trajectory
from reentry_gms.paths import config_dir, default_trajectory
from reentry_gms.stability.model import StabilityModel

N_ROWS = 10_000
BLOCK = 500
SUBSET = 20
ICS = (1.0, 0.0)


def _rows(n_rows: int):
    model = StabilityModel.default(model="thesis")
    traj = load_trajectory(default_trajectory())
    cfg = load_config(config_dir() / "dispersions" / "ghame_aero_mass.yaml", model.vehicle)
    d = draws(cfg, 0, range(100), np.asarray(traj.data["mach"], dtype=float))
    b = model.analyze_batch(traj, d.perturbation)
    ok = b.valid.all(axis=0)
    rng = np.random.default_rng(1)
    base = np.arange(n_rows) % 100
    w1 = b.omega1[base][:, ok] * (1 + 0.02 * rng.standard_normal((n_rows, 1)))
    w0 = b.omega0[base][:, ok] * (1 + 0.02 * rng.standard_normal((n_rows, 1)))
    return b.xi[ok], w1, w0


def _gms_all(xi, w1, w0):
    out = []
    for i in range(0, w1.shape[0], BLOCK):
        out.append(second_order_rows(xi, w1[i : i + BLOCK], w0[i : i + BLOCK], *ICS))
    return out


def _max_err(xi, y, ref, valid):
    return compare(xi, y, ref, valid=valid).max_error


def run(ctx) -> list[dict]:
    n_rows = 1000 if ctx.quick else N_ROWS
    load0 = "load average {:.1f} {:.1f} {:.1f}".format(*os.getloadavg())
    xi, w1, w0 = _rows(n_rows)
    reps = 1 if ctx.quick else 3
    t0 = time.perf_counter()
    second_order_rows(xi, w1[:1], w0[:1], *ICS)  # numba: load (or compile) the kernel
    warm_up = time.perf_counter() - t0
    parts = _gms_all(xi, w1, w0)
    general = sum(len(p.general_rows) for p in parts)
    sub = np.linspace(0, n_rows - 1, SUBSET).astype(int)
    y_all = np.concatenate([p.y for p in parts])
    v_all = np.concatenate([p.valid for p in parts])
    refs = {i: numerical(xi, [w0[i], w1[i]], list(ICS), rtol=1e-10, atol=1e-14).y for i in sub}
    gms_err = np.array([_max_err(xi, y_all[i], refs[i], v_all[i]) for i in sub])
    scored = gms_err[np.isfinite(gms_err)]  # a row whose GMS is invalid from the start has none
    target = float(np.median(scored))
    i0 = int(sub[np.isfinite(gms_err)][0])
    best = None
    for method in ("RK45", "DOP853"):
        for rtol in RTOLS:
            sol = numerical(
                xi, [w0[i0], w1[i0]], list(ICS), method=method, rtol=rtol, atol=rtol * 1e-3
            )
            if _max_err(xi, sol.y, refs[i0], v_all[i0]) <= target:
                t0 = time.perf_counter()
                numerical(
                    xi, [w0[i0], w1[i0]], list(ICS), method=method, rtol=rtol, atol=rtol * 1e-3
                )
                cost = time.perf_counter() - t0
                if best is None or cost < best[2]:
                    best = (method, rtol, cost)
                break
    matched = best is not None
    if not matched:  # no tolerance reached the GMS error on this row: the tightest tried
        best = ("DOP853", RTOLS[-1], None)
    method, rtol, _ = best
    gms_times, ivp_times, ivp_err = [], [], []
    for rep in range(reps):  # alternately: all GMS rows, then the reference subset
        t0 = time.perf_counter()
        _gms_all(xi, w1, w0)
        gms_times.append(time.perf_counter() - t0)
        for i in sub:
            t0 = time.perf_counter()
            sol = numerical(
                xi, [w0[i], w1[i]], list(ICS), method=method, rtol=rtol, atol=rtol * 1e-3
            )
            ivp_times.append(time.perf_counter() - t0)
            if rep == 0:
                err = _max_err(xi, sol.y, refs[i], v_all[i]) if v_all[i].any() else np.nan
                ivp_err.append(err)
    per_row = np.asarray(gms_times) / n_rows
    ratio = float(np.median(ivp_times) / np.median(per_row))
    load1 = "load average {:.1f} {:.1f} {:.1f}".format(*os.getloadavg())
    return [
        summarize(
            per_row * 1e3,
            "ms",
            f"GMS alpha solution per draw, {n_rows} draws vectorised (second_order_rows)",
            reference={
                "name": f"solve_ivp {method} rtol {rtol:g} per draw ({SUBSET}-draw subset)",
                "median": float(np.median(ivp_times) * 1e3),
            },
            ratio=ratio,
            ratio_definition="median solve_ivp time per draw / (GMS time of all draws / draws)",
            target=">= 100x",
            notes=(
                f"{xi.size} samples per draw; {general} of {n_rows} rows had real clock roots "
                f"(vectorised too); kernel warm-up {warm_up:.2f} s once per process (not timed); "
                "max error vs DOP853 1e-10 on the subset: GMS median "
                f"{target:.3g} (max {scored.max():.3g}, {scored.size} rows scored), "
                "solve_ivp median "
                f"{float(np.nanmedian(ivp_err)):.3g}"
                + ("" if matched else " (NOT matched: no rtol reached the GMS error)")
                + f"; {load0} -> {load1}"
            ),
        )
    ]
