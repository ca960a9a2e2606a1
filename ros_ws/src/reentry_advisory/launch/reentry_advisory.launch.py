"""ros2 launch reentry_advisory reentry_advisory.launch.py [trajectory:=F] [rate:=HZ] [rtf:=X]
    [out:=DIR] [record:=true|false] [params:=YAML]

For Jazzy hosts with ros2launch installed (not available from the PyPI wheels this project's
machine uses; there `reentry-advisory launch` does the same with a Python supervisor and also
waits for the plan analysis, resumes the player and prints the summary). Every node runs on the
player's /clock (use_sim_time) with the params file; the player starts once the analyzer's
subscription has matched (min_subscribers 1).
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node

from reentry_gms.paths import config_dir


def generate_launch_description():
    params = LaunchConfiguration("params")
    out = LaunchConfiguration("out")
    common = [params, {"use_sim_time": True}]
    record = IfCondition(LaunchConfiguration("record"))
    return LaunchDescription(
        [
            DeclareLaunchArgument("trajectory", default_value="", description="trajectory CSV"),
            DeclareLaunchArgument("rate", default_value="5.0", description="flight states per s"),
            DeclareLaunchArgument("rtf", default_value="1.0", description="real-time factor"),
            DeclareLaunchArgument("out", default_value="bags", description="output directory"),
            DeclareLaunchArgument("record", default_value="true"),
            DeclareLaunchArgument(
                "params",
                default_value=str(config_dir() / "advisory.yaml"),
                description="ROS params file (the repository's config/advisory.yaml)",
            ),
            Node(package="reentry_advisory", executable="gms_analyzer", parameters=common),
            Node(package="reentry_advisory", executable="hq_monitor", parameters=common),
            Node(
                package="reentry_advisory",
                executable="mcap_recorder",
                parameters=[
                    *common,
                    {"output_path": PathJoinSubstitution([out, "reentry_advisory"])},
                ],
                condition=record,
            ),
            Node(
                package="reentry_advisory",
                executable="rerun_recorder",
                parameters=[
                    *common,
                    {"output_path": PathJoinSubstitution([out, "reentry_advisory.rrd"])},
                ],
                condition=record,
            ),
            Node(
                package="reentry_advisory",
                executable="trajectory_player",
                parameters=[
                    *common,
                    {
                        "trajectory_file": LaunchConfiguration("trajectory"),
                        "rate_hz": LaunchConfiguration("rate"),
                        "real_time_factor": LaunchConfiguration("rtf"),
                        "min_subscribers": 1,
                    },
                ],
            ),
        ]
    )
