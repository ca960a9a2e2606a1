"""A run's identity: which launch a message belongs to and which plan it flies.

Every launch makes a run id (``new_run_id``); the player puts it and the plan's digest
(``plan_digest``) in every message it publishes, and the analyzer and the monitor copy both into
their answers. A consumer answers and records only messages of its own run
(``RunFilter``: foreign ones counted per topic, never answered) and accepts a plan only from its
run's player (``PlanGate``). DDS on this host has no authentication: these checks keep two suites
on one domain and a careless publisher apart; they do not stop a deliberate forger who copies
the run id and names its node ``trajectory_player`` before the real one (docs/recording.md,
"Run identity").
"""

from __future__ import annotations

import hashlib
import secrets
import time
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from reentry_gms.io.trajectory_file import COLUMNS

DIGEST_HEX = 16  # first 16 hex digits (64 bits) of the SHA-256
MAX_RUN_ID_CHARS = 64


def new_run_id(now: float | None = None) -> str:
    """A fresh run id: ``run-<UTC time>-<8 random hex>``, e.g. ``run-20261223T195000Z-1a2b3c4d``
    (the prefix keeps a YAML parameter value a string)."""
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime(time.time() if now is None else now))
    return f"run-{stamp}-{secrets.token_hex(4)}"


def plan_digest(data: Mapping[str, np.ndarray], reference_length: float) -> str:
    """First DIGEST_HEX hex digits of the SHA-256 over the reference length [m] and every
    trajectory column (COLUMNS order, float64 little-endian): equal plans give equal digests, a
    plan with one sample changed a different one."""
    h = hashlib.sha256()
    h.update(np.float64(reference_length).astype("<f8").tobytes())
    for column in COLUMNS:
        a = np.ascontiguousarray(np.asarray(data[column], dtype="<f8"))
        h.update(column.encode())
        h.update(np.int64(a.size).astype("<i8").tobytes())
        h.update(a.tobytes())
    return h.hexdigest()[:DIGEST_HEX]


class RunFilter:
    """Which messages belong to this node's run (``run_id``; "" = a node started by hand, which
    takes any run). ``foreign[topic]``: messages of another run refused, per topic."""

    def __init__(self, run_id: str) -> None:
        self.run_id = str(run_id)
        self.foreign: Counter[str] = Counter()
        self.foreign_runs: dict[str, set[str]] = {}  # topic -> the run ids seen (at most 10)

    def own(self, topic: str, run_id: str) -> bool:
        """True for a message of this run; False (counted under ``topic``) for another's."""
        if not self.run_id or run_id == self.run_id:
            return True
        self.foreign[topic] += 1
        seen = self.foreign_runs.setdefault(topic, set())
        if len(seen) < 10:
            seen.add(str(run_id)[:MAX_RUN_ID_CHARS])
        return False

    def describe(self) -> str:
        """One line for diagnostics and the summary: 'none' or 'topic N, ...'."""
        if not self.foreign:
            return "none"
        return ", ".join(f"{t} {n}" for t, n in sorted(self.foreign.items()))


@dataclass(frozen=True)
class PlanVerdict:
    """A received plan judged by PlanGate."""

    accept: bool
    key: str  # counter: plans_accepted, plans_repeated, replans, or plans_refused_<why>
    reason: str = ""  # why refused, or what the re-plan replaced
    replan: bool = False  # accepted, a new plan from the run's player: analyse it again
    repeat: bool = False  # accepted, the plan already held (nothing to do)


class PlanGate:
    """The run's plan: only from the run's own player, never silently replaced.

    ``check(run_id, claimed_digest, digest, writers, publication_sequence)``: ``digest`` is
    ``plan_digest`` of the received arrays, ``claimed_digest`` the message's own field,
    ``writers`` every writer of the plan topic in the ROS graph as (gid hex, is the run's
    trajectory_player), ``publication_sequence`` the sample's number from its writer (rclpy
    message info; Jazzy's rclpy gives no publisher gid, so the writer is attributed through the
    graph). Refused: another run; a digest that does not match the arrays; a new plan while any
    other writer is on the topic (it cannot be told from the player's) or without the player's
    writer; after the first plan, a writer other than the one accepted first, or a sample not
    after its last (an earlier writer's). The plan held again is a repeat; a new one from the
    player a re-plan (counted). Without a run id (a node started by hand, not by a launch)
    there is no run's player: any writer's plan with a true (or no) digest is taken, and a new
    one still counts as a re-plan."""

    def __init__(self, run_id: str) -> None:
        self.run_id = str(run_id)
        self.writer: str | None = None  # gid of the player's writer whose plan was accepted
        self.last_sequence = 0
        self.digest = ""  # of the plan held
        self.replans = 0
        self.refused: Counter[str] = Counter()

    def check(
        self,
        run_id: str,
        claimed_digest: str,
        digest: str,
        writers: list[tuple[str, bool]],
        publication_sequence: int,
    ) -> PlanVerdict:
        if self.run_id and run_id != self.run_id:
            return self._refuse("foreign_run", f"plan of run {run_id!r}, not {self.run_id!r}")
        if claimed_digest != digest and (self.run_id or claimed_digest):
            return self._refuse(
                "digest", f"plan_digest {claimed_digest!r} does not match its arrays ({digest})"
            )
        if self.digest and digest == self.digest:
            return PlanVerdict(True, "plans_repeated", repeat=True)
        if not self.run_id:
            return self._take("", publication_sequence, digest)
        players = [gid for gid, is_player in writers if is_player]
        others = len(writers) - len(players)
        if others:
            return self._refuse(
                "publisher",
                f"{others} writer(s) besides trajectory_player on the plan topic: "
                "a new plan cannot be attributed to the run's player",
            )
        if len(players) != 1:
            return self._refuse(
                "publisher", f"{len(players)} trajectory_player writers on the plan topic, not 1"
            )
        if self.writer is not None and players[0] != self.writer:
            return self._refuse(
                "publisher",
                f"plan writer {players[0][:16]} is not the run's player ({self.writer[:16]})",
            )
        if self.writer is not None and publication_sequence <= self.last_sequence:
            return self._refuse(
                "publisher",
                f"sample {publication_sequence} not after the player's last plan "
                f"({self.last_sequence}): another writer's",
            )
        return self._take(players[0], publication_sequence, digest)

    def _take(self, writer: str, publication_sequence: int, digest: str) -> PlanVerdict:
        first = not self.digest
        previous = self.digest
        self.writer, self.last_sequence, self.digest = writer, publication_sequence, digest
        if first:
            return PlanVerdict(True, "plans_accepted")
        self.replans += 1
        return PlanVerdict(True, "replans", f"re-plan {previous} -> {digest}", replan=True)

    def _refuse(self, why: str, reason: str) -> PlanVerdict:
        key = f"plans_refused_{why}"
        self.refused[key] += 1
        return PlanVerdict(False, key, reason)
