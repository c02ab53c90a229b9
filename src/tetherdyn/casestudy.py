"""Forced response in wind and the paper's two case studies (section VII, Figs. 13, 16-17).

:func:`~tetherdyn.scenario.forced_response` runs a scenario with its ``[wind]`` section:
the aerodynamic model's added mass and damping join the aerostat, its force drives the
tip, the run starts from the static deflection under the wind at the start (``wind.start =
"equilibrium"``) or from ``[initial]``, and the tether's inclination is checked against
the small-angle limit along the run.

:func:`run_case_study` adds the quasi-static eigenvalue history and the verdict: stable
over the whole deployment, or unstable from ``t*`` (finite-element value for the run's
mesh, with the added mass and aerodynamic damping when ``wind.stability_added_mass``),
beside the continuum ``t*`` where the effective base tension vanishes. The two packaged
case studies (``scenarios/case_study_1.toml``, ``case_study_2.toml``) are the Table 1
aerostat climbing at 1.2 m/s with a smooth start and stop, (I) to 5 km, (II) with the
cruise held until 10 000 s (toward 12 km), in the packaged representative wind profile.

The paper's measured wind profile is not published; the representative profile gives a
different offset, but the stability verdicts do not depend on the wind (the wind enters
only as a force: the linear model's stiffness does not see it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import exact, stability
from .errors import InputError
from .model import TipLoad
from .results import netcdf_attrs
from .scenario import ForcedResponse, Scenario, _prepare, _run_forced, load_scenario

__all__ = [
    "CaseStudy",
    "run_case_study",
    "case_study_path",
]

SCENARIOS = Path(__file__).resolve().parent / "scenarios"

OVERRUN = 0.01
"""A run that the stability analysis predicts to diverge is continued for this fraction
of ``t*`` past ``t*`` and stopped (the linear model is meaningless beyond)."""


# =================================================================== case studies
def case_study_path(number: int | str) -> Path:
    """The packaged scenario of case study 1 or 2."""
    if str(number) not in ("1", "2"):
        raise InputError(f"no case study {number!r}; choose 1 or 2")
    return SCENARIOS / f"case_study_{number}.toml"



@dataclass(frozen=True, eq=False)
class CaseStudy:
    """A case study: the run in wind, the eigenvalue history and the verdict.

    ``critical`` is the finite-element ``t*`` for the run's mesh (with the aerodynamic
    added mass and damping when the scenario says so), ``continuum`` the converged
    value; ``stable`` is True when neither is found inside the deployment.
    """

    name: str
    forced: ForcedResponse
    history: object
    critical: object
    continuum: object
    info: dict = field(default_factory=dict)

    @property
    def stable(self) -> bool:
        return not (self.critical.found or self.continuum.found)

    @property
    def simulated_onset_s(self) -> float | None:
        """First output time [s] at which the run's potential energy is negative.

        ``E_P = q^T K q / 2 < 0`` needs an indefinite ``K``: the divergence signature in
        the simulation itself (DESIGN section 5), independent of the eigenvalue analysis.
        None if it never happens.
        """
        sol = self.forced.solution
        neg = np.flatnonzero(np.any(sol.potential_nondim < 0, axis=1))
        return float(sol.time_s[neg[0]]) if neg.size else None

    @property
    def verdict(self) -> str:
        """One line: stable, or unstable from t* (s and m)."""
        c, cc = self.critical, self.continuum
        if self.stable:
            return f"STABLE: {c.message}"
        first = c if c.found else cc
        line = (f"UNSTABLE: {first.kind} from t* = {first.time_s:.0f} s at L = "
                f"{first.length_m:.0f} m ({self.forced.solution.disc.n}-element model)")
        if cc.found:
            line += f"; continuum t* = {cc.time_s:.0f} s at L = {cc.length_m:.0f} m"
        return line

    def summary(self) -> str:
        """Lines a person can act on: verdict, wind offset, small-angle check, advice."""
        f = self.forced
        s, dep, sol = f.system, f.deployment, f.solution
        t0, t1 = dep.horizon_nondim
        L1 = s.length_to_si(float(dep.length_nondim(t1)))
        tip = sol.tip_deflection_m[:, 0]
        first = self.critical if self.critical.found else self.continuum
        before = sol.time_s <= (first.time_s if first.found else np.inf)
        peak_inc = (float(np.max(f.inclination.max_deg[before])) if np.any(before)
                    else f.inclination.peak_deg)
        if "wind" in f.scenario:
            air = (f"  wind: {f.wind.describe() if f.wind is not None else 'none'}; "
                   f"model {f.model.name} (added air mass {f.model.added_mass(s):.4g} kg, "
                   f"{f.model.added_mass(s) / s.aerostat_mass:.2f} x the aerostat)")
        else:
            air = "  wind: no [wind] section (no aerodynamic load)"
        lines = [f"{self.name}: {dep.description}", air, f"  verdict: {self.verdict}"]
        if sol.status != 0:
            stop = sol.message
        elif sol.time_s[-1] < dep.duration_s * (1 - 1e-9):
            stop = (f"stopped {100 * OVERRUN:g} % of t* after the predicted t* (the linear "
                    "model only grows past divergence)")
        else:
            stop = "reached the end of the deployment"
        when = " before t*" if first.found else ""
        lines.append(f"  run: {stop} at t = {sol.time_s[-1]:.0f} s; aerostat offset"
                     f"{when} up to {np.max(np.abs(tip[before])):.3g} m, tether inclination "
                     f"up to {peak_inc:.3g} deg")
        onset = self.simulated_onset_s
        if onset is not None:
            lines.append(f"  simulation: divergence (potential energy < 0) from t = {onset:.0f} s "
                         f"(L = {float(dep.state_si(onset)[0]):.0f}"
                         " m)")
        if f.inclination.warning:
            lines.append(f"  {f.inclination.warning}")
        if self.stable:
            lines.append(f"  action: the profile is stable to its final length {L1:.0f} m; "
                         "the quasi-static margin is shown in the eigenvalue history")
            if f.inclination.exceeded:
                lines.append(f"  caution: the wind tilts the tether past "
                             f"{f.inclination.limit_deg:g} deg from L = "
                             f"{f.inclination.first_length_m:.0f} m; above that the linear "
                             "model's offsets are not reliable (check with a nonlinear "
                             "model or limit the exposure)")
        else:
            v = float(s.rate_to_si(np.max(np.abs(dep.rate_nondim(dep.ppoly.x)))))
            fb = exact.divergence_buoyancy(s, L1, v)
            cont = self.continuum.length_m if self.continuum.found else first.length_m
            lines.append(
                f"  action: stop the ascent below {math.floor(cont / 100) * 100:.0f} m (where "
                f"the effective base tension vanishes), or raise the buoyancy to at least "
                f"{fb / 1e3:.0f} kN (now {s.buoyancy / 1e3:.0f} kN) to reach {L1:.0f} m")
        return "\n".join(lines)

    def to_dataset(self):
        """Run, eigenvalue history and verdict as one dataset (NetCDF-ready)."""
        ds = self.forced.to_dataset()
        h = self.history
        eig = h.to_dataset()
        eig = eig.rename({"time": "eigen_time", "time_s": "eigen_time_s",
                          "time_nondim": "eigen_time_nondim", "length_m": "eigen_length_m"})
        keep = ["eigen_length_m", "real_nondim", "imag_nondim", "growth_rate",
                "angular_frequency", "efolding_time", "classification"]
        for name in keep:
            ds[f"eig_{name}" if not name.startswith("eigen") else name] = eig[name]
        ds["rate_profile_m_s"] = ds["rate_m_s"]
        zmax = float(np.max(ds["length_m"].values))
        z = np.linspace(0.0, max(zmax, 1.0), 201)
        if self.forced.wind is not None:
            u = self.forced.wind.speed(z, 0.0)
        else:
            u = np.zeros_like(z)
        ds["wind_profile_m_s"] = (("altitude",), u, {"units": "m/s",
                                                     "long_name": "wind speed (t = 0)"})
        ds = ds.assign_coords(altitude_m=(("altitude",), z, {"units": "m"}))
        info = {"case": self.name, "verdict": self.verdict, "stable": int(self.stable),
                "simulated_onset_s": self.simulated_onset_s,
                "critical_time_s": self.critical.time_s,
                "critical_length_m": self.critical.length_m,
                "continuum_critical_time_s": self.continuum.time_s,
                "continuum_critical_length_m": self.continuum.length_m}
        info.update(self.info)
        ds.attrs.update(netcdf_attrs(info))
        return ds


def run_case_study(which, *, mesh: int | None = None, eigen_points: int = 120,
                   callback=None) -> CaseStudy:
    """Run case study ``1`` or ``2`` (or any wind scenario given as a path/Scenario).

    Returns a :class:`CaseStudy` with the forced response, the eigenvalue history of
    the first three modes at ``eigen_points`` instants, the finite-element and
    continuum critical times and the verdict.
    """
    if isinstance(which, Scenario):
        sc, name = which, Path(which.source).stem
    elif str(which) in ("1", "2"):
        sc, name = load_scenario(case_study_path(which)), f"case study {'I' * int(which)}"
    else:
        sc, name = load_scenario(which), Path(str(which)).stem
    if not isinstance(eigen_points, int) or eigen_points < 2:
        raise InputError(f"eigen_points must be an integer >= 2, got {eigen_points!r}")
    sc2, tether, wind, model = _prepare(sc, mesh)
    load = tether.load
    if sc2["wind"]["stability_added_mass"]:
        frozen = tether.with_load(TipLoad(added_mass_kg=load.added_mass_kg,
                                          damping_n_s_m=load.damping_n_s_m))
    else:
        frozen = tether.with_load(TipLoad())
    dep = tether.deployment
    t0_s, t1_s = tether.horizon_s
    crit = stability.critical_time(frozen, k=3)
    cont = stability.continuum_critical_time(dep)
    # past divergence the linear model only grows without bound: run to 1 % of t* beyond
    # the predicted t*, enough for the simulation to show the divergence itself. Flutter
    # (a descent, unstable from the start) grows slowly: the whole deployment is run.
    overrun = crit.found and crit.kind == "divergence" and crit.t_nondim > dep.horizon_nondim[0]
    t_end_s = crit.time_s + OVERRUN * (crit.time_s - t0_s) if overrun else None
    fr = _run_forced(sc2, tether, wind, model, t_end_s=t_end_s, callback=callback)
    times_s = np.linspace(t0_s, t1_s, eigen_points)
    hist = stability.eigenvalues(frozen, times_s, k=3, vectors=False)
    return CaseStudy(name, fr, hist, crit, cont,
                     info={"eigen_points": eigen_points,
                           "stability_added_mass": int(bool(frozen.load.added_mass_kg)),
                           "run_overrun_fraction": OVERRUN if overrun else 0.0})
