"""Sequence numbers of the suite's streams (uint32, wrapping): one rule for what counts as
messages missing, used by the analyzer's gate on flight states (input_checks.StampGate) and by
the recorders' audit of what they took (SequenceAudit).

- Sequence 0 starts a new epoch (the player's start, a seek or a loop): nothing is missing.
- A forward step d (mod 2^32) of 2..MAX_COUNTED_GAP + 1 means d - 1 messages missing.
- A longer jump or a step back is a jump: none counted missing, the stream goes on from it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

MAX_COUNTED_GAP = 1_000_000  # a sequence jump beyond this is a reset, not messages missing
SEQUENCE_MOD = 2**32  # sequence is a uint32: it wraps


class SequenceTracker:
    """The latest sequence number of one stream and what a next one says about the gap."""

    def __init__(self) -> None:
        self.last: int | None = None

    def forward(self, sequence: int) -> int | None:
        """Steps forward from the latest (mod 2^32); None if unknown or not forward within
        MAX_COUNTED_GAP + 1."""
        if self.last is None:
            return None
        d = (sequence - self.last) % SEQUENCE_MOD
        return d if 0 < d <= MAX_COUNTED_GAP + 1 else None

    def gap(self, sequence: int) -> tuple[int, str]:
        """(messages missing before ``sequence``, what the gap is: "" when it follows the latest
        or starts an epoch); the latest stays as it was."""
        prev = self.last
        if prev is None or sequence == 0:
            return 0, ""
        d = self.forward(sequence)
        if d == 1:
            return 0, ""
        if d is None:
            return 0, f"after {prev}: sequence jump (not counted as missing)"
        return d - 1, f"after {prev}: {d - 1} missing"


@dataclass
class StreamCount:
    """What one stream's sequence numbers said: messages taken, missing between them (forward
    gaps), jumps (back or beyond MAX_COUNTED_GAP), epochs (restarts at 0 after the first)."""

    messages: int = 0
    missing: int = 0
    jumps: int = 0
    epochs: int = 0


class SequenceAudit:
    """Per topic, the sequence numbers a reader took, in the order it took them (a recorder's
    own run only): how many are missing between them by the rule of this module. Missing on a
    flight-state stream is lost; on an answer stream it is lost or never answered (an analyzer
    refuses states that fail its gate, and answers none while it is down)."""

    def __init__(self) -> None:
        self._streams: dict[str, tuple[SequenceTracker, StreamCount]] = {}

    def add(self, topic: str, sequence: int) -> None:
        entry = self._streams.get(topic)
        if entry is None:  # not setdefault: its default would be built for every message
            entry = self._streams[topic] = (SequenceTracker(), StreamCount())
        tracker, count = entry
        missing, gap = tracker.gap(sequence)
        count.messages += 1
        count.missing += missing
        count.jumps += bool(gap) and not missing
        count.epochs += sequence == 0 and tracker.last is not None
        tracker.last = sequence

    def counts(self) -> dict[str, dict[str, int]]:
        """topic -> StreamCount fields, for a summary file and /diagnostics."""
        return {topic: asdict(count) for topic, (_, count) in self._streams.items()}

    def shortfall(self) -> list[str]:
        """One line per topic with messages missing between its sequence numbers."""
        return [
            f"{topic}: {c.missing} missing between the sequence numbers of the {c.messages} taken"
            for topic, (_, c) in self._streams.items()
            if c.missing
        ]
