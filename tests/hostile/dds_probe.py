"""A DDS participant that reports what it discovers (run as its own process, own profile).

    python dds_probe.py --want NODE [--avoid NODE] [--plan] [--duration S] [--after S]

Spins an rclpy node named ``probe`` for at most ``--duration`` s, until it has seen the node
``--want`` (and, with ``--plan``, received the latched /reentry/plan), then ``--after`` s more
watching for ``--avoid``. Prints one JSON line: the nodes and topics seen, when ``want`` and
``avoid`` were first seen (null: never), and how many plans it received.
"""

from __future__ import annotations

import argparse
import json
import time


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--want", required=True)
    ap.add_argument("--avoid", default="")
    ap.add_argument("--plan", action="store_true")
    ap.add_argument("--duration", type=float, default=30.0)
    ap.add_argument("--after", type=float, default=10.0)
    args = ap.parse_args()

    import rclpy
    from reentry_advisory.ros import qos
    from reentry_msgs.msg import TrajectoryPlan

    rclpy.init()
    node = rclpy.create_node("probe")
    plans: list = []
    if args.plan:
        node.create_subscription(TrajectoryPlan, "/reentry/plan", plans.append, qos.LATCHED)
    t0 = time.monotonic()
    seen_nodes: set[str] = set()
    seen_topics: set[str] = set()
    found = {"want": None, "avoid": None}
    done_at = None
    while time.monotonic() - t0 < args.duration:
        rclpy.spin_once(node, timeout_sec=0.1)
        now = time.monotonic() - t0
        names = set(node.get_node_names())
        seen_nodes |= names
        seen_topics |= {t for t, _ in node.get_topic_names_and_types()}
        for key in ("want", "avoid"):
            name = getattr(args, key)
            if name and found[key] is None and name in names:
                found[key] = round(now, 2)
        if done_at is None and found["want"] is not None and (plans or not args.plan):
            done_at = now
        if done_at is not None and now - done_at >= args.after:
            break
    print(
        json.dumps(
            {
                "nodes": sorted(seen_nodes - {"probe"}),
                "topics": sorted(seen_topics),
                "want_s": found["want"],
                "avoid_s": found["avoid"],
                "plans_received": len(plans),
                "watched_s": round(time.monotonic() - t0, 2),
            }
        ),
        flush=True,
    )
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
