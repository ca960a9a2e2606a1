"""The /diagnostics row of the accounting with a volatile /diagnostics: statuses a node sent
before the recorder matched it are told from loss by each status's own number."""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.serialization import serialize_message
from reentry_advisory.supervisor.accounting import DiagStatuses


def _status(name: str, number: int | None) -> bytes:
    values = [] if number is None else [KeyValue(key="diagnostics_published", value=str(number))]
    return serialize_message(DiagnosticArray(status=[DiagnosticStatus(name=name, values=values)]))


def test_statuses_before_the_match_are_counted_apart_and_a_gap_stays_a_loss():
    d = DiagStatuses()
    for k in (3, 4, 6, 7):  # 1-2 before the match, 5 lost after it
        d.add(_status("gms_analyzer", k))
    for k in (2, 3):  # a restarted process (numbers start again): 1 before its match
        d.add(_status("gms_analyzer", k))
    for k in (1, 2, 3):
        d.add(_status("trajectory_player", k))
    d.add(_status("mcap_recorder", None))  # a node that does not number its statuses
    assert d.counts["/diagnostics gms_analyzer"] == 6
    assert d.before_match == {"gms_analyzer": 3, "trajectory_player": 0}
    published = 7 + 3  # the two processes' last numbers
    assert published - d.before_match["gms_analyzer"] - d.counts["/diagnostics gms_analyzer"] == 1
    assert d.counts["/diagnostics mcap_recorder"] == 1
