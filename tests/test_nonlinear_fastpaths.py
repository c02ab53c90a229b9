"""The nonlinear model's per-evaluation shortcuts against its general code.

* :meth:`NonlinearTether._aerostat` (the aerostat's loads of one state in scalar
  arithmetic) against the models it is made of and the static solver's aerostat load,
  for every lift model, a constant and a Reynolds-dependent drag, steady, unsteady and
  summed winds with a tabulated direction, two atmospheres, with and without the
  environment given;
* the deployment-state cache of :meth:`NonlinearTether.state_si` against the deployment
  itself, and a copy with another deployment not sharing it.
"""

from __future__ import annotations

import itertools
import os
import subprocess
import sys
import warnings
from dataclasses import replace

import numpy as np
import pytest

import tetherdyn.integrate as integrate
from tetherdyn.aerodynamics import ConstantDrag, MorrisonDrag, sphere_drag
from tetherdyn.atmosphere import ConstantAtmosphere, StandardAtmosphere
from tetherdyn.deployment import constant_acceleration, constant_rate
from tetherdyn.lift import ConstantVolumeLift, FixedLift, PressureHeightLift, VentedLift
from tetherdyn.nonlinear import STATE_CACHE, NonlinearTether
from tetherdyn.statics import StaticsProblem, _aerostat_load
from tetherdyn.system import table1
from tetherdyn.tethermodel import Aerostat, HorizontalWind, TetherLine
from tetherdyn.wind import RepresentativeProfile, SumWind, UniformGust

S = table1(reference_length=800.0)
DEP = constant_acceleration(S, 0.05, 60.0, 3000.0, 1.2)
VOLUME = 4.0 / 3.0 * np.pi * S.radius**3
LIFTS = [FixedLift(S.buoyancy), ConstantVolumeLift(VOLUME, 0.17 * VOLUME),
         VentedLift(VOLUME), PressureHeightLift(VOLUME, 1500.0)]
DRAGS = [ConstantDrag(0.3), MorrisonDrag()]
WINDS = [None, HorizontalWind(RepresentativeProfile(), 250.0),
         HorizontalWind(UniformGust(3.0, 0.2, 0.3), 200.0, scale=1.3),
         HorizontalWind(SumWind((RepresentativeProfile(), UniformGust(2.0, 0.5))),
                        np.array([200.0, 260.0, 300.0]), np.array([0.0, 1000.0, 3000.0]))]
ATMOSPHERES = [ConstantAtmosphere(1.1), StandardAtmosphere()]


def _model(lift, drag, wind, atmosphere, deployment=DEP):
    aerostat = Aerostat(S.aerostat_mass, S.radius, lift, drag, 0.5)
    tether = TetherLine(S.tether_mass_per_length, 5e7, diameter_m=0.03)
    problem = StaticsProblem(tether, aerostat, wind, atmosphere, S.gravity)
    return NonlinearTether(problem, deployment, mesh=6, kernels="numpy")


@pytest.mark.parametrize(("lift", "drag"), list(itertools.product(LIFTS, DRAGS)),
                         ids=lambda x: type(x).__name__)
def test_aerostat_loads_are_the_sum_of_their_parts(lift, drag):
    """The scalar aerostat loads against the models they are made of, each evaluated by
    its own (vectorised) code: lift minus weight (the lift model), the sphere drag on
    the relative wind (:func:`tetherdyn.aerodynamics.sphere_drag`), the unsteady-wind
    force ``(1 + C_a) rho Vol du/dt`` and the inertia ``M_a a``
    (:meth:`NonlinearTether.aerostat_mass_kg`); and, at rest in a steady wind, the
    static solver's own aerostat load (``statics._aerostat_load``)."""
    rng = np.random.default_rng(1)
    for wind, atmosphere in itertools.product(WINDS, ATMOSPHERES):
        m = _model(lift, drag, wind, atmosphere)
        p, ae = m.problem, m.problem.aerostat
        for _ in range(5):
            t = float(rng.uniform(0.0, 100.0))
            r = rng.normal(size=3) * 100.0 + np.array([0.0, 0.0, rng.uniform(50.0, 4000.0)])
            v = rng.normal(size=3) * 5.0
            a = rng.normal(size=3)
            z = np.array(r[2])
            with warnings.catch_warnings():
                warnings.filterwarnings("ignore", message="sphere drag: Reynolds")
                R, f = m._aerostat(t, r, v, a)
                rho, u = atmosphere.density(z), m.wind(z, t)
                given, _ = m._aerostat(t, r, v, a, (rho, u))
                B, m_gas = p.aerostat_state(z)
                want = sphere_drag(rho, atmosphere.viscosity(z), ae.radius_m, u - v, ae.drag)
                want = want + (1.0 + ae.added_mass_coefficient) * rho * ae.volume_m3 \
                    * m.wind_rate(z, t)
                want[2] += B - (ae.mass_kg + m_gas) * p.gravity_m_s2
                rest = _aerostat_load(p, r, 1.0, None, None)
                f_rest = m._aerostat(t, r, np.zeros(3), np.zeros(3))[1]
            assert R.shape == f.shape == (3,)
            scale = 1.0 + float(np.max(np.abs(want)))
            # the same formulas, operations in another order: round-off of the largest load
            assert np.max(np.abs(f - want)) <= 1e-14 * scale
            assert np.max(np.abs(R - (m.aerostat_mass_kg(r[2]) * a - f))) <= 1e-14 * scale
            assert np.max(np.abs(given - R)) <= 1e-14 * scale
            if wind is None or wind.field.steady:      # statics has no unsteady force
                assert np.max(np.abs(f_rest - rest)) <= 1e-14 * (1.0 + np.max(np.abs(rest)))


def test_state_cache_returns_the_deployments_state():
    m = _model(LIFTS[0], DRAGS[0], WINDS[1], ATMOSPHERES[0])
    times = [0.0, 10.0, 20.5, 30.0, 10.0, 47.25, 0.0, 20.5]   # revisits, beyond the cache
    for t in times:
        got = m.state_si(t)
        want = tuple(float(x) for x in DEP.state_si(t))
        assert got == want
    assert len(m._last_state[0]) == STATE_CACHE
    other = constant_rate(S, 2.0, 100.0, initial_length_m=500.0)
    copy = replace(m, deployment=other)
    for t in times:
        assert copy.state_si(t) == tuple(float(x) for x in other.state_si(t))
        assert m.state_si(t) == tuple(float(x) for x in DEP.state_si(t))


def test_the_kernel_default_is_read_when_a_model_is_built(monkeypatch):
    """A model without ``kernels=`` takes :data:`tetherdyn.integrate.DEFAULT_KERNELS` as
    it is when the model is built (a caller such as ``reproduce`` may switch it)."""
    problem = _model(LIFTS[0], DRAGS[0], WINDS[1], ATMOSPHERES[0]).problem
    for name in ("numpy", "numba"):
        monkeypatch.setattr(integrate, "DEFAULT_KERNELS", name)
        assert NonlinearTether(problem, DEP, mesh=4).kernels == name


def test_a_numpy_model_keeps_its_statics_on_numpy():
    """``kernels="numpy"``: the quasi-static start (a static solve, then Newton on the
    model) runs without numba even when the environment's default is the compiled path."""
    code = ("import sys\n"
            "from tetherdyn.deployment import constant_rate\n"
            "from tetherdyn.nonlinear import NonlinearTether\n"
            "from tetherdyn.statics import StaticsProblem, _aerostat_load\n"
            "from tetherdyn.system import table1\n"
            "from tetherdyn.tethermodel import HorizontalWind\n"
            "s = table1(reference_length=800.0)\n"
            "p = StaticsProblem.from_system(s, axial_stiffness_n=5e7, diameter_m=0.03,\n"
            "    wind=HorizontalWind.uniform(8.0))\n"
            "m = NonlinearTether(p, constant_rate(s, 1.2, 100.0, initial_length_m=800.0),\n"
            "    mesh=8, kernels='numpy')\n"
            "m.quasi_static_state()\n"
            "print('numba' in sys.modules)\n")
    env = {**os.environ, "TETHERDYN_KERNELS": "numba"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env=env)
    assert out.stdout.strip().splitlines()[-1] == "False"
