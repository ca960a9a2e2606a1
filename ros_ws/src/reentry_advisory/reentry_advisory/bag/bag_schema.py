"""What a rosbag2 MCAP bag says about its message types, without ROS: the full concatenated
message definition (as rosbag2's LocalMessageDefinitionSource builds it), the RIHS01 type hash
from the installed type description, and the offered QoS profiles (rosbag2's YAML v9)."""

from __future__ import annotations

import json
import os
import re
from collections.abc import Sequence
from pathlib import Path

import yaml
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2.metadata import dump_qos_v9

# rosbag2's regex for field types in .msg text ("foo_msgs/Bar" in "foo_msgs/Bar[] bar").
SEPARATOR = "=" * 80  # between the definitions concatenated (rosbag2)
_MSG_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")


_PRIMITIVES = frozenset(
    "bool byte char float32 float64 int8 uint8 int16 uint16 int32 uint32 int64 uint64 "
    "string".split()
)


# "Infinite" QoS durations as rmw reports them and rosbag2 v9 writes them.
INFINITE = QosTime(9223372036, 854775807)


class DefinitionNotFoundError(LookupError):
    """No installed .msg for a type under any AMENT_PREFIX_PATH prefix."""


def _prefixes(prefixes: Sequence[str | Path] | None) -> list[Path]:
    if prefixes is None:
        prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return [Path(p) for p in prefixes]


def _split_type(type_name: str) -> tuple[str, str, str]:
    """("pkg", "msg", "Type") from "pkg/msg/Type" or "pkg/Type"."""
    parts = type_name.split("/")
    if len(parts) == 2:
        return parts[0], "msg", parts[1]
    if len(parts) == 3:
        return parts[0], parts[1], parts[2]
    raise ValueError(f"not a ROS interface type name: {type_name!r}")


def interface_file(
    type_name: str, suffix: str, prefixes: Sequence[str | Path] | None = None
) -> Path:
    """The installed ``share/<pkg>/<ns>/<Type><suffix>`` of the first prefix that has it."""
    pkg, ns, name = _split_type(type_name)
    for prefix in _prefixes(prefixes):
        path = prefix / "share" / pkg / ns / f"{name}{suffix}"
        if path.is_file():
            return path
    raise DefinitionNotFoundError(
        f"{pkg}/{ns}/{name}{suffix} not found under AMENT_PREFIX_PATH (is the workspace sourced?)"
    )


def msg_dependencies(text: str, package: str) -> set[str]:
    """Non-primitive field types of a .msg text as "pkg/Type" (rosbag2 parse_msg_dependencies)."""
    deps = set()
    for m in _MSG_FIELD_TYPE.finditer(text):
        t = m.group(1)
        if t in _PRIMITIVES:
            continue
        deps.add(t if "/" in t else f"{package}/{t}")
    return deps


def message_definition(type_name: str, prefixes: Sequence[str | Path] | None = None) -> str:
    """The ``ros2msg`` full text of a type, byte for byte as rosbag2 writes it into a schema."""
    seen: set[str] = set()

    def append(name: str, depth: int) -> str:
        if depth <= 0:
            raise RecursionError(f"message definition of {type_name} nests too deeply")
        text = interface_file(name, ".msg", prefixes).read_text(encoding="utf-8")
        out = text
        for dep in sorted(msg_dependencies(text, _split_type(name)[0])):
            if dep not in seen:
                seen.add(dep)
                out += f"\n{SEPARATOR}\nMSG: {dep}\n" + append(dep, depth - 1)
        return out

    return append(type_name, 50)


def type_hash(type_name: str, prefixes: Sequence[str | Path] | None = None) -> str:
    """RIHS01 hash of a type from its installed type description (rosidl, Jazzy)."""
    doc = json.loads(interface_file(type_name, ".json", prefixes).read_text(encoding="utf-8"))
    pkg, ns, name = _split_type(type_name)
    full = f"{pkg}/{ns}/{name}"
    for entry in doc.get("type_hashes", []):
        if entry.get("type_name") == full:
            return str(entry["hash_string"])
    raise DefinitionNotFoundError(f"no type hash for {full} in its type description")


def qos(
    *,
    depth: int,
    reliable: bool = True,
    transient_local: bool = False,
    keep_all: bool = False,
) -> Qos:
    """An offered QoS profile (rosbags form), durations infinite as rmw reports them."""
    return Qos(
        QosHistory.KEEP_ALL if keep_all else QosHistory.KEEP_LAST,
        depth,
        QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
        QosDurability.TRANSIENT_LOCAL if transient_local else QosDurability.VOLATILE,
        INFINITE,
        INFINITE,
        QosLiveliness.AUTOMATIC,
        INFINITE,
        False,
    )


def qos_yaml(profiles: Sequence[Qos]) -> str:
    """``offered_qos_profiles`` channel metadata: YAML list, v9 string enums, as rosbag2 writes."""
    if not profiles:
        return ""
    return yaml.safe_dump(
        dump_qos_v9(list(profiles)), default_flow_style=False, sort_keys=False
    ).strip()
