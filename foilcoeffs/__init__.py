"""foilcoeffs: equivalent stiffness and damping of bump-foil structures.

Implements Swanson's simple bump model (Swanson 2006, "Bump Foil Damping
Using a Simplified Model", J. Tribol. 128) and turns it into equivalent
stiffness and damping tables for foil-bearing and rotordynamics codes.

SI units throughout; frequencies ``omega`` in rad/s unless a name says
``_hz``.
"""

from ._version import __version__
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
    "BumpModel", "CoulombModel", "NOMINAL_MASS_KG", "loading_unloading_path", "trace_loop",
    "eq10_damping", "eq10_damping_printed", "energy_coefficients", "force_driven_coefficients",
    "liftoff_amplitude", "loop_corners", "loop_energy", "stick_amplitude",
    "ConvergenceWarning", "ExtrapolationWarning", "FoilcoeffsError", "InvalidCellError",
    "LiftOffError", "OutOfRangeError", "ParameterError", "TableFormatError",
]
