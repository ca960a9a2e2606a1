"""Dispersion throughput (issue 14): draws per second of the embedded entry on a Dask
LocalCluster of 1 and of 2 worker processes (the clusters started before timing; the same draws
in both, alternated so both see the same machine load), their ratio (target >= 1.7 on the 2
cores), and a whole 1,000-draw dispersion through the command's path (default 2 workers,
cluster start-up included; target < 2 min). The machine load (os.getloadavg) is recorded with
each entry: the 2 cores are shared with other jobs."""

from __future__ import annotations

import os
import resource
import time

import numpy as np
from run import summarize

from reentry_gms.dispersion.config import load_config
from reentry_gms.dispersion.run import ModelOptions, _model, run_dispersion
from reentry_gms.io.trajectory_file import load_trajectory
from reentry_gms.paths import config_dir, default_trajectory

CONFIG = config_dir() / "dispersions" / "ghame_aero_mass.yaml"


def _load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.1f} {five:.1f} {fifteen:.1f}"


def run(ctx) -> list[dict]:
    from distributed import LocalCluster

    traj = load_trajectory(default_trajectory())
    options = ModelOptions()
    config = load_config(CONFIG, _model(options).vehicle)
    n = 40 if ctx.quick else 120
    reps = 1 if ctx.quick else 3
    rates: dict[int, list[float]] = {1: [], 2: []}
    clusters = {
        k: LocalCluster(
            n_workers=k,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            host="127.0.0.1",
        )
        for k in (1, 2)
    }
    cpu_per_draw: dict[int, list[float]] = {1: [], 2: []}
    load_before = _load()
    try:
        for k, c in clusters.items():  # warm-up: imports and the model in every worker
            run_dispersion(traj, config, 2 * k, chunk_size=1, scheduler=c.scheduler_address)
        for _ in range(reps):
            for k, c in clusters.items():
                cpu0 = _workers_cpu_s(c)
                t0 = time.perf_counter()
                run_dispersion(
                    traj, config, n, seed=1, chunk_size=10, scheduler=c.scheduler_address
                )
                rates[k].append(n / (time.perf_counter() - t0))
                cpu_per_draw[k].append((_workers_cpu_s(c) - cpu0) / n)
    finally:
        for c in clusters.values():
            c.close()
    load_after = _load()
    ratio = float(np.median(rates[2]) / np.median(rates[1]))
    cpu1, cpu2 = (float(np.median(cpu_per_draw[k]) * 1e3) for k in (1, 2))
    entries = [
        summarize(
            rates[1],
            "draws/s",
            "dispersion draws per second, 1 Dask worker",
            notes=f"{n} draws x {len(traj)} samples, chunks of 10; {load_before} -> {load_after}",
        ),
        summarize(
            rates[2],
            "draws/s",
            "dispersion draws per second, 2 Dask workers",
            reference={"name": "1 worker", "median": float(np.median(rates[1]))},
            ratio=ratio,
            ratio_definition="median draws/s on 2 workers / on 1 worker",
            target=">= 1.7x from 1 to 2 workers on the 2 cores (issue 14)",
            worker_cpu_ms_per_draw={"1": cpu1, "2": cpu2},
            notes=(
                f"{load_before} -> {load_after} (cores shared with other jobs); worker CPU "
                f"per draw {cpu1:.1f} ms on 1 worker, {cpu2:.1f} ms on 2 (about equal: the "
                "draws cost the same in parallel; a wall ratio below 2 is then the CPU share "
                "the workers got on the shared cores)"
            ),
        ),
    ]
    if not ctx.quick:
        entries.append(thousand_draws(traj, config))
    return entries


def _process_cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _workers_cpu_s(cluster) -> float:
    """CPU seconds used so far by the cluster's worker processes (summed)."""
    from distributed import Client

    with Client(cluster.scheduler_address) as client:
        return float(sum(client.run(_process_cpu_s).values()))


def _cpu_s() -> float:
    """CPU seconds of this process and of its waited-for children (the LocalCluster's workers
    once the cluster is closed)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def thousand_draws(traj, config) -> dict:
    """The whole 1,000-draw dispersion through the command's path (LocalCluster of 2 workers,
    start-up and shutdown included), wall time with the CPU time it used (this process and the
    workers): on a shared machine the wall time is the load's, the CPU time the run's own."""
    load0 = _load()
    cpu0 = _cpu_s()
    t0 = time.perf_counter()
    run_dispersion(traj, config, 1000, seed=0, chunk_size=25, workers=2)
    elapsed = time.perf_counter() - t0
    cpu = _cpu_s() - cpu0
    return summarize(
        [elapsed],
        "s",
        "dispersion 1000 draws of the embedded entry, LocalCluster 2 workers",
        target="< 120 s (issue 14)",
        cpu_s=cpu,
        notes=(
            f"cluster start-up included, outputs not written; CPU {cpu:.1f} s (client + "
            f"workers: {cpu / 2:.1f} s on 2 free cores); {load0} -> {_load()}"
        ),
    )
