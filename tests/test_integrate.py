"""Time integration: orders of accuracy, invariants, adaptivity, batching, events, inputs.

References are independent of the integrator: the exact modal solution of the discrete
fixed-length system (dense generalized eigen-solve), exactly representable solutions
(a linear ramp), identities (energy of the trapezoidal rule, reference-length
invariance, the model's matrices against :func:`tetherdyn.fem.matrices`), and refined
runs for observed orders.

The runs are the nondimensional runs of the paper's variables, set up in SI through the
system's conversions (``time_to_si``, ``length_to_si``, ``velocity_scale``, ...), and
compared on the nondimensional outputs (``q_nondim``, ``tip_nondim``, ...).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla

from tetherdyn import banded, fem
from tetherdyn.deployment import constant_acceleration, constant_rate, hold
from tetherdyn.errors import InputError
from tetherdyn.initial import mode
from tetherdyn.integrate import STEPPERS, Attempt, Newmark, Stepper, simulate
from tetherdyn.model import Tether, TipLoad
from tetherdyn.system import table1

S100 = table1(reference_length=100.0)   # mt = 40: first period ~ 40 time units at l = 1


def _si_t(tbar):
    """Nondimensional time(s) -> seconds."""
    return S100.time_to_si(tbar)


def _si_q(q):
    """Nondimensional deflection -> metres."""
    return S100.length_to_si(q)


def _si_v(v):
    """Nondimensional velocity ``d eta / d tbar`` -> m/s."""
    return np.asarray(v) * S100.velocity_scale


def _added_mass_kg(mbar, system=S100):
    """Nondimensional added mass (``/ rhoA L0``) -> kg."""
    return mbar * system.tether_mass_per_length * system.reference_length


def _damping_si(cbar, system=S100):
    """Nondimensional damping -> N s/m."""
    return cbar / system.damping_to_nondim(1.0)


def _force_si(f_of_tbar, system=S100):
    """A nondimensional force of nondimensional time -> N as a function of seconds."""
    return lambda t_s: system.force_scale * f_of_tbar(system.time_to_nondim(t_s))


def _fixed_length_mode(n=10, system=S100, lumped=False):
    """Hold at L0; first mode of the discrete (K, M) from a dense eigen-solve.

    Returns the tether, the mode ``phi`` (nondimensional, tip 0.01), ``omega`` and the
    banded ``(M, K)`` of the reference.
    """
    d = hold(system, duration_s=system.time_to_si(200.0))
    tether = Tether(d, n, lumped_mass=lumped)
    M, _, K = fem.matrices(tether.disc, 1.0, 0.0, 0.0, system.Ft, system.mt, lumped_mass=lumped)
    w2, vec = sla.eigh(banded.to_dense(K), banded.to_dense(M))
    phi = vec[:, 0] / vec[-1, 0] * 0.01
    return tether, phi, math.sqrt(w2[0]), (M, K)


def _observed_order(errors, ratio=2.0):
    e = np.asarray(errors)
    return np.log(e[:-1] / e[1:]) / math.log(ratio)


def test_tether_matrices_and_combinations_equal_fem_matrices():
    disc = fem.discretize(7)
    d = constant_acceleration(S100, 0.3, 50.0, initial_rate_m_s=2.0)
    rng = np.random.default_rng(11)
    times = (0.0, 1.3, 7.9)
    # constant damping 0.7, and a damping varying in time, 0.7 (1 + tbar / 10)
    dampings = (lambda tbar: 0.7, lambda tbar: 0.7 * (1.0 + tbar / 10.0))
    for lumped, damping in ((False, dampings[0]), (True, dampings[0]), (False, dampings[1])):
        c_si = (_damping_si(0.7) if damping is dampings[0] else
                (lambda t_s: _damping_si(0.7 * (1.0 + S100.time_to_nondim(t_s) / 10.0))))
        load = TipLoad(added_mass_kg=_added_mass_kg(3.0), damping_n_s_m=c_si)
        tether = Tether(d, disc, lumped_mass=lumped, load=load)
        refs = []
        for t in times:
            ell, ld, ldd = (float(x) for x in d.state_nondim(t))
            ref = fem.matrices(disc, ell, ld, ldd, S100.Ft, S100.mt, lumped_mass=lumped,
                               tip_added_mass=3.0, tip_damping=damping(t))
            refs.append(tuple(ref))
            for a, b in zip(tether.matrices_nondim(t), ref, strict=True):
                np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-13)
        # many instants at once: stacks (len(t), 3, n)
        many = tether.matrices_nondim(np.array(times))
        for i in range(len(times)):
            for a, b in zip(many, refs[i], strict=True):
                np.testing.assert_allclose(a[i], b, rtol=1e-13, atol=1e-13)
        # combinations sum_j w[r, j, 0] M_j + w[r, j, 1] G_j + w[r, j, 2] K_j, as terms
        w = rng.standard_normal((4, len(times), 3))
        w[1, :, 1:] = 0.0                                # a pure-mass row
        w[2, 1] = 0.0                                    # an instant left out of a row
        rows = [tuple((j, *w[r, j]) for j in range(len(times)) if np.any(w[r, j]))
                for r in range(4)]
        out = tether.combine_nondim(times, rows)
        assert out.shape == (4, 3, disc.n)
        for r in range(4):
            ref = sum(w[r, j, c] * refs[j][c] for j in range(len(times)) for c in range(3))
            np.testing.assert_allclose(out[r], ref, rtol=1e-13,
                                       atol=1e-13 * np.max(np.abs(ref)))
        # energies at the output times: 1/2 v^T M v and 1/2 q^T K q, dense algebra
        rng3 = np.random.default_rng(3)
        q0, v0 = 1e-3 * rng3.standard_normal((2, disc.n, 2))
        sol = simulate(tether, _si_q(q0), _si_v(v0), t_span_s=(0.0, _si_t(4.0)),
                       t_eval_s=_si_t(np.array([0.0, 1.5, 4.0])), slope_limit_rad=None)
        for i, t in enumerate(sol.t_nondim):
            ell, ld, ldd = (float(x) for x in d.state_nondim(t))
            M, _, K = (banded.to_dense(a) for a in fem.matrices(
                disc, ell, ld, ldd, S100.Ft, S100.mt, lumped_mass=lumped, tip_added_mass=3.0))
            q, v = sol.q_nondim[i], sol.v_nondim[i]
            np.testing.assert_allclose(sol.kinetic_nondim[i],
                                       0.5 * np.sum(v * (M @ v), axis=0), rtol=1e-13)
            np.testing.assert_allclose(sol.potential_nondim[i],
                                       0.5 * np.sum(q * (K @ q), axis=0), rtol=1e-13)
        # the SI views are the same numbers times the scales
        np.testing.assert_allclose(sol.kinetic_j, sol.kinetic_nondim * S100.energy_scale,
                                   rtol=1e-15)
        np.testing.assert_allclose(sol.deflection_m, sol.q_nondim * S100.reference_length,
                                   rtol=1e-15)
        np.testing.assert_allclose(sol.velocity_m_s, sol.v_nondim * S100.wave_speed,
                                   rtol=1e-15)


@pytest.mark.parametrize(("method", "order", "steps"), [
    ("gauss4", 4, (8, 16, 32)),
    ("newmark", 2, (32, 64, 128)),
    ("central", 2, (800, 1600, 3200)),     # below the stability limit
    ("galpha", 2, (32, 64, 128)),
])
def test_order_fixed_length_against_exact_mode(method, order, steps):
    tether, phi, w, _ = _fixed_length_mode(lumped=method == "central")
    period = 2 * math.pi / w
    T = 2.25 * period          # |sin(w T)| = 1: a phase error shows at first order
    errs = []
    for m in steps:
        sol = simulate(tether, _si_q(phi), method=method, step_s=_si_t(period / m),
                       t_span_s=(0.0, _si_t(T)), t_eval_s=[_si_t(T)])
        errs.append(np.max(np.abs(sol.q_nondim[-1, :, 0] - phi * math.cos(w * T))))
    p = _observed_order(errs)
    assert np.all(np.abs(p - order) < 0.3), (errs, p)


@pytest.mark.parametrize(("method", "order", "dts"), [
    ("gauss4", 4, (4.0, 2.0, 1.0)),
    ("newmark", 2, (1.0, 0.5, 0.25)),
    ("galpha", 2, (1.0, 0.5, 0.25)),
])
def test_order_deploying_against_refined_run(method, order, dts):
    # l, ldot and lddot all change: the matrices are re-assembled within each step
    d = constant_acceleration(S100, acceleration_m_s2=0.05, duration_s=S100.time_to_si(120.0),
                              initial_rate_m_s=1.0)
    tether = Tether(d, 8)
    y0, u0 = mode(tether, mode=1, tip_amplitude_m=1.0)
    T = [_si_t(120.0)]
    ref = simulate(tether, y0, u0, method="gauss4", step_s=_si_t(0.125),
                   t_eval_s=T).q_nondim[-1]
    errs = [np.max(np.abs(simulate(tether, y0, u0, method=method, step_s=_si_t(h),
                                   t_eval_s=T).q_nondim[-1] - ref)) for h in dts]
    p = _observed_order(errs)
    assert np.all(np.abs(p - order) < 0.3), (errs, p)


def test_explicit_and_implicit_agree_on_deployment():
    d = constant_rate(S100, rate_m_s=5.0, duration_s=S100.time_to_si(150.0))
    tether = Tether(d, 10, lumped_mass=True)
    y0, u0 = mode(tether, mode=1, tip_amplitude_m=1.0)
    te = _si_t(np.linspace(0.0, 150.0, 301))
    ref = simulate(tether, y0, u0, rtol=1e-10, t_eval_s=te).tip_nondim[:, 0]
    sol = simulate(tether, y0, u0, method="central", t_eval_s=te)
    assert sol.options["lumped_mass"] and sol.nsteps > 0
    err = np.max(np.abs(sol.tip_nondim[:, 0] - ref)) / np.max(np.abs(ref))
    # central differences: frequency error (w h)^2 / 24, accumulated over w T radians;
    # the largest step is the CFL step at the final (longest) length
    M, _, K = fem.matrices(tether.disc, float(d.length_nondim(150.0)),
                           float(d.rate_nondim(150.0)), 0.0,
                           S100.Ft, S100.mt, lumped_mass=True)
    w1 = math.sqrt(sla.eigh(banded.to_dense(K), banded.to_dense(M), eigvals_only=True)[0])
    h = 150.0 / sol.nsteps * 2.0
    bound = w1 * 150.0 * (w1 * h) ** 2 / 24.0
    assert err < 3.0 * bound + 1e-6, (err, bound)


def test_newmark_conserves_energy_at_fixed_length():
    tether, _, _, (M, K) = _fixed_length_mode(n=12)
    rng = np.random.default_rng(1)
    q0 = 1e-3 * rng.standard_normal(12)      # all modes, highest far beyond the step
    v0 = 1e-3 * rng.standard_normal(12)
    sol = simulate(tether, _si_q(q0), _si_v(v0), method="newmark", step_s=_si_t(3.0),
                   slope_limit_rad=None)
    E = sol.total_nondim[:, 0]
    assert abs(E[0] - fem.energies(M, K, q0, v0)[0] - fem.energies(M, K, q0, v0)[1]) \
        < 1e-14 * abs(E[0])
    # exact in exact arithmetic; round-off per step ~ cond(M + dt^2/4 K) * eps
    A = banded.to_dense(M) + 3.0**2 / 4 * banded.to_dense(K)
    tol = 10 * sol.nsteps * np.linalg.cond(A) * np.finfo(float).eps
    assert np.max(np.abs(E - E[0])) < tol * abs(E[0])
    assert tol < 1e-9


def test_galpha_damps_unresolved_modes_by_rho_infinity():
    # the highest mode at omega dt = 100: the amplification matrix has a (nearly double)
    # root of modulus rho_infinity, so over steps 20..40 the amplitude decays by
    # rho^20 times at most the algebraic factor 40/20 of a double root
    d = hold(S100, duration_s=S100.time_to_si(10000.0))
    tether = Tether(d, 10)
    M, _, K = fem.matrices(tether.disc, 1.0, 0.0, 0.0, S100.Ft, S100.mt)
    w2, vec = sla.eigh(banded.to_dense(K), banded.to_dense(M))
    phi, w = vec[:, -1] * 1e-6, math.sqrt(w2[-1])
    span = (0.0, _si_t(40 * 100.0 / w))
    for rho in (0.5, 0.8):
        sol = simulate(tether, _si_q(phi), method="galpha", step_s=_si_t(100.0 / w),
                       rho_infinity=rho, t_span_s=span, slope_limit_rad=None)
        assert sol.nsteps == 40 and sol.options["rho_infinity"] == rho
        A = np.sqrt(sol.total_nondim[:, 0])
        ratio = (A[40] / A[20]) ** (1.0 / 20)
        assert 0.9 * rho < ratio < rho * 2.0 ** (1.0 / 20) * 1.1, (rho, ratio)
    sol = simulate(tether, _si_q(phi), method="newmark", step_s=_si_t(100.0 / w),
                   t_span_s=span, slope_limit_rad=None)
    assert abs(sol.total_nondim[-1, 0] / sol.total_nondim[0, 0] - 1.0) < 1e-10


def test_reference_length_does_not_change_si_results():
    # the same physical ascent from 200 m at 2 m/s, nondimensionalised with two L0
    t_s = np.linspace(0.0, 120.0, 61)
    tips = []
    for L0 in (1.0, 50.0):
        s = table1(reference_length=L0)
        d = constant_rate(s, rate_m_s=2.0, duration_s=120.0, initial_length_m=200.0)
        tether = Tether(d, 12)
        y0, u0 = mode(tether, mode=1, tip_amplitude_m=0.3)
        sol = simulate(tether, y0, u0, rtol=1e-9, t_eval_s=t_s)
        tips.append(sol.tip_deflection_m[:, 0])
    np.testing.assert_allclose(tips[0], tips[1], atol=1e-6 * 0.3)


@pytest.mark.parametrize(("method", "order", "rtols"), [
    ("gauss4", 4, (1e-5, 1e-6, 1e-7)),
    ("newmark", 2, (1e-5, 1e-6, 1e-7)),
])
def test_adaptive_error_follows_rtol(method, order, rtols):
    # one exact mode: with error-per-step control the step is h ~ rtol^(1/(p+1)) and
    # the global error ~ N h^(p+1) ~ rtol^(p/(p+1)): x10^(p/(p+1)) per decade of rtol
    tether, phi, w, _ = _fixed_length_mode()
    te = np.linspace(0.0, 200.0, 401)
    exact = phi[-1] * np.cos(w * te)
    errs = []
    for rtol in rtols:
        sol = simulate(tether, _si_q(phi), method=method, rtol=rtol, t_eval_s=_si_t(te))
        errs.append(np.linalg.norm(sol.tip_nondim[:, 0] - exact) / np.linalg.norm(exact))
    ratio = np.array(errs[:-1]) / np.array(errs[1:])
    expected = 10.0 ** (order / (order + 1))
    assert np.all(ratio > 0.6 * expected) and np.all(ratio < 1.6 * expected), (errs, ratio)


def test_adaptive_error_drops_with_rtol_while_deploying():
    # weakly excited higher modes also set the step here, so only a clear drop is asserted
    d = constant_rate(S100, rate_m_s=5.0, duration_s=S100.time_to_si(400.0))
    tether = Tether(d, 10)
    y0, u0 = mode(tether, mode=1, tip_amplitude_m=1.0)
    te = _si_t(np.linspace(0.0, 400.0, 401))
    ref = simulate(tether, y0, u0, step_s=_si_t(0.1), t_eval_s=te).tip_nondim[:, 0]
    errs = []
    for rtol in (1e-5, 1e-6, 1e-7):
        sol = simulate(tether, y0, u0, rtol=rtol, t_eval_s=te)
        errs.append(np.linalg.norm(sol.tip_nondim[:, 0] - ref) / np.linalg.norm(ref))
    assert errs[0] > 3.0 * errs[1] > 9.0 * errs[2], errs
    assert errs[0] < 1e-3


def test_columns_equal_separate_runs():
    d = constant_rate(S100, rate_m_s=3.0, duration_s=S100.time_to_si(60.0))
    tether = Tether(d, 9)
    y0, u0 = mode(tether, mode=1, tip_amplitude_m=1.0)
    Q = np.stack([y0, -2 * y0, np.zeros(9)], axis=1)
    V = np.stack([u0, -2 * u0, np.zeros(9)], axis=1)
    amps = np.array([0.0, 1e-4, 3e-4])
    c = _damping_si(0.05)
    batched = tether.with_load(TipLoad(force_n=_force_si(lambda t: amps * math.sin(0.2 * t)),
                                       damping_n_s_m=c))
    dt = _si_t(0.5)
    batch = simulate(batched, Q, V, step_s=dt)
    for j in range(3):
        single = tether.with_load(TipLoad(
            force_n=_force_si(lambda t, a=amps[j]: a * math.sin(0.2 * t)), damping_n_s_m=c))
        one = simulate(single, Q[:, j], V[:, j], step_s=dt)
        np.testing.assert_allclose(batch.q_nondim[:, :, j], one.q_nondim[:, :, 0],
                                   rtol=1e-12, atol=1e-17)
        np.testing.assert_allclose(batch.kinetic_nondim[:, j], one.kinetic_nondim[:, 0],
                                   rtol=1e-11, atol=1e-30)
    # adaptive: one step sequence for all columns, each column still within tolerance
    T = [_si_t(60.0)]
    ad = simulate(batched, Q, V, rtol=1e-8, t_eval_s=T)
    ref = simulate(batched, Q, V, step_s=_si_t(0.1), t_eval_s=T)
    np.testing.assert_allclose(ad.q_nondim[-1], ref.q_nondim[-1],
                               atol=1e-5 * np.max(np.abs(ref.q_nondim[-1])))


def test_many_columns_equal_separate_runs():
    # more than 8 columns take the by-diagonals right-hand side
    d = constant_rate(S100, rate_m_s=3.0, duration_s=S100.time_to_si(30.0))
    tether = Tether(d, 6)
    y0, u0 = mode(tether, mode=1, tip_amplitude_m=1.0)
    k = 12
    rng = np.random.default_rng(3)
    c = rng.standard_normal(k)
    amps = 1e-4 * rng.standard_normal(k)
    dt = _si_t(0.5)
    batch = simulate(
        tether.with_load(TipLoad(force_n=_force_si(lambda t: amps * math.sin(0.2 * t)))),
        y0[:, None] * c, u0[:, None] * c, step_s=dt)
    for j in (0, 7, 11):
        single = tether.with_load(TipLoad(
            force_n=_force_si(lambda t, a=amps[j]: a * math.sin(0.2 * t))))
        one = simulate(single, y0 * c[j], u0 * c[j], step_s=dt)
        np.testing.assert_allclose(batch.q_nondim[:, :, j], one.q_nondim[:, :, 0], rtol=0,
                                   atol=1e-12 * np.max(np.abs(one.q_nondim)))


def test_dense_output_and_energies():
    tether, phi, w, (M, K) = _fixed_length_mode()
    te = np.sort(np.random.default_rng(0).uniform(0.0, 150.0, 37))
    te_s = _si_t(te)
    sol = simulate(tether, _si_q(phi), rtol=1e-10, t_eval_s=te_s)
    np.testing.assert_array_equal(sol.t_nondim, S100.time_to_nondim(te_s))
    np.testing.assert_allclose(sol.time_s, te_s, rtol=1e-15)
    exact = phi[None, :] * np.cos(w * te)[:, None]
    assert np.max(np.abs(sol.q_nondim[:, :, 0] - exact)) < 1e-6 * np.max(np.abs(phi))
    vex = -w * phi[None, :] * np.sin(w * te)[:, None]
    assert np.max(np.abs(sol.v_nondim[:, :, 0] - vex)) < 1e-5 * w * np.max(np.abs(phi))
    kin, pot = fem.energies(M, K, sol.q_nondim[5], sol.v_nondim[5])
    np.testing.assert_allclose([sol.kinetic_nondim[5, 0], sol.potential_nondim[5, 0]],
                               [kin[0], pot[0]], rtol=1e-12)
    # with a tip added mass the energies use the mass of the equations
    heavy = tether.with_load(TipLoad(added_mass_kg=_added_mass_kg(10.0)))
    sol2 = simulate(heavy, _si_q(phi), step_s=_si_t(1.0), t_eval_s=[_si_t(3.0)])
    M2, _, K2 = fem.matrices(tether.disc, 1.0, 0.0, 0.0, S100.Ft, S100.mt,
                             tip_added_mass=10.0)
    np.testing.assert_allclose(
        sol2.kinetic_nondim[0],
        fem.energies(M2, K2, sol2.q_nondim[0], sol2.v_nondim[0])[0], rtol=1e-12)


def test_default_output_every_step_and_callback():
    tether, phi, _, _ = _fixed_length_mode()
    calls = []
    T_s = _si_t(50.0)
    sol = simulate(tether, _si_q(phi), t_span_s=(0.0, T_s),
                   callback=lambda t, f: calls.append((t, f)))
    assert sol.status == 0 and sol.success
    # adaptive gauss4 records both halves of each (doubled) step
    assert len(calls) == sol.nsteps and sol.t_nondim.size - 1 == 2 * sol.nsteps
    assert sol.t_nondim[-1] == S100.time_to_nondim(T_s)
    # the callback's time is in seconds: the end of the span, up to the round trip
    assert calls[-1][0] == pytest.approx(T_s, rel=1e-15) and calls[-1][1] == 1.0
    assert sol.time_s[-1] == pytest.approx(T_s, rel=1e-15)
    assert sol.method == "gauss4" and sol.options["rtol"] == 1e-6
    nt = sol.t_nondim.size
    assert sol.q_nondim.shape == sol.deflection_m.shape == (nt, 10, 1)
    assert sol.kinetic_nondim.shape == sol.total_j.shape == (nt, 1)
    assert sol.tether is tether and sol.disc is tether.disc
    assert sol.deployment is tether.deployment


def test_slope_limit_event_on_linear_ramp():
    # quasi-static ramp q = K^-1 (f0 + beta t) solves M q'' + K q = f exactly (G = 0),
    # so the time the slope reaches the limit is known in closed form
    tether, _, _, (M, K) = _fixed_length_mode()
    f0, beta = 1e-3, 4e-4
    e = np.zeros(10)
    e[-1] = 1.0
    u = np.linalg.solve(banded.to_dense(K), e)
    s1 = np.max(np.abs(np.diff(np.concatenate([[0.0], u])) / tether.disc.mesh.h))
    limit = 0.05
    t_star = (limit / s1 - f0) / beta
    assert 0 < t_star < 200.0
    ramp = tether.with_load(TipLoad(force_n=_force_si(lambda t: f0 + beta * t)))
    for method in ("gauss4", "newmark"):
        sol = simulate(ramp, _si_q(f0 * u), _si_v(beta * u), method=method, rtol=1e-8,
                       slope_limit_rad=limit)
        assert sol.status == 1 and sol.event == "slope_limit"
        assert abs(sol.event_time_s - _si_t(t_star)) < 1e-6 * _si_t(t_star)
        assert sol.time_s[-1] == sol.event_time_s
        assert "rad" in sol.message and " s" in sol.message


def test_length_floor_event():
    s = S100
    d = constant_rate(s, rate_m_s=-1.0, duration_s=50.0, initial_length_m=100.0)
    tether = Tether(d, 8)
    y0, u0 = mode(tether, mode=1, tip_amplitude_m=0.5)
    sol = simulate(tether, y0, u0, length_floor_m=60.0)
    assert sol.status == 1 and sol.event == "length_floor"
    assert abs(sol.event_time_s - 40.0) < 1e-9 * 40.0
    assert abs(sol.time_s[-1] - 40.0) < 1e-9 * 40.0
    assert "60 m" in sol.message


def test_non_finite_state_is_reported():
    tether, phi, _, _ = _fixed_length_mode(lumped=True)
    M, _, K = fem.matrices(tether.disc, 1.0, 0.0, 0.0, S100.Ft, S100.mt, lumped_mass=True)
    wmax = math.sqrt(np.max(sla.eigh(banded.to_dense(K), banded.to_dense(M),
                                     eigvals_only=True)))
    dt = _si_t(3.0 * 2.0 / wmax)
    sol = simulate(tether, _si_q(phi), method="central", step_s=dt, slope_limit_rad=None)
    # the blow-up is stopped while still finite, beyond limits.GROWTH_LIMIT lengths
    assert sol.status == -1 and not sol.success and sol.event == "exploded"
    assert "node" in sol.message and " s" in sol.message and "stability limit" in sol.message
    assert np.all(np.isfinite(sol.q_nondim))
    # with the slope check on, the same blow-up stops cleanly at the small-slope limit
    sol2 = simulate(tether, _si_q(phi), method="central", step_s=dt)
    assert sol2.status == 1 and sol2.event == "slope_limit"


def test_step_underflow_is_reported():
    # a tolerance below round-off cannot be met: the step shrinks until it underflows
    tether, phi, _, _ = _fixed_length_mode()
    sol = simulate(tether, _si_q(phi), rtol=1e-20, atol=1e-40)
    assert sol.status == -1 and sol.event == "step_underflow"
    assert "node" in sol.message and " s" in sol.message and "round-off" in sol.message


def test_resolve_modes_caps_the_step():
    tether, phi, _, _ = _fixed_length_mode()
    M, _, K = fem.matrices(tether.disc, 1.0, 0.0, 0.0, S100.Ft, S100.mt)
    w3 = math.sqrt(sla.eigh(banded.to_dense(K), banded.to_dense(M), eigvals_only=True)[2])
    sol = simulate(tether, _si_q(phi), rtol=1e-3, t_span_s=(0.0, _si_t(100.0)),
                   resolve_modes=3, steps_per_period=10.0)
    assert np.max(np.diff(sol.t_nondim)) <= 2 * math.pi / w3 / 10.0 * (1 + 1e-12)


# ------------------------------------------------------------- method-agnostic driver
class _RenamedNewmark(Newmark):
    """Newmark under another name: the driver must not special-case the built-ins."""

    name = "renamed_newmark"
    description = "Newmark average acceleration, registered under another name"


class _SymplecticEuler(Stepper):
    """Semi-implicit Euler (``v1 = v + h a(t, q, v)``, ``q1 = q + h v1``): order 1,
    explicit, no error estimate (fixed steps only), no acceleration state."""

    name = "symplectic_euler"
    description = "semi-implicit Euler (order 1, explicit; a test stepper)"
    order = 1

    def attempt(self, t, h, q, v, a, adaptive):
        acc = self.start(t, q, v)                        # M^-1 (f - G v - K q), one solve
        v1 = v + h * acc
        q1 = q + h * v1
        return Attempt(q1, v1, None, [(t, q, v, None, t + h, q1, v1, None)], 1)


def test_driver_runs_any_registered_stepper(monkeypatch):
    monkeypatch.setitem(STEPPERS, _RenamedNewmark.name, _RenamedNewmark)
    monkeypatch.setitem(STEPPERS, _SymplecticEuler.name, _SymplecticEuler)
    tether, phi, w, _ = _fixed_length_mode()
    period = 2 * math.pi / w
    T = 2.25 * period
    span, te = (0.0, _si_t(T)), _si_t(np.linspace(0.0, T, 7))
    # a renamed built-in gives the built-in's run, fixed and adaptive
    for kw in (dict(step_s=_si_t(period / 40)), dict(rtol=1e-7)):
        ref = simulate(tether, _si_q(phi), method="newmark", t_span_s=span, t_eval_s=te, **kw)
        sol = simulate(tether, _si_q(phi), method=_RenamedNewmark.name, t_span_s=span,
                       t_eval_s=te, **kw)
        assert sol.method == _RenamedNewmark.name and sol.status == 0
        assert sol.nsteps == ref.nsteps and sol.nsolves == ref.nsolves
        np.testing.assert_array_equal(sol.q_nondim, ref.q_nondim)
        np.testing.assert_array_equal(sol.v_nondim, ref.v_nondim)
    # a new method: first order against the exact mode, with dense output and energies
    errs = []
    for m in (800, 1600, 3200):                         # below h omega_max = 2
        sol = simulate(tether, _si_q(phi), method=_SymplecticEuler.name,
                       step_s=_si_t(period / m), t_span_s=span, t_eval_s=[_si_t(T)])
        assert sol.status == 0 and sol.nsteps == math.ceil(2.25 * m - 1e-9)
        assert sol.nsolves == sol.nsteps + 1 and np.all(np.isfinite(sol.total_nondim))
        errs.append(np.max(np.abs(sol.q_nondim[-1, :, 0] - phi * math.cos(w * T))))
    p = _observed_order(errs)
    assert np.all(np.abs(p - 1.0) < 0.3), (errs, p)
    # the registration is temporary
    monkeypatch.undo()
    with pytest.raises(InputError, match="unknown method"):
        simulate(tether, _si_q(phi), method=_SymplecticEuler.name, t_span_s=span)


# ------------------------------------------------------------------------ bad inputs
@pytest.mark.parametrize(("kwargs", "words"), [
    (dict(method="rk4"), "unknown method"),
    (dict(deflection_m=np.zeros(7)), "shape"),
    (dict(deflection_m=np.full(10, np.nan)), "non-finite"),
    (dict(deflection_m=None, velocity_m_s=np.zeros(10)), "velocity needs a deflection"),
    (dict(t_span_s=(0.0, 1e9)), "horizon"),
    (dict(t_span_s=(1.0, 0.0)), "t_span_s"),
    (dict(t_span_s=5.0), "t_span_s"),
    (dict(step_s=-1.0), "step_s"),
    (dict(max_step_s=0.0), "max_step_s"),
    (dict(length_floor_m=-3.0), "length_floor_m"),
    (dict(rtol=0.0), "rtol"),
    (dict(rtol=-1e-3), "rtol"),
    (dict(t_eval_s=[-5.0, 1.0]), "t_eval"),
    (dict(method="central"), "lumped"),           # the tether has consistent mass
    (dict(resolve_modes=0), "resolve_modes"),
    (dict(method="galpha", rho_infinity=1.5), "rho_infinity"),
])
def test_bad_inputs_raise_one_line(kwargs, words):
    tether, phi, _, _ = _fixed_length_mode()
    y0 = kwargs.pop("deflection_m", _si_q(phi))
    with pytest.raises(InputError) as err:
        simulate(tether, y0, **kwargs)
    msg = str(err.value)
    assert words in msg and "\n" not in msg


def test_simulate_needs_a_tether():
    tether, phi, _, _ = _fixed_length_mode()
    with pytest.raises(InputError) as err:
        simulate(tether.deployment, _si_q(phi))
    assert "Tether" in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("mesh", [1, 0])
def test_tether_needs_two_elements(mesh):
    d = hold(S100, duration_s=10.0)
    with pytest.raises(InputError) as err:
        Tether(d, mesh)
    assert "\n" not in str(err.value)


def test_tip_recording_equals_the_full_states():
    """record="tip" keeps only the aerostat's row; tip, velocity and energies equal the
    full-state run's (the same steps), and the observer sees every kept row once."""
    d = constant_rate(S100, 0.5, S100.time_to_si(60.0))
    tether = Tether(d, 12)
    y0, v0 = mode(tether, tip_amplitude_m=0.5)
    te = np.linspace(0.0, S100.time_to_si(60.0), 301)
    full = simulate(tether, y0, v0, t_eval_s=te)
    seen = []
    tip = simulate(tether, y0, v0, t_eval_s=te, record="tip",
                   observer=lambda t, q, v: seen.append(np.asarray(t).size))
    assert tip.q_nondim.shape == (te.size, 1, 1) and sum(seen) == te.size
    np.testing.assert_array_equal(tip.tip_nondim, full.tip_nondim)
    np.testing.assert_array_equal(tip.v_nondim[:, -1], full.v_nondim[:, -1])
    np.testing.assert_allclose(tip.total_nondim, full.total_nondim, rtol=1e-14, atol=0)
