"""config/dispersions/ghame_aero_band.yaml: the high-alpha aero extension's band as a dispersion
input (reentry_gms.dispersion.aero_band): it is what the generator gives for the current model, it
never narrows the band along the entry, and a dispersion with it runs."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from reentry_gms.dispersion.aero_band import OUT, band_along, band_document
from reentry_gms.dispersion.config import load_config
from reentry_gms.dispersion.run import run_dispersion
from reentry_gms.dispersion.summary import p_percentiles
from reentry_gms.io.trajectory_file import Trajectory, load_trajectory
from reentry_gms.paths import default_trajectory
from reentry_gms.stability.aero_extension import BAND_FIELDS
from reentry_gms.stability.model import StabilityModel


@pytest.fixture(scope="module")
def model():
    return StabilityModel.default(model="consistent")


@pytest.fixture(scope="module")
def entry():
    return load_trajectory(default_trajectory())


def test_shipped_file_is_the_generators_output(model, entry):
    shipped = yaml.safe_load(OUT.read_text())
    now = band_document(entry, model, default_trajectory().name)
    stale = "stale: run python -m reentry_gms.dispersion.aero_band"
    assert shipped["description"] == now["description"], stale
    assert list(shipped["parameters"]) == list(now["parameters"]), stale
    for name, p in now["parameters"].items():
        q = shipped["parameters"][name]
        assert {k: v for k, v in q.items() if k != "scale_vs_mach"} == {
            k: v for k, v in p.items() if k != "scale_vs_mach"
        }, stale
        # to round-off (numpy's vectorised sin/cos may differ in the last bit between CPUs)
        a, b = np.array(q["scale_vs_mach"]), np.array(p["scale_vs_mach"])
        assert a.shape == b.shape and np.allclose(a, b, rtol=1e-9, atol=1e-15), (name, stale)
    cfg = load_config(OUT, model.vehicle)
    assert set(cfg.names) == set(BAND_FIELDS)
    assert all("uncertainty band" in p.source for p in cfg.parameters)


def test_the_file_never_narrows_the_band_along_the_entry(model, entry):
    mach = np.asarray(entry.data["mach"], dtype=float)
    band = band_along(entry, model)
    doc = yaml.safe_load(OUT.read_text())["parameters"]
    for name in BAND_FIELDS:
        knots = np.array(doc[name]["scale_vs_mach"], dtype=float)
        half = doc[name]["half_width"] * np.interp(mach, knots[:, 0], knots[:, 1])
        assert np.all(half >= band[name] * (1 - 1e-9)), name  # (round-off: see above)
        assert band[name].max() > 0 and np.max(half) <= band[name].max() * (1 + 1e-9), name
    # at entry (45 deg, Mach 20) the Cm_alpha band is as large as Cm_alpha itself (docs)
    assert band["cm_alpha"][0] > 0.1


def test_a_dispersion_with_the_band_runs(model, entry):
    short = Trajectory({k: v[::20].copy() for k, v in entry.data.items()}, entry.reference_length)
    cfg = load_config(OUT, model.vehicle)
    r = run_dispersion(short, cfg, 12, seed=2, chunk_size=6, workers=0)
    pct = p_percentiles(r)
    assert pct[95.0][0] - pct[5.0][0] > 0.05  # P at entry is uncertain by the method's band
