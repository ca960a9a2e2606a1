"""`reentry-advisory mcap recover BROKEN.mcap --out FIXED.mcap` and `mcap info BAG`.

``recover`` rewrites every complete chunk of a file whose writer was killed (no summary, no
footer) into a new, finished MCAP that every reader opens; it reports how many messages per topic
it got back. ``info`` prints a finished recording's topics, types and message counts.
"""

from __future__ import annotations

import argparse

from reentry_advisory.bag_recover import recover
from reentry_advisory.mcap_bag import BagError, open_bag


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("mcap", help="MCAP recordings: recover a truncated file, show a summary")
    msub = p.add_subparsers(dest="mcap_command", metavar="SUBCOMMAND", required=True)
    r = msub.add_parser(
        "recover",
        help="rewrite every complete chunk of a truncated MCAP into a finished file",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    r.add_argument("broken", help="the truncated .mcap (or a bag folder holding it)")
    r.add_argument("--out", required=True, help="the finished .mcap to write")
    r.set_defaults(func=run_recover)
    i = msub.add_parser("info", help="topics, types and message counts of a finished recording")
    i.add_argument("bag", help="bag folder or .mcap file")
    i.set_defaults(func=run_info)


def run_recover(args: argparse.Namespace) -> int:
    from pathlib import Path

    from reentry_advisory.mcap_bag import resolve_mcap

    src = resolve_mcap(args.broken) if Path(args.broken).is_dir() else Path(args.broken)
    if not src.exists():
        raise BagError(f"{src}: no such file")
    r = recover(src, args.out)
    state = "complete file (nothing lost)" if r.complete else f"truncated ({r.stopped_by})"
    print(f"{r.source}: {state}")
    for topic, n in sorted(r.counts.items()):
        print(f"  {topic}: {n}")
    span = (r.end_ns - r.start_ns) / 1e9 if r.message_count else 0.0
    print(f"recovered {r.message_count} messages ({span:.3f} s of log time) into {r.out}")
    return 0


def run_info(args: argparse.Namespace) -> int:
    bag = open_bag(args.bag)
    span = (bag.end_ns - bag.start_ns) / 1e9
    print(f"{bag.mcap_path}: {sum(bag.counts.values())} messages, {span:.3f} s")
    for t, info in sorted(bag.topics.items()):
        print(f"  {t}  {info.type}  {bag.counts.get(t, 0)}")
    return 0
