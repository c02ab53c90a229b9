"""Compiled kernels (numba) against the pure-NumPy path, side by side in one run.

(a) One fixed ``gauss4`` step on the demo ascent at n = 50, 200, 800: the stepper's
``attempt()`` by each path, and the bare LAPACK banded solve (``gbsv``, kl = ku = 3) of
the same 2n x 2n stage system (the floor of the NumPy path).
(b) The demo ascent (Table 1, 1 m -> 9 km at 1.2 m/s, 60 s ramps, 50 elements, mode 1
with 0.01 m at the aerostat; adaptive gauss4, rtol 1e-6, 4001 output points) by each
path, with its tip-deflection error (relative L2) against a tight reference (rtol 1e-10).
(c) Case study II end to end (``run_case_study(2)``: critical time, forced run in the
table wind, eigenvalue history) by each path (``integrate.DEFAULT_KERNELS``), with the
tip error before 8000 s against an rtol 1e-8 run.
(d) The 100-frequency gust sweep of ``fig14_gust_ascent.toml`` (batched columns, fixed
step; as ``benchmarks/bench_wind.py``) by each path, with the tip error against the same
sweep at half the step (the time-step error of the run).

Runs are paired and alternated (A B A B ...); min and median are reported (the machine
may be shared). The kernels are compiled (or loaded from the cache) before timing.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from tetherdyn import initial
from tetherdyn import integrate as _integrate
from tetherdyn.casestudy import case_study_path, run_case_study
from tetherdyn.deployment import start_cruise_stop
from tetherdyn.integrate import _GBSV, Gauss4, compiled_module, simulate
from tetherdyn.model import Tether
from tetherdyn.scenario import load_scenario, sweep_from_scenario
from tetherdyn.sweep import frequency_sweep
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
        st = {k: Gauss4(tether, 1, kernels=compiled_module(k)) for k in ("numba", "numpy")}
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


def _with_kernels(name, fn):
    """``fn()`` with the default kernels set to ``name`` (what every run inside uses)."""
    old = _integrate.DEFAULT_KERNELS
    _integrate.DEFAULT_KERNELS = name
    try:
        return fn()
    finally:
        _integrate.DEFAULT_KERNELS = old


def case_table(pairs: int = 3):
    sc = load_scenario(case_study_path(2))
    ref_sc = sc.updated({"integrator": {"rtol": 1e-8}})
    ref = _with_kernels("numba", lambda: run_case_study(ref_sc)).forced.solution
    out = {}

    def run(k):
        out[k] = _with_kernels(k, lambda: run_case_study(sc))

    run("numba")                                              # compile / load
    res = _paired({"numba": lambda: run("numba"), "numpy": lambda: run("numpy")}, pairs)
    err = {}
    for k, cs in out.items():
        sol = cs.forced.solution
        tip, rtip = sol.tip_deflection_m[:, 0], ref.tip_deflection_m[:, 0]
        before = sol.time_s < 8000.0
        rt = np.interp(sol.time_s[before], ref.time_s, rtip)
        err[k] = float(np.max(np.abs(tip[before] - rt)) / np.max(np.abs(rt)))
    return res, err, out


def sweep_table(pairs: int = 3):
    sc = load_scenario(case_study_path(1).parent / "fig14_gust_ascent.toml")
    out = {}

    def run(k):
        out[k] = _with_kernels(k, lambda: sweep_from_scenario(sc, batched=True))

    run("numba")
    res = _paired({"numba": lambda: run("numba"), "numpy": lambda: run("numpy")}, pairs)
    b = out["numba"]
    s = b.deployment.system
    tether = Tether(b.deployment, mesh=b.info["elements"])
    kw = dict(amplitude_m_s=float(b.amplitude_m_s), modes=1, eigen_points=2,
              output_points=b.t_nondim.size)
    ref = _with_kernels("numba", lambda: frequency_sweep(
        tether, s.frequency_to_si(b.frequencies_nondim),
        step_s=s.time_to_si(b.info["step"] / 2), **kw)).tip_nondim
    m = min(ref.shape[0], *(r.tip_nondim.shape[0] for r in out.values()))  # common rows
    err = {k: float(np.max(np.abs(r.tip_nondim[:m] - ref[:m])) / np.max(np.abs(ref[:m])))
           for k, r in out.items()}
    return res, err, out


def _ratio_rows(title, res, err):
    print(title)
    hdr = f"{'kernels':>8s} {'min':>8s} {'median':>8s} {'error':>9s}"
    print(hdr)
    print("-" * len(hdr))
    for k in ("numba", "numpy"):
        print(f"{k:>8s} {res[k][0]:8.3f} {res[k][1]:8.3f} {err[k]:9.1e}")
    print(f"numpy / numba: {res['numpy'][0] / res['numba'][0]:.2f}x (min), "
          f"{res['numpy'][1] / res['numba'][1]:.2f}x (median)")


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
    res, err, _ = case_table()
    _ratio_rows("\n(c) case study II end to end (run_case_study(2)), wall s; tip error "
                "before 8000 s vs rtol 1e-8", res, err)
    res, err, _ = sweep_table()
    _ratio_rows("\n(d) 100-frequency sweep, fig14_gust_ascent.toml (batched), wall s; tip "
                "error vs half step", res, err)
    print(f"(benchmark wall time {time.perf_counter() - t0:.0f} s; shared machine, "
          "timings noisy)")


if __name__ == "__main__":
    main()
