"""Identify ``(k1, k2, gamma_mu)`` from a measured quasi-static load--deflection loop.

Layer decision: identification needs nothing but the force law and
:mod:`scipy.optimize`, so it lives in the model layer beside the law it
inverts (an ``identify/`` sub-package would be a new layer with one import).
The dynamic-data fit, which inverts the closed forms, is in
:mod:`foilcoeffs.model.fit_dynamic`; both return :class:`BumpFit`.

Model of the data.  The measured displacement ``d`` is the bump-tip
displacement plus an offset, ``x1 = d - offset_m`` (Swanson 2006, Figs. 2 and
5 add one so that a strip whose first bumps are not yet in contact can be
compared with a single bump).  The force is the package's own force law
(:func:`foilcoeffs.model.forcelaw.play`, the exact clip form of Eq. 3) along
the measured path, sample by sample, so the fit needs no time integration and
is exact for data the law can describe.  The friction node before the first
sample is assumed to sit on the sliding branch of the first leg's direction
(as after a monotone approach from zero load); ``initial_branch`` changes it.

Algorithm.  (1) the path is cut into monotone legs; (2) starting guesses come
from the loop's own slopes: ``k_L`` and ``k_U`` from straight-line fits to the
second half of each loading and unloading leg, the offset from their
intercepts, and ``k1`` from the transition slope right after each reversal;
``(k2, gamma_mu)`` then follow from the inverse slope relations::

    1/k_L = 1/k1 + (1 - gamma_mu)/k2,     1/k_U = 1/k1 + (1 + gamma_mu)/k2

(3) a robust (``soft_l1``) least-squares fit from that guess and from a few
other ``k1/k_L`` ratios (so a poor transition guess cannot trap it) with the
analytic Jacobian of the clip law; (4) samples whose residual exceeds
``outlier_sigma`` robust standard deviations are set aside, and an ordinary
least-squares refit on the rest gives the parameters and, from its Jacobian,
the covariance ``s^2 (J^T J)^-1`` with ``s^2`` the residual variance.

Identifiability is checked twice: structurally (at the fit, are there samples
sliding up, sliding down, and stuck in a transition?) and numerically (rank of
the Jacobian, relative standard error).  A parameter the data cannot fix is
named in ``unidentified``; ``identified`` is then False and ``message`` says
why.  Its standard error is reported as ``inf``.
"""

from __future__ import annotations

import warnings
from types import MappingProxyType

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from .fit_result import MAX_RELATIVE_STDERR, BumpFit, _covariance
from .forcelaw import BumpModel, play

__all__ = ["BumpFit", "fit_bump_model", "loop_force", "monotone_legs", "slope_guess"]

#: A reversal is counted once the displacement retreats from its running
#: extreme by this fraction of the total displacement range (rejects noise).
LEG_THRESHOLD = 0.01
#: Residuals beyond this many robust standard deviations are outliers.
OUTLIER_SIGMA = 5.0
#: Ratios k1 / k_L tried as extra starting points besides the slope guess.
_START_RATIOS = (1.3, 2.0, 4.0, 8.0, 20.0, 60.0)
#: Fewest samples in a regime (sliding up, sliding down, stuck) for the
#: parameters resting on it to count as identified.
MIN_REGIME_SAMPLES = 2
#: A fitted loop whose relative hysteresis ``(k_L - k_U) / k_L`` is below this has no
#: measurable friction: it is one elastic spring, and k1, k2, gamma_mu are not separated.
#: (A bump with gamma_mu = 1e-4 and k2 / k1 = 1/6 still gives 1.7e-4, far above it.)
MIN_HYSTERESIS = 1e-6
#: A loop with more than this fraction of its loading-leg samples below the unloading
#: leg at the same displacement runs anticlockwise (it would generate energy).
ANTICLOCKWISE_FRACTION = 0.9
#: A bump foil deflects well under this (bump heights are below about 1 mm); a loop whose
#: displacement spans more is most likely in mm or um, not m, and is warned about.
MAX_PLAUSIBLE_TRAVEL_M = 1e-2
#: Largest |ln(k1)|, |ln(k2)| a fit step may reach (1e-300 < k < 1e300 N/m: no overflow in
#: exp, and no k = 0, which BumpModel refuses).
_MAX_LOG_K = 690.0


# -- input checks and legs -------------------------------------------------------

def _paired(displacement_m, force_n, n_params):
    d = _v.array("displacement_m", displacement_m, unit="m")
    f = _v.array("force_n", force_n, unit="N")
    if d.ndim != 1 or f.ndim != 1:
        raise ParameterError(f"displacement_m and force_n must be 1-D, got shapes {d.shape} and {f.shape}")
    if d.size != f.size:
        raise ParameterError(
            f"displacement_m has {d.size} samples but force_n has {f.size}; they must be paired")
    if d.size <= n_params:
        raise ParameterError(
            f"displacement_m has {d.size} samples, fewer than the {n_params + 1} needed to fit "
            f"{n_params} parameters with a residual")
    return d, f


def monotone_legs(displacement_m, threshold: float = LEG_THRESHOLD):
    """Cut a displacement path into monotone legs.

    Parameters
    ----------
    displacement_m : array_like, shape (T,)
        Displacement path (m).
    threshold : float
        A reversal counts once the path retreats from its running extreme by
        this fraction of its range (-), which ignores noise.

    Returns
    -------
    list of (start, stop, direction)
        Sample index ranges ``[start, stop]`` (inclusive) and ``+1`` (loading)
        or ``-1`` (unloading).  Consecutive legs share their turning sample.
    """
    d = np.asarray(displacement_m, dtype=float)
    span = float(np.ptp(d)) if d.size else 0.0
    if span == 0.0:
        return []
    h = threshold * span
    legs, start, ext, direction = [], 0, 0, 0
    for i in range(1, d.size):
        if direction == 0:
            if abs(d[i] - d[0]) > h:
                direction = 1 if d[i] > d[0] else -1
                ext = int(np.argmax(d[:i + 1] * direction))
            continue
        if (d[i] - d[ext]) * direction >= 0:
            ext = i
        elif (d[ext] - d[i]) * direction > h:
            legs.append((start, ext, direction))
            start, direction = ext, -direction
            ext = start + int(np.argmax(d[start:i + 1] * direction))
    if direction != 0:
        legs.append((start, d.size - 1, direction))
    return legs


def _line(x, y):
    """Least-squares line with one round of 3-MAD trimming: (slope, intercept)."""
    a = np.polyfit(x, y, 1)
    r = y - np.polyval(a, x)
    mad = np.median(np.abs(r - np.median(r)))
    keep = np.abs(r) <= 3.0 * 1.4826 * mad + 1e-300
    if keep.sum() >= 3 and not keep.all():
        a = np.polyfit(x[keep], y[keep], 1)
    return float(a[0]), float(a[1])


def slope_guess(displacement_m, force_n, legs=None):
    """Loading, unloading and transition slopes of a loop, and the offset they imply.

    Parameters
    ----------
    displacement_m, force_n : array_like, shape (T,)
        The loop (m, N).
    legs : list, optional
        Output of :func:`monotone_legs`.

    Returns
    -------
    dict
        ``k_L``, ``k_U``, ``k1`` (N/m, NaN where no leg shows it) and
        ``offset_m`` (m): the displacement at which the sliding lines meet
        zero force.
    """
    d = np.asarray(displacement_m, float)
    f = np.asarray(force_n, float)
    legs = monotone_legs(d) if legs is None else legs
    slopes = {1: [], -1: []}
    zeros = {1: [], -1: []}
    trans = []
    for k, (a, b, s) in enumerate(legs):
        idx = np.arange(a, b + 1)
        travel = np.abs(d[idx] - d[a])
        far = idx[travel >= 0.5 * travel[-1]]
        if far.size >= 3:
            m, c = _line(d[far], f[far])
            if m > 0:
                slopes[s].append(m)
                zeros[s].append(-c / m)
        if k > 0 and idx.size >= 3:            # right after a reversal the node is stuck
            near = idx[: max(3, idx.size // 20)]
            dd = d[near[-1]] - d[near[0]]
            if dd != 0.0:
                trans.append((f[near[-1]] - f[near[0]]) / dd)
    med = lambda v: float(np.median(v)) if len(v) else float("nan")
    off = [z for s in (1, -1) for z in zeros[s]]
    return {"k_L": med(slopes[1]), "k_U": med(slopes[-1]), "k1": med(trans),
            "offset_m": med(off) if off else 0.0}


def _anticlockwise_fraction(d, f, legs):
    """Fraction of loading-leg samples below the adjacent unloading leg, and their count.

    Only the middle 80 % of the displacement range two adjacent legs share is
    compared, away from the reversals.  A friction loop runs clockwise
    (loading above unloading), so the fraction is near 0; noise on a loop
    without hysteresis gives about 0.5.
    """
    below = total = 0
    for (a0, b0, s0), (a1, b1, s1) in zip(legs[:-1], legs[1:]):
        up, dn = ((a0, b0), (a1, b1)) if s0 > 0 else ((a1, b1), (a0, b0))
        du, fu = d[up[0]:up[1] + 1], f[up[0]:up[1] + 1]
        dd, fd = d[dn[0]:dn[1] + 1], f[dn[0]:dn[1] + 1]
        lo, hi = max(du.min(), dd.min()), min(du.max(), dd.max())
        if not hi > lo:
            continue
        lo, hi = lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo)
        sel = (du >= lo) & (du <= hi)
        if not sel.any():
            continue
        order = np.argsort(dd, kind="stable")
        f_dn = np.interp(du[sel], dd[order], fd[order])
        below += int(np.sum(fu[sel] < f_dn))
        total += int(sel.sum())
    return (below / total if total else 0.0), total


def _from_slopes(kl, ku, k1):
    """(k1, k2, gamma_mu) from the sliding slopes and k1 (inverse of Eq. 3's slopes)."""
    s = 1.0 / kl + 1.0 / ku - 2.0 / k1
    if not (s > 0.0):
        return None
    k2 = 2.0 / s
    g = 0.5 * k2 * (1.0 / ku - 1.0 / kl)
    return k1, k2, float(np.clip(g, 0.0, 0.95))


# -- model and exact Jacobian ---------------------------------------------------

def _ratio_derivs(k1, k2, g):
    """Node ratios c_L, c_U and their derivatives with respect to (k1, k2, g)."""
    a, b = k1 * (1 - g), k1 * (1 + g)
    dl, du = (k2 + a) ** 2, (k2 + b) ** 2
    cl, cu = a / (k2 + a), b / (k2 + b)
    dcl = np.array([k2 * (1 - g) / dl, -a / dl, -k1 * k2 / dl])
    dcu = np.array([k2 * (1 + g) / du, -b / du, k1 * k2 / du])
    return cl, cu, dcl, dcu


def _loop_model(model, d, offset, first_up, jac=True):
    """Force along the path and its Jacobian w.r.t. (k1, k2, gamma_mu, offset)."""
    x1 = d - offset
    big = 1.0 + 10.0 * float(np.max(np.abs(x1)))
    x20 = np.array([-big if first_up else big])            # outside the band: first sample slides
    st = play(model, x1[None, :], x20, sources=True)
    x2, src = st.x2[0], st.source[0]
    pos = x1 > 0.0
    f = model.k1 * np.where(pos, x1 - x2, 0.0)
    prev = np.concatenate([x20, x2[:-1]])
    up_at = x2 > prev                                      # direction of each move
    s = np.maximum(src, 0)
    src_pos = pos[s] & (src >= 0)
    src_up = up_at[s]
    info = {"sliding_up": int(np.sum(pos & (src == np.arange(d.size)) & src_up)),
            "sliding_down": int(np.sum(pos & (src == np.arange(d.size)) & ~src_up)),
            "stuck": int(np.sum(pos & (src != np.arange(d.size)))),
            "lifted_off": int(np.sum(~pos))}
    if not jac:
        return f, None, info
    k1, k2, g = model.k1, model.k2, model.gamma_mu
    cl, cu, dcl, dcu = _ratio_derivs(k1, k2, g)
    c = np.where(src_pos, np.where(src_up, cl, cu), 0.0)
    dc = np.where(src_pos[:, None], np.where(src_up[:, None], dcl[None, :], dcu[None, :]), 0.0)
    x1s = np.where(src_pos, x1[s], 0.0)
    J = np.zeros((d.size, 4))
    J[:, 0] = x1 - c * x1s - k1 * x1s * dc[:, 0]
    J[:, 1] = -k1 * x1s * dc[:, 1]
    J[:, 2] = -k1 * x1s * dc[:, 2]
    J[:, 3] = k1 * (c - 1.0)
    J[~pos] = 0.0
    return f, J, info


def loop_force(model: BumpModel, displacement_m, offset_m: float = 0.0, initial_branch: str = "auto"):
    """Model force along a measured path, as the fit sees it (N).

    Parameters
    ----------
    model : BumpModel
    displacement_m : array_like, shape (T,)
        Measured displacement (m); tip displacement is ``displacement_m - offset_m``.
    offset_m : float
        Displacement offset (m).
    initial_branch : {"auto", "loading", "unloading"}
        Node state before the first sample (see :func:`fit_bump_model`).
    """
    d = _v.array("displacement_m", displacement_m, unit="m")
    if initial_branch == "auto":
        legs = monotone_legs(d)
        up = legs[0][2] > 0 if legs else True
    elif initial_branch in ("loading", "unloading"):
        up = initial_branch == "loading"
    else:
        raise ParameterError(f"initial_branch must be 'auto', 'loading' or 'unloading', got {initial_branch!r}")
    return _loop_model(model, d, _v.scalar("offset_m", offset_m, unit="m"), up, jac=False)[0]


# -- the fit --------------------------------------------------------------------

def fit_bump_model(displacement_m, force_n, *, offset: bool = True, initial_branch: str = "auto",
                   loss: str = "soft_l1", outlier_sigma: float = OUTLIER_SIGMA,
                   guess: BumpModel | None = None) -> BumpFit:
    """Fit Swanson's simple bump model to a quasi-static load--deflection loop.

    Parameters
    ----------
    displacement_m : array_like, shape (T,)
        Measured displacement in time order (m); any number of loading and
        unloading legs, starting anywhere.
    force_n : array_like, shape (T,)
        Measured force, compressive positive (N), paired with ``displacement_m``.
    offset : bool
        Fit a displacement offset (``x1 = displacement - offset_m``).  If
        False the offset is 0 and the data must be tip displacements.
    initial_branch : {"auto", "loading", "unloading"}
        Node state before the first sample: on the sliding branch of the
        first leg's direction (``"auto"``), or of the one named.
    loss : str
        Robust loss of the first stage (:func:`scipy.optimize.least_squares`).
    outlier_sigma : float
        Samples with residuals beyond this many robust standard deviations
        are excluded from the final (ordinary least-squares) stage (-), > 0.
    guess : BumpModel, optional
        An extra starting point besides those from the loop's slopes.

    Returns
    -------
    BumpFit

    Raises
    ------
    ParameterError
        Non-finite samples, mismatched or too short arrays, or a path with no
        reversal (a loading or an unloading leg is missing, so the friction
        cannot be separated from the springs).

    Examples
    --------
    >>> import numpy as np
    >>> from foilcoeffs import BumpModel, fit_bump_model
    >>> true = BumpModel(6e6, 1e6, 0.2)
    >>> x = np.concatenate([np.linspace(0, 1e-4, 80), np.linspace(1e-4, 2e-5, 80)[1:]])
    >>> f, _ = true.force(x)
    >>> fit = fit_bump_model(x + 3e-6, f)
    >>> round(fit.model.k1 / 1e6, 4), round(fit.model.gamma_mu, 4), round(fit.offset_m * 1e6, 4)
    (6.0, 0.2, 3.0)
    """
    from scipy.optimize import least_squares

    n_par = 4 if offset else 3
    d, fm = _paired(displacement_m, force_n, n_par)
    _v.scalar("outlier_sigma", outlier_sigma, low=0.0, low_open=True)
    if initial_branch not in ("auto", "loading", "unloading"):
        raise ParameterError(f"initial_branch must be 'auto', 'loading' or 'unloading', got {initial_branch!r}")
    if np.median(fm) < 0 and np.max(fm) <= 0.5 * np.max(np.abs(fm)):
        raise ParameterError(
            f"force_n is mostly negative (median {float(np.median(fm))!r} N): the bump force is "
            "compressive positive; pass -force_n (and -displacement_m if it is signed the same way)")
    if np.ptp(d) > MAX_PLAUSIBLE_TRAVEL_M:
        warnings.warn(
            f"displacement_m spans {float(np.ptp(d))!r} m, more than a bump foil deflects "
            f"(< {MAX_PLAUSIBLE_TRAVEL_M:g} m); if it is in mm or um, convert it to m, or the "
            "fitted stiffnesses are off by the same factor", UserWarning, stacklevel=2)
    legs = monotone_legs(d)
    dirs = {s for _, _, s in legs}
    if dirs != {1, -1}:
        which = "no leg at all (constant displacement)" if not legs else (
            "only a loading leg" if dirs == {1} else "only an unloading leg")
        raise ParameterError(
            f"displacement_m (from {float(d.min())!r} to {float(d.max())!r} m) has {which}: the loop needs both "
            "a loading and an unloading leg to separate friction from the springs")
    first_up = {"auto": legs[0][2] > 0, "loading": True, "unloading": False}[initial_branch]
    if np.ptp(fm) == 0.0:
        raise ParameterError(
            f"force_n is constant ({float(fm[0])!r} N at all {fm.size} samples): not allowed; "
            "expected a force that rises with displacement_m on the loading legs (is the force "
            "column the right one?)")
    frac, n_cmp = _anticlockwise_fraction(d, fm, legs)
    if n_cmp >= 10 and frac > ANTICLOCKWISE_FRACTION:
        raise ParameterError(
            f"the loop runs anticlockwise: at {frac:.0%} of {n_cmp} compared samples the loading "
            "force lies below the unloading force at the same displacement, so the loop would "
            "generate energy; expected a clockwise friction loop (check the time order of the "
            "samples and the signs of displacement_m and force_n)")

    fscale = float(np.max(np.abs(fm))) or 1.0
    dscale = float(np.ptp(d))
    cols = slice(None) if offset else slice(0, 3)

    def unpack(t):
        # |ln k| capped at 690 (1e-300 < k < 1e300): a step towards k2 -> inf (a loop without
        # hysteresis) or k1 -> 0 ends at a huge or tiny but valid k, which _finish_loop flags.
        k1, k2 = (np.exp(min(max(v, -_MAX_LOG_K), _MAX_LOG_K)) for v in (t[0], t[1]))
        return BumpModel(k1, k2, t[2]), (t[3] * dscale if offset else 0.0)

    def resid(t, w):
        m, off = unpack(t)
        return (_loop_model(m, d, off, first_up, jac=False)[0][w] - fm[w]) / fscale

    def jac(t, w):
        m, off = unpack(t)
        J = _loop_model(m, d, off, first_up)[1][w][:, cols]
        J = J * np.array([m.k1, m.k2, 1.0, dscale])[cols]
        return J / fscale

    lo = [-np.inf, -np.inf, 0.0, -np.inf][cols]
    hi = [np.inf, np.inf, 0.999, np.inf][cols]

    # Starting points from the loop's own slopes.
    sg = slope_guess(d, fm, legs)
    kl, ku = sg["k_L"], sg["k_U"]
    if not np.isfinite(kl):
        kl = float(np.ptp(fm) / dscale)
    if not np.isfinite(ku) or ku >= kl:
        ku = 0.8 * kl
    off0 = sg["offset_m"] if offset else 0.0
    starts = []
    k1_guesses = ([sg["k1"]] if np.isfinite(sg["k1"]) and sg["k1"] > kl else []) + [r * kl for r in _START_RATIOS]
    for k1g in k1_guesses:
        p = _from_slopes(kl, ku, k1g)
        if p is not None:
            starts.append(p)
    if guess is not None:
        starts.append((guess.k1, guess.k2, guess.gamma_mu))
    every = np.ones(d.size, bool)
    best = None
    for k1g, k2g, gg in starts:
        t0 = np.array([np.log(k1g), np.log(k2g), min(gg, 0.95), off0 / dscale if dscale else 0.0])[cols]
        try:
            r = least_squares(resid, t0, jac=jac, args=(every,), bounds=(lo, hi), loss=loss,
                              f_scale=0.02, max_nfev=200, x_scale="jac")
        except (ValueError, ParameterError, FloatingPointError):
            continue
        if best is None or r.cost < best.cost:
            best = r
    if best is None:
        raise ParameterError("fit_bump_model: no starting point gave a valid model; check that "
                             "force_n rises with displacement_m on the loading legs")

    # Trim outliers and refit by ordinary least squares; repeat until the set is stable.
    t = best.x
    keep = every
    for _ in range(4):
        r_all = resid(t, every)
        r_in = r_all[keep]
        sig = 1.4826 * np.median(np.abs(r_in - np.median(r_in)))
        sig = max(sig, np.sqrt(np.mean(r_in ** 2)) * 0.05, 1e-12)
        new_keep = np.abs(r_all) <= outlier_sigma * sig
        if new_keep.sum() <= n_par + 1:
            new_keep = every
        try:
            sol = least_squares(resid, t, jac=jac, args=(new_keep,), bounds=(lo, hi), method="trf",
                                x_scale="jac", xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=500)
        except ParameterError as exc:        # a step overflowed k1 or k2 (exp of a huge log)
            raise ParameterError(
                f"fit_bump_model: the refit diverged ({exc}); the loop shows no friction "
                "hysteresis the model can describe (check that force_n rises with displacement_m "
                "on the loading legs and that the loop is clockwise)") from None
        t = sol.x
        if np.array_equal(new_keep, keep):
            break
        keep = new_keep
    model, off = unpack(t)
    return _finish_loop(model, off, d, fm, keep, first_up, offset)


def _finish_loop(model, off, d, fm, keep, first_up, offset):
    f, J, info = _loop_model(model, d, off, first_up)
    names = ("k1", "k2", "gamma_mu", "offset_m") if offset else ("k1", "k2", "gamma_mu")
    J = J[keep][:, :len(names)]
    r = f[keep] - fm[keep]
    n, p = J.shape
    dof = max(n - p, 1)
    s2 = float(r @ r) / dof
    reasons, bad = [], set()
    if info["stuck"] < MIN_REGIME_SAMPLES:
        bad.add("k1")
        reasons.append(f"only {info['stuck']} samples in a stuck transition after a reversal, so k1 "
                       "is not separated from k2 (sample the reversals more densely)")
    for key, word in (("sliding_up", "loading"), ("sliding_down", "unloading")):
        if info[key] < MIN_REGIME_SAMPLES:
            bad.update(("k2", "gamma_mu"))
            reasons.append(f"only {info[key]} samples slide on a {word} branch (the loop never "
                           f"slides while {word}), so friction cannot be separated from k2")
    cov, stderr, derived = _covariance(J, s2, names, model)
    k_l, k_u = model.loading_stiffness, model.unloading_stiffness
    hyst = (k_l - k_u) / k_l
    if not hyst >= MIN_HYSTERESIS:
        # One elastic spring: k1 and k2 are not separated.  gamma_mu ~ 0 says so correctly
        # (no friction); any other gamma_mu rides on k2 -> inf and means nothing.
        free = model.gamma_mu >= MIN_HYSTERESIS
        bad.update(("k1", "k2", "gamma_mu") if free else ("k1", "k2"))
        reasons.append(f"the fitted loop has no measurable hysteresis ((k_L - k_U) / k_L = "
                       f"{hyst:.3g}, below {MIN_HYSTERESIS:g}): the data are one elastic spring of "
                       f"{k_l:.6g} N/m, so k1 and k2 are not separated"
                       + (f" and gamma_mu = {model.gamma_mu:.3g} is arbitrary (it has no "
                          "visible effect on the loop)" if free else ""))
    for name, se in stderr.items():
        val = getattr(model, name, None) if name != "offset_m" else None
        if name in ("k1", "k2") and not se <= MAX_RELATIVE_STDERR * val:
            bad.add(name)
            reasons.append(f"{name} has standard error {se:.3g} N/m, over {MAX_RELATIVE_STDERR:.0%} "
                           f"of its value {val:.4g} N/m")
        elif name == "gamma_mu" and not se <= MAX_RELATIVE_STDERR:
            bad.add(name)
            reasons.append(f"gamma_mu has standard error {se:.3g} (> {MAX_RELATIVE_STDERR})")
        elif name == "offset_m" and not se <= np.ptp(d):
            bad.add(name)
            reasons.append(f"offset_m has standard error {se:.3g} m, more than the displacement range")
    stderr = {k: (np.inf if k in bad else v) for k, v in stderr.items()}
    unid = tuple(nm for nm in names if nm in bad)
    msg = "; ".join(reasons) if reasons else (
        f"all {len(names)} parameters identified from {n} samples "
        f"({info['sliding_up']} sliding up, {info['sliding_down']} sliding down, {info['stuck']} stuck)")
    lead = int(np.argmax(keep)) if not keep.all() else 0
    if lead:
        msg += (f"; the first {lead} samples do not follow the assumed initial node state (sliding "
                f"{'up' if first_up else 'down'}) and were set aside with the outliers: the record "
                "probably starts inside a stuck transition")
    return BumpFit(model=model, offset_m=float(off), stderr=MappingProxyType(stderr),
                   derived_stderr=MappingProxyType(derived),
                   residual_rms_n=float(np.sqrt(np.mean(r ** 2))), identified=not unid,
                   unidentified=unid, message=msg, parameter_names=names, covariance=cov,
                   outliers=~keep, regime_counts=MappingProxyType(info), kind="loop",
                   initial_branch="loading" if first_up else "unloading")
