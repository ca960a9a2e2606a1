"""The shared shape of the suite's command lines (`reentry-gms`, `reentry-advisory`).

Each subcommand is a module providing ``add_parser(subparsers)``, which registers it and sets
``func`` (parsed args -> exit code). Bad input (InputError) becomes one line on stderr and the
exit code 2.

Every parser of the tree is a :class:`CommandParser`: no abbreviated options (``--foxglov`` is an
error, not ``--foxglove``), and a subcommand reports its own errors with its own usage, an unknown
option before a missing required one.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from reentry_gms.errors import InputError


class CommandParser(argparse.ArgumentParser):
    """argparse without abbreviations, whose subcommands report their own errors.

    argparse hands a subcommand's unrecognised arguments up to the top-level parser, which then
    prints its own usage; and it checks required options before it reports unknown ones. Here the
    subcommand that received the arguments reports both, unknown options first."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)
        self._received: list[str] = []

    def parse_known_args(self, args=None, namespace=None):
        self._received = list(sys.argv[1:] if args is None else args)
        namespace, extras = super().parse_known_args(args, namespace)
        if extras and not self._has_subcommands():
            self.error(f"unrecognized arguments: {' '.join(extras)}")
        return namespace, extras

    def _has_subcommands(self) -> bool:
        return any(isinstance(a, argparse._SubParsersAction) for a in self._actions)

    def _unknown_options(self) -> list[str]:
        known = self._option_string_actions
        unknown = []
        for arg in self._received:
            if arg == "--":
                break
            if arg.startswith("-") and not self._negative_number_matcher.match(arg):
                if arg.split("=", 1)[0] not in known:
                    unknown.append(arg)
        return unknown

    def error(self, message: str):
        unknown = [] if self._has_subcommands() else self._unknown_options()
        if unknown and not message.startswith("unrecognized arguments"):
            message = f"unrecognized arguments: {' '.join(unknown)}"
        super().error(message)


def build_parser(prog: str, description: str, modules: Sequence[str]) -> argparse.ArgumentParser:
    """An argparse parser with one subcommand per module in ``modules`` (dotted names)."""
    parser = CommandParser(prog=prog, description=description)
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
