"""Quasi-static stability of the deploying tether (paper sections IV-V, docs/theory.md section 4).

At an instant ``that`` the coefficients ``l, ldot, lddot`` are frozen and the quadratic
eigenvalue problem (QEP) of the finite-element model (paper eq. 26)::

    (lam^2 M + lam G + K) q = 0

is solved. Eigenvalues are nondimensional (per unit ``tbar``); ``lam / time_scale`` is in
1/s. Real matrices give conjugate pairs; each *mode* is represented by its eigenvalue with
``Im lam >= 0``, and the "first k" modes are the k such eigenvalues of smallest modulus
(lowest frequencies) at the first instant, then followed continuously.

Solvers: :mod:`tetherdyn.qep` (dense companion form, or shift-invert ARPACK on the
tridiagonal ``Q(sigma)``; ``"auto"`` picks by size).

Tracking: modes are followed from instant to instant by matching eigenvectors
(maximal overlap ``|x_prev^H x|`` of unit vectors, with the distance to the linearly
predicted eigenvalue as a tie-breaker; Hungarian assignment), so plotted histories do
not swap modes. When a complex pair collapses onto the real axis (divergence) the mode
is represented by the larger of its two real roots: the one that crosses zero. Past
divergence the sparse path also solves near each diverging real root; a root both of
its solves find (eigenvector overlap above 0.999, eigenvalues within their error
estimates or 1e-8 relative) is one candidate, with the better-estimated value.

Tolerances
----------
An eigenvalue is counted as *real* when ``|Im lam| <= rtol |lam|`` and as having a
positive real part when ``Re lam > rtol |lam|``, with ``rtol = 1e-9`` by default.
Justification: for the modes tracked here (the lowest, well separated, nearly normal)
both solvers are backward stable and the computed eigenvalues carry a relative error of
a modest multiple of machine precision times the conditioning; at fixed length, where
the exact spectrum is purely imaginary, the measured ``|Re lam| / |lam|`` is below
1e-11 for n <= 800 (sparse) and below 1e-10 (dense companion), so 1e-9 leaves a margin
of one to two decades over round-off. The physical growth rates it must resolve are far
larger: a slow descent of the Table 1 system at ``vt = -1e-4`` has
``Re lam / |lam| ~ 3e-7``. Each eigenpair's residual-based error estimate
``||Q(lam) x|| / |x^H Q'(lam) x|`` is stored (``error``) so the margin can be checked.

Continuation: between full solves each mode is continued by Newton's method on
``Q(lam) x = 0`` (:func:`tetherdyn.qep.newton_eigenpair`) from the predicted eigenvalue
(a complex mode: geometric extrapolation of the last two, ``lam (lam / lam_prev)^s``,
since frequencies and damping change like powers of the length; a real one: linear)
and the last eigenvector: a few ``O(n)`` tridiagonal solves per mode instead of an
``O(n^3)`` dense or an ARPACK solve. It converges to the eigenvalue the full solve
returns (its last step below :data:`tetherdyn.qep.NEWTON_STEP_RTOL` relative, at the
round-off floor; the residual error estimates are about 1e-13 relative), and is
accepted only for a mode that stays clearly complex on its own side of the real axis
(``Im lam > 1e-3 |lam|``: not the conjugate, which Newton from a poor start can reach) or
stays real as the larger root of its collapsed pair, well apart from the other (the
roots of the scalar quadratic ``x^H Q(mu) x``), moves less than a fifth of its modulus
from the prediction, keeps an overlap of at least 0.95 with its last eigenvector, and
is nearer its own prediction than any other mode's; otherwise that instant takes the
full solve and the matching above (so the onset of divergence and a collapsing pair
are always fully solved). ``eigenvalues(..., continuation=False)`` solves in full at
every instant.

Classification of an instant (from the k tracked modes): *divergence* if a real
eigenvalue lies at or past zero (``lam >= -rtol |lam|``, i.e. ``K`` singular or
indefinite), else *flutter* if a complex eigenvalue has ``Re lam > rtol |lam|``,
else *stable* (which includes the neutrally stable fixed-length tether whose
eigenvalues are purely imaginary, the paper's convention).

Critical time ``t*`` (first instant the system is not stable):

* constant-rate ascent: ``K`` is symmetric tridiagonal and ``G``'s symmetric part is
  ``ldot`` times the (positive definite) string mass matrix plus any tip damping, so by
  the Kelvin-Tait-Chetaev theorem the frozen system is stable exactly while ``K`` is
  positive definite. ``l K(l) = S - vt^2 C - (l / Ft) W`` is linear in ``l``
  (``S, C, W`` the uniform-tension, centrifugal and weight basis matrices), so the
  critical length is ``l* = Ft mu_min`` with ``mu_min`` the smallest eigenvalue of the
  symmetric-definite tridiagonal pencil ``(S - vt^2 C, W)``, found by Sturm-count
  bisection to machine precision (vectorised over many rates: the deployment chart);
  ``t*`` is the root of ``l(t) = l*``.
* any other profile: ``max_i (Re lam_i - rtol |lam_i|)`` over the tracked modes is
  sampled on a coarse grid (plus the profile's breakpoints) to bracket the first sign
  change, which :func:`scipy.optimize.brentq` then locates. A system unstable at the
  first instant (every descent: flutter) has ``t* = t0``.

The elevation of the aerostat equals the tether length ``L`` (vertical tether, ground
roller at zero elevation, small deflections).
"""

from __future__ import annotations

import functools
import inspect
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
from scipy.optimize import brentq, linear_sum_assignment
from scipy.sparse.linalg import ArpackNoConvergence

from . import banded
from .deployment import Deployment
from .errors import InputError
from .fem import Discretization, discretize
from .limits import check_budget
from .model import AlongDeployment, Tether
from .qep import (
    DENSE_MAX_N,
    RTOL,
    check_method,
    check_modes,
    dense_eigenpairs,
    mode_representatives,
    newton_eigenpair,
    normalise,
    qep_eigenvalues,
    residual_error,
    shift_invert_eigenpairs,
)

__all__ = [
    "RTOL",
    "EigenHistory",
    "CriticalTime",
    "ConvergenceStudy",
    "eigenvalues",
    "classify",
    "critical_time",
    "first_crossing",
    "critical_length_nondim",
    "effective_base_tension",
    "continuum_critical_time",
    "converged_critical_time",
]

STABLE, DIVERGENCE, FLUTTER = "stable", "divergence", "flutter"


# =================================================================== classification
def classify(lam, *, rtol: float = RTOL) -> np.ndarray:
    """Classify instants from their eigenvalues ``lam`` (shape ``(..., k)``).

    Returns ``"stable"``, ``"divergence"`` (a real eigenvalue at or past zero:
    ``|Im| <= rtol |lam|`` and ``Re >= -rtol |lam|``) or ``"flutter"`` (a complex
    eigenvalue with ``Re > rtol |lam|``): a ``str`` for the eigenvalues of one instant
    (shape ``(k,)`` or a scalar), else an array of shape ``lam.shape[:-1]``, one per
    instant. Divergence takes precedence. See the module docstring for the choice of
    ``rtol``.
    """
    try:
        lam = np.asarray(lam, dtype=complex)
    except (TypeError, ValueError):
        raise InputError(f"classify: eigenvalues must be numbers, got {str(lam)[:40]!r}") \
            from None
    if not (isinstance(rtol, int | float) and rtol >= 0):  # also NaN
        raise InputError(f"classify: rtol must be a non-negative number, got {rtol!r}")
    if lam.ndim <= 1:
        return str(classify(np.atleast_1d(lam)[None, :], rtol=rtol)[0])
    a = np.abs(lam)
    tol = rtol * a
    real = np.abs(lam.imag) <= tol
    div = np.any(real & (lam.real >= -tol), axis=-1)
    flu = np.any(~real & (lam.real > tol), axis=-1)
    out = np.where(div, DIVERGENCE, np.where(flu, FLUTTER, STABLE))
    return out


def _kind(lam: np.ndarray, rtol: float = RTOL) -> str:
    """Classification of one instant from its eigenvalues (1-D)."""
    return classify(np.asarray(lam), rtol=rtol)


def _margin(lam: np.ndarray, rtol: float = RTOL) -> float:
    """``max(Re lam - rtol |lam|)``: positive iff some mode grows (continuous in lam)."""
    return float(np.max(lam.real - rtol * np.abs(lam)))


# ===================================================================== eigen history
@dataclass(frozen=True, eq=False)
class EigenHistory(AlongDeployment):
    """Eigenvalues of the first ``k`` modes along a deployment (result of :func:`eigenvalues`).

    SI: ``time_s`` (nt,), ``length_m``, ``rate_m_s``, ``eigenvalue_1_s`` (nt, k) [1/s]
    (real part the growth rate, imaginary part the angular frequency),
    ``growth_rate_1_s``, ``angular_frequency_rad_s``, ``efolding_time_s``.
    Nondimensional (paper variables): ``t_nondim``, ``lam_nondim`` (nt, k, tracked:
    column j is the same mode at every instant, ``Im >= 0``), ``error_nondim``
    (residual-based error estimate of each eigenvalue), ``length_nondim``,
    ``rate_nondim``, ``acceleration_nondim``.
    ``vectors``: unit eigenvectors (nt, n, k) on the free nodes (last = aerostat), or
    None. ``classification``: ``"stable"`` / ``"divergence"`` / ``"flutter"`` (nt,).
    """

    tether: Tether
    t_nondim: np.ndarray
    lam_nondim: np.ndarray
    vectors: np.ndarray | None
    error_nondim: np.ndarray
    classification: np.ndarray
    method: str
    rtol: float = RTOL
    options: dict = field(default_factory=dict)

    @property
    def k(self) -> int:
        """Number of tracked modes."""
        return self.lam_nondim.shape[1]

    @property
    def eigenvalue_1_s(self) -> np.ndarray:
        """Eigenvalues [1/s] (real part: growth rate; imaginary: angular frequency)."""
        return self.system.frequency_to_si(self.lam_nondim)

    @property
    def growth_rate_1_s(self) -> np.ndarray:
        """``Re lam`` [1/s] (nt, k); positive = growing."""
        return self.eigenvalue_1_s.real

    @property
    def angular_frequency_rad_s(self) -> np.ndarray:
        """``Im lam`` [rad/s] (nt, k)."""
        return self.eigenvalue_1_s.imag

    @property
    def efolding_time_s(self) -> np.ndarray:
        """Time [s] for a growing mode to grow by a factor e; ``inf`` when not growing
        (``Re lam <= rtol |lam|``)."""
        g = self.lam_nondim.real
        grow = g > self.rtol * np.abs(self.lam_nondim)
        with np.errstate(divide="ignore"):
            return np.where(grow, self.system.time_scale / np.where(grow, g, 1.0), np.inf)

    @property
    def stable(self) -> np.ndarray:
        """True where the instant is classified stable (nt,)."""
        return self.classification == STABLE

    def to_dataset(self, *, scenario_text: str | None = None):
        """The history as an :class:`xarray.Dataset` (SI and nondimensional, CF-1.10).

        Dimensions ``time`` (indexed by the instants in seconds; ``time_s`` the same
        seconds, ``time_nondim`` the nondimensional instants) and ``mode``.
        ``scenario_text``, the scenario file's text, is kept as an attribute.
        """
        import xarray as xr  # noqa: PLC0415 - heavy, loaded when used

        from .results import cf_attrs, netcdf_attrs, time_coords  # noqa: PLC0415 - as xarray

        tm = ("time", "mode")
        mode = np.arange(1, self.k + 1)
        coords = {**time_coords(self.time_s),
                  "time_nondim": ("time", self.t_nondim,
                                  {"units": "1", "long_name": "time tbar = t c / L0"}),
                  "mode": ("mode", mode, {"units": "1", "long_name": "mode number"})}
        ds = xr.Dataset(
            {
                "length_m": ("time", self.length_m, {"units": "m",
                                                     "long_name": "tether length = elevation"}),
                "real_nondim": (tm, self.lam_nondim.real,
                                {"long_name": "Re lambda (growth rate), nondimensional",
                                 "units": "1"}),
                "imag_nondim": (tm, self.lam_nondim.imag,
                                {"long_name": "Im lambda (angular frequency), nondimensional",
                                 "units": "1"}),
                "growth_rate": (tm, self.growth_rate_1_s,
                                {"units": "s-1", "long_name": "growth rate Re lambda"}),
                "angular_frequency": (tm, self.angular_frequency_rad_s,
                                      {"units": "rad/s",
                                       "long_name": "angular frequency Im lambda"}),
                "efolding_time": (tm, self.efolding_time_s,
                                  {"units": "s", "long_name": "e-folding time of a growing "
                                   "mode (inf when not growing)"}),
                "error_nondim": (tm, self.error_nondim,
                                 {"units": "1", "long_name": "residual-based error estimate "
                                  "of the eigenvalue, nondimensional"}),
                "classification": ("time", self.classification.astype(str),
                                   {"units": "1", "long_name": "stability of the frozen "
                                    "system: stable, divergence or flutter"}),
            },
            coords=coords,
            attrs={**self.system.as_attrs(), "method": self.method, "rtol": self.rtol,
                   **{k: v for k, v in self.options.items() if isinstance(v, int | float | str)}},
        )
        ds.attrs = {**cf_attrs("tetherdyn eigenvalue history",
                               created_by="tetherdyn.stability.EigenHistory.to_dataset",
                               scenario_text=scenario_text),
                    **netcdf_attrs(ds.attrs)}
        return ds


def check_eigen_budget(n: int, instants: int, k: int, vectors: bool = True) -> None:
    """Refuse an eigenvalue history over the budget (:func:`tetherdyn.limits.check_budget`):
    memory instants x elements x modes x 16 bytes (the eigenvectors), work instants x
    (elements^3 dense, or elements x modes x 200 sparse)."""
    mem = 16.0 * instants * n * k * (1 if vectors else 0) + 24.0 * instants * k
    per = float(n) ** 3 if n <= DENSE_MAX_N else 200.0 * n * k
    check_budget("eigenvalues", memory=mem, work=instants * per,
                 detail=f"{instants} instants x {n} elements x {k} modes",
                 option="[stability] instants or modes")


def eigenvalues(
    tether: Tether,
    times_s,
    k: int = 3,
    *,
    method: str = "auto",
    vectors: bool = True,
    rtol: float = RTOL,
    continuation: bool = True,
    callback: Callable[[float, float], None] | None = None,
) -> EigenHistory:
    """Eigenvalues of the first ``k`` modes of ``tether`` frozen at ``times_s``, tracked.

    Parameters
    ----------
    tether:
        The model (deployment, mesh, mass lumping, tip added mass and damping).
    times_s:
        Instants [s] (scalar or 1-D, increasing for tracking) inside the deployment.
    k:
        Number of modes (at most the number of elements).
    method:
        ``"auto"``, ``"dense"`` or ``"sparse"`` (:mod:`tetherdyn.qep`).
    vectors:
        Keep the eigenvectors (nt, n, k).
    rtol:
        Relative eigenvalue tolerance for the classification.
    continuation:
        Follow the modes from instant to instant by Newton's method
        (:func:`tetherdyn.qep.newton_eigenpair`: a few tridiagonal solves per mode
        instead of a full eigen-solve), the full solve of ``method`` at the first
        instant and wherever a continued mode is not accepted (see "Continuation" in
        the module docstring). ``False``: the full solve at every instant.
    callback:
        ``callback(time_s, fraction_done)`` after every instant (progress bars).
    """
    if not isinstance(tether, Tether):
        raise InputError("eigenvalues: the first argument must be a Tether")
    disc = tether.disc
    check_modes(k, disc.n)
    method = check_method(method)
    t = np.atleast_1d(tether.check_times_s(times_s)).astype(float)
    if t.ndim != 1 or t.size == 0:
        raise InputError("times_s must be a non-empty 1-D array of instants [s]")
    nt, n = t.size, disc.n
    check_eigen_budget(n, nt, k, vectors)
    lam_out = np.empty((nt, k), dtype=complex)
    err_out = np.empty((nt, k))
    vec_out = np.empty((nt, n, k), dtype=complex) if vectors else None
    used = method if method != "auto" else ("dense" if n <= DENSE_MAX_N else "sparse")
    tracker = _Tracker(tether, k, used, continuation=continuation)
    ts = tether.system.time_scale
    for i in range(nt):
        sel_lam, sel_X, err = tracker.advance(float(t[i]))
        lam_out[i] = sel_lam
        err_out[i] = err
        if vec_out is not None:
            vec_out[i] = sel_X
        if callback is not None:
            callback(float(t[i]) * ts, (i + 1) / nt)
    return EigenHistory(
        tether=tether, t_nondim=t, lam_nondim=lam_out, vectors=vec_out, error_nondim=err_out,
        classification=classify(lam_out, rtol=rtol), method=used, rtol=rtol,
        options={"k": k, "substeps": tracker.substeps, "full_solves": tracker.full_solves,
                 **tether.as_attrs()},
    )


_MIN_OVERLAP = 0.8
_MAX_DEPTH = 12
_CONTINUE_IMAG = 1e-3      # a mode this near the real axis (|Im| / |lam|) gets full solves
_CONTINUE_MOVE = 0.2       # largest relative move from the prediction Newton may make
_CONTINUE_OVERLAP = 0.95   # smallest overlap with the last eigenvector it may keep


class _Tracker:
    """Continuation of ``k`` modes in time: solve, match by overlap, and subdivide the
    step (up to ``2**_MAX_DEPTH`` sub-steps) where the best assignment still leaves an
    overlap below ``_MIN_OVERLAP`` (fast shape changes, e.g. at the onset of divergence).
    """

    def __init__(self, tether: Tether, k: int, method: str, *, continuation: bool):
        self.tether, self.k, self.method = tether, k, method
        self.continuation = continuation
        self.t = self.t2 = None
        self.lam = self.lam2 = None
        self.X = None
        self.substeps = 0
        self.full_solves = 0

    def _continued(self, t, pred):
        """The k modes at ``t`` by Newton from the prediction and the last eigenvectors,
        or None where one is not accepted (module docstring, "Continuation")."""
        mats = self.tether.matrices_nondim(t)
        lam = np.empty(self.k, dtype=complex)
        X = np.empty_like(self.X)
        pred = np.array(pred, dtype=complex)
        if self.lam2 is not None and self.t2 != self.t:
            # complex modes: geometric extrapolation (frequencies and damping change like
            # powers of the length; a linear one overshoots on coarse instants)
            s = (t - self.t) / (self.t - self.t2)
            cplx = (self.lam.imag != 0.0) & (self.lam2.imag != 0.0) & (self.lam2 != 0.0)
            with np.errstate(all="ignore"):
                geo = self.lam * (self.lam / np.where(cplx, self.lam2, 1.0)) ** s
            pred = np.where(cplx & np.isfinite(geo), geo, pred)
        for j in range(self.k):
            p, last = pred[j], self.lam[j]
            real = last.imag == 0.0 and p.imag == 0.0
            if not real and (abs(p.imag) <= _CONTINUE_IMAG * abs(p)
                             or abs(last.imag) <= _CONTINUE_IMAG * abs(last)):
                return None                      # near the real axis: full solve
            lj, xj, ok = newton_eigenpair(*mats, p, self.X[:, j])
            if not ok or abs(lj - p) > _CONTINUE_MOVE * abs(p):
                return None
            if real:
                if abs(lj.imag) > RTOL * abs(lj) or not _larger_separated_root(mats, lj, xj):
                    return None
                lj = complex(lj.real, 0.0)
            elif lj.imag < 0.0 or abs(lj.imag) <= _CONTINUE_IMAG * abs(lj):
                return None                      # the conjugate, or near the real axis
            lam[j], X[:, j] = lj, xj
        X = normalise(X)
        ov = np.abs(np.sum(np.conj(self.X) * X, axis=0))
        if np.min(ov) < _CONTINUE_OVERLAP:
            return None
        # distinct modes, each nearer its own prediction than any other mode's
        d = np.abs(lam[:, None] - pred[None, :])
        if self.k > 1 and np.any(np.argmin(d, axis=1) != np.arange(self.k)):
            return None
        return mats, lam, X

    def _candidates(self, t, pred):
        M, G, K = self.tether.matrices_nondim(t)
        extra = self.k + 3
        if self.method == "dense":
            lam, X = mode_representatives(*dense_eigenpairs(M, G, K))
            return (M, G, K), lam, X
        if self.lam is None:
            lam, X = qep_eigenvalues(M, G, K, self.k, method=self.method, extra=extra)
            return (M, G, K), lam, X
        sigma = -1e-3 * max(float(np.min(np.abs(self.lam))), 1e-300)
        z = np.concatenate([self.X, self.X * self.lam[None, :]]).sum(axis=1)
        v0 = np.real(z) + np.imag(z)
        lam, X = qep_eigenvalues(M, G, K, self.k, method="sparse", extra=extra,
                                 sigma=sigma if np.isfinite(sigma) and sigma != 0 else None,
                                 v0=v0 if np.any(v0) else None)
        # Real modes that moved away from zero (a diverging root): solve near them too.
        far = [p.real for p in pred if p.imag == 0.0 and abs(p) > np.max(np.abs(lam))]
        err = residual_error(M, G, K, lam, X) if far else None
        for p in far:
            sh = p * (1.0 + 1e-3)
            try:
                lam2, X2 = shift_invert_eigenpairs(M, G, K, 4, sh)
            except (np.linalg.LinAlgError, ArpackNoConvergence):
                continue
            lam2, X2 = mode_representatives(lam2, X2)
            lam, X, err = _merge_candidates(lam, X, err, lam2, X2,
                                            residual_error(M, G, K, lam2, X2))
        return (M, G, K), lam, X

    def _step(self, t, depth):
        pred = self.lam  # linear extrapolation from the last two instants, where there are two
        if self.lam2 is not None and self.t2 != self.t:
            pred = self.lam + (self.lam - self.lam2) * (t - self.t) / (self.t - self.t2)
        if self.continuation and self.lam is not None and t != self.t:
            got = self._continued(t, pred)
            if got is not None:
                mats, sel_lam, sel_X = got
                self.t2, self.t = self.t, t
                self.lam2, self.lam, self.X = self.lam, sel_lam, sel_X
                return mats, sel_lam, sel_X
        self.full_solves += 1
        mats, lam, X = self._candidates(t, pred if self.lam is not None else [])
        if self.lam is None:
            sel_lam, sel_X, q = lam[: self.k], X[:, : self.k], 1.0
        else:
            sel_lam, sel_X, q = _match(self.X, pred, lam, X)
            if q < _MIN_OVERLAP and depth < _MAX_DEPTH and t > self.t:
                self.substeps += 1
                self._step(0.5 * (self.t + t), depth + 1)
                return self._step(t, depth + 1)
        self.t2, self.t = self.t, t
        self.lam2, self.lam, self.X = self.lam, sel_lam, sel_X
        return mats, sel_lam, sel_X

    def advance(self, t):
        """Track to ``t``; returns ``(lam (k,), X (n, k), error (k,))``."""
        mats, lam, X = self._step(t, 0)
        return lam, X, residual_error(*mats, lam, X)


_SAME_ROOT_OVERLAP = 0.999  # eigenvector overlap above which two candidates may be one root
_SAME_ROOT_RTOL = 1e-8      # floor of their eigenvalue difference (relative): see below


def _merge_candidates(lam, X, err, lam2, X2, err2):
    """Add the candidates ``(lam2, X2)`` of a second solve to ``(lam, X)`` (``err``,
    ``err2`` their residual error estimates), one candidate per root: a new one that
    has an eigenvector overlap above ``_SAME_ROOT_OVERLAP`` with an old one and an
    eigenvalue within the two error estimates of it, or within ``_SAME_ROOT_RTOL``
    relative, is the same root found twice (else two modes take it); the pair keeps
    the value with the smaller error estimate. Both bounds are needed: the shifted
    solve's complex candidates far from its shift carry estimates up to a few 1e-7
    relative (measured on Figs. 9b/9c: the same root 1.2e-8 to 5.9e-8 apart), while
    the two solves' values of a real root past divergence differ by up to 1.3e-9
    relative with estimates of 1e-11 and less (the estimate, from the right
    eigenvector alone, understates these roots' error). The two real roots of a
    collapsed pair share their shape but lie far apart once past the collapse (0.65
    and 7 relative on Figs. 9c/9b): both are kept."""
    lam, X, err = lam.copy(), X.copy(), err.copy()
    add = []
    for j in range(lam2.size):
        ov = np.abs(np.conj(X).T @ X2[:, j])
        same = ((ov > _SAME_ROOT_OVERLAP)
                & (np.abs(lam - lam2[j]) <= err + err2[j] + _SAME_ROOT_RTOL * np.abs(lam2[j])))
        if not np.any(same):
            add.append(j)
            continue
        i = int(np.argmax(np.where(same, ov, -1.0)))
        if err2[j] < err[i]:
            lam[i], X[:, i], err[i] = lam2[j], X2[:, j], err2[j]
    return (np.concatenate([lam, lam2[add]]), np.concatenate([X, X2[:, add]], axis=1),
            np.concatenate([err, err2[add]]))


def _larger_separated_root(mats, lam: complex, x: np.ndarray) -> bool:
    """Whether the real eigenvalue ``lam`` is the larger root of its collapsed pair, far
    from the other: the roots of the scalar quadratic ``x^H Q(mu) x = 0`` (``x`` the
    eigenvector; it has ``lam`` as a root, its other root approximates the pair's other
    real eigenvalue) must be real and ``lam`` the larger by at least a tenth of
    ``|lam|``. Near a collapse the two roots meet and the full solve decides."""
    M, G, K = mats
    a = np.vdot(x, banded.matvec(M, x)).real
    b = np.vdot(x, banded.matvec(G, x)).real
    c = np.vdot(x, banded.matvec(K, x)).real
    disc = b * b - 4.0 * a * c
    if not (a > 0 and disc > 0):
        return False
    r = np.sqrt(disc)
    hi, lo = (-b + r) / (2 * a), (-b - r) / (2 * a)
    return abs(hi - lam.real) <= 0.01 * (hi - lo) and hi - lo >= 0.1 * abs(lam)


def _match(prev_X, pred, lam, X):
    """Assign candidates ``(lam, X)`` to the previously tracked modes."""
    k = prev_X.shape[1]
    ov = np.abs(np.conj(prev_X).T @ X)                              # (k, m)
    scale = np.abs(pred)[:, None] + np.abs(lam)[None, :] + 1e-300
    dist = np.abs(pred[:, None] - lam[None, :]) / scale
    cost = (1.0 - ov) + 0.1 * dist
    rows, cols = linear_sum_assignment(cost)
    order = np.empty(k, dtype=int)
    order[rows] = cols
    quality = float(np.min(ov[rows, cols]))
    sel_lam, sel_X = lam[order].copy(), X[:, order].copy()
    # A collapsed pair: prefer the larger real root of the same shape (the one crossing 0).
    # Each candidate serves one mode: a root taken here leaves the free ones.
    free = list(np.setdiff1d(np.arange(lam.size), order))
    for j in range(k):
        if sel_lam[j].imag != 0.0:
            continue
        took = None
        for c in free:
            if (lam[c].imag == 0.0 and lam[c].real > sel_lam[j].real
                    and np.abs(np.vdot(sel_X[:, j], X[:, c])) > 0.9):
                sel_lam[j], sel_X[:, j], took = lam[c], X[:, c], c
        if took is not None:
            free.remove(took)
    return sel_lam, sel_X, quality


# ===================================================================== critical time
@dataclass(frozen=True)
class CriticalTime:
    """First instant a deployment stops being stable (result of :func:`critical_time`).

    ``time_s`` [s] (NaN when ``kind == "none"``), ``length_m`` [m] and ``elevation_m``
    (= ``length_m``: vertical tether), ``rate_m_s`` at ``t*``, ``kind``
    ``"divergence"``, ``"flutter"`` or ``"none"``, ``method`` (``"constant-rate"``,
    ``"general"``, ``"continuum"``), a one-line ``message``, the mesh's ``elements``
    (None for the continuum), and the nondimensional ``t_nondim`` and
    ``length_nondim`` (``l*``).
    """

    time_s: float
    length_m: float
    elevation_m: float
    rate_m_s: float
    kind: str
    method: str
    message: str
    elements: int | None = None
    t_nondim: float = math.nan
    length_nondim: float = math.nan

    @property
    def found(self) -> bool:
        """True if the deployment becomes unstable inside its horizon."""
        return self.kind != "none"


def _result(dep: Deployment, t: float | None, kind: str, method: str, n: int | None,
            extra: str = "") -> CriticalTime:
    s = dep.system
    if t is None:
        t0, t1 = dep.horizon_nondim
        msg = (f"stable over the whole deployment (to t = {s.time_to_si(t1):.6g} s, "
               f"L = {s.length_to_si(float(dep.length_nondim(t1))):.6g} m){extra}")
        return CriticalTime(math.nan, math.nan, math.nan, math.nan, "none", method, msg, n)
    ell = float(dep.length_nondim(t))
    L = s.length_to_si(ell)
    v = s.rate_to_si(float(dep.rate_nondim(t)))
    msg = (f"{kind} at t* = {s.time_to_si(t):.6g} s (tbar = {t:.6g}), length = elevation "
           f"= {L:.6g} m, rate {v:.4g} m/s{extra}")
    return CriticalTime(float(s.time_to_si(t)), L, L, v, kind, method, msg, n,
                        t_nondim=float(t), length_nondim=ell)


def _is_constant_rate_ascent(dep: Deployment) -> float | None:
    """The rate ``vt`` if ``l(t)`` is linear with one positive slope, else None."""
    c = dep.ppoly.c
    if c.shape[0] > 2 and np.any(c[:-2] != 0.0):
        return None
    slopes = c[-2] if c.shape[0] >= 2 else np.zeros(c.shape[1])
    vt = float(slopes[0])
    if vt <= 0 or np.any(np.abs(slopes - vt) > 1e-12 * vt):
        return None
    return vt


def critical_length_nondim(discretization: Discretization | int, Ft: float, rate_nondim, *,
                           acceleration_nondim: float = 0.0, mt: float = 0.0) -> np.ndarray:
    """Nondimensional length ``l*`` at which the FE stiffness ``K`` becomes singular.

    For the SI form see :func:`tetherdyn.exact.fe_divergence_length`.
    ``rate_nondim`` (``vt``, scalar or array) and ``acceleration_nondim`` (``at``) are the frozen
    nondimensional deployment rate and acceleration; ``Ft``, ``mt`` the system's groups.
    For ``at = 0`` (constant rate): ``l* = Ft mu_min(S - vt^2 C, W)`` by vectorised
    Sturm bisection on the symmetric tridiagonal pencil (module docstring). For
    ``at != 0``: ``l K = (1 - mt at) S - vt^2 C - l ((1/Ft + at) W - at Tr)`` and ``l*``
    is the smallest positive real generalized eigenvalue (dense, small ``n``).
    Returns ``<= 0`` where ``K`` is singular or indefinite at every length.
    """
    disc = discretize(discretization)
    try:
        vt = np.asarray(rate_nondim, dtype=float)
        at, Ft, mt = float(acceleration_nondim), float(Ft), float(mt)
    except (TypeError, ValueError):
        raise InputError("critical_length_nondim: Ft, mt, rate_nondim and "
                         "acceleration_nondim must be numbers") from None
    if not (np.all(np.isfinite(vt)) and np.isfinite(at) and np.isfinite(mt) and Ft > 0):
        raise InputError("critical_length_nondim: needs Ft > 0 (inf: no weight) and finite "
                         "rates, acceleration and mt")
    if at == 0.0:
        A = disc.stiffness[None] - (vt.reshape(-1) ** 2)[:, None, None] * disc.centrifugal[None]
        mu = _pencil_min_eig(A, disc.weight)
        return (Ft * mu).reshape(vt.shape)
    out = np.empty(vt.size)
    Bm = banded.to_dense((1.0 / Ft + at) * disc.weight - at * disc.transport)
    for i, v in enumerate(vt.reshape(-1)):
        Am = banded.to_dense((1.0 - mt * at) * disc.stiffness - v * v * disc.centrifugal)
        w = sla.eigvals(Am, Bm)
        w = w[np.isfinite(w) & (np.abs(w.imag) <= 1e-9 * np.abs(w)) & (w.real > 0)]
        out[i] = float(np.min(w.real)) if w.size else -np.inf
    return out.reshape(vt.shape)


def _sturm_count(A: np.ndarray, B: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """Number of eigenvalues below ``mu`` of the pencils ``(A[j], B)`` (banded, symmetric)."""
    a = A[:, 1, :] - mu[:, None] * B[None, 1, :]
    b = A[:, 0, 1:] - mu[:, None] * B[None, 0, 1:]
    n = a.shape[1]
    count = np.zeros(mu.shape, dtype=int)
    d = a[:, 0].copy()
    tiny = np.finfo(float).tiny
    for i in range(n):
        if i > 0:
            d = a[:, i] - b[:, i - 1] ** 2 / d
        d = np.where(d == 0.0, -tiny, d)
        count += d < 0
    return count


def _pencil_min_eig(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Smallest eigenvalue of each symmetric tridiagonal pencil ``(A[j], B)``, ``B`` > 0.

    Bisection on the Sturm count (Sylvester inertia of ``A - mu B``) to a relative
    width of ``4 eps``.
    """
    # Bounds: Rayleigh quotient of e_1 is an upper bound; a lower bound from the
    # diagonal dominance of B: mu_min >= -||A||_inf / lambda_min(B) (expanded if needed).
    hi = A[:, 1, 0] / B[1, 0]
    lo = np.minimum(hi, 0.0) - 1.0
    for _ in range(200):
        bad = _sturm_count(A, B, lo) > 0
        if not np.any(bad):
            break
        lo = np.where(bad, 2.0 * lo - 1.0, lo)
    hi = hi + 1e-12 * np.abs(hi) + np.finfo(float).tiny
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        below = _sturm_count(A, B, mid) > 0
        hi = np.where(below, mid, hi)
        lo = np.where(below, lo, mid)
        if np.all(hi - lo <= 4 * np.finfo(float).eps * np.maximum(np.abs(hi), np.abs(lo))):
            break
    return 0.5 * (lo + hi)


def critical_time(
    tether: Tether,
    *,
    k: int = 3,
    method: str = "auto",
    samples: int = 48,
    rtol: float = RTOL,
    fast_path: bool = True,
) -> CriticalTime:
    """First instant ``t*`` at which the frozen system stops being stable.

    Constant-rate ascents (with non-negative constant tip damping) take the fast path
    (critical length from the symmetric stiffness pencil, ``t*`` from ``l(t) = l*``);
    every other profile is bracketed on ``samples`` coarse instants (plus the profile's
    breakpoints) and the crossing of ``max (Re lam - rtol |lam|)`` over the ``k``
    lowest modes is located by :func:`scipy.optimize.brentq`. See the module docstring.
    ``fast_path=False`` forces the general path (for checking one against the other).
    The tip added mass and damping of ``tether.load`` enter the frozen matrices.
    """
    if not isinstance(tether, Tether):
        raise InputError("critical_time: the first argument must be a Tether")
    disc = tether.disc
    deployment = tether.deployment
    check_modes(k, disc.n)
    method = check_method(method)
    if not isinstance(samples, int | np.integer) or samples < 2:
        raise InputError(f"samples must be an integer >= 2, got {samples!r}")
    s = deployment.system
    t0, t1 = deployment.horizon_nondim
    vt = _is_constant_rate_ascent(deployment)
    damping = tether.load.damping_n_s_m
    if fast_path and vt is not None and not callable(damping) and damping >= 0:
        lstar = float(critical_length_nondim(disc, s.Ft, vt))
        if lstar <= float(deployment.length_nondim(t0)):
            return _result(deployment, t0, DIVERGENCE, "constant-rate", disc.n,
                           " (already past the critical length at the start)")
        ts = deployment.time_at_length_nondim(lstar)
        if ts is None:
            return _result(deployment, None, "none", "constant-rate", disc.n)
        return _result(deployment, ts, DIVERGENCE, "constant-rate", disc.n)

    # Cached per instant: the margin f, the stiffness g and the classification after a
    # root all look at the same instants (grid points, bracket ends).
    @functools.cache
    def frozen(t):
        return tether.matrices_nondim(t)

    @functools.cache
    def lams(t):
        lam, _ = qep_eigenvalues(*frozen(t), k, method=method, extra=2)
        return lam

    def f(t):
        return _margin(lams(t), rtol)

    def g(t):
        return _stiffness_min_eig(frozen(t).K)

    grid = np.union1d(np.linspace(t0, t1, samples), deployment.ppoly.x)
    grid = grid[(grid >= t0) & (grid <= t1)]
    if g(grid[0]) <= 0:
        return _result(deployment, float(grid[0]), DIVERGENCE, "general", disc.n,
                       " (stiffness singular or indefinite from the start)")
    if f(grid[0]) > 0:
        return _result(deployment, float(grid[0]), _kind(lams(grid[0]), rtol), "general",
                       disc.n, " (unstable from the start)")
    hit = first_crossing(grid, f, g, lambda t: _kind(lams(t), rtol))
    if hit is None:
        return _result(deployment, None, "none", "general", disc.n)
    return _result(deployment, float(hit[0]), hit[1], "general", disc.n)


def first_crossing(grid, f, g, kind_at, xtol: float | None = None):
    """The first loss of stability along the increasing instants ``grid``.

    ``f(t)`` the margin (positive iff a mode grows), ``g(t)`` the smallest real
    eigenvalue of the stiffness (``<= 0``: divergence), ``kind_at(t)`` the
    classification, all stable at ``grid[0]`` (the caller checks). In the first bracket
    ``[a, b]`` of ``grid`` where ``f(b) > 0`` or ``g(b) <= 0``, each crossing is located
    by :func:`scipy.optimize.brentq` (``xtol``, default ``1e-13 max(1, |b|)``, and
    ``rtol = 4 eps``); a margin root is classified just after the root (at ``b`` if
    still stable there). Returns ``(time, kind)`` of the earlier root, or None when no
    bracket has a crossing. Units those of ``grid``.
    """
    eps4 = 4 * np.finfo(float).eps
    for a, b in zip(grid[:-1], grid[1:], strict=True):
        fb, gb = f(b), g(b)
        if fb <= 0 and gb > 0:
            continue
        xt = 1e-13 * max(1.0, abs(b)) if xtol is None else xtol
        roots = []
        if gb <= 0:
            roots.append((brentq(g, a, b, xtol=xt, rtol=eps4), DIVERGENCE))
        if fb > 0:
            r = brentq(f, a, b, xtol=xt, rtol=eps4)
            tc = min(b, r + 1e-6 * (b - r) + 1e-12 * abs(r))
            kind = kind_at(tc)
            roots.append((r, kind if kind != STABLE else kind_at(b)))
        return min(roots)
    return None


def _stiffness_min_eig(K: np.ndarray) -> float:
    """Smallest real eigenvalue of the banded tridiagonal stiffness ``K``.

    When every product of opposite off-diagonal entries is positive (always, in
    practice: the nonsymmetric part ``lddot Tr`` is small against the tension terms),
    ``K`` is diagonally similar to the symmetric tridiagonal matrix with off-diagonal
    ``sqrt(K[i,i+1] K[i+1,i])``, so its eigenvalues are real and
    :func:`scipy.linalg.eigvalsh_tridiagonal` gives the smallest. It is continuous in
    time and changes sign exactly when a real eigenvalue of the QEP crosses zero
    (``Q(0) = K``). Otherwise the dense eigenvalues are used.
    """
    p = K[0, 1:] * K[2, :-1]
    if np.all(p > 0):
        w = sla.eigvalsh_tridiagonal(K[1], np.sqrt(p), select="i", select_range=(0, 0),
                                     check_finite=False)
        return float(w[0])
    w = np.linalg.eigvals(banded.to_dense(K))
    w = w[np.abs(w.imag) <= 1e-12 * np.abs(w)]
    return float(np.min(w.real)) if w.size else math.inf


# ========================================================================= continuum
def effective_base_tension(deployment: Deployment, time_s) -> np.ndarray:
    """Effective base tension ``P(0, t) - rhoA v^2`` [N] at times ``time_s`` [s].

    ``P(0, t) = F - m a - rhoA (g + a) L`` (the vertical balance); the continuum loses
    positive definiteness exactly when this reaches zero.
    """
    s = deployment.system
    return _effective_base_tension_nondim(deployment, s.time_to_nondim(
        np.asarray(time_s, dtype=float)))


def _effective_base_tension_nondim(deployment: Deployment, t) -> np.ndarray:
    s = deployment.system
    t = deployment.check_times_nondim(t)
    ell, vt, at = deployment.state_nondim(t)
    # nondimensional: 1 - mt at - l (1/Ft + at) - vt^2, times F
    return s.net_lift * (1.0 - s.mt * at - ell * (1.0 / s.Ft + at) - vt**2)


def continuum_critical_time(deployment: Deployment) -> CriticalTime:
    """First instant the effective base tension vanishes (continuum divergence).

    On each polynomial piece of the profile the nondimensional effective base tension
    ``1 - mt at - l (1/Ft + at) - vt^2`` is itself a polynomial in time; its first
    root is found exactly (polynomial roots, polished by Brent's method).
    """
    if not isinstance(deployment, Deployment):
        raise InputError(f"continuum_critical_time: needs a Deployment, got "
                         f"{type(deployment).__name__}")
    s = deployment.system
    pp = deployment.ppoly
    t0, t1 = deployment.horizon_nondim
    if _effective_base_tension_nondim(deployment, t0) <= 0:
        return _result(deployment, t0, DIVERGENCE, "continuum", None,
                       " (effective base tension not positive at the start)")
    for i in range(pp.x.size - 1):
        a, b = pp.x[i], pp.x[i + 1]
        p = np.poly1d(pp.c[:, i])
        dp, ddp = p.deriv(), p.deriv(2)
        g = (np.poly1d([1.0]) - s.mt * ddp - p * (np.poly1d([1.0 / s.Ft]) + ddp) - dp * dp)
        r = np.roots(g.coeffs) if g.order > 0 else np.array([])
        r = np.sort(r[(np.abs(r.imag) <= 1e-9 * (1 + np.abs(r.real)))].real)
        r = r[(r >= -1e-12 * (b - a)) & (r <= (b - a) * (1 + 1e-12))]
        for x in r:
            lo, hi = max(0.0, x - 1e-6 * (b - a)), min(b - a, x + 1e-6 * (b - a))
            if g(lo) > 0 and g(hi) <= 0:
                x = brentq(g, lo, hi, xtol=1e-14 * max(1.0, abs(a) + abs(b)))
            if g(min(b - a, x + 1e-9 * (b - a))) <= 0 or x >= (b - a) * (1 - 1e-12):
                t = float(a + x)
                return _result(deployment, t, DIVERGENCE, "continuum", None)
    return _result(deployment, None, "none", "continuum", None,
                   "; the effective base tension stays positive (the continuum criterion "
                   "detects divergence only)")


# The keyword-only options of critical_time, which converged_critical_time passes on.
_CRITICAL_TIME_OPTIONS = frozenset(
    name for name, p in inspect.signature(critical_time).parameters.items()
    if p.kind is inspect.Parameter.KEYWORD_ONLY)


@dataclass(frozen=True)
class ConvergenceStudy:
    """FE critical times on refined uniform meshes and their extrapolation to ``h -> 0``.

    ``elements`` (per mesh), ``time_s`` and ``length_m`` (t* and l* per mesh),
    ``order`` (observed, from the last three meshes), ``extrapolated_s`` (Richardson with
    the observed order), ``continuum_s`` (closed form) and their
    ``relative_difference``; ``h_nondim`` the element sizes and ``t_nondim`` the
    nondimensional t* per mesh.
    """

    elements: tuple[int, ...]
    time_s: np.ndarray
    length_m: np.ndarray
    order: float
    extrapolated_s: float
    continuum_s: float
    relative_difference: float
    h_nondim: np.ndarray
    t_nondim: np.ndarray


def converged_critical_time(
    tether: Tether,
    elements: Sequence[int] = (20, 40, 80),
    **options,
) -> ConvergenceStudy:
    """FE ``t*`` of ``tether`` on uniform meshes refined by a constant ratio, observed
    order, Richardson extrapolation to zero element size, and the continuum value.

    ``options`` are passed to :func:`critical_time` (its keyword-only options: ``k``,
    ``method``, ``samples``, ``rtol``, ``fast_path``); unknown names are refused.
    """
    bad = set(options) - _CRITICAL_TIME_OPTIONS
    if bad:
        raise InputError(f"converged_critical_time: unknown option(s) {sorted(bad)}")
    ns = tuple(int(n) for n in elements)
    if len(ns) < 3 or any(b <= a for a, b in zip(ns, ns[1:], strict=False)):
        raise InputError("elements: give at least three increasing mesh sizes")
    ratios = [b / a for a, b in zip(ns, ns[1:], strict=False)]
    if max(ratios) - min(ratios) > 1e-12 * max(ratios):
        raise InputError("elements must grow by a constant ratio (e.g. 20, 40, 80)")
    res = [critical_time(tether.with_mesh(n), **options) for n in ns]
    if any(not r.found for r in res):
        raise InputError("converged_critical_time: the deployment stays stable on some mesh")
    t = np.array([r.t_nondim for r in res])
    rr = ratios[0]
    d1, d2 = t[-3] - t[-2], t[-2] - t[-1]
    order = math.log(abs(d1 / d2)) / math.log(rr) if d2 != 0 and d1 / d2 > 0 else math.nan
    p = order if np.isfinite(order) else 1.0
    ext = t[-1] - d2 / (rr**p - 1.0)
    cont = continuum_critical_time(tether.deployment)
    s = tether.system
    rel = abs(ext - cont.t_nondim) / abs(cont.t_nondim) if cont.found else math.nan
    return ConvergenceStudy(ns, s.time_to_si(t), np.array([r.length_m for r in res]),
                            order, float(s.time_to_si(ext)), cont.time_s, rel,
                            1.0 / np.array(ns, dtype=float), t)

