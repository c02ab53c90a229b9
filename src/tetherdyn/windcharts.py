"""Deployment charts in wind: the safe ceiling of constant-rate ascents of the deflected tether.

:func:`wind_deployment_chart` runs :func:`tetherdyn.nlstability.deployment_limits` on the
nonlinear model (:class:`~tetherdyn.nonlinear.NonlinearTether`) for every buoyancy,
wind speed and pay-out rate: an ascent at constant rate from ``L0`` to beyond the
touchdown and divergence lengths. The *safe ceiling* is the tether length (and the
aerostat's altitude) at the first limit met; the limit that sets it is recorded
(touchdown, effective winch tension, an eigenvalue crossing (divergence / flutter),
working load, elevation angle, loss of the quasi-static state), together with each
limit's own length.

The wind is uniform (``HorizontalWind.uniform``) or a profile scaled so that its speed at
``reference_altitude_m`` is the chart's wind speed. Zero wind speed means no wind.

Zero wind, the paper's assumptions (:func:`paper_problem`: no aerostat drag, no added
mass, no tether drag, constant density; EA large or inextensible) and the same mesh:
``eigenvalue_length_m`` equals :func:`tetherdyn.charts.deployment_chart`'s
``fe_elevation`` (the FE divergence length) and ``effective_winch_tension_length_m``
its ``continuum_elevation`` ``(F - rhoA v^2) / (rhoA g)``; touchdown lies between them,
at ``F / (rhoA g)``. (With the aerostat's drag on, its climb drag lowers both by some
``1/2 rho C_D pi r^2 v^2 / (rhoA g)``.)
"""

from __future__ import annotations

import csv
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import xarray as xr

from .aerodynamics import ConstantDrag
from .atmosphere import ConstantAtmosphere
from .deployment import constant_rate
from .errors import InputError
from .fem import discretize
from .lift import FixedLift
from .nlstability import LIMITS, deployment_limits
from .nonlinear import NonlinearTether
from .results import atomic_path, cf_attrs, netcdf_attrs
from .statics import StaticsProblem
from .system import System
from .tethermodel import Aerostat, HorizontalWind, TetherLine

__all__ = ["paper_problem", "wind_deployment_chart", "write_wind_chart_csv"]


def paper_problem(system: System, *, axial_stiffness_n: float = math.inf,
                  aerostat_drag: bool = False) -> StaticsProblem:
    """The paper's physics as a :class:`StaticsProblem`: no tether drag, constant air
    density, no added mass, fixed buoyancy; the aerostat's drag off unless
    ``aerostat_drag`` (needed for the wind to act at all)."""
    drag = ConstantDrag() if aerostat_drag else ConstantDrag(0.0)
    return StaticsProblem(TetherLine(system.tether_mass_per_length, axial_stiffness_n),
                          Aerostat.from_system(system, drag=drag, added_mass_coefficient=0.0),
                          None, ConstantAtmosphere(system.air_density), system.gravity)


def _wind(speed: float, profile: HorizontalWind | None, z_ref: float,
          direction_deg: float) -> HorizontalWind | None:
    if speed == 0.0:
        return None
    if profile is None:
        return HorizontalWind.uniform(speed, direction_deg)
    s0 = float(profile.speed(np.asarray(z_ref)))
    if not s0 > 0:
        raise InputError(f"the wind profile has no speed at the reference altitude {z_ref:g} m")
    return profile.scaled(speed / s0)


def wind_deployment_chart(
    system: System,
    rates_m_s,
    wind_speeds_m_s,
    buoyancies_n=None,
    *,
    problem: StaticsProblem | None = None,
    profile: HorizontalWind | None = None,
    reference_altitude_m: float = 10.0,
    direction_deg: float = 270.0,
    elements: int = 20,
    lumped_mass: bool = False,
    initial_length_m: float | None = None,
    final_length_m: float | None = None,
    k: int = 6,
    samples: int = 24,
    family: str = "refined",
    working_load_n: float | None = None,
    min_elevation_deg: float | None = None,
    elevation: str = "aerostat",
    callback=None,
) -> xr.Dataset:
    """Safe ceiling against pay-out rate and wind speed, for several buoyancies.

    Parameters
    ----------
    system:
        Scales and (default) physics; its buoyancy is replaced by each of ``buoyancies_n``.
    rates_m_s, wind_speeds_m_s:
        Pay-out rates (> 0) and wind speeds (>= 0; 0 = no wind) [m/s].
    problem:
        The physics (tether, aerostat drag and added mass, atmosphere); its aerostat's
        lift is replaced by ``FixedLift(F_b)`` and its wind by the chart's. Default
        :func:`paper_problem` with the aerostat's drag on (``ConstantDrag()``).
    profile, reference_altitude_m, direction_deg:
        A wind profile scaled to each speed at ``reference_altitude_m``; without it, a
        uniform wind from ``direction_deg``.
    elements, lumped_mass:
        The uniform mesh and mass lumping of the nonlinear model.
    initial_length_m, final_length_m:
        The ascent (default ``L0`` and ``1.03 F / (rhoA g) / (1 - h / 2)``, beyond the
        touchdown and FE divergence lengths).
    k, samples, family, working_load_n, min_elevation_deg, elevation:
        Passed to :func:`~tetherdyn.nlstability.deployment_limits`.
    callback:
        ``callback(fraction_done)`` after each point.

    Returns
    -------
    Dataset on ``(buoyancy, wind_speed, rate)``: ``ceiling_m`` (tether length at the
    first limit; the final length when none), ``ceiling_altitude_m``,
    ``ceiling_time_s``, ``limit`` (its name, ``"none"`` if none is met) and ``kind``,
    and each limit's own ``<limit>_length_m`` (NaN where not met); ``net_lift`` [N].
    """
    r = np.atleast_1d(np.asarray(rates_m_s, dtype=float))
    if r.ndim != 1 or r.size == 0 or not np.all(np.isfinite(r)) or np.any(r <= 0):
        raise InputError("rates must be a non-empty list of positive numbers [m/s]")
    u = np.atleast_1d(np.asarray(wind_speeds_m_s, dtype=float))
    if u.ndim != 1 or u.size == 0 or not np.all(np.isfinite(u)) or np.any(u < 0):
        raise InputError("wind speeds must be a non-empty list of numbers >= 0 [m/s]")
    b = np.atleast_1d(np.asarray(system.buoyancy if buoyancies_n is None else buoyancies_n,
                                 dtype=float))
    if b.ndim != 1 or b.size == 0 or not np.all(np.isfinite(b)):
        raise InputError("buoyancies must be a non-empty list of finite numbers [N]")
    base = paper_problem(system, aerostat_drag=True) if problem is None else problem
    if not isinstance(base, StaticsProblem):
        raise InputError("problem must be a StaticsProblem")
    L0 = system.reference_length if initial_length_m is None else float(initial_length_m)
    h0 = float(discretize(elements).mesh.h[0])
    shape = (b.size, u.size, r.size)
    ceiling, alt, tc = np.full(shape, np.nan), np.full(shape, np.nan), np.full(shape, np.nan)
    limit = np.full(shape, "none", dtype=object)
    kind = np.full(shape, "none", dtype=object)
    each = {name: np.full(shape, np.nan) for name in LIMITS}
    lift = np.empty(b.size)
    final = np.empty(b.size)
    done, total = 0, b.size * u.size * r.size
    for i, fb in enumerate(b):
        s = system.with_buoyancy(float(fb))
        lift[i] = s.net_lift
        ae = replace(base.aerostat, lift=FixedLift(float(fb)))
        w = base.weight_per_length_n_m
        L1 = (1.03 * s.net_lift / w / (1.0 - 0.5 * h0) if final_length_m is None
              else float(final_length_m))
        final[i] = L1
        if not L1 > L0:
            raise InputError(f"final length {L1:g} m is not beyond the initial {L0:g} m")
        for j, speed in enumerate(u):
            p = replace(base, aerostat=ae,
                        wind=_wind(float(speed), profile, reference_altitude_m, direction_deg))
            for m, v in enumerate(r):
                dep = constant_rate(s, float(v), (L1 - L0) / float(v), L0)
                model = NonlinearTether(p, dep, mesh=elements, lumped_mass=lumped_mass)
                vd = deployment_limits(model, k=k, samples=samples, family=family,
                                       working_load_n=working_load_n,
                                       min_elevation_deg=min_elevation_deg,
                                       elevation=elevation)
                for name, hit in vd.limits.items():
                    each[name][i, j, m] = hit.length_m
                if vd.found:
                    ceiling[i, j, m], tc[i, j, m] = vd.length_m, vd.time_s
                    alt[i, j, m] = vd.altitude_m
                else:
                    ceiling[i, j, m], tc[i, j, m] = L1, (L1 - L0) / float(v)
                limit[i, j, m], kind[i, j, m] = vd.limit, vd.kind
                done += 1
                if callback is not None:
                    callback(done / total)
    dims = ("buoyancy", "wind_speed", "rate")

    def var(data, units, name):
        return (dims, data, {"units": units, "long_name": name})

    data = {
        "ceiling_m": var(ceiling, "m", "safe ceiling: tether length at the first limit"),
        "ceiling_altitude_m": var(alt, "m", "aerostat altitude at the first limit"),
        "ceiling_time_s": var(tc, "s", "time of the first limit from the start"),
        "limit": (dims, limit.astype(str), {"units": "1",
                                            "long_name": "the limit that sets the ceiling"}),
        "kind": (dims, kind.astype(str), {"units": "1", "long_name": "kind of the first "
                                          "limit (divergence or flutter for eigenvalue)"}),
        "net_lift": (("buoyancy",), lift, {"units": "N", "long_name": "net lift F_b - m g"}),
        "final_length_m": (("buoyancy",), final, {"units": "m",
                                                  "long_name": "end of the ascent"}),
    }
    for name in LIMITS:
        data[f"{name}_length_m"] = var(each[name], "m", f"tether length where the {name} "
                                       "limit is first met (NaN: not met)")
    ds = xr.Dataset(
        data,
        coords={"buoyancy": ("buoyancy", b, {"units": "N", "long_name": "buoyancy F_b"}),
                "wind_speed": ("wind_speed", u, {"units": "m/s", "long_name": (
                    "uniform wind speed" if profile is None else
                    f"wind speed at {reference_altitude_m:g} m (scaled profile)")}),
                "rate": ("rate", r, {"units": "m/s", "long_name": "pay-out rate"})})
    ds.attrs = {**cf_attrs("tetherdyn deployment chart in wind",
                           created_by="tetherdyn.windcharts.wind_deployment_chart"),
                **netcdf_attrs({
                    "n_elements": int(discretize(elements).n), "lumped_mass": int(lumped_mass),
                    "initial_length_m": L0, "family": family, "k": k, "samples": samples,
                    "wind": "uniform" if profile is None else profile.describe(),
                    "direction_deg": direction_deg,
                    "tether_axial_stiffness_n": base.tether.axial_stiffness_n,
                    "tether_diameter_m": base.tether.diameter_m,
                    "aerostat_drag": base.aerostat.drag.describe(),
                    "added_mass_coefficient": base.aerostat.added_mass_coefficient,
                    "atmosphere": base.atmosphere.describe(),
                    "working_load_n": "none" if working_load_n is None else working_load_n,
                    "min_elevation_deg": ("none" if min_elevation_deg is None
                                          else min_elevation_deg),
                    "note": "zero wind with the paper's assumptions: eigenvalue_length_m = "
                            "charts.deployment_chart fe_elevation, "
                            "effective_winch_tension_length_m = its continuum_elevation"})}
    return ds


def write_wind_chart_csv(ds: xr.Dataset, path: str | Path) -> Path:
    """Write a chart in wind (:func:`wind_deployment_chart`) as a tidy CSV: one row per
    buoyancy, wind speed and rate, with the ceiling, the limit that sets it and each
    limit's own length; the attributes as ``#`` lines first."""
    names = LIMITS
    dest = Path(path)
    with atomic_path(dest) as tmp, tmp.open("w", newline="") as fh:
        for key, value in ds.attrs.items():
            if key in ("history", "scenario_text"):
                value = str(value).splitlines()[0] if value else ""
            fh.write(f"# {key} = {value}\n")
        w = csv.writer(fh)
        w.writerow(["buoyancy_n", "wind_speed_m_s", "rate_m_s", "ceiling_m",
                    "ceiling_altitude_m", "ceiling_time_s", "limit", "kind"]
                   + [f"{n}_length_m" for n in names])
        for i, fb in enumerate(ds["buoyancy"].values):
            for j, u in enumerate(ds["wind_speed"].values):
                for m, v in enumerate(ds["rate"].values):
                    w.writerow([repr(float(fb)), repr(float(u)), repr(float(v))]
                               + [repr(float(ds[n].values[i, j, m])) for n in
                                  ("ceiling_m", "ceiling_altitude_m", "ceiling_time_s")]
                               + [str(ds["limit"].values[i, j, m]),
                                  str(ds["kind"].values[i, j, m])]
                               + [repr(float(ds[f"{n}_length_m"].values[i, j, m]))
                                  for n in names])
    return dest
