"""Benchmark: `tetherdyn reproduce` in worker processes against one process.

Baseline: the figures made one after another in this process (``jobs=1``). Compared:
the same figures over 2 worker processes (``jobs=2``, the project's 2-core machine).
Accuracy: the plotted data of each figure (``figN.nc``) must agree between the runs; the
table prints the largest difference of every plotted curve relative to the curve's
largest value (0 expected: worker processes compute the same numbers; round-off
amplified by a divergent run would show here).

    python benchmarks/bench_reproduce.py            # a representative subset
    python benchmarks/bench_reproduce.py --all      # every figure (a few minutes)
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import xarray as xr

from tetherdyn.reproduce import figure_numbers, reproduce

SUBSET = (4, 6, 7, 10, 12, 16, 17)


def _max_difference(a: Path, b: Path) -> float:
    with xr.open_dataset(a) as x, xr.open_dataset(b) as y:
        if set(x.data_vars) != set(y.data_vars):
            return float("inf")
        worst = 0.0
        for v in x.data_vars:
            a, b = np.asarray(x[v].values, float), np.asarray(y[v].values, float)
            scale = float(np.nanmax(np.abs(a))) if a.size else 0.0
            if scale > 0:
                worst = max(worst, float(np.nanmax(np.abs(a - b))) / scale)
        return worst


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--all", action="store_true", help="every figure, not the subset")
    args = ap.parse_args(argv or [])
    figs = figure_numbers() if args.all else list(SUBSET)
    with tempfile.TemporaryDirectory() as tmp:
        runs = {}
        for jobs in (1, 2):
            out = Path(tmp) / f"jobs{jobs}"
            t0 = time.perf_counter()
            recs = reproduce(figs, out_dir=out, jobs=jobs, progress=False)
            runs[jobs] = (time.perf_counter() - t0, {r.number: r for r in recs}, out)
        base = runs[1][0]
        print(f"figures: {', '.join(map(str, figs))}")
        print(f"{'run':<10} {'wall [s]':>9} {'ratio':>7} {'figures ok':>11}")
        for jobs, (wall, recs, _) in runs.items():
            ok = sum(r.status == "ok" for r in recs.values())
            print(f"{'jobs=' + str(jobs):<10} {wall:9.1f} {wall / base:7.2f} "
                  f"{ok:>5d}/{len(recs):<5d}")
        print(f"\n{'figure':<8} {'jobs=1 [s]':>10} {'jobs=2 [s]':>10} {'max rel. diff':>16}")
        for n in figs:
            r1, r2 = runs[1][1][n], runs[2][1][n]
            diff = (_max_difference(runs[1][2] / f"fig{n}.nc", runs[2][2] / f"fig{n}.nc")
                    if r1.status == r2.status == "ok" else float("nan"))
            print(f"{n:<8d} {r1.seconds:10.1f} {r2.seconds:10.1f} {diff:16.3g}")


if __name__ == "__main__":
    main(sys.argv[1:])
    sys.exit(0)
