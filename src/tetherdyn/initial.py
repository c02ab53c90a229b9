"""Initial conditions for :func:`tetherdyn.integrate.simulate`.

Every builder takes a :class:`~tetherdyn.model.Tether` and returns
``(deflection_m, velocity_m_s)``: the lateral deflection [m] of the free nodes (the last
is the aerostat) and its rate of change at fixed ``z = x / L`` [m/s], shape ``(n,)``.

* :func:`mode` - a natural mode of the system frozen at an instant, scaled to a tip
  amplitude (the free vibration of paper Figs. 2-8);
* :func:`static_shape` - the static shape under a lateral tip force (``K q = f``);
* :func:`rest` - the straight tether at rest;
* :func:`from_arrays` - user deflections [m] and velocities [m/s], checked.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla

from . import banded
from .deployment import hold
from .errors import InputError, require_finite
from .integrate import check_state
from .model import Tether
from .qep import DENSE_EIGH_MAX, qep_eigenvalues

__all__ = ["mode", "static_shape", "rest", "from_arrays", "MODE_KINDS"]

MODE_KINDS = ("frozen", "fixed_length")
"""What :func:`mode` freezes: the instant's ``l, ldot, lddot`` (``"frozen"``) or only
``l``, the tether held at rest at that length (``"fixed_length"``)."""


def _instant(tether: Tether, time_s: float | None) -> float:
    """Nondimensional instant ``time_s`` [s] (default: start of the deployment)."""
    if time_s is None:
        return tether.deployment.horizon_nondim[0]
    return float(tether.check_times_s(require_finite("time_s", time_s)))


def _to_si(tether: Tether, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    s = tether.system
    return s.length_to_si(q), v * s.velocity_scale


def _scale_to_tip(phi: np.ndarray, amplitude: float, k: int) -> np.ndarray:
    tip = phi[-1]
    if abs(tip) < 1e-10 * np.max(np.abs(phi)):
        raise InputError(f"mode {k} hardly moves the aerostat; a tip amplitude cannot scale it")
    return phi * (amplitude / tip)


def mode(
    tether: Tether,
    *,
    tip_amplitude_m: float,
    mode: int = 1,
    time_s: float | None = None,
    kind: str = "frozen",
) -> tuple[np.ndarray, np.ndarray]:
    """Mode ``mode`` of ``tether`` at ``time_s``, with aerostat deflection ``tip_amplitude_m``.

    ``kind="frozen"`` (default) freezes the instant's ``l, ldot, lddot``: when the tether
    is not moving there (``ldot = 0``) this is the real mode of ``K phi = omega^2 M phi``
    with zero velocity; while it moves, the frozen quadratic eigenproblem
    ``(lam^2 M + lam G + K) phi = 0`` (gyroscopic ``G``) has complex modes, and the state
    of the one with the ``mode``-th smallest ``Im lam > 0``, scaled so that ``phi_tip``
    is real and equal to the amplitude, is ``q0 = Re phi``, ``v0 = Re(lam phi)``: the
    *moving* mode. ``kind="fixed_length"`` returns the at-rest mode of the tether held at
    the instant's length (``ldot = lddot = 0``), zero velocity.
    ``time_s`` [s] defaults to the start of the deployment; the tether's mass lumping and
    tip added mass shape the mode.
    """
    if not isinstance(tether, Tether):
        raise InputError("mode: the first argument must be a Tether")
    if kind not in MODE_KINDS:
        raise InputError(f"mode: unknown kind {kind!r}; choose from {', '.join(MODE_KINDS)}")
    n = tether.n
    if not isinstance(mode, int | np.integer) or not 1 <= mode <= n:
        raise InputError(f"mode must be an integer from 1 to {n}, got {mode!r}")
    s = tether.system
    amp = s.length_to_nondim(require_finite("tip_amplitude_m", tip_amplitude_m))
    t = _instant(tether, time_s)
    M, G, K = tether.matrices_nondim(t)
    ld = tether.state_nondim(t)[1]
    if kind == "fixed_length" and (ld != 0.0 or tether.state_nondim(t)[2] != 0.0):
        held = tether.with_deployment(
            hold(s, tether.deployment.duration_s, length_m=float(s.length_to_si(
                tether.state_nondim(t)[0]))))
        M, G, K = held.matrices_nondim(held.deployment.horizon_nondim[0])
        ld = 0.0
    if ld == 0.0:
        if n <= DENSE_EIGH_MAX:
            w2, vec = sla.eig(banded.to_dense(K), banded.to_dense(M))
        else:
            w2, vec = spla.eigs(banded.to_sparse(K), k=min(mode + 4, n - 2),
                                M=banded.to_sparse(M), sigma=0.0)
        order = np.argsort(w2.real)
        w2, vec = w2[order], vec[:, order]
        if w2[mode - 1].real <= 0:
            raise InputError(f"mode {mode} of the frozen system is not oscillatory "
                             f"(omega^2 = {w2[mode - 1].real:.3g}): the system is divergent")
        phi = _scale_to_tip(np.real(vec[:, mode - 1]), amp, mode)
        return _to_si(tether, phi, np.zeros(n))
    lam, vec = qep_eigenvalues(M, G, K, k=mode)
    osc = np.flatnonzero(lam.imag > 1e-12 * np.abs(lam))
    if osc.size < mode:
        raise InputError(f"the frozen system has fewer than {mode} oscillatory modes at "
                         "the lowest frequencies (divergence)")
    j = osc[np.argsort(lam.imag[osc])][mode - 1]
    phi = _scale_to_tip(vec[:, j], amp, mode)
    return _to_si(tether, np.real(phi), np.real(lam[j] * phi))


def static_shape(
    tether: Tether,
    tip_force_n: float,
    time_s: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Static shape under a lateral force ``tip_force_n`` [N] on the aerostat: ``K q = f``.

    ``K`` frozen at ``time_s`` [s] (default: start of the deployment); zero velocity.
    """
    if not isinstance(tether, Tether):
        raise InputError("static_shape: the first argument must be a Tether")
    s = tether.system
    f = np.zeros(tether.n)
    f[-1] = s.force_to_nondim(require_finite("tip_force_n", tip_force_n))
    K = tether.matrices_nondim(_instant(tether, time_s)).K
    q = banded.solve(K, f)
    if not np.all(np.isfinite(q)):
        raise InputError("static_shape: the frozen stiffness is singular (divergence)")
    return _to_si(tether, q, np.zeros(tether.n))


def rest(tether: Tether) -> tuple[np.ndarray, np.ndarray]:
    """The straight tether at rest."""
    return np.zeros(tether.n), np.zeros(tether.n)


def from_arrays(tether: Tether, deflection_m, velocity_m_s=None) -> tuple[np.ndarray, np.ndarray]:
    """User state: ``deflection_m`` [m] and ``velocity_m_s`` [m/s] at the free nodes, checked.

    The velocity is the rate of change of the deflection at a fixed fraction
    ``z = x / L`` of the length. Shapes ``(n,)`` or ``(n, k)``.
    """
    q, v = check_state(tether.n, deflection_m, velocity_m_s)
    if np.ndim(deflection_m) == 1:
        return q[:, 0], v[:, 0]
    return q, v
