"""The nonlinear run's diagnostics at its output times (evaluated for all times at once)
against the model's own evaluation of each output state (the full residual, one state at
a time: :meth:`tetherdyn.nonlinear.NonlinearTether.diagnostics`)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from tetherdyn.atmosphere import StandardAtmosphere
from tetherdyn.deployment import start_cruise_stop
from tetherdyn.nlintegrate import simulate_nonlinear
from tetherdyn.nonlinear import NonlinearTether
from tetherdyn.statics import StaticsProblem
from tetherdyn.system import table1
from tetherdyn.tethermodel import HorizontalWind
from tetherdyn.wind import RepresentativeProfile, UniformGust


def _model(kernels: str, *, wind, **options) -> NonlinearTether:
    s = table1(reference_length=1.0)
    dep = start_cruise_stop(s, rate_m_s=1.2, ramp_time_s=60.0, target_length_m=600.0)
    p = StaticsProblem.from_system(s, axial_stiffness_n=4.1e7, diameter_m=0.03, wind=wind,
                                   atmosphere=StandardAtmosphere())
    return NonlinearTether(p, dep, mesh=8, kernels=kernels, **options)


STEADY = HorizontalWind(RepresentativeProfile(), 270.0)
GUSTY = HorizontalWind(RepresentativeProfile() + UniformGust(np.array(2.0), np.array(0.05)),
                       270.0)
CASES = {
    "steady wind, Kelvin-Voigt": dict(wind=STEADY, internal_damping_n_s=2e5),
    "unsteady wind, ground": dict(wind=GUSTY, ground_stiffness_n_m2=4e3,
                                  ground_damping_n_s_m2=100.0),
    "no wind": dict(wind=None),
}


@pytest.mark.parametrize("kernels", ["numba", "numpy"])
@pytest.mark.parametrize("case", list(CASES))
def test_output_diagnostics_equal_the_per_state_evaluation(kernels, case):
    m = _model(kernels, **CASES[case])
    t0, _ = m.horizon_s
    te = np.linspace(t0, t0 + 150.0, 31)
    sol = simulate_nonlinear(m, t_span_s=(t0, t0 + 150.0), t_eval_s=te)
    assert sol.status == 0 and sol.time_s.size == te.size
    ref = [m.diagnostics(float(t), sol.position_m[i], sol.velocity_m_s[i],
                         sol.acceleration_m_s2[i], with_energies=False)
           for i, t in enumerate(sol.time_s)]
    # the same sums in another order: equal to round-off on the largest value
    for got, want in ((sol.tension_n, [d.tension_n for d in ref]),
                      (sol.winch_tension_n, [d.winch_tension_n for d in ref]),
                      (sol.vertical_winch_n, [d.vertical_winch_n for d in ref]),
                      (sol.winch_angle_deg, [d.winch_angle_deg for d in ref])):
        want = np.asarray(want)
        scale = max(float(np.max(np.abs(want))), 1e-300)
        assert np.max(np.abs(got - want)) <= 1e-12 * scale


def test_output_diagnostics_at_the_steps_equal_the_step_diagnostics():
    """Output at the accepted steps (no ``t_eval_s``): the diagnostics of each step's
    state by the model's own per-state evaluation, and the same times given as
    ``t_eval_s`` (interpolation at the nodes returns the step states) agree."""
    m = _model("numpy", wind=STEADY)
    t0, _ = m.horizon_s
    a = simulate_nonlinear(m, t_span_s=(t0, t0 + 80.0))
    ref = [m.diagnostics(float(t), a.position_m[i], a.velocity_m_s[i],
                         a.acceleration_m_s2[i], with_energies=False)
           for i, t in enumerate(a.time_s)]
    for name, attr in (("tension_n", "tension_n"), ("winch_tension_n", "winch_tension_n"),
                       ("vertical_winch_n", "vertical_winch_n"),
                       ("winch_angle_deg", "winch_angle_deg")):
        want = np.asarray([getattr(d, attr) for d in ref])
        got = getattr(a, name)
        assert np.max(np.abs(got - want)) <= 1e-12 * float(np.max(np.abs(want)))
    b = simulate_nonlinear(replace(m), t_span_s=(t0, t0 + 80.0), t_eval_s=a.time_s)
    for name in ("tension_n", "winch_tension_n", "vertical_winch_n", "winch_angle_deg"):
        x, y = getattr(a, name), getattr(b, name)
        assert np.max(np.abs(x - y)) <= 1e-9 * float(np.max(np.abs(x)))
