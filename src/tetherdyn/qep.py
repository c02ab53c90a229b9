"""The quadratic eigenvalue problem ``(lam^2 M + lam G + K) x = 0`` at one instant.

The one eigen-solver of the package for banded tridiagonal ``M, G, K`` (storage of
:mod:`tetherdyn.banded`), below the stability analysis, the initial states and the
one-mode comparison. Nondimensional throughout.

Solvers
-------
* ``"dense"``: the standard companion form ``[[0, I], [-M^-1 K, -M^-1 G]]`` and
  :func:`scipy.linalg.eig` (all ``2n`` eigenvalues; ``O(n^3)``).
* ``"sparse"``: the linearised pencil ``A z = lam B z`` with ``A = [[0, I], [-K, -G]]``,
  ``B = diag(I, M)``, ``z = (q, lam q)``, and ARPACK (:func:`scipy.sparse.linalg.eigs`)
  in shift-invert mode about a real shift ``sigma`` just left of zero. Applying
  ``(A - sigma B)^-1 B`` costs one solve with the *tridiagonal*
  ``Q(sigma) = sigma^2 M + sigma G + K`` (LAPACK ``gttrf`` once per instant, ``gttrs``
  per iteration): ``O(n)`` per Arnoldi step. :func:`shift_invert_eigenpairs` takes the
  factorisation and the matrix product as arguments, so the block-banded matrices of
  the deflected state (:mod:`tetherdyn.nlstability`) use the same solver.
* ``"auto"``: dense up to 40 unknowns, sparse above.
* :func:`newton_eigenpair`: one eigenpair continued from a nearby one (the previous
  instant's) by Newton's method on ``Q(lam) x = 0``, one complex tridiagonal solve per
  iteration (``O(n)``); the tracking of :mod:`tetherdyn.stability` uses it between
  full solves.

Each mode is represented by its eigenvalue with ``Im lam >= 0``; an eigenvalue with
``|Im lam| <= RTOL |lam|`` is taken as real (see :mod:`tetherdyn.stability` for the
choice of ``RTOL``). :func:`lowest_frequencies` is the cheap undamped estimate used for
step caps.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla
from scipy.linalg import lapack
from scipy.sparse.linalg import ArpackNoConvergence, LinearOperator, eigs

from . import banded
from .errors import InputError
from .threads import single_blas

__all__ = [
    "RTOL",
    "METHODS",
    "qep_eigenvalues",
    "dense_eigenpairs",
    "shift_invert_eigenpairs",
    "tridiagonal_lu",
    "newton_eigenpair",
    "mode_representatives",
    "normalise",
    "residual_error",
    "lowest_frequencies",
    "check_modes",
    "check_method",
]

RTOL = 1e-9
"""Relative tolerance below which an eigenvalue's imaginary (or real) part counts as zero."""

DENSE_MAX_N = 40
"""Largest number of unknowns the ``"auto"`` method solves densely."""

DENSE_EIGH_MAX = 400
"""Largest number of unknowns :func:`lowest_frequencies` solves densely."""

METHODS = ("auto", "dense", "sparse")


def dense_eigenpairs(M: np.ndarray, G: np.ndarray, K: np.ndarray):
    """All ``2n`` eigenpairs via the dense companion form (baseline)."""
    n = M.shape[-1]
    MiK = banded.solve(M, banded.to_dense(K))
    MiG = banded.solve(M, banded.to_dense(G))
    C = np.zeros((2 * n, 2 * n))
    C[:n, n:] = np.eye(n)
    C[n:, :n] = -MiK
    C[n:, n:] = -MiG
    with single_blas():
        w, V = sla.eig(C, check_finite=False)
    return w, V[:n]


def tridiagonal_lu(Q: np.ndarray):
    """``b -> Q^-1 b`` from one LU (LAPACK ``gttrf``) of the tridiagonal banded ``Q``
    (3, n); each solve is one ``gttrs``. Raises :class:`numpy.linalg.LinAlgError` on an
    exactly singular ``Q``."""
    dl, d, du, du2, ipiv, info = lapack.dgttrf(Q[2, :-1], Q[1], Q[0, 1:])
    if info != 0:
        raise np.linalg.LinAlgError("singular shifted matrix")

    def solve(b: np.ndarray) -> np.ndarray:
        return lapack.dgttrs(dl, d, du, du2, ipiv, b)[0]

    return solve


def shift_invert_eigenpairs(M, G, K, nev: int, sigma: float, v0: np.ndarray | None = None,
                            tol: float = 1e-13, *, factor=tridiagonal_lu,
                            matvec=banded.matvec):
    """``nev`` eigenpairs nearest the real shift ``sigma`` (shift-invert ARPACK).

    ARPACK on ``(A - sigma B)^-1 B`` of the linearised pencil (module docstring): one
    factorisation ``factor(Q(sigma))`` of ``Q(sigma) = sigma^2 M + sigma G + K``, which
    returns the solver ``b -> Q(sigma)^-1 b``, and one solve per Arnoldi step.
    ``factor`` and ``matvec`` (``A @ x`` for one stored matrix) are those of the storage
    of ``M, G, K``: by default tridiagonal (:mod:`tetherdyn.banded`, :func:`tridiagonal_lu`);
    :mod:`tetherdyn.nlstability` passes its block-banded ones. ``factor`` raises
    :class:`numpy.linalg.LinAlgError` on a singular ``Q(sigma)``. Returns ``(lam, X)``,
    the ``n`` position rows of the eigenvectors (not normalised).
    """
    n = M.shape[-1]
    solve = factor(sigma * sigma * M + sigma * G + K)
    GsM = G + sigma * M

    def op(u):
        u = np.asarray(u).reshape(-1)
        u1, u2 = u[:n], u[n:]
        x1 = solve(-(matvec(M, u2) + matvec(GsM, u1)))
        return np.concatenate([x1, u1 + sigma * x1])

    L = LinearOperator((2 * n, 2 * n), matvec=op, dtype=float)
    ncv = min(2 * n, max(2 * nev + 1, 20))
    if v0 is None:  # a fixed start vector: the same input gives the same output
        v0 = np.random.default_rng(0).standard_normal(2 * n)
    try:
        nu, Z = eigs(L, k=nev, which="LM", v0=v0, ncv=ncv, tol=tol, maxiter=20 * n + 1000)
    except ArpackNoConvergence as exc:
        nu, Z = exc.eigenvalues, exc.eigenvectors
        if nu.size < min(nev, 2):
            raise
    lam = sigma + 1.0 / nu
    return lam, Z[:n]


NEWTON_MAXIT = 8
"""Most Newton iterations :func:`newton_eigenpair` takes (from a good start it needs 2-4)."""

NEWTON_STEP_RTOL = 1e-12
"""Newton's step in ``lam`` below which :func:`newton_eigenpair` stops. Convergence is
quadratic, so the error after a step of ``1e-12 |lam|`` is at the round-off floor of
the solve (a few ``1e-13`` relative for the modes tracked here, the same floor as the
dense solver's measured error); a stricter bound would stagnate on that floor."""


def newton_eigenpair(M: np.ndarray, G: np.ndarray, K: np.ndarray, lam0: complex,
                     x0: np.ndarray, *, maxit: int = NEWTON_MAXIT):
    """The eigenpair of ``Q(lam) = lam^2 M + lam G + K`` (banded, real) next to
    ``(lam0, x0)``, by Newton's method on ``Q(lam) x = 0`` with the normalisation
    ``x0^H x = 1`` (nonlinear inverse iteration)::

        y = Q(lam)^-1 Q'(lam) x,   lam <- lam - (x0^H x) / (x0^H y),   x <- y / (x0^H y)

    ``Q' = 2 lam M + G``; each step is one complex tridiagonal solve
    (:func:`tetherdyn.banded.solve`, LAPACK ``zgtsv``, partial pivoting: ``Q(lam)`` is
    nearly singular by design). Convergence is quadratic for a simple eigenvalue.
    Returns ``(lam, x, ok)``: ``x`` a unit vector, ``ok`` True when the step in ``lam``
    fell below :data:`NEWTON_STEP_RTOL` ``|lam|`` (then the pair is as accurate as a
    backward-stable full solve; ``x`` is the last solve's direction). Nondimensional.
    """
    x0 = np.asarray(x0, dtype=complex)
    v = x0 / np.vdot(x0, x0)
    x = x0.copy()
    lam = complex(lam0)
    tiny = np.finfo(float).tiny
    for _ in range(maxit):      # complex lam times the real bands: complex, no copies
        Q = (lam * lam) * M + lam * G + K
        rhs = banded.matvec(2.0 * lam * M + G, x)
        try:
            y = banded.solve(Q, rhs)
        except np.linalg.LinAlgError:      # exactly singular: lam is an eigenvalue
            return lam, _unit(x), True
        d = np.vdot(v, y)
        if not (np.isfinite(d) and abs(d) > tiny):
            return lam, _unit(x), False
        step = np.vdot(v, x) / d
        lam -= step
        x = y / d
        if not np.isfinite(lam):
            return lam, _unit(x0), False
        if abs(step) <= NEWTON_STEP_RTOL * abs(lam):
            return lam, _unit(x), True
    return lam, _unit(x), False


def _unit(x: np.ndarray) -> np.ndarray:
    return x / np.linalg.norm(x)


def normalise(X: np.ndarray) -> np.ndarray:
    """Unit 2-norm columns, phase making the largest component real positive."""
    X = X / np.linalg.norm(X, axis=0, keepdims=True)
    idx = np.argmax(np.abs(X), axis=0)
    ph = X[idx, np.arange(X.shape[1])]
    return X * (np.abs(ph) / ph)[None, :]


def mode_representatives(lam: np.ndarray, X: np.ndarray):
    """Representatives of the modes: eigenvalues with ``Im >= 0``, sorted by modulus."""
    keep = lam.imag >= -RTOL * np.abs(lam)
    keep &= np.isfinite(lam)
    lam, X = lam[keep], X[:, keep]
    lam = np.where(np.abs(lam.imag) <= RTOL * np.abs(lam), lam.real + 0j, lam)
    o = np.argsort(np.abs(lam), kind="stable")
    return lam[o], normalise(X[:, o])


def residual_error(M, G, K, lam: np.ndarray, X: np.ndarray, *,
                   matvec=banded.matvec) -> np.ndarray:
    """First-order error estimate ``||Q(lam) x|| / |x^H Q'(lam) x|`` per column.

    ``matvec`` is ``A @ X`` for the storage of ``M, G, K`` (default tridiagonal,
    :func:`tetherdyn.banded.matvec`; block-banded in :mod:`tetherdyn.nlstability`)."""
    Mx = matvec(M, X)
    Gx = matvec(G, X)
    Kx = matvec(K, X)
    r = lam**2 * Mx + lam * Gx + Kx
    dq = np.abs(np.sum(np.conj(X) * (2 * lam * Mx + Gx), axis=0))
    with np.errstate(divide="ignore", invalid="ignore"):
        e = np.linalg.norm(r, axis=0) / dq
    return np.where(np.isfinite(e), e, np.inf)


def qep_eigenvalues(M: np.ndarray, G: np.ndarray, K: np.ndarray, k: int = 3, *,
                    method: str = "auto", sigma: float | None = None,
                    extra: int = 2, v0: np.ndarray | None = None):
    """Lowest eigenvalues of ``lam^2 M + lam G + K`` for banded ``M, G, K`` at one instant.

    Returns ``(lam, X)``: at least ``k`` mode representatives (``Im lam >= 0``) sorted by
    modulus (``k + extra`` where available) and their unit eigenvectors (columns of
    ``X``, shape ``(n, m)``). ``sigma`` is the sparse solver's real shift (default: just
    left of zero, a thousandth of the smallest mode's modulus estimated from the
    diagonal). Nondimensional throughout.
    """
    n = M.shape[-1]
    check_modes(k, n)
    method = check_method(method)
    m = min(k + extra, n)
    if method == "auto":
        method = "dense" if n <= DENSE_MAX_N else "sparse"
    if method == "dense" or 2 * m + 2 >= 2 * n - 1:
        lam, X = dense_eigenpairs(M, G, K)
        lam, X = mode_representatives(lam, X)
        return lam[: max(m, k)], X[:, : max(m, k)]
    if sigma is None:
        sigma = -1e-3 * _scale_estimate(M, K)
    nev = 2 * m + 1
    for _ in range(4):
        try:
            lam, X = shift_invert_eigenpairs(M, G, K, nev, sigma, v0=v0)
        except np.linalg.LinAlgError:
            sigma = sigma * 1.37 if sigma != 0 else -1e-12
            continue
        lam, X = mode_representatives(lam, X)
        if lam.size >= k:
            return lam[:m], X[:, :m]
        nev = min(2 * n - 2, 2 * nev)
    lam, X = mode_representatives(*dense_eigenpairs(M, G, K))  # pragma: no cover - safety net
    return lam[:m], X[:, :m]


def _scale_estimate(M: np.ndarray, K: np.ndarray) -> float:
    """A frequency scale: ``sqrt(|K_nn| / M_nn)`` at the aerostat (positive)."""
    s = math.sqrt(abs(K[1, -1]) / abs(M[1, -1])) if M[1, -1] != 0 else 1.0
    return s if s > 0 and math.isfinite(s) else 1.0


def check_modes(k: int, unknowns: int) -> None:
    """Refuse a number of modes ``k`` that is not an integer in ``1..unknowns``."""
    n = unknowns
    if not isinstance(k, int | np.integer) or k < 1:
        raise InputError(f"k must be a positive integer number of modes, got {k!r}")
    if k > n:
        raise InputError(f"k = {k} modes requested but a mesh of {n} elements has only {n}")


def check_method(method: str) -> str:
    if method not in METHODS:
        raise InputError(f"unknown eigen-solver method {method!r}; choose from "
                         + ", ".join(METHODS))
    return method


def lowest_frequencies(M: np.ndarray, K: np.ndarray, k: int) -> np.ndarray:
    """The ``k`` lowest ``omega`` of the frozen undamped problem ``K_sym phi = omega^2 M phi``.

    ``M``, ``K`` banded (3, n); ``K``'s symmetric part is used (the skew part from
    ``lddot`` is small). Negative ``omega^2`` (divergence) are reported as 0.
    Nondimensional angular frequencies, increasing.
    """
    n = M.shape[-1]
    Ks = 0.5 * (K + banded.transpose(K))
    if n <= DENSE_EIGH_MAX:
        with single_blas():
            w2 = sla.eigh(banded.to_dense(Ks), banded.to_dense(M), eigvals_only=True,
                          subset_by_index=[0, k - 1])
    else:
        w2 = spla.eigsh(banded.to_sparse(Ks), k=k, M=banded.to_sparse(M), sigma=0.0,
                        which="LM", return_eigenvectors=False)
        w2 = np.sort(w2)
    return np.sqrt(np.maximum(w2, 0.0))
