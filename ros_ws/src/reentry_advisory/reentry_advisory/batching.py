"""Draining a subscription's queue inside its callback, so a node that falls behind catches up in
batches instead of paying the executor's wake-up for every message.

rclpy's executor takes one message per ready subscription and wait cycle (about 0.1 ms of Python
per message here). ``take_more`` takes the messages that are already queued with the same call
the executor itself uses (``Subscription.handle.take_message``, rclpy/executors.py
``_take_subscription``); order and content are exactly those the callback would have seen.
"""

from __future__ import annotations

from rclpy.subscription import Subscription


def take_more(sub: Subscription, limit: int) -> list:
    """Up to ``limit`` further messages already waiting on ``sub`` (possibly none)."""
    out = []
    try:
        with sub.handle:
            while len(out) < limit:
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
                if taken is None:
                    break
                out.append(taken[0])
    except (AttributeError, TypeError):  # an rclpy without this internal call: one at a time
        pass
    return out
