"""Frequency sweeps of the mass--bump system: natural and pseudo-arclength continuation.

:func:`frequency_response` is Swanson's procedure (2006, section "Dynamic
Response--Approach"): each point starts from the previous solution, and a
point that fails is retried with the cosine and sine of the fundamental
swapped (the point-by-point solver is :mod:`foilcoeffs.solvers.sequential`).
``method="batch"`` instead solves every frequency at once from
describing-function starting guesses (see :func:`describing_function_guess`)
and repairs any failure by continuation from its converged neighbour.

:func:`arclength_response` follows the response curve in arclength, so it
passes turning points (folds) where a natural sweep has to jump or stall,
and reports them.
"""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np
import pandas as pd

from .. import _validate as _v
from ..errors import ConvergenceError, ConvergenceWarning
from ..model.forcelaw import BumpModel
from .guesses import describing_function_guess
from .sequential import _sequential
from .settings import MAX_SAMPLES
from .truncation import assess
from .harmonic import (
    _improves,
    _pad,
    BatchSolution,
    HarmonicSettings,
    _summaries,
    aft,
    solve_batch,
)

__all__ = ["frequency_response", "arclength_response", "confirmed_folds", "describing_function_guess",
           "FOLD_RESOLUTION"]

#: Smallest cosine between successive tangents accepted in one arclength
#: step (about 45 degrees); sharper turns are retried with a smaller step.
_MIN_TANGENT_COSINE = 0.7

#: Default ``fold_resolution``: a reversal of the sweep direction is a fold
#: only if it persists over 1e-4 omega (0.03 rad/s at 316 rad/s).  The
#: corners of the piecewise-linear law make the computed points zigzag by
#: ~0.007 rad/s near the 100 N / 19 N folds (measured), the S-curve there
#: spans 0.3 rad/s.
FOLD_RESOLUTION = 1e-4

_METHODS = ("sequential", "batch")


def frequency_response(model: BumpModel, mass, static_load, dynamic_load, omega, harmonics: int = 4,
                       samples: int = 256, *, method: str = "sequential",
                       settings: HarmonicSettings | None = None) -> pd.DataFrame:
    """Force-controlled frequency response by harmonic balance (Swanson 2006, Figs. 6-11).

    Parameters
    ----------
    model : BumpModel
    mass : float
        Mass (kg), > 0.
    static_load : float
        Static force ``F0`` (N), > 0.
    dynamic_load : float
        Cosine force amplitude ``F1`` (N), >= 0.
    omega : array_like, shape (nw,)
        Excitation frequencies in sweep order (rad/s), > 0.
    harmonics, samples : int
        Harmonics kept and AFT samples per period (ignored if ``settings``).
    method : {"sequential", "batch"}
        ``"sequential"``: natural continuation with the paper's cos/sin swap
        recovery.  ``"batch"``: all points at once from describing-function
        guesses, failures repaired sequentially.
    settings : HarmonicSettings, optional

    Returns
    -------
    pandas.DataFrame
        Columns ``omega, amplitude, friction_amplitude, phase_deg, residual,
        converged, lift_off, stuck, iterations`` and the harmonics
        ``X0, Xc1, Xs1, ...`` (m), one row per frequency, in input order.
        ``amplitude`` is half the peak-to-peak of ``x1`` (m).
        ``truncation_error`` (n -> 2n change of the response) and
        ``harmonics_used`` per frequency; with ``harmonics="auto"`` the
        sweep is done at 4 harmonics and each point is then raised on its
        own (:mod:`foilcoeffs.solvers.truncation`).
    """
    _v.instance("model", model, BumpModel, "a foilcoeffs.BumpModel")
    outer = settings or HarmonicSettings(harmonics=harmonics, samples=samples)
    _v.instance("settings", outer, HarmonicSettings, "a foilcoeffs.HarmonicSettings or None")
    _v.choice("method", method, _METHODS)
    settings = replace(outer, truncation=False, adaptive=False)
    mass = _v.scalar("mass", mass, low=0.0, low_open=True, unit="kg")
    static_load = _v.scalar("static_load", static_load, low=0.0, low_open=True, unit="N")
    dynamic_load = _v.scalar("dynamic_load", dynamic_load, low=0.0, unit="N")
    w = _v.array("omega", omega, low=0.0, low_open=True, unit="rad/s")
    if w.ndim != 1 or w.size == 0:
        _v.fail("omega", f"an array of shape {w.shape}", "a non-empty 1-D array of frequencies "
                "> 0 rad/s")
    if method == "batch":
        guess = describing_function_guess(model, mass, static_load, dynamic_load, w,
                                          settings.harmonics)
        sol = solve_batch(model, mass, static_load, dynamic_load, w, settings=settings,
                          initial=guess)
        sol = _repair(model, mass, static_load, dynamic_load, w, settings, sol)
    else:
        sol = _sequential(model, mass, static_load, dynamic_load, w, settings)
    sol = _assess_sweep(model, mass, static_load, dynamic_load, sol, outer)
    bad = ~sol.converged
    if bad.any():
        warnings.warn(ConvergenceWarning(
            f"{int(bad.sum())} of {bad.size} frequencies did not converge (first at omega = "
            f"{float(w[bad][0])!r} rad/s); they are flagged converged=False"), stacklevel=2)
    return sol.to_dataframe()


def _assess_sweep(model, mass, f0, f1, sol: BatchSolution, settings) -> BatchSolution:
    """Truncation estimate (and adaptive ``n``) of every point of a force-controlled curve."""
    def again(level, idx, prev):
        return solve_batch(model, mass, f0, f1, sol.omega[idx], settings=level,
                           initial=_pad(prev.coefficients, level.harmonics))
    return assess(sol, settings, again, "force")


def _repair(model, mass, f0, f1, w, settings, sol: BatchSolution) -> BatchSolution:
    bad = np.nonzero(~sol.converged)[0]
    if bad.size == 0:
        return sol
    pts = [sol.point(i) for i in range(len(sol))]
    z_all = sol.coefficients.copy()
    ok = sol.converged.copy()
    for i in bad:
        good = np.nonzero(ok)[0]
        if good.size == 0:
            continue
        j = good[np.argmin(np.abs(good - i))]
        s = solve_batch(model, mass, f0, f1, w[i], settings=settings, initial=z_all[j][None])
        if _improves(s.residual[:1], np.array([pts[i].residual]))[0]:
            pts[i] = s.point(0)
            z_all[i] = s.coefficients[0]
            ok[i] = s.converged[0]
    return _from_points(pts)


def _from_points(pts) -> BatchSolution:
    return BatchSolution(
        coefficients=np.stack([p.coefficients for p in pts]),
        force_coefficients=np.stack([p.force_coefficients for p in pts]),
        **{k: np.array([getattr(p, k) for p in pts]) for k in
           ("omega", "mass", "static_load", "dynamic_load", "amplitude", "friction_amplitude",
            "phase_deg", "residual", "converged", "lift_off", "stuck", "iterations")})


def arclength_response(model: BumpModel, mass, static_load, dynamic_load, omega_start, omega_stop,
                       *, harmonics: int = 4, samples: int = 256, step: float = 0.05,
                       max_step: float = 0.5, min_step: float = 1e-5, max_points: int = 4000,
                       settings: HarmonicSettings | None = None,
                       fold_resolution: float = FOLD_RESOLUTION) -> pd.DataFrame:
    """Pseudo-arclength continuation of the response curve in frequency.

    The unknowns are the harmonics and ``omega``, scaled to order one
    (harmonics by ``F1 / k_L + F0 / k_L``, frequency by the sweep span);
    each step predicts along the unit tangent of ``R(X, omega) = 0`` and
    corrects with Newton on ``R = 0`` plus the arclength condition.  The
    step adapts to the corrector's effort.

    Folds.  A fold is a turning point of ``omega`` along the curve.  The
    residual is only piecewise smooth (the node starts and stops sliding),
    so near a fold the one-sided tangents flicker and the computed points
    can zigzag in ``omega`` by a few thousandths of a rad/s; those corners
    are not folds.  A fold is reported only where the sweep direction of the
    computed points reverses and the reversal persists over a frequency
    excursion of at least ``fold_resolution * omega`` on both sides
    (shorter back-and-forth excursions are pruned pairwise, smallest
    first).  Its frequency is the vertex of the parabola ``omega(s)``
    through the extreme point and its two neighbours, moved from the extreme
    point by at most the smaller drop of ``omega`` to a neighbour.  A ``max_step`` so
    coarse that it steps over a whole S-shaped stretch cannot see it:
    check with two step sizes (``tests/test_truncation.py`` does).

    Parameters
    ----------
    model : BumpModel
    mass : float
        Mass (kg), > 0.
    static_load, dynamic_load : float
        ``F0`` and ``F1`` (N).
    omega_start, omega_stop : float
        Sweep limits (rad/s); the curve is followed from ``omega_start``
        until ``omega`` leaves the interval.
    harmonics, samples : int
        ``harmonics="auto"`` follows the whole curve at 4, 8, ... harmonics
        until every point's truncation estimate meets the tolerance (one
        ``n`` for the whole curve, so its folds stay consistent).
    step, max_step, min_step : float
        Initial, largest and smallest arclength step (scaled units).
    max_points : int
        Upper bound on the number of points.
    settings : HarmonicSettings, optional
    fold_resolution : float
        Smallest relative frequency excursion (dimensionless), >= 0, that
        makes a reversal of the sweep direction a fold.

    Returns
    -------
    pandas.DataFrame
        One row per point along the curve with the columns of
        :func:`frequency_response` (``truncation_error`` included) plus
        ``fold`` (True at the computed point nearest each fold).
        ``df.attrs["folds"]`` lists the fold frequencies (rad/s) and
        ``df.attrs["complete"]`` says whether ``omega_stop`` was reached.
    """
    settings = settings or HarmonicSettings(harmonics=harmonics, samples=samples)
    mass = _v.scalar("mass", mass, low=0.0, low_open=True, unit="kg")
    f0 = _v.scalar("static_load", static_load, low=0.0, low_open=True, unit="N")
    f1 = _v.scalar("dynamic_load", dynamic_load, low=0.0, unit="N")
    w0 = _v.scalar("omega_start", omega_start, low=0.0, low_open=True, unit="rad/s")
    w1 = _v.scalar("omega_stop", omega_stop, low=0.0, low_open=True, unit="rad/s")
    fold_resolution = _v.scalar("fold_resolution", fold_resolution, low=0.0, high=1.0)
    if w1 == w0:
        _v.fail("omega_stop", repr(w1), f"a value other than omega_start = {w0!r} rad/s",
                unit="rad/s")
    n = settings.harmonics
    fixed = replace(settings, adaptive=False, truncation=settings.truncation or settings.adaptive)
    while True:
        level = replace(fixed, harmonics=n,
                        samples=max(min(fixed.samples * n // fixed.harmonics, MAX_SAMPLES), 2 * n + 2))
        sol, s_arc, complete = _arclength_curve(model, mass, f0, f1, w0, w1, step, max_step,
                                                min_step, max_points,
                                                replace(level, truncation=False))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            sol = _assess_sweep(model, mass, f0, f1, sol, level)
        err = sol.truncation_error
        done = ~(err > settings.truncation_tolerance)       # NaN (not estimated) counts as done
        if not settings.adaptive or done.all() or 2 * n > settings.max_harmonics:
            break
        n *= 2
    if settings.adaptive and not (err <= settings.truncation_tolerance).all():
        above = int((err > settings.truncation_tolerance).sum())
        failed = int(np.isnan(err).sum())
        warnings.warn(ConvergenceWarning(
            f"arclength_response, harmonics='auto': with {n} harmonics (max_harmonics = "
            f"{settings.max_harmonics}) {above} of {err.size} points are above the truncation "
            f"tolerance {settings.truncation_tolerance:g} and {failed} could not be checked (the "
            f"{2 * n}-harmonic check did not converge, estimate NaN); see the truncation_error "
            "column"), stacklevel=2)
    idx, folds = confirmed_folds(sol.omega, s_arc, fold_resolution)
    df = sol.to_dataframe()
    flags = np.zeros(len(df), dtype=bool)
    flags[idx] = True
    df["fold"] = flags
    df.attrs["folds"] = folds
    df.attrs["complete"] = complete
    return df


def confirmed_folds(omega, arclength, resolution: float = FOLD_RESOLUTION):
    """Turning points of ``omega`` along a curve that persist over ``resolution``.

    Parameters
    ----------
    omega : array_like, shape (p,)
        Frequencies of successive points of the curve (rad/s).
    arclength : array_like, shape (p,)
        Cumulative arclength of the points (any unit), increasing.
    resolution : float
        Smallest relative excursion of ``omega`` (dimensionless) on each side
        of a turning point for it to count.

    Returns
    -------
    index : list of int
        Point nearest each fold (the extreme ``omega``).
    folds : list of float
        Fold frequencies (rad/s), each the vertex of the parabola
        ``omega(s)`` through the extreme point and its neighbours (its
        distance from the extreme ``omega`` capped at the smaller drop of
        ``omega`` to a neighbour; the extreme ``omega`` itself when the vertex
        lies outside the neighbours).
    """
    w = np.asarray(omega, dtype=float)
    s = np.asarray(arclength, dtype=float)
    if w.size < 3:
        return [], []
    d = np.sign(np.diff(w))
    # Local extrema of the point sequence (ignoring exact repeats), with the
    # two ends as anchors.
    keep = np.nonzero(d != 0)[0]
    ext = [0]
    for a, b in zip(keep[:-1], keep[1:]):
        if d[a] * d[b] < 0:
            ext.append(int(b))
    ext.append(w.size - 1)
    # Prune the smallest back-and-forth excursion until all persist.
    while len(ext) > 2:
        we = w[ext]
        gaps = np.abs(np.diff(we)) / np.maximum(np.abs(we[:-1]), np.abs(we[1:]))
        j = int(np.argmin(gaps))
        if gaps[j] >= resolution:
            break
        if j == 0:
            del ext[1]                      # an excursion next to the start
        elif j == len(gaps) - 1:
            del ext[-2]                     # ... or next to the end
        else:
            del ext[j:j + 2]
    index, folds = [], []
    for k in range(1, len(ext) - 1):
        # The extreme point between the neighbouring turning points (pruning
        # may have removed a higher peak or a lower trough next to it).
        a, b = ext[k - 1], ext[k + 1]
        seg = w[a:b + 1]
        i = a + int(np.argmax(seg) if w[ext[k]] > w[a] else np.argmin(seg))
        ext[k] = i
        index.append(i)
        lo, hi = max(i - 1, 0), min(i + 1, w.size - 1)
        folds.append(_vertex(s[lo:hi + 1], w[lo:hi + 1], w[i]))
    return index, folds


def _vertex(s, w, w_ext):
    """Extreme value of the parabola through three points (or ``w_ext``)."""
    if s.size != 3:
        return float(w_ext)
    A = np.vander(s - s[1], 3)
    try:
        a, b, c = np.linalg.solve(A, w)
    except np.linalg.LinAlgError:
        return float(w_ext)
    if a == 0.0:
        return float(w_ext)
    v = c - b * b / (4.0 * a)
    # The vertex must lie between the neighbours in arclength to be trusted.
    if abs(b / (2.0 * a)) > max(abs(s[0] - s[1]), abs(s[2] - s[1])):
        return float(w_ext)
    # A coarse step puts the three points on a stretch that is not parabolic (the S-curve
    # turns sharply at its corners), and the vertex then overshoots: at the default step the
    # 100 N / 19 N fold at 316.29 rad/s was put at 316.64 from an extreme point at 316.17.
    # The correction is second order where the parabola holds, so it is capped at the smaller
    # drop of omega from the extreme point to a neighbour.
    cap = min(abs(w_ext - w[0]), abs(w_ext - w[2]))
    return float(w_ext + np.clip(v - w_ext, -cap, cap))


def _arclength_curve(model, mass, f0, f1, w0, w1, step, max_step, min_step, max_points,
                     settings):
    """Follow the curve at fixed harmonics: (BatchSolution, arclength, complete)."""
    n = settings.harmonics
    size = 2 * n + 1
    # Scale the offset by the static deflection and the harmonics by the
    # quasi-static dynamic deflection, so a unit step means comparable
    # relative changes in every unknown.
    zref = np.full(size, max(f1, 1e-6 * f0) / model.loading_stiffness)
    zref[0] = f0 / model.loading_stiffness
    wref = abs(w1 - w0)
    kk = np.repeat(np.arange(n + 1), 2)[1:].astype(float)
    scale = f0 + f1

    def rj(u):
        z = u[:size] * zref
        w = u[size] * wref
        out = aft(model, z[None], settings, jacobian=True)
        d = -mass * (kk * w) ** 2
        r = d * z + out.G[0]
        r[0] -= f0
        r[1] -= f1
        J = np.empty((size, size + 1))
        J[:, :size] = (out.J[0] + np.diag(d)) * zref
        J[:, size] = -2.0 * mass * kk**2 * w * z * wref
        return r / scale, J / scale

    first = solve_batch(model, mass, f0, f1, w0, settings=settings)
    if not first.converged[0]:
        raise ConvergenceError(
            f"arclength_response: the starting point at omega_start = {w0!r} rad/s did not "
            f"converge (residual {float(first.residual[0]):.3g}); start at another frequency")
    u = np.r_[first.coefficients[0] / zref, w0 / wref]
    direction = np.sign(w1 - w0)
    r, J = rj(u)
    t = _tangent(J, None, direction)
    corner_step = 1e-3
    us = [u.copy()]
    ds = step
    complete = False
    tol = settings.tolerance
    while len(us) < max_points:
        pred = u + ds * t
        v = pred.copy()
        ok = False
        for it in range(12):
            r, J = rj(v)
            A = np.vstack([J, t[None]])
            rhs = np.r_[r, t @ (v - pred)]
            if np.abs(r).max() < tol and abs(rhs[-1]) < 1e-12:
                ok = True
                break
            try:
                v = v - np.linalg.solve(A, rhs)
            except np.linalg.LinAlgError:
                break
        if ok and (np.linalg.norm(v - pred) > 0.5 * ds or
                   _tangent(J, t, None) @ t < _MIN_TANGENT_COSINE):
            ok = False      # jumped to another branch or turned too sharply
        if not ok:
            ds *= 0.5
            if ds >= corner_step:
                continue
            # The curve has a corner where the node starts or stops sliding
            # (the residual is only piecewise smooth), and the arclength
            # hyperplane can miss the new branch: take one natural step in
            # omega across it and restart the tangent there.
            v = _natural_step(model, mass, f0, f1, u, t, zref, wref, settings, size)
            if v is None:
                if ds < min_step:
                    break
                continue
            r, J = rj(v)
            t_new = _tangent(J, v - u, None)
            ds = step
            it = 0
        else:
            t_new = _tangent(J, t, None)
        u, t = v, t_new
        us.append(u.copy())
        ds = min(max_step, ds * (1.5 if it <= 3 else 1.0))
        w_now = u[size] * wref
        if (w_now - w1) * direction >= 0.0:
            complete = True
            break
        if (w_now - w0) * direction < -0.05 * wref:
            break
    U = np.array(us)
    z = U[:, :size] * zref
    w = U[:, size] * wref
    res = np.array([np.abs(rj(ui)[0]).max() for ui in U])
    sol = _summaries(model, settings, z, w, np.full(w.size, mass), np.full(w.size, f0),
                     np.full(w.size, f1), res, np.zeros(w.size, dtype=int))
    arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(U, axis=0), axis=1))]
    return sol, arc, complete


def _natural_step(model, mass, f0, f1, u, t, zref, wref, settings, size):
    """Solve at a slightly shifted frequency from ``u``; scaled unknowns or None."""
    w = u[size] * wref
    sgn = 1.0 if t[size] >= 0.0 else -1.0
    for dw in (1e-3, 3e-3, 1e-2):
        s = solve_batch(model, mass, f0, f1, w + sgn * dw * wref, settings=settings,
                        initial=(u[:size] * zref)[None])
        if s.converged[0]:
            return np.r_[s.coefficients[0] / zref, s.omega[0] / wref]
    return None


def _tangent(J, previous, direction):
    """Unit null vector of the (m, m+1) Jacobian, oriented like ``previous``."""
    _, _, vt = np.linalg.svd(J)
    t = vt[-1]
    if previous is not None:
        if t @ previous < 0.0:
            t = -t
    elif t[-1] * direction < 0.0:
        t = -t
    return t / np.linalg.norm(t)
