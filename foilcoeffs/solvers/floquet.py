"""Floquet stability of rotor MHB solutions from the piecewise-linear AFT history.

Along a periodic solution every bump is, at each AFT sample, in one of
three states, read off the exact force law
(:func:`foilcoeffs.model.forcelaw.play`): lifted off (``x <= 0``: no force,
node reset to 0), sliding (node on the loading or unloading bound,
``x2 = c x`` with ``c = c_L`` or ``c_U``) or stuck (node frozen).  A small
perturbation of the state ``(dq, dq', dx2)`` then obeys a linear system that
is constant between samples::

    M dq'' + (C + Omega G) dq' + K dq + sum_b d_b df_b = 0,
    df_b = k1 (d_b . dq - dx2_b)  stuck,    k1 (1 - c) d_b . dq  sliding,    0  lifted,

with ``dx2_b`` frozen while stuck and reset at the end of a sample to
``c d_b . dq`` (sliding) or 0 (lifted).  The force is continuous across a
change of state (only its slope changes), so no saltation term enters at
first order.  The monodromy matrix is the product over one period of
``R_j exp(A_j h)``; its eigenvalues are the Floquet multipliers.

A bump that never slides nor lifts off keeps its node perturbation forever:
that direction is neutral (a continuum of node states gives periodic
solutions differing only in the static offset) and its multiplier is
exactly 1.  Those node states are dropped; the multipliers reported are
those of the remaining block.  The solution is flagged stable when every
remaining multiplier has modulus below ``1 + STABILITY_MARGIN``.

Switch instants where the force slope jumps with a frozen node behind it
(stuck to sliding, touch-down and lift-off) are placed between samples by
interpolation; the rest of the history is taken sample by sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from ..errors import ParameterError
from ..model.forcelaw import play
from .fourier import _basis
from .rotor_hb import _distinct
from .settings import HarmonicSettings

__all__ = ["FloquetResult", "floquet_multipliers", "STABILITY_MARGIN"]

#: Resolution of the multipliers' modulus (dimensionless).  The sampled
#: history places the switches between stick, slip and lift-off to within a
#: fraction of a sample; near a vertical tangent of the response curve, where
#: a real multiplier is close to +1, that moves it by a few 1e-3 (at 256
#: samples, 8 harmonics).  Multipliers within this margin of the unit circle
#: are reported as ``marginal`` and counted stable; an undamped, fully stuck
#: (linear) response, with multipliers on the circle to rounding, is marginal.
STABILITY_MARGIN = 1e-2


@dataclass(frozen=True)
class FloquetResult:
    """Floquet multipliers of a batch of periodic solutions.

    Attributes
    ----------
    multipliers : list of ndarray
        Per point, the non-neutral Floquet multipliers (complex, dimensionless).
    max_modulus : ndarray, shape (P,)
        Largest multiplier modulus per point (dimensionless).
    stable : ndarray of bool, shape (P,)
        ``max_modulus <= 1 + STABILITY_MARGIN``.
    marginal : ndarray of bool, shape (P,)
        ``|max_modulus - 1| <= STABILITY_MARGIN``: the verdict is within the
        resolution; on an arclength curve a fold decides it (see
        :func:`foilcoeffs.solvers.rotor_continuation.rotor_arclength`).
    leading : ndarray, shape (P,)
        The multiplier of largest modulus (complex): a real one above +1
        marks a fold (saddle-node) instability, a real one below -1 a
        period doubling, a complex pair a torus (Neimark-Sacker) bifurcation.
    """

    multipliers: list
    max_modulus: np.ndarray
    stable: np.ndarray
    leading: np.ndarray
    marginal: np.ndarray = None


def _bump_states(system, Q, settings):
    """Per point and sample: effective stiffness, stuck flag, reset slope and switch time of every bump.

    Returns ``keff`` (P, N, nb) (N/m), ``stuck`` (P, N, nb) bool, ``reset``
    (P, N, nb) with the reset slope (``c`` sliding, 0 lifted, NaN stuck),
    ``tau`` (P, N, nb): the fraction of the step into sample ``j`` at which
    the bump switches from its state at ``j - 1`` (0 where it does not switch
    inside the step), and ``moving`` (P, nb) (the bump slides or lifts off
    somewhere).

    Switch times matter to first order only where the force slope jumps with
    a frozen node behind it: stuck to sliding (``c x`` reaches the node) and
    contact to lift-off or back (``x`` crosses 0); they are placed by linear
    interpolation between samples.  The end of a slide (an extreme of ``x``)
    needs none: there the stuck force ``k1 (dx - c dx(t*))`` equals the
    sliding one to first order in the time offset.
    """
    P = Q.shape[0]
    nb = len(system.bumps)
    N, s = settings.samples, settings.settle_cycles
    b = _basis(settings.harmonics, N)
    keff = np.empty((P, N, nb))
    stuck = np.empty((P, N, nb), dtype=bool)
    reset = np.empty((P, N, nb))
    tau = np.zeros((P, N, nb))
    for mdl, idx, D, x0 in system._groups:
        first, inverse, _ = _distinct(D, x0)        # bumps with the same tip motion: once
        X = np.einsum("bi,pij->pbj", D[first], Q)
        X[:, :, 0] += x0[first]
        x = b.E @ X.reshape(-1, X.shape[-1]).T                 # (N, B)
        st = play(mdl, np.tile(x, (s + 1, 1)), np.zeros(x.shape[1]), sources=True,
                  time_axis=0, tail=N)
        x2 = st.x2[s * N:]
        pos = x > 0.0
        slide = (st.source == (s * N + np.arange(N))[:, None]) & pos
        c = np.where(slide, st.slope, 0.0)
        k = np.where(~pos, 0.0, np.where(slide, mdl.k1 * (1.0 - c), mdl.k1))
        stk = pos & ~slide
        rs = np.where(~pos, 0.0, np.where(slide, c, np.nan))
        xp, x2p = np.roll(x, 1, axis=0), np.roll(x2, 1, axis=0)
        posp, stkp = np.roll(pos, 1, axis=0), np.roll(stk, 1, axis=0)
        dx = x - xp
        safe = np.where(dx != 0.0, dx, 1.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            t_slide = (x2p / np.where(c > 0.0, c, 1.0) - xp) / safe
        t_cross = -xp / safe
        tt = np.where(stkp & slide, t_slide, np.where(posp != pos, t_cross, 0.0))
        tt = np.clip(np.nan_to_num(tt), 0.0, 1.0)
        for arr, val in ((keff, k), (stuck, stk), (reset, rs), (tau, tt)):
            arr[:, :, idx] = val.reshape(N, P, first.size)[:, :, inverse].transpose(1, 0, 2)
    moving = ~stuck.all(axis=1)
    return keff, stuck, reset, tau, moving


def _state_matrices(system, minv, cd, k, stk, k1):
    """First-order matrices (1/s) for stacks of per-bump stiffness and stuck flags."""
    n, nb = system.n_dofs, len(system.bumps)
    D = system.directions
    d = 2 * n + nb
    A = np.zeros((k.shape[0], d, d))
    A[:, :n, n:2 * n] = np.eye(n)
    A[:, n:2 * n, :n] = -minv @ (system.stiffness[None] + np.einsum("bi,ub,bj->uij", D, k, D))
    A[:, n:2 * n, n:2 * n] = -minv @ cd
    # A stuck node pushes back through its spring: + M^-1 d_b k1 dx2_b.
    A[:, n:2 * n, 2 * n:] = np.einsum("ij,bj,ub->uib", minv, D, stk * k1)
    return A


def _reset_matrices(system, r):
    """Node resets for stacks of reset slopes ``r`` (NaN: keep the node)."""
    n, nb = system.n_dofs, len(system.bumps)
    D = system.directions
    d = 2 * n + nb
    R = np.zeros((r.shape[0], d, d))
    R[:, :2 * n, :2 * n] = np.eye(2 * n)
    keep = np.isnan(r)
    for bi in range(nb):
        R[keep[:, bi], 2 * n + bi, 2 * n + bi] = 1.0
        sl = ~keep[:, bi]
        R[sl, 2 * n + bi, :n] = r[sl, bi, None] * D[bi]
    return R


#: Scaled Taylor exponential of :func:`_expm_stack`: the matrices are scaled by
#: ``2^-s`` to a 1-norm of at most ``_EXPM_THETA``, where the degree-13 remainder
#: ``theta^14 / 14!`` is 7e-16, then squared back ``s`` times.
_EXPM_THETA = 0.5
_EXPM_DEGREE = 13


def _expm_stack(A):
    """Matrix exponentials of a stack ``A`` (U, d, d), batched (scaling and squaring).

    ``scipy.linalg.expm`` takes a stack too but runs its Pade selection per
    matrix in Python; here every step is one batched product.  The matrices
    are the sample-length flows ``A_j h`` of the piecewise-linear history:
    a few thousand small ones per sweep.
    """
    U, d, _ = A.shape
    if U == 0:
        return A.copy()
    norm = np.abs(A).sum(axis=1).max(axis=1)
    sq = np.ceil(np.log2(np.maximum(norm, 1e-300) / _EXPM_THETA)).clip(0).astype(int)
    B = A * (0.5 ** sq)[:, None, None]
    eye = np.eye(d)
    E = eye + B / _EXPM_DEGREE
    for k in range(_EXPM_DEGREE - 1, 0, -1):
        E = eye + (B @ E) / k
    for step in range(int(sq.max())):
        sel = sq > step
        E[sel] = E[sel] @ E[sel]
    return E


def _check_pair(system, result, settings):
    """The solutions must belong to the system and have the harmonics of ``settings``."""
    Q = getattr(result, "coefficients", None)
    if Q is None or np.ndim(Q) != 3:
        raise ParameterError(f"result must be a RotorHBResult (coefficients of shape (P, n, 2 h + 1)), "
                             f"got {type(result).__name__}")
    if Q.shape[1] != system.n_dofs:
        raise ParameterError(f"result has {Q.shape[1]} DOFs; the system has {system.n_dofs}")
    h = (Q.shape[2] - 1) // 2
    if h != settings.harmonics:
        raise ParameterError(f"settings.harmonics = {settings.harmonics} is not allowed for a result "
                             f"solved with {h} harmonics; expected the result's harmonics, e.g. "
                             f"HarmonicSettings(harmonics={h})")


def floquet_multipliers(system, result, settings: HarmonicSettings = HarmonicSettings()
                        ) -> FloquetResult:
    """Floquet multipliers of MHB solutions (monodromy of the piecewise-linear history).

    Batched over points: the matrix exponentials of every point's distinct
    states and of the sub-intervals of the samples with a switch inside are
    taken in one stacked call, and the period products advance all points
    together.  :func:`_floquet_reference` is the point-by-point form.

    Parameters
    ----------
    system : RotorSystem
    result : RotorHBResult
        Solutions (``coefficients``, ``omega``, ``speed``) at the harmonics of
        ``settings``.
    settings : HarmonicSettings
        ``samples`` and ``settle_cycles`` set the AFT history used.

    Returns
    -------
    FloquetResult
    """
    _check_pair(system, result, settings)
    Q = result.coefficients
    P, n, _ = Q.shape
    nb = len(system.bumps)
    keff, stuck, reset, tau, moving = _bump_states(system, Q, settings)
    k1 = np.array([bb.model.k1 for bb in system.bumps])
    minv = np.linalg.inv(system.mass)
    N = settings.samples
    d = 2 * n + nb
    h = 2.0 * np.pi / (np.asarray(result.omega, dtype=float) * N)
    cd = np.broadcast_to(system.damping, (P, n, n)) + (
        0.0 if system.gyroscopic is None else
        np.asarray(result.speed, dtype=float)[:, None, None] * system.gyroscopic[None])
    # Distinct states per point (the point index is part of the key: h and cd differ).
    code = np.concatenate([np.broadcast_to(np.arange(P, dtype=float)[:, None, None], (P, N, 1)),
                           keff, stuck, np.nan_to_num(reset, nan=-1.0)], axis=2).reshape(P * N, -1)
    code = np.ascontiguousarray(code) + 0.0          # -0.0 -> 0.0 for the byte key
    key = code.view(np.dtype((np.void, code.itemsize * code.shape[1]))).ravel()
    _, first, inv = np.unique(key, return_index=True, return_inverse=True)
    uniq = code[first]
    up = uniq[:, 0].astype(int)
    ru = uniq[:, 1 + 2 * nb:]
    T = _reset_matrices(system, np.where(ru < 0, np.nan, ru)) @ _expm_stack(
        _state_matrices(system, minv, cd[up], uniq[:, 1:1 + nb],
                        uniq[:, 1 + nb:1 + 2 * nb].astype(bool), k1) * h[up, None, None])
    which = np.asarray(inv).ravel().reshape(P, N)        # step matrix of each sample
    # Samples with a switch inside: sub-intervals in order of the switch times, all such
    # samples at once.  Sub-interval i has the first i switching bumps in their new state;
    # samples with fewer switches than the most are padded with empty intervals (t = 1).
    sw_p, sw_j = np.nonzero((tau > 0.0).any(axis=2))
    if sw_p.size:
        tp = tau[sw_p, sw_j]                                   # (G, nb)
        on = tp > 0.0
        c = on.sum(axis=1)
        cmax = int(c.max())
        k_prev, k_new = keff[sw_p, sw_j - 1], keff[sw_p, sw_j]
        s_prev, s_new = stuck[sw_p, sw_j - 1], stuck[sw_p, sw_j]
        r_prev = reset[sw_p, sw_j - 1]
        order = np.argsort(np.where(on, tp, np.inf), axis=1)[:, :cmax]     # (G, cmax)
        G = sw_p.size
        rows = np.arange(G)
        real = np.arange(cmax)[None, :] < c[:, None]
        t_sw = np.where(real, tp[rows[:, None], order], 1.0)
        dt = np.diff(np.concatenate([np.zeros((G, 1)), t_sw, np.ones((G, 1))], axis=1), axis=1)
        ksub = np.repeat(np.where(on, k_prev, k_new)[:, None], cmax + 1, axis=1)
        ssub = np.repeat(np.where(on, s_prev, s_new)[:, None], cmax + 1, axis=1)
        mid = np.full((G, max(cmax, 1), nb), np.nan)
        for i in range(1, cmax + 1):
            g = np.flatnonzero(c >= i)
            bb = order[g, i - 1]
            ksub[g, i:, bb] = k_new[g, bb][:, None]
            ssub[g, i:, bb] = s_new[g, bb][:, None]
            mid[g, i - 1, bb] = r_prev[g, bb]
        pts = np.repeat(sw_p, cmax + 1)
        E = _expm_stack(_state_matrices(system, minv, cd[pts], ksub.reshape(-1, nb),
                                        ssub.reshape(-1, nb), k1)
                        * (dt.ravel() * h[pts])[:, None, None]).reshape(G, cmax + 1, d, d)
        Rm = _reset_matrices(system, mid.reshape(-1, nb)).reshape(G, -1, d, d)
        M_ = E[:, 0]
        for i in range(1, cmax + 1):
            M_ = E[:, i] @ (Rm[:, i - 1] @ M_)
        Tsw = _reset_matrices(system, reset[sw_p, sw_j]) @ M_
        which[sw_p, sw_j] = T.shape[0] + rows
        T = np.concatenate([T, Tsw])
    phi = np.broadcast_to(np.eye(d), (P, d, d)).copy()
    for j in range(N):
        phi = T[which[:, j]] @ phi
    mults, maxmod, lead = [], np.empty(P), np.empty(P, dtype=complex)
    for p in range(P):
        live = np.r_[np.ones(2 * n, dtype=bool), moving[p]]
        mu = np.linalg.eigvals(phi[p][np.ix_(live, live)])
        mults.append(mu)
        i = int(np.argmax(np.abs(mu)))
        maxmod[p] = np.abs(mu[i])
        lead[p] = mu[i]
    return FloquetResult(mults, maxmod, maxmod <= 1.0 + STABILITY_MARGIN, lead,
                         np.abs(maxmod - 1.0) <= STABILITY_MARGIN)


def _floquet_reference(system, result, settings: HarmonicSettings = HarmonicSettings()
                       ) -> FloquetResult:
    """Point-by-point form of :func:`floquet_multipliers` (kept as its test oracle).

    Parameters
    ----------
    system : RotorSystem
    result : RotorHBResult
        Solutions (``coefficients``, ``omega``, ``speed``) at the harmonics of
        ``settings``.
    settings : HarmonicSettings
        ``samples`` and ``settle_cycles`` set the AFT history used.

    Returns
    -------
    FloquetResult
    """
    _check_pair(system, result, settings)
    Q = result.coefficients
    P, n, _ = Q.shape
    nb = len(system.bumps)
    keff, stuck, reset, tau, moving = _bump_states(system, Q, settings)
    k1 = np.array([bb.model.k1 for bb in system.bumps])
    minv = np.linalg.inv(system.mass)
    N = settings.samples
    d = 2 * n + nb
    mults, maxmod, lead = [], np.empty(P), np.empty(P, dtype=complex)
    for p in range(P):
        h = 2.0 * np.pi / (result.omega[p] * N)
        cd = system.damping + (0.0 if system.gyroscopic is None else
                               result.speed[p] * system.gyroscopic)
        kp, sp, rp, tp = keff[p], stuck[p], reset[p], tau[p]
        code = np.concatenate([kp, sp, np.nan_to_num(rp, nan=-1.0)], axis=1)
        uniq, inv = np.unique(code, axis=0, return_inverse=True)
        inv = np.asarray(inv).ravel()
        T = _reset_matrices(system, np.where(uniq[:, 2 * nb:] < 0, np.nan, uniq[:, 2 * nb:])) @ expm(
            _state_matrices(system, minv, cd, uniq[:, :nb], uniq[:, nb:2 * nb].astype(bool), k1) * h)
        steps = [T[inv[j]] for j in range(N)]
        # Steps with a switch inside: sub-intervals in order of the switch times.
        for j in np.flatnonzero((tp > 0.0).any(axis=1)):
            jp = j - 1
            order = np.argsort(tp[j])
            order = order[tp[j, order] > 0.0]
            k_now, s_now = kp[jp].copy(), sp[jp].copy()
            nsw = ~(tp[j] > 0.0)                 # bumps already in their new state
            k_now[nsw], s_now[nsw] = kp[j, nsw], sp[j, nsw]
            ks, ss, dts, mids = [], [], [], []
            t0 = 0.0
            for b_ in order:
                ks.append(k_now.copy())
                ss.append(s_now.copy())
                dts.append(tp[j, b_] - t0)
                r_mid = np.full(nb, np.nan)
                r_mid[b_] = rp[jp, b_]
                mids.append(r_mid)
                t0 = tp[j, b_]
                k_now[b_], s_now[b_] = kp[j, b_], sp[j, b_]
            ks.append(k_now)
            ss.append(s_now)
            dts.append(1.0 - t0)
            E = expm(_state_matrices(system, minv, cd, np.array(ks), np.array(ss), k1)
                     * (np.array(dts) * h)[:, None, None])
            Rm = _reset_matrices(system, np.array(mids))
            M_ = E[0]
            for i in range(len(mids)):
                M_ = E[i + 1] @ (Rm[i] @ M_)
            steps[j] = _reset_matrices(system, rp[j][None])[0] @ M_
        phi = np.eye(d)
        for Tj in steps:
            phi = Tj @ phi
        live = np.r_[np.ones(2 * n, dtype=bool), moving[p]]
        mu = np.linalg.eigvals(phi[np.ix_(live, live)])
        mults.append(mu)
        i = int(np.argmax(np.abs(mu)))
        maxmod[p] = np.abs(mu[i])
        lead[p] = mu[i]
    return FloquetResult(mults, maxmod, maxmod <= 1.0 + STABILITY_MARGIN, lead,
                         np.abs(maxmod - 1.0) <= STABILITY_MARGIN)
