"""GMS cost over the whole reference trajectory vs solve_ivp at the tolerance that matches GMS
accuracy, measured side by side in one run (medians; ratio = solve_ivp / GMS).

Accuracy matching: the GMS solution's max error against a tight reference (DOP853, rtol 1e-10)
is measured first; then the loosest solve_ivp rtol (RK45 and DOP853, atol = rtol * 1e-3 scaled
to the solution) whose max error is at most the GMS error is searched on a decade grid, and the
faster of the two methods at its matching tolerance is the reference. Both produce the solution
on the same grid (t_eval). Cases: the cosine-like alpha perturbation (Eq. 4.8 on xi, 1966
samples) and the full lateral quartic (Eq. 6.11, y'''(0) = 1, 0.5 s grid).
"""

from __future__ import annotations

import time

import numpy as np
from run import summarize

from reentry_gms import gms_trajectory as gt
from reentry_gms.gms import modal, second_order
from reentry_gms.gms_reference import compare, numerical
from reentry_gms.paths import default_trajectory
from reentry_gms.stability import StabilityModel
from reentry_gms.trajectory_io import load_trajectory

RTOLS = (1e-1, 3e-2, 1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 1e-6, 1e-7, 1e-8)


def _timeit(fn, n):
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def _matched(x, w, ics, y_ref, target):
    best = None
    for method in ("RK45", "DOP853"):
        for rtol in RTOLS:
            sol = numerical(x, w, ics, method=method, rtol=rtol, atol=rtol * 1e-3)
            err = compare(x, sol.y, y_ref).max_error
            if np.isfinite(err) and err <= target:
                cost = min(
                    _timeit(
                        lambda m=method, r=rtol: numerical(
                            x, w, ics, method=m, rtol=r, atol=r * 1e-3
                        ),
                        3,
                    )
                )
                if best is None or cost < best[2]:
                    best = (method, rtol, cost, err)
                break
    return best


def run(ctx) -> list[dict]:
    n = 5 if ctx.quick else 21
    traj = load_trajectory(default_trajectory())
    c = StabilityModel.default().analyze(traj).coefficients
    so = c.second_order
    xi, w1, w0 = c.xi, so.omega1, so.omega0
    entries = []

    # --- second order, alpha cosine-like ------------------------------------------------------
    ref = numerical(xi, [w0, w1], [1.0, 0.0], rtol=1e-10, atol=1e-14).y
    g = second_order(xi, w1, w0, 1.0, 0.0)
    err_gms = compare(xi, g.y, ref, valid=g.valid).max_error
    method, rtol, _, err_num = _matched(xi, [w0, w1], [1.0, 0.0], ref, err_gms)
    ours = _timeit(lambda: second_order(xi, w1, w0, 1.0, 0.0), n)
    theirs = _timeit(
        lambda: numerical(xi, [w0, w1], [1.0, 0.0], method=method, rtol=rtol, atol=rtol * 1e-3), n
    )
    e = summarize(ours, "s", "gms_second_order_alpha_whole_trajectory")
    e["reference"] = {
        "name": f"solve_ivp {method} rtol {rtol:g}",
        "median": float(np.median(theirs)),
    }
    e["ratio"] = float(np.median(theirs) / np.median(ours))
    e["ratio_definition"] = "solve_ivp median / GMS median at matched max error"
    e["target"] = ">= 100"
    e["notes"] = f"{xi.size} samples; max error GMS {err_gms:.3g}, solve_ivp {err_num:.3g}"
    entries.append(e)

    # --- full lateral quartic ------------------------------------------------------------------
    tf, w = gt.resample_quartic(np.asarray(c.t), np.asarray(c.lateral.w), 0.5)
    ics = [0.0, 0.0, 0.0, 1.0]
    ref = numerical(tf, w, ics, rtol=1e-10, atol=1e-14).y
    gl = modal(tf, w, ics, max_slowness=np.inf)
    err_gms = compare(tf, gl.y, ref, valid=gl.valid).max_error
    method, rtol, _, err_num = _matched(tf, w, ics, ref, err_gms)
    ours = _timeit(lambda: modal(tf, w, ics, max_slowness=np.inf), n)
    theirs = _timeit(lambda: numerical(tf, w, ics, method=method, rtol=rtol, atol=rtol * 1e-3), n)
    e = summarize(ours, "s", "gms_lateral_quartic_whole_trajectory")
    e["reference"] = {
        "name": f"solve_ivp {method} rtol {rtol:g}",
        "median": float(np.median(theirs)),
    }
    e["ratio"] = float(np.median(theirs) / np.median(ours))
    e["ratio_definition"] = "solve_ivp median / GMS median at matched max error"
    e["target"] = ">= 100"
    e["notes"] = f"{tf.size} samples; max error GMS {err_gms:.3g}, solve_ivp {err_num:.3g}"
    entries.append(e)
    return entries
