"""The ``hiro`` command line: a thin layer that parses, calls one function, prints or writes.

Each subcommand lives in its own module under :mod:`hiro.commands` and exposes
``register(subparsers)``, which adds its parser and sets ``func`` (a callable taking the parsed
``argparse.Namespace`` and returning an exit code). Bad input raises
:class:`hiro.errors.HiroInputError`; it is printed here as one line, exit code 2.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from hiro.errors import HiroInputError


class OneLineParser(argparse.ArgumentParser):
    """An argument error (a missing argument, ``--poses abc``) is one line on stderr, exit code 2,
    like every other bad input (argparse prints the whole usage first)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    import hiro.commands

    parser = OneLineParser(
        prog="hiro",
        description="HIRO III and its tool-type devices: model, connection analysis, simulation, "
        "viewer, diagnosis of measured data.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(hiro.commands.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"hiro.commands.{info.name}")
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    try:
        return int(args.func(args) or 0)
    except HiroInputError as exc:
        print(f"hiro {args.command}: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
