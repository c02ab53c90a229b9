"""Time integration of ``M(t) q'' + G(t) q' + K(t) q = f(t)`` (paper eq. A5).

Public interface (stable; methods behind it may change):

* :class:`TipLoad` - added mass, damping and force on the aerostat (nondimensional).
* :func:`simulate` - integrate a deployment from an initial state; returns a
  :class:`Solution` with the state at output times, energies, and why it stopped.

This first version advances with Newmark's average-acceleration scheme at a fixed step.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import banded
from .deployment import Deployment
from .errors import InputError, IntegrationError
from .fem import Discretization, discretize, energies, matrices

__all__ = ["TipLoad", "Solution", "simulate"]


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

    def force_at(self, t: float, n: int, k: int) -> np.ndarray:
        """Load vector of shape ``(n, k)`` at time ``t`` (only the tip entry non-zero)."""
        f = np.zeros((n, k))
        if self.force is not None:
            f[-1, :] = self.force(t)
        return f


@dataclass(frozen=True, eq=False)
class Solution:
    """Result of :func:`simulate` (nondimensional; :mod:`tetherdyn.results` labels it).

    Arrays: ``t`` (nt,), ``q`` and ``v`` (nt, n, k) nodal deflections and velocities on
    the free nodes (the last node is the aerostat), ``length``, ``rate``,
    ``acceleration`` (nt,), ``kinetic`` and ``potential`` energies (nt, k).
    ``status`` is 0 when the horizon was reached, 1 when an event stopped the run,
    -1 on failure; ``message`` says why in words; ``event`` names the event.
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


def simulate(
    deployment: Deployment,
    q0: np.ndarray,
    v0: np.ndarray | None = None,
    *,
    disc: Discretization | int = 50,
    t_span: tuple[float, float] | None = None,
    method: str = "newmark",
    dt: float | None = None,
    rtol: float = 1e-6,
    atol: float = 1e-12,
    t_eval: np.ndarray | None = None,
    lumped: bool = False,
    load: TipLoad | None = None,
    slope_limit: float | None = 0.1,
    length_floor: float | None = None,
    callback: Callable[[float, float], None] | None = None,
) -> Solution:
    """Integrate the tether from ``(q0, v0)`` over ``t_span`` (nondimensional time).

    ``q0``, ``v0`` have shape ``(n,)`` or ``(n, k)``: ``k`` columns are advanced
    together (they share ``M, G, K``; each may have its own tip force column).
    """
    if not isinstance(disc, Discretization):
        disc = discretize(disc)
    if method != "newmark":
        raise InputError(f"unknown method {method!r}; choose from 'newmark'")
    s = deployment.system
    load = load or TipLoad()
    t0, t1 = t_span if t_span is not None else deployment.horizon
    deployment.check_times([t0, t1])
    q = np.array(q0, dtype=float).reshape(disc.n, -1)
    k = q.shape[1]
    v = np.zeros_like(q) if v0 is None else np.array(v0, dtype=float).reshape(disc.n, k)
    if dt is None:
        dt = (t1 - t0) / 2000.0
    nstep = max(1, int(np.ceil((t1 - t0) / dt)))
    dt = (t1 - t0) / nstep

    def mats(t):
        ell, ld, ldd = deployment.state(t)
        return matrices(disc, ell, ld, ldd, s.Ft, s.mt, lumped=lumped,
                        tip_added_mass=load.added_mass, tip_damping=load.damping_at(t))

    M, G, K = mats(t0)
    a = banded.solve(M, load.force_at(t0, disc.n, k) - banded.matvec(G, v) - banded.matvec(K, q))
    ts, qs, vs = [t0], [q.copy()], [v.copy()]
    t = t0
    for i in range(nstep):
        tn = t0 + (i + 1) * dt
        M, G, K = mats(tn)
        qp = q + dt * v + 0.25 * dt**2 * a
        vp = v + 0.5 * dt * a
        A = M + 0.5 * dt * G + 0.25 * dt**2 * K
        rhs = load.force_at(tn, disc.n, k) - banded.matvec(G, vp) - banded.matvec(K, qp)
        a = banded.solve(A, rhs)
        q = qp + 0.25 * dt**2 * a
        v = vp + 0.5 * dt * a
        t = tn
        if not np.all(np.isfinite(q)):
            raise IntegrationError(f"non-finite state at t = {s.time_to_si(t):.6g} s")
        ts.append(t)
        qs.append(q.copy())
        vs.append(v.copy())
        if callback is not None:
            callback(t, (t - t0) / (t1 - t0))
    tt = np.array(ts)
    Q = np.array(qs)
    V = np.array(vs)
    ell, ld, ldd = deployment.state(tt)
    mm = matrices(disc, ell, ld, ldd, s.Ft, s.mt, lumped=lumped, tip_added_mass=load.added_mass)
    kin = np.array([energies(mm.M[i], mm.K[i], Q[i], V[i])[0] for i in range(tt.size)])
    pot = np.array([energies(mm.M[i], mm.K[i], Q[i], V[i])[1] for i in range(tt.size)])
    return Solution(t=tt, q=Q, v=V, length=ell, rate=ld, acceleration=ldd, kinetic=kin,
                    potential=pot, status=0, message="reached the end of the horizon",
                    deployment=deployment, disc=disc, nsteps=nstep, method=method)
