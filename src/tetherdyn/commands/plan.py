"""``tetherdyn plan``: maximum safe elevation and the lift a target elevation needs."""

from __future__ import annotations

import argparse
import re
from dataclasses import replace

from ..errors import InputError
from ..planning import describe_plan
from ..system import table1
from ._common import check_positive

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


def add_system_options(p: argparse.ArgumentParser) -> None:
    """Options describing the aerostat (default: the paper's Table 1)."""
    g = p.add_argument_group("system (default: the paper's Table 1 aerostat)")
    g.add_argument("--tether-mass", metavar="KG_M", help="tether mass per length [kg/m]")
    g.add_argument("--aerostat-mass", metavar="KG", help="aerostat mass [kg]")
    g.add_argument("--system-buoyancy", metavar="F_B", help="buoyancy [N, kN]")
    g.add_argument("--radius", metavar="M", help="aerostat radius [m]")


def system_from_args(args: argparse.Namespace):
    """The :class:`~tetherdyn.system.System` of the options."""
    s = table1()
    changes = {}
    for opt, field, unit in (("tether_mass", "tether_mass_per_length", "kg/m"),
                             ("aerostat_mass", "aerostat_mass", "kg"),
                             ("system_buoyancy", "buoyancy", "N"), ("radius", "radius", "m")):
        val = getattr(args, opt, None)
        if val is not None:
            changes[field] = parse_quantity(val, unit, "--" + opt.replace("_", "-"))
    return replace(s, **changes) if changes else s


def register(sub) -> None:
    """Add the ``plan`` subcommand."""
    p = sub.add_parser(
        "plan",
        help="maximum safe elevation at a rate, and the buoyancy a target elevation needs",
        description=(
            "Lift planning from the quasi-static divergence limit: the maximum safe "
            "elevation of the aerostat at the given pay-out rate (and acceleration), the "
            "margin to the target elevation, and the buoyancy that makes the target safe."
        ),
    )
    p.add_argument("--target-elevation", required=True, metavar="H",
                   help="target elevation (m, or with km: 12km)")
    p.add_argument("--rate", required=True, metavar="V", help="pay-out rate [m/s]")
    p.add_argument("--acceleration", default="0", metavar="A",
                   help="pay-out acceleration [m/s^2] (default 0)")
    p.add_argument("--elements", type=int, default=50, metavar="N",
                   help="elements of the FE model reported beside the continuum (default 50)")
    add_system_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print the plan."""
    check_positive("--elements", args.elements)
    print(describe_plan(system_from_args(args),
                        parse_quantity(args.target_elevation, "m", "--target-elevation"),
                        parse_quantity(args.rate, "m/s", "--rate"),
                        parse_quantity(args.acceleration, "m/s^2", "--acceleration"),
                        elements=args.elements))
    return 0
