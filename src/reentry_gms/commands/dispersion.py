"""`reentry-gms dispersion TRAJECTORY --config D.yaml --draws N --out DIR`: Monte Carlo
dispersion of the aerodynamic and mass-property uncertainty along an entry.

N seeded draws of the parameters in D.yaml (config/dispersions/; repeat --config to combine
files: independent between files, each change after the previous), each analysed along the whole
trajectory (P of Eq. 4.29, roots, MIL-F-8785C Levels), on Dask distributed: a LocalCluster of
--workers processes by default, or an existing cluster with --scheduler tcp://HOST:PORT
(start one with `dask scheduler` and `dask worker tcp://HOST:PORT --nthreads 1`; docs/dispersion.md
gives the environment that keeps Dask's dashboard sampling off the cores). The results do not
depend on the number of workers or --chunk: draw i uses the random stream (seed, i).

Writes DIR/summary.json (P percentiles 5/50/95 along the entry, the P minimum and its time,
the probability of Level 3 or worse per mode along the entry, the sensitivity ranking),
DIR/draws.parquet (one row per draw), with --keep-draws DIR/p_draws.npy (P per draw and sample,
float32; without it the client keeps per-sample histograms of P, not the draws) and the figures
p_band.png, p_min.png, level3_probability.png. With --gms also the alpha-mode GMS solution of
every draw (Eq. 4.12 on xi, cosine-like: alpha(xi0) = 1, alpha'(xi0) = 0, over the nominal's
valid samples; one compiled loop over the draws): its envelope (5/50/95 % per sample where
valid, the nominal, the number of valid draws) in summary.json's gms_alpha, per draw its valid
fraction and max |alpha| in draws.parquet, DIR/gms_draws.npy and gms_envelope.png.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from reentry_gms.dispersion.config import combine, load_config
from reentry_gms.dispersion.run import ModelOptions, SchedulerUnreachable, _model, run_dispersion
from reentry_gms.dispersion.summary import OUTPUTS, write_outputs
from reentry_gms.errors import InputError
from reentry_gms.io import safe_paths
from reentry_gms.io.trajectory_file import load_trajectory
from reentry_gms.stability.longitudinal import FORCE_SCALES, VARIANTS
from reentry_gms.stability.model import BATCH_MODELS


def add_parser(sub) -> None:
    p = sub.add_parser(
        "dispersion",
        help="Monte Carlo dispersion of aero and mass-property uncertainty (Dask)",
        description=__doc__,
        formatter_class=__import__("argparse").RawDescriptionHelpFormatter,
    )
    p.add_argument("trajectory", type=Path, help="trajectory CSV (reentry-gms format)")
    p.add_argument(
        "--config",
        type=Path,
        required=True,
        action="append",
        help="dispersion YAML; repeat to combine files (independent between files, each "
        "file's change applied after the previous one's; docs/dispersion.md)",
    )
    p.add_argument("--draws", type=int, required=True, help="number of draws N (>= 1)")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--seed", type=int, default=0, help="seed of the random streams (default 0)")
    p.add_argument(
        "--workers",
        type=int,
        default=2,
        help="LocalCluster worker processes (default 2; 0 = run in this process, no Dask)",
    )
    p.add_argument(
        "--scheduler", default=None, help="address of an existing Dask scheduler, tcp://HOST:PORT"
    )
    p.add_argument(
        "--dashboard",
        action="store_true",
        help="the LocalCluster serves Dask's dashboard on a free 127.0.0.1 port (its address is "
        "printed; off by default: its sampling costs CPU the draws need)",
    )
    p.add_argument("--chunk", type=int, default=25, help="draws per task (default 25)")
    p.add_argument(
        "--connect-timeout",
        type=float,
        default=10.0,
        help="seconds to wait for --scheduler to answer (default 10)",
    )
    p.add_argument(
        "--model",
        choices=BATCH_MODELS,
        default="consistent",
        help="stability model: consistent (default), thesis (App. A as printed) or sixdof (the "
        "default of analyze and the advisory; ~10x the cost per draw: docs/stability.md)",
    )
    p.add_argument("--variant", choices=VARIANTS, default="derived", help="second-order variant")
    p.add_argument(
        "--force-scale", choices=FORCE_SCALES, default="thesis_1g", help="App. A qbar S/m"
    )
    p.add_argument("--a6-cm", choices=("deck", "trim"), default="deck", help="Cm in App. A.6")
    p.add_argument("--vehicle", type=Path, default=None, help="vehicle YAML (default GHAME)")
    p.add_argument(
        "--gms",
        action="store_true",
        help="also each draw's alpha-mode GMS solution (cosine-like) and their envelope",
    )
    p.add_argument(
        "--keep-draws",
        action="store_true",
        help="keep every draw's P along the entry (DIR/p_draws.npy, float32, 7.9 MB per 1000 "
        "draws of the embedded entry; exact percentiles); default: per-sample histograms in the "
        "client, percentiles within 0.002",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args) -> int:
    if args.draws < 1:
        raise InputError(f"--draws: must be >= 1, got {args.draws}")
    if args.chunk < 1:
        raise InputError(f"--chunk: must be >= 1, got {args.chunk}")
    if args.workers < 0:
        raise InputError(f"--workers: must be >= 0, got {args.workers}")
    traj = load_trajectory(args.trajectory)
    options = ModelOptions(
        args.model,
        args.variant,
        args.force_scale,
        args.a6_cm,
        str(args.vehicle) if args.vehicle else None,
    )
    try:
        model = _model(options)
    except OSError as exc:
        raise InputError(f"cannot load the stability model: {exc}") from None
    config = combine([load_config(c, model.vehicle) for c in args.config], model.vehicle)
    for name in OUTPUTS:  # before the run: an output that is an input is refused up front
        safe_paths.refuse_same_file(args.out / name, (args.trajectory, *args.config))
    from tqdm import tqdm

    bar = tqdm(total=args.draws, unit="draw", disable=args.no_progress, file=sys.stderr)

    def connected(execution: dict) -> None:
        dash = execution["dashboard"] or "none (the scheduler serves none; --dashboard starts one)"
        bar.write(
            f"Dask: {execution['engine']} at {execution['scheduler_address']}, "
            f"{execution['workers']} workers; dashboard {dash}",
            file=sys.stderr,
        )

    t0 = time.monotonic()
    try:
        result = run_dispersion(
            traj,
            config,
            args.draws,
            seed=args.seed,
            chunk_size=args.chunk,
            workers=args.workers,
            scheduler=args.scheduler,
            options=options,
            gms=args.gms,
            keep_draws=args.keep_draws,
            progress=bar.update,
            connect_timeout=args.connect_timeout,
            dashboard=args.dashboard,
            connected=connected,
        )
    except SchedulerUnreachable as exc:
        bar.close()
        print(f"reentry-gms: error: {exc}", file=sys.stderr)
        return 1
    bar.close()
    elapsed = time.monotonic() - t0
    doc = write_outputs(
        result,
        args.out,
        traj.source,
        elapsed,
        inputs=(args.trajectory, *args.config),
        trajectory_digest=traj.digest(),
    )
    pm = doc["p_min"]
    print(
        f"{result.n_draws} draws in {elapsed:.1f} s ({result.execution['engine']}, "
        f"{result.execution['workers']} workers) -> {args.out}"
    )
    print(
        f"P minimum: median {pm['p50']:.4g}, 5-95 % {pm['p5']:.4g}..{pm['p95']:.4g} "
        f"(nominal {doc['nominal']['p_min']:.4g})"
    )
    print(level3_line(doc["probability_level3_or_worse"]))
    return 0


def level3_line(prob: dict) -> str:
    """'P(Level >= 3) max per mode: short period 1, phugoid 0.25 (varies), ...; overall 1' from
    summary.json's probability_level3_or_worse (a series that is only ever 0 or 1 is not
    marked: it says which draws-independent samples are Level 3, not how likely)."""

    def item(k: str) -> str:
        mark = " (varies)" if prob["informative"][k] else ""
        return f"{k.replace('_', ' ')} {prob['max'][k]:.3g}{mark}"

    modes = [k for k in prob["max"] if k != "overall"]
    return (
        f"P(Level >= 3) max per mode: {', '.join(item(k) for k in modes)}; overall "
        f"{item('overall')[len('overall ') :]}"
    )
