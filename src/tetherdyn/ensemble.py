"""Ensembles of operating envelopes over a wind climatology (profile x length).

:func:`run_ensemble` evaluates, for every profile of a
:class:`~tetherdyn.profiles.WindProfileSet` and every tether length, the finite-element
equilibrium along the ascent - lengths swept upwards from the previous length's
solution, grounded states built from the touchdown state, as
:func:`tetherdyn.operating.operating_envelope` does - and records the altitude, the winch
tension and the limit met (:data:`CAUSES`). A profile failing validation, or a solve
raising, is recorded with its reason (``reason``) and the other cases go on.

Summary: per profile the highest altitude within the limits and the first limit met;
over the valid profiles the probability of reaching each altitude of ``altitudes_m``
safely and the distribution of the first limiting causes.

Execution: the profiles are batched into tasks of ``profiles_per_task`` profiles (all
lengths of a profile stay in one task: the continuation needs them in order). Tasks run
serially by default, or on Dask (``dask.distributed``, optional group ``cluster``) when
``client`` or ``scheduler`` (an address) is given; BLAS runs one thread in every task
(:func:`tetherdyn.threads.single_blas`). Resumable chunk files are not written yet (a
later step): an interrupted ensemble starts again from the beginning.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import xarray as xr

from . import fem
from .errors import InputError
from .operating import LIMITS, _limit, length_sweep
from .profiles import WindProfile, WindProfileSet
from .results import cf_attrs, netcdf_attrs
from .statics import StaticsProblem
from .threads import single_blas
from .wind import MAX_TABLE_SPACING_M

__all__ = ["CAUSES", "run_ensemble"]

CAUSES = (*LIMITS, "invalid_profile", "error")
"""Limit / failure codes (index = the integer stored): :data:`tetherdyn.operating.LIMITS`
then ``invalid_profile`` (validation failed) and ``error`` (the solve raised)."""
_LIFT, _INVALID, _ERROR = 4, len(LIMITS), len(LIMITS) + 1


@dataclass(frozen=True)
class _Task:
    problem: StaticsProblem
    profiles: tuple[WindProfile, ...]
    valid: tuple[str | None, ...]        # None: valid, else the reason
    lengths_m: np.ndarray
    mesh: fem.Mesh
    min_elevation_deg: float


_FIELDS = ("altitude_m", "blow_by_m", "winch_tension_n", "winch_elevation_deg",
           "max_tension_n")


def _profile_cases(task: _Task, prof: WindProfile, invalid: str | None):
    n = task.lengths_m.size
    out = {k: np.full(n, np.nan) for k in _FIELDS}
    code = np.zeros(n, dtype=np.int8)
    reason = [""] * n
    if invalid is not None:
        code[:] = _INVALID
        reason[:] = [invalid] * n
        return out, code, reason
    try:
        prob = StaticsProblem(task.problem.tether, task.problem.aerostat, prof.wind(),
                              prof.atmosphere(task.problem.atmosphere),
                              task.problem.gravity_m_s2)
    except Exception as err:
        code[:] = _ERROR
        reason[:] = [f"profile {prof.name!r}: {err}"] * n
        return out, code, reason
    j = 0
    try:
        for e in length_sweep(prob, task.lengths_m, mesh=task.mesh):
            for k in out:
                out[k][j] = getattr(e, k)
            code[j] = _limit(prob, e, task.min_elevation_deg)
            if code[j]:
                reason[j] = CAUSES[code[j]]
            j += 1
    except InputError as err:
        L = task.lengths_m[j]
        code[j:] = _LIFT
        reason[j:] = [f"profile {prof.name!r}, L = {L:g} m: {err}"] * (n - j)
    except Exception as err:
        L = task.lengths_m[j]
        code[j:] = _ERROR
        reason[j:] = [f"profile {prof.name!r}, L = {L:g} m: "
                      f"{type(err).__name__}: {err}"] * (n - j)
    return out, code, reason


def _run_task(task: _Task):
    """One task: every length of each of its profiles (module-level: picklable)."""
    with single_blas():
        return [_profile_cases(task, p, v) for p, v in zip(task.profiles, task.valid,
                                                           strict=True)]


def _execute(tasks: list[_Task], client, scheduler: str | None, callback):
    if client is None and scheduler is None:
        results = []
        for k, t in enumerate(tasks):
            results.append(_run_task(t))
            if callback is not None:
                callback((k + 1) / len(tasks))
        return results
    try:
        from dask.distributed import Client, as_completed  # noqa: PLC0415 - optional
    except ImportError as err:
        raise InputError("Dask execution needs dask.distributed: pip install "
                         "'tetherdyn[cluster]'") from err
    own = client is None
    if own:
        client = Client(scheduler)
    try:
        futures = client.map(_run_task, tasks, pure=False)
        index = {f.key: k for k, f in enumerate(futures)}
        results: list = [None] * len(tasks)
        for done, fut in enumerate(as_completed(futures), start=1):
            results[index[fut.key]] = fut.result()
            if callback is not None:
                callback(done / len(tasks))
        return results
    finally:
        if own:
            client.close()


def run_ensemble(problem: StaticsProblem, profiles: WindProfileSet, lengths_m, *,
                 mesh: fem.Mesh | int = 30, min_elevation_deg: float = 0.0,
                 target_altitude_m: float | None = None, altitudes_m=None,
                 max_gap_m: float = MAX_TABLE_SPACING_M, max_start_m: float = 0.0,
                 profiles_per_task: int = 4, client=None, scheduler: str | None = None,
                 callback: Callable[[float], None] | None = None) -> xr.Dataset:
    """Equilibria over ``profiles`` x ``lengths_m`` [m] as one labelled Dataset.

    ``problem``'s wind (and atmosphere, where a profile carries air density or
    temperature) is replaced by each profile's. Profiles are validated first
    (``target_altitude_m``, ``max_gap_m``, ``max_start_m``; see
    :meth:`~tetherdyn.profiles.WindProfile.validate`); invalid ones are recorded, not
    solved. Variables (dims ``profile``, ``length``): ``altitude_m``, ``blow_by_m``,
    ``winch_tension_n``, ``winch_elevation_deg``, ``max_tension_n``, ``limit`` (index
    into :data:`CAUSES`), ``reason`` (empty when none); per profile: ``valid``,
    ``status``, ``max_altitude_m``, ``first_limit``, ``first_limit_length_m``; summary:
    ``p_reach`` (dim ``altitude``: fraction of valid profiles whose highest safe altitude
    reaches it), ``cause_count`` / ``cause_fraction`` (dim ``cause``: first limits of the
    valid profiles). ``client`` (a ``dask.distributed.Client``) or ``scheduler`` (its
    address) runs the tasks on Dask; ``callback(fraction)`` reports progress.
    """
    if not isinstance(profiles, WindProfileSet) or len(profiles) == 0:
        raise InputError("ensemble: profiles must be a non-empty WindProfileSet")
    Ls = np.asarray(lengths_m, dtype=float)
    if Ls.ndim != 1 or Ls.size == 0 or Ls[0] <= 0 or np.any(np.diff(Ls) <= 0):
        raise InputError("ensemble: lengths must be 1-D, positive and increasing")
    if int(profiles_per_task) < 1:
        raise InputError("ensemble: profiles_per_task must be at least 1")
    mesh = mesh if isinstance(mesh, fem.Mesh) else fem.uniform_mesh(mesh)
    status = profiles.validate(target_altitude_m, max_gap_m=max_gap_m,
                               max_start_m=max_start_m)
    profs = list(profiles)
    k = int(profiles_per_task)
    tasks = [_Task(problem, tuple(profs[i:i + k]),
                   tuple(None if s.ok else s.reason for s in status[i:i + k]), Ls, mesh,
                   float(min_elevation_deg)) for i in range(0, len(profs), k)]
    results = [case for batch in _execute(tasks, client, scheduler, callback)
               for case in batch]
    shape = (len(profs), Ls.size)
    out = {name: np.stack([r[0][name] for r in results]) for name in _FIELDS}
    limit = np.stack([r[1] for r in results]).astype(np.int8)
    reason = np.array([r[2] for r in results], dtype=object).reshape(shape)
    return _dataset(problem, profiles, status, Ls, mesh, min_elevation_deg, out, limit,
                    reason, altitudes_m, len(tasks))


def _dataset(problem, profiles, status, Ls, mesh, min_elevation_deg, out, limit, reason,
             altitudes_m, n_tasks) -> xr.Dataset:
    valid = np.array([s.ok for s in status])
    ok = limit == 0
    max_alt = np.where(ok, out["altitude_m"], -np.inf).max(axis=1)
    max_alt = np.where(np.isfinite(max_alt), max_alt, np.nan)
    hit = ~ok
    first_j = np.where(hit.any(axis=1), hit.argmax(axis=1), -1)
    first_code = np.array([limit[i, j] if j >= 0 else 0 for i, j in enumerate(first_j)],
                          dtype=np.int8)
    first_len = np.array([Ls[j] if j >= 0 else np.nan for j in first_j])
    if altitudes_m is None:
        top = np.nanmax(out["altitude_m"]) if np.any(np.isfinite(out["altitude_m"])) else 0.0
        altitudes_m = np.linspace(0.0, max(float(top), 1.0), 21)
    A = np.asarray(altitudes_m, dtype=float)
    n_valid = int(valid.sum())
    safe = np.where(np.isnan(max_alt[valid]), -np.inf, max_alt[valid])
    p_reach = (np.array([(safe >= a).mean() for a in A]) if n_valid
               else np.full(A.shape, np.nan))
    counts = np.array([(first_code[valid] == c).sum() for c in range(len(CAUSES))])

    def var(dims, data, units, long_name):
        return xr.Variable(dims, data, {"units": units, "long_name": long_name})

    g = ("profile", "length")
    codes = ", ".join(f"{k}={name}" for k, name in enumerate(CAUSES))
    ds = xr.Dataset(
        {
            "altitude_m": var(g, out["altitude_m"], "m", "aerostat altitude"),
            "blow_by_m": var(g, out["blow_by_m"], "m", "horizontal distance from the winch"),
            "winch_tension_n": var(g, out["winch_tension_n"], "N", "winch tension"),
            "winch_elevation_deg": var(g, out["winch_elevation_deg"], "degree",
                                       "tether elevation at the winch"),
            "max_tension_n": var(g, out["max_tension_n"], "N", "largest tether tension"),
            "limit": var(g, limit, "1", "limit met or failure: " + codes),
            "reason": xr.Variable(g, reason, {"long_name": "why the case is limited or "
                                              "failed (empty: within limits)"}),
            "valid": var(("profile",), valid.astype(np.int8), "1",
                         "profile passed validation (1) or not (0)"),
            "status": xr.Variable(("profile",), np.array(
                [s.reason or "ok" for s in status], dtype=object),
                {"long_name": "profile validation status"}),
            "description": xr.Variable(("profile",), np.array(
                [p.description for p in profiles], dtype=object),
                {"long_name": "profile description"}),
            "max_altitude_m": var(("profile",), max_alt, "m",
                                  "highest altitude with no limit met"),
            "first_limit": var(("profile",), first_code, "1",
                               "first limit met with increasing length (codes as limit)"),
            "first_limit_length_m": var(("profile",), first_len, "m",
                                        "shortest length at which a limit is met"),
            "p_reach": var(("altitude",), p_reach, "1",
                           "fraction of valid profiles reaching the altitude within limits"),
            "cause_count": var(("cause",), counts, "1",
                               "valid profiles whose first limit is the cause"),
            "cause_fraction": var(("cause",), counts / n_valid if n_valid
                                  else np.full(counts.shape, np.nan), "1",
                                  "fraction of valid profiles whose first limit is the cause"),
        },
        coords={
            "profile": ("profile", np.array(profiles.names, dtype=object)),
            "length": var(("length",), Ls, "m", "unstretched tether length"),
            "altitude": var(("altitude",), A, "m", "altitude of the reach probability"),
            "cause": ("cause", np.array(CAUSES, dtype=object)),
        },
    )
    ds.attrs.update(cf_attrs("tetherdyn operating envelope ensemble",
                             created_by="ensemble.run_ensemble"))
    ds.attrs.update(netcdf_attrs({
        "profiles_source": profiles.attrs.get("source"),
        "synthetic": "true" if profiles.synthetic else "false",
        "n_profiles": len(profiles), "n_valid_profiles": n_valid, "n_tasks": n_tasks,
        "min_elevation_deg": float(min_elevation_deg), "n_elements": mesh.n,
        "working_load_n": problem.tether.working_load_n,
        "lift": problem.aerostat.lift.describe(),
        "atmosphere": problem.atmosphere.describe(),
    }))
    return ds
