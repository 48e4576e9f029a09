"""Frequency-consistent Campbell diagrams and critical speeds of rotors on bump-foil supports.

:func:`campbell` follows the frequency-consistent modes of
:func:`~foilcoeffs.adapters.modal.consistent_modes` over rotor speed (each
speed seeded by the previous speed's eigenvalues and shapes, so a column of
the result is one mode across crossings).  :func:`critical_speeds` finds the
speeds at which a mode's consistent whirl frequency equals the rotor speed:
a consistent Campbell diagram on a geometric speed grid brackets each sign
change of ``omega_j(Omega) - Omega`` and Brent's method refines it (a working
replacement for ROSS's ``run_critical_speed``).  ``system`` is anything
:mod:`~foilcoeffs.adapters.modal` accepts.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from foilcoeffs import _validate as _v
from foilcoeffs.errors import ConvergenceWarning, FoilcoeffsError, ParameterError

from .modal import FREQUENCY_RTOL, MAX_ITERATIONS, consistent_modes

__all__ = ["CampbellResult", "campbell", "critical_speeds"]


@dataclass(frozen=True)
class CampbellResult:
    """Frequency-consistent modes over rotor speed; arrays shaped (n_speeds, n_modes).

    Mode ``j`` at one speed continues mode ``j`` of the previous speed (its
    eigenvalue seeds the iteration), so a column follows one mode across
    crossings; entries of modes that failed are NaN with ``converged`` False.
    """

    speeds_rad_s: np.ndarray
    results: tuple

    def _grid(self, attr, fill=np.nan):
        n = max(len(r.modes) for r in self.results)
        out = np.full((len(self.results), n), fill, dtype=float if attr != "eigenvalue" else complex)
        for i, r in enumerate(self.results):
            for j, m in enumerate(r.modes):
                out[i, j] = getattr(m, attr) if m.converged or attr == "converged" else fill
        return out

    @property
    def frequency_rad_s(self):
        """Whirl frequencies (rad/s)."""
        return self._grid("frequency_rad_s")

    @property
    def damping_ratio(self):
        """(dimensionless)."""
        return self._grid("damping_ratio")

    @property
    def log_dec(self):
        """(dimensionless)."""
        return self._grid("log_dec")

    @property
    def converged(self):
        """Convergence flags."""
        return self._grid("converged", fill=0.0).astype(bool)


def campbell(system, speeds_rad_s, *, n_modes=None, frequency_guess_rad_s=None, amplitude_m=None,
             rtol=FREQUENCY_RTOL, max_iterations=MAX_ITERATIONS):
    """Frequency-consistent Campbell diagram: modes tracked over rotor speed.

    Parameters
    ----------
    system : SupportedRotor, ross.Rotor or callable
        See the module docstring.
    speeds_rad_s : array_like
        Rotor speeds (rad/s), >= 0.
    n_modes : int, optional
        Modes to follow (the lowest at the first speed); as in
        :func:`consistent_modes` (default: up to 6; more than the system has raise).
    frequency_guess_rad_s : float, optional
        Starting-solve frequency at the first speed (rad/s); default that speed.
    amplitude_m, rtol, max_iterations
        As in :func:`consistent_modes`.

    Returns
    -------
    CampbellResult
    """
    speeds = _v.array("speeds_rad_s", speeds_rad_s, unit="rad/s").ravel()
    if speeds.size == 0:
        raise ParameterError("speeds_rad_s is empty; allowed: one or more speeds (rad/s)")
    results = []
    starts = None
    for s in speeds:
        r = consistent_modes(system, s, n_modes=n_modes, frequency_guess_rad_s=frequency_guess_rad_s,
                             amplitude_m=amplitude_m, starts=starts, rtol=rtol, max_iterations=max_iterations)
        results.append(r)
        starts = [(m.eigenvalue, m.shape) for m in r.modes]
    return CampbellResult(speeds, tuple(results))


def critical_speeds(system, speed_range_rad_s, *, n_modes=None, n_grid=25, amplitude_m=None,
                    rtol=FREQUENCY_RTOL, xtol_rad_s=1e-6):
    """Speeds at which a frequency-consistent whirl frequency equals the rotor speed.

    At a critical speed ``Omega_c`` the mode whirls at ``Omega_c``, so its
    supports are evaluated at the rotor speed there: the same definition as
    ROSS's ``run_critical_speed``, solved robustly: a consistent Campbell
    diagram on ``n_grid`` speeds brackets each sign change of
    ``omega_j(Omega) - Omega`` and Brent's method refines it.

    Parameters
    ----------
    system : SupportedRotor, ross.Rotor or callable
        See the module docstring.
    speed_range_rad_s : (float, float)
        Speed interval searched (rad/s), ``0 < lo < hi``.
    n_modes : int, optional
        Modes followed, as in :func:`campbell`.
    n_grid : int
        Geometric speed grid used for bracketing (>= 2).
    amplitude_m, rtol
        As in :func:`consistent_modes`.
    xtol_rad_s : float
        Absolute tolerance of the root (rad/s).

    Returns
    -------
    list of dict
        One per crossing, sorted by speed: ``speed_rad_s``, ``mode`` (column
        of the Campbell diagram), ``damping_ratio``, ``log_dec`` (of the mode at
        that speed, supports at ``speed_rad_s``).
    """
    from scipy.optimize import brentq
    rng = _v.array("speed_range_rad_s", speed_range_rad_s, unit="rad/s")
    if rng.shape != (2,):
        _v.fail("speed_range_rad_s", repr(speed_range_rad_s), "a pair (lo, hi) rad/s with 0 < lo < hi")
    lo, hi = (float(v) for v in rng)
    if not (0.0 < lo < hi and np.isfinite(hi)):
        raise ParameterError(f"speed_range_rad_s = {speed_range_rad_s!r}; allowed: 0 < lo < hi rad/s")
    n_grid = _v.integer("n_grid", n_grid, low=2)
    xtol_rad_s = _v.scalar("xtol_rad_s", xtol_rad_s, low=0.0, low_open=True, unit="rad/s")
    grid = np.geomspace(lo, hi, n_grid)
    cb = campbell(system, grid, n_modes=n_modes, amplitude_m=amplitude_m, rtol=rtol)
    lost = ~cb.converged
    if lost.any():
        i, j = (int(v) for v in np.argwhere(lost)[0])
        warnings.warn(ConvergenceWarning(
            f"critical_speeds: {int(lost.sum())} of {lost.size} (speed, mode) points of the bracketing "
            f"grid did not converge (first: mode {j} at {float(grid[i])!r} rad/s: "
            f"{cb.results[i].modes[j].message if j < len(cb.results[i].modes) else 'mode missing'}); "
            "a crossing inside them is not searched and may be missing"), stacklevel=2)
    out = []
    for j in range(cb.frequency_rad_s.shape[1]):
        g = cb.frequency_rad_s[:, j] - grid
        for i in np.nonzero(np.isfinite(g[:-1]) & np.isfinite(g[1:]) & (np.sign(g[:-1]) != np.sign(g[1:])))[0]:
            start = (cb.results[i].modes[j].eigenvalue, cb.results[i].modes[j].shape)

            def mode_at(s, start=start):
                return consistent_modes(system, s, starts=[start], amplitude_m=amplitude_m, rtol=rtol).modes[0]

            def f(s):
                m = mode_at(s)
                if not m.converged:
                    raise FoilcoeffsError(f"mode {j} not converged at speed {s!r} rad/s: {m.message}")
                return m.frequency_rad_s - s
            sc = brentq(f, grid[i], grid[i + 1], xtol=xtol_rad_s)
            m = mode_at(sc)
            out.append({"speed_rad_s": sc, "mode": j, "damping_ratio": m.damping_ratio, "log_dec": m.log_dec})
    return sorted(out, key=lambda d: d["speed_rad_s"])
