"""Support matrices: ring symmetry, rank-one projections, rotation, shapes, errors.

References: hand-computed projections n n^T, the rotation identity
K(theta + phi) = R K R^T, and the closed form at table nodes.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import foilcoeffs as fc
from foilcoeffs.tables.bearing import support_coefficients, support_matrices
from foilcoeffs.errors import InvalidCellError, OutOfRangeError, ParameterError
from foilcoeffs.tables.table import _closed_form_table

MODEL = fc.BumpModel.swanson2006()
TABLE = _closed_form_table(MODEL, np.geomspace(20.0, 500.0, 6), np.geomspace(1e-6, 2e-5, 7),
                           np.geomspace(50.0, 400.0, 5))

#: Sums of N terms of size |K_i| (~1e6) with cos/sin rounding: a few ulps per term.
RTOL_SUM = 1e-13
#: Off-diagonal cancellation in a ring: absolute error relative to the trace.
ATOL_CANCEL = 1e-14


def rotation(phi):
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s], [s, c]])


@pytest.mark.parametrize("n", [3, 4, 7, 12], ids=lambda n: f"N={n}")
def test_isotropic_ring(n):
    theta = 0.3 + 2 * np.pi * np.arange(n) / n
    K, C = support_matrices(TABLE, theta, 150.0, 6e-6, 80.0)
    k1, c1 = TABLE.lookup(80.0, 6e-6, 150.0)
    for M, m1 in ((K, k1), (C, c1)):
        assert M[0, 0] == pytest.approx(n * m1 / 2, rel=RTOL_SUM)
        assert M[1, 1] == pytest.approx(n * m1 / 2, rel=RTOL_SUM)
        assert abs(M[0, 1]) <= ATOL_CANCEL * n * m1 and M[0, 1] == M[1, 0]


@pytest.mark.parametrize("theta", [0.0, np.pi / 2, 2.0, -0.7], ids=["x", "y", "2rad", "-0.7rad"])
def test_single_station_is_rank_one_projection(theta):
    K, C = support_matrices(TABLE, [theta], 120.0, 4e-6, 60.0)
    k, c = TABLE.lookup(60.0, 4e-6, 120.0)
    c_, s_ = np.cos(theta), np.sin(theta)
    proj = np.array([[c_ * c_, c_ * s_], [s_ * c_, s_ * s_]])       # n n^T by hand
    np.testing.assert_allclose(K, k * proj, rtol=RTOL_SUM, atol=RTOL_SUM * k)
    np.testing.assert_allclose(C, c * proj, rtol=RTOL_SUM, atol=RTOL_SUM * c)
    assert abs(np.linalg.det(K)) <= 1e-9 * k * k


@settings(max_examples=40, deadline=None)
@given(phi=st.floats(-np.pi, np.pi), seed=st.integers(0, 2**32 - 1))
def test_rotating_all_stations_rotates_the_matrices(phi, seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 6))
    theta = rng.uniform(0, 2 * np.pi, n)
    load = rng.uniform(60.0, 350.0, n)
    amp = rng.uniform(1.5e-6, 1.5e-5, n)
    K, C = support_matrices(TABLE, theta, load, amp, 90.0)
    K2, C2 = support_matrices(TABLE, theta + phi, load, amp, 90.0)
    R = rotation(phi)
    scale_k, scale_c = np.abs(K).max(), np.abs(C).max() + 1e-300
    np.testing.assert_allclose(K2, R @ K @ R.T, rtol=0, atol=1e-13 * scale_k * n)
    np.testing.assert_allclose(C2, R @ C @ R.T, rtol=0, atol=1e-13 * scale_c * n)
    assert np.array_equal(K, K.T) and np.array_equal(C, C.T)


def test_frequency_sweep_shape_and_values():
    theta = np.array([0.1, 1.9, 3.5])
    load = np.array([80.0, 200.0, 300.0])
    amp = np.array([3e-6, 8e-6, 1.2e-5])
    f = np.array([25.0, 60.0, 250.0, 480.0])
    K, C = support_matrices(TABLE, theta, load, amp, f)
    assert K.shape == C.shape == (4, 2, 2)
    for m, fm in enumerate(f):
        Km, Cm = support_matrices(TABLE, theta, load, amp, fm)
        np.testing.assert_allclose(K[m], Km, rtol=RTOL_SUM)
        np.testing.assert_allclose(C[m], Cm, rtol=RTOL_SUM)
        ref = sum(TABLE.lookup(fm, a, s)[0] * np.outer([np.cos(t), np.sin(t)], [np.cos(t), np.sin(t)])
                  for t, s, a in zip(theta, load, amp))
        np.testing.assert_allclose(K[m], ref, rtol=RTOL_SUM, atol=RTOL_SUM * np.abs(ref).max())


def test_single_dof_form_matches_closed_form_at_nodes():
    f, a, s = TABLE.frequency_hz[2], TABLE.amplitude_m[4], TABLE.static_load_n[1]
    k, c = support_coefficients(TABLE, s, a, f)
    k_ref, c_ref = fc.energy_coefficients(MODEL, s, a, 2 * np.pi * f)
    assert type(k) is float and type(c) is float
    assert k == pytest.approx(float(k_ref), rel=1e-15) and c == pytest.approx(float(c_ref), rel=1e-15)
    assert (k, c) == TABLE.lookup(float(f), float(a), float(s))


@pytest.mark.parametrize("args, msg", [
    (([0.0, 1.0, 2.0], [100.0, 200.0], 5e-6, 50.0),
     r"static_load_n has shape \(2,\) but angle_rad has 3 stations"),
    (([0.0, 1.0], 100.0, [5e-6, 6e-6, 7e-6], 50.0),
     r"amplitude_m has shape \(3,\) but angle_rad has 2 stations"),
    (([[0.0, 1.0]], 100.0, 5e-6, 50.0), r"angle_rad = an array of shape \(1, 2\) is not allowed; expected a 1-D array"),
    (([], 100.0, 5e-6, 50.0), r"angle_rad = an array of shape \(0,\) is not allowed; expected a 1-D array of at least one"),
    (([0.0], 100.0, 5e-6, [[50.0]]), r"frequency_hz = an array of shape \(1, 1\) is not allowed; expected a scalar or a non-empty 1-D"),
    (([np.nan], 100.0, 5e-6, 50.0), r"angle_rad\[0\] = nan rad is not allowed; expected finite"),
], ids=["load_mismatch", "amplitude_mismatch", "angle_2d", "no_station", "frequency_2d", "nan_angle"])
def test_bad_station_arrays(args, msg):
    with pytest.raises(ParameterError, match=msg):
        support_matrices(TABLE, *args)


def test_lookup_options_pass_through():
    # Lookup errors index the (frequency, station) grid: here station 1.
    with pytest.raises(OutOfRangeError, match=r"amplitude_m = 0\.001 m \(at index \(0, 1\)\) is outside"):
        support_matrices(TABLE, [0.0, 1.0], 100.0, [5e-6, 1e-3], 50.0)
    with pytest.warns(fc.ExtrapolationWarning):
        K, _ = support_matrices(TABLE, [0.0], 100.0, 1e-3, 50.0, bounds="clip")
    assert K[0, 0] == TABLE.lookup(50.0, 2e-5, 100.0)[0]
    table = _closed_form_table(MODEL, [50.0, 100.0], np.geomspace(1e-6, 2e-4, 6), [20.0, 40.0])
    with pytest.raises(InvalidCellError, match="lift_off"):
        support_coefficients(table, 30.0, 1e-4, 70.0)
    K, C = support_matrices(table, [0.0, 1.0], 30.0, [2e-6, 1e-4], 70.0, invalid="nan")
    assert np.isnan(K).all() and np.isnan(C).all()
    with pytest.raises(ParameterError, match=r"frequency_hz = \[70\.0, 80\.0\] \(list\) is not allowed; expected a finite real number > 0\.0 Hz, not an array"):
        support_coefficients(table, 30.0, 2e-6, [70.0, 80.0])
