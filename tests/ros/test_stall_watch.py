"""What the supervisor's liveness watch reads from a node's status: the inputs it owes."""

from __future__ import annotations

from reentry_advisory.supervisor.stall_watch import RECEIVED, owed_inputs


def test_dropped_and_rejected_inputs_are_not_owed_clock_rejections_are_not_inputs():
    values = {
        "states_received": "120",
        "published": "110",
        "dropped_duplicate": "4",
        "rejected_outside_plan": "6",
        "rejected_clock_negative": "3",  # a /clock message, not a flight state
        "uptime_s": "12.5",
    }
    assert owed_inputs(values, RECEIVED["gms_analyzer"]) == 110
    assert owed_inputs({"modes_received": "x"}, RECEIVED["hq_monitor"]) == 0  # not a number
