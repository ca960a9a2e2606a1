"""`reentry-gms`: the command line of the core library.

Each subcommand lives in its own module under reentry_gms.commands and provides
``add_parser(subparsers)``, which registers it and sets ``func`` (taking the parsed args, returning
an exit code). Bad input (InputError) becomes one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from reentry_gms.errors import InputError

COMMANDS = ("trajectory", "analyze", "report")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="reentry-gms",
        description=(
            "GHAME re-entry stability by Generalized Multiple Scales: generate an entry trajectory "
            "by optimal control, analyse it (P, modal roots, handling-quality Levels) and report."
        ),
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"reentry_gms.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"reentry_gms.commands.{name}":
                raise
            continue
        module.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"reentry-gms: error: {exc}", file=sys.stderr)
        return exc.exit_code


if __name__ == "__main__":
    sys.exit(main())
