"""Wind profile sets and ensembles over them: NetCDF round trip, per-profile failures,
Dask equals serial."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from tetherdyn import table1
from tetherdyn.atmosphere import ConstantAtmosphere
from tetherdyn.ensemble import CAUSES, run_ensemble
from tetherdyn.profiles import (
    WindProfile,
    WindProfileSet,
    read_profiles_netcdf,
    read_soundings,
    synthetic_climatology,
    write_profiles,
)
from tetherdyn.statics import StaticsProblem

S = table1()
LENGTHS = np.linspace(2000.0, 11000.0, 5)


@pytest.fixture(scope="module")
def problem():
    return StaticsProblem.from_system(S, axial_stiffness_n=5e7, working_load_n=4.2e5)


@pytest.fixture(scope="module")
def climatology():
    return synthetic_climatology((10, 50, 90))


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
    assert back.names == ["time_0", "time_1", "time_2"]
    atm = back[0].atmosphere(ConstantAtmosphere())
    assert atm.density(5000.0) == pytest.approx(1.1)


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
                      target_altitude_m=12000.0, profiles_per_task=2)
    inv = CAUSES.index("invalid_profile")
    assert list(ds["valid"].values) == [1, 0, 0, 1]
    for name in ("with_nan", "holey"):
        assert (ds["limit"].sel(profile=name) == inv).all()
        assert all(f"'{name}'" in r for r in ds["reason"].sel(profile=name).values)
    assert "NaN" in str(ds["status"].sel(profile="with_nan").values)
    for name in (climatology.names[0], "good"):
        assert np.isfinite(ds["altitude_m"].sel(profile=name).values[0])
        assert np.isfinite(ds["max_altitude_m"].sel(profile=name))
    assert int(ds["cause_count"].sum()) == 2
    assert ds["p_reach"].values[0] == 1.0
    assert np.all(np.diff(ds["p_reach"].values) <= 0)


@pytest.mark.skipif(importlib.util.find_spec("distributed") is None,
                    reason="dask.distributed is not installed")
def test_dask_equals_serial(problem, climatology):
    from dask.distributed import Client, LocalCluster  # noqa: PLC0415 - optional

    clim = synthetic_climatology((5, 25, 50, 75, 95))
    kw = dict(mesh=8, min_elevation_deg=20.0, profiles_per_task=2)
    serial = run_ensemble(problem, clim, LENGTHS, **kw)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        dist = run_ensemble(problem, clim, LENGTHS, client=client, **kw)
    for name in ("altitude_m", "winch_tension_n", "max_tension_n", "max_altitude_m"):
        np.testing.assert_allclose(dist[name].values, serial[name].values, rtol=1e-12,
                                   atol=0)
    np.testing.assert_array_equal(dist["limit"].values, serial["limit"].values)
    np.testing.assert_array_equal(dist["reason"].values, serial["reason"].values)
