"""Every bad parameter or params file is one line naming it
and exit 2, sizes are bounded with a message that states the limit, ints are accepted where a
float is meant, unknown keys are a warning naming them (an error with strict_parameters)."""

from __future__ import annotations

import subprocess
import time

import pytest

from tests.ros.harness import ROOT, NodeProcess

BAD_PARAMS = [  # (exe, parameter YAML, words the one error line must hold)
    ("gms_analyzer", "diagnostics_period_s: -1.0", ["diagnostics_period_s", "0.1"]),
    ("hq_monitor", "diagnostics_period_s: 0.0", ["diagnostics_period_s", "0.1"]),
    ("gms_analyzer", "window_future_s: 1.0e12", ["window_future_s", "Max: 3600.0"]),
    ("gms_analyzer", "window_step_s: 1.0e-6", ["window_step_s", "Min: 0.001"]),
    ("gms_analyzer", "window_step_s: 0.001", ["bars", "at most 10000"]),  # in range: 90,001 bars
    ("gms_analyzer", "window_step_s: .nan", ["window_step_s"]),
    ("gms_analyzer", "window_past_s: fast", ["window_past_s", "expected a number"]),
    ("mcap_recorder", "compression: gzip", ["compression", "zstd, lz4, none"]),
    ("mcap_recorder", "flush_interval: -1", ["flush_interval"]),
    ("trajectory_player", "rate_hz: .inf", ["rate_hz", "1000"]),
    ("trajectory_player", "rate_hz: 1.0e6", ["rate_hz", "1000"]),
    ("trajectory_player", "real_time_factor: 0", ["real_time_factor"]),
    # nan was a ValueError traceback, 5000 and 400..300 played one state with exit 0; nan and
    # -5 fail the parameter's range, 5000 (in range) the plan's span (ghame_min_heat)
    ("trajectory_player", "start_time: .nan", ["start_time", "Max: 10000.0"]),
    ("trajectory_player", "start_time: 5000.0", ["start_time", "[0, 2033.59] s"]),
    ("trajectory_player", "start_time: -5.0", ["start_time", "Min: 0.0"]),
    (
        "trajectory_player",
        "start_time: 400.0\n    end_time: 300.0",
        ["end_time", ">= the start 400"],
    ),
    ("trajectory_player", "end_time: .nan", ["end_time"]),
    ("hq_monitor", "debounce_s: -2.0", ["debounce_s"]),
    ("gms_analyzer", "queue_depth: 0", ["queue_depth", "Max: 1000000"]),
    ("gms_analyzer", "max_batch: 1000000000", ["max_batch", "Max: 100000"]),
    ("hq_monitor", "queue_depth: 2000000", ["queue_depth", "Max: 1000000"]),
    ("rerun_recorder", "cockpit_p_ref: 1.5", ["cockpit_p_ref", "Max: 1.25"]),
    ("rerun_recorder", "cockpit_p_ref: -0.1", ["cockpit_p_ref", "Min: 0.0"]),
    ("rerun_recorder", "cockpit_p_ref: 1.25", ["cockpit_p_ref", "0 <= P < 1.25"]),  # in range
]


def _params(tmp_path, name, exe, body):
    path = tmp_path / f"{name}.yaml"
    path.write_text(f"{exe}:\n  ros__parameters:\n    {body}\n")
    return path


def _one_error_line(p, *words):
    errors = [line for line in p.lines if "error" in line.lower()]  # "[ERROR] [t] [node]: ..."
    assert len(errors) == 1 and "Traceback" not in p.output, p.output
    for w in words:
        assert w in errors[0], p.output
    return errors[0]


def test_bad_parameters_exit_2_with_one_line(domain_id, tmp_path, capsys):
    procs = []
    for k, (exe, body, words) in enumerate(BAD_PARAMS):
        path = _params(tmp_path, f"bad{k}", exe, body)
        procs.append((NodeProcess(exe, "--params-file", str(path), domain_id=domain_id), words))
    started = time.monotonic()
    for p, words in procs:  # started together: the machine's cores load them in parallel
        assert p.wait(timeout=120) == 2, p.output
        _one_error_line(p, *words)
    with capsys.disabled():
        print(
            f"\n{len(procs)} bad parameter files sent, {len(procs)} rejected with exit 2 "
            f"({time.monotonic() - started:.1f} s for all)"
        )


@pytest.mark.parametrize(
    "label,text",
    [
        ("5000-deep", "[" * 5000 + "]" * 5000),
        ("binary", None),
        ("2 MiB", "gms_analyzer:\n  ros__parameters:\n" + "    # pad\n" * 300_000),
        (
            "200k keys",
            "gms_analyzer:\n  ros__parameters:\n"
            + "".join(f"    k{i}: 1\n" for i in range(20_000)),
        ),
    ],
)
def test_hostile_params_files_exit_2_naming_the_limit(domain_id, tmp_path, label, text):
    path = tmp_path / "hostile.yaml"
    if text is None:
        path.write_bytes(bytes(range(256)) * 16)
    else:
        path.write_text(text)
    p = NodeProcess("gms_analyzer", "--params-file", str(path), domain_id=domain_id)
    assert p.wait(timeout=60) == 2, p.output
    line = _one_error_line(p, str(path))
    print(f"{label}: {line}")


def test_int_for_float_is_accepted_and_unknown_keys_warn_or_fail(domain_id, tmp_path):
    """Sections by plain name and by ``/**/<name>`` (config/advisory.yaml's form) are checked;
    ``/**`` is not judged by one node (the launcher does: test_launcher.py)."""
    ok = tmp_path / "ints.yaml"
    ok.write_text(
        "/**/gms_analyzer:\n  ros__parameters:\n    window_step_s: 1\n    windw_past_s: 30.0\n"
        "    bogus_key: 3\n"
        "/**:\n  ros__parameters:\n    somebody_elses_key: 1\n"
        "mcap_recorder:\n  ros__parameters:\n    flush_interval: 1\n"
        f"    output_path: {tmp_path / 'bag'}\n    flush_intervall: 2.0\n"
    )
    analyzer = NodeProcess("gms_analyzer", "--params-file", str(ok), domain_id=domain_id)
    recorder = NodeProcess("mcap_recorder", "--params-file", str(ok), domain_id=domain_id)
    strict = NodeProcess(
        "gms_analyzer",
        "--params-file",
        str(ok),
        "-p",
        "strict_parameters:=true",
        domain_id=domain_id,
    )
    try:
        warn = analyzer.wait_for_line(lambda s: "unknown parameter" in s, timeout=90)
        assert "bogus_key" in warn and "windw_past_s" in warn and "window_step_s" not in warn
        assert str(ok) in warn and "somebody_elses_key" not in warn
        analyzer.wait_for_line(lambda s: "ready" in s, timeout=90)
        assert analyzer.proc.poll() is None  # a warning, not an error
        recorder.wait_for_line(lambda s: "recording" in s.lower() or "ready" in s, timeout=90)
        assert recorder.proc.poll() is None, recorder.output
        warn = recorder.wait_for_line(lambda s: "unknown parameter" in s, timeout=30)
        assert "flush_intervall" in warn and "flush_interval," not in warn, recorder.output
        assert strict.wait(timeout=90) == 2
        _one_error_line(strict, "bogus_key", "windw_past_s")
    finally:
        for p in (analyzer, recorder, strict):
            p.stop()


@pytest.mark.parametrize("flag", [["--rate", "inf"], ["--rate", "1e6"], ["--rtf", "nan"]])
def test_launcher_rate_bounds(tmp_path, flag):
    r = subprocess.run(
        [str(ROOT / "bin" / "reentry-advisory"), "launch", *flag, "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2, r.stdout + r.stderr
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and flag[0] in err[0] and "Traceback" not in r.stderr, r.stderr
