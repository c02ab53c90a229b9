"""Nonlinear statics benchmarks: one FE equilibrium, and an operating envelope.

1. One finite-element equilibrium at 50 elements (Table 1 aerostat, EA = 50 MN, 30 mm
   tether with drag, ISA, representative profile at half strength, L = 8 km) against the
   continuum shooting solver on the same problem. Accuracy: the largest FE node-position
   error against the continuum, relative to L, and the winch-tension error.
   Goal < 20 ms.
2. A 20 x 50 envelope (uniform winds 0-30 m/s, lengths 0.5-12 km, 50 elements, no tether
   drag), with its accuracy at three grid points against the continuum solver and the
   ratio to the continuum solver's time (estimated from those points). Goal < 5 s.

Runs are paired (A B A B: FE, continuum) to share machine conditions; min and median of
the wall times are reported (each single run timed with the shared helper).
"""

from __future__ import annotations

import statistics

import numpy as np
from timing import best_of

from tetherdyn import table1
from tetherdyn.atmosphere import StandardAtmosphere
from tetherdyn.operating import operating_envelope
from tetherdyn.statics import StaticsProblem, solve_continuum, solve_equilibrium
from tetherdyn.tethermodel import HorizontalWind
from tetherdyn.wind import RepresentativeProfile

S = table1()


def _pairs(fa, fb, n: int):
    ta, tb, ra, rb = [], [], None, None
    for _ in range(n):
        t, _, ra = best_of(fa, 1)
        ta.append(t)
        t, _, rb = best_of(fb, 1)
        tb.append(t)
    return ta, tb, ra, rb


def _row(name, times, goal, accuracy):
    print(f"{name:<34} {min(times) * 1e3:>9.2f} {statistics.median(times) * 1e3:>9.2f} "
          f"{goal:>8} {accuracy}")


def main() -> None:
    wind = HorizontalWind(RepresentativeProfile(), 250.0).scaled(0.5)
    p = StaticsProblem.from_system(S, axial_stiffness_n=5e7, diameter_m=0.03, wind=wind,
                                   atmosphere=StandardAtmosphere())
    L, n = 8000.0, 50
    sig = L * (1.0 - np.linspace(0.0, 1.0, n + 1))
    ta, tb, fe, cont = _pairs(lambda: solve_equilibrium(p, L, mesh=n),
                              lambda: solve_continuum(p, L, sigma_m=sig), 5)
    err = np.max(np.abs(fe.position_m - cont.position_m)) / L
    terr = abs(fe.winch_tension_n / cont.winch_tension_n - 1.0)
    print(f"{'case':<34} {'min ms':>9} {'median ms':>9} {'goal':>8} accuracy")
    _row("FE equilibrium, 50 elements", ta, "20 ms",
         f"pos {err:.2e} L, T_b {terr:.1e} rel, {fe.iterations} Newton its")
    _row("continuum reference", tb, "-", f"ratio FE/continuum {min(ta) / min(tb):.3f}")

    q = StaticsProblem.from_system(S, axial_stiffness_n=5e7, working_load_n=4.2e5)
    U = np.linspace(0.0, 30.0, 20)
    Ls = np.linspace(500.0, 12000.0, 50)
    times = []
    for _ in range(3):
        t, _, ds = best_of(lambda: operating_envelope(q, U, Ls, mesh=50,
                                                      min_elevation_deg=20.0), 1)
        times.append(t)
    checks, tc = [], []
    for i, j in ((3, 10), (10, 30), (19, 20)):
        qi = q.with_wind(HorizontalWind.uniform(float(U[i])) if U[i] else None)
        t, _, c = best_of(lambda qi=qi, j=j: solve_continuum(qi, float(Ls[j])), 1)
        tc.append(t)
        checks.append(abs(float(ds["altitude_m"][i, j]) - c.altitude_m) / Ls[j])
    est = statistics.median(tc) * U.size * Ls.size
    _row("envelope 20 x 50, 50 elements", times, "5 s",
         f"altitude {max(checks):.1e} L (3 points); continuum would take ~{est:.0f} s, "
         f"ratio {min(times) / est:.3f}")


if __name__ == "__main__":
    main()
