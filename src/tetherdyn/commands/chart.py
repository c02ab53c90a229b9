"""``tetherdyn chart``: deployment charts (paper Fig. 10) to CSV, NetCDF and PNG."""

from __future__ import annotations

import argparse
import time

import numpy as np

from ..charts import deployment_chart, write_chart_csv
from ..errors import InputError
from ..results import write_netcdf
from ._common import (
    OUTPUT_RULE,
    add_output_option,
    add_quiet_option,
    add_scenario_argument,
    check_positive,
    output_folder,
    print_written,
    scenario_name,
    writes_files,
)
from .plan import add_system_options, fmt_quantity, parse_quantity, system_and_sources


def register(sub) -> None:
    """Add the ``chart`` subcommand."""
    p = sub.add_parser(
        "chart",
        help="deployment charts: critical time and maximum safe elevation vs rate",
        description=(
            "Stability boundary t*(v) and maximum safe elevation h*(v) of constant-rate "
            "ascents for several buoyancies, from the finite-element model and the "
            "continuum closed form (paper Fig. 10). The system is the scenario's (or the "
            "paper's Table 1 aerostat); buoyancies, rates and elements default to the "
            "scenario's [stability] chart keys and [mesh] when it gives them (else its "
            "own buoyancy), and every value used is printed with where it came from."
        ),
        epilog=OUTPUT_RULE,
    )
    add_scenario_argument(p, nargs="?", help="scenario file or packaged scenario name "
                          "(its system, lift and chart keys; default: none)")
    add_system_options(p)
    p.add_argument("--buoyancy", nargs="+", default=None, metavar="F_B",
                   help="buoyancies, N or with kN/MN (default: 400 500 600 700 kN; with a "
                        "scenario its [stability] buoyancies_n, else its buoyancy)")
    p.add_argument("--rate-min", default=None, metavar="V",
                   help=f"smallest rate [m/s] (default {DEFAULTS['rate_min']:g})")
    p.add_argument("--rate-max", default=None, metavar="V",
                   help=f"largest rate [m/s] (default {DEFAULTS['rate_max']:g})")
    p.add_argument("--rates", type=int, default=None, metavar="N",
                   help=f"number of rates (default {DEFAULTS['rates']})")
    p.add_argument("--elements", type=int, default=None, metavar="N",
                   help=f"FE elements (default {DEFAULTS['elements']}, or the scenario's "
                        "[mesh] elements)")
    add_output_option(p, "chart.csv, chart.nc, chart.png", default="chart")
    add_quiet_option(p, "no summary")
    p.set_defaults(func=writes_files(run))


DEFAULTS = {"buoyancy": (400e3, 500e3, 600e3, 700e3), "rate_min": 0.1, "rate_max": 60.0,
            "rates": 100, "elements": 50}
"""The chart's values without a scenario (and without options)."""


def chart_inputs(args: argparse.Namespace, sc) -> tuple[dict, list[str]]:
    """The chart's buoyancies, rates and elements with one line per value saying
    where it came from."""
    given = sc.given.get("stability", frozenset()) if sc is not None else frozenset()
    mesh_given = sc.given.get("mesh", frozenset()) if sc is not None else frozenset()
    st = sc["stability"] if sc is not None else {}
    vals, lines = {}, []

    def pick(name, opt, key, unit, convert):
        text = getattr(args, name)
        if text is not None:
            return convert(text), "--" + opt
        if key in given:
            return st[key], f"scenario [stability] {key}"
        return DEFAULTS[name], "default"

    b, where = pick("buoyancy", "buoyancy", "buoyancies_n", "N",
                    lambda xs: [parse_quantity(x, "N", "--buoyancy") for x in xs])
    if where == "default" and sc is not None:
        b, where = [sc.build_system().buoyancy], "the scenario's buoyancy"
    if args.system_buoyancy is not None and args.buoyancy is None:
        b, where = [parse_quantity(args.system_buoyancy, "N", "--system-buoyancy")], \
            "--system-buoyancy"
    vals["buoyancy"] = list(b)
    lines.append(f"buoyancies = {', '.join(fmt_quantity(x, 'N') for x in b)} ({where})")
    for name, opt, key, unit in (("rate_min", "rate-min", "rate_min_m_s", "m/s"),
                                 ("rate_max", "rate-max", "rate_max_m_s", "m/s")):
        x, where = pick(name, opt, key, unit, lambda t, o=opt: parse_quantity(t, "m/s", "--" + o))
        vals[name] = float(x)
        lines.append(f"{name.replace('_', ' ')} = {x:g} m/s ({where})")
    n, where = pick("rates", "rates", "rates", "1", int)
    vals["rates"] = int(n)
    lines.append(f"rates = {n} ({where})")
    if args.elements is not None:
        e, where = args.elements, "--elements"
    elif "elements" in mesh_given:
        e, where = int(sc["mesh"]["elements"]), "scenario [mesh]"
    else:
        e, where = DEFAULTS["elements"], "default"
    vals["elements"] = int(e)
    lines.append(f"elements = {e} ({where})")
    return vals, lines


def run(args: argparse.Namespace) -> int:
    """Compute and write the chart."""
    from ..plots import chart_figure, save_figure  # noqa: PLC0415 - imports matplotlib
    from ..scenario import load_scenario  # noqa: PLC0415

    sc = load_scenario(args.scenario) if args.scenario is not None else None
    system, lines = system_and_sources(args, sc)
    vals, more = chart_inputs(args, sc)
    lines += more
    b, vmin, vmax = vals["buoyancy"], vals["rate_min"], vals["rate_max"]
    check_positive("--rates", vals["rates"])
    check_positive("--elements", vals["elements"])
    if not 0 < vmin <= vmax:
        raise InputError(f"need 0 < --rate-min <= --rate-max, got {vmin:g} and {vmax:g} m/s "
                         "(rates are pay-out rates: positive)")
    out = output_folder(args.out, scenario_name(args.scenario) if sc is not None else "chart")
    start = time.perf_counter()
    ds = deployment_chart(system, np.linspace(vmin, vmax, vals["rates"]), b, vals["elements"])
    wall = time.perf_counter() - start
    ds.attrs["wall_time_s"] = wall
    files = [write_chart_csv(ds, out / "chart.csv"), write_netcdf(ds, out / "chart.nc"),
             save_figure(chart_figure(ds), out / "chart.png")]
    if not args.quiet:
        print("inputs:\n" + "\n".join("  " + x for x in lines))
        print(f"deployment chart: {len(b)} buoyancies x {vals['rates']} rates, "
              f"{vals['elements']} elements, computed in {wall:.3g} s")
        for i, fb in enumerate(ds["buoyancy"].values):
            h = ds["continuum_elevation"].values[i]
            print(f"  F_b = {fb / 1e3:g} kN: safe elevation {h[0]:.6g} m at {vmin:g} m/s, "
                  f"{h[-1]:.6g} m at {vmax:g} m/s (continuum)")
        print_written(*files)
    return 0
