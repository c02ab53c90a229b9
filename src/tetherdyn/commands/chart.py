"""``tetherdyn chart``: deployment charts (paper Fig. 10) to CSV, NetCDF and PNG."""

from __future__ import annotations

import argparse
import time

import numpy as np

from ..charts import deployment_chart, write_chart_csv
from ..errors import InputError
from ..limits import ATMOSPHERE_TOP_M, MAX_WIND_SPEED_M_S
from ..results import write_netcdf
from ._common import (
    MODEL_SECTIONS,
    OUTPUT_RULE,
    add_output_option,
    add_quiet_option,
    add_scenario_argument,
    check_outputs,
    check_positive,
    check_range,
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
            "own buoyancy), and every value used is printed with where it came from. "
            "With a scenario whose [model] kind = \"nonlinear\" it charts the deflected "
            "tether in wind instead: the safe ceiling (tether length and altitude at the "
            "first limit met: touchdown, effective winch tension, eigenvalue crossing, "
            "working load, loss of the quasi-static state) against rate and wind speed "
            "(--wind-speed; the scenario's [wind] profile scaled to each speed at "
            "--reference-altitude, or uniform winds) for each buoyancy, with the limit "
            "that sets each point, in the scenario's physics with a fixed buoyancy "
            "(wind_chart.csv, wind_chart.nc, wind_chart.png). Zero wind gives today's "
            "chart when the scenario has the paper's physics (no drag, constant density, "
            "inextensible tether)."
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
    nd = NONLINEAR_DEFAULTS
    g = p.add_argument_group(
        "nonlinear model (a scenario with [model] kind = \"nonlinear\"; its defaults: "
        f"{nd['rates']} rates {nd['rate_min']:g}-{nd['rate_max']:g} m/s, the [mesh] "
        f"elements or {nd['elements']}, each point a limits search along an ascent)")
    g.add_argument("--wind-speed", nargs="+", default=None, metavar="U",
                   help="wind speeds [m/s, km/h] or START:STOP:STEP (default: "
                        + " ".join(f"{u:g}" for u in NONLINEAR_DEFAULTS["wind_speed"])
                        + " m/s; 0 is still air)")
    g.add_argument("--reference-altitude", default=None, metavar="Z",
                   help="altitude at which a wind profile has the chart's speed [m] "
                        f"(default {NONLINEAR_DEFAULTS['reference_altitude']:g} m)")
    add_output_option(p, "chart.csv, chart.nc, chart.png (nonlinear model: "
                         "wind_chart.csv, wind_chart.nc, wind_chart.png)", default="chart")
    add_quiet_option(p, "no summary")
    p.set_defaults(func=writes_files(run, uses=(*MODEL_SECTIONS, "stability", "wind")))


def check_chart_values(system, vals: dict) -> None:
    """Refuse counts below one, rates not in ``0 < min <= max``, buoyancies beyond any
    aerostat (:data:`tetherdyn.limits.SYSTEM_RANGES`) or not above the aerostat's
    weight, and rates beyond the tether's transverse wave speed
    ``c = sqrt(F / rhoA)`` at the largest buoyancy's net lift ``F``: faster, ``rhoA v^2
    > F`` and the ascent diverges at any length (nothing left to chart)."""
    from ..limits import SYSTEM_RANGES  # noqa: PLC0415 - on demand

    check_positive("--rates", vals["rates"])
    check_positive("--elements", vals["elements"])
    vmin, vmax = vals["rate_min"], vals["rate_max"]
    if not 0 < vmin <= vmax:
        raise InputError(f"need 0 < --rate-min <= --rate-max, got {vmin:g} and {vmax:g} m/s "
                         "(rates are pay-out rates: positive)")

    def name(key: str) -> str:  # the option, or where the value came from
        where = vals.get("where", {}).get(key, "--" + key.replace("_", "-"))
        return where if where.startswith("--") else f"{key.replace('_', ' ')} ({where})"

    lo, hi, _ = SYSTEM_RANGES["buoyancy"]
    check_range(name("buoyancy"), vals["buoyancy"], lo, hi, "N", "beyond any aerostat")
    weight = system.aerostat_mass * system.gravity
    for b in vals["buoyancy"]:
        if not b > weight:
            raise InputError(f"{name('buoyancy')} {b:g} N does not exceed the aerostat's weight "
                             f"{weight:g} N: no net lift to deploy with")
    c = ((max(vals["buoyancy"]) - weight) / system.tether_mass_per_length) ** 0.5
    for opt in ("rate_min", "rate_max"):
        check_range(name(opt), vals[opt], 0.0, c, "m/s",
                    f"the tether's transverse wave speed sqrt(F/rhoA) at the largest "
                    f"buoyancy ({fmt_quantity(max(vals['buoyancy']), 'N')}); faster, the "
                    "ascent diverges at any length")


DEFAULTS = {"buoyancy": (400e3, 500e3, 600e3, 700e3), "rate_min": 0.1, "rate_max": 60.0,
            "rates": 100, "elements": 50}
"""The chart's values without a scenario (and without options)."""

NONLINEAR_DEFAULTS = {**DEFAULTS, "rate_min": 0.5, "rate_max": 2.0, "rates": 4,
                      "elements": 10, "wind_speed": (0.0, 5.0, 10.0),
                      "reference_altitude": 10.0}
"""The wind chart's values (each point is a deployment-limits search along an ascent,
about a second with 10 elements): used for a nonlinear scenario without options."""


def chart_inputs(args: argparse.Namespace, sc,
                 defaults: dict | None = None) -> tuple[dict, list[str]]:
    """The chart's buoyancies, rates and elements with one line per value saying
    where it came from (``defaults``: :data:`DEFAULTS`, or :data:`NONLINEAR_DEFAULTS`)."""
    defaults = DEFAULTS if defaults is None else defaults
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
        return defaults[name], "default"

    b, where = pick("buoyancy", "buoyancy", "buoyancies_n", "N",
                    lambda xs: [parse_quantity(x, "N", "--buoyancy") for x in xs])
    if where == "default" and sc is not None:
        b, where = [sc.build_system().buoyancy], "the scenario's buoyancy"
    if args.system_buoyancy is not None and args.buoyancy is None:
        b, where = [parse_quantity(args.system_buoyancy, "N", "--system-buoyancy")], \
            "--system-buoyancy"
    vals["buoyancy"] = list(b)
    vals["where"] = {"buoyancy": where}
    lines.append(f"buoyancies = {', '.join(fmt_quantity(x, 'N') for x in b)} ({where})")
    for name, opt, key, unit in (("rate_min", "rate-min", "rate_min_m_s", "m/s"),
                                 ("rate_max", "rate-max", "rate_max_m_s", "m/s")):
        x, where = pick(name, opt, key, unit, lambda t, o=opt: parse_quantity(t, "m/s", "--" + o))
        vals[name] = float(x)
        vals["where"][name] = where
        lines.append(f"{name.replace('_', ' ')} = {x:g} m/s ({where})")
    n, where = pick("rates", "rates", "rates", "1", int)
    vals["rates"] = int(n)
    lines.append(f"rates = {n} ({where})")
    if args.elements is not None:
        e, where = args.elements, "--elements"
    elif "elements" in mesh_given:
        e, where = int(sc["mesh"]["elements"]), "scenario [mesh]"
    else:
        e, where = defaults["elements"], "default"
    vals["elements"] = int(e)
    lines.append(f"elements = {e} ({where})")
    return vals, lines


def run(args: argparse.Namespace) -> int:
    """Compute and write the chart."""
    from ..plots import chart_figure, save_figure  # noqa: PLC0415 - imports matplotlib
    from ..scenario import load_scenario  # noqa: PLC0415

    sc = load_scenario(args.scenario) if args.scenario is not None else None
    if sc is not None and sc["model"]["kind"] == "nonlinear":
        return run_nonlinear(args, sc)
    for opt in ("wind_speed", "reference_altitude"):
        if getattr(args, opt) is not None:
            raise InputError(f"--{opt.replace('_', '-')}: only for the chart in wind of a "
                             "scenario with [model] kind = \"nonlinear\"")
    system, lines = system_and_sources(args, sc)
    vals, more = chart_inputs(args, sc)
    lines += more
    b, vmin, vmax = vals["buoyancy"], vals["rate_min"], vals["rate_max"]
    check_chart_values(system, vals)
    out = output_folder(args.out, scenario_name(args.scenario) if sc is not None else "chart")
    targets = [out / "chart.csv", out / "chart.nc", out / "chart.png"]
    check_outputs(*targets)  # refuse before the work, not after it
    start = time.perf_counter()
    ds = deployment_chart(system, np.linspace(vmin, vmax, vals["rates"]), b, vals["elements"])
    wall = time.perf_counter() - start
    ds.attrs["wall_time_s"] = wall
    files = [write_chart_csv(ds, targets[0]), write_netcdf(ds, targets[1]),
             save_figure(chart_figure(ds), targets[2])]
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


def run_nonlinear(args: argparse.Namespace, sc) -> int:
    """The chart in wind of a scenario with ``[model] kind = "nonlinear"``
    (:func:`tetherdyn.windcharts.wind_deployment_chart`)."""
    from ..plots import save_figure  # noqa: PLC0415 - imports matplotlib
    from ..progress import progress_bar  # noqa: PLC0415
    from ..windcharts import (  # noqa: PLC0415 - the nonlinear model, on demand
        wind_deployment_chart,
        write_wind_chart_csv,
    )
    from ..windplots import wind_chart_figure  # noqa: PLC0415 - imports matplotlib
    from ._common import parse_quantities  # noqa: PLC0415

    system, lines = system_and_sources(args, sc)
    vals, more = chart_inputs(args, sc, NONLINEAR_DEFAULTS)
    lines = [x for x in lines if not x.startswith(("wind:", "lift:"))] + more
    b, vmin, vmax = vals["buoyancy"], vals["rate_min"], vals["rate_max"]
    check_chart_values(system, vals)
    if args.wind_speed is not None:
        speeds, where = parse_quantities(args.wind_speed, "m/s", "--wind-speed"), "--wind-speed"
    else:
        speeds, where = list(NONLINEAR_DEFAULTS["wind_speed"]), "default"
    check_range("--wind-speed", speeds, 0.0, MAX_WIND_SPEED_M_S, "m/s",
                "the speed of sound at sea level (the drag models are incompressible)")
    if args.reference_altitude is not None:
        z_ref = parse_quantity(args.reference_altitude, "m", "--reference-altitude")
        check_range("--reference-altitude", z_ref, 0.0, ATMOSPHERE_TOP_M, "m",
                    "the ground to the top of the standard atmosphere (tetherdyn.atmosphere)")
        zwhere = "--reference-altitude"
    else:
        z_ref, zwhere = NONLINEAR_DEFAULTS["reference_altitude"], "default"
    w = sc["wind"]
    profile = None if w["profile"] in (None, "uniform") else sc.build_statics_wind()
    lines.append(f"wind speeds = {', '.join(f'{u:g}' for u in speeds)} m/s ({where}): "
                 + ("uniform winds" if profile is None else
                    f"the scenario's profile ({profile.describe()}) scaled to each speed "
                    f"at {z_ref:g} m ({zwhere})")
                 + f", from {w['direction_deg']:g} deg")
    problem = sc.build_statics(system=system)
    lines.append(f"physics: the scenario's ({problem.atmosphere.describe()}; aerostat drag "
                 f"{problem.aerostat.drag.describe()}; tether EA "
                 f"{problem.tether.axial_stiffness_n:g} N), fixed buoyancy per chart line")
    k, samples = sc["stability"]["modes"], sc["model"]["limit_samples"]
    lines.append(f"tracked modes = {k} ([stability] modes), samples = {samples} ([model] "
                 "limit_samples)")
    out = output_folder(args.out, scenario_name(args.scenario))
    targets = [out / "wind_chart.csv", out / "wind_chart.nc", out / "wind_chart.png"]
    check_outputs(*targets)  # refuse before the work, not after it
    rates = np.linspace(vmin, vmax, vals["rates"])
    start = time.perf_counter()
    with progress_bar(description="wind chart", quiet=args.quiet) as cb:
        ds = wind_deployment_chart(
            system, rates, speeds, b, problem=problem, profile=profile,
            reference_altitude_m=z_ref, direction_deg=w["direction_deg"],
            elements=vals["elements"], lumped_mass=sc.lumped_mass, k=k, samples=samples,
            callback=None if cb is None else (lambda f: cb(0.0, f)))
    wall = time.perf_counter() - start
    ds.attrs["wall_time_s"] = wall
    files = [write_wind_chart_csv(ds, targets[0]), write_netcdf(ds, targets[1]),
             save_figure(wind_chart_figure(ds, title=f"{scenario_name(args.scenario)}: "
                                           "safe ceiling in wind (nonlinear model)"),
                         targets[2])]
    if not args.quiet:
        print("inputs:\n" + "\n".join("  " + x for x in lines))
        print(f"deployment chart in wind (nonlinear model): {len(b)} buoyancies x "
              f"{len(speeds)} wind speeds x {vals['rates']} rates, {vals['elements']} "
              f"elements, computed in {wall:.3g} s")
        for i, fb in enumerate(ds["buoyancy"].values):
            for j, u in enumerate(ds["wind_speed"].values):
                pts = [f"{ds['ceiling_m'].values[i, j, m]:.0f} m at {v:g} m/s "
                       f"({str(ds['limit'].values[i, j, m]).replace('_', ' ')})"
                       for m, v in enumerate(rates)]
                print(f"  F_b = {fb / 1e3:g} kN, wind {u:g} m/s: safe ceiling "
                      + "; ".join(pts))
        print_written(*files)
    return 0
