"""Deployment charts (paper Fig. 10)."""

from __future__ import annotations

import numpy as np
import pytest

import tetherdyn as td
from tetherdyn import charts, exact, windcharts
from tetherdyn import stability as st
from tetherdyn.cli import main
from tetherdyn.commands import chart as chart_cmd
from tetherdyn.errors import InputError
from tetherdyn.results import read_netcdf
from tetherdyn.scenario import scenario_from_dict
from tetherdyn.tables import read_columns

S = td.table1()


def test_chart_matches_closed_forms():
    rates = np.linspace(0.5, 60.0, 7)
    buoy = [400e3, 500e3, 700e3]
    ds = charts.deployment_chart(S, rates, buoy, 50)
    for i, fb in enumerate(buoy):
        s = S.with_buoyancy(fb)
        for j, v in enumerate(rates):
            fe = exact.fe_divergence_length(s, v, 50)
            co = exact.divergence_length(s, v)
            assert abs(ds["fe_elevation"].values[i, j] / fe - 1) < 1e-12
            assert abs(ds["continuum_elevation"].values[i, j] / co - 1) < 1e-12
            t_fe = (fe - S.reference_length) / v
            assert abs(ds["fe_critical_time"].values[i, j] / t_fe - 1) < 1e-12
            assert abs(ds["fe_critical_time_nondim"].values[i, j]
                       - s.time_to_nondim(t_fe)) < 1e-9 * s.time_to_nondim(t_fe)
            assert abs(ds["rate_nondim"].values[i, j] - s.rate_to_nondim(v)) < 1e-15


def test_chart_agrees_with_critical_time_of_the_deployment():
    """One chart point against the full critical_time on the deployment it describes."""
    v = 30.0
    ds = charts.deployment_chart(S, rates_m_s=[v], buoyancies_n=[500e3], elements=20)
    lfe = ds["fe_elevation"].values[0, 0]
    dep = td.constant_rate(S, v, 1.2 * lfe / v)
    ct = st.critical_time(td.Tether(dep, 20), fast_path=False)
    assert ct.elements == 20
    assert abs(ct.time_s / ds["fe_critical_time"].values[0, 0] - 1) < 1e-9


def test_chart_from_another_initial_length():
    """The critical time counts from initial_length_m: (L*_FE - L_init) / v, zero once the
    initial length is past the critical length."""
    rates = [1.0, 20.0]
    ds = charts.deployment_chart(S, rates, None, 30, initial_length_m=2000.0)
    for j, v in enumerate(rates):
        fe = exact.fe_divergence_length(S, v, 30)
        assert abs(ds["fe_critical_time"].values[0, j] / ((fe - 2000.0) / v) - 1) < 1e-12
    late = charts.deployment_chart(S, [1.0], None, 30, initial_length_m=9800.0)
    assert late["fe_critical_time"].values[0, 0] == 0.0
    assert late["fe_elevation"].values[0, 0] == 9800.0


def test_chart_rates_faster_than_the_wave_speed_are_unstable_at_once():
    ds = charts.deployment_chart(S, [1.2 * S.wave_speed], None, 10)
    assert ds["continuum_critical_time"].values[0, 0] == 0.0
    assert ds["fe_critical_time"].values[0, 0] == 0.0


def test_chart_bad_input():
    with pytest.raises(InputError, match="empties the tether"):
        charts.deployment_chart(S, [-1.0, 1.0], None, 10)
    with pytest.raises(InputError, match="weight"):
        charts.deployment_chart(S, [1.0], [1e3], 10)
    with pytest.raises(InputError, match="initial_length_m"):
        charts.deployment_chart(S, [1.0], None, 10, initial_length_m=-1.0)
    with pytest.raises(InputError, match="at least 2 elements"):
        charts.deployment_chart(S, [1.0], None, 1)


def test_chart_command_writes_files(tmp_path, capsys):
    rc = main(["chart", "--buoyancy", "450kN", "500000", "--rates", "5", "--rate-min", "1",
               "--rate-max", "5", "--elements", "20", "-o", str(tmp_path)])
    assert rc == 0
    ds = read_netcdf(tmp_path / "chart.nc")
    assert ds["fe_elevation"].shape == (2, 5)
    cols = read_columns(tmp_path / "chart.csv", ("buoyancy_n", "rate_m_s", "fe_elevation_m"))
    assert cols[0].size == 10
    assert np.allclose(cols[2], ds["fe_elevation"].values.reshape(-1))
    assert (tmp_path / "chart.png").stat().st_size > 1000
    rc = main(["chart", "--rate-min", "-1", "-o", str(tmp_path)])
    assert rc == 2
    assert "rate" in capsys.readouterr().err
    assert main(["chart", "--rates", "0", "-o", str(tmp_path)]) == 2
    assert "--rates must be a positive integer" in capsys.readouterr().err


def test_run_with_critical_times_and_the_simulate_figures(tmp_path):
    """One integration of a short ascent through divergence: the FE t* is the closed-form
    critical length reached at the constant rate, and ``tetherdyn stability --simulate``
    writes the deflection and energy figures of that run."""
    sc = tmp_path / "ascent.toml"
    sc.write_text(
        '[system]\npreset = "table1"\n'
        '[deployment]\nkind = "constant_rate"\nrate_nondim = 0.2\nduration_nondim = 56000\n'
        "[mesh]\nelements = 8\n"
        '[initial]\nkind = "mode"\nmode = 1\ntip_amplitude_nondim = 1e-3\n'
        "[integrator]\nrtol = 1e-5\noutput_points = 201\n"
        "[events]\nslope_limit_rad = false\n"
        "[stability]\ninstants = 10\nmodes = 2\n"
    )
    run, tether, sol, crit, cont = charts.run_with_critical_times(sc, mesh=6)
    assert tether.n == 6 and run["mesh"]["elements"] == 6 and sol.tether is tether
    lstar = exact.fe_divergence_length(S, S.rate_to_si(0.2), 6) / S.reference_length
    assert crit.kind == "divergence" and abs(crit.length_nondim / lstar - 1) < 1e-12
    assert abs(cont.length_m / exact.divergence_length(S, S.rate_to_si(0.2)) - 1) < 1e-12
    t0, t1 = tether.deployment.horizon_nondim
    t = sol.t_nondim
    assert t[0] == t0 and abs(t[-1] - t1) < 1e-9 * t[-1]
    assert main(["stability", str(sc), "-o", str(tmp_path), "-q", "--simulate"]) == 0
    for what in ("eigenvalues", "deflection", "energies"):
        assert (tmp_path / f"ascent_{what}.png").stat().st_size > 1000


def test_stability_analysis_uses_the_lumping_of_the_run():
    """A central-scheme scenario without [mesh] lumped_mass is integrated with the lumped
    string mass, so its eigen-analysis is that of the lumped matrices, not the consistent
    ones."""
    raw = {"system": {"preset": "table1"},
           "deployment": {"kind": "constant_rate", "rate_nondim": 0.2, "duration_nondim": 1e3},
           "mesh": {"elements": 8}, "integrator": {"method": "central"},
           "stability": {"instants": 2, "modes": 2}}
    sc = scenario_from_dict(raw)
    assert sc.lumped_mass
    hist, _, _ = charts.stability_analysis(sc)
    dep = sc.build_deployment(sc.build_system())
    for lumped in (True, False):
        ref = st.eigenvalues(td.Tether(dep, 8, lumped_mass=lumped), hist.time_s, 2)
        same = np.allclose(hist.lam_nondim, ref.lam_nondim, rtol=1e-12, atol=0)
        assert same == lumped


def test_chart_dataset_carries_the_cf_attributes():
    ds = charts.deployment_chart(S, [1.0, 2.0], [500e3], 10)
    assert ds.attrs["Conventions"] == "CF-1.10"
    assert "created by tetherdyn" in ds.attrs["history"]
    assert "deployment chart" in ds.attrs["title"]


NONLINEAR_PAPER = """\
# the paper's physics in the nonlinear model: no aerostat or tether drag, no added
# mass, constant density, fixed lift, inextensible tether
[model]
kind = "nonlinear"
limit_samples = 8

[system]
preset = "table1"
reference_length_m = 1000.0

[wind]
profile = "uniform"
speed_m_s = 5.0
drag_coefficient = 0.0
added_mass_coefficient = 0.0

[deployment]
kind = "constant_rate"
rate_m_s = 1.2
target_length_m = 2000.0

[mesh]
elements = 10

[stability]
modes = 3
"""


def test_wind_chart_command_in_still_air_equals_todays_chart(tmp_path, capsys, monkeypatch):
    """`tetherdyn chart` of a nonlinear scenario, zero wind: the eigenvalue crossing is
    the FE divergence length and the ceiling (effective winch tension) the continuum
    one. Inextensible penalty EA ~ 9e12: the tension is quantised at about 2e-3 N, some
    5e-5 m of length (test_nlstability), so 1e-8 relative."""
    path = tmp_path / "paper_nl.toml"
    path.write_text(NONLINEAR_PAPER)
    out = tmp_path / "out"
    rates, fbs = [0.6, 1.2], [450e3, 500e3]
    assert main(["chart", str(path), "-o", str(out), "--wind-speed", "0", "--rates", "2",
                 "--rate-min", "0.6", "--rate-max", "1.2", "--buoyancy", "450kN",
                 "500kN"]) == 0
    text = capsys.readouterr().out
    for name in ("wind_chart.csv", "wind_chart.nc", "wind_chart.png"):
        assert f"wrote {out / name}" in text
    ds = read_netcdf(out / "wind_chart.nc")
    ref = charts.deployment_chart(td.table1(reference_length=1000.0), rates, fbs,
                                  elements=10)
    np.testing.assert_allclose(ds["eigenvalue_length_m"].values[:, 0],
                               ref["fe_elevation"].values, rtol=1e-8)
    np.testing.assert_allclose(ds["ceiling_m"].values[:, 0],
                               ref["continuum_elevation"].values, rtol=1e-8)
    assert np.all(ds["limit"].values == "effective_winch_tension")
    assert ds.attrs["Conventions"] == "CF-1.10"
    for name in ds.data_vars:
        assert ds[name].attrs.get("units") and ds[name].attrs.get("long_name"), name
    rows = [ln for ln in (out / "wind_chart.csv").read_text().splitlines()
            if not ln.startswith("#")]
    assert rows[0].startswith("buoyancy_n,wind_speed_m_s,rate_m_s,ceiling_m")
    assert len(rows) == 1 + 2 * 1 * 2
    assert float(rows[1].split(",")[3]) == ds["ceiling_m"].values[0, 0, 0]
    # an existing file is refused before the chart is computed
    (out / "wind_chart.nc").unlink()

    def never(*args, **kwargs):
        raise AssertionError("the chart was computed although wind_chart.csv exists")

    monkeypatch.setattr(windcharts, "wind_deployment_chart", never)
    assert main(["chart", str(path), "-o", str(out), "--wind-speed", "0"]) == 2
    assert "wind_chart.csv exists" in capsys.readouterr().err
    assert not (out / "wind_chart.nc").exists()


def test_wind_options_need_the_nonlinear_model(tmp_path, capsys):
    assert main(["chart", "-o", str(tmp_path), "--wind-speed", "5"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "[model] kind" in err
    assert not tmp_path.joinpath("chart.nc").exists()


def test_chart_refuses_an_existing_file_before_computing(tmp_path, capsys, monkeypatch):
    (tmp_path / "chart.png").write_text("earlier")

    def never(*args, **kwargs):
        raise AssertionError("the chart was computed although chart.png exists")

    monkeypatch.setattr(chart_cmd, "deployment_chart", never)
    assert main(["chart", "-o", str(tmp_path), "--rates", "3"]) == 2
    assert "chart.png exists" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["chart.png"]
