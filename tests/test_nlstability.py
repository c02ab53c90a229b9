"""Stability of the deflected state and deployment limits (tetherdyn.nlstability,
tetherdyn.windcharts).

References independent of the code under test: a dense generalized eigen-solve of the
companion pencil built here from the tangent matrices, the closed-form FE divergence
length (tetherdyn.exact.fe_divergence_length), the continuum divergence length
``(F - m a - rhoA v^2) / (rhoA (g + a))``, the touchdown length ``(F_b - m g)/(rhoA g)``
and today's deployment chart (tetherdyn.charts.deployment_chart).

The P/EA correction: the lateral geometric term of the nonlinear tangent is
``T / (L (1 + T/EA))``. With the FE stiffness ``K = D^T diag(c_e) D`` the divergence comes
where the first element's coefficient vanishes, i.e. where its tension ``T_1`` has fallen
to about ``rhoA v^2`` (5.4 N for Table 1 at 1.2 m/s), so the correction shifts the
critical length by ``T_1^2 / (EA rhoA g) ~ 3e-12 m`` at EA = 3e11: nothing. What limits the
agreement is the tension's quantisation, ``EA * 2.2e-16`` (7e-5 N at EA = 3e11, i.e.
2e-6 m of length, 2e-10 relative; 2e-3 N with the inextensible penalty EA ~ 9e12).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla

from tetherdyn import exact
from tetherdyn.aerodynamics import ConstantDrag
from tetherdyn.atmosphere import ConstantAtmosphere, StandardAtmosphere
from tetherdyn.charts import deployment_chart
from tetherdyn.deployment import constant_acceleration, constant_rate
from tetherdyn.nlintegrate import simulate_nonlinear
from tetherdyn.nlstability import (
    base_state,
    block_qep_eigenpairs,
    deployment_limits,
    eigenvalue_history,
    stiffness_min_real_eig,
)
from tetherdyn.nonlinear import NonlinearTether, banded_to_dense
from tetherdyn.stability import critical_length_nondim
from tetherdyn.statics import StaticsProblem
from tetherdyn.system import table1
from tetherdyn.tethermodel import Aerostat, HorizontalWind, TetherLine
from tetherdyn.wind import RepresentativeProfile
from tetherdyn.windcharts import paper_problem, wind_deployment_chart
from tetherdyn.windplots import wind_chart_figure

S = table1(reference_length=1000.0)
RHOA = S.tether_mass_per_length
W = RHOA * S.gravity
TOUCHDOWN = S.net_lift / W                      # (F_b - m g) / (rhoA g)


def _bare(ea: float) -> StaticsProblem:
    """Zero wind, no tether or aerostat drag, no added mass: the linear model's physics."""
    return StaticsProblem(TetherLine(RHOA, ea),
                          Aerostat.from_system(S, drag=ConstantDrag(0.0),
                                               added_mass_coefficient=0.0),
                          None, ConstantAtmosphere(S.air_density), S.gravity)


def _ascent(rate: float, L0: float, L1: float):
    return constant_rate(S, rate, (L1 - L0) / rate, L0)


# ------------------------------------------------------------- the block QEP solver
@pytest.mark.parametrize("method", ["dense", "sparse"])
def test_block_qep_matches_a_dense_solve_of_the_companion_pencil(method):
    wind = HorizontalWind(RepresentativeProfile(), 250.0)
    p = StaticsProblem.from_system(S, axial_stiffness_n=5e7, diameter_m=0.03, wind=wind,
                                   atmosphere=StandardAtmosphere())
    dep = constant_acceleration(S, 0.01, 200.0, 3000.0, 1.2)
    m = NonlinearTether(p, dep, mesh=8, internal_damping_n_s=2e5)
    st = base_state(m, 60.0)
    assert st.blow_by_m > 100.0                      # a deflected state
    M, G, K = (banded_to_dense(x) for x in st.matrices)
    N = M.shape[0]
    A = np.block([[np.zeros((N, N)), np.eye(N)], [-K, -G]])
    B = np.block([[np.eye(N), np.zeros((N, N))], [np.zeros((N, N)), M]])
    w = sla.eigvals(A, B)
    w = w[np.isfinite(w) & (w.imag >= -1e-9 * np.abs(w))]
    w = w[np.argsort(np.abs(w))][:6]
    lam, X = block_qep_eigenpairs(*st.matrices, 6, method=method)
    np.testing.assert_allclose(lam[:6], w, rtol=1e-8)
    # eigenvectors: Q(lam) x = 0
    for j in range(6):
        r = (lam[j] ** 2 * M + lam[j] * G + K) @ X[:, j]
        assert np.linalg.norm(r) <= 1e-8 * np.linalg.norm(K, 2) * np.linalg.norm(X[:, j])
    # K_tan's smallest real eigenvalue
    ev = np.linalg.eigvals(K)
    ev = ev[np.abs(ev.imag) <= 1e-9 * np.abs(ev)].real
    assert stiffness_min_real_eig(st.matrices.K) == pytest.approx(ev.min(), rel=1e-8)


# ------------------------------------------ zero wind: the linear model's lengths
def test_zero_wind_critical_lengths_are_the_fe_and_continuum_values():
    """EA = 3e11, drag and added mass off, zero wind. The eigenvalue crossing is the FE
    divergence length (to 1e-9), tends to the continuum value on refinement (first
    order in h); the effective winch tension vanishes at the continuum value; touchdown
    comes at (F_b - m g) / (rhoA g), after it and before the eigenvalue crossing."""
    v = 1.2
    cont = exact.divergence_length(S, v)
    assert cont == pytest.approx((S.net_lift - RHOA * v * v) / W, rel=1e-15)
    errs = []
    for n in (10, 20, 40):
        fe = exact.fe_divergence_length(S, v, n)
        m = NonlinearTether(_bare(3e11), _ascent(v, 9000.0, fe + 60.0), mesh=n)
        vd = deployment_limits(m, samples=8)
        hits = vd.limits
        assert hits["eigenvalue"].kind == "divergence"
        assert hits["eigenvalue"].length_m == pytest.approx(fe, rel=1e-9)
        assert hits["effective_winch_tension"].length_m == pytest.approx(cont, rel=1e-9)
        assert hits["touchdown"].length_m == pytest.approx(TOUCHDOWN, rel=1e-9)
        assert (hits["effective_winch_tension"].length_m < hits["touchdown"].length_m
                < hits["eigenvalue"].length_m)
        assert vd.limit == "effective_winch_tension"
        assert vd.length_m == hits["effective_winch_tension"].length_m
        assert vd.time_s == pytest.approx((vd.length_m - 9000.0) / v, rel=1e-12)
        assert vd.blow_by_m == 0.0
        errs.append(hits["eigenvalue"].length_m - cont)
    errs = np.array(errs)
    assert np.all(errs > 0)
    ratios = errs[:-1] / errs[1:]
    np.testing.assert_allclose(ratios, 2.0, rtol=0.05)     # first order in h
    assert errs[-1] / cont == pytest.approx(0.5 / 40, rel=0.02)   # l*_FE ~ l* / (1 - h/2)
    ds = vd.to_dataset()
    assert ds.attrs["first_limit"] == "effective_winch_tension"
    assert float(ds["limit_length"].sel(limit="eigenvalue")) == hits["eigenvalue"].length_m


def _accelerated_crossing(n: int, lumped: bool, acc: float = 2e-4):
    """The eigenvalue crossing of a constant-acceleration pay-out (zero wind, EA = 3e11)
    and the length where the linear model's K is singular at that instant's ``v, a``."""
    dep = constant_acceleration(S, acc, 1300.0, 9000.0, 1.0)
    m = NonlinearTether(_bare(3e11), dep, mesh=n, lumped_mass=lumped)
    vd = deployment_limits(m, samples=8)
    tc = vd.limits["eigenvalue"].time_s
    L, v, a = (float(x) for x in dep.state_si(tc))
    lstar = float(critical_length_nondim(n, S.Ft, S.rate_to_nondim(v),
                                         acceleration_nondim=S.acceleration_to_nondim(a),
                                         mt=S.mt))
    return vd, dep, L, S.length_to_si(lstar), a


def test_zero_wind_lumped_mass_and_acceleration():
    """A constant acceleration: the eigenvalue crossing is where the linear model's K is
    singular (stability.critical_length_nondim with at != 0) and the effective winch
    tension vanishes at (F - m a - rhoA v^2) / (rhoA (g + a)) at the instant's v.

    With the consistent mass the two discretisations are the same and agree to the
    tension quantisation (1e-9, as in zero acceleration). With the row-sum lumped mass
    the nonlinear model carries the tether's axial inertia ``rhoA a`` through the lumped
    mass, while the linear K carries it through the consistent weight matrix ``W``
    (``(1/Ft + at) W``). Consistent minus lumped is ``h^2 / 6`` times a second
    difference, so the crossing moves by about ``(a / (g + a)) h^2 / 6`` relative:
    second order in ``h``, proportional to ``a``, 3.4e-8 at n = 10, a = 2e-4 m/s^2."""
    vd, dep, L, lin, _ = _accelerated_crossing(10, lumped=False)
    assert L == pytest.approx(lin, rel=1e-9)
    assert vd.limits["eigenvalue"].kind == "divergence"

    rel = []
    for n in (10, 20):
        vd, dep, L, lin, a = _accelerated_crossing(n, lumped=True)
        assert vd.limits["eigenvalue"].kind == "divergence"
        te = vd.limits["effective_winch_tension"].time_s
        Le, ve, ae = (float(x) for x in dep.state_si(te))
        assert vd.limits["effective_winch_tension"].length_m == pytest.approx(
            (S.net_lift - S.aerostat_mass * ae - RHOA * ve * ve) / (RHOA * (S.gravity + ae)),
            rel=1e-9)
        estimate = a / (S.gravity + a) / (6.0 * n * n)
        # the leading term, up to the mode-shape factor (a ratio of norms, of order 1)
        assert 0.5 * estimate < abs(L / lin - 1.0) < 2.0 * estimate
        rel.append(L / lin - 1.0)
    # the earlier bound at n = 10 (3 times the estimate), kept
    assert abs(rel[0]) <= 1e-7
    assert rel[0] / rel[1] == pytest.approx(4.0, rel=0.1)      # second order in h


# --------------------------------------------------------------------------- in wind
def test_in_wind_touchdown_comes_first_at_the_closed_form_length():
    """The closed form's assumptions (uniform wind, constant density, no tether drag,
    inextensible, fixed lift): touchdown at (F_b - m g) / (rhoA g) in any wind, the
    tether still taut (no eigenvalue crossing, no loss of effective tension) before it.
    A slow pay-out (1 mm/s) keeps the aerostat's climb drag out of the vertical balance
    (family derivative refined: the aerostat moves along the family)."""
    p = paper_problem(S, aerostat_drag=True).with_wind(HorizontalWind.uniform(10.0))
    m = NonlinearTether(p, _ascent(1e-3, 8500.0, 9900.0), mesh=12)
    vd = deployment_limits(m, samples=8, min_elevation_deg=20.0)
    assert vd.limit == "touchdown" and vd.kind == "touchdown"
    assert vd.length_m == pytest.approx(TOUCHDOWN, rel=1e-6)
    assert vd.time_s == pytest.approx((vd.length_m - 8500.0) / 1e-3, rel=1e-9)
    assert vd.blow_by_m > 1000.0 and vd.altitude_m < vd.length_m
    assert not vd.limits["eigenvalue"].met
    assert not vd.limits["effective_winch_tension"].met
    assert not vd.limits["elevation_angle"].met
    assert "touchdown" in vd.message
    ds = vd.to_dataset()
    assert set(ds["limit"].values) >= {"touchdown", "eigenvalue", "elevation_angle"}

    # a stated minimum elevation above the state's: met first, at the stated angle
    vd2 = deployment_limits(m, samples=8, min_elevation_deg=75.0, eigen=False)
    assert vd2.limit == "elevation_angle"
    st = base_state(m, vd2.time_s)
    assert st.aerostat_elevation_deg == pytest.approx(75.0, abs=1e-8)
    # a working load below the tension: met at the start
    vd3 = deployment_limits(m, samples=4, working_load_n=1e4, eigen=False)
    assert vd3.limit == "working_load" and vd3.limits["working_load"].at_start


def test_eigenvalue_history_dataset():
    p = paper_problem(S, aerostat_drag=True).with_wind(HorizontalWind.uniform(10.0))
    m = NonlinearTether(p, _ascent(1.2, 3000.0, 4000.0), mesh=6)
    h = eigenvalue_history(m, [0.0, 400.0, 800.0], k=4)
    assert np.all(h.classification == "stable")
    assert np.all(h.eigenvalue_1_s.real < 0)          # transport and drag damp
    ds = h.to_dataset()
    assert ds["growth_rate"].shape == (3, 4)
    assert ds["growth_rate"].attrs["units"] == "s-1"
    assert np.all(ds["blow_by_m"].values > 0)


# ---------------------------------------------------------------------- the charts
def test_zero_wind_chart_equals_todays_chart():
    rates, fbs, n = [0.6, 1.2], [4.5e5, 5e5], 10
    ds = wind_deployment_chart(S, rates, [0.0], fbs, problem=paper_problem(S), elements=n,
                               samples=8)
    ref = deployment_chart(S, rates, fbs, elements=n, initial_length_m=S.reference_length)
    # inextensible penalty EA ~ 9e12: tension quantised at 2e-3 N, 5e-5 m of length
    np.testing.assert_allclose(ds["eigenvalue_length_m"].values[:, 0],
                               ref["fe_elevation"].values, rtol=1e-8)
    np.testing.assert_allclose(ds["effective_winch_tension_length_m"].values[:, 0],
                               ref["continuum_elevation"].values, rtol=1e-8)
    np.testing.assert_allclose(ds["ceiling_m"].values[:, 0], ref["continuum_elevation"].values,
                               rtol=1e-8)
    assert np.all(ds["limit"].values == "effective_winch_tension")
    np.testing.assert_allclose(ds["touchdown_length_m"].values[:, 0],
                               (np.array(fbs) - S.aerostat_mass * S.gravity)[:, None] / W
                               * np.ones((1, 2)), rtol=1e-8)
    fig = wind_chart_figure(ds)
    assert len(fig.axes) == 2


def test_wind_chart_names_the_limit():
    ds = wind_deployment_chart(S, [1.2], [0.0, 10.0], elements=8, samples=6)
    lim = ds["limit"].values[0, :, 0]
    assert lim[0] == "effective_winch_tension" and lim[1] == "touchdown"
    ce = ds["ceiling_m"].values[0, :, 0]
    # zero wind: the aerostat's climb drag 1/2 rho C_D pi r^2 v^2 lowers the ceiling
    drag = 0.5 * S.air_density * 0.2 * math.pi * S.radius**2 * 1.2**2
    assert ce[0] == pytest.approx((S.net_lift - drag - RHOA * 1.44) / W, rel=1e-6)
    assert ds["ceiling_altitude_m"].values[0, 1, 0] < ce[1]
    assert ds["ceiling_m"].attrs["units"] == "m"


def test_a_run_started_on_the_family_follows_it():
    """A pay-out in wind (Table 1 at 2000 m, 1.2 m/s, uniform 10 m/s, tether drag): the
    self-similar start (``initial=None``) lacks the family derivative ``dR/dL Ldot`` and
    starts 1.2 m off the quasi-static state of the deployment, then rings back towards
    it; ``initial="family"`` starts on it and the run stays within a tenth of that
    offset (the family is quasi-static, not an exact solution: its remaining
    difference is the small dynamic response to the family's own acceleration)."""
    p = StaticsProblem.from_system(S, axial_stiffness_n=5e7, diameter_m=0.03,
                                   wind=HorizontalWind.uniform(10.0))
    m = NonlinearTether(p, constant_rate(S, 1.2, 60.0, 2000.0), mesh=10)
    te = np.linspace(0.0, 60.0, 7)
    ref = [base_state(m, t).position_m for t in te]

    def distance(initial):
        sol = simulate_nonlinear(m, initial, t_eval_s=te, rtol=1e-6, atol=1e-6)
        assert sol.status == 0
        return np.array([np.abs(sol.position_m[i] - ref[i]).max() for i in range(te.size)])

    plain, family = distance(None), distance("family")
    assert plain[0] > 0.5                       # the self-similar start is off the family
    assert family[0] < 1e-9 * 2000.0
    assert family.max() < 0.1 * plain[0]
