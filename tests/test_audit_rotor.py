"""Audit of the rotor-level public API: numbers that must never come back, and clear errors.

Each test is one defect found by the audit (docs/readme/auditA.md): the input, and what the
library now does instead of returning an unflagged number or a raw numpy/scipy error.
Where a limit is asserted (the time-step bound, the peak beyond lift-off), an independent
computation shows that the limit is the real one.
"""

from __future__ import annotations

import numpy as np
import pytest

import foilcoeffs as fc
from foilcoeffs import BumpModel, ConvergenceWarning, HarmonicSettings, ParameterError
from foilcoeffs.errors import LiftOffError, ParameterTypeError
from foilcoeffs.adapters import campbell, forced, limitcycle, modal, resonance, rotor, stations
from foilcoeffs.adapters import rotor_mhb as rm
from foilcoeffs.adapters.statespace import Support
from foilcoeffs.solvers import rotor_timeint as rt
from foilcoeffs.solvers.floquet import floquet_multipliers
from foilcoeffs.solvers.rotor_continuation import rotor_arclength, rotor_sweep
from foilcoeffs.solvers.rotor_hb import solve_rotor
from foilcoeffs.solvers.rotor_system import Excitation, RotorBump, RotorSystem

MODEL = BumpModel.swanson2006()

#: Just inside the explicit stability limit the stuck rotor's y amplitude is the quasi-static
#: one, m e w^2 / (2 k1 - m w^2), to the initial transient's share (w / w_n = 0.5 %): 1 %.
QUASI_STATIC_RTOL = 1e-2
#: Just beyond the limit (660 instead of 690 steps) the run does not overflow; the stuck
#: bumps' spurious growth is caught by sliding at ~1e-6 m, 400 x the true 2e-9 m.
#: Asserted: more than 100 x, finite, i.e. a wrong number that looked valid.
WRONG_FACTOR = 100.0


def _light_rotor():
    """0.1 kg journal on 4 stuck-stiff bumps: w_max = sqrt(2 k1 / m) = 10954 rad/s."""
    bumps = [RotorBump((0, 1), a, MODEL, preload_m=2e-5, name=f"b{i}")
             for i, a in enumerate(np.deg2rad([0, 90, 180, 270]))]
    return RotorSystem(np.eye(2) * 0.1, np.zeros((2, 2)), np.zeros((2, 2)), bumps)


def _readme_rotor(damper=True):
    """The README's rigid 15 kg rotor on two 4-bump rings (100 N per bump), with its damper."""
    jr = rotor.jeffcott_rotor(15.0)
    rings = [rotor.BumpRing(("x", "y"), MODEL, 100.0, name=b) for b in "AB"]
    extra = [Support.fixed(("x", "y"), 0.0, 100.0, name="damper")] if damper else []
    return jr.supported(rings + extra)


# -- integrate_rotor: a step beyond the explicit stability limit -----------------------

def test_integrate_rotor_refuses_a_step_beyond_the_stability_limit():
    # Before: amplitude NaN, lift_off False, settled False and no message.
    s = _light_rotor()
    ex = Excitation(unbalance=((0, 1, 1e-5, 0.0),))
    with pytest.raises(ParameterError, match=r"steps_per_period = 16 is not allowed at omega = 50.0 "
                                             r"rad/s.*stability limit.*w_max = 10954.*"
                                             r"expected steps_per_period >= 690"):
        rt.integrate_rotor(s, ex, [50.0], periods=20, steps_per_period=16)
    # Independent check of the bound: w_max from the closed form sqrt(2 k1 / m).
    assert rt.max_stable_step(s) == pytest.approx(2.0 / np.sqrt(2 * MODEL.k1 / 0.1), rel=1e-12)


def test_the_stability_limit_is_the_real_one(monkeypatch):
    s = _light_rotor()
    me, w = 1e-5, 50.0
    ex = Excitation(unbalance=((0, 1, me, 0.0),))
    y_exact = me * w**2 / (2 * MODEL.k1 - 0.1 * w**2)      # stuck, quasi-static, closed form
    with pytest.warns(ConvergenceWarning, match=r"did not settle"):   # undamped: transient stays
        ok = rt.integrate_rotor(s, ex, [w], periods=4, steps_per_period=690)
    assert ok.amplitude[0, 1] == pytest.approx(y_exact, rel=QUASI_STATIC_RTOL)
    monkeypatch.setattr(rt, "_check_step", lambda *a: None)     # the old behaviour
    with pytest.warns(ConvergenceWarning, match=r"did not settle"):
        bad = rt.integrate_rotor(s, ex, [w], periods=4, steps_per_period=660)
    assert np.isfinite(bad.amplitude).all() and not bad.lift_off.any()
    assert bad.amplitude[0, 1] > WRONG_FACTOR * y_exact


def test_integrate_rotor_refuses_a_non_finite_initial_state():
    s = _light_rotor()
    ex = Excitation(unbalance=((0, 1, 1e-5, 0.0),))
    with pytest.warns(ConvergenceWarning, match=r"did not settle"):
        st = rt.integrate_rotor(s, ex, [300.0], periods=2, steps_per_period=128).state
    q = np.array(st[0])
    q[0, 0] = np.nan
    with pytest.raises(ParameterError, match=r"initial = \(q, v, nodes\) holds NaN or inf"):
        rt.integrate_rotor(s, ex, [300.0], periods=2, steps_per_period=128, initial=(q, st[1], st[2]))


def test_a_drifting_lifted_off_mass_is_not_settled():
    # A mass on one bump with no static load: one kick of the bump and it flies off at constant
    # speed.  Before: settled=True with "amplitude" 31 um, the drift per period, every period.
    # The periodic answer is the free mass F / (m w^2) = 7.4 um (closed form).
    s = _one_dof()
    w, f1 = 300.0, 10.0
    with pytest.warns(ConvergenceWarning, match=r"1 of 1 points did not settle in 40 periods .*"
                                                r"drift 6.2\de-05 m .*a bump lifted off"):
        r = rt.integrate_rotor(s, Excitation(cosine_force=[f1]), [w], periods=40, steps_per_period=64)
    free = f1 / (fc.NOMINAL_MASS_KG * w**2)
    assert r.lift_off.all() and not r.settled[0]
    assert r.drift[0] > r.amplitude[0, 0] > 2.0 * free
    # A periodic, sliding response still settles, and closes to rounding.
    ok = rt.integrate_rotor(s, Excitation(static_force=[100.0], cosine_force=[f1]), [500.0],
                            periods=100, steps_per_period=64)
    assert ok.settled[0] and ok.drift[0] <= 1e-9 * ok.amplitude[0, 0]


def test_a_diverging_run_warns():
    # Negative linear stiffness beyond the bump's k1: statically unstable, the run grows to
    # 3e134 m.  Before: only settled=False.  The MHB of the same system is flagged unstable.
    s = RotorSystem([[15.0]], [[10.0]], [[-1e7]], [RotorBump((0,), 0.0, MODEL)])
    ex = Excitation(static_force=[100.0], cosine_force=[10.0])
    with pytest.warns(ConvergenceWarning, match=r"integrate_rotor: 1 of 1 points did not settle"):
        r = rt.integrate_rotor(s, ex, [300.0], periods=20, steps_per_period=64)
    assert not r.settled[0] and r.amplitude[0, 0] > 1.0
    assert not rotor_sweep(s, ex, [300.0]).stable[0]


# -- rotor_mhb: speeds, unbalance, static force, method ---------------------------------

@pytest.mark.parametrize("speeds, exc, pattern", [
    ([], ParameterError, r"speeds = \[\] \(no speed\) is not allowed; expected at least one"),
    ("300", ParameterTypeError, r"speeds = '300' \(str\) is not allowed"),
    ([np.nan, 300.0], ParameterError, r"speeds\[0\] = nan rad/s is not allowed"),
    ([[300.0, 400.0]], ParameterError, r"speeds = an array of shape \(1, 2\) is not allowed"),
], ids=["empty", "string", "nan", "2-D"])
def test_unbalance_response_speeds(speeds, exc, pattern):
    with pytest.raises(exc, match=pattern):
        rm.unbalance_response(_readme_rotor(), {("x", "y"): 5e-4}, speeds, method="arclength"
                              if np.ndim(speeds) == 2 else "sequential")


def test_unbalance_time_response_empty_speeds():
    with pytest.raises(ParameterError, match=r"speeds = \[\] \(no speed\)"):
        rm.unbalance_time_response(_readme_rotor(), {("x", "y"): 5e-4}, [])


@pytest.mark.parametrize("unbalance, kw, exc, pattern", [
    ({"x": 1e-4}, {}, ParameterTypeError, r"unbalance key = 'x' \(str\) is not allowed; expected an "
                                          r"\(x_dof, y_dof\) pair"),
    ({("x", "y"): (1e-4, 0.0, 1.0)}, {}, ParameterTypeError,
     r"unbalance\[\('x', 'y'\)\] = \(0.0001, 0.0, 1.0\) \(tuple\) is not allowed"),
    ({("x", "y"): 1e-4}, {"static_force": "a"}, ParameterTypeError,
     r"static_force = 'a' \(str\) is not allowed"),
    ({("x", "y"): 1e-4}, {"method": "natural"}, ParameterError,
     r"method = 'natural' is not allowed; expected one of 'sequential', 'batch', 'arclength'"),
], ids=["key-not-a-pair", "value-three-entries", "static-force-string", "method"])
def test_unbalance_response_inputs(unbalance, kw, exc, pattern):
    with pytest.raises(exc, match=pattern):
        rm.unbalance_response(_readme_rotor(), unbalance, [300.0], **kw)


# -- rotor_sweep / rotor_arclength ------------------------------------------------------

def _one_dof():
    return RotorSystem([[fc.NOMINAL_MASS_KG]], [[0.0]], [[0.0]], [RotorBump((0,), 0.0, MODEL)])


def test_rotor_sweep_empty_omega():
    with pytest.raises(ParameterError, match=r"omega = an empty array of shape \(0,\) is not allowed"):
        rotor_sweep(_one_dof(), Excitation(static_force=[100.0], cosine_force=[10.0]), [])


@pytest.mark.parametrize("kw, pattern", [
    ({"step": 0.0}, r"step = 0.0 is not allowed; expected a finite real number > 0.0"),
    ({"max_step": -0.1}, r"max_step = -0.1 is not allowed"),
    ({"min_step": np.nan}, r"min_step = nan is not allowed"),
    ({"max_points": 1}, r"max_points = 1 is not allowed; expected an integer >= 2"),
    ({"fold_tolerance": -1e-4}, r"fold_tolerance = -0.0001 is not allowed"),
    ({"omega_stop": 250.0}, r"omega_stop = 250.0 rad/s is not allowed; expected a frequency "
                            r"different from omega_start = 250.0 rad/s"),
], ids=["step-0", "max_step-negative", "min_step-nan", "max_points-1", "fold_tolerance", "same-stop"])
def test_rotor_arclength_step_checks(kw, pattern):
    args = {"omega_start": 250.0, "omega_stop": 400.0, **kw}
    with pytest.raises(ParameterError, match=pattern):
        rotor_arclength(_one_dof(), Excitation(static_force=[100.0], cosine_force=[10.0]),
                        args.pop("omega_start"), args.pop("omega_stop"), stability=False, **args)


def test_rotor_arclength_warns_when_it_stops_short():
    # Before: complete=False was only stored; a sweep cut by max_points said nothing.
    ex = Excitation(static_force=[100.0], cosine_force=[10.0])
    with pytest.warns(ConvergenceWarning, match=r"rotor_arclength stopped at omega = .* after 3 "
                                                r"points, before omega_stop = 900.0 rad/s"):
        sw = rotor_arclength(_one_dof(), ex, 250.0, 900.0, max_points=3, stability=False,
                             settings=HarmonicSettings(harmonics=4))
    assert not sw.complete and len(sw.result) == 3 and sw.result.omega.max() < 900.0


# -- resonance: a peak beyond lift-off, zero force, the nonlinear check -----------------

def test_peak_beyond_lift_off_raises_instead_of_a_smaller_number():
    # Before: peak_amplitude 99.5 um at 600 rad/s, although at 500 and 550 rad/s the
    # linearised response has no amplitude below the rings' lift-off radius (112.5 um).
    rot = _readme_rotor()
    w = np.linspace(200.0, 900.0, 15)
    r = resonance.rotor_unbalance_response(rot, ("x", "y"), 5e-4, w, nonlinear=False)
    ring = rot.supports[0]
    beyond = r.sweep[r.sweep.omega.isin([500.0, 550.0])]
    assert beyond.exceeds_range.all() and (beyond.n_attracting == 0).all()
    # Independent: at 500 rad/s the response implied at 0.999 x lift-off is still larger.
    a = 0.999 * ring.liftoff_radius_m
    f = resonance.unbalance_force(rot, ("x", "y"), 5e-4, 500.0)
    assert resonance._implied_amplitude(rot, 500.0, np.array([a]), f)[0] > a
    assert not r.peak_in_range
    for attr in ("peak_amplitude", "peak_omega"):
        with pytest.raises(LiftOffError, match=r"at 2 of 15 frequencies \(500, 550 rad/s\) the "
                                               r"self-consistent response has no attracting amplitude"):
            getattr(r, attr)


def test_peak_with_no_solution_anywhere_is_not_nan():
    # Before: peak_amplitude NaN, peak_omega a raw "All-NaN slice encountered".
    r = resonance.rotor_unbalance_response(_readme_rotor(), ("x", "y"), 1e-1,
                                           np.linspace(200.0, 900.0, 4), nonlinear=False)
    with pytest.raises(LiftOffError, match=r"at 4 of 4 frequencies"):
        r.peak_omega


def test_zero_unbalance_gives_zero_response():
    # Before: a raw numpy broadcast ValueError (unbalance_kg_m = 0 is allowed, >= 0).
    r = resonance.rotor_unbalance_response(_readme_rotor(), ("x", "y"), 0.0, [300.0, 600.0],
                                           nonlinear=False)
    assert r.peak_in_range and r.peak_amplitude == 0.0
    assert (r.sweep.n_solutions == 1).all()


@pytest.mark.parametrize("call", [
    lambda: resonance.unbalance_force(_readme_rotor(), "x", 1e-4, 300.0),
    lambda: resonance.rotor_unbalance_response(_readme_rotor(), "x", 1e-4, [300.0], nonlinear=False),
], ids=["unbalance_force", "rotor_unbalance_response"])
def test_unbalance_dofs_not_a_pair(call):
    with pytest.raises(ParameterTypeError, match=r"dofs = 'x' \(str\) is not allowed; expected an "
                                                 r"\(x_dof, y_dof\) pair"):
        call()


def test_nonlinear_check_survives_a_failed_arclength_start():
    # 30 N dynamic on 10 N static: the bump lifts off every cycle.  Before: single_bump_response
    # raised ConvergenceError("... start elsewhere") and the linear answer was lost.
    w = np.array([50.0, 300.0, 600.0])
    with pytest.warns(ConvergenceWarning, match=r"nonlinear_check: no arclength curve"):
        r = resonance.single_bump_response(MODEL, 15.0, 10.0, 30.0, w, harmonics=4)
    c = r.check
    assert not c.complete and c.folds == ()
    assert len(c.comparison) == w.size and c.comparison.flagged.any()
    assert "did not cover the span" in c.summary()


def test_nonlinear_check_decreasing_frequencies_still_searches_folds():
    # Before: a decreasing omega skipped the arclength curve (no folds searched) and still
    # reported complete=True; now the curve spans min..max, as for the increasing order.
    w = np.linspace(250.0, 400.0, 7)
    up = resonance.single_bump_response(MODEL, 15.0, 100.0, 19.0, w, harmonics=4).check
    down = resonance.single_bump_response(MODEL, 15.0, 100.0, 19.0, w[::-1], harmonics=4).check
    assert up.complete and down.complete and len(up.folds) == 2
    np.testing.assert_allclose(np.sort(down.folds), np.sort(up.folds), rtol=1e-9)
    assert down.peak_amplitude == pytest.approx(up.peak_amplitude, rel=1e-9)


def test_nonlinear_check_summary_without_peaks():
    chk = resonance.rotor_unbalance_response(_readme_rotor(), ("x", "y"), 0.0, [300.0, 600.0],
                                             harmonics=4).check
    assert chk.peak_amplitude == 0.0 and np.isnan(chk.peak_error)     # before: ZeroDivisionError
    assert "peak 0 um" in chk.summary()


# -- stations / forced ----------------------------------------------------------------

@pytest.fixture(scope="module")
def eq10_table():
    return fc.read_table("tables/swanson2006_eq10.json")


def test_stuck_aware_table_refuses_negative_amplitude(eq10_table):
    # Before: a negative amplitude took the stuck branch and returned K = k1, C = 0.
    p = stations.StuckAwareTable(eq10_table)
    assert p(100.0, 0.0, 100.0) == (MODEL.k1, 0.0)       # zero amplitude is stuck, exactly
    with pytest.raises(ParameterError, match=r"amplitude_m = -1e-05 m is not allowed; expected a "
                                             r"finite real number >= 0.0 m"):
        p(100.0, -1e-5, 100.0)
    with pytest.raises(ParameterError, match=r"amplitude_m\[1\] = -inf m is not allowed"):
        p(100.0, [1e-9, -np.inf], 100.0)


@pytest.mark.parametrize("kw, pattern", [
    ({"static_load_n": [100.0, np.nan, 50.0], "angle_rad": [0.0, 2.0, 4.0]},
     r"bearing at node 0: static_load_n\[1\] = nan N is not allowed"),
    ({"static_load_n": 100.0, "angle_rad": [0.0, np.nan, 4.0]},
     r"bearing at node 0: angle_rad\[1\] = nan rad is not allowed"),
    ({"static_load_n": [1.0, 2.0], "angle_rad": [0.0, 1.0, 4.0]},
     r"static_load_n = an array of shape \(2,\) is not allowed; expected one load per angle_rad"),
], ids=["nan-load-was-dropped-silently", "nan-angle", "shape"])
def test_foil_stations_loads_and_angles(eq10_table, kw, pattern):
    with pytest.raises(ParameterError, match=pattern):
        stations.FoilStations(0, eq10_table, **kw).stations(0, 1)


def test_forced_unbalance_sweep_inputs(eq10_table):
    rot = _readme_rotor(damper=False)
    sysm = stations.supported_rotor_system(rot)
    with pytest.raises(ParameterTypeError, match=r"unbalance_kg_m = '1e-4' \(str\) is not allowed"):
        forced.unbalance_sweep(sysm, [300.0], ("x", "y"), "1e-4")
    with pytest.raises(ParameterError, match=r"phase_rad = nan rad is not allowed"):
        forced.unbalance_sweep(sysm, [300.0], ("x", "y"), 1e-4, phase_rad=np.nan)
    with pytest.raises(ParameterError, match=r"speeds_rad_s\[1\] = -1.0 rad/s is not allowed"):
        forced.unbalance_sweep(sysm, [300.0, -1.0], ("x", "y"), 1e-4)
    with pytest.raises(ParameterTypeError, match=r"dofs = 'x' \(str\) is not allowed"):
        forced.unbalance_sweep(sysm, [300.0], "x", 1e-4)
    with pytest.raises(ParameterError, match=r"force\[0\] = \(nan\+0j\) N is not allowed"):
        forced.consistent_response(sysm, 300.0, np.array([np.nan, 0.0]))


# -- modal / campbell / limitcycle ------------------------------------------------------

@pytest.mark.parametrize("mats, exc, pattern", [
    ((np.zeros((2, 2)), np.zeros((2, 2)), np.eye(2)), ParameterError, r"M \(kg\) is singular"),
    ((np.eye(2), np.zeros((2, 2)), np.eye(2) * np.nan), ParameterError, r"K\[0, 0\] = nan N/m"),
    ((np.eye(2), np.zeros((2, 3)), np.eye(2)), ParameterError, r"C = .* \(shape \(2, 3\)\) is not allowed"),
], ids=["singular-mass", "nan-stiffness", "non-square-damping"])
def test_consistent_modes_callable_matrices(mats, exc, pattern):
    # Before: raw LinAlgError / numpy concatenation errors.
    with pytest.raises(exc, match=pattern):
        modal.consistent_modes(lambda w, s: mats, 300.0)


@pytest.mark.parametrize("kw, exc, pattern", [
    ({"max_iterations": 2.5}, ParameterTypeError, r"max_iterations = 2.5 \(float\) is not allowed"),
    ({"frequency_guess_rad_s": np.nan}, ParameterError,
     r"frequency_guess_rad_s = nan rad/s is not allowed; expected a finite real number > 0.0"),
], ids=["max_iterations-float", "guess-nan-was-'needed at speed 0'"])
def test_consistent_modes_run_settings(kw, exc, pattern):
    with pytest.raises(exc, match=pattern):
        modal.consistent_modes(_readme_rotor(False), 300.0, amplitude_m=1e-5, n_modes=2, **kw)


@pytest.mark.parametrize("kw, exc, pattern", [
    ({"n_grid": 1}, ParameterError, r"n_grid = 1 is not allowed; expected an integer >= 2"),
    ({"n_grid": 2.7}, ParameterTypeError, r"n_grid = 2.7 \(float\) is not allowed"),
    ({"xtol_rad_s": -1.0}, ParameterError, r"xtol_rad_s = -1.0 rad/s is not allowed"),
    ({"speed_range_rad_s": (100.0, 1000.0, 3.0)}, ParameterError,
     r"speed_range_rad_s = \(100.0, 1000.0, 3.0\) is not allowed; expected a pair"),
], ids=["n_grid-1-returned-[]", "n_grid-float", "xtol-negative", "range-three"])
def test_critical_speeds_inputs(kw, exc, pattern):
    args = {"speed_range_rad_s": (100.0, 1000.0), **kw}
    with pytest.raises(exc, match=pattern):
        campbell.critical_speeds(_readme_rotor(False), args.pop("speed_range_rad_s"),
                                 amplitude_m=1e-5, **args)


def test_critical_speeds_warn_on_lost_grid_points(monkeypatch):
    # A mode that fails on part of the bracketing grid used to be skipped silently there.
    real = modal.consistent_modes

    def flaky(system, speed, **kw):
        out = real(system, speed, **kw)
        if speed > 500.0:
            out = modal.ModalResult(out.speed_rad_s, tuple(
                modal.replace(m, converged=False, message="forced failure") for m in out.modes))
        return out
    monkeypatch.setattr(campbell, "consistent_modes", flaky)
    with pytest.warns(ConvergenceWarning, match=r"critical_speeds: .* did not converge \(first: "
                                                r"mode 0 at .* forced failure\)"):
        campbell.critical_speeds(_readme_rotor(False), (100.0, 2000.0), amplitude_m=1e-5,
                                 n_modes=2, n_grid=6)


def test_campbell_speeds_string():
    with pytest.raises(ParameterTypeError, match=r"speeds_rad_s = '300' \(str\) is not allowed"):
        campbell.campbell(_readme_rotor(False), "300", amplitude_m=1e-5)


def test_growth_rates_max_iter():
    with pytest.raises(ParameterError, match=r"max_iter = 0 is not allowed; expected an integer >= 1"):
        limitcycle.growth_rates(limitcycle.validation_rotor(1e6), [1e-6], max_iter=0)


def test_predict_limit_cycle_warns_on_non_converged_scan(monkeypatch):
    real = limitcycle.growth_rates

    def unconverged(*a, **kw):
        df = real(*a, **kw)
        df["converged"] = False
        return df
    monkeypatch.setattr(limitcycle, "growth_rates", unconverged)
    with pytest.warns(ConvergenceWarning, match=r"predict_limit_cycle: the whirl-frequency fixed "
                                                r"point did not converge at 12 of 12 radii"):
        limitcycle.predict_limit_cycle(limitcycle.validation_rotor(1e6), n_radii=12)


# -- floquet / Excitation -----------------------------------------------------------------

def test_floquet_harmonics_mismatch():
    s = _one_dof()
    r = solve_rotor(s, Excitation(static_force=[100.0], cosine_force=[10.0]), [300.0],
                    settings=HarmonicSettings(harmonics=8))
    with pytest.raises(ParameterError, match=r"settings.harmonics = 4 is not allowed for a result "
                                             r"solved with 8 harmonics"):
        floquet_multipliers(s, r, HarmonicSettings(harmonics=4))
    assert floquet_multipliers(s, r, HarmonicSettings(harmonics=8)).stable.all()


def test_excitation_refuses_boolean_dofs():
    with pytest.raises(ParameterError, match=r"unbalance DOFs must be two distinct indices"):
        Excitation(unbalance=((True, 0, 1e-4, 0.0),))


# -- whirl_hb / forced results / autonomous guesses ---------------------------------------

def test_limit_cycles_prediction_type():
    # Before: AttributeError 'int' object has no attribute 'status'.
    with pytest.raises(ParameterTypeError, match=r"prediction = 3 \(int\) is not allowed; expected a "
                                                 r"LimitCyclePrediction"):
        from foilcoeffs.adapters import whirl_hb
        whirl_hb.limit_cycles(limitcycle.validation_rotor(1e6), prediction=3)


def test_unbalance_sweep_amplitude_which():
    # Before: any value other than "max" silently meant "min".
    sw = forced.UnbalanceSweep(np.array([300.0]), (forced.ForcedPoint(300.0, (), ()),), ())
    assert np.isnan(sw.amplitude(0, "min")).all()
    with pytest.raises(ParameterError, match=r"which = 'mean' is not allowed; expected one of 'max', 'min'"):
        sw.amplitude(0, "mean")


def test_autonomous_complex_guess_must_be_finite():
    from foilcoeffs.solvers.rotor_autonomous import solve_limit_cycle
    s = RotorSystem(np.eye(2), np.zeros((2, 2)), np.zeros((2, 2)),
                    [RotorBump((0, 1), a, MODEL, 2e-5) for a in (0.0, np.pi / 2, np.pi, 1.5 * np.pi)])
    kd = np.array([[0.0, 1e6], [-1e6, 0.0]])
    with pytest.raises(ParameterError, match=r"initial\[1\] = \(nan\+0j\) m is not allowed"):
        solve_limit_cycle(s, kd, np.array([1e-6 + 0j, np.nan + 0j]), 3000.0)


def test_self_consistent_response_force_must_be_finite():
    # Before: a NaN force looked like lift-off at the first grid amplitude: no solution, no message.
    rot = _readme_rotor()
    with pytest.raises(ParameterError, match=r"force\[0\] at omega = 300.0 rad/s = \(nan\+0j\) N "
                                             r"is not allowed"):
        resonance.self_consistent_response(rot, np.array([np.nan, 0.0]), [300.0],
                                           np.geomspace(1e-7, 1e-4, 20))


def test_initial_state_harmonics_mismatch():
    s = _one_dof()
    r = solve_rotor(s, Excitation(static_force=[100.0], cosine_force=[10.0]), [300.0],
                    settings=HarmonicSettings(harmonics=8))
    with pytest.raises(ParameterError, match=r"settings.harmonics = 4 is not allowed for a result "
                                             r"solved with 8 harmonics"):
        rt.initial_state(s, r, HarmonicSettings(harmonics=4))
    q, v, nodes = rt.initial_state(s, r)
    assert np.isfinite(q).all() and np.isfinite(v).all()
