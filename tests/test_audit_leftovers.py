"""Items the two audits of 15 Dec left open (audit C): each with the check that was missing.

Before each fix the input below gave a number that reads as a result (a
-3e-49 log dec, fewer modes than asked, a NaN stiffness, a 126 m bump
deflection) or numpy's own message; now it is neutral, refused or flagged.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import foilcoeffs as fc
from foilcoeffs import BumpModel, ExtrapolationWarning, HarmonicSettings, ParameterError
from foilcoeffs.adapters import campbell, modal, rotor
from foilcoeffs.adapters.supports import ClosedFormProvider, ProviderSupport, call_provider
from foilcoeffs.app import cli
from foilcoeffs.errors import OutOfRangeError
from foilcoeffs.solvers.rotor_continuation import rotor_sweep
from foilcoeffs.solvers.rotor_system import Excitation, RotorBump, RotorSystem
from foilcoeffs.solvers.settings import MAX_SAMPLES
from foilcoeffs.solvers.truncation import level_settings
from foilcoeffs.tables.structure import PLAUSIBLE_DEFLECTION_FRACTION, BearingStructure, solve_static

MODEL = BumpModel.swanson2006()
#: The log dec of a damped mode is the same formula on the same eigenvalue: only the
#: eigen-solver's rounding (~1e-15 relative) separates the two computations.
LOG_DEC_RTOL = 1e-12
#: A stuck (sub-stick) tip amplitude for 100 N bumps: gamma_mu F0 / k1 is about 1e-6 m.
STUCK_AMPLITUDE_M = 1e-9


def _undamped_rotor():
    """15 kg rigid rotor on two stuck 4-bump rings, no damper: two neutral whirl modes."""
    jr = rotor.jeffcott_rotor(15.0)
    return jr.supported([rotor.BumpRing(("x", "y"), MODEL, 100.0, name=b) for b in "AB"])


def _state_eigenvalues(m, c, k):
    """Independent eigenvalues of ``M q'' + C q' + K q = 0`` (numpy on the first-order form)."""
    n = m.shape[0]
    mi = np.linalg.inv(m)
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-mi @ k, -mi @ c]])
    ev = np.linalg.eigvals(a)
    ev = ev[ev.imag > 0.1]
    return ev[np.argsort(ev.imag)]


# -- 1. neutral modes: log dec exactly 0, not a rounding "instability" -----------------------

def test_undamped_stuck_rotor_is_neutral_not_unstable():
    res = modal.consistent_modes(_undamped_rotor(), 300.0, amplitude_m=STUCK_AMPLITUDE_M, n_modes=2)
    assert res.converged.all()
    # The eigen-solver leaves a rounding residue in Re(lambda) (before: log dec -3.2e-49) ...
    lam = res.eigenvalues
    assert np.all(np.abs(lam.real) <= modal.NEUTRAL_RTOL * np.abs(lam))
    # ... which is now exactly neutral: log dec and damping ratio 0.0, not negative.
    assert np.all(res.log_dec == 0.0) and not np.any(np.signbit(res.log_dec))
    assert np.all(res.damping_ratio == 0.0) and not np.any(np.signbit(res.damping_ratio))
    assert not np.any(res.log_dec < 0.0)                      # nothing reads as unstable
    cb = campbell.campbell(_undamped_rotor(), [300.0, 600.0], amplitude_m=STUCK_AMPLITUDE_M, n_modes=2)
    assert np.all(cb.log_dec == 0.0) and np.all(cb.damping_ratio == 0.0)


def test_a_damped_mode_keeps_its_log_dec():
    rng = np.random.default_rng(3)
    m = np.diag([2.0, 3.0, 1.5])
    a = rng.normal(size=(3, 3))
    k = 1e6 * (a @ a.T + 3 * np.eye(3))
    c = 5.0 * np.eye(3) + 2.0 * np.diag([1.0, 0.0, 3.0])
    res = modal.consistent_modes(lambda w, s: (m, c, k), 0.0, frequency_guess_rad_s=500.0, n_modes=3)
    ref = _state_eigenvalues(m, c, k)
    expected = -2.0 * np.pi * ref.real / np.abs(ref.imag)
    assert np.all(expected > 1e-4)                         # real damping, far above NEUTRAL_RTOL
    np.testing.assert_allclose(res.log_dec, expected, rtol=LOG_DEC_RTOL, atol=0.0)
    np.testing.assert_allclose(res.damping_ratio, -ref.real / np.abs(ref), rtol=LOG_DEC_RTOL, atol=0.0)
    # An unstable mode (negative damping) is still reported as one.
    assert float(modal.log_dec(1.0 + 100.0j)) == pytest.approx(-2.0 * np.pi / 100.0, rel=1e-15)


# -- 2. n_modes above the modes the system has ------------------------------------------------

def test_more_modes_than_the_system_has_are_refused():
    r = _undamped_rotor()
    # Independent count: whirl eigenvalues of the stuck system at speed 0.
    mats = modal.system_matrices(r, amplitude_m=STUCK_AMPLITUDE_M)(300.0, 0.0)
    n = _state_eigenvalues(*mats).size
    assert n == 2
    with pytest.raises(ParameterError, match=rf"n_modes = 5 is not allowed: the system has {n} whirl "
                                             rf"modes .* expected an integer in \[1, {n}\]"):
        modal.consistent_modes(r, 300.0, amplitude_m=STUCK_AMPLITUDE_M, n_modes=5)
    with pytest.raises(ParameterError, match=r"n_modes = 3 is not allowed"):
        campbell.campbell(r, [300.0], amplitude_m=STUCK_AMPLITUDE_M, n_modes=3)
    # Not given: the lowest up to DEFAULT_N_MODES, here all of them.
    assert len(modal.consistent_modes(r, 300.0, amplitude_m=STUCK_AMPLITUDE_M).modes) == n
    assert len(modal.consistent_modes(r, 300.0, amplitude_m=STUCK_AMPLITUDE_M, n_modes=n).modes) == n


# -- 3. what a coefficient provider returns is checked where it is consumed ---------------------

def _bad(k, c):
    return lambda f, a, s: (np.full(np.shape(f), k, dtype=float), np.full(np.shape(f), c, dtype=float))


@pytest.mark.parametrize("k, c, what", [(np.nan, 1.0, "a non-finite coefficient"),
                                        (1e6, np.inf, "a non-finite coefficient"),
                                        (1e6, -2.0, "negative damping")],
                         ids=["nan_stiffness", "inf_damping", "negative_damping"])
def test_a_provider_returning_nan_inf_or_negative_damping_is_refused(k, c, what):
    sup = ProviderSupport(("x",), _bad(k, c), 100.0, name="front")
    with pytest.raises(ParameterError, match=rf"coefficient provider .*\(support 'front'\) returned {what}: "
                                             rf"K = {k!r} N/m, C = {c!r} N\*s/m at frequency 50\.0 Hz, "
                                             r"amplitude 1e-05 m, static load 100\.0 N"):
        sup.evaluate(50.0, 1e-5)
    with pytest.raises(ParameterError, match=r"at frequency 50\.0 Hz, amplitude 1e-05 m.*\(3 of 3 points\)"):
        sup.blocks(50.0, [1e-5, 2e-5, 3e-5])


def test_one_bad_point_of_a_vectorised_provider_is_named():
    def prov(f, a, s):
        c = np.where(np.asarray(a) > 2.5e-5, -1e-3, 10.0)
        return np.full(np.shape(a), 1e6), c
    with pytest.raises(ParameterError, match=r"negative damping: K = 1000000\.0 N/m, C = -0\.001 N\*s/m "
                                             r"at frequency 20\.0 Hz, amplitude 3e-05 m.*\(1 of 3 points\)"):
        call_provider(prov, 20.0, [1e-5, 2e-5, 3e-5], 100.0)


def test_a_ring_provider_with_negative_damping_stops_the_modal_analysis():
    # Before: the modes were computed with C < 0 (a "growing" whirl); a NaN K crashed in LAPACK.
    good = ClosedFormProvider(MODEL)

    def negative(f, a, s):
        k, c = good(f, a, s)
        return k, np.asarray(c) - 1.0
    jr = rotor.jeffcott_rotor(15.0)
    r = jr.supported([rotor.BumpRing(("x", "y"), MODEL, 100.0, name="A", provider=negative)])
    with pytest.raises(ParameterError, match=r"\(ring 'A'\) returned negative damping: K = 6000000\.0 N/m, "
                                             r"C = -1\.0 N\*s/m at frequency 47\.746\d* Hz, amplitude 1e-09 m"):
        modal.consistent_modes(r, 300.0, amplitude_m=STUCK_AMPLITUDE_M, n_modes=2)


def test_nan_in_both_coefficients_still_marks_lift_off():
    # ClosedFormProvider(on_lift_off="nan") marks a lifted point with NaN in K and C; the
    # amplitude scans rely on it, so it passes.  Lift-off: amplitude above F0 / k_loading.
    a_lift = 100.0 / MODEL.loading_stiffness
    k, c = call_provider(ClosedFormProvider(MODEL, on_lift_off="nan"), 50.0, [1e-6, 2 * a_lift], 100.0)
    assert np.isfinite(k[0]) and np.isfinite(c[0]) and np.isnan(k[1]) and np.isnan(c[1])


# -- 4. rotor_sweep: a speed that does not fit omega -----------------------------------------

def test_rotor_sweep_speed_of_the_wrong_shape():
    bumps = [RotorBump((0, 1), a, MODEL, preload_m=2e-5, name=f"b{i}")
             for i, a in enumerate(np.deg2rad([0, 90, 180, 270]))]
    s = RotorSystem(np.eye(2) * 0.1, np.zeros((2, 2)), np.zeros((2, 2)), bumps)
    ex = Excitation(unbalance=((0, 1, 1e-5, 0.0),))
    with pytest.raises(ParameterError, match=r"speed has shape \(2,\), omega has shape \(3,\): not allowed "
                                             r"together; expected a scalar or an array of shape \(3,\) "
                                             r"\(rad/s\)"):
        rotor_sweep(s, ex, [100.0, 200.0, 300.0], speed=[100.0, 200.0])


# -- 5. an upper bound on the AFT samples ------------------------------------------------------

def test_samples_have_an_upper_bound():
    assert MAX_SAMPLES == 2 ** 20
    with pytest.raises(ParameterError, match=r"samples = 1048577 is not allowed; expected an integer "
                                             r"in \[10, 1048576\]"):
        HarmonicSettings(samples=MAX_SAMPLES + 1)
    assert HarmonicSettings(samples=MAX_SAMPLES).samples == MAX_SAMPLES
    # Scaled levels: unchanged below the bound (256 x 8 / 4), capped at it above.
    assert level_settings(HarmonicSettings(), 8).samples == 512
    auto = HarmonicSettings(harmonics="auto", samples=2 ** 19, max_harmonics=64)
    assert level_settings(auto, 128).samples == MAX_SAMPLES


def test_cli_samples_beyond_the_bound(tmp_path, capsys):
    assert cli.main(["build", "--method", "mhb", "--samples", "1000000000", "--frequency-hz", "5,50",
                     "--amplitude-m", "1e-6:1e-4:4", "--static-load-n", "20,400", "--quiet",
                     "--no-checkpoint", "--out", str(tmp_path)]) == 2
    assert "samples = 1000000000 is not allowed; expected an integer in [10, 1048576]" in capsys.readouterr().err


# -- 6. static deflections past any bump ---------------------------------------------------------

def test_implausible_static_deflection_is_flagged():
    s = BearingStructure.ring(30, MODEL, radius_m=0.025, axial_length_m=0.04)
    with pytest.warns(UserWarning, match=r"load_n = \(0\.0, -1000000000\.0\) N deflects bump \d+ .* by "
                                         r"12\d\.\d+ m, more than 0\.1 x radius_m = 0\.0025.* m.*give "
                                         r"max_deflection_m"):
        st = solve_static(s, (0.0, -1e9))
    assert st.deflection_m.max() > PLAUSIBLE_DEFLECTION_FRACTION * s.radius_m
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        st = solve_static(s, (0.0, -432.0))                 # the README load: 55 um, no warning
    assert 54e-6 < st.deflection_m.max() < 56e-6
    bounded = BearingStructure.ring(30, MODEL, radius_m=0.025, axial_length_m=0.04, max_deflection_m=5e-4)
    with pytest.raises(ParameterError, match=r"past its max_deflection_m = 0\.0005 m"):
        solve_static(bounded, (0.0, -1e9))


def test_cli_bearing_warns_about_the_audit_load(capsys):
    with pytest.warns(UserWarning, match=r"deflects bump \d+ .* by 126\.\d+ m, more than 0\.1 x radius_m"):
        assert cli.main(["bearing", "--load-n", "0,-1e9"]) == 0
    assert "journal displacement" in capsys.readouterr().out


# -- 7. units in the lookup range messages ------------------------------------------------------

@pytest.fixture(scope="module")
def table():
    return fc.build_table(MODEL, frequency_hz=[10.0, 100.0], amplitude_m=[1e-6, 1e-5],
                          static_load_n=[50.0, 100.0], method="eq10", progress=False)


@pytest.mark.parametrize("point, msg", [
    ((500.0, 5e-6, 70.0), r"frequency_hz = 500\.0 Hz is outside the table range \[10\.0, 100\.0\] Hz"),
    ((50.0, 5e-5, 70.0), r"amplitude_m = 5e-05 m is outside the table range \[1e-06, 1e-05\] m"),
    ((50.0, 5e-6, 700.0), r"static_load_n = 700\.0 N is outside the table range \[50\.0, 100\.0\] N"),
], ids=["Hz", "m", "N"])
def test_out_of_range_messages_give_the_unit(table, point, msg):
    with pytest.raises(OutOfRangeError, match=msg):
        table.lookup(*point)


def test_clip_warning_gives_the_unit(table):
    with pytest.warns(ExtrapolationWarning, match=r"frequency_hz: 1 below 10\.0 Hz, 0 above 100\.0 Hz"):
        table.lookup(np.array([5.0, 50.0]), 5e-6, 70.0, bounds="clip")
