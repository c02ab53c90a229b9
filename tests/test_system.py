"""System parameters: nondimensional groups, scales, conversions and refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tetherdyn import TABLE1, InputError, System, table1

G = 9.81


def test_table1_groups_computed_by_hand():
    s = table1()
    rho_a, m, fb, r = 3.75, 15000.0, 500e3, 30.0
    F = fb - m * G                                     # 352 850 N
    assert s.net_lift == pytest.approx(352850.0, rel=1e-15)
    assert s.Ft == pytest.approx(F / (rho_a * G * 1.0), rel=1e-15)
    assert s.mt == pytest.approx(4000.0, rel=1e-15)
    c = math.sqrt(F / rho_a)
    assert s.wave_speed == pytest.approx(c, rel=1e-15)
    # paper: ascent at 1.2 m/s is vt ~ 0.004
    vt = s.rate_to_nondim(1.2)
    assert vt == pytest.approx(1.2 / c, rel=1e-15)
    assert 0.0039 <= vt < 0.00395 and round(vt, 3) == 0.004
    assert s.zero_base_tension_length == pytest.approx(F / (rho_a * G), rel=1e-15)
    assert s.mft == pytest.approx(1.205 * 4 / 3 * math.pi * r**3 / rho_a, rel=1e-15)
    assert TABLE1 == s


def test_groups_scale_with_reference_length():
    s1 = table1(1.0)
    s2 = s1.with_reference_length(250.0)
    assert s2.Ft == pytest.approx(s1.Ft / 250.0, rel=1e-15)
    assert s2.mt == pytest.approx(s1.mt / 250.0, rel=1e-15)
    # physical quantities do not depend on L0
    for name in ("net_lift", "wave_speed", "zero_base_tension_length", "displaced_air_mass"):
        assert getattr(s2, name) == pytest.approx(getattr(s1, name), rel=1e-15)
    assert s2.time_scale == pytest.approx(250.0 / s1.wave_speed, rel=1e-15)
    assert s2.acceleration_scale == pytest.approx(s1.wave_speed**2 / 250.0, rel=1e-15)
    assert s2.energy_scale == pytest.approx(s1.net_lift * 250.0, rel=1e-15)
    assert s1.with_buoyancy(600e3).net_lift == pytest.approx(600e3 - 15000 * G, rel=1e-15)


@pytest.mark.parametrize("L0", [1.0, 37.5])
def test_conversions_round_trip(L0):
    s = table1(L0)
    x = np.array([0.0, 1.5, -2.0, 1e4])
    pairs = [
        (s.time_to_nondim, s.time_to_si),
        (s.length_to_nondim, s.length_to_si),
        (s.rate_to_nondim, s.rate_to_si),
        (s.acceleration_to_nondim, s.acceleration_to_si),
        (s.frequency_to_nondim, s.frequency_to_si),
    ]
    for to_nd, to_si in pairs:
        np.testing.assert_allclose(to_si(to_nd(x)), x, rtol=1e-15, atol=0)
        np.testing.assert_allclose(to_nd(to_si(x)), x, rtol=1e-15, atol=0)


def test_conversions_are_consistent_with_each_other():
    s = table1(12.0)
    # a length travelled at a rate for a time: L = v t in both unit systems
    v, t = 1.7, 300.0
    assert s.length_to_nondim(v * t) == pytest.approx(s.rate_to_nondim(v) * s.time_to_nondim(t))
    # a = v / t
    assert s.acceleration_to_nondim(v / t) == pytest.approx(
        s.rate_to_nondim(v) / s.time_to_nondim(t), rel=1e-14)
    # omega t is a phase in both systems
    assert s.frequency_to_nondim(0.3) * s.time_to_nondim(50.0) == pytest.approx(0.3 * 50.0)
    # energy: kinetic energy of the aerostat, (1/2) m v^2, nondim (1/2) mt vt^2
    m = s.aerostat_mass
    assert s.energy_to_si(0.5 * s.mt * s.rate_to_nondim(v) ** 2) == pytest.approx(
        0.5 * m * v**2, rel=1e-14)
    # a force F on the aerostat is 1; mass: aerostat's is mt
    assert s.force_to_nondim(s.net_lift) == pytest.approx(1.0)
    assert s.mass_to_nondim(m) == pytest.approx(s.mt, rel=1e-15)
    # damping: force c * (dy/dt) in N, nondim force = c_nd * d(eta)/d(tbar)
    c_si, ydot = 250.0, 0.8
    eta_dot = s.length_to_nondim(ydot) * s.time_scale
    assert s.damping_to_nondim(c_si) * eta_dot == pytest.approx(
        s.force_to_nondim(c_si * ydot), rel=1e-14)


def test_as_attrs_is_flat_and_labelled():
    d = table1().as_attrs()
    for key in ("tether_mass_per_length", "aerostat_mass", "buoyancy", "radius", "Ft", "mt",
                "net_lift", "wave_speed", "time_scale", "reference_length"):
        assert isinstance(d[key], float)


GOOD = dict(tether_mass_per_length=3.75, aerostat_mass=15000.0, buoyancy=500e3, radius=30.0)


@pytest.mark.parametrize("name", ["tether_mass_per_length", "aerostat_mass", "buoyancy",
                                  "radius", "gravity", "air_density", "reference_length"])
@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), "abc"])
def test_refuses_non_positive_or_non_finite(name, bad):
    with pytest.raises(InputError) as err:
        System(**{**GOOD, name: bad})
    msg = str(err.value)
    assert name in msg and "\n" not in msg


def test_refuses_buoyancy_not_exceeding_weight():
    for fb in (15000.0 * G, 100e3):
        with pytest.raises(InputError, match="net lift must be positive") as err:
            System(**{**GOOD, "buoyancy": fb})
        assert "\n" not in str(err.value)


def test_refuses_unknown_keywords_and_is_frozen():
    with pytest.raises(TypeError):
        System(**GOOD, mass=1.0)
    s = System(**GOOD)
    with pytest.raises(AttributeError):
        s.radius = 2.0
