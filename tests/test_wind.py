"""Wind fields, aerodynamic models and the inclination monitor."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tetherdyn import deployment as dep
from tetherdyn.errors import InputError
from tetherdyn.integrate import simulate
from tetherdyn.model import Tether
from tetherdyn.system import table1
from tetherdyn.wind import (
    AeroModel,
    RepresentativeProfile,
    SumWind,
    TableProfile,
    UniformGust,
    UniformWind,
    aero_model,
    default_table,
    inclination,
    monitor_inclination,
    tip_force,
    tip_load,
)

S = table1()


# ------------------------------------------------------------------------- fields
def test_representative_profile_statistics_and_shear():
    p = RepresentativeProfile()
    # documented properties: ~20 m/s at 6 km, jet maximum at 11 km
    assert p.speed(6000.0, 0.0) == pytest.approx(20.0, abs=0.1)
    assert p.speed(11000.0, 0.0) == pytest.approx(35.0)
    assert p.altitude_derivative(11000.0, 0.0) == pytest.approx(0.0, abs=1e-15)
    # shear against a central difference: error h^2/6 max|u'''| ~ h^2 * 30 * 12 / w^3 / 6
    z = np.linspace(0.0, 20000.0, 41)
    h = 1.0
    fd = (p.speed(z + h, 0.0) - p.speed(z - h, 0.0)) / (2 * h)
    bound = h**2 / 6 * 30.0 * 12.0 / 6000.0**3
    assert np.max(np.abs(p.altitude_derivative(z, 0.0) - fd)) <= bound
    assert np.all(p.time_derivative(z, 3.0) == 0.0)
    assert p.speed(z[:, None], np.zeros((1, 3))).shape == (41, 3)


def test_default_table_matches_analytic_profile_within_interpolation_error():
    p = RepresentativeProfile()
    lin = default_table(interpolation="linear")
    z = np.linspace(0.0, 20000.0, 997)
    # linear interpolation error <= h^2/8 max|u''| (max|u''| <= 60/w^2) plus rounding 0.005
    h = 250.0
    bound = h**2 / 8 * 60.0 / 6000.0**2 + 0.005 + 1e-12
    assert np.max(np.abs(lin.speed(z, 0.0) - p.speed(z, 0.0))) <= bound
    smooth = default_table()
    assert np.max(np.abs(smooth.speed(z, 0.0) - p.speed(z, 0.0))) <= bound
    # the shear of the smooth table is continuous and close to the analytic shear
    assert np.max(np.abs(smooth.altitude_derivative(z, 0.0) - p.altitude_derivative(z, 0.0))) \
        < 0.05 * np.max(np.abs(p.altitude_derivative(z, 0.0)))


@pytest.mark.parametrize("interp", ["linear", "pchip"])
def test_table_reproduces_piecewise_linear_data(interp):
    # pchip of a straight line is the line; linear interpolation is exact on it
    z = np.array([0.0, 1000.0, 3000.0, 7000.0])
    t = TableProfile(z, 2.0 + 0.003 * z, interpolation=interp)
    x = np.linspace(0.0, 7000.0, 50)
    np.testing.assert_allclose(t.speed(x, 0.0), 2.0 + 0.003 * x, rtol=1e-13)
    np.testing.assert_allclose(t.altitude_derivative(x, 0.0), 0.003, rtol=1e-12)


def test_linear_table_slopes_are_piecewise_constant():
    t = TableProfile([0.0, 100.0, 200.0], [0.0, 10.0, 5.0], interpolation="linear")
    np.testing.assert_allclose(t.altitude_derivative([50.0, 150.0, 200.0], 0.0),
                               [0.1, -0.05, -0.05])
    assert t.speed(150.0, 0.0) == pytest.approx(7.5)


def test_table_outside_range_raises_or_holds():
    t = TableProfile([0.0, 100.0], [1.0, 2.0])
    with pytest.raises(InputError, match="outside the table"):
        t.speed(150.0, 0.0)
    with pytest.raises(InputError, match="outside the table"):
        t.altitude_derivative(np.array([-1.0, 50.0]), 0.0)
    h = TableProfile([0.0, 100.0], [1.0, 2.0], extrapolate=True)
    assert h.speed(150.0, 0.0) == pytest.approx(2.0)
    assert h.altitude_derivative(150.0, 0.0) == 0.0


@pytest.mark.parametrize(
    "text, match",
    [
        ("altitude_m,speed_m_s\n0,1\n200,2\n100,3\n", "strictly increasing"),
        ("altitude_m,speed_m_s\n0,1\n100,nan\n200,3\n", "non-finite"),
        ("altitude_m,speed_m_s\n0,1\n100,\n200,3\n", "not numeric"),
        ("altitude_m,speed_m_s\n0,1\n0,2\n", "strictly increasing"),
        ("altitude,speed\n0,1\n100,2\n", "missing column"),
    ],
)
def test_bad_tables(tmp_path, text, match):
    p = tmp_path / "w.csv"
    p.write_text(text)
    with pytest.raises(InputError, match=match):
        TableProfile.from_csv(p)


def test_bad_interpolation_and_arrays():
    with pytest.raises(InputError, match="interpolation"):
        TableProfile([0.0, 1.0], [0.0, 1.0], interpolation="cubic")
    with pytest.raises(InputError, match="not finite"):
        TableProfile([0.0, 1.0], [0.0, np.nan])
    with pytest.raises(InputError, match="non-negative"):
        UniformGust(1.0, -1.0)


def test_gust_columns_derivative_and_nondimensional_reading():
    w = np.array([0.5, 1.0, 2.0])
    g = UniformGust(3.0, w)
    assert g.columns == 3
    t = np.linspace(0.0, 10.0, 201)
    u = g.speed(100.0, t[:, None])
    assert u.shape == (201, 3)
    np.testing.assert_allclose(u, 3.0 * np.sin(t[:, None] * w))
    np.testing.assert_allclose(g.time_derivative(100.0, t[:, None]),
                               3.0 * w * np.cos(t[:, None] * w))
    # paper: u~ = u / c = 0.1 sin(w~ tbar)
    gn = UniformGust.nondimensional(S, 0.1, 0.0075)
    tb = 123.0
    u_nd = gn.speed(10.0, S.time_to_si(tb)) / S.wave_speed
    assert u_nd == pytest.approx(0.1 * math.sin(0.0075 * tb))


def test_sum_of_fields():
    p = RepresentativeProfile()
    g = UniformGust(2.0, np.array([0.1, 0.2]))
    s = p + g + UniformWind(1.0)
    assert isinstance(s, SumWind) and len(s.fields) == 3
    assert s.columns == 2 and not s.steady and not s.uniform
    z, t = 4000.0, 7.0
    np.testing.assert_allclose(s.speed(z, t), p.speed(z, t) + g.speed(z, t) + 1.0)
    np.testing.assert_allclose(s.altitude_derivative(z, t), p.altitude_derivative(z, t))
    np.testing.assert_allclose(s.time_derivative(z, t), g.time_derivative(z, t))
    with pytest.raises(InputError, match="columns"):
        g + UniformGust(1.0, np.array([1.0, 2.0, 3.0]))


# ------------------------------------------------------------------------- models
def test_unknown_model_and_negative_coefficients():
    with pytest.raises(InputError, match="unknown aerodynamic model"):
        aero_model("stokes")
    with pytest.raises(InputError, match="drag_coefficient"):
        aero_model("drag", drag_coefficient=-0.1)
    with pytest.raises(InputError, match="added_mass_coefficient"):
        AeroModel("paper", added_mass_coefficient=-1.0)
    with pytest.raises(TypeError):
        aero_model("paper", cd=0.3)  # unknown keyword


def test_inviscid_steady_uniform_wind_exerts_no_force():
    """d'Alembert: no force from a steady uniform inviscid flow, at rest or climbing."""
    m = aero_model("inviscid")
    f, c = tip_force(m, S, UniformWind(25.0), np.array([10.0, 5000.0]), np.array([0.0, 2.0]),
                     np.array([0.0, 100.0]))
    assert np.all(f == 0.0) and np.all(c == 0.0)


def test_inviscid_shear_force_follows_the_aerostat():
    """Steady sheared wind: only the added-mass term C_a m_f Ldot u_z acts."""
    m = aero_model("inviscid")
    p = RepresentativeProfile()
    z, v = 3000.0, 1.2
    f, _ = tip_force(m, S, p, z, v, 0.0)
    assert f == pytest.approx(0.5 * S.displaced_air_mass * v * p.altitude_derivative(z, 0.0))


def test_paper_steady_force_is_mf_u_uz():
    m = aero_model("paper")
    p = RepresentativeProfile()
    z = np.array([100.0, 3000.0, 6000.0, 15000.0])
    f, c = tip_force(m, S, p, z, 1.2, 0.0)
    mf = S.displaced_air_mass
    np.testing.assert_allclose(f, mf * p.speed(z, 0) * p.altitude_derivative(z, 0), rtol=1e-14)
    assert np.all(c == 0.0)
    # with a viscosity, the Stokes law 6 pi mu r (u - V) adds force and damping
    mu = 1.8e-5
    fv, cv = tip_force(aero_model("paper", viscosity=mu), S, p, z, 1.2, 0.0)
    np.testing.assert_allclose(cv, 6 * math.pi * mu * S.radius)
    np.testing.assert_allclose(fv - f, 6 * math.pi * mu * S.radius * p.speed(z, 0), rtol=0,
                               atol=1e-14 * np.max(np.abs(f)))


def test_paper_and_inviscid_gust_force():
    """Uniform gust: both give (1 + C_a) m_f u_t (Froude-Krylov plus added mass)."""
    g = UniformGust(3.0, 0.2)
    for name in ("paper", "inviscid"):
        f, _ = tip_force(aero_model(name), S, g, 500.0, 1.0, 2.0)
        assert f == pytest.approx(1.5 * S.displaced_air_mass * 3.0 * 0.2 * math.cos(0.4))


@pytest.mark.parametrize("u", [18.0, -7.0])
def test_quadratic_drag_steady_force_and_linearisation(u):
    cd = 0.35
    m = aero_model("drag", drag_coefficient=cd)
    f, c = tip_force(m, S, UniformWind(u), 2000.0, 1.2, 0.0)
    area = math.pi * S.radius**2
    assert f == pytest.approx(0.5 * S.air_density * cd * area * u * abs(u), rel=1e-14)

    # damping = -dF/dV at V = 0 of the exact law -(1/2) rho C_D A |V - u| (V - u)
    def exact(V):
        return -0.5 * S.air_density * cd * area * abs(V - u) * (V - u)

    dv = 1e-3
    assert c == pytest.approx(-(exact(dv) - exact(-dv)) / (2 * dv), rel=1e-9)


def test_tip_load_is_the_tip_force():
    """The SI tip load is the tip force, and reaches the model as its nondimensional
    form (force / F, added mass / (rhoA L0), damping through the system's conversion)."""
    s = table1()
    d = dep.constant_rate(s, 1.2, 3000.0)
    wind = RepresentativeProfile() + UniformGust(2.0, np.array([0.05, 0.1]))
    m = aero_model("paper", viscosity=1e-3)
    load = tip_load(m, wind, d)
    tb = s.time_to_nondim(1000.0)
    L, v, _ = d.state_si(1000.0)
    f, c = tip_force(m, s, wind, L, v, 1000.0)
    np.testing.assert_allclose(load.force_n(1000.0), f, rtol=1e-12)
    assert load.force_n(1000.0).shape == (2,)
    assert load.added_mass_kg == pytest.approx(0.5 * s.displaced_air_mass)
    assert load.damping_n_s_m == pytest.approx(c[0])
    model = Tether(d, 4, load=load)
    np.testing.assert_allclose(model.tip_force_nondim(tb, 2) * s.net_lift, f, rtol=1e-12)
    assert model.tip_force_nondim(tb, 2).shape == (2,)
    assert model.tip_added_mass_nondim * s.tether_mass_per_length * s.reference_length == \
        pytest.approx(0.5 * s.displaced_air_mass)
    assert model.tip_damping_nondim(tb) == pytest.approx(s.damping_to_nondim(c[0]))
    # drag: damping follows |u| at the aerostat, single column only
    ld = tip_load(aero_model("drag"), RepresentativeProfile(), d)
    _, cd = tip_force(aero_model("drag"), s, RepresentativeProfile(), L, v, 1000.0)
    assert ld.damping_n_s_m(1000.0) == pytest.approx(cd)
    assert Tether(d, 4, load=ld).tip_damping_nondim(tb) == \
        pytest.approx(s.damping_to_nondim(cd))
    with pytest.raises(InputError, match="columns"):
        tip_load(aero_model("drag"), wind, d)


def test_inviscid_uniform_wind_leaves_the_tether_at_rest():
    s = table1()
    d = dep.hold(s, s.time_to_si(200.0), length_m=5.0)
    load = tip_load(aero_model("inviscid"), UniformWind(20.0), d)
    sol = simulate(Tether(d, 8, load=load), np.zeros(8))
    assert np.all(sol.q_nondim == 0.0)


# ------------------------------------------------------------------------ monitor
def test_inclination_of_a_straight_tether():
    nodes = np.linspace(0.0, 1.0, 6) ** 1.5          # non-uniform on purpose
    z = nodes[1:]
    ell = np.array([2.0, 4.0])
    a = 0.3
    q = a * np.outer(ell, z)                          # y = a x  ->  eta = a l z
    th = inclination(q, nodes, ell)
    np.testing.assert_allclose(th, math.atan(a), rtol=1e-13)


def test_monitor_warns_beyond_limit():
    s = table1()
    d = dep.hold(s, s.time_to_si(50.0), length_m=10.0)
    n = 5
    q0 = np.linspace(0.2, 1.0, n) * 0.5               # slope 0.05 -> 2.86 deg
    sol = simulate(Tether(d, n), s.length_to_si(q0))
    rep = monitor_inclination(sol, limit_deg=5.0)
    assert not rep.exceeded and rep.warning is None
    assert rep.peak_deg >= math.degrees(math.atan(0.05)) * (1 - 1e-9)
    rep2 = monitor_inclination(sol, limit_deg=2.0)
    assert rep2.exceeded and "small-angle" in rep2.warning
    assert rep2.first_time_s == pytest.approx(0.0)
    with pytest.raises(InputError):
        monitor_inclination(sol, limit_deg=-1.0)
