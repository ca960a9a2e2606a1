"""`reentry-advisory`: launch the suite, replay and repair recordings, render reviews.

Each subcommand lives in its own module (cli_<name>.py) that provides ``add_parser(subparsers)``
registering it with ``func`` set (parsed args -> exit code). Bad input (InputError) becomes one
line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from reentry_gms.errors import InputError

COMMANDS = ("launch", "replay", "mcap", "render")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="reentry-advisory",
        description=(
            "Live cockpit stability advisory for the GHAME re-entry (ROS 2 Jazzy). "
            "Starts the node suite, replays MCAP recordings, recovers broken ones and "
            "renders Rerun reviews."
        ),
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"reentry_advisory.cli_{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"reentry_advisory.cli_{name}":
                raise
            continue
        module.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"reentry-advisory: error: {exc}", file=sys.stderr)
        return exc.exit_code


if __name__ == "__main__":
    sys.exit(main())
