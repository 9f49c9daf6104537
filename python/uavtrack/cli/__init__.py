"""Command-line interface: ``uavtrack info``, ``run``, ``solve``, ``verify``, ``export``,
``simulate``, ``evaluate``, ``target-track``, ``fit-target``, ``identify-roll``, ``plot`` and
``design``.

Each subcommand is a module of this package with ``HELP``, ``add_arguments(parser)`` and
``run(args) -> exit status``, named in :data:`COMMANDS` (a hyphen in the command is an
underscore in the module's name: ``fit-target`` is :mod:`uavtrack.cli.fit_target`); add a
subcommand by adding a module and an entry. The modules import the heavy layers (solver,
simulator, plots) inside ``run``, so ``--help`` and argument errors stay fast. Configuration
and input errors are printed as ``uavtrack: error: ...`` and exit with status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from types import ModuleType

from uavtrack._core import __version__
from uavtrack.cli._args import PROG, print_config
from uavtrack.exceptions import ConfigError

__all__ = ["COMMANDS", "build_parser", "command", "main", "print_config"]

COMMANDS: tuple[str, ...] = (
    "info",
    "run",
    "solve",
    "verify",
    "export",
    "simulate",
    "evaluate",
    "target-track",
    "fit-target",
    "identify-roll",
    "plot",
    "design",
)
"""The subcommands (modules ``uavtrack.cli.NAME``, hyphens as underscores), in the order
``--help`` lists them."""


def command(name: str) -> ModuleType:
    """The module of subcommand ``name``."""
    if name not in COMMANDS:
        raise ValueError(f"command {name!r}: expected one of {', '.join(COMMANDS)}")
    return importlib.import_module(f"uavtrack.cli.{name.replace('-', '_')}")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with one sub-parser per entry of :data:`COMMANDS`."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Optimal roll-command policies for vision-based UAV target tracking "
        "(Quintero & Hespanha).",
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        mod = command(name)
        p = sub.add_parser(name, help=mod.HELP, description=mod.HELP)
        mod.add_arguments(p)
        p.set_defaults(handler=mod.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the CLI on ``argv`` (default: ``sys.argv[1:]``) and return the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        args.argv = list(sys.argv[1:] if argv is None else argv)  # for reports that reproduce
    except SystemExit as exc:  # argparse has printed usage and the error (or --help)
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    try:
        return int(args.handler(args))
    except (ConfigError, ValueError, OSError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    except MemoryError as exc:  # refused by the estimate, or an allocation that failed
        print(f"{PROG}: error: {exc or 'out of memory'}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
