"""Nonlinear statics: FE against the continuum solver and the elastic catenary.

Tolerances come from theory: the continuum shooting integrates to rtol 1e-12, so it
matches the closed form to 1e-9; FE positions converge at second order in h; the FE
winch reaction is exact for linear elements (global balance), so the winch angle and
tension agree with the closed form to the Newton tolerance; the touchdown length is
exactly (F_b - m g)/(rhoA g) for fixed lift without tether drag in any wind.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from tetherdyn import aerodynamics, exact, table1
from tetherdyn.aerodynamics import ConstantDrag, MorrisonDrag, sphere_drag, tether_drag
from tetherdyn.atmosphere import StandardAtmosphere
from tetherdyn.errors import InputError
from tetherdyn.statics import (
    StaticsProblem,
    internal_force,
    payout_state,
    solve_continuum,
    solve_equilibrium,
)
from tetherdyn.tethermodel import Aerostat, HorizontalWind, TetherLine
from tetherdyn.wind import RepresentativeProfile

S = table1()
W = S.tether_mass_per_length * S.gravity
EA = 5e7


def _slope(h, err):
    return np.polyfit(np.log(h), np.log(err), 1)[0]


def test_zero_wind_vertical_tension_and_stretch():
    p = StaticsProblem.from_system(S, axial_stiffness_n=EA)
    L = 6000.0
    e = solve_equilibrium(p, L, mesh=12)
    F = S.net_lift
    np.testing.assert_allclose(e.position_m[:, :2], 0.0, atol=1e-9)
    s_mid = L - 0.5 * (e.sigma_m[:-1] + e.sigma_m[1:])          # height label, unstretched
    np.testing.assert_allclose(e.tension_n, F - W * (L - s_mid), rtol=1e-9)
    assert e.vertical_winch_n == pytest.approx(F - W * L, rel=1e-9)
    c = exact.elastic_catenary(L, W, 0.0, F, EA)
    assert e.altitude_m == pytest.approx(c["z_top_m"], rel=1e-12)
    assert e.winch_angle_deg == pytest.approx(0.0, abs=1e-9)


def _uniform_problem(speed=10.0, ea=EA):
    return StaticsProblem.from_system(S, axial_stiffness_n=ea,
                                      wind=HorizontalWind.uniform(speed, 270.0))


def test_continuum_matches_elastic_catenary_and_fe_converges_at_order_2():
    p = _uniform_problem()
    L = 8000.0
    n_ref = 64
    sig = L * (1.0 - np.linspace(0.0, 1.0, n_ref + 1))
    cont = solve_continuum(p, L, sigma_m=sig)
    top = cont.aerostat_force_n
    c = exact.elastic_catenary(L, W, math.hypot(top[0], top[1]), top[2], EA, sigma_m=sig)
    np.testing.assert_allclose(cont.position_m[:, 0], c["x_m"], rtol=0, atol=1e-9 * L)
    np.testing.assert_allclose(cont.position_m[:, 2], c["z_m"], rtol=0, atol=1e-9 * L)
    assert cont.winch_angle_deg == pytest.approx(c["winch_angle_deg"], rel=1e-9)
    assert cont.winch_tension_n == pytest.approx(c["winch_tension_n"], rel=1e-9)
    errs, hs = [], []
    for n in (8, 16, 32, 64):
        fe = solve_equilibrium(p, L, mesh=n)
        idx = np.arange(0, n_ref + 1, n_ref // n)
        errs.append(np.max(np.abs(fe.position_m - cont.position_m[idx])))
        hs.append(1.0 / n)
        # reaction at the winch: exact for linear elements
        assert fe.winch_angle_deg == pytest.approx(c["winch_angle_deg"], rel=1e-9)
        assert fe.winch_tension_n == pytest.approx(c["winch_tension_n"], rel=1e-9)
    assert _slope(hs, errs) == pytest.approx(2.0, abs=0.1)


def test_tether_drag_and_sheared_wind_converge_to_continuum_at_order_2():
    wind = HorizontalWind(RepresentativeProfile(), 250.0).scaled(0.5)
    p = StaticsProblem.from_system(S, axial_stiffness_n=EA, diameter_m=0.03, wind=wind,
                                   atmosphere=StandardAtmosphere())
    L = 8000.0
    n_ref = 320
    cont = solve_continuum(p, L, sigma_m=L * (1.0 - np.linspace(0.0, 1.0, n_ref + 1)))
    errs, hs = [], []
    for n in (20, 40, 80, 320):
        fe = solve_equilibrium(p, L, mesh=n)
        idx = np.arange(0, n_ref + 1, n_ref // n)
        errs.append(np.max(np.abs(fe.position_m - cont.position_m[idx])))
        hs.append(1.0 / n)
    assert _slope(hs, errs) == pytest.approx(2.0, abs=0.1)
    assert errs[-1] / L < 1e-6                      # stated: 320 elements, 1e-6 of L
    assert fe.winch_tension_n == pytest.approx(cont.winch_tension_n, rel=1e-6)


def test_inextensible_limit_first_order_in_compliance():
    L = 7000.0
    ref = solve_equilibrium(_uniform_problem(ea=math.inf), L, mesh=16)
    eas = np.array([1e7, 1e8, 1e9])
    d = [np.max(np.abs(solve_equilibrium(_uniform_problem(ea=ea), L, mesh=16).position_m
                       - ref.position_m)) for ea in eas]
    assert _slope(1.0 / eas, d) == pytest.approx(1.0, abs=0.02)


@pytest.mark.parametrize("speed, n", [(0.0, 7), (5.0, 20), (15.0, 9)])
def test_touchdown_length_in_any_wind_and_mesh(speed, n):
    p = _uniform_problem(speed, ea=math.inf) if speed else StaticsProblem.from_system(S)
    L_star = S.net_lift / W
    e = solve_equilibrium(p, 1.2 * L_star, mesh=n)
    assert e.touchdown
    assert e.touchdown_length_m == pytest.approx(L_star, rel=1e-8)
    assert np.all(np.isfinite(e.position_m)) and np.all(np.isfinite(e.tension_n))
    assert e.position_m[:, 2].min() >= -1e-6 * L_star        # nothing below the ground
    before = solve_equilibrium(p, 0.9 * L_star, mesh=n)
    assert not before.touchdown and before.vertical_winch_n > 0


def test_steady_payout_effective_tension_vanishes_at_divergence_length():
    v = 20.0                               # large, so rhoA v^2 (1.5 kN) is visible
    tl = TetherLine(S.tether_mass_per_length)
    ae = Aerostat(S.aerostat_mass, S.radius, Aerostat.from_system(S).lift, ConstantDrag(0.0),
                  added_mass_coefficient=0.0)
    p = StaticsProblem(tl, ae, None, StaticsProblem.from_system(S).atmosphere, S.gravity)
    L_div = (S.net_lift - S.tether_mass_per_length * v * v) / W
    for L, sign in ((L_div - 20.0, 1.0), (L_div + 20.0, -1.0)):
        e = payout_state(p, L, v, mesh=10)
        assert sign * e.effective_winch_tension_n > 0
    e = payout_state(p, L_div, v, mesh=10)
    assert abs(e.effective_winch_tension_n) < 1e-6 * S.net_lift
    assert e.winch_tension_n == pytest.approx(S.tether_mass_per_length * v * v, rel=1e-6)


def test_internal_force_jacobian_blocks():
    rng = np.random.default_rng(0)
    nodes = np.linspace(0, 1, 5)
    r = np.column_stack([rng.normal(size=5), rng.normal(size=5), 1.1 * 10 * nodes])
    r[0] = 0
    F, K, T = internal_force(nodes, r, 10.0, 1e3)
    h = 1e-6
    # the assembled diagonal block of the last node is K of its element
    for c in range(3):
        rp, rm = r.copy(), r.copy()
        rp[-1, c] += h
        rm[-1, c] -= h
        col = (internal_force(nodes, rp, 10.0, 1e3)[0][-1]
               - internal_force(nodes, rm, 10.0, 1e3)[0][-1]) / (2 * h)
        np.testing.assert_allclose(col, K[-1][:, c], rtol=1e-6, atol=1e-6)


def test_dataset_labels():
    e = solve_equilibrium(_uniform_problem(), 3000.0, mesh=6)
    ds = e.to_dataset()
    assert ds.attrs["Conventions"] == "CF-1.10"
    for name in list(ds.data_vars) + ["sigma_m"]:
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"], name
    assert ds["position_m"].shape == (7, 3) and ds["tension_n"].shape == (6,)


def _warned() -> bool:
    """The clamp warning is issued once per process; it may have been issued already."""
    return aerodynamics._CLAMP_WARNED[0]


def test_aerodynamics_forms():
    w = np.array([[3.0, 0.0, 4.0]])
    t = np.array([[0.0, 0.0, 1.0]])
    f = tether_drag(1.2, w, t, 1.0, 0.1, 1.0, 0.0)
    np.testing.assert_allclose(f, [[0.5 * 1.2 * 0.1 * 9.0, 0.0, 0.0]])
    f = tether_drag(1.2, w, t, 2.0, 0.1, 0.0, 1.0)
    np.testing.assert_allclose(f, [[0.0, 0.0, 2 * 0.5 * 1.2 * math.pi * 0.1 * 16.0]])
    d = sphere_drag(1.2, 1.8e-5, 1.0, np.array([2.0, 0, 0]), ConstantDrag(0.5))
    np.testing.assert_allclose(d, [0.5 * 1.2 * 0.5 * math.pi * 4.0, 0, 0])
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        cd = MorrisonDrag().coefficient(np.array([1e3, 4e7]))
    assert cd[1] == pytest.approx(MorrisonDrag().coefficient(1e6))
    assert 0.3 < cd[0] < 0.6                          # sphere, subcritical
    assert any("beyond the Morrison" in str(x.message) for x in rec) or _warned()


@pytest.mark.parametrize("kwargs", [{"axial_stiffness_n": -1.0}, {"diameter_m": -0.01},
                                    {"normal_drag_coefficient": -1.0},
                                    {"axial_stiffness_n": float("nan")}])
def test_bad_tether_input_one_line(kwargs):
    with pytest.raises(InputError) as err:
        TetherLine(3.75, **kwargs)
    assert "\n" not in str(err.value)


def test_wind_table_without_directions(tmp_path):
    path = tmp_path / "w.csv"
    path.write_text("altitude_m,speed_m_s\n0,5\n1000,8\n")
    with pytest.raises(InputError, match="direction") as err:
        HorizontalWind.from_csv(path)
    assert "\n" not in str(err.value)
    w = HorizontalWind.from_csv(path, require_direction=False)
    np.testing.assert_allclose(w.velocity(500.0)[2], 0.0)
    path.write_text("altitude_m,speed_m_s,direction_deg\n0,5,270\n1000,8,180\n")
    w = HorizontalWind.from_csv(path)
    np.testing.assert_allclose(w.velocity(0.0), [5.0, 0.0, 0.0], atol=1e-12)   # westerly
    np.testing.assert_allclose(w.velocity(1000.0), [0.0, 8.0, 0.0], atol=1e-12)  # southerly
