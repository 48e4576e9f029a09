"""Multi-harmonic balance of a linear structure on nonlinear Swanson bumps.

The structure has ``n`` DOFs ``q`` with mass ``M``, damping ``C``, stiffness
``K`` and an optional gyroscopic matrix ``G`` multiplied by the rotor speed
``Omega``; bump ``b`` (Swanson 2006, Fig. 4) pushes along the unit vector
``d_b`` of its DOF pair (or single DOF) and sees the tip displacement
``x_b = x0_b + d_b . q`` (``x0_b`` its geometric preload)::

    M q'' + (C + Omega G) q' + K q + sum_b d_b f_b(x_b) = F(t)

``F`` is a static force, a harmonic force at the response frequency ``w``
and an unbalance ``m e Omega^2 (cos(Omega t + phi), sin(Omega t + phi))`` on
an (x, y) DOF pair (forward, so it needs ``w = Omega``).

The response is sought as ``n`` series of Swanson 2006, Eq. 6 (same
coefficient layout as :mod:`foilcoeffs.solvers.aft`, one row per DOF).  The
bump force harmonics come from the core AFT
(:func:`foilcoeffs.solvers.aft.aft`), batched over every bump of every
point that shares a :class:`~foilcoeffs.model.forcelaw.BumpModel`; its exact
Jacobian ``dG_b/dX_b`` is chained through the projections,
``dR/dQ = L + sum_b (d_b d_b^T) (x) J_b``, with ``L`` the linear harmonic
operator (block ``K - (k w)^2 M`` on the cosine and sine of harmonic ``k``
and ``+-k w (C + Omega G)`` between them, the multi-DOF form of Eq. 9).
Each bump loses contact where ``x_b <= 0``: the core force law then gives
zero force and resets its friction node, so lift-off needs no special case;
it is reported per point.

:func:`solve_rotor` solves many frequencies at once by a damped Newton
iteration batched over points; every point carries its convergence flag
and residual.  Stability is in :mod:`foilcoeffs.solvers.floquet`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from .aft import aft
from .fourier import _basis, half_range
from .rotor_system import Excitation, RotorSystem
from .settings import HarmonicSettings

__all__ = ["RotorHBResult", "solve_rotor", "linear_operator", "linear_guess", "newton"]

#: Backtracking halvings of the Newton step allowed per iteration.
_LINE_SEARCH = 8

#: Loss factor of the equivalent damping of the starting guess (dimensionless):
#: a typical sliding-loop value for Swanson's bump, so the first Newton step
#: near resonance starts from a finite amplitude.
_GUESS_LOSS_FACTOR = 0.15


# -- the harmonic operator --------------------------------------------------------------

def linear_operator(system: RotorSystem, omega, speed, harmonics: int) -> np.ndarray:
    """Linear part of the residual, ``L`` (N/m), shape (P, n m, n m).

    Row/column ``i m + j`` is DOF ``i``, coefficient ``j`` of the layout
    ``[X0, Xc1, Xs1, ...]``.  For harmonic ``k``: ``A = K - (k w)^2 M``,
    ``B = k w (C + Omega G)``; cosine rows ``A c + B s``, sine rows ``A s - B c``.

    Parameters
    ----------
    system : RotorSystem
    omega : array_like, shape (P,)
        Response fundamental frequency (rad/s).
    speed : array_like, shape (P,)
        Rotor speed multiplying the gyroscopic matrix (rad/s).
    harmonics : int
    """
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    s = np.broadcast_to(np.asarray(speed, dtype=float), w.shape)
    n, m = system.n_dofs, 2 * harmonics + 1
    cd = system.damping[None] + (0.0 if system.gyroscopic is None else
                                 s[:, None, None] * system.gyroscopic[None])
    L = np.zeros((w.size, n, m, n, m))
    L[:, :, 0, :, 0] = system.stiffness
    for k in range(1, harmonics + 1):
        a = system.stiffness[None] - ((k * w) ** 2)[:, None, None] * system.mass[None]
        b = (k * w)[:, None, None] * cd
        c, si = 2 * k - 1, 2 * k
        L[:, :, c, :, c] = a
        L[:, :, si, :, si] = a
        L[:, :, c, :, si] = b
        L[:, :, si, :, c] = -b
    return L.reshape(w.size, n * m, n * m)


def _distinct(D, x0):
    """Bumps of one group that see the same tip motion (cached per group).

    See :func:`_distinct_sets`.
    """
    return _distinct_sets(D.tobytes(), x0.tobytes(), D.shape)


@lru_cache(maxsize=64)
def _distinct_sets(d_bytes, x0_bytes, shape):
    """Bumps of one group that see the same tip motion: ``(first, inverse, count)``.

    Bumps with the same direction and preload (two identical rings on one
    journal, say) have identical tip histories, hence identical forces and
    Jacobians; each such set is evaluated once.  ``first`` indexes one bump
    per set, ``inverse`` maps every bump to its set, ``count`` is the set size.
    """
    D = np.frombuffer(d_bytes).reshape(shape)
    x0 = np.frombuffer(x0_bytes)
    key = np.concatenate([D, x0[:, None]], axis=1)
    _, first, inverse, count = np.unique(key, axis=0, return_index=True, return_inverse=True,
                                         return_counts=True)
    out = (first, np.asarray(inverse).ravel(), count)
    for a in out:
        a.setflags(write=False)
    return out


def _bump_forces(system, Q, settings, jacobian):
    """Bump-force harmonics on the DOFs and their Jacobian, batched over points and bumps.

    Returns ``F`` (P, n, m) (N), ``J`` (P, n m, n m) (N/m) or None, and per
    bump (P, nb) the tip histories' AFT outputs needed by the summaries.
    Bumps that see the same tip motion are evaluated once (:func:`_distinct`).
    """
    P, n, m = Q.shape
    F = np.zeros((P, n, m))
    J = np.zeros((P, n, m, n, m)) if jacobian else None
    nb = len(system.bumps)
    x1 = np.empty((P, nb, settings.samples))
    sliding = np.empty((P, nb), dtype=bool)
    for mdl, idx, D, x0 in system._groups:
        first, inverse, count = _distinct(D, x0)
        Du = D[first]
        X = np.einsum("bi,pij->pbj", Du, Q)
        X[:, :, 0] += x0[first]
        out = aft(mdl, X.reshape(-1, m), settings, jacobian=jacobian)
        G = out.G.reshape(P, first.size, m)
        F += np.einsum("bi,pbj->pij", Du * count[:, None], G)
        if jacobian:
            # sum_b d_b d_b^T (x) J_b as one batched product with the (nb, n n) outer
            # products of the directions (an einsum would re-plan its path per call).
            DD = (count[:, None, None] * Du[:, :, None] * Du[:, None, :]).reshape(first.size, n * n)
            Jb = out.J.reshape(P, first.size, m * m).transpose(0, 2, 1)
            J += (Jb @ DD).reshape(P, m, m, n, n).transpose(0, 3, 1, 4, 2)
        x1[:, idx] = out.x1.reshape(P, first.size, -1)[:, inverse]
        sliding[:, idx] = out.sliding.reshape(P, first.size)[:, inverse]
    return F, (None if J is None else J.reshape(P, n * m, n * m)), x1, sliding


# -- results ------------------------------------------------------------------------------

@dataclass(frozen=True)
class RotorHBResult:
    """Periodic responses of a :class:`RotorSystem` at many points.

    Attributes
    ----------
    omega : ndarray, shape (P,)
        Response fundamental frequency (rad/s).
    speed : ndarray, shape (P,)
        Rotor speed (rad/s).
    coefficients : ndarray, shape (P, n, 2 h + 1)
        Displacement harmonics per DOF (m), layout ``[X0, Xc1, Xs1, ...]``.
    amplitude : ndarray, shape (P, n)
        Half the peak-to-peak displacement of each DOF (m).
    bump_amplitude : ndarray, shape (P, nb)
        Half the peak-to-peak tip displacement of each bump (m).
    bump_min_deflection : ndarray, shape (P, nb)
        Smallest tip deflection over the period (m); <= 0 is lift-off.
    lift_off : ndarray of bool, shape (P, nb)
        The bump loses contact somewhere in the period.
    stuck : ndarray of bool, shape (P, nb)
        The bump's friction node never slides.
    residual : ndarray, shape (P,)
        Infinity norm of the residual over the force scale (dimensionless).
    converged : ndarray of bool, shape (P,)
    iterations : ndarray of int, shape (P,)
    harmonics : int
    dof_names : tuple of str
    """

    omega: np.ndarray
    speed: np.ndarray
    coefficients: np.ndarray
    amplitude: np.ndarray
    bump_amplitude: np.ndarray
    bump_min_deflection: np.ndarray
    lift_off: np.ndarray
    stuck: np.ndarray
    residual: np.ndarray
    converged: np.ndarray
    iterations: np.ndarray
    harmonics: int
    dof_names: tuple

    def __len__(self):
        return self.omega.size

    @property
    def history_dependent(self) -> np.ndarray:
        """Points where some bumps slide and others never do, shape (P,).

        A bump that never slides keeps whatever node state its history left
        it (a neutral Floquet direction): periodic responses then form a
        family whose offset, and through the sliding bumps whose amplitude,
        depend on how the operating point was reached.  The MHB takes the
        member whose nodes were loaded from zero in the first AFT period;
        time integration from another history can settle elsewhere (e.g. a
        rigid rotor with gravity at 450 rad/s: 6 % in the vertical amplitude).
        Where every bump is stuck the response is linear and unique in
        amplitude; where every bump slides it is unique.
        """
        return self.stuck.any(axis=1) & ~self.stuck.all(axis=1)

    def dof_amplitude(self, dof) -> np.ndarray:
        """Amplitude (m) of one DOF, by name or index, shape (P,)."""
        i = self.dof_names.index(dof) if isinstance(dof, str) else int(dof)
        return self.amplitude[:, i]

    def take(self, index) -> "RotorHBResult":
        """The points ``index`` (int array or boolean mask) as a new result."""
        kw = {k: (getattr(self, k)[index] if isinstance(getattr(self, k), np.ndarray) else
                  getattr(self, k)) for k in self.__dataclass_fields__}
        return RotorHBResult(**kw)

    def to_dataframe(self):
        """One row per point: ``omega, speed, amp_<dof>`` (m), flags, residual."""
        import pandas as pd
        d = {"omega": self.omega, "speed": self.speed}
        for i, nm in enumerate(self.dof_names):
            d[f"amp_{nm}"] = self.amplitude[:, i]
        d.update({"any_lift_off": self.lift_off.any(axis=1), "n_lifted": self.lift_off.sum(axis=1),
                  "all_stuck": self.stuck.all(axis=1), "history_dependent": self.history_dependent,
                  "residual": self.residual,
                  "converged": self.converged, "iterations": self.iterations})
        return pd.DataFrame(d)


def _summaries(system, Q, w, s, res, its, settings):
    P, n, m = Q.shape
    _, _, x1, sliding = _bump_forces(system, Q, settings, jacobian=False)
    amp = half_range(Q.reshape(-1, m), settings.samples).reshape(P, n)
    D = system.directions
    X = np.einsum("bi,pij->pbj", D, Q)
    X[:, :, 0] += system.preloads
    hr = half_range(X.reshape(-1, m), settings.samples).reshape(P, -1)
    b = _basis(settings.harmonics, 4 * settings.samples)
    xf = X.reshape(-1, m) @ b.E.T
    xmin = np.minimum(xf.min(axis=1), x1.reshape(-1, x1.shape[-1]).min(axis=1)).reshape(P, -1)
    return RotorHBResult(w, s, Q, amp, hr, xmin, xmin <= 0.0, ~sliding, res,
                         res <= settings.tolerance, its, settings.harmonics, system.dof_names)


# -- solver -------------------------------------------------------------------------------

def _solve(J, r):
    try:
        return np.linalg.solve(J, r[..., None])[..., 0]
    except np.linalg.LinAlgError:
        out = np.empty_like(r)
        for i in range(r.shape[0]):
            out[i] = np.linalg.lstsq(J[i], r[i], rcond=None)[0]
        return out


def linear_guess(system: RotorSystem, excitation: Excitation, omega, speed, harmonics: int,
                 stiffness: str = "mean") -> np.ndarray:
    """Starting coefficients from a linearised bump (m), shape (P, n, 2 h + 1).

    Each bump in contact at the static point is replaced by a spring
    (``"mean"``: ``(k_L + k_U) / 2`` with a loss factor
    :data:`_GUESS_LOSS_FACTOR`; ``"stuck"``: ``k1``, no damping); the static
    offset uses the loading slope ``k_L`` and drops bumps it lifts off.
    """
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    s = np.broadcast_to(np.asarray(speed, dtype=float), w.shape)
    n, m = system.n_dofs, 2 * harmonics + 1
    D = system.directions
    x0 = system.preloads
    F = excitation.harmonics(n, harmonics, s)
    # static offset, contact decided iteratively
    kl = np.array([b.model.loading_stiffness for b in system.bumps])
    contact = np.ones(len(system.bumps), dtype=bool)
    q0 = np.zeros((w.size, n))
    for _ in range(len(system.bumps) + 1):
        ks = system.stiffness + (D[contact].T * kl[contact]) @ D[contact]
        rhs = F[:, :, 0] - (kl * x0 * contact) @ D
        try:
            q0 = np.linalg.solve(ks, rhs.T).T
        except np.linalg.LinAlgError:
            q0 = np.linalg.lstsq(ks, rhs.T, rcond=None)[0].T
        new = (x0 + q0 @ D.T).max(axis=0) > 0.0
        if np.array_equal(new, contact):
            break
        contact = new
    if stiffness == "stuck":
        kb = np.array([b.model.k1 for b in system.bumps])
        eta = 0.0
    else:
        kb = np.array([0.5 * (b.model.loading_stiffness + b.model.unloading_stiffness)
                       for b in system.bumps])
        eta = _GUESS_LOSS_FACTOR
    kb = kb * contact
    kadd = (D.T * kb) @ D
    Q = np.zeros((w.size, n, m))
    Q[:, :, 0] = q0
    cd = system.damping[None] + (0.0 if system.gyroscopic is None else
                                 s[:, None, None] * system.gyroscopic[None])
    z = (system.stiffness + (1 + 1j * eta) * kadd)[None] - (w**2)[:, None, None] * system.mass[None] \
        + 1j * w[:, None, None] * cd
    fc = F[:, :, 1] - 1j * F[:, :, 2]
    x = np.linalg.solve(z, fc[..., None])[..., 0]
    Q[:, :, 1] = x.real
    Q[:, :, 2] = -x.imag
    return Q


def _check_points(system, excitation, omega, speed):
    w = _v.array("omega", omega, low=0.0, low_open=True, unit="rad/s")
    w = np.atleast_1d(w).ravel()
    if w.size == 0:
        raise ParameterError("omega must hold at least one frequency (rad/s)")
    if speed is None:
        s = w.copy()
    else:
        s = np.broadcast_to(_v.array("speed", speed, unit="rad/s"), w.shape).astype(float).copy()
        if excitation.unbalance and not np.allclose(s, w, rtol=1e-12, atol=0.0):
            raise ParameterError("unbalance forces whirl at the rotor speed: speed must equal omega "
                                 "(pass speed=None for a synchronous sweep)")
    return w, s


def solve_rotor(system: RotorSystem, excitation: Excitation, omega, *, speed=None,
                settings: HarmonicSettings = HarmonicSettings(), initial=None,
                _raw: bool = False) -> RotorHBResult:
    """Periodic responses at many frequencies at once (multi-DOF MHB).

    Parameters
    ----------
    system : RotorSystem
    excitation : Excitation
    omega : array_like, shape (P,)
        Response fundamental frequencies (rad/s), > 0.
    speed : array_like, shape (P,), optional
        Rotor speed (rad/s) multiplying the gyroscopic matrix; default
        ``omega`` (synchronous, as for unbalance).
    settings : HarmonicSettings
        ``harmonics``, ``samples``, ``settle_cycles``, ``tolerance``,
        ``max_iterations``, ``jacobian`` (``"fd"``: finite differences, the
        test oracle).
    initial : array_like, shape (P, n, 2 h + 1), optional
        Starting coefficients (m); default :func:`linear_guess`.  Points that
        fail are retried from the other linear guess.

    Returns
    -------
    RotorHBResult
        Non-converged points are flagged, never dropped.
    """
    w, s = _check_points(system, excitation, omega, speed)
    n, h = system.n_dofs, settings.harmonics
    m = 2 * h + 1
    L = linear_operator(system, w, s, h)
    F = excitation.harmonics(n, h, s).reshape(w.size, n * m)
    kmax = max(b.model.k1 * b.preload_m for b in system.bumps)
    scale = np.maximum(excitation.scale(n, h, s), max(kmax, 1e-12))
    if initial is None:
        y0 = linear_guess(system, excitation, w, s, h).reshape(w.size, -1)
    else:
        y0 = _v.array("initial", initial, unit="m")
        try:
            y0 = np.array(np.broadcast_to(y0, (w.size, n, m))).reshape(w.size, -1)
        except ValueError:
            raise ParameterError(f"initial has shape {y0.shape}; expected ({w.size}, {n}, {m})") from None

    def fun(y, idx, jac):
        Q = y.reshape(-1, n, m)
        fnl, Jn, _, _ = _bump_forces(system, Q, settings, jac and settings.jacobian == "analytic")
        r = np.einsum("pij,pj->pi", L[idx], y) + fnl.reshape(y.shape) - F[idx]
        if not jac:
            return r, None
        if Jn is None:
            Jn = _fd(system, Q, settings, fnl)
        return r, L[idx] + Jn

    y, res, its = newton(fun, y0, scale, settings)
    for guess in ("stuck", "mean_swapped"):
        bad = np.flatnonzero(~(res <= settings.tolerance))
        if bad.size == 0:
            break
        g = linear_guess(system, excitation, w[bad], s[bad], h,
                         "stuck" if guess == "stuck" else "mean")
        if guess == "mean_swapped":
            g[:, :, [1, 2]] = g[:, :, [2, 1]]
        yb, rb, ib = newton(lambda yy, i, jac: fun(yy, bad[i], jac), g.reshape(bad.size, -1),
                            scale[bad], settings)
        better = (rb < res[bad]) | (np.isfinite(rb) & ~np.isfinite(res[bad]))
        y[bad[better]], res[bad[better]] = yb[better], rb[better]
        its[bad] += ib
    if _raw:        # (coefficients, residual, iterations) for sweeps that summarise once
        return y.reshape(-1, n, m), res, its, w, s
    return _summaries(system, y.reshape(-1, n, m), w, s, res, its, settings)


def _fd(system, Q, settings, base):
    P, n, m = Q.shape
    h = 1e-7 * np.maximum(np.abs(Q).max(axis=(1, 2)), 1e-12)
    J = np.empty((P, n * m, n * m))
    for c in range(n * m):
        Qp = Q.reshape(P, -1).copy()
        Qp[:, c] += h
        fp = _bump_forces(system, Qp.reshape(P, n, m), settings, False)[0]
        J[:, :, c] = (fp - base).reshape(P, -1) / h[:, None]
    return J


def newton(fun, y0, scale, settings: HarmonicSettings):
    """Damped Newton on independent systems ``fun(y, idx, jac) -> (r, J or None)``, batched.

    Backtracking halves the step (up to 8 times) until the residual's
    infinity norm drops; candidates are evaluated without the Jacobian, which
    is evaluated once at each accepted point that needs another step (a
    point that converges costs no Jacobian there).  Returns ``(y, normalised
    residual, iterations)``; points whose every candidate is non-finite stop
    and stay flagged.
    """
    y = np.array(y0, dtype=float)
    P = y.shape[0]
    its = np.zeros(P, dtype=int)
    # Residual and Jacobian at the start in one evaluation (starts are rarely converged).
    r, J = fun(y, np.arange(P), True)
    res = np.abs(r).max(axis=1) / scale
    active = ~(res <= settings.tolerance)
    for _ in range(settings.max_iterations):
        a = np.flatnonzero(active)
        if a.size == 0:
            break
        its[a] += 1
        step = _solve(J[a], -r[a])
        bad = ~np.isfinite(step).all(axis=1)
        step[bad] = 0.0
        alpha = np.ones(a.size)
        todo = np.arange(a.size)
        for ls in range(_LINE_SEARCH + 1):
            cand = y[a[todo]] + alpha[todo, None] * step[todo]
            rc, _ = fun(cand, a[todo], False)
            resc = np.abs(rc).max(axis=1) / scale[a[todo]]
            ok = (resc < res[a[todo]]) | ~np.isfinite(res[a[todo]]) | (ls == _LINE_SEARCH)
            ok &= np.isfinite(resc)
            sel = todo[ok]
            y[a[sel]], r[a[sel]], res[a[sel]] = cand[ok], rc[ok], resc[ok]
            todo = todo[~ok]
            if todo.size == 0:
                break
            alpha[todo] *= 0.5
        active[a] = ~(res[a] <= settings.tolerance) & ~bad
        active[a[todo]] = False
        # The Jacobian only where another step follows (a converged point needs none).
        more = a[active[a]]
        if more.size:
            r[more], J[more] = fun(y[more], more, True)
    return y, res, its
