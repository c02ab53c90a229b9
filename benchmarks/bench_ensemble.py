"""Ensemble on Dask: a 2-worker local cluster against 1 worker, and the scheduler's cost.

Cases of about 50 ms: the Table 1 aerostat (fixed lift, EA = 50 MN, working load
420 kN, 20 deg minimum elevation) in a synthetic climatology, the FE equilibrium at
``ELEMENTS`` elements along ``LENGTHS`` (one lift, one rate: a case is one profile's
continuation over the lengths; Newton to the statics' default tolerance, a step below
``XTOL`` times the length, at most ``MAX_ITER`` iterations; the settings are printed).

Measured (paired runs A B A B on warm clusters, each cluster started once):

* ``serial``: the same cases in this process, no Dask (the per-case time ``t_case``);
* ``1 worker`` and ``2 workers``: ``run_ensemble`` on a local cluster of processes with
  one thread each (``profiles_per_task`` cases per task);
* parallel efficiency ``T_1 / (2 T_2)`` (goal >= 0.85);
* the overhead of Dask per case, with the real payload (the pickled task with its
  problem, mesh and profiles, the results sent back, the chunk bookkeeping):
  ``(T_1 - T_serial) / T_serial`` (goal < 5 %), and the same per task in ms. It can be
  negative on a loaded machine: the serial runs share this process with the two
  clusters' schedulers, and the noise of the paired runs bounds what it resolves;
* cases per second.

The machine has 2 cores: a second worker competes with anything else running, so the
efficiency is only meaningful on an otherwise idle machine (the load average is printed).
"""

from __future__ import annotations

import inspect
import os
import statistics
import time

import numpy as np

from tetherdyn import table1
from tetherdyn.ensemble import dask_client, run_ensemble
from tetherdyn.profiles import synthetic_climatology
from tetherdyn.statics import StaticsProblem, solve_equilibrium

ELEMENTS = 30
LENGTHS = np.linspace(2000.0, 11000.0, 5)
N_CASES = 64
PER_TASK = 4
PAIRS = 3
_NEWTON = inspect.signature(solve_equilibrium).parameters
XTOL = _NEWTON["xtol"].default           # Newton step below XTOL x length (the default)
MAX_ITER = _NEWTON["max_iter"].default


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def main() -> None:
    s = table1()
    problem = StaticsProblem.from_system(s, axial_stiffness_n=5e7, working_load_n=4.2e5)
    pct = np.linspace(1.0, 99.0, N_CASES)
    clim = synthetic_climatology(pct)
    kw = dict(mesh=ELEMENTS, min_elevation_deg=20.0, profiles_per_task=PER_TASK)
    n_tasks = -(-N_CASES // PER_TASK)

    def serial():
        return run_ensemble(problem, clim, LENGTHS, **kw)

    with dask_client(workers=1, dashboard=False) as c1, \
            dask_client(workers=2, dashboard=False) as c2:
        def one():
            return run_ensemble(problem, clim, LENGTHS, client=c1, **kw)

        def two():
            return run_ensemble(problem, clim, LENGTHS, client=c2, **kw)

        ref = serial()
        for f in (one, two):        # warm the workers (imports, compiled kernels)
            f()
        t_s, t_1, t_2 = [], [], []
        for _ in range(PAIRS):
            for times, f in ((t_s, serial), (t_1, one), (t_2, two)):
                dt, ds = _timed(f)
                times.append(dt)
                for name in ("reached_altitude_m", "winch_tension_n"):
                    np.testing.assert_allclose(ds[name].values, ref[name].values,
                                               rtol=1e-12)
    load = os.getloadavg()
    med = {k: statistics.median(v) for k, v in (("s", t_s), ("1", t_1), ("2", t_2))}
    low = {k: min(v) for k, v in (("s", t_s), ("1", t_1), ("2", t_2))}
    print(f"ensemble benchmark: {N_CASES} cases (profiles) x {LENGTHS.size} lengths "
          f"{LENGTHS[0]:g}..{LENGTHS[-1]:g} m, {ELEMENTS} elements, {PER_TASK} cases per "
          f"task ({n_tasks} tasks), {PAIRS} paired runs; load average "
          f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} cores")
    print(f"accuracy: Newton step below {XTOL:g} x L (at most {MAX_ITER} iterations), "
          f"{ELEMENTS} linear elements, lengths every {LENGTHS[1] - LENGTHS[0]:g} m, "
          "min elevation 20 deg, working load 420 kN, EA 50 MN; results checked equal "
          "to the first serial run (rtol 1e-12)")
    print(f"{'run':<12} {'min s':>8} {'median s':>9} {'cases/s':>9}")
    for label, k in (("serial", "s"), ("1 worker", "1"), ("2 workers", "2")):
        print(f"{label:<12} {low[k]:>8.3f} {med[k]:>9.3f} {N_CASES / low[k]:>9.1f}")
    spread = (max(t_s) - min(t_s)) / min(t_s)
    for label, pick in (("min", low), ("median", med)):
        t_c = pick["s"] / N_CASES
        eff = pick["1"] / (2 * pick["2"])
        over = (pick["1"] - pick["s"]) / pick["s"]
        per_task = (pick["1"] - pick["s"]) / n_tasks
        print(f"{label:<7} per-case time {t_c * 1e3:.1f} ms; parallel efficiency "
              f"{eff:.2f} (goal >= 0.85); Dask overhead per case (T_1 - T_serial) / "
              f"T_serial {over:+.2%} (goal < 5 %), {per_task * 1e3:+.1f} ms per task of "
              f"{PER_TASK} cases")
    print(f"spread of the serial runs (max - min) / min: {spread:.1%} (an overhead "
          "smaller than this is not resolved)")


if __name__ == "__main__":
    main()
