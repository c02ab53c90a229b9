"""tetherdyn: dynamics and deployment stability of tethered aerostats."""

from . import banded, deployment, fem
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
from .system import TABLE1, System, table1

__version__ = "0.1.0"

__all__ = [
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
    "continuum_frequencies",
    "natural_frequencies",
    "mode_shape",
    "static_deflection",
    "divergence_length",
    "fe_divergence_length",
    "TetherdynError",
    "InputError",
    "ScenarioError",
    "IntegrationError",
]
