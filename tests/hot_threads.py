"""Threads of this process that keep a core busy when nothing should run (a leaked spinner)."""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path

TASKS = Path("/proc/self/task")
TICKS = os.sysconf("SC_CLK_TCK")


def _cpu_s() -> dict[int, tuple[str, float]]:
    """CPU seconds (user + system) of each thread of this process, by thread id, with its name
    (a Python thread's own, else the kernel's: native threads such as Rerun's name theirs)."""
    python_names = {t.native_id: t.name for t in threading.enumerate()}
    out = {}
    for task in TASKS.iterdir():
        try:
            stat = (task / "stat").read_text()
        except OSError:  # the thread ended meanwhile
            continue
        name = stat[stat.index("(") + 1 : stat.rindex(")")]
        fields = stat[stat.rindex(")") + 2 :].split()
        tid = int(task.name)
        out[tid] = (python_names.get(tid, name), (int(fields[11]) + int(fields[12])) / TICKS)
    return out


def hot_threads(window_s: float = 0.3, share: float = 0.5) -> list[str]:
    """Threads that used more than ``share`` of a core over ``window_s`` s of this thread sleeping:
    '<name> (tid N): 97 % of a core' each."""
    before = _cpu_s()
    t0 = time.monotonic()
    time.sleep(window_s)
    after = _cpu_s()
    dt = time.monotonic() - t0
    hot = []
    for tid, (name, cpu) in after.items():
        used = (cpu - before.get(tid, (name, cpu))[1]) / dt
        if used > share:
            hot.append(f"{name} (tid {tid}): {100 * used:.0f} % of a core")
    return hot
