"""Subsynchronous limit cycles of rotors on bump-foil rings (Swanson 2006, criterion 2).

Swanson (2006, Introduction, criterion 2; Conclusions) leaves open whether
the simple bump model bounds the whirl driven by destabilising cross-coupled
stiffness, arguing that the whirl "must grow to a point where the friction
element becomes active, then to a point where the friction element provides
adequate damping to dissipate the energy from the cross-coupled force".
This module makes that argument quantitative by equivalent linearisation
and checks it against the nonlinear model in the time domain.

Prediction (:func:`predict_limit_cycle`).  For a circular whirl of radius
``r`` every bump of a :class:`~foilcoeffs.adapters.rotor.BumpRing` sees the
amplitude ``r``.  With the support coefficients ``K(r), C(r)`` evaluated at
the whirl frequency ``w``, the growth rate is the largest real part
``sigma`` of the eigenvalues of the state-space model, and ``w`` must equal
the imaginary part of that eigenvalue (a fixed point, found by iteration).
A limit cycle is where ``sigma(r)`` crosses zero from above as ``r`` grows
(a perturbation below it grows, one above it decays).

Validation (:func:`foilcoeffs.adapters.whirl.simulate_whirl`).  The same
rotor with every ring bump integrated by the exact hysteretic update
``BumpModel.step`` (vectorised over bumps) and velocity Verlet, started from
a small perturbation along the unstable mode.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.optimize import brentq

from foilcoeffs import BumpModel, ConvergenceWarning, ParameterError

from foilcoeffs import _validate as _v
from ._ss_checks import _scalar
from .rotor import BumpRing, jeffcott_rotor
from .statespace import SupportedRotor, cross_coupling
from .supports import Support

__all__ = [
    "growth_rates",
    "mode_eigenvalues",
    "LimitCyclePrediction",
    "predict_limit_cycle",
    "validation_rotor",
]

#: Relative tolerance of the whirl-frequency fixed point (dimensionless).
FREQUENCY_RTOL = 1e-10

#: Smallest ``Im(lambda) / |lambda|`` counted as an oscillating mode (dimensionless).
_OSCILLATING = 1e-8


def _first_order(mass, damping, stiffness):
    """Stack of state matrices ``A`` (1/s, 1/s^2) for stacks of C and K."""
    n = mass.shape[0]
    minv = np.linalg.inv(mass)
    na = stiffness.shape[0]
    a = np.zeros((na, 2 * n, 2 * n))
    a[:, :n, n:] = np.eye(n)
    a[:, n:, :n] = -minv @ stiffness
    a[:, n:, n:] = -minv @ damping
    return a


def _guess_omega(rotor: SupportedRotor, radius):
    try:
        c, k = rotor.matrices_at(1.0, np.atleast_1d(radius)[:1])
    except ValueError as exc:
        raise ParameterError(f"cannot guess a whirl frequency from the supports at 1 Hz ({exc}); "
                             "pass omega_guess_rad_s") from exc
    w2 = np.linalg.eigvals(np.linalg.solve(rotor.mass, 0.5 * (k[0] + k[0].T))).real
    w2 = w2[w2 > 0]
    if w2.size == 0:
        raise ParameterError("cannot guess a whirl frequency (no positive stiffness); pass omega_guess_rad_s")
    return float(np.sqrt(w2.min()))


def growth_rates(rotor: SupportedRotor, radii_m, *, omega_guess_rad_s=None, max_iter: int = 100) -> pd.DataFrame:
    """Growth rate of the least stable whirl mode against whirl radius.

    At each radius ``r`` the supports are evaluated at amplitude ``r``.
    Every oscillating mode is made self-consistent on its own: its
    eigenvalue ``lambda_j`` is recomputed with the supports evaluated at
    ``w_j = Im(lambda_j)`` until ``w_j`` stops changing (the eigenvalue is
    followed by proximity in the complex plane, which keeps a forward and a
    backward mode of nearly equal frequency apart).  The growth rate is
    ``max_j Re(lambda_j)`` and the whirl frequency that mode's ``w_j``.

    Parameters
    ----------
    rotor : SupportedRotor
        Rotor with amplitude-dependent supports (e.g. ``BumpRing``) and the
        destabilising ``cross_stiffness`` (N/m).
    radii_m : array_like, shape (nr,)
        Whirl radii = bump amplitudes (m), > 0.
    omega_guess_rad_s : float, optional
        Frequency (rad/s) at which the starting eigenvalues are computed;
        default the lowest undamped natural frequency with the supports
        evaluated at 1 Hz.
    max_iter : int
        Fixed-point iterations allowed.

    Returns
    -------
    pandas.DataFrame
        Columns ``radius_m`` (m), ``growth_rate`` (1/s), ``whirl_rad_s``
        (rad/s), ``converged`` (bool: every mode's fixed point converged),
        ``iterations``.
    """
    r = np.atleast_1d(_v.array("radii_m", radii_m, low=0.0, low_open=True, unit="m"))
    if r.ndim != 1 or r.size == 0:
        _v.fail("radii_m", f"an array of shape {r.shape}", "a non-empty 1-D array of radii > 0 m")
    max_iter = _v.integer("max_iter", max_iter, low=1)
    w0 = _guess_omega(rotor, r) if omega_guess_rad_s is None else _scalar(
        "omega_guess_rad_s", omega_guess_rad_s, low=0.0, low_open=True, unit="rad/s")
    lam, done, its = _self_consistent_modes(rotor, r, w0, max_iter)
    nr, nm = lam.shape
    conv = done.reshape(nr, nm) & np.isfinite(lam).any(axis=1, keepdims=True)
    re = np.where(np.isfinite(lam), lam.real, -np.inf)
    j = np.argmax(re, axis=1)
    crit = lam[np.arange(nr), j]
    return pd.DataFrame({"radius_m": r, "growth_rate": crit.real, "whirl_rad_s": crit.imag,
                         "converged": conv.all(axis=1) & (its.reshape(nr, nm).max(axis=1) < max_iter),
                         "iterations": its.reshape(nr, nm).max(axis=1)})


def mode_eigenvalues(rotor: SupportedRotor, radius_m: float, *, omega_guess_rad_s=None,
                     max_iter: int = 100) -> np.ndarray:
    """Self-consistent eigenvalue of every oscillating mode at one whirl radius (1/s).

    Each mode is evaluated with the supports at its own frequency, as in
    :func:`growth_rates`; NaN for modes that stop oscillating.

    Parameters
    ----------
    rotor : SupportedRotor
    radius_m : float
        Whirl radius = bump amplitude (m), > 0.
    omega_guess_rad_s : float, optional
        Starting frequency (rad/s), as in :func:`growth_rates`.
    max_iter : int
        Fixed-point iterations allowed.

    Returns
    -------
    ndarray of complex
        One eigenvalue per mode (upper half plane), sorted by frequency.
    """
    r = np.array([_scalar("radius_m", radius_m, low=0.0, low_open=True, unit="m")])
    max_iter = _v.integer("max_iter", max_iter, low=1)
    w0 = _guess_omega(rotor, r) if omega_guess_rad_s is None else _scalar(
        "omega_guess_rad_s", omega_guess_rad_s, low=0.0, low_open=True, unit="rad/s")
    lam = _self_consistent_modes(rotor, r, w0, max_iter)[0][0]
    return lam[np.argsort(np.where(np.isfinite(lam), lam.imag, np.inf))]


def _self_consistent_modes(rotor, r, w0, max_iter):
    """Per-mode fixed points ``w_j = Im(lambda_j)``; returns (lam (nr, nm), done, its)."""
    c, k = rotor.matrices_at(np.full(r.shape, w0 / (2 * np.pi)), r)
    ev = np.linalg.eigvals(_first_order(rotor.mass, c, k))
    ev = np.sort_complex(ev)[:, ev.shape[1] // 2:]  # one of each conjugate pair, Im >= 0
    nr, nm = ev.shape
    lam = ev.reshape(-1)
    lam = np.where(lam.imag > _OSCILLATING * np.abs(lam), lam, np.nan + 0j)
    rr = np.repeat(r, nm)
    done = ~np.isfinite(lam)
    its = np.zeros(lam.shape, dtype=int)
    for it in range(1, max_iter + 1):
        todo = np.flatnonzero(~done)
        if todo.size == 0:
            break
        c, k = rotor.matrices_at(lam[todo].imag / (2 * np.pi), rr[todo])
        e = np.linalg.eigvals(_first_order(rotor.mass, c, k))
        pick = e[np.arange(todo.size), np.argmin(np.abs(e - lam[todo, None]), axis=1)]
        osc = pick.imag > _OSCILLATING * np.abs(pick)
        conv = osc & (np.abs(pick.imag - lam[todo].imag) <= FREQUENCY_RTOL * lam[todo].imag)
        lam[todo] = np.where(osc, pick, lam[todo])
        its[todo] = it
        done[todo[conv | ~osc]] = True
    return lam.reshape(nr, nm), done, its


@dataclass(frozen=True)
class LimitCyclePrediction:
    """Equivalent-linear limit-cycle prediction.

    Attributes
    ----------
    status : str
        ``"limit_cycle"``: growth at small radius, a stabilising zero crossing;
        ``"unstable_to_liftoff"``: growth at every radius of the scan;
        ``"stable"``: decay at every radius of the scan;
        ``"stable_at_small_radius"``: decay at small radius, but growth
        somewhere above (see ``crossings``);
        ``"neutral"``: no growth and no decay at small radius (e.g. an undamped
        rotor without cross coupling whose bumps stick there): growth rates
        within :data:`NEUTRAL_RTOL` of the whirl frequency count as zero; the
        message says whether the whirl grows or decays above.
    radius_m : float
        Predicted whirl radius (m), NaN unless ``status == "limit_cycle"``.
    whirl_rad_s : float
        Predicted whirl frequency (rad/s), NaN likewise.
    crossings : tuple of dict
        Every zero of ``sigma(r)``: ``radius_m``, ``whirl_rad_s``, ``stable``.
    curve : pandas.DataFrame
        The scan, see :func:`growth_rates`.
    message : str
        One-sentence summary.
    marginal_whirl_rad_s : tuple of float
        Frequencies (rad/s) of every mode whose self-consistent growth rate
        is zero at the predicted radius (to :data:`MARGINAL_RTOL`).  More
        than one means the radius is shared by several modes (e.g. identical
        bearings whose loop energy balance does not depend on frequency):
        equivalent linearisation cannot tell which mode the rotor settles
        on, nor whether that cycle is stable against the others;
        :func:`foilcoeffs.adapters.whirl_hb.limit_cycles` can (autonomous
        MHB with Floquet stability), and so can a time simulation.
    """

    status: str
    radius_m: float
    whirl_rad_s: float
    crossings: tuple
    curve: pd.DataFrame
    message: str
    marginal_whirl_rad_s: tuple = ()


#: A growth rate counts as zero (neutral motion) when ``|sigma| <= NEUTRAL_RTOL * |whirl|``:
#: far above eigenvalue rounding (~1e-16 relative) and far below any physical damping
#: ratio, so an undamped stuck rotor reports neutral instead of a 1e-47 "growth".
NEUTRAL_RTOL = 1e-9

#: A mode counts as marginal at the predicted radius when its growth rate
#: is below this fraction of its frequency (the crossing is found to 1e-6
#: in radius; the growth-rate slope there is O(1e-2) of the frequency).
MARGINAL_RTOL = 1e-4


def _undamped_frequencies(rotor, radius):
    """Natural frequencies (rad/s) of the symmetric stiffness at ``radius`` (supports at 1 Hz).

    Starting points for modes that are overdamped when their supports are
    evaluated at a much lower whirl frequency (the loss stiffness ``C w`` is
    frequency independent, so ``C = D / w`` is large there).
    """
    c, k = rotor.matrices_at(1.0, np.atleast_1d(radius))
    w2 = np.linalg.eigvals(np.linalg.solve(rotor.mass, 0.5 * (k[0] + k[0].T))).real
    return np.sqrt(w2[w2 > 0])


def _marginal_modes(rotor, radius, whirl):
    """Frequencies (rad/s) of the modes with zero self-consistent growth at ``radius``.

    Every mode is a per-mode fixed point ``w_j = Im(lambda_j)`` (it sees its
    supports at its own frequency), but which fixed point an eigenvalue
    reaches depends on the starting frequency; so the modes are solved from
    the predicted whirl and again from each mode frequency found there and
    from each undamped natural frequency, and every marginal fixed point of
    every run is kept (once).  Keeping only
    the one nearest each start missed one of three marginal modes of the
    flexible validation rotor.
    """
    found = []
    lam0 = mode_eigenvalues(rotor, radius, omega_guess_rad_s=whirl)
    starts = list(lam0.imag[np.isfinite(lam0)]) + list(_undamped_frequencies(rotor, radius))
    runs = [lam0] + [mode_eigenvalues(rotor, radius, omega_guess_rad_s=float(w)) for w in starts]
    for lam in runs:
        for v in lam[np.isfinite(lam)]:
            if abs(v.real) <= MARGINAL_RTOL * abs(v.imag) and all(
                    abs(v.imag - f) > 1e-6 * abs(f) for f in found):
                found.append(float(v.imag))
    return tuple(sorted(found))


def _default_radii(rotor: SupportedRotor, n: int):
    rings = [s for s in rotor.supports if not isinstance(s, Support)]
    if not rings or not all(isinstance(s, BumpRing) for s in rings):
        raise ParameterError("radii_m is needed unless every amplitude-dependent support is a BumpRing")
    lo = 0.2 * min(s.stick_radius_m for s in rings)
    hi = 0.995 * min(s.liftoff_radius_m for s in rings)
    return np.geomspace(lo, hi, n)


def predict_limit_cycle(rotor: SupportedRotor, radii_m=None, *, n_radii: int = 120,
                        omega_guess_rad_s=None) -> LimitCyclePrediction:
    """Predict the limit-cycle whirl radius and frequency by equivalent linearisation.

    Parameters
    ----------
    rotor : SupportedRotor
        Rotor on amplitude-dependent supports with cross coupling (N/m).
    radii_m : array_like, optional
        Scan grid of whirl radii (m), increasing; default: ``n_radii`` points
        from 0.2 x the smallest ring stick radius to 0.995 x the smallest
        lift-off radius.
    n_radii : int
        Points of the default grid.
    omega_guess_rad_s : float, optional
        Starting whirl frequency (rad/s).

    Returns
    -------
    LimitCyclePrediction

    Examples
    --------
    >>> rot = validation_rotor(1e6)                 # two 4-bump rings, k_xy = 1 MN/m
    >>> pred = predict_limit_cycle(rot)
    >>> pred.status, round(pred.radius_m * 1e6, 1)   # whirl radius in um
    ('limit_cycle', 4.0)
    """
    r = _default_radii(rotor, _v.integer("n_radii", n_radii, low=2)) if radii_m is None else \
        _v.axis("radii_m", radii_m, unit="m", low=0.0, low_open=True, min_len=2)
    curve = growth_rates(rotor, r, omega_guess_rad_s=omega_guess_rad_s)
    if not curve.converged.all():
        bad = ~curve.converged.to_numpy(bool)
        warnings.warn(ConvergenceWarning(
            f"predict_limit_cycle: the whirl-frequency fixed point did not converge at "
            f"{int(bad.sum())} of {bad.size} radii (first {float(r[bad][0]):.4g} m); their growth "
            "rates are used as they are: see curve.converged"), stacklevel=2)
    s = curve.growth_rate.to_numpy()
    w = curve.whirl_rad_s.to_numpy()
    sign = np.where(np.abs(s) <= NEUTRAL_RTOL * np.abs(w), 0.0, np.sign(s))
    # Crossings are between consecutive radii of opposite, non-neutral growth.
    nz = np.flatnonzero(np.isfinite(s) & (sign != 0.0))
    crossings = []
    for i, j in zip(nz[:-1], nz[1:]):
        if sign[i] == sign[j]:
            continue
        def sigma(x, wi=w[i]):
            return float(growth_rates(rotor, [x], omega_guess_rad_s=wi).growth_rate.iloc[0])
        rc = brentq(sigma, r[i], r[j], xtol=1e-6 * r[i], rtol=1e-10)
        wc = float(growth_rates(rotor, [rc], omega_guess_rad_s=w[i]).whirl_rad_s.iloc[0])
        crossings.append({"radius_m": rc, "whirl_rad_s": wc, "stable": bool(sign[i] > 0)})
    span = f"{r[0]:.3g} to {r[-1]:.3g} m"
    if not crossings:
        if sign[0] > 0:
            return LimitCyclePrediction("unstable_to_liftoff", np.nan, np.nan, (), curve,
                                        f"no limit cycle: the whirl grows at every radius from {span} "
                                        "(up to lift-off for the default grid)")
        if sign[0] == 0.0:
            neutral = sign == 0.0
            upto = r[np.argmin(neutral)] if not neutral.all() else None
            tail = "" if upto is None else (
                f"; it {'grows' if sign[np.argmin(neutral)] > 0 else 'decays'} from {upto:.3g} m")
            return LimitCyclePrediction("neutral", np.nan, np.nan, (), curve,
                                        f"no limit cycle: the small whirl neither grows nor decays "
                                        f"(|growth rate| <= {NEUTRAL_RTOL:g} x whirl frequency) "
                                        f"over {span}{tail}")
        return LimitCyclePrediction("stable", np.nan, np.nan, (), curve,
                                    f"no limit cycle: the whirl decays at every radius from {span}")
    first = crossings[0]
    if first["stable"]:
        marginal = _marginal_modes(rotor, first["radius_m"], first["whirl_rad_s"])
        msg = f"limit cycle at radius {first['radius_m']:.4g} m, whirl {first['whirl_rad_s']:.4g} rad/s"
        if len(marginal) > 1:
            msg += (f"; {len(marginal)} modes are marginal at this radius (whirl "
                    + ", ".join(f"{w:.4g}" for w in marginal) + " rad/s): equivalent linearisation cannot tell which cycle attracts; "
                    "foilcoeffs.adapters.whirl_hb.limit_cycles decides it (every bump nonlinear, "
                    "Floquet stability of each cycle)")
        return LimitCyclePrediction("limit_cycle", first["radius_m"], first["whirl_rad_s"], tuple(crossings),
                                    curve, msg, marginal)
    return LimitCyclePrediction("stable_at_small_radius", np.nan, np.nan, tuple(crossings), curve,
                                f"small whirl decays; it grows above {first['radius_m']:.4g} m")


def validation_rotor(k_xy_n_per_m: float, *, model: BumpModel | None = None, disk_mass_kg: float = 15.0,
                     shaft_stiffness_n_per_m: float | None = None, journal_mass_kg: float = 0.0,
                     static_load_n: float = 100.0, n_bumps: int = 4) -> SupportedRotor:
    """Jeffcott rotor on two bump rings with cross coupling ``k_xy`` at both bearings.

    Parameters
    ----------
    k_xy_n_per_m : float
        Destabilising cross-coupled stiffness at each bearing (N/m).
    model : BumpModel, optional
        Bump parameters (default :meth:`BumpModel.swanson2006`).
    disk_mass_kg : float
        Disk mass (kg).
    shaft_stiffness_n_per_m : float or None
        Shaft stiffness (N/m); None for a rigid rotor.
    journal_mass_kg : float
        Mass at each journal (kg).
    static_load_n : float
        Per-bump midpoint force at vanishing whirl (N).
    n_bumps : int
        Bumps per ring.
    """
    _v.scalar("k_xy_n_per_m", k_xy_n_per_m, unit="N/m")
    _v.scalar("static_load_n", static_load_n, low=0.0, low_open=True, unit="N")
    model = model or BumpModel.swanson2006()
    r = jeffcott_rotor(disk_mass_kg, shaft_stiffness_n_per_m, journal_mass_kg=journal_mass_kg)
    rings = [BumpRing(r.support_dofs[b], model, static_load_n, n_bumps, name=b) for b in ("A", "B")]
    # One k_xy per bearing; on the rigid rotor both act on the same (x, y) pair and add.
    kxy = cross_coupling(r.dof_names, [r.support_dofs[b] for b in ("A", "B")], k_xy_n_per_m)
    return r.supported(rings, cross_stiffness=kxy, name=f"jeffcott_kxy_{k_xy_n_per_m:g}")
