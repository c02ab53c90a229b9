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

import contextlib
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from . import fem
from .errors import InputError, require_finite
from .lift import net_lift
from .limits import check_statics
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


def _array(values, what: str) -> np.ndarray:
    """``values`` as a finite, non-empty 1-D float array (one line otherwise)."""
    try:
        x = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"operating envelope: {what} must be numbers, got "
                         f"{str(values)[:40]!r}") from None
    if x.ndim != 1 or x.size == 0 or not np.all(np.isfinite(x)):
        raise InputError(f"operating envelope: {what} must be a non-empty 1-D list of "
                         "finite numbers")
    return x


def _lengths(lengths_m, what: str) -> np.ndarray:
    """Positive, strictly increasing lengths [m] as an array."""
    L = _array(lengths_m, "lengths")
    if L[0] <= 0 or np.any(np.diff(L) <= 0):
        raise InputError(f"{what}: lengths must be positive and strictly increasing [m]")
    return L


def length_sweep(problem: StaticsProblem, lengths_m, *, mesh: fem.Mesh | int,
                 initial: Equilibrium | None = None):
    """Equilibria along increasing ``lengths_m`` [m], one per length (a generator).

    Each solve starts from the last airborne state (``initial`` first); beyond a
    touchdown the grounded state is built from the touchdown state (no new solve).
    A solve's error propagates out of the generator at the failing length.
    """
    Ls = _lengths(lengths_m, "length sweep")
    mesh = mesh if isinstance(mesh, fem.Mesh) else fem.uniform_mesh(mesh)
    check_statics("length sweep", n=mesh.n, solves=Ls.size,
                  detail=f"{Ls.size} lengths x {mesh.n} elements",
                  option="the lengths or elements")
    prev, td = initial, None
    for L in Ls:
        if td is not None:
            yield grounded_state(problem, td, float(L))
            continue
        e = solve_equilibrium(problem, float(L), mesh=mesh, initial=prev)
        if e.touchdown:
            td = e.touchdown_state
        else:
            prev = e
        yield e


def sweep_limits(prob: StaticsProblem, lengths_m, *, mesh: fem.Mesh, min_elevation_deg,
                 fields: Sequence[str], initial: Equilibrium | None = None):
    """Equilibria along increasing ``lengths_m`` [m] (:func:`length_sweep`) and the limit
    each meets (:func:`_limit`, codes into :data:`LIMITS`).

    Returns ``(values, codes, first, failure)``: ``values`` the equilibria's ``fields``
    ((n,) each, NaN where not solved), ``codes`` (n,) int8, ``first`` the equilibrium at
    the first length when airborne (a start for a neighbouring sweep; else None) and
    ``failure`` None, or ``(j, err, net_lift_n)`` when the solve at length ``j`` raised
    ``err``: for an :class:`InputError` the net lift [N] at that altitude (NaN if the
    lift model itself fails there); ``codes[j:]`` are then ``lift_exhausted`` when it is
    gone, and what else the failure means is the caller's to decide."""
    Ls = np.asarray(lengths_m, dtype=float)
    values = {k: np.full(Ls.size, np.nan) for k in fields}
    codes = np.zeros(Ls.size, dtype=np.int8)
    first, j = None, 0
    try:
        for e in length_sweep(prob, Ls, mesh=mesh, initial=initial):
            for k in values:
                values[k][j] = getattr(e, k)
            codes[j] = _limit(prob, e, min_elevation_deg)
            if j == 0 and not e.touchdown:
                first = e
            j += 1
    except Exception as err:
        net = math.nan
        if isinstance(err, InputError):
            # lift exhausted only when the net lift at an altitude of the failing length
            # is gone; any other failure of the solve is the caller's error
            with contextlib.suppress(Exception):
                net = float(net_lift(prob.aerostat.lift, prob.aerostat.mass_kg,
                                     np.array(Ls[j]), prob.atmosphere, prob.gravity_m_s2))
            if net <= 0.0:
                codes[j:] = LIMITS.index("lift_exhausted")
        return values, codes, first, (j, err, net)
    return values, codes, first, None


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
    if not isinstance(problem, StaticsProblem):
        raise InputError(f"operating envelope: problem must be a StaticsProblem, got "
                         f"{type(problem).__name__}")
    U = _array(wind_speeds_m_s, "wind speeds")
    Ls = _lengths(lengths_m, "operating envelope")
    if np.any(U < 0):
        raise InputError("operating envelope: wind speeds must be non-negative [m/s]")
    require_finite("reference_altitude_m", reference_altitude_m)
    require_finite("direction_deg", direction_deg)
    require_finite("min_elevation_deg", min_elevation_deg)
    mesh = mesh if isinstance(mesh, fem.Mesh) else fem.uniform_mesh(mesh)
    check_statics("operating envelope", n=mesh.n, solves=U.size * Ls.size,
                  detail=f"{U.size} wind speeds x {Ls.size} lengths x {mesh.n} elements",
                  option="the wind speeds, lengths or elements")
    shape = (U.size, Ls.size)
    fields = ("altitude_m", "blow_by_m", "winch_tension_n", "winch_angle_deg",
              "max_tension_n")
    out = {k: np.full(shape, np.nan) for k in fields}
    limit = np.zeros(shape, dtype=np.int8)
    first_prev: Equilibrium | None = None
    for i, u in enumerate(U):
        prob = problem.with_wind(_wind_at(float(u), profile, reference_altitude_m,
                                          direction_deg))
        values, limit[i], first, failure = sweep_limits(
            prob, Ls, mesh=mesh, min_elevation_deg=min_elevation_deg, fields=fields,
            initial=first_prev)
        for k in out:
            out[k][i] = values[k]
        first_prev = first if first is not None else first_prev
        if failure is not None:
            j, err, net = failure
            if not isinstance(err, InputError):
                raise err
            if not net <= 0.0:
                raise InputError(f"operating envelope: wind speed {float(u):g} m/s, "
                                 f"L = {Ls[j]:g} m: the equilibrium failed: {err}") from err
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
