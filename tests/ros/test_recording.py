"""Recording over real DDS: mcap_recorder and bag_replay as separate processes.

The test process is the publisher (so it knows exactly what was sent); the recorder's file is
read back with two independent readers (mcap_ros2's decoder, rosbags' AnyReader).
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from tests.ros import suite
from tests.ros.harness import NodeProcess

SUITE = (
    "/clock",
    "/reentry/plan",
    "/reentry/flight_state",
    "/reentry/fix",
    "/reentry/stability",
    "/reentry/modes",
    "/reentry/handling_qualities",
    "/diagnostics",
)
RECORDER = "reentry_advisory: mcap_recorder"


def _messages(k: int) -> dict:
    """One message per per-sample topic for step k (distinct values per step)."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from reentry_advisory.ros.conversions import header, nav_sat_fix, stamp
    from reentry_msgs.msg import (
        FlightState,
        HandlingQualities,
        ModalState,
        Mode,
        ModeLevel,
        StabilityAdvisory,
    )
    from rosgraph_msgs.msg import Clock

    t = 0.1 * k
    state = FlightState(
        header=header(t), sequence=k, mission_time=t, xi=100.0 * k, speed=7000.0 - k,
        latitude=0.5 - 1e-3 * k, longitude=-1.0 + 2e-3 * k, altitude=8e4 - 10.0 * k,
    )  # fmt: skip
    out = {
        "/clock": Clock(clock=stamp(t)),
        "/reentry/flight_state": state,
        "/reentry/fix": nav_sat_fix(state),
        "/reentry/stability": StabilityAdvisory(
            header=header(t),
            sequence=k,
            mission_time=t,
            p=2.0 - 0.01 * k,
            valid=True,
            window_time=np.arange(-30.0, 61.0),
            window_p=np.linspace(0.0, 1.0, 91) * k,
            window_valid=[True] * 91,
            window_source=[0] * 30 + [1] + [2] * 60,
            look_ahead="plan",
        ),
        "/reentry/modes": ModalState(
            header=header(t),
            sequence=k,
            mission_time=t,
            valid=True,
            modes=[
                Mode(name="phugoid", kind=0, roots_real=[-0.01 * k], roots_imag=[0.05], level=1)
            ],
        ),
        "/reentry/handling_qualities": HandlingQualities(
            header=header(t),
            sequence=k,
            mission_time=t,
            modes=[ModeLevel(name="phugoid", level=1 + k % 4, reason=f"step {k}")],
            overall_level=1 + k % 4,
        ),
    }
    if k % 10 == 0:
        out["/diagnostics"] = DiagnosticArray(
            status=[
                DiagnosticStatus(
                    name="test_publisher",
                    message=f"k={k}",
                    values=[KeyValue(key="k", value=str(k))],
                )
            ]
        )
    return out


def _publishers(ros) -> dict:
    from diagnostic_msgs.msg import DiagnosticArray
    from reentry_advisory.ros import qos
    from reentry_msgs.msg import (
        FlightState,
        HandlingQualities,
        ModalState,
        StabilityAdvisory,
        TrajectoryPlan,
    )
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import NavSatFix

    types = {
        "/clock": (Clock, qos.CLOCK),
        "/reentry/plan": (TrajectoryPlan, qos.LATCHED),
        "/reentry/flight_state": (FlightState, qos.STREAM),
        "/reentry/fix": (NavSatFix, qos.STREAM),
        "/reentry/stability": (StabilityAdvisory, qos.STREAM),
        "/reentry/modes": (ModalState, qos.STREAM),
        "/reentry/handling_qualities": (HandlingQualities, qos.STREAM),
        "/diagnostics": (DiagnosticArray, qos.DIAGNOSTICS),
    }
    return {t: ros.node.create_publisher(cls, t, q) for t, (cls, q) in types.items()}


def _recorder_status(ros, name: str = RECORDER) -> dict:
    """Latest diagnostics of the status ``name`` (mcap_recorder's by default): {'level',
    'message', key: value...}, updated in place."""
    from diagnostic_msgs.msg import DiagnosticArray
    from reentry_advisory.ros import qos

    latest: dict = {}

    def on(msg):
        for s in msg.status:
            if s.name == name:
                latest.clear()
                latest.update({kv.key: kv.value for kv in s.values})
                latest.update(
                    level=int.from_bytes(s.level, "little")
                    if isinstance(s.level, bytes)
                    else int(s.level),
                    message=s.message,
                )

    ros.node.create_subscription(DiagnosticArray, "/diagnostics", on, qos.DIAGNOSTICS)
    return latest


def _start_recorder(domain_id, bag: Path, flush: float = 0.5, *extra: str) -> NodeProcess:
    rec = NodeProcess(
        "mcap_recorder",
        "-p", f"output_path:={bag}",
        "-p", f"flush_interval:={flush}",
        *extra,
        domain_id=domain_id,
    )  # fmt: skip
    rec.wait_for_line(lambda ln: "recording" in ln and "topics to" in ln, timeout=30)
    return rec


def _publish_run(ros, pubs, n: int, period: float = 0.004) -> dict[str, list]:
    """Publish the plan, then n steps at ~1/period Hz; returns what was sent per topic."""
    from reentry_advisory.ros import conversions

    from reentry_gms.io.trajectory_file import COLUMNS, Trajectory

    t = np.linspace(0.0, 10.0, 11)
    plan = conversions.plan_msg(Trajectory({c: t * (i + 1) for i, c in enumerate(COLUMNS)}, 71.14))
    sent: dict[str, list] = {t: [] for t in SUITE}
    pubs["/reentry/plan"].publish(plan)
    sent["/reentry/plan"].append(plan)
    for k in range(n):
        for topic, msg in _messages(k).items():
            pubs[topic].publish(msg)
            sent[topic].append(msg)
        ros.executor.spin_once(timeout_sec=period)
    return sent


def _wait_matched(ros, pubs, timeout=20.0) -> None:
    """Until every publisher has matched the mcap_recorder (suite.wait_readers: a volatile sample
    sent before the reader side matched is lost)."""
    for p in pubs.values():
        suite.wait_readers(ros, p, "mcap_recorder", timeout=timeout)


def _read_mcap_ros2(mcap: Path) -> dict[str, list]:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out: dict[str, list] = {}
    with open(mcap, "rb") as f:
        for _, ch, msg, decoded in make_reader(
            f, decoder_factories=[DecoderFactory()]
        ).iter_decoded_messages():
            out.setdefault(ch.topic, []).append((msg, decoded))
    return out


def test_recorder_bag_opens_with_two_readers_counts_and_payloads_match(ros, domain_id, tmp_path):
    """Also: /rosout is recorded, and extra topics by name: a std_msgs one with its type from the
    graph; an rmw-internal type and a topic nobody publishes are refused, one line each."""
    import json

    from rclpy.serialization import deserialize_message
    from reentry_advisory.bag import mcap_bag
    from reentry_advisory.recorders.runtime import SUITE_TOPICS
    from reentry_advisory.ros import qos
    from rmw_dds_common.msg import Gid
    from rosbags.highlevel import AnyReader
    from std_msgs.msg import String

    bag = tmp_path / "reentry_advisory"
    status = _recorder_status(ros)
    extra = ("/extra/note", "/extra/internal", "/extra/never")
    summary_file = tmp_path / "summary.json"
    note_pub = ros.node.create_publisher(String, "/extra/note", qos.STREAM)
    ros.node.create_publisher(Gid, "/extra/internal", qos.STREAM)
    rec = _start_recorder(
        domain_id, bag, 0.5,
        "-p", f"topics:=[{','.join([*SUITE_TOPICS, *extra])}]",
        "-p", f"summary_file:={summary_file}",
    )  # fmt: skip
    try:
        pubs = _publishers(ros)
        _wait_matched(ros, {**pubs, "/extra/note": note_pub})
        n = 300
        sent = _publish_run(ros, pubs, n)
        notes = [String(data=f"note {k}") for k in range(5)]
        for m in notes:
            note_pub.publish(m)
        total = sum(len(v) for v in sent.values()) + len(notes)
        assert ros.spin_until(lambda: int(status.get("received", 0)) >= total, timeout=20), status
        ros.spin_until(lambda: False, timeout=1.0)  # the recorder's own diagnostics count too
    finally:
        rc = rec.stop()
    assert rc == 0, rec.output
    assert "wrote" in rec.output
    refused = json.loads(summary_file.read_text())["not_recorded"]
    assert set(refused) == {"/extra/internal", "/extra/never"}, refused
    assert "rmw_dds_common is not a known interface package" in refused["/extra/internal"]
    assert refused["/extra/never"] == "no publisher appeared in the ROS graph"
    assert "/extra/internal: type rmw_dds_common/msg/Gid" in rec.output  # the one line

    mcap = bag / "reentry_advisory_0.mcap"
    assert (bag / "metadata.yaml").is_file()
    # reader 1: mcap + mcap_ros2 decoder
    got = _read_mcap_ros2(mcap)
    for topic in SUITE:
        msgs = got.get(topic, [])
        if topic == "/diagnostics":  # the recorder's own status is recorded too
            msgs = [(m, d) for m, d in msgs if d.status[0].name != RECORDER]
        assert len(msgs) == len(sent[topic]), topic
        # rclpy decodes each recorded payload to the published message (bytes may differ in
        # CDR padding, which rclpy leaves uninitialised)
        cls = type(sent[topic][0])
        for (m, _), s in zip(msgs, sent[topic], strict=True):
            assert deserialize_message(bytes(m.data), cls) == s, topic
    assert [d.data for _, d in got["/extra/note"]] == [m.data for m in notes]
    assert "/extra/internal" not in got and "/extra/never" not in got
    logged = [(d.name, d.msg) for _, d in got["/rosout"]]  # the recorder's own log lines
    assert any(name == "mcap_recorder" and "topics to" in text for name, text in logged), logged
    assert any("/extra/internal: type" in text for _, text in logged), logged
    dec = [d for _, d in got["/reentry/stability"]]
    assert [d.p for d in dec] == [s.p for s in sent["/reentry/stability"]]
    assert list(dec[123].window_p) == list(sent["/reentry/stability"][123].window_p)
    hq = [d for _, d in got["/reentry/handling_qualities"]]
    assert [d.modes[0].reason for d in hq] == [f"step {k}" for k in range(n)]
    assert got["/reentry/plan"][0][1].source == sent["/reentry/plan"][0].source

    # reader 2: rosbags on the bag folder (metadata.yaml, RIHS01 checked against the schemas)
    with AnyReader([bag]) as r:
        conns = {c.topic: c for c in r.connections}
        assert set(conns) == {*SUITE, "/rosout", "/extra/note"}
        for topic in SUITE:
            extra = (
                len(got["/diagnostics"]) - len(sent["/diagnostics"])
                if topic == "/diagnostics"
                else 0
            )
            assert conns[topic].msgcount == len(sent[topic]) + extra, topic
            assert conns[topic].digest == mcap_bag.type_hash(conns[topic].msgtype)
        fs = [
            r.deserialize(raw, c.msgtype)
            for c, _, raw in r.messages([conns["/reentry/flight_state"]])
        ]
        assert [m.speed for m in fs] == [s.speed for s in sent["/reentry/flight_state"]]
        st = [
            r.deserialize(raw, c.msgtype) for c, _, raw in r.messages([conns["/reentry/stability"]])
        ]
        np.testing.assert_array_equal(st[200].window_p, sent["/reentry/stability"][200].window_p)
        # offered QoS as the publishers offered it (queried from the graph)
        assert (
            conns["/reentry/plan"].ext.offered_qos_profiles[0].durability.name == "TRANSIENT_LOCAL"
        )
    # std_msgs/Header (REP 105 frames) and the standard NavSatFix, as decoded by mcap_ros2
    assert got["/reentry/plan"][0][1].header.frame_id == "earth"
    for topic in ("/reentry/flight_state", "/reentry/fix", "/reentry/stability"):
        d = got[topic][42][1]
        assert d.header.frame_id == "base_link", topic
        assert (d.header.stamp.sec, d.header.stamp.nanosec) == (4, 200_000_000), topic
    fix = got["/reentry/fix"][42][1]
    assert fix.latitude == pytest.approx(np.degrees(0.5 - 0.042), abs=1e-12)
    assert fix.longitude == pytest.approx(np.degrees(-1.0 + 0.084), abs=1e-12)
    assert fix.altitude == 8e4 - 420.0 and fix.status.status == 0  # STATUS_FIX
    _assert_rerun_reads_fix_as_geopoints(mcap, tmp_path / "fix.rrd", sent["/reentry/fix"])


def _assert_rerun_reads_fix_as_geopoints(mcap: Path, rrd: Path, sent: list) -> None:
    """Rerun's own MCAP importer (`rerun mcap convert`, no converter of ours) turns
    /reentry/fix into GeoPoints [deg] (its map view) on the header-stamp timeline."""
    import sys

    from rerun.chunk import RrdReader

    rerun = Path(sys.executable).with_name("rerun")
    p = subprocess.run(
        [str(rerun), "mcap", "convert", str(mcap), "-o", str(rrd)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr
    points, stamps = [], []
    for ch in RrdReader(str(rrd)).stream():
        batch = ch.to_record_batch()
        if ch.entity_path == "/reentry/fix" and "GeoPoints:positions" in batch.schema.names:
            points += batch.column("GeoPoints:positions").to_pylist()
            stamps += batch.column("ros2_timestamp").cast("int64").to_pylist()
    order = np.argsort(stamps)
    got = np.array([points[i][0] for i in order])
    want = np.array([(m.latitude, m.longitude) for m in sent])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    assert stamps[order[1]] == 100_000_000  # the header stamp: mission time 0.1 s


def test_sigkill_then_recover_gets_everything_older_than_the_flush_interval(
    ros, domain_id, tmp_path
):
    """Publish at 100 Hz, SIGKILL the recorder mid-run: `mcap recover` gets back every message
    published more than flush_interval (+ 0.3 s delivery/timer slack) before the kill."""
    import subprocess

    from tests.ros.harness import ROOT

    flush, slack = 0.5, 0.3
    bag = tmp_path / "killed"
    rec = _start_recorder(domain_id, bag, flush, "-p", "topics:=[/reentry/flight_state]")
    pubs = _publishers(ros)
    pub = pubs["/reentry/flight_state"]
    assert ros.spin_until(lambda: pub.get_subscription_count() >= 1, timeout=20)
    sent_at: list[float] = []
    t_end = time.monotonic() + 3.0
    k = 0
    while time.monotonic() < t_end:
        pub.publish(_messages(k)["/reentry/flight_state"])
        sent_at.append(time.monotonic())
        k += 1
        ros.executor.spin_once(timeout_sec=0.01)
    rec.proc.send_signal(signal.SIGKILL)
    t_kill = time.monotonic()
    rec.wait(timeout=10)
    broken = bag / "killed_0.mcap"
    assert not (bag / "metadata.yaml").exists()  # it really died mid-file
    fixed = tmp_path / "fixed.mcap"
    p = subprocess.run(
        [
            str(ROOT / "bin" / "reentry-advisory"),
            "mcap",
            "recover",
            str(broken),
            "--out",
            str(fixed),
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert p.returncode == 0, p.stderr
    from reentry_advisory.bag.mcap_bag import open_bag

    got = [m for _, m in _read_mcap_ros2(fixed)["/reentry/flight_state"]]
    seqs = [m.sequence for m in got]
    assert seqs == list(range(len(seqs))), "recovered messages are not a gap-free prefix"
    must = sum(1 for t in sent_at if t < t_kill - flush - slack)
    assert len(seqs) >= must, f"recovered {len(seqs)} of {k}; {must} were older than the bound"
    assert len(seqs) < k  # the open chunk was lost: the test did kill mid-chunk
    assert open_bag(fixed).counts == {"/reentry/flight_state": len(seqs)}
    print(f"sent {k}, recovered {len(seqs)}, bound {must}")


def test_unwritable_output_and_full_disk_are_reported_and_the_suite_keeps_running(
    ros, domain_id, tmp_path, synthetic_trajectory_csv
):
    from reentry_advisory.ros import qos
    from reentry_msgs.msg import FlightState

    # (a) the output folder cannot be created (its parent is a file)
    blocker = tmp_path / "not_a_dir"
    blocker.write_text("x")
    status = _recorder_status(ros)
    rec = _start_recorder_failing(domain_id, blocker / "bag")
    # (b) the disk is full: the bag folder is a 16 KiB tmpfs (ENOSPC at the first flush; a
    # symlink to /dev/full is refused as a planted link, tests/hostile/test_output_paths.py)
    full = tmp_path / "full"
    full.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=16k", "tmpfs", str(full)]).returncode:
        pytest.skip("a full disk needs a small tmpfs: mount -t tmpfs needs root")
    rec_full = NodeProcess(
        "mcap_recorder", "-p", f"output_path:={full}", "-p", "flush_interval:=0.2",
        "-r", "__node:=mcap_recorder_full", domain_id=domain_id,
    )  # fmt: skip
    states: list = []
    ros.node.create_subscription(FlightState, "/reentry/flight_state", states.append, qos.STREAM)
    player = NodeProcess(
        "trajectory_player", "-p", f"trajectory_file:={synthetic_trajectory_csv}",
        "-p", "real_time_factor:=5.0", domain_id=domain_id,
    )  # fmt: skip
    try:
        assert ros.spin_until(lambda: status.get("level") == 2, timeout=20), status
        assert "cannot open bag" in status["message"] and str(blocker) in status["message"]
        rec_full.wait_for_line(lambda ln: "No space left on device" in ln, timeout=20)
        n = len(states)
        assert ros.spin_until(lambda: len(states) > n + 10, timeout=20), player.output
        assert rec.proc.poll() is None and rec_full.proc.poll() is None  # both still running
    finally:
        player.stop()
        assert rec.stop() == 0
        rec_full.stop()
        subprocess.run(["umount", str(full)])
    assert "ERROR" in rec.output and "not recording" in rec.output


def _start_recorder_failing(domain_id, bag: Path) -> NodeProcess:
    rec = NodeProcess("mcap_recorder", "-p", f"output_path:={bag}", domain_id=domain_id)
    rec.wait_for_line(lambda ln: "not recording" in ln, timeout=30)
    return rec


def test_replay_republishes_the_recording_byte_for_byte_in_order(ros, domain_id, tmp_path):
    """bag_replay (via `reentry-advisory replay`) sends every recorded message, bytes unchanged
    (up to the trailing CDR alignment padding), in order, latched plan first, /clock as recorded."""
    from rclpy.serialization import serialize_message
    from reentry_advisory.bag import mcap_bag
    from reentry_advisory.ros import qos

    from tests.ros.harness import ROOT, ros_env

    bag = tmp_path / "rec"
    w = mcap_bag.BagWriter(bag)
    topics = ("/clock", "/reentry/flight_state", "/reentry/stability")
    types = {
        "/clock": "rosgraph_msgs/msg/Clock",
        "/reentry/flight_state": "reentry_msgs/msg/FlightState",
        "/reentry/stability": "reentry_msgs/msg/StabilityAdvisory",
    }
    for t in topics:
        w.add_topic(t, types[t], [mcap_bag.qos(depth=1000)])
    from reentry_advisory.ros.conversions import plan_msg

    from reentry_gms.io.trajectory_file import COLUMNS, Trajectory

    w.add_topic(
        "/reentry/plan",
        "reentry_msgs/msg/TrajectoryPlan",
        [mcap_bag.qos(depth=1, transient_local=True)],
    )
    tt = np.linspace(0.0, 5.0, 6)
    plan = plan_msg(Trajectory({c: tt for c in COLUMNS}, 71.14), source="test-plan")
    n = 200
    expected: dict[str, list[bytes]] = {t: [] for t in topics}
    for k in range(n):
        for t in topics:
            data = serialize_message(_messages(k)[t])
            w.write(t, data, 10**9 + k * 20_000_000 + topics.index(t))
            expected[t].append(data)
        if k == 50:  # recorded late: replay must still send it first
            plan_bytes = serialize_message(plan)
            w.write("/reentry/plan", plan_bytes, 10**9 + k * 20_000_000 + 5)
    w.close()

    from diagnostic_msgs.msg import DiagnosticArray  # noqa: F401  (type support loaded)
    from reentry_msgs.msg import FlightState, StabilityAdvisory, TrajectoryPlan
    from rosgraph_msgs.msg import Clock

    got: dict[str, list[bytes]] = {t: [] for t in (*topics, "/reentry/plan")}
    order: list[str] = []

    def sub(t, cls, q):
        ros.node.create_subscription(
            cls, t, lambda d, t=t: (got[t].append(d), order.append(t)), q, raw=True
        )

    sub("/clock", Clock, qos.CLOCK)
    sub("/reentry/flight_state", FlightState, qos.STREAM)
    sub("/reentry/stability", StabilityAdvisory, qos.STREAM)
    sub("/reentry/plan", TrajectoryPlan, qos.LATCHED)
    import subprocess

    p = subprocess.Popen(
        # --start-delay: the replay's publishers see our readers before our readers have matched
        # them; a latched plan sent in that gap arrives late (as a late joiner), after states.
        [str(ROOT / "bin" / "reentry-advisory"), "replay", str(bag), "--rate", "2",
         "--wait-for-subscribers", "1", "--start-delay", "1.0"],
        env=ros_env(domain_id), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    try:
        ok = ros.spin_until(lambda: len(got["/reentry/stability"]) >= n, timeout=40)
        out = p.communicate(timeout=20)[0]
    finally:
        if p.poll() is None:
            p.kill()
    assert ok, out
    assert p.returncode == 0, out
    for t in topics:
        assert len(got[t]) == len(expected[t]), t
        for a, b in zip(got[t], expected[t], strict=True):
            # identical bytes; the wire may append CDR's alignment padding (to 4 bytes)
            assert a[: len(b)] == b and a[len(b) :] == bytes(len(a) - len(b)) and len(a) % 4 == 0
    assert [p[: len(plan_bytes)] for p in got["/reentry/plan"]] == [plan_bytes]
    assert order.index("/reentry/plan") < order.index("/reentry/flight_state")
    assert "replaying" in out and "end of recording" in out


def test_replay_keeps_what_a_stopped_reader_has_not_acknowledged_yet(ros, domain_id, tmp_path):
    """Found in CI (stop 30): a rerun_recorder fed by `ros2 run ... bag_replay` (rate 40) on a
    loaded machine held 817 of 1201 advisories, and both exited 0. bag_replay's stream writers
    kept 1000 samples (KEEP_LAST): a reader whose DDS thread is starved (the recorders are
    niced) loses those overwritten before it acknowledged them (qos.STREAM says why its depth is
    20,000). Here a real rerun_recorder is stopped (SIGSTOP) through a burst of 3000 flight
    states; resumed, it records every one."""
    import json

    from rclpy.serialization import serialize_message
    from reentry_advisory.bag import mcap_bag
    from reentry_advisory.ros import qos
    from reentry_msgs.msg import FlightState

    from reentry_gms.review.recording import rows_per_entity
    from tests.ros.harness import ROOT, ros_env

    burst = 3000
    bag = tmp_path / "burst"
    w = mcap_bag.BagWriter(bag)
    w.add_topic(
        "/reentry/flight_state", "reentry_msgs/msg/FlightState", [mcap_bag.qos(depth=20000)]
    )
    w.write("/reentry/flight_state", serialize_message(_messages(0)["/reentry/flight_state"]), 0)
    for k in range(1, burst + 1):  # 4 s after the first state (time to stop the reader): 0.3 s
        state = _messages(k)["/reentry/flight_state"]
        w.write("/reentry/flight_state", serialize_message(state), 4 * 10**9 + k * 100_000)
    w.close()
    n = burst + 1
    got: list = []
    ros.node.create_subscription(FlightState, "/reentry/flight_state", got.append, qos.STREAM)
    summary = tmp_path / "summary.json"
    rec = NodeProcess(
        "rerun_recorder", "-p", f"output_path:={tmp_path / 'r.rrd'}",
        "-p", f"summary_file:={summary}", "-p", "diagnostics_period_s:=0.1", domain_id=domain_id,
    )  # fmt: skip
    heard = _recorder_status(ros, "reentry_advisory: rerun_recorder")
    rec.wait_for_line(lambda ln: "logging the review" in ln, timeout=30)
    replay = subprocess.Popen(
        [str(ROOT / "bin" / "reentry-advisory"), "replay", str(bag), "--wait-for-subscribers", "2"],
        env=ros_env(domain_id), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    try:
        first = "received /reentry/flight_state"
        assert ros.spin_until(lambda: heard.get(first) == "1", timeout=30), heard
        os.kill(rec.proc.pid, signal.SIGSTOP)  # within the 4 s before the burst
        assert len(got) == 1, "the burst came before the reader was stopped"
        assert ros.spin_until(lambda: len(got) == n, timeout=30), len(got)
        time.sleep(1.0)  # everything published, the stopped reader has acknowledged none of it
        os.kill(rec.proc.pid, signal.SIGCONT)
        out = replay.communicate(timeout=60)[0]
    finally:
        os.kill(rec.proc.pid, signal.SIGCONT)
        if replay.poll() is None:
            replay.kill()
    assert replay.returncode == 0, out
    assert rec.stop(timeout=30) == 0, rec.output
    received = json.loads(summary.read_text())["received"]
    assert received["/reentry/flight_state"] == n, (received, rec.output)
    assert rows_per_entity(tmp_path / "r.rrd")["/recorder/reentry/flight_state"] == n


def _read_bag(bag: Path, topics: tuple[str, ...]) -> dict[str, list]:
    """rclpy-decoded messages per topic, in file (log-time) order."""
    from rclpy.serialization import deserialize_message
    from reentry_advisory.bag.mcap_bag import open_bag
    from reentry_msgs.msg import HandlingQualities, ModalState, StabilityAdvisory

    cls = {
        "/reentry/stability": StabilityAdvisory,
        "/reentry/modes": ModalState,
        "/reentry/handling_qualities": HandlingQualities,
    }
    out: dict[str, list] = {t: [] for t in topics}
    for m in open_bag(bag).messages(list(topics)):
        out[m.topic].append(deserialize_message(m.data, cls[m.topic]))
    return out


# Mode fields that are components (or reciprocals) of the roots: compared on the mode's root
# scale |k|, not relative to themselves (Re k of the consistent phugoid is ~1e-4 of |k|: a
# round-off of |k| is ~1e-4 relative of Re k; tests/core/test_stability_batch.py does the same).
ROOT_SCALED = ("roots_real", "roots_imag", "zeta_omega_n")
RECIPROCAL = ("time_constant", "time_to_double")


def _fields_differing(a, b, rel: float = 0.0, prefix: str = "") -> list[str]:
    """The (nested) message fields in which a and b differ, with both values; floats within
    ``rel`` (relative; a Mode's root components on the scale of its roots) count as equal."""
    scale = 0.0
    if hasattr(a, "roots_real") and hasattr(a, "roots_imag"):  # reentry_msgs/Mode
        scale = max((math.hypot(u, v) for u, v in zip(a.roots_real, a.roots_imag, strict=False)),
                    default=0.0)  # fmt: skip

    def same(x, y, name: str = "") -> bool:
        if isinstance(x, float) and isinstance(y, float):
            if x == y:
                return True
            if scale and name in RECIPROCAL and x and y:
                x, y = 1.0 / x, 1.0 / y
            abs_tol = rel * scale if name in ROOT_SCALED + RECIPROCAL else 0.0
            return math.isclose(x, y, rel_tol=rel, abs_tol=abs_tol)
        return x == y

    out = []
    for name in a.get_fields_and_field_types():
        x, y = getattr(a, name), getattr(b, name)
        if hasattr(x, "get_fields_and_field_types"):
            out += _fields_differing(x, y, rel, f"{prefix}{name}.")
        elif isinstance(x, list) and x and hasattr(x[0], "get_fields_and_field_types"):
            if len(x) != len(y):
                out.append(f"{prefix}{name}: {len(x)} vs {len(y)} items")
            for k, (u, v) in enumerate(zip(x, y, strict=False)):
                out += _fields_differing(u, v, rel, f"{prefix}{name}[{k}].")
        elif hasattr(x, "__len__") and not isinstance(x, str):
            if len(x) != len(y) or not all(
                same(float(u), float(v), name) for u, v in zip(x, y, strict=True)
            ):
                out.append(f"{prefix}{name}: {list(x)!r} vs {list(y)!r}")
        elif not same(x, y, name):
            out.append(f"{prefix}{name}: {x!r} vs {y!r}")
    return out


@pytest.mark.slow
def test_replay_into_fresh_analyzer_and_monitor_reproduces_recorded_outputs(
    ros, domain_id, tmp_path
):
    """Live: player -> gms_analyzer -> hq_monitor, all recorded. Replay the recorded plan, /clock
    and flight states (`reentry-advisory replay`) into a fresh analyzer and monitor running on
    sim time: their stability and HQ messages equal the recorded ones exactly, the modes to 1e-12
    relative (below)."""
    import subprocess

    from std_srvs.srv import Trigger

    from tests.ros.harness import ROOT, ros_env

    outputs = ("/reentry/stability", "/reentry/modes", "/reentry/handling_qualities")
    live_bag, replay_bag = tmp_path / "live", tmp_path / "replayed"
    params = ROOT / "config" / "advisory.yaml"
    common = ("--params-file", str(params))

    def analyzer_and_monitor(*extra: str) -> list[NodeProcess]:
        return [
            NodeProcess(exe, *common, *extra, domain_id=domain_id)
            for exe in ("gms_analyzer", "hq_monitor")
        ]

    def wait_plan(nodes: list[NodeProcess]) -> None:
        for n in nodes:
            n.wait_for_line(lambda ln: "plan analysed" in ln, timeout=90)

    def stop_all(nodes: list[NodeProcess]) -> None:
        for n in nodes:
            n.stop()

    # ---- live run ------------------------------------------------------------------------------
    rec = _start_recorder(domain_id, live_bag, 0.5)
    nodes = analyzer_and_monitor()
    player = NodeProcess(
        "trajectory_player", *common, "-p", "start_time:=200.0", "-p", "end_time:=230.0",
        "-p", "real_time_factor:=5.0", "-p", "start_paused:=true", "-p", "exit_at_end:=true",
        "-p", "min_subscribers:=2", domain_id=domain_id,
    )  # fmt: skip
    try:
        wait_plan(nodes)
        client = ros.node.create_client(Trigger, "/trajectory_player/resume")
        assert client.wait_for_service(timeout_sec=30)
        fut = client.call_async(Trigger.Request())
        assert ros.spin_until(fut.done, timeout=20) and fut.result().success
        assert player.wait(timeout=90) == 0, player.output
        ros.spin_until(lambda: False, timeout=3.0)  # analyzer and monitor drain
    finally:
        player.stop()
        stop_all(nodes)
        rec.stop()
    live = _read_bag(live_bag, outputs)
    n = len(live["/reentry/stability"])
    from reentry_advisory.bag.mcap_bag import open_bag

    states = open_bag(live_bag).counts["/reentry/flight_state"]
    assert n > 100 and n == states and all(len(v) == n for v in live.values()), (
        states,
        {k: len(v) for k, v in live.items()},
    )

    # ---- replay into fresh nodes on sim time ---------------------------------------------------
    rec2 = _start_recorder(domain_id, replay_bag, 0.5, "-p", f"topics:=[{','.join(outputs)}]")
    fresh = analyzer_and_monitor("-p", "use_sim_time:=true")
    cli = [str(ROOT / "bin" / "reentry-advisory"), "replay", str(live_bag)]
    try:
        # 1. the latched plan alone (both nodes subscribe to it), until both have analysed it
        for n in fresh:  # their plan subscriptions exist (node start-up is slow on a busy machine)
            n.wait_for_line(lambda ln: "ready" in ln, timeout=90)
        p1 = subprocess.run(
            [*cli, "--topics", "/reentry/plan", "--wait-for-subscribers", "2",
             "--wait-timeout", "60"],
            env=ros_env(domain_id), capture_output=True, text=True, timeout=120,
        )  # fmt: skip
        assert p1.returncode == 0, p1.stdout + p1.stderr
        wait_plan(fresh)
        # 2. /clock and the flight states at the recorded pace
        p2 = subprocess.run(
            [*cli, "--topics", "/clock", "/reentry/flight_state", "--wait-for-subscribers", "1"],
            env=ros_env(domain_id), capture_output=True, text=True, timeout=120,
        )  # fmt: skip
        assert p2.returncode == 0, p2.stdout + p2.stderr
        ros.spin_until(lambda: False, timeout=3.0)
    finally:
        stop_all(fresh)
        rec2.stop()
    replayed = _read_bag(replay_bag, outputs)
    for topic in outputs:
        a, b = live[topic], replayed[topic]
        assert len(b) == len(a), (topic, len(b), len(a))
        diff = [k for k, (x, y) in enumerate(zip(a, b, strict=True)) if x != y]
        if diff and topic == "/reentry/stability":
            dp = max(abs(a[k].p - b[k].p) for k in diff)
            raise AssertionError(
                f"{topic}: {len(diff)} of {n} differ (first {diff[:5]}, max |dP| {dp})"
            )
        # Modes: the roots of a catch-up batch (StabilityModel.analyze_states) equal a single
        # evaluate's to 1e-12, not bit for bit, and how states batch depends on the machine's
        # load (found: 2 of 151 differing by 1e-15 relative when busy); all else exactly.
        bad = {k: f for k in diff if (f := _fields_differing(a[k], b[k], rel=1e-12))}
        assert not bad, f"{topic}: {len(bad)} of {len(a)} messages differ: {list(bad.items())[:2]}"


def test_one_stop_signal_ends_the_drain_while_diagnostics_keep_coming(ros, domain_id, tmp_path):
    """Reproduces a CI failure: the launcher sets every node's diagnostics_period_s to 0.5 s, so
    at shutdown /diagnostics (the other recorder's, the recorder's own) arrives more often than
    the drain's idle limit (0.5 s). The drain waited for an idle /diagnostics, never ended, and
    the launcher killed the recorder 120 s after its one SIGINT: the bag had no footer. Only the
    suite's data topics keep the drain going; /diagnostics never does."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from mcap.reader import make_reader

    bag = tmp_path / "bag"
    rec = _start_recorder(domain_id, bag, 0.5, "-p", "diagnostics_period_s:=0.1")
    pubs = _publishers(ros)
    _wait_matched(ros, pubs)
    _publish_run(ros, pubs, 20)
    status = DiagnosticStatus(name="another node")

    def chatter():  # what other nodes keep publishing while the recorder is being stopped
        pubs["/diagnostics"].publish(DiagnosticArray(status=[status]))

    ros.node.create_timer(0.1, chatter)
    ros.spin_until(lambda: False, timeout=1.0)
    t0 = time.monotonic()
    rec.proc.send_signal(signal.SIGINT)  # one signal, as the launcher sends
    assert ros.spin_until(lambda: rec.proc.poll() is not None, timeout=20.0), (
        f"recorder still draining {time.monotonic() - t0:.1f} s after one SIGINT:\n{rec.output}"
    )
    rec.wait()
    assert rec.proc.returncode == 0, rec.output
    with open(next(bag.glob("*.mcap")), "rb") as f:
        summary = make_reader(f).get_summary()  # a finished file: footer and summary
    assert summary is not None and summary.statistics.message_count >= 20 * 6
