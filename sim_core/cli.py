"""The ``wear-reducer`` command line.

Each subcommand lives in :mod:`sim_core.commands` as a module exposing
``register(subparsers)``, which adds its parser and sets ``func`` (a callable
taking the parsed namespace and returning an exit code).  Subcommands call
library functions and only format their results.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from .params import ParameterError

# Subcommand modules, in the order they appear in --help.
COMMANDS = ["mesh", "wear", "figures", "lyapunov", "simulate"]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="wear-reducer",
        description="Digital twin of a wheel-side planetary reducer with tooth wear.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        importlib.import_module(f"sim_core.commands.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ParameterError as exc:
        print(f"wear-reducer {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except ValueError as exc:
        print(f"wear-reducer {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
