"""Hostile inputs: each is refused with one short line of a tetherdyn error type, before
any allocation, or gives a failure that says so (never a foreign exception, a hang or a
silent wrong answer)."""

from __future__ import annotations

import copy
import math
import os
import threading
import time
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import eigh

import tetherdyn as td
from tetherdyn import banded, limits
from tetherdyn import deployment as dp
from tetherdyn.charts import deployment_chart, stability_analysis
from tetherdyn.errors import InputError, ScenarioError, TetherdynError, TetherdynWarning
from tetherdyn.integrate import simulate
from tetherdyn.limits import GROWTH_LIMIT
from tetherdyn.model import Tether
from tetherdyn.operating import operating_envelope
from tetherdyn.scenario import load_scenario, scenario_from_dict
from tetherdyn.stability import eigenvalues
from tetherdyn.statics import solve_equilibrium
from tetherdyn.tables import read_columns
from tetherdyn.wind import TableProfile

SCENARIOS = Path(td.__file__).parent / "scenarios"
DEMO = tomllib.loads((SCENARIOS / "demo.toml").read_text())
S = td.table1()


def one_line(exc: BaseException) -> str:
    msg = str(exc)
    assert isinstance(exc, TetherdynError)
    assert "\n" not in msg and len(msg) < 200, msg
    return msg


def changed(**sections) -> dict:
    """The demo scenario with keys replaced (None deletes a key)."""
    d = copy.deepcopy(DEMO)
    for name, keys in sections.items():
        sec = d.setdefault(name, {})
        for k, v in keys.items():
            if v is None:
                sec.pop(k, None)
            else:
                sec[k] = v
    return d


def refused(data: dict, *, run: bool = False) -> str:
    """The one-line message refusing ``data`` (built, and its options formed)."""
    with pytest.raises(TetherdynError) as info:
        sc = scenario_from_dict(data, folder=SCENARIOS)
        tether = sc.build()
        opts = sc.integrator_options(tether.deployment)
        if run:
            simulate(tether, **opts)
    return one_line(info.value)


# ------------------------------------------------------ 1. bounds from the numerics
def test_mesh_minimum_is_two_elements_and_two_or_three_work():
    assert "at least 2 elements" in refused(changed(mesh={"elements": 1}))
    dep = dp.hold(S, 2.0, length_m=100.0)
    for n in (2, 3):
        q0 = np.linspace(0.0, 0.01, n + 1)[1:]
        sol = simulate(Tether(dep, n), q0)
        assert sol.status == 0 and np.all(np.isfinite(sol.deflection_m))
    with pytest.raises(InputError, match="at least 2"):
        Tether(dep, 1)


@pytest.mark.parametrize("changes, words", [
    ({"deployment": {"rate_m_s": 1e308}}, "wave speed"),
    ({"deployment": {"rate_m_s": 400.0}}, "wave speed"),
    ({"mesh": {"grading": 1e300}}, "smallest element"),
    ({"mesh": {"grading": 1e-300}}, "smallest element"),
    ({"deployment": {"target_length_m": 1e200}}, "100 times"),
    ({"deployment": {"initial_length_m": 1e7}}, "100 times"),
    ({"deployment": {"ramp_time_s": 5e-324}}, "round-off"),
    ({"system": {"aerostat_mass_kg": 1e-300}}, "beyond any aerostat"),
    ({"system": {"buoyancy_n": 1e300}}, "beyond any aerostat"),
    ({"system": {"tether_mass_per_length_kg_m": 1e-300}}, "beyond any aerostat"),
])
def test_extreme_values_refused_with_bounds_of_the_model(changes, words):
    assert words in refused(changed(**changes))


def test_net_lift_within_round_off_of_the_buoyancy_is_refused():
    with pytest.raises(InputError, match="round-off") as info:
        td.System(3.75, 15000.0, 15000.0 * 9.81 * (1 + 1e-12), 30.0)
    one_line(info.value)


def test_step_below_round_off_of_the_span_is_refused():
    msg = refused(changed(integrator={"step_s": 1e-300, "output_interval_s": None}), run=True)
    assert "integrator.step_s" in msg and "round-off" in msg


def test_acceleration_beyond_the_wave_speed_is_refused():
    with pytest.raises(InputError, match="wave speed") as info:
        dp.constant_acceleration(S, 50.0, 100.0)
    one_line(info.value)


@pytest.mark.parametrize("changes, option", [
    ({"mesh": {"elements": 9999999999}}, "mesh.elements"),
    ({"integrator": {"output_points": 10**8, "output_interval_s": None}},
     "integrator.output_points"),
    ({"integrator": {"output_interval_s": 1e-6}}, "integrator.output_interval_s"),
])
def test_huge_counts_refused_before_allocation(changes, option):
    t = time.perf_counter()
    msg = refused(changed(**changes))
    assert time.perf_counter() - t < 2.0
    assert option in msg


def test_huge_output_is_refused_with_memory_estimate_and_budget():
    msg = refused(changed(integrator={"output_points": 10**8, "output_interval_s": None}))
    assert "GiB" in msg and "budget" in msg and "TETHERDYN_MAX_MEMORY" in msg


def test_long_hold_refused_by_step_estimate():
    dep = dp.hold(S, 1e12, length_m=100.0)
    tether = Tether(dep, 10)
    t = time.perf_counter()
    with pytest.raises(InputError, match="steps") as info:
        simulate(tether, np.linspace(0.0, 0.01, 11)[1:])
    assert time.perf_counter() - t < 2.0
    assert "per period of mode 1" in one_line(info.value)


def test_many_fixed_steps_refused():
    dep = dp.hold(S, 1e6, length_m=100.0)
    with pytest.raises(InputError, match="integrator.step_s") as info:
        simulate(Tether(dep, 10), step_s=1e-6)
    one_line(info.value)


def test_many_instants_refused_in_stability_and_eigenvalues():
    sc = scenario_from_dict(changed(stability={"instants": 10**8}), folder=SCENARIOS)
    t = time.perf_counter()
    with pytest.raises(InputError, match=r"\[stability\] instants") as info:
        stability_analysis(sc)
    assert time.perf_counter() - t < 5.0
    one_line(info.value)
    tether = Tether(dp.hold(S, 10.0, length_m=100.0), 2000)
    with pytest.raises(InputError, match="eigenvalues"):
        eigenvalues(tether, np.linspace(0.0, 10.0, 10**6), 3)


def test_max_memory_option_sets_the_budget():
    with limits.budget(max_memory=1000.0):
        with pytest.raises(InputError, match="max_memory") as info:
            simulate(Tether(dp.hold(S, 1.0, length_m=100.0), 10),
                     t_eval_s=np.linspace(0.0, 1.0, 100))
        one_line(info.value)
    with pytest.raises(InputError, match="positive"):
        limits.set_budget(max_memory=-1.0)
    assert limits.memory_budget()[1] != "max_memory"


def test_memory_budget_from_environment(monkeypatch):
    monkeypatch.setenv("TETHERDYN_MAX_MEMORY", "2K")
    assert limits.memory_budget() == (2048.0, "TETHERDYN_MAX_MEMORY")
    with pytest.raises(InputError, match="budget"):
        deployment_chart(S, np.linspace(1.0, 100.0, 100), elements=50)
    monkeypatch.setenv("TETHERDYN_MAX_MEMORY", "lots")
    with pytest.raises(InputError, match="TETHERDYN_MAX_MEMORY"):
        limits.memory_budget()


def test_huge_deployment_chart_refused():
    with pytest.raises(InputError, match="deployment_chart") as info:
        deployment_chart(S, np.linspace(1.0, 100.0, 10**6), np.linspace(4e5, 7e5, 1000),
                         elements=1000)
    one_line(info.value)


# ------------------------------------------------------------------------ 2. readers
def test_deeply_nested_toml_is_refused(tmp_path):
    p = tmp_path / "deep.toml"
    p.write_text("[mesh]\nelements = " + "[" * 100_000 + "]" * 100_000 + "\n")
    with pytest.raises(ScenarioError, match="nested") as info:
        load_scenario(p)
    one_line(info.value)


def test_nested_value_in_a_dict_gives_a_short_message():
    v: list = [1.0]
    for _ in range(10_000):
        v = [v]
    with pytest.raises(ScenarioError, match="mesh.elements") as info:
        scenario_from_dict(changed(mesh={"elements": v}))
    one_line(info.value)


def test_bom_prefixed_toml_and_csv_are_read(tmp_path):
    p = tmp_path / "bom.toml"
    p.write_bytes(b"\xef\xbb\xbf" + (SCENARIOS / "demo.toml").read_bytes())
    assert load_scenario(p)["mesh"]["elements"] == 50
    c = tmp_path / "bom.csv"
    c.write_bytes(b"\xef\xbb\xbftime_s,length_m\n0,10\n10,20\n")
    t, L = read_columns(c, ("time_s", "length_m"))
    assert list(t) == [0.0, 10.0]


@pytest.mark.parametrize("data", [b"\x00\x01\x02binary\xff", b"[mesh]\nelements = 5 \xff\xfe\n"])
def test_binary_files_are_refused(tmp_path, data):
    for name, read in (("x.toml", load_scenario),
                       ("x.csv", lambda p: read_columns(p, ("time_s", "length_m")))):
        p = tmp_path / name
        p.write_bytes(data)
        with pytest.raises(InputError, match="UTF-8") as info:
            read(p)
        one_line(info.value)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_fifo_scenario_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    out: dict = {}

    def read():
        try:
            load_scenario(fifo)
        except TetherdynError as exc:
            out["exc"] = exc

    th = threading.Thread(target=read, daemon=True)
    th.start()
    th.join(5.0)
    if th.is_alive():  # unblock the reader before failing
        with open(fifo, "wb"):
            pass
        pytest.fail("load_scenario blocked on a FIFO")
    assert "FIFO" in one_line(out["exc"])
    with pytest.raises(InputError, match="folder"):
        read_columns(tmp_path, ("a",))


# ------------------------------------------------------- 3. no silent wrong answers
def test_exploding_state_is_a_failure():
    c, lz = S.wave_speed, S.zero_base_tension_length
    dep = dp.constant_rate(S, 0.5 * c, 600.0, initial_length_m=0.8 * lz)
    tether = Tether(dep, 4)
    sol = simulate(tether, np.linspace(0.0, 20.0, 5)[1:], slope_limit_rad=None)
    assert sol.status == -1 and sol.event == "exploded" and not sol.success
    assert f"{GROWTH_LIMIT:g} tether lengths" in sol.message
    peak = np.max(np.abs(sol.deflection_m[-1]))
    assert peak > GROWTH_LIMIT * sol.length_m[-1]
    assert np.all(np.max(np.abs(sol.deflection_m[:-1]), axis=(1, 2))
                  <= GROWTH_LIMIT * sol.length_m[:-1])


@pytest.mark.parametrize("record", ["states", "tip"])
def test_explicit_step_above_its_stability_bound_explodes_and_stops_there(record):
    # central differences are stable for h omega_max <= 2 and grow by |lambda| with
    # lambda + 1/lambda = 2 - (h omega_max)^2 beyond; at h omega_max = 6, |lambda| ~ 34 a
    # step, so 0.01 m reaches GROWTH_LIMIT lengths within a few dozen of the 2000 steps
    tether = Tether(dp.hold(S, 600.0, length_m=100.0), 8, lumped_mass=True)
    M, _, K = tether.matrices_nondim(0.0)
    w_max = float(np.sqrt(np.max(eigh(banded.to_dense(K), banded.to_dense(M),
                                      eigvals_only=True))))
    h_s = float(S.time_to_si(6.0 / w_max))
    q0 = np.linspace(0.0, 0.01, 9)[1:]
    t_eval = None if record == "states" else np.linspace(0.0, 2000 * h_s, 2001)
    sol = simulate(tether, q0, method="central", step_s=h_s, slope_limit_rad=None,
                   t_span_s=(0.0, 2000 * h_s), t_eval_s=t_eval, record=record)
    assert sol.status == -1 and sol.event == "exploded" and not sol.success
    assert f"{GROWTH_LIMIT:g} tether lengths" in sol.message
    assert sol.nsteps < 100 and sol.event_time_s < 100 * h_s    # stopped there
    # every row kept is finite and within the bound but the last; the run stopped at the
    # step that crossed it (the default output keeps every step: the last row is that
    # step's state; with output times, the last time at or before it)
    peak = np.max(np.abs(sol.deflection_m), axis=(1, 2)) / sol.length_m
    assert np.all(np.isfinite(sol.q_nondim)) and np.all(np.isfinite(sol.total_j))
    assert np.all(peak[:-1] <= GROWTH_LIMIT)
    if record == "states":
        assert peak[-1] > GROWTH_LIMIT
        assert sol.time_s[-1] == pytest.approx(sol.event_time_s, rel=1e-12)
    else:
        assert sol.event_time_s - 1.001 * h_s <= sol.time_s[-1] <= sol.event_time_s
    # below the bound the same scheme is stable and runs to the end
    calm = simulate(tether, q0, method="central", step_s=float(S.time_to_si(1.9 / w_max)),
                    slope_limit_rad=None, t_span_s=(0.0, 2000 * h_s))
    assert calm.status == 0 and np.max(np.abs(calm.tip_deflection_m)) < 0.1


def test_initial_state_beyond_the_growth_bound_is_refused():
    tether = Tether(dp.hold(S, 10.0, length_m=100.0), 4)
    q0 = np.array([0.0, 0.0, 0.0, 2 * GROWTH_LIMIT * 100.0])       # 2e6 lengths of 100 m
    with pytest.raises(InputError, match="exceeds 1e\\+06 tether lengths") as info:
        simulate(tether, q0, slope_limit_rad=None)
    one_line(info.value)
    simulate(tether, 0.5 * q0 / 2, slope_limit_rad=None, t_span_s=(0.0, 1e-3))  # within


def test_buoyancy_that_cannot_lift_the_initial_tether_is_diagnosed():
    lz = S.zero_base_tension_length
    with pytest.raises(InputError, match="cannot lift") as info:
        simulate(Tether(dp.hold(S, 10.0, length_m=1.1 * lz), 5))
    one_line(info.value)
    msg = refused(changed(deployment={"initial_length_m": 1.2 * lz, "target_length_m": 2 * lz}),
                  run=True)
    assert "cannot lift" in msg and "buoyancy_n" in msg


def test_deployment_table_not_starting_at_zero_is_shifted_with_a_warning():
    with pytest.warns(TetherdynWarning, match="starts at 100 s"):
        dep = dp.from_table(S, time_s=np.array([100.0, 150.0, 200.0]),
                            length_m=np.array([10.0, 20.0, 30.0]))
    assert "shifted by -100 s" in dep.description


def test_wind_table_checks():
    with pytest.raises(InputError, match="add a row at 0 m") as info:
        TableProfile([100.0, 200.0], [1.0, 2.0])
    one_line(info.value)
    TableProfile([100.0, 200.0], [1.0, 2.0], extrapolate=True)
    with pytest.raises(InputError, match="strictly increasing"):
        TableProfile([0.0, 200.0, 100.0], [1.0, 2.0, 3.0])
    with pytest.warns(TetherdynWarning, match="apart"):
        TableProfile([0.0, 5000.0], [1.0, 2.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        TableProfile(np.arange(0.0, 5001.0, 250.0), np.ones(21))


def test_rtol_of_one_or_more_is_refused():
    assert "integrator.rtol" in refused(changed(integrator={"rtol": 1.0}))
    with pytest.raises(InputError, match="rtol") as info:
        simulate(Tether(dp.hold(S, 1.0, length_m=10.0), 4), rtol=2.0)
    one_line(info.value)


def test_length_floor_above_the_start_is_refused():
    msg = refused(changed(events={"length_floor_m": 500.0}))
    assert "events.length_floor_m" in msg and "false" in msg
    with pytest.raises(InputError, match="length_floor_m") as info:
        simulate(Tether(dp.hold(S, 1.0, length_m=10.0), 4), length_floor_m=20.0)
    one_line(info.value)


def test_unused_sections_are_listed():
    sc = scenario_from_dict(changed(rom={"model": "paper"}, sweep={"frequencies_nondim": [1.0]}),
                            folder=SCENARIOS)
    used = ("system", "deployment", "mesh", "initial", "integrator", "output")
    assert sc.unused_sections(used) == ["rom", "sweep"]
    assert sc.unused_sections([*used, "[rom]", "sweep"]) == []


# ------------------------------------------------------------------------ 4. messages
def test_key_in_wrong_section_names_its_section():
    msg = refused(changed(deployment={"tether_mass_per_length_kg_m": 3.0}))
    assert "tether_mass_per_length_kg_m belongs to [system]" in msg
    msg = refused(changed(mesh={"RTOL": 1e-3}))
    assert "rtol belongs to [integrator]" in msg


@pytest.mark.parametrize("changes, hint", [
    ({"MESH": {"elements": 5}}, "did you mean 'mesh'"),
    ({"mesh": {"ELEMENTS": 5}}, "did you mean 'elements'"),
    ({"mesh": {"Elemnts": 5}}, "did you mean 'elements'"),
    ({"initial": {"kind": "MODE"}}, "did you mean 'mode'"),
])
def test_suggestions_ignore_case(changes, hint):
    assert hint in refused(changed(**changes))


def test_slope_limit_message_spells_the_scenario_fix():
    tether = Tether(dp.hold(S, 1.0, length_m=10.0), 4)
    with pytest.raises(InputError) as info:
        simulate(tether, np.array([0.0, 0.0, 0.0, 5.0]))
    msg = one_line(info.value)
    assert "events.slope_limit_rad" in msg and "false" in msg and "None" not in msg


@pytest.mark.parametrize("changes", [
    {"deployment": {"kind": "x" * 500}},
    {"mesh": {"elements": "x" * 500}},
    {"mesh": {"elements": list(range(1000))}},
    {"mesh": {"elements": {"a": {"b": {"c": 1}}}}},
    {"system": {"preset": "table1" * 100}},
    {"x" * 300: {}},
    {"mesh": {"y" * 300: 1}},
    {"mesh": [1, 2, 3] * 100},
])
def test_error_lines_stay_short(changes):
    refused({**changed(), **changes})


# ------------------------------------------- budgets and bounds of the command line
def cli(argv: list[str], capsys) -> tuple[int, str, str]:
    """``(exit status, stdout, stderr)`` of ``tetherdyn argv``."""
    from tetherdyn.cli import main  # noqa: PLC0415
    status = main(argv)
    out, err = capsys.readouterr()
    return status, out, err


def refused_line(argv: list[str], capsys) -> str:
    """The one error line of a command refused with exit status 2."""
    status, _, err = cli(argv, capsys)
    lines = [x for x in err.splitlines() if x.strip()]
    assert status == 2, err
    assert len(lines) == 1 and lines[0].startswith("tetherdyn: error: "), err
    assert "Traceback" not in err and "expected one argument" not in err
    return lines[0]


@pytest.mark.parametrize("argv", [
    ["envelope", "table1_in_wind"],
    ["equilibrium", "table1_in_wind"],
    ["equilibrium", "--length", "5km"],
    ["simulate", "nonlinear_ascent"],
])
def test_statics_and_nonlinear_commands_refuse_a_work_budget_below_the_estimate(
        argv, capsys, tmp_path):
    line = refused_line([*argv, "--max-work", "10", "-q", "-o", str(tmp_path / "out")],
                        capsys)
    assert "--max-work" in line and "operations" in line and "over the budget 10" in line
    assert not (tmp_path / "out").exists()  # refused before anything was written


def test_envelope_budget_counts_speeds_times_lengths_times_elements():
    problem = load_scenario("table1_in_wind").build_statics()
    one = limits.STATICS_WORK_PER_ELEMENT * 10
    speeds, lengths = np.linspace(0.0, 10.0, 5), np.linspace(100.0, 1000.0, 4)
    # one solve fits, the 5 x 4 grid does not: refused before the first solve
    with limits.budget(max_work=2 * one), pytest.raises(InputError) as info:
        operating_envelope(problem, speeds, lengths, mesh=10)
    assert "5 wind speeds x 4 lengths x 10 elements" in one_line(info.value)
    with limits.budget(max_work=2 * one):
        e = solve_equilibrium(problem, 500.0, mesh=10)
    assert e.altitude_m > 0


def test_nonlinear_steps_estimated_from_fixed_and_largest_steps():
    # 1000 s at a fixed 1 ms: 1e6 steps x 10 elements x 5e4 = 5e11 operations
    with limits.budget(max_work=1e11), pytest.raises(InputError) as info:
        limits.check_nonlinear_run(n=10, t0_s=0.0, t1_s=1000.0, step_s=1e-3,
                                   max_step_s=None, rows=100)
    assert "1e+06 steps (span / step_s)" in one_line(info.value)
    with limits.budget(max_work=1e11), pytest.raises(InputError, match="max_step_s"):
        limits.check_nonlinear_run(n=10, t0_s=0.0, t1_s=1000.0, step_s=None,
                                   max_step_s=1e-3, rows=100)
    with limits.budget(max_work=1e11):  # adaptive without a bound: a few steps at least
        limits.check_nonlinear_run(n=10, t0_s=0.0, t1_s=1000.0, step_s=None,
                                   max_step_s=None, rows=100)
    with pytest.raises(InputError, match="round-off"):
        limits.check_nonlinear_run(n=10, t0_s=0.0, t1_s=1e6, step_s=1e-12,
                                   max_step_s=None, rows=None)


def test_chart_rate_beyond_the_wave_speed_is_refused(capsys, tmp_path):
    line = refused_line(["chart", "--rate-max", "1e9", "-o", str(tmp_path)], capsys)
    # c = sqrt((F_b - m g) / rhoA) at the largest default buoyancy, 700 kN
    c = math.sqrt((700e3 - S.aerostat_mass * S.gravity) / S.tether_mass_per_length)
    assert "wave speed" in line and f"{c:g} m/s" in line
    status, out, _ = cli(["chart", "--rate-max", f"{0.99 * c:g}", "--rates", "3",
                          "--elements", "8", "-o", str(tmp_path / "ok")], capsys)
    assert status == 0 and "safe elevation" in out


@pytest.mark.parametrize("argv, words", [
    (["plan", "--target-elevation", "1e9", "--rate", "1"], "top of the standard atmosphere"),
    (["plan", "--target-elevation", "82km", "--rate", "1"], "81000 m"),
    (["chart", "--buoyancy", "1e30"], "beyond any aerostat"),
    (["chart", "--buoyancy", "100kN"], "does not exceed the aerostat's weight"),
    (["equilibrium", "--length", "1e9"], "ground is flat"),
    (["equilibrium", "--length", "1km", "--wind-speed", "1e6"], "speed of sound"),
    (["envelope", "table1_in_wind", "--wind-speeds", "1e6"], "speed of sound"),
    (["envelope", "table1_in_wind", "--lengths", "100", "1e9"], "ground is flat"),
    (["chart", "nonlinear_ascent", "--wind-speed", "1000"], "speed of sound"),
    (["chart", "nonlinear_ascent", "--reference-altitude", "1e6"], "standard atmosphere"),
])
def test_options_beyond_the_model_are_refused_with_the_bound(argv, words, capsys, tmp_path):
    args = argv if argv[0] == "plan" else [*argv, "-o", str(tmp_path)]
    assert words in refused_line(args, capsys)


def test_the_atmosphere_top_in_the_message_is_the_models():
    from tetherdyn.atmosphere import MAX_ALTITUDE_M, StandardAtmosphere  # noqa: PLC0415
    assert limits.ATMOSPHERE_TOP_M == MAX_ALTITUDE_M
    StandardAtmosphere().density(MAX_ALTITUDE_M)
    with pytest.raises(InputError):
        StandardAtmosphere().density(MAX_ALTITUDE_M + 1.0)


@pytest.mark.parametrize("spelling", [["--acceleration", "-0.01m/s^2"],
                                      ["--acceleration=-0.01m/s^2"],
                                      ["--acceleration", "-1e-2"]])
def test_negative_quantities_with_units_are_values(spelling, capsys):
    status, out, err = cli(["plan", "--target-elevation", "5km", "--rate", "1", *spelling],
                           capsys)
    assert status == 0, err
    assert "acceleration = -0.01 m/s^2 (--acceleration)" in out


@pytest.mark.parametrize("argv, words", [
    (["plan", "--target-elevation", "-5km", "--rate", "1"], "--target-elevation must be at"),
    (["plan", "--target-elevation=-5km", "--rate", "1"], "--target-elevation must be at"),
    (["plan", "--target-elevation", "5km", "--rate", "-1m/s"], "--rate must be a positive"),
    (["equilibrium", "--length", "1km", "--wind-speed", "-1m/s"], "non-negative"),
    (["envelope", "table1_in_wind", "--wind-speeds", "-5", "3"], "non-negative"),
])
def test_negative_quantities_reach_the_command_and_are_refused_by_it(argv, words, capsys,
                                                                     tmp_path):
    args = argv if argv[0] == "plan" else [*argv, "-o", str(tmp_path)]
    assert words in refused_line(args, capsys)
