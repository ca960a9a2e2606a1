"""The core's import direction (src/reentry_gms/__init__.py): a subpackage may import those
above it in the layer order, never those below, and the core never imports ROS.

A small AST check over every module, including imports inside functions: a rule that only held
at module level would let the layering rot one lazy import at a time.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src" / "reentry_gms"

BASE = {"units", "errors", "paths", "atmosphere"}
# What each part of the core may import from reentry_gms (besides itself and the base modules).
ALLOWED: dict[str, set[str]] = {
    "base": set(),
    "io": set(),
    "gms": set(),
    "trajectory": {"io", "stability"},
    "stability": {"io"},
    "analysis": {"io", "gms", "stability", "advisory"},
    "advisory": {"io", "gms", "stability"},
    "dispersion": {"io", "gms", "stability"},
    "validation": {"io", "stability"},
    "review": {"io", "gms", "stability", "advisory"},
    "commands": {
        "io",
        "gms",
        "trajectory",
        "stability",
        "analysis",
        "advisory",
        "dispersion",
        "validation",
        "cli_dispatch",
    },
    "cli": {"cli_dispatch", "commands"},
    "cli_dispatch": {"commands"},
}
ROS_MODULES = ("rclpy", "reentry_msgs", "std_msgs", "builtin_interfaces", "rosidl", "ament_index")


def _part(module: str) -> str:
    """The layer of a dotted reentry_gms module name ('reentry_gms.gms.roots' -> 'gms')."""
    parts = module.split(".")
    if len(parts) < 2:
        return "base"
    head = parts[1]
    return "base" if head in BASE or head == "__init__" else head


def _imports(path: Path) -> list[tuple[int, str]]:
    tree = ast.parse(path.read_text(), filename=str(path))
    package = ".".join(("reentry_gms", *path.relative_to(SRC).with_suffix("").parts[:-1]))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                mod = f"{base}.{node.module}" if node.module else base
            else:
                mod = node.module or ""
            found.append((node.lineno, mod))
            if mod == "reentry_gms":  # from reentry_gms import gms  -> a subpackage import
                found += [(node.lineno, f"reentry_gms.{a.name}") for a in node.names]
    return found


MODULES = sorted(SRC.rglob("*.py"))


def _module_name(path: Path) -> str:
    return "reentry_gms." + ".".join(path.relative_to(SRC).with_suffix("").parts)


def test_every_subpackage_has_a_rule():
    parts = {_part(_module_name(p)) for p in MODULES}
    assert parts <= set(ALLOWED), f"no layering rule for {sorted(parts - set(ALLOWED))}"


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(SRC)))
def test_import_direction(path: Path):
    me = _part(_module_name(path))
    bad = []
    for line, mod in _imports(path):
        if mod.split(".")[0] in ROS_MODULES:
            bad.append(f"line {line}: {mod} (the core imports no ROS)")
        elif mod == "reentry_gms" or not mod.startswith("reentry_gms."):
            continue
        else:
            target = _part(mod)
            if target not in {me, "base"} and target not in ALLOWED[me]:
                allowed = sorted(ALLOWED[me]) or "base only"
                bad.append(f"line {line}: {mod} ({me} may import {allowed})")
    assert not bad, f"{path.relative_to(SRC)} breaks the layering:\n" + "\n".join(bad)


def test_the_check_catches_a_violation(tmp_path):
    """The rule is not vacuous: a gms module importing stability is reported."""
    bad = SRC / "gms" / "_layering_probe.py"
    try:
        bad.write_text("def f():\n    from reentry_gms.stability.model import StabilityModel\n")
        with pytest.raises(AssertionError, match="breaks the layering"):
            test_import_direction(bad)
    finally:
        bad.unlink()


# ---- the ROS packages ---------------------------------------------------------------------------
ROS_PKG = SRC.parents[1] / "ros_ws" / "src" / "reentry_advisory" / "reentry_advisory"
ROS_IMPORTS = (*ROS_MODULES, "rcl_interfaces", "diagnostic_msgs", "sensor_msgs", "rosgraph_msgs",
               "std_srvs", "launch", "launch_ros")  # fmt: skip
# reentry_advisory modules that import no ROS (bags, the review, the run's checks, the
# waiting rules, stopping processes): usable and tested without a ROS environment. They import
# only each other and the core.
ROS_FREE = {
    "bag_schema", "mcap_bag", "bag_recover",
    "review_blueprint", "rerun_review", "review_columns", "rerun_arrays", "readiness", "processes",
    "preflight", "names",
}  # fmt: skip
NODES = {"trajectory_player", "gms_analyzer", "hq_monitor", "mcap_recorder", "rerun_recorder",
         "bag_replay", "foxglove_bridge"}  # fmt: skip


def _ros_imports(path: Path) -> list[tuple[int, str]]:
    tree = ast.parse(path.read_text(), filename=str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and not node.level:
            found.append((node.lineno, node.module or ""))
    return found


def test_ros_free_modules_import_no_ros():
    assert ROS_FREE <= {p.stem for p in ROS_PKG.glob("*.py")}, "a listed module is missing"
    bad = []
    for name in sorted(ROS_FREE):
        for line, mod in _ros_imports(ROS_PKG / f"{name}.py"):
            top, _, rest = mod.partition(".")
            if top in ROS_IMPORTS:
                bad.append(f"{name}.py:{line}: {mod} (imports no ROS)")
            elif top == "reentry_advisory" and rest.split(".")[0] not in ROS_FREE:
                bad.append(f"{name}.py:{line}: {mod} (imports only the ROS-free modules)")
    assert not bad, "\n".join(bad)


def test_nodes_do_not_import_the_launch_and_the_core_not_the_nodes():
    """The direction: core <- helper layer <- nodes <- launch; a node imports no launch module,
    the core no ROS package module."""
    launch_side = {"launcher", "suite_launch", "suite_graph", "ordered_stop", "run_report",
                   "launched", "launch_arguments", "cli_launch"}  # fmt: skip
    bad = []
    for name in sorted(NODES):
        for line, mod in _ros_imports(ROS_PKG / f"{name}.py"):
            if mod.startswith("reentry_advisory.") and mod.split(".")[1] in launch_side:
                bad.append(f"{name}.py:{line}: {mod}")
    for path in MODULES:
        for line, mod in _imports(path):
            if mod.split(".")[0] == "reentry_advisory":
                bad.append(f"{path.relative_to(SRC)}:{line}: {mod}")
    assert not bad, "\n".join(bad)
