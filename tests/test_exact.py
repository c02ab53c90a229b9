"""Closed-form references (tetherdyn.exact) against independent computations.

References used here: direct products of scipy's Bessel functions (the characteristic
equation as derived), high-accuracy shooting of the mode ODE with an explicit Runge-Kutta
integrator (no Bessel functions at all), the uniform-tension string with an end mass
(``beta tan beta = l / mt``), the massless-tether limit, the free-tip and hanging-chain
limits, and orthogonality of the exact modes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import special
from scipy.integrate import quad, solve_ivp
from scipy.optimize import brentq

from tetherdyn import InputError, exact, table1
from tetherdyn.exact import (
    characteristic_function,
    continuum_frequencies,
    divergence_length,
    fe_divergence_length,
    mode_shape,
    natural_frequencies,
    static_deflection,
    static_deflection_nondim,
)

# (l, Ft, mt): light/heavy tethers, strong and weak tension variation, no end mass,
# a base tension close to zero.
CASES = [
    (2.0, 3.0, 0.5),
    (5.0, 50.0, 100.0),
    (1.0, 1.001, 1e-3),
    (3.0, 3.2, 0.0),
    (100.0, 9591.573, 4000.0),
    (8000.0, 9591.573, 4000.0),
]


def _tip_residual_by_shooting(omega, l, Ft, mt):
    """Tip condition ``-mt w^2 phi(1) + T(1) phi'(1)`` of the mode fixed at the base."""

    def rhs(z, y):  # y = (phi, T phi')
        return [y[1] / (1.0 / l - (1.0 - z) / Ft), -l * omega**2 * y[0]]

    sol = solve_ivp(rhs, (0.0, 1.0), [0.0, 1.0], method="DOP853", rtol=1e-12, atol=1e-14)
    phi, tphi = sol.y[:, -1]
    return -mt * omega**2 * phi + tphi


@pytest.mark.parametrize("l, Ft, mt", CASES)
def test_frequencies_satisfy_the_bessel_characteristic_equation(l, Ft, mt):
    w = continuum_frequencies(l, Ft, mt, 4)
    assert np.all(np.diff(w) > 0) and w[0] > 0
    k = w * math.sqrt(l) * Ft
    u1, u0 = 2 * k * math.sqrt(1 / l), 2 * k * math.sqrt(1 / l - 1 / Ft)
    j0, y0, j1, y1 = special.j0, special.y0, special.j1, special.y1
    d0 = j0(u1) * y0(u0) - y0(u1) * j0(u0)
    d1 = j1(u1) * y0(u0) - y1(u1) * j0(u0)
    char = mt * k * d0 + Ft * math.sqrt(l) * d1
    # scale of the two terms: products of Bessel functions ~ 2 / (pi sqrt(u0 u1)); the
    # direct products lose about u * eps to the phase, so allow that much
    scale = (mt * k + Ft * math.sqrt(l)) * 2 / (np.pi * np.sqrt(u0 * u1))
    assert np.all(np.abs(char) <= 1e-12 * scale * np.maximum(1.0, u1))


@pytest.mark.parametrize("l, Ft, mt", CASES[:4])
def test_frequencies_match_shooting(l, Ft, mt):
    w = continuum_frequencies(l, Ft, mt, 4)
    for wi in w:
        ws = brentq(_tip_residual_by_shooting, wi * (1 - 1e-4), wi * (1 + 1e-4),
                    args=(l, Ft, mt), xtol=1e-15)
        assert ws == pytest.approx(wi, rel=1e-10)


def test_no_root_missed_between_frequencies():
    """Count sign changes of the tip residual (shooting) on a fine grid."""
    l, Ft, mt = 2.0, 3.0, 0.5
    w = continuum_frequencies(l, Ft, mt, 5)
    grid = np.linspace(1e-3, w[-1] * 1.01, 150)
    r = np.array([_tip_residual_by_shooting(x, l, Ft, mt) for x in grid])
    assert np.count_nonzero(np.diff(np.sign(r))) == 5


def _uniform_tension_roots(ratio, n):
    """Roots ``beta`` of ``beta tan(beta) = ratio``, one in each ((k) pi, (k + 1/2) pi)."""
    f = lambda b: b * math.sin(b) - ratio * math.cos(b)  # noqa: E731
    return np.array([brentq(f, k * math.pi + 1e-14, (k + 0.5) * math.pi, xtol=1e-15)
                     for k in range(n)])


@pytest.mark.parametrize("l, mt", [(100.0, 4000.0), (2.0, 0.5), (1.0, 1e-4)])
def test_uniform_tension_limit(l, mt):
    beta = _uniform_tension_roots(l / mt, 3)
    assert continuum_frequencies(l, math.inf, mt, 3) * l == pytest.approx(beta, rel=1e-13)
    # the tension varies by a fraction l / Ft along the tether: first-order approach
    for Ft in (1e6 * l, 1e9 * l, 1e13 * l):
        w = continuum_frequencies(l, Ft, mt, 3) * l
        np.testing.assert_allclose(w, beta, rtol=2 * l / Ft + 1e-12)
    # and the first-order correction is really there (Bessel branch, not a shortcut)
    w = continuum_frequencies(l, 1e4 * l, mt, 3) * l
    assert np.all(np.abs(w / beta - 1) > 1e-7)


def test_massless_tether_limit():
    """l / mt -> 0: a spring (the tether, stiffness 1 / int dz/T) and the end mass."""
    Ft = 3.0
    for l, mt in [(1.0, 1e4), (2.0, 1e6), (1e-3, 1e18)]:
        compliance = Ft * math.log((1 / l) / (1 / l - 1 / Ft))     # int_0^1 dz / T
        w1 = continuum_frequencies(l, Ft, mt, 1)[0]
        assert w1 == pytest.approx(1 / math.sqrt(mt * compliance), rel=l / mt)
    # uniform tension: omega = sqrt(1 / (mt l)) (1 - l / (6 mt) + ...)
    l, mt = 1.0, 1e3
    w1 = continuum_frequencies(l, math.inf, mt, 1)[0]
    assert w1 == pytest.approx(math.sqrt(1 / (mt * l)) * (1 - l / (6 * mt)), rel=(l / mt) ** 2)


def test_free_tip_limit():
    """Tether much heavier than the end mass: fixed-free string, beta -> (k - 1/2) pi."""
    l = 1.0
    for mt in (1e-4, 1e-7):
        beta = continuum_frequencies(l, math.inf, mt, 3) * l
        np.testing.assert_allclose(beta, (np.arange(3) + 0.5) * np.pi, rtol=2 * mt / l)


def test_hanging_chain_limit():
    """No end mass, base tension -> 0: modes 2, 3, ... tend to a hanging chain's.

    With ``T(0) -> 0`` the base stops holding the tether: the first frequency falls to
    zero (divergence), and the next ones tend to ``j_{1,k} / (2 Ft)`` (``J1(2 omega Ft)
    = 0``, the zero-base-tension chain with a free top), both like ``1 / |ln T(0)|``.
    """
    Ft = 1.0
    j1 = special.jn_zeros(1, 2)
    errs, w1s, logs = [], [], []
    for eps in (1e-3, 1e-6, 1e-12):
        l = Ft * (1 - eps)                     # T(0) = 1/l - 1/Ft ~ eps
        w = continuum_frequencies(l, Ft, 0.0, 3)
        errs.append(np.abs(w[1:] * 2 * Ft / j1 - 1))
        w1s.append(w[0])
        logs.append(abs(math.log(eps)))
    errs = np.array(errs)
    assert np.all(np.diff(errs, axis=0) < 0) and np.all(np.diff(w1s) < 0)
    # logarithmic approach: error * |ln eps| roughly constant (within a factor 2)
    scaled = errs[:, 0] * np.array(logs)
    assert scaled.max() / scaled.min() < 2.0


@pytest.mark.parametrize("l, Ft, mt", [(2.0, 3.0, 0.5), (3.0, 3.2, 0.0), (1.0, math.inf, 0.3),
                                       (8000.0, 9591.573, 4000.0)])
def test_mode_shapes_satisfy_ode_bcs_and_orthogonality(l, Ft, mt):
    w = continuum_frequencies(l, Ft, mt, 3)

    def residuals(n_int, k):
        z = np.linspace(0.0, 1.0, n_int + 1)
        dz = z[1] - z[0]
        T = 1 / l - (1 - z) / Ft
        phi = mode_shape(z, l, Ft, mt, k)
        flux = 0.5 * (T[1:] + T[:-1]) * np.diff(phi) / dz
        ode = np.diff(flux) / dz + l * w[k - 1] ** 2 * phi[1:-1]   # (T phi')' + l w^2 phi
        dphi = (3 * phi[-1] - 4 * phi[-2] + phi[-3]) / (2 * dz)     # one-sided, O(dz^2)
        tip = dphi / l - mt * w[k - 1] ** 2 * phi[-1]               # (1/l) phi' = mt w^2 phi
        return phi, np.max(np.abs(ode)), abs(tip)

    for k in (1, 2, 3):
        phi, ode1, tip1 = residuals(1000, k)
        _, ode2, tip2 = residuals(2000, k)
        assert abs(phi[0]) < 1e-12 and phi[-1] == pytest.approx(1.0, rel=1e-13)
        # both residuals are pure O(dz^2) truncation: halving dz divides them by 4
        assert 3.6 < ode1 / ode2 < 4.4
        assert 3.6 < tip1 / tip2 < 4.4 or tip1 < 1e-12 * w[k - 1] ** 2
    # orthogonality in the mass inner product  l int phi_i phi_j + mt phi_i(1) phi_j(1),
    # integrated by 200-point Gauss-Legendre (the modes are smooth: exact to roundoff)
    x, wq = np.polynomial.legendre.leggauss(200)
    x, wq = 0.5 * (x + 1), 0.5 * wq
    modes = [mode_shape(x, l, Ft, mt, k) for k in (1, 2, 3)]
    for i in range(3):
        norm = l * np.sum(wq * modes[i] ** 2) + mt
        for j in range(i + 1, 3):
            assert abs(l * np.sum(wq * modes[i] * modes[j]) + mt) < 1e-10 * norm


def test_characteristic_function_branch_switch_is_continuous():
    """Modulus-phase form: direct Bessel below u = 30, Hankel's expansion above."""
    l, Ft, mt = 2.0, 3.0, 0.5
    # u1 = 2 omega Ft: the switch is at omega = 30 / (2 Ft)
    w_switch = 30.0 / (2 * Ft)
    g = characteristic_function(np.array([w_switch * (1 - 1e-12), w_switch * (1 + 1e-12)]),
                                l, Ft, mt)
    assert g[0] == pytest.approx(g[1], abs=1e-10)


def test_refusals():
    with pytest.raises(InputError, match="base tension"):
        continuum_frequencies(2.0, 2.0, 1.0)
    with pytest.raises(InputError, match="base tension"):
        continuum_frequencies(3.0, 2.0, 1.0)
    with pytest.raises(InputError, match="positive"):
        continuum_frequencies(-1.0, 2.0, 1.0)
    with pytest.raises(InputError):
        continuum_frequencies(1.0, float("nan"), 1.0)
    with pytest.raises(InputError, match="n_modes"):
        continuum_frequencies(1.0, 2.0, 1.0, 0)
    with pytest.raises(InputError, match="negative"):
        continuum_frequencies(1.0, 2.0, -1.0)
    with pytest.raises(InputError, match="zero-base-tension"):
        natural_frequencies(table1(), 10000.0)


def test_si_frequencies_and_tip_added_mass():
    s = table1()
    L = 2000.0
    w_si = natural_frequencies(s, L, 3)
    # independent of the reference length L0
    np.testing.assert_allclose(natural_frequencies(s.with_reference_length(250.0), L, 3),
                               w_si, rtol=1e-12)
    # added mass is the same as a heavier aerostat in the lateral equation
    heavier = continuum_frequencies(L, s.Ft, s.mt + s.mass_to_nondim(5000.0), 3)
    np.testing.assert_allclose(natural_frequencies(s, L, 3, tip_added_mass_kg=5000.0),
                               s.frequency_to_si(heavier), rtol=1e-12)
    # short tether, end mass dominates: omega ~ sqrt(P_tip / (m L)) in SI
    L = 50.0
    w1 = natural_frequencies(s, L, 1)[0]
    compliance = math.log(s.net_lift / (s.net_lift - s.tether_mass_per_length * s.gravity * L))
    k_spring = s.tether_mass_per_length * s.gravity / compliance    # N/m
    ratio = s.tether_mass_per_length * L / s.aerostat_mass
    assert w1 == pytest.approx(math.sqrt(k_spring / s.aerostat_mass), rel=ratio)


def test_static_deflection():
    s = table1()
    L, H = 6000.0, 2000.0
    x = np.linspace(0.0, L, 7)
    y = static_deflection(s, length_m=L, tip_force_n=H, x_m=x)
    rho_g = s.tether_mass_per_length * s.gravity
    P = s.net_lift - rho_g * (L - x)
    # horizontal balance P y' = H, y(0) = 0, integrated by quadrature
    for xi, yi in zip(x, y, strict=True):
        ref = quad(lambda t: H / (s.net_lift - rho_g * (L - t)), 0.0, xi, epsabs=0,
                   epsrel=1e-13)[0]
        assert yi == pytest.approx(ref, rel=1e-12, abs=1e-15)
    assert y[-1] == pytest.approx(H / rho_g * math.log(P[-1] / P[0]), rel=1e-13)
    # short tether: straight line at angle H / F
    assert static_deflection(s, 1.0, H, 1.0) == pytest.approx(H / s.net_lift, rel=1e-4)
    # nondimensional uniform-tension limit
    assert float(static_deflection_nondim(0.5, 2.0, math.inf, 0.1)) == pytest.approx(0.1)
    with pytest.raises(InputError, match="heights"):
        static_deflection(s, L, H, L + 1.0)
    with pytest.raises(InputError, match="zero-base-tension"):
        static_deflection(s, 9600.0, H, 0.0)


def test_divergence_lengths():
    s = table1()
    assert divergence_length(s, 0.0) == pytest.approx(s.zero_base_tension_length, rel=1e-15)
    v, a = 1.2, 0.05
    F, m, rho, g = s.net_lift, s.aerostat_mass, s.tether_mass_per_length, s.gravity
    assert divergence_length(s, v, a) == pytest.approx((F - m * a - rho * v**2)
                                                       / (rho * (g + a)), rel=1e-14)
    # independent of the direction of motion (v^2) and of L0
    assert divergence_length(s, -v) == divergence_length(s, v)
    assert divergence_length(s.with_reference_length(7.0), v) == pytest.approx(
        divergence_length(s, v), rel=1e-14)
    # FE value: later than the continuum, first order in h (checked against K in
    # test_fem.py)
    lc = divergence_length(s, 300.0)
    d = [fe_divergence_length(s, rate_m_s=300.0, elements=n) - lc for n in (50, 100, 200, 400)]
    assert all(x > 0 for x in d)
    np.testing.assert_allclose(np.array(d[:-1]) / np.array(d[1:]), 2.0, rtol=0.02)
    with pytest.raises(InputError, match="wave speed"):
        fe_divergence_length(s, 2 * s.wave_speed, 10)
    with pytest.raises(InputError, match="tension"):
        divergence_length(s, 2 * s.wave_speed)
    with pytest.raises(InputError, match="-g"):
        divergence_length(s, 1.0, -20.0)


@pytest.mark.parametrize("rate, acceleration", [(0.0, 0.0), (1.2, 0.0), (40.0, 0.05)])
def test_divergence_buoyancy_inverts_divergence_length(rate, acceleration):
    s = table1()
    fb = exact.divergence_buoyancy(s, length_m=12_000.0, rate_m_s=rate,
                                   acceleration_m_s2=acceleration)
    assert exact.divergence_length(s.with_buoyancy(fb), rate_m_s=rate,
                                   acceleration_m_s2=acceleration) == pytest.approx(
        12_000.0, rel=1e-13)


@pytest.mark.parametrize("elements", [7, 50, "graded"])
@pytest.mark.parametrize("target, rate", [(12_000.0, 1.2), (5_000.0, 30.0)])
def test_fe_divergence_buoyancy_is_where_the_stiffness_becomes_singular(elements, target,
                                                                       rate):
    """At the buoyancy of ``fe_divergence_buoyancy`` the FE stiffness of the frozen
    constant-rate system becomes singular exactly at the target length: the smallest
    eigenvalue of the symmetric pencil ``(S - vt^2 C, W)`` by Sturm bisection (to a
    few eps) puts ``l*`` there, and ``fe_divergence_length`` inverts it."""
    from tetherdyn import fem, stability  # noqa: PLC0415 - the Sturm pencil reference

    mesh = fem.graded_mesh(30, 0.2) if elements == "graded" else fem.uniform_mesh(elements)
    s = table1()
    fb = exact.fe_divergence_buoyancy(s, target, rate, mesh)
    s2 = s.with_buoyancy(fb)
    lstar = stability.critical_length_nondim(fem.discretize(mesh), s2.Ft,
                                             s2.rate_to_nondim(rate))
    assert s2.length_to_si(float(lstar)) == pytest.approx(target, rel=1e-12)
    assert exact.fe_divergence_length(s2, rate, mesh) == pytest.approx(target, rel=1e-13)
