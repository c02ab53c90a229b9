"""``tetherdyn stability``: quasi-static eigen-analysis of a scenario's deployment."""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import numpy as np

from ..charts import run_with_critical_times, stability_analysis
from ..errors import InputError
from ..progress import progress_bar
from ..results import atomic_path, write_netcdf
from ..scenario import deployment_limits_from_scenario, load_scenario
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
    print_written,
    scenario_name,
    scenario_text,
    writes_files,
)


def register(sub) -> None:
    """Add the ``stability`` subcommand."""
    p = sub.add_parser(
        "stability",
        help="eigenvalue history, classification and critical time of a deployment",
        description=(
            "Track the first k eigenvalues of the frozen system along the scenario's "
            "deployment, classify each instant (stable / divergence / flutter), find the "
            "critical time t* (finite elements and continuum), and write the history to "
            "NetCDF and CSV with the eigenvalue figure (paper Figs. 9, 11). With --simulate "
            "(or [stability] simulate = true) also integrate the scenario in time and draw "
            "the node deflection, energies and q_end / l (paper Figs. 7, 8, 12). With "
            "[model] kind = \"nonlinear\": the limits of the deflected state along the "
            "deployment (touchdown, effective winch tension, eigenvalue crossing, working "
            "load, loss of the state), the first met printed and all written to "
            "SCENARIO_limits.nc."
        ),
        epilog=OUTPUT_RULE,
    )
    add_scenario_argument(p)
    add_output_option(p, "SCENARIO_eigenvalues.nc/.csv/.png (with --simulate also "
                         "SCENARIO_deflection.png and SCENARIO_energies.png, or "
                         "SCENARIO_scaled.png for a descent)")
    add_mesh_option(p)
    p.add_argument("--instants", type=int, metavar="N", help="instants of the history")
    p.add_argument("--simulate", action="store_true", help="also run the time simulation")
    add_quiet_option(p)
    p.set_defaults(func=writes_files(run, outputs=planned_outputs,
                                     uses=(*MODEL_SECTIONS, *RUN_SECTIONS, "stability",
                                           "wind")))


def time_figures(sc) -> list[str]:
    """The figures of ``--simulate``: ``deflection`` and ``energies`` for a deployment
    whose fastest rate pays out, ``scaled`` (q_end / l) for one that reels in."""
    dep = sc.build_deployment()
    t0, t1 = dep.horizon_nondim
    rates = np.asarray(dep.rate_nondim(np.linspace(t0, t1, 4001)))
    rate = float(rates[np.argmax(np.abs(rates))])  # the cruise, not the start at rest
    return ["deflection", "energies"] if rate > 0 else ["scaled"]


def planned_outputs(args: argparse.Namespace) -> list[Path]:
    """The files the run writes (SCENARIO_eigenvalues.nc/.csv/.png, the figures of
    ``--simulate``; SCENARIO_limits.nc for the nonlinear model)."""
    sc = load_scenario(args.scenario)
    stem = scenario_name(args.scenario)
    out = output_folder(args.out, stem)
    if sc["model"]["kind"] == "nonlinear":
        return [out / f"{stem}_limits.nc"]
    files = [out / f"{stem}_eigenvalues{suffix}" for suffix in (".nc", ".csv", ".png")]
    if args.simulate or sc["stability"]["simulate"]:
        files += [out / f"{stem}_{what}.png" for what in time_figures(sc)]
    return files


def eigen_title(stem: str, hist, crit) -> str:
    """``stem: divergence at t* = 3010 s (L = 6.02 km)`` or ``stem: stable to the end
    (t = 3560 s, L = 7 km)``."""
    if crit.found:
        return (f"{stem}: {crit.kind} at t* = {crit.time_s:.6g} s "
                f"(L = {crit.length_m / 1e3:.4g} km)")
    return (f"{stem}: stable to the end (t = {hist.time_s[-1]:.6g} s, "
            f"L = {hist.length_m[-1] / 1e3:.4g} km)")


def growth_line(hist) -> str:
    """The largest growth rate, counting only real parts above the classification's
    tolerance (``Re lam > rtol |lam|``): round-off of a neutral mode is no growth."""
    lam = hist.lam_nondim
    grow = lam.real > hist.rtol * np.abs(lam)
    if not np.any(grow):
        g = hist.growth_rate_1_s
        i = int(np.unravel_index(np.argmax(g), g.shape)[0])
        return (f"no mode grows: the largest Re lambda, {g.max():.3g} 1/s at t = "
                f"{hist.time_s[i]:.6g} s, is within the classification's tolerance "
                f"(|Re lambda| <= {hist.rtol:g} |lambda|)")
    g = np.where(grow, hist.growth_rate_1_s, -np.inf).max(axis=1)
    i = int(g.argmax())
    return (f"largest growth rate {g[i]:.4g} 1/s at t = {hist.time_s[i]:.6g} s "
            f"(L = {hist.length_m[i]:.6g} m); e-folding time {1 / g[i]:.4g} s")


def run_nonlinear(sc, args: argparse.Namespace, stem: str, out) -> int:
    """The deployment limits of the deflected state: the first met, then the dataset."""
    if args.simulate or sc["stability"]["simulate"]:
        raise InputError(f"{sc.source}: --simulate / [stability] simulate: with [model] "
                         "kind = \"nonlinear\" run `tetherdyn simulate` for the time "
                         "integration")
    if args.instants is not None:
        raise InputError("--instants: the nonlinear model brackets its limits at [model] "
                         "limit_samples instants (--set is not available here; edit the "
                         "scenario)")
    start = time.perf_counter()
    with progress_bar(description="deployment limits", quiet=args.quiet):
        model, verdict = deployment_limits_from_scenario(sc, mesh=args.mesh)
    wall = time.perf_counter() - start
    ds = verdict.to_dataset(scenario_text=scenario_text(sc))
    ds.attrs.update(wall_time_s=wall, scenario=str(args.scenario))
    nc = write_netcdf(ds, out / f"{stem}_limits.nc")
    if not args.quiet:
        print(f"{stem}: nonlinear model, {model.n} elements, {sc['stability']['modes']} "
              f"modes, {sc['model']['limit_samples']} instants in {wall:.3g} s")
        print(f"  first limit: {verdict.message}")
        for name, hit in verdict.limits.items():
            where = (f"t = {hit.time_s:.6g} s, L = {hit.length_m:.6g} m"
                     + (" (at the start)" if hit.at_start else "")) if hit.met else "not met"
            print(f"  {name + ':':<25}{where}")
        print_written(nc)
    return 0


def run(args: argparse.Namespace) -> int:
    """Run the analysis and write its files."""
    from ..plots import _time_figure, eigenvalue_figure, save_figure  # noqa: PLC0415 - imports matplotlib
    check_positive("--mesh", args.mesh)
    sc = load_scenario(args.scenario)
    if args.instants is not None:
        check_positive("--instants", args.instants)
        sc = sc.updated({"stability": {"instants": args.instants}})
    stem = scenario_name(args.scenario)
    out = output_folder(args.out, stem)
    if sc["model"]["kind"] == "nonlinear":
        return run_nonlinear(sc, args, stem, out)
    start = time.perf_counter()
    with progress_bar(description="eigenvalues", quiet=args.quiet) as cb:
        hist, crit, cont = stability_analysis(sc, mesh=args.mesh, callback=cb)
    wall = time.perf_counter() - start
    ds = hist.to_dataset(scenario_text=scenario_text(sc))
    ds.attrs.update(critical_time_s=crit.time_s, critical_length_m=crit.length_m,
                    critical_kind=crit.kind, continuum_critical_time_s=cont.time_s,
                    continuum_critical_length_m=cont.length_m, wall_time_s=wall,
                    scenario=str(args.scenario))
    files = [write_netcdf(ds, out / f"{stem}_eigenvalues.nc")]
    csv_path = out / f"{stem}_eigenvalues.csv"
    with atomic_path(csv_path) as tmp, tmp.open("w", newline="") as fh:
        fh.write(f"# {crit.message}\n# continuum: {cont.message}\n")
        w = csv.writer(fh)
        head = ["time_s", "tbar", "length_m", "classification"]
        for j in range(hist.k):
            head += [f"re{j + 1}_nondim", f"im{j + 1}_nondim", f"efolding{j + 1}_s"]
        w.writerow(head)
        ef = hist.efolding_time_s
        t_s, lam = hist.time_s, hist.lam_nondim
        for i in range(hist.t_nondim.size):
            row = [repr(float(t_s[i])), repr(float(hist.t_nondim[i])),
                   repr(float(hist.length_m[i])), str(hist.classification[i])]
            for j in range(hist.k):
                row += [repr(float(lam[i, j].real)), repr(float(lam[i, j].imag)),
                        repr(float(ef[i, j]))]
            w.writerow(row)
    files.append(csv_path)
    fig = eigenvalue_figure(hist, title=eigen_title(stem, hist, crit), si=True,
                            length_axis=True)
    files.append(save_figure(fig, out / f"{stem}_eigenvalues.png"))
    if args.simulate or sc["stability"]["simulate"]:
        run_ = run_with_critical_times(sc, mesh=args.mesh)  # one integration, all figures
        for what in time_figures(sc):
            files.append(save_figure(_time_figure(*run_, what, si=True),
                                     out / f"{stem}_{what}.png"))
    if not args.quiet:
        print(f"{stem}: {hist.k} modes at {hist.t_nondim.size} instants, "
              f"{hist.options['n_elements']} elements ({hist.method} solver) in {wall:.3g} s")
        print(f"  FE:        {crit.message}")
        print(f"  continuum: {cont.message}")
        print("  " + growth_line(hist))
        print_written(*files)
    return 0
