"""Compiled kernels (numba) against the pure-NumPy path, side by side in one run.

(a) One fixed ``gauss4`` step on the demo ascent at n = 50, 200, 800: the stepper's
``attempt()`` by each path, and the bare LAPACK banded solve (``gbsv``, kl = ku = 3) of
the same 2n x 2n stage system (the floor of the NumPy path).
(b) The demo ascent (Table 1, 1 m -> 9 km at 1.2 m/s, 60 s ramps, 50 elements, mode 1
with 0.01 m at the aerostat; adaptive gauss4, rtol 1e-6, 4001 output points) by each
path, with its tip-deflection error (relative L2) against a tight reference (rtol 1e-10).

Runs are paired and alternated (A B A B ...); min and median are reported (the machine
may be shared). The kernels are compiled (or loaded from the cache) before timing.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from tetherdyn import initial
from tetherdyn.deployment import start_cruise_stop
from tetherdyn.integrate import _GBSV, Gauss4, _kernel_module, simulate
from tetherdyn.model import Tether
from tetherdyn.system import table1

PAIRS = 5


def _demo():
    s = table1(reference_length=1.0)
    d = start_cruise_stop(s, rate_m_s=1.2, ramp_time_s=60.0, target_length_m=9000.0)
    return s, d, s.time_to_si(np.linspace(*d.horizon_nondim, 4001))


def _paired(fns: dict, pairs: int = PAIRS, inner: int = 1) -> dict:
    """Alternate the callables ``pairs`` times; per name (min, median) seconds per call."""
    times = {k: [] for k in fns}
    for _ in range(pairs):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            for _ in range(inner):
                fn()
            times[k].append((time.perf_counter() - t0) / inner)
    return {k: (min(v), statistics.median(v)) for k, v in times.items()}


def step_table(ns=(50, 200, 800)) -> list[tuple]:
    _, d, _ = _demo()
    rows = []
    for n in ns:
        tether = Tether(d, mesh=n)
        q0, _ = initial.mode(tether, mode=1, tip_amplitude_m=0.01)
        q = tether.system.length_to_nondim(q0)[:, None]
        v = np.zeros_like(q)
        t, h = 2.0, 1e-3
        st = {k: Gauss4(tether, 1, kernels=_kernel_module(k)) for k in ("numba", "numpy")}
        g = st["numpy"]
        ts = [t + 0.2 * h, t + 0.8 * h]
        out = tether.combine_nondim(ts, g._weights(h)).reshape(8, 3 * n)
        ab = np.zeros((2 * n, 10))
        ab.ravel()[g.scatter] = out[:4].ravel()
        abT = np.asfortranarray(ab.T)
        rhs = np.ones((2 * n, 1), order="F")

        def solve(abT=abT, rhs=rhs):
            a, b = abT.copy(order="F"), rhs.copy(order="F")
            return _GBSV(3, 3, a, b, overwrite_ab=1, overwrite_b=1)

        inner = max(20, 20000 // n)
        st["numba"].attempt(t, h, q, v, None, False)          # compile / load
        def step(k, st=st, q=q, v=v, t=t, h=h):
            return st[k].attempt(t, h, q, v, None, False)

        res = _paired({"numba": lambda: step("numba"), "numpy": lambda: step("numpy"),
                       "gbsv": solve}, inner=inner)
        rows.append((n, res))
    return rows


def demo_table(pairs: int = 3):
    s, d, te = _demo()
    tc = Tether(d, mesh=50)
    cons = initial.mode(tc, mode=1, tip_amplitude_m=0.01)
    ref = simulate(tc, *cons, rtol=1e-10, t_eval_s=te).tip_nondim[:, 0]
    sols = {}

    def run(k):
        sols[k] = simulate(tc, *cons, rtol=1e-6, t_eval_s=te, kernels=k)

    run("numba")                                              # compile / load
    res = _paired({"numba": lambda: run("numba"), "numpy": lambda: run("numpy")}, pairs)
    err = {k: float(np.linalg.norm(sol.tip_nondim[:, 0] - ref) / np.linalg.norm(ref))
           for k, sol in sols.items()}
    return res, err, sols


def main() -> None:
    t0 = time.perf_counter()
    print("(a) one fixed gauss4 step (attempt), demo ascent, us; min / median of "
          f"{PAIRS} alternated batches")
    hdr = (f"{'n':>5s} {'numba':>15s} {'numpy':>15s} {'gbsv':>15s} {'numpy/numba':>11s} "
           f"{'numba/gbsv':>10s}")
    print(hdr)
    print("-" * len(hdr))
    for n, r in step_table():
        f = {k: f"{v[0] * 1e6:6.1f} / {v[1] * 1e6:6.1f}" for k, v in r.items()}
        print(f"{n:5d} {f['numba']:>15s} {f['numpy']:>15s} {f['gbsv']:>15s} "
              f"{r['numpy'][0] / r['numba'][0]:11.2f} {r['numba'][0] / r['gbsv'][0]:10.2f}")
    res, err, sols = demo_table()
    print("\n(b) demo ascent (adaptive gauss4 rtol 1e-6, 50 elements), wall s; "
          "error vs rtol 1e-10 reference")
    hdr = f"{'kernels':>8s} {'min':>8s} {'median':>8s} {'steps':>7s} {'error':>9s}"
    print(hdr)
    print("-" * len(hdr))
    for k in ("numba", "numpy"):
        print(f"{k:>8s} {res[k][0]:8.3f} {res[k][1]:8.3f} {sols[k].nsteps:7d} {err[k]:9.1e}")
    print(f"numpy / numba: {res['numpy'][0] / res['numba'][0]:.2f}x (min), "
          f"{res['numpy'][1] / res['numba'][1]:.2f}x (median)")
    print(f"(benchmark wall time {time.perf_counter() - t0:.0f} s; shared machine, "
          "timings noisy)")


if __name__ == "__main__":
    main()
