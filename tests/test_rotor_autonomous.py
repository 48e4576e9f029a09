"""Self-excited whirl limit cycles by autonomous MHB, with Floquet stability.

Oracles: the nonlinear time simulation with the exact hysteretic bump update
(:func:`whirl.simulate_whirl`, a separate integrator, started from a
small stuck-mode perturbation) and the rotor time integrator
(:func:`integrate_rotor`) started on an MHB cycle; the closed-form loop
energy (:func:`foilcoeffs.loop_energy`) in the one-harmonic limit, where the
orbit is exactly circular; the describing-function growth rate; n against
2n harmonics; finite differences for the Jacobian.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import foilcoeffs
from foilcoeffs import BumpModel, HarmonicSettings, ParameterError
from foilcoeffs.adapters import limitcycle, whirl, whirl_hb
from foilcoeffs.adapters.rotor_mhb import rotor_system
from foilcoeffs.solvers import autonomous_residual as ar
from foilcoeffs.solvers import rotor_autonomous as ra
from foilcoeffs.solvers.rotor_hb import linear_operator
from foilcoeffs.solvers.rotor_system import Excitation
from foilcoeffs.solvers.rotor_timeint import initial_state, integrate_rotor

MODEL = BumpModel.swanson2006()

#: MHB (8 harmonics) vs :func:`simulate_whirl` at 128 steps per period: the
#: integrator's step error there is ~0.03 % (its 64 -> 128 change is 0.08 %,
#: second order), the 8-harmonic truncation 0.01 %, the settling drift over
#: the last 40 % of the run < 0.01 %.  Measured: <= 0.03 % in radius.
HB_TI_RADIUS_RTOL = 1e-3

#: Whirl frequency, MHB vs simulation (orbit-angle slope over 0.12 s): measured <= 0.01 %.
HB_TI_WHIRL_RTOL = 3e-4

#: Flexible rotor at 96 steps per period of its highest stuck mode (~130
#: per period of the 3402 rad/s cycle, as in the rigid case): measured 0.015 %.
FLEX_TI_RADIUS_RTOL = 1e-3

#: One-harmonic lam(A) vs the loop-energy balance: the AFT samples the
#: non-smooth loop at 256 points per period (measured <= 5e-5; 5e-6 at 1024).
ENERGY_RTOL = 2e-4

#: Describing-function growth rate at the one-harmonic cycle, relative to its
#: frequency (the same sampling error moves sigma / w by ~1e-5).
DF_SIGMA_RTOL = 5e-5

#: One-harmonic frequency vs the describing-function eigenvalue (measured 2e-6).
DF_WHIRL_RTOL = 2e-5

#: 8 vs 16 harmonics, radius and frequency of the stable cycle (measured 1e-5 / 1e-5).
HARMONIC_RTOL = 2e-4

#: Analytic vs forward-difference Jacobian (step 1e-7 relative on a
#: piecewise-linear force: the kinks a step crosses limit it).
FD_RTOL = 1e-4

#: TI started on the unstable disk-mode cycle: after 400 periods of the
#: in-phase journal mode (~70 of its own) the disk amplitude must have fallen
#: below this fraction of the MHB value (|mu| = 1.9 per period).
LEFT_FRACTION = 0.2

#: TI started near a stable cycle returns to it within this relative
#: tolerance on the journal radii and the disk amplitude (128 steps per
#: period of the 4714 rad/s mode; measured <= 0.1 %).
RETURN_RTOL = 3e-3


#: Whirl frequency of each small flexible-rotor cycle against the describing
#: function's marginal mode: one harmonic against eight, measured <= 0.3 %.
DF_WHIRL_RTOL = 1e-2


def _base(rotor):
    return rotor_system(dataclasses.replace(rotor, cross_stiffness=None))


@pytest.fixture(scope="module")
def flexible():
    rotor = limitcycle.validation_rotor(1.0e6, shaft_stiffness_n_per_m=2.0e7, journal_mass_kg=1.0)
    return rotor, whirl_hb.limit_cycles(rotor, harmonics=8)


# -- rigid rotor: MHB vs time simulation ------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("kxy", [1.0e6, 2.0e6, 3.0e6], ids=["1MN/m", "2MN/m", "3MN/m"])
def test_rigid_cycle_matches_time_simulation(kxy):
    rotor = limitcycle.validation_rotor(kxy)
    ring = rotor.supports[0]
    out = whirl_hb.limit_cycles(rotor, harmonics=8)
    (c,) = out.attracting
    assert c.stable and c.converged and not c.lift_off and not c.flags
    sim = whirl.simulate_whirl(rotor, 0.6, initial_radius_m=0.5 * ring.stick_radius_m,
                                    steps_per_period=128)
    r_ti = sim.settled_amplitude(0.2)
    np.testing.assert_allclose(r_ti, sim.settled_amplitude(0.4), rtol=2e-4)   # settled
    np.testing.assert_allclose(c.radius_m["A"], r_ti[0], rtol=HB_TI_RADIUS_RTOL)
    np.testing.assert_allclose(c.whirl_rad_s, sim.whirl_rad_s(0.2)[0], rtol=HB_TI_WHIRL_RTOL)
    # At least as close as the describing function (which reaches 0.1 - 1.3 % here).
    p = out.prediction
    assert abs(c.radius_m["A"] - r_ti[0]) <= abs(p.radius_m - r_ti[0])
    # The larger crossing lam(A) = 1 (damping past its peak) is the unstable threshold cycle.
    big = [x for x in out.cycles if x.radius_m["A"] > c.radius_m["A"]]
    assert big and not any(x.stable for x in big)


def test_harmonic_convergence_of_the_stable_cycle():
    rotor = limitcycle.validation_rotor(1.0e6)
    res = {h: whirl_hb.limit_cycles(rotor, harmonics=h, floquet_samples=256).attracting[0]
           for h in (4, 8, 16)}
    # Reported: 4 -> 8 changes the radius by 1.1e-4, 8 -> 16 by 1e-5.
    d48 = abs(res[4].radius_m["A"] / res[8].radius_m["A"] - 1)
    d816 = abs(res[8].radius_m["A"] / res[16].radius_m["A"] - 1)
    assert d816 < d48
    np.testing.assert_allclose(res[8].radius_m["A"], res[16].radius_m["A"], rtol=HARMONIC_RTOL)
    np.testing.assert_allclose(res[8].whirl_rad_s, res[16].whirl_rad_s, rtol=HARMONIC_RTOL)


# -- one-harmonic limit: energy balance and describing function --------------------------

def test_one_harmonic_branch_is_the_energy_balance_and_df_neutral():
    kxy = 1.0e6
    rotor = limitcycle.validation_rotor(kxy)
    ring = rotor.supports[0]
    A = np.geomspace(1.05 * ring.stick_radius_m, 0.9 * ring.liftoff_radius_m, 8)
    br = ra.amplitude_branch(_base(rotor), rotor.cross_stiffness, A, np.array([1.0, -1.0j]),
                             1240.0, settings=HarmonicSettings(harmonics=1))
    assert br.converged.all()
    # Circular whirl: 2 pi lam k_xy A^2 per bearing = n_bumps W(F0(A), A).
    w_loop = np.array([float(foilcoeffs.loop_energy(MODEL, ring.static_load_at(a), a)) for a in A])
    np.testing.assert_allclose(br.lam, ring.n_bumps * w_loop / (2 * np.pi * kxy * A**2),
                               rtol=ENERGY_RTOL)
    for a, lam, w in zip(A[:4], br.lam[:4], br.omega[:4]):
        g = limitcycle.growth_rates(limitcycle.validation_rotor(lam * kxy), [a], omega_guess_rad_s=w)
        assert abs(g.growth_rate.iloc[0]) <= DF_SIGMA_RTOL * w
        assert g.whirl_rad_s.iloc[0] == pytest.approx(w, rel=DF_WHIRL_RTOL)
    # lam(A) rises from the stick radius and falls past its peak: two crossings of 1.
    assert len(br.crossings(1.0)) == 2


# -- flexible rotor: which mode is attracting --------------------------------------------

def _small_cycles(out):
    """The three cycles just above the stick radius: disk mode, journals out of phase, in phase."""
    small = sorted([c for c in out.cycles if c.radius_m["A"] < 1e-5], key=lambda c: c.whirl_rad_s)
    assert len(small) == 3, out.message
    return small


def test_flexible_rotor_cycles_and_their_stability(flexible):
    rotor, out = flexible
    assert len(out.candidates_rad_s) >= 3 and len(out.cycles) >= 3
    disk, anti, sym = _small_cycles(out)
    a = lambda c, d: c.amplitude_m[d]                               # noqa: E731
    # Journals out of phase: the disk at rest, q_B = -q_A; stable.
    assert a(anti, "disk_x") < 1e-12 * a(anti, "A_x")
    qa = anti.cycle.result.coefficients[0]
    np.testing.assert_allclose(qa[4, 1:3], -qa[2, 1:3], atol=1e-8 * abs(qa[2, 1]))
    assert anti.stable and anti.attracting and anti.max_multiplier < 0.9
    # Journals in phase, the disk a little against them (higher mode); stable, but weakly.
    qs = sym.cycle.result.coefficients[0]
    np.testing.assert_allclose(qs[4, 1:3], qs[2, 1:3], atol=1e-8 * abs(qs[2, 1]))
    assert np.sign(qs[0, 1]) == -np.sign(qs[2, 1])
    assert sym.stable and sym.attracting and 0.9 < sym.max_multiplier < 1.0
    # Disk mode (journals in phase with the disk): unstable by a complex pair.
    assert not disk.stable and disk.max_multiplier > 1.5
    lead = disk.multipliers[np.argmax(np.abs(disk.multipliers))]
    assert abs(lead.imag) > 0.1
    assert set(map(id, out.attracting)) == {id(anti), id(sym)}
    # The describing function, an independent (one-harmonic, equivalent-linear) method,
    # finds the same three modes marginal at the predicted radius.
    pred = limitcycle.predict_limit_cycle(rotor)
    np.testing.assert_allclose(sorted(pred.marginal_whirl_rad_s),
                               sorted(c.whirl_rad_s for c in (disk, anti, sym)), rtol=DF_WHIRL_RTOL)
    # The larger crossings (past the loop-damping peak) are all unstable.
    assert not any(c.stable for c in out.cycles if c.radius_m["A"] >= 1e-5)


@pytest.mark.slow
def test_flexible_rotor_time_simulation_settles_on_an_attracting_cycle(flexible):
    rotor, out = flexible
    disk, anti, sym = _small_cycles(out)
    ring = rotor.supports[0]
    # From the least stable stuck mode (journals out of phase).
    sim = whirl.simulate_whirl(rotor, 0.6, initial_radius_m=0.5 * ring.stick_radius_m,
                                    steps_per_period=96, record_every=2)
    np.testing.assert_allclose(sim.settled_amplitude(0.2), [anti.radius_m["A"], anti.radius_m["B"]],
                               rtol=FLEX_TI_RADIUS_RTOL)
    np.testing.assert_allclose(sim.whirl_rad_s(0.2), anti.whirl_rad_s, rtol=HB_TI_WHIRL_RTOL)


def _radius(last, rotor, dofs):
    """Mean orbit radius (m) of a record ``last`` (nt, n) at the (x, y) DOFs ``dofs``."""
    i, j = (rotor.dof_names.index(d) for d in dofs)
    return float(np.hypot(last[:, i], last[:, j]).mean())


def _hb_radius(cycle, rotor, dofs, nt=512):
    """The same mean radius (m) of an MHB cycle, synthesised from its harmonics."""
    Q = cycle.cycle.result.coefficients[0]
    t = 2 * np.pi * np.arange(nt) / nt
    k = np.arange(1, (Q.shape[1] - 1) // 2 + 1)
    q = Q[:, :1] + Q[:, 1::2] @ np.cos(np.outer(k, t)) + Q[:, 2::2] @ np.sin(np.outer(k, t))
    return _radius(q.T, rotor, dofs)


@pytest.mark.slow
def test_time_integration_confirms_which_cycles_attract(flexible):
    """Started on each MHB cycle with another cycle's state mixed in, the
    integrator returns to the two stable cycles and leaves the unstable one."""
    rotor, out = flexible
    disk, anti, sym = _small_cycles(out)
    full = rotor_system(rotor)
    st = {k: initial_state(full, c.cycle.result)
          for k, c in (("disk", disk), ("anti", anti), ("sym", sym))}

    def mix(a, b, e):
        return (st[a][0] + e * st[b][0], st[a][1] + e * st[b][1],
                [x + e * y for x, y in zip(st[a][2], st[b][2])])
    starts = [mix("sym", "anti", 0.1), mix("anti", "sym", 0.1), mix("disk", "anti", 0.01)]
    init = (np.vstack([s[0] for s in starts]), np.vstack([s[1] for s in starts]),
            [np.vstack([s[2][g] for s in starts]) for g in range(len(starts[0][2]))])
    ti = integrate_rotor(full, Excitation(), [sym.whirl_rad_s] * 3, periods=400,
                         steps_per_period=128, initial=init)
    dx = rotor.dof_names.index("disk_x")
    ends = []
    for p in range(3):
        last = ti.last_period[p]
        ra_, rb_ = _radius(last, rotor, ("A_x", "A_y")), _radius(last, rotor, ("B_x", "B_y"))
        corr = np.corrcoef(last[:, rotor.dof_names.index("A_x")],
                           last[:, rotor.dof_names.index("B_x")])[0, 1]
        ends.append((ra_, rb_, corr, ti.amplitude[p, dx]))
    # 0: the in-phase cycle shakes off an out-of-phase admixture.
    r_sym, r_anti = (_hb_radius(c, rotor, ("A_x", "A_y")) for c in (sym, anti))
    np.testing.assert_allclose(ends[0][:2], r_sym, rtol=RETURN_RTOL)
    assert ends[0][2] > 0.99
    np.testing.assert_allclose(ends[0][3], sym.amplitude_m["disk_x"], rtol=0,
                               atol=RETURN_RTOL * sym.radius_m["A"])
    # 1: the out-of-phase cycle shakes off an in-phase admixture.
    np.testing.assert_allclose(ends[1][:2], r_anti, rtol=RETURN_RTOL)
    assert ends[1][2] < -0.99 and ends[1][3] < 1e-3 * anti.radius_m["A"]
    # 2: the disk-mode cycle is left (for the in-phase journal cycle).
    assert ends[2][3] < LEFT_FRACTION * disk.amplitude_m["disk_x"]
    np.testing.assert_allclose(ends[2][:2], r_sym, rtol=RETURN_RTOL)
    print("TI ends (radius A, radius B, corr A_x/B_x, disk amp):", ends, "MHB", r_sym, r_anti)


def _gyroscopic_rotor(speed):
    """Rigid rotor with tilt (15 kg, It = 0.06, Ip = 0.04 kg m^2, span 0.2 m) in journal
    coordinates (A_x, A_y, B_x, B_y) on two 4-bump rings, k_xy = 1 MN/m per bearing."""
    from foilcoeffs.adapters.rotor import BumpRing
    from foilcoeffs.adapters.statespace import SupportedRotor, cross_coupling
    m, it, ip, span = 15.0, 0.06, 0.04, 0.2
    gc = np.zeros((4, 4))
    gc[2, 3], gc[3, 2] = ip, -ip
    # (A_x, A_y, B_x, B_y) -> (x, y, tilt about x, tilt about y)
    t = np.array([[0.5, 0, 0.5, 0], [0, 0.5, 0, 0.5], [0, -1 / span, 0, 1 / span],
                  [1 / span, 0, -1 / span, 0]])
    names = ("A_x", "A_y", "B_x", "B_y")
    rings = tuple(BumpRing((f"{b}_x", f"{b}_y"), MODEL, 100.0, name=b) for b in "AB")
    kxy = cross_coupling(names, [("A_x", "A_y"), ("B_x", "B_y")], 1.0e6)
    return SupportedRotor(t.T @ np.diag([m, m, it, it]) @ t, np.zeros((4, 4)), np.zeros((4, 4)),
                          rings, t.T @ gc @ t, speed, kxy, names, "tilting")


@pytest.mark.slow
def test_gyroscopic_rotor_cycle_matches_time_simulation():
    """The gyroscopic matrix times rotor.speed_rad_s enters the MHB: the forward conical
    cycle whirls at 3205 rad/s at 3000 rad/s speed (1964 rad/s at rest), as simulated."""
    rotor = _gyroscopic_rotor(3000.0)
    out = whirl_hb.limit_cycles(rotor, floquet_samples=1024)
    att = sorted(out.attracting, key=lambda c: c.whirl_rad_s)
    assert len(att) == 2                      # cylindrical and conical: both attract
    conical = att[1]
    assert conical.whirl_rad_s == pytest.approx(3204.9, abs=0.5)
    sim = whirl.simulate_whirl(rotor, 0.6, initial_radius_m=0.5 * rotor.supports[0].stick_radius_m,
                                    steps_per_period=96)
    np.testing.assert_allclose(sim.settled_amplitude(0.2), conical.radius_m["A"],
                               rtol=HB_TI_RADIUS_RTOL)
    np.testing.assert_allclose(sim.whirl_rad_s(0.2), conical.whirl_rad_s, rtol=HB_TI_WHIRL_RTOL)


def test_phase_multiplier_converges_to_one():
    rotor = limitcycle.validation_rotor(3.0e6)
    c4 = whirl_hb.limit_cycles(rotor, harmonics=4, floquet_samples=256).attracting
    fine = whirl_hb.limit_cycles(rotor, harmonics=16, samples=512, floquet_samples=4096)
    # 256 samples leave it 6e-2 from +1 (flagged); 4096 bring every cycle within 1e-2.
    assert not c4
    coarse = whirl_hb.limit_cycles(rotor, harmonics=4, floquet_samples=256).cycles[0]
    assert "no phase multiplier" in coarse.flags and coarse.stable
    for c in fine.cycles:
        assert abs(c.phase_multiplier - 1.0) <= 1e-2
    assert [c.stable for c in fine.cycles] == [True, False]


# -- machinery -----------------------------------------------------------------------------

def test_jacobian_matches_finite_differences():
    rotor = limitcycle.validation_rotor(2.0e6, shaft_stiffness_n_per_m=2.0e7, journal_mass_kg=1.0)
    base, kd = _base(rotor), rotor.cross_stiffness
    # Damping and a gyroscopic matrix (skew, on the journal pairs), so that
    # dB/dw = k (C + Omega G) is exercised too.
    g = np.zeros((6, 6))
    g[2, 3], g[3, 2], g[4, 5], g[5, 4] = 0.01, -0.01, 0.01, -0.01
    base = dataclasses.replace(base, damping=base.damping + 50.0 * np.eye(6), gyroscopic=g)
    speed = 2000.0
    st = HarmonicSettings(harmonics=3, samples=128)

    def res(Q, w, lam, jac=False):
        return ar.autonomous_residual(base, kd, Q, [w], [lam], speed=speed, settings=st,
                                      jacobian=jac)

    Q = 4e-6 * np.random.default_rng(3).standard_normal((1, base.n_dofs, st.size))
    w, lam = 900.0, 1.3
    r, JQ, dw, dl = res(Q, w, lam, True)
    h = 1e-7 * np.abs(Q).max()
    fd = np.empty_like(JQ[0])
    for c in range(fd.shape[1]):
        Qp = Q.reshape(1, -1).copy()
        Qp[0, c] += h
        fd[:, c] = (res(Qp.reshape(Q.shape), w, lam)[0][0] - r[0]) / h
    np.testing.assert_allclose(JQ[0], fd, atol=FD_RTOL * np.abs(JQ).max())
    # The residual is quadratic in w and linear in lam: central / unit differences are exact.
    dw_fd = (res(Q, w + 1e-3, lam)[0] - res(Q, w - 1e-3, lam)[0]) / 2e-3
    np.testing.assert_allclose(dw, dw_fd, rtol=1e-6, atol=1e-7 * np.abs(dw).max())
    np.testing.assert_allclose(dl, res(Q, w, lam + 1.0)[0] - r, atol=1e-9 * np.abs(dl).max())
    L = lambda x: linear_operator(base, [x], speed, 3)[0]        # noqa: E731
    np.testing.assert_allclose(ar.linear_operator_dw(base, [w], speed, 3)[0],
                               (L(w + 1) - L(w - 1)) / 2, atol=1e-9 * np.abs(L(w)).max())


def test_non_convergence_and_collapse_are_flagged():
    rotor = limitcycle.validation_rotor(1.0e6)
    base, kd = _base(rotor), rotor.cross_stiffness
    st = HarmonicSettings(harmonics=4, max_iterations=1)
    Q0 = np.zeros((2, 9))
    Q0[0, 1], Q0[1, 2] = 4e-6, 4e-6
    lc = ra.solve_limit_cycle(base, kd, Q0, 1500.0, settings=st)
    assert "not converged" in lc.flags and not lc.converged and not lc.attracting
    # No cross coupling: no friction-limited cycle exists.  Newton lands on the
    # static point or on one of the neutral stuck orbits (which one depends on
    # rounding: the Jacobian is singular along that continuum); both are flagged.
    for a in (2.0, 0.5):
        lc = ra.solve_limit_cycle(base, 0.0 * kd, a * Q0, 1240.0)
        assert {"collapsed", "all stuck", "not converged"} & set(lc.flags), lc.message
        assert not lc.attracting


def test_no_cycle_cases_are_reported():
    # 5 MN/m beats the ring's loop damping at every amplitude: the DF says the whirl grows
    # to lift-off; the MHB branch agrees (lam(A) < 1 everywhere).  The cross coupling that
    # sustains a cycle of amplitude A, lam(A) k_xy, does not depend on the k_xy given.
    strong = whirl_hb.limit_cycles(limitcycle.validation_rotor(5.0e6), floquet_samples=256)
    weak = whirl_hb.limit_cycles(limitcycle.validation_rotor(1.0e6), floquet_samples=256)
    assert strong.cycles == () and "beats the bump damping at every amplitude" in strong.message
    (bs,), bw = strong.branches, weak.branches[0]
    np.testing.assert_allclose(bs.amplitude, bw.amplitude)
    np.testing.assert_allclose(bs.lam * 5.0e6, bw.lam * 1.0e6, rtol=1e-6)
    # No mode grows while the rings stick: nothing to follow, and the message says so.
    from foilcoeffs.adapters.statespace import Support
    rotor = limitcycle.validation_rotor(1.0e5)
    damped = dataclasses.replace(rotor, supports=rotor.supports + (
        Support.fixed(("x", "y"), 0.0, 2000.0, name="damper"),))
    out = whirl_hb.limit_cycles(damped)
    assert out.cycles == () and "no mode grows while the rings stick" in out.message


def test_branch_flags_lift_off():
    rotor = limitcycle.validation_rotor(1.0e6)
    ring = rotor.supports[0]
    A = ring.liftoff_radius_m * np.array([0.8, 0.9, 1.1, 1.2])
    br = ra.amplitude_branch(_base(rotor), rotor.cross_stiffness, A, np.array([1.0, -1.0j]), 510.0,
                             lam=0.5)
    assert br.converged.all()
    # A circular orbit of radius A lifts the bumps off once A exceeds their preload deflection.
    np.testing.assert_array_equal(br.lift_off.any(axis=1), A > ring.liftoff_radius_m)
    assert not br.stuck.any()


def test_bad_inputs_name_the_field():
    rotor = limitcycle.validation_rotor(1.0e6)
    base, kd = _base(rotor), rotor.cross_stiffness
    phi = np.array([1.0, -1.0j])
    with pytest.raises(ParameterError, match=r"destabilising has shape \(3, 3\)"):
        ra.amplitude_branch(base, np.zeros((3, 3)), [4e-6], phi, 1200.0)
    with pytest.raises(ParameterError, match=r"amplitudes\[0\] = -4e-06 m is not allowed"):
        ra.amplitude_branch(base, kd, [-4e-6], phi, 1200.0)
    with pytest.raises(ParameterError, match=r"omega = 0.0 rad/s is not allowed"):
        ra.amplitude_branch(base, kd, [4e-6], phi, 0.0)
    with pytest.raises(ParameterError, match=r"reference_dof = 'z' is not allowed"):
        ra.amplitude_branch(base, kd, [4e-6], phi, 1200.0, reference_dof="z")
    with pytest.raises(ParameterError, match=r"initial mode shape has shape \(3,\)"):
        ra.amplitude_branch(base, kd, [4e-6], np.ones(3, dtype=complex), 1200.0)
    with pytest.raises(ParameterError, match="the reference DOF 0 has no first harmonic"):
        ra.solve_limit_cycle(base, kd, np.zeros((2, 9)), 1200.0)
    with pytest.raises(ParameterError, match="cross_stiffness is None or zero"):
        whirl_hb.limit_cycles(limitcycle.validation_rotor(0.0))
    with pytest.raises(ParameterError, match=r"floquet_samples = 64 is not allowed"):
        whirl_hb.limit_cycles(rotor, floquet_samples=64)
    with pytest.raises(ParameterError, match="rotor must be a SupportedRotor"):
        whirl_hb.limit_cycles(base)


def test_readme_example_and_figure(flexible, tmp_path):
    rotor, out = flexible
    assert [round(c.whirl_rad_s) for c in out.attracting] == [3402, 4714]
    from foilcoeffs.adapters import whirl_hb_figures
    p = whirl_hb_figures.plot_whirl_branches(tmp_path / "w.png", rotor, out)
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
