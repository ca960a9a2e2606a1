"""Liveness of the live advisory's nodes: when a node that should answer has stopped.

One rule, used by the suite's supervisor (which replaces a stalled node and reports the stall)
and by the cockpit (which marks an advisory stale, and an answer that arrives after a stall
late):

- A watched node is **stalled** when, for ``stall_s`` seconds of wall time, it has sent no
  status at all, or its statuses say it has received input it has not answered and it has
  answered nothing more (both counts its own: what was lost upstream or before a restart is not
  owed). A node is watched from its first status on (start-up and plan analysis are not stalls: the
  supervisor's readiness wait covers them).
- An answer is **overdue** when more than ``stall_s`` of wall time has passed since its input
  arrived (``overdue``): the advisory on display is **stale** when the oldest input still
  unanswered is overdue, and an answer that arrives overdue is **late** (shown as such, never
  as current). Wall time, not mission time, so the rule holds at any real-time factor.

``STALL_S`` is the default; the launch's ``stall_timeout`` argument sets it for a run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

STALL_S = 2.0  # [s wall] no answer (with input pending) or no status for this long: stalled
STALL_RANGE_S = (0.5, 600.0)  # [s wall] what a run may set (below 0.5: a status period or two)


@dataclass(frozen=True)
class Stall:
    """One stall of one node: ``start_s`` is when it was last heard from (or last answered with
    input pending) [s, the watch's clock], ``duration_s`` until it answered again, was replaced,
    or the run ended [s]."""

    node: str
    start_s: float
    duration_s: float
    detected_s: float  # when the rule fired [s, the watch's clock]
    ended: str  # "answered", "replaced" or "run ended"


@dataclass
class _Watched:
    status_at: float
    answered: int
    owed: bool  # it had received input it had not answered (its last status)
    progress_at: float
    stalled_since: float | None = None
    detected_at: float | None = None


@dataclass
class LivenessWatch:
    """The rule above over a set of nodes, fed with each status that arrives (``heard``) and
    asked at any time (``update``). Times in seconds of one monotonic clock (wall time)."""

    stall_s: float = STALL_S
    stalls: list[Stall] = field(default_factory=list)
    _nodes: dict[str, _Watched] = field(default_factory=dict)

    def __post_init__(self) -> None:
        lo, hi = STALL_RANGE_S
        if not (math.isfinite(self.stall_s) and lo <= self.stall_s <= hi):
            raise ValueError(f"stall timeout {self.stall_s} s: must be in [{lo:g}, {hi:g}] s")

    def heard(self, node: str, now: float, answered: int, received: int) -> None:
        """A status of ``node`` arrived at ``now``: its process has ``answered`` inputs and
        ``received`` inputs that call for an answer (both its own counts, so they agree whatever
        was lost upstream or before a restart)."""
        owed = received > answered
        w = self._nodes.get(node)
        if w is None:
            self._nodes[node] = _Watched(now, answered, owed, now)
            return
        w.status_at = now
        if answered != w.answered or not owed:
            w.progress_at = now
        w.answered, w.owed = answered, owed
        if w.stalled_since is not None and w.progress_at == now:
            self._close(node, w, now, "answered")

    def forget(self, node: str, now: float, why: str = "replaced") -> None:
        """``node``'s process is gone (replaced, stopped): its open stall ends now; a successor
        is watched from its own first status on."""
        w = self._nodes.pop(node, None)
        if w is not None and w.stalled_since is not None:
            self._close(node, w, now, why)

    def update(self, now: float) -> list[str]:
        """The nodes that became stalled since the last call (each reported once per stall)."""
        new = []
        for node, w in self._nodes.items():
            if w.stalled_since is not None:
                continue
            silent = now - w.status_at > self.stall_s
            unanswered = w.owed and now - w.progress_at > self.stall_s
            if silent or unanswered:
                w.stalled_since = w.status_at if silent else w.progress_at
                w.detected_at = now
                new.append(node)
        return new

    def stalled(self) -> list[str]:
        return [n for n, w in self._nodes.items() if w.stalled_since is not None]

    def stalled_since(self, node: str) -> float | None:
        """When ``node``'s open stall began (None: not stalled)."""
        w = self._nodes.get(node)
        return None if w is None else w.stalled_since

    def finish(self, now: float) -> list[Stall]:
        """End the watch: stalls still open end now ("run ended"). Returns every stall."""
        for node in list(self._nodes):
            self.forget(node, now, "run ended")
        return self.stalls

    def _close(self, node: str, w: _Watched, now: float, why: str) -> None:
        assert w.stalled_since is not None and w.detected_at is not None
        self.stalls.append(Stall(node, w.stalled_since, now - w.stalled_since, w.detected_at, why))
        w.stalled_since = w.detected_at = None


def overdue(since_s: float, now_s: float, stall_s: float = STALL_S) -> bool:
    """An answer owed since ``since_s`` (its input's reception) is overdue at ``now_s``: more
    than ``stall_s`` later [s wall]. Applied to the oldest unanswered input, "overdue" means the
    advisory on display is stale; applied to an answer on its arrival, that it is late."""
    return now_s - since_s > stall_s
