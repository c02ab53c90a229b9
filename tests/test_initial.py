"""Initial conditions: frozen modes, static deflection, rest, user arrays."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla

from tetherdyn import banded, fem, initial
from tetherdyn.deployment import constant_rate, hold
from tetherdyn.errors import InputError
from tetherdyn.initial import (
    check_state,
    from_arrays,
    lowest_frequencies,
    mode,
    rest,
    static_deflection,
)
from tetherdyn.system import table1

S = table1(reference_length=100.0)


def test_mode_at_fixed_length_is_the_real_mode_of_k_and_m():
    d = hold(S, duration=100.0)
    disc = fem.discretize(15)
    M, _, K = (banded.to_dense(a) for a in fem.matrices(disc, 1.0, 0.0, 0.0, S.Ft, S.mt))
    w2 = sla.eigh(K, M, eigvals_only=True)
    for k in (1, 3):
        q0, v0 = mode(d, disc, mode=k, tip_amplitude=2.0)
        assert q0[-1] == pytest.approx(2.0 / S.reference_length, rel=1e-12)
        assert np.all(v0 == 0.0)
        np.testing.assert_allclose(K @ q0, w2[k - 1] * (M @ q0), atol=1e-10 * np.abs(K @ q0).max())
        # mode k has k - 1 sign changes
        assert np.count_nonzero(np.diff(np.sign(q0)) != 0) == k - 1


def test_mode_while_deploying_solves_the_quadratic_eigenproblem():
    d = constant_rate(S, rate=30.0, duration=100.0)
    disc = fem.discretize(12)
    ell, ld, ldd = (float(x) for x in d.state(0.0))
    M, G, K = (banded.to_dense(a) for a in fem.matrices(disc, ell, ld, ldd, S.Ft, S.mt))
    q0, v0 = mode(d, disc, mode=2, tip_amplitude=1.0)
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


def test_sparse_mode_path_matches_dense(monkeypatch):
    for d in (hold(S, duration=10.0), constant_rate(S, rate=30.0, duration=10.0)):
        dense = mode(d, 40, mode=2, tip_amplitude=1.0)
        monkeypatch.setattr(initial, "_DENSE_MAX", 10)
        sparse = mode(d, 40, mode=2, tip_amplitude=1.0)
        monkeypatch.undo()
        for a, b in zip(dense, sparse, strict=True):
            np.testing.assert_allclose(a, b, atol=1e-9 * np.abs(dense[0]).max())


def test_lowest_frequencies_dense_and_sparse(monkeypatch):
    disc = fem.discretize(30)
    M, _, K = fem.matrices(disc, 2.0, 0.0, 0.0, S.Ft, S.mt)
    w = np.sqrt(sla.eigh(banded.to_dense(K), banded.to_dense(M), eigvals_only=True)[:3])
    np.testing.assert_allclose(lowest_frequencies(M, K, 3), w, rtol=1e-10)
    monkeypatch.setattr(initial, "_DENSE_MAX", 10)
    np.testing.assert_allclose(lowest_frequencies(M, K, 3), w, rtol=1e-8)


def test_static_deflection_converges_to_the_continuum_at_second_order():
    # continuum: dy/dx = F_lat / P(x), P = F - rhoA g (L - x), so
    # y(L) = F_lat / (rhoA g) * ln(F / (F - rhoA g L))
    L = 3000.0
    d = hold(S, duration=10.0, length=L)
    F_lat = 500.0
    rg = S.tether_mass_per_length * S.gravity
    exact = F_lat / rg * math.log(S.net_lift / (S.net_lift - rg * L))
    errs = []
    for n in (20, 40, 80):
        q0, v0 = static_deflection(d, n, F_lat)
        assert np.all(v0 == 0.0)
        errs.append(abs(S.length_to_si(q0[-1]) - exact) / exact)
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(rates - 2.0) < 0.2), (errs, rates)
    assert errs[-1] < 1e-3


def test_rest_and_user_arrays():
    q, v = rest(7)
    assert q.shape == v.shape == (7,) and not q.any() and not v.any()
    d = hold(S, duration=10.0)
    y = np.linspace(0.0, 3.0, 7)
    q, v = from_arrays(d, 7, y, 2 * y)
    np.testing.assert_allclose(q, y / S.reference_length)
    np.testing.assert_allclose(v, 2 * y / S.wave_speed)
    q2, v2 = from_arrays(d, 7, np.stack([y, y], axis=1))
    assert q2.shape == (7, 2) and not v2.any()


@pytest.mark.parametrize(("q", "v", "words"), [
    (np.zeros(6), None, "shape"),
    (np.zeros((7, 2, 1)), None, "shape"),
    (np.full(7, np.inf), None, "non-finite"),
    (np.zeros(7), np.zeros(6), "v0"),
    (np.zeros(7), np.full(7, np.nan), "non-finite"),
    ("abc", None, "numbers"),
])
def test_check_state_rejects_bad_arrays(q, v, words):
    with pytest.raises(InputError) as err:
        check_state(7, q, v)
    assert words in str(err.value) and "\n" not in str(err.value)


def test_mode_rejects_bad_requests():
    d = hold(S, duration=10.0)
    with pytest.raises(InputError, match="mode must be"):
        mode(d, 5, mode=6, tip_amplitude=1.0)
    with pytest.raises(InputError, match="tip_amplitude"):
        mode(d, 5, tip_amplitude=float("nan"))
    with pytest.raises(TypeError):
        mode(d, 5, tip_amplitud=1.0)
