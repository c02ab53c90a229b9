"""``tetherdyn plan``: maximum safe elevation and the lift a target elevation needs."""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from ..errors import InputError
from ..planning import describe_plan
from ..system import table1
from ._common import (
    MODEL_SECTIONS,
    add_budget_options,
    add_scenario_argument,
    check_positive,
    check_range,
    parse_quantity,
    within_budget,
)

SYSTEM_OPTIONS = (
    # option, System field, unit of the option, scenario key
    ("tether_mass", "tether_mass_per_length", "kg/m", "tether_mass_per_length_kg_m"),
    ("aerostat_mass", "aerostat_mass", "kg", "aerostat_mass_kg"),
    ("system_buoyancy", "buoyancy", "N", "buoyancy_n"),
    ("radius", "radius", "m", "radius_m"),
)
"""The system options and the :class:`~tetherdyn.system.System` field each sets."""


def fmt_quantity(x: float, unit: str) -> str:
    """Engineering spelling: ``300 kN``, ``7 km``, ``15000 kg``, ``3.75 kg/m``."""
    if unit == "N" and abs(x) >= 1e3:
        return f"{x / 1e3:.6g} kN" if abs(x) < 1e6 else f"{x / 1e6:.6g} MN"
    if unit == "m" and abs(x) >= 1e3:
        return f"{x / 1e3:.6g} km"
    return f"{x:.6g} {unit}".rstrip()


def add_system_options(p: argparse.ArgumentParser) -> None:
    """Options describing the aerostat (default: the paper's Table 1, or the scenario's)."""
    t = table1()
    g = p.add_argument_group("system (default: the scenario's [system], else the paper's "
                             "Table 1 aerostat)")
    g.add_argument("--tether-mass", metavar="KG_M",
                   help=f"tether mass per length [kg/m] (default {t.tether_mass_per_length:g})")
    g.add_argument("--aerostat-mass", metavar="KG",
                   help=f"aerostat mass [kg, t] (default {t.aerostat_mass:g})")
    g.add_argument("--system-buoyancy", metavar="F_B",
                   help=f"buoyancy [N, kN] (default {t.buoyancy / 1e3:g} kN)")
    g.add_argument("--radius", metavar="M", help=f"aerostat radius [m] (default {t.radius:g})")


def system_and_sources(args: argparse.Namespace, scenario=None):
    """``(system, lines)``: the :class:`~tetherdyn.system.System` of the scenario (or
    Table 1) with the system options applied, and one line per value saying where it
    came from (``aerostat_mass_kg = 15000 kg (default: paper Table 1)``)."""
    if scenario is None:
        s, given, preset = table1(), frozenset(), "table1"
    else:
        s, given = scenario.build_system(), scenario.given.get("system", frozenset())
        preset = scenario["system"]["preset"]
    changes, lines = {}, []
    for opt, field, unit, key in SYSTEM_OPTIONS:
        text = getattr(args, opt, None)
        if text is not None:
            changes[field] = parse_quantity(text, unit, "--" + opt.replace("_", "-"))
            where = "--" + opt.replace("_", "-")
        elif scenario is None:
            where = "default: paper Table 1"
        elif key in given:
            where = f"scenario [system] {key}"
        else:
            where = f"default: [system] preset {preset!r}"
        value = changes.get(field, getattr(s, field))
        lines.append(f"{key} = {fmt_quantity(value, unit)} ({where})")
    if scenario is None:
        lines.append(f"gravity_m_s2 = {s.gravity:g} m/s^2 (default)")
    else:
        where = ("scenario [system]" if "gravity_m_s2" in given else "default")
        lines.append(f"gravity_m_s2 = {s.gravity:g} m/s^2 ({where})")
        lift, wind = scenario["lift"]["model"], None
        if "lift" in scenario and lift != "fixed":
            lines.append(f"lift: [lift] {lift} ({scenario.build_lift(s).describe()}): the "
                         "quasi-static limit uses the fixed buoyancy above (its lift at the "
                         "launch)")
        if "wind" in scenario:
            w = scenario.build_statics_wind()
            wind = w.describe() if w is not None else "none"
            lines.append(f"wind: {wind}: not in the quasi-static limit (the limit is the "
                         "vertical tether's); see tetherdyn case-study SCENARIO for the "
                         "response in this wind")
    system = replace(s, **changes) if changes else s
    return system, lines


def system_from_args(args: argparse.Namespace):
    """The :class:`~tetherdyn.system.System` of the options (Table 1 otherwise)."""
    return system_and_sources(args)[0]


def scenario_rate_and_length(scenario) -> tuple[float, float]:
    """``(largest rate [m/s], final length [m])`` of the scenario's deployment; a
    deployment that never pays out is refused with one line."""
    dep = scenario.build_deployment()
    t0, t1 = dep.horizon_s
    _, v, _ = dep.state_si(np.linspace(t0, t1, 4001))
    vmax = float(np.max(v))
    if not vmax > 0:
        raise InputError(f"{scenario.source}: the deployment never pays the tether out "
                         f"(rate {vmax:g} m/s at most): a reel-in has no safe ceiling to "
                         "plan; give --rate")
    return vmax, scenario.final_length_m()


def register(sub) -> None:
    """Add the ``plan`` subcommand."""
    p = sub.add_parser(
        "plan",
        help="maximum safe elevation at a rate, and the buoyancy a target elevation needs",
        description=(
            "Lift planning from the quasi-static divergence limit: the maximum safe "
            "elevation of the aerostat at the given pay-out rate (and acceleration), the "
            "margin to the target elevation, and the buoyancy that makes the target safe. "
            "The system is the scenario's (or the paper's Table 1 aerostat), the target "
            "and rate default to the scenario's final length and largest pay-out rate; "
            "every value used is printed with where it came from. Writes no file."
        ),
    )
    add_scenario_argument(p, nargs="?", help="scenario file or packaged scenario name "
                          "(its system, deployment, lift and wind; default: none)")
    p.add_argument("--target-elevation", metavar="H",
                   help="target elevation (m, or with km: 12km); default: the scenario's "
                        "final length (required without a scenario)")
    p.add_argument("--rate", metavar="V",
                   help="pay-out rate [m/s, km/h] (> 0); default: the scenario's largest "
                        "(required without a scenario)")
    p.add_argument("--acceleration", default="0", metavar="A",
                   help="pay-out acceleration [m/s^2] (default 0; a negative value as "
                        "-0.01m/s^2 or --acceleration=-0.01m/s^2)")
    p.add_argument("--elements", type=int, default=None, metavar="N",
                   help="elements of the FE model reported beside the continuum (default: "
                        "the scenario's [mesh] elements, else 50)")
    add_system_options(p)
    add_budget_options(p)
    p.set_defaults(func=within_budget(run, uses=(*MODEL_SECTIONS, "wind")))


def run(args: argparse.Namespace) -> int:
    """Print the plan."""
    sc = None
    if args.scenario is not None:  # the scenario reader loads the whole model
        from ..scenario import load_scenario  # noqa: PLC0415 - heavy, loaded when used

        sc = load_scenario(args.scenario)
    system, lines = system_and_sources(args, sc)
    rate = length = None
    if sc is not None and (args.rate is None or args.target_elevation is None):
        rate, length = scenario_rate_and_length(sc)
    if args.target_elevation is not None:
        length, where = (parse_quantity(args.target_elevation, "m", "--target-elevation"),
                         "--target-elevation")
    elif length is None:
        raise InputError("--target-elevation is required without a scenario (e.g. "
                         "--target-elevation 12km)")
    else:
        where = "scenario's final length"
    from ..limits import ATMOSPHERE_TOP_M  # noqa: PLC0415 - on demand
    check_range(where if where.startswith("--") else "the scenario's final length", length,
                0.0, ATMOSPHERE_TOP_M, "m", "the top of the standard atmosphere "
                "(tetherdyn.atmosphere, ISA to 81 km): no air above it to lift an aerostat")
    lines.append(f"target elevation = {fmt_quantity(length, 'm')} ({where})")
    if args.rate is not None:
        rate, where = parse_quantity(args.rate, "m/s", "--rate"), "--rate"
        if not rate > 0:
            raise InputError(f"--rate must be a positive pay-out rate, got {rate:g} m/s "
                             "(a reel-in empties the tether before any divergence: there is "
                             "no safe ceiling to plan)")
    elif rate is None:
        raise InputError("--rate is required without a scenario (e.g. --rate 1.2)")
    else:
        where = "scenario's largest pay-out rate"
    lines.append(f"rate = {rate:.6g} m/s ({where})")
    acc = parse_quantity(args.acceleration, "m/s^2", "--acceleration")
    lines.append(f"acceleration = {acc:g} m/s^2 "
                 f"({'--acceleration' if args.acceleration != '0' else 'default'})")
    if args.elements is not None:
        elements, where = args.elements, "--elements"
    elif sc is not None and "elements" in sc.given.get("mesh", frozenset()):
        elements, where = int(sc["mesh"]["elements"]), "scenario [mesh]"
    else:
        elements, where = 50, "default"
    check_positive("--elements", elements)
    lines.append(f"elements = {elements} ({where})")
    print("inputs:\n" + "\n".join("  " + x for x in lines))
    print(describe_plan(system, length, rate, acc, elements=elements))
    return 0
