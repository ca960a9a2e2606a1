"""Cost of one simulated second of the GHAME at 1200 s of the entry: JSBSim (the generated aircraft,
Adams-Bashforth 4 at dt = 1/200 s, the project's atmosphere written before every step) against
the rigid-body model's nonlinear equations under scipy solve_ivp (DOP853, rtol 1e-9), from the
same trimmed reference, alternated in one run so that both see the same machine load."""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path

import numpy as np
from run import summarize
from scipy.integrate import solve_ivp

from reentry_gms.io.trajectory_file import load_trajectory
from reentry_gms.paths import default_trajectory
from reentry_gms.stability.rigid_body import RigidBody
from reentry_gms.validation.jsbsim_aircraft import write_aircraft
from reentry_gms.validation.jsbsim_check import _grid
from reentry_gms.validation.jsbsim_run import BodyState, JsbsimGhame

SPAN = 20.0  # [s] simulated per repetition


def run(ctx) -> list[dict]:
    data = load_trajectory(default_trajectory()).data
    i = int(np.argmin(np.abs(data["t"] - 1200.0)))
    sample = {k: float(v[i]) for k, v in data.items()}
    rb = RigidBody.default()
    ref = rb.linearise(sample).reference
    x0 = np.asarray(ref.x0, dtype=float)
    x0[3] += math.radians(0.1)
    jsb_s, ivp_s = [], []
    with tempfile.TemporaryDirectory() as tmp:
        files = write_aircraft(
            Path(tmp),
            rb.vehicle,
            rb.aero,
            _grid(math.degrees(sample["alpha"]), 4.0, 4.0, -3.0),
            _grid(sample["mach"], 8.0, 1.0, 0.4),
            controls=rb.controls,
        )
        sim = JsbsimGhame(files)
        start = BodyState.from_reference(x0, ref.controls, ref.moment_rcs, sample["heading"])
        for _ in range(2 if ctx.quick else 5):
            t0 = time.perf_counter()
            sim.fly(start, SPAN, 0.1)
            jsb_s.append((time.perf_counter() - t0) / SPAN)
            t0 = time.perf_counter()
            solve_ivp(rb.rhs, (0.0, SPAN), x0, args=(ref,), method="DOP853", rtol=1e-9,
                      atol=1e-12, t_eval=np.arange(0.0, SPAN + 1e-9, 0.1))  # fmt: skip
            ivp_s.append((time.perf_counter() - t0) / SPAN)
    ratio = float(np.median(ivp_s) / np.median(jsb_s))
    return [
        summarize(
            np.asarray(jsb_s) * 1e3,
            "ms",
            "validation.jsbsim propagation per simulated second",
            reference={
                "name": "rigid_body.rhs under solve_ivp DOP853 per simulated second",
                "median": float(np.median(ivp_s) * 1e3),
            },
            ratio=ratio,
            ratio_definition="median solve_ivp / median JSBSim (per simulated second)",
            notes=f"1200 s reference, alpha + 0.1 deg, {SPAN:.0f} s per repetition, alternated",
        )
    ]
