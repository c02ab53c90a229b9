"""The stability of an ascent: eigenvalues, the critical time, a deployment chart.

The Table 1 aerostat paid out at a constant 1.2 m/s from 1 m. The tether is stable
while the effective base tension ``P(0) - rhoA v^2`` is positive; past the critical
time ``t*`` the first eigenvalue becomes real and positive (divergence). The deployment
chart gives the largest safe elevation for several rates and buoyancies. About two
seconds.

Run: python examples/ascent_stability.py
"""

import numpy as np

import tetherdyn as td

system = td.table1()
ascent = td.constant_rate(system, 1.2, 9000.0, initial_length_m=1.0)   # m/s, s, m
tether = td.Tether(ascent, mesh=50)

# eigenvalues of the frozen system along the ascent (first three modes, 1/s)
h = td.eigenvalues(tether, np.linspace(0.0, 9000.0, 10), 3)
for t, L, lam, kind in zip(h.time_s[[1, 5, 9]], h.length_m[[1, 5, 9]],
                           h.eigenvalue_1_s[[1, 5, 9], 0], h.classification[[1, 5, 9]],
                           strict=True):
    print(f"t = {t:6.0f} s, L = {L:6.0f} m: lambda_1 = {lam.real:+.3e} "
          f"{lam.imag:+.4f}j 1/s ({kind})")

# the critical time: 50 finite elements, and the continuum (effective base tension = 0)
fe = td.critical_time(tether)
cont = td.continuum_critical_time(ascent)
print(f"critical time {fe.time_s:.1f} s at {fe.elevation_m:.1f} m ({fe.kind}, 50 elements)")
print(f"continuum     {cont.time_s:.1f} s at {cont.elevation_m:.1f} m")

# deployment chart: largest safe elevation [m] for each buoyancy and rate
chart = td.deployment_chart(system, [1.0, 10.0, 20.0], [400e3, 500e3], elements=50)
for fb in chart.buoyancy.values:
    row = chart.fe_elevation.sel(buoyancy=fb).values
    print(f"F_b = {fb / 1e3:.0f} kN: " + ", ".join(
        f"{v:.0f} m/s -> {z:.0f} m" for v, z in zip(chart.rate.values, row, strict=True)))

# Expected output (tests/test_examples.py checks every number to its printed digits
# plus 0.1 %):
# t =   1000 s, L =   1201 m: lambda_1 = -4.843e-05 +0.1288j 1/s (stable)
# t =   5000 s, L =   6001 m: lambda_1 = -4.150e-05 +0.0387j 1/s (stable)
# t =   9000 s, L =  10801 m: lambda_1 = +7.985e-01 +0.0000j 1/s (divergence)
# critical time 8072.8 s at 9688.3 m (divergence, 50 elements)
# continuum     7992.0 s at 9591.4 m
# F_b = 400 kN: 1 m/s -> 6943 m, 10 m/s -> 6933 m, 20 m/s -> 6902 m
# F_b = 500 kN: 1 m/s -> 9688 m, 10 m/s -> 9678 m, 20 m/s -> 9648 m
