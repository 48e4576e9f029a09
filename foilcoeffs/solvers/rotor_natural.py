"""Natural continuation of rotor MHB solutions over a list of frequencies, batched.

The rule (:func:`_sequential_reference`, the plain loop and the test
oracle): point ``i`` starts from the secant extrapolation of the last two
converged points (from the last one if only one is known, from
:func:`~foilcoeffs.solvers.rotor_hb.linear_guess` if none); if that fails,
from the last converged point, then from the linear guess; the attempt of
smallest residual is kept.  Near a jump this rule decides which branch the
sweep follows.

:func:`natural_sweep` follows the same rule with far fewer Python-level
solves.  The sweep is cut into ``lanes`` contiguous segments that are
continued side by side, one batched solve per step for all segments (the
AFT then runs on every segment's bumps at once).  Segment 0 starts by the
rule itself.  Segment ``k > 0`` starts from a predictor (the rule applied
along the segments' first points alone, with a capped Newton budget), not
from the end of segment ``k - 1``, so its first two points (solved with the
capped budget too) are checked afterwards, again batched over the segments:
each is re-solved by the rule, with the full budget, from the two converged
points before it.  If both
re-solves converge and agree with the segment's points to
:data:`BRANCH_RTOL`, the rest of the segment is what the plain loop gives
(by induction: every later point had the same predictor).  Where a check
fails (the segment landed on another branch, typically inside a jump band)
the plain loop takes over from there until it agrees with the stored points
at two consecutive converged points again, or the sweep ends.  The result is
the plain loop's, point by point, to solver tolerance.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .rotor_hb import linear_guess, solve_rotor

__all__ = ["natural_sweep", "BRANCH_RTOL", "LANES"]

#: Two solutions at one frequency are taken for the same point of the same
#: branch when their harmonics differ by at most this fraction of the larger
#: one's largest harmonic (dimensionless).  Both satisfy the residual
#: tolerance (1e-9 of the force by default); distinct branches differ by
#: percent.
BRANCH_RTOL = 1e-6

#: Default number of segments continued side by side.  Each step then runs
#: the AFT on ``LANES`` times the distinct bump histories (64 for the bench
#: rotor's two identical 4-bump rings), past most of its fixed per-call cost,
#: while the 2 (LANES - 1) checked points stay a small part of a 171-point
#: sweep (measured on it: 16 beat 8 and 32).
LANES = 16

#: Newton iterations allowed to the speculative solves (the predictors and the
#: first two points of segments 1, 2, ...); a point still unconverged then
#: fails its check and is re-solved by the rule with the full budget, once.
_SPECULATIVE_ITERATIONS = 8

#: Fewest points per segment (shorter sweeps use fewer segments).
_MIN_SEGMENT = 6


def _step(system, excitation, w, s, settings, pts, hists, starts=None):
    """One natural-continuation step by the rule, batched over lanes.

    ``pts`` (L,) are the points (indices into ``w``) and ``hists`` the lanes'
    histories: lists of at most two converged ``(omega, coefficients)``,
    oldest first.  ``starts`` (L, n, m), optional, replaces the rule's
    predictors by given ones (then the linear guess if they fail).  Returns
    coefficients (L, n, m), residuals and iterations.
    """
    L = len(pts)
    n, m = system.n_dofs, 2 * settings.harmonics + 1
    wp = w[pts]
    sp = None if s is None else s[pts]
    default = _Lazy(lambda: linear_guess(system, excitation, wp, wp if s is None else sp,
                                         settings.harmonics))
    guesses = []
    for lane, (i, h) in enumerate(zip(pts, hists)):
        g = []
        if starts is not None:
            guesses.append([starts[lane], _Default(default, lane)])
            continue
        if len(h) == 2 and w[i - 1] != w[i - 2]:
            (w1, q1), (w2, q2) = h
            g.append(q2 + (q2 - q1) * (w[i] - w2) / (w2 - w1))
        elif h:
            g.append(h[-1][1])
        if h:
            g.append(h[-1][1])
        g.append(_Default(default, lane))
        guesses.append(g)
    Q = np.empty((L, n, m))
    res = np.full(L, np.nan)
    its = np.zeros(L, dtype=int)
    todo = np.arange(L)
    attempt = 0
    while todo.size:
        init = np.stack([_resolve(guesses[lane][attempt]) for lane in todo])
        q, r, it, _, _ = solve_rotor(system, excitation, wp[todo],
                                     speed=None if sp is None else sp[todo],
                                     settings=settings, initial=init, _raw=True)
        better = (attempt == 0) | (r < res[todo]) | ~np.isfinite(res[todo])
        Q[todo[better]], res[todo[better]], its[todo[better]] = q[better], r[better], it[better]
        attempt += 1
        todo = todo[~(res[todo] <= settings.tolerance)
                    & np.array([len(guesses[lane]) > attempt for lane in todo], dtype=bool)]
    return Q, res, its


class _Default:
    """Lane ``lane`` of the step's linear guesses (resolved on use)."""

    def __init__(self, lazy, lane):
        self.lazy, self.lane = lazy, lane


def _resolve(g):
    return g.lazy[g.lane] if isinstance(g, _Default) else g


class _Lazy:
    """The linear guesses of a step, computed on first use (most steps never need them)."""

    def __init__(self, make):
        self._make, self._value = make, None

    def __getitem__(self, i):
        if self._value is None:
            self._value = self._make()
        return self._value[i]


def _push(hist, wi, qi, ok):
    return (hist + [(wi, qi)])[-2:] if ok else hist


def _history(w, Q, ok, i):
    """The last two converged points before ``i`` (oldest first)."""
    good = np.flatnonzero(ok[:i])[-2:]
    return [(w[j], Q[j]) for j in good]


def _sequential_reference(system, excitation, w, s, settings):
    """The plain loop, one ``solve_rotor`` per attempt (the rule; the test oracle)."""
    Qs, rs, its = [], [], []
    prev = []
    for i, wi in enumerate(w):
        si = None if s is None else s[i:i + 1]
        init = None
        if len(prev) == 2 and w[i - 1] != w[i - 2]:
            (w1, q1), (w2, q2) = prev
            init = q2 + (q2 - q1) * (wi - w2) / (w2 - w1)
        elif prev:
            init = prev[-1][1]
        best = None
        for guess in ([init] if init is not None else []) + ([prev[-1][1]] if prev else []) + [None]:
            out = solve_rotor(system, excitation, [wi], speed=si, settings=settings,
                              initial=None if guess is None else guess[None], _raw=True)
            if best is None or out[1][0] < best[1][0] or not np.isfinite(best[1][0]):
                best = out
            if best[1][0] <= settings.tolerance:
                break
        Qs.append(best[0][0])
        rs.append(best[1][0])
        its.append(best[2][0])
        if best[1][0] <= settings.tolerance:
            prev = (prev + [(wi, best[0][0])])[-2:]
    return np.array(Qs), np.array(rs), np.array(its)


def _same(a, b):
    return np.abs(a - b).max(axis=(-2, -1)) <= BRANCH_RTOL * np.maximum(
        np.abs(a).max(axis=(-2, -1)), np.abs(b).max(axis=(-2, -1)))


def natural_sweep(system, excitation, w, s, settings, lanes: int = LANES):
    """Natural continuation by the rule, segments side by side (see the module docstring).

    Parameters
    ----------
    system : RotorSystem
    excitation : Excitation
    w : ndarray, shape (P,)
        Frequencies in sweep order (rad/s).
    s : ndarray, shape (P,) or None
        Rotor speeds (rad/s); None: ``s = w``.
    settings : HarmonicSettings
    lanes : int
        Segments continued side by side (1: the plain loop).

    Returns
    -------
    Q : ndarray, shape (P, n, 2 h + 1)
        Coefficients (m).
    res : ndarray, shape (P,)
        Normalised residuals (dimensionless).
    its : ndarray of int, shape (P,)
        Newton iterations, checks and repairs included.
    repaired : int
        Points the plain loop re-solved after a failed check.
    """
    P = w.size
    tol = settings.tolerance
    K = int(max(1, min(lanes, P // _MIN_SEGMENT)))
    if K == 1:
        return (*_sequential_reference(system, excitation, w, s, settings), 0)
    bounds = np.linspace(0, P, K + 1).astype(int)
    Q = np.empty((P, system.n_dofs, 2 * settings.harmonics + 1))
    res = np.empty(P)
    its = np.zeros(P, dtype=int)
    hists = [[] for _ in range(K)]
    # Predictors of the segments' first points: the rule along those points alone.  They
    # are speculative (the checks decide), so their Newton effort is capped.
    spec = replace(settings, max_iterations=min(settings.max_iterations, _SPECULATIVE_ITERATIONS))
    pred = np.empty((K,) + Q.shape[1:])
    hist = []
    w_k = w[bounds[:-1]]
    s_k = None if s is None else s[bounds[:-1]]
    for k, b in enumerate(bounds[:-1]):
        # The first is point 0 by the rule itself (full budget): segment 0 starts with it.
        q, r, it = _step(system, excitation, w_k, s_k, settings if k == 0 else spec, [k], [hist])
        if k == 0:
            first = (q, r, it)
        pred[k] = q[0]
        its[b] += it[0] if k else 0
        hist = _push(hist, w_k[k], q[0], r[0] <= tol)
    for t in range(int(np.diff(bounds).max())):
        lane = np.flatnonzero(bounds[:-1] + t < bounds[1:])
        pts = bounds[lane] + t
        if t == 0:
            # Segment 0 starts by the rule itself (full budget, linear guess), as the plain
            # loop does; the other segments from their speculative predictors (checked below).
            q, r, it = first
            q2, r2, it2 = _step(system, excitation, w, s, spec, pts[1:], [[]] * (lane.size - 1),
                                pred[lane[1:]])
            q, r, it = np.concatenate([q, q2]), np.concatenate([r, r2]), np.concatenate([it, it2])
        elif t == 1 and lane.size > 1:
            # The second points of segments 1, 2, ... are checked below as well: capped too,
            # so a hard point (a jump) costs the full budget once, in the check.
            q, r, it = _step(system, excitation, w, s, settings, pts[:1], [hists[0]])
            q2, r2, it2 = _step(system, excitation, w, s, spec, pts[1:],
                                [hists[k] for k in lane[1:]])
            q, r, it = np.concatenate([q, q2]), np.concatenate([r, r2]), np.concatenate([it, it2])
        else:
            q, r, it = _step(system, excitation, w, s, settings, pts, [hists[k] for k in lane])
        Q[pts], res[pts] = q, r
        its[pts] += it
        for j, k in enumerate(lane):
            hists[k] = _push(hists[k], w[pts[j]], q[j], r[j] <= tol)
    # Check the first two points of every segment after the first, batched.
    starts = bounds[1:-1]
    ok = res <= tol
    h = [_history(w, Q, ok, b) for b in starts]
    q0, r0, i0 = _step(system, excitation, w, s, settings, starts, h)
    h = [_push(hk, w[b], q0[j], r0[j] <= tol) for j, (hk, b) in enumerate(zip(h, starts))]
    q1, r1, i1 = _step(system, excitation, w, s, settings, starts + 1, h)
    its[starts] += i0
    its[starts + 1] += i1
    agree = ((r0 <= tol) & (r1 <= tol) & ok[starts] & ok[starts + 1]
             & _same(q0, Q[starts]) & _same(q1, Q[starts + 1]))
    # Repair each failed check in order with the plain loop (points before it are final).
    repaired = 0
    done = 0
    for c in np.flatnonzero(~agree):
        b = starts[c]
        if b < done:
            continue                  # already re-solved by the previous repair
        hist = _history(w, Q, res <= tol, b)
        run = 0
        i = b
        while i < P and run < 2:
            if i == b:                # the check solved it from this very history
                q, r, it = q0[c:c + 1], r0[c:c + 1], np.zeros(1, dtype=int)
            elif i == b + 1 and run == 0:     # ... and this one too, after q0 replaced Q[b]
                q, r, it = q1[c:c + 1], r1[c:c + 1], np.zeros(1, dtype=int)
            else:
                q, r, it = _step(system, excitation, w, s, settings, [i], [hist])
            conv = r[0] <= tol
            if conv and res[i] <= tol and _same(q[0], Q[i]):
                run += 1                 # keep the stored point: later predictors used it
            else:
                run = 0
                Q[i], res[i] = q[0], r[0]
            its[i] += it[0]
            repaired += 1
            hist = _push(hist, w[i], Q[i], conv)
            i += 1
        done = i
    return Q, res, its, repaired
