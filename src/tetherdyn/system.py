"""Dimensional system parameters and the nondimensional groups of the model.

The numerical core works in the nondimensional variables of the paper (eq. 11):

* length  ``l = L / L0``               (scale ``L0``, m)
* time    ``tbar = t * c / L0``        (scale ``L0 / c``, s), ``c = sqrt(F / rhoA)``
* rate    ``vt = v / c``               (scale ``c``, m/s)
* accel.  ``at = a * L0 / c**2``       (scale ``c**2 / L0``, m/s^2)
* deflection ``eta = y / L0``
* energy  ``Ebar = E / (F * L0)``      (scale ``F L0``, J)

with ``F = F_b - m g`` the net lift, ``Ft = F / (rhoA g L0)`` and ``mt = m / (rhoA L0)``.
:class:`System` holds the SI inputs and converts both ways; every conversion lives here
and nowhere else.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

from .errors import InputError, require_positive
from .limits import check_system_ranges

__all__ = ["System", "TABLE1", "table1"]


@dataclass(frozen=True)
class System:
    """A tethered aerostat in SI units.

    Parameters
    ----------
    tether_mass_per_length:
        Tether mass per unit length ``rhoA`` [kg/m].
    aerostat_mass:
        Aerostat mass including payload ``m`` [kg].
    buoyancy:
        Buoyancy force ``F_b`` [N]. Must exceed the aerostat's weight ``m g``.
    radius:
        Aerostat (sphere) radius ``r`` [m].
    gravity:
        Gravitational acceleration ``g`` [m/s^2].
    air_density:
        Air density ``rho_air`` [kg/m^3], constant with altitude.
    reference_length:
        Reference length ``L0`` [m] of the nondimensionalisation (the paper's initial
        tether length). Results in SI units do not depend on it.
    """

    tether_mass_per_length: float
    aerostat_mass: float
    buoyancy: float
    radius: float
    gravity: float = 9.81
    air_density: float = 1.205
    reference_length: float = 1.0

    def __post_init__(self) -> None:
        units = {
            "tether_mass_per_length": "kg/m",
            "aerostat_mass": "kg",
            "buoyancy": "N",
            "radius": "m",
            "gravity": "m/s^2",
            "air_density": "kg/m^3",
            "reference_length": "m",
        }
        for name, unit in units.items():
            object.__setattr__(self, name, require_positive(name, getattr(self, name), unit))
        check_system_ranges({name: getattr(self, name) for name in units})
        weight = self.aerostat_mass * self.gravity
        if self.buoyancy <= weight:
            raise InputError(
                f"buoyancy {self.buoyancy:g} N does not exceed the aerostat's weight "
                f"{weight:g} N: the net lift must be positive"
            )
        if self.buoyancy - weight < 1e-9 * self.buoyancy:
            raise InputError(
                f"net lift {self.buoyancy - weight:.3g} N is within round-off of the "
                f"buoyancy {self.buoyancy:g} N (below 1e-9 of it); raise buoyancy_n"
            )

    # ----------------------------------------------------------------- derived, SI
    @property
    def net_lift(self) -> float:
        """Net lift ``F = F_b - m g`` [N]."""
        return self.buoyancy - self.aerostat_mass * self.gravity

    @property
    def wave_speed(self) -> float:
        """Transverse wave speed ``c = sqrt(F / rhoA)`` of a string at tension F [m/s]."""
        return math.sqrt(self.net_lift / self.tether_mass_per_length)

    @property
    def displaced_air_mass(self) -> float:
        """Mass of air displaced by the sphere ``m_f = rho_air 4/3 pi r^3`` [kg]."""
        return self.air_density * 4.0 / 3.0 * math.pi * self.radius**3

    @property
    def zero_base_tension_length(self) -> float:
        """Length at which the static base tension ``F - rhoA g L`` vanishes [m]."""
        return self.net_lift / (self.tether_mass_per_length * self.gravity)

    # -------------------------------------------------------- nondimensional groups
    @property
    def Ft(self) -> float:
        """Nondimensional net lift ``F / (rhoA g L0)``."""
        return self.net_lift / (self.tether_mass_per_length * self.gravity * self.reference_length)

    @property
    def mt(self) -> float:
        """Nondimensional aerostat mass ``m / (rhoA L0)``."""
        return self.aerostat_mass / (self.tether_mass_per_length * self.reference_length)

    @property
    def mft(self) -> float:
        """Nondimensional displaced-air mass ``m_f / (rhoA L0)``."""
        return self.displaced_air_mass / (self.tether_mass_per_length * self.reference_length)

    # ----------------------------------------------------------------------- scales
    @property
    def length_scale(self) -> float:
        """``L0`` [m]."""
        return self.reference_length

    @property
    def time_scale(self) -> float:
        """``L0 / c`` [s]: one unit of nondimensional time in seconds."""
        return self.reference_length / self.wave_speed

    @property
    def velocity_scale(self) -> float:
        """``c`` [m/s]."""
        return self.wave_speed

    @property
    def acceleration_scale(self) -> float:
        """``c**2 / L0`` [m/s^2]."""
        return self.wave_speed**2 / self.reference_length

    @property
    def force_scale(self) -> float:
        """``F`` [N]: the nondimensional tension ``T`` times ``F`` is tension per ``l``."""
        return self.net_lift

    @property
    def energy_scale(self) -> float:
        """``F L0`` [J]."""
        return self.net_lift * self.reference_length

    # ------------------------------------------------------------------ conversions
    def time_to_nondim(self, t_s):
        """Seconds -> nondimensional time ``tbar`` (arrays welcome)."""
        return t_s / self.time_scale

    def time_to_si(self, tbar):
        """Nondimensional time -> seconds."""
        return tbar * self.time_scale

    def length_to_nondim(self, length_m):
        """Metres -> nondimensional length (also deflection ``eta``)."""
        return length_m / self.length_scale

    def length_to_si(self, l):
        """Nondimensional length (or deflection) -> metres."""
        return l * self.length_scale

    def rate_to_nondim(self, v_m_s):
        """Deployment rate [m/s] -> ``vt``."""
        return v_m_s / self.velocity_scale

    def rate_to_si(self, vt):
        """``vt`` -> deployment rate [m/s]."""
        return vt * self.velocity_scale

    def acceleration_to_nondim(self, a_m_s2):
        """Deployment acceleration [m/s^2] -> ``at``."""
        return a_m_s2 / self.acceleration_scale

    def acceleration_to_si(self, at):
        """``at`` -> deployment acceleration [m/s^2]."""
        return at * self.acceleration_scale

    def energy_to_si(self, ebar):
        """Nondimensional energy -> joules."""
        return ebar * self.energy_scale

    def force_to_nondim(self, force_n):
        """A force [N] on the aerostat -> nondimensional force (divided by ``F``)."""
        return force_n / self.force_scale

    def damping_to_nondim(self, c_n_s_per_m):
        """Lateral damping coefficient on the aerostat [N s/m] -> nondimensional."""
        return c_n_s_per_m * self.reference_length / (self.net_lift * self.time_scale)

    def mass_to_nondim(self, mass_kg):
        """A mass [kg] (e.g. added air mass) -> nondimensional (divided by ``rhoA L0``)."""
        return mass_kg / (self.tether_mass_per_length * self.reference_length)

    def frequency_to_si(self, omega_bar):
        """Nondimensional angular frequency (or eigenvalue) -> rad/s."""
        return omega_bar / self.time_scale

    def frequency_to_nondim(self, omega_rad_s):
        """Angular frequency [rad/s] -> nondimensional."""
        return omega_rad_s * self.time_scale

    # ------------------------------------------------------------------------ misc
    def with_reference_length(self, reference_length: float) -> System:
        """The same physical system with another ``L0`` [m]."""
        return replace(self, reference_length=reference_length)

    def with_buoyancy(self, buoyancy: float) -> System:
        """The same system with another buoyancy [N]."""
        return replace(self, buoyancy=buoyancy)

    def as_attrs(self) -> dict[str, float]:
        """Inputs and derived groups as a flat dict (for result attributes)."""
        d = {f"{k}": v for k, v in asdict(self).items()}
        d.update(net_lift=self.net_lift, Ft=self.Ft, mt=self.mt, mft=self.mft,
                 wave_speed=self.wave_speed, time_scale=self.time_scale)
        return d


def table1(reference_length: float = 1.0) -> System:
    """The paper's Table 1 aerostat: rhoA 3.75 kg/m, m 15 000 kg, F_b 500 kN, r 30 m."""
    return System(
        tether_mass_per_length=3.75,
        aerostat_mass=15000.0,
        buoyancy=500e3,
        radius=30.0,
        gravity=9.81,
        air_density=1.205,
        reference_length=reference_length,
    )


TABLE1 = table1()
