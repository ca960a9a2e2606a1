from glob import glob

from setuptools import find_packages, setup

PACKAGE = "reentry_advisory"

# Node executables: installed to install/reentry_advisory/lib/reentry_advisory/<exe> (setup.cfg),
# which is where `ros2 run reentry_advisory <exe>` looks.
NODES = {
    "trajectory_player": "reentry_advisory.trajectory_player:main",
}

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Reentry advisory developers",
    description="Live cockpit stability advisory nodes over the reentry_gms core library",
    license="Apache-2.0",
    entry_points={"console_scripts": [f"{exe} = {target}" for exe, target in NODES.items()]},
)
