"""Labelled results: SI conversions, NetCDF/CSV round trips, atomic writes, figures."""

from __future__ import annotations

import io

import numpy as np
import pytest
import xarray as xr

from tetherdyn import constant_rate, discretize, table1
from tetherdyn.errors import InputError
from tetherdyn.integrate import Solution
from tetherdyn.model import Tether
from tetherdyn.plots import new_figure, plot_simulation, save_figure
from tetherdyn.progress import progress_bar
from tetherdyn.results import (
    atomic_path,
    netcdf_attrs,
    read_netcdf,
    summary,
    to_dataset,
    write_csv,
    write_netcdf,
)
from tetherdyn.tables import read_columns

L0 = 2.0          # reference length [m], not 1 so that length scalings are exercised
RATE = 1.5        # m/s
START = 40.0      # initial length [m]
DURATION = 20.0   # s


def make_solution(k: int = 1, nt: int = 41, n: int = 6) -> Solution:
    """A solution with known analytic content (not from an integrator)."""
    s = table1(L0)
    dep = constant_rate(s, RATE, DURATION, initial_length_m=START)
    disc = discretize(n)
    t = np.linspace(*dep.horizon_nondim, nt)
    z = disc.mesh.free_nodes
    amp = 1e-3 * (1.0 + np.arange(k))
    q = np.sin(np.pi * z / 2)[None, :, None] * np.cos(1e-3 * t)[:, None, None] * amp
    v = -1e-3 * np.sin(np.pi * z / 2)[None, :, None] * np.sin(1e-3 * t)[:, None, None] * amp
    kin = np.outer(np.sin(1e-3 * t) ** 2, amp**2)
    pot = np.outer(np.cos(1e-3 * t) ** 2, amp**2)
    return Solution(tether=Tether(dep, disc), t_nondim=t, q_nondim=q, v_nondim=v,
                    kinetic_nondim=kin, potential_nondim=pot, status=0,
                    message="reached the end of the horizon", nsteps=nt - 1, method="test")


def test_si_conversions_against_closed_form():
    sol = make_solution()
    ds = to_dataset(sol)
    s = sol.deployment.system
    t_s = ds["time_s"].values
    assert np.allclose(t_s, np.linspace(0.0, DURATION, t_s.size), rtol=1e-12, atol=1e-12)
    L = START + RATE * t_s
    assert np.allclose(ds["length_m"].values, L, rtol=1e-12)
    assert np.allclose(ds["rate_m_s"].values, RATE, rtol=1e-12)
    assert np.allclose(ds["acceleration_m_s2"].values, 0.0, atol=1e-12)
    assert np.allclose(ds["height_m"].values, L[:, None] * sol.disc.mesh.free_nodes[None, :])
    assert np.allclose(ds["deflection_m"].values, L0 * sol.q_nondim[..., 0], rtol=1e-14)
    assert np.allclose(ds["tip_deflection_m"].values, L0 * sol.q_nondim[:, -1, 0], rtol=1e-14)
    # velocity: d(y)/dt = L0 d(eta)/dtbar / (L0 / c) = c d(eta)/dtbar
    assert np.allclose(ds["velocity_m_s"].values, s.wave_speed * sol.v_nondim[..., 0],
                       rtol=1e-14)
    F = s.net_lift
    assert np.allclose(ds["total_energy_j"].values,
                       F * L0 * (sol.kinetic_nondim + sol.potential_nondim)[:, 0], rtol=1e-14)
    assert ds["deflection_m"].attrs["units"] == "m"
    assert ds["total_energy_j"].attrs["units"] == "J"
    assert all("long_name" in ds[v].attrs for v in ds.variables)
    assert ds.attrs["system.reference_length"] == L0
    assert ds.attrs["deployment_kind"] == "constant_rate"
    assert ds.attrs["status"] == 0 and ds.attrs["elements"] == 6
    assert "case" not in ds.dims


def test_other_system_is_refused():
    sol = make_solution()
    assert to_dataset(sol, system=table1(L0)).attrs["system.reference_length"] == L0
    with pytest.raises(InputError, match="system differs"):
        to_dataset(sol, system=table1(1.0))


def test_case_dimension():
    ds = to_dataset(make_solution(k=3))
    assert ds["deflection"].dims == ("time", "node", "case")
    assert ds["tip_deflection_m"].dims == ("time", "case")
    assert ds["length_m"].dims == ("time",)
    tip0 = ds["tip_deflection"].isel(time=0).values
    assert np.allclose(tip0, 1e-3 * np.array([1.0, 2.0, 3.0]), rtol=1e-14)


def test_netcdf_round_trip(tmp_path):
    for k in (1, 2):
        ds = to_dataset(make_solution(k=k), attrs={"note": "round trip", "flag": True,
                                                   "values": (1.0, 2.0), "skip": None})
        p = write_netcdf(ds, tmp_path / f"r{k}.nc")
        back = read_netcdf(p)
        xr.testing.assert_identical(back, ds)
        assert back.attrs["flag"] == 1 and "skip" not in back.attrs
        assert np.array_equal(back.attrs["values"], [1.0, 2.0])


def test_csv_round_trip(tmp_path):
    ds = to_dataset(make_solution(k=2))
    p = write_csv(ds, tmp_path / "r.csv")
    t, L, tip1 = read_columns(p, ("time_s", "length_m", "tip_deflection_m_case1"))
    assert np.array_equal(t, ds["time_s"].values)
    assert np.array_equal(L, ds["length_m"].values)
    assert np.array_equal(tip1, ds["tip_deflection_m"].sel(case=1).values)
    head = p.read_text().splitlines()
    assert "# deployment_kind = constant_rate" in head
    assert any(line.startswith("# units:") and "length_m=[m]" in line for line in head)


@pytest.mark.parametrize("writer", [write_netcdf, write_csv])
def test_atomic_write_leaves_no_partial_file(tmp_path, writer, monkeypatch):
    ds = to_dataset(make_solution())
    good = tmp_path / "out.dat"
    writer(ds, good)
    before = good.read_bytes()

    def boom(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", boom)
    monkeypatch.setattr(np, "column_stack", boom)
    with pytest.raises(RuntimeError):
        writer(ds, good)
    assert good.read_bytes() == before            # old file intact
    with pytest.raises(RuntimeError):
        writer(ds, tmp_path / "new.dat")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.dat"]  # no temp files


def test_atomic_path_interrupt(tmp_path):
    with pytest.raises(KeyboardInterrupt), atomic_path(tmp_path / "x.txt") as tmp:
        tmp.write_text("half")
        raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


def test_netcdf_attrs_types():
    out = netcdf_attrs({"a": True, "b": None, "c": {"d": 1.5}, "e": [1, 2], "f": object})
    assert out["a"] == 1 and "b" not in out and out["c.d"] == 1.5
    assert out["e"].dtype == np.int64 and isinstance(out["f"], str)


def test_summary_and_figure(tmp_path):
    ds = to_dataset(make_solution())
    text = summary(ds, wall_time=1.25)
    assert f"final length {START + RATE * DURATION:.6g} m" in text
    assert f"max tip deflection:  {L0 * 1e-3:.6g} m" in text
    assert "wall time" in text and "status:              ok" in text
    p = save_figure(plot_simulation(ds), tmp_path / "f.png")
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    fig, axes = new_figure(nrows=1, ncols=2)
    assert len(axes) == 2
    save_figure(fig, tmp_path / "g.svg")
    assert b"<svg" in (tmp_path / "g.svg").read_bytes()[:500]


def test_progress_bar_only_on_terminals():
    with progress_bar(stream=io.StringIO()) as cb:
        assert cb is None

    class Tty(io.StringIO):
        def isatty(self):
            return True

    tty = Tty()
    with progress_bar(stream=tty, quiet=True) as cb:
        assert cb is None
    with progress_bar(stream=tty, delay=0.0, description="run") as cb:
        for f in np.linspace(0, 1, 11):
            cb(0.0, f)
    assert "run" in tty.getvalue() and "%|" in tty.getvalue()


@pytest.mark.parametrize("call", [
    lambda ds: to_dataset(make_solution(), sytem=None),
    lambda ds: write_netcdf(ds, "x.nc", mode="w"),
    lambda ds: write_csv(ds, "x.csv", columns=None),
    lambda ds: read_netcdf("x.nc", engine="netcdf4"),
    lambda ds: summary(ds, walltime=1.0),
    lambda ds: netcdf_attrs({}, prefx=""),
    lambda ds: plot_simulation(ds, titel="x"),
    lambda ds: save_figure(None, "x.png", dp=10),
    lambda ds: new_figure(rows=2),
    lambda ds: progress_bar(quite=True).__enter__(),
])
def test_public_functions_reject_unknown_keywords(call):
    ds = to_dataset(make_solution(nt=3, n=2))
    with pytest.raises(TypeError):
        call(ds)

