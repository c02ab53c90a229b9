"""The nonlinear tether dynamics (tetherdyn.nonlinear, tetherdyn.nlintegrate).

References are independent of the code under test: full finite differences of the
residual, the linear model (tetherdyn.model / tetherdyn.integrate), the exact continuum
frequencies (tetherdyn.exact), the FE statics (tetherdyn.statics) and the closed-form
vertical tension ``P = F - m a - rhoA (g + a)(L - x)``.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.linalg import eigh, solve_banded

from tetherdyn import banded, exact
from tetherdyn.aerodynamics import ConstantDrag
from tetherdyn.atmosphere import ConstantAtmosphere, StandardAtmosphere
from tetherdyn.deployment import constant_acceleration, constant_rate, hold
from tetherdyn.errors import InputError
from tetherdyn.integrate import simulate
from tetherdyn.model import Tether
from tetherdyn.nlintegrate import simulate_nonlinear
from tetherdyn.nonlinear import KL, KU, NonlinearTether, banded_to_dense
from tetherdyn.statics import StaticsProblem, solve_equilibrium
from tetherdyn.system import table1
from tetherdyn.tethermodel import Aerostat, HorizontalWind, TetherLine
from tetherdyn.wind import RepresentativeProfile

S = table1(reference_length=800.0)
RHOA = S.tether_mass_per_length


def _bare(ea: float) -> StaticsProblem:
    """Zero wind, no tether or aerostat drag, no added mass: the linear model's physics."""
    return StaticsProblem(TetherLine(RHOA, ea),
                          Aerostat.from_system(S, drag=ConstantDrag(0.0),
                                               added_mass_coefficient=0.0),
                          None, ConstantAtmosphere(S.air_density), S.gravity)


def _windy() -> StaticsProblem:
    wind = HorizontalWind(RepresentativeProfile(), 250.0)
    return StaticsProblem.from_system(S, axial_stiffness_n=5e7, diameter_m=0.03, wind=wind,
                                      atmosphere=StandardAtmosphere())


def _lateral(ab: np.ndarray) -> np.ndarray:
    return banded_to_dense(ab)[0::3, 0::3]


def _rel(a, b) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


# ------------------------------------------------------------------ Jacobian
def test_jacobian_matches_finite_differences_of_the_residual():
    dep = constant_acceleration(S, 0.05, 60.0, 3000.0, 1.2)
    m = NonlinearTether(_windy(), dep, mesh=8, internal_damping_n_s=2e5)
    q0, v0 = m.quasi_static_state(10.0)
    rng = np.random.default_rng(1)
    q = q0 + 0.2 * rng.normal(size=q0.shape)     # small against the stretch: all taut
    v = v0 + 0.5 * rng.normal(size=q0.shape)
    a = 0.1 * rng.normal(size=q0.shape)
    t, cm, cg, ck = 10.0, 0.7, 0.3, 0.05
    J = banded_to_dense(m.jacobian(t, q, v, cm, cg, ck, a=a))
    assert np.all(m.diagnostics(t, q, v, a).tension_n > 0)
    N = q.size
    Jfd = np.zeros((N, N))
    for k in range(N):
        for which, c, step in ((0, ck, 1e-5), (1, cg, 1e-5), (2, cm, 1e-4)):
            x = [q.copy(), v.copy(), a.copy()]
            x[which].flat[k] += step
            rp = m.residual(t, *x).ravel()
            x[which].flat[k] -= 2 * step
            rm = m.residual(t, *x).ravel()
            Jfd[:, k] += c * (rp - rm) / (2 * step)
    # central differences: truncation O(step^2) and round-off |R| eps / step, both
    # far below 1e-6 of the largest entry (the axial stiffness EA / ell)
    assert _rel(J, Jfd) < 1e-6
    # block tridiagonal: nothing outside the band
    assert np.all(np.abs(np.triu(Jfd, 6)) == 0) and np.all(np.abs(np.tril(Jfd, -6)) == 0)


# -------------------------------------------------- tangent = the linear model
@pytest.mark.parametrize("lumped, accel", [(False, 0.002), (True, 0.0)])
def test_tangent_lateral_block_is_the_linear_model(lumped, accel):
    """docs/statics.md: in zero wind the lateral block of the tangent about the
    vertical quasi-static state is the linear model's M, G, K, except that the geometric
    term is P / (L (1 + P/EA)). That stretch factor is applied to the linear K from the
    closed-form P; the rest must agree to 1e-9.

    (EA >= 1e15 cannot show 1e-9 in double precision with positions as unknowns: the
    tension EA (|d| / ell - 1) is quantised at EA * 2.2e-16 = 0.2 N, 1e-6 of P. EA =
    3e11 keeps both the quantisation and the O(eps m a / P) inertia terms near 1e-10.)
    """
    ea = 3e11
    dep = (constant_acceleration(S, accel, 100.0, 800.0, 1.2) if accel
           else constant_rate(S, 1.2, 100.0, 800.0))
    n, t = 16, 40.0
    m = NonlinearTether(_bare(ea), dep, mesh=n, lumped_mass=lumped)
    q, v = m.quasi_static_state(t)
    L, Ld, Ldd = m.state_si(t)
    assert np.abs(q[:, :2]).max() == 0.0
    Mn, Gn, Kn = (_lateral(x) for x in m.tangent(t, q, v, a=Ldd * q / L))
    lin = Tether(dep, mesh=n, lumped_mass=lumped)
    Ml, Gl, Kl = (banded.to_dense(x) for x in lin.matrices_nondim(S.time_to_nondim(t)))
    L0, c, F = S.reference_length, S.wave_speed, S.net_lift
    Ml, Gl, Kl = Ml * RHOA * L0, Gl * RHOA * c, Kl * F / L0       # to SI
    assert _rel(Mn, Ml) < 1e-12
    assert _rel(Gn, Gl) < 1e-12
    z = m.mesh.nodes
    h = np.diff(z)
    P = F - S.aerostat_mass * Ldd - RHOA * (S.gravity + Ldd) * L * (1.0 - 0.5 * (z[1:] + z[:-1]))
    eps = P / ea
    dK = np.zeros((n + 1, n + 1))
    for e in range(n):
        dK[e:e + 2, e:e + 2] -= (P[e] / (L * h[e])) * (eps[e] / (1.0 + eps[e])) * np.array(
            [[1.0, -1.0], [-1.0, 1.0]])
    dK = dK[1:, 1:]
    assert _rel(Kn, Kl + dK) < 1e-9
    # the raw difference is the stretch term, of relative size P / EA
    raw = np.abs(Kn - Kl).max() / np.abs(Kl).max()
    assert raw == pytest.approx(np.abs(dK).max() / np.abs(Kl).max(), rel=1e-2)
    assert 0.3 * P.max() / ea < raw < P.max() / ea


# ------------------------------------------------------ fixed-length dynamics
def test_energy_is_conserved_at_fixed_length_without_damping():
    m = NonlinearTether(_bare(5e7), hold(S, 100.0, 2000.0), mesh=10)
    q, v = m.quasi_static_state()
    v = v.copy()
    v[:, 0] = 2.0 * m.mesh.nodes[1:]               # a lateral kick: 2 m/s at the top
    rtol = 1e-6
    sol = simulate_nonlinear(m, (q, v), rtol=rtol, atol=rtol, rho_infinity=1.0)
    assert sol.status == 0
    E, K = sol.energies_j["total"], sol.energies_j["kinetic"]
    # trapezoidal generalized-alpha: no numerical dissipation, energy error of the
    # order of the local tolerance (relative to the energy of the motion)
    assert (E.max() - E.min()) / K.max() < rtol
    damped = simulate_nonlinear(m, (q, v), rtol=rtol, atol=rtol, rho_infinity=0.5)
    Ed = damped.energies_j["total"]
    assert Ed[-1] < Ed[0]                          # rho_inf < 1 dissipates


def test_first_lateral_frequency_converges_at_second_order():
    """Small free vibration in the first mode at 1000 m, trapezoidal steps of T/40.

    The discrete frequency of the trapezoidal rule obeys tan(w_d h / 2) = w h / 2 exactly
    for a linear mode; it is inverted to get w. Stretch correction: the lateral tension
    is T / (1 + eps), lowering w by about P / (2 EA) = 2e-8 relative at EA = 1e13, far
    below the FE errors (>= 5e-7), so the inextensible exact frequency is the reference.
    """
    L = 1000.0
    w_ex = exact.natural_frequencies(S, L, 1)[0]
    errs, ns = [], (8, 16, 32)
    for n in ns:
        m = NonlinearTether(_bare(1e13), hold(S, 400.0, L), mesh=n)
        q, v = m.quasi_static_state()
        Mt, _, Kt = m.tangent(0.0, q, v)
        Md, Kd = _lateral(Mt), _lateral(Kt)
        lam, vec = eigh(Kd, Md)
        period = 2 * np.pi / np.sqrt(lam[0])
        h = period / 40
        q1 = q.copy()
        q1[:, 0] = 1e-3 * vec[:, 0] / np.abs(vec[:, 0]).max()
        sol = simulate_nonlinear(m, (q1, v), step_s=h, t_span_s=(0.0, 3 * period),
                                 rho_infinity=1.0, rtol=1e-8, atol=1e-10)
        x = sol.position_m[:, :, 0] @ (Md @ vec[:, 0])
        cos_wh = np.sum((x[2:] + x[:-2]) * x[1:-1]) / (2 * np.sum(x[1:-1] ** 2))
        w_d = np.arccos(cos_wh) / h
        w = 2 / h * np.tan(w_d * h / 2)
        assert w == pytest.approx(np.sqrt(lam[0]), rel=1e-8)
        errs.append((w - w_ex) / w_ex)
    errs = np.array(errs)
    assert np.all(errs > 0)                        # consistent mass, linear elements: stiff
    order = -np.polyfit(np.log(ns), np.log(errs), 1)[0]
    assert 1.8 < order < 2.4
    # and at every refinement: err(n) <= err(8) (8 / n)^1.8, the constant from the
    # coarsest mesh and the order's lower bound
    assert np.all(errs <= errs[0] * (ns[0] / np.array(ns)) ** 1.8)


def test_static_equilibrium_in_wind_stays_put():
    L = 2000.0
    p = StaticsProblem.from_system(S, axial_stiffness_n=5e7, diameter_m=0.03,
                                   wind=HorizontalWind.uniform(10.0))
    eq = solve_equilibrium(p, L, mesh=16)
    m = NonlinearTether(p, hold(S, 120.0, L), mesh=16)
    rtol = 1e-6
    sol = simulate_nonlinear(m, (eq.position_m, None), rtol=rtol, atol=rtol)
    assert sol.status == 0
    drift = np.abs(sol.position_m - eq.position_m[1:]).max()
    # the statics converged to 1e-12 L: the residual imbalance moves nothing visible
    assert drift < rtol * 1e-3 * L
    np.testing.assert_allclose(sol.tension_n[-1], eq.tension_n, rtol=1e-9)
    assert sol.winch_angle_deg[-1] == pytest.approx(eq.winch_angle_deg, abs=1e-9)
    assert sol.winch_tension_n[-1] == pytest.approx(eq.winch_tension_n, rel=1e-9)


def test_a_kicked_equilibrium_in_wind_returns_to_it_at_the_linear_decay_rate():
    """2 km of tether in a uniform 10 m/s wind, 10 elements, released from the FE static
    equilibrium with a cross-wind velocity kick (2 m/s at the top, linear along the
    line). The equilibrium lies in the wind plane, so by the y -> -y symmetry the
    cross-wind motion is governed, at linear order, by the y block of the tangent alone
    (the coupling blocks vanish); the tether's and aerostat's drag on the relative
    velocity damp it. The least-damped root ``lambda`` of ``det(M l^2 + G l + K) = 0``
    of that block sets the period ``2 pi / Im lambda`` (168 s here) and the decay per
    period ``exp(Re lambda 2 pi / Im lambda)`` (0.031). Checked: the cross-wind peak
    of each period falls monotonically down to the integrator's tolerance ``atol``;
    while it is far above it (100 atol) the ratio of successive peaks is the linear
    one to 5 % (amplitudes stay below 1.3 % of L, and the next roots of the block decay
    at least e^1.3 faster per period); at the end (8.9 periods, a linear decay of
    e^-31) the offset, all components, is below ``atol``."""
    L, n, tol = 2000.0, 10, 1e-6
    p = StaticsProblem.from_system(S, axial_stiffness_n=5e7, diameter_m=0.03,
                                   wind=HorizontalWind.uniform(10.0))
    eq = solve_equilibrium(p, L, mesh=n)
    m = NonlinearTether(p, hold(S, 1500.0, L), mesh=n)
    q0 = eq.position_m[1:]
    assert np.abs(q0[:, 1]).max() < 1e-12 * L           # in the wind plane
    M, G, K = (banded_to_dense(x) for x in m.tangent(0.0, q0, np.zeros_like(q0)))
    iy = np.arange(1, 3 * n, 3)
    ixz = np.setdiff1d(np.arange(3 * n), iy)
    for X in (M, G, K):       # the cross-wind block decouples (round-off of the FD drag)
        assert np.abs(X[np.ix_(iy, ixz)]).max() <= 1e-12 * np.abs(X).max()
    My, Gy, Ky = (X[np.ix_(iy, iy)] for X in (M, G, K))
    comp = np.block([[np.zeros((n, n)), np.eye(n)],
                     [-np.linalg.solve(My, Ky), -np.linalg.solve(My, Gy)]])
    lam = np.linalg.eigvals(comp)
    lam = lam[np.argmax(lam.real)]
    assert lam.real < 0.0 and lam.imag != 0.0
    period = 2 * np.pi / abs(lam.imag)
    v = np.zeros_like(q0)
    v[:, 1] = 2.0 * m.mesh.nodes[1:]
    sol = simulate_nonlinear(m, (q0, v), rtol=tol, atol=tol)
    assert sol.status == 0
    off = sol.position_m - q0
    cross = np.abs(off[:, :, 1]).max(axis=1)
    cycle = (sol.time_s // period).astype(int)
    peaks = np.array([cross[cycle == k].max() for k in range(int(sol.time_s[-1] // period))])
    above = peaks[:-1] > tol
    assert above.sum() >= 5
    assert np.all(peaks[1:][above] < peaks[:-1][above])
    far = (peaks[:-1] > 1e2 * tol) & (peaks[1:] > 1e2 * tol)
    assert far.sum() >= 3
    np.testing.assert_allclose(peaks[1:][far] / peaks[:-1][far],
                               np.exp(lam.real * period), rtol=0.05)
    assert np.abs(off[0]).max() == 0.0 and cross.max() < 0.013 * L
    assert np.linalg.norm(off[-1], axis=-1).max() < tol


# ------------------------------------------------- small amplitude = linear run
def _tilted(q0: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Lateral offsets ``x`` with every chord kept (so no tension is added)."""
    r = np.vstack([np.zeros(3), q0])
    d = np.linalg.norm(np.diff(r, axis=0), axis=1)
    dx = np.diff(np.concatenate([[0.0], x]))
    q = np.zeros_like(q0)
    q[:, 0] = x
    q[:, 2] = np.cumsum(np.sqrt(d * d - dx * dx))
    return q


def test_small_lateral_motion_follows_the_linear_model():
    """Pay-out at 1.2 m/s from 800 m; both models with generalized-alpha (rho 0.9) on the
    same fixed steps, so their time-discretisation errors cancel. The relative lateral
    difference falls as the amplitude squared to a floor of order P/EA (the stretch
    term, growing with the phase w t)."""
    n, T = 10, 20.0
    te = np.linspace(0.0, T, 21)
    dep = constant_rate(S, 1.2, T, 800.0)
    lin = Tether(dep, mesh=n)

    def difference(ea, amp):
        m = NonlinearTether(_bare(ea), dep, mesh=n)
        q0, v0 = m.quasi_static_state()
        z = m.mesh.nodes[1:]
        sl = simulate(lin, amp * z, t_eval_s=te, method="galpha", step_s=0.05,
                      rho_infinity=0.9, slope_limit_rad=None)
        v = v0.copy()
        v[:, 0] = 0.0
        sn = simulate_nonlinear(m, (_tilted(q0, amp * z), v), t_eval_s=te, step_s=0.05,
                                rtol=1e-8, atol=1e-8, rho_infinity=0.9)
        assert sn.status == 0
        xl, xn = sl.deflection_m[:, :, 0], sn.position_m[:, :, 0]
        return float(np.abs(xn - xl).max() / np.abs(xl).max())

    d32, d8 = difference(1e11, 32.0), difference(1e11, 8.0)
    assert 10.0 < d32 / d8 < 17.0                  # (32/8)^2 = 16, less the floor
    p_ea = S.net_lift / 1e9
    floor = difference(1e9, 4.0)
    assert 0.3 * p_ea < floor < 5.0 * p_ea


# ------------------------------------------------------- energy during pay-out
def _payout_energy(m: NonlinearTether, t: float, q, v, a) -> float:
    e = m.energies(t, q, v)
    return e["material_kinetic"] + e["gravity"] + e["buoyancy"] + e["elastic"] + e["ground"]


def test_payout_energy_balance_residual_falls_with_the_element_size():
    """The pay-out energy balance ``dE/dt = -T_b v (1 + eps_b) + v [1/2 rhoA v^2 (1 +
    eps_b)^2 + 1/2 EA eps_b^2]`` with drag, damping and added mass off (the buoyancy is
    a potential). The balance is checked on the semi-discrete equations at one instant
    of a constant-rate pay-out, on a state with lateral velocity and an out-of-plane
    bow: ``dE/dt`` as the directional derivative of the energy along ``(1, v, a)``
    (``a`` from the residual), so no time-integration error enters. The FE energy
    balance is not exact: its residual, normalised by the winch power, must fall at
    least at first order in h (the requirement); for these Galerkin energies it falls
    at second order (observed 5.6e-6, 1.5e-6, 3.8e-7, 9.5e-8 at n = 8 ... 64), which is
    asserted. With the frame velocity ``r_t`` instead of the material velocity the
    residual stays at 3 % for every n: the material kinetic energy is the one balanced.
    """
    dep = constant_rate(S, 1.2, 60.0, 500.0)
    t, dt = 10.0, 1e-4
    res = []
    ns = (8, 16, 32, 64)
    for n in ns:
        m = NonlinearTether(_bare(5e7), dep, mesh=n)
        q, v = m.quasi_static_state(t)
        z = m.mesh.nodes[1:]
        v = v.copy()
        v[:, 0] += np.sin(np.pi * z / 2)
        q = q.copy()
        q[:, 1] += 5.0 * np.sin(np.pi * z)
        R, Mb, _ = m.residual_and_jacobian(t, q, v, np.zeros_like(q), 1.0, 0.0, 0.0)
        a = banded_solve(Mb, -R)
        # central difference along the trajectory: error O(dt^2 E''') << the residual
        dE = (_payout_energy(m, t + dt, q + dt * v + 0.5 * dt * dt * a, v + dt * a, a)
              - _payout_energy(m, t - dt, q - dt * v + 0.5 * dt * dt * a, v - dt * a, a)
              ) / (2 * dt)
        P = m.payout_power_w(t, q, v, a)
        assert P["winch"] < 0 < P["kinetic_inflow"] and P["elastic_inflow"] > 0
        res.append(abs(dE - P["total"]) / abs(P["winch"]))
    order = -np.polyfit(np.log(ns), np.log(res), 1)[0]
    assert order > 1.8                               # at least first order: second here
    # and at every refinement: res(n) <= res(8) (8 / n)^1.8 (the coarsest mesh's
    # constant with the order's lower bound)
    res = np.array(res)
    assert np.all(res <= res[0] * (ns[0] / np.array(ns)) ** 1.8)


def banded_solve(ab, rhs):
    return solve_banded((KL, KU), ab, rhs.ravel()).reshape(-1, 3)


def test_payout_energy_balance_over_a_run():
    """The same balance integrated over a short pay-out run (generalized-alpha with
    rho_inf = 1, no numerical dissipation): ``E(T) - E(0) - int P dt`` over
    ``int |P_winch| dt`` is of the spatial order of the instantaneous test (a few 1e-6
    at n = 8) plus the time-integration error at rtol = 1e-7 (measured 1.2e-7 for the
    undisturbed run), far below the 0.79 the frame-velocity energies of the linear model
    leave at n = 40 (0.2 at n = 160)."""
    dep = constant_rate(S, 1.2, 20.0, 500.0)
    m = NonlinearTether(_bare(5e7), dep, mesh=8)
    q, v = m.quasi_static_state()
    v = v.copy()
    v[:, 0] += 0.2 * m.mesh.nodes[1:]
    sol = simulate_nonlinear(m, (q, v), rtol=1e-7, atol=1e-7, rho_infinity=1.0)
    assert sol.status == 0
    ts = sol.time_s
    X = (sol.position_m, sol.velocity_m_s, sol.acceleration_m_s2)
    E = np.array([_payout_energy(m, t, X[0][i], X[1][i], X[2][i]) for i, t in enumerate(ts)])
    P = [m.payout_power_w(t, X[0][i], X[1][i], X[2][i]) for i, t in enumerate(ts)]
    total = np.trapezoid([p["total"] for p in P], ts)
    winch = np.trapezoid([abs(p["winch"]) for p in P], ts)
    assert abs(E[-1] - E[0] - total) / winch < 1e-5


# ----------------------------------------------------------- ground contact
def test_ground_contact_carries_a_resting_length():
    """Beyond touchdown (Table 1 at 12 km in a uniform 10 m/s wind, no tether drag) the
    surplus rests on the penalty ground: each interior node on the ground sinks by
    ``rhoA g / k`` exactly (its tributary weight on its tributary spring), the grounded
    elements carry the horizontal force ``H`` that the aerostat's drag
    ``1/2 rho C_D pi r^2 U^2`` puts into the whole line (no other horizontal load), as
    statics.grounded_state says, and the aerostat sits where the FE statics put it
    (the airborne parts differ by their meshes: O(h^2), below 1e-3 here)."""
    p = StaticsProblem.from_system(S, axial_stiffness_n=5e7, wind=HorizontalWind.uniform(10.0))
    L, n = 12000.0, 40
    eq = solve_equilibrium(p, L, mesh=n)
    assert eq.touchdown and eq.touchdown_length_m < L - 1000.0
    w = p.weight_per_length_n_m
    k = w / 0.01
    m = NonlinearTether(p, hold(S, 10.0, L), mesh=n, ground_stiffness_n_m2=k,
                        ground_damping_n_s_m2=2.0 * np.sqrt(k * RHOA))
    q, v = m.quasi_static_state(guess=eq.position_m)
    on = q[:, 2] < 0.0
    assert on.sum() >= 5
    interior = np.where(on)[0][1:-2]        # off the winch and the transition to the air
    np.testing.assert_allclose(q[interior, 2], -w / k, rtol=1e-6)
    ae = p.aerostat
    H = 0.5 * S.air_density * ae.drag.coefficient(1e6) * np.pi * ae.radius_m ** 2 * 10.0 ** 2
    d = m.diagnostics(0.0, q, v, np.zeros_like(q))
    np.testing.assert_allclose(d.tension_n[interior], H, rtol=1e-9)
    # the winch takes the horizontal pull H (its vertical reaction is the weight share
    # of the winch node, half the first element's)
    assert np.hypot(*d.reaction_n[:2]) == pytest.approx(eq.winch_tension_n, rel=1e-9)
    assert eq.winch_tension_n == pytest.approx(H, rel=1e-9)
    assert q[-1, 2] == pytest.approx(eq.position_m[-1, 2], rel=1e-3)
    # vertical balance of the whole line: lift + ground + winch = weight
    fg = m.ground_force_n(0.0, q, v)
    V = ae.lift.state(q[-1, 2], p.atmosphere, p.gravity_m_s2)[0] - ae.mass_kg * p.gravity_m_s2
    assert fg.sum() + V - d.reaction_n[2] == pytest.approx(w * L, rel=1e-9)
    assert m.energies(0.0, q, v)["ground"] == pytest.approx(
        0.5 * k * np.sum(m.tributary_length_m(L)[on] * q[on, 2] ** 2), rel=1e-12)


def test_ground_contact_is_off_by_default_and_validated():
    p = _bare(5e7)
    m = NonlinearTether(p, hold(S, 10.0, 1000.0), mesh=4)
    assert not m.has_ground_contact
    q = np.zeros((4, 3))
    q[:, 2] = -1.0
    assert np.all(m.ground_force_n(0.0, q, q) == 0.0)
    with pytest.raises(InputError, match="ground_stiffness_n_m2"):
        NonlinearTether(p, hold(S, 10.0, 1000.0), mesh=4, ground_stiffness_n_m2=-1.0)
    with pytest.raises(InputError, match="needs a ground_stiffness"):
        NonlinearTether(p, hold(S, 10.0, 1000.0), mesh=4, ground_damping_n_s_m2=1.0)


def test_ground_pushes_and_never_pulls():
    """The penalty ground force is ``max(0, ell_j (k (-z_j) - c zdot_j))``. A node 1 cm
    deep rising at 0.5 m/s with k = 3679 N/m^2, c = 235 N s/m^2 (``k (-z) = 36.8`` <
    ``c zdot = 117.5``) feels no force (the unclipped law would pull it down by ell *
    80.7 N); one sinking, or rising slower than ``k (-z) / c = 0.157 m/s``, is pushed
    by the law. The ground's share of the Jacobian (with ground minus without) is
    compared with central differences of the ground force in every node's height and
    vertical velocity, on both sides of the clip: the force is linear on each side and
    the steps (1e-6) stay far from the kinks, so they are exact to round-off."""
    k, c, L = 3679.0, 235.0, 1000.0
    m = NonlinearTether(_bare(5e7), hold(S, 10.0, L), mesh=6, ground_stiffness_n_m2=k,
                        ground_damping_n_s_m2=c)
    bare = replace(m, ground_stiffness_n_m2=0.0, ground_damping_n_s_m2=0.0)
    q, v = m.quasi_static_state()
    q, v = q.copy(), v.copy()
    q[:3] = [(200.0, 0.0, -0.01), (400.0, 0.0, -0.01), (600.0, 0.0, -0.01)]
    v[:3, 2] = (0.5, -0.1, 0.1)          # lifting off (clipped), sinking, rising slowly
    ell = m.tributary_length_m(L)
    f = m.ground_force_n(0.0, q, v)
    assert f[0] == 0.0 and np.all(f[3:] == 0.0)
    np.testing.assert_allclose(f[1:3], ell[1:3] * (0.01 * k - c * v[1:3, 2]), rtol=1e-14)
    a = np.zeros_like(q)
    R, R0 = m.residual(0.0, q, v, a), bare.residual(0.0, q, v, a)
    scale = np.abs(R0).max()
    np.testing.assert_allclose(R - R0, np.column_stack([0 * f, 0 * f, -f]),
                               rtol=0, atol=1e-14 * scale)
    N = q.size
    for cg, ck in ((0.0, 1.0), (1.0, 0.0)):
        Jg = banded_to_dense(m.jacobian(0.0, q, v, 0.0, cg, ck)
                             - bare.jacobian(0.0, q, v, 0.0, cg, ck))
        Jfd = np.zeros((N, N))
        x = (q, v)[int(cg > 0)]
        for j in range(m.n):
            for sgn in (1.0, -1.0):
                xp = x.copy()
                xp[j, 2] += sgn * 1e-6
                fp = m.ground_force_n(0.0, *((xp, v) if ck else (q, xp)))
                Jfd[2::3, 3 * j + 2] -= sgn * fp / 2e-6
        np.testing.assert_allclose(Jg, Jfd, rtol=0, atol=1e-8 * np.abs(Jfd).max())
        assert Jg[2, 2] == 0.0                         # clipped: no stiffness, no damping
        assert Jg[5, 5] == pytest.approx(ell[1] * (k if ck else c), rel=1e-12)


def test_dataset_carries_the_cf_attributes():
    m = NonlinearTether(_bare(5e7), hold(S, 2.0, 1000.0), mesh=4)
    ds = simulate_nonlinear(m).to_dataset(scenario_text="[model]\nkind = \"nonlinear\"\n")
    assert ds.attrs["Conventions"] == "CF-1.10"
    assert "tetherdyn" in ds.attrs["history"] and ds.attrs["tetherdyn_version"]
    assert ds.attrs["scenario_text"].startswith("[model]")
    assert ds["time"].attrs["units"] == "s"
    for name, var in ds.data_vars.items():
        assert var.attrs.get("units") and var.attrs.get("long_name"), name


def test_a_payout_run_passes_touchdown_with_ground_contact():
    """Table 1 paying out 9400 -> 10360 m at 1.2 m/s in a uniform 10 m/s wind (touchdown
    of the static state at 9592 m): without ground contact the run stops at the
    touchdown event; with it the run reaches the end with the surplus on the ground,
    the grounded node near its static sinking ``rhoA g / k`` (it slides along the ground
    as material enters, so only to the order of that depth)."""
    p = StaticsProblem.from_system(S, axial_stiffness_n=5e7, wind=HorizontalWind.uniform(10.0))
    w = p.weight_per_length_n_m
    k = w / 0.01
    dep = constant_rate(S, 1.2, 800.0, 9400.0)
    free = simulate_nonlinear(NonlinearTether(p, dep, mesh=20), rtol=1e-5, atol=1e-5)
    assert free.status == 1 and free.event == "touchdown"
    assert 9400.0 < free.length_m[-1] < 9592.0 + 50.0
    m = NonlinearTether(p, dep, mesh=20, ground_stiffness_n_m2=k,
                        ground_damping_n_s_m2=2.0 * np.sqrt(k * RHOA))
    sol = simulate_nonlinear(m, rtol=1e-5, atol=1e-5)
    assert sol.status == 0 and sol.length_m[-1] == pytest.approx(10360.0)
    assert sol.event is None and "touchdown passed" in sol.message
    # the touchdown is recorded, not stopping. Until a node first goes below z = 0 the
    # ground force is exactly 0, so both runs take the same steps; touchdown (the
    # winch's vertical pull through 0) comes first here, so the times agree to round-off
    first_contact = sol.time_s[np.argmax(sol.position_m[:, :, 2].min(axis=1) < 0.0)]
    assert free.event_time_s < first_contact
    assert sol.recorded_events_s["touchdown"] == pytest.approx(free.event_time_s, rel=1e-12)
    ds = sol.to_dataset()
    assert ds.attrs["touchdown_time_s"] == sol.recorded_events_s["touchdown"]
    assert ds.attrs["recorded_events"] == "touchdown"
    z = sol.position_m[-1, :, 2]
    assert np.any(z < 0.0)
    assert np.all(z > -2.0 * w / k)
    assert np.all(sol.energies_j["ground"] >= 0.0) and sol.energies_j["ground"][-1] > 0.0
