"""``tetherdyn ensemble``: the ascent over a wind climatology, on Dask.

Every profile x lift x pay-out rate of the ``[ensemble]`` section
(:func:`tetherdyn.ensemble.run_ensemble`); per case the verdict, the altitude reached,
the first limit met and the winch tension; the probability of reaching each target
altitude within the limits and the distribution of the limiting causes (per month with
dated profiles). Runs on a local Dask cluster sized to the machine, or on the cluster
at ``--scheduler``; chunks are written as they finish so an interrupted run resumes.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import time
from pathlib import Path

from ..progress import progress_bar
from ._common import (
    MODEL_SECTIONS,
    OUTPUT_RULE,
    _say_warning,
    add_mesh_option,
    add_output_option,
    add_quiet_option,
    add_scenario_argument,
    check_positive,
    one_line_warnings,
    output_folder,
    print_written,
    scenario_name,
    scenario_text,
    writes_files,
)


def register(sub) -> None:
    """Add the ``ensemble`` subcommand."""
    p = sub.add_parser(
        "ensemble",
        help="ascent over a wind climatology (profiles x lifts x rates) on Dask: "
             "probability of reaching each altitude, limiting causes",
        description=(
            "Run the ascent of the scenario for every wind profile of a climatology, every "
            "lift and every pay-out rate of the [ensemble] section: the static "
            "equilibrium along the tether lengths and, with analysis = \"stability\", "
            "the limits of the pay-out (linearisation about the quasi-static state). "
            "Per case: the verdict, the altitude reached, the first limit met and the "
            "winch tension; summary: the probability of reaching each target altitude "
            "within the limits and the distribution of the limiting causes (per month "
            "when the profiles are dated). Runs on a local Dask cluster (one process "
            "per core, one thread each) or on the cluster at --scheduler; results are "
            "written chunk by chunk, so a run started again after an interruption "
            "computes only the unfinished chunks."
        ),
        epilog=OUTPUT_RULE,
    )
    add_scenario_argument(p)
    p.add_argument("--profiles", metavar="FILE|FOLDER|synthetic", default=None,
                   help="wind profiles: a NetCDF file (profile or time x altitude), a "
                        "folder of CSV soundings, or 'synthetic'; default [ensemble] "
                        "profiles")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="address of a running Dask scheduler (tcp://host:8786); default "
                        "[ensemble] scheduler, else a local cluster")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes of the local cluster (default [ensemble] "
                        "workers, else the machine's cores)")
    p.add_argument("--keep-chunks", action="store_true",
                   help="keep the chunk files after the run (default: removed once the "
                        "dataset is written)")
    add_output_option(p, "SCENARIO_ensemble.nc, SCENARIO_ensemble_probability.png, "
                         "SCENARIO_ensemble_causes.png (chunks of an unfinished run in "
                         "SCENARIO_ensemble_chunks/)")
    add_mesh_option(p)
    add_quiet_option(p, "no progress bar and nothing on stdout")
    p.set_defaults(func=writes_files(run, outputs=planned_outputs,
                                     uses=(*MODEL_SECTIONS, "wind", "ensemble"),
                                     extra_inputs=profiles_inputs))


def planned_outputs(args: argparse.Namespace) -> list[Path]:
    """The files the run writes: the dataset and the two figures."""
    stem = scenario_name(args.scenario)
    out = output_folder(args.out, stem)
    return [out / f"{stem}_ensemble{s}" for s in (".nc", "_probability.png",
                                                  "_causes.png")]


def profiles_inputs(args: argparse.Namespace, scenarios) -> list[Path]:
    """The profile file, or the folder and its files, the run reads (``--profiles`` or
    ``[ensemble] profiles``): inputs of the run, never written."""
    from ..scenario import ensemble_profiles_path  # noqa: PLC0415
    out: list[Path] = []
    for _, sc in scenarios:
        if sc is None:
            continue
        path = ensemble_profiles_path(sc, args.profiles)
        if path is None:
            continue
        out.append(path)
        if path.is_dir():
            out.extend(p for p in path.iterdir() if p.is_file())
    return out


def _reach_text(alts, p) -> str:
    return ", ".join(f"{a / 1e3:g} km " + ("n/a" if q != q else f"{q:.0%}")
                     for a, q in zip(alts, p, strict=True))


def summary_lines(ds) -> list[str]:
    """Per lift and rate: probability of reaching each target, over how many cases; the
    causes met; per month with dated profiles."""
    from ..ensemble import CAUSES  # noqa: PLC0415
    lines = []
    alts = ds["altitude"].values
    for lift in ds["lift"].values:
        for rate in ds["rate"].values:
            p = ds["p_reach"].sel(lift=lift, rate=rate).values
            n = int(ds["p_reach_cases"].sel(lift=lift, rate=rate))
            counts = ds["cause_count"].sel(lift=lift, rate=rate).values
            causes = ", ".join(f"{CAUSES[k]} {int(c)}" for k, c in enumerate(counts) if c)
            lines.append(f"{lift}, {rate:g} m/s: P(reach) {_reach_text(alts, p)} (of {n} "
                         f"case(s)); first limits: {causes or 'none'}")
            if "month" in ds.coords:
                for mo in ds["month"].values:
                    pm = ds["p_reach_month"].sel(month=mo, lift=lift, rate=rate).values
                    nm = int(ds["p_reach_cases_month"].sel(month=mo, lift=lift, rate=rate))
                    lines.append(f"  month {int(mo):2d}: P(reach) {_reach_text(alts, pm)} "
                                 f"(of {nm} case(s))")
    bad = [str(s) for s in ds["status"].values if s != "ok"]
    if bad:
        lines.append(f"{len(bad)} profile(s) not used: " + "; ".join(bad[:5])
                     + (" ..." if len(bad) > 5 else ""))
    return lines


def probability_figure(ds, *, title: str | None = None):
    """Probability of reaching each target altitude, one line per lift and rate."""
    from ..plots import new_figure  # noqa: PLC0415 - imports matplotlib
    fig, ax = new_figure()
    for lift in ds["lift"].values:
        for rate in ds["rate"].values:
            p = ds["p_reach"].sel(lift=lift, rate=rate).values
            ax.plot(ds["altitude"].values / 1e3, p, marker="o", ms=3,
                    label=f"{lift}, {rate:g} m/s")
    ax.set_xlabel("target altitude [km]")
    ax.set_ylabel("probability of reaching it\nwithin the limits")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(fontsize="small")
    synth = " (synthetic profiles)" if ds.attrs.get("synthetic") == "true" else ""
    ax.set_title((title or "ensemble") + synth, fontsize="medium")
    return fig


def causes_figure(ds, *, title: str | None = None):
    """Fraction of the valid profiles per first limiting cause, per lift and rate."""
    import numpy as np  # noqa: PLC0415

    from ..plots import new_figure  # noqa: PLC0415 - imports matplotlib
    fig, ax = new_figure()
    causes = [str(c) for c in ds["cause"].values]
    groups = [(lift, rate) for lift in ds["lift"].values for rate in ds["rate"].values]
    used = [k for k in range(len(causes))
            if float(ds["cause_count"].values[..., k].sum()) > 0] or [0]
    width = 0.8 / len(groups)
    x = np.arange(len(used))
    for g, (lift, rate) in enumerate(groups):
        frac = ds["cause_fraction"].sel(lift=lift, rate=rate).values[used]
        ax.bar(x + (g - (len(groups) - 1) / 2) * width, frac, width,
               label=f"{lift}, {rate:g} m/s")
    ax.set_xticks(x, ["within limits" if causes[k] == "none" else causes[k]
                      for k in used], rotation=20, fontsize="small")
    ax.set_ylabel("fraction of the valid profiles")
    ax.set_ylim(0, 1)
    ax.legend(fontsize="small")
    ax.set_title((title or "ensemble") + ": first limit met", fontsize="medium")
    return fig


def _dashboard(client) -> str | None:
    """The dashboard's address, None without one (it needs bokeh)."""
    import importlib.util  # noqa: PLC0415
    if importlib.util.find_spec("bokeh") is None:
        return None
    try:
        services = client.scheduler_info().get("services", {})
    except Exception:   # an old or remote scheduler: no link
        return None
    return client.dashboard_link if "dashboard" in services else None


def run(args: argparse.Namespace) -> int:
    """Run the ensemble and write its files."""
    from ..ensemble import dask_client, run_ensemble  # noqa: PLC0415 - imports dask
    from ..plots import save_figure  # noqa: PLC0415 - imports matplotlib
    from ..results import write_netcdf  # noqa: PLC0415
    from ..scenario import ensemble_inputs, load_scenario  # noqa: PLC0415
    check_positive("--mesh", args.mesh)
    check_positive("--workers", args.workers)
    sc = load_scenario(args.scenario)
    e = sc["ensemble"]
    inputs = ensemble_inputs(sc, args.profiles, mesh=args.mesh)
    stem = scenario_name(args.scenario)
    out = output_folder(args.out, stem)
    nc_path, p_png, c_png = planned_outputs(args)
    scheduler = args.scheduler if args.scheduler is not None else (e["scheduler"] or None)
    workers = args.workers if args.workers is not None else e["workers"]
    chunks = out / f"{stem}_ensemble_chunks"
    start = time.perf_counter()
    say = (lambda text: None) if args.quiet else print
    with one_line_warnings():
        with dask_client(scheduler, workers=workers) as client:
            up = time.perf_counter()
            n_workers = len(client.scheduler_info().get("workers", {}))
            where = f"the cluster at {scheduler}" if scheduler else "a local cluster"
            say(f"Dask: {where}, {n_workers} worker(s), scheduler "
                f"{client.scheduler.address}")
            board = _dashboard(client)
            say(f"Dask dashboard: {board}" if board else
                "Dask dashboard: none (install bokeh for one)")
            with progress_bar(description="ensemble", quiet=args.quiet) as cb:
                ds = run_ensemble(**inputs, client=client, chunk_dir=chunks, callback=cb)
            compute = time.perf_counter() - up
    wall = time.perf_counter() - start
    ds.attrs.update(scenario=str(args.scenario), wall_time_s=wall,
                    cluster_time_s=compute, n_workers=n_workers)
    text = scenario_text(sc)
    if text is not None:
        ds.attrs["scenario_text"] = text
    files = [write_netcdf(ds, nc_path),
             save_figure(probability_figure(ds, title=stem), p_png),
             save_figure(causes_figure(ds, title=stem), c_png)]
    if not args.keep_chunks:
        shutil.rmtree(Path(ds.attrs["chunk_folder"]), ignore_errors=True)
        if chunks.is_dir() and not any(chunks.iterdir()):
            chunks.rmdir()
    if chunks.is_dir():
        stale = [p.name for p in chunks.iterdir()
                 if p.is_dir() and str(p) != ds.attrs["chunk_folder"]]
        if stale:
            say(f"note: {chunks} holds chunks of {len(stale)} run(s) with other inputs "
                "(not used; remove them when no longer wanted)")
    n_cases = int(ds.attrs["n_cases"])
    say(f"{stem}: {n_cases} cases ({ds.sizes['profile']} profiles x {ds.sizes['lift']} "
        f"lifts x {ds.sizes['rate']} rates, {ds.sizes['length']} lengths "
        f"{ds['length'].values[0]:g}..{ds['length'].values[-1]:g} m), analysis "
        f"{ds.attrs['analysis']}" + (" + dynamic" if ds.attrs["dynamic"] == "true" else "")
        + f", {ds.attrs['n_elements']} elements: {compute:.2f} s on the cluster "
        f"({n_cases / compute:.3g} cases/s; the first tasks include each worker's start), "
        f"{wall:.2f} s in all"
        + ("; profiles SYNTHETIC (not measured)" if ds.attrs["synthetic"] == "true"
           else ""))
    say(f"chunks: {ds.attrs['n_tasks_computed']} computed, {ds.attrs['n_tasks_reused']} "
        f"reused from an earlier run, of {ds.attrs['n_tasks']}")
    for line in summary_lines(ds):
        say(line)
    if not args.quiet:
        print_written(*files)
    return _report_failures(ds)


def _report_failures(ds) -> int:
    """Warning lines for the cases left out of P(reach) and those that used held wind;
    exit status 1 when no case has a verdict."""
    from ..ensemble import CAUSES  # noqa: PLC0415
    err = ds["first_limit"].values == CAUSES.index("error")
    n_err, n_cases = int(err.sum()), int(ds.attrs["n_cases"])
    first = str(ds["reason"].values[err][0]) if n_err else ""
    if n_err:
        _say_warning(f"{n_err} of {n_cases} case(s) failed (solver error) and are left out "
                     f"of P(reach); first: {first}")
    held = int(ds.attrs["n_held_wind_cases"])
    if held:
        _say_warning(f"{held} of {n_cases} case(s) rose above their profile's highest "
                     "altitude, where the wind is held at its top value (held_wind in the "
                     "dataset): extend the profiles")
    if int(ds["p_reach_cases"].sum()) == 0:
        print(f"tetherdyn: error: no case has a verdict ({n_err} solver error(s), "
              f"{int((ds['valid'] == 0).sum())} invalid profile(s))"
              + (f"; first: {first}" if first else ""), file=sys.stderr)
        return 1
    return 0
