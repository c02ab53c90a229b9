"""``tetherdyn plan``: maximum safe elevation and the lift a target elevation needs."""

from __future__ import annotations

import argparse
from dataclasses import replace

from ..planning import describe_plan
from ..system import table1
from ._common import check_positive, parse_quantity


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
