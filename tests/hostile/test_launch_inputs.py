"""Start times and trajectories the suite cannot fly, given to the launcher.

What was found: `launch --start-time nan` (and inf) ended in "Caught exception in launch",
exit 1 (the launch argument check raised inside the launch file); a CSV with times x1e15 passed
`trajectory check`, then the player failed in np.arange after every node had started and the
launcher printed "its last log lines:" followed by nothing; `--start-time 5000` (past the end)
or `--start-time 400 --end-time 300` started the suite to have the player refuse it. Now each
is one line naming the option, file and row, or parameter, exit 2, before any node starts (the
launcher's first line, "launch: ROS_DOMAIN_ID=...", never appears).
"""

from __future__ import annotations

import subprocess

import pytest

from reentry_gms.io.trajectory_file import load_trajectory
from reentry_gms.paths import default_trajectory
from tests.hostile.test_files import _shift_t, _write
from tests.ros.harness import ROOT, ros_env

CLI = ROOT / "bin" / "reentry-advisory"


def _launch(*args: str, timeout=180):
    p = subprocess.run(
        [str(CLI), "launch", "--no-record", "--no-standby", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=ros_env(0),
    )
    return p.returncode, [ln for ln in p.stderr.splitlines() if ln.strip()], p.stdout


def _refused_before_start(tmp_path, *args: str) -> str:
    rc, err, out = _launch("--out", str(tmp_path / "out"), *args)
    assert rc == 2, (rc, err, out)
    assert len(err) == 1 and "Traceback" not in err[0] and "Caught exception" not in err[0], err
    assert "ROS_DOMAIN_ID" not in out and not (tmp_path / "out" / "logs").exists(), out
    return err[0]


@pytest.mark.parametrize(
    "args,words",
    [
        (["--start-time", "nan"], ["--start-time nan", "not a finite time"]),
        (["--start-time", "inf"], ["--start-time inf", "not a finite time"]),
        (["--end-time=-inf"], ["--end-time -inf", "not a finite time"]),
        (["--start-time", "5000"], ["start_time 5000", "[0, 2033.59"]),  # ghame_min_heat
        (["--start-time", "400", "--end-time", "300"], ["end_time 300", ">= the start 400"]),
    ],
    ids=["start nan", "start inf", "end -inf", "start past the end", "end before start"],
)
def test_play_window_the_suite_cannot_fly(tmp_path, args, words):
    line = _refused_before_start(tmp_path, *args)
    for w in words:
        assert w in line, line
    print(f"{' '.join(args)}: {line}")


def test_launch_argument_nan_through_the_launch_file_is_one_line(tmp_path):
    """The same check as launch arguments (what `ros2 launch ... start_time:=nan` passes):
    run_launch turns it into one InputError, exit 2, and the launch file never raises."""
    from reentry_advisory.cli import build_parser
    from reentry_advisory.cli.launch import launch_arguments
    from reentry_advisory.supervisor.launch_arguments import LaunchArgumentError
    from reentry_advisory.supervisor.suite_launch import run_launch

    args = build_parser().parse_args(["launch", "--out", str(tmp_path / "out"), "--no-record"])
    arguments = launch_arguments(args) | {"start_time": "nan"}
    with pytest.raises(LaunchArgumentError, match="start_time:=nan"):
        run_launch(arguments)
    assert not (tmp_path / "out" / "logs").exists()


def test_csv_with_times_x1e15_is_refused_by_launch_naming_the_row(tmp_path):
    traj = load_trajectory(default_trajectory())
    path = _write(tmp_path, traj, _shift_t(factor=1e15), name="x1e15.csv")
    line = _refused_before_start(tmp_path, "--trajectory", str(path))
    assert str(path) in line and "column 't'" in line and "beyond 10000 s" in line, line
    print(f"x1e15 CSV: {line}")


def test_last_log_lines_of_a_silent_process_say_so(tmp_path):
    """The launcher's "its last log lines:" is never followed by nothing: a process that logged
    nothing is named as such, with its log file."""
    from launch.actions import ExecuteProcess
    from reentry_advisory.supervisor.launched import LaunchedNode

    node = LaunchedNode("silent", ExecuteProcess(cmd=["true"]), tmp_path / "logs" / "silent.log")
    text = node.last_lines()
    assert text.strip() and "logged nothing" in text and "silent.log" in text, text
    node.tail.extend(["a", "b"])
    assert node.last_lines() == "    a\n    b"
