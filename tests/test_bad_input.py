"""Bad input over the public API and the CLI (property-based, hypothesis).

Every public callable is described once by a valid call and the kind of each argument
("> 0", ">= 0", "finite", an integer range, a model, a path, ...).  Hypothesis then replaces one
argument by a bad value of its kind -- a wrong type (string, boolean, ``None``, complex, an
array where a scalar belongs), NaN or infinity, a negative or zero number, an empty or ragged
array -- and checks that the library refuses it with a ``ValueError``/``TypeError``-family
error of its own (:class:`foilcoeffs.FoilcoeffsError`) whose message names the argument, shows
the value and says what is allowed.  Separate properties cover mismatched shapes, misspelt
keywords and the command line (exit code != 0, no traceback).
"""

from __future__ import annotations

import contextlib
import io
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import foilcoeffs as fc
from foilcoeffs import FoilcoeffsError, ParameterTypeError
from foilcoeffs.adapters import (describing, limitcycle, resonance, ross_bearing, ross_providers, rotor,
                                 statespace, whirl)
from foilcoeffs.app import cli
from foilcoeffs.tables.table import _closed_form_table

MODEL = fc.BumpModel.swanson2006()
TABLE = _closed_form_table(MODEL, [50.0, 100.0, 200.0], np.geomspace(1e-6, 2e-5, 4), [100.0, 200.0])
NL = describing.BumpNonlinearity(MODEL, 147.0)
ROTOR = limitcycle.validation_rotor(0.0)

#: Examples per parametrised case: the bad-value sets are small, so a dozen draws per case
#: cover each kind several times while the whole module stays at a few seconds.
EXAMPLES = 12
FAST = settings(max_examples=EXAMPLES, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])

# -- bad values by kind ----------------------------------------------------------------------

_NOT_REAL = [None, "1e-5", "x", True, False, 1 + 2j, np.complex128(3j), object(), b"1", {"a": 1}]
_NOT_ARRAY = [None, "1e-5", True, 1 + 2j, ["1", "2"], [None, 1.0], np.array([1 + 1j]),
              [[1.0], [1.0, 2.0]], object()]
_NONFINITE = [math.nan, math.inf, -math.inf]
negative = st.floats(max_value=-1e-300, allow_nan=False, allow_infinity=False)


def bad_values(kind: str):
    """Strategy of values that an argument of ``kind`` must refuse (``?``: None is allowed)."""
    if kind.endswith("?"):
        return bad_values(kind[:-1]).filter(lambda v: v is not None)
    scalar_kind = kind.split(":")[0]
    is_array = kind.endswith(":array")
    wrong_type = st.sampled_from(_NOT_ARRAY if is_array else
                                 _NOT_REAL + [[1.0, 2.0], np.ones(2)])
    if scalar_kind == "pos":
        out = st.one_of(wrong_type, st.sampled_from(_NONFINITE + [0.0, -0.0]), negative)
    elif scalar_kind == "nonneg":
        out = st.one_of(wrong_type, st.sampled_from(_NONFINITE), negative)
    elif scalar_kind == "real":
        out = st.one_of(wrong_type, st.sampled_from(_NONFINITE))
    elif scalar_kind == "frac":          # [0, 1)
        out = st.one_of(wrong_type, st.sampled_from(_NONFINITE + [1.0, 2.0]), negative)
    elif scalar_kind.startswith("int>="):
        low = int(scalar_kind[5:])
        out = st.one_of(st.sampled_from([None, "4", True, 4.0, 1 + 0j, [4]]),
                        st.integers(max_value=low - 1).filter(lambda v: v > -10**6))
    elif scalar_kind == "object":
        out = st.sampled_from([None, "x", 1.0, [1.0], object()])
    elif scalar_kind == "axis":
        out = st.one_of(st.sampled_from(_NOT_ARRAY + [[], [[1.0]], [2.0, 1.0], [1.0, 1.0]]),
                        st.sampled_from(_NONFINITE + [0.0]).map(lambda v: [1.0, v]),
                        negative.map(lambda v: [v, 1.0]))
    elif scalar_kind == "path":
        out = st.sampled_from([None, 1.0, "", True, b"\x00"])
    elif scalar_kind == "optpath":        # None is the default (no checkpoint)
        out = st.sampled_from([1.0, "", True, b"\x00", ["x"]])
    else:                                 # pragma: no cover - a typo in the table below
        raise AssertionError(kind)
    if is_array and scalar_kind in ("pos", "nonneg", "real"):
        # numbers go in as one bad element of an otherwise valid array
        out = out.map(lambda v: v if not isinstance(v, float) else [1.0, v])
    return out


def _value_shown(value) -> list[str]:
    """Spellings of ``value`` any one of which the message must contain."""
    if isinstance(value, np.ndarray) and value.dtype.kind == "f":
        return [repr(value)[:12]] + [repr(v) for v in value.tolist()]
    if isinstance(value, list) and all(isinstance(v, float) for v in value):
        return [repr(value)[:12]] + [repr(v) for v in value]
    if isinstance(value, float):
        return [repr(value), repr(abs(value)) if value == 0 else repr(value)]
    if isinstance(value, (bool, int)) and not isinstance(value, np.integer):
        return [repr(value), str(value)]
    out = [repr(value)[:12], type(value).__name__, "array", "shape", "empty"]
    if isinstance(value, list):
        for item in value:
            out += [repr(item)[:12], type(item).__name__]
    return out


def check_refusal(exc: BaseException, name: str, value):
    """The error is the library's, a ValueError/TypeError, and names argument, value, range."""
    assert isinstance(exc, FoilcoeffsError), f"{type(exc).__name__} from deep inside: {exc}"
    assert isinstance(exc, (ValueError, TypeError))
    msg = str(exc)
    assert name in msg, f"message does not name {name!r}: {msg}"
    assert any(s in msg for s in _value_shown(value)), f"message does not show {value!r}: {msg}"
    assert any(w in msg for w in ("expected", "allowed", "range", "must")), msg
    wrong_kind = (value is None or type(value) is object
                  or isinstance(value, (str, bytes, bool, np.bool_, complex, np.complexfloating, dict)))
    if wrong_kind and value != "":
        # a value of the wrong kind is a TypeError too (ParameterTypeError), not only a ValueError
        assert isinstance(exc, ParameterTypeError), f"{type(exc).__name__}: {msg}"


# -- the public API, one valid call each ---------------------------------------------------------
#  (label, callable, valid keyword arguments, {argument: kind}, name shown in the message)

A = ":array"
CASES = [
    ("BumpModel", fc.BumpModel, dict(k1=6e6, k2=1e6, gamma_mu=0.22),
     {"k1": "pos", "k2": "pos", "gamma_mu": "frac"}),
    ("CoulombModel", fc.CoulombModel, dict(stiffness=1e6, slip_force=10.0),
     {"stiffness": "pos", "slip_force": "nonneg"}),
    ("BumpModel.force", lambda x1, x2_initial: MODEL.force(x1, x2_initial),
     dict(x1=[1e-6, 2e-6], x2_initial=0.0), {"x1": "real" + A, "x2_initial": "real"}),
    ("loading_unloading_path", fc.loading_unloading_path, dict(peak_displacement=1e-5, samples=20),
     {"peak_displacement": "pos", "samples": "int>=2"}),
    ("trace_loop", fc.trace_loop, dict(model=MODEL, displacement=[1e-6, 2e-6], offset=0.0),
     {"model": "object", "displacement": "real" + A, "offset": "real"}),
    ("stick_amplitude", fc.stick_amplitude, dict(model=MODEL, static_load=100.0),
     {"model": "object", "static_load": "pos"}),
    ("liftoff_amplitude", fc.liftoff_amplitude, dict(model=MODEL, static_load=100.0),
     {"model": "object", "static_load": "pos"}),
    ("loop_corners", fc.loop_corners, dict(model=MODEL, static_load=100.0, amplitude=1e-5),
     {"model": "object", "static_load": "pos", "amplitude": "nonneg"}),
    ("loop_energy", fc.loop_energy, dict(model=MODEL, static_load=100.0, amplitude=1e-5),
     {"model": "object", "static_load": "pos" + A, "amplitude": "nonneg" + A}),
    ("eq10_damping", fc.eq10_damping, dict(model=MODEL, static_load=100.0, amplitude=1e-5, omega=300.0),
     {"model": "object", "static_load": "pos", "amplitude": "nonneg", "omega": "pos" + A}),
    ("eq10_damping_printed", fc.eq10_damping_printed,
     dict(model=MODEL, static_load=100.0, amplitude=1e-5, omega=300.0),
     {"model": "object", "static_load": "pos", "amplitude": "pos", "omega": "pos"}),
    ("energy_coefficients", fc.energy_coefficients,
     dict(model=MODEL, static_load=100.0, amplitude=1e-5, omega=300.0),
     {"model": "object", "static_load": "pos", "amplitude": "nonneg" + A, "omega": "pos"}),
    ("force_driven_coefficients", fc.force_driven_coefficients,
     dict(model=MODEL, static_load=100.0, amplitude=1e-5, omega=300.0),
     {"model": "object", "static_load": "pos", "amplitude": "nonneg", "omega": "pos"}),
    ("HarmonicSettings", fc.HarmonicSettings, dict(harmonics=4, samples=64),
     {"harmonics": "int>=1", "samples": "int>=10", "max_iterations": "int>=1", "tolerance": "pos"}),
    ("harmonic_balance", fc.harmonic_balance,
     dict(model=MODEL, mass=0.05, static_load=100.0, dynamic_load=10.0, omega=300.0),
     {"model": "object", "mass": "pos", "static_load": "pos", "dynamic_load": "nonneg",
      "omega": "pos"}),
    ("solve_batch", fc.solve_batch,
     dict(model=MODEL, mass=0.05, static_load=100.0, dynamic_load=10.0, omega=300.0),
     {"model": "object", "mass": "nonneg", "static_load": "pos" + A, "dynamic_load": "nonneg",
      "omega": "pos" + A, "settings": "object"}),
    ("solve_amplitude_batch", fc.solve_amplitude_batch,
     dict(model=MODEL, mass=0.0, static_load=100.0, amplitude=1e-5, omega=300.0),
     {"model": "object", "mass": "nonneg", "static_load": "pos", "amplitude": "pos" + A,
      "omega": "pos", "settings": "object"}),
    ("frequency_response", fc.frequency_response,
     dict(model=MODEL, mass=0.05, static_load=100.0, dynamic_load=10.0, omega=[200.0, 300.0]),
     {"model": "object", "mass": "pos", "static_load": "pos", "dynamic_load": "nonneg",
      "omega": "pos" + A}),
    ("arclength_response", fc.arclength_response,
     dict(model=MODEL, mass=0.05, static_load=100.0, dynamic_load=10.0, omega_start=200.0,
          omega_stop=300.0),
     {"mass": "pos", "static_load": "pos", "dynamic_load": "nonneg", "omega_start": "pos",
      "omega_stop": "pos"}),
    ("time_response", fc.time_response,
     dict(model=MODEL, mass=0.05, static_load=100.0, dynamic_load=10.0, omega=300.0, t_end=0.01),
     {"model": "object", "mass": "pos", "static_load": "nonneg", "dynamic_load": "nonneg",
      "omega": "pos", "t_end": "pos", "steps_per_cycle": "int>=16"}),
    ("steady_state", fc.steady_state,
     dict(model=MODEL, mass=0.05, static_load=100.0, dynamic_load=10.0, omega=300.0),
     {"model": "object", "mass": "pos", "omega": "pos" + A, "cycles": "int>=5"}),
    ("sine_sweep", fc.sine_sweep,
     dict(model=MODEL, mass=0.05, static_load=100.0, dynamic_load=10.0, omega_start=200.0,
          omega_end=300.0, duration=0.05),
     {"model": "object", "mass": "pos", "omega_start": "pos", "omega_end": "pos", "duration": "pos"}),
    ("sweep_envelope", fc.sweep_envelope, dict(result=None), {"result": "object"}),
    ("stuck_periodic_state", fc.stuck_periodic_state,
     dict(model=MODEL, mass=0.05, static_load=100.0, dynamic_load=1.0, omega=300.0),
     {"model": "object", "mass": "pos", "omega": "pos"}),
    ("TableGrid", fc.TableGrid, dict(frequency_hz=[10.0], amplitude_m=[1e-6], static_load_n=[100.0]),
     {"frequency_hz": "axis", "amplitude_m": "axis", "static_load_n": "axis"}),
    ("build_table", fc.build_table,
     dict(model=MODEL, frequency_hz=[10.0], amplitude_m=[1e-6], static_load_n=[100.0],
          method="eq10", progress=False),
     {"model": "object", "frequency_hz": "axis", "amplitude_m": "axis", "static_load_n": "axis",
      "jobs": "int>=1", "chunk_loads": "int>=1", "executor": "object?", "checkpoint": "optpath",
      "settings": "object?"}),
    ("read_table", fc.read_table, dict(path=None), {"path": "path"}),
    ("CoefficientTable.lookup", TABLE.lookup,
     dict(frequency_hz=100.0, amplitude_m=5e-6, static_load_n=150.0),
     {"frequency_hz": "pos" + A, "amplitude_m": "pos", "static_load_n": "pos"}),
    ("support_matrices", fc.support_matrices,
     dict(table=TABLE, angle_rad=[0.0, 2.0], static_load_n=150.0, amplitude_m=5e-6, frequency_hz=80.0),
     {"table": "object", "angle_rad": "real" + A, "static_load_n": "pos", "amplitude_m": "pos",
      "frequency_hz": "pos"}),
    ("support_coefficients", fc.support_coefficients,
     dict(table=TABLE, static_load_n=150.0, amplitude_m=5e-6, frequency_hz=80.0),
     {"table": "object", "static_load_n": "pos", "amplitude_m": "pos", "frequency_hz": "pos"}),
    # adapters
    ("BumpNonlinearity", describing.BumpNonlinearity, dict(model=MODEL, static_load=147.0),
     {"model": "object", "static_load": "pos", "length_scale": "pos", "force_scale": "pos",
      "amplitude": "nonneg"}),
    ("BumpNonlinearity.coefficients", lambda A, omega: NL.coefficients(A, omega),
     dict(A=10.0, omega=500.0), {"A": "nonneg", "omega": "pos"}),
    ("numerical_describing_function", describing.numerical_describing_function,
     dict(nonlinearity=NL, amplitudes=[10.0], num_points=64),
     {"nonlinearity": "object", "amplitudes": "pos" + A, "num_points": "int>=8"}),
    ("negative_damping_plant", describing.negative_damping_plant,
     dict(mass=1.0, negative_damping=10.0), {"mass": "pos", "negative_damping": "nonneg"}),
    ("jeffcott_rotor", rotor.jeffcott_rotor, dict(disk_mass_kg=15.0),
     {"disk_mass_kg": "pos", "journal_mass_kg": "nonneg", "shaft_damping_n_s_per_m": "nonneg"}),
    ("BumpRing", rotor.BumpRing, dict(dofs=("x", "y"), model=MODEL, static_load_n=100.0),
     {"model": "object", "static_load_n": "pos", "n_bumps": "int>=3", "angle0_rad": "real"}),
    ("validation_rotor", limitcycle.validation_rotor, dict(k_xy_n_per_m=0.0),
     {"k_xy_n_per_m": "real", "disk_mass_kg": "pos", "static_load_n": "pos", "n_bumps": "int>=3"}),
    ("growth_rates", limitcycle.growth_rates, dict(rotor=ROTOR, radii_m=[1e-6, 2e-6]),
     {"radii_m": "pos" + A}),
    ("predict_limit_cycle", limitcycle.predict_limit_cycle, dict(rotor=ROTOR, radii_m=[1e-6, 2e-6]),
     {"radii_m": "axis?"}),
    ("simulate_whirl", whirl.simulate_whirl,
     dict(rotor=ROTOR, duration_s=0.001, initial_radius_m=1e-6),
     {"duration_s": "pos", "initial_radius_m": "pos", "steps_per_period": "int>=8"}),
    ("amplitude_grid", resonance.amplitude_grid, dict(model=MODEL, static_load_n=100.0, n=20),
     {"model": "object", "static_load_n": "pos", "n": "int>=2"}),
    ("cross_coupling", statespace.cross_coupling,
     dict(dof_names=("x", "y"), pairs=[("x", "y")], k_xy=1e5), {"k_xy": "real"}),
    ("Support.fixed", statespace.Support.fixed, dict(dofs=("x", "y"), stiffness=1e6, damping=10.0),
     {"stiffness": "real" + A, "damping": "real" + A}),
    ("statespace", statespace.statespace, dict(mass=np.eye(2), damping=np.zeros((2, 2)), stiffness=np.eye(2)),
     {"mass": "object", "damping": "object", "stiffness": "object", "speed_rad_s": "real"}),
    ("SupportedRotor.assemble", lambda frequency_hz, amplitude_m: ROTOR.assemble(frequency_hz, amplitude_m),
     dict(frequency_hz=100.0, amplitude_m=1e-6), {"frequency_hz": "nonneg?", "amplitude_m": "nonneg?"}),
    ("call_provider", statespace.call_provider,
     dict(provider=statespace.ClosedFormProvider(MODEL), frequency_hz=100.0, amplitude_m=1e-6,
          static_load_n=100.0),
     {"provider": "object", "frequency_hz": "nonneg" + A, "amplitude_m": "nonneg" + A,
      "static_load_n": "pos" + A}),
    ("ClosedFormProvider", statespace.ClosedFormProvider, dict(model=MODEL), {"model": "object"}),
    ("mode_eigenvalues", limitcycle.mode_eigenvalues, dict(rotor=ROTOR, radius_m=1e-6),
     {"radius_m": "pos"}),
    ("unbalance_force", resonance.unbalance_force,
     dict(rotor=limitcycle.validation_rotor(0.0), dofs=("x", "y"), unbalance_kg_m=1e-4, omega=100.0),
     {"unbalance_kg_m": "nonneg", "omega": "nonneg"}),
    ("single_bump_response", resonance.single_bump_response,
     dict(model=MODEL, mass_kg=0.05, static_load_n=100.0, dynamic_load_n=10.0, omega=[200.0, 300.0]),
     {"model": "object", "mass_kg": "pos", "static_load_n": "pos", "dynamic_load_n": "pos",
      "omega": "pos" + A}),
    ("constant_provider", ross_providers.constant_provider, dict(K=np.eye(2), C=np.eye(2)),
     {"K": "real" + A, "C": "real" + A}),
    ("table_provider", ross_providers.table_provider,
     dict(table=TABLE, angle_rad=[0.0, 2.0], static_load_n=150.0, amplitude_m=5e-6),
     {"table": "object", "angle_rad": "real" + A, "static_load_n": "pos", "amplitude_m": "pos"}),
    ("isotropic_table_provider", ross_providers.isotropic_table_provider,
     dict(table=TABLE, static_load_n=150.0, amplitude_m=5e-6),
     {"table": "object", "static_load_n": "pos", "amplitude_m": "pos"}),
    ("closed_form_provider", ross_providers.closed_form_provider,
     dict(model=MODEL, static_load_n=100.0, amplitude_m=1e-6),
     {"model": "object", "static_load_n": "pos", "amplitude_m": "nonneg"}),
]


@pytest.mark.parametrize("label, func, valid, kinds", CASES, ids=[c[0] for c in CASES])
def test_bad_argument_is_refused_with_a_clear_message(label, func, valid, kinds):
    @FAST
    @given(data=st.data())
    def run(data):
        name = data.draw(st.sampled_from(sorted(kinds)), label="argument")
        value = data.draw(bad_values(kinds[name]), label="value")
        kw = dict(valid, **{name: value})
        with pytest.raises((ValueError, TypeError)) as info:
            func(**kw)
        check_refusal(info.value, name, value)
    run()


# -- the cases of the audit (issue 14), one by one -------------------------------------------------

AUDIT = [
    ("BumpModel-str", lambda: fc.BumpModel("6e6", 1e6, 0.22), ParameterTypeError, r"k1 = '6e6' \(str\)"),
    ("BumpModel-bool", lambda: fc.BumpModel(True, 1e6, 0.22), ParameterTypeError, r"k1 = True \(bool\)"),
    ("eq10-str", lambda: fc.eq10_damping(MODEL, 100.0, "1e-5", 300.0), ParameterTypeError,
     r"amplitude = '1e-5' \(str\) is not allowed; expected finite real numbers >= 0.0 m"),
    ("lookup-str", lambda: TABLE.lookup("120", 5e-6, 150.0), ParameterTypeError, r"frequency_hz = '120' \(str\)"),
    ("lookup-complex", lambda: TABLE.lookup(np.array([120 + 50j]), 5e-6, 150.0), ParameterTypeError,
     r"frequency_hz = an array of complex numbers is not allowed"),
    ("lookup-None", lambda: TABLE.lookup(None, 5e-6, 150.0), ParameterTypeError, r"frequency_hz = None"),
    ("hb-array-F0", lambda: fc.harmonic_balance(MODEL, 15.0, [100.0, 120.0], 10.0, 515.0), ParameterTypeError,
     r"static_load = \[100.0, 120.0\] \(list\) is not allowed; .*not an array of shape \(2,\)"),
    ("hb-array-F1", lambda: fc.harmonic_balance(MODEL, 15.0, 100.0, [10.0, 20.0], 515.0), ParameterTypeError,
     r"dynamic_load = "),
    ("hb-array-omega", lambda: fc.harmonic_balance(MODEL, 15.0, 100.0, 10.0, np.array([515.0, 600.0])),
     ParameterTypeError, r"omega = "),
    ("printed-negative", lambda: fc.eq10_damping_printed(MODEL, 100.0, -1e-5, 300.0), fc.ParameterError,
     r"amplitude = -1e-05 m is not allowed; expected finite real numbers > 0.0 m"),
    ("printed-omega0", lambda: fc.eq10_damping_printed(MODEL, 100.0, 1e-5, 0.0), fc.ParameterError,
     r"omega = 0.0 rad/s is not allowed"),
    ("eq10-None", lambda: fc.eq10_damping(None, 100.0, 1e-5, 300.0), ParameterTypeError, r"model = None"),
    ("energy-str", lambda: fc.energy_coefficients("x", 100.0, 1e-5, 300.0), ParameterTypeError, r"model = 'x'"),
    ("build-None", lambda: fc.build_table(None, [10.0], [1e-6], [100.0]), ParameterTypeError, r"model = None"),
    ("support-None", lambda: fc.support_matrices(None, [0.0], 100.0, 5e-6, 80.0), ParameterTypeError,
     r"table = None"),
    ("read-None", lambda: fc.read_table(None), ParameterTypeError, r"path = None"),
    ("support-methd", lambda: fc.support_matrices(TABLE, [0.0], 100.0, 5e-6, 80.0, methd="pchip"),
     ParameterTypeError, r"keyword 'methd'.*did you mean 'method'"),
    ("force-empty", lambda: MODEL.force([]), fc.ParameterError, r"x1 = an array of shape \(0,\) is not allowed"),
    ("eq10-shapes", lambda: fc.eq10_damping(MODEL, [100.0, 200.0], [1e-5, 2e-5, 3e-5], 300.0), fc.ParameterError,
     r"static_load has shape \(2,\), amplitude has shape \(3,\)"),
    ("energy-shapes", lambda: fc.energy_coefficients(MODEL, 100.0, [1e-5, 2e-5], [1.0, 2.0, 3.0]),
     fc.ParameterError, r"amplitude has shape \(2,\), omega has shape \(3,\)"),
    ("cross_check-str", lambda: fc.cross_check("a", TABLE), ParameterTypeError, r"mhb = 'a' \(str\)"),
    ("load_json-None", lambda: statespace.load_json(None), ParameterTypeError, r"path = None"),
    ("save_json-None", lambda: statespace.save_json(None, "x.json"), ParameterTypeError, r"assembly = None"),
    ("save_mat-empty", lambda: statespace.save_mat(ROTOR.assemble(100.0, 1e-6), ""), fc.ParameterError,
     r"path = '' \(an empty path\) is not allowed"),
    ("bearing_from_table-None", lambda: ross_bearing.bearing_from_table(0, None, 100.0, 1e-6),
     ParameterTypeError, r"table = None"),
]


@pytest.mark.parametrize("label, call, error, match", AUDIT, ids=[a[0] for a in AUDIT])
def test_audit_cases(label, call, error, match):
    with pytest.raises(error, match=match):
        call()


# -- shapes, empty arrays, keywords ---------------------------------------------------------------

SHAPED = [
    ("eq10_damping", lambda a, b: fc.eq10_damping(MODEL, a, b, 300.0), ("static_load", "amplitude")),
    ("energy_coefficients", lambda a, b: fc.energy_coefficients(MODEL, 100.0, a, b), ("amplitude", "omega")),
    ("loop_energy", lambda a, b: fc.loop_energy(MODEL, a, b), ("static_load", "amplitude")),
    ("solve_batch", lambda a, b: fc.solve_batch(MODEL, 0.0, a, 1.0, b), ("static_load", "omega")),
    ("lookup", lambda a, b: TABLE.lookup(a, b, 150.0), ("frequency_hz", "amplitude_m")),
    ("support_matrices", lambda a, b: fc.support_matrices(TABLE, np.zeros(b.size), a, 5e-6, 80.0),
     ("static_load_n", "angle_rad")),
]


@pytest.mark.parametrize("label, call, names", SHAPED, ids=[s[0] for s in SHAPED])
def test_mismatched_shapes_name_both_arguments(label, call, names):
    @FAST
    @given(n=st.integers(2, 5), m=st.integers(2, 5))
    def run(n, m):
        if n == m:
            m = n + 1
        base = {"static_load": 150.0, "amplitude": 5e-6, "omega": 300.0, "frequency_hz": 100.0,
                "amplitude_m": 5e-6, "static_load_n": 150.0, "angle_rad": 0.0}
        a = np.full(n, base[names[0]])
        b = np.full(m, base[names[1]])
        with pytest.raises(fc.ParameterError) as info:
            call(a, b)
        msg = str(info.value)
        assert names[0] in msg and names[1] in msg, msg
        assert f"({n},)" in msg or f"({m},)" in msg or f"has {n} stations" in msg, msg
    run()


EMPTY = [
    ("BumpModel.force", lambda: MODEL.force([]), "x1"),
    ("solve_batch", lambda: fc.solve_batch(MODEL, 0.0, [], 1.0, 300.0), "static_load"),
    ("solve_amplitude_batch", lambda: fc.solve_amplitude_batch(MODEL, 0.0, 100.0, [], 300.0), "amplitude"),
    ("frequency_response", lambda: fc.frequency_response(MODEL, 0.05, 100.0, 10.0, []), "omega"),
    ("steady_state", lambda: fc.steady_state(MODEL, 0.05, 100.0, 10.0, []), "omega"),
    ("TableGrid", lambda: fc.TableGrid([], [1e-6], [1.0]), "frequency_hz"),
    ("support_matrices", lambda: fc.support_matrices(TABLE, [], 150.0, 5e-6, 80.0), "angle_rad"),
    ("support_matrices-f", lambda: fc.support_matrices(TABLE, [0.0], 150.0, 5e-6, []), "frequency_hz"),
    ("numerical_describing_function", lambda: describing.numerical_describing_function(NL, []),
     "amplitudes"),
    ("growth_rates", lambda: limitcycle.growth_rates(ROTOR, []), "radii_m"),
]


@pytest.mark.parametrize("label, call, name", EMPTY, ids=[e[0] for e in EMPTY])
def test_empty_arrays_are_refused(label, call, name):
    with pytest.raises(fc.ParameterError, match=rf"{name}.* is not allowed; expected|{name} must"):
        call()


KEYWORDS = [
    ("support_matrices", lambda **kw: fc.support_matrices(TABLE, [0.0], 150.0, 5e-6, 80.0, **kw)),
    ("support_coefficients", lambda **kw: fc.support_coefficients(TABLE, 150.0, 5e-6, 80.0, **kw)),
    ("lookup", lambda **kw: TABLE.lookup(100.0, 5e-6, 150.0, **kw)),
    ("eq10_damping", lambda **kw: fc.eq10_damping(MODEL, 100.0, 1e-5, 300.0, **kw)),
    ("build_table", lambda **kw: fc.build_table(MODEL, [10.0], [1e-6], [100.0], method="eq10",
                                                progress=False, **kw)),
]


@pytest.mark.parametrize("label, call", KEYWORDS, ids=[k[0] for k in KEYWORDS])
def test_misspelt_keywords_are_refused_by_name(label, call):
    @FAST
    @given(word=st.sampled_from(["methd", "bound", "invalid_", "omega_hz", "Method", "on_liftoff"]))
    def run(word):
        with pytest.raises(TypeError, match=rf"'{word}'"):
            call(**{word: "linear"})
    run()


def test_choice_arguments_name_the_allowed_values():
    for call, name in [(lambda v: TABLE.lookup(100.0, 5e-6, 150.0, method=v), "method"),
                       (lambda v: TABLE.lookup(100.0, 5e-6, 150.0, bounds=v), "bounds"),
                       (lambda v: fc.eq10_damping(MODEL, 100.0, 1e-5, 300.0, on_lift_off=v), "on_lift_off"),
                       (lambda v: fc.build_table(MODEL, [10.0], [1e-6], [100.0], method=v), "method")]:
        for v in ("zzz", None, 3, ["linear"]):
            with pytest.raises((ValueError, TypeError), match=rf"{name} = .* is not allowed; expected one of"):
                call(v)


def test_checkpoint_pointing_at_a_file(tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    with pytest.raises(fc.ParameterError, match=r"checkpoint = .*afile' is not allowed; expected a directory"):
        fc.build_table(MODEL, [10.0], [1e-6], [100.0], method="eq10", progress=False, checkpoint=f)


def test_eq10_with_a_mass_is_refused():
    with pytest.raises(fc.ParameterError, match=r"mass = 0\.5 kg is not allowed; expected 0\.0 kg with method='eq10'"):
        fc.build_table(MODEL, [10.0], [1e-6], [100.0], method="eq10", mass=0.5, progress=False)


# -- the command line -----------------------------------------------------------------------------

def _cli(argv):
    """Run ``foilcoeffs.app.cli.main`` in-process: (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = cli.main(argv)
        except SystemExit as exc:          # argparse refuses unknown options and bad types
            rc = exc.code
    return rc, out.getvalue(), err.getvalue()


CLI_CASES = [
    ["build", "--scheduler", "zzz://x", "--method", "eq10", "--quiet"],
    ["build", "--method", "eq10", "--mass", "0.5", "--quiet"],
    ["build", "--out", "", "--method", "eq10", "--quiet"],
    ["build", "--method", "mhb", "--mass=-1", "--quiet"],
    ["build", "--method", "mhb", "--mass", "nan", "--quiet"],
    ["build", "--harmonics", "0", "--quiet"],
    ["build", "--jobs", "0", "--quiet"],
    ["build", "--samples", "x", "--quiet"],
    ["build", "--frequency-hz", "nan:10:3", "--quiet"],
    ["build", "--amplitude-m", "1e-6:1e-7:3", "--quiet"],
    ["build", "--static-load-n", "a,b", "--quiet"],
    ["build", "--k1=-5", "--quiet"],
    ["build", "--gamma-mu", "1.5", "--quiet"],
    ["build", "--formats", "xml", "--quiet"],
    ["build", "--methd", "eq10"],
    ["point", "--frequency-hz", "0", "--amplitude-m", "1e-6", "--static-load-n", "100"],
    ["point", "--frequency-hz", "100", "--amplitude-m", "inf", "--static-load-n", "100"],
    ["point", "--frequency-hz", "100", "--amplitude-m", "1e-6", "--static-load-n", "-1"],
    ["point", "--frequency-hz", "100", "--amplitude-m", "1e-6", "--static-load-n", "100", "--mass", "-1"],
    ["plot", "--out", "", "--table", "x"],
    ["bench", "--quick", "--json", ""],
    ["bench", "--quick", "--json", "/nonexistent/dir/rows.json"],
    ["plot", "--table", "/nonexistent/table.csv", "--out", "OUT"],
    ["zzz"],
]


@pytest.mark.parametrize("argv", CLI_CASES, ids=[" ".join(a)[:40] for a in CLI_CASES])
def test_cli_refuses_without_traceback(argv, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = [a.replace("OUT", str(tmp_path / "figs")) for a in argv]
    if argv[0] == "build" and "--out" not in argv:
        argv += ["--out", str(tmp_path / "tables")]
    rc, out, err = _cli(argv)
    assert rc not in (0, None), (argv, out, err)
    assert "Traceback" not in err and "Traceback" not in out
    assert "error" in err.lower(), err


def test_cli_point_at_a_tiny_amplitude_prints_the_exact_stuck_answer():
    # issue 14: 1e-30 m printed K = 2.66e15 N/m, flagged stuck and converged
    rc, out, err = _cli(["point", "--frequency-hz", "100", "--amplitude-m", "1e-30",
                         "--static-load-n", "100"])
    assert rc == 0, err
    mhb = [line for line in out.splitlines() if line.startswith("MHB path")][0]
    assert "K = 6e+06 N/m, C = 0 N*s/m; stuck" in mhb


@settings(max_examples=20, deadline=None, derandomize=True)
@given(value=st.one_of(st.sampled_from(["nan", "inf", "-inf", "0", "-1", "x", "", "1e400"]),
                       st.floats(max_value=-1e-300, allow_nan=False, allow_infinity=False).map(repr)))
def test_cli_point_refuses_every_bad_number(value):
    rc, out, err = _cli(["point", "--frequency-hz", "100", f"--amplitude-m={value}",
                         "--static-load-n", "100"])
    assert rc == 2 and "Traceback" not in err
    assert "amplitude" in err


# -- numbers that must never come back -------------------------------------------------------------

@settings(max_examples=300, deadline=None, derandomize=True)
@given(f0=st.floats(1.0, 1e3), omega=st.floats(1e-3, 1e4), ulps=st.integers(1, 64))
def test_no_negative_damping_just_above_the_stick_amplitude(f0, omega, ulps):
    """Near ``nextafter(stick amplitude)`` the closed forms cancel; C >= 0 and K <= k1 anyway."""
    x = float(fc.stick_amplitude(MODEL, f0))
    for _ in range(ulps):
        x = np.nextafter(x, np.inf)
    assert fc.eq10_damping(MODEL, f0, x, omega) >= 0.0
    assert fc.loop_energy(MODEL, f0, x) >= 0.0
    k, c = fc.energy_coefficients(MODEL, f0, x, omega)
    assert c >= 0.0 and k <= MODEL.k1
    k, c, _ = fc.force_driven_coefficients(MODEL, f0, x, omega)
    assert c >= 0.0 and k <= MODEL.k1


def test_reported_negative_damping_point():
    # the point from the audit (issue 14): -2.2e-6 N*s/m before the clamp
    assert fc.eq10_damping(MODEL, 8.628601556773885, 3.1638205708170917e-07,
                           0.001002384062440763) >= 0.0


@pytest.mark.parametrize("mass", [0.0, 0.5], ids=["massless", "mass"])
@pytest.mark.parametrize("amplitude", [1e-300, 1e-30, 1e-12, "threshold"],
                         ids=["1e-300", "1e-30", "1e-12", "threshold"])
def test_mhb_at_or_below_the_stick_amplitude_is_exactly_stuck(amplitude, mass):
    loads = np.array([10.0, 100.0, 500.0])
    a = fc.stick_amplitude(MODEL, loads) if amplitude == "threshold" else np.full(3, amplitude)
    sol = fc.solve_amplitude_batch(MODEL, mass, loads, a, 100.0)
    k, c = sol.equivalent_coefficients()
    assert sol.stuck.all() and sol.converged.all() and not sol.lift_off.any()
    assert (k == MODEL.k1).all() and (c == 0.0).all()
    # the excitation is the linear spring's (independent: k1 - M omega^2 times the amplitude)
    np.testing.assert_allclose(sol.excitation[:, 0], (MODEL.k1 - mass * 100.0**2) * a, rtol=1e-15)


@pytest.mark.parametrize("mass", [0.0, 0.5], ids=["massless", "mass"])
def test_mhb_just_above_the_stick_amplitude_is_still_physical(mass):
    # 2,000 random points from 1e-16 to 1e-4 relative above the threshold: before the clamp
    # a few percent of them gave K a few ulps above k1
    rng = np.random.default_rng(14)
    loads = rng.uniform(5.0, 600.0, 2000)
    a = fc.stick_amplitude(MODEL, loads) * (1.0 + 10.0 ** rng.uniform(-16, -4, loads.size))
    sol = fc.solve_amplitude_batch(MODEL, mass, loads, a, rng.uniform(10.0, 1e4, loads.size))
    k, c = sol.equivalent_coefficients()
    assert sol.converged.all()
    assert (c >= 0.0).all() and (k <= MODEL.k1).all()


def test_extrapolation_never_leaves_the_physical_range():
    t = _closed_form_table(MODEL, [50.0, 100.0], np.geomspace(4e-6, 8e-6, 3), [100.0, 200.0])
    f = np.array([60.0, 60.0, 60.0, 1e4])
    a = np.array([1e-8, 5e-6, 1e-4, 5e-6])
    s = np.array([150.0, 1e3, 150.0, 10.0])
    with pytest.warns(fc.ExtrapolationWarning):
        k, c = t.lookup(f, a, s, bounds="extrapolate", invalid="nan")
    ok = np.isfinite(k)
    lo = min(MODEL.loading_stiffness, MODEL.unloading_stiffness)
    assert ok.any()
    assert (c[ok] >= 0.0).all() and (k[ok] >= lo).all() and (k[ok] <= MODEL.k1).all()


def test_extrapolated_negative_damping_is_clamped_with_a_warning():
    # Far above the amplitude axis, linear extrapolation of C*omega in ln(amplitude) goes negative.
    t = _closed_form_table(MODEL, [50.0, 100.0], np.geomspace(4e-6, 2e-5, 4), [100.0, 200.0])
    with pytest.warns(fc.ExtrapolationWarning) as rec:
        k, c = t.lookup(60.0, 1e-3, 200.0, bounds="extrapolate")
    assert any("clamped" in str(w.message) for w in rec)
    assert c >= 0.0 and min(MODEL.loading_stiffness, MODEL.unloading_stiffness) <= k <= MODEL.k1


def test_undamped_rotor_without_cross_coupling_is_neutral():
    p = limitcycle.predict_limit_cycle(limitcycle.validation_rotor(0.0))
    assert p.status == "neutral", p.message
    assert math.isnan(p.radius_m)
    # the independent check: the largest growth rate really is zero to rounding at small radius
    lam = limitcycle.mode_eigenvalues(ROTOR, 1e-7)
    assert np.nanmax(np.abs(lam.real)) <= limitcycle.NEUTRAL_RTOL * np.nanmax(np.abs(lam.imag))
