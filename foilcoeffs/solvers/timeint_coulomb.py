"""The spring--Coulomb oscillator in time (Swanson 2006, Fig. 1 and Eq. 1-2), the contrast to the bump.

:func:`coulomb_time_response` integrates ``m x'' + k x + friction = F1 cos(omega t)`` with
set-valued friction and returns a :class:`CoulombHistory`.  It shares the step-size and
validation helpers of :mod:`foilcoeffs.solvers.timeint` (imported one way only).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from ..model.coulomb import CoulombModel
from .timeint import MIN_STEPS_PER_CYCLE, _fit_step, _Frozen, _state

__all__ = ["CoulombHistory", "coulomb_time_response"]


@dataclass(frozen=True)
class CoulombHistory(_Frozen):
    """Sampled trajectory of the spring--Coulomb oscillator.

    Attributes
    ----------
    t : ndarray
        Time (s).
    x : ndarray
        Displacement (m).
    v : ndarray
        Velocity (m/s).
    friction : ndarray
        Friction force on the mass, as it enters ``m x'' + k x + friction = load``
        (N), inside ``[-slip_force, slip_force]``; the step-mean reaction while stuck.
    load : ndarray
        Applied force ``F1 cos(omega t)`` (N).
    stuck : ndarray of bool
        Whether the mass was stuck over the step ending at this sample
        (first sample: whether it starts at rest; its ``friction`` is 0).
    """

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    friction: np.ndarray
    load: np.ndarray
    stuck: np.ndarray


def coulomb_time_response(coulomb_model: CoulombModel, mass, dynamic_load, omega, t_end, *,
                          steps_per_cycle: int = 128, initial=(0.0, 0.0)) -> CoulombHistory:
    """Trajectory of a spring--Coulomb oscillator (Swanson 2006, Fig. 1, Eq. 1).

    Integrates ``m x'' + k x + friction = F1 cos(omega t)`` with set-valued
    friction: while the velocity is zero the mass stays stuck as long as
    ``|applied - k x| <= slip_force``.  Scheme: the trapezoidal rule for the
    spring and the load with the friction force taken implicitly at the end of
    the step (a Moreau-type step), which decides stick or slip exactly by
    solving ``v' = v* - (slip_force / D) Sign(v')``; second order while
    slipping, first order at stick--slip events.

    Parameters
    ----------
    coulomb_model : CoulombModel
    mass : float
        Mass (kg), > 0.
    dynamic_load : float
        Force amplitude ``F1`` (N), >= 0.
    omega : float
        Forcing frequency (rad/s), > 0.
    t_end : float
        Duration (s), > 0.
    steps_per_cycle : int
        Steps per period of the faster of ``omega`` and ``sqrt(k/m)``, >= 16.
    initial : tuple of 2 float
        ``(x, v)`` at ``t = 0`` (m, m/s).

    Returns
    -------
    CoulombHistory
    """
    if not isinstance(coulomb_model, CoulombModel):
        _v.fail("coulomb_model", _v.shown(coulomb_model), "a foilcoeffs.CoulombModel", type_error=True)
    m = _v.scalar("mass", mass, low=0.0, low_open=True, unit="kg")
    f1 = _v.scalar("dynamic_load", dynamic_load, low=0.0, unit="N")
    w = _v.scalar("omega", omega, low=0.0, low_open=True, unit="rad/s")
    t_end = _v.scalar("t_end", t_end, low=0.0, low_open=True, unit="s")
    n = _v.integer("steps_per_cycle", steps_per_cycle, low=MIN_STEPS_PER_CYCLE)
    x, v = _state(initial, ("x", "v"), ("m", "m/s"))
    k, fd = coulomb_model.stiffness, coulomb_model.slip_force
    h, nsteps = _fit_step(t_end, 2.0 * math.pi / (n * max(w, math.sqrt(k / m))))
    d = m / h + 0.25 * k * h
    c_v, delta = (m / h - 0.25 * k * h) / d, fd / d
    xs, vs, fr, ld, st = [x], [v], [0.0], [f1], [v == 0.0]
    f_prev = f1
    cos = math.cos
    for i in range(1, nsteps + 1):
        f_now = f1 * cos(w * i * h)
        vstar = c_v * v + (0.5 * (f_prev + f_now) - k * x) / d
        if abs(vstar) <= delta:
            vn, lam, stuck = 0.0, d * vstar, True
        else:
            s = 1.0 if vstar > 0.0 else -1.0
            vn, lam, stuck = vstar - s * delta, s * fd, False
        x += 0.5 * h * (v + vn)
        v, f_prev = vn, f_now
        xs.append(x), vs.append(v), fr.append(lam), ld.append(f_now), st.append(stuck)
    return CoulombHistory(t=np.arange(nsteps + 1) * h, x=np.array(xs), v=np.array(vs),
                          friction=np.array(fr), load=np.array(ld), stuck=np.array(st))
