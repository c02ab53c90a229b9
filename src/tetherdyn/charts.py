"""Deployment charts (paper Fig. 10) and the figures of the stability analysis.

:func:`deployment_chart` computes, for constant-rate ascents from ``L0`` and several
buoyancies:

(a) the stability boundary ``t*(v)``: an ascent at rate ``v`` is stable until ``t*``;
(b) the maximum safe elevation ``h*(v)`` (= the critical tether length: the tether is
    vertical and the ground roller is at zero elevation).

Both from the finite-element model (the critical length of the symmetric stiffness
pencil, :func:`tetherdyn.stability.critical_length`, vectorised over the rates) and from
the continuum closed form (:func:`tetherdyn.exact.divergence_length`), nondimensional
and SI. Figures use :mod:`tetherdyn.plots`.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import xarray as xr

from . import exact
from .errors import InputError
from .fem import Discretization, discretize
from .results import atomic_path
from .stability import EigenHistory, critical_length
from .system import System

__all__ = [
    "deployment_chart",
    "write_chart_csv",
    "chart_figure",
    "eigenvalue_figure",
    "run_with_critical_times",
]


def _check_rates(rates) -> np.ndarray:
    r = np.atleast_1d(np.asarray(rates, dtype=float))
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
    rates,
    buoyancies=None,
    n_elements: int | Discretization = 50,
    *,
    initial_length: float | None = None,
) -> xr.Dataset:
    """Stability boundary and maximum safe elevation for constant-rate ascents.

    Parameters
    ----------
    system:
        The aerostat; its buoyancy is replaced by each of ``buoyancies``.
    rates:
        Pay-out rates [m/s] (> 0).
    buoyancies:
        Buoyancies ``F_b`` [N] (default: the system's own).
    n_elements:
        Elements of the uniform FE mesh (or a Discretization).
    initial_length:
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
    r = _check_rates(rates)
    b = np.atleast_1d(np.asarray(system.buoyancy if buoyancies is None else buoyancies,
                                 dtype=float))
    if b.ndim != 1 or b.size == 0 or not np.all(np.isfinite(b)):
        raise InputError("buoyancies must be a non-empty list of finite numbers [N]")
    disc = discretize(n_elements)
    L0 = system.reference_length if initial_length is None else float(initial_length)
    if not L0 > 0:
        raise InputError(f"initial_length must be positive, got {L0:g} m")
    shape = (b.size, r.size)
    fe_L, co_L = np.empty(shape), np.empty(shape)
    vt_all, ts_all, lift = np.empty(shape), np.empty(b.size), np.empty(b.size)
    for i, fb in enumerate(b):
        s = system.with_buoyancy(float(fb))  # raises InputError if not above the weight
        vt = s.rate_to_nondim(r)
        vt_all[i] = vt
        ts_all[i] = s.time_scale
        lift[i] = s.net_lift
        fe_L[i] = s.length_to_si(critical_length(disc, s.Ft, vt))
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
        attrs={"n_elements": disc.n, "initial_length_m": L0,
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


def chart_figure(ds: xr.Dataset, *, title: str | None = None):
    """Paper Fig. 10 in nondimensional (top) and SI (bottom) axes; FE solid, continuum
    dashed, one colour per buoyancy."""
    from .plots import new_figure  # noqa: PLC0415

    fig, ax = new_figure(nrows=2, ncols=2, width=9.0, height=6.4)
    for i, fb in enumerate(ds["buoyancy"].values):
        c = f"C{i}"
        lab = f"F_b = {fb / 1e3:g} kN"
        vt = ds["rate_nondim"].values[i]
        v = ds["rate"].values
        ax[0, 0].plot(ds["fe_critical_time_nondim"].values[i], vt, c, label=lab)
        ax[0, 0].plot(ds["continuum_critical_time_nondim"].values[i], vt, c + "--")
        ax[0, 1].plot(vt, ds["fe_elevation_nondim"].values[i], c, label=lab)
        ax[0, 1].plot(vt, ds["continuum_elevation_nondim"].values[i], c + "--")
        ax[1, 0].plot(ds["fe_critical_time"].values[i] / 3600.0, v, c, label=lab)
        ax[1, 0].plot(ds["continuum_critical_time"].values[i] / 3600.0, v, c + "--")
        ax[1, 1].plot(v, ds["fe_elevation"].values[i] / 1e3, c, label=lab)
        ax[1, 1].plot(v, ds["continuum_elevation"].values[i] / 1e3, c + "--")
    ax[0, 0].set_xscale("log")
    ax[1, 0].set_xscale("log")
    ax[0, 0].set(xlabel="critical time tbar*", ylabel="rate vt",
                 title="(a) stable left of the boundary")
    ax[0, 1].set(xlabel="rate vt", ylabel="h* / L0", title="(b) maximum safe elevation")
    ax[1, 0].set(xlabel="critical time t* [h]", ylabel="rate [m/s]")
    ax[1, 1].set(xlabel="rate [m/s]", ylabel="maximum safe elevation [km]")
    ax[0, 1].legend(title=f"solid: {ds.attrs.get('n_elements')} elements, dashed: continuum",
                    fontsize=7, title_fontsize=7)
    if title:
        fig.suptitle(title)
    return fig


def eigenvalue_figure(history: EigenHistory, *, title: str | None = None, si: bool = False):
    """Real and imaginary parts of the tracked eigenvalues against time (paper Figs. 9,
    11): one line per mode; ``si`` for 1/s against seconds."""
    from .plots import new_figure  # noqa: PLC0415

    fig, ax = new_figure(nrows=2, ncols=1, width=6.4, height=5.2, sharex=True)
    t = history.t_s if si else history.t
    lam = history.lam_si if si else history.lam
    for j in range(history.k):
        ax[0].plot(t, lam[:, j].real, f"C{j}", label=f"mode {j + 1}")
        ax[1].plot(t, lam[:, j].imag, f"C{j}")
    unit = " [1/s]" if si else ""
    ax[0].axhline(0.0, color="k", lw=0.6)
    re = np.abs(lam.real[np.isfinite(lam.real)])
    if np.any(re > 0):
        big = float(re.max())
        ax[0].set_yscale("symlog", linthresh=max(float(re[re > 0].min()), 1e-9 * big))
    im = lam.imag[np.isfinite(lam.imag)]
    if np.any(im > 0) and np.all(im >= 0):
        ax[1].set_yscale("symlog", linthresh=float(im[im > 0].min()))
        ax[1].set_ylim(bottom=0.0)
    ax[0].set(ylabel="Re lambda" + unit)
    ax[1].set(ylabel="Im lambda" + unit, xlabel="time [s]" if si else "tbar")
    ax[0].legend(fontsize=7)
    unstable = ~history.stable
    if np.any(unstable):
        t0 = t[np.argmax(unstable)]
        for a in ax:
            a.axvline(t0, color="r", lw=0.6, ls=":")
    if title:
        fig.suptitle(title)
    return fig


# ====================================================== paper figures from scenarios
def _scenario(scenario, mesh: int | None = None):
    from .scenario import Scenario, load_scenario  # noqa: PLC0415

    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if mesh is not None:
        sc = sc.updated({"mesh": {"elements": int(mesh)}})
    return sc


def stability_analysis(scenario, *, mesh: int | None = None, progress: bool = False):
    """Eigenvalue history and critical times of a scenario's deployment.

    Returns ``(history, critical, continuum)``: the :class:`EigenHistory` on
    ``[stability] instants`` equally spaced instants, the FE :class:`CriticalTime` and the
    continuum one. Uses the scenario's mesh, lumping and the ``[stability]`` options.
    """
    from . import stability as st  # noqa: PLC0415

    sc = _scenario(scenario, mesh)
    s = sc.build_system()
    dep = sc.build_deployment(s)
    disc = sc.build_discretization()
    v = sc["stability"]
    opts = dict(lumped=sc.lumped_mass,
                added_mass=s.mass_to_nondim(v["tip_added_mass_kg"]),
                damping=s.damping_to_nondim(v["tip_damping_n_s_m"]))
    k = min(v["modes"], disc.n)
    times = np.linspace(*dep.horizon, v["instants"])
    hist = st.eigenvalues(dep, disc, times, k, method=v["method"], progress=progress, **opts)
    crit = st.critical_time(dep, disc, k=k, method=v["method"], **opts)
    cont = st.continuum_critical_time(dep)
    return hist, crit, cont


def _mark(ax, crit, cont):
    if crit.found:
        ax.axvline(crit.t, color="k", ls="--", lw=0.7, label=f"t* FE ({crit.kind})")
    if cont.found:
        ax.axvline(cont.t, color="r", ls=":", lw=0.7, label="t* continuum")


def _eigen_figures(scenarios, mesh, progress):
    figs = []
    for sc in scenarios if isinstance(scenarios, list | tuple) else [scenarios]:
        hist, crit, cont = stability_analysis(sc, mesh=mesh, progress=progress)
        vt = float(hist.rate[0])
        fig = eigenvalue_figure(hist, title=f"vt = {vt:g}: {crit.message}")
        for a in fig.axes:
            _mark(a, crit, cont)
        figs.append(fig)
    return figs


def run_with_critical_times(scenario, *, mesh: int | None = None,
                            integrator: dict | None = None):
    """Integrate a scenario in time and find its critical times (paper Figs. 6-8, 12).

    ``scenario`` is a :class:`~tetherdyn.scenario.Scenario` or a file; ``mesh`` replaces
    its number of elements and ``integrator`` updates its ``[integrator]`` section (e.g.
    ``{"rtol": 1e-5}`` for a reduced run). Returns ``(scenario, deployment, disc,
    solution, critical, continuum)``: the scenario as run, its deployment and
    discretization, the :class:`~tetherdyn.integrate.Solution`, the finite-element
    :class:`~tetherdyn.stability.CriticalTime` (the scenario's mass lumping) and the
    continuum one. Times are nondimensional (``critical.t``, ``solution.t``).
    """
    from . import stability as st  # noqa: PLC0415
    from .scenario import run_scenario  # noqa: PLC0415

    sc = _scenario(scenario, mesh)
    if integrator:
        sc = sc.updated({"integrator": dict(integrator)})
    dep = sc.build_deployment(sc.build_system())
    disc = sc.build_discretization()
    sol = run_scenario(sc)
    crit = st.critical_time(dep, disc, lumped=sc.lumped_mass)
    cont = st.continuum_critical_time(dep)
    return sc, dep, disc, sol, crit, cont


def _time_figure(sc, dep, disc, sol, crit, cont, what):
    """One time-domain figure (``what``: deflection, energies or scaled) of a run of
    :func:`run_with_critical_times`."""
    from .plots import new_figure  # noqa: PLC0415

    vt = float(dep.rate(dep.horizon[0]))
    fig, ax = new_figure(width=6.4, height=3.2)
    if what == "deflection":
        node = min(sc["stability"]["node"], disc.n)
        ax.plot(sol.t, sol.q[:, node - 1, 0], lw=0.8, label=f"node {node + 1}")
        ax.set_ylabel("deflection eta = y / L0")
        inset = ax.inset_axes([0.42, 0.52, 0.32, 0.38])
        inset.plot(sol.t, sol.total[:, 0], "C1", lw=0.8)
        inset.set_title("total energy", fontsize=7)
        inset.tick_params(labelsize=6)
    elif what == "energies":
        ax.plot(sol.t, sol.total[:, 0], label="total E")
        ax.plot(sol.t, sol.kinetic[:, 0], label="kinetic E_K")
        ax.plot(sol.t, sol.potential[:, 0], label="potential E_P")
        ax.set_ylabel("energy / (F L0)")
        ax.set_yscale("symlog", linthresh=max(1e-12, float(np.abs(sol.total[0, 0]))))
    else:  # scaled tip
        ax.plot(sol.t, sol.tip[:, 0] / sol.length, lw=0.8, label="q_end / l")
        ax.set_ylabel("q_end / l")
    _mark(ax, crit, cont)
    ax.set_xlabel("time tbar = t c / L0")
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(f"vt = {vt:g}, {disc.n} elements; {sol.message}", fontsize=8)
    return fig


def _time_figures(scenarios, mesh, reduced, what):
    integrator = {"rtol": 1e-5} if reduced else None
    return [_time_figure(*run_with_critical_times(item, mesh=mesh, integrator=integrator),
                         what)
            for item in (scenarios if isinstance(scenarios, list | tuple) else [scenarios])]


def figure_7(scenarios, *, mesh: int | None = None, reduced: bool = False):
    """Paper Fig. 7: deflection of the lowest free node (the paper's node 2) with the
    total energy inset, ascents at vt = 0.2 ... 0.5; FE and continuum t* marked."""
    return _time_figures(scenarios, mesh, reduced, "deflection")


def figure_8(scenarios, *, mesh: int | None = None, reduced: bool = False):
    """Paper Fig. 8: total, kinetic and potential energy through the onset of
    divergence (E_P turns negative first)."""
    return _time_figures(scenarios, mesh, reduced, "energies")


def figure_9(scenarios, *, mesh: int | None = None, progress: bool = False):
    """Paper Fig. 9: real and imaginary parts of the first three eigenvalues, ascents."""
    return _eigen_figures(scenarios, mesh, progress)


def figure_11(scenarios, *, mesh: int | None = None, progress: bool = False):
    """Paper Fig. 11: the first three eigenvalues during descents (flutter)."""
    return _eigen_figures(scenarios, mesh, progress)


def figure_12(scenarios, *, mesh: int | None = None, reduced: bool = False):
    """Paper Fig. 12: the aerostat's deflection relative to the changing length, q_end/l,
    during descents."""
    return _time_figures(scenarios, mesh, reduced, "scaled")


def figure_10(scenario, *, mesh: int | None = None):
    """Paper Fig. 10: deployment charts for the scenario's system and the buoyancies and
    rates of its ``[stability]`` section; returns the figure and the chart dataset."""
    sc = _scenario(scenario, mesh)
    v = sc["stability"]
    ds = deployment_chart(sc.build_system(),
                          np.linspace(v["rate_min_m_s"], v["rate_max_m_s"], v["rates"]),
                          list(v["buoyancies_n"]), sc["mesh"]["elements"])
    return chart_figure(ds, title="Deployment charts"), ds
