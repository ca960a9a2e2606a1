"""Keeping up with a fast stream: deep reader queues, and draining a subscription's queue inside
its callback, so a node that falls behind catches up in batches instead of paying the executor's
wake-up for every message.

rclpy's executor takes one message per ready subscription and wait cycle (about 0.1 ms of Python
per message here). ``take_more`` takes the messages that are already queued with the same call
the executor itself uses (``Subscription.handle.take_message``, rclpy/executors.py
``_take_subscription``); order and content are exactly those the callback would have seen.
rclpy (7.1) has no public take: a subscription's messages reach Python only through an
executor's wait. Without this batching the whole entry at 5 Hz, 100x cost 19.4 ms of CPU per
state (every node 2-4x more, 11.5x achieved) against 4.5-5.5 ms with it (39-58x), measured by
bench_ros on this machine (docs/nodes.md).
"""

from __future__ import annotations

import heapq
from collections.abc import Iterator, Mapping

from rclpy.callback_groups import CallbackGroup
from rclpy.qos import QoSProfile
from rclpy.subscription import Subscription

from reentry_advisory.ros import qos

POLL_S = 0.05  # [s] steady: how often a recorder takes what its streams hold (Polled)


class Polled(CallbackGroup):
    """A callback group whose subscriptions the executor never waits on: rclpy leaves an entity
    out of its wait set when its group cannot execute it. The recorders' stream subscriptions are
    in one, and a timer takes what they hold every POLL_S (take_waiting): a wake per POLL_S
    instead of one per message or two, the executor rebuilding its wait set in Python each time.
    Nothing waits longer in DDS than POLL_S (the reader queues are deep, qos.STREAM), and a
    message's times are DDS's (MessageInfo), not the take's."""

    def can_execute(self, entity) -> bool:
        return False

    def beginning_execution(self, entity) -> bool:
        return False

    def ending_execution(self, entity) -> None:
        pass


def take_more(sub: Subscription, limit: int, with_info: bool = False) -> list:
    """Up to ``limit`` further messages already waiting on ``sub`` (possibly none); with
    ``with_info`` each as (message, MessageInfo dict), as a callback taking the info gets it."""
    out = []
    try:
        with sub.handle:
            while len(out) < limit:
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
                if taken is None:
                    break
                out.append(taken if with_info else taken[0])
    except (AttributeError, TypeError):  # an rclpy without this internal call: one at a time
        pass
    return out


def take_waiting(subs: Mapping[str, Subscription], limit: int) -> dict[str, list]:
    """Per topic, up to ``limit`` (message, MessageInfo) pairs waiting in each subscription's
    queue, taken now, without a wake: the recorders' only take (Polled), so no wait-set signal
    that never comes can leave a topic's messages queued for good."""
    return {t: q for t, sub in subs.items() if (q := take_more(sub, limit, with_info=True))}


def in_mission_order(queued: Mapping[str, list]) -> Iterator[tuple[str, object, dict]]:
    """(topic, message, MessageInfo) of every ``take_waiting`` batch, merged by the messages'
    ``mission_time``: each topic's own order kept, at equal times the topics in ``queued``'s
    order (a flight state before its answers). A recorder that lags then moves every stream
    forward together; taken topic by topic, a file finished early (a second stop signal) would
    hold a batch of flight states and none of their answers."""
    streams = [[(topic, m, info) for m, info in q] for topic, q in queued.items()]
    return heapq.merge(*streams, key=lambda e: e[1].mission_time)


def deep_stream(depth: int) -> QoSProfile:
    """qos.STREAM with a deeper reader queue: DDS keeps receiving (and acknowledging) in its own
    thread while this Python node is starved of CPU, so a burst lag of up to ``depth`` messages
    costs delay, not loss."""
    return QoSProfile(
        history=qos.STREAM.history,
        depth=max(int(depth), qos.STREAM.depth),
        reliability=qos.STREAM.reliability,
        durability=qos.STREAM.durability,
    )
