"""``tetherdyn check SCENARIO``: validate a scenario and print it resolved, run nothing."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from ..scenario import load_scenario, sections
from ._common import add_scenario_argument


def register(sub) -> None:
    """Add the ``check`` subcommand."""
    p = sub.add_parser(
        "check",
        help="validate a scenario and print every key with its unit, defaults marked",
        description=(
            "Read and validate the scenario (as every command does) and print the "
            "resolved values of each section it gives and of the core sections: every key "
            "with its value and unit, marked '(default)' when the file does not give it "
            "('(preset)' for [system] values of the preset). Runs nothing, writes nothing; "
            "the exit status is 2 with one line naming the problem for an invalid "
            "scenario."
        ),
    )
    add_scenario_argument(p)
    p.add_argument("--all", action="store_true",
                   help="also the sections the scenario does not give (all defaults)")
    p.set_defaults(func=run)


_CORE = ("system", "deployment", "mesh", "integrator", "initial", "events", "output")


def fmt_value(x, unit: str) -> str:
    """A value as in TOML, with its unit."""
    if x is None:
        return "(not set)"
    if isinstance(x, bool):
        text = "true" if x else "false"
    elif isinstance(x, float):
        text = f"{x:.12g}" if math.isfinite(x) else str(x)
    elif isinstance(x, Path):
        text = f'"{x}"'
    elif isinstance(x, str):
        text = f'"{x}"'
    elif isinstance(x, tuple):
        text = "[" + ", ".join(f"{v:g}" for v in x) + "]"
    else:
        text = str(x)
    return text + (f" {unit}" if unit not in ("", "1") else "")


def describe(sc, *, everything: bool = False) -> str:
    """The resolved scenario, one key a line."""
    system = sc.build_system()
    dep = sc.build_deployment(system)
    lines = [f"{sc.source}: valid",
             f"deployment: {dep.description or dep.kind}, {dep.duration_s:.6g} s, "
             f"final length {sc.final_length_m():.6g} m"]
    preset_values = {"tether_mass_per_length_kg_m": system.tether_mass_per_length,
                     "aerostat_mass_kg": system.aerostat_mass, "buoyancy_n": system.buoyancy,
                     "radius_m": system.radius}
    for sec in sections():
        if not (everything or sec.name in sc or sec.name in _CORE):
            continue
        given = sc.given.get(sec.name, frozenset())
        vals = sc[sec.name]
        kind = vals.get(sec.discriminator) if sec.discriminator else None
        note = "" if sec.name in sc else "  (not in the file: defaults)"
        lines.append(f"[{sec.name}]{note}")
        width = max(len(f.name) for f in sec.fields)
        for f in sec.fields:
            if f.kinds and kind not in f.kinds:
                continue
            x = vals.get(f.name)
            if f.name in given:
                mark = ""
            elif sec.name == "system" and x is None and f.name in preset_values \
                    and sc["system"]["preset"] != "none":
                x, mark = preset_values[f.name], f"  (preset {sc['system']['preset']})"
            elif x is None:
                mark = ""
            else:
                mark = "  (default)"
            lines.append(f"  {f.name:{width}s} = {fmt_value(x, f.unit)}{mark}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Validate and print."""
    print(describe(load_scenario(args.scenario), everything=args.all))
    return 0
