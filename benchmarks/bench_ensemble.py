"""Ensemble on Dask: a 2-worker local cluster against 1 worker, and the scheduler's cost.

Cases of about 50 ms: the Table 1 aerostat (fixed lift, EA = 50 MN, working load
420 kN, 20 deg minimum elevation) in a synthetic climatology, the FE equilibrium at
``ELEMENTS`` elements along ``LENGTHS`` (one lift, one rate: a case is one profile's
continuation over the lengths; Newton to the statics' default tolerance).

Measured (paired runs A B A B on warm clusters, each cluster started once):

* ``serial``: the same cases in this process, no Dask (the per-case time ``t_case``);
* ``1 worker`` and ``2 workers``: ``run_ensemble`` on a local cluster of processes with
  one thread each (``profiles_per_task`` cases per task);
* parallel efficiency ``T_1 / (2 T_2)`` (goal >= 0.85);
* the scheduler's cost of a task ``t_task``: the round trip of an empty task (map, run,
  gather of 200 tasks on the 1-worker cluster), free of the cases' own noise, and the
  overhead per case ``t_task / (profiles_per_task t_case)`` (goal < 5 %); also the
  1-worker time against this process ``T_1 / T_serial - 1`` (it can be negative: the
  serial runs share this process with the two clusters' schedulers);
* cases per second.

The machine has 2 cores: a second worker competes with anything else running, so the
efficiency is only meaningful on an otherwise idle machine (the load average is printed).
"""

from __future__ import annotations

import os
import statistics
import time

import numpy as np

from tetherdyn import table1
from tetherdyn.ensemble import dask_client, run_ensemble
from tetherdyn.profiles import synthetic_climatology
from tetherdyn.statics import StaticsProblem

ELEMENTS = 30
LENGTHS = np.linspace(2000.0, 11000.0, 5)
N_CASES = 64
PER_TASK = 4
PAIRS = 3


def _nothing(x):
    return x


def _task_cost(client, n: int = 200) -> float:
    """Round trip of an empty task through the scheduler [s] (map, run, gather)."""
    t0 = time.perf_counter()
    client.gather(client.map(_nothing, range(n), pure=False))
    return (time.perf_counter() - t0) / n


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
        empty = [_task_cost(c1) for _ in range(PAIRS)]
    load = os.getloadavg()
    med = {k: statistics.median(v) for k, v in (("s", t_s), ("1", t_1), ("2", t_2))}
    low = {k: min(v) for k, v in (("s", t_s), ("1", t_1), ("2", t_2))}
    print(f"ensemble benchmark: {N_CASES} cases (profiles) x {LENGTHS.size} lengths "
          f"{LENGTHS[0]:g}..{LENGTHS[-1]:g} m, {ELEMENTS} elements, {PER_TASK} cases per "
          f"task ({n_tasks} tasks), {PAIRS} paired runs; load average "
          f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} cores")
    print(f"{'run':<12} {'min s':>8} {'median s':>9} {'cases/s':>9}")
    for label, k in (("serial", "s"), ("1 worker", "1"), ("2 workers", "2")):
        print(f"{label:<12} {low[k]:>8.3f} {med[k]:>9.3f} {N_CASES / low[k]:>9.1f}")
    print(f"empty task through the scheduler (1 worker, 200 tasks): min "
          f"{min(empty) * 1e3:.2f} ms, median {statistics.median(empty) * 1e3:.2f} ms")
    for label, pick, t_task in (("min", low, min(empty)),
                                ("median", med, statistics.median(empty))):
        t_c = pick["s"] / N_CASES
        eff = pick["1"] / (2 * pick["2"])
        over = t_task / (PER_TASK * t_c)
        diff = (pick["1"] - pick["s"]) / pick["s"]
        print(f"{label:<7} per-case time {t_c * 1e3:.1f} ms; parallel efficiency "
              f"{eff:.2f} (goal >= 0.85); scheduler overhead per case {over:.2%} (empty "
              f"task / {PER_TASK} cases; goal < 5 %); 1 worker against this process "
              f"{diff:+.1%}")


if __name__ == "__main__":
    main()
