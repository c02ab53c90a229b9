"""Nonlinear static equilibrium of the elastic tether in wind, and the steady pay-out state.

Geometry (physics notes, docs/statics.md): winch at the origin, ``z`` up; material
label ``sigma`` = unstretched arclength from the aerostat; mapped coordinate
``zeta = 1 - sigma / L`` (0 at the winch, 1 at the aerostat), the mesh of
:class:`~tetherdyn.fem.Mesh`. Unknown: positions ``r_j`` in R^3 of nodes ``1..n`` (node 0
is the winch).

Finite elements (section 2): linear elements, stretch ``1 + eps = |r_zeta| / L``, tension
``T = EA eps`` (0 when slack). The weak form of ``d/dzeta(T t) + L f = rhoA L A`` tested
with ``N_a`` gives the residual::

    R_a = F_int_a - f_ext_a + I_a,     F_int_a = int N_a' T t dzeta

with ``f_ext`` the weight, the tether drag (3-point Gauss quadrature with the local wind
and density) and, at node ``n``, the aerostat loads (lift ``B(z)``, weight
``(m + m_gas) g``, drag), and ``I`` the transport and acceleration terms of a pay-out
(zero in statics). The Jacobian is block tridiagonal (3x3 blocks); with interleaved
unknowns it is banded with ``kl = ku = 5`` and solved by a banded LU (LAPACK
``gbtrf``/``gbtrs``, ``O(n)``). Newton with a backtracking line search, and continuation
from the vertical state (the wind ramped up) when a direct solve fails.

The winch angle, winch tension and the touchdown test come from the consistent nodal
REACTION at the winch, row 0 of the residual (section 4): with linear elements it equals
the sum of all external loads, so ``V_b`` is exact, whereas the first element's tension
converges at first order only.

Inextensible tether (``EA = inf``): the finite elements use the penalty stiffness
``EA = INEXTENSIBLE_STIFFNESS_FACTOR * (net lift + tether weight)``, a relative stretch of
about 1e-7 (the continuum solver and the closed form use ``EA = inf`` exactly).

Touchdown (section 4): when ``V_b <= 0`` the tether would leave the winch downwards. The
solver then finds the touchdown length ``L_td`` (``V_b(L_td) = 0``, ``brentq`` on ``L``)
and returns the state on a flat frictionless ground: the airborne part is the
equilibrium at ``L_td``, the surplus ``L - L_td`` lies straight on the ground along the
horizontal tension, which it transmits to the winch (winch angle 90 deg).

Steady pay-out (section 4): the quasi-static state is the equilibrium family
``r(zeta, t) = R(zeta; L(t))`` with the transport terms at the instant's ``Ldot = v``
and ``Lddot = a``; ``r_t = v R_L``, ``r_tt = a R_L + v^2 R_LL`` (``R_LL`` neglected),
material velocity ``v (R_L + (1 - zeta) R_zeta / L)``. ``R_L`` defaults to the
self-similar ``R / L`` (exact in zero wind) and may be refined by differences of the
family (:func:`payout_state`). The effective winch tension is
``T_b - rhoA v^2 (1 + eps_b)^2``.

Kernels (``kernels=``): the element loop of the residual and its Jacobian (internal
force, tether drag and its finite-difference blocks) runs compiled
(:func:`tetherdyn.nlkernels.static_tether_forces`, ``"numba"``) or in NumPy
(``"numpy"``); the default is :data:`tetherdyn.integrate.DEFAULT_KERNELS` (the
environment variable ``TETHERDYN_KERNELS``). The compiled path evaluates the wind and
the air density in one vectorised call each, at the quadrature points of the state and
of the four altitude moves its differences need, and the aerostat load at its three
altitudes in one call; the weight and the pay-out inertia are the same code. The two
paths agree to round-off (``tests/test_statics_kernels.py``).

The continuum reference (:func:`solve_continuum`) integrates down from the aerostat with
``solve_ivp`` and finds the aerostat position by a 3-unknown root find.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from . import banded, exact, fem
from .aerodynamics import sphere_drag, tether_drag
from .atmosphere import MIN_ALTITUDE_M, AtmosphereModel, ConstantAtmosphere
from .errors import InputError, require_finite, require_positive
from .limits import check_statics
from .results import cf_attrs, netcdf_attrs
from .system import System
from .tethermodel import Aerostat, HorizontalWind, TetherLine

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "StaticsProblem",
    "Equilibrium",
    "element_geometry",
    "internal_force",
    "element_drag_loads",
    "quadrature_altitudes",
    "blocks_to_banded",
    "solve_equilibrium",
    "solve_continuum",
    "payout_state",
    "touchdown_length",
    "grounded_state",
    "INEXTENSIBLE_STIFFNESS_FACTOR",
]

INEXTENSIBLE_STIFFNESS_FACTOR = 1e7
"""Penalty ``EA`` of an inextensible tether in the finite elements, per newton of load."""

_GS, _GW = fem.GAUSS_POINTS, fem.GAUSS_WEIGHTS   # 3-point Gauss on [0, 1]
_EZ = np.array([0.0, 0.0, 1.0])
_KL = _KU = 5
_NO_ENV = (np.zeros((1, 1, 1, 3)), np.zeros((1, 1, 1)))   # kernel environment without drag


def _kernel_module(kernels: str | None):
    """:mod:`tetherdyn.nlkernels` for the compiled path, None for NumPy
    (:func:`tetherdyn.integrate.compiled_module`)."""
    from .integrate import compiled_module  # noqa: PLC0415 - loaded when used

    return compiled_module(kernels, ".nlkernels")


# =============================================================================== problem
@dataclass(frozen=True)
class StaticsProblem:
    """Tether, aerostat, wind, atmosphere and gravity [m/s^2] of a static problem."""

    tether: TetherLine
    aerostat: Aerostat
    wind: HorizontalWind | None = None
    atmosphere: AtmosphereModel = field(default_factory=ConstantAtmosphere)
    gravity_m_s2: float = 9.81

    def __post_init__(self) -> None:
        object.__setattr__(self, "gravity_m_s2",
                           require_positive("gravity", self.gravity_m_s2, "m/s^2"))
        if self.wind is not None and not isinstance(self.wind, HorizontalWind):
            raise InputError(f"wind must be a HorizontalWind, got {self.wind!r}")

    @classmethod
    def from_system(cls, system: System, *, wind: HorizontalWind | None = None,
                    atmosphere: AtmosphereModel | None = None, **tether_kwargs
                    ) -> StaticsProblem:
        """The paper's system (fixed buoyancy, its air density unless ``atmosphere``)."""
        atm = ConstantAtmosphere(system.air_density) if atmosphere is None else atmosphere
        return cls(TetherLine.from_system(system, **tether_kwargs),
                   Aerostat.from_system(system), wind, atm, system.gravity)

    @property
    def weight_per_length_n_m(self) -> float:
        """Tether weight per unstretched length ``rhoA g`` [N/m]."""
        return self.tether.mass_per_length_kg_m * self.gravity_m_s2

    def with_wind(self, wind: HorizontalWind | None) -> StaticsProblem:
        """The same problem in another wind."""
        return replace(self, wind=wind)

    def wind_velocity(self, altitude_m, scale: float = 1.0) -> np.ndarray:
        """Wind velocity (..., 3) [m/s] times ``scale`` (zero without wind)."""
        z = np.asarray(altitude_m, dtype=float)
        if self.wind is None or scale == 0.0:
            return np.zeros(z.shape + (3,))
        return scale * self.wind.velocity(z)

    def aerostat_state(self, altitude_m):
        """``(B [N], m_gas [kg])`` at altitude [m]."""
        return self.aerostat.lift.state(altitude_m, self.atmosphere, self.gravity_m_s2)

    def fe_stiffness(self, length_m: float) -> float:
        """``EA`` [N] used by the finite elements (penalty value when inextensible)."""
        ea = self.tether.axial_stiffness_n
        if math.isfinite(ea):
            return ea
        B, m_gas = self.aerostat_state(np.array(length_m))
        scale = abs(float(B)) + self.weight_per_length_n_m * length_m
        return INEXTENSIBLE_STIFFNESS_FACTOR * scale


# ========================================================================= pure arrays
def element_geometry(nodes: np.ndarray, r: np.ndarray, length_m):
    """Unstretched element lengths ``ell`` [m] (..., ne), vectors ``d`` (..., ne, 3),
    lengths ``|d|`` [m], unit tangents ``t`` (towards the aerostat) and stretches
    ``1 + eps``. ``r`` (..., n+1, 3) [m]; ``length_m`` [m] a number or an array of the
    leading shape ``...`` (many states at once)."""
    ell = np.asarray(length_m, dtype=float)[..., None] * np.diff(nodes)
    d = r[..., 1:, :] - r[..., :-1, :]
    dist = np.linalg.norm(d, axis=-1)
    t = d / dist[..., None]
    return ell, d, dist, t, dist / ell


def internal_force(nodes: np.ndarray, r: np.ndarray, length_m: float,
                   axial_stiffness_n: float, *, bilateral: bool = False,
                   slack_stiffness: bool = False, jacobian: bool = True):
    """Nodal internal force ``F_int_a = int N_a' T t dzeta`` and its element blocks.

    ``nodes``: mesh ``zeta`` (n+1,); ``r``: positions (n+1, 3) [m], node 0 included.
    Returns ``F`` (n+1, 3) [N] (node ``e`` gets ``-T_e t_e``, node ``e+1`` gets
    ``+T_e t_e``) and ``K`` (ne, 3, 3), ``dF_{e+1}/dr_{e+1}`` of each element,
    ``(EA/ell) t t^T + (T/|d|)(I - t t^T)`` when taut and 0 when slack: the Jacobian has
    ``K_{e-1} + K_e`` on the diagonal block of node ``e`` and ``-K_e`` coupling ``e`` and
    ``e+1``. Also returned: the element tensions ``T`` [N].

    ``bilateral``: elements carry compression too (``T = EA eps`` for any sign; ``K`` the
    exact derivative everywhere). ``slack_stiffness``: a slack element keeps the taut
    formula's ``K`` (with ``T = 0``: the axial stiffness ``(EA/ell) t t^T``) instead of
    its exact derivative 0, for Newton's matrix (a zero block makes the next step huge).
    ``jacobian=False``: ``K`` is None.
    """
    ell, d, dist, t, stretch = element_geometry(nodes, r, length_m)
    taut = stretch > 1.0
    T = axial_stiffness_n * (stretch - 1.0)
    if not bilateral:
        T = np.where(taut, T, 0.0)
    Tt = T[:, None] * t
    F = np.zeros_like(r)
    F[:-1] -= Tt
    F[1:] += Tt
    if not jacobian:
        return F, None, T
    tt = t[:, :, None] * t[:, None, :]
    K = ((axial_stiffness_n / ell)[:, None, None] * tt
         + (T / dist)[:, None, None] * (np.eye(3) - tt))
    if not (bilateral or slack_stiffness):
        K = np.where(taut[:, None, None], K, 0.0)
    return F, K, T


def quadrature_altitudes(r: np.ndarray, dpos: np.ndarray | None = None) -> np.ndarray:
    """Altitudes [m] (sets, nq, ne) of the elements' Gauss points (3 per element) for
    positions ``r`` (n+1, 3) [m]: set 0 at the state; with ``dpos`` (ne,) [m] also sets
    1-4, each element's first node moved up then down by ``dpos``, then its second (the
    altitude moves of the tether drag's central differences in the compiled kernels)."""
    za, zb = r[:-1, 2], r[1:, 2]
    s = _GS[:, None]
    sets = [(1.0 - s) * za + s * zb]
    if dpos is not None:
        sets += [(1.0 - s) * (za + dpos) + s * zb, (1.0 - s) * (za - dpos) + s * zb,
                 (1.0 - s) * za + s * (zb + dpos), (1.0 - s) * za + s * (zb - dpos)]
    return np.stack(sets)


def element_drag_loads(line: TetherLine, ra, rb, va, vb, zeta_a, h, length_m, rate_m_s,
                       wind, density):
    """Consistent nodal drag loads ``(fa, fb)`` [N] (..., ne, 3) of linear elements.

    Element ``e`` joins ``ra[..., e, :]`` and ``rb[..., e, :]`` [m], which move with the
    frame velocities ``va``, ``vb`` [m/s] (``r_t`` at fixed ``zeta``); it spans
    ``zeta_a + [0, h]`` (ne,) of a tether of unstretched length ``length_m`` [m] paid out
    at ``rate_m_s`` [m/s]. Drag (:func:`~tetherdyn.aerodynamics.tether_drag`)
    at 3 Gauss points on the wind relative to the MATERIAL velocity ``V = r_t + c
    r_zeta``, ``c = (1 - zeta) Ldot / L``; ``wind(z)`` [m/s] (..., 3) and ``density(z)``
    [kg/m^3] of the altitudes ``z`` [m] of the points. Loads ``ell int (1 - s) f ds``
    and ``ell int s f ds``, ``ell = L h``. ``length_m`` and ``rate_m_s`` are numbers,
    or arrays of the leading shape ``...`` of states that differ in them.
    """
    L = np.asarray(length_m, dtype=float)
    ell = L[..., None] * h
    d = rb - ra
    dist = np.linalg.norm(d, axis=-1)
    t = d / dist[..., None]
    stretch = dist / ell
    sv = _GS[:, None, None]            # (nq, 1, 1): vectors (..., nq, ne, 3)
    rq = (1.0 - sv) * ra[..., None, :, :] + sv * rb[..., None, :, :]
    vq = (1.0 - sv) * va[..., None, :, :] + sv * vb[..., None, :, :]
    cq = (1.0 - (zeta_a + _GS[:, None] * h)) * (rate_m_s / L)[..., None, None]  # (..., nq, ne)
    zq = rq[..., 2]
    u = wind(zq) - (vq + (cq / h)[..., None] * d[..., None, :, :])
    f = tether_drag(density(zq), u, t[..., None, :, :], stretch[..., None, :],
                    line.diameter_m, line.normal_drag_coefficient,
                    line.tangential_drag_coefficient)
    wq = _GW[:, None, None]
    fa = ell[..., None] * np.sum(wq * (1.0 - sv) * f, axis=-3)
    fb = ell[..., None] * np.sum(wq * sv * f, axis=-3)
    return fa, fb


@dataclass(frozen=True)
class _BandIndex:
    rows: np.ndarray
    cols: np.ndarray


def _band_index(n: int) -> tuple[_BandIndex, _BandIndex, _BandIndex]:
    a = np.arange(3)[:, None]
    b = np.arange(3)[None, :]
    p = np.arange(n)[:, None, None]
    diag = _BandIndex(np.broadcast_to(_KU + a - b, (n, 3, 3)), 3 * p + b)
    q = np.arange(n - 1)[:, None, None]
    up = _BandIndex(np.broadcast_to(_KU + a - b - 3, (n - 1, 3, 3)), 3 * (q + 1) + b)
    lo = _BandIndex(np.broadcast_to(_KU + a - b + 3, (n - 1, 3, 3)), 3 * q + b)
    return diag, up, lo


def blocks_to_banded(diag: np.ndarray, upper: np.ndarray, lower: np.ndarray) -> np.ndarray:
    """Banded storage (11, 3n) of a block-tridiagonal matrix with 3x3 blocks.

    ``diag`` (n, 3, 3); ``upper[p]`` couples block row ``p`` to column ``p+1`` and
    ``lower[p]`` row ``p+1`` to column ``p`` (n-1, 3, 3). Unknowns interleaved
    (``3 p + c``), for ``scipy.linalg.solve_banded((5, 5), ab, b)``.
    """
    n = diag.shape[0]
    di, ui, li = _band_index(n)
    ab = np.zeros((_KL + _KU + 1, 3 * n))
    ab[di.rows, di.cols] = diag
    if n > 1:
        ab[ui.rows, ui.cols] = upper
        ab[li.rows, li.cols] = lower
    return ab


# ================================================================= loads (arrays)
@dataclass(frozen=True, eq=False)
class _Payout:
    """Transport data of a pay-out: rate [m/s], acceleration [m/s^2], R_L (n+1, 3)."""

    rate: float
    accel: float
    family: np.ndarray | None   # dR/dL at the nodes; None: self-similar R / L


def _tether_element_loads(problem: StaticsProblem, ra, rb, ell, zeta_a, h, length_m,
                          scale, payout, fam_a, fam_b):
    """Consistent nodal loads (fa, fb) of weight + drag on elements (..., ne, 3)."""
    w = problem.weight_per_length_n_m
    fa = np.zeros(np.broadcast_shapes(ra.shape, rb.shape))
    fa[..., 2] = -0.5 * w * ell
    fb = fa.copy()
    tl = problem.tether
    if not tl.has_drag or (problem.wind is None and payout is None):
        return fa, fb
    rate = 0.0 if payout is None else payout.rate
    # frame velocity r_t = Ldot R_L of the family
    da, db = element_drag_loads(tl, ra, rb, rate * fam_a, rate * fam_b, zeta_a, h,
                                length_m, rate, lambda z: problem.wind_velocity(z, scale),
                                problem.atmosphere.density)
    return fa + da, fb + db


def _aerostat_load(problem: StaticsProblem, r_top, scale, payout, fam_top):
    """Force (3,) [N] on the aerostat: lift, weight, drag, and pay-out inertia."""
    z = np.asarray(r_top[..., 2], dtype=float)
    B, m_gas = problem.aerostat_state(z)
    ae = problem.aerostat
    g = problem.gravity_m_s2
    f = np.zeros(np.shape(r_top))
    f[..., 2] = B - (ae.mass_kg + m_gas) * g
    u = problem.wind_velocity(z, scale)
    if payout is not None:
        u = u - payout.rate * fam_top
    drag = bool(np.any(u != 0.0))
    inertia = payout is not None and payout.accel != 0.0
    atm = problem.atmosphere
    rho = atm.density(z) if drag or inertia else None      # one evaluation per call
    if drag:
        f = f + sphere_drag(rho, atm.viscosity(z), ae.radius_m, u, ae.drag)
    if inertia:
        m_added = ae.added_mass_coefficient * rho * ae.volume_m3
        f = f - ((ae.mass_kg + m_gas + m_added) * payout.accel)[..., None] * fam_top
    return f


# ===================================================================== the FE system
@dataclass(frozen=True, eq=False)
class _FESystem:
    problem: StaticsProblem
    mesh: fem.Mesh
    length_m: float
    ea: float
    payout: _Payout | None
    disc: fem.Discretization | None
    kern: object = None          # tetherdyn.nlkernels (compiled element loop) or None

    @property
    def n(self) -> int:
        return self.mesh.n

    @property
    def has_tether_drag(self) -> bool:
        """True when the tether drag enters (a drag area and a wind or a pay-out)."""
        return self.problem.tether.has_drag and (self.problem.wind is not None
                                                 or self.payout is not None)

    def family(self, r: np.ndarray) -> np.ndarray:
        if self.payout is None:
            return np.zeros_like(r)
        if self.payout.family is None:
            return r / self.length_m
        return self.payout.family

    def inertia(self, r: np.ndarray):
        """Pay-out terms ``I`` (n+1, 3) and the constant coefficient matrix on r (3, n)."""
        p = self.payout
        if p is None:
            return None, None
        rho_a = self.problem.tether.mass_per_length_kg_m
        L, v, a = self.length_m, p.rate, p.accel
        fam = self.family(r)
        disc = self.disc
        # free rows: rhoA [L a M R_L + 2 v^2 T R_L + a T r - (v^2 / L) C r]
        coef = rho_a * (a * disc.transport - (v * v / L) * disc.centrifugal)
        I_free = rho_a * (L * a * fem_matvec(disc.mass, fam[1:])
                          + 2.0 * v * v * fem_matvec(disc.transport, fam[1:])) \
            + fem_matvec(coef, r[1:])
        h = self.mesh.h[0]
        m01, t01 = h / 6.0, 0.5 - h / 6.0
        c01 = -(1.0 - (1.0 - h) ** 3) / (3.0 * h * h)
        I0 = rho_a * (L * a * m01 * fam[1] + 2.0 * v * v * t01 * fam[1]
                      + a * t01 * r[1] - (v * v / L) * c01 * r[1])
        return np.vstack([I0, I_free]), coef

    def residual(self, r: np.ndarray, scale: float, jacobian: bool = True):
        """Full residual (n+1, 3) (row 0: minus the winch reaction) and the banded J."""
        if self.kern is not None:
            try:
                return self._residual_compiled(r, scale, jacobian)
            except ZeroDivisionError:
                # coincident nodes (a zero chord, e.g. a wild Newton trial): NumPy's
                # non-finite values; any other division by zero is an error
                if not np.any(np.linalg.norm(np.diff(r, axis=0), axis=1) == 0.0):
                    raise
        return self._residual_numpy(r, scale, jacobian)

    def _residual_numpy(self, r: np.ndarray, scale: float, jacobian: bool):
        nodes, L, n = self.mesh.nodes, self.length_m, self.n
        F, K, _ = internal_force(nodes, r, L, self.ea)
        fam = self.family(r)
        ell = L * self.mesh.h
        ra, rb = r[:-1], r[1:]
        args = (ell, nodes[:-1], self.mesh.h, L, scale, self.payout, fam[:-1], fam[1:])
        fa, fb = _tether_element_loads(self.problem, ra, rb, *args)
        fext = np.zeros_like(r)
        fext[:-1] += fa
        fext[1:] += fb
        top = _aerostat_load(self.problem, r[-1], scale, self.payout, fam[-1])
        fext[-1] += top
        I, coef = self.inertia(r)
        R = F - fext if I is None else F - fext + I
        if not jacobian:
            return R, None, top
        # internal blocks
        diag = np.zeros((n, 3, 3))
        diag += K                      # K_{j-1} on node j (j = 1..n)
        diag[:-1] += K[1:]             # K_j on node j (j = 1..n-1)
        upper = -K[1:].copy()
        lower = -K[1:].copy()
        # drag blocks by central differences (each element's loads depend on its nodes)
        if self.has_tether_drag:
            delta = 1e-6 * ell
            pert = np.zeros((12, 1, 6))
            for k in range(6):
                pert[2 * k, 0, k], pert[2 * k + 1, 0, k] = 1.0, -1.0
            pert = pert * delta[None, :, None]
            Fa, Fb = _tether_element_loads(self.problem, ra[None] + pert[..., :3],
                                           rb[None] + pert[..., 3:], *args)
            da = (Fa[0::2] - Fa[1::2]) / (2.0 * delta[None, :, None])  # (6, ne, 3)
            db = (Fb[0::2] - Fb[1::2]) / (2.0 * delta[None, :, None])
            dfa_dra = np.transpose(da[:3], (1, 2, 0))                # (ne, 3 out, 3 in)
            dfa_drb = np.transpose(da[3:], (1, 2, 0))
            dfb_dra = np.transpose(db[:3], (1, 2, 0))
            dfb_drb = np.transpose(db[3:], (1, 2, 0))
            diag -= dfb_drb                # node e+1 (free index e)
            diag[:-1] -= dfa_dra[1:]       # node e (free index e-1), e >= 1
            upper -= dfa_drb[1:]
            lower -= dfb_dra[1:]
        # aerostat: its loads depend on the altitude only
        dz = self._aerostat_step(r)
        zp, zm = r[-1].copy(), r[-1].copy()
        zp[2] += dz
        zm[2] -= dz
        dtop = (_aerostat_load(self.problem, zp, scale, self.payout, fam[-1])
                - _aerostat_load(self.problem, zm, scale, self.payout, fam[-1])) / (2 * dz)
        self._add_point_blocks(dtop, coef, diag, upper, lower)
        return R, blocks_to_banded(diag, upper, lower), top

    @staticmethod
    def _aerostat_step(r: np.ndarray) -> float:
        """Altitude step [m] of the aerostat load's central difference."""
        return 1e-4 * max(1.0, abs(float(r[-1, 2])) * 1e-3)

    def _add_point_blocks(self, dtop, coef, diag, upper, lower) -> None:
        """Adds the aerostat load's altitude derivative ``dtop`` (3,) and the pay-out
        inertia's coefficients ``coef`` (3, n) (or None) to the free nodes' blocks."""
        diag[-1, :, 2] -= dtop
        if coef is not None:
            eye = np.eye(3)
            diag += coef[1][:, None, None] * eye
            upper += coef[0, 1:][:, None, None] * eye
            lower += coef[2, :-1][:, None, None] * eye

    def _environment(self, r: np.ndarray, scale: float, jacobian: bool):
        """Wind (sets, nq, ne, 3) [m/s] times ``scale`` and air density (sets, nq, ne)
        [kg/m^3] at the quadrature points, one vectorised call each, for
        :func:`tetherdyn.nlkernels.static_tether_forces`: set 0 at the state and, with
        the Jacobian, sets 1-4 with the element's first node moved by ``+-1e-6 ell`` in
        z, then its second node (the altitudes of the NumPy path's differences)."""
        zq = quadrature_altitudes(r, 1e-6 * (self.length_m * self.mesh.h) if jacobian
                                  else None)
        u = self.problem.wind_velocity(zq, scale)
        rho = np.broadcast_to(self.problem.atmosphere.density(zq), zq.shape)
        return (np.ascontiguousarray(u, dtype=float),
                np.ascontiguousarray(rho, dtype=float))

    def _residual_compiled(self, r: np.ndarray, scale: float, jacobian: bool):
        """:meth:`residual` with the element loop by
        :func:`tetherdyn.nlkernels.static_tether_forces`."""
        problem, mesh, L, n = self.problem, self.mesh, self.length_m, self.n
        tl = problem.tether
        r = np.ascontiguousarray(r, dtype=float)
        fam = self.family(r)
        rate = 0.0 if self.payout is None else float(self.payout.rate)
        drag = self.has_tether_drag
        u, rho = self._environment(r, scale, jacobian) if drag else _NO_ENV
        ell = L * mesh.h
        F, _, Kq = self.kern.static_tether_forces(
            r, np.ascontiguousarray(rate * fam, dtype=float), ell, mesh.h, mesh.nodes[:-1],
            float(L), rate, float(self.ea), bool(jacobian), bool(drag), u, rho, _GS, _GW,
            tl.diameter_m, tl.normal_drag_coefficient, tl.tangential_drag_coefficient)
        half_weight = 0.5 * problem.weight_per_length_n_m * ell
        F[:-1, 2] += half_weight
        F[1:, 2] += half_weight
        # the aerostat load at its altitude and, for the Jacobian, at +-dz: one call
        if jacobian:
            dz = self._aerostat_step(r)
            tops = np.repeat(r[-1:], 3, axis=0)
            tops[1, 2] += dz
            tops[2, 2] -= dz
            loads = _aerostat_load(problem, tops, scale, self.payout, fam[-1])
            top = loads[0]
        else:
            top = _aerostat_load(problem, r[-1], scale, self.payout, fam[-1])
        F[-1] -= top
        I, coef = self.inertia(r)
        R = F if I is None else F + I
        if not jacobian:
            return R, None, top
        # free nodes' blocks, views into Kq: diagonal of node e (free index e - 1),
        # upper (row node e, column e + 1) and lower (row e + 1, column e), e = 1..n-1
        self._add_point_blocks((loads[1] - loads[2]) / (2 * dz), coef, Kq[0, 1:],
                               Kq[1, 1:n], Kq[2, 1:n])
        return R, self.kern.free_banded(Kq), top


def fem_matvec(ab: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Tridiagonal banded (3, n) times (n, 3) vectors, column by column."""
    y = ab[1][:, None] * x
    y[:-1] += ab[0, 1:][:, None] * x[1:]
    y[1:] += ab[2, :-1][:, None] * x[:-1]
    return y


class _NewtonFailure(RuntimeError):
    pass


def _newton(sys: _FESystem, r0: np.ndarray, scale: float, *, xtol: float, max_iter: int):
    """Newton with a damped step: Deuflhard's natural monotonicity test.

    A step ``alpha dq`` is accepted when the simplified Newton correction
    ``|J^-1 R(q + alpha dq)|`` is below ``(1 - alpha / 4) |dq|``: an affine-invariant test
    that, unlike ``|R|``, is not dominated by the stiff axial forces of a taut tether.
    Returns (positions, iterations). ``J`` is factored once per iteration (LAPACK
    ``gbtrf``) for the step and the trials' simplified corrections (``gbtrs``).
    """
    r = r0.copy()
    L = sys.length_m
    try:
        R, J, _ = sys.residual(r, scale)
    except InputError:
        if float(r[:, 2].min()) >= MIN_ALTITUDE_M:
            raise
        raise _NewtonFailure("start far below the ground") from None
    for it in range(1, max_iter + 1):
        try:
            lu = banded.lu_factor(J, _KL, _KU)
            dq = banded.lu_solve(lu, -R[1:].ravel())
        except (np.linalg.LinAlgError, ValueError) as err:
            raise _NewtonFailure(f"singular Jacobian: {err}") from None
        if not np.all(np.isfinite(dq)):
            raise _NewtonFailure("non-finite Newton step")
        dr = dq.reshape(-1, 3)
        step = float(np.max(np.abs(dr)))
        if step <= xtol * L:
            r = r.copy()
            r[1:] += dr
            return r, it
        norm = float(np.linalg.norm(dq))
        alpha = 1.0
        while True:
            trial = r.copy()
            trial[1:] += alpha * dr
            try:
                Rt, Jt, _ = sys.residual(trial, scale)
            except InputError:
                # a trial iterate far below the ground (outside the standard
                # atmosphere's -5 km): not a bad input, a step to shorten
                if float(trial[:, 2].min()) >= MIN_ALTITUDE_M:
                    raise
                alpha *= 0.5
                if alpha < 1.0 / 1024:
                    raise _NewtonFailure("damped Newton: no acceptable step") from None
                continue
            simplified = banded.lu_solve(lu, -Rt[1:].ravel())
            ns = float(np.linalg.norm(simplified))
            if np.isfinite(ns) and (ns <= (1.0 - 0.25 * alpha) * norm
                                    or alpha * step <= 1e3 * xtol * L):
                break
            alpha *= 0.5
            if alpha < 1.0 / 1024:
                raise _NewtonFailure("damped Newton: no acceptable step")
        r, R, J = trial, Rt, Jt
    raise _NewtonFailure(f"no convergence in {max_iter} iterations")


def _respace(sys: _FESystem, r: np.ndarray, tension: np.ndarray) -> np.ndarray:
    """Positions with the directions of ``r`` and chords ``ell (1 + T / EA)``."""
    d = np.diff(r, axis=0)
    d /= np.linalg.norm(d, axis=1)[:, None]
    chord = sys.length_m * np.diff(sys.mesh.nodes) * (1.0 + tension / sys.ea)
    out = np.zeros_like(r)
    out[1:] = np.cumsum(d * chord[:, None], axis=0)
    return out


_SOFT_STRETCH = 1e-3   # relative stretch of the softest stage of the stiffness ramp


def _stiffness_stages(sys: _FESystem) -> list[float]:
    """``EA`` ramp ending at the tether's: from a stretch of about 1e-3, x10 per stage."""
    B, _ = sys.problem.aerostat_state(np.array(sys.length_m))
    load = abs(float(B)) + sys.problem.weight_per_length_n_m * sys.length_m
    ea = load / _SOFT_STRETCH
    stages = []
    while ea < sys.ea:
        stages.append(ea)
        ea *= 10.0
    return stages + [sys.ea]


def _vertical_guess(sys: _FESystem) -> np.ndarray:
    """The zero-wind vertical tether, stretched by ``T(s) = V - w (L - s)`` (kept taut)."""
    L, nodes = sys.length_m, sys.mesh.nodes
    B, m_gas = sys.problem.aerostat_state(np.array(L))
    V = float(B - (sys.problem.aerostat.mass_kg + m_gas) * sys.problem.gravity_m_s2)
    w = sys.problem.weight_per_length_n_m
    s = nodes * L
    floor = 1e-3 * max(abs(V), w * L)
    T = np.maximum(V - w * (L - s), floor)
    T_mid = 0.5 * (T[:-1] + T[1:])
    r = np.zeros((nodes.size, 3))
    r[1:, 2] = np.cumsum(np.diff(s) * (1.0 + T_mid / sys.ea))
    return r


def _catenary_guess(sys: _FESystem, scale: float) -> np.ndarray:
    """Elastic catenary under the aerostat's load (tether drag ignored) at the nodes.

    The aerostat's altitude is iterated three times (its loads depend on it); the
    horizontal plane is the one of the aerostat's horizontal load.
    """
    L, nodes = sys.length_m, sys.mesh.nodes
    w = sys.problem.weight_per_length_n_m
    z_top = L
    r = None
    for _ in range(3):
        top = _aerostat_load(sys.problem, np.array([0.0, 0.0, z_top]), scale, None, None)
        H = float(np.hypot(top[0], top[1]))
        c = exact.elastic_catenary(L, w, H, float(top[2]), sys.ea,
                                   sigma_m=L * (1.0 - nodes))
        e = top[:2] / H if H > 0 else np.zeros(2)
        r = np.column_stack([c["x_m"] * e[0], c["x_m"] * e[1], c["z_m"]])
        z_top = float(np.clip(c["z_top_m"], 0.05 * L, 1.05 * L))
    # Chords of a curved line are shorter than its arcs: re-space the nodes so that each
    # element is taut at the catenary's tension (a slack start has a singular Jacobian).
    s_mid = L * 0.5 * (nodes[:-1] + nodes[1:])
    T_mid = np.maximum(np.hypot(H, float(top[2]) - w * L + w * s_mid), 1e-6 * w * L)
    return _respace(sys, r, T_mid)


def _solve_fixed_length(sys: _FESystem, guess: np.ndarray | None, *, xtol: float,
                        max_iter: int):
    """Solve at full wind. Stiff tethers go up a ramp of ``EA`` (each stage started from
    the last, re-spaced to its tensions); each stage starts from ``guess`` (or the
    catenary guess) and falls back on continuation in the wind from the vertical state.
    Returns (positions, Newton iterations, stages + continuation steps)."""
    stages = _stiffness_stages(sys)
    total, steps = 0, 0
    r = guess
    for k, ea in enumerate(stages):
        stage = replace(sys, ea=ea)
        if r is not None and k > 0:
            _, _, T = internal_force(stage.mesh.nodes, r, stage.length_m, stages[k - 1])
            r = _respace(stage, r, T)
        elif r is not None and len(stages) > 1:
            # a guess for the stiff tether: re-space it to the soft stage's stretch
            _, _, T = internal_force(stage.mesh.nodes, r, stage.length_m, sys.ea)
            r = _respace(stage, r, T)
        r, it, st = _solve_stage(stage, r, xtol=xtol, max_iter=max_iter)
        total, steps = total + it, steps + st
    return r, total, steps


def _solve_stage(sys: _FESystem, guess: np.ndarray | None, *, xtol: float, max_iter: int):
    total = 0
    if guess is None and sys.problem.wind is not None:
        guess = _catenary_guess(sys, 1.0)
    if guess is not None:
        try:
            r, it = _newton(sys, guess, 1.0, xtol=xtol, max_iter=max_iter)
            return r, it, 1
        except _NewtonFailure:
            pass
    r = _vertical_guess(sys)
    r, it = _newton(sys, r, 0.0, xtol=xtol, max_iter=max_iter)
    total += it
    if sys.problem.wind is None:
        return r, total, 1
    s, ds, steps = 0.0, 1.0, 1
    while s < 1.0:
        target = min(1.0, s + ds)
        try:
            r_new, it = _newton(sys, r, target, xtol=xtol, max_iter=max_iter)
        except _NewtonFailure:
            ds *= 0.5
            if ds < 1.0 / 1024:
                raise
            continue
        r, s, total, steps = r_new, target, total + it, steps + 1
        ds *= 2.0
    return r, total, steps


# ================================================================= results
@dataclass(frozen=True, eq=False)
class Equilibrium:
    """A static (or quasi-static pay-out) equilibrium in SI units.

    Angles: ``winch_angle_deg`` is the tether's angle FROM VERTICAL at the winch,
    ``winch_elevation_deg = 90 - winch_angle_deg``; ``aerostat_angle_deg`` is the
    tether's angle from vertical at the aerostat. ``winch_tension_n`` is the magnitude
    of the winch reaction; ``vertical_winch_n`` its vertical component ``V_b`` (negative:
    the tether would leave the winch downwards). ``effective_winch_tension_n`` is
    ``T_b - rhoA v^2 (1 + eps_b)^2`` (equal to ``T_b`` in statics). ``position_m``
    (n+1, 3) node positions (node 0 the winch), ``tension_n`` (n) element tensions,
    ``sigma_m`` (n+1) unstretched arclength from the aerostat. On touchdown,
    ``touchdown_state`` is the airborne equilibrium at the touchdown length.
    """

    length_m: float
    altitude_m: float
    blow_by_m: float
    winch_angle_deg: float
    winch_tension_n: float
    vertical_winch_n: float
    effective_winch_tension_n: float
    aerostat_angle_deg: float
    touchdown: bool
    touchdown_length_m: float | None
    working_load_margin: float | None
    max_tension_n: float
    position_m: np.ndarray
    tension_n: np.ndarray
    sigma_m: np.ndarray
    reaction_n: np.ndarray
    aerostat_force_n: np.ndarray
    method: str = "fe"
    rate_m_s: float = 0.0
    acceleration_m_s2: float = 0.0
    iterations: int = 0
    continuation_steps: int = 0
    touchdown_state: Equilibrium | None = field(default=None, repr=False)

    @property
    def winch_elevation_deg(self) -> float:
        """Elevation of the tether above the horizontal at the winch [deg]."""
        return 90.0 - self.winch_angle_deg

    @property
    def n_elements(self) -> int:
        """Number of elements (or intervals of the continuum samples)."""
        return self.tension_n.size

    def to_dataset(self, attrs: dict | None = None, *,
                   scenario_text: str | None = None) -> xr.Dataset:
        """The equilibrium as an ``xarray.Dataset``: every variable and coordinate with
        ``units`` and ``long_name``; the global attributes of
        :func:`tetherdyn.results.cf_attrs` (CF-1.10, history, version and, when given,
        the scenario file's text ``scenario_text``), then ``attrs``."""
        import xarray as xr  # noqa: PLC0415 - heavy, loaded when used
        def v(dims, data, units, long_name):
            import xarray as xr  # noqa: PLC0415 - heavy, loaded when used
            return xr.Variable(dims, np.asarray(data), {"units": units,
                                                        "long_name": long_name})

        ds = xr.Dataset(
            {
                "position_m": v(("node", "component"), self.position_m, "m",
                                "node position (x east, y north, z up; winch at origin)"),
                "tension_n": v(("element",), self.tension_n, "N", "element tension"),
                "length_m": v((), self.length_m, "m", "unstretched tether length"),
                "altitude_m": v((), self.altitude_m, "m", "aerostat altitude"),
                "blow_by_m": v((), self.blow_by_m, "m",
                               "horizontal distance of the aerostat from the winch"),
                "winch_angle_deg": v((), self.winch_angle_deg, "degree",
                                     "tether angle from vertical at the winch"),
                "winch_elevation_deg": v((), self.winch_elevation_deg, "degree",
                                         "tether elevation above horizontal at the winch"),
                "winch_tension_n": v((), self.winch_tension_n, "N", "winch tension"),
                "vertical_winch_n": v((), self.vertical_winch_n, "N",
                                      "vertical tension at the winch"),
                "effective_winch_tension_n": v((), self.effective_winch_tension_n, "N",
                                               "effective winch tension T_b - rhoA v^2 "
                                               "(1 + eps_b)^2"),
                "aerostat_angle_deg": v((), self.aerostat_angle_deg, "degree",
                                        "tether angle from vertical at the aerostat"),
                "max_tension_n": v((), self.max_tension_n, "N", "maximum tether tension"),
                "reaction_n": v(("component",), self.reaction_n, "N",
                                "force of the tether on the winch"),
                "touchdown": v((), np.int8(self.touchdown), "1",
                               "tether touches the ground (1) or not (0)"),
            },
            coords={
                "node": v(("node",), np.arange(self.position_m.shape[0]), "1",
                          "node index from the aerostat (0) to the winch"),
                "element": v(("element",), np.arange(self.tension_n.size), "1",
                             "element index from the aerostat (0) to the winch"),
                "component": v(("component",), ["x", "y", "z"], "1",
                               "Cartesian component (x east, y north, z up)"),
                "sigma_m": v(("node",), self.sigma_m, "m",
                             "unstretched arclength from the aerostat"),
            },
        )
        meta = {**cf_attrs("tetherdyn static equilibrium",
                           created_by="tetherdyn.statics.Equilibrium.to_dataset",
                           scenario_text=scenario_text),
                "method": self.method, "rate_m_s": self.rate_m_s,
                "acceleration_m_s2": self.acceleration_m_s2,
                "touchdown_length_m": self.touchdown_length_m,
                "working_load_margin": self.working_load_margin}
        meta.update(attrs or {})
        ds.attrs.update(netcdf_attrs(meta))
        return ds


def _angle_from_vertical(vec: np.ndarray) -> float:
    return math.degrees(math.atan2(math.hypot(vec[0], vec[1]), vec[2]))


def _margin(problem: StaticsProblem, max_tension: float) -> float | None:
    wl = problem.tether.working_load_n
    return None if wl is None else (wl - max_tension) / wl


def _build_result(problem: StaticsProblem, sys: _FESystem, r: np.ndarray, R0: np.ndarray,
                  top: np.ndarray, it: int, steps: int) -> Equilibrium:
    L = sys.length_m
    _, _, T = internal_force(sys.mesh.nodes, r, L, sys.ea)
    # R_0 = F_int_0 - f_ext_0 (+ I_0) is the force the winch exerts on the tether; the
    # tether pulls the winch with -R_0.
    pull = -np.asarray(R0, dtype=float)
    t0 = r[1] - r[0]
    t0 = t0 / np.linalg.norm(t0)
    rho_a = problem.tether.mass_per_length_kg_m
    if sys.payout is None:
        Tb = float(np.linalg.norm(pull))
        Teff = Tb
    else:
        v = sys.payout.rate
        flux_eff = float(pull @ t0)      # (T_b - rhoA v^2 (1 + eps_b)) along t_b
        Tb = (flux_eff + rho_a * v * v) / (1.0 - rho_a * v * v / sys.ea)
        eps_b = Tb / sys.ea
        Teff = Tb - rho_a * v * v * (1.0 + eps_b) ** 2
        # the tether's own pull (tension, without the momentum flux of the material
        # entering at v (1 + eps_b) along the tangent): it decides touchdown
        pull = pull + rho_a * v * v * (1.0 + eps_b) * t0
    ea = problem.tether.axial_stiffness_n
    max_t = float(max(np.max(T), np.linalg.norm(top), Tb))
    Vb = float(pull[2])
    return Equilibrium(
        length_m=L, altitude_m=float(r[-1, 2]), blow_by_m=float(np.hypot(*r[-1, :2])),
        winch_angle_deg=_angle_from_vertical(pull),
        winch_tension_n=Tb, vertical_winch_n=Vb, effective_winch_tension_n=Teff,
        aerostat_angle_deg=_angle_from_vertical(top), touchdown=Vb <= 0.0,
        touchdown_length_m=None, working_load_margin=_margin(problem, max_t),
        max_tension_n=max_t, position_m=r, tension_n=T,
        sigma_m=L * (1.0 - sys.mesh.nodes), reaction_n=pull, aerostat_force_n=top,
        method="fe" if math.isfinite(ea) else "fe (inextensible penalty)",
        rate_m_s=0.0 if sys.payout is None else sys.payout.rate,
        acceleration_m_s2=0.0 if sys.payout is None else sys.payout.accel,
        iterations=it, continuation_steps=steps)


def _mesh(mesh: fem.Mesh | int) -> fem.Mesh:
    return mesh if isinstance(mesh, fem.Mesh) else fem.uniform_mesh(mesh)


def _system(problem, mesh, length_m, payout, kernels=None) -> _FESystem:
    disc = fem.discretize(mesh) if payout is not None else None
    return _FESystem(problem, mesh, length_m, problem.fe_stiffness(length_m), payout, disc,
                     _kernel_module(kernels))


def _solve_raw(problem, mesh, length_m, payout, guess, xtol, max_iter, kernels=None):
    sys = _system(problem, mesh, length_m, payout, kernels)
    r, it, steps = _solve_fixed_length(sys, guess, xtol=xtol, max_iter=max_iter)
    R, _, top = sys.residual(r, 1.0, jacobian=False)
    return sys, r, R[0], top, it, steps


def _rescale(r: np.ndarray | None, factor: float) -> np.ndarray | None:
    return None if r is None else r * factor


def solve_equilibrium(problem: StaticsProblem, length_m: float, *,
                      mesh: fem.Mesh | int = 50, initial: Equilibrium | np.ndarray | None = None,
                      rate_m_s: float = 0.0, acceleration_m_s2: float = 0.0,
                      family_derivative: np.ndarray | None = None,
                      xtol: float = 1e-12, max_iter: int = 40,
                      find_touchdown: bool = True, kernels: str | None = None) -> Equilibrium:
    """Finite-element equilibrium at unstretched length ``length_m`` [m].

    ``mesh``: a :class:`~tetherdyn.fem.Mesh` or a number of uniform elements.
    ``initial``: a previous :class:`Equilibrium` (any length on the same mesh; rescaled)
    or positions (n+1, 3) to start from; otherwise the vertical state with the wind
    ramped up when needed. ``rate_m_s`` / ``acceleration_m_s2``: pay-out ``Ldot`` and
    ``Lddot`` of the quasi-static state (0: statics); ``family_derivative``: ``dR/dL``
    (n+1, 3) at the nodes (default self-similar ``R / L``). ``xtol``: Newton stops when
    the step is below ``xtol * L``. On touchdown (``V_b <= 0``) the touchdown length is
    found and the grounded state returned (module docstring). ``kernels``: ``"numba"``
    (compiled element loop, :func:`tetherdyn.nlkernels.static_tether_forces`) or
    ``"numpy"``; default :data:`tetherdyn.integrate.DEFAULT_KERNELS` (the environment
    variable ``TETHERDYN_KERNELS``). Same results to round-off.
    """
    if not isinstance(problem, StaticsProblem):
        raise InputError(f"solve_equilibrium: problem must be a StaticsProblem, got "
                         f"{type(problem).__name__}")
    L = require_positive("tether length", length_m, "m")
    _kernel_module(kernels)
    mesh = _mesh(mesh)
    check_statics("solve_equilibrium", n=mesh.n, solves=1, option="mesh (the elements)")
    require_positive("xtol", xtol)
    if isinstance(max_iter, bool) or not isinstance(max_iter, int) or max_iter < 1:
        raise InputError(f"max_iter must be a positive integer, got {max_iter!r}")
    v = require_finite("pay-out rate", rate_m_s)
    a = require_finite("pay-out acceleration", acceleration_m_s2)
    if family_derivative is not None:
        family_derivative = _node_array("family_derivative", family_derivative, mesh)
    if initial is not None and not isinstance(initial, Equilibrium):
        initial = _node_array("initial positions", initial, mesh)
    payout = None
    if v != 0.0 or a != 0.0:
        payout = _Payout(v, a, family_derivative)
    guess = _initial_positions(initial, mesh, L)
    try:
        sys, r, R0, top, it, steps = _solve_raw(problem, mesh, L, payout, guess, xtol,
                                                 max_iter, kernels)
        res = _build_result(problem, sys, r, R0, top, it, steps)
        if not res.touchdown:
            return res
    except _NewtonFailure:
        res = None
    if not find_touchdown:
        if res is None:
            raise InputError(f"no equilibrium found at L = {L:g} m (touchdown or no lift)")
        return res
    L_td, below = touchdown_length(problem, L, mesh=mesh, initial=res, payout=payout,
                                   xtol=xtol, max_iter=max_iter, kernels=kernels)
    return grounded_state(problem, below, L)


def _node_array(name: str, values, mesh: fem.Mesh) -> np.ndarray:
    """``values`` as finite (n+1, 3) node vectors (one line otherwise)."""
    try:
        r = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be numbers of shape ({mesh.n + 1}, 3)") from None
    if r.shape != (mesh.n + 1, 3) or not np.all(np.isfinite(r)):
        raise InputError(f"{name} must be finite, of shape ({mesh.n + 1}, 3), got shape "
                         f"{r.shape}")
    return r


def _initial_positions(initial, mesh: fem.Mesh, length_m: float):
    if initial is None:
        return None
    if isinstance(initial, Equilibrium):
        if initial.position_m.shape[0] != mesh.n + 1 or initial.touchdown:
            return None
        return initial.position_m * (length_m / initial.length_m)
    r = np.asarray(initial, dtype=float)
    if r.shape != (mesh.n + 1, 3):
        raise InputError(f"initial positions must have shape ({mesh.n + 1}, 3)")
    return r


def touchdown_length(problem: StaticsProblem, length_m: float, *, mesh: fem.Mesh | int = 50,
                     initial: Equilibrium | None = None, payout: _Payout | None = None,
                     xtol: float = 1e-12, max_iter: int = 40,
                     kernels: str | None = None) -> tuple[float, Equilibrium]:
    """Length [m] at which ``V_b`` vanishes, below ``length_m`` (``brentq`` on ``L``).

    Returns ``(L_td, state at L_td)``. ``V_b`` is taken from the winch reaction; where
    no equilibrium exists (zero wind beyond touchdown: a slack, vertical tether) it is
    taken from the global vertical balance of the loads of the rescaled last state,
    which is exact for fixed lift without tether drag. ``kernels`` as for
    :func:`solve_equilibrium`.
    """
    _kernel_module(kernels)
    mesh = _mesh(mesh)
    cache: dict[float, Equilibrium] = {}
    last = [initial if initial is not None and not initial.touchdown else None]

    def vb(L: float) -> float:
        guess = _initial_positions(last[0], mesh, L)
        try:
            sys, r, R0, top, it, steps = _solve_raw(problem, mesh, L, payout, guess, xtol,
                                                     max_iter, kernels)
        except _NewtonFailure:
            sys = _system(problem, mesh, L, payout, kernels)
            g = guess if guess is not None else _vertical_guess(sys)
            return _global_vertical(sys, g)
        res = _build_result(problem, sys, r, R0, top, it, steps)
        if res.vertical_winch_n > 0.0:
            cache[L] = res
            last[0] = res
        return res.vertical_winch_n

    hi = float(length_m)
    f_hi = vb(hi)
    if f_hi > 0.0:
        raise InputError(f"no touchdown below L = {hi:g} m")
    lo, f_lo = hi, f_hi
    for _ in range(60):
        lo *= 0.5
        f_lo = vb(lo)
        if f_lo > 0.0:
            break
    else:
        raise InputError("touchdown: no length with a positive vertical winch tension")
    from scipy.optimize import brentq  # noqa: PLC0415 - heavy, loaded when used

    L_td = brentq(vb, lo, hi, xtol=1e-10 * hi, rtol=1e-14, maxiter=200)
    state = cache.get(L_td)
    if state is None:  # the root's own state (solved just below the root if needed)
        sys, r, R0, top, it, steps = _solve_raw(problem, mesh, L_td, payout,
                                                 _initial_positions(last[0], mesh, L_td),
                                                 xtol, max_iter, kernels)
        state = _build_result(problem, sys, r, R0, top, it, steps)
    return float(L_td), replace(state, touchdown_length_m=float(L_td))


def _global_vertical(sys: _FESystem, r: np.ndarray) -> float:
    """``V_b`` from the global vertical balance: the sum of all external vertical loads."""
    R, _, _ = sys.residual(r, 1.0, jacobian=False)
    F, _, _ = internal_force(sys.mesh.nodes, r, sys.length_m, sys.ea)
    fext_plus_inertia = F - R          # = f_ext - I
    return float(np.sum(fext_plus_inertia[:, 2]))


def grounded_state(problem: StaticsProblem, air: Equilibrium, length_m: float) -> Equilibrium:
    """The state beyond touchdown: airborne part of ``air``, surplus on the ground.

    ``air`` is the airborne equilibrium at the touchdown length (an
    :attr:`Equilibrium.touchdown_state`); no new solve.
    """
    L_td = air.touchdown_length_m
    H = air.reaction_n.copy()
    H[2] = 0.0
    Hn = float(np.linalg.norm(H))
    if Hn > 0.0:
        e = H / Hn
    elif problem.wind is not None:
        e = problem.wind.unit(0.0)
    else:
        e = np.array([1.0, 0.0, 0.0])
    ea = problem.tether.axial_stiffness_n
    stretch = 1.0 + (Hn / ea if math.isfinite(ea) else 0.0)
    zeta = 1.0 - air.sigma_m / L_td            # the mesh
    sigma = length_m * (1.0 - zeta)
    ground = (length_m - L_td) * stretch
    pos = np.empty_like(air.position_m)
    airborne = sigma <= L_td
    for c in range(3):
        pos[airborne, c] = np.interp(sigma[airborne], air.sigma_m[::-1],
                                     air.position_m[::-1, c]) + ground * e[c]
    pos[~airborne] = ((length_m - sigma[~airborne]) * stretch)[:, None] * e
    mid = 0.5 * (sigma[:-1] + sigma[1:])
    mid_air = 0.5 * (air.sigma_m[:-1] + air.sigma_m[1:])
    tension = np.where(mid <= L_td, np.interp(mid, mid_air[::-1], air.tension_n[::-1]), Hn)
    top = pos[-1]
    return replace(air, length_m=float(length_m), altitude_m=float(top[2]),
                   blow_by_m=float(np.hypot(top[0], top[1])),
                   winch_angle_deg=90.0, winch_tension_n=Hn, vertical_winch_n=0.0,
                   effective_winch_tension_n=Hn,
                   touchdown=True, position_m=pos, tension_n=tension, sigma_m=sigma,
                   reaction_n=Hn * e, method=air.method + " (grounded beyond touchdown)",
                   touchdown_state=air)




# ======================================================================= pay-out
def payout_state(problem: StaticsProblem, length_m: float, rate_m_s: float,
                 acceleration_m_s2: float = 0.0, *, mesh: fem.Mesh | int = 50,
                 refine: int = 0, dlength_m: float | None = None,
                 initial: Equilibrium | None = None,
                 kernels: str | None = None) -> Equilibrium:
    """Quasi-static state of a pay-out at ``L`` [m], ``Ldot`` [m/s], ``Lddot`` [m/s^2].

    The family derivative ``R_L`` starts self-similar (``R / L``, exact in zero wind);
    ``refine`` passes replace it by the central difference of the family at
    ``L +- dlength_m`` (default ``L / 100``), each solved with the current ``R_L``.
    ``kernels`` as for :func:`solve_equilibrium`.
    """
    mesh = _mesh(mesh)
    kw = dict(mesh=mesh, rate_m_s=rate_m_s, acceleration_m_s2=acceleration_m_s2,
              kernels=kernels)
    state = solve_equilibrium(problem, length_m, initial=initial, **kw)
    dL = length_m / 100.0 if dlength_m is None else float(dlength_m)
    for _ in range(refine):
        if state.touchdown:
            break
        fam = state.position_m / length_m if state.rate_m_s == 0 else None
        fam = _family_difference(problem, state, dL, kw, fam)
        state = solve_equilibrium(problem, length_m, initial=state, family_derivative=fam,
                                  **kw)
    return state


def _family_difference(problem, state, dL, kw, fam):
    L = state.length_m
    plus = solve_equilibrium(problem, L + dL, initial=state, family_derivative=fam, **kw)
    minus = solve_equilibrium(problem, L - dL, initial=state, family_derivative=fam, **kw)
    return (plus.position_m - minus.position_m) / (2.0 * dL)


# ==================================================================== continuum
def _continuum_rhs(problem: StaticsProblem, ea: float):
    w = problem.weight_per_length_n_m
    tl = problem.tether
    drag = tl.has_drag and problem.wind is not None

    def rhs(sigma, y):
        tau = y[3:]
        T = math.sqrt(tau @ tau)
        t_up = tau / T
        stretch = 1.0 + (T / ea if math.isfinite(ea) else 0.0)
        f = np.array([0.0, 0.0, -w])
        if drag:
            z = np.array(y[2])
            u = problem.wind_velocity(z)
            rho = problem.atmosphere.density(z)
            f = f + tether_drag(rho, u, t_up, stretch, tl.diameter_m,
                                tl.normal_drag_coefficient, tl.tangential_drag_coefficient)
        return np.concatenate([-stretch * t_up, f])

    return rhs


def solve_continuum(problem: StaticsProblem, length_m: float, *,
                    sigma_m: Sequence[float] | np.ndarray | None = None,
                    initial_top_m: np.ndarray | None = None, rtol: float = 1e-12,
                    mesh_for_guess: int = 16) -> Equilibrium:
    """Continuum reference: integrate from the aerostat down, root-find its position.

    ``tau = T t`` (t towards the aerostat) obeys ``d tau / d sigma = f`` (weight and
    tether drag per unstretched length) from ``tau(0)`` = the aerostat's load, and
    ``dr/d sigma = -(1 + T/EA) t``; the aerostat position ``r(0)`` is found (``root``,
    3 unknowns) so that ``r(L) = 0``. ``sigma_m`` are the output points (default 101
    equally spaced); tensions are returned at the midpoints between them. ``EA`` may
    be infinite. Statics only (no pay-out terms).
    """
    L = require_positive("tether length", length_m, "m")
    from scipy.integrate import solve_ivp  # noqa: PLC0415 - heavy, loaded when used
    from scipy.optimize import root  # noqa: PLC0415 - heavy, loaded when used

    ea = problem.tether.axial_stiffness_n
    rhs = _continuum_rhs(problem, ea)
    sig = np.linspace(0.0, L, 101) if sigma_m is None else np.asarray(sigma_m, float)
    if initial_top_m is None:
        guess = solve_equilibrium(problem, L, mesh=mesh_for_guess, xtol=1e-8,
                                  find_touchdown=False)
        p0 = guess.position_m[-1]
    else:
        p0 = np.asarray(initial_top_m, dtype=float)
    scale_f = max(1.0, float(np.linalg.norm(_aerostat_load(problem, p0, 1.0, None, None))))
    atol = np.concatenate([np.full(3, 1e-3 * rtol * L), np.full(3, 1e-3 * rtol * scale_f)])

    def shoot(p, dense=False):
        tau0 = _aerostat_load(problem, p, 1.0, None, None)
        y0 = np.concatenate([p, tau0])
        return solve_ivp(rhs, (0.0, L), y0, method="DOP853", rtol=rtol, atol=atol,
                         dense_output=dense)

    def miss(p):
        sol = shoot(p)
        return sol.y[:3, -1] / L

    found = root(miss, p0, method="hybr", options={"xtol": 1e-14})
    p = found.x
    sol = shoot(p, dense=True)
    sig_nodes = np.sort(np.clip(sig, 0.0, L))[::-1]      # node order: winch first
    pos = sol.sol(sig_nodes)[:3].T.copy()
    mid = 0.5 * (sig_nodes[:-1] + sig_nodes[1:])
    tension = np.linalg.norm(sol.sol(mid)[3:], axis=0)
    tau_b = sol.y[3:, -1]
    top = _aerostat_load(problem, p, 1.0, None, None)
    Tb = float(np.linalg.norm(tau_b))
    max_t = float(max(Tb, np.linalg.norm(top), tension.max()))
    return Equilibrium(
        length_m=L, altitude_m=float(p[2]), blow_by_m=float(np.hypot(p[0], p[1])),
        winch_angle_deg=_angle_from_vertical(tau_b), winch_tension_n=Tb,
        vertical_winch_n=float(tau_b[2]), effective_winch_tension_n=Tb,
        aerostat_angle_deg=_angle_from_vertical(top), touchdown=bool(tau_b[2] <= 0.0),
        touchdown_length_m=None, working_load_margin=_margin(problem, max_t),
        max_tension_n=max_t, position_m=pos, tension_n=tension, sigma_m=sig_nodes,
        reaction_n=tau_b, aerostat_force_n=top, method="continuum (solve_ivp shooting)",
        iterations=int(found.nfev))
