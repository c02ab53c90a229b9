"""Tridiagonal matrices in LAPACK banded storage.

A tridiagonal ``n x n`` matrix ``A`` is stored as an array ``ab`` of shape ``(3, n)``
(or ``(..., 3, n)`` for a stack), the layout of :func:`scipy.linalg.solve_banded` with
``(l, u) = (1, 1)``::

    ab[0, j] = A[j-1, j]   (upper diagonal; ab[0, 0] unused, kept 0)
    ab[1, j] = A[j, j]     (diagonal)
    ab[2, j] = A[j+1, j]   (lower diagonal; ab[2, n-1] unused, kept 0)

Every matrix of the finite-element model is kept in this form; dense copies are made
only for small eigen-solves and for tests.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.linalg import solve_banded

__all__ = ["matvec", "to_dense", "to_sparse", "from_dense", "solve", "transpose", "quadratic"]


def matvec(ab: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``A @ x`` for one banded matrix ``ab`` (3, n) and ``x`` of shape (n,) or (n, k)."""
    y = ab[1].reshape((-1,) + (1,) * (x.ndim - 1)) * x
    up = ab[0, 1:].reshape((-1,) + (1,) * (x.ndim - 1))
    lo = ab[2, :-1].reshape((-1,) + (1,) * (x.ndim - 1))
    y[:-1] += up * x[1:]
    y[1:] += lo * x[:-1]
    return y


def quadratic(ab: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``x^T A x`` (column-wise for ``x`` of shape (n, k))."""
    return np.sum(x * matvec(ab, x), axis=0)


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
    n = ab.shape[-1]
    return sp.diags([ab[2, :-1], ab[1], ab[0, 1:]], [-1, 0, 1], shape=(n, n), format="csc")


def solve(ab: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve ``A x = b`` for a banded ``A`` (O(n)); ``b`` may have several columns."""
    return solve_banded((1, 1), ab, b, overwrite_ab=False, overwrite_b=False,
                        check_finite=False)
