"""Wind benchmarks: a batched resonance sweep against one-by-one runs, and case study II.

1. Sweep of 100 gust frequencies over the ascent of paper Fig. 14 (50 elements): all
   frequencies as columns of one integration against the same frequencies integrated one
   after another, in the same process, with the same fixed step. Accuracy: the batched
   columns against the one-by-one runs (they should agree to round-off), and the
   step-doubling estimate of the time-discretisation error of the tip response
   (``|q_dt - q_dt/2| * 16/15`` for the 4th-order scheme; a subset of 10 frequencies).
2. Case study II end to end (forced response plus eigenvalue history and critical
   times), with the accuracy of the run against a tight-tolerance reference before t*.

Goals: batched at least 10x faster than one by one; case study II under 2 s.
"""

from __future__ import annotations

import time

import numpy as np

from tetherdyn.casestudy import case_study_path, run_case_study
from tetherdyn.model import Tether
from tetherdyn.scenario import load_scenario, sweep_from_scenario
from tetherdyn.sweep import frequency_sweep


def _sweep_bench() -> None:
    sc = load_scenario(case_study_path(1).parent / "fig14_gust_ascent.toml")
    t = time.perf_counter()
    batched = sweep_from_scenario(sc, batched=True)
    t_b = time.perf_counter() - t
    t = time.perf_counter()
    single = sweep_from_scenario(sc, batched=False)
    t_s = time.perf_counter() - t
    scale = np.max(np.abs(batched.tip_nondim))
    diff = np.max(np.abs(batched.tip_nondim - single.tip_nondim)) / scale
    # step-doubling error estimate on 10 of the frequencies
    s = batched.deployment.system
    w = s.frequency_to_si(batched.frequencies_nondim[::10])
    dt = batched.info["step"]                        # nondimensional
    tether = Tether(batched.deployment, mesh=50)
    kw = dict(amplitude_m_s=float(batched.amplitude_m_s), modes=1, eigen_points=2,
              output_points=batched.t_nondim.size)
    a = frequency_sweep(tether, w, step_s=s.time_to_si(dt), **kw)
    b = frequency_sweep(tether, w, step_s=s.time_to_si(dt / 2), **kw)
    err = np.max(np.abs(a.tip_nondim - b.tip_nondim)) * 16 / 15 / np.max(np.abs(b.tip_nondim))
    k = batched.frequencies_nondim.size
    print(f"sweep of {k} gust frequencies, Fig. 14 ascent, 50 elements, fixed step "
          f"{dt:.3g} (tbar), {batched.t_nondim.size} output times")
    print(f"{'run':<28}{'wall [s]':>10}{'ratio':>8}  accuracy")
    print(f"{'one by one (baseline)':<28}{t_s:>10.2f}{1.0:>8.2f}  "
          f"time-step error ~ {err:.1e} (relative, step doubling)")
    print(f"{'batched columns':<28}{t_b:>10.2f}{t_s / t_b:>8.1f}  "
          f"max |batched - one by one| / max|tip| = {diff:.1e}")
    print(f"goal: ratio >= 10 -> {'met' if t_s / t_b >= 10 else 'NOT met'}")


def _case_bench() -> None:
    # warm-up (imports, first-call costs) outside the timing
    run_case_study(load_scenario(case_study_path(2)).updated(
        {"mesh": {"elements": 8}, "integrator": {"rtol": 1e-3}}), eigen_points=4)
    rows = []
    ref = None
    for label, rtol in (("reference rtol 1e-8", 1e-8), ("scenario rtol 1e-5", 1e-5),
                        ("rtol 1e-4", 1e-4)):
        sc = load_scenario(case_study_path(2)).updated({"integrator": {"rtol": rtol}})
        t = time.perf_counter()
        cs = run_case_study(sc)
        wall = time.perf_counter() - t
        sol = cs.forced.solution
        tip = sol.tip_deflection_m[:, 0]
        before = sol.time_s < 8000.0
        if ref is None:
            ref = tip
        err = np.max(np.abs(tip[before] - ref[before])) / np.max(np.abs(ref[before]))
        rows.append((label, wall, sol.nsteps, err, cs.critical.time_s, cs.simulated_onset_s))
    base = rows[0][1]
    print("\ncase study II end to end (40 elements: forced response, 120-instant eigenvalue "
          "history, FE and continuum t*)")
    print(f"{'run':<24}{'wall [s]':>10}{'ratio':>8}{'steps':>8}  {'tip error < 8000 s':>20}"
          f"{'t* FE [s]':>11}{'E_P<0 [s]':>11}")
    for label, wall, nst, err, tc, on in rows:
        print(f"{label:<24}{wall:>10.2f}{base / wall:>8.2f}{nst:>8d}  {err:>20.1e}"
              f"{tc:>11.1f}{(on if on is not None else float('nan')):>11.1f}")
    print(f"goal: under 2 s -> scenario run {rows[1][1]:.2f} s "
          f"({'met' if rows[1][1] < 2 else 'NOT met'})")


def main() -> None:
    _case_bench()
    _sweep_bench()


if __name__ == "__main__":
    main()
