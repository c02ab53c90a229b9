"""Ensembles over a wind climatology: profile x lift x pay-out rate, on Dask.

:func:`run_ensemble` evaluates every *case* - a profile of a
:class:`~tetherdyn.profiles.WindProfileSet`, a lift (:mod:`tetherdyn.lift` model) and a
pay-out rate [m/s] - along an ascent over the tether lengths ``lengths_m``:

* ``analysis="equilibrium"``: the finite-element equilibrium at every length (lengths
  swept upwards from the previous length's solution, grounded states built from the
  touchdown state: :func:`tetherdyn.operating.length_sweep`) and the static limits of
  :data:`tetherdyn.operating.LIMITS`. The case's first limit is the first length at which
  one is met; the altitude reached is the equilibrium altitude at the length before it
  (the grid's resolution). The static equilibrium does not depend on the rate: the
  same values stand on every rate.
* ``analysis="stability"``: in addition, the pay-out at each rate from the first to the
  last length is checked by :func:`tetherdyn.nlstability.deployment_limits` (the
  linearisation about the quasi-static pay-out state: touchdown, effective winch
  tension, divergence or flutter, working load, elevation at the winch, loss of the
  state); the case's first limit, altitude reached and winch tension are those of the
  quasi-static state where the first limit is met (at the end when none is).
* ``dynamic=True``: also a time integration of each pay-out
  (:func:`tetherdyn.nlintegrate.simulate_nonlinear`): its largest winch tension, final
  altitude and how it ended.

A profile failing validation (:meth:`~tetherdyn.profiles.WindProfile.validate`), or a
solve raising, is recorded with its reason and the other cases go on. A solver failure
before any limit (``error``) leaves the case without a verdict: it is left out of
``p_reach`` (``p_reach_cases`` counts the cases used, the ``n_failed_cases`` attribute
those left out). An :class:`~tetherdyn.errors.InputError` of the equilibrium solve is
labelled ``lift_exhausted`` only when the aerostat's net lift at an altitude equal to
the failing length is gone; any other failure is ``error``.

Above a profile's highest altitude its wind (and air) is held at the top value. The
profiles must reach the highest target altitude; a case whose aerostat rose above its
profile's top - among the states that decided the verdict (the equilibria up to the
first limit, the state at a pay-out limit, the whole time integration) - is flagged in
``held_wind``.

Summary, per lift and rate over the valid profiles: ``p_reach``, the probability of
reaching each altitude of ``target_altitudes_m`` within the limits, and the
distribution of first limiting causes (:data:`CAUSES`); per calendar month as well when
every profile is dated.

Execution: the profiles are batched into tasks of ``profiles_per_task`` profiles (all
lifts, rates and lengths of a profile stay in one task: the continuation needs the
lengths in order); one task's results are one *chunk*. Tasks run serially in this
process, or on Dask (``dask.distributed``) with ``client`` or ``scheduler`` (an address;
:func:`dask_client` starts a local cluster). BLAS runs one thread in every task
(:func:`tetherdyn.threads.single_blas`). With ``chunk_dir`` every chunk is written as
it completes, atomically, to ``chunk_dir/<key>/chunk_NNNNN.nc``, ``key`` a hash of
every input (:func:`ensemble_key`): a run started again with the same inputs reads the
finished chunks instead of computing them, and changed inputs never reuse stale ones.
A worker lost mid-run is replaced and its tasks are run again by the Dask scheduler
(``distributed.scheduler.allowed-failures`` times).
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import math
import re
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from . import fem
from . import limits as _limits
from ._version import __version__
from .deployment import constant_rate
from .errors import InputError
from .lift import LiftModel
from .operating import LIMITS, sweep_limits
from .profiles import WindProfile, WindProfileSet
from .results import cf_attrs, netcdf_attrs, read_netcdf, write_netcdf
from .statics import StaticsProblem
from .system import System
from .threads import single_blas
from .wind import MAX_TABLE_SPACING_M

__all__ = ["ANALYSES", "CAUSES", "dask_client", "ensemble_key", "run_ensemble"]

ANALYSES = ("equilibrium", "stability")
"""What each case computes (see the module docstring)."""

CAUSES = (*LIMITS, "effective_winch_tension", "divergence", "flutter", "no_state",
          "invalid_profile", "error")
"""First-limit / failure codes (index = the integer stored): the static limits
:data:`tetherdyn.operating.LIMITS` (``none`` first), the limits of the pay-out state of
:func:`tetherdyn.nlstability.deployment_limits` not among them (effective winch tension,
divergence, flutter, loss of the quasi-static state), then ``invalid_profile``
(validation failed) and ``error`` (a solve raised)."""
_INVALID, _ERROR = CAUSES.index("invalid_profile"), CAUSES.index("error")
_FROM_STABILITY = {"touchdown": "touchdown", "working_load": "working_load",
                   "elevation_angle": "min_elevation",
                   "effective_winch_tension": "effective_winch_tension",
                   "no_state": "no_state", "divergence": "divergence", "flutter": "flutter"}

_SCALE_AIR_DENSITY_KG_M3 = 1.2
"""Air density of the :class:`System` that only carries the pay-out model's scales
(time and length units of the deployment); the physics takes the air from the
problem's atmosphere and the profile, never from it."""
_CHUNK_FORMAT = 2
"""Version of the chunk layout, part of the key (chunks of another layout are not read)."""

_LENGTH_FIELDS = ("altitude_m", "blow_by_m", "winch_tension_n", "winch_elevation_deg",
                  "max_tension_n")
_CASE_FIELDS = ("reached_altitude_m", "reached_winch_tension_n", "first_limit_length_m",
                "highest_altitude_m")
_DYN_FIELDS = ("dynamic_max_winch_tension_n", "dynamic_final_altitude_m")


@dataclass(frozen=True, eq=False)
class _Spec:
    """What every case computes (the part of a task shared by all tasks)."""

    problem: StaticsProblem
    lifts: tuple[LiftModel, ...]
    rates_m_s: np.ndarray
    lengths_m: np.ndarray
    mesh: fem.Mesh
    analysis: str
    dynamic: bool
    min_elevation_deg: float
    modes: int
    limit_samples: int
    dynamic_rtol: float
    dynamic_atol_m: float


@dataclass(frozen=True, eq=False)
class _Task:
    spec: _Spec
    index: int
    profiles: tuple[WindProfile, ...]
    invalid: tuple[str | None, ...]        # None: valid, else the reason


# ------------------------------------------------------------------------ one case
def _scales(problem: StaticsProblem, L0: float) -> System:
    """A :class:`System` carrying the problem's scales (the deployment needs one)."""
    buoy, gas = problem.aerostat_state(0.0)
    mass = problem.aerostat.mass_kg + float(gas)
    b = max(float(buoy), 1.001 * mass * problem.gravity_m_s2)
    return System(problem.tether.mass_per_length_kg_m, mass, b, problem.aerostat.radius_m,
                  problem.gravity_m_s2, _SCALE_AIR_DENSITY_KG_M3, L0)


def _lift_problem(spec: _Spec, prof: WindProfile, lift: LiftModel) -> StaticsProblem:
    p = spec.problem
    aerostat = dataclasses.replace(p.aerostat, lift=lift)
    return StaticsProblem(p.tether, aerostat, prof.wind(), prof.atmosphere(p.atmosphere),
                          p.gravity_m_s2)


def _sweep(spec: _Spec, prob: StaticsProblem, name: str):
    """Equilibria along the lengths: fields, limit codes, the index of the length whose
    solve failed (-1: none) and the reason of that failure."""
    Ls = spec.lengths_m
    out, code, _, failure = sweep_limits(prob, Ls, mesh=spec.mesh,
                                         min_elevation_deg=spec.min_elevation_deg,
                                         fields=_LENGTH_FIELDS)
    if failure is None:
        return out, code, -1, ""
    j, err, net = failure
    if not isinstance(err, InputError):
        code[j:] = _ERROR
        why = f"profile {name!r}, L = {Ls[j]:g} m: {type(err).__name__}: {err}"
    elif net <= 0.0:               # sweep_limits has set lift_exhausted from j on
        why = (f"profile {name!r}: lift exhausted at L = {Ls[j]:g} m (net lift "
               f"{net:.6g} N at {Ls[j]:g} m altitude): {err}")
    else:
        code[j:] = _ERROR
        why = f"profile {name!r}, L = {Ls[j]:g} m: solve failed: {err}"
    return out, code, j, why


def _equilibrium_case(spec: _Spec, out, code, failed: int, why: str):
    """First limit along the lengths; altitude and winch tension at the length before.
    ``failed``/``why``: the length whose solve failed and its reason, the verdict only
    when that length is the first limit (an earlier static limit decides otherwise)."""
    Ls = spec.lengths_m
    hit = np.flatnonzero(code != 0)
    j = int(hit[0]) if hit.size else Ls.size
    c = int(code[j]) if hit.size else 0
    alt = out["altitude_m"][j - 1] if j > 0 else math.nan
    ten = out["winch_tension_n"][j - 1] if j > 0 else math.nan
    Llim = float(Ls[j]) if hit.size else math.nan
    if c == 0:
        text = f"no limit met up to L = {Ls[-1]:g} m (altitude {alt:.6g} m)"
    elif j == failed:
        text = why
    else:
        text = (f"{CAUSES[c].replace('_', ' ')} at L = {Llim:g} m"
                + (f"; highest altitude within the limits {alt:.6g} m" if j > 0
                   else " (the first length)"))
    return c, float(alt), float(ten), Llim, text, _highest(out["altitude_m"][:j + 1])


def _highest(altitudes_m) -> float:
    """The largest finite value of ``altitudes_m`` (NaN when none)."""
    a = np.asarray(altitudes_m, dtype=float)
    a = a[np.isfinite(a)]
    return float(a.max()) if a.size else math.nan


def _pay_out_model(spec: _Spec, prob: StaticsProblem, rate: float):
    from .nonlinear import NonlinearTether  # noqa: PLC0415 - only the pay-out analyses
    Ls = spec.lengths_m
    dep = constant_rate(_scales(prob, float(Ls[0])), rate, float(Ls[-1] - Ls[0]) / rate,
                        initial_length_m=float(Ls[0]))
    return NonlinearTether(prob, dep, spec.mesh)


def _stability_case(spec: _Spec, model, name: str, rate: float):
    """First limit of the pay-out at ``rate`` and the quasi-static state there."""
    from .nlstability import base_state, deployment_limits  # noqa: PLC0415
    m = spec.min_elevation_deg
    v = deployment_limits(model, k=spec.modes, samples=spec.limit_samples,
                          min_elevation_deg=m if m > 0 else None, elevation="winch")
    t1 = model.horizon_s[1]
    if not v.found:
        s = base_state(model, t1)
        return 0, s.altitude_m, s.winch_tension_n, math.nan, (
            f"no limit met up to L = {s.length_m:g} m at {rate:g} m/s (altitude "
            f"{s.altitude_m:.6g} m)")
    c = CAUSES.index(_FROM_STABILITY[v.kind if v.limit == "eigenvalue" else v.limit])
    hit = v.limits[v.limit]
    if hit.at_start:
        alt, ten = math.nan, math.nan
    else:
        alt = v.altitude_m
        try:
            ten = base_state(model, v.time_s).winch_tension_n
        except (InputError, np.linalg.LinAlgError, ValueError):
            ten = math.nan
    return c, float(alt), float(ten), float(v.length_m), (
        f"profile {name!r} at {rate:g} m/s: {v.message}")


def _dynamic_case(spec: _Spec, model):
    from .nlintegrate import simulate_nonlinear  # noqa: PLC0415
    sol = simulate_nonlinear(model, rtol=spec.dynamic_rtol, atol=spec.dynamic_atol_m)
    how = ("end of the pay-out" if sol.status == 0 else
           f"event {sol.event} at t = {sol.event_time_s:.6g} s" if sol.status == 1
           else f"failed: {sol.message}")
    return (float(np.max(sol.winch_tension_n)), float(sol.aerostat_position_m[-1, 2]), how,
            _highest(sol.aerostat_position_m[:, 2]))


def _profile_cases(spec: _Spec, prof: WindProfile, invalid: str | None) -> dict:
    """Every lift x rate (and length) of one profile, as arrays."""
    nl, nr, n = len(spec.lifts), spec.rates_m_s.size, spec.lengths_m.size
    r = {k: np.full((nl, n), np.nan) for k in _LENGTH_FIELDS}
    r["limit"] = np.zeros((nl, n), dtype=np.int8)
    r.update({k: np.full((nl, nr), np.nan) for k in _CASE_FIELDS + _DYN_FIELDS})
    r["first_limit"] = np.zeros((nl, nr), dtype=np.int8)
    r["held_wind"] = np.zeros((nl, nr), dtype=np.int8)
    r["reason"] = np.full((nl, nr), "", dtype=object)
    r["dynamic_end"] = np.full((nl, nr), "", dtype=object)
    if invalid is not None:
        r["limit"][:] = _INVALID
        r["first_limit"][:] = _INVALID
        r["reason"][:] = invalid
        return r
    for i, lift in enumerate(spec.lifts):
        try:
            prob = _lift_problem(spec, prof, lift)
        except Exception as err:
            r["limit"][i] = r["first_limit"][i] = _ERROR
            r["reason"][i] = f"profile {prof.name!r}: {err}"
            continue
        out, code, failed, why = _sweep(spec, prob, prof.name)
        for k in _LENGTH_FIELDS:
            r[k][i] = out[k]
        r["limit"][i] = code
        eq = _equilibrium_case(spec, out, code, failed, why)
        for j, rate in enumerate(spec.rates_m_s):
            res = eq
            if spec.analysis == "stability" or spec.dynamic:
                try:
                    model = _pay_out_model(spec, prob, float(rate))
                    if spec.analysis == "stability":
                        res = _stability_case(spec, model, prof.name, float(rate))
                        Llim = res[3] if math.isfinite(res[3]) else math.inf
                        res = (*res, _highest([*out["altitude_m"][spec.lengths_m <= Llim],
                                               res[1]]))
                    if spec.dynamic:
                        (r["dynamic_max_winch_tension_n"][i, j],
                         r["dynamic_final_altitude_m"][i, j],
                         r["dynamic_end"][i, j], top) = _dynamic_case(spec, model)
                        res = (*res[:5], _highest([res[5], top]))
                except Exception as err:
                    res = (_ERROR, math.nan, math.nan, math.nan,
                           f"profile {prof.name!r} at {rate:g} m/s: "
                           f"{type(err).__name__}: {err}", math.nan)
            (r["first_limit"][i, j], r["reached_altitude_m"][i, j],
             r["reached_winch_tension_n"][i, j], r["first_limit_length_m"][i, j],
             r["reason"][i, j], r["highest_altitude_m"][i, j]) = res
            r["held_wind"][i, j] = int(res[5] > prof.altitude_m[-1])
    return r


def _run_task(task: _Task) -> dict:
    """One task (module level: picklable): its profiles' cases stacked on ``profile``."""
    with single_blas():
        cases = [_profile_cases(task.spec, p, v)
                 for p, v in zip(task.profiles, task.invalid, strict=True)]
    return {k: np.stack([c[k] for c in cases]) for k in cases[0]}


# ------------------------------------------------------------------------ chunks
def _canon(x) -> str:
    """A text determined by the value of ``x`` (arrays by their bytes)."""
    if isinstance(x, np.ndarray):
        a = np.ascontiguousarray(x)
        return f"array{a.dtype.str}{a.shape}:" + hashlib.sha256(a.tobytes()).hexdigest()
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        inner = ",".join(f"{f.name}={_canon(getattr(x, f.name))}"
                         for f in dataclasses.fields(x) if f.repr)
        return f"{type(x).__qualname__}({inner})"
    if isinstance(x, list | tuple):
        return "[" + ",".join(_canon(v) for v in x) + "]"
    if isinstance(x, dict):
        return "{" + ",".join(f"{k!r}:{_canon(v)}" for k, v in sorted(x.items())) + "}"
    return re.sub(r" at 0x[0-9a-f]+", "", repr(x))


def ensemble_key(spec_parts: Sequence, profiles: WindProfileSet) -> str:
    """16 hex digits of a SHA-256 over the inputs of an ensemble and the version."""
    h = hashlib.sha256(f"tetherdyn {__version__}\n".encode())
    for part in spec_parts:
        h.update(_canon(part).encode())
        h.update(b"\n")
    for p in profiles:
        h.update(_canon(p).encode())
        h.update(b"\n")
    return h.hexdigest()[:16]


def _chunk_path(folder: Path, k: int) -> Path:
    return folder / f"chunk_{k:05d}.nc"


def _write_chunk(path: Path, result: dict) -> None:
    def dims(v):
        return ("profile", "lift", "length" if k in _LENGTH_FIELDS + ("limit",)
                else "rate")[:v.ndim]
    data = {}
    for k, v in result.items():
        data[k] = xr.Variable(dims(v), v.astype(str) if v.dtype == object else v)
    write_netcdf(xr.Dataset(data, attrs={"title": "tetherdyn ensemble chunk",
                                         "Conventions": "CF-1.10"}), path)


def _read_chunk(path: Path) -> dict | None:
    try:
        ds = read_netcdf(path)
    except Exception:   # unreadable: computed again
        return None
    out = {}
    for k in ds.data_vars:
        v = ds[k].values
        out[k] = v.astype(object) if v.dtype.kind in "US" else v
    if "reason" in out:
        out["reason"] = np.where(out["reason"] == "nan", "", out["reason"]).astype(object)
    return out


# ------------------------------------------------------------------------ execution
@contextlib.contextmanager
def dask_client(scheduler: str | None = None, *, workers: int | None = None,
                dashboard: bool = True) -> Iterator:
    """A ``dask.distributed.Client``: of the cluster at ``scheduler`` (an address), or
    of a local cluster of ``workers`` processes (default: the cores this process may
    run on, ``os.sched_getaffinity`` where the system has it) with one thread each
    (its dashboard, which needs bokeh, on a free port when ``dashboard``). The client,
    and a cluster started here, are closed on the way out."""
    import os  # noqa: PLC0415

    from dask.distributed import Client, LocalCluster  # noqa: PLC0415 - heavy

    if scheduler:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as err:
            raise InputError(f"cannot connect to the Dask scheduler {scheduler!r}: "
                             f"{err}") from None
        with client:
            yield client
        return
    if workers is not None:
        n = int(workers)
    elif hasattr(os, "sched_getaffinity"):
        n = len(os.sched_getaffinity(0)) or 1
    else:
        n = os.cpu_count() or 1
    if n < 1:
        raise InputError(f"workers must be at least 1, got {n}")
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                      dashboard_address=":0" if dashboard else None,
                      worker_dashboard_address=None, silence_logs=50) as cluster, \
            Client(cluster) as client:
        yield client


def _execute(tasks: list[_Task], client, scheduler: str | None, on_result,
             worker_timeout_s: float) -> None:
    if not tasks:
        return
    if client is None and scheduler is None:
        for t in tasks:
            on_result(t, _run_task(t))
        return
    with contextlib.ExitStack() as stack:
        if client is None:
            client = stack.enter_context(dask_client(scheduler))
        try:
            client.wait_for_workers(1, timeout=worker_timeout_s)
        except TimeoutError:
            where = getattr(client.scheduler, "address", None) or scheduler or "?"
            raise InputError(f"the Dask scheduler at {where} has no worker after "
                             f"{worker_timeout_s:g} s; start workers (dask worker "
                             f"{where}) or run on a local cluster") from None
        from dask.distributed import as_completed  # noqa: PLC0415 - heavy
        futures = client.map(_run_task, tasks, pure=False)
        by_key = {f.key: t for f, t in zip(futures, tasks, strict=True)}
        try:
            for fut in as_completed(futures):
                on_result(by_key[fut.key], fut.result())
        finally:
            client.cancel(futures)


def run_ensemble(problem: StaticsProblem, profiles: WindProfileSet, lengths_m, *,
                 lifts: Sequence[LiftModel] | None = None, rates_m_s=(1.0,),
                 analysis: str = "equilibrium", dynamic: bool = False,
                 mesh: fem.Mesh | int = 30, min_elevation_deg: float = 0.0,
                 target_altitudes_m=None, max_gap_m: float = MAX_TABLE_SPACING_M,
                 max_start_m: float = 0.0, modes: int = 3, limit_samples: int = 12,
                 dynamic_rtol: float = 1e-4, dynamic_atol_m: float = 1e-4,
                 profiles_per_task: int = 4, client=None, scheduler: str | None = None,
                 worker_timeout_s: float = 120.0, chunk_dir: str | Path | None = None,
                 callback: Callable[[float, float], None] | None = None) -> xr.Dataset:
    """The ensemble ``profiles`` x ``lifts`` x ``rates_m_s`` [m/s] over ``lengths_m``
    [m] as one labelled Dataset (module docstring).

    ``problem``'s wind (and atmosphere, where a profile carries air density or
    temperature) is replaced by each profile's and its aerostat's lift by each of
    ``lifts`` (default: its own). Profiles are validated first (coverage up to the
    highest of ``target_altitudes_m``, ``max_gap_m``, ``max_start_m``). ``mesh``:
    elements (or a Mesh) of every equilibrium and pay-out model; ``modes`` and
    ``limit_samples``: eigenvalues tracked and instants bracketing each limit of the
    stability analysis; ``dynamic_rtol`` / ``dynamic_atol_m``: tolerances of the time
    integration.

    Variables: on (``profile``, ``lift``, ``length``) the equilibrium ``altitude_m``,
    ``blow_by_m``, ``winch_tension_n``, ``winch_elevation_deg``, ``max_tension_n``,
    ``limit`` (code into :data:`CAUSES`); per case (``profile``, ``lift``, ``rate``)
    ``first_limit`` (code), ``first_limit_length_m``, ``reached_altitude_m`` (highest
    altitude within the limits), ``reached_winch_tension_n`` (winch tension there),
    ``reason`` (the verdict in words), ``reaches`` (on ``altitude`` too: the target
    reached within the limits), with ``dynamic`` also ``dynamic_max_winch_tension_n``,
    ``dynamic_final_altitude_m``, ``dynamic_end``; per profile ``valid``, ``status``;
    summary ``p_reach`` (``lift``, ``rate``, ``altitude``), ``cause_count`` /
    ``cause_fraction`` (``lift``, ``rate``, ``cause``), and with dated profiles the
    same per ``month``. ``client`` (a ``dask.distributed.Client``) or ``scheduler`` (an
    address) runs the tasks on Dask (:class:`InputError` when the scheduler has no
    worker within ``worker_timeout_s`` [s]); ``chunk_dir`` makes the run resumable (a
    chunk file that cannot be read is removed and computed again);
    ``callback(chunks_done, fraction)`` reports progress.

    Also per case ``highest_altitude_m`` (the aerostat's highest altitude among the
    states that decided the verdict) and ``held_wind`` (1 when that is above the
    profile's highest altitude, ``profile_top_m``, where the wind is held at its top
    value), and ``p_reach_cases`` (``lift``, ``rate``): the valid profiles whose case
    has a verdict, the denominator of ``p_reach`` (cases ending in ``error`` are left
    out; attributes ``n_failed_cases``, ``n_held_wind_cases``).

    Raises :class:`InputError` (one line naming the keyword) for options out of range:
    ``modes`` outside 1..3 x elements, ``limit_samples`` < 2, tolerances not positive,
    ``min_elevation_deg`` outside [0, 90).
    """
    if not isinstance(profiles, WindProfileSet) or len(profiles) == 0:
        raise InputError("ensemble: profiles must be a non-empty WindProfileSet")
    Ls = np.asarray(lengths_m, dtype=float)
    if (Ls.ndim != 1 or Ls.size == 0 or not np.all(np.isfinite(Ls)) or Ls[0] <= 0
            or np.any(np.diff(Ls) <= 0)):
        raise InputError("ensemble: lengths must be 1-D, finite, positive and increasing")
    if int(profiles_per_task) < 1:
        raise InputError("ensemble: profiles_per_task must be at least 1")
    if analysis not in ANALYSES:
        raise InputError(f"ensemble: analysis must be one of {', '.join(ANALYSES)}, got "
                         f"{analysis!r}")
    R = np.atleast_1d(np.asarray(rates_m_s, dtype=float))
    if R.ndim != 1 or R.size == 0 or np.any(~np.isfinite(R)) or np.any(R <= 0):
        raise InputError("ensemble: rates_m_s must hold positive pay-out rates [m/s]")
    if (analysis == "stability" or dynamic) and Ls.size < 2:
        raise InputError("ensemble: the pay-out analyses need at least two lengths")
    lifts = (problem.aerostat.lift,) if lifts is None else tuple(lifts)
    if not lifts or not all(isinstance(x, LiftModel) for x in lifts):
        raise InputError("ensemble: lifts must be a non-empty sequence of lift models")
    A = None if target_altitudes_m is None else np.atleast_1d(
        np.asarray(target_altitudes_m, dtype=float))
    if A is not None and (A.ndim != 1 or A.size == 0 or np.any(~np.isfinite(A))):
        raise InputError("ensemble: target altitudes must be finite numbers [m]")
    mesh = mesh if isinstance(mesh, fem.Mesh) else fem.uniform_mesh(mesh)
    _check_options(mesh, modes, limit_samples, dynamic_rtol, dynamic_atol_m,
                   min_elevation_deg, worker_timeout_s)
    cases = len(profiles) * len(lifts) * len(R)
    # at least one static solve per case and length (the stability and dynamic analyses
    # add to it), checked here so a refusal stops the run instead of failing each case
    _limits.check_statics("ensemble", n=mesh.n, solves=cases * len(Ls),
                          detail=f"{cases} cases x {len(Ls)} lengths x {mesh.n} elements",
                          option="the profiles, lifts, rates, lengths or elements")
    spec = _Spec(problem, lifts, R, Ls, mesh, analysis, bool(dynamic),
                 float(min_elevation_deg), int(modes), int(limit_samples),
                 float(dynamic_rtol), float(dynamic_atol_m))
    top = None if A is None else float(A.max())
    status = profiles.validate(top, max_gap_m=max_gap_m, max_start_m=max_start_m)
    profs = list(profiles)
    k = int(profiles_per_task)
    tasks = [_Task(spec, i // k, tuple(profs[i:i + k]),
                   tuple(None if s.ok else s.reason for s in status[i:i + k]))
             for i in range(0, len(profs), k)]
    results: dict[int, dict] = {}
    folder = None
    if chunk_dir is not None:
        key = ensemble_key([_CHUNK_FORMAT, problem.tether, problem.aerostat, problem.atmosphere,
                            problem.gravity_m_s2, lifts, R, Ls, mesh.nodes, analysis,
                            bool(dynamic), float(min_elevation_deg), int(modes),
                            int(limit_samples), float(dynamic_rtol),
                            float(dynamic_atol_m), k, top, float(max_gap_m),
                            float(max_start_m)], profiles)
        folder = Path(chunk_dir) / key
        for t in tasks:
            p = _chunk_path(folder, t.index)
            if p.is_file():
                got = _read_chunk(p)
                if got is not None and got["first_limit"].shape[0] == len(t.profiles):
                    results[t.index] = got
                else:   # the run's own cache, unreadable: computed and written again
                    p.unlink(missing_ok=True)
    reused = len(results)
    todo = [t for t in tasks if t.index not in results]

    def on_result(task: _Task, res: dict) -> None:
        if folder is not None:
            folder.mkdir(parents=True, exist_ok=True)
            _write_chunk(_chunk_path(folder, task.index), res)
        results[task.index] = res
        if callback is not None:
            callback(float(len(results)), len(results) / len(tasks))

    _execute(todo, client, scheduler, on_result, float(worker_timeout_s))
    merged = {name: np.concatenate([results[t.index][name] for t in tasks])
              for name in results[tasks[0].index]}
    ds = _dataset(spec, profiles, status, merged, A)
    ds.attrs.update(netcdf_attrs({"n_tasks": len(tasks), "n_tasks_computed": len(todo),
                                  "n_tasks_reused": reused,
                                  "profiles_per_task": k,
                                  "chunk_folder": "none" if folder is None else str(folder)}))
    return ds


def _check_options(mesh: fem.Mesh, modes, limit_samples, rtol, atol_m, min_elevation_deg,
                   worker_timeout_s) -> None:
    """One line naming the first option out of range (before any task is built)."""
    def is_int(x):
        return isinstance(x, int | np.integer) and not isinstance(x, bool)

    n = 3 * mesh.n
    if not is_int(modes) or not 1 <= modes <= n:
        raise InputError(f"ensemble: modes must be an integer in 1..{n} (3 x {mesh.n} "
                         f"elements: the unknowns of the pay-out model), got {modes!r}")
    if not is_int(limit_samples) or limit_samples < 2:
        raise InputError(f"ensemble: limit_samples must be an integer >= 2, got "
                         f"{limit_samples!r}")
    for name, x in (("dynamic_rtol", rtol), ("dynamic_atol_m", atol_m),
                    ("worker_timeout_s", worker_timeout_s)):
        if not (isinstance(x, int | float | np.number) and math.isfinite(x) and x > 0):
            raise InputError(f"ensemble: {name} must be a positive number, got {x!r}")
    m = min_elevation_deg
    if not (isinstance(m, int | float | np.number) and 0.0 <= m < 90.0):
        raise InputError(f"ensemble: min_elevation_deg must lie in [0, 90) degrees, got "
                         f"{m!r}")


# ------------------------------------------------------------------------ the dataset
def _summary(reach: np.ndarray, first: np.ndarray):
    """p_reach (lift, rate, altitude) over the cases with a verdict (``first`` not
    ``error``), their count (lift, rate), and the cause counts (lift, rate, cause), over
    the profiles of ``reach`` (profile, lift, rate, altitude) / ``first`` (profile, ...)."""
    done = first != _ERROR
    m = done.sum(axis=0)
    hits = (reach * done[..., None]).sum(axis=0)
    p = np.where(m[..., None] > 0, hits / np.maximum(m, 1)[..., None], np.nan)
    counts = np.stack([(first == c).sum(axis=0) for c in range(len(CAUSES))], axis=-1)
    return p, counts, m


def _dataset(spec: _Spec, profiles: WindProfileSet, status, r: dict, A) -> xr.Dataset:
    valid = np.array([s.ok for s in status])
    reached = r["reached_altitude_m"]
    if A is None:
        finite = reached[np.isfinite(reached)]
        A = np.linspace(0.0, max(float(finite.max()) if finite.size else 0.0, 1.0), 21)
    safe = np.where(np.isfinite(reached), reached, -np.inf)
    reach = (safe[..., None] >= A).astype(np.int8)           # profile, lift, rate, alt
    n_valid = int(valid.sum())
    p_reach, counts, n_used = _summary(reach[valid], r["first_limit"][valid])
    n_failed = int((r["first_limit"][valid] == _ERROR).sum())
    top = np.array([p.altitude_m[-1] if p.altitude_m.size else np.nan for p in profiles])
    held = r["held_wind"].astype(np.int8)

    def var(dims, data, units, long_name):
        return xr.Variable(dims, data, {"units": units, "long_name": long_name})

    def text(dims, data, long_name):
        return xr.Variable(dims, np.asarray(data, dtype=object),
                           {"units": "1", "long_name": long_name})

    g, c = ("profile", "lift", "length"), ("profile", "lift", "rate")
    codes = ", ".join(f"{k}={name}" for k, name in enumerate(CAUSES))
    data = {
        "altitude_m": var(g, r["altitude_m"], "m", "equilibrium altitude of the aerostat"),
        "blow_by_m": var(g, r["blow_by_m"], "m", "horizontal distance from the winch"),
        "winch_tension_n": var(g, r["winch_tension_n"], "N", "equilibrium winch tension"),
        "winch_elevation_deg": var(g, r["winch_elevation_deg"], "degree",
                                   "tether elevation at the winch"),
        "max_tension_n": var(g, r["max_tension_n"], "N", "largest tether tension"),
        "limit": var(g, r["limit"].astype(np.int8), "1",
                     "static limit met at the length: " + codes),
        "first_limit": var(c, r["first_limit"].astype(np.int8), "1",
                           "first limit met along the ascent: " + codes),
        "first_limit_length_m": var(c, r["first_limit_length_m"], "m",
                                    "tether length where the first limit is met"),
        "reached_altitude_m": var(c, reached, "m",
                                  "highest altitude reached within the limits"),
        "reached_winch_tension_n": var(c, r["reached_winch_tension_n"], "N",
                                       "winch tension at the altitude reached"),
        "reason": text(c, r["reason"], "verdict of the case"),
        "reaches": var((*c, "altitude"), reach, "1",
                       "target altitude reached within the limits (1) or not (0)"),
        "valid": var(("profile",), valid.astype(np.int8), "1",
                     "profile passed validation (1) or not (0)"),
        "status": text(("profile",), [s.reason or "ok" for s in status],
                       "profile validation status"),
        "description": text(("profile",), [p.description for p in profiles],
                            "profile description"),
        "highest_altitude_m": var(c, r["highest_altitude_m"], "m",
                                  "highest aerostat altitude among the states that "
                                  "decided the verdict"),
        "held_wind": var(c, held, "1", "the aerostat rose above the profile's highest "
                         "altitude, where its wind is held at the top value (1) or not (0)"),
        "profile_top_m": var(("profile",), top, "m", "highest altitude of the profile"),
        "p_reach": var(("lift", "rate", "altitude"), p_reach, "1",
                       "probability (fraction of the valid profiles whose case has a "
                       "verdict, solver errors left out) of reaching the altitude within "
                       "the limits"),
        "p_reach_cases": var(("lift", "rate"), n_used, "1",
                             "cases in p_reach: valid profiles whose case has a verdict"),
        "cause_count": var(("lift", "rate", "cause"), counts, "1",
                           "valid profiles whose first limit is the cause"),
        "cause_fraction": var(("lift", "rate", "cause"), counts / n_valid if n_valid
                              else np.full(counts.shape, np.nan), "1",
                              "fraction of valid profiles whose first limit is the cause"),
    }
    if spec.dynamic:
        data["dynamic_max_winch_tension_n"] = var(
            c, r["dynamic_max_winch_tension_n"], "N", "largest winch tension of the "
            "time-integrated pay-out")
        data["dynamic_final_altitude_m"] = var(c, r["dynamic_final_altitude_m"], "m",
                                               "altitude at the end of the integration")
        data["dynamic_end"] = text(c, r["dynamic_end"], "how the integration ended")
    coords = {
        "profile": ("profile", np.array(profiles.names, dtype=object),
                    {"units": "1", "long_name": "wind profile"}),
        "lift": ("lift", np.array([x.describe() for x in spec.lifts], dtype=object),
                 {"units": "1", "long_name": "lift model"}),
        "rate": var(("rate",), spec.rates_m_s, "m s-1", "pay-out rate"),
        "length": var(("length",), spec.lengths_m, "m", "unstretched tether length"),
        "altitude": var(("altitude",), A, "m", "target altitude"),
        "cause": ("cause", np.array(CAUSES, dtype=object),
                  {"units": "1", "long_name": "limiting cause"}),
    }
    if profiles.dated:
        when = np.array([p.time for p in profiles], dtype="datetime64[s]")
        coords["profile_time"] = xr.Variable(("profile",), when,
                                             {"long_name": "date of the profile (UTC)"})
        month_of = when.astype("datetime64[M]").astype(int) % 12 + 1
        months = np.unique(month_of[valid]) if n_valid else np.zeros(0, dtype=int)
        pm, cm, nm, um = [], [], [], []
        for mo in months:
            sel = valid & (month_of == mo)
            p, cnt, used = _summary(reach[sel], r["first_limit"][sel])
            pm.append(p)
            cm.append(cnt)
            um.append(used)
            nm.append(int(sel.sum()))
        shape_p, shape_c = (0, *p_reach.shape), (0, *counts.shape)
        coords["month"] = var(("month",), months.astype(np.int8), "1",
                              "calendar month (1 = January)")
        data["month_profiles"] = var(("month",), np.array(nm, dtype=int), "1",
                                     "valid profiles of the month")
        data["p_reach_cases_month"] = var(("month", "lift", "rate"), np.array(
            um, dtype=int).reshape(-1, *n_used.shape), "1", "cases in p_reach_month")
        data["p_reach_month"] = var(("month", "lift", "rate", "altitude"),
                                    np.array(pm).reshape(-1, *shape_p[1:]), "1",
                                    "probability of reaching the altitude within the "
                                    "limits, per month")
        data["cause_count_month"] = var(("month", "lift", "rate", "cause"),
                                        np.array(cm).reshape(-1, *shape_c[1:]), "1",
                                        "valid profiles whose first limit is the cause, "
                                        "per month")
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(cf_attrs("tetherdyn ensemble over a wind climatology",
                             created_by="ensemble.run_ensemble"))
    ds.attrs.update(netcdf_attrs({
        "analysis": spec.analysis, "dynamic": "true" if spec.dynamic else "false",
        "profiles_source": profiles.attrs.get("source", "not stated"),
        "synthetic": "true" if profiles.synthetic else "false",
        "n_profiles": len(profiles), "n_valid_profiles": n_valid,
        "n_failed_cases": n_failed, "n_held_wind_cases": int(held.sum()),
        "n_cases": len(profiles) * len(spec.lifts) * spec.rates_m_s.size,
        "min_elevation_deg": spec.min_elevation_deg, "n_elements": spec.mesh.n,
        "modes": spec.modes, "limit_samples": spec.limit_samples,
        "working_load_n": spec.problem.tether.working_load_n,
        "atmosphere": spec.problem.atmosphere.describe(),
    }))
    return ds
