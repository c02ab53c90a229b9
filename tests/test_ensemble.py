"""Wind profile sets and ensembles over them: closed forms in calm air, per-profile
failures, Dask equals serial (also after a lost worker), resumable chunks, the CLI
killed mid-run and started again."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass

import numpy as np
import pytest
from dask.distributed import Client, LocalCluster, WorkerPlugin

from tetherdyn import limits, table1
from tetherdyn.atmosphere import ConstantAtmosphere
from tetherdyn.cli import main
from tetherdyn.ensemble import CAUSES, run_ensemble
from tetherdyn.errors import InputError
from tetherdyn.lift import FixedLift, LiftModel
from tetherdyn.profiles import (
    ProfileAtmosphere,
    WindProfile,
    WindProfileSet,
    read_profiles_netcdf,
    read_soundings,
    synthetic_climatology,
    write_profiles,
)
from tetherdyn.results import read_netcdf, write_policy
from tetherdyn.statics import StaticsProblem

S = table1()
G = S.gravity
RHO_A = S.tether_mass_per_length
NET_LIFT = S.buoyancy - S.aerostat_mass * G           # F = F_b - m g [N]
LENGTHS = np.linspace(2000.0, 11000.0, 5)
CASE_VARS = ("first_limit", "first_limit_length_m", "reached_altitude_m",
             "reached_winch_tension_n", "reason", "altitude_m", "winch_tension_n",
             "max_tension_n", "limit", "reaches", "p_reach", "cause_count")


@pytest.fixture(scope="module")
def problem():
    return StaticsProblem.from_system(S, axial_stiffness_n=5e7, working_load_n=4.2e5)


@pytest.fixture(scope="module")
def climatology():
    return synthetic_climatology((10, 50, 90))


@pytest.fixture(scope="module")
def client():
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None, worker_dashboard_address=None,
                      silence_logs=50) as cluster, Client(cluster) as c:
        yield c


def calm(name="calm"):
    z = np.arange(0.0, 12001.0, 500.0)
    return WindProfile(name, z, 0.0 * z, 0.0 * z)


def assert_same(a, b, names=CASE_VARS):
    for name in names:
        x, y = a[name].values, b[name].values
        if x.dtype.kind in "fc":
            np.testing.assert_allclose(x, y, rtol=1e-12, atol=0, err_msg=name)
        else:
            np.testing.assert_array_equal(x, y, err_msg=f"{name}; reasons: "
                                          f"{a['reason'].values.ravel()[:2]} against "
                                          f"{b['reason'].values.ravel()[:2]}")


# ---------------------------------------------------------------- profile sets
def test_synthetic_round_trip(tmp_path, climatology):
    assert climatology.synthetic
    assert all("synthetic" in p.description for p in climatology)
    path = write_profiles(climatology, tmp_path / "clim.nc")
    back = read_profiles_netcdf(path)
    assert back.synthetic and back.names == climatology.names
    for a, b in zip(climatology, back, strict=True):
        np.testing.assert_array_equal(a.altitude_m, b.altitude_m)
        np.testing.assert_allclose(b.eastward_m_s, a.eastward_m_s, rtol=0, atol=1e-12)
        np.testing.assert_allclose(b.northward_m_s, a.northward_m_s, rtol=0, atol=1e-12)
        assert b.description == a.description
    speeds = [p.speed_m_s[0] for p in back]
    assert speeds == sorted(speeds)
    assert all(s.ok for s in back.validate(20000.0))


def test_time_dimension_and_air(tmp_path, climatology):
    ds = climatology.to_dataset().rename({"profile": "time"}).drop_vars("time")
    ds["air_density"] = (("time", "altitude"), np.full(
        (ds.sizes["time"], ds.sizes["altitude"]), 1.1), {"units": "kg m-3"})
    ds.to_netcdf(tmp_path / "t.nc")
    back = read_profiles_netcdf(tmp_path / "t.nc")
    assert back.names == ["time_0", "time_1", "time_2"] and not back.dated
    atm = back[0].atmosphere(ConstantAtmosphere())
    assert atm.density(5000.0) == pytest.approx(1.1)


# ---------------------------------------------------------------- closed forms
def test_calm_equilibrium_closed_form(problem):
    """Calm air: a vertical tether. Winch tension F - rhoA g L, altitude
    L + (F L - rhoA g L^2 / 2) / EA (linear elements are exact at the nodes for a
    linearly varying tension), touchdown at L = F / (rhoA g) whatever the wind."""
    EA = problem.tether.axial_stiffness_n
    L_td = NET_LIFT / (RHO_A * G)
    L = np.array([2000.0, 6000.0, 9000.0, 9500.0, 10000.0])
    ds = run_ensemble(problem, WindProfileSet((calm(),)), L, mesh=8,
                      target_altitudes_m=[9000.0, 9600.0])
    alt = L + (NET_LIFT * L - RHO_A * G * L**2 / 2) / EA
    airborne = L < L_td
    np.testing.assert_allclose(ds["altitude_m"].values[0, 0, airborne], alt[airborne],
                               rtol=1e-10)
    np.testing.assert_allclose(ds["winch_tension_n"].values[0, 0, airborne],
                               (NET_LIFT - RHO_A * G * L)[airborne], rtol=0,
                               atol=1e-6 * NET_LIFT)
    assert CAUSES[int(ds["first_limit"].item())] == "touchdown"
    assert ds["first_limit_length_m"].item() == L[~airborne][0]
    assert ds["reached_altitude_m"].item() == pytest.approx(alt[airborne][-1], rel=1e-10)
    # 9000 m is below alt(9500 m) = 9533.8 m, 9600 m above it
    np.testing.assert_array_equal(ds["p_reach"].values.ravel(), [1.0, 0.0])


def test_calm_stability_critical_length():
    """Calm air, pay-out at v: the effective winch tension T_b - rhoA v^2 vanishes at
    L_c = (F - D - rhoA v^2) / (rhoA g), D = rho C_D pi r^2 v^2 / 2 the sphere's drag
    in the air it rises through (a stiff tether: the stretch changes the speed by
    F / EA, which bounds the tolerance)."""
    EA = 5e9
    prob = StaticsProblem.from_system(S, axial_stiffness_n=EA)
    rates = np.array([0.5, 2.0])
    ds = run_ensemble(prob, WindProfileSet((calm(),)), [9000.0, 9700.0], mesh=8,
                      analysis="stability", rates_m_s=rates, limit_samples=6)
    D = 0.5 * S.air_density * 0.2 * math.pi * S.radius**2 * rates**2
    Lc = (NET_LIFT - D - RHO_A * rates**2) / (RHO_A * G)
    tol = 2 * (NET_LIFT / EA) * D / (RHO_A * G) + 1e-9 * Lc
    got = ds["first_limit_length_m"].values[0, 0]
    assert np.all(np.abs(got - Lc) <= tol), (got - Lc, tol)
    assert [CAUSES[int(c)] for c in ds["first_limit"].values[0, 0]] == [
        "effective_winch_tension"] * 2
    # at the limit the winch tension is rhoA v^2 (1 + eps_b)^2 with eps_b ~ 0
    np.testing.assert_allclose(ds["reached_winch_tension_n"].values[0, 0],
                               RHO_A * rates**2, rtol=1e-6)


def test_calm_dynamic_pay_out_stays_quasi_static():
    """Calm air, a short pay-out at v from the quasi-static state. Along the whole run
    the integrated winch tension follows T_b(t) = F - D - rhoA g L(t), D the sphere's
    drag at its speed v (1 + T_b / EA) (the stretch rate). Tolerance: the axial ringing
    started by the self-similar initial velocities, which differ from the steady flow
    by up to dv = v rhoA g L / EA across the tether - a wave of tension rhoA c dv
    (c = sqrt(EA / rhoA)), doubled on reflection at the heavy aerostat - plus the
    tension of a position error of atol = 1e-4 m across an element, EA atol / h. The
    tension falls by rhoA g (L1 - L0), over 25 times that tolerance; D is 60 times it.
    The ensemble's own numbers: the largest winch tension (the first instant), the
    final altitude at the last length plus the stretch (tolerance: the integrator's
    position tolerance, and the stretch of the tension tolerance)."""
    from types import SimpleNamespace  # noqa: PLC0415

    from tetherdyn import fem  # noqa: PLC0415
    from tetherdyn.ensemble import _lift_problem, _pay_out_model  # noqa: PLC0415
    from tetherdyn.nlintegrate import simulate_nonlinear  # noqa: PLC0415

    EA = 5e7
    prob = StaticsProblem.from_system(S, axial_stiffness_n=EA)
    v, L, n, atol = 5.0, np.array([1000.0, 1100.0]), 6, 1e-4
    ds = run_ensemble(prob, WindProfileSet((calm(),)), L, mesh=n, rates_m_s=[v],
                      dynamic=True, dynamic_rtol=1e-4, dynamic_atol_m=atol)
    D0 = 0.5 * S.air_density * 0.2 * math.pi * S.radius**2 * v**2

    def winch_tension(length_m):
        Tb = NET_LIFT - D0 - RHO_A * G * length_m
        for _ in range(4):                       # D at the speed v (1 + T_b / EA)
            Tb = NET_LIFT - D0 * (1 + Tb / EA) ** 2 - RHO_A * G * length_m
        return Tb

    # the time series of the ensemble's pay-out model, at the ensemble's tolerances
    spec = SimpleNamespace(problem=prob, lengths_m=L, mesh=fem.uniform_mesh(n))
    model = _pay_out_model(spec, _lift_problem(spec, calm(), prob.aerostat.lift), v)
    sol = simulate_nonlinear(model, rtol=1e-4, atol=atol)
    np.testing.assert_allclose(sol.length_m[[0, -1]], L, rtol=1e-12)
    ring = 2 * RHO_A * math.sqrt(EA / RHO_A) * v * RHO_A * G * L[-1] / EA
    tol = ring + EA * atol / (L[-1] / n)
    err = sol.winch_tension_n - winch_tension(sol.length_m)
    assert np.abs(err).max() <= tol, (np.abs(err).max(), tol)
    assert RHO_A * G * (L[1] - L[0]) > 25 * tol and D0 > 50 * tol
    assert ds["dynamic_max_winch_tension_n"].item() == pytest.approx(
        winch_tension(L[0]), abs=tol)
    stretch = (NET_LIFT - D0 - RHO_A * G * L[1] / 2) * L[1] / EA
    # the integrator holds each step's position error to rtol |z| + atol; a tension
    # error within tol in every element stretches the line by at most tol L / EA; the
    # drag at the stretched speed, D0 ((1 + eps)^2 - 1) ~ 2 D0 F / EA, by as much again
    rtol = 1e-4
    alt_tol = (rtol * L[1] + atol + tol * L[1] / EA
               + 2.0 * D0 * (NET_LIFT / EA) * L[1] / EA)
    assert alt_tol < 0.05 * stretch
    assert ds["dynamic_final_altitude_m"].item() == pytest.approx(L[1] + stretch,
                                                                  abs=alt_tol)
    assert ds["dynamic_end"].item() == "end of the pay-out"


def test_lifts_from_the_scenario(tmp_path):
    from tetherdyn.scenario import ensemble_inputs, load_scenario  # noqa: PLC0415

    path = tmp_path / "lifts.toml"
    path.write_text(SCENARIO + "buoyancies_n = [4.5e5, 5.5e5]\ninclude_scenario_lift = "
                    "true\n")
    got = ensemble_inputs(load_scenario(path))
    assert [x.buoyancy_n for x in got["lifts"]] == [4.5e5, 5.5e5, S.buoyancy]
    np.testing.assert_array_equal(got["lengths_m"], [3000.0, 9000.0])
    assert got["profiles"].synthetic and len(got["profiles"]) == 6


# ---------------------------------------------------------------- failures
def test_bad_profiles_named_rest_complete(tmp_path, problem, climatology):
    z = np.arange(0.0, 12001.0, 500.0)
    u = 5.0 + 1e-3 * z
    for name, zz, uu in (("good", z, u), ("holey", np.delete(z, np.s_[4:10]),
                                           np.delete(u, np.s_[4:10]))):
        rows = "\n".join(f"{a:g},{b:g},270" for a, b in zip(zz, uu, strict=True))
        (tmp_path / f"{name}.csv").write_text("altitude_m,speed_m_s,direction_deg\n" + rows)
    (tmp_path / "broken.csv").write_text("altitude_m,speed_m_s,direction_deg\n0,5,270\n"
                                         "1000,nan,270\n2000,6,270\n")
    soundings = read_soundings(tmp_path)
    st = {s.name: s for s in soundings.validate(12000.0)}
    assert st["good"].ok
    assert not st["holey"].ok and "'holey'" in st["holey"].reason
    assert "hole" in st["holey"].reason
    assert not st["broken"].ok and "'broken'" in st["broken"].reason
    nan = climatology[1]
    east = nan.eastward_m_s.copy()
    east[7] = np.nan
    mixed = WindProfileSet((*climatology.profiles[:1],
                            WindProfile("with_nan", nan.altitude_m, east, nan.northward_m_s),
                            soundings["holey"], soundings["good"]))
    ds = run_ensemble(problem, mixed, LENGTHS, mesh=8, min_elevation_deg=20.0,
                      target_altitudes_m=[0.0, 3000.0, 12000.0], profiles_per_task=2)
    inv = CAUSES.index("invalid_profile")
    assert list(ds["valid"].values) == [1, 0, 0, 1]
    for name in ("with_nan", "holey"):
        assert (ds["first_limit"].sel(profile=name) == inv).all()
        assert all(f"'{name}'" in r for r in ds["reason"].sel(profile=name).values.ravel())
    assert "NaN" in str(ds["status"].sel(profile="with_nan").values)
    for name in (climatology.names[0], "good"):
        assert np.isfinite(ds["altitude_m"].sel(profile=name).values[0, 0])
        assert np.isfinite(ds["reached_altitude_m"].sel(profile=name)).all()
    assert int(ds["cause_count"].sum()) == 2           # the two valid profiles
    assert ds["p_reach"].values[0, 0, 0] == 1.0
    assert np.all(np.diff(ds["p_reach"].values, axis=-1) <= 0)


def test_months_partition_the_summary(tmp_path, problem, climatology):
    """Dated profiles: each month's probability over its own profiles; weighted by the
    profile counts, the months give back the whole set's."""
    ds = climatology.to_dataset()
    ds = ds.assign_coords(profile=["a", "b", "c"])
    ds["profile_time"] = ("profile", np.array(["2024-01-05T12", "2024-01-20T00",
                                               "2024-07-01T12"], dtype="datetime64[s]"))
    ds.to_netcdf(tmp_path / "dated.nc")
    prof = read_profiles_netcdf(tmp_path / "dated.nc")
    assert prof.dated and prof[2].time == np.datetime64("2024-07-01T12:00:00")
    out = run_ensemble(problem, prof, LENGTHS, mesh=8, min_elevation_deg=20.0,
                       target_altitudes_m=[4000.0, 6000.0, 7000.0])
    assert list(out["month"].values) == [1, 7]
    assert list(out["month_profiles"].values) == [2, 1]
    w = out["month_profiles"].values[:, None, None, None]
    np.testing.assert_allclose((out["p_reach_month"].values * w).sum(0) / w.sum(),
                               out["p_reach"].values, rtol=1e-15)
    np.testing.assert_array_equal(out["cause_count_month"].values.sum(0),
                                  out["cause_count"].values)


@dataclass(frozen=True)
class _LiftFailingAbove(LiftModel):
    """A fixed buoyancy whose evaluation raises ``error`` above ``altitude_m`` in the air
    of a profile (a profile with its own air): a solve that fails there."""

    buoyancy_n: float
    altitude_m: float
    error: type = RuntimeError

    def state(self, altitude_m, atmosphere, gravity_m_s2):
        z = np.asarray(altitude_m, dtype=float)
        if isinstance(atmosphere, ProfileAtmosphere) and np.any(z > self.altitude_m):
            raise self.error(f"lift table ends at {self.altitude_m:g} m")
        return np.full(z.shape, self.buoyancy_n), np.zeros(z.shape)

    def describe(self) -> str:
        return f"fixed buoyancy {self.buoyancy_n:g} N up to {self.altitude_m:g} m"


def calm_with_air(name="calm_air"):
    p = calm(name)
    return WindProfile(name, p.altitude_m, p.eastward_m_s, p.northward_m_s,
                       air_density_kg_m3=np.full(p.altitude_m.shape, 1.2))


@pytest.mark.parametrize("error", [RuntimeError, InputError])
def test_solver_failure_is_left_out_of_p_reach(problem, error):
    """A solve that raises (the lift fails above 4 km in the profile with its own air)
    is recorded as ``error`` with its reason, whatever the exception (an InputError of
    a lift that is not exhausted is not ``lift_exhausted``); the calm profile completes
    with its closed-form verdict (touchdown, 9000 m reached, 9600 m not: see
    test_calm_equilibrium_closed_form), and p_reach is over that one case."""
    lift = _LiftFailingAbove(S.buoyancy, 4000.0, error)
    L = np.array([2000.0, 6000.0, 9000.0, 9500.0, 10000.0])
    ds = run_ensemble(problem, WindProfileSet((calm(), calm_with_air())), L, mesh=8,
                      lifts=[lift], target_altitudes_m=[9000.0, 9600.0])
    codes = [CAUSES[int(c)] for c in ds["first_limit"].values[:, 0, 0]]
    assert codes == ["touchdown", "error"]
    why = str(ds["reason"].sel(profile="calm_air").item())
    assert "'calm_air'" in why and "L = 6000 m" in why and "lift table ends" in why
    assert list(ds["limit"].sel(profile="calm_air").values[0]) == [0] + [
        CAUSES.index("error")] * 4
    np.testing.assert_array_equal(ds["p_reach"].values.ravel(), [1.0, 0.0])
    assert int(ds["p_reach_cases"].item()) == 1 and ds.attrs["n_failed_cases"] == 1
    assert int(ds["cause_count"].sel(cause="error").item()) == 1


def test_verdict_is_the_first_limit_not_a_later_failure(problem):
    """A working load under the net lift: the first length is over it (the top tension
    is F in calm air). The profile whose solve fails later, at 6000 m, has the same
    verdict, words and all, as the one without the failure, and it counts in p_reach."""
    prob = StaticsProblem.from_system(S, axial_stiffness_n=5e7,
                                      working_load_n=0.5 * NET_LIFT)
    L = np.array([2000.0, 6000.0, 9000.0])
    ds = run_ensemble(prob, WindProfileSet((calm("a"), calm_with_air("b"))), L, mesh=8,
                      lifts=[_LiftFailingAbove(S.buoyancy, 4000.0)],
                      target_altitudes_m=[1000.0])
    assert [CAUSES[int(c)] for c in ds["first_limit"].values[:, 0, 0]] == [
        "working_load"] * 2
    a, b = (str(x) for x in ds["reason"].values[:, 0, 0])
    assert a == b == "working load at L = 2000 m (the first length)"
    assert CAUSES[int(ds["limit"].sel(profile="b").values[0, 1])] == "error"
    assert int(ds["p_reach_cases"].item()) == 2 and ds.attrs["n_failed_cases"] == 0


@pytest.mark.parametrize("kw, words", [
    ({"analysis": "stability", "modes": 0}, "modes must be an integer in 1..18"),
    ({"analysis": "stability", "modes": 40}, "modes must be an integer in 1..18"),
    ({"limit_samples": 1}, "limit_samples"),
    ({"dynamic_rtol": -1.0}, "dynamic_rtol"),
    ({"dynamic_atol_m": math.nan}, "dynamic_atol_m"),
    ({"min_elevation_deg": math.nan}, "min_elevation_deg must lie in [0, 90)"),
    ({"min_elevation_deg": 95.0}, "min_elevation_deg must lie in [0, 90)"),
    ({"min_elevation_deg": -1.0}, "min_elevation_deg must lie in [0, 90)"),
])
def test_bad_options_are_refused(problem, kw, words):
    with pytest.raises(InputError, match=r"^ensemble: ") as exc:
        run_ensemble(problem, WindProfileSet((calm(),)), LENGTHS, mesh=6, **kw)
    assert words in str(exc.value) and "\n" not in str(exc.value)


def test_held_wind_is_flagged(problem):
    """The same profile cut at 6 km: the ascent to 11 km rises above it (flagged, with
    the profile's top); the full 12 km profile is not flagged; the cut one equals the
    full one wherever the aerostat stays below 6 km (the wind is the same there)."""
    clim = synthetic_climatology((50,))
    full = clim[0]
    keep = full.altitude_m <= 6000.0
    cut = WindProfile("cut", full.altitude_m[keep], full.eastward_m_s[keep],
                      full.northward_m_s[keep])
    assert full.altitude_m[-1] > LENGTHS[-1] * 1.01
    ds = run_ensemble(problem, WindProfileSet((full, cut)), LENGTHS, mesh=8)
    assert list(ds["profile_top_m"].values) == [full.altitude_m[-1], 6000.0]
    assert list(ds["held_wind"].values[:, 0, 0]) == [0, 1]
    assert ds.attrs["n_held_wind_cases"] == 1
    hi = ds["highest_altitude_m"].values[:, 0, 0]
    assert hi[1] > 6000.0 and hi[0] < full.altitude_m[-1]
    below = ds["altitude_m"].values[0, 0] < 6000.0
    assert below.any()
    np.testing.assert_allclose(ds["altitude_m"].values[1, 0, below],
                               ds["altitude_m"].values[0, 0, below], rtol=1e-12)


# ---------------------------------------------------------------- execution
def test_dask_equals_serial(problem, client):
    clim = synthetic_climatology((5, 25, 50, 75, 95))
    kw = dict(mesh=8, min_elevation_deg=20.0, profiles_per_task=2,
              lifts=[FixedLift(5e5), FixedLift(5.5e5)], rates_m_s=[1.0, 3.0])
    serial = run_ensemble(problem, clim, LENGTHS, **kw)
    dist = run_ensemble(problem, clim, LENGTHS, client=client, **kw)
    assert_same(dist, serial)
    assert dist.sizes["lift"] == 2 and dist.sizes["rate"] == 2
    kw = dict(mesh=6, min_elevation_deg=20.0, profiles_per_task=1, analysis="stability",
              limit_samples=5, lengths_m=[3000.0, 9000.0])
    two = synthetic_climatology((20, 80))
    serial = run_ensemble(problem, two, **kw)
    dist = run_ensemble(problem, two, client=client, **kw)
    assert_same(dist, serial)


class _KillOnce(WorkerPlugin):
    """Kills its worker process when a task starts executing, once per marker file."""

    def __init__(self, marker: str):
        self.marker = marker

    def transition(self, key, start, finish, **kwargs):
        if finish == "executing":
            try:
                fd = os.open(self.marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                return
            os.close(fd)
            os._exit(1)


def test_lost_worker_is_retried(tmp_path, problem, client):
    """A worker dying mid-run: the scheduler runs its task again elsewhere."""
    clim = synthetic_climatology((15, 50, 85))
    kw = dict(mesh=8, min_elevation_deg=20.0, profiles_per_task=1)
    serial = run_ensemble(problem, clim, LENGTHS, **kw)
    marker = tmp_path / "killed"
    client.register_plugin(_KillOnce(str(marker)), name="kill-once")
    try:
        dist = run_ensemble(problem, clim, LENGTHS, client=client, **kw)
    finally:
        client.unregister_worker_plugin("kill-once")
    assert marker.exists()
    assert_same(dist, serial)
    client.wait_for_workers(2, timeout=60)


def test_chunks_resume_and_are_keyed_by_the_inputs(tmp_path, problem):
    clim = synthetic_climatology((10, 30, 50, 70, 90))
    kw = dict(mesh=8, min_elevation_deg=20.0, profiles_per_task=2, chunk_dir=tmp_path)
    full = run_ensemble(problem, clim, LENGTHS, **kw)
    (folder,) = [p for p in tmp_path.iterdir() if p.is_dir()]
    chunks = sorted(folder.glob("chunk_*.nc"))
    assert len(chunks) == 3 == full.attrs["n_tasks_computed"]
    chunks[1].unlink()                                   # as if interrupted
    again = run_ensemble(problem, clim, LENGTHS, **kw)
    assert (again.attrs["n_tasks_reused"], again.attrs["n_tasks_computed"]) == (2, 1)
    assert_same(again, full)
    changed = run_ensemble(problem, clim, LENGTHS, **{**kw, "min_elevation_deg": 25.0})
    assert changed.attrs["n_tasks_reused"] == 0          # another key, another folder
    assert len([p for p in tmp_path.iterdir() if p.is_dir()]) == 2
    # a chunk that cannot be read (cut short) is the run's own cache: replaced, also
    # under the command line's policy (existing files kept without --overwrite)
    chunks[0].write_bytes(chunks[0].read_bytes()[:100])
    with write_policy(overwrite=False):
        mended = run_ensemble(problem, clim, LENGTHS, **kw)
    assert (mended.attrs["n_tasks_reused"], mended.attrs["n_tasks_computed"]) == (2, 1)
    assert_same(mended, full)


def test_scheduler_without_workers_times_out(problem):
    with LocalCluster(n_workers=0, dashboard_address=":0", silence_logs=50) as cluster, \
            Client(cluster) as c:
        t0 = time.monotonic()
        with pytest.raises(InputError, match="has no worker after 1 s") as exc:
            run_ensemble(problem, WindProfileSet((calm(),)), LENGTHS, mesh=6, client=c,
                         worker_timeout_s=1.0)
        assert time.monotonic() - t0 < 30
        assert "\n" not in str(exc.value)


def test_all_cases_failed_exits_non_zero(problem, capsys):
    """Every case a solver error: a warning line naming the first, an error line, and
    exit status 1 from the command's report."""
    from tetherdyn.commands.ensemble import _report_failures  # noqa: PLC0415

    ds = run_ensemble(problem, WindProfileSet((calm_with_air(),)), LENGTHS, mesh=6,
                      lifts=[_LiftFailingAbove(S.buoyancy, 1000.0)])
    assert np.isnan(ds["p_reach"].values).all() and int(ds["p_reach_cases"].item()) == 0
    assert _report_failures(ds) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2
    assert err[0].startswith("tetherdyn: warning: 1 of 1 case(s) failed") and (
        "lift table ends" in err[0])
    assert err[1].startswith("tetherdyn: error: no case has a verdict")


# ---------------------------------------------------------------- command line
SCENARIO = """
[system]
preset = "table1"

[tether]
axial_stiffness_n = 5e7
working_load_n = 4.2e5

[deployment]
kind = "constant_rate"
rate_m_s = 1.0
initial_length_m = 3000.0
target_length_m = 9000.0

[ensemble]
profiles = "synthetic"
synthetic_percentiles = [10, 25, 50, 75, 90, 95]
analysis = "stability"
length_grid_m = [3000.0, 9000.0, 6000.0]
rates_m_s = [1.0]
target_altitudes_m = [4000.0, 6000.0]
min_elevation_deg = 20.0
elements = 6
limit_samples = 5
profiles_per_task = 1
"""


_MAIN = "import sys; from tetherdyn.cli import main; sys.exit(main())"


def _cli(*argv, cwd, **kw):
    return subprocess.Popen([sys.executable, "-c", _MAIN, *argv], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, **kw)


def test_cli_killed_mid_run_resumes(tmp_path, capsys):
    from tetherdyn.scenario import ensemble_inputs, load_scenario  # noqa: PLC0415

    path = tmp_path / "clim.toml"
    path.write_text(SCENARIO)
    sc = load_scenario(path)
    dated = ensemble_inputs(sc)["profiles"].to_dataset()     # the six synthetic ones
    dated["profile_time"] = ("profile", np.array(
        ["2024-01-01T00", "2024-01-01T12", "2024-02-01T00", "2024-02-01T12",
         "2024-03-01T00", "2024-03-01T12"], dtype="datetime64[s]"))
    dated.to_netcdf(tmp_path / "dated.nc")
    out = tmp_path / "out"
    chunk_root = out / "clim_ensemble_chunks"
    proc = _cli("ensemble", str(path), "--profiles", "dated.nc", "-o", str(out),
                "--workers", "1", "--keep-chunks", cwd=tmp_path)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if len(list(chunk_root.glob("*/chunk_*.nc"))) >= 2:
                break
            time.sleep(0.02)
        assert proc.poll() is None, proc.communicate()
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(30)
        # the worker processes notice their parent is gone and exit: none is left
        deadline = time.monotonic() + 60
        while _group(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert _group(proc.pid) == []
    finally:
        with _suppress():
            os.killpg(proc.pid, signal.SIGKILL)        # the worker processes too
    done = len(list(chunk_root.glob("*/chunk_*.nc")))
    assert 2 <= done < 6
    assert not (out / "clim_ensemble.nc").exists()
    again = _cli("ensemble", str(path), "--profiles", "dated.nc", "-o", str(out),
                 cwd=tmp_path)
    stdout, stderr = again.communicate(timeout=180)
    assert again.returncode == 0, stderr
    assert f"chunks: {6 - done} computed, {done} reused" in stdout
    for mo in (1, 2, 3):                                 # the per-month summary
        assert f"  month  {mo}: P(reach) 4 km" in stdout
    assert not chunk_root.exists()                      # removed once written
    ds = read_netcdf(out / "clim_ensemble.nc")
    assert ds.attrs["scenario_text"] == SCENARIO
    assert ds.attrs["synthetic"] == "true"
    uninterrupted = run_ensemble(**ensemble_inputs(sc, str(tmp_path / "dated.nc")))
    assert_same(ds, uninterrupted, (*CASE_VARS, "p_reach_month", "cause_count_month"))
    assert list(ds["month"].values) == [1, 2, 3]
    # the output rule: the same run again needs --overwrite (refused before computing)
    before = (out / "clim_ensemble.nc").stat().st_mtime_ns
    assert main(["ensemble", str(path), "--profiles", str(tmp_path / "dated.nc"), "-o",
                 str(out)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "exists; give --overwrite" in lines[0], lines
    assert (out / "clim_ensemble.nc").stat().st_mtime_ns == before


def _group(sid: int) -> list[str]:
    """The processes left in the session ``sid`` (started with start_new_session)."""
    ps = subprocess.run(["ps", "-o", "pid=,cmd=", "-s", str(sid)], capture_output=True,
                        text=True)
    return [line for line in ps.stdout.splitlines() if line.strip()]


class _suppress:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return exc[0] is not None and issubclass(exc[0], ProcessLookupError | PermissionError)


@pytest.mark.parametrize("bad, words", [
    ('rates_m_s = [-1.0]', "ensemble.rates_m_s"),
    ('analysis = "dynamics"', "ensemble.analysis"),
    ('length_grid_m = [5000.0, 1000.0, 500.0]', "ensemble.length_grid_m"),
    ('lengths_m = [1000.0]\nlength_grid_m = [1000.0, 5000.0, 500.0]', "only one of"),
    ('profiles = "no/such/file.nc"', "no such file or folder"),
    ('modes = 40', "ensemble.modes = 40 must lie in 1..18"),
    ('min_elevation_deg = nan', "ensemble.min_elevation_deg must be finite"),
    ('min_elevation_deg = 95.0', "ensemble.min_elevation_deg must lie in [0, 90)"),
    ('buoyancies_n = [5e5]\ninclude_scenario_lift = true\n[lift]\nmodel = "vented"',
     "need [lift] model"),
])
def test_cli_bad_input_is_one_line(tmp_path, capsys, bad, words):
    keys = {line.split("=")[0].strip() for line in bad.splitlines() if "=" in line}
    text = "\n".join(line for line in SCENARIO.splitlines()
                     if line.split("=")[0].strip() not in keys) + "\n" + bad + "\n"
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["ensemble", str(path), "-o", str(tmp_path / "o"), "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("tetherdyn: error:"), err
    assert words in err[0]
    assert not (tmp_path / "o").exists()


def test_cli_on_a_running_scheduler_and_overwrite(tmp_path, client, capsys):
    """--scheduler ADDRESS: the cluster of the test (the same code path as the local
    one); the files equal the serial run; --overwrite replaces them."""
    from tetherdyn.scenario import ensemble_inputs, load_scenario  # noqa: PLC0415

    path = tmp_path / "eq.toml"
    path.write_text(SCENARIO.replace('analysis = "stability"', 'analysis = "equilibrium"')
                    .replace("length_grid_m = [3000.0, 9000.0, 6000.0]",
                             "length_grid_m = [2000.0, 9000.0, 1000.0]"))
    argv = ["ensemble", str(path), "-o", str(tmp_path / "o"), "--scheduler",
            client.scheduler.address]
    assert main(argv) == 0
    stdout = capsys.readouterr().out
    assert f"the cluster at {client.scheduler.address}, 2 worker(s)" in stdout
    ds = read_netcdf(tmp_path / "o" / "eq_ensemble.nc")
    assert_same(ds, run_ensemble(**ensemble_inputs(load_scenario(path))))
    assert main([*argv, "-q"]) == 2
    assert "give --overwrite" in capsys.readouterr().err
    assert main([*argv, "-q", "--overwrite"]) == 0
    assert len(client.scheduler_info()["workers"]) == 2      # the cluster is left running


def test_cli_never_writes_its_profiles(tmp_path, capsys):
    """--profiles naming the file the run would write (or [ensemble] profiles naming
    it): refused before any computation, even with --overwrite; the file is kept."""
    path = tmp_path / "eq.toml"
    path.write_text(SCENARIO)
    out = tmp_path / "o"
    target = write_profiles(synthetic_climatology((20, 80)), out / "eq_ensemble.nc")
    before = target.read_bytes()
    assert main(["ensemble", str(path), "--profiles", str(target), "-o", str(out),
                 "--overwrite", "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "input" in err[0], err
    path.write_text(SCENARIO.replace('profiles = "synthetic"', 'profiles = "o/eq_ensemble.nc"'))
    assert main(["ensemble", str(path), "-o", str(out), "--overwrite", "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "input" in err[0], err
    assert target.read_bytes() == before


def test_work_budget_refuses_the_whole_ensemble_before_any_case(problem, climatology):
    """Over ``--max-work`` the run is refused up front with its estimate (profiles x
    lengths x elements static solves), not recorded as a failure of every case."""
    with limits.budget(max_work=10.0), pytest.raises(InputError, match="over the budget"):
        run_ensemble(problem, climatology, LENGTHS, mesh=10)
