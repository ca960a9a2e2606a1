"""readiness.Drain: the one "drained" rule of the player, the supervisor and the recorders'
wait (done when nothing is behind, stalled when what is behind has not moved for stall_s)."""

from __future__ import annotations

from reentry_advisory.ros.readiness import Drain


class _Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_drain_is_done_waiting_or_stalled():
    clock = _Clock()
    d = Drain(10.0, clock=clock)
    assert d.update({"gms_analyzer": 5}) == "waiting"
    clock.t = 9.9
    assert d.update({"gms_analyzer": 5}) == "waiting"  # not yet 10 s without progress
    clock.t = 15.0
    assert d.update({"gms_analyzer": 7}) == "waiting"  # progress restarts the stall clock
    clock.t = 25.0
    assert d.update({"gms_analyzer": 7}) == "waiting"
    clock.t = 25.1
    assert d.update({"gms_analyzer": 7}) == "stalled"
    assert d.update({}) == "done"
