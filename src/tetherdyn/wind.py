"""Wind on the aerostat: wind fields, aerodynamic models, and the small-angle monitor.

Sign convention
---------------
The horizontal wind ``u`` and the lateral tether deflection ``y`` are positive in the
same direction: a positive (downwind) force on the aerostat pushes ``y`` positive. The
wind acts on the aerostat only, at altitude ``z = L(t)`` (the tether is nearly vertical,
so the aerostat's height is its tether length).

Wind fields
-----------
A field gives the wind speed ``u(z, t)`` [m/s] at altitude ``z`` [m] and time ``t`` [s],
and its derivatives ``u_z`` [1/s] and ``u_t`` [m/s^2]. Inputs broadcast against each
other with NumPy rules; a gust built with an array of ``k`` frequencies is a field with a
trailing axis of length ``k`` (one column per frequency: pass ``t[..., None]`` to get an
``(..., k)`` array). Fields add: ``profile + gust`` is a :class:`SumWind`.

* :class:`RepresentativeProfile` - the analytic default steady profile (a representative
  mid-latitude annual mean, *not* a measurement);
* :class:`TableProfile` - a steady profile from an ``altitude_m,speed_m_s`` table
  (linear or monotone-cubic interpolation); :func:`default_table` reads the packaged
  ``data/wind_profile.csv``;
* :class:`UniformWind` - a constant, uniform wind;
* :class:`UniformGust` - a uniform time-harmonic gust ``U sin(w t + phase)`` (paper
  Figs. 14-15);
* :class:`SumWind` - sums of fields.

Aerodynamic models
------------------
The aerostat is a sphere in the horizontal flow (paper eq. 28, the Tchen/Maxey-Riley
equation), with ``m_f`` the displaced air mass, ``C_a`` the added-mass coefficient
(1/2 for a sphere) and ``V`` the aerostat's lateral velocity::

    m dV/dt = m_f a_f - C_a m_f d/dt[V - u(Y(t), t)] + drag + F_cable

Moving the ``-C_a m_f dV/dt`` part to the left adds ``C_a m_f`` to the end mass; a drag
term linear in ``V`` becomes tip damping; the rest is a tip force depending on time
only. Three named models (:data:`MODELS`):

``"paper"``
    The paper's eq. 29 as written: fluid acceleration ``a_f = u_t + u u_z``, added-mass
    coupling through ``u_t`` only, Stokes drag ``-6 pi mu r (V - u)``. Its steady force
    is ``m_f u u_z`` (plus the Stokes term when a viscosity is given); this is what gives
    the paper's steady-wind offset (Fig. 13).
``"inviscid"``
    The same physics with consistent kinematics: for a horizontal flow that varies with
    altitude the fluid acceleration is ``Du/Dt = u_t`` (``u u_z`` is zero because ``u``
    has no vertical component), and following the aerostat ``d/dt u(Y(t), t) = u_t +
    Ldot u_z``. A steady uniform wind exerts no force (d'Alembert's paradox).
``"drag"``
    The engineering law (Morison form): the inviscid inertia terms plus quadratic drag
    ``-(1/2) rho C_D pi r^2 |V - u| (V - u)``. The drag is *linearised about the
    aerostat at rest* (``V = 0``): force ``(1/2) rho C_D pi r^2 |u| u`` plus damping
    ``rho C_D pi r^2 |u|``. The neglected remainder is ``(1/2) rho C_D pi r^2 V^2``,
    second order in the aerostat's speed, the same order the linear small-deflection
    model already drops; linearising keeps each step a linear tridiagonal solve (an
    implicit treatment of the quadratic term would need a Newton iteration per step for
    no gain in consistency). The damping depends on ``u`` at the aerostat, so this model
    needs a single-column wind (no frequency columns).

Stokes drag ``6 pi mu r`` (models "paper" and "inviscid") is kept for fidelity to eq. 28
but defaults to ``viscosity = 0`` as in the paper (which takes air to be inviscid): at
the aerostat's Reynolds number (about 1e8) the Stokes law is meaningless and its force
is a fraction of a newton.

All models return a :class:`~tetherdyn.model.TipLoad` in SI (kg, N s/m, N against
time in s); the :class:`~tetherdyn.model.Tether` converts. The paper's nondimensional
wind is ``u~ = u sqrt(rhoA / F) = u / c`` (its eq. 29): a gust
``u~ = 0.1 sin(w~ tbar)`` is :meth:`UniformGust.nondimensional`.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from scipy.interpolate import PchipInterpolator

    from .deployment import Deployment

from .errors import InputError, TetherdynWarning, require_finite, require_positive
from .model import TipLoad
from .system import System
from .tables import check_abscissa, read_columns

__all__ = [
    "WindField",
    "RepresentativeProfile",
    "TableProfile",
    "UniformWind",
    "UniformGust",
    "SumWind",
    "default_table",
    "DEFAULT_TABLE",
    "MODELS",
    "AeroModel",
    "aero_model",
    "tip_force",
    "tip_load",
    "inclination",
    "Inclination",
    "monitor_inclination",
]

DEFAULT_TABLE = "wind_profile.csv"
"""Packaged representative profile (``tetherdyn/data/wind_profile.csv``)."""


# ============================================================================ fields
class WindField:
    """Base class of wind fields: ``u(z, t)`` [m/s] with ``z`` [m] and ``t`` [s]."""

    #: True when the field does not depend on time.
    steady: bool = True
    #: True when the field does not depend on altitude.
    uniform: bool = True

    def speed(self, altitude, time):
        """Wind speed ``u`` [m/s] at altitude [m] and time [s] (arrays broadcast)."""
        raise NotImplementedError

    def altitude_derivative(self, altitude, time):
        """Vertical shear ``u_z`` [1/s]."""
        raise NotImplementedError

    def time_derivative(self, altitude, time):
        """Local acceleration ``u_t`` [m/s^2]."""
        raise NotImplementedError

    @property
    def columns(self) -> int | None:
        """Number of columns (gust frequencies), or None for a single field."""
        return None

    def describe(self) -> str:
        """One line saying what the field is."""
        return type(self).__name__

    def __add__(self, other: WindField) -> SumWind:
        if not isinstance(other, WindField):
            return NotImplemented
        return SumWind((self, other))


def _zero_like(altitude, time):
    if isinstance(time, float | int):     # one instant (the common call): no broadcast
        return np.zeros(np.shape(altitude))
    return np.zeros(np.broadcast_shapes(np.shape(altitude), np.shape(time)))


@dataclass(frozen=True)
class UniformWind(WindField):
    """A constant, uniform wind ``speed`` [m/s]."""

    speed_m_s: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "speed_m_s", require_finite("wind speed", self.speed_m_s))

    def speed(self, altitude, time):
        return self.speed_m_s + _zero_like(altitude, time)

    def altitude_derivative(self, altitude, time):
        return _zero_like(altitude, time)

    def time_derivative(self, altitude, time):
        return _zero_like(altitude, time)

    def describe(self) -> str:
        return f"uniform steady wind {self.speed_m_s:g} m/s"


@dataclass(frozen=True)
class RepresentativeProfile(WindField):
    """Analytic default steady profile: a background wind plus a Gaussian jet.

    ``u(z) = u_b + (u_j - u_b) exp(-((z - z_j) / w)^2)`` [m/s]. The defaults (``u_b`` =
    5 m/s, ``u_j`` = 35 m/s at ``z_j`` = 11 km, ``w`` = 6 km) give about 6 m/s near the
    ground, 20 m/s at 6 km and a 35 m/s jet at the tropopause, in line with published
    mid-latitude annual-mean statistics. It is a representative profile chosen for
    those statistics, not the measured profile the paper used (Badesha and Bunn), which
    is not published.
    """

    background_speed: float = 5.0
    jet_speed: float = 35.0
    jet_altitude: float = 11000.0
    jet_width: float = 6000.0

    steady = True
    uniform = False

    def __post_init__(self) -> None:
        require_finite("background_speed", self.background_speed)
        require_finite("jet_speed", self.jet_speed)
        require_finite("jet_altitude", self.jet_altitude)
        require_positive("jet_width", self.jet_width, "m")

    def _shape(self, altitude):
        s = (np.asarray(altitude, dtype=float) - self.jet_altitude) / self.jet_width
        return s, np.exp(-(s**2))

    def speed(self, altitude, time):
        _, g = self._shape(altitude)
        u = self.background_speed + (self.jet_speed - self.background_speed) * g
        return u + _zero_like(altitude, time)

    def altitude_derivative(self, altitude, time):
        s, g = self._shape(altitude)
        du = (self.jet_speed - self.background_speed) * g * (-2.0 * s / self.jet_width)
        return du + _zero_like(altitude, time)

    def time_derivative(self, altitude, time):
        return _zero_like(altitude, time)

    def describe(self) -> str:
        return (f"representative profile: {self.background_speed:g} m/s background, "
                f"{self.jet_speed:g} m/s jet at {self.jet_altitude:g} m, "
                f"width {self.jet_width:g} m")


INTERPOLATIONS = ("pchip", "linear")

MAX_TABLE_SPACING_M = 2000.0
"""Rows of a wind table further apart than this [m] are warned about (the packaged
table has a row every 250 m; the shear between distant rows is a guess)."""


@dataclass(frozen=True, eq=False)
class TableProfile(WindField):
    """Steady profile interpolated in a table of altitude [m] and speed [m/s].

    ``interpolation`` is ``"pchip"`` (monotone piecewise cubic, continuous shear, no
    overshoot between rows; the default) or ``"linear"`` (piecewise linear; the shear is
    the piecewise-constant slope, taken from the row above at a row). Outside the table
    the profile raises :class:`InputError` naming the altitude, unless ``extrapolate``
    is True, in which case the end values are held (constant speed, zero shear).
    """

    altitude: np.ndarray
    speed_m_s: np.ndarray
    interpolation: str = "pchip"
    extrapolate: bool = False
    source: str = "wind table"
    _pchip: PchipInterpolator | None = field(default=None, repr=False)

    steady = True
    uniform = False

    def __post_init__(self) -> None:
        z = np.array(self.altitude, dtype=float)
        u = np.array(self.speed_m_s, dtype=float)
        check_abscissa(z, "altitude_m", self.source)
        if u.shape != z.shape:
            raise InputError(f"{self.source}: speed_m_s must have one value per altitude")
        if not np.all(np.isfinite(u)):
            k = int(np.argmax(~np.isfinite(u)))
            raise InputError(f"{self.source}: speed_m_s is not finite at row {k + 1}")
        if self.interpolation not in INTERPOLATIONS:
            raise InputError(f"{self.source}: unknown interpolation {self.interpolation!r}; "
                             f"choose from {', '.join(INTERPOLATIONS)}")
        if z[0] > 0.0 and not self.extrapolate:
            raise InputError(f"{self.source}: altitude_m starts at {z[0]:g} m, above the winch "
                             "(0 m, the tether's first node); add a row at 0 m or set "
                             "wind.extrapolate = true")
        gaps = np.diff(z)
        if gaps.max() > MAX_TABLE_SPACING_M:
            k = int(np.argmax(gaps))
            warnings.warn(f"{self.source}: rows at {z[k]:g} m and {z[k + 1]:g} m are "
                          f"{gaps[k]:g} m apart, over {MAX_TABLE_SPACING_M:g} m: the shear "
                          "between them is interpolated, not measured", TetherdynWarning,
                          stacklevel=2)
        z.setflags(write=False)
        u.setflags(write=False)
        object.__setattr__(self, "altitude", z)
        object.__setattr__(self, "speed_m_s", u)
        if self.interpolation == "pchip":
            from scipy.interpolate import PchipInterpolator  # noqa: PLC0415 - heavy

            object.__setattr__(self, "_pchip", PchipInterpolator(z, u, extrapolate=False))

    @classmethod
    def from_csv(cls, path: str | Path, *, interpolation: str = "pchip",
                 extrapolate: bool = False) -> TableProfile:
        """Read a CSV table with columns ``altitude_m,speed_m_s`` (``#`` lines skipped)."""
        z, u = read_columns(path, ("altitude_m", "speed_m_s"))
        return cls(z, u, interpolation=interpolation, extrapolate=extrapolate,
                   source=f"wind table {path}")

    def _clip(self, altitude) -> tuple[np.ndarray, np.ndarray]:
        z = np.asarray(altitude, dtype=float)
        lo, hi = self.altitude[0], self.altitude[-1]
        if np.any(~np.isfinite(z)):
            raise InputError(f"{self.source}: altitude is not finite")
        outside = (z < lo) | (z > hi)
        if np.any(outside) and not self.extrapolate:
            bad = float(np.asarray(z)[outside].flat[0])
            raise InputError(
                f"{self.source}: altitude {bad:g} m is outside the table "
                f"[{lo:g}, {hi:g}] m (extend the table or allow extrapolation, which "
                f"holds the end values)"
            )
        return np.clip(z, lo, hi), outside

    def speed(self, altitude, time):
        z, _ = self._clip(altitude)
        if self._pchip is not None:
            u = self._pchip(z)
        else:
            u = np.interp(z, self.altitude, self.speed_m_s)
        return u + _zero_like(altitude, time)

    def altitude_derivative(self, altitude, time):
        z, outside = self._clip(altitude)
        if self._pchip is not None:
            du = self._pchip(z, 1)
        else:
            slopes = np.diff(self.speed_m_s) / np.diff(self.altitude)
            k = np.clip(np.searchsorted(self.altitude, z, side="right") - 1, 0, slopes.size - 1)
            du = slopes[k]
        du = np.where(outside, 0.0, du)
        return du + _zero_like(altitude, time)

    def time_derivative(self, altitude, time):
        self._clip(altitude)
        return _zero_like(altitude, time)

    def describe(self) -> str:
        return (f"{self.source}: {self.altitude.size} rows from {self.altitude[0]:g} to "
                f"{self.altitude[-1]:g} m, {self.interpolation} interpolation")


def default_table(*, interpolation: str = "pchip", extrapolate: bool = False) -> TableProfile:
    """The packaged representative profile ``data/wind_profile.csv``.

    It tabulates :class:`RepresentativeProfile` (defaults) from 0 to 20 km every 250 m;
    like it, it is representative, not the paper's measured profile.
    """
    path = resources.files("tetherdyn") / "data" / DEFAULT_TABLE
    with resources.as_file(path) as p:
        return TableProfile.from_csv(p, interpolation=interpolation, extrapolate=extrapolate)


@dataclass(frozen=True, eq=False)
class UniformGust(WindField):
    """Uniform time-harmonic gust ``u = U sin(w t + phase)``.

    ``amplitude`` U [m/s] and ``angular_frequency`` w [rad/s] may be arrays of the same
    length ``k``: the field then has ``k`` columns (trailing axis), one per frequency,
    as a frequency sweep needs.
    """

    amplitude: float | np.ndarray
    angular_frequency: float | np.ndarray
    phase: float = 0.0

    steady = False
    uniform = True

    def __post_init__(self) -> None:
        a = np.array(self.amplitude, dtype=float)
        w = np.array(self.angular_frequency, dtype=float)
        if a.ndim > 1 or w.ndim > 1:
            raise InputError("gust: amplitude and angular_frequency must be numbers or 1-D")
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(w))):
            raise InputError("gust: amplitude and angular_frequency must be finite")
        if np.any(w < 0):
            raise InputError("gust: angular_frequency must be non-negative [rad/s]")
        try:
            np.broadcast_shapes(a.shape, w.shape)
        except ValueError:
            raise InputError("gust: amplitude and angular_frequency lengths differ") from None
        require_finite("gust phase", self.phase)
        object.__setattr__(self, "amplitude", a if a.ndim else float(a))
        object.__setattr__(self, "angular_frequency", w if w.ndim else float(w))

    @classmethod
    def nondimensional(cls, system: System, amplitude: float, angular_frequency,
                       phase: float = 0.0) -> UniformGust:
        """Gust from the paper's nondimensional ``u~ = u / c`` and ``w~ = w L0 / c``."""
        return cls(np.asarray(amplitude, dtype=float) * system.velocity_scale,
                   system.frequency_to_si(np.asarray(angular_frequency, dtype=float)), phase)

    @property
    def columns(self) -> int | None:
        shape = np.broadcast_shapes(np.shape(self.amplitude), np.shape(self.angular_frequency))
        return shape[0] if shape else None

    def _arg(self, time):
        return self.angular_frequency * np.asarray(time, dtype=float) + self.phase

    def speed(self, altitude, time):
        return self.amplitude * np.sin(self._arg(time)) + _zero_like(altitude, 0.0)

    def altitude_derivative(self, altitude, time):
        return 0.0 * self.speed(altitude, time)

    def time_derivative(self, altitude, time):
        return (self.amplitude * self.angular_frequency * np.cos(self._arg(time))
                + _zero_like(altitude, 0.0))

    def describe(self) -> str:
        k = self.columns
        if k is None:
            return (f"uniform gust {self.amplitude:g} m/s at "
                    f"{self.angular_frequency:g} rad/s")
        w = np.asarray(self.angular_frequency)
        return f"uniform gust, {k} frequencies {w.min():g}..{w.max():g} rad/s"


@dataclass(frozen=True)
class SumWind(WindField):
    """The sum of several fields."""

    fields: tuple[WindField, ...]

    def __post_init__(self) -> None:
        flat: list[WindField] = []
        for f in self.fields:
            if not isinstance(f, WindField):
                raise InputError(f"wind: cannot add {type(f).__name__} to a wind field")
            flat.extend(f.fields if isinstance(f, SumWind) else (f,))
        cols = {f.columns for f in flat} - {None}
        if len(cols) > 1:
            raise InputError("wind: fields with different numbers of columns cannot be added")
        object.__setattr__(self, "fields", tuple(flat))

    @property
    def steady(self) -> bool:  # type: ignore[override]
        return all(f.steady for f in self.fields)

    @property
    def uniform(self) -> bool:  # type: ignore[override]
        return all(f.uniform for f in self.fields)

    @property
    def columns(self) -> int | None:
        cols = {f.columns for f in self.fields} - {None}
        return cols.pop() if cols else None

    def speed(self, altitude, time):
        return sum(f.speed(altitude, time) for f in self.fields)

    def altitude_derivative(self, altitude, time):
        return sum(f.altitude_derivative(altitude, time) for f in self.fields)

    def time_derivative(self, altitude, time):
        return sum(f.time_derivative(altitude, time) for f in self.fields)

    def describe(self) -> str:
        return " + ".join(f.describe() for f in self.fields)


# ========================================================================= models
MODELS: dict[str, str] = {
    "paper": "paper eq. 29: m_f (u_t + u u_z) + C_a m_f u_t, Stokes drag",
    "inviscid": "consistent: m_f u_t + C_a m_f (u_t + Ldot u_z), Stokes drag",
    "drag": "Morison: m_f u_t + C_a m_f (u_t + Ldot u_z) + quadratic drag linearised at V=0",
}


@dataclass(frozen=True)
class AeroModel:
    """A named aerodynamic model of the wind force on the aerostat.

    Parameters
    ----------
    name:
        One of :data:`MODELS`: ``"paper"``, ``"inviscid"`` or ``"drag"``.
    added_mass_coefficient:
        ``C_a`` (1/2 for a sphere); the added mass is ``C_a m_f`` [kg].
    drag_coefficient:
        ``C_D`` of the quadratic drag on the frontal area ``pi r^2`` (model "drag"
        only). Default 0.2: a sphere at the supercritical Reynolds numbers (about 1e8)
        of a 60 m aerostat in wind.
    viscosity:
        Dynamic viscosity ``mu`` [Pa s] of the Stokes drag ``6 pi mu r`` (models
        "paper" and "inviscid"); default 0, as in the paper.
    """

    name: str = "paper"
    added_mass_coefficient: float = 0.5
    drag_coefficient: float = 0.2
    viscosity: float = 0.0

    def __post_init__(self) -> None:
        if self.name not in MODELS:
            raise InputError(f"unknown aerodynamic model {self.name!r}; choose from "
                             f"{', '.join(MODELS)}")
        for key in ("added_mass_coefficient", "drag_coefficient", "viscosity"):
            x = require_finite(key, getattr(self, key))
            if x < 0:
                raise InputError(f"{key} must be non-negative, got {x:g}")
            object.__setattr__(self, key, x)

    def added_mass(self, system: System) -> float:
        """Added mass ``C_a m_f`` [kg]."""
        return self.added_mass_coefficient * system.displaced_air_mass

    def stokes_damping(self, system: System) -> float:
        """Stokes damping ``6 pi mu r`` [N s/m] (zero for the "drag" model)."""
        if self.name == "drag":
            return 0.0
        return 6.0 * math.pi * self.viscosity * system.radius

    def as_attrs(self) -> dict[str, object]:
        """Description for result attributes."""
        return {"aero_model": self.name, "aero_model_description": MODELS[self.name],
                "added_mass_coefficient": self.added_mass_coefficient,
                "drag_coefficient": self.drag_coefficient, "viscosity_Pa_s": self.viscosity}


def aero_model(name: str = "paper", *, added_mass_coefficient: float = 0.5,
               drag_coefficient: float = 0.2, viscosity: float = 0.0) -> AeroModel:
    """Build a named :class:`AeroModel` (see :data:`MODELS`)."""
    return AeroModel(name, added_mass_coefficient, drag_coefficient, viscosity)


def tip_force(model: AeroModel, system: System, wind: WindField, altitude, rate, time):
    """Wind force on the aerostat at rest (``V = 0``) [N], and the tip damping [N s/m].

    ``altitude`` [m] is the aerostat's height ``L``, ``rate`` [m/s] its climb rate
    ``Ldot``, ``time`` [s]; arrays broadcast (and with a multi-column gust, the result
    has its columns on the trailing axis). The total lateral force on an aerostat moving
    at ``V`` is ``force - damping V - added_mass dV/dt``; the added mass is
    :meth:`AeroModel.added_mass`. Returns ``(force, damping)``.
    """
    u = wind.speed(altitude, time)
    # a steady field's u_t is 0 (its altitudes were checked by speed): no second look-up
    ut = np.zeros(np.shape(u)) if wind.steady else wind.time_derivative(altitude, time)
    uz = wind.altitude_derivative(altitude, time)
    mf = system.displaced_air_mass
    ma = model.added_mass(system)
    if model.name == "paper":
        force = mf * (ut + u * uz) + ma * ut
    else:
        force = mf * ut + ma * (ut + np.asarray(rate, dtype=float) * uz)
    if model.name == "drag":
        k = 0.5 * system.air_density * model.drag_coefficient * math.pi * system.radius**2
        force = force + k * np.abs(u) * u
        damping = 2.0 * k * np.abs(u)
    else:
        c = model.stokes_damping(system)
        force = force + c * u
        damping = c + 0.0 * u
    return force, damping


def tip_load(model: AeroModel, wind: WindField, deployment: Deployment) -> TipLoad:
    """The :class:`~tetherdyn.model.TipLoad` of ``model`` in ``wind`` along a deployment.

    SI: added mass [kg], damping [N s/m] and force [N] as functions of time [s]; the
    force returns one value per wind column. The "drag" model's damping follows ``|u|``
    at the aerostat, so it needs a single-column wind.
    """
    if not isinstance(model, AeroModel):
        raise InputError("tip_load: model must be an AeroModel (see aero_model())")
    if not isinstance(wind, WindField):
        raise InputError("tip_load: wind must be a WindField")
    s = deployment.system
    if model.name == "drag" and wind.columns is not None:
        raise InputError("the 'drag' model's damping depends on the wind at the aerostat, so "
                         "it cannot share one integration across gust columns; use 'paper' "
                         "or 'inviscid' for sweeps")

    def force(t_s):
        L, v, _ = deployment.state_si(t_s)
        return tip_force(model, s, wind, L, v, t_s)[0]

    def many(t_s):
        # all instants in one call (the integrator's stage times): (m,) or (m, columns)
        t_s = np.asarray(t_s, dtype=float).reshape(-1, 1)
        L, v, _ = deployment.state_si(t_s)
        return tip_force(model, s, wind, L, v, t_s)[0]

    force.many = many

    if model.name == "drag":
        def damping(t_s):
            L, v, _ = deployment.state_si(t_s)
            return float(tip_force(model, s, wind, L, v, t_s)[1])
    else:
        damping = float(model.stokes_damping(s))
    return TipLoad(added_mass_kg=float(model.added_mass(s)), damping_n_s_m=damping,
                   force_n=force)


# ======================================================================== monitor
def inclination(q: np.ndarray, nodes: np.ndarray, length) -> np.ndarray:
    """Inclination of each tether element from the vertical [rad].

    ``q`` nodal deflections ``eta`` on the free nodes, shape ``(nt, n)`` or
    ``(nt, n, k)``; ``nodes`` the mesh nodes ``z`` (``n + 1`` values, node 0 fixed);
    ``length`` the nondimensional length ``l`` at each instant (nt,). The slope is
    ``dy/dx = eta_z / l``. Returns ``(nt, n)`` or ``(nt, n, k)``.
    """
    q = np.asarray(q, dtype=float)
    ell = np.asarray(length, dtype=float)
    full = np.concatenate([np.zeros_like(q[:, :1]), q], axis=1)
    h = np.diff(np.asarray(nodes, dtype=float))
    shape = (ell.size, h.size) + (1,) * (q.ndim - 2)
    slope = np.diff(full, axis=1) / (h[None, :] * ell[:, None]).reshape(shape)
    return np.arctan(slope)


@dataclass(frozen=True)
class Inclination:
    """The tether's inclination along a run, against the small-angle limit.

    ``max_deg`` (nt, k): largest element inclination [deg] at each output time;
    ``tip_deg`` (nt, k): the top element's; ``limit_deg`` the threshold; ``exceeded``
    whether it was passed; ``first_time_s`` / ``first_length_m`` when (None if never);
    ``warning`` a one-line message, or None.
    """

    time_s: np.ndarray
    max_deg: np.ndarray
    tip_deg: np.ndarray
    limit_deg: float
    exceeded: bool
    first_time_s: float | None
    first_length_m: float | None
    warning: str | None

    @property
    def peak_deg(self) -> float:
        """Largest inclination over the whole run [deg]."""
        return float(np.max(self.max_deg)) if self.max_deg.size else 0.0


def monitor_inclination(solution, *, limit_deg: float = 5.0) -> Inclination:
    """Check a :class:`~tetherdyn.integrate.Solution` against the small-angle range.

    The linear model assumes ``sin(theta) ~ tan(theta) ~ theta`` and ignores the change
    of tension with deflection (relative error about ``theta^2 / 2``: 0.4 % at 5 deg,
    1.5 % at 10 deg). ``limit_deg`` [deg] is the threshold (default 5 deg, close to the
    integrator's default slope limit 0.1).
    """
    if not all(hasattr(solution, a) for a in ("q_nondim", "disc", "length_nondim")):
        raise InputError(f"monitor_inclination: needs a Solution of tetherdyn.simulate, got "
                         f"{type(solution).__name__}")
    lim = require_positive("inclination limit", limit_deg, "deg")
    if lim >= 90:
        raise InputError(f"inclination limit must be below 90 deg, got {lim:g}")
    th = np.degrees(np.abs(inclination(solution.q_nondim, solution.disc.mesh.nodes,
                                       solution.length_nondim)))
    mx = th.max(axis=1)
    tip = th[:, -1]
    over = np.nonzero(np.any(mx > lim, axis=-1))[0]
    t_s = solution.time_s
    if over.size:
        i = int(over[0])
        t1, L1 = float(t_s[i]), float(solution.length_m[i])
        msg = (f"warning: tether inclination {float(np.max(mx)):.3g} deg exceeds the "
               f"small-angle limit {lim:g} deg from t = {t1:.6g} s (L = {L1:.6g} m); "
               f"the linear model is outside its range")
        return Inclination(t_s, mx, tip, lim, True, t1, L1, msg)
    return Inclination(t_s, mx, tip, lim, False, None, None, None)

