"""Side-by-side benchmark against MoorDyn (lumped-mass mooring-line model, PyPI ``moordyn``).

The same physical problem in both codes: the paper's Table 1 aerostat (tether 3.75 kg/m,
aerostat 15 000 kg, buoyancy 500 kN) on a vertical tether from a fixed ground point.

Cases
-----
(a) fixed length L = 100 m, 1000 m, 5000 m: free vibration released from rest in the
    exact first mode shape (small amplitude, 0.1 % of L at the aerostat);
(b) pay-out from 100 m at 1.2 m/s for 1000 s, started from a consistent moving state
    (the tether already paying out at 1.2 m/s, the same lateral shape at rest).

For each run the first lateral natural frequency is measured from the aerostat's lateral
motion by one shared function (zero crossings located by cubic Hermite interpolation of
position and velocity; a least-squares fit of the crossing times for fixed length, one
period between alternate crossings for the pay-out) and compared with the exact
continuum frequency of :func:`tetherdyn.exact.natural_frequencies` (for the pay-out: the
exact fixed-length value at the current length, averaged over the same period).

How MoorDyn represents the problem
----------------------------------
* "water" density = air density 1.205 kg/m^3; the aerostat is a free point of mass
  15 000 kg and volume ``F_b / (rho_air g)`` (buoyancy 500 kN), no drag, no added mass;
* the tether: diameter 1 mm (its displaced air, 9.5e-7 kg/m, lightens its weight by
  2.5e-7 relative; with 1 cm the frequency at 5000 m moves by about 7e-6), EA chosen for
  a strain of 1e-4 at the aerostat (the stretch then shifts MoorDyn's converged
  frequency by a few 1e-6; the benchmark also runs a 10x softer tether), no bending stiffness,
  drag or added mass; the unstretched length and mass per unstretched length are set so
  that the stretched static tether has the exact length L and mass 3.75 kg/m x L;
* the initial state (exact static lumped equilibrium plus the lateral shape, and for the
  pay-out the nodes' axial velocities) is written as a MoorDyn state file and loaded;
* time integration, with the step set by the axial wave speed ``sqrt(EA / rhoA)`` across
  a segment (``omega_max = 2 sqrt(EA / rhoA) / segment``): at fixed length MoorDyn's
  default 2nd-order Runge-Kutta with critical internal damping of the axial waves
  (BA = -1; it does not touch the lateral motion) at ``omega_max dt = 0.6 x 2 sqrt(2)``
  = 1.70, inside RK2's limit 2 for critically damped waves (0.8 x 2 sqrt(2) diverges).
  During the pay-out internal damping must be off (it acts on the pay-out's own stretch
  rate and would add a tension ``zeta sqrt(EA rhoA) v / N``, percent-level), so there
  MoorDyn's RK4, stable without damping, at ``omega_max dt = 0.8 x 2 sqrt(2)`` (its
  limit on the imaginary axis is 2 sqrt(2)), the step re-set (rarely) each time the
  segments have grown 5 %;
* the pay-out uses MoorDyn's unstretched-length rate (``SetLineUnstretchedLengthVel``),
  which rescales all segments' rest lengths uniformly: the material does not move
  along the tether, so there are no axial-transport (Coriolis, centripetal) terms.

Run ``.venv/bin/pip install -e '.[peers]'`` to install the pinned MoorDyn; without it this
benchmark prints why it is skipped and returns.
"""

from __future__ import annotations

import ctypes
import math
import os
import shutil
import struct
import sys
import tempfile
from dataclasses import dataclass
from importlib.metadata import version
from pathlib import Path

import numpy as np
from timing import best_of

from tetherdyn import deployment, exact, fem
from tetherdyn.integrate import simulate
from tetherdyn.model import Tether
from tetherdyn.system import System, table1

MOORDYN_VERSION = "2.7.2"
LENGTHS_M = (100.0, 1000.0, 5000.0)
PAYOUT_RATE = 1.2          # m/s
PAYOUT_START = 100.0       # m
PAYOUT_DURATION = 1000.0   # s
AMPLITUDE = 1e-3           # lateral amplitude at the aerostat / L
N_PERIODS = 8              # fixed-length runs last this many exact periods
TIP_STRAIN = 1e-4          # MoorDyn EA = F / TIP_STRAIN
LINE_DIAMETER = 1e-3       # m
RK4_LIMIT = 2.0 * math.sqrt(2.0)   # RK4 stability limit on the imaginary axis, omega dt
# MoorDyn time scheme, internal damping (BA/-zeta) and step as a fraction of RK4_LIMIT
MOORDYN_FIXED = ("RK2", -1.0, 0.6)      # fixed length: default scheme, critical damping
MOORDYN_PAYOUT = ("RK4", 0.0, 0.8)      # pay-out: no damping (see the module docstring)
GROWTH = 1.05              # pay-out: re-set MoorDyn's step when segments grow by 5 %
LATE_LENGTH = 700.0        # m: pay-out accuracy measured from here on
PIECE_GROWTH = 1.25        # pay-out: re-set tetherdyn's step when the tether grows 25 %
SAMPLES_PER_PERIOD = 40    # output sampling of the aerostat's motion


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
    wall: float        # best wall time [s]
    cpu: float         # best CPU time of the process [s] (less sensitive to a busy machine)
    t: np.ndarray      # s
    x: np.ndarray      # m
    v: np.ndarray      # m/s
    note: str = ""     # e.g. how often the peer's setters were called
    steps_per_period: int = 0   # tetherdyn: steps per exact first period


# ------------------------------------------------------------------------ tetherdyn
def run_tetherdyn(system: System, case: str, length: float, n_elements: int,
                  steps_per_period: int, duration: float, rate: float = 0.0,
                  lumped: bool = True, repeats: int = 5) -> Run:
    """tetherdyn: ``n_elements`` linear elements, fixed implicit steps of ``T1 / steps_per_period``.

    ``T1`` is the exact first period at the current length. At fixed ``length`` [m] one
    step size serves the whole ``duration`` [s]; for a pay-out at ``rate`` [m/s] the run
    is continued piece by piece, the step re-set from the exact period each time the
    length has grown by ``PIECE_GROWTH`` (as MoorDyn's step is re-set as its segments grow).
    """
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
        ts, xs, vs = [], [], []
        pieces = zip(zip(breaks[:-1], breaks[1:], strict=True), steps, strict=True)
        for k, ((ta, tb), dt_s) in enumerate(pieces):
            sol = simulate(tether, q, v, t_span_s=(ta, tb), step_s=dt_s)
            first = 0 if k == 0 else 1          # the joint is the previous piece's end
            ts.append(sol.time_s[first:])
            xs.append(sol.deflection_m[first:, -1, 0])
            vs.append(sol.velocity_m_s[first:, -1, 0])
            q, v = sol.deflection_m[-1, :, 0], sol.velocity_m_s[-1, :, 0]
        return np.concatenate(ts), np.concatenate(xs), np.concatenate(vs)

    wall, cpu, (t, x, xd) = best_of(go, repeats)
    step = f"{steps[0]:.3g}" if len(steps) == 1 else f"{steps[0]:.2g}-{steps[-1]:.2g}"
    return Run("tetherdyn", case, n_elements, f"{step} (T/{steps_per_period})", wall, cpu,
               t, x, xd, steps_per_period=steps_per_period)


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


def run_moordyn(system: System, case: str, length: float, n_segments: int,
                duration: float, rate: float = 0.0, tip_strain: float = TIP_STRAIN,
                repeats: int = 1) -> Run:
    """MoorDyn: ``n_segments`` segments, scheme and step of ``MOORDYN_FIXED`` / ``_PAYOUT``.

    ``length`` [m] (initial length for a pay-out at ``rate`` [m/s]), ``duration`` [s],
    ``tip_strain``: the tether's strain at the aerostat, which sets EA.
    """
    import moordyn  # noqa: PLC0415 - optional peer dependency

    period = 2.0 * math.pi / exact.natural_frequencies(system, length, 1)[0]
    dt_out = period / SAMPLES_PER_PERIOD
    n_out = int(math.ceil(duration / dt_out))
    depth = 2.0 * (length + abs(rate) * duration) + 100.0
    st = _lumped_static(system, length, n_segments, tip_strain)
    speed = math.sqrt(st.ea / st.mass_per_length)          # axial wave speed [m/s]
    scheme, damping, safety = MOORDYN_FIXED if rate == 0.0 else MOORDYN_PAYOUT

    def stable_dt(unstretched):
        seg = unstretched / n_segments
        return safety * RK4_LIMIT * seg / (2.0 * speed)

    dtm0 = stable_dt(st.unstretched)
    shape = exact.mode_shape(np.clip(st.z / st.z[-1], 0.0, 1.0),
                             system.length_to_nondim(length), system.Ft, system.mt)
    x_nodes = AMPLITUDE * length * shape
    vz_nodes = rate * st.z / st.z[-1]
    rate_u = rate * st.unstretched / length
    work = Path(tempfile.mkdtemp(prefix="tetherdyn-moordyn-"))
    infile = work / "tether.txt"
    infile.write_text(_input_file(system, st, n_segments, dtm0, depth, scheme, damping))
    log = work / "console.log"
    dtms = [dtm0]

    def go():
        del dtms[1:]
        ts, xs, vs = np.empty(n_out + 1), np.empty(n_out + 1), np.empty(n_out + 1)
        with _Quiet(log):
            md = moordyn.Create(str(infile))
            moordyn.Init_NoIC(md, [], [])
            moordyn.SaveState(md, str(work / "layout.bin"))
            version, blocks = _read_state(work / "layout.bin")
            # layout: one 6-column block per point (fixed, free), then the line's
            # internal nodes (N-1 rows): position and velocity
            if [b.shape for b in blocks] != [(1, 6), (1, 6), (n_segments - 1, 6)]:
                raise RuntimeError(f"unexpected MoorDyn state layout {[b.shape for b in blocks]}")
            zz = st.z - depth
            nodes = np.column_stack([x_nodes, np.zeros_like(zz), zz,
                                     np.zeros_like(zz), np.zeros_like(zz), vz_nodes])
            blocks[1][0] = nodes[-1]
            blocks[2][:] = nodes[1:-1]
            _write_state(work / "initial.bin", blocks, version)
            moordyn.LoadState(md, str(work / "initial.bin"))
            point = moordyn.GetPoint(md, 2)
            line = moordyn.GetLine(md, 1)
            if rate != 0.0:
                moordyn.SetLineUnstretchedLengthVel(line, rate_u)
            ts[0], xs[0], vs[0] = 0.0, x_nodes[-1], 0.0
            t, lu_set = 0.0, st.unstretched
            for i in range(1, n_out + 1):
                moordyn.Step(md, [], [], t, dt_out)
                t += dt_out
                ts[i] = t
                xs[i] = moordyn.GetPointPos(point)[0]
                vs[i] = moordyn.GetPointVel(point)[0]
                if rate != 0.0:
                    lu = st.unstretched + rate_u * t
                    if lu > GROWTH * lu_set:
                        lu_set = lu
                        dtms.append(stable_dt(lu))
                        moordyn.SetDt(md, dtms[-1])
            moordyn.Close(md)
        return ts, xs, vs

    try:
        wall, cpu, (t, x, v) = best_of(go, repeats)
    except RuntimeError as exc:
        tail = log.read_text(errors="replace")[-2000:] if log.exists() else ""
        raise RuntimeError(f"MoorDyn run ({case}, N={n_segments}) failed: {exc}\n"
                           f"MoorDyn's console output ends with:\n{tail}") from exc
    finally:
        shutil.rmtree(work, ignore_errors=True)
    step = f"{dtm0:.3g}" if len(dtms) == 1 else f"{dtms[0]:.2g}-{dtms[-1]:.2g}"
    note = (f"SetLineUnstretchedLengthVel called once, SetDt {len(dtms) - 1} times"
            if rate != 0.0 else "")
    return Run("MoorDyn", case, n_segments, step, wall, cpu, t, x, v, note)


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
    head = (f"{'case':<24} {'code':<10} {'segs':>5} {'step [s]':>16} {'wall [s]':>9} "
            f"{'cpu [s]':>8} "
            f"{'omega [rad/s]':>14} {'exact [rad/s]':>14} {err_name:>12}")
    out = [head, "-" * len(head)]
    for r in rows:
        out.append(f"{r.run.case:<24} {r.run.code:<10} {r.run.segments:>5d} "
                   f"{r.run.step:>16} {r.run.wall:>9.3f} {r.run.cpu:>8.3f} {r.measured:>14.8f} "
                   f"{r.exact:>14.8f} {r.error:>12.2e}")
    return out


def _ratios(rows: list[Result]) -> list[str]:
    """For each MoorDyn run: the cheapest tetherdyn run at equal or better accuracy."""
    out = []
    md = [r for r in rows if r.run.code == "MoorDyn"]
    for m in md:
        ok = [t for t in rows if t.run.code == "tetherdyn" and t.run.case == m.run.case
              and abs(t.error) <= abs(m.error)]
        if not ok:
            out.append(f"  {m.run.case}: MoorDyn N={m.run.segments} (|err| {abs(m.error):.1e})"
                       " - no tetherdyn run here is as accurate")
            continue
        best = min(ok, key=lambda r: r.run.wall)
        out.append(f"  {m.run.case}: MoorDyn N={m.run.segments} |err| {abs(m.error):.1e} "
                   f"{m.run.wall:.3f} s  vs  tetherdyn n={best.run.segments} "
                   f"T/{best.run.steps_per_period} |err| "
                   f"{abs(best.error):.1e} {best.run.wall:.3f} s  ->  "
                   f"{m.run.wall / best.run.wall:.0f}x wall ({m.run.cpu / best.run.cpu:.0f}x CPU)")
    return out


def _order(rows: list[Result], code: str) -> str:
    """Observed order of the frequency error between the two coarsest resolutions."""
    rs = [r for r in rows if r.run.code == code]
    finest = max(r.run.steps_per_period for r in rs)
    rs = sorted((r for r in rs if r.run.steps_per_period == finest),
                key=lambda r: r.run.segments)
    if len(rs) < 2 or rs[0].error == 0.0 or rs[1].error == 0.0:
        return "-"
    p = math.log(abs(rs[0].error / rs[1].error)) / math.log(rs[1].run.segments
                                                              / rs[0].run.segments)
    return f"{p:.2f}"


def _moordyn_limit(rows: list[Result]) -> str:
    """MoorDyn's error extrapolated to N -> inf (Richardson, order 2): its model offset."""
    rs = sorted((r for r in rows if r.run.code == "MoorDyn"), key=lambda r: r.run.segments)
    if len(rs) < 2:
        return "-"
    q = (rs[1].run.segments / rs[0].run.segments) ** 2
    return f"{(q * rs[1].error - rs[0].error) / (q - 1.0):+.1e}"


def _agreement(rows: list[Result]) -> list[str]:
    """Relative difference of the two codes' frequencies at equal segment counts."""
    out = []
    finest = max(r.run.steps_per_period for r in rows)
    for m in (r for r in rows if r.run.code == "MoorDyn"):
        for t in rows:
            if (t.run.code == "tetherdyn" and t.run.segments == m.run.segments
                    and t.run.steps_per_period == finest):
                out.append(f"{t.measured / m.measured - 1.0:+.1e} (N={m.run.segments})")
    return out


MOORDYN_SEGMENTS = (10, 20)
# tetherdyn runs: (elements, steps per exact first period)
TETHERDYN_RUNS = ((10, 20), (15, 20), (20, 20), (30, 20), (20, 40), (30, 40), (40, 40))


def main() -> None:
    try:
        import moordyn  # noqa: PLC0415, F401 - optional peer dependency
        md_version = version("moordyn")
    except (ImportError, OSError) as exc:
        print(f"skipped: MoorDyn is not installed ({exc}); install the pinned peer with "
              f"`.venv/bin/pip install -e '.[peers]'` (moordyn=={MOORDYN_VERSION})")
        return
    system = table1()
    print(f"tetherdyn vs MoorDyn {md_version} on the Table 1 system: tether "
          f"{system.tether_mass_per_length} kg/m, aerostat {system.aerostat_mass:g} kg, "
          f"buoyancy {system.buoyancy / 1e3:g} kN, net lift {system.net_lift / 1e3:.2f} kN")
    print("Model differences:\n"
          "  MoorDyn: lumped node masses; an elastic tether (EA "
          f"{system.net_lift / TIP_STRAIN:.3g} N, strain {TIP_STRAIN:g} at the aerostat; rest "
          "length and mass/length set\n    so that the stretched static tether has the exact "
          "length and mass); its displaced air "
          f"({system.air_density * math.pi / 4 * LINE_DIAMETER**2:.1e} kg/m) buoys it "
          "slightly;\n    pay-out by rescaling all rest lengths: no material moves along "
          "the tether, no axial-transport terms.\n"
          "  tetherdyn: inextensible tether, linear elements with lumped mass (the same "
          "discrete string), material\n    moving along the tether during pay-out "
          "(Coriolis, centripetal and mass-inflow terms).\n"
          "  Neither: drag, added mass, bending stiffness or damping.")
    fixed_cfg, payout_cfg = MOORDYN_FIXED, MOORDYN_PAYOUT
    spps = " or ".join(sorted({f"{spp}" for _, spp in TETHERDYN_RUNS}))
    print(f"Steps: MoorDyn at omega_max dt = {fixed_cfg[2] * RK4_LIMIT:.2f} (fixed length: "
          f"{fixed_cfg[0]}, critical axial damping) and {payout_cfg[2] * RK4_LIMIT:.2f} "
          f"(pay-out: {payout_cfg[0]},\n  no damping), omega_max = 2 sqrt(EA/rhoA) / segment "
          "(axial waves);\n"
          f"  tetherdyn 2-stage Gauss (order 4, implicit) at {spps} steps per exact first "
          "period (re-set every 25 % of growth in the pay-out).\n"
          "Wall time: best of 5 (tetherdyn) and of 2 (MoorDyn) repeats; "
          "the machine is shared, so\n  timings are noisy (a busy neighbour slows both codes "
          "alike only on average).")
    fixed: list[Result] = []
    lines: list[str] = []
    for L in LENGTHS_M:
        period = 2.0 * math.pi / exact.natural_frequencies(system, L, 1)[0]
        duration = N_PERIODS * period
        case = f"(a) L = {L:g} m"
        rows = []
        for n in MOORDYN_SEGMENTS:
            rows.append(evaluate_fixed(run_moordyn(system, case, L, n, duration, repeats=2),
                                       system, L))
        for n, spp in TETHERDYN_RUNS:
            rows.append(evaluate_fixed(run_tetherdyn(system, case, L, n, spp, duration),
                                       system, L))
        fixed.extend(rows)
        lines.append(f"  {case}: observed order in N: MoorDyn {_order(rows, 'MoorDyn')}, "
                     f"tetherdyn {_order(rows, 'tetherdyn')} (expected 2); MoorDyn's error "
                     f"extrapolated to N->inf {_moordyn_limit(rows)};\n    at equal N "
                     "(finest steps) the codes differ by " + ", ".join(_agreement(rows)))
    print(f"\n(a) Fixed length, free vibration over {N_PERIODS} periods from the exact first "
          f"mode shape (aerostat amplitude {AMPLITUDE:g} L):")
    print("\n".join(_table(fixed, payout=False)))
    print("\n".join(lines))

    case = f"(b) pay-out {PAYOUT_START:g}->{PAYOUT_START + PAYOUT_RATE * PAYOUT_DURATION:g} m"
    payout: list[Result] = []
    drifts = {}
    for n in MOORDYN_SEGMENTS:
        r, tm, d = evaluate_payout(run_moordyn(system, case, PAYOUT_START, n, PAYOUT_DURATION,
                                               rate=PAYOUT_RATE, repeats=2), system)
        payout.append(r)
        drifts[f"MoorDyn N={n}"] = (tm, d)
    for n, spp in TETHERDYN_RUNS:
        r, tm, d = evaluate_payout(run_tetherdyn(system, case, PAYOUT_START, n, spp,
                                                 PAYOUT_DURATION, rate=PAYOUT_RATE), system)
        payout.append(r)
        drifts[f"tetherdyn n={n}/{spp}"] = (tm, d)
    print(f"\n(b) Pay-out at {PAYOUT_RATE} m/s for {PAYOUT_DURATION:g} s from a consistent "
          "moving state; omega and exact at the last full period;\n    drift = per-period "
          "frequency / exact fixed-length frequency at the current length - 1:")
    print("\n".join(_table(payout, payout=True)))
    for r in payout:
        if r.run.note:
            print(f"  MoorDyn N={r.run.segments}: {r.run.note}")
    at = (150.0, 250.0, 500.0, 1000.0, 1250.0)
    print("  drift (per-period frequency / exact at the current length - 1) at L = "
          + ", ".join(f"{x:g}" for x in at) + " m:")
    for name, (tm, d) in drifts.items():
        vals = np.interp(at, PAYOUT_START + PAYOUT_RATE * tm, d)
        print(f"    {name:<18} " + "  ".join(f"{x:+.2e}" for x in vals))
    finest = [list(drifts)[len(MOORDYN_SEGMENTS) - 1], list(drifts)[-1]]
    early = ", ".join(
        f"{name} {np.interp(at[0], PAYOUT_START + PAYOUT_RATE * tm, d):+.1e}"
        for name, (tm, d) in ((k, drifts[k]) for k in finest))
    print(f"  At {at[0]:g} m the finest runs of both codes drift alike ({early}), more than "
          "their fixed-length errors:\n  the tether paying out at short length is not "
          "quite quasi-static. That part is physics, not discretisation\n  error; the "
          f"accuracy column uses L >= {LATE_LENGTH:g} m.")

    L = LENGTHS_M[-1]
    soft = TIP_STRAIN * 10.0
    period = 2.0 * math.pi / exact.natural_frequencies(system, L, 1)[0]
    sens = [evaluate_fixed(run_moordyn(system, f"(a) L = {L:g} m", L, n, N_PERIODS * period,
                                       tip_strain=soft, repeats=2), system, L)
            for n in MOORDYN_SEGMENTS]
    print(f"\nSensitivity: MoorDyn with a 10x softer tether (tip strain {soft:g}, step "
          f"{math.sqrt(10):.2f}x larger), L = {L:g} m; compare with the rows above:")
    print("\n".join(_table(sens, payout=False)[2:]))
    print(f"  MoorDyn's error extrapolated to N->inf: {_moordyn_limit(sens)} (the stretch; "
          "a small error at one N can be a cancellation)")

    print("\nWall-time ratio MoorDyn / tetherdyn at equal or better frequency accuracy (the "
          "cheapest tetherdyn run\nwhose |error| does not exceed MoorDyn's; CPU-time ratio in "
          "brackets):")
    print("\n".join(_ratios(fixed) + _ratios(payout)))
    print("  with the 10x softer MoorDyn tether:")
    print("\n".join(_ratios(sens + [r for r in fixed if r.run.code == "tetherdyn"])))
    time_err = ", ".join(f"{-(2.0 * math.pi / spp)**4 / 720:.1e} at {spp}"
                         for spp in sorted({spp for _, spp in TETHERDYN_RUNS}))
    print("Expected accuracy: both codes integrate the same lumped-mass string, whose "
          "frequency error falls as 1/N^2;\n  on top come tetherdyn's time error "
          f"-(omega dt)^4/720 ({time_err} steps per period), MoorDyn's\n  (negligible) "
          "time error, and MoorDyn's stretch (compare the sensitivity rows).")


if __name__ == "__main__":
    main()
