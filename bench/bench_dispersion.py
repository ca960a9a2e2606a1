"""Dispersion throughput: draws per second of the embedded entry on a Dask
LocalCluster of 1 and of 2 worker processes (``local_cluster``, as the command starts them; the
clusters started before timing), their ratio (target >= 1.7 on the 2 cores), and beside them the
peer: the same chunks on a plain process pool of 1 and 2 processes (concurrent.futures, no
scheduler), whose ratio is what two processes get from this shared machine at that moment. The
four are alternated, the same draws in each, so all see the same load. Then a whole 1,000-draw
dispersion through the command's path (default 2 workers, cluster start-up included; target
< 2 min). The machine load (os.getloadavg) is recorded with each entry."""

from __future__ import annotations

import os
import resource
import time

import numpy as np
from run import summarize

from reentry_gms.dispersion.config import load_config
from reentry_gms.dispersion.run import (
    ChunkTask,
    ModelOptions,
    _model,
    chunks,
    local_cluster,
    run_chunk,
    run_dispersion,
)
from reentry_gms.io.trajectory_file import load_trajectory
from reentry_gms.paths import config_dir, default_trajectory

CONFIG = config_dir() / "dispersions" / "ghame_aero_mass.yaml"


def _load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.1f} {five:.1f} {fifteen:.1f}"


def run(ctx) -> list[dict]:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    traj = load_trajectory(default_trajectory())
    options = ModelOptions()
    config = load_config(CONFIG, _model(options).vehicle)
    n = 40 if ctx.quick else 240
    reps = 1 if ctx.quick else 3
    tasks = [ChunkTask(config, 1, c, options) for c in chunks(n, 10)]
    warm = [ChunkTask(config, 1, (i,), options) for i in range(4)]
    rates: dict[str, list[float]] = {"dask1": [], "dask2": [], "pool1": [], "pool2": []}
    cpu_per_draw: dict[int, list[float]] = {1: [], 2: []}
    forkserver = multiprocessing.get_context("forkserver")  # the clusters' threads: no fork
    pools = {k: ProcessPoolExecutor(k, mp_context=forkserver) for k in (1, 2)}
    clusters = {k: local_cluster(k) for k in (1, 2)}
    load_before = _load()
    try:
        for k in (1, 2):  # warm-up: imports and the model in every process
            list(pools[k].map(run_chunk, warm, [traj] * len(warm)))
            run_dispersion(
                traj, config, 2 * k, chunk_size=1, scheduler=clusters[k].scheduler_address
            )
        for _ in range(reps):
            for k in (1, 2):
                t0 = time.perf_counter()
                list(pools[k].map(run_chunk, tasks, [traj] * len(tasks)))
                rates[f"pool{k}"].append(n / (time.perf_counter() - t0))
                cpu0 = _workers_cpu_s(clusters[k])
                t0 = time.perf_counter()
                run_dispersion(
                    traj, config, n, seed=1, chunk_size=10, scheduler=clusters[k].scheduler_address
                )
                rates[f"dask{k}"].append(n / (time.perf_counter() - t0))
                cpu_per_draw[k].append((_workers_cpu_s(clusters[k]) - cpu0) / n)
    finally:
        for c in clusters.values():
            c.close()
        for pool in pools.values():
            pool.shutdown()
    load_after = _load()
    med = {k: float(np.median(v)) for k, v in rates.items()}
    ratio, pool_ratio = med["dask2"] / med["dask1"], med["pool2"] / med["pool1"]
    cpu1, cpu2 = (float(np.median(cpu_per_draw[k]) * 1e3) for k in (1, 2))
    loads = f"{load_before} -> {load_after}"
    entries = [
        summarize(
            rates["dask1"],
            "draws/s",
            "dispersion draws per second, 1 Dask worker",
            reference={"name": "1-process pool", "median": med["pool1"]},
            ratio=med["dask1"] / med["pool1"],
            ratio_definition="median draws/s on 1 Dask worker / on a 1-process pool",
            notes=f"{n} draws x {len(traj)} samples, chunks of 10; {loads}",
        ),
        summarize(
            rates["dask2"],
            "draws/s",
            "dispersion draws per second, 2 Dask workers",
            reference={"name": "1 Dask worker", "median": med["dask1"]},
            ratio=ratio,
            ratio_definition="median draws/s on 2 workers / on 1 worker",
            target=">= 1.7x from 1 to 2 workers on the 2 cores",
            peer={
                "name": "process pool, 2 / 1 processes (the machine's share at that moment)",
                "ratio": pool_ratio,
                "median_draws_per_s": {"1": med["pool1"], "2": med["pool2"]},
            },
            worker_cpu_ms_per_draw={"1": cpu1, "2": cpu2},
            notes=(
                f"{loads} (cores shared with other jobs); plain process pool {pool_ratio:.2f}x "
                f"from 1 to 2 processes in the same run; worker CPU per draw {cpu1:.1f} ms on 1 "
                f"worker, {cpu2:.1f} ms on 2"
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
        target="< 120 s",
        cpu_s=cpu,
        notes=(
            f"cluster start-up included, outputs not written; CPU {cpu:.1f} s (client + "
            f"workers: {cpu / 2:.1f} s on 2 free cores); {load0} -> {_load()}"
        ),
    )
