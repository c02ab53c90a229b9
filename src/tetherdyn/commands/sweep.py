"""``tetherdyn sweep``: resonance sweep of a scenario (paper Figs. 14-15)."""

from __future__ import annotations

import argparse
import gc
import time
from pathlib import Path

import numpy as np

from ..progress import progress_bar
from ..results import write_netcdf
from ..scenario import load_scenario, sweep_from_scenario
from ._common import (
    MODEL_SECTIONS,
    OUTPUT_RULE,
    RUN_SECTIONS,
    add_mesh_option,
    add_output_option,
    add_quiet_option,
    add_scenario_argument,
    check_positive,
    output_folder,
    print_written,
    scenario_name,
    scenario_text,
    writes_files,
)


def register(sub) -> None:
    """Add the ``sweep`` subcommand."""
    p = sub.add_parser(
        "sweep",
        help="tip response to harmonic gusts at many frequencies over a deployment",
        description=(
            "Run the scenario's deployment under uniform gusts at every frequency of its "
            "[sweep] section (all advanced together in one integration), and write the "
            "tip-response envelope surface (time x frequency), the natural frequencies and "
            "the resonance times to NetCDF, with the four-panel figure."
        ),
        epilog=OUTPUT_RULE,
    )
    add_scenario_argument(p)
    add_output_option(p, "SCENARIO_sweep.nc and SCENARIO_sweep.png")
    add_mesh_option(p)
    p.add_argument("--one-by-one", action="store_true",
                   help="integrate the frequencies one after another (for comparison)")
    add_quiet_option(p)
    p.set_defaults(func=writes_files(run, outputs=planned_outputs,
                                     uses=(*MODEL_SECTIONS, *RUN_SECTIONS, "sweep", "wind")))


def planned_outputs(args: argparse.Namespace) -> list[Path]:
    """The files the run writes: ``SCENARIO_sweep.nc`` and ``SCENARIO_sweep.png``."""
    name = scenario_name(args.scenario)
    out = output_folder(args.out, name)
    return [out / f"{name}_sweep.nc", out / f"{name}_sweep.png"]


def run(args: argparse.Namespace) -> int:
    """Run the sweep and write its files."""
    from ..plots import save_figure, sweep_figure  # noqa: PLC0415 - imports matplotlib
    check_positive("--mesh", args.mesh)
    sc = load_scenario(args.scenario)
    start = time.perf_counter()
    with progress_bar(description="sweep", quiet=args.quiet) as cb:
        res = sweep_from_scenario(sc, mesh=args.mesh, batched=not args.one_by_one,
                                  callback=cb)
    wall = time.perf_counter() - start
    name = scenario_name(args.scenario)
    nc_path, png_path = planned_outputs(args)
    # The figure first, freed before the NetCDF write loads its libraries: the peak
    # memory is then the larger of the two, not their sum (docs/performance.md).
    png = save_figure(sweep_figure(res, highlight=sc["sweep"]["highlight_nondim"],
                                   title=name), png_path)
    gc.collect()
    ds = res.to_dataset(scenario_text=scenario_text(args.scenario))
    ds.attrs["wall_time_s"] = wall
    nc = write_netcdf(ds, nc_path)
    if not args.quiet:
        s = res.deployment.system
        peak = ds["peak_envelope_m"].values
        j = int(np.nanargmax(peak)) if np.any(np.isfinite(peak)) else 0
        print(f"sweep of {res.frequencies_nondim.size} gust frequencies "
              f"({res.frequencies_nondim.min():.4g}..{res.frequencies_nondim.max():.4g} w L0/c, "
              f"{s.frequency_to_si(res.frequencies_nondim.min()):.4g}.."
              f"{s.frequency_to_si(res.frequencies_nondim.max()):.4g} rad/s) in {wall:.2f} s")
        print(f"largest response: {peak[j]:.4g} m at w L0/c = {res.frequencies_nondim[j]:.4g} "
              f"(first resonance t* = {ds['resonance_time_s'].values[j, 0]:.4g} s)")
        if res.warning:
            print(res.warning)
        print_written(nc, png)
    return 0
