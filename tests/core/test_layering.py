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
    "review": {"io", "gms", "stability", "advisory", "trajectory"},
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


# ---- the ROS package -----------------------------------------------------------------------------
ROS_PKG = SRC.parents[1] / "ros_ws" / "src" / "reentry_advisory" / "reentry_advisory"
ROS_IMPORTS = (*ROS_MODULES, "rcl_interfaces", "diagnostic_msgs", "sensor_msgs", "rosgraph_msgs",
               "std_srvs", "launch", "launch_ros")  # fmt: skip
# What each subpackage of reentry_advisory may import from it (besides itself). The direction:
# core <- bag <- ros (the helper layer) <- recorders, live <- nodes, supervisor <- cli.
ROS_ALLOWED: dict[str, set[str]] = {
    "bag": set(),
    "ros": {"bag"},
    "live": {"ros"},
    "recorders": {"ros", "bag"},
    "nodes": {"ros", "bag", "live", "recorders"},
    "supervisor": {"ros", "bag", "live", "recorders"},
    "cli": {"ros", "bag", "live", "recorders", "nodes", "supervisor"},
    "__init__": {"ros"},
}
# Modules that import no ROS: usable and tested without a ROS environment; they import only each
# other and the core. Every module of a subpackage listed with "*".
ROS_FREE = {
    "bag.*", "live.*", "ros.readiness", "ros.names", "ros.processes", "supervisor.preflight",
}  # fmt: skip


def _ros_modules() -> dict[str, Path]:
    """Dotted name below reentry_advisory -> file, for every module of the package."""
    out = {}
    for path in sorted(ROS_PKG.rglob("*.py")):
        parts = path.relative_to(ROS_PKG).with_suffix("").parts
        if parts[-1] == "__init__" and len(parts) > 1:
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _ros_free(name: str) -> bool:
    return name in ROS_FREE or f"{name.split('.')[0]}.*" in ROS_FREE


def _ros_imports(path: Path) -> list[tuple[int, str]]:
    """(line, dotted module) of every absolute import; ``from pkg import mod`` gives pkg.mod when
    mod is a module of the package."""
    tree = ast.parse(path.read_text(), filename=str(path))
    modules = _ros_modules()
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and not node.level:
            mod = node.module or ""
            found.append((node.lineno, mod))
            if mod.startswith("reentry_advisory"):
                below = mod.removeprefix("reentry_advisory").lstrip(".")
                for a in node.names:
                    sub = f"{below}.{a.name}".lstrip(".")
                    if sub in modules:
                        found.append((node.lineno, f"reentry_advisory.{sub}"))
    return found


def test_the_package_is_laid_out_by_concept():
    """No module at the package's top level besides __init__, and every subpackage has a rule."""
    top = {p.stem for p in ROS_PKG.glob("*.py")}
    subs = {p.parent.name for p in ROS_PKG.glob("*/__init__.py")}
    assert top == {"__init__"}, f"modules at the top level: {sorted(top - {'__init__'})}"
    assert subs == set(ROS_ALLOWED) - {"__init__"}
    listed = {n for n in ROS_FREE if not n.endswith(".*")}
    assert listed <= set(_ros_modules()), "a listed ROS-free module is missing"


def test_ros_free_modules_import_no_ros():
    bad = []
    for name, path in _ros_modules().items():
        if not _ros_free(name):
            continue
        for line, mod in _ros_imports(path):
            top, _, rest = mod.partition(".")
            if top in ROS_IMPORTS:
                bad.append(f"{name}:{line}: {mod} (imports no ROS)")
            elif top == "reentry_advisory" and rest and not _ros_free(rest):
                if rest in _ros_modules() and "." in rest:
                    bad.append(f"{name}:{line}: {mod} (imports only the ROS-free modules)")
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("name", sorted(_ros_modules()))
def test_ros_package_import_direction(name):
    """A subpackage imports only those its rule allows (e.g. a node no supervisor module), and
    the core no module of the ROS package."""
    path = _ros_modules()[name]
    me = name.split(".")[0]
    allowed = ROS_ALLOWED[me] | {me}
    bad = []
    for line, mod in _ros_imports(path):
        parts = mod.split(".")
        if parts[0] == "reentry_advisory" and len(parts) > 1 and parts[1] not in allowed:
            bad.append(f"line {line}: {mod} ({me} may import {sorted(allowed)})")
    assert not bad, f"reentry_advisory.{name} breaks the layering:\n" + "\n".join(bad)


def test_the_ros_check_catches_a_violation():
    """The rule is not vacuous: a node importing the supervisor is reported."""
    bad = ROS_PKG / "nodes" / "_layering_probe.py"
    try:
        bad.write_text("from reentry_advisory.supervisor import launcher\n")
        with pytest.raises(AssertionError, match="breaks the layering"):
            test_ros_package_import_direction("nodes._layering_probe")
    finally:
        bad.unlink()


def test_the_core_imports_no_ros_package_module():
    bad = [
        f"{path.relative_to(SRC)}:{line}: {mod}"
        for path in MODULES
        for line, mod in _imports(path)
        if mod.split(".")[0] == "reentry_advisory"
    ]
    assert not bad, "\n".join(bad)
