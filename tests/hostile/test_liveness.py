"""A hung node (issue: `kill -STOP` of gms_analyzer for 15 s at rtf 1 went unnoticed: no advisory
for 15.18 s, /diagnostics silent, late answers shown as current, exit 0 "complete").

Real launch, real nodes over DDS, real bag: the analyzer is stopped with SIGSTOP for 15 s of wall
time. The supervisor must detect it within the stall timeout (reentry_gms.advisory.liveness),
say so on /diagnostics, replace it through its warm standby as after a kill, list the stall in
the summary and end the run not complete (exit 1); no advisory may arrive late."""

from __future__ import annotations

import os
import signal
import time

import pytest

from tests.ros.test_launcher import _no_leftover_nodes
from tests.ros.test_run_accounting import _node_pid, _rows, _start_launch, _summary, _wait_output

STOP_S = 15.0  # [s wall] how long the analyzer is held with SIGSTOP
END_S = 332.0  # [s mission] the window's end at 1x: ~12 s on after the SIGCONT (5 s + STOP_S in)
STOP_WINDOW = ("--start-time", "300", "--end-time", str(END_S), "--rtf", "1")
RATE_HZ = 5.0  # the params file's flight-state rate


@pytest.mark.slow
def test_sigstop_of_the_analyzer_for_15s_is_detected_reported_and_replaced(domain_id, tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message
    from reentry_advisory.bag.mcap_bag import open_bag
    from reentry_advisory.ros.diagnostics import level_value
    from reentry_advisory.supervisor.stall_watch import LIVENESS_STATUS
    from reentry_msgs.msg import FlightState, StabilityAdvisory

    from reentry_gms.advisory.liveness import STALL_S

    out = tmp_path / "run"
    p = _start_launch(out, domain_id, *STOP_WINDOW, standby=True)
    lines: list[str] = []
    try:
        _wait_output(p, "warm standby of gms_analyzer ready", lines, 300)
        _wait_output(p, "playing", lines, 300)
        pid = _node_pid("gms_analyzer", domain_id)
        time.sleep(5.0)
        os.kill(pid, signal.SIGSTOP)
        t_stop = time.monotonic()
        _wait_output(p, "gms_analyzer stalled", lines, 60)
        detected_after = time.monotonic() - t_stop
        time.sleep(max(0.0, STOP_S - (time.monotonic() - t_stop)))
        try:
            os.kill(pid, signal.SIGCONT)  # what a hung node would do later: come back
        except ProcessLookupError:
            pass  # replaced (SIGKILL) meanwhile
        rest, _ = p.communicate(timeout=300)
    finally:
        p.kill()
    text = "".join(lines) + rest
    assert detected_after <= STALL_S + 1.0, (detected_after, text)
    assert p.returncode == 1, text
    assert "restarts: gms_analyzer 1 (1 by its warm standby)" in text, text
    assert "FAILED: gms_analyzer stalled: no status or answer for" in text, text
    assert "launch: stall: gms_analyzer from mission time ~" in text, text
    doc = _summary(out)
    assert not doc["complete"] and doc["exit_code"] == 1
    assert doc["standby_promotions"] == {"gms_analyzer": 1}, doc["standby_promotions"]
    (stall,) = doc["stalls"]
    assert stall["node"] == "gms_analyzer" and stall["ended"] == "replaced", stall
    assert STALL_S <= stall["detected_after_s"] <= STALL_S + 0.5, stall
    assert 300.0 <= stall["start_mission_time_s"] <= END_S, stall
    _no_leftover_nodes(domain_id)

    bag = open_bag(out / "reentry_advisory")
    states = {
        deserialize_message(m.data, FlightState).mission_time: m.log_time_ns
        for m in bag.messages(["/reentry/flight_state"])
    }
    answers = [
        (deserialize_message(m.data, StabilityAdvisory).mission_time, m.log_time_ns)
        for m in bag.messages(["/reentry/stability"])
    ]
    # late: recorded more than the stall timeout after its state (the hung process, resumed,
    # would answer 15 s late); none may exist, the hung process is gone
    late = [t for t, ns in answers if t in states and (ns - states[t]) * 1e-9 > STALL_S]
    unanswered = len(states) - len({t for t, _ in answers})
    statuses = [
        s
        for m in bag.messages(["/diagnostics"])
        for s in deserialize_message(m.data, DiagnosticArray).status
        if s.name == LIVENESS_STATUS
    ]
    errors = [s for s in statuses if level_value(s.level) == 2 and "gms_analyzer" in s.message]
    rows = _rows(doc)
    print(
        f"SIGSTOP {STOP_S:g} s at rtf 1: detected after {detected_after:.2f} s (summary "
        f"{stall['detected_after_s']} s), stall {stall['duration_s']} s until replaced; states "
        f"published {rows['/reentry/flight_state']['published']}, answered "
        f"{rows['/reentry/stability']['published']}, unanswered {unanswered}, late {len(late)}, "
        f"in the bag {rows['/reentry/stability']['bag']}; liveness statuses {len(statuses)} "
        f"({len(errors)} ERROR naming gms_analyzer)"
    )
    assert late == [], late
    from reentry_gms.review.recording import rows_per_entity

    rrd = rows_per_entity(out / "reentry_advisory.rrd")
    rec = doc["recorders"]["rerun_recorder"]
    print(f"cockpit: stale marks {rec['stale_marks']}, late answers {rec['late_answers']}")
    assert rrd.get("/cockpit/stale", 0) == rec["stale_marks"] >= 1, (rrd, rec)
    assert rec["late_answers"] == 0, rec
    assert "launch: cockpit: 0 advisories shown LATE" in text, text
    assert errors, [s.message for s in statuses]
    assert any(level_value(s.level) == 0 for s in statuses)  # and OK again after
    # what was not answered: the stall until detected and the promotion, not the 15 s held
    assert 0 < unanswered <= RATE_HZ * (STALL_S + 3.0), (unanswered, text)


def test_answers_of_an_analyzer_resumed_after_a_stall_are_marked_late_in_the_cockpit(
    domain_id, tmp_path
):
    """No supervisor to replace it (nodes started by hand): the analyzer is held 5 s with SIGSTOP,
    then resumed. The rerun_recorder marks the advisory stale while it is held and every answer
    that arrives more than the stall timeout after its state as LATE (not current)."""
    import json

    from reentry_gms.review.recording import rows_per_entity
    from tests.ros import suite

    rrd, summary = tmp_path / "review.rrd", tmp_path / "rerun_summary.json"
    analyzer = suite.node("gms_analyzer", domain_id)
    recorder = suite.node(
        "rerun_recorder", domain_id, f"output_path:={rrd}", f"summary_file:={summary}"
    )
    player = suite.node(
        "trajectory_player", domain_id, "real_time_factor:=1.0", "start_time:=300.0",
        "end_time:=318.0", "exit_at_end:=true", "wait_for_ready:=[gms_analyzer]",
        "wait_for_subscribed:=[rerun_recorder]", "end_ack_timeout_s:=30.0",
    )  # fmt: skip
    held = 5.0
    try:
        player.wait_for_line(lambda line: "started at t =" in line, timeout=180)
        time.sleep(3.0)
        os.kill(analyzer.proc.pid, signal.SIGSTOP)
        time.sleep(held)
        os.kill(analyzer.proc.pid, signal.SIGCONT)
        assert player.wait(timeout=120) == 0, player.output
        time.sleep(2.0)  # the last answers reach the recorder
    finally:
        for n in (player, analyzer, recorder):
            if n.proc.poll() is None:
                os.kill(n.proc.pid, signal.SIGCONT)
            n.stop()
    doc = json.loads(summary.read_text())
    rows = rows_per_entity(rrd)
    print(
        f"SIGSTOP {held:g} s, resumed: stale marks {doc['stale_marks']}, late answers "
        f"{doc['late_answers']} of {rows.get('/recorder/reentry/stability')} advisories logged"
    )
    assert doc["stale_marks"] >= 1 and rows.get("/cockpit/stale", 0) == doc["stale_marks"], doc
    # the states of the held seconds, less those answered within the timeout: about
    # RATE_HZ * (held - STALL_S); none before or after the stall
    from reentry_gms.advisory.liveness import STALL_S

    assert RATE_HZ * (held - STALL_S - 1.5) <= doc["late_answers"] <= RATE_HZ * held + 2, doc


@pytest.mark.parametrize("value", ["0", "nan", "1e9"])
def test_a_stall_timeout_out_of_range_is_one_line_exit_2(tmp_path, value):
    import subprocess
    import sys

    from tests.ros.harness import ROOT

    r = subprocess.run(
        [sys.executable, "-m", "reentry_advisory.cli", "launch", "--out", str(tmp_path / "o"),
         "--stall-timeout", value],
        cwd=ROOT, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert r.returncode == 2, r.stdout + r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "--stall-timeout" in lines[0] and "[0.5, 600]" in lines[0], lines


@pytest.mark.slow
def test_a_catch_up_batch_longer_than_the_stall_timeout_is_work_not_a_stall(tmp_path):
    """Found in CI (a loaded machine, the default entry with a busy core): the analyzer, far
    behind, spent 2.2 s of wall time in one catch-up batch of 100 states; its status comes from a
    timer, which waited for the batch, so the supervisor took it for a hung node, SIGKILLed it,
    and the 8,029 states in its queue (and the answers its writer still held for a lagging
    recorder) were lost: LOSS, exit 1. Here every state costs 30 ms on purpose (a batch of 100
    is 3 s, beyond the 2 s stall timeout): a node that is working says so while it works; the run
    is complete, with no stall and no restart."""
    from tests.ros.test_run_accounting import WINDOW, WINDOW_STATES, _launch, assert_complete

    out = tmp_path / "run"
    r = _launch(out, *WINDOW, "--node-param", "gms_analyzer:test_delay_s:=0.03")
    doc = assert_complete(r, out, WINDOW_STATES)
    text = r.stdout + r.stderr
    assert "stalled" not in text and "restart" not in text, text
    assert doc["stalls"] == [], doc["stalls"]
