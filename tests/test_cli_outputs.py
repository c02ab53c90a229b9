"""What a new user meets on the command line: one output rule for every command,
packaged scenarios by name, ``check``, defaults said aloud by ``plan`` / ``chart``,
and the stability command's figures and summary for a user's own scenario."""

from __future__ import annotations

import argparse
import re
import shlex
from pathlib import Path

import numpy as np
import pytest

from tetherdyn.charts import run_with_critical_times, stability_analysis
from tetherdyn.cli import COMMANDS, build_parser, main
from tetherdyn.commands.stability import eigen_title
from tetherdyn.plots import _time_figure, eigenvalue_figure
from tetherdyn.results import read_netcdf
from tetherdyn.scenario import PACKAGED_DIR, find_scenario, load_scenario, packaged_scenarios

HOLD = """
[system]
preset = "table1"

[deployment]
kind = "hold"
duration_s = 5.0
initial_length_m = 100.0

[mesh]
elements = 4

[initial]
kind = "mode"
tip_amplitude_m = 0.01

[integrator]
output_points = 11
"""

# A user's own aerostat: 300 kN, 2500 kg, to 7 km at 2 m/s on the Table 1 tether.
MINE = """
[system]
tether_mass_per_length_kg_m = 3.75
aerostat_mass_kg = 2500
buoyancy_n = 300e3
radius_m = 20

[deployment]
kind = "start_cruise_stop"
rate_m_s = 2.0
ramp_time_s = 60.0
initial_length_m = 1.0
target_length_m = 7000.0

[mesh]
elements = 12

[stability]
instants = 60
"""

WRITERS = ["simulate", "demo", "reproduce", "report", "rom", "sweep", "case-study",
           "chart", "stability", "equilibrium", "envelope"]


def run(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def files_under(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())


# ---------------------------------------------------------------- the output rule
def test_the_rule_is_said_at_the_top_and_by_every_writing_command():
    assert "scenarios" in COMMANDS and "check" in COMMANDS
    top = build_parser().format_help()
    assert "./tetherdyn-out/<scenario name>/" in " ".join(top.split())
    subs = subparsers()
    for name in WRITERS:
        text = " ".join(subs[name].format_help().split())
        assert "-o DIR, --out DIR" in text, name
        assert "./tetherdyn-out/" in text, name
    sweep = " ".join(subs["sweep"].format_help().split())
    assert "SCENARIO_sweep.nc" in sweep and "sweep.nc and sweep.png" not in sweep


def test_simulate_writes_under_tetherdyn_out_not_beside_the_scenario(tmp_path, monkeypatch,
                                                                     capsys):
    src = tmp_path / "elsewhere"
    src.mkdir()
    (src / "hold.toml").write_text(HOLD)
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    code, out, err = run(["simulate", src / "hold.toml", "--csv", "--plot"], capsys)
    assert code == 0, err
    assert files_under(work) == ["tetherdyn-out/hold/results.csv",
                                 "tetherdyn-out/hold/results.nc",
                                 "tetherdyn-out/hold/results.png",
                                 "tetherdyn-out/hold/results_shapes.png"]
    assert files_under(src) == ["hold.toml"]
    assert "wrote tetherdyn-out/hold/results.nc" in out


def test_simulate_output_section_names_files_inside_the_output_folder(tmp_path, capsys):
    scen = tmp_path / "hold.toml"
    scen.write_text(HOLD + '\n[output]\ndirectory = "res"\nnetcdf = "a.nc"\ncsv = "a.csv"\n')
    code, _, err = run(["simulate", scen, "-o", tmp_path / "out", "-q"], capsys)
    assert code == 0, err
    assert files_under(tmp_path / "out") == ["res/a.csv", "res/a.nc", "res/a_shapes.png"]
    code, _, err = run(["simulate", scen, "-o", tmp_path / "out2", "--plot", "p.svg", "-q"],
                       capsys)
    assert code == 0, err
    assert files_under(tmp_path / "out2") == ["res/a.csv", "res/a.nc", "res/a_shapes.png",
                                              "res/p.svg"]


def test_a_file_name_for_the_output_folder_is_refused(tmp_path, capsys):
    scen = tmp_path / "hold.toml"
    scen.write_text(HOLD)
    code, _, err = run(["simulate", scen, "-o", tmp_path / "run.nc"], capsys)
    assert code == 2 and "names the output folder" in err
    assert not (tmp_path / "run.nc").exists()
    (tmp_path / "afile").write_text("x")
    code, _, err = run(["stability", scen, "-o", tmp_path / "afile"], capsys)
    assert code == 2 and "is a file" in err
    code, _, err = run(["simulate", scen, "-o", PACKAGED_DIR / "mine", "-q"], capsys)
    assert code == 2 and "installed package" in err
    assert not (PACKAGED_DIR / "mine").exists()


def test_packaged_scenario_by_name_from_any_folder(tmp_path, monkeypatch, capsys):
    before = sorted(p.name for p in PACKAGED_DIR.iterdir())
    monkeypatch.chdir(tmp_path)
    code, out, err = run(["simulate", "demo", "--set", "mesh.elements=4", "--set",
                          "deployment.target_length_m=50", "--set",
                          "deployment.ramp_time_s=5", "-q"], capsys)
    assert code == 0, err
    assert files_under(tmp_path) == ["tetherdyn-out/demo/demo.nc",    # its [output] names
                                     "tetherdyn-out/demo/demo.png",
                                     "tetherdyn-out/demo/demo_shapes.png"]
    ds = read_netcdf(tmp_path / "tetherdyn-out/demo/demo.nc")
    assert float(ds["length_m"].values[-1]) == pytest.approx(50.0)
    assert sorted(p.name for p in PACKAGED_DIR.iterdir()) == before
    assert find_scenario("fig14_gust_ascent") == PACKAGED_DIR / "fig14_gust_ascent.toml"
    assert find_scenario("fig14_gust_ascent.toml") == PACKAGED_DIR / "fig14_gust_ascent.toml"
    code, _, err = run(["check", "fig14_gust_acsent"], capsys)
    assert code == 2 and "fig14_gust_ascent" in err and "packaged" in err


def test_commands_cited_in_packaged_scenarios_parse_and_resolve():
    cited = 0
    for name, path in packaged_scenarios().items():
        for line in path.read_text().splitlines():
            if not line.startswith("#") or "Run" not in line and "copy" not in line:
                continue                # prose naming a command, not a command line
            for m in re.finditer(r"tetherdyn ((?:[a-z-]+)(?: (?:[A-Za-z0-9_.=-]+|--?[a-z-]+))*)",
                                 line.replace("`", " ")):
                argv = shlex.split(m.group(1))
                if argv[0] not in subparsers():
                    continue
                ns = build_parser().parse_args(argv)
                cited += 1
                scen = getattr(ns, "scenario", None) or (getattr(ns, "scenarios", None) or
                                                        [None])[0]
                if scen is not None:
                    assert find_scenario(scen).is_file(), (name, line)
                    assert not str(scen).endswith(".toml"), (name, line)
    assert cited >= 20


# ------------------------------------------------------------ scenarios and check
def test_scenarios_list_show_copy(tmp_path, capsys):
    code, out, _ = run(["scenarios", "list"], capsys)
    assert code == 0
    names = [line.split()[0] for line in out.splitlines()]
    assert names == sorted(packaged_scenarios()) and "fig14_gust_ascent" in names
    code, out, _ = run(["scenarios", "show", "case_study_1"], capsys)
    assert code == 0 and "[deployment]" in out and "Case study I" in out
    code, out, _ = run(["scenarios", "copy", "example_winch_table", tmp_path], capsys)
    assert code == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["example_winch_schedule.csv",
                                                          "example_winch_table.toml"]
    load_scenario(tmp_path / "example_winch_table.toml")     # its table came along
    code, _, err = run(["scenarios", "copy", "example_winch_table", tmp_path], capsys)
    assert code == 2 and "give --overwrite" in err and len(err.strip().splitlines()) == 1
    mine = tmp_path / "example_winch_table.toml"
    mine.write_text("# edited\n")
    for spelling in ("--overwrite", "--force"):        # --force: the hidden old spelling
        mine.write_text("# edited\n")
        code, _, err = run(["scenarios", "copy", "example_winch_table", tmp_path, spelling],
                           capsys)
        assert code == 0, err
        assert mine.read_text() == (PACKAGED_DIR / "example_winch_table.toml").read_text()
    with pytest.raises(SystemExit):
        main(["scenarios", "copy", "--help"])
    out = capsys.readouterr().out
    assert "--overwrite" in out and "--force" not in out
    code, _, _ = run(["scenarios", "copy", "demo", tmp_path / "mine.toml"], capsys)
    assert code == 0 and (tmp_path / "mine.toml").read_text() == (
        PACKAGED_DIR / "demo.toml").read_text()
    code, _, err = run(["scenarios", "show", "nosuch"], capsys)
    assert code == 2 and "no packaged scenario" in err


def test_check_prints_every_key_with_unit_and_marks_defaults(tmp_path, capsys):
    scen = tmp_path / "mine.toml"
    scen.write_text(MINE)
    code, out, err = run(["check", scen], capsys)
    assert code == 0, err
    assert not (tmp_path / "tetherdyn-out").exists() and files_under(tmp_path) == ["mine.toml"]
    lines = out.splitlines()
    assert lines[0].endswith("mine.toml: valid")
    assert "final length 7000 m" in lines[1]
    def line(key):
        return next(x for x in lines if x.strip().startswith(key + " "))
    assert line("buoyancy_n").split("=")[1].strip() == "300000 N"
    assert line("gravity_m_s2").endswith("9.81 m/s^2  (default)")
    assert line("rate_m_s").split("=")[1].strip() == "2 m/s"
    assert "[stability]" in lines and "[wind]" not in lines
    code, out, _ = run(["check", "case_study_1"], capsys)
    assert "aerostat_mass_kg            = 15000 kg  (preset table1)" in out
    assert "[wind]" in out.splitlines()
    bad = tmp_path / "bad.toml"
    bad.write_text(MINE.replace("rate_m_s", "rate_ms"))
    code, out, err = run(["check", bad], capsys)
    assert code == 2 and out == "" and "did you mean 'rate_m_s'" in err


# ------------------------------------------------------------------ plan and chart
def test_plan_says_where_every_value_came_from(capsys):
    code, out, _ = run(["plan", "--target-elevation", "7km", "--rate", "2",
                        "--system-buoyancy", "300kN"], capsys)
    assert code == 0
    assert "aerostat_mass_kg = 15000 kg (default: paper Table 1)" in out
    assert "buoyancy_n = 300 kN (--system-buoyancy)" in out
    assert "acceleration = 0 m/s^2 (default)" in out
    helptext = " ".join(subparsers()["plan"].format_help().split())
    for default in ("default 3.75", "default 15000", "default 500 kN", "default 30",
                    "default 0", "else 50"):
        assert default in helptext


def test_plan_and_chart_take_a_scenario(tmp_path, capsys):
    scen = tmp_path / "mine.toml"
    scen.write_text(MINE)
    code, out, err = run(["plan", scen], capsys)
    assert code == 0, err
    assert "aerostat_mass_kg = 2500 kg (scenario [system] aerostat_mass_kg)" in out
    assert "target elevation = 7 km (scenario's final length)" in out
    assert "rate = 2 m/s (scenario's largest pay-out rate)" in out
    assert "elements = 12 (scenario [mesh])" in out
    assert "target 7000 m: reachable safely" in out
    code, out, err = run(["chart", scen, "--rates", "4", "-o", tmp_path / "c"], capsys)
    assert code == 0, err
    assert "buoyancies = 300 kN (the scenario's buoyancy)" in out
    assert "rate max = 60 m/s (default)" in out
    assert files_under(tmp_path / "c") == ["chart.csv", "chart.nc", "chart.png"]
    code, out, err = run(["chart", "fig10_deployment_chart", "--rates", "3", "-q", "-o",
                          tmp_path / "f"], capsys)
    assert code == 0, err
    ds = read_netcdf(tmp_path / "f" / "chart.nc")
    assert list(ds["buoyancy"].values) == [400e3, 500e3, 600e3, 700e3]


def test_negative_rates_get_a_clear_message(tmp_path, capsys):
    code, _, err = run(["plan", "--target-elevation", "7km", "--rate=-2"], capsys)
    assert code == 2 and "positive pay-out rate" in err
    scen = tmp_path / "mine.toml"
    scen.write_text(MINE)
    code, _, err = run(["check", scen, "--all"], capsys)
    assert code == 0
    code, _, err = run(["plan", scen, "--rate", "-2"], capsys)
    assert code == 2 and "positive pay-out rate" in err
    scen.write_text(MINE.replace("rate_m_s = 2.0", "rate_m_s = -2.0"))
    code, _, err = run(["check", scen], capsys)
    assert code == 2 and "shorten ramp_time" not in err
    assert "the rate must be positive" in err


# ----------------------------------------------------------- the stability command
def test_stability_of_a_users_scenario(tmp_path, capsys):
    scen = tmp_path / "mine.toml"
    scen.write_text(MINE)
    code, out, err = run(["stability", scen, "--simulate", "-o", tmp_path / "o"], capsys)
    assert code == 0, err
    assert files_under(tmp_path / "o") == [
        "mine_deflection.png", "mine_eigenvalues.csv", "mine_eigenvalues.nc",
        "mine_eigenvalues.png", "mine_energies.png"]          # an ascent: not "scaled"
    assert "no mode grows" in out and "e-folding time 1." not in out
    assert "largest growth rate" not in out

    sc = load_scenario(scen)
    hist, crit, _ = stability_analysis(sc)
    title = eigen_title("mine", hist, crit)
    assert "stable to the end" in title and "nan" not in title
    fig = eigenvalue_figure(hist, title=title, si=True, length_axis=True)
    ax_re, ax_im = fig.axes[:2]
    assert ax_im.get_xlabel() == "time [s]"
    assert any(a.get_xlabel() == "tether length [km]" for a in fig.axes)
    fig.canvas.draw()
    for ax in (ax_re, ax_im):                       # no two y labels on top of each other
        ys = sorted(t.get_window_extent().y0 for t in ax.get_yticklabels() if t.get_text())
        heights = [t.get_window_extent().height for t in ax.get_yticklabels()]
        assert np.all(np.diff(ys) >= 0.9 * max(heights)), ys
    for line in ax_re.get_lines()[:hist.k]:
        assert np.all(np.asarray(line.get_ydata()) <= 0)   # round-off is not growth
    run_ = run_with_critical_times(sc)
    fig = _time_figure(*run_, "deflection", si=True)
    assert "2 m/s" in fig.axes[0].get_title() and "vt = 0," not in fig.axes[0].get_title()
    assert fig.axes[0].get_xlabel() == "time [s]"


# ----------------------------------------------------------- the tether's shape
def test_linear_run_draws_the_tether_shape(tmp_path, capsys):
    """`simulate` writes NAME_shapes.png for a linear run; the figure draws, from the
    ground roller (0, 0), the lateral deflection against height at five instants, the
    first and last output times included: at t = 0 the first mode released with 1 cm
    at the aerostat of a 100 m tether held at its length (the HOLD scenario)."""
    from tetherdyn.errors import InputError  # noqa: PLC0415
    from tetherdyn.plots import deflection_shapes_figure  # noqa: PLC0415
    scen = tmp_path / "hold.toml"
    scen.write_text(HOLD)
    code, out, err = run(["simulate", scen, "-o", tmp_path / "o"], capsys)
    assert code == 0, err
    assert f"wrote {tmp_path / 'o' / 'results_shapes.png'}" in out
    assert (tmp_path / "o" / "results_shapes.png").stat().st_size > 5000
    ds = read_netcdf(tmp_path / "o" / "results.nc")
    fig = deflection_shapes_figure(ds)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "lateral deflection [m]"
    assert ax.get_ylabel() == "height above the ground roller [m]"
    shapes = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == ds.sizes["node"] + 1]
    t = ds["time"].values
    picks = [0, 2, 5, 8, 10]                      # 11 output times, 5 instants
    assert [ln.get_label() for ln in shapes] == [
        f"t = {t[i]:.4g} s, L = {float(ds['length_m'][i]):.4g} m" for i in picks]
    first = shapes[0]
    np.testing.assert_array_equal(first.get_xdata()[0], 0.0)        # the ground roller
    np.testing.assert_array_equal(first.get_ydata()[0], 0.0)
    assert first.get_xdata()[-1] == pytest.approx(0.01, rel=1e-12)  # the released mode
    np.testing.assert_allclose(first.get_ydata()[1:], 100.0 * ds["zeta"].values)
    for ln, i in zip(shapes, picks, strict=True):
        np.testing.assert_array_equal(ln.get_xdata()[1:], ds["deflection_m"].values[i])
    with pytest.raises(InputError, match="linear run"):
        deflection_shapes_figure(ds.drop_vars("height_m"))
