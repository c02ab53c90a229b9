"""Quasi-static stability: eigenvalues, classification, critical time, continuum limit."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

import tetherdyn as td
from tetherdyn import banded, exact, integrate
from tetherdyn import stability as st
from tetherdyn.cli import main
from tetherdyn.errors import InputError
from tetherdyn.results import read_netcdf

S = td.table1()


def _ascent(system, vt, tbar_end, initial_length=None):
    return td.constant_rate(system, system.rate_to_si(vt), system.time_to_si(tbar_end),
                            initial_length=initial_length)


# ------------------------------------------------------------------ fixed length
@pytest.mark.parametrize("method", ["dense", "sparse"])
def test_fixed_length_eigenvalues_are_the_natural_frequencies(method):
    """Hold at 1000 m: lam = +-i omega, omega -> exact Bessel frequencies at O(h^2)."""
    L = 1000.0
    dep = td.hold(S, 100.0, length=L)
    exact_w = exact.natural_frequencies(S, L, 3)
    errs = []
    ns = (50, 100, 200)
    for n in ns:
        h = st.eigenvalues(dep, n, [0.0, dep.horizon[1]], 3, method=method)
        lam = h.lam_si[0]
        assert np.all(np.abs(lam.real) <= st.RTOL * np.abs(lam))
        assert np.all(h.classification == "stable")
        errs.append(np.abs(lam.imag - exact_w) / exact_w)
    errs = np.array(errs)
    order = np.log2(errs[:-1] / errs[1:])
    # linear elements, consistent mass: eigenvalue error O(h^2)
    assert np.all(np.abs(order - 2.0) < 0.15), order
    assert np.all(errs[-1] < 1e-3)


def test_sparse_and_dense_agree_along_an_ascent_through_divergence():
    s = S
    vt = 0.2
    lstar = exact.fe_divergence_length(s, s.rate_to_si(vt), 30) / s.reference_length
    dep = _ascent(s, vt, 1.15 * lstar / vt)
    times = np.linspace(0.0, dep.horizon[1], 60)
    hd = st.eigenvalues(dep, 30, times, 3, method="dense")
    hs = st.eigenvalues(dep, 30, times, 3, method="sparse")
    rel = np.abs(hd.lam - hs.lam) / np.abs(hd.lam)
    assert rel.max() < 1e-8
    assert np.array_equal(hd.classification, hs.classification)
    assert "divergence" in hd.classification


def test_sparse_and_dense_agree_on_a_descent():
    dep = td.constant_rate(S, S.rate_to_si(-1e-3), S.time_to_si(900.0))
    times = np.linspace(0.0, 900.0, 25)
    hd = st.eigenvalues(dep, 24, times, 3, method="dense")
    hs = st.eigenvalues(dep, 24, times, 3, method="sparse")
    assert (np.abs(hd.lam - hs.lam) / np.abs(hd.lam)).max() < 1e-8
    assert np.all(hd.classification == "flutter")


# ----------------------------------------------------------------------- ascent
def test_constant_rate_critical_length_is_the_closed_form():
    """The Sturm-pencil critical length equals exact.fe_divergence_length, and K is
    singular there (smallest eigenvalue of the symmetric K zero to round-off)."""
    for n in (7, 20, 50):
        d = td.discretize(n)
        for v in (1.2, 20.0, 61.3):
            vt = S.rate_to_nondim(v)
            lstar = float(st.critical_length(d, S.Ft, vt))
            ref = exact.fe_divergence_length(S, v, n) / S.reference_length
            assert abs(lstar / ref - 1) < 1e-12
            K = banded.to_dense(td.matrices(d, lstar, vt, 0.0, S.Ft, S.mt).K)
            w = np.linalg.eigvalsh(K)
            assert abs(w[0]) < 1e-10 * np.abs(w).max()


@pytest.mark.parametrize("vt", [0.2, 0.0175, 0.004])
def test_fast_and_general_critical_time_agree(vt):
    lstar = exact.fe_divergence_length(S, S.rate_to_si(vt), 30) / S.reference_length
    dep = _ascent(S, vt, 1.3 * lstar / vt)
    fast = st.critical_time(dep, 30)
    gen = st.critical_time(dep, 30, fast_path=False)
    assert fast.method == "constant-rate" and gen.method == "general"
    assert fast.kind == gen.kind == "divergence"
    assert abs(gen.t / fast.t - 1) < 1e-10
    assert abs(fast.length - lstar) < 1e-9 * lstar
    assert fast.elevation_m == fast.length_m
    assert abs(fast.t_s - S.time_to_si(fast.t)) < 1e-9 * fast.t_s


def test_ascent_stable_before_and_divergent_after_tstar():
    vt = 0.3
    n = 30
    lstar = exact.fe_divergence_length(S, S.rate_to_si(vt), n) / S.reference_length
    dep = _ascent(S, vt, 1.2 * lstar / vt)
    ct = st.critical_time(dep, n)
    before = np.linspace(0.0, ct.t * (1 - 1e-6), 40)
    h = st.eigenvalues(dep, n, before, 3)
    assert np.all(h.lam.real <= st.RTOL * np.abs(h.lam))
    assert np.all(h.classification == "stable")
    after = st.eigenvalues(dep, n, [ct.t * (1 + 1e-6)], 3)
    assert after.classification[0] == "divergence"
    # at t* a real eigenvalue sits at zero (relative to the mode's frequency scale)
    M, G, K = td.matrices(td.discretize(n), ct.length, vt, 0.0, S.Ft, S.mt)
    lam, _ = st.qep_eigenvalues(M, G, K, 3)
    assert np.min(np.abs(lam)) < 1e-6 * np.abs(h.lam[-1, 1])


def test_accelerating_ascent_general_path_matches_frozen_critical_length():
    """Constant acceleration: t* from the general path, and the frozen state at t* has
    K singular (critical_length with the same rate and acceleration)."""
    s = S
    a = 2e-3  # m/s^2
    dur = 4000.0
    dep = td.constant_acceleration(s, a, dur)
    ct = st.critical_time(dep, 20)
    assert ct.kind == "divergence" and ct.method == "general"
    ell, vt, at = dep.state(ct.t)
    lstar = float(st.critical_length(20, s.Ft, float(vt), acceleration=float(at), mt=s.mt))
    assert abs(lstar / ell - 1) < 1e-9


def test_time_simulation_departs_at_tstar():
    """A small perturbation oscillates until t*, then grows as the frozen positive
    eigenvalue predicts: it passes 10x its pre-t* maximum when the quasi-static
    amplification exp(int_{t*}^t sigma) reaches 10, within the time in which that
    amplification changes by a factor e either way (the unknown modal content)."""
    s = td.System(tether_mass_per_length=1.0, aerostat_mass=2.0, buoyancy=22 * 9.81,
                  radius=0.5)
    vt, n = 0.2, 10
    d = td.discretize(n)
    probe = _ascent(s, vt, 200.0)
    ct = st.critical_time(probe, d)
    T = 1.25 * ct.t
    dep = _ascent(s, vt, T)
    q0 = 1e-4 * d.mesh.free_nodes
    sol = integrate.simulate(dep, q0, disc=d, t_eval=np.linspace(0.0, T, 4001),
                             slope_limit=None, rtol=1e-8, atol=1e-14)
    y = sol.q[:, 0, 0]                             # lowest free node
    q1 = np.abs(y)
    pre = q1[sol.t < ct.t].max()
    t_dep = sol.t[np.argmax(q1 > 10 * pre)]
    crossings = np.flatnonzero(np.diff(np.sign(y)) != 0)
    assert np.sum(sol.t[crossings] < ct.t) >= 3       # oscillates about zero before t*
    assert not np.any(sol.t[crossings] > t_dep)       # grows monotonically after
    h = st.eigenvalues(dep, d, np.linspace(ct.t, T, 400), 1)
    amp = cumulative_trapezoid(np.maximum(h.lam[:, 0].real, 0.0), h.t, initial=0.0)
    lo = h.t[np.argmax(amp > np.log(10) - 1)]
    hi = h.t[np.argmax(amp > np.log(10) + 1)]
    assert ct.t < lo <= t_dep <= hi
    # Fig. 8: the potential energy turns negative first, then the total
    first_p = sol.t[np.argmax(sol.potential[:, 0] < 0)]
    first_e = sol.t[np.argmax(sol.total[:, 0] < 0)]
    assert np.any(sol.total[:, 0] < 0)
    assert ct.t * (1 - 0.02) <= first_p < first_e


# ----------------------------------------------------------------- convergence
def test_fe_critical_time_converges_to_continuum_at_first_order():
    vt = 0.0175
    s = S
    lc = exact.divergence_length(s, s.rate_to_si(vt)) / s.reference_length
    dep = _ascent(s, vt, 1.2 * lc / vt)
    cont = st.continuum_critical_time(dep)
    assert abs(cont.length / lc - 1) < 1e-12
    assert abs(cont.t - (lc - 1.0) / vt) < 1e-9 * cont.t
    study = st.converged_critical_time(dep, (20, 40, 80, 160))
    assert abs(study.order - 1.0) < 0.05
    # Richardson with the observed order leaves an O(h^2) remainder
    assert study.relative_difference < 10 * study.h[-1] ** 2
    assert np.all(np.diff(study.t) < 0)  # FE t* decreases toward the continuum


def test_effective_base_tension_closed_form():
    a = 0.01
    dep = td.constant_acceleration(S, a, 500.0, initial_rate=1.0)
    t = np.linspace(*dep.horizon, 7)
    L, v, acc = dep.state_si(S.time_to_si(t))
    ref = S.net_lift - S.aerostat_mass * acc - S.tether_mass_per_length * (
        (S.gravity + acc) * L + v**2)
    assert np.allclose(st.effective_base_tension(dep, t), ref, rtol=1e-12, atol=1e-6)
    # continuum critical time: L(t*) equals exact.divergence_length at (v(t*), a)
    dep = td.constant_acceleration(S, a, 1500.0, initial_rate=1.0)
    ct = st.continuum_critical_time(dep)
    assert ct.found
    assert abs(ct.length_m - exact.divergence_length(S, ct.rate_m_s, a)) < 1e-6 * ct.length_m


# ---------------------------------------------------------------------- descent
def test_slow_descent_first_mode_growth_matches_modal_estimate():
    vt = -1e-4
    dep = td.constant_rate(S, S.rate_to_si(vt), S.time_to_si(9.0e3))
    n = 40
    d = td.discretize(n)
    times = np.linspace(0.0, 9.0e3, 5)
    h = st.eigenvalues(dep, d, times, 3)
    assert np.all(h.classification == "flutter")
    for i in range(times.size):
        phi = h.vectors[i, :, 0].real
        phi = phi / phi[-1]
        mu = float(phi @ banded.matvec(d.mass, phi))          # int phi^2 dz
        est = abs(vt) * mu / (2 * (mu * h.length[i] + S.mt))
        assert abs(h.growth_rate[i, 0] / est - 1) < 0.03
    ef = h.efolding_time_s[:, 0]
    assert np.all(np.isfinite(ef)) and np.all(ef > 0)
    ct = st.critical_time(dep, d)
    assert ct.kind == "flutter" and ct.t == dep.horizon[0]


def test_descent_higher_modes_growth_unbounded_as_length_vanishes():
    vt = -1e-3
    dep = td.constant_rate(S, S.rate_to_si(vt), S.time_to_si(999.0))
    times = np.array([0.0, 900.0, 990.0, 999.0])      # l = 1, 0.1, 0.01, 0.001
    h = st.eigenvalues(dep, 30, times, 3)
    g = h.growth_rate[:, 1:]
    assert np.all(np.diff(g, axis=0) > 0)
    assert np.all(g[-1] > 500 * g[0])
    # modes with a (nearly) fixed heavy tip: Re lam -> |ldot| / (2 l)
    assert np.allclose(g[-1] * h.length[-1], abs(vt) / 2, rtol=0.05)


# ------------------------------------------------------------------- bad input
def test_bad_input():
    dep = _ascent(S, 0.2, 100.0)
    with pytest.raises(InputError, match="horizon"):
        st.eigenvalues(dep, 10, [0.0, 200.0])
    with pytest.raises(InputError, match="k = 11"):
        st.eigenvalues(dep, 10, [0.0], k=11)
    with pytest.raises(InputError, match="method"):
        st.eigenvalues(dep, 10, [0.0], method="qr")
    with pytest.raises(TypeError):
        st.eigenvalues(dep, 10, [0.0], modes=3)  # misspelt keyword
    with pytest.raises(TypeError):
        st.critical_time(dep, 10, tolerance=1e-3)
    with pytest.raises(InputError, match="unknown option"):
        st.converged_critical_time(dep, (10, 20, 40), tolerance=1)
    with pytest.raises(InputError, match="constant ratio"):
        st.converged_critical_time(dep, (10, 20, 50))


def test_classify():
    lam = np.array([[0.0 + 1.0j, -1e-3 + 2.0j], [1e-3 + 1.0j, -1 + 2j], [1e-4 + 0j, -1 + 0j],
                    [1e-12 + 1j, -1e-3 + 0j]])
    assert list(st.classify(lam)) == ["stable", "flutter", "divergence", "stable"]


# ----------------------------------------------------------------- command line
def test_stability_command(tmp_path, capsys):
    sc = tmp_path / "ascent.toml"
    sc.write_text(
        '[system]\npreset = "table1"\n'
        '[deployment]\nkind = "constant_rate"\nrate_nondim = 0.2\nduration_nondim = 56000\n'
        "[mesh]\nelements = 12\n"
        "[stability]\ninstants = 30\nmodes = 2\n"
    )
    assert main(["stability", str(sc), "-o", str(tmp_path), "-q"]) == 0
    ds = read_netcdf(tmp_path / "ascent_eigenvalues.nc")
    assert ds["real_nondim"].shape == (30, 2)
    ref = exact.fe_divergence_length(S, S.rate_to_si(0.2), 12)
    assert abs(ds.attrs["critical_length_m"] / ref - 1) < 1e-10
    assert (tmp_path / "ascent_eigenvalues.png").exists()
    assert (tmp_path / "ascent_eigenvalues.csv").read_text().startswith("# divergence at t*")
    sc.write_text(sc.read_text() + "mode = 3\n")
    assert main(["stability", str(sc), "-o", str(tmp_path), "-q"]) == 2
    assert "mode" in capsys.readouterr().err
