"""``tetherdyn chart``: deployment charts (paper Fig. 10) to CSV, NetCDF and PNG."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from ..charts import deployment_chart, write_chart_csv
from ..errors import InputError
from ..results import write_netcdf
from ._common import add_quiet_option, check_positive
from .plan import add_system_options, parse_quantity, system_from_args


def register(sub) -> None:
    """Add the ``chart`` subcommand."""
    p = sub.add_parser(
        "chart",
        help="deployment charts: critical time and maximum safe elevation vs rate",
        description=(
            "Stability boundary t*(v) and maximum safe elevation h*(v) of constant-rate "
            "ascents for several buoyancies, from the finite-element model and the "
            "continuum closed form (paper Fig. 10). Writes chart.csv, chart.nc, chart.png."
        ),
    )
    add_system_options(p)
    p.add_argument("--buoyancy", nargs="+", default=["400kN", "500kN", "600kN", "700kN"],
                   metavar="F_B", help="buoyancies, N or with kN/MN (default 400..700 kN)")
    p.add_argument("--rate-min", default="0.1", metavar="V", help="smallest rate [m/s]")
    p.add_argument("--rate-max", default="60", metavar="V", help="largest rate [m/s]")
    p.add_argument("--rates", type=int, default=100, metavar="N", help="number of rates")
    p.add_argument("--elements", type=int, default=50, metavar="N", help="FE elements")
    p.add_argument("-o", "--output-dir", type=Path, default=Path("tetherdyn-out"),
                   metavar="DIR", help="output folder (default tetherdyn-out)")
    add_quiet_option(p, "no summary")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Compute and write the chart."""
    from ..plots import chart_figure, save_figure  # noqa: PLC0415 - imports matplotlib
    system = system_from_args(args)
    b = [parse_quantity(x, "N", "--buoyancy") for x in args.buoyancy]
    vmin = parse_quantity(args.rate_min, "m/s", "--rate-min")
    vmax = parse_quantity(args.rate_max, "m/s", "--rate-max")
    check_positive("--rates", args.rates)
    check_positive("--elements", args.elements)
    if not 0 < vmin <= vmax:
        raise InputError(f"need 0 < --rate-min <= --rate-max, got {vmin:g} and {vmax:g} m/s")
    start = time.perf_counter()
    ds = deployment_chart(system, np.linspace(vmin, vmax, args.rates), b, args.elements)
    wall = time.perf_counter() - start
    ds.attrs["wall_time_s"] = wall
    out = Path(args.output_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = [write_chart_csv(ds, out / "chart.csv"), write_netcdf(ds, out / "chart.nc"),
             save_figure(chart_figure(ds), out / "chart.png")]
    if not args.quiet:
        print(f"deployment chart: {len(b)} buoyancies x {args.rates} rates, "
              f"{args.elements} elements, computed in {wall:.3g} s")
        for i, fb in enumerate(ds["buoyancy"].values):
            h = ds["continuum_elevation"].values[i]
            print(f"  F_b = {fb / 1e3:g} kN: safe elevation {h[0]:.6g} m at {vmin:g} m/s, "
                  f"{h[-1]:.6g} m at {vmax:g} m/s (continuum)")
        for f in files:
            print(f"wrote {f}")
    return 0
