"""Cost of the one-mode model and WKB against the finite elements (paper Fig. 2a case).

Lengthening of the Table 1 aerostat at vt = 5e-4 from l = 1 to l = 11, first mode, tip
amplitude 1e-3 L0. Baseline: the finite-element run (20 elements, default integrator,
rtol 1e-7). Accuracy: maximum relative difference of each envelope from the FE envelope
on the same output times.
"""

from __future__ import annotations

import numpy as np
from timing import best_of

from tetherdyn import initial, rom, table1
from tetherdyn.deployment import constant_rate
from tetherdyn.envelope import envelope
from tetherdyn.integrate import simulate
from tetherdyn.model import Tether


def main() -> None:
    s = table1()
    dep = constant_rate(s, s.rate_to_si(5e-4), s.time_to_si(20000.0))
    tether = Tether(dep, mesh=20)
    q0, v0 = initial.mode(tether, mode=1, tip_amplitude_m=1e-3)
    t = rom.output_times(dep)                        # nondimensional (paper section III)
    tip_q = float(s.length_to_nondim(q0[-1]))        # the one-mode model's initial state
    tip_v = float(v0[-1] / s.velocity_scale)

    t_fe, _, sol = best_of(lambda: simulate(tether, q0, v0, t_eval_s=s.time_to_si(t),
                                            rtol=1e-7, atol=1e-12, slope_limit_rad=None),
                           repeats=1)
    env_fe = envelope(t, sol.tip_nondim[:, 0])
    t_rom, _, one = best_of(lambda: rom.one_mode_response(dep, tip_q, tip_v, t_eval_nondim=t))
    t_wkb, _, w = best_of(lambda: rom.wkb(dep, t, amplitude=tip_q))
    t_env, _, env_rom = best_of(lambda: envelope(t, one.q))

    def err(a):
        r = np.abs(a / env_fe - 1)
        return float(np.nanmax(r))

    rows = [
        ("finite elements (20 el.)", t_fe, 0.0),
        ("one-mode model (DOP853)", t_rom, err(env_rom)),
        ("WKB leading order", t_wkb, err(w.envelope)),
        ("envelope extraction (peaks)", t_env, float("nan")),
    ]
    print(f"{t.size} output times, l from 1 to 11 at vt = 5e-4")
    print(f"{'computation':30s} {'time [s]':>10s} {'ratio':>10s} {'envelope err':>13s}")
    for name, sec, e in rows:
        print(f"{name:30s} {sec:10.4f} {sec / t_fe:10.4f} {e:13.3g}")


if __name__ == "__main__":
    main()
