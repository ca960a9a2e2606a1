"""Trajectories by name on both launch paths: `reentry-advisory launch --trajectory NAME` and
`ros2 launch ... trajectory:=NAME` take the shipped names (the core's resolve_trajectory, the one
definition `reentry-gms analyze NAME` uses) or a path; an unknown name is one line, exit 2,
nothing started; the default is ghame_min_heat."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import pytest

from tests.ros.harness import ROOT, new_domain_id, ros_env

ROS2 = shutil.which("ros2")


def test_the_launch_argument_resolves_shipped_names_and_paths(tmp_path):
    from reentry_advisory.supervisor.launch_arguments import LaunchArgumentError, trajectory

    from reentry_gms.paths import config_dir

    folder = config_dir() / "trajectories"
    for name in ("orbiter049_min_heat", "ghame_orbiter049", "ghame_min_heat"):
        assert trajectory(name) == str(folder / f"{name}.csv")
    assert trajectory("  ghame_min_heat ") == str(folder / "ghame_min_heat.csv")
    assert trajectory("") == ""
    mine = tmp_path / "mine.csv"
    assert trajectory(str(mine)) == str(mine)  # a path stays a path (its checks come later)
    with pytest.raises(LaunchArgumentError) as err:
        trajectory("ghame_orbiter")
    text = str(err.value)
    assert "no such file or shipped trajectory" in text and "ghame_orbiter049" in text
    assert "ghame_min_heat" in text and "orbiter049_min_heat" in text


def test_an_unknown_name_is_one_line_and_exit_2_before_anything_starts(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "reentry_advisory.cli", "launch", "--trajectory", "ghame_orbiter",
         "--out", str(tmp_path / "out"), "--domain-id", str(new_domain_id())],
        env=dict(os.environ), capture_output=True, text=True, timeout=120, cwd=ROOT,
    )  # fmt: skip
    assert r.returncode == 2, r.stdout + r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "ghame_orbiter: no such file or shipped trajectory" in lines[0]
    assert "launch: all nodes ready" not in r.stdout


@pytest.mark.skipif(ROS2 is None, reason="no ros2 command (make setup builds it)")
def test_ros2_launch_plays_a_shipped_trajectory_by_name(tmp_path):
    out = tmp_path / "run"
    r = subprocess.run(
        [ROS2, "launch", "reentry_advisory", "reentry_advisory.launch.py", f"out:={out}",
         "node_output:=log", "trajectory:=ghame_orbiter049", "start_time:=1500",
         "end_time:=1510", "rtf:=20", "record:=false", "standby:=false"],
        env=ros_env(new_domain_id()), capture_output=True, text=True, timeout=600, cwd=ROOT,
    )  # fmt: skip
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    log = (out / "logs" / "trajectory_player.log").read_text()
    assert "playing " + str(ROOT / "config" / "trajectories" / "ghame_orbiter049.csv") in log
    player = json.loads((out / "logs" / "trajectory_player_summary.json").read_text())
    assert player["published"]["/reentry/flight_state"] == 51
    # GHAME trims this path from 1483 s: every state played is flyable
    assert player["unflyable_states_published"] == 0
    assert player["plan_flyability"]["samples"] == 1966
    assert "plan: GHAME cannot fly 0 of 51 flight states played" in r.stdout
