"""The compiled kernels (numba) against the pure-NumPy path on the same runs.

Tolerance: a fixed-step run is the same arithmetic in another order, so the paths
agree to a few ulps times the condition of the step matrices, amplified over the run;
``RTOL_FIXED = 1e-10`` relative to the largest deflection holds that with margin
(observed: about 1e-13). An adaptive run's step sizes come from a local error estimate
that is a difference of two solutions (step doubling) or of two accelerations, i.e.
round-off relative to the estimate is amplified by ``|q| / |error|`` ~ ``1 / rtol``:
the step sequences differ at ``~1e-3`` relative, so adaptive runs are compared
step-by-step (one adaptive attempt from the same state: round-off) and, as whole runs,
on a common output grid to the tolerance the run was asked for.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from tetherdyn import initial
from tetherdyn.deployment import start_cruise_stop
from tetherdyn.integrate import STEPPERS, compiled_module, simulate
from tetherdyn.model import Tether, TipLoad
from tetherdyn.system import table1

pytest.importorskip("numba")

from tetherdyn import fem, kernels
from tetherdyn.atmosphere import StandardAtmosphere
from tetherdyn.deployment import constant_acceleration
from tetherdyn.fem import energies
from tetherdyn.nlintegrate import simulate_nonlinear
from tetherdyn.nonlinear import NonlinearTether
from tetherdyn.statics import StaticsProblem
from tetherdyn.tethermodel import HorizontalWind
from tetherdyn.wind import AeroModel, RepresentativeProfile, UniformGust, default_table, tip_load

RTOL_FIXED = 1e-10      # fixed steps: round-off times the condition of the steps
METHODS = ("gauss4", "newmark", "galpha", "central")


def _tether(lumped=True, force=True, n=12):
    s = table1(reference_length=1.0)
    d = start_cruise_stop(s, rate_m_s=1.2, ramp_time_s=60.0, target_length_m=400.0)
    load = TipLoad(force_n=(lambda t: np.array([0.5, -1.0]) * np.sin(0.7 * t))
                   if force else None, damping_n_s_m=0.3)
    tether = Tether(d, mesh=n, lumped_mass=lumped, load=load)
    q0, v0 = initial.mode(tether, mode=1, tip_amplitude_m=0.01)
    return tether, np.stack([q0, -2.0 * q0], axis=1), np.stack([v0, 0.5 * v0], axis=1)


def _close(a, b, rtol, scale=None):
    scale = max(np.max(np.abs(a)), 1e-300) if scale is None else scale
    return np.max(np.abs(a - b)) / scale <= rtol


def _velocity_scale(tether, t, q, v):
    """``max |v| + omega_max max |q|``: the velocity scale of the discrete system (a
    velocity of a step ``v + h a`` carries the round-off of ``a ~ M^-1 K q``)."""
    M, _, K = tether.matrices_nondim(t)
    w2 = np.max((np.abs(K).sum(axis=0)) / np.abs(M[1]))
    return float(np.max(np.abs(v)) + np.sqrt(w2) * np.max(np.abs(q)))


@pytest.mark.parametrize("method", METHODS)
def test_fixed_steps_agree_to_round_off(method):
    tether, q0, v0 = _tether()
    step = 2e-4 if method == "central" else 0.05
    r = [simulate(tether, q0, v0, method=method, step_s=step, t_span_s=(0.0, 10.0),
                  kernels=k) for k in ("numpy", "numba")]
    assert r[0].status == r[1].status == 0
    assert r[0].nsteps == r[1].nsteps
    np.testing.assert_array_equal(r[0].t_nondim, r[1].t_nondim)
    assert _close(r[0].q_nondim, r[1].q_nondim, RTOL_FIXED)
    assert _close(r[0].v_nondim, r[1].v_nondim, RTOL_FIXED)
    assert r[0].options["kernels"] == "numpy" and r[1].options["kernels"] == "numba"


@pytest.mark.parametrize("method", ["gauss4", "newmark", "galpha"])
@pytest.mark.parametrize("lumped", [False, True])
def test_one_adaptive_attempt_agrees_to_round_off(method, lumped):
    tether, q0, v0 = _tether(lumped=lumped)
    t, h = 3.0, 0.2
    att = []
    for k in ("numpy", "numba"):
        st = STEPPERS[method](tether, 2, kernels=compiled_module(k))
        a = st.start(t, q0, v0)
        att.append(st.attempt(t, h, q0, v0, a, True))
    a, b = att
    assert _close(a.q, b.q, RTOL_FIXED)
    assert _close(a.v, b.v, RTOL_FIXED, _velocity_scale(tether, t, q0, v0))
    scale = np.max(np.abs(a.q))
    assert np.max(np.abs(a.error_q - b.error_q)) <= RTOL_FIXED * scale
    assert a.nsolves == b.nsolves


@pytest.mark.parametrize("method", ["gauss4", "newmark", "galpha"])
def test_adaptive_runs_agree_to_the_tolerance(method):
    tether, q0, v0 = _tether(lumped=False)
    te = np.linspace(0.0, 10.0, 41)
    rtol = 1e-8
    r = [simulate(tether, q0, v0, method=method, rtol=rtol, t_span_s=(0.0, 10.0),
                  t_eval_s=te, kernels=k) for k in ("numpy", "numba")]
    assert r[0].status == r[1].status == 0
    assert abs(r[0].nsteps - r[1].nsteps) <= max(2, r[0].nsteps // 50)
    assert _close(r[0].q_nondim, r[1].q_nondim, 1e3 * rtol)


def test_adaptive_central_and_single_column_no_force():
    tether, q0, v0 = _tether(force=False)
    r = [simulate(tether, q0[:, 0], v0[:, 0], method="central", t_span_s=(0.0, 2.0),
                  kernels=k) for k in ("numpy", "numba")]
    assert r[0].nsteps == r[1].nsteps
    assert _close(r[0].q_nondim, r[1].q_nondim, RTOL_FIXED)


def test_slope_event_and_hermite_output_agree():
    tether, q0, v0 = _tether(lumped=False)
    te = np.linspace(0.0, 5.0, 23)
    dq = np.abs(np.diff(np.vstack([np.zeros((1, 2)), q0]), axis=0)) / tether.mesh.h[:, None]
    limit = 1.001 * float(dq.max()) / tether.state_nondim(0.0)[0]
    r = [simulate(tether, q0, v0, step_s=0.05, t_span_s=(0.0, 5.0), t_eval_s=te,
                  slope_limit_rad=limit, kernels=k) for k in ("numpy", "numba")]
    assert r[0].event == r[1].event
    assert r[0].q_nondim.shape == r[1].q_nondim.shape
    assert _close(r[0].q_nondim, r[1].q_nondim, RTOL_FIXED)
    if r[0].event_time_s is not None:
        assert abs(r[0].event_time_s - r[1].event_time_s) <= 1e-8 * r[0].event_time_s


def test_kernel_option_is_checked():
    tether, q0, v0 = _tether()
    with pytest.raises(Exception, match="kernels"):
        simulate(tether, q0, v0, step_s=0.1, t_span_s=(0.0, 1.0), kernels="fortran")


# ------------------------------------------------ the fused attempt and its inputs
def test_instants_evaluate_the_model_coefficients():
    tether, _, _ = _tether()
    _, brk, poly, par = tether.kernel_parts_nondim()
    t0, t1 = tether.deployment.horizon_nondim
    ts = np.concatenate([np.linspace(t0 - 1.0, t1 + 1.0, 37), tether.deployment.ppoly.x])
    got = kernels.instants(ts, brk, poly, par)
    want = tether.instant_coefficients_nondim(ts)
    np.testing.assert_allclose(got, want, rtol=1e-14, atol=0.0)


def _stage_condition(stepper, t, h):
    """2-norm condition number of the 2n x 2n Gauss stage matrix at ``(t, h)``, formed by
    the NumPy route (its LAPACK gbsv storage, entry ``(r, c)`` at ``ab[c, 6 + r - c]``)."""
    n = stepper.n
    c = 0.5 + np.array([-1.0, 1.0]) * np.sqrt(3.0) / 6.0
    out = stepper.m.combine_nondim(list(t + c * h), stepper._weights(h)).reshape(8, 3 * n)
    ab = np.zeros((2 * n, 10))
    ab.ravel()[stepper.scatter] = out[:4].ravel()
    dense = np.zeros((2 * n, 2 * n))
    for col in range(2 * n):
        for row in range(max(0, col - 3), min(2 * n, col + 4)):
            dense[row, col] = ab[col, 6 + row - col]
    return float(np.linalg.cond(dense))


@pytest.mark.parametrize("adaptive", [False, True])
def test_fused_attempt_equals_the_numpy_attempt(adaptive):
    """One compiled gauss4 attempt (one call: coefficients, stage matrices, banded
    elimination) against the NumPy route (formed rows, LAPACK gbsv) from the same state.

    Both solve the same stage systems, formed in another order, by backward-stable
    elimination with partial pivoting: the solutions differ by at most about
    ``eps cond(A)`` relative (forward error of a perturbation of ``O(eps |A|)``), with
    ``cond`` the stage matrix's condition number (about 6e4 here, so ~1e-11; the
    velocity measured on the discrete system's velocity scale). A factor 8 covers the
    growth constants of the elimination. Step doubling's error estimate is a difference
    of two such solutions: the same bound, relative to the state."""
    tether, q0, v0 = _tether()
    fused_st = STEPPERS["gauss4"](tether, 2, kernels=compiled_module("numba"))
    numpy_st = STEPPERS["gauss4"](tether, 2, kernels=None)
    assert fused_st._kparts is not None
    t, h = 3.0, 0.2
    fused = fused_st.attempt(t, h, q0, v0, None, adaptive)
    rows = numpy_st.attempt(t, h, q0, v0, None, adaptive)
    conds = [_stage_condition(numpy_st, t, h)]
    if adaptive:
        conds += [_stage_condition(numpy_st, t, 0.5 * h),
                  _stage_condition(numpy_st, t + 0.5 * h, 0.5 * h)]
    tol = 8 * np.finfo(float).eps * max(conds)
    assert 1e-13 < tol < 1e-9          # the bound is informative at this conditioning
    assert fused.nsolves == rows.nsolves
    assert _close(fused.q, rows.q, tol)
    assert _close(fused.v, rows.v, tol, _velocity_scale(tether, t, q0, v0))
    for a, b in zip(fused.segments, rows.segments, strict=True):
        assert a[0] == b[0] and a[4] == b[4]
        assert _close(a[5], b[5], tol)
    if adaptive:
        assert np.max(np.abs(fused.error_q - rows.error_q)) <= tol * np.max(np.abs(rows.q))


def test_time_dependent_damping_takes_the_given_coefficients():
    s = table1(reference_length=1.0)
    d = start_cruise_stop(s, rate_m_s=1.2, ramp_time_s=60.0, target_length_m=400.0)
    tether = Tether(d, mesh=10, load=TipLoad(damping_n_s_m=lambda t: 0.3 + 0.01 * t,
                                             force_n=lambda t: 0.2 * np.sin(t)))
    assert tether.kernel_parts_nondim() is None
    q0, v0 = initial.mode(tether, mode=1, tip_amplitude_m=0.01)
    r = [simulate(tether, q0, v0, step_s=0.05, t_span_s=(0.0, 5.0), kernels=k)
         for k in ("numpy", "numba")]
    assert r[0].nsteps == r[1].nsteps
    assert _close(r[0].q_nondim, r[1].q_nondim, RTOL_FIXED)
    assert _close(r[0].kinetic_nondim, r[1].kinetic_nondim, RTOL_FIXED)


def test_energies_kernel_matches_fem():
    tether, q0, v0 = _tether(lumped=False)
    rng = np.random.default_rng(1)
    ts = np.linspace(0.0, 5.0, 7)
    Q = rng.standard_normal((7, tether.n, 2))
    V = rng.standard_normal((7, tether.n, 2))
    M, _, K = tether.matrices_nondim(ts)
    want = energies(M, K, Q, V)
    got = kernels.energies(*tether.kernel_parts_nondim(), ts, Q, V)
    for g, w in zip(got, want, strict=True):
        np.testing.assert_allclose(g, w, rtol=1e-11, atol=1e-13 * np.max(np.abs(w)))


def test_vectorised_wind_force_equals_the_instants():
    s = table1(reference_length=1.0)
    d = start_cruise_stop(s, rate_m_s=1.2, ramp_time_s=60.0, target_length_m=4000.0)
    for wind in (UniformGust(np.array([1.0, 2.0, 0.5]), np.array([0.01, 0.02, 0.05])),
                 default_table() + UniformGust(np.array([1.0, 2.0, 0.5]),
                                               np.array([0.01, 0.02, 0.05])),
                 default_table()):
        tether = Tether(d, mesh=8, load=tip_load(AeroModel("paper"), wind, d))
        ts = np.linspace(0.5, 2000.0, 6)
        got = tether.tip_forces_nondim(ts, 3)
        want = np.array([np.broadcast_to(tether.tip_force_nondim(t, 3), (3,)) for t in ts])
        np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-300)
    assert Tether(d, mesh=8).tip_forces_nondim(ts, 3) is None


# ------------------------------------------------ the nonlinear tether's kernels
def _nonlinear_pair(ground: bool = False, *, mesh=9, lumped_mass: bool = False,
                    diameter_m: float = 0.03):
    s = table1(reference_length=800.0)
    p = StaticsProblem.from_system(s, axial_stiffness_n=5e7, diameter_m=diameter_m,
                                   wind=HorizontalWind(RepresentativeProfile(), 250.0),
                                   atmosphere=StandardAtmosphere())
    dep = constant_acceleration(s, 0.05, 60.0, 3000.0, 1.2)
    extra = {"ground_stiffness_n_m2": 4e3, "ground_damping_n_s_m2": 200.0} if ground else {}
    m = NonlinearTether(p, dep, mesh=mesh, internal_damping_n_s=2e5, kernels="numpy",
                        lumped_mass=lumped_mass, **extra)
    return m, replace(m, kernels="numba")


@pytest.mark.parametrize(("mesh", "lumped_mass", "diameter_m"), [
    (9, True, 0.03), ("graded", False, 0.03), ("graded", True, 0.0), (9, False, 0.0)])
def test_nonlinear_rows_agree_with_every_mass_mesh_and_drag(mesh, lumped_mass, diameter_m):
    """The whole residual, the winch row 0 included (the winch reaction), and the
    tangent of both paths for lumped and consistent mass, a graded mesh (each element's
    own length in the weight and the inertia) and no tether drag: the same sums in
    another order (round-off of the largest entry; the drag's central differences in
    the tangent: 1e-9, as above)."""
    m = fem.graded_mesh(10, 4.0) if mesh == "graded" else mesh
    mn, mb = _nonlinear_pair(mesh=m, lumped_mass=lumped_mass, diameter_m=diameter_m)
    q, v = mn.quasi_static_state(10.0)
    rng = np.random.default_rng(5)
    q = q + 0.3 * rng.normal(size=q.shape)
    v = v + 0.5 * rng.normal(size=q.shape)
    a = 0.1 * rng.normal(size=q.shape)
    Rn, Tn, Jn, _ = mn._evaluate(10.0, q, v, a, True)
    Rb, Tb, Jb, _ = mb._evaluate(10.0, q, v, a, True)
    assert _close(Rn, Rb, 1e-13) and _close(Tn, Tb, 1e-13)
    for parts_n, parts_b in zip(Jn, Jb, strict=True):
        for x, y in zip(parts_n, parts_b, strict=True):
            assert _close(x, y, 1e-9)
    dn, db = mn.diagnostics(10.0, q, v, a), mb.diagnostics(10.0, q, v, a)
    assert _close(dn.reaction_n, db.reaction_n, 1e-13)


@pytest.mark.parametrize("bilateral", [False, True])
def test_nonlinear_residual_and_jacobian_agree_to_round_off(bilateral):
    """Same sums in another order: the residual to a few ulps of its largest entry (the
    axial forces), the Jacobian to round-off amplified by its central differences
    (``|R| eps / step`` relative, step 1e-6: about 1e-10 of the largest entry)."""
    mn, mb = _nonlinear_pair(ground=True)
    assert (mn.kernels, mb.kernels) == ("numpy", "numba")
    q, v = mn.quasi_static_state(10.0)
    rng = np.random.default_rng(3)
    q = q + 0.3 * rng.normal(size=q.shape)
    q[0, 2] = -0.2                                  # one node in the ground
    v = v + 0.5 * rng.normal(size=q.shape)
    a = 0.1 * rng.normal(size=q.shape)
    rn, jn, tn = mn.residual_and_jacobian(10.0, q, v, a, 0.7, 0.3, 0.05, bilateral)
    rb, jb, tb = mb.residual_and_jacobian(10.0, q, v, a, 0.7, 0.3, 0.05, bilateral)
    assert _close(rn, rb, 1e-13)
    assert _close(tn, tb, 1e-13)
    assert _close(jn, jb, 1e-9)
    Mn, Mb = mn.tangent(10.0, q, v, a), mb.tangent(10.0, q, v, a)
    for x, y in zip(Mn, Mb, strict=True):
        assert _close(x, y, 1e-9)


def test_nonlinear_fixed_step_runs_agree_to_round_off():
    mn, _ = _nonlinear_pair()
    r = [simulate_nonlinear(mn, t_span_s=(0.0, 20.0), step_s=0.5, kernels=k)
         for k in ("numpy", "numba")]
    assert [x.options["kernels"] for x in r] == ["numpy", "numba"]
    assert r[0].status == r[1].status == 0 and r[0].nsteps == r[1].nsteps
    # the Newton iterates differ by the Jacobians' round-off times the last increment,
    # far below the Newton tolerance; the states to round-off of their size
    assert _close(r[0].position_m, r[1].position_m, RTOL_FIXED)
    assert _close(r[0].velocity_m_s, r[1].velocity_m_s, 1e-8)
