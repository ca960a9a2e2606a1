"""Faults around the launcher and the recorders and their supervision, each over real
processes, counted by the launcher's accounting (run_summary.json)."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from tests.ros.harness import NodeProcess, new_domain_id
from tests.ros.test_launcher import _no_leftover_nodes
from tests.ros.test_run_accounting import (
    WINDOW,
    WINDOW_STATES,
    _launch,
    _node_pid,
    _rows,
    _start_launch,
    _summary,
    _wait_output,
)


def test_sigkill_of_the_launcher_takes_its_children_and_the_files_are_finished(tmp_path):
    """Found: SIGKILL of the launcher orphaned every node (still running 40 s later, bag
    unfinished). Now each child has PR_SET_PDEATHSIG (SIGTERM): it stops as on Ctrl-C."""
    from reentry_advisory.bag.mcap_bag import open_bag

    from reentry_gms.review.recording import rows_per_entity

    out, domain = tmp_path / "run", new_domain_id()
    p = _start_launch(
        out, domain, "--start-time", "200", "--end-time", "260", "--rtf", "2", standby=True
    )
    lines: list[str] = []
    try:
        _wait_output(p, "playing", lines, 300)
        time.sleep(3.0)
        p.kill()  # SIGKILL: no handler runs in the launcher
        p.wait(timeout=10)
        deadline = time.monotonic() + 30
        while True:
            try:
                _no_leftover_nodes(domain)
                break
            except AssertionError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.5)
    finally:
        p.kill()
    bag = open_bag(out / "reentry_advisory")  # finished: summary and footer written
    assert 0 < bag.counts["/reentry/flight_state"] < 301
    assert rows_per_entity(out / "reentry_advisory.rrd")["/recorder/reentry/stability"] > 0


def _tmpfs(path: Path, size: str) -> bool:
    path.mkdir(parents=True, exist_ok=True)
    if os.geteuid() != 0 or shutil.which("mount") is None:
        return False
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)],
                       capture_output=True)  # fmt: skip
    return r.returncode == 0


def test_full_out_directory_live_chain_runs_summary_says_where_files_stopped(tmp_path):
    """Found: with --out full the launcher exited 0 with a truncated bag, the recorder said
    "written 0", and analyzer, monitor and rerun_recorder crashed at shutdown. Now: the advisory
    answers every state, no node crashes, the bag's count is what its complete chunks hold (the
    launcher checks the recorder's own count against it: a disagreement would be a FAILED line),
    and the run fails naming the file, the error and where it stopped."""
    out = tmp_path / "full"
    if not _tmpfs(out, "700k"):
        pytest.skip("needs root and mount (a 700 kB tmpfs as the full --out)")
    try:
        r = _launch(out, *WINDOW, "--no-standby")
        text = r.stdout + r.stderr
        assert r.returncode == 1, text
        assert "Traceback" not in text
        assert "failed at shutdown" not in text and "failed before shutdown" not in text, text
        assert "No space left on device" in text
        assert "FAILED: mcap_recorder: " in text and "stopped after" in text
        assert "FAILED: rrd " in text or "FAILED: rerun_recorder: " in text  # .rrd reported
        lines = text.splitlines()
        table = lines.index(next(ln for ln in lines if ln.startswith("== accounting")))
        rows = [ln for ln in lines[table + 2 : table + 12] if ln.startswith("/")]
        cells = {ln.split()[0]: ln.split()[1:] for ln in rows}  # one row per topic
        assert cells["/reentry/handling_qualities"][0] == str(WINDOW_STATES)  # answered all
        assert cells["/reentry/modes"][2] == str(WINDOW_STATES)  # the monitor received all
        in_bag = {topic: int(c[3]) for topic, c in cells.items()}
        assert sum(in_bag.values()) < len(in_bag) * WINDOW_STATES and "LOSS:" in text
        assert "written, the file holds" not in text  # its own counts agree with the file
    finally:
        subprocess.run(["umount", "-l", str(out)], capture_output=True)


def _answer_gap(states: list[tuple[int, float]], answers: set[float], killed_ns: int) -> float:
    """Mission time from the kill (the last state published before it) to the first answer of
    the new process (the first one after the states nobody answered)."""
    t_kill = max(t for ns, t in states if ns <= killed_ns)
    later = sorted(t for _, t in states if t > t_kill)
    unanswered = next((t for t in later if t not in answers), None)
    first = min(t for t in answers if unanswered is None or t > unanswered)
    return first - t_kill


# [s mission] the target at 1x. Measured with the warm standby: 0.6-1.2 s (median 0.8 s,
# 10 kills at load 7-14 on 2 cores; docs/nodes.md); a cold restart took 12-47 s.
RECOVERY_BOUND_S = 2.0


@pytest.mark.slow
def test_killed_analyzer_then_monitor_answer_again_within_2s_through_the_warm_standby(
    ros, domain_id, tmp_path
):
    """kill -9 of gms_analyzer, then of hq_monitor, in one 1x run: the launcher promotes each
    one's warm standby (counted as a restart), the advisory answers again within
    RECOVERY_BOUND_S of mission time, never NaN; the unanswered states are LOSS lines (exit 1);
    while waiting, a standby is in the DDS graph only as a hidden node; nothing is left after."""
    from rclpy.serialization import deserialize_message
    from reentry_advisory.bag.mcap_bag import open_bag
    from reentry_msgs.msg import FlightState, HandlingQualities, StabilityAdvisory

    out = tmp_path / "run"
    p = _start_launch(
        out, domain_id, "--start-time", "300", "--end-time", "336", "--rtf", "1", standby=True
    )
    lines: list[str] = []
    killed: dict[str, int] = {}
    try:
        _wait_output(p, "playing", lines, 300)
        # the standbys are started beside the nodes; this test's node discovers them in its own
        # time (found: _hq_monitor_standby not yet in the graph at "playing" under two workers)
        want = ("gms_analyzer", "_gms_analyzer_standby", "hq_monitor", "_hq_monitor_standby")

        def graph() -> list[str]:
            return [n for n, _ in ros.node.get_node_names_and_namespaces()]

        ros.spin_until(lambda: all(w in graph() for w in want), 20.0)
        names = graph()
        assert names.count("gms_analyzer") == 1 and "_gms_analyzer_standby" in names, names
        assert names.count("hq_monitor") == 1 and "_hq_monitor_standby" in names, names
        for exe in ("gms_analyzer", "hq_monitor"):
            pid = _node_pid(exe, domain_id)
            time.sleep(5.0)
            os.kill(pid, signal.SIGKILL)
            killed[exe] = time.time_ns()
            _wait_output(p, f"restarting {exe}", lines, 60)
        rest, _ = p.communicate(timeout=300)
    finally:
        p.kill()
    text = "".join(lines) + rest
    assert p.returncode == 1, text
    assert "restarts: gms_analyzer 1 (1 by its warm standby), hq_monitor 1 (1 by" in text, text
    doc = _summary(out)
    assert doc["restarts"] == doc["standby_promotions"] == {"gms_analyzer": 1, "hq_monitor": 1}
    assert any("gms_analyzer died (exit code -9)" in f for f in doc["failures"])
    assert "LOSS: /reentry/stability" in text and "LOSS: /reentry/handling_qualities" in text
    _no_leftover_nodes(domain_id)  # the standbys too, the one started after a promotion as well

    bag = open_bag(out / "reentry_advisory")
    states = [
        (m.log_time_ns, deserialize_message(m.data, FlightState).mission_time)
        for m in bag.messages(["/reentry/flight_state"])
    ]
    advisories = [deserialize_message(m.data, StabilityAdvisory)
                  for m in bag.messages(["/reentry/stability"])]  # fmt: skip
    hq = {deserialize_message(m.data, HandlingQualities).mission_time
          for m in bag.messages(["/reentry/handling_qualities"])}  # fmt: skip
    answered = {"gms_analyzer": {a.mission_time for a in advisories}, "hq_monitor": hq}
    gaps = {exe: _answer_gap(states, answered[exe], ns) for exe, ns in killed.items()}
    print(f"kill -9 at 1x: first answer of the promoted standby after {gaps} s of mission time")
    for a in advisories:  # before the promoted analyzer has analysed the plan too
        assert all(np.isfinite([a.p, a.xi, a.window_min_p, *a.window_p])), a.mission_time
    for exe, gap in gaps.items():
        assert 0.0 < gap <= RECOVERY_BOUND_S, (exe, gap, text)
    rows = _rows(doc)
    unanswered = (
        rows["/reentry/flight_state"]["published"] - rows["/reentry/stability"]["published"]
    )
    assert 0 < unanswered <= 5 * (gaps["gms_analyzer"] + 1)


def test_rerun_recorder_counts_and_drops_malformed_advisories(ros, domain_id, tmp_path):
    """Found: one StabilityAdvisory with xi = NaN, or 5 window values against 91 times, killed
    the rerun_recorder. Now each is counted and dropped; the good ones around them are logged."""
    from reentry_advisory.ros import qos
    from reentry_msgs.msg import StabilityAdvisory

    from reentry_gms.review.recording import rows_per_entity
    from tests.ros import suite

    path = tmp_path / "bad.rrd"
    node = NodeProcess(
        "rerun_recorder", "-p", f"output_path:={path}", "-p", "diagnostics_period_s:=0.2",
        domain_id=domain_id,
    )  # fmt: skip
    try:
        node.wait_for_line(lambda ln: "logging the review" in ln, timeout=60)
        c = suite.collect(ros)
        pub = ros.node.create_publisher(StabilityAdvisory, "/reentry/stability", qos.STREAM)
        assert ros.spin_until(lambda: pub.get_subscription_count() > 0, 30)

        def adv(k, **kw):
            m = StabilityAdvisory(
                sequence=k, mission_time=float(k), xi=10.0 * k, valid=True, p=0.8,
                window_time=np.arange(-30.0, 61.0), window_p=np.full(91, 0.8),
                window_valid=[True] * 91, window_source=[0] * 91,
            )  # fmt: skip
            for key, v in kw.items():
                setattr(m, key, v)
            return m

        sent = [adv(0), adv(1, xi=float("nan")), adv(2, window_p=np.full(5, 0.8)), adv(3)]
        sent.append(adv(4, p=float("inf")))
        sent.append(adv(5))
        for m in sent:
            pub.publish(m)
        name = "reentry_advisory: rerun_recorder"
        assert ros.spin_until(
            lambda: suite.counters(c, name).get("malformed /reentry/stability") == "3", 30
        ), suite.counters(c, name)
        values = suite.counters(c, name)
        assert values["received /reentry/stability"] == "6"
        assert values["logged /reentry/stability"] == "3"
        assert c.diagnostics[name].level == b"\x01" or c.diagnostics[name].level == 1  # WARN
        assert node.proc.poll() is None  # still running
    finally:
        rc = node.stop(timeout=20)
    assert rc == 0, node.output
    rows = rows_per_entity(path)
    assert rows["/recorder/reentry/stability"] == 3
    assert rows["/stability/zero"] == 3 + 1  # the good steps (+ the static style row)
