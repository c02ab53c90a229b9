"""Figures: one style, one way to save, and the simulation figures.

Figures are built on :class:`matplotlib.figure.Figure` with the Agg canvas (no
``pyplot``, no global backend switch, no display needed). Use :func:`new_figure` for a
figure in the package style and :func:`save_figure` to write it (atomically, like every
output file). Other modules add their own figure functions on these two helpers.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .errors import InputError
from .results import atomic_path

__all__ = [
    "STYLE", "style", "new_figure", "figure_format", "save_figure",
    "plot_simulation", "plot_tip", "plot_energies",
]

STYLE: dict[str, object] = {
    "font.size": 9.0,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "lines.linewidth": 1.2,
    "legend.frameon": False,
    "figure.dpi": 100,
    "savefig.dpi": 150,
    "savefig.bbox": "tight",
}
"""Matplotlib settings applied to every figure of the package."""


def style():
    """Context manager applying :data:`STYLE` (wrap figure building in it)."""
    import matplotlib as mpl  # noqa: PLC0415

    return mpl.rc_context(STYLE)


def new_figure(*, nrows: int = 1, ncols: int = 1, width: float = 6.4,
               height: float | None = None, sharex: bool = False):
    """A figure in the package style and its axes (an array when more than one).

    ``width`` and ``height`` are in inches; the height defaults to 2.6 in per row.
    """
    h = 2.6 * nrows if height is None else height
    with style():
        fig = Figure(figsize=(width, h), layout="constrained")
        FigureCanvasAgg(fig)
        axes = fig.subplots(nrows, ncols, sharex=sharex, squeeze=True)
    return fig, axes


def figure_format(path: str | Path) -> str:
    """The image format of ``path`` from its suffix (``png`` if none).

    Raises :class:`~tetherdyn.errors.InputError` for a format matplotlib cannot write;
    call it before a long computation whose figure goes to ``path``.
    """
    fmt = Path(path).suffix.lstrip(".").lower() or "png"
    supported = FigureCanvasAgg.get_supported_filetypes()
    if fmt not in supported:
        raise InputError(f"figure {path}: unknown image format {fmt!r}; use one of "
                         f"{', '.join(sorted(supported))}")
    return fmt


def save_figure(fig: Figure, path: str | Path, *, dpi: float | None = None) -> Path:
    """Write ``fig`` to ``path`` (format from the suffix: .png, .pdf, .svg) atomically."""
    dest = Path(path)
    fmt = figure_format(dest)
    if fig.canvas is None or not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    with style(), atomic_path(dest) as tmp:
        fig.savefig(tmp, format=fmt, dpi=dpi if dpi is not None else STYLE["savefig.dpi"])
    return dest


def _cases(da: xr.DataArray):
    """Yield ``(label, 1-D array over time)`` for each case of a series."""
    if "case" in da.dims:
        for c in da["case"].values:
            yield f"case {c}", da.sel(case=c).values
    else:
        yield None, da.values


def plot_tip(ds: xr.Dataset, ax) -> None:
    """Tip (aerostat) deflection [m] against time [s] on ``ax``."""
    t = ds["time_s"].values
    for label, y in _cases(ds["tip_deflection_m"]):
        ax.plot(t, y, label=label)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("tip deflection [m]")
    if "case" in ds.dims and ds.sizes["case"] <= 8:
        ax.legend()


def plot_energies(ds: xr.Dataset, ax) -> None:
    """Total, kinetic and potential energy [J] against time [s] on ``ax``.

    The energy axis is logarithmic when the total stays positive and spans more than
    two decades (a lengthening tether sheds most of its energy early).
    """
    t = ds["time_s"].values
    styles = (("total_energy_j", "total", "-", 1.4), ("kinetic_energy_j", "kinetic", "--", 0.7),
              ("potential_energy_j", "potential", ":", 0.7))
    for name, label, ls, lw in styles:
        for case, y in _cases(ds[name]):
            ax.plot(t, y, ls, lw=lw, label=label if case is None else f"{label}, {case}")
    total = ds["total_energy_j"].values
    ax.set_xlabel("time [s]")
    ax.set_ylabel("energy [J]")
    if np.all(np.isfinite(total)):
        lo, hi = float(np.min(total)), float(np.max(total))
        if lo > 0 and hi > 100 * lo:
            ax.set_yscale("log")
            ax.set_ylim(lo / 10, hi * 2)
        ax.legend(ncols=3)


def plot_simulation(ds: xr.Dataset, *, title: str | None = None) -> Figure:
    """Tip deflection and energies against time, with the tether length on a twin axis."""
    with style():
        fig, (ax_tip, ax_e) = new_figure(nrows=2, sharex=True, height=5.0)
        plot_tip(ds, ax_tip)
        ax_tip.set_xlabel("")
        twin = ax_tip.twinx()
        twin.plot(ds["time_s"].values, ds["length_m"].values / 1e3, color="0.6", lw=0.8)
        twin.set_ylabel("tether length [km]", color="0.4")
        twin.grid(False)
        plot_energies(ds, ax_e)
        fig.suptitle(title if title is not None else ds.attrs.get("deployment", ""),
                     fontsize=9)
    return fig
