"""A whole bump-foil bearing's structure: static equilibrium, per-bump loads, 2x2 K and C.

Geometry and sign conventions (SI, x/y in the bearing's cross-section):

* bump ``i`` sits at angle ``theta_i``; its outward unit normal is
  ``n_i = (cos theta_i, sin theta_i)``;
* the journal (through the top foil) displaced by ``e`` compresses bump
  ``i`` by ``x1_i = e . n_i - gap_i``; ``gap_i > 0`` is a radial clearance,
  ``gap_i < 0`` an assembly preload (interference).  ``x1_i <= 0``: the bump
  has lost contact and carries nothing (the force law's lift-off);
* the **load** ``W`` is the force the journal applies to the bearing (N): a
  horizontal rotor's weight share is ``W = (0, -m g)`` with ``y`` up.  The
  bumps balance it, ``sum_i f_i n_i = W``.

Load history (a frictional structure's static state depends on it): the
preloaded bumps are loaded on their loading branch at assembly; the load is
then applied proportionally in ``load_steps`` equal steps, the journal moving
straight within each step, each bump following the exact clip law
(:meth:`BumpModel.step`) from its friction-node state at the previous step.
With a clearance and no preload, and loads whose direction is fixed, every
bump in contact is then on its loading branch, ``f = k_L x1``.

Each step is solved exactly: a bump's force against its compression, for a
fixed node state, is continuous, piecewise linear and non-decreasing (slopes
``k_U``, ``k1``, ``k_L``), so the equilibrium minimises a convex, piecewise
quadratic potential; damped Newton with the exact potential as the merit
function ends on the right active set, where one step balances the forces to
rounding.

Dynamic coefficients (:mod:`foilcoeffs.tables.structure_dynamic`).  About that static state each bump in contact gets
``K_i, C_i`` at its own radial amplitude and the frequency, from the closed
forms (:func:`~foilcoeffs.model.closedform.energy_coefficients`, with the
static bump load as the mean force ``F0``) or from a
:class:`~foilcoeffs.tables.table.CoefficientTable`; the 2x2 matrices are
``K = sum_i K_i n_i n_i^T`` (as in :mod:`foilcoeffs.tables.bearing`).  Bumps
out of contact contribute nothing.  Per unit area (for Reynolds-equation
codes): ``K_i / A_i`` with ``A_i`` the foil area the bump supports (angular
pitch times radius times axial length), and the loss factor ``omega C_i / K_i``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from ..errors import LiftOffError, ParameterError
from ..model.forcelaw import BumpModel

__all__ = ["BumpStrip", "BearingStructure", "StaticState", "solve_static"]

#: Relative force balance at which a Newton step is accepted as the equilibrium (plus the
#: rounding floor of the bump compressions, which matters only for tiny loads on large gaps).
BALANCE_RTOL = 1e-13
_MAX_NEWTON = 200
#: Without ``max_deflection_m`` a static bump deflection above this fraction of the bearing
#: radius is flagged with a warning: bump heights of foil bearings are a few per cent of the
#: radius (0.5 mm on 25 mm is 2 %), so 10 % is past any bump, yet far above every real load case.
PLAUSIBLE_DEFLECTION_FRACTION = 0.1
#: A bump whose static load is below this fraction of the most loaded bump's sits at the
#: rounding level of the equilibrium (a bump at 90 deg to the load gets about 1e-16 of it from
#: a journal displacement of 1e-20 m): it is treated as out of contact, as its twin across the
#: ring, whose rounding went the other way, already is.
CONTACT_LOAD_RTOL = 1e-9
#: Most bumps in a strip (a foil bearing has tens to a few hundred): more is a typo, and
#: 1e9 would exhaust the memory before anything is solved.
MAX_BUMPS = 100_000
#: Most load steps of solve_static (the default is 8): 1e9 steps would run for hours.
MAX_LOAD_STEPS = 10_000


def _loaded(state) -> np.ndarray:
    """Bumps of a static state that carry load beyond rounding (bool, shape (N,))."""
    load = state.bump_load_n
    top = float(np.max(load, initial=0.0))
    return state.in_contact & (load > 0) & (load > CONTACT_LOAD_RTOL * top)


@dataclass(frozen=True)
class BumpStrip:
    """One bump strip: ``n_bumps`` bumps from ``start_angle_rad`` at ``pitch_angle_rad`` spacing.

    Parameters
    ----------
    start_angle_rad : float
        Angle of the first bump (rad).
    pitch_angle_rad : float
        Angular pitch between bumps (rad), > 0; also the arc each bump supports.
    n_bumps : int
        Bumps on the strip, >= 1.
    model : BumpModel or sequence of BumpModel
        One model for the whole strip, or one per bump.
    """

    start_angle_rad: float
    pitch_angle_rad: float
    n_bumps: int
    model: object

    def __post_init__(self):
        object.__setattr__(self, "start_angle_rad", _v.scalar("start_angle_rad", self.start_angle_rad, unit="rad"))
        object.__setattr__(self, "pitch_angle_rad", _v.scalar(
            "pitch_angle_rad", self.pitch_angle_rad, low=0.0, low_open=True, unit="rad"))
        n = _v.integer("n_bumps", self.n_bumps, low=1, high=MAX_BUMPS)
        models = (self.model,) * n if isinstance(self.model, BumpModel) else tuple(self.model)
        if len(models) != n or not all(isinstance(m, BumpModel) for m in models):
            raise ParameterError(f"model must be a BumpModel or {n} BumpModels (one per bump), "
                                 f"got {len(models)} items")
        if self.pitch_angle_rad * n > 2 * np.pi * (1 + 1e-12):
            raise ParameterError(f"strip of {n} bumps at pitch_angle_rad = {self.pitch_angle_rad!r} rad "
                                 f"spans more than 2 pi")
        object.__setattr__(self, "model", models)

    @property
    def angles_rad(self) -> np.ndarray:
        """Bump angles (rad)."""
        return self.start_angle_rad + self.pitch_angle_rad * np.arange(self.n_bumps)


@dataclass(frozen=True, eq=False)
class BearingStructure:
    """Frozen description of a bump-foil bearing's structure.

    Parameters
    ----------
    radius_m : float
        Bearing (top-foil) radius (m), > 0.
    axial_length_m : float
        Axial length of the strips (m), > 0.
    strips : sequence of BumpStrip
        The strips; their bumps are numbered strip by strip.
    clearance_m : float or array_like, shape (N,)
        Radial gap between the unloaded journal and each bump (m).  Negative
        is an assembly preload.  Give this or ``preload_m``.
    preload_m : float or array_like, shape (N,), optional
        Assembly interference of each bump (m), i.e. ``clearance_m = -preload_m``.
    max_deflection_m : float or array_like, shape (N,)
        Largest compression a bump can take (m), e.g. its height
        (:attr:`~foilcoeffs.model.geometry.BumpGeometry.max_deflection_m`);
        default ``inf``.  A load needing more is rejected.
    """

    radius_m: float
    axial_length_m: float
    strips: tuple
    clearance_m: object = 0.0
    preload_m: object = None
    max_deflection_m: object = np.inf

    def __post_init__(self):
        object.__setattr__(self, "radius_m", _v.scalar("radius_m", self.radius_m, low=0.0, low_open=True, unit="m"))
        object.__setattr__(self, "axial_length_m", _v.scalar(
            "axial_length_m", self.axial_length_m, low=0.0, low_open=True, unit="m"))
        strips = (self.strips,) if isinstance(self.strips, BumpStrip) else tuple(self.strips)
        if not strips or not all(isinstance(s, BumpStrip) for s in strips):
            raise ParameterError("strips must be a non-empty sequence of BumpStrip")
        object.__setattr__(self, "strips", strips)
        n = sum(s.n_bumps for s in strips)
        if self.preload_m is not None:
            if np.any(np.asarray(self.clearance_m, float) != 0.0):
                raise ParameterError("give clearance_m or preload_m, not both")
            gap = -_per_bump("preload_m", self.preload_m, n, "m")
        else:
            gap = _per_bump("clearance_m", self.clearance_m, n, "m")
        object.__setattr__(self, "clearance_m", gap)
        mx = np.asarray(self.max_deflection_m, float)
        if np.any(np.isnan(mx)) or np.any(mx <= 0):
            raise ParameterError(f"max_deflection_m must be > 0 (m) or inf, got {self.max_deflection_m!r}")
        object.__setattr__(self, "max_deflection_m", np.broadcast_to(mx, (n,)).copy())

    # -- per-bump arrays --------------------------------------------------------
    @property
    def n_bumps(self) -> int:
        """Number of bumps over all strips."""
        return int(self.clearance_m.size)

    @property
    def angle_rad(self) -> np.ndarray:
        """Angle of every bump (rad), strip by strip."""
        return np.concatenate([s.angles_rad for s in self.strips])

    @property
    def normals(self) -> np.ndarray:
        """Outward unit normals ``(N, 2)``."""
        t = self.angle_rad
        return np.stack([np.cos(t), np.sin(t)], axis=1)

    @property
    def models(self) -> tuple:
        """The BumpModel of every bump."""
        return tuple(m for s in self.strips for m in s.model)

    @property
    def strip_index(self) -> np.ndarray:
        """Strip number of every bump."""
        return np.concatenate([np.full(s.n_bumps, i) for i, s in enumerate(self.strips)])

    @property
    def area_m2(self) -> np.ndarray:
        """Foil area supported by each bump: radius x angular pitch x axial length (m^2)."""
        return np.concatenate([np.full(s.n_bumps, self.radius_m * s.pitch_angle_rad * self.axial_length_m)
                               for s in self.strips])

    @classmethod
    def ring(cls, n_bumps: int, model: BumpModel, *, radius_m: float, axial_length_m: float,
             start_angle_rad: float = 0.0, **kwargs) -> "BearingStructure":
        """One strip of ``n_bumps`` equally spaced bumps all round.

        Parameters
        ----------
        n_bumps : int
            Bumps, >= 1, at angular pitch ``2 pi / n_bumps`` (rad).
        model : BumpModel
            Every bump's model.
        radius_m : float
            Bearing radius (m).
        axial_length_m : float
            Axial length (m).
        start_angle_rad : float
            Angle of bump 0 (rad).
        **kwargs
            ``clearance_m``, ``preload_m``, ``max_deflection_m`` of :class:`BearingStructure`.

        Examples
        --------
        >>> from foilcoeffs import BumpModel
        >>> s = BearingStructure.ring(30, BumpModel.swanson2006(), radius_m=0.025,
        ...                           axial_length_m=0.04, clearance_m=3e-6)
        >>> st = solve_static(s, (0.0, -432.0))
        >>> int(st.in_contact.sum()), bool(st.relative_residual < 1e-12)
        (14, True)
        """
        n = _v.integer("n_bumps", n_bumps, low=1)
        return cls(radius_m, axial_length_m, (BumpStrip(start_angle_rad, 2 * np.pi / n, n, model),), **kwargs)


def _per_bump(name, value, n, unit):
    arr = _v.array(name, value, unit=unit)
    if arr.ndim == 0:
        return np.full(n, float(arr))
    if arr.shape != (n,):
        raise ParameterError(f"{name} has shape {arr.shape} but the structure has {n} bumps; "
                             f"give one value per bump (shape ({n},)) or a scalar")
    return arr.copy()


# -- static equilibrium -----------------------------------------------------------

@dataclass(frozen=True, eq=False)
class StaticState:
    """Static equilibrium of a :class:`BearingStructure` under a journal load.

    Attributes
    ----------
    load_n : ndarray, shape (2,)
        Applied load (N).
    displacement_m : ndarray, shape (2,)
        Journal displacement (m).
    deflection_m : ndarray, shape (N,)
        Bump compression ``x1`` (m); ``<= 0`` out of contact.
    bump_load_n : ndarray, shape (N,)
        Static force of each bump (N), 0 out of contact.
    node_m : ndarray, shape (N,)
        Friction-node position of each bump (m), the state after the load history.
    in_contact : ndarray of bool, shape (N,)
    residual_n : float
        ``|sum_i f_i n_i - W|`` (N).
    iterations : int
        Newton iterations over all load steps.
    path_m : ndarray, shape (load_steps + 1, 2)
        Journal displacement after assembly and after each load step (m).
    """

    load_n: np.ndarray
    displacement_m: np.ndarray
    deflection_m: np.ndarray
    bump_load_n: np.ndarray
    node_m: np.ndarray
    in_contact: np.ndarray
    residual_n: float
    iterations: int
    path_m: np.ndarray

    @property
    def relative_residual(self) -> float:
        """Force imbalance over the largest of ``|W|`` and the summed bump loads (-)."""
        return self.residual_n / max(float(np.hypot(*self.load_n)), float(np.sum(self.bump_load_n)), 1e-300)


def _bump_arrays(structure):
    ms = structure.models
    k1 = np.array([m.k1 for m in ms])
    cl = np.array([m.loading_ratio for m in ms])
    cu = np.array([m.unloading_ratio for m in ms])
    return k1, cl, cu, k1 * (1 - cl), k1 * (1 - cu)


def _force(x1, x2p, k1, cl, cu):
    """Clip-law force, its slope d f / d x1 and the new node, for fixed previous node (vectorised)."""
    xp = np.maximum(x1, 0.0)
    lo, hi = cl * xp, cu * xp
    x2 = np.minimum(np.maximum(x2p, lo), hi)
    f = k1 * (xp - x2)
    slope = np.where(x1 <= 0.0, 0.0, np.where(x2p <= lo, k1 * (1 - cl), np.where(x2p >= hi, k1 * (1 - cu), k1)))
    return f, slope, x2


def _potential(x1, x2p, k1, cl, cu, kl, ku):
    """Integral of the force from 0 to ``x1`` for a fixed previous node ``x2p`` >= 0 (J)."""
    a = x2p / cu
    b = x2p / cl
    xp = np.maximum(x1, 0.0)
    p = 0.5 * ku * np.minimum(xp, a) ** 2
    p = p + np.where(xp > a, 0.5 * k1 * ((np.minimum(xp, b) - x2p) ** 2 - (a - x2p) ** 2), 0.0)
    return p + np.where(xp > b, 0.5 * kl * (xp ** 2 - b ** 2), 0.0)


def solve_static(structure: BearingStructure, load_n, *, load_steps: int = 8) -> StaticState:
    """Journal displacement and per-bump loads that balance a static journal load.

    Parameters
    ----------
    structure : BearingStructure
    load_n : array_like, shape (2,)
        Force of the journal on the bearing (N), ``(W_x, W_y)``.
    load_steps : int
        Equal steps in which the load is applied after assembly (>= 1); see
        the module text on the load history.

    Returns
    -------
    StaticState
        Forces balance the load to ``BALANCE_RTOL`` relative.

    Raises
    ------
    LiftOffError
        If the structure cannot carry the load: no bump faces it (every bump
        would lift off), or the equilibrium runs away.
    ParameterError
        If ``load_n`` is not a finite 2-vector, or the load needs a bump to
        deflect past its ``max_deflection_m``.

    Warns
    -----
    UserWarning
        If no ``max_deflection_m`` bounds a bump and its deflection exceeds
        :data:`PLAUSIBLE_DEFLECTION_FRACTION` of ``radius_m``.
    """
    w = _v.array("load_n", load_n, unit="N")
    if w.shape != (2,):
        raise ParameterError(f"load_n must be a 2-vector (W_x, W_y) in N, got shape {w.shape}")
    steps = _v.integer("load_steps", load_steps, low=1, high=MAX_LOAD_STEPS)
    n = structure.normals
    gap = structure.clearance_m
    k1, cl, cu, kl, ku = _bump_arrays(structure)
    wmag = float(np.hypot(*w))
    if wmag > 0 and not np.any(n @ w > 1e-12 * wmag):
        raise LiftOffError(
            f"load_n = ({float(w[0])!r}, {float(w[1])!r}) N points where no bump faces it (bump angles "
            f"{np.degrees(structure.angle_rad.min()):.1f} to {np.degrees(structure.angle_rad.max()):.1f} deg): "
            "every bump would lift off; the structure cannot carry it")
    x2 = cl * np.maximum(-gap, 0.0)                       # assembly: loading branch
    e = np.zeros(2)
    kscale = float(np.sum(kl))
    iters = 0
    path = [e]
    for j in range(1, steps + 1):
        wj = w * j / steps
        e, x2, it = _newton_step(e, wj, x2, n, gap, k1, cl, cu, kl, ku, kscale, structure, w)
        iters += it
        path.append(e)
    x1 = n @ e - gap
    f, _, _ = _force(x1, x2, k1, cl, cu)
    x2 = np.where(x1 > 0, x2, 0.0)
    res = float(np.hypot(*(n.T @ f - w)))
    over = x1 > structure.max_deflection_m
    if np.any(over):
        i = int(np.argmax(x1 - structure.max_deflection_m))
        raise ParameterError(
            f"load_n = ({float(w[0])!r}, {float(w[1])!r}) N needs bump {i} (at {np.degrees(structure.angle_rad[i]):.1f} deg) "
            f"to deflect {float(x1[i])!r} m, past its max_deflection_m = {float(structure.max_deflection_m[i])!r} m: "
            "the structure cannot carry this load")
    bound = PLAUSIBLE_DEFLECTION_FRACTION * structure.radius_m
    loose = ~np.isfinite(structure.max_deflection_m) & (x1 > bound)
    if np.any(loose):
        i = int(np.argmax(np.where(loose, x1, -np.inf)))
        warnings.warn(
            f"load_n = ({float(w[0])!r}, {float(w[1])!r}) N deflects bump {i} (at "
            f"{np.degrees(structure.angle_rad[i]):.1f} deg) by {float(x1[i])!r} m, more than "
            f"{PLAUSIBLE_DEFLECTION_FRACTION:g} x radius_m = {bound!r} m: past any real bump's height. "
            "No max_deflection_m was given, so the force law is used far outside its range; give "
            "max_deflection_m (m, e.g. the bump height) to refuse such a load", UserWarning, stacklevel=2)
    return StaticState(load_n=w, displacement_m=e, deflection_m=x1, bump_load_n=f, node_m=x2,
                       in_contact=x1 > 0, residual_n=res, iterations=iters,
                       path_m=np.array(path))


def _newton_step(e, w, x2p, n, gap, k1, cl, cu, kl, ku, kscale, structure, w_full):
    """Solve one load step from node state ``x2p``; returns (e, new nodes, iterations)."""
    def phi(ev):
        return float(np.sum(_potential(n @ ev - gap, x2p, k1, cl, cu, kl, ku)) - w @ ev)

    def resid(ev):
        return float(np.hypot(*(n.T @ _force(n @ ev - gap, x2p, k1, cl, cu)[0] - w)))

    length = max(float(np.max(np.abs(gap))), float(np.hypot(*w)) / kscale, 1e-300)
    # Regularisation where J is singular (no bump, or bumps along one line, in contact): a spring
    # that is softened 8-fold after every fully accepted step, so a gap of any size is crossed in
    # a few steps, and stiffened again when the line search has to cut the step.
    reg = 1e-3 * kscale / n.shape[0]
    for it in range(1, _MAX_NEWTON + 1):
        x1 = n @ e - gap
        f, s, _ = _force(x1, x2p, k1, cl, cu)
        r = n.T @ f - w
        scale = max(float(np.hypot(*w)), float(np.sum(f)))
        J = (n * s[:, None]).T @ n
        singular = np.linalg.cond(J) > 1e12
        if singular:
            J = J + reg * np.eye(2)
        step = -np.linalg.solve(J, r)
        # Rounding floor: a bump's force carries the rounding of its compression e.n - gap.
        floor = 8 * np.finfo(float).eps * float(np.sum(s * (np.abs(n @ e) + np.abs(gap))))
        if float(np.hypot(*r)) <= BALANCE_RTOL * scale + floor:
            _, _, x2 = _force(x1, x2p, k1, cl, cu)
            return e, x2, it
        # Full Newton step if it lowers the convex potential (or, near the solution where the
        # potential's change is below its rounding, the force imbalance), else backtrack.
        p0, t, r0 = phi(e), 1.0, float(np.hypot(*r))
        g = -(r @ step)                                  # directional derivative is -r.step < 0
        while t > 1e-12 and phi(e + t * step) > p0 - 1e-4 * t * g and resid(e + t * step) >= r0:
            t *= 0.5
        e = e + t * step
        if singular:
            reg = reg / 8.0 if t == 1.0 else reg * 8.0
        if float(np.hypot(*e)) > 1e6 * length:
            break
    raise LiftOffError(
        f"load_n = ({float(w_full[0])!r}, {float(w_full[1])!r}) N: no static equilibrium (the journal runs away, "
        f"|e| = {float(np.hypot(*e))!r} m after {it} Newton steps); the bumps facing the load cannot "
        "carry it")
