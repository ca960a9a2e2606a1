"""The liveness rule (reentry_gms.advisory.liveness): stalled nodes, stale and late advisories."""

from __future__ import annotations

import pytest

from reentry_gms.advisory.liveness import STALL_S, LivenessWatch, overdue


def _statuses(w: LivenessWatch, node: str, t0: float, t1: float, period: float, rate: float):
    """A healthy node's statuses every ``period`` s, answering ``rate`` inputs per second."""
    t = t0
    while t <= t1 + 1e-9:
        n = int(rate * t)
        w.heard(node, t, answered=n, received=n)
        t += period


def test_a_node_that_falls_silent_is_stalled_after_stall_s_and_replaced():
    w = LivenessWatch()
    _statuses(w, "gms_analyzer", 0.0, 10.0, 1.0, 5.0)  # last status at 10 s
    assert w.update(10.0 + STALL_S - 0.01) == []
    assert w.update(10.0 + STALL_S + 0.01) == ["gms_analyzer"]
    assert w.update(13.0) == []  # reported once
    assert w.stalled() == ["gms_analyzer"]
    w.forget("gms_analyzer", 14.5)
    (stall,) = w.stalls
    assert stall.node == "gms_analyzer" and stall.ended == "replaced"
    assert stall.start_s == 10.0 and stall.duration_s == pytest.approx(4.5)
    assert stall.detected_s - stall.start_s == pytest.approx(STALL_S + 0.01)


def test_statuses_without_answers_while_input_waits_are_a_stall_and_answers_end_it():
    w = LivenessWatch()
    w.heard("hq_monitor", 0.0, answered=10, received=10)
    for t in (1.0, 2.0):  # its timer runs, its answering does not
        w.heard("hq_monitor", t, answered=10, received=10 + int(5 * t))
    assert w.update(1.9) == []  # counted from its last status that owed nothing
    assert w.update(2.1) == ["hq_monitor"]
    w.heard("hq_monitor", 4.0, answered=30, received=30)  # answers again (late)
    (stall,) = w.stalls
    assert stall.ended == "answered" and stall.start_s == 0.0 and stall.duration_s == 4.0


def test_nothing_owed_is_no_stall_however_long_the_node_is_idle():
    """Before play, after the end, or with input lost upstream: statuses, no answers, no stall."""
    w = LivenessWatch()
    for t in range(0, 60):
        w.heard("gms_analyzer", float(t), answered=480, received=480)
        assert w.update(t + 0.5) == []
    assert w.finish(60.0) == []


def test_finish_closes_an_open_stall_and_the_range_is_checked():
    w = LivenessWatch(stall_s=1.0)
    w.heard("gms_analyzer", 0.0, 0, 0)
    assert w.update(1.5) == ["gms_analyzer"]
    (stall,) = w.finish(20.0)
    assert stall.ended == "run ended" and stall.duration_s == 20.0
    for bad in (0.0, float("nan"), 1e9):
        with pytest.raises(ValueError, match="stall timeout"):
            LivenessWatch(stall_s=bad)


def test_an_answer_more_than_stall_s_after_its_input_is_overdue():
    assert not overdue(100.0, 100.0 + STALL_S)
    assert overdue(100.0, 100.0 + STALL_S + 1e-3)
    assert overdue(0.0, 1.5, stall_s=1.0) and not overdue(0.0, 0.9, stall_s=1.0)
