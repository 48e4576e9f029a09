"""The fast rotor sweep and batched Floquet against the plain implementations they replace.

Oracles:
* the plain one-point-at-a-time natural continuation loop
  (``rotor_natural._sequential_reference``: one ``solve_rotor`` per attempt), across a
  jump band in both sweep directions, where the branch followed depends on the history;
* direct time integration of every bump's exact force law (rigid bench rotor);
* the point-by-point Floquet monodromy (``floquet._floquet_reference``);
* the benchmark's rows: present, finite, and paired within the stated accuracy.
"""

from __future__ import annotations

import numpy as np
import pytest

from foilcoeffs import BumpModel, HarmonicSettings, ParameterError
from foilcoeffs.solvers.floquet import _floquet_reference, floquet_multipliers
from foilcoeffs.solvers.rotor_bench import ACCURACY, bench_rotor, rotor_mhb_bench
from foilcoeffs.solvers.rotor_continuation import rotor_sweep
from foilcoeffs.solvers.rotor_hb import _summaries
from foilcoeffs.solvers.rotor_natural import _sequential_reference, natural_sweep
from foilcoeffs.solvers.rotor_system import Excitation, RotorBump, RotorSystem
from foilcoeffs.solvers.rotor_timeint import integrate_rotor

MODEL = BumpModel.swanson2006()

#: Fast sweep against the plain loop: both are Newton solutions of the same equations to a
#: residual of 1e-9 of the force scale from the same predictors (measured: 1e-12 relative);
#: another branch differs by percent.
SAME_RTOL = 1e-8
#: Batched against point-by-point Floquet multipliers: the same matrices; the batched
#: scaled-Taylor exponential (remainder 7e-16 per sample) against scipy's Pade, over a
#: 256-sample product (measured: 6e-12 on the bench sweep).
MULTIPLIER_ATOL = 1e-10
#: Brief: MHB amplitude within 0.5 % of time integration.
TIME_RTOL = 0.005
#: A jump band: up and down sweeps differ there by more than this fraction (it is ~4x).
HYSTERESIS = 0.5


def jump_rotor():
    """Bench rotor with a 100 N*s/m damper and 5e-4 kg*m unbalance: a jump band near 470 rad/s."""
    x0 = 2.0 * 100.0 / (MODEL.loading_stiffness + MODEL.unloading_stiffness)
    bumps = tuple(RotorBump((0, 1), a, MODEL, x0) for _ in "AB" for a in np.arange(4) * np.pi / 2)
    system = RotorSystem(15.0 * np.eye(2), 100.0 * np.eye(2), np.zeros((2, 2)), bumps)
    return system, Excitation(unbalance=((0, 1, 5e-4, 0.0),))


def _rel(a, b):
    return np.abs(a - b).max(axis=(1, 2)) / np.abs(b).max(axis=(1, 2))


def test_fast_sweep_equals_plain_loop_on_the_bench_rotor():
    system, ex = bench_rotor()
    w = np.linspace(100.0, 900.0, 48)
    st = HarmonicSettings(harmonics=4)
    Qr, rr, _ = _sequential_reference(system, ex, w, None, st)
    Q, r, _, _ = natural_sweep(system, ex, w, None, st, lanes=8)
    assert (rr <= st.tolerance).all() and (r <= st.tolerance).all()
    assert _rel(Q, Qr).max() <= SAME_RTOL
    # and through the public sweep (lanes=1 is the plain loop)
    a = rotor_sweep(system, ex, w, settings=st, stability=False).result.amplitude
    b = rotor_sweep(system, ex, w, settings=st, stability=False, lanes=1).result.amplitude
    np.testing.assert_allclose(a, b, rtol=SAME_RTOL)


@pytest.mark.slow
@pytest.mark.parametrize("direction", ["up", "down"])
def test_fast_sweep_follows_the_plain_loop_across_the_jump(direction):
    """25 speeds over 430-510 rad/s in 4 segments: a segment that starts inside the band
    lands on the other branch, fails its check and is re-solved (the up sweep); the
    result is the plain loop's on either side of the jump, in both directions."""
    system, ex = jump_rotor()
    w = np.linspace(430.0, 510.0, 25)
    if direction == "down":
        w = w[::-1]
    st = HarmonicSettings(harmonics=4)
    Qr, rr, _ = _sequential_reference(system, ex, w, None, st)
    Q, r, _, repaired = natural_sweep(system, ex, w, None, st, lanes=4)
    assert (rr <= st.tolerance).all() and (r <= st.tolerance).all()
    assert _rel(Q, Qr).max() <= SAME_RTOL
    if direction == "up":
        assert repaired > 0                     # the check and repair path ran
    # The band is real: up and down sweeps sit on different branches somewhere inside it.
    other, _, _ = _sequential_reference(system, ex, w[::-1], None, st)
    amp = np.hypot(Qr[:, 0, 1], Qr[:, 0, 2])
    amp_other = np.hypot(other[::-1, 0, 1], other[::-1, 0, 2])
    assert np.max(np.abs(amp / amp_other - 1.0)) > HYSTERESIS


@pytest.mark.slow
def test_fast_sweep_matches_time_integration():
    """The bench rotor swept in 6 segments at 8 harmonics, against time integration at 5
    speeds including the peak region (every 7th point)."""
    system, ex = bench_rotor()
    w = np.linspace(300.0, 800.0, 36)
    st = HarmonicSettings(harmonics=8)
    Q, r, its, _ = natural_sweep(system, ex, w, None, st, lanes=6)
    res = _summaries(system, Q, w, w.copy(), r, its, st)
    assert res.converged.all()
    pick = np.r_[np.arange(3, 36, 7), np.argmax(res.amplitude[:, 0])]
    tr = integrate_rotor(system, ex, w[pick], periods=100, steps_per_period=256)
    assert tr.settled.all()
    np.testing.assert_allclose(res.amplitude[pick], tr.amplitude, rtol=TIME_RTOL)


def test_batched_floquet_equals_point_by_point():
    """Stuck, sliding and lifted-off points of the jump rotor (upper branch), plus a
    gyroscopic system (the damping term differs per point)."""
    system, ex = jump_rotor()
    st = HarmonicSettings(harmonics=4)
    w = np.array([300.0, 455.0, 466.0, 480.0, 700.0])
    res = rotor_sweep(system, ex, w, settings=st, stability=False, lanes=1).result
    assert res.lift_off.any() and res.stuck.all(axis=1).any() and (~res.stuck).any()
    G = np.zeros((4, 4))
    G[0, 1], G[1, 0] = 0.05, -0.05
    K = np.zeros((4, 4))
    K[np.ix_([0, 2], [0, 2])] = K[np.ix_([1, 3], [1, 3])] = 2e7 * np.array([[1, -1], [-1, 1]])
    gyro = RotorSystem(np.diag([15.0, 15.0, 2.0, 2.0]), 50.0 * np.eye(4), K,
                       tuple(RotorBump((2, 3), a, MODEL, 5e-5) for a in np.arange(4) * np.pi / 2),
                       gyroscopic=G)
    gres = rotor_sweep(gyro, Excitation(unbalance=((0, 1, 2e-4, 0.0),)), [400.0, 800.0],
                       settings=st, stability=False, lanes=1).result
    for sys_, r in ((system, res), (gyro, gres)):
        a, b = floquet_multipliers(sys_, r, st), _floquet_reference(sys_, r, st)
        for x, y in zip(a.multipliers, b.multipliers):
            # matched as sets: repeated multipliers (a symmetric rotor) sort either way
            assert x.size == y.size
            dist = np.abs(x[:, None] - y[None, :])
            assert dist.min(axis=1).max() <= MULTIPLIER_ATOL
            assert dist.min(axis=0).max() <= MULTIPLIER_ATOL
        np.testing.assert_allclose(a.max_modulus, b.max_modulus, atol=MULTIPLIER_ATOL)
        assert np.array_equal(a.stable, b.stable)


@pytest.mark.slow
def test_bench_rows_present_finite_and_paired():
    rows = rotor_mhb_bench(quick=True, speeds=np.linspace(100.0, 900.0, 12))
    names = " | ".join(r["name"] for r in rows)
    for part in ("cheapest within 0.5 %", "one speed at a time", "segments side by side",
                 "Floquet", "linearisation"):
        assert part in names
    for r in rows:
        assert np.isfinite(r["value"]) and r["value"] > 0
        if r["baseline"] is not None:
            assert np.isfinite(r["ratio"]) and r["ratio"] > 0
    head = next(r for r in rows if r.get("role") == "headline")
    assert head["error"] <= ACCURACY and head["baseline_error"] <= ACCURACY
    assert head["baseline_settled"] == 12


def test_bad_lanes_raise_naming_the_field():
    system, ex = bench_rotor()
    with pytest.raises(ParameterError, match="lanes"):
        rotor_sweep(system, ex, [300.0, 400.0], lanes=0, stability=False)


#: Batched scaling-and-squaring exponential against scipy's Pade expm, relative
#: to the norm of the result (degree-13 Taylor on norm <= 0.5: truncation 7e-16,
#: squaring amplifies rounding by the condition of the flow).
EXPM_RTOL = 1e-12


def test_batched_exponential_matches_scipy_expm():
    from scipy.linalg import expm
    from foilcoeffs.solvers.floquet import _expm_stack
    rng = np.random.default_rng(7)
    d = 10
    mats = []
    for scale in (1e-4, 1e-2, 0.3, 1.0, 5.0, 40.0):
        mats.append(scale * rng.standard_normal((d, d)) / np.sqrt(d))
    # A stiff, lightly damped oscillator flow over one sample (as in the monodromy).
    k, c, h = 6e6, 50.0, 2 * np.pi / (800.0 * 64)
    osc = np.array([[0.0, 1.0], [-k, -c]]) * h
    mats.append(np.kron(np.eye(d // 2), osc))
    A = np.array(mats)
    E = _expm_stack(A)
    for a, e in zip(A, E):
        ref = expm(a)
        assert np.linalg.norm(e - ref) <= EXPM_RTOL * np.linalg.norm(ref)
    assert _expm_stack(np.zeros((0, 3, 3))).shape == (0, 3, 3)
