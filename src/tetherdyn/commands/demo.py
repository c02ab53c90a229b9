"""``tetherdyn demo``: the Table 1 aerostat ascending to 9 km, end to end."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..scenario import load_scenario
from ._common import add_quiet_option
from .case_study import case_study_and_chart  # case study II and the deployment chart
from .simulate import Outputs, run_scenario_to_files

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
            f"summary. Scenario: {DEMO_SCENARIO.name} in the package. Then runs case study "
            "II (ascent toward 12 km in wind: verdict and action) and the Table 1 "
            "deployment chart (case_study_2.* and deployment_chart.*)."
        ),
    )
    p.add_argument("--out", type=Path, default=Path("tetherdyn-out"), metavar="DIR",
                   help="output folder (default: %(default)s)")
    add_quiet_option(p, "no progress bar and no summary on stdout")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the demo; exit status 1 when the integration failed."""
    out = args.out
    outputs = Outputs(netcdf=out / "demo.nc", plot=out / "demo.png",
                      summary=out / "summary.txt")
    ds, text = run_scenario_to_files(load_scenario(DEMO_SCENARIO), outputs, quiet=args.quiet,
                                     description="demo")
    if not args.quiet:
        print(text)
        print(f"wrote {outputs.netcdf}, {outputs.plot}, {outputs.summary}")
    wind_text = case_study_and_chart(out, quiet=args.quiet)
    if not args.quiet:
        print(wind_text)
    return 1 if int(ds.attrs["status"]) < 0 else 0
