"""Finite elements for the mapped tether equation (paper eq. 11, Appendix eqs. A1-A5).

Linear two-node elements on ``z = x / L`` in ``[0, 1]``; node 0 (the ground roller) is
fixed, the free nodes ``1..n`` carry the unknowns, node ``n`` is the aerostat. With
test function ``N_a`` and trial ``N_b``::

    M_ab = l int N_a N_b                                      + mt      at (n, n)
    G_ab = 2 ldot int (1-z) N_a N_b'                          (+ tip damping at (n, n))
    K_ab = lddot int (1-z) N_a N_b'  - (ldot^2 / l) int (1-z)^2 N_a' N_b'
           + int T(z) N_a' N_b',      T = (1 - mt lddot) / l - (1/Ft + lddot) (1 - z)

    M q'' + G q' + K q = f

Each matrix is a linear combination, with coefficients that depend only on the
instantaneous ``l, ldot, lddot``, of five constant *basis matrices* that depend only on
the mesh. The basis matrices come from one vectorised assembler applied to a weak form
written as a plain function (as in scikit-fem); the integrands are polynomials of degree
at most 2 on each element and are integrated exactly by 3-point Gauss-Legendre
quadrature. All matrices are tridiagonal, stored as in :mod:`tetherdyn.banded`, and may
be evaluated at many instants at once (arrays of ``l, ldot, lddot``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import banded
from .errors import InputError
from .limits import check_elements, check_graded

__all__ = [
    "Mesh",
    "uniform_mesh",
    "graded_mesh",
    "assemble",
    "GAUSS_POINTS",
    "GAUSS_WEIGHTS",
    "Discretization",
    "discretize",
    "Matrices",
    "matrices",
    "stiffness_coefficients",
    "energies",
    "FORMS",
]

Form = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray]


# ----------------------------------------------------------------------------- mesh
@dataclass(frozen=True, eq=False)
class Mesh:
    """Nodes ``z_0 = 0 < z_1 < ... < z_n = 1`` of the mapped domain."""

    nodes: np.ndarray

    def __post_init__(self) -> None:
        z = np.asarray(self.nodes, dtype=float)
        if z.ndim != 1 or z.size < 2:
            raise InputError("mesh: needs at least one element (two nodes)")
        if not np.all(np.isfinite(z)) or z[0] != 0.0 or z[-1] != 1.0:
            raise InputError("mesh: nodes must run from exactly 0 to exactly 1")
        if np.any(np.diff(z) <= 0):
            raise InputError("mesh: nodes must be strictly increasing")
        z.setflags(write=False)
        object.__setattr__(self, "nodes", z)
        h = np.diff(z)
        h.setflags(write=False)
        object.__setattr__(self, "_h", h)   # read on every model evaluation: once

    @property
    def n(self) -> int:
        """Number of elements = number of free nodes (unknowns)."""
        return self.nodes.size - 1

    @property
    def h(self) -> np.ndarray:
        """Element sizes (nondimensional, read-only)."""
        return self._h

    @property
    def free_nodes(self) -> np.ndarray:
        """``z`` of the free nodes ``1..n`` (the last is the aerostat)."""
        return self.nodes[1:]


def uniform_mesh(elements: int) -> Mesh:
    """``elements`` equal elements."""
    n = elements
    if not isinstance(n, int | np.integer) or n < 1:
        raise InputError(f"mesh: number of elements must be a positive integer, got {n!r}")
    n = check_elements(n)
    return Mesh(np.linspace(0.0, 1.0, int(n) + 1))


def graded_mesh(elements: int, ratio: float) -> Mesh:
    """``elements`` elements growing geometrically from the base, last/first size = ``ratio``.

    Useful because divergence starts at the base (docs/theory.md section 4): a finer first
    element moves the finite-element critical time toward the continuum value.
    """
    n = elements
    if not isinstance(n, int | np.integer) or n < 1 or not np.isfinite(ratio) or ratio <= 0:
        raise InputError("graded_mesh: needs elements >= 1 and a positive ratio")
    if n == 1 or ratio == 1.0:
        return uniform_mesh(n)
    n = check_elements(n)
    check_graded(n, float(ratio))
    q = ratio ** (1.0 / (n - 1))
    h = q ** np.arange(n)
    z = np.concatenate([[0.0], np.cumsum(h)]) / h.sum()
    z[-1] = 1.0
    return Mesh(z)


# ------------------------------------------------------------------------ assembler
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(3)  # exact to degree 5
GAUSS_POINTS = 0.5 * (_GAUSS_X + 1.0)
"""The 3-point Gauss-Legendre points on the element's unit interval ``s in [0, 1]``
(exact to polynomial degree 5), shared by the assembler and the nonlinear models."""
GAUSS_WEIGHTS = 0.5 * _GAUSS_W
"""Their weights on ``[0, 1]`` (summing to 1)."""


def assemble(form: Form, mesh: Mesh) -> np.ndarray:
    """Assemble ``A_ab = int form(z, N_a, N_a', N_b, N_b') dz`` over the free nodes.

    ``form`` is called once with arrays of shape ``(2, 1, ne, nq)`` for the test
    function (local index a) and ``(1, 2, ne, nq)`` for the trial function (local
    index b), and ``z`` of shape ``(ne, nq)``; it returns the integrand, broadcast to
    ``(2, 2, ne, nq)``. Returns the banded ``(3, n)`` matrix on the free nodes.
    """
    z0, h = mesh.nodes[:-1], mesh.h
    s, w = GAUSS_POINTS, GAUSS_WEIGHTS                  # (nq,) on [0, 1]
    z = z0[:, None] + h[:, None] * s[None, :]           # (ne, nq)
    N = np.stack([1.0 - s, s])[:, None, :] * np.ones_like(z)[None]        # (2, ne, nq)
    dN = np.stack([-np.ones_like(s), np.ones_like(s)])[:, None, :] / h[None, :, None]
    vals = form(z, N[:, None], dN[:, None], N[None, :], dN[None, :])
    vals = np.broadcast_to(vals, (2, 2) + z.shape)
    ke = np.einsum("abeq,q,e->abe", vals, w, h)          # element matrices (2, 2, ne)
    n_all = mesh.nodes.size
    full = np.zeros((3, n_all))
    np.add.at(full[1], np.arange(n_all - 1), ke[0, 0])
    np.add.at(full[1], np.arange(1, n_all), ke[1, 1])
    full[0, 1:] += ke[0, 1]                              # A[e, e+1]
    full[2, :-1] += ke[1, 0]                             # A[e+1, e]
    free = full[:, 1:].copy()
    free[0, 0] = 0.0                                     # coupling to the fixed node
    return free


# The weak forms, as plain functions of the basis values (test a, trial b).
def mass_form(z, Na, dNa, Nb, dNb):
    """``N_a N_b`` (string mass per unit ``l``)."""
    return Na * Nb


def transport_form(z, Na, dNa, Nb, dNb):
    """``(1 - z) N_a N_b'`` (Coriolis / axial-transport coupling)."""
    return (1.0 - z) * Na * dNb


def stiffness_form(z, Na, dNa, Nb, dNb):
    """``N_a' N_b'`` (uniform tension)."""
    return dNa * dNb


def weight_form(z, Na, dNa, Nb, dNb):
    """``(1 - z) N_a' N_b'`` (tension lost to the tether's weight and inertia)."""
    return (1.0 - z) * dNa * dNb


def centrifugal_form(z, Na, dNa, Nb, dNb):
    """``(1 - z)^2 N_a' N_b'`` (axial-transport 'centrifugal' term)."""
    return (1.0 - z) ** 2 * dNa * dNb


FORMS: dict[str, Form] = {
    "mass": mass_form,
    "transport": transport_form,
    "stiffness": stiffness_form,
    "weight": weight_form,
    "centrifugal": centrifugal_form,
}


# ------------------------------------------------------------------- discretization
@dataclass(frozen=True, eq=False)
class Discretization:
    """A mesh and its constant basis matrices (banded, on the free nodes).

    Attributes ``mass``, ``transport``, ``stiffness``, ``weight``, ``centrifugal``
    are the integrals of :data:`FORMS`; ``lumped_mass`` is the row-sum lumping of
    ``mass`` over all nodes, ``int N_a dz`` on the diagonal (what the paper used: its
    ``M`` is diagonal).
    """

    mesh: Mesh
    mass: np.ndarray
    transport: np.ndarray
    stiffness: np.ndarray
    weight: np.ndarray
    centrifugal: np.ndarray
    lumped_mass: np.ndarray

    @property
    def n(self) -> int:
        """Number of unknowns."""
        return self.mesh.n


def discretize(mesh: Mesh | int | Discretization) -> Discretization:
    """Assemble the basis matrices of ``mesh`` (or of a uniform mesh of ``n`` elements).

    A :class:`Discretization` is returned as it is, so every function that takes "a
    number of elements or a discretization" calls this and nothing else. At least two
    elements (one interior node besides the aerostat): the eigen-solvers and steppers
    need them.
    """
    if isinstance(mesh, Discretization):
        return mesh
    if not isinstance(mesh, Mesh):
        mesh = uniform_mesh(mesh)
    if mesh.n < 2:
        raise InputError(f"mesh: the model needs at least 2 elements, got {mesh.n}")
    mats = {name: assemble(form, mesh) for name, form in FORMS.items()}
    # Row sums of the mass matrix over ALL nodes (the coupling of node 1 to the fixed
    # base node included), i.e. int N_a dz: the share of the string each node carries.
    lumped = np.zeros_like(mats["mass"])
    h = mesh.h
    lumped[1] = 0.5 * (h + np.concatenate([h[1:], [0.0]]))
    for a in mats.values():
        a.setflags(write=False)
    lumped.setflags(write=False)
    return Discretization(mesh=mesh, lumped_mass=lumped, **mats)


@dataclass(frozen=True)
class Matrices:
    """``M``, ``G``, ``K`` (banded, shape ``(..., 3, n)``) at one or many instants.

    ``G`` includes any tip damping; ``M`` includes the aerostat and any tip added mass.
    Unpacks as ``M, G, K = matrices(...)``.
    """

    M: np.ndarray
    G: np.ndarray
    K: np.ndarray

    def __iter__(self):
        return iter((self.M, self.G, self.K))


def stiffness_coefficients(l, ldot, lddot, Ft: float, mt: float):
    """Coefficients of the basis matrices in ``K``: the one place ``K`` is defined.

    ``K = c_transport * transport + c_centrifugal * centrifugal + c_stiffness *
    stiffness + c_weight * weight`` with ``c_transport = lddot``, ``c_centrifugal =
    -ldot^2 / l``, ``c_stiffness = (1 - mt lddot) / l`` (tip tension) and ``c_weight =
    -(1/Ft + lddot)``. Works on floats (the integrator's hot loop) and arrays alike.
    ``M = l * mass (+ tip mass)`` and ``G = 2 ldot * transport (+ tip damping)``.
    """
    return lddot, -ldot * ldot / l, (1.0 - mt * lddot) / l, -(1.0 / Ft + lddot)


def matrices(
    discretization: Discretization,
    l,
    ldot,
    lddot,
    Ft: float,
    mt: float,
    *,
    lumped_mass: bool = False,
    tip_added_mass: float = 0.0,
    tip_damping: float = 0.0,
    tension_mass: float | None = None,
) -> Matrices:
    """Instantaneous ``M, G, K`` for nondimensional ``l, ldot, lddot`` (scalars or arrays).

    Parameters
    ----------
    Ft, mt:
        Nondimensional net lift and aerostat mass (:class:`~tetherdyn.system.System`).
    lumped_mass:
        Row-sum lumped string mass (the paper's choice) instead of consistent mass.
    tip_added_mass:
        Extra nondimensional mass on the aerostat's lateral motion (added air mass).
    tip_damping:
        Nondimensional lateral damping coefficient on the aerostat (Stokes/linearised
        drag), added to ``G[n, n]``.
    tension_mass:
        Nondimensional mass that sets the tip tension ``1 - tension_mass * lddot``
        (default ``mt``).
    """
    if not isinstance(discretization, Discretization):
        raise InputError(f"matrices: needs a Discretization (tetherdyn.discretize), got "
                         f"{type(discretization).__name__}")
    try:
        l, ldot, lddot = (np.asarray(x, dtype=float) for x in (l, ldot, lddot))
    except (TypeError, ValueError):
        raise InputError("matrices: l, ldot and lddot must be numbers") from None
    if np.any(~np.isfinite(l)) or np.any(l <= 0):
        raise InputError("matrices: the length l must be positive and finite")
    if not Ft > 0.0:  # inf allowed (no weight), NaN refused
        raise InputError(f"matrices: Ft must be positive, got {Ft!r}")
    if not 0.0 <= mt < np.inf:
        raise InputError(f"matrices: mt must be finite and non-negative, got {mt!r}")
    shape = np.broadcast_shapes(l.shape, ldot.shape, lddot.shape)
    l, ldot, lddot = (np.broadcast_to(a, shape)[..., None, None] for a in (l, ldot, lddot))
    mtt = mt if tension_mass is None else tension_mass
    disc = discretization
    base_mass = disc.lumped_mass if lumped_mass else disc.mass
    M = l * base_mass
    G = (2.0 * ldot) * disc.transport
    k_tr, k_ce, k_st, k_we = stiffness_coefficients(l, ldot, lddot, Ft, mtt)
    K = (k_tr * disc.transport + k_ce * disc.centrifugal
         + k_st * disc.stiffness + k_we * disc.weight)
    M[..., 1, -1] += mt + tip_added_mass                 # M, G: fresh products, writable
    G[..., 1, -1] += tip_damping
    return Matrices(M, G, K)


def energies(M: np.ndarray, K: np.ndarray, q: np.ndarray, v: np.ndarray):
    """Kinetic ``1/2 v^T M v`` and potential ``1/2 q^T K q`` energy (paper eq. 25).

    ``M``, ``K`` banded (3, n); ``q``, ``v`` of shape (n,) or (n, k); or stacks
    (nt, 3, n) with states (nt, n) or (nt, n, k), one per instant. Nondimensional
    (multiply by ``F L0`` for joules). Returns ``(kinetic, potential)``.
    """
    return 0.5 * banded.quadratic(M, v), 0.5 * banded.quadratic(K, q)
