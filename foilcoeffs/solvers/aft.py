"""Alternating frequency/time (AFT) evaluation of the bump force and its exact Jacobian.

Swanson 2006, Eq. 5-9: synthesise ``samples`` points per period from the
harmonics (Eq. 6), run ``settle_cycles + 1`` periods through the exact force
law, and take the harmonics of the last period; the residual is Eq. 8 with
the inertia matrix of Eq. 9.  The coefficient layout and the sampling basis
are in :mod:`foilcoeffs.solvers.fourier`; see :mod:`foilcoeffs.solvers.harmonic`
for the Jacobian and the settling argument.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..errors import ParameterError
from ..model.forcelaw import BumpModel, play
from .fourier import _Basis, _basis, inertia_diagonal
from .settings import HarmonicSettings

__all__ = ["AFTResult", "aft", "residual"]


@dataclass(frozen=True)
class AFTResult:
    """Bump-force harmonics of a batch of displacement series.

    Attributes
    ----------
    G : ndarray, shape (B, m)
        Force harmonics ``[G0, Gc1, Gs1, ...]`` (N).
    J : ndarray or None, shape (B, m, m)
        ``dG/dX`` (N/m) when requested.
    x1, x2 : ndarray, shape (B, N)
        Tip and node displacement over the analysed period (m).
    force : ndarray, shape (B, N)
        Bump force over the analysed period (N).
    sliding : ndarray of bool, shape (B,)
        The node slides somewhere in the analysed period.
    """

    G: np.ndarray
    J: np.ndarray | None
    x1: np.ndarray
    x2: np.ndarray
    force: np.ndarray
    sliding: np.ndarray


def aft(model: BumpModel, coefficients, settings: HarmonicSettings = HarmonicSettings(),
        jacobian: bool = True) -> AFTResult:
    """Alternating frequency/time evaluation of the bump force (Swanson 2006, Eq. 5, 8).

    The settling periods are played without bookkeeping; the derivative
    bookkeeping covers the analysed period only (a node that slides in it
    is exactly periodic, so a sample stuck since before the period takes its
    source from the period's last move), and ``P (df/dx) E`` is assembled
    from the harmonics of ``df/dx`` up to order ``2 n`` (product-to-sum
    identities), which is exact.  :func:`_aft_reference` is the
    straightforward form and the test oracle.

    Parameters
    ----------
    model : BumpModel
    coefficients : array_like, shape (B, 2 n + 1)
        Displacement harmonics (m).
    settings : HarmonicSettings
        ``harmonics``, ``samples`` and ``settle_cycles`` are used.
    jacobian : bool
        Also return the exact ``dG/dX``.

    Returns
    -------
    AFTResult

    Raises
    ------
    ParameterError
        If ``coefficients`` is not ``(B, 2 n + 1)`` or not finite.
    """
    z = np.atleast_2d(np.asarray(coefficients, dtype=float))
    n, N, s = settings.harmonics, settings.samples, settings.settle_cycles
    if z.ndim != 2 or z.shape[1] != 2 * n + 1:
        raise ParameterError(
            f"coefficients must have shape (B, {2 * n + 1}) for {n} harmonics, got {z.shape}")
    if not np.isfinite(z).all():
        raise ParameterError(
            f"coefficients must be finite; row {int(np.nonzero(~np.isfinite(z).all(axis=1))[0][0])} "
            "is not")
    B = z.shape[0]
    if B == 1:
        return _aft_single(model, z, settings, jacobian)
    if B < _SMALL_BATCH:
        return _aft_reference(model, z, settings, jacobian)
    b = _basis(n, N)
    # Time-major (samples, batch) layout: each sample's clip reads contiguous rows.
    x = b.E @ z.T
    pos = x > 0.0
    xp = np.where(pos, x, 0.0)
    lo = model.loading_ratio * xp
    hi = model.unloading_ratio * xp
    # Settling periods: only their end state is needed.  One period's N
    # clips compose into a single clip, reduced pairwise in log2(N) steps.
    a, c = _compose_clips(lo, hi)
    state = np.zeros(B)
    for _ in range(s):
        np.maximum(state, a, out=state)
        np.minimum(state, c, out=state)
    x2 = np.empty((N, B))
    prev_row = state
    for j in range(N):
        row = x2[j]
        np.maximum(prev_row, lo[j], out=row)
        np.minimum(row, hi[j], out=row)
        prev_row = row
    moved = np.empty((N, B), dtype=bool)
    np.not_equal(x2[0], state, out=moved[0])
    np.not_equal(x2[1:], x2[:-1], out=moved[1:])
    sliding = moved.any(axis=0)
    f = model.k1 * (xp - x2)                 # zero where lifted off (x2 = 0 there)
    G = (b.P @ f).T
    J = _jacobian(model, b, z, x, x2, state, moved, pos, sliding, settings) if jacobian else None
    return AFTResult(G, J, x.T, x2.T, f.T, sliding)


def _compose_clips(lo, hi):
    """Bounds ``(a, c)`` of the clip equal to clipping onto ``[lo[0], hi[0]]``,
    then ``[lo[1], hi[1]]``, ... (rows of ``lo``, ``hi``; ``lo <= hi``).

    Clipping onto ``[a1, c1]`` then ``[a2, c2]`` is clipping onto
    ``[clip(a1, a2, c2), clip(c1, a2, c2)]``, a lattice identity, so the
    result is exactly that of the sequential clips (max and min only select).
    """
    a, c = lo, hi
    while a.shape[0] > 1:
        if a.shape[0] % 2:
            pad = np.full((1,) + a.shape[1:], np.inf)
            a = np.concatenate([a, -pad])
            c = np.concatenate([c, pad])
        a1, a2, c1, c2 = a[0::2], a[1::2], c[0::2], c[1::2]
        a = np.minimum(np.maximum(a1, a2), c2)
        c = np.minimum(np.maximum(c1, a2), c2)
    return a[0], c[0]


#: Batches below this size use :func:`_aft_reference`, whose monotone-run
#: play beats one vectorised clip per sample there.
_SMALL_BATCH = 16


def _aft_single(model: BumpModel, z, settings: HarmonicSettings, jacobian: bool):
    """:func:`aft` for one series (``z`` of shape (1, m)), by monotone runs.

    Inside a rising run of ``x1`` only the loading bound can bind, so
    ``x2 = max(s, c_L x1+)`` with ``s`` the state at the run's start; inside
    a falling run ``x2 = min(s, c_U x1+)``.  Only the run-start states are
    computed one after the other.  A series whose node never slides in the
    analysed period takes :func:`_aft_reference` (its derivative sources lie
    in a settling period).
    """
    b = _basis(settings.harmonics, settings.samples)
    N = settings.samples
    x = b.E @ z[0]
    pos = x > 0.0
    xp = np.where(pos, x, 0.0)
    cl, cu = model.loading_ratio, model.unloading_ratio
    L = cl * xp
    U = cu * xp
    up = np.empty(N, dtype=bool)
    up[0] = xp[0] >= xp[-1]
    np.greater_equal(xp[1:], xp[:-1], out=up[1:])
    change = np.empty(N, dtype=bool)
    change[0] = True
    np.not_equal(up[1:], up[:-1], out=change[1:])
    starts = np.flatnonzero(change)
    ends = np.r_[starts[1:] - 1, N - 1]
    run_up = up[starts].tolist()
    Le, Ue = L[ends].tolist(), U[ends].tolist()
    # Settling periods from x2 = 0: the first sample is reached from the
    # initial state, so it is a loading step whatever the direction of x1.
    s = float(L[0])
    first = True
    for _ in range(settings.settle_cycles):
        for r, u in enumerate(run_up):
            if first and r == 0 and not u:
                # the first run falls: after its first sample (s = L[0]) only
                # the unloading bound can bind
                s = min(s, Ue[r])
                continue
            s = max(s, Le[r]) if u else min(s, Ue[r])
        first = False
    s_end = s
    states = []
    for r, u in enumerate(run_up):
        states.append(s)
        s = max(s, Le[r]) if u else min(s, Ue[r])
    S = np.repeat(np.array(states), np.diff(np.r_[starts, N]))
    x2 = np.where(up, np.maximum(S, L), np.minimum(S, U))
    prev = np.empty(N)
    prev[0] = s_end
    prev[1:] = x2[:-1]
    moved = x2 != prev
    sliding = bool(moved.any())
    f = model.k1 * (xp - x2)
    G = (b.P @ f)[None]
    J = None
    if jacobian:
        k1 = model.k1
        if sliding:
            c_move = np.where(moved & pos, np.where(x2 > prev, cl, cu), 0.0)
            idx = np.where(moved, np.arange(N), -1)
            np.maximum.accumulate(idx, out=idx)
            src = np.where(idx < 0, idx[-1], idx)
            c_src = c_move[src]
            M = (k1 * (pos - c_move))[:, None] * b.E
            dep = pos & ~moved & (c_src != 0.0)
            M[dep] -= (k1 * c_src[dep])[:, None] * b.E[src[dep]]
        else:
            # Never slides: x2 was set by the last move of the first period
            # (none moves later), played from x2 = 0.
            S1 = np.array([0.0 if run_up[0] else float(L[0])] + states[1:])
            S1[1:] = _first_period_states(run_up, Le, Ue, float(L[0]))
            x21 = np.where(up, np.maximum(S1.repeat(np.diff(np.r_[starts, N])), L),
                           np.minimum(S1.repeat(np.diff(np.r_[starts, N])), U))
            prev1 = np.empty(N)
            prev1[0] = 0.0
            prev1[1:] = x21[:-1]
            mv = np.flatnonzero(x21 != prev1)
            M = (k1 * pos)[:, None] * b.E
            if mv.size:
                j = mv[-1]
                c = (cl if x21[j] > prev1[j] else cu) if pos[j] else 0.0
                if c != 0.0:
                    M -= (k1 * c) * pos[:, None] * b.E[j][None, :]
        J = (b.P @ M)[None]
    return AFTResult(G, J, x[None], x2[None], f[None], np.array([sliding]))


def _first_period_states(run_up, Le, Ue, l0):
    """States at the starts of runs 1, 2, ... of the first period, played from x2 = 0."""
    s = l0
    out = []
    for r, u in enumerate(run_up):
        if r:
            out.append(s)
        s = max(s, Le[r]) if u else min(s, Ue[r])
    return out


@lru_cache(maxsize=32)
def _product_map(harmonics: int, samples: int):
    """``Q`` (N, K) and ``T`` (K, m*m) with ``P diag(w) E = reshape((w Q) T)``.

    ``Q`` holds ``cos(k theta), k = 0..2n`` and ``sin(k theta), k = 1..2n``;
    a product of two basis functions of order <= n is a sum of those (exact).
    """
    b = _basis(harmonics, samples)
    th = b.theta
    k = np.arange(0, 2 * harmonics + 1)
    Q = np.hstack([np.cos(np.outer(th, k)), np.sin(np.outer(th, k[1:]))])
    norms = (Q * Q).sum(axis=0)
    T = (Q.T @ b.PE) / norms[:, None]
    T[np.abs(T) < 1e-12 * np.abs(T).max()] = 0.0
    Qt = np.ascontiguousarray(Q.T)
    for a in (Qt, T):
        a.setflags(write=False)
    return Qt, T


def _jacobian(model, b: _Basis, z, x, x2, state, moved, pos, sliding, settings):
    """``dG/dX`` from the analysed period (see :func:`aft`)."""
    N, B = x.shape
    m = b.E.shape[1]
    cl, cu = model.loading_ratio, model.unloading_ratio
    k1 = model.k1
    # d x2 / d x1 at each sample where the node moves: c_L up, c_U down, 0 lifted off.
    up = np.empty((N, B), dtype=bool)
    np.greater(x2[0], state, out=up[0])
    np.greater(x2[1:], x2[:-1], out=up[1:])
    c_move = np.where(up, cl, cu)
    c_move *= moved & pos
    Qt, T = _product_map((m - 1) // 2, N)
    w = np.subtract(pos, c_move)
    w *= k1
    J = ((Qt @ w).T @ T).reshape(B, m * m)
    # Samples stuck in contact depend on x1 at the move that set their x2:
    # one rank-one term per stretch of them.  A stretch starting at sample
    # j > 0 follows the move at j - 1 (any other predecessor leaves x2 = 0
    # and a zero slope); one starting at 0 follows the period's last move,
    # since a node that slides in the period is exactly periodic.
    r = pos & ~moved
    start = r.copy()
    start[1:] &= ~r[:-1]
    end = r.copy()
    end[:-1] &= ~r[1:]
    # Stretches column by column, in time order within a column (what a
    # lexsort by (column, sample) gives): flat indices of (B, N) copies.
    bs, js = np.divmod(np.flatnonzero(start.T.copy()), N)
    je = np.flatnonzero(end.T.copy()) % N
    src = js - 1
    slope = c_move[np.maximum(src, 0), bs]
    first = js == 0
    if first.any():
        fb = bs[first]
        last = N - 1 - np.argmax(moved[::-1, fb], axis=0)
        src[first] = last
        slope[first] = c_move[last, fb]
        # Never moved in the period: the source lies in a settling period.
        stuck = ~sliding[fb]
        if stuck.any():
            sb = fb[stuck]
            st = play(model, np.tile(x[:, sb], (settings.settle_cycles + 1, 1)),
                      np.zeros(sb.size), sources=True, time_axis=0, tail=N)
            sel = np.nonzero(first)[0][stuck]
            src[sel] = np.maximum(st.source[0], 0) % N
            slope[sel] = st.slope[0]
    keep = slope != 0.0
    if keep.any():
        js, bs, je, src, slope = js[keep], bs[keep], je[keep], src[keep], slope[keep]
        seg = b.CP[je + 1] - b.CP[js]
        row = b.E[src]
        # Sum of the rank-one terms of each column as one small product per
        # column: stretches padded to the column's largest count.
        ub, first_i, counts = np.unique(bs, return_index=True, return_counts=True)
        k = np.arange(bs.size) - np.repeat(first_i, counts)
        K = int(counts.max())
        Aseg = np.zeros((ub.size, K, m))
        Rrow = np.zeros((ub.size, K, m))
        col = np.repeat(np.arange(ub.size), counts)
        Aseg[col, k] = (-k1 * slope)[:, None] * seg
        Rrow[col, k] = row
        J = J.reshape(B, m, m)
        J[ub] += np.matmul(Aseg.transpose(0, 2, 1), Rrow)
        return J
    return J.reshape(B, m, m)


def _aft_reference(model: BumpModel, coefficients, settings: HarmonicSettings = HarmonicSettings(),
                   jacobian: bool = True) -> AFTResult:
    """The straightforward form of :func:`aft` (kept as its test oracle).

    Plays the whole ``settle_cycles + 1`` periods with full derivative
    bookkeeping and assembles ``P (df/dx) E`` sample by sample.

    Parameters
    ----------
    model : BumpModel
    coefficients : array_like, shape (B, 2 n + 1)
        Displacement harmonics (m).
    settings : HarmonicSettings
        ``harmonics``, ``samples`` and ``settle_cycles`` are used.
    jacobian : bool
        Also return the exact ``dG/dX``.

    Returns
    -------
    AFTResult

    Raises
    ------
    ParameterError
        If ``coefficients`` is not ``(B, 2 n + 1)`` or not finite.
    """
    z = np.atleast_2d(np.asarray(coefficients, dtype=float))
    n, N, s = settings.harmonics, settings.samples, settings.settle_cycles
    if z.ndim != 2 or z.shape[1] != 2 * n + 1:
        raise ParameterError(
            f"coefficients must have shape (B, {2 * n + 1}) for {n} harmonics, got {z.shape}")
    if not np.isfinite(z).all():
        raise ParameterError(
            f"coefficients must be finite; row {int(np.nonzero(~np.isfinite(z).all(axis=1))[0][0])} "
            "is not")
    b = _basis(n, N)
    B = z.shape[0]
    # Time-major (samples, batch) layout: the per-sample clip then reads
    # contiguous rows and no transposes are needed.
    x = b.E @ z.T
    hist = np.tile(x, (s + 1, 1))
    st = play(model, hist, np.zeros(B), sources=jacobian, time_axis=0, tail=N)
    x2 = st.x2[s * N:]
    pos = x > 0.0
    f = model.k1 * np.where(pos, x - x2, 0.0)
    G = (b.P @ f).T
    sliding = np.any(x2 != st.x2[s * N - 1:-1], axis=0)
    J = _jacobian_reference(model, b, st, pos, s * N) if jacobian else None
    return AFTResult(G, J, x.T, x2.T, f.T, sliding)


def _jacobian_reference(model, b: _Basis, st, pos, offset):
    N, B = pos.shape
    m = b.E.shape[1]
    src = st.source          # last period only (play's ``tail``)
    slope = st.slope
    slide = src == (offset + np.arange(N))[:, None]
    k1 = model.k1
    w = k1 * pos * (1.0 - np.where(slide, slope, 0.0))
    J = np.ascontiguousarray((b.PE.T @ w).T).reshape(B, m, m)
    # Stuck samples depend on the sample where sliding last ended: one
    # rank-one term per stretch of samples that share that source.
    dep = ~slide & (src >= 0) & (slope != 0.0) & pos
    if dep.any():
        key = np.where(dep, src, -1)
        start = dep.copy()
        start[1:] &= key[1:] != key[:-1]
        end = dep.copy()
        end[:-1] &= key[:-1] != key[1:]
        bs, js = np.nonzero(start.T)
        _, je = np.nonzero(end.T)
        seg = b.CP[je + 1] - b.CP[js]
        coef = -k1 * slope[js, bs]
        row = b.E[src[js, bs] % N]
        np.add.at(J, bs, coef[:, None, None] * seg[:, :, None] * row[:, None, :])
    return J


def _fd_jacobian(model, z, settings, base_G):
    h = 1e-7 * np.maximum(np.abs(z).max(axis=1, keepdims=True), 1e-12)
    B, m = z.shape
    J = np.empty((B, m, m))
    for i in range(m):
        zp = z.copy()
        zp[:, i] += h[:, 0]
        J[:, :, i] = (aft(model, zp, settings, jacobian=False).G - base_G) / h
    return J


def residual(model: BumpModel, mass, static_load, dynamic_load, omega, coefficients,
             settings: HarmonicSettings = HarmonicSettings()):
    """Frequency-domain residual ``R = Z X + G - F`` of Swanson 2006, Eq. 8 (N).

    Parameters
    ----------
    model : BumpModel
    mass : array_like
        Mass (kg).
    static_load : array_like
        Static force ``F0`` (N).
    dynamic_load : array_like
        Cosine force amplitude ``F1`` (N).
    omega : array_like
        Excitation frequency (rad/s).
    coefficients : array_like, shape (B, 2 n + 1)
        Displacement harmonics (m).
    settings : HarmonicSettings

    Returns
    -------
    ndarray, shape (B, 2 n + 1)
        Residual force harmonics (N).
    """
    z = np.atleast_2d(np.asarray(coefficients, dtype=float))
    r = inertia_diagonal(mass, omega, settings.harmonics) * z + aft(model, z, settings, False).G
    r[:, 0] -= static_load
    r[:, 1] -= dynamic_load
    return r
