"""Lift models of the aerostat: buoyancy and gas mass against altitude.

The buoyancy ``B(z)`` is the weight of the displaced air, ``rho_air(z) Vol g``; the lifting
gas (and any ballonet air) has mass ``m_gas(z)``, which is both inertia and a weight load
``m_gas g``. The *gross lift* is ``B - m_gas g``; the *net lift* of an aerostat of mass
``m`` (hull, payload, without the gas) is ``B - (m + m_gas) g``. Each model is a frozen
dataclass with one method, :meth:`LiftModel.state`, returning ``(B [N], m_gas [kg])``
(vectorised over altitude):

* :class:`FixedLift` - the paper's constant buoyancy ``F_b``; the gas mass is inside the
  aerostat mass (``m_gas = 0``).
* :class:`ConstantVolumeLift` - a superpressure hull: volume and gas mass fixed,
  ``B = rho_air(z) Vol g``, gross lift ``(rho_air(z) Vol - m_gas) g``.
* :class:`VentedLift` - a full hull with the gas at ambient pressure and temperature, the
  excess vented: ``rho_gas = p M_gas / (R T)``, gross lift ``(rho_air - rho_gas) Vol g``.
* :class:`PressureHeightLift` - a ballonet hull: the gas mass that fills the hull at the
  pressure height ``z_p`` is kept, the rest of the hull holds ballonet air at ambient
  density, so the gross lift ``m_He g (M_air / M_gas - 1)`` is constant up to ``z_p``;
  above it the hull is full and vents (as :class:`VentedLift`).

Helpers: :func:`gross_lift`, :func:`net_lift`, :func:`ceiling_altitude` (where the net
lift vanishes, by ``brentq``) and :func:`check_pressure_height` (flag and warning for a
target above the pressure height).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from .atmosphere import AIR_MOLAR_MASS, MOLAR_GAS_CONSTANT, AtmosphereModel
from .errors import InputError, require_finite, require_positive

__all__ = [
    "GASES",
    "LiftModel",
    "FixedLift",
    "ConstantVolumeLift",
    "VentedLift",
    "PressureHeightLift",
    "gas_density",
    "sphere_volume",
    "gross_lift",
    "net_lift",
    "ceiling_altitude",
    "check_pressure_height",
]

GASES: dict[str, float] = {"helium": 4.002602e-3, "hydrogen": 2.01588e-3}
"""Molar masses [kg/mol] of the named lifting gases."""


def _molar_mass(gas: str | float) -> float:
    if isinstance(gas, str):
        if gas not in GASES:
            raise InputError(f"unknown lifting gas {gas!r}; choose from {', '.join(GASES)} "
                             f"or give a molar mass in kg/mol")
        return GASES[gas]
    m = require_positive("gas molar mass", gas, "kg/mol")
    if m >= AIR_MOLAR_MASS:
        raise InputError(f"gas molar mass {m:g} kg/mol is not lighter than air "
                         f"({AIR_MOLAR_MASS:.5g} kg/mol)")
    return m


def sphere_volume(radius_m: float) -> float:
    """Volume ``4/3 pi r^3`` [m^3] of a sphere of radius ``radius_m`` [m]."""
    return 4.0 / 3.0 * math.pi * require_positive("radius", radius_m, "m") ** 3


def gas_density(atmosphere: AtmosphereModel, altitude_m, gas: str | float = "helium"):
    """Density [kg/m^3] of a gas at ambient pressure and temperature, ``p M / (R T)``."""
    M = _molar_mass(gas)
    return (atmosphere.pressure(altitude_m) * M
            / (MOLAR_GAS_CONSTANT * atmosphere.temperature(altitude_m)))


class LiftModel:
    """Interface of a lift model."""

    def state(self, altitude_m, atmosphere: AtmosphereModel, gravity_m_s2: float):
        """``(B, m_gas)``: buoyancy [N] and gas mass [kg] at altitude [m] (arrays)."""
        raise NotImplementedError

    @property
    def volume(self) -> float | None:
        """Hull volume [m^3] (None for :class:`FixedLift`)."""
        return getattr(self, "volume_m3", None)

    def describe(self) -> str:
        """One line saying what the model is."""
        return type(self).__name__


@dataclass(frozen=True)
class FixedLift(LiftModel):
    """The paper's constant buoyancy ``F_b`` [N]; the gas mass is inside the aerostat's."""

    buoyancy_n: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "buoyancy_n", require_positive("buoyancy", self.buoyancy_n, "N"))

    def state(self, altitude_m, atmosphere, gravity_m_s2):
        z = np.asarray(altitude_m, dtype=float)
        return np.full(z.shape, self.buoyancy_n), np.zeros(z.shape)

    def describe(self) -> str:
        return f"fixed buoyancy {self.buoyancy_n:g} N"


@dataclass(frozen=True)
class ConstantVolumeLift(LiftModel):
    """Hull volume [m^3] and gas mass [kg] fixed: ``B = rho_air(z) Vol g``."""

    volume_m3: float
    gas_mass_kg: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "volume_m3", require_positive("volume", self.volume_m3, "m^3"))
        object.__setattr__(self, "gas_mass_kg",
                           require_positive("gas mass", self.gas_mass_kg, "kg"))

    @classmethod
    def filled_at(cls, volume_m3: float, altitude_m: float, atmosphere: AtmosphereModel,
                  gas: str | float = "helium") -> ConstantVolumeLift:
        """The hull filled (at ambient p, T) at ``altitude_m`` [m], then sealed."""
        rho = float(gas_density(atmosphere, altitude_m, gas))
        return cls(volume_m3, rho * volume_m3)

    def state(self, altitude_m, atmosphere, gravity_m_s2):
        B = atmosphere.density(altitude_m) * self.volume_m3 * gravity_m_s2
        return B, np.full(np.shape(B), self.gas_mass_kg)

    def describe(self) -> str:
        return f"constant volume {self.volume_m3:g} m^3, gas {self.gas_mass_kg:g} kg"


@dataclass(frozen=True)
class VentedLift(LiftModel):
    """A full hull of ``volume_m3`` [m^3] with the gas at ambient p and T, excess vented.

    ``gas`` is ``"helium"``, ``"hydrogen"`` or a molar mass [kg/mol].
    """

    volume_m3: float
    gas: str | float = "helium"

    def __post_init__(self) -> None:
        object.__setattr__(self, "volume_m3", require_positive("volume", self.volume_m3, "m^3"))
        _molar_mass(self.gas)

    def state(self, altitude_m, atmosphere, gravity_m_s2):
        B = atmosphere.density(altitude_m) * self.volume_m3 * gravity_m_s2
        return B, gas_density(atmosphere, altitude_m, self.gas) * self.volume_m3

    def describe(self) -> str:
        return f"vented hull {self.volume_m3:g} m^3 of {self.gas}"


@dataclass(frozen=True)
class PressureHeightLift(LiftModel):
    """Constant gross lift up to the pressure height [m] (ballonet), vented above it.

    The gas that fills the hull at ``pressure_height_m`` is kept; below it the rest of
    the hull holds ballonet air at ambient density, whose mass is returned with the gas
    mass (it is inertia and weight).
    """

    volume_m3: float
    pressure_height_m: float
    gas: str | float = "helium"

    def __post_init__(self) -> None:
        object.__setattr__(self, "volume_m3", require_positive("volume", self.volume_m3, "m^3"))
        object.__setattr__(self, "pressure_height_m",
                           require_finite("pressure height", self.pressure_height_m))
        _molar_mass(self.gas)

    def state(self, altitude_m, atmosphere, gravity_m_s2):
        z = np.asarray(altitude_m, dtype=float)
        Vol = self.volume_m3
        rho_air = atmosphere.density(z)
        rho_gas = gas_density(atmosphere, z, self.gas)
        m_kept = float(gas_density(atmosphere, self.pressure_height_m, self.gas)) * Vol
        gas_volume = np.minimum(m_kept / rho_gas, Vol)          # at ambient p, T
        m_below = m_kept + rho_air * (Vol - gas_volume)         # gas + ballonet air
        m_gas = np.where(z <= self.pressure_height_m, m_below, rho_gas * Vol)
        return rho_air * Vol * gravity_m_s2, m_gas

    def describe(self) -> str:
        return (f"pressure-height hull {self.volume_m3:g} m^3 of {self.gas}, pressure "
                f"height {self.pressure_height_m:g} m")


def gross_lift(model: LiftModel, altitude_m, atmosphere: AtmosphereModel,
               gravity_m_s2: float = 9.81):
    """Gross lift ``B - m_gas g`` [N] at altitude [m]."""
    B, m_gas = model.state(altitude_m, atmosphere, gravity_m_s2)
    return B - m_gas * gravity_m_s2


def net_lift(model: LiftModel, aerostat_mass_kg: float, altitude_m,
             atmosphere: AtmosphereModel, gravity_m_s2: float = 9.81):
    """Net lift ``B - (m + m_gas) g`` [N] of an aerostat of mass ``aerostat_mass_kg``."""
    return gross_lift(model, altitude_m, atmosphere, gravity_m_s2) - aerostat_mass_kg * gravity_m_s2


def ceiling_altitude(model: LiftModel, aerostat_mass_kg: float, atmosphere: AtmosphereModel,
                     gravity_m_s2: float = 9.81, *, low_m: float = 0.0,
                     high_m: float = 30000.0, load_n: float = 0.0) -> float:
    """Altitude [m] where the net lift minus ``load_n`` [N] vanishes (``brentq``).

    ``load_n`` is an extra downward load (e.g. the tether weight ``rhoA g L``): with it
    the result is the altitude where the lift is exhausted. Raises
    :class:`InputError` when the net lift does not change sign in ``[low_m, high_m]``
    (``math.inf`` is returned for a lift that never runs out, such as :class:`FixedLift`).
    """
    def f(z):
        return float(net_lift(model, aerostat_mass_kg, z, atmosphere, gravity_m_s2)) - load_n

    f_lo, f_hi = f(low_m), f(high_m)
    if f_lo <= 0.0:
        raise InputError(f"no net lift at {low_m:g} m ({f_lo:.6g} N)")
    if f_hi > 0.0:
        if isinstance(model, FixedLift):
            return math.inf
        raise InputError(f"net lift still {f_hi:.6g} N at {high_m:g} m: raise high_m")
    from scipy.optimize import brentq  # noqa: PLC0415 - heavy, loaded when used

    return float(brentq(f, low_m, high_m, xtol=1e-9, rtol=1e-14))


def check_pressure_height(model: LiftModel, target_altitude_m: float, *,
                          warn: bool = True) -> bool:
    """True (and a warning) when the target altitude [m] is above the pressure height.

    Only :class:`PressureHeightLift` has a pressure height; other models return False.
    """
    if not isinstance(model, PressureHeightLift):
        return False
    above = float(target_altitude_m) > model.pressure_height_m
    if above and warn:
        warnings.warn(f"target altitude {target_altitude_m:g} m is above the pressure height "
                      f"{model.pressure_height_m:g} m: the hull vents and the lift falls",
                      stacklevel=2)
    return above
