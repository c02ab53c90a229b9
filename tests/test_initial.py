"""Initial conditions: frozen and fixed-length modes, static deflection, rest, user arrays.

The builders return SI states (metres, m/s); the references are the nondimensional
eigenproblems of :func:`tetherdyn.fem.matrices`, so the states are compared after
``q = y / L0`` and ``v = (dy/dt) / c``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla

from tetherdyn import banded, fem, initial, qep
from tetherdyn.deployment import constant_acceleration, constant_rate, hold
from tetherdyn.errors import InputError
from tetherdyn.initial import from_arrays, mode, rest, static_shape
from tetherdyn.integrate import check_state, simulate
from tetherdyn.model import Tether, TipLoad
from tetherdyn.qep import lowest_frequencies
from tetherdyn.system import table1

S = table1(reference_length=100.0)


def _nondim(y, u, system=S):
    """SI state -> nondimensional ``(q, v)``."""
    return system.length_to_nondim(y), np.asarray(u) / system.velocity_scale


def test_mode_at_fixed_length_is_the_real_mode_of_k_and_m():
    d = hold(S, duration_s=100.0)
    tether = Tether(d, 15)
    M, _, K = (banded.to_dense(a)
               for a in fem.matrices(tether.disc, 1.0, 0.0, 0.0, S.Ft, S.mt))
    w2 = sla.eigh(K, M, eigvals_only=True)
    for k in (1, 3):
        y0, u0 = mode(tether, mode=k, tip_amplitude_m=2.0)
        assert y0.shape == u0.shape == (15,)
        assert y0[-1] == pytest.approx(2.0, rel=1e-12)
        q0, v0 = _nondim(y0, u0)
        assert q0[-1] == pytest.approx(2.0 / S.reference_length, rel=1e-12)
        assert np.all(v0 == 0.0)
        np.testing.assert_allclose(K @ q0, w2[k - 1] * (M @ q0), atol=1e-10 * np.abs(K @ q0).max())
        # mode k has k - 1 sign changes
        assert np.count_nonzero(np.diff(np.sign(q0)) != 0) == k - 1


def test_mode_while_deploying_solves_the_quadratic_eigenproblem():
    d = constant_rate(S, rate_m_s=30.0, duration_s=100.0)
    tether = Tether(d, 12)
    ell, ld, ldd = (float(x) for x in d.state_nondim(0.0))
    M, G, K = (banded.to_dense(a) for a in fem.matrices(tether.disc, ell, ld, ldd, S.Ft, S.mt))
    q0, v0 = _nondim(*mode(tether, mode=2, tip_amplitude_m=1.0))
    # independent linearisation [[-G, -K], [I, 0]] x = lam diag(M, I) x
    n = 12
    A = np.block([[-G, -K], [np.eye(n), np.zeros((n, n))]])
    B = np.block([[M, np.zeros((n, n))], [np.zeros((n, n)), np.eye(n)]])
    lam, vec = sla.eig(A, B)
    osc = np.flatnonzero(lam.imag > 0)
    j = osc[np.argsort(lam.imag[osc])][1]
    phi = vec[n:, j] / vec[-1, j] * (1.0 / S.reference_length)
    np.testing.assert_allclose(q0, phi.real, atol=1e-9 * np.abs(phi).max())
    np.testing.assert_allclose(v0, (lam[j] * phi).real, atol=1e-9 * np.abs(lam[j] * phi).max())
    assert np.max(np.abs(v0)) > 0
    residual = (lam[j] ** 2 * M + lam[j] * G + K) @ phi
    assert np.max(np.abs(residual)) < 1e-9 * np.max(np.abs(K @ phi))


def test_mode_uses_the_tethers_mass_lumping_and_added_mass():
    # the frozen (hold) mode of the tether as built: lumped string mass, tip added mass
    d = hold(S, duration_s=100.0)
    added = 5.0                                          # / (rhoA L0)
    tether = Tether(d, 15, lumped_mass=True, load=TipLoad(
        added_mass_kg=added * S.tether_mass_per_length * S.reference_length))
    M, _, K = (banded.to_dense(a) for a in fem.matrices(
        tether.disc, 1.0, 0.0, 0.0, S.Ft, S.mt, lumped_mass=True, tip_added_mass=added))
    w2 = sla.eigh(K, M, eigvals_only=True)
    q0, _ = _nondim(*mode(tether, mode=2, tip_amplitude_m=2.0))
    np.testing.assert_allclose(K @ q0, w2[1] * (M @ q0), atol=1e-10 * np.abs(K @ q0).max())


def test_fixed_length_mode_of_a_hold_is_the_frozen_mode():
    tether = Tether(hold(S, duration_s=100.0, length_m=250.0), 12)
    for k in (1, 2):
        frozen = mode(tether, mode=k, tip_amplitude_m=1.5, time_s=30.0)
        fixed = mode(tether, mode=k, tip_amplitude_m=1.5, time_s=30.0, kind="fixed_length")
        for a, b in zip(frozen, fixed, strict=True):
            np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(("lumped", "added"), [(False, 0.0), (True, 5.0)])
@pytest.mark.parametrize("deployment", ["rate", "acceleration"])
def test_fixed_length_mode_while_moving_is_the_held_tethers_mode(deployment, lumped, added):
    # a moving tether: the mode of the tether held at the instant's length (ldot = lddot
    # = 0), at rest; "acceleration" starts from rest (ldot = 0, lddot != 0) at t = 0
    if deployment == "rate":
        d, t_s = constant_rate(S, rate_m_s=30.0, duration_s=100.0), 40.0
    else:
        d, t_s = constant_acceleration(S, acceleration_m_s2=0.5, duration_s=100.0), 0.0
    tether = Tether(d, 12, lumped_mass=lumped, load=TipLoad(
        added_mass_kg=added * S.tether_mass_per_length * S.reference_length))
    ell, ld, ldd = (float(x) for x in d.state_nondim(S.time_to_nondim(t_s)))
    assert ld != 0.0 or ldd != 0.0
    M, _, K0 = (banded.to_dense(a) for a in fem.matrices(
        tether.disc, ell, 0.0, 0.0, S.Ft, S.mt, lumped_mass=lumped, tip_added_mass=added))
    w2, vec = sla.eigh(K0, M)
    for k in (1, 3):
        y0, u0 = mode(tether, mode=k, tip_amplitude_m=2.0, time_s=t_s, kind="fixed_length")
        assert np.all(u0 == 0.0)
        assert y0[-1] == pytest.approx(2.0, rel=1e-12)
        q0, _ = _nondim(y0, u0)
        phi = vec[:, k - 1] / vec[-1, k - 1] * (2.0 / S.reference_length)
        np.testing.assert_allclose(q0, phi, atol=1e-9 * np.abs(phi).max())
        np.testing.assert_allclose(K0 @ q0, w2[k - 1] * (M @ q0),
                                   atol=1e-10 * np.abs(K0 @ q0).max())
    # and it is not the frozen (moving) mode
    frozen = mode(tether, mode=1, tip_amplitude_m=2.0, time_s=t_s)
    fixed = mode(tether, mode=1, tip_amplitude_m=2.0, time_s=t_s, kind="fixed_length")
    assert np.max(np.abs(frozen[0] - fixed[0])) > 1e-6 * np.max(np.abs(fixed[0]))


def test_sparse_mode_path_matches_dense(monkeypatch):
    for d in (hold(S, duration_s=10.0), constant_rate(S, rate_m_s=30.0, duration_s=10.0)):
        tether = Tether(d, 40)
        dense = mode(tether, mode=2, tip_amplitude_m=1.0)
        monkeypatch.setattr(initial, "DENSE_EIGH_MAX", 10)   # real modes: ARPACK
        monkeypatch.setattr(qep, "DENSE_MAX_N", 10)          # moving modes: shift-invert
        sparse = mode(tether, mode=2, tip_amplitude_m=1.0)
        monkeypatch.undo()
        for a, b in zip(dense, sparse, strict=True):
            np.testing.assert_allclose(a, b, atol=1e-9 * np.abs(dense[0]).max())


def test_lowest_frequencies_dense_and_sparse(monkeypatch):
    disc = fem.discretize(30)
    M, _, K = fem.matrices(disc, 2.0, 0.0, 0.0, S.Ft, S.mt)
    w = np.sqrt(sla.eigh(banded.to_dense(K), banded.to_dense(M), eigvals_only=True)[:3])
    np.testing.assert_allclose(lowest_frequencies(M, K, 3), w, rtol=1e-10)
    monkeypatch.setattr(qep, "DENSE_EIGH_MAX", 10)
    np.testing.assert_allclose(lowest_frequencies(M, K, 3), w, rtol=1e-8)


def test_static_deflection_converges_to_the_continuum_at_second_order():
    # continuum: dy/dx = F_lat / P(x), P = F - rhoA g (L - x), so
    # y(L) = F_lat / (rhoA g) * ln(F / (F - rhoA g L))
    L = 3000.0
    d = hold(S, duration_s=10.0, length_m=L)
    F_lat = 500.0
    rg = S.tether_mass_per_length * S.gravity
    exact = F_lat / rg * math.log(S.net_lift / (S.net_lift - rg * L))
    errs = []
    for n in (20, 40, 80):
        y0, u0 = static_shape(Tether(d, n), F_lat)
        assert np.all(u0 == 0.0)
        errs.append(abs(y0[-1] - exact) / exact)
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(rates - 2.0) < 0.2), (errs, rates)
    assert errs[-1] < 1e-3


def test_static_deflection_is_held_by_the_tip_force():
    # K q = f at a fixed length: the static shape stays put under the same constant force
    F_lat = 500.0
    d = hold(S, duration_s=S.time_to_si(50.0), length_m=300.0)
    tether = Tether(d, 10, load=TipLoad(force_n=lambda t: F_lat))
    y0, u0 = static_shape(tether, F_lat, time_s=1.0)
    sol = simulate(tether, y0, u0, step_s=S.time_to_si(1.0), slope_limit_rad=None)
    np.testing.assert_allclose(sol.deflection_m[:, :, 0], np.broadcast_to(y0, (sol.time_s.size,
                               10)), rtol=1e-9, atol=1e-12 * np.max(np.abs(y0)))


def test_rest_and_user_arrays():
    d = hold(S, duration_s=10.0)
    tether = Tether(d, 7)
    q, v = rest(tether)
    assert q.shape == v.shape == (7,) and not q.any() and not v.any()
    y = np.linspace(0.0, 3.0, 7)
    q, v = from_arrays(tether, y, 2 * y)
    np.testing.assert_array_equal(q, y)
    np.testing.assert_array_equal(v, 2 * y)
    q2, v2 = from_arrays(tether, np.stack([y, y], axis=1))
    assert q2.shape == v2.shape == (7, 2) and not v2.any()
    # simulate takes the SI state: q = y / L0, v = (dy/dt) / c
    sol = simulate(tether, q, v, t_span_s=(0.0, 1.0), t_eval_s=[0.0])
    np.testing.assert_allclose(sol.q_nondim[0, :, 0], y / S.reference_length)
    np.testing.assert_allclose(sol.v_nondim[0, :, 0], 2 * y / S.wave_speed)
    np.testing.assert_allclose(sol.deflection_m[0, :, 0], y)
    np.testing.assert_allclose(sol.velocity_m_s[0, :, 0], 2 * y)


@pytest.mark.parametrize(("q", "v", "words"), [
    (np.zeros(6), None, "shape"),
    (np.zeros((7, 2, 1)), None, "shape"),
    (np.full(7, np.inf), None, "non-finite"),
    (np.zeros(7), np.zeros(6), "velocity"),
    (np.zeros(7), np.full(7, np.nan), "non-finite"),
    ("abc", None, "numbers"),
])
def test_check_state_rejects_bad_arrays(q, v, words):
    with pytest.raises(InputError) as err:
        check_state(7, q, v)
    assert words in str(err.value) and "\n" not in str(err.value)
    # from_arrays checks the same way
    with pytest.raises(InputError) as err:
        from_arrays(Tether(hold(S, duration_s=10.0), 7), q, v)
    assert words in str(err.value) and "\n" not in str(err.value)


def _one_line(call, words):
    with pytest.raises(InputError) as err:
        call()
    msg = str(err.value)
    assert words in msg and "\n" not in msg, msg


def test_mode_rejects_bad_requests():
    d = hold(S, duration_s=10.0)
    tether = Tether(d, 5)
    _one_line(lambda: mode(tether, mode=6, tip_amplitude_m=1.0), "mode must be")
    _one_line(lambda: mode(tether, mode=0, tip_amplitude_m=1.0), "mode must be")
    _one_line(lambda: mode(tether, tip_amplitude_m=float("nan")), "tip_amplitude_m")
    _one_line(lambda: mode(tether, tip_amplitude_m=1.0, kind="moving"), "unknown kind")
    _one_line(lambda: mode(tether, tip_amplitude_m=1.0, time_s=1e6), "horizon")
    _one_line(lambda: mode(d, tip_amplitude_m=1.0), "Tether")
    _one_line(lambda: static_shape(d, 100.0), "Tether")
    _one_line(lambda: static_shape(tether, float("inf")), "tip_force_n")
