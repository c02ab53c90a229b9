"""3D pictures and animations of a nonlinear run's tether shape (plotting layer).

Both take the dataset of a nonlinear run
(:meth:`~tetherdyn.nlintegrate.NonlinearSolution.to_dataset`: ``position_m`` on
``time, node, component``, winch at the origin, x east, y north, z up) and draw the
whole tether from the winch to the aerostat:

* :func:`shapes_3d_figure`: the shapes at a few output times in one 3D axes, with their
  shadows on the ground plane;
* :func:`write_animation`: the shape through the run, one frame per picked output time,
  written as an animated GIF through matplotlib's ``PillowWriter`` (Pillow comes with
  matplotlib) or as MP4 through ``FFMpegWriter`` when ffmpeg is installed.

The axes keep equal scales in metres, so the blow-by reads against the altitude.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import InputError
from .results import atomic_path

__all__ = ["shapes_3d_figure", "write_animation", "animation_formats",
           "check_animation_path"]


def _positions(ds) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(time [s], length [m], positions (nt, n + 1, 3) with the winch at the origin)``."""
    if "position_m" not in ds or "time" not in ds.coords:
        raise InputError("3D tether shapes: expects a nonlinear run's dataset (position_m "
                         "on time, node, component)")
    pos = np.asarray(ds["position_m"].values, dtype=float)
    if pos.ndim != 3 or pos.shape[2] != 3 or pos.shape[0] == 0:
        raise InputError(f"3D tether shapes: position_m must be (time, node, 3), got "
                         f"{pos.shape}")
    t = np.asarray(ds["time"].values, dtype=float)
    L = (np.asarray(ds["length_m"].values, dtype=float) if "length_m" in ds
         else np.full(t.shape, np.nan))
    winch = np.zeros((pos.shape[0], 1, 3))
    return t, L, np.concatenate([winch, pos], axis=1)


def _box(r: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre and half-width of a cube holding every point of ``r`` (..., 3)."""
    pts = r.reshape(-1, 3)
    lo, hi = np.nanmin(pts, axis=0), np.nanmax(pts, axis=0)
    lo[2] = min(lo[2], 0.0)
    half = 0.5 * float(np.max(hi - lo))
    return 0.5 * (lo + hi), max(half, 1.0)


def _axes3d(fig, centre: np.ndarray, half: float):
    ax = fig.add_subplot(projection="3d")
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(0.0, 2.0 * half)
    ax.set_box_aspect((1.0, 1.0, 1.0))
    ax.set_xlabel("x (east) [m]", fontsize=7)
    ax.set_ylabel("y (north) [m]", fontsize=7)
    ax.set_zlabel("altitude [m]", fontsize=7)
    ax.tick_params(labelsize=6)
    ax.view_init(elev=18.0, azim=-60.0)
    return ax


def shapes_3d_figure(ds, *, instants: int = 5, title: str = ""):
    """The tether in 3D at ``instants`` equally spaced output times of a nonlinear run
    (first and last included): each shape with its aerostat (a dot) and its shadow on
    the ground (grey); equal scales in metres. Returns the figure (one 3D axes)."""
    from .plots import new_figure, shape_instants  # noqa: PLC0415 - matplotlib, drawing

    t, L, r = _positions(ds)
    picks = shape_instants(t, instants=instants)
    fig, ax0 = new_figure(width=5.6, height=5.0)
    ax0.remove()
    centre, half = _box(r[picks])
    ax = _axes3d(fig, centre, half)
    for i in picks:
        p = r[i]
        line, = ax.plot(p[:, 0], p[:, 1], p[:, 2], lw=1.2, marker=".", ms=2,
                        label=f"t = {t[i]:.4g} s, L = {L[i]:.4g} m")
        ax.plot(p[:, 0], p[:, 1], np.zeros(p.shape[0]), color="0.7", lw=0.7)
        ax.plot([p[-1, 0]], [p[-1, 1]], [p[-1, 2]], "o", color=line.get_color(), ms=5)
    ax.legend(fontsize=6, loc="upper left")
    ax.set_title(title or "tether shapes in 3D (nonlinear model)", fontsize=9)
    return fig


def animation_formats() -> tuple[str, ...]:
    """Suffixes :func:`write_animation` can write here: ``.gif`` always (Pillow), and
    ``.mp4`` when matplotlib finds ffmpeg."""
    from matplotlib import animation  # noqa: PLC0415 - heavy, loaded when used

    return (".gif", ".mp4") if animation.writers.is_available("ffmpeg") else (".gif",)


def check_animation_path(path: str | Path) -> Path:
    """Refuse (one line) an animation file whose format cannot be written here."""
    p = Path(path)
    ok = animation_formats()
    if p.suffix.lower() not in ok:
        extra = "" if ".mp4" in ok else " (MP4 needs ffmpeg, which is not installed)"
        what = p.suffix or "a file without a suffix"
        raise InputError(f"animation {p}: cannot write {what}; use {' or '.join(ok)}{extra}")
    return p


def write_animation(ds, path: str | Path, *, frames: int = 40, fps: float = 8.0,
                    title: str = "", dpi: float = 80.0) -> Path:
    """Animate the tether shape of a nonlinear run and write it to ``path``.

    ``frames`` equally spaced output times (first and last included; at most one per
    output time), ``fps`` frames per second. ``.gif`` through matplotlib's
    ``PillowWriter``; ``.mp4`` through ``FFMpegWriter`` when ffmpeg is installed
    (:func:`animation_formats`). Written atomically; returns the path.
    """
    from matplotlib import animation  # noqa: PLC0415 - heavy, loaded when used

    from .plots import new_figure, shape_instants  # noqa: PLC0415 - matplotlib, drawing

    dest = check_animation_path(path)
    if not fps > 0:
        raise InputError(f"fps must be positive, got {fps!r}")
    t, L, r = _positions(ds)
    picks = shape_instants(t, instants=frames)
    fig, ax0 = new_figure(width=5.0, height=4.6)
    ax0.remove()
    fig.set_layout_engine("none")  # a constrained layout per frame costs most of the time
    centre, half = _box(r[picks])
    ax = _axes3d(fig, centre, half)
    ax.set_title(title or "tether shape (nonlinear model)", fontsize=9)
    path_xyz = r[picks, -1]
    ax.plot(path_xyz[:, 0], path_xyz[:, 1], path_xyz[:, 2], color="0.6", lw=0.7, ls=":",
            label="aerostat path")
    line, = ax.plot([], [], [], color="C0", lw=1.5, marker=".", ms=2, label="tether")
    shadow, = ax.plot([], [], [], color="0.7", lw=0.7)
    tip, = ax.plot([], [], [], "o", color="C3", ms=5, label="aerostat")
    label = ax.text2D(0.02, 0.95, "", transform=ax.transAxes, fontsize=7)
    ax.legend(fontsize=6, loc="upper right")

    def draw(k):
        p = r[picks[k]]
        line.set_data_3d(p[:, 0], p[:, 1], p[:, 2])
        shadow.set_data_3d(p[:, 0], p[:, 1], np.zeros(p.shape[0]))
        tip.set_data_3d([p[-1, 0]], [p[-1, 1]], [p[-1, 2]])
        label.set_text(f"t = {t[picks[k]]:.5g} s, L = {L[picks[k]]:.5g} m")
        return line, shadow, tip, label

    # one draw per frame: the writer grabs each frame as drawn (a FuncAnimation would
    # draw every frame three times)
    writer = (animation.PillowWriter(fps=fps) if dest.suffix.lower() == ".gif"
              else animation.FFMpegWriter(fps=fps))
    try:
        # the writers choose the format by the file name's suffix
        with atomic_path(dest, suffix=".tmp" + dest.suffix) as tmp, \
                writer.saving(fig, str(tmp), dpi):
            for k in range(picks.size):
                draw(k)
                writer.grab_frame()
    finally:
        fig.clear()
    return dest
