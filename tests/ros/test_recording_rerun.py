"""The Rerun review: .rrd files read back with Rerun's own reader (rerun.chunk.RrdReader)."""

from __future__ import annotations

import os
import signal
import subprocess
import time

import numpy as np
import pytest

from reentry_gms.review import recording as rv
from reentry_gms.review import steps as review_steps
from reentry_gms.review import style as review_style
from reentry_gms.review.axes import readable_range
from reentry_gms.review.cockpit import cockpit_frames_expected
from tests.hot_threads import hot_threads
from tests.ros import suite
from tests.ros.harness import ROOT, NodeProcess


def _expected_rows(steps) -> dict[str, int]:
    """Row counts the review must hold for these steps (static rows included)."""
    n = len(steps)
    # cockpit: once per mission second (dt 0.5 s: every other step) plus the last step at close
    n_cockpit = sum(1 for a, *_ in steps if a.mission_time % 1.0 == 0) + (
        steps[-1][0].mission_time % 1.0 != 0
    )
    rows = {f"/cockpit/{k}": n_cockpit for k in ("past", "now", "min", "ahead", "readout")}
    rows["/levels/now"] = n_cockpit
    rows["/cockpit/scale"] = n_cockpit  # per frame: the two bars that pin the y range
    rows["/cockpit/boundary"] = n_cockpit  # per frame: the band 0 < P < p_ref, clipped to it
    rows["/stability/p"] = 1 + sum(a.valid for a, *_ in steps)
    rows["/stability/zero"] = rows["/stability/p_ref"] = 1 + n
    rows["/stability/p_min_ahead"] = 1 + sum(
        bool((np.asarray(a.window_valid) & (np.asarray(a.window_time) > 0)).any())
        for a, *_ in steps
    )
    for mode in rv.MODES:
        rows[f"/roots/{mode}"] = n + 1  # + static colour/radius
    for mode in (*rv.MODES, "overall"):
        levels = [h.overall_level if mode == "overall" else h.levels[mode] for _, _, h, _ in steps]
        rows[f"/hq/{mode}"] = 1 + 1 + sum(a != b for a, b in zip(levels, levels[1:], strict=False))
    for key, *_ in rv.FLIGHT_SERIES:
        entity = f"/flight/angles/{key}" if key in ("alpha", "bank") else f"/flight/{key}"
        rows[entity] = n + 1  # + static name/colour
    rows["/flight/map/position"] = n
    n_track = sum(1 for *_, f in steps if f.mission_time % rv.TRACK_PERIOD_S == 0)
    rows["/flight/map/flown"] = n_track - 1  # drawn from the second track point on
    for name in rv.root_grid():
        rows[f"/roots/grid/{name}"] = 1
    return rows


def test_roots_view_boundaries_are_the_mil_f_8785c_limits():
    """The static Level boundaries of the roots view are the spec file's numbers (not drawn
    ad hoc): short-period zeta rays, dutch-roll zeta ray, zeta*omega_n line, omega_n circle."""
    from reentry_gms.stability.handling_qualities import load_spec

    spec = load_spec()
    grid = rv.root_grid(spec)
    for lv in (1, 2, 3):
        (ray,), _ = grid[f"short_period_level{lv}"]
        k = complex(*ray[1])
        assert -k.real / abs(k) == pytest.approx(spec["short_period"]["zeta"][f"level{lv}"]["min"])
        assert (
            ray[1][1] <= review_style.ROOT_IM_RANGE[1] + 1e-12
            and ray[1][0] >= review_style.ROOT_RE_RANGE[0] - 1e-12
        )
    strips, _ = grid["dutch_roll_level1"]
    dr = spec["dutch_roll"]["level1"]
    zray, vline, circle = strips
    k = complex(*zray[1])
    assert -k.real / abs(k) == pytest.approx(dr["zeta_min"])
    assert np.all(vline[:, 0] == -dr["zeta_omega_n_min"])
    np.testing.assert_allclose(np.hypot(circle[:, 0], circle[:, 1]), dr["omega_n_min"])
    # view coordinates: Re stretched, Im up (Rerun's 2D y axis points down)
    np.testing.assert_allclose(
        rv.root_xy(np.array([-0.1]), np.array([0.5])), [[-0.1 * review_style.ROOT_RE_STRETCH, -0.5]]
    )


def test_next_level3_text():
    regions = [
        review_steps.HqRegion("roll", 4, 300.0, 360.0),
        review_steps.HqRegion("dutch_roll", 3, 142.0, 160.0),
    ]
    assert rv.next_level3_text(rv.next_level3(regions, 100.0), 100.0) == (
        "in 42 s: dutch roll Level 3"
    )
    assert rv.next_level3_text(rv.next_level3(regions, 150.0), 150.0) == (
        "dutch roll Level 3 now, until T+ 160 s"
    )
    assert "no Level-3 region" in rv.next_level3_text(rv.next_level3([], 0.0), 0.0)


def test_review_rrd_has_expected_entities_rows_and_values(tmp_path):
    from rerun.chunk import RrdReader

    steps = review_steps.synthetic_steps(300)
    path = tmp_path / "review.rrd"
    p_ref = 0.4  # not the default: what is drawn and stated is the value given
    review = rv.record_steps(path, steps, recording_id="test-run", p_ref=p_ref)

    rows = rv.rows_per_entity(path)
    expected = _expected_rows(steps)
    expected["/advisory"] = review.events
    for entity, n in expected.items():
        assert rows.get(entity) == n, (entity, rows.get(entity), n)
    assert review.events >= 8  # start, P invalid/valid, P<0 / >0, P<0 ahead, phugoid L3 in/out

    reader = RrdReader(str(path))
    assert [r.recording_id for r in reader.recordings()] == ["test-run"]
    assert len(reader.blueprints()) == 1
    store = reader.stream().collect()
    t = store.reader(index="mission_time", contents="/stability/p").to_arrow_table()
    got = [v[0] for v in t["/stability/p:Scalars:scalars"].to_pylist()]
    want = [a.p for a, *_ in steps if a.valid]
    np.testing.assert_allclose(got, want, rtol=0, atol=0)
    times = [d.total_seconds() for d in t["mission_time"].to_pylist()]
    assert times == [a.mission_time for a, *_ in steps if a.valid]
    xi = store.reader(index="xi", contents="/roots/phugoid").to_arrow_table()["xi"].to_pylist()
    assert xi == [round(a.xi) for a, *_ in steps]
    alt = store.reader(index="mission_time", contents="/flight/altitude").to_arrow_table()
    got = [v[0] for v in alt["/flight/altitude:Scalars:scalars"].to_pylist()]
    np.testing.assert_allclose(got, [f.altitude / 1e3 for *_, f in steps])  # [km]
    geo = store.reader(index="mission_time", contents="/flight/map/position").to_arrow_table()
    lat, lon = geo["/flight/map/position:GeoPoints:positions"].to_pylist()[-1][0]
    f = steps[-1][3]
    assert (lat, lon) == pytest.approx((np.degrees(f.latitude), np.degrees(f.longitude)))
    bars = store.reader(index="mission_time", contents="/cockpit/ahead").to_arrow_table()
    b = bars["/cockpit/ahead:BarChart:values"][5].as_py()[0]  # the update at t = 5 s: step 10
    window = steps[10][0]
    ahead = window.window_p[31:]
    i_min = int(np.argmin(window.window_p))  # the window minimum is drawn apart (amber)
    keep = np.arange(31, 91) != i_min
    assert b["shape"] == [59]  # the minimum (at +25 s) is drawn apart
    np.testing.assert_allclose(b["buffer"], ahead[keep] - p_ref)  # bars: P - p_ref
    low = store.reader(index="mission_time", contents="/cockpit/min").to_arrow_table()
    m = low["/cockpit/min:BarChart:values"][5].as_py()[0]
    np.testing.assert_allclose(m["buffer"], [window.window_p[i_min] - p_ref])
    assert window.window_p[i_min] < 0  # P < 0: the bar reaches below the band (P = 0)
    # the y range of the frame at t = 5 s follows its window: the bars and the base, rounded
    # out to 0.05 (COCKPIT_STEP); the band from the base down to P = 0 clipped to it
    scale = store.reader(index="mission_time", contents="/cockpit/scale").to_arrow_table()
    lo, hi = scale["/cockpit/scale:BarChart:values"][5].as_py()[0]["buffer"]
    h = np.asarray(window.window_p)[np.asarray(window.window_valid)] - p_ref
    assert lo <= min(h.min(), 0) - 0.01 and hi >= max(h.max(), 0) + 0.01
    assert lo > min(h.min(), 0) - 0.07 and hi < max(h.max(), 0) + 0.07
    assert round(lo / 0.05, 9) % 1 == 0 and round(hi / 0.05, 9) % 1 == 0
    band = store.reader(index="mission_time", contents="/cockpit/boundary").to_arrow_table()
    assert band["/cockpit/boundary:BarChart:values"][5].as_py()[0]["buffer"] == pytest.approx(
        [max(-p_ref, lo)]
    )
    # every flight-context plot's y range is pinned to readable values (labelled ticks)
    alt = store.reader(index="mission_time", contents="/flight/altitude/y_range").to_arrow_table()
    a, b = alt["/flight/altitude/y_range:Scalars:scalars"].to_pylist()[-1]
    km = [f.altitude / 1e3 for *_, f in steps]
    assert a <= min(km) and b >= max(km) and (a, b) == readable_range(min(km), max(km))
    ref = store.reader(index="mission_time", contents="/stability/p_ref").to_arrow_table()
    assert {v[0] for v in ref["/stability/p_ref:Scalars:scalars"].to_pylist()} == {p_ref}
    readout = store.reader(index="mission_time", contents="/cockpit/readout").to_arrow_table()
    text = readout["/cockpit/readout:TextDocument:text"].to_pylist()[5][0]
    assert "T+\u00a05.0\u00a0s" in text and "in 75 s: dutch roll Level 3" in text, text
    assert "height P - 0.40" in text and "0 < P < 0.40" in text, text
    assert bars["mission_time"].to_pylist()[-1].total_seconds() == steps[-1][0].mission_time
    # every entry (the dataframe view keeps one row per instant; chunks hold them all)
    log = [text for text, _, _ in _text_log(path, "/advisory")]
    assert len(log) == review.events
    assert log[0].startswith("advisory started at T+ 0.0 s")
    assert any("phugoid: L3 region entered" in x for x in log)
    assert any("P invalid: test gap" in x for x in log)
    assert any("predicted: in 80 s: dutch roll Level 3" in x for x in log)
    # human labels: the Level lanes' states name their mode (a lane's head is its entity
    # path in Rerun 0.41); the view titles read back from the file's blueprint state the scale
    labels = {
        ch.entity_path: ch.to_record_batch().column("StateConfiguration:labels")[0].as_py()
        for ch in reader.stream()
        if ch.entity_path.startswith("/hq/")
        and "StateConfiguration:labels" in ch.to_record_batch().schema.names
    }
    assert labels["/hq/short_period"][2] == "short period: L3"
    assert labels["/hq/dutch_roll"][0] == "dutch roll: L1" and len(labels) == len(rv.MODES) + 1
    titles = [
        x[0]
        for ch in reader.stream(store=reader.blueprints()[0])
        if "ViewBlueprint:display_name" in ch.to_record_batch().schema.names
        for x in ch.to_record_batch().column("ViewBlueprint:display_name").to_pylist()
    ]
    cockpit = [x for x in titles if x.startswith("Cockpit")]
    assert cockpit and "bar = P - 0.40" in cockpit[0] and "0 < P < 0.40" in cockpit[0], titles
    assert "P = 0 (Eq. 4.29 second-order boundary)" in cockpit[0]
    assert len(titles) == 16 and not [x for x in titles if x.startswith("/")], titles
    # the file is finished: the footer-based lazy store opens it (a killed writer's would not)
    reader.store()


def test_rerun_recorder_node_logs_messages_and_finishes_file_on_sigterm(ros, domain_id, tmp_path):
    from reentry_advisory.ros import qos
    from reentry_advisory.ros.conversions import header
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
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from rcl_interfaces.msg import Log

    rosout = ros.node.create_publisher(Log, "/rosout", qos.ROSOUT)
    diag = ros.node.create_publisher(DiagnosticArray, "/diagnostics", qos.DIAGNOSTICS)
    for p in pubs.values():
        suite.wait_readers(ros, p, "rerun_recorder", timeout=20)
    # a node's log line and status before the first advisory: in the text log at the first
    # advisory's time, never at T+0 (the run starts mid-entry at T0: nothing earlier on any
    # timeline, so the review's plots span the flight, not 0..T0 with the data at the right)
    rosout.publish(Log(level=Log.WARN, name="test_source", msg="a warning before the flight"))
    status = DiagnosticStatus(level=DiagnosticStatus.WARN, name="test_node", message="warming up")
    diag.publish(DiagnosticArray(status=[status]))
    ros.spin_until(lambda: False, timeout=0.5)
    n, t0 = 120, 100.0
    for k in range(n):
        t = t0 + 0.5 * k
        pubs["s"].publish(
            StabilityAdvisory(
                header=header(t), sequence=k, mission_time=t, xi=50.0 * k, valid=True,
                p=1.0 - 0.02 * k,
                window_time=np.arange(-30.0, 61.0), window_p=np.full(91, 1.0 - 0.02 * k),
                window_valid=[True] * 91, window_source=[0] * 91,
            )
        )  # fmt: skip
        pubs["m"].publish(
            ModalState(
                header=header(t), sequence=k, mission_time=t, xi=50.0 * k, valid=True,
                modes=[Mode(name="roll", kind=1, roots_real=[-1.0 - 0.01 * k], roots_imag=[0.0])],
            )
        )  # fmt: skip
        pubs["h"].publish(
            HandlingQualities(
                header=header(t), sequence=k, mission_time=t, overall_level=1 + (k >= 60) * 2,
                modes=[ModeLevel(name="roll", level=1 + (k >= 60) * 2, reason="tau_r")],
            )
        )  # fmt: skip
        if k == 60:
            rosout.publish(Log(level=Log.INFO, name="test_source", msg="mid-flight"))
        ros.executor.spin_once(timeout_sec=0.005)
    ros.spin_until(lambda: False, timeout=1.5)
    node.proc.send_signal(signal.SIGTERM)  # the launcher's stop signal
    if node.proc.poll() is None:
        try:
            node.proc.wait(timeout=20)  # a loaded 2-core machine
        except subprocess.TimeoutExpired:
            node.stop()
    assert node.proc.returncode == 0, node.output
    rows = rv.rows_per_entity(path)
    # dt 0.5 s: a cockpit update per mission second, plus the last step at close
    assert rows["/cockpit/now"] == n // 2 + 1 and rows["/stability/p"] == n + 1
    assert rows["/roots/roll"] == n + 1
    assert rows["/hq/roll"] == 1 + 2 and rows["/hq/overall"] == 1 + 2  # static + L1 + L3
    assert rows["/advisory"] >= 2
    # /rosout: every line logged as "[node] message" at its level, each marked under
    # /recorder/rosout (what the launcher counts); the early one at the first advisory's time
    lines = _text_log(path, "/advisory/ros")
    assert ("[test_source] a warning before the flight", "WARN", t0) in lines, lines
    first = {}
    for ch in RrdReader(str(path)).stream():
        b = ch.to_record_batch()
        if "mission_time" in b.schema.names:
            ts = [d.total_seconds() for d in b.column("mission_time").to_pylist() if d is not None]
            if ts:
                first[ch.entity_path] = min(first.get(ch.entity_path, np.inf), min(ts))
    assert min(first.values()) == t0, sorted(first.items(), key=lambda e: e[1])[:3]
    log = _text_log(path, "/advisory")
    assert [t for x, _, t in log if x.startswith("test_node: entered")] == [t0], log
    assert any(a.startswith("[rerun_recorder] logging the review") for a, _, _ in lines), lines
    mid = [t for a, b, t in lines if a == "[test_source] mid-flight" and b == "INFO"]
    # published with the step at 30 s; stamped with the latest advisory the recorder had
    # processed, which on a loaded machine lags or leads the test's publishing (46.5 s seen)
    assert len(mid) == 1 and t0 < mid[0] <= t0 + 0.5 * (n - 1), lines
    assert rows["/recorder/rosout"] == len(lines)
    RrdReader(str(path)).store()  # footer present: finished cleanly


def _text_log(path, entity: str) -> list[tuple[str, str, float]]:
    """(text, level, mission time [s]) of every TextLog row of ``entity`` in the file."""
    from rerun.chunk import RrdReader

    out = []
    for ch in RrdReader(str(path)).stream():
        b = ch.to_record_batch()
        if ch.entity_path == entity and "TextLog:text" in b.schema.names:
            out += [
                (x[0], lv[0], t.total_seconds())
                for x, lv, t in zip(
                    b.column("TextLog:text").to_pylist(),
                    b.column("TextLog:level").to_pylist(),
                    b.column("mission_time").to_pylist(),
                    strict=True,
                )
            ]
    return out


def _renderer_unavailable() -> str:
    """Why `reentry-advisory render` cannot run here ('' if it can)."""
    from reentry_advisory.cli.render import renderer_problem

    return renderer_problem()


def test_render_png_of_the_review(tmp_path):
    reason = _renderer_unavailable()
    if reason:
        pytest.skip(f"renderer cannot run on this machine: {reason}")
    rrd = tmp_path / "r.rrd"
    rv.record_steps(rrd, review_steps.synthetic_steps(200))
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


def _stop(node: NodeProcess) -> None:
    node.proc.send_signal(signal.SIGTERM)
    try:
        node.proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        node.stop()
    assert node.proc.returncode == 0, node.output


def test_rrd_timelines_line_up_with_the_bag(ros, domain_id, tmp_path):
    """The same messages, recorded by mcap_recorder and rerun_recorder side by side: the .rrd's
    log_time is the ROS reception time, the clock of the bag's log time (two subscriptions of
    the same sample: within 0.25 s on a loaded machine); its mission_time is the message's
    stamp (mission time starts at ROS time 0), to the nanosecond."""
    from mcap_ros2.reader import read_ros2_messages
    from reentry_advisory.ros import qos
    from reentry_advisory.ros.conversions import header
    from reentry_msgs.msg import FlightState, StabilityAdvisory
    from rerun.chunk import RrdReader

    bag, rrd = tmp_path / "bag", tmp_path / "review.rrd"
    rec = NodeProcess("mcap_recorder", "-p", f"output_path:={bag}", domain_id=domain_id)
    rrn = NodeProcess("rerun_recorder", "-p", f"output_path:={rrd}", domain_id=domain_id)
    rec.wait_for_line(lambda ln: "recording" in ln and "topics to" in ln, timeout=60)
    rrn.wait_for_line(lambda ln: "logging the review" in ln, timeout=60)
    pub = ros.node.create_publisher(StabilityAdvisory, "/reentry/stability", qos.STREAM)
    fpub = ros.node.create_publisher(FlightState, "/reentry/flight_state", qos.STREAM)
    for p in (pub, fpub):
        suite.wait_readers(ros, p, "mcap_recorder", "rerun_recorder", timeout=30)
    n = 40
    for k in range(n):
        t = 1000.25 + 0.5 * k
        pub.publish(
            StabilityAdvisory(
                header=header(t), sequence=k, mission_time=t, xi=10.0 * k, valid=True, p=0.8,
                window_time=[0.0], window_p=[0.8], window_valid=[True], window_source=[1],
            )
        )  # fmt: skip
        fpub.publish(
            FlightState(
                header=header(t), sequence=k, mission_time=t, xi=10.0 * k, altitude=5e4,
                speed=3e3, latitude=0.1, longitude=0.2, mach=10.0,
            )
        )  # fmt: skip
        ros.spin_until(lambda: False, timeout=0.02)
    ros.spin_until(lambda: False, timeout=1.5)
    _stop(rec)
    _stop(rrn)
    msgs = list(read_ros2_messages(str(bag / "bag_0.mcap"), topics=["/reentry/stability"]))
    assert len(msgs) == n
    store = RrdReader(str(rrd)).stream().collect()
    tab = store.reader(index="log_time", contents="/stability/p").to_arrow_table()
    rrd_log = np.array([v.value for v in tab["log_time"]], dtype=np.int64)  # [ns]
    rrd_mission = np.array([d.total_seconds() for d in tab["mission_time"].to_pylist()])
    assert len(rrd_log) == n
    order = np.argsort(rrd_mission)
    bag_log = np.array([m.log_time_ns for m in msgs], dtype=np.int64)
    bag_t = np.array([m.ros_msg.mission_time for m in msgs])
    stamps = [m.ros_msg.header.stamp.sec * 10**9 + m.ros_msg.header.stamp.nanosec for m in msgs]
    np.testing.assert_array_equal(np.round(rrd_mission[order] * 1e9).astype(np.int64), stamps)
    np.testing.assert_allclose(rrd_mission[order], bag_t)
    dt = (rrd_log[order] - bag_log) * 1e-9
    assert np.max(np.abs(dt)) < 0.25, dt
    flight = store.reader(index="log_time", contents="/flight/altitude").to_arrow_table()
    assert len(flight) == n


def test_cockpit_frames_continue_after_a_backward_seek(tmp_path):
    """The player seeks back from T+ 40 s to T+ 10 s: the review draws a cockpit frame at the
    first step after the seek and then one per second, as the run's accounting expects (before,
    none until mission time passed 40 s again: the cockpit row was a LOSS, exit 1)."""
    steps = review_steps.synthetic_steps(81)  # 0..40 s at 2 Hz
    seek = [s for s in review_steps.synthetic_steps(81) if 10.0 <= s[0].mission_time <= 25.0]
    path = tmp_path / "seek.rrd"
    review = rv.record_steps(path, [*steps, *seek])
    times = [a.mission_time for a, *_ in (*steps, *seek)]
    assert review.cockpit_updates == cockpit_frames_expected(times, 1.0) == 41 + 16
    rows = rv.rows_per_entity(path)
    assert rows["/cockpit/readout"] == review.cockpit_updates
    from rerun.chunk import RrdReader

    chunks = [ch for ch in RrdReader(str(path)).stream() if ch.entity_path == "/cockpit/readout"]
    drawn = [
        d.total_seconds()
        for ch in chunks
        for d in ch.to_record_batch().column("mission_time").to_pylist()
    ]
    # the frames after the seek, at once (row order in the file is the batching's, not a time)
    assert sorted(drawn) == sorted([float(k) for k in range(41)] + [10.0 + k for k in range(16)])


def test_finished_rrd_is_compacted_with_the_same_rows(tmp_path):
    """A viewer loads a file chunk by chunk: the finished review is rewritten with merged chunks
    (rerun rrd optimize), rows, recording id and blueprint unchanged; a compaction that cannot
    run (a link planted at its temporary file) keeps the original and says why."""
    from rerun.chunk import RrdReader

    steps = review_steps.synthetic_steps(400)
    raw = rv.record_steps(tmp_path / "raw.rrd", steps, compact=False)
    assert raw.compaction == {}
    tiny = {"batch_tick_s": 0.01, "batch_steps": 20}  # worst case: small chunks
    review = rv.record_steps(tmp_path / "c.rrd", steps, **tiny)
    info = review.compaction
    assert "error" not in info, info
    assert 0 < info["bytes_after"] < info["bytes_before"], info
    assert info["bytes_after"] == (tmp_path / "c.rrd").stat().st_size
    uncompacted = rv.record_steps(tmp_path / "u.rrd", steps, **tiny, compact=False)
    assert uncompacted.compaction == {}
    chunks = {p: sum(1 for _ in RrdReader(str(tmp_path / p)).stream()) for p in ("u.rrd", "c.rrd")}
    assert chunks["c.rrd"] < chunks["u.rrd"] / 5, chunks
    assert rv.rows_per_entity(tmp_path / "c.rrd") == rv.rows_per_entity(tmp_path / "u.rrd")
    reader = RrdReader(str(tmp_path / "c.rrd"))
    assert len(reader.blueprints()) == 1 and len(reader.recordings()) == 1
    (tmp_path / "elsewhere").write_text("keep")
    (tmp_path / "d.rrd.compact").symlink_to(tmp_path / "elsewhere")
    planted = rv.record_steps(tmp_path / "d.rrd", steps)
    assert "error" in planted.compaction and (tmp_path / "elsewhere").read_text() == "keep"
    assert rv.rows_per_entity(tmp_path / "d.rrd") == rv.rows_per_entity(tmp_path / "raw.rrd")


@pytest.mark.parametrize("tick", [0.0, -1.0, float("nan")])
def test_a_batcher_tick_that_would_spin_a_core_is_refused(tmp_path, tick):
    with pytest.raises(ValueError, match="spinning a core"):
        rv.ReviewRecording(tmp_path / "r.rrd", batch_tick_s=tick)
    assert not (tmp_path / "r.rrd").exists()


def test_the_shortest_accepted_tick_leaves_no_thread_spinning(tmp_path):
    """A zero tick (the compaction test's "small chunks" once) left Rerun's batcher spinning a
    core after the recording was closed and deleted: the rest of that pytest worker's tests ran
    on one core. The shortest tick accepted leaves nothing hot."""
    review = rv.record_steps(
        tmp_path / "r.rrd", review_steps.synthetic_steps(50), batch_tick_s=rv.MIN_BATCH_TICK_S
    )
    del review
    assert hot_threads(window_s=0.5) == []


def _spin_until_matched(ex, *pubs, timeout: float = 20.0) -> None:
    """Spin ``ex`` until every publisher has a reader (at most ``timeout`` s)."""
    deadline = time.monotonic() + timeout
    while any(p.get_subscription_count() < 1 for p in pubs) and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.05)


@pytest.mark.parametrize("recorder", ["rerun_recorder", "mcap_recorder"])
def test_recorders_take_what_waits_without_a_wake(recorder, domain_id, tmp_path):
    """A subscription whose queue holds messages while the executor is never woken for it (the
    state a lost wait-set signal leaves: the recorder stuck at "received N of M" on that topic
    alone, the others going on) still gets them: the flush timer takes what is queued. Real
    DDS, the real node in this process; the fault injected is rclpy's own "already being
    handled" mark on that one subscription, which keeps it out of every wait set."""
    import rclpy
    from mcap.reader import make_reader
    from rclpy.executors import SingleThreadedExecutor
    from reentry_advisory.recorders.mcap_recorder import McapRecorder
    from reentry_advisory.recorders.rerun_recorder import RerunRecorder
    from reentry_advisory.ros import qos
    from reentry_advisory.ros.conversions import header
    from reentry_msgs.msg import FlightState, HandlingQualities, ModeLevel

    out = tmp_path / ("r.rrd" if recorder == "rerun_recorder" else "bag")
    args = ["--ros-args", "-p", f"output_path:={out}", "-p", "flush_interval:=0.2"]
    rclpy.init(args=args, domain_id=domain_id)
    try:
        rec = RerunRecorder() if recorder == "rerun_recorder" else McapRecorder()
        source = rclpy.create_node("poll_source")
        ex = SingleThreadedExecutor()
        ex.add_node(rec)
        ex.add_node(source)
        fs = source.create_publisher(FlightState, "/reentry/flight_state", qos.STREAM)
        hq = source.create_publisher(HandlingQualities, "/reentry/handling_qualities", qos.STREAM)
        _spin_until_matched(ex, fs, hq)
        rec.subs["/reentry/flight_state"]._executor_event = True  # never in a wait set again
        n = 40
        for k in range(n):
            t = 0.2 * k
            fs.publish(FlightState(header=header(t), sequence=k, mission_time=t, altitude=3e4))
            hq.publish(
                HandlingQualities(
                    header=header(t), sequence=k, mission_time=t, overall_level=1,
                    modes=[ModeLevel(name="roll", level=1, reason="tau_r")],
                )
            )  # fmt: skip
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and (
            rec.received["/reentry/flight_state"] < n
            or rec.received["/reentry/handling_qualities"] < n
        ):
            ex.spin_once(timeout_sec=0.05)
        assert rec.received["/reentry/handling_qualities"] == n
        assert rec.received["/reentry/flight_state"] == n, rec.received  # taken without a wake
        rec.close()
        if recorder == "rerun_recorder":
            rows = rv.rows_per_entity(out)
            assert rows["/recorder/reentry/flight_state"] == n
        else:
            with open(next(out.glob("*.mcap")), "rb") as f:
                summary = make_reader(f).get_summary()
            topics = {cid: ch.topic for cid, ch in summary.channels.items()}
            counts = summary.statistics.channel_message_counts
            assert {topics[c]: k for c, k in counts.items()}["/reentry/flight_state"] == n
    finally:
        rclpy.try_shutdown()


def test_a_lagging_rerun_recorder_moves_every_stream_forward_together(domain_id, tmp_path):
    """Found in CI (stop 30): a second Ctrl-C left a .rrd with 0 advisories beside its flight
    states (tests/ros/test_run_accounting.py, the second Ctrl-C). A recorder that fell behind took
    up to MAX_BATCH of each stream and logged them topic by topic: 200 flight states first, 10 s
    at that test's 50 ms per message. Now a poll logs what it took in mission-time order (a state
    before its answers), so a file finished early holds every stream up to the same time. Real
    DDS, the real node in this process; the stop is the second signal's ``hurry``."""
    import threading

    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from reentry_advisory.recorders.rerun_recorder import RerunRecorder
    from reentry_advisory.ros import qos
    from reentry_advisory.ros.conversions import header
    from reentry_msgs.msg import FlightState, StabilityAdvisory

    out = tmp_path / "r.rrd"
    rclpy.init(
        args=["--ros-args", "-p", f"output_path:={out}", "-p", "test_delay_s:=0.02"],
        domain_id=domain_id,
    )
    try:
        rec = RerunRecorder()
        source = rclpy.create_node("lag_source")
        ex = SingleThreadedExecutor()
        ex.add_node(source)  # the recorder is polled by hand below
        fs = source.create_publisher(FlightState, "/reentry/flight_state", qos.STREAM)
        st = source.create_publisher(StabilityAdvisory, "/reentry/stability", qos.STREAM)
        _spin_until_matched(ex, fs, st)
        n = 100  # 2 x 100 x 20 ms = 4 s to log; stopped after 1 s
        for k in range(n):
            t = 0.2 * k
            fs.publish(FlightState(header=header(t), sequence=k, mission_time=t, altitude=3e4))
            st.publish(
                StabilityAdvisory(
                    header=header(t), sequence=k, mission_time=t, valid=True, p=1.0,
                    window_time=[0.0], window_p=[1.0], window_valid=[True], window_source=[0],
                )
            )  # fmt: skip
        time.sleep(1.0)  # in the recorder's reader queues (DDS delivers in its own threads)
        threading.Timer(1.0, lambda: setattr(rec, "hurry", True)).start()
        rec._poll()
        rec.close()
        rows = rv.rows_per_entity(out)
        flown, answered = (
            rows["/recorder/reentry/flight_state"],
            rows["/recorder/reentry/stability"],
        )
        assert 10 < flown < n and abs(flown - answered) <= 1, rows
    finally:
        rclpy.try_shutdown()
