"""A recorder that gets no CPU for a while (SIGSTOP of rerun_recorder, the extreme of a niced
listener on a loaded machine) during a real launch: what the producers' reliable writers still
hold for it reaches it when it comes back, unless it was silent beyond the DDS participant lease
(Fast DDS: 20 s), after which the writers drop it as gone, their acknowledgement waits end, and
the rest never arrives. The run must then say so: LOSS, exit 1, the recorder's count stuck at
"received N of M" (the signature of the stalls seen in full-suite runs), and the player's summary
names the reader that left during its end-of-trajectory wait."""

from __future__ import annotations

import os
import signal
import time

import pytest

from tests.ros.harness import wait_for_text
from tests.ros.test_run_accounting import _node_pid, _rows, _start_launch, _summary, _wait_output

# 201 states at 5 Hz over 4 s of play: the hold lands while the player still sends (at 100x
# the play took 0.4 s, and on a loaded machine it could end before the SIGSTOP landed)
WINDOW = ("--start-time", "600", "--end-time", "640", "--rtf", "10")
N = 201
LEASE_S = 20.0  # Fast DDS' default participant lease duration (config/fastdds_localhost.xml)


def _run_with_recorder_held(out, domain_id: int, hold_s: float, *args: str):
    p = _start_launch(out, domain_id, *WINDOW, *args)
    lines: list[str] = []
    try:
        _wait_output(p, "playing", lines, 300)
        pid = _node_pid("rerun_recorder", domain_id)
        _wait_player_started(out)
        os.kill(pid, signal.SIGSTOP)
        try:
            time.sleep(hold_s)
        finally:
            os.kill(pid, signal.SIGCONT)
        rest, _ = p.communicate(timeout=600)
    finally:
        p.kill()
    return p.returncode, "".join(lines) + rest


def _wait_player_started(out, timeout: float = 120.0) -> None:
    """Until the player has started sending: it starts once its own graph has matched every
    recorder, which can be after the launch printed "playing". A hold that landed before
    (seen in a fresh-clone run) kept the player waiting for the held recorder: it played all
    201 states to it after the hold, and the hold tested no writer's lease."""
    wait_for_text(out / "logs" / "trajectory_player.log", "started at t", timeout, poll=0.02)


@pytest.mark.slow
def test_recorder_held_within_the_lease_ends_complete(domain_id, tmp_path):
    out = tmp_path / "run"
    code, text = _run_with_recorder_held(out, domain_id, 10.0)
    assert code == 0 and "LOSS" not in text, text
    rows = _rows(_summary(out))
    for topic in ("/reentry/flight_state", "/reentry/stability", "/reentry/modes"):
        assert rows[topic]["rrd"] == rows[topic]["published"] == N, rows[topic]
    ack = _player_summary(out)["end_ack"]
    # the player's wait covered the hold: every reader acknowledged, none left
    assert ack["acked"] and ack["readers_after"] == ack["readers_before"] >= 3, ack
    assert ack["seconds"] > 5.0, ack


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_recorder_held_beyond_the_lease_is_a_reported_loss(domain_id, tmp_path):
    out = tmp_path / "run"
    # What it lacks never comes: the launch need not wait its 60 s of no progress for that. The
    # timeout also bounds the player's end-of-trajectory wait, which must outlast the lease.
    timeout = ("--record-timeout", f"{LEASE_S + 10.0:g}")
    code, text = _run_with_recorder_held(out, domain_id, LEASE_S + 8.0, *timeout)
    assert code == 1, text
    assert "LOSS: /reentry/flight_state" in text and "in the .rrd" in text, text
    assert "rerun_recorder had received" in text and f"of {N} /reentry/flight_state" in text
    rows = _rows(_summary(out))
    # how many came before the hold depends on when SIGSTOP lands: the player starts once its
    # own graph has matched every recorder, which can be after the launch printed "playing"
    assert rows["/reentry/flight_state"]["rrd"] < N, rows["/reentry/flight_state"]
    assert rows["/reentry/flight_state"]["bag"] == N  # the other recorder got everything
    ack = _player_summary(out)["end_ack"]
    # the writer dropped the silent reader at the lease: its wait ended without it
    assert ack["readers_after"] < ack["readers_before"], ack
    assert ack["seconds"] < LEASE_S + 8.0, ack


def _player_summary(out) -> dict:
    import json

    return json.loads((out / "logs" / "trajectory_player_summary.json").read_text())
