"""Nothing recorded is lost silently: the launcher's accounting over real runs.

Every test runs `reentry-advisory launch` as a real process (all nodes as processes over DDS)
and reads its table, its run_summary.json and the files themselves (the bag with `mcap`, the
.rrd with Rerun's reader).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest

from tests.ros.harness import ROOT, new_domain_id

WINDOW = ("--start-time", "200", "--end-time", "330")  # 651 states at 5 Hz
WINDOW_STATES = 651
WINDOW_10HZ = ("--start-time", "200", "--end-time", "265", "--rate", "10")  # 651 states too
ENTRY_STATES_5HZ = 10168  # the default plan, ghame_min_heat: 0..2033.59 s at 5 Hz


def _launch_cmd(out: Path, domain: int | None, *args: str) -> list[str]:
    """The launch command; domain None: no --domain-id (the caller exports ROS_DOMAIN_ID)."""
    return [
        sys.executable, "-m", "reentry_advisory.cli", "launch", "--out", str(out),
        *(() if domain is None else ("--domain-id", str(domain))), *args,
    ]  # fmt: skip


def _launch(out: Path, *args: str, timeout: float = 900.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        _launch_cmd(out, new_domain_id(), *args),
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def _summary(out: Path) -> dict:
    return json.loads((out / "run_summary.json").read_text())


def _rows(doc: dict) -> dict[str, dict]:
    return {r["topic"]: r for r in doc["rows"]}


def assert_complete(r: subprocess.CompletedProcess, out: Path, n_states: int) -> dict:
    """Exit 0, no LOSS, and every cell of the table equal to what was published."""
    text = r.stdout + r.stderr
    assert r.returncode == 0, text
    assert "LOSS" not in text and "FAILED" not in text, text
    assert "== accounting: messages per topic" in text
    doc = _summary(out)
    assert doc["complete"] and doc["exit_code"] == 0 and doc["states"] == n_states
    rows = _rows(doc)
    for topic in (
        "/reentry/flight_state",
        "/reentry/fix",
        "/reentry/stability",
        "/reentry/modes",
        "/reentry/handling_qualities",
    ):
        assert rows[topic]["published"] == n_states, rows[topic]
    for row in rows.values():
        if row["published"] is None:  # /rosout, --record-topic: bag only, said so
            assert row["note"] and row["expected"] is None, row
            continue
        for col in ("analyzer", "monitor", "bag", "rrd"):
            if row[col] is not None:
                assert row[col] == row["published"], row
    assert rows["/reentry/plan"]["bag"] == 1 and rows["/clock"]["bag"] > 0
    assert rows["/rosout"]["bag"] > 0  # every node's log lines are in the bag
    assert rows["/rosout"]["rrd"] > 0  # and in the .rrd's text log (/recorder/rosout marks)
    return doc


def _read_back(out: Path) -> tuple[dict[str, int], dict[str, int]]:
    """Independent readers: message counts of the bag (mcap) and rows of the .rrd (rerun)."""
    from mcap.reader import make_reader

    from reentry_gms.review.recording import rows_per_entity

    mcap = out / "reentry_advisory" / "reentry_advisory_0.mcap"
    with open(mcap, "rb") as f:
        summary = make_reader(f).get_summary()
    by_id = {cid: ch.topic for cid, ch in summary.channels.items()}
    bag = {by_id[c]: n for c, n in summary.statistics.channel_message_counts.items()}
    return bag, rows_per_entity(out / "reentry_advisory.rrd")


@pytest.mark.slow
@pytest.mark.timeout(1200)  # a whole entry with recorders: ~4-7 min measured at load 10-24
def test_default_run_with_a_busy_core_is_complete_in_bag_and_rrd(tmp_path):
    """The default run (whole entry, 5 Hz, 100x, both recorders) while a busy process occupies
    one of the two cores for its whole duration: every flight state is in the bag, every
    stability step in the .rrd (scalars and roots), the cockpit at 1 s cadence, and the table
    says so (found: a .rrd with 5,178 of 9,822 steps and a bag ending at t = 1409.8 s, both with
    exit 0). One run serves both of the issue's cases: a quiet machine is the easier one."""
    out = tmp_path / "nested" / "run"  # a non-existent --out is created
    busy = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        r = _launch(out)
    finally:
        busy.kill()
        busy.wait()
    doc = assert_complete(r, out, ENTRY_STATES_5HZ)
    bag, rrd = _read_back(out)
    n = ENTRY_STATES_5HZ
    for topic in (
        "/reentry/flight_state",
        "/reentry/fix",
        "/reentry/stability",
        "/reentry/modes",
        "/reentry/handling_qualities",
    ):
        assert bag[topic] == n, (topic, bag[topic])
    assert rrd["/recorder/reentry/stability"] == n
    assert rrd["/stability/zero"] == n + 1  # one row of the P series per step (+ static style)
    for mode in ("short_period", "phugoid", "roll", "spiral", "dutch_roll"):
        assert rrd[f"/roots/{mode}"] == n + 1, mode
    cockpit = _rows(doc)["cockpit frames"]
    assert rrd["/cockpit/readout"] == cockpit["published"] == 2035  # 0, 1, ..., 2033 s + the last
    rid = doc["recorders"]["rerun_recorder"]["recording_id"]
    assert str(uuid.UUID(rid)) == rid  # a fresh id per run, not a fixed name


def test_slow_recorders_at_10hz_with_a_busy_core_still_end_complete_just_later(tmp_path):
    """Both recorders made slow on purpose (test_delay_s per message), 10 Hz at 100x, and a busy
    process on one of the two cores: the launcher waits until the recorders hold what was
    published; they finish after the player, complete (the issue's "same for 10 Hz at 100x" on
    a window of the entry). Also: an exported ROS_DOMAIN_ID is the run's domain (no
    --domain-id); --record-topic: /parameter_events (rcl_interfaces, from the graph) is
    recorded, a topic nobody publishes is one line."""
    out, domain = tmp_path / "run", new_domain_id()
    busy = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        r = subprocess.run(
            _launch_cmd(
                out, None, *WINDOW_10HZ, "--rtf", "100", "--no-standby",
                "--node-param", "mcap_recorder:test_delay_s:=0.002",
                "--node-param", "rerun_recorder:test_delay_s:=0.01",
                "--record-topic", "/parameter_events", "--record-topic", "no/such/topic",
            ),
            cwd=ROOT, capture_output=True, text=True, timeout=900,
            env={**os.environ, "ROS_DOMAIN_ID": str(domain)},
        )  # fmt: skip
    finally:
        busy.kill()
        busy.wait()
    assert r.stdout.startswith(f"launch: ROS_DOMAIN_ID={domain} "), r.stdout[:300]
    doc = assert_complete(r, out, WINDOW_STATES)
    rows = _rows(doc)
    assert rows["/parameter_events"]["note"].startswith("bag only"), rows["/parameter_events"]
    assert rows["/no/such/topic"]["bag"] == 0
    assert rows["/no/such/topic"]["note"] == (
        "not recorded: no publisher appeared in the ROS graph"
    )
    assert "launch: --record-topic /no/such/topic: not recorded: no publisher" in r.stdout
    # the producers log through the rclpy logger: their lines are in the bag's /rosout (not
    # required of the final summary, logged at shutdown: the launcher reads it from the console)
    from rcl_interfaces.msg import Log
    from rclpy.serialization import deserialize_message
    from reentry_advisory.bag.mcap_bag import open_bag

    bag = open_bag(out / "reentry_advisory")
    logs = [deserialize_message(m.data, Log) for m in bag.messages(["/rosout"])]
    names = {log.name for log in logs}
    assert {"trajectory_player", "gms_analyzer", "hq_monitor"} <= names, names
    # 651 x 3 messages at >= 10 ms each: at least 19 s of logging; the player took ~7 s.
    assert doc["wall_s"]["record_drain"] > 5.0, doc["wall_s"]
    assert "waiting for rerun_recorder" in r.stdout


def _node_pid(exe: str, domain: int, timeout: float = 120.0) -> int:
    """The pid of the node's process on the domain (not a warm standby: launcher/standby.py)."""
    exe_dir = str(ROOT / "ros_ws" / "install" / "reentry_advisory" / "lib" / "reentry_advisory")
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for proc in Path("/proc").iterdir():
            if not proc.name.isdigit():
                continue
            try:
                cmd = (proc / "cmdline").read_bytes().split(b"\0")
                env = (proc / "environ").read_bytes().split(b"\0")
            except OSError:
                continue
            if (
                any(c.decode(errors="replace").endswith(f"{exe_dir}/{exe}") for c in cmd[:2])
                and f"ROS_DOMAIN_ID={domain}".encode() in env
                and b"REENTRY_STANDBY=1" not in env
            ):
                return int(proc.name)
        time.sleep(0.2)
    raise TimeoutError(f"{exe} on domain {domain} not found")


def _start_launch(out: Path, domain: int, *args: str, standby: bool = False) -> subprocess.Popen:
    """A launch in the background; without warm standbys unless asked (each costs a start-up)."""
    return subprocess.Popen(
        _launch_cmd(out, domain, *args, *(() if standby else ("--no-standby",))),
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def _wait_output(proc: subprocess.Popen, text: str, lines: list[str], timeout: float) -> None:
    deadline = time.monotonic() + timeout
    assert proc.stdout is not None
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        lines.append(line)
        if text in line:
            return
    raise AssertionError(f"no {text!r} in the launcher's output:\n{''.join(lines)}")


def test_sigkilled_recorder_gives_loss_exit_1_and_recover_keeps_its_promise(tmp_path):
    """kill -9 of mcap_recorder mid-entry: the advisory keeps running (every state answered),
    the run ends with LOSS lines for the bag and exit 1, and `mcap recover` gets back every
    message older than the flush interval (1 s) before the kill, gap-free."""
    from mcap.reader import make_reader

    out, domain = tmp_path / "run", new_domain_id()
    # 1x for 30 s of mission time: the kill lands mid-stream.
    p = _start_launch(out, domain, "--start-time", "200", "--end-time", "230", "--rtf", "1")
    lines: list[str] = []
    try:
        _wait_output(p, "playing", lines, 300)
        pid = _node_pid("mcap_recorder", domain)
        time.sleep(10.0)
        os.kill(pid, signal.SIGKILL)
        killed_ns = time.time_ns()
        rest, _ = p.communicate(timeout=300)
    finally:
        p.kill()
    text = "".join(lines) + rest
    assert p.returncode == 1, text
    assert "mcap_recorder died (exit code -9)" in text
    assert "LOSS: /reentry/flight_state" in text and "in the bag" in text
    doc = _summary(out)
    rows = _rows(doc)
    n = rows["/reentry/flight_state"]["published"]
    assert n == 151 and rows["/reentry/handling_qualities"]["published"] == n  # advisory went on
    assert rows["/reentry/stability"]["rrd"] == n  # the other recorder too
    assert 0 < rows["/reentry/flight_state"]["bag"] < n
    assert not doc["files"]["bag"]["finished"]

    broken = out / "reentry_advisory" / "reentry_advisory_0.mcap"
    fixed = tmp_path / "fixed.mcap"
    r = subprocess.run(
        [sys.executable, "-m", "reentry_advisory.cli", "mcap", "recover", str(broken),
         "--out", str(fixed)],
        cwd=ROOT, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    with open(fixed, "rb") as f:
        msgs = [
            (m.log_time, m.sequence)
            for _, ch, m in make_reader(f).iter_messages(topics=["/reentry/flight_state"])
        ]
    assert len(msgs) == rows["/reentry/flight_state"]["bag"]  # the table counted what recover gets
    seqs = [s for _, s in msgs]
    assert seqs == list(range(seqs[0], seqs[0] + len(seqs)))  # gap-free
    # At 1x, 5 Hz: the states logged more than flush_interval + 0.5 s before the kill are all in.
    assert max(t for t, _ in msgs) >= killed_ns - int(1.5e9)


def test_second_ctrl_c_stops_at_once_with_valid_files_and_says_what_is_missing(tmp_path):
    from reentry_advisory.bag.mcap_bag import open_bag

    from reentry_gms.review.recording import rows_per_entity

    out, domain = tmp_path / "run", new_domain_id()
    p = _start_launch(
        out, domain, *WINDOW, "--node-param", "rerun_recorder:test_delay_s:=0.05"
    )  # 651 x 3 x 50 ms: ~100 s of logging
    lines: list[str] = []
    try:
        _wait_output(p, "player finished", lines, 300)
        p.send_signal(signal.SIGINT)  # first Ctrl-C: producers stop, recorders drain
        _wait_output(p, "waiting for rerun_recorder", lines, 120)
        p.send_signal(signal.SIGINT)  # second: stop now
        t0 = time.monotonic()
        rest, _ = p.communicate(timeout=60)
        stop_s = time.monotonic() - t0
    finally:
        p.kill()
    text = "".join(lines) + rest
    assert p.returncode in (1, 130), text
    assert stop_s < 30, stop_s
    assert "LOSS: /reentry/stability" in text and "in the .rrd" in text
    doc = _summary(out)
    assert not doc["complete"]
    assert any("second stop signal" in f for f in doc["failures"])
    assert open_bag(out / "reentry_advisory").counts["/reentry/flight_state"] == WINDOW_STATES
    rows = rows_per_entity(out / "reentry_advisory.rrd")  # readable, holds what it had
    assert 0 < rows["/recorder/reentry/stability"] < WINDOW_STATES
    assert rows["/recorder/reentry/stability"] == _rows(doc)["/reentry/stability"]["rrd"]


def test_bad_exported_domain_or_record_topic_is_one_line_exit_2(tmp_path):
    """ROS_DOMAIN_ID is honoured, so a bad one is refused (not replaced by another domain);
    a --record-topic that is no ROS name too. Both before any node starts."""
    for env, args, want in (
        ({"ROS_DOMAIN_ID": "7x"}, (), "ROS_DOMAIN_ID='7x': must be an integer in 0..232"),
        ({}, ("--record-topic", "/bad name"), "--record-topic '/bad name': Invalid topic name"),
    ):
        r = subprocess.run(
            _launch_cmd(tmp_path / "run", None, *args),
            cwd=ROOT, capture_output=True, text=True, timeout=120,
            env={**os.environ, "ROS_DOMAIN_ID": "40", **env},
        )  # fmt: skip
        assert r.returncode == 2, r.stdout + r.stderr
        lines = (r.stdout + r.stderr).strip().splitlines()
        assert len(lines) == 1 and want in lines[0], lines
        assert not (tmp_path / "run" / "logs").exists()  # no node was started


def test_out_that_is_a_file_is_one_line_exit_2(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    r = _launch(f, *WINDOW, timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "--out" in r.stderr and "not a directory" in r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_render_time_outside_the_recorded_range_is_one_line_exit_2(tmp_path):
    """Found: `render --time 1357.6` on a .rrd that ended at T+667 s rendered stale, empty views
    with exit 0."""
    from reentry_gms.review.recording import ReviewRecording
    from reentry_gms.review.steps import synthetic_steps

    path = tmp_path / "short.rrd"
    rec = ReviewRecording(path)
    for adv, modes, hq, *_ in synthetic_steps(41, dt=0.5):  # t = 0 .. 20 s
        rec.log_advisory(adv)
        rec.log_modes(modes)
        rec.log_hq(hq)
    rec.close()
    p = subprocess.run(
        [sys.executable, "-m", "reentry_advisory.cli", "render", str(path), "--out",
         str(tmp_path / "o.png"), "--time", "1357.6"],
        cwd=ROOT, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert p.returncode == 2, p.stdout + p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, p.stderr
    assert "--time 1357.6" in lines[0] and "t = 0.0 .. 20.0 s" in lines[0], lines[0]
    assert not (tmp_path / "o.png").exists()
