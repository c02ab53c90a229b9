"""Standard atmosphere (ambiance, geometric altitude) and the constant atmosphere."""

from __future__ import annotations

import numpy as np
import pytest
from ambiance import Atmosphere
from ambiance.ambiance import CONST

from tetherdyn.atmosphere import (
    AIR_MOLAR_MASS,
    ISA_GAS_CONSTANT,
    MOLAR_GAS_CONSTANT,
    ConstantAtmosphere,
    StandardAtmosphere,
)
from tetherdyn.errors import InputError


def test_isa_reference_values_at_geometric_altitude():
    atm = StandardAtmosphere()
    # ICAO: 1.225 at sea level; 0.41351 at 10 km GEOMETRIC (0.41271 is 10 km geopotential)
    assert atm.density(0.0) == pytest.approx(1.225, abs=5e-6)
    assert atm.density(10000.0) == pytest.approx(0.41351, abs=5e-6)
    assert atm.temperature(0.0) == pytest.approx(288.15, abs=1e-9)
    assert atm.pressure(0.0) == pytest.approx(101325.0, rel=1e-9)


@pytest.mark.parametrize("name, attr", [("density", "density"), ("pressure", "pressure"),
                                        ("temperature", "temperature"),
                                        ("viscosity", "dynamic_viscosity")])
def test_interpolant_matches_ambiance_to_1e6(name, attr):
    rng = np.random.default_rng(3)
    z = np.concatenate([rng.uniform(-5000.0, 81000.0, 20000),
                        [-5000.0, 0.0, 11000.0, 11019.07, 20063.1, 32161.9, 47350.1,
                         81000.0]])
    ours = getattr(StandardAtmosphere(), name)(z)
    ref = np.asarray(getattr(Atmosphere(z), attr))
    assert np.max(np.abs(ours / ref - 1.0)) < 1e-6
    exact = getattr(StandardAtmosphere(exact=True), name)(z[:50])
    np.testing.assert_allclose(exact, ref[:50], rtol=1e-13)


def test_density_gradient_is_the_derivative():
    atm = StandardAtmosphere()
    z = np.linspace(100.0, 30000.0, 37)
    h = 0.01
    fd = (atm.density(z + h) - atm.density(z - h)) / (2 * h)
    np.testing.assert_allclose(atm.density_gradient(z), fd, rtol=1e-7)


def test_vectorised_shapes():
    atm = StandardAtmosphere()
    z = np.linspace(0, 9000, 12).reshape(3, 4)
    assert atm.density(z).shape == (3, 4)
    assert ConstantAtmosphere().density(z).shape == (3, 4)
    assert float(ConstantAtmosphere().density(5.0)) == 1.205


@pytest.mark.parametrize("z", [-5001.0, 81001.0, float("nan")])
def test_outside_range_is_refused_in_one_line(z):
    with pytest.raises(InputError) as err:
        StandardAtmosphere().density(np.array([0.0, z]))
    assert "\n" not in str(err.value)


def test_constant_atmosphere_validates():
    with pytest.raises(InputError, match="density_kg_m3 must be positive"):
        ConstantAtmosphere(density_kg_m3=-1.0)


def test_isa_gas_constant_is_ambiances():
    """The module keeps the ISA's specific gas constant so that importing it does not
    load ambiance; it must be ambiance's own value (and give air's molar mass)."""
    assert float(CONST.R) == ISA_GAS_CONSTANT
    assert AIR_MOLAR_MASS == MOLAR_GAS_CONSTANT / float(CONST.R)
    assert abs(AIR_MOLAR_MASS - 0.0289644) < 1e-6      # kg/mol, the ISA's air
