"""Common main() for the suite's nodes: clean shutdown on SIGINT/SIGTERM, exit 2 on bad input."""

from __future__ import annotations

import sys
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from reentry_gms.errors import InputError


def run_node(factory: Callable[[], Node], args: list[str] | None = None) -> int:
    """Create the node, spin it until shutdown, destroy it. Returns the process exit code.

    Bad input (a trajectory or params file that does not load) is logged as one line naming the
    file and gives exit code 2. A node may raise SystemExit(code) from a callback to finish."""
    rclpy.init(args=sys.argv if args is None else args)
    node = None
    code = 0
    try:
        node = factory()
        rclpy.spin(node)
    except InputError as exc:
        name = getattr(factory, "__name__", "node")
        print(f"[{name}] error: {exc}", file=sys.stderr, flush=True)
        code = exc.exit_code
    except SystemExit as exc:
        code = int(exc.code or 0)
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 0
    finally:
        if node is not None:
            close = getattr(node, "close", None)
            if close is not None:
                close()
            node.destroy_node()
        if rclpy.ok():
            rclpy.try_shutdown()
    return code
