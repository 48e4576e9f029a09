"""Rotor-level multi-harmonic balance of a :class:`SupportedRotor` on :class:`BumpRing` supports.

The equivalent-linear adapters (:mod:`.resonance`, :mod:`.limitcycle`)
replace each ring by amplitude-dependent coefficients.  This module keeps
every bump nonlinear instead: :func:`rotor_system` turns a
:class:`~foilcoeffs.adapters.statespace.SupportedRotor` into a
:class:`foilcoeffs.solvers.rotor_hb.RotorSystem` (each bump of each ring a
Swanson element at its angle with the ring's preload; fixed supports and
cross coupling added to the linear matrices; the gyroscopic matrix kept),
and :func:`unbalance_response` runs the multi-DOF MHB over rotor speed with
Floquet stability, natural or pseudo-arclength continuation.
:func:`unbalance_time_response` is the time-integration reference and
:func:`supported_rotor_from_ross` imports a ROSS rotor's matrices.
"""

from __future__ import annotations

import numpy as np

from foilcoeffs import HarmonicSettings, ParameterError
from foilcoeffs import _validate as _v
from foilcoeffs.solvers.rotor_continuation import RotorSweep, rotor_arclength, rotor_sweep
from foilcoeffs.solvers.rotor_system import Excitation, RotorBump, RotorSystem
from foilcoeffs.solvers.rotor_timeint import RotorTimeResult, integrate_rotor

from ._ss_checks import _resolve, _scalar
from .rotor import BumpRing
from .statespace import SupportedRotor
from .supports import Support

__all__ = ["rotor_system", "unbalance_excitation", "unbalance_response", "unbalance_time_response",
           "supported_rotor_from_ross", "ROSS_LATERAL_DOFS"]

#: Local DOFs of a ROSS 2.x node kept for lateral rotordynamics: x, y and the
#: rotations about x and y (ROSS orders a node's 6 DOFs x, y, z, alpha, beta, theta).
ROSS_LATERAL_DOFS = {"x": 0, "y": 1, "a": 3, "b": 4}


def rotor_system(rotor: SupportedRotor) -> RotorSystem:
    """The rotor with every :class:`BumpRing` bump as a nonlinear Swanson element.

    Parameters
    ----------
    rotor : SupportedRotor
        Supports must be :class:`BumpRing` (nonlinear) or fixed :class:`Support`
        (linear, added to the matrices).  ``cross_stiffness`` (N/m) is added to
        the stiffness; ``gyroscopic`` (kg*m^2) is kept and multiplied by the
        speed of each solve (not by ``rotor.speed_rad_s``).

    Returns
    -------
    RotorSystem

    Raises
    ------
    ParameterError
        If a support is neither a BumpRing nor a fixed Support, or no ring is given.
    """
    if not isinstance(rotor, SupportedRotor):
        raise ParameterError(f"rotor must be a SupportedRotor, got {type(rotor).__name__}")
    c = np.array(rotor.damping, dtype=float)
    k = np.array(rotor.stiffness, dtype=float)
    if rotor.cross_stiffness is not None:
        k = k + rotor.cross_stiffness
    bumps = []
    for s in rotor.supports:
        name = getattr(s, "name", "support")
        if isinstance(s, Support):
            idx = _resolve(s.dofs, rotor.dof_names, name)
            k[np.ix_(idx, idx)] += s.stiffness
            c[np.ix_(idx, idx)] += s.damping
        elif isinstance(s, BumpRing):
            ix, iy = _resolve(s.dofs, rotor.dof_names, name)
            for j, a in enumerate(s.angles_rad):
                bumps.append(RotorBump((ix, iy), float(a), s.model, s.preload_deflection_m,
                                       name=f"{s.name}[{j}]"))
        else:
            raise ParameterError(f"support {name!r} ({type(s).__name__}) has no nonlinear bump model; "
                                 "rotor MHB needs BumpRing or fixed Support supports")
    if not bumps:
        raise ParameterError("supports: the rotor has no BumpRing; its response is linear")
    return RotorSystem(rotor.mass, c, k, tuple(bumps), rotor.gyroscopic, rotor.dof_names)


def unbalance_excitation(rotor: SupportedRotor, unbalance, *, static_force=None) -> Excitation:
    """Excitation of unbalances (and a static force) on a rotor.

    Parameters
    ----------
    rotor : SupportedRotor
    unbalance : dict
        ``{(x_dof, y_dof): m_e}`` or ``{(x_dof, y_dof): (m_e, phase_rad)}``;
        ``m_e`` in kg*m (>= 0), DOFs by name or index.
    static_force : dict or array_like, optional
        ``{dof: force}`` or a full vector (N), e.g. gravity.
    """
    if not isinstance(unbalance, dict) or not unbalance:
        raise ParameterError("unbalance must be a non-empty dict {(x_dof, y_dof): m_e_kg_m}")
    ub = []
    for dofs, val in unbalance.items():
        if isinstance(dofs, (str, bytes)) or not isinstance(dofs, tuple) or len(dofs) != 2:
            _v.fail("unbalance key", _v.shown(dofs), "an (x_dof, y_dof) pair of DOF names or "
                    "indices, e.g. ('x', 'y')", type_error=not isinstance(dofs, tuple))
        if np.ndim(val) == 0:
            me, ph = val, 0.0
        else:
            try:
                me, ph = tuple(val)
            except (TypeError, ValueError):
                _v.fail(f"unbalance[{dofs!r}]", _v.shown(val), "m_e (kg*m) or a pair "
                        "(m_e kg*m, phase rad)", type_error=True)
        ix, iy = _resolve(tuple(dofs), rotor.dof_names, "unbalance")
        ub.append((ix, iy, _scalar("unbalance m_e", me, low=0.0, unit="kg*m"),
                   _scalar("unbalance phase", ph, unit="rad")))
    f0 = None
    if static_force is not None:
        if isinstance(static_force, dict):
            f0 = np.zeros(rotor.n_dofs)
            for d, v in static_force.items():
                f0[rotor.dof_index(d)] += _scalar(f"static_force[{d!r}]", v, unit="N")
        else:
            f0 = _v.real_array("static_force", static_force, unit="N")
            if f0.shape != (rotor.n_dofs,):
                raise ParameterError(f"static_force must have shape ({rotor.n_dofs},), got {f0.shape}")
    return Excitation(static_force=f0, unbalance=tuple(ub))


def unbalance_response(rotor: SupportedRotor, unbalance, speeds, *, harmonics: int = 4,
                       samples: int = 256, static_force=None, method: str = "sequential",
                       settings: HarmonicSettings | None = None, stability: bool = True
                       ) -> RotorSweep:
    """Nonlinear unbalance response over rotor speed by multi-DOF MHB.

    Parameters
    ----------
    rotor : SupportedRotor
        Rotor on :class:`BumpRing` supports (see :func:`rotor_system`).
    unbalance : dict
        ``{(x_dof, y_dof): m_e}`` (kg*m), see :func:`unbalance_excitation`.
    speeds : array_like
        Rotor speeds in sweep order (rad/s), > 0; with ``method="arclength"``
        only the first and last are used (the curve is followed between them).
    harmonics, samples : int
        Harmonics and AFT samples per period (ignored if ``settings``).
    static_force : dict or array_like, optional
        Static force (N), e.g. gravity.
    method : {"sequential", "batch", "arclength"}
        Natural continuation, all points at once, or pseudo-arclength with
        fold detection.
    settings : HarmonicSettings, optional
    stability : bool
        Floquet multipliers at every point.

    Returns
    -------
    RotorSweep
        ``result.amplitude`` per DOF (m), ``floquet``, ``folds`` (rad/s).

    Examples
    --------
    >>> from foilcoeffs import BumpModel
    >>> from foilcoeffs.adapters.rotor import BumpRing, jeffcott_rotor
    >>> r = jeffcott_rotor(15.0)
    >>> rings = [BumpRing(("x", "y"), BumpModel.swanson2006(), 100.0, name=b) for b in "AB"]
    >>> sw = unbalance_response(r.supported(rings), {("x", "y"): 2e-4}, [300.0, 400.0])
    >>> bool(sw.result.converged.all()), bool(sw.stable.all())
    (True, True)
    """
    _v.choice("method", method, ("sequential", "batch", "arclength"))
    system = rotor_system(rotor)
    ex = unbalance_excitation(rotor, unbalance, static_force=static_force)
    st = settings or HarmonicSettings(harmonics=harmonics, samples=samples)
    w = _speeds(speeds)
    if method == "arclength":
        if w.size < 2:
            raise ParameterError("speeds needs at least a start and a stop for method='arclength'")
        return rotor_arclength(system, ex, float(w[0]), float(w[-1]), settings=st,
                               stability=stability)
    return rotor_sweep(system, ex, w, settings=st, stability=stability, method=method)


def unbalance_time_response(rotor: SupportedRotor, unbalance, speeds, *, static_force=None,
                            periods: int = 200, steps_per_period: int = 256) -> RotorTimeResult:
    """The same unbalance response by direct time integration (all bumps nonlinear).

    Parameters
    ----------
    rotor : SupportedRotor
    unbalance : dict
        ``{(x_dof, y_dof): m_e}`` (kg*m).
    speeds : array_like
        Rotor speeds (rad/s), integrated independently (vectorised).
    static_force : dict or array_like, optional
        Static force (N).
    periods, steps_per_period : int
        Run length and step (see :func:`foilcoeffs.solvers.rotor_timeint.integrate_rotor`).
    """
    system = rotor_system(rotor)
    ex = unbalance_excitation(rotor, unbalance, static_force=static_force)
    return integrate_rotor(system, ex, _speeds(speeds), periods=periods,
                           steps_per_period=steps_per_period)


def _speeds(speeds) -> np.ndarray:
    """Rotor speeds as a non-empty 1-D array of finite numbers > 0 (rad/s), named ``speeds``."""
    w = _v.array("speeds", speeds, low=0.0, low_open=True, unit="rad/s")
    if w.ndim > 1:
        _v.fail("speeds", f"an array of shape {w.shape}", "a 1-D list of rotor speeds (rad/s)")
    w = np.atleast_1d(w)
    if w.size == 0:
        _v.fail("speeds", "[] (no speed)", "at least one rotor speed (rad/s) > 0")
    return w


def supported_rotor_from_ross(ross_rotor, rings, *, name: str = "ross_rotor") -> SupportedRotor:
    """A :class:`SupportedRotor` from a ROSS rotor's matrices, on bump rings at given nodes.

    The shaft (and disk) matrices are ROSS's ``M(0)``, ``C(0)``, ``K(0)`` and
    ``G()`` restricted to the lateral DOFs (:data:`ROSS_LATERAL_DOFS`), so the
    ROSS rotor should carry no bearing stiffness of its own (build it with
    zero-coefficient bearing elements at the ring nodes); the gyroscopic
    matrix multiplies the speed of each MHB solve.  DOFs are named
    ``x<node>, y<node>, a<node>, b<node>``.

    Parameters
    ----------
    ross_rotor : ross.Rotor
    rings : dict
        ``{node: BumpRing-or-kwargs}``: a :class:`BumpRing` (its ``dofs`` are
        replaced by the node's x/y) or a dict of :class:`BumpRing` keyword
        arguments (``model``, ``static_load_n``, ``n_bumps``, ``angle0_rad``).
    name : str
        System name.

    Raises
    ------
    ParameterError
        If ``rings`` is empty, names a node the rotor does not have, or the
        rotor's matrices are not 6 DOFs per node.
    """
    import dataclasses
    if not isinstance(rings, dict) or not rings:
        raise ParameterError("rings must be a non-empty dict {node: BumpRing or BumpRing kwargs}")
    ndof = int(getattr(ross_rotor, "number_dof", 6))
    M = np.asarray(ross_rotor.M(0), dtype=float)
    n_nodes = M.shape[0] // ndof
    if ndof != 6 or M.shape[0] % ndof:
        raise ParameterError(f"ross_rotor: expected 6 DOFs per node (ROSS 2.x), got number_dof = {ndof} "
                             f"and {M.shape[0]} DOFs")
    keep, names = [], []
    for node in range(n_nodes):
        for label, loc in ROSS_LATERAL_DOFS.items():
            keep.append(ndof * node + loc)
            names.append(f"{label}{node}")
    ix = np.ix_(keep, keep)
    C = np.asarray(ross_rotor.C(0), dtype=float)[ix]
    K = np.asarray(ross_rotor.K(0), dtype=float)[ix]
    G = np.asarray(ross_rotor.G(), dtype=float)[ix]
    sym = lambda a: 0.5 * (a + a.T)                      # noqa: E731 - rounding of ROSS's assembly
    sups = []
    for node, ring in rings.items():
        if not isinstance(node, (int, np.integer)) or not 0 <= node < n_nodes:
            raise ParameterError(f"rings: node {node!r} is not a node of the rotor (0..{n_nodes - 1})")
        dofs = (f"x{node}", f"y{node}")
        if isinstance(ring, BumpRing):
            sups.append(dataclasses.replace(ring, dofs=dofs))
        elif isinstance(ring, dict):
            sups.append(BumpRing(dofs, **{"name": f"ring{node}", **ring}))
        else:
            raise ParameterError(f"rings[{node}] must be a BumpRing or a dict of its arguments, "
                                 f"got {type(ring).__name__}")
    return SupportedRotor(sym(M[ix]), sym(C), sym(K), tuple(sups), 0.5 * (G - G.T), 0.0, None,
                          tuple(names), name)
