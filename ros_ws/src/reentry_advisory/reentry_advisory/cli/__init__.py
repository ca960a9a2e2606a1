"""`reentry-advisory`: launch the suite, replay and repair recordings, render reviews.

Subcommands live in reentry_advisory/cli/<name>.py (``add_parser(subparsers)``).
"""

from __future__ import annotations

import sys

from reentry_gms.cli_dispatch import build_parser as _build_parser
from reentry_gms.cli_dispatch import run

COMMANDS = ("launch", "replay", "mcap", "render")


def build_parser():
    return _build_parser(
        "reentry-advisory",
        "Live cockpit stability advisory for the GHAME re-entry (ROS 2 Jazzy). Starts the node "
        "suite, replays MCAP recordings, recovers broken ones and renders Rerun reviews.",
        [f"reentry_advisory.cli.{name}" for name in COMMANDS],
    )


def main(argv: list[str] | None = None) -> int:
    return run(build_parser(), argv)


if __name__ == "__main__":
    sys.exit(main())
