"""Case study II re-examined with the nonlinear statics, and the demo's statics block."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tetherdyn.casestudy import case_study_path, nonlinear_ascent
from tetherdyn.cli import main
from tetherdyn.commands import demo as demo_cmd
from tetherdyn.scenario import load_scenario
from tetherdyn.system import table1
from tetherdyn.tethermodel import TetherLine

S = table1()
F = S.buoyancy - S.aerostat_mass * S.gravity          # the paper's net lift F [N]
W = S.tether_mass_per_length * S.gravity              # rhoA g [N/m]
SCENARIO = load_scenario(case_study_path(2))


def test_zero_wind_is_the_vertical_tether_of_the_closed_form():
    ea = 75e6
    na = nonlinear_ascent(SCENARIO, lengths_m=[500.0, 3000.0, 6000.0, 9000.0], mesh=20,
                          wind=None, aerostat_drag_coefficient=0.0, atmospheres=("paper",),
                          tether=TetherLine(S.tether_mass_per_length, ea))
    L = na.lengths_m
    added = S.aerostat_mass + 0.5 * S.air_density * 4 / 3 * math.pi * S.radius**3
    Fc = F - added * na.acceleration_m_s2                 # aerostat inertia in the ramps
    Vb = Fc - W * L
    np.testing.assert_allclose(na.series("winch_tension_n")[0], Vb, rtol=1e-6)
    np.testing.assert_allclose(na.series("altitude_m")[0],
                               L + (Vb * L + W * L**2 / 2) / ea, rtol=1e-9)
    np.testing.assert_allclose(na.series("blow_by_m")[0], 0.0, atol=1e-6)
    assert np.all(na.limit == 0) and na.touchdown == (None,)


def test_touchdown_length_is_net_lift_over_weight_in_the_papers_assumptions():
    """Fixed lift, inextensible tether, no tether drag: V_b = F - w L in any wind."""
    na = nonlinear_ascent(SCENARIO, lengths_m=[2000.0, 6000.0, 9000.0, 10000.0], mesh=20,
                          payout=False, atmospheres=("paper",),
                          tether=TetherLine(S.tether_mass_per_length))
    td = na.touchdown[0]
    assert td is not None and td.blow_by_m > 1000.0          # deflected by the wind
    assert td.touchdown_length_m == pytest.approx(F / W, rel=1e-8)
    assert na.limit[0, -1] == 1
    assert na.series("winch_angle_deg")[0, -1] == pytest.approx(90.0, abs=1e-6)
    assert 0.0 < na.touchdown_time_s[0] < 10000.0


def test_case_study_2_in_wind_touches_down_before_the_linear_critical_length():
    na = nonlinear_ascent(SCENARIO, step_m=1000.0, mesh=20)
    assert na.labels == ("paper", "isa")
    L_td = na.touchdown_length_m
    assert np.all(L_td > 8500.0) and np.all(L_td < 9591.0)  # continuum L* 9591 m
    ds = na.to_dataset()
    for name in list(ds.data_vars) + list(ds.coords):
        assert ds[name].attrs.get("units"), name
    assert float(ds["max_altitude_m"].sel(atmosphere="paper")) < 6500.0
    assert int(ds["first_limit"].sel(atmosphere="isa")) == 2   # working load at the start
    text = na.summary()
    assert text.startswith("nonlinear statics") and "touchdown at L =" in text


def test_demo_prints_the_equilibrium_and_the_envelope(tmp_path, capsys, monkeypatch):
    """The demo's other parts (tested in test_cli) are stubbed out here."""
    monkeypatch.setattr(demo_cmd, "case_study_and_chart", lambda *a, **k: "case study")

    class _DS(dict):
        attrs = {"status": 0}

    monkeypatch.setattr(demo_cmd, "run_scenario_to_files",
                        lambda *a, **k: (_DS(), "demo run"))
    assert main(["demo", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "nonlinear equilibrium (Table 1 aerostat, 9000 m of tether, uniform 10 m/s" in out
    assert "winch angle" in out and "touchdown:" in out and "operating envelope" in out
    for f in ("demo_equilibrium.nc", "demo_envelope.nc", "demo_envelope.png"):
        assert (tmp_path / f).stat().st_size > 1000
