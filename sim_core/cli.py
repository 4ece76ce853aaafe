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
from typing import TYPE_CHECKING

from sim_core.validate import ParameterError

if TYPE_CHECKING:
    from importlib.metadata import EntryPoint

# Subcommand modules, in the order they appear in --help.
COMMANDS = ["mesh", "wear", "figures", "simulate", "sweep", "lyapunov", "floquet", "estimate_wear"]


# Other packages add subcommands through this entry-point group (the ROS package adds
# "twin" and "replay"); sim_core itself never imports ROS.
PLUGIN_GROUP = "wear_reducer.commands"


def _plugins() -> list[EntryPoint]:
    from importlib.metadata import entry_points

    try:
        return sorted(entry_points(group=PLUGIN_GROUP), key=lambda e: e.name)
    except Exception:  # noqa: BLE001  # pragma: no cover - broken metadata must not break the core CLI
        return []


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="wear-reducer",
        description="Digital twin of a wheel-side planetary reducer with tooth wear.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        importlib.import_module(f"sim_core.commands.{name}").register(sub)
    for ep in _plugins():
        try:
            ep.load()(sub)
        except ImportError as exc:  # e.g. ROS not built: say so instead of failing
            msg = f"unavailable: {exc}"
            p = sub.add_parser(ep.name, help=f"({msg})")
            p.set_defaults(func=lambda a, m=msg, n=ep.name: _unavailable(n, m))
    return parser


def _unavailable(name: str, msg: str) -> int:
    print(f"wear-reducer {name}: {msg} (build the ROS workspace: scripts/setup.sh, then source scripts/ros-env.sh)",
          file=sys.stderr)
    return 2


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
