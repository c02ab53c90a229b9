"""Quasi-static stability: eigenvalues, classification, critical time, continuum limit."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.integrate import cumulative_trapezoid

import tetherdyn as td
from tetherdyn import banded, exact, integrate, planning, qep
from tetherdyn import stability as st
from tetherdyn.cli import main
from tetherdyn.errors import InputError
from tetherdyn.results import read_netcdf

S = td.table1()


def _ascent(system, vt, tbar_end, initial_length=None):
    return td.constant_rate(system, system.rate_to_si(vt), system.time_to_si(tbar_end),
                            initial_length_m=initial_length)


def _seconds(system, tbar):
    """Nondimensional instants (the cases below are set in the paper's variables) as
    the seconds the analyses take."""
    return system.time_to_si(np.asarray(tbar, dtype=float))


# ------------------------------------------------------------------ fixed length
@pytest.mark.parametrize("method", ["dense", "sparse"])
def test_fixed_length_eigenvalues_are_the_natural_frequencies(method):
    """Hold at 1000 m: lam = +-i omega, omega -> exact Bessel frequencies at O(h^2)."""
    L = 1000.0
    dep = td.hold(S, 100.0, length_m=L)
    exact_w = exact.natural_frequencies(S, L, 3)
    errs = []
    ns = (50, 100, 200)
    for n in ns:
        tether = td.Tether(dep, n)
        h = st.eigenvalues(tether, tether.horizon_s, 3, method=method)
        lam = h.eigenvalue_1_s[0]
        assert np.all(np.abs(lam.real) <= st.RTOL * np.abs(lam))
        assert np.all(h.classification == "stable")
        errs.append(np.abs(lam.imag - exact_w) / exact_w)
    errs = np.array(errs)
    order = np.log2(errs[:-1] / errs[1:])
    # linear elements, consistent mass: eigenvalue error O(h^2)
    assert np.all(np.abs(order - 2.0) < 0.15), order
    assert np.all(errs[-1] < 1e-3)


def test_tip_added_mass_lowers_the_frequencies_to_the_exact_ones():
    """TipLoad(added_mass_kg) [kg] enters the eigen-analysis as the exact solution's
    tip added mass: same O(h^2) convergence to natural_frequencies(tip_added_mass_kg)."""
    L, ma = 1000.0, 5000.0
    dep = td.hold(S, 100.0, length_m=L)
    exact_w = exact.natural_frequencies(S, L, 3, tip_added_mass_kg=ma)
    assert np.all(exact_w < exact.natural_frequencies(S, L, 3))
    errs = []
    for n in (50, 100):
        tether = td.Tether(dep, n, load=td.TipLoad(added_mass_kg=ma))
        h = st.eigenvalues(tether, tether.horizon_s[:1], 3, method="dense", vectors=False)
        assert h.vectors is None
        errs.append(np.abs(h.angular_frequency_rad_s[0] - exact_w) / exact_w)
    order = np.log2(errs[0] / errs[1])
    assert np.all(np.abs(order - 2.0) < 0.15), order


def test_sparse_and_dense_agree_along_an_ascent_through_divergence():
    s = S
    vt = 0.2
    lstar = exact.fe_divergence_length(s, s.rate_to_si(vt), 30) / s.reference_length
    dep = _ascent(s, vt, 1.15 * lstar / vt)
    tether = td.Tether(dep, 30)
    times = _seconds(s, np.linspace(0.0, dep.horizon_nondim[1], 60))
    hd = st.eigenvalues(tether, times, 3, method="dense")
    hs = st.eigenvalues(tether, times, 3, method="sparse")
    rel = np.abs(hd.lam_nondim - hs.lam_nondim) / np.abs(hd.lam_nondim)
    assert rel.max() < 1e-8
    assert np.array_equal(hd.classification, hs.classification)
    assert "divergence" in hd.classification
    assert hd.method == "dense" and hs.method == "sparse"


def test_sparse_and_dense_agree_on_a_descent():
    dep = td.constant_rate(S, S.rate_to_si(-1e-3), S.time_to_si(900.0))
    tether = td.Tether(dep, 24)
    times = _seconds(S, np.linspace(0.0, 900.0, 25))
    hd = st.eigenvalues(tether, times, 3, method="dense")
    hs = st.eigenvalues(tether, times, 3, method="sparse")
    assert (np.abs(hd.lam_nondim - hs.lam_nondim) / np.abs(hd.lam_nondim)).max() < 1e-8
    assert np.all(hd.classification == "flutter")


_HEAVY_TIP = td.TipLoad(added_mass_kg=4.5 * S.aerostat_mass, damping_n_s_m=3000.0)

# Ascents far past divergence (to 1.5 and 3 l*) on few instants, where a continued mode
# left alone would land on the wrong root. Each case fails without the guard of
# stability._Tracker._continued named (checked by switching it off; the largest relative
# difference from the full solves it then leaves). Switching off the near-real
# (|Im| > 1e-3 |lam|) or the move (< 0.2 |lam|) guard changes none of these histories,
# nor any of some 250 other ascents and descents tried (light to overdamped tips, 6 to
# 150 instants, k = 3 and 5), so no case here covers those two.
_GUARDED = {
    # (vt, l_end / l*, instants, heavy tip)  the guard needed
    "slow-25": (0.02, 3.0, 25, False),          # overlap >= 0.95 (68)
    "slow-25-heavy": (0.02, 3.0, 25, True),     # overlap >= 0.95 (1.1)
    "fast-60": (0.5, 3.0, 60, False),           # overlap >= 0.95 (39)
    "fast-60-heavy": (0.5, 3.0, 60, True),      # larger separated real root (7.1)
    "fast-1.5-60-heavy": (0.5, 1.5, 60, True),  # larger separated real root (4.5)
}


@pytest.mark.parametrize("case", ["ascent", "descent", "damped", *_GUARDED])
def test_continued_modes_are_the_full_solves(case):
    """Newton continuation between full solves returns, instant by instant, the
    eigenvalues of a full dense solve at every instant: both are converged to round-off
    (dense: backward stable, measured error estimate below 1e-11 relative; Newton: its
    last step below 1e-12 relative, quadratic convergence), so 1e-10 relative bounds the
    difference. The ascent runs through divergence (the collapse fully solved), the
    descent is flutter, the damped case has a tip added mass and damping (G not skew);
    the guarded cases (dense, 30 elements) run far past divergence with and without a
    heavy tip load, where only the acceptance guards keep the continued modes on the
    roots the full solves track."""
    load = td.TipLoad()
    if case == "ascent":
        vt = 0.2
        lstar = exact.fe_divergence_length(S, S.rate_to_si(vt), 30) / S.reference_length
        dep, n, nt = _ascent(S, vt, 1.15 * lstar / vt), 30, 120
    elif case == "descent":
        dep, n, nt = td.constant_rate(S, S.rate_to_si(-1e-3), S.time_to_si(900.0)), 24, 60
    elif case == "damped":
        dep, n, nt = _ascent(S, 0.01, 400.0), 50, 80
        load = td.TipLoad(added_mass_kg=4.5 * S.aerostat_mass, damping_n_s_m=300.0)
    else:
        vt, past, nt, heavy = _GUARDED[case]
        n = 30
        lstar = exact.fe_divergence_length(S, S.rate_to_si(vt), n) / S.reference_length
        dep, load = _ascent(S, vt, past * lstar / vt), _HEAVY_TIP if heavy else load
    tether = td.Tether(dep, n, load=load)
    times = _seconds(S, np.linspace(*dep.horizon_nondim, nt))
    full = st.eigenvalues(tether, times, 3, method="dense", continuation=False)
    cont = st.eigenvalues(tether, times, 3, method="dense")
    assert full.options["full_solves"] >= nt            # one or more at every instant
    if case not in _GUARDED:
        assert cont.options["full_solves"] < nt // 3    # the continuation did the work
    rel = np.abs(cont.lam_nondim - full.lam_nondim) / np.abs(full.lam_nondim)
    assert rel.max() < 1e-10
    assert np.array_equal(cont.classification, full.classification)
    overlap = np.abs(np.sum(np.conj(cont.vectors) * full.vectors, axis=1))
    assert overlap.min() > 1 - 1e-8                     # the same unit eigenvectors
    # error estimates against the instant's scale (a real root crossing zero has a
    # modulus of 1e-7 and less: its error there is the round-off of the larger modes)
    scale = np.abs(cont.lam_nondim).max(axis=1, keepdims=True)
    assert np.max(cont.error_nondim / scale) < 1e-10


def test_a_continued_mode_landing_on_the_conjugate_is_fully_solved():
    """Each mode is represented by its eigenvalue with Im >= 0. A tracker whose last
    modes were the conjugates (Newton from there converges to the conjugates, with the
    same overlap and a small move) rejects the continued step and solves in full: the
    result is the dense solve's representatives, Im > 0."""
    dep = _ascent(S, 0.2, 2000.0)
    tether = td.Tether(dep, 20)
    t = np.linspace(0.0, 6.0, 3)
    tracker = st._Tracker(tether, 3, "dense", continuation=True)
    tracker.advance(t[0])
    tracker.advance(t[1])
    assert np.all(tracker.lam.imag > 0)
    tracker.lam, tracker.lam2, tracker.X = (tracker.lam.conj(), tracker.lam2.conj(),
                                            tracker.X.conj())
    solves = tracker.full_solves
    lam, _, _ = tracker.advance(t[2])
    assert tracker.full_solves == solves + 1
    ref, _ = qep.qep_eigenvalues(*tether.matrices_nondim(t[2]), 3, method="dense")
    assert np.all(lam.imag > 0)
    np.testing.assert_allclose(lam, ref[:3], rtol=1e-10)


def test_no_two_modes_share_a_root_past_divergence():
    """Past divergence each tracked mode keeps its own real root (the sparse solver's
    extra solves near a diverging root find roots the main solve found too: one
    candidate each), and the continued history is the fully solved one. Fig. 9b's
    ascent (vt = 0.3), whose modes 1 and 2 once shared a root."""
    from tetherdyn.charts import stability_analysis  # noqa: PLC0415 - the figure's analysis
    from tetherdyn.scenario import load_scenario  # noqa: PLC0415

    sc = load_scenario("fig09b_ascent_vt03")
    tether = sc.build()
    times = np.linspace(*tether.horizon_s, 500)[400:]     # from just before t* on
    full = st.eigenvalues(tether, times, 3, method="sparse", continuation=False)
    cont = st.eigenvalues(tether, times, 3, method="sparse")
    assert "divergence" in full.classification
    for h in (full, cont):
        lam = h.lam_nondim
        gap = np.where(np.eye(3, dtype=bool), np.inf,
                       np.abs(lam[:, :, None] - lam[:, None, :]))
        assert np.all(gap.min(axis=(1, 2)) > 1e-6 * np.abs(lam).max(axis=1))
    assert np.max(np.abs(cont.lam_nondim - full.lam_nondim) / np.abs(full.lam_nondim)) < 1e-7
    assert stability_analysis(sc)[0].options["full_solves"] < 50


def test_a_root_both_sparse_solves_find_is_one_candidate(monkeypatch):
    """Past divergence the sparse path solves again near each diverging real root; the
    roots that solve finds too (complex ones far from its shift, 1.2e-8 to 5.9e-8
    relative from the main solve's values on Fig. 9c, inside its error estimates of up
    to 1.5e-7) must be one candidate each, else two tracked modes may take one root.
    Independent reference: the dense companion solve of each instant, to which the
    candidates must map one to one (distinct roots lie far apart), with the tracked
    modes within 1e-8 of it."""
    from tetherdyn.scenario import load_scenario  # noqa: PLC0415

    tether = load_scenario("fig09c_ascent_vt04").build()
    times = np.linspace(*tether.horizon_s, 500)[430:470]   # past t* (divergence)
    seen = []
    candidates = st._Tracker._candidates

    def spy(self, t, pred):
        got = candidates(self, t, pred)
        seen.append(got)
        return got

    monkeypatch.setattr(st._Tracker, "_candidates", spy)
    # stability calls shift_invert_eigenpairs by its own name only for the second solve
    # near a diverging root (the main sparse solve goes through qep.qep_eigenvalues)
    second = []
    real_shift_invert = st.shift_invert_eigenpairs

    def counted(*args, **kwargs):
        second.append(args[4] if len(args) > 4 else kwargs.get("sigma"))
        return real_shift_invert(*args, **kwargs)

    monkeypatch.setattr(st, "shift_invert_eigenpairs", counted)
    hist = st.eigenvalues(tether, times, 3, method="sparse", continuation=False)
    assert "divergence" in hist.classification
    for mats, lam, _ in seen:
        ref, _ = qep.mode_representatives(*qep.dense_eigenpairs(*mats))
        nearest = np.argmin(np.abs(lam[:, None] - ref[None, :]) / np.abs(ref[None, :]), axis=1)
        assert np.unique(nearest).size == lam.size
    assert second                                         # the second solve ran
    for t, lam in zip(hist.t_nondim, hist.lam_nondim, strict=True):
        ref, _ = qep.mode_representatives(*qep.dense_eigenpairs(*tether.matrices_nondim(t)))
        assert np.max(np.abs(lam[:, None] - ref[None, :]).min(axis=1) / np.abs(lam)) < 1e-8


def test_newton_eigenpair_converges_quadratically_to_the_dense_eigenvalue():
    """From a start 1 % off in the eigenvalue and perturbed in the shape, Newton's
    method on Q(lam) x = 0 reaches the dense companion eigenvalue to round-off; the
    errors of successive iterates shrink quadratically (each at most a constant times
    the square of the previous, relative)."""
    tether = td.Tether(_ascent(S, 0.01, 400.0), 40,
                       load=td.TipLoad(added_mass_kg=2 * S.aerostat_mass, damping_n_s_m=100.0))
    mats = tether.matrices_nondim(200.0)
    lam, X = qep.mode_representatives(*qep.dense_eigenpairs(*mats))
    rng = np.random.default_rng(1)
    for j in range(3):
        x0 = X[:, j] + 0.01 * rng.standard_normal(X.shape[0])
        errs = [abs(qep.newton_eigenpair(*mats, lam[j] * 1.01, x0, maxit=i)[0] - lam[j])
                / abs(lam[j]) for i in range(1, 5)]
        got, x, ok = qep.newton_eigenpair(*mats, lam[j] * 1.01, x0)
        assert ok and abs(got - lam[j]) < 1e-11 * abs(lam[j])
        assert abs(abs(np.vdot(x, X[:, j])) - 1) < 1e-9
        big = [e for e in errs if e > 1e-10]
        for a, b in zip(big, big[1:], strict=False):
            assert b < 10 * a * a + 1e-12


def test_normalise_gives_unit_columns_with_the_largest_component_real_positive():
    """``qep.normalise`` (the eigenvectors' one normal form): unit 2-norm columns, the
    largest component real and positive, the same direction (|x^H y| = |x| |y|), and
    a second application changes nothing."""
    rng = np.random.default_rng(3)
    X = rng.standard_normal((9, 4)) + 1j * rng.standard_normal((9, 4))
    Y = qep.normalise(X)
    np.testing.assert_allclose(np.linalg.norm(Y, axis=0), 1.0, rtol=1e-15)
    top = Y[np.argmax(np.abs(Y), axis=0), np.arange(4)]
    assert np.all(top.real > 0) and np.all(np.abs(top.imag) <= 1e-15 * top.real)
    cos = np.abs(np.sum(np.conj(X) * Y, axis=0)) / np.linalg.norm(X, axis=0)
    np.testing.assert_allclose(cos, 1.0, rtol=1e-14)
    np.testing.assert_allclose(qep.normalise(Y), Y, rtol=0, atol=1e-15)


def test_eigenvalues_are_the_qep_of_the_tethers_matrices():
    """Lumped mass, tip added mass [kg] and damping [N s/m] reach the eigen-analysis:
    the tracked eigenvalues are the lowest of a dense generalized eigen-solve of the
    linearised pencil of fem.matrices with the converted tip load."""
    dep = td.constant_acceleration(S, 0.01, 600.0, initial_length_m=1500.0, initial_rate_m_s=1.0)
    mesh = td.graded_mesh(45, 3.0)
    load = td.TipLoad(added_mass_kg=2000.0, damping_n_s_m=400.0)
    tether = td.Tether(dep, mesh, lumped_mass=True, load=load)
    times = np.array([0.0, 300.0, 600.0])
    h = st.eigenvalues(tether, times, 3, method="sparse")
    n = mesh.n
    for i, t_s in enumerate(times):
        ell, ld, ldd = dep.state_nondim(S.time_to_nondim(t_s))
        M, G, K = (banded.to_dense(A) for A in td.matrices(
            td.discretize(mesh), float(ell), float(ld), float(ldd), S.Ft, S.mt, lumped_mass=True,
            tip_added_mass=S.mass_to_nondim(2000.0), tip_damping=S.damping_to_nondim(400.0)))
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -G]])
        B = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), M]])
        w = sla.eigvals(A, B)
        w = w[w.imag >= 0]
        ref = w[np.argsort(np.abs(w))][:3]
        np.testing.assert_allclose(h.lam_nondim[i], ref, rtol=1e-8)


def test_history_si_views_and_callback():
    """The SI properties are the system's conversions of the nondimensional arrays, and
    the callback sees every instant in seconds with the fraction done."""
    dep = td.constant_rate(S, 1.2, 3000.0, initial_length_m=500.0)
    tether = td.Tether(dep, 12)
    times = np.linspace(0.0, 3000.0, 5)
    seen = []
    h = st.eigenvalues(tether, times, 2, callback=lambda t, f: seen.append((t, f)))
    np.testing.assert_allclose([t for t, _ in seen], times, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose([f for _, f in seen], np.arange(1, 6) / 5, rtol=1e-15)
    assert h.k == 2 and h.tether is tether and h.system is S
    np.testing.assert_allclose(h.time_s, times, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(h.t_nondim, S.time_to_nondim(times), rtol=1e-15)
    np.testing.assert_allclose(h.length_m, 500.0 + 1.2 * times, rtol=1e-12)
    np.testing.assert_allclose(h.rate_m_s, 1.2, rtol=1e-12)
    np.testing.assert_allclose(h.length_nondim, S.length_to_nondim(h.length_m), rtol=1e-15)
    np.testing.assert_allclose(h.rate_nondim, S.rate_to_nondim(1.2), rtol=1e-12)
    np.testing.assert_allclose(h.acceleration_nondim, 0.0, atol=1e-15)
    np.testing.assert_array_equal(h.eigenvalue_1_s, S.frequency_to_si(h.lam_nondim))
    np.testing.assert_array_equal(h.growth_rate_1_s, h.eigenvalue_1_s.real)
    np.testing.assert_array_equal(h.angular_frequency_rad_s, h.eigenvalue_1_s.imag)
    assert np.all(h.stable) and np.all(np.isinf(h.efolding_time_s))
    assert h.error_nondim.shape == (5, 2) and np.all(h.error_nondim < 1e-9)
    ds = h.to_dataset()
    np.testing.assert_allclose(ds["time_s"].values, times, rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(ds["real_nondim"].values, h.lam_nondim.real)


# ----------------------------------------------------------------------- ascent
def test_constant_rate_critical_length_is_the_closed_form():
    """The Sturm-pencil critical length equals exact.fe_divergence_length, and K is
    singular there (smallest eigenvalue of the symmetric K zero to round-off)."""
    for n in (7, 20, 50):
        d = td.discretize(n)
        for v in (1.2, 20.0, 61.3):
            vt = S.rate_to_nondim(v)
            lstar = float(st.critical_length_nondim(d, S.Ft, vt))
            ref = exact.fe_divergence_length(S, v, n) / S.reference_length
            assert abs(lstar / ref - 1) < 1e-12
            K = banded.to_dense(td.matrices(d, lstar, vt, 0.0, S.Ft, S.mt).K)
            w = np.linalg.eigvalsh(K)
            assert abs(w[0]) < 1e-10 * np.abs(w).max()



@pytest.mark.parametrize("mesh", [7, 50, td.graded_mesh(30, 0.2)])
@pytest.mark.parametrize("target, rate", [(12000.0, 1.2), (5000.0, 30.0)])
def test_planned_fe_buoyancy_is_where_the_sturm_pencil_gives_the_target(mesh, target, rate):
    """The closed-form FE buoyancy of a plan at zero acceleration is the root, found here
    by Brent's method, of ``L*_FE(F_b) = target`` with ``L*_FE`` from the Sturm bisection
    of the stiffness pencil: the root's tolerance (1e-12 relative) bounds the difference."""
    from scipy.optimize import brentq  # noqa: PLC0415 - the reference root finder

    d = td.discretize(mesh)
    r = planning.required_buoyancy(S, target, rate, elements=d)

    def excess(b):
        s = S.with_buoyancy(b)
        return s.length_to_si(float(st.critical_length_nondim(
            d, s.Ft, s.rate_to_nondim(rate)))) - target

    lo = S.aerostat_mass * S.gravity * (1 + 1e-9)
    ref = brentq(excess, lo, 4 * r.buoyancy_n, xtol=1e-12 * r.buoyancy_n, rtol=1e-14)
    assert abs(r.fe_buoyancy_n / ref - 1) < 1e-11
    h = planning.max_safe_elevation(S.with_buoyancy(ref), rate, elements=d)
    assert abs(h.fe_m / target - 1) < 1e-10

@pytest.mark.parametrize("vt", [0.2, 0.0175, 0.004])
def test_fast_and_general_critical_time_agree(vt):
    lstar = exact.fe_divergence_length(S, S.rate_to_si(vt), 30) / S.reference_length
    dep = _ascent(S, vt, 1.3 * lstar / vt)
    tether = td.Tether(dep, 30)
    fast = st.critical_time(tether)
    gen = st.critical_time(tether, fast_path=False)
    assert fast.method == "constant-rate" and gen.method == "general"
    assert fast.kind == gen.kind == "divergence"
    assert fast.elements == gen.elements == 30
    assert abs(gen.t_nondim / fast.t_nondim - 1) < 1e-10
    assert abs(fast.length_nondim - lstar) < 1e-9 * lstar
    assert fast.elevation_m == fast.length_m
    assert abs(fast.time_s - S.time_to_si(fast.t_nondim)) < 1e-9 * fast.time_s


def test_ascent_stable_before_and_divergent_after_tstar():
    vt = 0.3
    n = 30
    lstar = exact.fe_divergence_length(S, S.rate_to_si(vt), n) / S.reference_length
    dep = _ascent(S, vt, 1.2 * lstar / vt)
    tether = td.Tether(dep, n)
    ct = st.critical_time(tether)
    before = _seconds(S, np.linspace(0.0, ct.t_nondim * (1 - 1e-6), 40))
    h = st.eigenvalues(tether, before, 3)
    assert np.all(h.lam_nondim.real <= st.RTOL * np.abs(h.lam_nondim))
    assert np.all(h.classification == "stable")
    after = st.eigenvalues(tether, _seconds(S, [ct.t_nondim * (1 + 1e-6)]), 3)
    assert after.classification[0] == "divergence"
    # at t* a real eigenvalue sits at zero (relative to the mode's frequency scale)
    M, G, K = td.matrices(td.discretize(n), ct.length_nondim, vt, 0.0, S.Ft, S.mt)
    lam, _ = qep.qep_eigenvalues(M, G, K, 3)
    assert np.min(np.abs(lam)) < 1e-6 * np.abs(h.lam_nondim[-1, 1])


def test_accelerating_ascent_general_path_matches_frozen_critical_length():
    """Constant acceleration: t* from the general path, and the frozen state at t* has
    K singular (critical_length_nondim with the same rate and acceleration)."""
    s = S
    a = 2e-3  # m/s^2
    dur = 4000.0
    dep = td.constant_acceleration(s, a, dur)
    ct = st.critical_time(td.Tether(dep, 20))
    assert ct.kind == "divergence" and ct.method == "general"
    ell, vt, at = dep.state_nondim(ct.t_nondim)
    lstar = float(st.critical_length_nondim(20, s.Ft, float(vt), acceleration_nondim=float(at),
                                            mt=s.mt))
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
    ct = st.critical_time(td.Tether(probe, d))
    T = 1.25 * ct.t_nondim
    tether = td.Tether(_ascent(s, vt, T), d)
    q0 = 1e-4 * d.mesh.free_nodes
    sol = integrate.simulate(tether, s.length_to_si(q0),
                             t_eval_s=_seconds(s, np.linspace(0.0, T, 4001)),
                             slope_limit_rad=None, rtol=1e-8, atol=1e-14)
    t = sol.t_nondim
    y = sol.q_nondim[:, 0, 0]                      # lowest free node
    q1 = np.abs(y)
    pre = q1[t < ct.t_nondim].max()
    t_dep = t[np.argmax(q1 > 10 * pre)]
    crossings = np.flatnonzero(np.diff(np.sign(y)) != 0)
    assert np.sum(t[crossings] < ct.t_nondim) >= 3    # oscillates about zero before t*
    assert not np.any(t[crossings] > t_dep)           # grows monotonically after
    h = st.eigenvalues(tether, _seconds(s, np.linspace(ct.t_nondim, T, 400)), 1)
    amp = cumulative_trapezoid(np.maximum(h.lam_nondim[:, 0].real, 0.0), h.t_nondim,
                               initial=0.0)
    lo = h.t_nondim[np.argmax(amp > np.log(10) - 1)]
    hi = h.t_nondim[np.argmax(amp > np.log(10) + 1)]
    assert ct.t_nondim < lo <= t_dep <= hi
    # Fig. 8: the potential energy turns negative first, then the total
    first_p = t[np.argmax(sol.potential_nondim[:, 0] < 0)]
    first_e = t[np.argmax(sol.total_nondim[:, 0] < 0)]
    assert np.any(sol.total_nondim[:, 0] < 0)
    assert ct.t_nondim * (1 - 0.02) <= first_p < first_e


# ----------------------------------------------------------------- convergence
def test_fe_critical_time_converges_to_continuum_at_first_order():
    vt = 0.0175
    s = S
    lc = exact.divergence_length(s, s.rate_to_si(vt)) / s.reference_length
    dep = _ascent(s, vt, 1.2 * lc / vt)
    cont = st.continuum_critical_time(dep)
    assert cont.method == "continuum" and cont.elements is None
    assert abs(cont.length_nondim / lc - 1) < 1e-12
    assert abs(cont.t_nondim - (lc - 1.0) / vt) < 1e-9 * cont.t_nondim
    study = st.converged_critical_time(td.Tether(dep), (20, 40, 80, 160))
    assert study.elements == (20, 40, 80, 160)
    assert abs(study.order - 1.0) < 0.05
    # Richardson with the observed order leaves an O(h^2) remainder
    assert study.relative_difference < 10 * study.h_nondim[-1] ** 2
    assert np.all(np.diff(study.t_nondim) < 0)  # FE t* decreases toward the continuum
    np.testing.assert_allclose(study.time_s, s.time_to_si(study.t_nondim), rtol=1e-15)
    assert study.continuum_s == cont.time_s


def test_effective_base_tension_closed_form():
    a = 0.01
    dep = td.constant_acceleration(S, a, 500.0, initial_rate_m_s=1.0)
    t_s = np.linspace(0.0, 500.0, 7)
    L, v, acc = dep.state_si(t_s)
    ref = S.net_lift - S.aerostat_mass * acc - S.tether_mass_per_length * (
        (S.gravity + acc) * L + v**2)
    assert np.allclose(st.effective_base_tension(dep, t_s), ref, rtol=1e-12, atol=1e-6)
    # continuum critical time: L(t*) equals exact.divergence_length at (v(t*), a)
    dep = td.constant_acceleration(S, a, 1500.0, initial_rate_m_s=1.0)
    ct = st.continuum_critical_time(dep)
    assert ct.found
    assert abs(ct.length_m - exact.divergence_length(S, ct.rate_m_s, a)) < 1e-6 * ct.length_m
    # and the effective base tension vanishes there (seconds in, newtons out)
    assert abs(float(st.effective_base_tension(dep, ct.time_s))) < 1e-6 * S.net_lift


# ---------------------------------------------------------------------- descent
def test_slow_descent_first_mode_growth_matches_modal_estimate():
    vt = -1e-4
    dep = td.constant_rate(S, S.rate_to_si(vt), S.time_to_si(9.0e3))
    n = 40
    d = td.discretize(n)
    tether = td.Tether(dep, d)
    times = np.linspace(0.0, 9.0e3, 5)
    h = st.eigenvalues(tether, _seconds(S, times), 3)
    assert np.all(h.classification == "flutter")
    for i in range(times.size):
        phi = h.vectors[i, :, 0].real
        phi = phi / phi[-1]
        mu = float(phi @ banded.matvec(d.mass, phi))          # int phi^2 dz
        est = abs(vt) * mu / (2 * (mu * h.length_nondim[i] + S.mt))
        assert abs(h.lam_nondim[i, 0].real / est - 1) < 0.03
    ef = h.efolding_time_s[:, 0]
    assert np.all(np.isfinite(ef)) and np.all(ef > 0)
    ct = st.critical_time(tether)
    assert ct.kind == "flutter" and ct.t_nondim == dep.horizon_nondim[0]


def test_descent_higher_modes_growth_unbounded_as_length_vanishes():
    vt = -1e-3
    dep = td.constant_rate(S, S.rate_to_si(vt), S.time_to_si(999.0))
    times = np.array([0.0, 900.0, 990.0, 999.0])      # l = 1, 0.1, 0.01, 0.001
    h = st.eigenvalues(td.Tether(dep, 30), _seconds(S, times), 3)
    g = h.lam_nondim.real[:, 1:]
    assert np.all(np.diff(g, axis=0) > 0)
    assert np.all(g[-1] > 500 * g[0])
    # modes with a (nearly) fixed heavy tip: Re lam -> |ldot| / (2 l)
    assert np.allclose(g[-1] * h.length_nondim[-1], abs(vt) / 2, rtol=0.05)


# ------------------------------------------------------------------- bad input
def test_bad_input():
    dep = _ascent(S, 0.2, 100.0)
    tether = td.Tether(dep, 10)
    with pytest.raises(InputError, match="horizon"):
        st.eigenvalues(tether, _seconds(S, [0.0, 200.0]))
    with pytest.raises(InputError, match="k = 11"):
        st.eigenvalues(tether, [0.0], k=11)
    with pytest.raises(InputError, match="method"):
        st.eigenvalues(tether, [0.0], method="qr")
    with pytest.raises(InputError, match="Tether"):
        st.eigenvalues(dep, [0.0])                      # the old first argument
    with pytest.raises(InputError, match="Tether"):
        st.critical_time(dep)
    with pytest.raises(InputError, match="samples"):
        st.critical_time(tether, samples=1)
    with pytest.raises(InputError, match="constant ratio"):
        st.converged_critical_time(tether, (10, 20, 50))
    with pytest.raises(InputError, match="elements"):
        td.Tether(dep, 1)


def test_classify():
    lam = np.array([[0.0 + 1.0j, -1e-3 + 2.0j], [1e-3 + 1.0j, -1 + 2j], [1e-4 + 0j, -1 + 0j],
                    [1e-12 + 1j, -1e-3 + 0j]])
    out = st.classify(lam)
    assert isinstance(out, np.ndarray) and out.shape == (4,)
    assert list(out) == ["stable", "flutter", "divergence", "stable"]
    # one instant: a plain str, for a row of k eigenvalues and for a single eigenvalue
    for row, kind in zip(lam, ["stable", "flutter", "divergence", "stable"], strict=True):
        one = st.classify(row)
        assert type(one) is str and one == kind
    assert type(st.classify(1e-3 + 1j)) is str and st.classify(1e-3 + 1j) == "flutter"
    assert st.classify(-1.0 + 0j) == "stable" and st.classify(0.0) == "divergence"
    # (..., k): one per instant
    assert st.classify(np.stack([lam, lam])).shape == (2, 4)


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
