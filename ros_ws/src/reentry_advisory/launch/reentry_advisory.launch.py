"""ros2 launch reentry_advisory reentry_advisory.launch.py [rtf:=X] [rate:=HZ] [trajectory:=F]
    [start_time:=S] [end_time:=S] [out:=DIR] [record:=true|false] [namespace:=NS] [params:=YAML]
    [dispersion_summary:=FILE] ... (``ros2 launch reentry_advisory reentry_advisory.launch.py
    --show-args`` lists them all)

The suite's one launch path: ``reentry-advisory launch`` (and ``make run``) runs this file
through LaunchService with its options as these arguments. gms_analyzer, hq_monitor, the
recorders (unless record:=false), trajectory_player and the warm standbys, every node on the
player's clock (use_sim_time) with the params file installed to
share/reentry_advisory/config/advisory.yaml, DDS on localhost; the supervisor action
(reentry_advisory.supervisor.launcher) plays the entry once everything is ready, restarts a crashed
analyzer or monitor, stops the producers first and the recorders once they hold everything,
prints the accounting table and ends the launch (non-zero exit code on any loss).

Arguments are typed: rtf:=20 and rtf:=20.0 are the same; a value that is not a number, or out of
range, stops the launch with one error naming the argument (exit code 1).
"""

from __future__ import annotations

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from reentry_advisory.supervisor.launch_arguments import ARGUMENTS
from reentry_advisory.supervisor.suite_launch import suite


def generate_launch_description() -> LaunchDescription:
    declared = [
        DeclareLaunchArgument(name, default_value=default, description=description)
        for name, (default, description, _) in ARGUMENTS.items()
    ]
    return LaunchDescription([*declared, OpaqueFunction(function=suite)])
