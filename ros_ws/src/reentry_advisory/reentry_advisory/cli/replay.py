"""`reentry-advisory replay BAG [--rate X]`: the MCAP replay of the reentry, as a ROS node.

Runs the ``bag_replay`` node in this process: the recording's messages are republished on their
original topics with ``/clock``, so a fresh gms_analyzer/hq_monitor (use_sim_time) or any ROS tool
can run on them. The recording is checked first, before anything is published: a missing,
truncated or non-MCAP file, a damaged chunk (CRC), a record or message over the size limits, a
schema that is not an installed ROS message type, a metadata.yaml pointing out of the bag folder:
one error line and exit code 2. Message types resolve through the ament index only: a bag
cannot make the replay import a module of its choosing.
"""

from __future__ import annotations

import argparse

from reentry_advisory.bag.mcap_bag import BagReader, open_bag


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "replay",
        help="republish an MCAP recording (bag folder or .mcap) on its topics with /clock",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("bag", help="bag folder (with metadata.yaml) or .mcap file")
    p.add_argument("--rate", type=float, default=1.0, help="playback rate (default 1.0)")
    p.add_argument("--topics", nargs="+", default=None, help="replay only these topics")
    p.add_argument("--exclude", nargs="+", default=None, help="do not replay these topics")
    p.add_argument("--loop", action="store_true", help="start over at the end")
    p.add_argument(
        "--wait-for-subscribers",
        type=int,
        default=0,
        metavar="N",
        help="wait until every replayed topic has N subscribers (at most --wait-timeout s)",
    )
    p.add_argument("--wait-timeout", type=float, default=10.0, metavar="S")
    p.add_argument(
        "--start-delay",
        type=float,
        default=0.0,
        metavar="S",
        help="seconds between the latched topics and the timed stream",
    )
    p.add_argument(
        "--ros-args",
        dest="ros_args",
        nargs=argparse.REMAINDER,
        default=[],
        help="further ROS arguments for the node (e.g. -r __ns:=/replay)",
    )
    p.set_defaults(func=run)


def ros_arguments(args: argparse.Namespace) -> list[str]:
    """The bag_replay node's command line for these CLI arguments."""
    params = {
        "bag": str(args.bag),
        "rate": repr(float(args.rate)),
        "loop": "true" if args.loop else "false",
        "wait_for_subscribers": str(int(args.wait_for_subscribers)),
        "wait_timeout": repr(float(args.wait_timeout)),
        "start_delay": repr(float(args.start_delay)),
    }
    out = ["bag_replay", "--ros-args"]
    for key, value in params.items():
        out += ["-p", f"{key}:={value}"]
    if args.topics:
        out += ["-p", f"topics:=[{','.join(args.topics)}]"]
    if args.exclude:
        out += ["-p", f"exclude_topics:=[{','.join(args.exclude)}]"]
    return out + list(args.ros_args or [])


def check_replayable(path: str) -> BagReader:
    """The recording, verified (mcap_bag.open_bag), with every message type it names installed
    (what the bag_replay node checks before it publishes; nothing is imported)."""
    from reentry_advisory.bag.interface_types import interface_package

    bag = open_bag(path)
    for info in bag.topics.values():
        interface_package(info.type)
    return bag


def run(args: argparse.Namespace) -> int:
    from reentry_gms.errors import InputError

    if not args.rate > 0:
        raise InputError(f"--rate {args.rate}: must be > 0")
    # The node reads and checks the whole bag before it creates a publisher (BagError, an
    # InputError: one line, exit 2); checking here as well would read it twice.
    from reentry_advisory.nodes.bag_replay import main

    return main(ros_arguments(args))
