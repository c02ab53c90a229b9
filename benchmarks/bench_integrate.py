"""Time integrators on the demo ascent: steps, wall time and accuracy; cost per step vs n.

Demo ascent: the Table 1 system from L0 = 1 m, smooth start-cruise-stop at 1.2 m/s
(60 s ramps) to 9000 m, 50 elements, first-mode initial state with 0.01 m at the
aerostat. Each scheme is compared with a refined run of the *same* discrete system
(consistent mass for the implicit schemes, lumped mass for the explicit baseline) on a
common output grid; the error is the relative L2 norm of the tip deflection.

Timings are the best of several repeats (the machine may be shared); the explicit
baseline, which runs for tens of seconds, is timed once.
"""

from __future__ import annotations

import time

import numpy as np
from timing import best_of

from tetherdyn import initial
from tetherdyn.deployment import start_cruise_stop
from tetherdyn.integrate import simulate
from tetherdyn.model import Tether
from tetherdyn.system import table1

TARGET = 1e-3        # relative L2 error of the tip deflection the runs are tuned to
N_OUT = 4001         # output grid


def _demo():
    s = table1(reference_length=1.0)
    d = start_cruise_stop(s, rate_m_s=1.2, ramp_time_s=60.0, target_length_m=9000.0)
    te = s.time_to_si(np.linspace(*d.horizon_nondim, N_OUT))     # output times [s]
    return s, d, te


def _err(sol, ref):
    return float(np.linalg.norm(sol.tip_nondim[:, 0] - ref) / np.linalg.norm(ref))


def _tune(run, values, ref):
    """First value (loosest first) whose run reaches TARGET.

    Returns ``(value, sol, err, wall)`` of that run (each candidate is timed once).
    """
    last = None
    for x in values:
        wall, _, sol = best_of(lambda x=x: run(x), 1)
        e = _err(sol, ref)
        last = (x, sol, e, wall)
        if e <= TARGET:
            return last
    return last


def demo_table() -> list[dict]:
    s, d, te = _demo()
    rows = []
    tc = Tether(d, mesh=50)                          # consistent mass: implicit schemes
    tl = Tether(d, mesh=50, lumped_mass=True)        # lumped mass: the explicit baseline
    cons = initial.mode(tc, mode=1, tip_amplitude_m=0.01)
    lump = initial.mode(tl, mode=1, tip_amplitude_m=0.01)
    ref_c = simulate(tc, *cons, rtol=1e-11, t_eval_s=te)
    ref_l = simulate(tl, *lump, rtol=1e-11, t_eval_s=te)
    chk = simulate(tc, *cons, rtol=3e-12, t_eval_s=te)
    ref_err = _err(chk, ref_c.tip_nondim[:, 0])

    def gauss(rtol):
        return simulate(tc, *cons, method="gauss4", rtol=rtol, t_eval_s=te)

    rtol, sol, e, _ = _tune(gauss, [3e-6, 2e-6, 1e-6, 5e-7, 2e-7], ref_c.tip_nondim[:, 0])
    wall, _, sol = best_of(lambda: gauss(rtol), 3)
    rows.append(dict(name=f"gauss4 adaptive rtol={rtol:g}", sol=sol, wall=wall, err=e))

    def newmark(rtol):
        return simulate(tc, *cons, method="newmark", rtol=rtol, t_eval_s=te)

    # (rtol = 1e-8 misses the target; each newmark run takes tens of seconds)
    rtol_n, soln, en, wall_n = _tune(newmark, [3e-9], ref_c.tip_nondim[:, 0])
    rows.append(dict(name=f"newmark adaptive rtol={rtol_n:g}", sol=soln, err=en, wall=wall_n))

    def central(cfl):
        return simulate(tl, *lump, method="central", cfl=cfl, t_eval_s=te)

    for cfl in (0.9, 0.5):      # the largest stable step first, then half of it
        wall_c, _, solc = best_of(lambda cfl=cfl: central(cfl), 1)
        ec = _err(solc, ref_l.tip_nondim[:, 0])
        rows.append(dict(name=f"central (explicit, CFL {cfl:g})", sol=solc, wall=wall_c,
                         err=ec, baseline=ec <= TARGET))
        if ec <= TARGET:
            break
    return rows, ref_err, ref_c


def per_step_table(ns=(50, 200, 800), nsteps=200) -> list[tuple]:
    """Cost of one fixed step on the demo ascent, best of 3 (no output, no events)."""
    s, d, _ = _demo()
    out = []
    for n in ns:
        tether = Tether(d, mesh=n, lumped_mass=True)
        q0, v0 = initial.mode(tether, mode=1, tip_amplitude_m=0.01)
        row = [n]
        for method in ("gauss4", "newmark", "central"):
            span = s.time_to_si(np.array([0.0, nsteps * 5e-4]))  # below the CFL step at n = 800

            def run(method=method, tether=tether, q0=q0, v0=v0, span=span):
                return simulate(tether, q0, v0, method=method, step_s=span[1] / nsteps,
                                t_span_s=span, t_eval_s=span[1:], slope_limit_rad=None)

            wall, _, sol = best_of(run, 3)
            row.append(wall / sol.nsolves * 1e6)
        out.append(tuple(row))
    return out


def main() -> None:
    t0 = time.perf_counter()
    rows, ref_err, ref = demo_table()
    print("Demo ascent: Table 1, L0 = 1 m, 1.2 m/s with 60 s ramps to 9000 m "
          f"({ref.time_s[-1]:.0f} s), 50 elements, mode 1, 0.01 m tip")
    print(f"reference: gauss4 rtol=1e-11, {ref.nsteps} steps; its own error "
          f"(vs rtol=3e-12) {ref_err:.1e}; error = relative L2 of the tip on {N_OUT} points")
    base = next((r for r in rows if r.get("baseline")), rows[-1])
    hdr = (f"{'scheme':34s} {'steps':>8s} {'rejected':>8s} {'solves':>8s} {'wall [s]':>9s} "
           f"{'error':>9s} {'steps/base':>10s} {'wall/base':>9s}")
    print(hdr)
    print("-" * len(hdr))
    for r in rows:
        sol = r["sol"]
        print(f"{r['name']:34s} {sol.nsteps:8d} {sol.nrejected:8d} {sol.nsolves:8d} "
              f"{r['wall']:9.3f} {r['err']:9.1e} {sol.nsteps / base['sol'].nsteps:10.4f} "
              f"{r['wall'] / base['wall']:9.4f}")
    g = rows[0]
    print(f"gauss4 vs explicit: {base['sol'].nsteps / g['sol'].nsteps:.0f}x fewer steps "
          f"({base['sol'].nsolves / g['sol'].nsolves:.0f}x fewer solves), "
          f"{base['wall'] / g['wall']:.0f}x less wall time; "
          f"{g['wall'] / g['sol'].nsolves * 1e6:.0f} us per solve")
    print("\nCost per step (fixed dt, best of 3) [us]; per-element cost in brackets")
    print(f"{'n':>5s} {'gauss4':>16s} {'newmark':>16s} {'central':>16s}")
    for n, *c in per_step_table():
        print(f"{n:5d} " + " ".join(f"{x:8.1f} ({x / n:5.2f})" for x in c))
    print(f"(benchmark wall time {time.perf_counter() - t0:.0f} s; shared machine, "
          "timings noisy)")


if __name__ == "__main__":
    main()
