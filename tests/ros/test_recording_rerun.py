"""The Rerun review: .rrd files read back with Rerun's own reader (rerun.chunk.RrdReader)."""

from __future__ import annotations

import os
import signal
import subprocess

import numpy as np
import pytest
from reentry_advisory import rerun_review as rv

from tests.ros.harness import ROOT, NodeProcess


def _expected_rows(steps) -> dict[str, int]:
    """Row counts the review must hold for these steps (static rows included)."""
    n = len(steps)
    # cockpit: once per mission second (dt 0.5 s: every other step) plus the last step at close
    n_cockpit = sum(1 for a, _, _ in steps if a.mission_time % 1.0 == 0) + (
        steps[-1][0].mission_time % 1.0 != 0
    )
    rows = {f"/cockpit/{k}": n_cockpit for k in ("past", "now", "ahead", "readout")}
    rows["/stability/p"] = 1 + sum(a.valid for a, _, _ in steps)
    rows["/stability/zero"] = 1 + n
    rows["/stability/p_min_ahead"] = 1 + sum(
        bool((np.asarray(a.window_valid) & (np.asarray(a.window_time) > 0)).any())
        for a, _, _ in steps
    )
    for mode in rv.MODES:
        rows[f"/roots/{mode}"] = n + 1  # + static colour/radius
    for mode in (*rv.MODES, "overall"):
        levels = [h.overall_level if mode == "overall" else h.levels[mode] for _, _, h in steps]
        rows[f"/hq/{mode}"] = 1 + 1 + sum(a != b for a, b in zip(levels, levels[1:], strict=False))
    return rows


def test_review_rrd_has_expected_entities_rows_and_values(tmp_path):
    from rerun.chunk import RrdReader

    steps = rv.synthetic_steps(300)
    path = tmp_path / "review.rrd"
    review = rv.ReviewRecording(path, recording_id="test-run")
    for adv, modes, hq in steps:
        review.log_advisory(adv)
        review.log_modes(modes)
        review.log_hq(hq)
    review.close()

    rows = rv.rows_per_entity(path)
    expected = _expected_rows(steps)
    expected["/advisory"] = review.events
    expected["/roots/axes"] = review.axes_redrawn
    for entity, n in expected.items():
        assert rows.get(entity) == n, (entity, rows.get(entity), n)
    assert review.events >= 8  # start, P invalid/valid, P<0 / >0, P<0 ahead, phugoid L3 in/out

    reader = RrdReader(str(path))
    assert [r.recording_id for r in reader.recordings()] == ["test-run"]
    assert len(reader.blueprints()) == 1
    store = reader.stream().collect()
    t = store.reader(index="mission_time", contents="/stability/p").to_arrow_table()
    got = [v[0] for v in t["/stability/p:Scalars:scalars"].to_pylist()]
    want = [a.p for a, _, _ in steps if a.valid]
    np.testing.assert_allclose(got, want, rtol=0, atol=0)
    times = [d.total_seconds() for d in t["mission_time"].to_pylist()]
    assert times == [a.mission_time for a, _, _ in steps if a.valid]
    xi = store.reader(index="xi", contents="/roots/phugoid").to_arrow_table()["xi"].to_pylist()
    assert xi == [round(a.xi) for a, _, _ in steps]
    bars = store.reader(index="mission_time", contents="/cockpit/ahead").to_arrow_table()
    b = bars["/cockpit/ahead:BarChart:values"][5].as_py()[0]  # the update at t = 5 s: step 10
    assert b["shape"] == [60]
    np.testing.assert_allclose(b["buffer"], steps[10][0].window_p[31:])
    assert bars["mission_time"].to_pylist()[-1].total_seconds() == steps[-1][0].mission_time
    # every entry (the dataframe view keeps one row per instant; chunks hold them all)
    log = [
        x[0]
        for ch in reader.stream()
        if ch.entity_path == "/advisory"
        for x in ch.to_record_batch().column("TextLog:text").to_pylist()
    ]
    assert len(log) == review.events
    assert log[0].startswith("advisory started at T+ 0.0 s")
    assert any("phugoid: L3 region entered" in x for x in log)
    assert any("P invalid: test gap" in x for x in log)
    # the file is finished: the footer-based lazy store opens it (a killed writer's would not)
    reader.store()


def test_rerun_recorder_node_logs_messages_and_finishes_file_on_sigterm(ros, domain_id, tmp_path):
    from reentry_advisory import qos
    from reentry_advisory.conversions import stamp
    from reentry_msgs.msg import (
        HandlingQualities,
        ModalState,
        Mode,
        ModeLevel,
        StabilityAdvisory,
    )
    from rerun.chunk import RrdReader

    path = tmp_path / "live.rrd"
    node = NodeProcess("rerun_recorder", "-p", f"output_path:={path}", domain_id=domain_id)
    node.wait_for_line(lambda ln: "logging the review" in ln, timeout=30)
    pubs = {
        "s": ros.node.create_publisher(StabilityAdvisory, "/reentry/stability", qos.STREAM),
        "m": ros.node.create_publisher(ModalState, "/reentry/modes", qos.STREAM),
        "h": ros.node.create_publisher(
            HandlingQualities, "/reentry/handling_qualities", qos.STREAM
        ),
    }
    assert ros.spin_until(lambda: all(p.get_subscription_count() for p in pubs.values()), 20)
    ros.spin_until(lambda: False, timeout=0.5)
    n = 120
    for k in range(n):
        t = 0.5 * k
        pubs["s"].publish(
            StabilityAdvisory(
                stamp=stamp(t), sequence=k, mission_time=t, xi=50.0 * k, valid=True,
                p=1.0 - 0.02 * k,
                window_time=np.arange(-30.0, 61.0), window_p=np.full(91, 1.0 - 0.02 * k),
                window_valid=[True] * 91, window_source=[0] * 91,
            )
        )  # fmt: skip
        pubs["m"].publish(
            ModalState(
                stamp=stamp(t), sequence=k, mission_time=t, xi=50.0 * k, valid=True,
                modes=[Mode(name="roll", kind=1, roots_real=[-1.0 - 0.01 * k], roots_imag=[0.0])],
            )
        )  # fmt: skip
        pubs["h"].publish(
            HandlingQualities(
                stamp=stamp(t), sequence=k, mission_time=t, overall_level=1 + (k >= 60) * 2,
                modes=[ModeLevel(name="roll", level=1 + (k >= 60) * 2, reason="tau_r")],
            )
        )  # fmt: skip
        ros.executor.spin_once(timeout_sec=0.005)
    ros.spin_until(lambda: False, timeout=1.5)
    node.proc.send_signal(signal.SIGTERM)  # the launcher's stop signal
    if node.proc.poll() is None:
        try:
            node.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            node.stop()
    assert node.proc.returncode == 0, node.output
    rows = rv.rows_per_entity(path)
    # dt 0.5 s: a cockpit update per mission second, plus the last step at close
    assert rows["/cockpit/now"] == n // 2 + 1 and rows["/stability/p"] == n + 1
    assert rows["/roots/roll"] == n + 1
    assert rows["/hq/roll"] == 1 + 2 and rows["/hq/overall"] == 1 + 2  # static + L1 + L3
    assert rows["/advisory"] >= 2
    RrdReader(str(path)).store()  # footer present: finished cleanly


def _renderer_unavailable() -> str:
    """Why `reentry-advisory render` cannot run here ('' if it can)."""
    from reentry_advisory.cli_render import renderer_problem

    return renderer_problem()


def test_render_png_of_the_review(tmp_path):
    reason = _renderer_unavailable()
    if reason:
        pytest.skip(f"renderer cannot run on this machine: {reason}")
    steps = rv.synthetic_steps(200)
    rrd = tmp_path / "r.rrd"
    review = rv.ReviewRecording(rrd)
    for a, m, h in steps:
        review.log_advisory(a)
        review.log_modes(m)
        review.log_hq(h)
    review.close()
    png = tmp_path / "r.png"
    p = subprocess.run(
        [str(ROOT / "bin" / "reentry-advisory"), "render", str(rrd), "--out", str(png)],
        capture_output=True, text=True, timeout=180, env=dict(os.environ),
    )  # fmt: skip
    assert p.returncode == 0, p.stdout + p.stderr
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000


def test_render_bad_input_exit_2(tmp_path):
    bad = tmp_path / "x.rrd"
    bad.write_text("not a recording")
    for path in (tmp_path / "missing.rrd", bad):
        p = subprocess.run(
            [str(ROOT / "bin" / "reentry-advisory"), "render", str(path),
             "--out", str(tmp_path / "o.png")],
            capture_output=True, text=True, timeout=60,
        )  # fmt: skip
        assert p.returncode == 2, p.stderr
        lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
        assert len(lines) == 1 and str(path) in lines[0], p.stderr
