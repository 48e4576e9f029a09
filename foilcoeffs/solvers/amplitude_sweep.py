"""Frequency continuation of many amplitude-controlled points at once (mass tables).

A table with a participating mass follows every (amplitude, static load)
pair along the frequency axis: each frequency starts from the pair's
solution at the previous one, and a failed step is retried in frequency
sub-steps and then from the closed-form guess.  Done one frequency at a
time for a whole block, every step waits for its slowest pair (the few
points near lift-off that take tens of damped-Newton iterations), and those
tails run as tiny batches dominated by interpreter overhead.

:func:`amplitude_frequency_sweep` runs every pair as an independent chain
instead.  Each chain carries its own task (a Newton solve at its own
frequency, from its own start), and each round serves every chain with two
batched evaluations (residuals, then residuals and Jacobians), whatever
frequency or recovery stage it is at; a chain that finishes a solve picks
its next task at once.  A row that needed backtracking tries all its step
lengths in one round.  Each chain performs exactly the iterations of the
frequency-by-frequency algorithm (:func:`sweep_reference`, kept as the
reference): the same starts, Newton steps, accepted step lengths and
recovery, so the results agree to rounding and the same cells converge.
"""

from __future__ import annotations

import numpy as np

from ..model.forcelaw import BumpModel
from .aft import _fd_jacobian, aft
from .fourier import _basis, inertia_diagonal
from .guesses import amplitude_initial_guess
from .harmonic import _extremes, _solve, _summaries, solve_amplitude_batch
from .settings import HarmonicSettings
from .solutions import BatchSolution

__all__ = ["amplitude_frequency_sweep", "sweep_reference", "SUBSTEPS"]

#: Frequency sub-steps tried, as fractions of the step from the previous
#: frequency, for cells whose continuation step failed.
SUBSTEPS = (0.25, 0.5, 0.75, 1.0)

#: Default give-up rule of :func:`amplitude_frequency_sweep`: still above
#: this normalised residual after this many iterations.  Points that end up
#: converging are far below it by then (see tests/test_amplitude_sweep.py).
STALL = (10, 1e-2)

# Chain task kinds.
_MAIN, _SUB, _FRESH = 0, 1, 2
# Newton row states.
_INIT, _LS = 0, 1
#: Line-search trials per Newton iteration (full step and 8 halvings), as in
#: :func:`foilcoeffs.solvers.harmonic._newton`.
_LINE_SEARCH = 9


def _unknowns_of(z, excitation):
    return np.concatenate([z[:, :2], z[:, 3:], excitation], axis=1)


def _recoverable(model, F, A):
    """Cells inside the closed-form lift-off amplitude (others are invalid anyway)."""
    return A < F / model.loading_stiffness


def amplitude_frequency_sweep(model: BumpModel, mass: float, static_load, amplitude, omega, *,
                              settings: HarmonicSettings = HarmonicSettings(),
                              predictor: bool = False, stall: tuple | None = None) -> BatchSolution:
    """Amplitude-controlled solutions of many pairs, each continued along frequency.

    Parameters
    ----------
    model : BumpModel
    mass : float
        Participating mass (kg), > 0.
    static_load, amplitude : ndarray, shape (P,)
        Mean bump force (N) and half peak-to-peak amplitude (m) of each pair.
    omega : ndarray, shape (nf,)
        Frequencies (rad/s), increasing; every pair is continued through them.
    settings : HarmonicSettings
    predictor : bool
        Start each frequency from the previous solution with the excitation
        moved by the change of inertia force (``-M (w_new^2 - w_old^2) X1``;
        exact for a stuck cell).  False: from the previous solution as is.
    stall : (int, float) or None
        ``(iterations, residual)``: a solve whose normalised residual is still
        above ``residual`` after ``iterations`` Newton iterations is given up
        (flagged, as it would be after ``max_iterations``).  None: never.
        With ``predictor=False, stall=None`` every chain repeats the
        iterations of :func:`sweep_reference` exactly.

    Returns
    -------
    BatchSolution
        ``nf * P`` points, frequency-major (point ``i * P + p`` is pair ``p``
        at ``omega[i]``), as :func:`solve_amplitude_batch` reports them.
    """
    F = np.asarray(static_load, dtype=float).ravel()
    A = np.asarray(amplitude, dtype=float).ravel()
    w_all = np.asarray(omega, dtype=float).ravel()
    P, nf = F.size, w_all.size
    n = settings.harmonics
    size = 2 * n + 1
    nu = size + 1
    keep = np.r_[0, 1, 3:size]
    b = _basis(n, settings.samples)
    k1 = model.k1
    tol, max_it = settings.tolerance, settings.max_iterations
    retry_it = max_it    # solve_amplitude_batch uses the full budget for every solve
    scale = F + k1 * A
    inside = _recoverable(model, F, A)
    analytic = settings.jacobian == "analytic"

    # Per-chain task state.
    freq = np.zeros(P, dtype=int)            # frequency index being solved
    kind = np.full(P, _MAIN)
    sub_k = np.zeros(P, dtype=int)           # sub-step index while kind == _SUB
    w_task = np.full(P, w_all[0])            # frequency of the current solve
    y_prev = amplitude_initial_guess(model, mass, F, A, w_all[0], n)   # start of this frequency
    y_sub = np.zeros((P, nu))                # sub-step start (last converged sub-step)
    best_y = np.zeros((P, nu))               # best result so far at this frequency
    best_res = np.full(P, np.inf)
    best_conv = np.zeros(P, dtype=bool)
    out_y = np.zeros((nf, P, nu))
    out_res = np.zeros((nf, P))
    out_it = np.zeros((nf, P), dtype=int)
    best_it = np.zeros(P, dtype=int)
    done_chain = np.zeros(P, dtype=bool)

    # Per-row Newton state (one row per chain).
    y = y_prev.copy()
    r = np.zeros((P, nu))
    J = np.zeros((P, nu, nu))
    res = np.full(P, np.inf)
    step = np.zeros((P, nu))
    ls = np.zeros(P, dtype=int)
    its = np.zeros(P, dtype=int)
    state = np.full(P, _INIT)
    bt = np.zeros(P, dtype=bool)             # the last accepted step needed backtracking
    limit = np.full(P, max_it)

    def fun(yy, rows, jac):
        wv = w_task[rows]
        D = inertia_diagonal(mass, wv, n)
        z = np.zeros((yy.shape[0], size))
        z[:, keep] = yy[:, :-2]
        out = aft(model, z, settings, jacobian=jac and analytic)
        rr = np.empty((yy.shape[0], nu))
        rr[:, :size] = D * z + out.G
        rr[:, 0] -= F[rows]
        rr[:, 1] -= yy[:, -2]
        rr[:, 2] -= yy[:, -1]
        (hi, rhi), (lo, rlo) = _extremes(b, z, out.x1.T)
        rr[:, size] = (0.5 * (hi + lo) - A[rows]) * k1
        if not jac:
            return rr, None
        Jz = out.J if out.J is not None else _fd_jacobian(model, z, settings, out.G)
        Jz = Jz + D[:, None, :] * np.eye(size)
        Jf = np.zeros((yy.shape[0], nu, nu))
        Jf[:, :size, :-2] = Jz[:, :, keep]
        Jf[:, 1, -2] = -1.0
        Jf[:, 2, -1] = -1.0
        Jf[:, size, :-2] = (0.5 * k1) * (rhi - rlo)[:, keep]
        return rr, Jf

    def start(rows, y0, w, lim):
        w_task[rows] = w
        y[rows] = y0
        its[rows] = 0
        state[rows] = _INIT
        bt[rows] = False
        limit[rows] = lim

    def stalled(rows):
        if stall is None:
            return np.zeros(rows.size, dtype=bool)
        return (its[rows] >= stall[0]) & ~(res[rows] <= stall[1])

    def new_steps(rows):
        if rows.size:
            step[rows] = _solve(J[rows], -r[rows])
            ls[rows] = 0
            state[rows] = _LS

    def record(p):
        """Store chain ``p``'s best result at its frequency and move it on."""
        i = freq[p]
        out_y[i, p], out_res[i, p], out_it[i, p] = best_y[p], best_res[p], best_it[p]
        y_prev[p] = best_y[p]
        if i + 1 == nf:
            done_chain[p] = True
            return
        freq[p] = i + 1
        kind[p] = _MAIN
        y0 = y_prev[p].copy()
        if predictor:
            y0[-2] -= mass * (w_all[i + 1] ** 2 - w_all[i] ** 2) * y0[1]
        start(np.array([p]), y0[None], w_all[i + 1], max_it)

    def offer(p, yv, rv, iv):
        """Keep ``yv`` as chain ``p``'s result if its residual is smaller (NaN loses)."""
        if rv < best_res[p] or (np.isfinite(rv) and not np.isfinite(best_res[p])):
            best_y[p], best_res[p], best_it[p] = yv, rv, iv
            best_conv[p] = rv <= tol

    def finished(p):
        """Chain ``p``'s current solve has ended: pick its next task."""
        yv, rv, iv = y[p].copy(), res[p], its[p]
        i = freq[p]
        if kind[p] == _MAIN:
            best_y[p], best_res[p], best_it[p] = yv, rv, iv
            best_conv[p] = rv <= tol
            if best_conv[p] or i == 0 or not inside[p]:
                record(p)
                return
            kind[p], sub_k[p] = _SUB, 0
            y_sub[p] = y_prev[p]
            wp = w_all[i - 1]
            start(np.array([p]), y_sub[p][None], wp + SUBSTEPS[0] * (w_all[i] - wp), retry_it)
        elif kind[p] == _SUB:
            if rv <= tol:
                y_sub[p] = yv
            k = sub_k[p] + 1
            if k < len(SUBSTEPS):
                sub_k[p] = k
                wp = w_all[i - 1]
                start(np.array([p]), y_sub[p][None], wp + SUBSTEPS[k] * (w_all[i] - wp), retry_it)
                return
            offer(p, yv, rv, iv)
            if best_conv[p]:
                record(p)
                return
            kind[p] = _FRESH
            start(np.array([p]), amplitude_initial_guess(model, mass, F[p:p + 1], A[p:p + 1],
                                                         w_all[i], n), w_all[i], retry_it)
        else:
            offer(p, yv, rv, iv)
            record(p)

    def finish_all(e):
        """:func:`finished` for many chains; plain continuation steps vectorised."""
        if e.size == 0:
            return
        i = freq[e]
        plain = (kind[e] == _MAIN) & ((res[e] <= tol) | (i == 0) | ~inside[e])
        p = e[plain]
        if p.size:
            ip = i[plain]
            out_y[ip, p], out_res[ip, p], out_it[ip, p] = y[p], res[p], its[p]
            best_y[p], best_res[p], best_it[p] = y[p], res[p], its[p]
            y_prev[p] = y[p]
            last = ip + 1 == nf
            done_chain[p[last]] = True
            q, iq = p[~last], ip[~last] + 1
            if q.size:
                freq[q] = iq
                y0 = y_prev[q].copy()
                if predictor:
                    y0[:, -2] -= mass * (w_all[iq] ** 2 - w_all[iq - 1] ** 2) * y0[:, 1]
                start(q, y0, w_all[iq], max_it)
        for pp in e[~plain]:
            finished(pp)

    alphas = 0.5 ** np.arange(_LINE_SEARCH)
    while True:
        act = ~done_chain
        if not act.any():
            break
        ini = np.nonzero(act & (state == _INIT))[0]
        lsr = np.nonzero(act & (state == _LS))[0]
        # A row whose last step needed backtracking, or whose full step was
        # just rejected, tries all its remaining step lengths at once on
        # residuals alone (the first that lowers the residual wins, the last
        # always, as in the damped Newton); the others try the full step.
        many = (ls[lsr] > 0) | bt[lsr]
        back, full = lsr[many], lsr[~many]
        ended = []
        nb = _LINE_SEARCH
        trial = np.minimum(ls[back][:, None] + np.arange(nb)[None, :], _LINE_SEARCH - 1)
        li, lk = np.nonzero(np.arange(nb)[None, :] < (_LINE_SEARCH - ls[back])[:, None])
        cand_back = y[back[li]] + alphas[trial[li, lk]][:, None] * step[back[li]]
        # Call 1, residuals only: solve starts (a start that already converges
        # never needs its Jacobian) and the backtracking trials.
        rows1 = np.concatenate([ini, back[li]])
        need = ini[:0]
        acc_b = back[:0]
        if rows1.size:
            r1, _ = fun(np.concatenate([y[ini], cand_back]), rows1, False)
            rs1 = np.abs(r1).max(axis=1) / scale[rows1]
            k0 = ini.size
            if k0:
                r[ini], res[ini] = r1[:k0], rs1[:k0]
                conv = rs1[:k0] <= tol
                ended.extend(ini[conv | (limit[ini] <= 0)].tolist())
                need = ini[~conv & (limit[ini] > 0)]
            if back.size:
                rb = rs1[k0:]
                okm = np.zeros((back.size, nb), dtype=bool)
                okm[li, lk] = (rb < res[back[li]]) | ~np.isfinite(res[back[li]]) | \
                    (trial[li, lk] == _LINE_SEARCH - 1)
                pick = np.argmax(okm, axis=1)
                at = np.full((back.size, nb), -1)
                at[li, lk] = np.arange(li.size)
                sel = at[np.arange(back.size), pick]
                bt[back] = (ls[back] + pick) > 0
                y[back], r[back], res[back] = cand_back[sel], r1[k0 + sel], rb[sel]
                its[back] += 1
                stop = (res[back] <= tol) | (its[back] >= limit[back]) | stalled(back)
                ended.extend(back[stop].tolist())
                acc_b = back[~stop]
        # Call 2, residuals and Jacobians: starts that need a step, accepted
        # backtracking points that go on, and full Newton steps.
        cand_full = y[full] + step[full]
        rows2 = np.concatenate([need, acc_b, full])
        if rows2.size:
            rc, Jc = fun(np.concatenate([y[need], y[acc_b], cand_full]), rows2, True)
            k0 = need.size + acc_b.size
            r[rows2[:k0]], J[rows2[:k0]] = rc[:k0], Jc[:k0]
            new_steps(rows2[:k0])
            if full.size:
                resc = np.abs(rc[k0:]).max(axis=1) / scale[full]
                ok = (resc < res[full]) | ~np.isfinite(res[full])
                acc = full[ok]
                y[acc], r[acc], J[acc], res[acc] = cand_full[ok], rc[k0:][ok], Jc[k0:][ok], resc[ok]
                its[acc] += 1
                bt[acc] = False
                stop = (res[acc] <= tol) | (its[acc] >= limit[acc]) | stalled(acc)
                ended.extend(acc[stop].tolist())
                new_steps(acc[~stop])
                ls[full[~ok]] = 1
        finish_all(np.array(ended, dtype=int))

    yy = out_y.reshape(nf * P, nu)
    z = np.zeros((nf * P, size))
    z[:, keep] = yy[:, :-2]
    exc = yy[:, -2:].copy()
    wv = np.repeat(w_all, P)
    return _summaries(model, settings, z, wv, np.full(nf * P, float(mass)), np.tile(F, nf),
                      np.hypot(exc[:, 0], exc[:, 1]), out_res.ravel(), out_it.ravel(),
                      excitation=exc)


# -- the frequency-by-frequency algorithm (reference) ------------------------------------

def sweep_reference(model: BumpModel, mass: float, static_load, amplitude, omega, *,
                    settings: HarmonicSettings = HarmonicSettings()) -> BatchSolution:
    """The frequency-by-frequency form of :func:`amplitude_frequency_sweep` (test reference).

    Every frequency is one :func:`solve_amplitude_batch` over all pairs,
    started from the previous frequency's results; failed cells inside the
    closed-form lift-off amplitude are retried in frequency sub-steps and
    then from the closed-form guess.  Same parameters and layout of the result.
    """
    F = np.asarray(static_load, dtype=float).ravel()
    A = np.asarray(amplitude, dtype=float).ravel()
    omega = np.asarray(omega, dtype=float).ravel()
    rows, y = [], None
    for i, w in enumerate(omega):
        sol = solve_amplitude_batch(model, mass, F, A, w, settings=settings, initial=y)
        if y is not None and not sol.converged.all():
            sol = _recover(model, mass, F, A, omega[i - 1], w, settings, sol, y)
        rows.append(sol)
        y = _unknowns_of(sol.coefficients, sol.excitation)
    fields = BatchSolution.__dataclass_fields__
    return BatchSolution(**{k: (np.concatenate([getattr(s, k) for s in rows])
                                if isinstance(getattr(rows[0], k), np.ndarray) else getattr(rows[0], k))
                            for k in fields})


def _recover(model, mass, F, A, w_prev, w, settings, sol, y_prev):
    bad = np.nonzero(~sol.converged & _recoverable(model, F, A))[0]
    if bad.size == 0:
        return sol
    yb = y_prev[bad]
    for t in SUBSTEPS:
        sub = solve_amplitude_batch(model, mass, F[bad], A[bad], w_prev + t * (w - w_prev),
                                    settings=settings, initial=yb)
        yb = np.where(sub.converged[:, None], _unknowns_of(sub.coefficients, sub.excitation), yb)
    sol = _better(sol, sub, bad)
    bad = np.nonzero(~sol.converged & _recoverable(model, F, A))[0]
    if bad.size:
        sol = _better(sol, solve_amplitude_batch(model, mass, F[bad], A[bad], w, settings=settings),
                      bad)
    return sol


def _better(a, b, idx):
    """``a`` with the points ``idx`` replaced by ``b``'s where ``b`` has the smaller residual."""
    ra = a.residual[idx]
    pick = (b.residual < ra) | (np.isfinite(b.residual) & ~np.isfinite(ra))
    kw = {}
    for f in BatchSolution.__dataclass_fields__:
        if not isinstance(getattr(a, f), np.ndarray):      # e.g. stuck_stiffness (one float)
            kw[f] = getattr(a, f)
            continue
        va = getattr(a, f).copy()
        va[idx[pick]] = getattr(b, f)[pick]
        kw[f] = va
    return BatchSolution(**kw)
