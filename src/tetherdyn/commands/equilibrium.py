"""``tetherdyn equilibrium``: the deflected static equilibrium of the tether in wind."""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

from ..errors import InputError
from ..fem import Mesh, uniform_mesh
from ..integrate import kernel_name
from ..limits import MAX_TETHER_LENGTH_M, MAX_WIND_SPEED_M_S, check_statics
from ..progress import progress_bar
from ..results import write_netcdf
from ..scenario import load_scenario
from ..statics import Equilibrium, StaticsProblem, solve_equilibrium
from ..tethermodel import HorizontalWind
from ._common import (
    MODEL_SECTIONS,
    OUTPUT_RULE,
    add_mesh_option,
    add_output_option,
    add_quiet_option,
    add_scenario_argument,
    check_positive,
    check_range,
    one_line_warnings,
    output_folder,
    parse_quantity,
    print_written,
    scenario_name,
    scenario_text,
    writes_files,
)
from .plan import add_system_options, system_from_args

TOUCHDOWN_SEARCH = (1.25, 1.5, 2.0, 3.0, 4.0)
"""Length factors tried (in turn) to find where an airborne tether would touch down."""

SOLVE_KERNELS = kernel_name(None, fallback="numpy")
"""Kernels of the command's few solves: ``$TETHERDYN_KERNELS``, else ``"numpy"`` (a
handful of solves do not repay the compiled kernels' start-up: about 0.4 s and 100 MB
more for the command; the paths agree to round-off)."""


def register(sub) -> None:
    """Add the ``equilibrium`` subcommand."""
    p = sub.add_parser(
        "equilibrium",
        help="static equilibrium of the tether in wind: altitude, blow-by, winch angle "
             "and tension, touchdown",
        description=(
            "Solve the nonlinear static equilibrium of the elastic tether in a steady wind "
            "(finite elements, exact winch reaction) at one tether length, print the state "
            "in engineering units and write the shape (NetCDF) and its figure to the "
            "output folder. The scenario's [system], [atmosphere], [lift], [tether] and "
            "[wind] sections describe the problem; the mesh is [mesh] elements. Without a "
            "scenario: the paper's Table 1 aerostat (fixed buoyancy, constant air "
            "density, inextensible tether without drag, sphere C_D 0.2; the system "
            "options change it). Beyond touchdown the grounded state is reported (the "
            "airborne part at the touchdown length, the rest on the ground)."
        ),
        epilog=OUTPUT_RULE,
    )
    add_scenario_argument(p, nargs="?", help="scenario file or packaged scenario name "
                          "(default: the Table 1 aerostat)")
    p.add_argument("--length", metavar="L",
                   help="unstretched tether length (m, or with km: 9km); default: the "
                        "scenario's final deployment length")
    p.add_argument("--wind-speed", metavar="U",
                   help="uniform wind speed [m/s, km/h] from [wind] direction_deg (default "
                        "270, a westerly), instead of the scenario's wind profile")
    add_output_option(p, "SCENARIO_equilibrium.nc/.png (table1_equilibrium.* without "
                         "a scenario, whose default folder is ./tetherdyn-out/equilibrium/)")
    add_mesh_option(p)
    add_quiet_option(p, "no progress bar and nothing on stdout")
    add_system_options(p)
    p.set_defaults(func=writes_files(run, outputs=planned_outputs,
                                     uses=(*MODEL_SECTIONS, "wind")))


def planned_outputs(args: argparse.Namespace) -> list[Path]:
    """The files the run writes: ``SCENARIO_equilibrium.nc/.png`` (``table1_*`` in
    ``./tetherdyn-out/equilibrium/`` without a scenario)."""
    given = args.scenario is not None
    stem = scenario_name(args.scenario) if given else "table1"
    out = output_folder(args.out, stem if given else "equilibrium")
    return [out / f"{stem}_equilibrium.nc", out / f"{stem}_equilibrium.png"]


def problem_from_args(args: argparse.Namespace) -> tuple[StaticsProblem, str, float | None,
                                                        Mesh]:
    """``(problem, stem, default length or None, mesh)`` of the command's options
    (without ``--mesh``: the scenario's [mesh], or 50 uniform elements)."""
    speed = (None if args.wind_speed is None
             else parse_quantity(args.wind_speed, "m/s", "--wind-speed"))
    if speed is not None and not speed >= 0:
        raise InputError(f"--wind-speed must be non-negative, got {speed:g} m/s")
    if speed is not None:
        check_range("--wind-speed", speed, 0.0, MAX_WIND_SPEED_M_S, "m/s",
                    "the speed of sound at sea level (the drag models are incompressible)")
    system_opts = [o for o in ("tether_mass", "aerostat_mass", "system_buoyancy", "radius")
                   if getattr(args, o, None) is not None]
    if args.scenario is None:
        wind = None if not speed else HorizontalWind.uniform(speed)
        return (StaticsProblem.from_system(system_from_args(args), wind=wind), "table1", None,
                uniform_mesh(50))
    if system_opts:
        raise InputError(f"--{system_opts[0].replace('_', '-')}: the system options apply "
                         "without a scenario only (change [system] instead)")
    sc = load_scenario(args.scenario)
    problem = sc.build_statics(wind_speed_m_s=speed)
    return (problem, scenario_name(args.scenario), sc.final_length_m(),
            sc.build_discretization().mesh)


def check_net_lift(problem: StaticsProblem, source: str) -> None:
    """One line when the aerostat cannot even lift itself off the ground."""
    B, m_gas = problem.aerostat_state(0.0)
    net = float(B - (problem.aerostat.mass_kg + m_gas) * problem.gravity_m_s2)
    if net <= 0.0:
        raise InputError(f"{source}: no equilibrium at any length: the aerostat's net lift at "
                         f"the ground is {net / 1e3:.4g} kN ({problem.aerostat.lift.describe()}, "
                         f"aerostat {problem.aerostat.mass_kg:g} kg)")


def find_touchdown(problem: StaticsProblem, eq: Equilibrium, mesh) -> float | None:
    """Where an airborne tether would touch down (a few longer lengths are tried)."""
    if eq.touchdown:
        return eq.touchdown_length_m
    for factor in TOUCHDOWN_SEARCH:
        try:
            longer = solve_equilibrium(problem, factor * eq.length_m, mesh=mesh, initial=eq,
                                       kernels=SOLVE_KERNELS)
        except InputError:
            return None
        if longer.touchdown:
            return longer.touchdown_length_m
    return None


def describe(eq: Equilibrium, problem: StaticsProblem, *, stem: str,
             touchdown_at: float | None, wall_s: float) -> str:
    """The state in engineering units, one quantity a line."""
    wind = problem.wind.describe() if problem.wind is not None else "none"
    lines = [
        f"{stem}: equilibrium at L = {eq.length_m:.6g} m, {eq.n_elements} elements "
        f"({eq.method}) in {wall_s:.2g} s",
        f"wind:                {wind}",
        f"lift:                {problem.aerostat.lift.describe()}; "
        f"{problem.atmosphere.describe()}",
        f"altitude:            {eq.altitude_m / 1e3:.4f} km",
        f"blow-by:             {eq.blow_by_m:.1f} m",
        f"winch angle:         {eq.winch_angle_deg:.2f} deg from vertical "
        f"(elevation {eq.winch_elevation_deg:.2f} deg)",
        f"winch tension:       {eq.winch_tension_n / 1e3:.2f} kN "
        f"(vertical {eq.vertical_winch_n / 1e3:.2f} kN)",
        f"aerostat angle:      {eq.aerostat_angle_deg:.2f} deg from vertical",
        f"max tension:         {eq.max_tension_n / 1e3:.2f} kN",
    ]
    wl = problem.tether.working_load_n
    if wl is None:
        lines.append("working load:        not given ([tether] working_load_n)")
    else:
        margin = eq.working_load_margin
        state = "within" if margin >= 0 else "EXCEEDED"
        lines.append(f"working load:        {wl / 1e3:.2f} kN, margin {100 * margin:.1f} % "
                     f"({state})")
    if eq.touchdown:
        lines.append(f"touchdown:           yes, at L = {eq.touchdown_length_m:.1f} m "
                     f"({eq.length_m - eq.touchdown_length_m:.1f} m on the ground)")
    elif touchdown_at is not None:
        lines.append(f"touchdown:           no (it would touch down at L = "
                     f"{touchdown_at:.1f} m)")
    else:
        lines.append(f"touchdown:           no (none found up to L = "
                     f"{TOUCHDOWN_SEARCH[-1] * eq.length_m:.6g} m)")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Solve, print and write."""
    from ..plots import save_figure  # noqa: PLC0415 - imports matplotlib
    from ..windplots import equilibrium_figure  # noqa: PLC0415 - imports matplotlib
    check_positive("--mesh", args.mesh)
    with one_line_warnings():
        problem, stem, default_length, mesh = problem_from_args(args)
        if args.length is not None:
            length = parse_quantity(args.length, "m", "--length")
        elif default_length is not None:
            length = default_length
        else:
            raise InputError("--length is required without a scenario (e.g. --length 9km)")
        if not (math.isfinite(length) and length > 0):
            raise InputError(f"--length must be positive, got {length:g} m")
        check_range("--length", length, 0.0, MAX_TETHER_LENGTH_M, "m",
                    "the model's ground is flat and its gravity uniform (at 1000 km "
                    "the ground turns 9 degrees, gravity falls by a quarter)")
        if args.mesh is not None:
            mesh = uniform_mesh(args.mesh)
        start = time.perf_counter()
        check_net_lift(problem, str(args.scenario) if args.scenario else "Table 1 aerostat")
        solves = 1 + len(TOUCHDOWN_SEARCH)
        check_statics("equilibrium", n=mesh.n, solves=solves,
                      detail=f"up to {solves} solves (the length and the touchdown search) "
                             f"x {mesh.n} elements", option="--mesh")
        with progress_bar(description="equilibrium", quiet=args.quiet) as cb:
            eq = solve_equilibrium(problem, length, mesh=mesh, kernels=SOLVE_KERNELS)
            if cb is not None:
                cb(0.0, 0.5)
            touchdown_at = find_touchdown(problem, eq, mesh)
        wall = time.perf_counter() - start
    nc_path, png_path = planned_outputs(args)
    attrs = {"scenario": str(args.scenario) if args.scenario else "table1 (no scenario)",
             "wind": problem.wind.describe() if problem.wind is not None else "none",
             "lift": problem.aerostat.lift.describe(),
             "atmosphere": problem.atmosphere.describe(),
             "aerostat_drag": problem.aerostat.drag.describe(),
             "axial_stiffness_n": problem.tether.axial_stiffness_n,
             "working_load_n": problem.tether.working_load_n,
             "breaking_strength_n": problem.tether.breaking_strength_n,
             "touchdown_length_searched_m": touchdown_at, "wall_time_s": wall}
    if math.isinf(attrs["axial_stiffness_n"]):
        attrs["axial_stiffness_n"] = "inextensible"
    nc = write_netcdf(eq.to_dataset(attrs, scenario_text=scenario_text(args.scenario)),
                      nc_path)
    title = (f"{stem}: L = {eq.length_m:.6g} m" + (", touchdown" if eq.touchdown else ""))
    png = save_figure(equilibrium_figure(eq, title=title), png_path)
    if not args.quiet:
        print(describe(eq, problem, stem=stem, touchdown_at=touchdown_at, wall_s=wall))
        print_written(nc, png)
    return 0
