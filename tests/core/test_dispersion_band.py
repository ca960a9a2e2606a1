"""The cockpit's dispersion band (reentry_gms.advisory.dispersion_band) from a real
`reentry-gms dispersion` summary.json: interpolation at bar times, the probability of Level 3 or
worse ahead, and bad summary files (one line naming the file and the key)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from reentry_gms.advisory.dispersion_band import DispersionBand, DispersionSummaryError
from reentry_gms.cli import main
from reentry_gms.paths import config_dir, default_trajectory


@pytest.fixture(scope="module")
def summary_path(tmp_path_factory):
    out = tmp_path_factory.mktemp("disp")
    code = main(
        ["dispersion", str(default_trajectory()), "--config"]
        + [str(config_dir() / "dispersions" / "ghame_aero_mass.yaml"), "--draws", "20"]
        + ["--out", str(out), "--workers", "0", "--no-progress"]
    )
    assert code == 0
    return out / "summary.json"


def test_band_at_bar_times_interpolates_the_summary(summary_path):
    doc = json.loads(summary_path.read_text())
    band = DispersionBand.load(summary_path)
    t = np.array(doc["p_percentiles"]["t_s"])
    p5, p95 = np.array(doc["p_percentiles"]["p5"]), np.array(doc["p_percentiles"]["p95"])
    assert band.draws == 20 and band.model["model"] == "consistent"
    low, high, ok = band.at(t[[10, 500]])
    assert ok.all() and np.array_equal(low, p5[[10, 500]]) and np.array_equal(high, p95[[10, 500]])
    mid = 0.5 * (t[100] + t[101])
    low, high, ok = band.at(np.array([mid, t[0] - 5.0, t[-1] + 5.0]))
    assert ok.tolist() == [True, False, False] and low[1] == 0.0 and high[2] == 0.0
    assert low[0] == pytest.approx(0.5 * (p5[100] + p5[101]))
    assert np.all(band.p_low[np.isfinite(band.p_low)] <= band.p_high[np.isfinite(band.p_low)])


def test_a_bar_from_the_predictor_has_no_band(summary_path):
    from reentry_gms.advisory.window import (
        SOURCE_HISTORY,
        SOURCE_NOW,
        SOURCE_PLAN,
        SOURCE_PREDICTOR,
    )

    band = DispersionBand.load(summary_path)
    times = 300.0 + np.arange(-2.0, 3.0)
    source = np.array([SOURCE_HISTORY, SOURCE_HISTORY, SOURCE_NOW, SOURCE_PLAN, SOURCE_PREDICTOR])
    low, high, ok = band.at_bars(times, source)
    want_low, want_high, want_ok = band.at(times)
    assert want_ok.all() and ok.tolist() == [True, True, True, True, False]
    assert np.array_equal(low[:4], want_low[:4]) and np.array_equal(high[:4], want_high[:4])
    assert low[4] == high[4] == 0.0


def test_level3_ahead_is_the_largest_probability_in_the_look_ahead(summary_path):
    band = DispersionBand.load(summary_path)
    now = float(band.t[300])
    inside = (band.t >= now) & (band.t <= now + 60.0)
    assert band.level3_ahead(now, 60.0) == pytest.approx(band.level3[inside].max())
    assert np.isnan(band.level3_ahead(band.t[-1] + 100.0, 60.0))


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda d: d.pop("p_percentiles"), "p_percentiles.t_s: missing"),
        (lambda d: d["p_percentiles"].update(p5=["x"]), "p_percentiles.p5: missing or not numbers"),
        (lambda d: d["probability_level3_or_worse"].update(overall=[2.0] * 3), "lengths differ"),
        (lambda d: d.update(draws=0), "draws: missing or < 1"),
    ],
)
def test_bad_summary_is_one_line_naming_the_key(tmp_path, summary_path, change, message):
    doc = json.loads(summary_path.read_text())
    change(doc)
    bad = tmp_path / "s.json"
    bad.write_text(json.dumps(doc))
    with pytest.raises(DispersionSummaryError) as err:
        DispersionBand.load(bad)
    assert str(bad) in str(err.value) and message in str(err.value)
    assert "\n" not in str(err.value)


def test_the_summary_names_its_trajectory_and_model(summary_path):
    from reentry_gms.io.trajectory_file import load_trajectory

    band = DispersionBand.load(summary_path)
    plan = load_trajectory(default_trajectory())
    band.check_plan(plan)  # the trajectory dispersed: accepted
    band.check_model("consistent")
    other = plan.window(0.0, 1000.0)  # another trajectory (a part of it)
    with pytest.raises(DispersionSummaryError) as err:
        band.check_plan(other, "the plan")
    text = str(err.value)
    assert text.startswith(f"{summary_path}: trajectory_digest: a dispersion of another")
    assert "\n" not in text
    with pytest.raises(DispersionSummaryError, match="model.model: the dispersion ran"):
        band.check_model("thesis")
    doc = json.loads(summary_path.read_text())
    doc.pop("trajectory_digest")
    old = summary_path.parent / "old.json"
    old.write_text(json.dumps(doc))
    with pytest.raises(DispersionSummaryError, match="trajectory_digest: missing"):
        DispersionBand.load(old)


def test_level3_peak_is_the_first_time_of_the_largest_probability(summary_path):
    band = DispersionBand.load(summary_path)
    for i in (0, 300, 900):
        now = float(band.t[i])
        prob, when = band.level3_peak(now, 60.0)
        assert prob == band.level3_ahead(now, 60.0)
        assert now <= when <= now + 60.0
        got, ok = band.level3_probability(np.array([when]))
        assert ok[0] and got[0] == pytest.approx(prob)
        inside = (band.t >= now) & (band.t < when)
        assert not np.any(band.level3[inside] >= prob)  # nothing as high before it
    assert all(np.isnan(band.level3_peak(band.t[-1] + 1.0, 60.0)))


def test_overall_probability_is_only_0_or_1_the_per_mode_probabilities_inform(summary_path):
    """The overall Level is the worst mode's and the roll mode is Level 3 or worse in every
    draw wherever assessed, so P(overall Level >= 3) is 0 or 1 at every sample; the summary says
    which series inform, and the band gives each mode's look-ahead peak."""
    doc = json.loads(summary_path.read_text())
    prob = doc["probability_level3_or_worse"]
    overall = np.array(prob["overall"])
    assert np.all((overall == 0.0) | (overall == 1.0))
    assert prob["informative"]["overall"] is False
    varies = [m for m, v in prob["informative"].items() if v]
    assert varies, prob["informative"]
    for m in prob["informative"]:
        a = np.array(prob[m])
        assert prob["informative"][m] == bool(np.any((a > 0) & (a < 1)))
    band = DispersionBand.load(summary_path)
    assert set(band.level3_by_mode) == set(prob) - {"t_s", "max", "nominal_fraction", "overall",
                                                      "informative"}  # fmt: skip
    m = varies[0]
    series = np.array(prob[m])
    i = int(np.argmax((series > 0) & (series < 1)))  # a sample where the mode varies
    now = float(band.t[max(i - 10, 0)])
    peaks = band.mode_peaks(now, 60.0)
    inside = (band.t >= now) & (band.t <= now + 60.0)
    assert peaks[m][0] == pytest.approx(series[inside].max())
    got, ok = band._interp(band.level3_by_mode[m], np.array([peaks[m][1]]))
    assert ok[0] and got[0] == pytest.approx(peaks[m][0])
    assert peaks[m][0] == band.mode_peaks(now, 60.0)[m][0]


def test_level3_line_gives_the_modes_then_the_overall():
    from reentry_gms.advisory.dispersion_band import level3_ahead_text

    modes = {"short_period": (1.0, 100.0), "phugoid": (0.25, 812.0), "spiral": (0.0, 800.0)}
    text = level3_ahead_text(1.0, 790.0, 60.0, 200, modes)
    assert text == (
        "P(Level 3 or worse) within 60 s: short period 100 %, phugoid 25 % (peak at t = 812.0 s),"
        " spiral 0 %; overall 100 % (peak at t = 790.0 s; 200 draws)"
    )
    assert level3_ahead_text(0.23, 812.0, 60.0, 200) == (
        "P(Level 3 or worse) within 60 s: 23 % (peak at t = 812.0 s; 200 draws)"
    )
    assert "not covered" in level3_ahead_text(float("nan"), float("nan"), 60.0, 200, modes)


def test_dispersion_command_prints_the_per_mode_probabilities(summary_path):
    from reentry_gms.commands.dispersion import level3_line

    prob = json.loads(summary_path.read_text())["probability_level3_or_worse"]
    line = level3_line(prob)
    assert line.startswith("P(Level >= 3) max per mode: short period ")
    for m, v in prob["informative"].items():
        assert (f"{m.replace('_', ' ')} {prob['max'][m]:.3g}" + (" (varies)" if v else "")) in line
    assert line.endswith(f"; overall {prob['max']['overall']:.3g}")


def test_mode_peaks_as_arrays_in_mode_names_order_and_the_readout_gives_them(summary_path):
    """The messages' fixed-size per-mode fields (ModePeaks, MODE_NAMES order, 0 and not valid
    where there is nothing) hold mode_peaks exactly; the cockpit readout built from them gives
    every mode's percentage, computed from the summary's series, before the overall."""
    import dataclasses

    from reentry_gms.advisory.dispersion_band import ModePeaks
    from reentry_gms.review import steps
    from reentry_gms.review.readout import readout_text
    from reentry_gms.stability.modes import MODE_NAMES

    doc = json.loads(summary_path.read_text())
    prob = doc["probability_level3_or_worse"]
    band = DispersionBand.load(summary_path)
    varies = [m for m, v in prob["informative"].items() if v and m != "overall"]
    series = np.array(prob[varies[0]])
    now = float(band.t[max(int(np.argmax((series > 0) & (series < 1))) - 10, 0)])
    peaks = band.mode_peak_arrays(now, 60.0)
    want = band.mode_peaks(now, 60.0)
    assert peaks.prob.shape == peaks.time.shape == peaks.valid.shape == (len(MODE_NAMES),)
    assert peaks.valid.all() and list(want) == list(MODE_NAMES)
    inside = (band.t >= now) & (band.t <= now + 60.0)
    look = np.concatenate([[now], band.t[inside], [now + 60.0]])
    for k, m in enumerate(MODE_NAMES):  # the summary's series, interpolated at the span's ends
        assert peaks.prob[k] == pytest.approx(np.interp(look, band.t, prob[m]).max(), abs=1e-12)
        assert (peaks.prob[k], peaks.time[k]) == want[m]
    assert 0.0 < peaks.prob[MODE_NAMES.index(varies[0])] < 1.0  # a mode that informs
    assert peaks.as_dict() == want

    # a mode the summary lacks and a look-ahead not covered: 0, not valid, never NaN
    partial = ModePeaks.from_peaks({"roll": (1.0, 700.0), "spiral": (float("nan"), float("nan"))})
    assert partial.valid.tolist() == [False, False, True, False, False]
    assert partial.prob.tolist() == [0.0, 0.0, 1.0, 0.0, 0.0]
    assert partial.time.tolist() == [0.0, 0.0, 700.0, 0.0, 0.0]
    assert partial.as_dict() == {"roll": (1.0, 700.0)}
    assert band.mode_peak_arrays(band.t[-1] + 1.0, 60.0).valid.tolist() == [False] * 5

    adv, _, hq, _ = steps.synthetic_steps(5)[2]
    overall, when = band.level3_peak(now, 60.0)
    n = len(adv.window_time)
    adv = dataclasses.replace(
        adv, mission_time=now, band_valid=np.ones(n, bool), band_low=adv.window_p - 0.01,
        band_high=adv.window_p + 0.01, level3_probability_ahead=overall,
        level3_probability_ahead_time=when, dispersion_draws=band.draws,
        level3_by_mode=peaks.as_dict(),
    )  # fmt: skip
    text = readout_text(adv, hq, "", 0.5, -1)
    line = next(ln for ln in text.splitlines() if "P(Level 3 or worse) within 60 s:" in ln)
    pos = [line.index(f"{m.replace('_', ' ')} {100 * p:.0f} %") for m, p in
           zip(MODE_NAMES, peaks.prob, strict=True)]  # fmt: skip
    assert pos == sorted(pos) and pos[-1] < line.index(f"; overall {100 * overall:.0f} %")
    k = MODE_NAMES.index(varies[0])
    assert f"(peak at t = {peaks.time[k]:.1f} s)" in line  # a probability between 0 and 1: when
