"""Truncation-error estimates of the harmonic balance, and the ``harmonics="auto"`` mode.

The estimate.  A point solved with ``n`` harmonics and ``N`` AFT samples is
solved again with ``2 n`` harmonics and ``2 N`` samples, starting from its
own solution (zero-padded), and the estimate is the relative change of what
the solve is asked for:

* force-controlled points (:func:`~foilcoeffs.solvers.harmonic.solve_batch`,
  sweeps, arclength): the larger of the relative changes of the response
  amplitude (half peak-to-peak of ``x1``) and of the magnitude of its
  fundamental ``|X1|``;
* amplitude-controlled points (:func:`~foilcoeffs.solvers.harmonic.solve_amplitude_batch`,
  tables): the larger of the relative changes of ``K`` and of ``C omega``
  (the amplitude is imposed, so it cannot change).  Lifted-off points are
  invalid there (a table never uses them) and are not estimated (NaN).

Why n against 2n and not the force energy in the top harmonics: the bump
force is piecewise linear with slope jumps, so its top harmonics decay
slowly and say little about how much the *response* moves; doubling ``n``
measures exactly the quantity a user reads, and it is an independent
second solve.  The samples are doubled too because at 16 harmonics and 256
samples the aliasing of the force is as large as the truncation (measured
at 100 N / 19 N, 320 rad/s: 0.065 % of the amplitude), and a check at fixed
samples would not see it.  Where the series converges like ``n^-p`` with ``p >= 1``,
the change n -> 2n is ``1 - 2^-p`` (>= 1/2) of the error of the
``n``-harmonic answer, so the estimate is at least about half of the
true error (the tests check this against time integration and against the
exact harmonic-force loop).

With fixed harmonics the solution returned is the ``n``-harmonic one and
``truncation_error`` estimates its own error.  Measured against converged
time integration at 100 N / 10 N and 19 N on the 171-point grid (points
whose error exceeds 0.02 %), the estimate is never below 0.64 times the
true error, with a median of 1.5 (4 harmonics) and 1.2 (8 harmonics): it
errs on the safe side.

The adaptive mode (``HarmonicSettings(harmonics="auto")``) starts every
point at 4 harmonics and doubles ``n`` (and the samples) until the change
n -> 2n is at most ``truncation_tolerance``; it then returns the finer,
``2 n`` solution, so ``harmonics_used`` is at least 8 and
``truncation_error`` (the last change) bounds its error from above in
every case measured.  ``max_harmonics`` caps the ``2 n`` returned.  Points
that end above the tolerance, or whose check did not converge (estimate
NaN, the ``n`` solution kept), raise one
:class:`~foilcoeffs.errors.ConvergenceWarning`.
"""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np

from ..errors import ConvergenceWarning
from .settings import MAX_SAMPLES, HarmonicSettings
from .solutions import BatchSolution

__all__ = ["level_settings", "assess", "relative_change", "KINDS"]

KINDS = ("force", "amplitude")


def level_settings(settings: HarmonicSettings, harmonics: int) -> HarmonicSettings:
    """``settings`` at ``harmonics`` with the estimate switched off.

    The AFT samples scale with the harmonics (``samples * harmonics /
    settings.harmonics``, rounded up, at most
    :data:`~foilcoeffs.solvers.settings.MAX_SAMPLES`), so a level with twice
    the harmonics also halves the sampling error of the non-smooth force.
    """
    samples = max(min(int(np.ceil(settings.samples * harmonics / settings.harmonics)), MAX_SAMPLES),
                  2 * harmonics + 2)
    return replace(settings, harmonics=harmonics, samples=samples, truncation=False,
                   adaptive=False, max_harmonics=max(settings.max_harmonics, 1))


def relative_change(old, new):
    """``|new - old| / |old|`` element-wise (dimensionless); 0 where both are
    equal (both zero included), inf where only ``old`` is zero."""
    old, new = np.broadcast_arrays(np.asarray(old, float), np.asarray(new, float))
    d = np.abs(new - old)
    with np.errstate(invalid="ignore", divide="ignore"):
        r = d / np.abs(old)
    return np.where(d == 0.0, 0.0, r)


def _measure(sol: BatchSolution, kind: str):
    if kind == "force":
        return (sol.amplitude, np.hypot(sol.coefficients[:, 1], sol.coefficients[:, 2]))
    k, c = sol.equivalent_coefficients()
    return (k, c * sol.omega)


def _estimate(a: BatchSolution, b: BatchSolution, kind: str) -> np.ndarray:
    e = np.max([relative_change(x, y) for x, y in zip(_measure(a, kind), _measure(b, kind))],
               axis=0)
    return np.where(a.converged & b.converged, e, np.nan)


def _subset(sol: BatchSolution, sel) -> BatchSolution:
    # Per-point fields are arrays; the rest (None, or a scalar such as stuck_stiffness) carry over.
    return BatchSolution(**{f: v[sel] if isinstance(v, np.ndarray) else v
                            for f in BatchSolution.__dataclass_fields__
                            for v in (getattr(sol, f),)})


def _assemble(pieces, B, err, used) -> BatchSolution:
    nmax = int(used.max())
    m = 2 * nmax + 1
    pieces = [p for p in pieces if p[0].size] or pieces[:1]
    first = pieces[0][1]
    out = {}
    for f in BatchSolution.__dataclass_fields__:
        if f in ("truncation_error", "harmonics_used") or getattr(first, f) is None:
            continue
        v0 = getattr(first, f)
        if not isinstance(v0, np.ndarray):          # a batch-wide scalar (stuck_stiffness)
            out[f] = v0
            continue
        shape = (B, m) if f in ("coefficients", "force_coefficients") else (B,) + v0.shape[1:]
        out[f] = np.zeros(shape, dtype=v0.dtype)
        for idx, sol in pieces:
            v = getattr(sol, f)
            if f in ("coefficients", "force_coefficients"):
                out[f][idx, :v.shape[1]] = v
            else:
                out[f][idx] = v
    return BatchSolution(**out, truncation_error=err, harmonics_used=used)


def assess(first: BatchSolution, settings: HarmonicSettings, solve, kind: str) -> BatchSolution:
    """Attach the truncation estimate to ``first`` (and, if adaptive, raise ``n``).

    Parameters
    ----------
    first : BatchSolution
        Points solved with ``settings.harmonics`` harmonics.
    settings : HarmonicSettings
        ``truncation``, ``adaptive``, ``truncation_tolerance`` and
        ``max_harmonics`` are used.
    solve : callable
        ``solve(level, idx, previous) -> BatchSolution``: the points ``idx``
        of the batch solved with the settings ``level``, starting from the
        solution ``previous`` of those points (fewer harmonics: pad).
    kind : {"force", "amplitude"}
        What the estimate measures (module docstring).

    Returns
    -------
    BatchSolution
        ``first`` (or its refined points) with ``truncation_error`` and
        ``harmonics_used``; coefficients zero-padded to the largest ``n``.
    """
    B = len(first)
    n = settings.harmonics
    err = np.full(B, np.nan)
    used = np.full(B, n, dtype=int)
    if not settings.truncation and not settings.adaptive:
        return replace(first, truncation_error=err, harmonics_used=used)
    pieces = []
    idx = np.arange(B)
    cur = first
    if kind == "amplitude":
        # Lifted-off amplitude-controlled points are invalid (table cells
        # never used): not estimated, NaN.
        skip = first.lift_off
        pieces.append((idx[skip], _subset(first, skip)))
        idx, cur = idx[~skip], _subset(first, ~skip)
    while idx.size:
        chk = solve(level_settings(settings, 2 * n), idx, cur)
        e = _estimate(cur, chk, kind)
        err[idx] = e
        if not settings.adaptive:
            pieces.append((idx, cur))
            break
        # Adaptive: a point whose n -> 2n change meets the tolerance (or that
        # cannot go higher) keeps the finer, 2 n solution; the others move up.
        up = ~(e <= settings.truncation_tolerance) & chk.converged & \
            (4 * n <= settings.max_harmonics)
        if kind == "amplitude":
            up &= ~chk.lift_off
        fine = ~up & chk.converged
        pieces.append((idx[fine], _subset(chk, fine)))
        used[idx[fine]] = 2 * n
        stay = ~up & ~chk.converged          # the check failed: keep n, flagged (NaN)
        pieces.append((idx[stay], _subset(cur, stay)))
        used[idx[stay]] = n
        if not up.any():
            break
        idx, cur, n = idx[up], _subset(chk, up), 2 * n
    out = _assemble(pieces, B, err, used)
    if settings.adaptive:
        bad = out.converged & ~(err <= settings.truncation_tolerance)
        if kind == "amplitude":
            bad &= ~out.lift_off
        if bad.any():
            i = int(np.nonzero(bad)[0][0])
            warnings.warn(ConvergenceWarning(
                f"harmonics='auto': {int(bad.sum())} of {B} converged points did not reach the "
                f"truncation tolerance {settings.truncation_tolerance:g} within max_harmonics = "
                f"{settings.max_harmonics} ({int(np.isnan(err[bad]).sum())} of them because "
                f"their doubled-harmonics check did not converge: estimate NaN; first at omega "
                f"= {float(out.omega[i])!r} rad/s: estimate {err[i]:.3g} with {int(used[i])} "
                "harmonics); their truncation_error column says by how much"), stacklevel=3)
    return out
