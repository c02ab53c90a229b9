"""``tetherdyn reproduce``: regenerate the paper's figures (Figs. 2-17)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import InputError
from ._common import (
    OUTPUT_RULE,
    add_mesh_option,
    add_output_option,
    add_quiet_option,
    check_positive,
    output_folder,
    writes_files,
)


def register(sub) -> None:
    """Add the ``reproduce`` subcommand."""
    p = sub.add_parser(
        "reproduce",
        help="regenerate the paper's figures (Figs. 2-17) from the packaged scenarios",
        description=(
            "Regenerate every figure of the paper from the scenario files, in parallel "
            "over figures. Writes figN.png (or figNa.png, figNb.png, ... per panel), "
            "figN.nc with the plotted data (a CF dataset: one variable per curve, named "
            "after its legend entry and unit, on the coordinate of its abscissa), "
            "figN_results.nc with the computed results for Figs. 10 and 13-17, and "
            "manifest.json into the output folder."
        ),
        epilog=OUTPUT_RULE,
    )
    p.add_argument("--figure", "-f", type=int, nargs="+", metavar="N", dest="figures",
                   help="paper figure number(s) to make (default: all, 2-17)")
    add_output_option(p, "figN.png (figNa.png, ... per panel), figN.nc, figN_results.nc, "
                         "manifest.json",
                      default="reproduce")
    p.add_argument("--jobs", "-j", type=int, default=None, metavar="J",
                   help="worker processes (default: number of CPUs)")
    add_mesh_option(p)
    p.add_argument("--reduced", action="store_true",
                   help="cheaper runs for a quick look: coarse mesh, fewer sweep points")
    p.add_argument("--list", action="store_true", help="list the figures and exit")
    add_quiet_option(p, "no progress bar")
    p.set_defaults(func=writes_files(run))


def _refuse_earlier_files(out: Path, stems: list[str]) -> None:
    """Without --overwrite, refuse before any work when the folder holds files a run
    would replace (the workers write them; the check is made once, here)."""
    if not out.is_dir():
        return
    found = sorted({p.name for stem in stems for pattern in (f"{stem}.*", f"{stem}[a-z].png",
                                                              f"{stem}_results.nc")
                    for p in out.glob(pattern)} | ({"manifest.json"} if
                                                   (out / "manifest.json").exists() else set()))
    if found:
        more = f" (and {len(found) - 1} more)" if len(found) > 1 else ""
        raise InputError(f"{out / found[0]} exists{more}; give --overwrite to replace "
                         "files of an earlier run")


def run(args: argparse.Namespace) -> int:
    """Run the subcommand; exit status 1 when a figure failed."""
    from ..reproduce import FIGURES, reproduce  # noqa: PLC0415 - imports matplotlib

    check_positive("--mesh", args.mesh)
    check_positive("--jobs", args.jobs)
    if args.list:
        for n, spec in FIGURES.items():
            print(f"Fig. {n:2d}  {spec.title}")
        return 0
    out = output_folder(args.out, "reproduce")
    if not args.overwrite:
        _refuse_earlier_files(out, [FIGURES[n].stem for n in (args.figures or FIGURES)
                                    if n in FIGURES])
    records = reproduce(args.figures, out_dir=out, jobs=args.jobs, mesh=args.mesh,
                        reduced=args.reduced, progress=not args.quiet)
    bad = 0
    for r in records:
        files = ", ".join(r.images) if r.images else "-"
        line = f"Fig. {r.number:2d}  {r.status:7s} {r.seconds:7.1f} s  {files}"
        if r.message:
            line += f"  ({r.message})"
        print(line)
        bad += r.status != "ok"
    print(f"output in {out}", file=sys.stderr)
    return 1 if bad else 0
