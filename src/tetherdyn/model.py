"""The model object: a tether of changing length, its aerostat and the loads on it.

:class:`Tether` joins a deployment (system and length history), a discretization and
the loads on the aerostat (:class:`TipLoad`: added mass, damping, force), and the mass
lumping. It is the one place where the finite-element matrices of an instant are formed
(:meth:`Tether.matrices_nondim`), and what every analysis takes: ``simulate``,
``eigenvalues``, ``critical_time``, the initial states, the one-mode comparison, the
frequency sweep, the case study. ``Scenario.build()`` returns one.

Inputs and attributes are SI (kg, N s/m, N, s); the engine below works in the paper's
nondimensional variables (:mod:`tetherdyn.system`) and names them so.

The model interface
-------------------
The integrators (:mod:`tetherdyn.integrate`) and the stability analysis
(:mod:`tetherdyn.stability`) talk to a model only through these members; a second model
(the nonlinear tether) implements the same ones.

``system``, ``deployment``, ``disc``
    The :class:`~tetherdyn.system.System` (scales), the
    :class:`~tetherdyn.deployment.Deployment` and the
    :class:`~tetherdyn.fem.Discretization`.
``n``
    Unknowns per column (the free nodes; the last is the aerostat).
``linear``
    ``True``: the semi-discrete equations are ``M(t) q'' + G(t) q' + K(t) q = f(t)``
    with ``f`` on the aerostat only. A nonlinear model sets ``False`` and adds
    ``residual(t, q, v, a)`` and ``tangent(t, q, v) -> Matrices``; implicit steppers then
    iterate Newton's method on the residual with the tangent's combination as the
    Jacobian (for a linear model one iteration is exact, which is what they do now).
``lumped_mass``
    Whether the string mass is row-sum lumped.
``state_nondim(t)``
    ``(l, ldot, lddot)`` as floats at one nondimensional instant.
``matrices_nondim(t)``
    :class:`~tetherdyn.fem.Matrices` ``M, G, K`` (banded ``(..., 3, n)``) at one or many
    instants; for a nonlinear model the linearisation about its quasi-static state.
``combine_nondim(t, weights)``
    The linear combinations ``sum_j w[r, j, 0] M(t_j) + w[r, j, 1] G(t_j) +
    w[r, j, 2] K(t_j)`` for rows ``r`` (shape ``(rows, 3, n)``): the steppers' stage
    and step matrices, in one product.
``combine_parts_nondim(t, weights)`` (optional)
    The same as two factors ``(coef, basis)``, ``coef @ basis``, for the compiled
    kernels; a model without it is served through ``combine_nondim``.
``kernel_parts_nondim()`` (optional)
    What a compiled kernel needs to form the per-instant coefficients and the stage
    matrices itself (:meth:`Tether.kernel_parts_nondim`); ``None`` where it cannot (then
    ``instant_coefficients_nondim(t)`` gives the coefficients of the instants).
``tip_force_nondim(t)``
    Force on the aerostat's unknown: ``0.0`` or an array broadcastable to ``(k,)``.
``tip_forces_nondim(t, columns)`` (optional)
    The same at many instants: ``None`` (no force) or an array ``(len(t), columns)``;
    one vectorised call where the force function offers it (``force_n.many``).
``tip_mass_nondim``
    Mass of the aerostat's lateral motion (aerostat plus added mass).
"""

from __future__ import annotations

import bisect
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from .deployment import Deployment
from .errors import InputError, require_finite
from .fem import Discretization, Matrices, Mesh, discretize, matrices, stiffness_coefficients
from .system import System

__all__ = ["TipLoad", "Tether", "AlongDeployment"]


@dataclass(frozen=True)
class TipLoad:
    """Loads on the aerostat's lateral motion, SI.

    Attributes
    ----------
    added_mass_kg:
        Extra mass on the aerostat's lateral motion [kg] (added air mass); constant.
    damping_n_s_m:
        Lateral damping coefficient [N s/m]: a number, or a function of time [s].
    force_n:
        Lateral force on the aerostat [N] as a function of time [s], returning a scalar
        or an array of shape ``(k,)`` (one value per column of a batched run).
    """

    added_mass_kg: float = 0.0
    damping_n_s_m: float | Callable[[float], float] = 0.0
    force_n: Callable[[float], np.ndarray | float] | None = None

    def __post_init__(self) -> None:
        m = require_finite("added_mass_kg", self.added_mass_kg)
        if m < 0:
            raise InputError(f"added_mass_kg must be non-negative, got {m:g} kg")
        object.__setattr__(self, "added_mass_kg", m)
        if not callable(self.damping_n_s_m):
            object.__setattr__(self, "damping_n_s_m",
                               require_finite("damping_n_s_m", self.damping_n_s_m))
        if self.force_n is not None and not callable(self.force_n):
            raise InputError("force_n must be a function of time [s] or None")


@dataclass(frozen=True, eq=False)
class Tether:
    """A deploying tether with its aerostat: the linear small-deflection model.

    Parameters
    ----------
    deployment:
        The length history (it carries the :class:`~tetherdyn.system.System`).
    mesh:
        A :class:`~tetherdyn.fem.Mesh`, a :class:`~tetherdyn.fem.Discretization` or a
        number of uniform elements (at least 2).
    lumped_mass:
        Row-sum lumped string mass (the paper's choice) instead of consistent mass.
    load:
        Added mass, damping and force on the aerostat (:class:`TipLoad`, SI).
    """

    deployment: Deployment
    mesh: Mesh | Discretization | int = 50
    lumped_mass: bool = False
    load: TipLoad = field(default_factory=TipLoad)
    disc: Discretization = field(init=False, repr=False)

    linear = True

    def __post_init__(self) -> None:
        if not isinstance(self.deployment, Deployment):
            raise InputError("Tether: deployment must be a Deployment (see "
                             "tetherdyn.constant_rate, start_cruise_stop, ...)")
        if not isinstance(self.load, TipLoad):
            raise InputError("Tether: load must be a TipLoad")
        disc = discretize(self.mesh)
        if disc.n < 2:
            raise InputError(f"Tether: needs at least 2 elements, got {disc.n}")
        object.__setattr__(self, "disc", disc)
        object.__setattr__(self, "mesh", disc.mesh)
        object.__setattr__(self, "lumped_mass", bool(self.lumped_mass))
        s = self.system
        ld = self.load
        object.__setattr__(self, "_tip_added", float(s.mass_to_nondim(ld.added_mass_kg)))
        object.__setattr__(self, "_Ft", s.Ft)
        object.__setattr__(self, "_mt", s.mt)
        if callable(ld.damping_n_s_m):
            object.__setattr__(self, "_damping_const", None)
        else:
            object.__setattr__(self, "_damping_const",
                               float(s.damping_to_nondim(ld.damping_n_s_m)))
        n = disc.n
        base = disc.lumped_mass if self.lumped_mass else disc.mass
        tip = np.zeros((3, n))
        tip[1, -1] = 1.0                                 # unit entry at the aerostat (n, n)
        # basis order: mass, transport, centrifugal, stiffness, weight, tip
        basis = np.stack([base, disc.transport, disc.centrifugal, disc.stiffness,
                          disc.weight, tip]).reshape(6, 3 * n)
        basis.setflags(write=False)
        object.__setattr__(self, "_basis", basis)
        pp = self.deployment.ppoly
        c = pp.c
        deg = c.shape[0] - 1
        d1 = [(deg - p) * c[p] for p in range(deg)]
        d2 = [(deg - 1 - p) * d1[p] for p in range(deg - 1)] if deg >= 1 else []
        object.__setattr__(self, "_x", [float(v) for v in pp.x])
        object.__setattr__(self, "_c0", [tuple(float(v) for v in c[:, i])
                                         for i in range(c.shape[1])])
        object.__setattr__(self, "_c1", [tuple(float(d[i]) for d in d1)
                                         for i in range(c.shape[1])])
        object.__setattr__(self, "_c2", [tuple(float(d[i]) for d in d2)
                                         for i in range(c.shape[1])])
        # the same coefficients for the compiled kernels: (3, pieces, deg + 1), the
        # derivatives' padded in front with zeros (Horner's rule gives the same floats)
        kc = np.zeros((3, c.shape[1], deg + 1))
        for r, cs in enumerate((self._c0, self._c1, self._c2)):
            for i, row in enumerate(cs):
                if row:
                    kc[r, i, deg + 1 - len(row):] = row
        kx = np.array(self._x)
        kpar = np.array([s.Ft, s.mt, self.tip_mass_nondim,
                         np.nan if self._damping_const is None else self._damping_const])
        for a in (kc, kx, kpar):
            a.setflags(write=False)
        object.__setattr__(self, "_kernel_parts",
                           None if self._damping_const is None else (basis, kx, kc, kpar))

    # ------------------------------------------------------------------ SI views
    @property
    def system(self) -> System:
        """The aerostat and tether parameters."""
        return self.deployment.system

    @property
    def elements(self) -> int:
        """Number of elements (= unknowns per column)."""
        return self.disc.n

    @property
    def n(self) -> int:
        """Unknowns per column (the free nodes; the last is the aerostat)."""
        return self.disc.n

    @property
    def horizon_s(self) -> tuple[float, float]:
        """Start and end of the deployment [s]."""
        t0, t1 = self.deployment.horizon_nondim
        s = self.system
        return float(s.time_to_si(t0)), float(s.time_to_si(t1))

    def with_mesh(self, mesh: Mesh | Discretization | int) -> Tether:
        """The same tether on another mesh."""
        return replace(self, mesh=mesh)

    def with_load(self, load: TipLoad) -> Tether:
        """The same tether with other loads on the aerostat."""
        return replace(self, load=load)

    def with_deployment(self, deployment: Deployment) -> Tether:
        """The same tether along another length history."""
        return replace(self, deployment=deployment)

    def as_attrs(self) -> dict[str, object]:
        """Model inputs for result attributes."""
        ld = self.load
        return {"n_elements": self.n, "lumped_mass": int(self.lumped_mass),
                "tip_added_mass_kg": ld.added_mass_kg,
                "tip_damping_n_s_m": (ld.damping_n_s_m if not callable(ld.damping_n_s_m)
                                      else "time-dependent")}

    # ---------------------------------------------------- nondimensional engine
    @property
    def tip_mass_nondim(self) -> float:
        """Mass of the aerostat's lateral motion, aerostat plus added mass, ``/(rhoA L0)``."""
        return self._mt + self._tip_added

    @property
    def tip_added_mass_nondim(self) -> float:
        """Added mass on the aerostat's lateral motion, ``/(rhoA L0)``."""
        return self._tip_added

    def state_nondim(self, t: float) -> tuple[float, float, float]:
        """``(l, ldot, lddot)`` at one nondimensional time, in plain floats.

        The same piecewise polynomial as :meth:`Deployment.state` (end pieces
        extrapolated, as ``PPoly`` does), by Horner's rule on coefficients unpacked once:
        about 0.6 us against 11 us for three ``PPoly`` calls (the steppers need it at
        every stage time).
        """
        x = self._x
        i = bisect.bisect_right(x, t) - 1
        nint = len(self._c0)
        i = 0 if i < 0 else (nint - 1 if i >= nint else i)
        tau = t - x[i]
        out = []
        for cs in (self._c0[i], self._c1[i], self._c2[i]):
            y = 0.0
            for a in cs:
                y = y * tau + a
            out.append(y)
        return out[0], out[1], out[2]

    def tip_forces_nondim(self, t, columns: int = 1) -> np.ndarray | None:
        """:meth:`tip_force_nondim` at the instants ``t``: ``None`` without a force, else
        an array ``(len(t), columns)``. A force function with a ``many`` attribute (the
        wind loads of :func:`tetherdyn.wind.tip_load`) is called once for all instants
        (``many(times_s)`` returning ``(len(t),)`` or ``(len(t), columns)``)."""
        force = self.load.force_n
        if force is None:
            return None
        many = getattr(force, "many", None)
        out = np.empty((len(t), columns))
        if many is None:
            for i, tj in enumerate(t):
                out[i] = self.tip_force_nondim(tj, columns)
            return out
        s = self.system
        f = np.asarray(many(s.time_to_si(np.asarray(t, dtype=float))), dtype=float)
        f = f.reshape(len(t), -1) / s.force_scale
        if f.shape[1] not in (1, columns):
            raise InputError(f"load.force_n returned {f.shape[1]} columns; expected 1 or "
                             f"{columns}")
        out[:] = f
        return out

    def tip_damping_nondim(self, t: float) -> float:
        """Lateral damping on the aerostat at nondimensional time ``t``."""
        if self._damping_const is not None:
            return self._damping_const
        s = self.system
        return float(s.damping_to_nondim(self.load.damping_n_s_m(float(s.time_to_si(t)))))

    def tip_force_nondim(self, t: float, columns: int = 1):
        """Lateral force on the aerostat at nondimensional ``t``, divided by ``F``:
        ``0.0`` or an array broadcastable to ``(columns,)``."""
        if self.load.force_n is None:
            return 0.0
        s = self.system
        f = np.asarray(self.load.force_n(float(s.time_to_si(t))), dtype=float) / s.force_scale
        if f.ndim > 1 or (f.ndim == 1 and f.size not in (1, columns)):
            raise InputError(f"load.force_n returned shape {f.shape}; expected a scalar or "
                             f"({columns},)")
        return f

    def _weights(self, t: float) -> tuple[float, float, float, float, float, float, float]:
        """Basis coefficients at ``t``: ``l`` (mass), ``2 ldot`` (transport in G), the four
        stiffness coefficients of :func:`~tetherdyn.fem.stiffness_coefficients` and the
        tip damping."""
        ell, ld, ldd = self.state_nondim(t)
        k0, k1, k2, k3 = stiffness_coefficients(ell, ld, ldd, self._Ft, self._mt)
        d = self._damping_const
        return ell, 2.0 * ld, k0, k1, k2, k3, d if d is not None else self.tip_damping_nondim(t)

    def instant_coefficients_nondim(self, t) -> np.ndarray:
        """The per-instant coefficients ``(l, 2 ldot, k0, k1, k2, k3, tip damping)`` of
        the basis matrices at the instants ``t``, shape ``(len(t), 7)`` (what the
        compiled kernels form the stage matrices from, with the tip mass)."""
        return np.array([self._weights(tj) for tj in t]).reshape(len(t), 7)

    def kernel_parts_nondim(self):
        """``(basis, breaks, poly, params)`` for the compiled kernels, or ``None`` when
        the tip damping depends on time (then :meth:`instant_coefficients_nondim`).

        ``basis`` (6, 3 n) as in :meth:`combine_parts_nondim`; ``breaks`` and ``poly``
        (3, pieces, deg + 1) the deployment polynomial of :meth:`state_nondim` (value,
        first and second derivative, Horner coefficients per piece); ``params`` ``(Ft,
        mt, tip mass, tip damping)``. A kernel evaluating these gives the same floats as
        :meth:`combine_parts_nondim` (read-only arrays).
        """
        return self._kernel_parts

    def combine_nondim(self, t, rows) -> np.ndarray:
        """Linear combinations of ``M, G, K`` at instants ``t`` (nondimensional).

        ``rows[r]`` is a sequence of terms ``(j, cm, cg, ck)``: row ``r`` of the result is
        ``sum cm M(t_j) + cg G(t_j) + ck K(t_j)`` over its terms. Returns banded
        ``(rows, 3, n)``, formed by one product with the constant basis matrices (the
        steppers' hot path: plain floats until that product).
        """
        coef, basis = self.combine_parts_nondim(t, rows)
        return coef.dot(basis).reshape(len(rows), 3, self.n)

    def combine_parts_nondim(self, t, rows) -> tuple[np.ndarray, np.ndarray]:
        """The two factors of :meth:`combine_nondim`: ``(coef, basis)`` with
        ``combine_nondim(t, rows) == (coef @ basis).reshape(rows, 3, n)``.

        ``coef`` (rows, 6) the weights of the constant basis matrices (mass, transport,
        centrifugal, stiffness, weight, aerostat entry), ``basis`` (6, 3 n) those matrices
        in banded storage (read-only). For the compiled kernels
        (:mod:`tetherdyn.kernels`), which form the product themselves.
        """
        tm = self.tip_mass_nondim
        coefs = [self._weights(tj) for tj in t]
        out: list[float] = []        # flat: np.array of a flat list is the cheapest
        for terms in rows:
            if len(terms) == 1:      # the common case: one instant per row
                j, cm, cg, ck = terms[0]
                ell, g, k0, k1, k2, k3, d = coefs[j]
                out.extend((cm * ell, cg * g + ck * k0, ck * k1, ck * k2, ck * k3,
                            cm * tm + cg * d))
                continue
            r0 = r1 = r2 = r3 = r4 = r5 = 0.0
            for j, cm, cg, ck in terms:
                ell, g, k0, k1, k2, k3, d = coefs[j]
                r0 += cm * ell
                r1 += cg * g + ck * k0
                r2 += ck * k1
                r3 += ck * k2
                r4 += ck * k3
                r5 += cm * tm + cg * d
            out.extend((r0, r1, r2, r3, r4, r5))
        return np.array(out).reshape(len(rows), 6), self._basis

    def matrices_nondim(self, t) -> Matrices:
        """``M, G, K`` (banded ``(..., 3, n)``) at nondimensional time(s) ``t``.

        ``M`` includes the aerostat and its added mass, ``G`` the tip damping; see
        :func:`tetherdyn.fem.matrices` for the forms.
        """
        t_arr = np.asarray(t, dtype=float)
        ell, ld, ldd = self.deployment.state_nondim(t_arr)
        s = self.system
        if self._damping_const is not None:
            damping = self._damping_const
        else:
            damping = np.vectorize(self.tip_damping_nondim, otypes=[float])(t_arr)
        return matrices(self.disc, ell, ld, ldd, s.Ft, s.mt, lumped_mass=self.lumped_mass,
                        tip_added_mass=self._tip_added, tip_damping=damping)

    def matrices(self, time_s) -> Matrices:
        """``M, G, K`` of the nondimensional equation at time(s) ``time_s`` [s]."""
        return self.matrices_nondim(self.system.time_to_nondim(np.asarray(time_s, float)))

    def check_times_s(self, time_s) -> np.ndarray:
        """Times [s] inside the deployment, as nondimensional times (or a clear error)."""
        t = np.asarray(time_s, dtype=float)
        if not np.all(np.isfinite(t)):
            raise InputError("times must be finite numbers of seconds")
        return self.deployment.check_times_nondim(self.system.time_to_nondim(t))


class AlongDeployment:
    """Mixin of results sampled along a deployment: given ``tether`` and ``t_nondim``
    (the instants), the deployment's state there in SI and nondimensional."""

    tether: Tether
    t_nondim: np.ndarray

    @property
    def system(self) -> System:
        """The system of the result."""
        return self.tether.system

    @property
    def deployment(self) -> Deployment:
        """The length history of the result."""
        return self.tether.deployment

    @property
    def disc(self) -> Discretization:
        """The discretization of the result."""
        return self.tether.disc

    @property
    def time_s(self) -> np.ndarray:
        """The instants [s] (nt,)."""
        return self.system.time_to_si(self.t_nondim)

    @property
    def length_nondim(self) -> np.ndarray:
        """``l`` at the instants (nt,)."""
        return np.asarray(self.deployment.length_nondim(self.t_nondim))

    @property
    def rate_nondim(self) -> np.ndarray:
        """``ldot`` at the instants (nt,)."""
        return np.asarray(self.deployment.rate_nondim(self.t_nondim))

    @property
    def acceleration_nondim(self) -> np.ndarray:
        """``lddot`` at the instants (nt,)."""
        return np.asarray(self.deployment.acceleration_nondim(self.t_nondim))

    @property
    def length_m(self) -> np.ndarray:
        """Tether length = aerostat elevation [m] (nt,)."""
        return self.system.length_to_si(self.length_nondim)

    @property
    def rate_m_s(self) -> np.ndarray:
        """Deployment rate [m/s] (nt,)."""
        return self.system.rate_to_si(self.rate_nondim)

    @property
    def acceleration_m_s2(self) -> np.ndarray:
        """Deployment acceleration [m/s^2] (nt,)."""
        return self.system.acceleration_to_si(self.acceleration_nondim)
