"""Frequency- and amplitude-consistent analyses of ROSS rotors on foil bearings.

``ross.rotor_example()`` with both bearings replaced by bump-foil bearings
from ``tables/swanson2006_mhb.json`` (equivalent bump per axis, 432 N, 60 um:
the operating point that reproduces the numbers of issue 12).

Oracles: ``table.lookup`` itself (interpolation over speed); ROSS's own
state matrix ``Rotor.A(speed)`` (rotor-speed coefficients, and at a critical
speed, where the mode whirls at the rotor speed, the consistent mode must be
one of its eigenvalues); the determinant root and the time decay of
:mod:`foilcoeffs.adapters.modal`; ROSS's ``run_unbalance_response`` with
constant bearings at the converged coefficients.
"""

from __future__ import annotations

import numpy as np
import pytest

import foilcoeffs as fc
from foilcoeffs.errors import OutOfRangeError, ParameterError

rs = pytest.importorskip("ross")

from foilcoeffs.adapters import campbell, forced, modal, modal_checks, stations  # noqa: E402
from foilcoeffs.adapters import ross_bearing as rb  # noqa: E402
from foilcoeffs.adapters import ross_table as rt  # noqa: E402

TABLE = fc.read_table("tables/swanson2006_mhb.json")
LOAD_N, AMP_M = 432.0, 6e-5
BEARING_NODES = (0, 6)

#: Issue 12 quotes its log decs to 2-3 digits, computed with ROSS's own
#: interpolation of user-chosen speeds; 3 % covers that (we get 0.2875 for its
#: 0.283) and still fails if C were taken at rotor speed (a factor of 24).
ISSUE_RTOL = 0.03
#: Acceptance of issue 12 for interpolation over speed against table.lookup.
INTERPOLATION_RTOL = 5e-3
#: K and C*omega of the massless-bump MHB table do not depend on frequency, so the
#: "smooth" interpolation is exact to round-off (measured 7e-16; README claims < 1e-12).
MASSLESS_ROUNDOFF = 1e-12
#: README figures are quoted to 3-4 digits; 1e-3 relative checks each as printed.
README_RTOL = 1e-3
#: Eigen-solves of ROSS's 84-state A agree to round-off ~1e-12; the fixed
#: point stops at 1e-9 in omega.
EIGEN_RTOL = 1e-7
#: Trapezoidal decay of 12 cycles at 2000 steps/cycle (see test_modal).
DECAY_RTOL = 1e-4
#: Our assembly vs ROSS's run_unbalance_response at the same constant
#: coefficients: both are direct linear solves.
FORCED_RTOL = 1e-9


@pytest.fixture(scope="module")
def example():
    return rs.rotor_example()


def _rotor(example, bearings):
    return rs.Rotor(example.shaft_elements, example.disk_elements, bearings)


@pytest.fixture(scope="module")
def foil_rotor(example):
    return _rotor(example, [rt.table_bearing(n, TABLE, LOAD_N, AMP_M) for n in BEARING_NODES])


def _first_whirl(a):
    ev = np.linalg.eigvals(a)
    ev = ev[ev.imag > 0.1]
    return ev[np.argsort(ev.imag)]


@pytest.fixture(scope="module")
def issue_rotor(example):
    """The rotor of issue 12, on the table it was measured with: the 0.1.0 shipped MHB table
    (4 harmonics, no truncation estimate), rebuilt here on the default grid."""
    g = fc.TableGrid.default()
    t4 = fc.build_table(fc.BumpModel.swanson2006(), g.frequency_hz, g.amplitude_m, g.static_load_n,
                        method="mhb", progress=False,
                        settings=fc.HarmonicSettings(harmonics=4, truncation=False))
    return _rotor(example, [rt.table_bearing(n, t4, LOAD_N, AMP_M) for n in BEARING_NODES])


@pytest.mark.parametrize("speed, rotor_speed_ld, consistent_ld",
                         [(3000.0, 0.012, 0.283), (1000.0, 0.053, 0.393)], ids=["3000", "1000"])
def test_issue_numbers(issue_rotor, speed, rotor_speed_ld, consistent_ld):
    ross_first = _first_whirl(issue_rotor.A(speed))[0]         # what run_modal uses: C at rotor speed
    assert modal.log_dec(ross_first) == pytest.approx(rotor_speed_ld, rel=ISSUE_RTOL)
    res = modal.consistent_modes(issue_rotor, speed, n_modes=4)
    first = res.modes[0]
    assert first.converged
    assert first.log_dec == pytest.approx(consistent_ld, rel=ISSUE_RTOL)
    assert first.log_dec > 5 * modal.log_dec(ross_first)


def test_readme_log_decs(foil_rotor):
    for speed, ross_ld, ld in ((3000.0, 0.0112, 0.274), (1000.0, 0.0483, 0.378)):
        assert modal.log_dec(_first_whirl(foil_rotor.A(speed))[0]) == pytest.approx(ross_ld, abs=6e-4)
        assert modal.consistent_modes(foil_rotor, speed, n_modes=2).modes[0].log_dec == pytest.approx(ld, abs=6e-4)


def test_campbell_of_a_ross_rotor_continues_each_mode(foil_rotor):
    cb = campbell.campbell(foil_rotor, [1000.0, 3000.0], n_modes=2)
    assert cb.converged.all()
    alone = modal.consistent_modes(foil_rotor, 3000.0, n_modes=2)
    np.testing.assert_allclose(np.sort(cb.frequency_rad_s[1]), alone.frequency_rad_s, rtol=EIGEN_RTOL)
    np.testing.assert_allclose(cb.log_dec[1][np.argsort(cb.frequency_rad_s[1])], alone.log_dec, rtol=EIGEN_RTOL)


def test_first_mode_cross_checks(foil_rotor):
    speed = 3000.0
    mode = modal.consistent_modes(foil_rotor, speed, n_modes=2).modes[0]
    guess = _first_whirl(foil_rotor.A(speed))[0]
    root = modal_checks.determinant_root(foil_rotor, speed, guess)
    assert abs(root - mode.eigenvalue) <= EIGEN_RTOL * abs(mode.eigenvalue)
    ld, wd = modal_checks.decay_log_dec(foil_rotor, speed, mode)
    assert ld == pytest.approx(mode.log_dec, rel=DECAY_RTOL)
    # the supports really are at the mode's own frequency: ROSS's A with frequency = whirl
    at_own = _first_whirl(foil_rotor.A(speed, frequency=mode.frequency_rad_s))
    assert np.min(np.abs(at_own - mode.eigenvalue)) <= EIGEN_RTOL * abs(mode.eigenvalue)


@pytest.mark.parametrize("speeds", [np.linspace(50, 3000, 12), np.geomspace(50, 3000, 5),
                                    np.linspace(100, 2500, 4)], ids=["linspace12", "geomspace5", "linspace4"])
def test_smooth_interpolation_is_within_half_a_percent(speeds):
    b = rb.bearing_from_table(0, TABLE, LOAD_N, AMP_M, speeds=speeds)
    w = np.random.default_rng(12).uniform(speeds[0], speeds[-1], 200)
    k_ref, c_ref = TABLE.lookup(w / (2 * np.pi), AMP_M, LOAD_N)
    k = np.array([b.K(x)[0, 0] for x in w])
    c = np.array([b.C(x)[1, 1] for x in w])
    assert np.max(np.abs(k / k_ref - 1)) < INTERPOLATION_RTOL
    assert np.max(np.abs(c / c_ref - 1)) < INTERPOLATION_RTOL
    assert np.max(np.abs(c / c_ref - 1)) < MASSLESS_ROUNDOFF


def test_linear_interpolation_in_speed_misses_damping_by_a_lot():
    """Characterisation of what issue 12 reported (C linear in speed between coarse nodes)."""
    speeds = np.linspace(50, 3000, 12)
    b = rb.bearing_from_table(0, TABLE, LOAD_N, AMP_M, speeds=speeds, interpolation="linear")
    w = 0.5 * (speeds[0] + speeds[1])
    c_ref = float(TABLE.lookup(w / (2 * np.pi), AMP_M, LOAD_N)[1])
    assert abs(b.C(w)[0, 0] / c_ref - 1) > 0.3


def test_table_bearing_is_the_table_at_every_frequency():
    b = rt.table_bearing(0, TABLE, LOAD_N, AMP_M)
    w = np.random.default_rng(3).uniform(40.0, 12000.0, 50)
    k_ref, c_ref = TABLE.lookup(w / (2 * np.pi), AMP_M, LOAD_N)
    np.testing.assert_allclose([b.K(x)[0, 0] for x in w], k_ref, rtol=1e-12)
    np.testing.assert_allclose([b.C(x)[1, 1] for x in w], c_ref, rtol=1e-12)
    with pytest.raises(OutOfRangeError, match=r"bearing asked at frequency 20\.0 rad/s .* outside the table's range"):
        b.C(20.0)


def test_save_is_refused_with_the_reason(foil_rotor, example, tmp_path):
    with pytest.raises(ParameterError, match="cannot be saved with Rotor.save: it evaluates a foilcoeffs table"):
        foil_rotor.save(tmp_path / "r.toml")
    smooth = _rotor(example, [rb.bearing_from_table(n, TABLE, LOAD_N, AMP_M) for n in BEARING_NODES])
    with pytest.raises(ParameterError, match="'smooth' interpolation over speed"):
        smooth.save(tmp_path / "s.toml")


@pytest.mark.slow
def test_critical_speeds_replace_run_critical_speed(foil_rotor):
    with pytest.raises(OutOfRangeError, match="critical_speeds"):
        foil_rotor.run_critical_speed(num_modes=8)
    crit = campbell.critical_speeds(foil_rotor, (60.0, 450.0), n_modes=4, n_grid=6)
    assert len(crit) == 4
    np.testing.assert_allclose([c["speed_rad_s"] for c in crit], [109.09, 109.86, 355.76, 378.0], rtol=README_RTOL)
    np.testing.assert_allclose([c["log_dec"] for c in crit], [0.422, 0.432, 0.940, 0.829], rtol=2 * README_RTOL)
    for c in crit:
        s = c["speed_rad_s"]
        # at a critical speed ROSS's rotor-speed evaluation is exact for that mode
        ev = _first_whirl(foil_rotor.A(s))
        i = int(np.argmin(np.abs(ev.imag - s)))
        assert ev[i].imag == pytest.approx(s, rel=EIGEN_RTOL)
        assert modal.log_dec(ev[i]) == pytest.approx(c["log_dec"], rel=EIGEN_RTOL)


def test_ring_route_passes_lookup_kwargs_on():
    """The ring route (angle_rad=) honours lookup_kwargs: its K/C are the station sums of
    table.lookup with those options (an independent sum here), and a misspelt key is refused."""
    ang = np.deg2rad([90.0, 210.0, 330.0])
    load, amp = 323.0, 1.3 * AMP_M                        # between the table's nodes, sliding
    f = float(TABLE.frequency_hz[7])                      # a node: ROSS's speed interpolation is exact
    k, c = TABLE.lookup(f, amp, load, method="pchip")
    k_lin, _ = TABLE.lookup(f, amp, load)
    assert abs(float(k) / float(k_lin) - 1) > 1e-4       # the option matters at this point
    n = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    k_ref = float(k) * n.T @ n
    c_ref = float(c) * n.T @ n
    for make in (rb.bearing_from_table, rt.table_bearing):
        brg = make(0, TABLE, load, amp, angle_rad=ang, lookup_kwargs={"method": "pchip"})
        speed = 2 * np.pi * f
        np.testing.assert_allclose(np.asarray(brg.K(speed))[:2, :2], k_ref, rtol=1e-12, atol=1e-6)
        np.testing.assert_allclose(np.asarray(brg.C(speed))[:2, :2], c_ref, rtol=1e-12, atol=1e-9)
        with pytest.raises(ParameterError, match="got keyword 'methd'.*did you mean 'method'"):
            make(0, TABLE, load, amp, angle_rad=ang, lookup_kwargs={"methd": "pchip"})


def test_no_bearings_is_an_error(example):
    bare = rs.Rotor(example.shaft_elements, example.disk_elements, [])
    with pytest.raises(ParameterError, match="has no bearing elements"):
        modal.consistent_modes(bare, 1000.0)
    with pytest.raises(ParameterError, match="has no bearing elements"):
        stations.ross_system(bare, [stations.FoilStations(0, TABLE, 50.0)])


def _constant_bearing(n, k, c):
    return rb.bearing_element(n, rb.coefficient_arrays(rb.constant_provider(k, c), [100.0]))


def test_amplitude_consistent_unbalance_matches_ross_at_the_converged_coefficients(example):
    placeholder = _rotor(example, [_constant_bearing(n, np.eye(2) * 1e6, np.eye(2) * 1e2) for n in BEARING_NODES])
    sysm = stations.ross_system(placeholder, [stations.FoilStations(n, TABLE, 50.0) for n in BEARING_NODES])
    speed = 500.0
    p = forced.consistent_response(sysm, speed, forced.unbalance_force(sysm, ("2_x", "2_y"), 3e-4, speed))
    assert p.n_solutions == 1
    s = p.solutions[0]
    assert s.converged and np.all(s.damping_n_s_per_m > 0)          # sliding, not stuck
    ks, cs = s.stiffness_n_per_m, s.damping_n_s_per_m
    ref = _rotor(example, [_constant_bearing(n, np.diag(ks[2 * i:2 * i + 2]), np.diag(cs[2 * i:2 * i + 2]))
                           for i, n in enumerate(BEARING_NODES)])
    q = np.asarray(ref.run_unbalance_response(2, 3e-4, 0.0, frequency=[speed]).forced_resp)[:, 0]
    np.testing.assert_allclose(s.response, q, rtol=FORCED_RTOL, atol=FORCED_RTOL * np.abs(q).max())
    # each station's amplitude is its journal's orbit along its axis
    for st, a in zip(sysm.stations, s.station_amplitudes_m):
        assert abs(st.direction @ q[list(st.dofs)]) == pytest.approx(a, rel=1e-8)


def test_amplitude_scaled_modes_of_a_ross_rotor(example):
    """Each bump station at its share of the mode (largest at 60 um; the softer bearing moves
    more): ROSS's own A, with constant
    bearings at those stations' table coefficients and the mode's frequency, has the mode."""
    placeholder = _rotor(example, [_constant_bearing(n, np.eye(2) * 1e6, np.eye(2) * 1e2) for n in BEARING_NODES])
    loads = (LOAD_N, 150.0)                                           # unequal bearings
    sysm = stations.ross_system(placeholder, [stations.FoilStations(n, TABLE, ld) for n, ld in zip(BEARING_NODES, loads)])
    mats = modal.system_matrices(sysm, amplitude_m=AMP_M)
    mode = modal.consistent_modes(sysm, 3000.0, n_modes=2, amplitude_m=AMP_M).modes[0]
    assert mode.converged
    amps = mats.station_amplitudes(mode.shape)
    assert amps.max() == pytest.approx(AMP_M, rel=1e-12) and amps.min() < 0.9 * AMP_M   # scaled mode shape: round-off
    f_hz = mode.frequency_rad_s / (2 * np.pi)
    kc = [TABLE.lookup(f_hz, a, loads[i // 2]) for i, a in enumerate(amps)]
    ref = _rotor(example, [_constant_bearing(n, np.diag([float(kc[2 * i][0]), float(kc[2 * i + 1][0])]),
                                             np.diag([float(kc[2 * i][1]), float(kc[2 * i + 1][1])]))
                           for i, n in enumerate(BEARING_NODES)])
    ev = _first_whirl(ref.A(3000.0))
    assert np.min(np.abs(ev - mode.eigenvalue)) <= EIGEN_RTOL * abs(mode.eigenvalue)


def test_small_unbalance_is_stuck_exactly_and_lost_contact_stations_drop(example):
    placeholder = _rotor(example, [_constant_bearing(n, np.eye(2) * 1e6, np.eye(2) * 1e2) for n in BEARING_NODES])
    ang = np.deg2rad([90.0, 210.0, 330.0])
    loads = [300.0, 0.0, 150.0]                 # e.g. a static equilibrium where bump 1 lost contact
    sysm = stations.ross_system(placeholder, [stations.FoilStations(n, TABLE, loads, angle_rad=ang)
                                            for n in BEARING_NODES])
    assert len(sysm.stations) == 4
    p = forced.consistent_response(sysm, 300.0, forced.unbalance_force(sysm, ("2_x", "2_y"), 1e-7, 300.0))
    s = p.solutions[0]
    assert np.all(s.station_amplitudes_m < TABLE.amplitude_m[0])
    assert np.all(s.stiffness_n_per_m == TABLE.model.k1) and np.all(s.damping_n_s_per_m == 0.0)
