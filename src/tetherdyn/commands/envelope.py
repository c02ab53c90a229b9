"""``tetherdyn envelope``: operating envelope over wind speeds and tether lengths."""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..limits import MAX_TETHER_LENGTH_M, MAX_WIND_SPEED_M_S
from ..operating import LIMITS, operating_envelope, write_envelope
from ..progress import progress_bar
from ..scenario import envelope_lengths, load_scenario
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
    parse_quantities,
    print_written,
    scenario_name,
    scenario_text,
    writes_files,
)


def register(sub) -> None:
    """Add the ``envelope`` subcommand."""
    p = sub.add_parser(
        "envelope",
        help="operating envelope: equilibria over wind speeds and tether lengths, the "
             "first limit met",
        description=(
            "Solve the static equilibrium of the scenario over a grid of wind speeds and "
            "tether lengths ([envelope] section, or the options below), find per wind "
            "speed the highest altitude within the limits and the first limit met with "
            "increasing length (touchdown, working load, minimum elevation, lift "
            "exhausted), and write the table (CSV and NetCDF) and its figure to the "
            "output folder."
        ),
        epilog=OUTPUT_RULE,
    )
    add_scenario_argument(p)
    p.add_argument("--wind-speeds", nargs="+", metavar="U",
                   help="wind speeds [m/s, km/h]: values or START:STOP:STEP (0:25:5); "
                        "default [envelope] wind_speeds_m_s")
    p.add_argument("--lengths", nargs="+", metavar="L",
                   help="increasing tether lengths (m, km): values or START:STOP:STEP "
                        "(1km:9km:500m); default [envelope] lengths_m")
    add_output_option(p, "SCENARIO_envelope.csv/.nc/.png")
    add_mesh_option(p)
    add_quiet_option(p, "no progress bar and nothing on stdout")
    p.set_defaults(func=writes_files(run, outputs=planned_outputs,
                                     uses=(*MODEL_SECTIONS, "wind", "envelope")))


def planned_outputs(args: argparse.Namespace) -> list[Path]:
    """The files the run writes: ``SCENARIO_envelope.csv/.nc/.png``."""
    stem = scenario_name(args.scenario)
    out = output_folder(args.out, stem)
    return [out / f"{stem}_envelope{suffix}" for suffix in (".csv", ".nc", ".png")]


def limit_runs(ds, i: int) -> str:
    """The limits met at wind speed ``i`` along the lengths, as runs ("ok 5000-7000 m")."""
    L = ds["length"].values
    codes = ds["limit"].values[i]
    runs: list[str] = []
    j = 0
    while j < L.size:
        k = j
        while k + 1 < L.size and codes[k + 1] == codes[j]:
            k += 1
        name = "ok" if codes[j] == 0 else LIMITS[codes[j]]
        span = f"{L[j]:g} m" if k == j else f"{L[j]:g}-{L[k]:g} m"
        runs.append(f"{name} {span}")
        j = k + 1
    return ", ".join(runs)


def summary_lines(ds) -> list[str]:
    """Per wind speed: highest altitude within limits, first limit, the limits by length."""
    ref = ds["wind_speed"].attrs.get("long_name", "wind speed")
    lines = [f"{ref} [m/s]:  highest altitude within limits;  first limit;  "
             "limits along the lengths"]
    for i, u in enumerate(ds["wind_speed"].values):
        alt = float(ds["max_altitude_m"].values[i])
        code = int(ds["first_limit"].values[i])
        at = float(ds["first_limit_length_m"].values[i])
        alt_s = "none" if math.isnan(alt) else f"{alt / 1e3:.3f} km"
        lim_s = "none in the grid" if code == 0 else f"{LIMITS[code]} at {at:g} m"
        lines.append(f"{u:6g} m/s:  {alt_s};  {lim_s};  {limit_runs(ds, i)}")
    return lines


def run(args: argparse.Namespace) -> int:
    """Compute the envelope and write its files."""
    from ..plots import save_figure  # noqa: PLC0415 - imports matplotlib
    from ..windplots import envelope_figure  # noqa: PLC0415 - imports matplotlib
    check_positive("--mesh", args.mesh)
    sc = load_scenario(args.scenario)
    env = sc["envelope"]
    speeds = (np.asarray(parse_quantities(args.wind_speeds, "m/s", "--wind-speeds"))
              if args.wind_speeds else np.asarray(env["wind_speeds_m_s"], dtype=float))
    if np.any(speeds < 0):
        raise InputError("--wind-speeds must be non-negative")
    check_range("--wind-speeds", speeds, 0.0, MAX_WIND_SPEED_M_S, "m/s",
                "the speed of sound at sea level (the drag models are incompressible)")
    lengths = (np.asarray(parse_quantities(args.lengths, "m", "--lengths"))
               if args.lengths else envelope_lengths(sc))
    if lengths[0] <= 0 or np.any(np.diff(lengths) <= 0):
        raise InputError("--lengths must be positive and strictly increasing")
    check_range("--lengths", lengths, 0.0, MAX_TETHER_LENGTH_M, "m",
                "the model's ground is flat and its gravity uniform (at 1000 km "
                "the ground turns 9 degrees, gravity falls by a quarter)")
    problem = sc.build_statics()
    profile = None
    if env["wind"] == "profile":
        profile = sc.build_statics_wind()
        if profile is None:
            raise InputError(f"{sc.source}: envelope.wind = \"profile\" needs a [wind] "
                             "profile (profile = \"none\")")
    elements = args.mesh if args.mesh is not None else env["elements"]
    stem = scenario_name(args.scenario)
    start = time.perf_counter()
    with one_line_warnings(), progress_bar(description="envelope", quiet=args.quiet) as cb:
        ds = operating_envelope(problem, speeds, lengths, profile=profile,
                                reference_altitude_m=env["reference_altitude_m"],
                                direction_deg=sc["wind"]["direction_deg"], mesh=elements,
                                min_elevation_deg=env["min_elevation_deg"], callback=cb,
                                scenario_text=scenario_text(sc))
    wall = time.perf_counter() - start
    ds.attrs.update(scenario=str(args.scenario), wall_time_s=wall)
    csv_path, nc_path, png_path = planned_outputs(args)
    files = [write_envelope(ds, csv_path), write_envelope(ds, nc_path),
             save_figure(envelope_figure(ds, title=f"{stem}: operating envelope"), png_path)]
    if not args.quiet:
        wl = problem.tether.working_load_n
        print(f"{stem}: envelope of {speeds.size} wind speeds x {lengths.size} lengths "
              f"({lengths[0]:g}..{lengths[-1]:g} m), {elements} elements, in {wall:.2f} s")
        wind = (ds.attrs["wind"] if profile is not None else
                f"uniform, from {sc['wind']['direction_deg']:g} deg (meteorological)")
        print(f"wind: {wind}; working load "
              + ("not given" if wl is None else f"{wl / 1e3:g} kN")
              + f"; min elevation {env['min_elevation_deg']:g} deg")
        print("\n".join(summary_lines(ds)))
        print_written(*files)
    return 0
