"""Lift models against the figures of a helium sphere in the ISA.

The reference figures (r = 30 m helium sphere, full at sea level) are quoted to the
nearest kN and the altitudes to 10 m, computed with standard gravity 9.80665 m/s^2, so
the tolerances are half a unit of the last quoted digit: 0.5 kN and 5 m.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from tetherdyn.atmosphere import ConstantAtmosphere, StandardAtmosphere
from tetherdyn.errors import InputError
from tetherdyn.lift import (
    ConstantVolumeLift,
    FixedLift,
    PressureHeightLift,
    VentedLift,
    ceiling_altitude,
    check_pressure_height,
    gas_density,
    gross_lift,
    net_lift,
    sphere_volume,
)

G0 = 9.80665
ISA = StandardAtmosphere()
VOL = sphere_volume(30.0)


def test_gas_mass_full_at_sea_level():
    cv = ConstantVolumeLift.filled_at(VOL, 0.0, ISA)
    assert cv.gas_mass_kg == pytest.approx(19.1e3, abs=50.0)       # quoted 19.1 t


@pytest.mark.parametrize("z, kept, vented", [(0.0, 1171.0, 1171.0), (9000.0, 330.0, 446.0),
                                             (12000.0, 158.0, 298.0)])
def test_gross_lift_figures(z, kept, vented):
    cv = ConstantVolumeLift.filled_at(VOL, 0.0, ISA)
    assert gross_lift(cv, z, ISA, G0) / 1e3 == pytest.approx(kept, abs=0.5)
    assert gross_lift(VentedLift(VOL), z, ISA, G0) / 1e3 == pytest.approx(vented, abs=0.5)


def test_paper_buoyancy_available_only_below():
    cv = ConstantVolumeLift.filled_at(VOL, 0.0, ISA)
    z_kept = ceiling_altitude(cv, 0.0, ISA, G0, load_n=500e3)
    z_vent = ceiling_altitude(VentedLift(VOL), 0.0, ISA, G0, load_n=500e3)
    assert z_kept == pytest.approx(6560.0, abs=5.0)
    assert z_vent == pytest.approx(8040.0, abs=5.0)


def test_fixed_lift_is_constant_and_never_runs_out():
    lift = FixedLift(500e3)
    B, m = lift.state(np.array([0.0, 5e3]), ISA, 9.81)
    np.testing.assert_array_equal(B, 500e3)
    np.testing.assert_array_equal(m, 0.0)
    assert net_lift(lift, 15000.0, 0.0, ISA) == pytest.approx(500e3 - 15000 * 9.81)
    assert ceiling_altitude(lift, 15000.0, ISA) == float("inf")


def test_pressure_height_lift_constant_below_then_vented():
    ph = PressureHeightLift(VOL, 3000.0)
    below = gross_lift(ph, np.array([0.0, 1500.0, 3000.0]), ISA)
    np.testing.assert_allclose(below, below[0], rtol=1e-12)
    above = np.array([4000.0, 8000.0])
    np.testing.assert_allclose(gross_lift(ph, above, ISA), gross_lift(VentedLift(VOL),
                                                                      above, ISA))
    with pytest.warns(UserWarning, match="above the pressure height"):
        assert check_pressure_height(ph, 5000.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not check_pressure_height(ph, 2000.0)
        assert not check_pressure_height(VentedLift(VOL), 20000.0)


def test_vented_gas_density_ideal_gas():
    rho = gas_density(ConstantAtmosphere(), 0.0, "helium")
    assert rho == pytest.approx(101325 * 4.002602e-3 / (8.314462618 * 288.15), rel=1e-12)


@pytest.mark.parametrize("make", [lambda: FixedLift(-1.0), lambda: VentedLift(-5.0),
                                  lambda: VentedLift(1.0, gas="argon"),
                                  lambda: VentedLift(1.0, gas=0.04),
                                  lambda: ConstantVolumeLift(1.0, 0.0)])
def test_bad_input_one_line(make):
    with pytest.raises(InputError) as err:
        make()
    assert "\n" not in str(err.value)
