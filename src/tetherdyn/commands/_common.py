"""Options and checks shared by several subcommands (one spelling, one message)."""

from __future__ import annotations

import argparse

from ..errors import InputError


def add_mesh_option(p: argparse.ArgumentParser) -> None:
    """``--mesh N``: number of finite elements, overriding the scenario's."""
    p.add_argument("--mesh", type=int, default=None, metavar="N",
                   help="number of finite elements instead of the scenario's")


def add_quiet_option(p: argparse.ArgumentParser, what: str = "no progress bar, no summary"):
    """``--quiet`` / ``-q`` (also spelt ``--no-progress``)."""
    p.add_argument("--quiet", "-q", "--no-progress", dest="quiet", action="store_true",
                   help=what)


def check_positive(option: str, value: int | None) -> None:
    """Raise a one-line :class:`InputError` unless ``value`` is None or >= 1."""
    if value is not None and value < 1:
        raise InputError(f"{option} must be a positive integer, got {value}")
