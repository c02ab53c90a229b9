"""Time integration: orders of accuracy, invariants, adaptivity, batching, events, inputs.

References are independent of the integrator: the exact modal solution of the discrete
fixed-length system (dense generalized eigen-solve), exactly representable solutions
(a linear ramp), identities (energy of the trapezoidal rule, reference-length
invariance), and refined runs for observed orders.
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
from tetherdyn.integrate import TipLoad, _Model, simulate
from tetherdyn.system import table1

S100 = table1(reference_length=100.0)   # mt = 40: first period ~ 40 time units at l = 1


def _fixed_length_mode(n=10, system=S100, lumped=False):
    """Hold at L0; first mode of the discrete (K, M) from a dense eigen-solve."""
    d = hold(system, duration=system.time_to_si(200.0))
    disc = fem.discretize(n)
    M, _, K = fem.matrices(disc, 1.0, 0.0, 0.0, system.Ft, system.mt, lumped=lumped)
    w2, vec = sla.eigh(banded.to_dense(K), banded.to_dense(M))
    phi = vec[:, 0] / vec[-1, 0] * 0.01
    return d, disc, phi, math.sqrt(w2[0]), (M, K)


def _observed_order(errors, ratio=2.0):
    e = np.asarray(errors)
    return np.log(e[:-1] / e[1:]) / math.log(ratio)


def test_fast_matrices_equal_fem_matrices():
    disc = fem.discretize(7)
    d = constant_acceleration(S100, 0.3, 50.0, initial_rate=2.0)
    for lumped in (False, True):
        load = TipLoad(added_mass=3.0, damping=0.7)
        m = _Model(d, disc, lumped, load, 1)
        for t in (0.0, 1.3, 7.9):
            ell, ld, ldd = (float(x) for x in d.state(t))
            ref = fem.matrices(disc, ell, ld, ldd, S100.Ft, S100.mt, lumped=lumped,
                               tip_added_mass=3.0, tip_damping=0.7)
            for a, b in zip(m.matrices(t), ref, strict=True):
                np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-13)
        # energies at the output times: 1/2 v^T M v and 1/2 q^T K q, dense algebra
        rng = np.random.default_rng(3)
        q0, v0 = 1e-3 * rng.standard_normal((2, disc.n, 2))
        sol = simulate(d, q0, v0, disc=disc, t_span=(0.0, 4.0), t_eval=[0.0, 1.5, 4.0],
                       lumped=lumped, load=load, slope_limit=None)
        for i, t in enumerate(sol.t):
            ell, ld, ldd = (float(x) for x in d.state(t))
            M, _, K = (banded.to_dense(a) for a in fem.matrices(
                disc, ell, ld, ldd, S100.Ft, S100.mt, lumped=lumped, tip_added_mass=3.0))
            q, v = sol.q[i], sol.v[i]
            np.testing.assert_allclose(sol.kinetic[i], 0.5 * np.sum(v * (M @ v), axis=0),
                                       rtol=1e-13)
            np.testing.assert_allclose(sol.potential[i], 0.5 * np.sum(q * (K @ q), axis=0),
                                       rtol=1e-13)


@pytest.mark.parametrize(("method", "order", "steps"), [
    ("gauss4", 4, (8, 16, 32)),
    ("newmark", 2, (32, 64, 128)),
    ("central", 2, (800, 1600, 3200)),     # below the stability limit
    ("galpha", 2, (32, 64, 128)),
])
def test_order_fixed_length_against_exact_mode(method, order, steps):
    d, disc, phi, w, _ = _fixed_length_mode(lumped=method == "central")
    period = 2 * math.pi / w
    T = 2.25 * period          # |sin(w T)| = 1: a phase error shows at first order
    errs = []
    for m in steps:
        sol = simulate(d, phi, disc=disc, method=method, dt=period / m, t_span=(0.0, T),
                       t_eval=[T])
        errs.append(np.max(np.abs(sol.q[-1, :, 0] - phi * math.cos(w * T))))
    p = _observed_order(errs)
    assert np.all(np.abs(p - order) < 0.3), (errs, p)


@pytest.mark.parametrize(("method", "order", "dts"), [
    ("gauss4", 4, (4.0, 2.0, 1.0)),
    ("newmark", 2, (1.0, 0.5, 0.25)),
    ("galpha", 2, (1.0, 0.5, 0.25)),
])
def test_order_deploying_against_refined_run(method, order, dts):
    # l, ldot and lddot all change: the matrices are re-assembled within each step
    d = constant_acceleration(S100, acceleration=0.05, duration=S100.time_to_si(120.0),
                              initial_rate=1.0)
    disc = fem.discretize(8)
    q0, v0 = mode(d, disc, mode=1, tip_amplitude=1.0)
    T = 120.0
    ref = simulate(d, q0, v0, disc=disc, method="gauss4", dt=0.125, t_eval=[T]).q[-1]
    errs = [np.max(np.abs(simulate(d, q0, v0, disc=disc, method=method, dt=h,
                                   t_eval=[T]).q[-1] - ref)) for h in dts]
    p = _observed_order(errs)
    assert np.all(np.abs(p - order) < 0.3), (errs, p)


def test_explicit_and_implicit_agree_on_deployment():
    d = constant_rate(S100, rate=5.0, duration=S100.time_to_si(150.0))
    disc = fem.discretize(10)
    q0, v0 = mode(d, disc, mode=1, tip_amplitude=1.0, lumped=True)
    te = np.linspace(0.0, 150.0, 301)
    ref = simulate(d, q0, v0, disc=disc, lumped=True, rtol=1e-10, t_eval=te).tip[:, 0]
    sol = simulate(d, q0, v0, disc=disc, method="central", t_eval=te)
    assert sol.options["lumped"] and sol.nsteps > 0
    err = np.max(np.abs(sol.tip[:, 0] - ref)) / np.max(np.abs(ref))
    # central differences: frequency error (w h)^2 / 24, accumulated over w T radians;
    # the largest step is the CFL step at the final (longest) length
    M, _, K = fem.matrices(disc, float(d.length(150.0)), float(d.rate(150.0)), 0.0,
                           S100.Ft, S100.mt, lumped=True)
    w1 = math.sqrt(sla.eigh(banded.to_dense(K), banded.to_dense(M), eigvals_only=True)[0])
    h = 150.0 / sol.nsteps * 2.0
    bound = w1 * 150.0 * (w1 * h) ** 2 / 24.0
    assert err < 3.0 * bound + 1e-6, (err, bound)


def test_newmark_conserves_energy_at_fixed_length():
    d, disc, _, _, (M, K) = _fixed_length_mode(n=12)
    rng = np.random.default_rng(1)
    q0 = 1e-3 * rng.standard_normal(12)      # all modes, highest far beyond the step
    v0 = 1e-3 * rng.standard_normal(12)
    sol = simulate(d, q0, v0, disc=disc, method="newmark", dt=3.0, slope_limit=None)
    E = sol.total[:, 0]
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
    d = hold(S100, duration=S100.time_to_si(10000.0))
    disc = fem.discretize(10)
    M, _, K = fem.matrices(disc, 1.0, 0.0, 0.0, S100.Ft, S100.mt)
    w2, vec = sla.eigh(banded.to_dense(K), banded.to_dense(M))
    phi, w = vec[:, -1] * 1e-6, math.sqrt(w2[-1])
    span = (0.0, 40 * 100.0 / w)
    for rho in (0.5, 0.8):
        sol = simulate(d, phi, disc=disc, method="galpha", dt=100.0 / w, rho_infinity=rho,
                       t_span=span, slope_limit=None)
        A = np.sqrt(sol.total[:, 0])
        ratio = (A[40] / A[20]) ** (1.0 / 20)
        assert 0.9 * rho < ratio < rho * 2.0 ** (1.0 / 20) * 1.1, (rho, ratio)
    sol = simulate(d, phi, disc=disc, method="newmark", dt=100.0 / w, t_span=span,
                   slope_limit=None)
    assert abs(sol.total[-1, 0] / sol.total[0, 0] - 1.0) < 1e-10


def test_reference_length_does_not_change_si_results():
    # the same physical ascent from 200 m at 2 m/s, nondimensionalised with two L0
    t_s = np.linspace(0.0, 120.0, 61)
    tips = []
    for L0 in (1.0, 50.0):
        s = table1(reference_length=L0)
        d = constant_rate(s, rate=2.0, duration=120.0, initial_length=200.0)
        q0, v0 = mode(d, 12, mode=1, tip_amplitude=0.3)
        sol = simulate(d, q0, v0, disc=12, rtol=1e-9, t_eval=s.time_to_nondim(t_s))
        tips.append(s.length_to_si(sol.tip[:, 0]))
    np.testing.assert_allclose(tips[0], tips[1], atol=1e-6 * 0.3)


@pytest.mark.parametrize(("method", "order", "rtols"), [
    ("gauss4", 4, (1e-5, 1e-6, 1e-7)),
    ("newmark", 2, (1e-5, 1e-6, 1e-7)),
])
def test_adaptive_error_follows_rtol(method, order, rtols):
    # one exact mode: with error-per-step control the step is h ~ rtol^(1/(p+1)) and
    # the global error ~ N h^(p+1) ~ rtol^(p/(p+1)): x10^(p/(p+1)) per decade of rtol
    d, disc, phi, w, _ = _fixed_length_mode()
    te = np.linspace(0.0, 200.0, 401)
    exact = phi[-1] * np.cos(w * te)
    errs = []
    for rtol in rtols:
        sol = simulate(d, phi, disc=disc, method=method, rtol=rtol, t_eval=te)
        errs.append(np.linalg.norm(sol.tip[:, 0] - exact) / np.linalg.norm(exact))
    ratio = np.array(errs[:-1]) / np.array(errs[1:])
    expected = 10.0 ** (order / (order + 1))
    assert np.all(ratio > 0.6 * expected) and np.all(ratio < 1.6 * expected), (errs, ratio)


def test_adaptive_error_drops_with_rtol_while_deploying():
    # weakly excited higher modes also set the step here, so only a clear drop is asserted
    d = constant_rate(S100, rate=5.0, duration=S100.time_to_si(400.0))
    disc = fem.discretize(10)
    q0, v0 = mode(d, disc, mode=1, tip_amplitude=1.0)
    te = np.linspace(0.0, 400.0, 401)
    ref = simulate(d, q0, v0, disc=disc, dt=0.1, t_eval=te).tip[:, 0]
    errs = []
    for rtol in (1e-5, 1e-6, 1e-7):
        sol = simulate(d, q0, v0, disc=disc, rtol=rtol, t_eval=te)
        errs.append(np.linalg.norm(sol.tip[:, 0] - ref) / np.linalg.norm(ref))
    assert errs[0] > 3.0 * errs[1] > 9.0 * errs[2], errs
    assert errs[0] < 1e-3


def test_columns_equal_separate_runs():
    d = constant_rate(S100, rate=3.0, duration=S100.time_to_si(60.0))
    disc = fem.discretize(9)
    q0, v0 = mode(d, disc, mode=1, tip_amplitude=1.0)
    Q = np.stack([q0, -2 * q0, np.zeros(9)], axis=1)
    V = np.stack([v0, -2 * v0, np.zeros(9)], axis=1)
    amps = np.array([0.0, 1e-4, 3e-4])
    load = TipLoad(force=lambda t: amps * math.sin(0.2 * t), damping=0.05)
    batch = simulate(d, Q, V, disc=disc, dt=0.5, load=load)
    for j in range(3):
        one = simulate(d, Q[:, j], V[:, j], disc=disc, dt=0.5,
                       load=TipLoad(force=lambda t, a=amps[j]: a * math.sin(0.2 * t),
                                    damping=0.05))
        np.testing.assert_allclose(batch.q[:, :, j], one.q[:, :, 0], rtol=1e-12, atol=1e-17)
        np.testing.assert_allclose(batch.kinetic[:, j], one.kinetic[:, 0], rtol=1e-11,
                                   atol=1e-30)
    # adaptive: one step sequence for all columns, each column still within tolerance
    ad = simulate(d, Q, V, disc=disc, rtol=1e-8, load=load, t_eval=[60.0])
    ref = simulate(d, Q, V, disc=disc, dt=0.1, load=load, t_eval=[60.0])
    np.testing.assert_allclose(ad.q[-1], ref.q[-1], atol=1e-5 * np.max(np.abs(ref.q[-1])))


def test_many_columns_equal_separate_runs():
    # more than 8 columns take the by-diagonals right-hand side
    d = constant_rate(S100, rate=3.0, duration=S100.time_to_si(30.0))
    disc = fem.discretize(6)
    q0, v0 = mode(d, disc, mode=1, tip_amplitude=1.0)
    k = 12
    rng = np.random.default_rng(3)
    c = rng.standard_normal(k)
    amps = 1e-4 * rng.standard_normal(k)
    batch = simulate(d, q0[:, None] * c, v0[:, None] * c, disc=disc, dt=0.5,
                     load=TipLoad(force=lambda t: amps * math.sin(0.2 * t)))
    for j in (0, 7, 11):
        one = simulate(d, q0 * c[j], v0 * c[j], disc=disc, dt=0.5,
                       load=TipLoad(force=lambda t, a=amps[j]: a * math.sin(0.2 * t)))
        np.testing.assert_allclose(batch.q[:, :, j], one.q[:, :, 0], rtol=0,
                                   atol=1e-12 * np.max(np.abs(one.q)))


def test_dense_output_and_energies():
    d, disc, phi, w, (M, K) = _fixed_length_mode()
    te = np.sort(np.random.default_rng(0).uniform(0.0, 150.0, 37))
    sol = simulate(d, phi, disc=disc, rtol=1e-10, t_eval=te)
    np.testing.assert_array_equal(sol.t, te)
    exact = phi[None, :] * np.cos(w * te)[:, None]
    assert np.max(np.abs(sol.q[:, :, 0] - exact)) < 1e-6 * np.max(np.abs(phi))
    vex = -w * phi[None, :] * np.sin(w * te)[:, None]
    assert np.max(np.abs(sol.v[:, :, 0] - vex)) < 1e-5 * w * np.max(np.abs(phi))
    kin, pot = fem.energies(M, K, sol.q[5], sol.v[5])
    np.testing.assert_allclose([sol.kinetic[5, 0], sol.potential[5, 0]], [kin[0], pot[0]],
                               rtol=1e-12)
    # with a tip added mass the energies use the mass of the equations
    load = TipLoad(added_mass=10.0)
    sol2 = simulate(d, phi, disc=disc, dt=1.0, load=load, t_eval=[3.0])
    M2, _, K2 = fem.matrices(disc, 1.0, 0.0, 0.0, S100.Ft, S100.mt, tip_added_mass=10.0)
    np.testing.assert_allclose(sol2.kinetic[0], fem.energies(M2, K2, sol2.q[0], sol2.v[0])[0],
                               rtol=1e-12)


def test_default_output_every_step_and_callback():
    d, disc, phi, _, _ = _fixed_length_mode()
    calls = []
    sol = simulate(d, phi, disc=disc, t_span=(0.0, 50.0),
                   callback=lambda t, f: calls.append((t, f)))
    assert sol.status == 0 and sol.success
    # adaptive gauss4 records both halves of each (doubled) step
    assert len(calls) == sol.nsteps and sol.t.size - 1 == 2 * sol.nsteps
    assert calls[-1] == (50.0, 1.0) and sol.t[-1] == 50.0
    assert sol.method == "gauss4" and sol.options["rtol"] == 1e-6
    assert sol.q.shape == (sol.t.size, 10, 1) and sol.kinetic.shape == (sol.t.size, 1)


def test_slope_limit_event_on_linear_ramp():
    # quasi-static ramp q = K^-1 (f0 + beta t) solves M q'' + K q = f exactly (G = 0),
    # so the time the slope reaches the limit is known in closed form
    d, disc, _, _, (M, K) = _fixed_length_mode()
    f0, beta = 1e-3, 4e-4
    e = np.zeros(10)
    e[-1] = 1.0
    u = np.linalg.solve(banded.to_dense(K), e)
    s1 = np.max(np.abs(np.diff(np.concatenate([[0.0], u])) / disc.mesh.h))
    limit = 0.05
    t_star = (limit / s1 - f0) / beta
    assert 0 < t_star < 200.0
    for method in ("gauss4", "newmark"):
        sol = simulate(d, f0 * u, beta * u, disc=disc, method=method, rtol=1e-8,
                       load=TipLoad(force=lambda t: f0 + beta * t), slope_limit=limit)
        assert sol.status == 1 and sol.event == "slope_limit"
        assert abs(sol.t_event - t_star) < 1e-6 * t_star
        assert sol.t[-1] == sol.t_event and "rad" in sol.message and " s" in sol.message


def test_length_floor_event():
    s = S100
    d = constant_rate(s, rate=-1.0, duration=50.0, initial_length=100.0)
    q0, v0 = mode(d, 8, mode=1, tip_amplitude=0.5)
    sol = simulate(d, q0, v0, disc=8, length_floor=0.6)
    assert sol.status == 1 and sol.event == "length_floor"
    assert abs(s.time_to_si(sol.t_event) - 40.0) < 1e-9 * 40.0
    assert abs(s.time_to_si(sol.t[-1]) - 40.0) < 1e-9 * 40.0
    assert "60 m" in sol.message


def test_non_finite_state_is_reported():
    d, disc, phi, _, _ = _fixed_length_mode()
    M, _, K = fem.matrices(disc, 1.0, 0.0, 0.0, S100.Ft, S100.mt, lumped=True)
    wmax = math.sqrt(np.max(sla.eigh(banded.to_dense(K), banded.to_dense(M),
                                     eigvals_only=True)))
    sol = simulate(d, phi, disc=disc, method="central", dt=3.0 * 2.0 / wmax,
                   slope_limit=None)
    assert sol.status == -1 and not sol.success and sol.event == "non_finite"
    assert "node" in sol.message and " s" in sol.message and "stability limit" in sol.message
    assert np.all(np.isfinite(sol.q))
    # with the slope check on, the same blow-up stops cleanly at the small-slope limit
    sol2 = simulate(d, phi, disc=disc, method="central", dt=3.0 * 2.0 / wmax)
    assert sol2.status == 1 and sol2.event == "slope_limit"


def test_step_underflow_is_reported():
    # a tolerance below round-off cannot be met: the step shrinks until it underflows
    d, disc, phi, _, _ = _fixed_length_mode()
    sol = simulate(d, phi, disc=disc, rtol=1e-20, atol=1e-40)
    assert sol.status == -1 and sol.event == "step_underflow"
    assert "node" in sol.message and " s" in sol.message and "round-off" in sol.message


def test_resolve_modes_caps_the_step():
    d, disc, phi, _, _ = _fixed_length_mode()
    M, _, K = fem.matrices(disc, 1.0, 0.0, 0.0, S100.Ft, S100.mt)
    w3 = math.sqrt(sla.eigh(banded.to_dense(K), banded.to_dense(M), eigvals_only=True)[2])
    sol = simulate(d, phi, disc=disc, rtol=1e-3, t_span=(0.0, 100.0), resolve_modes=3,
                   steps_per_period=10.0)
    assert np.max(np.diff(sol.t)) <= 2 * math.pi / w3 / 10.0 * (1 + 1e-12)


@pytest.mark.parametrize(("kwargs", "words"), [
    (dict(method="rk4"), "unknown method"),
    (dict(q0=np.zeros(7)), "shape"),
    (dict(q0=np.full(10, np.nan)), "non-finite"),
    (dict(t_span=(0.0, 1e9)), "horizon"),
    (dict(rtol=0.0), "rtol"),
    (dict(rtol=-1e-3), "rtol"),
    (dict(t_eval=[-5.0, 1.0]), "t_eval"),
    (dict(method="central", lumped=False), "lumped"),
    (dict(resolve_modes=0), "resolve_modes"),
    (dict(method="galpha", rho_infinity=1.5), "rho_infinity"),
])
def test_bad_inputs_raise_one_line(kwargs, words):
    d, disc, phi, _, _ = _fixed_length_mode()
    q0 = kwargs.pop("q0", phi)
    with pytest.raises(InputError) as err:
        simulate(d, q0, disc=disc, **kwargs)
    msg = str(err.value)
    assert words in msg and "\n" not in msg


def test_unknown_keyword_is_rejected():
    d, disc, phi, _, _ = _fixed_length_mode()
    with pytest.raises(TypeError):
        simulate(d, phi, disc=disc, rtoll=1e-3)
