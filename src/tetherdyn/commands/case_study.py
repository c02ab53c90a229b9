"""``tetherdyn case-study 1|2``: the paper's case studies (section VII, Figs. 16-17)."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from ..casestudy import nonlinear_ascent, run_case_study
from ..charts import deployment_chart, write_chart_csv
from ..errors import InputError
from ..progress import progress_bar
from ..results import write_netcdf
from ..scenario import find_scenario
from ..system import table1
from ._common import (
    OUTPUT_RULE,
    add_mesh_option,
    add_output_option,
    add_quiet_option,
    check_positive,
    output_folder,
    print_written,
    scenario_name,
    writes_files,
)


def register(sub) -> None:
    """Add the ``case-study`` subcommand."""
    p = sub.add_parser(
        "case-study",
        help="case study I (ascent to 5 km) or II (toward 12 km) in wind, with a verdict",
        description=(
            "Table 1 aerostat, smooth start-cruise-stop ascent at 1.2 m/s in the packaged "
            "representative wind profile: (1) to 5 km, (2) with the cruise held until "
            "10 000 s. Runs the forced response and the eigenvalue history, prints the "
            "verdict (stable, or unstable from t* in seconds and metres) and writes the "
            "figure and NetCDF. A scenario file may be given instead of 1 or 2. Then "
            "re-examines the ascent with the nonlinear statics (quasi-static equilibrium in "
            "the steady wind every 500 m of tether, in the paper's assumptions and in ISA "
            "with a constant-volume helium sphere: altitude, blow-by, winch angle and "
            "tension, touchdown) and writes CASE_statics.nc / .png."
        ),
        epilog=OUTPUT_RULE,
    )
    p.add_argument("case", metavar="1|2|SCENARIO",
                   help="case study number, scenario file or packaged scenario name")
    add_output_option(p, "CASE.nc/.png and CASE_statics.nc/.png (CASE: case_study_1, "
                         "case_study_2 or the scenario's name)", default="CASE")
    add_mesh_option(p)
    p.add_argument("--eigen-points", type=int, default=120, metavar="N",
                   help="instants of the eigenvalue history (default 120)")
    p.add_argument("--no-statics", action="store_true",
                   help="skip the nonlinear statics along the ascent (about 3 s)")
    add_quiet_option(p)
    p.set_defaults(func=writes_files(run))


def run_case(case, out_dir: Path, *, mesh=None, eigen_points=120, quiet=False):
    """Run a case study and write ``case_study_N.nc`` / ``.png``; return it and the paths."""
    from ..plots import case_study_figure, save_figure  # noqa: PLC0415 - imports matplotlib
    check_positive("--mesh", mesh)
    check_positive("--eigen-points", eigen_points)
    if str(case) in ("1", "2"):
        which = str(case)
    elif Path(str(case)).suffix == ".toml" or find_scenario(str(case)).exists():
        which = find_scenario(str(case))
    else:
        raise InputError(f"no case study {case!r}; choose 1, 2, a scenario .toml file or a "
                         "packaged scenario's name (tetherdyn scenarios list)")
    with progress_bar(description=f"case study {case}", quiet=quiet) as cb:
        cs = run_case_study(which, mesh=mesh, eigen_points=eigen_points, callback=cb)
    stem = case_name(case)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    nc = write_netcdf(cs.to_dataset(), out / f"{stem}.nc")
    png = save_figure(case_study_figure(cs), out / f"{stem}.png")
    return cs, nc, png


def run_statics(cs, case, out_dir: Path):
    """The nonlinear statics along the ascent of ``cs``: writes ``<stem>_statics.nc`` /
    ``.png`` beside the case study's files; returns the result and the paths."""
    from ..plots import nonlinear_ascent_figure, save_figure  # noqa: PLC0415 - matplotlib
    na = nonlinear_ascent(cs)
    stem = case_name(case)
    out = Path(out_dir)
    nc = write_netcdf(na.to_dataset(), out / f"{stem}_statics.nc")
    png = save_figure(nonlinear_ascent_figure(na), out / f"{stem}_statics.png")
    return na, nc, png


def case_name(case) -> str:
    """``case_study_1``, ``case_study_2`` or the scenario's name."""
    return f"case_study_{case}" if str(case) in ("1", "2") else scenario_name(case)


def run(args: argparse.Namespace) -> int:
    """Run the subcommand; the exit status is 0 whatever the verdict."""
    start = time.perf_counter()
    out = output_folder(args.out, case_name(args.case))
    cs, nc, png = run_case(args.case, out, mesh=args.mesh,
                           eigen_points=args.eigen_points, quiet=args.quiet)
    files = [nc, png]
    statics = None
    if not args.no_statics:
        statics, *more = run_statics(cs, args.case, out)
        files += more
    if not args.quiet:
        print(cs.summary())
        if statics is not None:
            print(statics.summary())
        print(f"  ({time.perf_counter() - start:.2f} s)")
        print_written(*files)
    return 0


def case_study_and_chart(out_dir: Path, *, quiet: bool = False) -> str:
    """Case study II and the Table 1 deployment chart, for ``tetherdyn demo``.

    Writes ``case_study_2.nc/.png``, ``case_study_2_statics.nc/.png`` (the nonlinear
    statics along the ascent) and ``deployment_chart.nc/.csv/.png`` into ``out_dir`` and
    returns the summary lines (verdict, action, nonlinear statics, safe elevations).
    """
    from ..plots import chart_figure, save_figure  # noqa: PLC0415 - imports matplotlib
    cs, nc, png = run_case("2", out_dir, quiet=quiet)
    na, snc, spng = run_statics(cs, "2", out_dir)
    s = table1()
    rates = np.round(np.arange(0.2, 3.01, 0.1), 10)
    buoyancies = np.array([400e3, 500e3, 600e3])
    chart = deployment_chart(s, rates, buoyancies, 50)
    out = Path(out_dir)
    files = [nc, png, snc, spng,
             write_netcdf(chart, out / "deployment_chart.nc"),
             write_chart_csv(chart, out / "deployment_chart.csv"),
             save_figure(chart_figure(chart, title="Table 1 aerostat: deployment chart"),
                         out / "deployment_chart.png")]
    j = int(np.argmin(np.abs(rates - 1.2)))
    lines = [cs.summary(), na.summary(), "deployment chart (Table 1 aerostat, constant-rate "
             "ascent from 1 m, 50 elements / continuum):"]
    for i, fb in enumerate(buoyancies):
        lines.append(f"  F_b = {fb / 1e3:.0f} kN at 1.2 m/s: safe to "
                     f"{float(chart['continuum_elevation'].values[i, j]):.0f} m "
                     f"(continuum; {float(chart['fe_elevation'].values[i, j]):.0f} m with "
                     f"50 elements), reached after "
                     f"{float(chart['continuum_critical_time'].values[i, j]):.0f} s")
    lines += [f"wrote {p}" for p in files]
    return "\n".join(lines)
