"""``tetherdyn report``: one self-contained HTML page about a scenario."""

from __future__ import annotations

import argparse
import sys

from ._common import (
    OUTPUT_RULE,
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
            "eigenvalue history, the tip response and the warnings. Figures are embedded; "
            "the page needs no other file."
        ),
        epilog=OUTPUT_RULE,
    )
    add_scenario_argument(p)
    add_output_option(p, "SCENARIO_report.html")
    add_mesh_option(p)
    p.add_argument("--eigen-points", type=int, default=120, metavar="K",
                   help="instants at which eigenvalues are computed (default: %(default)s)")
    add_quiet_option(p, "no progress bar")
    p.set_defaults(func=writes_files(run))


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
