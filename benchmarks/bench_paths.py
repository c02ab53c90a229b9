"""The compiled kernels against the pure-NumPy path, side by side in one run.

Three workloads, each run in a fresh process with ``TETHERDYN_KERNELS=numba`` and with
``TETHERDYN_KERNELS=numpy`` (the variable is read once per process), in the order
A B A B, timing only the call inside the process (the imports are
``benchmarks/bench_startup.py``'s business; the compiled path's first call includes
loading its cached kernels):

* the demo ascent: Table 1 from L0 = 1 m, start-cruise-stop at 1.2 m/s to 9000 m, 50
  elements, gauss4 at rtol = 1e-6, 4001 output times;
* case study II end to end (:func:`tetherdyn.casestudy.run_case_study`: the forced
  response, the critical time and the eigenvalue history of 120 instants);
* the 100-frequency sweep of ``fig14_gust_ascent`` (one batched integration of 100
  columns and 200 eigenvalue instants).

The eigenvalue histories in the last two are shared by both paths; the table also
counts their full eigen-solves (the rest are Newton continuations,
:func:`tetherdyn.qep.newton_eigenpair`). Timings on a shared machine: min and median of
the repeats, ratios of the minima.

What bounds the ratio: each child also measures, inside the timed call, the work both
paths share and no kernel replaces: the compiled path's own start-up (numba's import and
the first call of a cached kernel, which loads numba's typing and target registries),
the eigen-solves (:func:`tetherdyn.qep.dense_eigenpairs` and
:func:`~tetherdyn.qep.shift_invert_eigenpairs`: LAPACK and ARPACK) and the tip loads of
a wind (:meth:`tetherdyn.model.Tether.tip_forces_nondim`: the wind and aerodynamic
models in Python). Even with every compiled kernel free, the compiled call cannot take
less than that, so ``numpy / (start-up + shared)`` bounds the ratio from above
("bound" column).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

WORKLOADS = ("demo ascent", "case study II", "sweep fig14 (100 freq.)")
REPEATS = 2


def _child(workload: str) -> dict:
    import numpy as np  # noqa: PLC0415 - in the child process only

    from tetherdyn import integrate, model, qep, stability  # noqa: PLC0415

    solves = []
    real = stability.eigenvalues

    def counted(*args, **kwargs):
        h = real(*args, **kwargs)
        solves.append(h.options["full_solves"])
        return h

    stability.eigenvalues = counted
    shared = [0.0]

    def timed(fn):
        def wrapper(*args, **kwargs):
            t = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                shared[0] += time.perf_counter() - t
        return wrapper

    # every module that calls the eigen-solvers by its own name of them
    dense, sparse = timed(qep.dense_eigenpairs), timed(qep.shift_invert_eigenpairs)
    for mod in (qep, stability):
        mod.dense_eigenpairs, mod.shift_invert_eigenpairs = dense, sparse
    model.Tether.tip_forces_nondim = timed(model.Tether.tip_forces_nondim)
    t_start = time.perf_counter()
    if integrate.DEFAULT_KERNELS == "numba":   # the compiled path's start-up
        kernels = integrate.compiled_module("numba")
        kernels.finite_sum(np.zeros((2, 1)), np.zeros((2, 1)))
    startup = time.perf_counter() - t_start
    t0 = time.perf_counter()
    if workload == "demo ascent":
        from tetherdyn import initial  # noqa: PLC0415
        from tetherdyn.deployment import start_cruise_stop  # noqa: PLC0415
        from tetherdyn.integrate import simulate  # noqa: PLC0415
        from tetherdyn.model import Tether  # noqa: PLC0415
        from tetherdyn.system import table1  # noqa: PLC0415

        s = table1(reference_length=1.0)
        d = start_cruise_stop(s, rate_m_s=1.2, ramp_time_s=60.0, target_length_m=9000.0)
        tether = Tether(d, mesh=50)
        q0, v0 = initial.mode(tether, mode=1, tip_amplitude_m=0.01)
        t0 = time.perf_counter()
        simulate(tether, q0, v0, rtol=1e-6,
                 t_eval_s=s.time_to_si(np.linspace(*d.horizon_nondim, 4001)))
    elif workload == "case study II":
        from tetherdyn.casestudy import run_case_study  # noqa: PLC0415

        t0 = time.perf_counter()
        run_case_study(2)
    else:
        from tetherdyn.scenario import (  # noqa: PLC0415
            load_scenario,
            sweep_from_scenario,
        )

        sc = load_scenario("fig14_gust_ascent")
        t0 = time.perf_counter()
        sweep_from_scenario(sc)
    return {"wall": time.perf_counter() - t0 + startup, "full_solves": sum(solves),
            "startup": startup, "shared": shared[0]}


def _median(x: list[float]) -> float:
    x = sorted(x)
    m = len(x) // 2
    return x[m] if len(x) % 2 else 0.5 * (x[m - 1] + x[m])


def _run(workload: str, kernels: str) -> dict:
    env = {**os.environ, "TETHERDYN_KERNELS": kernels}
    out = subprocess.run([sys.executable, __file__, "--child", workload], env=env,
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    print("Compiled (numba) vs NumPy path, per workload, fresh process each, A B A B; "
          "wall of the call [s]")
    hdr = (f"{'workload':26s} {'numba min':>9s} {'median':>7s} {'numpy min':>9s} "
           f"{'median':>7s} {'numpy/numba':>11s} {'start-up':>8s} {'shared':>7s} "
           f"{'bound':>6s} {'full eigen-solves':>17s}")
    print(hdr)
    print("-" * len(hdr))
    for w in WORKLOADS:
        runs = {"numba": [], "numpy": []}
        for _ in range(REPEATS):
            for k in ("numba", "numpy"):
                runs[k].append(_run(w, k))
        a = sorted(r["wall"] for r in runs["numba"])
        b = sorted(r["wall"] for r in runs["numpy"])
        fast = min(runs["numba"], key=lambda r: r["wall"])
        floor = fast["startup"] + fast["shared"]
        print(f"{w:26s} {a[0]:9.2f} {_median(a):7.2f} {b[0]:9.2f} {_median(b):7.2f} "
              f"{b[0] / a[0]:11.2f} {fast['startup']:8.2f} {fast['shared']:7.2f} "
              f"{b[0] / floor:6.2f} {runs['numba'][0]['full_solves']:17d}")
    print("(shared machine: timings noisy; the ratio is of the minima; start-up and "
          "shared [s]: of the fastest compiled run, inside its timed call; bound: numpy "
          "min / (start-up + shared), the largest ratio any compiled kernels could give)")


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--child":
        print(json.dumps(_child(sys.argv[2])))
    else:
        main()
