"""Options and checks shared by several subcommands (one spelling, one message)."""

from __future__ import annotations

import argparse
import contextlib
import math
import re
import sys
import warnings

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


_UNITS = {
    "m": {"m": 1.0, "km": 1e3},
    "N": {"N": 1.0, "kN": 1e3, "MN": 1e6},
    "m/s": {"m/s": 1.0, "km/h": 1 / 3.6},
    "m/s^2": {"m/s^2": 1.0, "m/s2": 1.0},
    "kg": {"kg": 1.0, "t": 1e3},
    "kg/m": {"kg/m": 1.0},
}


def parse_quantity(text: str, unit: str, option: str) -> float:
    """``"12km"`` -> 12000.0 (SI ``unit``); a bare number is taken in ``unit``."""
    m = re.fullmatch(r"\s*([-+]?[0-9.]+(?:[eE][-+]?[0-9]+)?)\s*([A-Za-z/^0-9]*)\s*", str(text))
    if not m:
        raise InputError(f"{option}: cannot read {text!r} as a number with a unit")
    try:
        x = float(m.group(1))
    except ValueError:
        raise InputError(f"{option}: cannot read {text!r} as a number") from None
    suffix = m.group(2)
    if not suffix:
        return x
    table = _UNITS.get(unit, {unit: 1.0})
    if suffix not in table:
        raise InputError(f"{option}: unit {suffix!r} not understood; use one of "
                         + ", ".join(table))
    return x * table[suffix]


def parse_quantities(items: list[str], unit: str, option: str) -> list[float]:
    """Values in SI ``unit`` from ``items``: quantities (``"9km"``) or ranges
    ``START:STOP:STEP`` (``"1km:9km:500m"``, both ends included when on the step)."""
    out: list[float] = []
    for item in items:
        for text in str(item).replace(",", " ").split():
            parts = text.split(":")
            if len(parts) == 1:
                out.append(parse_quantity(text, unit, option))
                continue
            if len(parts) != 3:
                raise InputError(f"{option}: {text!r} is neither a value nor "
                                 "START:STOP:STEP")
            a, b, step = (parse_quantity(x, unit, option) for x in parts)
            if step <= 0 or b < a:
                raise InputError(f"{option}: range {text!r} needs START <= STOP and STEP > 0")
            count = int(math.floor((b - a) / step * (1 + 1e-12))) + 1
            out.extend(a + step * k for k in range(count))
    if not out:
        raise InputError(f"{option}: no values given")
    return out


@contextlib.contextmanager
def one_line_warnings():
    """Show warnings of the numerics as ``tetherdyn: warning: ...`` lines (once each)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield
    seen = set()
    for w in caught:
        msg = str(w.message)
        if msg not in seen:
            seen.add(msg)
            print(f"tetherdyn: warning: {msg}", file=sys.stderr)
