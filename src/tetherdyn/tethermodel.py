"""Physical description of the nonlinear model: elastic tether, aerostat, 3D steady wind.

* :class:`TetherLine` - mass per length, axial stiffness ``EA`` (``math.inf`` =
  inextensible), diameter and Morison drag coefficients, optional working load and
  breaking strength.
* :class:`Aerostat` - mass (hull and payload, without the lifting gas), sphere radius,
  lift model (:mod:`tetherdyn.lift`), drag model (:mod:`tetherdyn.aerodynamics`) and
  added-mass coefficient.
* :class:`HorizontalWind` - a steady horizontal wind: speed against altitude from any
  :class:`~tetherdyn.wind.WindField` (or a table) and a direction, constant or tabulated.

Coordinates: ``x`` east, ``y`` north, ``z`` up, winch at the origin. Wind directions are
METEOROLOGICAL: the direction the wind blows FROM, in degrees clockwise from north. The
default 270 deg (a westerly) blows towards ``+x``, so a planar solution lies in the
``x``-``z`` plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from scipy.interpolate import PchipInterpolator

from .aerodynamics import ConstantDrag, DragModel
from .errors import InputError, require_finite, require_positive
from .lift import FixedLift, LiftModel, sphere_volume
from .system import System
from .tables import check_abscissa, read_columns
from .wind import TableProfile, UniformWind, WindField

__all__ = ["TetherLine", "Aerostat", "HorizontalWind", "direction_vector"]


def _non_negative(name: str, value: float, unit: str = "") -> float:
    x = require_finite(name, value)
    if x < 0.0:
        u = f" {unit}" if unit else ""
        raise InputError(f"{name} must be non-negative, got {x:g}{u}")
    return x


@dataclass(frozen=True)
class TetherLine:
    """An elastic tether.

    Parameters
    ----------
    mass_per_length_kg_m:
        Unstretched mass per length ``rhoA`` [kg/m].
    axial_stiffness_n:
        ``EA`` [N]; ``math.inf`` for an inextensible tether.
    diameter_m:
        Diameter ``d`` [m] for the drag (0: no tether drag).
    normal_drag_coefficient, tangential_drag_coefficient:
        ``C_dn`` and ``C_dt`` of the Morison drag (MoorDyn's form; ``C_dt`` multiplies
        ``pi d``).
    working_load_n, breaking_strength_n:
        Optional limits [N] (the operating envelope checks the working load).
    """

    mass_per_length_kg_m: float
    axial_stiffness_n: float = math.inf
    diameter_m: float = 0.0
    normal_drag_coefficient: float = 1.2
    tangential_drag_coefficient: float = 0.008
    working_load_n: float | None = None
    breaking_strength_n: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass_per_length_kg_m", require_positive(
            "tether mass per length", self.mass_per_length_kg_m, "kg/m"))
        ea = float(self.axial_stiffness_n)
        if not ea > 0.0:  # NaN and non-positive refused; inf allowed
            raise InputError(f"axial stiffness EA must be positive (math.inf for "
                             f"inextensible), got {self.axial_stiffness_n!r} N")
        object.__setattr__(self, "axial_stiffness_n", ea)
        object.__setattr__(self, "diameter_m", _non_negative("tether diameter",
                                                             self.diameter_m, "m"))
        for key in ("normal_drag_coefficient", "tangential_drag_coefficient"):
            object.__setattr__(self, key, _non_negative(key.replace("_", " "),
                                                        getattr(self, key)))
        for key in ("working_load_n", "breaking_strength_n"):
            v = getattr(self, key)
            if v is not None:
                object.__setattr__(self, key, require_positive(key.replace("_n", "").replace(
                    "_", " "), v, "N"))

    @property
    def inextensible(self) -> bool:
        """True when ``EA`` is infinite."""
        return math.isinf(self.axial_stiffness_n)

    @property
    def has_drag(self) -> bool:
        """True when the tether has a drag area."""
        return self.diameter_m > 0.0 and (self.normal_drag_coefficient > 0.0
                                          or self.tangential_drag_coefficient > 0.0)

    @classmethod
    def from_system(cls, system: System, **kwargs) -> TetherLine:
        """The tether of a :class:`~tetherdyn.system.System`; other fields as keywords."""
        return cls(system.tether_mass_per_length, **kwargs)

    def with_stiffness(self, axial_stiffness_n: float) -> TetherLine:
        """The same tether with another ``EA`` [N]."""
        return replace(self, axial_stiffness_n=axial_stiffness_n)


@dataclass(frozen=True)
class Aerostat:
    """A spherical aerostat.

    ``mass_kg`` is the hull and payload without the lifting gas (for :class:`FixedLift`
    the gas is inside it, as in the paper); ``radius_m`` sets the volume and the frontal
    area; ``drag`` is a :class:`~tetherdyn.aerodynamics.DragModel`;
    ``added_mass_coefficient`` is ``C_a`` (1/2 for a sphere; the statics do not use it,
    the pay-out state does through ``Lddot``).
    """

    mass_kg: float
    radius_m: float
    lift: LiftModel
    drag: DragModel = field(default_factory=ConstantDrag)
    added_mass_coefficient: float = 0.5

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass_kg", require_positive("aerostat mass", self.mass_kg,
                                                             "kg"))
        object.__setattr__(self, "radius_m", require_positive("aerostat radius",
                                                              self.radius_m, "m"))
        if not isinstance(self.lift, LiftModel):
            raise InputError(f"aerostat lift must be a lift model, got {self.lift!r}")
        if not isinstance(self.drag, DragModel):
            raise InputError(f"aerostat drag must be a drag model, got {self.drag!r}")
        object.__setattr__(self, "added_mass_coefficient", _non_negative(
            "added mass coefficient", self.added_mass_coefficient))

    @property
    def volume_m3(self) -> float:
        """Sphere volume [m^3]."""
        return sphere_volume(self.radius_m)

    @property
    def frontal_area_m2(self) -> float:
        """``pi r^2`` [m^2]."""
        return math.pi * self.radius_m**2

    @classmethod
    def from_system(cls, system: System, *, drag: DragModel | None = None,
                    added_mass_coefficient: float = 0.5) -> Aerostat:
        """The aerostat of a :class:`~tetherdyn.system.System`: fixed buoyancy ``F_b``."""
        return cls(system.aerostat_mass, system.radius, FixedLift(system.buoyancy),
                   ConstantDrag() if drag is None else drag, added_mass_coefficient)


def direction_vector(direction_deg) -> np.ndarray:
    """Unit vector (..., 3) the wind blows TOWARDS for a meteorological direction [deg]."""
    th = np.radians(np.asarray(direction_deg, dtype=float))
    return np.stack([-np.sin(th), -np.cos(th), np.zeros_like(th)], axis=-1)


@dataclass(frozen=True, eq=False)
class HorizontalWind:
    """A steady horizontal wind: speed from a :class:`~tetherdyn.wind.WindField`, direction.

    ``direction_deg`` is meteorological (FROM, clockwise from north), a constant, or
    tabulated with ``direction_altitude_m`` (interpolated on the unit circle, held
    constant outside the table). ``scale`` multiplies the speed (wind ramps, scaled
    profiles). Only the field's steady part is used (``time = 0``).
    """

    field: WindField
    direction_deg: float | np.ndarray = 270.0
    direction_altitude_m: np.ndarray | None = None
    scale: float = 1.0
    _dir: PchipInterpolator | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.field, WindField):
            raise InputError(f"wind speed must be a wind field, got {self.field!r}")
        object.__setattr__(self, "scale", require_finite("wind scale", self.scale))
        d = np.asarray(self.direction_deg, dtype=float)
        if self.direction_altitude_m is None:
            if d.ndim != 0 or not np.isfinite(d):
                raise InputError("wind direction must be one finite number of degrees "
                                 "unless direction altitudes are given")
            object.__setattr__(self, "direction_deg", float(d))
        else:
            z = np.asarray(self.direction_altitude_m, dtype=float)
            check_abscissa(z, "direction altitude_m", "wind directions")
            if d.shape != z.shape or not np.all(np.isfinite(d)):
                raise InputError("wind directions: one finite direction per altitude")
            from scipy.interpolate import PchipInterpolator  # noqa: PLC0415 - heavy

            object.__setattr__(self, "_dir", PchipInterpolator(
                z, direction_vector(d)[:, :2], extrapolate=False))
            object.__setattr__(self, "_zrange", (z[0], z[-1]))

    @classmethod
    def uniform(cls, speed_m_s: float, direction_deg: float = 270.0) -> HorizontalWind:
        """A uniform wind of ``speed_m_s`` [m/s]."""
        return cls(UniformWind(speed_m_s), direction_deg)

    @classmethod
    def from_table(cls, altitude_m, speed_m_s, direction_deg=None, *,
                   require_direction: bool = False, source: str = "wind table",
                   extrapolate: bool = True) -> HorizontalWind:
        """A tabulated profile (pchip); directions per row, or 270 deg if not required."""
        speed = TableProfile(np.asarray(altitude_m, float), np.asarray(speed_m_s, float),
                             extrapolate=extrapolate, source=source)
        if direction_deg is None:
            if require_direction:
                raise InputError(f"{source}: no wind directions given, and directions are "
                                 f"required (add a direction_deg column)")
            return cls(speed)
        d = np.asarray(direction_deg, dtype=float)
        if d.ndim == 0:
            return cls(speed, float(d))
        return cls(speed, d, np.asarray(altitude_m, float))

    @classmethod
    def from_csv(cls, path: str | Path, *, require_direction: bool = True,
                 extrapolate: bool = True) -> HorizontalWind:
        """Read ``altitude_m,speed_m_s[,direction_deg]`` (direction required by default)."""
        try:
            z, u, d = read_columns(path, ("altitude_m", "speed_m_s", "direction_deg"))
        except InputError as err:
            if "direction_deg" not in str(err):
                raise
            if require_direction:
                raise InputError(f"wind table {path}: no direction_deg column, and "
                                 f"directions are required") from None
            z, u = read_columns(path, ("altitude_m", "speed_m_s"))
            d = None
        return cls.from_table(z, u, d, source=f"wind table {path}", extrapolate=extrapolate)

    def scaled(self, factor: float) -> HorizontalWind:
        """The same wind with its speed multiplied by ``factor``."""
        return replace(self, scale=self.scale * factor, _dir=None)

    def unit(self, altitude_m) -> np.ndarray:
        """Unit vector (..., 3) the wind blows towards at altitude [m]."""
        z = np.asarray(altitude_m, dtype=float)
        if self._dir is None:
            return np.broadcast_to(direction_vector(self.direction_deg), z.shape + (3,))
        lo, hi = self._zrange
        e = self._dir(np.clip(z, lo, hi))
        e = e / np.linalg.norm(e, axis=-1, keepdims=True)
        return np.concatenate([e, np.zeros(z.shape + (1,))], axis=-1)

    def speed(self, altitude_m):
        """Speed [m/s] at altitude [m] (scale applied)."""
        return self.scale * self.field.speed(altitude_m, 0.0)

    def velocity(self, altitude_m) -> np.ndarray:
        """Wind velocity (..., 3) [m/s] at altitude [m]."""
        return self.speed(altitude_m)[..., None] * self.unit(altitude_m)

    def describe(self) -> str:
        """One line."""
        d = (f"{self.direction_deg:g} deg" if self._dir is None else "tabulated directions")
        return f"{self.field.describe()} x {self.scale:g}, from {d} (meteorological)"
