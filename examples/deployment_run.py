"""A deployment run and its labelled dataset.

The Table 1 aerostat (rhoA 3.75 kg/m, m 15 t, F_b 500 kN, r 30 m) goes up from 1 m to
2 km at 1.2 m/s with 60 s ramps, its tether in 20 linear elements, starting from the
first mode with 1 cm at the aerostat. The run is written as ``ascent.nc`` (CF-1.10),
whose ``time`` is in seconds. About two seconds.

Run: python examples/deployment_run.py
"""

import tetherdyn as td

system = td.table1()                                  # the paper's Table 1, SI
ascent = td.start_cruise_stop(system, rate_m_s=1.2, ramp_time_s=60.0,      # m/s, s
                              initial_length_m=1.0, target_length_m=2000.0)  # m
tether = td.Tether(ascent, mesh=20)                   # the model: 20 linear elements
y0, v0 = td.initial.mode(tether, tip_amplitude_m=0.01)  # first mode, 1 cm at the top
sol = td.simulate(tether, y0, v0)                     # adaptive gauss4 by default
print(f"status {sol.status}: {sol.nsteps} steps, final length {sol.length_m[-1]:.1f} m")
print(f"max |tip deflection| {abs(sol.tip_deflection_m).max():.4f} m")

ds = td.to_dataset(sol)                               # xarray.Dataset, SI and nondimensional
at = ds.sel(time=600.0, method="nearest")             # time is indexed in seconds
print(f"at t = {float(at.time):.1f} s: length {float(at.length_m):.1f} m, "
      f"tip {float(at.tip_deflection_m):.4f} m, tbar = {float(at.tbar):.4g}")
print(f"units: {ds.tip_deflection_m.attrs['units']}, Conventions {ds.attrs['Conventions']}")
td.write_netcdf(ds, "ascent.nc")                      # reopen with xarray.open_dataset

# Expected output (tests/test_examples.py checks every number to its printed digits
# plus 0.1 %):
# status 0: 1325 steps, final length 2000.0 m
# max |tip deflection| 0.0658 m
# at t = 600.1 s: length 685.1 m, tip 0.0202 m, tbar = 1.841e+05
# units: m, Conventions CF-1.10
