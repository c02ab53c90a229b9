"""Progress bars for long runs, driven by the integrator's ``callback(t, fraction)``.

The numerics know nothing about bars: :func:`progress_bar` yields a callback (or
``None``) to pass to :func:`tetherdyn.integrate.simulate` or any other function with the
same ``callback(t, fraction)`` convention. A bar (tqdm, on stderr) appears only when
stderr is a terminal, not in quiet mode, and only once the run has lasted about a second.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Callable, Iterator

from tqdm import tqdm

__all__ = ["progress_bar"]

_RESOLUTION = 1000  # bar units per run


def _terminal_size(stream) -> tuple[int, int]:
    """Columns and rows of the terminal behind ``stream`` (80 x 24 if it reports 0)."""
    try:
        size = os.get_terminal_size(stream.fileno())
        cols, rows = size.columns, size.lines
    except (AttributeError, OSError, ValueError):
        cols, rows = 0, 0
    return (cols if cols > 0 else 80), (rows if rows > 0 else 24)


@contextlib.contextmanager
def progress_bar(
    *, description: str = "", quiet: bool = False, delay: float = 1.0, stream=None
) -> Iterator[Callable[[float, float], None] | None]:
    """Context yielding ``callback(t, fraction)`` that advances a bar, or ``None``.

    ``fraction`` in [0, 1] is the share of the run done; ``t`` is ignored by the bar.
    ``stream`` defaults to ``sys.stderr``; no bar is drawn unless it is a terminal and
    ``quiet`` is false. The bar shows only after ``delay`` seconds.
    """
    out = sys.stderr if stream is None else stream
    isatty = getattr(out, "isatty", None)
    if quiet or not (callable(isatty) and isatty()):
        yield None
        return
    cols, rows = _terminal_size(out)
    bar = tqdm(total=_RESOLUTION, desc=description or None, file=out, delay=delay,
               leave=False, ncols=min(cols, 100), nrows=rows,
               bar_format="{desc}{percentage:3.0f}%|{bar}| {elapsed}<{remaining}")

    def callback(t: float, fraction: float) -> None:
        target = min(_RESOLUTION, max(0, int(fraction * _RESOLUTION)))
        if target > bar.n:
            bar.update(target - bar.n)

    try:
        yield callback
    finally:
        bar.close()
