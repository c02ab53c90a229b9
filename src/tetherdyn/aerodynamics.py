"""Aerodynamic loads: sphere drag, added mass and unsteady-wind force, tether drag.

Sphere (the aerostat), with ``rho`` the local air density, ``u`` the wind and ``V`` the
aerostat's velocity, ``w = u - V`` the relative wind:

* drag ``D = 1/2 rho C_D pi r^2 |w| w`` [N], ``C_D`` constant (:class:`ConstantDrag`) or
  from the sphere correlation of Morrison (:class:`MorrisonDrag`) at
  ``Re = rho |w| 2 r / mu``;
* added mass ``C_a rho Vol`` [kg] and the unsteady-wind force
  ``(1 + C_a) rho Vol du/dt`` [N] (Froude-Krylov plus added mass).

Tether (Morison form as in MoorDyn), per unit UNSTRETCHED length [N/m]: with ``t`` the unit
tangent, ``w`` the wind relative to the material velocity, ``w_t = (w.t) t`` and
``w_n = w - w_t``, diameter ``d`` and stretch ``1 + eps``::

    f = (1 + eps) [ 1/2 rho C_dn d |w_n| w_n + 1/2 rho C_dt pi d |w_t| w_t ]

All functions are vectorised over leading axes of points (vectors on the last axis).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from .errors import InputError, require_finite

__all__ = [
    "DragModel",
    "ConstantDrag",
    "MorrisonDrag",
    "reynolds_number",
    "sphere_drag",
    "added_mass",
    "unsteady_wind_force",
    "tether_drag",
]


def _non_negative(name: str, value: float) -> float:
    x = require_finite(name, value)
    if x < 0.0:
        raise InputError(f"{name} must be non-negative, got {x:g}")
    return x


class DragModel:
    """Interface: sphere drag coefficient against the Reynolds number."""

    def coefficient(self, reynolds):
        """``C_D`` at Reynolds number(s) ``reynolds`` (arrays)."""
        raise NotImplementedError

    def describe(self) -> str:
        """One line saying what the model is."""
        return type(self).__name__


@dataclass(frozen=True)
class ConstantDrag(DragModel):
    """A constant sphere drag coefficient (default 0.2: a supercritical sphere)."""

    drag_coefficient: float = 0.2

    def __post_init__(self) -> None:
        object.__setattr__(self, "drag_coefficient",
                           _non_negative("drag coefficient", self.drag_coefficient))

    def coefficient(self, reynolds):
        return np.full(np.shape(reynolds), self.drag_coefficient)

    def describe(self) -> str:
        return f"constant C_D {self.drag_coefficient:g}"


_MORRISON_RE_MAX = 1.0e6


def _morrison(re):
    return (24.0 / re
            + 2.6 * (re / 5.0) / (1.0 + (re / 5.0) ** 1.52)
            + 0.411 * (re / 2.63e5) ** -7.94 / (1.0 + (re / 2.63e5) ** -8.0)
            + 0.25 * (re / 1e6) / (1.0 + re / 1e6))


@dataclass(frozen=True)
class MorrisonDrag(DragModel):
    """Sphere drag correlation of Morrison, valid for ``Re <= 1e6``.

    F. A. Morrison, *An Introduction to Fluid Mechanics*, Cambridge University Press
    (2013), the fit to sphere drag data through the drag crisis::

        C_D = 24/Re + 2.6 (Re/5) / (1 + (Re/5)^1.52)
              + 0.411 (Re/2.63e5)^-7.94 / (1 + (Re/2.63e5)^-8) + 0.25 (Re/1e6) / (1 + Re/1e6)

    A 30 m sphere has ``Re`` of about 4e6 per m/s of relative wind, beyond the fit's
    range: there ``Re`` is clamped to 1e6 (``C_D`` about 0.13) and a warning is issued
    (once per process). Below ``Re = 1e-3`` it is clamped too (Stokes regime is
    irrelevant here, and ``24/Re`` diverges at rest).
    """

    def coefficient(self, reynolds):
        re = np.asarray(reynolds, dtype=float)
        if np.any(re > _MORRISON_RE_MAX):
            _warn_clamped(float(np.max(re)))
        return _morrison(np.clip(re, 1e-3, _MORRISON_RE_MAX))

    def describe(self) -> str:
        return "Morrison (2013) sphere correlation, clamped at Re = 1e6"


_CLAMP_WARNED = [False]


def _warn_clamped(re_max: float) -> None:
    if not _CLAMP_WARNED[0]:
        _CLAMP_WARNED[0] = True
        warnings.warn(f"sphere drag: Reynolds number {re_max:.3g} is beyond the Morrison "
                      f"correlation's range (1e6); C_D is held at its Re = 1e6 value",
                      RuntimeWarning, stacklevel=3)


def reynolds_number(density_kg_m3, speed_m_s, diameter_m, viscosity_pa_s):
    """``Re = rho |w| d / mu``."""
    return density_kg_m3 * np.abs(speed_m_s) * diameter_m / viscosity_pa_s


def sphere_drag(density_kg_m3, viscosity_pa_s, radius_m: float, relative_wind_m_s,
                model: DragModel):
    """Drag [N] ``1/2 rho C_D pi r^2 |w| w`` on a sphere; ``w`` (..., 3) [m/s]."""
    w = np.asarray(relative_wind_m_s, dtype=float)
    speed = np.linalg.norm(w, axis=-1)
    rho = np.asarray(density_kg_m3, dtype=float)
    cd = model.coefficient(reynolds_number(rho, speed, 2.0 * radius_m, viscosity_pa_s))
    return (0.5 * rho * cd * math.pi * radius_m**2 * speed)[..., None] * w


def added_mass(density_kg_m3, volume_m3: float, added_mass_coefficient: float = 0.5):
    """Added mass ``C_a rho Vol`` [kg] (``C_a = 1/2`` for a sphere)."""
    return added_mass_coefficient * np.asarray(density_kg_m3, dtype=float) * volume_m3


def unsteady_wind_force(density_kg_m3, volume_m3: float, wind_acceleration_m_s2,
                        added_mass_coefficient: float = 0.5):
    """Unsteady-wind force ``(1 + C_a) rho Vol du/dt`` [N] (Froude-Krylov + added mass)."""
    rho = np.asarray(density_kg_m3, dtype=float)
    return ((1.0 + added_mass_coefficient) * rho * volume_m3)[..., None] \
        * np.asarray(wind_acceleration_m_s2, dtype=float)


def tether_drag(density_kg_m3, relative_wind_m_s, tangent, stretch, diameter_m: float,
                normal_coefficient: float, tangential_coefficient: float):
    """Tether drag per unit unstretched length [N/m], Morison form (MoorDyn's ``Cdt``).

    ``relative_wind_m_s`` and the unit ``tangent`` are (..., 3); ``stretch`` is
    ``1 + eps`` (...); ``density_kg_m3`` (...).
    """
    w = np.asarray(relative_wind_m_s, dtype=float)
    t = np.asarray(tangent, dtype=float)
    wt_s = np.sum(w * t, axis=-1)
    wt = wt_s[..., None] * t
    wn = w - wt
    q = 0.5 * np.asarray(density_kg_m3, dtype=float) * diameter_m * np.asarray(stretch)
    fn = (q * normal_coefficient * np.linalg.norm(wn, axis=-1))[..., None] * wn
    ft = (q * tangential_coefficient * math.pi * np.abs(wt_s))[..., None] * wt
    return fn + ft
