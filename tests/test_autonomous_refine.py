"""Limit cycles near a fold of ``lam(A)``: refinement, the saddle-node pair, lift-off in time.

The hard case of self-excited whirl: the cross coupling is within a fraction
of a percent of the largest that the bumps can hold, so a stable and an
unstable cycle lie close together near the maximum of ``lam(A)``, between
two points of the fixed amplitude grid.  Oracles: a dense brute-force
amplitude branch (plain continuation, no refinement) for where the
crossings are; the nonlinear time simulation (:func:`whirl.simulate_whirl`)
for which cycle the rotor settles on and that it runs away above the
unstable one; an exact parabola for :func:`branch_folds`.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from foilcoeffs import HarmonicSettings, LiftOffError, ParameterError
from foilcoeffs.adapters import limitcycle, whirl, whirl_hb
from foilcoeffs.adapters.rotor_mhb import rotor_system
from foilcoeffs.solvers.autonomous_refine import branch_folds, refine_branch
from foilcoeffs.solvers.rotor_autonomous import AutonomousBranch, amplitude_branch

#: Cross coupling of the reference validation rotor (N/m); ``lam`` scales as
#: its inverse, so ``lam_k(A) = lam_ref(A) * K_REF / k``.
K_REF = 1.0e6

#: Crossing amplitudes, refined cycles against the dense branch (121 points
#: over 5-11 um, 0.66 % apart): linear interpolation of ``lam`` there is off
#: by ~1e-5 near the fold, i.e. ~0.02 % in amplitude; 0.2 % leaves room for
#: the interpolation of the crossing between two dense points.
DENSE_CROSSING_RTOL = 2e-3

#: Fold value, parabola on the refined branch against the dense maximum: the
#: refined spacing (~1.4 %) leaves a vertex error ~1e-4 relative (measured 3e-5).
FOLD_LAM_RTOL = 5e-4

#: MHB radius against time integration: as HB_TI_RADIUS_RTOL in
#: ``test_rotor_autonomous`` (integrator step error ~0.03 %, truncation
#: 0.01 %); measured 0.06 % on the near-fold cycle.
HB_TI_RADIUS_RTOL = 1e-3


def _dense_branch(harmonics):
    """The reference rotor's branch on a dense grid across its fold (brute force)."""
    rotor = limitcycle.validation_rotor(K_REF)
    coarse = whirl_hb.limit_cycles(rotor, harmonics=harmonics, floquet_samples=256,
                                   refine_depth=0).branches[0]
    base = rotor_system(dataclasses.replace(rotor, cross_stiffness=None))
    A = np.geomspace(5.0e-6, 1.1e-5, 121)
    i0 = int(np.argmin(np.abs(np.log(coarse.amplitude / A[0]))))
    dense = amplitude_branch(base, rotor.cross_stiffness, A, coarse.coefficients[i0],
                             coarse.omega[i0], coarse.lam[i0], reference_dof=coarse.reference_dof,
                             speed=float(rotor.speed_rad_s),
                             settings=HarmonicSettings(harmonics=harmonics))
    assert dense.converged.all()
    return dense


def _crossings(branch, level):
    """Amplitudes (m) where the piecewise-linear lam(A) in log A crosses ``level``."""
    u, g = np.log(branch.amplitude), branch.lam - level
    out = []
    for i in np.flatnonzero(np.sign(g[:-1]) != np.sign(g[1:])):
        t = g[i] / (g[i] - g[i + 1])
        out.append(float(np.exp(u[i] + t * (u[i + 1] - u[i]))))
    return out


def _reference_amplitude(cycle):
    q = cycle.cycle.result.coefficients[0]
    return float(np.hypot(*q[np.argmax(np.abs(q[:, 1])), 1:3]))


def test_refinement_finds_the_cycle_pair_the_grid_misses():
    dense = _dense_branch(4)
    peak = float(dense.lam.max())
    k = K_REF * peak / (1.0 + 1e-3)               # lam peaks at 1.001: two cycles 6 % apart
    rotor = limitcycle.validation_rotor(k)
    expected = _crossings(dataclasses.replace(dense, lam=dense.lam * K_REF / k), 1.0)
    assert len(expected) == 2
    # The 16-point grid alone sees lam < 1 everywhere and reports no cycle ...
    grid = whirl_hb.limit_cycles(rotor, harmonics=4, floquet_samples=256, refine_depth=0)
    assert grid.cycles == ()
    assert "does not cross 1" in grid.message
    # ... the refined branch finds both, where the dense branch puts them.
    out = whirl_hb.limit_cycles(rotor, harmonics=4, floquet_samples=256)
    assert len(out.cycles) == 2
    got = sorted(_reference_amplitude(c) for c in out.cycles)
    np.testing.assert_allclose(got, expected, rtol=DENSE_CROSSING_RTOL)
    lower, upper = sorted(out.cycles, key=_reference_amplitude)
    assert lower.amplitude_stable and not upper.amplitude_stable
    assert not upper.stable
    (fold,) = [f for f in out.folds[0] if f["kind"] == "max"]
    assert fold["lam"] == pytest.approx(peak * K_REF / k, rel=FOLD_LAM_RTOL)
    assert got[0] < fold["amplitude_m"] < got[1]
    assert "saddle-node" in out.message


def test_saddle_node_pair_against_time_integration():
    ref = whirl_hb.limit_cycles(limitcycle.validation_rotor(K_REF), harmonics=8,
                                floquet_samples=256)
    (fold,) = [f for f in ref.folds[0] if f["kind"] == "max"]
    rotor = limitcycle.validation_rotor(K_REF * fold["lam"] / 1.01)   # 1 % short of the fold
    out = whirl_hb.limit_cycles(rotor, harmonics=8)
    lower, upper = sorted(out.cycles, key=lambda c: c.radius_m["A"])
    assert lower.attracting and lower.amplitude_stable
    assert not upper.stable and not upper.amplitude_stable
    # Time integration from a small perturbation, and from between the two cycles,
    # settles on the lower one ...
    ring = rotor.supports[0]
    for r0 in (0.5 * ring.stick_radius_m, np.sqrt(lower.radius_m["A"] * upper.radius_m["A"])):
        sim = whirl.simulate_whirl(rotor, 0.6, initial_radius_m=r0, steps_per_period=128)
        r_ti = sim.settled_amplitude(0.2)
        np.testing.assert_allclose(r_ti, sim.settled_amplitude(0.4), rtol=2e-4)      # settled
        np.testing.assert_allclose(lower.radius_m["A"], r_ti[0], rtol=HB_TI_RADIUS_RTOL)
    # ... and from just above the unstable one the whirl runs away past lift-off.
    sim = whirl.simulate_whirl(rotor, 0.6, initial_radius_m=1.07 * upper.radius_m["A"],
                               steps_per_period=128)
    assert sim.lift_off_s is not None
    with pytest.raises(LiftOffError, match="lost contact"):
        sim.settled_amplitude()
    with pytest.raises(LiftOffError, match="lost contact"):
        sim.whirl_rad_s()


def test_refine_keeps_every_point_and_adds_only_converged_ones():
    rotor = limitcycle.validation_rotor(2.0e6)
    st = HarmonicSettings(harmonics=4)
    br = whirl_hb.limit_cycles(rotor, harmonics=4, floquet_samples=256, refine_depth=0).branches[0]
    base = rotor_system(dataclasses.replace(rotor, cross_stiffness=None))
    kd, speed = rotor.cross_stiffness, float(rotor.speed_rad_s)
    same = refine_branch(base, kd, br, speed=speed, settings=st, max_depth=0)
    np.testing.assert_array_equal(same.amplitude, br.amplitude)
    fine = refine_branch(base, kd, br, speed=speed, settings=st)
    assert set(br.amplitude) <= set(fine.amplitude)
    assert np.all(np.diff(fine.amplitude) > 0)
    assert fine.converged.all() and np.all(fine.residual <= st.tolerance)
    # An inserted point is a cycle in its own right: re-solved alone from a crude guess
    # (its neighbour scaled), it comes back to the same lam.
    new = np.flatnonzero(~np.isin(fine.amplitude, br.amplitude))
    j = int(new[len(new) // 2])
    again = amplitude_branch(base, kd, fine.amplitude[j:j + 1], fine.coefficients[j - 1],
                             fine.omega[j - 1], fine.lam[j - 1], reference_dof=br.reference_dof,
                             speed=speed, settings=st)
    assert again.lam[0] == pytest.approx(fine.lam[j], rel=1e-7)
    with pytest.raises(ParameterError, match="increase"):
        refine_branch(base, kd, dataclasses.replace(br, amplitude=br.amplitude[::-1]),
                      speed=speed, settings=st)
    with pytest.raises(ParameterError, match="max_depth"):
        refine_branch(base, kd, br, speed=speed, settings=st, max_depth=-1)


def test_branch_folds_finds_the_vertex_of_a_parabola():
    u = np.linspace(-1.0, 1.0, 9)
    A = 1e-5 * np.exp(u)
    u_star, top = 0.13, 1.7
    lam = top - 2.0 * (u - u_star) ** 2
    n = A.size
    br = AutonomousBranch(A, lam, np.full(n, 1e3), np.zeros((n, 2, 3)), np.zeros(n),
                          np.ones(n, dtype=bool), 0, 1)
    (f,) = branch_folds(br)
    assert f["kind"] == "max"
    assert f["lam"] == pytest.approx(top, rel=1e-12)
    assert f["amplitude_m"] == pytest.approx(1e-5 * np.exp(u_star), rel=1e-12)
    assert branch_folds(dataclasses.replace(br, lam=u.copy())) == []      # monotone: no fold


def test_limit_cycles_checks_refine_depth_first():
    with pytest.raises(ParameterError, match="refine_depth"):
        whirl_hb.limit_cycles(limitcycle.validation_rotor(K_REF), refine_depth=-1)
