"""``tetherdyn stability``: quasi-static eigen-analysis of a scenario's deployment."""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

from ..charts import run_with_critical_times, stability_analysis
from ..progress import progress_bar
from ..results import atomic_path, write_netcdf
from ..scenario import load_scenario
from ._common import add_mesh_option, add_quiet_option, check_positive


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
            "the node deflection, energies and q_end / l (paper Figs. 7, 8, 12)."
        ),
    )
    p.add_argument("scenario", type=Path, metavar="SCENARIO.toml", help="scenario file")
    p.add_argument("-o", "--output-dir", type=Path, default=Path("tetherdyn-out"),
                   metavar="DIR", help="output folder (default tetherdyn-out)")
    add_mesh_option(p)
    p.add_argument("--instants", type=int, metavar="N", help="instants of the history")
    p.add_argument("--simulate", action="store_true", help="also run the time simulation")
    add_quiet_option(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the analysis and write its files."""
    from ..plots import _time_figure, eigenvalue_figure, save_figure  # noqa: PLC0415 - imports matplotlib
    check_positive("--mesh", args.mesh)
    sc = load_scenario(args.scenario)
    if args.instants is not None:
        check_positive("--instants", args.instants)
        sc = sc.updated({"stability": {"instants": args.instants}})
    stem = Path(args.scenario).stem
    out = Path(args.output_dir)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    with progress_bar(description="eigenvalues", quiet=args.quiet) as cb:
        hist, crit, cont = stability_analysis(sc, mesh=args.mesh, callback=cb)
    wall = time.perf_counter() - start
    ds = hist.to_dataset()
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
    fig = eigenvalue_figure(hist, title=f"{stem}: {crit.kind} at tbar* = {crit.t_nondim:.6g}")
    files.append(save_figure(fig, out / f"{stem}_eigenvalues.png"))
    if args.simulate or sc["stability"]["simulate"]:
        rate = float(hist.rate_nondim[0])
        kinds = ["deflection", "energies"] if rate > 0 else ["scaled"]
        run_ = run_with_critical_times(sc, mesh=args.mesh)  # one integration, all figures
        for what in kinds:
            files.append(save_figure(_time_figure(*run_, what), out / f"{stem}_{what}.png"))
    if not args.quiet:
        print(f"{stem}: {hist.k} modes at {hist.t_nondim.size} instants, "
              f"{hist.options['n_elements']} elements ({hist.method} solver) in {wall:.3g} s")
        print(f"  FE:        {crit.message}")
        print(f"  continuum: {cont.message}")
        g = hist.growth_rate_1_s.max(axis=1)
        i = int(g.argmax())
        print(f"  largest growth rate {g[i]:.4g} 1/s at t = {hist.time_s[i]:.6g} s "
              f"(L = {hist.length_m[i]:.6g} m); e-folding time "
              f"{(1 / g[i]) if g[i] > 0 else float('inf'):.4g} s")
        for f in files:
            print(f"wrote {f}")
    return 0
