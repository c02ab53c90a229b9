"""Forced response at fixed length and resonance sweeps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tetherdyn import banded, exact, initial, stability
from tetherdyn import deployment as dep
from tetherdyn.errors import InputError, IntegrationError
from tetherdyn.fem import discretize, matrices
from tetherdyn.integrate import simulate
from tetherdyn.model import Tether, TipLoad
from tetherdyn.sweep import crossing_times, frequency_sweep
from tetherdyn.system import table1
from tetherdyn.wind import UniformGust, UniformWind, aero_model, tip_force, tip_load

# Table 1 aerostat on a 2 km tether; L0 = 2 km so that l = 1 (mt = 2, added mass ~ 9.1)
S = table1().with_reference_length(2000.0)
L = 2000.0


# ------------------------------------------------------------------ static wind
def test_steady_drag_gives_the_closed_form_static_deflection():
    """Quadratic drag in a uniform wind at fixed length: the string with linear tension
    and an end force. Linear elements converge at second order (nodal error O(h^2))."""
    model = aero_model("drag", drag_coefficient=0.3)
    wind = UniformWind(3.0)
    H, _ = tip_force(model, S, wind, L, 0.0, 0.0)
    d = dep.hold(S, 100.0, length_m=L)
    errs = []
    for n in (8, 16, 32):
        tether = Tether(d, n)
        y, _ = initial.static_shape(tether, float(H))
        y_exact = exact.static_deflection(S, L, float(H), tether.disc.mesh.free_nodes * L)
        errs.append(np.max(np.abs(y - y_exact)) / np.max(np.abs(y_exact)))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 1.9), orders
    assert errs[-1] < 1e-3


def test_run_started_at_the_wind_equilibrium_stays_there():
    model = aero_model("drag", drag_coefficient=0.3)
    d = dep.hold(S, S.time_to_si(60.0), length_m=L)
    load = tip_load(model, UniformWind(3.0), d)
    tether = Tether(d, 12, load=load)
    H = load.force_n(0.0)
    q0, v0 = initial.static_shape(tether, float(H))
    sol = simulate(tether, q0, v0, rtol=1e-9)
    dev = np.max(np.abs(sol.deflection_m[:, :, 0] - q0[None, :]))
    # equilibrium of the discrete system: only round-off drives the state away
    assert dev <= 1e-10 * np.max(np.abs(q0))


# ------------------------------------------------------------- harmonic forcing
def _setup(n=10, zeta=0.05):
    """Fixed length, paper model; a Stokes viscosity chosen for ~zeta modal damping."""
    d0 = dep.hold(S, 1.0, length_m=L)
    disc = discretize(n)
    m0 = aero_model("paper")
    ma = S.mass_to_nondim(m0.added_mass(S))
    hist = stability.eigenvalues(
        Tether(d0, disc, load=TipLoad(added_mass_kg=m0.added_mass(S))), [0.0], k=1)
    w1 = float(hist.lam_nondim[0, 0].imag)
    c_nd = 2.0 * zeta * w1 * (S.mt + ma + 1.0 / 3.0)
    c_si = _damping_si(c_nd)
    model = aero_model("paper", viscosity=c_si / (6 * math.pi * S.radius))
    return disc, model, ma, c_nd, w1


def _damping_si(c_nd):
    """A nondimensional tip damping in N s/m."""
    return c_nd * S.net_lift * S.time_scale / S.reference_length


def _exact_response(disc, ma, c_nd, w, f_hat):
    M, G, K = matrices(disc, 1.0, 0.0, 0.0, S.Ft, S.mt, tip_added_mass=ma, tip_damping=c_nd)
    A = -(w**2) * banded.to_dense(M) + 1j * w * banded.to_dense(G) + banded.to_dense(K)
    F = np.zeros(disc.n, dtype=complex)
    F[-1] = f_hat
    return np.linalg.solve(A, F)


def test_harmonic_gust_steady_state_matches_the_frequency_domain_solution():
    """Gust U sin(w t): paper-model force (1 + C_a) m_f U w cos(w t) (+ Stokes c U sin).
    Started on the exact steady state, the run follows Re(Q e^{i w t}), Q solving
    (-w^2 M + i w C + K) Q = F, to the integrator's accuracy."""
    disc, model, ma, c_nd, w1 = _setup()
    w = 0.8 * w1
    U = 1.0
    periods = 8
    d = dep.hold(S, S.time_to_si(periods * 2 * np.pi / w), length_m=L)
    mf = S.displaced_air_mass
    c_si = model.stokes_damping(S)
    w_si = S.frequency_to_si(w)
    # force = Re(f_hat e^{i w t}) with cos -> 1, sin -> -i
    f_hat = S.force_to_nondim(1.5 * mf * U * w_si - 1j * c_si * U)
    Q = _exact_response(disc, ma, c_nd, w, f_hat)
    load = tip_load(model, UniformGust(U, w_si), d)
    t = np.linspace(0.0, d.horizon_nondim[1], 400)
    sol = simulate(Tether(d, disc, load=load), S.length_to_si(Q.real),
                   (1j * w * Q).real * S.velocity_scale, t_eval_s=S.time_to_si(t),
                   rtol=1e-10, atol=1e-14, slope_limit_rad=None)
    ref = (Q[-1] * np.exp(1j * w * sol.t_nondim)).real
    err = np.max(np.abs(sol.tip_nondim[:, 0] - ref)) / abs(Q[-1])
    # local error 1e-10 per step, a few hundred steps: global relative error << 1e-6
    assert err < 1e-6, err


def test_resonance_peak_at_the_natural_frequency():
    """A sweep from rest at fixed length: late-time envelope = |Q(w)| and the peak sits at
    the natural frequency of the stability module (within the grid step and the
    O(zeta^2) shift of a damped peak)."""
    zeta = 0.1
    disc, model, ma, c_nd, w1 = _setup(n=8, zeta=zeta)
    ws = w1 * np.linspace(0.8, 1.2, 21)
    period = 2 * np.pi / w1
    horizon = 30 * period     # transient of mode 1 decays as exp(-zeta w1 t) ~ 6e-9
    d = dep.hold(S, S.time_to_si(horizon), length_m=L)
    U = 1.0
    # fixed step T1/40: the 4th-order scheme's phase error (w dt)^4 / 4320 ~ 1e-7
    res = frequency_sweep(Tether(d, disc), S.frequency_to_si(ws), amplitude_m_s=U,
                          model=model, modes=1, eigen_points=2,
                          step_s=S.time_to_si(period / 40))
    late = res.t_nondim > horizon - 3 * period
    amp = np.nanmean(res.envelope_nondim[late], axis=0)
    mf = S.displaced_air_mass
    c_si = model.stokes_damping(S)
    exact_amp = np.array([
        abs(_exact_response(disc, ma, c_nd, w,
                            S.force_to_nondim(1.5 * mf * U * S.frequency_to_si(w)
                                              - 1j * c_si * U))[-1])
        for w in ws])
    # mode-1 transient decayed (exp(-zeta w1 t) < 1e-7 over the averaging window); left:
    # the higher modes' transients (damped only through the tip, small tip participation)
    # and the envelope's parabolic-peak sampling error at >= 24 samples per period
    # (~1e-4): a tenth of a percent
    np.testing.assert_allclose(amp, exact_amp, rtol=1e-3)
    w_peak = ws[np.argmax(amp)]
    assert abs(w_peak - w1) <= (ws[1] - ws[0]) + 2 * zeta**2 * w1
    # the sweep's natural frequency is the damped one of the same stability analysis
    frozen = Tether(d, disc, load=TipLoad(added_mass_kg=model.added_mass(S),
                                          damping_n_s_m=_damping_si(c_nd)))
    hist = stability.eigenvalues(frozen, [0.0], k=1)
    assert res.natural_nondim[0, 0] == pytest.approx(hist.lam_nondim[0, 0].imag, rel=1e-12)
    assert res.natural_nondim[0, 0] == pytest.approx(w1 * math.sqrt(1 - zeta**2), rel=0.02)


def test_batched_columns_equal_one_by_one_runs():
    disc, model, ma, c_nd, w1 = _setup(n=8)
    d = dep.hold(S, S.time_to_si(200.0), length_m=L)
    ws = S.frequency_to_si(w1 * np.linspace(0.5, 2.0, 12))   # > 8 columns: wide path
    kw = dict(amplitude_m_s=2.0, model=model, modes=1, eigen_points=2,
              step_s=S.time_to_si(0.25), output_points=801)
    a = frequency_sweep(Tether(d, disc), ws, batched=True, **kw)
    b = frequency_sweep(Tether(d, disc), ws, batched=False, **kw)
    scale = np.max(np.abs(a.tip_nondim))
    assert np.max(np.abs(a.tip_nondim - b.tip_nondim)) <= 1e-12 * scale
    np.testing.assert_array_equal(np.isnan(a.envelope_nondim), np.isnan(b.envelope_nondim))


def test_steady_wind_column_is_removed_from_the_gust_response():
    """Linearity: with a steady wind the sweep reports the gust's own response."""
    disc, model, ma, c_nd, w1 = _setup(n=6)
    d = dep.hold(S, S.time_to_si(150.0), length_m=L)
    ws = S.frequency_to_si(w1 * np.array([0.7, 1.4]))
    kw = dict(amplitude_m_s=1.0, model=model, modes=1, eigen_points=2,
              step_s=S.time_to_si(0.25))
    a = frequency_sweep(Tether(d, disc), ws, **kw)
    b = frequency_sweep(Tether(d, disc), ws, steady_wind=UniformWind(15.0), **kw)
    assert np.max(np.abs(a.tip_nondim - b.tip_nondim)) <= 1e-9 * np.max(np.abs(a.tip_nondim))


def test_crossing_times_and_bad_input():
    t = np.linspace(0.0, 10.0, 11)
    curve = np.column_stack([10.0 - t, 20.0 - t])
    ct = crossing_times(t, curve, [5.5, 15.0])
    np.testing.assert_allclose(ct[0], [4.5, np.nan], equal_nan=True)
    np.testing.assert_allclose(ct[1], [np.nan, 5.0], equal_nan=True)
    tether = Tether(dep.hold(S, 10.0, length_m=L), 4)
    with pytest.raises(InputError, match="frequencies"):
        frequency_sweep(tether, [-1.0], amplitude_m_s=1.0)
    with pytest.raises(InputError, match="drag"):
        frequency_sweep(tether, [1.0], amplitude_m_s=1.0, model=aero_model("drag"))
    with pytest.raises(TypeError):
        frequency_sweep(tether, [1.0], amplitude_m_s=1.0, frequency=2)


@pytest.mark.parametrize("batched", [True, False])
def test_a_failing_integration_is_a_project_error_naming_the_frequency(batched):
    """A gust of 1e200 m/s makes the state explode: the sweep raises IntegrationError
    naming the column's gust frequency (batched: the column of largest deflection; one
    by one: the first run, which fails first) instead of returning truncated arrays."""
    disc, model, ma, c_nd, w1 = _setup(n=6)
    d = dep.hold(S, S.time_to_si(50.0), length_m=L)
    ws = S.frequency_to_si(w1 * np.array([0.7, 1.4]))
    named = f"{ws[1]:.6g}" if batched else f"{ws[0]:.6g}"
    with pytest.raises(IntegrationError, match=rf"gust frequency {named} rad/s failed: the "
                       r"deflection exceeded"):
        frequency_sweep(Tether(d, disc), ws, amplitude_m_s=1e200, model=model, modes=1,
                        eigen_points=2, step_s=S.time_to_si(0.25), batched=batched)


def test_a_foreign_error_in_a_column_is_an_integration_error(monkeypatch):
    """An exception of the numerics (here a singular solve at one frequency) leaves the
    sweep as one IntegrationError line naming that frequency, the cause chained."""
    import tetherdyn.sweep as sw  # noqa: PLC0415 - the module whose simulate is replaced

    disc, model, ma, c_nd, w1 = _setup(n=6)
    d = dep.hold(S, S.time_to_si(50.0), length_m=L)
    ws = S.frequency_to_si(w1 * np.array([0.7, 1.4, 2.1]))
    real = sw.simulate

    def failing(tether, *args, **kwargs):          # the second run (one by one) fails
        failing.calls += 1
        if failing.calls == 2:
            raise np.linalg.LinAlgError("singular step matrix")
        return real(tether, *args, **kwargs)

    failing.calls = 0
    monkeypatch.setattr(sw, "simulate", failing)
    with pytest.raises(IntegrationError, match=rf"gust frequency {ws[1]:.6g} rad/s failed: "
                       "LinAlgError: singular step matrix") as info:
        frequency_sweep(Tether(d, disc), ws, amplitude_m_s=1.0, model=model, modes=1,
                        eigen_points=2, step_s=S.time_to_si(0.25), batched=False)
    assert isinstance(info.value.__cause__, np.linalg.LinAlgError)
    assert "\n" not in str(info.value)
