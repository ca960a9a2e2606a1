"""What a dispersion says: P percentiles along the entry, the distribution of the P minimum and
its time, the probability of Level 3 or worse per mode along the entry, a global sensitivity
ranking; written as summary.json, draws.parquet (one row per draw) and figures.

Sensitivity: Spearman rank correlation of each parameter with each output over the same Monte
Carlo draws, and the partial rank correlation (PRCC: the rank correlation after removing the
linear effect of the other parameters' ranks), with a 95 % significance bound 1.96/sqrt(N - 3).
Why rank correlations and not Sobol indices: they come free from the plain Monte Carlo sample
(Sobol needs a Saltelli design of N (2k + 2) runs and gives nothing for correlated inputs, which
the dispersion files allow), they are robust to the skewed, bounded outputs here (fractions of
the entry at Level 3), and PRCC separates parameters that the file correlates. They measure
monotone association only; a non-monotone effect would be missed (none is expected from factors
on the coefficients of these closed-form criteria; P is linear in CL_alpha, CD and Cm_alpha).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from scipy.stats import rankdata

from reentry_gms.dispersion.run import LEVEL_SERIES, DispersionResult
from reentry_gms.io import safe_paths

PERCENTILES = (5.0, 50.0, 95.0)


def p_percentiles(result: DispersionResult) -> dict[float, np.ndarray]:
    """Per-sample percentiles of P over the valid draws (numpy's default linear method; nan
    where fewer than 2 draws are valid): exact from the P table when it was kept, else from the
    per-sample histograms (within one bin, 0.002; dispersion.quantiles)."""
    if result.p is not None:
        return _percentiles(result.p)
    return result.p_hist.percentiles(PERCENTILES)


def percentile_method(result: DispersionResult) -> dict:
    """How p_percentiles were computed (summary.json ``p_percentiles.method``)."""
    h = result.p_hist
    if result.p is not None:
        return {"name": "exact (every draw's P kept, float32)", "error_bound": 6e-8}
    return {
        "name": "per-sample histogram",
        "bin_width": h.width,
        "range": [h.lo, h.lo + h.n_bins * h.width],
        "error_bound": h.width,
        "values_below_range": int(h.below.sum()),
        "values_above_range": int(h.above.sum()),
    }


def gms_percentiles(result: DispersionResult) -> dict[float, np.ndarray]:
    """Per-sample percentiles of the draws' alpha-mode GMS solutions (their envelope) where they
    are valid, as :func:`p_percentiles`; on the samples ``result.gms_grid``."""
    return _percentiles(result.gms_y)


def _percentiles(values: np.ndarray) -> dict[float, np.ndarray]:
    s = np.sort(values.astype(np.float64), axis=0)  # nan last
    n = np.isfinite(s).sum(axis=0)
    cols = np.arange(s.shape[1])
    out = {}
    for q in PERCENTILES:
        pos = q / 100.0 * np.maximum(n - 1, 0)
        lo = np.floor(pos).astype(np.int64)
        hi = np.minimum(lo + 1, np.maximum(n - 1, 0))
        a, b = s[lo, cols], s[hi, cols]
        out[q] = np.where(n >= 2, a + (b - a) * (pos - lo), np.nan)
    return out


def probability_level3(result: DispersionResult) -> dict[str, np.ndarray]:
    """Per mode (and overall), per sample: fraction of the draws at Level 3 or worse.
    summary.json's ``informative`` says per series whether it lies strictly between 0 and 1
    anywhere: the overall Level is the worst mode's, so with a mode at Level 3 or worse in every
    draw the overall series is 0 (not assessed) or 1 and only the per-mode series inform."""
    return {k: result.level3_count[k] / result.n_draws for k in LEVEL_SERIES}


def _ranks(x: np.ndarray) -> np.ndarray:
    return rankdata(x, axis=0)


def rank_correlations(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(Spearman, PRCC) of each column of x (n, k) with y (n,); nan for a constant column."""
    n, k = x.shape
    ok = np.isfinite(y)
    rx, ry = _ranks(x[ok]), _ranks(y[ok])
    spearman = np.full(k, np.nan)
    prcc = np.full(k, np.nan)
    if ok.sum() < k + 3 or np.ptp(ry) == 0:
        return spearman, prcc
    for j in range(k):
        if np.ptp(rx[:, j]) > 0:
            spearman[j] = np.corrcoef(rx[:, j], ry)[0, 1]
        others = np.column_stack([np.ones(len(ry)), np.delete(rx, j, axis=1)])
        res_x = rx[:, j] - others @ np.linalg.lstsq(others, rx[:, j], rcond=None)[0]
        res_y = ry - others @ np.linalg.lstsq(others, ry, rcond=None)[0]
        if np.std(res_x) > 0 and np.std(res_y) > 0:
            prcc[j] = np.corrcoef(res_x, res_y)[0, 1]
    return spearman, prcc


def outputs(result: DispersionResult) -> dict[str, np.ndarray]:
    """The per-draw outputs the sensitivity ranks (name -> (n_draws,))."""
    out = {"p_min": result.p_min, "p_min_t_s": result.p_min_t}
    for k in LEVEL_SERIES:
        out[f"level3_fraction_{k}"] = result.level3_fraction[k]
    return out


def sensitivity(result: DispersionResult) -> dict:
    """Per output: parameters ranked by |PRCC| with Spearman, PRCC and significance."""
    names = result.config.names
    bound = 1.96 / math.sqrt(max(result.n_draws - 3, 1))
    doc = {}
    for out_name, y in outputs(result).items():
        sp, pr = rank_correlations(result.values, y)
        order = sorted(range(len(names)), key=lambda j: -abs(pr[j]) if np.isfinite(pr[j]) else 1)
        doc[out_name] = [
            {
                "parameter": names[j],
                "spearman": _f(sp[j]),
                "prcc": _f(pr[j]),
                "significant": bool(np.isfinite(pr[j]) and abs(pr[j]) > bound),
            }
            for j in order
        ]
    return {"method": "Spearman and partial rank correlation (PRCC)", "bound_95": bound, **doc}


def _f(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _stats(x: np.ndarray) -> dict:
    x = x[np.isfinite(x)]
    if not x.size:
        return {"n": 0}
    q = np.percentile(x, [0, 5, 50, 95, 100])
    return {
        "n": int(x.size),
        "mean": float(x.mean()),
        "sd": float(x.std(ddof=1)) if x.size > 1 else 0.0,
        "min": float(q[0]),
        "p5": float(q[1]),
        "p50": float(q[2]),
        "p95": float(q[3]),
        "max": float(q[4]),
    }


def summary(
    result: DispersionResult, trajectory_source: str, elapsed_s: float, trajectory_digest: str = ""
) -> dict:
    """summary.json content (SI; times in s); trajectory_digest: Trajectory.digest() of the
    trajectory dispersed (the cockpit checks its plan against it)."""
    pct = p_percentiles(result)
    prob = probability_level3(result)
    t = result.t
    nominal_min = int(np.nanargmin(result.nominal_p))
    return {
        "trajectory": trajectory_source,
        "trajectory_digest": trajectory_digest,
        "config": result.config.source,
        "description": result.config.description,
        "draws": result.n_draws,
        "seed": result.seed,
        "elapsed_s": elapsed_s,
        "execution": result.execution,
        "model": result.execution.get("model", {}),
        "parameters": [
            {
                "name": p.key,
                "parameter": p.name,
                "distribution": p.distribution,
                "kind": p.kind,
                "mean": p.mean,
                "sd" if p.distribution == "normal" else "half_width": p.width,
                "truncate_sd": p.truncate_sd,
                "scale_vs_mach": p.scale_vs_mach,
                "source": p.source,
                "sampled": _stats(result.values[:, j]),
            }
            for j, p in enumerate(result.config.parameters)
        ],
        "correlations": list(result.config.correlation_sources),
        "samples": int(t.size),
        "invalid_draw_samples": int(result.invalid_draw_samples.sum()),
        "nominal": {
            "p_min": float(result.nominal_p[nominal_min]),
            "p_min_t_s": float(t[nominal_min]),
        },
        "p_min": _stats(result.p_min),
        "p_min_t_s": _stats(result.p_min_t),
        "p_percentiles": {
            "t_s": t.tolist(),
            **{f"p{int(q)}": [_f(v) for v in pct[q]] for q in PERCENTILES},
            "band_width_max": _f(np.nanmax(pct[95.0] - pct[5.0])),
            "method": percentile_method(result),
        },
        "probability_level3_or_worse": {
            "t_s": t.tolist(),
            **{k: prob[k].tolist() for k in LEVEL_SERIES},
            "max": {k: float(prob[k].max()) for k in LEVEL_SERIES},
            "informative": {k: bool(np.any((prob[k] > 0) & (prob[k] < 1))) for k in LEVEL_SERIES},
            "nominal_fraction": {k: float(result.nominal_level3[k].mean()) for k in LEVEL_SERIES},
        },
        "level3_fraction_per_draw": {k: _stats(result.level3_fraction[k]) for k in LEVEL_SERIES},
        "sensitivity": sensitivity(result),
        **({} if result.gms_y is None else {"gms_alpha": gms_summary(result)}),
    }


def gms_summary(result: DispersionResult) -> dict:
    """summary.json's ``gms_alpha``: the envelope of the draws' alpha-mode GMS solutions."""
    g = result.gms_grid
    pct = gms_percentiles(result)
    return {
        "equation": "Eq. 4.8 on xi, GMS solution Eq. 4.12 (second_order_rows)",
        "initial_conditions": {"alpha": 1.0, "dalpha_dxi": 0.0},
        "t_s": result.t[g].tolist(),
        "xi": result.xi[g].tolist(),
        **{f"p{int(q)}": [_f(v) for v in pct[q]] for q in PERCENTILES},
        "valid_draws": np.isfinite(result.gms_y).sum(axis=0).tolist(),
        "nominal": [_f(v) for v in result.nominal_gms],
        "units": "alpha relative to its initial perturbation [-]",
    }


def write_parquet(result: DispersionResult, path: Path) -> None:
    """One row per draw: index, each parameter's x, P minimum and its time, per mode the
    fraction of the entry at Level 3 or worse, invalid samples."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    cols = {"draw": pa.array(result.indices, pa.int64())}
    for j, name in enumerate(result.config.names):
        cols[f"x_{name}"] = pa.array(result.values[:, j])
    cols["p_min"] = pa.array(result.p_min)
    cols["p_min_t_s"] = pa.array(result.p_min_t)
    for k in LEVEL_SERIES:
        cols[f"level3_fraction_{k}"] = pa.array(result.level3_fraction[k])
    cols["invalid_samples"] = pa.array(result.invalid_draw_samples, pa.int64())
    if result.gms_y is not None:
        ok = np.isfinite(result.gms_y)
        cols["gms_valid_fraction"] = pa.array(ok.mean(axis=1))
        absy = np.where(ok, np.abs(result.gms_y.astype(np.float64)), -np.inf).max(axis=1)
        cols["gms_max_abs"] = pa.array(np.where(ok.any(axis=1), absy, np.nan))
    meta = {
        b"config": result.config.source.encode(),
        b"seed": str(result.seed).encode(),
        b"units": b"x_*: the parameter's draw (factor - 1 or offset, SI); p_min [-]; t [s]",
    }
    with safe_paths.open_output(path, "wb", root=path.parent) as f:
        pq.write_table(pa.table(cols).replace_schema_metadata(meta), f)


def figures(result: DispersionResult, out: Path) -> list[Path]:
    """p_band.png (P percentiles and nominal vs time), p_min.png (histograms of the P minimum
    and its time), level3_probability.png (per mode vs time)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = result.t
    pct = p_percentiles(result)
    paths = [
        _band_figure(
            t,
            pct,
            result.nominal_p,
            ("tab:blue", 1.5, 0.8),
            "stability parameter P (Eq. 4.29) [-]",
            f"P along the entry, {result.n_draws} draws",
            out / "p_band.png",
        )
    ]
    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    axs[0].hist(result.p_min[np.isfinite(result.p_min)], bins=40, color="tab:blue")
    axs[0].set_xlabel("P minimum over the entry [-]")
    axs[0].set_ylabel("draws")
    axs[1].hist(result.p_min_t[np.isfinite(result.p_min_t)], bins=40, color="tab:orange")
    axs[1].set_xlabel("time of the P minimum [s]")
    axs[1].set_ylabel("draws")
    fig.suptitle("Distribution of the P minimum")
    paths.append(_save(fig, out / "p_min.png"))
    prob = probability_level3(result)
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for k in LEVEL_SERIES:
        ax.plot(t, prob[k], label=k.replace("_", " "), lw=2.0 if k == "overall" else 1.2)
    ax.set_xlabel("mission time t [s]")
    ax.set_ylabel("probability of Level 3 or worse [-]")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    paths.append(_save(fig, out / "level3_probability.png"))
    if result.gms_y is not None:
        fig_path = _band_figure(
            t[result.gms_grid],
            gms_percentiles(result),
            result.nominal_gms,
            ("tab:green", 0.8, 0.6),
            "alpha / alpha(0), GMS (Eq. 4.12) [-]",
            f"Alpha-mode GMS solutions, cosine-like, {result.n_draws} draws",
            out / "gms_envelope.png",
        )
        paths.append(fig_path)
    return paths


def _band_figure(t, pct, nominal, style, ylabel: str, title: str, path: Path) -> Path:
    """A 5-95 % band with its median and the nominal vs mission time; style = (colour, median
    line width, nominal line width)."""
    import matplotlib.pyplot as plt

    color, lw_median, lw_nominal = style
    fig, ax = plt.subplots(figsize=(9, 4.5))
    ax.fill_between(t, pct[5.0], pct[95.0], color=color, alpha=0.3, label="5-95 %")
    ax.plot(t, pct[50.0], color=color, lw=lw_median, label="median")
    ax.plot(t, nominal, color="k", lw=lw_nominal, ls="--", label="nominal")
    ax.set_xlabel("mission time t [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend()
    ax.grid(alpha=0.3)
    return _save(fig, path)


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    with safe_paths.open_output(path, "wb", root=path.parent) as f:
        fig.savefig(f, dpi=110, format="png")

    plt.close(fig)
    return path


OUTPUTS = (
    "summary.json",
    "draws.parquet",
    "p_draws.npy",
    "p_band.png",
    "p_min.png",
    "level3_probability.png",
    "gms_draws.npy",
    "gms_envelope.png",
)
"""Every file write_outputs may write (p_draws.npy with ``--keep-draws``, the last two with
``--gms``)."""


def write_outputs(
    result: DispersionResult,
    out: Path,
    trajectory_source: str,
    elapsed_s: float,
    inputs=(),
    trajectory_digest: str = "",
) -> dict:
    """summary.json, draws.parquet, p_draws.npy (P per draw, float32) if kept, with --gms
    gms_draws.npy (the GMS solution per draw, float32) and the figures, through
    safe_paths (no link below ``out`` followed; an output that is one of ``inputs`` refused)."""
    for name in OUTPUTS:
        safe_paths.refuse_same_file(out / name, inputs)
    safe_paths.make_dirs(out)
    doc = summary(result, trajectory_source, elapsed_s, trajectory_digest)
    safe_paths.write_text(
        out / "summary.json", json.dumps(doc, indent=1, allow_nan=False), root=out
    )
    write_parquet(result, out / "draws.parquet")
    if result.p is not None:
        with safe_paths.open_output(out / "p_draws.npy", "wb", root=out) as f:
            np.save(f, result.p)
    if result.gms_y is not None:
        with safe_paths.open_output(out / "gms_draws.npy", "wb", root=out) as f:
            np.save(f, result.gms_y)
    figures(result, out)
    return doc
