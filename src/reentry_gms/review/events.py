"""The review's advisory log as transitions.

The log says when something starts, ends or gets worse, never the same state again: P invalid
/ valid, P <= 0 / > 0 (Eq. 4.29's second-order parameter), P <= 0 ahead, a modal turning point,
the stability verdict from the roots changing, the Levels not assessed / assessed, a mode's
Level-3-or-worse region entered, worsened, improved, left, a predicted region, and a node's
/diagnostics status entering WARN or ERROR, worsening, improving, back to OK (a status whose
level stays the same is not repeated, whatever its message says: hq_monitor's message carries
the mission time and changes every second).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from reentry_gms.review.steps import AdvisoryStep, HqStep, next_level3, next_level3_text
from reentry_gms.review.style import MODE_LABELS, level_state

DIAGNOSTIC_LEVELS = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}
"""diagnostic_msgs/DiagnosticStatus levels -> names."""

_DIAG_LOG_LEVEL = {0: "INFO", 1: "WARN", 2: "ERROR", 3: "WARN"}
_DIAG_RANK = {0: 0, 3: 1, 1: 1, 2: 2}  # STALE ranks as WARN


@dataclass(frozen=True)
class LogEvent:
    """One line of the advisory log at ``mission_time`` [s]; level INFO, WARN or ERROR."""

    mission_time: float
    text: str
    level: str = "INFO"


@dataclass
class HqEvents:
    """What one HandlingQualities step changed: log lines and the modes whose Level changed
    (mode -> new Level, for the state timeline)."""

    events: list[LogEvent] = field(default_factory=list)
    level_changes: dict[str, int] = field(default_factory=dict)


def _region_change(mode: str, old: int | None, new: int, reason: str) -> tuple[str, str] | None:
    """(text, level) of a Level change that matters to the crew, or None."""
    label = MODE_LABELS.get(mode, mode)
    why = f" ({reason})" if reason else ""
    was_bad, bad = (old or 0) >= 3, new >= 3
    if bad and not was_bad:
        return f"{label}: {level_state(new)} region entered{why}", "ERROR" if new == 4 else "WARN"
    if bad and was_bad and new > (old or 0):
        return f"{label}: worsened to {level_state(new)}{why}", "ERROR"
    if bad and was_bad and new < (old or 0):
        return f"{label}: improved to {level_state(new)}{why}", "WARN"
    if was_bad and not bad:
        return f"{label}: left the Level-3 region, now {level_state(new)}", "INFO"
    return None


class AdvisoryEvents:
    """The advisory log's state machine: feed it the steps in arrival order, it returns the
    lines to log (``LogEvent``)."""

    def __init__(self) -> None:
        self._adv: AdvisoryStep | None = None
        self._hq: HqStep | None = None
        self._neg_ahead = False
        self._levels: dict[str, int] = {}
        self._diag: dict[str, int] = {}

    def advisory(self, s: AdvisoryStep, min_ahead: float, t_min: float) -> list[LogEvent]:
        """Lines for a StabilityAdvisory; ``min_ahead`` [-] the window minimum ahead at
        ``t_min`` [s from now] (NaN: none)."""
        prev, t, out = self._adv, s.mission_time, []

        def say(text: str, level: str = "INFO") -> None:
            out.append(LogEvent(t, text, level))

        if prev is None:
            say(f"advisory started at T+ {t:.1f} s (xi = {s.xi:,.0f})")
        if prev is None or prev.valid != s.valid:
            if not s.valid:
                say(f"P invalid: {s.invalid_reason or 'no reason given'}", "WARN")
            elif prev is not None:
                say(f"P valid again: {s.p:+.4f}")
        if s.valid and prev is not None and prev.valid and (prev.p > 0) != (s.p > 0):
            if s.p <= 0:
                say(f"P = {s.p:+.4f} <= 0: second-order parameter (Eq. 4.29)", "WARN")
            else:
                say(f"P = {s.p:+.4f} > 0 again (Eq. 4.29)")
        neg = bool(np.isfinite(min_ahead) and min_ahead <= 0)
        if neg and not self._neg_ahead:
            say(f"P <= 0 ahead: {min_ahead:+.4f} at +{t_min:.0f} s", "WARN")
        self._neg_ahead = neg
        if s.turning_point and (prev is None or not prev.turning_point):
            say("modal turning point: GMS slow factor not valid here", "WARN")
        self._adv = s
        return out

    def hq(self, s: HqStep) -> HqEvents:
        """Lines and Level changes for a HandlingQualities step."""
        prev, t, res = self._hq, s.mission_time, HqEvents()
        self._hq = s

        def say(text: str, level: str = "INFO") -> None:
            res.events.append(LogEvent(t, text, level))

        changed = prev is None or (prev.unstable, prev.unstable_mode) != (
            s.unstable,
            s.unstable_mode,
        )
        if s.verdict and changed:
            say(s.verdict, "ERROR" if s.unstable else "INFO")
        if prev is None or prev.assessed != s.assessed:
            if not s.assessed:
                say(f"Levels {s.not_assessed_reason}")
            elif prev is not None:
                say("Levels assessed from here (aerodynamic flight)")
        for mode, level in (*s.levels.items(), ("overall", s.overall_level)):
            level = int(level)
            old = self._levels.get(mode)
            if old == level:
                continue
            res.level_changes[mode] = level
            self._levels[mode] = level
            line = _region_change(mode, old, level, s.reasons.get(mode, ""))
            if line is not None:
                say(*line)
        nxt = next_level3(s.predicted, t)
        old_next = next_level3(prev.predicted, prev.mission_time) if prev else None
        if nxt is not None and nxt.start_time > t + 0.5:
            if old_next is None or (old_next.mode, old_next.level) != (nxt.mode, nxt.level):
                say(f"predicted: {next_level3_text(nxt, t)}", "WARN")
        return res

    def diagnostic(self, t: float, name: str, level: int, message: str) -> list[LogEvent]:
        """A /diagnostics status of ``name`` at mission time ``t`` [s]: a line when its level
        changes (entered WARN/ERROR, worsened, improved, back to OK), nothing otherwise."""
        old = self._diag.get(name)
        self._diag[name] = level
        if old == level or (old is None and level == 0):
            return []
        rank, old_rank = _DIAG_RANK.get(level, 1), _DIAG_RANK.get(old or 0, 0)
        what = DIAGNOSTIC_LEVELS.get(level, str(level))
        if level == 0:
            return [LogEvent(t, f"{name}: back to OK ({message})", "INFO")]
        verb = "worsened to" if rank > old_rank and old_rank > 0 else "improved to"
        verb = "entered" if old_rank == 0 else verb
        return [
            LogEvent(t, f"{name}: {verb} {what}: {message}", _DIAG_LOG_LEVEL.get(level, "WARN"))
        ]
