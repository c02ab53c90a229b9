"""MoorDyn in air as a peer of the nonlinear tether (NONLINEAR.md section 7).

The same aerostat on the same elastic tether in tetherdyn's nonlinear model
(:class:`tetherdyn.nonlinear.NonlinearTether`, :func:`tetherdyn.nlintegrate.simulate_nonlinear`,
:func:`tetherdyn.statics.solve_equilibrium`) and in MoorDyn 2.7.2 put in air, with the wind
given to MoorDyn as a current.

Cases
-----
(a) blow-by equilibrium at 5000 m of tether in a uniform 10 m/s wind. MoorDyn's static
    initial condition ignores the current, so MoorDyn starts from the vertical lumped
    equilibrium (what its static solver gives without current) and settles dynamically in
    the current, with kinetic damping (all velocities zeroed at each kinetic-energy
    peak: without tether drag its higher lateral modes would ring for hours), until the
    aerostat moves by less than ``SETTLE_TOL`` of the length in ``SETTLE_WINDOW_S``;
    tetherdyn solves the finite-element equilibrium by Newton on the same segments. With
    tether drag off the two codes' static equations are the same lumped line (half-segment
    weights at the nodes, elastic segments, the aerostat's loads on the top node). Both
    are compared with the closed form (:func:`tetherdyn.exact.elastic_catenary`: uniform
    wind, constant density, no tether drag, which is why tether drag is off here).
(b) free response after a gust step at fixed length: from the equilibrium in 10 m/s at
    5000 m, the wind steps to ``GUST_M_S`` at ``t = 0`` and is then steady. The
    unsteady-wind force ``(1 + C_a) rho Vol du/dt`` (an impulse at the step) is left out
    of tetherdyn: MoorDyn's Point has none (MoorDyn 2.7 computes the fluid acceleration
    but does not apply it to a Point). Tether drag off (as in (a)): MoorDyn applies it at
    the nodes with the node velocity and an averaged tangent, tetherdyn by Gauss
    quadrature on the material velocity; they differ at ``O(h^2)``. Both codes start
    from the same state: tetherdyn's FE equilibrium on the same segments, which (a) shows
    to be MoorDyn's own to its settling residual. Accuracy against the reference (below):
    the largest aerostat displacement difference over the response, divided by the
    response amplitude (the largest displacement from the starting point).
(c) pay-out 100 -> 1300 m at 1.2 m/s in the 10 m/s wind, tether drag on, both codes
    started from tetherdyn's quasi-static pay-out state at 100 m. MoorDyn pays out with
    ``SetLineUnstretchedLengthVel``: all segments' rest lengths grow uniformly, the
    material does not move along the tether, so there are no axial-transport terms
    (Coriolis ``2 v r_zeta_t``, centripetal ``v^2``, the momentum flux ``rhoA v^2`` at
    the winch, about 5 N here against tensions of 1e5 N) and its tether drag acts on the
    node velocity (a node at a fraction ``zeta`` of the length moves along the tether at
    ``zeta v``, the material at about ``v``). MoorDyn applies the tether drag per
    unstretched length, tetherdyn per stretched length; MoorDyn's drag coefficients are
    multiplied by the tether's mean stretch (:func:`mean_stretch`: the stretched length
    over ``L`` of tetherdyn's quasi-static pay-out states on the same segments, averaged
    over ``STRETCH_SAMPLES`` lengths evenly spaced over the pay-out; about 1.0082). What
    is left of the drag mismatch is the stretch's variation about that mean, which one
    coefficient cannot follow (the strain falls from 8.5e-3 to 8.0e-3 over the pay-out
    and varies by ``w L / EA``, up to 1.2e-3, along the tether): about 3e-7 of the
    length at every resolution, the 'vs other' column. Accuracy of both against a
    refined tetherdyn run: the largest aerostat position difference over the length at
    the time. Two checks on 10 segments say what the matching removes: without tether
    drag the codes differ only by the transport terms (measured about 3e-8 of the length:
    at 1.2 m/s they hardly move the aerostat); with MoorDyn's drag coefficients as given
    (per unstretched length) the difference is the stretch, about 3.4e-5 of the length.

The reference of (b) and (c) is tetherdyn on ``REF_ELEMENTS`` (200 and 400) elements at
``REF_RTOL``, extrapolated to zero element size (Richardson, second order); the printed
estimate of the 400-element run's own error shows how far the extrapolation reaches.

What differs between the codes, and how it is matched
-----------------------------------------------------
* ``g``: MoorDyn's default is 9.80665; it is given tetherdyn's 9.81.
* Density: MoorDyn's "water" has one density: the ISA sea-level 1.225 kg/m^3 for both
  (the scenario's standard atmosphere cannot be given to MoorDyn); the lift is the
  paper's fixed 500 kN (``[system] buoyancy_n`` of the scenario), MoorDyn's aerostat a
  Free point of volume ``B / (rho g)``.
* Tether air buoyancy: MoorDyn subtracts ``rho pi d^2 / 4 g`` per metre from the tether's
  weight (2.3e-4 of it at d = 30 mm); tetherdyn has no such term. tetherdyn is run with
  the gravity ``g (1 - rho pi d^2 / 4 / rhoA)`` and the buoyancy lowered by
  ``m (g - g')`` so that the aerostat's net force ``B - m g`` is unchanged: the same
  weights, forces and inertia in both.
* Aerostat added mass: MoorDyn's Point has ``Ca rho V`` with its buoyancy volume; its
  ``CA`` is set so that this equals ``C_a rho (4/3 pi r^3)`` of the sphere.
* Tether drag: MoorDyn per unstretched length, tetherdyn per stretched length (a relative
  difference of the strain, under 1 %): in (c) MoorDyn's coefficients are multiplied by
  the mean stretch (above); node against quadrature drag (above); off in (a) and (b).
* End tensions: MoorDyn's line tensions are segment values. The winch tension compared
  is the net force on MoorDyn's anchor node (``GetLineNodeForce`` of node 0: segment 0's
  tension plus node 0's half-segment weight), which equals tetherdyn's consistent winch
  reaction; MoorDyn's first-segment
  tension is compared with tetherdyn's first element tension (they differ from the end
  value by ``(w dL / 2) e_z``).
* Mass: lumped in both (tetherdyn ``lumped_mass=True``: row-sum lumping, MoorDyn's node
  masses).

Time stepping: MoorDyn RK4 without internal damping at ``STEP_MARGIN`` of its probed
stability limit (:func:`peer_moordyn.largest_stable_omega_dt`; the axial waves across a
segment bound it); tetherdyn generalized-alpha with adaptive steps (``TOLERANCES``), each
with the compiled and the NumPy element loops (``KERNEL_PATHS``: the compiled path's
start-up, numba's import and the loading of its cached kernels, about 0.5-0.8 s of a
process, is more than it saves on the shorter runs; the table takes the cheapest run).

Every run is its own process (``python peer_moordyn_air.py --worker SPEC OUT``): the table
gives the whole process's wall time (interpreter, imports, set-up, run, output) and the
in-process time of the run. The MoorDyn worker imports numpy, moordyn and the helpers of
``peer_moordyn`` (which load ``tetherdyn.exact``: about 0.5 s in all); the tetherdyn worker
imports the statics (a) or the nonlinear model (b, c). All physical numbers
are passed in the spec, read from the scenario by the parent.

Run ``.venv/bin/pip install -e '.[peers]'`` to install the pinned MoorDyn; without it this
benchmark prints why it is skipped and returns.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from importlib.metadata import version
from pathlib import Path

import numpy as np
from peer_moordyn import (
    GROWTH,
    MOORDYN_VERSION,
    RETRY_MARGIN,
    STEP_MARGIN,
    _LumpedStatic,
    _MoorDynCase,
    _num,
    _Quiet,
    _read_state,
    _sample_times,
    _write_state,
    largest_stable_omega_dt,
)
from timing import best_of, process_floors

SCENARIO = "table1_in_wind"
AIR_DENSITY = 1.225        # kg/m^3: ISA sea level, MoorDyn's one "water" density
WIND_M_S = 10.0            # m/s: uniform wind (MoorDyn current), towards +x
GUST_M_S = 15.0            # m/s: the wind after the gust step in (b)
LENGTH_M = 5000.0          # m: (a) and (b)
GUST_DURATION_S = 600.0    # s: (b)
PAYOUT_START_M = 100.0
PAYOUT_END_M = 1300.0
PAYOUT_RATE_M_S = 1.2
PAYOUT_DURATION_S = (PAYOUT_END_M - PAYOUT_START_M) / PAYOUT_RATE_M_S   # 1000 s
SEGMENTS = (10, 25, 50, 100)
TOLERANCES = (1e-4, 1e-6, 1e-7)   # tetherdyn rtol (atol = rtol x 1 m) of (b) and (c)
KERNEL_PATHS = ("numba", "numpy")  # tetherdyn's element loops: compiled or NumPy, (b), (c)
REF_ELEMENTS = (200, 400)  # refined tetherdyn runs of (b) and (c), Richardson-extrapolated
REF_RTOL = 1e-7
STRETCH_SAMPLES = 13       # (c): lengths (every 100 m of pay-out) of the mean stretch
SAMPLE_S = 1.0             # output sampling of (b) and (c) [s]
KINETIC_CHECK_S = 2.0      # (a): MoorDyn's kinetic energy is checked this often [s]
SETTLE_WINDOW_S = 100.0    # (a): settled when the aerostat moved less than
SETTLE_TOL = 1e-8          #      SETTLE_TOL x L in SETTLE_WINDOW_S
SETTLE_MAX_S = 20000.0     # (a): ... or after this long (reported as not settled)
RHO_INFINITY = 0.9         # tetherdyn's generalized-alpha damping of unresolved modes


# ----------------------------------------------------------------------------- physics
def physical_spec(wind_m_s: float = WIND_M_S) -> dict:
    """The aerostat, tether and air of the comparison (SI), from the scenario.

    The scenario's tether (EA, diameter, drag coefficients) and aerostat (radius, drag and
    added-mass coefficients, mass); the paper's fixed buoyancy; constant density
    ``AIR_DENSITY``; gravity of ``[system]``.
    """
    from tetherdyn.scenario import find_scenario, load_scenario  # noqa: PLC0415 - heavy

    sc = load_scenario(find_scenario(SCENARIO))
    system = sc.build_system()
    p = sc.build_statics(wind_speed_m_s=wind_m_s, system=system)
    t, a = p.tether, p.aerostat
    return {"mass_per_length": t.mass_per_length_kg_m, "ea": t.axial_stiffness_n,
            "diameter": t.diameter_m, "cdn": t.normal_drag_coefficient,
            "cdt": t.tangential_drag_coefficient, "aerostat_mass": a.mass_kg,
            "buoyancy": system.buoyancy, "radius": a.radius_m,
            "cd": float(a.drag.coefficient(np.array(1e6))),
            "ca": a.added_mass_coefficient, "rho": AIR_DENSITY, "g": p.gravity_m_s2,
            "wind": wind_m_s}


def displaced_mass_per_length(spec: dict) -> float:
    """Air displaced by the tether [kg/m]: MoorDyn's tether buoyancy over ``g``."""
    return spec["rho"] * math.pi / 4.0 * spec["diameter"] ** 2


def matched_gravity(spec: dict) -> tuple[float, float]:
    """tetherdyn's ``(g' [m/s^2], B' [N])``: tether weight ``rhoA g'`` equal to MoorDyn's
    ``(rhoA - rho A) g``, aerostat net force ``B' - m g' = B - m g`` unchanged."""
    g = spec["g"]
    gp = g * (1.0 - displaced_mass_per_length(spec) / spec["mass_per_length"])
    return gp, spec["buoyancy"] - spec["aerostat_mass"] * (g - gp)


def tetherdyn_problem(spec: dict, wind_m_s: float, tether_drag: bool):
    """The :class:`~tetherdyn.statics.StaticsProblem` with MoorDyn's physics matched."""
    from tetherdyn.aerodynamics import ConstantDrag  # noqa: PLC0415 - heavy
    from tetherdyn.atmosphere import ConstantAtmosphere  # noqa: PLC0415 - heavy
    from tetherdyn.lift import FixedLift  # noqa: PLC0415 - heavy
    from tetherdyn.statics import StaticsProblem  # noqa: PLC0415 - heavy
    from tetherdyn.tethermodel import Aerostat, HorizontalWind, TetherLine  # noqa: PLC0415

    gp, bp = matched_gravity(spec)
    cdn, cdt = (spec["cdn"], spec["cdt"]) if tether_drag else (0.0, 0.0)
    tether = TetherLine(spec["mass_per_length"], spec["ea"], spec["diameter"], cdn, cdt)
    aerostat = Aerostat(spec["aerostat_mass"], spec["radius"], FixedLift(bp),
                        ConstantDrag(spec["cd"]), spec["ca"])
    return StaticsProblem(tether, aerostat, HorizontalWind.uniform(wind_m_s, 270.0),
                          ConstantAtmosphere(spec["rho"]), gp)


def aerostat_forces(spec: dict, wind_m_s: float) -> tuple[float, float]:
    """``(H, V)`` [N]: the aerostat's drag at rest in the wind and its net vertical force."""
    area = math.pi * spec["radius"] ** 2
    H = 0.5 * spec["rho"] * spec["cd"] * area * wind_m_s * wind_m_s
    return H, spec["buoyancy"] - spec["aerostat_mass"] * spec["g"]


def closed_form(spec: dict, length_m: float, wind_m_s: float = WIND_M_S) -> dict:
    """The continuum elastic catenary (:func:`tetherdyn.exact.elastic_catenary`)."""
    from tetherdyn import exact  # noqa: PLC0415 - heavy

    H, V = aerostat_forces(spec, wind_m_s)
    w = (spec["mass_per_length"] - displaced_mass_per_length(spec)) * spec["g"]
    return exact.elastic_catenary(length_m, w, H, V, spec["ea"])


# ----------------------------------------------------------------------------- MoorDyn
def _md_point(spec: dict) -> tuple[float, float, float]:
    """MoorDyn's aerostat: ``(V [m^3], CdA [m^2], CA)`` for buoyancy, drag, added mass."""
    volume = spec["buoyancy"] / (spec["rho"] * spec["g"])
    sphere = 4.0 / 3.0 * math.pi * spec["radius"] ** 3
    return volume, spec["cd"] * math.pi * spec["radius"] ** 2, spec["ca"] * sphere / volume


def _md_input(spec: dict, length_m: float, n: int, dtm: float, depth: float,
              tether_drag: bool) -> str:
    """MoorDyn input file: anchor at ``z = -depth``, the aerostat a Free point, RK4,
    the wind as a steady current (``Currents 1``: current_profile.txt beside it)."""
    volume, cda, ca = _md_point(spec)
    cdn, cdt = (spec["cdn"], spec["cdt"]) if tether_drag else (0.0, 0.0)
    line = (f"tether  {_num(spec['diameter'])}  {_num(spec['mass_per_length'])}  "
            f"{_num(spec['ea'])}  0  0  {_num(cdn)}  0  {_num(cdt)}  0")
    top = (f"2  Free  0.0  0.0  {_num(length_m - depth)}  {_num(spec['aerostat_mass'])}  "
           f"{_num(volume)}  {_num(cda)}  {_num(ca)}")
    return f"""--------------------- MoorDyn Input File -------------------------------------
tetherdyn peer benchmark: aerostat tether in air, the wind as a current
---------------------- LINE TYPES -----------------------------------------------
TypeName  Diam  Mass/m  EA  BA/-zeta  EI  Cd  Ca  CdAx  CaAx
(name)  (m)  (kg/m)  (N)  (N-s/-)  (N-m^2)  (-)  (-)  (-)  (-)
{line}
---------------------- POINTS ---------------------------------------------------
ID  Attachment  X  Y  Z  M  V  CdA  CA
(#)  (-)  (m)  (m)  (m)  (kg)  (m^3)  (m^2)  (-)
1  Fixed  0.0  0.0  {_num(-depth)}  0.0  0.0  0.0  0.0
{top}
---------------------- LINES ----------------------------------------------------
ID  LineType  AttachA  AttachB  UnstrLen  NumSegs  Outputs
(#)  (name)  (#)  (#)  (m)  (-)  (-)
1  tether  1  2  {_num(length_m)}  {n}  -
---------------------- OPTIONS --------------------------------------------------
{_num(dtm)}  dtM
{_num(depth)}  WtrDpth
{_num(spec["rho"])}  WtrDnsty
{_num(spec["g"])}  g
RK4  tScheme
0  WaveKin
1  Currents
0  writeLog
------------------------- need this line ----------------------------------------
"""


def _current_profile(wind_m_s: float, depth: float) -> str:
    """MoorDyn's steady current profile: the uniform wind along +x at every depth."""
    rows = "\n".join(f"{_num(z)}  {_num(wind_m_s)}  0  0"
                     for z in (-depth - 100.0, 0.5 * -depth, 100.0))
    return f"tetherdyn: the wind as a current\nz  ux  uy  uz\n(m)  (m/s)  (m/s)  (m/s)\n{rows}\n"


def vertical_lumped_state(spec: dict, length_m: float, n: int) -> np.ndarray:
    """Heights (n+1,) [m] of the lumped line's exact static equilibrium without wind.

    The line with MoorDyn's node weights (half segments, air buoyancy subtracted) under the
    aerostat's net force ``B - m g`` at the top: what MoorDyn's static solver gives, the
    current being ignored there.
    """
    _, V = aerostat_forces(spec, 0.0)
    ell = length_m / n
    w_node = (spec["mass_per_length"] - displaced_mass_per_length(spec)) * spec["g"] * ell
    tension = V - w_node * (np.arange(n)[::-1] + 0.5)   # segments, bottom first
    return np.concatenate([[0.0], np.cumsum(ell * (1.0 + tension / spec["ea"]))])


@dataclass
class _MDRun:
    """An open MoorDyn system of the benchmark."""

    md: object
    point: object
    line: object
    work: Path
    depth: float
    n: int
    version: bytes

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """Node positions and velocities (n+1, 3) [m, m/s], winch at the origin."""
        import moordyn  # noqa: PLC0415 - optional peer dependency

        pos = np.array([moordyn.GetLineNodePos(self.line, i) for i in range(self.n + 1)])
        vel = np.array([moordyn.GetLineNodeVel(self.line, i) for i in range(self.n + 1)])
        pos[:, 2] += self.depth
        return pos, vel

    def load(self, pos: np.ndarray, vel: np.ndarray) -> None:
        """Set the state of the nodes (n+1, 3), winch at the origin, by a state file."""
        import moordyn  # noqa: PLC0415 - optional peer dependency

        sh = np.array([0.0, 0.0, -self.depth])
        nodes = np.column_stack([pos + sh, vel])
        blocks = [nodes[:1], nodes[-1:], nodes[1:-1]]
        _write_state(self.work / "state.bin", blocks, self.version)
        moordyn.LoadState(self.md, str(self.work / "state.bin"))


def md_open(spec: dict, length_m: float, n: int, dtm: float, depth: float,
            wind_m_s: float, tether_drag: bool, work: Path) -> _MDRun:
    """Create and initialise (no IC generation) a MoorDyn system in ``work``."""
    import moordyn  # noqa: PLC0415 - optional peer dependency

    (work / "current_profile.txt").write_text(_current_profile(wind_m_s, depth))
    infile = work / "tether.txt"
    infile.write_text(_md_input(spec, length_m, n, dtm, depth, tether_drag))
    md = moordyn.Create(str(infile))
    moordyn.Init_NoIC(md, [], [])
    moordyn.SaveState(md, str(work / "layout.bin"))
    ver, blocks = _read_state(work / "layout.bin")
    if [b.shape for b in blocks] != [(1, 6), (1, 6), (n - 1, 6)]:
        raise RuntimeError(f"unexpected MoorDyn state layout {[b.shape for b in blocks]}")
    return _MDRun(md, moordyn.GetPoint(md, 2), moordyn.GetLine(md, 1), work, depth, n, ver)


def md_step_limit(spec: dict, length_m: float, n: int) -> float:
    """MoorDyn's step [s] at ``STEP_MARGIN`` of its RK4 stability limit (probed)."""
    from tetherdyn.system import table1  # noqa: PLC0415 - heavy

    z = vertical_lumped_state(spec, length_m, n)
    st = _LumpedStatic(length_m, spec["mass_per_length"], spec["ea"], z,
                       np.diff(z) / (length_m / n))
    speed = math.sqrt(spec["ea"] / spec["mass_per_length"])
    c = _MoorDynCase(table1(), length_m, n, 0.0, st, 2.0 * length_m + 100.0, speed,
                     np.zeros(n + 1), np.zeros(n + 1))
    return c.dt(STEP_MARGIN * largest_stable_omega_dt(c))


def _node_masses(spec: dict, length_m: float, n: int) -> np.ndarray:
    """MoorDyn's lumped node masses (n+1,) [kg], the aerostat's (with added mass) on top."""
    m = np.full(n + 1, spec["mass_per_length"] * length_m / n)
    m[0] = m[-1] = 0.5 * m[1]
    m[-1] += spec["aerostat_mass"] + spec["ca"] * spec["rho"] * 4.0 / 3.0 * math.pi \
        * spec["radius"] ** 3
    return m


def md_settle(run: _MDRun, spec: dict, length_m: float, max_s: float = SETTLE_MAX_S,
              tol: float = SETTLE_TOL) -> tuple[float, float, int]:
    """MoorDyn's own dynamics to rest, with kinetic damping.

    Steps of ``KINETIC_CHECK_S``; whenever the kinetic energy has fallen since the last
    check (a peak passed) every velocity is set to zero (dynamic relaxation: the
    undamped high lateral and axial modes, without tether drag, would ring for hours; the
    overdamped pendulum mode of the aerostat in its drag sets the pace). Stops when the
    aerostat moved less than ``tol * length_m`` over ``SETTLE_WINDOW_S``. Returns
    (settling time [s], that last movement / length, number of resets).
    """
    import moordyn  # noqa: PLC0415 - optional peer dependency

    m = _node_masses(spec, length_m, run.n)
    t, ke_prev, resets = 0.0, 0.0, 0
    last = np.array(moordyn.GetPointPos(run.point))
    every = round(SETTLE_WINDOW_S / KINETIC_CHECK_S)
    moved, k = math.inf, 0
    while t < max_s:
        moordyn.Step(run.md, [], [], t, KINETIC_CHECK_S)
        t += KINETIC_CHECK_S
        k += 1
        pos, vel = run.state()
        if not np.all(np.isfinite(pos)):
            raise RuntimeError(f"MoorDyn diverged while settling (t = {t:g} s)")
        ke = float(np.sum(m * np.sum(vel * vel, axis=1)))
        if ke < ke_prev:
            run.load(pos, np.zeros_like(vel))
            resets += 1
            ke = 0.0
        ke_prev = ke
        if k % every == 0:
            moved = float(np.linalg.norm(pos[-1] - last)) / length_m
            last = pos[-1]
            if moved < tol:
                break
    return t, moved, resets


@dataclass(frozen=True)
class Equil:
    """An equilibrium of one code: what is compared, SI."""

    code: str
    segments: int
    top: np.ndarray              # aerostat position (3,) [m]
    winch_tension: float         # |force on the winch| [N]
    first_segment_tension: float # tension of the bottom segment / element [N]
    wall: float                  # in-process time [s]
    note: str = ""
    process: float = math.nan
    kernels: str = ""            # tetherdyn's kernel path


def md_equilibrium(spec: dict, length_m: float, n: int, dtm: float,
                   settle_tol: float = SETTLE_TOL) -> tuple[Equil, np.ndarray]:
    """(a) in MoorDyn: from the vertical lumped state, settled in the current.

    Returns the equilibrium and the node positions (n+1, 3) [m]."""
    import moordyn  # noqa: PLC0415 - optional peer dependency

    work = Path(tempfile.mkdtemp(prefix="tetherdyn-mdair-"))
    out = {}

    def go():
        with _Quiet(work / "console.log"):
            run = md_open(spec, length_m, n, dtm, length_m + 100.0, spec["wind"], False, work)
            z = vertical_lumped_state(spec, length_m, n)
            pos = np.column_stack([np.zeros_like(z), np.zeros_like(z), z])
            run.load(pos, np.zeros_like(pos))
            settled = md_settle(run, spec, length_m, tol=settle_tol)
            pos, _ = run.state()
            out["eq"] = (pos, np.array(moordyn.GetLineNodeForce(run.line, 0)),
                         float(np.linalg.norm(moordyn.GetLineNodeTen(run.line, 0))),
                         settled)
            moordyn.Close(run.md)

    try:
        wall, _, _ = best_of(go, 1)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    pos, pull, t0, (t_settle, moved, resets) = out["eq"]
    note = (f"settled {t_settle:g} s ({resets} resets), last {SETTLE_WINDOW_S:g} s "
            f"moved {moved:.1e} L")
    return Equil("MoorDyn", n, pos[-1], float(np.linalg.norm(pull)), t0, wall, note), pos


def td_equilibrium(spec: dict, length_m: float, n: int, kernels: str | None = None
                   ) -> tuple[Equil, np.ndarray]:
    """(a) in tetherdyn: the finite-element equilibrium (Newton) on ``n`` elements, its
    element loop compiled or in NumPy (``kernels``; default the environment's). The
    in-process time is the solve's: SciPy's linear algebra, which the first banded solve
    would load, is imported before (the whole process's time counts it)."""
    import scipy.linalg  # noqa: PLC0415, F401 - loaded here, not inside the timed solve

    from tetherdyn.statics import solve_equilibrium  # noqa: PLC0415 - heavy

    out = {}

    def go():
        out["eq"] = solve_equilibrium(tetherdyn_problem(spec, spec["wind"], False),
                                      length_m, mesh=n, kernels=kernels)

    wall, _, _ = best_of(go, 1)
    eq = out["eq"]
    return (Equil("tetherdyn", n, eq.position_m[-1], eq.winch_tension_n,
                  float(eq.tension_n[0]), wall, f"{eq.iterations} Newton iterations",
                  kernels=kernels or ""), eq.position_m)


# ---------------------------------------------------------------- (b) and (c): runs
@dataclass(frozen=True)
class Track:
    """A dynamic run of one code: the aerostat's path and what it cost."""

    code: str
    case: str
    segments: int
    step: str                  # step as printed
    wall: float                # in-process time [s]
    t: np.ndarray              # s
    top: np.ndarray            # aerostat position (nt, 3) [m]
    winch: np.ndarray          # |force on the winch| (nt,) [N]
    note: str = ""
    rtol: float = 0.0          # tetherdyn's tolerance
    kernels: str = ""          # tetherdyn's kernel path
    process: float = math.nan


def _deployment(duration_s: float, length_m: float, rate_m_s: float):
    from tetherdyn import deployment  # noqa: PLC0415 - heavy
    from tetherdyn.system import table1  # noqa: PLC0415 - heavy

    s = table1()   # sets only the deployment's scales
    if rate_m_s == 0.0:
        return deployment.hold(s, duration_s, length_m=length_m)
    return deployment.constant_rate(s, rate_m_s, duration_s, initial_length_m=length_m)


def td_track(spec: dict, case: str, n: int, rtol: float, kernels: str | None = None
             ) -> Track:
    """(b) or (c) in tetherdyn: ``NonlinearTether`` with lumped mass, generalized-alpha.

    (b): from its own FE equilibrium in ``spec["wind"]`` at ``LENGTH_M``, in the wind
    ``GUST_M_S``, tether drag off. (c): from its quasi-static pay-out state at
    ``PAYOUT_START_M``, tether drag on. Adaptive steps at ``rtol`` (``atol = rtol x 1 m``).
    ``kernels``: the model's element loops (``"numba"`` or ``"numpy"``; default the
    environment's, :data:`tetherdyn.integrate.DEFAULT_KERNELS`).
    """
    from tetherdyn.nlintegrate import simulate_nonlinear  # noqa: PLC0415 - heavy
    from tetherdyn.nonlinear import NonlinearTether  # noqa: PLC0415 - heavy
    from tetherdyn.statics import solve_equilibrium  # noqa: PLC0415 - heavy

    gust = case == "b"
    duration = GUST_DURATION_S if gust else PAYOUT_DURATION_S
    t_out = _sample_times(duration, SAMPLE_S)
    out = {}

    def go():
        if gust:
            p0 = tetherdyn_problem(spec, spec["wind"], False)
            q0 = solve_equilibrium(p0, LENGTH_M, mesh=n, kernels=kernels).position_m[1:]
            model = NonlinearTether(tetherdyn_problem(spec, GUST_M_S, False),
                                    _deployment(duration, LENGTH_M, 0.0), n,
                                    lumped_mass=True, kernels=kernels)
            initial = (q0, np.zeros_like(q0))
        else:
            model = NonlinearTether(tetherdyn_problem(spec, spec["wind"], case == "c"),
                                    _deployment(duration, PAYOUT_START_M, PAYOUT_RATE_M_S),
                                    n, lumped_mass=True, kernels=kernels)
            initial = None
        out["sol"] = simulate_nonlinear(model, initial, t_eval_s=t_out, rtol=rtol,
                                        atol=rtol, rho_infinity=RHO_INFINITY,
                                        events=())

    wall, _, _ = best_of(go, 1)
    sol = out["sol"]
    if not sol.success or sol.time_s.size != t_out.size:
        raise RuntimeError(f"tetherdyn run ({case}, n={n}) failed: {sol.message}")
    winch = np.asarray(sol.winch_tension_n, dtype=float)
    note = f"{sol.nsteps} steps, {sol.nnewton} solves"
    return Track("tetherdyn", case, n, f"rtol {rtol:g}", wall, sol.time_s,
                 sol.aerostat_position_m, winch, note, rtol, kernels=sol.model.kernels)


def td_start(spec: dict, case: str, n: int) -> np.ndarray:
    """The starting state of (b) or (c) on ``n`` segments: positions and velocities
    (n+1, 6) of the nodes, winch first (tetherdyn's; MoorDyn is given it)."""
    from tetherdyn.nonlinear import NonlinearTether  # noqa: PLC0415 - heavy
    from tetherdyn.statics import solve_equilibrium  # noqa: PLC0415 - heavy

    if case == "b":
        q = solve_equilibrium(tetherdyn_problem(spec, spec["wind"], False), LENGTH_M,
                              mesh=n).position_m
        return np.column_stack([q, np.zeros_like(q)])
    model = NonlinearTether(tetherdyn_problem(spec, spec["wind"], case == "c"),
                            _deployment(PAYOUT_DURATION_S, PAYOUT_START_M, PAYOUT_RATE_M_S),
                            n, lumped_mass=True)
    q, v = model.quasi_static_state()
    z = np.zeros((1, 3))
    return np.column_stack([np.vstack([z, q]), np.vstack([z, v])])


def mean_stretch(spec: dict, n: int, rate_m_s: float = PAYOUT_RATE_M_S) -> float:
    """(c): the tether's mean stretch ``ds/dzeta`` [-], over its length and the pay-out.

    tetherdyn's quasi-static pay-out states (:meth:`NonlinearTether.quasi_static_state`,
    tether drag on) on ``n`` segments at ``STRETCH_SAMPLES`` lengths evenly spaced from
    ``PAYOUT_START_M`` to ``PAYOUT_END_M`` at ``rate_m_s``: the stretched length (the sum
    of the segment lengths) over ``L``, averaged. A property of the model's states, not
    fitted to MoorDyn.
    """
    from tetherdyn.nonlinear import NonlinearTether  # noqa: PLC0415 - heavy

    duration = (PAYOUT_END_M - PAYOUT_START_M) / rate_m_s
    model = NonlinearTether(tetherdyn_problem(spec, spec["wind"], True),
                            _deployment(duration, PAYOUT_START_M, rate_m_s), n,
                            lumped_mass=True)
    ratios = []
    for t in np.linspace(0.0, duration, STRETCH_SAMPLES):
        q, _ = model.quasi_static_state(t)
        nodes = np.vstack([np.zeros((1, 3)), q])
        stretched = float(np.sum(np.linalg.norm(np.diff(nodes, axis=0), axis=1)))
        ratios.append(stretched / (PAYOUT_START_M + rate_m_s * t))
    return float(np.mean(ratios))


def matched_drag(spec: dict, stretch: float) -> dict:
    """``spec`` for MoorDyn in (c): its tether drag coefficients times ``stretch`` (the
    mean stretch), so that its drag per unstretched length is tetherdyn's per stretched
    length at the mean stretch."""
    return dict(spec, cdn=spec["cdn"] * stretch, cdt=spec["cdt"] * stretch)


def md_track(spec: dict, case: str, n: int, dtm: float, start: np.ndarray) -> Track:
    """(b) or (c) in MoorDyn from ``start`` (n+1, 6), RK4 at the step ``dtm`` [s] (at the
    initial length; re-set as the segments grow by ``GROWTH`` in the pay-out)."""
    import moordyn  # noqa: PLC0415 - optional peer dependency

    gust = case == "b"
    duration = GUST_DURATION_S if gust else PAYOUT_DURATION_S
    L0 = LENGTH_M if gust else PAYOUT_START_M
    rate = 0.0 if gust else PAYOUT_RATE_M_S
    depth = L0 + rate * duration + 100.0
    t_out = _sample_times(duration, SAMPLE_S)
    work = Path(tempfile.mkdtemp(prefix="tetherdyn-mdair-"))
    dts = [dtm]
    out = {}

    def go():
        top = np.empty((t_out.size, 3))
        winch = np.empty(t_out.size)
        with _Quiet(work / "console.log"):
            run = md_open(spec, L0, n, dtm, depth, GUST_M_S if gust else spec["wind"],
                          case == "c", work)
            run.load(start[:, :3], start[:, 3:])
            if rate:
                moordyn.SetLineUnstretchedLengthVel(run.line, rate)
            top[0] = start[-1, :3] - [0.0, 0.0, depth]
            winch[0] = math.nan
            l_set = L0
            for i in range(1, t_out.size):
                moordyn.Step(run.md, [], [], t_out[i - 1], t_out[i] - t_out[i - 1])
                top[i] = moordyn.GetPointPos(run.point)
                winch[i] = float(np.linalg.norm(moordyn.GetLineNodeForce(run.line, 0)))
                L = L0 + rate * t_out[i]
                if rate and L > GROWTH * l_set:
                    l_set = L
                    dts.append(dtm * L / L0)
                    moordyn.SetDt(run.md, dts[-1])
            moordyn.Close(run.md)
        top[:, 2] += depth
        if not np.all(np.isfinite(top)):
            raise RuntimeError("diverged")
        out["r"] = (top, winch)

    try:
        wall, _, _ = best_of(go, 1)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    top, winch = out["r"]
    step = f"{dts[0]:.3g}" if len(dts) == 1 else f"{dts[0]:.2g}-{dts[-1]:.2g}"
    note = f"SetDt {len(dts) - 1} times" if rate else ""
    return Track("MoorDyn", case, n, step, wall, t_out, top, winch, note)


def payout_checks(spec: dict, n: int = SEGMENTS[0]) -> None:
    """(c): what the drag matching removes, on ``n`` segments (printed).

    Without tether drag the two codes differ only by the transport terms MoorDyn lacks;
    with MoorDyn's drag coefficients as given (not multiplied by the mean stretch) its
    drag per unstretched length falls short of tetherdyn's per stretched length.
    """
    dtm = md_step_limit(spec, PAYOUT_START_M, n)
    rtol = TOLERANCES[-1]
    md0 = md_track(spec, "c0", n, dtm, td_start(spec, "c0", n))
    td0 = td_track(spec, "c0", n, rtol)
    print(f"  check, N={n}, tether drag off: MoorDyn against tetherdyn (rtol {rtol:g}) "
          f"{track_error(md0, td0):.1e} (the transport terms' whole effect at "
          f"{PAYOUT_RATE_M_S} m/s)")
    td = td_track(spec, "c", n, rtol)
    md = md_track(spec, "c", n, dtm, td_start(spec, "c", n))
    print(f"  check, N={n}, tether drag on, MoorDyn's drag coefficients not matched: "
          f"against tetherdyn {track_error(md, td):.1e} (drag per unstretched length)")


# ----------------------------------------------------------- one run in its own process
def _worker(spec_path: str, out_path: str) -> None:
    """Run the one simulation ``spec_path`` (JSON) describes; write it to ``out_path``."""
    job = json.loads(Path(spec_path).read_text())
    spec, case, n = job["spec"], job["case"], job["segments"]
    if case == "a":
        fn = md_equilibrium if job["code"] == "MoorDyn" else td_equilibrium
        args = (spec, LENGTH_M, n, job["dtm"]) if job["code"] == "MoorDyn" else \
            (spec, LENGTH_M, n, job.get("kernels"))
        eq, _ = fn(*args)
        np.savez(out_path, top=eq.top, meta=json.dumps({
            "winch": eq.winch_tension, "first": eq.first_segment_tension, "wall": eq.wall,
            "note": eq.note}))
        return
    if job["code"] == "MoorDyn":
        tr = md_track(spec, case, n, job["dtm"], np.array(job["start"]))
    else:
        tr = td_track(spec, case, n, job["rtol"], job.get("kernels"))
    np.savez(out_path, t=tr.t, top=tr.top, winch=tr.winch,
             meta=json.dumps({"step": tr.step, "wall": tr.wall, "note": tr.note}))


def run_process(job: dict):
    """One run as a whole process (``python peer_moordyn_air.py --worker``), timed from
    outside: an :class:`Equil` for case (a), a :class:`Track` otherwise."""
    work = Path(tempfile.mkdtemp(prefix="tetherdyn-mdair-job-"))
    try:
        (work / "job.json").write_text(json.dumps(job))
        cmd = [sys.executable, str(Path(__file__).resolve()), "--worker",
               str(work / "job.json"), str(work / "out.npz")]
        t0 = time.perf_counter()
        done = subprocess.run(cmd, capture_output=True, text=True, check=False)
        process = time.perf_counter() - t0
        if done.returncode != 0:
            raise RuntimeError(f"{job['code']} worker ({job['case']}, N={job['segments']}) "
                               "failed:\n" + done.stderr[-3000:])
        with np.load(work / "out.npz") as f:
            data = {k: f[k] for k in f.files}
    finally:
        shutil.rmtree(work, ignore_errors=True)
    meta = json.loads(str(data["meta"]))
    if job["case"] == "a":
        return Equil(job["code"], job["segments"], data["top"], meta["winch"],
                     meta["first"], meta["wall"], meta["note"], process,
                     kernels=job.get("kernels") or "")
    return Track(job["code"], job["case"], job["segments"], meta["step"], meta["wall"],
                 data["t"], data["top"], data["winch"], meta["note"],
                 job.get("rtol", 0.0), kernels=job.get("kernels") or "", process=process)


def moordyn_job(spec: dict, case: str, n: int, dtm: float, start=None):
    """A MoorDyn run as a whole process (retried at ``RETRY_MARGIN`` if it diverges)."""
    job = {"code": "MoorDyn", "case": case, "segments": n, "spec": spec, "dtm": dtm,
           "start": None if start is None else start.tolist()}
    try:
        return run_process(job)
    except RuntimeError:
        job["dtm"] = dtm * RETRY_MARGIN / STEP_MARGIN
        return run_process(job)


# ---------------------------------------------------------------------- evaluation
def equilibrium_error(eq: Equil, cf: dict) -> tuple[float, float]:
    """(|aerostat position - closed form| / L, |winch tension / closed form - 1|)."""
    r = np.array([cf["x_top_m"], 0.0, cf["z_top_m"]])
    return (float(np.linalg.norm(eq.top - r)) / LENGTH_M,
            abs(eq.winch_tension / cf["winch_tension_n"] - 1.0))


def track_error(tr: Track, ref: Track) -> float:
    """(b): largest aerostat position difference over the reference's response amplitude
    (largest displacement from the start); (c): largest difference over ``L(t)``."""
    d = np.linalg.norm(tr.top - ref.top, axis=1)
    if tr.case == "b":
        return float(np.max(d) / np.max(np.linalg.norm(ref.top - ref.top[0], axis=1)))
    return float(np.max(d / (PAYOUT_START_M + PAYOUT_RATE_M_S * tr.t)))


def reference(spec: dict, case: str) -> Track:
    """Tetherdyn at ``REF_ELEMENTS`` (n and 2n) and ``REF_RTOL``, extrapolated in the
    element size (second order: ``(4 r_2n - r_n) / 3``); prints what it cost and the
    estimated error of the finer run."""
    runs = []
    for n in REF_ELEMENTS:
        t0 = time.perf_counter()
        runs.append(td_track(spec, case, n, REF_RTOL))
        print(f"    reference run: tetherdyn n={n} rtol {REF_RTOL:g}, "
              f"{time.perf_counter() - t0:.1f} s ({runs[-1].note})", flush=True)
    coarse, fine = runs
    ref = Track("tetherdyn", case, 0, "extrapolated", math.nan, fine.t,
                (4.0 * fine.top - coarse.top) / 3.0, fine.winch)
    print(f"    reference: Richardson extrapolation; the n={fine.segments} run's own error "
          f"is {track_error(fine, ref):.1e} in the measure below")
    return ref


def _ratio_lines(rows: list[tuple], floor_s: float
                 ) -> tuple[list[str], list[float], list[bool]]:
    """rows: (code, segments, label, error, process, wall). For each MoorDyn row the
    cheapest tetherdyn row at equal or better error: time ratios, whole process and
    in-process. ``floor_s``: the whole-process floor of a Python program importing NumPy
    [s] (:func:`timing.process_floors`); a MoorDyn run shorter than 10 times it is
    marked: no such program can take a tenth of its time. Returns the lines, the
    whole-process ratios and whether each MoorDyn run is under 10 times the floor."""
    out, worst, floored = [], [], []
    for m in (r for r in rows if r[0] == "MoorDyn"):
        ok = [r for r in rows if r[0] == "tetherdyn" and r[3] <= m[3]]
        floored.append(0.1 * m[4] < floor_s)
        below = (f" [10x needs <= {0.1 * m[4]:.3f} s: below the {floor_s:.3f} s floor]"
                 if floored[-1] else "")
        head = (f"  MoorDyn N={m[1]:<3} err {m[3]:.1e} {m[4]:7.2f} s ({m[5]:7.3f} s run)"
                f"{below}")
        if not ok:
            out.append(f"{head}: no tetherdyn run here is as accurate")
            worst.append(math.inf)
            continue
        bp = min(ok, key=lambda r: r[4])
        bi = min(ok, key=lambda r: r[5])
        rp, ri = bp[4] / m[4], bi[5] / m[5]
        worst.append(rp)
        out.append(f"{head} | tetherdyn {bp[2]} err {bp[3]:.1e} {bp[4]:6.2f} s; run "
                   f"{bi[5]:.3f} s ({bi[2]}) | ratio {rp:.3f} process, {ri:.3f} run")
    return out, worst, floored


def _equilibrium_table(runs: list[Equil], cf: dict) -> tuple[list[str], list[tuple]]:
    head = (f"{'code':<16} {'segs':>4} {'process [s]':>11} {'run [s]':>8} "
            f"{'|dr|/L cf':>10} {'|dT|/T cf':>10} {'|dr|/L same':>11} {'|dT|/T same':>11} "
            f"{'|dT0|/T0':>9}  note")
    lines, rows = [head, "-" * len(head)], []
    for e in runs:
        other = next(o for o in runs if o.segments == e.segments and o.code != e.code)
        er, et = equilibrium_error(e, cf)
        same_r = float(np.linalg.norm(e.top - other.top)) / LENGTH_M
        same_t = abs(e.winch_tension / other.winch_tension - 1.0)
        same_0 = abs(e.first_segment_tension / other.first_segment_tension - 1.0)
        code = f"{e.code} {e.kernels}".strip()
        lines.append(f"{code:<16} {e.segments:>4d} {e.process:>11.3f} {e.wall:>8.3f} "
                     f"{er:>10.2e} {et:>10.2e} {same_r:>11.1e} {same_t:>11.1e} "
                     f"{same_0:>9.1e}  {e.note}")
        rows.append((e.code, e.segments, f"n={e.segments} {e.kernels}".strip(), max(er, et),
                     e.process, e.wall))
    return lines, rows


def _track_table(runs: list[Track], ref: Track) -> tuple[list[str], list[tuple]]:
    head = (f"{'code':<16} {'segs':>4} {'step [s] / tol':>16} {'process [s]':>11} "
            f"{'run [s]':>8} {'rest [s]':>8} {'error':>9} {'vs other':>9}  note")
    lines, rows = [head, "-" * len(head)], []
    for r in runs:
        others = [o for o in runs if o.segments == r.segments and o.code != r.code]
        best = min(others, key=lambda o: o.rtol if o.code == "tetherdyn" else 0.0)
        err = track_error(r, ref)
        vs = track_error(r, best) if r.code == "MoorDyn" else math.nan
        vs = f"{vs:.1e}" if r.code == "MoorDyn" else "-"
        code = f"{r.code} {r.kernels}".strip()
        lines.append(f"{code:<16} {r.segments:>4d} {r.step:>16} {r.process:>11.3f} "
                     f"{r.wall:>8.3f} {r.process - r.wall:>8.3f} {err:>9.2e} {vs:>9}  "
                     f"{r.note}")
        label = (f"n={r.segments} rtol {r.rtol:g} {r.kernels}" if r.code == "tetherdyn"
                 else "")
        rows.append((r.code, r.segments, label, err, r.process, r.wall))
    return lines, rows


def main() -> None:
    try:
        import moordyn  # noqa: PLC0415, F401 - optional peer dependency
        md_version = version("moordyn")
    except (ImportError, OSError) as exc:
        print(f"skipped: MoorDyn is not installed ({exc}); install the pinned peer with "
              f"`.venv/bin/pip install -e '.[peers]'` (moordyn=={MOORDYN_VERSION})")
        return
    spec = physical_spec()
    gp, bp = matched_gravity(spec)
    H, V = aerostat_forces(spec, WIND_M_S)
    print(f"tetherdyn's nonlinear tether vs MoorDyn {md_version} in air (scenario "
          f"{SCENARIO}): tether {spec['mass_per_length']} kg/m, EA {spec['ea']:.3g} N, "
          f"d {spec['diameter']} m;\n  aerostat {spec['aerostat_mass']:g} kg, r "
          f"{spec['radius']:g} m, C_D {spec['cd']:g}, C_a {spec['ca']:g}, fixed buoyancy "
          f"{spec['buoyancy'] / 1e3:g} kN; air {spec['rho']} kg/m^3, g {spec['g']} m/s^2; "
          f"wind {WIND_M_S:g} m/s uniform (MoorDyn: a current).")
    print("Matched: g given to MoorDyn; MoorDyn's tether air buoyancy by tetherdyn's g' = "
          f"{gp:.6f} m/s^2 with B' = {bp:.1f} N (same weights and net lift);\n  MoorDyn's "
          "Point volume B/(rho g), CA for the sphere's added mass; lumped masses in both; "
          "tether drag off in (a), (b); no unsteady-wind force (MoorDyn's Point has none).")
    print("Steps: MoorDyn RK4 (no damping) at "
          f"{STEP_MARGIN:.0%} of its probed stability limit; tetherdyn generalized-alpha "
          f"(rho_inf {RHO_INFINITY}) at rtol = atol/m in {TOLERANCES}.\n'process' is the "
          "whole process (python, imports, set-up, run, output), 'run' the in-process "
          "time; one run each on a shared 2-core machine (timings noisy).")
    goal: list[float] = []
    floors = process_floors()
    floor = floors["python + numpy"]
    md_floor: list[bool] = []
    print("Whole-process floors (best of 5): " + ", ".join(
        f"{k} {v:.3f} s" for k, v in floors.items()))

    # (a) equilibrium
    cf = closed_form(spec, LENGTH_M)
    print(f"\n(a) equilibrium at {LENGTH_M:g} m in {WIND_M_S:g} m/s: closed form x_top "
          f"{cf['x_top_m']:.4f} m, z_top {cf['z_top_m']:.4f} m, winch tension "
          f"{cf['winch_tension_n']:.2f} N (H {H:.1f} N, V {V:.1f} N)", flush=True)
    eqs = []
    for n in SEGMENTS:
        dtm = md_step_limit(spec, LENGTH_M, n)
        eqs.append(moordyn_job(spec, "a", n, dtm))
        msg = f"    N={n}: MoorDyn {eqs[-1].process:.2f} s"
        for kernels in KERNEL_PATHS:
            eqs.append(run_process({"code": "tetherdyn", "case": "a", "segments": n,
                                    "spec": spec, "kernels": kernels}))
            msg += f", tetherdyn {kernels} {eqs[-1].process:.2f} s"
        print(msg, flush=True)
    lines, rows = _equilibrium_table(eqs, cf)
    print("error: against the closed form ('cf': aerostat position over L, winch "
          "tension) and between the codes on the same segments ('same');\n|dT0|/T0: "
          "MoorDyn's first-segment tension against tetherdyn's first element tension.")
    print("\n".join(lines))
    rl, w, fl = _ratio_lines(rows, floor)
    print("tetherdyn / MoorDyn time at equal or better accuracy (largest of the two cf "
          "errors):")
    print("\n".join(rl))
    goal += w
    md_floor += fl

    # (b) gust step, (c) pay-out
    for case, L0, title in (
            ("b", LENGTH_M, f"(b) gust step {WIND_M_S:g} -> {GUST_M_S:g} m/s at "
                            f"{LENGTH_M:g} m, {GUST_DURATION_S:g} s"),
            ("c", PAYOUT_START_M, f"(c) pay-out {PAYOUT_START_M:g} -> {PAYOUT_END_M:g} m "
                                  f"at {PAYOUT_RATE_M_S} m/s in {WIND_M_S:g} m/s, tether "
                                  "drag on (MoorDyn's per unstretched length times the "
                                  "mean stretch)")):
        print(f"\n{title}:", flush=True)
        ref = reference(spec, case)
        runs = []
        for n in SEGMENTS:
            dtm = md_step_limit(spec, L0, n)
            md_spec = spec
            if case == "c":
                stretch = mean_stretch(spec, n)
                md_spec = matched_drag(spec, stretch)
                print(f"    N={n}: MoorDyn's tether drag coefficients x {stretch:.6f} "
                      "(mean stretch of tetherdyn's quasi-static pay-out states)")
            runs.append(moordyn_job(md_spec, case, n, dtm, td_start(spec, case, n)))
            msg = f"    N={n}: MoorDyn {runs[-1].process:.2f} s"
            for rtol in TOLERANCES:
                for kernels in KERNEL_PATHS:
                    runs.append(run_process({"code": "tetherdyn", "case": case,
                                             "segments": n, "spec": spec, "rtol": rtol,
                                             "kernels": kernels}))
                    msg += (f", tetherdyn rtol {rtol:g} {kernels} "
                            f"{runs[-1].process:.2f} s")
            print(msg, flush=True)
        lines, rows = _track_table(runs, ref)
        what = ("largest aerostat displacement difference / response amplitude"
                if case == "b" else "largest aerostat position difference / L(t)")
        print(f"error: {what}, against the reference; 'vs other': MoorDyn against "
              "tetherdyn at its tightest tolerance on the same segments;\n'rest': process "
              "- run (interpreter, imports, set-up and output).")
        print("\n".join(lines))
        rl, w, fl = _ratio_lines(rows, floor)
        print("tetherdyn / MoorDyn time at equal or better accuracy:")
        print("\n".join(rl))
        goal += w
        md_floor += fl
        if case == "c":
            payout_checks(spec)
    bad = sum(1 for r in goal if not r <= 0.1)
    floored = sum(md_floor)
    print(f"\nGoal (tetherdyn time <= 0.1 x MoorDyn's at equal accuracy, whole process, "
          f"every case and resolution): met on {len(goal) - bad} of {len(goal)} MoorDyn "
          f"runs; largest ratio {max(goal):.3g}. On {floored} of them a tenth of MoorDyn's "
          f"whole process is below the {floor:.3f} s a Python process importing NumPy "
          "takes: no Python program can meet it there.")


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "--worker":
        _worker(sys.argv[2], sys.argv[3])
    else:
        main()
