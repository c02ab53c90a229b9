"""Labelled datasets follow the xarray/CF conventions (results, eigen history, sweep,
operating envelope, static equilibrium, forced response, the data of ``reproduce``).

Every dataset the public ``to_dataset`` functions write reopens with
``xarray.open_dataset``; its ``time`` dimension is indexed in seconds (``sel`` and
``plot`` work in seconds), the nondimensional time is the non-index coordinate ``tbar``
(``time_nondim`` for the eigen history), every variable and coordinate carries ``units``
and ``long_name``, and the global attributes carry ``Conventions``, ``history``, the
tetherdyn version and, when given, the scenario's text.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
import xarray as xr

import tetherdyn as td
from tetherdyn.cli import main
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


# ------------------------------------------- the other writers: one round trip each
def _round_trip(ds, path, *, scenario_text: str | None):
    """Write, reopen with ``xarray.open_dataset``; check the CF attributes, ``units``
    and ``long_name`` on every variable and coordinate, and that ``ds[var].plot()``
    labels its axes ``long_name [units]`` (a line, or a colour map for 2-D)."""
    write_netcdf(ds, path)
    with xr.open_dataset(path) as back:
        _check_reopened(back, path.name, scenario_text=scenario_text)


def _check_reopened(back, name: str, *, scenario_text: str | None):
    assert back.attrs["Conventions"] == CONVENTIONS, name
    assert f"tetherdyn {td.__version__}" in back.attrs["history"], name
    assert back.attrs["tetherdyn_version"] == td.__version__, name
    if scenario_text is not None:
        assert back.attrs["scenario_text"] == scenario_text, name
    for var in back.variables:
        attrs = back[var].attrs
        # a decoded date keeps its CF units in the encoding
        units = attrs.get("units", back[var].encoding.get("units")
                          if back[var].dtype.kind == "M" else None)
        assert units is not None, f"{name}: {var} has no units"
        assert attrs.get("long_name"), f"{name}: {var} has no long_name"
    plotted = 0
    try:
        for var in back.data_vars:
            da = back[var]
            if da.dtype.kind != "f" or da.size < 2 or not np.isfinite(da.values).any():
                continue
            da = da.isel({d: 0 for d in da.dims[2:]})
            if da.size < 2:                  # one value (one lift and rate): no line
                continue
            ax = plt.figure().gca()
            da.plot(ax=ax)
            # xarray wraps a long label over lines: compare with the spaces joined
            labels = [" ".join(ax.get_xlabel().split()), " ".join(ax.get_ylabel().split())]
            for label in labels:
                assert label.endswith("]") and "[" in label, f"{name}: {var}: {labels}"
            assert f"[{da.attrs['units']}]" in " ".join(labels + [
                ax.figure.axes[-1].get_ylabel()]).replace("\n", " "), \
                f"{name}: {var}: {labels}"
            plt.close("all")
            plotted += 1
    finally:
        plt.close("all")
    assert plotted, f"{name}: nothing to plot"


def test_operating_envelope_round_trip(tmp_path):
    from tetherdyn.operating import operating_envelope  # noqa: PLC0415
    from tetherdyn.statics import StaticsProblem  # noqa: PLC0415
    p = StaticsProblem.from_system(td.table1(), axial_stiffness_n=5e7)
    ds = operating_envelope(p, [0.0, 10.0], [2000.0, 4000.0], mesh=6,
                            scenario_text=SCENARIO)
    _round_trip(ds, tmp_path / "envelope.nc", scenario_text=SCENARIO)


def test_equilibrium_round_trip(tmp_path):
    from tetherdyn.statics import StaticsProblem, solve_equilibrium  # noqa: PLC0415
    from tetherdyn.tethermodel import HorizontalWind  # noqa: PLC0415
    p = StaticsProblem.from_system(td.table1(), axial_stiffness_n=5e7,
                                   wind=HorizontalWind.uniform(10.0))
    ds = solve_equilibrium(p, 3000.0, mesh=6).to_dataset(scenario_text=SCENARIO)
    _round_trip(ds, tmp_path / "equilibrium.nc", scenario_text=SCENARIO)


def test_forced_response_carries_the_scenario_text(tmp_path):
    from tetherdyn.scenario import forced_response, load_scenario  # noqa: PLC0415
    sc = load_scenario("fig13_steady_wind").updated({"integrator": {"rtol": 1e-4}})
    ds = forced_response(sc, mesh=4).to_dataset()
    text = Path(str(sc.source)).read_text(encoding="utf-8")
    _round_trip(ds, tmp_path / "forced.nc", scenario_text=text)


# Every figure of the paper (figs 2 and 10 are also checked in test_reproduce).
REPRODUCED = tuple(range(2, 18))


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    from tetherdyn.reproduce import reproduce  # noqa: PLC0415
    out = tmp_path_factory.mktemp("reproduce")
    records = reproduce(REPRODUCED, out_dir=out, jobs=1, mesh=4, reduced=True,
                        progress=False)
    assert [r.status for r in records] == ["ok"] * len(REPRODUCED), records
    return out, records


def test_reproduce_data_files_round_trip(reproduced):
    from tetherdyn.reproduce import FIGURES, SCENARIO_DIR  # noqa: PLC0415
    out, records = reproduced
    for rec in records:
        text = "\n".join(f"# {name}\n{(SCENARIO_DIR / name).read_text()}"
                         for name in rec.scenarios)
        assert rec.data[0] == f"fig{rec.number}.nc"
        for name in rec.data:
            with xr.open_dataset(out / name) as back:
                if name == f"fig{rec.number}.nc":
                    _check_reopened(back, name, scenario_text=text)
                    assert back.attrs["title"].startswith(f"tetherdyn reproduce: paper Fig. "
                                                          f"{rec.number}")
                    assert list(back["panel"].values) == list(FIGURES[rec.number].panels)
                else:       # the figure's own results
                    _check_reopened(back, name, scenario_text=None)
                    assert "scenario_text" in back.attrs, name


def test_reproduce_data_is_tidy(reproduced):
    """Named dimensions with their coordinate (no ``a0_l0_x`` dumps): each curve is a
    variable on the abscissa it was plotted against, and the values are those plotted."""
    out, _ = reproduced
    with xr.open_dataset(out / "fig8.nc") as ds:
        for var in ds.data_vars:
            assert not var.startswith("a0_") and ds[var].ndim <= 2, var
            for dim in ds[var].dims:
                assert dim in ds.coords, f"{var}: dimension {dim} has no coordinate"
        # Fig. 8 (a): the energies against tbar, one variable named after the ordinate
        # with the legend entries on its curve dimension; E = E_K + E_P
        var = next(v for v in ds.data_vars if ds[v].attrs.get("panel") == "a"
                   and ds[v].ndim == 2)
        dim, tbar = ds[var].dims
        assert tbar == "tbar_a" and ds[var].attrs["ordinate"] == var
        labels = list(ds[f"{dim}_label"].values)
        assert labels == ["total E", "kinetic E_K", "potential E_P"], labels
        total, kin, pot = (ds[var].isel({dim: k}) for k in range(3))
        np.testing.assert_allclose(total, kin + pot, rtol=1e-12, atol=1e-15)
        assert ds["tbar_a"].attrs["units"] == "1" and "t c / L0" in ds["tbar_a"].attrs[
            "long_name"]
    with xr.open_dataset(out / "fig9.nc") as ds:
        # the real and imaginary parts of each mode on one mode dimension (the
        # imaginary-part curves carry no legend entry of their own)
        for p in "abcd":
            re, im = ds[f"re_lambda_nondim_{p}"], ds[f"im_lambda_nondim_{p}"]
            assert re.dims == im.dims == (f"mode_{p}", f"tbar_{p}")
            assert list(ds[f"mode_{p}"].values) == [1, 2, 3]
            assert list(ds[f"mode_{p}_label"].values) == ["mode 1", "mode 2", "mode 3"]
            # the modes are ordered by frequency (the tracked eigenvalues)
            ok = np.isfinite(im.values).all(axis=0)
            assert np.all(np.diff(im.values[:, ok], axis=0) > 0)
    with xr.open_dataset(out / "fig10.nc") as ds, \
            xr.open_dataset(out / "fig10_results.nc") as res:
        # one curve dimension for the four buoyancies x (FE, continuum), not one
        # abscissa per line; the SI rate shared by every curve is one dimension
        assert set(ds.dims) == {"curve", "point", "rate_m_s", "panel"}, dict(ds.sizes)
        assert list(ds["case"].values) == ["FE", "continuum"] * len(res["buoyancy"])
        assert ds["f_b"].attrs["units"] == "kN"
        np.testing.assert_allclose(ds["f_b"].values[::2], res["buoyancy"].values / 1e3)
        np.testing.assert_allclose(ds["rate_m_s"].values, res["rate"].values)
        h = ds["maximum_safe_elevation_km"]
        assert h.dims == ("curve", "rate_m_s") and h.attrs["xlabel"] == "rate [m/s]"
        for k, fb in enumerate(res["buoyancy"].values):
            np.testing.assert_allclose(h.isel(curve=2 * k + 1).values,
                                       res["continuum_elevation"].sel(buoyancy=fb) / 1e3)
            np.testing.assert_allclose(h.isel(curve=2 * k).values,
                                       res["fe_elevation"].sel(buoyancy=fb) / 1e3)
        # t*(v) plotted with v upwards: the critical time on the rate dimension
        t = ds["critical_time_t_h"]
        assert t.dims == ("curve", "rate_m_s") and t.attrs["ordinate"] == "rate_m_s"
        np.testing.assert_allclose(t.isel(curve=1).values * 3600.0,
                                   res["continuum_critical_time"].isel(buoyancy=0))
    with xr.open_dataset(out / "fig15.nc") as ds:
        surface = [v for v in ds.data_vars if ds[v].ndim == 2     # not stacked curves
                   and not any(f"{d}_label" in ds.coords for d in ds[v].dims)]
        assert len(surface) == 1
        da = ds[surface[0]]
        assert da.attrs["units"] == "m" and ds[da.dims[1]].attrs["units"] == "s"
        # the colour map's time axis is the sweep's output times (seconds)
        with xr.open_dataset(out / "fig15_results.nc") as res:
            np.testing.assert_allclose(ds[da.dims[1]].values, res["time"].values)


# -------------------------------------- every dataset a command writes: one round trip
SWEEP = """
[system]
preset = "table1"
[deployment]
kind = "constant_rate"
rate_nondim = 0.0025
duration_nondim = 2000.0
[mesh]
elements = 4
[initial]
kind = "rest"
[wind]
gust_amplitude_nondim = 0.1
model = "paper"
[sweep]
frequencies_nondim = [0.002, 0.03]
frequency_count = 3
modes = 2
eigen_points = 6
[integrator]
rtol = 1e-4
"""

ENSEMBLE = """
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
synthetic_percentiles = [25, 50, 75]
analysis = "equilibrium"
length_grid_m = [3000.0, 9000.0, 3000.0]
rates_m_s = [1.0]
target_altitudes_m = [4000.0, 6000.0]
min_elevation_deg = 20.0
elements = 6
profiles_per_task = 3
"""

# command -> (argv, the datasets it writes); {dir} is the test's folder
COMMANDS = {
    "simulate": (["simulate", "demo", "--set", "mesh.elements=4", "--set",
                  "deployment.target_length_m=1500"], ["demo.nc"]),
    "simulate-nonlinear": (["simulate", "nonlinear_ascent", "--no-animation"],
                           ["results.nc"]),
    "stability": (["stability", "fig11b_descent_vt1e-3", "--mesh", "4", "--instants", "8"],
                  ["fig11b_descent_vt1e-3_eigenvalues.nc"]),
    "sweep": (["sweep", "{dir}/gust.toml"], ["gust_sweep.nc"]),
    "chart": (["chart", "--elements", "6", "--rates", "12"], ["chart.nc"]),
    "wind-chart": (["chart", "nonlinear_ascent", "--wind-speed", "0", "10", "--rates", "2"],
                   ["wind_chart.nc"]),
    "case-study": (["case-study", "1", "--mesh", "4", "--eigen-points", "12"],
                   ["case_study_1.nc", "case_study_1_statics.nc",
                    "case_study_1_nonlinear.nc"]),
    "envelope": (["envelope", "table1_in_wind", "--mesh", "6", "--wind-speeds", "0", "10",
                  "--lengths", "1km:5km:2km"], ["table1_in_wind_envelope.nc"]),
    "equilibrium": (["equilibrium", "--length", "5km", "--wind-speed", "10", "--mesh", "8"],
                    None),
    "ensemble": (["ensemble", "{dir}/clim.toml", "--workers", "1"], ["clim_ensemble.nc"]),
}


@pytest.mark.parametrize("name", list(COMMANDS))
def test_every_dataset_a_command_writes_round_trips(name, tmp_path, capsys):
    """Run the command on a small case; every NetCDF file it writes reopens with units
    and long_name on every variable and coordinate, and plots with labelled axes."""
    (tmp_path / "gust.toml").write_text(SWEEP)
    (tmp_path / "clim.toml").write_text(ENSEMBLE)
    argv, expected = COMMANDS[name]
    out = tmp_path / "out"
    code = main([*(a.format(dir=tmp_path) for a in argv), "-o", str(out), "-q"])
    assert code == 0, capsys.readouterr().err
    written = sorted(p.name for p in out.rglob("*.nc"))
    assert written, f"{name}: no dataset written"
    if expected is not None:
        assert set(expected) <= set(written), written
    for file in written:
        with xr.open_dataset(out / file) as back:
            _check_reopened(back, file, scenario_text=None)
