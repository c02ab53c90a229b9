"""tetherdyn: dynamics and deployment stability of tethered aerostats."""

from . import (  # rom registers the [rom] scenario section
    banded,
    deployment,
    fem,
    initial,
    integrate,
    rom,
    stability,  # registers [stability]
    sweep,  # registers [sweep]
    wind,  # registers [wind]
)
from .charts import deployment_chart
from .deployment import (
    Deployment,
    concatenate,
    constant_acceleration,
    constant_rate,
    from_table,
    hold,
    start_cruise_stop,
)
from .errors import InputError, IntegrationError, ScenarioError, TetherdynError
from .exact import (
    continuum_frequencies,
    divergence_length,
    fe_divergence_length,
    mode_shape,
    natural_frequencies,
    static_deflection,
)
from .fem import Discretization, Mesh, discretize, graded_mesh, matrices, uniform_mesh
from .integrate import Solution, TipLoad, simulate
from .planning import max_safe_elevation, required_buoyancy
from .results import read_netcdf, to_dataset, write_csv, write_netcdf
from .rom import compare_with_fe, one_mode_response, wkb
from .scenario import (
    Field,
    Scenario,
    Section,
    load_scenario,
    register_section,
    run_scenario,
    scenario_from_dict,
    schema_markdown,
)
from .stability import (
    CriticalTime,
    EigenHistory,
    classify,
    continuum_critical_time,
    converged_critical_time,
    critical_length,
    critical_time,
    effective_base_tension,
    eigenvalues,
)
from .sweep import SweepResult, frequency_sweep
from .system import TABLE1, System, table1
from .wind import (
    AeroModel,
    RepresentativeProfile,
    SumWind,
    TableProfile,
    UniformGust,
    UniformWind,
    aero_model,
    monitor_inclination,
    tip_load,
)

__version__ = "0.1.0"

__all__ = [
    "wind",
    "sweep",
    "AeroModel",
    "aero_model",
    "RepresentativeProfile",
    "TableProfile",
    "UniformWind",
    "UniformGust",
    "SumWind",
    "tip_load",
    "monitor_inclination",
    "frequency_sweep",
    "SweepResult",
    "banded",
    "deployment",
    "fem",
    "System",
    "TABLE1",
    "table1",
    "Deployment",
    "constant_rate",
    "constant_acceleration",
    "start_cruise_stop",
    "hold",
    "from_table",
    "concatenate",
    "Mesh",
    "uniform_mesh",
    "graded_mesh",
    "Discretization",
    "discretize",
    "matrices",
    "initial",
    "integrate",
    "simulate",
    "TipLoad",
    "Solution",
    "continuum_frequencies",
    "natural_frequencies",
    "mode_shape",
    "static_deflection",
    "divergence_length",
    "fe_divergence_length",
    "Scenario",
    "Section",
    "Field",
    "load_scenario",
    "scenario_from_dict",
    "register_section",
    "run_scenario",
    "schema_markdown",
    "to_dataset",
    "write_netcdf",
    "write_csv",
    "read_netcdf",
    "TetherdynError",
    "InputError",
    "ScenarioError",
    "IntegrationError",
    "rom",
    "one_mode_response",
    "wkb",
    "compare_with_fe",
    "stability",
    "EigenHistory",
    "CriticalTime",
    "eigenvalues",
    "classify",
    "critical_time",
    "critical_length",
    "effective_base_tension",
    "continuum_critical_time",
    "converged_critical_time",
    "deployment_chart",
    "max_safe_elevation",
    "required_buoyancy",
]
