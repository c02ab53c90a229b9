"""Time integration of ``M(t) q'' + G(t) q' + K(t) q = f(t)`` (paper eq. A5).

Public interface:

* :func:`simulate` - integrate a :class:`~tetherdyn.model.Tether` from an initial state
  (SI: seconds, metres, m/s); returns a :class:`Solution` with the state at output times,
  energies, and why it stopped.
* :data:`STEPPERS` - the registry of stepping methods, each a :class:`Stepper` subclass
  with one ``attempt()``; :data:`METHODS` their one-line descriptions.

Methods (``method=``):

``"gauss4"`` (default)
    Two-stage Gauss-Legendre collocation: order 4, A-stable and symplectic, with
    ``M, G, K`` re-assembled at the two stage times of each step. The unknowns are the
    stage accelerations; interleaved by node their block system is banded (half
    bandwidth 3), so a step costs one ``O(n)`` banded solve. Adaptive steps hold the
    local error, estimated by step doubling (Richardson), to ``rtol``/``atol``: three
    solves per accepted step.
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

All methods share one driver, which knows a stepper only through its class attributes
(``order``, ``control``, ``requires_lumped``) and its ``attempt()``: fixed (``step_s=``)
or adaptive steps, batched columns (initial states of shape ``(n, k)``, one banded solve
with ``k`` right-hand sides, step control over all columns), dense output by cubic
Hermite interpolation at ``t_eval_s``, and events (small slope limit, length floor,
non-finite state, step-size underflow). The model is used only through the interface
of :mod:`tetherdyn.model`.

Kernels (``kernels=``)
----------------------
The arithmetic of a step (forming the step matrices from the model's basis, the
right-hand side, the banded solve, the update) and the driver's per-step reductions
(error norm, non-finite check, slope, Hermite output) run either as compiled numba
kernels (:mod:`tetherdyn.kernels`, ``"numba"``, the default) or as plain NumPy/LAPACK
(``"numpy"``). The choice is :func:`simulate`'s ``kernels=`` argument; its default is
the environment variable ``TETHERDYN_KERNELS`` (``numpy`` or ``numba``), read once when
this module is imported (:data:`DEFAULT_KERNELS`). The two paths give the same results
to round-off (a few ulps times the condition of the step matrices; the banded solves
pivot alike). The kernels are compiled on first use and cached on disk (``cache=True``):
only the first run on a machine pays the compilation (a few seconds).
"""

from __future__ import annotations

import importlib
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from scipy.linalg import get_blas_funcs, get_lapack_funcs

from . import banded
from . import limits as _limits
from .errors import InputError, require_positive
from .fem import energies
from .model import AlongDeployment, Tether
from .qep import lowest_frequencies

__all__ = ["Solution", "simulate", "check_state", "Stepper", "Attempt", "STEPPERS", "METHODS",
           "KERNELS", "DEFAULT_KERNELS", "ENVIRONMENT_KERNELS", "kernel_name",
           "compiled_module"]

KERNELS = ("numba", "numpy")
"""The implementations of the step arithmetic (``kernels=`` of :func:`simulate`)."""


def _environment_kernels() -> str | None:
    name = os.environ.get("TETHERDYN_KERNELS", "").strip().lower() or None
    if name is not None and name not in KERNELS:
        raise InputError(f"TETHERDYN_KERNELS={name!r}: choose numba or numpy")
    return name


ENVIRONMENT_KERNELS: str | None = _environment_kernels()
"""``$TETHERDYN_KERNELS`` read (and checked) once at import; None when it is not set."""

DEFAULT_KERNELS: str = ENVIRONMENT_KERNELS or "numba"
"""Default of ``kernels=``: ``$TETHERDYN_KERNELS`` at import, else ``"numba"``."""


def kernel_name(kernels: str | None, *, fallback: str | None = None) -> str:
    """The kernel path ``kernels`` names, checked; None: :data:`DEFAULT_KERNELS` as it is
    when called (a caller such as :mod:`tetherdyn.reproduce` may switch it), or, with
    ``fallback``, ``$TETHERDYN_KERNELS`` if set, else ``fallback`` (for work that knows it
    is too small to repay the compiled path's start-up)."""
    if kernels is None and fallback is not None:
        kernels = ENVIRONMENT_KERNELS or fallback
    name = DEFAULT_KERNELS if kernels is None else kernels
    if not isinstance(name, str) or name not in KERNELS:
        raise InputError(f"unknown kernels {kernels!r}; choose from {', '.join(KERNELS)}")
    return name


def compiled_module(kernels: str | None, module: str = ".kernels"):
    """The compiled kernels ``module`` (imported on first use) when ``kernels`` names
    the compiled path (:func:`kernel_name`), else None: :mod:`tetherdyn.kernels` for the
    linear steppers, :mod:`tetherdyn.nlkernels` for the nonlinear model and statics."""
    if kernel_name(kernels) != "numba":
        return None
    return importlib.import_module(module, __package__)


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


# ------------------------------------------------------------------------ result
@dataclass(frozen=True, eq=False)
class Solution(AlongDeployment):
    """Result of :func:`simulate`; SI properties over the nondimensional arrays.

    SI: ``time_s`` (nt,), ``deflection_m`` and ``velocity_m_s`` (nt, n, k) at the free
    nodes (the last is the aerostat; the velocity is the rate of change at a fixed
    fraction ``z = x / L`` of the length), ``tip_deflection_m`` (nt, k), ``length_m``,
    ``rate_m_s``, ``acceleration_m_s2`` (nt,), ``kinetic_j``, ``potential_j``,
    ``total_j`` (nt, k), ``event_time_s``.
    Nondimensional (paper variables, :mod:`tetherdyn.system`): ``t_nondim``,
    ``q_nondim``, ``v_nondim``, ``kinetic_nondim``, ``potential_nondim`` and the
    ``*_nondim`` properties.
    ``status`` is 0 when the horizon was reached, 1 when an event stopped the run,
    -1 on failure; ``message`` says why in words; ``event`` names the event
    (``"slope_limit"``, ``"length_floor"``, ``"non_finite"``, ``"exploded"``,
    ``"step_underflow"``).
    ``nsteps`` counts accepted steps, ``nrejected`` rejected ones, ``nsolves`` the
    banded linear solves (the unit of work: a ``gauss4`` adaptive step costs three).
    A run with ``record="tip"`` (``options["record"]``) keeps only the aerostat's row:
    ``q_nondim`` and ``v_nondim`` are (nt, 1, k); the energies are of the full state.
    """

    tether: Tether
    t_nondim: np.ndarray
    q_nondim: np.ndarray
    v_nondim: np.ndarray
    kinetic_nondim: np.ndarray
    potential_nondim: np.ndarray
    status: int
    message: str
    event: str | None = None
    event_time_s: float | None = None
    nsteps: int = 0
    nrejected: int = 0
    method: str = ""
    options: dict = field(default_factory=dict)
    nsolves: int = 0
    @property
    def success(self) -> bool:
        """True unless the integration failed."""
        return self.status >= 0

    # ------------------------------------------------------------------- SI

    @property
    def deflection_m(self) -> np.ndarray:
        """Lateral deflection of the free nodes [m] (nt, n, k)."""
        return self.system.length_to_si(self.q_nondim)

    @property
    def velocity_m_s(self) -> np.ndarray:
        """Rate of change of the deflection at fixed ``z`` [m/s] (nt, n, k)."""
        return self.v_nondim * self.system.velocity_scale

    @property
    def tip_deflection_m(self) -> np.ndarray:
        """Aerostat (tip) deflection [m] (nt, k)."""
        return self.system.length_to_si(self.q_nondim[:, -1, :])

    @property
    def kinetic_j(self) -> np.ndarray:
        """Kinetic energy of the lateral motion [J] (nt, k) (paper eq. 25)."""
        return self.system.energy_to_si(self.kinetic_nondim)

    @property
    def potential_j(self) -> np.ndarray:
        """Potential energy ``1/2 q^T K q`` [J] (nt, k); negative is the signature of
        divergence."""
        return self.system.energy_to_si(self.potential_nondim)

    @property
    def total_j(self) -> np.ndarray:
        """Total energy [J] (nt, k)."""
        return self.kinetic_j + self.potential_j

    # -------------------------------------------------------- nondimensional
    @property
    def tip_nondim(self) -> np.ndarray:
        """Aerostat deflection ``eta_n`` (nt, k)."""
        return self.q_nondim[:, -1, :]

    @property
    def total_nondim(self) -> np.ndarray:
        """Total nondimensional energy (nt, k)."""
        return self.kinetic_nondim + self.potential_nondim


# ---------------------------------------------------------------------- the steppers
@dataclass
class Attempt:
    """One attempted step from ``t`` to ``t + h``.

    ``q, v, a`` the new state (``a`` None for methods without an acceleration state);
    ``segments`` the pieces ``(ta, qa, va, aa, tb, qb, vb, ab)`` the driver checks and
    interpolates (two for step doubling); ``nsolves`` banded solves; ``error_q``,
    ``error_v`` local error estimates (None where the method has none).
    """

    q: np.ndarray
    v: np.ndarray
    a: np.ndarray | None
    segments: list
    nsolves: int
    error_q: np.ndarray | None = None
    error_v: np.ndarray | None = None


class Stepper:
    """One stepping method for a model of the interface of :mod:`tetherdyn.model`.

    Class attributes: ``name``, ``description``, ``order`` (of the local error
    estimate's method), ``control`` (``"error"``: steps from a local error estimate;
    ``"stability"``: steps from :meth:`stable_step`), ``requires_lumped`` (the method
    needs a diagonal mass matrix), ``options`` (the names of :func:`simulate`'s
    method options it uses, recorded in the result). ``attempt(t, h, q, v, a, adaptive)`` returns an
    :class:`Attempt`; ``start(t, q, v)`` the initial acceleration.
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    order: ClassVar[int] = 2
    control: ClassVar[str] = "error"
    requires_lumped: ClassVar[bool] = False
    options: ClassVar[tuple[str, ...]] = ()

    def __init__(self, model: Tether, columns: int, *, rho_infinity: float = 0.8,
                 cfl: float = 0.9, kernels=None):
        self.m = model
        self.n = model.n
        self.k = columns
        self.kn = kernels                    # the compiled kernels module, or None (NumPy)
        self._zero_f = np.zeros((2, columns))

    def _parts(self, ts, rows):
        """``(coef, basis)`` of the rows (:meth:`Tether.combine_parts_nondim`), or for a
        model without that member its formed rows with the identity."""
        parts = getattr(self.m, "combine_parts_nondim", None)
        if parts is not None:
            return parts(ts, rows)
        out = self.m.combine_nondim(ts, rows)
        return np.eye(len(rows)), out.reshape(len(rows), 3 * self.n)

    def _forces(self, ts) -> np.ndarray:
        """Tip forces at the instants ``ts`` as an array (len(ts), k) (one vectorised call
        where the model has ``tip_forces_nondim``)."""
        many = getattr(self.m, "tip_forces_nondim", None)
        if many is not None:
            f = many(ts, self.k)
            if f is None:
                if self._zero_f.shape[0] < len(ts):
                    self._zero_f = np.zeros((len(ts), self.k))
                return self._zero_f[:len(ts)]
            return f
        fs = [self.m.tip_force_nondim(tj, self.k) for tj in ts]
        if all(isinstance(f, float) and f == 0.0 for f in fs):
            if self._zero_f.shape[0] < len(ts):
                self._zero_f = np.zeros((len(ts), self.k))
            return self._zero_f[:len(ts)]
        out = np.empty((len(ts), self.k))
        for i, f in enumerate(fs):
            out[i] = f
        return out

    def start(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Acceleration ``M^-1 (f - G v - K q)`` at ``t`` (one solve)."""
        M, G, K = self.m.combine_nondim([t], [((0, 1.0, 0.0, 0.0),), ((0, 0.0, 1.0, 0.0),),
                                              ((0, 0.0, 0.0, 1.0),)])
        rhs = -banded.matvec(G, v) - banded.matvec(K, q)
        rhs[-1] += self.m.tip_force_nondim(t, self.k)
        return banded.solve(M, rhs)

    def _alpha_step(self, ta, rows, h, q, v, a, beta, gamma, am, af):
        """One step of the generalized-alpha family (Newmark and the central scheme are
        ``am = af = 0``) with ``rows`` ``(S, G, K[, M])`` at ``ta`` in the order of
        :func:`tetherdyn.kernels.alpha_step`, by the kernel or by NumPy/LAPACK; returns
        ``(q1, v1, a1)`` and keeps the formed rows in ``_last``."""
        if self.kn is not None:
            coef, basis = self._parts([ta], rows)
            q1, v1, a1, info = self.kn.alpha_step(coef, basis, self._forces([ta])[0], q, v, a,
                                                  h, beta, gamma, am, af)
            if info != 0:
                raise np.linalg.LinAlgError("singular matrix")
            self._last = (coef, basis)
            return q1, v1, a1
        out = self.m.combine_nondim([ta], rows)
        qp = q + h * v + ((0.5 - beta) * h * h) * a
        vp = v + ((1.0 - gamma) * h) * a
        qa, va = ((1.0 - af) * qp + af * q, (1.0 - af) * vp + af * v) if af else (qp, vp)
        rhs = -banded.matvec(out[1], va) - banded.matvec(out[2], qa)
        if am:
            rhs -= am * banded.matvec(out[3], a)
        rhs[-1] += self.m.tip_force_nondim(ta, self.k)
        a1 = banded.solve(out[0], rhs)
        self._last = out
        return qp + (beta * h * h) * a1, vp + (gamma * h) * a1, a1

    def attempt(self, t: float, h: float, q, v, a, adaptive: bool) -> Attempt:
        raise NotImplementedError

    def stable_step(self) -> float:
        """Largest stable step at the last state (``control == "stability"`` only)."""
        raise NotImplementedError


class Gauss4(Stepper):
    """2-stage Gauss-Legendre collocation on the second-order system."""

    name = "gauss4"
    description = "2-stage Gauss-Legendre collocation (order 4, implicit, A-stable)"
    order = 4

    def __init__(self, model: Tether, columns: int, **options):
        super().__init__(model, columns, **options)
        n = self.n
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
        self.gw = np.array([*_GA.ravel(), *_GA2.ravel(), *_GC])   # constants of the kernel
        kp = getattr(model, "kernel_parts_nondim", None)
        parts = kp() if kp is not None else None
        if parts is None and hasattr(model, "instant_coefficients_nondim"):
            # time-dependent coefficients the kernel cannot evaluate: given per attempt
            parts = (model.combine_parts_nondim([0.0], [((0, 0.0, 0.0, 0.0),)])[1],
                     np.zeros(0), np.zeros((3, 1, 1)),
                     np.array([0.0, 0.0, model.tip_mass_nondim, 0.0]))
        self._kparts = parts            # None: the NumPy route (single) steps
        self._no_inst = np.zeros((0, 7))

    def _weights(self, h: float):
        """Rows: the four blocks ``delta_ij M_i + h a_ij G_i + h^2 (A^2)_ij K_i`` of the
        stage system, then ``K_i`` and ``G_i + h c_i K_i`` of the right-hand side."""
        h2 = h * h
        return [((0, 1.0, h * _GAL[0][0], h2 * _GA2L[0][0]),),
                ((0, 0.0, h * _GAL[0][1], h2 * _GA2L[0][1]),),
                ((1, 0.0, h * _GAL[1][0], h2 * _GA2L[1][0]),),
                ((1, 1.0, h * _GAL[1][1], h2 * _GA2L[1][1]),),
                ((0, 0.0, 0.0, 1.0),), ((0, 0.0, 1.0, h * _GCL[0]),),
                ((1, 0.0, 0.0, 1.0),), ((1, 0.0, 1.0, h * _GCL[1]),)]

    def single(self, t: float, h: float, q: np.ndarray, v: np.ndarray, f=None):
        """One collocation step of size ``h`` (one banded solve, NumPy and LAPACK);
        ``f`` the tip forces at its two stage instants (rows of :meth:`_forces`) when
        the caller has them."""
        m, n = self.m, self.n
        ts = [t + _GCL[0] * h, t + _GCL[1] * h]
        out = m.combine_nondim(ts, self._weights(h)).reshape(8, 3 * n)
        if f is None:
            f = self._forces(ts)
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
        return q1, v1

    def _fused(self, t, h, q, v, adaptive):
        """The attempt by one compiled call (:func:`tetherdyn.kernels.gauss4_attempt`)."""
        c0, c1 = _GCL
        if adaptive:
            hh = 0.5 * h
            tm = t + hh
            ts = [t + c0 * hh, t + c1 * hh, tm + c0 * hh, tm + c1 * hh, t + c0 * h, t + c1 * h]
        else:
            ts = [t + c0 * h, t + c1 * h]
        basis, brk, poly, par = self._kparts
        inst = self._no_inst if brk.size else self.m.instant_coefficients_nondim(ts)
        q1, v1, qm, vm, eq, ev, info = self.kn.gauss4_attempt(
            basis, brk, poly, par, inst, np.array(ts), self._forces(ts), q, v, h, self.gw,
            self.bA[0], self.bA[1], adaptive)
        if info != 0:
            raise np.linalg.LinAlgError("singular step matrix")
        if not adaptive:
            return Attempt(q1, v1, None, [(t, q, v, None, t + h, q1, v1, None)], 1)
        return Attempt(q1, v1, None,
                       [(t, q, v, None, t + hh, qm, vm, None),
                        (t + hh, qm, vm, None, t + h, q1, v1, None)], 3, eq, ev)

    def attempt(self, t, h, q, v, a, adaptive):
        if self.kn is not None and self._kparts is not None:
            return self._fused(t, h, q, v, adaptive)
        if not adaptive:
            q1, v1 = self.single(t, h, q, v)
            return Attempt(q1, v1, None, [(t, q, v, None, t + h, q1, v1, None)], 1)
        hh = 0.5 * h
        tm = t + hh
        c0, c1 = _GCL
        # the tip forces at the attempt's six stage instants in one call, as _fused
        f = self._forces([t + c0 * hh, t + c1 * hh, tm + c0 * hh, tm + c1 * hh,
                          t + c0 * h, t + c1 * h])
        qm, vm = self.single(t, hh, q, v, f[0:2])
        q1, v1 = self.single(tm, hh, qm, vm, f[2:4])
        qc, vc = self.single(t, h, q, v, f[4:6])
        return Attempt(q1, v1, None,
                       [(t, q, v, None, t + hh, qm, vm, None),
                        (t + hh, qm, vm, None, t + h, q1, v1, None)],
                       3, (q1 - qc) / 15.0, (v1 - vc) / 15.0)


class Newmark(Stepper):
    """Newmark's average-acceleration scheme (``beta = 1/4``, ``gamma = 1/2``)."""

    name = "newmark"
    description = "Newmark average acceleration (order 2, implicit, A-stable)"
    beta = 0.25

    def _rows(self, h: float):
        """Rows ``M + h/2 G + beta h^2 K``, ``G``, ``K`` (the order of
        :func:`tetherdyn.kernels.alpha_step`)."""
        bh2 = self.beta * h * h
        return [((0, 1.0, 0.5 * h, bh2),), ((0, 0.0, 1.0, 0.0),), ((0, 0.0, 0.0, 1.0),)]

    def attempt(self, t, h, q, v, a, adaptive):
        t1 = t + h
        q1, v1, a1 = self._alpha_step(t1, self._rows(h), h, q, v, a, self.beta, 0.5, 0.0, 0.0)
        err = (abs(self.beta - 1.0 / 6.0) * h * h) * (a1 - a) if adaptive else None
        return Attempt(q1, v1, a1, [(t, q, v, a, t1, q1, v1, a1)], 1, err)


class CentralDifference(Newmark):
    """The paper's explicit scheme: Newmark ``beta = 0`` with lumped mass, step from a
    Gershgorin bound on the highest frequency."""

    name = "central"
    description = "explicit central differences with lumped mass (order 2, CFL-limited)"
    beta = 0.0
    control = "stability"
    requires_lumped = True
    options = ("cfl",)

    def __init__(self, model: Tether, columns: int, *, cfl: float = 0.9, **options):
        super().__init__(model, columns, **options)
        self.cfl = cfl

    def _rows(self, h: float):
        return [((0, 1.0, 0.5 * h, 0.0),), ((0, 0.0, 1.0, 0.0),), ((0, 0.0, 0.0, 1.0),),
                ((0, 1.0, 0.0, 0.0),)]

    def attempt(self, t, h, q, v, a, adaptive):
        return super().attempt(t, h, q, v, a, False)

    def stable_step_at(self, M: np.ndarray, K: np.ndarray) -> float:
        """``cfl * 2 / omega_max`` for diagonal ``M`` (banded (3, n)) and ``K``."""
        return self.cfl * 2.0 / _omega_max_bound(M[1], K)

    def stable_step(self) -> float:
        last = self._last
        if isinstance(last, tuple):                      # compiled path: (coef, basis)
            coef, basis = last
            mk = coef[[3, 2]].dot(basis).reshape(2, 3, self.n)
            return self.stable_step_at(mk[0], mk[1])
        return self.stable_step_at(last[3], last[2])


class GeneralizedAlpha(Stepper):
    """Generalized-alpha (Chung & Hulbert 1993) with spectral radius ``rho`` at infinity.

    ``M a_{n+1-am} + G v_{n+1-af} + K q_{n+1-af} = f`` with ``M, G, K, f`` at
    ``t_n + (1 - af) h`` and Newmark updates; second order, unconditionally stable,
    damping the unresolved high modes by ``rho`` per step (``rho = 1``: no damping).
    ``a`` is the algorithmic acceleration (so outputs interpolate without it). Like every
    generalized-alpha scheme started from the true acceleration, an unresolved mode
    overshoots in the first steps before it decays.
    """

    name = "galpha"
    description = "generalized-alpha (order 2, implicit, damps unresolved high modes)"
    options = ("rho_infinity",)

    def __init__(self, model: Tether, columns: int, *, rho_infinity: float = 0.8, **options):
        super().__init__(model, columns, **options)
        rho = rho_infinity
        self.am = (2.0 * rho - 1.0) / (rho + 1.0)
        self.af = rho / (rho + 1.0)
        self.gamma = 0.5 - self.am + self.af
        self.beta = 0.25 * (1.0 - self.am + self.af) ** 2

    def attempt(self, t, h, q, v, a, adaptive):
        am, af, gm, bt = self.am, self.af, self.gamma, self.beta
        ta = t + (1.0 - af) * h
        cg = (1.0 - af) * gm * h
        ck = (1.0 - af) * bt * h * h
        q1, v1, a1 = self._alpha_step(ta, [((0, 1.0 - am, cg, ck),), ((0, 0.0, 1.0, 0.0),),
                                           ((0, 0.0, 0.0, 1.0),), ((0, 1.0, 0.0, 0.0),)],
                                      h, q, v, a, bt, gm, am, af)
        err = (abs(bt - 1.0 / 6.0) * h * h) * (a1 - a) if adaptive else None
        return Attempt(q1, v1, a1, [(t, q, v, None, t + h, q1, v1, None)], 1, err)


STEPPERS: dict[str, type[Stepper]] = {
    cls.name: cls for cls in (Gauss4, Newmark, GeneralizedAlpha, CentralDifference)}
"""The stepping methods by name."""

METHODS: dict[str, str] = {name: cls.description for name, cls in STEPPERS.items()}
"""One-line descriptions of the stepping methods."""


# ----------------------------------------------------------------- helpers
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


def _compiled_hermite(kn):
    """:func:`_hermite` by the compiled kernel (same arguments)."""
    def hermite(theta, h, q0, v0, q1, v1, a0=None, a1=None):
        if a0 is None:
            return kn.hermite(float(theta), h, q0, v0, q1, v1, q0, q1, False)
        return kn.hermite(float(theta), h, q0, v0, q1, v1, a0, a1, True)
    return hermite


def _state_sum(q: np.ndarray, v: np.ndarray) -> float:
    """``sum(q) + sum(v)``: finite unless the state is."""
    return q.sum() + v.sum()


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
def check_state(unknowns: int, q0, v0=None) -> tuple[np.ndarray, np.ndarray]:
    """Validate an initial state of ``unknowns`` unknowns; return float copies of shape ``(n, k)``.

    ``q0`` of shape ``(n,)`` or ``(n, k)``; ``v0`` the same shape or None (rest). Units
    are the caller's (the check is on shapes and finiteness).
    """
    n = unknowns
    try:
        q = np.array(q0, dtype=float)
    except (TypeError, ValueError):
        raise InputError("the initial deflection must be an array of numbers") from None
    if q.ndim == 1:
        q = q[:, None]
    if q.ndim != 2 or q.shape[0] != n or q.shape[1] < 1:
        raise InputError(f"the initial deflection must have shape ({n},) or ({n}, k) for "
                         f"{n} elements, got {np.shape(q0)}")
    if not np.all(np.isfinite(q)):
        raise InputError(f"the initial deflection has non-finite entries (first at node "
                         f"{int(np.argmax(~np.isfinite(q).all(axis=1))) + 1})")
    if v0 is None:
        return q, np.zeros_like(q)
    try:
        v = np.array(v0, dtype=float)
    except (TypeError, ValueError):
        raise InputError("the initial velocity must be an array of numbers") from None
    if v.ndim == 1:
        v = v[:, None]
    if v.shape != q.shape:
        raise InputError(f"the initial velocity must have the shape of the deflection "
                         f"{np.shape(q0)}, got {np.shape(v0)}")
    if not np.all(np.isfinite(v)):
        raise InputError("the initial velocity has non-finite entries")
    return q, v


def _optional_positive(name: str, value, unit: str) -> float | None:
    return None if value is None else require_positive(name, value, unit)


def _check_run(tether: Tether, q, v, t0: float, t1: float, t_eval, dt, max_step, rtol: float,
               length_floor) -> None:
    """Refuse, before any allocation, a run the numerics cannot take: ``rtol >= 1``, a
    tether its net lift cannot hold at the start, an initial deflection beyond
    :data:`~tetherdyn.limits.GROWTH_LIMIT` lengths, a length floor not below the start,
    a step below the round-off of the span, or a run over budget
    (:func:`tetherdyn.limits.check_simulation`)."""
    s = tether.system
    if rtol >= 1.0:
        raise InputError(f"rtol = {rtol:g} accepts any error (a relative tolerance must be "
                         "below 1; integrator.rtol, e.g. 1e-6)")
    ell0 = tether.state_nondim(t0)[0]
    L0 = float(s.length_to_si(ell0))
    weight = s.tether_mass_per_length * s.gravity * L0
    if weight >= s.net_lift:
        raise InputError(f"the net lift {s.net_lift:.4g} N cannot lift the initial tether: "
                         f"{L0:.4g} m weighs {weight:.4g} N (zero base tension at "
                         f"{s.zero_base_tension_length:.4g} m); raise buoyancy_n or shorten it")
    peak = float(np.max(np.abs(q))) if np.size(q) else 0.0
    if peak > _limits.GROWTH_LIMIT * ell0:
        raise InputError(f"the initial deflection {s.length_to_si(peak):.3g} m exceeds "
                         f"{_limits.GROWTH_LIMIT:g} tether lengths ({L0:.4g} m): not a "
                         "state of the tether; lower the amplitude")
    if length_floor is not None and length_floor > ell0 * (1 + 1e-12):
        raise InputError(f"length_floor_m = {s.length_to_si(length_floor):.6g} m is above "
                         f"the length at the start, {L0:.6g} m (events.length_floor_m)")
    span = t1 - t0
    steps, how, opt = 1.0, "one step", "shorten the run (integrator.t_end_s)"
    for h, name in ((max_step, "max_step_s"), (dt, "step_s")):
        if h is not None:
            _limits.check_step(h, t0, t1, to_si=s.time_to_si, option=f"integrator.{name}")
            steps, how = math.ceil(span / h), f"span / {name}"
            opt = f"raise integrator.{name} or shorten the run"
    forced = tether.load.force_n is not None
    if dt is None and (forced or np.any(q) or np.any(v)):
        w = math.inf
        for tj in (t0, t1):
            Mj, _, Kj = tether.matrices_nondim(tj)
            w = min(w, float(lowest_frequencies(Mj, Kj, 1)[0]))
        if span * w / math.pi > steps:
            steps, how = span * w / math.pi, "2 per period of mode 1"
            opt = "shorten the run (integrator.t_end_s)"
    rows = None if t_eval is None else int(np.size(t_eval))
    _limits.check_simulation(
        n=tether.n, columns=int(np.shape(q)[1]) if np.ndim(q) > 1 else 1, rows=rows,
        span_nondim=span, steps=float(steps), to_si=s.time_to_si,
        rows_option="integrator.output_points (t_eval_s)",
        steps_option=opt, steps_detail=how)


def simulate(
    tether: Tether,
    deflection_m: np.ndarray | None = None,
    velocity_m_s: np.ndarray | None = None,
    *,
    t_span_s: tuple[float, float] | None = None,
    t_eval_s: np.ndarray | None = None,
    method: str = "gauss4",
    step_s: float | None = None,
    rtol: float = 1e-6,
    atol: float = 1e-12,
    slope_limit_rad: float | None = 0.1,
    length_floor_m: float | None = None,
    callback: Callable[[float, float], None] | None = None,
    max_step_s: float | None = None,
    first_step_s: float | None = None,
    resolve_modes: int | None = None,
    steps_per_period: float = 20.0,
    cfl: float = 0.9,
    rho_infinity: float = 0.8,
    kernels: str | None = None,
    record: str = "states",
    observer: Callable[[np.ndarray, np.ndarray, np.ndarray], None] | None = None,
) -> Solution:
    """Integrate ``tether`` from an initial state over ``t_span_s``.

    Parameters
    ----------
    tether:
        The model (:class:`~tetherdyn.model.Tether`: deployment, mesh, mass lumping,
        loads on the aerostat).
    deflection_m, velocity_m_s:
        Initial lateral deflection [m] and its rate [m/s] at the free nodes (see
        :mod:`tetherdyn.initial`), shape ``(n,)`` or ``(n, k)``: ``k`` columns are
        advanced together (they share ``M, G, K``; each may have its own tip force).
        Default: the straight tether at rest.
    t_span_s:
        ``(start, end)`` [s], inside the deployment (default: the whole deployment).
    t_eval_s:
        Output times [s] (increasing, inside ``t_span_s``); the state there is
        interpolated (cubic Hermite) between accepted steps. Default: every accepted
        step (at most about 20000 rows: past that every second, fourth, ... step). A run
        stopped by an event returns the ``t_eval_s`` points before the event; with the
        default output the event state is the last row.
    method:
        A name in :data:`STEPPERS`: ``"gauss4"`` (default), ``"newmark"``, ``"galpha"``
        or ``"central"`` (the explicit scheme needs ``tether.lumped_mass``).
    step_s:
        Fixed step [s] (the span is divided into equal steps no longer than this);
        default adaptive.
    rtol, atol:
        Local error tolerances of the adaptive implicit schemes (relative to each
        column's largest deflection / velocity; ``atol`` in the nondimensional
        deflection ``eta = y / L0``). Not used by ``"central"``, whose step is set by
        stability (``cfl``).
    slope_limit_rad:
        Stop when the largest tether slope ``|dy/dx|`` exceeds this (the small-slope
        model no longer holds); ``None`` disables the check.
    length_floor_m:
        Stop when the length falls to this [m].
    callback:
        ``callback(time_s, fraction_done)`` after every accepted step (progress bars).
    max_step_s, first_step_s:
        Largest / first adaptive step [s].
    resolve_modes:
        Cap the adaptive step at ``1/steps_per_period`` of the period of mode
        ``resolve_modes`` of the frozen system (updated when ``l`` changes by 5 %).
    cfl:
        Safety factor on the stability limit ``2 / omega_max`` of ``"central"``.
    rho_infinity:
        Spectral radius of ``"galpha"`` for unresolved modes, in ``[0, 1]``
        (1: no numerical damping).
    kernels:
        ``"numba"`` (compiled kernels) or ``"numpy"``; default :data:`DEFAULT_KERNELS`
        (the environment variable ``TETHERDYN_KERNELS``). Same results to round-off.
    record:
        ``"states"`` (default): keep the deflection and velocity of every node at every
        output time; ``"tip"``: keep only the aerostat's (``q_nondim``, ``v_nondim`` of
        shape (nt, 1, k)), the full states living only in blocks of output rows (the
        energies and ``observer`` see them): the memory of a long
        many-column run stays bounded. The results are the same. Needs ``t_eval_s``.
    observer:
        ``observer(t_nondim, q_nondim, v_nondim)`` with each block of output rows the
        Solution keeps, in order (nondimensional; (b,), (b, n, k), (b, n, k); the
        arrays are reused after the call; with ``record="states"`` one block, all
        rows): reductions over the full states (e.g. peak inclinations) without
        keeping them.

    Returns
    -------
    Solution
        ``status`` 0 (end reached), 1 (event) or -1 (failure: non-finite state, a
        finite state exploding beyond :data:`~tetherdyn.limits.GROWTH_LIMIT` tether
        lengths, or step-size underflow; the arrays hold the run up to the failure: after
        an explosion the last row is the state of the step that crossed the bound, or
        with ``t_eval_s`` the last output time up to that step).
    """
    if not isinstance(tether, Tether):
        raise InputError("simulate: the first argument must be a Tether "
                         "(tetherdyn.Tether(deployment, mesh=...))")
    if method not in STEPPERS:
        raise InputError(f"unknown method {method!r}; choose from {', '.join(STEPPERS)}")
    if record not in ("states", "tip"):
        raise InputError(f"record must be 'states' or 'tip', got {record!r}")
    if record == "tip" and t_eval_s is None:
        raise InputError("record='tip' needs the output times t_eval_s")
    cls = STEPPERS[method]
    kn = compiled_module(kernels)
    hermite, slope, state_sum = _hermite, _slope, _state_sum
    if kn is not None:
        hermite, slope, state_sum = (_compiled_hermite(kn), kn.slope, kn.finite_sum)
    if cls.requires_lumped and not tether.lumped_mass:
        raise InputError(f"method {method!r} is an explicit lumped-mass scheme; build the "
                         "Tether with lumped_mass=True")
    deployment = tether.deployment
    disc = tether.disc
    s = tether.system
    if t_span_s is None:
        t0, t1 = deployment.horizon_nondim
    else:
        try:
            a_s, b_s = (float(x) for x in t_span_s)
        except (TypeError, ValueError):
            raise InputError(f"t_span_s must be two numbers of seconds (start, end), "
                             f"got {t_span_s!r}") from None
        if not (np.isfinite(a_s) and np.isfinite(b_s) and b_s > a_s):
            raise InputError(f"t_span_s must be finite and increasing, got {t_span_s!r}")
        t0, t1 = float(s.time_to_nondim(a_s)), float(s.time_to_nondim(b_s))
        deployment.check_times_nondim([t0, t1])
    rtol = require_positive("rtol", rtol)
    atol = require_positive("atol", atol)
    cfl = require_positive("cfl", cfl)
    dt = _optional_positive("step_s", step_s, "s")
    max_step = _optional_positive("max_step_s", max_step_s, "s")
    first_step = _optional_positive("first_step_s", first_step_s, "s")
    slope_limit = _optional_positive("slope_limit_rad", slope_limit_rad, "rad")
    length_floor = _optional_positive("length_floor_m", length_floor_m, "m")
    dt, max_step, first_step = (None if x is None else float(s.time_to_nondim(x))
                                for x in (dt, max_step, first_step))
    length_floor = None if length_floor is None else float(s.length_to_nondim(length_floor))
    if resolve_modes is not None and (not isinstance(resolve_modes, int | np.integer)
                                      or not 1 <= resolve_modes <= disc.n):
        raise InputError(f"resolve_modes must be an integer from 1 to {disc.n}, "
                         f"got {resolve_modes!r}")
    steps_per_period = require_positive("steps_per_period", steps_per_period)
    rho_infinity = float(rho_infinity)
    if not 0.0 <= rho_infinity <= 1.0:
        raise InputError(f"rho_infinity must be in [0, 1], got {rho_infinity:g}")
    if deflection_m is None:
        if velocity_m_s is not None:
            raise InputError("a velocity needs a deflection (pass both, or neither for rest)")
        deflection_m = np.zeros(disc.n)
    q, v = check_state(disc.n, deflection_m, velocity_m_s)
    q = s.length_to_nondim(q)
    v = v / s.velocity_scale
    n, k = q.shape
    t_eval = None
    if t_eval_s is not None:
        t_eval_s = np.asarray(t_eval_s, dtype=float).ravel()
        if (t_eval_s.size == 0 or not np.all(np.isfinite(t_eval_s))
                or np.any(np.diff(t_eval_s) < 0)):
            raise InputError("t_eval_s must be non-empty, finite and non-decreasing")
        t_eval = s.time_to_nondim(t_eval_s)
        tol = 1e-12 * max(1.0, abs(t1))
        if t_eval.size and (t_eval[0] < t0 - tol or t_eval[-1] > t1 + tol):
            raise InputError(f"t_eval_s from {t_eval_s[0]:.6g} s to {t_eval_s[-1]:.6g} s "
                             f"leaves the time span [{s.time_to_si(t0):.6g}, "
                             f"{s.time_to_si(t1):.6g}] s")
        t_eval = np.clip(t_eval, t0, t1)
    _check_run(tether, q, v, t0, t1, t_eval, dt, max_step, rtol, length_floor)

    model = tether
    options = dict(method=method, rtol=rtol, atol=atol, step_s=step_s,
                   lumped_mass=tether.lumped_mass, adaptive=dt is None,
                   slope_limit_rad=slope_limit, length_floor_m=length_floor_m,
                   max_step_s=max_step_s, first_step_s=first_step_s,
                   resolve_modes=resolve_modes, steps_per_period=steps_per_period,
                   n_elements=n, columns=k, kernels="numpy" if kn is None else "numba",
                   record=record)
    options.update({k: v for k, v in dict(rho_infinity=rho_infinity, cfl=cfl).items()
                    if k in cls.options})
    dz = 1.0 / disc.mesh.h[:, None]                  # 1 / element size

    # --- length floor: the first time l falls to the floor is known from the profile
    t_end, floor_hit = t1, False
    if length_floor is not None:
        if model.state_nondim(t0)[0] <= length_floor:
            t_end, floor_hit = t0, True
        else:
            t_hit = deployment.time_at_length_nondim(length_floor, after=t0)
            if t_hit is not None and t_hit <= t1:
                t_end, floor_hit = t_hit, True

    if slope_limit is not None:
        s0, e0, _ = slope(q, dz, model.state_nondim(t0)[0])
        if s0 > slope_limit:
            raise InputError(f"the initial state has slope {s0:.3g} rad at element {e0 + 1}, "
                             f"above the slope limit {slope_limit:g} rad; lower the "
                             "amplitude or raise the slope limit (events.slope_limit_rad; "
                             "false switches the check off)")

    # --- stepper and initial acceleration
    stepper = cls(model, k, rho_infinity=rho_infinity, cfl=cfl, kernels=kn)
    a = stepper.start(t0, q, v)
    nsolves = 1
    expo = 1.0 / (cls.order + 1)
    by_error = cls.control == "error"

    # --- output recording
    out_t: list[float] = []
    out_q: list[np.ndarray] = []
    out_v: list[np.ndarray] = []
    stride = [1, 0]                                      # record every stride-th step
    kparts = getattr(model, "kernel_parts_nondim", None) if kn is not None else None
    kparts = kparts() if kparts is not None else None

    def block_energies(tt, Q, V):
        """Energies (paper eq. 25) of the states ``Q, V`` at the output times ``tt``."""
        if kparts is not None:                           # compiled, no (nt, 3, n) stacks
            return kn.energies(*kparts, tt, Q, V)
        kin = np.zeros((tt.size, k))
        pot = np.zeros((tt.size, k))
        for i0 in range(0, tt.size, 2000):              # chunks bound the (nt, 3, n) stacks
            sl_ = slice(i0, i0 + 2000)
            Mt, _, Kt = model.matrices_nondim(tt[sl_])
            with np.errstate(over="ignore", invalid="ignore"):
                kin[sl_], pot[sl_] = energies(Mt, Kt, Q[sl_], V[sl_])
        return kin, pot

    # with t_eval the number of rows is known: written in place (no list of copies)
    buf_q = buf_v = None
    tip_only = record == "tip"
    blk = {}
    if tip_only:                      # full states only in a block of rows, then reduced
        blk = dict(size=max(1, min(t_eval.size, 2**18 // max(1, n * k))), fill=0, start=0,
                   tips_q=[], tips_v=[], kin=[], pot=[])
        buf_q = np.empty((blk["size"], n, k))
        buf_v = np.empty((blk["size"], n, k))
    elif t_eval is not None:
        buf_q = np.empty((t_eval.size, n, k))
        buf_v = np.empty((t_eval.size, n, k))

    def flush():
        m = blk["fill"]
        if m == 0:
            return
        tt = np.array(out_t[blk["start"]:blk["start"] + m])
        Qb, Vb = buf_q[:m], buf_v[:m]
        kin_b, pot_b = block_energies(tt, Qb, Vb)
        blk["kin"].append(kin_b)
        blk["pot"].append(pot_b)
        blk["tips_q"].append(Qb[:, -1:, :].copy())
        blk["tips_v"].append(Vb[:, -1:, :].copy())
        if observer is not None:
            observer(tt, Qb, Vb)
        blk["start"] += m
        blk["fill"] = 0

    def record(t, qq, vv):
        if tip_only:
            i = blk["fill"]
            buf_q[i] = qq
            buf_v[i] = vv
            out_t.append(t)
            blk["fill"] = i + 1
            if blk["fill"] == blk["size"]:
                flush()
            return
        if buf_q is not None:
            i = len(out_t)
            buf_q[i] = qq
            buf_v[i] = vv
            out_t.append(t)
            return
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
        if resolve_modes is None:
            return
        ell = model.state_nondim(t)[0]
        if abs(ell - mode_cap[1]) <= 0.05 * mode_cap[1]:
            return
        Mt, _, Kt = model.matrices_nondim(t)
        w = lowest_frequencies(Mt, Kt, resolve_modes)[-1]
        mode_cap[0] = 2.0 * math.pi / w / steps_per_period if w > 0 else math.inf
        mode_cap[1] = ell

    def scale(x0, x1):
        return atol + rtol * np.maximum(np.max(np.abs(x0), axis=0), np.max(np.abs(x1), axis=0))

    fixed = dt is not None
    worst_node = -1
    if fixed:
        nfix = max(1, int(math.ceil((t_end - t0) / dt - 1e-9)))
        h = (t_end - t0) / nfix if t_end > t0 else 0.0
    elif not by_error:
        M0, _, K0 = model.matrices_nondim(t0)
        h = stepper.stable_step_at(M0, K0)
    else:
        update_mode_cap(t0)
        if first_step is not None:
            h = first_step
        else:
            # a step of rtol^(1/(p+1)) radians of the state's own frequency (Rayleigh
            # quotients of q and v; the lowest frozen frequency for a state at rest)
            M0, _, K0 = model.matrices_nondim(t0)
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

    growth = _limits.GROWTH_LIMIT
    # |q_j| <= sum_i |dq_i| <= l * (largest slope): a state within the slope limit is
    # within slope_limit lengths, so the explosion check is needed only without it
    check_growth = slope_limit is None or slope_limit > growth
    explicit_cause = ("the step is above the explicit stability limit or the motion became "
                      "unstable")
    ell_min = max(float(deployment.minimum_length_nondim()[0]), 0.0)

    def explosion(qb, tb) -> float | None:
        """The largest deflection [lengths] of a finite state beyond ``GROWTH_LIMIT``
        tether lengths, else None (its sum of squares bounds it from above against the
        shortest length of the run: one dot product a step, the length looked up only
        past that bound)."""
        flat = qb.reshape(-1)
        if not float(flat @ flat) > (growth * ell_min) ** 2:
            return None
        peak = float(np.max(np.abs(flat))) / model.state_nondim(tb)[0]
        return peak if peak > growth else None

    with np.errstate(over="ignore", invalid="ignore"):  # blow-ups are detected
        while t < t_end and status == 0 and event is None:
            last = False
            if fixed:
                hs = h
                if nsteps + 1 >= nfix:
                    hs, last = t_end - t, True
            else:
                hs = min(h, hmax, mode_cap[0]) if by_error else min(h, hmax)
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
            adaptive = by_error and not fixed
            try:
                att = stepper.attempt(t, hs, q, v, a, adaptive)
            except np.linalg.LinAlgError:
                status, event = -1, "non_finite"
                message = (f"singular step matrix at t = {s.time_to_si(t):.6g} s: the system "
                           "lost its stiffness (divergence) or the step is unusable")
                break
            nsolves += att.nsolves
            q1, v1, a1, segs = att.q, att.v, att.a, att.segments
            err = 0.0
            if adaptive:
                if kn is not None:
                    ev = att.error_v
                    err = float(kn.error_norm(q, q1, att.error_q, v, v1,
                                              att.error_q if ev is None else ev, atol, rtol,
                                              ev is not None))
                else:
                    sq = scale(q, q1)
                    acc = np.sum((att.error_q / sq) ** 2, axis=0)
                    dof = n
                    if att.error_v is not None:
                        acc = acc + np.sum((att.error_v / scale(v, v1)) ** 2, axis=0)
                        dof = 2 * n
                    err = float(np.max(np.sqrt(acc / dof)))
                if not math.isfinite(err):
                    err = math.inf
                if err > 1.0:
                    nrej += 1
                    h = (hs * max(shrink, safety * err ** -expo) if math.isfinite(err)
                         else hs * shrink)
                    worst = np.abs(att.error_q) / scale(q, q1)
                    worst_node = int(np.argmax(np.max(worst, axis=1))) if worst.size else -1
                    continue
            # ---- accept: check each segment
            for ta, qa, va, aa, tb, qb, vb, ab_ in segs:
                sb = float(state_sum(qb, vb))
                if not math.isfinite(sb):
                    j = fail_node(qb)
                    j = j if j >= 0 else fail_node(vb)
                    z = disc.mesh.free_nodes[j]
                    cause = ("the motion became unstable (or the step is far too large)"
                             if by_error else explicit_cause)
                    status, event = -1, "non_finite"
                    message = (f"non-finite state at t = {s.time_to_si(tb):.6g} s, node {j + 1} of "
                               f"{n} (z = {z:.3g}, step {s.time_to_si(tb - ta):.3g} s): {cause}")
                    t = ta
                    break
                hseg = tb - ta
                if slope_limit is not None:
                    lb = model.state_nondim(tb)[0]
                    sl, e, c = slope(qb, dz, lb)
                    if sl > slope_limit:
                        def g(tt, ta=ta, hseg=hseg, qa=qa, va=va, qb=qb, vb=vb):
                            qi, _ = hermite((tt - ta) / hseg, hseg, qa, va, qb, vb)
                            return slope(qi, dz, model.state_nondim(tt)[0])[0] - slope_limit
                        ga = g(ta)
                        from scipy.optimize import brentq  # noqa: PLC0415 - heavy

                        te = brentq(g, ta, tb, xtol=1e-12 * max(1.0, abs(tb))) if ga < 0 else ta
                        qe, ve = hermite((te - ta) / hseg, hseg, qa, va, qb, vb, aa, ab_)
                        _, e, c = slope(qe, dz, model.state_nondim(te)[0])
                        zz = disc.mesh.nodes
                        status, event, t_event = 1, "slope_limit", te
                        message = (f"the tether slope reached the small-slope limit "
                                   f"{slope_limit:g} rad at t = {s.time_to_si(te):.6g} s "
                                   f"(length {s.length_to_si(model.state_nondim(te)[0]):.6g} m, "
                                   f"element {e + 1}, z = {zz[e]:.3g}-{zz[e + 1]:.3g}"
                                   + (f", column {c}" if k > 1 else "") + ")")
                        tb, qb, vb = te, qe, ve
                if event is None and check_growth:
                    peak = explosion(qb, tb)
                    if peak is not None:
                        j = int(np.argmax(np.max(np.abs(qb), axis=1)))
                        cause = ("the motion is unstable (the small-slope model stopped "
                                 "holding long before)" if by_error else explicit_cause)
                        status, event, t_event = -1, "exploded", tb
                        message = (f"the deflection exceeded {growth:g} tether lengths "
                                   f"({peak:.3g}) at t = {s.time_to_si(tb):.6g} s, node "
                                   f"{j + 1} of {n} (z = {disc.mesh.free_nodes[j]:.3g}, "
                                   f"step {s.time_to_si(hseg):.3g} s): {cause}")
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
                        qi, vi = hermite(th, hseg, qa, va, qb, vb, aa, ab_)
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
                callback(float(s.time_to_si(t)), (t - t0) / span)
            # ---- next step size
            if not fixed:
                if not by_error:
                    h = stepper.stable_step()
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
    if tip_only:
        flush()
        Q = np.concatenate(blk["tips_q"]) if blk["tips_q"] else np.empty((0, 1, k))
        V = np.concatenate(blk["tips_v"]) if blk["tips_v"] else np.empty((0, 1, k))
        kin = np.concatenate(blk["kin"]) if blk["kin"] else np.zeros((0, k))
        pot = np.concatenate(blk["pot"]) if blk["pot"] else np.zeros((0, k))
        buf_q = buf_v = None
        blk.clear()
    else:
        if buf_q is not None:
            m_out = len(out_t)
            Q, V = (buf_q, buf_v) if m_out == t_eval.size else (buf_q[:m_out].copy(),
                                                                buf_v[:m_out].copy())
        else:
            Q = np.array(out_q).reshape(-1, n, k)
            V = np.array(out_v).reshape(-1, n, k)
        out_q.clear()
        out_v.clear()
        # energies at the output times (paper eq. 25)
        kin, pot = block_energies(tt, Q, V)
    sol = Solution(tether=tether, t_nondim=tt, q_nondim=Q, v_nondim=V, kinetic_nondim=kin,
                   potential_nondim=pot, status=status, message=message, event=event,
                   event_time_s=None if t_event is None else float(s.time_to_si(t_event)),
                   nsteps=nsteps, nrejected=nrej, method=method, options=options,
                   nsolves=nsolves)
    if observer is not None and not tip_only:            # the rows the Solution keeps
        observer(sol.t_nondim, sol.q_nondim, sol.v_nondim)
    return sol
