"""Side-by-side benchmark against MoorDyn (lumped-mass mooring-line model, PyPI ``moordyn``).

The same physical problem in both codes: the paper's Table 1 aerostat (tether 3.75 kg/m,
aerostat 15 000 kg, buoyancy 500 kN, net lift 352.85 kN) on a vertical tether from a
fixed ground point.

Cases
-----
(a) fixed length L = 100 m, 1000 m, 5000 m: free vibration for 2000 s released from rest
    in the exact first mode shape (small amplitude, 0.1 % of L at the aerostat);
(b) pay-out 100 m -> 1300 m at 1.2 m/s (1000 s, all the pay-out there is), started from a
    consistent moving state (the tether already paying out at 1.2 m/s, the same lateral
    shape at rest).

MoorDyn runs with 10, 25, 50 and 100 segments (``SEGMENTS``), tetherdyn with 10 to 200
elements (``ELEMENTS``) at 20, 40 and 80 steps per period; both write the
aerostat's lateral position and velocity every 0.25 s (``SAMPLE_S``; the first period is
13 s at 100 m and longer above). The first lateral natural frequency is measured from
those samples by one shared function (zero crossings located by cubic Hermite
interpolation of position and velocity; a least-squares fit of the crossing times for
fixed length, one period between alternate crossings for the pay-out) and compared with
the exact continuum frequency of :func:`tetherdyn.exact.natural_frequencies` (for the
pay-out: the exact fixed-length value at the current length, averaged over the same
period).

Every run is its own process (``python peer_moordyn.py --worker SPEC OUT``): the table
gives the whole process's wall time (interpreter, imports, set-up, run, output) and the
in-process time of the run alone (model set-up and time integration). tetherdyn runs
with its compiled and its NumPy kernels (``KERNEL_PATHS``): the compiled path's start-up
(numba's import and the loading of its cached kernels, about 0.5-0.8 s) is more than it
saves on the shorter runs, and the ratios take the cheapest run of either.

How MoorDyn represents the problem
----------------------------------
* "water" density = air density 1.205 kg/m^3; the aerostat is a free point of mass
  15 000 kg and volume ``F_b / (rho_air g)`` (buoyancy 500 kN), no drag, no added mass;
* the tether: the axial stiffness of a real tether. 3.75 kg/m is the mass of a steel wire
  rope of about 30 mm (6-strand, steel core; minimum breaking force about 684 kN, so the
  aerostat's 353 kN is a safety factor of 1.9). Its metallic area is about
  ``m / rho_steel = 3.75 / 7850 = 4.8e-4 m^2`` and the rope's effective modulus (the
  strands' helices make it well below steel's 200 GPa) about 86 GPa, so
  ``EA = 4.1e7 N`` (``EA_WIRE``; strain 0.86 % at the aerostat). Diameter 1 mm for the
  displaced air only (9.5e-7 kg/m, a lightening of 2.5e-7 relative), no bending
  stiffness, drag or added mass; the unstretched length and mass per unstretched length
  are set so that the stretched static tether has the exact length L and mass
  3.75 kg/m x L. The stretch is physics the inextensible exact value does not have: it
  shows as an offset of MoorDyn's converged frequency (printed);
* the initial state (exact static lumped equilibrium plus the lateral shape, and for the
  pay-out the nodes' axial velocities) is written as a MoorDyn state file and loaded;
* time integration: MoorDyn's RK4 without internal damping, at its largest stable step.
  The step is bounded by the axial waves, ``omega_max = 2 sqrt(EA / rhoA) / segment``
  (3300 m/s with the wire's EA); the limit of ``omega_max dt`` is found for each case and
  segment count by bisection on short runs (``PROBE_STEPS`` steps: above the limit the
  axial modes grow by orders of magnitude), and the run uses 99 % of it (a run that
  still diverges is repeated at 95 %). RK2, MoorDyn's default, is not used: without
  damping it is unstable on the imaginary axis, and the internal axial damping it needs
  leaves the lateral modes undamped, where its amplification ``1 + (omega dt)^4 / 8``
  per step grows without bound over the millions of steps of a 2000 s run;
* the pay-out uses MoorDyn's unstretched-length rate (``SetLineUnstretchedLengthVel``),
  which rescales all segments' rest lengths uniformly: the material does not move
  along the tether, so there are no axial-transport (Coriolis, centripetal) terms. The
  step is re-set (``SetDt``) each time the segments have grown 5 %.

Run ``.venv/bin/pip install -e '.[peers]'`` to install the pinned MoorDyn; without it this
benchmark prints why it is skipped and returns.
"""

from __future__ import annotations

import ctypes
import json
import math
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from importlib.metadata import version
from pathlib import Path

import numpy as np
from timing import best_of, process_floors

from tetherdyn import exact
from tetherdyn.system import System, table1

MOORDYN_VERSION = "2.7.2"
LENGTHS_M = (100.0, 1000.0, 5000.0)
DURATION = 2000.0          # s: each fixed-length run
PAYOUT_RATE = 1.2          # m/s
PAYOUT_START = 100.0       # m
PAYOUT_END = 1300.0        # m
PAYOUT_DURATION = (PAYOUT_END - PAYOUT_START) / PAYOUT_RATE   # 1000 s
SAMPLE_S = 0.25            # output sampling of both codes [s]
AMPLITUDE = 1e-3           # lateral amplitude at the aerostat / L
SEGMENTS = (10, 25, 50, 100)         # MoorDyn's resolutions
ELEMENTS = (10, 25, 50, 100, 200)    # tetherdyn's (the cheapest run as accurate is taken)
STEPS_PER_PERIOD = (20, 40, 80)      # tetherdyn's fixed implicit steps per exact period
KERNEL_PATHS = ("numba", "numpy")    # tetherdyn's compiled and NumPy paths, both run
EA_WIRE = 4.1e7            # N: 30 mm steel wire rope, 3.75 kg/m (see the module docstring)
MBF_WIRE = 684e3           # N: its minimum breaking force
TIP_STRAIN = 1e-4          # run_moordyn's default (a near-inextensible tether, the tests')
LINE_DIAMETER = 1e-3       # m
RK4_LIMIT = 2.0 * math.sqrt(2.0)   # RK4 stability limit on the imaginary axis, omega dt
MOORDYN_SCHEME = ("RK4", 0.0)      # MoorDyn time scheme and internal damping (BA/-zeta)
STEP_MARGIN = 0.99         # MoorDyn runs at this fraction of its probed stability limit
RETRY_MARGIN = 0.95        # ... and at this one if the long run still diverges
PROBE_STEPS = 3000         # steps of one stability probe
DEFAULT_OMEGA_DT = 1.0     # run_moordyn's default omega_max dt (well inside the limit)
GROWTH = 1.05              # pay-out: re-set MoorDyn's step when segments grow by 5 %
LATE_LENGTH = 700.0        # m: pay-out accuracy measured from here on
PIECE_GROWTH = 1.25        # pay-out: re-set tetherdyn's step when the tether grows 25 %


# --------------------------------------------------------------- shared measurement
def zero_crossings(t: np.ndarray, x: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Times [s] at which ``x`` changes sign, by cubic Hermite interpolation.

    ``t`` (nt,) [s], ``x`` (nt,) lateral position [m], ``v`` (nt,) its rate [m/s]. On
    each bracketing interval the cubic through ``(x, v)`` at both ends is solved by
    Newton's method started from the linear-interpolation root.
    """
    k = np.nonzero(np.signbit(x[:-1]) != np.signbit(x[1:]))[0]
    h = t[k + 1] - t[k]
    x0, x1 = x[k], x[k + 1]
    m0, m1 = v[k] * h, v[k + 1] * h
    s = x0 / (x0 - x1)
    for _ in range(8):
        h00 = 2 * s**3 - 3 * s**2 + 1
        h10 = s**3 - 2 * s**2 + s
        h01 = -2 * s**3 + 3 * s**2
        h11 = s**3 - s**2
        p = h00 * x0 + h10 * m0 + h01 * x1 + h11 * m1
        dp = ((6 * s**2 - 6 * s) * x0 + (3 * s**2 - 4 * s + 1) * m0
              + (-6 * s**2 + 6 * s) * x1 + (3 * s**2 - 2 * s) * m1)
        s = np.clip(s - p / dp, 0.0, 1.0)
    return t[k] + s * h


def fitted_frequency(crossings: np.ndarray) -> float:
    """Angular frequency [rad/s] from a least-squares line through the crossing times."""
    if crossings.size < 4:
        raise RuntimeError("fewer than two periods of motion: cannot measure a frequency")
    k = np.arange(crossings.size)
    half_period = np.polyfit(k, crossings, 1)[0]
    return math.pi / half_period


def period_frequencies(crossings: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Frequencies [rad/s] over each full period ``[t_k, t_k+2]``: (start, end, omega)."""
    t0, t1 = crossings[:-2], crossings[2:]
    return t0, t1, 2.0 * math.pi / (t1 - t0)


# -------------------------------------------------------------------- run records
@dataclass(frozen=True)
class Run:
    """One simulation: the aerostat's lateral motion and what it cost."""

    code: str
    case: str
    segments: int
    step: str          # step size as printed [s]
    wall: float        # in-process wall time of the run [s] (best of the repeats)
    cpu: float         # in-process CPU time [s]
    t: np.ndarray      # s
    x: np.ndarray      # m
    v: np.ndarray      # m/s
    note: str = ""     # e.g. how often the peer's setters were called
    steps_per_period: int = 0   # tetherdyn: steps per exact first period
    process: float = math.nan   # wall time of the whole process [s] (worker runs)
    omega_dt: float = 0.0       # MoorDyn: omega_max dt used
    kernels: str = ""           # tetherdyn: the kernel path


def _sample_times(duration: float, sample_s: float) -> np.ndarray:
    """Output times ``0, sample_s, ...`` up to ``duration`` [s] (both codes)."""
    n_out = int(math.floor(duration / sample_s + 1e-9))
    return sample_s * np.arange(n_out + 1)


# ------------------------------------------------------------------------ tetherdyn
def run_tetherdyn(system: System, case: str, length: float, n_elements: int,
                  steps_per_period: int, duration: float, rate: float = 0.0,
                  lumped: bool = True, repeats: int = 5, sample_s: float = SAMPLE_S,
                  kernels: str | None = None) -> Run:
    """tetherdyn: ``n_elements`` linear elements, fixed implicit steps of ``T1 / steps_per_period``.

    ``T1`` is the exact first period at the current length. At fixed ``length`` [m] one
    step size serves the whole ``duration`` [s]; for a pay-out at ``rate`` [m/s] the run
    is continued piece by piece, the step re-set from the exact period each time the
    length has grown by ``PIECE_GROWTH`` (as MoorDyn's step is re-set as its segments grow).
    The state is written every ``sample_s`` [s]. ``kernels``: ``"numba"`` or
    ``"numpy"`` (default the environment's, :data:`tetherdyn.integrate.DEFAULT_KERNELS`).
    """
    from tetherdyn import deployment, fem  # noqa: PLC0415 - not needed by MoorDyn's workers
    from tetherdyn.integrate import simulate  # noqa: PLC0415 - heavy, loaded when used
    from tetherdyn.model import Tether  # noqa: PLC0415 - heavy, loaded when used

    s = system.with_reference_length(length)
    if rate == 0.0:
        breaks = [0.0, duration]
    else:
        breaks = [0.0]
        while breaks[-1] < duration:
            L_now = length + rate * breaks[-1]
            breaks.append(min(duration, breaks[-1] + (PIECE_GROWTH - 1.0) * L_now / rate))
    steps = [2.0 * math.pi / exact.natural_frequencies(s, length + rate * tb, 1)[0]
             / steps_per_period for tb in breaks[:-1]]
    t_out = _sample_times(duration, sample_s)

    def go():
        if rate == 0.0:
            dep = deployment.hold(s, duration, length_m=length)
        else:
            dep = deployment.constant_rate(s, rate, duration, initial_length_m=length)
        tether = Tether(dep, mesh=fem.discretize(n_elements), lumped_mass=lumped)
        # L0 = length: the nondimensional mode shape times AMPLITUDE L0, in metres
        q = s.length_to_si(AMPLITUDE * exact.mode_shape(tether.disc.mesh.free_nodes, 1.0,
                                                        s.Ft, s.mt))
        v = np.zeros_like(q)
        xs, vs = [], []
        pieces = zip(zip(breaks[:-1], breaks[1:], strict=True), steps, strict=True)
        for k, ((ta, tb), dt_s) in enumerate(pieces):
            # this piece's samples, framed by its start (the previous piece's last sample
            # is not repeated) and its end (the state carried on to the next piece)
            inside = t_out[(t_out > ta) & (t_out <= tb)] if k else t_out[t_out <= tb]
            head = [ta] if k else []
            tail = [] if inside.size and inside[-1] == tb else [tb]
            t_eval = np.concatenate([head, inside, tail])
            sol = simulate(tether, q, v, t_span_s=(ta, tb), step_s=dt_s, t_eval_s=t_eval,
                           kernels=kernels)
            rows = slice(len(head), len(head) + inside.size)
            xs.append(sol.deflection_m[rows, -1, 0])
            vs.append(sol.velocity_m_s[rows, -1, 0])
            q, v = sol.deflection_m[-1, :, 0], sol.velocity_m_s[-1, :, 0]
        return t_out, np.concatenate(xs), np.concatenate(vs)

    wall, cpu, (t, x, xd) = best_of(go, repeats)
    if t.shape != x.shape:
        raise RuntimeError(f"tetherdyn output {x.shape} does not match the samples {t.shape}")
    step = f"{steps[0]:.3g}" if len(steps) == 1 else f"{steps[0]:.2g}-{steps[-1]:.2g}"
    return Run("tetherdyn", case, n_elements, f"{step} (T/{steps_per_period})", wall, cpu,
               t, x, xd, steps_per_period=steps_per_period, kernels=kernels or "")


# -------------------------------------------------------------------------- MoorDyn
class _Quiet:
    """Send the C library's console output (banner, progress) to a log file."""

    def __init__(self, log: Path):
        self.log = log

    def __enter__(self):
        sys.stdout.flush()
        sys.stderr.flush()
        self.saved = (os.dup(1), os.dup(2))
        self.fd = os.open(self.log, os.O_WRONLY | os.O_CREAT | os.O_APPEND)
        os.dup2(self.fd, 1)
        os.dup2(self.fd, 2)
        return self

    def __exit__(self, *exc):
        ctypes.CDLL(None).fflush(None)
        os.dup2(self.saved[0], 1)
        os.dup2(self.saved[1], 2)
        for fd in (*self.saved, self.fd):
            os.close(fd)
        return False


@dataclass(frozen=True)
class _LumpedStatic:
    """Exact static equilibrium of MoorDyn's lumped vertical line (heights from anchor)."""

    unstretched: float      # m
    mass_per_length: float  # kg per unstretched m
    ea: float               # N
    z: np.ndarray           # node heights (N+1,) [m]
    seg_stretch: np.ndarray # stretched / unstretched segment length (N,)


def _lumped_static(system: System, length: float, n: int, tip_strain: float) -> _LumpedStatic:
    """Unstretched length and mass chosen so the stretched tether is ``length`` long."""
    g, rho = system.gravity, system.air_density
    area = math.pi / 4.0 * LINE_DIAMETER**2
    ea = system.net_lift / tip_strain
    lu = length
    for _ in range(30):
        mu = system.tether_mass_per_length * length / lu
        w = g * (mu - rho * area) * lu / n             # submerged weight of one segment
        tension = system.net_lift - w * (np.arange(n)[::-1] + 0.5)   # segment tensions
        stretch = 1.0 + tension / ea
        lu = length / float(np.mean(stretch))
    z = np.concatenate([[0.0], np.cumsum(lu / n * stretch)])
    return _LumpedStatic(lu, system.tether_mass_per_length * length / lu, ea, z, stretch)


def _num(x: float) -> str:
    """A number for MoorDyn's input file (plain text, full precision)."""
    return f"{float(x):.17g}"


def _input_file(system: System, st: _LumpedStatic, n: int, dtm: float, depth: float,
                scheme: str, damping: float) -> str:
    volume = system.buoyancy / (system.air_density * system.gravity)
    return f"""--------------------- MoorDyn Input File -------------------------------------
tetherdyn peer benchmark: vertical aerostat tether in air
---------------------- LINE TYPES -----------------------------------------------
TypeName  Diam  Mass/m  EA  BA/-zeta  EI  Cd  Ca  CdAx  CaAx
(name)  (m)  (kg/m)  (N)  (N-s/-)  (N-m^2)  (-)  (-)  (-)  (-)
tether  {_num(LINE_DIAMETER)}  {_num(st.mass_per_length)}  {_num(st.ea)}  {damping:g}  0  0  0  0  0
---------------------- POINTS ---------------------------------------------------
ID  Attachment  X  Y  Z  M  V  CdA  CA
(#)  (-)  (m)  (m)  (m)  (kg)  (m^3)  (m^2)  (-)
1  Fixed  0.0  0.0  {_num(-depth)}  0.0  0.0  0.0  0.0
2  Free  0.0  0.0  {_num(st.z[-1] - depth)}  {_num(system.aerostat_mass)}  {_num(volume)}  0.0  0.0
---------------------- LINES ----------------------------------------------------
ID  LineType  AttachA  AttachB  UnstrLen  NumSegs  Outputs
(#)  (name)  (#)  (#)  (m)  (-)  (-)
1  tether  1  2  {_num(st.unstretched)}  {n}  -
---------------------- OPTIONS --------------------------------------------------
{_num(dtm)}  dtM
{_num(depth)}  WtrDpth
{_num(system.air_density)}  WtrDnsty
{_num(system.gravity)}  g
{scheme}  tScheme
0  writeLog
------------------------- need this line ----------------------------------------
"""


def _write_state(path: Path, blocks: list[np.ndarray], version: bytes) -> None:
    """MoorDyn binary state file: header, then (rows, cols, values) per entity."""
    data = b"".join(struct.pack("<QQ", *b.shape) + np.ascontiguousarray(b, "<f8").tobytes()
                    for b in blocks)
    with open(path, "wb") as f:
        f.write(b"MoorDyn" + version)
        f.write(struct.pack("<QQ", len(data) // 8 + 1, len(blocks)))
        f.write(data)


def _read_state(path: Path) -> tuple[bytes, list[np.ndarray]]:
    raw = Path(path).read_bytes()
    if raw[:7] != b"MoorDyn":
        raise RuntimeError("unexpected MoorDyn state file header")
    version = raw[7:9]
    _, count = struct.unpack("<QQ", raw[9:25])
    off, blocks = 25, []
    for _ in range(count):
        rows, cols = struct.unpack("<QQ", raw[off:off + 16])
        off += 16
        vals = np.frombuffer(raw[off:off + 8 * rows * cols], "<f8").reshape(rows, cols)
        off += 8 * rows * cols
        blocks.append(vals.copy())
    if off != len(raw):
        raise RuntimeError("MoorDyn state file layout not understood")
    return version, blocks


@dataclass(frozen=True)
class _MoorDynCase:
    """Everything a MoorDyn run of one case needs before the library is called."""

    system: System
    length: float           # m (initial length of a pay-out)
    n: int                  # segments
    rate: float             # m/s
    st: _LumpedStatic
    depth: float            # m: "water" depth, the anchor at z = -depth
    speed: float            # m/s: axial wave speed sqrt(EA / rhoA)
    x_nodes: np.ndarray     # initial lateral positions of the N+1 nodes [m]
    vz_nodes: np.ndarray    # initial axial velocities [m/s]

    def dt(self, omega_dt: float, unstretched: float | None = None) -> float:
        """MoorDyn's step [s] for ``omega_max dt = omega_dt`` at a rest length [m]."""
        seg = (self.st.unstretched if unstretched is None else unstretched) / self.n
        return omega_dt * seg / (2.0 * self.speed)


def _moordyn_case(system: System, length: float, n: int, duration: float, rate: float,
                  tip_strain: float) -> _MoorDynCase:
    st = _lumped_static(system, length, n, tip_strain)
    shape = exact.mode_shape(np.clip(st.z / st.z[-1], 0.0, 1.0),
                             system.length_to_nondim(length), system.Ft, system.mt)
    return _MoorDynCase(system, length, n, rate, st,
                        depth=2.0 * (length + abs(rate) * duration) + 100.0,
                        speed=math.sqrt(st.ea / st.mass_per_length),
                        x_nodes=AMPLITUDE * length * shape, vz_nodes=rate * st.z / st.z[-1])


def _moordyn_start(moordyn, c: _MoorDynCase, work: Path, dtm: float):
    """Create a MoorDyn system at step ``dtm`` [s] in the case's initial state:
    (system, aerostat point, line)."""
    infile = work / "tether.txt"
    infile.write_text(_input_file(c.system, c.st, c.n, dtm, c.depth, *MOORDYN_SCHEME))
    md = moordyn.Create(str(infile))
    moordyn.Init_NoIC(md, [], [])
    moordyn.SaveState(md, str(work / "layout.bin"))
    version, blocks = _read_state(work / "layout.bin")
    # layout: one 6-column block per point (fixed, free), then the line's internal
    # nodes (N-1 rows): position and velocity
    if [b.shape for b in blocks] != [(1, 6), (1, 6), (c.n - 1, 6)]:
        raise RuntimeError(f"unexpected MoorDyn state layout {[b.shape for b in blocks]}")
    zz = c.st.z - c.depth
    nodes = np.column_stack([c.x_nodes, np.zeros_like(zz), zz,
                             np.zeros_like(zz), np.zeros_like(zz), c.vz_nodes])
    blocks[1][0] = nodes[-1]
    blocks[2][:] = nodes[1:-1]
    _write_state(work / "initial.bin", blocks, version)
    moordyn.LoadState(md, str(work / "initial.bin"))
    return md, moordyn.GetPoint(md, 2), moordyn.GetLine(md, 1)


def _probe_stable(moordyn, c: _MoorDynCase, work: Path, omega_dt: float) -> bool:
    """Whether ``PROBE_STEPS`` fixed-length steps at ``omega_dt`` leave the axial state
    near its static equilibrium (above the limit the axial modes grow without bound)."""
    dtm = c.dt(omega_dt)
    try:
        with _Quiet(work / "console.log"):
            md, _, line = _moordyn_start(moordyn, c, work, dtm)
            try:
                moordyn.Step(md, [], [], 0.0, PROBE_STEPS * dtm)
                z = np.array([moordyn.GetLineNodePos(line, i)[2] for i in range(c.n + 1)])
            finally:
                moordyn.Close(md)
    except RuntimeError:
        return False
    dz = np.abs(z - (c.st.z - c.depth))
    return bool(np.all(np.isfinite(z)) and np.max(dz) < 1e-3 * c.st.unstretched / c.n)


_LIMITS: dict[tuple, float] = {}


def largest_stable_omega_dt(c: _MoorDynCase, tol: float = 2e-3) -> float:
    """MoorDyn's stability limit of ``omega_max dt`` for this case (bisection on probes)."""
    import moordyn  # noqa: PLC0415 - optional peer dependency

    key = (c.length, c.n, c.st.ea)
    if key in _LIMITS:
        return _LIMITS[key]
    work = Path(tempfile.mkdtemp(prefix="tetherdyn-moordyn-probe-"))
    try:
        lo, hi = 0.5 * RK4_LIMIT, 1.5 * RK4_LIMIT
        if not _probe_stable(moordyn, c, work, lo) or _probe_stable(moordyn, c, work, hi):
            raise RuntimeError("MoorDyn stability probe: no limit between "
                               f"{lo:.2f} and {hi:.2f}")
        while hi - lo > tol * lo:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _probe_stable(moordyn, c, work, mid) else (lo, mid)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    _LIMITS[key] = lo
    return lo


def run_moordyn(system: System, case: str, length: float, n_segments: int,
                duration: float, rate: float = 0.0, tip_strain: float = TIP_STRAIN,
                repeats: int = 1, omega_dt: float | None = DEFAULT_OMEGA_DT,
                sample_s: float = SAMPLE_S) -> Run:
    """MoorDyn: ``n_segments`` segments, RK4 at ``omega_max dt = omega_dt``.

    ``length`` [m] (initial length for a pay-out at ``rate`` [m/s]), ``duration`` [s],
    ``tip_strain``: the tether's strain at the aerostat, which sets EA; ``omega_dt``:
    ``omega_max dt``, None for ``STEP_MARGIN`` times the probed stability limit (the
    benchmark's runs); the default, well inside the limit, keeps MoorDyn's time error
    out of comparisons of the discrete string (near the limit its frequency moves by a
    few 1e-5 at 5 segments). Output every ``sample_s``.
    """
    import moordyn  # noqa: PLC0415 - optional peer dependency

    c = _moordyn_case(system, length, n_segments, duration, rate, tip_strain)
    if omega_dt is None:
        omega_dt = STEP_MARGIN * largest_stable_omega_dt(c)
    t_out = _sample_times(duration, sample_s)
    rate_u = rate * c.st.unstretched / length
    work = Path(tempfile.mkdtemp(prefix="tetherdyn-moordyn-"))
    log = work / "console.log"
    dtms = [c.dt(omega_dt)]

    def go():
        del dtms[1:]
        n_out = t_out.size - 1
        xs, vs = np.empty(n_out + 1), np.empty(n_out + 1)
        with _Quiet(log):
            md, point, line = _moordyn_start(moordyn, c, work, dtms[0])
            if rate != 0.0:
                moordyn.SetLineUnstretchedLengthVel(line, rate_u)
            xs[0], vs[0] = c.x_nodes[-1], 0.0
            lu_set = c.st.unstretched
            for i in range(1, n_out + 1):
                moordyn.Step(md, [], [], t_out[i - 1], t_out[i] - t_out[i - 1])
                xs[i] = moordyn.GetPointPos(point)[0]
                vs[i] = moordyn.GetPointVel(point)[0]
                if rate != 0.0:
                    lu = c.st.unstretched + rate_u * t_out[i]
                    if lu > GROWTH * lu_set:
                        lu_set = lu
                        dtms.append(c.dt(omega_dt, lu))
                        moordyn.SetDt(md, dtms[-1])
            moordyn.Close(md)
        if not (np.all(np.isfinite(xs))
                and np.max(np.abs(xs)) < 10.0 * AMPLITUDE * (length + abs(rate) * duration)):
            raise RuntimeError(f"diverged (largest |x| {np.max(np.abs(xs)):.3g} m)")
        return t_out, xs, vs

    try:
        wall, cpu, (t, x, v) = best_of(go, repeats)
    except RuntimeError as exc:
        tail = log.read_text(errors="replace")[-2000:] if log.exists() else ""
        raise RuntimeError(f"MoorDyn run ({case}, N={n_segments}) failed: {exc}\n"
                           f"MoorDyn's console output ends with:\n{tail}") from exc
    finally:
        shutil.rmtree(work, ignore_errors=True)
    step = f"{dtms[0]:.3g}" if len(dtms) == 1 else f"{dtms[0]:.2g}-{dtms[-1]:.2g}"
    note = (f"SetLineUnstretchedLengthVel called once, SetDt {len(dtms) - 1} times"
            if rate != 0.0 else "")
    return Run("MoorDyn", case, n_segments, step, wall, cpu, t, x, v, note,
               omega_dt=omega_dt)


# ----------------------------------------------------------- one run in its own process
def _worker(spec_path: str, out_path: str) -> None:
    """Run the one simulation ``spec_path`` (JSON) describes; write it to ``out_path``."""
    spec = json.loads(Path(spec_path).read_text())
    system = table1()
    if spec["code"] == "MoorDyn":
        run = run_moordyn(system, spec["case"], spec["length"], spec["segments"],
                          spec["duration"], rate=spec["rate"], tip_strain=spec["tip_strain"],
                          omega_dt=spec["omega_dt"], sample_s=spec["sample_s"])
    else:
        run = run_tetherdyn(system, spec["case"], spec["length"], spec["segments"],
                            spec["steps_per_period"], spec["duration"], rate=spec["rate"],
                            repeats=1, sample_s=spec["sample_s"],
                            kernels=spec.get("kernels"))
    np.savez(out_path, t=run.t, x=run.x, v=run.v,
             meta=json.dumps({"step": run.step, "wall": run.wall, "cpu": run.cpu,
                              "note": run.note, "omega_dt": run.omega_dt}))


def run_process(code: str, case: str, length: float, segments: int, duration: float,
                rate: float = 0.0, *, steps_per_period: int = 0, tip_strain: float = 0.0,
                omega_dt: float = 0.0, sample_s: float = SAMPLE_S,
                kernels: str | None = None) -> Run:
    """One run as a whole process (``python peer_moordyn.py --worker``), timed from outside."""
    spec = {"code": code, "case": case, "length": length, "segments": segments,
            "duration": duration, "rate": rate, "steps_per_period": steps_per_period,
            "tip_strain": tip_strain, "omega_dt": omega_dt, "sample_s": sample_s,
            "kernels": kernels}
    work = Path(tempfile.mkdtemp(prefix="tetherdyn-peer-"))
    try:
        (work / "spec.json").write_text(json.dumps(spec))
        cmd = [sys.executable, str(Path(__file__).resolve()), "--worker",
               str(work / "spec.json"), str(work / "out.npz")]
        t0 = time.perf_counter()
        done = subprocess.run(cmd, capture_output=True, text=True, check=False)
        process = time.perf_counter() - t0
        if done.returncode != 0:
            raise RuntimeError(f"{code} worker ({case}, N={segments}) failed:\n"
                               + done.stderr[-3000:])
        with np.load(work / "out.npz") as f:
            t, x, v = f["t"], f["x"], f["v"]
            meta = json.loads(str(f["meta"]))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return Run(code, case, segments, meta["step"], meta["wall"], meta["cpu"], t, x, v,
               meta["note"], steps_per_period=steps_per_period, process=process,
               omega_dt=meta["omega_dt"], kernels=kernels or "")


def moordyn_process(system: System, case: str, length: float, n: int, duration: float,
                    rate: float = 0.0) -> Run:
    """MoorDyn with the wire's EA at its largest stable step, as a whole process."""
    strain = system.net_lift / EA_WIRE
    c = _moordyn_case(system, length, n, duration, rate, strain)
    limit = largest_stable_omega_dt(c)
    try:
        return run_process("MoorDyn", case, length, n, duration, rate, tip_strain=strain,
                           omega_dt=STEP_MARGIN * limit)
    except RuntimeError:
        return run_process("MoorDyn", case, length, n, duration, rate, tip_strain=strain,
                           omega_dt=RETRY_MARGIN * limit)


# ---------------------------------------------------------------------- evaluation
@dataclass(frozen=True)
class Result:
    """A run with its measured and exact frequencies [rad/s] and relative error."""

    run: Run
    measured: float
    exact: float
    error: float      # fixed length: relative error; pay-out: largest |drift|


def evaluate_fixed(run: Run, system: System, length: float) -> Result:
    """Fitted frequency over the whole run against the exact value at ``length`` [m]."""
    w = fitted_frequency(zero_crossings(run.t, run.x, run.v))
    w_ex = float(exact.natural_frequencies(system, length, 1)[0])
    return Result(run, w, w_ex, w / w_ex - 1.0)


def evaluate_payout(run: Run, system: System) -> tuple[Result, np.ndarray, np.ndarray]:
    """Per-period frequency against the exact fixed-length value at the current length.

    Each full period ``[t_k, t_k+2]`` between alternate zero crossings gives
    ``2 pi / (t_k+2 - t_k)``, the period-mean of the instantaneous frequency; it is
    compared with the exact fixed-length frequency averaged over the same period
    (3-point Gauss-Legendre in time) at ``L(t) = 100 m + 1.2 m/s t``.
    Returns the result (measured and exact at the last period; error = largest
    ``|drift|`` once the tether is longer than ``LATE_LENGTH``), the period mid-times
    [s] and the drifts. Early in the pay-out both codes, at every resolution, drift by
    about -5e-5: the tether paying out at short length is not quite quasi-static
    (its frequency changes by ``v / L`` per second relative); that part is physics, not
    discretisation error, and is left out of the accuracy measure.
    """
    t0, t1, w = period_frequencies(zero_crossings(run.t, run.x, run.v))
    nodes, weights = np.polynomial.legendre.leggauss(3)
    w_ex = np.zeros_like(w)
    for xi, wi in zip(nodes, weights, strict=True):
        tq = 0.5 * (t0 + t1) + 0.5 * (t1 - t0) * xi
        lq = PAYOUT_START + PAYOUT_RATE * tq
        w_ex += 0.5 * wi * np.array([exact.natural_frequencies(system, float(L), 1)[0]
                                     for L in lq])
    drift = w / w_ex - 1.0
    tm = 0.5 * (t0 + t1)
    late = PAYOUT_START + PAYOUT_RATE * tm >= LATE_LENGTH
    return Result(run, float(w[-1]), float(w_ex[-1]), float(np.max(np.abs(drift[late])))), \
        tm, drift


def _table(rows: list[Result], payout: bool) -> list[str]:
    err_name = f"|drift|>{LATE_LENGTH:g}m" if payout else "rel. error"
    head = (f"{'case':<24} {'code':<16} {'segs':>5} {'step [s]':>20} {'w.dt':>5} "
            f"{'process [s]':>11} {'run [s]':>8} "
            f"{'omega [rad/s]':>14} {'exact [rad/s]':>14} {err_name:>12}")
    out = [head, "-" * len(head)]
    for r in rows:
        wdt = f"{r.run.omega_dt:.3f}" if r.run.omega_dt else "-"
        code = f"{r.run.code} {r.run.kernels}".strip()
        out.append(f"{r.run.case:<24} {code:<16} {r.run.segments:>5d} "
                   f"{r.run.step:>20} {wdt:>5} {r.run.process:>11.3f} {r.run.wall:>8.3f} "
                   f"{r.measured:>14.8f} {r.exact:>14.8f} {r.error:>+12.2e}")
    return out


def _ratios(rows: list[Result], floor_s: float) -> tuple[list[str], list[float], int]:
    """For each MoorDyn run: the cheapest tetherdyn run at equal or better accuracy, and
    tetherdyn time / MoorDyn time, whole process and in-process (each the cheapest).
    ``floor_s`` [s]: the whole process of a Python program importing NumPy
    (:func:`timing.process_floors`); a MoorDyn run under 10 times it is marked and
    counted (the third value): no Python program can take a tenth of its time."""
    out, worst, floored = [], [], 0
    for m in (r for r in rows if r.run.code == "MoorDyn"):
        ok = [t for t in rows if t.run.code == "tetherdyn" and t.run.case == m.run.case
              and abs(t.error) <= abs(m.error)]
        label = f"  {m.run.case:<24} MoorDyn N={m.run.segments:<3} |err| {abs(m.error):.1e}"
        if 0.1 * m.run.process < floor_s:
            floored += 1
            label += f" [10x needs <= {0.1 * m.run.process:.3f} s: below the floor]"
        if not ok:
            out.append(f"{label}: no tetherdyn run here is as accurate")
            worst.append(math.inf)
            continue
        bp = min(ok, key=lambda r: r.run.process)
        bi = min(ok, key=lambda r: r.run.wall)
        rp, ri = bp.run.process / m.run.process, bi.run.wall / m.run.wall
        worst.append(rp)
        out.append(f"{label} {m.run.process:8.2f} s ({m.run.wall:8.2f} s run) | tetherdyn "
                   f"n={bp.run.segments} T/{bp.run.steps_per_period} {bp.run.kernels} |err| "
                   f"{abs(bp.error):.1e} {bp.run.process:6.2f} s ({bi.run.wall:6.3f} s run"
                   f", n={bi.run.segments} T/{bi.run.steps_per_period} {bi.run.kernels}) | "
                   f"ratio {rp:.4f} "
                   f"process ({1 / rp:.0f}x less), {ri:.5f} run ({1 / ri:.0f}x less)")
    return out, worst, floored


def _moordyn_limit(rows: list[Result]) -> str:
    """MoorDyn's error extrapolated to N -> inf (Richardson, order 2, finest two): its
    model offset (the stretch)."""
    rs = sorted((r for r in rows if r.run.code == "MoorDyn"), key=lambda r: r.run.segments)
    if len(rs) < 2:
        return "-"
    q = (rs[-1].run.segments / rs[-2].run.segments) ** 2
    return f"{(q * rs[-1].error - rs[-2].error) / (q - 1.0):+.1e}"


def _case_runs(system: System, case: str, length: float, duration: float,
               rate: float) -> list[Run]:
    runs = []
    for n in SEGMENTS:
        runs.append(moordyn_process(system, case, length, n, duration, rate))
        print(f"    MoorDyn   N={n:<3} {runs[-1].process:8.2f} s", flush=True)
    for n in ELEMENTS:
        for spp in STEPS_PER_PERIOD:
            for kernels in KERNEL_PATHS:
                runs.append(run_process("tetherdyn", case, length, n, duration, rate,
                                        steps_per_period=spp, kernels=kernels))
                print(f"    tetherdyn n={n:<3} T/{spp} {kernels:5s} "
                      f"{runs[-1].process:6.2f} s", flush=True)
    return runs


def main() -> None:
    try:
        import moordyn  # noqa: PLC0415, F401 - optional peer dependency
        md_version = version("moordyn")
    except (ImportError, OSError) as exc:
        print(f"skipped: MoorDyn is not installed ({exc}); install the pinned peer with "
              f"`.venv/bin/pip install -e '.[peers]'` (moordyn=={MOORDYN_VERSION})")
        return
    system = table1()
    strain = system.net_lift / EA_WIRE
    print(f"tetherdyn vs MoorDyn {md_version} on the Table 1 system: tether "
          f"{system.tether_mass_per_length} kg/m, aerostat {system.aerostat_mass:g} kg, "
          f"buoyancy {system.buoyancy / 1e3:g} kN, net lift {system.net_lift / 1e3:.2f} kN")
    print("Model differences:\n"
          f"  MoorDyn: lumped node masses; an elastic tether, EA {EA_WIRE:.3g} N (a 30 mm "
          "steel wire rope of 3.75 kg/m: metallic area\n    3.75/7850 = 4.8e-4 m^2 x rope "
          f"modulus about 86 GPa; breaking force about {MBF_WIRE / 1e3:.0f} kN), strain "
          f"{strain:.2%} at the aerostat;\n    rest length and mass/length set so that the "
          "stretched static tether has the exact length and mass;\n    pay-out by "
          "rescaling all rest lengths: no material moves along the tether, no "
          "axial-transport terms.\n"
          "  tetherdyn: inextensible tether, linear elements with lumped mass (the same "
          "discrete string), material\n    moving along the tether during pay-out "
          "(Coriolis, centripetal and mass-inflow terms).\n"
          "  Neither: drag, added mass, bending stiffness or damping.")
    print(f"Steps: MoorDyn {MOORDYN_SCHEME[0]} (no damping) at {STEP_MARGIN:.0%} of its "
          "stability limit of omega_max dt, probed per case and N (column w.dt;\n"
          "  omega_max = 2 sqrt(EA/rhoA) / segment, the axial waves; RK4's limit on the "
          f"imaginary axis is {RK4_LIMIT:.3f});\n"
          "  tetherdyn 2-stage Gauss (order 4, implicit) at "
          + ", ".join(map(str, STEPS_PER_PERIOD)) + " steps per exact first period on "
          + ", ".join(map(str, ELEMENTS)) + " elements "
          "(re-set every 25 % of growth in the pay-out).\n"
          f"Output: both codes every {SAMPLE_S:g} s. Times: 'process' is the whole process "
          "(python, imports, set-up, run, output),\n  'run' the in-process time of the "
          "simulation; one run each, on a shared machine (timings are noisy).")

    results: list[Result] = []
    for L in LENGTHS_M:
        case = f"(a) L = {L:g} m"
        print(f"  running {case} for {DURATION:g} s ...", flush=True)
        results += [evaluate_fixed(r, system, L)
                    for r in _case_runs(system, case, L, DURATION, 0.0)]
    fixed = list(results)
    case = f"(b) pay-out {PAYOUT_START:g}->{PAYOUT_END:g} m"
    print(f"  running {case} for {PAYOUT_DURATION:g} s ...", flush=True)
    payout = [evaluate_payout(r, system)[0]
              for r in _case_runs(system, case, PAYOUT_START, PAYOUT_DURATION, PAYOUT_RATE)]

    print(f"\n(a) Fixed length, free vibration for {DURATION:g} s from the exact first mode "
          f"shape (aerostat amplitude {AMPLITUDE:g} L):")
    print("\n".join(_table(fixed, payout=False)))
    for L in LENGTHS_M:
        rows = [r for r in fixed if r.run.case == f"(a) L = {L:g} m"]
        print(f"  L = {L:g} m: MoorDyn's error extrapolated to N->inf "
              f"{_moordyn_limit(rows)} (the stretch of the real tether)")
    print(f"\n(b) Pay-out at {PAYOUT_RATE} m/s for {PAYOUT_DURATION:g} s from a consistent "
          "moving state; omega and exact at the last full period;\n    error = largest "
          "|per-period frequency / exact fixed-length frequency at the current length - 1|"
          f" once L >= {LATE_LENGTH:g} m:")
    print("\n".join(_table(payout, payout=True)))
    for r in payout:
        if r.run.note:
            print(f"  MoorDyn N={r.run.segments}: {r.run.note}")
    floors = process_floors()
    floor = floors["python + numpy"]
    print("\nWhole-process floors (best of 5): " + ", ".join(
        f"{k} {v:.3f} s" for k, v in floors.items()))
    lines, worst, floored = _ratios(fixed + payout, floor)
    print("\ntetherdyn time / MoorDyn time at equal or better frequency accuracy (the "
          "cheapest tetherdyn run whose |error|\ndoes not exceed MoorDyn's; whole process, "
          "and in-process run alone):")
    print("\n".join(lines))
    bad = sum(1 for w in worst if not w <= 0.1)
    print(f"Goal (ratio <= 0.1, whole process, every case): met on {len(worst) - bad} of "
          f"{len(worst)} MoorDyn runs; largest ratio {max(worst):.3f}. On {floored} of them "
          f"a tenth of MoorDyn's whole process is below the {floor:.3f} s a Python process "
          "importing NumPy takes: no Python program can meet it there.")


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "--worker":
        _worker(sys.argv[2], sys.argv[3])
    else:
        main()
