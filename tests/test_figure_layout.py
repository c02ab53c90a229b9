"""The command line's figures are legible: no two tick labels, axis labels or titles
overlap, and none runs off the figure.

Each command that draws figures is run (headless, Agg) on a small case; every figure it
saves is drawn first and the window extents of its visible texts are compared: tick
labels (major and minor, every axes including twins and insets) with the axes' offset
texts, axis labels, titles and the figure's title. Two boxes that share more than half
a pixel in both directions overlap. The checker itself is tested on figures built to
fail. Legend entries are not checked (a legend is placed by matplotlib away from its
own texts). Axes in 3-D place their tick labels by projection and are not checked.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from tetherdyn.cli import main
from tetherdyn.plots import new_figure

_TOLERANCE_PX = 0.5


def _texts(fig: Figure):
    """``(kind, Text)`` of every visible, non-empty tick label, axis label and title."""
    out = []

    def shown(t) -> bool:
        return t.get_visible() and t.get_text().strip() != ""

    axes = [a for ax in fig.axes for a in (ax, *getattr(ax, "child_axes", ()))]
    for ax in axes:
        if not ax.get_visible() or ax.name == "3d":
            continue
        for axis in (ax.xaxis, ax.yaxis):
            if not axis.get_visible():
                continue
            for tick in axis._update_ticks():      # the ticks drawn (inside the view)
                if tick.get_visible():
                    out += [("tick", lab) for lab in (tick.label1, tick.label2) if shown(lab)]
            if shown(axis.label):
                out.append(("axis label", axis.label))
            if shown(axis.get_offset_text()):      # "1e9" above an axis of large numbers
                out.append(("tick", axis.get_offset_text()))
        out += [("title", t) for t in (ax.title, ax._left_title, ax._right_title) if shown(t)]
    if fig._suptitle is not None and shown(fig._suptitle):
        out.append(("title", fig._suptitle))
    return out


def layout_problems(fig: Figure) -> list[str]:
    """One line per pair of overlapping texts and per text outside the figure."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    boxes = [(kind, t.get_text(), t.get_window_extent(renderer)) for kind, t in _texts(fig)]
    fb, tol = fig.bbox, _TOLERANCE_PX
    bad = [f"{kind} {text!r} runs off the figure" for kind, text, b in boxes
           if b.x0 < fb.x0 - tol or b.y0 < fb.y0 - tol or b.x1 > fb.x1 + tol
           or b.y1 > fb.y1 + tol]
    for i, (k1, t1, b1) in enumerate(boxes):
        for k2, t2, b2 in boxes[i + 1:]:
            w = min(b1.x1, b2.x1) - max(b1.x0, b2.x0)
            h = min(b1.y1, b2.y1) - max(b1.y0, b2.y0)
            if w > tol and h > tol:
                bad.append(f"{k1} {t1!r} overlaps {k2} {t2!r}")
    return bad


# ------------------------------------------------------------------ the checker
def test_checker_finds_crowded_tick_labels():
    fig, ax = new_figure(width=2.0, height=2.0)
    ax.plot([0, 1], [0, 1])
    ax.set_xticks(np.linspace(0, 1, 11), [f"{x:.6f}" for x in np.linspace(0, 1, 11)])
    assert any("overlaps" in p and p.startswith("tick") for p in layout_problems(fig))


def test_checker_finds_a_label_longer_than_the_figure():
    fig, ax = new_figure(width=3.0, height=1.2)
    ax.plot([0, 1], [0, 1])
    ax.set_ylabel("a y label far longer than the height of this small figure allows")
    assert any("runs off the figure" in p for p in layout_problems(fig))


def test_checker_finds_a_title_on_the_tick_labels():
    fig = Figure(figsize=(4.0, 3.0))
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    ax.plot([0, 1], [0, 1])
    ax.set_title("a title", y=-0.1)           # moved down onto the x tick labels
    found = layout_problems(fig)
    assert any("overlaps" in p and "'a title'" in p for p in found), found


def test_checker_passes_a_plain_figure():
    fig, ax = new_figure()
    ax.plot([0, 10], [0, 1e3])
    ax.set(xlabel="time [s]", ylabel="deflection [m]", title="a plain figure")
    assert layout_problems(fig) == []


# ---------------------------------------------------------------- the commands
SWEEP = """
[system]
preset = "table1"
[deployment]
kind = "constant_rate"
rate_nondim = 0.0025
duration_nondim = 4000.0
[mesh]
elements = 6
[initial]
kind = "rest"
[wind]
gust_amplitude_nondim = 0.1
model = "paper"
stability_added_mass = true
[sweep]
frequencies_nondim = [0.002, 0.03]
frequency_count = 8
highlight_nondim = 0.0045
modes = 3
eigen_points = 12
[integrator]
rtol = 1e-4
"""

ROM = """
[system]
preset = "table1"
[deployment]
kind = "constant_rate"
rate_nondim = -5e-4
initial_length_nondim = 11.0
target_length_nondim = 6.0
[mesh]
elements = 6
[initial]
kind = "mode"
mode = 1
tip_amplitude_nondim = 1e-3
[integrator]
rtol = 1e-5
"""

# A small synthetic climatology: three profiles, two lifts, equilibrium along 3-9 km.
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
buoyancies_n = [500e3, 600e3]
analysis = "equilibrium"
length_grid_m = [3000.0, 9000.0, 3000.0]
rates_m_s = [1.0]
target_altitudes_m = [4000.0, 6000.0]
min_elevation_deg = 20.0
elements = 6
profiles_per_task = 3
"""

# A user's own aerostat (300 kN, 2500 kg) to 7 km at 2 m/s on the Table 1 tether.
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
elements = 8
[stability]
instants = 30
"""

COMMANDS = {
    "simulate": ["simulate", "demo", "--set", "mesh.elements=6", "--set",
                 "deployment.target_length_m=2000", "--plot"],
    "simulate-nonlinear": ["simulate", "nonlinear_ascent", "--no-animation"],
    "stability": ["stability", "{dir}/mine.toml", "--simulate"],
    "stability-descent": ["stability", "fig11b_descent_vt1e-3", "--mesh", "6",
                          "--instants", "16", "--simulate"],
    "chart": ["chart", "--elements", "12"],
    "sweep": ["sweep", "{dir}/sweep.toml"],
    "rom": ["rom", "{dir}/rom.toml"],
    "case-study": ["case-study", "1", "--mesh", "6", "--eigen-points", "16",
                   "--model", "linear", "--no-statics"],
    "envelope": ["envelope", "table1_in_wind", "--mesh", "6", "--wind-speeds", "0", "10",
                 "20", "--lengths", "1km:7km:2km"],
    "equilibrium": ["equilibrium", "--length", "9km", "--wind-speed", "10", "--mesh", "20"],
    "reproduce": ["reproduce", "--mesh", "6", "--reduced", "--jobs", "1"],  # all figures
    "case-study-nonlinear": ["case-study", "1", "--mesh", "4", "--model", "nonlinear"],
    "ensemble": ["ensemble", "{dir}/clim.toml", "--workers", "1"],
    "report": ["report", "{dir}/mine.toml", "--mesh", "8", "--eigen-points", "30"],
}


@pytest.mark.parametrize("name", list(COMMANDS))
def test_figures_of_the_command_have_no_overlapping_labels(name, tmp_path, monkeypatch,
                                                           capsys):
    """Every figure the command saves (the HTML report's embedded figures included)."""
    for file, text in (("mine.toml", MINE), ("sweep.toml", SWEEP), ("rom.toml", ROM),
                       ("clim.toml", ENSEMBLE)):
        (tmp_path / file).write_text(text)
    checked: list[tuple[str, list[str]]] = []

    def checking_save(fig, fname, *args, **kwargs):
        # the layout is checked on the figure as drawn; the picture itself is not
        # needed here (the files are tested elsewhere), so it is not rendered again
        checked.append((str(fname), layout_problems(fig)))

    monkeypatch.setattr(Figure, "savefig", checking_save)
    argv = [a.format(dir=tmp_path) for a in COMMANDS[name]]
    code = main([*argv, "-o", str(tmp_path / "out"), "-q"])
    err = capsys.readouterr().err
    assert code == 0, err
    assert checked, f"{name}: no figure saved"
    bad = [f"{fname}: {p}" for fname, problems in checked for p in problems]
    assert not bad, "\n".join(bad)
