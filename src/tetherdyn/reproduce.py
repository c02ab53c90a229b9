"""Reproduce every figure of the paper (Figs. 2-17) from the scenario files.

The registry :data:`FIGURES` maps a paper figure number to a :class:`FigureSpec`: what
the paper's figure shows, its panels, the scenario files it is computed from
(``scenarios/figNN_*.toml``) and the function that draws it (in
:mod:`tetherdyn.paper.figures`). :func:`reproduce` runs the figures in parallel worker
processes and writes, for each figure ``N`` into the output directory:

* ``figN.png`` (or one ``figNx.png`` per panel ``x`` when the figure function draws the
  panels separately) - the image;
* ``figN.nc`` - every curve, point set and colour map that was plotted, as a tidy
  CF-1.10 dataset (:func:`plotted_data`: one dimension per abscissa, named after it,
  with its coordinate; variables named after the ordinate quantity and unit, the
  curves of one axes stacked on a dimension of their legend values - mode number,
  buoyancy, rate, case - with ``units`` and ``long_name``; marker lines such as
  critical times as scalars), so the numbers behind each picture can be checked
  without reading pixels;
* ``figN_results.nc`` - for the figures whose function returns one, the labelled
  results it computed (deployment chart, sweep, forced response, case study);
* ``manifest.json`` - for every figure: files, wall time [s], status and message.

A figure function takes the scenario path (or list of paths, in panel order) and
keyword options it declares among ``mesh`` (number of elements, for fast runs) and
``reduced`` (a cheaper run: coarse mesh, fewer sweep points). It returns a matplotlib
``Figure``, a sequence or mapping of figures (one per panel), optionally paired with an
``xarray.Dataset`` of the data it computed: ``(figure_or_figures, dataset)``.

Threads: each worker process (``jobs > 1``) starts with single-threaded BLAS/LAPACK
(:func:`tetherdyn.threads.limit_worker_threads`, by ``threadpoolctl``): ``jobs``
workers, each with OpenBLAS's default of one thread per core, would oversubscribe the
CPUs on the small matrices of the figures. ``TETHERDYN_BLAS_THREADS`` sets another
count per worker (``0``: the libraries' default).

Memory: the figures' computations (time integrations, static solves) use the NumPy
kernels (:data:`FIGURE_KERNELS`)
unless ``TETHERDYN_KERNELS`` names the compiled ones, which add about 110 MB to every
process (numba's import and the first call of its cached kernels: a worker would peak
near 390 MB instead of 270 MB) and save 10-20 % of the time (``docs/performance.md``).
After each figure its memory is collected and the freed C heap handed back to the
operating system (:func:`release_memory`), so a worker's peak is that of its largest
figure, not the sum of what the figures before it left behind.
"""

from __future__ import annotations

import contextlib
import ctypes
import gc
import inspect
import json
import multiprocessing
import os
import re
import signal
import sys
import time
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass, field
from pathlib import Path

import matplotlib
import numpy as np
import xarray as xr
from matplotlib.collections import PathCollection, QuadMesh
from matplotlib.figure import Figure

from . import integrate
from .errors import InputError
from .paper import figures
from .plots import save_figure
from .progress import progress_bar
from .results import atomic_path, cf_attrs, write_netcdf
from .threads import limit_worker_threads

__all__ = [
    "FigureSpec",
    "FigureRecord",
    "FIGURES",
    "SCENARIO_DIR",
    "figure_numbers",
    "scenario_files",
    "plotted_data",
    "run_figure",
    "run_figures",
    "reproduce",
    "FIGURE_KERNELS",
    "release_memory",
]

SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"
"""Directory of the packaged scenario files (one or more ``figNN_*.toml`` per figure)."""


@dataclass(frozen=True)
class FigureSpec:
    """One figure of the paper.

    Attributes
    ----------
    number:
        The paper's figure number.
    title:
        What the paper's figure shows (its caption, shortened).
    panels:
        Panel letter -> what the panel shows.
    function:
        The function that draws the figure (see :mod:`tetherdyn.paper.figures`).
    time_domain:
        True when the figure integrates the equations of motion in time.
    scenario_names:
        Scenario file names when they do not follow the ``figNN_*.toml`` pattern (a
        figure drawn from the runs of another figure names that figure's files).
    """

    number: int
    title: str
    panels: Mapping[str, str]
    function: Callable
    time_domain: bool = False
    scenario_names: tuple[str, ...] = ()

    @property
    def stem(self) -> str:
        """Base name of the figure's files, e.g. ``fig10``."""
        return f"fig{self.number}"


def _spec(number, title, panels, function, *, time_domain=False, scenarios=()):
    return FigureSpec(number=number, title=title, panels=dict(panels), function=function,
                      time_domain=time_domain,
                      scenario_names=tuple(scenarios))


_RATE = "constant rate vt = 5e-4"
# Figures drawn from the same runs as another figure share its scenario files.
_FIG2 = ("fig02a_lengthening_rate.toml", "fig02b_shortening_rate.toml",
         "fig02c_lengthening_acceleration.toml", "fig02d_shortening_acceleration.toml")
_ACC = "constant acceleration at = 5e-7"
FIGURES: dict[int, FigureSpec] = {s.number: s for s in [
    _spec(2, "Tip response of the finite-element solution with the WKB envelope A0",
          {"a": f"lengthening, {_RATE}", "b": f"shortening, {_RATE}",
           "c": f"lengthening, {_ACC}", "d": f"shortening, {_ACC}"},
          figures.figure_2, time_domain=True),
    _spec(3, "First natural frequency: finite elements and the one-mode estimate psibar",
          {"a": f"lengthening, {_RATE}", "b": f"shortening, {_RATE}",
           "c": f"lengthening, {_ACC}", "d": f"shortening, {_ACC}"},
          figures.figure_3, scenarios=_FIG2),
    _spec(4, "First eigenmode shape (finite elements) against sin(pi z / 2)",
          {"a": "mode shape on z = x / L"},
          figures.figure_4, scenarios=_FIG2[:1]),
    _spec(5, "Energy of the first eigenmode: finite elements and the WKB energy",
          {"a": f"lengthening, {_RATE}", "b": f"shortening, {_RATE}",
           "c": f"lengthening, {_ACC}", "d": f"shortening, {_ACC}"},
          figures.figure_5, time_domain=True, scenarios=_FIG2),
    _spec(6, "Nodal displacements of an ascent at vt = 0.0175 through divergence",
          {"a": "lower nodes", "b": "lower nodes near onset", "c": "upper nodes",
           "d": "upper nodes near onset"},
          figures.figure_6, time_domain=True),
    _spec(7, "Deflection of node 2 and total energy for ascents at vt = 0.2 ... 0.5",
          {"a": "vt = 0.2", "b": "vt = 0.3", "c": "vt = 0.4", "d": "vt = 0.5"},
          figures.figure_7, time_domain=True),
    _spec(8, "Total, kinetic and potential energy for ascents at vt = 0.2 and 0.3",
          {"a": "vt = 0.2", "b": "vt = 0.3"},
          figures.figure_8, time_domain=True,
          scenarios=("fig07a_ascent_vt02.toml", "fig07b_ascent_vt03.toml")),
    _spec(9, "Real and imaginary parts of the first three eigenvalues, ascent",
          {"a": "vt = 0.2", "b": "vt = 0.3", "c": "vt = 0.4", "d": "vt = 0.5"},
          figures.figure_9),
    _spec(10, "Deployment charts",
          {"a": "stability boundary t*(vt) in the (tbar, vt) plane",
           "b": "maximum safe elevation h*(vt) for several buoyancies"},
          figures.figure_10),
    _spec(11, "Real and imaginary parts of the first three eigenvalues, descent",
          {"a": "vt = -1e-4", "b": "vt = -1e-3"},
          figures.figure_11),
    _spec(12, "Aerostat deflection relative to the changing length, q_end / l, descent",
          {"a": "vt = -1e-4", "b": "vt = -1e-3"},
          figures.figure_12, time_domain=True),
    _spec(13, "Steady wind: the air-speed profile and the tip response, ascent vt = 0.0025",
          {"a": "steady air-speed profile", "b": "tip deflection"},
          figures.figure_13, time_domain=True),
    _spec(14, "Harmonic gust u = 0.1 sin(w t) during an ascent at vt = 0.0025",
          {"a": "first three natural frequencies",
           "b": "tip response at one gust frequency (paper: 0.0075)",
           "c": "total energy", "d": "frequency-response surface"},
          figures.figure_14, time_domain=True),
    _spec(15, "Harmonic gust u = 0.1 sin(w t) during a descent at |vt| = 0.0025",
          {"a": "first three natural frequencies", "b": "tip response at w = 0.1",
           "c": "total energy", "d": "frequency-response surface"},
          figures.figure_15, time_domain=True),
    _spec(16, "Case study I: ascent at 1.2 m/s with smooth start and stop to 5 km",
          {"a": "steady air-speed profile", "b": "tip deflection", "c": "ascent rate",
           "d": "first three eigenvalues"},
          figures.figure_16, time_domain=True, scenarios=("case_study_1.toml",)),
    _spec(17, "Case study II: the same ascent aimed at 12 km",
          {"a": "tip deflection", "b": "first three eigenvalues"},
          figures.figure_17, time_domain=True, scenarios=("case_study_2.toml",)),
]}


# Scheduling: figures drawn from the same runs go to one worker, which computes the runs
# once (figures.shared_runs); tasks start longest first, by these measured seconds
# (`tetherdyn reproduce --jobs 1`, the scenarios' meshes, NumPy kernels; a figure not
# listed counts by its kind).
_SHARED_RUNS: tuple[tuple[int, ...], ...] = ((2, 3, 4, 5),)
_ESTIMATED_SECONDS = {2: 4.5, 3: 0.7, 4: 0.2, 5: 1.1, 6: 1.3, 7: 1.3, 8: 0.6, 9: 3.1,
                      10: 0.7, 11: 1.9, 12: 1.8, 13: 1.7, 14: 2.9, 15: 1.8, 16: 1.2,
                      17: 1.4}


def _tasks(numbers: Sequence[int]) -> list[tuple[int, ...]]:
    """Groups of figures to run in one worker, longest first."""
    tasks, placed = [], set()
    for n in numbers:
        if n in placed:
            continue
        group = next((g for g in _SHARED_RUNS if n in g), (n,))
        task = tuple(m for m in group if m in numbers and m not in placed)
        placed.update(task)
        tasks.append(task)

    def cost(task):
        return sum(_ESTIMATED_SECONDS.get(m, 5.0 if FIGURES[m].time_domain else 2.0)
                   for m in task)

    return sorted(tasks, key=cost, reverse=True)


def run_figures(numbers: Sequence[int], out_dir: Path | str, *, mesh: int | None = None,
                reduced: bool = False, scenario_dir: Path | None = None) -> list[FigureRecord]:
    """:func:`run_figure` (with its ``mesh``, ``reduced`` and ``scenario_dir``) for each of
    ``numbers`` in turn, sharing the runs they have in common
    (:func:`tetherdyn.paper.figures.shared_runs`)."""
    with figures.shared_runs():
        return [run_figure(n, out_dir, mesh=mesh, reduced=reduced, scenario_dir=scenario_dir)
                for n in numbers]


def figure_numbers() -> list[int]:
    """The paper's figure numbers this module reproduces, in order."""
    return sorted(FIGURES)


def _spec_for(number: int) -> FigureSpec:
    try:
        return FIGURES[int(number)]
    except (KeyError, ValueError, TypeError):
        known = ", ".join(str(n) for n in figure_numbers())
        raise InputError(f"no paper figure {number!r}; choose from {known}") from None


def scenario_files(number: int, directory: Path | None = None) -> list[Path]:
    """Scenario files of figure ``number``: ``figNN_*.toml`` (or ``figN_*``), sorted, or
    the spec's :attr:`~FigureSpec.scenario_names` (those that exist)."""
    spec = _spec_for(number)
    d = Path(directory) if directory is not None else SCENARIO_DIR
    if spec.scenario_names:
        return [d / name for name in spec.scenario_names if (d / name).exists()]
    pat = re.compile(rf"^fig0*{spec.number}([a-z]*)(_.*)?\.toml$")
    return sorted(p for p in d.glob("*.toml") if pat.match(p.name))


# --------------------------------------------------------------------- plotted data
_UNIT = re.compile(r"\[([^\]]*)\]")
_KNOWN_AXES = {  # axis label -> (name, units, long_name)
    "time [s]": ("time", "s", "time", "time"),
    "time tbar = t c / L0": ("tbar", "1", "nondimensional time tbar = t c / L0", "tbar"),
    "tbar": ("tbar", "1", "nondimensional time tbar = t c / L0", "tbar"),
    "z = x / L": ("zeta", "1", "position along the tether z = x / L", "zeta"),
    "rate vt": ("rate_nondim", "1", "nondimensional deployment rate vt = (dL/dt) / c",
                "rate"),
    "critical time tbar*": ("critical_time_nondim", "1",
                            "nondimensional critical time tbar* = t* c / L0",
                            "critical_time"),
}


def _slug(text: str) -> str:
    return re.sub(r"[^0-9a-z]+", "_", text.lower()).strip("_")


def _quantity(label: str, fallback: str) -> tuple[str, str, str, str]:
    """``(name, units, long_name, base)`` of an axis label ``"long name [unit]"``: the
    name is the base with the unit (:func:`_units_slug`); a label without a unit is
    nondimensional (units ``"1"``, name ending ``_nondim``)."""
    text = " ".join(str(label).split())
    if text in _KNOWN_AXES:
        return _KNOWN_AXES[text]
    m = _UNIT.search(text)
    units = m.group(1).strip() if m else "1"
    long_name = _UNIT.sub("", text).strip() or fallback
    base = _slug(long_name.split("=")[0]) or _slug(fallback) or "value"
    return f"{base}_{_units_slug(units)}", units, long_name, base


def _legend(artist) -> str:
    label = str(artist.get_label() or "")
    return "" if label.startswith("_") else label


def _label_of(ax, parent, which: str) -> str:
    """The x or y label of ``ax``, else of an axes sharing that axis, else (x only) the
    parent's: twin axes carry no label of the shared axis, an inset axes none of the
    time axis it shares with its parent (its ordinate is named by its title)."""
    label = getattr(ax, f"get_{which}label")()
    if label:
        return label
    shared = ax.get_shared_x_axes() if which == "x" else ax.get_shared_y_axes()
    for other in shared.get_siblings(ax):
        if getattr(other, f"get_{which}label")():
            return getattr(other, f"get_{which}label")()
    return parent.get_xlabel() if which == "x" and parent is not ax else ""


def _colorbar_label(mappable) -> str:
    cb = getattr(mappable, "colorbar", None)
    if cb is None:
        return ""
    return cb.ax.get_ylabel() or cb.ax.get_xlabel()


def _unique(name: str, taken) -> str:
    out, k = name, 2
    while out in taken:
        out, k = f"{name}_{k}", k + 1
    return out


_PART = re.compile(r"^(?P<key>.*?[^\s=])\s*(?:=\s*|\s+)(?P<value>[-+]?(?:\d+\.?\d*|\.\d+)"
                   r"(?:[eE][-+]?\d+)?)\s*(?P<unit>[^\s()]*)$")


def _identity(artist) -> str:
    """What tells a curve from the others: its ``gid`` (set by the plotting code where
    the legend names only some curves, e.g. ``"F_b = 400 kN, continuum"``, or none,
    e.g. the imaginary parts of ``"mode 2"``), else its legend entry."""
    gid = artist.get_gid() if hasattr(artist, "get_gid") else None
    return str(gid) if gid else _legend(artist)


def _parts(identity: str) -> tuple[dict[str, tuple[float, str]], str]:
    """The legend values of a curve identity: ``{key: (value, unit)}`` for each part
    ``"key = value unit"`` or ``"key value"`` (``"F_b = 400 kN"``, ``"mode 2"``,
    ``"vt = 0.2"``) and the rest as the case (``"continuum"``, ``"FE envelope"``)."""
    values, case = {}, []
    for part in (p.strip() for p in identity.split(",")):
        m = _PART.match(part)
        if m and m["key"] not in values:
            values[m["key"]] = (float(m["value"]), m["unit"] or "1")
        elif part:
            case.append(part)
    return values, ", ".join(case)


def plotted_data(figs, *, title: str = "", panels: Mapping[str, str] | None = None,
                 attrs: Mapping[str, object] | None = None):
    """Every curve, point set and colour map plotted in ``figs``, as a tidy, labelled
    ``xarray.Dataset``.

    ``figs`` is a figure or a sequence of ``(panel, figure)`` pairs (panel ``""`` for a
    figure drawn whole). The quantity on each axis is read from its label (``"name
    [unit]"``; a label without a unit is nondimensional and its name ends ``_nondim``,
    nondimensional time is ``tbar``, time in seconds ``time``); ``_<panel>`` ends every
    name of a figure drawn panel by panel.

    * Each abscissa is a dimension named after its quantity (``time``, ``tbar``,
      ``zeta``, ...; a count for a second set of values) with its values as the
      coordinate.
    * The curves of one axes are variables named after the ordinate quantity and unit
      (``re_lambda_nondim``, ``maximum_safe_elevation_km``). Curves plotted against the
      same abscissa values share one variable, with the legend values on a curve
      dimension: named after the one value that tells them apart (``mode``, ``f_b``,
      ``vt``), with that value as the coordinate and its unit, or else ``curve``
      (numbered) with one coordinate per legend value (``f_b``, ``case`` such as
      ``continuum``). Curves of equal length on different abscissa values (one per
      buoyancy) form one variable on ``(curve, point)`` with the abscissa as a 2-D
      coordinate. Every curve dimension ``D`` has the legend entries as coordinate
      ``D_label``; the curve's identity comes from its legend entry, or the plotting
      code's ``gid`` where the legend names only some curves (an unnamed curve among
      named ones is ``curve k``).
    * Vertical and horizontal marker lines (critical times, gust frequencies) are
      scalar variables in the units of their axis, named after their legend entry
      (once per panel).
    * A colour map is a 2-D variable on its two axes' coordinates.

    Every variable and coordinate has ``units`` and ``long_name``; variables carry the
    ``panel``, ``axes_index``, ``axes_title``, ``xlabel`` and ``ylabel`` they were drawn
    with, ``abscissa`` and ``ordinate`` (the names of what was plotted on x and on y:
    curves sharing one ordinate, such as t*(v) drawn with v upwards, are a variable of
    the abscissa quantity on the ordinate's dimension), and ``label`` for a single
    curve or marker. ``panels`` (letter -> what it shows) gives the ``panel``
    coordinate; ``title`` and ``attrs`` the dataset's attributes (:func:`results.cf_attrs`).
    """
    pairs = [("", figs)] if isinstance(figs, Figure) else list(figs)
    data: dict[str, xr.Variable] = {}
    coords: dict[str, xr.Variable] = {}
    grids: dict[tuple, str] = {}

    def taken() -> set[str]:
        return set(data) | set(coords)

    def axis(panel, quantity, values) -> str:
        """The dimension of an abscissa (one per distinct array and panel)."""
        name, units, long_name, _ = quantity
        key = (panel, name, values.tobytes())
        if key not in grids:
            dim = _unique(f"{name}_{panel}" if panel else name, taken())
            coords[dim] = xr.Variable(dim, values, {"units": units, "long_name": long_name})
            grids[key] = dim
        return grids[key]

    def points(panel, n) -> str:
        key = (panel, "point", n)
        if key not in grids:
            dim = _unique(f"point_{panel}" if panel else "point", taken())
            coords[dim] = xr.Variable(dim, np.arange(n), {
                "units": "1", "long_name": "sample number along the curve"})
            grids[key] = dim
        return grids[key]

    def abscissa_2d(panel, quantity, dims, values) -> str:
        """A 2-D abscissa coordinate; a variable of the same values becomes it."""
        name, units, long_name, _ = quantity
        key = (panel, name, dims, values.tobytes())
        if key not in grids:
            base = f"{name}_{panel}" if panel else name
            old = data.get(base)
            if old is not None and old.dims == dims and np.array_equal(
                    old.values, values, equal_nan=True):
                coords[base] = data.pop(base)    # plotted on x elsewhere: a coordinate
                grids[key] = base
            else:
                dim = _unique(base, taken())
                coords[dim] = xr.Variable(dims, values,
                                          {"units": units, "long_name": long_name})
                grids[key] = dim
        return grids[key]

    def curve_dim(panel, identities) -> str:
        """The dimension telling the curves of one variable apart (see above)."""
        key = (panel, "curve", tuple(identities))
        if key in grids:
            return grids[key]
        sfx = f"_{panel}" if panel else ""
        parsed = [_parts(i) for i in identities]
        keys = [k for k in parsed[0][0] if all(k in p[0] for p in parsed)]
        cases = [p[1] for p in parsed]
        varying = [k for k in keys if len({p[0][k][0] for p in parsed}) > 1]
        own = {}
        if len(varying) == 1 and len(set(cases)) == 1 \
                and len({p[0][varying[0]][0] for p in parsed}) == len(parsed):
            k = varying[0]
            dim = _unique(f"{_slug(k)}{sfx}", taken())
            vals = np.array([p[0][k][0] for p in parsed])
            if np.all(vals == np.round(vals)):
                vals = vals.astype(int)
            coords[dim] = xr.Variable(dim, vals, {"units": parsed[0][0][k][1],
                                                  "long_name": k})
        else:
            dim = _unique(f"curve{sfx}", taken())
            coords[dim] = xr.Variable(dim, np.arange(1, len(parsed) + 1), {
                "units": "1", "long_name": "curve number"})
            for k in keys:
                own[f"{_slug(k)}{sfx}"] = xr.Variable(
                    dim, np.array([p[0][k][0] for p in parsed]),
                    {"units": parsed[0][0][k][1], "long_name": k})
            if any(cases) and cases != list(identities):
                own[f"case{sfx}"] = xr.Variable(dim, np.array(cases, dtype=str), {
                    "units": "1", "long_name": "case (model or quantity) of the curve"})
        own[f"{dim}_label"] = xr.Variable(dim, np.array(identities, dtype=str), {
            "units": "1", "long_name": "legend entry of the curve"})
        for name, var in own.items():
            coords[_unique(name, taken())] = var
        grids[key] = dim
        return dim

    def add(base, var_attrs, dims, values) -> str:
        name = _unique(base, taken())
        if "abscissa" in var_attrs:
            var_attrs = {"ordinate": name, **var_attrs}
        data[name] = xr.Variable(dims, values, var_attrs)
        return name

    for panel, fig in pairs:
        index = 0
        sfx = f"_{panel}" if panel else ""
        markers: set[tuple] = set()
        for parent in fig.axes:
            for ax in (parent, *getattr(parent, "child_axes", ())):
                if getattr(ax, "_colorbar", None) is not None \
                        or not (ax.get_lines() or ax.collections):
                    continue
                xq = _quantity(_label_of(ax, parent, "x"), "abscissa")
                yq = _quantity(_label_of(ax, parent, "y"), ax.get_title() or "value")
                where = {"panel": panel, "axes_index": index,
                         "axes_title": ax.get_title() or parent.get_title() or "",
                         "xlabel": _label_of(ax, parent, "x"),
                         "ylabel": _label_of(ax, parent, "y")}
                index += 1
                artists = [(line, np.asarray(line.get_xydata(), dtype=float))
                           for line in ax.get_lines()]
                artists += [(c, np.asarray(c.get_offsets(), dtype=float))
                            for c in ax.collections if isinstance(c, PathCollection)]
                curves = []
                for artist, xy in artists:
                    if xy.size == 0:
                        continue
                    label = _legend(artist)
                    trans = artist.get_transform()
                    on_x, on_y = trans.contains_branch_seperately(ax.transData)
                    vertical = xy.shape[0] == 2 and xy[0, 0] == xy[1, 0] and on_x \
                        and not on_y
                    horizontal = xy.shape[0] == 2 and xy[0, 1] == xy[1, 1] and on_y \
                        and not on_x
                    if vertical or horizontal:
                        q, value = (xq, xy[0, 0]) if vertical else (yq, xy[0, 1])
                        if (label, q[0], value) in markers:
                            continue                 # the same line on a second axes
                        markers.add((label, q[0], value))
                        stem = _slug(label) or f"{q[3]}_marker"
                        add(f"{stem}_{_units_slug(q[1])}{sfx}",
                            {**where, "label": label, "units": q[1],
                             "long_name": label or q[2],
                             "marker": "vertical line" if vertical else "horizontal line"},
                            (), value)
                        continue
                    curves.append((_identity(artist), xy))
                base = f"{yq[0]}{sfx}"
                groups: dict[bytes, list] = {}
                for ident, xy in curves:
                    groups.setdefault(xy[:, 0].tobytes(), []).append((ident, xy))
                ids = [i for i, _ in curves]
                distinct = all(ids) and len(set(ids)) == len(ids)
                if len(groups) > 1 and distinct \
                        and len({xy[:, 1].tobytes() for _, xy in curves}) == 1:
                    # one ordinate for every curve (t*(v) plotted with v upwards): the
                    # ordinate is the dimension, the abscissa quantity the variable
                    dim = axis(panel, yq, curves[0][1][:, 1])
                    cdim = curve_dim(panel, ids)
                    name = f"{xq[0]}{sfx}"
                    add(name, {**where, "units": xq[1], "long_name": xq[2],
                               "abscissa": _unique(name, taken()), "ordinate": dim},
                        (cdim, dim), np.stack([xy[:, 0] for _, xy in curves]))
                    continue
                if len(groups) > 1 and len({xy.shape[0] for _, xy in curves}) == 1 \
                        and distinct:
                    # one curve per legend value, each on its own abscissa values
                    cdim = curve_dim(panel, ids)
                    pdim = points(panel, curves[0][1].shape[0])
                    x = abscissa_2d(panel, xq, (cdim, pdim),
                                    np.stack([xy[:, 0] for _, xy in curves]))
                    add(base, {**where, "units": yq[1], "long_name": yq[2],
                               "abscissa": x}, (cdim, pdim),
                        np.stack([xy[:, 1] for _, xy in curves]))
                    continue
                for members in groups.values():
                    dim = axis(panel, xq, members[0][1][:, 0])
                    mids = [i for i, _ in members]
                    if len(members) == 1:
                        ident = mids[0]
                        add(f"{yq[3]}_{_slug(ident)}_{_units_slug(yq[1])}{sfx}"
                            if ident and base in taken() else base,
                            {**where, "label": ident, "units": yq[1], "abscissa": dim,
                             "long_name": f"{yq[2]} ({ident})" if ident else yq[2]},
                            (dim,), members[0][1][:, 1])
                        continue
                    if not all(mids) or len(set(mids)) < len(mids):
                        mids = [m or f"curve {k + 1}" for k, m in enumerate(mids)]
                        mids = [m if m not in mids[:k] else f"{m}, curve {k + 1}"
                                for k, m in enumerate(mids)]
                    cdim = curve_dim(panel, mids)
                    add(base, {**where, "units": yq[1], "long_name": yq[2],
                               "abscissa": dim}, (cdim, dim),
                        np.stack([xy[:, 1] for _, xy in members]))
                for coll in ax.collections:
                    if not isinstance(coll, QuadMesh):
                        continue
                    vals = np.ma.filled(np.ma.asarray(coll.get_array(), dtype=float),
                                        np.nan)
                    cxy = np.asarray(coll.get_coordinates(), dtype=float)
                    ny, nx = cxy.shape[0] - 1, cxy.shape[1] - 1
                    if vals.size != ny * nx:
                        continue
                    mid = 0.25 * (cxy[:-1, :-1] + cxy[1:, :-1] + cxy[:-1, 1:] + cxy[1:, 1:])
                    xdim = axis(panel, xq, mid[0, :, 0])
                    ydim = axis(panel, yq, mid[:, 0, 1])
                    zq = _quantity(_colorbar_label(coll), "colour value")
                    add(f"{zq[0]}{sfx}", {**where, "label": _legend(coll), "units": zq[1],
                                         "long_name": zq[2], "abscissa": xdim},
                        (ydim, xdim), vals.reshape(ny, nx))
    letters = list(panels or {})
    if letters:
        coords["panel"] = xr.Variable("panel", letters,
                                      {"units": "1", "long_name": "panel of the figure"})
        coords["panel_description"] = xr.Variable(
            "panel", [str(panels[k]) for k in letters],
            {"units": "1", "long_name": "what the panel shows"})
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(attrs or {})
    if title:
        ds.attrs.setdefault("title", title)
    return ds


def _units_slug(units: str) -> str:
    """The suffix a variable name takes for ``units`` (``"m/s"`` -> ``"m_s"``;
    nondimensional ``"1"`` -> ``"nondim"``)."""
    return "nondim" if units in ("1", "") else _slug(units)


def _figure_lists(result) -> tuple[list[tuple[str, object]], object]:
    """Normalise a figure function's return value to ``([(suffix, Figure)], dataset)``."""
    dataset = None
    if isinstance(result, tuple) and len(result) == 2 and not isinstance(result[1], Figure) \
            and hasattr(result[1], "data_vars"):
        result, dataset = result
    if isinstance(result, Figure):
        return [("", result)], dataset
    if isinstance(result, Mapping):
        figs = [(str(k), v) for k, v in result.items() if isinstance(v, Figure)]
    elif isinstance(result, Sequence):
        figs = [(chr(ord("a") + k), v) for k, v in enumerate(result) if isinstance(v, Figure)]
    else:
        figs = []
    if not figs:
        raise TypeError(f"figure function returned {type(result).__name__}, not figures")
    if len(figs) == 1:
        figs = [("", figs[0][1])]
    return figs, dataset


def _call(func: Callable, scenarios: list[Path], *, mesh: int | None, reduced: bool):
    """Call a figure function with the scenario(s) and the options it declares."""
    params = inspect.signature(func).parameters
    kwargs = {}
    if "mesh" in params and mesh is not None:
        kwargs["mesh"] = mesh
    if "reduced" in params:
        kwargs["reduced"] = reduced
    positional = [p for p in params.values()
                  if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    args = []
    if positional:
        args.append(scenarios[0] if len(scenarios) == 1 else list(scenarios))
    return func(*args, **kwargs)


# --------------------------------------------------------------------------- running
FIGURE_KERNELS: str = integrate.kernel_name(None, fallback="numpy")
"""Kernels of the figures' time integrations, static solves and nonlinear models built
inside them (the default every one of them reads while a figure runs):
``$TETHERDYN_KERNELS``, else ``"numpy"``
(the compiled kernels cost about 110 MB per process and save 10-20 % of the time here).
The two paths agree to round-off per step (``tests/test_kernels.py``); the adaptive step
sequences, and so the results, then agree to the integration tolerance."""


@contextlib.contextmanager
def _figure_kernels():
    """Make :data:`FIGURE_KERNELS` the default of :func:`tetherdyn.integrate.simulate`
    inside the block (the figure functions take no kernels option); restored after."""
    saved = integrate.DEFAULT_KERNELS
    integrate.DEFAULT_KERNELS = FIGURE_KERNELS
    try:
        yield
    finally:
        integrate.DEFAULT_KERNELS = saved


def _malloc_trim():
    """glibc's ``malloc_trim`` (None on other C libraries and systems)."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        return ctypes.CDLL(None).malloc_trim
    except (OSError, AttributeError):
        return None


_MALLOC_TRIM = _malloc_trim()


def release_memory() -> None:
    """Collect unreachable objects and give the C heap's free pages back to the
    operating system (glibc's ``malloc_trim(0)``, where available).

    Large NumPy arrays freed by one figure otherwise stay resident: glibc raises its
    threshold for serving them from the heap after each large block it frees, and the
    heap's freed pages are not returned (60 MB after Figs. 9 and 14, docs/performance.md).
    """
    gc.collect()
    if _MALLOC_TRIM is not None:
        _MALLOC_TRIM(0)


@dataclass
class FigureRecord:
    """Outcome of one figure: files written (names relative to the output directory)."""

    number: int
    status: str = "pending"          # "ok" | "failed"
    message: str = ""
    images: list[str] = field(default_factory=list)
    data: list[str] = field(default_factory=list)
    scenarios: list[str] = field(default_factory=list)
    seconds: float = 0.0
    target: str = ""


def run_figure(number: int, out_dir: Path | str, *, mesh: int | None = None,
               reduced: bool = False, scenario_dir: Path | None = None) -> FigureRecord:
    """Make figure ``number`` into ``out_dir``; never raises for a failing figure.

    Parameters
    ----------
    mesh:
        Number of finite elements to use instead of each scenario's own (fast runs).
    reduced:
        Ask the figure function for a cheaper run (coarse mesh, fewer sweep points).

    Time integrations use :data:`FIGURE_KERNELS`; the figure's memory is released
    after it (:func:`release_memory`).
    """
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt  # noqa: PLC0415 - pyplot after backend

    spec = _spec_for(number)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rec = FigureRecord(number=spec.number)
    t0 = time.perf_counter()
    try:
        func = spec.function
        rec.target = f"{func.__module__}:{func.__name__}"
        scen = scenario_files(spec.number, scenario_dir)
        rec.scenarios = [p.name for p in scen]
        if not scen:
            want = ", ".join(spec.scenario_names) or f"fig{spec.number:02d}_*.toml"
            raise InputError(f"figure {spec.number}: no scenario file {want}")
        if mesh is not None and "mesh" not in inspect.signature(func).parameters:
            rec.message = "the figure function has no mesh option: scenario meshes used"
        with _figure_kernels():
            figs, dataset = _figure_lists(_call(func, scen, mesh=mesh, reduced=reduced))
        for suffix, fig in figs:
            name = f"{spec.stem}{suffix}.png"
            save_figure(fig, out / name)
            rec.images.append(name)
        text = "\n".join(f"# {p.name}\n{p.read_text()}" for p in scen)
        ds = plotted_data(figs, panels=spec.panels, attrs={
            **cf_attrs(f"tetherdyn reproduce: paper Fig. {spec.number}, {spec.title}",
                       created_by="tetherdyn.reproduce", scenario_text=text),
            "figure": spec.stem, "target": rec.target, "scenarios": ", ".join(rec.scenarios),
            "mesh": -1 if mesh is None else mesh, "reduced": int(reduced)})
        plt.close("all")
        write_netcdf(ds, out / f"{spec.stem}.nc")
        rec.data.append(f"{spec.stem}.nc")
        if dataset is not None:
            # the CF attributes every dataset carries, where the figure's results lack them
            dataset.attrs = {**cf_attrs(f"tetherdyn reproduce: results of paper Fig. "
                                        f"{spec.number}", created_by="tetherdyn.reproduce",
                                        scenario_text=text), **dataset.attrs}
            write_netcdf(dataset, out / f"{spec.stem}_results.nc")
            rec.data.append(f"{spec.stem}_results.nc")
        rec.status = "ok"
    except InputError as exc:
        rec.status = "failed"
        rec.message = str(exc)
    except Exception as exc:  # a failing figure must not stop the others
        rec.status = "failed"
        tb = traceback.extract_tb(exc.__traceback__)[-1]
        rec.message = (f"{type(exc).__name__}: {exc} "
                       f"({Path(tb.filename).name}:{tb.lineno})").replace("\n", " ")
    finally:
        plt.close("all")
        figs = dataset = ds = None       # the figure's objects go before the collection
        release_memory()
    rec.seconds = time.perf_counter() - t0
    return rec


@contextlib.contextmanager
def _progress(total: int, enabled: bool):
    """Yield ``advance(done)`` driving a figures bar on stderr (or doing nothing)."""
    with progress_bar(description="figures", quiet=not enabled, delay=0.0) as callback:
        def advance(done: int) -> None:
            if callback is not None:
                callback(float(done), done / total)

        yield advance


def _worker_init() -> None:
    """Start a worker: single-threaded BLAS; SIGINT ignored (the parent decides);
    SIGTERM/SIGHUP end it at once, or after the file being written is cleaned up
    (:func:`tetherdyn.results.atomic_path` defers them), so none is left half-written."""
    limit_worker_threads()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), _worker_exit)


def _worker_exit(signum, frame) -> None:
    os._exit(128 + signum)


def _stop_workers(ex: ProcessPoolExecutor, timeout: float = 5.0) -> None:
    """Terminate the pool's worker processes (SIGTERM, then SIGKILL after ``timeout``)
    and cancel what has not started: no orphan keeps writing figures."""
    procs = list((getattr(ex, "_processes", None) or {}).values())
    for proc in procs:
        with contextlib.suppress(Exception):
            proc.terminate()
    ex.shutdown(wait=False, cancel_futures=True)
    deadline = time.monotonic() + timeout
    for proc in procs:
        proc.join(max(0.0, deadline - time.monotonic()))
        if proc.is_alive():
            proc.kill()
            proc.join(1.0)


def reproduce(figures: Iterable[int] | None = None, *, out_dir: Path | str = "reproduce-out",
              jobs: int | None = None, mesh: int | None = None, reduced: bool = False,
              progress: bool = True, scenario_dir: Path | None = None) -> list[FigureRecord]:
    """Make the paper's figures in parallel; write ``manifest.json``; return the records.

    Parameters
    ----------
    figures:
        Paper figure numbers (default: all of :data:`FIGURES`).
    out_dir:
        Output directory (created).
    jobs:
        Worker processes (default: the number of CPUs); 1 runs in this process.
    mesh, reduced:
        Passed to :func:`run_figure`.
    """
    numbers = figure_numbers() if figures is None else [_spec_for(n).number for n in figures]
    numbers = list(dict.fromkeys(numbers))
    if mesh is not None and (not isinstance(mesh, int) or mesh < 2):
        raise InputError(f"mesh must be an integer number of elements >= 2, got {mesh!r}")
    jobs = (os.cpu_count() or 1) if jobs is None else int(jobs)
    if jobs < 1:
        raise InputError(f"jobs must be at least 1, got {jobs}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    records: dict[int, FigureRecord] = {}
    opts = dict(mesh=mesh, reduced=reduced, scenario_dir=scenario_dir)
    # Longest first (measured costs) so the pool finishes together; figures drawn from
    # the same runs in one task.
    tasks = _tasks(numbers)
    with _progress(len(numbers), progress) as advance:
        if jobs == 1 or len(tasks) == 1:
            for task in tasks:
                for rec in run_figures(task, out, **opts):
                    records[rec.number] = rec
                advance(len(records))
        else:
            ctx = multiprocessing.get_context("spawn")
            ex = ProcessPoolExecutor(max_workers=min(jobs, len(tasks)), mp_context=ctx,
                                     initializer=_worker_init)
            try:
                pending = {ex.submit(run_figures, task, out, **opts): task for task in tasks}
                while pending:
                    done, _ = wait(pending, return_when=FIRST_COMPLETED)
                    for fut in done:
                        task = pending.pop(fut)
                        try:
                            for rec in fut.result():
                                records[rec.number] = rec
                        except Exception as exc:  # the worker itself died
                            for n in task:
                                records[n] = FigureRecord(number=n, status="failed",
                                                          message=f"worker failed: {exc!r}")
                        advance(len(records))
            except BaseException:        # an interrupt: no worker goes on writing figures
                _stop_workers(ex)
                raise
            ex.shutdown(wait=True)
    result = [records[n] for n in numbers]
    manifest = {"wall_seconds": time.perf_counter() - t_start, "jobs": jobs, "mesh": mesh,
                "reduced": reduced, "figures": [asdict(r) for r in result]}
    with atomic_path(out / "manifest.json") as tmp:
        tmp.write_text(json.dumps(manifest, indent=2) + "\n")
    return result
