"""The escalating stop of a process group that launch did not start (the Rerun web viewer,
test harness processes, benchmark peers). The suite's nodes are stopped by launch itself
(``ShutdownProcess``: SIGINT, then SIGTERM after ``sigterm_timeout``, SIGKILL after
``sigkill_timeout``)."""

from __future__ import annotations

import os
import signal
import subprocess

STOP_SIGNAL_WAIT_S = 3.0


def stop_process_group(
    proc: subprocess.Popen,
    wait_s: float = STOP_SIGNAL_WAIT_S,
    signals: tuple[int, ...] = (signal.SIGINT, signal.SIGINT, signal.SIGKILL),
) -> int | None:
    """Stop a process started with ``start_new_session``: each of ``signals`` to its group in
    turn, ``wait_s`` apart, until it has exited (by default SIGINT, again: Jazzy sometimes
    ignores the first, then SIGKILL). Returns its exit code."""
    for sig in signals:
        if proc.poll() is not None:
            break
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            break
        try:
            proc.wait(timeout=wait_s)
        except subprocess.TimeoutExpired:
            continue
    return proc.returncode
