"""3D tether shapes and the animation of a nonlinear run (tetherdyn.shapes3d).

Checked against the run itself: the picture holds one tether line per requested instant
whose points are the run's node positions at those output times (winch at the origin);
the GIF reopens with Pillow and has one frame per picked output time, and its first and
last frames differ (the tether moved). `tetherdyn simulate` writes both for a nonlinear
scenario, refuses an existing animation before the run and skips it on request.
"""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from tetherdyn.cli import main
from tetherdyn.errors import InputError
from tetherdyn.nlintegrate import simulate_nonlinear
from tetherdyn.plots import shape_instants
from tetherdyn.scenario import load_scenario
from tetherdyn.shapes3d import animation_formats, shapes_3d_figure, write_animation

NAME = "nonlinear_ascent"


@pytest.fixture(scope="module")
def run_ds():
    model = load_scenario(NAME).build_nonlinear()
    sol = simulate_nonlinear(model, t_eval_s=np.linspace(*model.horizon_s, 11))
    return sol.to_dataset()


def test_shape_instants_pick_first_and_last():
    t = np.linspace(0.0, 100.0, 11)
    np.testing.assert_array_equal(shape_instants(t, instants=3), [0, 5, 10])
    np.testing.assert_array_equal(shape_instants(t[:4], instants=10), [0, 1, 2, 3])  # once
    with pytest.raises(InputError, match=">= 1"):
        shape_instants(t, instants=0)


@pytest.mark.parametrize("instants", [1, 4, 6])
def test_picture_shows_the_requested_instants(run_ds, instants):
    fig = shapes_3d_figure(run_ds, instants=instants)
    (ax,) = fig.axes
    assert ax.name == "3d"
    labelled = [ln for ln in ax.get_lines() if ln.get_label().startswith("t = ")]
    assert len(labelled) == instants
    pos = run_ds["position_m"].values
    for line, i in zip(labelled, shape_instants(run_ds['time'].values, instants=instants),
                       strict=True):
        x, y, z = line.get_data_3d()
        want = np.vstack([np.zeros(3), pos[i]])
        np.testing.assert_allclose(np.column_stack([x, y, z]), want, rtol=0, atol=1e-9)


def test_gif_has_one_frame_per_instant_and_reopens(run_ds, tmp_path):
    path = write_animation(run_ds, tmp_path / "run.gif", frames=5, fps=5)
    with Image.open(path) as im:
        assert im.format == "GIF" and im.n_frames == 5
        im.seek(0)
        first = np.asarray(im.convert("RGB"), dtype=int)
        im.seek(4)
        last = np.asarray(im.convert("RGB"), dtype=int)
    assert np.any(first != last)
    # more frames asked than output times: one per output time
    path = write_animation(run_ds, tmp_path / "all.gif", frames=100)
    with Image.open(path) as im:
        assert im.n_frames == run_ds.sizes["time"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporaries


def test_unwritable_animation_format_is_one_line(run_ds, tmp_path):
    if ".mp4" in animation_formats():
        pytest.skip("ffmpeg is installed: MP4 can be written")
    with pytest.raises(InputError, match=r"MP4 needs ffmpeg"):
        write_animation(run_ds, tmp_path / "run.mp4")
    with pytest.raises(InputError, match="nonlinear run's dataset"):
        shapes_3d_figure(run_ds.drop_vars("position_m"))


def test_simulate_writes_3d_shapes_and_animation(tmp_path, capsys):
    assert main(["simulate", NAME, "-o", str(tmp_path), "--set",
                 "integrator.output_points=6"]) == 0
    out = capsys.readouterr().out
    png, gif = tmp_path / "results_shapes3d.png", tmp_path / "results_animation.gif"
    assert f"wrote {png}" in out and f"wrote {gif}" in out
    with Image.open(png) as im:
        assert im.format == "PNG"
    with Image.open(gif) as im:
        assert im.n_frames == 6
    # an existing animation is refused before the run: nothing else is written
    for p in tmp_path.iterdir():
        if p != gif:
            p.unlink()
    assert main(["simulate", NAME, "-o", str(tmp_path), "--set",
                 "integrator.output_points=6"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("tetherdyn: error:") and f"{gif} exists" in err[-1]
    assert sorted(tmp_path.iterdir()) == [gif]
    # --no-animation: no GIF
    other = tmp_path / "skip"
    assert main(["simulate", NAME, "-o", str(other), "--no-animation", "--set",
                 "integrator.output_points=6"]) == 0
    assert (other / "results_shapes3d.png").exists()
    assert not (other / "results_animation.gif").exists()
