"""A stop signal repeated during cleanup (supervisors send SIGINT again after a few seconds) must
not cut the cleanup short: the node still exits 0 with its summary written."""

from __future__ import annotations

import json
import os
import signal
import time

from tests.ros.harness import NodeProcess


def test_repeated_sigint_during_cleanup_still_exits_0_with_summary(domain_id, tmp_path):
    summary = tmp_path / "hq_summary.json"
    p = NodeProcess("hq_monitor", "-p", f"summary_file:={summary}", domain_id=domain_id)
    try:
        p.wait_for_line(lambda s: "ready" in s, timeout=30)
        for _ in range(5):  # a burst: the first starts the shutdown, the rest land in cleanup
            os.killpg(p.proc.pid, signal.SIGINT)
            time.sleep(0.02)
        rc = p.wait(timeout=20)
    finally:
        p.kill()
    assert rc == 0, p.output
    assert json.loads(summary.read_text())["handled"] == 0
