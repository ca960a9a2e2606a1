"""Helpers for ROS integration tests: real node executables as separate OS processes over DDS.

Each test gets its own ROS_DOMAIN_ID (so parallel or leftover runs never cross-talk) and DDS
discovery stays on localhost. Processes are started exactly as `ros2 run` would exec them:
install/reentry_advisory/lib/reentry_advisory/<exe> --ros-args ...
"""

from __future__ import annotations

import itertools
import os
import signal
import subprocess
import threading
import time
from collections.abc import Callable
from pathlib import Path

from reentry_advisory.ros.processes import stop_process_group
from reentry_advisory.supervisor.dds import apply_env, dds_env

ROOT = Path(__file__).resolve().parents[2]
INSTALL = ROOT / "ros_ws" / "install"
EXE_DIR = INSTALL / "reentry_advisory" / "lib" / "reentry_advisory"

# REENTRY_TEST_DOMAINS=FIRST:COUNT confines a test run to domains FIRST..FIRST+COUNT-1, so that
# several checkouts testing on one machine at once never share a domain. Under pytest-xdist
# (make test: two workers) each worker takes its own slice of that window.
_first, _, _count = os.environ.get("REENTRY_TEST_DOMAINS", "").partition(":")
_window = (int(_first), int(_count)) if _first and _count else (1, 231)
_worker = os.environ.get("PYTEST_XDIST_WORKER", "")
if _worker.startswith("gw"):
    _n = max(1, int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")))
    _slice = _window[1] // _n
    _window = (_window[0] + int(_worker[2:]) % _n * _slice, _slice)
_domains = itertools.count(0 if _first or _worker else 100 + (os.getpid() % 50) * 2)


def new_domain_id() -> int:
    """A ROS domain for one test: distinct per test and per pytest process (0..232 are valid)."""
    first, count = _window
    return first + (next(_domains) % count)


def ros_env(domain_id: int, **extra: str) -> dict[str, str]:
    """A node process' environment: this process' (scripts/env.sh sourced) plus isolation."""
    env = dict(os.environ)
    env.update(
        ROS_DOMAIN_ID=str(domain_id),
        PYTHONUNBUFFERED="1",
        RCUTILS_LOGGING_BUFFERED_STREAM="0",
    )
    apply_env(env, dds_env())  # the launcher's localhost-only DDS set-up
    env.update(extra)
    return env


def piped(argv: list[str], env: dict[str, str]) -> subprocess.Popen:
    """``argv`` started in the repository root with its output piped (text), for ``finished``."""
    return subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=ROOT)  # fmt: skip


def finished(p: subprocess.Popen, timeout: float = 600.0) -> subprocess.CompletedProcess:
    """What ``subprocess.run`` returns, for a process started with its output piped."""
    out, err = p.communicate(timeout=timeout)
    return subprocess.CompletedProcess(p.args, p.returncode, out, err)


def wait_for_text(log: Path, needle: str, timeout: float = 180.0, poll: float = 0.2) -> None:
    """Until ``needle`` appears in the file ``log`` (which may not exist yet), at most ``timeout``
    s, looking every ``poll`` s; AssertionError with the file's last lines otherwise."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if log.exists() and needle in log.read_text(errors="replace"):
            return
        time.sleep(poll)
    tail = log.read_text(errors="replace").splitlines()[-40:] if log.exists() else ["(no file)"]
    raise AssertionError(f"{needle!r} not in {log.name} within {timeout:g} s:\n" + "\n".join(tail))


class NodeProcess:
    """One node executable as a child process, with its output captured line by line."""

    def __init__(self, exe: str, *ros_args: str, domain_id: int, env: dict[str, str] | None = None):
        self.exe = exe
        self.cmd = [str(EXE_DIR / exe), "--ros-args", *ros_args]
        self.lines: list[str] = []
        self.proc = subprocess.Popen(
            self.cmd,
            env=env or ros_env(domain_id),
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,
        )
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.append(line.rstrip("\n"))

    @property
    def output(self) -> str:
        return "\n".join(self.lines)

    def wait_for_line(self, predicate: Callable[[str], bool], timeout: float = 20.0) -> str:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for line in list(self.lines):
                if predicate(line):
                    return line
            if self.proc.poll() is not None and not self._reader.is_alive():
                break
            time.sleep(0.05)
        raise TimeoutError(
            f"{self.exe}: no matching line within {timeout} s; output:\n{self.output}"
        )

    def wait(self, timeout: float = 30.0) -> int:
        rc = self.proc.wait(timeout=timeout)
        self._reader.join(timeout=5)
        return rc

    def stop(self, timeout: float = 3.0) -> int | None:
        """SIGINT, again after `timeout` (Jazzy sometimes ignores the first), then SIGKILL."""
        stop_process_group(self.proc, timeout)
        self._reader.join(timeout=5)
        return self.proc.returncode

    def kill(self) -> None:
        """SIGKILL (fault tests)."""
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait(timeout=10)


class RosTestContext:
    """An rclpy context and node inside the test process, on the test's domain."""

    def __init__(self, domain_id: int, name: str = "test_probe"):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_until(self, predicate: Callable[[], bool], timeout: float = 20.0) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.05)
        return predicate()

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.shutdown(context=self.context)
