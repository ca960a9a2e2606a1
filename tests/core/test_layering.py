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
