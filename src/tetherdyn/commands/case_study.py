"""``tetherdyn case-study 1|2``: the paper's case studies (section VII, Figs. 16-17)."""

from __future__ import annotations

import argparse
import sys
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
    check_outputs,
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
        help="case study I (ascent to 5 km) or II (toward 12 km) in wind, linear and "
             "nonlinear models side by side",
        description=(
            "Table 1 aerostat, smooth start-cruise-stop ascent at 1.2 m/s in the packaged "
            "representative wind profile: (1) to 5 km, (2) with the cruise held until "
            "10 000 s. Runs the linear model's forced response and eigenvalue history, "
            "prints the verdict (stable, or unstable from t* in seconds and metres) and "
            "writes the figure and NetCDF. A scenario file may be given instead of 1 or 2. "
            "Then re-examines the ascent with the nonlinear statics (quasi-static "
            "equilibrium in the steady wind every 500 m of tether, in the paper's "
            "assumptions and in ISA with a constant-volume helium sphere: altitude, "
            "blow-by, winch angle and tension, touchdown; CASE_statics.nc / .png), and "
            "re-runs the ascent with the nonlinear model in the steady wind (ISA and a "
            "constant-volume sphere unless --atmosphere paper; a scenario with [model] "
            "kind = \"nonlinear\" its own physics): aerostat path, winch tension, "
            "blow-by and the first limit of the deflected state, side by side with the "
            "linear run (CASE_nonlinear.nc / .png). --model linear gives the linear "
            "analysis alone (the nonlinear run takes some 10 s), --model nonlinear the "
            "nonlinear run alone."
        ),
        epilog=OUTPUT_RULE,
    )
    p.add_argument("case", metavar="1|2|SCENARIO",
                   help="case study number, scenario file or packaged scenario name")
    add_output_option(p, "CASE.nc/.png, CASE_statics.nc/.png and CASE_nonlinear.nc/.png "
                         "(CASE: case_study_1, case_study_2 or the scenario's name)",
                      default="CASE")
    add_mesh_option(p)
    p.add_argument("--model", choices=MODELS, default="both",
                   help="linear: the paper's model alone; nonlinear: the nonlinear re-run "
                        "alone; both (default): side by side")
    p.add_argument("--atmosphere", choices=("isa", "paper"), default="isa",
                   help="nonlinear re-run: isa (default: ICAO standard atmosphere and a "
                        "constant-volume helium sphere filled at sea level) or paper "
                        "(constant density and fixed buoyancy, as in the linear model)")
    p.add_argument("--eigen-points", type=int, default=120, metavar="N",
                   help="instants of the eigenvalue history (default 120)")
    p.add_argument("--no-statics", action="store_true",
                   help="skip the nonlinear statics along the ascent (about 3 s)")
    add_quiet_option(p)
    p.set_defaults(func=writes_files(run))


MODELS = ("both", "linear", "nonlinear")
"""``--model``: which runs a case study makes."""


def resolve_case(case):
    """``"1"``/``"2"`` or the scenario file of ``case`` (one line if neither)."""
    if str(case) in ("1", "2"):
        return str(case)
    if Path(str(case)).suffix == ".toml" or find_scenario(str(case)).exists():
        return find_scenario(str(case))
    raise InputError(f"no case study {case!r}; choose 1, 2, a scenario .toml file or a "
                     "packaged scenario's name (tetherdyn scenarios list)")


def case_files(case, out_dir: Path, *, model: str = "both", statics: bool = True) -> dict:
    """The files a case study writes, by role (``linear``, ``linear_figure``,
    ``statics``, ``statics_figure``, ``nonlinear``, ``nonlinear_figure``)."""
    stem, out = case_name(case), Path(out_dir)
    files = {}
    if model in ("both", "linear"):
        files.update(linear=out / f"{stem}.nc", linear_figure=out / f"{stem}.png")
    if statics:
        files.update(statics=out / f"{stem}_statics.nc",
                     statics_figure=out / f"{stem}_statics.png")
    if model in ("both", "nonlinear"):
        files.update(nonlinear=out / f"{stem}_nonlinear.nc",
                     nonlinear_figure=out / f"{stem}_nonlinear.png")
    return files


def run_case(case, out_dir: Path, *, mesh=None, eigen_points=120, quiet=False):
    """Run a case study and write ``case_study_N.nc`` / ``.png``; return it and the paths."""
    from ..plots import case_study_figure, save_figure  # noqa: PLC0415 - imports matplotlib
    check_positive("--mesh", mesh)
    check_positive("--eigen-points", eigen_points)
    which = resolve_case(case)
    files = case_files(case, out_dir, model="linear", statics=False)
    check_outputs(*files.values())
    with progress_bar(description=f"case study {case}", quiet=quiet) as cb:
        cs = run_case_study(which, mesh=mesh, eigen_points=eigen_points, callback=cb)
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    nc = write_netcdf(cs.to_dataset(), files["linear"])
    png = save_figure(case_study_figure(cs), files["linear_figure"])
    return cs, nc, png


def run_statics(cs, case, out_dir: Path):
    """The nonlinear statics along the ascent of ``cs`` (a :class:`CaseStudy`, or the
    case itself): writes ``<stem>_statics.nc`` / ``.png`` beside the case study's files;
    returns the result and the paths."""
    from ..plots import nonlinear_ascent_figure, save_figure  # noqa: PLC0415 - matplotlib
    na = nonlinear_ascent(cs)
    files = case_files(case, out_dir, model="none")
    nc = write_netcdf(na.to_dataset(), files["statics"])
    png = save_figure(nonlinear_ascent_figure(na), files["statics_figure"])
    return na, nc, png


def run_nonlinear(case, out_dir: Path, *, linear=None, mesh=None, atmosphere="isa",
                  quiet=False):
    """The case study re-run with the nonlinear model (beside ``linear``, the linear
    :class:`~tetherdyn.casestudy.CaseStudy`, when given): writes
    ``<stem>_nonlinear.nc`` / ``.png``; returns the result and the paths."""
    from ..casefigures import comparison_figure  # noqa: PLC0415 - imports matplotlib
    from ..casestudy import nonlinear_case_study  # noqa: PLC0415
    from ..plots import save_figure  # noqa: PLC0415
    check_positive("--mesh", mesh)
    files = case_files(case, out_dir, model="nonlinear", statics=False)
    with progress_bar(description=f"case study {case}, nonlinear", quiet=quiet) as cb:
        ncs = nonlinear_case_study(resolve_case(case), linear=linear, mesh=mesh,
                                   atmosphere=atmosphere, callback=cb)
    nc = write_netcdf(ncs.to_dataset(), files["nonlinear"])
    png = save_figure(comparison_figure(ncs), files["nonlinear_figure"])
    return ncs, nc, png


def case_name(case) -> str:
    """``case_study_1``, ``case_study_2`` or the scenario's name."""
    return f"case_study_{case}" if str(case) in ("1", "2") else scenario_name(case)


def run(args: argparse.Namespace) -> int:
    """Run the subcommand; the exit status is 0 whatever the verdict (1 if the
    nonlinear integration failed)."""
    start = time.perf_counter()
    check_positive("--mesh", args.mesh)
    check_positive("--eigen-points", args.eigen_points)
    resolve_case(args.case)
    out = output_folder(args.out, case_name(args.case))
    check_outputs(*case_files(args.case, out, model=args.model,
                             statics=not args.no_statics).values())
    files, texts = [], []
    cs = ncs = None
    if args.model in ("both", "linear"):
        cs, nc, png = run_case(args.case, out, mesh=args.mesh,
                               eigen_points=args.eigen_points, quiet=args.quiet)
        files += [nc, png]
        texts.append(cs.summary())
    if not args.no_statics:
        statics, *more = run_statics(cs if cs is not None else resolve_case(args.case),
                                     args.case, out)
        files += more
        texts.append(statics.summary())
    if args.model in ("both", "nonlinear"):
        ncs, *more = run_nonlinear(args.case, out, linear=cs, mesh=args.mesh,
                                   atmosphere=args.atmosphere, quiet=args.quiet)
        files += more
        texts.append(ncs.summary())
    if not args.quiet:
        print("\n".join(texts))
        print(f"  ({time.perf_counter() - start:.2f} s)")
        print_written(*files)
    if ncs is not None and not ncs.solution.success:
        print(f"tetherdyn: error: nonlinear integration failed: {ncs.solution.message}",
              file=sys.stderr)
        return 1
    return 0


def case_study_and_chart(out_dir: Path, *, quiet: bool = False, model: str = "both") -> str:
    """Case study II and the Table 1 deployment chart, for ``tetherdyn demo``.

    Writes ``case_study_2.nc/.png``, ``case_study_2_statics.nc/.png`` (the nonlinear
    statics along the ascent), with ``model="both"`` ``case_study_2_nonlinear.nc/.png``
    (the nonlinear re-run beside the linear one) and ``deployment_chart.nc/.csv/.png``
    into ``out_dir`` and returns the summary lines (verdict, action, nonlinear statics,
    nonlinear run, safe elevations).
    """
    from ..plots import chart_figure, save_figure  # noqa: PLC0415 - imports matplotlib
    out = Path(out_dir)
    check_outputs(*demo_case_files(out, model=model))
    cs, nc, png = run_case("2", out_dir, quiet=quiet)
    na, snc, spng = run_statics(cs, "2", out_dir)
    files = [nc, png, snc, spng]
    texts = [cs.summary(), na.summary()]
    if model == "both":
        ncs, nnc, npng = run_nonlinear("2", out_dir, linear=cs, quiet=quiet)
        files += [nnc, npng]
        texts.append(ncs.summary())
    s = table1()
    rates = np.round(np.arange(0.2, 3.01, 0.1), 10)
    buoyancies = np.array([400e3, 500e3, 600e3])
    chart = deployment_chart(s, rates, buoyancies, 50)
    files += [write_netcdf(chart, out / "deployment_chart.nc"),
              write_chart_csv(chart, out / "deployment_chart.csv"),
              save_figure(chart_figure(chart, title="Table 1 aerostat: deployment chart"),
                          out / "deployment_chart.png")]
    j = int(np.argmin(np.abs(rates - 1.2)))
    lines = [*texts, "deployment chart (Table 1 aerostat, constant-rate "
             "ascent from 1 m, 50 elements / continuum):"]
    for i, fb in enumerate(buoyancies):
        lines.append(f"  F_b = {fb / 1e3:.0f} kN at 1.2 m/s: safe to "
                     f"{float(chart['continuum_elevation'].values[i, j]):.0f} m "
                     f"(continuum; {float(chart['fe_elevation'].values[i, j]):.0f} m with "
                     f"50 elements), reached after "
                     f"{float(chart['continuum_critical_time'].values[i, j]):.0f} s")
    lines += [f"wrote {p}" for p in files]
    return "\n".join(lines)


def demo_case_files(out_dir: Path, *, model: str = "both") -> list[Path]:
    """The files :func:`case_study_and_chart` writes."""
    out = Path(out_dir)
    return [*case_files("2", out, model="both" if model == "both" else "linear").values(),
            out / "deployment_chart.nc", out / "deployment_chart.csv",
            out / "deployment_chart.png"]
