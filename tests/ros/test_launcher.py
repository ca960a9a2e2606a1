"""`reentry-advisory launch`: every node as its own process, clean shutdown, summary, failures."""

from __future__ import annotations

import json
import os
import re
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


def _params_copy(tmp_path, edit=lambda text: text):
    """config/advisory.yaml, edited, as a params file of its own."""
    from reentry_gms.paths import config_dir

    path = tmp_path / "params.yaml"
    path.write_text(edit((config_dir() / "advisory.yaml").read_text()))
    return path


def test_launch_flies_a_window_and_prints_the_summary(tmp_path):
    """Also: a ``/**`` key that no node of the run declares is one warning naming file and key
    (the launcher asks every node for its parameters); one that some node declares is not."""
    out = tmp_path / "run"
    domain = new_domain_id()
    params = _params_copy(
        tmp_path, lambda t: t + "\n/**:\n  ros__parameters:\n    use_sim_time: true\n"
        "    nobodys_key: 1\n"
    )  # fmt: skip
    r = _launch(
        "--start-time", "200", "--end-time", "330", "--no-record", "--out", str(out),
        "--domain-id", str(domain), "--params-file", str(params), "--rtf", "10000",
    )  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    text = r.stdout
    warnings = [line for line in text.splitlines() if "unknown parameter" in line]
    assert len(warnings) == 1 and str(params) in warnings[0], text
    assert "nobodys_key" in warnings[0] and "use_sim_time" not in warnings[0]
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
    assert "[gms_analyzer]: summary:" in (out / "logs" / "gms_analyzer.log").read_text()
    # 130 s in 13 ms is beyond any machine: said, with what was achieved, and nothing lost.
    run = json.loads((out / "run_summary.json").read_text())
    assert 0 < run["effective_rtf"] < 9000 and run["complete"]
    said = re.search(r"real-time factor achieved ([0-9.]+), not the requested 10000", text)
    assert said and abs(float(said.group(1)) - run["effective_rtf"]) <= 0.051, text
    cpu_line = next(line for line in text.splitlines() if "CPU per flight state [ms]" in line)
    for name in ("trajectory_player", "gms_analyzer", "hq_monitor"):
        assert 0 < run["cpu_ms_per_state"][name] < 1e3 and name in cpu_line
    _no_leftover_nodes(domain)


def test_launch_reports_the_node_that_failed(tmp_path):
    bad = tmp_path / "broken.csv"
    bad.write_text("t,xi\n0,0\n")
    out = tmp_path / "run"
    domain = new_domain_id()
    # A file the player would refuse is refused by the launcher before any node starts.
    r = _launch("--trajectory", str(bad), "--no-record", "--no-standby", "--out", str(out),
                "--domain-id", str(domain))  # fmt: skip
    assert r.returncode == 2, r.stdout + r.stderr
    assert str(bad) in r.stderr and "ROS_DOMAIN_ID" not in r.stdout, r.stdout + r.stderr
    # A parameter only the player checks: the player fails, the launcher names it.
    r = _launch("--node-param", "trajectory_player:rate_hz:=0", "--no-record", "--no-standby",
                "--out", str(out), "--domain-id", str(domain))  # fmt: skip
    assert r.returncode == 2, r.stdout + r.stderr
    text = r.stdout + r.stderr
    assert "trajectory_player failed (exit code 2)" in text
    assert "rate_hz" in text  # its last log line names the parameter
    _no_leftover_nodes(domain)


def test_launch_strict_makes_an_unknown_key_one_line_exit_2(tmp_path):
    """--strict: a misspelt key in a node's ``/**/<name>`` section stops the launch before
    anything is flown: one line on stderr naming the file and the key, exit 2, no node left."""
    params = _params_copy(
        tmp_path,
        lambda t: t.replace("/**/hq_monitor:\n  ros__parameters:\n",
                            "/**/hq_monitor:\n  ros__parameters:\n    debounse_s: 2.0\n"),
    )  # fmt: skip
    domain = new_domain_id()
    r = _launch("--strict", "--no-record", "--no-standby", "--params-file", str(params), "--out",
                str(tmp_path / "run"), "--domain-id", str(domain))  # fmt: skip
    assert r.returncode == 2, r.stdout + r.stderr
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in r.stderr, r.stderr
    assert "hq_monitor" in err[0] and str(params) in err[0] and "debounse_s" in err[0], err
    _no_leftover_nodes(domain)


def test_launch_bad_arguments_are_one_line_exit_2(tmp_path):
    r = _launch("--rtf", "-3", "--no-record", "--out", str(tmp_path))
    assert r.returncode == 2 and "--rtf" in r.stderr and "Traceback" not in r.stderr
    r = _launch("--params-file", str(tmp_path / "none.yaml"), "--out", str(tmp_path))
    assert r.returncode == 2 and "none.yaml" in r.stderr


def test_foxglove_without_recording_serves_and_view_without_recording_is_refused(
    domain_id, tmp_path
):
    """--foxglove with --no-record starts the bridge (it did nothing, without a word); --view
    needs the rerun_recorder's stream, so with --no-record it is one line and exit 2."""
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = tmp_path / "fox"
    r = _launch("--start-time", "1000", "--end-time", "1010", "--rtf", "5", "--no-record",
                "--no-standby", "--foxglove", str(port), "--out", str(out),
                "--domain-id", str(domain_id))  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    assert f"Foxglove WebSocket server (live): ws://127.0.0.1:{port}" in r.stdout, r.stdout
    log = (out / "logs" / "foxglove_bridge.log").read_text()
    assert f"Foxglove WebSocket server on ws://127.0.0.1:{port}" in log, log
    forwarded = re.search(r"forwarded (\d+) messages", log)
    assert forwarded and int(forwarded.group(1)) > 0, log  # it bridged the run's topics
    r = _launch("--no-record", "--view", "--out", str(tmp_path / "view"))
    assert r.returncode == 2 and "not with --no-record" in r.stderr, r.stdout + r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
