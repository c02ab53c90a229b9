"""Lift planning: how high can this aerostat go at this rate, and what lift does a
target elevation need (paper Fig. 10b read backwards, docs/theory.md).

The elevation of the aerostat is the tether length (vertical tether, roller at ground
level). The safe ceiling at rate ``v`` and acceleration ``a`` is the length at which the
frozen system diverges: in the continuum, where the effective base tension
``F - m a - rhoA (g + a) L - rhoA v^2`` vanishes (:func:`tetherdyn.exact.divergence_length`);
in a finite-element model of ``n`` elements where its stiffness becomes singular, which
is higher by about half an element. The continuum value is the physical ceiling and the
one used for margins; the FE value is reported beside it.

At zero acceleration the FE values are closed forms too: ``K`` is singular exactly when
the average effective tension over the first element vanishes (Sylvester's law of
inertia, :func:`tetherdyn.exact.fe_divergence_length`), which is linear in the net lift,
so the buoyancy a target needs is ``F_b = m g + rhoA (g L (1 - h/2) + v^2 (1 - h + h^2/3))``
(``h`` the first element's size). With an acceleration the transport term makes ``K``
nonsymmetric: the ceiling is then the generalized eigenvalue of
:func:`tetherdyn.stability.critical_length_nondim` and the buoyancy its root in ``F_b``
(Brent's method); those modules load only then, so ``tetherdyn plan`` starts light.
"""

from __future__ import annotations

from dataclasses import dataclass

from . import exact
from .errors import InputError, require_finite, require_positive
from .fem import Discretization, discretize
from .system import System

__all__ = [
    "SafeElevation", "RequiredLift", "max_safe_elevation", "required_buoyancy", "describe_plan",
]


@dataclass(frozen=True)
class SafeElevation:
    """Maximum safe elevation [m]: ``continuum_m`` (physical) and ``fe_m`` (FE model of
    ``elements``), at ``rate_m_s`` and ``acceleration_m_s2``."""

    continuum_m: float
    fe_m: float
    elements: int
    rate_m_s: float
    acceleration_m_s2: float


@dataclass(frozen=True)
class RequiredLift:
    """Buoyancy [N] that puts the safe ceiling at ``target_elevation_m``.

    ``buoyancy_n`` (continuum, closed form) and ``fe_buoyancy_n`` (FE model);
    ``net_lift_n`` the continuum net lift; ``margin_n`` = current buoyancy minus the
    required one (negative: more lift is needed).
    """

    target_elevation_m: float
    buoyancy_n: float
    fe_buoyancy_n: float
    net_lift_n: float
    current_buoyancy_n: float
    margin_n: float
    elements: int


def _check_rate(rate: float) -> float:
    v = require_finite("rate_m_s", rate)
    if v <= 0:
        raise InputError(
            f"rate {v:g} m/s does not pay the tether out: a reel-in empties the tether "
            "before any divergence (descents flutter; there is no safe ceiling to plan)"
        )
    return v


def max_safe_elevation(system: System, rate_m_s: float, acceleration_m_s2: float = 0.0, *,
                       elements: int | Discretization = 50) -> SafeElevation:
    """Maximum safe elevation [m] at pay-out ``rate`` [m/s] and ``acceleration`` [m/s^2].

    The rate and acceleration are those held while passing the ceiling (frozen
    coefficients, as in the deployment chart).
    """
    v = _check_rate(rate_m_s)
    a = require_finite("acceleration_m_s2", acceleration_m_s2)
    disc = discretize(elements)
    cont = exact.divergence_length(system, v, a)  # refuses a rate with no tension left
    return SafeElevation(cont, _fe_ceiling_m(system, disc, v, a), disc.n, v, a)


def _fe_ceiling_m(system: System, disc: Discretization, v: float, a: float) -> float:
    """Length [m] at which the FE stiffness of ``disc`` becomes singular (0 if never)."""
    if a == 0.0:
        return exact.fe_divergence_length(system, v, disc.mesh)
    from .stability import critical_length_nondim  # noqa: PLC0415 - scipy, loaded when used

    lfe = float(critical_length_nondim(
        disc, system.Ft, system.rate_to_nondim(v),
        acceleration_nondim=system.acceleration_to_nondim(a), mt=system.mt))
    return system.length_to_si(lfe) if lfe > 0 else 0.0


def required_buoyancy(system: System, target_elevation_m: float, rate_m_s: float,
                      acceleration_m_s2: float = 0.0, *,
                      elements: int | Discretization = 50) -> RequiredLift:
    """Buoyancy [N] whose safe ceiling at ``rate`` [m/s] and ``acceleration`` [m/s^2] is
    ``target_elevation`` [m].

    Continuum (closed form): ``F_b = m g + m a + rhoA ((g + a) L + v^2)``. FE at zero
    acceleration (closed form): ``F_b = m g + rhoA (g L (1 - h/2) + v^2 (1 - h + h^2/3))``,
    ``h`` the first element's size; with an acceleration, the root in ``F_b`` of
    ``h*_FE(F_b) = L`` (Brent's method; ``h*`` grows with the lift).
    """
    L = require_positive("target_elevation_m", target_elevation_m, "m")
    v = _check_rate(rate_m_s)
    a = require_finite("acceleration_m_s2", acceleration_m_s2)
    disc = discretize(elements)
    s = system
    if s.gravity + a <= 0:
        raise InputError(f"acceleration {a:g} m/s^2 does not exceed -g")
    weight = s.aerostat_mass * s.gravity
    fb = exact.divergence_buoyancy(s, L, v, a)
    fb = max(fb, weight * (1 + 1e-12))
    if a == 0.0:
        fe = exact.fe_divergence_buoyancy(s, L, v, disc.mesh)
    else:
        fe = _fe_buoyancy_root(s, disc, L, v, a, fb)
    net = fb - weight
    return RequiredLift(L, fb, fe, net, s.buoyancy, s.buoyancy - fb, disc.n)


def _fe_buoyancy_root(s: System, disc: Discretization, L: float, v: float, a: float,
                      fb: float) -> float:
    """Buoyancy [N] whose FE ceiling at acceleration ``a`` is ``L`` (Brent's method)."""
    from scipy.optimize import brentq  # noqa: PLC0415 - heavy, loaded when used

    weight = s.aerostat_mass * s.gravity

    def excess(b):
        return _fe_ceiling_m(s.with_buoyancy(b), disc, v, a) - L

    lo = weight * (1 + 1e-9) + max(0.0, s.aerostat_mass * a)
    hi = max(2 * fb, lo * 1.01)
    if excess(lo) >= 0:
        return lo
    while excess(hi) < 0:
        hi *= 2
    return brentq(excess, lo, hi, xtol=1e-9 * hi, rtol=1e-13)


def describe_plan(system: System, target_elevation_m: float, rate_m_s: float,
                  acceleration_m_s2: float = 0.0, *, elements: int = 50) -> str:
    """The plan in words: ceiling, margin to the target and the lift the target needs."""
    disc = discretize(elements)  # one discretization for both
    h = max_safe_elevation(system, rate_m_s, acceleration_m_s2, elements=disc)
    r = required_buoyancy(system, target_elevation_m, rate_m_s, acceleration_m_s2,
                          elements=disc)
    L = r.target_elevation_m
    margin = h.continuum_m - L
    lines = [
        f"system: tether {system.tether_mass_per_length:g} kg/m, aerostat {system.aerostat_mass:g}"
        f" kg, buoyancy {system.buoyancy / 1e3:g} kN (net lift {system.net_lift / 1e3:.6g} kN)",
        f"deployment: rate {h.rate_m_s:g} m/s, acceleration {h.acceleration_m_s2:g} m/s^2",
        f"maximum safe elevation: {h.continuum_m:.6g} m (continuum); "
        f"{h.fe_m:.6g} m ({h.elements}-element model)",
    ]
    if margin >= 0:
        lines.append(f"target {L:.6g} m: reachable safely, margin {margin:.6g} m "
                     f"({100 * margin / L:.3g} % of the target)")
    else:
        lines.append(f"target {L:.6g} m: NOT reachable safely, short by {-margin:.6g} m "
                     f"({100 * -margin / L:.3g} % of the target)")
    sign = "spare" if r.margin_n >= 0 else "missing"
    lines.append(
        f"buoyancy needed for the target: {r.buoyancy_n / 1e3:.6g} kN (continuum; net lift "
        f"{r.net_lift_n / 1e3:.6g} kN), {r.fe_buoyancy_n / 1e3:.6g} kN ({r.elements}-element "
        f"model); {abs(r.margin_n) / 1e3:.4g} kN {sign} "
        f"({100 * abs(r.margin_n) / system.buoyancy:.3g} % of the current "
        f"{system.buoyancy / 1e3:g} kN)"
    )
    return "\n".join(lines)
