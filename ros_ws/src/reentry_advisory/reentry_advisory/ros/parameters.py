"""Node parameters, declared and checked in one place: types, rates and unknown keys.

``declare(node, specs)`` declares each parameter from its ``Spec`` (default, description, range,
read-only, choices) and returns the values: a float parameter accepts an int (``flush_interval:
1`` means 1.0), any other type mismatch, a number out of its range or a string not among its
choices is one InputError naming the parameter (exit 2 through run_node).
``check_rate``/``check_rtf`` bound the player's rate and real-time factor (its parameters and
the launcher's ``--rate``/``--rtf``).
``unknown_keys`` lists a params file's keys for a node that the node does not declare (and, given
what every node of a run declares, the ``/**`` keys none of them does).
"""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping
from dataclasses import dataclass

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node

from reentry_gms.errors import InputError

MAX_RATE_HZ = 1000.0  # flight states per mission second
MAX_RTF = 10_000.0  # mission seconds per wall second (the 1964 s entry in 0.2 s)
_KINDS = {bool: "a boolean", int: "an integer", float: "a number", str: "a string"}


def _coerce(name: str, value, default):
    kind = type(default)
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if kind is list:
        if not isinstance(value, list | tuple):
            raise InputError(f"parameter {name}: expected a list, got {value!r:.60}")
        return list(value)
    if type(value) is not kind:
        raise InputError(
            f"parameter {name}: expected {_KINDS.get(kind, kind.__name__)}, got "
            f"{type(value).__name__} {value!r:.60}"
        )
    return value


@dataclass(frozen=True)
class Spec:
    """One parameter, written once: its default, what ``ros2 param describe`` shows (a
    description, an inclusive range for a number: rclpy refuses a ``ros2 param set`` outside it
    with the reason; read_only where the node reads it once at start, so a change at runtime
    could not take effect) and, for a string, the values allowed. ``declare`` checks the value
    at start against the same range and choices (one line naming it, exit 2)."""

    default: object
    description: str
    range: tuple[float, float] | None = None
    read_only: bool = False
    choices: tuple[str, ...] = ()

    def descriptor(self) -> ParameterDescriptor:
        d = ParameterDescriptor(
            dynamic_typing=True,
            description=self.description,
            read_only=self.read_only,
            additional_constraints=" | ".join(self.choices),
        )
        if self.range is not None:
            lo, hi = self.range
            if isinstance(self.default, float):
                d.floating_point_range = [FloatingPointRange(from_value=lo, to_value=hi)]
            elif isinstance(self.default, int) and not isinstance(self.default, bool):
                d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
        return d

    def check(self, name: str, value):
        """``value`` (already of the default's type) if in range and among the choices."""
        number = isinstance(value, int | float) and not isinstance(value, bool)
        if self.range is not None and number:
            check_range(f"parameter {name}", value, *self.range, low_open=False)
        if self.choices and value not in self.choices:
            raise InputError(
                f"parameter {name}: {value!r:.40} is not one of {', '.join(self.choices)}"
            )
        return value


#: every node's diagnostics_period_s (the bounds of diagnostics.NodeDiagnostics)
DIAGNOSTICS_PERIOD = Spec(
    1.0, "[s wall] period of the node's /diagnostics status", (0.1, 3600.0), read_only=True
)
#: every node's summary_file (written at exit by diagnostics.report_summary)
SUMMARY_FILE = Spec("", "JSON summary written at exit ('' = none)", read_only=True)
# tests only: a node made slow on purpose (a recorder per message, the analyzer per state)
TEST_DELAY = Spec(
    0.0, "[s wall] extra time per message (tests: a slow node)", (0.0, 10.0), read_only=True
)
WAIT_FOR_SUBSCRIBED = Spec(
    [""],
    "these nodes (in this namespace), the recorders, must be in this node's graph subscribed to "
    "the streams they record, and its writers must have matched them, before its first state "
    "(player) or its ready: true (analyzer, monitor)",
    read_only=True,
)
TEST_START_DELAY = Spec(
    0.0,
    "[s wall] extra time before the node subscribes (tests: a slow start)",
    (0.0, 60.0),
    read_only=True,
)


def declare(node: Node, specs: Mapping[str, Spec]) -> dict[str, object]:
    """Declare the parameters (each with its spec's default and descriptor) and return their
    values, checked against the specs."""
    return {
        name: spec.check(
            name,
            _coerce(
                name,
                node.declare_parameter(name, spec.default, spec.descriptor()).value,
                spec.default,
            ),
        )
        for name, spec in specs.items()
    }


def check_range(what: str, value: float, low: float, high: float, low_open: bool = True) -> float:
    """value if finite and in (low, high] (or [low, high]), else InputError naming ``what``."""
    ok = math.isfinite(value) and (value > low if low_open else value >= low) and value <= high
    if not ok:
        bracket = "(" if low_open else "["
        raise InputError(f"{what} {value}: must be in {bracket}{low:g}, {high:g}]")
    return float(value)


def check_rate(what: str, hz: float) -> float:
    """Flight states per mission second, in (0, MAX_RATE_HZ]."""
    return check_range(what, hz, 0.0, MAX_RATE_HZ)


def check_rtf(what: str, rtf: float) -> float:
    """Real-time factor, in (0, MAX_RTF]."""
    return check_range(what, rtf, 0.0, MAX_RTF)


def _flatten(section: Mapping, prefix: str = "") -> list[str]:
    out = []
    for k, v in section.items():
        key = f"{prefix}{k}"
        out += _flatten(v, key + ".") if isinstance(v, Mapping) else [key]
    return out


WILDCARD = "/**"  # the section every node reads


def unknown_keys(
    doc: Mapping, node: Node | None, declared_anywhere: Collection[str] | None = None
) -> list[str]:
    """Keys a params file gives that nobody will read.

    ``node``: the keys of its own sections (by name, fully qualified name, or ``/**/<name>``)
    that it did not declare. ``declared_anywhere`` (the parameters every node of the run
    declared; the launcher collects them): also the ``/**`` keys that no node declares. A node
    alone does not judge ``/**``: a key there it does not know may be another node's."""
    keys: list[str] = []
    if node is not None:
        fq = node.get_fully_qualified_name()
        names = {node.get_name(), fq, fq[1:], f"{WILDCARD}/{node.get_name()}"}
        for section_name, section in doc.items():
            if section_name in names:
                keys += [k for k in _flatten(section.get("ros__parameters", {}))
                         if not node.has_parameter(k)]  # fmt: skip
    if declared_anywhere is not None and isinstance(doc.get(WILDCARD), Mapping):
        known = set(declared_anywhere)
        keys += [
            f"{WILDCARD}: {k}"
            for k in _flatten(doc[WILDCARD].get("ros__parameters", {}))
            if k not in known and not (node is not None and node.has_parameter(k))
        ]
    return sorted(set(keys))


def help_requested(argv: list[str]) -> bool:
    """``--help``/``-h`` among a node process' arguments, plain or after ``--ros-args`` (where
    rclpy would refuse it as an unknown ROS argument, with a traceback)."""
    return any(a in ("--help", "-h") for a in argv[1:])


def help_text(name: str, specs: Mapping[str, Spec], doc: str | None = None) -> str:
    """What ``<node> --help`` prints: the node's first docstring paragraph, how to pass
    parameters, and every parameter with its default, range or choices, description and
    whether it is read-only."""
    lines = [f"usage: ros2 run reentry_advisory {name} [--help] [--ros-args ...]", ""]
    if doc:
        lines += [doc.strip().split("\n\n")[0], ""]
    lines += [
        "ROS arguments (rcl): --ros-args -p NAME:=VALUE, --params-file FILE, -r FROM:=TO,",
        f"  --log-level LEVEL (the suite's: config/advisory.yaml, section /**/{name})",
        "",
        "parameters:",
    ]
    for key, spec in specs.items():
        bounds = (
            f"range {spec.range[0]:g}..{spec.range[1]:g}"
            if spec.range is not None
            else (f"one of {', '.join(spec.choices)}" if spec.choices else "")
        )
        facts = ", ".join(x for x in (f"default {spec.default!r}", bounds) if x)
        ro = "; read-only" if spec.read_only else ""
        lines.append(f"  {key}: {spec.description} ({facts}{ro})")
    return "\n".join(lines) + "\n"
