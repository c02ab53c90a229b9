"""[model] kind: the nonlinear model through `tetherdyn simulate` and `tetherdyn stability`.

The packaged scenario nonlinear_ascent (Table 1 aerostat, 100 m -> 600 m at 1.2 m/s in a
uniform 5 m/s wind, 10 elements) runs in well under a second; the printed numbers are
checked against direct calls of simulate_nonlinear and deployment_limits.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from tetherdyn.cli import main
from tetherdyn.errors import ScenarioError
from tetherdyn.nlintegrate import simulate_nonlinear
from tetherdyn.nlstability import deployment_limits
from tetherdyn.nonlinear import NonlinearTether
from tetherdyn.scenario import find_scenario, load_scenario, scenario_from_dict

NAME = "nonlinear_ascent"


def _number(text: str, label: str) -> float:
    m = re.search(rf"^{re.escape(label)}:\s+([-+0-9.eE]+)", text, re.M)
    assert m, f"no {label!r} line in:\n{text}"
    return float(m.group(1))


@pytest.fixture(scope="module")
def direct():
    sc = load_scenario(NAME)
    model = sc.build_nonlinear()
    te = np.linspace(*model.horizon_s, sc["integrator"]["output_points"])
    m = sc["model"]
    sol = simulate_nonlinear(model, t_eval_s=te, rtol=m["rtol"], atol=m["atol_m"],
                             rho_infinity=m["rho_infinity"])
    return sc, model, sol


def test_default_is_linear_and_build_nonlinear():
    sc = load_scenario("demo")
    assert sc["model"]["kind"] == "linear" and "model" not in sc
    nl = load_scenario(NAME)
    model = nl.build_nonlinear()
    assert isinstance(model, NonlinearTether)
    assert model.n == 10 and model.axial_stiffness_n == pytest.approx(4.1e7)
    assert model.horizon_s[1] == pytest.approx(500.0 / 1.2)


def test_simulate_nonlinear_matches_direct_call(tmp_path, capsys, direct):
    sc, model, sol = direct
    assert main(["simulate", NAME, "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    r = sol.aerostat_position_m[-1]
    assert _number(out, "aerostat altitude") == pytest.approx(r[2], rel=1e-5)
    assert _number(out, "blow-by") == pytest.approx(math.hypot(r[0], r[1]), rel=1e-4)
    assert _number(out, "winch angle") == pytest.approx(sol.winch_angle_deg[-1], rel=1e-4)
    assert _number(out, "winch tension") == pytest.approx(sol.winch_tension_n[-1] / 1e3,
                                                          rel=1e-5)
    assert re.search(rf"^steps:\s+{sol.nsteps} accepted, {sol.nrejected} rejected", out, re.M)
    assert re.search(r"^events:\s+none$", out, re.M) and sol.event is None
    assert re.search(r"^wall time:\s+[0-9.e-]+ s$", out, re.M)
    nc, png = tmp_path / "results.nc", tmp_path / "results_shapes.png"
    assert f"wrote {nc}" in out and f"wrote {png}" in out
    assert png.stat().st_size > 0
    with xr.open_dataset(nc) as ds:
        np.testing.assert_allclose(ds["position_m"].values, sol.position_m, rtol=1e-9,
                                   atol=1e-9)
        assert ds.attrs["model.kind"] == "nonlinear" and ds.attrs["status"] == 0


def test_simulate_nonlinear_refuses_csv(tmp_path, capsys):
    assert main(["simulate", NAME, "-o", str(tmp_path), "--csv"]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("tetherdyn: error:") and "no CSV" in err[-1]
    assert all(line.startswith("tetherdyn: warning:") for line in err[:-1])
    assert not list(tmp_path.iterdir())


def test_stability_nonlinear_matches_direct_call(tmp_path, capsys):
    text = find_scenario(NAME).read_text()
    edited = tmp_path / "low_load.toml"  # a working load below the winch tension
    edited.write_text(text.replace("working_load_n = 456e3", "working_load_n = 300e3"))
    for path, stem in ((NAME, NAME), (str(edited), "low_load")):
        out_dir = tmp_path / stem
        assert main(["stability", path, "-o", str(out_dir)]) == 0
        out = capsys.readouterr().out
        sc = load_scenario(path)
        vd = deployment_limits(sc.build_nonlinear(), k=sc["stability"]["modes"],
                               samples=sc["model"]["limit_samples"])
        assert f"  first limit: {vd.message}\n" in out
        nc = out_dir / f"{stem}_limits.nc"
        assert f"wrote {nc}" in out
        with xr.open_dataset(nc) as ds:
            assert ds.attrs["first_limit"] == vd.limit
            np.testing.assert_allclose(ds["limit_time"].values,
                                       [h.time_s for h in vd.limits.values()])
    assert vd.limit == "working_load" and math.isfinite(vd.time_s)


@pytest.mark.parametrize("command", ["simulate", "stability"])
def test_unknown_kind_is_one_line(tmp_path, capsys, command):
    text = find_scenario(NAME).read_text().replace('kind = "nonlinear"', 'kind = "nonlnear"')
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    assert main([command, str(bad), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0
    assert "model.kind = 'nonlnear' is not allowed" in err and "'nonlinear'" in err
    assert not (tmp_path / "out").exists()


def test_nonlinear_keys_need_the_nonlinear_kind():
    with pytest.raises(ScenarioError, match="does not apply to kind = 'linear'"):
        scenario_from_dict({"system": {"preset": "table1"},
                            "deployment": {"kind": "hold", "duration_s": 1.0},
                            "model": {"rho_infinity": 0.5}})
    with pytest.raises(ScenarioError, match=r"rho_infinity must be in \[0, 1\]"):
        scenario_from_dict({"system": {"preset": "table1"},
                            "deployment": {"kind": "hold", "duration_s": 1.0},
                            "model": {"kind": "nonlinear", "rho_infinity": 1.5}})


def test_gust_is_refused_by_the_nonlinear_model():
    sc = load_scenario(NAME).updated({"wind": {"gust_amplitude_m_s": 1.0,
                                               "gust_frequency_rad_s": 0.1}})
    with pytest.raises(ScenarioError, match="steady \\[wind\\] profile only"):
        sc.build_nonlinear()


def test_packaged_file_is_where_expected():
    assert Path(find_scenario(NAME)).name == f"{NAME}.toml"


def test_ground_contact_from_the_scenario():
    """[model] ground_stiffness_n_m2 / ground_damping_n_s_m2 reach the model (the
    contact itself is verified in test_nonlinear); bad values are one line."""
    sc = load_scenario(NAME).updated({"model": {"ground_stiffness_n_m2": 4e3,
                                                "ground_damping_n_s_m2": 245.0}})
    model = sc.build_nonlinear()
    assert (model.ground_stiffness_n_m2, model.ground_damping_n_s_m2) == (4e3, 245.0)
    assert load_scenario(NAME).build_nonlinear().ground_stiffness_n_m2 == 0.0
    for bad, match in (({"ground_stiffness_n_m2": -1.0}, "finite and non-negative"),
                       ({"ground_damping_n_s_m2": 10.0}, "needs model.ground_stiffness")):
        with pytest.raises(ScenarioError, match=match):
            load_scenario(NAME).updated({"model": bad})
