"""Bad calls of the public API (wrong types, NaN, negative sizes, empty arrays) raise only
the project's errors (:class:`tetherdyn.errors.TetherdynError` subclasses) in one line,
never a foreign ``IndexError``/``ValueError``/``TypeError`` from NumPy, SciPy or LAPACK."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import tetherdyn as td
from tetherdyn import limits
from tetherdyn.errors import TetherdynError
from tetherdyn.nlintegrate import simulate_nonlinear
from tetherdyn.operating import length_sweep, operating_envelope
from tetherdyn.scenario import load_scenario
from tetherdyn.statics import solve_equilibrium

NAN = math.nan
S = td.table1()
DEP = td.constant_rate(S, 1.0, 10.0, initial_length_m=100.0)
TETHER = td.Tether(DEP, 8)
PROBLEM = load_scenario("table1_in_wind").build_statics()
NONLINEAR = load_scenario("nonlinear_ascent").build_nonlinear()
DISC = td.discretize(8)
DATA = Path(td.__file__).parent / "scenarios"


def _profiles():
    from tetherdyn.profiles import synthetic_climatology  # noqa: PLC0415
    return synthetic_climatology((50,))


BAD_CALLS = {
    # system and deployments
    "System nan": lambda: td.System(NAN, 15000.0, 5e5, 10.0),
    "System str": lambda: td.System("heavy", 15000.0, 5e5, 10.0),
    "System negative": lambda: td.System(-1.0, 15000.0, 5e5, 10.0),
    "table1 str": lambda: td.table1("long"),
    "table1 nan": lambda: td.table1(NAN),
    "constant_rate nan": lambda: td.constant_rate(S, NAN, 10.0),
    "constant_rate str": lambda: td.constant_rate(S, "fast", 10.0),
    "constant_rate negative duration": lambda: td.constant_rate(S, 1.0, -1.0),
    "constant_rate system str": lambda: td.constant_rate("table1", 1.0, 10.0),
    "constant_acceleration nan": lambda: td.constant_acceleration(S, NAN, 10.0),
    "start_cruise_stop nan": lambda: td.start_cruise_stop(S, 1.0, NAN),
    "start_cruise_stop negative": lambda: td.start_cruise_stop(S, 1.0, -5.0),
    "hold nan": lambda: td.hold(S, NAN),
    "hold negative length": lambda: td.hold(S, 10.0, length_m=-1.0),
    "from_table empty": lambda: td.from_table(S, time_s=np.array([]), length_m=np.array([])),
    "from_table nan": lambda: td.from_table(S, time_s=np.array([0.0, 1.0]),
                                            length_m=np.array([NAN, 100.0])),
    "from_table 2-D": lambda: td.from_table(S, time_s=np.zeros((2, 2)),
                                            length_m=np.zeros((2, 2))),
    "from_table mismatched": lambda: td.from_table(S, time_s=np.array([0.0, 1.0, 2.0]),
                                                   length_m=np.array([100.0, 101.0])),
    "concatenate none": lambda: td.concatenate(),
    "concatenate str": lambda: td.concatenate("a", "b"),
    # meshes and models
    "Mesh empty": lambda: td.Mesh(np.array([])),
    "Mesh nan": lambda: td.Mesh(np.array([0.0, NAN, 1.0])),
    "Mesh 2-D": lambda: td.Mesh(np.zeros((2, 2))),
    "Mesh decreasing": lambda: td.Mesh(np.array([1.0, 0.5, 0.0])),
    "uniform_mesh 0": lambda: td.uniform_mesh(0),
    "uniform_mesh negative": lambda: td.uniform_mesh(-3),
    "uniform_mesh float": lambda: td.uniform_mesh(2.5),
    "uniform_mesh str": lambda: td.uniform_mesh("ten"),
    "graded_mesh nan": lambda: td.graded_mesh(10, NAN),
    "graded_mesh negative": lambda: td.graded_mesh(10, -2.0),
    "discretize negative": lambda: td.discretize(-1),
    "discretize str": lambda: td.discretize("fine"),
    "Tether mesh 0": lambda: td.Tether(DEP, 0),
    "Tether mesh str": lambda: td.Tether(DEP, "fine"),
    "Tether deployment str": lambda: td.Tether("demo", 8),
    "TipLoad nan": lambda: td.TipLoad(added_mass_kg=NAN),
    "TipLoad negative": lambda: td.TipLoad(added_mass_kg=-1.0),
    # linear analyses
    "simulate wrong shape": lambda: td.simulate(TETHER, np.zeros(3)),
    "simulate nan state": lambda: td.simulate(TETHER, np.full(8, NAN)),
    "simulate span reversed": lambda: td.simulate(TETHER, t_span_s=(5.0, 1.0)),
    "simulate span nan": lambda: td.simulate(TETHER, t_span_s=(NAN, 1.0)),
    "simulate t_eval empty": lambda: td.simulate(TETHER, t_eval_s=np.array([])),
    "simulate t_eval nan": lambda: td.simulate(TETHER, t_eval_s=np.array([0.0, NAN])),
    "simulate step negative": lambda: td.simulate(TETHER, method="rk4", step_s=-1.0),
    "simulate method": lambda: td.simulate(TETHER, method="euler-ish"),
    "simulate rtol nan": lambda: td.simulate(TETHER, rtol=NAN),
    "simulate tether str": lambda: td.simulate("tether"),
    "eigenvalues empty": lambda: td.eigenvalues(TETHER, []),
    "eigenvalues nan": lambda: td.eigenvalues(TETHER, [NAN]),
    "eigenvalues k 0": lambda: td.eigenvalues(TETHER, [1.0], 0),
    "eigenvalues k negative": lambda: td.eigenvalues(TETHER, [1.0], -2),
    "eigenvalues k huge": lambda: td.eigenvalues(TETHER, [1.0], 10**6),
    "eigenvalues k str": lambda: td.eigenvalues(TETHER, [1.0], "three"),
    "eigenvalues 2-D times": lambda: td.eigenvalues(TETHER, np.zeros((2, 2))),
    "classify str": lambda: td.classify("abc"),
    "classify nan rtol": lambda: td.classify(np.array([1j]), rtol=NAN),
    "critical_time k 0": lambda: td.critical_time(TETHER, k=0),
    "critical_time samples negative": lambda: td.critical_time(TETHER, samples=-1),
    "continuum_critical_time str": lambda: td.continuum_critical_time("demo"),
    "converged_critical_time empty": lambda: td.converged_critical_time(TETHER, elements=()),
    "converged_critical_time negative": lambda: td.converged_critical_time(
        TETHER, elements=(-4, 8)),
    "effective_base_tension nan": lambda: td.effective_base_tension(DEP, NAN),
    "frequency_sweep empty": lambda: td.frequency_sweep(TETHER, [], amplitude_m_s=1.0),
    "frequency_sweep nan": lambda: td.frequency_sweep(TETHER, [NAN], amplitude_m_s=1.0),
    "frequency_sweep amplitude nan": lambda: td.frequency_sweep(TETHER, [1.0],
                                                                amplitude_m_s=NAN),
    "compare_with_fe wrong shape": lambda: td.compare_with_fe(TETHER, np.zeros(2)),
    "one_mode_response nan": lambda: td.one_mode_response(DEP, NAN),
    "wkb empty": lambda: td.wkb(DEP, [], amplitude=1.0),
    "wkb amplitude nan": lambda: td.wkb(DEP, [1.0], amplitude=NAN),
    "deployment_chart empty": lambda: td.deployment_chart(S, []),
    "deployment_chart nan": lambda: td.deployment_chart(S, [NAN]),
    "deployment_chart elements 0": lambda: td.deployment_chart(S, [1.0], elements=0),
    "deployment_chart buoyancies empty": lambda: td.deployment_chart(S, [1.0], []),
    "deployment_chart rates str": lambda: td.deployment_chart(S, "fast"),
    "max_safe_elevation nan": lambda: td.max_safe_elevation(S, NAN),
    "max_safe_elevation negative": lambda: td.max_safe_elevation(S, -1.0),
    "max_safe_elevation elements 0": lambda: td.max_safe_elevation(S, 1.0, elements=0),
    "required_buoyancy nan": lambda: td.required_buoyancy(S, NAN, 1.0),
    "required_buoyancy negative": lambda: td.required_buoyancy(S, -5.0, 1.0),
    # aerodynamics and wind
    "aero_model name": lambda: td.aero_model("supersonic"),
    "aero_model nan": lambda: td.aero_model(drag_coefficient=NAN),
    "RepresentativeProfile nan": lambda: td.RepresentativeProfile(background_speed=NAN),
    "TableProfile empty": lambda: td.TableProfile(np.array([]), np.array([])),
    "TableProfile mismatched": lambda: td.TableProfile(np.array([0.0, 1.0]), np.array([1.0])),
    "TableProfile nan": lambda: td.TableProfile(np.array([0.0, NAN]), np.array([1.0, 1.0])),
    "TableProfile 2-D": lambda: td.TableProfile(np.zeros((2, 2)), np.zeros((2, 2))),
    "UniformWind nan": lambda: td.UniformWind(NAN),
    "UniformWind str": lambda: td.UniformWind("calm"),
    "UniformGust nan": lambda: td.UniformGust(NAN, 1.0),
    "UniformGust mismatched": lambda: td.UniformGust(np.array([1.0, 2.0]),
                                                            np.array([1.0, 2.0, 3.0])),
    "SumWind str": lambda: td.SumWind(("a",)),
    "tip_load str": lambda: td.tip_load("paper", td.UniformWind(1.0), DEP),
    "monitor_inclination str": lambda: td.monitor_inclination("solution"),
    # closed forms
    "natural_frequencies nan": lambda: td.natural_frequencies(S, NAN),
    "natural_frequencies negative": lambda: td.natural_frequencies(S, -1.0),
    "natural_frequencies modes 0": lambda: td.natural_frequencies(S, 100.0, 0),
    "natural_frequencies modes negative": lambda: td.natural_frequencies(S, 100.0, -2),
    "continuum_frequencies nan": lambda: td.continuum_frequencies(NAN, 1.0, 1.0),
    "continuum_frequencies negative": lambda: td.continuum_frequencies(1.0, -1.0, 1.0),
    "continuum_frequencies modes 0": lambda: td.continuum_frequencies(1.0, 1.0, 1.0, 0),
    "mode_shape empty": lambda: td.mode_shape([], 1.0, 1.0, 1.0),
    "mode_shape mode 0": lambda: td.mode_shape([0.5], 1.0, 1.0, 1.0, 0),
    "static_deflection nan": lambda: td.static_deflection(S, NAN, 1.0, [0.0]),
    "divergence_length nan": lambda: td.divergence_length(S, NAN),
    "divergence_length str": lambda: td.divergence_length(S, "fast"),
    "fe_divergence_length elements negative": lambda: td.fe_divergence_length(S, 1.0, -1),
    "fe_divergence_length nan": lambda: td.fe_divergence_length(S, NAN, 10),
    "matrices nan": lambda: td.matrices(DISC, NAN, 0.0, 0.0, 1.0, 1.0),
    "matrices str": lambda: td.matrices("disc", 1.0, 0.0, 0.0, 1.0, 1.0),
    "critical_length_nondim elements 0": lambda: td.critical_length_nondim(0, 1.0, 1e-3),
    "critical_length_nondim nan": lambda: td.critical_length_nondim(10, NAN, 1e-3),
    # scenarios and results
    "load_scenario empty name": lambda: td.load_scenario(""),
    "load_scenario int": lambda: td.load_scenario(123),
    "scenario_from_dict str": lambda: td.scenario_from_dict("demo"),
    "scenario_from_dict nested": lambda: td.scenario_from_dict({"system": [1, 2]}),
    "run_scenario str": lambda: td.run_scenario("demo"),
    "to_dataset str": lambda: td.to_dataset("solution"),
    "read_netcdf missing": lambda: td.read_netcdf(DATA / "no_such_file.nc"),
    "read_netcdf not netcdf": lambda: td.read_netcdf(DATA / "demo.toml"),
    # statics, nonlinear integration, envelopes, ensembles
    "solve_equilibrium nan": lambda: solve_equilibrium(PROBLEM, NAN),
    "solve_equilibrium negative": lambda: solve_equilibrium(PROBLEM, -1.0),
    "solve_equilibrium str length": lambda: solve_equilibrium(PROBLEM, "long"),
    "solve_equilibrium mesh 0": lambda: solve_equilibrium(PROBLEM, 500.0, mesh=0),
    "solve_equilibrium mesh negative": lambda: solve_equilibrium(PROBLEM, 500.0, mesh=-5),
    "solve_equilibrium initial shape": lambda: solve_equilibrium(PROBLEM, 500.0, mesh=10,
                                                                 initial=np.zeros((2, 2))),
    "solve_equilibrium initial nan": lambda: solve_equilibrium(
        PROBLEM, 500.0, mesh=4, initial=np.full((5, 3), NAN)),
    "solve_equilibrium problem str": lambda: solve_equilibrium("problem", 500.0),
    "solve_equilibrium rate nan": lambda: solve_equilibrium(PROBLEM, 500.0, rate_m_s=NAN),
    "solve_equilibrium xtol negative": lambda: solve_equilibrium(PROBLEM, 500.0, xtol=-1.0),
    "solve_equilibrium max_iter 0": lambda: solve_equilibrium(PROBLEM, 500.0, max_iter=0),
    "solve_equilibrium family shape": lambda: solve_equilibrium(
        PROBLEM, 500.0, mesh=4, rate_m_s=1.0, family_derivative=np.zeros(3)),
    "simulate_nonlinear model str": lambda: simulate_nonlinear("model"),
    "simulate_nonlinear span nan": lambda: simulate_nonlinear(NONLINEAR, t_span_s=(NAN, 1.0)),
    "simulate_nonlinear span reversed": lambda: simulate_nonlinear(NONLINEAR,
                                                                   t_span_s=(5.0, 1.0)),
    "simulate_nonlinear step negative": lambda: simulate_nonlinear(NONLINEAR, step_s=-1.0),
    "simulate_nonlinear step str": lambda: simulate_nonlinear(NONLINEAR, step_s="small"),
    "simulate_nonlinear rtol nan": lambda: simulate_nonlinear(NONLINEAR, rtol=NAN),
    "simulate_nonlinear rho nan": lambda: simulate_nonlinear(NONLINEAR, rho_infinity=NAN),
    "simulate_nonlinear t_eval nan": lambda: simulate_nonlinear(
        NONLINEAR, t_span_s=(0.0, 1.0), t_eval_s=np.array([0.0, NAN])),
    "simulate_nonlinear t_eval empty": lambda: simulate_nonlinear(
        NONLINEAR, t_span_s=(0.0, 1.0), t_eval_s=np.array([])),
    "simulate_nonlinear initial shape": lambda: simulate_nonlinear(
        NONLINEAR, (np.zeros((2, 3)), np.zeros((2, 3)))),
    "simulate_nonlinear initial str": lambda: simulate_nonlinear(NONLINEAR, "upright"),
    "simulate_nonlinear events": lambda: simulate_nonlinear(NONLINEAR, events=("boom",)),
    "simulate_nonlinear max_newton 0": lambda: simulate_nonlinear(
        NONLINEAR, t_span_s=(0.0, 1.0), max_newton=0),
    "simulate_nonlinear kernels": lambda: simulate_nonlinear(NONLINEAR, kernels="fortran"),
    "operating_envelope empty": lambda: operating_envelope(PROBLEM, [], [100.0]),
    "operating_envelope nan speed": lambda: operating_envelope(PROBLEM, [NAN], [100.0]),
    "operating_envelope nan length": lambda: operating_envelope(PROBLEM, [1.0], [NAN]),
    "operating_envelope negative length": lambda: operating_envelope(PROBLEM, [1.0], [-1.0]),
    "operating_envelope str": lambda: operating_envelope(PROBLEM, "windy", [100.0]),
    "operating_envelope 2-D": lambda: operating_envelope(PROBLEM, np.zeros((2, 2)), [100.0]),
    "operating_envelope mesh 0": lambda: operating_envelope(PROBLEM, [1.0], [100.0], mesh=0),
    "operating_envelope problem str": lambda: operating_envelope("problem", [1.0], [100.0]),
    "length_sweep empty": lambda: list(length_sweep(PROBLEM, [], mesh=4)),
    "length_sweep nan": lambda: list(length_sweep(PROBLEM, [NAN], mesh=4)),
    "run_ensemble empty lengths": lambda: _ensemble([]),
    "run_ensemble nan length": lambda: _ensemble([NAN]),
    "run_ensemble negative mesh": lambda: _ensemble([500.0], mesh=-1),
    "run_ensemble profiles str": lambda: _ensemble([500.0], profiles="winds"),
    "run_ensemble rates empty": lambda: _ensemble([500.0], rates_m_s=()),
    "run_ensemble rates nan": lambda: _ensemble([500.0], rates_m_s=(NAN,)),
    "run_ensemble analysis": lambda: _ensemble([500.0], analysis="guess"),
}


def _ensemble(lengths, *, profiles=None, **kw):
    from tetherdyn.ensemble import run_ensemble  # noqa: PLC0415 - dask, loaded when used
    # no scheduler: a call that slipped past the checks runs serially (under the test's
    # work budget) instead of failing to connect, which would hide the missing check
    return run_ensemble(PROBLEM, _profiles() if profiles is None else profiles, lengths,
                        **kw)


@pytest.mark.parametrize("name", sorted(BAD_CALLS))
def test_bad_public_calls_raise_only_the_projects_errors(name):
    with limits.budget(max_work=1e10):  # a call that slips through stays short
        try:
            BAD_CALLS[name]()
        except TetherdynError as exc:
            msg = str(exc)
            assert msg and "\n" not in msg and len(msg) < 400, msg
            return
        except Exception as exc:  # the point: which type escapes
            pytest.fail(f"{name}: {type(exc).__name__} escaped: {exc}")
    pytest.fail(f"{name}: accepted")
