"""The sequence rule (advisory/sequences.py) as a recorder's audit applies it."""

from __future__ import annotations

from reentry_gms.advisory.input_checks import StampGate
from reentry_gms.advisory.sequences import MAX_COUNTED_GAP, SEQUENCE_MOD, SequenceAudit


def _audit(topic: str, sequences) -> dict[str, int]:
    audit = SequenceAudit()
    for s in sequences:
        audit.add(topic, s)
    return audit.counts()[topic]


def test_audit_counts_the_messages_missing_between_those_taken():
    seqs = [*range(0, 40), *range(50, 100)]  # 40..49 never arrived
    assert _audit("/reentry/stability", seqs) == {
        "messages": 90,
        "missing": 10,
        "jumps": 0,
        "epochs": 0,
    }


def test_audit_a_stream_taken_whole_has_nothing_missing_whatever_its_first_sequence():
    assert _audit("/reentry/flight_state", range(200, 300))["missing"] == 0


def test_audit_a_restart_at_zero_is_an_epoch_and_a_step_back_a_jump_neither_missing():
    c = _audit("/reentry/flight_state", [*range(10), *range(5), 3, 4, 5])
    assert c == {"messages": 18, "missing": 0, "jumps": 1, "epochs": 1}


def test_audit_wraps_like_the_gate_and_does_not_count_a_reset_as_missing():
    top = SEQUENCE_MOD - 1
    assert _audit("t", [top - 1, top, 2])["missing"] == 2  # top+1 == 0 and 1 missing
    assert _audit("t", [5, 5 + MAX_COUNTED_GAP + 2]) == {
        "messages": 2,
        "missing": 0,
        "jumps": 1,
        "epochs": 0,
    }


def test_audit_and_gate_count_the_same_missing_states():
    seqs = [0, 1, 2, 7, 8, 20, 0, 1, 5]
    gate = StampGate()
    missing = sum(gate.check(0.1 * k, s).missing for k, s in enumerate(seqs))
    assert missing == _audit("t", seqs)["missing"] == 4 + 11 + 3


def test_shortfall_names_only_the_topics_with_messages_missing():
    audit = SequenceAudit()
    for s in range(10):
        audit.add("/reentry/flight_state", s)
        if s != 4:
            audit.add("/reentry/modes", s)
    assert audit.shortfall() == [
        "/reentry/modes: 1 missing between the sequence numbers of the 9 taken"
    ]
