"""Structure, bumps and excitation of the rotor-level harmonic balance (validated, frozen).

A :class:`RotorSystem` is a linear structure (mass, damping, stiffness and an
optional gyroscopic matrix per unit speed) plus nonlinear Swanson bumps, each a
:class:`RotorBump` on a DOF pair (or one DOF) at an angle with its own preload;
an :class:`Excitation` is a static force, a harmonic force at the response
frequency and unbalances.  See :mod:`foilcoeffs.solvers.rotor_hb` for the
equations.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from ..model.forcelaw import BumpModel

__all__ = ["RotorBump", "RotorSystem", "Excitation"]


# -- definitions ----------------------------------------------------------------------

@dataclass(frozen=True)
class RotorBump:
    """One Swanson bump acting on a structure.

    Parameters
    ----------
    dofs : tuple of int
        ``(ix, iy)``: the (x, y) DOF pair of the journal it supports, or
        ``(i,)``: a single DOF.
    angle_rad : float
        Push direction from the x axis (rad): the tip displacement is
        ``x0 + cos(a) q_x + sin(a) q_y`` (``cos(a) q_i`` for one DOF, so
        ``angle_rad = 0`` compresses the bump as ``q_i`` grows).
    model : BumpModel
        Bump parameters.
    preload_m : float
        Geometric preload ``x0``: tip deflection at ``q = 0`` (m), >= 0.
    name : str
        Label used in messages.
    """

    dofs: tuple
    angle_rad: float
    model: BumpModel
    preload_m: float = 0.0
    name: str = "bump"

    def __post_init__(self):
        d = tuple(self.dofs) if isinstance(self.dofs, (tuple, list)) else (self.dofs,)
        if len(d) not in (1, 2) or not all(
                isinstance(i, (int, np.integer)) and not isinstance(i, bool) and i >= 0 for i in d) \
                or len(set(d)) != len(d):
            raise ParameterError(f"bump {self.name!r}: dofs must be one or two distinct DOF indices "
                                 f"(int >= 0), got {self.dofs!r}")
        object.__setattr__(self, "dofs", tuple(int(i) for i in d))
        object.__setattr__(self, "angle_rad", _v.scalar(f"bump {self.name!r} angle_rad",
                                                        self.angle_rad, unit="rad"))
        if not isinstance(self.model, BumpModel):
            raise ParameterError(f"bump {self.name!r}: model must be a BumpModel, got "
                                 f"{type(self.model).__name__}")
        object.__setattr__(self, "preload_m", _v.scalar(f"bump {self.name!r} preload_m",
                                                        self.preload_m, low=0.0, unit="m"))

    def direction(self, n_dofs: int) -> np.ndarray:
        """Projection row ``d_b`` (dimensionless), shape (n_dofs,)."""
        d = np.zeros(n_dofs)
        d[self.dofs[0]] = np.cos(self.angle_rad)
        if len(self.dofs) == 2:
            d[self.dofs[1]] = np.sin(self.angle_rad)
        return d


def _matrix(name, value, n, unit):
    a = _v.array(name, value, unit=unit)
    if a.shape != (n, n):
        raise ParameterError(f"{name} must have shape ({n}, {n}), got {a.shape}")
    return a


@dataclass(frozen=True)
class RotorSystem:
    """Linear structure plus nonlinear bumps.

    Parameters
    ----------
    mass : array_like, shape (n, n)
        Mass matrix (kg), symmetric positive definite.
    damping : array_like, shape (n, n)
        Linear damping (N*s/m).
    stiffness : array_like, shape (n, n)
        Linear stiffness (N/m); may be non-symmetric (cross coupling).
    bumps : sequence of RotorBump
        At least one.
    gyroscopic : array_like, shape (n, n), optional
        Gyroscopic matrix per unit speed (kg*m^2), skew-symmetric.
    dof_names : sequence of str, optional
        DOF names (default ``"0"``, ``"1"``, ...).
    """

    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    bumps: tuple
    gyroscopic: np.ndarray | None = None
    dof_names: tuple | None = None
    _groups: tuple = field(default=(), init=False, repr=False, compare=False)

    def __post_init__(self):
        m = _v.array("mass", self.mass, unit="kg")
        if m.ndim != 2 or m.shape[0] != m.shape[1] or m.shape[0] == 0:
            raise ParameterError(f"mass must be a square (n, n) matrix, got shape {m.shape}")
        n = m.shape[0]
        if not np.allclose(m, m.T, rtol=1e-10, atol=0.0):
            raise ParameterError("mass must be symmetric (kg)")
        try:
            np.linalg.cholesky(m)
        except np.linalg.LinAlgError:
            raise ParameterError(f"mass must be positive definite; smallest eigenvalue "
                                 f"{float(np.linalg.eigvalsh(m).min())!r} kg") from None
        c = _matrix("damping", self.damping, n, "N*s/m")
        k = _matrix("stiffness", self.stiffness, n, "N/m")
        g = None
        if self.gyroscopic is not None:
            g = _matrix("gyroscopic", self.gyroscopic, n, "kg*m^2")
            if not np.allclose(g, -g.T, atol=1e-12 * max(np.abs(g).max(), 1e-300)):
                raise ParameterError("gyroscopic must be skew-symmetric (kg*m^2)")
        bumps = tuple(self.bumps) if isinstance(self.bumps, (list, tuple)) else (self.bumps,)
        if not bumps:
            raise ParameterError("bumps must hold at least one RotorBump")
        for b in bumps:
            if not isinstance(b, RotorBump):
                raise ParameterError(f"bumps must be RotorBump objects, got {type(b).__name__}")
            if max(b.dofs) >= n:
                raise ParameterError(f"bump {b.name!r}: dofs {b.dofs} out of range for {n} DOFs")
        names = tuple(str(i) for i in range(n)) if self.dof_names is None else tuple(self.dof_names)
        if len(names) != n or len(set(names)) != n:
            raise ParameterError(f"dof_names must be {n} distinct names, got {self.dof_names!r}")
        groups = {}
        for i, b in enumerate(bumps):
            groups.setdefault(b.model, []).append(i)
        grp = tuple((mdl, np.array(ix), np.stack([bumps[j].direction(n) for j in ix]),
                     np.array([bumps[j].preload_m for j in ix])) for mdl, ix in groups.items())
        for attr, val in (("mass", m), ("damping", c), ("stiffness", k), ("gyroscopic", g),
                          ("bumps", bumps), ("dof_names", names), ("_groups", grp)):
            object.__setattr__(self, attr, val)

    @property
    def n_dofs(self) -> int:
        """Number of DOFs."""
        return self.mass.shape[0]

    @property
    def directions(self) -> np.ndarray:
        """Projection rows of all bumps, shape (n_bumps, n) (dimensionless)."""
        return np.stack([b.direction(self.n_dofs) for b in self.bumps])

    @property
    def preloads(self) -> np.ndarray:
        """Preload deflections ``x0_b`` (m), shape (n_bumps,)."""
        return np.array([b.preload_m for b in self.bumps])


@dataclass(frozen=True)
class Excitation:
    """Force-controlled excitation of a :class:`RotorSystem`.

    Parameters
    ----------
    static_force : array_like, shape (n,), optional
        Constant force, e.g. gravity (N).
    cosine_force, sine_force : array_like, shape (n,), optional
        Harmonic force ``Fc cos(w t) + Fs sin(w t)`` at the response frequency (N).
    unbalance : sequence of (ix, iy, m_e, phase), optional
        Unbalances: DOF pair, ``m e`` (kg*m, >= 0) and phase (rad); force
        ``m e Omega^2 (cos(Omega t + phase), sin(Omega t + phase))``, forward
        whirl, so only synchronous solves (``speed = omega``) accept it.
    """

    static_force: np.ndarray | None = None
    cosine_force: np.ndarray | None = None
    sine_force: np.ndarray | None = None
    unbalance: tuple = ()

    def __post_init__(self):
        for name in ("static_force", "cosine_force", "sine_force"):
            v = getattr(self, name)
            if v is not None:
                a = _v.array(name, v, unit="N")
                if a.ndim != 1:
                    raise ParameterError(f"{name} must be a 1-D force vector (N), got shape {a.shape}")
                object.__setattr__(self, name, a)
        ub = []
        for u in self.unbalance:
            try:
                ix, iy, me, ph = u
            except (TypeError, ValueError):
                raise ParameterError(f"unbalance entries are (ix, iy, m_e_kg_m, phase_rad), got {u!r}") \
                    from None
            if not all(isinstance(i, (int, np.integer)) and not isinstance(i, (bool, np.bool_))
                       and i >= 0 for i in (ix, iy)) or ix == iy:
                raise ParameterError(f"unbalance DOFs must be two distinct indices >= 0, got {(ix, iy)!r}")
            ub.append((int(ix), int(iy), _v.scalar("unbalance m_e", me, low=0.0, unit="kg*m"),
                       _v.scalar("unbalance phase", ph, unit="rad")))
        object.__setattr__(self, "unbalance", tuple(ub))

    def harmonics(self, n_dofs: int, harmonics: int, speed) -> np.ndarray:
        """Force harmonics per point (N), shape (P, n_dofs, 2 harmonics + 1)."""
        w = np.atleast_1d(np.asarray(speed, dtype=float))
        f = np.zeros((w.size, n_dofs, 2 * harmonics + 1))
        for name, col in (("static_force", 0), ("cosine_force", 1), ("sine_force", 2)):
            v = getattr(self, name)
            if v is not None:
                if v.size != n_dofs:
                    raise ParameterError(f"{name} has {v.size} entries; the system has {n_dofs} DOFs")
                f[:, :, col] += v
        for ix, iy, me, ph in self.unbalance:
            if max(ix, iy) >= n_dofs:
                raise ParameterError(f"unbalance DOFs {(ix, iy)} out of range for {n_dofs} DOFs")
            a = me * w**2
            f[:, ix, 1] += a * np.cos(ph)
            f[:, ix, 2] -= a * np.sin(ph)
            f[:, iy, 1] += a * np.sin(ph)
            f[:, iy, 2] += a * np.cos(ph)
        return f

    def scale(self, n_dofs, harmonics, speed) -> np.ndarray:
        """Force scale per point (N): the largest excitation harmonic."""
        return np.abs(self.harmonics(n_dofs, harmonics, speed)).max(axis=(1, 2))


