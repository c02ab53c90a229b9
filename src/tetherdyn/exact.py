"""Closed-form reference solutions of the fixed-length heavy tether.

Used by the tests and benchmarks as references independent of the finite elements.

Natural frequencies (fixed length, no deployment). In the mapped variables of paper
eq. 11 with ``ldot = lddot = 0`` the tether obeys::

    l eta_tt = (T eta_z)_z,    T(z) = 1/l - (1 - z)/Ft,
    eta(0) = 0,                (mt + ma) eta_tt + (1/l) eta_z = 0  at z = 1,

with ``ma`` an optional added mass on the aerostat. Writing ``s = T(z)``
(``ds/dz = 1/Ft``) and ``eta = phi(z) exp(i omega tbar)`` the mode equation becomes
``(s phi_s)_s + k^2 phi = 0`` with ``k = omega sqrt(l) Ft``: Bessel's equation of order 0
in ``u = 2 k sqrt(s)``. The mode vanishing at the base ``s0 = T(0)`` is::

    phi = J0(u) Y0(u0) - Y0(u) J0(u0),      u0 = 2 k sqrt(s0),  u1 = 2 k sqrt(1/l),

and the aerostat condition ``-(mt + ma) k^2 phi(s1) + Ft phi_s(s1) = 0`` gives the
characteristic equation::

    (mt + ma) k [J0(u1) Y0(u0) - Y0(u1) J0(u0)] + Ft sqrt(l) [J1(u1) Y0(u0) - Y1(u1) J0(u0)] = 0.

The arguments grow like ``2 omega Ft`` while the phase that separates the roots is only
about ``omega l``, so for a light tether (``l << Ft``) the products above lose all digits
to cancellation. Here every Bessel function is written in modulus-phase form
``J_nu + i Y_nu = M_nu exp(i theta_nu)``; the cross products become
``-M M sin(theta(u1) - theta(u0))`` and the phase difference is evaluated as
``(u1 - u0) + [theta(u1) - u1] - [theta(u0) - u0]`` with ``u1 - u0`` formed without
cancellation and the reduced phases ``theta - u`` taken from Hankel's asymptotic
expansion for large arguments. The uniform-tension limit ``Ft = inf`` has its own
branch: ``phi = sin(beta z)``, ``beta = omega l``, ``beta tan(beta) = l / (mt + ma)``.

Static deflection under a steady lateral tip force ``H`` (fixed length): horizontal
balance ``P y' = H`` with ``P(x) = F - rhoA g (L - x)`` gives
``y(x) = H / (rhoA g) ln(P(x) / P(0))``.

Divergence lengths (docs/theory.md section 4): the continuum loses positive definiteness when the
effective base tension ``P(0) - rhoA v^2`` vanishes,
``L* = (F - m a - rhoA v^2) / (rhoA (g + a))``; a linear finite-element model when the
average effective tension over its first element vanishes, for constant rate
``l*_FE = Ft (1 - vt^2 (1 - h + h^2/3)) / (1 - h/2)`` (``h`` the first element's size).
"""

from __future__ import annotations

import math

import numpy as np

from .errors import InputError, require_finite, require_positive
from .fem import Mesh, uniform_mesh
from .system import System

__all__ = [
    "continuum_frequencies",
    "natural_frequencies",
    "mode_shape",
    "characteristic_function",
    "static_deflection",
    "static_deflection_nondim",
    "divergence_length",
    "divergence_buoyancy",
    "fe_divergence_buoyancy",
    "fe_divergence_length",
]

# Hankel's expansion is used from this argument on; with _N_TERMS terms its error is
# far below double precision there (the terms decrease until order ~ 2u).
_U_ASYMPTOTIC = 30.0
_N_TERMS = 24


# ------------------------------------------------------------ Bessel modulus/phase
def _hankel_pq(nu: int, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Hankel's asymptotic ``P(nu, u)``, ``Q(nu, u)`` (DLMF 10.17.2-3), ``u >= 30``."""
    mu = 4.0 * nu * nu
    p = np.ones_like(u)
    q = np.zeros_like(u)
    term = np.ones_like(u)
    for k in range(1, 2 * _N_TERMS):
        term = term * (mu - (2 * k - 1) ** 2) / (k * 8.0 * u)
        if k % 2 == 1:
            q += (-1) ** ((k - 1) // 2) * term
        else:
            p += (-1) ** (k // 2) * term
    return p, q


def _modulus_phase(nu: int, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``M_nu(u)`` and the reduced phase ``theta_nu(u) - u`` (mod 2 pi), ``u > 0``.

    ``J_nu(u) = M cos(theta)``, ``Y_nu(u) = M sin(theta)``.
    """
    u = np.asarray(u, dtype=float)
    mod = np.empty_like(u)
    red = np.empty_like(u)
    big = u >= _U_ASYMPTOTIC
    if np.any(big):
        ub = u[big]
        p, q = _hankel_pq(nu, ub)
        mod[big] = np.sqrt(2.0 / (np.pi * ub)) * np.hypot(p, q)
        red[big] = -(0.5 * nu + 0.25) * np.pi + np.arctan2(q, p)
    small = ~big
    if np.any(small):
        from scipy import special  # noqa: PLC0415 - heavy, loaded when used (plan starts light)

        us = u[small]
        j = special.jv(nu, us)
        y = special.yv(nu, us)
        mod[small] = np.hypot(j, y)
        red[small] = np.arctan2(y, j) - us
    return mod, red


def _check_fixed_length(l: float, Ft: float, mt: float, tip_added_mass: float) -> None:
    require_positive("l", l)
    if not (Ft > 0.0):  # also refuses NaN; inf allowed (uniform tension)
        raise InputError(f"Ft must be positive, got {Ft!r}")
    if require_finite("mt", mt) < 0.0:
        raise InputError(f"mt must not be negative, got {mt:g}")
    if require_finite("tip_added_mass", tip_added_mass) < 0.0:
        raise InputError(f"tip_added_mass must not be negative, got {tip_added_mass:g}")
    if 1.0 / l - 1.0 / Ft <= 0.0:
        raise InputError(
            f"base tension T(0) = 1/l - 1/Ft = {1.0 / l - 1.0 / Ft:.6g} is not positive "
            f"(l = {l:g} reaches Ft = {Ft:g}): the fixed-length tether has no static state"
        )


def characteristic_function(omega, l: float, Ft: float, mt: float, *,
                            tip_added_mass: float = 0.0) -> np.ndarray:
    """Scaled characteristic function whose positive roots are the natural frequencies.

    ``g(omega) = m omega (M0(u1)/M1(u1)) sin(D0) + sin(D1)`` with ``m = mt + ma``,
    ``D0 = theta0(u1) - theta0(u0)``, ``D1 = theta1(u1) - theta0(u0)``: the
    characteristic equation of the module docstring divided by
    ``-M0(u0) M1(u1) Ft sqrt(l)`` (a positive factor), so it has the same roots and no
    cancellation. For ``Ft = inf``: ``g = m omega sin(omega l) - cos(omega l)``.
    ``omega`` is the nondimensional angular frequency (array welcome).
    """
    _check_fixed_length(l, Ft, mt, tip_added_mass)
    omega = np.asarray(omega, dtype=float)
    m = mt + tip_added_mass
    if math.isinf(Ft):
        beta = omega * l
        return m * omega * np.sin(beta) - np.cos(beta)
    s1 = 1.0 / l
    s0 = 1.0 / l - 1.0 / Ft
    r1, r0 = math.sqrt(s1), math.sqrt(s0)
    u1 = 2.0 * omega * math.sqrt(l) * Ft * r1
    u0 = 2.0 * omega * math.sqrt(l) * Ft * r0
    du = 2.0 * omega * math.sqrt(l) / (r1 + r0)         # u1 - u0, no cancellation
    m0_1, t0_1 = _modulus_phase(0, u1)
    m1_1, t1_1 = _modulus_phase(1, u1)
    _, t0_0 = _modulus_phase(0, u0)
    d0 = du + t0_1 - t0_0
    d1 = du + t1_1 - t0_0
    return m * omega * (m0_1 / m1_1) * np.sin(d0) + np.sin(d1)


def _wkb_phase_per_omega(l: float, Ft: float) -> float:
    """``int_0^1 sqrt(l / T) dz``: travel time of a wave base -> tip (phase / omega)."""
    if math.isinf(Ft):
        return l
    r1, r0 = math.sqrt(1.0 / l), math.sqrt(1.0 / l - 1.0 / Ft)
    return 2.0 * math.sqrt(l) / (r1 + r0)


def continuum_frequencies(l: float, Ft: float, mt: float, n_modes: int = 3, *,
                          tip_added_mass: float = 0.0) -> np.ndarray:
    """Lowest ``n_modes`` exact natural frequencies of the fixed-length tether.

    Parameters
    ----------
    l, Ft, mt:
        Nondimensional length, net lift and aerostat mass (``Ft = inf``: uniform
        tension). The base tension ``1/l - 1/Ft`` must be positive.
    n_modes:
        Number of frequencies.
    tip_added_mass:
        Extra nondimensional mass on the aerostat's lateral motion.

    Returns
    -------
    Angular frequencies in radians per unit nondimensional time, ascending.
    """
    _check_fixed_length(l, Ft, mt, tip_added_mass)
    if not isinstance(n_modes, int | np.integer) or n_modes < 1:
        raise InputError(f"n_modes must be a positive integer, got {n_modes!r}")

    from scipy.optimize import brentq  # noqa: PLC0415 - heavy, loaded when used

    def g(w):
        return float(characteristic_function(w, l, Ft, mt, tip_added_mass=tip_added_mass))

    # Sturm-Liouville: roots are simple and separated by roughly pi of phase; the first
    # lies below the first root of the free-tip problem (phase < pi). A grid of 32 points
    # per pi of WKB phase brackets each root alone.
    tau = _wkb_phase_per_omega(l, Ft)
    step = math.pi / 32.0 / tau
    roots: list[float] = []
    # start far below the first root: by Dunkerley's bound omega_1 exceeds
    # 1 / sqrt(m C + 1/omega_s^2) (C = int dz / T the tether's compliance, omega_s the
    # free-tip tether alone, above step)
    compliance = l if math.isinf(Ft) else Ft * math.log1p(1.0 / (Ft / l - 1.0))
    w_lo = 1e-6 * min(step, 1.0 / math.sqrt((mt + tip_added_mass) * compliance
                                             + 1.0 / step**2))
    g_lo = g(w_lo)
    chunk = 64 * (n_modes + 1)
    k0 = 1
    while len(roots) < n_modes:
        grid = step * np.arange(k0, k0 + chunk)
        vals = characteristic_function(grid, l, Ft, mt, tip_added_mass=tip_added_mass)
        for w_hi, g_hi in zip(grid, vals, strict=True):
            if g_hi == 0.0:
                roots.append(float(w_hi))
            elif g_lo != 0.0 and np.sign(g_hi) != np.sign(g_lo):
                roots.append(brentq(g, w_lo, w_hi, xtol=1e-15 * w_hi, rtol=1e-15,
                                    maxiter=200))
            w_lo, g_lo = float(w_hi), float(g_hi)
            if len(roots) >= n_modes:
                break
        k0 += chunk
        if k0 > 1000 * chunk:  # pragma: no cover - defensive
            raise InputError("continuum_frequencies: root search failed")
    return np.array(roots[:n_modes])


def mode_shape(z, l: float, Ft: float, mt: float, mode: int = 1, *,
               tip_added_mass: float = 0.0) -> np.ndarray:
    """Exact mode shape ``phi(z)`` of mode ``mode`` (1 = lowest), with ``phi(1) = 1``."""
    if not isinstance(mode, int | np.integer) or mode < 1:
        raise InputError(f"mode must be a positive integer, got {mode!r}")
    z = np.asarray(z, dtype=float)
    if np.any((z < 0.0) | (z > 1.0)) or not np.all(np.isfinite(z)):
        raise InputError("mode_shape: z must lie in [0, 1]")
    omega = continuum_frequencies(l, Ft, mt, mode, tip_added_mass=tip_added_mass)[-1]
    return _shape(z, omega, l, Ft)


def _shape(z: np.ndarray, omega: float, l: float, Ft: float) -> np.ndarray:
    if math.isinf(Ft):
        beta = omega * l
        return np.sin(beta * z) / math.sin(beta)
    s0 = 1.0 / l - 1.0 / Ft
    r0 = math.sqrt(s0)
    c = 2.0 * omega * math.sqrt(l)

    def unnormalised(zz):
        r = np.sqrt(s0 + zz / Ft)
        u = c * Ft * r
        du = c * zz / (r + r0)                      # u - u0 without cancellation
        mod, red = _modulus_phase(0, np.maximum(u, 1e-300))
        _, red0 = _modulus_phase(0, np.array(c * Ft * r0))
        # phi = J0(u)Y0(u0) - Y0(u)J0(u0) = -M0(u) M0(u0) sin(theta(u) - theta(u0))
        return mod * np.sin(du + red - red0)

    return unnormalised(z) / unnormalised(np.array(1.0))


def natural_frequencies(system: System, length_m: float, n_modes: int = 3, *,
                        tip_added_mass_kg: float = 0.0) -> np.ndarray:
    """Exact natural frequencies [rad/s] of the tether held at ``length_m`` [m].

    ``tip_added_mass_kg`` [kg] is extra mass on the aerostat's lateral motion (e.g. the
    added air mass ``C_a m_f``). The length must stay below the zero-base-tension length
    ``F / (rhoA g)``.
    """
    L = require_positive("length_m", length_m, "m")
    ma = require_finite("tip_added_mass_kg", tip_added_mass_kg)
    if ma < 0:
        raise InputError(f"tip_added_mass_kg must not be negative, got {ma:g} kg")
    if L >= system.zero_base_tension_length:
        raise InputError(
            f"length {L:g} m reaches the zero-base-tension length "
            f"{system.zero_base_tension_length:g} m: no static state to vibrate about"
        )
    w = continuum_frequencies(system.length_to_nondim(L), system.Ft, system.mt, n_modes,
                              tip_added_mass=system.mass_to_nondim(ma))
    return system.frequency_to_si(w)


# ------------------------------------------------------------------ static deflection
def static_deflection_nondim(z, l: float, Ft: float, tip_force: float) -> np.ndarray:
    """Static deflection ``eta(z)`` under a steady lateral tip force ``tip_force`` (``/F``).

    Solves ``(T eta_z)_z = 0``, ``eta(0) = 0``, ``(1/l) eta_z(1) = tip_force``:
    ``eta = tip_force Ft ln(T(z) / T(0))`` (``tip_force l z`` for ``Ft = inf``).
    """
    _check_fixed_length(l, Ft, 0.0, 0.0)
    f = require_finite("tip_force", tip_force)
    z = np.asarray(z, dtype=float)
    if math.isinf(Ft):
        return f * l * z
    s0 = 1.0 / l - 1.0 / Ft
    return f * Ft * np.log1p(z / (Ft * s0))


def static_deflection(system: System, length_m: float, tip_force_n: float,
                      x_m) -> np.ndarray:
    """Static lateral deflection ``y`` [m] at heights ``x_m`` [m] (0 = ground roller).

    ``y(x) = H / (rhoA g) ln(P(x) / P(0))`` for a steady lateral force ``H`` =
    ``tip_force_n`` [N] on the aerostat and a tether of fixed length ``length_m`` [m]
    below the zero-base-tension length.
    """
    L = require_positive("length_m", length_m, "m")
    if L >= system.zero_base_tension_length:
        raise InputError(
            f"length {L:g} m reaches the zero-base-tension length "
            f"{system.zero_base_tension_length:g} m: no static state"
        )
    x = np.asarray(x_m, dtype=float)
    if np.any((x < 0.0) | (x > L)) or not np.all(np.isfinite(x)):
        raise InputError(f"static_deflection: heights must lie in [0, {L:g}] m")
    eta = static_deflection_nondim(x / L, system.length_to_nondim(L), system.Ft,
                                   system.force_to_nondim(require_finite("tip_force_n",
                                                                         tip_force_n)))
    return system.length_to_si(eta)


# --------------------------------------------------------------- divergence lengths
def divergence_length(system: System, rate_m_s: float, acceleration_m_s2: float = 0.0) -> float:
    """Continuum divergence length ``L* = (F - m a - rhoA v^2) / (rhoA (g + a))`` [m].

    ``rate_m_s`` ``v`` and ``acceleration_m_s2`` ``a`` of the deployment, held
    constant: the length at which the effective base tension ``P(0) - rhoA v^2``
    vanishes (paper Fig. 10's continuum boundary).
    """
    v = require_finite("rate_m_s", rate_m_s)
    a = require_finite("acceleration_m_s2", acceleration_m_s2)
    s = system
    ga = s.gravity + a
    if ga <= 0.0:
        raise InputError(
            f"acceleration {a:g} m/s^2 does not exceed -g: the tension does not fall "
            "along the tether and there is no divergence length"
        )
    num = s.net_lift - s.aerostat_mass * a - s.tether_mass_per_length * v * v
    if num <= 0.0:
        raise InputError(
            f"rate {v:g} m/s and acceleration {a:g} m/s^2 leave no positive effective tip "
            f"tension (F - m a - rhoA v^2 = {num:g} N): divergent at any length"
        )
    return num / (s.tether_mass_per_length * ga)


def divergence_buoyancy(system: System, length_m: float, rate_m_s: float,
                        acceleration_m_s2: float = 0.0) -> float:
    """Buoyancy [N] whose continuum divergence length is ``length_m``: the inverse of
    :func:`divergence_length`, ``F_b = m g + m a + rhoA ((g + a) L + v^2)``."""
    L = require_finite("length_m", length_m)
    v = require_finite("rate_m_s", rate_m_s)
    a = require_finite("acceleration_m_s2", acceleration_m_s2)
    s = system
    return (s.aerostat_mass * (s.gravity + a)
            + s.tether_mass_per_length * ((s.gravity + a) * L + v * v))


def fe_divergence_buoyancy(system: System, length_m: float, rate_m_s: float,
                           elements: int | Mesh) -> float:
    """Buoyancy [N] whose finite-element divergence length at constant ``rate_m_s`` is
    ``length_m``: the inverse of :func:`fe_divergence_length` in the net lift (the
    first element's average effective tension vanishes, linear in the lift),
    ``F_b = m g + rhoA (g L (1 - h/2) + v^2 (1 - h + h^2/3))``, ``h`` the first
    element's size (``1 / elements`` on a uniform mesh; ``elements`` may also be a
    :class:`~tetherdyn.fem.Mesh`)."""
    L = require_finite("length_m", length_m)
    v = require_finite("rate_m_s", rate_m_s)
    h = _first_element(elements)
    s = system
    return (s.aerostat_mass * s.gravity + s.tether_mass_per_length * (
        s.gravity * L * (1.0 - 0.5 * h) + v * v * (1.0 - h + h * h / 3.0)))


def _first_element(elements: int | Mesh) -> float:
    """Size of the first element (nondimensional) of ``elements`` (a count: uniform)."""
    mesh = elements if isinstance(elements, Mesh) else uniform_mesh(elements)
    return float(mesh.h[0])


def fe_divergence_length(system: System, rate_m_s: float, elements: int | Mesh) -> float:
    """Length [m] at which a linear finite-element model diverges at constant ``rate_m_s``.

    ``K = D^T diag(h_e^-1 <T_eff>_e) D`` with ``D`` the (invertible) nodal difference
    matrix, so by Sylvester's law of inertia ``K`` becomes singular exactly when the
    average effective tension ``T_eff = 1/l - (1-z)/Ft - (vt^2/l)(1-z)^2`` over the
    first element (where it is lowest) vanishes:
    ``l*_FE = Ft (1 - vt^2 (1 - h + h^2/3)) / (1 - h/2)``, ``h`` the first element's
    size (``1 / elements`` on a uniform mesh). ``elements`` may also be a
    :class:`~tetherdyn.fem.Mesh`.
    """
    v = require_finite("rate_m_s", rate_m_s)
    h = _first_element(elements)
    vt = system.rate_to_nondim(v)
    num = 1.0 - vt * vt * (1.0 - h + h * h / 3.0)
    if num <= 0.0:
        raise InputError(f"rate {v:g} m/s reaches the wave speed: divergent at any length")
    return system.length_to_si(system.Ft * num / (1.0 - 0.5 * h))


# ===================================================================================
# Elastic catenary: the static tether in a uniform wind (nonlinear statics reference)
# ===================================================================================
def elastic_catenary(length_m: float, weight_per_length_n_m: float, horizontal_n: float,
                     vertical_n: float, axial_stiffness_n: float = math.inf,
                     sigma_m=None) -> dict[str, object]:
    """Static heavy elastic tether with a point load at its top, no tether drag.

    Uniform wind and constant density, so the only distributed load is the weight
    ``w`` [N/m] (per unstretched length). The aerostat pulls the top with ``H``
    (horizontal, its drag) and ``V`` (the net vertical force at the top); the vertical
    tension at the winch is ``V_b = V - w L``. With ``s`` the unstretched arclength from
    the winch and ``V(s) = V_b + w s``, the inextensible catenary plus the elastic
    corrections::

        x(s) = (H / w) [asinh(V(s)/H) - asinh(V_b/H)] + H s / EA
        z(s) = (sqrt(H^2 + V(s)^2) - sqrt(H^2 + V_b^2)) / w + (V_b s + w s^2 / 2) / EA

    the winch angle from vertical ``atan2(H, V_b)`` and the winch tension
    ``sqrt(H^2 + V_b^2)``. ``V_b <= 0`` means touchdown (the formula then describes a
    tether sagging below the winch). ``sigma_m`` (unstretched arclength from the top)
    selects points for ``x``, ``z``. Returns a dict with ``x_top_m``, ``z_top_m``,
    ``winch_angle_deg``, ``winch_tension_n``, ``vertical_winch_n`` (``V_b``),
    ``touchdown`` and, with ``sigma_m``, arrays ``x_m``, ``z_m``.
    """
    L = require_finite("length", length_m)
    w = require_finite("weight per length", weight_per_length_n_m)
    H = require_finite("horizontal force", horizontal_n)
    V = require_finite("vertical force", vertical_n)
    if L <= 0 or w <= 0 or H < 0:
        raise InputError("elastic_catenary: needs L > 0, w > 0 and H >= 0")
    ea = float(axial_stiffness_n)
    if not ea > 0:
        raise InputError(f"axial stiffness must be positive, got {axial_stiffness_n!r}")
    Vb = V - w * L

    def xz(s):
        s = np.asarray(s, dtype=float)
        Vs = Vb + w * s
        if H > 0:
            x = (H / w) * (np.arcsinh(Vs / H) - math.asinh(Vb / H))
        else:
            x = np.zeros_like(s)
        z = (np.hypot(H, Vs) - math.hypot(H, Vb)) / w
        if math.isfinite(ea):
            x = x + H * s / ea
            z = z + (Vb * s + 0.5 * w * s * s) / ea
        return x, z

    x_top, z_top = xz(L)
    out: dict[str, object] = {
        "x_top_m": float(x_top), "z_top_m": float(z_top),
        "winch_angle_deg": math.degrees(math.atan2(H, Vb)),
        "winch_tension_n": math.hypot(H, Vb), "vertical_winch_n": Vb,
        "touchdown": Vb <= 0.0,
    }
    if sigma_m is not None:
        x, z = xz(L - np.asarray(sigma_m, dtype=float))
        out["x_m"], out["z_m"] = x, z
    return out
