"""`reentry-advisory mcap recover BROKEN.mcap --out FIXED.mcap` and `mcap info BAG`.

``recover`` rewrites every intact chunk of a file whose writer was killed (no summary, no
footer) or that was damaged (a chunk with a CRC mismatch is skipped, the walk resumes at the
next intact chunk; a duplicated chunk is dropped) into a new, finished MCAP that every reader
opens; it reports how many messages per topic it got back, and exits 1 if that is none or
fewer than the intact chunks held. ``info`` prints a finished recording's topics, types and
message counts.
"""

from __future__ import annotations

import argparse

from reentry_advisory.bag.bag_recover import recover
from reentry_advisory.bag.mcap_bag import BagError, open_bag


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
    """Exit 0 when every intact message was recovered, 1 when none was or fewer than were
    intact (one line on stderr says how many and why), 2 for a file that is not an MCAP."""
    import sys
    from pathlib import Path

    from reentry_advisory.bag.mcap_bag import resolve_mcap

    src = resolve_mcap(args.broken) if Path(args.broken).is_dir() else Path(args.broken)
    if not src.exists():
        raise BagError(f"{src}: no such file")
    r = recover(src, args.out)
    parts = [f"damaged: {len(r.damaged)} stretch(es) skipped"] if r.damaged else []
    parts += [f"truncated ({r.stopped_by})"] if r.stopped_by else []
    parts += [f"{r.duplicate_chunks} duplicated chunk(s)"] if r.duplicate_chunks else []
    state = "complete file (nothing lost)" if r.complete else "; ".join(parts)
    print(f"{r.source}: {state}")
    for line in r.damaged:
        print(f"  skipped: {line}")
    if r.duplicate_chunks:
        print(
            f"  dropped {r.duplicate_chunks} duplicated chunk(s) ({r.duplicate_messages} "
            "messages already recovered from the first copy)"
        )
    for topic, n in sorted(r.counts.items()):
        print(f"  {topic}: {n}")
    span = (r.end_ns - r.start_ns) / 1e9 if r.message_count else 0.0
    print(
        f"recovered {r.message_count} of {r.intact} messages in {r.chunks_intact} intact "
        f"chunk(s) ({span:.3f} s of log time) into {r.out}"
    )
    if r.message_count == 0 or r.message_count < r.intact:
        why = []
        if r.unknown_channel:
            why.append(f"{r.unknown_channel} of a channel no intact record or summary names")
        if r.lost_intact - r.unknown_channel > 0:
            why.append(f"{r.lost_intact - r.unknown_channel} over the message size limit")
        reason = f" ({'; '.join(why)})" if why else ""
        print(
            f"reentry-advisory: error: {src}: recovered {r.message_count} of {r.intact} intact "
            f"messages{reason}",
            file=sys.stderr,
        )
        return 1
    return 0


def run_info(args: argparse.Namespace) -> int:
    bag = open_bag(args.bag)
    span = (bag.end_ns - bag.start_ns) / 1e9
    print(f"{bag.mcap_path}: {sum(bag.counts.values())} messages, {span:.3f} s")
    for t, info in sorted(bag.topics.items()):
        print(f"  {t}  {info.type}  {bag.counts.get(t, 0)}")
    return 0
