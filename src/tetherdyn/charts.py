"""Deployment charts (paper Fig. 10) and the stability analysis of a scenario.

:func:`deployment_chart` computes, for constant-rate ascents from ``L0`` and several
buoyancies:

(a) the stability boundary ``t*(v)``: an ascent at rate ``v`` is stable until ``t*``;
(b) the maximum safe elevation ``h*(v)`` (= the critical tether length: the tether is
    vertical and the ground roller is at zero elevation).

Both from the finite-element model (the critical length of the symmetric stiffness
pencil, :func:`tetherdyn.stability.critical_length_nondim`, vectorised over the rates)
and from the continuum closed form (:func:`tetherdyn.exact.divergence_length`),
nondimensional and SI. :func:`stability_analysis` and :func:`run_with_critical_times` analyse a
scenario; the figures are drawn by :mod:`tetherdyn.plots` and :mod:`tetherdyn.paper`.
"""

from __future__ import annotations

import csv
from collections.abc import Callable
from pathlib import Path

import numpy as np
import xarray as xr

from . import exact
from . import stability as st
from .errors import InputError
from .fem import Discretization, discretize
from .limits import check_budget
from .model import TipLoad
from .results import atomic_path, cf_attrs
from .scenario import Scenario, load_scenario, run_scenario
from .stability import critical_length_nondim
from .system import System

__all__ = [
    "deployment_chart",
    "write_chart_csv",
    "stability_analysis",
    "run_with_critical_times",
]


def _check_rates(rates) -> np.ndarray:
    try:
        r = np.atleast_1d(np.asarray(rates, dtype=float))
    except (TypeError, ValueError):
        raise InputError(f"rates must be numbers [m/s], got {str(rates)[:40]!r}") from None
    if r.ndim != 1 or r.size == 0 or not np.all(np.isfinite(r)):
        raise InputError("rates must be a non-empty list of finite numbers [m/s]")
    if np.any(r <= 0):
        v = float(r[r <= 0][0])
        raise InputError(
            f"rate {v:g} m/s does not pay the tether out: a reel-in empties the tether "
            "before any divergence (descents flutter from the start; see critical_time)"
        )
    return r


def deployment_chart(
    system: System,
    rates_m_s,
    buoyancies_n=None,
    elements: int | Discretization = 50,
    *,
    initial_length_m: float | None = None,
) -> xr.Dataset:
    """Stability boundary and maximum safe elevation for constant-rate ascents.

    Parameters
    ----------
    system:
        The aerostat; its buoyancy is replaced by each of ``buoyancies``.
    rates_m_s:
        Pay-out rates [m/s] (> 0).
    buoyancies_n:
        Buoyancies ``F_b`` [N] (default: the system's own).
    elements:
        Elements of the uniform FE mesh (or a Discretization).
    initial_length_m:
        Tether length at the start of the ascent [m] (default ``L0``).

    Returns
    -------
    Dataset on ``(buoyancy, rate)`` with, for ``fe_`` (finite elements) and
    ``continuum_``: ``*_elevation`` [m] (critical length = elevation), ``*_critical_time``
    [s], ``*_critical_time_nondim``; plus ``rate_nondim`` (``vt`` for each buoyancy) and
    ``net_lift`` [N]. Where the rate is unstable at any length (``rhoA v^2 >= F``) or the
    critical length is below the initial length, the elevation is the initial length
    and the critical time zero.
    """
    r = _check_rates(rates_m_s)
    b = np.atleast_1d(np.asarray(system.buoyancy if buoyancies_n is None else buoyancies_n,
                                 dtype=float))
    if b.ndim != 1 or b.size == 0 or not np.all(np.isfinite(b)):
        raise InputError("buoyancies must be a non-empty list of finite numbers [N]")
    disc = discretize(elements)
    check_budget("deployment_chart", memory=40.0 * r.size * disc.n,
                 work=500.0 * b.size * r.size * disc.n,
                 detail=f"{b.size} buoyancies x {r.size} rates x {disc.n} elements",
                 option="the rates or buoyancies")
    L0 = system.reference_length if initial_length_m is None else float(initial_length_m)
    if not L0 > 0:
        raise InputError(f"initial_length_m must be positive, got {L0:g} m")
    shape = (b.size, r.size)
    fe_L, co_L = np.empty(shape), np.empty(shape)
    vt_all, ts_all, lift = np.empty(shape), np.empty(b.size), np.empty(b.size)
    for i, fb in enumerate(b):
        s = system.with_buoyancy(float(fb))  # raises InputError if not above the weight
        vt = s.rate_to_nondim(r)
        vt_all[i] = vt
        ts_all[i] = s.time_scale
        lift[i] = s.net_lift
        fe_L[i] = s.length_to_si(critical_length_nondim(disc, s.Ft, vt))
        for j, v in enumerate(r):
            try:
                co_L[i, j] = exact.divergence_length(s, float(v))
            except InputError:
                co_L[i, j] = 0.0
    fe_L = np.maximum(fe_L, L0)
    co_L = np.maximum(co_L, L0)
    fe_t = (fe_L - L0) / r[None, :]
    co_t = (co_L - L0) / r[None, :]
    da = {
        "fe_elevation": (("buoyancy", "rate"), fe_L,
                         {"units": "m", "long_name": f"maximum safe elevation, "
                          f"{disc.n} elements"}),
        "continuum_elevation": (("buoyancy", "rate"), co_L,
                                {"units": "m",
                                 "long_name": "maximum safe elevation, continuum"}),
        "fe_critical_time": (("buoyancy", "rate"), fe_t,
                             {"units": "s", "long_name": "critical time t*, FE"}),
        "continuum_critical_time": (("buoyancy", "rate"), co_t,
                                    {"units": "s", "long_name": "critical time t*, continuum"}),
        "fe_critical_time_nondim": (("buoyancy", "rate"), fe_t / ts_all[:, None],
                                    {"units": "1", "long_name": "tbar*, FE"}),
        "continuum_critical_time_nondim": (("buoyancy", "rate"), co_t / ts_all[:, None],
                                           {"units": "1", "long_name": "tbar*, continuum"}),
        "fe_elevation_nondim": (("buoyancy", "rate"), fe_L / system.reference_length,
                                {"units": "1", "long_name": "h* / L0, FE"}),
        "continuum_elevation_nondim": (("buoyancy", "rate"), co_L / system.reference_length,
                                       {"units": "1", "long_name": "h* / L0, continuum"}),
        "rate_nondim": (("buoyancy", "rate"), vt_all, {"units": "1", "long_name": "vt = v / c"}),
        "net_lift": (("buoyancy",), lift, {"units": "N", "long_name": "net lift F_b - m g"}),
    }
    ds = xr.Dataset(
        da,
        coords={"buoyancy": ("buoyancy", b, {"units": "N", "long_name": "buoyancy F_b"}),
                "rate": ("rate", r, {"units": "m/s", "long_name": "pay-out rate"})},
        attrs={**cf_attrs("tetherdyn deployment chart: critical time and maximum safe "
                          "elevation against rate", created_by="tetherdyn.charts."
                          "deployment_chart"),
               "n_elements": disc.n, "initial_length_m": L0,
               "tether_mass_per_length": system.tether_mass_per_length,
               "aerostat_mass": system.aerostat_mass, "radius": system.radius,
               "gravity": system.gravity, "reference_length": system.reference_length,
               "note": "elevation = tether length (vertical tether, roller at ground level)"},
    )
    return ds


def write_chart_csv(ds: xr.Dataset, path: str | Path) -> Path:
    """Write a deployment chart as a tidy CSV (one row per buoyancy and rate)."""
    names = ["fe_elevation", "continuum_elevation", "fe_critical_time",
             "continuum_critical_time", "fe_critical_time_nondim",
             "continuum_critical_time_nondim", "rate_nondim"]
    units = {"fe_elevation": "m", "continuum_elevation": "m", "fe_critical_time": "s",
             "continuum_critical_time": "s"}
    dest = Path(path)
    with atomic_path(dest) as tmp, tmp.open("w", newline="") as fh:
        for k, v in ds.attrs.items():
            fh.write(f"# {k} = {v}\n")
        w = csv.writer(fh)
        w.writerow(["buoyancy_n", "rate_m_s"]
                   + [f"{n}_{units[n].replace('/', '_')}" if n in units else n for n in names])
        for i, fb in enumerate(ds["buoyancy"].values):
            for j, v in enumerate(ds["rate"].values):
                w.writerow([repr(float(fb)), repr(float(v))]
                           + [repr(float(ds[n].values[i, j])) for n in names])
    return dest


# ====================================================== paper figures from scenarios
def _scenario(scenario, mesh: int | None = None):
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if mesh is not None:
        sc = sc.updated({"mesh": {"elements": int(mesh)}})
    return sc


def stability_analysis(scenario, *, mesh: int | None = None,
                       callback: Callable[[float, float], None] | None = None):
    """Eigenvalue history and critical times of a scenario's deployment.

    Returns ``(history, critical, continuum)``: the :class:`EigenHistory` on
    ``[stability] instants`` equally spaced instants, the FE :class:`CriticalTime` and the
    continuum one. The tether is the scenario's (mesh, lumping) with the tip added mass
    and damping of ``[stability]`` as its load. ``callback(time_s, fraction)`` follows
    the eigenvalue history (a progress bar: :func:`tetherdyn.progress.progress_bar`).
    """
    sc = _scenario(scenario, mesh)
    v = sc["stability"]
    tether = sc.build(load=TipLoad(added_mass_kg=v["tip_added_mass_kg"],
                                   damping_n_s_m=v["tip_damping_n_s_m"]))
    k = min(v["modes"], tether.n)
    st.check_eigen_budget(tether.n, v["instants"], k)
    times_s = np.linspace(*tether.horizon_s, v["instants"])
    hist = st.eigenvalues(tether, times_s, k, method=v["method"], callback=callback)
    crit = st.critical_time(tether, k=k, method=v["method"])
    cont = st.continuum_critical_time(tether.deployment)
    return hist, crit, cont


def run_with_critical_times(scenario, *, mesh: int | None = None,
                            integrator: dict | None = None):
    """Integrate a scenario in time and find its critical times (paper Figs. 6-8, 12).

    ``scenario`` is a :class:`~tetherdyn.scenario.Scenario` or a file; ``mesh`` replaces
    its number of elements and ``integrator`` updates its ``[integrator]`` section (e.g.
    ``{"rtol": 1e-5}`` for a reduced run). Returns ``(scenario, tether, solution,
    critical, continuum)``: the scenario as run, its :class:`~tetherdyn.model.Tether`
    (:meth:`~tetherdyn.scenario.Scenario.build`), the
    :class:`~tetherdyn.integrate.Solution`, the finite-element
    :class:`~tetherdyn.stability.CriticalTime` of the bare tether (the scenario's mesh
    and mass lumping, no tip load) and the continuum one.
    """
    sc = _scenario(scenario, mesh)
    if integrator:
        sc = sc.updated({"integrator": dict(integrator)})
    sol = run_scenario(sc)
    tether = sol.tether
    crit = st.critical_time(tether.with_load(TipLoad()))
    cont = st.continuum_critical_time(tether.deployment)
    return sc, tether, sol, crit, cont
