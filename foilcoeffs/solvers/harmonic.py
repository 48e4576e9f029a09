"""Multi-harmonic balance of the mass--bump system (Swanson 2006, Eq. 5-9).

The periodic response of ``M x1'' + g(x1) = f(t)`` is sought as a static
offset plus ``n`` harmonics (Eq. 6).  The bump force harmonics ``G`` come
from the alternating frequency/time (AFT) scheme of the paper: synthesise
``samples`` points per period, run ``settle_cycles + 1`` periods through the
exact force law, and take the harmonics of the last period.  The residual
is Eq. 8, ``R = Z X + G - F``, with the diagonal inertia matrix of Eq. 9.

Coefficient layout, everywhere in this module:
``[X0, Xc1, Xs1, Xc2, Xs2, ..., Xcn, Xsn]`` with
``x(theta) = X0 + sum_k Xck cos(k theta) + Xsk sin(k theta)``.

Exact Jacobian.  The force law is piecewise linear in the samples of
``x1``: while the node slides, ``f_j = k1 (1 - c) x_j`` (``c`` the sliding
ratio ``c_L`` or ``c_U``), so ``df_j/dx_j`` is the sliding slope ``k_L`` or
``k_U`` and not zero as for a constant-slip Jenkins element; while it is
stuck, ``f_j = k1 (x_j - c x_s)`` where ``s`` is the sample at which sliding
last ended, so ``df_j/dx_s = -k1 c``.  :func:`foilcoeffs.model.forcelaw.play`
returns ``s`` and ``c`` for every sample, and the Jacobian
``dG/dX = P (df/dx) E`` is assembled from a diagonal part (one matrix
product) and one rank-one term per stuck stretch, whose sum of ``P``
columns is read off a cumulative sum.  A finite-difference Jacobian is kept
as a fallback (``jacobian="fd"``) and as the test oracle.

Settling.  If the node slides anywhere in a period, every window of one
full period maps all initial node states to the same final state (the clip
onto the band at the largest ``x1`` and the one at the smallest ``x1`` make
the composition constant), so one settling period gives the periodic state
exactly, as Swanson found.  If it never slides, the node keeps the state
it reached in the first period (loaded from ``x2 = 0`` up to the largest
``x1``): that choice fixes only the static offset; ``K = k1``, ``C = 0``.
"""

from __future__ import annotations

import warnings
from dataclasses import replace
from typing import Callable

import numpy as np

from .. import _validate as _v
from .aft import AFTResult, _fd_jacobian, aft, residual
from .fourier import _basis, coefficient_names, half_range, inertia_diagonal, synthesize
from ..errors import ConvergenceWarning, ParameterError
from ..model.forcelaw import BumpModel
from .guesses import amplitude_initial_guess, describing_function_guess, stuck_guess
from .settings import HarmonicSettings
from .solutions import BatchSolution, HBSolution
from .truncation import assess

__all__ = [
    "HarmonicSettings",
    "HBSolution",
    "BatchSolution",
    "harmonic_balance",
    "solve_batch",
    "solve_amplitude_batch",
    "amplitude_initial_guess",
    "aft",
    "residual",
    "synthesize",
    "inertia_diagonal",
    "coefficient_names",
    "half_range",
    "AFTResult",
]


#: Harmonics the adaptive amplitude-controlled solve checks first (8 vs 16):
#: at a/F0 = 3.9e-7 m/N the 4- and 8-harmonic K and C agree to 0.05 % while
#: both are 1 % off the exact harmonic-force loop (16 harmonics: 0.12 %).
AMPLITUDE_AUTO_START = 8

#: Newton iterations allowed to each recovery attempt of a failed point; a
#: good start converges in under 10 (the stick/slip pattern settles fast).
_RETRY_ITERATIONS = 12


# -- batched damped Newton ----------------------------------------------------------

def _newton(fun: Callable, y0: np.ndarray, scale: np.ndarray, settings: HarmonicSettings):
    """Damped Newton on independent systems ``fun(y, idx, jac) -> (r, J or None)``, batched.

    A backtracking line search on the residual norm (halving up to 8 times)
    makes the full step safe across changes of the stick/slip pattern.
    Returns ``(y, normalised residual, iterations)``.
    """
    y = y0.copy()
    B = y.shape[0]
    its = np.zeros(B, dtype=int)
    idx = np.arange(B)
    # Residual first: points that start converged (e.g. an exact stuck
    # guess) never need their Jacobian.
    r, _ = fun(y, idx, False)
    res = np.abs(r).max(axis=1) / scale
    active = ~(res <= settings.tolerance)          # NaN counts as not converged
    J = np.empty((B, r.shape[1], y.shape[1]))
    a = np.nonzero(active)[0]
    if a.size:
        r[a], J[a] = fun(y[a], a, True)
    for _ in range(settings.max_iterations):
        a = np.nonzero(active)[0]
        if a.size == 0:
            break
        its[a] += 1
        step = _solve(J[a], -r[a])
        alpha = np.ones(a.size)
        todo = np.arange(a.size)
        y_new = y[a]                                   # fancy indexing: a copy
        r_new = np.empty((a.size,) + r.shape[1:])
        J_new = np.empty((a.size,) + J.shape[1:])      # no gather of J[a] just for its shape
        res_new = np.empty(a.size)
        for _ls in range(9):
            cand = y[a[todo]] + alpha[todo, None] * step[todo]
            rc, Jc = fun(cand, a[todo], True)
            resc = np.abs(rc).max(axis=1) / scale[a[todo]]
            ok = (resc < res[a[todo]]) | ~np.isfinite(res[a[todo]]) | (_ls == 8)
            sel = todo[ok]
            y_new[sel], r_new[sel], J_new[sel], res_new[sel] = cand[ok], rc[ok], Jc[ok], resc[ok]
            todo = todo[~ok]
            if todo.size == 0:
                break
            alpha[todo] *= 0.5
        y[a], r[a], J[a], res[a] = y_new, r_new, J_new, res_new
        active[a] = ~(res_new <= settings.tolerance)
    return y, res, its


def _initial(initial, shape, layout):
    """Starting values broadcast to ``shape``, finite, or a clear error."""
    a = _v.array("initial", initial)
    try:
        return np.array(np.broadcast_to(a, shape))
    except ValueError:
        raise ParameterError(f"initial has shape {a.shape}; expected {shape} (or broadcastable), "
                             f"layout {layout}") from None


def _improves(new, old):
    """Element-wise: ``new`` is a smaller residual than ``old`` (any finite beats NaN)."""
    return (new < old) | (np.isfinite(new) & ~np.isfinite(old))


def _solve(J, rhs):
    try:
        return np.linalg.solve(J, rhs[..., None])[..., 0]
    except np.linalg.LinAlgError:
        return np.stack([np.linalg.lstsq(j, r, rcond=None)[0] for j, r in zip(J, rhs)])


def _extremes(b, z, xt):
    """``_peak(b, z, x)`` and ``_peak(b, -z, -x)`` from time-major samples ``xt`` (N, B).

    The same operations on the same numbers as :func:`foilcoeffs.solvers.fourier._peak`
    (negation is exact), read along the contiguous axis.
    """
    N, B = xt.shape
    cols = np.arange(B)
    n = (z.shape[1] - 1) // 2
    k = np.arange(1, n + 1)
    out = []
    for j, zz, sgn in ((np.argmax(xt, axis=0), z, 1.0), (np.argmin(xt, axis=0), -z, -1.0)):
        xm, x0, xp = xt[(j - 1) % N, cols], xt[j, cols], xt[(j + 1) % N, cols]
        if sgn < 0.0:
            xm, x0, xp = -xm, -x0, -xp
        den = xm - 2.0 * x0 + xp
        d = np.where(den < 0.0, 0.5 * (xm - xp) / np.where(den < 0.0, den, -1.0), 0.0)
        th = b.theta[j] + np.clip(d, -0.5, 0.5) * (2.0 * np.pi / N)
        row = np.empty_like(zz)
        row[:, 0] = 1.0
        row[:, 1::2] = np.cos(th[:, None] * k)
        row[:, 2::2] = np.sin(th[:, None] * k)
        out.append((np.einsum("bm,bm->b", row, zz), row))
    return out


def _summaries(model, settings, z, omega, mass, f0, f1, res, its, excitation=None):
    b = _basis(settings.harmonics, settings.samples)
    out = aft(model, z, settings, jacobian=False)
    xt, x2t = out.x1.T, out.x2.T        # time-major (N, B): reductions read contiguous rows
    (hi, _), (lo, _) = _extremes(b, z, xt)
    lift = (xt <= 0.0).any(axis=0) | (-lo <= 0.0)
    phase = np.degrees(np.arctan2(z[:, 2], z[:, 1]))
    if excitation is not None:
        phase = phase - np.degrees(np.arctan2(excitation[:, 1], excitation[:, 0]))
    phase = (phase + 90.0) % 360.0 - 90.0
    return BatchSolution(
        coefficients=z, force_coefficients=out.G, omega=omega, mass=mass, static_load=f0,
        dynamic_load=f1, amplitude=0.5 * (hi + lo),
        friction_amplitude=0.5 * (x2t.max(axis=0) - x2t.min(axis=0)),
        phase_deg=phase, residual=res, converged=res <= settings.tolerance, lift_off=lift,
        stuck=~out.sliding, iterations=its, excitation=excitation,
        truncation_error=np.full(z.shape[0], np.nan),
        harmonics_used=np.full(z.shape[0], settings.harmonics), stuck_stiffness=model.k1)


def _exact_stuck(model, sol, D, a):
    """Replace amplitude-controlled points at or below the stick amplitude by the exact answer.

    There the node never slides (``a <= gamma_mu F0 / k1``, the closed-form threshold) and
    the bump is the linear spring ``k1``: ``x1 = X0 + a cos``, bump force ``F0 + k1 a cos``,
    excitation ``(k1 - M omega^2) a``, residual 0.  Solved numerically instead, an amplitude
    far below the rounding of ``X0`` (e.g. 1e-30 m) gives a meaningless fundamental, and
    rounding at the threshold itself can flag a stuck point as sliding.
    """
    thr = model.gamma_mu * sol.static_load / model.k1
    idx = np.nonzero(a <= thr)[0]
    if idx.size == 0:
        return sol
    z, g, exc = sol.coefficients.copy(), sol.force_coefficients.copy(), sol.excitation.copy()
    x0 = z[idx, 0]
    z[idx] = 0.0
    z[idx, 0], z[idx, 1] = x0, a[idx]
    g[idx] = 0.0
    g[idx, 0], g[idx, 1] = sol.static_load[idx], model.k1 * a[idx]
    exc[idx, 0] = (D[idx, 1] + model.k1) * a[idx]
    exc[idx, 1] = 0.0
    arrays = {name: getattr(sol, name).copy() for name in (
        "amplitude", "friction_amplitude", "phase_deg", "residual", "converged", "lift_off",
        "stuck", "dynamic_load")}
    arrays["amplitude"][idx] = a[idx]
    arrays["friction_amplitude"][idx] = 0.0
    arrays["phase_deg"][idx] = np.where(exc[idx, 0] >= 0.0, 0.0, 180.0)
    arrays["residual"][idx] = 0.0
    arrays["converged"][idx] = True
    arrays["lift_off"][idx] = x0 - a[idx] <= 0.0
    arrays["stuck"][idx] = True
    arrays["dynamic_load"][idx] = np.abs(exc[idx, 0])
    return replace(sol, coefficients=z, force_coefficients=g, excitation=exc, **arrays)


def _model(model):
    return _v.instance("model", model, BumpModel, "a foilcoeffs.BumpModel")


def _settings(settings):
    return _v.instance("settings", settings, HarmonicSettings, "a foilcoeffs.HarmonicSettings")


def _broadcast_points(mass, static_load, load2, omega, name2, unit2, open2=False):
    m = _v.array("mass", mass, low=0.0, unit="kg", allow_empty=False)
    f0 = _v.array("static_load", static_load, low=0.0, low_open=True, unit="N", allow_empty=False)
    f1 = _v.array(name2, load2, low=0.0, low_open=open2, unit=unit2, allow_empty=False)
    w = _v.array("omega", omega, low=0.0, low_open=True, unit="rad/s", allow_empty=False)
    m, f0, f1, w = _v.broadcast(**{"mass": m, "static_load": f0, name2: f1, "omega": w})
    return m.ravel().copy(), f0.ravel().copy(), f1.ravel().copy(), w.ravel().copy()


# -- force-controlled solves (Swanson's problem) ------------------------------------

def solve_batch(model: BumpModel, mass, static_load, dynamic_load, omega, *,
                settings: HarmonicSettings = HarmonicSettings(), initial=None) -> BatchSolution:
    """Solve many independent force-controlled points at once (vectorised).

    ``M x1'' + g(x1) = F0 + F1 cos(omega t)``, Swanson 2006, Eq. 5-9.

    Parameters
    ----------
    model : BumpModel
    mass : array_like
        Mass (kg), >= 0 (0 is a massless, quasi-static bump).
    static_load : array_like
        Static force ``F0`` (N), > 0.
    dynamic_load : array_like
        Cosine force amplitude ``F1`` (N), >= 0.
    omega : array_like
        Excitation frequency (rad/s), > 0.  All four broadcast to one batch.
    settings : HarmonicSettings
    initial : array_like, shape (B, 2 n + 1), optional
        Starting coefficients (m); default: the describing-function guess
        (:func:`foilcoeffs.solvers.guesses.describing_function_guess`).  Points that
        fail from it are retried from the paper's recovery guess (cosine and
        sine of the fundamental swapped), the lower describing-function
        branch and the stuck linear response.

    Returns
    -------
    BatchSolution
        Non-converged points are flagged (``converged`` False), never dropped.
        ``truncation_error`` holds the n -> 2n estimate of every point and
        ``harmonics_used`` its ``n`` (raised per point with
        ``harmonics="auto"``; see :mod:`foilcoeffs.solvers.truncation`).
    """
    _model(model)
    _settings(settings)
    m, f0, f1, w = _broadcast_points(mass, static_load, dynamic_load, omega, "dynamic_load", "N")
    if settings.truncation or settings.adaptive:
        inner = replace(settings, truncation=False, adaptive=False)
        first = solve_batch(model, m, f0, f1, w, settings=inner, initial=initial)

        def again(level, idx, prev):
            return solve_batch(model, m[idx], f0[idx], f1[idx], w[idx], settings=level,
                               initial=_pad(prev.coefficients, level.harmonics))
        return assess(first, settings, again, "force")
    n = settings.harmonics
    D = inertia_diagonal(m, w, n)
    scale = f0 + f1
    z0 = describing_function_guess(model, m, f0, f1, w, n) if initial is None else \
        _initial(initial, (f0.size, 2 * n + 1), "[X0, Xc1, Xs1, ...] (m)")

    def fun(z, idx, jac=True):
        out = aft(model, z, settings, jacobian=jac and settings.jacobian == "analytic")
        r = D[idx] * z + out.G
        r[:, 0] -= f0[idx]
        r[:, 1] -= f1[idx]
        if not jac:
            return r, None
        J = out.J if out.J is not None else _fd_jacobian(model, z, settings, out.G)
        J = J + D[idx][:, None, :] * np.eye(2 * n + 1)
        return r, J

    z, res, its = _newton(fun, z0, scale, settings)
    # Recovery for the points that failed: the paper's swap of the
    # fundamental's cosine and sine, then the lower describing-function
    # branch, then the stuck linear response.
    swapped = z0.copy()
    swapped[:, [1, 2]] = swapped[:, [2, 1]]
    retry_settings = replace(settings, max_iterations=min(settings.max_iterations,
                                                          _RETRY_ITERATIONS))
    for retry in (lambda i: swapped[i],
                  lambda i: describing_function_guess(model, m[i], f0[i], f1[i], w[i], n,
                                                      branch="lower"),
                  lambda i: stuck_guess(model, m[i], f0[i], f1[i], w[i], n)):
        bad = np.nonzero(~(res <= settings.tolerance))[0]
        if bad.size == 0:
            break
        zb, rb, ib = _newton(lambda y, i, jac: fun(y, bad[i], jac), retry(bad), scale[bad],
                             retry_settings)
        better = _improves(rb, res[bad])
        z[bad[better]], res[bad[better]] = zb[better], rb[better]
        its[bad] += ib
    return _summaries(model, settings, z, w, m, f0, f1, res, its)


def harmonic_balance(model: BumpModel, mass, static_load, dynamic_load, omega, harmonics: int = 4,
                     samples: int = 256, initial=None, *, settings: HarmonicSettings | None = None
                     ) -> HBSolution:
    """Periodic response of the mass--bump system at one point (Swanson 2006, Eq. 5-9).

    Parameters
    ----------
    model : BumpModel
    mass : float
        Mass (kg), > 0.
    static_load : float
        Static force ``F0`` (N), > 0.
    dynamic_load : float
        Cosine force amplitude ``F1`` (N), >= 0.
    omega : float
        Excitation frequency (rad/s), > 0.
    harmonics : int
        Harmonics kept besides the offset, >= 1.
    samples : int
        AFT samples per period, >= ``2 harmonics + 2``.
    initial : array_like or HBSolution, optional
        Starting coefficients (m), e.g. the previous point of a sweep.
    settings : HarmonicSettings, optional
        Overrides ``harmonics`` and ``samples`` when given.

    Returns
    -------
    HBSolution
        Lift-off and non-convergence are flags on the result, not errors.

    Examples
    --------
    >>> from foilcoeffs import BumpModel, NOMINAL_MASS_KG
    >>> sol = harmonic_balance(BumpModel.swanson2006(), NOMINAL_MASS_KG, 100.0, 10.0, 300.0)
    >>> sol.converged, sol.lift_off
    (True, False)
    """
    _model(model)
    _v.scalar("mass", mass, low=0.0, low_open=True, unit="kg")
    _v.scalar("static_load", static_load, low=0.0, low_open=True, unit="N")
    _v.scalar("dynamic_load", dynamic_load, low=0.0, unit="N")
    _v.scalar("omega", omega, low=0.0, low_open=True, unit="rad/s")
    if settings is None:
        settings = HarmonicSettings(harmonics=harmonics, samples=samples)
    _settings(settings)
    if isinstance(initial, HBSolution):
        initial = _resize(initial.coefficients, settings.harmonics)
    elif initial is not None:
        initial = _v.array("initial", initial, unit="m")
        if initial.shape != (settings.size,):
            raise ParameterError(
                f"initial must have shape ({settings.size},) for {settings.harmonics} harmonics, "
                f"got {initial.shape}")
        initial = initial[None]
    sol = solve_batch(model, mass, static_load, dynamic_load, omega, settings=settings,
                      initial=initial).point(0)
    if not sol.converged:
        warnings.warn(ConvergenceWarning(
            f"harmonic balance at omega = {sol.omega!r} rad/s did not converge: residual "
            f"{sol.residual:.3g} > tolerance {settings.tolerance:g} after {sol.iterations} "
            "iterations; the result is flagged converged=False"), stacklevel=2)
    return sol


def _pad(z, harmonics):
    """Coefficient rows zero-padded (or cut) to ``harmonics`` harmonics."""
    out = np.zeros((z.shape[0], 2 * harmonics + 1))
    k = min(z.shape[1], out.shape[1])
    out[:, :k] = z[:, :k]
    return out


def _resize(z, harmonics):
    out = np.zeros(2 * harmonics + 1)
    k = min(z.size, out.size)
    out[:k] = z[:k]
    return out[None]


# -- amplitude-controlled solves (table path) ------------------------------------------

def solve_amplitude_batch(model: BumpModel, mass, static_load, amplitude, omega, *,
                          settings: HarmonicSettings = HarmonicSettings(), initial=None
                          ) -> BatchSolution:
    """Force that produces a requested displacement amplitude, for many points at once.

    The fundamental of ``x1`` is fixed in phase (``Xs1 = 0``) and the
    excitation ``F1c cos + F1s sin`` is unknown; the extra equation sets half
    the peak-to-peak of ``x1`` (extremes refined between samples) to
    ``amplitude``.  The mean bump force equals ``static_load``.

    Parameters
    ----------
    model : BumpModel
    mass : array_like
        Participating mass (kg), >= 0.
    static_load : array_like
        Mean bump force (N), > 0.
    amplitude : array_like
        Half the peak-to-peak tip displacement (m), > 0.
    omega : array_like
        Frequency (rad/s), > 0.
    settings : HarmonicSettings
    initial : array_like, shape (B, 2 n + 2), optional
        Starting unknowns ``[X0, Xc1, Xc2, Xs2, ..., F1c, F1s]`` (m, N),
        e.g. the solution at the previous frequency.

    Returns
    -------
    BatchSolution
        ``dynamic_load`` is ``|F1|`` and ``excitation`` holds ``(F1c, F1s)``.
        :meth:`BatchSolution.equivalent_coefficients` gives K and C.
        ``truncation_error`` is the n -> 2n change of K and C omega.
    """
    _model(model)
    _settings(settings)
    m, f0, a, w = _broadcast_points(mass, static_load, amplitude, omega, "amplitude", "m",
                                    open2=True)
    if settings.truncation or settings.adaptive:
        inner = replace(settings, truncation=False, adaptive=False)
        first = solve_amplitude_batch(model, m, f0, a, w, settings=inner, initial=initial)

        def again(level, idx, prev):
            z = _pad(prev.coefficients, level.harmonics)
            y = np.concatenate([z[:, :2], z[:, 3:], prev.excitation], axis=1)
            return solve_amplitude_batch(model, m[idx], f0[idx], a[idx], w[idx], settings=level,
                                         initial=y)
        if settings.adaptive and settings.harmonics < AMPLITUDE_AUTO_START:
            # The 4- and 8-harmonic K and C can agree while both are off (a
            # plateau): checks of amplitude-controlled points start at 8.
            settings = replace(settings, harmonics=AMPLITUDE_AUTO_START)
            first = again(replace(inner, harmonics=AMPLITUDE_AUTO_START), np.arange(len(first)),
                          first)
        return assess(first, settings, again, "amplitude")
    n = settings.harmonics
    size = 2 * n + 1
    b = _basis(n, settings.samples)
    D = inertia_diagonal(m, w, n)
    keep = np.r_[0, 1, 3:size]          # unknown displacement columns (Xs1 fixed to 0)
    if initial is None:
        y0 = amplitude_initial_guess(model, m, f0, a, w, n)
    else:
        y0 = _initial(initial, (f0.size, size + 1), "[X0, Xc1, Xc2, Xs2, ..., F1c, F1s] (m, N)")
    scale = f0 + model.k1 * a

    def fun(y, idx, jac=True):
        z = np.zeros((y.shape[0], size))
        z[:, keep] = y[:, :-2]
        out = aft(model, z, settings, jacobian=jac and settings.jacobian == "analytic")
        r = np.empty((y.shape[0], size + 1))
        r[:, :size] = D[idx] * z + out.G
        r[:, 0] -= f0[idx]
        r[:, 1] -= y[:, -2]
        r[:, 2] -= y[:, -1]
        (hi, rhi), (lo, rlo) = _extremes(b, z, out.x1.T)
        r[:, size] = (0.5 * (hi + lo) - a[idx]) * model.k1
        if not jac:
            return r, None
        J = out.J if out.J is not None else _fd_jacobian(model, z, settings, out.G)
        Jf = np.zeros((y.shape[0], size + 1, size + 1))
        Jz = J + D[idx][:, None, :] * np.eye(size)
        Jf[:, :size, :-2] = Jz[:, :, keep]
        Jf[:, 1, -2] = -1.0
        Jf[:, 2, -1] = -1.0
        Jf[:, size, :-2] = (0.5 * model.k1) * (rhi - rlo)[:, keep]
        return r, Jf

    y, res, its = _newton(fun, y0, scale, settings)
    z = np.zeros((y.shape[0], size))
    z[:, keep] = y[:, :-2]
    exc = y[:, -2:].copy()
    sol = _summaries(model, settings, z, w, m, f0, np.hypot(exc[:, 0], exc[:, 1]), res, its,
                     excitation=exc)
    return _exact_stuck(model, sol, D, a)
