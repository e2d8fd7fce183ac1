"""The ``hilbench`` command line: a thin dispatcher over ``bench.commands.<name>`` modules.

Exit codes: 0 pass, 1 a verdict failed, 2 bad configuration or input.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence
from types import ModuleType

from bench.errors import BenchError
from links.errors import LinkConfigurationError
from plant.errors import AircraftConfigError

EXIT_BAD_INPUT = 2
USER_INPUT_ERRORS = (AircraftConfigError, LinkConfigurationError, BenchError)


def command_names() -> list[str]:
    """Subcommand names: every module in ``bench.commands``, so a new file is a new command.

    Read from the folder itself: ``pkgutil.iter_modules`` would import ``inspect`` for it,
    7 ms of every start."""
    from bench import commands

    return sorted(
        name.removesuffix(".py")
        for folder in commands.__path__
        for name in os.listdir(folder)
        if name.endswith(".py") and not name.startswith("_")
    )


def _command_module(name: str) -> ModuleType:
    return importlib.import_module(f"bench.commands.{name}")


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The argument parser, one subparser per module of ``bench.commands``.

    With ``only`` naming a command, just that module is imported (the others may pull in
    numpy, python-control or zenoh, which is slow); ``--help`` imports them all.
    """
    parser = argparse.ArgumentParser(
        prog="hilbench",
        description=(
            "Hardware-in-the-loop bench for aircraft flight control: a real-time plant model, "
            "AHRS over CAN and MAVLink, an emulated redundant FCC, zenoh monitoring."
        ),
        epilog="Exit codes: 0 pass, 1 a verdict failed, 2 bad configuration or input.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    names = command_names()
    for name in [only] if only in names else names:
        module = _command_module(name)
        sub = subparsers.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(sub)
        sub.set_defaults(handler=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``hilbench`` console script."""
    arguments = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(only=arguments[0] if arguments else None)
    args = parser.parse_args(arguments)
    try:
        code: int = args.handler(args)
    except USER_INPUT_ERRORS as error:
        print(f"hilbench {args.command}: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except FileNotFoundError as error:
        print(f"hilbench {args.command}: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    return code


if __name__ == "__main__":
    sys.exit(main())
