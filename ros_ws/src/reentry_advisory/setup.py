import os
from glob import glob
from pathlib import Path

from setuptools import find_packages, setup

PACKAGE = "reentry_advisory"
REPO_CONFIG = Path(__file__).resolve().parents[3] / "config"

# Node executables: installed to install/reentry_advisory/lib/reentry_advisory/<exe> (setup.cfg),
# which is where `ros2 run reentry_advisory <exe>` looks.
NODES = {
    "trajectory_player": "reentry_advisory.nodes.trajectory_player:main",
    "gms_analyzer": "reentry_advisory.nodes.gms_analyzer:main",
    "hq_monitor": "reentry_advisory.nodes.hq_monitor:main",
    "mcap_recorder": "reentry_advisory.recorders.mcap_recorder:main",
    "rerun_recorder": "reentry_advisory.recorders.rerun_recorder:main",
    "bag_replay": "reentry_advisory.nodes.bag_replay:main",
    "foxglove_bridge": "reentry_advisory.nodes.foxglove_bridge:main",
}

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
        # The suite's ROS params file lives at the repository root (config/advisory.yaml, beside
        # the vehicle and trajectory data); installed here, the launch file and the launcher find
        # it through the ament index (share/reentry_advisory/config/advisory.yaml).
        (f"share/{PACKAGE}/config", [os.path.relpath(REPO_CONFIG / "advisory.yaml")]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Reentry advisory developers",
    description="Live cockpit stability advisory nodes over the reentry_gms core library",
    license="Apache-2.0",
    entry_points={"console_scripts": [f"{exe} = {target}" for exe, target in NODES.items()]},
)
