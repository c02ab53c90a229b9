"""Benchmark: `tetherdyn reproduce` wall time and peak memory per process.

Baseline: the figures' time integrations on the compiled kernels
(``TETHERDYN_KERNELS=numba``, what reproduce used before). Compared: the NumPy kernels
(reproduce's default, ``tetherdyn.reproduce.FIGURE_KERNELS``). Each is run with
``jobs=1`` (one process) and ``jobs=2`` (2 worker processes, the project's 2-core
machine), every run in a fresh process, the kernels alternated (A B A B).

Printed per run: wall time (min and median of the repetitions), the peak resident
memory of the main process (``resource.getrusage(RUSAGE_SELF)``) and of the largest
worker (``RUSAGE_CHILDREN``: the largest of the workers it waited for), in MB of
10^6 bytes. Accuracy: the plotted data of each figure (``figN.nc``) compared between
the runs, as the largest difference of every plotted curve relative to the curve's
largest value: 0 expected between ``jobs=1`` and ``jobs=2`` (the same arithmetic);
between the kernels, differences of the order of the integrators' tolerances (the
adaptive step sequences differ once round-off differs).

    python benchmarks/bench_reproduce.py            # a representative subset
    python benchmarks/bench_reproduce.py --all      # every figure (a few minutes)
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import xarray as xr

from tetherdyn.reproduce import figure_numbers

SUBSET = (4, 6, 7, 10, 12, 16, 17)

_CHILD = """
import json, resource, sys, time
from tetherdyn.reproduce import reproduce
figs, out, jobs = json.loads(sys.argv[1])
t0 = time.perf_counter()
recs = reproduce(figs, out_dir=out, jobs=jobs, progress=False)
wall = time.perf_counter() - t0
kib = 1024 / 1e6
print(json.dumps({"wall": wall, "ok": sum(r.status == "ok" for r in recs),
                  "main_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * kib,
                  "worker_mb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * kib}))
"""


def _run(figs: list[int], out: Path, jobs: int, kernels: str) -> dict:
    """One reproduce run in a fresh process with ``TETHERDYN_KERNELS=kernels``."""
    env = {**os.environ, "TETHERDYN_KERNELS": kernels}
    res = subprocess.run([sys.executable, "-c", _CHILD, json.dumps([figs, str(out), jobs])],
                         env=env, capture_output=True, text=True, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def _max_difference(a: Path, b: Path) -> float:
    with xr.open_dataset(a) as x, xr.open_dataset(b) as y:
        if set(x.data_vars) != set(y.data_vars):
            return float("inf")
        worst = 0.0
        for v in x.data_vars:
            p, q = np.asarray(x[v].values, float), np.asarray(y[v].values, float)
            if p.shape != q.shape:
                return float("inf")
            finite = np.isfinite(p)
            scale = float(np.max(np.abs(p[finite]))) if finite.any() else 0.0
            if scale > 0:
                worst = max(worst, float(np.nanmax(np.abs(p - q))) / scale)
        return worst


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--all", action="store_true", help="every figure, not the subset")
    ap.add_argument("--repeat", type=int, default=2, help="repetitions of each run")
    args = ap.parse_args(argv or [])
    figs = figure_numbers() if args.all else list(SUBSET)
    configs = [(k, j) for j in (1, 2) for k in ("numba", "numpy")]
    with tempfile.TemporaryDirectory() as tmp:
        runs: dict[tuple[str, int], list[dict]] = {c: [] for c in configs}
        for r in range(args.repeat):
            for kernels, jobs in configs:      # A B A B: the kernels alternate
                out = Path(tmp) / f"{kernels}-jobs{jobs}-{r}"
                runs[kernels, jobs].append(_run(figs, out, jobs, kernels))
        print(f"figures: {', '.join(map(str, figs))}; {args.repeat} runs each "
              "(memory in MB of 10^6 bytes)")
        base = {j: statistics.median(x["wall"] for x in runs["numba", j]) for j in (1, 2)}
        print(f"{'kernels':<8} {'jobs':>4} {'wall min':>9} {'median [s]':>10} {'ratio':>6} "
              f"{'main peak':>10} {'worker peak':>12} {'figures ok':>11}")
        for kernels, jobs in configs:
            xs = runs[kernels, jobs]
            walls = [x["wall"] for x in xs]
            worker = (f"{max(x['worker_mb'] for x in xs):12.0f}" if jobs > 1
                      else f"{'-':>12}")
            print(f"{kernels:<8} {jobs:>4} {min(walls):9.1f} {statistics.median(walls):10.1f} "
                  f"{statistics.median(walls) / base[jobs]:6.2f} "
                  f"{max(x['main_mb'] for x in xs):10.0f} {worker} "
                  f"{min(x['ok'] for x in xs):>5d}/{len(figs):<5d}")
        print(f"\n{'figure':<8} {'jobs 1 vs 2':>12} {'numba vs numpy':>15}   "
              "(max rel. difference of the plotted data)")
        d = Path(tmp)
        for n in figs:
            same = _max_difference(d / "numpy-jobs1-0" / f"fig{n}.nc",
                                   d / "numpy-jobs2-0" / f"fig{n}.nc")
            kern = _max_difference(d / "numba-jobs2-0" / f"fig{n}.nc",
                                   d / "numpy-jobs2-0" / f"fig{n}.nc")
            print(f"{n:<8d} {same:12.3g} {kern:15.3g}")


if __name__ == "__main__":
    main(sys.argv[1:])
    sys.exit(0)
