"""Air properties against altitude: the International Standard Atmosphere and a constant one.

:class:`StandardAtmosphere` is the ICAO 1993 standard atmosphere (ISA) as implemented by
the maintained ``ambiance`` package, taken at GEOMETRIC altitude (as ``ambiance`` takes
it): ``rho(0) = 1.225 kg/m^3``, ``rho(10 km) = 0.41351 kg/m^3`` (the value at 10 km
geopotential is 0.41271). It is valid from -5 km to 81 km; outside that range every
method raises :class:`~tetherdyn.errors.InputError`.

The statics evaluate the density at every quadrature point of every Newton iteration, and
one ``ambiance`` call costs some 50-250 microseconds. So the atmosphere is tabulated once
(per process) from ``ambiance`` on a 250 m grid whose nodes include every layer boundary,
with the exact altitude derivatives of the ISA (hydrostatic ``dp/dH = -rho g0``, ``T``
linear in geopotential height ``H`` within a layer, ``dH/dh = (r0 / (r0 + h))^2``,
Sutherland's law for the viscosity), and interpolated by piecewise-cubic Hermite
polynomials. The layer boundaries are breakpoints, so the kinks of ``T(h)`` are kept
exactly; the relative interpolation error is below 1e-8 (tested against ``ambiance`` to
1e-6). The derivatives ``d/dh`` are available (:meth:`StandardAtmosphere.density_gradient`)
for the Newton Jacobians.

:class:`ConstantAtmosphere` is the paper's constant density (1.205 kg/m^3) with constant
temperature, pressure and viscosity, valid at any altitude.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from scipy.interpolate import PPoly

from .errors import InputError, require_positive

__all__ = [
    "StandardAtmosphere",
    "ConstantAtmosphere",
    "AtmosphereModel",
    "MIN_ALTITUDE_M",
    "MAX_ALTITUDE_M",
    "MOLAR_GAS_CONSTANT",
    "AIR_MOLAR_MASS",
    "ISA_GAS_CONSTANT",
]

MIN_ALTITUDE_M = -5000.0
"""Lowest geometric altitude of the ISA tables of ``ambiance`` [m]."""
MAX_ALTITUDE_M = 81000.0
"""Highest geometric altitude accepted [m] (``ambiance`` stops at 81.02 km)."""
MOLAR_GAS_CONSTANT = 8.314462618
"""Molar gas constant ``R`` [J/(mol K)] (CODATA 2018)."""
ISA_GAS_CONSTANT = 287.05287
"""Specific gas constant of air in the ISA [J/(kg K)] (``ambiance``'s ``CONST.R``; a test
checks they agree: the constant is here so that importing this module does not load
``ambiance`` and the scipy modules it pulls in)."""
AIR_MOLAR_MASS = MOLAR_GAS_CONSTANT / ISA_GAS_CONSTANT
"""Molar mass of air [kg/mol] consistent with the ISA's specific gas constant."""

_GRID_STEP_M = 250.0


def _check_altitude(altitude_m) -> np.ndarray:
    z = np.asarray(altitude_m, dtype=float)
    if not np.all(np.isfinite(z)):
        raise InputError("atmosphere: altitude is not finite")
    if z.size and (z.min() < MIN_ALTITUDE_M or z.max() > MAX_ALTITUDE_M):
        bad = float(z.min() if z.min() < MIN_ALTITUDE_M else z.max())
        raise InputError(f"standard atmosphere: altitude {bad:g} m is outside its range "
                         f"[{MIN_ALTITUDE_M:g}, {MAX_ALTITUDE_M:g}] m")
    return z


def _hermite(x: np.ndarray, y0, y1, d0, d1) -> PPoly:
    """Cubic Hermite PPoly on breakpoints ``x`` from end values and one-sided slopes."""
    from scipy.interpolate import PPoly  # noqa: PLC0415 - heavy, loaded when used

    h = np.diff(x)
    s = (y1 - y0) / h
    c = np.empty((4, h.size))
    c[3] = y0
    c[2] = d0
    c[1] = (3.0 * s - 2.0 * d0 - d1) / h
    c[0] = (d0 + d1 - 2.0 * s) / h**2
    return PPoly(c, x, extrapolate=False)


@functools.cache
def _isa_tables() -> dict[str, PPoly]:
    """Hermite interpolants of rho, p, T, mu (geometric altitude), built once."""
    from ambiance import Atmosphere  # noqa: PLC0415 - heavy, loaded when used
    from ambiance.ambiance import CONST  # noqa: PLC0415 - heavy, loaded when used

    r0, g0, R = float(CONST.r), float(CONST.g_0), float(CONST.R)
    spec = np.array([row[:3] for row in CONST.LAYER_SPEC_PROP], dtype=float)
    H_base, lapse = spec[:, 0], spec[:, 2]                 # geopotential bases [m], K/m
    h_base = r0 * H_base / (r0 - H_base)                  # geometric layer bases
    inner = h_base[(h_base > MIN_ALTITUDE_M) & (h_base < MAX_ALTITUDE_M)]
    knots = np.unique(np.concatenate([
        np.arange(MIN_ALTITUDE_M, MAX_ALTITUDE_M + 0.5 * _GRID_STEP_M, _GRID_STEP_M),
        inner, [MAX_ALTITUDE_M]]))
    # the layer of each interval (by its midpoint's geopotential height)
    mid = 0.5 * (knots[:-1] + knots[1:])
    k = np.clip(np.searchsorted(H_base, r0 * mid / (r0 + mid), side="right") - 1,
                0, lapse.size - 1)
    beta = lapse[k]
    # Each interval takes its end values from inside itself (1e-7 m in): ambiance's
    # tabulated layer-base pressures are rounded, so p and rho jump by up to 2e-6
    # relative at a layer boundary, and each side must follow its own layer.
    eps = 1e-7

    def ends(h):  # values and exact d/dh at altitudes h, with the interval's lapse
        atm = Atmosphere(h)
        rho, p, T = atm.density, atm.pressure, atm.temperature
        dHdh = (r0 / (r0 + h)) ** 2
        dT = beta * dHdh
        dp = -rho * g0 * dHdh
        drho = rho * (-g0 / (R * T) - beta / T) * dHdh
        bs, S = float(CONST.beta_s), float(CONST.S)
        mu = bs * T**1.5 / (T + S)
        dmu_dT = bs * np.sqrt(T) * (0.5 * T + 1.5 * S) / (T + S) ** 2
        return (rho, p, T, mu), (drho, dp, dT, dmu_dT * dT)

    (y_lo, d_lo), (y_hi, d_hi) = ends(knots[:-1] + eps), ends(knots[1:] - eps)
    out = {}
    for j, name in enumerate(("density", "pressure", "temperature", "viscosity")):
        out[name] = _hermite(knots, y_lo[j] - eps * d_lo[j], y_hi[j] + eps * d_hi[j],
                             d_lo[j], d_hi[j])
    return out


class AtmosphereModel:
    """Interface: vectorised air properties [SI] at geometric altitude [m]."""

    def density(self, altitude_m):
        """Air density [kg/m^3]."""
        raise NotImplementedError

    def density_gradient(self, altitude_m):
        """``d rho / d h`` [kg/m^4]."""
        raise NotImplementedError

    def pressure(self, altitude_m):
        """Static pressure [Pa]."""
        raise NotImplementedError

    def temperature(self, altitude_m):
        """Temperature [K]."""
        raise NotImplementedError

    def viscosity(self, altitude_m):
        """Dynamic viscosity [Pa s]."""
        raise NotImplementedError

    def describe(self) -> str:
        """One line saying what the atmosphere is."""
        return type(self).__name__


@dataclass(frozen=True)
class StandardAtmosphere(AtmosphereModel):
    """ICAO 1993 standard atmosphere (``ambiance``) at geometric altitude, -5 km to 81 km.

    Methods take arrays of altitude [m] and return arrays of the same shape; values are
    interpolated from ``ambiance`` as described in the module docstring (relative error
    below 1e-6). ``exact=True`` calls ``ambiance`` directly instead (slower).
    """

    exact: bool = False

    def _eval(self, name: str, altitude_m, nu: int = 0):
        z = _check_altitude(altitude_m)
        if self.exact and nu == 0:
            from ambiance import Atmosphere  # noqa: PLC0415 - heavy, loaded when used

            atm = Atmosphere(np.atleast_1d(z).ravel())
            attr = "dynamic_viscosity" if name == "viscosity" else name
            return np.asarray(getattr(atm, attr), dtype=float).reshape(z.shape)
        return _isa_tables()[name](z, nu)

    def density(self, altitude_m):
        return self._eval("density", altitude_m)

    def density_gradient(self, altitude_m):
        return self._eval("density", altitude_m, 1)

    def pressure(self, altitude_m):
        return self._eval("pressure", altitude_m)

    def temperature(self, altitude_m):
        return self._eval("temperature", altitude_m)

    def viscosity(self, altitude_m):
        return self._eval("viscosity", altitude_m)

    def describe(self) -> str:
        return "ICAO standard atmosphere (ambiance), geometric altitude"


@dataclass(frozen=True)
class ConstantAtmosphere(AtmosphereModel):
    """Constant air properties at every altitude (the paper's 1.205 kg/m^3 by default)."""

    density_kg_m3: float = 1.205
    temperature_k: float = 288.15
    pressure_pa: float = 101325.0
    viscosity_pa_s: float = 1.789e-5

    def __post_init__(self) -> None:
        for name, unit in (("density_kg_m3", "kg/m^3"), ("temperature_k", "K"),
                           ("pressure_pa", "Pa"), ("viscosity_pa_s", "Pa s")):
            object.__setattr__(self, name, require_positive(name, getattr(self, name), unit))

    @staticmethod
    def _full(altitude_m, value: float):
        z = np.asarray(altitude_m, dtype=float)
        if not np.all(np.isfinite(z)):
            raise InputError("atmosphere: altitude is not finite")
        return np.full(z.shape, value)

    def density(self, altitude_m):
        return self._full(altitude_m, self.density_kg_m3)

    def density_gradient(self, altitude_m):
        return self._full(altitude_m, 0.0)

    def pressure(self, altitude_m):
        return self._full(altitude_m, self.pressure_pa)

    def temperature(self, altitude_m):
        return self._full(altitude_m, self.temperature_k)

    def viscosity(self, altitude_m):
        return self._full(altitude_m, self.viscosity_pa_s)

    def describe(self) -> str:
        return f"constant atmosphere, density {self.density_kg_m3:g} kg/m^3"
