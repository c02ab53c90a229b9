"""Tridiagonal matrices in LAPACK banded storage.

A tridiagonal ``n x n`` matrix ``A`` is stored as an array ``ab`` of shape ``(3, n)``
(or ``(..., 3, n)`` for a stack), the layout of :func:`scipy.linalg.solve_banded` with
``(l, u) = (1, 1)``::

    ab[0, j] = A[j-1, j]   (upper diagonal; ab[0, 0] unused, kept 0)
    ab[1, j] = A[j, j]     (diagonal)
    ab[2, j] = A[j+1, j]   (lower diagonal; ab[2, n-1] unused, kept 0)

Every matrix of the finite-element model is kept in this form; dense copies are made
only for small eigen-solves and for tests. :func:`matvec` and :func:`solve` are the
ones the time integrator calls every step, so they avoid per-call overhead.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.linalg import LinAlgError

if TYPE_CHECKING:
    import scipy.sparse as sp

__all__ = ["matvec", "to_dense", "to_sparse", "from_dense", "solve", "transpose", "quadratic",
           "lu_factor", "lu_solve"]


def matvec(ab: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``A @ x`` for banded ``ab`` (3, n) or a stack (..., 3, n).

    ``x`` has the stack's leading axes, then ``n``, then any column axes: (n,) or
    (n, k) for one matrix, (nt, n) or (nt, n, k) for a stack of ``nt``.
    """
    if x.ndim == ab.ndim:                                # columns (..., n, k)
        y = ab[..., 1, :, None] * x
        y[..., :-1, :] += ab[..., 0, 1:, None] * x[..., 1:, :]
        y[..., 1:, :] += ab[..., 2, :-1, None] * x[..., :-1, :]
    elif x.ndim == ab.ndim - 1:                          # vectors (..., n)
        y = ab[..., 1, :] * x
        y[..., :-1] += ab[..., 0, 1:] * x[..., 1:]
        y[..., 1:] += ab[..., 2, :-1] * x[..., :-1]
    else:
        raise ValueError(f"matvec: x of shape {x.shape} does not fit matrices {ab.shape}")
    return y


def quadratic(ab: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``x^T A x`` (column-wise, and per matrix of a stack; shapes as :func:`matvec`)."""
    return np.sum(x * matvec(ab, x), axis=ab.ndim - 2)


def transpose(ab: np.ndarray) -> np.ndarray:
    """Banded storage of ``A^T``."""
    out = np.zeros_like(ab)
    out[..., 1, :] = ab[..., 1, :]
    out[..., 0, 1:] = ab[..., 2, :-1]
    out[..., 2, :-1] = ab[..., 0, 1:]
    return out


def to_dense(ab: np.ndarray) -> np.ndarray:
    """Dense copy (for small problems and tests); stacks map to stacks."""
    n = ab.shape[-1]
    out = np.zeros(ab.shape[:-2] + (n, n), dtype=ab.dtype)
    i = np.arange(n)
    out[..., i, i] = ab[..., 1, :]
    out[..., i[:-1], i[1:]] = ab[..., 0, 1:]
    out[..., i[1:], i[:-1]] = ab[..., 2, :-1]
    return out


def from_dense(a: np.ndarray) -> np.ndarray:
    """Banded storage of the tridiagonal part of a dense matrix."""
    n = a.shape[-1]
    ab = np.zeros(a.shape[:-2] + (3, n), dtype=a.dtype)
    i = np.arange(n)
    ab[..., 1, :] = a[..., i, i]
    ab[..., 0, 1:] = a[..., i[:-1], i[1:]]
    ab[..., 2, :-1] = a[..., i[1:], i[:-1]]
    return ab


def to_sparse(ab: np.ndarray) -> sp.csc_matrix:
    """Sparse (CSC) copy of one banded matrix."""
    import scipy.sparse as sp  # noqa: PLC0415 - heavy, loaded when used

    n = ab.shape[-1]
    return sp.diags([ab[2, :-1], ab[1], ab[0, 1:]], [-1, 0, 1], shape=(n, n), format="csc")


_GTSV: dict = {}  # LAPACK ?gtsv per dtype, looked up on the first solve (scipy loads only then)


def _gtsv(dtype: np.dtype):
    from scipy.linalg import get_lapack_funcs  # noqa: PLC0415 - heavy, loaded when used

    routine = get_lapack_funcs("gtsv", (np.zeros(1, dtype=dtype),))
    _GTSV[dtype] = routine
    return routine


def solve(ab: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve ``A x = b`` for one banded ``A`` (O(n)); ``b`` of shape (n,) or (n, k).

    LAPACK ``?gtsv`` (Gaussian elimination with partial pivoting) called directly:
    the routine :func:`scipy.linalg.solve_banded` uses for a tridiagonal matrix,
    without its checks and copies (several times faster at the sizes of a time step).
    Neither input is modified. Raises :class:`numpy.linalg.LinAlgError` if ``A`` is
    singular.
    """
    b = np.asarray(b)
    dtype = b.dtype if ab.dtype == b.dtype else np.result_type(ab.dtype, b.dtype)
    gtsv = _GTSV.get(dtype) or _gtsv(dtype)
    *_, x, info = gtsv(ab[2, :-1], ab[1], ab[0, 1:], b, overwrite_dl=False,
                       overwrite_d=False, overwrite_du=False, overwrite_b=False)
    if info != 0:
        raise LinAlgError("singular matrix" if info > 0 else f"gtsv: illegal argument {-info}")
    return x


_GB = {}


def _gb(name: str):
    from scipy.linalg import lapack  # noqa: PLC0415 - heavy, loaded when used

    routine = _GB[name] = getattr(lapack, name)
    return routine


def lu_factor(ab: np.ndarray, kl: int, ku: int):
    """LU factors of a general banded matrix ``ab`` (kl + ku + 1, N) in the layout of
    :func:`scipy.linalg.solve_banded` (LAPACK ``gbtrf``, partial pivoting: the
    arithmetic of ``solve_banded``'s ``gbsv``, factored once for several right-hand
    sides). Returns the factors for :func:`lu_solve`; raises
    :class:`numpy.linalg.LinAlgError` when the matrix is exactly singular."""
    work = np.zeros((2 * kl + ku + 1, ab.shape[1]))
    work[kl:] = ab
    lu, piv, info = (_GB.get("dgbtrf") or _gb("dgbtrf"))(work, kl, ku, overwrite_ab=True)
    if info != 0:
        raise LinAlgError(f"singular banded matrix (gbtrf info {info})")
    return lu, piv, kl, ku


def lu_solve(factors, b: np.ndarray) -> np.ndarray:
    """``A^-1 b`` with the factors of :func:`lu_factor` (LAPACK ``gbtrs``); ``b`` (N,)
    or (N, k)."""
    lu, piv, kl, ku = factors
    x, info = (_GB.get("dgbtrs") or _gb("dgbtrs"))(lu, kl, ku, b, piv)
    if info != 0:  # pragma: no cover - argument errors only
        raise LinAlgError(f"gbtrs: illegal argument {-info}")
    return x
