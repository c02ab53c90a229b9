"""Scenario files: validated TOML descriptions of a run.

A scenario is a TOML file of *sections* (``[system]``, ``[deployment]``, ``[mesh]``,
``[integrator]``, ``[initial]``, ``[events]``, ``[output]``, and the sections of the
analyses: ``[rom]``, ``[stability]``, ``[sweep]``, ``[wind]``). Each section is a list
of :class:`Field` s, every field with a type, a unit, a default, its allowed values and
a one-line meaning; one schema drives the validation, the defaults and the Markdown
reference (:func:`schema_markdown`).

Dimensional keys carry their unit in the name (``rate_m_s``, ``duration_s``); the
paper's nondimensional alternatives end in ``_nondim`` (``rate_nondim`` is ``vt``). Of
each such pair at most one may be given.

Every section is defined in this module, at the bottom (the numerics modules know
nothing of scenarios); :func:`register_section` adds one more::

    GIZMO = register_section(Section(
        "gizmo", "A gadget on the aerostat.",
        fields=(Field("speed_m_s", "float", "m/s", 0.0, "steady wind speed"),),
    ))

and code builds its objects from ``scenario["gizmo"]`` (a read-only mapping of validated
values with defaults filled in). A section describing loads on the aerostat sets
``tip_load=`` so that :func:`run_scenario` (and ``tetherdyn simulate``) applies them; one
whose effect needs more than a tip load names the function that runs it in ``run_by=``
(``[wind]``: :func:`forced_response`). The functions that build and run the analyses'
sections (:func:`forced_response`, :func:`wind_from_scenario`,
:func:`comparison_from_scenario`) live here too.

Errors (unknown section or key, with the closest valid name; wrong type or unit; a
missing required key; both keys of a pair; malformed TOML with file and line) are
raised as :class:`~tetherdyn.errors.ScenarioError` with a one-line message.
"""

from __future__ import annotations

import difflib
import math
import reprlib
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from . import deployment as _dep
from . import initial as _init
from . import limits as _limits
from .aerodynamics import ConstantDrag, MorrisonDrag
from .atmosphere import AtmosphereModel, ConstantAtmosphere, StandardAtmosphere
from .errors import InputError, ScenarioError
from .fem import Discretization, discretize, graded_mesh, uniform_mesh
from .integrate import STEPPERS, Solution, simulate
from .lift import (
    GASES,
    ConstantVolumeLift,
    FixedLift,
    LiftModel,
    PressureHeightLift,
    VentedLift,
    sphere_volume,
)
from .model import Tether, TipLoad
from .qep import METHODS as _EIGEN_METHODS
from .results import netcdf_attrs, to_dataset
from .rom import MODELS as ROM_MODELS
from .rom import Comparison, compare_with_fe
from .statics import StaticsProblem
from .system import System, table1
from .tables import check_abscissa, read_columns, read_text
from .tethermodel import Aerostat, HorizontalWind, TetherLine
from .wind import INTERPOLATIONS as WIND_INTERPOLATIONS
from .wind import MODELS as WIND_MODELS
from .wind import (
    AeroModel,
    Inclination,
    RepresentativeProfile,
    SumWind,
    TableProfile,
    UniformGust,
    UniformWind,
    WindField,
    default_table,
    monitor_inclination,
    tip_load,
)

if TYPE_CHECKING:
    from .sweep import SweepResult

__all__ = [
    "Field",
    "Section",
    "Scenario",
    "register_section",
    "sections",
    "section",
    "load_scenario",
    "find_scenario",
    "packaged_scenarios",
    "scenario_from_dict",
    "schema_markdown",
    "run_scenario",
    "deployment_limits_from_scenario",
    "sweep_from_scenario",
    "ForcedResponse",
    "forced_response",
    "wind_from_scenario",
    "gust_amplitude",
    "comparison_from_scenario",
    "ROM",
    "STABILITY",
    "SWEEP",
    "WIND",
    "ATMOSPHERE",
    "TETHER",
    "LIFT",
    "ENVELOPE",
    "envelope_lengths",
    "ENSEMBLE",
    "ensemble_lengths",
    "ensemble_inputs",
    "ensemble_profiles_path",
    "MODEL",
]

FIELD_TYPES = ("float", "int", "bool", "str", "path", "list[float]", "false")
"""Value types a field may declare; ``"float|false"`` means a number or ``false``."""

_TYPE_WORDS = {
    "float": "a number",
    "int": "an integer",
    "bool": "true or false",
    "str": "a string",
    "path": "a file path (string)",
    "list[float]": "a list of numbers",
    "false": "false",
}


# ------------------------------------------------------------------------ the schema
@dataclass(frozen=True)
class Field:
    """One key of a scenario section.

    Attributes
    ----------
    name:
        Key name; dimensional keys end with their unit (``rate_m_s``).
    type:
        One of :data:`FIELD_TYPES`, or alternatives joined by ``|`` (``"float|false"``).
        ``path`` values are resolved against the scenario file's folder.
    unit:
        SI unit of the value (``"m/s"``), ``"1"`` for nondimensional numbers, ``""``
        for words, flags and paths.
    default:
        Value used when the key is absent (``None``: no value; the key is optional
        or required through :attr:`Section.requires`).
    meaning:
        One line saying what the key is.
    choices:
        Allowed values (for words), empty for any.
    kinds:
        Values of the section's discriminator (e.g. ``deployment.kind``) for which the
        key applies; empty for all. Giving a key that does not apply is an error.
    positive:
        Numbers must be > 0.
    """

    name: str
    type: str
    unit: str = ""
    default: Any = None
    meaning: str = ""
    choices: tuple = ()
    kinds: tuple[str, ...] = ()
    positive: bool = False

    def __post_init__(self) -> None:
        for t in self.type.split("|"):
            if t not in FIELD_TYPES:
                raise ValueError(f"field {self.name}: unknown type {t!r}")

    def describe_type(self) -> str:
        """The expected type in words, with the unit."""
        words = " or ".join(_TYPE_WORDS[t] for t in self.type.split("|"))
        if self.unit and self.unit != "1":
            words += f" [{self.unit}]"
        elif self.unit == "1":
            words += " (nondimensional)"
        return words


@dataclass(frozen=True)
class Section:
    """A scenario section: its name, meaning, fields and cross-field rules.

    Attributes
    ----------
    name, meaning, fields:
        Section name (``[name]`` in TOML), one line about it, its :class:`Field` s.
    required:
        The section must be present in every scenario.
    discriminator:
        Name of the field that selects a variant (``"kind"``), if any.
    alternatives:
        Groups of keys of which at most one may be given (an SI key and its
        nondimensional twin).
    requires:
        For each discriminator value (``"*"``: always), groups of keys of which exactly
        one must be given.
    check:
        Optional function of the validated values (a dict) raising
        :class:`ScenarioError` for any further inconsistency.
    tip_load:
        Optional ``tip_load(scenario, deployment) -> TipLoad`` building the loads on
        the aerostat that this section describes (e.g. wind); :func:`run_scenario`
        applies it when the section is present in the scenario.
    run_by:
        The function that runs a scenario with this section, when the
        section's effect needs more than a tip load (the wind also sets the initial
        state): ``run_by(scenario, *, callback=None)`` returning a result with
        ``.to_dataset()``. :func:`run_scenario` refuses such a section rather than
        ignore it; ``tetherdyn simulate`` hands the scenario to this function.
    """

    name: str
    meaning: str
    fields: tuple[Field, ...]
    required: bool = False
    discriminator: str | None = None
    alternatives: tuple[tuple[str, ...], ...] = ()
    requires: Mapping[str, tuple[tuple[str, ...], ...]] = field(default_factory=dict)
    check: Callable[[dict], None] | None = None
    tip_load: Callable[[Scenario, _dep.Deployment], Any] | None = None
    run_by: Callable[..., Any] | None = None

    def __post_init__(self) -> None:
        names = [f.name for f in self.fields]
        if len(set(names)) != len(names):
            raise ValueError(f"section {self.name}: duplicate field names")
        known = set(names)
        groups = list(self.alternatives) + [g for gs in self.requires.values() for g in gs]
        for g in groups:
            for n in g:
                if n not in known:
                    raise ValueError(f"section {self.name}: rule names unknown key {n!r}")
        if self.discriminator is not None and self.discriminator not in known:
            raise ValueError(f"section {self.name}: no discriminator field {self.discriminator}")
        object.__setattr__(self, "requires", MappingProxyType(dict(self.requires)))

    def lookup(self, name: str) -> Field:
        """The field called ``name`` (:class:`ScenarioError` with a suggestion if none)."""
        for f in self.fields:
            if f.name == name:
                return f
        names = [f.name for f in self.fields]
        home = _home_of(name, self.name)
        if home is not None and str(name).lower() not in {n.lower() for n in names}:
            right = next(f.name for f in _SECTIONS[home].fields
                         if f.name.lower() == str(name).lower())
            raise ScenarioError(f"[{self.name}]: {right} belongs to [{home}], not "
                                f"[{self.name}]")
        raise ScenarioError(f"[{self.name}]: unknown key {_short(name)}"
                            + _suggest(name, names))

    def defaults(self) -> dict[str, Any]:
        """Every key with its default value."""
        return {f.name: f.default for f in self.fields}


_SECTIONS: dict[str, Section] = {}


def register_section(section: Section) -> Section:
    """Add ``section`` to the scenario schema and return it.

    Registering the same object twice is harmless; another section under a name already
    taken is a programming error (``ValueError``).
    """
    if not isinstance(section, Section):
        raise TypeError("register_section expects a Section")
    old = _SECTIONS.get(section.name)
    if old is not None and old != section:
        raise ValueError(f"scenario section [{section.name}] is already registered")
    _SECTIONS[section.name] = section
    return section


def sections() -> tuple[Section, ...]:
    """Every registered section, in registration order."""
    return tuple(_SECTIONS.values())


def section(name: str) -> Section:
    """The registered section called ``name``."""
    try:
        return _SECTIONS[name]
    except KeyError:
        raise ScenarioError(f"unknown section [{name}]" + _suggest(name, list(_SECTIONS))) from None


def _suggest(name: str, candidates: list[str], *, valid: bool = True) -> str:
    """``"; did you mean 'x'?"`` (case-insensitive), else the valid names (shortened;
    nothing if not ``valid``)."""
    name = str(name)
    lower = {str(c).lower(): str(c) for c in candidates}
    if name.lower() in lower:
        return f"; did you mean {lower[name.lower()]!r}?"
    close = difflib.get_close_matches(name.lower(), list(lower), n=1, cutoff=0.5)
    if close:
        return f"; did you mean {lower[close[0]]!r}?"
    if not valid or not candidates:
        return ""
    names = ", ".join(map(str, candidates))
    if len(names) > 80:
        names = names[:77].rsplit(",", 1)[0] + ", ..."
    return f"; valid: {names}"


def _home_of(key: str, here: str) -> str | None:
    """The section (other than ``here``) that has a key called ``key`` (any case)."""
    for sec in _SECTIONS.values():
        if sec.name != here and any(f.name.lower() == str(key).lower() for f in sec.fields):
            return sec.name
    return None


# ------------------------------------------------------------------------ validation
_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxdict, _REPR.maxstring, _REPR.maxother = 2, 4, 3, 40, 40


def _short(value: Any) -> str:
    """A repr of at most about 60 characters, safe for deeply nested values."""
    try:
        return _REPR.repr(value)
    except RecursionError:
        return f"<nested {type(value).__name__}>"


def _convert(value: Any, f: Field, where: str, folder: Path) -> Any:
    """Check ``value`` against the field's type; return it normalised."""
    for t in f.type.split("|"):
        if t == "false" and value is False:
            return False
        if t == "bool" and isinstance(value, bool):
            return value
        if isinstance(value, bool):
            continue
        if t == "float" and isinstance(value, int | float):
            x = float(value)
            if not math.isfinite(x):
                raise ScenarioError(f"{where} must be finite, got {_short(value)}")
            if f.positive and x <= 0:
                raise ScenarioError(f"{where} must be positive, got {x:g}"
                                    + (f" {f.unit}" if f.unit not in ("", "1") else ""))
            return x
        if t == "int" and isinstance(value, int):
            if f.positive and value <= 0:
                raise ScenarioError(f"{where} must be a positive integer, got {value}")
            return int(value)
        if t == "str" and isinstance(value, str):
            if f.choices and value not in f.choices:
                raise ScenarioError(
                    f"{where} = {_short(value)} is not allowed; choose from "
                    f"{', '.join(map(str, f.choices))}"
                    + _suggest(value, list(f.choices), valid=False)
                )
            return value
        if t == "path" and isinstance(value, str) and value:
            p = Path(value).expanduser()
            return p if p.is_absolute() else (folder / p)
        if t == "list[float]" and isinstance(value, list) and all(
            isinstance(x, int | float) and not isinstance(x, bool) for x in value
        ):
            return tuple(float(x) for x in value)
    got = type(value).__name__
    raise ScenarioError(f"{where} expects {f.describe_type()}, got {_short(value)} ({got})")


def _defaults(sec: Section, folder: Path) -> dict[str, Any]:
    """The section's defaults, with default paths resolved against ``folder``."""
    vals = sec.defaults()
    for f in sec.fields:
        if "path" in f.type.split("|") and isinstance(f.default, str):
            vals[f.name] = _convert(f.default, f, f"{sec.name}.{f.name}", folder)
    return vals


def _validate_section(sec: Section, raw: Mapping[str, Any], folder: Path) -> dict[str, Any]:
    if not isinstance(raw, Mapping):
        raise ScenarioError(f"[{sec.name}] must be a table of keys, got {_short(raw)}")
    values = _defaults(sec, folder)
    for key, value in raw.items():
        f = sec.lookup(key)
        values[key] = _convert(value, f, f"{sec.name}.{key}", folder)
    given = set(raw)
    kind = values.get(sec.discriminator) if sec.discriminator else None
    if sec.discriminator and kind is None:
        raise ScenarioError(f"[{sec.name}]: missing {sec.discriminator} (one of "
                            f"{', '.join(map(str, sec.lookup(sec.discriminator).choices))})")
    if sec.discriminator:
        for key in given:
            f = sec.lookup(key)
            if f.kinds and kind not in f.kinds:
                raise ScenarioError(
                    f"{sec.name}.{key} does not apply to {sec.discriminator} = {kind!r} "
                    f"(only to {', '.join(f.kinds)})"
                )
    for group in sec.alternatives:
        both = [k for k in group if k in given]
        if len(both) > 1:
            raise ScenarioError(
                f"[{sec.name}]: give only one of {' or '.join(group)} (got {', '.join(both)})"
            )
        if both:  # the chosen key replaces its alternatives' defaults
            for k in group:
                if k != both[0]:
                    values[k] = None
    for scope in ("*", kind):
        for group in sec.requires.get(scope, ()) if scope is not None else ():
            have = [k for k in group if k in given]
            ctx = "" if scope == "*" else f" for {sec.discriminator} = {kind!r}"
            if not have:
                raise ScenarioError(
                    f"[{sec.name}]: missing {' or '.join(group)}{ctx}"
                )
            if len(have) > 1:
                raise ScenarioError(
                    f"[{sec.name}]: give exactly one of {', '.join(group)}{ctx} "
                    f"(got {', '.join(have)})"
                )
    if sec.check is not None:
        sec.check(values)
    return values


# --------------------------------------------------------------------- the scenario
@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated scenario: read-only values per section plus builders.

    ``scenario["deployment"]["rate_m_s"]`` is a validated value (defaults filled in,
    ``None`` when an optional key is absent, paths absolute). ``"wind" in scenario``
    says whether the section was written in the file. Build objects with
    :meth:`build_system`, :meth:`build_deployment`, :meth:`build_discretization`,
    :meth:`build_initial_state` and :meth:`integrator_options`.
    """

    values: Mapping[str, Mapping[str, Any]]
    given: Mapping[str, frozenset[str]]
    raw: Mapping[str, Any]
    source: str = "<dict>"
    folder: Path = Path(".")

    @property
    def text(self) -> str | None:
        """The text of the file the scenario was read from, kept in the datasets made
        from it (None when it was not read from a file, or the file is gone)."""
        path = Path(str(self.source))
        try:
            return path.read_text(encoding="utf-8") if path.is_file() else None
        except OSError:
            return None

    def __getitem__(self, name: str) -> Mapping[str, Any]:
        if name not in self.values:  # registered after this scenario was read
            return MappingProxyType(_defaults(section(name), self.folder))
        return self.values[name]

    def __contains__(self, name: object) -> bool:
        return name in self.given

    def updated(self, changes: Mapping[str, Mapping[str, Any]]) -> Scenario:
        """A new scenario with some keys replaced (``{"mesh": {"elements": 10}}``).

        A value ``None`` removes the key (e.g. to switch from ``output_interval_s`` to
        ``output_points``). The result is validated like a file; paths in ``changes``
        are resolved against the original scenario's folder.
        """
        raw = {k: dict(v) if isinstance(v, Mapping) else v for k, v in self.raw.items()}
        for name, keys in changes.items():
            if not isinstance(keys, Mapping):
                raise ScenarioError(f"changes to [{name}] must be a mapping of keys")
            sec = raw.setdefault(name, {})
            for key, value in keys.items():
                if value is None:
                    sec.pop(key, None)
                else:
                    sec[key] = value
        return scenario_from_dict(raw, folder=self.folder, source=self.source)

    def unused_sections(self, used) -> list[str]:
        """Sections written in the scenario that a command using the sections ``used``
        (names) ignores, in the file's order: for the command to report."""
        keep = {str(u).strip("[]") for u in used}
        return [name for name in self.raw if name in self.given and name not in keep]

    @property
    def lumped_mass(self) -> bool:
        """Whether the run lumps the string mass: ``[mesh] lumped_mass`` if given, else
        the integrator's rule (lumped for the explicit ``central`` scheme only). Analyses
        of the scenario (eigenvalues, critical times) use the same matrices as its run."""
        given = self["mesh"]["lumped_mass"]
        return self["integrator"]["method"] == "central" if given is None else bool(given)

    # ---------------------------------------------------------------- builders
    def build_system(self) -> System:
        """The :class:`~tetherdyn.system.System` of ``[system]``."""
        try:
            return _system_from_values(self["system"])
        except InputError as exc:
            raise ScenarioError(f"{self.source}: [system]: {exc}") from None

    def build_deployment(self, system: System | None = None) -> _dep.Deployment:
        """The :class:`~tetherdyn.deployment.Deployment` of ``[deployment]``."""
        s = system if system is not None else self.build_system()
        v = self["deployment"]

        def pick(si: str, nondim: str | None, to_si: Callable[[float], float] | None):
            if v.get(si) is not None:
                return v[si]
            if nondim is not None and v.get(nondim) is not None:
                return float(to_si(v[nondim]))
            return None

        rate = pick("rate_m_s", "rate_nondim", s.rate_to_si)
        acc = pick("acceleration_m_s2", "acceleration_nondim", s.acceleration_to_si)
        duration = pick("duration_s", "duration_nondim", s.time_to_si)
        initial = pick("initial_length_m", "initial_length_nondim", s.length_to_si)
        target = pick("target_length_m", "target_length_nondim", s.length_to_si)
        kind = v["kind"]
        try:
            if kind == "constant_rate":
                if duration is None:
                    start = initial if initial is not None else s.reference_length
                    if rate == 0 or (target - start) / rate <= 0:
                        raise InputError(
                            f"target length {target:g} m cannot be reached from {start:g} m "
                            f"at {rate:g} m/s"
                        )
                    duration = (target - start) / rate
                return _dep.constant_rate(s, rate, duration, initial_length_m=initial)
            if kind == "constant_acceleration":
                v0 = pick("initial_rate_m_s", "initial_rate_nondim", s.rate_to_si) or 0.0
                return _dep.constant_acceleration(s, acc, duration, initial_length_m=initial,
                                                  initial_rate_m_s=v0)
            if kind == "start_cruise_stop":
                return _dep.start_cruise_stop(
                    s, rate,
                    pick("ramp_time_s", "ramp_time_nondim", s.time_to_si),
                    target_length_m=target,
                    cruise_until_s=pick("cruise_until_s", "cruise_until_nondim", s.time_to_si),
                    initial_length_m=initial,
                    hold_time_s=pick("hold_time_s", "hold_time_nondim", s.time_to_si) or 0.0,
                )
            if kind == "hold":
                return _dep.hold(s, duration, length_m=initial)
            if kind == "table":
                return _dep.from_table(s, v["table"])
        except InputError as exc:
            raise ScenarioError(f"{self.source}: [deployment]: {exc}") from None
        raise ScenarioError(f"{self.source}: [deployment]: unknown kind {kind!r}")

    def build_discretization(self) -> Discretization:
        """The :class:`~tetherdyn.fem.Discretization` of ``[mesh]``."""
        v = self["mesh"]
        n, ratio = v["elements"], v["grading"]
        try:
            mesh = uniform_mesh(n) if ratio == 1.0 else graded_mesh(n, ratio)
        except InputError as exc:
            msg = str(exc).removeprefix("mesh: ").removeprefix("graded_mesh: ")
            raise ScenarioError(f"{self.source}: [mesh]: {msg}") from None
        return discretize(mesh)

    def build(self, *, load: TipLoad | None = None) -> Tether:
        """The :class:`~tetherdyn.model.Tether` the scenario describes: system, deployment,
        mesh, mass lumping (:attr:`lumped_mass`) and the tip load of the sections that
        define one (:attr:`Section.tip_load`, e.g. ``[wind]``), unless ``load`` is given.
        """
        system = self.build_system()
        dep = self.build_deployment(system)
        disc = self.build_discretization()
        if load is None:
            builders = [(sec.name, sec.tip_load) for sec in sections()
                        if sec.tip_load is not None and sec.name in self]
            if len(builders) > 1:
                names = ", ".join(f"[{n}]" for n, _ in builders)
                raise ScenarioError(f"{self.source}: {names} each define the tip load; "
                                    "give only one")
            load = builders[0][1](self, dep) if builders else TipLoad()
        try:
            return Tether(dep, disc, lumped_mass=self.lumped_mass, load=load)
        except InputError as exc:
            raise ScenarioError(f"{self.source}: {exc}") from None

    # ------------------------------------------------------ the nonlinear statics
    def build_atmosphere(self, system: System | None = None) -> AtmosphereModel:
        """The atmosphere of ``[atmosphere]`` (constant: ``[system] air_density_kg_m3``
        unless ``density_kg_m3`` is given; isa: the standard atmosphere)."""
        v = self["atmosphere"]
        if v["model"] == "isa":
            return StandardAtmosphere()
        s = system if system is not None else self.build_system()
        rho = v["density_kg_m3"] if v["density_kg_m3"] is not None else s.air_density
        try:
            return ConstantAtmosphere(rho, v["temperature_k"], v["pressure_pa"],
                                      v["viscosity_pa_s"])
        except InputError as exc:
            raise ScenarioError(f"{self.source}: [atmosphere]: {exc}") from None

    def build_lift(self, system: System | None = None,
                   atmosphere: AtmosphereModel | None = None) -> LiftModel:
        """The lift model of ``[lift]`` (``fixed``: ``[system] buoyancy_n``)."""
        s = system if system is not None else self.build_system()
        v = self["lift"]
        model = v["model"]
        try:
            if model == "fixed":
                return FixedLift(s.buoyancy)
            vol = v["volume_m3"] if v["volume_m3"] is not None else sphere_volume(s.radius)
            if model == "constant_volume":
                if v["gas_mass_kg"] is not None:
                    return ConstantVolumeLift(vol, v["gas_mass_kg"])
                atm = atmosphere if atmosphere is not None else self.build_atmosphere(s)
                return ConstantVolumeLift.filled_at(vol, v["fill_altitude_m"], atm, v["gas"])
            if model == "vented":
                return VentedLift(vol, v["gas"])
            if model == "pressure_height":
                return PressureHeightLift(vol, v["pressure_height_m"], v["gas"])
        except InputError as exc:
            raise ScenarioError(f"{self.source}: [lift]: {exc}") from None
        raise ScenarioError(f"{self.source}: [lift]: unknown model {model!r}")

    def build_statics_wind(self, speed_m_s: float | None = None) -> HorizontalWind | None:
        """The steady wind of the statics: ``[wind]``'s profile (gusts left out) from
        ``[wind] direction_deg``, or a uniform ``speed_m_s`` [m/s] from that direction
        instead; None without wind."""
        v = self["wind"]
        try:
            if speed_m_s is not None:
                if speed_m_s < 0:
                    raise InputError(f"wind speed must be non-negative, got {speed_m_s:g} m/s")
                return HorizontalWind.uniform(speed_m_s, v["direction_deg"])
            steady = _steady_profile(v)
            return None if steady is None else HorizontalWind(steady, v["direction_deg"])
        except InputError as exc:
            raise ScenarioError(f"{self.source}: [wind]: {exc}") from None

    def build_statics(self, *, wind_speed_m_s: float | None = None,
                      system: System | None = None) -> StaticsProblem:
        """The :class:`~tetherdyn.statics.StaticsProblem` the scenario describes.

        ``[system]`` gives the tether's mass per length, the aerostat's mass (hull and
        payload; with the ``fixed`` lift the gas too) and radius, and gravity;
        ``[atmosphere]``, ``[lift]`` and ``[tether]`` the rest; ``[wind]`` the steady
        profile and direction, the sphere's drag (``drag_coefficient`` or
        ``drag_correlation = "morrison"``) and ``added_mass_coefficient``.
        ``wind_speed_m_s`` replaces the profile by a uniform wind of that speed;
        ``system`` is ``[system]``'s, if already built.
        """
        s = system if system is not None else self.build_system()
        atm = self.build_atmosphere(s)
        lift = self.build_lift(s, atm)
        wind = self.build_statics_wind(wind_speed_m_s)
        t, w = self["tether"], self["wind"]
        ea = t["axial_stiffness_n"] if t["axial_stiffness_n"] is not None else math.inf
        try:
            tether = TetherLine(s.tether_mass_per_length, ea, t["diameter_m"],
                                t["normal_drag_coefficient"], t["tangential_drag_coefficient"],
                                t["working_load_n"], t["breaking_strength_n"])
        except InputError as exc:
            raise ScenarioError(f"{self.source}: [tether]: {exc}") from None
        drag = (MorrisonDrag() if w["drag_correlation"] == "morrison"
                else ConstantDrag(w["drag_coefficient"]))
        try:
            aerostat = Aerostat(s.aerostat_mass, s.radius, lift, drag,
                                w["added_mass_coefficient"])
            return StaticsProblem(tether, aerostat, wind, atm, s.gravity)
        except InputError as exc:
            raise ScenarioError(f"{self.source}: {exc}") from None

    def build_nonlinear(self):
        """The :class:`~tetherdyn.nonlinear.NonlinearTether` the scenario describes: the
        statics problem (:meth:`build_statics`), the deployment, the ``[mesh]`` (its
        mass lumping, :attr:`lumped_mass`), ``[model] internal_damping_n_s`` and the
        ground contact (``ground_stiffness_n_m2``, ``ground_damping_n_s_m2``).

        The wind is ``[wind]``'s steady profile; a gust is refused (the statics wind
        has none).
        """
        from .nonlinear import NonlinearTether  # noqa: PLC0415 - only the nonlinear runs

        w = self["wind"]
        gusts = [k for k in ("gust_amplitude_m_s", "gust_amplitude_nondim")
                 if w[k] is not None]
        if gusts:
            raise ScenarioError(f"{self.source}: wind.{gusts[0]}: the nonlinear model "
                                "([model] kind = \"nonlinear\") takes the steady [wind] "
                                "profile only; remove the gust")
        system = self.build_system()
        problem = self.build_statics(system=system)
        dep = self.build_deployment(system)
        disc = self.build_discretization()
        try:
            m = self["model"]
            return NonlinearTether(problem, dep, disc, lumped_mass=self.lumped_mass,
                                   internal_damping_n_s=m["internal_damping_n_s"],
                                   ground_stiffness_n_m2=m["ground_stiffness_n_m2"],
                                   ground_damping_n_s_m2=m["ground_damping_n_s_m2"])
        except InputError as exc:
            raise ScenarioError(f"{self.source}: {exc}") from None

    def final_length_m(self) -> float:
        """Tether length [m] at the end of ``[deployment]``."""
        dep = self.build_deployment()
        return float(np.asarray(dep.state_si(dep.horizon_s[1])[0]).ravel()[0])

    def build_initial_state(self, tether: Tether) -> tuple[np.ndarray, np.ndarray]:
        """Initial deflection [m] and velocity [m/s] of ``[initial]`` for ``tether``
        (built by :mod:`tetherdyn.initial`; the tether's added mass shapes a mode)."""
        v = self["initial"]
        s = tether.system
        kind = v["kind"]
        try:
            if kind == "rest":
                return _init.rest(tether)
            if kind == "mode":
                amp = (s.length_to_si(v["tip_amplitude_nondim"])
                       if v["tip_amplitude_nondim"] is not None else v["tip_amplitude_m"])
                return _init.mode(tether, mode=v["mode"], tip_amplitude_m=amp)
            if kind == "static":
                force = (v["tip_force_nondim"] * s.force_scale
                         if v["tip_force_nondim"] is not None else v["tip_force_n"])
                return _init.static_shape(tether, force)
            if kind == "file":
                return _init.from_arrays(tether, _deflection_from_table(v["file"], tether.disc))
        except InputError as exc:
            raise ScenarioError(f"{self.source}: [initial]: {exc}") from None
        raise ScenarioError(f"{self.source}: [initial]: unknown kind {kind!r}")

    def nonlinear_integrator_options(self, model) -> dict[str, Any]:
        """Keyword arguments of :func:`~tetherdyn.nlintegrate.simulate_nonlinear` for
        ``model`` (a :class:`~tetherdyn.nonlinear.NonlinearTether`) from ``[model]``,
        ``[integrator]`` (span, output times, step limits) and ``[events]``
        (``length_floor_m``; the slope limit is the linear model's)."""
        m, v = self["model"], self["integrator"]
        lin = self.integrator_options(model.deployment)
        opts = {"t_span_s": lin["t_span_s"], "t_eval_s": lin["t_eval_s"],
                "rtol": m["rtol"], "atol": m["atol_m"], "rho_infinity": m["rho_infinity"],
                "length_floor_m": lin["length_floor_m"]}
        if v["step_s"] is not None:
            opts["step_s"] = v["step_s"]
        if v["max_step_s"] is not None:
            opts["max_step_s"] = v["max_step_s"]
        return opts

    def integrator_options(self, deployment: _dep.Deployment) -> dict[str, Any]:
        """Keyword arguments for :func:`tetherdyn.integrate.simulate` from ``[integrator]``
        and ``[events]`` (``t_span_s``, ``t_eval_s``, tolerances, steps, events; SI)."""
        s = deployment.system
        v = self["integrator"]
        ev = self["events"]
        t0, t1 = deployment.horizon_nondim
        if v["t_end_s"] is not None or v["t_end_nondim"] is not None:
            t_end = (v["t_end_nondim"] if v["t_end_nondim"] is not None
                     else t0 + s.time_to_nondim(v["t_end_s"]))
            if not t0 < t_end <= t1 * (1 + 1e-12):
                raise ScenarioError(
                    f"{self.source}: integrator.t_end_s = {s.time_to_si(t_end):g} s is outside "
                    f"the deployment (0, {s.time_to_si(t1 - t0):g}] s"
                )
            t1 = min(t_end, t1)
        rows = (v["output_points"] if v["output_interval_s"] is None
                else (t1 - t0) / s.time_to_nondim(v["output_interval_s"]) + 2)
        option = ("lower integrator.output_points" if v["output_interval_s"] is None
                  else "raise integrator.output_interval_s")
        try:
            _limits.check_budget(
                f"{self.source}: simulate", memory=32.0 * rows * self["mesh"]["elements"],
                detail=f"{rows:.3g} output rows x {self['mesh']['elements']} nodes x 32 bytes",
                option=option)
        except InputError as exc:
            raise ScenarioError(str(exc)) from None
        floor = ev["length_floor_m"]
        start_m = float(s.length_to_si(deployment.length_nondim(t0)))
        if floor not in (None, False) and floor > start_m * (1 + 1e-12):
            raise ScenarioError(f"{self.source}: events.length_floor_m = {floor:g} m is above "
                                f"the length at the start, {start_m:.6g} m; lower it or set "
                                "events.length_floor_m = false")
        if v["output_interval_s"] is not None:
            dt_out = s.time_to_nondim(v["output_interval_s"])
            t_eval = np.arange(t0, t1, dt_out)
            t_eval = np.append(t_eval, t1) if t1 - t_eval[-1] > 1e-9 * dt_out else t_eval
        else:
            t_eval = np.linspace(t0, t1, v["output_points"])
        opts: dict[str, Any] = {
            "t_span_s": (float(s.time_to_si(t0)), float(s.time_to_si(t1))),
            "t_eval_s": s.time_to_si(t_eval),
            "rtol": v["rtol"],
            "atol": v["atol"],
            "slope_limit_rad": (ev["slope_limit_rad"] if ev["slope_limit_rad"] is not False
                                else None),
            "length_floor_m": (ev["length_floor_m"]
                               if ev["length_floor_m"] not in (None, False) else None),
        }
        if v["method"] is not None:
            if v["method"] not in STEPPERS:
                raise ScenarioError(
                    f"{self.source}: integrator.method = {v['method']!r} is not allowed; "
                    f"choose from {', '.join(STEPPERS)}"
                    + _suggest(v["method"], list(STEPPERS), valid=False)
                )
            opts["method"] = v["method"]
        if v["step_s"] is not None:
            opts["step_s"] = v["step_s"]
        if v["max_step_s"] is not None:
            opts["max_step_s"] = v["max_step_s"]
        if v["resolve_modes"] is not None:
            opts["resolve_modes"] = v["resolve_modes"]
        if v["steps_per_period"] is not None:
            opts["steps_per_period"] = v["steps_per_period"]
        return opts

    def as_attrs(self) -> dict[str, Any]:
        """Values of the core sections and of every section given, as ``"section.key"``.

        NetCDF-safe: absent values are left out, ``true``/``false`` are strings, paths
        strings, lists arrays.
        """
        out: dict[str, Any] = {"scenario": self.source}
        for name, vals in self.values.items():
            if name not in self.given and name not in _CORE:
                continue
            for key, x in vals.items():
                if x is None:
                    continue
                if isinstance(x, bool):
                    x = "true" if x else "false"
                elif isinstance(x, Path):
                    x = str(x)
                elif isinstance(x, tuple):
                    x = np.asarray(x, dtype=float)
                out[f"{name}.{key}"] = x
        return out


_SYSTEM_ARGS = {
    "tether_mass_per_length": "tether_mass_per_length_kg_m",
    "aerostat_mass": "aerostat_mass_kg",
    "buoyancy": "buoyancy_n",
    "radius": "radius_m",
    "gravity": "gravity_m_s2",
    "air_density": "air_density_kg_m3",
    "reference_length": "reference_length_m",
}


def _system_from_values(v: Mapping[str, Any]) -> System:
    """:class:`System` from validated ``[system]`` values (preset values fill gaps)."""
    base = table1() if v["preset"] == "table1" else None
    kw = {}
    for arg, key in _SYSTEM_ARGS.items():
        x = v[key]
        if x is None and base is not None:
            x = getattr(base, arg)
        kw[arg] = x
    return System(**kw)


def _check_system(v: dict) -> None:
    try:
        _system_from_values(v)
    except InputError as exc:
        raise ScenarioError(f"[system]: {exc}") from None


def _deflection_from_table(path: Path, disc: Discretization) -> np.ndarray:
    """Deflection [m] at the free nodes from a CSV ``zeta,deflection_m`` (linear interp.)."""
    zeta, y = read_columns(path, ("zeta", "deflection_m"))
    check_abscissa(zeta, "zeta", f"table {path}")
    if zeta[0] > 0 or zeta[-1] < 1:
        raise InputError(f"table {path}: zeta must span [0, 1]")
    return np.interp(disc.mesh.free_nodes, zeta, y)


def scenario_from_dict(
    data: Mapping[str, Any], *, folder: str | Path = ".", source: str = "<dict>"
) -> Scenario:
    """Validate a scenario given as a mapping of sections (as read from TOML).

    Relative paths are resolved against ``folder``; ``source`` names the scenario in
    messages.
    """
    folder = Path(folder).resolve()
    if not isinstance(data, Mapping):
        raise ScenarioError(f"{source}: a scenario is a table of sections")
    values: dict[str, Mapping[str, Any]] = {}
    given: dict[str, frozenset[str]] = {}
    for name in data:
        if name not in _SECTIONS:
            raise ScenarioError(
                f"{source}: unknown section [{_short(name)[1:-1]}]"
                + _suggest(name, list(_SECTIONS))
            )
    for name, sec in _SECTIONS.items():
        try:
            if name in data:
                vals = _validate_section(sec, data[name], folder)
                given[name] = frozenset(data[name])
            elif sec.required:
                raise ScenarioError(f"missing section [{name}] ({sec.meaning})")
            else:
                vals = _defaults(sec, folder)
        except ScenarioError as exc:
            raise ScenarioError(f"{source}: {exc}") from None
        values[name] = MappingProxyType(vals)
    raw = {k: MappingProxyType(dict(v)) if isinstance(v, Mapping) else v
           for k, v in data.items()}
    return Scenario(values=MappingProxyType(values), given=MappingProxyType(given),
                    raw=MappingProxyType(raw), source=source, folder=folder)


PACKAGED_DIR = Path(__file__).resolve().parent / "scenarios"
"""Folder of the packaged scenarios (read them; never write here)."""


def packaged_scenarios() -> dict[str, Path]:
    """The packaged scenarios by name (file stem), sorted by name."""
    return {p.stem: p for p in sorted(PACKAGED_DIR.glob("*.toml"))}


def find_scenario(name_or_path: str | Path) -> Path:
    """The scenario file meant by ``name_or_path``: an existing file, else the packaged
    scenario of that name (``"fig14_gust_ascent"``, with or without ``.toml``); a name
    that is neither is returned unchanged (reading it then says so)."""
    p = Path(name_or_path)
    text = str(name_or_path)
    if p.exists() or "/" in text or "\\" in text:
        return p
    stem = text[:-5] if text.endswith(".toml") else text
    return packaged_scenarios().get(stem, p)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a TOML scenario file, or a packaged scenario by name
    (:func:`packaged_scenarios`, e.g. ``load_scenario("case_study_1")``).

    Raises :class:`ScenarioError` for a missing or malformed file (naming the line) and
    for every schema violation.
    """
    if not isinstance(path, str | Path):
        raise ScenarioError(f"load_scenario: give a file path or a packaged scenario name, "
                            f"got {type(path).__name__}")
    p = find_scenario(path)
    try:
        p.stat()
        source = read_text(p, "scenario")
    except InputError as exc:
        raise ScenarioError(str(exc)) from None
    except FileNotFoundError:
        stem = p.name[:-5] if p.name.endswith(".toml") else p.name
        raise ScenarioError(
            f"scenario {p}: no such file, nor a packaged scenario of that name"
            + _suggest(stem, list(packaged_scenarios())).replace("; valid: ", "; packaged: ")
            + " (tetherdyn scenarios list)") from None
    except OSError as exc:
        raise ScenarioError(f"scenario {p}: {exc.strerror or exc}") from None
    try:
        data = tomllib.loads(source)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"scenario {p}: TOML syntax error: {exc}") from None
    except RecursionError:
        raise ScenarioError(f"scenario {p}: arrays or tables nested too deeply to read "
                            "(a scenario needs at most one level of lists)") from None
    return scenario_from_dict(data, folder=p.resolve().parent, source=str(p))


def run_scenario(
    scenario: Scenario,
    *,
    callback: Callable[[float, float], None] | None = None,
    load: TipLoad | None = None,
):
    """Build the tether a scenario describes (:meth:`Scenario.build`) and integrate it
    from its initial state; returns the :class:`~tetherdyn.integrate.Solution`.

    ``load`` replaces the tip load of the scenario's sections (its added mass also shapes
    a modal initial state).
    """
    if not isinstance(scenario, Scenario):
        raise ScenarioError(f"run_scenario: needs a Scenario (load_scenario), got "
                            f"{type(scenario).__name__}")
    if load is None:
        for sec in sections():
            if sec.run_by is not None and sec.tip_load is None and sec.name in scenario:
                runner = f"{sec.run_by.__module__}.{sec.run_by.__qualname__}"
                raise ScenarioError(f"{scenario.source}: [{sec.name}] is applied by "
                                    f"{runner} (run_scenario would ignore it)")
    tether = scenario.build(load=load)
    q0, v0 = scenario.build_initial_state(tether)
    return simulate(tether, q0, v0, callback=callback,
                    **scenario.integrator_options(tether.deployment))


# ------------------------------------------------ runners of the analyses' sections
def gust_amplitude(values, system: System) -> float | None:
    """Gust amplitude U [m/s] of a validated ``[wind]`` section (``gust_amplitude_m_s``
    or ``gust_amplitude_nondim`` times the wave speed), None when neither is given."""
    if values["gust_amplitude_m_s"] is not None:
        return values["gust_amplitude_m_s"]
    if values["gust_amplitude_nondim"] is not None:
        return values["gust_amplitude_nondim"] * system.velocity_scale
    return None


def _steady_profile(v: Mapping[str, Any]) -> WindField | None:
    """The steady profile of validated ``[wind]`` values (None for ``profile = "none"``)."""
    prof = v["profile"]
    if prof == "representative":
        return RepresentativeProfile()
    if prof == "table":
        if v["table"] is not None:
            return TableProfile.from_csv(v["table"], interpolation=v["interpolation"],
                                         extrapolate=v["extrapolate"])
        return default_table(interpolation=v["interpolation"], extrapolate=v["extrapolate"])
    if prof == "uniform":
        return UniformWind(v["speed_m_s"])
    return None


def wind_from_scenario(scenario, system: System) -> tuple[WindField | None, AeroModel]:
    """The wind field (None when ``[wind]`` has neither profile nor gust) and the model.

    A gust amplitude without a frequency (as in a ``[sweep]`` scenario, whose section
    gives the frequencies) adds no gust here.
    """
    v = scenario["wind"]
    fields: list[WindField] = []
    try:
        steady = _steady_profile(v)
        if steady is not None:
            fields.append(steady)
        amp = gust_amplitude(v, system)
        has_freq = v["gust_frequency_rad_s"] is not None or v["gust_frequency_nondim"] is not None
        if amp is not None and has_freq:
            w = (v["gust_frequency_rad_s"] if v["gust_frequency_rad_s"] is not None
                 else system.frequency_to_si(v["gust_frequency_nondim"]))
            fields.append(UniformGust(amp, w, v["gust_phase_rad"]))
        model = AeroModel(v["model"], v["added_mass_coefficient"], v["drag_coefficient"],
                          v["viscosity_pa_s"])
    except InputError as exc:
            raise ScenarioError(f"{scenario.source}: [wind]: {exc}") from None
    if not fields:
        return None, model
    return (fields[0] if len(fields) == 1 else SumWind(tuple(fields))), model


@dataclass(frozen=True, eq=False)
class ForcedResponse:
    """A run in wind: the solution, its inputs, and the inclination check.

    ``load`` is the SI :class:`~tetherdyn.model.TipLoad` of the run (the tether of the
    solution carries it).
    """

    scenario: object
    wind: WindField | None
    model: AeroModel
    load: TipLoad
    solution: Solution
    inclination: Inclination
    start: str

    @property
    def tether(self) -> Tether:
        """The model of the run (deployment, mesh, lumping, the wind's tip load)."""
        return self.solution.tether

    @property
    def system(self):
        return self.solution.system

    @property
    def deployment(self):
        return self.solution.deployment

    def wind_at_aerostat(self) -> np.ndarray:
        """Wind speed [m/s] at the aerostat at each output time (first column)."""
        sol = self.solution
        if self.wind is None:
            return np.zeros_like(sol.time_s)
        u = self.wind.speed(sol.length_m, sol.time_s)
        return u if u.ndim == 1 else u[:, 0]

    def to_dataset(self):
        """The run as a labelled dataset with the wind and inclination series."""
        ds = to_dataset(self.solution, attrs=self.scenario.as_attrs(),
                        scenario_text=self.scenario.text)
        series = ("time",) if self.inclination.max_deg.shape[1] == 1 else ("time", "case")
        squeeze = (lambda a: a[:, 0]) if series == ("time",) else (lambda a: a)
        ds["inclination_max_deg"] = (series, squeeze(self.inclination.max_deg),
                                     {"units": "deg", "long_name": "largest element "
                                      "inclination from the vertical"})
        ds["inclination_tip_deg"] = (series, squeeze(self.inclination.tip_deg),
                                     {"units": "deg", "long_name": "inclination of the top "
                                      "element"})
        ds["wind_speed_m_s"] = (("time",), self.wind_at_aerostat(),
                                {"units": "m/s", "long_name": "wind speed at the aerostat"})
        info = {"wind": self.wind.describe() if self.wind is not None else "none",
                "start": self.start, "inclination_limit_deg": self.inclination.limit_deg,
                "inclination_peak_deg": self.inclination.peak_deg,
                "inclination_warning": self.inclination.warning or ""}
        info.update(self.model.as_attrs())
        ds.attrs.update(netcdf_attrs(info))
        return ds


def _prepare(scenario, mesh) -> tuple[Any, Tether, WindField | None, AeroModel]:
    """``(scenario, tether, wind, model)`` of a wind run: ``mesh`` elements (if given)
    and the tip load of ``[wind]`` (SI) in the tether."""
    if mesh is not None:
        scenario = scenario.updated({"mesh": {"elements": int(mesh)}})
    bare = scenario.build(load=TipLoad())
    s, dep = bare.system, bare.deployment
    wind, model = wind_from_scenario(scenario, s)
    if wind is not None and wind.columns is not None:
        raise InputError("forced response: the wind has several columns; use a sweep")
    if "wind" not in scenario:
        return scenario, bare, wind, model  # no [wind]: the bare tether, as `simulate` runs it
    if wind is None:
        load = TipLoad(added_mass_kg=float(model.added_mass(s)),
                       damping_n_s_m=float(model.stokes_damping(s)))
    else:
        load = tip_load(model, wind, dep)
    return scenario, bare.with_load(load), wind, model


def forced_response(scenario, *, mesh: int | None = None, t_end_s: float | None = None,
                    callback=None) -> ForcedResponse:
    """Integrate a scenario with its ``[wind]`` section (see the module docstring).

    ``scenario`` is a :class:`~tetherdyn.scenario.Scenario` or a path; ``mesh``
    overrides the number of elements; ``t_end_s`` [s, on the deployment's clock] ends
    the run earlier than the scenario does; ``callback(time_s, fraction)`` reports
    progress.
    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    return _run_forced(*_prepare(scenario, mesh), t_end_s=t_end_s, callback=callback)


def _run_forced(scenario, tether: Tether, wind: WindField | None, model: AeroModel, *,
                t_end_s: float | None = None, callback=None) -> ForcedResponse:
    """:func:`forced_response` of a prepared scenario (:func:`_prepare`)."""
    load = tether.load
    opts = scenario.integrator_options(tether.deployment)
    t0_s = opts["t_span_s"][0]
    if t_end_s is not None and t_end_s < opts["t_span_s"][1]:
        if not t_end_s > t0_s:
            raise InputError("forced response: t_end_s must lie after the start")
        opts["t_span_s"] = (t0_s, float(t_end_s))
        te = opts.get("t_eval_s")
        if te is not None:
            te = np.asarray(te)
            opts["t_eval_s"] = np.append(te[te < t_end_s], t_end_s)
    start = scenario["wind"]["start"] if "wind" in scenario else "initial"
    if start == "equilibrium":
        f0 = (float(np.atleast_1d(load.force_n(t0_s))[0]) if load.force_n is not None
              else 0.0)
        q0, v0 = _init.static_shape(tether, f0)
    else:
        q0, v0 = scenario.build_initial_state(tether)
    with np.errstate(over="ignore", invalid="ignore"):
        sol = simulate(tether, q0, v0, callback=callback, **opts)
    inc = monitor_inclination(sol, limit_deg=scenario["wind"]["inclination_limit_deg"])
    return ForcedResponse(scenario, wind, model, load, sol, inc, start)


def comparison_from_scenario(scenario, *, mesh: int | None = None, reduced: bool = False,
                             callback=None) -> Comparison:
    """:func:`compare_with_fe` for a :class:`~tetherdyn.scenario.Scenario`.

    The FE initial state is the scenario's ``[initial]`` (normally the first mode);
    integrator method and tolerances come from ``[integrator]``, the mesh and its mass
    lumping from ``[mesh]`` (or ``mesh`` elements), the options from ``[rom]``; no tip
    load (the paper's free vibration). ``reduced`` asks for a cheaper run (at most 8
    elements, 24 samples per period, 60 modal instants). ``callback(time_s, fraction)``
    reports the FE run's progress.
    """
    if mesh is not None or reduced:
        n = mesh if mesh is not None else min(8, scenario["mesh"]["elements"])
        scenario = scenario.updated({"mesh": {"elements": int(n)}})
    tether = scenario.build(load=TipLoad())
    opts = scenario.integrator_options(tether.deployment)
    q0, v0 = scenario.build_initial_state(tether)
    r = scenario["rom"]
    return compare_with_fe(
        tether, q0, v0, model=r["model"], t_span_s=opts["t_span_s"],
        samples_per_period=24.0 if reduced else r["samples_per_period"],
        modal_instants=min(60, r["modal_instants"]) if reduced else r["modal_instants"],
        envelope_method=r["envelope"], method=opts.get("method"), rtol=opts["rtol"],
        callback=callback,
    )


# ------------------------------------------------------------------- documentation
def _fmt_default(f: Field) -> str:
    d = f.default
    if d is None:
        return "—"
    if isinstance(d, bool):
        return "`true`" if d else "`false`"
    if isinstance(d, str):
        return f'`"{d}"`'
    return f"`{d:g}`" if isinstance(d, float) else f"`{d}`"


def schema_markdown() -> str:
    """A Markdown reference of every section and key."""
    lines = [
        "# Scenario reference",
        "",
        "A scenario is a TOML file with the sections below. Keys ending in a unit "
        "(`_m`, `_s`, `_m_s`, ...) are SI; keys ending in `_nondim` are the paper's "
        "nondimensional variables (lengths over `L0`, times over `L0/c`, rates over `c`). "
        "Of an SI key and its `_nondim` twin give at most one. Relative paths are "
        "resolved against the scenario file's folder.",
        "",
    ]
    core = [sec for sec in _SECTIONS.values() if sec.name in _CORE]
    others = sorted((sec for sec in _SECTIONS.values() if sec.name not in _CORE),
                    key=lambda sec: sec.name)
    for sec in core + others:  # the same order whatever was imported first
        lines += [f"## [{sec.name}]" + (" (required)" if sec.required else ""), "",
                  sec.meaning, ""]
        lines += ["| key | type | unit | default | meaning |", "|---|---|---|---|---|"]
        for f in sec.fields:
            meaning = f.meaning
            if f.choices:
                meaning += " One of: " + ", ".join(f"`{c}`" for c in f.choices) + "."
            if f.kinds:
                meaning += f" Only for {sec.discriminator} = " + ", ".join(
                    f"`{k}`" for k in f.kinds) + "."
            unit = f.unit if f.unit else ""
            lines.append(f"| `{f.name}` | {f.type} | {unit} | {_fmt_default(f)} | {meaning} |")
        rules = []
        for kind, groups in sec.requires.items():
            scope = "always" if kind == "*" else f"for {sec.discriminator} = `{kind}`"
            for g in groups:
                keys = ", ".join(f"`{k}`" for k in g)
                rules.append(f"- {keys} required ({scope})" if len(g) == 1
                             else f"- exactly one of {keys} ({scope})")
        for g in sec.alternatives:
            rules.append(f"- at most one of {', '.join(f'`{k}`' for k in g)}")
        if rules:
            lines += ["", "Rules:", ""] + rules
        lines.append("")
    return "\n".join(lines)


# ---------------------------------------------------------------- core sections
_CORE = ("system", "deployment", "mesh", "integrator", "initial", "events", "output")

def _nd(name: str, what: str, kinds: tuple[str, ...] = ()) -> Field:
    return Field(name, "float", "1", None, f"{what}, nondimensional (paper's variable).",
                 kinds=kinds)


_SYSTEM_KEYS = ("tether_mass_per_length_kg_m", "aerostat_mass_kg", "buoyancy_n", "radius_m")

SYSTEM = register_section(Section(
    "system",
    "The tethered aerostat, in SI units. With preset = \"table1\" the paper's Table 1 "
    "values are the defaults and any key given here overrides them.",
    fields=(
        Field("preset", "str", "", "none", "Start from a named parameter set.",
              choices=("none", "table1")),
        Field("tether_mass_per_length_kg_m", "float", "kg/m", None,
              "Tether mass per unit length rhoA.", positive=True),
        Field("aerostat_mass_kg", "float", "kg", None,
              "Aerostat mass m including payload.", positive=True),
        Field("buoyancy_n", "float", "N", None,
              "Buoyancy F_b; must exceed the aerostat's weight.", positive=True),
        Field("radius_m", "float", "m", None, "Aerostat (sphere) radius r.", positive=True),
        Field("gravity_m_s2", "float", "m/s^2", 9.81, "Gravitational acceleration g.",
              positive=True),
        Field("air_density_kg_m3", "float", "kg/m^3", 1.205,
              "Air density, constant with altitude.", positive=True),
        Field("reference_length_m", "float", "m", 1.0,
              "Reference length L0 of the nondimensional variables (the paper's initial "
              "length); SI results do not depend on it.", positive=True),
    ),
    required=True,
    discriminator="preset",
    requires={"none": tuple((k,) for k in _SYSTEM_KEYS)},
    check=_check_system,
))

_KINDS_RATE = ("constant_rate", "start_cruise_stop")
_KINDS_DUR = ("constant_rate", "constant_acceleration", "hold")
_KINDS_L0 = ("constant_rate", "constant_acceleration", "start_cruise_stop", "hold")
_SCS = ("start_cruise_stop",)

DEPLOYMENT = register_section(Section(
    "deployment",
    "The tether length history L(t) paid out (ascent) or reeled in (descent).",
    fields=(
        Field("kind", "str", "", None, "Profile type.",
              choices=("constant_rate", "constant_acceleration", "start_cruise_stop",
                       "hold", "table")),
        Field("rate_m_s", "float", "m/s", None,
              "Pay-out rate (> 0 ascent, < 0 descent); cruise rate for start_cruise_stop.",
              kinds=_KINDS_RATE),
        _nd("rate_nondim", "Rate vt = v / c", _KINDS_RATE),
        Field("acceleration_m_s2", "float", "m/s^2", None, "Constant acceleration.",
              kinds=("constant_acceleration",)),
        _nd("acceleration_nondim", "Acceleration at = a L0 / c^2", ("constant_acceleration",)),
        Field("initial_rate_m_s", "float", "m/s", None, "Rate at the start (default 0).",
              kinds=("constant_acceleration",)),
        _nd("initial_rate_nondim", "Rate at the start", ("constant_acceleration",)),
        Field("duration_s", "float", "s", None, "Duration of the profile.",
              kinds=_KINDS_DUR, positive=True),
        _nd("duration_nondim", "Duration in units of L0 / c", _KINDS_DUR),
        Field("initial_length_m", "float", "m", None,
              "Tether length at the start (the fixed length for hold); default L0.",
              kinds=_KINDS_L0, positive=True),
        _nd("initial_length_nondim", "Initial length l = L / L0", _KINDS_L0),
        Field("target_length_m", "float", "m", None,
              "Length at which the profile ends (at rest for start_cruise_stop).",
              kinds=("constant_rate",) + _SCS, positive=True),
        _nd("target_length_nondim", "Final length l = L / L0", ("constant_rate",) + _SCS),
        Field("ramp_time_s", "float", "s", None,
              "Duration of the smooth start and of the smooth stop.", kinds=_SCS,
              positive=True),
        _nd("ramp_time_nondim", "Ramp duration", _SCS),
        Field("cruise_until_s", "float", "s", None, "Time at which the smooth stop begins.",
              kinds=_SCS, positive=True),
        _nd("cruise_until_nondim", "Time at which the stop begins", _SCS),
        Field("hold_time_s", "float", "s", None, "Hold at the final length after the stop.",
              kinds=_SCS),
        _nd("hold_time_nondim", "Hold duration", _SCS),
        Field("table", "path", "", None,
              "CSV file with columns time_s,length_m (cubic-spline interpolated).",
              kinds=("table",)),
    ),
    required=True,
    discriminator="kind",
    alternatives=(
        ("initial_length_m", "initial_length_nondim"),
        ("initial_rate_m_s", "initial_rate_nondim"),
        ("hold_time_s", "hold_time_nondim"),
    ),
    requires={
        "*": (("kind",),),
        "constant_rate": (("rate_m_s", "rate_nondim"),
                          ("duration_s", "duration_nondim", "target_length_m",
                           "target_length_nondim")),
        "constant_acceleration": (("acceleration_m_s2", "acceleration_nondim"),
                                  ("duration_s", "duration_nondim")),
        "start_cruise_stop": (("rate_m_s", "rate_nondim"),
                              ("ramp_time_s", "ramp_time_nondim"),
                              ("target_length_m", "target_length_nondim", "cruise_until_s",
                               "cruise_until_nondim")),
        "hold": (("duration_s", "duration_nondim"),),
        "table": (("table",),),
    },
))

MESH = register_section(Section(
    "mesh",
    "Finite-element mesh on the mapped domain z = x / L in [0, 1].",
    fields=(
        Field("elements", "int", "1", 50, "Number of linear elements (= unknowns).",
              positive=True),
        Field("grading", "float", "1", 1.0,
              "Size ratio of the last (top) to the first (base) element; 1 is uniform.",
              positive=True),
        Field("lumped_mass", "bool", "", None,
              "Lumped string mass (the paper's choice) instead of consistent; default: "
              "lumped for the explicit scheme only."),
    ),
))

INTEGRATOR = register_section(Section(
    "integrator",
    "Time integration and output times.",
    fields=(
        Field("method", "str", "", None,
              "Integration scheme, e.g. gauss4 (adaptive, order 4), newmark, central "
              "(the paper's explicit scheme); default: the integrator's."),
        Field("rtol", "float", "1", 1e-6, "Relative local error tolerance (adaptive schemes).",
              positive=True),
        Field("atol", "float", "1", 1e-12,
              "Absolute local error tolerance (nondimensional deflection).", positive=True),
        Field("step_s", "float", "s", None,
              "Fixed time step instead of adaptive steps.", positive=True),
        Field("max_step_s", "float", "s", None, "Largest adaptive time step.", positive=True),
        Field("resolve_modes", "int", "1", None,
              "Keep the step below a fraction of the period of this mode.", positive=True),
        Field("steps_per_period", "float", "1", None,
              "Steps per period of mode resolve_modes (integrator default 20).",
              positive=True),
        Field("t_end_s", "float", "s", None,
              "Stop at this time after the start instead of the end of the deployment.",
              positive=True),
        _nd("t_end_nondim", "Absolute end time tbar"),
        Field("output_points", "int", "1", 1001,
              "Number of equally spaced output times, ends included.", positive=True),
        Field("output_interval_s", "float", "s", None,
              "Spacing of output times (instead of output_points).", positive=True),
    ),
    alternatives=(("t_end_s", "t_end_nondim"), ("output_points", "output_interval_s"),
                  ("step_s", "max_step_s")),
    check=lambda v: _check_points(v),
))


def _check_points(v: dict) -> None:
    if v["output_points"] is not None and v["output_points"] < 2:
        raise ScenarioError("integrator.output_points must be at least 2")
    if v["rtol"] >= 1.0:
        raise ScenarioError(f"integrator.rtol = {v['rtol']:g} accepts any error; a relative "
                            "tolerance must be below 1 (e.g. 1e-6)")


INITIAL = register_section(Section(
    "initial",
    "Initial state of the tether.",
    fields=(
        Field("kind", "str", "", "mode",
              "mode: a natural mode; static: deflection under a steady tip force; "
              "rest: undeflected; file: from a CSV table.",
              choices=("mode", "static", "rest", "file")),
        Field("mode", "int", "1", 1, "Mode number (1 = fundamental).", kinds=("mode",),
              positive=True),
        Field("tip_amplitude_m", "float", "m", 0.01, "Aerostat (tip) deflection of the mode.",
              kinds=("mode",)),
        _nd("tip_amplitude_nondim", "Tip deflection eta = y / L0", ("mode",)),
        Field("tip_force_n", "float", "N", None, "Steady lateral force on the aerostat.",
              kinds=("static",)),
        _nd("tip_force_nondim", "Tip force over the net lift F", ("static",)),
        Field("file", "path", "", None,
              "CSV with columns zeta,deflection_m (interpolated to the nodes; at rest).",
              kinds=("file",)),
    ),
    discriminator="kind",
    alternatives=(("tip_amplitude_m", "tip_amplitude_nondim"),),
    requires={"static": (("tip_force_n", "tip_force_nondim"),), "file": (("file",),)},
))

EVENTS = register_section(Section(
    "events",
    "Conditions that stop a run early.",
    fields=(
        Field("slope_limit_rad", "float|false", "rad", 0.1,
              "Stop when the tether's inclination leaves the small-angle range; false: never.",
              positive=True),
        Field("length_floor_m", "float|false", "m", False,
              "Stop when the length falls below this (descent); false: never.",
              positive=True),
    ),
))

OUTPUT = register_section(Section(
    "output",
    "Files written by `tetherdyn simulate`, named inside its output folder (`-o/--out`; "
    "`--csv` and `--plot` add the CSV and the figure).",
    fields=(
        Field("directory", "path", "", ".",
              "Folder for the files below, inside the output folder of `tetherdyn "
              "simulate` (`-o/--out`, default `./tetherdyn-out/<scenario name>/`)."),
        Field("netcdf", "str|false", "", "results.nc", "NetCDF file name; false: none."),
        Field("csv", "str|false", "", False, "CSV file name (time series); false: none."),
        Field("plots", "str|false", "", False,
              "PNG file name of the tip-deflection and energy figure; false: none."),
    ),
))


# ------------------------------------------------------ sections of the analyses
# In the order of docs/scenarios.md (core sections first, then by name).
ROM = register_section(Section(
    "rom",
    "Comparison of the finite elements with the one-mode model and WKB asymptotics "
    "(`tetherdyn rom`, paper Figs. 2-5).",
    fields=(
        Field("model", "str", "", "galerkin",
              "Coefficient set of the one-mode model: galerkin (projected from the "
              "finite-element weak form) or paper (eq. 15 as printed).",
              choices=ROM_MODELS),
        Field("envelope", "str", "", "peaks",
              "Envelope extraction: peaks (interpolated half-cycle peaks) or hilbert.",
              choices=("peaks", "hilbert")),
        Field("samples_per_period", "float", "1", 40.0,
              "Output samples per shortest one-mode period.", positive=True),
        Field("modal_instants", "int", "1", 200,
              "Instants at which the FE first mode (frequency, shape, energy) is "
              "evaluated.", positive=True),
    ),
))


STABILITY = register_section(Section(
    "stability",
    "Quasi-static eigen-analysis (`tetherdyn stability`) and deployment charts.",
    fields=(
        Field("instants", "int", "1", 500,
              "Number of equally spaced instants of the eigenvalue history.", positive=True),
        Field("modes", "int", "1", 3, "Number of tracked modes k.", positive=True),
        Field("method", "str", "", "auto", "Eigen-solver.", choices=_EIGEN_METHODS),
        Field("simulate", "bool", "", False,
              "Also integrate the scenario in time (node deflection, energies, q_end/l)."),
        Field("node", "int", "1", 1,
              "Free node plotted in the time-domain figure (1 = lowest free node, the "
              "paper's node 2).", positive=True),
        Field("tip_added_mass_kg", "float", "kg", 0.0,
              "Added mass on the aerostat's lateral motion in the eigen-analysis."),
        Field("tip_damping_n_s_m", "float", "N s/m", 0.0,
              "Lateral damping on the aerostat in the eigen-analysis."),
        Field("buoyancies_n", "list[float]", "N", (400e3, 500e3, 600e3, 700e3),
              "Buoyancies of the deployment chart."),
        Field("rate_min_m_s", "float", "m/s", 0.1, "Smallest rate of the chart.",
              positive=True),
        Field("rate_max_m_s", "float", "m/s", 150.0, "Largest rate of the chart.",
              positive=True),
        Field("rates", "int", "1", 100, "Number of rates of the chart.", positive=True),
    ),
))


def _check_sweep(v: dict) -> None:
    lists = [k for k in ("frequencies_rad_s", "frequencies_nondim") if v[k] is not None]
    if len(lists) != 1:
        raise ScenarioError("[sweep]: give exactly one of frequencies_rad_s or "
                            "frequencies_nondim")
    w = v[lists[0]]
    if len(w) == 0 or any(x <= 0 for x in w):
        raise ScenarioError(f"sweep.{lists[0]} must hold positive frequencies")
    if v["frequency_count"] is not None and len(w) != 2:
        raise ScenarioError(f"[sweep]: with frequency_count, {lists[0]} is [lowest, highest]")
    if v["frequency_count"] is None and list(w) != sorted(set(w)):
        raise ScenarioError(f"sweep.{lists[0]} must be strictly increasing")


SWEEP = register_section(Section(
    "sweep",
    "Resonance sweep: uniform gusts of the [wind] amplitude at a list of frequencies, "
    "advanced together over the deployment (paper Figs. 14-15).",
    fields=(
        Field("frequencies_rad_s", "list[float]", "rad/s", None,
              "Gust angular frequencies (or [lowest, highest] with frequency_count)."),
        Field("frequencies_nondim", "list[float]", "1", None,
              "Gust angular frequencies w L0 / c (or [lowest, highest])."),
        Field("frequency_count", "int", "1", None,
              "Number of equally spaced frequencies between the two given.", positive=True),
        Field("highlight_nondim", "float", "1", None,
              "Frequency whose time response is drawn (default: the middle one).",
              positive=True),
        Field("modes", "int", "1", 3, "Natural frequencies shown and crossed.", positive=True),
        Field("eigen_points", "int", "1", 200, "Instants of the eigenvalue analysis.",
              positive=True),
        Field("envelope_method", "str", "", "peaks", "Envelope of the tip response.",
              choices=("peaks", "hilbert")),
        Field("batched", "bool", "", True,
              "Advance all frequencies in one integration (false: one by one)."),
    ),
    check=_check_sweep,
))


_PROFILES = ("none", "representative", "table", "uniform")


def _check_wind(v: dict) -> None:
    for key in ("added_mass_coefficient", "drag_coefficient", "viscosity_pa_s"):
        if v[key] < 0:
            raise ScenarioError(f"wind.{key} must be non-negative, got {v[key]:g}")
    if v["profile"] != "uniform" and v["speed_m_s"] is not None:
        raise ScenarioError("wind.speed_m_s applies only to profile = \"uniform\"")
    if v["profile"] == "uniform" and v["speed_m_s"] is None:
        raise ScenarioError("[wind]: profile = \"uniform\" needs speed_m_s")
    if v["profile"] != "table" and v["table"] is not None:
        raise ScenarioError("wind.table applies only to profile = \"table\"")
    gust = [v[k] is not None for k in ("gust_amplitude_m_s", "gust_amplitude_nondim")]
    freq = [v[k] is not None for k in ("gust_frequency_rad_s", "gust_frequency_nondim")]
    if any(freq) and not any(gust):
        raise ScenarioError("[wind]: a gust frequency needs a gust amplitude")


WIND = register_section(Section(
    "wind",
    "Wind on the aerostat: a steady altitude profile, a uniform harmonic gust "
    "u = U sin(w t), and the aerodynamic model of the force on the sphere.",
    fields=(
        Field("profile", "str", "", "none",
              "Steady profile: none; representative (analytic default, about 20 m/s at "
              "6 km, not the paper's measured profile); table (CSV altitude_m,speed_m_s, "
              "default the packaged representative table); uniform (speed_m_s).",
              choices=_PROFILES),
        Field("table", "path", "", None, "CSV file with columns altitude_m,speed_m_s."),
        Field("interpolation", "str", "", "pchip",
              "Table interpolation: pchip (monotone cubic, continuous shear) or linear.",
              choices=WIND_INTERPOLATIONS),
        Field("extrapolate", "bool", "", False,
              "Hold the end values outside the table instead of stopping with an error."),
        Field("speed_m_s", "float", "m/s", None, "Speed of a uniform steady wind."),
        Field("gust_amplitude_m_s", "float", "m/s", None, "Gust amplitude U."),
        Field("gust_amplitude_nondim", "float", "1", None,
              "Gust amplitude U / c (the paper's 0.1)."),
        Field("gust_frequency_rad_s", "float", "rad/s", None, "Gust angular frequency w."),
        Field("gust_frequency_nondim", "float", "1", None,
              "Gust angular frequency w L0 / c (the paper's w~)."),
        Field("gust_phase_rad", "float", "rad", 0.0, "Gust phase at t = 0."),
        Field("model", "str", "", "paper", "Aerodynamic model: " + "; ".join(
            f"{k}: {v}" for k, v in WIND_MODELS.items()) + ".", choices=tuple(WIND_MODELS)),
        Field("added_mass_coefficient", "float", "1", 0.5,
              "C_a: added mass C_a m_f (1/2 for a sphere)."),
        Field("drag_coefficient", "float", "1", 0.2,
              "C_D of the quadratic drag on pi r^2 (model drag)."),
        Field("viscosity_pa_s", "float", "Pa s", 0.0,
              "Dynamic viscosity of the Stokes drag 6 pi mu r (models paper, inviscid)."),
        Field("start", "str", "", "equilibrium",
              "equilibrium: start from the static deflection under the wind force at the "
              "start; initial: use the [initial] section.",
              choices=("equilibrium", "initial")),
        Field("inclination_limit_deg", "float", "deg", 5.0,
              "Warn when the tether's inclination exceeds this (small-angle range).",
              positive=True),
        Field("stability_added_mass", "bool", "", True,
              "Carry the added mass and aerodynamic damping into the eigenvalue analysis."),
        Field("direction_deg", "float", "deg", 270.0,
              "Direction the steady wind blows FROM, meteorological (degrees clockwise "
              "from north: 270 is a westerly, blowing towards +x east). Used by the "
              "nonlinear statics (`tetherdyn equilibrium`, `tetherdyn envelope`); the "
              "linear model is planar."),
        Field("drag_correlation", "str", "", "constant",
              "Sphere drag coefficient of the nonlinear statics: constant "
              "(drag_coefficient) or morrison (Morrison 2013 correlation C_D(Re) with the "
              "local density and viscosity, held at its Re = 1e6 value beyond its range).",
              choices=("constant", "morrison")),
    ),
    alternatives=(("gust_amplitude_m_s", "gust_amplitude_nondim"),
                  ("gust_frequency_rad_s", "gust_frequency_nondim")),
    check=_check_wind,
    run_by=forced_response,
))


# ------------------------------------------------------ sections of the statics
# The nonlinear equilibrium in wind (`tetherdyn equilibrium`, `tetherdyn envelope`,
# Scenario.build_statics). The paper's cases are unchanged: every default reproduces
# the linear model's assumptions (constant air density, fixed buoyancy).


def _non_negative_keys(section_name: str, keys: tuple[tuple[str, str], ...]):
    def check(v: dict) -> None:
        for key, unit in keys:
            x = v[key]
            if x is not None and x < 0:
                u = f" {unit}" if unit not in ("", "1") else ""
                raise ScenarioError(f"{section_name}.{key} must be non-negative, "
                                    f"got {x:g}{u}")
    return check


ATMOSPHERE = register_section(Section(
    "atmosphere",
    "Air properties against altitude for the nonlinear statics: constant (the paper's, "
    "the default) or the ICAO standard atmosphere at geometric altitude.",
    fields=(
        Field("model", "str", "", "constant",
              "constant: the values below at every altitude; isa: the ICAO 1993 standard "
              "atmosphere (package ambiance), valid from -5 km to 81 km.",
              choices=("constant", "isa")),
        Field("density_kg_m3", "float", "kg/m^3", None,
              "Air density of the constant atmosphere; default: [system] "
              "air_density_kg_m3 (1.205).", kinds=("constant",), positive=True),
        Field("temperature_k", "float", "K", 288.15,
              "Temperature of the constant atmosphere (gas density of the lift models).",
              kinds=("constant",), positive=True),
        Field("pressure_pa", "float", "Pa", 101325.0,
              "Pressure of the constant atmosphere (gas density of the lift models).",
              kinds=("constant",), positive=True),
        Field("viscosity_pa_s", "float", "Pa s", 1.789e-5,
              "Dynamic viscosity of the constant atmosphere (Reynolds number of the "
              "Morrison drag correlation).", kinds=("constant",), positive=True),
    ),
    discriminator="model",
))


def _check_tether(v: dict) -> None:
    _non_negative_keys("tether", (("diameter_m", "m"), ("normal_drag_coefficient", "1"),
                                  ("tangential_drag_coefficient", "1")))(v)
    wl, bs = v["working_load_n"], v["breaking_strength_n"]
    if wl is not None and bs is not None and wl > bs:
        raise ScenarioError(f"tether.working_load_n ({wl:g} N) exceeds "
                            f"tether.breaking_strength_n ({bs:g} N)")


TETHER = register_section(Section(
    "tether",
    "The elastic tether of the nonlinear statics (its mass per length is [system] "
    "tether_mass_per_length_kg_m).",
    fields=(
        Field("axial_stiffness_n", "float", "N", None,
              "Axial stiffness EA; absent: inextensible.", positive=True),
        Field("diameter_m", "float", "m", 0.0,
              "Diameter for the tether's Morison drag; 0: no tether drag."),
        Field("normal_drag_coefficient", "float", "1", 1.2,
              "C_dn of the drag normal to the tether, on the diameter (cylinder in "
              "cross-flow)."),
        Field("tangential_drag_coefficient", "float", "1", 0.008,
              "C_dt of the drag along the tether, on pi d (MoorDyn's convention)."),
        Field("working_load_n", "float", "N", None,
              "Working load: the equilibrium reports the margin to it and the envelope "
              "flags lengths beyond it.", positive=True),
        Field("breaking_strength_n", "float", "N", None,
              "Minimum breaking strength (reported; at least the working load).",
              positive=True),
    ),
    check=_check_tether,
))

_BUOYANT = ("constant_volume", "vented", "pressure_height")

LIFT = register_section(Section(
    "lift",
    "Buoyancy and gas mass of the aerostat against altitude (nonlinear statics). With a "
    "model other than fixed, [system] aerostat_mass_kg is the hull and payload WITHOUT "
    "the lifting gas.",
    fields=(
        Field("model", "str", "", "fixed",
              "fixed: the constant [system] buoyancy_n, gas inside aerostat_mass_kg (the "
              "paper's); constant_volume: hull volume and gas mass fixed (superpressure), "
              "buoyancy rho_air(z) V g; vented: a full hull with the gas at ambient "
              "pressure and temperature, the excess vented; pressure_height: a ballonet "
              "keeps the gross lift constant up to pressure_height_m, vented above.",
              choices=("fixed",) + _BUOYANT),
        Field("volume_m3", "float", "m^3", None,
              "Hull volume; default: the sphere of [system] radius_m.", kinds=_BUOYANT,
              positive=True),
        Field("gas", "str", "", "helium", "Lifting gas.", choices=tuple(GASES),
              kinds=_BUOYANT),
        Field("gas_mass_kg", "float", "kg", None, "Mass of gas sealed in the hull.",
              kinds=("constant_volume",), positive=True),
        Field("fill_altitude_m", "float", "m", 0.0,
              "Instead of gas_mass_kg: the hull is full at ambient pressure and "
              "temperature at this altitude, then sealed.", kinds=("constant_volume",)),
        Field("pressure_height_m", "float", "m", None,
              "Pressure height: the hull is full (ballonet empty) at this altitude.",
              kinds=("pressure_height",)),
    ),
    discriminator="model",
    alternatives=(("gas_mass_kg", "fill_altitude_m"),),
    requires={"pressure_height": (("pressure_height_m",),)},
))


def _check_envelope(v: dict) -> None:
    u = v["wind_speeds_m_s"]
    if len(u) == 0 or any(x < 0 for x in u):
        raise ScenarioError("envelope.wind_speeds_m_s must hold non-negative speeds")
    L = v["lengths_m"]
    if L is not None and (len(L) == 0 or L[0] <= 0
                          or any(b <= a for a, b in zip(L, L[1:], strict=False))):
        raise ScenarioError("envelope.lengths_m must be positive and strictly increasing")


ENVELOPE = register_section(Section(
    "envelope",
    "Operating envelope (`tetherdyn envelope`): the equilibrium over a grid of wind "
    "speeds and tether lengths, and the first limit met (touchdown, working load, "
    "minimum elevation, lift exhausted).",
    fields=(
        Field("wind_speeds_m_s", "list[float]", "m/s", (0.0, 5.0, 10.0, 15.0, 20.0, 25.0),
              "Wind speeds of the grid."),
        Field("lengths_m", "list[float]", "m", None,
              "Tether lengths of the grid (increasing); default: 20 equal steps up to "
              "the deployment's final length."),
        Field("wind", "str", "", "uniform",
              "uniform: a uniform wind of each speed from [wind] direction_deg; profile: "
              "the [wind] profile scaled to each speed at reference_altitude_m.",
              choices=("uniform", "profile")),
        Field("reference_altitude_m", "float", "m", 10.0,
              "Altitude at which a scaled profile has the grid's speed."),
        Field("min_elevation_deg", "float", "deg", 0.0,
              "Smallest admissible tether elevation above horizontal at the winch."),
        Field("elements", "int", "1", 30, "Finite elements of each equilibrium.",
              positive=True),
    ),
    check=_check_envelope,
))


def envelope_lengths(scenario: Scenario) -> np.ndarray:
    """``[envelope] lengths_m``, or 20 equal steps up to the deployment's final length."""
    given = scenario["envelope"]["lengths_m"]
    if given is not None:
        return np.asarray(given, dtype=float)
    return np.linspace(0.0, scenario.final_length_m(), 21)[1:]


# --------------------------------------------------------------- the ensemble
def _increasing(name: str, values, *, strict: bool = True) -> None:
    if values is None:
        return
    if len(values) == 0 or values[0] <= 0 or any(
            (b <= a) if strict else (b < a) for a, b in zip(values, values[1:], strict=False)):
        raise ScenarioError(f"ensemble.{name} must hold positive, strictly increasing values")


def _check_ensemble(v: dict) -> None:
    _increasing("lengths_m", v["lengths_m"])
    g = v["length_grid_m"]
    if g is not None and (len(g) != 3 or not 0 < g[0] < g[1] or g[2] <= 0):
        raise ScenarioError("ensemble.length_grid_m must be [start, stop, step] with "
                            "0 < start < stop and step > 0 (metres)")
    for name in ("buoyancies_n", "rates_m_s"):
        x = v[name]
        if x is not None and (len(x) == 0 or any(b <= 0 for b in x)):
            raise ScenarioError(f"ensemble.{name} must hold positive values")
    if len(set(v["rates_m_s"])) != len(v["rates_m_s"]):
        raise ScenarioError("ensemble.rates_m_s has a rate twice")
    t = v["target_altitudes_m"]
    if t is not None and (len(t) == 0 or any(a < 0 for a in t)):
        raise ScenarioError("ensemble.target_altitudes_m must hold non-negative altitudes")
    p = v["synthetic_percentiles"]
    if len(p) == 0 or any(not 0 < x < 100 for x in p):
        raise ScenarioError("ensemble.synthetic_percentiles must lie strictly between 0 "
                            "and 100")
    if v["include_scenario_lift"] and v["buoyancies_n"] is None:
        raise ScenarioError("ensemble.include_scenario_lift adds the scenario's lift to "
                            "ensemble.buoyancies_n; give buoyancies_n too")
    if v["limit_samples"] < 2:
        raise ScenarioError("ensemble.limit_samples must be at least 2")
    if not 0.0 <= v["min_elevation_deg"] < 90.0:
        raise ScenarioError("ensemble.min_elevation_deg must lie in [0, 90) degrees, got "
                            f"{v['min_elevation_deg']:g}")


ENSEMBLE = register_section(Section(
    "ensemble",
    "Ensemble over a wind climatology (`tetherdyn ensemble`): every profile x lift x "
    "pay-out rate along an ascent over the tether lengths; the probability of reaching "
    "each target altitude within the limits and the distribution of the limiting "
    "causes; run on Dask (a local cluster, or the scheduler given).",
    fields=(
        Field("profiles", "str", "", "synthetic",
              "Wind profiles: synthetic (the representative profile scaled by "
              "synthetic_percentiles; labelled synthetic), a NetCDF file (profile or time "
              "x altitude) or a folder of CSV soundings, relative to the scenario file. "
              "The --profiles option replaces it."),
        Field("synthetic_percentiles", "list[float]", "1", (5.0, 10.0, 25.0, 50.0, 75.0,
                                                            90.0, 95.0),
              "Percentiles (0 to 100) of the synthetic climatology's speed scale."),
        Field("buoyancies_n", "list[float]", "N", None,
              "Fixed buoyancies, one lift each (gas inside [system] aerostat_mass_kg; "
              "needs [lift] model = \"fixed\"); default: the scenario's lift only "
              "([lift] model, or [system] buoyancy_n)."),
        Field("include_scenario_lift", "bool", "", False,
              "Also run the scenario's own lift beside buoyancies_n."),
        Field("rates_m_s", "list[float]", "m/s", (1.0,),
              "Pay-out rates of the ascent (the static equilibrium does not depend on "
              "them; the stability limit and the dynamic run do)."),
        Field("target_altitudes_m", "list[float]", "m", None,
              "Altitudes whose probability of being reached is reported; the profiles "
              "must cover the highest. Default: 21 altitudes from 0 to the highest "
              "reached (no coverage check)."),
        Field("lengths_m", "list[float]", "m", None,
              "Tether lengths of the ascent (increasing); default: 20 equal steps up to "
              "the deployment's final length."),
        Field("length_grid_m", "list[float]", "m", None,
              "Instead of lengths_m: [start, stop, step], stop included when on the step."),
        Field("analysis", "str", "", "equilibrium",
              "equilibrium: the static equilibrium at every length and its limits "
              "(touchdown, working load, minimum elevation, lift exhausted); stability: "
              "also the limits of the pay-out at each rate from the first to the last "
              "length (linearisation about the quasi-static pay-out state: divergence, "
              "flutter, effective winch tension, ...).",
              choices=("equilibrium", "stability")),
        Field("dynamic", "bool", "", False,
              "Also integrate each pay-out in time (nonlinear tether; tolerances [model] "
              "rtol and atol_m): its largest winch tension and final altitude."),
        Field("min_elevation_deg", "float", "deg", 0.0,
              "Smallest admissible tether elevation above horizontal at the winch, in "
              "[0, 90) (0: no such limit)."),
        Field("elements", "int", "1", 30,
              "Finite elements of each equilibrium and pay-out model.", positive=True),
        Field("modes", "int", "1", 3, "Eigenvalues tracked by the stability analysis "
              "(1 to 3 x elements, the unknowns of the pay-out model).", positive=True),
        Field("limit_samples", "int", "1", 12,
              "Instants bracketing each limit of the stability analysis.", positive=True),
        Field("max_profile_gap_m", "float", "m", 2000.0,
              "Largest altitude step inside a profile (a wider hole invalidates it).",
              positive=True),
        Field("profiles_per_task", "int", "1", 4,
              "Profiles per Dask task (and per chunk file of a resumable run).",
              positive=True),
        Field("scheduler", "str", "", "",
              "Address of a running Dask scheduler (tcp://host:8786); empty: a local "
              "cluster. The --scheduler option replaces it."),
        Field("workers", "int", "1", None,
              "Worker processes of the local cluster (one thread each); default: the "
              "machine's cores.", positive=True),
    ),
    alternatives=(("lengths_m", "length_grid_m"),),
    check=_check_ensemble,
))


def ensemble_lengths(scenario: Scenario) -> np.ndarray:
    """``[ensemble] lengths_m``, the ``length_grid_m`` grid, or 20 equal steps up to the
    deployment's final length."""
    v = scenario["ensemble"]
    if v["lengths_m"] is not None:
        return np.asarray(v["lengths_m"], dtype=float)
    if v["length_grid_m"] is not None:
        a, b, step = v["length_grid_m"]
        return a + step * np.arange(int(math.floor((b - a) / step * (1 + 1e-12))) + 1)
    return np.linspace(0.0, scenario.final_length_m(), 21)[1:]


def ensemble_profiles_path(scenario: Scenario, profiles: str | None = None) -> Path | None:
    """The file or folder of the ensemble's wind profiles: ``profiles`` (relative to the
    current folder) or ``[ensemble] profiles`` (relative to the scenario file's folder);
    None for ``synthetic``. The path need not exist."""
    source, folder = ((profiles, Path.cwd()) if profiles is not None
                      else (scenario["ensemble"]["profiles"], scenario.folder))
    if source == "synthetic":
        return None
    path = Path(source).expanduser()
    return path if path.is_absolute() else folder / path


def ensemble_inputs(scenario: Scenario, profiles: str | None = None, *,
                    mesh: int | None = None) -> dict[str, Any]:
    """Arguments of :func:`tetherdyn.ensemble.run_ensemble` from a scenario's
    ``[ensemble]`` section: ``problem``, ``profiles``, ``lengths_m`` and the keywords
    (no execution options: add ``client`` or ``scheduler`` and ``chunk_dir``).
    ``profiles`` replaces ``[ensemble] profiles`` (``synthetic``, a NetCDF file or a
    folder of CSV soundings; :func:`ensemble_profiles_path`); ``mesh`` elements replace
    ``[ensemble] elements``. Raises :class:`ScenarioError` naming the key for options
    the section's own check cannot see (``ensemble.modes`` beyond the unknowns of the
    mesh used)."""
    from .lift import FixedLift  # noqa: PLC0415 - on demand
    from .profiles import read_profiles_netcdf, read_soundings, synthetic_climatology  # noqa: PLC0415
    e = scenario["ensemble"]
    problem = scenario.build_statics()
    lifts = None
    if e["buoyancies_n"] is not None:
        if scenario["lift"]["model"] != "fixed":
            raise ScenarioError(f"{scenario.source}: ensemble.buoyancies_n are fixed lifts "
                                "(the gas inside [system] aerostat_mass_kg) and need [lift] "
                                f"model = \"fixed\", not {scenario['lift']['model']!r}")
        lifts = [FixedLift(b) for b in e["buoyancies_n"]]
        if e["include_scenario_lift"]:
            lifts.append(problem.aerostat.lift)
    lengths = ensemble_lengths(scenario)
    if lengths[0] <= 0 or (lengths.size > 1 and (lengths[1:] <= lengths[:-1]).any()):
        raise ScenarioError(f"{scenario.source}: ensemble lengths must be positive and "
                            "increasing")
    if (e["analysis"] == "stability" or e["dynamic"]) and lengths.size < 2:
        raise ScenarioError(f"{scenario.source}: [ensemble] the pay-out analyses need at "
                            "least two tether lengths")
    elements = e["elements"] if mesh is None else int(mesh)
    if not 1 <= e["modes"] <= 3 * elements:
        raise ScenarioError(f"{scenario.source}: ensemble.modes = {e['modes']} must lie in "
                            f"1..{3 * elements} (3 x {elements} elements: the unknowns of "
                            "the pay-out model)")
    m = scenario["model"]
    for key in ("rtol", "atol_m"):
        if not (math.isfinite(m[key]) and m[key] > 0):
            raise ScenarioError(f"{scenario.source}: model.{key} must be a positive "
                                f"number, got {m[key]!r}")
    path = ensemble_profiles_path(scenario, profiles)
    if path is None:
        prof = synthetic_climatology(e["synthetic_percentiles"])
    elif path.is_dir():
        prof = read_soundings(path)
    elif path.is_file():
        prof = read_profiles_netcdf(path)
    else:
        given = profiles if profiles is not None else e["profiles"]
        raise ScenarioError(f"profiles {given!r}: no such file or folder (give a NetCDF "
                            "file, a folder of CSV soundings, or 'synthetic')")
    return {
        "problem": problem,
        "profiles": prof,
        "lengths_m": lengths,
        "lifts": lifts,
        "rates_m_s": e["rates_m_s"],
        "analysis": e["analysis"],
        "dynamic": e["dynamic"],
        "mesh": elements,
        "min_elevation_deg": e["min_elevation_deg"],
        "target_altitudes_m": e["target_altitudes_m"],
        "max_gap_m": e["max_profile_gap_m"],
        "modes": e["modes"],
        "limit_samples": e["limit_samples"],
        "dynamic_rtol": m["rtol"],
        "dynamic_atol_m": m["atol_m"],
        "profiles_per_task": e["profiles_per_task"],
    }


# ------------------------------------------------------------------ the model
_NL = ("nonlinear",)

MODEL = register_section(Section(
    "model",
    "Which model `tetherdyn simulate` and `tetherdyn stability` run: the paper's linear "
    "string (the default) or the nonlinear elastic tether in wind "
    "(Scenario.build_nonlinear: [system], [atmosphere], [lift], [tether], the steady "
    "[wind] profile, [deployment] and [mesh]).",
    fields=(
        Field("kind", "str", "", "linear",
              "linear: the small-deflection string model; nonlinear: the 3D elastic tether "
              "(generalized-alpha in time from the quasi-static state at the start; "
              "deployment limits of the deflected state for `tetherdyn stability`).",
              choices=("linear", "nonlinear")),
        Field("rho_infinity", "float", "1", 0.9,
              "Spectral radius at infinite frequency of the generalized-alpha scheme, in "
              "[0, 1] (1: no numerical damping of the fast axial modes).", kinds=_NL),
        Field("internal_damping_n_s", "float", "N s", 0.0,
              "Kelvin-Voigt coefficient c_KV of the tension T = EA eps + c_KV Deps/Dt.",
              kinds=_NL),
        Field("ground_stiffness_n_m2", "float", "N/m^2", 0.0,
              "Penalty ground contact: upward force per metre of tether per metre below "
              "z = 0 (0: off, the run stops at touchdown; e.g. 4e3 sinks 3.75 kg/m by "
              "about 1 cm). The ground only pushes and is frictionless.",
              kinds=_NL),
        Field("ground_damping_n_s_m2", "float", "N s/m^2", 0.0,
              "Damping of the ground contact per metre of tether (e.g. 2 sqrt(k rhoA), "
              "critical).", kinds=_NL),
        Field("rtol", "float", "1", 1e-4,
              "Relative local error tolerance of the nonlinear integrator (instead of "
              "[integrator] rtol).", kinds=_NL, positive=True),
        Field("atol_m", "float", "m", 1e-4,
              "Absolute local error tolerance on the node positions.", kinds=_NL,
              positive=True),
        Field("limit_samples", "int", "1", 24,
              "Instants bracketing the first crossing of each deployment limit "
              "(`tetherdyn stability`; [stability] modes gives the tracked modes).",
              kinds=_NL, positive=True),
    ),
    discriminator="kind",
    check=lambda v: _check_model(v),
))


def _check_model(v: dict) -> None:
    if not 0.0 <= v["rho_infinity"] <= 1.0:
        raise ScenarioError(f"model.rho_infinity must be in [0, 1], got {v['rho_infinity']:g}")
    if v["internal_damping_n_s"] < 0:
        raise ScenarioError("model.internal_damping_n_s must be non-negative, got "
                            f"{v['internal_damping_n_s']:g} N s")
    for key, unit in (("ground_stiffness_n_m2", "N/m^2"), ("ground_damping_n_s_m2", "N s/m^2")):
        if not 0.0 <= v[key] < math.inf:
            raise ScenarioError(f"model.{key} must be finite and non-negative, got "
                                f"{v[key]:g} {unit}")
    if v["ground_damping_n_s_m2"] > 0 and v["ground_stiffness_n_m2"] == 0:
        raise ScenarioError("model.ground_damping_n_s_m2 needs model.ground_stiffness_n_m2 "
                            "> 0 (the contact is off without it)")
    if v["limit_samples"] < 2:
        raise ScenarioError("model.limit_samples must be at least 2")


def deployment_limits_from_scenario(scenario: Scenario, *, mesh: int | None = None):
    """The nonlinear model of a scenario with ``[model] kind = "nonlinear"`` and its
    :func:`~tetherdyn.nlstability.deployment_limits` (``[stability] modes`` tracked
    modes, ``[model] limit_samples`` instants, the ``[tether]`` working load); ``mesh``
    elements instead of the scenario's. Returns ``(model, verdict)``."""
    from .nlstability import deployment_limits  # noqa: PLC0415 - the nonlinear model, on demand
    if mesh is not None:
        scenario = scenario.updated({"mesh": {"elements": int(mesh)}})
    model = scenario.build_nonlinear()
    return model, deployment_limits(model, k=scenario["stability"]["modes"],
                                    samples=scenario["model"]["limit_samples"])


def sweep_from_scenario(scenario, *, mesh: int | None = None, reduced: bool = False,
                        batched: bool | None = None, keep_solution: bool = False,
                        callback=None) -> SweepResult:
    """Run the sweep a scenario describes (``[wind]`` gives amplitude, model, steady wind).

    The integration's states are not kept (``keep_solution``, see
    :func:`frequency_sweep`): ``solution`` is None unless asked for.

    ``mesh`` overrides the number of elements; ``reduced`` takes a cheap run (at most 20
    elements, 12 frequencies, 60 eigenvalue instants) for tests and previews.
    """
    from .sweep import frequency_sweep  # noqa: PLC0415 - heavy (xarray), loaded when used
    if mesh is not None:
        scenario = scenario.updated({"mesh": {"elements": int(mesh)}})
    elif reduced:
        scenario = scenario.updated({"mesh": {"elements": min(20, scenario["mesh"]["elements"])}})
    tether = scenario.build(load=TipLoad())
    s = tether.system
    dep = tether.deployment
    sv, wv = scenario["sweep"], scenario["wind"]
    if "sweep" not in scenario:
        raise ScenarioError(f"{scenario.source}: missing section [sweep]")
    amp = gust_amplitude(wv, s)
    if amp is None:
        raise ScenarioError(f"{scenario.source}: [wind]: a sweep needs gust_amplitude_m_s or "
                            "gust_amplitude_nondim")
    if wv["gust_frequency_rad_s"] is not None or wv["gust_frequency_nondim"] is not None:
        raise ScenarioError(f"{scenario.source}: [wind]: in a sweep the gust frequencies come "
                            "from [sweep]; remove gust_frequency_*")
    steady, model = wind_from_scenario(scenario, s)
    if sv["frequencies_rad_s"] is not None:
        w = np.asarray(sv["frequencies_rad_s"])
    else:
        w = s.frequency_to_si(np.asarray(sv["frequencies_nondim"]))
    count = sv["frequency_count"]
    if reduced:
        count = min(12, count or w.size)
        if sv["frequency_count"] is None:
            w = np.geomspace(w[0], w[-1], count) if w.size > 1 else w
    if sv["frequency_count"] is not None:
        w = np.linspace(w[0], w[-1], count)
    opts = dict(scenario.integrator_options(dep))
    unused = sorted(k for k in ("max_step_s", "resolve_modes", "steps_per_period",
                                "length_floor_m") if opts.get(k) is not None)
    if unused:
        raise ScenarioError(f"{scenario.source}: a sweep takes its step from [sweep]; "
                            f"remove {', '.join(unused)} from [integrator]/[events]")
    return frequency_sweep(
        tether, w, amplitude_m_s=amp, model=model, steady_wind=steady,
        modes=sv["modes"], eigen_points=min(60, sv["eigen_points"]) if reduced
        else sv["eigen_points"],
        stability_added_mass=wv["stability_added_mass"], envelope_method=sv["envelope_method"],
        inclination_limit_deg=wv["inclination_limit_deg"],
        batched=sv["batched"] if batched is None else batched,
        t_span_s=opts["t_span_s"], method=opts.get("method"), step_s=opts.get("step_s"),
        rtol=opts["rtol"], atol=opts["atol"], keep_solution=keep_solution, callback=callback,
    )
