"""``tetherdyn report``: one self-contained HTML page about a scenario."""

from __future__ import annotations

import argparse
import sys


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
    )
    p.add_argument("scenario", metavar="SCENARIO.toml", help="scenario file")
    p.add_argument("-o", "--output", default="report.html", metavar="FILE",
                   help="HTML file to write (default: %(default)s)")
    p.add_argument("--mesh", type=int, default=None, metavar="N",
                   help="number of finite elements instead of the scenario's")
    p.add_argument("--eigen-points", type=int, default=120, metavar="K",
                   help="instants at which eigenvalues are computed (default: %(default)s)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the subcommand."""
    from ..report import write_report

    path = write_report(args.scenario, args.output, mesh=args.mesh,
                        eigen_points=args.eigen_points, progress=not args.no_progress)
    print(f"wrote {path}", file=sys.stderr)
    return 0
