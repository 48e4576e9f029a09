"""Continuation of rotor MHB solutions in frequency (or speed): natural and pseudo-arclength.

:func:`rotor_sweep` is natural continuation: each frequency starts from the
solution at the previous one (extrapolated along the secant of the last two),
and a point that fails is retried from the linearised guesses of
:func:`foilcoeffs.solvers.rotor_hb.linear_guess`.  It is computed by
:func:`foilcoeffs.solvers.rotor_natural.natural_sweep`: segments of the sweep
side by side, checked against that rule (same result, fewer solver calls).

:func:`rotor_arclength` follows the response curve in arclength through
turning points.  The unknowns are the scaled harmonics and the frequency;
the predictor is the unit tangent, the corrector Newton on ``R = 0`` plus
the arclength condition.  ``dR/dw`` is exact: the linear operator and the
unbalance force are quadratic in ``w``, so a central difference of them is
exact to rounding, and the bump force does not depend on ``w``.

Folds are detected and refined by :mod:`foilcoeffs.solvers.rotor_folds`.

Every point can carry its Floquet stability
(:func:`foilcoeffs.solvers.floquet.floquet_multipliers`); on an arclength
curve, points whose multipliers are within the resolution of the unit
circle are decided by the folds (a real multiplier crosses +1 only there).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from ..errors import ConvergenceError, ConvergenceWarning, ParameterError
from .floquet import FloquetResult, floquet_multipliers
from .rotor_hb import (RotorHBResult, _bump_forces, _summaries, linear_guess, linear_operator,
                       solve_rotor)
from .rotor_natural import LANES, natural_sweep
from .rotor_folds import _fold_verdict, _refine_fold, fold_indices
from .rotor_system import Excitation, RotorSystem
from .settings import HarmonicSettings
from .continuation import _tangent   # the same oriented null vector as the 1-DOF arclength

__all__ = ["RotorSweep", "rotor_sweep", "rotor_arclength", "FOLD_TOLERANCE"]

#: Smallest retreat in frequency after a turning point, relative to the
#: largest frequency of the sweep, for it to count as a fold (dimensionless).
#: Corner flicker of the piecewise-smooth curve is orders of magnitude smaller
#: (1e-7); Swanson's 100 N / 19 N jump band is 1e-3 of its frequency.  Near a
#: vertical tangent the discretised curve may turn back by less than this (at
#: 100 N / 10 N, 8 harmonics: 0.04 rad/s at 474 rad/s); such hair-width bands are
#: not reported.
FOLD_TOLERANCE = 2e-4

#: Smallest cosine between successive tangents accepted in one arclength step.
_MIN_TANGENT_COSINE = 0.7


@dataclass(frozen=True)
class RotorSweep:
    """A swept rotor response with its stability.

    Attributes
    ----------
    result : RotorHBResult
        The periodic solutions, in curve order.
    floquet : FloquetResult or None
        Floquet multipliers and stability per point (None if not computed).
    folds : tuple of float
        Fold frequencies (rad/s), arclength sweeps only.
    complete : bool
        The sweep reached its last frequency.
    """

    result: RotorHBResult
    floquet: FloquetResult | None
    folds: tuple = ()
    complete: bool = True

    @property
    def stable(self) -> np.ndarray:
        """Stable flag per point (False where not converged or not computed)."""
        if self.floquet is None:
            return np.zeros(len(self.result), dtype=bool)
        return self.floquet.stable & self.result.converged

    def to_dataframe(self):
        """Table of :meth:`RotorHBResult.to_dataframe` plus ``stable`` and ``max_multiplier``."""
        df = self.result.to_dataframe()
        if self.floquet is not None:
            df["stable"] = self.stable
            df["max_multiplier"] = self.floquet.max_modulus
        df.attrs["folds"] = list(self.folds)
        df.attrs["complete"] = self.complete
        return df


def _concat(parts) -> RotorHBResult:
    f = RotorHBResult.__dataclass_fields__
    first = parts[0]
    return RotorHBResult(**{k: (np.concatenate([getattr(p, k) for p in parts])
                                if isinstance(getattr(first, k), np.ndarray) else getattr(first, k))
                            for k in f})


def _speed_like(speed, shape):
    """``speed`` (rad/s) broadcast to the sweep's ``shape``; a mismatch is a ParameterError."""
    arr = _v.array("speed", speed, unit="rad/s")
    try:
        return np.broadcast_to(arr, shape)
    except ValueError:
        raise ParameterError(f"speed has shape {arr.shape}, omega has shape {shape}: not allowed "
                             f"together; expected a scalar or an array of shape {shape} (rad/s), "
                             "one speed per frequency") from None


def rotor_sweep(system: RotorSystem, excitation: Excitation, omega, *, speed=None,
                settings: HarmonicSettings = HarmonicSettings(), stability: bool = True,
                method: str = "sequential", lanes: int = LANES) -> RotorSweep:
    """Rotor MHB over a list of frequencies by natural continuation.

    Parameters
    ----------
    system : RotorSystem
    excitation : Excitation
    omega : array_like, shape (P,)
        Frequencies in sweep order (rad/s), > 0.
    speed : float or array_like, optional
        Rotor speed (rad/s); default ``omega`` (synchronous unbalance sweep).
    settings : HarmonicSettings
    stability : bool
        Compute Floquet multipliers at every point.
    method : {"sequential", "batch"}
        ``"sequential"``: each point from the previous one.  ``"batch"``: every
        point at once from the linearised guess, failures repaired from their
        nearest converged neighbour (near folds it may land on another
        branch).
    lanes : int
        ``"sequential"`` only: segments of the sweep continued side by side
        and then checked against the one-after-the-other rule
        (:func:`foilcoeffs.solvers.rotor_natural.natural_sweep`; the result
        is the plain loop's, to solver tolerance); 1 runs the plain loop.

    Returns
    -------
    RotorSweep
    """
    w = np.atleast_1d(_v.array("omega", omega, low=0.0, low_open=True, unit="rad/s",
                               allow_empty=False)).ravel()
    s = None if speed is None else _speed_like(speed, w.shape)
    if method not in ("sequential", "batch"):
        raise ParameterError(f"method must be 'sequential' or 'batch', got {method!r}")
    lanes = _v.integer("lanes", lanes, low=1)
    if method == "batch":
        res = solve_rotor(system, excitation, w, speed=s, settings=settings)
        res = _repair(system, excitation, w, s, settings, res)
    else:
        Q, rs, its, _ = natural_sweep(system, excitation, w, s, settings, lanes)
        sp = w.copy() if s is None else np.array(s, dtype=float)
        res = _summaries(system, Q, w, sp, rs, its, settings)
    _warn(res)
    fl = floquet_multipliers(system, res, settings) if stability else None
    return RotorSweep(res, fl)


def _warn(res):
    bad = ~res.converged
    if bad.any():
        warnings.warn(ConvergenceWarning(
            f"{int(bad.sum())} of {bad.size} rotor MHB points did not converge (first at omega = "
            f"{float(res.omega[bad][0])!r} rad/s); they are flagged converged=False"), stacklevel=3)


def _repair(system, excitation, w, s, settings, res):
    res_parts = [res.take(np.array([i])) for i in range(len(res))]
    ok = res.converged.copy()
    for i in np.flatnonzero(~ok):
        good = np.flatnonzero(ok)
        if good.size == 0:
            break
        order = good[np.argsort(np.abs(good - i))][:2]
        for j in order:
            r = solve_rotor(system, excitation, [w[i]], speed=None if s is None else s[i:i + 1],
                            settings=settings, initial=res_parts[j].coefficients)
            if r.converged[0] or r.residual[0] < res_parts[i].residual[0]:
                res_parts[i] = r
            if r.converged[0]:
                ok[i] = True
                break
    return _concat(res_parts)


def rotor_arclength(system: RotorSystem, excitation: Excitation, omega_start: float,
                    omega_stop: float, *, speed: float | None = None,
                    settings: HarmonicSettings = HarmonicSettings(), step: float = 0.02,
                    max_step: float = 0.05, min_step: float = 1e-6, max_points: int = 5000,
                    fold_tolerance: float = FOLD_TOLERANCE, stability: bool = True) -> RotorSweep:
    """Pseudo-arclength continuation of the rotor response in frequency, with folds.

    Parameters
    ----------
    system : RotorSystem
    excitation : Excitation
    omega_start, omega_stop : float
        Frequency limits (rad/s); the curve is followed from ``omega_start``
        until it leaves the interval.
    speed : float, optional
        Fixed rotor speed (rad/s) for a frequency sweep; default: the speed
        follows the frequency (synchronous unbalance sweep).
    settings : HarmonicSettings
    step, max_step, min_step : float
        Initial, largest and smallest arclength step (scaled units: the
        frequency is scaled by the span, the harmonics by the largest
        linearised response amplitude).
    max_points : int
        Upper bound on the number of points.
    fold_tolerance : float
        See :data:`FOLD_TOLERANCE`.
    stability : bool
        Compute Floquet multipliers along the curve.

    Returns
    -------
    RotorSweep
        ``folds`` lists the fold frequencies (rad/s); ``complete`` says
        whether ``omega_stop`` was reached.
    """
    w0 = _v.scalar("omega_start", omega_start, low=0.0, low_open=True, unit="rad/s")
    w1 = _v.scalar("omega_stop", omega_stop, low=0.0, low_open=True, unit="rad/s")
    if w0 == w1:
        raise ParameterError(f"omega_stop = {w1!r} rad/s is not allowed; expected a frequency "
                             f"different from omega_start = {w0!r} rad/s")
    fixed_speed = None if speed is None else _v.scalar("speed", speed, unit="rad/s")
    step = _v.scalar("step", step, low=0.0, low_open=True)
    max_step = _v.scalar("max_step", max_step, low=0.0, low_open=True)
    min_step = _v.scalar("min_step", min_step, low=0.0, low_open=True)
    max_points = _v.integer("max_points", max_points, low=2)
    fold_tolerance = _v.scalar("fold_tolerance", fold_tolerance, low=0.0)
    n, h = system.n_dofs, settings.harmonics
    m = 2 * h + 1
    nm = n * m
    wref = abs(w1 - w0)
    probe = linear_guess(system, excitation, np.linspace(min(w0, w1), max(w0, w1), 64),
                         np.linspace(min(w0, w1), max(w0, w1), 64) if fixed_speed is None
                         else fixed_speed, h)
    zref = max(float(np.abs(probe[:, :, 1:]).max()), 1e-12)
    qref = np.full((n, m), zref)
    qref[:, 0] = max(float(np.abs(probe[:, :, 0]).max()), zref)
    qref = qref.ravel()

    def spd(w):
        return w if fixed_speed is None else fixed_speed

    def lin_f(w):
        L = linear_operator(system, [w], [spd(w)], h)[0]
        F = excitation.harmonics(n, h, [spd(w)])[0].ravel()
        return L, F

    fscale = max(float(np.abs(excitation.harmonics(n, h, [spd(max(w0, w1))])).max()),
                 max(b.model.k1 * b.preload_m for b in system.bumps), 1e-12)

    def rj(u):
        y = u[:nm] * qref
        w = u[nm] * wref
        L, F = lin_f(w)
        fnl, Jn, _, _ = _bump_forces(system, y.reshape(1, n, m), settings, True)
        r = L @ y + fnl.ravel() - F
        dw = 1e-3 * w
        Lp, Fp = lin_f(w + dw)
        Lm, Fm = lin_f(w - dw)
        drdw = ((Lp - Lm) @ y - (Fp - Fm)) / (2 * dw)
        J = np.empty((nm, nm + 1))
        J[:, :nm] = (L + Jn[0]) * qref
        J[:, nm] = drdw * wref
        return r / fscale, J / fscale

    first = solve_rotor(system, excitation, [w0], speed=None if fixed_speed is None else [fixed_speed],
                        settings=settings)
    if not first.converged[0]:
        raise ConvergenceError(f"rotor_arclength: the start at omega = {w0!r} rad/s did not converge "
                               f"(residual {float(first.residual[0]):.3g}); start elsewhere")
    u = np.r_[first.coefficients[0].ravel() / qref, w0 / wref]
    direction = np.sign(w1 - w0)
    _, J = rj(u)
    t = _tangent(J, None, direction)
    tol = settings.tolerance

    def correct(u, t, ds):
        """One predictor-corrector step; (v, t_new, residual, iterations) or None."""
        pred = u + ds * t
        v = pred.copy()
        for it in range(15):
            r, J = rj(v)
            rhs = np.r_[r, t @ (v - pred)]
            if np.abs(r).max() <= tol and abs(rhs[-1]) < 1e-10:
                t_new = _tangent(J, t, None)
                if np.linalg.norm(v - pred) > 0.5 * ds or t_new @ t < _MIN_TANGENT_COSINE:
                    return None      # jumped to another branch or turned too sharply
                return v, t_new, float(np.abs(r).max()), it
            try:
                v = v - np.linalg.solve(np.vstack([J, t[None]]), rhs)
            except np.linalg.LinAlgError:
                return None
            if not np.isfinite(v).all():
                return None
        return None

    def natural(u, t):
        """Across a stick/slip corner: a plain solve at a slightly shifted frequency."""
        sgn = 1.0 if t[nm] >= 0.0 else -1.0
        for dw in (1e-4, 1e-3, 1e-2):
            wn = (u[nm] + sgn * dw) * wref
            r = solve_rotor(system, excitation, [wn],
                            speed=None if fixed_speed is None else [fixed_speed],
                            settings=settings, initial=(u[:nm] * qref).reshape(1, n, m))
            if r.converged[0]:
                v = np.r_[r.coefficients[0].ravel() / qref, wn / wref]
                _, J = rj(v)
                return v, _tangent(J, v - u, None), float(r.residual[0]), 0
        return None

    us, ts, res_list = [u.copy()], [t.copy()], [float(first.residual[0])]
    ds = step
    complete = False
    while len(us) < max_points:
        out = correct(u, t, ds)
        if out is None:
            ds *= 0.5
            if ds >= _CORNER_STEP:
                continue
            out = natural(u, t)
            if out is None:
                if ds < min_step:
                    break
                continue
            ds = step
        if out[1][nm] * t[nm] < 0.0 and ds > _FOLD_STEP:
            ds = max(0.25 * ds, _FOLD_STEP)     # a turn: resolve it with small steps
            continue
        u, t, rr, it = out
        us.append(u.copy())
        ts.append(t.copy())
        res_list.append(rr)
        ds = min(max_step, ds * (1.5 if it <= 4 else 1.0))
        w_now = u[nm] * wref
        if (w_now - w1) * direction >= 0.0:
            complete = True
            break
        if (w_now - w0) * direction < -0.05 * wref:
            break
    U = np.array(us)
    arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(U, axis=0), axis=1))]
    ftol = fold_tolerance * max(w0, w1)
    idx = fold_indices(U[:, nm] * wref, ftol)
    folds = []
    for i in idx:
        folds.append(_refine_fold(correct, us, ts, arc, i, nm, wref, ftol))
    Q = (U[:, :nm] * qref).reshape(-1, n, m)
    w = U[:, nm] * wref
    s = w.copy() if fixed_speed is None else np.full(w.size, fixed_speed)
    res = _summaries(system, Q, w, s, np.array(res_list), np.zeros(w.size, dtype=int), settings)
    fl = floquet_multipliers(system, res, settings) if stability else None
    if fl is not None:
        fl = _fold_verdict(fl, idx)
    if not complete:
        warnings.warn(ConvergenceWarning(
            f"rotor_arclength stopped at omega = {float(w[-1])!r} rad/s after {w.size} points, "
            f"before omega_stop = {w1!r} rad/s (max_points = {max_points}, or the step fell below "
            f"min_step = {min_step!r}, or the curve turned back past omega_start); the sweep is "
            "flagged complete=False"), stacklevel=2)
    return RotorSweep(res, fl, tuple(folds), complete)


#: Arclength step below which a failing step is replaced by a natural step in
#: frequency (the curve has a stick/slip corner there).
_CORNER_STEP = 1e-3

#: Arclength step (scaled) to which the step is cut where the tangent's frequency
#: component changes sign, so a fold is sampled finely whatever ``max_step``.
_FOLD_STEP = 2e-4
