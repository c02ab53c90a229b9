"""The ``tetherdyn`` command line.

Every error a user can cause (bad scenario, bad option, missing file) prints one line to
stderr and exits with status 2; no traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from . import __version__
from .errors import TetherdynError

# One entry per subcommand module in tetherdyn.commands (each defines register()).
COMMANDS: list[str] = [
    "simulate",
    "demo",
    "reproduce",
    "report",
    "rom",
    "sweep",
    "case_study",
    "chart",
    "plan",
    "stability",
    "equilibrium",
    "envelope",
]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered subcommand."""
    parser = argparse.ArgumentParser(
        prog="tetherdyn",
        description="Dynamics and deployment stability of tethered aerostats.",
    )
    parser.add_argument("--version", action="version", version=f"tetherdyn {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"tetherdyn.commands.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args.func(args) or 0)
    except TetherdynError as exc:
        print(f"tetherdyn: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"tetherdyn: error: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "),
              file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("tetherdyn: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
