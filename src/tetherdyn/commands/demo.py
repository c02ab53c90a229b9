"""``tetherdyn demo``: the Table 1 aerostat ascending to 9 km, end to end."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ..scenario import load_scenario
from ._common import (
    OUTPUT_RULE,
    add_output_option,
    add_quiet_option,
    check_outputs,
    output_folder,
    writes_files,
)
from .case_study import (  # case study II and the deployment chart
    case_study_and_chart,
    demo_case_files,
)
from .simulate import Outputs, model_outputs, run_scenario_to_files

DEMO_SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "demo.toml"
"""The packaged demo scenario."""


def register(sub) -> None:
    """Add the ``demo`` subcommand."""
    p = sub.add_parser(
        "demo",
        help="run the packaged demo: Table 1 aerostat ascending at 1.2 m/s to 9 km",
        description=(
            "The paper's Table 1 aerostat paid out at 1.2 m/s with a smooth 60 s start and "
            "stop from 1 m to 9 km (50 elements, first mode with 0.01 m tip deflection). "
            "Writes demo.nc, demo.png and summary.txt to the output folder and prints the "
            f"summary. Scenario: the packaged {DEMO_SCENARIO.stem}. Then runs case study "
            "II (ascent toward 12 km in wind: verdict and action, its nonlinear statics "
            "and, unless --model linear, its re-run with the nonlinear model beside the "
            "linear one), the Table 1 deployment chart (case_study_2*.* and "
            "deployment_chart.*), and the Table 1 aerostat's nonlinear equilibrium at 9 km "
            "in a uniform 10 m/s wind with a small operating envelope "
            "(demo_equilibrium.nc, demo_envelope.nc/.png)."
        ),
        epilog=OUTPUT_RULE,
    )
    add_output_option(p, "demo.nc, demo.png, summary.txt, case_study_2*.*, "
                         "deployment_chart.*, demo_equilibrium.nc, demo_envelope.*",
                      default="demo")
    p.add_argument("--model", choices=("both", "linear"), default="both",
                   help="case study II: both models side by side (default) or the linear "
                        "model alone (about 10 s shorter)")
    add_quiet_option(p, "no progress bar and no summary on stdout")
    p.set_defaults(func=writes_files(run))


def run(args: argparse.Namespace) -> int:
    """Run the demo; exit status 1 when the integration failed."""
    out = output_folder(args.out, "demo")
    outputs = Outputs(netcdf=out / "demo.nc", plot=out / "demo.png",
                      summary=out / "summary.txt")
    scenario = load_scenario(DEMO_SCENARIO)
    outputs = model_outputs(scenario, outputs)
    # every file of the demo checked before the first run, not after it
    check_outputs(*[p for p in (outputs.netcdf, outputs.plot, outputs.summary,
                               outputs.shapes3d, outputs.animation) if p is not None]
                  + demo_case_files(out, model=args.model)
                  + [out / "demo_equilibrium.nc", out / "demo_envelope.nc",
                     out / "demo_envelope.png"])
    ds, text = run_scenario_to_files(scenario, outputs, quiet=args.quiet, description="demo")
    if not args.quiet:
        print(text)
        print("wrote " + ", ".join(str(p) for p in (
            outputs.netcdf, outputs.plot, outputs.shapes3d, outputs.animation,
            outputs.summary) if p is not None))
    wind_text = case_study_and_chart(out, quiet=args.quiet, model=args.model)
    if not args.quiet:
        print(wind_text)
    statics_text = demo_statics(out)
    if not args.quiet:
        print(statics_text)
    return 1 if int(ds.attrs["status"]) < 0 else 0


DEMO_WIND_SPEEDS_M_S = np.arange(0.0, 22.0, 3.0)
"""Wind speeds of the demo's operating envelope (8: 0 to 21 m/s)."""

DEMO_LENGTHS_M = np.arange(1000.0, 10001.0, 1000.0)
"""Tether lengths of the demo's operating envelope (10: 1 to 10 km)."""


def demo_statics(out_dir: Path) -> str:
    """Nonlinear statics of the Table 1 aerostat (paper's constant density and fixed
    lift, the case-study tether of :func:`~tetherdyn.casestudy.case_study_tether`):
    the equilibrium at 9 km of tether in a uniform 10 m/s wind and an operating
    envelope of uniform winds. Writes ``demo_equilibrium.nc`` and
    ``demo_envelope.nc/.png`` into ``out_dir``; returns the lines to print."""
    from ..atmosphere import ConstantAtmosphere  # noqa: PLC0415
    from ..casestudy import case_study_tether  # noqa: PLC0415
    from ..operating import LIMITS, operating_envelope, write_envelope  # noqa: PLC0415
    from ..plots import save_figure  # noqa: PLC0415 - imports matplotlib
    from ..results import write_netcdf  # noqa: PLC0415
    from ..statics import StaticsProblem, solve_equilibrium  # noqa: PLC0415
    from ..system import table1  # noqa: PLC0415
    from ..tethermodel import Aerostat, HorizontalWind  # noqa: PLC0415
    from ..windplots import envelope_figure  # noqa: PLC0415 - imports matplotlib

    s = table1()
    tl = case_study_tether(s.tether_mass_per_length)
    problem = StaticsProblem(tl, Aerostat.from_system(s), HorizontalWind.uniform(10.0),
                             ConstantAtmosphere(s.air_density), s.gravity)
    e = solve_equilibrium(problem, 9000.0, mesh=40)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = [write_netcdf(e.to_dataset({"wind": "uniform 10 m/s from 270 deg"}),
                          out / "demo_equilibrium.nc")]
    env = operating_envelope(problem, DEMO_WIND_SPEEDS_M_S, DEMO_LENGTHS_M, mesh=30)
    files += [write_envelope(env, out / "demo_envelope.nc"),
              save_figure(envelope_figure(env, title="Table 1 aerostat: operating envelope "
                                        "(uniform wind, nonlinear statics)"),
                          out / "demo_envelope.png")]
    td = ("yes, the tether meets the ground from L = "
          f"{e.touchdown_length_m:.0f} m" if e.touchdown else
          f"no (vertical winch tension {e.vertical_winch_n / 1e3:.1f} kN)")
    lines = [f"nonlinear equilibrium (Table 1 aerostat, 9000 m of tether, uniform 10 m/s; "
             f"tether EA {tl.axial_stiffness_n / 1e6:g} MN, d {1e3 * tl.diameter_m:g} mm, "
             f"aerostat C_D {problem.aerostat.drag.drag_coefficient:g}):",
             f"  altitude {e.altitude_m:.0f} m, blow-by {e.blow_by_m:.0f} m, winch angle "
             f"{e.winch_angle_deg:.1f} deg from vertical, winch tension "
             f"{e.winch_tension_n / 1e3:.1f} kN; touchdown: {td}",
             f"operating envelope ({DEMO_WIND_SPEEDS_M_S.size} uniform winds "
             f"{DEMO_WIND_SPEEDS_M_S[0]:g}-{DEMO_WIND_SPEEDS_M_S[-1]:g} m/s x "
             f"{DEMO_LENGTHS_M.size} lengths {DEMO_LENGTHS_M[0] / 1e3:g}-"
             f"{DEMO_LENGTHS_M[-1] / 1e3:g} km): highest altitude within limits"]
    parts = []
    for u, z, code, L in zip(env["wind_speed"].values, env["max_altitude_m"].values,
                             env["first_limit"].values, env["first_limit_length_m"].values,
                             strict=True):
        lim = "" if code == 0 else f" ({LIMITS[code].replace('_', ' ')} at {L / 1e3:g} km)"
        parts.append(f"{u:g} m/s: {z:.0f} m{lim}")
    lines += ["  " + "; ".join(parts[k:k + 4]) for k in range(0, len(parts), 4)]
    lines += [f"wrote {p}" for p in files]
    return "\n".join(lines)
