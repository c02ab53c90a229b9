"""The nonlinear tether in wind: semi-discrete equations of motion (docs/statics.md).

:class:`NonlinearTether` is the dynamic counterpart of :mod:`tetherdyn.statics`: the same
mesh on the mapped coordinate ``zeta = 1 - sigma / L(t)``, the same unknowns (3D positions
``r_j`` [m] of the free nodes ``1..n``; node 0 is the winch at the origin, node ``n`` the
aerostat), the same loads. **It works in SI units throughout, time included**: ``t`` [s],
``q`` [m], ``v = r_t`` [m/s] (the rate at a fixed ``zeta``), ``a = r_tt`` [m/s^2]; the
length history comes from a :class:`~tetherdyn.deployment.Deployment` through
:meth:`~tetherdyn.deployment.Deployment.state_si`.

Residual (free rows, arrays ``(n, 3)``)::

    R = rhoA [L Mb a + 2 Ldot Tr v + Lddot Tr q - (Ldot^2 / L) C q]     (Kronecker I_3)
        + M_a(z_n) a_n e_n + F_int(q, v) - f_ext(t, q, v)

``Mb, Tr, C`` are the linear model's mass (consistent or row-sum lumped), transport and
centrifugal basis matrices (:mod:`tetherdyn.fem`), so per component the inertia and
transport terms are exactly the linear model's ``M``, ``G`` and the transport part of
``K``. ``F_int_a = int N_a' T t dzeta`` with ``T = EA eps + c_KV Deps/Dt`` on taut
elements (0 when slack); ``Deps/Dt = (t . d_t) / (L h) - (1 + eps) Ldot / L`` is the
material rate of the strain of a linear element. ``f_ext``: tether weight (consistent),
tether drag (Morison, 3-point Gauss, on the wind relative to the MATERIAL velocity
``V = r_t + c r_zeta``, ``c = (1 - zeta) Ldot / L``) and at node ``n`` the aerostat: lift
model ``B(z)``, weight ``(m + m_gas) g``, drag on ``u - r_t``, the unsteady-wind force
``(1 + C_a) rho Vol du/dt``; ``M_a = m + m_gas + C_a rho(z) Vol``.

The wind is a :class:`~tetherdyn.tethermodel.HorizontalWind`; unlike the statics, its
field is evaluated at the actual time (``field.speed(z, t)``), so gusts are allowed (one
column only).

Jacobian (:meth:`NonlinearTether.jacobian`): ``cm dR/da + cg dR/dv + ck dR/dq`` in LAPACK
banded storage, unknowns interleaved (``3 p + c``), ``kl = ku = 5`` (the layout of
:func:`tetherdyn.statics.blocks_to_banded`). Mass, transport, elastic and Kelvin-Voigt
blocks are analytic; tether drag by per-element central differences (as the statics);
the aerostat's loads by central differences in its position and velocity.

The winch reaction is row 0 of the residual (section 4: exact for linear elements);
:meth:`NonlinearTether.diagnostics` returns it with the tensions and the energies.

Optional penalty ground contact (``ground_stiffness_n_m2``, ``ground_damping_n_s_m2``,
off by default): an upward nodal force on the nodes below ``z = 0`` (clipped at zero:
the ground pushes, never pulls; frictionless: no horizontal force), so a run can pass
touchdown with the surplus lying on the ground. Energies for the pay-out balance
(winch work and the energy the entering material carries in):
:meth:`NonlinearTether.material_kinetic_energy_j`,
:meth:`NonlinearTether.payout_power_w`, :meth:`NonlinearTether.ground_energy_j`.

The element loops (elastic, Kelvin-Voigt, tether drag and its Jacobian) run compiled
(:mod:`tetherdyn.nlkernels`, ``kernels="numba"``, the default) or in NumPy; the wind and
the atmosphere are evaluated in one vectorised call per residual either way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import solve_banded

from . import banded, fem, integrate
from .aerodynamics import ConstantDrag, reynolds_number
from .deployment import Deployment
from .errors import InputError, require_finite
from .fem import Matrices
from .statics import (
    Equilibrium,
    StaticsProblem,
    blocks_to_banded,
    element_drag_loads,
    element_geometry,
    fem_matvec,
    internal_force,
    payout_state,
    quadrature_altitudes,
)

__all__ = ["NonlinearTether", "Diagnostics", "winch_state", "banded_to_dense", "banded_lu_factor",
           "banded_lu_solve", "KL", "KU"]

KL = KU = 5
"""Lower and upper bandwidths of the interleaved block-tridiagonal Jacobian."""

_GS, _GW = fem.GAUSS_POINTS, fem.GAUSS_WEIGHTS   # 3-point Gauss on [0, 1]
_EYE = np.eye(3)
_EZ = np.array([0.0, 0.0, 1.0])
_BX, _BW = np.polynomial.legendre.leggauss(8)
_NO_ENV = (np.zeros((1, 1, 1, 3)), np.zeros((1, 1, 1)))
STATE_CACHE = 4
"""Instants whose deployment state ``(L, Ldot, Lddot)`` a model keeps (a step evaluates
its stage time and its end time repeatedly)."""


def _scalar_blocks(ab: np.ndarray, extra: np.ndarray | None = None) -> list[np.ndarray]:
    """Block tridiagonal ``[diag (n, 3, 3), upper (n-1, 3, 3), lower (n-1, 3, 3)]`` of the
    free rows from a scalar banded basis ``ab`` (3, n + 1) (Kronecker ``I_3``), plus
    ``extra`` (3, n + 1, 3, 3) in the node layout of
    :func:`tetherdyn.nlkernels.tether_forces` when given."""
    dg = ab[1][:, None, None] * _EYE
    up = ab[0, 1:][:, None, None] * _EYE
    lo = ab[2, :-1][:, None, None] * _EYE
    if extra is not None:
        dg += extra[0, 1:]
        up += extra[1, 1:-1]
        lo += extra[2, 1:-1]
    return [dg, up, lo]


def _add_element(target: np.ndarray, Ke: np.ndarray) -> None:
    """Add element blocks ``Ke`` (ne, 3, 3) (element ``e`` joins nodes ``e`` and ``e+1``,
    force ``+Ke`` on its own node) into ``target`` (3, n + 1, 3, 3), node layout."""
    target[0, :-1] += Ke
    target[0, 1:] += Ke
    target[1, :-1] -= Ke
    target[2, :-1] -= Ke


def banded_to_dense(ab: np.ndarray, kl: int = KL, ku: int = KU) -> np.ndarray:
    """Dense copy of a LAPACK banded matrix ``ab`` (kl + ku + 1, N)."""
    N = ab.shape[1]
    out = np.zeros((N, N))
    for i in range(N):
        for j in range(max(0, i - kl), min(N, i + ku + 1)):
            out[i, j] = ab[ku + i - j, j]
    return out


def banded_lu_factor(ab: np.ndarray):
    """Banded LU (LAPACK ``gbtrf``) of ``ab`` (kl + ku + 1, N), ``kl = ku = 5``
    (:func:`tetherdyn.banded.lu_factor`).

    Raises :class:`numpy.linalg.LinAlgError` on an exactly singular matrix."""
    return banded.lu_factor(ab, KL, KU)


def banded_lu_solve(fac, b: np.ndarray) -> np.ndarray:
    """Solve with the factors of :func:`banded_lu_factor` (LAPACK ``gbtrs``)."""
    return banded.lu_solve(fac, b)


def winch_state(pull, r1, rate_m_s, mass_per_length_kg_m: float, axial_stiffness_n: float):
    """The tension at the winch [N], the tether's own pull [N] (..., 3) and its angle from
    the vertical [deg], from the force ``pull`` (..., 3) [N] of the tether on the winch
    (the reaction: minus row 0 of the residual) and the first free node ``r1`` (..., 3)
    [m]: the momentum flux ``rhoA v^2 (1 + eps_b)`` of the material entering along the
    first element's direction is removed, as :mod:`tetherdyn.statics` does (``v`` the
    pay-out rate ``rate_m_s`` [m/s], any shape broadcasting with ``...``)."""
    pull = np.asarray(pull, dtype=float)
    t0 = r1 / np.linalg.norm(r1, axis=-1, keepdims=True)
    v2 = mass_per_length_kg_m * np.asarray(rate_m_s, dtype=float) ** 2
    flux = np.sum(pull * t0, axis=-1)
    Tb = np.where(v2 == 0.0, np.linalg.norm(pull, axis=-1),
                  (flux + v2) / (1.0 - v2 / axial_stiffness_n))
    own = pull + (v2 * (1.0 + Tb / axial_stiffness_n))[..., None] * t0
    angle = np.degrees(np.arctan2(np.hypot(own[..., 0], own[..., 1]), own[..., 2]))
    return Tb, own, angle


@dataclass(frozen=True, eq=False)
class Diagnostics:
    """Derived quantities of one state [SI].

    ``tension_n`` (n,) element tensions (elastic + internal damping); ``reaction_n`` (3,)
    the force of the tether on the winch (minus row 0 of the residual);
    ``winch_tension_n`` the tension at the winch from the reaction (with the momentum
    flux ``rhoA v^2 (1 + eps_b)`` of the material entering along the tangent removed, as
    :mod:`tetherdyn.statics`); ``vertical_winch_n`` the vertical component of the
    tether's own pull (touchdown when ``<= 0``); ``winch_angle_deg`` from vertical;
    ``energies_j`` kinetic (``1/2 r_t . M r_t``, the frame velocity), gravity,
    buoyancy (``-int_0^z B``), elastic and their total.
    """

    tension_n: np.ndarray
    reaction_n: np.ndarray
    winch_tension_n: float
    vertical_winch_n: float
    winch_angle_deg: float
    energies_j: dict[str, float]


@dataclass(frozen=True, eq=False)
class NonlinearTether:
    """The elastic tether with its aerostat in wind, for dynamics (SI, time in seconds).

    Parameters
    ----------
    problem:
        The :class:`~tetherdyn.statics.StaticsProblem` (tether line, aerostat, wind,
        atmosphere, gravity).
    deployment:
        The length history (its ``system`` only sets the scales of the deployment).
    mesh:
        A :class:`~tetherdyn.fem.Mesh`, :class:`~tetherdyn.fem.Discretization` or number
        of uniform elements (at least 2).
    lumped_mass:
        Row-sum lumped string mass instead of consistent (the linear model's option).
    internal_damping_n_s:
        Kelvin-Voigt coefficient ``c_KV`` [N s] in ``T = EA eps + c_KV Deps/Dt``.
    ground_stiffness_n_m2, ground_damping_n_s_m2:
        Penalty ground contact (default 0: off): a node below ``z = 0`` feels the
        upward force ``max(0, ell_j (k (-z_j) - c zdot_j))`` [N], ``ell_j`` its
        tributary unstretched length [m] (half of each adjacent element), ``k`` [N/m^2:
        N per metre of tether per metre of penetration] and ``c`` [N s/m^2], ``zdot``
        the node's vertical velocity. The ground only pushes (a node rising out of it
        faster than ``k (-z_j) / c`` feels no force, never a pull) and is frictionless
        (no horizontal force: a grounded length slides freely). A length lying on the
        ground then sinks by ``rhoA g / k`` (e.g. ``k = 4e3`` for 1 cm with Table 1's
        36.8 N/m; ``c = 2 sqrt(k rhoA)`` damps its vertical motion critically). Without
        it a run stops at touchdown; with it the touchdown time is recorded
        (:attr:`tetherdyn.nlintegrate.NonlinearSolution.recorded_events_s`).
    kernels:
        ``"numba"`` (compiled element loops, :mod:`tetherdyn.nlkernels`) or ``"numpy"``;
        default :data:`tetherdyn.integrate.DEFAULT_KERNELS` (the environment variable
        ``TETHERDYN_KERNELS``). Same results to round-off.
    """

    problem: StaticsProblem
    deployment: Deployment
    mesh: fem.Mesh | fem.Discretization | int = 50
    lumped_mass: bool = False
    internal_damping_n_s: float = 0.0
    kernels: str | None = None
    ground_stiffness_n_m2: float = 0.0
    ground_damping_n_s_m2: float = 0.0
    disc: fem.Discretization = field(init=False, repr=False)

    linear = False

    def __post_init__(self) -> None:
        if not isinstance(self.problem, StaticsProblem):
            raise InputError("NonlinearTether: problem must be a StaticsProblem")
        if not isinstance(self.deployment, Deployment):
            raise InputError("NonlinearTether: deployment must be a Deployment")
        disc = fem.discretize(self.mesh)
        object.__setattr__(self, "_last_state", [()])
        object.__setattr__(self, "disc", disc)
        object.__setattr__(self, "mesh", disc.mesh)
        object.__setattr__(self, "lumped_mass", bool(self.lumped_mass))
        c = require_finite("internal damping", self.internal_damping_n_s)
        if c < 0:
            raise InputError("internal damping must be non-negative")
        object.__setattr__(self, "internal_damping_n_s", c)
        for name in ("ground_stiffness_n_m2", "ground_damping_n_s_m2"):
            x = require_finite(name.replace("_", " "), getattr(self, name))
            if x < 0:
                raise InputError(f"{name} must be non-negative, got {x:g}")
            object.__setattr__(self, name, float(x))
        if self.ground_damping_n_s_m2 > 0.0 and self.ground_stiffness_n_m2 == 0.0:
            raise InputError("ground_damping_n_s_m2 needs a ground_stiffness_n_m2")
        name = integrate.kernel_name(self.kernels)   # the default as it is now
        object.__setattr__(self, "kernels", name)
        object.__setattr__(self, "_kern", integrate.compiled_module(name, ".nlkernels"))
        w = self.problem.wind
        object.__setattr__(self, "_steady", w is None or bool(getattr(w.field, "steady",
                                                                       False)))
        object.__setattr__(self, "_volume", float(self.problem.aerostat.volume_m3))
        # a direction constant with height: its unit vector once
        object.__setattr__(self, "_wind_unit", None if w is None or w.direction_altitude_m
                           is not None else np.array(w.unit(0.0), dtype=float))
        if w is not None and w.field.columns not in (None, 1):
            raise InputError("NonlinearTether: batched (multi-column) winds are not supported")
        t0, t1 = self.deployment.horizon_s
        ts = np.linspace(t0, t1, 201)
        Lmax = float(np.max(self.deployment.state_si(ts)[0]))
        object.__setattr__(self, "_ea", float(self.problem.fe_stiffness(Lmax)))
        object.__setattr__(self, "_mass_basis",
                           disc.lumped_mass if self.lumped_mass else disc.mass)
        h0 = float(disc.mesh.h[0])
        object.__setattr__(self, "_row0", (0.0 if self.lumped_mass else h0 / 6.0,
                                           0.5 - h0 / 6.0,
                                           -(1.0 - (1.0 - h0) ** 3) / (3.0 * h0 * h0)))

    # ------------------------------------------------------------------ basics
    @property
    def n(self) -> int:
        """Free nodes (the last is the aerostat)."""
        return self.disc.n

    @property
    def axial_stiffness_n(self) -> float:
        """``EA`` [N] used (the penalty value for an inextensible line)."""
        return self._ea

    @property
    def horizon_s(self) -> tuple[float, float]:
        """Start and end of the deployment [s]."""
        return self.deployment.horizon_s

    def state_si(self, t: float) -> tuple[float, float, float]:
        """``(L [m], Ldot [m/s], Lddot [m/s^2])`` at time ``t`` [s], as floats."""
        t = float(t)
        recent = self._last_state[0]
        for tc, out in recent:       # Newton evaluates a few instants repeatedly
            if tc == t:
                return out
        L, v, a = self.deployment.state_si(t)
        out = (float(L), float(v), float(a))
        # the last STATE_CACHE instants, one store of a new tuple: safe across threads
        self._last_state[0] = ((t, out),) + recent[:STATE_CACHE - 1]
        return out

    def _remember_state(self, t: float, state) -> None:
        """Take ``state = (L, Ldot, Lddot)`` [m, m/s, m/s^2] as the deployment's at ``t``
        [s] for the next evaluations there (values from a batched
        :meth:`~tetherdyn.deployment.Deployment.state_si` call over many instants)."""
        L, Ld, Ldd = (float(x) for x in state)
        self._last_state[0] = ((float(t), (L, Ld, Ldd)),) + self._last_state[0][:STATE_CACHE - 1]

    def wind(self, z, t: float) -> np.ndarray:
        """Wind velocity (..., 3) [m/s] at altitudes ``z`` [m] and time ``t`` [s]."""
        z = np.asarray(z, dtype=float)
        w = self.problem.wind
        if w is None:
            return np.zeros(z.shape + (3,))
        sp = w.scale * np.asarray(w.field.speed(z, t), dtype=float)
        unit = self._wind_unit if self._wind_unit is not None else w.unit(z)
        if sp.shape != z.shape:
            sp = np.broadcast_to(sp, z.shape)
        return sp[..., None] * unit

    def wind_rate(self, z, t: float) -> np.ndarray:
        """``du/dt`` (..., 3) [m/s^2] at fixed altitude."""
        z = np.asarray(z, dtype=float)
        w = self.problem.wind
        if self._steady:
            return np.zeros(z.shape + (3,))
        dt = np.asarray(w.field.time_derivative(z, t), dtype=float)
        return (w.scale * np.broadcast_to(dt, z.shape))[..., None] * w.unit(z)

    def aerostat_mass_kg(self, z: float) -> float:
        """Inertia of the aerostat ``m + m_gas(z) + C_a rho(z) Vol`` [kg]."""
        p = self.problem
        _, m_gas = p.aerostat_state(np.asarray(z, dtype=float))
        ae = p.aerostat
        rho = p.atmosphere.density(np.asarray(z, dtype=float))
        return float(ae.mass_kg + m_gas + ae.added_mass_coefficient * rho * ae.volume_m3)

    # ----------------------------------------------------------- aerostat loads
    def _aerostat(self, t: float, r, v, a, env=None):
        """Aerostat residual contribution ``M_a a - f_top`` (3,) and ``f_top`` (3,) [N] at
        position ``r``, velocity ``v`` and acceleration ``a`` (3,) [m, m/s, m/s^2];
        ``env`` the air density and wind ``(rho, u)`` at its altitude when known. Scalar
        arithmetic: the residual's per-call cost at small ``n``."""
        p = self.problem
        ae = p.aerostat
        z = float(r[2])
        B, m_gas = p.aerostat_state(z)
        B, m_gas = float(B), float(m_gas)
        if env is None:
            rho, u = float(p.atmosphere.density(z)), self.wind(z, t)
        else:
            rho, u = float(env[0]), env[1]
        rel = u - v
        speed = math.sqrt(float(rel[0] * rel[0] + rel[1] * rel[1] + rel[2] * rel[2]))
        if isinstance(ae.drag, ConstantDrag):
            cd = ae.drag.drag_coefficient
        else:
            mu = float(p.atmosphere.viscosity(z))
            cd = float(ae.drag.coefficient(np.asarray(
                reynolds_number(rho, speed, 2.0 * ae.radius_m, mu))))
        f = (0.5 * rho * cd * math.pi * ae.radius_m**2 * speed) * rel
        f[2] += B - (ae.mass_kg + m_gas) * p.gravity_m_s2
        vol = self._volume
        if not self._steady:
            f += ((1.0 + ae.added_mass_coefficient) * rho * vol) * self.wind_rate(z, t)
        Ma = ae.mass_kg + m_gas + ae.added_mass_coefficient * rho * vol
        return Ma * np.asarray(a, dtype=float) - f, f

    # -------------------------------------------------------------- tether drag
    def _drag(self, t, ra, rb, va, vb, L, Ld):
        """Consistent nodal drag loads (fa, fb) of elements (..., ne, 3)."""
        return element_drag_loads(self.problem.tether, ra, rb, va, vb, self.mesh.nodes[:-1],
                                  self.mesh.h, L, Ld, lambda z: self.wind(z, t),
                                  self.problem.atmosphere.density)

    @property
    def _has_drag(self) -> bool:
        return self.problem.tether.has_drag

    # --------------------------------------------------------------- evaluation
    def _evaluate(self, t: float, q, v, a, jac: bool, bilateral: bool = False):
        """Residual rows ``0..n`` (n + 1, 3) [N] (row 0 the winch), element tensions (n,)
        [N], with ``jac`` the block-tridiagonal ``(dR/da, dR/dv, dR/dq)`` of the free rows
        (else None), and the aerostat's load ``f_top`` (3,) [N].

        The element loop (elastic, Kelvin-Voigt, tether drag and their derivatives) is
        :meth:`_elements_numpy` or :meth:`_elements_compiled`; the inertia, transport and
        weight rows are NumPy products on the NumPy path and are added in the same
        compiled pass on the other (:func:`tetherdyn.nlkernels.add_inertia_and_weight`);
        the aerostat, the ground and the Jacobian's assembly are the same code for both."""
        n = self.n
        q = np.asarray(q, dtype=float).reshape(n, 3)
        v = np.asarray(v, dtype=float).reshape(n, 3)
        a = np.asarray(a, dtype=float).reshape(n, 3)
        L, Ld, Ldd = self.state_si(t)
        p = self.problem
        rho_a = p.tether.mass_per_length_kg_m
        disc = self.disc
        ell = L * self.mesh.h
        r = np.zeros((n + 1, 3))
        r[1:] = q
        rv = np.zeros((n + 1, 3))
        rv[1:] = v
        # inertia and transport: free rows, and row 0 (the winch); the tether weight
        mb = self._mass_basis
        m01, t01, c01 = self._row0
        w = p.weight_per_length_n_m
        coefq = None
        if self._kern is None:
            coefq = rho_a * (Ldd * disc.transport - (Ld * Ld / L) * disc.centrifugal)
            R = np.empty((n + 1, 3))
            R[1:] = (rho_a * (L * fem_matvec(mb, a) + 2.0 * Ld * fem_matvec(disc.transport, v))
                     + fem_matvec(coefq, q))
            R[0] = rho_a * (L * m01 * a[0] + 2.0 * Ld * t01 * v[0] + Ldd * t01 * q[0]
                            - (Ld * Ld / L) * c01 * q[0])
            F, T, Kq, Kv, env_top = self._elements_numpy(t, r, rv, L, Ld, jac, bilateral)
            R += F
            R[:-1, 2] += 0.5 * w * ell
            R[1:, 2] += 0.5 * w * ell
        else:   # the same rows added in place to the element forces, one compiled pass
            R, T, Kq, Kv, env_top = self._elements_compiled(t, r, rv, L, Ld, jac,
                                                            bilateral)
            self._kern.add_inertia_and_weight(R, q, v, a, mb, disc.transport,
                                              disc.centrifugal, rho_a, L, Ld, Ldd, m01,
                                              t01, c01, w, ell)
        # aerostat, ground
        Rtop, ftop = self._aerostat(t, q[-1], v[-1], a[-1], env_top)
        R[-1] += Rtop
        if self.has_ground_contact:
            R[1:, 2] -= self._ground_force(q, v, L)[0]
        if not jac:
            return R, T, None, ftop
        if coefq is None:
            coefq = rho_a * (Ldd * disc.transport - (Ld * Ld / L) * disc.centrifugal)
        A = _scalar_blocks(rho_a * L * mb)
        Bv = _scalar_blocks(2.0 * rho_a * Ld * disc.transport, Kv)
        Cq = _scalar_blocks(coefq, Kq)
        self._aerostat_blocks(t, q, v, a, A, Bv, Cq)
        self._ground_blocks(q, v, L, Bv, Cq)
        return R, T, (A, Bv, Cq), ftop

    def _elements_numpy(self, t: float, r, rv, L: float, Ld: float, jac: bool,
                        bilateral: bool):
        """The element loop in NumPy: ``(F, T, Kq, Kv, None)`` with the layout of
        :func:`tetherdyn.nlkernels.tether_forces` (``F`` internal force minus drag loads
        at the nodes ``0..n``; ``Kq``, ``Kv`` (3, n + 1, 3, 3) or None without ``jac``)."""
        ell = L * self.mesh.h
        F, K, T = internal_force(self.mesh.nodes, r, L, self._ea, bilateral=bilateral,
                                 slack_stiffness=True, jacobian=jac)
        cKV = self.internal_damping_n_s
        Cv = None
        if cKV > 0.0:
            _, _, dist, tt, stretch = element_geometry(self.mesh.nodes, r, L)
            taut = stretch > 1.0
            dv = rv[1:] - rv[:-1]
            rate = np.sum(tt * dv, axis=1) / ell - stretch * Ld / L
            Td = np.where(taut, cKV * rate, 0.0)
            Tdt = Td[:, None] * tt
            F[:-1] -= Tdt
            F[1:] += Tdt
            T = T + Td
            if jac:
                P = _EYE - tt[:, :, None] * tt[:, None, :]
                dTd = (cKV / ell)[:, None] * (np.einsum("eij,ej->ei", P, dv) / dist[:, None]
                                              - (Ld / L) * tt)
                Kd = tt[:, :, None] * dTd[:, None, :] + (Td / dist)[:, None, None] * P
                K = K + np.where(taut[:, None, None], Kd, 0.0)
                Cv = np.where(taut[:, None, None],
                              (cKV / ell)[:, None, None] * tt[:, :, None] * tt[:, None, :],
                              0.0)
        drag = self._has_drag
        ra, rb, va, vb = r[:-1], r[1:], rv[:-1], rv[1:]
        if drag:
            fa, fb = self._drag(t, ra, rb, va, vb, L, Ld)
            F[:-1] -= fa
            F[1:] -= fb
        if not jac:
            return F, T, None, None, None
        Kq = np.zeros((3,) + r.shape + (3,))
        Kv = np.zeros_like(Kq)
        _add_element(Kq, K)
        if Cv is not None:
            _add_element(Kv, Cv)
        if drag:
            # central differences in the 12 element unknowns (ra, rb, va, vb)
            dpos = 1e-6 * ell
            rel = np.linalg.norm(self.wind(0.5 * (ra[:, 2] + rb[:, 2]), t)
                                 - 0.5 * (va + vb), axis=1)
            dvel = 1e-6 * np.maximum(1.0, rel + abs(Ld))
            ne = ell.size
            pert = np.zeros((24, ne, 12))
            for k in range(12):
                step = dpos if k < 6 else dvel
                pert[2 * k, :, k] = step
                pert[2 * k + 1, :, k] = -step
            Fa, Fb = self._drag(t, ra[None] + pert[..., 0:3], rb[None] + pert[..., 3:6],
                                va[None] + pert[..., 6:9], vb[None] + pert[..., 9:12], L, Ld)
            steps = np.concatenate([np.tile(dpos, (6, 1)), np.tile(dvel, (6, 1))])  # (12, ne)
            da = (Fa[0::2] - Fa[1::2]) / (2.0 * steps[:, :, None])     # (12, ne, 3)
            db = (Fb[0::2] - Fb[1::2]) / (2.0 * steps[:, :, None])
            for target, k0 in ((Kq, 0), (Kv, 6)):
                target[0, :-1] -= np.transpose(da[k0:k0 + 3], (1, 2, 0))      # faa
                target[1, :-1] -= np.transpose(da[k0 + 3:k0 + 6], (1, 2, 0))  # fab
                target[2, :-1] -= np.transpose(db[k0:k0 + 3], (1, 2, 0))      # fba
                target[0, 1:] -= np.transpose(db[k0 + 3:k0 + 6], (1, 2, 0))   # fbb
        return F, T, Kq, Kv, None

    def _environment(self, t: float, r: np.ndarray, jac: bool):
        """Wind and air density, one vectorised call each: at the quadrature points for
        :func:`tetherdyn.nlkernels.tether_forces` ((5, nq, ne, 3) and (5, nq, ne), sets
        1-4 only with ``jac``; None without tether drag) and at the aerostat."""
        ztop = r[-1, 2:3]
        if not self._has_drag:
            return None, None, (self.problem.atmosphere.density(ztop)[0],
                                self.wind(ztop, t)[0])
        zq = quadrature_altitudes(r, 1e-6 * self.mesh.h * self.state_si(t)[0] if jac
                                  else None)
        zall = np.concatenate([zq.ravel(), ztop])
        u = self.wind(zall, t)
        rho = np.broadcast_to(self.problem.atmosphere.density(zall), zall.shape)
        m = zq.size
        return (np.ascontiguousarray(u[:m].reshape(zq.shape + (3,))),
                np.ascontiguousarray(rho[:m].reshape(zq.shape), dtype=float),
                (rho[m], u[m]))

    def _elements_compiled(self, t: float, r, rv, L: float, Ld: float, jac: bool,
                           bilateral: bool):
        """:meth:`_elements_numpy` by :func:`tetherdyn.nlkernels.tether_forces`, the
        environment evaluated once, vectorised (:meth:`_environment`); the last entry is
        the air density and wind at the aerostat."""
        tl = self.problem.tether
        drag = self._has_drag
        u, rho, env_top = self._environment(t, r, jac)
        if not drag:
            u, rho = _NO_ENV
        F, T, Kq, Kv = self._kern.tether_forces(
            r, rv, L * self.mesh.h, self.mesh.h, self.mesh.nodes[:-1], L, Ld, self._ea,
            self.internal_damping_n_s, bool(bilateral), bool(jac), drag, u, rho, _GS, _GW,
            tl.diameter_m, tl.normal_drag_coefficient, tl.tangential_drag_coefficient)
        return F, T, (Kq if jac else None), (Kv if jac else None), env_top

    @property
    def has_ground_contact(self) -> bool:
        """True when the penalty ground contact is on."""
        return self.ground_stiffness_n_m2 > 0.0

    def tributary_length_m(self, L: float) -> np.ndarray:
        """Unstretched length [m] each free node stands for (half of each adjacent
        element), at tether length ``L`` [m]."""
        ell = L * self.mesh.h
        out = 0.5 * ell.copy()
        out[:-1] += 0.5 * ell[1:]
        return out

    def _ground_force(self, q, v, L):
        """Upward ground force (n,) [N] on the free nodes, ``max(0, ell_j (k (-z_j) - c
        zdot_j))`` below ``z = 0`` (a ground pushes, never pulls: a node rising out of it
        faster than ``k (-z) / c`` feels none), and the weights (n,) [m]: ``ell_j`` where
        the force acts, 0 where it is off or clipped (its derivative there is 0)."""
        z = q[:, 2]
        f = self.tributary_length_m(L) * (-self.ground_stiffness_n_m2 * z
                                           - self.ground_damping_n_s_m2 * v[:, 2])
        active = (z < 0.0) & (f > 0.0)
        return np.where(active, f, 0.0), np.where(active, self.tributary_length_m(L), 0.0)

    def _ground_blocks(self, q, v, L, Bv, Cq) -> None:
        if self.has_ground_contact:
            _, w = self._ground_force(q, v, L)
            Cq[0][:, 2, 2] += w * self.ground_stiffness_n_m2
            Bv[0][:, 2, 2] += w * self.ground_damping_n_s_m2

    def ground_energy_j(self, t: float, q) -> float:
        """Elastic energy [J] of the penalty ground, ``sum 1/2 k ell_j z_j^2`` over the
        nodes below ``z = 0`` (0 without ground contact)."""
        q = np.asarray(q, dtype=float).reshape(self.n, 3)
        return self.energies(t, q, np.zeros_like(q))["ground"]

    def ground_force_n(self, t: float, q, v) -> np.ndarray:
        """Upward ground force (n,) [N] on each free node (0 off the ground)."""
        q = np.asarray(q, dtype=float).reshape(self.n, 3)
        v = np.asarray(v, dtype=float).reshape(self.n, 3)
        if not self.has_ground_contact:
            return np.zeros(self.n)
        return self._ground_force(q, v, self.state_si(t)[0])[0]

    def _aerostat_blocks(self, t, q, v, a, A, Bv, Cq) -> None:
        """Add the aerostat's mass and load derivatives to the last diagonal blocks."""
        # aerostat: mass, and central differences in its altitude (its loads depend on
        # the position only through it) and its velocity
        z = float(q[-1, 2])
        A[0][-1] += self.aerostat_mass_kg(z) * _EYE
        dz = 1e-4 * max(1.0, 1e-3 * abs(z))
        dvv = 1e-6 * max(1.0, float(np.linalg.norm(self.wind(z, t) - v[-1])))
        rs = np.tile(q[-1], (8, 1))
        vs = np.tile(v[-1], (8, 1))
        rs[0, 2] += dz
        rs[1, 2] -= dz
        for k in range(3):
            vs[2 + 2 * k, k] += dvv
            vs[3 + 2 * k, k] -= dvv
        Rs = np.array([self._aerostat(t, rs[k], vs[k], a[-1])[0] for k in range(8)])
        Cq[0][-1][:, 2] += (Rs[0] - Rs[1]) / (2 * dz)
        Bv[0][-1] += ((Rs[2::2] - Rs[3::2]) / (2 * dvv)).T

    # ------------------------------------------------------------------ interface
    def residual(self, t: float, q, v, a) -> np.ndarray:
        """Residual (n, 3) [N] of the free nodes at time ``t`` [s]."""
        R, _, _, _ = self._evaluate(t, q, v, a, False)
        return R[1:]

    def jacobian(self, t: float, q, v, cm: float, cg: float, ck: float, a=None) -> np.ndarray:
        """``cm dR/da + cg dR/dv + ck dR/dq`` in banded storage (11, 3n), interleaved.

        ``a`` (default 0) enters only through the altitude dependence of the aerostat's
        added mass and gas mass."""
        a = np.zeros((self.n, 3)) if a is None else a
        _, _, (A, B, C), _ = self._evaluate(t, q, v, a, True)
        parts = [cm * A[i] + cg * B[i] + ck * C[i] for i in range(3)]
        return blocks_to_banded(*parts)

    def residual_and_jacobian(self, t, q, v, a, cm, cg, ck, bilateral: bool = False):
        """Residual (n, 3), banded Jacobian combination and element tensions, one pass.

        ``bilateral``: elements carry compression ``EA eps < 0`` too (a smooth problem
        for Newton's first iterations; equal to the true one when all stay taut)."""
        R, T, (A, B, C), _ = self._evaluate(t, q, v, a, True, bilateral)
        parts = [cm * A[i] + cg * B[i] + ck * C[i] for i in range(3)]
        return R[1:], blocks_to_banded(*parts), T

    def residual_and_tangent(self, t: float, q, v, a, bilateral: bool = False):
        """Residual (n, 3) [N], the tangent ``Matrices(dR/da, dR/dv, dR/dq)`` (each banded
        (11, 3n), SI) and the element tensions [N], one pass (``bilateral`` as
        :meth:`residual_and_jacobian`)."""
        R, T, (A, B, C), _ = self._evaluate(t, q, v, a, True, bilateral)
        return R[1:], Matrices(blocks_to_banded(*A), blocks_to_banded(*B),
                               blocks_to_banded(*C)), T

    def residual_and_tension(self, t: float, q, v, a, bilateral: bool = False):
        """Residual (n, 3) [N] and element tensions (n,) [N] (no Jacobian)."""
        R, T, _, _ = self._evaluate(t, q, v, a, False, bilateral)
        return R[1:], T

    def tangent(self, t: float, q, v, a=None) -> Matrices:
        """``M = dR/da``, ``G = dR/dv``, ``K = dR/dq`` (each banded (11, 3n), SI)."""
        a = np.zeros((self.n, 3)) if a is None else a
        _, _, (A, B, C), _ = self._evaluate(t, q, v, a, True)
        return Matrices(blocks_to_banded(*A), blocks_to_banded(*B), blocks_to_banded(*C))

    # ---------------------------------------------------------------- diagnostics
    def diagnostics(self, t: float, q, v, a, *, with_energies: bool = True) -> Diagnostics:
        """Tensions, winch reaction, winch tension and angle, energies of one state
        (``with_energies=False``: ``energies_j`` left empty, for the event checks)."""
        q = np.asarray(q, dtype=float).reshape(self.n, 3)
        v = np.asarray(v, dtype=float).reshape(self.n, 3)
        R, T, _, _ = self._evaluate(t, q, v, a, False)
        pull = -R[0]
        Tb, own, angle = winch_state(pull, q[0], self.state_si(t)[1],
                                     self.problem.tether.mass_per_length_kg_m, self._ea)
        return Diagnostics(T, pull, float(Tb), float(own[2]), float(angle),
                           self.energies(t, q, v) if with_energies else {})

    def energies(self, t: float, q, v) -> dict[str, float]:
        """Energies [J] of a state: ``kinetic`` (frame velocity ``r_t``, with the mass
        lumping), ``gravity``, ``buoyancy``, ``elastic``, ``ground`` (penalty contact),
        their ``total``, and ``material_kinetic`` (:meth:`material_kinetic_energy_j`,
        not in the total)."""
        q = np.asarray(q, dtype=float).reshape(1, self.n, 3)
        v = np.asarray(v, dtype=float).reshape(1, self.n, 3)
        return {k: float(x[0]) for k, x in self.energies_of_states(
            np.array([float(t)]), q, v).items()}

    def energies_of_states(self, time_s, q, v) -> dict[str, np.ndarray]:
        """:meth:`energies` of many states at once: ``time_s`` (nt,) [s], positions and
        velocities (nt, n, 3); each entry (nt,) [J]."""
        ts = np.asarray(time_s, dtype=float).reshape(-1)
        nt = ts.size
        q = np.asarray(q, dtype=float).reshape(nt, self.n, 3)
        v = np.asarray(v, dtype=float).reshape(nt, self.n, 3)
        L, Ld, _ = (np.asarray(x, dtype=float).reshape(nt)
                    for x in self.deployment.state_si(ts))
        p = self.problem
        rho_a = p.tether.mass_per_length_kg_m
        h = self.mesh.h
        z = q[:, -1, 2]
        mb = self._mass_basis
        mv = mb[1][None, :, None] * v
        mv[:, :-1] += mb[0, 1:][None, :, None] * v[:, 1:]
        mv[:, 1:] += mb[2, :-1][None, :, None] * v[:, :-1]
        _, m_gas = p.aerostat_state(z)
        rho = p.atmosphere.density(z)
        ae = p.aerostat
        Ma = ae.mass_kg + m_gas + ae.added_mass_coefficient * rho * ae.volume_m3
        top_kin = 0.5 * Ma * np.sum(v[:, -1] * v[:, -1], axis=-1)
        kin = 0.5 * rho_a * L * np.sum(v * mv, axis=(1, 2)) + top_kin
        # gravity: tether (consistent: int w L z dzeta with linear z) and aerostat
        zz = np.concatenate([np.zeros((nt, 1)), q[:, :, 2]], axis=1)
        w = p.weight_per_length_n_m
        grav = w * L * np.sum(0.5 * h * (zz[:, :-1] + zz[:, 1:]), axis=1)
        grav = grav + (ae.mass_kg + m_gas) * p.gravity_m_s2 * z
        zb = 0.5 * z[:, None] * (_BX + 1.0)
        B, _ = p.aerostat_state(zb)
        buoy = -0.5 * z * np.sum(_BW * np.asarray(B, dtype=float), axis=1)
        r = np.concatenate([np.zeros((nt, 1, 3)), q], axis=1)
        d = np.diff(r, axis=1)
        ell = L[:, None] * h
        eps = np.maximum(np.linalg.norm(d, axis=-1) / ell - 1.0, 0.0)
        elastic = 0.5 * self._ea * np.sum(ell * eps * eps, axis=1)
        ground = np.zeros(nt)
        if self.has_ground_contact:
            zg = np.minimum(q[:, :, 2], 0.0)
            trib = 0.5 * ell.copy()
            trib[:, :-1] += 0.5 * ell[:, 1:]
            ground = 0.5 * self.ground_stiffness_n_m2 * np.sum(trib * zg * zg, axis=1)
        # material velocity V = r_t + c r_zeta at the Gauss points (exact: quadratic)
        rv = np.concatenate([np.zeros((nt, 1, 3)), v], axis=1)
        sv = _GS[None, :, None, None]
        zq = self.mesh.nodes[:-1] + _GS[:, None] * h                    # (nq, ne)
        cq = (1.0 - zq)[None] * (Ld / L)[:, None, None] / h             # (nt, nq, ne)
        Vq = (1.0 - sv) * rv[:, None, :-1] + sv * rv[:, None, 1:] + cq[..., None] * d[:, None]
        mat = 0.5 * rho_a * L * np.sum(_GW[None, :, None] * h * np.sum(Vq * Vq, axis=-1),
                                       axis=(1, 2)) + top_kin
        total = kin + grav + buoy + elastic + ground
        return {"kinetic": kin, "gravity": grav, "buoyancy": buoy, "elastic": elastic,
                "ground": ground, "total": total, "material_kinetic": mat}

    def material_kinetic_energy_j(self, t: float, q, v) -> float:
        """Kinetic energy [J] on the *material* velocity ``V = r_t + c r_zeta``
        (``c = (1 - zeta) Ldot / L``): ``1/2 int rhoA |V|^2 dsigma`` of the FE fields
        (exact: 3-point Gauss on the quadratic integrand) plus ``1/2 M_a |r_t|^2`` of the
        aerostat (``c = 0`` there). The energy the pay-out balance
        (:meth:`payout_power_w`) is written for; equal to ``energies()["kinetic"]`` at
        fixed length with consistent mass."""
        return self.energies(t, q, v)["material_kinetic"]

    def payout_power_w(self, t: float, q, v, a) -> dict[str, float]:
        """The energy flows [W] at the winch during pay-out.

        ``winch``: the power of the winch tension on the material leaving the winch,
        ``-T_b Ldot (1 + eps_b)``; ``kinetic_inflow`` ``Ldot 1/2 rhoA Ldot^2 (1 +
        eps_b)^2`` and ``elastic_inflow`` ``Ldot 1/2 EA eps_b^2``: the energy the new
        material carries in; ``total`` their sum. ``T_b`` from the winch reaction
        (:meth:`diagnostics`), ``eps_b = T_b / EA``. With the tether's and aerostat's
        drag off, no Kelvin-Voigt damping and no node in ground contact, ``d/dt
        (material kinetic + gravity + buoyancy + elastic) = total`` for the continuum
        (the semi-discrete residual falls at second order in the element size). With
        nodes on the penalty ground it does not close, ground energy included or not:
        the ground damping dissipates (``c ell_j zdot_j^2`` where the force is on),
        and the penalty energy ``1/2 k ell_j z_j^2`` also changes through ``d ell_j/dL
        Ldot`` (the tributary lengths grow with ``L``), a term none of these flows
        carries."""
        L, Ld, _ = self.state_si(t)
        d = self.diagnostics(t, q, v, a, with_energies=False)
        rho_a = self.problem.tether.mass_per_length_kg_m
        Tb = float(d.winch_tension_n)
        eps_b = Tb / self._ea
        winch = -Tb * Ld * (1.0 + eps_b)
        kin = Ld * 0.5 * rho_a * Ld * Ld * (1.0 + eps_b) ** 2
        ela = Ld * 0.5 * self._ea * eps_b * eps_b
        return {"winch": winch, "kinetic_inflow": kin, "elastic_inflow": ela,
                "total": winch + kin + ela}

    # -------------------------------------------------------------- initial state
    def quasi_static_state(self, t: float | None = None, *, guess=None,
                           xtol: float = 1e-12, max_iter: int = 30):
        """The quasi-static state at ``t`` [s] (default the start): ``(q, v)`` (n, 3).

        The equilibrium family followed along ``L(t)`` with the self-similar family
        derivative ``R_L = R / L`` (exact in zero wind): ``v = Ldot q / L``,
        ``a = Lddot q / L``. Started from :func:`~tetherdyn.statics.payout_state` (or
        ``guess``: positions (n, 3) or (n+1, 3), or an Equilibrium) on the same mesh and
        polished by Newton on this model's residual (so it is an exact discrete
        equilibrium of these equations, mass lumping and damping included).
        """
        t = self.horizon_s[0] if t is None else float(t)
        L, Ld, Ldd = self.state_si(t)
        if guess is None:
            eq = payout_state(self.problem, L, Ld, Ldd, mesh=self.mesh, kernels=self.kernels)
            if eq.touchdown:
                raise InputError(f"quasi-static state at L = {L:g} m is past touchdown")
            q = eq.position_m[1:].copy()
        elif isinstance(guess, Equilibrium):
            q = guess.position_m[1:] * (L / guess.length_m)
        else:
            g = np.asarray(guess, dtype=float)
            q = (g[1:] if g.shape[0] == self.n + 1 else g).copy()
        cg, cm = Ld / L, Ldd / L
        # compression allowed until converged (a guess with a slack element has no
        # lateral stiffness there), then the true slack law, as the time steps do
        bilateral = True
        for _ in range(max_iter):
            R, J, T = self.residual_and_jacobian(t, q, cg * q, cm * q, cm, cg, 1.0,
                                                 bilateral)
            dq = solve_banded((KL, KU), J, -R.ravel(), check_finite=False).reshape(-1, 3)
            q = q + dq
            if float(np.max(np.abs(dq))) <= xtol * L:
                if bilateral and np.any(T < 0.0):
                    bilateral = False
                    continue
                return q, cg * q
        raise InputError(f"quasi-static state at t = {t:g} s: Newton did not converge")

    def as_attrs(self) -> dict[str, object]:
        """Model inputs for result attributes."""
        p = self.problem
        return {"model": "nonlinear", "n_elements": self.n,
                "lumped_mass": int(self.lumped_mass),
                "axial_stiffness_n": self._ea,
                "internal_damping_n_s": self.internal_damping_n_s,
                "ground_stiffness_n_m2": self.ground_stiffness_n_m2,
                "ground_damping_n_s_m2": self.ground_damping_n_s_m2,
                "tether_diameter_m": p.tether.diameter_m,
                "wind": "none" if p.wind is None else p.wind.describe(),
                "atmosphere": p.atmosphere.describe(),
                "lift": type(p.aerostat.lift).__name__,
                "aerostat_drag": p.aerostat.drag.describe(),
                "added_mass_coefficient": p.aerostat.added_mass_coefficient}
