"""Case studies re-run with the nonlinear model beside the linear one
(tetherdyn.casestudy.nonlinear_case_study, `tetherdyn case-study --model`).

A short case-study ascent (1 m -> 800 m at 1.2 m/s in the packaged wind table, 6
elements) keeps each run to a few seconds. Checked against what does not come from the
code under test: the vertical force balance of the aerostat at the start (ISA density
times the sphere's volume, minus the hull, helium and 1 m of tether weights), the linear
model's base tension ``F - m a - rhoA (g + a) L`` from the deployment's own ``L, a``,
and the dataset's round trip through NetCDF (CF attributes, units on every variable).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tetherdyn.atmosphere import StandardAtmosphere
from tetherdyn.casefigures import comparison_figure
from tetherdyn.casestudy import nonlinear_case_study, run_case_study
from tetherdyn.cli import main
from tetherdyn.lift import sphere_volume
from tetherdyn.results import read_netcdf, write_netcdf

SHORT = """\
[system]
preset = "table1"

[deployment]
kind = "start_cruise_stop"
rate_m_s = 1.2
ramp_time_s = 60.0
target_length_m = 800.0

[mesh]
elements = 6

[wind]
profile = "table"
model = "paper"
start = "equilibrium"
inclination_limit_deg = 5.0
stability_added_mass = true

[integrator]
rtol = 1e-5
output_points = 101
"""


@pytest.fixture(scope="module")
def short(tmp_path_factory):
    path = tmp_path_factory.mktemp("case") / "short_case.toml"
    path.write_text(SHORT)
    return path


@pytest.fixture(scope="module")
def both(short):
    cs = run_case_study(short, eigen_points=8)
    return cs, nonlinear_case_study(short, linear=cs, samples=8)


def test_start_is_the_vertical_balance_of_the_isa_sphere(both):
    _, ncs = both
    sol = ncs.solution
    p = sol.model.problem
    s = ncs.linear.forced.system
    z = float(sol.aerostat_position_m[0, 2])
    rho = float(StandardAtmosphere().density(z))
    gas = p.aerostat.lift.gas_mass_kg
    expect = (rho * sphere_volume(s.radius) * s.gravity - (s.aerostat_mass + gas) * s.gravity
              - s.tether_mass_per_length * s.gravity * float(sol.length_m[0]))
    # at rest at the start (rate and acceleration zero); the tether's own air buoyancy
    # (0.02 N per metre) and the solver tolerance are far below 1e-6 of the lift
    assert sol.length_m[0] == pytest.approx(1.0)
    assert sol.vertical_winch_n[0] == pytest.approx(expect, rel=1e-6)
    assert "ISA, constant-volume helium sphere" in ncs.description


def test_dataset_round_trip_and_the_linear_base_tension(both, tmp_path):
    cs, ncs = both
    ds = ncs.to_dataset()
    path = write_netcdf(ds, tmp_path / "cmp.nc")
    back = read_netcdf(path)
    assert back.attrs["Conventions"] == "CF-1.10" and "created by tetherdyn" in \
        back.attrs["history"]
    assert back.attrs["scenario_text"] == SHORT
    assert back["time"].attrs["units"] == "s"
    for name in back.data_vars:
        assert back[name].attrs.get("units") and back[name].attrs.get("long_name"), name
        np.testing.assert_array_equal(back[name].values, ds[name].values)
    # the nonlinear run sits on its own output times
    sol = ncs.solution
    j = np.searchsorted(back["time"].values, sol.time_s)
    np.testing.assert_allclose(back["nonlinear_winch_tension_n"].values[j],
                               sol.winch_tension_n, rtol=1e-12)
    np.testing.assert_allclose(back["nonlinear_altitude_m"].values[j],
                               sol.aerostat_position_m[:, 2], rtol=1e-12)
    # the linear model's base tension P(0, t) = F - m a - rhoA (g + a) L
    s, dep = cs.forced.system, cs.forced.deployment
    t = back["time"].values
    L, _, a = (np.asarray(x, dtype=float) for x in dep.state_si(t))
    p_b = s.net_lift - s.aerostat_mass * a - s.tether_mass_per_length * (s.gravity + a) * L
    np.testing.assert_allclose(back["linear_winch_tension_n"].values, p_b, rtol=1e-9)
    np.testing.assert_allclose(back["length_m"].values, L, rtol=1e-12)
    # the linear offset is the tip deflection's size
    tl = cs.forced.solution.time_s
    k = np.searchsorted(t, tl)
    np.testing.assert_allclose(back["linear_blow_by_m"].values[k],
                               np.abs(cs.forced.solution.tip_deflection_m[:, 0]), rtol=1e-12)
    assert set(back["limit"].values) >= {"touchdown", "eigenvalue", "working_load"}
    assert back.attrs["linear_verdict"] == cs.verdict
    assert back.attrs["nonlinear_first_limit"] == ncs.limits.limit


def test_summary_and_figure(both):
    cs, ncs = both
    text = ncs.summary()
    assert text.startswith("short_case, nonlinear model (ISA")
    assert f"  linear model: {cs.verdict}" in text
    assert f"first limit of the deflected state: {ncs.limits.message}" in text
    wl = ncs.working_load_exceeded_s()
    # a sea-level fill pulls more than the 900 kN working load while the tether is short:
    # the start's vertical balance (as in the first test) is above it
    sol, s = ncs.solution, cs.forced.system
    rho = float(StandardAtmosphere().density(float(sol.aerostat_position_m[0, 2])))
    pull = (rho * sphere_volume(s.radius) * s.gravity
            - (s.aerostat_mass + sol.model.problem.aerostat.lift.gas_mass_kg) * s.gravity
            - s.tether_mass_per_length * s.gravity * float(sol.length_m[0]))
    assert pull > 900e3
    assert wl is not None and wl[0] == 0.0 and "working load 900 kN exceeded" in text
    fig = comparison_figure(ncs)
    assert len(fig.axes) == 4
    labels = {ln.get_label() for ax in fig.axes for ln in ax.get_lines()}
    assert {"linear (paper)", "nonlinear (ISA)"} <= labels


def test_paper_atmosphere_has_the_linear_lift(short):
    ncs = nonlinear_case_study(short, atmosphere="paper", samples=4, mesh=4)
    assert ncs.linear is None and "fixed lift 500 kN" in ncs.description
    sol = ncs.solution
    s = 500e3 - 15000.0 * 9.81 - 3.75 * 9.81 * float(sol.length_m[0])
    assert sol.vertical_winch_n[0] == pytest.approx(s, rel=1e-6)
    assert "linear_altitude_m" not in ncs.to_dataset()


def test_command_side_by_side_and_up_front_refusal(short, tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    args = ["case-study", str(short), "-o", str(out), "--no-statics", "--eigen-points", "8",
            "--mesh", "4"]
    # the linear files would be new, but the nonlinear one exists -> refused first
    (out / "short_case_nonlinear.nc").write_bytes(b"earlier")
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "short_case_nonlinear.nc exists" in err[-1]
    assert sorted(p.name for p in out.iterdir()) == ["short_case_nonlinear.nc"]
    assert main([*args, "--overwrite"]) == 0
    text = capsys.readouterr().out
    assert "short_case, nonlinear model (ISA" in text and "  linear model: STABLE" in text
    for name in ("short_case.nc", "short_case.png", "short_case_nonlinear.nc",
                 "short_case_nonlinear.png"):
        assert f"wrote {out / name}" in text
    ds = read_netcdf(out / "short_case_nonlinear.nc")
    assert "linear_blow_by_m" in ds and math.isfinite(float(ds["nonlinear_blow_by_m"][-1]))
    # --model linear: the linear files only
    lin = tmp_path / "linear"
    assert main(["case-study", str(short), "-o", str(lin), "--no-statics", "--eigen-points",
                 "8", "--mesh", "4", "--model", "linear"]) == 0
    assert "nonlinear model" not in capsys.readouterr().out
    assert sorted(p.name for p in lin.iterdir()) == ["short_case.nc", "short_case.png"]


def test_demo_refuses_an_existing_nonlinear_case_file_before_running(tmp_path, capsys):
    (tmp_path / "case_study_2_nonlinear.png").write_bytes(b"earlier")
    assert main(["demo", "-o", str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "case_study_2_nonlinear.png exists" in err[-1]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case_study_2_nonlinear.png"]


def test_linear_case_study_dataset_carries_the_cf_attributes(both):
    cs, _ = both
    ds = cs.to_dataset()
    assert ds.attrs["Conventions"] == "CF-1.10"
    assert ds.attrs["scenario_text"] == SHORT
    assert "linear model" in ds.attrs["title"]
    assert ds.attrs["history"].count("created by tetherdyn") == 1


def test_a_nonlinear_scenario_runs_with_its_own_integrator_settings(tmp_path):
    """A ``[model] kind = "nonlinear"`` scenario's case study runs with the scenario's
    nonlinear settings (here its largest step and its tolerances), as `simulate` does
    (Scenario.nonlinear_integrator_options), not with defaults of its own."""
    text = (SHORT.replace("[mesh]\nelements = 6", "[mesh]\nelements = 4")
            + '\n[model]\nkind = "nonlinear"\nrtol = 3e-5\natol_m = 3e-5\n'
            + "\n[integrator]\nmax_step_s = 2.0\n").replace(
                "[integrator]\nrtol = 1e-5\noutput_points = 101\n", "")
    path = tmp_path / "nonlinear_case.toml"
    path.write_text(text)
    ncs = nonlinear_case_study(path, samples=4)
    opts = ncs.solution.options
    assert opts["max_step_s"] == 2.0
    assert opts["rtol"] == 3e-5 and opts["atol"] == 3e-5
    duration = ncs.solution.time_s[-1] - ncs.solution.time_s[0]
    assert ncs.solution.nsteps >= duration / 2.0 - 1
