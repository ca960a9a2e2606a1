"""`reentry-advisory launch`: every node as its own process, clean shutdown, summary, failures."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from tests.ros.harness import ROOT, new_domain_id


def _launch(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    return subprocess.run(
        [sys.executable, "-m", "reentry_advisory.cli", "launch", *args],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def _no_leftover_nodes(domain_id: int) -> None:
    """No node process of the suite is left on the launcher's domain."""
    from pathlib import Path

    exe_dir = str(ROOT / "ros_ws" / "install" / "reentry_advisory" / "lib" / "reentry_advisory")
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            cmd = (proc / "cmdline").read_bytes().replace(b"\0", b" ").decode()
            env = (proc / "environ").read_bytes().split(b"\0")
        except OSError:
            continue
        if exe_dir in cmd and f"ROS_DOMAIN_ID={domain_id}".encode() in env:
            raise AssertionError(f"left running: {cmd}")


def test_launch_flies_a_window_and_prints_the_summary(tmp_path):
    out = tmp_path / "run"
    domain = new_domain_id()
    r = _launch(
        "--start-time", "200", "--end-time", "330", "--no-record", "--out", str(out),
        "--domain-id", str(domain),
    )  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    text = r.stdout
    assert "all nodes ready" in text and "player finished: 651 states" in text
    assert "flight states 651, handling-quality messages 651" in text  # zero loss
    assert "P minimum" in text and "Level-3-or-worse regions" in text
    for mode in ("short_period", "phugoid", "roll", "spiral", "dutch_roll", "overall"):
        assert any(line.strip().startswith(mode) for line in text.splitlines()), mode
    hq = json.loads((out / "hq_summary.json").read_text())
    an = json.loads((out / "analyzer_summary.json").read_text())
    assert hq["handled"] == 651 and an["counters"]["published"] == 651
    assert f"{an['p_min']:.6g}" in text
    for name in ("trajectory_player", "gms_analyzer", "hq_monitor"):
        assert (out / "logs" / f"{name}.log").is_file()
    # The analyzer and monitor were stopped by SIGINT and wrote their summaries (clean exit).
    assert "[gms_analyzer] summary:" in (out / "logs" / "gms_analyzer.log").read_text()
    _no_leftover_nodes(domain)


def test_launch_reports_the_node_that_failed(tmp_path):
    bad = tmp_path / "broken.csv"
    bad.write_text("t,xi\n0,0\n")
    out = tmp_path / "run"
    domain = new_domain_id()
    r = _launch("--trajectory", str(bad), "--no-record", "--out", str(out),
                "--domain-id", str(domain))  # fmt: skip
    assert r.returncode == 2, r.stdout + r.stderr
    text = r.stdout + r.stderr
    assert "trajectory_player failed (exit code 2)" in text
    assert str(bad) in text  # its last log line names the file
    _no_leftover_nodes(domain)


def test_launch_bad_arguments_are_one_line_exit_2(tmp_path):
    r = _launch("--rtf", "-3", "--no-record", "--out", str(tmp_path))
    assert r.returncode == 2 and "--rtf" in r.stderr and "Traceback" not in r.stderr
    r = _launch("--params-file", str(tmp_path / "none.yaml"), "--out", str(tmp_path))
    assert r.returncode == 2 and "none.yaml" in r.stderr
