"""The run identity of a suite message, read from its serialized CDR without decoding the rest.

Every message that carries one (FlightState, ModalState, StabilityAdvisory, HandlingQualities)
has ``string run_id`` right after its ``std_msgs/Header``: stamp (int32 sec, uint32 nanosec),
frame_id (string), then run_id. mcap_ros2's CDR reader takes the encapsulation header's byte
order and the alignment. The mcap_recorder checks every such message's run before it records
it; decoding the whole message with rclpy for that one string cost 43-61 us a message, about
0.2 ms of CPU per flight state (the recorder's largest single cost), against ~2 us here."""

from __future__ import annotations

import struct

from mcap_ros2._cdr import CdrReader

#: the suite messages whose run_id follows the header (test_run_identity_peek checks each); the
#: plan's does not (one message a run: it is decoded whole)
TYPES = tuple(
    f"reentry_msgs/msg/{t}"
    for t in ("FlightState", "ModalState", "StabilityAdvisory", "HandlingQualities")
)


def _string(r: CdrReader) -> str:
    """One CDR string, its length and terminating NUL checked against the buffer (the reader
    itself would slice short without a word)."""
    n = r.uint32()
    end = r.offset + n
    if n == 0 or end > len(r.data) or r.data[end - 1] != 0:
        raise ValueError("not a CDR string")
    text = r.data[r.offset : end - 1].decode("utf-8")
    r.offset = end
    return text


def identity(data: bytes, msgtype: str) -> tuple[str, int] | None:
    """(run_id, sequence) of a serialized message of type msgtype ("pkg/msg/Type"): in each of
    TYPES ``string plan_digest`` and ``uint32 sequence`` follow run_id. None for a type not in
    TYPES, or bytes without a header and the strings where they should be (the caller then
    decodes the whole message to tell what it is)."""
    if msgtype not in TYPES:
        return None
    try:
        r = CdrReader(data)
        if r.kind() not in (0, 1):  # plain CDR, big or little endian, as rmw_fastrtps writes
            return None
        r.int32()
        r.uint32()
        _string(r)  # frame_id
        run = _string(r)
        _string(r)  # plan_digest
        return run, r.uint32()
    except (ValueError, UnicodeDecodeError, struct.error):
        return None
