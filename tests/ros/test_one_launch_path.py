"""`ros2 launch reentry_advisory reentry_advisory.launch.py` and `reentry-advisory launch` are one
path: the same launch file run by launch's LaunchService, the same supervisor, the same
accounting table and exit code on the same window."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.ros.harness import ROOT, finished, new_domain_id, piped, ros_env

ROS2 = shutil.which("ros2")
ROW = re.compile(r"^(/\S+|cockpit frames|/diagnostics \(player, analyzer, monitor\))\s")
# Rows whose counts follow from the window alone (5 Hz, 200..230 s: 151 states); /clock,
# /rosout and /diagnostics follow the wall clock of each run.
EXACT = (
    "/reentry/plan",
    "/reentry/flight_state",
    "/reentry/fix",
    "/reentry/stability",
    "/reentry/modes",
    "/reentry/handling_qualities",
    "cockpit frames",
)


def _table(stdout: str) -> list[str]:
    lines = stdout.splitlines()
    head = next(i for i, ln in enumerate(lines) if ln.startswith("== accounting"))
    rows = []
    for line in lines[head + 2 :]:
        if not line.strip():
            break
        rows.append(line)
    return rows


def _cells(rows: list[str]) -> dict[str, list[str]]:
    out = {}
    for row in rows:
        m = ROW.match(row)
        assert m, row
        out[m.group(1)] = row[m.end() :].split()[:5]
    return out


def _words(stdout: str) -> list[str]:
    """The supervisor's lines, each by its first two words (numbers and paths differ)."""
    return [" ".join(ln.split()[:2]) for ln in stdout.splitlines() if ln.startswith("launch:")]


def _ros2_launch(out: Path, domain: int, *args: str) -> subprocess.Popen:
    return piped([ROS2, "launch", "reentry_advisory", "reentry_advisory.launch.py",
                   f"out:={out}", "node_output:=log", *args], ros_env(domain))  # fmt: skip


def _cli_launch(out: Path, domain: int, *args: str) -> subprocess.Popen:
    return piped([sys.executable, "-m", "reentry_advisory.cli", "launch", "--out", str(out),
                   "--domain-id", str(domain), *args], dict(os.environ))  # fmt: skip


@pytest.mark.skipif(ROS2 is None, reason="no ros2 command (make setup builds it)")
def test_ros2_launch_and_reentry_advisory_launch_give_the_same_table_and_exit_code(tmp_path):
    a, b = tmp_path / "ros2_launch", tmp_path / "cli"
    r1 = finished(_ros2_launch(a, new_domain_id(), "start_time:=200", "end_time:=230", "rtf:=100"))
    r2 = finished(_cli_launch(b, new_domain_id(), "--start-time", "200", "--end-time", "230",
                             "--rtf", "100"))  # fmt: skip
    assert r1.returncode == r2.returncode == 0, (r1.stdout + r1.stderr)[-4000:] + r2.stdout
    t1, t2 = _cells(_table(r1.stdout)), _cells(_table(r2.stdout))
    assert list(t1) == list(t2), (t1, t2)  # the same rows in the same order
    for topic in EXACT:
        assert t1[topic] == t2[topic], (topic, t1[topic], t2[topic])
    assert t1["/reentry/flight_state"][0] == "151"
    for out in (a, b):
        run = json.loads((out / "run_summary.json").read_text())
        assert run["exit_code"] == 0 and run["complete"] and run["states"] == 151
        for name in ("gms_analyzer", "hq_monitor", "trajectory_player"):
            assert (out / "logs" / f"{name}.log").is_file()
    # the same supervisor said the same things, in the same order
    said = [re.sub(r"[\d.]+", "#", ln) for ln in r1.stdout.splitlines() if ln.startswith("launch:")]
    said2 = [
        re.sub(r"[\d.]+", "#", ln) for ln in r2.stdout.splitlines() if ln.startswith("launch:")
    ]
    assert [s.split(" ")[1] for s in said][1:] == [s.split(" ")[1] for s in said2][1:], (
        said,
        said2,
    )


@pytest.mark.skipif(ROS2 is None, reason="no ros2 command (make setup builds it)")
def test_a_failed_run_is_exit_1_on_both_paths(tmp_path):
    """A rerun_recorder slowed down (test_delay_s) with a record timeout of 1 s: it has not
    caught up in time, a FAILED line on both paths, exit code 1 on both (ros2 launch: launch's
    own non-zero code). The two runs at once, each on a domain of its own. 20 ms a message:
    the 404 messages need 8 s, which the recorder then spends draining them after its stop."""
    slow = "rerun_recorder:test_delay_s:=0.02"
    a, b = tmp_path / "ros2_launch", tmp_path / "cli"
    p1 = _ros2_launch(a, new_domain_id(), "start_time:=200", "end_time:=220", "rtf:=100",
                      f"node_param:={slow}", "record_timeout:=1", "standby:=false")  # fmt: skip
    p2 = _cli_launch(b, new_domain_id(), "--start-time", "200", "--end-time", "220",
                     "--rtf", "100", "--node-param", slow, "--record-timeout", "1",
                     "--no-standby")  # fmt: skip
    r1, r2 = finished(p1), finished(p2)
    assert r1.returncode == r2.returncode == 1, (r1.stdout + r1.stderr)[-4000:] + r2.stdout
    for r in (r1, r2):
        assert "FAILED: rerun_recorder had received" in r.stdout, r.stdout


@pytest.mark.skipif(ROS2 is None, reason="no ros2 command (make setup builds it)")
def test_ctrl_c_at_the_terminal_of_ros2_launch_stops_the_suite_in_order(tmp_path):
    """A terminal's Ctrl-C reaches the whole foreground process group; the nodes sit in sessions
    of their own (lifeline.py), so only the launch sees it and stops them in order: the run is
    reported interrupted, both recordings are finished files holding what was published, and
    no node is left."""
    import signal
    import time

    from reentry_advisory.bag.mcap_bag import open_bag

    from reentry_gms.review.recording import rows_per_entity
    from tests.ros.test_launcher import _no_leftover_nodes

    out, domain = tmp_path / "run", new_domain_id()
    log = tmp_path / "launch.log"
    with open(log, "w") as f:
        p = subprocess.Popen(
            [ROS2, "launch", "reentry_advisory", "reentry_advisory.launch.py", f"out:={out}",
             "node_output:=log", "start_time:=200", "end_time:=400", "rtf:=2", "standby:=false"],
            env=ros_env(domain), stdout=f, stderr=subprocess.STDOUT, cwd=ROOT,
            start_new_session=True,
        )  # fmt: skip
    try:
        deadline = time.monotonic() + 300
        while "; playing" not in log.read_text() and time.monotonic() < deadline:
            assert p.poll() is None, log.read_text()
            time.sleep(0.5)
        time.sleep(5.0)
        os.killpg(p.pid, signal.SIGINT)  # what the terminal does
        rc = p.wait(timeout=300)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
    text = log.read_text()
    assert rc == 1, text[-4000:]
    assert "interrupted; stopping the producers, then the recorders" in text, text[-4000:]
    run = json.loads((out / "run_summary.json").read_text())
    assert "interrupted by the user" in run["failures"], run["failures"]
    rows = {r["topic"]: r for r in run["rows"]}
    published = rows["/reentry/flight_state"]["published"]
    assert 0 < published < 1001  # stopped mid-window
    bag = open_bag(out / "reentry_advisory")  # finished: summary and footer written
    assert bag.counts["/reentry/flight_state"] == published
    assert rows_per_entity(out / "reentry_advisory.rrd")["/recorder/reentry/flight_state"] > 0
    _no_leftover_nodes(domain)
