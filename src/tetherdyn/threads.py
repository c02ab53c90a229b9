"""BLAS thread control (``threadpoolctl``).

The matrices of this package are small (tens to hundreds of unknowns): OpenBLAS threads
only add wake-up latency to their eigen-solves, and in the worker processes of
``tetherdyn reproduce --jobs N`` they oversubscribe the CPUs (``N`` workers times the
OpenBLAS default of one thread per core). So:

* :func:`single_blas` - a context in which BLAS/LAPACK runs one thread (about 10 us to
  enter; the dense eigen-solves of :mod:`tetherdyn.qep` run in it);
* :func:`limit_worker_threads` - the initializer of worker processes: one BLAS thread
  for the life of the process.

``TETHERDYN_BLAS_THREADS`` (read when called) overrides the one thread of both (``0``:
leave the libraries' own setting).
"""

from __future__ import annotations

import contextlib
import os

from threadpoolctl import ThreadpoolController

__all__ = ["single_blas", "limit_worker_threads", "blas_threads"]

_CONTROLLER: list[ThreadpoolController] = []
_WORKER_LIMIT: list[object] = []     # keeps the worker's limit alive


def blas_threads() -> int:
    """The BLAS thread count to impose: ``$TETHERDYN_BLAS_THREADS``, default 1 (0: none)."""
    raw = os.environ.get("TETHERDYN_BLAS_THREADS", "").strip()
    try:
        return max(0, int(raw)) if raw else 1
    except ValueError:
        return 1


def _controller() -> ThreadpoolController:
    if not _CONTROLLER:
        _CONTROLLER.append(ThreadpoolController())
    return _CONTROLLER[0]


@contextlib.contextmanager
def single_blas():
    """Run the body with (by default) one BLAS thread."""
    n = blas_threads()
    if n == 0:
        yield
        return
    with _controller().limit(limits=n, user_api="blas"):
        yield


def limit_worker_threads() -> None:
    """Process initializer: (by default) one BLAS/OpenMP thread for the whole process."""
    n = blas_threads()
    if n:
        _WORKER_LIMIT.append(_controller().limit(limits=n))
