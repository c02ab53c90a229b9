"""tetherdyn: dynamics and deployment stability of tethered aerostats.

The package loads lazily (SPEC 1, :mod:`lazy_loader`): ``import tetherdyn`` is cheap, and
each submodule (with its dependencies: SciPy, xarray, Matplotlib, Numba) is imported the
first time one of its names is used, ``tetherdyn.simulate`` or ``tetherdyn.fem`` alike.
``EAGER_IMPORT=1`` in the environment loads everything at import (to find import errors).
"""

import lazy_loader as _lazy

__getattr__, __dir__, _ = _lazy.attach(
    __name__,
    submodules=[
        "banded", "deployment", "fem", "initial", "integrate", "model", "qep", "rom",
        "stability", "sweep", "wind",
    ],
    submod_attrs={
        "_version": ["__version__"],
        "charts": ["deployment_chart"],
        "deployment": [
            "Deployment", "concatenate", "constant_acceleration", "constant_rate",
            "from_table", "hold", "start_cruise_stop",
        ],
        "errors": ["InputError", "IntegrationError", "ScenarioError", "TetherdynError"],
        "exact": [
            "continuum_frequencies", "divergence_length", "fe_divergence_length",
            "mode_shape", "natural_frequencies", "static_deflection",
        ],
        "fem": ["Discretization", "Mesh", "discretize", "graded_mesh", "matrices",
                "uniform_mesh"],
        "integrate": ["Solution", "simulate"],
        "model": ["Tether", "TipLoad"],
        "planning": ["max_safe_elevation", "required_buoyancy"],
        "results": ["read_netcdf", "to_dataset", "write_csv", "write_netcdf"],
        "rom": ["compare_with_fe", "one_mode_response", "wkb"],
        "scenario": [
            "Field", "Scenario", "Section", "load_scenario", "register_section",
            "run_scenario", "scenario_from_dict", "schema_markdown",
        ],
        "stability": [
            "CriticalTime", "EigenHistory", "classify", "continuum_critical_time",
            "converged_critical_time", "critical_length_nondim", "critical_time",
            "effective_base_tension", "eigenvalues",
        ],
        "sweep": ["SweepResult", "frequency_sweep"],
        "system": ["TABLE1", "System", "table1"],
        "wind": [
            "AeroModel", "RepresentativeProfile", "SumWind", "TableProfile", "UniformGust",
            "UniformWind", "aero_model", "monitor_inclination", "tip_load",
        ],
    },
)

__all__ = [
    # the model and its inputs (SI)
    "System", "TABLE1", "table1",
    "Deployment", "constant_rate", "constant_acceleration", "start_cruise_stop", "hold",
    "from_table", "concatenate",
    "Tether", "TipLoad",
    "Mesh", "uniform_mesh", "graded_mesh", "Discretization", "discretize",
    # analyses of a Tether
    "simulate", "Solution",
    "eigenvalues", "EigenHistory", "classify",
    "critical_time", "CriticalTime", "continuum_critical_time", "converged_critical_time",
    "effective_base_tension",
    "frequency_sweep", "SweepResult",
    "compare_with_fe", "one_mode_response", "wkb",
    # planning and charts (closed-form and fast paths, SI)
    "deployment_chart", "max_safe_elevation", "required_buoyancy",
    # wind on the aerostat
    "AeroModel", "aero_model", "RepresentativeProfile", "TableProfile", "UniformWind",
    "UniformGust", "SumWind", "tip_load", "monitor_inclination",
    # closed-form references (SI; nondimensional twins named so)
    "natural_frequencies", "continuum_frequencies", "mode_shape", "static_deflection",
    "divergence_length", "fe_divergence_length",
    # low level, nondimensional (the finite-element matrices and the critical length)
    "matrices", "critical_length_nondim",
    # scenarios (the layer above the numerics)
    "Scenario", "Section", "Field", "load_scenario", "scenario_from_dict", "register_section",
    "run_scenario", "schema_markdown",
    # results
    "to_dataset", "write_netcdf", "write_csv", "read_netcdf",
    # errors
    "TetherdynError", "InputError", "ScenarioError", "IntegrationError",
    # modules
    "banded", "deployment", "fem", "model", "qep", "initial", "integrate", "stability",
    "rom", "sweep", "wind",
]
