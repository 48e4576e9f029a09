"""Time integration of rotors on nonlinear bump rings: the check of the limit-cycle predictions.

:func:`simulate_whirl` integrates a :class:`~foilcoeffs.adapters.statespace.SupportedRotor`
whose :class:`~foilcoeffs.adapters.rotor.BumpRing` bumps are all nonlinear
(the exact hysteretic update ``BumpModel.step``, the friction-node state
carried per bump and all bumps of one model vectorised), by velocity Verlet
from a small perturbation along the least stable stuck mode.
:class:`WhirlSimulation` holds the record and reads off the settled bump
amplitude and whirl frequency that
:func:`~foilcoeffs.adapters.limitcycle.predict_limit_cycle` predicts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from foilcoeffs import LiftOffError, ParameterError

from foilcoeffs import _validate as _v
from ._ss_checks import _scalar
from .limitcycle import _OSCILLATING, _first_order
from .rotor import BumpRing
from .statespace import SupportedRotor
from .supports import Support

__all__ = ["WhirlSimulation", "simulate_whirl"]


@dataclass(frozen=True)
class WhirlSimulation:
    """Time history of a rotor on nonlinear bump rings.

    Attributes
    ----------
    time_s : ndarray, shape (nt,)
        Recorded times (s).
    journal_m : ndarray, shape (nt, n_rings, 2)
        x/y displacement at each ring's DOFs (m).
    ring_names : tuple of str
        Ring labels.
    dt_s : float
        Integration step (s).
    lift_off_s : tuple of float or None
        First and last time (s) at which some bump had lost contact (tip
        deflection <= 0), or None if every bump stayed in contact.
    """

    time_s: np.ndarray
    journal_m: np.ndarray
    ring_names: tuple
    dt_s: float
    lift_off_s: tuple | None = None

    def _check_window(self, n0, what):
        """Raise if the record from index ``n0`` is not a whirl held by the bumps."""
        q = self.journal_m[n0:]
        if not np.isfinite(q).all():
            raise LiftOffError(f"{what}: the whirl diverged to non-finite displacements; the "
                               "bumps do not hold it (read radius_m for the growth)")
        if self.lift_off_s is not None and self.lift_off_s[1] >= self.time_s[n0]:
            raise LiftOffError(
                f"{what}: a bump lost contact at t = {self.lift_off_s[1]:.4g} s, inside the "
                f"window from t = {self.time_s[n0]:.4g} s (first contact loss at "
                f"{self.lift_off_s[0]:.4g} s, "
                f"largest radius {float(np.nanmax(self.radius_m)):.3g} m); the bumps do not hold "
                "this whirl, so there is no settled amplitude in contact (read radius_m for the "
                "growth, or lift_off_s)")

    def _window_start(self, window_fraction) -> int:
        """First record index of the last ``window_fraction`` (in (0, 1]) of the record."""
        f = _scalar("window_fraction", window_fraction, low=0.0, low_open=True)
        return int(len(self.time_s) * (1.0 - min(f, 1.0)))

    @property
    def radius_m(self) -> np.ndarray:
        """Instantaneous whirl radius at each ring (m), shape (nt, n_rings)."""
        return np.hypot(self.journal_m[..., 0], self.journal_m[..., 1])

    def settled_amplitude(self, window_fraction: float = 0.2) -> np.ndarray:
        """Bump amplitude at the end of the run, per ring (m).

        Half the peak-to-peak of the x and of the y displacement over the
        last ``window_fraction`` of the record, averaged: the amplitude seen
        by bumps pushing along x and y, as the coefficients define it.

        Parameters
        ----------
        window_fraction : float
            Fraction of the record used, in (0, 1] (dimensionless).

        Raises
        ------
        LiftOffError
            If a bump lost contact inside the window, or the record is not
            finite there: the bumps do not hold the whirl.
        """
        n0 = self._window_start(window_fraction)
        self._check_window(n0, "settled_amplitude")
        q = self.journal_m[n0:]
        return 0.25 * ((q.max(axis=0) - q.min(axis=0))).sum(axis=-1)

    def whirl_rad_s(self, window_fraction: float = 0.2) -> np.ndarray:
        """Mean whirl frequency at the end of the run, per ring (rad/s; > 0 forward).

        Slope of a least-squares line through the unwrapped orbit angle
        ``atan2(y, x)`` over the last ``window_fraction`` of the record.

        Parameters
        ----------
        window_fraction : float
            Fraction of the record used, in (0, 1] (dimensionless).

        Raises
        ------
        LiftOffError
            As :meth:`settled_amplitude`.
        """
        n0 = self._window_start(window_fraction)
        self._check_window(n0, "whirl_rad_s")
        ang = np.unwrap(np.arctan2(self.journal_m[n0:, :, 1], self.journal_m[n0:, :, 0]), axis=0)
        t = self.time_s[n0:] - self.time_s[n0]
        return np.polyfit(t, ang, 1)[0]


def simulate_whirl(rotor: SupportedRotor, duration_s: float, *, initial_radius_m: float,
                   dt_s: float | None = None, steps_per_period: int = 64,
                   record_every: int = 1) -> WhirlSimulation:
    """Integrate the rotor with every :class:`BumpRing` bump nonlinear (exact hysteresis).

    Each bump's tip displacement is ``X0 + n_i . q`` and its force comes
    from ``BumpModel.step`` (friction-node state carried per bump, all bumps
    of one model in one vectorised call); the rotor force is
    ``-sum_i f_i n_i``.  Fixed supports and the rotor matrices are linear.
    Velocity Verlet, with the velocity-dependent linear forces treated by the
    trapezoidal rule.  Nodes start as if loaded from zero to ``X0``; the
    initial state is the real part of the least stable mode of the stuck
    linearisation, scaled to ``initial_radius_m`` at the first ring.

    Parameters
    ----------
    rotor : SupportedRotor
        Supports must be :class:`BumpRing` or fixed :class:`Support`.
    duration_s : float
        Simulated time (s), > 0.
    initial_radius_m : float
        Initial whirl radius at the first ring (m), > 0.
    dt_s : float, optional
        Time step (s); default ``2 pi / (steps_per_period * w_max)`` with
        ``w_max`` the highest stuck natural frequency.
    steps_per_period : int
        Steps per period of the highest stuck mode, for the default step.
    record_every : int
        Record every this many steps.

    Returns
    -------
    WhirlSimulation
    """
    t_end = _scalar("duration_s", duration_s, low=0.0, low_open=True, unit="s")
    r0 = _scalar("initial_radius_m", initial_radius_m, low=0.0, low_open=True, unit="m")
    rings = [s for s in rotor.supports if isinstance(s, BumpRing)]
    others = [s for s in rotor.supports if not isinstance(s, (BumpRing, Support))]
    if not rings or others:
        raise ParameterError("simulate_whirl needs BumpRing supports (and only fixed Supports besides); "
                             f"got {[type(s).__name__ for s in rotor.supports]}")
    n = rotor.n_dofs
    cv, kl = rotor.base_matrices()
    for s in rotor.supports:
        if isinstance(s, Support):
            idx = [rotor.dof_index(d) for d in s.dofs]
            kl[np.ix_(idx, idx)] += s.stiffness
            cv[np.ix_(idx, idx)] += s.damping
    # Bump geometry: tip = x0 + D q, rotor force = -D^T f, grouped by bump model.
    groups = {}
    for ring in rings:
        ix, iy = (rotor.dof_index(d) for d in ring.dofs)
        rows = np.zeros((ring.n_bumps, n))
        rows[:, ix], rows[:, iy] = ring.directions[:, 0], ring.directions[:, 1]
        g = groups.setdefault(ring.model, {"D": [], "x0": []})
        g["D"].append(rows)
        g["x0"].append(np.full(ring.n_bumps, ring.preload_deflection_m))
    groups = [(mdl, np.vstack(g["D"]), np.concatenate(g["x0"])) for mdl, g in groups.items()]
    k_stuck = kl + sum(mdl.k1 * d.T @ d for mdl, d, _ in groups)
    minv = np.linalg.inv(rotor.mass)
    a_lin = _first_order(rotor.mass, cv[None], k_stuck[None])[0]
    ev, vec = np.linalg.eig(a_lin)
    w_max = float(np.abs(ev).max())
    steps_per_period = _v.integer("steps_per_period", steps_per_period, low=8)
    dt = (2 * np.pi / (steps_per_period * w_max)) if dt_s is None else _scalar(
        "dt_s", dt_s, low=0.0, low_open=True, unit="s")
    osc = ev.imag > _OSCILLATING * np.abs(ev)
    j = int(np.argmax(np.where(osc, ev.real, -np.inf)))
    ix, iy = (rotor.dof_index(d) for d in rings[0].dofs)
    phi = vec[:, j] / max(np.hypot(abs(vec[ix, j]), abs(vec[iy, j])), np.finfo(float).tiny)
    q = r0 * phi[:n].real
    v = r0 * phi[n:].real
    nodes = [mdl.loading_ratio * x0 for mdl, _, x0 in groups]

    contact = [np.inf]          # smallest tip deflection of the last force evaluation (m)

    def forces(q, nodes):
        p = -kl @ q
        new = []
        contact[0] = np.inf
        for (mdl, d, x0), x2 in zip(groups, nodes):
            x1 = x0 + d @ q
            contact[0] = min(contact[0], float(x1.min()))
            f, x2n = mdl.step(x1, x2)
            p -= d.T @ f
            new.append(x2n)
        return p, new

    h = 0.5 * dt
    lhs = np.linalg.inv(np.eye(n) + h * minv @ cv)
    minv_cv = minv @ cv
    p, nodes = forces(q, nodes)
    acc = minv @ p - minv_cv @ v
    nsteps = int(np.ceil(t_end / dt))
    every = _v.integer("record_every", record_every, low=1)
    sel = np.array([[rotor.dof_index(d) for d in ring.dofs] for ring in rings])
    rec = np.empty((nsteps // every + 1, len(rings), 2))
    rec[0] = q[sel]
    lost = [None, None]         # first and last step with a bump out of contact
    if not contact[0] > 0.0:
        lost = [0, 0]
    for step in range(1, nsteps + 1):
        q = q + dt * v + (0.5 * dt * dt) * acc
        p_new, nodes = forces(q, nodes)
        if not contact[0] > 0.0:            # also catches a non-finite state
            lost = [step if lost[0] is None else lost[0], step]
        v = lhs @ (v + h * (minv @ (p + p_new)) - h * (minv_cv @ v))
        acc = minv @ p_new - minv_cv @ v
        p = p_new
        if step % every == 0:
            rec[step // every] = q[sel]
    t = np.arange(rec.shape[0]) * every * dt
    lift = None if lost[0] is None else (lost[0] * dt, lost[1] * dt)
    return WhirlSimulation(t, rec, tuple(r.name for r in rings), dt, lift)
