"""Banded tridiagonal storage: products, quadratic forms and solves against dense algebra."""

import numpy as np
import pytest

from tetherdyn import banded


def _random_banded(rng, shape=(), n=7):
    ab = rng.standard_normal(shape + (3, n))
    ab[..., 1, :] += 4.0                                  # diagonally dominant: regular
    ab[..., 0, 0] = 0.0
    ab[..., 2, -1] = 0.0
    return ab


@pytest.mark.parametrize("stack", [(), (4,), (2, 3)])
@pytest.mark.parametrize("cols", [(), (5,)])
def test_matvec_and_quadratic_match_dense(stack, cols):
    rng = np.random.default_rng(1)
    ab = _random_banded(rng, stack)
    A = banded.to_dense(ab)
    x = rng.standard_normal(stack + (7,) + cols)
    xc = x if cols else x[..., None]
    ref = (A @ xc) if cols else (A @ xc)[..., 0]
    np.testing.assert_allclose(banded.matvec(ab, x), ref, rtol=1e-14, atol=1e-13)
    np.testing.assert_allclose(banded.quadratic(ab, x), np.sum(x * ref, axis=len(stack)),
                               rtol=1e-13, atol=1e-12)


def test_matvec_rejects_mismatched_rank():
    with pytest.raises(ValueError):
        banded.matvec(np.zeros((3, 4)), np.zeros((4, 2, 2)))


@pytest.mark.parametrize("cols", [(), (3,)])
@pytest.mark.parametrize("dtype", [float, complex])
def test_solve_inverts_and_leaves_inputs(cols, dtype):
    rng = np.random.default_rng(2)
    ab = _random_banded(rng).astype(dtype)
    b = rng.standard_normal((7,) + cols).astype(dtype)
    ab0, b0 = ab.copy(), b.copy()
    x = banded.solve(ab, b)
    np.testing.assert_allclose(banded.to_dense(ab) @ x, b, rtol=0, atol=1e-13)
    np.testing.assert_array_equal(ab, ab0)
    np.testing.assert_array_equal(b, b0)


def test_solve_pivots_on_a_zero_diagonal():
    # [[0, 1], [1, 0]] needs a row exchange
    x = banded.solve(np.array([[0.0, 1.0], [0.0, 0.0], [1.0, 0.0]]), np.array([2.0, 3.0]))
    np.testing.assert_array_equal(x, [3.0, 2.0])


def test_solve_singular_raises():
    with pytest.raises(np.linalg.LinAlgError):
        banded.solve(np.zeros((3, 5)), np.ones(5))
