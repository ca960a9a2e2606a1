"""One node process of the suite as launch runs it, seen from the supervisor's thread.

launch (``launch_ros.actions.Node``, i.e. ExecuteProcess) starts the process, carries its output
as ProcessIO events and stops it on ``ShutdownProcess`` (SIGINT, SIGTERM after
``sigterm_timeout``, SIGKILL after ``sigkill_timeout``). ``LaunchedNode`` registers the event
handlers that keep what the supervisor needs (pid, exit code, the last output lines, the node's
own log file) and sends it launch's events from another thread (``launch_soon``).
"""

from __future__ import annotations

import collections
import os
import signal
import threading
from pathlib import Path

from reentry_gms.io import safe_paths

TAIL_LINES = 400


class LaunchError(Exception):
    """A node failed; str() names it and shows its last log lines."""

    def __init__(self, message: str, exit_code: int = 1):
        super().__init__(message)
        self.exit_code = exit_code


class LaunchedNode:
    """A node action and what its events told: pid, exit code, output lines."""

    def __init__(
        self,
        name: str,
        action,
        log_path: Path,
        echo: bool = False,
        launch_soon=None,
        launch_is_shutting_down=lambda: False,
    ):
        from launch.actions import RegisterEventHandler
        from launch.event_handlers import OnProcessExit, OnProcessIO, OnProcessStart

        self.name = name
        self.action = action
        self.log_path = log_path
        self.echo = echo
        self.pid: int | None = None
        self._rc: int | None = None
        self.exited = threading.Event()
        self.tail: collections.deque[str] = collections.deque(maxlen=TAIL_LINES)
        self.log_error = ""
        self._partial = {"stdout": "", "stderr": ""}
        self._log = None
        self._launch_soon = launch_soon
        self._shutting_down = launch_is_shutting_down
        self.handlers = [
            RegisterEventHandler(OnProcessStart(target_action=action, on_start=self._on_start)),
            RegisterEventHandler(
                OnProcessIO(
                    target_action=action,
                    on_stdout=lambda ev: self._on_output(ev, "stdout"),
                    on_stderr=lambda ev: self._on_output(ev, "stderr"),
                )
            ),
            RegisterEventHandler(OnProcessExit(target_action=action, on_exit=self._on_exit)),
        ]

    @property
    def entities(self) -> list:
        """The handlers first: they must be registered when the process' first event comes."""
        return [*self.handlers, self.action]

    # ---- launch's events (in launch's loop) ---------------------------------------------------
    def _on_start(self, event, _context) -> None:
        self.pid = event.pid
        try:
            self.log_path.parent.mkdir(parents=True, exist_ok=True)
            self._log = safe_paths.open_output(self.log_path, "w")
        except OSError as exc:
            self.log_error = f"{self.log_path}: {exc.strerror or exc}"

    def _on_output(self, event, stream: str) -> None:
        text = self._partial[stream] + event.text.decode(errors="replace")
        *lines, self._partial[stream] = text.split("\n")
        for line in lines:
            self._line(line)

    def _line(self, line: str) -> None:
        self.tail.append(line)
        if self._log is not None:
            try:
                self._log.write(line + "\n")
                self._log.flush()
            except OSError as exc:  # a full disk must not stop the run
                self.log_error = f"{self.log_path}: {exc.strerror or exc}"
                self._log = None
        if self.echo:
            print(f"[{self.name}] {line}", flush=True)

    def _on_exit(self, event, _context) -> None:
        for stream, rest in self._partial.items():
            if rest:
                self._line(rest)
            self._partial[stream] = ""
        if self._log is not None:
            try:
                self._log.close()
            except OSError:
                pass
            self._log = None
        self._rc = event.returncode
        self.exited.set()

    # ---- the supervisor's side ----------------------------------------------------------------
    @property
    def returncode(self) -> int | None:
        return self._rc

    @property
    def running(self) -> bool:
        return self.pid is not None and self._rc is None

    def lines(self) -> list[str]:
        return list(self.tail)

    def find(self, pattern) -> object | None:
        import re

        rx = re.compile(pattern) if isinstance(pattern, str) else pattern
        for line in self.lines():
            m = rx.search(line)
            if m:
                return m
        return None

    def last_lines(self, n: int = 15) -> str:
        """Its last ``n`` log lines, indented; a process that logged nothing says so."""
        lines = self.lines()[-n:]
        if not lines:
            return f"    (none: it logged nothing; its log file: {self.log_path})"
        return "\n".join(f"    {line}" for line in lines)

    def cpu_s(self) -> float | None:
        """The running process' CPU time so far (user + system) [s], from /proc; None if gone."""
        if not self.running:
            return None
        try:
            fields = Path(f"/proc/{self.pid}/stat").read_text().rpartition(")")[2].split()
        except OSError:
            return None
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")

    def signal(self, sig: int) -> None:
        """``sig`` to the process through launch (SignalProcess), if it runs."""
        from launch.events.matchers import matches_action
        from launch.events.process import SignalProcess

        if self.running:
            self._launch_soon(
                SignalProcess(signal_number=sig, process_matcher=matches_action(self.action))
            )

    def shutdown(self) -> None:
        """launch's escalating stop (ShutdownProcess); returns at once. Once launch itself is
        shutting down (a Ctrl-C) it has armed every process' SIGTERM and SIGKILL timers already
        and ignores ShutdownProcess: the SIGINT is then sent here."""
        from launch.events.matchers import matches_action
        from launch.events.process import ShutdownProcess

        if self._rc is not None:
            return
        if self._shutting_down():
            self.signal(signal.SIGINT)
        else:
            self._launch_soon(ShutdownProcess(process_matcher=matches_action(self.action)))

    def stop(self, timeout_s: float) -> int | None:
        """Shut it down and wait at most ``timeout_s`` for its exit; its exit code (None if it
        never started or has not exited)."""
        if self.pid is None:
            return self._rc
        self.shutdown()
        self.exited.wait(timeout_s)
        return self._rc
