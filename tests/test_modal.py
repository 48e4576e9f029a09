"""Frequency-consistent modes and Campbell diagrams of the state-space adapter.

Oracles: the closed-form eigenvalue of a mass on a rate-independent bump
(``m lambda^2 + (D/omega) lambda + K = 0`` with ``omega = Im lambda``, solved
as a quadratic in ``omega^2``); a second implementation (MINPACK on the
determinant, no eigen-solver, no fixed point); and a trapezoidal-rule time
integration of one mode's free decay.
"""

from __future__ import annotations

import numpy as np
import pytest

from foilcoeffs import BumpModel, ParameterError
from foilcoeffs.adapters import campbell, modal, modal_checks
from foilcoeffs.adapters.rotor import jeffcott_rotor
from foilcoeffs.adapters.statespace import ProviderSupport, SupportedRotor
from foilcoeffs.adapters.supports import ClosedFormProvider

MODEL = BumpModel.swanson2006()
MASS_KG, LOAD_N, AMP_M = 15.0, 100.0, 8e-6

#: The fixed point stops at 1e-9 relative change of omega; the eigen-solve is
#: exact to ~1e-13, so 1e-8 bounds fixed point + round-off.
CONSISTENT_RTOL = 1e-8
#: Trapezoidal rule at 2000 steps per cycle: period error (omega dt)^2 / 12
#: ~ 1e-6; the peak-envelope fit of the log dec is good to ~1e-5 here.
DECAY_RTOL = 1e-4


def _rigid(provider=None):
    r = jeffcott_rotor(MASS_KG)
    prov = provider or ClosedFormProvider(MODEL)
    return SupportedRotor(r.mass, r.damping, r.stiffness, (ProviderSupport(("x", "y"), prov, LOAD_N, name="A"),),
                          dof_names=r.dof_names)


def _closed_form_mode():
    k, c = ClosedFormProvider(MODEL)(100.0, AMP_M, LOAD_N)
    k, d = float(k), float(c) * 2 * np.pi * 100.0           # loss stiffness D = C omega (N/m)
    w = np.sqrt(0.5 * k / MASS_KG * (1 + np.sqrt(1 - (d / k) ** 2)))
    return complex(-d / (2 * MASS_KG * w), w), k, d


def test_mass_on_bump_matches_closed_form():
    lam, k, d = _closed_form_mode()
    res = modal.consistent_modes(_rigid(), 3000.0, n_modes=2, amplitude_m=AMP_M)
    assert res.converged.all()
    for m in res.modes:                     # x and y: the same eigenvalue
        assert m.eigenvalue.real == pytest.approx(lam.real, rel=CONSISTENT_RTOL)
        assert m.eigenvalue.imag == pytest.approx(lam.imag, rel=CONSISTENT_RTOL)
        assert m.evaluated_at_rad_s == pytest.approx(lam.imag, rel=CONSISTENT_RTOL)
    # the duplicate start onto the same eigenvalue is flagged, not hidden
    assert "same mode" in res.modes[1].message or res.modes[1].converged
    # rotor-speed evaluation (what ROSS run_modal does) is badly off: C(3000) vs C(omega_n)
    m, c, kk = modal.system_matrices(_rigid(), amplitude_m=AMP_M)(3000.0, 3000.0)
    ev = modal._whirl(*modal.eigen(m, c, kk))[0][0]
    assert modal.log_dec(ev) < 0.5 * modal.log_dec(lam)


def test_amplitude_scaled_modes_put_each_station_at_its_share():
    """Anisotropic (extra y spring): the x mode moves only the x station, which sits at the
    mode amplitude, while the y station does not move and is stuck (K = k1, C = 0)."""
    from foilcoeffs.adapters import stations
    from foilcoeffs.adapters.statespace import Support
    r = jeffcott_rotor(MASS_KG)
    rot = SupportedRotor(r.mass, r.damping, r.stiffness,
                         (ProviderSupport(("x", "y"), ClosedFormProvider(MODEL), LOAD_N, name="A"),
                          Support.fixed(("x", "y"), np.diag([0.0, 3e6]), np.zeros((2, 2)))),
                         dof_names=r.dof_names)
    res = modal.consistent_modes(stations.supported_rotor_system(rot), 3000.0, n_modes=2, amplitude_m=AMP_M)
    assert res.converged.all()
    lam, k, d = _closed_form_mode()
    x_mode = res.modes[0]
    assert abs(x_mode.shape[1]) < 1e-12
    assert x_mode.eigenvalue.real == pytest.approx(lam.real, rel=CONSISTENT_RTOL)
    assert x_mode.eigenvalue.imag == pytest.approx(lam.imag, rel=CONSISTENT_RTOL)
    # the y mode: the y station at AMP_M on top of the extra 3e6 N/m; the x station stuck
    ky = k + 3e6
    w = np.sqrt(0.5 * ky / MASS_KG * (1 + np.sqrt(1 - (d / ky) ** 2)))
    assert res.modes[1].eigenvalue == pytest.approx(complex(-d / (2 * MASS_KG * w), w), rel=CONSISTENT_RTOL)
    with pytest.raises(ParameterError, match="pass amplitude_m"):
        modal.consistent_modes(stations.supported_rotor_system(rot), 3000.0)


def test_determinant_root_and_decay_agree():
    rot = _rigid()
    res = modal.consistent_modes(rot, 0.0, n_modes=1, amplitude_m=AMP_M, frequency_guess_rad_s=3000.0)
    mode = res.modes[0]
    # start the determinant solve from the rotor-speed (3000 rad/s) eigenvalue, far away in damping
    m, c, k = modal.system_matrices(rot, amplitude_m=AMP_M)(3000.0, 0.0)
    guess = modal._whirl(*modal.eigen(m, c, k))[0][0]
    root = modal_checks.determinant_root(rot, 0.0, guess, amplitude_m=AMP_M)
    assert abs(root - mode.eigenvalue) <= CONSISTENT_RTOL * abs(mode.eigenvalue)
    ld, wd = modal_checks.decay_log_dec(rot, 0.0, mode, amplitude_m=AMP_M)
    assert ld == pytest.approx(mode.log_dec, rel=DECAY_RTOL)
    assert wd == pytest.approx(mode.frequency_rad_s, rel=DECAY_RTOL)


def _gyro_system():
    """Rigid rotor (x, y, alpha, beta) with gyroscopics on two bumps per axis at +/- 0.15 m."""
    mass, it, ip, half = 10.0, 0.08, 0.12, 0.15
    prov = ClosedFormProvider(MODEL)

    def matrices(omega, speed):
        kb, cb = (float(v) for v in prov(omega / (2 * np.pi), AMP_M, LOAD_N))
        m = np.diag([mass, mass, it, it])
        g = np.zeros((4, 4))
        g[2, 3], g[3, 2] = ip, -ip
        k = np.zeros((4, 4))
        c = np.zeros((4, 4))
        for z in (-half, half):
            t = np.array([[1.0, 0.0, 0.0, z], [0.0, 1.0, -z, 0.0]])
            k += kb * t.T @ t
            c += cb * t.T @ t
        return m, c + speed * g, k
    return matrices


def test_campbell_modes_are_roots_of_the_determinant():
    sysm = _gyro_system()
    speeds = np.array([500.0, 1000.0, 2000.0])
    cb = campbell.campbell(sysm, speeds, n_modes=4)
    assert cb.converged.all()
    assert cb.frequency_rad_s.shape == (3, 4)
    for i, s in enumerate(speeds):
        lams = cb.results[i].eigenvalues
        for m in cb.results[i].modes:
            if np.sum(np.abs(lams - m.eigenvalue) < 1e-6 * abs(m.eigenvalue)) > 1:
                continue        # the x/y translational pair is a double root: MINPACK cannot resolve it
            root = modal_checks.determinant_root(sysm, s, m.eigenvalue * (1 + 0.02j))
            assert abs(root - m.eigenvalue) <= CONSISTENT_RTOL * abs(m.eigenvalue)
    # gyroscopic split of the conical pair grows with speed
    split = cb.frequency_rad_s[:, 3] - cb.frequency_rad_s[:, 2]
    assert np.all(np.diff(split) > 0)
    np.testing.assert_allclose(cb.log_dec, -2 * np.pi * cb._grid("eigenvalue").real / cb.frequency_rad_s)


def test_critical_speed_is_where_whirl_equals_speed():
    sysm = _gyro_system()
    crit = campbell.critical_speeds(sysm, (100.0, 3000.0), n_modes=4, n_grid=10)
    assert crit
    for c in crit:
        m = modal.consistent_modes(sysm, c["speed_rad_s"], n_modes=4)
        assert np.min(np.abs(m.frequency_rad_s - c["speed_rad_s"])) <= 1e-6 * c["speed_rad_s"]


def test_overdamped_backward_mode_is_flagged_lost():
    """At 5000 rad/s the backward conical mode's whirl is so low that C = D/omega overdamps it."""
    cb = campbell.campbell(_gyro_system(), [500.0, 2000.0, 5000.0], n_modes=4)
    backward = [m for m in cb.results[-1].modes if not m.converged]
    assert backward and any("mode lost" in m.message or "same mode" in m.message for m in backward)
    assert np.isnan(cb.frequency_rad_s[-1]).any()


def test_out_of_range_whirl_is_flagged_not_clipped():
    def table_like(frequency_hz, amplitude_m, static_load_n):
        from foilcoeffs.errors import OutOfRangeError
        if np.any(np.asarray(frequency_hz) < 200.0):
            raise OutOfRangeError(f"frequency_hz = {frequency_hz!r} is outside the table range [200, 2000]")
        return ClosedFormProvider(MODEL)(frequency_hz, amplitude_m, static_load_n)
    res = modal.consistent_modes(_rigid(table_like), 3000.0, n_modes=1, amplitude_m=AMP_M)
    assert not res.converged[0]
    assert "outside the table range" in res.modes[0].message


def test_input_errors():
    with pytest.raises(ParameterError, match="pass amplitude_m"):
        modal.consistent_modes(_rigid(), 3000.0)
    with pytest.raises(ParameterError, match="frequency_guess_rad_s is needed at speed 0"):
        modal.consistent_modes(_rigid(), 0.0, amplitude_m=AMP_M)
    with pytest.raises(ParameterError, match=r"speed_rad_s = -1.0; allowed range"):
        modal.consistent_modes(_rigid(), -1.0, amplitude_m=AMP_M)
    with pytest.raises(ParameterError, match="system must be a SupportedRotor"):
        modal.consistent_modes(3.0, 100.0)
    with pytest.raises(ParameterError, match="speed_range_rad_s"):
        campbell.critical_speeds(_gyro_system(), (10.0, 5.0))
