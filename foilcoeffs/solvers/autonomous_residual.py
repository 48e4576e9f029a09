"""Residual of the unforced (autonomous) rotor balance and its exact derivatives.

For the system of :mod:`foilcoeffs.solvers.rotor_autonomous`,
``R = [L(w) + lam K_d (x) I] Q + G(Q)``, with ``L`` from
:func:`~foilcoeffs.solvers.rotor_hb.linear_operator` and ``G`` the bump
harmonics of the core AFT with its exact Jacobian.  The bump force is rate
independent, so only ``L`` depends on the whirl frequency ``w``:
``dR/dw = (dL/dw) Q`` (:func:`linear_operator_dw`) and
``dR/dlam = (K_d (x) I) Q`` are exact.  Also the input checks and the force
and stiffness scales that the solves share.
"""

from __future__ import annotations

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from .rotor_hb import _bump_forces, linear_operator
from .rotor_system import RotorSystem
from .settings import HarmonicSettings

__all__ = ["linear_operator_dw", "autonomous_residual"]


def linear_operator_dw(system: RotorSystem, omega, speed, harmonics: int) -> np.ndarray:
    """Derivative of :func:`~foilcoeffs.solvers.rotor_hb.linear_operator` in ``w`` (N*s/m).

    For harmonic ``k``: ``dA/dw = -2 k^2 w M`` and ``dB/dw = k (C + Omega G)``
    (``L`` is quadratic in ``w``, so a central difference is exact to rounding,
    the test oracle).

    Parameters
    ----------
    system : RotorSystem
    omega : array_like, shape (P,)
        Fundamental frequency (rad/s).
    speed : array_like, shape (P,)
        Rotor speed multiplying the gyroscopic matrix (rad/s).
    harmonics : int

    Returns
    -------
    ndarray, shape (P, n m, n m)
    """
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    s = np.broadcast_to(np.asarray(speed, dtype=float), w.shape)
    n, m = system.n_dofs, 2 * harmonics + 1
    cd = system.damping[None] + (0.0 if system.gyroscopic is None else
                                 s[:, None, None] * system.gyroscopic[None])
    dL = np.zeros((w.size, n, m, n, m))
    for k in range(1, harmonics + 1):
        a = -2.0 * k * k * w[:, None, None] * system.mass[None]
        b = k * cd
        c, si = 2 * k - 1, 2 * k
        dL[:, :, c, :, c] = a
        dL[:, :, si, :, si] = a
        dL[:, :, c, :, si] = b
        dL[:, :, si, :, c] = -b
    return dL.reshape(w.size, n * m, n * m)


def _check_system(system, destabilising, reference_dof, speed):
    if not isinstance(system, RotorSystem):
        raise ParameterError(f"system must be a RotorSystem, got {type(system).__name__}")
    n = system.n_dofs
    kd = _v.array("destabilising", destabilising, unit="N/m")
    if kd.shape != (n, n):
        raise ParameterError(f"destabilising has shape {kd.shape}; expected ({n}, {n}) (N/m)")
    if isinstance(reference_dof, str):
        if reference_dof not in system.dof_names:
            raise ParameterError(f"reference_dof = {reference_dof!r} is not allowed; expected one of "
                                 f"{system.dof_names}")
        ref = system.dof_names.index(reference_dof)
    else:
        ref = _v.integer("reference_dof", reference_dof, low=0, high=n - 1)
    s = _v.scalar("speed", speed, unit="rad/s")
    return kd, ref, s


def _force_scale(system):
    """Residual scale (N): the largest bump preload force, floor 1e-12 N."""
    return max(max(b.model.k1 * b.preload_m for b in system.bumps), 1e-12)


def _stiffness_scale(system):
    """Scale (N/m) turning the metre-valued side conditions into forces: the largest k1."""
    return max(b.model.k1 for b in system.bumps)


def autonomous_residual(system, destabilising, Q, omega, lam, *, speed=0.0,
                        settings: HarmonicSettings = HarmonicSettings(), jacobian=True):
    """Residual of the unforced balance and its derivatives, batched over points.

    Parameters
    ----------
    system : RotorSystem
        Structure without the destabilising part.
    destabilising : array_like, shape (n, n)
        ``K_d`` (N/m).
    Q : array_like, shape (P, n, 2 h + 1)
        Displacement harmonics (m).
    omega, lam : array_like, shape (P,)
        Fundamental frequency (rad/s) and factor on ``K_d`` (dimensionless).
    speed : float
        Rotor speed for the gyroscopic matrix (rad/s).
    settings : HarmonicSettings
    jacobian : bool

    Returns
    -------
    R : ndarray, shape (P, n m)
        Residual (N).
    dR_dQ, dR_dw, dR_dlam : ndarray or None
        ``(P, n m, n m)`` (N/m), ``(P, n m)`` (N*s/rad), ``(P, n m)`` (N).
    """
    Q = np.asarray(Q, dtype=float)
    P, n, m = Q.shape
    h = (m - 1) // 2
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    lam = np.broadcast_to(np.asarray(lam, dtype=float), w.shape)
    kd = np.kron(np.asarray(destabilising, dtype=float), np.eye(m))
    L = linear_operator(system, w, speed, h) + lam[:, None, None] * kd[None]
    y = Q.reshape(P, -1)
    fnl, Jn, _, _ = _bump_forces(system, Q, settings, jacobian)
    r = np.einsum("pij,pj->pi", L, y) + fnl.reshape(P, -1)
    if not jacobian:
        return r, None, None, None
    dw = np.einsum("pij,pj->pi", linear_operator_dw(system, w, speed, h), y)
    dl = y @ kd.T
    return r, L + Jn, dw, dl
