"""Handling-quality applicability: below the spec's minimum dynamic pressure (10 psf) no mode
gets a Level ("not assessed: reaction-control regime"), in every path (evaluate, analyze,
analyze_states, analyze_batch), and the Level-3-or-worse regions start where aerodynamic flight
starts."""

from __future__ import annotations

import numpy as np
import pytest

from reentry_gms import units
from reentry_gms.io.trajectory_file import load_trajectory
from reentry_gms.paths import default_trajectory
from reentry_gms.stability import handling_qualities as hq
from reentry_gms.stability.model import StabilityModel
from reentry_gms.stability.modes import MODE_NAMES


@pytest.fixture(scope="module")
def entry():
    return load_trajectory(default_trajectory())


@pytest.fixture(scope="module")
def model():
    return StabilityModel.default(model="consistent")


@pytest.fixture(scope="module")
def analysis(model, entry):
    return model.analyze(entry)


def test_threshold_is_10_psf_from_the_spec_file():
    spec = hq.load_spec()
    assert spec.min_dynamic_pressure == pytest.approx(478.80, abs=0.01)
    assert units.PSF == pytest.approx(47.880259, rel=1e-8)
    assert "applicability" in spec.doc and spec["applicability"]["source"]


def test_no_level_below_the_threshold_and_levels_above(analysis, entry):
    # issue: 857 of 1966 samples (43.6 %, up to 856 s) below 10 psf, every one rated before
    qbar = 0.5 * entry.data["density"] * entry.data["speed"] ** 2
    below = qbar < 10.0 * units.PSF
    assert below.sum() == 857 and entry.t[below].max() == 856.0
    for i in np.flatnonzero(below):
        r = analysis.results[i]
        assert not r.hq_assessed and r.hq_reason.startswith(hq.REACTION_CONTROL_REASON)
        assert r.overall_level == hq.LEVEL_NOT_ASSESSED
        assert all(m.level == hq.LEVEL_NOT_ASSESSED for m in r.modes.values())
        assert all(m.reason == r.hq_reason for n, m in r.modes.items() if n != "roll")
    for i in np.flatnonzero(~below & analysis.valid):
        r = analysis.results[i]
        assert r.hq_assessed and r.hq_reason == ""
        assert r.modes["short_period"].level > 0 and r.modes["dutch_roll"].level > 0
        assert r.overall_level > 0


def test_the_threshold_boundary_is_inclusive(model, entry):
    i = 400
    s = {k: float(v[i]) for k, v in entry.data.items()}
    q_min = model.spec.min_dynamic_pressure
    for q, assessed in ((q_min, True), (q_min * (1 - 1e-9), False)):
        s["density"] = 2.0 * q / s["speed"] ** 2
        r = model.evaluate(s)
        assert r.valid and r.hq_assessed == assessed
        assert (r.modes["short_period"].level > 0) == assessed


def test_batch_and_live_paths_agree(model, entry, analysis):
    b = model.analyze_batch(entry)
    states = model.analyze_states(entry)
    assert np.array_equal(b.hq_assessed[0], [r.hq_assessed for r in analysis.results])
    assert [s.hq_assessed for s in states] == [r.hq_assessed for r in analysis.results]
    assert [s.hq_reason for s in states] == [r.hq_reason for r in analysis.results]
    for name in MODE_NAMES:
        assert np.array_equal(b.levels[name][0], analysis.mode_array(name, "level")), name
    assert np.array_equal(b.overall_level[0], analysis.overall_level)


def test_regions_start_where_aerodynamic_flight_starts(analysis):
    start = min(
        span[0] for spans in analysis.level3_or_worse_intervals().values() for span in spans
    )
    assert start == 857.0  # the first sample at qbar >= 10 psf


def test_criteria_figures_kept_below_the_threshold(analysis):
    # the figures stay for analysis (CAP, damping): only the Level is withheld
    sp = analysis.results[0].modes["short_period"]
    assert sp.level == 0 and sp.criteria["cap"] > 0


def test_rating_everywhere_restores_the_thesis_practice(entry):
    base = StabilityModel.default(model="consistent")
    every = StabilityModel(
        base.vehicle, base.aero, hq.rating_everywhere(base.spec), model="consistent"
    ).analyze(entry)
    assert (every.overall_level[every.valid] > 0).all()


def test_spec_without_the_threshold_is_one_clear_error(tmp_path):
    text = hq.default_spec_path().read_text()
    bad = tmp_path / "spec.yaml"
    bad.write_text(text.replace("min_dynamic_pressure_psf: 10.0", "min_dynamic_pressure_psf: -1"))
    with pytest.raises(hq.HandlingQualitiesSpecError, match="min_dynamic_pressure_psf"):
        hq.load_spec(bad)
    start = text.index("applicability:")
    end = text.index("short_period:")
    (tmp_path / "none.yaml").write_text(text[:start] + text[end:])
    with pytest.raises(hq.HandlingQualitiesSpecError, match="applicability"):
        hq.load_spec(tmp_path / "none.yaml")


def test_analyze_csv_rows_say_not_assessed_and_the_verdict(analysis):
    from reentry_gms.commands.analyze import COLUMN_DOC, rows

    names = {c for c, _, _ in COLUMN_DOC}
    assert {"hq_assessed", "hq_reason", "unstable", "verdict", "unstable_mode"} <= names
    out = list(rows(analysis))
    first, late = out[0], out[int(np.searchsorted(analysis.t, 1840.0))]
    assert not first["hq_assessed"] and first["hq_reason"].startswith("not assessed: reaction")
    assert first["short_period_level"] == 0 and first["overall_level"] == 0
    assert late["hq_assessed"] and late["unstable"] and late["unstable_mode"] == "short_period"
    assert "short period" in late["verdict"] and 1 < late["unstable_time_to_double"] < 80
