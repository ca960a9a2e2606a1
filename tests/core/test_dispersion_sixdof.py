"""The dispersion on the default model (sixdof): the shipped dispersion file runs through
run_dispersion, and a zero-width dispersion gives the nominal sixdof results exactly."""

from __future__ import annotations

import numpy as np
import pytest

from reentry_gms.dispersion.config import load_config
from reentry_gms.dispersion.run import ModelOptions, run_dispersion
from reentry_gms.io.trajectory_file import Trajectory, load_trajectory
from reentry_gms.paths import config_dir, default_trajectory
from reentry_gms.stability.model import StabilityModel

CONFIG = config_dir() / "dispersions" / "ghame_aero_mass.yaml"
SIXDOF = ModelOptions(model="sixdof")


@pytest.fixture(scope="module")
def short():
    entry = load_trajectory(default_trajectory())
    return Trajectory({k: v[::20].copy() for k, v in entry.data.items()}, entry.reference_length)


@pytest.fixture(scope="module")
def model():
    return StabilityModel.default(model="sixdof")


def test_shipped_dispersion_runs_on_sixdof(short, model):
    cfg = load_config(CONFIG, model.vehicle)
    r = run_dispersion(
        short, cfg, 8, seed=5, chunk_size=4, workers=0, options=SIXDOF, keep_draws=True
    )
    nominal = model.analyze_batch(short)
    assert r.p.shape == (8, len(short.t))
    ok = nominal.valid[0]
    assert ok.sum() > 0.5 * ok.size
    # the draws spread P around the nominal (P is the consistent model's Eq. 4.29 in sixdof too)
    spread = np.nanstd(r.p[:, ok], axis=0)
    assert np.nanmedian(spread) > 0


def test_zero_width_sixdof_dispersion_is_nominal(tmp_path, short, model):
    import yaml

    doc = {
        "parameters": {
            n: {
                "distribution": "normal",
                "kind": "multiplicative",
                "sd": 0.0,
                "truncate_sd": 3,
                "source": "test",
            }
            for n in ("cl_alpha", "cm_q", "cn_beta", "mass", "iyy")
        }
    }
    path = tmp_path / "d.yaml"
    path.write_text(yaml.safe_dump(doc))
    cfg = load_config(path, model.vehicle)
    r = run_dispersion(
        short, cfg, 3, seed=1, chunk_size=3, workers=0, options=SIXDOF, keep_draws=True
    )
    nominal = model.analyze_batch(short)
    np.testing.assert_array_equal(r.p, np.broadcast_to(nominal.p.astype(np.float32), r.p.shape))
