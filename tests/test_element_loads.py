"""The element arrays shared by the statics and the nonlinear dynamics
(tetherdyn.statics.internal_force, tetherdyn.statics.element_drag_loads).

References: central differences of the force, the closed-form blocks of a straight
element, and closed-form integrals of the Morison drag along an element (3-point Gauss
integrates the polynomials exactly).
"""

from __future__ import annotations

import numpy as np

from tetherdyn.statics import element_drag_loads, internal_force
from tetherdyn.tethermodel import TetherLine

EA = 2e5
L = 10.0
NODES = np.array([0.0, 0.3, 1.0])


def _positions(factor: float) -> np.ndarray:
    """Two elements on a bent line, each at ``factor`` times its unstretched length."""
    d = np.array([[0.6, 0.0, 0.8], [0.0, 0.28, 0.96]])
    chord = factor * L * np.diff(NODES)
    return np.vstack([np.zeros(3), np.cumsum(d * chord[:, None], axis=0)])


def test_bilateral_force_carries_compression_and_its_blocks_are_the_derivative():
    r = _positions(0.99)                       # both elements compressed by 1 %
    F, K, T = internal_force(NODES, r, L, EA, bilateral=True)
    np.testing.assert_allclose(T, -0.01 * EA, rtol=1e-9)
    t_last = (r[2] - r[1]) / np.linalg.norm(r[2] - r[1])
    np.testing.assert_allclose(F[-1], T[-1] * t_last, rtol=1e-12)
    # K_e = dF_{e+1}/dr_{e+1}: central differences (truncation O(h^2), round-off
    # |F| eps / h: both far below 1e-7 of EA / ell)
    h = 1e-6
    for k in range(3):
        rp, rm = r.copy(), r.copy()
        rp[-1, k] += h
        rm[-1, k] -= h
        col = (internal_force(NODES, rp, L, EA, bilateral=True)[0][-1]
               - internal_force(NODES, rm, L, EA, bilateral=True)[0][-1]) / (2 * h)
        np.testing.assert_allclose(col, K[-1][:, k], atol=1e-7 * EA / (0.7 * L))


def test_slack_element_carries_nothing_and_keeps_its_axial_stiffness_on_request():
    r = _positions(0.99)
    F, K, T = internal_force(NODES, r, L, EA)
    assert np.all(T == 0.0) and np.all(F == 0.0) and np.all(K == 0.0)
    F2, K2, T2 = internal_force(NODES, r, L, EA, slack_stiffness=True)
    assert np.all(T2 == 0.0) and np.all(F2 == 0.0)
    for e in range(2):
        d = r[e + 1] - r[e]
        t = d / np.linalg.norm(d)
        ell = L * (NODES[e + 1] - NODES[e])
        np.testing.assert_allclose(K2[e], (EA / ell) * np.outer(t, t), rtol=1e-12,
                                   atol=1e-12 * EA / ell)
    # taut: the option changes nothing; without the Jacobian only the force
    r = _positions(1.01)
    F, K, T = internal_force(NODES, r, L, EA)
    F2, K2, T2 = internal_force(NODES, r, L, EA, slack_stiffness=True, jacobian=False)
    assert K2 is None
    np.testing.assert_array_equal(F, F2)
    np.testing.assert_array_equal(T, T2)
    np.testing.assert_allclose(T, 0.01 * EA, rtol=1e-9)


LINE = TetherLine(0.5, EA, diameter_m=0.02, normal_drag_coefficient=1.1,
                  tangential_drag_coefficient=0.01)


def test_drag_loads_of_a_linearly_varying_normal_wind_are_the_consistent_integrals():
    # vertical element, stretch 1.02, horizontal wind U (1 + alpha s): purely normal,
    # f(s) = q Cn U^2 (1 + alpha s)^2 (q = rho d (1 + eps) / 2); the nodal loads are
    # ell q Cn U^2 int (1 - s | s) (1 + alpha s)^2 ds
    zeta_a, h = np.array([0.2]), np.array([0.5])
    ell = L * h[0]
    ra = np.array([[0.0, 0.0, 100.0]])
    rb = ra + np.array([[0.0, 0.0, 1.02 * ell]])
    U, alpha, rho = 7.0, 0.6, 1.1

    def wind(z):
        s = (z - ra[0, 2]) / (1.02 * ell)
        return (U * (1.0 + alpha * s))[..., None] * np.array([1.0, 0.0, 0.0])

    zero = np.zeros_like(ra)
    fa, fb = element_drag_loads(LINE, ra, rb, zero, zero, zeta_a, h, L, 0.0, wind,
                                lambda z: np.full(np.shape(z), rho))
    k = ell * 0.5 * rho * LINE.diameter_m * 1.02 * LINE.normal_drag_coefficient * U * U
    ia = 0.5 + alpha / 3.0 + alpha ** 2 / 12.0
    ib = 0.5 + 2.0 * alpha / 3.0 + alpha ** 2 / 4.0
    np.testing.assert_allclose(fa[0], [k * ia, 0.0, 0.0], rtol=1e-13, atol=1e-13 * k)
    np.testing.assert_allclose(fb[0], [k * ib, 0.0, 0.0], rtol=1e-13, atol=1e-13 * k)


def test_no_drag_when_the_air_moves_with_the_material():
    # a vertical element of a tether paid out at rate v, its nodes moving with va, vb:
    # the material velocity V = r_t + (1 - zeta) (v / L) r_zeta is linear along it; a
    # wind equal to V at every altitude gives no relative air and no load, whereas the
    # same wind on the element at rest loads it
    zeta_a, h = np.array([0.2]), np.array([0.5])
    ell = L * h[0]
    chord = 1.02 * ell
    ra = np.array([[3.0, -1.0, 100.0]])
    rb = ra + np.array([[0.0, 0.0, chord]])
    va, vb = np.array([[1.5, -0.4, 0.3]]), np.array([[2.5, 0.2, -0.1]])
    rate = 4.0

    def material_velocity(z):
        s = (z - ra[0, 2]) / chord
        frame = (1.0 - s)[..., None] * va[0] + s[..., None] * vb[0]
        c = (1.0 - (zeta_a[0] + s * h[0])) * rate / L
        return frame + (c * chord / h[0])[..., None] * np.array([0.0, 0.0, 1.0])

    def rho(z):
        return 1.2 - 1e-4 * z

    fa, fb = element_drag_loads(LINE, ra, rb, va, vb, zeta_a, h, L, rate,
                                material_velocity, rho)
    zero = np.zeros_like(ra)
    ga, gb = element_drag_loads(LINE, ra, rb, zero, zero, zeta_a, h, L, 0.0,
                                material_velocity, rho)
    scale = float(np.abs(ga).max())
    assert scale > 0.0
    # round-off of the velocities (|V| eps) squared against |V|^2
    assert float(np.abs(fa).max()) <= 1e-12 * scale
    assert float(np.abs(fb).max()) <= 1e-12 * scale
