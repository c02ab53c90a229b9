"""The static equilibrium of the elastic tether in wind (:mod:`tetherdyn.statics`).

The Table 1 aerostat on 2 km of elastic tether (EA = 50 MN, 3 cm diameter for the
drag), first in calm air, then in a uniform 10 m/s westerly. In calm air the tether is
vertical and the winch carries the net lift less the tether's weight,
500 kN - 15 t g - 3.75 kg/m g 2000 m = 279.3 kN. The wind blows the aerostat
downwind and leans the tether. About two seconds.

Run: python examples/static_equilibrium.py
"""

from tetherdyn import table1
from tetherdyn.statics import StaticsProblem, solve_equilibrium
from tetherdyn.tethermodel import HorizontalWind

system = table1()
calm = StaticsProblem.from_system(system, axial_stiffness_n=5e7, diameter_m=0.03)  # N, m
windy = calm.with_wind(HorizontalWind.uniform(10.0))   # 10 m/s from 270 deg (towards +x)

for name, problem in (("calm", calm), ("10 m/s", windy)):
    e = solve_equilibrium(problem, 2000.0, mesh=40)    # 2000 m of unstretched tether
    print(f"{name}: altitude {e.altitude_m:.1f} m, blow-by {e.blow_by_m:.1f} m, "
          f"winch angle {e.winch_angle_deg:.2f} deg, tension {e.winch_tension_n / 1e3:.2f} kN")

ds = e.to_dataset()                                    # the windy state, labelled (SI)
print(f"largest tension {float(ds.max_tension_n) / 1e3:.2f} kN "
      f"({ds.max_tension_n.attrs['units']})")

# Expected output (tests/test_examples.py checks every number to its printed digits
# plus 0.1 %):
# calm: altitude 2012.6 m, blow-by 0.0 m, winch angle 0.00 deg, tension 279.28 kN
# 10 m/s: altitude 1999.3 m, blow-by 230.8 m, winch angle 7.83 deg, tension 281.41 kN
# largest tension 354.49 kN (N)
