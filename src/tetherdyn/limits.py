"""Limits of the numerics: the cost of a run against a budget, and the bounds of inputs.

Every analysis that allocates in proportion to its inputs asks :func:`check_budget`
*before* it allocates: :func:`~tetherdyn.integrate.simulate` (output rows x nodes x
columns, steps from the time span and the step bound), :func:`~tetherdyn.stability.
eigenvalues` (instants x elements x modes), :func:`~tetherdyn.charts.deployment_chart`
(buoyancies x rates x elements) and the mesh builders (elements). A run over budget is
refused with an :class:`~tetherdyn.errors.InputError` of one line giving the estimate,
the budget and the option to change.

The budget
----------
``memory``
    Bytes one analysis may hold: :func:`set_budget` (the command line's
    ``--max-memory``), else the ``TETHERDYN_MAX_MEMORY`` environment variable (read by
    :func:`parse_bytes`: ``"8G"``, ``"512MiB"``, ``"2GB"``, bytes), else half the memory
    available now (``os.sysconf("SC_AVPHYS_PAGES")`` pages), at least 256 MiB.
``work``
    Elementary operations (about 1e9 a second): :func:`set_budget` (``--max-work``),
    else ``TETHERDYN_MAX_WORK``, else :data:`DEFAULT_WORK` (about an hour).

Bounds of the numerics (each derived in its docstring): :data:`MAX_ELEMENTS`,
:data:`MIN_ELEMENT`, :func:`check_step`, and the physical ranges of
:data:`SYSTEM_RANGES`.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

from .errors import InputError, require_positive

__all__ = ["DEFAULT_WORK", "MAX_ELEMENTS", "MIN_ELEMENT", "SYSTEM_RANGES", "memory_budget",
           "work_budget", "set_budget", "budget", "check_budget", "check_elements",
           "check_graded", "check_step", "format_bytes", "parse_bytes", "GROWTH_LIMIT",
           "STATICS_WORK_PER_ELEMENT", "NONLINEAR_WORK_PER_ELEMENT", "check_statics",
           "check_nonlinear_run", "MAX_WIND_SPEED_M_S", "MAX_TETHER_LENGTH_M",
           "ATMOSPHERE_TOP_M"]

DEFAULT_WORK = 4e12
"""Default work budget: elementary operations (about an hour at 1e9 a second)."""

MIN_ELEMENT = 1e-6
"""Smallest element of the mapped domain ``z`` in [0, 1]. The stiffness's condition number
grows as ``1 / h_min**2``; at ``h_min = 1e-6`` it is 1e12, leaving four of the sixteen
digits of double precision to the solution."""

MAX_ELEMENTS = int(round(1 / MIN_ELEMENT))
"""Most elements of a uniform mesh (``1 / MIN_ELEMENT``)."""

GROWTH_LIMIT = 1e6
"""A deflection beyond this many tether lengths is an explosion, not a motion of the
linear model: the run is a failure (``status = -1``, ``event = "exploded"``). The linear
model legitimately reaches deflections of several lengths in the paper's own forced cases
(Fig. 14 at the shortest lengths, which the inclination monitor flags), so the bound is
set far above any such amplitude and far below overflow."""

STATICS_WORK_PER_ELEMENT = 1e5
"""Operations of one static equilibrium per element (:func:`check_statics`): about 5
Newton iterations (5 measured at 50 to 2000 elements on ``table1_in_wind``) of about 2e4
operations an element (assembly of the 3-D element forces and their Jacobian, the banded
solve; 2.3e4 ns an element an iteration measured at 2000 elements, at 1e9 a second)."""

NONLINEAR_WORK_PER_ELEMENT = 5e4
"""Operations of one step of the nonlinear integration per element
(:func:`check_nonlinear_run`): about 5 Newton iterations (4.7 measured on
``nonlinear_ascent``) of about 1e4 operations an element (9e3 ns an element an iteration
measured at 200 elements, at 1e9 a second)."""

MAX_WIND_SPEED_M_S = 340.0
"""Largest wind speed accepted [m/s]: the speed of sound at sea level (ISA 340.3 m/s).
The drag models are incompressible, and no wind on record comes near it (the strongest
surface gust measured is 113 m/s)."""

ATMOSPHERE_TOP_M = 81000.0
"""Highest altitude the model has air at [m]: the top of the standard atmosphere's tables
(:data:`tetherdyn.atmosphere.MAX_ALTITUDE_M`, kept here for the command line, which must
not load the atmosphere's SciPy tables to check an option)."""

MAX_TETHER_LENGTH_M = 1e6
"""Longest tether accepted [m]: the model's ground is flat and its gravity uniform; at
1000 km the ground has turned 9 degrees under the tether and gravity at that height is
74 % of the ground's."""

# Ranges of the [system] inputs: a few orders of magnitude beyond the lightest party
# balloon and the heaviest airship or tether ever flown (lower, upper, unit).
SYSTEM_RANGES: dict[str, tuple[float, float, str]] = {
    "tether_mass_per_length": (1e-7, 1e4, "kg/m"),
    "aerostat_mass": (1e-6, 1e9, "kg"),
    "buoyancy": (1e-5, 1e11, "N"),
    "radius": (1e-4, 1e5, "m"),
    "gravity": (1e-3, 1e3, "m/s^2"),
    "air_density": (1e-9, 1e4, "kg/m^3"),
    "reference_length": (1e-6, 1e8, "m"),
}

_SCENARIO_KEYS = {"tether_mass_per_length": "tether_mass_per_length_kg_m",
                  "aerostat_mass": "aerostat_mass_kg", "buoyancy": "buoyancy_n",
                  "radius": "radius_m", "gravity": "gravity_m_s2",
                  "air_density": "air_density_kg_m3", "reference_length": "reference_length_m"}

_override: dict[str, Any] = {"memory": None, "work": None, "names": None}

_BYTE_UNITS = {"": 1, "B": 1, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40,
               "KIB": 2**10, "MIB": 2**20, "GIB": 2**30, "TIB": 2**40,
               "KB": 1e3, "MB": 1e6, "GB": 1e9, "TB": 1e12}


def parse_bytes(text: str, option: str = "TETHERDYN_MAX_MEMORY") -> float:
    """A memory size in bytes: ``"2GB"`` (2e9), ``"500MiB"`` (500 * 2**20), ``"8G"``
    (binary, as ``8GiB``), ``"1e9"`` (bytes); case and a space before the unit do not
    matter. Raises a one-line :class:`InputError` naming ``option``."""
    m = re.fullmatch(r"\s*([0-9.]+(?:[eE][-+]?[0-9]+)?)\s*([A-Za-z]*)\s*", str(text))
    unit = m.group(2).upper() if m else None
    if m is None or unit not in _BYTE_UNITS:
        raise InputError(f"{option} {text!r}: give a memory size, e.g. 2GB, 500MiB or 8G")
    try:
        x = float(m.group(1)) * _BYTE_UNITS[unit]
    except ValueError:
        raise InputError(f"{option} {text!r}: give a memory size, e.g. 2GB, 500MiB or 8G") \
            from None
    if not (math.isfinite(x) and x > 0):
        raise InputError(f"{option} {text!r}: the memory size must be positive")
    return x


def memory_budget() -> tuple[float, str]:
    """``(bytes, where it comes from)`` one analysis may hold."""
    if _override["memory"] is not None:
        return float(_override["memory"]), _names()[0] if _override["names"] else "max_memory"
    env = os.environ.get("TETHERDYN_MAX_MEMORY")
    if env:
        return parse_bytes(env), "TETHERDYN_MAX_MEMORY"
    try:
        avail = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        avail = 8 * 2**30
    return max(0.5 * avail, 256 * 2**20), "half of free memory"


def work_budget() -> tuple[float, str]:
    """``(operations, where it comes from)`` one analysis may do."""
    if _override["work"] is not None:
        return float(_override["work"]), _names()[1] if _override["names"] else "max_work"
    env = os.environ.get("TETHERDYN_MAX_WORK")
    if env:
        try:
            return float(env), "TETHERDYN_MAX_WORK"
        except ValueError:
            raise InputError(f"TETHERDYN_MAX_WORK={env!r}: give a number of operations") \
                from None
    return DEFAULT_WORK, "default"


def set_budget(*, max_memory: float | None = None, max_work: float | None = None,
               names: tuple[str, str] | None = None) -> None:
    """Set the budgets of this process (bytes, operations); None restores the default.
    ``names`` are the settings a refusal tells to raise (default the environment
    variables ``TETHERDYN_MAX_MEMORY``, ``TETHERDYN_MAX_WORK``; the command line passes
    its options ``("--max-memory", "--max-work")``, with or without values)."""
    for name, x in (("max_memory", max_memory), ("max_work", max_work)):
        if x is not None and (isinstance(x, bool) or not (
                isinstance(x, int | float) and math.isfinite(x) and x > 0)):
            raise InputError(f"{name} must be a positive number, got {x!r}")
    _override["memory"], _override["work"] = max_memory, max_work
    if names is not None and not (isinstance(names, tuple) and len(names) == 2
                                  and all(isinstance(x, str) for x in names)):
        raise InputError(f"names must be two strings (memory, work), got {names!r}")
    _override["names"] = names


@contextmanager
def budget(*, max_memory: float | None = None, max_work: float | None = None,
           names: tuple[str, str] | None = None) -> Iterator[None]:
    """:func:`set_budget` inside a ``with`` block only."""
    old = dict(_override)
    set_budget(max_memory=max_memory, max_work=max_work, names=names)
    try:
        yield
    finally:
        _override.update(old)


def _names() -> tuple[str, str]:
    return _override["names"] or ("TETHERDYN_MAX_MEMORY", "TETHERDYN_MAX_WORK")


def format_bytes(x: float) -> str:
    """``x`` bytes in words (``"56.3 GiB"``)."""
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if x >= size:
            return f"{x / size:.3g} {unit}"
    return f"{x:.0f} B"


def check_budget(what: str, *, memory: float = 0.0, work: float = 0.0, detail: str = "",
                 option: str = "") -> None:
    """Refuse an analysis whose estimated ``memory`` [bytes] or ``work`` [operations]
    exceeds the budget, naming the estimate (``detail``) and the ``option`` to change."""
    mem_b, mem_src = memory_budget()
    work_b, work_src = work_budget()
    fix = (option if option.startswith(("raise ", "lower ", "shorten ")) else
           f"lower {option}" if option else "reduce the problem")
    mem_name, work_name = _names()
    if not memory <= mem_b:  # also NaN
        raise InputError(f"{what}: needs about {format_bytes(memory)} ({detail}) over the "
                         f"budget {format_bytes(mem_b)} ({mem_src}); {fix} or raise "
                         f"{mem_name}")
    if not work <= work_b:
        raise InputError(f"{what}: about {work:.2g} operations ({detail}) over the budget "
                         f"{work_b:.2g} ({work_src}); {fix} or raise {work_name}")


def check_elements(n, what: str = "mesh", option: str = "mesh.elements") -> int:
    """``n`` as an int, refused beyond :data:`MAX_ELEMENTS` or the memory budget (a
    discretization holds about 60 numbers an element)."""
    if isinstance(n, bool) or not isinstance(n, int | np.integer):
        raise InputError(f"{what}: the number of elements must be an integer, got {n!r}")
    n = int(n)
    if n > MAX_ELEMENTS:
        raise InputError(f"{what}: {n} elements is beyond the {MAX_ELEMENTS} at which the "
                         f"stiffness's condition number reaches 1e12; lower {option}")
    check_budget(what, memory=60 * 8.0 * n, work=0.0, detail=f"{n} elements x 480 bytes",
                 option=option)
    return n


def check_graded(n: int, ratio: float, option: str = "mesh.grading") -> None:
    """Refuse a graded mesh whose smallest element is below :data:`MIN_ELEMENT`."""
    if not (math.isfinite(ratio) and ratio > 0):
        raise InputError(f"mesh: grading must be positive and finite, got {ratio!r}")
    if n < 2 or ratio == 1.0:
        return
    # element sizes q**k / sum_j q**j (k = 0..n-1); the smallest is q**(n-1) times
    # smaller than the largest: h_min = 1 / sum_j exp(j a), a = |log q|, in logs
    a = abs(math.log(ratio)) / (n - 1)
    log_sum = (n - 1) * a + math.log(-math.expm1(-n * a)) - math.log(-math.expm1(-a))
    h_min = math.exp(-log_sum)
    if h_min < MIN_ELEMENT:
        raise InputError(f"mesh: grading {ratio:g} over {n} elements makes the smallest "
                         f"element {h_min:.3g} of the length, below {MIN_ELEMENT:g} (stiffness "
                         f"condition 1e12); lower {option}")


def check_step(step_nondim: float, t0: float, t1: float, *, to_si, option: str) -> None:
    """Refuse a step that the clock cannot add to the time (below 64 ulp of the larger
    end of the span: ``t + h`` would round to ``t`` or lose most of its digits)."""
    floor = 64 * np.finfo(float).eps * max(abs(t0), abs(t1))
    if not step_nondim > floor:
        raise InputError(f"{option} = {to_si(step_nondim):.3g} s is below the round-off of "
                         f"the time span ({to_si(floor):.3g} s at t = {to_si(t1):.6g} s); "
                         f"raise {option}")


def check_system_ranges(values: dict[str, float]) -> None:
    """Refuse [system] inputs outside :data:`SYSTEM_RANGES` (arguments of
    :class:`~tetherdyn.system.System` by name)."""
    for name, x in values.items():
        lo, hi, unit = SYSTEM_RANGES[name]
        if not lo <= x <= hi:
            raise InputError(f"{_SCENARIO_KEYS[name]} = {x:g} {unit} is beyond any aerostat "
                             f"(accepted: {lo:g} to {hi:g} {unit})")


def check_simulation(*, n: int, columns: int, rows: int | None, span_nondim: float,
                     steps: float, to_si, rows_option: str, steps_option: str,
                     steps_detail: str) -> None:
    """The budget of a time integration: ``rows`` output rows (None: the default output,
    at most about 40000 rows) x ``n`` nodes x ``columns`` x 8 bytes x 4 (deflection,
    velocity and their SI copies), and ``steps`` (estimated from the time span and the
    step bound) x ``n`` x ``columns`` x 60 operations."""
    nrows = min(steps + 1, 40000) if rows is None else rows
    check_budget("simulate", memory=32.0 * nrows * n * columns,
                 detail=f"{nrows:.3g} rows x {n} nodes x {columns} x 32 bytes",
                 option=rows_option)
    check_budget("simulate", work=60.0 * steps * n * columns,
                 detail=f"{steps:.3g} steps ({steps_detail}) x {n} nodes x {columns}",
                 option=steps_option)


def check_statics(what: str, *, n: int, solves: int, detail: str = "",
                  option: str = "the elements") -> None:
    """The budget of ``solves`` static equilibria on ``n`` elements: work ``solves`` x
    ``n`` x :data:`STATICS_WORK_PER_ELEMENT`, memory the banded Jacobian and states
    (about 2000 bytes an element) plus 48 bytes a solve kept."""
    detail = detail or f"{solves} solves x {n} elements"
    check_budget(what, memory=2000.0 * n + 48.0 * solves, detail=detail, option=option)
    check_budget(what, work=STATICS_WORK_PER_ELEMENT * float(n) * float(solves),
                 detail=f"{detail} x {STATICS_WORK_PER_ELEMENT:.0e}", option=option)


def check_nonlinear_run(*, n: int, t0_s: float, t1_s: float, step_s: float | None,
                        max_step_s: float | None, rows: int | None) -> None:
    """The budget of a nonlinear integration over ``[t0_s, t1_s]`` [s] on ``n``
    elements, before it starts. Steps: ``span / step_s`` fixed steps; adaptive, at least
    ``span / max_step_s`` and at least the steps from the integrator's first step
    (``min(max_step_s, span / 100, 1 s)``) growing 5 times a step, its largest growth.
    Work: steps x ``n`` x :data:`NONLINEAR_WORK_PER_ELEMENT`; memory: the accepted steps
    kept (positions, velocities, accelerations and diagnostics, about 12 numbers a node)
    and ``rows`` output rows (None: one a step; about 8 numbers a node). A fixed or
    largest step below the round-off of the span (:func:`check_step`) is refused."""
    span = float(t1_s) - float(t0_s)
    h = {name: None if x is None else require_positive(name, x, "s")
         for name, x in (("max_step_s", max_step_s), ("step_s", step_s))}
    for name, x in h.items():
        if x is not None:
            check_step(x, t0_s, t1_s, to_si=float, option=f"integrator.{name}")
    option = "shorten the run (integrator.t_end_s)"
    if h["step_s"] is not None:
        steps, how = float(math.ceil(span / h["step_s"] - 1e-9)), "span / step_s"
        option = "raise integrator.step_s or shorten the run"
    else:
        h0 = min(span if h["max_step_s"] is None else h["max_step_s"], 1e-2 * span, 1.0)
        steps = float(math.ceil(math.log(4.0 * span / h0 + 1.0) / math.log(5.0)))
        how = "at least, from the first step growing 5x a step"
        if h["max_step_s"] is not None and span / h["max_step_s"] > steps:
            steps, how = float(math.ceil(span / h["max_step_s"] - 1e-9)), \
                "at least span / max_step_s"
            option = "raise integrator.max_step_s or shorten the run"
    nrows = steps + 1 if rows is None else float(rows)
    check_budget("simulate_nonlinear", memory=8.0 * (n + 1) * (12 * (steps + 1) + 8 * nrows),
                 detail=f"{steps:.3g} steps and {nrows:.3g} rows x {n + 1} nodes",
                 option=option if rows is None else "lower integrator.output_points")
    check_budget("simulate_nonlinear", work=NONLINEAR_WORK_PER_ELEMENT * steps * n,
                 detail=f"{steps:.3g} steps ({how}) x {n} elements x "
                        f"{NONLINEAR_WORK_PER_ELEMENT:.0e}", option=option)
