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
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from . import exact, stability
from .aerodynamics import ConstantDrag
from .atmosphere import ConstantAtmosphere, StandardAtmosphere
from .errors import InputError, require_positive
from .lift import ConstantVolumeLift, FixedLift, sphere_volume
from .model import TipLoad
from .results import cf_attrs, netcdf_attrs
from .scenario import ForcedResponse, Scenario, _prepare, _run_forced, load_scenario
from .statics import StaticsProblem, grounded_state, solve_equilibrium
from .tethermodel import Aerostat, HorizontalWind, TetherLine
from .wind import TableProfile

__all__ = [
    "CaseStudy",
    "NonlinearCaseStudy",
    "nonlinear_case_study",
    "case_study_problem",
    "run_case_study",
    "case_study_path",
    "case_study_tether",
    "NonlinearAscent",
    "nonlinear_ascent",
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
        the simulation itself (docs/theory.md section 4), independent of the eigenvalue analysis.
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
        ds = ds.assign_coords(altitude=(("altitude",), z, {
            "units": "m", "long_name": "altitude above the winch"}))
        info = {"case": self.name, "verdict": self.verdict, "stable": int(self.stable),
                "simulated_onset_s": self.simulated_onset_s,
                "critical_time_s": self.critical.time_s,
                "critical_length_m": self.critical.length_m,
                "continuum_critical_time_s": self.continuum.time_s,
                "continuum_critical_length_m": self.continuum.length_m}
        info.update(self.info)
        ds.attrs.update(netcdf_attrs(info))
        cf = cf_attrs(f"tetherdyn {self.name}: forced response in wind, eigenvalue "
                      "history and verdict (linear model)",
                      created_by="tetherdyn.casestudy.run_case_study",
                      scenario_text=self.forced.scenario.text)
        cf.pop("history")  # the run's own history line stays
        ds.attrs.update(cf)
        return ds


def _load_case(which) -> tuple[Scenario, str]:
    """The scenario and name of case study ``1``/``2``, a Scenario or a scenario file."""
    if isinstance(which, Scenario):
        return which, Path(which.source).stem
    if str(which) in ("1", "2"):
        return load_scenario(case_study_path(which)), f"case study {'I' * int(which)}"
    return load_scenario(which), Path(str(which)).stem


def run_case_study(which, *, mesh: int | None = None, eigen_points: int = 120,
                   callback=None) -> CaseStudy:
    """Run case study ``1`` or ``2`` (or any wind scenario given as a path/Scenario).

    Returns a :class:`CaseStudy` with the forced response, the eigenvalue history of
    the first three modes at ``eigen_points`` instants, the finite-element and
    continuum critical times and the verdict.
    """
    sc, name = _load_case(which)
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


# ======================================================= the ascent, nonlinear statics
def case_study_tether(mass_per_length_kg_m: float = 3.75) -> TetherLine:
    """A realistic tether of ``mass_per_length_kg_m`` (3.75 kg/m: the Table 1 tether).

    The paper gives only the mass per length. The values are engineering estimates for
    an electromechanical aerostat tether of that weight (an aramid strength member with
    copper conductors and a polyurethane jacket, the construction makers describe), not a
    datasheet:

    * diameter 45 mm: 3.75 kg/m at a mean density of about 2360 kg/m^3 (aramid 1440,
      copper 8960, jacket about 1200 kg/m^3, about half the mass in the aramid);
    * ``EA = 75 MN``: about 1.3e-3 m^2 of aramid (1.9 kg/m at 1440 kg/m^3) at a rope
      modulus of about 58 GPa, half the Kevlar 49 fibre modulus (112 GPa, DuPont Kevlar
      technical guide) for the helix and the conductors' slack; stretch 0.47 % at the
      350 kN of the Table 1 aerostat;
    * breaking strength 2.3 MN (fibre area x 3.0 GPa yarn strength x 0.6 rope
      efficiency), working load 900 kN (a factor of about 2.5);
    * ``C_dn = 1.2``: a circular cylinder in cross-flow at Reynolds numbers 1e4-1e5
      (Hoerner, *Fluid-Dynamic Drag*, 1965, ch. 3; 45 mm in 5-30 m/s of air);
      ``C_dt = 0.008`` on ``pi d``: skin friction of a long cylinder in axial flow
      (the TetherLine default, MoorDyn's form).

    Scaled with ``mass_per_length_kg_m`` at the same construction (``d ~ sqrt``,
    ``EA`` and strengths proportional).
    """
    k = require_positive("tether mass per length", mass_per_length_kg_m, "kg/m") / 3.75
    return TetherLine(mass_per_length_kg_m, axial_stiffness_n=75e6 * k,
                      diameter_m=0.045 * math.sqrt(k), normal_drag_coefficient=1.2,
                      tangential_drag_coefficient=0.008, working_load_n=900e3 * k,
                      breaking_strength_n=2.3e6 * k)


LIMIT_NAMES = ("none", "touchdown", "working_load", "min_elevation", "lift_exhausted")
"""Limit codes of :class:`NonlinearAscent` (the operating envelope's)."""


@dataclass(frozen=True, eq=False)
class NonlinearAscent:
    """The quasi-static nonlinear equilibrium along a case study's ascent.

    ``lengths_m`` (n,) unstretched lengths and their instants ``time_s`` / ``rate_m_s``
    / ``acceleration_m_s2``; one row per atmosphere (``labels``: ``"paper"``, constant
    density and fixed lift; ``"isa"``, ISA and a constant-volume helium sphere):
    ``states[i][j]`` the :class:`~tetherdyn.statics.Equilibrium` (None where no
    equilibrium exists), ``limit[i, j]`` the limit met (codes :data:`LIMIT_NAMES`),
    ``touchdown[i]`` the airborne state at the touchdown length (None if none).
    ``linear`` holds the linear model's verdict (empty when built from a scenario).
    """

    name: str
    lengths_m: np.ndarray
    time_s: np.ndarray
    rate_m_s: np.ndarray
    acceleration_m_s2: np.ndarray
    labels: tuple[str, ...]
    descriptions: tuple[str, ...]
    problems: tuple
    states: tuple
    limit: np.ndarray
    touchdown: tuple
    touchdown_time_s: np.ndarray
    method: str
    linear: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)

    def series(self, name: str) -> np.ndarray:
        """An :class:`Equilibrium` attribute (e.g. ``"altitude_m"``) as (atmosphere, length)."""
        out = np.full(self.limit.shape, np.nan)
        for i, row in enumerate(self.states):
            for j, e in enumerate(row):
                if e is not None:
                    out[i, j] = float(getattr(e, name))
        return out

    @property
    def touchdown_length_m(self) -> np.ndarray:
        """Touchdown length [m] per atmosphere (NaN if none within the run)."""
        return np.array([np.nan if td is None else td.touchdown_length_m
                         for td in self.touchdown])

    def first_limit(self, i: int) -> tuple[int, float]:
        """``(code, length [m])`` of the first limit met in atmosphere ``i`` (0, NaN)."""
        hit = np.flatnonzero(self.limit[i] != 0)
        if not hit.size:
            return 0, math.nan
        return int(self.limit[i, hit[0]]), float(self.lengths_m[hit[0]])

    def working_load_until_m(self, i: int) -> float:
        """Length [m] up to which the working load is exceeded from the start (linear
        interpolation of the largest tension between lengths; NaN if not exceeded)."""
        wl = self.problems[i].tether.working_load_n
        mt = self.series("max_tension_n")[i]
        if wl is None or not mt[0] > wl:
            return math.nan
        below = np.flatnonzero(mt <= wl)
        if not below.size:
            return float(self.lengths_m[-1])
        j = int(below[0])
        L0, L1 = self.lengths_m[j - 1], self.lengths_m[j]
        return float(L0 + (mt[j - 1] - wl) / (mt[j - 1] - mt[j]) * (L1 - L0))

    def to_dataset(self):
        """Labelled dataset (SI, ``units`` and ``long_name`` on every variable)."""
        import xarray as xr  # noqa: PLC0415 - as the other results

        def var(dims, data, units, long_name):
            return xr.Variable(dims, np.asarray(data), {"units": units, "long_name": long_name})

        g = ("atmosphere", "length")
        data = {
            "time_s": var(("length",), self.time_s, "s", "time of the ascent at the length"),
            "rate_m_s": var(("length",), self.rate_m_s, "m s-1", "pay-out rate Ldot"),
            "acceleration_m_s2": var(("length",), self.acceleration_m_s2, "m s-2",
                                     "pay-out acceleration Lddot"),
        }
        for name, units, long_name in (
                ("altitude_m", "m", "aerostat altitude"),
                ("blow_by_m", "m", "horizontal distance of the aerostat from the winch"),
                ("winch_angle_deg", "degree", "tether angle from vertical at the winch"),
                ("winch_elevation_deg", "degree", "tether elevation at the winch"),
                ("winch_tension_n", "N", "winch tension"),
                ("vertical_winch_n", "N", "vertical tension at the winch V_b"),
                ("effective_winch_tension_n", "N", "effective winch tension "
                 "T_b - rhoA v^2 (1 + eps_b)^2"),
                ("max_tension_n", "N", "largest tether tension"),
                ("aerostat_angle_deg", "degree", "tether angle from vertical at the aerostat")):
            data[name] = var(g, self.series(name), units, long_name)
        data["limit"] = var(g, self.limit.astype(np.int8), "1", "limit met: " + ", ".join(
            f"{k}={n}" for k, n in enumerate(LIMIT_NAMES)))
        td = self.touchdown
        per = ("atmosphere",)
        data["touchdown_length_m"] = var(per, self.touchdown_length_m, "m",
                                         "tether length at touchdown (V_b = 0)")
        data["touchdown_time_s"] = var(per, self.touchdown_time_s, "s", "time of touchdown")
        for name, attr, units, long_name in (
                ("touchdown_altitude_m", "altitude_m", "m", "aerostat altitude at touchdown"),
                ("touchdown_blow_by_m", "blow_by_m", "m", "blow-by at touchdown"),
                ("touchdown_tension_n", "winch_tension_n", "N", "winch tension at touchdown")):
            data[name] = var(per, [np.nan if t is None else getattr(t, attr) for t in td],
                             units, long_name)
        codes = [self.first_limit(i) for i in range(len(self.labels))]
        data["first_limit"] = var(per, np.array([c for c, _ in codes], np.int8), "1",
                                  "first limit met with increasing length (codes as limit)")
        data["first_limit_length_m"] = var(per, [x for _, x in codes], "m",
                                           "first sampled length at which a limit is met")
        data["working_load_exceeded_until_m"] = var(
            per, [self.working_load_until_m(i) for i in range(len(self.labels))], "m",
            "length up to which the working load is exceeded from the start")
        data["max_altitude_m"] = var(per, np.nanmax(self.series("altitude_m"), axis=1), "m",
                                     "highest aerostat altitude of the ascent")
        lin = self.linear
        for key, units, long_name in (
                ("critical_time_s", "s", "linear model: finite-element critical time t*"),
                ("critical_length_m", "m", "linear model: finite-element critical length L*"),
                ("continuum_critical_time_s", "s", "linear model: continuum t*"),
                ("continuum_critical_length_m", "m", "linear model: continuum L*"),
                ("inclination_first_time_s", "s", "linear run: inclination past its limit "
                 "from this time"),
                ("inclination_first_length_m", "m", "linear run: inclination past its limit "
                 "from this length"),
                ("inclination_peak_deg", "degree", "linear run: largest tether inclination")):
            value = lin.get(key)
            data[f"linear_{key}"] = var((), np.nan if value is None else float(value), units,
                                        long_name)
        coords = {
            "atmosphere": var(("atmosphere",), np.array(self.labels), "1",
                              "paper: constant density, fixed lift; isa: ICAO standard "
                              "atmosphere, constant-volume helium sphere"),
            "length": var(("length",), self.lengths_m, "m", "unstretched tether length"),
        }
        ds = xr.Dataset(data, coords=coords)
        tl = self.problems[0].tether
        attrs = {**cf_attrs("tetherdyn: case study ascent, nonlinear quasi-static "
                            "equilibrium", created_by="tetherdyn.casestudy.nonlinear_ascent"),
                 "case": self.name, "method": self.method,
                 "tether_axial_stiffness_n": tl.axial_stiffness_n,
                 "tether_diameter_m": tl.diameter_m,
                 "tether_normal_drag_coefficient": tl.normal_drag_coefficient,
                 "tether_tangential_drag_coefficient": tl.tangential_drag_coefficient,
                 "tether_working_load_n": tl.working_load_n,
                 "linear_verdict": lin.get("verdict"),
                 "linear_inclination_warning": lin.get("inclination_warning")}
        for lab, desc in zip(self.labels, self.descriptions, strict=True):
            attrs[f"{lab}_description"] = desc
        attrs.update(self.info)
        ds.attrs.update(netcdf_attrs(attrs))
        return ds

    def summary(self, sample_lengths_m=(2000.0, 4000.0, 6000.0, 8000.0)) -> str:
        """The "nonlinear statics" block of ``tetherdyn case-study``."""
        tl = self.problems[0].tether
        ea = ("inextensible" if tl.inextensible else f"EA {tl.axial_stiffness_n / 1e6:g} MN")
        wl = ("" if tl.working_load_n is None
              else f", working load {tl.working_load_n / 1e3:g} kN")
        lines = [f"nonlinear statics ({self.method}; tether {tl.mass_per_length_kg_m:g} kg/m, "
                 f"{ea}, d {1e3 * tl.diameter_m:g} mm, C_dn {tl.normal_drag_coefficient:g}, "
                 f"C_dt {tl.tangential_drag_coefficient:g}{wl}):"]
        alt, x, ang, T = (self.series(k) for k in ("altitude_m", "blow_by_m",
                                                    "winch_angle_deg", "winch_tension_n"))
        for i, (lab, desc) in enumerate(zip(self.labels, self.descriptions, strict=True)):
            lines.append(f"  {lab}: {desc}")
            pts = []
            for Ls in sample_lengths_m:
                j = int(np.argmin(np.abs(self.lengths_m - Ls)))
                if abs(self.lengths_m[j] - Ls) > 1.0 or self.limit[i, j] in (1, 4):
                    continue
                pts.append(f"{self.lengths_m[j] / 1e3:g} km: z {alt[i, j]:.0f} m, blow-by "
                           f"{x[i, j]:.0f} m, {ang[i, j]:.1f} deg, {T[i, j] / 1e3:.0f} kN")
            if pts:
                lines.append("    at L = " + "; ".join(pts))
            td = self.touchdown[i]
            wlu = self.working_load_until_m(i)
            if not math.isnan(wlu):
                lines.append(f"    working load exceeded from the start to L = {wlu:.0f} m")
            if td is not None:
                lines.append(
                    f"    touchdown at L = {td.touchdown_length_m:.0f} m "
                    f"(t = {self.touchdown_time_s[i]:.0f} s): altitude {td.altitude_m:.0f} m, "
                    f"blow-by {td.blow_by_m:.0f} m, winch tension "
                    f"{td.winch_tension_n / 1e3:.0f} kN; beyond it the surplus lies on the "
                    "ground")
            elif np.any(self.limit[i] == 4):
                j = int(np.flatnonzero(self.limit[i] == 4)[0])
                lines.append(f"    lift exhausted (no equilibrium) from L = "
                             f"{self.lengths_m[j]:.0f} m")
            else:
                lines.append(f"    no touchdown up to L = {self.lengths_m[-1]:.0f} m "
                             f"(altitude {alt[i, -1]:.0f} m)")
        lin = self.linear
        if lin:
            crit = (f"{lin['critical_kind']} at t* = {lin['critical_time_s']:.0f} s, "
                    f"L* = {lin['critical_length_m']:.0f} m"
                    if lin.get("critical_time_s") is not None else "no critical time")
            if lin.get("continuum_critical_time_s") is not None:
                crit += (f" (continuum {lin['continuum_critical_time_s']:.0f} s, "
                         f"{lin['continuum_critical_length_m']:.0f} m)")
            lines.append(f"  linear model: {crit}")
            if lin.get("inclination_first_length_m") is not None:
                lines.append(f"    it tilts the tether past {lin['inclination_limit_deg']:g} "
                             f"deg from L = {lin['inclination_first_length_m']:.0f} m "
                             f"(t = {lin['inclination_first_time_s']:.0f} s), up to "
                             f"{lin['inclination_peak_deg']:.1f} deg")
            ref = lin.get("continuum_critical_length_m") or lin.get("critical_length_m")
            tds = [(lab, td) for lab, td in zip(self.labels, self.touchdown, strict=True)
                   if td is not None]
            if ref is not None and tds:
                lines.append("    nonlinear touchdown " + ", ".join(
                    f"{ref - td.touchdown_length_m:.0f} m ({lab})" for lab, td in tds)
                    + " before the continuum L*")
        return "\n".join(lines)


def case_study_problem(system, wind: HorizontalWind | None, model, *, atmosphere: str = "isa",
                       tether: TetherLine | None = None,
                       drag_coefficient: float | None = None,
                       gas_fill_altitude_m: float = 0.0) -> tuple[StaticsProblem, str]:
    """The nonlinear physics of a case study and a one-line description.

    ``system`` the linear scenario's :class:`~tetherdyn.system.System`, ``wind`` the
    steady horizontal wind, ``model`` its aerodynamic model (the aerostat's drag
    coefficient unless ``drag_coefficient`` [-] is given, and its added-mass
    coefficient), ``tether`` default :func:`case_study_tether`. ``atmosphere``:

    * ``"paper"``: constant air density (the system's) and fixed buoyancy ``F_b``;
    * ``"isa"``: the ICAO standard atmosphere and a constant-volume helium sphere of the
      system's radius filled at ``gas_fill_altitude_m`` [m] and sealed (the aerostat
      mass is then the hull and payload without the gas).
    """
    tl = case_study_tether(system.tether_mass_per_length) if tether is None else tether
    cd = model.drag_coefficient if drag_coefficient is None else drag_coefficient
    drag = ConstantDrag(cd)
    if atmosphere == "paper":
        ae = Aerostat(system.aerostat_mass, system.radius, FixedLift(system.buoyancy),
                      drag, model.added_mass_coefficient)
        return (StaticsProblem(tl, ae, wind, ConstantAtmosphere(system.air_density),
                               system.gravity),
                f"constant density {system.air_density:g} kg/m^3, fixed lift "
                f"{system.buoyancy / 1e3:g} kN")
    if atmosphere == "isa":
        isa = StandardAtmosphere()
        vol = sphere_volume(system.radius)
        lift = ConstantVolumeLift.filled_at(vol, gas_fill_altitude_m, isa)
        ae = Aerostat(system.aerostat_mass, system.radius, lift, drag,
                      model.added_mass_coefficient)
        return (StaticsProblem(tl, ae, wind, isa, system.gravity),
                f"ISA, constant-volume helium sphere r {system.radius:g} m (gas "
                f"{lift.gas_mass_kg / 1e3:.1f} t, full at {gas_fill_altitude_m:g} m)")
    raise InputError(f"unknown atmosphere {atmosphere!r}; choose paper or isa")


def _ascent_inputs(which):
    """System, deployment, wind field, aero model, name, case study (or None)."""
    if isinstance(which, CaseStudy):
        f = which.forced
        return f.system, f.deployment, f.wind, f.model, which.name, which, f.tether.n
    sc, name = _load_case(which)
    sc2, tether, wind, model = _prepare(sc, None)
    return tether.system, tether.deployment, wind, model, name, None, tether.n


def _steady_wind(wind, direction_deg: float) -> HorizontalWind | None:
    """The steady horizontal wind of a case study's field; tables held at their ends
    (nodes of a grounded or nearly grounded tether dip a little below 0 m)."""
    if wind is None:
        return None
    if isinstance(wind, TableProfile) and not wind.extrapolate:
        wind = replace(wind, extrapolate=True, _pchip=None)
    return HorizontalWind(wind, direction_deg)


def _instant_of_length(dep, lengths_m: np.ndarray):
    """Time, rate and acceleration at each length of a (non-decreasing) ascent."""
    t0, t1 = dep.horizon_s
    t = np.linspace(t0, t1, 40001)
    L, _, _ = dep.state_si(t)
    if np.any(np.diff(L) < -1e-9 * max(1.0, float(np.max(L)))):
        raise InputError("nonlinear ascent: the deployment is not an ascent (its length "
                         "decreases)")
    Lm = np.maximum.accumulate(L)
    keep = np.concatenate([[True], np.diff(Lm) > 0])
    ts = np.interp(lengths_m, Lm[keep], t[keep])
    _, v, a = dep.state_si(ts)
    return ts, np.asarray(v, float), np.asarray(a, float)


def _quasi_static(problem, L, v, a, mesh, initial, payout: bool, refine: int):
    """The pay-out state at ``L`` without the touchdown search (may have ``V_b < 0``);
    ``refine`` central-difference passes on the family derivative ``dR/dL``."""
    if not payout or (v == 0.0 and a == 0.0):
        return solve_equilibrium(problem, L, mesh=mesh, initial=initial, find_touchdown=False)
    kw = dict(mesh=mesh, rate_m_s=v, acceleration_m_s2=a, find_touchdown=False)
    state = solve_equilibrium(problem, L, initial=initial, **kw)
    dL = L / 100.0
    fam = None
    for _ in range(refine):
        plus = solve_equilibrium(problem, L + dL, initial=state, family_derivative=fam, **kw)
        minus = solve_equilibrium(problem, L - dL, initial=state, family_derivative=fam, **kw)
        fam = (plus.position_m - minus.position_m) / (2.0 * dL)
        state = solve_equilibrium(problem, L, initial=state, family_derivative=fam, **kw)
    return state


def _sweep(problem, lengths, times, rates, accels, mesh, payout, refine):
    """States, limits, touchdown state and time along the ascent for one problem."""
    n = lengths.size
    states: list = [None] * n
    limit = np.zeros(n, dtype=np.int8)
    prev, td, t_td = None, None, math.nan
    wl = problem.tether.working_load_n

    def vb(L, state_box):
        v, a = (float(np.interp(L, lengths, rates)), float(np.interp(L, lengths, accels)))
        try:
            e = _quasi_static(problem, L, v, a, mesh, state_box[0], payout, refine)
        except InputError:
            return -1.0
        if e.vertical_winch_n > 0.0:
            state_box[0] = e
        return e.vertical_winch_n

    for j, L in enumerate(lengths):
        if td is not None:
            e = grounded_state(problem, td, float(L))
        else:
            try:
                e = _quasi_static(problem, float(L), float(rates[j]), float(accels[j]), mesh,
                                  prev, payout, refine)
            except InputError:
                e = None
            if e is None or e.touchdown:
                if prev is None:
                    limit[j:] = 4
                    break
                box = [prev]
                L_td = brentq(vb, prev.length_m, float(L), args=(box,),
                              xtol=1e-9 * float(L), rtol=1e-13, maxiter=200)
                air = box[0]
                if e is None and air.vertical_winch_n > 1e-3 * abs(prev.vertical_winch_n):
                    # no equilibrium, and V_b did not go to zero: the lift ran out
                    limit[j:] = 4
                    break
                if air.length_m != L_td:   # the state exactly at the root
                    air = _quasi_static(problem, L_td, float(np.interp(L_td, lengths, rates)),
                                        float(np.interp(L_td, lengths, accels)), mesh, air,
                                        payout, refine)
                td = replace(air, touchdown_length_m=float(L_td))
                t_td = float(np.interp(L_td, lengths, times))
                e = grounded_state(problem, td, float(L))
        states[j] = e
        if e.touchdown:
            limit[j] = 1
        elif wl is not None and e.max_tension_n > wl:
            limit[j] = 2
        if not e.touchdown:
            prev = e
    return states, limit, td, t_td


def nonlinear_ascent(which, *, lengths_m=None, step_m: float = 500.0,
                     mesh: int | None = None, tether: TetherLine | None = None,
                     wind: str | HorizontalWind | None = "scenario",
                     aerostat_drag_coefficient: float | None = None, payout: bool = True,
                     refine: int = 1, gas_fill_altitude_m: float = 0.0,
                     atmospheres: tuple[str, ...] = ("paper", "isa")) -> NonlinearAscent:
    """The case study's ascent re-examined with the nonlinear statics.

    ``which``: a :class:`CaseStudy` (its linear verdict is carried along), a
    :class:`~tetherdyn.scenario.Scenario`, a path or ``1``/``2``. At ``lengths_m``
    (default: every ``step_m`` from the start length to the end length) the quasi-static
    state of the pay-out is computed by :mod:`tetherdyn.statics` at the instant's rate
    and acceleration (``payout=True``: the transport terms, the aerostat's velocity in
    its drag and the tether's material velocity in the tether drag; the family
    derivative ``dR/dL`` refined ``refine`` times by central differences, since the
    self-similar ``R / L`` is exact only in zero wind and underestimates ``V_b`` by some
    6 kN at 9 km in the representative wind) or, with ``payout=False``, the plain
    statics ``solve_equilibrium`` (the pay-out terms neglected).

    Two problems (``atmospheres``):

    * ``"paper"`` - the paper's assumptions: constant air density (the system's,
      1.205 kg/m^3), fixed net buoyancy ``F_b`` (500 kN) with the gas inside the mass;
    * ``"isa"`` - the ICAO standard atmosphere and a constant-volume helium sphere of
      the system's radius (30 m: 1.131e5 m^3), filled at ``gas_fill_altitude_m``
      (default sea level: 19.1 t of helium) and sealed; the aerostat mass (15 t) is then
      the hull and payload without the gas.

    Both use the aerostat drag ``C_D`` of the scenario's ``[wind]`` (default 0.2, on
    ``pi r^2``) and its added-mass coefficient, the steady wind of ``[wind]`` (``wind``:
    ``"scenario"``, None for still air, or a :class:`~tetherdyn.tethermodel.HorizontalWind`)
    blowing from 270 deg, and ``tether`` (default :func:`case_study_tether`). The
    touchdown length is found by ``brentq`` on the winch's vertical tension of the same
    quasi-static states; beyond it the grounded state (surplus on the ground) is shown.
    ``mesh``: elements (default the scenario's).
    """
    system, dep, field_, model, name, cs, n_case = _ascent_inputs(which)
    mesh_n = int(n_case if mesh is None else mesh)
    t0, t1 = dep.horizon_s
    L0, L1 = (float(x) for x in dep.state_si(np.array([t0, t1]))[0])
    if lengths_m is None:
        step = require_positive("step", step_m, "m")
        inner = np.arange(math.floor(L0 / step + 1.0) * step, L1, step)
        Ls = np.concatenate([[L0], inner[inner > L0 + 1e-6 * step], [L1]])
        if Ls[-1] - Ls[-2] < 1e-6 * step:
            Ls = Ls[:-1]
    else:
        Ls = np.asarray(lengths_m, dtype=float)
        if Ls.ndim != 1 or Ls.size == 0 or np.any(np.diff(Ls) <= 0) or Ls[0] <= 0:
            raise InputError("nonlinear ascent: lengths must be positive and increasing")
    times, rates, accels = _instant_of_length(dep, Ls)
    if isinstance(wind, str):
        if wind != "scenario":
            raise InputError(f"nonlinear ascent: wind must be 'scenario', None or a "
                             f"HorizontalWind, got {wind!r}")
        hw = _steady_wind(field_, 270.0)
    else:
        hw = wind
    tl = case_study_tether(system.tether_mass_per_length) if tether is None else tether
    cd = model.drag_coefficient if aerostat_drag_coefficient is None \
        else aerostat_drag_coefficient
    problems, descs = [], []
    for atm in atmospheres:
        p, desc = case_study_problem(system, hw, model, atmosphere=atm, tether=tl,
                                     drag_coefficient=cd,
                                     gas_fill_altitude_m=gas_fill_altitude_m)
        problems.append(p)
        descs.append(desc)
    rows, limits, tds, t_tds = [], [], [], []
    for p in problems:
        st, lim, td, t_td = _sweep(p, Ls, times, rates, accels, mesh_n, payout, refine)
        rows.append(tuple(st))
        limits.append(lim)
        tds.append(td)
        t_tds.append(t_td)
    how = ("quasi-static pay-out state at the instant's rate and acceleration"
           + (f", dR/dL refined {refine}x" if refine else ", self-similar dR/dL")
           if payout else "static equilibrium (pay-out terms neglected)")
    method = f"FE {mesh_n} elements, {how}, aerostat C_D {cd:g}"
    linear = {}
    if cs is not None:
        inc = cs.forced.inclination
        c = cs.critical if cs.critical.found else None
        cc = cs.continuum if cs.continuum.found else None
        linear = {"verdict": cs.verdict,
                  "critical_kind": None if c is None else c.kind,
                  "critical_time_s": None if c is None else c.time_s,
                  "critical_length_m": None if c is None else c.length_m,
                  "continuum_critical_time_s": None if cc is None else cc.time_s,
                  "continuum_critical_length_m": None if cc is None else cc.length_m,
                  "inclination_limit_deg": inc.limit_deg,
                  "inclination_first_time_s": inc.first_time_s,
                  "inclination_first_length_m": inc.first_length_m,
                  "inclination_peak_deg": inc.peak_deg,
                  "inclination_warning": inc.warning}
    return NonlinearAscent(name, Ls, times, rates, accels, tuple(atmospheres), tuple(descs),
                           tuple(problems), tuple(rows), np.vstack(limits), tuple(tds),
                           np.array(t_tds), method, linear,
                           info={"wind": "none" if hw is None else hw.describe(),
                                 "payout_terms": int(bool(payout)), "refine": refine,
                                 "gas_fill_altitude_m": gas_fill_altitude_m})


# ================================================ the case studies with the nonlinear model
NONLINEAR_EVENTS = ("touchdown", "slack")
"""Events that stop the nonlinear re-run of a case study. The working load is not one:
a constant-volume sphere filled at sea level pulls more than the working load while the
tether is short, so it is reported as the period it is exceeded instead."""


@dataclass(frozen=True, eq=False)
class NonlinearCaseStudy:
    """A case study re-run with the nonlinear model, beside the linear model's run.

    ``solution`` the :class:`~tetherdyn.nlintegrate.NonlinearSolution` of the ascent
    (from the quasi-static state in the steady wind at the start; stopped at touchdown
    or slack), ``limits`` the :class:`~tetherdyn.nlstability.DeploymentVerdict` of the
    deflected state along the deployment (first limit met, each limit's time and
    length), ``linear`` the linear :class:`CaseStudy` (None when not run),
    ``description`` the physics in one line. Times in seconds on the deployment's clock.
    """

    name: str
    solution: object
    limits: object
    description: str
    linear: CaseStudy | None = None
    info: dict = field(default_factory=dict)
    scenario_text: str | None = None

    @property
    def working_load_n(self) -> float | None:
        """The tether's working load [N] (None if not set)."""
        return self.solution.model.problem.tether.working_load_n

    def max_tension_n(self) -> np.ndarray:
        """Largest tension along the tether (elements and winch) at each output [N]."""
        sol = self.solution
        return np.maximum(np.max(sol.tension_n, axis=1), sol.winch_tension_n)

    def working_load_exceeded_s(self) -> tuple[float, float] | None:
        """``(first, last)`` output times [s] at which the largest tension exceeds the
        working load (None if it never does, or no working load is set)."""
        wl = self.working_load_n
        if wl is None:
            return None
        over = np.flatnonzero(self.max_tension_n() > wl)
        if not over.size:
            return None
        t = self.solution.time_s
        return float(t[over[0]]), float(t[over[-1]])

    def summary(self) -> str:
        """The "nonlinear model" block of ``tetherdyn case-study``."""
        sol, vd = self.solution, self.limits
        m = sol.model
        tl = m.problem.tether
        ea = "inextensible" if tl.inextensible else f"EA {tl.axial_stiffness_n / 1e6:g} MN"
        r = sol.aerostat_position_m
        blow = np.hypot(r[:, 0], r[:, 1])
        lines = [f"{self.name}, nonlinear model ({self.description}; tether {ea}, d "
                 f"{1e3 * tl.diameter_m:g} mm; {m.n} elements, generalized-alpha):"]
        if sol.status == 0:
            end = "reached the end of the deployment"
        elif sol.event is not None:
            end = f"stopped by {sol.event.replace('_', ' ')} at t = {sol.event_time_s:.0f} s"
        else:
            end = f"failed: {sol.message}"
        lines.append(f"  run: {end}; at t = {sol.time_s[-1]:.0f} s (L = "
                     f"{sol.length_m[-1]:.0f} m) altitude {r[-1, 2]:.0f} m, blow-by "
                     f"{blow[-1]:.0f} m, winch tension {sol.winch_tension_n[-1] / 1e3:.0f} "
                     f"kN at {sol.winch_angle_deg[-1]:.1f} deg from vertical")
        pts = []
        for Ls in (2000.0, 4000.0, 6000.0, 8000.0):
            if Ls > sol.length_m[-1]:
                break
            j = int(np.argmin(np.abs(sol.length_m - Ls)))
            pts.append(f"{sol.length_m[j] / 1e3:.3g} km: z {r[j, 2]:.0f} m, blow-by "
                       f"{blow[j]:.0f} m, {sol.winch_tension_n[j] / 1e3:.0f} kN")
        if pts:
            lines.append("    at L = " + "; ".join(pts))
        wl = self.working_load_exceeded_s()
        if wl is not None:
            lines.append(f"    working load {self.working_load_n / 1e3:g} kN exceeded from "
                         f"t = {wl[0]:.0f} s to {wl[1]:.0f} s (largest tension "
                         f"{np.max(self.max_tension_n()) / 1e3:.0f} kN)")
        lines.append(f"  first limit of the deflected state: {vd.message}")
        lin = self.linear
        if lin is not None:
            sl = lin.forced.solution
            lines.append(f"  linear model: {lin.verdict}")
            t_cmp = min(float(sl.time_s[-1]), float(sol.time_s[-1]))
            jl = int(np.searchsorted(sl.time_s, t_cmp, side="right") - 1)
            jn = int(np.searchsorted(sol.time_s, t_cmp, side="right") - 1)
            off = abs(float(sl.tip_deflection_m[jl, 0]))
            lines.append(f"    at t = {t_cmp:.0f} s: aerostat offset {off:.0f} m (linear) "
                         f"against blow-by {blow[jn]:.0f} m and altitude "
                         f"{r[jn, 2]:.0f} m (nonlinear)")
        return "\n".join(lines)

    def to_dataset(self):
        """Both runs side by side on the ``time`` of the deployment's output grid (NaN
        where a run has ended), the limits of the deflected state on ``limit``; CF-1.10
        (:func:`tetherdyn.results.cf_attrs`)."""
        import xarray as xr  # noqa: PLC0415 - as the other results

        from .results import time_coords  # noqa: PLC0415

        sol, vd, lin = self.solution, self.limits, self.linear
        dep = sol.model.deployment
        grid = _comparison_times(self)
        L, v, _ = dep.state_si(grid)

        def var(dims, data, units, long_name):
            return xr.Variable(dims, np.asarray(data, dtype=float),
                               {"units": units, "long_name": long_name})

        r = sol.aerostat_position_m
        data = {
            "length_m": var(("time",), L, "m", "unstretched tether length L(t)"),
            "rate_m_s": var(("time",), v, "m s-1", "pay-out rate dL/dt"),
            "nonlinear_altitude_m": var(("time",), _on(grid, sol.time_s, r[:, 2]), "m",
                                        "aerostat altitude, nonlinear model"),
            "nonlinear_blow_by_m": var(("time",), _on(grid, sol.time_s,
                                                      np.hypot(r[:, 0], r[:, 1])),
                                       "m", "aerostat blow-by (horizontal distance from "
                                       "the winch), nonlinear model"),
            "nonlinear_winch_tension_n": var(("time",), _on(grid, sol.time_s,
                                                            sol.winch_tension_n), "N",
                                             "winch tension, nonlinear model"),
            "nonlinear_winch_angle_deg": var(("time",), _on(grid, sol.time_s,
                                                            sol.winch_angle_deg), "degree",
                                             "tether angle from vertical at the winch, "
                                             "nonlinear model"),
            "nonlinear_max_tension_n": var(("time",), _on(grid, sol.time_s,
                                                          self.max_tension_n()), "N",
                                           "largest tether tension, nonlinear model"),
        }
        names = list(vd.limits)
        hits = [vd.limits[n] for n in names]
        data["limit_time_s"] = var(("limit",), [h.time_s for h in hits], "s",
                                   "time the limit of the deflected state is first met "
                                   "(NaN: never)")
        data["limit_length_m"] = var(("limit",), [h.length_m for h in hits], "m",
                                     "tether length where the limit is first met")
        attrs = {"case": self.name, "nonlinear_description": self.description,
                 "nonlinear_first_limit": vd.limit, "nonlinear_first_limit_kind": vd.kind,
                 "nonlinear_first_limit_time_s": vd.time_s,
                 "nonlinear_first_limit_length_m": vd.length_m,
                 "nonlinear_limit_message": vd.message,
                 "nonlinear_run_status": sol.status, "nonlinear_run_message": sol.message,
                 "nonlinear_run_event": sol.event or "none",
                 "nonlinear_run_event_time_s": sol.event_time_s,
                 "nonlinear_elements": sol.model.n,
                 "tether_axial_stiffness_n": sol.model.axial_stiffness_n,
                 "tether_working_load_n": self.working_load_n}
        if lin is not None:
            sl = lin.forced.solution
            tl = sl.time_s
            s = sl.system
            rate = np.asarray(sl.deployment.state_si(tl)[1], dtype=float)
            p_b = (stability.effective_base_tension(sl.deployment, tl)
                   + s.tether_mass_per_length * rate**2)
            data["linear_altitude_m"] = var(("time",), _on(grid, tl, sl.length_m), "m",
                                            "aerostat altitude, linear model (vertical "
                                            "tether: the tether length)")
            data["linear_blow_by_m"] = var(("time",), _on(grid, tl,
                                                          np.abs(sl.tip_deflection_m[:, 0])),
                                           "m", "aerostat lateral offset, linear model")
            data["linear_winch_tension_n"] = var(("time",), _on(grid, tl, p_b), "N",
                                                 "base tension P(0, t) = F - m a - rhoA "
                                                 "(g + a) L, linear model")
            attrs.update({"linear_verdict": lin.verdict, "linear_stable": int(lin.stable),
                          "linear_critical_time_s": lin.critical.time_s,
                          "linear_critical_length_m": lin.critical.length_m,
                          "linear_continuum_critical_time_s": lin.continuum.time_s,
                          "linear_continuum_critical_length_m": lin.continuum.length_m,
                          "linear_inclination_warning": lin.forced.inclination.warning or "",
                          "linear_elements": sl.disc.n})
        attrs.update(self.info)
        ds = xr.Dataset(data, coords={**time_coords(grid),
                                      "limit": ("limit", np.array(names, dtype=str),
                                                {"units": "1", "long_name": "limit of the "
                                                 "deflected state (nlstability.LIMITS)"})})
        ds.attrs = {**cf_attrs(f"tetherdyn {self.name}: linear and nonlinear models side "
                               "by side", created_by="tetherdyn.casestudy."
                               "NonlinearCaseStudy", scenario_text=self.scenario_text),
                    **netcdf_attrs(attrs)}
        return ds


def _on(grid: np.ndarray, t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``y(t)`` on ``grid`` (linear interpolation; NaN outside the run's times)."""
    t = np.asarray(t, dtype=float)
    out = np.interp(grid, t, np.asarray(y, dtype=float))
    out[(grid < t[0] - 1e-9 * max(1.0, abs(t[0]))) | (grid > t[-1] * (1 + 1e-12) + 1e-9)] \
        = np.nan
    return out


def _comparison_times(ncs: NonlinearCaseStudy) -> np.ndarray:
    """The common time grid: the nonlinear run's outputs, with the linear run's
    beyond them."""
    t = np.asarray(ncs.solution.time_s, dtype=float)
    if ncs.linear is not None:
        tl = np.asarray(ncs.linear.forced.solution.time_s, dtype=float)
        t = np.union1d(t, tl)
    return t


def nonlinear_case_study(which, *, mesh: int | None = None, linear: CaseStudy | None = None,
                         atmosphere: str = "isa", tether: TetherLine | None = None,
                         gas_fill_altitude_m: float = 0.0, k: int = 3, samples: int = 24,
                         rtol: float | None = None, atol_m: float | None = None,
                         callback=None) -> NonlinearCaseStudy:
    """Case study ``1``/``2`` (or a wind scenario) re-run with the nonlinear model.

    A scenario with ``[model] kind = "nonlinear"`` runs its own physics
    (:meth:`~tetherdyn.scenario.Scenario.build_nonlinear`). Otherwise the physics is
    :func:`case_study_problem` of the scenario's system, aerodynamic model and steady
    ``[wind]`` profile (from 270 deg) in ``atmosphere`` (default ``"isa"``: the
    standard atmosphere and a constant-volume helium sphere filled at
    ``gas_fill_altitude_m``), with ``tether`` (default :func:`case_study_tether`), on
    ``mesh`` elements (default the scenario's) and the scenario's deployment.

    The ascent is integrated (:func:`~tetherdyn.nlintegrate.simulate_nonlinear`,
    tolerances ``rtol`` and ``atol_m`` [m], default 1e-4 or a nonlinear scenario's
    ``[model]`` values, as its ``rho_infinity``; output at the scenario's output times)
    from the quasi-static state at the start, stopped at touchdown or slack
    (:data:`NONLINEAR_EVENTS`), and the deflected state is checked along the deployment
    (:func:`~tetherdyn.nlstability.deployment_limits`, ``k`` tracked modes,
    ``samples`` instants; the working load reported from the run, not as a limit).
    ``linear`` is the linear :class:`CaseStudy` to show beside it.
    ``callback(time_s, fraction)`` follows the integration.
    """
    from .nlintegrate import simulate_nonlinear  # noqa: PLC0415 - nonlinear runs only
    from .nlstability import deployment_limits  # noqa: PLC0415
    from .nonlinear import NonlinearTether  # noqa: PLC0415

    src = linear if linear is not None else which
    if isinstance(src, CaseStudy):
        sc, name = src.forced.scenario, src.name
    else:
        sc, name = _load_case(src)
    if mesh is not None:
        sc = sc.updated({"mesh": {"elements": int(mesh)}})
    if sc["model"]["kind"] == "nonlinear":
        model = sc.build_nonlinear()
        p = model.problem
        desc = (f"the scenario's physics: {p.atmosphere.describe()}, "
                f"{p.aerostat.lift.describe()}")
    else:
        sc2, tether_lin, wind, aero = _prepare(sc, None)
        system, dep = tether_lin.system, tether_lin.deployment
        hw = _steady_wind(wind, 270.0)
        p, desc = case_study_problem(system, hw, aero, atmosphere=atmosphere, tether=tether,
                                     gas_fill_altitude_m=gas_fill_altitude_m)
        model = NonlinearTether(p, dep, sc2.build_discretization(),
                                lumped_mass=sc2.lumped_mass)
    m = sc["model"]
    own = m["kind"] == "nonlinear"
    if own:     # the scenario's own nonlinear settings: span, outputs, steps, tolerances
        opts = sc.nonlinear_integrator_options(model)
    else:       # a linear scenario: its span and outputs, the nonlinear defaults
        lin = sc.integrator_options(model.deployment)
        opts = {"t_span_s": lin["t_span_s"], "t_eval_s": lin["t_eval_s"], "rtol": 1e-4,
                "atol": 1e-4, "rho_infinity": m["rho_infinity"]}
    opts["rtol"] = opts["rtol"] if rtol is None else rtol
    opts["atol"] = opts["atol"] if atol_m is None else atol_m
    rtol, atol_m = opts["rtol"], opts["atol"]
    sol = simulate_nonlinear(model, **opts, events=NONLINEAR_EVENTS, callback=callback)
    vd = deployment_limits(model, k=k, samples=samples, working_load_n=math.inf)
    text = sc.text
    return NonlinearCaseStudy(name, sol, vd, desc, linear,
                              info={"scenario": str(sc.source), "limit_samples": samples,
                                    "tracked_modes": k, "rtol": rtol, "atol_m": atol_m},
                              scenario_text=text)

