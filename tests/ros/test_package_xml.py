"""package.xml of both ROS packages: parsed by catkin_pkg (what colcon and rosdep read), and every
ROS package the nodes, launcher and launch file import is declared as an exec dependency, every
one the tests import as a test (or exec) dependency. No DDS, no processes."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from tests.ros.harness import ROOT

SRC = ROOT / "ros_ws" / "src"


def _package(name: str):
    from catkin_pkg.package import parse_package

    return parse_package(str(SRC / name / "package.xml"))


def _ros_imports(files: list[Path]) -> set[str]:
    """Top-level modules imported by files that are installed ROS packages (ament index)."""
    from ament_index_python.packages import get_packages_with_prefixes

    ros = set(get_packages_with_prefixes())
    found = set()
    for f in files:
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                found |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                found.add(node.module.split(".")[0])
    return found & ros


def test_node_imports_are_exec_depends_and_test_imports_test_depends():
    pkg = _package("reentry_advisory")
    exec_deps = {d.name for d in pkg.exec_depends}
    test_deps = {d.name for d in pkg.test_depends}
    node_files = [*(SRC / "reentry_advisory" / "reentry_advisory").rglob("*.py")]
    node_files += [*(SRC / "reentry_advisory" / "launch").glob("*.py")]
    assert {"gms_analyzer.py", "rerun_recorder.py", "launcher.py"} <= {f.name for f in node_files}
    needed = _ros_imports(node_files) - {"reentry_advisory"}
    assert needed and needed <= exec_deps, needed - exec_deps
    test_files = [*(ROOT / "tests").rglob("*.py")]
    needed_by_tests = _ros_imports(test_files) - {"reentry_advisory"}
    assert needed_by_tests <= exec_deps | test_deps, needed_by_tests - exec_deps - test_deps
    assert {"python3-numpy", "python3-scipy", "python3-pytest"} <= exec_deps | test_deps


@pytest.mark.parametrize("name", ["reentry_msgs", "reentry_advisory"])
def test_package_xml_parses_as_format_3(name):
    pkg = _package(name)
    assert pkg.package_format == 3 and pkg.name == name
    pkg.validate()  # catkin_pkg's own checks (name, version, maintainer, license)
    if name == "reentry_msgs":  # std_msgs/Header in every stamped message
        assert {"std_msgs", "builtin_interfaces"} <= {d.name for d in pkg.build_depends}
        assert {"std_msgs", "rosidl_default_runtime"} <= {d.name for d in pkg.exec_depends}
