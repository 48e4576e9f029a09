"""Self-consistent equivalent-linear forced response (Swanson 2006, criterion 1).

With amplitude-dependent support coefficients, the harmonic response
``Q`` of ``(K(a) - w^2 M + i w C(a)) Q = F`` fixes the support amplitude
``A(a)`` it implies; a self-consistent amplitude is a root of the
fixed-point residual ``g(a) = ln A(a) - ln a``.  At every frequency the
residual is scanned on an amplitude grid, every sign change refined by
:func:`scipy.optimize.brentq`, so *all* self-consistent amplitudes are
found; frequencies with more than one are jump (fold) candidates.

Definitions match the closed-form coefficients: the amplitude is half the
peak-to-peak tip displacement, and the static load passed to the provider
is that of the support (for the mass on one bump, the mean bump force,
which is the midpoint of its force range when the response is harmonic).
For Swanson's 1-DOF system (:func:`single_bump_response`) the linearisation
about the static point is ``M x'' + C x' + K x = F1 cos(w t)``.

Amplitude seen by a support: ``|Q|`` on a single DOF; on an (x, y) pair the
semi-major axis of the orbit, the largest amplitude any radial bump sees.
All amplitude-dependent supports are evaluated at one amplitude, the
largest of theirs (exact for one support or a symmetric rotor).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.optimize import brentq

from foilcoeffs import BumpModel, ParameterError, liftoff_amplitude, stick_amplitude
from foilcoeffs.errors import ConvergenceError, LiftOffError
from foilcoeffs.solvers.rotor_system import Excitation, RotorBump, RotorSystem

from foilcoeffs import _validate as _v
from ._ss_checks import _resolve, _scalar
from .resonance_check import CHECK_HARMONICS, nonlinear_check
from .rotor import BumpRing
from .rotor_mhb import rotor_system, unbalance_excitation
from .statespace import SupportedRotor
from .supports import ClosedFormProvider, ProviderSupport, Support

__all__ = [
    "ForcedResponse",
    "self_consistent_response",
    "single_bump_response",
    "unbalance_force",
    "amplitude_grid",
    "mhb_frequency_response",
    "rotor_unbalance_response",
]

#: Relative x-tolerance of the brentq refinement of a self-consistent amplitude.
AMPLITUDE_RTOL = 1e-10


@dataclass(frozen=True)
class ForcedResponse:
    """All self-consistent amplitudes over a frequency sweep.

    Attributes
    ----------
    solutions : pandas.DataFrame
        One row per self-consistent point: ``omega`` (rad/s), ``amplitude``
        (m), ``index`` (0 = smallest at that frequency), ``residual_slope``
        (``dg/d ln a``; negative = attracting fixed point, the usual sign of
        a stable branch), ``below_grid`` (bool: root below the grid, taken
        with the coefficients of the smallest grid amplitude).
    sweep : pandas.DataFrame
        One row per frequency: ``omega``, ``n_solutions``, ``n_attracting``,
        ``amplitude_max`` (largest attracting solution, m), ``amplitude_max_all``
        (largest of all, m), ``amplitude_min`` (m; NaN if none), ``jump``
        (more than one solution), ``exceeds_range`` (the residual is still
        positive at the largest valid amplitude: the response would pass
        lift-off or the grid).
    check : NonlinearCheck or None
        The multi-harmonic-balance answer beside this one (peak, folds,
        lift-off, stability, per-frequency relative error and flags), see
        :class:`foilcoeffs.adapters.resonance_check.NonlinearCheck`; None when
        not requested.
    """

    solutions: pd.DataFrame
    sweep: pd.DataFrame
    check: object = None

    def _beyond_range(self) -> np.ndarray:
        """Frequencies with no attracting amplitude whose residual is still positive at the
        largest valid amplitude: the response there passes lift-off or the grid."""
        sw = self.sweep
        over = sw["exceeds_range"].to_numpy(bool) if "exceeds_range" in sw else np.zeros(len(sw), bool)
        return over & ~np.isfinite(sw.amplitude_max.to_numpy(float))

    @property
    def peak_in_range(self) -> bool:
        """The peak lies inside the scanned amplitudes: every frequency whose response
        passes the scan (``exceeds_range``) still has an attracting amplitude inside it, and
        some frequency has one (else :attr:`peak_amplitude` raises)."""
        return bool(not self._beyond_range().any()
                    and np.isfinite(self.sweep.amplitude_max.to_numpy(float)).any())

    def _peak_index(self) -> int:
        sw = self.sweep
        over = self._beyond_range()
        if over.any():
            ws = sw.omega.to_numpy(float)[over]
            shown = ", ".join(f"{w:.6g}" for w in ws[:5]) + (", ..." if ws.size > 5 else "")
            raise LiftOffError(
                f"peak_amplitude: at {int(over.sum())} of {len(sw)} frequencies ({shown} rad/s) the "
                "self-consistent response has no attracting amplitude inside the scan and passes "
                "its largest valid amplitude (the support's lift-off, or the end of amplitudes_m), "
                "so the peak is not inside the range; see sweep.exceeds_range and peak_in_range "
                "(or lower the excitation)")
        a = sw.amplitude_max.to_numpy(float)
        if not np.isfinite(a).any():
            raise ConvergenceError(
                f"peak_amplitude: none of the {len(sw)} frequencies has an attracting "
                "self-consistent amplitude inside amplitudes_m; see sweep.n_attracting")
        return int(np.nanargmax(a))

    @property
    def peak_amplitude(self) -> float:
        """Largest attracting self-consistent amplitude of the sweep (m).

        Raises :class:`foilcoeffs.LiftOffError` where, at some frequency, the
        response has no attracting amplitude inside the scan and passes it
        (``sweep.exceeds_range``): the peak is then beyond lift-off or the
        grid, not the largest value found.
        """
        return float(self.sweep.amplitude_max.iloc[self._peak_index()])

    @property
    def peak_omega(self) -> float:
        """Frequency of :attr:`peak_amplitude` (rad/s); raises as it does."""
        return float(self.sweep.omega.iloc[self._peak_index()])

    @property
    def jump_omegas(self) -> np.ndarray:
        """Frequencies with more than one self-consistent amplitude (rad/s)."""
        return self.sweep.omega[self.sweep.jump].to_numpy()


def amplitude_grid(model: BumpModel, static_load_n: float, n: int = 240) -> np.ndarray:
    """Geometric amplitude grid from 1e-3 x stick amplitude to just below lift-off (m).

    Parameters
    ----------
    model : BumpModel
    static_load_n : float
        Static load of the bump (N), > 0.
    n : int
        Number of points.
    """
    _v.instance("model", model, BumpModel, "a foilcoeffs.BumpModel")
    f0 = _v.scalar("static_load_n", static_load_n, low=0.0, low_open=True, unit="N")
    n = _v.integer("n", n, low=2)
    lo = 1e-3 * float(stick_amplitude(model, f0))
    hi = (1.0 - 1e-9) * float(liftoff_amplitude(model, f0))
    return np.geomspace(lo, hi, n)


def unbalance_force(rotor: SupportedRotor, dofs, unbalance_kg_m: float, omega):
    """Complex unbalance force ``m e w^2 (1, -i)`` at an (x, y) pair (N), forward whirl.

    Parameters
    ----------
    rotor : SupportedRotor
    dofs : (x_dof, y_dof)
        The disk's DOFs, by name or index.
    unbalance_kg_m : float
        Unbalance ``m e`` (kg*m), >= 0.
    omega : float
        Rotor speed = excitation frequency (rad/s).

    Returns
    -------
    ndarray, shape (n,)
        Force phasor (N): ``f(t) = Re(F exp(i w t))``.
    """
    me = _scalar("unbalance_kg_m", unbalance_kg_m, low=0.0, unit="kg*m")
    omega = _scalar("omega", omega, low=0.0, unit="rad/s")
    if isinstance(dofs, (str, bytes)) or not isinstance(dofs, (tuple, list)) or len(dofs) != 2:
        _v.fail("dofs", _v.shown(dofs), "an (x_dof, y_dof) pair of DOF names or indices, "
                "e.g. ('x', 'y')", type_error=True)
    ix, iy = _resolve(tuple(dofs), rotor.dof_names, "unbalance")
    f = np.zeros(rotor.n_dofs, dtype=complex)
    f[ix], f[iy] = me * omega**2, -1j * me * omega**2
    return f


def _support_amplitude(rotor, q):
    """Largest support amplitude for response stacks ``q`` (na, n) (m)."""
    amps = []
    for s in rotor.supports:
        if isinstance(s, Support):
            continue
        idx = _resolve(s.dofs, rotor.dof_names, getattr(s, "name", "support"))
        if len(idx) == 1:
            amps.append(np.abs(q[:, idx[0]]))
        else:
            qx, qy = q[:, idx[0]], q[:, idx[1]]
            amps.append(np.sqrt(0.5 * (np.abs(qx) ** 2 + np.abs(qy) ** 2 + np.abs(qx**2 + qy**2))))
    return np.max(amps, axis=0)


def _implied_amplitude(rotor, omega, amps, force):
    c, k = rotor.matrices_at(omega / (2 * np.pi), amps)
    z = k - omega**2 * rotor.mass + 1j * omega * c
    q = np.linalg.solve(z, np.broadcast_to(force, (amps.size, force.size))[..., None])[..., 0]
    return _support_amplitude(rotor, q)


def self_consistent_response(rotor: SupportedRotor, force, omega, amplitudes_m) -> ForcedResponse:
    """Every self-consistent equivalent-linear amplitude at every frequency.

    Parameters
    ----------
    rotor : SupportedRotor
        Must have at least one amplitude-dependent support.
    force : array_like, shape (n,), or callable
        Complex force phasor (N), ``f(t) = Re(F exp(i w t))``, or
        ``force(omega) -> phasor`` (e.g. :func:`unbalance_force`).
    omega : array_like, shape (nw,)
        Excitation frequencies (rad/s), > 0.
    amplitudes_m : array_like, shape (na,)
        Increasing scan grid of support amplitudes (m), > 0.  Grid points
        where the provider returns NaN (lift-off) end the valid range.

    Returns
    -------
    ForcedResponse
    """
    if not rotor.amplitude_dependent:
        raise ParameterError("the rotor has no amplitude-dependent support; its response is linear")
    w = np.atleast_1d(_v.array("omega", omega, low=0.0, low_open=True, unit="rad/s"))
    if w.ndim != 1 or w.size == 0:
        _v.fail("omega", f"an array of shape {w.shape}", "a non-empty 1-D array of positive "
                "frequencies (rad/s)")
    a = _v.axis("amplitudes_m", amplitudes_m, unit="m", low=0.0, low_open=True, min_len=2)
    force_of = force if callable(force) else (lambda _w, f=np.asarray(force, dtype=complex): f)
    rows, sweep = [], []
    for wi in w:
        f = np.asarray(force_of(wi), dtype=complex)
        if f.shape != (rotor.n_dofs,):
            raise ParameterError(f"force must have shape ({rotor.n_dofs},), got {f.shape}")
        if not np.isfinite(f).all():
            i = int(np.flatnonzero(~np.isfinite(f))[0])
            _v.fail(f"force[{i}] at omega = {float(wi)!r} rad/s", repr(complex(f[i])),
                    "finite complex force phasors (N)", unit="N")
        with np.errstate(divide="ignore"):     # zero force: implied amplitude 0, g = -inf
            g = np.log(_implied_amplitude(rotor, wi, a, f)) - np.log(a)
        bad = np.flatnonzero(~np.isfinite(g) & ~(g == -np.inf))
        nv = int(bad[0]) if bad.size else a.size  # valid prefix
        roots = []
        if nv and g[0] < 0:  # root below the grid: coefficients taken as constant there
            a_low = float(np.exp(g[0]) * a[0])
            with np.errstate(invalid="ignore"):    # -inf - -inf (zero force): slope NaN
                slope0 = float(g[1] - g[0]) / float(np.log(a[1] / a[0])) if nv > 1 else np.nan
            roots.append((a_low, slope0, True))
        for i in np.flatnonzero(np.sign(g[: max(nv - 1, 0)]) * np.sign(g[1:nv]) < 0):
            def resid(lna):
                x = np.exp(lna)
                return float(np.log(_implied_amplitude(rotor, wi, np.array([x]), f)[0]) - lna)
            lr = brentq(resid, np.log(a[i]), np.log(a[i + 1]), xtol=AMPLITUDE_RTOL, rtol=AMPLITUDE_RTOL)
            roots.append((float(np.exp(lr)), float((g[i + 1] - g[i]) / np.log(a[i + 1] / a[i])), False))
        roots.extend((float(a[i]), np.nan, False) for i in np.flatnonzero(g[:nv] == 0.0))
        roots.sort()
        for j, (amp, slope, below) in enumerate(roots):
            rows.append({"omega": wi, "amplitude": amp, "index": j, "residual_slope": slope,
                         "below_grid": below})
        amps = [r[0] for r in roots]
        attracting = [r[0] for r in roots if r[2] or r[1] < 0]
        sweep.append({"omega": wi, "n_solutions": len(roots), "n_attracting": len(attracting),
                      "amplitude_max": max(attracting) if attracting else np.nan,
                      "amplitude_max_all": max(amps) if amps else np.nan,
                      "amplitude_min": min(amps) if amps else np.nan,
                      "jump": len(roots) > 1, "exceeds_range": bool(nv and g[nv - 1] > 0)})
    cols = ["omega", "amplitude", "index", "residual_slope", "below_grid"]
    return ForcedResponse(pd.DataFrame(rows, columns=cols), pd.DataFrame(sweep))


def single_bump_response(model: BumpModel, mass_kg: float, static_load_n: float, dynamic_load_n: float,
                         omega, *, provider=None, amplitudes_m=None, nonlinear: bool = True,
                         harmonics: int = CHECK_HARMONICS) -> ForcedResponse:
    """Swanson's mass on one bump, equivalent-linear and self-consistent.

    ``M x'' + C(a, w) x' + K(a) x = F1 cos(w t)`` about the static point,
    with ``K, C`` of the bump at static load ``F0`` and amplitude ``a``.

    Parameters
    ----------
    model : BumpModel
        Bump parameters (for the default provider and amplitude grid).
    mass_kg : float
        Mass (kg), > 0 (Swanson: :data:`foilcoeffs.NOMINAL_MASS_KG`).
    static_load_n : float
        Static force ``F0`` (N), > 0.
    dynamic_load_n : float
        Force amplitude ``F1`` (N), > 0.
    omega : array_like
        Excitation frequencies (rad/s).
    provider : callable, optional
        Coefficient provider; default closed form with NaN at lift-off.
    amplitudes_m : array_like, optional
        Scan grid (m); default :func:`amplitude_grid`.
    nonlinear : bool
        Also solve the nonlinear system by multi-harmonic balance and attach
        the comparison as ``check`` (MHB peak, folds, lift-off, stability,
        flagged frequencies).
    harmonics : int
        Harmonics of that MHB reference.

    Returns
    -------
    ForcedResponse

    Examples
    --------
    >>> r = single_bump_response(BumpModel.swanson2006(), 15.0, 100.0, 10.0, [500.0])
    >>> round(r.peak_amplitude * 1e6, 2)    # um
    6.26
    """
    m = _scalar("mass_kg", mass_kg, low=0.0, low_open=True, unit="kg")
    f1 = _scalar("dynamic_load_n", dynamic_load_n, low=0.0, low_open=True, unit="N")
    prov = provider or ClosedFormProvider(model, on_lift_off="nan")
    rotor = SupportedRotor(np.array([[m]]), np.zeros((1, 1)), np.zeros((1, 1)),
                           (ProviderSupport(("x",), prov, static_load_n, name="bump"),), dof_names=("x",))
    grid = amplitude_grid(model, static_load_n) if amplitudes_m is None else amplitudes_m
    lin = self_consistent_response(rotor, np.array([f1 + 0j]), omega, grid)
    if not nonlinear:
        return lin
    system = RotorSystem(np.array([[m]]), np.zeros((1, 1)), np.zeros((1, 1)),
                         (RotorBump((0,), 0.0, model, name="bump"),), dof_names=("x",))
    ex = Excitation(static_force=[float(static_load_n)], cosine_force=[f1])
    chk = nonlinear_check(system, ex, lin.sweep.omega.to_numpy(), lin.sweep, harmonics=harmonics)
    return ForcedResponse(lin.solutions, lin.sweep, chk)


def rotor_unbalance_response(rotor: SupportedRotor, dofs, unbalance_kg_m: float, omega, *,
                             amplitudes_m=None, nonlinear: bool = True,
                             harmonics: int = CHECK_HARMONICS) -> ForcedResponse:
    """Unbalance response of a rotor on bump rings: linearised, and checked by MHB.

    The equivalent-linear answer of :func:`self_consistent_response` with the
    unbalance force of :func:`unbalance_force`, and (``nonlinear=True``) the
    rotor-level multi-harmonic balance with every ring bump nonlinear
    (:mod:`foilcoeffs.adapters.rotor_mhb`) beside it as ``check``.

    Parameters
    ----------
    rotor : SupportedRotor
        Supports: :class:`BumpRing` and fixed :class:`Support` only.
    dofs : (x_dof, y_dof)
        The DOFs carrying the unbalance.
    unbalance_kg_m : float
        ``m e`` (kg*m), >= 0.
    omega : array_like
        Rotor speeds (rad/s), increasing.
    amplitudes_m : array_like, optional
        Scan grid of support amplitudes (m); default from 1e-3 of the smallest
        ring stick radius to just below the smallest lift-off radius.
    nonlinear : bool
        Attach the MHB comparison.
    harmonics : int
        Harmonics of the MHB reference.

    Returns
    -------
    ForcedResponse
    """
    rings = [s for s in rotor.supports if isinstance(s, BumpRing)]
    if amplitudes_m is None:
        if not rings:
            raise ParameterError("supports: amplitudes_m is needed unless the rotor has BumpRing supports")
        amplitudes_m = np.geomspace(1e-3 * min(r.stick_radius_m for r in rings),
                                    (1.0 - 1e-9) * min(r.liftoff_radius_m for r in rings), 240)
    lin = self_consistent_response(rotor, lambda om: unbalance_force(rotor, dofs, unbalance_kg_m, om),
                                   omega, amplitudes_m)
    if not nonlinear:
        return lin
    system = rotor_system(rotor)
    ex = unbalance_excitation(rotor, {tuple(dofs): unbalance_kg_m})
    chk = nonlinear_check(system, ex, lin.sweep.omega.to_numpy(), lin.sweep, harmonics=harmonics)
    return ForcedResponse(lin.solutions, lin.sweep, chk)


def mhb_frequency_response():
    """The direct multi-harmonic-balance sweep of foilcoeffs, or None if not installed.

    Looks for ``frequency_response`` in ``foilcoeffs``, ``foilcoeffs.solvers.harmonic``
    and ``foilcoeffs.solvers.continuation``, in that order.
    """
    import importlib
    for mod in ("foilcoeffs", "foilcoeffs.solvers.harmonic", "foilcoeffs.solvers.continuation"):
        try:
            fn = getattr(importlib.import_module(mod), "frequency_response", None)
        except ImportError:
            fn = None
        if callable(fn):
            return fn
    return None
