"""Forced response in wind, the two case studies, scenarios and commands."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from tetherdyn import exact, initial
from tetherdyn.casestudy import OVERRUN, case_study_path, run_case_study
from tetherdyn.cli import main
from tetherdyn.errors import InputError, ScenarioError
from tetherdyn.model import Tether
from tetherdyn.reproduce import scenario_files
from tetherdyn.scenario import forced_response, load_scenario, scenario_from_dict

FAST = {"integrator": {"rtol": 1e-4, "output_points": 801}}


def _cruise_time(system, length_m, rate=1.2, ramp=500.0, start=1.0):
    """Time [s] at which the start-cruise-stop profile reaches ``length_m`` in the cruise."""
    return ramp + (length_m - start - rate * ramp / 2) / rate


def test_case_study_1_is_stable_throughout():
    sc = load_scenario(case_study_path(1)).updated(FAST | {"mesh": {"elements": 20}})
    cs = run_case_study(sc, eigen_points=40)
    s = cs.forced.system
    assert cs.stable and "STABLE" in cs.verdict
    assert not cs.critical.found and not cs.continuum.found
    assert cs.forced.solution.status == 0
    assert cs.simulated_onset_s is None
    # 5 km is below the zero-base-tension height of the Table 1 aerostat
    assert 5000.0 < s.zero_base_tension_length
    lam = cs.history.lam_nondim
    assert np.all(lam.real <= cs.history.rtol * np.abs(lam))
    assert cs.forced.inclination.warning is None
    ds = cs.to_dataset()
    assert ds.attrs["stable"] == 1 and "wind_profile_m_s" in ds


def test_case_study_2_diverges_during_the_cruise_at_the_predicted_time():
    n = 30
    sc = load_scenario(case_study_path(2)).updated(FAST | {"mesh": {"elements": n}})
    cs = run_case_study(sc, eigen_points=40)
    s = cs.forced.system
    assert not cs.stable and "UNSTABLE" in cs.verdict
    # closed forms for the constant-rate cruise (docs/theory.md section 4)
    t_cont = _cruise_time(s, exact.divergence_length(s, 1.2))
    t_fe = _cruise_time(s, exact.fe_divergence_length(s, 1.2, n))
    t_fe20 = _cruise_time(s, exact.fe_divergence_length(s, 1.2, 20))
    assert cs.continuum.time_s == pytest.approx(t_cont, rel=1e-9)
    assert cs.critical.time_s == pytest.approx(t_fe, rel=1e-6)
    assert t_cont < cs.critical.time_s < t_fe20
    assert cs.critical.time_s < 10000.0                   # during the cruise
    # the simulation shows it: E_P < 0 needs an indefinite K, so not before t*_FE, and
    # it appears within the run's overrun past t*
    onset = cs.simulated_onset_s
    assert onset is not None
    assert cs.critical.time_s <= onset <= cs.critical.time_s + OVERRUN * cs.critical.time_s
    text = cs.summary()
    assert "divergence" in text and "raise the buoyancy" in text
    # wind pushes downwind (positive y) while stable
    before = cs.forced.solution.time_s < cs.continuum.time_s
    assert np.mean(cs.forced.solution.tip_deflection_m[before, 0]) > 0


def test_figures_16_and_17_are_drawn_from_the_case_study_files():
    for i, n in ((1, 16), (2, 17)):
        assert scenario_files(n) == [case_study_path(i)]


def test_forced_response_from_equilibrium_in_a_uniform_wind_stays_put():
    """Steady uniform drag at fixed length, started on the static deflection."""
    data = {
        "system": {"preset": "table1", "reference_length_m": 1000.0},
        "deployment": {"kind": "hold", "duration_s": 200.0, "initial_length_m": 1000.0},
        "mesh": {"elements": 10},
        "wind": {"profile": "uniform", "speed_m_s": 3.0, "model": "drag",
                 "drag_coefficient": 0.3, "start": "equilibrium"},
        "integrator": {"rtol": 1e-8, "output_points": 51},
    }
    fr = forced_response(scenario_from_dict(data))
    s = fr.system
    q = fr.solution.deflection_m[:, :, 0]
    H = 0.5 * s.air_density * 0.3 * np.pi * s.radius**2 * 9.0
    y = exact.static_deflection(s, 1000.0, H, fr.solution.disc.mesh.free_nodes * 1000.0)
    np.testing.assert_allclose(q[0], y, rtol=5e-3)   # O(h^2), h = 0.1
    assert np.max(np.abs(q - q[:1])) <= 1e-10 * np.max(np.abs(q[0]))
    ds = fr.to_dataset()
    assert float(ds["wind_speed_m_s"][0]) == pytest.approx(3.0)


@pytest.mark.parametrize(
    "wind, match",
    [
        ({"model": "stokes"}, "model"),
        ({"drag_coefficient": -0.2}, "drag_coefficient"),
        ({"gust_frequency_rad_s": 1.0}, "amplitude"),
        ({"profile": "uniform"}, "speed_m_s"),
        ({"profle": "table"}, "unknown key"),
    ],
)
def test_bad_wind_sections(wind, match):
    data = {"system": {"preset": "table1"},
            "deployment": {"kind": "hold", "duration_s": 10.0}, "wind": wind}
    with pytest.raises(ScenarioError, match=match):
        scenario_from_dict(data)


def test_bad_wind_table_in_scenario(tmp_path):
    (tmp_path / "w.csv").write_text("altitude_m,speed_m_s\n0,1\n100,2\n")
    data = {"system": {"preset": "table1"},
            "deployment": {"kind": "hold", "duration_s": 10.0, "initial_length_m": 500.0},
            "wind": {"profile": "table", "table": "w.csv", "start": "equilibrium"}}
    sc = scenario_from_dict(data, folder=tmp_path)
    with pytest.raises(InputError, match="outside the table"):
        forced_response(sc)


def test_case_study_command_rejects_unknown_case(capsys):
    assert main(["case-study", "3"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no case study" in err[0]
    with pytest.raises(InputError):
        case_study_path(7)


def test_sweep_command_writes_surface_and_figure(tmp_path, capsys):
    text = """
[system]
preset = "table1"
reference_length_m = 2000.0
[deployment]
kind = "constant_rate"
rate_m_s = 1.0
duration_s = 600.0
initial_length_m = 2000.0
[mesh]
elements = 6
[wind]
gust_amplitude_m_s = 1.0
model = "paper"
[sweep]
frequencies_rad_s = [0.02, 0.1]
frequency_count = 4
eigen_points = 5
"""
    p = tmp_path / "s.toml"
    p.write_text(text)
    out = tmp_path / "out"
    assert main(["sweep", str(p), "-o", str(out), "-q"]) == 0
    with xr.open_dataset(out / "s_sweep.nc") as ds:
        assert ds["envelope_m"].shape[1] == 4
        assert ds["natural_frequency_rad_s"].shape == (5, 3)
        np.testing.assert_allclose(ds["frequency_rad_s"].values, np.linspace(0.02, 0.1, 4))
    assert (out / "s_sweep.png").stat().st_size > 0
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace('model = "paper"', 'model = "drag"'))
    capsys.readouterr()
    assert main(["sweep", str(bad), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "drag" in err[0]


def test_scenario_without_wind_runs_the_bare_tether_from_its_initial_state():
    data = {"system": {"preset": "table1"},
            "deployment": {"kind": "constant_rate", "rate_m_s": 1.2, "duration_s": 50.0},
            "mesh": {"elements": 6}, "initial": {"kind": "mode", "tip_amplitude_m": 0.01},
            "integrator": {"output_points": 11}}
    fr = forced_response(scenario_from_dict(data))
    assert fr.load.added_mass_kg == 0.0 and fr.load.force_n is None
    assert fr.start == "initial"
    q0, _ = initial.mode(Tether(fr.deployment, fr.solution.disc), mode=1,
                         tip_amplitude_m=0.01)           # at the start of the deployment
    np.testing.assert_allclose(fr.solution.deflection_m[0, :, 0], q0, rtol=1e-12)


def test_descent_in_wind_flutters_from_the_start_and_runs_the_whole_deployment():
    """A descent is flutter-unstable from t0 (docs/theory.md section 4): the verdict says so and,
    unlike divergence, the run is not cut short at t* (that would leave no run at all)."""
    path = case_study_path("1").parent / "fig15_gust_descent.toml"
    cs = run_case_study(load_scenario(path).updated({"mesh": {"elements": 8}}), eigen_points=10)
    t0, t1 = cs.forced.solution.deployment.horizon_nondim
    assert cs.critical.kind == "flutter" and cs.critical.t_nondim == pytest.approx(t0)
    assert not cs.stable and "flutter" in cs.verdict
    assert cs.forced.solution.t_nondim[-1] == pytest.approx(t1)
