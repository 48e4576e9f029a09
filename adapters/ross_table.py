"""ROSS bearings that evaluate a coefficient table at the frequency ROSS asks for.

``ross.BearingElement`` stores coefficients at a list of speeds and
interpolates between them.  :func:`table_bearing` instead answers every
``K(frequency)`` / ``C(frequency)`` call with ``table.lookup`` at
``frequency / (2 pi)`` Hz: no interpolation over speed at all, so it agrees
with the table at any frequency in range, and the frequency-consistent
analyses of :mod:`~foilcoeffs.adapters.modal` (which call ``rotor.K(omega)``
and ``rotor.C(omega)`` at each mode's whirl frequency) get the table's own
numbers.  The element's ``kxx ... cyy`` arrays (what ROSS plots) hold the
table at its frequency nodes.

A frequency outside the table raises :class:`~foilcoeffs.errors.OutOfRangeError`
naming the frequency and the range; in particular ROSS's
``run_critical_speed`` (which starts with ``run_modal(0)``) and
``run_modal(0)`` raise it: use :func:`foilcoeffs.adapters.campbell.critical_speeds`.
Saving the rotor is refused (:class:`~foilcoeffs.adapters.ross_bearing.RefuseSave`).

Station loads: the isotropic route takes one equivalent bump's static load
(N); the ring route (``angle_rad``) takes one static load per station,
e.g. the per-bump loads of a bearing-structure static equilibrium solved
for the bearing's static load (ROSS ``run_static``), passed as
``static_load_n`` with the matching ``angle_rad``.
"""

from __future__ import annotations

import numpy as np

from foilcoeffs.errors import OutOfRangeError, ParameterError

from .ross_bearing import COEFFICIENT_NAMES, RefuseSave, bearing_element, coefficient_arrays
from .ross_providers import table_route_provider

__all__ = ["table_bearing", "TableEvaluator"]


class TableEvaluator:
    """``speed -> (K, C)`` from a provider, with a range check and a one-entry cache.

    Parameters
    ----------
    provider : callable
        ``provider(frequency_hz) -> (K (N/m), C (N*s/m))``, 2x2.
    speed_range_rad_s : (float, float)
        Frequencies (rad/s) at which the provider may be evaluated.
    """

    def __init__(self, provider, speed_range_rad_s):
        self.provider = provider
        self.lo, self.hi = (float(v) for v in speed_range_rad_s)
        self.calls = 0
        self._last = None

    def matrices(self, speed):
        """``(K, C)`` at ``speed`` (rad/s), evaluated at ``speed / (2 pi)`` Hz."""
        w = float(speed)
        if self._last is not None and self._last[0] == w:
            return self._last[1]
        if not (self.lo <= w <= self.hi):
            raise OutOfRangeError(
                f"bearing asked at frequency {w!r} rad/s ({w / (2 * np.pi)!r} Hz), outside the table's "
                f"range [{self.lo!r}, {self.hi!r}] rad/s; ROSS's run_modal(0) and run_critical_speed "
                "evaluate bearings at speed 0: use foilcoeffs.adapters.modal.consistent_modes / "
                "foilcoeffs.adapters.campbell.critical_speeds")
        k, c = self.provider(w / (2.0 * np.pi))
        self.calls += 1
        self._last = (w, (np.asarray(k, dtype=float), np.asarray(c, dtype=float)))
        return self._last[1]


class _Coefficient:
    """One coefficient (e.g. ``cxx``) as ROSS calls it: ``coef(speed)``."""

    def __init__(self, evaluator, name):
        self.evaluator = evaluator
        self.name = name
        self.which, self.row, self.col = COEFFICIENT_NAMES[name]

    def __call__(self, speed):
        s = np.asarray(speed, dtype=float)
        if s.ndim == 0:
            k, c = self.evaluator.matrices(float(s))
            return np.float64((k if self.which == "K" else c)[self.row, self.col])
        return np.array([self(v) for v in s.ravel()]).reshape(s.shape)


def table_bearing(n, table, static_load_n, amplitude_m, *, angle_rad=None, lookup_kwargs=None,
                  speed_range_rad_s=None, tag=None, n_link=None, **kwargs):
    """A ``ross.BearingElement`` whose K and C come from the table at every frequency.

    Parameters
    ----------
    n : int
        Rotor node of the bearing.
    table : foilcoeffs.tables.table.CoefficientTable
        Coefficient table (``frequency_hz`` axis in Hz).
    static_load_n : float or array_like, shape (N,)
        Static (mean) bump force (N): of the equivalent bump, or of each
        station when ``angle_rad`` is given.
    amplitude_m : float or array_like, shape (N,)
        Vibration amplitude (m), likewise.
    angle_rad : array_like, shape (N,), optional
        Station angles (rad) from x towards y (ring route,
        ``foilcoeffs.tables.bearing.support_matrices``); None: one equivalent
        bump per axis (``table.lookup``).
    lookup_kwargs : dict, optional
        Passed to ``table.lookup`` (isotropic route only; the ring route
        raises if given, as ``support_matrices`` takes none).
    speed_range_rad_s : (float, float), optional
        Frequencies (rad/s) the element answers; default the table's range
        ``2 pi [f_min, f_max]``.  Must lie inside it.
    tag, n_link, **kwargs
        Passed to ``ross.BearingElement``.

    Returns
    -------
    ross.BearingElement
        With an extra attribute ``foilcoeffs_evaluator`` (:class:`TableEvaluator`).
    """
    fmin, fmax = float(table.frequency_hz[0]), float(table.frequency_hz[-1])
    full = (2 * np.pi * fmin, 2 * np.pi * fmax)
    if speed_range_rad_s is None:
        rng = full
    else:
        rng = tuple(float(v) for v in speed_range_rad_s)
        if not (full[0] <= rng[0] < rng[1] <= full[1] * (1 + 1e-12)):
            raise ParameterError(f"speed_range_rad_s = {speed_range_rad_s!r} rad/s; allowed: "
                                 f"lo < hi inside the table's range [{full[0]!r}, {full[1]!r}] rad/s")
    provider = table_route_provider(table, static_load_n, amplitude_m, angle_rad, lookup_kwargs)
    nodes = 2 * np.pi * np.asarray(table.frequency_hz, dtype=float)
    nodes = nodes[(nodes >= rng[0]) & (nodes <= rng[1])]
    if nodes.size < 2:
        nodes = np.array(rng)
    elem = bearing_element(n, coefficient_arrays(provider, nodes), tag=tag, n_link=n_link, **kwargs)
    ev = TableEvaluator(provider, rng)
    for name in COEFFICIENT_NAMES:
        setattr(elem, f"{name}_interpolated", _Coefficient(ev, name))
    elem.foilcoeffs_evaluator = ev
    elem.save = RefuseSave("it evaluates a foilcoeffs table at every frequency, and ROSS's file format "
                           "holds only coefficient arrays over speed")
    return elem
