"""Lookup of coefficient tables: exactness, oracles, policies, accuracy, threads.

References: SciPy's RegularGridInterpolator (linear and pchip) on the same log
axes and the same value variables (K, C*omega); the closed forms of
foilcoeffs.model.closedform; hand-written trilinear sums.
"""

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator

import foilcoeffs as fc
from foilcoeffs.errors import (ExtrapolationWarning, InvalidCellError, OutOfRangeError,
                               ParameterError)
from foilcoeffs.tables.table import CoefficientTable, _closed_form_table

MODEL = fc.BumpModel.swanson2006()
DEFAULT_AXES = (np.geomspace(5.0, 2000.0, 40), np.geomspace(1e-7, 2e-4, 30),
                np.geomspace(10.0, 500.0, 15))
#: All cells valid: the largest amplitude stays below lift-off at the smallest load.
VALID_AXES = (np.geomspace(20.0, 500.0, 6), np.geomspace(2e-6, 2e-5, 7),
              np.geomspace(100.0, 400.0, 5))

#: Same trilinear interpolant, different operation order: a few ulps of values
#: that vary by at most ~6x across a cell.
RTOL_ORACLE_LINEAR = 1e-12
#: Same tensor PCHIP; SciPy evaluates the cubic in power form, we in Horner form.
RTOL_ORACLE_PCHIP = 1e-10
#: math.log (scalar path) and numpy.log (array path) may differ by one ulp;
#: |ln x| <= 17 here and cells are >= 0.1 wide in ln, so t differs by <= ~1e-14.
RTOL_SCALAR_VS_ARRAY = 1e-12
#: C*omega of an eq10 table is frequency-independent, so only rounding remains.
RTOL_EQ10_FREQUENCY = 1e-13
#: Median relative error of K over friction-active points on the default grid,
#: measured 8.6e-3 (seed 12345, 20 000 points); the bound leaves sampling margin.
MEDIAN_K_ERROR_DEFAULT = 1.5e-2
#: Median relative error of C there, measured 9.5e-3.
MEDIAN_C_ERROR_DEFAULT = 1.5e-2
#: Second-order interpolation quarters the error per halving of the spacing;
#: the kink at the stick threshold is first order on a shrinking set.  Require 3x.
MIN_REFINEMENT_GAIN = 3.0


@pytest.fixture(scope="module")
def default_table():
    return _closed_form_table(MODEL, *DEFAULT_AXES)


@pytest.fixture(scope="module")
def valid_table():
    t = _closed_form_table(MODEL, *VALID_AXES)
    assert t.valid.all() and t.stuck.any() and not t.stuck.all()
    return t


def synthetic(stiffness, damping, axes, converged=None, lift_off=None):
    shape = stiffness.shape
    ones, zeros = np.ones(shape, bool), np.zeros(shape, bool)
    return CoefficientTable(*axes, stiffness, damping,
                            ones if converged is None else converged,
                            zeros if lift_off is None else lift_off,
                            zeros, np.zeros(shape), "mhb", MODEL)


def log_uniform(rng, axes, n, margin=0.0):
    return [np.exp(rng.uniform(np.log(a[0]) + margin, np.log(a[-1]) - margin, n)) for a in axes]


def rgi_oracle(table, points, method, **kw):
    """K, C from SciPy on ln axes with values (K, C*omega), C = (C*omega) / omega."""
    axes = (table.frequency_hz, table.amplitude_m, table.static_load_n)
    omega = 2 * np.pi * table.frequency_hz[:, None, None]
    vals = np.stack([table.stiffness, table.damping * omega], axis=-1)
    rgi = RegularGridInterpolator(tuple(np.log(a) for a in axes), vals, method=method, **kw)
    r = rgi(np.column_stack([np.log(p) for p in points]))
    return r[:, 0], r[:, 1] / (2 * np.pi * points[0])


# -- nodes ---------------------------------------------------------------------------

@pytest.mark.parametrize("method", ["linear", "pchip"], ids=["linear", "pchip"])
def test_nodes_come_back_exactly(default_table, method):
    t = default_table
    F, A, S = np.meshgrid(t.frequency_hz, t.amplitude_m, t.static_load_n, indexing="ij")
    k, c = t.lookup(F, A, S, method=method, invalid="nan")
    v = t.valid
    assert np.array_equal(k[v], t.stiffness[v]) and np.array_equal(c[v], t.damping[v])
    # Zero-weight neighbours do not count: every valid node is usable.
    assert not np.isnan(k[v]).any()
    assert np.isnan(k[~v]).all()


def test_scalar_nodes_come_back_exactly(default_table):
    t = default_table
    for i, j, k in np.argwhere(t.valid):
        K, C = t.lookup(float(t.frequency_hz[i]), float(t.amplitude_m[j]), float(t.static_load_n[k]))
        assert type(K) is float and type(C) is float
        assert K == t.stiffness[i, j, k] and C == t.damping[i, j, k]


# -- oracles -------------------------------------------------------------------------

def test_linear_matches_scipy(valid_table):
    pts = log_uniform(np.random.default_rng(1), VALID_AXES, 5000)
    k, c = valid_table.lookup(*pts)
    k_ref, c_ref = rgi_oracle(valid_table, pts, "linear")
    np.testing.assert_allclose(k, k_ref, rtol=RTOL_ORACLE_LINEAR)
    np.testing.assert_allclose(c, c_ref, rtol=RTOL_ORACLE_LINEAR)


def test_linear_matches_hand_written_trilinear():
    rng = np.random.default_rng(2)
    axes = (np.geomspace(10, 100, 4), np.geomspace(1e-6, 1e-4, 5), np.geomspace(50, 300, 3))
    K, C = rng.uniform(1e5, 1e6, (4, 5, 3)), rng.uniform(10, 100, (4, 5, 3))
    t = synthetic(K, C, axes)
    for f, a, s in zip(*log_uniform(rng, axes, 50)):
        u = [np.log(f), np.log(a), np.log(s)]
        idx, frac = [], []
        for x, ax in zip(u, axes):
            g = min(int(np.searchsorted(np.log(ax), x, side="right")) - 1, ax.size - 2)
            idx.append(g)
            frac.append((x - np.log(ax[g])) / (np.log(ax[g + 1]) - np.log(ax[g])))
        kk = qq = 0.0
        for o in np.ndindex(2, 2, 2):
            w = np.prod([fr if oi else 1 - fr for fr, oi in zip(frac, o)])
            cell = tuple(g + oi for g, oi in zip(idx, o))
            kk += w * K[cell]
            qq += w * C[cell] * 2 * np.pi * axes[0][cell[0]]
        k_got, c_got = t.lookup(f, a, s)
        assert k_got == pytest.approx(kk, rel=RTOL_ORACLE_LINEAR)
        assert c_got == pytest.approx(qq / (2 * np.pi * f), rel=RTOL_ORACLE_LINEAR)


@pytest.mark.parametrize("data", ["closed_form", "random", "monotone"],
                         ids=["closed_form", "random", "monotone"])
def test_pchip_matches_scipy(valid_table, data):
    rng = np.random.default_rng(3)
    if data == "closed_form":
        t = valid_table
    else:
        shape = tuple(a.size for a in VALID_AXES)
        K = rng.uniform(1e5, 1e6, shape)
        C = rng.uniform(10, 100, shape)
        if data == "monotone":
            K, C = np.cumsum(np.cumsum(np.cumsum(K, 0), 1), 2), np.cumsum(C, 1)
        t = synthetic(K, C, VALID_AXES)
    pts = log_uniform(rng, VALID_AXES, 300)
    k, c = t.lookup(*pts, method="pchip")
    k_ref, c_ref = rgi_oracle(t, pts, "pchip")
    np.testing.assert_allclose(k, k_ref, rtol=RTOL_ORACLE_PCHIP)
    np.testing.assert_allclose(c, c_ref, rtol=RTOL_ORACLE_PCHIP)


def test_pchip_stays_within_cell_corners():
    """No overshoot, whatever the data: each 1-D PCHIP step stays between its bracketing values."""
    rng = np.random.default_rng(4)
    axes = (np.geomspace(10, 1000, 6), np.geomspace(1e-6, 1e-4, 7), np.geomspace(10, 500, 5))
    shape = (6, 7, 5)
    K = rng.uniform(0, 1, shape) ** 4 * 1e6          # rough, with near-flat regions
    t = synthetic(K, np.ones(shape), axes)
    pts = log_uniform(rng, axes, 4000)
    k, _ = t.lookup(*pts, method="pchip")
    cell = [np.searchsorted(ax, p, side="right") - 1 for ax, p in zip(axes, pts)]
    cell = [np.minimum(c, ax.size - 2) for c, ax in zip(cell, axes)]
    corners = np.stack([K[cell[0] + o0, cell[1] + o1, cell[2] + o2]
                        for o0, o1, o2 in np.ndindex(2, 2, 2)])
    slack = 1e-9 * K.max()                            # rounding of the cubic
    assert (k >= corners.min(0) - slack).all() and (k <= corners.max(0) + slack).all()


def test_pchip_monotone_along_an_axis_for_monotone_data():
    rng = np.random.default_rng(5)
    axes = (np.geomspace(10, 1000, 5), np.geomspace(1e-6, 1e-4, 8), np.geomspace(10, 500, 4))
    K = np.cumsum(rng.uniform(0, 1, (5, 8, 4)) ** 3, axis=1)        # increasing in amplitude
    t = synthetic(K, np.ones(K.shape), axes)
    a = np.geomspace(axes[1][0], axes[1][-1], 2001)
    for i, k in [(0, 0), (2, 3), (4, 1)]:
        kk, _ = t.lookup(axes[0][i], a, axes[2][k], method="pchip")
        assert (np.diff(kk) >= 0).all()
        assert kk.max() <= K[i, :, k].max() and kk.min() >= K[i, :, k].min()


@pytest.mark.parametrize("method", ["linear", "pchip"], ids=["linear", "pchip"])
def test_eq10_table_is_exact_in_frequency(valid_table, method):
    rng = np.random.default_rng(6)
    t = valid_table
    f = np.exp(rng.uniform(np.log(20.0), np.log(500.0), 200))
    j = rng.integers(0, t.amplitude_m.size, 200)
    k = rng.integers(0, t.static_load_n.size, 200)
    a, s = t.amplitude_m[j], t.static_load_n[k]
    got_k, got_c = t.lookup(f, a, s, method=method)
    ref_k, ref_c = fc.energy_coefficients(MODEL, s, a, 2 * np.pi * f)
    np.testing.assert_allclose(got_k, ref_k, rtol=RTOL_EQ10_FREQUENCY)
    np.testing.assert_allclose(got_c, ref_c, rtol=RTOL_EQ10_FREQUENCY, atol=0.0)


@pytest.mark.parametrize("axes", [
    (np.array([1.0, 1.0 + 1e-9, 3.0, 1e4]), np.geomspace(1e-6, 1e-4, 5), np.geomspace(10, 50, 4)),
    (np.sort(np.random.default_rng(7).uniform(1, 100, 9)), np.array([1e-6, 3e-6, 4e-6, 1e-4]),
     np.array([10.0, 11.0, 400.0, 500.0])),
], ids=["extreme_gap_searchsorted", "irregular_buckets"])
def test_non_geometric_axes_match_scipy(axes):
    rng = np.random.default_rng(8)
    shape = tuple(a.size for a in axes)
    t = synthetic(rng.uniform(1e5, 1e6, shape), rng.uniform(1, 10, shape), axes)
    # Both locating strategies are exercised: bucket table and searchsorted fallback.
    uses_buckets = [ax.below is not None for ax in t._engine.axes]
    assert uses_buckets == ([False, True, True] if axes[0][1] - axes[0][0] < 1e-6 else [True] * 3)
    pts = log_uniform(rng, axes, 3000)
    pts[0][:4] = axes[0][:4]                  # exactly on nodes, including the tiny gap
    for method, rtol, n in (("linear", RTOL_ORACLE_LINEAR, 3000), ("pchip", RTOL_ORACLE_PCHIP, 400)):
        k, c = t.lookup(*(p[:n] for p in pts), method=method)
        k_ref, c_ref = rgi_oracle(t, [p[:n] for p in pts], method)
        np.testing.assert_allclose(k, k_ref, rtol=rtol)
        np.testing.assert_allclose(c, c_ref, rtol=rtol)


def test_one_and_two_node_axes():
    f, a, s = np.array([100.0]), np.array([1e-6, 1e-5]), np.geomspace(100, 400, 4)
    t = _closed_form_table(MODEL, f, a, s)
    k_lin, c_lin = t.lookup(100.0, 3e-6, 150.0)
    k_pc, c_pc = t.lookup(100.0, 3e-6, s[1], method="pchip")
    # On a 2-node axis PCHIP is linear: compare with linear at a load node.
    assert k_pc == pytest.approx(t.lookup(100.0, 3e-6, float(s[1]))[0], rel=1e-14)
    w = np.log(3e-6 / 1e-6) / np.log(10.0)
    assert t.lookup(100.0, 3e-6, float(s[1]))[0] == pytest.approx(
        (1 - w) * t.stiffness[0, 0, 1] + w * t.stiffness[0, 1, 1], rel=1e-14)
    assert np.isfinite([k_lin, c_lin]).all()
    with pytest.raises(OutOfRangeError, match=r"frequency_hz = 120\.0 Hz is outside the table range \[100\.0, 100\.0\] Hz"):
        t.lookup(120.0, 3e-6, 150.0)
    with pytest.warns(ExtrapolationWarning):
        assert t.lookup(120.0, 3e-6, 150.0, bounds="clip")[0] == k_lin


# -- scalar path, broadcasting -----------------------------------------------------------

def test_scalar_path_matches_array_path(default_table):
    pts = log_uniform(np.random.default_rng(9), DEFAULT_AXES, 2000)
    k, c = default_table.lookup(*pts, invalid="nan")
    ok = np.flatnonzero(~np.isnan(k))
    assert ok.size > 1000
    for i in ok:
        ks, cs = default_table.lookup(float(pts[0][i]), float(pts[1][i]), float(pts[2][i]))
        assert ks == pytest.approx(k[i], rel=RTOL_SCALAR_VS_ARRAY)
        assert cs == pytest.approx(c[i], rel=RTOL_SCALAR_VS_ARRAY)


def test_broadcasting_and_return_types(valid_table):
    f = np.array([30.0, 100.0, 300.0])[:, None]
    a = np.array([3e-6, 5e-6, 1e-5, 1.5e-5])[None, :]
    k, c = valid_table.lookup(f, a, 200.0)
    assert k.shape == c.shape == (3, 4)
    for i in range(3):
        for j in range(4):
            assert (k[i, j], c[i, j]) == valid_table.lookup(f[i, 0], a[0, j], np.float64(200.0))
    assert all(type(v) is float for v in valid_table.lookup(np.float64(100.0), 5e-6, 200))
    k0, _ = valid_table.lookup(np.array([]), 5e-6, 200.0)
    assert k0.shape == (0,)
    with pytest.raises(ParameterError, match="shapes .*: not allowed together"):
        valid_table.lookup(np.ones(3) * 50, np.ones(2) * 5e-6, 200.0)


@pytest.mark.parametrize("kwargs, msg", [
    ({"method": "cubic"}, r"method = 'cubic' is not allowed; expected one of 'linear', 'pchip'"),
    ({"bounds": "wrap"}, r"bounds = 'wrap' is not allowed; expected one of 'raise', 'clip', 'extrapolate'"),
    ({"invalid": "zero"}, r"invalid = 'zero' is not allowed; expected one of 'raise', 'nan'"),
], ids=["method", "bounds", "invalid"])
def test_bad_policy_names(valid_table, kwargs, msg):
    with pytest.raises(ParameterError, match=msg):
        valid_table.lookup(100.0, 5e-6, 200.0, **kwargs)


# -- bounds ------------------------------------------------------------------------------

@pytest.mark.parametrize("axis, value, msg", [
    (0, 1.0, r"frequency_hz = 1\.0 Hz{} is outside the table range \[5\.0, 2000\.0\] Hz"),
    (1, 3e-4, r"amplitude_m = 0\.0003 m{} is outside the table range \[1e-07, 0\.0002\] m"),
    (2, 600.0, r"static_load_n = 600\.0 N{} is outside the table range \[10\.0, 500\.0\] N"),
], ids=["frequency", "amplitude", "static_load"])
def test_out_of_range_raises_naming_axis_value_and_range(default_table, axis, value, msg):
    point = [100.0, 1e-5, 100.0]
    point[axis] = value
    with pytest.raises(OutOfRangeError, match=msg.format("") + "; pass bounds='clip'"):
        default_table.lookup(*point)
    arrays = [np.full(3, v) for v in (100.0, 1e-5, 100.0)]
    arrays[axis][2] = value
    with pytest.raises(OutOfRangeError, match=msg.format(r" \(at index \(2,\)\)")
                       + r" \(1 of 3 points are outside\)"):
        default_table.lookup(*arrays)


def test_clip_warns_once_and_clamps(valid_table):
    a = np.geomspace(1e-7, 1e-4, 50)                   # both ends outside [2e-6, 2e-5]
    with pytest.warns(ExtrapolationWarning, match="clipped") as rec:
        k, c = valid_table.lookup(100.0, a, 200.0, bounds="clip")
    assert len(rec) == 1
    k_ref, c_ref = valid_table.lookup(100.0, np.clip(a, 2e-6, 2e-5), 200.0)
    assert np.array_equal(k, k_ref) and np.array_equal(c, c_ref)


@pytest.mark.parametrize("method", ["linear", "pchip"], ids=["linear", "pchip"])
def test_extrapolate_warns_once_and_matches_scipy(valid_table, method):
    rng = np.random.default_rng(10)
    pts = [np.exp(rng.uniform(np.log(a[0]) - 0.3, np.log(a[-1]) + 0.3, 500)) for a in VALID_AXES]
    with pytest.warns(ExtrapolationWarning, match="extrapolated") as rec:
        k, c = valid_table.lookup(*pts, method=method, bounds="extrapolate")
    # one warning for the points outside, one more if some extrapolated values were clamped
    assert 1 <= len(rec) <= 2 and "were extrapolated" in str(rec[0].message)
    k_ref, c_ref = rgi_oracle(valid_table, pts, method, bounds_error=False, fill_value=None)
    # the lookup clamps extrapolated values to the bump's physical range; clamp the oracle too
    m = valid_table.model
    k_ref = np.clip(k_ref, min(m.loading_stiffness, m.unloading_stiffness), m.k1)
    c_ref = np.maximum(c_ref, 0.0)
    rtol = RTOL_ORACLE_LINEAR if method == "linear" else RTOL_ORACLE_PCHIP
    np.testing.assert_allclose(k, k_ref, rtol=rtol)
    np.testing.assert_allclose(c, c_ref, rtol=rtol)


def test_in_range_points_do_not_warn(valid_table, recwarn):
    valid_table.lookup(100.0, 5e-6, 200.0, bounds="clip")
    valid_table.lookup(np.array([100.0]), 5e-6, 200.0, bounds="extrapolate")
    assert not [w for w in recwarn if issubclass(w.category, ExtrapolationWarning)]


@pytest.mark.parametrize("bounds, value, msg", [
    ("extrapolate", 0.0, r"amplitude_m = 0\.0 m is not allowed; expected values > 0 m to extrapolate in ln\(amplitude_m\)"),
    ("raise", np.nan, r"amplitude_m = nan m is not allowed; expected finite real numbers > 0 m"),
    ("clip", np.inf, r"amplitude_m = inf m is not allowed; expected finite real numbers > 0 m"),
], ids=["zero_extrapolate", "nan", "inf"])
def test_bad_coordinates(valid_table, bounds, value, msg):
    with pytest.raises(ParameterError, match=msg):
        valid_table.lookup(100.0, value, 200.0, bounds=bounds)


# -- invalid cells -------------------------------------------------------------------------

def test_lift_off_stencil_raises_naming_cell_and_flag(default_table):
    with pytest.raises(InvalidCellError,
                       match=r"uses table cell \[19, 28, 2\] \(frequency_hz=92\.6\d*, "
                             r"amplitude_m=0\.000153\d*, static_load_n=17\.48\d*\), "
                             r"which is flagged lift_off"):
        default_table.lookup(100.0, 1.9e-4, 20.0)


def test_not_converged_cell_is_named():
    axes = (np.geomspace(10, 100, 3), np.geomspace(1e-6, 1e-5, 3), np.geomspace(50, 200, 3))
    conv = np.ones((3, 3, 3), bool)
    conv[1, 2, 0] = False
    t = synthetic(np.full((3, 3, 3), 1e6), np.full((3, 3, 3), 10.0), axes, converged=conv)
    with pytest.raises(InvalidCellError, match=r"cell \[1, 2, 0\] .* flagged not converged"):
        t.lookup(np.array([15.0, 40.0]), 8e-6, 60.0)
    with pytest.raises(InvalidCellError, match=r"\(frequency_hz=40\.0, amplitude_m=8e-06, "
                                               r"static_load_n=60\.0\) at index \(1,\)"):
        t.lookup(np.array([15.0, 40.0]), np.array([2e-6, 8e-6]), 60.0)
    # On the valid node next to it the zero-weight neighbour does not count.
    assert t.lookup(float(axes[0][1]), float(axes[1][1]), float(axes[2][0]))[0] == 1e6


@pytest.mark.parametrize("method", ["linear", "pchip"], ids=["linear", "pchip"])
def test_invalid_nan_mask_matches_independent_stencil(default_table, method):
    """Linear: SciPy interpolating the invalid indicator is > 0 exactly where a used cell is bad.
    PCHIP: brute-force stencil from searchsorted on the raw axes."""
    t = default_table
    rng = np.random.default_rng(11)
    pts = log_uniform(rng, DEFAULT_AXES, 3000)
    for p, ax in zip(pts, DEFAULT_AXES):
        p[:300] = rng.choice(ax, 300)                   # many points on node planes
    k, c = t.lookup(*pts, method=method, invalid="nan")
    bad = (~t.valid).astype(float)
    if method == "linear":
        rgi = RegularGridInterpolator(tuple(np.log(a) for a in DEFAULT_AXES), bad)
        expect = rgi(np.column_stack([np.log(p) for p in pts])) > 0
    else:
        expect = np.zeros(pts[0].size, bool)
        for m in range(pts[0].size):
            sl = []
            for p, ax in zip(pts, DEFAULT_AXES):
                g = min(int(np.searchsorted(ax, p[m], side="right")) - 1, ax.size - 2)
                on_lo, on_hi = p[m] == ax[g], p[m] == ax[g + 1]
                lo = g if on_lo else g + 1 if on_hi else max(g - 1, 0)
                hi = g if on_lo else g + 1 if on_hi else min(g + 2, ax.size - 1)
                sl.append(slice(lo, hi + 1))
            expect[m] = bad[tuple(sl)].any()
    assert 0.05 < expect.mean() < 0.6
    assert np.array_equal(np.isnan(k), expect) and np.array_equal(np.isnan(c), expect)


def test_stuck_cells_are_valid_and_exact(default_table):
    # Deep in the stuck region every corner is stuck: K = k1, C = 0 exactly.
    k, c = default_table.lookup(100.0, 1.5e-7, 400.0)
    assert default_table.stuck[:, :3, -3:].all()
    assert k == pytest.approx(MODEL.k1, rel=1e-15) and c == 0.0


# -- immutability and threads ---------------------------------------------------------------

def test_lookups_from_threads_equal_serial(default_table):
    rng = np.random.default_rng(12)
    jobs = []
    for n in range(64):
        pts = log_uniform(rng, DEFAULT_AXES, 20000 if n % 8 == 0 else 50)
        jobs.append((pts, "pchip" if n % 3 == 0 else "linear"))
    scalars = [tuple(float(p[i]) for p in jobs[1][0]) for i in range(50)]

    def work(job):
        pts, method = job
        k, c = default_table.lookup(*pts, method=method, invalid="nan")
        s = [default_table.lookup(*x, invalid="nan") for x in scalars]
        return k, c, s

    serial = [work(j) for j in jobs]
    with ThreadPoolExecutor(max_workers=8) as pool:
        threaded = list(pool.map(work, jobs))
    for (k1, c1, s1), (k2, c2, s2) in zip(serial, threaded):
        assert np.array_equal(k1, k2, equal_nan=True) and np.array_equal(c1, c2, equal_nan=True)
        assert s1 == s2 or all(np.array_equal(a, b, equal_nan=True) for a, b in zip(s1, s2))


# -- accuracy against the closed form -------------------------------------------------------

def _active_errors(axes, pts):
    t = _closed_form_table(MODEL, *axes)
    k, c = t.lookup(*pts, invalid="nan")
    k_ref, c_ref = fc.energy_coefficients(MODEL, pts[2], pts[1], 2 * np.pi * pts[0], on_lift_off="nan")
    active = (pts[1] > fc.stick_amplitude(MODEL, pts[2])) & np.isfinite(k) & np.isfinite(k_ref)
    return np.abs(k[active] / k_ref[active] - 1), np.abs(c[active] / c_ref[active] - 1)


def test_interpolation_error_on_default_grid_and_its_convergence():
    pts = log_uniform(np.random.default_rng(12345), DEFAULT_AXES, 6000)
    ek, ec = _active_errors(DEFAULT_AXES, pts)
    assert ek.size > 2000
    assert np.median(ek) < MEDIAN_K_ERROR_DEFAULT
    assert np.median(ec) < MEDIAN_C_ERROR_DEFAULT
    finer = tuple(np.geomspace(a[0], a[-1], 2 * a.size - 1) for a in DEFAULT_AXES)
    ek2, ec2 = _active_errors(finer, pts)
    assert np.median(ek) / np.median(ek2) > MIN_REFINEMENT_GAIN
    assert np.median(ec) / np.median(ec2) > MIN_REFINEMENT_GAIN


def test_long_inputs_across_blocks(default_table):
    """Inputs longer than one work block: indices in errors are global, and a point
    outside the table in a late block still gets the whole call's policy."""
    n = 40000
    f, a, s = np.full(n, 100.0), np.full(n, 1e-5), np.full(n, 200.0)
    a[30000], s[30000] = 1.9e-4, 20.0                    # stencil touches lift-off cells
    with pytest.raises(InvalidCellError, match=r"at index \(30000,\)"):
        default_table.lookup(f, a, s)
    a[30000], s[30000] = 3e-4, 400.0                     # outside, in the second block only
    with pytest.raises(OutOfRangeError, match=r"at index \(30000,\)"):
        default_table.lookup(f, a, s)
    with pytest.warns(ExtrapolationWarning) as rec:
        k, c = default_table.lookup(f, a, s, bounds="clip")
    assert len(rec) == 1
    k_ref, c_ref = default_table.lookup(100.0, 1e-5, 200.0)
    assert (k[:30000] == k_ref).all() and (c[30001:] == c_ref).all()
    assert (k[30000], c[30000]) == default_table.lookup(np.array(100.0), 2e-4, 400.0)
