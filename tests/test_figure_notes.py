"""What the figures say beyond their curves: the red note of a run that left the
linear model's small-angle range (simulate, its shape figure, the gust sweep), and the
instants of the tether-shape figure (``simulate --shape-times``)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
import xarray as xr
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure

import tetherdyn.scenario as scenario_module
from tetherdyn.cli import main
from tetherdyn.errors import InputError
from tetherdyn.plots import deflection_shapes_figure, shape_instants, small_angle_note


def _notes(fig: Figure) -> list[str]:
    """The red texts drawn inside the axes of ``fig`` (lines joined)."""
    return [" ".join(t.get_text().split()) for ax in fig.axes for t in ax.texts
            if t.get_visible() and to_rgba(t.get_color()) == to_rgba("red")]


@pytest.fixture
def saved(monkeypatch):
    """file path -> figure, for every figure a command saves (not rendered; the
    temporary file ``.NAME.XXXX.tmp`` of an atomic write counts as ``NAME``)."""
    figs: dict[str, Figure] = {}

    def record(fig, fname, *args, **kwargs):
        path = Path(str(fname))
        name = path.name[1:].split(".")
        figs[str(path.with_name(".".join(name[:2])))] = fig

    monkeypatch.setattr(Figure, "savefig", record)
    return figs


def _straight(angle_deg: float, n: int = 4, length_m: float = 1000.0) -> xr.Dataset:
    """A straight tether inclined at ``angle_deg`` from the vertical at two instants."""
    s = np.arange(1, n + 1) / n * length_m
    z = np.tile(s * np.cos(np.radians(angle_deg)), (2, 1))
    y = np.tile(s * np.sin(np.radians(angle_deg)), (2, 1))
    return xr.Dataset({"deflection_m": (("time", "node"), y),
                       "height_m": (("time", "node"), z),
                       "length_m": ("time", [length_m, length_m])},
                      coords={"time": [0.0, 10.0]})


def test_note_of_a_straight_tether_gives_its_angle():
    """Closed form: a straight tether at theta from the vertical has slope tan(theta)
    in every element; beyond the 5 deg default the note gives theta, within it none."""
    assert small_angle_note(_straight(4.0)) is None
    note = small_angle_note(_straight(12.0))
    assert note is not None and "12 deg > 5 deg" in note
    fig = deflection_shapes_figure(_straight(12.0))
    assert _notes(fig) == [note]
    assert _notes(deflection_shapes_figure(_straight(4.0))) == []


WIND = ["simulate", "fig13_steady_wind", "--set", "mesh.elements=6", "--set",
        "integrator.rtol=1e-4", "--plot", "-q"]


def test_simulate_in_wind_draws_the_small_angle_note(tmp_path, saved):
    """Fig. 13's ascent in steady wind peaks near 0.7 deg: with the limit at 0.5 deg
    both figures carry the note (its numbers the run's own check); at 5 deg neither."""
    assert main([*WIND, "--set", "wind.inclination_limit_deg=0.5",
                 "-o", str(tmp_path / "low")]) == 0
    ds = xr.open_dataset(tmp_path / "low" / "results.nc")
    peak = float(ds.attrs["inclination_peak_deg"])
    assert 0.5 < peak < 5.0 and ds.attrs["inclination_warning"]
    # the peak is the steepest element of the shapes written (roller at the origin)
    z = np.pad(ds["height_m"].transpose("time", "node").values, ((0, 0), (1, 0)))
    y = np.pad(ds["deflection_m"].transpose("time", "node").values, ((0, 0), (1, 0)))
    slope = np.degrees(np.arctan(np.abs(np.diff(y, axis=1) / np.diff(z, axis=1))))
    np.testing.assert_allclose(np.nanmax(slope), peak, rtol=1e-6)
    ds.close()
    want = f"inclination up to {peak:.3g} deg > 0.5 deg"
    for name in ("results.png", "results_shapes.png"):
        fig = saved[str(tmp_path / "low" / name)]
        assert len(_notes(fig)) == 1 and want in _notes(fig)[0], (name, _notes(fig))
    saved.clear()
    assert main([*WIND, "-o", str(tmp_path / "default")]) == 0
    assert saved and all(_notes(fig) == [] for fig in saved.values())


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
gust_amplitude_nondim = {amplitude}
model = "paper"
[sweep]
frequencies_nondim = [0.002, 0.03]
frequency_count = 3
modes = 2
eigen_points = 6
[integrator]
rtol = 1e-4
"""


def test_sweep_draws_the_printed_warning(tmp_path, saved, capsys):
    """The sweep prints a warning when a gust frequency drives the tether beyond the
    small-angle limit; its figure carries it too, with the counts of the dataset."""
    path = tmp_path / "gust.toml"
    path.write_text(SWEEP.format(amplitude=0.1))
    assert main(["sweep", str(path), "-o", str(tmp_path / "o")]) == 0
    assert "small-angle limit" in capsys.readouterr().out
    ds = xr.open_dataset(tmp_path / "o" / "gust_sweep.nc")
    peaks = [v for v in ds.data_vars if "inclination" in v and "frequency" in ds[v].dims]
    assert peaks, list(ds.data_vars)
    p, limit = ds[peaks[0]].values, float(ds.attrs["inclination_limit_deg"])
    ds.close()
    fig = saved[str(tmp_path / "o" / "gust_sweep.png")]
    assert _notes(fig) == [f"beyond the small-angle limit {limit:g} deg at "
                           f"{int(np.sum(p > limit))} of {p.size} gust frequencies "
                           f"(up to {float(np.max(p)):.3g} deg)"]
    # a gust 1000 times weaker: the linear response scales with it, no warning
    path.write_text(SWEEP.format(amplitude=1e-4))
    saved.clear()
    assert main(["sweep", str(path), "-o", str(tmp_path / "weak")]) == 0
    assert "small-angle" not in capsys.readouterr().out
    assert _notes(saved[str(tmp_path / "weak" / "gust_sweep.png")]) == []
    # the linear model: the slopes tan(inclination) scale with the gust amplitude (to
    # the runs' tolerance rtol = 1e-4; the strong run is far outside small angles)
    weak = xr.open_dataset(tmp_path / "weak" / "gust_sweep.nc")
    q = weak[peaks[0]].values
    weak.close()
    np.testing.assert_allclose(np.tan(np.radians(p)), 1e3 * np.tan(np.radians(q)),
                               rtol=1e-4)
    assert np.max(q) < limit < np.max(p)


# ------------------------------------------------------------ the shape instants
def test_shape_instants_pick_the_nearest_output_times():
    t = np.array([0.0, 100.0, 200.0, 300.0, 400.0])
    assert list(shape_instants(t)) == [0, 1, 2, 3, 4]
    assert list(shape_instants(t, instants=3)) == [0, 2, 4]
    assert list(shape_instants(t, times_s=[390.0, 0.0, 140.0, 160.0])) == [0, 1, 2, 4]
    for bad in ({"times_s": [401.0]}, {"times_s": []}, {"instants": 0},
                {"times_s": [float("nan")]}):
        with pytest.raises(InputError):
            shape_instants(t, **bad)


SIM = ["simulate", "demo", "--set", "mesh.elements=4", "--set",
       "deployment.target_length_m=1500", "-q"]


def test_simulate_shape_times_option(tmp_path, saved):
    """--shape-times 0,600,1200: the shapes drawn are the run's written deflections at
    the output times nearest 0, 600 and 1200 s; --shape-times 3: first, middle, last."""
    assert main([*SIM, "--shape-times", "0,600,1200", "-o", str(tmp_path / "t")]) == 0
    fig = saved[str(tmp_path / "t" / "demo_shapes.png")]
    ds = xr.open_dataset(tmp_path / "t" / "demo.nc")
    t = ds["time"].values
    lines = [ln for ln in fig.axes[0].get_lines() if not ln.get_label().startswith("_")]
    assert len(lines) == 3
    for line, want in zip(lines, (0.0, 600.0, 1200.0), strict=True):
        i = int(np.argmin(np.abs(t - want)))
        assert abs(t[i] - want) <= np.max(np.diff(t))
        assert line.get_label().startswith(f"t = {t[i]:.4g} s")
        y = ds["deflection_m"].isel(time=i).values.ravel()
        np.testing.assert_array_equal(line.get_xdata(), np.r_[0.0, y])
    n = t.size
    ds.close()
    saved.clear()
    assert main([*SIM, "--shape-times", "3", "-o", str(tmp_path / "n")]) == 0
    fig = saved[str(tmp_path / "n" / "demo_shapes.png")]
    labels = [ln.get_label() for ln in fig.axes[0].get_lines()
              if not ln.get_label().startswith("_")]
    ds = xr.open_dataset(tmp_path / "n" / "demo.nc")
    t = ds["time"].values
    ds.close()
    assert t.size == n
    assert [lab.split(" s,")[0] for lab in labels] == [f"t = {t[i]:.4g}"
                                                       for i in (0, (n - 1) // 2, n - 1)] \
        or [lab.split(" s,")[0] for lab in labels] == [
            f"t = {t[i]:.4g}" for i in np.linspace(0, n - 1, 3).round().astype(int)]


@pytest.mark.parametrize("value", ["x", "0", "1,,a", "nan,"])
def test_bad_shape_times_is_a_usage_error(value, tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main([*SIM, "--shape-times", value, "-o", str(tmp_path)])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err and "--shape-times" in err[-1] and "0,600,1200" in err[-1], err
    assert not any(tmp_path.iterdir())


def test_shape_time_outside_the_run_is_one_line_error(tmp_path, capsys, monkeypatch):
    """Refused before the run: no integration, no file written."""
    def no_run(*args, **kwargs):
        raise AssertionError("the run started before the shape times were checked")

    monkeypatch.setattr(scenario_module, "simulate", no_run)
    assert main([*SIM, "--shape-times", "0,1e7", "-o", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "shape time 1e+07 s is outside the run" in err[0], err
    assert not any(tmp_path.iterdir())
