"""The Python class of a message type a recording names, without importing what it says.

A bag's schema name is input from outside: ``this/msg/X`` must not import ``this``, and
``somepkg/msg/X`` must not run a ``./somepkg/__init__.py`` found on the Python path. A type is
resolved only when

1. its name is a ROS message type name ``pkg/msg/Type`` (mcap_bag.TYPE_NAME);
2. the ament index (resource ``rosidl_interfaces``, what every interface package registers when
   it is installed) lists ``msg/Type`` for ``pkg``;
3. the module Python would import as ``pkg`` lies inside that package's install prefix (a module
   of the same name in the current folder or elsewhere on ``sys.path`` is refused, never run).

Only then is ``pkg.msg`` imported. The suite's own interfaces (reentry_msgs) and the ROS ones it
records (rosgraph_msgs, diagnostic_msgs, std_msgs, builtin_interfaces, ...) all pass this way.
"""

from __future__ import annotations

import importlib
import importlib.util
from pathlib import Path

from ament_index_python.resources import get_resource

from reentry_advisory.bag.mcap_bag import BagError, check_type_name


class UnknownTypeError(BagError):
    """A type a recording names that is not an installed ROS interface."""


def interface_package(type_name: str) -> tuple[str, str, Path]:
    """(package, type, install prefix) of an installed message type; UnknownTypeError if the
    ament index does not list it (nothing is imported)."""
    check_type_name(type_name, "recording")
    pkg, _, name = type_name.split("/")
    try:
        content, prefix = get_resource("rosidl_interfaces", pkg)
    except LookupError:
        raise UnknownTypeError(
            f"message type {type_name}: {pkg} is not an installed interface package (not in the "
            "ament index; source its workspace)"
        ) from None
    listed = {line.strip() for line in content.splitlines()}
    if f"msg/{name}.msg" not in listed and f"msg/{name}.idl" not in listed:
        raise UnknownTypeError(f"message type {type_name}: {pkg} has no message {name}")
    return pkg, name, Path(prefix)


def message_class(type_name: str) -> type:
    """The rosidl Python class of ``type_name`` (see the module docstring for the checks)."""
    pkg, name, prefix = interface_package(type_name)
    spec = importlib.util.find_spec(pkg)  # a top-level name: found, not executed
    # The package's folder (a symlink install links its files, not the folder, into the prefix).
    origin = Path(spec.origin).parent.resolve() if spec is not None and spec.origin else None
    if origin is None or not origin.is_relative_to(prefix.resolve()):
        raise UnknownTypeError(
            f"message type {type_name}: the Python module {pkg} on the path ({origin}) is not the "
            f"installed package under {prefix}; refusing to import it"
        )
    try:
        cls = getattr(importlib.import_module(f"{pkg}.msg"), name)
    except (ImportError, AttributeError):
        raise UnknownTypeError(
            f"message type {type_name}: no Python class in the installed {pkg}"
        ) from None
    if not isinstance(cls, type):
        raise UnknownTypeError(f"message type {type_name}: {pkg}.msg.{name} is not a class")
    return cls
