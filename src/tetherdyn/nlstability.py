"""Stability of the deflected (quasi-static) state and the limits of a deployment in wind.

docs/statics.md. At an instant ``t`` the deployment is frozen at
``(L, Ldot, Lddot)``; the base state is the *quasi-static state of the deployment*, the
equilibrium family followed along ``L(t)``: positions ``q0`` solving the nonlinear
residual of :class:`~tetherdyn.nonlinear.NonlinearTether` with the family's velocity
``v0 = r_t`` and acceleration ``a0 = r_tt`` (self-similar ``v0 = Ldot q0 / L``,
``a0 = Lddot q0 / L``, exact in zero wind, or ``family="refined"``: ``r_t`` and
``r_tt`` from central differences of the family at ``t +- dt``, one pass). The semi-
discrete equations are linearised about it, ``dq`` the perturbation of the free nodes
(3 components per node, interleaved)::

    (lam^2 M + lam (G + C_aero) + K_tan) dq = 0

with ``M = dR/da`` (string mass, the aerostat's mass with gas and added mass),
``G + C_aero = dR/dv`` (transport ``2 rhoA Ldot Tr``, Kelvin-Voigt damping, the velocity
derivatives of the tether and aerostat drag) and ``K_tan = dR/dq`` at fixed ``v``
(elastic + geometric + transport/centrifugal + aerodynamic): exactly the matrices of
:meth:`NonlinearTether.tangent` at ``(q0, v0, a0)``. In zero wind with ``EA -> inf``,
drag and added mass off and the same lumping, each lateral block is the linear model's
``M, G, K`` (the geometric term is ``T / (L (1 + T/EA))``), so the divergence length is
:func:`tetherdyn.exact.fe_divergence_length`.

Eigenvalues (:func:`block_qep_eigenpairs`): shift-invert about a real shift ``sigma``
just left of zero, ``nu = 1 / (lam - sigma)``, on the linearised pencil
``A z = lam B z`` (``A = [[0, I], [-K, -G]]``, ``B = diag(I, M)``). Up to
:data:`DENSE_MAX_UNKNOWNS` unknowns the operator ``(A - sigma B)^-1 B`` is formed
densely from ``Q(sigma)^-1`` and all its eigenvalues are computed (``scipy.linalg.eig``);
above, ARPACK (``scipy.sparse.linalg.eigs``) with one banded LU of
``Q(sigma) = sigma^2 M + sigma G + K`` (LAPACK ``gbtrf``, ``kl = ku = 5``) and a
``gbtrs`` per Arnoldi step: :func:`tetherdyn.qep.shift_invert_eigenpairs`, given the
block-banded factorisation and product. The
inverted form keeps the lowest modes accurate to round-off relative to *their own*
size even when the axial modes are ``sqrt(EA / T)`` times faster (a plain companion
matrix would not). Modes are represented with ``Im lam >= 0``, sorted by modulus
(:func:`tetherdyn.qep.mode_representatives`), with the error estimate of
:func:`tetherdyn.qep.residual_error`; classification as
:func:`tetherdyn.stability.classify` with ``RTOL``.

Divergence is also tracked by ``g = `` the smallest real eigenvalue of ``K_tan``
(``Q(0) = K_tan``: a real eigenvalue of the QEP crosses zero exactly when ``K_tan``
becomes singular), from the largest eigenvalues of ``K_tan^-1`` (banded LU), which keeps
the small lateral eigenvalues accurate beside the axial ``EA / ell``.

Limits along a deployment (:func:`deployment_limits`), each a function of the base state
that is positive while safe:

* ``touchdown``: the vertical component ``V_b`` of the tether's own pull at the winch
  (winch reaction, momentum flux of the entering material removed; section 4);
* ``effective_winch_tension``: ``T_b - rhoA v^2 (1 + eps_b)^2`` (the continuum
  divergence criterion; in zero wind its root is
  ``(F - m a - rhoA v^2) / (rhoA (g + a))``);
* ``eigenvalue``: ``max(Re lam - rtol |lam|)`` over the ``k`` lowest modes and ``g``
  (divergence or flutter, the kind is reported);
* ``working_load``: the tether's working load minus the largest tension (element
  tensions and the winch tension);
* ``elevation_angle``: the aerostat's elevation seen from the winch
  (``atan(z / horizontal distance)``, or the tether's elevation at the winch with
  ``elevation="winch"``) minus a stated minimum;
* ``no_state``: where the quasi-static state cannot be found (Newton fails, or an element
  is slack), located by bisection.

Each is sampled on a grid of instants (plus the profile's breakpoints), its first sign
change bracketed and located by :func:`scipy.optimize.brentq`, as
:func:`tetherdyn.stability.critical_time` does. The verdict is the *first limit met*,
with every limit's own time and length. Everything in SI, time in seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
from scipy.linalg import solve_banded
from scipy.optimize import brentq
from scipy.sparse.linalg import LinearOperator, eigs

from .errors import InputError
from .fem import Matrices
from .nonlinear import KL, KU, NonlinearTether, banded_to_dense
from .nonlinear import banded_lu_factor as _gbtrf
from .nonlinear import banded_lu_solve as _gbtrs
from .qep import (
    RTOL,
    check_method,
    mode_representatives,
    residual_error,
    shift_invert_eigenpairs,
)
from .stability import DIVERGENCE, FLUTTER, STABLE, classify, first_crossing
from .threads import single_blas

__all__ = [
    "DENSE_MAX_UNKNOWNS",
    "LIMITS",
    "BaseState",
    "FrozenStability",
    "LimitHit",
    "DeploymentVerdict",
    "NonlinearEigenHistory",
    "band_matvec",
    "block_qep_eigenpairs",
    "stiffness_min_real_eig",
    "base_state",
    "frozen_stability",
    "eigenvalue_history",
    "deployment_limits",
]

DENSE_MAX_UNKNOWNS = 300
"""Largest number of unknowns (3 per free node) solved densely by ``method="auto"``."""

LIMITS = ("touchdown", "effective_winch_tension", "eigenvalue", "working_load",
          "elevation_angle", "no_state")
"""Names of the limits of a deployment, in the order they are reported."""

FAMILIES = ("self-similar", "refined")


# ======================================================================= linear algebra
def band_matvec(ab: np.ndarray, x: np.ndarray, kl: int = KL, ku: int = KU) -> np.ndarray:
    """``A x`` for ``A`` in LAPACK banded storage ``ab`` (kl + ku + 1, N); ``x`` (N,) or
    (N, m)."""
    N = ab.shape[1]
    x = np.asarray(x)
    y = np.zeros(x.shape, dtype=np.result_type(ab, x))
    for r in range(kl + ku + 1):
        off = r - ku                     # row i = j + off
        j0, j1 = max(0, -off), min(N, N - off)
        if j1 <= j0:
            continue
        coef = ab[r, j0:j1]
        y[j0 + off:j1 + off] += (coef[:, None] * x[j0:j1]) if x.ndim == 2 else coef * x[j0:j1]
    return y


def _frequency_scale(M: np.ndarray, K: np.ndarray) -> float:
    """A positive frequency scale: the smallest ``sqrt(|K_ii| / M_ii)`` (a lateral one)."""
    d_m, d_k = M[KU], np.abs(K[KU])
    ok = (d_m > 0) & (d_k > 0)
    if not np.any(ok):
        return 1.0
    s = float(np.sqrt(np.min(d_k[ok] / d_m[ok])))
    return s if math.isfinite(s) and s > 0 else 1.0


def _dense_shift_invert(M, G, K, sigma: float):
    """All eigenpairs via the dense ``(A - sigma B)^-1 B``; returns (lam, X)."""
    N = M.shape[1]
    Q = banded_to_dense(sigma * sigma * M + sigma * G + K)
    GsM = banded_to_dense(G + sigma * M)
    Md = banded_to_dense(M)
    with single_blas():
        fac = sla.lu_factor(Q, check_finite=False)
        if np.any(np.diag(fac[0]) == 0.0):
            raise np.linalg.LinAlgError("singular shifted matrix")
        X1 = -sla.lu_solve(fac, GsM, check_finite=False)      # x1 from u1
        X2 = -sla.lu_solve(fac, Md, check_finite=False)       # x1 from u2
        T = np.empty((2 * N, 2 * N))
        T[:N, :N] = X1
        T[:N, N:] = X2
        T[N:, :N] = np.eye(N) + sigma * X1
        T[N:, N:] = sigma * X2
        nu, Z = sla.eig(T, check_finite=False)
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = sigma + 1.0 / nu
    return lam, Z[:N]


def _banded_lu(Q: np.ndarray):
    """``b -> Q^-1 b`` from one banded LU (``gbtrf``) of the block-banded ``Q``."""
    fac = _gbtrf(Q)
    return lambda b: _gbtrs(fac, b)


def block_qep_eigenpairs(M: np.ndarray, G: np.ndarray, K: np.ndarray, k: int = 6, *,
                         method: str = "auto", sigma: float | None = None, extra: int = 2):
    """Lowest eigenvalues of ``lam^2 M + lam G + K`` for block-banded ``M, G, K``.

    ``M, G, K`` in LAPACK banded storage ``(11, N)`` (``kl = ku = 5``, the layout of
    :meth:`NonlinearTether.tangent`). Returns ``(lam, X)``: up to ``k + extra`` mode
    representatives (``Im lam >= 0``, sorted by modulus) and unit eigenvectors (N, m).
    ``method``: ``"dense"`` (all eigenvalues of the dense shift-inverted pencil),
    ``"sparse"`` (ARPACK, banded LU) or ``"auto"`` (dense up to
    :data:`DENSE_MAX_UNKNOWNS` unknowns). ``sigma``: the real shift (default
    ``-1e-4`` times a lateral frequency scale). Units those of the matrices (SI: 1/s).
    """
    N = M.shape[1]
    if not isinstance(k, int | np.integer) or not 1 <= k <= N:
        raise InputError(f"k must be an integer in 1..{N}, got {k!r}")
    method = check_method(method)
    m = min(k + extra, N)
    if method == "auto":
        method = "dense" if N <= DENSE_MAX_UNKNOWNS else "sparse"
    if sigma is None:
        sigma = -1e-4 * _frequency_scale(M, K)
    nev = min(2 * N - 2, 2 * m + 2)
    if method == "sparse" and nev >= 2 * N - 2:
        method = "dense"
    for _ in range(6):
        try:
            if method == "dense":
                lam, X = _dense_shift_invert(M, G, K, sigma)
            else:
                lam, X = shift_invert_eigenpairs(M, G, K, nev, sigma, factor=_banded_lu,
                                                 matvec=band_matvec)
        except np.linalg.LinAlgError:
            sigma *= 1.37
            continue
        lam, X = mode_representatives(lam, X)
        if method == "dense" or lam.size >= k:
            return lam[:m], X[:, :m]
        nev = min(2 * N - 2, 2 * nev)
    raise np.linalg.LinAlgError("block QEP: no usable shift")  # pragma: no cover


def stiffness_min_real_eig(K: np.ndarray, nev: int = 8) -> float:
    """Smallest real eigenvalue of the banded ``K_tan`` (``inf`` if it has none found).

    From the eigenvalues of ``K^-1`` of largest modulus (dense ``K^-1`` from its LU up
    to :data:`DENSE_MAX_UNKNOWNS` unknowns, else ARPACK with the banded LU), so that the
    small (lateral) eigenvalues keep their relative accuracy beside the axial ones.
    A singular ``K`` gives 0.
    """
    N = K.shape[1]
    try:
        fac = _gbtrf(K)
    except np.linalg.LinAlgError:
        return 0.0
    if N <= DENSE_MAX_UNKNOWNS:
        Kinv = _gbtrs(fac, np.eye(N))
        with single_blas():
            mu = sla.eigvals(Kinv, check_finite=False)
    else:
        op = LinearOperator((N, N), matvec=lambda u: _gbtrs(fac, np.asarray(u).ravel()),
                            dtype=float)
        mu = eigs(op, k=min(nev, N - 2), which="LM", return_eigenvectors=False,
                  v0=np.random.default_rng(0).standard_normal(N))
    real = np.abs(mu.imag) <= 1e-9 * np.abs(mu)
    mu = mu.real[real & (mu.real != 0.0)]
    if mu.size == 0:
        return math.inf
    return float(np.min(1.0 / mu))


# ============================================================================ base state
@dataclass(frozen=True, eq=False)
class BaseState:
    """The quasi-static state of a deployment frozen at one instant (SI).

    ``position_m``, ``velocity_m_s``, ``acceleration_m_s2`` (n, 3) of the free nodes (last
    = aerostat); ``matrices`` the tangent ``M, G + C_aero, K_tan`` (banded (11, 3n));
    ``diagnostics`` the model's :class:`~tetherdyn.nonlinear.Diagnostics`. Derived:
    ``winch_tension_n`` ``T_b``, ``effective_winch_tension_n``
    ``T_b - rhoA v^2 (1 + eps_b)^2``, ``vertical_winch_n`` ``V_b``, ``max_tension_n``,
    ``winch_elevation_deg`` (tether above horizontal at the winch),
    ``aerostat_elevation_deg`` (aerostat seen from the winch), ``altitude_m``,
    ``blow_by_m``.
    """

    time_s: float
    length_m: float
    rate_m_s: float
    acceleration_m_s2: float
    position_m: np.ndarray
    velocity_m_s: np.ndarray
    acceleration_nodes_m_s2: np.ndarray
    matrices: Matrices
    diagnostics: object
    effective_winch_tension_n: float
    family: str

    @property
    def winch_tension_n(self) -> float:
        return float(self.diagnostics.winch_tension_n)

    @property
    def vertical_winch_n(self) -> float:
        return float(self.diagnostics.vertical_winch_n)

    @property
    def max_tension_n(self) -> float:
        return float(max(np.max(self.diagnostics.tension_n), self.winch_tension_n))

    @property
    def winch_elevation_deg(self) -> float:
        return 90.0 - float(self.diagnostics.winch_angle_deg)

    @property
    def altitude_m(self) -> float:
        return float(self.position_m[-1, 2])

    @property
    def blow_by_m(self) -> float:
        return float(np.hypot(*self.position_m[-1, :2]))

    @property
    def aerostat_elevation_deg(self) -> float:
        return math.degrees(math.atan2(self.altitude_m, self.blow_by_m))


def _newton(model: NonlinearTether, t: float, q, xtol: float, motion=None,
            max_iter: int = 30):
    """Newton on the residual at ``t``: the self-similar family (``v = Ldot q / L``,
    ``a = Lddot q / L``, their dependence on ``q`` in the Jacobian) or, with
    ``motion = (v, a)``, fixed nodal velocities and accelerations. Stops one iteration
    after the step falls below ``xtol L`` (a polish: with a stiff tether a position
    error of ``xtol L`` would still be ``EA xtol`` in tension)."""
    L, Ld, Ldd = model.state_si(t)
    cg, cm = (Ld / L, Ldd / L) if motion is None else (0.0, 0.0)
    q = np.array(q, dtype=float, copy=True)
    polish = False
    for _ in range(max_iter):
        v, a = (cg * q, cm * q) if motion is None else motion
        R, J, _ = model.residual_and_jacobian(t, q, v, a, cm, cg, 1.0)
        dq = solve_banded((KL, KU), J, -R.ravel(), check_finite=False).reshape(-1, 3)
        if not np.all(np.isfinite(dq)):
            break
        q = q + dq
        if polish:
            return q
        polish = float(np.max(np.abs(dq))) <= xtol * L
    raise InputError(f"quasi-static state at t = {t:g} s: Newton did not converge")


def _self_similar(model: NonlinearTether, t: float, guess, xtol: float):
    """Self-similar quasi-static positions at ``t``: Newton from ``guess`` (no fallback),
    or from :meth:`NonlinearTether.quasi_static_state` (the statics) without one."""
    if guess is None:
        guess = model.quasi_static_state(t, xtol=xtol)[0]
    return _check_taut(model, t, _newton(model, t, guess, xtol))


def _check_taut(model: NonlinearTether, t: float, q: np.ndarray) -> np.ndarray:
    """Refuse a state with a slack element (not a taut quasi-static tether)."""
    r = np.vstack([np.zeros(3), q])
    stretch = np.linalg.norm(np.diff(r, axis=0), axis=1) / (model.state_si(t)[0]
                                                            * model.mesh.h)
    if np.any(stretch <= 1.0):
        raise InputError(f"quasi-static state at t = {t:g} s has a slack element")
    return q


def base_state(model: NonlinearTether, t: float, *, guess=None, family: str = "refined",
               dt_s: float | None = None, xtol: float = 1e-12) -> BaseState:
    """The quasi-static state at ``t`` [s] and the tangent matrices of the verdict.

    ``guess``: positions (n, 3) (e.g. a neighbouring instant's, rescaled) for Newton;
    otherwise :meth:`NonlinearTether.quasi_static_state` starts from the statics.
    ``family``: ``"self-similar"`` (``r_t = Ldot q / L``, ``r_tt = Lddot q / L``, exact
    in zero wind, and used there) or ``"refined"`` (``r_t``, ``r_tt`` from central
    differences of the self-similar family at ``t +- dt_s``, default
    ``dt_s = 1e-3 L / |Ldot|``, one-sided at the ends of the horizon or where the
    family ends just ahead; then the positions at ``t`` re-solved with them).

    Why ``"refined"`` is the default in wind (the ascent of
    ``benchmarks/bench_nonlinear.py``: Table 1, 1 m -> 9 km at 1.2 m/s, representative
    wind, ISA, 50 elements, against a dynamic run at rtol = 1e-7): at t = 7000 s
    (L = 8365 m) the run has the aerostat at x = 4199.7 m, z = 6975.3 m; the refined
    state at (4201.2, 6974.9) m, 1.6 m away; the self-similar one at (4345.8, 6859.9) m,
    146 m downwind and 115 m low (136 m and 127 m at L = 8846 m). The self-similar family
    moves every node along its ray from the winch (``r_t = Ldot r / L``), but in wind the
    shape changes with ``L`` (the blow-by grows faster than the length), so the
    aerostat's velocity, hence its drag, and the tether's material velocity are wrong;
    only ``dR/dL Ldot`` carries that. This is the whole 130 m gap between the run and
    the quasi-static state at 9 km: with the family derivative the state follows the
    run to 2 m through the cruise, and no term of the residual is missing. What remains
    is dynamics: after the 60 s ramp to a stop at 9000 m the run is 65 m downwind and
    32 m below the static equilibrium and still swinging back (a slow mode, not a
    quasi-static lag).
    """
    if not isinstance(model, NonlinearTether):
        raise InputError("base_state: the model must be a NonlinearTether")
    if family not in FAMILIES:
        raise InputError(f"family must be one of {FAMILIES}, got {family!r}")
    t = float(t)
    L, Ld, Ldd = model.state_si(t)
    q = _self_similar(model, t, guess, xtol)
    if family == "self-similar" or Ld == 0.0 or model.problem.wind is None:
        v, a = (Ld / L) * q, (Ldd / L) * q
    else:
        t0, t1 = model.horizon_s
        dt = 1e-3 * L / abs(Ld) if dt_s is None else float(dt_s)
        dt = min(dt, 0.25 * (t1 - t0))

        def solve(ti):
            return _self_similar(model, ti, q * (model.state_si(ti)[0] / L), xtol)

        # central differences; one-sided (three points) at the ends of the horizon or
        # where the family ends just ahead (a state lost beyond the next instant)
        stencils = [(t - dt, t, t + dt), (t - 2 * dt, t - dt, t), (t, t + dt, t + 2 * dt)]
        for tm, tc, tp in stencils:
            if tm < t0 or tp > t1:
                continue
            try:
                qm, qc, qp = (q if ti == t else solve(ti) for ti in (tm, tc, tp))
                break
            except (InputError, np.linalg.LinAlgError, ValueError):
                continue
        else:
            raise InputError(f"family derivative at t = {t:g} s: no neighbouring states")
        v = (qp - qm) / (2 * dt) + (t - tc) * (qp - 2 * qc + qm) / (dt * dt)
        a = (qp - 2 * qc + qm) / (dt * dt)
        q = _check_taut(model, t, _newton(model, t, q, xtol, motion=(v, a)))
    mats = model.tangent(t, q, v, a)
    diag = model.diagnostics(t, q, v, a)
    rho_a = model.problem.tether.mass_per_length_kg_m
    Tb = float(diag.winch_tension_n)
    teff = Tb - rho_a * Ld * Ld * (1.0 + Tb / model.axial_stiffness_n) ** 2
    return BaseState(t, L, Ld, Ldd, q, v, a, mats, diag, float(teff), family)


# ===================================================================== frozen stability
@dataclass(frozen=True, eq=False)
class FrozenStability:
    """Eigenvalues of the deflected state at one instant (SI).

    ``eigenvalue_1_s`` (m,) mode representatives (``Im >= 0``, by modulus) [1/s],
    ``vectors`` (3n, m) interleaved, ``error`` residual-based error estimates,
    ``stiffness_min_eig_n_m`` the smallest real eigenvalue of ``K_tan`` [N/m],
    ``classification`` stable / divergence / flutter, ``state`` the base state.
    """

    state: BaseState
    eigenvalue_1_s: np.ndarray
    vectors: np.ndarray
    error: np.ndarray
    stiffness_min_eig_n_m: float
    classification: str
    rtol: float = RTOL

    @property
    def margin(self) -> float:
        """``max(Re lam - rtol |lam|)`` [1/s]: positive iff a mode grows."""
        lam = self.eigenvalue_1_s
        return float(np.max(lam.real - self.rtol * np.abs(lam)))


def _stability_of(state: BaseState, k: int, method: str, rtol: float) -> FrozenStability:
    M, G, K = state.matrices
    lam, X = block_qep_eigenpairs(M, G, K, k, method=method)
    err = residual_error(M, G, K, lam, X, matvec=band_matvec)
    g = stiffness_min_real_eig(K)
    kind = classify(lam[:k], rtol=rtol)
    if g <= 0.0 and kind == STABLE:
        kind = DIVERGENCE
    return FrozenStability(state, lam[:k], X[:, :k], err[:k], g, kind, rtol)


def frozen_stability(model: NonlinearTether, t: float, k: int = 6, *, method: str = "auto",
                     rtol: float = RTOL, family: str = "refined", guess=None
                     ) -> FrozenStability:
    """Base state at ``t`` [s], its ``k`` lowest eigenvalues and the classification."""
    return _stability_of(base_state(model, t, guess=guess, family=family), k, method, rtol)


@dataclass(frozen=True, eq=False)
class NonlinearEigenHistory:
    """Eigenvalues of the deflected state along a deployment (:func:`eigenvalue_history`).

    SI: ``time_s`` (nt,), ``length_m``, ``rate_m_s``, ``eigenvalue_1_s`` (nt, k) sorted by
    modulus at each instant (no tracking), ``stiffness_min_eig_n_m`` (nt,),
    ``classification`` (nt,), ``altitude_m``, ``blow_by_m``, ``winch_tension_n``,
    ``effective_winch_tension_n``.
    """

    time_s: np.ndarray
    length_m: np.ndarray
    rate_m_s: np.ndarray
    eigenvalue_1_s: np.ndarray
    error: np.ndarray
    stiffness_min_eig_n_m: np.ndarray
    classification: np.ndarray
    altitude_m: np.ndarray
    blow_by_m: np.ndarray
    winch_tension_n: np.ndarray
    effective_winch_tension_n: np.ndarray
    attrs: dict = field(default_factory=dict)

    def to_dataset(self, *, scenario_text: str | None = None):
        """An :class:`xarray.Dataset` (CF-1.10) on ``time`` and ``mode``; ``scenario_text``
        (the scenario file's text) kept as an attribute."""
        import xarray as xr  # noqa: PLC0415 - heavy, loaded when used

        from .results import cf_attrs, netcdf_attrs, time_coords  # noqa: PLC0415

        tm = ("time", "mode")
        k = self.eigenvalue_1_s.shape[1]
        lam = self.eigenvalue_1_s

        def v(dims, data, units, name):
            return (dims, np.asarray(data), {"units": units, "long_name": name})

        ds = xr.Dataset(
            {"length_m": v("time", self.length_m, "m", "unstretched tether length"),
             "rate_m_s": v("time", self.rate_m_s, "m/s", "pay-out rate"),
             "growth_rate": v(tm, lam.real, "s-1", "growth rate Re lambda"),
             "angular_frequency": v(tm, lam.imag, "rad/s", "angular frequency Im lambda"),
             "error": v(tm, self.error, "s-1", "residual-based eigenvalue error estimate"),
             "stiffness_min_eig": v("time", self.stiffness_min_eig_n_m, "N/m",
                                    "smallest real eigenvalue of K_tan"),
             "classification": ("time", self.classification.astype(str),
                                {"units": "1", "long_name": "stable, divergence or "
                                 "flutter"}),
             "altitude_m": v("time", self.altitude_m, "m", "aerostat altitude"),
             "blow_by_m": v("time", self.blow_by_m, "m", "aerostat horizontal offset"),
             "winch_tension_n": v("time", self.winch_tension_n, "N", "winch tension T_b"),
             "effective_winch_tension_n": v("time", self.effective_winch_tension_n, "N",
                                            "T_b - rhoA v^2 (1 + eps_b)^2")},
            coords={**time_coords(self.time_s),
                    "mode": ("mode", np.arange(1, k + 1), {"units": "1",
                                                           "long_name": "mode number"})})
        ds.attrs = {**cf_attrs("tetherdyn eigenvalues of the deflected state",
                               created_by="tetherdyn.nlstability.NonlinearEigenHistory",
                               scenario_text=scenario_text),
                    **netcdf_attrs(self.attrs)}
        return ds


def eigenvalue_history(model: NonlinearTether, times_s, k: int = 6, *, method: str = "auto",
                       rtol: float = RTOL, family: str = "refined"
                       ) -> NonlinearEigenHistory:
    """Eigenvalues of the deflected state at increasing instants ``times_s`` [s]."""
    t = np.atleast_1d(np.asarray(times_s, dtype=float))
    if t.ndim != 1 or t.size == 0 or np.any(np.diff(t) < 0):
        raise InputError("times_s must be a non-empty increasing 1-D array [s]")
    out = []
    guess = None
    for ti in t:
        fs = frozen_stability(model, float(ti), k, method=method, rtol=rtol, family=family,
                              guess=guess)
        guess = fs.state.position_m * (model.state_si(float(ti))[0] / fs.state.length_m)
        out.append(fs)
    st = [f.state for f in out]
    return NonlinearEigenHistory(
        time_s=t, length_m=np.array([s.length_m for s in st]),
        rate_m_s=np.array([s.rate_m_s for s in st]),
        eigenvalue_1_s=np.array([f.eigenvalue_1_s for f in out]),
        error=np.array([f.error for f in out]),
        stiffness_min_eig_n_m=np.array([f.stiffness_min_eig_n_m for f in out]),
        classification=np.array([f.classification for f in out]),
        altitude_m=np.array([s.altitude_m for s in st]),
        blow_by_m=np.array([s.blow_by_m for s in st]),
        winch_tension_n=np.array([s.winch_tension_n for s in st]),
        effective_winch_tension_n=np.array([s.effective_winch_tension_n for s in st]),
        attrs={**model.as_attrs(), "k": k, "rtol": rtol, "family": family,
               "matrices": "(lam^2 M + lam (G + C_aero) + K_tan) dq = 0, "
                           "NonlinearTether.tangent at the quasi-static state"})


# ====================================================================== deployment limits
@dataclass(frozen=True)
class LimitHit:
    """One limit along a deployment: where it is first met (``nan`` if never).

    ``kind`` is the limit's name, or for ``eigenvalue`` ``"divergence"`` / ``"flutter"``.
    ``at_start``: already met at the first instant.
    """

    name: str
    time_s: float
    length_m: float
    kind: str
    at_start: bool = False

    @property
    def met(self) -> bool:
        return math.isfinite(self.time_s)


@dataclass(frozen=True, eq=False)
class DeploymentVerdict:
    """The first limit met along a deployment (:func:`deployment_limits`), SI.

    ``limit`` its name (one of :data:`LIMITS`, or ``"none"``), ``kind`` (for an
    eigenvalue crossing ``"divergence"`` or ``"flutter"``), ``time_s``, ``length_m``,
    ``rate_m_s``, ``altitude_m`` and ``blow_by_m`` there (``nan`` when none is met);
    ``limits`` every limit's own :class:`LimitHit`; ``message`` one line.
    """

    limit: str
    kind: str
    time_s: float
    length_m: float
    rate_m_s: float
    altitude_m: float
    blow_by_m: float
    limits: dict
    message: str
    attrs: dict = field(default_factory=dict)

    @property
    def found(self) -> bool:
        return self.limit != "none"

    def to_dataset(self, *, scenario_text: str | None = None):
        """An :class:`xarray.Dataset` on ``limit`` (each limit's time and length) with
        the verdict in scalar variables and attributes; ``scenario_text`` (the scenario
        file's text) kept as an attribute."""
        import xarray as xr  # noqa: PLC0415

        from .results import cf_attrs, netcdf_attrs  # noqa: PLC0415

        names = list(self.limits)
        hits = [self.limits[n] for n in names]
        ds = xr.Dataset(
            {"limit_time": ("limit", np.array([h.time_s for h in hits]),
                            {"units": "s", "long_name": "time the limit is first met "
                             "(NaN: never)"}),
             "limit_length": ("limit", np.array([h.length_m for h in hits]),
                              {"units": "m", "long_name": "tether length where the limit "
                               "is first met"}),
             "limit_kind": ("limit", np.array([h.kind for h in hits], dtype=str),
                            {"units": "1", "long_name": "kind of limit"}),
             "time": ((), self.time_s, {"units": "s", "long_name": "first limit: time"}),
             "length": ((), self.length_m, {"units": "m",
                                            "long_name": "first limit: tether length"}),
             "altitude": ((), self.altitude_m, {"units": "m",
                                                "long_name": "first limit: altitude"}),
             "blow_by": ((), self.blow_by_m, {"units": "m",
                                              "long_name": "first limit: blow-by"}),
             "rate": ((), self.rate_m_s, {"units": "m/s",
                                          "long_name": "first limit: pay-out rate"})},
            coords={"limit": ("limit", np.array(names, dtype=str))})
        ds.attrs = {**cf_attrs("tetherdyn deployment limits of the deflected state",
                               created_by="tetherdyn.nlstability.DeploymentVerdict",
                               scenario_text=scenario_text),
                    **netcdf_attrs({**self.attrs, "first_limit": self.limit,
                                    "first_limit_kind": self.kind,
                                    "message": self.message})}
        return ds


class _States:
    """Base states and eigenvalues cached by time, each Newton started from the nearest."""

    def __init__(self, model, k, method, rtol, family):
        self.model, self.k, self.method, self.rtol, self.family = model, k, method, rtol, family
        self.states: dict[float, BaseState | None] = {}
        self.stab: dict[float, FrozenStability] = {}

    def state(self, t: float) -> BaseState | None:
        if t in self.states:
            return self.states[t]
        good = [s for s in self.states.values() if s is not None]
        guess = None
        if good:
            near = min(good, key=lambda s: abs(s.time_s - t))
            guess = near.position_m * (self.model.state_si(t)[0] / near.length_m)
        try:
            s = base_state(self.model, t, guess=guess, family=self.family)
        except (InputError, np.linalg.LinAlgError, ValueError, FloatingPointError):
            s = None
        self.states[t] = s
        return s

    def stability(self, t: float) -> FrozenStability:
        if t not in self.stab:
            self.stab[t] = _stability_of(self.state(t), self.k, self.method, self.rtol)
        return self.stab[t]


def deployment_limits(model: NonlinearTether, *, k: int = 6, samples: int = 48,
                      method: str = "auto", rtol: float = RTOL,
                      family: str = "refined", working_load_n: float | None = None,
                      min_elevation_deg: float | None = None, elevation: str = "aerostat",
                      eigen: bool = True) -> DeploymentVerdict:
    """The first limit met along ``model``'s deployment, and where each limit is met.

    Limits (module docstring): touchdown, effective winch tension, an eigenvalue
    crossing of ``(lam^2 M + lam (G + C_aero) + K_tan) dq = 0`` (divergence or flutter,
    over the ``k`` lowest modes and the smallest real eigenvalue of ``K_tan``), the
    working load (``working_load_n``, default the tether's ``working_load_n``; skipped
    when neither is set), the elevation angle under ``min_elevation_deg`` (skipped when
    None; ``elevation="aerostat"`` the aerostat seen from the winch, ``"winch"`` the
    tether at the winch), and the loss of the quasi-static state. ``samples`` instants
    (plus the profile's breakpoints) bracket each first crossing, located by ``brentq``
    (``xtol`` 1e-13 of the time). ``eigen=False`` skips the eigenvalues (the static
    limits only).
    """
    if not isinstance(model, NonlinearTether):
        raise InputError("deployment_limits: the model must be a NonlinearTether")
    if not isinstance(samples, int | np.integer) or samples < 2:
        raise InputError(f"samples must be an integer >= 2, got {samples!r}")
    if elevation not in ("aerostat", "winch"):
        raise InputError("elevation must be 'aerostat' or 'winch'")
    wl = model.problem.tether.working_load_n if working_load_n is None else working_load_n
    cache = _States(model, k, method, rtol, family)
    dep = model.deployment
    t0, t1 = model.horizon_s
    bp = np.asarray(dep.system.time_to_si(dep.ppoly.x), dtype=float)
    grid = np.union1d(np.linspace(t0, t1, samples), bp)
    grid = grid[(grid >= t0) & (grid <= t1)]

    def elev(s):
        return s.aerostat_elevation_deg if elevation == "aerostat" else s.winch_elevation_deg

    funcs = {"touchdown": lambda s: s.vertical_winch_n,
             "effective_winch_tension": lambda s: s.effective_winch_tension_n}
    if wl is not None:
        funcs["working_load"] = lambda s: float(wl) - s.max_tension_n
    if min_elevation_deg is not None:
        funcs["elevation_angle"] = lambda s: elev(s) - float(min_elevation_deg)

    # walk the grid in order (continuation); stop at the first instant without a state
    last_good = None
    fail_t = None
    for t in grid:
        if cache.state(float(t)) is None:
            fail_t = float(t)
            break
        last_good = float(t)
    if last_good is None:
        raise InputError(f"no quasi-static state at the start of the deployment (t = {t0:g} s)")
    no_state = LimitHit("no_state", math.nan, math.nan, "no_state")
    if fail_t is not None:  # locate the loss of the state; keep the last good instant
        a, b = last_good, fail_t
        for _ in range(40):
            if b - a <= 1e-9 * max(1.0, abs(b)):
                break
            mid = 0.5 * (a + b)
            if cache.state(mid) is None:
                b = mid
            else:
                a = mid
        no_state = LimitHit("no_state", float(b), float(model.state_si(b)[0]), "no_state")
        if a > last_good:
            last_good = a
    good = np.union1d(grid[grid <= last_good], [last_good])

    def L_of(t):
        return float(model.state_si(t)[0])

    xt = 1e-13 * max(1.0, abs(t1))
    eps4 = 4 * np.finfo(float).eps
    hits: dict[str, LimitHit] = {"no_state": no_state}

    def first_root(fun, name):
        def h(t):
            s = cache.state(float(t))
            return -1.0 if s is None else fun(s)
        if h(good[0]) <= 0.0:
            return LimitHit(name, float(good[0]), L_of(good[0]), name, True)
        for a, b in zip(good[:-1], good[1:], strict=True):
            if h(b) <= 0.0:
                r = brentq(h, a, b, xtol=xt, rtol=eps4)
                return LimitHit(name, float(r), L_of(r), name)
        return LimitHit(name, math.nan, math.nan, name)

    for name, fun in funcs.items():
        hits[name] = first_root(fun, name)

    if eigen:
        hits["eigenvalue"] = _eigen_hit(cache, good, xt, L_of)

    ordered = {n: hits[n] for n in LIMITS if n in hits}
    met = [h for h in ordered.values() if h.met]
    attrs = {**model.as_attrs(), "k": k, "samples": int(samples), "rtol": rtol,
             "family": family, "working_load_n": "none" if wl is None else float(wl),
             "min_elevation_deg": "none" if min_elevation_deg is None
             else float(min_elevation_deg), "elevation": elevation,
             "deployment": dep.description,
             "matrices": "(lam^2 M + lam (G + C_aero) + K_tan) dq = 0: M = dR/da, "
                         "G + C_aero = dR/dv, K_tan = dR/dq at the quasi-static state"}
    if not met:
        L1 = L_of(t1)
        return DeploymentVerdict("none", "none", math.nan, math.nan, math.nan, math.nan,
                                 math.nan, ordered,
                                 f"no limit met over the deployment (to t = {t1:.6g} s, "
                                 f"L = {L1:.6g} m)", attrs)
    first = min(met, key=lambda h: (h.time_s, LIMITS.index(h.name)))
    s = cache.state(first.time_s)
    if s is None:   # the no-state limit: report the last state before it
        s = cache.state(last_good)
    rate = float(model.state_si(first.time_s)[1])
    others = ", ".join(f"{h.kind} at {h.length_m:.6g} m" for h in met if h is not first)
    msg = (f"{first.kind.replace('_', ' ')} at t = {first.time_s:.6g} s, L = "
           f"{first.length_m:.6g} m (altitude {s.altitude_m:.6g} m, blow-by "
           f"{s.blow_by_m:.4g} m, rate {rate:.4g} m/s)"
           + (" (met at the start)" if first.at_start else "")
           + (f"; then {others}" if others else ""))
    return DeploymentVerdict(first.name, first.kind, first.time_s, first.length_m, rate,
                             s.altitude_m, s.blow_by_m, ordered, msg, attrs)


def _eigen_hit(cache: _States, good: np.ndarray, xt: float, L_of) -> LimitHit:
    """First eigenvalue crossing (:func:`tetherdyn.stability.first_crossing`, as
    :func:`tetherdyn.stability.critical_time`)."""
    def f(t):
        s = cache.state(float(t))
        return 1.0 if s is None else cache.stability(float(t)).margin

    def g(t):
        s = cache.state(float(t))
        return -1.0 if s is None else cache.stability(float(t)).stiffness_min_eig_n_m

    def kind_at(t):
        return cache.stability(float(t)).classification

    t0 = float(good[0])
    if g(t0) <= 0 or f(t0) > 0:
        return LimitHit("eigenvalue", t0, L_of(t0), kind_at(t0) if f(t0) > 0 else DIVERGENCE,
                        True)
    hit = first_crossing(good, f, g, kind_at, xt)
    if hit is None:
        return LimitHit("eigenvalue", math.nan, math.nan, "eigenvalue")
    r, kind = hit
    if kind == STABLE:  # pragma: no cover - margin crossing without a growing mode
        kind = FLUTTER
    return LimitHit("eigenvalue", float(r), L_of(r), kind)
