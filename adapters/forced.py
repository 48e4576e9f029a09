"""Amplitude-consistent unbalance response with one amplitude per bump station.

A bump's ``K`` and ``C`` depend on its own vibration amplitude, which the
response decides.  At each rotor speed ``Omega`` (synchronous excitation,
coefficients at ``Omega / (2 pi)`` Hz) the station amplitudes ``a`` solve::

    a_s = |d_s . q_s(a)|,   (K(a) - Omega^2 M + i Omega (C(a) + Omega G)) q = F

where station ``s`` pushes along ``d_s`` at its DOFs.  Unknowns are
``u = ln a``; each start runs the fixed point ``u <- ln A(e^u)`` and, if
that does not converge, MINPACK's hybrid Newton method on
``ln A(e^u) - u``.  Starts: the solutions of the previous speed, an
all-stuck start and geometric amplitude starts; every distinct converged
solution is kept (several mean a fold: jump-up / jump-down branches).
Failures (lift-off, above the table) are kept as messages, never dropped.

Stations whose amplitude is below the table's first amplitude are taken from
the table's own stuck cells (``K = k1``, ``C = 0`` exactly; see
:class:`foilcoeffs.adapters.stations.StuckAwareTable`), not raised.

The reference for this equivalent-linear (first-harmonic, one amplitude per
station) answer is the rotor-level multi-harmonic balance
(:func:`foilcoeffs.adapters.rotor_mhb.unbalance_response`, every bump
nonlinear).  ``tests/test_linear_vs_mhb.py`` compares the two on a rigid
rotor on 4-bump rings (8 harmonics): all bumps stuck, identical (3e-13);
sliding away from folds and lift-off, within 1.8 % with the closed-form
provider (3 % asserted), 4.4 % with the ``eq10`` table and 4.5 % with the
``mhb`` table (built under harmonic force, while a ring bump is driven by a
nearly harmonic displacement: use the closed form or the ``eq10`` table for
rings).  Near a jump the linearisation departs (11 % low just below the
fold); inside the jump band it returns only the lower branch, because the
MHB's unstable middle and stable upper branches lift off; where the MHB
lifts off it returns no solution and says why.  Tables also fail within an
amplitude cell of lift-off (interpolation stencil on a lifted-off cell),
where the MHB and the closed form still agree.

Systems: a :class:`~foilcoeffs.adapters.stations.LinearSystem`, from a
``SupportedRotor`` (``stations.supported_rotor_system``) or a ``ross.Rotor``
with :class:`~foilcoeffs.adapters.stations.FoilStations` (``stations.ross_system``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from foilcoeffs import _validate as _v
from foilcoeffs.errors import FoilcoeffsError, ParameterError

from .stations import LinearSystem

__all__ = ["ForcedSolution", "ForcedPoint", "UnbalanceSweep", "consistent_response",
           "unbalance_sweep", "AMPLITUDE_RTOL"]

#: Convergence test on ``max |ln A(a) - ln a|``: amplitudes self-consistent to 1e-10 relative.
AMPLITUDE_RTOL = 1e-10
#: Default scan of uniform amplitudes (m) for starting points: from stuck (1 nm) to beyond
#: any bump table (1 mm), 30 per decade (a fold narrower than 8 % in amplitude can be missed).
SCAN_M = np.geomspace(1e-9, 1e-3, 181)
#: Two solutions are the same if their station amplitudes agree to this (relative).
_SAME_RTOL = 1e-6
#: Amplitude used for a station that does not move at all (m): far below any table.
_FLOOR_M = 1e-30


# -- results ---------------------------------------------------------------------------

@dataclass(frozen=True)
class ForcedSolution:
    """One self-consistent (or failed) response at one speed.

    Attributes
    ----------
    response : ndarray, complex, shape (n,)
        DOF phasors (m), ``q(t) = Re(Q exp(i Omega t))``.
    station_amplitudes_m : ndarray
        Amplitude each station sees (m).
    stiffness_n_per_m, damping_n_s_per_m : ndarray
        Station coefficients at those amplitudes.
    iterations : int
        Fixed-point iterations plus Newton function evaluations.
    converged : bool
    residual : float
        ``max |ln A - ln a|`` at the end.
    message : str
    """

    response: np.ndarray
    station_amplitudes_m: np.ndarray
    stiffness_n_per_m: np.ndarray
    damping_n_s_per_m: np.ndarray
    iterations: int
    converged: bool
    residual: float
    message: str

    def amplitude(self, dof_index: int) -> float:
        """Response amplitude ``|Q|`` of one DOF (m)."""
        return float(abs(self.response[dof_index]))


@dataclass(frozen=True)
class ForcedPoint:
    """Every self-consistent solution found at one speed, smallest response first."""

    speed_rad_s: float
    solutions: tuple
    failures: tuple

    @property
    def n_solutions(self) -> int:
        """Number of distinct converged solutions."""
        return len(self.solutions)


@dataclass(frozen=True)
class UnbalanceSweep:
    """Amplitude-consistent unbalance response over speed.

    ``points[i].solutions`` holds every solution at ``speeds_rad_s[i]``;
    :meth:`amplitude` gives the smallest or largest per speed (NaN where none converged).
    """

    speeds_rad_s: np.ndarray
    points: tuple
    station_names: tuple

    @property
    def n_solutions(self) -> np.ndarray:
        """Converged solutions per speed."""
        return np.array([p.n_solutions for p in self.points])

    @property
    def all_converged(self) -> bool:
        """Every speed has at least one converged solution."""
        return bool(np.all(self.n_solutions > 0))

    def amplitude(self, dof_index: int, which: str = "max") -> np.ndarray:
        """Response amplitude of a DOF per speed (m), of the largest or smallest solution."""
        pick = max if _v.choice("which", which, ("max", "min")) == "max" else min
        return np.array([pick(s.amplitude(dof_index) for s in p.solutions) if p.solutions else np.nan
                         for p in self.points])


# -- the solve -------------------------------------------------------------------------

def _evaluate(system, stations, speed, m, c0, k0, force, amps):
    f_hz = speed / (2.0 * np.pi)
    k, c = k0.copy(), c0.copy()
    ks, cs = np.empty(len(stations)), np.empty(len(stations))
    for j, (st, a) in enumerate(zip(stations, amps)):
        kj, cj = st.coefficients(f_hz, max(float(a), _FLOOR_M))
        ks[j], cs[j] = kj, cj
        dd = np.outer(st.direction, st.direction)
        ii = np.ix_(st.dofs, st.dofs)
        k[ii] += kj * dd
        c[ii] += cj * dd
    if not (np.all(np.isfinite(ks)) and np.all(np.isfinite(cs))):
        raise FoilcoeffsError("a station's coefficients are not finite (lift-off?) at amplitudes "
                              f"{np.array2string(np.asarray(amps), precision=4)} m")
    q = np.linalg.solve(k - speed**2 * m + 1j * speed * c, force)
    implied = np.array([abs(st.direction @ q[list(st.dofs)]) for st in stations])
    return q, implied, ks, cs


def _solve_from(system, speed, mats, force, a0, rtol, max_iterations, newton_first=False):
    from scipy.optimize import root
    m, c0, k0 = mats
    st = system.stations
    u = np.log(np.maximum(np.asarray(a0, dtype=float), _FLOOR_M))
    its = 0

    def resid(uu):
        _, implied, _, _ = _evaluate(system, st, speed, m, c0, k0, force, np.exp(uu))
        return np.log(np.maximum(implied, _FLOOR_M)) - uu
    try:
        if newton_first:
            sol = root(resid, u, method="hybr", options={"xtol": rtol * 1e-2, "maxfev": 50 * (u.size + 1)})
            its, u = int(sol.nfev), sol.x
        else:
            for its in range(1, max_iterations + 1):         # fixed point
                r = resid(u)
                if np.max(np.abs(r)) <= rtol:
                    break
                u = u + r
            else:
                sol = root(resid, u, method="hybr", options={"xtol": rtol * 1e-2, "maxfev": 50 * (u.size + 1)})
                its += int(sol.nfev)
                u = sol.x
        q, implied, ks, cs = _evaluate(system, st, speed, m, c0, k0, force, np.exp(u))
    except (FoilcoeffsError, np.linalg.LinAlgError) as exc:
        return None, f"start {np.array2string(np.asarray(a0), precision=3)} m: {exc}"
    res = float(np.max(np.abs(np.log(np.maximum(implied, _FLOOR_M)) - u)))
    ok = res <= 10 * rtol
    return (ForcedSolution(q, np.exp(u), ks, cs, its, ok, res,
                           "converged" if ok else f"not converged: residual {res:.3g} > {10 * rtol:g}"),
            None)


def _ray_starts(system, speed, mats, force, scan_m):
    a = SCAN_M if scan_m is None else np.asarray(scan_m, dtype=float)
    m, c0, k0 = mats
    g = np.full(a.size, np.nan)
    for i, ai in enumerate(a):
        try:
            _, implied, _, _ = _evaluate(system, system.stations, speed, m, c0, k0, force, np.full(len(system.stations), ai))
        except (FoilcoeffsError, np.linalg.LinAlgError):
            continue
        g[i] = np.log(max(float(np.max(implied)), _FLOOR_M)) - np.log(ai)
    ok = np.isfinite(g[:-1]) & np.isfinite(g[1:]) & (np.sign(g[:-1]) != np.sign(g[1:]))
    starts = [float(np.sqrt(a[i] * a[i + 1])) for i in np.flatnonzero(ok)]
    first = np.flatnonzero(np.isfinite(g))
    if first.size:
        starts.insert(0, float(a[first[0]]))
    return starts


def consistent_response(system, speed_rad_s, force, *, starts_m=None, previous=(), rtol=AMPLITUDE_RTOL,
                        max_iterations=30, newton=True, scan_m=None):
    """Every amplitude-consistent response found at one speed.

    Parameters
    ----------
    system : LinearSystem
        From ``stations.supported_rotor_system`` or ``stations.ross_system``.
    speed_rad_s : float
        Rotor speed = excitation frequency (rad/s), > 0.
    force : array_like, complex, shape (n,)
        Force phasor (N), ``f(t) = Re(F exp(i Omega t))``.
    starts_m : sequence of float, optional
        Uniform starting amplitudes (m).  Default: scan the ray of uniform
        amplitudes ``a`` (``scan_m``) for sign changes of
        ``ln max_s A_s(a) - ln a`` and start at each, plus the scan's first point.
    scan_m : array_like, optional
        Increasing amplitudes of that scan (m); default :data:`SCAN_M`.
    previous : sequence of ForcedSolution
        Solutions at a neighbouring speed, used as extra starts.
    rtol : float
        Convergence tolerance on ``max |ln A - ln a|``.
    max_iterations : int
        Fixed-point iterations before switching to Newton.
    newton : bool
        Also run Newton directly from every start (finds the repelling
        middle branch of a fold, which the fixed point cannot converge to).

    Returns
    -------
    ForcedPoint
    """
    speed = float(speed_rad_s)
    if not (np.isfinite(speed) and speed > 0):
        raise ParameterError(f"speed_rad_s = {speed_rad_s!r}; allowed range (0, inf) rad/s")
    f = np.asarray(force, dtype=complex)
    if f.shape != (system.n_dofs,):
        raise ParameterError(f"force has shape {f.shape}; allowed shape ({system.n_dofs},) (N)")
    if not np.isfinite(f).all():
        i = int(np.flatnonzero(~np.isfinite(f))[0])
        _v.fail(f"force[{i}]", repr(complex(f[i])), "finite complex force phasors (N)", unit="N")
    rtol = _v.scalar("rtol", rtol, low=0.0, low_open=True)
    max_iterations = _v.integer("max_iterations", max_iterations, low=1)
    mats = system.base(speed)
    ns = len(system.stations)
    starts = [np.asarray(s.station_amplitudes_m) for s in previous]
    if starts_m is None:
        starts += [np.full(ns, a) for a in _ray_starts(system, speed, mats, f, scan_m)]
    else:
        starts += [np.full(ns, float(a)) for a in starts_m]
    sols, fails = [], []
    tries = [(a0, False) for a0 in starts]
    if newton:
        tries += [(a0, True) for a0 in starts]
    for a0, nf in tries:
        sol, err = _solve_from(system, speed, mats, f, a0, rtol, max_iterations, nf)
        if err is not None:
            fails.append(err)
        elif not sol.converged:
            fails.append(sol.message)
        elif not any(np.allclose(sol.station_amplitudes_m, o.station_amplitudes_m, rtol=_SAME_RTOL, atol=1e-15)
                     for o in sols):
            sols.append(sol)
    sols.sort(key=lambda s: float(np.max(s.station_amplitudes_m)))
    return ForcedPoint(speed, tuple(sols), tuple(fails))


def unbalance_force(system: LinearSystem, dofs, unbalance_kg_m: float, speed_rad_s: float, phase_rad=0.0):
    """Unbalance phasor ``m e Omega^2 e^{i phase} (1, -i)`` at an (x, y) DOF pair (N)."""
    if isinstance(dofs, (str, bytes)) or not isinstance(dofs, (tuple, list)) or len(dofs) != 2:
        _v.fail("dofs", _v.shown(dofs), "an (x_dof, y_dof) pair of DOF names or indices, "
                "e.g. ('x', 'y')", type_error=True)
    ix, iy = (system.dof_index(d) for d in dofs)
    f = np.zeros(system.n_dofs, dtype=complex)
    amp = float(unbalance_kg_m) * float(speed_rad_s) ** 2 * np.exp(1j * phase_rad)
    f[ix], f[iy] = amp, -1j * amp
    return f


def unbalance_sweep(system: LinearSystem, speeds_rad_s, dofs, unbalance_kg_m, *, phase_rad=0.0, **kwargs):
    """:func:`consistent_response` over speeds with an unbalance at ``dofs``.

    Speeds are swept in the given order and back, each speed seeded with the
    solutions of its neighbours, so both branches of a fold are followed.

    Parameters
    ----------
    system : LinearSystem
    speeds_rad_s : array_like
        Rotor speeds (rad/s), > 0.
    dofs : (x_dof, y_dof)
        DOFs of the unbalance (names or indices).
    unbalance_kg_m : float
        ``m e`` (kg*m), >= 0.
    phase_rad : float
        Phase of the unbalance (rad).
    **kwargs
        Passed to :func:`consistent_response`.

    Returns
    -------
    UnbalanceSweep
    """
    w = _v.array("speeds_rad_s", speeds_rad_s, low=0.0, low_open=True, unit="rad/s",
                 allow_empty=False).ravel()
    unbalance_kg_m = _v.scalar("unbalance_kg_m", unbalance_kg_m, low=0.0, unit="kg*m")
    phase_rad = _v.scalar("phase_rad", phase_rad, unit="rad")
    pts = [None] * w.size
    prev = ()
    for i in range(w.size):
        pts[i] = consistent_response(system, w[i], unbalance_force(system, dofs, unbalance_kg_m, w[i], phase_rad),
                                     previous=prev, **kwargs)
        prev = pts[i].solutions
    for i in range(w.size - 2, -1, -1):                 # back sweep
        p = consistent_response(system, w[i], unbalance_force(system, dofs, unbalance_kg_m, w[i], phase_rad),
                                previous=tuple(pts[i + 1].solutions) + tuple(pts[i].solutions), starts_m=(), **kwargs)
        pts[i] = ForcedPoint(w[i], p.solutions, pts[i].failures + p.failures) if p.solutions else pts[i]
    return UnbalanceSweep(w, tuple(pts), tuple(s.name for s in system.stations))
