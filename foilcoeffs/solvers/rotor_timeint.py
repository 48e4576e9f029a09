"""Time integration of a structure on nonlinear bumps: the reference for rotor MHB.

Integrates ``M q'' + (C + Omega G) q' + K q + sum_b d_b f_b = F(t)`` (see
:mod:`foilcoeffs.solvers.rotor_hb`) with every bump's friction node
advanced by the exact, rate-independent update of Swanson 2006, Eq. 3
(:meth:`foilcoeffs.model.forcelaw.BumpModel.step`), vectorised over bumps
and over operating points.  Velocity Verlet, with the velocity-dependent
linear forces treated by the trapezoidal rule (second order, unconditionally
stable for the damping).  Each point runs ``periods`` forcing periods of
``steps_per_period`` steps; the response is measured over the last period
and compared with the one before to say whether it has settled.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from ..errors import ConvergenceWarning, ParameterError
from .rotor_hb import _check_points
from .rotor_system import Excitation, RotorSystem

__all__ = ["RotorTimeResult", "integrate_rotor", "initial_state", "SETTLE_RTOL", "DRIFT_RTOL",
           "max_stable_step"]

#: A point counts as settled when its amplitudes over the last two periods
#: differ by less than this fraction (dimensionless).
SETTLE_RTOL = 1e-4

#: ... and its displacement at the end of the last period is back where the period
#: began to this fraction of the largest amplitude (dimensionless): a journal that
#: has lifted off and drifts away at constant speed shows the same "amplitude" (the
#: drift per period) every period, but its motion does not close.  A transient small
#: enough to pass SETTLE_RTOL leaves a closure error orders of magnitude below this.
DRIFT_RTOL = 1e-2


@dataclass(frozen=True)
class RotorTimeResult:
    """Steady responses by time integration.

    Attributes
    ----------
    omega, speed : ndarray, shape (P,)
        Forcing frequency and rotor speed (rad/s).
    amplitude : ndarray, shape (P, n)
        Half the peak-to-peak displacement of each DOF over the last period (m).
    previous_amplitude : ndarray, shape (P, n)
        The same over the period before (m).
    settled : ndarray of bool, shape (P,)
        The two agree to :data:`SETTLE_RTOL` (of the largest amplitude), and the
        motion closes over the last period to :data:`DRIFT_RTOL` (see ``drift``).
    lift_off : ndarray of bool, shape (P, nb)
        The bump lost contact during the last period.
    last_period : ndarray, shape (P, steps_per_period + 1, n)
        Displacement over the last period (m), from ``t = (periods - 1) T``.
    state : tuple of ndarray
        ``(q, v, nodes)`` at the end, to continue a run.
    drift : ndarray, shape (P,)
        Largest ``|q(end) - q(start)|`` of the last period over the DOFs (m):
        zero for a periodic response; a lifted-off journal drifting away shows
        it here (and is not ``settled``).
    """

    omega: np.ndarray
    speed: np.ndarray
    amplitude: np.ndarray
    previous_amplitude: np.ndarray
    settled: np.ndarray
    lift_off: np.ndarray
    last_period: np.ndarray
    state: tuple
    drift: np.ndarray | None = None


def integrate_rotor(system: RotorSystem, excitation: Excitation, omega, *, speed=None,
                    periods: int = 200, steps_per_period: int = 256, initial=None
                    ) -> RotorTimeResult:
    """Integrate many operating points at once and measure the settled response.

    Parameters
    ----------
    system : RotorSystem
    excitation : Excitation
        Static, harmonic (at ``omega``) and unbalance (at ``speed = omega``) forces.
    omega : array_like, shape (P,)
        Forcing frequency (rad/s), > 0.
    speed : array_like, shape (P,), optional
        Rotor speed (rad/s); default ``omega``.
    periods : int
        Forcing periods integrated, >= 2.
    steps_per_period : int
        Time steps per period, >= 16, and enough for the step to stay below the
        explicit stability limit :func:`max_stable_step` at every ``omega``
        (else :class:`~foilcoeffs.errors.ParameterError` names the minimum).
    initial : tuple, optional
        ``(q, v, nodes)`` as in :attr:`RotorTimeResult.state`, e.g. from a
        neighbouring point; default: at rest at the static point's guess
        (``q = 0``), nodes loaded from zero to the preload.

    Returns
    -------
    RotorTimeResult
        Points that did not settle (diverged, drifting, or still in their
        transient) are flagged ``settled=False`` and named in a
        :class:`~foilcoeffs.errors.ConvergenceWarning`.
    """
    w, s = _check_points(system, excitation, omega, speed)
    npd = _v.integer("periods", periods, low=2)
    ns = _v.integer("steps_per_period", steps_per_period, low=16)
    P, n = w.size, system.n_dofs
    _check_step(system, w, ns)
    F = excitation.harmonics(n, 1, s)            # (P, n, 3)
    minv = np.linalg.inv(system.mass)
    cd = system.damping[None] + (0.0 if system.gyroscopic is None else
                                 s[:, None, None] * system.gyroscopic[None])
    dt = 2.0 * np.pi / (w * ns)
    h = 0.5 * dt
    minv_cd = minv[None] @ cd
    lhs = np.linalg.inv(np.eye(n)[None] + h[:, None, None] * minv_cd)
    groups = system._groups
    if initial is None:
        q = np.zeros((P, n))
        v = np.zeros((P, n))
        nodes = [np.broadcast_to(mdl.loading_ratio * x0, (P, x0.size)).copy()
                 for mdl, _, _, x0 in groups]
    else:
        try:
            q, v, nodes = (np.array(initial[0], dtype=float), np.array(initial[1], dtype=float),
                           [np.array(a, dtype=float) for a in initial[2]])
            q, v = np.broadcast_to(q, (P, n)).copy(), np.broadcast_to(v, (P, n)).copy()
        except (TypeError, ValueError, IndexError):
            raise ParameterError("initial must be (q, v, nodes) as returned in RotorTimeResult.state") \
                from None
        if not (np.isfinite(q).all() and np.isfinite(v).all()
                and all(np.isfinite(a).all() for a in nodes)):
            raise ParameterError("initial = (q, v, nodes) holds NaN or inf; expected finite "
                                 "displacements (m), velocities (m/s) and node positions (m)")
    nb = len(system.bumps)

    def force(q, t, nodes):
        p = F[:, :, 0] + F[:, :, 1] * np.cos(w * t)[:, None] + F[:, :, 2] * np.sin(w * t)[:, None]
        p = p - q @ system.stiffness.T
        new = []
        tip = np.empty((P, nb))
        for (mdl, idx, D, x0), x2 in zip(groups, nodes):
            x = x0 + q @ D.T
            f, x2n = mdl.step(x, x2)
            p -= f @ D
            new.append(x2n)
            tip[:, idx] = x
        return p, new, tip

    p, nodes, _ = force(q, np.zeros(P), nodes)
    acc = np.einsum("ij,pj->pi", minv, p) - np.einsum("pij,pj->pi", minv_cd, v)
    total = npd * ns
    rec = np.empty((2 * ns + 1, P, n))
    tipmin = np.full((P, nb), np.inf)
    k0 = total - 2 * ns
    if k0 == 0:
        rec[0] = q
    for k in range(1, total + 1):
        q = q + dt[:, None] * v + (0.5 * dt * dt)[:, None] * acc
        tk = k * dt
        p_new, nodes, tip = force(q, tk, nodes)
        rhs = v + h[:, None] * np.einsum("ij,pj->pi", minv, p + p_new) \
            - h[:, None] * np.einsum("pij,pj->pi", minv_cd, v)
        v = np.einsum("pij,pj->pi", lhs, rhs)
        acc = np.einsum("ij,pj->pi", minv, p_new) - np.einsum("pij,pj->pi", minv_cd, v)
        p = p_new
        if k >= k0:
            rec[k - k0] = q
            if k >= total - ns:
                tipmin = np.minimum(tipmin, tip)
    last = rec[ns:]
    prev = rec[:ns + 1]
    amp = 0.5 * (last.max(axis=0) - last.min(axis=0))
    amp_prev = 0.5 * (prev.max(axis=0) - prev.min(axis=0))
    ref = np.maximum(amp.max(axis=1, keepdims=True), 1e-300)
    drift = np.abs(last[-1] - last[0]).max(axis=1)
    settled = ((np.abs(amp - amp_prev) / ref).max(axis=1) <= SETTLE_RTOL) \
        & (drift <= DRIFT_RTOL * ref[:, 0])
    if not settled.all():
        i = int(np.flatnonzero(~settled)[0])
        with np.errstate(invalid="ignore"):
            change = float((np.abs(amp[i] - amp_prev[i]) / ref[i]).max())
        why = ("the response is not finite" if not np.isfinite(amp[i]).all() else
               f"amplitude change {change:.3g} over the last period (allowed {SETTLE_RTOL:g}), "
               f"drift {float(drift[i]):.3g} m (allowed {DRIFT_RTOL:g} x {float(ref[i, 0]):.3g} m)")
        warnings.warn(ConvergenceWarning(
            f"integrate_rotor: {int((~settled).sum())} of {P} points did not settle in {npd} periods "
            f"(first at omega = {float(w[i])!r} rad/s: {why}"
            + ("; a bump lifted off" if (tipmin[i] <= 0.0).any() else "")
            + "); they are flagged settled=False"), stacklevel=2)
    return RotorTimeResult(w, s, amp, amp_prev, settled, tipmin <= 0.0,
                           np.transpose(last, (1, 0, 2)), (q, v, nodes), drift)


def max_stable_step(system: RotorSystem) -> float:
    """Largest time step (s) of :func:`integrate_rotor` that cannot blow up numerically.

    The displacement update is explicit (central difference / Verlet, with the
    damping implicit), stable only for ``dt * w_max < 2`` whatever the damping,
    where ``w_max`` (rad/s) is the highest natural frequency of the stiffest
    state the bumps can be in: every bump stuck, tangent stiffness ``k1``
    (Swanson 2006, Eq. 3), added to the linear stiffness.
    """
    D = system.directions
    k1 = np.array([b.model.k1 for b in system.bumps])
    kt = system.stiffness + (D.T * k1) @ D
    lam = np.linalg.eigvals(np.linalg.solve(system.mass, kt))
    w_max = float(np.sqrt(np.abs(lam).max()))
    return np.inf if w_max == 0.0 else 2.0 / w_max


def _check_step(system, w, ns):
    """Refuse a step beyond the explicit stability limit: the run would grow spuriously, to
    NaN, or (where the growth makes the bumps slide) to a finite amplitude many times too large."""
    dt_max = max_stable_step(system)
    dt = 2.0 * np.pi / (w * ns)
    bad = np.flatnonzero(~(dt < dt_max))
    if bad.size:
        i = bad[np.argmin(w[bad])]
        need = int(np.ceil(2.0 * np.pi / (float(w[i]) * dt_max) * (1.0 + 1e-12))) + 1
        raise ParameterError(
            f"steps_per_period = {ns} is not allowed at omega = {float(w[i])!r} rad/s: the time step "
            f"{float(dt[i]):.3g} s is beyond the explicit stability limit {dt_max:.3g} s "
            f"(2 / w_max, w_max = {2.0 / dt_max:.6g} rad/s with every bump stuck at k1), so the "
            f"response would grow numerically (to NaN, or to a wrong finite amplitude once the bumps "
            f"slide); expected steps_per_period >= {need} at this omega")


def initial_state(system: RotorSystem, result, settings=None):
    """State ``(q, v, nodes)`` at ``t = 0`` on MHB solutions, to start :func:`integrate_rotor`.

    Displacement and velocity from the harmonics; each bump's node from the
    core force law run over the solution's period (its value at ``t = 0``).

    Parameters
    ----------
    system : RotorSystem
    result : RotorHBResult
    settings : HarmonicSettings, optional
        ``samples`` and ``settle_cycles`` of the node history (default settings).
    """
    from .aft import aft
    from .settings import HarmonicSettings
    st = settings or HarmonicSettings(harmonics=result.harmonics)
    if st.harmonics != result.harmonics:
        raise ParameterError(f"settings.harmonics = {st.harmonics} is not allowed for a result solved "
                             f"with {result.harmonics} harmonics; expected the result's harmonics")
    Q = result.coefficients
    P, n, m = Q.shape
    k = np.arange(1, result.harmonics + 1)
    q = Q[:, :, 0] + Q[:, :, 1::2].sum(axis=2)
    v = result.omega[:, None] * (k * Q[:, :, 2::2]).sum(axis=2)
    nodes = []
    for mdl, idx, D, x0 in system._groups:
        X = np.einsum("bi,pij->pbj", D, Q)
        X[:, :, 0] += x0
        out = aft(mdl, X.reshape(-1, m), st, jacobian=False)
        nodes.append(out.x2[:, 0].reshape(P, idx.size))
    return q, v, nodes
