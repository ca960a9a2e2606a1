"""Percentiles of P from per-sample histograms (dispersion.quantiles): within one bin of numpy's
exact percentiles, the same whatever the order or grouping of the chunks, NaN where an order
statistic is outside the range; and in a dispersion, against the kept P table."""

from __future__ import annotations

import numpy as np
import pytest

from reentry_gms.dispersion.config import load_config
from reentry_gms.dispersion.quantiles import BIN_WIDTH, SampleHistogram
from reentry_gms.dispersion.run import run_dispersion
from reentry_gms.dispersion.summary import _percentiles, p_percentiles
from reentry_gms.io.trajectory_file import Trajectory, load_trajectory
from reentry_gms.paths import config_dir, default_trajectory
from reentry_gms.stability.model import StabilityModel

QS = (5.0, 50.0, 95.0)


def _values(rng, n_draws=500, n_samples=40):
    v = rng.normal(0.6, 0.3, (n_draws, n_samples))
    v[:, 3] = 0.25  # every draw equal
    v[rng.random(v.shape) < 0.05] = np.nan  # invalid samples
    v[:, 5] = np.nan  # no valid draw
    v[1:, 6] = np.nan  # one valid draw
    return v


def test_histogram_percentiles_are_within_one_bin_of_the_exact_ones():
    v = _values(np.random.default_rng(1))
    h = SampleHistogram.empty(v.shape[1])
    h.add(v)
    got, exact = h.percentiles(QS), _percentiles(v)
    for q in QS:
        assert np.array_equal(np.isnan(got[q]), np.isnan(exact[q])), q
        ok = ~np.isnan(exact[q])
        assert np.max(np.abs(got[q][ok] - exact[q][ok])) < BIN_WIDTH, q
        assert np.max(np.abs(got[q][ok] - exact[q][ok])) > 0  # not the exact values by chance
    assert np.isnan(got[50.0][5]) and np.isnan(got[50.0][6])  # fewer than 2 valid draws
    assert np.array_equal(h.n, np.isfinite(v).sum(axis=0))


def test_histograms_do_not_depend_on_how_the_draws_are_chunked():
    v = _values(np.random.default_rng(2))
    one, parts = SampleHistogram.empty(v.shape[1]), SampleHistogram.empty(v.shape[1])
    one.add(v)
    order = np.random.default_rng(3).permutation(v.shape[0])
    for idx in np.array_split(order, 17):
        parts.add(v[idx])
    assert np.array_equal(one.counts, parts.counts)
    for q, band in one.percentiles(QS).items():
        assert np.array_equal(band, parts.percentiles(QS)[q], equal_nan=True)


def test_out_of_range_values_are_counted_and_their_percentiles_are_nan():
    v = np.column_stack([np.linspace(-3.0, 1.0, 101), np.linspace(0.0, 5.0, 101)])
    h = SampleHistogram.empty(2)
    h.add(v)
    assert h.below.tolist() == [25, 0] and h.above.tolist() == [0, 21]  # 4.0 is above
    pct = h.percentiles(QS)
    assert np.isnan(pct[5.0][0]) and np.isnan(pct[95.0][1])  # order statistics outside
    assert abs(pct[95.0][0] - np.percentile(v[:, 0], 95)) < BIN_WIDTH
    assert abs(pct[50.0][1] - np.percentile(v[:, 1], 50)) < BIN_WIDTH


@pytest.fixture(scope="module")
def result():
    model = StabilityModel.default()
    entry = load_trajectory(default_trajectory())
    short = Trajectory({k: v[::10].copy() for k, v in entry.data.items()}, entry.reference_length)
    cfg = load_config(config_dir() / "dispersions" / "ghame_aero_mass.yaml", model.vehicle)
    return run_dispersion(short, cfg, 120, seed=5, chunk_size=40, workers=0, keep_draws=True)


def test_a_dispersions_histogram_percentiles_match_the_kept_draws(result):
    exact = p_percentiles(result)  # from the kept P table
    got = result.p_hist.percentiles(QS)
    for q in QS:
        ok = np.isfinite(exact[q])
        assert ok.sum() > 150 and np.array_equal(np.isfinite(got[q]), ok)
        assert np.max(np.abs(got[q][ok] - exact[q][ok])) < BIN_WIDTH, q
    assert result.p_hist.below.sum() == 0 and result.p_hist.above.sum() == 0
