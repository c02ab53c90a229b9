"""Figures of the tether in wind: the equilibrium shape, the operating envelope and the
deployment chart in wind (the plotting layer: the analyses in :mod:`tetherdyn.statics`,
:mod:`tetherdyn.operating` and :mod:`tetherdyn.windcharts` compute, these draw).

Every function returns a matplotlib figure; save it with
:func:`tetherdyn.plots.save_figure`.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from .plots import new_figure
from .statics import Equilibrium

__all__ = ["envelope_figure", "equilibrium_figure", "wind_chart_figure"]


def envelope_figure(ds: xr.Dataset, *, title: str | None = None):
    """Altitude against wind speed: one line per length, the limits marked, the ceiling bold.

    Returns the matplotlib figure (save it with :func:`tetherdyn.plots.save_figure`).
    """
    fig, ax = new_figure(width=6.4, height=4.0)
    U = ds["wind_speed"].values
    alt = ds["altitude_m"].values / 1e3
    lim = ds["limit"].values
    for j in range(ds.sizes["length"]):
        ax.plot(U, alt[:, j], color="0.75", lw=0.7)
    markers = {1: ("v", "touchdown"), 2: ("x", "working load"), 3: ("s", "min elevation"),
               4: ("o", "lift exhausted")}
    for code, (m, label) in markers.items():
        i, j = np.nonzero(lim == code)
        if i.size:
            ax.scatter(U[i], alt[i, j], marker=m, s=12, label=label, zorder=3)
    ax.plot(U, ds["max_altitude_m"].values / 1e3, color="k", lw=2.0,
            label="highest altitude within limits")
    ax.set_xlabel(f"wind speed [{ds['wind_speed'].attrs.get('units', 'm/s')}]")
    ax.set_ylabel("aerostat altitude [km]")
    if title:
        ax.set_title(title)
    ax.legend(fontsize=7)
    return fig


def equilibrium_figure(eq: Equilibrium, *, title: str | None = None):
    """The tether shape: altitude [km] against horizontal distance from the winch [km].

    The aerostat is marked with its altitude and blow-by, the winch with the tether's
    angle from vertical; beyond touchdown the grounded part lies on ``z = 0`` and the
    touchdown point is marked. Equal scales on both axes (the true shape). Returns the
    matplotlib figure.
    """
    fig, ax = new_figure(width=6.4, height=4.4)
    r = eq.position_m
    x = np.hypot(r[:, 0], r[:, 1]) / 1e3
    z = r[:, 2] / 1e3
    ax.plot(x, z, color="C0", lw=1.5, label=f"tether, L = {eq.length_m:.6g} m")
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.plot([x[-1]], [z[-1]], "o", color="C3", ms=8,
            label=f"aerostat: {eq.altitude_m / 1e3:.4g} km, blow-by {eq.blow_by_m:.4g} m")
    top = max(float(z.max()), 1e-3)
    span = max(float(x.max()), top)
    # winch angle: a dashed vertical and the tangent at the winch
    ax.plot([0.0, 0.0], [0.0, 0.25 * top], ls="--", color="0.4", lw=0.8)
    a = np.radians(eq.winch_angle_deg)
    ax.plot([0.0, 0.25 * top * np.sin(a)], [0.0, 0.25 * top * np.cos(a)], color="C1", lw=1.2,
            label=f"winch: {eq.winch_angle_deg:.3g} deg from vertical, "
                  f"{eq.winch_tension_n / 1e3:.4g} kN")
    if eq.touchdown and eq.touchdown_length_m is not None:
        ground = (eq.length_m - eq.touchdown_length_m) > 0
        if ground:
            k = int(np.argmax(eq.sigma_m <= eq.touchdown_length_m))
            ax.plot([x[k]], [z[k]], "v", color="k",
                    label=f"touchdown (L = {eq.touchdown_length_m:.6g} m)")
    ax.set_xlim(-0.05 * span, 1.1 * span)
    ax.set_ylim(-0.03 * top, 1.1 * top)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("horizontal distance from the winch [km]")
    ax.set_ylabel("altitude [km]")
    if title:
        ax.set_title(title)
    ax.legend(fontsize=7, loc="upper left")
    return fig


_MARKERS = {"touchdown": "v", "effective_winch_tension": "o", "eigenvalue": "x",
            "working_load": "s", "elevation_angle": "^", "no_state": "d", "none": "."}


def wind_chart_figure(ds: xr.Dataset, *, title: str | None = None):
    """Safe ceiling [km] against rate, one panel per buoyancy, one colour per wind
    speed; the marker says which limit sets each point."""
    nb = ds.sizes["buoyancy"]
    fig, ax = new_figure(ncols=nb, width=max(4.0, 3.6 * nb), sharex=True)
    axes = np.atleast_1d(ax)
    v = ds["rate"].values
    for i, fb in enumerate(ds["buoyancy"].values):
        a = axes[i]
        for j, speed in enumerate(ds["wind_speed"].values):
            c = f"C{j}"
            ce = ds["ceiling_m"].values[i, j] / 1e3
            a.plot(v, ce, c, label=f"{speed:g} m/s")
            for m in range(v.size):
                lim = str(ds["limit"].values[i, j, m])
                a.plot(v[m], ce[m], c, marker=_MARKERS.get(lim, "."), ls="none")
        a.set(xlabel="rate [m/s]", ylabel="safe ceiling (tether length) [km]",
              title=f"F_b = {fb / 1e3:g} kN")
    handles = [a for a in axes[0].get_lines() if not a.get_label().startswith("_")]
    axes[0].legend(handles=handles, title="wind", fontsize=7, title_fontsize=7)
    used = sorted({str(x) for x in np.ravel(ds["limit"].values)})
    axes[-1].text(0.02, 0.02, "markers: " + ", ".join(
        f"{_MARKERS.get(n, '.')} {n.replace('_', ' ')}" for n in used),
        transform=axes[-1].transAxes, fontsize=6)
    if title:
        fig.suptitle(title)
    return fig
