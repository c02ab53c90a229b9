"""The paper's figures: one ``figure_N`` function per figure (Figs. 2-17).

A figure function takes the scenario path (or list of paths, in panel order) and the
keyword options it declares among ``mesh`` (number of elements) and ``reduced`` (a
cheaper run); it returns a figure, a list of figures (one per panel) or a pair
``(figure, dataset)``. :data:`tetherdyn.reproduce.FIGURES` names each figure's function
and scenario files.
"""

from __future__ import annotations

import contextlib
from pathlib import Path

import numpy as np

from ..casestudy import run_case_study
from ..charts import _scenario, deployment_chart, run_with_critical_times, stability_analysis
from ..plots import (
    _mark,
    _time_figure,
    case_study_figure,
    chart_figure,
    comparison_figures,
    eigenvalue_figure,
    new_figure,
    sweep_figure,
)
from ..scenario import (
    ForcedResponse,
    Scenario,
    comparison_from_scenario,
    forced_response,
    load_scenario,
    sweep_from_scenario,
)

__all__ = [
    "shared_runs",
    "figure_2", "figure_3", "figure_4", "figure_5", "figure_6", "figure_7", "figure_8",
    "figure_9", "figure_10", "figure_11", "figure_12", "figure_13", "figure_14",
    "figure_15", "figure_16", "figure_17",
]


# ------------------------------------------ one-mode model against finite elements (2-5)
_RUNS: dict | None = None
"""The comparisons computed inside :func:`shared_runs` (None outside)."""


@contextlib.contextmanager
def shared_runs():
    """Inside this block each one-mode comparison (the runs of Figs. 2-5, which draw
    four figures from the same four scenario files) is computed once per scenario file
    and options and reused: the same numbers, a quarter of the work. The runs are
    dropped when the outermost block ends (a changed file is read again next time)."""
    global _RUNS
    outer = _RUNS is not None
    if not outer:
        _RUNS = {}
    try:
        yield
    finally:
        if not outer:
            _RUNS = None


def _comparison(path, mesh: int | None, reduced: bool):
    key = (str(Path(path).resolve()), mesh, bool(reduced)) \
        if isinstance(path, str | Path) else None
    if _RUNS is not None and key in _RUNS:
        return _RUNS[key]
    c = comparison_from_scenario(load_scenario(path), mesh=mesh, reduced=reduced)
    if _RUNS is not None and key is not None:
        _RUNS[key] = c
    return c


def _paper_figure(key: str, scenarios, mesh: int | None, reduced: bool):
    paths = [scenarios] if not isinstance(scenarios, list | tuple) else list(scenarios)
    figs = []
    for p in paths:
        c = _comparison(p, mesh, reduced)
        figs.append(comparison_figures(c, title=c.deployment.description)[key])
    return figs if len(figs) > 1 else figs[0]


def figure_2(scenarios, *, mesh: int | None = None, reduced: bool = False):
    """Paper Fig. 2 (one figure per panel): FE tip response with the WKB envelope."""
    return _paper_figure("envelope", scenarios, mesh, reduced)


def figure_3(scenarios, *, mesh: int | None = None, reduced: bool = False):
    """Paper Fig. 3: FE first natural frequency against psi and psibar."""
    return _paper_figure("frequency", scenarios, mesh, reduced)


def figure_4(scenarios, *, mesh: int | None = None, reduced: bool = False):
    """Paper Fig. 4: FE first mode shape against sin(pi z / 2)."""
    return _paper_figure("mode_shape", scenarios, mesh, reduced)


def figure_5(scenarios, *, mesh: int | None = None, reduced: bool = False):
    """Paper Fig. 5: energy of the FE first mode against the WKB energy."""
    return _paper_figure("energy", scenarios, mesh, reduced)


# ------------------------------------------------------------- divergence in time (6)
def figure_6(scenario, *, mesh: int | None = None, reduced: bool = False):
    """Paper Fig. 6: nodal deflections of an ascent at ``vt = 0.0175`` through divergence.

    Panels (one figure each): (a) the lower free nodes over the whole ascent, (b) the same
    near the onset, (c) the upper nodes, (d) the same near the onset; the finite-element
    critical time ``t*`` (eigenvalue analysis) and the continuum ``t*`` (effective base
    tension vanishes) are marked. Time in ``tbar`` with seconds on the top axis;
    deflections ``y / L0``. ``reduced`` integrates to a looser tolerance.
    """
    _, tether, sol, crit, cont = run_with_critical_times(
        scenario, mesh=mesh,
        integrator={"rtol": 1e-5, "output_points": 2001} if reduced else None)
    dep = tether.deployment
    s = tether.system
    t, q = sol.t_nondim, sol.q_nondim[:, :, 0]
    n = tether.n
    lower = [k for k in range(min(5, n))]                 # free nodes 1..5 (paper: 2..6)
    upper = [k for k in range(max(0, n - 5), n)]          # the top five (last: aerostat)
    t_on = crit.t_nondim if crit.found else t[-1]
    win = t >= t_on - 0.03 * (t[-1] - t[0])
    figs = []
    for nodes, name in ((lower, "lower"), (upper, "upper")):
        for zoom in (False, True):
            fig, ax = new_figure(width=6.4, height=3.0)
            sel = win if zoom else slice(None)
            for k in nodes:
                label = "aerostat" if k == n - 1 else f"node {k + 2}"
                ax.plot(t[sel], q[sel, k], lw=0.8, label=label)
            if crit.found:
                ax.axvline(crit.t_nondim, color="k", ls="--", lw=0.8,
                           label="t* (FE eigenvalues)")
            if cont.found:
                ax.axvline(cont.t_nondim, color="r", ls=":", lw=0.8, label="t* (continuum)")
            ax.set_xlabel("time tbar = t c / L0")
            ax.set_ylabel("deflection eta = y / L0")
            top = ax.secondary_xaxis("top", functions=(s.time_to_si, s.time_to_nondim))
            top.set_xlabel("time [s]")
            where = "near the onset" if zoom else "whole ascent"
            ax.set_title(f"{name} nodes, {where}: vt = {float(dep.rate_nondim(t[0])):g}, "
                         f"{n} elements (node 1 is the ground roller)", fontsize=8)
            ax.legend(fontsize=7, ncol=2)
            figs.append(fig)
    return figs


# ----------------------------------------------------- stability, deployment charts (7-12)
def _eigen_figures(scenarios, mesh, callback):
    figs = []
    for sc in scenarios if isinstance(scenarios, list | tuple) else [scenarios]:
        hist, crit, cont = stability_analysis(sc, mesh=mesh, callback=callback)
        vt = float(hist.rate_nondim[0])
        fig = eigenvalue_figure(hist, title=f"vt = {vt:g}: {crit.message}")
        for a in fig.axes:
            _mark(a, crit, cont)
        figs.append(fig)
    return figs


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


def figure_9(scenarios, *, mesh: int | None = None, callback=None):
    """Paper Fig. 9: real and imaginary parts of the first three eigenvalues, ascents.

    ``callback(time_s, fraction)`` follows each eigenvalue history (a progress bar)."""
    return _eigen_figures(scenarios, mesh, callback)


def figure_11(scenarios, *, mesh: int | None = None, callback=None):
    """Paper Fig. 11: the first three eigenvalues during descents (flutter).

    ``callback(time_s, fraction)`` follows each eigenvalue history (a progress bar)."""
    return _eigen_figures(scenarios, mesh, callback)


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


# ---------------------------------------------------- wind and case studies (13, 16, 17)
def forced_response_figure(fr: ForcedResponse, *, title: str = ""):
    """Two panels (paper Fig. 13): the steady air-speed profile and the tip deflection,
    with the tether inclination on a twin axis."""
    sol = fr.solution
    fig, (ax_a, ax_b) = new_figure(nrows=1, ncols=2, width=9.0, height=3.4)
    zmax = float(np.max(sol.length_m))
    z = np.linspace(0.0, max(zmax, 1.0), 300)
    u = fr.wind.speed(z, 0.0) if fr.wind is not None else np.zeros_like(z)
    ax_a.plot(u, z)
    ax_a.set_xlabel("wind speed [m/s]")
    ax_a.set_ylabel("altitude [m]")
    ax_a.set_title("(a) steady air-speed profile")
    t_s = sol.time_s
    ax_b.plot(t_s, sol.tip_deflection_m[:, 0], label="tip deflection")
    ax_b.set_xlabel("time [s]")
    ax_b.set_ylabel("aerostat deflection [m]")
    ax_b.set_title("(b) tip deflection")
    ax2 = ax_b.twinx()
    ax2.plot(t_s, fr.inclination.max_deg[:, 0], "C1", lw=0.8, label="inclination")
    ax2.set_ylabel("largest inclination [deg]")
    fig.suptitle(title, fontsize=8)
    return fig


def figure_13(scenario, *, mesh: int | None = None, reduced: bool = False):
    """Paper Fig. 13: steady wind during an ascent at vt = 0.0025."""
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if reduced:
        sc = sc.updated({"integrator": {"rtol": 1e-4}})
    fr = forced_response(sc, mesh=mesh if mesh is not None else (20 if reduced else None))
    fig = forced_response_figure(
        fr, title=f"Fig. 13: steady wind, ascent vt = 0.0025; peak inclination "
                  f"{fr.inclination.peak_deg:.2f} deg")
    return fig, fr.to_dataset()


def _case_figure(which, mesh, reduced):
    cs = run_case_study(which, mesh=mesh if mesh is not None else (20 if reduced else None),
                        eigen_points=60 if reduced else 120)
    return case_study_figure(cs), cs.to_dataset()


def figure_16(scenario, *, mesh: int | None = None, reduced: bool = False):
    """Paper Fig. 16: case study I (to 5 km); ``scenario`` a path, 1 or 2."""
    return _case_figure(scenario, mesh, reduced)


def figure_17(scenario, *, mesh: int | None = None, reduced: bool = False):
    """Paper Fig. 17: case study II (toward 12 km); ``scenario`` a path, 1 or 2."""
    return _case_figure(scenario, mesh, reduced)


# ------------------------------------------------------------------- gust sweeps (14, 15)
def _sweep_figure(path, *, mesh, reduced, title):
    sc = load_scenario(path)
    res = sweep_from_scenario(sc, mesh=mesh, reduced=reduced)
    fig = sweep_figure(res, highlight=sc["sweep"]["highlight_nondim"], title=title)
    return fig, res.to_dataset()


def figure_14(scenario, *, mesh: int | None = None, reduced: bool = False):
    """Paper Fig. 14: harmonic gust during an ascent at vt = 0.0025."""
    return _sweep_figure(scenario, mesh=mesh, reduced=reduced,
                   title="Fig. 14: gust u/c = 0.1 sin(w t), ascent vt = 0.0025")


def figure_15(scenario, *, mesh: int | None = None, reduced: bool = False):
    """Paper Fig. 15: harmonic gust during a descent at vt = -0.0025."""
    return _sweep_figure(scenario, mesh=mesh, reduced=reduced,
                   title="Fig. 15: gust u/c = 0.1 sin(w t), descent vt = -0.0025")
