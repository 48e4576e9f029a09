"""Limit cycles of a rotor on bump-foil rings (Swanson 2006, criterion 2).

Oracles: the complex-coordinate roots of the stuck (linear) rotor; the
energy balance ``2 pi k_xy r^2 = n_bumps W(r)`` per bearing with the loop
area ``W`` from :func:`foilcoeffs.loop_energy` (a different formula from
the describing-function damping the prediction uses); and a nonlinear time
simulation with the exact hysteretic bump update.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

import foilcoeffs
from foilcoeffs import BumpModel, ParameterError
from foilcoeffs.adapters import limitcycle, whirl
from foilcoeffs.adapters.rotor import BumpRing
from foilcoeffs.adapters.statespace import Support

MODEL = BumpModel.swanson2006()
MASS_KG, LOAD_N, N_BUMPS = 15.0, 100.0, 4

#: Brief's acceptance: equivalent linearisation vs nonlinear time simulation.
#: Higher harmonics of the bump forces (4-bump ring: 3rd and 5th survive) are
#: what the first-harmonic prediction neglects.
LIMIT_CYCLE_RTOL = 0.10

#: Whirl frequency, prediction vs simulation: the softening the first harmonic
#: misses moves the frequency far less than the amplitude (measured < 0.5 %).
WHIRL_FREQUENCY_RTOL = 0.02

#: Energy balance vs eigenvalue crossing: both are exact for this rotor
#: (circular whirl, cross coupling and dissipation at the same DOFs); the
#: brentq tolerance on the radius is 1e-6 relative.
BALANCE_RTOL = 1e-5

#: Growth rate of the stuck rotor vs the complex-coordinate root (eigen-solver round-off).
EIG_RTOL = 1e-9


def _ring_balance_radius(kxy, ring):
    """Radius where one bearing's cross-coupling work equals its ring's loop energy.

    On a circular whirl of radius r the force (-k_xy y, k_xy x) does
    2 pi k_xy r^2 per cycle; every bump of the ring dissipates W(F0(r), r).
    """
    def excess(r):
        w = float(foilcoeffs.loop_energy(MODEL, ring.static_load_at(r), r))
        return ring.n_bumps * w - 2.0 * np.pi * kxy * r**2
    rs = ring.stick_radius_m
    r_peak = max(np.geomspace(1.001 * rs, 0.99 * ring.liftoff_radius_m, 400), key=lambda r: excess(r) / r**2)
    return brentq(excess, 1.0001 * rs, r_peak, xtol=1e-14)


def test_stuck_growth_rate_matches_complex_root():
    kxy = 1.0e6
    rotor = limitcycle.validation_rotor(kxy)
    ring = rotor.supports[0]
    curve = limitcycle.growth_rates(rotor, [0.5 * ring.stick_radius_m])
    k = 2 * N_BUMPS / 2 * MODEL.k1  # two rings of n/2 k1 each
    s = np.roots([MASS_KG, 0.0, k - 1j * 2 * kxy])
    s = s[s.imag > 0][0]
    assert curve.converged.all()
    np.testing.assert_allclose(curve.growth_rate.iloc[0], s.real, rtol=EIG_RTOL)
    np.testing.assert_allclose(curve.whirl_rad_s.iloc[0], s.imag, rtol=EIG_RTOL)


@pytest.mark.parametrize("kxy", [5.0e5, 2.0e6, 3.0e6], ids=["0.5MN/m", "2MN/m", "3MN/m"])
def test_prediction_equals_energy_balance(kxy):
    rotor = limitcycle.validation_rotor(kxy)
    p = limitcycle.predict_limit_cycle(rotor)
    assert p.status == "limit_cycle", p.message
    np.testing.assert_allclose(p.radius_m, _ring_balance_radius(kxy, rotor.supports[0]), rtol=BALANCE_RTOL)
    # The second crossing (damping past its peak) is the unstable threshold.
    assert [c["stable"] for c in p.crossings] == [True, False]


def test_statuses_without_limit_cycle():
    # No cross coupling, some viscous damping at the journal: decays at every radius.
    rotor = limitcycle.validation_rotor(0.0)
    damped = rotor.__class__(rotor.mass, rotor.damping, rotor.stiffness,
                             rotor.supports + (Support.fixed(("x", "y"), 0.0, 200.0, name="damper"),),
                             dof_names=rotor.dof_names)
    p = limitcycle.predict_limit_cycle(damped)
    assert p.status == "stable" and not p.crossings and np.isnan(p.radius_m)
    # Cross coupling above the ring's peak loss stiffness: grows up to lift-off.
    p = limitcycle.predict_limit_cycle(limitcycle.validation_rotor(5.0e6))
    assert p.status == "unstable_to_liftoff" and "grows at every radius" in p.message


@pytest.mark.parametrize("kxy", [1.0e6, 2.0e6, 3.0e6], ids=["1MN/m", "2MN/m", "3MN/m"])
def test_time_simulation_settles_on_predicted_limit_cycle(kxy):
    rotor = limitcycle.validation_rotor(kxy)
    ring = rotor.supports[0]
    p = limitcycle.predict_limit_cycle(rotor)
    sim = whirl.simulate_whirl(rotor, 0.6, initial_radius_m=0.5 * ring.stick_radius_m)
    settled = sim.settled_amplitude(0.2)
    earlier = sim.settled_amplitude(0.4)
    np.testing.assert_allclose(settled, earlier, rtol=0.01)  # it has settled
    assert sim.radius_m[0, 0] < ring.stick_radius_m < settled[0]  # it grew from a stuck start
    np.testing.assert_allclose(settled, p.radius_m, rtol=LIMIT_CYCLE_RTOL)
    np.testing.assert_allclose(sim.whirl_rad_s(0.2), p.whirl_rad_s, rtol=WHIRL_FREQUENCY_RTOL)


def test_flexible_rotor_reaches_predicted_limit_cycle():
    """Identical bearings share one loop-energy balance, so several modes are
    marginal at the predicted radius; the simulation settles on one of them
    (here the journals' out-of-phase mode, not the disk mode) - radius and
    frequency both checked against that mode."""
    rotor = limitcycle.validation_rotor(1.0e6, shaft_stiffness_n_per_m=2.0e7, journal_mass_kg=1.0)
    p = limitcycle.predict_limit_cycle(rotor)
    assert len(p.marginal_whirl_rad_s) == 3 and "whirl_hb.limit_cycles" in p.message
    ring = rotor.supports[0]
    sim = whirl.simulate_whirl(rotor, 1.0, initial_radius_m=0.5 * ring.stick_radius_m,
                                    steps_per_period=48, record_every=2)
    np.testing.assert_allclose(sim.settled_amplitude(0.2), p.radius_m, rtol=LIMIT_CYCLE_RTOL)
    w_sim = float(np.mean(sim.whirl_rad_s(0.2)))
    nearest = min(p.marginal_whirl_rad_s, key=lambda w: abs(w - w_sim))
    assert w_sim == pytest.approx(nearest, rel=WHIRL_FREQUENCY_RTOL)


def test_rigid_rotor_has_one_marginal_mode():
    p = limitcycle.predict_limit_cycle(limitcycle.validation_rotor(1.0e6))
    assert len(p.marginal_whirl_rad_s) == 1
    assert p.marginal_whirl_rad_s[0] == pytest.approx(p.whirl_rad_s, rel=1e-9)


def test_unstable_prediction_grows_past_liftoff_in_simulation():
    rotor = limitcycle.validation_rotor(5.0e6)
    ring = rotor.supports[0]
    with np.errstate(over="ignore", invalid="ignore"):
        sim = whirl.simulate_whirl(rotor, 0.08, initial_radius_m=0.5 * ring.stick_radius_m)
    assert np.nanmax(sim.radius_m) > ring.liftoff_radius_m


def test_bad_limit_cycle_inputs():
    rotor = limitcycle.validation_rotor(1e6)
    with pytest.raises(ParameterError, match="strictly increasing"):
        limitcycle.predict_limit_cycle(rotor, radii_m=[2e-6, 1e-6])
    with pytest.raises(ParameterError, match=r"radii_m\[0\] = -1e-06 m is not allowed; expected finite real numbers > 0.0 m"):
        limitcycle.growth_rates(rotor, [-1e-6])
    with pytest.raises(ParameterError, match=r"initial_radius_m = 0.0 m is not allowed; expected a finite real number > 0.0 m"):
        whirl.simulate_whirl(rotor, 0.1, initial_radius_m=0.0)
    ring = BumpRing(("x", "y"), MODEL, LOAD_N)
    assert ring.liftoff_radius_m > ring.stick_radius_m


def test_write_figures_makes_pngs(tmp_path):
    from foilcoeffs.adapters import ss_figures
    paths = ss_figures.write_figures(tmp_path)
    assert [p.name for p in paths] == ["ss_resonance_1dof.png", "ss_limitcycle_growth.png",
                                       "ss_limitcycle_orbit.png", "ss_rotor_unbalance.png"]
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
