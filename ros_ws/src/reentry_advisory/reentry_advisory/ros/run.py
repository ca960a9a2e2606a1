"""Common main() for the suite's nodes: clean shutdown on SIGINT/SIGTERM, exit 2 on bad input."""

from __future__ import annotations

import os
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

import rclpy
import rclpy.logging
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from reentry_advisory.ros import parameters, standby
from reentry_advisory.ros.lifeline import die_with_parent
from reentry_gms.errors import InputError

RCLError = _rclpy.RCLError


class ParamsFileError(InputError):
    """A --params-file given to a node is missing or is not a ROS parameters YAML file."""


def params_files(argv: list[str]) -> list[str]:
    """The paths given with --params-file after --ros-args."""
    out, ros = [], False
    for i, a in enumerate(argv):
        if a == "--ros-args":
            ros = True
        elif a == "--" and ros:
            ros = False
        elif ros and a == "--params-file" and i + 1 < len(argv):
            out.append(argv[i + 1])
    return out


MAX_PARAMS_BYTES = 1 << 20  # a params file larger than 1 MiB is refused (ours is 3 KiB)
MAX_PARAMS_KEYS = 10_000  # parameters in one params file (200k delayed a start by minutes)


def _params_loader():
    """yaml.SafeLoader that also reads the !!python/tuple tag launch_ros writes for a list
    parameter in the params file it passes to a node (as a plain list; no code runs)."""
    import yaml

    class Loader(yaml.SafeLoader):
        pass

    Loader.add_constructor(
        "tag:yaml.org,2002:python/tuple", lambda loader, node: loader.construct_sequence(node)
    )
    return Loader


def check_params_file(path: str) -> dict:
    """The params file as a dict; ParamsFileError naming the file (and line) unless it is a YAML
    mapping of node names to {ros__parameters: {...}} within the size, key and nesting bounds
    (rcl's own parser only says "Couldn't parse params file")."""
    from reentry_gms.io.yaml_file import YamlFileError, read_yaml

    try:  # size, nesting, aliases and keys bounded before anything is built (yaml_file.py)
        doc = read_yaml(path, MAX_PARAMS_BYTES, _params_loader(), max_keys=MAX_PARAMS_KEYS)
    except YamlFileError as exc:
        where = f"{path}:{exc.line}" if exc.line is not None else path
        raise ParamsFileError(f"{where}: params file: {exc.problem}") from None
    if not isinstance(doc, dict) or not all(isinstance(v, dict) for v in doc.values()):
        raise ParamsFileError(
            f"{path}: params file must map node names to {{ros__parameters: ...}}"
        )
    for name, section in doc.items():
        if "ros__parameters" not in section or not isinstance(section["ros__parameters"], dict):
            raise ParamsFileError(f"{path}: section '{name}' has no 'ros__parameters' mapping")
    return doc


def check_unknown_parameters(node: Node, docs: dict[str, dict]) -> None:
    """Warn (one line per file, through the node's logger) about params-file keys the node does
    not declare; with the parameter ``strict_parameters: true`` they are an InputError (exit 2)."""
    from reentry_advisory.ros.parameters import unknown_keys

    strict = node.declare_parameter("strict_parameters", False).value is True
    for path, doc in docs.items():
        unknown = unknown_keys(doc, node)
        if not unknown:
            continue
        shown = ", ".join(unknown[:10]) + (
            f" and {len(unknown) - 10} more" if len(unknown) > 10 else ""
        )
        text = f"{path}: unknown parameter(s) for {node.get_name()}: {shown}"
        if strict:
            raise ParamsFileError(text)
        node.get_logger().warning(f"{text} (ignored; strict_parameters:=true makes this an error)")


def init_node_process(name: str, argv: list[str]) -> dict[str, dict] | None:
    """Check the params files given in ``argv`` and ``rclpy.init``; the files' contents by path,
    or None after one error line on stderr naming the file (the caller exits 2)."""
    try:
        docs = {path: check_params_file(path) for path in params_files(argv)}
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    # print, not the rclpy logger: before (or instead of) rclpy.init there is no context to log in
    except InputError as exc:
        print(f"[{name}] error: {exc}", file=sys.stderr, flush=True)
        return None
    except RCLError as exc:
        print(f"[{name}] error: {str(exc).splitlines()[0]}", file=sys.stderr, flush=True)
        return None
    return docs


# [s] at most this long, after a stop signal, for the reliable readers to acknowledge what this
# node published (a recorder that lags must still get the last messages: they die with the node).
FLUSH_TIMEOUT_S = 5.0


@dataclass(frozen=True)
class AckWait:
    """A publisher's wait for its reliable readers to acknowledge everything it published: what
    a reader has not acknowledged when the writer goes is lost (DDS cannot send it later)."""

    topic: str
    acked: bool  # every reader still matched at the end acknowledged everything
    seconds: float  # [s wall] the wait
    readers_before: int  # readers matched when the wait began
    readers_after: int  # ... and when it ended

    @property
    def readers_left(self) -> int:
        """Readers that left during the wait: the writer stopped waiting for them, so what they
        had not acknowledged by then (one dropped at the DDS lease) is lost to them."""
        return max(0, self.readers_before - self.readers_after)

    def describe(self) -> str:
        """One line: acknowledged or not, in how long, and the readers that left meanwhile."""
        what = (
            "acknowledged by every reader still matched"
            if self.acked
            else "NOT acknowledged by every reader"
        )
        readers = f"{self.readers_before} matched at the start"
        if self.readers_left:
            readers += f", {self.readers_left} left during the wait"
        return f"{self.topic}: {what} after {self.seconds:.2f} s ({readers})"


def wait_acked(pub, timeout_s: float) -> AckWait:
    """Wait up to ``timeout_s`` [s wall] until ``pub``'s reliable readers have acknowledged
    everything it published (``Publisher.wait_for_all_acked``)."""
    from rclpy.duration import Duration

    t0 = time.monotonic()
    before = pub.get_subscription_count()
    acked = bool(pub.wait_for_all_acked(Duration(nanoseconds=int(max(0.0, timeout_s) * 1e9))))
    return AckWait(
        pub.topic_name, acked, time.monotonic() - t0, before, pub.get_subscription_count()
    )


def flush_publishers(node: Node, timeout_s: float = FLUSH_TIMEOUT_S) -> bool:
    """Wait until every reliable reader has acknowledged every message of ``node``'s publishers
    (at most ``timeout_s`` in all); a publisher not acknowledged is logged (AckWait.describe).
    True if all were acknowledged."""
    deadline = time.monotonic() + timeout_s
    ok = True
    for pub in list(node.publishers):
        try:
            result = wait_acked(pub, deadline - time.monotonic())
        except Exception:  # noqa: BLE001 (a publisher already destroyed, a context gone)
            ok = False
            continue
        if not result.acked:  # (readers leaving meanwhile is the normal stop of a suite)
            ok = False
            node.get_logger().warning(f"at exit: {result.describe()}")
    return ok


def print_help(name: str, factory, argv: list[str]) -> bool:
    """``--help`` (or ``-h``, also after ``--ros-args``): print the node's parameters from its
    module's PARAMETERS spec and return True (the caller exits 0 without starting ROS)."""
    if not parameters.help_requested(argv):
        return False
    module = sys.modules.get(getattr(factory, "__module__", ""))
    specs = getattr(module, "PARAMETERS", {})
    sys.stdout.write(parameters.help_text(name, specs, getattr(module, "__doc__", None)))
    return True


def run_node(factory: Callable[[], Node], args: list[str] | None = None) -> int:
    """Create the node, spin it until a stop signal, flush, destroy it. Returns the exit code.

    SIGINT/SIGTERM end the spinning; the node's publishers then get up to FLUSH_TIMEOUT_S for
    their readers to acknowledge what is still in flight, then ``node.close()`` runs (summary,
    files). Bad input (a trajectory or params file that does not load, a parameter of the wrong
    type) is logged as one line naming the file or parameter and gives exit code 2. A node may
    raise SystemExit(code) from a callback to finish."""
    argv = sys.argv if args is None else args
    name = os.path.basename(argv[0]) if argv else getattr(factory, "__name__", "node")
    if print_help(name, factory, argv):
        return 0
    die_with_parent()
    as_standby = standby.requested()
    docs = init_node_process(name, argv)
    if docs is None:
        return 2
    spare = None
    if as_standby:  # a warm spare of the launcher (standby.py): prepared, then waits for "go"
        spare = standby.hold(name, getattr(factory, "prepare", None))
        if spare is None:  # retired
            rclpy.try_shutdown()  # (restores the handlers rclpy found at its init)
            # the stop may signal it again while the interpreter winds down: that is no error
            for sig in (signal.SIGINT, signal.SIGTERM):
                signal.signal(sig, signal.SIG_IGN)
            return 0
    stop: list[int] = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda num, _frame: stop.append(num))
    node = None
    code = 0
    # After init, a fatal error goes through the rclpy logger (console; the node, whose
    # constructor failed, has no /rosout publisher): one line "[ERROR] [time] [name]: ...".
    log = rclpy.logging.get_logger(name)
    try:
        node = factory()
        if spare is not None:  # the node of the real name now holds the participant
            spare.destroy_node()
        check_unknown_parameters(node, docs)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while not stop:
            executor.spin_once(timeout_sec=0.1)
    except InputError as exc:
        (node.get_logger() if node is not None else log).error(str(exc))
        code = exc.exit_code
    except ParameterException as exc:
        log.error(f"parameter: {exc}")
        code = 2
    except SystemExit as exc:
        code = int(exc.code or 0)
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 0
    finally:
        # Cleanup (closing files, writing the summary) must not be cut short by the stop signal a
        # supervisor repeats after a few seconds; a hung cleanup still ends with its SIGKILL.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        if node is not None:
            if rclpy.ok():
                flush_publishers(node)
            close = getattr(node, "close", None)
            if close is not None:
                close()
            node.destroy_node()
        if rclpy.ok():
            rclpy.try_shutdown()
    return code
