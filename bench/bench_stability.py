"""Stability model cost: the live analyzer's per-sample evaluate() (median, p99), the batch
analyze() over the whole reference trajectory, and the array-at-a-time analyze_batch() of many
dispersed parameter sets (cost per sample and draw), measured side by side in one run (the batch
repetitions are interleaved with blocks of evaluate() calls, so both see the same machine load),
and the live analyzer's catch-up batches: analyze_states (the array path) against analyze().
The three models (thesis, consistent, sixdof) side by side: evaluate() on the same samples
round-robin, analyze() and analyze_batch() alternated, so that every model sees the same
machine load (ratio: to the thesis model; the sixdof entries name the linearisation backend,
compiled C or CasADi's VM)."""

from __future__ import annotations

import time

import numpy as np
from run import summarize

from reentry_gms.io.trajectory_file import load_trajectory
from reentry_gms.paths import default_trajectory
from reentry_gms.stability.model import StabilityModel
from reentry_gms.stability.perturbation import Perturbation
from reentry_gms.stability.rigid_body import eig

BATCH_DRAWS = 20  # parameter sets per analyze_batch call (20 x 1966 states)
CATCH_UP = 100  # states per catch-up batch of the live analyzer (its max_batch)


SIDE_BY_SIDE = ("thesis", "consistent", "sixdof")


def _draws(n_draws: int) -> Perturbation:
    """n_draws dispersed parameter sets (10 % on the main derivatives and mass properties)."""
    rng = np.random.default_rng(0)
    return Perturbation(
        factor={
            k: 1.0 + 0.1 * rng.normal(size=n_draws)
            for k in ("cl_alpha", "cd", "cm_alpha", "cm_q", "cn_beta", "cl_beta", "mass", "iyy")
        },
        offset={"cg_x": 0.1 * rng.normal(size=n_draws)},
    )


def models_side_by_side(ctx, traj, samples) -> list[dict]:
    """evaluate() and analyze() per sample of each model, interleaved; ratios to thesis and
    consistent (sixdof: the default of analyze and the advisory)."""
    models = {name: StabilityModel.default(model=name) for name in SIDE_BY_SIDE}
    backend = models["sixdof"].rigid_body._columns.backend
    n = len(traj)
    ev = {name: [] for name in models}
    an = {name: [] for name in models}
    stride = 8 if ctx.quick else 2
    for k, s in enumerate(samples[::stride]):
        order = SIDE_BY_SIDE[k % 3 :] + SIDE_BY_SIDE[: k % 3]
        for name in order:
            t0 = time.perf_counter()
            models[name].evaluate(s)
            ev[name].append((time.perf_counter() - t0) * 1e6)
    for k in range(2 if ctx.quick else 4):
        order = SIDE_BY_SIDE[k % 3 :] + SIDE_BY_SIDE[: k % 3]
        for name in order:
            t0 = time.perf_counter()
            models[name].analyze(traj)
            an[name].append((time.perf_counter() - t0) / n * 1e6)
    params = _draws(BATCH_DRAWS)
    ab = {name: [] for name in models}
    # The floor of any batch of the 6-DOF model: LAPACK's eigenproblem (dgeev) of its 9x9
    # Jacobians, one per sample and draw (the nominal Jacobians, BATCH_DRAWS times over),
    # eigenvalues only and with the eigenvectors that name the modes.
    jac = np.tile(models["sixdof"].rigid_body.linearise_arrays(traj.data).a, (BATCH_DRAWS, 1, 1))
    floor = {"eigenvalues": lambda: np.linalg.eigvals(jac), "eigenvectors": lambda: eig(jac)}
    lapack = {what: [] for what in floor}
    for k in range(2 if ctx.quick else 3):
        order = SIDE_BY_SIDE[k % 3 :] + SIDE_BY_SIDE[: k % 3]
        for name in order:
            t0 = time.perf_counter()
            models[name].analyze_batch(traj, params)
            ab[name].append((time.perf_counter() - t0) / (BATCH_DRAWS * n) * 1e6)
        for what, call in floor.items():
            t0 = time.perf_counter()
            call()
            lapack[what].append((time.perf_counter() - t0) / len(jac) * 1e6)
    out = []
    batch_note = f"; {BATCH_DRAWS} draws x {n} samples per call"
    for what, data in (("evaluate", ev), ("analyze", an), ("analyze_batch", ab)):
        med = {name: float(np.median(v)) for name, v in data.items()}
        for name in SIDE_BY_SIDE:
            unit = "per sample and draw" if what == "analyze_batch" else "per sample"
            out.append(
                summarize(
                    data[name],
                    "us",
                    f"stability.{what} {unit}, model {name}",
                    reference={"name": f"model thesis, {what} per sample", "median": med["thesis"]},
                    ratio=med[name] / med["thesis"],
                    ratio_definition=f"median {name} / median thesis ({what}, interleaved)",
                    ratio_to_consistent=med[name] / med["consistent"],
                    notes=f"{len(data[name])} measurements, models interleaved"
                    + (batch_note if what == "analyze_batch" else "")
                    + (f"; linearisation backend {backend}" if name == "sixdof" else ""),
                )
            )
    med_ab = {name: float(np.median(v)) for name, v in ab.items()}
    for what, data in lapack.items():
        med = float(np.median(data))
        out.append(
            summarize(
                data,
                "us",
                f"stability.analyze_batch floor of model sixdof: LAPACK 9x9 {what}",
                reference={
                    "name": "model thesis, analyze_batch per sample",
                    "median": med_ab["thesis"],
                },
                ratio=med / med_ab["thesis"],
                ratio_definition=f"median LAPACK dgeev ({what}) per 9x9 / median thesis "
                "analyze_batch per sample and draw (interleaved)",
                ratio_of_sixdof_to_floor=med_ab["sixdof"] / med,
                notes=f"numpy's batched eig gufunc on {len(jac)} Jacobians ({BATCH_DRAWS} x "
                f"{n}), between the analyze_batch calls; no 6-DOF batch can cost less per sample",
            )
        )
    return out


def run(ctx) -> list[dict]:
    model = StabilityModel.default()
    traj = load_trajectory(default_trajectory())
    n = len(traj)
    samples = [{k: float(v[i]) for k, v in traj.data.items()} for i in range(n)]
    stride = 4 if ctx.quick else 1
    per_sample = []
    for s in samples[::stride]:
        t0 = time.perf_counter()
        model.evaluate(s)
        per_sample.append((time.perf_counter() - t0) * 1e6)
    per = np.asarray(per_sample)
    batch = []
    for _ in range(2 if ctx.quick else 5):
        t0 = time.perf_counter()
        model.analyze(traj)
        batch.append(time.perf_counter() - t0)
    batch_per_sample_us = np.median(batch) / n * 1e6
    params = _draws(BATCH_DRAWS)
    draws_us, side_us = [], []
    for k in range(3 if ctx.quick else 7):
        t0 = time.perf_counter()
        model.analyze_batch(traj, params)
        draws_us.append((time.perf_counter() - t0) / (BATCH_DRAWS * n) * 1e6)
        block = samples[k::50]
        t0 = time.perf_counter()
        for s in block:
            model.evaluate(s)
        side_us.append((time.perf_counter() - t0) / len(block) * 1e6)
    ratio = float(np.median(side_us) / np.median(draws_us))
    # the live analyzer's catch-up batch (max_batch 100 states): the array path against
    # analyze()'s per-sample identification, alternated on the same windows
    states_us, analyze_us = [], []
    for k in range(5 if ctx.quick else 20):
        window = traj.window(*traj.t[[k * 90, k * 90 + CATCH_UP - 1]])
        for path, out in ((model.analyze_states, states_us), (model.analyze, analyze_us)):
            t0 = time.perf_counter()
            path(window)
            out.append((time.perf_counter() - t0) / CATCH_UP * 1e6)
    return models_side_by_side(ctx, traj, samples) + [
        summarize(
            states_us,
            "us",
            "stability.analyze_states per sample (catch-up batch)",
            reference={"name": "analyze() per sample", "median": float(np.median(analyze_us))},
            ratio=float(np.median(analyze_us) / np.median(states_us)),
            ratio_definition="median analyze per sample / median analyze_states per sample",
            notes=f"batches of {CATCH_UP} consecutive states (gms_analyzer max_batch), alternated",
        ),
        summarize(
            per,
            "us",
            "stability.evaluate per sample",
            p99=float(np.percentile(per, 99)),
            target="well under 1000 us (live analyzer at up to 1000 states/s)",
            notes=f"every {stride}. sample of {default_trajectory().name} ({n} samples)",
        ),
        summarize(
            batch,
            "s",
            "stability.analyze whole trajectory",
            reference={
                "name": "evaluate() per sample x n",
                "median": float(np.median(per)) * n / 1e6,
            },
            ratio=float(np.median(per) * n / 1e6 / np.median(batch)),
            ratio_definition="(n x median evaluate) / median analyze",
            notes=f"{n} samples; {batch_per_sample_us:.1f} us per sample in batch",
        ),
        summarize(
            draws_us,
            "us",
            "stability.analyze_batch per sample and draw",
            reference={
                "name": "evaluate() per sample (interleaved)",
                "median": float(np.median(side_us)),
            },
            ratio=ratio,
            ratio_definition="median evaluate per sample / median analyze_batch per sample-draw",
            target=">= 20x cheaper per sample than evaluate",
            notes=f"{BATCH_DRAWS} dispersed draws x {n} samples per call",
        ),
    ]
