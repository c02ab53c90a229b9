"""Figures: one style, one way to save, and the simulation figures.

Figures are built on :class:`matplotlib.figure.Figure` with the Agg canvas (no
``pyplot``, no global backend switch, no display needed). Use :func:`new_figure` for a
figure in the package style and :func:`save_figure` to write it (atomically, like every
output file). Other modules add their own figure functions on these two helpers.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import matplotlib as mpl
import numpy as np
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .casestudy import CaseStudy, NonlinearAscent
from .errors import InputError
from .results import atomic_path
from .rom import Comparison, assumed_mode
from .stability import EigenHistory
from .sweep import SweepResult

__all__ = [
    "STYLE", "style", "new_figure", "figure_format", "save_figure",
    "plot_simulation", "plot_tip", "plot_energies",
    "comparison_figures", "plot_envelope", "plot_frequency", "plot_mode_shape", "plot_energy",
    "chart_figure", "eigenvalue_figure", "sweep_figure", "case_study_figure",
    "nonlinear_ascent_figure", "deflection_shapes_figure",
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


SMALL_ANGLE_LIMIT_DEG = 5.0
"""Small-angle limit [deg] of a run that carries no inclination check of its own (the
default of :func:`tetherdyn.wind.monitor_inclination`)."""


def small_angle_note(ds: xr.Dataset) -> str | None:
    """A short note when a linear run left the model's small-angle range, else None:
    from the run's own inclination check (``inclination_peak_deg`` and
    ``inclination_limit_deg`` of a run in wind), else from the slope of its shapes
    (``deflection_m`` against ``height_m``, the roller at the origin) against
    :data:`SMALL_ANGLE_LIMIT_DEG`."""
    a = ds.attrs
    if "inclination_peak_deg" in a and "inclination_limit_deg" in a:
        peak, limit = float(a["inclination_peak_deg"]), float(a["inclination_limit_deg"])
    elif "deflection_m" in ds and "height_m" in ds and "node" in ds["height_m"].dims:
        y = ds["deflection_m"]
        y = y.transpose("time", "node", *(d for d in y.dims if d not in ("time", "node")))
        y = np.asarray(y.values, dtype=float).reshape(y.shape[0], y.shape[1], -1)
        z = np.asarray(ds["height_m"].transpose("time", "node").values, dtype=float)
        zero = np.zeros((z.shape[0], 1))
        dz = np.diff(np.concatenate([zero, z], axis=1), axis=1)[..., None]
        dy = np.diff(np.concatenate([zero[..., None].repeat(y.shape[2], 2), y], axis=1),
                     axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            theta = np.degrees(np.arctan(np.abs(dy / dz)))
        theta = theta[np.isfinite(theta) & (dz > 0).repeat(y.shape[2], 2)]
        peak, limit = (float(theta.max()) if theta.size else 0.0), SMALL_ANGLE_LIMIT_DEG
    else:
        return None
    if not peak > limit:
        return None
    return (f"outside the small-angle range of the linear model: inclination up to "
            f"{peak:.3g} deg > {limit:g} deg")


def draw_warning(ax, text: str):
    """A short red note in the top left corner of ``ax`` (``gid="warning"``), wrapped
    to lines of 50 characters, on a white ground over the curves; returns the ``Text``."""
    return ax.text(0.01, 0.98, textwrap.fill(text, 50), transform=ax.transAxes,
                   ha="left", va="top",
                   color="red", fontsize=7, gid="warning", zorder=10,
                   bbox={"facecolor": "white", "alpha": 0.85, "edgecolor": "none",
                         "pad": 1.0})


def plot_simulation(ds: xr.Dataset, *, title: str | None = None) -> Figure:
    """Tip deflection and energies against time, with the tether length on a twin axis;
    a run beyond the small-angle range carries the note of :func:`small_angle_note`."""
    with style():
        fig, (ax_tip, ax_e) = new_figure(nrows=2, sharex=True, height=5.0)
        plot_tip(ds, ax_tip)
        ax_tip.set_xlabel("")
        twin = ax_tip.twinx()
        twin.plot(ds["time_s"].values, ds["length_m"].values / 1e3, color="0.6", lw=0.8)
        twin.set_ylabel("tether length [km]", color="0.4")
        twin.grid(False)
        plot_energies(ds, ax_e)
        note = small_angle_note(ds)
        if note:
            draw_warning(ax_tip, note)
        fig.suptitle(title if title is not None else ds.attrs.get("deployment", ""),
                     fontsize=9)
    return fig


# ------------------------------------------------ one-mode model against finite elements
_TBAR = "time tbar = t c / L0"


def plot_envelope(c: Comparison, ax) -> None:
    """Fig. 2: FE aerostat deflection with its envelope, the WKB envelope A0."""
    ax.plot(c.t, c.fe_tip, lw=0.5, color="0.6", label="FE tip deflection")
    ax.plot(c.t, c.fe_envelope, color="C0", label="FE envelope")
    ax.plot(c.t, c.rom_envelope, "--", color="C2", label="one-mode model envelope")
    ax.plot(c.t, c.wkb.envelope, ":", color="C3", lw=1.6, label="WKB A0")
    ax.plot(c.t, -c.wkb.envelope, ":", color="C3", lw=1.6)
    ax.set_xlabel(_TBAR)
    ax.set_ylabel("tip deflection eta(1) = y / L0")
    ax.legend(fontsize=7)


def plot_frequency(c: Comparison, ax) -> None:
    """Fig. 3: FE first natural frequency Im(lam_1) against psi and psibar."""
    ax.plot(c.t_modal, c.modal.frequency, color="C0", label="FE Im(lam_1)")
    ax.plot(c.t_modal, c.wkb_modal.frequency, "--", color="C3", label="WKB psi")
    ax.plot(c.t_modal, c.wkb_modal.mean_frequency, ":", color="C1", lw=1.6,
            label="paper's mean frequency psibar")
    ax.set_xlabel(_TBAR)
    ax.set_ylabel("natural frequency w1 (per tbar)")
    ax.legend(fontsize=7)


def plot_mode_shape(c: Comparison, ax) -> None:
    """Fig. 4: FE first mode at the start and the end (tip-normalised) against sin(pi z/2)."""
    z = np.concatenate([[0.0], c.z])
    zz = np.linspace(0.0, 1.0, 201)
    ax.plot(z, np.concatenate([[0.0], c.fe_shape]), "o--", ms=3, color="C0",
            label=f"FE first mode, l = {c.length[0]:.3g} (start)")
    end = np.real(c.modal.shape[-1])
    ax.plot(z, np.concatenate([[0.0], end]), "s:", ms=2.5, color="C1",
            label=f"FE first mode, l = {c.wkb_modal.length[-1]:.3g} (end)")
    ax.plot(zz, assumed_mode(zz), color="C3", label="sin(pi z / 2)")
    ax.set_xlabel("z = x / L")
    ax.set_ylabel("mode shape (tip = 1)")
    ax.legend(fontsize=7)


def plot_energy(c: Comparison, ax) -> None:
    """Fig. 5: energy of the FE first mode against the WKB energy (eq. 24)."""
    ax.semilogy(c.t_modal, c.modal.energy, color="C0", label="FE first-mode energy")
    ax.semilogy(c.t_modal, c.rom_energy, "--", color="C2", lw=0.8, label="one-mode model")
    ax.semilogy(c.t_modal, c.wkb_modal.energy, ":", color="C3", lw=1.6, label="WKB E")
    ax.set_xlabel(_TBAR)
    ax.set_ylabel("energy / (F L0)")
    ax.legend(fontsize=7)


_PLOTS = {"envelope": plot_envelope, "frequency": plot_frequency,
          "mode_shape": plot_mode_shape, "energy": plot_energy}


def comparison_figures(c: Comparison, *, title: str = "") -> dict:
    """One figure per comparison (keys ``envelope``, ``frequency``, ``mode_shape``,
    ``energy``: paper Figs. 2, 3, 4, 5)."""
    figs = {}
    for key, plot in _PLOTS.items():
        fig, ax = new_figure()
        plot(c, ax)
        if title:
            ax.set_title(title, fontsize=8)
        figs[key] = fig
    return figs


# ------------------------------------------------------------- stability, deployment charts
def chart_figure(ds: xr.Dataset, *, title: str | None = None):
    """Paper Fig. 10 in nondimensional (top) and SI (bottom) axes; FE solid, continuum
    dashed, one colour per buoyancy."""
    fig, ax = new_figure(nrows=2, ncols=2, width=9.0, height=6.4)
    for i, fb in enumerate(ds["buoyancy"].values):
        c = f"C{i}"
        lab = f"F_b = {fb / 1e3:g} kN"
        vt = ds["rate_nondim"].values[i]
        v = ds["rate"].values
        # gid: the curve's identity in the plotted data (the legend names only FE)
        fe, co = dict(label=lab, gid=f"{lab}, FE"), dict(gid=f"{lab}, continuum")
        ax[0, 0].plot(ds["fe_critical_time_nondim"].values[i], vt, c, **fe)
        ax[0, 0].plot(ds["continuum_critical_time_nondim"].values[i], vt, c + "--", **co)
        ax[0, 1].plot(vt, ds["fe_elevation_nondim"].values[i], c, **fe)
        ax[0, 1].plot(vt, ds["continuum_elevation_nondim"].values[i], c + "--", **co)
        ax[1, 0].plot(ds["fe_critical_time"].values[i] / 3600.0, v, c, **fe)
        ax[1, 0].plot(ds["continuum_critical_time"].values[i] / 3600.0, v, c + "--", **co)
        ax[1, 1].plot(v, ds["fe_elevation"].values[i] / 1e3, c, **fe)
        ax[1, 1].plot(v, ds["continuum_elevation"].values[i] / 1e3, c + "--", **co)
    ax[0, 0].set_xscale("log")
    ax[1, 0].set_xscale("log")
    ax[0, 0].set(xlabel="critical time tbar*", ylabel="rate vt",
                 title="(a) stable left of the boundary")
    ax[0, 1].set(xlabel="rate vt", ylabel="h* / L0", title="(b) maximum safe elevation")
    ax[1, 0].set(xlabel="critical time t* [h]", ylabel="rate [m/s]")
    ax[1, 1].set(xlabel="rate [m/s]", ylabel="maximum safe elevation [km]")
    # in (a), right of the boundary the curves run along the time axis: the upper right
    # corner is empty, where in (b) every curve spans the width
    ax[0, 0].legend(title=f"solid: {ds.attrs.get('n_elements')} elements, dashed: continuum",
                    fontsize=7, title_fontsize=7, loc="upper right")
    if title:
        fig.suptitle(title)
    return fig


def _length_axis(ax, t, length_m) -> None:
    """A twin axis on top of ``ax`` labelling its time ticks with the tether length [km]
    at those times (any profile: ticks, not a monotonic transform)."""
    top = ax.twiny()
    lo, hi = ax.get_xlim()
    top.set_xlim(lo, hi)
    ticks = [x for x in ax.get_xticks() if lo <= x <= hi and t[0] <= x <= t[-1]]
    top.set_xticks(ticks)
    top.set_xticklabels([f"{np.interp(x, t, length_m) / 1e3:.3g}" for x in ticks])
    top.set_xlabel("tether length [km]", fontsize=8)
    top.tick_params(labelsize=7)


def _thin_ticks(ax, min_frac: float = 0.08) -> None:
    """Drop y ticks closer than ``min_frac`` of the axis height to a kept one (a
    symmetric-log axis labels 0 and +-linthresh next to each other); 0 is kept first."""
    lo, hi = ax.get_ylim()
    T = ax.yaxis.get_transform().transform
    a, b = (float(v) for v in T(np.array([lo, hi])))
    ticks = [y for y in ax.get_yticks() if min(lo, hi) <= y <= max(lo, hi)]
    if b == a or len(ticks) < 2:
        return
    frac = {y: (float(T(np.array([y]))[0]) - a) / (b - a) for y in ticks}
    order = sorted(ticks, key=lambda y: (y != 0.0, abs(frac[y] - 0.5)))
    kept: list[float] = []
    for y in order:
        if all(abs(frac[y] - frac[k]) >= min_frac for k in kept):
            kept.append(y)
    ax.set_yticks(sorted(kept))
    ax.set_ylim(lo, hi)


def eigenvalue_figure(history: EigenHistory, *, title: str | None = None, si: bool = False,
                      length_axis: bool = False):
    """Real and imaginary parts of the tracked eigenvalues against time (paper Figs. 9,
    11): one line per mode; ``si`` for 1/s against seconds, ``length_axis`` for the
    tether length [km] on a twin axis on top.

    Real parts within the classification's tolerance of zero (``|Re lam| <= rtol
    |lam|``, round-off of a neutral mode) are drawn at zero, so that they neither read
    as growth nor crowd the symmetric-log axis with labels of 1e-13."""
    fig, ax = new_figure(nrows=2, ncols=1, width=6.4, height=5.6 if length_axis else 5.2,
                         sharex=True)
    t = history.time_s if si else history.t_nondim
    lam = history.eigenvalue_1_s if si else history.lam_nondim
    noise = np.abs(history.lam_nondim.real) <= history.rtol * np.abs(history.lam_nondim)
    re_plot = np.where(noise, 0.0, lam.real)
    for j in range(history.k):
        ax[0].plot(t, re_plot[:, j], f"C{j}", label=f"mode {j + 1}")
        ax[1].plot(t, lam[:, j].imag, f"C{j}", gid=f"mode {j + 1}")
    unit = " [1/s]" if si else ""
    ax[0].axhline(0.0, color="k", lw=0.6)
    re = np.abs(re_plot[np.isfinite(re_plot)])
    if np.any(re > 0):
        big = float(re.max())
        lt = max(float(re[re > 0].min()), 1e-6 * big)
        ax[0].set_yscale("symlog", linthresh=lt)
        if not np.any(re_plot > 0):        # nothing grows: no positive half to label
            ax[0].set_ylim(top=lt)
        elif not np.any(re_plot < 0):
            ax[0].set_ylim(bottom=-lt)
    im = lam.imag[np.isfinite(lam.imag)]
    if np.any(im > 0) and np.all(im >= 0):
        ax[1].set_yscale("symlog", linthresh=float(im[im > 0].min()))
        ax[1].set_ylim(bottom=0.0)
    ax[0].set(ylabel="Re lambda" + unit)
    ax[1].set(ylabel="Im lambda" + (" [rad/s]" if si else ""),
              xlabel="time [s]" if si else "tbar")
    ax[0].legend(fontsize=7)
    unstable = ~history.stable
    if np.any(unstable):
        t0 = t[np.argmax(unstable)]
        for a in ax:
            a.axvline(t0, color="r", lw=0.6, ls=":")
    for a in ax:
        if a.get_yscale() == "symlog":
            _thin_ticks(a)
    if length_axis:
        _length_axis(ax[0], t, history.length_m)
    if title:  # a long verdict wraps within the figure's width
        fig.suptitle(textwrap.fill(title, width=72))
    return fig


def _mark(ax, crit, cont):
    if crit.found:
        ax.axvline(crit.t_nondim, color="k", ls="--", lw=0.7, label=f"t* FE ({crit.kind})")
    if cont.found:
        ax.axvline(cont.t_nondim, color="r", ls=":", lw=0.7, label="t* continuum")


def _time_figure(sc, tether, sol, crit, cont, what, *, si: bool = False):
    """One time-domain figure (``what``: deflection, energies or scaled) of a run of
    :func:`~tetherdyn.charts.run_with_critical_times` (nondimensional axes; ``si``: time
    in seconds with the tether length in km on a twin axis). The title gives the
    deployment's rate of largest magnitude (the cruise of a start-cruise-stop)."""
    dep = tether.deployment
    t0, t1 = dep.horizon_nondim
    grid = np.union1d(np.linspace(t0, t1, 2001), dep.ppoly.x)
    rates = np.asarray(dep.rate_nondim(grid[(grid >= t0) & (grid <= t1)]), dtype=float)
    vt = float(rates[np.argmax(np.abs(rates))])
    s = tether.system
    t = s.time_to_si(sol.t_nondim) if si else sol.t_nondim
    total = sol.total_nondim
    fig, ax = new_figure(width=6.4, height=3.6 if si else 3.2)
    if what == "deflection":
        node = min(sc["stability"]["node"], tether.n)
        ax.plot(t, sol.q_nondim[:, node - 1, 0], lw=0.8, label=f"node {node + 1}")
        ax.set_ylabel("deflection eta = y / L0")
        inset = ax.inset_axes([0.42, 0.52, 0.32, 0.38])
        inset.plot(t, total[:, 0], "C1", lw=0.8)
        inset.set_title("total energy", fontsize=7)
        inset.tick_params(labelsize=6)
    elif what == "energies":
        ax.plot(t, total[:, 0], label="total E")
        ax.plot(t, sol.kinetic_nondim[:, 0], label="kinetic E_K")
        ax.plot(t, sol.potential_nondim[:, 0], label="potential E_P")
        ax.set_ylabel("energy / (F L0)")
        ax.set_yscale("symlog", linthresh=max(1e-12, float(np.abs(total[0, 0]))))
    else:  # scaled tip
        ax.plot(t, sol.tip_nondim[:, 0] / sol.length_nondim, lw=0.8, label="q_end / l")
        ax.set_ylabel("q_end / l")
    if si:
        if crit.found:
            ax.axvline(crit.time_s, color="k", ls="--", lw=0.7, label=f"t* FE ({crit.kind})")
        if cont.found:
            ax.axvline(cont.time_s, color="r", ls=":", lw=0.7, label="t* continuum")
        ax.set_xlabel("time [s]")
        _length_axis(ax, t, sol.length_m)
        head = (f"{'pay-out' if vt > 0 else 'reel-in' if vt < 0 else 'hold'} at "
                f"{abs(s.rate_to_si(vt)):.4g} m/s (vt = {vt:.4g})")
    else:
        _mark(ax, crit, cont)
        ax.set_xlabel("time tbar = t c / L0")
        head = f"vt = {vt:g}"
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(f"{head}, {tether.n} elements; {sol.message}", fontsize=8)
    return fig


# ---------------------------------------------------------------- sweeps, case studies
def sweep_figure(result: SweepResult, *, highlight: float | None = None, title: str = ""):
    """Four panels (paper Figs. 14-15): (a) natural frequencies against time with the
    highlighted gust frequency and its resonance times; (b) the tip response at that
    frequency with its envelope; (c) its total energy; (d) the envelope surface over
    time and gust frequency with the natural-frequency curves."""
    s = result.deployment.system
    w = result.frequencies_nondim
    j = int(np.argmin(np.abs(w - highlight))) if highlight is not None else w.size // 2
    t_s = s.time_to_si(result.t_nondim)
    te_s = s.time_to_si(result.eigen_times_nondim)
    fig, axes = new_figure(nrows=2, ncols=2, width=9.0, height=6.4)
    ax_a, ax_b, ax_c, ax_d = axes.ravel()
    for i in range(result.natural_nondim.shape[1]):
        ax_a.plot(te_s, result.natural_nondim[:, i], label=f"w{i + 1}")
    ax_a.axhline(w[j], color="k", ls="--", lw=0.8, label=f"gust w = {w[j]:.4g}")
    for ts in result.resonance_times_nondim[j]:
        if np.isfinite(ts):
            for ax in (ax_a, ax_b, ax_c):
                ax.axvline(s.time_to_si(ts), color="r", ls=":", lw=0.8)
    ax_a.set_yscale("log")
    ax_a.set_xlabel("time [s]")
    ax_a.set_ylabel("natural frequency w L0 / c")
    ax_a.set_title("(a) first natural frequencies")
    ax_a.legend(fontsize=7)
    ax_b.plot(t_s, s.length_to_si(result.tip_nondim[:, j]), lw=0.6, label="tip deflection")
    ax_b.plot(t_s, s.length_to_si(result.envelope_nondim[:, j]), "k", lw=1.0, label="envelope")
    ax_b.set_xlabel("time [s]")
    ax_b.set_ylabel("aerostat deflection [m]")
    ax_b.set_title(f"(b) tip response, w L0/c = {w[j]:.4g}")
    ax_b.legend(fontsize=7)
    if result.warning:                        # the sweep left the small-angle range
        p = result.peak_inclination_deg
        draw_warning(ax_b, f"beyond the small-angle limit {result.inclination_limit_deg:g} "
                           f"deg at {int(np.sum(p > result.inclination_limit_deg))} of "
                           f"{p.size} gust frequencies (up to {float(np.max(p)):.3g} deg)")
    ax_c.plot(t_s, s.energy_to_si(result.energy_nondim[:, j]))
    ax_c.set_xlabel("time [s]")
    ax_c.set_ylabel("total energy [J]")
    ax_c.set_title("(c) total energy")
    env = s.length_to_si(result.envelope_nondim)
    if w.size > 1:
        mesh = ax_d.pcolormesh(t_s, w, np.ma.masked_invalid(env.T), shading="nearest")
        fig.colorbar(mesh, ax=ax_d, label="envelope [m]")
        for i in range(result.natural_nondim.shape[1]):
            ax_d.plot(te_s, result.natural_nondim[:, i], "w", lw=0.8)
        ax_d.set_ylim(w.min(), w.max())
    else:
        ax_d.plot(t_s, env[:, 0])
    ax_d.set_xlabel("time [s]")
    ax_d.set_ylabel("gust frequency w L0 / c")
    ax_d.set_title("(d) frequency response (envelope)")
    if title:
        fig.suptitle(title)
    return fig


def case_study_figure(cs: CaseStudy, *, title: str = ""):
    """Four panels (paper Figs. 16-17): wind profile, tip deflection, ascent rate, and the
    real parts of the first three eigenvalues, with ``t*`` marked."""
    f = cs.forced
    s, sol = f.system, f.solution
    t_s = sol.time_s
    fig, axes = new_figure(nrows=2, ncols=2, width=9.0, height=6.4)
    ax_a, ax_b, ax_c, ax_d = axes.ravel()
    zmax = float(np.max(s.length_to_si(sol.deployment.length_nondim(sol.deployment.ppoly.x))))
    z = np.linspace(0.0, zmax, 300)
    u = f.wind.speed(z, 0.0) if f.wind is not None else np.zeros_like(z)
    ax_a.plot(u, z / 1e3)
    ax_a.set_xlabel("wind speed [m/s]")
    ax_a.set_ylabel("altitude [km]")
    ax_a.set_title("(a) steady air-speed profile")
    tip = sol.tip_deflection_m[:, 0]
    ax_b.plot(t_s, tip)
    first = cs.critical if cs.critical.found else cs.continuum
    if first.found and np.any(t_s <= first.time_s):
        lim = 3.0 * float(np.max(np.abs(tip[t_s <= first.time_s])))
        if lim > 0 and np.max(np.abs(tip)) > lim:
            ax_b.set_ylim(-lim, lim)    # the divergent growth would flatten the rest
    ax_b.set_xlabel("time [s]")
    ax_b.set_ylabel("aerostat deflection [m]")
    ax_b.set_title("(b) tip deflection")
    tt = np.linspace(*sol.deployment.horizon_nondim, 800)
    ax_c.plot(s.time_to_si(tt), s.rate_to_si(sol.deployment.rate_nondim(tt)))
    ax_c.set_xlabel("time [s]")
    ax_c.set_ylabel("ascent rate [m/s]")
    ax_c.set_title("(c) ascent rate")
    h = cs.history
    for i in range(h.k):
        ax_d.plot(h.time_s, h.eigenvalue_1_s[:, i].real, label=f"Re lambda{i + 1}")
    ax_d.set_yscale("symlog", linthresh=1e-6)
    ax_d.set_xlabel("time [s]")
    ax_d.set_ylabel("Re lambda [1/s]")
    ax_d.set_title("(d) first three eigenvalues")
    ax_d.legend(fontsize=7)
    for ct, style, label in ((cs.critical, "r:", "t* (FE)"), (cs.continuum, "k--",
                                                             "t* (continuum)")):
        if ct.found:
            for ax in (ax_b, ax_c, ax_d):
                ax.axvline(ct.time_s, color=style[0], ls=style[1:], lw=0.8, label=label)
    ax_b.legend(fontsize=7) if cs.critical.found or cs.continuum.found else None
    fig.suptitle(title or f"{cs.name}: {cs.verdict}", fontsize=8)
    return fig


def nonlinear_ascent_figure(na: NonlinearAscent, *, title: str = ""):
    """Altitude and winch angle against tether length along a case study's ascent, one
    line per atmosphere, touchdown marked, the linear model's ``L*`` (and ``t*``) marked."""
    fig, (ax_a, ax_b) = new_figure(nrows=1, ncols=2, width=9.0, height=3.6)
    L = na.lengths_m / 1e3
    alt = na.series("altitude_m") / 1e3
    ang = na.series("winch_angle_deg")
    ax_a.plot(L, L, color="0.7", lw=0.8, ls="--", label="vertical tether (z = L)")
    for i, (lab, td) in enumerate(zip(na.labels, na.touchdown, strict=True)):
        name = {"paper": "paper: constant density, fixed lift",
                "isa": "ISA, constant-volume sphere"}.get(lab, lab)
        line, = ax_a.plot(L, alt[i], marker=".", ms=3, lw=1.0, label=name)
        ax_b.plot(L, ang[i], marker=".", ms=3, lw=1.0, color=line.get_color(), label=name)
        if td is not None:
            x = td.touchdown_length_m / 1e3
            t = na.touchdown_time_s[i]
            ax_a.plot([x], [td.altitude_m / 1e3], "v", color=line.get_color(),
                      label=f"touchdown {td.touchdown_length_m:.0f} m (t = {t:.0f} s)")
            ax_b.plot([x], [td.winch_angle_deg], "v", color=line.get_color())
    lin = na.linear
    for key, tkey, style, label in (("critical_length_m", "critical_time_s", "r:", "FE"),
                                    ("continuum_critical_length_m",
                                     "continuum_critical_time_s", "k-.", "continuum")):
        if lin.get(key) is not None:
            for ax in (ax_a, ax_b):
                ax.axvline(lin[key] / 1e3, color=style[0], ls=style[1:], lw=0.8,
                           label=f"linear L* {label} {lin[key]:.0f} m "
                                 f"(t* = {lin[tkey]:.0f} s)" if ax is ax_b else None)
    if lin.get("inclination_first_length_m") is not None:
        ax_b.axvline(lin["inclination_first_length_m"] / 1e3, color="0.5", lw=0.6, ls=":",
                     label=f"linear run past {lin['inclination_limit_deg']:g} deg")
    top = float(np.nanmax(alt)) if np.any(np.isfinite(alt)) else 1.0
    ax_a.set_ylim(0.0, 1.15 * top)
    ax_a.set_xlabel("tether length [km]")
    ax_a.set_ylabel("aerostat altitude [km]")
    ax_a.set_title("(a) altitude", fontsize=9)
    ax_a.legend(fontsize=6, loc="upper left")
    ax_b.set_ylim(0.0, 95.0)
    ax_b.set_xlabel("tether length [km]")
    ax_b.set_ylabel("winch angle from vertical [deg]")
    ax_b.set_title("(b) tether angle at the winch", fontsize=9)
    ax_b.legend(fontsize=6, loc="upper left")
    fig.suptitle(title or f"{na.name}: nonlinear quasi-static ascent ({na.method})",
                 fontsize=7)
    return fig


def shape_instants(time_s, *, instants: int = 5, times_s=None) -> np.ndarray:
    """Indices of the output times a shape figure draws: ``instants`` equally spaced
    ones (the first and last included), or, when ``times_s`` [s] is given, the output
    time nearest each (sorted, each once). A time outside the run, a count below 1 or
    an empty list is an :class:`~tetherdyn.errors.InputError`."""
    t = np.asarray(time_s, dtype=float)
    if times_s is None:
        if isinstance(instants, bool) or int(instants) != instants or instants < 1:
            raise InputError(f"shape instants must be a whole number >= 1, got {instants!r}")
        return np.unique(np.linspace(0, t.size - 1, int(instants)).round().astype(int))
    want = np.atleast_1d(np.asarray(times_s, dtype=float))
    if want.size == 0 or not np.all(np.isfinite(want)):
        raise InputError(f"shape times must be finite times in seconds, got {times_s!r}")
    lo, hi = float(t[0]), float(t[-1])
    tol = 1e-9 * max(abs(lo), abs(hi), 1.0)
    outside = want[(want < lo - tol) | (want > hi + tol)]
    if outside.size:
        raise InputError(f"shape time {outside[0]:g} s is outside the run "
                         f"({lo:g} s to {hi:.6g} s)")
    return np.unique(np.abs(t[None, :] - want[:, None]).argmin(axis=1))


def tether_shapes_figure(ds: xr.Dataset, *, instants: int = 5, times_s=None,
                         title: str = ""):
    """Tether shapes of a nonlinear run (:meth:`~tetherdyn.nlintegrate.NonlinearSolution.
    to_dataset`): altitude against horizontal distance from the winch at ``instants``
    equally spaced output times (the first and last included), or at the output times
    nearest ``times_s`` [s] (:func:`shape_instants`), winch at the origin."""
    if "position_m" not in ds or "time" not in ds.coords:
        raise InputError("tether_shapes_figure: expects a nonlinear run's dataset "
                         "(position_m on time, node, component)")
    pos = np.asarray(ds["position_m"].values, dtype=float)
    t = np.asarray(ds["time"].values, dtype=float)
    picks = shape_instants(t, instants=instants, times_s=times_s)
    fig, ax = new_figure(width=5.6, height=4.4)
    for i in picks:
        r = np.vstack([np.zeros(3), pos[i]])
        x = np.hypot(r[:, 0], r[:, 1])
        line, = ax.plot(x, r[:, 2], marker=".", ms=3, lw=1.0,
                        label=f"t = {t[i]:.4g} s, L = {float(ds['length_m'][i]):.4g} m")
        ax.plot([x[-1]], [r[-1, 2]], "o", color=line.get_color(), ms=5)
    ax.set_xlabel("horizontal distance from the winch [m]")
    ax.set_ylabel("altitude [m]")
    ax.set_xlim(left=0.0)
    ax.set_ylim(bottom=0.0)
    ax.legend(fontsize=7, loc="lower right")
    ax.set_title(title or "tether shapes (nonlinear model)", fontsize=9)
    return fig


def deflection_shapes_figure(ds: xr.Dataset, *, instants: int = 5, times_s=None,
                             title: str = ""):
    """Tether shapes of a linear run (:func:`tetherdyn.results.to_dataset`): height
    above the ground roller [m] against the lateral deflection [m] at ``instants``
    equally spaced output times (the first and last included), or at the output times
    nearest ``times_s`` [s] (:func:`shape_instants`); the roller (height 0, no
    deflection) starts each shape and a dot marks the aerostat. A run of several cases
    draws the first. A run beyond the small-angle range carries the note of
    :func:`small_angle_note` in red."""
    if "deflection_m" not in ds or "height_m" not in ds or "time" not in ds.coords:
        raise InputError("deflection_shapes_figure: expects a linear run's dataset "
                         "(deflection_m and height_m on time, node)")
    y = ds["deflection_m"]
    if "case" in y.dims:
        y = y.isel(case=0)
    y = np.asarray(y.transpose("time", "node").values, dtype=float)
    z = np.asarray(ds["height_m"].transpose("time", "node").values, dtype=float)
    t = np.asarray(ds["time"].values, dtype=float)
    picks = shape_instants(t, instants=instants, times_s=times_s)
    fig, ax = new_figure(width=5.6, height=4.4)
    for i in picks:
        line, = ax.plot(np.r_[0.0, y[i]], np.r_[0.0, z[i]], lw=1.0,
                        label=f"t = {t[i]:.4g} s, L = {float(ds['length_m'][i]):.4g} m")
        ax.plot([y[i, -1]], [z[i, -1]], "o", color=line.get_color(), ms=4)
    ax.axvline(0.0, color="0.6", lw=0.6, ls=":")
    ax.set_xlabel("lateral deflection [m]")
    ax.set_ylabel("height above the ground roller [m]")
    ax.set_ylim(bottom=0.0)
    ax.legend(fontsize=7, loc="best")
    ax.set_title(title or "tether shapes (linear model)", fontsize=9)
    note = small_angle_note(ds)
    if note:
        draw_warning(ax, note)
    return fig
