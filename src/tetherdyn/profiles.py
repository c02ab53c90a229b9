"""Wind profile sets: many steady profiles at once (a climatology) for ensembles.

A :class:`WindProfileSet` holds named :class:`WindProfile` s, each a table of altitude
[m] above the winch with the eastward and northward wind [m/s] and, optionally, the air
density [kg/m^3] and temperature [K]. Sources:

* :func:`read_profiles_netcdf` - a NetCDF file with dimensions ``profile`` (or ``time``)
  x ``altitude`` and variables ``eastward_wind`` / ``northward_wind`` [m/s], optional
  ``air_density`` / ``air_temperature`` and the dates (a datetime ``time`` dimension or
  a ``profile_time`` variable; written back by :func:`write_profiles`);
* :func:`read_soundings` - a folder of CSV soundings ``altitude_m,speed_m_s,direction_deg``
  (direction meteorological, FROM), one profile per file named after it;
* :func:`synthetic_climatology` - the representative profile
  (:class:`~tetherdyn.wind.RepresentativeProfile`) scaled by percentiles of a lognormal
  spread: a labelled synthetic set (attribute ``synthetic = "true"``; every description
  says "synthetic"), not measured data.

Validation (:meth:`WindProfileSet.validate`) checks each profile on its own - altitude
strictly increasing from the ground, no hole wider than ``max_gap_m``, coverage up to a
target altitude, no NaN - and returns one :class:`ProfileStatus` per profile naming the
failing profile and the reason; a bad profile never stops the others (a CSV that cannot
be read becomes a profile carrying its load error).
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.interpolate import PchipInterpolator
from scipy.special import ndtri

from .atmosphere import AtmosphereModel
from .errors import InputError
from .results import cf_attrs, netcdf_attrs, read_netcdf, write_netcdf
from .tables import read_columns
from .tethermodel import HorizontalWind
from .wind import MAX_TABLE_SPACING_M, RepresentativeProfile

__all__ = [
    "WindProfile",
    "WindProfileSet",
    "ProfileStatus",
    "ProfileAtmosphere",
    "read_profiles_netcdf",
    "read_soundings",
    "synthetic_climatology",
    "write_profiles",
]

_R_AIR = 287.05287          # specific gas constant of dry air [J/(kg K)] (ISA)


@dataclass(frozen=True)
class ProfileStatus:
    """Validation outcome of one profile: ``ok`` or the ``reason`` it failed."""

    name: str
    ok: bool
    reason: str = ""


@dataclass(frozen=True, eq=False)
class WindProfile:
    """One steady profile: altitude [m], eastward/northward wind [m/s], optional air.

    ``error`` is set (and the arrays may be empty) when the profile could not be read;
    ``time`` is the sounding's date (UTC, to the second) when known (then the ensembles
    summarise per month).
    """

    name: str
    altitude_m: np.ndarray
    eastward_m_s: np.ndarray
    northward_m_s: np.ndarray
    air_density_kg_m3: np.ndarray | None = None
    air_temperature_k: np.ndarray | None = None
    description: str = ""
    error: str | None = None
    time: np.datetime64 | None = None

    def __post_init__(self) -> None:
        if self.time is not None:
            object.__setattr__(self, "time", np.datetime64(self.time, "s"))
        for name in ("altitude_m", "eastward_m_s", "northward_m_s", "air_density_kg_m3",
                     "air_temperature_k"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, np.asarray(v, dtype=float).ravel())
        n = self.altitude_m.size
        for name in ("eastward_m_s", "northward_m_s", "air_density_kg_m3",
                     "air_temperature_k"):
            v = getattr(self, name)
            if v is not None and v.size != n:
                raise InputError(f"wind profile {self.name!r}: {name} has {v.size} values "
                                 f"for {n} altitudes")

    @classmethod
    def from_speed_direction(cls, name: str, altitude_m, speed_m_s, direction_deg,
                             **kwargs) -> WindProfile:
        """From speed [m/s] and meteorological direction (FROM, deg clockwise from N)."""
        th = np.radians(np.asarray(direction_deg, dtype=float))
        u = np.asarray(speed_m_s, dtype=float)
        return cls(name, altitude_m, -u * np.sin(th), -u * np.cos(th), **kwargs)

    @property
    def speed_m_s(self) -> np.ndarray:
        """Horizontal speed [m/s]."""
        return np.hypot(self.eastward_m_s, self.northward_m_s)

    @property
    def direction_deg(self) -> np.ndarray:
        """Meteorological direction the wind blows FROM [deg, 0..360)."""
        return np.degrees(np.arctan2(-self.eastward_m_s, -self.northward_m_s)) % 360.0

    def validate(self, target_altitude_m: float | None = None, *,
                 max_gap_m: float = MAX_TABLE_SPACING_M,
                 max_start_m: float = 0.0) -> ProfileStatus:
        """Check this profile (see the module docstring); never raises."""
        def bad(reason: str) -> ProfileStatus:
            return ProfileStatus(self.name, False, f"profile {self.name!r}: {reason}")

        if self.error is not None:
            return bad(self.error)
        z = self.altitude_m
        if z.size < 2:
            return bad("fewer than two altitudes")
        for label, v in (("altitude", z), ("eastward wind", self.eastward_m_s),
                         ("northward wind", self.northward_m_s),
                         ("air density", self.air_density_kg_m3),
                         ("air temperature", self.air_temperature_k)):
            if v is not None and not np.all(np.isfinite(v)):
                k = int(np.argmax(~np.isfinite(v)))
                at = f" at {z[k]:g} m" if np.isfinite(z[k]) else ""
                return bad(f"{label} is NaN or not finite at level {k + 1}{at}")
        d = np.diff(z)
        if np.any(d <= 0):
            k = int(np.argmax(d <= 0))
            return bad(f"altitude is not strictly increasing at level {k + 2} "
                       f"({z[k + 1]:g} m after {z[k]:g} m)")
        if z[0] > max_start_m:
            return bad(f"starts at {z[0]:g} m, above the ground (at most {max_start_m:g} m)")
        if d.max() > max_gap_m:
            k = int(np.argmax(d))
            return bad(f"hole between {z[k]:g} m and {z[k + 1]:g} m ({d[k]:g} m, over "
                       f"{max_gap_m:g} m)")
        if target_altitude_m is not None and z[-1] < target_altitude_m:
            return bad(f"reaches {z[-1]:g} m, below the target altitude "
                       f"{target_altitude_m:g} m")
        for label, v in (("air density", self.air_density_kg_m3),
                         ("air temperature", self.air_temperature_k)):
            if v is not None and np.any(v <= 0):
                return bad(f"{label} is not positive")
        return ProfileStatus(self.name, True)

    def wind(self) -> HorizontalWind:
        """The profile as a :class:`HorizontalWind` (pchip; end values held outside)."""
        return HorizontalWind.from_table(self.altitude_m, self.speed_m_s, self.direction_deg,
                                         source=f"wind profile {self.name!r}",
                                         extrapolate=True)

    def atmosphere(self, base: AtmosphereModel) -> AtmosphereModel:
        """The profile's air over ``base`` (``base`` itself if it carries none)."""
        if self.air_density_kg_m3 is None and self.air_temperature_k is None:
            return base
        return ProfileAtmosphere(self.altitude_m, self.air_density_kg_m3,
                                 self.air_temperature_k, base)


@dataclass(frozen=True, eq=False)
class ProfileAtmosphere(AtmosphereModel):
    """Air of a profile: tabulated density and/or temperature (pchip, ends held).

    Missing quantities come from ``base``: with only a temperature, the density is
    ``base`` pressure / (R T); with only a density, the temperature is ``base``'s.
    The pressure is ``rho R T``; the viscosity Sutherland's law of the temperature.
    """

    altitude_m: np.ndarray
    density_kg_m3: np.ndarray | None
    temperature_k: np.ndarray | None
    base: AtmosphereModel
    _rho: PchipInterpolator | None = field(default=None, repr=False)
    _temp: PchipInterpolator | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        z = np.asarray(self.altitude_m, dtype=float)
        if self.density_kg_m3 is not None:
            object.__setattr__(self, "_rho", PchipInterpolator(z, self.density_kg_m3))
        if self.temperature_k is not None:
            object.__setattr__(self, "_temp", PchipInterpolator(z, self.temperature_k))

    def _z(self, altitude_m):
        z = np.asarray(altitude_m, dtype=float)
        if not np.all(np.isfinite(z)):
            raise InputError("atmosphere: altitude is not finite")
        return np.clip(z, self.altitude_m[0], self.altitude_m[-1]), z

    def temperature(self, altitude_m):
        zc, z = self._z(altitude_m)
        return self._temp(zc) if self._temp is not None else self.base.temperature(z)

    def density(self, altitude_m):
        zc, z = self._z(altitude_m)
        if self._rho is not None:
            return self._rho(zc)
        return self.base.pressure(z) / (_R_AIR * self.temperature(z))

    def density_gradient(self, altitude_m):
        zc, z = self._z(altitude_m)
        inside = (z >= self.altitude_m[0]) & (z <= self.altitude_m[-1])
        if self._rho is not None:
            return np.where(inside, self._rho(zc, 1), 0.0)
        h = 1.0
        return (self.density(z + h) - self.density(z - h)) / (2 * h)

    def pressure(self, altitude_m):
        return self.density(altitude_m) * _R_AIR * self.temperature(altitude_m)

    def viscosity(self, altitude_m):
        t = self.temperature(altitude_m)
        return 1.458e-6 * t**1.5 / (t + 110.4)

    def describe(self) -> str:
        have = [n for n, v in (("density", self.density_kg_m3),
                               ("temperature", self.temperature_k)) if v is not None]
        return f"profile air ({' and '.join(have)}) over {self.base.describe()}"


@dataclass(frozen=True, eq=False)
class WindProfileSet:
    """Named wind profiles and the set's attributes (``synthetic``, ``source``, ...)."""

    profiles: tuple[WindProfile, ...]
    attrs: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "profiles", tuple(self.profiles))
        names = [p.name for p in self.profiles]
        if len(set(names)) != len(names):
            dup = next(n for n in names if names.count(n) > 1)
            raise InputError(f"wind profile set: profile name {dup!r} appears twice")

    def __len__(self) -> int:
        return len(self.profiles)

    def __iter__(self) -> Iterator[WindProfile]:
        return iter(self.profiles)

    def __getitem__(self, key: int | str) -> WindProfile:
        if isinstance(key, str):
            for p in self.profiles:
                if p.name == key:
                    return p
            raise KeyError(key)
        return self.profiles[key]

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.profiles]

    @property
    def dated(self) -> bool:
        """True when every profile carries its date (``time``)."""
        return bool(self.profiles) and all(p.time is not None for p in self.profiles)

    @property
    def synthetic(self) -> bool:
        """True for a generated (not measured) set."""
        return str(self.attrs.get("synthetic", "false")).lower() == "true"

    def validate(self, target_altitude_m: float | None = None, **kwargs
                 ) -> list[ProfileStatus]:
        """One :class:`ProfileStatus` per profile (keywords as :meth:`WindProfile.validate`)."""
        return [p.validate(target_altitude_m, **kwargs) for p in self.profiles]

    def to_dataset(self):
        """The set as an xarray Dataset ``profile`` x ``altitude`` (common altitudes)."""
        import xarray as xr  # noqa: PLC0415 - heavy, loaded when used
        if not self.profiles:
            raise InputError("wind profile set is empty")
        z = self.profiles[0].altitude_m
        for p in self.profiles:
            if p.error is not None or p.altitude_m.shape != z.shape or not np.array_equal(
                    p.altitude_m, z, equal_nan=True):
                raise InputError(f"wind profile set: profile {p.name!r} is not on the "
                                 f"altitudes of {self.profiles[0].name!r}; NetCDF needs "
                                 "common altitudes")
        g = ("profile", "altitude")

        def var(data, units, standard_name, long_name):
            return xr.Variable(g, np.stack(data), {"units": units, "standard_name":
                                                    standard_name, "long_name": long_name})

        data = {
            "eastward_wind": var([p.eastward_m_s for p in self], "m s-1", "eastward_wind",
                                 "eastward wind"),
            "northward_wind": var([p.northward_m_s for p in self], "m s-1",
                                  "northward_wind", "northward wind"),
            "description": xr.Variable(("profile",), np.array([p.description for p in self],
                                                              dtype=object)),
        }
        if self.dated:
            data["profile_time"] = xr.Variable(("profile",), np.array(
                [p.time for p in self], dtype="datetime64[s]"),
                {"long_name": "date of the profile (UTC)", "standard_name": "time"})
        for key, attr, units in (("air_density", "air_density_kg_m3", "kg m-3"),
                                 ("air_temperature", "air_temperature_k", "K")):
            vals = [getattr(p, attr) for p in self]
            if all(v is not None for v in vals):
                data[key] = var(vals, units, key, key.replace("_", " "))
        ds = xr.Dataset(data, coords={
            "profile": ("profile", np.array(self.names, dtype=object)),
            "altitude": ("altitude", z, {"units": "m", "long_name": "altitude above the winch",
                                         "positive": "up"}),
        })
        ds.attrs.update(cf_attrs("tetherdyn wind profile set", created_by="profiles"))
        ds.attrs.update(netcdf_attrs(self.attrs))
        return ds


def write_profiles(profiles: WindProfileSet, path: str | Path) -> Path:
    """Write the set to NetCDF atomically (readable by :func:`read_profiles_netcdf`)."""
    return write_netcdf(profiles.to_dataset(), path)


def _names(ds, dim: str) -> list[str]:
    if dim in ds.coords:
        vals = ds[dim].values
        if vals.dtype.kind == "M":
            return [str(np.datetime_as_string(v, unit="s")) for v in vals]
        return [str(v) for v in vals]
    return [f"{dim}_{k}" for k in range(ds.sizes[dim])]


def read_profiles_netcdf(path: str | Path) -> WindProfileSet:
    """Read a profile set from NetCDF (``profile`` or ``time`` x ``altitude``)."""
    ds = read_netcdf(path)
    dim = "profile" if "profile" in ds.dims else "time" if "time" in ds.dims else None
    if dim is None or "altitude" not in ds.dims:
        raise InputError(f"wind profiles {path}: need dimensions profile (or time) and "
                         f"altitude, found {', '.join(map(str, ds.dims)) or 'none'}")
    for name in ("eastward_wind", "northward_wind"):
        if name not in ds:
            raise InputError(f"wind profiles {path}: no variable {name!r}")
        units = ds[name].attrs.get("units", "m s-1")
        if units not in ("m s-1", "m/s", "m s**-1"):
            raise InputError(f"wind profiles {path}: {name} is in {units!r}, not m s-1")
    z = ds["altitude"].values.astype(float) if "altitude" in ds.coords else None
    if z is None:
        raise InputError(f"wind profiles {path}: no altitude coordinate")

    def field2(name):
        return ds[name].transpose(dim, "altitude").values.astype(float) if name in ds else None

    u, v = field2("eastward_wind"), field2("northward_wind")
    rho, temp = field2("air_density"), field2("air_temperature")
    desc = ds["description"].values if "description" in ds else None
    when = None
    for key in ("profile_time", dim):
        if key in ds.variables and ds[key].values.dtype.kind == "M":
            when = ds[key].values
            break
    profs = [
        WindProfile(name, z, u[k], v[k], None if rho is None else rho[k],
                    None if temp is None else temp[k],
                    "" if desc is None else str(desc[k]),
                    time=None if when is None or np.isnat(when[k]) else when[k])
        for k, name in enumerate(_names(ds, dim))
    ]
    attrs = {k: v for k, v in ds.attrs.items() if k not in ("history",)}
    attrs["source_file"] = str(path)
    return WindProfileSet(tuple(profs), attrs)


_DATE = re.compile(r"(\d{4})-?(\d{2})-?(\d{2})(?:[T_ ]?(\d{2}))?(?!\d)")


def _stem_date(stem: str) -> np.datetime64 | None:
    """The date a sounding's file name starts with (UTC), or None."""
    m = _DATE.match(stem)
    if m is None:
        return None
    y, mo, d, h = m.groups()
    try:
        return np.datetime64(f"{y}-{mo}-{d}T{h or '00'}:00:00", "s")
    except ValueError:
        return None


def read_soundings(folder: str | Path, *, pattern: str = "*.csv") -> WindProfileSet:
    """Read every CSV sounding ``altitude_m,speed_m_s,direction_deg`` in ``folder``.

    Profiles are named after the files (stem), sorted; a file that cannot be read is kept
    as a profile with its error (reported by validation) rather than stopping the rest.
    A stem starting with a date (``2024-01-15T12``, ``2024-01-15_12``, ``20240115``,
    ``20240115_12``: year, month, day, optional hour, UTC) dates the profile.
    """
    root = Path(folder)
    if not root.is_dir():
        raise InputError(f"soundings {root}: no such folder")
    files = sorted(root.glob(pattern))
    if not files:
        raise InputError(f"soundings {root}: no files matching {pattern!r}")
    profs = []
    for f in files:
        try:
            z, s, d = read_columns(f, ("altitude_m", "speed_m_s", "direction_deg"))
            profs.append(WindProfile.from_speed_direction(f.stem, z, s, d,
                                                          description=f"sounding {f}",
                                                          time=_stem_date(f.stem)))
        except InputError as err:
            empty = np.zeros(0)
            profs.append(WindProfile(f.stem, empty, empty, empty, description=f"sounding {f}",
                                     error=str(err)))
    return WindProfileSet(tuple(profs), {"source": f"soundings in {root}",
                                         "synthetic": "false"})


def synthetic_climatology(percentiles: Sequence[float] | Iterable[float] = (5, 10, 25, 50,
                                                                          75, 90, 95), *,
                          base: RepresentativeProfile | None = None,
                          altitude_m=None, spread: float = 0.35,
                          direction_deg: float = 270.0) -> WindProfileSet:
    """A labelled synthetic climatology: ``base`` scaled by lognormal percentiles.

    Profile ``p`` is ``base`` times ``exp(spread * Phi^-1(p / 100))`` (the median is the
    base), tabulated at ``altitude_m`` (default 0 to 20 km every 250 m) from
    ``direction_deg``. The set carries ``synthetic = "true"`` and each description says
    it is synthetic: these are not measurements.
    """
    base = RepresentativeProfile() if base is None else base
    z = np.arange(0.0, 20000.0 + 1.0, 250.0) if altitude_m is None else np.asarray(
        altitude_m, dtype=float)
    pct = np.asarray(list(percentiles), dtype=float)
    if pct.size == 0 or np.any((pct <= 0) | (pct >= 100)):
        raise InputError("synthetic climatology: percentiles must lie strictly in (0, 100)")
    if not np.isfinite(spread) or spread < 0:
        raise InputError("synthetic climatology: spread must be finite and non-negative")
    u0 = base.speed(z, 0.0)
    profs = []
    for p in pct:
        f = float(np.exp(spread * ndtri(p / 100.0)))
        profs.append(WindProfile.from_speed_direction(
            f"synthetic_p{p:g}", z, f * u0, np.full(z.shape, direction_deg),
            description=(f"synthetic: {p:g}th percentile, {base.describe()} scaled x{f:.4g} "
                         f"(lognormal spread {spread:g}); not measured")))
    return WindProfileSet(tuple(profs), {
        "synthetic": "true",
        "source": f"synthetic climatology from the {base.describe()}",
        "synthetic_spread": spread,
    })
