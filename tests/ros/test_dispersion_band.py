"""The cockpit band over real processes. One short launcher run (a 40 s window of the
embedded entry, recorders on) with ``--dispersion-summary`` (a real `reentry-gms dispersion`
summary.json of the embedded entry): the analyzer's StabilityAdvisory carries, with the 91 bars,
the 5-95 % P band and the probability of Level 3 or worse per bar and ahead; the monitor's
HandlingQualities and /diagnostics the probability ahead; the .rrd the band on the P plot and
the readout line; every value equals DispersionBand (the core) at the message's times, none NaN.
Bad input: a summary of another trajectory or a malformed one is one line naming the file and
the key, exit 2 (launcher, before any node starts; nodes at start); a plan that is not the
trajectory dispersed reaching running nodes: a diagnostic, no band."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from tests.ros import suite
from tests.ros.harness import ROOT, RosTestContext, new_domain_id

WINDOW = (600.0, 640.0)  # [s] mission time played: 201 states at the params file's 5 Hz
N = 201
DRAWS = 8


@pytest.fixture(scope="module")
def summary(tmp_path_factory):
    from reentry_gms.cli import main
    from reentry_gms.paths import config_dir, default_trajectory

    out = tmp_path_factory.mktemp("disp")
    code = main(
        ["dispersion", str(default_trajectory()), "--config"]
        + [str(config_dir() / "dispersions" / "ghame_aero_mass.yaml"), "--draws", str(DRAWS)]
        + ["--out", str(out), "--workers", "0", "--no-progress", "--chunk", str(DRAWS)]
    )
    assert code == 0
    return out / "summary.json"


def _launch(*args: str, timeout: float = 600.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "reentry_advisory.cli", "launch", *args],
        cwd=ROOT,
        env=dict(os.environ),
        capture_output=True,
        text=True,
        timeout=timeout,
    )


@pytest.fixture(scope="module")
def flown(summary, tmp_path_factory):
    out = tmp_path_factory.mktemp("band") / "run"
    r = _launch(
        "--start-time", str(WINDOW[0]), "--end-time", str(WINDOW[1]), "--out", str(out),
        "--domain-id", str(new_domain_id()), "--dispersion-summary", str(summary),
        "--no-standby", "--trajectory", "orbiter049_min_heat",  # the summary's path, by name
    )  # fmt: skip
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return out


def _mode_peaks_from_json(summary, now: float, horizon: float = 60.0):
    """Per mode (MODE_NAMES order) the largest P(Level 3 or worse) over [now, now + horizon]
    and where it is first reached, from summary.json's own series: linear between its samples,
    evaluated at the span's ends and every sample inside."""
    from reentry_gms.stability.modes import MODE_NAMES

    prob = json.loads(summary.read_text())["probability_level3_or_worse"]
    t = np.array(prob["t_s"])
    look = np.concatenate([[now], t[(t >= now) & (t <= now + horizon)], [now + horizon]])
    series = np.array([np.interp(look, t, prob[m]) for m in MODE_NAMES])
    first = np.argmax(series, axis=1)  # the first of equal maxima
    return series.max(axis=1), look[first]


def _check_mode_fields(m, summary) -> None:
    want, when = _mode_peaks_from_json(summary, m.mission_time)
    assert list(m.level3_probability_ahead_mode_valid) == [True] * 5
    np.testing.assert_allclose(m.level3_probability_ahead_mode, want, rtol=0, atol=1e-12)
    np.testing.assert_allclose(m.level3_probability_ahead_mode_time, when, rtol=0, atol=1e-9)


def _bag(out, topic: str) -> list:
    from mcap_ros2.reader import read_ros2_messages

    bag = out / "reentry_advisory" / "reentry_advisory_0.mcap"
    return [m.ros_msg for m in read_ros2_messages(str(bag), topics=[topic])]


def test_analyzer_publishes_the_band_per_bar_and_level3_ahead(summary, flown):
    from reentry_gms.advisory.dispersion_band import DispersionBand

    band = DispersionBand.load(summary)
    msgs = _bag(flown, "/reentry/stability")
    assert len(msgs) == N
    for m in msgs:
        assert m.has_dispersion and m.dispersion_draws == DRAWS
        times = m.mission_time + np.asarray(m.window_time)
        assert len(m.window_p_low) == len(m.window_p_high) == len(m.window_time) == 91
        low, high, ok = band.at(times)
        assert np.array_equal(np.asarray(m.window_band_valid), ok) and ok.all()
        np.testing.assert_allclose(m.window_p_low, low, rtol=0, atol=1e-12)
        np.testing.assert_allclose(m.window_p_high, high, rtol=0, atol=1e-12)
        prob, _ = band.level3_probability(times)
        np.testing.assert_allclose(m.window_level3_probability, prob, rtol=0, atol=1e-12)
        assert np.all(low <= high)
        want, when = band.level3_peak(m.mission_time, 60.0)
        assert m.level3_probability_ahead_valid
        assert m.level3_probability_ahead == pytest.approx(want, abs=1e-12)
        assert m.level3_probability_ahead_time == pytest.approx(when, abs=1e-9)
        _check_mode_fields(m, summary)  # per mode, from the summary's numbers
        values = [*m.window_p_low, *m.window_p_high, *m.window_level3_probability]
        assert all(math.isfinite(v) for v in values)


def test_monitor_says_how_likely_level3_is_ahead(summary, flown):
    from reentry_gms.advisory.dispersion_band import DispersionBand

    band = DispersionBand.load(summary)
    hq = _bag(flown, "/reentry/handling_qualities")
    assert len(hq) == N
    for m in hq:
        want, when = band.level3_peak(m.mission_time, 60.0)
        assert m.has_dispersion and m.dispersion_draws == DRAWS and m.level3_probability_valid
        assert m.level3_probability_ahead == pytest.approx(want, abs=1e-12)
        assert m.level3_probability_ahead_time == pytest.approx(when, abs=1e-9)
        _check_mode_fields(m, summary)
    statuses = [
        s
        for d in _bag(flown, "/diagnostics")
        for s in d.status
        if s.name.endswith("handling qualities")
    ]
    assert statuses, "no verdict of the monitor in the bag"
    last = statuses[-1]
    kv = {v.key: v.value for v in last.values}
    assert kv["dispersion.draws"] == str(DRAWS)
    t = float(kv["mission_time"])
    want, when = band.level3_peak(t, 60.0)
    assert float(kv["dispersion.level3_probability_ahead"]) == pytest.approx(want, abs=1e-4)
    assert "P(Level 3 or worse) within 60 s: short period " in last.message
    assert f"; overall {100 * want:.0f} % (peak at" in last.message
    for m, (p_mode, _) in band.mode_peaks(t, 60.0).items():
        key = f"dispersion.level3_probability_ahead.{m}"
        assert float(kv[key]) == pytest.approx(p_mode, abs=1e-4), key
        assert f"{m.replace('_', ' ')} {100 * p_mode:.0f} %" in last.message
    assert f"{DRAWS} draws" in last.message


def test_rrd_shows_the_band_on_the_p_plot_and_the_readout(summary, flown):
    from rerun.chunk import RrdReader

    from reentry_gms.advisory.dispersion_band import DispersionBand

    band = DispersionBand.load(summary)
    store = RrdReader(str(flown / "reentry_advisory.rrd")).stream().collect()
    for entity, want_index in (("/stability/p_band_5", 0), ("/stability/p_band_95", 1)):
        tab = store.reader(index="mission_time", contents=entity).to_arrow_table()
        t = np.array([d.total_seconds() for d in tab["mission_time"].to_pylist()])
        got = np.array([v[0] for v in tab[f"{entity}:Scalars:scalars"].to_pylist()])
        assert len(t) == N, entity
        np.testing.assert_allclose(got, band.at(t)[want_index], rtol=0, atol=1e-12)
    readout = store.reader(index="mission_time", contents="/cockpit/readout").to_arrow_table()
    texts = [v[0] for v in readout["/cockpit/readout:TextDocument:text"].to_pylist()]
    times = [d.total_seconds() for d in readout["mission_time"].to_pylist()]
    assert texts and all("P(Level 3 or worse) within 60 s:" in x for x in texts), texts[-1]
    assert all("dispersion: P 5-95 % now" in x for x in texts)
    from reentry_gms.stability.modes import MODE_NAMES

    for t, text in zip(times, texts, strict=True):  # every mode, then the overall
        want, _ = _mode_peaks_from_json(summary, t)
        line = next(ln for ln in text.splitlines() if "P(Level 3 or worse) within 60 s:" in ln)
        pos = [line.index(f"{name.replace('_', ' ')} {100 * p:.0f} %")
               for name, p in zip(MODE_NAMES, want, strict=True)]  # fmt: skip
        assert pos == sorted(pos) and pos[-1] < line.index("; overall "), line


def _other_trajectory(tmp_path):
    """The embedded entry's first 1000 s as a file: another trajectory."""
    from reentry_gms.io.trajectory_file import load_trajectory, save_trajectory
    from reentry_gms.paths import default_trajectory

    path = tmp_path / "other.csv"
    traj = load_trajectory(default_trajectory())
    save_trajectory(traj.window(0.0, 1000.0), path)
    return path


def test_launch_refuses_a_summary_of_another_trajectory_or_a_malformed_one(summary, tmp_path):
    other = _other_trajectory(tmp_path)
    r = _launch("--trajectory", str(other), "--dispersion-summary", str(summary),
                "--out", str(tmp_path / "a"))  # fmt: skip
    assert r.returncode == 2, r.stdout + r.stderr
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and str(summary) in err[0] and "trajectory_digest" in err[0], err
    assert "all nodes ready" not in r.stdout  # refused before any node started
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"draws": 3}))
    r = _launch("--dispersion-summary", str(bad), "--out", str(tmp_path / "b"))
    err = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(err) == 1, r.stdout + r.stderr
    assert str(bad) in err[0] and "p_percentiles.t_s" in err[0]


def test_nodes_refuse_a_bad_summary_and_a_foreign_plan_gets_no_band(summary, tmp_path):
    """Nodes started with a malformed summary exit 2 with one line naming it; nodes with a good
    summary that receive a plan of another trajectory publish no band and say why."""
    from reentry_advisory.ros import conversions, qos
    from reentry_msgs.msg import TrajectoryPlan

    from reentry_gms.io.trajectory_file import load_trajectory

    bad = tmp_path / "summary.json"
    doc = json.loads(summary.read_text())
    doc["p_percentiles"]["t_s"] = doc["p_percentiles"]["t_s"][::-1]
    bad.write_text(json.dumps(doc))
    domain_id = new_domain_id()
    ros = RosTestContext(domain_id)
    c = suite.collect(ros)
    refused = [suite.node(n, new_domain_id(), f"dispersion_summary:={bad}")
               for n in ("gms_analyzer", "hq_monitor")]  # fmt: skip
    good = [suite.node(n, domain_id, f"dispersion_summary:={summary}", "diagnostics_period_s:=0.2")
            for n in ("gms_analyzer", "hq_monitor")]  # fmt: skip
    try:
        for p in refused:
            assert p.wait(120) == 2, p.output[-2000:]
            lines = [ln for ln in p.output.splitlines() if str(bad) in ln]
            assert len(lines) == 1 and "p_percentiles.t_s" in lines[0], p.output[-2000:]
        for p in good:
            p.wait_for_line(lambda ln: "ready:" in ln, timeout=120)
        plan = load_trajectory(_other_trajectory(tmp_path))
        pub = ros.node.create_publisher(TrajectoryPlan, "/reentry/plan", qos.LATCHED)
        pub.publish(conversions.plan_msg(plan))
        suite.wait_plan_analysed(*good, timeout=120)
        for p in good:
            line = p.wait_for_line(lambda ln: "dispersion not applied" in ln, timeout=30)
            assert str(summary) in line and "trajectory_digest" in line
        names = ("gms_analyzer", "hq_monitor")

        def rejected():
            return all(
                suite.counters(c, n).get("dispersion", "").startswith("not applied") for n in names
            )

        assert ros.spin_until(rejected, 30), {k: suite.counters(c, k) for k in c.diagnostics}
    finally:
        for p in refused + good:
            p.stop()
        ros.close()
