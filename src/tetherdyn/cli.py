"""The ``tetherdyn`` command line.

Every error a user can cause (bad scenario, bad option, missing file) prints one line to
stderr and exits with status 2; no traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from . import __version__
from .commands._common import OUTPUT_RULE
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
    "ensemble",
    "scenarios",
    "check",
]


def _named_command(argv: list[str]) -> str | None:
    """The command module that ``argv`` runs (only it need be loaded): ``""`` for none
    (``--version``), None when every command is needed (help, no or an unknown command)."""
    for arg in argv:
        if arg in ("-h", "--help"):
            return None
        if arg == "--version":
            return ""
        if not arg.startswith("-"):
            name = arg.replace("-", "_")  # module case_study registers `case-study`
            return name if name in COMMANDS else None
    return None


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The argument parser with every registered subcommand; given the command line
    ``argv``, with only the one it runs (each command module loads its own dependencies)."""
    parser = argparse.ArgumentParser(
        prog="tetherdyn",
        description="Dynamics and deployment stability of tethered aerostats.",
        epilog=OUTPUT_RULE,
    )
    parser.add_argument("--version", action="version", version=f"tetherdyn {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    wanted = None if argv is None else _named_command(argv)
    for name in COMMANDS if wanted is None else [wanted] if wanted else []:
        importlib.import_module(f"tetherdyn.commands.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(argv)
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
