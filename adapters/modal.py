"""Frequency-consistent eigenanalysis of rotors on bump-foil supports.

A bump's stiffness is rate-independent and its damping goes as ``1/omega``
(``C omega`` is a loss stiffness that does not depend on frequency), so the
damping a mode sees depends on *its own* whirl frequency, not on the rotor
speed.  ROSS (``run_modal``) and a state-space model assembled at one
frequency evaluate every support at one frequency for all modes.  Here each
mode ``j`` is solved with its own coefficients::

    det(lambda^2 M + lambda (C(omega) + Omega G) + K(omega)) = 0,   omega = |Im lambda|

by the fixed point ``omega_{k+1} = |Im lambda_j(omega_k)|`` (the
eigenvalue tracked by nearest distance), iterated until
``|omega_{k+1} - omega_k| <= rtol * omega_k``.  Each mode carries its
iterations, a convergence flag and a message (a whirl frequency outside the
coefficient table, for example, is reported, never clipped).

Systems accepted everywhere below (``system``):

* a :class:`~foilcoeffs.adapters.statespace.SupportedRotor` (its supports
  evaluated at ``omega / (2 pi)`` Hz and one support amplitude);
* a ``ross.Rotor``: ``rotor.M(omega)``, ``rotor.K(omega)``,
  ``rotor.C(omega) + Omega rotor.G()``; its bearings should evaluate the
  table at the frequency asked (:func:`~foilcoeffs.adapters.ross_bearing.bearing_from_table`
  with ``evaluation="table"``);
* a :class:`~foilcoeffs.adapters.stations.LinearSystem` (bump stations of a
  SupportedRotor or of a ROSS rotor) with ``amplitude_m``: each mode is then
  amplitude-consistent as well, every station at its share of the mode's
  amplitude (the most-moving station at ``amplitude_m``);
* any callable ``matrices(omega_rad_s, speed_rad_s) -> (M, C, K)`` with ``C``
  already including ``Omega G``.

Built on it: :mod:`~foilcoeffs.adapters.campbell` (:func:`campbell`, modes
over speed tracked by continuation, and :func:`critical_speeds`, a working
replacement for ROSS's ``run_critical_speed``) and
:mod:`~foilcoeffs.adapters.modal_checks` (two independent cross-checks: a
determinant root and a time-domain decay).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from foilcoeffs import _validate as _v
from foilcoeffs.errors import FoilcoeffsError, ParameterError

from .limitcycle import NEUTRAL_RTOL
from .stations import LinearSystem
from .statespace import SupportedRotor

__all__ = ["ConsistentMode", "ModalResult", "system_matrices", "eigen", "consistent_modes",
           "log_dec", "FREQUENCY_RTOL", "MAX_ITERATIONS", "NEUTRAL_RTOL",
           "DEFAULT_N_MODES"]

#: Default relative tolerance on a mode's whirl frequency between iterations:
#: far below the 0.1 % at which the table's damping changes by 0.1 %.
FREQUENCY_RTOL = 1e-9
#: Default cap on the per-mode fixed-point iterations; the fixed point
#: contracts by ~(zeta)^2 per step for light damping, so it needs few.
MAX_ITERATIONS = 60
#: Modes computed when ``n_modes`` is not given (fewer if the system has fewer).
DEFAULT_N_MODES = 6
#: Eigenvalues with ``Im lambda`` below this (rad/s) are overdamped or rigid-body (axial,
#: torsional) modes, not whirl modes; ROSS drops |lambda| < 0.1 1/s the same way.
_MIN_WHIRL_RAD_S = 0.1
#: Two converged modes with equal eigenvalues are one mode found twice when their shapes
#: agree to this MAC; below it they are a genuinely repeated eigenvalue (x and y of an
#: isotropic rotor) and both are kept.
_SAME_SHAPE_MAC = 0.99
#: A tracked mode is lost when no eigenvector has a MAC of at least this with its last shape.
_LOST_MAC = 0.5


# -- systems --------------------------------------------------------------------

def system_matrices(system, *, amplitude_m=None):
    """``matrices(omega_rad_s, speed_rad_s) -> (M, C, K)`` for any accepted system.

    Parameters
    ----------
    system : SupportedRotor, ross.Rotor, LinearSystem or callable
        See the module docstring.
    amplitude_m : float, optional
        Tip amplitude (m) at which amplitude-dependent supports of a
        SupportedRotor are evaluated; required when it has any.  For a
        :class:`~foilcoeffs.adapters.stations.LinearSystem` (required): the
        amplitude of the station that moves most in each mode; every other
        station is at its share of it, from the mode shape, iterated with
        the frequency.

    Returns
    -------
    callable
        ``(omega (rad/s), speed (rad/s)) -> (M (kg), C (N*s/m), K (N/m))``.
    """
    if isinstance(system, LinearSystem):
        if amplitude_m is None:
            raise ParameterError("a LinearSystem's stations depend on amplitude: pass amplitude_m (m), the "
                                 "amplitude of the station that moves most in each mode")
        return _ModeScaledStations(system, float(amplitude_m))
    if isinstance(system, SupportedRotor):
        if system.amplitude_dependent and amplitude_m is None:
            raise ParameterError("this rotor's supports depend on the operating point: pass amplitude_m "
                                 "(m), the support tip amplitude at which the modes are evaluated")
        amp = 0.0 if amplitude_m is None else float(amplitude_m)

        def matrices(omega, speed):
            rot = system if speed == system.speed_rad_s else replace(system, speed_rad_s=float(speed))
            c, k = rot.matrices_at(omega / (2.0 * np.pi), [amp])
            return rot.mass, c[0], k[0]
        return matrices
    if all(callable(getattr(system, n, None)) for n in ("M", "K", "C", "G")) and hasattr(system, "bearing_elements"):
        if not system.bearing_elements:
            raise ParameterError("the ROSS rotor has no bearing elements; a frequency-consistent analysis "
                                 "needs the supports whose coefficients depend on frequency")
        g = np.asarray(system.G(), dtype=float)

        def matrices(omega, speed):
            return (np.asarray(system.M(omega), dtype=float),
                    np.asarray(system.C(omega), dtype=float) + speed * g,
                    np.asarray(system.K(omega), dtype=float))
        return matrices
    if callable(system):
        return system
    raise ParameterError(f"system must be a SupportedRotor, a ross.Rotor or a callable "
                         f"(omega_rad_s, speed_rad_s) -> (M, C, K); got {type(system).__name__}")


class _ModeScaledStations:
    """``matrices(omega, speed, shape)`` with every station at its share of the mode's amplitude.

    Station ``s`` is evaluated at ``amplitude_m |d_s . phi_s| / max_r |d_r . phi_r|``
    (``phi`` the mode's displacement shape), so the station that moves most
    is at ``amplitude_m`` and one that does not move is stuck; with no shape
    yet, every station is at ``amplitude_m``.
    """

    uses_shape = True

    def __init__(self, system, amplitude_m):
        if not (np.isfinite(amplitude_m) and amplitude_m > 0):
            raise ParameterError(f"amplitude_m = {amplitude_m!r}; allowed range (0, inf) m")
        self.system = system
        self.amplitude_m = amplitude_m

    def station_amplitudes(self, shape):
        """Amplitude of each station (m) for a mode shape (None: all at ``amplitude_m``)."""
        st = self.system.stations
        if shape is None:
            return np.full(len(st), self.amplitude_m)
        share = np.array([abs(s.direction @ shape[list(s.dofs)]) for s in st])
        return self.amplitude_m * share / share.max()

    def __call__(self, omega, speed, shape=None):
        m, c, k = (np.array(v, dtype=float) for v in self.system.base(speed))
        f_hz = omega / (2.0 * np.pi)
        for s, a in zip(self.system.stations, self.station_amplitudes(shape)):
            kb, cb = s.coefficients(f_hz, float(a))
            dd = np.outer(s.direction, s.direction)
            ii = np.ix_(s.dofs, s.dofs)
            k[ii] += kb * dd
            c[ii] += cb * dd
        return m, c, k


def eigen(m, c, k):
    """Eigenvalues (1/s) and state eigenvectors of ``M q'' + C q' + K q = 0``, ``x = [q; q']``."""
    m = _v.square("M", m, unit="kg")
    n = m.shape[0]
    c = _v.square("C", c, unit="N*s/m", n=n)
    k = _v.square("K", k, unit="N/m", n=n)
    try:
        minv = np.linalg.solve(m, np.eye(n))
    except np.linalg.LinAlgError:
        raise ParameterError(f"M (kg) is singular (smallest singular value "
                             f"{float(np.linalg.svd(m, compute_uv=False).min())!r} kg); expected an "
                             "invertible mass matrix: every DOF needs mass (or inertia)") from None
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ k, -minv @ c]])
    ev, vec = np.linalg.eig(a)
    return ev, vec


def _neutral(lam):
    """True where ``|Re lambda| <= NEUTRAL_RTOL |lambda|``: rounding, not damping (neutral mode)."""
    return np.abs(lam.real) <= NEUTRAL_RTOL * np.abs(lam)


def log_dec(eigenvalue):
    """Logarithmic decrement ``-2 pi Re(lambda) / |Im(lambda)|`` (dimensionless).

    Exactly 0.0 where ``|Re lambda| <= NEUTRAL_RTOL |lambda|`` (the tolerance of
    :mod:`~foilcoeffs.adapters.limitcycle`): an undamped mode (stuck bumps, no
    damper) is neutral, not "unstable" by a rounding residue of 1e-49.
    """
    lam = np.asarray(eigenvalue)
    return np.where(_neutral(lam), 0.0, -2.0 * np.pi * lam.real / np.abs(lam.imag))


def _whirl(ev, vec, n_modes=None):
    keep = ev.imag > _MIN_WHIRL_RAD_S
    ev, vec = ev[keep], vec[:, keep]
    order = np.argsort(ev.imag)
    ev, vec = ev[order], vec[:, order]
    return (ev, vec) if n_modes is None else (ev[:n_modes], vec[:, :n_modes])


# -- results --------------------------------------------------------------------

@dataclass(frozen=True)
class ConsistentMode:
    """One mode whose supports are evaluated at its own whirl frequency.

    Attributes
    ----------
    eigenvalue : complex
        ``lambda`` (1/s), ``Im lambda > 0``.
    evaluated_at_rad_s : float
        Frequency at which the supports were last evaluated (rad/s); equals
        ``Im lambda`` to ``rtol`` when converged.
    iterations : int
        Fixed-point iterations.
    converged : bool
        False if the iteration stopped early (see ``message``).
    message : str
        Why it stopped.
    shape : ndarray
        Displacement part of the eigenvector (complex, unit max modulus).
    """

    eigenvalue: complex
    evaluated_at_rad_s: float
    iterations: int
    converged: bool
    message: str
    shape: np.ndarray

    @property
    def frequency_rad_s(self) -> float:
        """Damped whirl frequency ``Im lambda`` (rad/s)."""
        return float(self.eigenvalue.imag)

    @property
    def damping_ratio(self) -> float:
        """``-Re lambda / |lambda|`` (dimensionless); exactly 0.0 for a neutral mode (see :func:`log_dec`)."""
        lam = np.asarray(self.eigenvalue)
        return 0.0 if _neutral(lam) else float(-self.eigenvalue.real / abs(self.eigenvalue))

    @property
    def log_dec(self) -> float:
        """Logarithmic decrement (dimensionless)."""
        return float(log_dec(self.eigenvalue))


@dataclass(frozen=True)
class ModalResult:
    """Frequency-consistent modes at one rotor speed, lowest whirl frequency first."""

    speed_rad_s: float
    modes: tuple

    def _arr(self, attr):
        return np.array([getattr(m, attr) for m in self.modes])

    @property
    def eigenvalues(self):
        """(1/s)."""
        return self._arr("eigenvalue")

    @property
    def frequency_rad_s(self):
        """Whirl frequencies (rad/s)."""
        return self._arr("frequency_rad_s")

    @property
    def damping_ratio(self):
        """(dimensionless)."""
        return self._arr("damping_ratio")

    @property
    def log_dec(self):
        """(dimensionless)."""
        return self._arr("log_dec")

    @property
    def converged(self):
        """Per-mode convergence flags."""
        return self._arr("converged").astype(bool)

    @property
    def iterations(self):
        """Per-mode iteration counts."""
        return self._arr("iterations").astype(int)


# -- the fixed point -----------------------------------------------------------------

def _mac(a, b):
    """Modal assurance criterion of two complex shapes (0..1)."""
    return np.abs(np.conj(a) @ b) ** 2 / ((np.conj(a) @ a).real * (np.conj(b) @ b).real)


def _pick(ev, q, lam, shape):
    """Index of the eigenvalue continuing ``lam``: the best MAC with ``shape`` (ties,
    within 1e-6, go to the nearest eigenvalue); the nearest one when no shape is
    known yet or no shape resembles it (MAC < 0.5).  Returns (index, best MAC)."""
    dist = np.abs(ev - lam)
    if shape is None:
        return int(np.argmin(dist)), 1.0
    mac = np.array([_mac(shape, q[:, j]) for j in range(ev.size)])
    if mac.max() < _LOST_MAC:
        return int(np.argmin(dist)), float(mac.max())
    best = np.flatnonzero(mac >= mac.max() - 1e-6)
    return int(best[np.argmin(dist[best])]), float(mac.max())


def _iterate(matrices, speed, lam0, rtol, max_iterations, shape0=None):
    """Fixed point of one mode from the starting eigenvalue ``lam0`` (and shape)."""
    lam, omega = complex(lam0), abs(float(np.imag(lam0)))
    shape = shape0
    for it in range(1, max_iterations + 1):
        try:
            mats = matrices(omega, speed, shape) if getattr(matrices, "uses_shape", False) \
                else matrices(omega, speed)
            ev, vec = _whirl(*eigen(*mats))
        except FoilcoeffsError as exc:
            return ConsistentMode(lam, omega, it - 1, False,
                                  f"supports cannot be evaluated at {omega!r} rad/s: {exc}", shape)
        if ev.size == 0:
            return ConsistentMode(lam, omega, it, False, "no whirl mode left (all overdamped)", shape)
        n = vec.shape[0] // 2
        i, mac = _pick(ev, vec[:n], lam, shape)
        if mac < _LOST_MAC:
            return ConsistentMode(lam, omega, it, False,
                                  f"mode lost at evaluation frequency {omega!r} rad/s: no whirl mode has a shape "
                                  f"like it (best MAC {mac:.2f}); it may have become overdamped", shape)
        prev, lam = lam, complex(ev[i])
        q = vec[:n, i]
        shape = q / q[np.argmax(np.abs(q))]
        new = lam.imag
        if abs(new - omega) <= rtol * omega and abs(lam - prev) <= rtol * abs(lam):
            return ConsistentMode(lam, new, it, True, f"converged in {it} iterations", shape)
        omega = new
    return ConsistentMode(lam, omega, max_iterations, False,
                          f"whirl frequency not converged to rtol={rtol} in {max_iterations} iterations", shape)


def _check_run(speed, n_modes, rtol, max_iterations):
    if not np.isfinite(speed) or speed < 0.0:
        raise ParameterError(f"speed_rad_s = {speed!r}; allowed range [0, inf) rad/s")
    if n_modes is not None:
        _v.integer("n_modes", n_modes, low=1)
    _v.scalar("rtol", rtol, low=0.0, high=1.0, low_open=True, high_open=True)
    _v.integer("max_iterations", max_iterations, low=1)


def consistent_modes(system, speed_rad_s, *, n_modes=None, frequency_guess_rad_s=None, amplitude_m=None,
                     starts=None, rtol=FREQUENCY_RTOL, max_iterations=MAX_ITERATIONS):
    """Modes at one rotor speed, each with supports at its own whirl frequency.

    Parameters
    ----------
    system : SupportedRotor, ross.Rotor or callable
        See the module docstring.
    speed_rad_s : float
        Rotor speed ``Omega`` (rad/s), >= 0.
    n_modes : int, optional
        Number of modes (lowest whirl frequencies of the starting solve), at
        most the number of whirl modes the system has (more raise
        :class:`~foilcoeffs.errors.ParameterError`); default None: the lowest
        :data:`DEFAULT_N_MODES` (6), or all if the system has fewer.
    frequency_guess_rad_s : float, optional
        Frequency (rad/s) at which the stiffness of the starting solve is
        evaluated; default ``speed_rad_s``.  The starting solve is undamped
        (gyroscopics only), so heavily damped supports at that frequency
        cannot hide modes; each mode then iterates with its full damping.
    amplitude_m : float, optional
        Support tip amplitude (m) for a SupportedRotor with amplitude-dependent supports.
    starts : sequence, optional
        Starting eigenvalues (1/s), one per mode, instead of the starting
        solve; an entry may be a tuple ``(eigenvalue, shape)`` with the
        displacement shape used to follow the mode.
    rtol : float
        Relative tolerance on each whirl frequency.
    max_iterations : int
        Cap on the iterations per mode.

    Returns
    -------
    ModalResult
        Modes sorted by whirl frequency; each flags convergence.  Two starts
        that converge onto the same mode (same eigenvalue and shape) are both
        kept, the second flagged ``converged=False`` with a message naming the
        duplicate; a repeated eigenvalue with independent shapes is two modes.
    """
    speed = float(speed_rad_s)
    _check_run(speed, n_modes, rtol, max_iterations)
    matrices = system_matrices(system, amplitude_m=amplitude_m)
    if starts is None:
        w0 = speed if frequency_guess_rad_s is None else _v.scalar(
            "frequency_guess_rad_s", frequency_guess_rad_s, low=0.0, low_open=True, unit="rad/s")
        if not w0 > 0.0:
            raise ParameterError("frequency_guess_rad_s is needed at speed 0 (rad/s, > 0): the frequency "
                                 "of the starting eigen-solve that finds the modes")
        m0, c0, k0 = matrices(w0, speed)
        gyro = c0 - matrices(w0, 0.0)[1] if speed else np.zeros_like(c0)
        ev, vec = _whirl(*eigen(m0, gyro, k0))      # undamped seeds: shapes, no overdamping
        if n_modes is None:
            n_modes = min(DEFAULT_N_MODES, ev.size)
        elif n_modes > ev.size:
            raise ParameterError(f"n_modes = {n_modes} is not allowed: the system has {ev.size} whirl "
                                 f"mode{'s' if ev.size != 1 else ''} (Im lambda > {_MIN_WHIRL_RAD_S} 1/s) "
                                 f"at speed {speed!r} rad/s; expected an integer in [1, {ev.size}], or "
                                 f"None for the lowest up to {DEFAULT_N_MODES}")
        ev, vec = ev[:n_modes], vec[:, :n_modes]
        n = vec.shape[0] // 2
        starts = [(lam, vec[:n, j] / vec[np.argmax(np.abs(vec[:n, j])), j]) for j, lam in enumerate(ev)]
    else:
        starts = [s if isinstance(s, tuple) else (complex(s), None) for s in starts]
    modes = [_iterate(matrices, speed, lam, rtol, max_iterations, shape) for lam, shape in starts]
    modes.sort(key=lambda m: m.eigenvalue.imag)
    out = []
    for m in modes:
        dup = [o for o in out if o.converged and m.converged
               and abs(o.eigenvalue - m.eigenvalue) <= 1e3 * rtol * abs(m.eigenvalue)
               and _mac(o.shape, m.shape) > _SAME_SHAPE_MAC]
        if dup:
            m = replace(m, converged=False, message=f"converged onto the same mode as another start "
                                                    f"(lambda = {dup[0].eigenvalue:.6g})")
        out.append(m)
    return ModalResult(speed, tuple(out))
