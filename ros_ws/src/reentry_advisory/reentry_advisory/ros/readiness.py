"""The suite's two waiting rules, written once: "subscribed" (a node is in the graph with the
subscriptions it is there for, a publisher has matched every reader the graph shows) and
"drained" (counts catching up with what they must reach, or stalled).

Used by the player (wait_for_subscribed, its flight-state readers, its exit when drained),
gms_analyzer and hq_monitor (``ready`` only once their writers reach the recorders), the
bag replay (its /clock readers), the launch's supervisor (readiness before play, the drain of
analyzer and monitor, the recorders catching up)."""

from __future__ import annotations

import time
from collections.abc import Hashable, Mapping

# What "subscribed" means for each node of the suite: the graph shows it with a subscription to
# every one of these topics (relative to the suite's namespace). Not just "any subscription": a
# node started with use_sim_time is in the graph with its /clock subscription from its first
# moment, before its constructor has made the ones that matter (a recorder opens its file first).
SUBSCRIBED_TO: dict[str, tuple[str, ...]] = {
    "gms_analyzer": ("/reentry/flight_state",),
    "hq_monitor": ("/reentry/modes",),
    "rerun_recorder": (  # a state before its answers: the order the recorder takes them in
        "/reentry/flight_state",
        "/reentry/stability",
        "/reentry/modes",
        "/reentry/handling_qualities",
    ),
    "mcap_recorder": (
        "/reentry/flight_state",
        "/reentry/fix",
        "/reentry/stability",
        "/reentry/modes",
        "/reentry/handling_qualities",
    ),
}


def node_subscribed(node, name: str, namespace: str, topic: str | None = None) -> bool:
    """Node ``name`` in ``namespace`` is in ``node``'s graph with a subscription to ``topic`` (a
    fully qualified name) if given, else to each of its SUBSCRIBED_TO topics (any subscription
    for a node not listed there)."""
    try:
        subs = node.get_subscriber_names_and_types_by_node(name, namespace or "/")
    except Exception:  # noqa: BLE001 (rclpy raises when the node is not in the graph yet)
        return False
    have = {t for t, _ in subs}
    if topic is not None:
        return topic in have
    prefix = "" if namespace in ("", "/") else namespace.rstrip("/")
    need = SUBSCRIBED_TO.get(name)
    return bool(have) if need is None else all(prefix + t in have for t in need)


def readers_matched(node, pub, at_least: int = 0) -> bool:
    """``pub`` has matched at least ``at_least`` readers and every reader of its topic that the
    graph shows (a reader the graph knows but DDS has not matched yet would miss messages)."""
    matched = pub.get_subscription_count()
    return matched >= at_least and matched >= node.count_subscribers(pub.topic_name)


# Graph entries can outlive a killed subscriber for a few seconds: a reader the graph shows but
# DDS never matches stops holding a writer after this long.
GRAPH_MATCH_GRACE_S = 3.0


class WritersMatched:
    """A message a node publishes now reaches every reader: ``names`` (nodes of its namespace)
    are in the node's own graph subscribed (node_subscribed), and each writer of ``pubs`` has
    matched every reader of its topic that graph shows. The node's own graph, because discovery
    reaches each participant in its own time (a player started while the launch's graph, not its
    own, showed a recorder: 7 states short). A reader shown but never matched stops holding
    after ``grace_s``."""

    def __init__(self, node, pubs, names=(), grace_s=GRAPH_MATCH_GRACE_S, clock=time.monotonic):
        self.node, self.pubs, self.names = node, list(pubs), sorted(n for n in names if n)
        self.grace_s = float(grace_s)
        self._clock = clock
        self._holding_since: float | None = None

    def pending(self) -> list[str]:
        """The nodes of ``names`` not yet in the graph subscribed (while any is, the grace of
        ``matched`` does not run: it starts once they all are)."""
        ns = self.node.get_namespace()
        out = [n for n in self.names if not node_subscribed(self.node, n, ns)]
        if out:
            self._holding_since = None
        return out

    def matched(self) -> bool:
        """Every reader the graph shows is matched (or has been unmatched for ``grace_s``); the
        caller has found nothing pending."""
        if all(readers_matched(self.node, p) for p in self.pubs):
            return True
        now = self._clock()
        if self._holding_since is None:
            self._holding_since = now
        return now - self._holding_since > self.grace_s

    def __call__(self) -> bool:
        return not self.pending() and self.matched()


class Drain:
    """What is still short of its target (``behind``: key -> count), watched over time:
    ``update`` says "done" when nothing is behind, "stalled" when what is behind has not changed
    for ``stall_s`` seconds, else "waiting"."""

    def __init__(self, stall_s: float, clock=time.monotonic) -> None:
        self.stall_s = float(stall_s)
        self._clock = clock
        self._last: Mapping[Hashable, int] | None = None
        self._since = clock()

    def update(self, behind: Mapping[Hashable, int]) -> str:
        if not behind:
            return "done"
        now = self._clock()
        if dict(behind) != self._last:
            self._last, self._since = dict(behind), now
            return "waiting"
        return "stalled" if now - self._since > self.stall_s else "waiting"
