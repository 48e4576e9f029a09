"""Self-excited periodic solutions (limit cycles) of a structure on bumps, with Floquet stability.

The unforced system of :mod:`foilcoeffs.solvers.rotor_hb` with a
destabilising matrix ``K_d`` (e.g. cross-coupled stiffness, N/m) scaled by a
factor ``lam`` (dimensionless)::

    M q'' + (C + Omega G) q' + (K + lam K_d) q + sum_b d_b f_b(x_b) = 0

has periodic solutions whose fundamental frequency ``w`` is an unknown.  The
displacement harmonics ``Q`` (Swanson 2006, Eq. 6, one row per DOF) satisfy
``R = [L(w) + lam K_d (x) I] Q + G(Q) = 0``, with ``L`` from
:func:`~foilcoeffs.solvers.rotor_hb.linear_operator` and ``G`` the bump
harmonics of the core AFT with its exact Jacobian.  The bump force is rate
independent, so only ``L`` depends on ``w``: ``dR/dw = (dL/dw) Q`` is exact,
and ``dR/dlam = (K_d (x) I) Q`` (both in
:mod:`foilcoeffs.solvers.autonomous_residual`).

Two extra equations close the system.  The phase of an autonomous solution
is free, so the first-harmonic sine coefficient of a reference DOF is set to
zero.  ``Q = 0`` solves ``R = 0`` at any ``w``, so a solve with free
amplitude can collapse onto the static point; the amplitude branch
(:func:`amplitude_branch`) therefore fixes the reference DOF's first-harmonic
amplitude ``A`` (its cosine coefficient) and solves for ``lam``: ``lam(A)``
is the destabilising factor that sustains a cycle of amplitude ``A``, and
``w(A)`` its frequency.  Continuation in ``A`` uses a secant predictor.  The
cycles of the actual system (``lam = 1``) are where ``lam(A)`` crosses 1;
:func:`solve_limit_cycle` refines each with ``lam`` fixed and ``A``, ``w``
free, and flags a solution that has shrunk towards the static point.

Stability (:func:`cycle_stability`).  The Floquet multipliers come from
:func:`~foilcoeffs.solvers.floquet.floquet_multipliers` (monodromy of the
piecewise-linear AFT history, neutral stuck-node directions dropped).  An
autonomous cycle always has one multiplier equal to +1: a shift along the
orbit (the derivative ``q'(t)``) is again a solution.  It is removed (the
multiplier nearest +1, which must lie within :data:`PHASE_MULTIPLIER_MARGIN`
of it, else the cycle is flagged) and stability is judged on the rest with
:data:`~foilcoeffs.solvers.floquet.STABILITY_MARGIN`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from .floquet import STABILITY_MARGIN, floquet_multipliers
from .autonomous_residual import _check_system, _force_scale, _stiffness_scale, autonomous_residual
from .rotor_hb import RotorHBResult, _summaries, newton
from .rotor_system import RotorSystem
from .settings import HarmonicSettings

__all__ = ["AutonomousBranch", "LimitCycle", "amplitude_branch", "solve_limit_cycle",
           "cycle_stability", "PHASE_MULTIPLIER_MARGIN", "COLLAPSE_RATIO"]

#: The phase multiplier (exactly +1 in theory) must be this close to +1
#: (dimensionless).  The sampled history places the stick/slip switches to a
#: fraction of a sample, which moves multipliers by a few 1e-3 at 256 samples
#: (see :data:`~foilcoeffs.solvers.floquet.STABILITY_MARGIN`).
PHASE_MULTIPLIER_MARGIN = 2e-2

#: A fixed-``lam`` solve whose reference amplitude ends below this fraction of
#: its start is flagged as collapsed towards the static point (dimensionless).
COLLAPSE_RATIO = 0.2


# -- results ------------------------------------------------------------------------------

@dataclass(frozen=True)
class AutonomousBranch:
    """Periodic solutions along the amplitude of a reference DOF.

    Attributes
    ----------
    amplitude : ndarray, shape (P,)
        First-harmonic amplitude of the reference DOF (m), fixed per point.
    lam : ndarray, shape (P,)
        Factor on the destabilising matrix that sustains the cycle (dimensionless).
    omega : ndarray, shape (P,)
        Fundamental (whirl) frequency (rad/s).
    coefficients : ndarray, shape (P, n, 2 h + 1)
        Displacement harmonics (m).
    residual : ndarray, shape (P,)
        Normalised residual (dimensionless).
    converged : ndarray of bool, shape (P,)
    reference_dof : int
    harmonics : int
    lift_off : ndarray of bool, shape (P, nb)
        The bump loses contact somewhere in the period.
    stuck : ndarray of bool, shape (P, nb)
        The bump's friction node never slides.
    """

    amplitude: np.ndarray
    lam: np.ndarray
    omega: np.ndarray
    coefficients: np.ndarray
    residual: np.ndarray
    converged: np.ndarray
    reference_dof: int
    harmonics: int
    lift_off: np.ndarray = None
    stuck: np.ndarray = None

    def crossings(self, level: float = 1.0) -> list:
        """Indices ``i`` with converged points ``i, i+1`` and ``lam - level`` changing sign between them."""
        g = self.lam - level
        ok = self.converged
        return [i for i in range(len(g) - 1)
                if ok[i] and ok[i + 1] and np.sign(g[i]) != np.sign(g[i + 1])]


@dataclass(frozen=True)
class LimitCycle:
    """One self-excited periodic solution with its stability.

    Attributes
    ----------
    result : RotorHBResult
        The cycle as a one-point MHB result (``omega`` = whirl frequency in
        rad/s, ``speed``, amplitudes per DOF in m, lift-off and stuck flags,
        ``converged``).
    lam : float
        Factor on the destabilising matrix (dimensionless).
    multipliers : ndarray of complex
        Floquet multipliers without the phase multiplier (dimensionless).
    phase_multiplier : complex
        The removed multiplier nearest +1.
    stable : bool
        Every remaining multiplier has modulus <= 1 + STABILITY_MARGIN.
    flags : tuple of str
        Everything that makes the cycle doubtful: ``"not converged"``,
        ``"collapsed"`` (amplitude shrank towards the static point),
        ``"all stuck"`` (no bump slides), ``"lift-off"``, ``"no phase
        multiplier"``; empty when clean.
    message : str
    """

    result: RotorHBResult
    lam: float
    multipliers: np.ndarray
    phase_multiplier: complex
    stable: bool
    flags: tuple
    message: str

    @property
    def omega(self) -> float:
        """Whirl frequency (rad/s)."""
        return float(self.result.omega[0])

    @property
    def converged(self) -> bool:
        """Converged and not collapsed to the static point."""
        return "not converged" not in self.flags and "collapsed" not in self.flags

    @property
    def attracting(self) -> bool:
        """Converged, stable, in contact and with a phase multiplier: a cycle the motion settles on."""
        return self.stable and not self.flags


# -- solves -------------------------------------------------------------------------------

def _reference_phase(Q, ref, amplitude=None):
    """Rotate each point's harmonics so the reference DOF's first harmonic is a pure cosine.

    ``Q`` (P, n, m); a time shift rotates harmonic ``k`` by ``k`` times the
    angle.  With ``amplitude`` the result is also scaled to that cosine
    amplitude (m).
    """
    Q = np.array(Q, dtype=float)
    P, n, m = Q.shape
    phi = np.arctan2(Q[:, ref, 2], Q[:, ref, 1])          # x = a cos(t - phi)
    for k in range(1, (m - 1) // 2 + 1):
        c, s = Q[:, :, 2 * k - 1].copy(), Q[:, :, 2 * k].copy()
        ck, sk = np.cos(k * phi)[:, None], np.sin(k * phi)[:, None]
        Q[:, :, 2 * k - 1] = c * ck + s * sk
        Q[:, :, 2 * k] = -c * sk + s * ck
    if amplitude is not None:
        a = np.maximum(np.abs(Q[:, ref, 1]), 1e-300)
        Q *= (np.asarray(amplitude, dtype=float) / a)[:, None, None]
    return Q


def _newton_amplitude(system, kd, ref, A, Q0, w0, l0, speed, settings):
    """Newton at fixed reference amplitudes ``A`` (P,) with unknowns (Q, w, lam)."""
    P, n, m = Q0.shape
    N = n * m
    ic, is_ = ref * m + 1, ref * m + 2
    ks = _stiffness_scale(system)

    def fun(z, idx, jac):
        Q = z[:, :N].reshape(-1, n, m)
        r, JQ, dw, dl = autonomous_residual(system, kd, Q, z[:, N], z[:, N + 1], speed=speed,
                                            settings=settings, jacobian=jac)
        extra = np.stack([ks * (z[:, ic] - A[idx]), ks * z[:, is_]], axis=1)
        res = np.concatenate([r, extra], axis=1)
        if not jac:
            return res, None
        J = np.zeros((z.shape[0], N + 2, N + 2))
        J[:, :N, :N] = JQ
        J[:, :N, N] = dw
        J[:, :N, N + 1] = dl
        J[:, N, ic] = ks
        J[:, N + 1, is_] = ks
        return res, J

    z0 = np.concatenate([Q0.reshape(P, -1), np.asarray(w0, float).reshape(P, 1),
                         np.asarray(l0, float).reshape(P, 1)], axis=1)
    z, res, its = newton(fun, z0, np.full(P, _force_scale(system)), settings)
    return z[:, :N].reshape(P, n, m), z[:, N], z[:, N + 1], res


def amplitude_branch(system: RotorSystem, destabilising, amplitudes, initial, omega,
                     lam: float = 1.0, *, reference_dof=0, speed: float = 0.0,
                     settings: HarmonicSettings = HarmonicSettings()) -> AutonomousBranch:
    """Cycles at prescribed reference amplitudes, ``lam(A)`` and ``w(A)``, by continuation.

    Parameters
    ----------
    system : RotorSystem
        Structure *without* the destabilising part (``K`` its stiffness).
    destabilising : array_like, shape (n, n)
        ``K_d`` (N/m), e.g. the cross-coupled stiffness.
    amplitudes : array_like, shape (P,)
        First-harmonic amplitudes of the reference DOF (m), > 0, in
        continuation order (the first is solved from ``initial``, each next
        from a secant predictor through the two before).
    initial : array_like, shape (n, 2 h + 1) or (n,) complex
        Starting harmonics (m), or a complex mode shape ``phi`` (the motion
        ``Re(phi e^{i w t})``); rotated and scaled to the first amplitude.
    omega : float
        Starting frequency (rad/s), > 0.
    lam : float
        Starting factor on ``K_d`` (dimensionless).
    reference_dof : int or str
        DOF whose first harmonic fixes amplitude and phase.
    speed : float
        Rotor speed for the gyroscopic matrix (rad/s).
    settings : HarmonicSettings

    Returns
    -------
    AutonomousBranch
        Non-converged points are flagged; continuation carries on from the
        last converged ones.
    """
    kd, ref, s = _check_system(system, destabilising, reference_dof, speed)
    A = _v.array("amplitudes", amplitudes, low=0.0, low_open=True, unit="m")
    A = np.atleast_1d(A).ravel()
    if A.size == 0:
        raise ParameterError("amplitudes must hold at least one amplitude (m)")
    w0 = _v.scalar("omega", omega, low=0.0, low_open=True, unit="rad/s")
    l0 = _v.scalar("lam", lam)
    n, h = system.n_dofs, settings.harmonics
    m = 2 * h + 1
    Q0 = _initial_harmonics(initial, n, m)
    Q0 = _reference_phase(Q0[None], ref, A[:1])[0]
    out_Q = np.zeros((A.size, n, m))
    out_w, out_l, out_r = np.zeros(A.size), np.zeros(A.size), np.full(A.size, np.inf)
    hist = []                                    # (A, Q, w, lam) of converged points
    for i, a in enumerate(A):
        if not hist:
            Qg, wg, lg = Q0 * (a / A[0]), w0, l0
        elif len(hist) == 1:
            Qg, wg, lg = hist[-1][1] * (a / hist[-1][0]), hist[-1][2], hist[-1][3]
        else:
            (a1, Q1, w1, l1), (a2, Q2, w2, l2) = hist[-2], hist[-1]
            t = (a - a2) / (a2 - a1) if a2 != a1 else 0.0
            Qg, wg, lg = Q2 + t * (Q2 - Q1), w2 + t * (w2 - w1), l2 + t * (l2 - l1)
        Q, w, lm, res = _newton_amplitude(system, kd, ref, np.array([a]), Qg[None],
                                          [wg], [lg], s, settings)
        out_Q[i], out_w[i], out_l[i], out_r[i] = Q[0], w[0], lm[0], res[0]
        if res[0] <= settings.tolerance and w[0] > 0:
            hist.append((a, Q[0], w[0], lm[0]))
    conv = (out_r <= settings.tolerance) & (out_w > 0)
    hb = _summaries(system, out_Q, np.abs(out_w), np.full(A.size, s), out_r,
                    np.zeros(A.size, dtype=int), settings)
    return AutonomousBranch(A, out_l, out_w, out_Q, out_r, conv, ref, h, hb.lift_off, hb.stuck)


def _initial_harmonics(initial, n, m):
    a = np.asarray(initial)
    if np.iscomplexobj(a):
        if a.shape != (n,):
            raise ParameterError(f"initial mode shape has shape {a.shape}; expected ({n},)")
        if not np.isfinite(a).all():
            i = int(np.flatnonzero(~np.isfinite(a))[0])
            raise ParameterError(f"initial[{i}] = {complex(a[i])!r} m is not allowed; expected a "
                                 "finite complex mode shape (m)")
        Q = np.zeros((n, m))
        Q[:, 1], Q[:, 2] = a.real, -a.imag
        return Q
    a = _v.array("initial", a, unit="m")
    if a.shape != (n, m):
        raise ParameterError(f"initial has shape {a.shape}; expected ({n}, {m}) harmonics (m) "
                             f"or ({n},) complex mode shape")
    return a.copy()


def solve_limit_cycle(system: RotorSystem, destabilising, initial, omega, lam: float = 1.0, *,
                      reference_dof=0, speed: float = 0.0,
                      settings: HarmonicSettings = HarmonicSettings(),
                      stability: bool = True,
                      floquet_settings: HarmonicSettings | None = None) -> LimitCycle:
    """The cycle of the system ``K + lam K_d`` near a guess; amplitude and frequency free.

    Parameters
    ----------
    system : RotorSystem
        Structure without the destabilising part.
    destabilising : array_like, shape (n, n)
        ``K_d`` (N/m).
    initial : array_like, shape (n, 2 h + 1)
        Starting harmonics (m), e.g. interpolated on an :class:`AutonomousBranch`
        where ``lam(A)`` crosses ``lam``.
    omega : float
        Starting frequency (rad/s), > 0.
    lam : float
        Factor on ``K_d`` (dimensionless); 1 is the actual system.
    reference_dof : int or str
        DOF whose first-harmonic sine coefficient is held at zero (phase).
    speed : float
        Rotor speed for the gyroscopic matrix (rad/s).
    settings : HarmonicSettings
    stability : bool
        Compute the Floquet multipliers (:func:`cycle_stability`).
    floquet_settings : HarmonicSettings, optional
        Settings of the history the multipliers are built from (default
        ``settings``); more ``samples`` place the stick/slip switches more
        finely (the phase multiplier reaches +1 to ~1e-3 from about 2048).

    Returns
    -------
    LimitCycle
        Flagged ``"not converged"``, ``"collapsed"`` (reference amplitude
        below :data:`COLLAPSE_RATIO` of the start), ``"all stuck"`` (no node
        slides: a neutral linear oscillation of the stuck structure, one of a
        continuum, not a friction-limited cycle), ``"lift-off"`` or
        ``"no phase multiplier"`` where so.

    Examples
    --------
    A rigid rotor (15 kg) on two 4-bump rings (one pair of DOFs, eight
    bumps), cross coupling 1 MN/m per bearing, started from a circular whirl:

    >>> import numpy as np
    >>> from foilcoeffs import BumpModel, RotorBump, RotorSystem
    >>> mdl = BumpModel.swanson2006()
    >>> x0 = 2 * 100.0 / (mdl.loading_stiffness + mdl.unloading_stiffness)   # 100 N preload
    >>> bumps = [RotorBump((0, 1), a, mdl, x0) for a in np.tile(np.arange(4) * np.pi / 2, 2)]
    >>> system = RotorSystem(15.0 * np.eye(2), np.zeros((2, 2)), np.zeros((2, 2)), bumps)
    >>> kd = np.array([[0.0, 2e6], [-2e6, 0.0]])                # two bearings, N/m
    >>> guess = np.zeros((2, 9)); guess[0, 1] = guess[1, 2] = 4e-6
    >>> lc = solve_limit_cycle(system, kd, guess, 1240.0)
    >>> round(lc.omega), round(float(lc.result.amplitude[0, 0]) * 1e6, 2), lc.stable
    (1242, 4.03, True)
    """
    kd, ref, s = _check_system(system, destabilising, reference_dof, speed)
    w0 = _v.scalar("omega", omega, low=0.0, low_open=True, unit="rad/s")
    lm = _v.scalar("lam", lam)
    n, h = system.n_dofs, settings.harmonics
    m = 2 * h + 1
    Q0 = _reference_phase(_initial_harmonics(initial, n, m)[None], ref)[0]
    a0 = abs(Q0[ref, 1])
    if not a0 > 0.0:
        raise ParameterError(f"initial: the reference DOF {ref} has no first harmonic; "
                             "the guess must move it")
    N = n * m
    is_ = ref * m + 2
    ks = _stiffness_scale(system)

    def fun(z, idx, jac):
        Q = z[:, :N].reshape(-1, n, m)
        r, JQ, dw, _ = autonomous_residual(system, kd, Q, z[:, N], lm, speed=s,
                                           settings=settings, jacobian=jac)
        res = np.concatenate([r, ks * z[:, is_, None]], axis=1)
        if not jac:
            return res, None
        J = np.zeros((z.shape[0], N + 1, N + 1))
        J[:, :N, :N] = JQ
        J[:, :N, N] = dw
        J[:, N, is_] = ks
        return res, J

    z0 = np.concatenate([Q0.ravel(), [w0]])[None]
    z, res, its = newton(fun, z0, np.array([_force_scale(system)]), settings)
    Q, w = z[:, :N].reshape(1, n, m), z[:, N]
    if not w[0] > 0.0:
        res = np.array([np.inf])
    full = dataclasses.replace(system, stiffness=system.stiffness + lm * kd)
    hb = _summaries(full, Q, np.abs(w), np.array([s]), res, its, settings)
    flags = []
    if not hb.converged[0]:
        flags.append("not converged")
    if abs(Q[0, ref, 1]) < COLLAPSE_RATIO * a0:
        flags.append("collapsed")
    if hb.stuck[0].all() and "collapsed" not in flags:
        flags.append("all stuck")
    if hb.lift_off[0].any():
        flags.append("lift-off")
    mults, pm, stable = np.array([], dtype=complex), complex(np.nan), False
    if stability and hb.converged[0]:
        mults, pm, found, stable = cycle_stability(full, hb, floquet_settings or settings)
        if not found:
            flags.append("no phase multiplier")
    msg = (f"limit cycle at lam = {lm:g}: whirl {w[0]:.6g} rad/s, reference amplitude "
           f"{abs(Q[0, ref, 1]):.4g} m, " + ("stable" if stable else "unstable"))
    if flags:
        msg += "; flagged: " + ", ".join(flags)
    return LimitCycle(hb, lm, mults, pm, bool(stable), tuple(flags), msg)


def cycle_stability(system: RotorSystem, result: RotorHBResult,
                    settings: HarmonicSettings = HarmonicSettings()):
    """Floquet stability of one autonomous cycle, the phase multiplier removed.

    Parameters
    ----------
    system : RotorSystem
        The full system the cycle solves (destabilising part included).
    result : RotorHBResult
        One-point result, ``omega`` = the cycle's frequency (rad/s).
    settings : HarmonicSettings

    Returns
    -------
    multipliers : ndarray of complex
        The non-neutral multipliers without the phase one.
    phase_multiplier : complex
        The removed multiplier (nearest +1).
    found : bool
        ``|phase_multiplier - 1| <= PHASE_MULTIPLIER_MARGIN``.
    stable : bool
        Every remaining multiplier has modulus <= ``1 + STABILITY_MARGIN``.
    """
    fl = floquet_multipliers(system, result, settings)
    mu = np.asarray(fl.multipliers[0])
    i = int(np.argmin(np.abs(mu - 1.0)))
    pm = complex(mu[i])
    rest = np.delete(mu, i)
    found = abs(pm - 1.0) <= PHASE_MULTIPLIER_MARGIN
    stable = bool(rest.size == 0 or np.abs(rest).max() <= 1.0 + STABILITY_MARGIN)
    return rest, pm, bool(found), stable
