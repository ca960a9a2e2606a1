"""Running the draws: chunks of draws, each analysed along the whole entry by
:meth:`StabilityModel.analyze_batch`, reduced in the worker to what the summary needs.

What a chunk sends back (:class:`ChunkResult`): its draws' parameter values; P along the entry
as float32 (n_chunk, n_samples); per draw the P minimum (float64) and its time, and per mode the
fraction of the entry at Level 3 or worse; per sample and mode the NUMBER of the chunk's draws at
Level 3 or worse (integers: summed in any order, the probability is exact). The client reduces
each chunk as it arrives (:class:`_Gather`): P goes into per-sample histograms
(:mod:`~reentry_gms.dispersion.quantiles`: fixed size whatever the number of draws, percentiles
within 0.002 of the exact ones) and is dropped, so the client does not hold every draw's time
series unless asked: ``keep_draws`` keeps the P table (float32, 7.9 MB per 1,000 draws of the
embedded entry) and the percentiles are then the exact ones. Levels, roots and modal figures of
every draw are not gathered unless ``keep_levels`` (then the per-draw overall Level along the
entry too, int8). With ``gms`` the alpha-mode GMS solution of every draw (Eq. 4.12,
cosine-like: alpha(xi0) = 1, alpha'(xi0) = 0, on xi over the nominal's valid prefix;
``second_order_rows``) as float32 (n_chunk, n_grid), NaN where it is not valid: asking for it is
asking for every draw's solution, so it is kept.

Execution: ``workers == 0`` runs the chunks in this process (the reference); otherwise on Dask
distributed, a ``LocalCluster`` of ``workers`` processes (one thread each) or an existing
scheduler (``scheduler="tcp://host:port"``). A task is one chunk; Dask retries a chunk whose
worker died. Each draw's random numbers depend only on (seed, draw index) and the model is the
same pure function everywhere, so the result does not depend on the number of workers, the chunk
size or the order of completion (tested).

Dask's background work: by default every Dask server samples its event loop every 20 ms (tick),
every worker profiles its task thread every 10 ms and every server polls psutil every 0.5 s, all
for the dashboard, which these clusters do not start. Measured on the 2-core machine, a
LocalCluster of 2 workers idle used 0.18 of a core that way (client process 77 ms/s, each worker
50 ms/s) and 0.05 with ``QUIET_DASK``: the draws' CPU share is what the 1 -> 2 worker scaling
needs. The clusters and clients started here (:func:`local_cluster`, ``_run_dask``) use it; for
workers started by hand, docs/dispersion.md gives the same settings as environment variables.

Memory allocator in the workers: Dask's nanny starts every worker with MALLOC_TRIM_THRESHOLD_ =
65536, which also switches off glibc's dynamic mmap threshold, so every large numpy temporary of
``analyze_batch`` is a fresh mmap (page faults): measured 40-45 ms of CPU per draw against 22 ms
without it. ``run_chunk`` therefore sets the trim and mmap thresholds of its process once
(:func:`allocator_for_arrays`, glibc's mallopt; nothing elsewhere); the memory stays in the
worker between chunks, a few MB per chunk.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from reentry_gms.dispersion.config import DispersionConfig
from reentry_gms.dispersion.quantiles import SampleHistogram
from reentry_gms.dispersion.sampling import draws
from reentry_gms.gms.second_order_solution import second_order_rows
from reentry_gms.io.trajectory_file import Trajectory
from reentry_gms.stability.model import StabilityModel
from reentry_gms.stability.modes import MODE_NAMES

LEVEL_SERIES = (*MODE_NAMES, "overall")
GMS_ICS = (1.0, 0.0)
"""alpha(xi0), alpha'(xi0) of the per-draw GMS solution: the cosine-like case (Sec. 4.3, Fig.
4-5), the same for every draw (the sine-like case's alpha'(xi0) = k_i(xi0) differs per draw)."""


QUIET_DASK = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.admin.tick.interval": "1s",
}
"""Dask settings of the clusters and clients started here (module docstring): no profiler,
psutil every 5 s, the event-loop tick every 1 s."""


class SchedulerUnreachable(RuntimeError):
    """The Dask scheduler given by address did not answer (the CLI: one line, exit 1)."""


@dataclass(frozen=True)
class ModelOptions:
    """The StabilityModel settings of a run (what every worker builds its model from)."""

    model: str = "consistent"
    variant: str = "derived"
    force_scale: str = "thesis_1g"
    a6_cm: str = "deck"
    vehicle_path: str | None = None


@functools.lru_cache(maxsize=4)
def _model(options: ModelOptions) -> StabilityModel:
    """One model per process and settings (fits are precomputed at construction)."""
    return StabilityModel.default(
        model=options.model,
        vehicle_path=options.vehicle_path,
        variant=options.variant,
        force_scale=options.force_scale,
        a6_cm=options.a6_cm,
    )


@dataclass(frozen=True)
class ChunkTask:
    """Draws ``indices`` of ``config`` with ``seed`` on a trajectory (its columns, SI)."""

    config: DispersionConfig
    seed: int
    indices: tuple[int, ...]
    options: ModelOptions
    keep_levels: bool = False
    gms_grid: np.ndarray | None = None  # samples of the GMS solution (bool), None: not asked


@dataclass
class ChunkResult:
    """See the module docstring. Arrays over the chunk's draws (first axis) and/or samples."""

    indices: np.ndarray
    values: np.ndarray
    p: np.ndarray
    p_min: np.ndarray
    p_min_t: np.ndarray
    level3_fraction: dict[str, np.ndarray]
    level3_count: dict[str, np.ndarray]
    valid_count: np.ndarray
    invalid_draw_samples: np.ndarray
    overall_level: np.ndarray | None = None
    gms_y: np.ndarray | None = None
    extra: dict = field(default_factory=dict)


@functools.cache
def allocator_for_arrays() -> bool:
    """glibc: keep freed memory for reuse (trim threshold 256 MiB, mmap threshold 32 MiB, the
    largest allowed) in this process, once; False where there is no glibc mallopt."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    m_trim_threshold, m_mmap_threshold = -1, -3  # malloc.h
    return bool(mallopt(m_trim_threshold, 256 << 20) and mallopt(m_mmap_threshold, 32 << 20))


def gms_grid(valid: np.ndarray) -> np.ndarray:
    """The samples of the per-draw GMS solution: the nominal's valid prefix (bool, n_samples);
    ValueError when it has fewer than 3 samples."""
    ok = np.asarray(valid, dtype=bool)
    stop = ok.size if ok.all() else int(np.argmin(ok))
    if stop < 3:
        raise ValueError("gms: the nominal has fewer than 3 valid samples at the start")
    return np.arange(ok.size) < stop


def gms_alpha(b, grid: np.ndarray) -> np.ndarray:
    """The alpha-mode GMS solution (Eq. 4.12, ``GMS_ICS``) of each draw of the batch analysis b
    on the samples ``grid`` (xi [-]): (n_draws, n_grid) float64, NaN where the solution is not
    valid; a draw whose coefficients are not valid on the whole grid has none (all NaN)."""
    y = np.full((b.n_draws, int(grid.sum())), np.nan)
    ok = b.valid[:, grid].all(axis=1)
    if ok.any():
        w1, w0 = b.omega1[ok][:, grid], b.omega0[ok][:, grid]
        y[ok] = second_order_rows(b.xi[grid], w1, w0, *GMS_ICS).y
    return y


def run_chunk(task: ChunkTask, traj: Trajectory) -> ChunkResult:
    """Analyse one chunk of draws along the whole trajectory and reduce it."""
    allocator_for_arrays()
    model = _model(task.options)
    d = draws(task.config, task.seed, task.indices, np.asarray(traj.data["mach"], dtype=float))
    b = model.analyze_batch(traj, d.perturbation)
    t = b.t
    p_valid = np.where(b.valid, b.p, np.inf)
    i_min = np.argmin(p_valid, axis=1)
    rows = np.arange(len(d.indices))
    any_valid = b.valid.any(axis=1)
    n_valid = np.maximum(b.valid.sum(axis=1), 1)
    frac, count = {}, {}
    for name in LEVEL_SERIES:
        l3 = b.level3_or_worse(name)
        frac[name] = l3.sum(axis=1) / n_valid
        count[name] = l3.sum(axis=0).astype(np.int64)
    return ChunkResult(
        indices=d.indices,
        values=d.values,
        p=b.p.astype(np.float32),
        p_min=np.where(any_valid, b.p[rows, i_min], np.nan),
        p_min_t=np.where(any_valid, t[i_min], np.nan),
        level3_fraction=frac,
        level3_count=count,
        valid_count=b.valid.sum(axis=0).astype(np.int64),
        invalid_draw_samples=(~b.valid).sum(axis=1).astype(np.int64),
        overall_level=b.overall_level.copy() if task.keep_levels else None,
        gms_y=None if task.gms_grid is None else gms_alpha(b, task.gms_grid).astype(np.float32),
    )


@dataclass
class DispersionResult:
    """All draws, in draw-index order: see ChunkResult; counts summed over the chunks. p_hist:
    the per-sample histograms of P; p: the P table (n_draws, n_samples) float32 only when it was
    kept (``keep_draws``), else None."""

    config: DispersionConfig
    seed: int
    t: np.ndarray
    xi: np.ndarray
    mach: np.ndarray
    indices: np.ndarray
    values: np.ndarray
    p_hist: SampleHistogram
    p: np.ndarray | None
    p_min: np.ndarray
    p_min_t: np.ndarray
    level3_fraction: dict[str, np.ndarray]
    level3_count: dict[str, np.ndarray]
    valid_count: np.ndarray
    invalid_draw_samples: np.ndarray
    overall_level: np.ndarray | None
    nominal_p: np.ndarray
    nominal_level3: dict[str, np.ndarray]
    execution: dict
    gms_grid: np.ndarray | None = None
    gms_y: np.ndarray | None = None
    nominal_gms: np.ndarray | None = None

    @property
    def n_draws(self) -> int:
        return len(self.indices)


def chunks(n_draws: int, chunk_size: int) -> list[tuple[int, ...]]:
    if n_draws < 1:
        raise ValueError(f"draws: must be >= 1, got {n_draws}")
    if chunk_size < 1:
        raise ValueError(f"chunk size: must be >= 1, got {chunk_size}")
    return [tuple(range(a, min(a + chunk_size, n_draws))) for a in range(0, n_draws, chunk_size)]


class _Gather:
    """The client's reduction of the chunks as they arrive, in any order (module docstring):
    per-draw rows written at the draws' indices, counts summed, P binned (kept if asked)."""

    def __init__(self, n_draws: int, n_samples: int, keep_draws: bool):
        self.n_draws, self.keep_draws = n_draws, keep_draws
        self.seen = np.zeros(n_draws, dtype=bool)
        self.hist = SampleHistogram.empty(n_samples)
        self.rows: dict[str, np.ndarray] = {}
        self.sums: dict[str, np.ndarray] = {}

    def _row(self, key: str, idx: np.ndarray, value: np.ndarray) -> None:
        if key not in self.rows:
            self.rows[key] = np.empty((self.n_draws, *value.shape[1:]), dtype=value.dtype)
        self.rows[key][idx] = value

    def _sum(self, key: str, value: np.ndarray) -> None:
        self.sums[key] = self.sums[key] + value if key in self.sums else value.copy()

    def add(self, part: ChunkResult) -> None:
        idx = np.asarray(part.indices)
        if self.seen[idx].any():
            raise RuntimeError("dispersion: a chunk's draws arrived twice")
        self.seen[idx] = True
        self.hist.add(part.p)
        per_draw = {
            "values": part.values,
            "p_min": part.p_min,
            "p_min_t": part.p_min_t,
            "invalid_draw_samples": part.invalid_draw_samples,
            **{f"level3_fraction.{k}": v for k, v in part.level3_fraction.items()},
        }
        if self.keep_draws:
            per_draw["p"] = part.p
        if part.overall_level is not None:
            per_draw["overall_level"] = part.overall_level
        if part.gms_y is not None:
            per_draw["gms_y"] = part.gms_y
        for key, value in per_draw.items():
            self._row(key, idx, value)
        self._sum("valid_count", part.valid_count)
        for k, v in part.level3_count.items():
            self._sum(f"level3_count.{k}", v)

    def result(self) -> dict:
        if not self.seen.all():
            missing = int((~self.seen).sum())
            raise RuntimeError(f"dispersion: {missing} draws missing from the gathered chunks")
        r, c = self.rows, self.sums
        return {
            "indices": np.arange(self.n_draws),
            "values": r["values"],
            "p_hist": self.hist,
            "p": r.get("p"),
            "p_min": r["p_min"],
            "p_min_t": r["p_min_t"],
            "level3_fraction": {k: r[f"level3_fraction.{k}"] for k in LEVEL_SERIES},
            "level3_count": {k: c[f"level3_count.{k}"] for k in LEVEL_SERIES},
            "valid_count": c["valid_count"],
            "invalid_draw_samples": r["invalid_draw_samples"],
            "overall_level": r.get("overall_level"),
            "gms_y": r.get("gms_y"),
        }


def run_dispersion(
    traj: Trajectory,
    config: DispersionConfig,
    n_draws: int,
    *,
    seed: int = 0,
    chunk_size: int = 25,
    workers: int = 2,
    scheduler: str | None = None,
    options: ModelOptions | None = None,
    keep_levels: bool = False,
    keep_draws: bool = False,
    gms: bool = False,
    progress: Callable[[int], None] | None = None,
    connect_timeout: float = 10.0,
    dashboard: bool = False,
    connected: Callable[[dict], None] | None = None,
) -> DispersionResult:
    """N draws along the whole trajectory; see the module docstring for where they run.

    keep_draws: keep every draw's P along the entry (``DispersionResult.p``; exact percentiles).
    gms: also the alpha-mode GMS solution of every draw (module docstring).
    progress(n): called with the number of draws of each finished chunk.
    dashboard: the LocalCluster serves Dask's dashboard on a free 127.0.0.1 port.
    connected(execution): called once the cluster answers, with its scheduler and dashboard
    addresses (``dashboard`` None when the scheduler serves none)."""
    options = options or ModelOptions()
    m = _model(options)
    nominal = m.analyze_batch(traj)
    grid = gms_grid(nominal.valid[0]) if gms else None
    tasks = [
        ChunkTask(config, int(seed), c, options, keep_levels, grid)
        for c in chunks(n_draws, chunk_size)
    ]
    gather = _Gather(n_draws, len(traj), keep_draws)

    def done(part: ChunkResult) -> None:
        gather.add(part)
        if progress:
            progress(len(part.indices))

    if scheduler is None and workers == 0:
        for task in tasks:
            done(run_chunk(task, traj))
        execution = {"engine": "in-process", "workers": 0}
    else:
        execution = _run_dask(
            tasks, traj, workers, scheduler, done, connect_timeout, dashboard, connected
        )
    settings = {"model": m.model_name, "variant": m.variant, "force_scale": m.force_scale}
    settings.update(a6_cm=m.a6_cm, aero=m.aero_method, vehicle=options.vehicle_path or "GHAME")
    execution.update(chunk_size=chunk_size, tasks=len(tasks), model=settings)
    return DispersionResult(
        config=config,
        seed=int(seed),
        t=np.asarray(traj.data["t"], dtype=float),
        xi=np.asarray(traj.data["xi"], dtype=float),
        mach=np.asarray(traj.data["mach"], dtype=float),
        nominal_p=nominal.p[0],
        nominal_level3={k: nominal.level3_or_worse(k)[0] for k in LEVEL_SERIES},
        execution=execution,
        gms_grid=grid,
        nominal_gms=None if grid is None else gms_alpha(nominal, grid)[0],
        **gather.result(),
    )


def local_cluster(workers: int, dashboard: bool = False):
    """A Dask LocalCluster of ``workers`` processes of one thread each on 127.0.0.1, with
    ``QUIET_DASK`` (its nannies pass it on to the worker processes); no dashboard unless asked
    (then on a free 127.0.0.1 port)."""
    import dask
    from distributed import LocalCluster

    with dask.config.set(QUIET_DASK):
        return LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address="127.0.0.1:0" if dashboard else None,
            host="127.0.0.1",
        )


def _dashboard_url(client) -> str | None:
    """The dashboard the client's scheduler serves, or None. The scheduler's ``services`` name a
    dashboard port even when it runs none (``dask scheduler --no-dashboard`` keeps its HTTP
    server for /health and answers 404 on /status), so the page itself is asked."""
    import urllib.error
    import urllib.request

    port = client.scheduler_info(n_workers=0).get("services", {}).get("dashboard")
    if port is None:
        return None
    host = client.scheduler.address.split("://", 1)[-1].rsplit(":", 1)[0]
    url = f"http://{host}:{port}/status"
    try:
        # a 404 (no dashboard) answers at once; the page itself can take seconds on a busy host
        with urllib.request.urlopen(url, timeout=15) as page:
            return url if page.status == 200 else None
    except (urllib.error.URLError, OSError):
        return None


def _run_dask(
    tasks, traj, workers, scheduler, done, connect_timeout, dashboard=False, connected=None
) -> dict:
    """The tasks on Dask; done(part) for each chunk as it finishes; the execution record."""
    import dask
    from distributed import Client, as_completed

    cluster = None
    with dask.config.set(QUIET_DASK):
        try:
            if scheduler is None:
                cluster = local_cluster(workers, dashboard)
                client = Client(cluster)
            else:
                try:
                    client = Client(scheduler, timeout=connect_timeout)
                except (OSError, TimeoutError) as exc:
                    raise SchedulerUnreachable(
                        f"cannot reach the Dask scheduler at {scheduler}: "
                        f"{type(exc).__name__}: {exc}"
                    ) from None
            with client:
                n_workers = len(client.scheduler_info(n_workers=-1)["workers"])
                engine = "dask LocalCluster" if scheduler is None else f"dask scheduler {scheduler}"
                execution = {
                    "engine": engine,
                    "workers": n_workers,
                    "scheduler_address": client.scheduler.address,
                    "dashboard": _dashboard_url(client),
                }
                if connected:
                    connected(execution)
                traj_f = client.scatter(traj, broadcast=True)
                futures = client.map(run_chunk, tasks, traj=traj_f, pure=False)
                for fut in as_completed(futures):
                    done(fut.result())
                    fut.release()  # the chunk is reduced: the cluster need not keep it
            return execution
        finally:
            if cluster is not None:
                cluster.close()
