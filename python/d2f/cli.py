"""The ``d2f`` command line. Each area registers its subcommand here, in one line.

A subcommand module exposes ``register(subparsers)``, which adds its parser and sets
``func=<callable(args) -> int>``. Heavy imports happen inside the command, not at start-up.
"""

from __future__ import annotations

import argparse
import importlib
import sys

# Modules that register subcommands, imported only when the CLI runs.
_COMMANDS: list[str] = [
    "d2f.robots_cli",
    "d2f.flow_cli",
    "d2f.sim_cli",
    "d2f.tasks_cli",
    "d2f.pipeline_cli",
    "d2f.pusht_cli",
]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="d2f", description="Dream2Flow: manipulation by following 3D object flow.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for module in _COMMANDS:
        importlib.import_module(module).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, FileNotFoundError) as e:
        print(f"d2f {args.command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
