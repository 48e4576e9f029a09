"""The nonlinear truth beside the equivalent-linear resonance check.

The self-consistent linearisation of :mod:`.resonance` keeps one harmonic
and amplitude-driven coefficients; it is the fast first look.  This module
answers the same question by multi-harmonic balance with every bump
nonlinear (:mod:`foilcoeffs.solvers.rotor_hb`): a natural sweep on the
user's frequencies (for the point-by-point comparison) and a
pseudo-arclength sweep over their span (for the true peak, the folds and
the jumps), each point with its Floquet stability.  Every frequency where
the linear answer differs from the MHB one by more than
:data:`FLAG_RTOL` is flagged, so the linearisation's validity is shown,
not assumed.

Amplitudes compared: the largest tip amplitude (half peak-to-peak) of any
bump, which is what the linearisation's support amplitude means.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd

from foilcoeffs import ConvergenceError, ConvergenceWarning, HarmonicSettings
from foilcoeffs import _validate as _v
from foilcoeffs.solvers.rotor_continuation import RotorSweep, rotor_arclength, rotor_sweep
from foilcoeffs.solvers.rotor_system import Excitation, RotorSystem

__all__ = ["NonlinearCheck", "nonlinear_check", "FLAG_RTOL", "CHECK_HARMONICS"]

#: Relative difference of linear and MHB amplitude above which a frequency is flagged.
FLAG_RTOL = 0.03

#: Harmonics of the reference MHB: at Swanson's 100 N / 19 N case 4 harmonics
#: are 0.8 % off time integration near 310-320 rad/s, 8 agree to 0.03 %.
CHECK_HARMONICS = 8


@dataclass(frozen=True)
class NonlinearCheck:
    """MHB answer beside the equivalent-linear one.

    Attributes
    ----------
    comparison : pandas.DataFrame
        One row per requested frequency: ``omega`` (rad/s),
        ``linear_amplitude`` (largest attracting self-consistent amplitude, m),
        ``linear_solutions`` (how many), ``mhb_amplitude`` (m),
        ``mhb_stable``, ``mhb_lift_off``, ``mhb_converged``, ``mhb_history_dependent``
        (some bumps stuck while others slide: the answer depends on how the
        point was reached, see ``RotorHBResult.history_dependent``),
        ``relative_error`` (linear / MHB - 1; NaN where either is missing),
        ``flagged`` (``|relative_error| > FLAG_RTOL``, or the linear answer is
        missing while MHB has one, or the MHB point did not converge).
    curve : pandas.DataFrame
        The arclength curve: ``omega``, ``amplitude`` (m), ``stable``,
        ``lift_off``, ``max_multiplier``, ``converged``.
    peak_amplitude, peak_omega : float
        Largest stable MHB amplitude on the curve (m) and its frequency (rad/s).
    linear_peak_amplitude, linear_peak_omega : float
        The linearisation's peak (m, rad/s) over the requested frequencies.
    folds : tuple of float
        MHB fold frequencies (rad/s): between a pair the response jumps.
    lift_off_omegas : ndarray
        Requested frequencies where some bump lifts off on the MHB answer (rad/s).
    harmonics : int
    complete : bool
        The arclength sweep covered the span.
    """

    comparison: pd.DataFrame
    curve: pd.DataFrame
    peak_amplitude: float
    peak_omega: float
    linear_peak_amplitude: float
    linear_peak_omega: float
    folds: tuple
    lift_off_omegas: np.ndarray
    harmonics: int
    complete: bool

    @property
    def peak_error(self) -> float:
        """Linear peak amplitude over the MHB one, minus 1 (dimensionless); NaN if either is
        missing or the MHB peak is zero."""
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.float64(self.linear_peak_amplitude) / np.float64(self.peak_amplitude) - 1.0
        return float(r) if np.isfinite(r) else float("nan")

    @property
    def flagged_omegas(self) -> np.ndarray:
        """Frequencies where the linearisation is not within :data:`FLAG_RTOL` (rad/s)."""
        return self.comparison.omega[self.comparison.flagged].to_numpy()

    @property
    def unstable_omega_range(self):
        """Smallest and largest frequency of unstable curve points (rad/s), or None."""
        c = self.curve[~self.curve.stable & self.curve.converged]
        return None if c.empty else (float(c.omega.min()), float(c.omega.max()))

    def summary(self) -> str:
        """Two sentences: the MHB answer and how far the linearisation is from it."""
        if np.isfinite(self.peak_amplitude):
            s = (f"MHB ({self.harmonics} harmonics): peak {self.peak_amplitude * 1e6:.4g} um at "
                 f"{self.peak_omega:.4g} rad/s")
        else:
            s = f"MHB ({self.harmonics} harmonics): no stable converged point, so no peak"
        if not self.complete:
            s += " (the arclength curve did not cover the span)"
        if self.folds:
            s += "; folds at " + ", ".join(f"{w:.4g}" for w in self.folds) + " rad/s (jumps)"
        if self.lift_off_omegas.size:
            s += f"; lift-off at {self.lift_off_omegas.size} of the frequencies"
        missing = int(self.comparison.linear_amplitude.isna().sum())
        if np.isfinite(self.linear_peak_amplitude):
            s += (f". Linearisation: peak {self.linear_peak_amplitude * 1e6:.4g} um at "
                  f"{self.linear_peak_omega:.4g} rad/s")
            s += f" ({100 * self.peak_error:+.1f} %)" if np.isfinite(self.peak_error) else ""
        else:
            s += ". Linearisation: no peak"
        if missing:
            s += (f", with no attracting amplitude inside its scan at {missing} of the frequencies "
                  "(its peak may lie there, beyond lift-off or the grid)")
        s += (f"; {int(self.comparison.flagged.sum())} of {len(self.comparison)} frequencies differ "
              f"by more than {100 * FLAG_RTOL:g} %.")
        return s


def _max_bump_amplitude(res):
    return res.bump_amplitude.max(axis=1)


def nonlinear_check(system: RotorSystem, excitation: Excitation, omega, linear_sweep: pd.DataFrame,
                    *, harmonics: int = CHECK_HARMONICS, samples: int = 256,
                    max_step: float = 0.02) -> NonlinearCheck:
    """Compare a self-consistent linear sweep with MHB on the same system.

    Parameters
    ----------
    system : RotorSystem
        The structure with its nonlinear bumps.
    excitation : Excitation
        The same forcing as the linear sweep (synchronous if unbalance).
    omega : array_like, shape (nw,)
        The linear sweep's frequencies (rad/s); the arclength curve spans their
        smallest to largest.
    linear_sweep : pandas.DataFrame
        ``ForcedResponse.sweep`` (columns ``omega``, ``amplitude_max``, ``n_solutions``).
    harmonics, samples : int
        Of the reference MHB.
    max_step : float
        Largest arclength step of the curve (scaled units).

    Returns
    -------
    NonlinearCheck
    """
    w = np.atleast_1d(_v.array("omega", omega, low=0.0, low_open=True, unit="rad/s",
                               allow_empty=False, ndim=None)).ravel()
    if len(linear_sweep) != w.size:
        _v.fail("linear_sweep", f"a table of {len(linear_sweep)} rows",
                f"one row per frequency of omega ({w.size})")
    st = HarmonicSettings(harmonics=harmonics, samples=samples)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)   # flagged in the table instead
        pts: RotorSweep = rotor_sweep(system, excitation, w, settings=st)
    a_mhb = _max_bump_amplitude(pts.result)
    a_lin = linear_sweep.amplitude_max.to_numpy()
    with np.errstate(invalid="ignore", divide="ignore"):
        err = a_lin / a_mhb - 1.0
    conv = pts.result.converged
    err = np.where(conv, err, np.nan)
    flagged = ~conv | (np.abs(err) > FLAG_RTOL) | (np.isnan(a_lin) & conv)
    comp = pd.DataFrame({"omega": w, "linear_amplitude": a_lin,
                         "linear_solutions": linear_sweep.n_solutions.to_numpy(),
                         "mhb_amplitude": a_mhb, "mhb_stable": pts.stable,
                         "mhb_lift_off": pts.result.lift_off.any(axis=1), "mhb_converged": conv,
                         "mhb_history_dependent": pts.result.history_dependent,
                         "relative_error": err, "flagged": flagged})
    arc = None
    if w.size >= 2 and w.max() > w.min():
        try:
            arc = rotor_arclength(system, excitation, float(w.min()), float(w.max()), settings=st,
                                  max_step=max_step)
        except ConvergenceError as exc:       # no converged start: keep the flagged points
            warnings.warn(ConvergenceWarning(
                f"nonlinear_check: no arclength curve ({exc}); folds were not searched, the "
                "peak is taken from the converged stable points and complete=False"), stacklevel=2)
    if arc is not None:
        curve = pd.DataFrame({"omega": arc.result.omega, "amplitude": _max_bump_amplitude(arc.result),
                              "stable": arc.stable, "lift_off": arc.result.lift_off.any(axis=1),
                              "max_multiplier": arc.floquet.max_modulus,
                              "converged": arc.result.converged})
        folds, complete = arc.folds, arc.complete
    else:
        curve = pd.DataFrame({"omega": w, "amplitude": a_mhb, "stable": pts.stable,
                              "lift_off": comp.mhb_lift_off, "max_multiplier": pts.floquet.max_modulus,
                              "converged": conv})
        folds, complete = (), not (w.size >= 2 and w.max() > w.min())
    good = curve[curve.stable & curve.converged]
    # The point sweep can hold a higher stable point than the curve's samples.
    cand = pd.concat([good[["omega", "amplitude"]],
                      comp[comp.mhb_stable & comp.mhb_converged].rename(
                          columns={"mhb_amplitude": "amplitude"})[["omega", "amplitude"]]])
    if cand.empty:
        pk_a, pk_w = np.nan, np.nan
    else:
        i = int(np.argmax(cand.amplitude.to_numpy()))
        pk_a, pk_w = float(cand.amplitude.iloc[i]), float(cand.omega.iloc[i])
    if np.isfinite(a_lin).any():
        j = int(np.nanargmax(a_lin))
        lin_a, lin_w = float(a_lin[j]), float(w[j])
    else:
        lin_a, lin_w = np.nan, np.nan
    return NonlinearCheck(comp, curve, pk_a, pk_w, lin_a, lin_w, tuple(folds),
                          w[comp.mhb_lift_off.to_numpy()], harmonics, complete)
