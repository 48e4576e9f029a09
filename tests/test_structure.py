"""Whole bearing structure (issue 13, item 4; issue 12, item 4) and film in series (item 5).

References: static equilibrium against an independent root-find on forces
from ``BumpModel.force`` along each bump's history; the isotropic ring by hand;
per-bump coefficients against a numerical describing function of the
force-law loop; series impedances against a time integration of a
spring-damper chain with a massless middle node.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import root

from foilcoeffs import BumpModel, LiftOffError, ParameterError
from foilcoeffs.model.closedform import loop_corners
from foilcoeffs.tables.series import bearing_with_film, series_coefficients
from foilcoeffs.tables.structure import BearingStructure, BumpStrip, solve_static
from foilcoeffs.tables.structure_dynamic import structure_coefficients

#: Force balance demanded by the issue (relative to the load).
BALANCE_RTOL = 1e-9
#: Independent root-find of a piecewise-linear system vs exact Newton: both end at rounding.
ROOT_RTOL = 1e-9
#: Numerical describing function (20001 samples, trapezoid) vs closed form.
DF_RTOL = 1e-5
#: Time integration (rtol 1e-10) of the series chain vs the impedance algebra.
ODE_RTOL = 1e-6

M = BumpModel.swanson2006()
ROSS_LOAD = np.array([0.0, -432.3774305443144])         # ross.rotor_example() run_static, per bearing


def _ring(n=30, **kw):
    return BearingStructure.ring(n, M, radius_m=0.025, axial_length_m=0.04, start_angle_rad=0.05, **kw)


def _reference_forces(structure, path):
    """Each bump's force after its history (assembly, then the journal path), by BumpModel.force."""
    n, gap = structure.normals, structure.clearance_m
    out = []
    for i, m in enumerate(structure.models):
        hist = [max(-gap[i], 0.0)] + list(path @ n[i] - gap[i])
        out.append(m.force(np.array(hist))[0][-1])
    return np.array(out)


@pytest.mark.parametrize("kw, load", [
    (dict(clearance_m=5e-6), ROSS_LOAD),
    (dict(clearance_m=0.0), (150.0, -432.0)),
    (dict(preload_m=20e-6), (100.0, -432.0)),
    (dict(preload_m=5e-6), (300.0, 800.0)),
], ids=["clearance-ross", "zero-clearance", "preload", "preload-past-lift-off"])
def test_static_balance_and_reference(kw, load):
    s = _ring(**kw)
    st = solve_static(s, load, load_steps=1)
    w = np.asarray(load, float)
    ref = _reference_forces(s, st.path_m[1:])
    np.testing.assert_allclose(st.bump_load_n, ref, rtol=0, atol=BALANCE_RTOL * np.hypot(*w))
    assert np.hypot(*(s.normals.T @ ref - w)) <= BALANCE_RTOL * np.hypot(*w)
    assert np.all(st.bump_load_n[~st.in_contact] == 0.0)
    # Independent root of the same balance (forces from BumpModel.force), started nearby.
    fun = lambda e: s.normals.T @ _reference_forces(s, np.array([e])) - w
    sol = root(fun, st.displacement_m * 1.01, method="hybr", options={"xtol": 1e-14})
    assert np.hypot(*fun(sol.x)) < 1e-6 * np.hypot(*w)
    np.testing.assert_allclose(sol.x, st.displacement_m, rtol=ROOT_RTOL, atol=1e-15)


def test_stepped_load_history_balances():
    s = _ring(preload_m=10e-6)
    st = solve_static(s, (200.0, -432.0), load_steps=8)
    ref = _reference_forces(s, st.path_m[1:])
    np.testing.assert_allclose(st.bump_load_n, ref, rtol=0, atol=1e-9 * 432)
    assert st.relative_residual < BALANCE_RTOL
    assert st.path_m.shape == (9, 2)


def test_isotropic_ring_by_hand():
    s = _ring(40, clearance_m=0.0)
    st = solve_static(s, ROSS_LOAD)
    cos = s.normals @ np.array([0.0, -1.0])
    # Loading branch f = k_L (e . n) on the bumps facing the load; the rest lift off.
    e = 432.3774305443144 / (M.loading_stiffness * np.sum(cos[cos > 0] ** 2))
    assert st.displacement_m[1] == pytest.approx(-e, rel=1e-12)
    assert st.in_contact.sum() == np.sum(cos > 0)


def test_preloaded_ring_coefficients_isotropic_and_per_area():
    s = _ring(24, preload_m=30e-6)
    st = solve_static(s, (0.0, 0.0))
    sc = structure_coefficients(s, st, 2e-6, [20.0, 80.0])
    k1 = sc.bump_stiffness[0, 0]
    np.testing.assert_allclose(sc.stiffness[0], 12 * k1 * np.eye(2), rtol=1e-12, atol=1e-9 * k1)
    assert sc.stiffness_per_area[0, 0] == pytest.approx(k1 / (0.025 * 2 * np.pi / 24 * 0.04), rel=1e-12)
    # Rate independence: C omega and the loss factor do not depend on frequency.
    np.testing.assert_allclose(sc.loss_factor[0], sc.loss_factor[1], rtol=1e-12)


def test_bump_coefficients_against_numerical_describing_function():
    s = _ring(30, clearance_m=2e-6)
    st = solve_static(s, ROSS_LOAD)
    amp = 1.5e-6
    sc = structure_coefficients(s, st, amp, 10.0, on_lift_off="drop")
    th = np.linspace(0, 2 * np.pi, 20001)
    checked = 0
    for i in np.flatnonzero(st.in_contact & ~sc.dropped):
        f0 = st.bump_load_n[i]
        x_max, x_min = loop_corners(M, f0, amp)
        x = 0.5 * (x_max + x_min) + amp * np.cos(th)
        hist = np.concatenate([np.linspace(0, x_max, 50), x, x[1:]])
        f = M.force(hist)[0][-th.size:]
        k = np.trapezoid(f * np.cos(th), th) / (np.pi * amp)
        c = np.trapezoid(f, x) / (np.pi * 2 * np.pi * 10.0 * amp ** 2)
        assert sc.bump_stiffness[0, i] == pytest.approx(k, rel=DF_RTOL)
        assert sc.bump_damping[0, i] == pytest.approx(c, rel=DF_RTOL, abs=DF_RTOL * abs(c) + 1e-9)
        checked += 1
    assert checked >= 3 and sc.dropped.any()
    with pytest.raises(LiftOffError, match=r"bump \d+ .* lifts it off"):
        structure_coefficients(s, st, amp, 10.0)


def test_table_route_matches_closed_form_route():
    from foilcoeffs.tables.table import _closed_form_table
    s = _ring(12, preload_m=40e-6)
    st = solve_static(s, (30.0, -60.0))
    loads = np.unique(st.bump_load_n[st.in_contact])
    # The table's nodes are the bump loads and the amplitude: lookups land on nodes, exact.
    t = _closed_form_table(M, [5.0, 50.0, 200.0], [1e-7, 1e-6, 1e-5], loads)
    a = structure_coefficients(s, st, 1e-6, 50.0)
    b = structure_coefficients(s, st, 1e-6, 50.0, table=t)
    assert b.source == "table"
    np.testing.assert_allclose(b.stiffness, a.stiffness, rtol=1e-9)
    np.testing.assert_allclose(b.damping, a.damping, rtol=1e-9)


@pytest.mark.parametrize("structure, load, err, match", [
    (BearingStructure(0.025, 0.04, (BumpStrip(0.0, 0.2, 8, M),)), (-100.0, -1.0), LiftOffError,
     "every bump would lift off"),
    (BearingStructure(0.025, 0.04, (BumpStrip(0.0, 0.2, 8, M),)), (-100.0, 100.0), LiftOffError,
     "no static equilibrium"),
    (_ring(clearance_m=1e-6, max_deflection_m=20e-6), (0.0, -5000.0), ParameterError,
     "past its max_deflection_m"),
    (_ring(), (np.nan, 1.0), ParameterError, r"load_n\[0\] = nan N is not allowed; expected finite"),
    (_ring(), (1.0, 2.0, 3.0), ParameterError, "load_n must be a 2-vector"),
], ids=["no-bump-faces", "outside-cone", "past-max-deflection", "nan", "shape"])
def test_load_the_structure_cannot_carry(structure, load, err, match):
    with pytest.raises(err, match=match):
        solve_static(structure, load)


def test_structure_bad_description():
    with pytest.raises(ParameterError, match="clearance_m has shape"):
        _ring(30, clearance_m=np.zeros(5))
    with pytest.raises(ParameterError, match="model must be a BumpModel or 3"):
        BumpStrip(0.0, 0.1, 3, [M, M])
    with pytest.raises(ParameterError, match="not both"):
        _ring(clearance_m=1e-6, preload_m=1e-6)


# -- film in series ----------------------------------------------------------------

def _chain_time_domain(kf, cf, ks, cs, omega, drive):
    """Journal displaced x(t) = Re(drive e^{i w t}) through film (kf, cf) and structure (ks, cs)
    with a massless middle node y: cf (x' - y') + kf (x - y) = cs y' + ks y.  Returns the first
    harmonic of the force (complex amplitude)."""
    kf, cf, ks, cs = (np.atleast_2d(a) for a in (kf, cf, ks, cs))
    A = cf + cs
    drive = np.asarray(drive, complex)

    def x(t):
        return (drive * np.exp(1j * omega * t)).real

    def xd(t):
        return (1j * omega * drive * np.exp(1j * omega * t)).real

    def rhs(t, y):
        return np.linalg.solve(A, cf @ xd(t) + kf @ (x(t) - y) - ks @ y)

    T = 2 * np.pi / omega
    tau = np.max(np.abs(np.linalg.eigvals(np.linalg.solve(kf + ks, A))))
    t0 = 30 * tau + 3 * T
    sol = solve_ivp(rhs, (0, t0 + T), np.zeros(kf.shape[0]), rtol=1e-11, atol=1e-16, dense_output=True,
                    method="LSODA")
    t = np.linspace(t0, t0 + T, 4001)
    y = sol.sol(t)
    yd = np.stack([rhs(ti, y[:, j]) for j, ti in enumerate(t)], axis=1)
    force = ks @ y + cs @ yd
    e = np.exp(-1j * omega * t)
    return 2 * np.trapezoid(force * e, t, axis=1) / T


def test_series_scalar_against_time_integration():
    kf, cf, ks, cs, w = 3e6, 800.0, 1.2e6, 2500.0, 2 * np.pi * 60
    K, C = series_coefficients(kf, cf, ks, cs, w)
    z = _chain_time_domain(kf, cf, ks, cs, w, [1e-6])[0] / 1e-6
    assert float(K) == pytest.approx(z.real, rel=ODE_RTOL)
    assert float(C) == pytest.approx(z.imag / w, rel=ODE_RTOL)


def test_series_matrix_against_time_integration():
    kf = np.array([[3e6, 1.1e6], [-0.9e6, 2.5e6]])          # cross-coupled film
    cf = np.array([[900.0, 100.0], [150.0, 700.0]])
    ks = np.array([[1.5e6, 0.2e6], [0.2e6, 1.0e6]])
    cs = np.array([[2000.0, 300.0], [300.0, 1500.0]])
    w = 2 * np.pi * 40
    K, C = series_coefficients(kf, cf, ks, cs, w, matrix=True)
    Z = np.stack([_chain_time_domain(kf, cf, ks, cs, w, d) / 1e-6 for d in ([1e-6, 0], [0, 1e-6])], axis=1)
    np.testing.assert_allclose(K, Z.real, rtol=ODE_RTOL, atol=ODE_RTOL * np.abs(Z).max())
    np.testing.assert_allclose(C * w, Z.imag, rtol=ODE_RTOL, atol=ODE_RTOL * np.abs(Z).max())


def test_bearing_with_film_limits_and_per_station():
    s = _ring(24, preload_m=30e-6)
    st = solve_static(s, (0.0, -200.0))
    f = np.array([10.0, 100.0, 1000.0])
    sc = structure_coefficients(s, st, 1e-6, f)
    # A very stiff film leaves the structure; a very soft one dominates.
    K, C = bearing_with_film(sc, 1e14 * np.ones((3, 24)), np.zeros((3, 24)), per_station=True)
    np.testing.assert_allclose(K, sc.stiffness, rtol=1e-6)
    np.testing.assert_allclose(C, sc.damping, rtol=1e-6, atol=1e-6 * np.abs(sc.damping).max())
    # Per station equals the scalar series bump by bump, assembled.
    kf, cf = np.full((3, 24), 2e6), np.full((3, 24), 300.0)
    K, C = bearing_with_film(sc, kf, cf, per_station=True)
    i = np.flatnonzero(st.in_contact)
    ks, cs = series_coefficients(kf[:, i], cf[:, i], sc.bump_stiffness[:, i], sc.bump_damping[:, i],
                                 2 * np.pi * f[:, None])
    n = s.normals[i]
    np.testing.assert_allclose(K, np.einsum("fi,ia,ib->fab", ks, n, n), rtol=1e-12)
    np.testing.assert_allclose(C, np.einsum("fi,ia,ib->fab", cs, n, n), rtol=1e-12)
    # Lumped route runs on 2x2 film matrices.
    Kl, Cl = bearing_with_film(sc, np.diag([2e7, 2e7]), np.diag([3e3, 3e3]), per_station=False)
    assert Kl.shape == (3, 2, 2) and np.all(np.diagonal(Kl, axis1=1, axis2=2) < np.diagonal(sc.stiffness, axis1=1, axis2=2))
    with pytest.raises(ParameterError, match="per-station film coefficients must have shape"):
        bearing_with_film(sc, np.ones(5), np.ones(5), per_station=True)


def test_three_strips_with_own_models_and_gaps():
    """Three 8-bump strips 120 deg apart with gaps between them, a model per bump on one strip."""
    rng = np.random.default_rng(4)
    per_bump = [BumpModel(M.k1 * rng.uniform(0.7, 1.3), M.k2 * rng.uniform(0.7, 1.3), rng.uniform(0.1, 0.3))
                for _ in range(8)]
    strips = (BumpStrip(np.radians(10), np.radians(12), 8, M),
              BumpStrip(np.radians(130), np.radians(12), 8, per_bump),
              BumpStrip(np.radians(250), np.radians(12), 8, BumpModel(4e6, 1.5e6, 0.15)))
    s = BearingStructure(0.025, 0.04, strips, preload_m=np.linspace(2e-6, 8e-6, 24))
    assert s.n_bumps == 24 and s.models[8] is per_bump[0] and list(s.strip_index[7:10]) == [0, 1, 1]
    for load in ((0.0, -432.0), (250.0, 100.0), (-80.0, 300.0)):
        st = solve_static(s, load, load_steps=4)
        ref = _reference_forces(s, st.path_m[1:])
        np.testing.assert_allclose(st.bump_load_n, ref, rtol=0, atol=BALANCE_RTOL * 432)
        assert np.hypot(*(s.normals.T @ ref - np.asarray(load))) <= BALANCE_RTOL * np.hypot(*load)


from hypothesis import example, given, settings, strategies as st_  # noqa: E402


@pytest.mark.filterwarnings("ignore:load_n = .* deflects bump:UserWarning")  # kN on few bumps: mm
@example(n=3, gap_um=0.0, mag=9.75, ang=0.0, start=0.0, steps=1)     # one bump carries all (found by hypothesis)
@settings(max_examples=25, deadline=None)
@given(n=st_.integers(3, 40), gap_um=st_.floats(-30.0, 30.0), mag=st_.floats(1.0, 3000.0),
       ang=st_.floats(0.0, 2 * np.pi), start=st_.floats(0.0, 1.0), steps=st_.integers(1, 6))
def test_static_balance_property(n, gap_um, mag, ang, start, steps):
    """Any ring, clearance or preload, load and history: loads >= 0, balance to 1e-9, and every
    bump force equals BumpModel.force along its own history."""
    s = BearingStructure.ring(n, M, radius_m=0.02, axial_length_m=0.03, start_angle_rad=start,
                              clearance_m=gap_um * 1e-6)
    w = mag * np.array([np.cos(ang), np.sin(ang)])
    st = solve_static(s, w, load_steps=steps)
    assert np.all(st.bump_load_n >= 0.0)
    assert np.hypot(*(s.normals.T @ st.bump_load_n - w)) <= BALANCE_RTOL * mag
    ref = _reference_forces(s, st.path_m[1:])
    np.testing.assert_allclose(st.bump_load_n, ref, rtol=0, atol=BALANCE_RTOL * max(mag, ref.sum()))


def test_consistent_amplitude_series():
    from foilcoeffs.tables.series import bearing_with_film_consistent
    s = _ring(24, preload_m=30e-6)
    st = solve_static(s, (0.0, -200.0))
    f = np.array([50.0, 200.0])
    A = 3e-6
    kf, cf = np.full((2, 24), 4e6), np.full((2, 24), 500.0)
    K, C, a = bearing_with_film_consistent(s, st, kf, cf, f, A)
    on = st.in_contact
    assert np.all((a[:, on] > 0) & (a[:, on] < A)) and np.all(a[:, ~on] == 0)
    # Self-consistency, checked with the structure evaluated independently at each found amplitude.
    for j in range(2):
        sc = structure_coefficients(s, st, a[j], f[j])
        zs = sc.bump_stiffness[0] + 1j * 2 * np.pi * f[j] * sc.bump_damping[0]
        zf = kf[j] + 1j * 2 * np.pi * f[j] * cf[j]
        np.testing.assert_allclose(np.abs(zf / (zf + zs))[on] * A, a[j, on], rtol=1e-10)
        Kj, Cj = bearing_with_film(sc, kf[j][None], cf[j][None], per_station=True)
        np.testing.assert_allclose(K[j], Kj[0], rtol=1e-10, atol=1e-10 * np.abs(Kj).max())
        np.testing.assert_allclose(C[j], Cj[0], rtol=1e-10, atol=1e-10 * np.abs(Cj).max())
    # A rigid film leaves the whole amplitude to the bumps.
    _, _, a_rigid = bearing_with_film_consistent(s, st, np.full(24, 1e16), np.zeros(24), 50.0, A)
    np.testing.assert_allclose(a_rigid[0, on], A, rtol=1e-8)


# A few kN on one bump deflects it by mm, past the plausibility warning of solve_static:
# this test is about the force balance, so the warning is expected here.
@pytest.mark.filterwarnings("ignore:load_n = .* deflects bump:UserWarning")
@example(n=1, span=1.0, gap_um=3.0, mag=1e-3, ang=0.0, start=0.0)        # tiny load across a gap
@settings(max_examples=30, deadline=None)
@given(n=st_.integers(1, 12), span=st_.floats(0.3, 2 * np.pi), gap_um=st_.floats(-30.0, 30.0),
       mag=st_.floats(1e-3, 3000.0), ang=st_.floats(0.0, 2 * np.pi), start=st_.floats(0.0, 6.3))
def test_partial_arc_carries_exactly_what_its_normals_can(n, span, gap_um, mag, ang, start):
    """A partial arc: equilibrium iff the load lies in the cone of the bump normals (checked by
    non-negative least squares, an independent test), and then balanced."""
    from scipy.optimize import nnls
    s = BearingStructure(0.02, 0.03, (BumpStrip(start, span / n, n, M),), clearance_m=gap_um * 1e-6)
    w = mag * np.array([np.cos(ang), np.sin(ang)])
    _, miss = nnls(s.normals.T, w)
    try:
        st = solve_static(s, w)
    except LiftOffError:
        assert miss > 1e-9 * mag
        return
    assert miss <= 1e-6 * mag
    floor = 8 * np.finfo(float).eps * M.k1 * n * (abs(gap_um) * 1e-6 + np.hypot(*st.displacement_m))
    assert np.hypot(*(s.normals.T @ st.bump_load_n - w)) <= BALANCE_RTOL * mag + floor
