"""The shared shape of the suite's command lines (`reentry-gms`, `reentry-advisory`).

Each subcommand is a module providing ``add_parser(subparsers)``, which registers it and sets
``func`` (parsed args -> exit code). Bad input (InputError) becomes one line on stderr and the
exit code 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from reentry_gms.errors import InputError


def build_parser(prog: str, description: str, modules: Sequence[str]) -> argparse.ArgumentParser:
    """An argparse parser with one subcommand per module in ``modules`` (dotted names)."""
    parser = argparse.ArgumentParser(prog=prog, description=description)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in modules:
        importlib.import_module(name).add_parser(sub)
    return parser


def run(parser: argparse.ArgumentParser, argv: list[str] | None = None) -> int:
    """Parse ``argv`` and run the chosen subcommand; InputError -> one line, exit 2."""
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return exc.exit_code
