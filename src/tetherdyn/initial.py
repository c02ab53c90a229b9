"""Initial conditions for :func:`tetherdyn.integrate.simulate`.

Every builder returns ``(q0, v0)``: nondimensional nodal deflections ``eta = y / L0``
and their rates ``d eta / d tbar`` on the free nodes (the last is the aerostat), shape
``(n,)``. Inputs are SI (metres, newtons).

* :func:`mode` - a natural mode of the frozen system at ``t0``, scaled to a tip
  amplitude (the free vibration of paper Figs. 2-8);
* :func:`static_deflection` - the static shape under a lateral tip force (``K q = f``);
* :func:`rest` - the straight tether at rest;
* :func:`from_arrays` - user deflections [m] and velocities [m/s], checked.

:func:`check_state` is the one validator of initial states (``simulate`` uses it), and
:func:`lowest_frequencies` the cheap frozen-frequency estimate used for step caps.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla

from . import banded
from .deployment import Deployment
from .errors import InputError, require_finite
from .fem import Discretization, discretize, matrices

__all__ = ["mode", "static_deflection", "rest", "from_arrays", "check_state",
           "lowest_frequencies"]

_DENSE_MAX = 400  # largest n solved with a dense eigen-solve


def _frozen(deployment: Deployment, disc: Discretization, t0: float | None, lumped: bool,
            added_mass: float):
    t = deployment.horizon[0] if t0 is None else float(deployment.check_times(t0))
    s = deployment.system
    ell, ld, ldd = (float(x) for x in deployment.state(t))
    M, G, K = matrices(disc, ell, ld, ldd, s.Ft, s.mt, lumped=lumped,
                       tip_added_mass=added_mass)
    return ld, M, G, K


def check_state(disc: Discretization | int, q0, v0=None) -> tuple[np.ndarray, np.ndarray]:
    """Validate an initial state; return float copies of shape ``(n, k)``.

    ``q0`` of shape ``(n,)`` or ``(n, k)``; ``v0`` the same shape or None (rest).
    """
    n = discretize(disc).n
    try:
        q = np.array(q0, dtype=float)
    except (TypeError, ValueError):
        raise InputError("q0 must be an array of numbers") from None
    if q.ndim == 1:
        q = q[:, None]
    if q.ndim != 2 or q.shape[0] != n or q.shape[1] < 1:
        raise InputError(f"q0 must have shape ({n},) or ({n}, k) for {n} elements, "
                         f"got {np.shape(q0)}")
    if not np.all(np.isfinite(q)):
        raise InputError(f"q0 has non-finite entries (first at node "
                         f"{int(np.argmax(~np.isfinite(q).all(axis=1))) + 1})")
    if v0 is None:
        return q, np.zeros_like(q)
    try:
        v = np.array(v0, dtype=float)
    except (TypeError, ValueError):
        raise InputError("v0 must be an array of numbers") from None
    if v.ndim == 1:
        v = v[:, None]
    if v.shape != q.shape:
        raise InputError(f"v0 must have the shape of q0 {np.shape(q0)}, got {np.shape(v0)}")
    if not np.all(np.isfinite(v)):
        raise InputError("v0 has non-finite entries")
    return q, v


def lowest_frequencies(M: np.ndarray, K: np.ndarray, k: int) -> np.ndarray:
    """The ``k`` lowest ``omega`` of the frozen undamped problem ``K_sym phi = omega^2 M phi``.

    ``M``, ``K`` banded (3, n); ``K``'s symmetric part is used (the skew part from
    ``lddot`` is small). Negative ``omega^2`` (divergence) are reported as 0.
    Nondimensional angular frequencies, increasing.
    """
    n = M.shape[-1]
    Ks = 0.5 * (K + banded.transpose(K))
    if n <= _DENSE_MAX:
        w2 = sla.eigh(banded.to_dense(Ks), banded.to_dense(M), eigvals_only=True,
                      subset_by_index=[0, k - 1])
    else:
        w2 = spla.eigsh(banded.to_sparse(Ks), k=k, M=banded.to_sparse(M), sigma=0.0,
                        which="LM", return_eigenvectors=False)
        w2 = np.sort(w2)
    return np.sqrt(np.maximum(w2, 0.0))


def _scale_to_tip(phi: np.ndarray, amplitude: float, k: int) -> np.ndarray:
    tip = phi[-1]
    if abs(tip) < 1e-10 * np.max(np.abs(phi)):
        raise InputError(f"mode {k} hardly moves the aerostat; a tip amplitude cannot scale it")
    return phi * (amplitude / tip)


def mode(
    deployment: Deployment,
    disc: Discretization | int,
    *,
    mode: int = 1,
    tip_amplitude: float,
    t0: float | None = None,
    lumped: bool = False,
    added_mass: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Mode ``mode`` of the system frozen at ``t0``, with aerostat deflection ``tip_amplitude`` [m].

    With ``ldot(t0) = 0`` this is the real mode of ``K phi = omega^2 M phi`` and
    ``v0 = 0``. Otherwise the frozen quadratic eigenproblem
    ``(lam^2 M + lam G + K) phi = 0`` (gyroscopic ``G``) has complex modes; the state of
    the mode with the ``mode``-th smallest ``Im lam > 0``, scaled so that ``phi_tip`` is
    real and equal to the amplitude, is ``q0 = Re phi``, ``v0 = Re(lam phi)`` (eigenpairs
    from :func:`tetherdyn.stability.qep_eigenvalues`).
    ``t0`` is nondimensional (default: start of the profile); ``added_mass``
    nondimensional, as in :class:`~tetherdyn.integrate.TipLoad`. Use the same
    ``lumped`` as the simulation.
    """
    disc = discretize(disc)
    n = disc.n
    if not isinstance(mode, int | np.integer) or not 1 <= mode <= n:
        raise InputError(f"mode must be an integer from 1 to {n}, got {mode!r}")
    amp = deployment.system.length_to_nondim(require_finite("tip_amplitude", tip_amplitude))
    ld, M, G, K = _frozen(deployment, disc, t0, lumped, added_mass)
    if ld == 0.0:
        if n <= _DENSE_MAX:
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
        return phi, np.zeros(n)
    from .stability import qep_eigenvalues  # noqa: PLC0415 - the one QEP solver

    lam, vec = qep_eigenvalues(M, G, K, k=mode)
    osc = np.flatnonzero(lam.imag > 1e-12 * np.abs(lam))
    if osc.size < mode:
        raise InputError(f"the frozen system has fewer than {mode} oscillatory modes at "
                         "the lowest frequencies (divergence)")
    j = osc[np.argsort(lam.imag[osc])][mode - 1]
    phi = _scale_to_tip(vec[:, j], amp, mode)
    return np.real(phi), np.real(lam[j] * phi)


def static_deflection(
    deployment: Deployment,
    disc: Discretization | int,
    tip_force: float,
    t0: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Static shape under a lateral force ``tip_force`` [N] on the aerostat: ``K q = f``.

    ``K`` frozen at nondimensional ``t0`` (default: start of the profile); ``v0 = 0``.
    """
    disc = discretize(disc)
    s = deployment.system
    f = np.zeros(disc.n)
    f[-1] = s.force_to_nondim(require_finite("tip_force", tip_force))
    *_, K = _frozen(deployment, disc, t0, False, 0.0)
    q = banded.solve(K, f)
    if not np.all(np.isfinite(q)):
        raise InputError("static_deflection: the frozen stiffness is singular (divergence)")
    return q, np.zeros(disc.n)


def rest(disc: Discretization | int) -> tuple[np.ndarray, np.ndarray]:
    """The straight tether at rest."""
    n = discretize(disc).n
    return np.zeros(n), np.zeros(n)


def from_arrays(
    deployment: Deployment,
    disc: Discretization | int,
    deflection,
    velocity=None,
) -> tuple[np.ndarray, np.ndarray]:
    """User state: ``deflection`` [m] and ``velocity`` [m/s] at the free nodes.

    The velocity is the rate of change of the deflection at a fixed fraction
    ``z = x / L`` of the length. Shapes ``(n,)`` or ``(n, k)``.
    """
    s = deployment.system
    q, v = check_state(disc, deflection, velocity)
    q, v = s.length_to_nondim(q), v / s.velocity_scale
    if np.ndim(deflection) == 1:
        return q[:, 0], v[:, 0]
    return q, v
