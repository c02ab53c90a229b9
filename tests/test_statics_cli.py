"""The statics for the user: scenario sections, `tetherdyn equilibrium`, `tetherdyn envelope`.

Each command runs on the packaged scenario (small meshes), writes files that read back,
and prints numbers that agree with a direct :func:`solve_equilibrium` call to the printed
digits; bad inputs give one line on stderr, exit status 2 and no traceback.
"""

from __future__ import annotations

import csv
import math
import re
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import tetherdyn.scenario as sc
from tetherdyn.atmosphere import StandardAtmosphere
from tetherdyn.cli import main
from tetherdyn.errors import ScenarioError
from tetherdyn.lift import ConstantVolumeLift, FixedLift
from tetherdyn.operating import operating_envelope
from tetherdyn.statics import StaticsProblem, solve_equilibrium
from tetherdyn.system import table1
from tetherdyn.tethermodel import HorizontalWind

PACKAGED = Path(sc.__file__).parent / "scenarios" / "table1_in_wind.toml"
MESH = 10


def _number(text: str, label: str) -> float:
    m = re.search(rf"^{label}:\s+([-0-9.]+)", text, re.M)
    assert m, f"no {label!r} line in:\n{text}"
    return float(m.group(1))


def _edited(tmp_path: Path, old: str, new: str, name: str = "bad.toml") -> Path:
    text = PACKAGED.read_text()
    assert old in text
    path = tmp_path / name
    path.write_text(text.replace(old, new, 1))
    return path


def _one_line_error(capsys, argv) -> str:
    assert main(argv) == 2
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("tetherdyn: error: "), cap.err
    assert "Traceback" not in cap.err
    return lines[0]


# ------------------------------------------------------------------ scenario layer
def test_packaged_scenario_builds_the_statics_it_states():
    s = sc.load_scenario(PACKAGED)
    p = s.build_statics()
    assert isinstance(p.atmosphere, StandardAtmosphere)
    lift = p.aerostat.lift
    assert isinstance(lift, ConstantVolumeLift)
    assert lift.volume_m3 == pytest.approx(4 / 3 * math.pi * 30.0**3)
    # filled at sea level (fill_altitude_m = 0): helium at the ISA's 101325 Pa and
    # 288.15 K, p M / (R T) = 0.1693 kg/m^3, fills the 30 m sphere: 19.1 t
    helium = 101325.0 * 4.002602e-3 / (8.314462618 * 288.15)
    assert lift.gas_mass_kg == pytest.approx(helium * 4 / 3 * math.pi * 30.0**3, rel=1e-9)
    t = p.tether
    assert (t.axial_stiffness_n, t.diameter_m, t.working_load_n) == (4.1e7, 0.03, 456e3)
    assert p.tether.mass_per_length_kg_m == 3.75 and p.aerostat.mass_kg == 15000.0
    assert p.wind.direction_deg == 270.0
    assert p.wind.velocity(6000.0)[0] > 0           # a westerly blows towards +x
    assert s.final_length_m() == pytest.approx(6000.0)
    u = s.build_statics(wind_speed_m_s=7.0).wind
    assert u.speed(3000.0) == pytest.approx(7.0)


def test_defaults_keep_the_papers_assumptions():
    """No statics sections: constant 1.205 kg/m^3, fixed buoyancy, inextensible, no wind."""
    s = sc.scenario_from_dict({"system": {"preset": "table1"},
                               "deployment": {"kind": "hold", "duration_s": 1.0}})
    p = s.build_statics()
    ref = StaticsProblem.from_system(table1())
    assert p.atmosphere == ref.atmosphere and p.atmosphere.density_kg_m3 == 1.205
    assert p.aerostat.lift == FixedLift(500e3) and p.tether.inextensible
    assert p.wind is None and not p.tether.has_drag


@pytest.mark.parametrize(("section", "key", "value", "needle"), [
    ("tether", "axial_stiffness_n", -1.0, "tether.axial_stiffness_n must be positive"),
    ("tether", "diameter_m", -0.01, "tether.diameter_m must be non-negative"),
    ("tether", "tangential_drag_coefficient", -1e-3,
     "tether.tangential_drag_coefficient must be non-negative"),
    ("wind", "drag_coefficient", -0.2, "wind.drag_coefficient must be non-negative"),
    ("lift", "model", "balloon", "lift.model = 'balloon' is not allowed"),
    ("atmosphere", "density_kg_m3", 0.0, "atmosphere.density_kg_m3 must be positive"),
    ("tether", "working_load_n", 1e6, "tether.working_load_n (1e+06 N) exceeds"),
])
def test_bad_values_name_the_key_and_the_file(section, key, value, needle):
    raw = {"system": {"preset": "table1"}, "deployment": {"kind": "hold", "duration_s": 1.0},
           "tether": {"breaking_strength_n": 684e3}, section: {key: value}}
    if section == "tether":
        raw["tether"] = {"breaking_strength_n": 684e3, key: value}
    with pytest.raises(ScenarioError) as err:
        sc.scenario_from_dict(raw, source="x.toml")
    msg = str(err.value)
    assert msg.startswith("x.toml: ") and needle in msg and "\n" not in msg


def test_lift_keys_apply_to_their_models_only():
    base = {"system": {"preset": "table1"}, "deployment": {"kind": "hold", "duration_s": 1.0}}
    with pytest.raises(ScenarioError, match="lift.gas_mass_kg does not apply to model = "
                                            "'vented'"):
        sc.scenario_from_dict({**base, "lift": {"model": "vented", "gas_mass_kg": 1e4}})
    with pytest.raises(ScenarioError, match="missing pressure_height_m"):
        sc.scenario_from_dict({**base, "lift": {"model": "pressure_height"}})
    with pytest.raises(ScenarioError, match="atmosphere.density_kg_m3 does not apply"):
        sc.scenario_from_dict({**base, "atmosphere": {"model": "isa", "density_kg_m3": 1.2}})
    s = sc.scenario_from_dict({**base, "lift": {"model": "constant_volume",
                                                "gas_mass_kg": 1e4}})
    assert s.build_lift() == ConstantVolumeLift(4 / 3 * math.pi * 30.0**3, 1e4)


# ------------------------------------------------------------------- equilibrium
def test_equilibrium_command_prints_what_the_solver_gives(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["equilibrium", str(PACKAGED), "--length", "6km", "--mesh", str(MESH),
                 "-o", str(out)]) == 0
    text = capsys.readouterr().out
    p = sc.load_scenario(PACKAGED).build_statics()
    e = solve_equilibrium(p, 6000.0, mesh=MESH)
    assert not e.touchdown
    assert _number(text, "altitude") == pytest.approx(e.altitude_m / 1e3, abs=5e-5)
    assert _number(text, "blow-by") == pytest.approx(e.blow_by_m, abs=0.05)
    assert _number(text, "winch angle") == pytest.approx(e.winch_angle_deg, abs=0.005)
    assert _number(text, "winch tension") == pytest.approx(e.winch_tension_n / 1e3, abs=0.005)
    assert _number(text, "aerostat angle") == pytest.approx(e.aerostat_angle_deg, abs=0.005)
    assert _number(text, "max tension") == pytest.approx(e.max_tension_n / 1e3, abs=0.005)
    margin = float(re.search(r"margin ([-0-9.]+) %", text).group(1))
    assert margin == pytest.approx(100 * e.working_load_margin, abs=0.05)
    assert f"elevation {90 - e.winch_angle_deg:.2f} deg" in text
    assert re.search(r"^touchdown:\s+no \(it would touch down at L = [0-9.]+ m\)", text, re.M)
    with xr.open_dataset(out / "table1_in_wind_equilibrium.nc") as ds:
        assert np.allclose(ds["position_m"].values, e.position_m)
        assert float(ds["altitude_m"]) == pytest.approx(e.altitude_m)
        assert ds.attrs["working_load_n"] == 456e3
    assert (out / "table1_in_wind_equilibrium.png").read_bytes()[:4] == b"\x89PNG"


def test_equilibrium_past_touchdown_reports_the_grounded_state(tmp_path, capsys):
    assert main(["equilibrium", str(PACKAGED), "--length", "12km", "--wind-speed", "0",
                 "--mesh", str(MESH), "-o", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    p = sc.load_scenario(PACKAGED).build_statics(wind_speed_m_s=0.0)
    e = solve_equilibrium(p, 12000.0, mesh=MESH)
    assert e.touchdown
    m = re.search(r"^touchdown:\s+yes, at L = ([0-9.]+) m \(([0-9.]+) m on the ground\)",
                  text, re.M)
    assert m and float(m.group(1)) == pytest.approx(e.touchdown_length_m, abs=0.05)
    assert _number(text, "winch angle") == pytest.approx(90.0, abs=0.005)
    assert _number(text, "altitude") == pytest.approx(e.altitude_m / 1e3, abs=5e-5)


def test_far_past_touchdown_in_the_standard_atmosphere_is_grounded_not_an_error():
    """Newton iterates far below the ground (outside the ISA's -5 km) are shortened steps,
    not a bad input: 12 km of tether in the profile is the grounded state."""
    p = sc.load_scenario(PACKAGED).build_statics()
    e = solve_equilibrium(p, 12000.0, mesh=MESH)
    assert e.touchdown and 9000.0 < e.touchdown_length_m < 9200.0
    assert e.winch_angle_deg == 90.0 and e.vertical_winch_n == 0.0
    zero = solve_equilibrium(p.with_wind(None), 12000.0, mesh=MESH)
    assert zero.touchdown and zero.winch_angle_deg == 90.0   # not 180: lying on the ground


def test_equilibrium_with_flags_alone_is_the_table1_aerostat(tmp_path, capsys):
    assert main(["equilibrium", "--length", "9000", "--wind-speed", "10", "--mesh", "8",
                 "-o", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    p = StaticsProblem.from_system(table1(), wind=HorizontalWind.uniform(10.0))
    e = solve_equilibrium(p, 9000.0, mesh=8)
    assert _number(text, "altitude") == pytest.approx(e.altitude_m / 1e3, abs=5e-5)
    assert _number(text, "winch tension") == pytest.approx(e.winch_tension_n / 1e3, abs=0.005)
    # fixed lift, no tether drag: touchdown at L = (F_b - m g) / (rhoA g) in any wind
    td = float(re.search(r"touch down at L = ([0-9.]+) m", text).group(1))
    assert td == pytest.approx(table1().net_lift / (3.75 * 9.81), rel=1e-4)
    assert (tmp_path / "table1_equilibrium.nc").exists()


def test_quiet_prints_nothing_and_still_writes(tmp_path, capsys):
    assert main(["equilibrium", str(PACKAGED), "--mesh", "6", "-q", "-o", str(tmp_path)]) == 0
    assert capsys.readouterr().out == ""
    assert (tmp_path / "table1_in_wind_equilibrium.png").exists()


# ---------------------------------------------------------------------- envelope
def test_envelope_command_writes_readable_tables(tmp_path, capsys):
    assert main(["envelope", str(PACKAGED), "--wind-speeds", "0", "20",
                 "--lengths", "4km:10km:3km", "--mesh", "8", "-o", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    s = sc.load_scenario(PACKAGED)
    env = s["envelope"]
    ref = operating_envelope(s.build_statics(), [0.0, 20.0], [4000.0, 7000.0, 10000.0],
                             profile=s.build_statics_wind(), mesh=8,
                             reference_altitude_m=env["reference_altitude_m"],
                             min_elevation_deg=env["min_elevation_deg"])
    with xr.open_dataset(tmp_path / "table1_in_wind_envelope.nc") as ds:
        assert np.allclose(ds["altitude_m"].values, ref["altitude_m"].values)
        assert np.array_equal(ds["limit"].values, ref["limit"].values)
    with open(tmp_path / "table1_in_wind_envelope.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 6
    assert float(rows[0]["altitude_m"]) == pytest.approx(float(ref["altitude_m"][0, 0]))
    assert (tmp_path / "table1_in_wind_envelope.png").stat().st_size > 1000
    alt0 = float(ref["max_altitude_m"][0]) / 1e3
    assert re.search(rf"^\s+0 m/s:\s+{alt0:.3f} km;", text, re.M)
    assert "touchdown 10000 m" in text


# -------------------------------------------------------------------- bad inputs
@pytest.mark.parametrize(("old", "new", "needle"), [
    ("axial_stiffness_n = 4.1e7", "axial_stiffness_n = -4.1e7",
     "bad.toml: tether.axial_stiffness_n must be positive, got -4.1e+07 N"),
    ("normal_drag_coefficient = 1.2 ", "normal_drag_coefficient = -0.5 ",
     "bad.toml: tether.normal_drag_coefficient must be non-negative, got -0.5"),
    ('model = "constant_volume"', 'model = "superpressure"',
     "bad.toml: lift.model = 'superpressure' is not allowed"),
])
@pytest.mark.parametrize("command", ["equilibrium", "envelope"])
def test_bad_scenarios_give_one_line(tmp_path, capsys, old, new, needle, command):
    path = _edited(tmp_path, old, new)
    line = _one_line_error(capsys, [command, str(path), "-o", str(tmp_path)])
    assert needle in line


def test_no_equilibrium_at_any_length_gives_one_line(tmp_path, capsys):
    """An aerostat heavier than its lift cannot hold any length up: nothing to continue."""
    path = _edited(tmp_path, 'preset = "table1"',
                   'preset = "table1"\naerostat_mass_kg = 125000.0\nbuoyancy_n = 2.0e6')
    line = _one_line_error(capsys, ["equilibrium", str(path), "--length", "3km",
                                    "-o", str(tmp_path)])
    assert "no equilibrium at any length" in line and "net lift at the ground" in line


@pytest.mark.parametrize(("argv", "needle"), [
    (["equilibrium"], "--length is required without a scenario"),
    (["equilibrium", "--length", "nine"], "--length: cannot read"),
    (["equilibrium", "--length", "9mi"], "--length: unit 'mi' not understood"),
    (["equilibrium", str(PACKAGED), "--radius", "20"], "--radius: the system options"),
    (["envelope", str(PACKAGED), "--lengths", "5km", "2km"], "strictly increasing"),
    (["envelope", str(PACKAGED), "--wind-speeds", "0:20:0"], "STEP > 0"),
])
def test_bad_options_give_one_line(tmp_path, capsys, argv, needle):
    assert needle in _one_line_error(capsys, argv + ["-o", str(tmp_path)])
