"""Operating envelope: the static equilibrium over a grid of wind speeds and tether lengths.

For each wind speed (a uniform wind, or a profile scaled so that its speed at a reference
altitude is that speed) and each tether length, the finite-element equilibrium of
:mod:`tetherdyn.statics` gives the altitude reached, the winch tension and angle, and the
limits met:

* ``touchdown`` - the vertical tension at the winch vanishes (the tether meets the ground);
* ``working_load`` - the largest tension exceeds the tether's working load;
* ``min_elevation`` - the tether's elevation at the winch is below the stated minimum;
* ``lift_exhausted`` - the aerostat's net lift at its altitude is gone (no equilibrium).

Continuation along the grid: lengths are swept upwards at each wind speed starting from
the previous length's solution, and the first length of each wind speed starts from the
previous wind speed's. Beyond a touchdown the grounded state is built directly from the
touchdown state (no new solve).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from . import fem
from .errors import InputError
from .results import atomic_path, cf_attrs, netcdf_attrs, write_netcdf
from .statics import Equilibrium, StaticsProblem, grounded_state, solve_equilibrium
from .tethermodel import HorizontalWind

__all__ = ["LIMITS", "operating_envelope", "write_envelope"]

LIMITS = ("none", "touchdown", "working_load", "min_elevation", "lift_exhausted")
"""Limit codes (index = the integer stored in the dataset)."""


def _wind_at(speed: float, profile: HorizontalWind | None, reference_altitude_m: float,
             direction_deg: float) -> HorizontalWind | None:
    if profile is None:
        return HorizontalWind.uniform(speed, direction_deg) if speed != 0.0 else None
    ref = float(profile.speed(reference_altitude_m))
    if ref <= 0.0:
        raise InputError(f"wind profile has no speed at the reference altitude "
                         f"{reference_altitude_m:g} m")
    return profile.scaled(speed / ref)


def _limit(problem: StaticsProblem, e: Equilibrium, min_elevation_deg: float) -> int:
    if e.touchdown:
        return 1
    wl = problem.tether.working_load_n
    if wl is not None and e.max_tension_n > wl:
        return 2
    if e.winch_elevation_deg < min_elevation_deg:
        return 3
    return 0


def length_sweep(problem: StaticsProblem, lengths_m, *, mesh: fem.Mesh | int,
                 initial: Equilibrium | None = None):
    """Equilibria along increasing ``lengths_m`` [m], one per length (a generator).

    Each solve starts from the last airborne state (``initial`` first); beyond a
    touchdown the grounded state is built from the touchdown state (no new solve).
    A solve's error propagates out of the generator at the failing length.
    """
    prev, td = initial, None
    for L in lengths_m:
        if td is not None:
            yield grounded_state(problem, td, float(L))
            continue
        e = solve_equilibrium(problem, float(L), mesh=mesh, initial=prev)
        if e.touchdown:
            td = e.touchdown_state
        else:
            prev = e
        yield e


def operating_envelope(problem: StaticsProblem, wind_speeds_m_s, lengths_m, *,
                       profile: HorizontalWind | None = None,
                       reference_altitude_m: float = 10.0, direction_deg: float = 270.0,
                       mesh: fem.Mesh | int = 30, min_elevation_deg: float = 0.0,
                       callback=None, scenario_text: str | None = None) -> xr.Dataset:
    """Equilibria over ``wind_speeds_m_s`` x ``lengths_m`` [m/s, m] as an xarray Dataset.

    ``problem``'s own wind is replaced: a uniform wind of each speed from
    ``direction_deg`` (meteorological), or ``profile`` scaled to each speed at
    ``reference_altitude_m``. Variables (dims ``wind_speed``, ``length``): altitude,
    blow-by, winch tension, winch angle and elevation, max tension, ``limit`` (index into
    :data:`LIMITS`); per wind speed: ``max_altitude_m`` (highest altitude with no limit
    met, NaN if none), ``first_limit`` and ``first_limit_length_m``.
    ``callback(wind_speed, fraction)`` is called after each wind speed (progress).
    Global attributes: :func:`tetherdyn.results.cf_attrs` (CF-1.10, history, version,
    and the scenario file's text when ``scenario_text`` is given), then the wind, lift,
    atmosphere and limits used.
    """
    U = np.asarray(wind_speeds_m_s, dtype=float)
    Ls = np.asarray(lengths_m, dtype=float)
    if U.ndim != 1 or Ls.ndim != 1 or U.size == 0 or Ls.size == 0:
        raise InputError("operating envelope: wind speeds and lengths must be 1-D, non-empty")
    if np.any(np.diff(Ls) <= 0) or Ls[0] <= 0:
        raise InputError("operating envelope: lengths must be positive and increasing")
    mesh = mesh if isinstance(mesh, fem.Mesh) else fem.uniform_mesh(mesh)
    shape = (U.size, Ls.size)
    out = {k: np.full(shape, np.nan) for k in ("altitude_m", "blow_by_m", "winch_tension_n",
                                               "winch_angle_deg", "max_tension_n")}
    limit = np.zeros(shape, dtype=np.int8)
    first_prev: Equilibrium | None = None
    for i, u in enumerate(U):
        prob = problem.with_wind(_wind_at(float(u), profile, reference_altitude_m,
                                          direction_deg))
        j = 0
        try:
            for e in length_sweep(prob, Ls, mesh=mesh, initial=first_prev):
                for k in out:
                    out[k][i, j] = getattr(e, k)
                limit[i, j] = _limit(prob, e, min_elevation_deg)
                if j == 0 and not e.touchdown:
                    first_prev = e
                j += 1
        except InputError:
            limit[i, j:] = 4
        if callback is not None:
            callback(float(u), (i + 1) / U.size)
    ok = limit == 0
    max_alt = np.where(ok, out["altitude_m"], -np.inf).max(axis=1)
    max_alt = np.where(np.isfinite(max_alt), max_alt, np.nan)
    hit = ~ok
    first_j = np.where(hit.any(axis=1), hit.argmax(axis=1), -1)
    first_code = np.array([limit[i, j] if j >= 0 else 0 for i, j in enumerate(first_j)],
                          dtype=np.int8)
    first_len = np.array([Ls[j] if j >= 0 else np.nan for j in first_j])

    def var(dims, data, units, long_name):
        return xr.Variable(dims, data, {"units": units, "long_name": long_name})

    g = ("wind_speed", "length")
    ds = xr.Dataset(
        {
            "altitude_m": var(g, out["altitude_m"], "m", "aerostat altitude"),
            "blow_by_m": var(g, out["blow_by_m"], "m", "horizontal distance from the winch"),
            "winch_tension_n": var(g, out["winch_tension_n"], "N", "winch tension"),
            "winch_angle_deg": var(g, out["winch_angle_deg"], "degree",
                                   "tether angle from vertical at the winch"),
            "winch_elevation_deg": var(g, 90.0 - out["winch_angle_deg"], "degree",
                                       "tether elevation at the winch"),
            "max_tension_n": var(g, out["max_tension_n"], "N", "largest tether tension"),
            "limit": var(g, limit, "1", "limit met: " + ", ".join(
                f"{k}={name}" for k, name in enumerate(LIMITS))),
            "max_altitude_m": var(("wind_speed",), max_alt, "m",
                                  "highest altitude with no limit met"),
            "first_limit": var(("wind_speed",), first_code, "1",
                               "first limit met with increasing length (codes as limit)"),
            "first_limit_length_m": var(("wind_speed",), first_len, "m",
                                        "shortest length at which a limit is met"),
        },
        coords={
            "wind_speed": var(("wind_speed",), U, "m s-1",
                              "wind speed" + ("" if profile is None else
                                              f" at {reference_altitude_m:g} m")),
            "length": var(("length",), Ls, "m", "unstretched tether length"),
        },
    )
    ds.attrs.update(cf_attrs("tetherdyn operating envelope",
                             created_by="tetherdyn.operating.operating_envelope",
                             scenario_text=scenario_text))
    ds.attrs.update(netcdf_attrs({
        "wind": "uniform" if profile is None else profile.describe(),
        "direction_deg_meteorological": direction_deg,
        "min_elevation_deg": min_elevation_deg, "n_elements": mesh.n,
        "working_load_n": problem.tether.working_load_n,
        "lift": problem.aerostat.lift.describe(),
        "atmosphere": problem.atmosphere.describe(),
    }))
    return ds


def write_envelope(ds: xr.Dataset, path: str | Path) -> Path:
    """Write the envelope to NetCDF (``.nc``) or CSV (``.csv``), atomically."""
    dest = Path(path)
    if dest.suffix == ".nc":
        return write_netcdf(ds, dest)
    if dest.suffix == ".csv":
        table = ds[[v for v in ds.data_vars if ds[v].dims == ("wind_speed", "length")]]
        with atomic_path(dest) as tmp:
            table.to_dataframe().to_csv(tmp)
        return dest
    raise InputError(f"envelope {dest}: unknown format {dest.suffix!r}; use .nc or .csv")
