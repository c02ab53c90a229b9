"""The one timing helper of the benchmarks."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any


def best_of(fn: Callable[[], Any], repeats: int = 3) -> tuple[float, float, Any]:
    """Run ``fn`` ``repeats`` times: (best wall time [s], best CPU time [s], last result)."""
    wall, cpu, out = math.inf, math.inf, None
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        wall = min(wall, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    return wall, cpu, out


FLOOR_IMPORTS = {"python": "pass", "python + numpy": "import numpy",
                 "python + numpy + scipy.linalg": "import numpy, scipy.linalg"}
"""The whole-process floors of a Python program: the interpreter alone, with NumPy, and
with SciPy's linear algebra (what tetherdyn's banded solves need)."""


def process_floors(repeats: int = 5) -> dict[str, float]:
    """Whole-process wall time [s] of each :data:`FLOOR_IMPORTS` program (best of
    ``repeats``, this interpreter): no Python program that imports those libraries
    finishes faster, so a whole-process goal below the floor cannot be met by one."""
    import subprocess  # noqa: PLC0415 - only the peer benchmarks use it
    import sys  # noqa: PLC0415

    out = {}
    for name, code in FLOOR_IMPORTS.items():
        def go(code=code):
            subprocess.run([sys.executable, "-c", code], check=True)
        out[name] = best_of(go, repeats)[0]
    return out
