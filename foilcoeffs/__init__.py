"""foilcoeffs: equivalent stiffness and damping of bump-foil structures.

Implements Swanson's simple bump model (Swanson 2006, "Bump Foil Damping
Using a Simplified Model", J. Tribol. 128) and turns it into equivalent
stiffness and damping tables for foil-bearing and rotordynamics codes.

SI units throughout; frequencies ``omega`` in rad/s unless a name says
``_hz``.

The sub-packages are the layers, each importing only from those below it:
:mod:`foilcoeffs.model` (force law, closed forms) -> :mod:`foilcoeffs.solvers`
(AFT, harmonic balance, continuation, time integration) -> :mod:`foilcoeffs.tables`
(grid, build, storage, lookup, bearing matrices) -> :mod:`foilcoeffs.app` (command
line, figures, benchmarks, studies).  :mod:`foilcoeffs.errors` and
:mod:`foilcoeffs._validate` sit below them all.  This module gathers the public names
(a re-export downwards, from the package to its users); the adapters
(``foilcoeffs.adapters``) use only these and the layer modules, and nothing here
imports them.
"""

from ._version import __version__
from .errors import (
    ConvergenceError,
    ConvergenceWarning,
    ExtrapolationWarning,
    FoilcoeffsError,
    InvalidCellError,
    LiftOffError,
    OutOfRangeError,
    ParameterError,
    ParameterTypeError,
    TableFormatError,
)
from .model.forcelaw import (
    NOMINAL_MASS_KG,
    BumpModel,
    loading_unloading_path,
    trace_loop,
)
from .model.coulomb import CoulombModel
from .model.closedform import (
    eq10_damping,
    eq10_damping_printed,
    energy_coefficients,
    force_driven_coefficients,
    liftoff_amplitude,
    loop_corners,
    loop_energy,
    stick_amplitude,
)
from .solvers.settings import HarmonicSettings
from .solvers.solutions import BatchSolution, HBSolution
from .solvers.harmonic import harmonic_balance, solve_amplitude_batch, solve_batch
from .solvers.continuation import arclength_response, frequency_response
from .solvers.timeint import steady_state, stuck_periodic_state, time_response
from .solvers.timeint_sweep import sine_sweep, sweep_envelope
from .solvers.rotor_system import Excitation, RotorBump, RotorSystem
from .solvers.rotor_hb import RotorHBResult, solve_rotor
from .solvers.rotor_continuation import RotorSweep, rotor_arclength, rotor_sweep
from .solvers.floquet import FloquetResult, floquet_multipliers
from .solvers.rotor_timeint import integrate_rotor
from .solvers.rotor_autonomous import AutonomousBranch, LimitCycle, amplitude_branch, solve_limit_cycle
from .tables.grid import TableGrid
from .tables.build import build_table, cross_check
from .tables.table import CoefficientTable, read_table
from .tables.bearing import support_coefficients, support_matrices
# From hardware to the model (issue 13): fits, drawing estimate, whole structure, film in series.
from .model.fit import BumpFit, fit_bump_model
from .model.fit_dynamic import fit_bump_dynamic
from .model.geometry import BumpGeometry
from .tables.structure import BearingStructure, BumpStrip, StaticState, solve_static
from .tables.structure_dynamic import StructureCoefficients, structure_coefficients
from .tables.series import bearing_with_film, bearing_with_film_consistent, series_coefficients

__all__ = [
    "__version__",
    "build_table", "cross_check", "read_table", "CoefficientTable", "TableGrid",
    "support_matrices", "support_coefficients",
    "harmonic_balance", "frequency_response", "arclength_response", "solve_batch",
    "solve_amplitude_batch", "HarmonicSettings", "HBSolution", "BatchSolution",
    "time_response", "steady_state", "sine_sweep", "sweep_envelope", "stuck_periodic_state",
    "RotorBump", "RotorSystem", "Excitation", "RotorHBResult", "solve_rotor", "RotorSweep",
    "rotor_sweep", "rotor_arclength", "FloquetResult", "floquet_multipliers", "integrate_rotor",
    "AutonomousBranch", "LimitCycle", "amplitude_branch", "solve_limit_cycle",
    "BumpModel", "CoulombModel", "NOMINAL_MASS_KG", "loading_unloading_path", "trace_loop",
    "eq10_damping", "eq10_damping_printed", "energy_coefficients", "force_driven_coefficients",
    "liftoff_amplitude", "loop_corners", "loop_energy", "stick_amplitude",
    "ConvergenceError", "ConvergenceWarning", "ExtrapolationWarning", "FoilcoeffsError", "InvalidCellError",
    "LiftOffError", "OutOfRangeError", "ParameterError", "ParameterTypeError", "TableFormatError",
    "BumpFit", "fit_bump_model", "fit_bump_dynamic", "BumpGeometry",
    "BearingStructure", "BumpStrip", "StaticState", "StructureCoefficients", "solve_static",
    "structure_coefficients", "bearing_with_film", "bearing_with_film_consistent", "series_coefficients",
]
