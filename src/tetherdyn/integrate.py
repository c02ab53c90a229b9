"""Time integration of ``M(t) q'' + G(t) q' + K(t) q = f(t)`` (paper eq. A5).

Public interface (stable; methods behind it may change):

* :class:`TipLoad` - added mass, damping and force on the aerostat (nondimensional).
* :func:`simulate` - integrate a deployment from an initial state; returns a
  :class:`Solution` with the state at output times, energies, and why it stopped.

Methods (``method=``):

``"gauss4"`` (default)
    Two-stage Gauss-Legendre collocation: order 4, A-stable and symplectic, with
    ``M, G, K`` re-assembled at the two stage times of each step. The unknowns are the
    stage accelerations; interleaved by node their block system is banded (half
    bandwidth 3), so a step costs one ``O(n)`` banded solve. Adaptive steps hold the
    local error, estimated by step doubling (Richardson), to ``rtol``/``atol``.
``"newmark"``
    Newmark's average-acceleration (trapezoidal) scheme: order 2, A-stable, conserves
    the energy of a fixed-length string exactly. Adaptive steps use the classical local
    error estimate ``(beta - 1/6) dt^2 (a_{n+1} - a_n)`` of the displacement.
``"galpha"``
    Generalized-alpha (Chung & Hulbert): order 2, unconditionally stable, with a chosen
    spectral radius ``rho_infinity`` damping the unresolved high modes.
``"central"``
    The paper's explicit scheme (Newmark ``beta = 0, gamma = 1/2``, central differences
    for the velocity) with lumped mass. Only conditionally stable: the adaptive step is
    ``cfl * 2 / omega_max`` with ``omega_max`` from a Gershgorin bound on ``M^-1 K`` at
    the current length (the benchmark baseline).

All methods share one driver: fixed (``dt=``) or adaptive steps, batched columns (``q0``
of shape ``(n, k)``, one banded solve with ``k`` right-hand sides, step control over all
columns), dense output by cubic Hermite interpolation at ``t_eval``, and events (small
slope limit, length floor, non-finite state, step-size underflow).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import get_blas_funcs, get_lapack_funcs
from scipy.optimize import brentq

from . import banded
from .deployment import Deployment
from .errors import InputError, require_positive
from .fem import Discretization, discretize, energies, matrices, stiffness_coefficients

__all__ = ["TipLoad", "Solution", "simulate", "METHODS"]

METHODS: dict[str, str] = {
    "gauss4": "2-stage Gauss-Legendre collocation (order 4, implicit, A-stable)",
    "newmark": "Newmark average acceleration (order 2, implicit, A-stable)",
    "galpha": "generalized-alpha (order 2, implicit, damps unresolved high modes)",
    "central": "explicit central differences with lumped mass (order 2, CFL-limited)",
}
_ORDER = {"gauss4": 4, "newmark": 2, "galpha": 2, "central": 2}

_GBSV = get_lapack_funcs("gbsv", (np.zeros(1),))
_GBMV = get_blas_funcs("gbmv", (np.zeros(1),))

# Gauss-Legendre, 2 stages.
_SQ3 = math.sqrt(3.0)
_GC = np.array([0.5 - _SQ3 / 6.0, 0.5 + _SQ3 / 6.0])
_GA = np.array([[0.25, 0.25 - _SQ3 / 6.0], [0.25 + _SQ3 / 6.0, 0.25]])
_GB = np.array([0.5, 0.5])
_GA2 = _GA @ _GA
_GBA = _GB @ _GA
_GCL, _GAL, _GA2L = _GC.tolist(), _GA.tolist(), _GA2.tolist()   # plain floats for the loop

_MAX_OUTPUT = 20000  # default output keeps at most about this many rows (every 2^j-th step)


@dataclass(frozen=True)
class TipLoad:
    """Loads on the aerostat, nondimensional (see :class:`~tetherdyn.system.System`).

    Attributes
    ----------
    added_mass:
        Extra mass on the aerostat's lateral motion, ``/(rhoA L0)``; constant.
    damping:
        Lateral damping coefficient (a number, or a function of nondimensional time).
    force:
        Lateral force on the aerostat divided by ``F``, as a function of nondimensional
        time returning a scalar or an array of shape ``(k,)`` (one value per column).
    """

    added_mass: float = 0.0
    damping: float | Callable[[float], float] = 0.0
    force: Callable[[float], np.ndarray | float] | None = None

    def damping_at(self, t: float) -> float:
        """Damping coefficient at time ``t``."""
        return float(self.damping(t)) if callable(self.damping) else float(self.damping)


@dataclass(frozen=True, eq=False)
class Solution:
    """Result of :func:`simulate` (nondimensional; :mod:`tetherdyn.results` labels it).

    Arrays: ``t`` (nt,), ``q`` and ``v`` (nt, n, k) nodal deflections and velocities on
    the free nodes (the last node is the aerostat), ``length``, ``rate``,
    ``acceleration`` (nt,), ``kinetic`` and ``potential`` energies (nt, k).
    ``status`` is 0 when the horizon was reached, 1 when an event stopped the run,
    -1 on failure; ``message`` says why in words; ``event`` names the event
    (``"slope_limit"``, ``"length_floor"``, ``"non_finite"``, ``"step_underflow"``).
    ``nsteps`` counts accepted steps, ``nrejected`` rejected ones, ``nsolves`` the
    banded linear solves (the unit of work: a ``gauss4`` adaptive step costs three).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    length: np.ndarray
    rate: np.ndarray
    acceleration: np.ndarray
    kinetic: np.ndarray
    potential: np.ndarray
    status: int
    message: str
    deployment: Deployment
    disc: Discretization
    event: str | None = None
    t_event: float | None = None
    nsteps: int = 0
    nrejected: int = 0
    method: str = ""
    options: dict = field(default_factory=dict)
    nsolves: int = 0

    @property
    def success(self) -> bool:
        """True unless the integration failed."""
        return self.status >= 0

    @property
    def total(self) -> np.ndarray:
        """Total energy ``kinetic + potential`` (nt, k)."""
        return self.kinetic + self.potential

    @property
    def tip(self) -> np.ndarray:
        """Aerostat (tip) deflection (nt, k)."""
        return self.q[:, -1, :]


# ------------------------------------------------------------------------ the model
class _Model:
    """Fast evaluation of ``M, G, K`` and the load along a deployment.

    ``M, G, K`` are the linear combination of the five constant basis matrices of
    :func:`tetherdyn.fem.matrices`, with ``K``'s coefficients from the same
    :func:`tetherdyn.fem.stiffness_coefficients`, so a
    step evaluates the profile at its stage times in plain floats and forms every matrix
    it needs with one small matrix product.
    """

    def __init__(self, deployment: Deployment, disc: Discretization, lumped: bool,
                 load: TipLoad, k: int):
        s = deployment.system
        self.n = n = disc.n
        self.k = k
        self.Ft, self.mt = s.Ft, s.mt
        self.tip_mass = s.mt + float(load.added_mass)
        base = disc.lumped_mass if lumped else disc.mass
        tip = np.zeros((3, n))
        tip[1, -1] = 1.0                                 # unit entry at the aerostat (n, n)
        # basis order: mass, transport, centrifugal, stiffness, weight, tip
        self.basis = np.stack([base, disc.transport, disc.centrifugal, disc.stiffness,
                               disc.weight, tip]).reshape(6, 3 * n)
        self.load = load
        self.const_damping = None if callable(load.damping) else float(load.damping)
        self.force = load.force
        pp = deployment.ppoly
        self.x = [float(v) for v in pp.x]
        c = pp.c
        deg = c.shape[0] - 1
        d1 = [(deg - p) * c[p] for p in range(deg)]
        d2 = [(deg - 1 - p) * d1[p] for p in range(deg - 1)] if deg >= 1 else []
        self.c0 = [tuple(float(v) for v in c[:, i]) for i in range(c.shape[1])]
        self.c1 = [tuple(float(d[i]) for d in d1) for i in range(c.shape[1])]
        self.c2 = [tuple(float(d[i]) for d in d2) for i in range(c.shape[1])]
        self.nint = c.shape[1]

    def state(self, t: float) -> tuple[float, float, float]:
        """``(l, ldot, lddot)`` at one time, in plain floats.

        The same piecewise polynomial as :meth:`Deployment.state` (end pieces
        extrapolated, as ``PPoly`` does), evaluated by Horner's rule on the
        coefficients unpacked in ``__init__``: about 0.6 us against 11 us for the
        three ``PPoly`` calls, and a ``gauss4`` step needs it at two stage times.
        """
        i = bisect.bisect_right(self.x, t) - 1
        i = 0 if i < 0 else (self.nint - 1 if i >= self.nint else i)
        tau = t - self.x[i]
        out = []
        for cs in (self.c0[i], self.c1[i], self.c2[i]):
            y = 0.0
            for a in cs:
                y = y * tau + a
            out.append(y)
        return out[0], out[1], out[2]

    def coefficients(self, t: float):
        """Basis coefficients ``(l, 2 ldot)`` of ``M, G`` and ``(lddot, kc, ks, kw)`` of ``K``."""
        ell, ld, ldd = self.state(t)
        return ell, 2.0 * ld, stiffness_coefficients(ell, ld, ldd, self.Ft, self.mt)

    def damping(self, t: float) -> float:
        return self.const_damping if self.const_damping is not None else self.load.damping_at(t)

    def force_at(self, t: float):
        """Tip force at ``t``: 0.0 or an array broadcastable to ``(k,)``."""
        if self.force is None:
            return 0.0
        f = np.asarray(self.force(t), dtype=float)
        if f.ndim > 1 or (f.ndim == 1 and f.size not in (1, self.k)):
            raise InputError(f"load.force returned shape {f.shape}; expected a scalar or "
                             f"({self.k},)")
        return f

    def matrices(self, t: float):
        """``M, G, K`` banded (3, n) at one time (used for initial accelerations)."""
        ell, g, kk = self.coefficients(t)
        W = np.array([[ell, 0, 0, 0, 0, self.tip_mass], [0, g, 0, 0, 0, self.damping(t)],
                      [0, *kk, 0]], dtype=float)
        out = (W @ self.basis).reshape(3, 3, self.n)
        return out[0], out[1], out[2]


# ---------------------------------------------------------------------- the steppers
class _Gauss4:
    """2-stage Gauss-Legendre collocation on the second-order system."""

    def __init__(self, model: _Model):
        self.m = model
        n = model.n
        self.n = n
        # Scatter map from the 2x2 blocks (i, j, band, node) into LAPACK gbsv storage of
        # the interleaved (unknown 2*node + stage) system, kl = ku = 3, stored transposed.
        i, j, b, c = np.meshgrid(np.arange(2), np.arange(2), np.arange(3), np.arange(n),
                                 indexing="ij")
        r = c - (1 - b)                                  # block row node of the entry
        row = 2 * r + i
        col = 2 * c + j
        band = 6 + row - col                             # gbsv row (0-based)
        self.scatter = (col * 10 + band).ravel()
        self.scatter7 = (col * 7 + band - 3).ravel()     # BLAS gbmv storage, kl = ku = 3
        self.bA = _GBA.tolist()

    def step(self, t: float, h: float, q: np.ndarray, v: np.ndarray):
        m, n = self.m, self.n
        rows = []
        srows = []
        f = []
        for i in range(2):
            ts = t + _GCL[i] * h
            ell, g, (k0, k1, k2, k3) = m.coefficients(ts)
            d = m.damping(ts)
            f.append(m.force_at(ts))
            for j in range(2):
                ga, ka = h * _GAL[i][j], h * h * _GA2L[i][j]
                mm = 1.0 if i == j else 0.0
                rows.append((mm * ell, ga * g + ka * k0, ka * k1, ka * k2, ka * k3,
                             mm * m.tip_mass + ga * d))
            hc = h * _GCL[i]
            srows.append((0.0, k0, k1, k2, k3, 0.0))                       # K_i
            srows.append((0.0, g + hc * k0, hc * k1, hc * k2, hc * k3, d))  # G_i + h c_i K_i
        out = np.array(rows + srows) @ m.basis           # (8, 3n)
        ab = np.zeros((2 * n, 10))
        ab.ravel()[self.scatter] = out[:4].ravel()
        # right-hand side -(K_i q + P_i v), interleaved (2 node + stage), by one banded
        # matrix-vector product per column: the same 2x2 block layout, inputs (q, v)
        sb = np.zeros((2 * n, 7))
        sb.ravel()[self.scatter7] = out[4:].ravel()
        kc = q.shape[1]
        x_in = np.empty((kc, n, 2))
        x_in[:, :, 0] = q.T
        x_in[:, :, 1] = v.T
        if kc <= 8:
            rhs = np.empty((2 * n, kc), order="F")
            for c in range(kc):
                rhs[:, c] = _GBMV(2 * n, 2 * n, 3, 3, -1.0, sb.T, x_in[c].ravel())
        else:                                            # many columns: by diagonals
            xx = x_in.reshape(kc, 2 * n).T               # (2n, k), interleaved
            rhs = np.zeros((2 * n, kc), order="F")
            for r in range(7):                           # entry (j + r - 3, j) in row r
                o = r - 3
                lo, hi = max(0, -o), min(2 * n, 2 * n - o)
                rhs[lo + o:hi + o] -= sb[lo:hi, r, None] * xx[lo:hi]
        rhs[-2] += f[0]
        rhs[-1] += f[1]
        _, _, x, info = _GBSV(3, 3, ab.T, rhs, overwrite_ab=1, overwrite_b=1)
        if info != 0:
            raise np.linalg.LinAlgError("singular step matrix")
        acc = x.reshape(2, n, kc, order="F")
        a1, a2 = acc[0], acc[1]
        v1 = v + (0.5 * h) * (a1 + a2)
        q1 = q + h * v + (h * h * self.bA[0]) * a1 + (h * h * self.bA[1]) * a2
        return q1, v1, None


class _Newmark:
    """Newmark family: ``beta = 1/4`` (average acceleration) or ``beta = 0`` (central)."""

    def __init__(self, model: _Model, beta: float):
        self.m = model
        self.beta = beta

    def step(self, t: float, h: float, q: np.ndarray, v: np.ndarray, a: np.ndarray):
        m = self.m
        t1 = t + h
        ell, g, kk = m.coefficients(t1)
        bh2 = self.beta * h * h
        dmp = m.damping(t1)
        W = np.array([[ell, 0.5 * h * g + bh2 * kk[0], bh2 * kk[1], bh2 * kk[2], bh2 * kk[3],
                       m.tip_mass + 0.5 * h * dmp],
                      [0.0, g, 0.0, 0.0, 0.0, dmp],
                      [0.0, *kk, 0.0]])
        out = (W @ m.basis).reshape(3, 3, m.n)
        qp = q + h * v + ((0.5 - self.beta) * h * h) * a
        vp = v + (0.5 * h) * a
        rhs = -banded.matvec(out[1], vp) - banded.matvec(out[2], qp)
        rhs[-1] += m.force_at(t1)
        a1 = banded.solve(out[0], rhs)
        q1 = qp + bh2 * a1
        v1 = vp + (0.5 * h) * a1
        self.last_K = out[2]
        self.last_Mdiag = ell * m.basis[0, m.n:2 * m.n]
        self.last_Mdiag[-1] += m.tip_mass
        return q1, v1, a1


class _GeneralizedAlpha:
    """Generalized-alpha (Chung & Hulbert 1993) with spectral radius ``rho`` at infinity.

    ``M a_{n+1-am} + G v_{n+1-af} + K q_{n+1-af} = f`` with ``M, G, K, f`` at
    ``t_n + (1 - af) h`` and Newmark updates; second order, unconditionally stable,
    damping the unresolved high modes by ``rho`` per step (``rho = 1``: no damping).
    ``a`` is the algorithmic acceleration. Like every generalized-alpha scheme started
    from the true acceleration, an unresolved mode overshoots in the first steps
    before it decays.
    """

    def __init__(self, model: _Model, rho: float):
        self.m = model
        self.am = (2.0 * rho - 1.0) / (rho + 1.0)
        self.af = rho / (rho + 1.0)
        self.gamma = 0.5 - self.am + self.af
        self.beta = 0.25 * (1.0 - self.am + self.af) ** 2

    def step(self, t: float, h: float, q: np.ndarray, v: np.ndarray, a: np.ndarray):
        m, am, af, gm, bt = self.m, self.am, self.af, self.gamma, self.beta
        ta = t + (1.0 - af) * h
        ell, g, kk = m.coefficients(ta)
        dmp = m.damping(ta)
        cg = (1.0 - af) * gm * h
        ck = (1.0 - af) * bt * h * h
        W = np.array([[(1.0 - am) * ell, cg * g + ck * kk[0], ck * kk[1], ck * kk[2],
                       ck * kk[3], (1.0 - am) * m.tip_mass + cg * dmp],
                      [ell, 0.0, 0.0, 0.0, 0.0, m.tip_mass],
                      [0.0, g, 0.0, 0.0, 0.0, dmp],
                      [0.0, *kk, 0.0]])
        out = (W @ m.basis).reshape(4, 3, m.n)
        qp = q + h * v + ((0.5 - bt) * h * h) * a
        vp = v + ((1.0 - gm) * h) * a
        rhs = (-am * banded.matvec(out[1], a) - banded.matvec(out[2], (1.0 - af) * vp + af * v)
               - banded.matvec(out[3], (1.0 - af) * qp + af * q))
        rhs[-1] += m.force_at(ta)
        a1 = banded.solve(out[0], rhs)
        return qp + (bt * h * h) * a1, vp + (gm * h) * a1, a1


def _omega_max_bound(m_diag: np.ndarray, K: np.ndarray) -> float:
    """Gershgorin bound on the largest ``omega``, ``omega^2 = eig(M^-1 K)``, M diagonal."""
    r = np.abs(K[1])
    r[:-1] += np.abs(K[0, 1:])
    r[1:] += np.abs(K[2, :-1])
    return math.sqrt(float(np.max(r / m_diag)))


# ----------------------------------------------------------------- interpolation
def _hermite(theta: float, h: float, q0, v0, q1, v1, a0=None, a1=None):
    """Cubic Hermite ``q`` and its velocity at ``t0 + theta h`` (``a`` refines ``v``)."""
    t2, t3 = theta * theta, theta * theta * theta
    h00, h10, h01, h11 = 2 * t3 - 3 * t2 + 1, t3 - 2 * t2 + theta, 3 * t2 - 2 * t3, t3 - t2
    q = h00 * q0 + (h10 * h) * v0 + h01 * q1 + (h11 * h) * v1
    if a0 is not None:
        v = h00 * v0 + (h10 * h) * a0 + h01 * v1 + (h11 * h) * a1
    else:
        d00, d10, d01, d11 = 6 * t2 - 6 * theta, 3 * t2 - 4 * theta + 1, 6 * theta - 6 * t2, \
            3 * t2 - 2 * theta
        v = (d00 * q0 + d01 * q1) / h + d10 * v0 + d11 * v1
    return q, v


def _slope(q: np.ndarray, inv_dz: np.ndarray, ell: float) -> tuple[float, int, int]:
    """Largest physical slope ``|dy/dx| = |d eta / dz| / l`` over elements and columns.

    Returns the slope and where it is (element, column); ``inv_dz`` is ``1/h`` (n, 1).
    """
    s = q.copy()
    s[1:] -= q[:-1]
    np.abs(s, out=s)
    s *= inv_dz
    idx = int(s.argmax())
    e, c = divmod(idx, q.shape[1])
    return float(s.flat[idx]) / ell, e, c


# ------------------------------------------------------------------------ driver
def simulate(
    deployment: Deployment,
    q0: np.ndarray,
    v0: np.ndarray | None = None,
    *,
    disc: Discretization | int = 50,
    t_span: tuple[float, float] | None = None,
    method: str = "gauss4",
    dt: float | None = None,
    rtol: float = 1e-6,
    atol: float = 1e-12,
    t_eval: np.ndarray | None = None,
    lumped: bool | None = None,
    load: TipLoad | None = None,
    slope_limit: float | None = 0.1,
    length_floor: float | None = None,
    callback: Callable[[float, float], None] | None = None,
    max_step: float | None = None,
    first_step: float | None = None,
    resolve_modes: int | None = None,
    steps_per_period: float = 20.0,
    cfl: float = 0.9,
    rho_infinity: float = 0.8,
) -> Solution:
    """Integrate the tether from ``(q0, v0)`` over ``t_span`` (nondimensional time).

    Parameters
    ----------
    deployment:
        Length profile ``l(t)`` (with its system).
    q0, v0:
        Initial nodal deflections and velocities (nondimensional, see
        :mod:`tetherdyn.initial`), shape ``(n,)`` or ``(n, k)``: ``k`` columns are
        advanced together (they share ``M, G, K``; each may have its own tip force).
    disc:
        Discretization or number of elements.
    t_span:
        ``(t_start, t_end)`` nondimensional, inside the deployment's horizon
        (default: the whole horizon).
    method:
        ``"gauss4"`` (default), ``"newmark"``, ``"galpha"`` or ``"central"``
        (see :data:`METHODS`).
    dt:
        Fixed nondimensional step (the span is divided into equal steps no longer than
        ``dt``); default adaptive.
    rtol, atol:
        Local error tolerances of the adaptive implicit schemes (relative to each
        column's largest deflection / velocity; ``atol`` nondimensional). Not used by
        ``"central"``, whose step is set by stability (``cfl``).
    t_eval:
        Output times (nondimensional, increasing, inside ``t_span``); the state there
        is interpolated (cubic Hermite) between accepted steps. Default: every accepted
        step (at most about 20000 rows: past that every second, fourth, ... step). A run
        stopped by an event returns the ``t_eval`` points before the event; with the
        default output the event state is the last row.
    lumped:
        Lumped string mass (default: consistent for the implicit schemes; ``"central"``
        always uses lumped mass).
    load:
        Tip added mass, damping and force (:class:`TipLoad`).
    slope_limit:
        Stop when the largest physical slope ``|dy/dx|`` [rad] exceeds this (the
        small-slope model no longer holds); ``None`` disables the check.
    length_floor:
        Stop when the nondimensional length falls to this value.
    callback:
        ``callback(t, fraction_done)`` after every accepted step (progress bars).
    max_step, first_step:
        Largest / first adaptive step (nondimensional).
    resolve_modes:
        Cap the adaptive step at ``1/steps_per_period`` of the period of mode
        ``resolve_modes`` of the frozen system (updated when ``l`` changes by 5 %).
    cfl:
        Safety factor on the stability limit ``2 / omega_max`` of ``"central"``.
    rho_infinity:
        Spectral radius of ``"galpha"`` for unresolved modes, in ``[0, 1]``
        (1: no numerical damping).

    Returns
    -------
    Solution
        ``status`` 0 (end reached), 1 (event) or -1 (failure: non-finite state or
        step-size underflow; the arrays hold the run up to the failure).
    """
    from .initial import check_state, lowest_frequencies

    if method not in METHODS:
        raise InputError(f"unknown method {method!r}; choose from {', '.join(METHODS)}")
    disc = discretize(disc)
    if lumped is None:
        lumped = method == "central"
    if method == "central" and not lumped:
        raise InputError("method 'central' is the explicit lumped-mass scheme; "
                         "use lumped=True (or None)")
    s = deployment.system
    load = load or TipLoad()
    if t_span is None:
        t0, t1 = deployment.horizon
    else:
        try:
            t0, t1 = (float(x) for x in t_span)
        except (TypeError, ValueError):
            raise InputError(f"t_span must be two numbers (start, end), got {t_span!r}") from None
        if not (np.isfinite(t0) and np.isfinite(t1) and t1 > t0):
            raise InputError(f"t_span must be finite and increasing, got {t_span!r}")
        deployment.check_times([t0, t1])
    rtol = require_positive("rtol", rtol)
    atol = require_positive("atol", atol)
    cfl = require_positive("cfl", cfl)
    if dt is not None:
        dt = require_positive("dt", dt)
    if max_step is not None:
        max_step = require_positive("max_step", max_step)
    if first_step is not None:
        first_step = require_positive("first_step", first_step)
    if slope_limit is not None:
        slope_limit = require_positive("slope_limit", slope_limit, "rad")
    if length_floor is not None:
        length_floor = require_positive("length_floor", length_floor)
    if resolve_modes is not None and (not isinstance(resolve_modes, int | np.integer)
                                      or not 1 <= resolve_modes <= disc.n):
        raise InputError(f"resolve_modes must be an integer from 1 to {disc.n}, "
                         f"got {resolve_modes!r}")
    steps_per_period = require_positive("steps_per_period", steps_per_period)
    rho_infinity = float(rho_infinity)
    if not 0.0 <= rho_infinity <= 1.0:
        raise InputError(f"rho_infinity must be in [0, 1], got {rho_infinity:g}")
    q, v = check_state(disc, q0, v0)
    n, k = q.shape
    if t_eval is not None:
        t_eval = np.asarray(t_eval, dtype=float).ravel()
        if not np.all(np.isfinite(t_eval)) or np.any(np.diff(t_eval) < 0):
            raise InputError("t_eval must be finite and non-decreasing")
        tol = 1e-12 * max(1.0, abs(t1))
        if t_eval.size and (t_eval[0] < t0 - tol or t_eval[-1] > t1 + tol):
            raise InputError(f"t_eval from {s.time_to_si(t_eval[0]):.6g} s to "
                             f"{s.time_to_si(t_eval[-1]):.6g} s leaves t_span "
                             f"[{s.time_to_si(t0):.6g}, {s.time_to_si(t1):.6g}] s")
        t_eval = np.clip(t_eval, t0, t1)

    model = _Model(deployment, disc, lumped, load, k)
    options = dict(method=method, rtol=rtol, atol=atol, dt=dt, lumped=bool(lumped),
                   adaptive=dt is None, slope_limit=slope_limit, length_floor=length_floor,
                   max_step=max_step, first_step=first_step, resolve_modes=resolve_modes,
                   steps_per_period=steps_per_period, cfl=cfl, n_elements=n, columns=k)
    if method == "galpha":
        options["rho_infinity"] = rho_infinity
    dz = 1.0 / disc.mesh.h[:, None]                  # 1 / element size

    # --- length floor: the first time l falls to the floor is known from the profile
    t_end, floor_hit = t1, False
    if length_floor is not None:
        if model.state(t0)[0] <= length_floor:
            t_end, floor_hit = t0, True
        else:
            t_hit = deployment.time_at_length(length_floor, after=t0)
            if t_hit is not None and t_hit <= t1:
                t_end, floor_hit = t_hit, True

    if slope_limit is not None:
        s0, e0, _ = _slope(q, dz, model.state(t0)[0])
        if s0 > slope_limit:
            raise InputError(f"the initial state has slope {s0:.3g} rad at element {e0 + 1}, "
                             f"above slope_limit = {slope_limit:g} rad; lower the amplitude "
                             "or pass slope_limit=None")

    # --- stepper and initial acceleration
    nsolves = 0
    if method == "gauss4":
        stepper = _Gauss4(model)
    elif method == "galpha":
        stepper = _GeneralizedAlpha(model, rho_infinity)
    else:
        stepper = _Newmark(model, 0.25 if method == "newmark" else 0.0)
    M0, G0, K0 = model.matrices(t0)
    rhs0 = -banded.matvec(G0, v) - banded.matvec(K0, q)
    rhs0[-1] += model.force_at(t0)
    a = banded.solve(M0, rhs0)
    nsolves += 1
    order = _ORDER[method]
    expo = 1.0 / (order + 1)

    # --- output recording
    out_t: list[float] = []
    out_q: list[np.ndarray] = []
    out_v: list[np.ndarray] = []
    stride = [1, 0]                                      # record every stride-th step

    def record(t, qq, vv):
        out_t.append(t)
        out_q.append(qq.copy())
        out_v.append(vv.copy())

    ie = 0
    if t_eval is None:
        record(t0, q, v)
    else:
        while ie < t_eval.size and t_eval[ie] <= t0:
            record(t_eval[ie], q, v)
            ie += 1

    # --- step size machinery
    span = t1 - t0
    hmax = span if max_step is None else min(max_step, span)
    mode_cap = [math.inf, -1.0]                          # cap, l at last update

    def update_mode_cap(t):
        ell = model.state(t)[0]
        if resolve_modes is None or abs(ell - mode_cap[1]) <= 0.05 * mode_cap[1]:
            return
        Mt, _, Kt = model.matrices(t)
        w = lowest_frequencies(Mt, Kt, resolve_modes)[-1]
        mode_cap[0] = 2.0 * math.pi / w / steps_per_period if w > 0 else math.inf
        mode_cap[1] = ell

    def cfl_step(Mt, Kt):
        return cfl * 2.0 / _omega_max_bound(Mt, Kt)

    def scale(x0, x1):
        return atol + rtol * np.maximum(np.max(np.abs(x0), axis=0), np.max(np.abs(x1), axis=0))

    fixed = dt is not None
    worst_node = -1
    if fixed:
        nfix = max(1, int(math.ceil((t_end - t0) / dt - 1e-9)))
        h = (t_end - t0) / nfix if t_end > t0 else 0.0
    elif method == "central":
        h = cfl_step(M0[1], K0)
    else:
        update_mode_cap(t0)
        if first_step is not None:
            h = first_step
        else:
            # a step of rtol^(1/(p+1)) radians of the state's own frequency (Rayleigh
            # quotients of q and v; the lowest frozen frequency for a state at rest)
            w = 0.0
            for x in (q, v):
                xm = banded.quadratic(M0, x)
                xk = np.abs(banded.quadratic(K0, x))
                ok = xm > 0
                if np.any(ok):
                    w = max(w, float(np.max(np.sqrt(xk[ok] / xm[ok]))))
            if w == 0.0:
                w = float(lowest_frequencies(M0, K0, 1)[0]) or 1.0 / span
            h = 0.5 * rtol ** expo / w
        h = min(h, hmax, mode_cap[0])

    safety, grow, shrink = 0.8, 4.0, 0.2
    nsteps = nrej = 0
    status, event, t_event = 0, None, None
    message = ""
    t = t0
    hmin_rel = 1e-13

    def fail_node(x):
        bad = ~np.isfinite(x)
        return int(np.argmax(np.any(bad, axis=1))) if bad.any() else -1

    with np.errstate(over="ignore", invalid="ignore"):  # blow-ups are detected
        while t < t_end and status == 0 and event is None:
            last = False
            if fixed:
                hs = h
                if nsteps + 1 >= nfix:
                    hs, last = t_end - t, True
            else:
                if method == "central":
                    hs = min(h, hmax)
                else:
                    hs = min(h, hmax, mode_cap[0])
                if t + hs >= t_end - 1e-12 * max(1.0, abs(t_end)) or t + 1.01 * hs > t_end:
                    hs, last = t_end - t, True
                if hs <= hmin_rel * max(1.0, abs(t)):
                    status, event = -1, "step_underflow"
                    message = (f"step size underflow at t = {s.time_to_si(t):.6g} s "
                               f"(step {s.time_to_si(hs):.3g} s, largest error at node "
                               f"{worst_node + 1} of {n}): the tolerance cannot be met; the "
                               "motion is probably unstable or rtol/atol are below round-off")
                    break
            # ---- take the step
            try:
                if method == "gauss4":
                    if fixed:
                        q1, v1, _ = stepper.step(t, hs, q, v)
                        nsolves += 1
                        segs = [(t, q, v, None, t + hs, q1, v1, None)]
                        err = 0.0
                    else:
                        hh = 0.5 * hs
                        qm, vm, _ = stepper.step(t, hh, q, v)
                        q1, v1, _ = stepper.step(t + hh, hh, qm, vm)
                        qc, vc, _ = stepper.step(t, hs, q, v)
                        nsolves += 3
                        eq = (q1 - qc) / 15.0
                        ev = (v1 - vc) / 15.0
                        sq, sv = scale(q, q1), scale(v, v1)
                        err = float(np.max(np.sqrt((np.sum((eq / sq) ** 2, axis=0)
                                                    + np.sum((ev / sv) ** 2, axis=0)) / (2 * n))))
                        segs = [(t, q, v, None, t + hh, qm, vm, None),
                                (t + hh, qm, vm, None, t + hs, q1, v1, None)]
                    a1 = None
                else:
                    q1, v1, a1 = stepper.step(t, hs, q, v, a)
                    nsolves += 1
                    if fixed or method == "central":
                        err = 0.0
                    else:
                        # displacement error of the Newmark family (beta - 1/6) dt^2 da
                        eq = (abs(stepper.beta - 1.0 / 6.0) * hs * hs) * (a1 - a)
                        sq = scale(q, q1)
                        err = float(np.max(np.sqrt(np.sum((eq / sq) ** 2, axis=0) / n)))
                    if method == "galpha":              # algorithmic acceleration
                        segs = [(t, q, v, None, t + hs, q1, v1, None)]
                    else:
                        segs = [(t, q, v, a, t + hs, q1, v1, a1)]
            except np.linalg.LinAlgError:
                status, event = -1, "non_finite"
                message = (f"singular step matrix at t = {s.time_to_si(t):.6g} s: the system "
                           "lost its stiffness (divergence) or the step is unusable")
                break
            if not math.isfinite(err):
                err = math.inf
            if err > 1.0 and not fixed:
                nrej += 1
                h = hs * max(shrink, safety * err ** -expo) if math.isfinite(err) else hs * shrink
                worst = np.abs(eq) / sq
                worst_node = int(np.argmax(np.max(worst, axis=1))) if worst.size else -1
                continue
            # ---- accept: check each segment
            for ta, qa, va, aa, tb, qb, vb, ab_ in segs:
                sb = float(qb.sum() + vb.sum())
                if not math.isfinite(sb):
                    j = fail_node(qb) if fail_node(qb) >= 0 else fail_node(vb)
                    z = disc.mesh.free_nodes[j]
                    cause = ("the step is above the explicit stability limit or the motion "
                             "became unstable" if method == "central" else
                             "the motion became unstable (or the step is far too large)")
                    status, event = -1, "non_finite"
                    message = (f"non-finite state at t = {s.time_to_si(tb):.6g} s, node {j + 1} of "
                               f"{n} (z = {z:.3g}, step {s.time_to_si(tb - ta):.3g} s): {cause}")
                    t = ta
                    break
                hseg = tb - ta
                if slope_limit is not None:
                    lb = model.state(tb)[0]
                    sl, e, c = _slope(qb, dz, lb)
                    if sl > slope_limit:
                        def g(tt, ta=ta, hseg=hseg, qa=qa, va=va, qb=qb, vb=vb):
                            qi, _ = _hermite((tt - ta) / hseg, hseg, qa, va, qb, vb)
                            return _slope(qi, dz, model.state(tt)[0])[0] - slope_limit
                        ga = g(ta)
                        te = brentq(g, ta, tb, xtol=1e-12 * max(1.0, abs(tb))) if ga < 0 else ta
                        qe, ve = _hermite((te - ta) / hseg, hseg, qa, va, qb, vb, aa, ab_)
                        _, e, c = _slope(qe, dz, model.state(te)[0])
                        zz = disc.mesh.nodes
                        status, event, t_event = 1, "slope_limit", te
                        message = (f"the tether slope reached the small-slope limit "
                                   f"{slope_limit:g} rad at t = {s.time_to_si(te):.6g} s "
                                   f"(length {s.length_to_si(model.state(te)[0]):.6g} m, element "
                                   f"{e + 1}, z = {zz[e]:.3g}-{zz[e + 1]:.3g}"
                                   + (f", column {c}" if k > 1 else "") + ")")
                        tb, qb, vb = te, qe, ve
                # outputs in (ta, tb]
                if t_eval is None:
                    if event is not None:
                        record(tb, qb, vb)
                    else:
                        stride[1] += 1
                        if stride[1] >= stride[0] or (last and tb == segs[-1][4]):
                            stride[1] = 0
                            record(tb, qb, vb)
                            if len(out_t) > _MAX_OUTPUT:
                                del out_t[1::2], out_q[1::2], out_v[1::2]
                                stride[0] *= 2
                else:
                    while ie < t_eval.size and t_eval[ie] <= tb:
                        th = (t_eval[ie] - ta) / hseg
                        qi, vi = _hermite(th, hseg, qa, va, qb, vb, aa, ab_)
                        record(t_eval[ie], qi, vi)
                        ie += 1
                if event is not None:
                    break
            if status != 0 or event is not None:
                break
            nsteps += 1
            t = t + hs
            if last:
                t = t_end
            q, v, a = q1, v1, a1 if a1 is not None else a
            if callback is not None:
                callback(t, (t - t0) / span)
            # ---- next step size
            if not fixed:
                if method == "central":
                    h = cfl_step(stepper.last_Mdiag, stepper.last_K)
                else:
                    fac = grow if err == 0.0 else min(grow, max(shrink, safety * err ** -expo))
                    h = hs * fac if not last else h
                    update_mode_cap(t)

    if status == 0 and event is None:
        if floor_hit:
            status, event, t_event = 1, "length_floor", t_end
            message = (f"the length reached the floor {s.length_to_si(length_floor):.6g} m at "
                       f"t = {s.time_to_si(t_end):.6g} s")
        else:
            message = f"reached the end of the time span at t = {s.time_to_si(t_end):.6g} s"
    tt = np.array(out_t)
    Q = np.array(out_q).reshape(-1, n, k)
    V = np.array(out_v).reshape(-1, n, k)
    # energies at the output times (paper eq. 25)
    ell, ld, ldd = deployment.state(tt)
    kin = np.zeros((tt.size, k))
    pot = np.zeros((tt.size, k))
    for i0 in range(0, tt.size, 2000):                  # chunks bound the (nt, 3, n) stacks
        sl_ = slice(i0, i0 + 2000)
        Mt, _, Kt = matrices(disc, ell[sl_], ld[sl_], ldd[sl_], s.Ft, s.mt, lumped=lumped,
                             tip_added_mass=float(load.added_mass))
        with np.errstate(over="ignore", invalid="ignore"):
            kin[sl_], pot[sl_] = energies(Mt, Kt, Q[sl_], V[sl_])
    return Solution(t=tt, q=Q, v=V, length=ell, rate=ld, acceleration=ldd, kinetic=kin,
                    potential=pot, status=status, message=message, deployment=deployment,
                    disc=disc, event=event, t_event=t_event, nsteps=nsteps, nrejected=nrej,
                    method=method, options=options, nsolves=nsolves)
