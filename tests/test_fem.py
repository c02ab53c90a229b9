"""Finite-element matrices (tetherdyn.fem): identities, an independent assembly,
convergence of natural frequencies to the exact continuum solution, and the
divergence criterion.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import eigh, eigvalsh
from scipy.optimize import brentq

from tetherdyn import InputError, System, Tether, TipLoad, banded, table1
from tetherdyn.deployment import constant_acceleration, constant_rate
from tetherdyn.exact import (
    continuum_frequencies,
    divergence_length,
    fe_divergence_length,
    static_deflection_nondim,
)
from tetherdyn.fem import Mesh, discretize, energies, graded_mesh, matrices, uniform_mesh

TABLE1 = table1()


# ------------------------------------------------------------- independent assembly
def _hat(nodes, i, z):
    """Global hat function of node ``i`` and its derivative at points inside elements."""
    e = np.zeros(nodes.size)
    e[i] = 1.0
    k = np.searchsorted(nodes, z) - 1                   # element containing z
    return np.interp(z, nodes, e), (e[k + 1] - e[k]) / (nodes[k + 1] - nodes[k])


def _dense_reference(nodes, l, ldot, lddot, Ft, mt):
    """M, G, K of docs/theory.md section 2 by an element loop with 8-point Gauss quadrature."""
    n = nodes.size - 1
    xg, wg = np.polynomial.legendre.leggauss(8)
    M = np.zeros((n + 1, n + 1))
    G = np.zeros_like(M)
    K = np.zeros_like(M)
    for e in range(n):
        a, b = nodes[e], nodes[e + 1]
        z = a + (b - a) * 0.5 * (xg + 1.0)
        w = 0.5 * (b - a) * wg
        T = (1.0 - mt * lddot) / l - (1.0 / Ft + lddot) * (1.0 - z)
        for i in (e, e + 1):
            Ni, dNi = _hat(nodes, i, z)
            for j in (e, e + 1):
                Nj, dNj = _hat(nodes, j, z)
                M[i, j] += l * np.sum(w * Ni * Nj)
                G[i, j] += 2.0 * ldot * np.sum(w * (1 - z) * Ni * dNj)
                K[i, j] += np.sum(w * (lddot * (1 - z) * Ni * dNj
                                       - ldot**2 / l * (1 - z) ** 2 * dNi * dNj
                                       + T * dNi * dNj))
    M[n, n] += mt
    return M[1:, 1:], G[1:, 1:], K[1:, 1:], M


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_matrices_equal_an_independent_dense_assembly(seed):
    rng = np.random.default_rng(seed)
    mesh = graded_mesh(int(rng.integers(5, 15)), float(rng.uniform(0.2, 5.0)))
    # perturb the nodes so no two elements have the same size
    z = mesh.nodes.copy()
    z[1:-1] += 0.2 * np.diff(z)[:-1] * rng.uniform(-1, 1, z.size - 2)
    mesh = Mesh(z)
    l, ldot, lddot = rng.uniform(0.5, 20), rng.uniform(-0.3, 0.3), rng.uniform(-0.01, 0.01)
    Ft, mt = rng.uniform(25, 100), rng.uniform(0.1, 50)
    disc = discretize(mesh)
    M, G, K = matrices(disc, l, ldot, lddot, Ft, mt)
    Mr, Gr, Kr, _ = _dense_reference(mesh.nodes, l, ldot, lddot, Ft, mt)
    for A, R in ((M, Mr), (G, Gr), (K, Kr)):
        assert A.shape == (3, mesh.n)
        np.testing.assert_allclose(banded.to_dense(A), R, rtol=0, atol=1e-13 * np.abs(R).max())


def test_lumped_mass_carries_the_row_sums():
    mesh = graded_mesh(9, 3.0)
    l, mt = 2.5, 4.0
    _, _, _, m_full = _dense_reference(mesh.nodes, l, 0.0, 0.0, 50.0, 0.0)
    row_sums = m_full.sum(axis=1)[1:]            # rows of the free nodes, all columns
    M = matrices(discretize(mesh), l, 0.0, 0.0, 50.0, mt, lumped_mass=True).M
    Md = banded.to_dense(M)
    assert np.count_nonzero(Md - np.diag(np.diag(Md))) == 0
    row_sums[-1] += mt
    np.testing.assert_allclose(np.diag(Md), row_sums, rtol=1e-14)
    # the free nodes carry the whole string but half of the first element
    assert np.trace(Md) - mt == pytest.approx(l * (1 - 0.5 * mesh.h[0]), rel=1e-14)


def test_tip_added_mass_and_damping_land_on_the_aerostat():
    disc = discretize(7)
    base = matrices(disc, 3.0, 0.1, 0.002, 40.0, 5.0)
    extra = matrices(disc, 3.0, 0.1, 0.002, 40.0, 5.0, tip_added_mass=1.5, tip_damping=0.25)
    dM = banded.to_dense(extra.M - base.M)
    dG = banded.to_dense(extra.G - base.G)
    expect = np.zeros((7, 7))
    expect[-1, -1] = 1.0
    np.testing.assert_allclose(dM, 1.5 * expect, rtol=0, atol=1e-15)
    np.testing.assert_allclose(dG, 0.25 * expect, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(extra.K, base.K)
    # tension_mass sets only the tip tension (1 - m lddot)/l of the stiffness
    tm = matrices(disc, 3.0, 0.1, 0.002, 40.0, 5.0, tension_mass=9.0)
    dK = tm.K - base.K
    np.testing.assert_allclose(dK, -(9.0 - 5.0) * 0.002 / 3.0 * disc.stiffness, atol=1e-15)


def test_symmetric_part_of_g_is_the_string_mass_times_rate():
    disc = discretize(graded_mesh(12, 0.3))
    for ldot in (0.2, -0.05):
        G = banded.to_dense(matrices(disc, 4.0, ldot, 0.0, 30.0, 2.0).G)
        sym = 0.5 * (G + G.T)
        np.testing.assert_allclose(sym, ldot * banded.to_dense(disc.mass), atol=1e-15)
        # lengthening: damping (positive definite); shortening: negative damping
        ev = eigvalsh(sym)
        assert np.all(np.sign(ev) == np.sign(ldot))
        assert np.abs(G - G.T).max() > 0.1 * abs(ldot) * np.abs(sym).max()  # gyroscopic


def test_k_symmetric_at_constant_rate_and_not_when_accelerating():
    disc = discretize(graded_mesh(10, 2.0))
    K = banded.to_dense(matrices(disc, 5.0, 0.3, 0.0, 30.0, 2.0).K)
    np.testing.assert_array_equal(K, K.T)
    Ka = banded.to_dense(matrices(disc, 5.0, 0.3, 1e-3, 30.0, 2.0).K)
    asym = 0.5 * (Ka - Ka.T)
    # skew part is lddot times the skew part of int (1-z) N_a N_b'
    tr = banded.to_dense(disc.transport)
    np.testing.assert_allclose(asym, 1e-3 * 0.5 * (tr - tr.T), atol=1e-15)


def test_det_g_constant_for_constant_rate():
    s = table1(reference_length=10.0)
    dep = constant_rate(s, 1.5, 2000.0)
    t = np.linspace(*dep.horizon_nondim, 7)
    ell, ld, ldd = dep.state_nondim(t)
    disc = discretize(6)
    G = matrices(disc, ell, ld, ldd, s.Ft, s.mt).G
    assert G.shape == (7, 3, 6)
    dets = np.linalg.det(banded.to_dense(G))
    assert abs(dets[0]) > 0
    np.testing.assert_allclose(dets, dets[0], rtol=1e-12)


def test_stacks_equal_scalar_evaluations():
    disc = discretize(5)
    ell = np.array([1.0, 2.0, 3.0])
    ld = np.array([0.1, 0.0, -0.2])
    ldd = np.array([0.0, 1e-3, -2e-3])
    stack = matrices(disc, ell, ld, ldd, 20.0, 3.0, lumped_mass=True)
    for k in range(3):
        one = matrices(disc, ell[k], ld[k], ldd[k], 20.0, 3.0, lumped_mass=True)
        for A, B in zip(stack, one, strict=True):
            np.testing.assert_array_equal(A[k], B)


def test_energies_are_the_quadratic_forms():
    rng = np.random.default_rng(3)
    disc = discretize(8)
    M, _, K = matrices(disc, 2.0, 0.1, 0.0, 30.0, 1.0)
    q, v = rng.normal(size=(8, 2)), rng.normal(size=(8, 2))
    ek, ep = energies(M, K, q, v)
    Md, Kd = banded.to_dense(M), banded.to_dense(K)
    np.testing.assert_allclose(ek, 0.5 * np.einsum("ik,ij,jk->k", v, Md, v), rtol=1e-13)
    np.testing.assert_allclose(ep, 0.5 * np.einsum("ik,ij,jk->k", q, Kd, q), rtol=1e-13)


def test_refusals():
    with pytest.raises(InputError, match="mesh"):
        Mesh(np.array([0.0, 0.5, 0.4, 1.0]))
    with pytest.raises(InputError, match="mesh"):
        Mesh(np.array([0.0, 0.5, 0.9]))
    with pytest.raises(InputError, match="mesh"):
        uniform_mesh(0)
    with pytest.raises(InputError, match="graded_mesh"):
        graded_mesh(4.5, 2.0)
    with pytest.raises(InputError, match="graded_mesh"):
        graded_mesh(4, -2.0)
    # graded mesh: geometric sizes with last / first = ratio
    h = graded_mesh(6, 3.0).h
    assert h[-1] / h[0] == pytest.approx(3.0, rel=1e-13)
    np.testing.assert_allclose(h[1:] / h[:-1], 3.0 ** (1 / 5), rtol=1e-12)
    with pytest.raises(InputError, match="length"):
        matrices(discretize(3), 0.0, 0.0, 0.0, 10.0, 1.0)
    with pytest.raises(InputError, match="Ft"):
        matrices(discretize(3), 1.0, 0.0, 0.0, float("nan"), 1.0)
    with pytest.raises(InputError, match="mt"):
        matrices(discretize(3), 1.0, 0.0, 0.0, 10.0, -1.0)
    # the model needs two elements: Mesh and uniform_mesh(1) construct, discretize refuses
    one = uniform_mesh(1)
    assert Mesh(np.array([0.0, 1.0])).n == one.n == 1
    for bad in (1, one):
        with pytest.raises(InputError, match="at least 2 elements") as err:
            discretize(bad)
        assert "\n" not in str(err.value)
    assert discretize(2).n == 2


# ------------------------------------------------------------------- banded storage
def test_banded_operations_match_dense():
    rng = np.random.default_rng(7)
    n = 9
    a = np.diag(rng.normal(size=n) + 4) + np.diag(rng.normal(size=n - 1), 1) + np.diag(
        rng.normal(size=n - 1), -1)
    ab = banded.from_dense(a)
    assert ab[0, 0] == 0 and ab[2, -1] == 0
    np.testing.assert_array_equal(banded.to_dense(ab), a)
    np.testing.assert_array_equal(banded.to_sparse(ab).toarray(), a)
    np.testing.assert_array_equal(banded.to_dense(banded.transpose(ab)), a.T)
    x = rng.normal(size=(n, 3))
    tol = 1e-14 * np.abs(a).max() * np.abs(x).max()
    np.testing.assert_allclose(banded.matvec(ab, x), a @ x, rtol=0, atol=tol)
    np.testing.assert_allclose(banded.matvec(ab, x[:, 0]), a @ x[:, 0], rtol=0, atol=tol)
    np.testing.assert_allclose(banded.quadratic(ab, x), np.einsum("ik,ij,jk->k", x, a, x),
                               rtol=0, atol=10 * n * tol * np.abs(x).max())
    np.testing.assert_allclose(banded.solve(ab, x), np.linalg.solve(a, x), rtol=1e-12)
    stack = np.stack([ab, 2 * ab])
    np.testing.assert_array_equal(banded.to_dense(stack)[1], 2 * a)


# ------------------------------------------------------- natural frequencies (fixed l)
def _fe_frequencies(n, l, Ft, mt, lumped, n_modes=3):
    M, _, K = matrices(discretize(n), l, 0.0, 0.0, Ft, mt, lumped_mass=lumped)
    ev = eigh(banded.to_dense(K), banded.to_dense(M), eigvals_only=True,
              subset_by_index=[0, n_modes - 1])
    return np.sqrt(ev)


LIGHT = System(tether_mass_per_length=3.75, aerostat_mass=1500.0, buoyancy=300e3, radius=15.0)
FREQUENCY_CASES = {
    "short, end mass dominates (Table 1, 100 m)": (100.0, TABLE1.Ft, TABLE1.mt),
    "long, heavy tether (Table 1, 8000 m)": (8000.0, TABLE1.Ft, TABLE1.mt),
    "light aerostat, 5000 m": (5000.0, LIGHT.Ft, LIGHT.mt),
}


@pytest.mark.parametrize("lumped", [False, True], ids=["consistent", "lumped"])
@pytest.mark.parametrize("case", list(FREQUENCY_CASES))
def test_frequencies_converge_at_second_order(case, lumped):
    l, Ft, mt = FREQUENCY_CASES[case]
    exact = continuum_frequencies(l, Ft, mt, 3)
    ns = np.array([10, 20, 40, 80])
    err = np.array([_fe_frequencies(n, l, Ft, mt, lumped) / exact - 1 for n in ns])
    if not lumped:
        assert np.all(err > 0)        # Rayleigh-Ritz: consistent mass bounds from above
    for k in range(3):
        rate = -np.polyfit(np.log(ns), np.log(np.abs(err[:, k])), 1)[0]
        assert 1.8 <= rate <= 2.2, (case, k, rate)
    # error = C h^2 + O(h^4): Richardson extrapolation of n = 40, 80 removes the leading
    # term and lands on the exact value far closer than either mesh
    richardson = (4 * err[-1] - err[-2]) / 3
    assert np.all(np.abs(richardson) < 0.02 * np.abs(err[-1]))


def test_frequencies_with_tip_added_mass_converge_to_the_exact_ones():
    s = TABLE1
    l, ma = 3000.0, s.mass_to_nondim(0.5 * s.displaced_air_mass)   # C_a m_f, sphere
    exact = continuum_frequencies(l, s.Ft, s.mt, 3, tip_added_mass=ma)
    assert np.all(exact < continuum_frequencies(l, s.Ft, s.mt, 3))
    ns = np.array([20, 40, 80])
    err = []
    for n in ns:
        M, _, K = matrices(discretize(int(n)), l, 0.0, 0.0, s.Ft, s.mt, tip_added_mass=ma)
        ev = eigh(banded.to_dense(K), banded.to_dense(M), eigvals_only=True,
                  subset_by_index=[0, 2])
        err.append(np.sqrt(ev) / exact - 1)
    err = np.array(err)
    assert np.all(err > 0)
    rates = -np.polyfit(np.log(ns), np.log(err), 1)[0]
    assert np.all((rates >= 1.8) & (rates <= 2.2))


def test_graded_mesh_converges_and_beats_uniform_for_a_long_tether():
    """The tension, hence the wavelength, is smallest at the base: refine there."""
    l, Ft, mt = FREQUENCY_CASES["long, heavy tether (Table 1, 8000 m)"]
    exact = continuum_frequencies(l, Ft, mt, 3)
    err = {}
    for n in (40, 80):
        for ratio in (1.0, 4.0):
            M, _, K = matrices(discretize(graded_mesh(n, ratio)), l, 0.0, 0.0, Ft, mt)
            ev = eigh(banded.to_dense(K), banded.to_dense(M), eigvals_only=True,
                      subset_by_index=[0, 2])
            err[n, ratio] = np.sqrt(ev) / exact - 1
    assert np.all(err[80, 4.0] > 0) and np.all(err[80, 4.0] < err[80, 1.0])
    # a fixed grading refined uniformly keeps second order
    np.testing.assert_allclose(err[40, 4.0] / err[80, 4.0], 4.0, rtol=0.05)


def test_static_deflection_converges_at_second_order():
    """K q = f e_n at fixed length against eta = f Ft ln(T(z) / T(0))."""
    l, Ft, mt, f = 8000.0, TABLE1.Ft, TABLE1.mt, 1e-3
    errs = []
    ns = (10, 20, 40, 80)
    for n in ns:
        disc = discretize(n)
        K = matrices(disc, l, 0.0, 0.0, Ft, mt).K
        rhs = np.zeros(n)
        rhs[-1] = f
        q = banded.solve(K, rhs)
        ref = static_deflection_nondim(disc.mesh.free_nodes, l, Ft, f)
        errs.append(np.max(np.abs(q - ref)) / ref[-1])
    rate = -np.polyfit(np.log(ns), np.log(errs), 1)[0]
    assert 1.8 <= rate <= 2.2


# ------------------------------------------------------------------ divergence
def _lambda_min(disc, l, vt, Ft, mt):
    return eigvalsh(banded.to_dense(matrices(disc, l, vt, 0.0, Ft, mt).K))[0]


@pytest.mark.parametrize("mesh", [uniform_mesh(20), uniform_mesh(7), graded_mesh(15, 6.0)],
                         ids=["uniform20", "uniform7", "graded15"])
@pytest.mark.parametrize("rate", [1.2, 250.0])
def test_k_becomes_singular_at_the_fe_divergence_length(mesh, rate):
    s = TABLE1
    vt = s.rate_to_nondim(rate)
    disc = discretize(mesh)
    l_fe = s.length_to_nondim(fe_divergence_length(s, rate, mesh))
    if mesh.h[0] == mesh.h[-1]:
        assert l_fe == s.length_to_nondim(fe_divergence_length(s, rate, mesh.n))
    root = brentq(lambda ell: _lambda_min(disc, ell, vt, s.Ft, s.mt), 0.5 * l_fe, 1.5 * l_fe,
                  xtol=1e-12 * l_fe)
    assert root == pytest.approx(l_fe, rel=1e-9)
    # positive definite below, one negative eigenvalue above
    below = eigvalsh(banded.to_dense(matrices(disc, 0.999 * l_fe, vt, 0.0, s.Ft, s.mt).K))
    above = eigvalsh(banded.to_dense(matrices(disc, 1.001 * l_fe, vt, 0.0, s.Ft, s.mt).K))
    assert below[0] > 0 and above[0] < 0 < above[1]


def test_fe_divergence_length_converges_to_the_continuum_at_first_order():
    s = TABLE1
    for rate in (1.2, 250.0):
        lc = divergence_length(s, rate)
        ns = np.array([10, 20, 40, 80, 160])
        d = np.array([fe_divergence_length(s, rate, int(n)) - lc for n in ns])
        assert np.all(d > 0)
        order = -np.polyfit(np.log(ns), np.log(d), 1)[0]
        assert 0.95 <= order <= 1.05
        # leading term: l_FE - l* = Ft h (1/2 + vt^2 / 2) + O(h^2)
        vt = s.rate_to_nondim(rate)
        lead = s.length_to_si(s.Ft) * (0.5 + 0.5 * vt**2) / ns
        np.testing.assert_allclose(d / lead, 1.0, rtol=2.0 / ns[0])
        assert np.all(np.abs(d / lead - 1) < 2.0 / ns)


def test_discretize_returns_a_discretization_unchanged():
    d = discretize(graded_mesh(7, 3.0))
    assert discretize(d) is d
    assert discretize(7).mesh.n == 7 and discretize(d.mesh).mesh is d.mesh


def test_tether_forms_the_matrices_of_its_instant_with_the_tip_load_in_si():
    """Tether.matrices_nondim(t) = fem.matrices at the deployment's (l, ldot, lddot) with
    the SI tip load converted by the system (mass / (rhoA L0), damping_to_nondim), a
    time-dependent damping evaluated at the instant in seconds; matrices(time_s) is the
    same in seconds."""
    s = TABLE1
    dep = constant_acceleration(s, 0.01, 400.0, initial_length_m=800.0, initial_rate_m_s=2.0)
    t = np.linspace(*dep.horizon_nondim, 4)
    ell, ld, ldd = dep.state_nondim(t)
    mesh = graded_mesh(9, 2.0)
    for lumped in (False, True):
        tether = Tether(dep, mesh, lumped_mass=lumped,
                        load=TipLoad(added_mass_kg=3000.0, damping_n_s_m=lambda ts: 50.0 + ts))
        assert tether.elements == tether.n == 9 and tether.lumped_mass is lumped
        got = tether.matrices_nondim(t)
        damping = s.damping_to_nondim(50.0 + s.time_to_si(t))
        for j in range(t.size):
            ref = matrices(discretize(mesh), ell[j], ld[j], ldd[j], s.Ft, s.mt, lumped_mass=lumped,
                           tip_added_mass=s.mass_to_nondim(3000.0), tip_damping=damping[j])
            for A, R in zip(got, ref, strict=True):
                np.testing.assert_allclose(A[j], R, rtol=1e-13, atol=1e-15 * np.abs(R).max())
        for A, B in zip(tether.matrices(s.time_to_si(t)), got, strict=True):
            np.testing.assert_allclose(A, B, rtol=1e-13, atol=1e-15 * np.abs(B).max())
    # constant damping: the same as the function returning it
    const = Tether(dep, 5, load=TipLoad(damping_n_s_m=120.0)).matrices_nondim(t[1]).G
    func = Tether(dep, 5, load=TipLoad(damping_n_s_m=lambda ts: 120.0)).matrices_nondim(t[1]).G
    np.testing.assert_allclose(const, func, rtol=1e-15)


def test_tether_and_tip_load_refusals():
    dep = constant_rate(TABLE1, 1.0, 10.0)
    with pytest.raises(InputError, match="at least 2 elements"):
        Tether(dep, 1)
    with pytest.raises(InputError, match="Deployment"):
        Tether(TABLE1, 10)
    with pytest.raises(InputError, match="TipLoad"):
        Tether(dep, 10, load=5.0)
    with pytest.raises(InputError, match="added_mass_kg"):
        TipLoad(added_mass_kg=-1.0)
    with pytest.raises(InputError, match="damping_n_s_m"):
        TipLoad(damping_n_s_m=float("nan"))
    with pytest.raises(InputError, match="force_n"):
        TipLoad(force_n=3.0)
