"""Adaptive refinement of a limit-cycle amplitude branch ``lam(A)``, and its folds.

:func:`~foilcoeffs.solvers.rotor_autonomous.amplitude_branch` solves the
cycles at the amplitudes it is given.  The cycles of the actual system are
the crossings ``lam(A) = 1`` of the piecewise-linear curve through those
points, so two crossings between neighbouring amplitudes (a stable and an
unstable cycle close to a fold of ``lam(A)``, the saddle-node where the
bumps stop holding the whirl) are missed on a fixed grid.

:func:`refine_branch` bisects the branch in ``log A`` where it is not
resolved near the level.  Each interval of consecutive converged points
gets its midpoint solved (all intervals of one depth in one batched Newton,
from the interpolated neighbours).  With ``g = lam - level`` and ``e`` the
distance of the midpoint's ``g`` from the chord of its ends, a parabola
through the three points stays within ``e`` of the midpoint value inside
the interval; the interval is bisected again while
``e > REFINE_RATIO * min(|g|)`` over its three points (the curve bends by
enough to reach the level), up to ``max_depth`` times.  Intervals far from
the level, or straight, cost one solve.

:func:`branch_folds` lists the interior extrema of ``lam(A)`` on a branch
(the folds of the cycle family, from the parabola through each extremum and
its neighbours): the largest ``lam`` of a fold is the factor on the
destabilising matrix up to which the bumps keep a bounded cycle there.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from .autonomous_residual import _check_system
from .rotor_autonomous import AutonomousBranch, _newton_amplitude
from .rotor_hb import _summaries
from .rotor_system import RotorSystem
from .settings import HarmonicSettings

__all__ = ["refine_branch", "branch_folds", "REFINE_RATIO", "MAX_DEPTH"]

#: An interval is bisected again while the midpoint's distance from the chord
#: exceeds this fraction of the smallest ``|lam - level|`` of its three points
#: (dimensionless): 0.5 is a safety factor of 2 on the parabola bound (the
#: parabola through the three points cannot reach the level unless
#: ``e >= min |g|``).
REFINE_RATIO = 0.5

#: Default number of bisections per interval of the starting grid (a 16-point
#: grid from stick to lift-off then resolves about 1.4 % in amplitude).
MAX_DEPTH = 4


def refine_branch(system: RotorSystem, destabilising, branch: AutonomousBranch, level: float = 1.0,
                  *, speed: float = 0.0, settings: HarmonicSettings = HarmonicSettings(),
                  max_depth: int = MAX_DEPTH) -> AutonomousBranch:
    """The branch with midpoints inserted where ``lam(A)`` may hide crossings of ``level``.

    Parameters
    ----------
    system : RotorSystem
        Structure without the destabilising part, as for ``amplitude_branch``.
    destabilising : array_like, shape (n, n)
        ``K_d`` (N/m).
    branch : AutonomousBranch
        From :func:`~foilcoeffs.solvers.rotor_autonomous.amplitude_branch`,
        amplitudes increasing.
    level : float
        The ``lam`` whose crossings matter (dimensionless); 1 is the rotor itself.
    speed : float
        Rotor speed for the gyroscopic matrix (rad/s), as used for ``branch``.
    settings : HarmonicSettings
        As used for ``branch``.
    max_depth : int
        Bisections allowed per starting interval, >= 0.

    Returns
    -------
    AutonomousBranch
        All points of ``branch`` and the converged midpoints, by amplitude.
        Midpoints that do not converge are left out (the interval stays as it was).
    """
    kd, ref, s = _check_system(system, destabilising, branch.reference_dof, speed)
    level = _v.scalar("level", level)
    depth = _v.integer("max_depth", max_depth, low=0, high=20)
    A = np.asarray(branch.amplitude, dtype=float)
    if A.size > 1 and not np.all(np.diff(A) > 0):
        raise ParameterError("branch.amplitude must increase strictly (m); join or sort the branch "
                             "by amplitude first")
    pts = [(A[i], branch.coefficients[i], branch.omega[i], branch.lam[i], branch.residual[i])
           for i in range(A.size)]
    conv = [bool(c) for c in branch.converged]
    # Intervals to test: consecutive converged points, as index pairs into ``pts``.
    todo = [(i, j) for i, j in zip(range(A.size - 1), range(1, A.size)) if conv[i] and conv[j]]
    for _ in range(depth):
        if not todo:
            break
        a = np.array([np.sqrt(pts[i][0] * pts[j][0]) for i, j in todo])
        f = np.array([np.log(am / pts[i][0]) / np.log(pts[j][0] / pts[i][0])
                      for am, (i, j) in zip(a, todo)])
        Qg = np.stack([pts[i][1] + t * (pts[j][1] - pts[i][1]) for t, (i, j) in zip(f, todo)])
        wg = np.array([pts[i][2] + t * (pts[j][2] - pts[i][2]) for t, (i, j) in zip(f, todo)])
        lg = np.array([pts[i][3] + t * (pts[j][3] - pts[i][3]) for t, (i, j) in zip(f, todo)])
        Q, w, lm, res = _newton_amplitude(system, kd, ref, a, Qg, wg, lg, s, settings)
        nxt = []
        for k, (i, j) in enumerate(todo):
            if not (res[k] <= settings.tolerance and w[k] > 0):
                continue
            pts.append((a[k], Q[k], w[k], lm[k], res[k]))
            conv.append(True)
            m = len(pts) - 1
            g = np.array([pts[i][3], lm[k], pts[j][3]]) - level
            e = abs(g[1] - 0.5 * (g[0] + g[2]))
            if e > REFINE_RATIO * np.abs(g).min():
                nxt += [(i, m), (m, j)]
        todo = nxt
    order = np.argsort([p[0] for p in pts], kind="stable")
    A2 = np.array([pts[i][0] for i in order])
    Q2 = np.stack([pts[i][1] for i in order])
    w2 = np.array([pts[i][2] for i in order])
    l2 = np.array([pts[i][3] for i in order])
    r2 = np.array([pts[i][4] for i in order])
    c2 = np.array([conv[i] for i in order], dtype=bool)
    hb = _summaries(system, Q2, np.abs(w2), np.full(A2.size, s), r2,
                    np.zeros(A2.size, dtype=int), settings)
    return dataclasses.replace(branch, amplitude=A2, lam=l2, omega=w2, coefficients=Q2,
                               residual=r2, converged=c2, lift_off=hb.lift_off, stuck=hb.stuck)


def branch_folds(branch: AutonomousBranch) -> list:
    """Interior extrema of ``lam(A)`` over converged points: the folds of the cycle family.

    Each extremum point and its converged neighbours give a parabola in
    ``log A``; its vertex estimates the fold.

    Parameters
    ----------
    branch : AutonomousBranch
        Amplitudes increasing.

    Returns
    -------
    list of dict
        ``amplitude_m`` (m), ``lam`` (dimensionless) of the vertex, ``kind``
        (``"max"`` or ``"min"``), and ``index`` of the extremal branch point.
    """
    ok = np.flatnonzero(branch.converged)
    u = np.log(branch.amplitude[ok])
    g = branch.lam[ok]
    out = []
    for k in range(1, ok.size - 1):
        d0, d1 = g[k] - g[k - 1], g[k + 1] - g[k]
        if d0 * d1 >= 0.0:
            continue
        c = np.polyfit(u[k - 1:k + 2] - u[k], g[k - 1:k + 2], 2)
        uv = -c[1] / (2 * c[0]) if c[0] != 0 else 0.0
        uv = float(np.clip(uv, u[k - 1] - u[k], u[k + 1] - u[k]))
        out.append({"amplitude_m": float(np.exp(u[k] + uv)), "lam": float(np.polyval(c, uv)),
                    "kind": "max" if d0 > 0 else "min", "index": int(ok[k])})
    return out
