"""The nonlinear tether on the full ascent: wall time of the compiled and NumPy paths,
and the accuracy against a tighter run.

Ascent: Table 1 (fixed lift 500 kN, m = 15 t, r = 30 m), 1 m -> 9000 m by a smooth
start-cruise-stop at 1.2 m/s (60 s ramps, 7559 s), the representative wind profile from
the west, the ISA atmosphere, a 30 mm tether (EA = 4.1e7 N, Morison drag), 50 uniform
elements, generalized-alpha (rho_inf = 0.9) at the scenario defaults rtol = atol = 1e-4.

Timings are paired (compiled, NumPy, compiled, NumPy, ...) so a load change on a shared
machine hits both; min and median of the wall time and of the process CPU time (less
sensitive to other processes) are printed. Times in seconds. The kernels are compiled
(or loaded from numba's cache) before the first timed run. Accuracy: the largest
distance between the aerostat positions of the run and of a run at rtol = atol = 1e-7,
on 2001 common output times, in metres and relative to the largest aerostat distance
from the winch; and the largest difference of the winch tension relative to its
largest value.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from tetherdyn.atmosphere import StandardAtmosphere
from tetherdyn.deployment import start_cruise_stop
from tetherdyn.nlintegrate import simulate_nonlinear
from tetherdyn.nonlinear import NonlinearTether
from tetherdyn.statics import StaticsProblem
from tetherdyn.system import table1
from tetherdyn.tethermodel import HorizontalWind
from tetherdyn.wind import RepresentativeProfile

ELEMENTS = 50
PAIRS = 3
TOL = 1e-4          # the scenario defaults ([model] rtol, atol_m)
TIGHT = 1e-7        # the reference run


def ascent(kernels: str, elements: int = ELEMENTS) -> NonlinearTether:
    """The benchmark's model with the chosen kernels."""
    s = table1(reference_length=1.0)
    dep = start_cruise_stop(s, rate_m_s=1.2, ramp_time_s=60.0, target_length_m=9000.0)
    wind = HorizontalWind(RepresentativeProfile(), 270.0)
    p = StaticsProblem.from_system(s, axial_stiffness_n=4.1e7, diameter_m=0.03, wind=wind,
                                   atmosphere=StandardAtmosphere())
    return NonlinearTether(p, dep, mesh=elements, kernels=kernels)


def _timed(model, tol, t_eval=None):
    t0, c0 = time.perf_counter(), time.process_time()
    sol = simulate_nonlinear(model, rtol=tol, atol=tol, t_eval_s=t_eval)
    return time.perf_counter() - t0, time.process_time() - c0, sol


def _errors(sol, ref):
    d = np.linalg.norm(sol.aerostat_position_m - ref.aerostat_position_m, axis=1)
    scale = float(np.max(np.linalg.norm(ref.aerostat_position_m, axis=1)))
    dt = np.abs(sol.winch_tension_n - ref.winch_tension_n)
    return (float(d.max()), float(d.max()) / scale,
            float(dt.max() / np.abs(ref.winch_tension_n).max()))


def main() -> None:
    models = {k: ascent(k) for k in ("numba", "numpy")}
    t0, t1 = models["numba"].horizon_s
    te = np.linspace(t0, t1, 2001)
    simulate_nonlinear(models["numba"], t_span_s=(t0, t0 + 20.0))     # compile / load cache
    times = {k: [] for k in models}
    cpu = {k: [] for k in models}
    sols = {}
    for _ in range(PAIRS):
        for k, m in models.items():
            w, c, sol = _timed(m, TOL, te)
            times[k].append(w)
            cpu[k].append(c)
            sols[k] = sol
    w_ref, _, ref = _timed(models["numba"], TIGHT, te)
    print(f"Nonlinear ascent 1 m -> 9000 m at 1.2 m/s, representative wind, ISA, {ELEMENTS} "
          f"elements, rtol = atol = {TOL:g} (machine shared: paired runs, {PAIRS} pairs)")
    print(f"{'kernels':8s} {'wall min':>9s} {'median':>7s} {'CPU min':>8s} {'median':>7s} "
          f"{'steps':>6s} {'rejected':>9s} {'Newton':>7s} {'top error [m]':>14s} "
          f"{'relative':>9s} {'winch T rel':>12s}")
    for k in models:
        s = sols[k]
        e_m, e_rel, e_t = _errors(s, ref)
        print(f"{k:8s} {min(times[k]):9.2f} {statistics.median(times[k]):7.2f} "
              f"{min(cpu[k]):8.2f} {statistics.median(cpu[k]):7.2f} "
              f"{s.nsteps:6d} {s.nrejected:9d} {s.nnewton:7d} {e_m:14.3g} {e_rel:9.2g} "
              f"{e_t:12.2g}")
    ratio = statistics.median(times["numpy"]) / statistics.median(times["numba"])
    rcpu = statistics.median(cpu["numpy"]) / statistics.median(cpu["numba"])
    print(f"NumPy / compiled (medians): wall {ratio:.2f}, CPU {rcpu:.2f}; reference run "
          f"(rtol {TIGHT:g}): {w_ref:.2f} s, {ref.nsteps} steps")
    print(f"final aerostat position (reference): x = {ref.aerostat_position_m[-1, 0]:.2f} m, "
          f"z = {ref.aerostat_position_m[-1, 2]:.2f} m")


if __name__ == "__main__":
    main()
