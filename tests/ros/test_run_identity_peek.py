"""bag/run_identity.identity reads a suite message's run_id and sequence from its CDR as rclpy
decodes them, for every message type that carries it right after the header,
every frame_id length (the alignment after it) and odd texts; any other type, and bytes that are
not such a message, give None (the recorder then decodes them whole)."""

from __future__ import annotations

import random

import pytest
import reentry_msgs.msg as msgs
from rclpy.serialization import deserialize_message, serialize_message
from reentry_advisory.bag.interface_types import message_class
from reentry_advisory.bag.run_identity import TYPES, identity
from reentry_advisory.recorders.runtime import IDENTITY_TOPICS, SUITE_TOPICS


@pytest.mark.parametrize("msgtype", TYPES)
def test_run_id_follows_the_header(msgtype):
    fields = list(message_class(msgtype).get_fields_and_field_types())
    assert fields[:4] == ["header", "run_id", "plan_digest", "sequence"], fields[:4]


def test_the_plan_is_decoded_whole():
    """The plan carries its run_id further down: read at the header it would be the plan's
    `source` (a first try recorded no plan: "/reentry/plan: 1 expected, 0 in the bag")."""
    plan = msgs.TrajectoryPlan(source="ghame.csv", run_id="run-a")
    assert identity(serialize_message(plan), "reentry_msgs/msg/TrajectoryPlan") is None
    identity_types = {SUITE_TOPICS[t][1] for t in IDENTITY_TOPICS}
    assert identity_types - set(TYPES) == {"reentry_msgs/msg/TrajectoryPlan"}


@pytest.mark.parametrize("msgtype", TYPES)
def test_run_id_is_read_as_rclpy_decodes_it(msgtype):
    cls = message_class(msgtype)
    rng = random.Random(7)
    texts = ["", "r", "run-20261224T143450Z-dff3c7cb", "ünïcødé-✈", "x" * 301]
    for frame_len in range(10):
        for text in texts:
            m = cls(run_id=text, plan_digest="d" * rng.randrange(0, 70))
            m.header.frame_id = "f" * frame_len
            m.header.stamp.sec, m.header.stamp.nanosec = rng.randrange(2**31), rng.randrange(10**9)
            m.sequence = rng.choice((0, 1, 2**31, 2**32 - 1, rng.randrange(2**32)))
            data = serialize_message(m)
            decoded = deserialize_message(data, cls)
            assert identity(data, msgtype) == (decoded.run_id, decoded.sequence)
            assert decoded.run_id == text and decoded.sequence == m.sequence


def test_bytes_that_are_no_such_message_give_none():
    fs = "reentry_msgs/msg/FlightState"
    good = serialize_message(msgs.FlightState(run_id="run-a"))
    assert identity(good, fs) == ("run-a", 0)
    cut = good.index(b"run-a")
    for bad in (b"", good[:3], good[:12], good[: cut + 2], b"\x00\x02" + good[2:]):
        assert identity(bad, fs) is None, bad
    no_nul = bytearray(good)
    no_nul[cut + len("run-a")] = 0x41  # the string's terminating NUL gone
    assert identity(bytes(no_nul), fs) is None
    huge = bytearray(good)
    huge[cut - 4 : cut] = (10**6).to_bytes(4, "little")  # a length beyond the buffer
    assert identity(bytes(huge), fs) is None
