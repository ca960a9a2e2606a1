"""Supervision benchmark: mission time from a kill -9 to the first answer of the new process.

``restart_gap_warm_standby_1x``: one launcher run at 1x (5 Hz) kills gms_analyzer and
hq_monitor in turn (each kill waits until the node's next warm standby is ready); per kill the
mission time from the last flight state published before it to the first answer of the
promoted process (/reentry/stability resp. /reentry/handling_qualities), read from the bag.
Reference, side by side: the same with ``--no-standby`` (a cold restart, fewer kills: each
takes tens of seconds). Ratio: cold / warm median. Target: <= 2 s at 1x.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _fly(out: Path, domain: int, kills: list[str], cold: bool) -> list[tuple[str, float, float]]:
    """(node, gap [s mission], load) per kill of one launcher run."""
    from rclpy.serialization import deserialize_message
    from reentry_advisory.bag.mcap_bag import open_bag
    from reentry_msgs.msg import FlightState, HandlingQualities, StabilityAdvisory

    from tests.ros.test_launcher_faults import _answer_gap
    from tests.ros.test_run_accounting import _node_pid

    per_kill = 32 if cold else 25  # [s mission] room for each kill and its recovery
    cmd = [
        sys.executable, "-m", "reentry_advisory.cli", "launch", "--out", str(out),
        "--domain-id", str(domain), "--start-time", "300",
        "--end-time", str(320 + per_kill * len(kills)), "--rtf", "1",
        *(["--no-standby"] if cold else []),
    ]  # fmt: skip
    p = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)

    def wait(pattern: str, timeout: float = 300.0) -> re.Match:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            line = p.stdout.readline()
            if not line:
                break
            if m := re.search(pattern, line):
                return m
        raise RuntimeError(f"launcher: no {pattern!r}")

    killed, active = [], {}
    try:
        wait("playing")
        for k, exe in enumerate(kills):
            pid = active.get(exe) or _node_pid(exe, domain)
            time.sleep(4.0)
            os.kill(pid, signal.SIGKILL)
            killed.append((exe, time.time_ns(), os.getloadavg()[0]))
            m = wait(f"restarting {exe}.*")
            if cold:
                time.sleep(per_kill - 6.0)
            elif k < len(kills) - 1:
                active[exe] = int(re.search(r"pid (\d+)", m.group(0)).group(1))
                wait(f"warm standby of {exe} ready")
        p.communicate(timeout=600)
    finally:
        p.kill()
    bag = open_bag(out / "reentry_advisory")
    states = [(m.log_time_ns, deserialize_message(m.data, FlightState).mission_time)
              for m in bag.messages(["/reentry/flight_state"])]  # fmt: skip
    answered = {
        "gms_analyzer": {deserialize_message(m.data, StabilityAdvisory).mission_time
                         for m in bag.messages(["/reentry/stability"])},
        "hq_monitor": {deserialize_message(m.data, HandlingQualities).mission_time
                       for m in bag.messages(["/reentry/handling_qualities"])},
    }  # fmt: skip
    return [(exe, _answer_gap(states, answered[exe], ns), load) for exe, ns, load in killed]


def run(ctx) -> list[dict]:
    from run import summarize

    tmp = Path(tempfile.mkdtemp(prefix="bench_restart_"))
    domain = 199 + os.getpid() % 9
    warm_kills = ["gms_analyzer", "hq_monitor"] * (1 if ctx.quick else 3)
    try:
        warm = _fly(tmp / "warm", domain, warm_kills, cold=False)
        cold = _fly(tmp / "cold", domain, ["gms_analyzer", "hq_monitor"], cold=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    warm_gaps, cold_gaps = [g for _, g, _ in warm], [g for _, g, _ in cold]
    entry = summarize(warm_gaps, "s mission time", "restart_gap_warm_standby_1x")
    ref = summarize(cold_gaps, "s mission time", "restart_gap_cold_1x")
    entry.update(
        reference={"name": ref["name"], "median": ref["median"]},
        ratio=ref["median"] / entry["median"],
        ratio_definition="cold restart median / warm standby median",
        target="<= 2 s of mission time at 1x",
        notes=f"per kill (node, gap s, load): warm {warm}, cold {cold}",
    )
    return [entry, ref]
