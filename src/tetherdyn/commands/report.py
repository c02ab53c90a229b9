"""``tetherdyn report``: one self-contained HTML page about a scenario."""

from __future__ import annotations

import argparse
import sys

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
    scenario_name,
    writes_files,
)


def register(sub) -> None:
    """Add the ``report`` subcommand."""
    p = sub.add_parser(
        "report",
        help="write a self-contained HTML report (verdict, figures, warnings) of a scenario",
        description=(
            "Analyse a scenario and write one HTML page with the inputs, the verdict "
            "(stable or unstable, critical time t*, safe ceiling, required lift), the "
            "eigenvalue history, the tip response and the warnings. With [model] kind = "
            "\"nonlinear\" the verdict is the first limit of the deflected state along the "
            "deployment (touchdown, effective winch tension, eigenvalue crossing, working "
            "load, as `tetherdyn stability` finds it) and the figures are the nonlinear "
            "run's series and its tether shapes in 2D and 3D. Figures are embedded; the page "
            "needs no other file."
        ),
        epilog=OUTPUT_RULE,
    )
    add_scenario_argument(p)
    add_output_option(p, "SCENARIO_report.html")
    add_mesh_option(p)
    p.add_argument("--eigen-points", type=int, default=120, metavar="K",
                   help="instants at which eigenvalues are computed (default: %(default)s; "
                        "linear model)")
    add_quiet_option(p, "no progress bar")
    p.set_defaults(func=writes_files(run, uses=(*MODEL_SECTIONS, *RUN_SECTIONS, "stability",
                                                          "wind", "output")))


def run(args: argparse.Namespace) -> int:
    """Run the subcommand."""
    from ..report import write_report  # noqa: PLC0415 - imports matplotlib

    check_positive("--mesh", args.mesh)
    check_positive("--eigen-points", args.eigen_points)
    name = scenario_name(args.scenario)
    page = output_folder(args.out, name) / f"{name}_report.html"
    path = write_report(args.scenario, page, mesh=args.mesh,
                        eigen_points=args.eigen_points, progress=not args.quiet)
    print(f"wrote {path}", file=sys.stderr)
    return 0
