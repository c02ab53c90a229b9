"""``tetherdyn simulate``: run one scenario, write NetCDF (and CSV, PNG)."""

from __future__ import annotations

import argparse
import math
import sys
import time
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..errors import InputError, ScenarioError
from ..progress import progress_bar
from ..results import (
    atomic_path,
    netcdf_attrs,
    summary,
    to_dataset,
    write_csv,
    write_netcdf,
)
from ..scenario import load_scenario, run_scenario, sections
from ._common import (
    MODEL_SECTIONS,
    OUTPUT_RULE,
    RUN_SECTIONS,
    add_output_option,
    add_quiet_option,
    add_scenario_argument,
    check_outputs,
    output_folder,
    scenario_name,
    scenario_text,
    writes_files,
)


def register(sub) -> None:
    """Add the ``simulate`` subcommand."""
    p = sub.add_parser(
        "simulate",
        help="integrate the tether dynamics of a scenario",
        description=(
            "Integrate the scenario's deployment from its initial state and write the "
            "labelled results into the output folder: the NetCDF file named by the "
            "scenario's [output] section (netcdf, default results.nc; its csv and plots "
            "files too when set), and with --csv / --plot also the CSV of the time "
            "series and the figure of tip deflection and energies; always the tether's "
            "shape, lateral deflection against height at five instants or those of "
            "--shape-times (NAME_shapes.png, "
            "NAME the NetCDF name's stem). With [model] kind = "
            "\"nonlinear\" it integrates the nonlinear elastic tether in wind instead, "
            "prints the final altitude, blow-by, winch angle and tension, and writes the "
            "NetCDF, the figure of the tether shapes (NAME_shapes.png), the shapes in 3D "
            "(NAME_shapes3d.png) and an animation of the run (NAME_animation.gif; "
            "--no-animation skips it); no CSV."
        ),
        epilog=OUTPUT_RULE,
    )
    add_scenario_argument(p)
    add_output_option(p, "the [output] files (results.nc unless the scenario names "
                         "them), in its [output] directory when given")
    p.add_argument("--csv", nargs="?", const=True, default=None, metavar="NAME",
                   help="also write the CSV of the time series (default name: [output] csv, "
                        "else the NetCDF name with .csv)")
    p.add_argument("--plot", nargs="?", const=True, default=None, metavar="NAME",
                   help="also draw tip deflection and energies (.png, .pdf, .svg; default "
                        "name: [output] plots, else the NetCDF name with .png)")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   dest="overrides",
                   help="override a scenario value (TOML syntax, e.g. mesh.elements=10; a "
                        "bare word is a string; SECTION.KEY= removes the key); repeatable")
    p.add_argument("--shape-times", type=parse_shape_times, default=None, metavar="T,T,..|N",
                   dest="shape_times",
                   help="instants of the tether-shape figure: times in seconds separated "
                        "by commas (0,600,1200; the nearest output times), or a count N of "
                        "equally spaced output times (default 5)")
    p.add_argument("--no-animation", action="store_true", dest="no_animation",
                   help="nonlinear model: do not write the animation of the tether shape "
                        "(NAME_animation.gif, a few seconds to draw)")
    add_quiet_option(p, "no progress bar and no summary on stdout")
    p.set_defaults(func=writes_files(run, uses=(*MODEL_SECTIONS, *RUN_SECTIONS, "output",
                                                "wind")))


def parse_shape_times(text: str) -> int | tuple[float, ...]:
    """``--shape-times``: a whole number is a count of instants; times in seconds are
    separated by commas (``0,600,1200``; one time: ``600,`` or ``600s``)."""
    text = text.strip()
    try:
        if "," not in text and not text.endswith("s"):
            count = int(text)
            if count < 1:
                raise ValueError
            return count
        times = tuple(float(v.strip().removesuffix("s")) for v in text.split(",")
                      if v.strip())
        if not times or not all(math.isfinite(v) for v in times):
            raise ValueError
        return times
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a count (5) or times in seconds separated by commas (0,600,1200), "
            f"got {text!r}") from None


def _shape_options(shape_times) -> dict:
    """The shape figures' keywords for a ``--shape-times`` value (None: their default)."""
    if shape_times is None:
        return {}
    return {"instants": shape_times} if isinstance(shape_times, int) \
        else {"times_s": shape_times}


def parse_overrides(items: list[str]) -> dict[str, dict]:
    """``["mesh.elements=10", ...]`` -> ``{"mesh": {"elements": 10}}`` (TOML values;
    an empty value gives ``None``, which removes the key)."""
    changes: dict[str, dict] = {}
    for item in items:
        key, sep, text = item.partition("=")
        section, dot, name = key.strip().partition(".")
        if not sep or not dot or not section or not name:
            raise ScenarioError(f"--set {item!r}: expected SECTION.KEY=VALUE")
        if not text.strip():
            value = None  # SECTION.KEY= removes the key
        else:
            try:
                value = tomllib.loads(f"v = {text.strip()}")["v"]
            except tomllib.TOMLDecodeError:
                value = text.strip()  # a bare word: a string
        changes.setdefault(section, {})[name.strip()] = value
    return changes


@dataclass(frozen=True)
class Outputs:
    """Where a run writes its files (``None``: not written)."""

    netcdf: Path | None = None
    csv: Path | None = None
    plot: Path | None = None
    summary: Path | None = None
    shapes3d: Path | None = None      # nonlinear model: the 3D shapes figure
    animation: Path | None = None     # nonlinear model: the animation (GIF)
    animate: bool = True              # nonlinear model: write the animation
    shapes: Path | None = None        # linear model: the tether-shape figure


def scenario_outputs(scenario, folder: Path, *, csv: bool | str | None = None,
                     plot: bool | str | None = None) -> Outputs:
    """Output paths inside ``folder`` (and the scenario's ``[output] directory`` within
    it when the file gives one): the ``[output]`` files, plus the CSV / the figure when
    ``csv`` / ``plot`` is true (the default name) or a file name."""
    out = scenario["output"]
    given = scenario.raw.get("output", {}).get("directory")
    if given:
        folder = Path(folder) / Path(str(given)).expanduser()
    stem = Path(out["netcdf"]).stem if out["netcdf"] else "results"

    def pick(name, flag, suffix) -> Path | None:
        if isinstance(flag, str):
            return folder / flag
        if flag:
            return folder / (name if name else stem + suffix)
        return folder / name if name else None

    shapes = folder / f"{stem}_shapes.png" if scenario["model"]["kind"] != "nonlinear" \
        else None  # the nonlinear model draws its shapes as its figure
    return Outputs(folder / out["netcdf"] if out["netcdf"] else None,
                   pick(out["csv"], csv, ".csv"), pick(out["plots"], plot, ".png"),
                   shapes=shapes)


def model_outputs(scenario, outputs: Outputs) -> Outputs:
    """``outputs`` as the scenario's model writes them: unchanged for the linear model;
    for ``[model] kind = "nonlinear"`` the NetCDF and always the tether-shape figure
    (default name: the NetCDF name with ``_shapes.png``), the 3D shapes
    (``_shapes3d.png``) and, when ``outputs.animate``, the animation
    (``_animation.gif``); no CSV."""
    if scenario["model"]["kind"] != "nonlinear":
        return outputs
    if outputs.shapes3d is None:
        stem = outputs.netcdf.stem if outputs.netcdf is not None else "results"
        folder = outputs.netcdf.parent if outputs.netcdf is not None else Path(".")
        outputs = replace(outputs, shapes3d=folder / f"{stem}_shapes3d.png",
                          animation=(folder / f"{stem}_animation.gif" if outputs.animate
                                     else None))
    if outputs.csv is not None:
        raise InputError(f"{scenario.source}: the nonlinear model ([model] kind = "
                         "\"nonlinear\") writes NetCDF and the shape figure, no CSV; "
                         "drop --csv / [output] csv")
    if outputs.netcdf is None:
        raise InputError(f"{scenario.source}: nothing to write: [output] netcdf is false "
                         "(the nonlinear model writes its NetCDF)")
    if outputs.plot is None:
        outputs = replace(outputs, plot=outputs.netcdf.with_name(
            outputs.netcdf.stem + "_shapes.png"))
    return outputs


def run_scenario_to_files(scenario, outputs: Outputs, *, quiet: bool = False,
                          description: str = "simulate", shape_times=None):
    """Integrate ``scenario``, write ``outputs``; return ``(dataset, summary text)``.
    ``shape_times``: a count of instants or times [s] for the shape figures."""
    from ..plots import (  # noqa: PLC0415 - imports matplotlib
        deflection_shapes_figure,
        figure_format,
        plot_simulation,
        save_figure,
        shape_instants,
    )
    if outputs.netcdf is None and outputs.csv is None and outputs.plot is None:
        raise InputError(f"{scenario.source}: nothing to write: [output] netcdf is false; "
                         "give --csv or --plot, or set [output] netcdf")
    outputs = model_outputs(scenario, outputs)
    if outputs.plot is not None:
        figure_format(outputs.plot)  # refuse an unknown image format before the run
    # refuse before the run, not after it: existing files, one path twice, inputs
    check_outputs(outputs.netcdf, outputs.csv, outputs.plot, outputs.summary,
                  outputs.shapes3d, outputs.animation, outputs.shapes)
    if shape_times is not None and not isinstance(shape_times, int):
        # a shape time outside the run's span: refused now, not after the run
        t0_s, t1_s = scenario.integrator_options(scenario.build_deployment())["t_span_s"]
        shape_instants(np.array([t0_s, t1_s]), times_s=shape_times)
    if scenario["model"]["kind"] == "nonlinear":
        return _run_nonlinear(scenario, outputs, quiet=quiet, description=description,
                              shape_times=shape_times)
    start = time.perf_counter()
    with progress_bar(description=description, quiet=quiet) as callback:
        runners = [sec.run_by for sec in sections()
                   if sec.run_by is not None and sec.name in scenario]
        if runners:  # e.g. [wind]: tip force, added mass and the starting equilibrium
            ds = runners[0](scenario, callback=callback).to_dataset()
        else:
            ds = to_dataset(run_scenario(scenario, callback=callback),
                            attrs=scenario.as_attrs(), scenario_text=scenario_text(scenario))
    wall = time.perf_counter() - start
    ds.attrs["wall_time_s"] = wall
    text = summary(ds, wall_time=wall)
    if outputs.netcdf is not None:
        write_netcdf(ds, outputs.netcdf)
    if outputs.csv is not None:
        write_csv(ds, outputs.csv)
    if outputs.plot is not None:
        save_figure(plot_simulation(ds), outputs.plot)
    if outputs.shapes is not None:
        save_figure(deflection_shapes_figure(
            ds, title=f"{Path(str(scenario.source)).stem}: tether shapes",
            **_shape_options(shape_times)), outputs.shapes)
    if outputs.summary is not None:
        with atomic_path(outputs.summary) as tmp:
            tmp.write_text(text + "\n")
    return ds, text


def nonlinear_summary(ds, *, wall_time: float) -> str:
    """A few lines describing a nonlinear run: the final state, events, steps."""
    r = ds["aerostat_position_m"].values[-1]
    t_end = float(ds["time"].values[-1])
    event = ds.attrs.get("event", "none")
    lines = [
        f"model:               nonlinear, {ds.attrs.get('n_elements')} elements, wind "
        f"{ds.attrs.get('wind', 'none')}",
        f"deployment:          {ds.attrs.get('deployment', '')}",
        f"simulated:           {t_end:.6g} s, final length {float(ds['length_m'][-1]):.6g} m",
        f"aerostat altitude:   {float(r[2]):.6g} m",
        f"blow-by:             {float(np.hypot(r[0], r[1])):.6g} m",
        f"winch angle:         {float(ds['winch_angle_deg'][-1]):.4f} deg from vertical",
        f"winch tension:       {float(ds['winch_tension_n'][-1]) / 1e3:.6g} kN",
        f"events:              {'none' if event == 'none' else ds.attrs.get('message')}",
        f"steps:               {ds.attrs.get('nsteps', 0)} accepted, "
        f"{ds.attrs.get('nrejected', 0)} rejected, {ds.attrs.get('nnewton', 0)} Newton "
        "iterations (generalized-alpha)",
        f"status:              {ds.attrs.get('message', '')}",
        f"wall time:           {wall_time:.3g} s",
    ]
    return "\n".join(lines)


def _run_nonlinear(scenario, outputs: Outputs, *, quiet: bool, description: str,
                   shape_times=None):
    """:func:`run_scenario_to_files` for ``[model] kind = "nonlinear"``."""
    from ..nlintegrate import simulate_nonlinear  # noqa: PLC0415
    from ..plots import save_figure, tether_shapes_figure  # noqa: PLC0415 - imports matplotlib
    from ..shapes3d import shapes_3d_figure, write_animation  # noqa: PLC0415 - matplotlib
    model = scenario.build_nonlinear()
    opts = scenario.nonlinear_integrator_options(model)
    start = time.perf_counter()
    with progress_bar(description=description, quiet=quiet) as callback:
        sol = simulate_nonlinear(model, callback=callback, **opts)
    wall = time.perf_counter() - start
    ds = sol.to_dataset(scenario_text=scenario_text(scenario))
    ds.attrs.update(netcdf_attrs(scenario.as_attrs()))
    ds.attrs["wall_time_s"] = wall
    text = nonlinear_summary(ds, wall_time=wall)
    write_netcdf(ds, outputs.netcdf)
    title = f"{Path(scenario.source).stem}: nonlinear tether shapes"
    save_figure(tether_shapes_figure(ds, title=title, **_shape_options(shape_times)),
                outputs.plot)
    if outputs.shapes3d is not None:
        save_figure(shapes_3d_figure(ds, title=title + " in 3D"), outputs.shapes3d)
    if outputs.animation is not None:
        write_animation(ds, outputs.animation,
                        title=f"{Path(scenario.source).stem}: nonlinear run")
    if outputs.summary is not None:
        with atomic_path(outputs.summary) as tmp:
            tmp.write_text(text + "\n")
    return ds, text


def run(args: argparse.Namespace) -> int:
    """Run the subcommand; exit status 1 when the integration failed."""
    scenario = load_scenario(args.scenario)
    if args.overrides:
        scenario = scenario.updated(parse_overrides(args.overrides))
    outputs = scenario_outputs(scenario, output_folder(args.out, scenario_name(args.scenario)),
                               csv=args.csv, plot=args.plot)
    outputs = model_outputs(scenario, replace(outputs, animate=not args.no_animation))
    ds, text = run_scenario_to_files(scenario, outputs, quiet=args.quiet,
                                     shape_times=args.shape_times)
    if not args.quiet:
        print(text)
        for p in (outputs.netcdf, outputs.csv, outputs.plot, outputs.shapes, outputs.shapes3d,
                  outputs.animation):
            if p is not None:
                print(f"wrote {p}")
    if int(ds.attrs["status"]) < 0:
        print(f"tetherdyn: error: integration failed: {ds.attrs['message']}", file=sys.stderr)
        return 1
    return 0
