"""One-mode model and WKB asymptotics (paper section III)."""

import csv

import numpy as np
import pytest
from scipy.integrate import quad

from tetherdyn import banded, fem, initial, rom
from tetherdyn.cli import main
from tetherdyn.deployment import constant_acceleration, constant_rate, hold, start_cruise_stop
from tetherdyn.envelope import envelope
from tetherdyn.errors import InputError
from tetherdyn.model import Tether
from tetherdyn.reproduce import SCENARIO_DIR, scenario_files
from tetherdyn.scenario import load_scenario
from tetherdyn.system import table1

PI2 = np.pi**2
S = table1()


# ------------------------------------------------------------------- coefficients
def test_galerkin_alpha_beta_gamma_equal_printed_values():
    c = rom.coefficients(S.Ft, S.mt)
    assert c.model == "galerkin"
    assert c.alpha == pytest.approx(PI2 / 4, rel=1e-14)
    assert c.beta == pytest.approx(-(0.5 + PI2 / 12), rel=1e-14)
    assert c.gamma == pytest.approx(-(PI2 / 8 + 0.5) / S.Ft, rel=1e-14)
    # mass (2 mt + l) and damping ldot of eq. 14: normalisation by 1 / int W^2 = 2
    assert c.scale == pytest.approx(2.0, rel=1e-14)
    assert c.mass_length == 1.0
    assert c.mass_tip == pytest.approx(2.0, rel=1e-14)
    assert c.damping_coefficient == pytest.approx(1.0, rel=1e-14)


def test_galerkin_chi_kappa_differ_from_printed_exactly_as_design_says():
    g = rom.coefficients(S.Ft, S.mt, model="galerkin")
    p = rom.coefficients(S.Ft, S.mt, model="paper")
    # docs/theory.md section 5: chi = -pi^2/8 (paper 1/2 - pi^2/8), no 4 ldot^2/l^2 term
    assert g.chi == pytest.approx(-PI2 / 8, rel=1e-14)
    assert p.chi == pytest.approx(0.5 - PI2 / 8, rel=1e-15)
    assert p.chi - g.chi == pytest.approx(0.5, rel=1e-13)
    assert g.kappa == pytest.approx(-PI2 / 4 * S.mt, rel=1e-14)
    assert p.kappa == pytest.approx(g.kappa, rel=1e-14)
    assert g.delta == 0.0
    assert p.delta == pytest.approx(4 * p.kappa, rel=1e-15)
    for name in ("alpha", "beta", "gamma", "mass_length", "mass_tip", "damping_coefficient"):
        assert getattr(p, name) == pytest.approx(getattr(g, name), rel=1e-13)


@pytest.mark.parametrize("state", [(1.0, 0.0, 0.0), (3.0, 5e-4, 5e-7), (0.4, -0.02, -0.01)])
def test_projection_matches_fe_matrices_on_refinement(state):
    """w^T A w with w the nodal interpolant of W converges to the projection at O(h^2)."""
    ell, ld, ldd = state
    c = rom.coefficients(S.Ft, S.mt)
    exact = np.array([c.mass(ell), c.damping(ld), c.stiffness(ell, ld, ldd)]) / c.scale
    errs = []
    for n in (10, 20, 40):
        disc = fem.discretize(n)
        w = rom.assumed_mode(disc.mesh.free_nodes)
        M, G, K = fem.matrices(disc, ell, ld, ldd, S.Ft, S.mt)
        fe = np.array([banded.quadratic(A, w) for A in (M, G, K)])
        errs.append(np.abs(fe - exact) / np.abs(exact).clip(min=1e-300))
    errs = np.array(errs)
    big = errs[0] > 1e-13                   # the damping is zero for ldot = 0
    orders = np.log2(errs[:-1, big] / errs[1:, big])
    assert np.all(orders > 1.9) and np.all(orders < 2.1)


def test_unknown_model_and_keywords_rejected():
    with pytest.raises(InputError):
        rom.coefficients(S.Ft, S.mt, model="exact")
    d = hold(S, S.time_to_si(10.0))
    with pytest.raises(TypeError):
        rom.one_mode_response(d, 1e-3, method="RK45")
    with pytest.raises(TypeError):
        rom.wkb(d, [0.0, 1.0], amplitude=1.0, a0=1.0)


# ------------------------------------------------------------------ one-mode model
def test_fixed_length_is_harmonic_with_constant_energy():
    T = 3000.0
    d = hold(S, S.time_to_si(T))
    t = np.linspace(0, d.horizon_nondim[1], 2001)
    r = rom.one_mode_response(d, 2e-3, t_eval_nondim=t)
    c = r.coefficients
    psi = float(c.frequency(1.0))
    assert np.max(np.abs(r.q - 2e-3 * np.cos(psi * t))) < 1e-8 * 2e-3
    E = 0.5 * c.static_stiffness(1.0) / c.scale * (2e-3) ** 2
    assert np.allclose(r.energy, E, rtol=1e-8)


def test_phase_is_the_integral_of_the_frequency():
    d = constant_acceleration(S, S.acceleration_to_si(5e-7), S.time_to_si(6000.0))
    t = np.linspace(0, d.horizon_nondim[1], 7)
    w = rom.wkb(d, t, amplitude=1.0)
    c = w.coefficients
    for ti, ph in zip(t, w.phase, strict=True):
        ref, _ = quad(lambda s: float(c.frequency(d.length_nondim(s))), 0.0, ti, epsabs=0,
                      epsrel=1e-12)
        assert ph == pytest.approx(ref, rel=1e-11, abs=1e-14)
    assert w.mean_frequency[0] == pytest.approx(w.frequency[0])
    assert np.allclose(w.mean_frequency[1:], w.phase[1:] / t[1:])


def _wkb_errors(vt, l_end=3.0, samples=20001):
    d = constant_rate(S, S.rate_to_si(vt), S.time_to_si((l_end - 1.0) / vt))
    t = np.linspace(0, d.horizon_nondim[1], samples)
    r = rom.one_mode_response(d, 1e-3, t_eval_nondim=t)
    w = rom.wkb(d, t, amplitude=1e-3)
    pk = envelope(t, r.q)
    ok = np.isfinite(pk)
    inst = np.sqrt(r.q**2 + (r.v / w.frequency) ** 2)   # instantaneous amplitude
    return (np.max(np.abs(pk[ok] / w.envelope[ok] - 1)),
            np.max(np.abs(inst / w.envelope - 1)),
            np.max(np.abs(r.q - w.deflection)) / 1e-3)


def test_wkb_error_shrinks_with_the_rate():
    """Leading-order WKB against the integrated one-mode model, l from 1 to 3.

    The small parameter is eps = ldot / (l psi) (0.11, 0.057, 0.028 at l = 1 here).
    Leading order means O(eps) errors: the instantaneous amplitude
    sqrt(q^2 + (q'/psi)^2) and the deflection q - A0 cos(phase) must halve with each
    halving of the rate (observed ratio 2 (1 + O(eps))). The envelope through the
    peaks is better: the O(eps) correction is in quadrature with the leading term at
    the peaks, so it must shrink at least in proportion to the rate (it is in fact
    second order).
    """
    errs = np.array([_wkb_errors(vt) for vt in (2e-3, 1e-3, 5e-4)])
    ratios = errs[:-1] / errs[1:]
    inst_ratio, defl_ratio = ratios[:, 1], ratios[:, 2]
    assert np.all(np.abs(inst_ratio - 2) < 2 * 0.11), inst_ratio
    assert np.all(np.abs(defl_ratio - 2) < 2 * 0.11), defl_ratio
    assert np.all(ratios[:, 0] > 2 * (1 - 0.11)), ratios[:, 0]
    # and the leading-order error is a modest multiple of eps (A0'/(A0 psi) = eps/4)
    eps = 5e-4 / float(rom.coefficients(S.Ft, S.mt).frequency(1.0))
    assert errs[-1, 1] < eps / 4 * 1.1


def test_wkb_energy_falls_when_lengthening_and_diverges_when_shortening():
    up = constant_rate(S, S.rate_to_si(5e-4), S.time_to_si(20000.0))
    t = np.linspace(0, up.horizon_nondim[1], 500)
    e_up = rom.wkb(up, t, amplitude=1e-3).energy
    assert np.all(np.diff(e_up) < 0)
    down = constant_rate(S, S.rate_to_si(-5e-4), S.time_to_si(21980.0), S.length_to_si(11.0))
    t = np.linspace(0, down.horizon_nondim[1], 500)
    w = rom.wkb(down, t, amplitude=1e-3)
    assert np.all(np.diff(w.energy) > 0)
    # adiabatic invariant: E / psi constant, so E ~ l^(-1/2) as l -> 0 (heavy tip)
    assert np.allclose(w.energy / w.frequency, w.energy[0] / w.frequency[0], rtol=1e-12)
    c = w.coefficients
    tail = w.length < 0.1
    ref = np.sqrt(c.alpha / (c.mass_tip * c.mt * w.length[tail]))
    assert np.allclose(w.frequency[tail], ref, rtol=0.1 / (2 * S.mt) + 0.1 * abs(c.gamma) / c.alpha)


# ------------------------------------------------------- against the finite elements
_N_FE = 8          # the heavy-tip first mode is nearly straight: linear elements resolve it


def _fe_case(kind):
    if kind == "lengthening":
        dep = constant_rate(S, S.rate_to_si(5e-4), S.time_to_si(20000.0))
    else:
        dep = constant_rate(S, S.rate_to_si(-5e-4), S.time_to_si(21900.0), S.length_to_si(11.0))
    tether = Tether(dep, _N_FE)
    q0, v0 = initial.mode(tether, mode=1, tip_amplitude_m=S.length_to_si(1e-3))
    return rom.compare_with_fe(tether, q0, v0, samples_per_period=30.0, modal_instants=80)


@pytest.fixture(scope="module", params=["lengthening", "shortening"])
def fe_case(request):
    return request.param, _fe_case(request.param)


def _mode_shape_bounds(c):
    """Relative size of the corrections to the heavy-tip limit over the run.

    The Table 1 aerostat is 4000 times heavier than a tether of length L0 and its lift
    is 9600 times the weight of such a tether. In the limit l/mt -> 0, l/Ft -> 0 the
    exact first mode is the straight line z (Fig. 4), with frequency^2 = k/m,
    k = int (1/l) z'^2 = 1/l and m = mt (tip-normalised). The one-mode model is the
    Rayleigh quotient of sin(pi z/2): k_W = (pi^2/8)/l, m_W = mt. So the mode-shape
    mismatch alone fixes psi/omega_FE = sqrt(pi^2/8) and, at equal tip amplitude,
    E_WKB/E_FE = k_W/k = pi^2/8. Corrections: the tether's own mass (relative
    l/mt: modal masses mt + l/2 against mt + l/3, shape curvature beta^2 ~ l/mt) and
    its weight (relative l/Ft in the tension): both below r = l_max (1/mt + 1/Ft).

    In numbers, for both runs here (l_max = 11): r = 11/4000 + 11/9592 = 3.9e-3, so
    psi/omega_FE = 1.1107 +- 0.0043 and E_WKB/E_FE(0) = 1.2337 +- 0.0048; the envelope
    ratio FE/one-mode stays within dl/(6 mt) + r = 4.3e-3 of 1.
    """
    lmax = float(np.max(c.length))
    return lmax / S.mt + lmax / S.Ft


def test_fe_frequency_ratio_is_the_mode_shape_mismatch(fe_case):
    kind, c = fe_case
    r = _mode_shape_bounds(c)
    ratio = c.wkb_modal.frequency / c.modal.frequency
    assert np.max(np.abs(ratio / np.sqrt(PI2 / 8) - 1)) < r
    assert abs(c.discrepancies["frequency_psi"] - (np.sqrt(PI2 / 8) - 1)) < 2 * r


def test_fe_mode_shape_is_straight_not_sine(fe_case):
    kind, c = fe_case
    # departures from the straight line z, each to first order in its small ratio:
    # tether mass: phi = sin(beta z)/sin(beta), beta^2 = l/mt: max (beta^2/6)(z - z^3)
    #   = beta^2 / (9 sqrt 3) = 0.064 l/mt;
    # tether weight: (T phi')' = 0 with T = 1/l - (1-z)/Ft gives phi = z + (d/2)(z - z^2),
    #   d = l/Ft: max d/8 = 0.125 l/Ft.  (Constants rounded up for second-order terms.)
    l0 = c.length[0]
    assert np.max(np.abs(c.fe_shape - c.z)) < 0.07 * l0 / S.mt + 0.13 * l0 / S.Ft
    # hence max |phi - sin(pi z/2)| = max(sin(pi z/2) - z) = 0.2105 at z = (2/pi) acos(2/pi)
    zs = 2 / np.pi * np.arccos(2 / np.pi)
    gap = np.sin(np.pi * zs / 2) - zs
    zz = np.concatenate([[0.0], c.z])
    h = np.max(np.diff(zz))
    # sampled at the nodes only: within (pi^2/8) h^2 / 2 of the continuous maximum
    assert gap - PI2 / 16 * h**2 <= c.discrepancies["shape_max_difference"] <= gap + 1e-3


def test_fe_envelope_follows_the_one_mode_model(fe_case):
    """Both envelopes follow the adiabatic law A ~ (m omega)^(-1/2) from the same tip
    amplitude; their ratio drifts only through the mode-shape corrections: half the
    change of the modal-mass ratio (mt + l/2)/(mt + l/3) (at most dl/(6 mt)) plus half
    the drift of the frequency ratio (at most r) - bounded here by dl/(6 mt) + r."""
    kind, c = fe_case
    r = _mode_shape_bounds(c)
    dl = float(np.ptp(c.length))
    tol = dl / (6 * S.mt) + r
    assert c.discrepancies["envelope_fe_rom"] < tol
    assert c.discrepancies["envelope_fe_wkb"] < tol
    # the envelope is extracted over (nearly) the whole run
    ok = np.isfinite(c.fe_envelope)
    assert c.t[ok][0] - c.t[0] < 2 * np.pi / c.wkb.frequency[0]
    assert c.t[-1] - c.t[ok][-1] < 2 * np.pi / c.wkb.frequency[-1]


def test_fe_energy_falls_when_lengthening_and_diverges_when_shortening(fe_case):
    kind, c = fe_case
    e = c.modal.energy
    r = _mode_shape_bounds(c)
    # the mode-shape mismatch at the start: E_WKB / E_FE = k_W / k = pi^2 / 8
    assert abs(c.wkb_modal.energy[0] / e[0] / (PI2 / 8) - 1) < r
    # first-mode energy of the frozen non-conservative system oscillates within a cycle
    # by O(eps), eps = |ldot| / (l psi): the WKB energy is leading order (eq. 24)
    eps = np.abs(c.wkb_modal.coefficients.damping(5e-4)) / (c.wkb_modal.length
                                                             * c.wkb_modal.frequency)
    assert c.discrepancies["energy_growth_fe_wkb"] < np.max(eps) + r
    if kind == "lengthening":
        assert np.all(np.diff(e) < 0)
    else:
        assert np.all(np.diff(e) > 0)
        # without bound: E ~ omega ~ l^(-1/2) as l -> 0 (heavy tip)
        tail = c.wkb_modal.length < 1.0
        slope = np.polyfit(np.log(c.wkb_modal.length[tail]), np.log(e[tail]), 1)[0]
        span = np.log(c.wkb_modal.length[tail].max() / c.wkb_modal.length[tail].min())
        assert abs(slope + 0.5) < 2 * np.max(eps[tail]) / span


# ----------------------------------------------------------- scenarios and command
ROM_SCENARIO = """
[system]
preset = "table1"

[deployment]
kind = "constant_rate"
rate_nondim = 5e-4
duration_nondim = 4000.0

[mesh]
elements = 4

[initial]
kind = "mode"
tip_amplitude_nondim = 1e-3

[rom]
samples_per_period = 24
modal_instants = 30
"""


def test_rom_command_writes_figures_and_table(tmp_path, capsys):
    scen = tmp_path / "up.toml"
    scen.write_text(ROM_SCENARIO)
    out_dir = tmp_path / "out"
    code = main(["rom", str(scen), "-o", str(out_dir), "--quiet"])
    assert code == 0
    for key in ("envelope", "frequency", "mode_shape", "energy"):
        assert (out_dir / f"up_{key}.png").stat().st_size > 0
    with open(out_dir / "up_discrepancies.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["case"] for r in rows] == ["up"]
    assert set(rom.DISCREPANCIES) <= set(rows[0])
    # l <= 3: the heavy-tip mode-shape mismatch fixes the frequency error (see above)
    r = 3.0 / S.mt + 3.0 / S.Ft
    assert abs(float(rows[0]["frequency_psi"]) - (np.sqrt(PI2 / 8) - 1)) < 2 * r


@pytest.mark.parametrize("change, message", [
    ("[rom]\nmodel = \"exact\"\n", "model"),
    ("[rom]\nsamples = 3\n", "samples"),
])
def test_rom_command_bad_scenario_is_one_line(tmp_path, capsys, change, message):
    scen = tmp_path / "bad.toml"
    scen.write_text(ROM_SCENARIO.replace("[rom]\nsamples_per_period = 24\nmodal_instants = 30\n",
                                         change))
    code = main(["rom", str(scen), "-o", str(tmp_path), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and message in err and "Traceback" not in err


def test_paper_figure_scenarios_load_and_agree():
    # Figs. 3 and 5 are drawn from the runs of Fig. 2, Fig. 4 from its first panel
    assert scenario_files(3) == scenario_files(5) == scenario_files(2)
    assert scenario_files(4) == scenario_files(2)[:1]
    for panel in ("a_lengthening_rate", "b_shortening_rate", "c_lengthening_acceleration",
                  "d_shortening_acceleration"):
        sc = load_scenario(SCENARIO_DIR / f"fig02{panel}.toml")
        dep = sc.build_deployment()
        ell = dep.length_nondim(np.array(dep.horizon_nondim))
        s = dep.system
        if "rate" in panel:
            assert abs(abs(float(dep.rate_nondim(0.0))) - 5e-4) < 1e-12
        else:
            assert abs(abs(float(dep.acceleration_nondim(0.0))) - 5e-7) < 1e-15
            assert float(dep.rate_nondim(0.0)) == 0.0
        if panel.startswith(("a", "c")):
            assert ell[0] == pytest.approx(1.0) and ell[1] > ell[0]
        else:                               # descents start above L0 and stop before l -> 0
            assert ell[0] > 1.0 and 0.0 < ell[1] < 0.11
        assert s.mt == pytest.approx(4000.0)


def test_paper_set_differs_only_through_chi_and_the_rate_term():
    # fixed length: chi, kappa and delta multiply lddot or ldot, so the sets agree exactly
    d = hold(S, S.time_to_si(2000.0))
    t = np.linspace(0, d.horizon_nondim[1], 501)
    g = rom.one_mode_response(d, 1e-3, t_eval_nondim=t)
    p = rom.one_mode_response(d, 1e-3, t_eval_nondim=t, model="paper")
    assert np.max(np.abs(g.q - p.q)) < 1e-9 * 1e-3
    # constant rate: only delta ldot^2/l^2 = 4 kappa vt^2/l^2 differs; it shifts the
    # frequency by 2 kappa vt^2 / (alpha l) relative (first order), i.e. a phase drift
    vt = 5e-4
    d = constant_rate(S, S.rate_to_si(vt), S.time_to_si(4000.0))
    t = np.linspace(0, d.horizon_nondim[1], 4001)
    g = rom.one_mode_response(d, 1e-3, t_eval_nondim=t)
    p = rom.one_mode_response(d, 1e-3, t_eval_nondim=t, model="paper")
    c = p.coefficients
    w = rom.wkb(d, t, amplitude=1e-3)
    dphase = np.cumsum(np.gradient(t) * w.frequency * 2 * c.kappa * vt**2
                       / (c.alpha * w.length))
    # predicted deflection difference |A0 sin(dphase)|, to within a few eps (0.03 here)
    diff = np.max(np.abs(p.q - g.q))
    pred = np.max(np.abs(w.envelope * np.sin(dphase)))
    assert abs(diff / pred - 1) < 0.1


def test_wkb_any_profile_start_cruise_stop():
    """Smooth start, cruise, smooth stop (a piecewise profile): WKB still leading order."""
    vt = 5e-4
    d = start_cruise_stop(S, S.rate_to_si(vt), S.time_to_si(1000.0),
                          target_length_m=S.length_to_si(3.0),
                          hold_time_s=S.time_to_si(1000.0))
    t = np.linspace(*d.horizon_nondim, 20001)
    r = rom.one_mode_response(d, 1e-3, t_eval_nondim=t)
    w = rom.wkb(d, t, amplitude=1e-3)
    # the phase is exact across the profile's breakpoints
    ref, _ = quad(lambda s: float(w.coefficients.frequency(d.length_nondim(s))), 0.0, t[-1],
                  points=d.ppoly.x[1:-1], epsabs=0, epsrel=1e-12, limit=200)
    assert w.phase[-1] == pytest.approx(ref, rel=1e-10)
    # leading order: amplitude error below eps/4 (A0'/(A0 psi)) as for constant rate
    eps = vt / float(w.coefficients.frequency(1.0))
    inst = np.sqrt(r.q**2 + (r.v / w.frequency) ** 2)
    assert np.max(np.abs(inst / w.envelope - 1)) < eps / 4 * 1.1
    # the envelope through the peaks, including the hold after the stop, likewise
    pk = envelope(t, r.q)
    ok = np.isfinite(pk)
    assert np.max(np.abs(pk[ok] / w.envelope[ok] - 1)) < eps / 4 * 1.1
    assert t[ok][-1] > t[-1] - 2 * np.pi / w.frequency[-1]


def _nondim(deflection_m, velocity_m_s):
    """An SI state (:mod:`tetherdyn.initial`) in the paper's variables (eta, eta')."""
    return S.length_to_nondim(deflection_m), velocity_m_s / S.velocity_scale


def test_first_mode_projection_identities():
    """The spectral projector: a first-mode state is all first mode, a second-mode state
    has none, at fixed length (self-adjoint) and while paying out (gyroscopic)."""
    disc = fem.discretize(10)
    for dep in (hold(S, S.time_to_si(100.0), S.length_to_si(2.0)),
                constant_rate(S, S.rate_to_si(5e-2), S.time_to_si(100.0),
                              S.length_to_si(2.0))):
        tether = Tether(dep, disc)
        t = np.array([0.0])
        ell, ld, ldd = dep.state_nondim(t)
        M, G, K = fem.matrices(disc, ell[0], ld[0], ldd[0], S.Ft, S.mt)
        q1, v1 = _nondim(*initial.mode(tether, mode=1, tip_amplitude_m=1e-3))
        fm = rom.first_mode(tether, t, q1[None], v1[None])
        kin, pot = fem.energies(M, K, q1, v1)
        assert fm.energy[0] == pytest.approx(kin + pot, rel=1e-9)
        assert np.allclose(fm.q[0], q1, rtol=0, atol=1e-9 * 1e-3)
        q2, v2 = _nondim(*initial.mode(tether, mode=2, tip_amplitude_m=1e-3))
        fm2 = rom.first_mode(tether, t, q2[None], v2[None])
        assert fm2.energy[0] < 1e-16 * (kin + pot)
        assert fm.frequency[0] > 0


def test_one_mode_output_times_across_profile_pieces():
    """Output times anywhere (none in some pieces of the profile) give the same values as
    a dense run."""
    d = start_cruise_stop(S, S.rate_to_si(5e-4), S.time_to_si(1000.0),
                          target_length_m=S.length_to_si(3.0))
    dense = rom.one_mode_response(d, 1e-3, t_eval_nondim=np.linspace(*d.horizon_nondim, 5001))
    few = np.array([100.0, 4500.0, d.horizon_nondim[1]])
    r = rom.one_mode_response(d, 1e-3, t_eval_nondim=few)
    ref = np.interp(few, dense.t, dense.q)
    exact_rows = np.isin(few, dense.t)
    assert np.allclose(r.q[exact_rows], dense.q[np.isin(dense.t, few)], rtol=0, atol=1e-9 * 1e-3)
    assert np.allclose(r.q, ref, rtol=0, atol=1e-3 * (dense.t[1] * 0.0176) ** 2)
