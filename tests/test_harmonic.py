"""Harmonic balance (Swanson 2006, Eq. 5-9) against independent computations.

Oracles: finite differences of the AFT (Jacobian), the plain per-point
implementation in ``foilcoeffs.solvers.baseline`` (scipy root, FFT, literal Eq. 4
loop), the exact linear response in the stuck regime, the closed-form
force-driven loop (the massless MHB's limit for many harmonics), and
8 against 4 harmonics.
"""

import numpy as np
import pytest

from foilcoeffs import BumpModel, NOMINAL_MASS_KG, ParameterError, force_driven_coefficients
from foilcoeffs.solvers.baseline import baseline_harmonic_balance, baseline_sweep
from foilcoeffs.solvers.continuation import arclength_response, frequency_response
from foilcoeffs.solvers.harmonic import (HarmonicSettings, aft, harmonic_balance, solve_amplitude_batch,
                                 solve_batch)

NOMINAL = BumpModel.swanson2006()
M = NOMINAL_MASS_KG
SWEEP = np.linspace(50.0, 900.0, 171)

#: Central differences of a piecewise-linear map are exact unless a sample
#: changes branch inside +/- h; with h = 1e-12 m that is rare, and rounding
#: of G (~1e-16 * 100 N / 1e-12 m) leaves ~1e-7 relative.
JACOBIAN_RTOL = 1e-6

#: Two converged solutions of the same equations (tolerance 1e-9 of the load,
#: over stiffness ~1e6 N/m) agree to ~1e-9 of the static deflection.
SAME_SOLUTION_RTOL = 1e-6

#: 4 against 8 harmonics at the peak: the README claims 0.018 % (measured 0.01800 %); the
#: bound keeps a margin of 0.007 % for another BLAS or summation order, and is 40x tighter
#: than the 1 % target of the original issue.
TRUNCATION_TARGET = 2.5e-4

#: The amplitude equation is solved to the Newton tolerance (1e-9 of the
#: force scale over k1 a), i.e. about 1e-9 of the amplitude.
AMPLITUDE_CONSTRAINT_RTOL = 1e-8

#: Largest K or C error at 16 harmonics against the exact harmonic-force
#: loop (measured 0.4 %; the 1/n trend from 2 harmonics predicts ~1 %).
TRUNCATION_16_HARMONICS = 0.02

#: Linear interpolation of the arclength points (up to ~2 rad/s apart on a
#: curve of slope ~1 um per rad/s near the corners) onto the natural sweep.
ARCLENGTH_INTERP_RTOL = 0.02


def _random_coefficients(rng, n, b):
    z = np.zeros((b, 2 * n + 1))
    z[:, 0] = rng.uniform(2e-5, 1e-4, b)
    z[:, 1:3] = rng.normal(scale=2e-5, size=(b, 2))
    z[:, 3:] = rng.normal(scale=2e-6, size=(b, 2 * n - 2))
    return z


@pytest.mark.parametrize("n, samples", [(1, 16), (4, 256), (6, 128)], ids=["n1", "n4", "n6"])
def test_analytic_jacobian_matches_finite_differences(n, samples):
    rng = np.random.default_rng(n)
    st = HarmonicSettings(harmonics=n, samples=samples)
    z = _random_coefficients(rng, n, 12)
    z[0, 0] = 1e-6          # a point with lift-off samples
    z[1, 1:] *= 1e-3        # a point that never slides
    out = aft(NOMINAL, z, st)
    h = 1e-12
    J = np.empty_like(out.J)
    for i in range(z.shape[1]):
        zp, zm = z.copy(), z.copy()
        zp[:, i] += h
        zm[:, i] -= h
        J[:, :, i] = (aft(NOMINAL, zp, st, False).G - aft(NOMINAL, zm, st, False).G) / (2 * h)
    scale = np.abs(J).max(axis=(1, 2), keepdims=True)
    np.testing.assert_allclose(out.J / scale, J / scale, atol=JACOBIAN_RTOL)


def test_fd_jacobian_fallback_solves_the_same_point():
    a = harmonic_balance(NOMINAL, M, 100.0, 10.0, 520.0)
    b = harmonic_balance(NOMINAL, M, 100.0, 10.0, 520.0,
                         settings=HarmonicSettings(jacobian="fd", tolerance=1e-8))
    assert a.converged and b.converged
    np.testing.assert_allclose(a.coefficients, b.coefficients, rtol=0,
                               atol=SAME_SOLUTION_RTOL * a.coefficients[0])


def test_later_settling_cycles_agree():
    rng = np.random.default_rng(4)
    z = _random_coefficients(rng, 4, 20)
    g = [aft(NOMINAL, z, HarmonicSettings(settle_cycles=s), False).G for s in (1, 2, 3)]
    np.testing.assert_array_equal(g[0], g[1])
    np.testing.assert_array_equal(g[1], g[2])


#: Relative perturbation of the baseline's start away from our solution, so
#: that agreement means both solvers find the same point on their own.
BASELINE_START_PERTURBATION = 0.3


@pytest.mark.parametrize("omega", [100.0, 480.0, 520.0, 600.0, 850.0],
                         ids=["stuck-low", "onset", "peak", "sliding", "stuck-high"])
def test_matches_independent_baseline(omega):
    sol = harmonic_balance(NOMINAL, M, 100.0, 10.0, omega)
    rng = np.random.default_rng(int(omega))
    start = sol.coefficients.copy()
    start[1:] *= 1 + BASELINE_START_PERTURBATION * rng.uniform(-1, 1, start.size - 1)
    z_ref, _, ok = baseline_harmonic_balance(NOMINAL, M, 100.0, 10.0, omega, initial=start)
    assert ok and sol.converged
    np.testing.assert_allclose(sol.coefficients, z_ref, rtol=0,
                               atol=SAME_SOLUTION_RTOL * sol.coefficients[0])


def test_stuck_regime_is_exactly_linear():
    """Below the stick force the response is the linear one with stiffness k1."""
    omega, f1 = 200.0, 5.0
    sol = harmonic_balance(NOMINAL, M, 100.0, f1, omega)
    assert sol.stuck and sol.converged and not sol.lift_off
    assert sol.coefficients[1] == pytest.approx(f1 / (NOMINAL.k1 - M * omega**2), rel=SAME_SOLUTION_RTOL)
    assert sol.friction_amplitude == 0.0
    assert sol.phase_deg == pytest.approx(0.0, abs=1e-9)   # deg; exactly in phase when stuck


def test_truncation_4_vs_8_harmonics_at_peak():
    df4 = frequency_response(NOMINAL, M, 100.0, 10.0, SWEEP, method="batch")
    df8 = frequency_response(NOMINAL, M, 100.0, 10.0, SWEEP, harmonics=8, samples=512, method="batch")
    assert df4.converged.all() and df8.converged.all()
    assert df4.amplitude.max() == pytest.approx(df8.amplitude.max(), rel=TRUNCATION_TARGET)


def test_massless_mhb_converges_to_force_driven_loop():
    """Massless MHB tends to the exact harmonic-force loop as harmonics grow."""
    f0 = np.array([50.0, 100.0, 300.0])
    amp = np.array([2e-5, 3e-5, 6e-5])
    k_ref, c_ref, _ = force_driven_coefficients(NOMINAL, f0, amp, 100.0)
    errs = []
    for n, N in [(2, 128), (4, 256), (8, 512), (16, 1024)]:
        sol = solve_amplitude_batch(NOMINAL, 0.0, f0, amp, 100.0,
                                    settings=HarmonicSettings(harmonics=n, samples=N))
        assert sol.converged.all() and not sol.lift_off.any() and not sol.stuck.any()
        np.testing.assert_allclose(sol.amplitude, amp, rtol=AMPLITUDE_CONSTRAINT_RTOL)
        k, c = sol.equivalent_coefficients()
        errs.append(max(np.abs(k / k_ref - 1).max(), np.abs(c / c_ref - 1).max()))
    assert all(a > b for a, b in zip(errs, errs[1:])), errs
    # Truncation errors of a loop with slope jumps fall roughly like 1/n.
    assert errs[-1] < TRUNCATION_16_HARMONICS


def test_lift_off_is_a_flag_not_an_error():
    sol = harmonic_balance(NOMINAL, M, 100.0, 30.0, 245.0)
    assert sol.lift_off
    df = frequency_response(NOMINAL, M, 100.0, 30.0, np.array([240.0, 245.0, 250.0]))
    assert df.lift_off.any()


def test_sweep_columns_and_methods_agree():
    df_s = frequency_response(NOMINAL, M, 100.0, 10.0, SWEEP)
    df_b = frequency_response(NOMINAL, M, 100.0, 10.0, SWEEP, method="batch")
    for col in ["omega", "amplitude", "friction_amplitude", "phase_deg", "residual", "converged",
                "lift_off", "X0", "Xc1", "Xs1", "Xc4", "Xs4"]:
        assert col in df_s.columns
    assert df_s.converged.all() and df_b.converged.all()
    # The nominal case has a unique solution (Swanson: up and down sweeps agree).
    np.testing.assert_allclose(df_s.amplitude, df_b.amplitude, rtol=SAME_SOLUTION_RTOL)
    # Phase passes 90 degrees through resonance and ends near 180.
    assert df_s.phase_deg.iloc[0] < 5 and df_s.phase_deg.iloc[-1] > 175


@pytest.mark.slow
def test_naive_fd_sweep_stalls_where_ours_and_arclength_pass():
    """400 N / 5 N: the paper's FD-Jacobian sweep fails near 615 rad/s."""
    amp_b, ok_b = baseline_sweep(NOMINAL, M, 400.0, 5.0, SWEEP)
    failed = SWEEP[~ok_b]
    assert np.any((failed > 595) & (failed < 625))
    df = frequency_response(NOMINAL, M, 400.0, 5.0, SWEEP)
    assert df.converged.all()
    arc = arclength_response(NOMINAL, M, 400.0, 5.0, 50.0, 900.0)
    assert arc.attrs["complete"] and arc.converged.all()
    # The arclength curve passes through the natural sweep's points.
    on = (df.omega > 600) & (df.omega < 660)
    interp = np.interp(df.omega[on], arc.omega, arc.amplitude)
    np.testing.assert_allclose(interp, df.amplitude[on], rtol=ARCLENGTH_INTERP_RTOL)


def test_arclength_reports_folds():
    """Even the default (coarse) step finds the two folds of the 100 N / 19 N S-curve, and only
    those (the fold-stability tests are in test_truncation.py)."""
    arc = arclength_response(NOMINAL, M, 100.0, 19.0, 50.0, 900.0)
    assert arc.attrs["complete"]
    assert len(arc.attrs["folds"]) == 2
    assert all(abs(w - 316.0) < 0.5 for w in arc.attrs["folds"])   # README: "near 316 rad/s"
    assert arc.fold.sum() == len(arc.attrs["folds"])


@pytest.mark.parametrize("kwargs, match", [
    (dict(mass=0.0), r"mass = 0.0 kg is not allowed; expected a finite real number > 0.0 kg"),
    (dict(mass=-1.0), r"mass = -1.0 kg is not allowed"),
    (dict(static_load=-5.0), r"static_load = -5.0 N is not allowed"),
    (dict(static_load=np.nan), r"static_load = nan N is not allowed; expected a finite"),
    (dict(dynamic_load=-1.0), r"dynamic_load = -1.0 N is not allowed"),
    (dict(dynamic_load=np.inf), r"dynamic_load = inf N is not allowed; expected a finite"),
    (dict(omega=0.0), r"omega = 0.0 rad/s is not allowed; expected a finite real number > 0.0 rad/s"),
    (dict(omega=-3.0), r"omega = -3.0 rad/s is not allowed"),
    (dict(harmonics=0), r"harmonics = 0 is not allowed; expected an integer in \[1, "),
    (dict(samples=8), r"samples = 8 is not allowed; expected an integer in \[10, 1048576\]"),
], ids=["mass-zero", "mass-negative", "F0-negative", "F0-nan", "F1-negative", "F1-inf",
        "omega-zero", "omega-negative", "harmonics", "samples"])
def test_bad_input(kwargs, match):
    args = dict(mass=M, static_load=100.0, dynamic_load=10.0, omega=300.0)
    args.update(kwargs)
    with pytest.raises(ParameterError, match=match):
        harmonic_balance(NOMINAL, **args)


def test_bad_settings_and_initial():
    with pytest.raises(ParameterError, match="jacobian = 'numeric' is not allowed; expected one of 'analytic', 'fd'"):
        HarmonicSettings(jacobian="numeric")
    with pytest.raises(ParameterError, match=r"initial must have shape \(9,\)"):
        harmonic_balance(NOMINAL, M, 100.0, 10.0, 300.0, initial=np.zeros(5))
    with pytest.raises(ParameterError, match="static_load has shape \\(2,\\), dynamic_load has shape \\(3,\\).*not allowed together"):
        solve_batch(NOMINAL, M, [100.0, 200.0], [1.0, 2.0, 3.0], 300.0)
