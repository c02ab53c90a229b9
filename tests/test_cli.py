"""Command line: simulate and demo end to end, and one-line errors for bad input."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
import scipy.linalg as sla

import tetherdyn.scenario as sc
from tetherdyn import banded, discretize, matrices, table1
from tetherdyn.cli import main
from tetherdyn.errors import ScenarioError
from tetherdyn.results import read_netcdf
from tetherdyn.tables import read_columns

HOLD_LENGTH = 100.0   # m
AMPLITUDE = 0.01      # m
ELEMENTS = 8

HOLD = f"""
[system]
preset = "table1"

[deployment]
kind = "hold"
duration_s = 30.0
initial_length_m = {HOLD_LENGTH}

[mesh]
elements = {ELEMENTS}

[initial]
kind = "mode"
tip_amplitude_m = {AMPLITUDE}

[integrator]
rtol = 1e-8
output_points = 61
"""


def run(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def first_frequency_si(n: int, length_m: float) -> float:
    """First natural frequency [rad/s] of the held FE model, by a dense eigen-solve."""
    s = table1()
    M, _, K = matrices(discretize(n), s.length_to_nondim(length_m), 0.0, 0.0, s.Ft, s.mt)
    w2 = sla.eigh(banded.to_dense(K), banded.to_dense(M), eigvals_only=True)
    return s.frequency_to_si(math.sqrt(w2[0]))


def test_simulate_hold_end_to_end(tmp_path, capsys):
    """A held tether started in its first mode vibrates as A cos(omega t) at the tip."""
    scen = tmp_path / "hold.toml"
    scen.write_text(HOLD)
    nc, csv, png = tmp_path / "o.nc", tmp_path / "o.csv", tmp_path / "o.png"
    code, out, err = run(["simulate", scen, "-o", tmp_path, "--csv", "o.csv", "--plot", "o.png",
                          "--set", 'output.netcdf="o.nc"', "--quiet"], capsys)
    assert code == 0, err
    assert out == ""
    ds = read_netcdf(nc)
    t = ds["time_s"].values
    assert t.size == 61 and math.isclose(t[-1], 30.0, rel_tol=1e-12)
    omega = first_frequency_si(ELEMENTS, HOLD_LENGTH)
    # several periods in 30 s: omega ~ sqrt(F / (m L)) ~ 0.49 rad/s at 100 m
    assert omega * 30.0 > 2 * math.pi
    tip = ds["tip_deflection_m"].values
    assert np.max(np.abs(tip - AMPLITUDE * np.cos(omega * t))) < 1e-4 * AMPLITUDE
    assert np.allclose(ds["length_m"].values, HOLD_LENGTH, rtol=1e-12)
    assert np.allclose(ds["height_m"].values[0], HOLD_LENGTH * ds["zeta"].values)
    # energy conserved at constant length; output states are interpolated (cubic
    # Hermite) between steps, so allow more than the per-step tolerance
    e = ds["total_energy_j"].values
    assert np.max(np.abs(e - e[0])) < 1e-4 * e[0]
    assert ds.attrs["deployment.kind"] == "hold" and ds.attrs["mesh.elements"] == ELEMENTS
    assert ds.attrs["status"] == 0 and ds.attrs["scenario"] == str(scen)
    tc, tipc = read_columns(csv, ("time_s", "tip_deflection_m"))
    assert np.array_equal(tc, t) and np.array_equal(tipc, tip)
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_simulate_outputs_from_scenario_and_summary(tmp_path, capsys):
    (tmp_path / "run").mkdir()
    scen = tmp_path / "run" / "s.toml"
    scen.write_text(HOLD.replace("duration_s = 30.0", "duration_s = 5.0")
                    + '\n[output]\ndirectory = "res"\nnetcdf = "a.nc"\ncsv = "a.csv"\n')
    code, out, err = run(["simulate", scen, "-o", tmp_path / "out"], capsys)
    assert code == 0, err
    # the [output] names, in its directory inside the output folder (not beside the file)
    assert (tmp_path / "out" / "res" / "a.nc").is_file()
    assert (tmp_path / "out" / "res" / "a.csv").is_file()
    assert sorted(p.name for p in (tmp_path / "run").iterdir()) == ["s.toml"]
    assert "final length 100 m" in out and "status:              ok" in out
    # --plot adds the figure (the NetCDF name with .png) to the [output] files
    code, out, err = run(["simulate", scen, "-o", tmp_path / "out", "--plot", "-q",
                          "--overwrite"], capsys)
    assert code == 0
    assert sorted(p.name for p in (tmp_path / "out" / "res").iterdir()) == [
        "a.csv", "a.nc", "a.png", "a_shapes.png"]


def test_set_overrides(tmp_path, capsys):
    scen = tmp_path / "hold.toml"
    scen.write_text(HOLD)
    code, _, err = run(["simulate", scen, "-o", tmp_path, "-q", "--set", 'output.netcdf="s.nc"',
                        "--set",
                        "mesh.elements=4", "--set", "integrator.output_points = 5",
                        "--set", "initial.kind=rest", "--set", "initial.tip_amplitude_m="],
                       capsys)
    assert code == 0, err
    ds = read_netcdf(tmp_path / "s.nc")
    assert ds.sizes["node"] == 4 and ds.sizes["time"] == 5
    assert np.all(ds["deflection_m"].values == 0.0)  # at rest it stays at rest
    code, _, err = run(["simulate", scen, "--set", "mesh.element=4"], capsys)
    assert code != 0 and "'elements'" in err and len(err.strip().splitlines()) == 1
    code, _, err = run(["simulate", scen, "--set", "elements=4"], capsys)
    assert code != 0 and "SECTION.KEY=VALUE" in err


def test_demo(tmp_path, capsys):
    code, out, err = run(["demo", "--out", tmp_path / "d", "--quiet"], capsys)
    assert code == 0, err
    ds = read_netcdf(tmp_path / "d" / "demo.nc")
    assert math.isclose(float(ds["length_m"][-1]), 9000.0, rel_tol=1e-12)
    assert math.isclose(float(ds["length_m"][0]), 1.0, rel_tol=1e-12)
    assert math.isclose(float(np.max(ds["rate_m_s"])), 1.2, rel_tol=1e-9)
    assert math.isclose(float(ds["tip_deflection_m"][0]), 0.01, rel_tol=1e-12)
    assert ds.attrs["status"] == 0 and ds.sizes["node"] == 50
    text = (tmp_path / "d" / "summary.txt").read_text()
    assert "final length 9000 m" in text and "wall time" in text
    assert (tmp_path / "d" / "demo.png").stat().st_size > 1000


# ---------------------------------------------------------------- bad input
def bad_cases(tmp_path):
    (tmp_path / "nocol.csv").write_text("time_s,len_m\n0,1\n10,2\n")
    return {
        "malformed": ('[system]\npreset = "table1"\n[deployment\nkind = "hold"\n', "line 3"),
        "unknown_key": (HOLD.replace("elements =", "element ="), "'elements'"),
        "missing_column": ('[system]\npreset = "table1"\n[deployment]\nkind = "table"\n'
                           'table = "nocol.csv"\n', "length_m"),
        "impossible_system": (HOLD.replace('preset = "table1"',
                                           'preset = "table1"\nbuoyancy_n = 1e4'), "net lift"),
        "nothing_to_write": (HOLD + "\n[output]\nnetcdf = false\n", "nothing to write"),
        "bad_method": (HOLD.replace("rtol = 1e-8", 'method = "rk45"'), "method"),
    }


@pytest.mark.parametrize("case", ["malformed", "unknown_key", "missing_column",
                                  "impossible_system", "nothing_to_write", "bad_method"])
def test_bad_input_one_line(tmp_path, capsys, case):
    text, needle = bad_cases(tmp_path)[case]
    p = tmp_path / "bad.toml"
    p.write_text(text)
    code, out, err = run(["simulate", p, "-o", tmp_path / "x"], capsys)
    assert code != 0
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert needle in lines[0] and "Traceback" not in err
    assert not (tmp_path / "x").exists()


def test_bad_output_names(tmp_path, capsys):
    scen = tmp_path / "hold.toml"
    scen.write_text(HOLD)
    code, _, err = run(["simulate", scen, "-o", tmp_path / "o", "--plot", "f.xyz"], capsys)
    assert code != 0 and len(err.strip().splitlines()) == 1 and "image format" in err
    assert not (tmp_path / "o").exists()           # refused before the run: nothing made
    (tmp_path / "o" / "results.nc").mkdir(parents=True)       # a folder where the file should go
    code, _, err = run(["simulate", scen, "-o", tmp_path / "o", "-q"], capsys)
    assert code != 0 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert list((tmp_path / "o" / "results.nc").iterdir()) == []


def test_missing_scenario_file(tmp_path, capsys):
    code, _, err = run(["simulate", tmp_path / "none.toml", "-o", tmp_path / "x"], capsys)
    assert code != 0 and len(err.strip().splitlines()) == 1 and "no such file" in err


def test_entry_point_has_no_traceback(tmp_path):
    """The installed entry point, in a fresh interpreter: one line, non-zero, no traceback."""
    p = tmp_path / "bad.toml"
    p.write_text("[system\n")
    r = subprocess.run([sys.executable, "-m", "tetherdyn.cli", "simulate", str(p)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode != 0
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert str(p) in r.stderr and "line 1" in r.stderr


WIND = """
[system]
preset = "table1"

[deployment]
kind = "hold"
duration_s = 10.0
initial_length_m = 200.0

[mesh]
elements = 6

[wind]
profile = "uniform"
speed_m_s = 5.0
model = "drag"
start = "equilibrium"

[integrator]
output_points = 11
"""


def test_simulate_applies_the_wind(tmp_path, capsys):
    """A held tether started in the equilibrium of a steady wind stays there, deflected
    downwind; the wind section is not ignored."""
    p = tmp_path / "wind.toml"
    p.write_text(WIND)
    code, _, err = run(["simulate", p, "-o", tmp_path, "-q"], capsys)
    assert code == 0, err
    ds = read_netcdf(tmp_path / "results.nc")
    tip = ds["tip_deflection_m"].values
    assert tip[0] > 0 and np.max(np.abs(tip - tip[0])) < 1e-6 * tip[0]
    assert np.allclose(ds["wind_speed_m_s"].values, 5.0)
    with pytest.raises(ScenarioError, match="wind"):
        sc.run_scenario(sc.load_scenario(p))
