"""Amplitude-consistent linearisation (``adapters.forced``) against the rotor-level MHB.

The same rigid Jeffcott rotor (``jeffcott_rotor(15.0)``) on 4-bump
``BumpRing`` supports is solved by

* ``forced.unbalance_sweep`` (one harmonic, each bump station at its own
  orbit amplitude) with three coefficient providers: the closed form
  (corrected Eq. 10, harmonic tip *displacement*), the shipped ``eq10``
  table and the shipped ``mhb`` table (built under harmonic *force* per
  bump), both through ``stations.StuckAwareTable``;
* ``rotor_mhb.unbalance_response`` with 8 harmonics, every bump nonlinear,
  with Floquet stability: the reference.

Two cases:

* ``A``: one ring, 60 N per bump, no damper, 5e-5 kg m, 300-900 rad/s:
  stuck up to 500 rad/s, sliding above, no fold, no lift-off.
* ``B``: two rings, 100 N per bump, 100 N s/m damper, 5e-4 kg m,
  400-700 rad/s: the jump band of docs/guide/rotorhb.md (folds at 459 and
  471 rad/s), lift-off at 500 and 550 rad/s.

Amplitudes compared: half the peak-to-peak x displacement of the MHB
solution against the linear phasor amplitude ``|Q_x|``.
"""

import warnings

import numpy as np
import pytest

import foilcoeffs as fc
from foilcoeffs.adapters import forced, resonance, rotor_mhb, stations
from foilcoeffs.adapters.resonance_check import FLAG_RTOL
from foilcoeffs.adapters.rotor import BumpRing, jeffcott_rotor
from foilcoeffs.adapters.statespace import Support

pytestmark = pytest.mark.slow

#: All bumps stuck: both sides solve the same linear equations (MHB residual
#: tolerance 1e-9 relative; measured difference below 1e-12).
STUCK_RTOL = 1e-9
#: Closed-form linearisation vs MHB where bumps slide away from folds and
#: lift-off. Measured at most 1.8 % (case A, 600 rad/s, the steep
#: stick-to-slip onset), 0.9 % at B/400, at most 0.5 % elsewhere; the limit is
#: the resonance check's own flag threshold (resonance_check.FLAG_RTOL = 3 %).
#: The 8-harmonic reference is within 0.03 % of 16 harmonics at these points.
SLIDING_RTOL = FLAG_RTOL
#: ``eq10`` table: the closed form plus the table's trilinear interpolation in
#: ln f, ln a, ln F0. Measured at most 4.4 % (A/600: table K 2 % above the
#: closed form's on the steep onset) and 3.6 % at B/400 (3.7 um, at the stick
#: amplitude 3.69 um: interpolating a stuck and a sliding cell gives C 21 x
#: the closed form's there); limit 5 %.
EQ10_TABLE_RTOL = 0.05
#: ``mhb`` table: built under harmonic *force* per bump, while a ring bump is
#: driven by a nearly harmonic *displacement* (circular whirl); at 6.4 um,
#: 111 Hz its K is 9 % below the displacement-driven loop's. Measured at most
#: 4.5 % (A/800); limit 6 %.
MHB_TABLE_RTOL = 0.06
#: Near the jump (B at 450 and 465 rad/s, below and inside the fold band) the
#: linearisation must be off by more than the flag threshold; measured
#: closed form -10.9 % and -6.3 %, eq10 table -22 % and -19 %, mhb table +81 %.
NEAR_JUMP_MIN_ERROR = FLAG_RTOL
#: Two implementations of the same closed-form linearisation (forced: Newton
#: on per-station amplitudes; resonance: brentq on one amplitude) solve to
#: 1e-10 (forced, in ln amplitude) and 1e-10 relative (brentq); measured 1.6e-10.
IMPLEMENTATION_RTOL = 1e-8

#: The 8-harmonic reference against 16 harmonics: measured at most 0.03 % at the
#: sliding points and 0.46 % at 450 rad/s (steep rise before the fold).
REFERENCE_RTOL_SLIDING = 1e-3
REFERENCE_RTOL_NEAR_JUMP = 1e-2

MODEL = fc.BumpModel.swanson2006()
HARMONICS = 8

CASES = {
    "A": dict(n_rings=1, load_n=60.0, damper=0.0, unbalance=5e-5,
              speeds=(300.0, 400.0, 500.0, 600.0, 700.0, 800.0, 900.0)),
    "B": dict(n_rings=2, load_n=100.0, damper=100.0, unbalance=5e-4,
              speeds=(400.0, 450.0, 465.0, 500.0, 550.0, 600.0, 700.0)),
}
#: (case, speed) where bumps slide, no fold, no lift-off: the linearisation's domain.
SLIDING = {"A": (600.0, 700.0, 800.0, 900.0), "B": (400.0, 600.0, 700.0)}
STUCK = {"A": (300.0, 400.0, 500.0)}
NEAR_JUMP = {"B": (450.0, 465.0)}
LIFT_OFF = {"B": (500.0, 550.0)}


def _rotor(case, provider):
    c = CASES[case]
    sups = [BumpRing(("x", "y"), MODEL, c["load_n"], 4, provider=provider, name=f"R{i}")
            for i in range(c["n_rings"])]
    if c["damper"]:
        sups.append(Support.fixed(("x", "y"), 0.0, c["damper"], name="damper"))
    return jeffcott_rotor(15.0).supported(sups)


@pytest.fixture(scope="module")
def providers():
    return {"closed_form": None,
            "eq10_table": stations.StuckAwareTable(fc.read_table("tables/swanson2006_eq10.json")),
            "mhb_table": stations.StuckAwareTable(fc.read_table("tables/swanson2006_mhb.json"))}


@pytest.fixture(scope="module")
def solved(providers):
    out = {}
    for case, c in CASES.items():
        sp = np.array(c["speeds"])
        lin = {nm: forced.unbalance_sweep(stations.supported_rotor_system(_rotor(case, p)), sp,
                                          ("x", "y"), c["unbalance"])
               for nm, p in providers.items()}
        mhb = rotor_mhb.unbalance_response(_rotor(case, None), {("x", "y"): c["unbalance"]}, sp,
                                           harmonics=HARMONICS)
        out[case] = (sp, lin, mhb)
    return out


def _at(sp, speed):
    return int(np.flatnonzero(sp == speed)[0])


def _rel_errors(solved, case, speed):
    sp, lin, mhb = solved[case]
    i = _at(sp, speed)
    ref = mhb.result.dof_amplitude("x")[i]
    return {nm: [s.amplitude(0) / ref - 1.0 for s in sw.points[i].solutions] for nm, sw in lin.items()}


def test_reference_converged(solved):
    for case, (_, _, mhb) in solved.items():
        assert mhb.result.converged.all(), case
        assert mhb.stable.all(), case          # the sequential sweep stays on stable branches


def test_reference_harmonic_convergence(solved):
    """8 vs 16 harmonics: the reference's own error is far below the differences compared."""
    for case, c in CASES.items():
        sp, _, mhb = solved[case]
        pts = [w for w in SLIDING.get(case, ()) + NEAR_JUMP.get(case, ())]
        fine = rotor_mhb.unbalance_response(_rotor(case, None), {("x", "y"): c["unbalance"]}, sp,
                                            harmonics=2 * HARMONICS, stability=False)
        for w in pts:
            i = _at(sp, w)
            tol = REFERENCE_RTOL_NEAR_JUMP if w in NEAR_JUMP.get(case, ()) else REFERENCE_RTOL_SLIDING
            assert mhb.result.dof_amplitude("x")[i] == pytest.approx(fine.result.dof_amplitude("x")[i],
                                                                     rel=tol), (case, w)


def test_all_stuck_is_the_same_linear_system(solved):
    for case, speeds in STUCK.items():
        sp, lin, mhb = solved[case]
        for w in speeds:
            i = _at(sp, w)
            assert mhb.result.stuck[i].all()
            for nm, sw in lin.items():
                (sol,) = sw.points[i].solutions
                assert np.all(sol.damping_n_s_per_m == 0.0) and np.all(sol.stiffness_n_per_m == MODEL.k1)
                assert sol.amplitude(0) == pytest.approx(mhb.result.dof_amplitude("x")[i], rel=STUCK_RTOL), nm


def test_sliding_agreement(solved):
    limits = {"closed_form": SLIDING_RTOL, "eq10_table": EQ10_TABLE_RTOL, "mhb_table": MHB_TABLE_RTOL}
    for case, speeds in SLIDING.items():
        sp, _, mhb = solved[case]
        for w in speeds:
            i = _at(sp, w)
            assert not mhb.result.stuck[i].all() and not mhb.result.lift_off[i].any()
            err = _rel_errors(solved, case, w)
            (e,) = err["closed_form"]                     # unique, and within the flag threshold
            assert abs(e) <= SLIDING_RTOL, (case, w, e)
            for nm in ("eq10_table", "mhb_table"):
                if case == "B" and w == 600.0 or (nm == "mhb_table" and case == "B" and w == 700.0):
                    continue                              # near lift-off: see test_tables_fail_near_lift_off
                (e,) = err[nm]
                assert abs(e) <= limits[nm], (nm, case, w, e)


def test_mhb_table_is_the_wrong_drive_for_ring_bumps(solved):
    """Away from the stick-slip onset the force-driven table is ~4 % low, the closed form < 0.5 %."""
    for w in (700.0, 800.0, 900.0):
        err = _rel_errors(solved, "A", w)
        assert err["mhb_table"][0] < -0.03 < -2 * abs(err["closed_form"][0]), (w, err)


def test_error_grows_near_the_jump(solved):
    worst_sliding = max(abs(_rel_errors(solved, c, w)["closed_form"][0])
                        for c, ws in SLIDING.items() for w in ws)
    for case, speeds in NEAR_JUMP.items():
        sp, _, mhb = solved[case]
        for w in speeds:
            i = _at(sp, w)
            assert not mhb.result.lift_off[i].any()       # the lower branch, before the jump
            err = _rel_errors(solved, case, w)
            (e,) = err["closed_form"]
            assert e < -NEAR_JUMP_MIN_ERROR and abs(e) > 2 * worst_sliding, (w, e)
            for nm in ("eq10_table", "mhb_table"):
                assert all(abs(x) > NEAR_JUMP_MIN_ERROR for x in err[nm]), (nm, w, err[nm])


def test_lift_off_is_reported_by_both(solved):
    for case, speeds in LIFT_OFF.items():
        sp, lin, mhb = solved[case]
        for w in speeds:
            i = _at(sp, w)
            assert mhb.result.lift_off[i].all()          # every bump of both rings lifts off
            for nm, sw in lin.items():
                p = sw.points[i]
                # every start fails; at least one says lift-off (others: Newton left the
                # table's amplitude range or did not converge)
                assert p.n_solutions == 0 and any("lift" in f for f in p.failures), (nm, p.failures[:1])
            assert np.isnan(lin["closed_form"].amplitude(0)[i])


def test_tables_fail_near_lift_off(solved):
    """MHB: no lift-off at 600 rad/s (13 um deflection left); the closed form agrees.

    The tables cannot answer: the trilinear stencil of the station's point
    (about 100 um, 117 N) reaches the 93.5 N load node, whose 91 um cell is
    lifted off, so no start converges (InvalidCellError "flagged lift_off",
    or Newton leaving the table). Reported, not silent - but a false lift-off.
    """
    sp, lin, mhb = solved["B"]
    i = _at(sp, 600.0)
    assert not mhb.result.lift_off[i].any() and mhb.result.bump_min_deflection[i].min() > 1e-5
    assert lin["closed_form"].points[i].n_solutions == 1
    for nm in ("eq10_table", "mhb_table"):
        p = lin[nm].points[i]
        assert p.n_solutions == 0 and any("flagged lift_off" in f for f in p.failures), nm


def test_jump_band_branches(solved):
    """In the fold band the MHB has three branches; the linearisation sees only the lowest."""
    c = CASES["B"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fc.ConvergenceWarning)
        arc = rotor_mhb.unbalance_response(_rotor("B", None), {("x", "y"): c["unbalance"]},
                                           [440.0, 490.0], harmonics=HARMONICS, method="arclength")
    lo, hi = sorted(arc.folds)
    assert lo < 465.0 < hi
    w, a = arc.result.omega, arc.result.dof_amplitude("x")
    stable, lifted = arc.stable, arc.result.lift_off.any(axis=1)
    branches = []
    for k in range(w.size - 1):
        if (w[k] - 465.0) * (w[k + 1] - 465.0) <= 0 and w[k] != w[k + 1]:
            t = (465.0 - w[k]) / (w[k + 1] - w[k])
            branches.append((a[k] + t * (a[k + 1] - a[k]), bool(stable[k] and stable[k + 1]),
                             bool(lifted[k] or lifted[k + 1])))
    branches.sort()
    assert [(s, lf) for _, s, lf in branches] == [(True, False), (False, True), (True, True)]
    sp, lin, mhb = solved["B"]
    p = lin["closed_form"].points[_at(sp, 465.0)]
    # forced: one solution (the lower branch, 6 % low); the starts that head for the
    # upper branches end in lift-off messages: the unstable middle branch and the stable
    # upper one both lift off, outside the linear model.
    assert p.n_solutions == 1 and p.failures and all("lifts the tip off" in f for f in p.failures)
    assert p.solutions[0].amplitude(0) < branches[0][0]
    assert mhb.result.dof_amplitude("x")[_at(sp, 465.0)] == pytest.approx(branches[0][0], rel=1e-3)


def test_forced_equals_the_resonance_linearisation(solved):
    """Same closed-form linearisation, two implementations (symmetric rings: one amplitude)."""
    for case, c in CASES.items():
        sp, lin, _ = solved[case]
        res = resonance.rotor_unbalance_response(_rotor(case, None), ("x", "y"), c["unbalance"], sp,
                                                 nonlinear=False)
        ref = res.sweep.amplitude_max.to_numpy()
        got = lin["closed_form"].amplitude(0)
        ok = np.isfinite(got)
        assert np.array_equal(ok, np.isfinite(ref)), case
        np.testing.assert_allclose(got[ok], ref[ok], rtol=IMPLEMENTATION_RTOL)
