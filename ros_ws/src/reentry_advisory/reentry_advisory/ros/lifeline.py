"""A node started by the suite's launch dies with it, even when the launch process is SIGKILLed.

The launch sets ``REENTRY_LAUNCHER_PID`` in each node's environment. The node then leaves the
terminal's process group for a session of its own (so a terminal Ctrl-C reaches the launch only,
which then stops the nodes in order: producers first, recorders drained) and asks the kernel for
SIGTERM when its parent dies (``prctl(PR_SET_PDEATHSIG)``, through ctypes); SIGTERM stops a node
like Ctrl-C does (recorders drain and finish their files).
If the launcher is already gone when this runs (it died while the node was importing), the node
stops at once. Without the variable (a node started by hand or by a test) nothing happens.
"""

from __future__ import annotations

import ctypes
import os
import signal

LIFELINE_ENV = "REENTRY_LAUNCHER_PID"
PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


def die_with_parent(sig: int = signal.SIGTERM) -> bool:
    """Arm PR_SET_PDEATHSIG if started by the launcher; True if armed."""
    pid = os.environ.pop(LIFELINE_ENV, "")  # not inherited by anything this node starts
    if not pid.isdigit():
        return False
    try:
        os.setsid()
    except OSError:  # already a group leader
        pass
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0) != 0:
            return False
    except (OSError, AttributeError):  # not Linux
        return False
    if os.getppid() != int(pid):  # the launcher died before the lifeline was armed
        os.kill(os.getpid(), sig)
    return True
