"""foilcoeffs: equivalent stiffness and damping of bump-foil structures.

Implements Swanson's simple bump model (Swanson 2006, "Bump Foil Damping
Using a Simplified Model", J. Tribol. 128) and turns it into equivalent
stiffness and damping tables for foil-bearing and rotordynamics codes.

SI units throughout; frequencies ``omega`` in rad/s unless a name says
``_hz``.
"""

from ._version import __version__
from .bearing import support_coefficients, support_matrices
from .build import build_table, cross_check
from .continuation import arclength_response, frequency_response
from .grid import TableGrid
from .harmonic import (BatchSolution, HBSolution, harmonic_balance, solve_amplitude_batch,
                       solve_batch)
from .settings import HarmonicSettings
from .table import CoefficientTable, read_table
from .timeint import (sine_sweep, steady_state, stuck_periodic_state, sweep_envelope,
                      time_response)
from .closedform import (
    eq10_damping,
    eq10_damping_printed,
    energy_coefficients,
    force_driven_coefficients,
    liftoff_amplitude,
    loop_corners,
    loop_energy,
    stick_amplitude,
)
from .errors import (
    ConvergenceError,
    ConvergenceWarning,
    ExtrapolationWarning,
    FoilcoeffsError,
    InvalidCellError,
    LiftOffError,
    OutOfRangeError,
    ParameterError,
    TableFormatError,
)
from .forcelaw import (
    NOMINAL_MASS_KG,
    BumpModel,
    CoulombModel,
    loading_unloading_path,
    trace_loop,
)

__all__ = [
    "__version__",
    "build_table", "cross_check", "read_table", "CoefficientTable", "TableGrid",
    "support_matrices", "support_coefficients",
    "harmonic_balance", "frequency_response", "arclength_response", "solve_batch",
    "solve_amplitude_batch", "HarmonicSettings", "HBSolution", "BatchSolution",
    "time_response", "steady_state", "sine_sweep", "sweep_envelope", "stuck_periodic_state",
    "BumpModel", "CoulombModel", "NOMINAL_MASS_KG", "loading_unloading_path", "trace_loop",
    "eq10_damping", "eq10_damping_printed", "energy_coefficients", "force_driven_coefficients",
    "liftoff_amplitude", "loop_corners", "loop_energy", "stick_amplitude",
    "ConvergenceError", "ConvergenceWarning", "ExtrapolationWarning", "FoilcoeffsError", "InvalidCellError",
    "LiftOffError", "OutOfRangeError", "ParameterError", "TableFormatError",
]
