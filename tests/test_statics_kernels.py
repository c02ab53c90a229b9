"""The static equilibrium's compiled element loop (numba) against its NumPy path.

Tolerances (from the size of the sums, not from what the code printed):

* Residual: each entry is a sum of a few terms (the internal force of the two
  elements at a node, the weight, the drag, the aerostat load, the pay-out inertia),
  each computed to a few ulps; the two paths add them in another order, so they agree
  to a few ulps of the largest term, the tension ``T``: ``SUM_ULPS = 64`` ulps of the
  largest internal force (margin for the drag's 3-point sums; about 1.4e-14).
* Jacobian, elastic blocks, the aerostat column and the inertia coefficients: the same
  formulas summed in another order, a few ulps of the largest entry (``SUM_ULPS`` ulps
  of ``max |J|``, about ``EA / ell``).
* Jacobian, drag blocks: central differences ``(f(+) - f(-)) / (2 delta)`` with
  ``delta = 1e-6 ell`` of element loads that the two paths compute in another order
  (and the NumPy path differences the weight with the drag): each load carries a
  round-off of a few ulps of its size ``|f_e|`` (weight + drag of the element), which
  the difference divides by ``2 delta``: ``FD_ULPS * eps * max |f_e| / (2 delta)``
  per entry, ``FD_ULPS = 16``. Relative to a drag block (about ``|f_e| / ell``) that
  is ``16 eps ell / (2e-6 ell)`` = 2e-9: the "1e-9 relative" of the finite differences.
  Each case checks that its drag blocks are far above that tolerance (the comparison
  could fail).
* Whole solves: both paths converge (quadratically) to the same root; Newton stops when
  the step is below ``1e-12 L``, after which the last step's error is its square, so the
  positions agree to round-off times the condition (``RTOL_SOLVE = 1e-10`` of ``L``,
  the winch tension to ``1e-10`` relative).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.linalg import solve_banded

pytest.importorskip("numba")

from tetherdyn import fem, table1
from tetherdyn.aerodynamics import ConstantDrag
from tetherdyn.atmosphere import ConstantAtmosphere, StandardAtmosphere
from tetherdyn.casestudy import case_study_tether
from tetherdyn.errors import InputError
from tetherdyn.lift import ConstantVolumeLift
from tetherdyn.statics import (
    StaticsProblem,
    _Payout,
    _system,
    internal_force,
    payout_state,
    solve_equilibrium,
    touchdown_length,
)
from tetherdyn.tethermodel import Aerostat, HorizontalWind
from tetherdyn.wind import RepresentativeProfile

S = table1()
SUM_ULPS = 64.0
FD_ULPS = 16.0
RTOL_SOLVE = 1e-10
EPS = np.finfo(float).eps


def _problem(wind=None, atmosphere=None, aerostat=None):
    tl = case_study_tether(S.tether_mass_per_length)      # 45 mm, EA 75 MN, drag on
    return StaticsProblem(tl, aerostat or Aerostat.from_system(S), wind,
                          atmosphere or ConstantAtmosphere(S.air_density), S.gravity)


def _isa_problem():
    isa = StandardAtmosphere()
    volume = 4.0 / 3.0 * math.pi * S.radius**3
    aerostat = Aerostat(S.aerostat_mass, S.radius,
                        ConstantVolumeLift.filled_at(volume, 0.0, isa), ConstantDrag())
    wind = HorizontalWind(RepresentativeProfile(), 250.0).scaled(0.5)
    return _problem(wind, isa, aerostat)


def _state(problem, L, mesh, slack_element=None):
    """A state near equilibrium, moved off it (the residual is not zero): the FE
    equilibrium stretched by 1e-3 and bent sideways; with ``slack_element`` that element's
    chord is shortened to 0.9 of its unstretched length (the nodes above it move down)."""
    e = solve_equilibrium(problem, L, mesh=mesh, kernels="numpy", find_touchdown=False)
    r = e.position_m * 1.001
    zeta = mesh.nodes
    r[:, 1] += 0.01 * L * np.sin(math.pi * zeta)
    if slack_element is not None:
        k = slack_element
        d = r[k + 1] - r[k]
        dist = np.linalg.norm(d)
        r[k + 1:] -= (dist - 0.9 * L * mesh.h[k]) * d / dist
    return r


CASES = {
    "no wind": dict(problem=lambda: _problem(), L=3000.0, payout=None, scale=1.0),
    "uniform wind": dict(problem=lambda: _problem(HorizontalWind.uniform(10.0)),
                         L=9000.0, payout=None, scale=1.0),
    "uniform wind, continuation scale": dict(
        problem=lambda: _problem(HorizontalWind.uniform(10.0, 200.0)), L=6000.0,
        payout=None, scale=0.37),
    "profile, ISA": dict(problem=_isa_problem, L=3000.0, payout=None, scale=1.0),
    "pay-out, self-similar": dict(problem=lambda: _problem(HorizontalWind.uniform(8.0)),
                                  L=5000.0, payout="self-similar", scale=1.0),
    "pay-out, given family": dict(problem=_isa_problem, L=3000.0, payout="given",
                                  scale=1.0),
    "pay-out, no wind": dict(problem=lambda: _problem(), L=3000.0, payout="self-similar",
                             scale=1.0),
    "slack element": dict(problem=lambda: _problem(HorizontalWind.uniform(10.0)),
                          L=6000.0, payout=None, scale=1.0, slack=7),
    "graded mesh, profile, ISA, pay-out": dict(problem=_isa_problem, L=3000.0,
                                               payout="self-similar", scale=1.0,
                                               graded=True),
    "inextensible, uniform wind": dict(
        problem=lambda: _problem(HorizontalWind.uniform(10.0)), L=6000.0, payout=None,
        scale=1.0, inextensible=True),
}


def _case(name, n=24):
    c = CASES[name]
    problem = c["problem"]()
    if c.get("inextensible"):
        problem = replace(problem, tether=replace(problem.tether,
                                                  axial_stiffness_n=math.inf))
    L = c["L"]
    # a graded mesh (elements growing 4x from the winch): a kernel reading one element's
    # size for all would show
    mesh = fem.graded_mesh(n, 4.0) if c.get("graded") else fem.uniform_mesh(n)
    r = _state(problem, L, mesh, slack_element=c.get("slack"))
    payout = None
    if c["payout"] == "self-similar":
        payout = _Payout(1.2, 0.05, None)
    elif c["payout"] == "given":
        zeta = mesh.nodes[:, None]
        fam = r / L + 0.02 * np.sin(math.pi * zeta) * np.array([1.0, -0.5, 0.3])
        payout = _Payout(-0.8, 0.02, fam)
    systems = {k: _system(problem, mesh, L, payout, k) for k in ("numpy", "numba")}
    assert systems["numba"].kern is not None and systems["numpy"].kern is None
    return problem, systems, r, c["scale"], L


def _fd_tolerance(problem, r, L, n, scale):
    """``FD_ULPS eps max |f_e| / (2 delta)``: the loads' round-off over the FD step."""
    ell = L / n
    w = problem.weight_per_length_n_m
    tl = problem.tether
    zmax = float(np.max(r[:, 2]))
    u = float(np.max(np.linalg.norm(problem.wind_velocity(np.linspace(0.0, zmax, 200),
                                                          scale), axis=-1), initial=0.0))
    u += 2.0                               # the pay-out's frame and material velocities
    rho = float(np.max(problem.atmosphere.density(np.array([0.0, zmax]))))
    q = 0.5 * rho * tl.diameter_m * 1.01 * u * u
    drag = q * max(tl.normal_drag_coefficient, math.pi * tl.tangential_drag_coefficient)
    f_e = (w + drag) * ell
    return FD_ULPS * EPS * f_e / (2.0 * 1e-6 * ell)


@pytest.mark.parametrize("name", list(CASES))
def test_residual_and_jacobian_agree_to_round_off(name):
    problem, systems, r, scale, L = _case(name)
    n = r.shape[0] - 1
    Rn, Jn, topn = systems["numpy"].residual(r, scale)
    # the compiled path itself, not residual() (which falls back to NumPy on a zero chord)
    Rc, Jc, topc = systems["numba"]._residual_compiled(r, scale, True)
    Fint, _, T = internal_force(systems["numpy"].mesh.nodes, r, L, systems["numpy"].ea)
    big = float(np.max(np.abs(Fint)))
    assert big > 0.0
    np.testing.assert_allclose(Rc, Rn, rtol=0.0, atol=SUM_ULPS * EPS * big)
    np.testing.assert_array_equal(topc, topn)
    Rc2, Jc2, _ = systems["numba"]._residual_compiled(r, scale, False)
    assert Jc2 is None
    np.testing.assert_allclose(Rc2, Rc, rtol=0.0, atol=SUM_ULPS * EPS * big)
    assert Jc.shape == Jn.shape == (11, 3 * n)
    jmax = float(np.max(np.abs(Jn)))
    tol = SUM_ULPS * EPS * jmax + _fd_tolerance(problem, r, L, n, scale)
    np.testing.assert_allclose(Jc, Jn, rtol=0.0, atol=tol)
    if systems["numpy"].has_tether_drag:
        # the drag blocks are far above the tolerance: the comparison can fail
        no_drag = replace(problem, tether=replace(problem.tether, diameter_m=0.0))
        bare = _system(no_drag, systems["numpy"].mesh, L, systems["numpy"].payout, "numpy")
        assert not bare.has_tether_drag
        _, J0, _ = bare.residual(r, scale)
        assert np.max(np.abs(Jn - J0)) > 1e3 * tol
    if CASES[name].get("slack") is not None:
        assert T[CASES[name]["slack"]] == 0.0            # the state has a slack element


def test_coincident_nodes_give_the_numpy_path_values():
    """Two nodes at one point (a zero chord, e.g. a wild Newton trial): the kernel's
    division by zero is not an error; both paths return the same non-finite residual
    (the damped Newton then shortens its step)."""
    problem, systems, r, scale, L = _case("uniform wind")
    r = r.copy()
    r[5] = r[4]
    with np.errstate(divide="ignore", invalid="ignore"):
        Rn, _, _ = systems["numpy"].residual(r, scale)
        Rc, _, _ = systems["numba"].residual(r, scale)
    assert not np.all(np.isfinite(Rn))
    np.testing.assert_array_equal(Rc, Rn)


def _dense(ab: np.ndarray) -> np.ndarray:
    """The (3n, 3n) matrix of the banded storage (kl = ku = 5)."""
    m = ab.shape[1]
    A = np.zeros((m, m))
    for j in range(m):
        for i in range(max(0, j - 5), min(m, j + 6)):
            A[i, j] = ab[5 + i - j, j]
    return A


def test_newton_steps_agree_within_the_perturbation_bound():
    """The Newton step ``J^-1 R`` of both paths: by first-order perturbation theory the
    steps differ by at most ``|J^-1| (|dJ| |dq| + |dR|)`` (2-norms; a factor 2 for the
    second-order term), with ``dJ``, ``dR`` the differences the test above bounds."""
    problem, systems, r, scale, L = _case("profile, ISA")
    out = {}
    for k in ("numpy", "numba"):
        R, J, _ = systems[k].residual(r, scale)
        out[k] = (R[1:].ravel(), J, solve_banded((5, 5), J, -R[1:].ravel()))
    (Rn, Jn, dq_n), (Rc, Jc, dq_c) = out["numpy"], out["numba"]
    inv_norm = 1.0 / np.linalg.svd(_dense(Jn), compute_uv=False)[-1]
    dJ = np.linalg.norm(_dense(Jc) - _dense(Jn), 2)
    bound = 2.0 * inv_norm * (dJ * np.linalg.norm(dq_n) + np.linalg.norm(Rc - Rn))
    assert np.linalg.norm(dq_c - dq_n) <= bound
    assert bound < 1e-6 * np.linalg.norm(dq_n)          # the two steps are the same step


@pytest.mark.parametrize("setup", [
    dict(problem=lambda: _problem(HorizontalWind.uniform(10.0)), L=9000.0, n=40, kw={}),
    dict(problem=_isa_problem, L=3000.0, n=30,
         kw=dict(rate_m_s=1.2, acceleration_m_s2=0.01)),
])
def test_whole_solves_agree(setup):
    problem = setup["problem"]()
    res = {k: solve_equilibrium(problem, setup["L"], mesh=setup["n"], kernels=k,
                                **setup["kw"]) for k in ("numpy", "numba")}
    a, b = res["numpy"], res["numba"]
    assert not a.touchdown and not b.touchdown
    np.testing.assert_allclose(b.position_m, a.position_m, rtol=0.0,
                               atol=RTOL_SOLVE * setup["L"])
    assert b.winch_tension_n == pytest.approx(a.winch_tension_n, rel=RTOL_SOLVE)
    assert b.winch_angle_deg == pytest.approx(a.winch_angle_deg, rel=RTOL_SOLVE, abs=1e-12)
    np.testing.assert_allclose(b.tension_n, a.tension_n, rtol=RTOL_SOLVE)


def test_touchdown_agrees():
    """A length past touchdown: both paths' touchdown lengths. Each is brentq's root of
    its own ``V_b(L)`` to ``xtol = 1e-10 hi`` (``hi`` the length asked for), and the two
    ``V_b`` differ by round-off, whose shift of the root (the round-off of forces of
    order the lift over the slope ``rhoA g``, below 1e-9 m) is negligible: so they agree
    to ``2 xtol``, with a 50 % margin for the root's bracketing. (With the inextensible
    penalty stiffness the equilibrium solves' own convergence, not round-off, sets how
    far ``V_b`` moves, so no such bound holds there; its residuals and Jacobians are
    compared above.)"""
    problem = _problem(HorizontalWind.uniform(5.0))
    L = 1.2 * S.net_lift / problem.weight_per_length_n_m
    res = {k: solve_equilibrium(problem, L, mesh=16, kernels=k) for k in ("numpy", "numba")}
    assert res["numpy"].touchdown and res["numba"].touchdown
    tol = 1.5 * 2.0 * 1e-10 * L
    assert abs(res["numba"].touchdown_length_m - res["numpy"].touchdown_length_m) <= tol


def test_unknown_kernels_are_rejected():
    problem = _problem()
    for call in (lambda: solve_equilibrium(problem, 1000.0, kernels="fortran"),
                 lambda: touchdown_length(problem, 1000.0, kernels="C"),
                 lambda: payout_state(problem, 1000.0, 1.0, kernels=3)):
        with pytest.raises(InputError, match="unknown kernels"):
            call()
