"""Labelled datasets follow the xarray/CF conventions (results, eigen history, sweep).

Every dataset the public ``to_dataset`` functions write reopens with
``xarray.open_dataset``; its ``time`` dimension is indexed in seconds (``sel`` and
``plot`` work in seconds), the nondimensional time is the non-index coordinate ``tbar``
(``time_nondim`` for the eigen history), every variable and coordinate carries ``units``
and ``long_name``, and the global attributes carry ``Conventions``, ``history``, the
tetherdyn version and, when given, the scenario's text.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
import xarray as xr

import tetherdyn as td
from tetherdyn.results import CONVENTIONS, write_netcdf

SCENARIO = "# a test scenario\n[system]\npreset = \"table1\"\n"


@pytest.fixture(scope="module")
def tether():
    dep = td.constant_rate(td.table1(), 1.0, 120.0, initial_length_m=100.0)
    return td.Tether(dep, mesh=6)


@pytest.fixture(scope="module")
def datasets(tether):
    """name -> (dataset, its time dimensions indexed in seconds)."""
    y0, v0 = td.initial.mode(tether, tip_amplitude_m=0.01)
    sol = td.simulate(tether, y0, v0)
    hist = td.eigenvalues(tether, np.linspace(*tether.horizon_s, 7), 2)
    sweep = td.frequency_sweep(tether, [0.2, 0.3], amplitude_m_s=0.5, modes=2,
                               eigen_points=5)
    return {
        "solution": (td.to_dataset(sol, scenario_text=SCENARIO), ("time",)),
        "solution_cases": (td.to_dataset(sweep.solution), ("time",)),
        "eigen_history": (hist.to_dataset(scenario_text=SCENARIO), ("time",)),
        "sweep": (sweep.to_dataset(scenario_text=SCENARIO), ("time", "eigen_time")),
    }


NAMES = ["solution", "solution_cases", "eigen_history", "sweep"]


@pytest.mark.parametrize("name", NAMES)
def test_reopens_with_cf_attributes(datasets, name, tmp_path):
    ds, _ = datasets[name]
    path = write_netcdf(ds, tmp_path / f"{name}.nc")
    with xr.open_dataset(path) as back:
        assert back.attrs["Conventions"] == CONVENTIONS == "CF-1.10"
        assert back.attrs["tetherdyn_version"] == td.__version__
        assert f"tetherdyn {td.__version__}" in back.attrs["history"]
        assert back.attrs["title"].startswith("tetherdyn")
        if name != "solution_cases":
            assert back.attrs["scenario_text"] == SCENARIO
        else:
            assert "scenario_text" not in back.attrs
        assert set(back.data_vars) == set(ds.data_vars)
        assert set(back.coords) == set(ds.coords)
        # time stays seconds as floats (units "s" are not decoded to timedeltas)
        assert back["time"].dtype.kind == "f"
        np.testing.assert_array_equal(back["time"].values, ds["time"].values)


@pytest.mark.parametrize("name", NAMES)
def test_every_variable_and_coordinate_has_units_and_long_name(datasets, name, tmp_path):
    ds, _ = datasets[name]
    with xr.open_dataset(write_netcdf(ds, tmp_path / f"{name}.nc")) as back:
        for d in (ds, back):
            for var in d.variables:
                attrs = d[var].attrs
                assert attrs.get("units") is not None, f"{name}: {var} has no units"
                assert attrs.get("long_name"), f"{name}: {var} has no long_name"


@pytest.mark.parametrize("name", NAMES)
def test_time_is_indexed_in_seconds(datasets, name):
    ds, dims = datasets[name]
    for dim in dims:
        assert dim in ds.indexes
        assert ds[dim].attrs["units"] == "s"
        np.testing.assert_array_equal(ds[dim].values, ds[f"{dim}_s"].values)
        t = ds[dim].values
        target = 0.5 * (t[0] + t[-1]) + 1e-3
        picked = ds.sel({dim: target}, method="nearest")
        assert float(picked[dim]) == t[np.argmin(np.abs(t - target))]
    nondim = "time_nondim" if name == "eigen_history" else "tbar"
    assert nondim in ds.coords and nondim not in ds.indexes
    assert ds[nondim].dims == ("time",)


@pytest.mark.parametrize("name", NAMES)
def test_plots_against_seconds(datasets, name):
    ds, dims = datasets[name]
    try:
        for var in ds.data_vars:
            da = ds[var]
            if da.dtype.kind not in "f" or not set(da.dims) & set(dims):
                continue
            dim = next(d for d in da.dims if d in dims)
            axes = [plt.figure().gca()]
            da.isel({d: 0 for d in da.dims if d != dim}).plot(ax=axes[0])   # a line
            if da.ndim == 2:                                                # a surface
                axes.append(plt.figure().gca())
                da.plot(ax=axes[1], x=dim)
            for ax in axes:
                label = ax.get_xlabel()
                assert label.endswith("[s]"), f"{name}: {var}: x label {label!r}"
            plt.close("all")
    finally:
        plt.close("all")


def test_history_is_prepended_to_a_given_one(tether):
    y0, v0 = td.initial.mode(tether, tip_amplitude_m=0.01)
    sol = td.simulate(tether, y0, v0, t_span_s=(0.0, 5.0))
    ds = td.to_dataset(sol, attrs={"history": "earlier step"})
    lines = ds.attrs["history"].split("\n")
    assert len(lines) == 2 and "tetherdyn" in lines[0] and lines[1] == "earlier step"
