"""Self-excited whirl limit cycles by multi-harmonic balance, with Floquet stability.

:mod:`.limitcycle` predicts the subsynchronous whirl of a rotor on bump
rings with destabilising cross coupling by equivalent linearisation.  On a
rotor whose identical bearings make several modes marginal at the same
radius, that prediction cannot say which cycle the rotor settles on.
:func:`limit_cycles` answers it: every bump is kept nonlinear
(:func:`.rotor_mhb.rotor_system`), each candidate mode of the prediction is
followed along its amplitude by autonomous MHB
(:mod:`foilcoeffs.solvers.rotor_autonomous`) with the cross coupling scaled
by ``lam``, the cycles of the rotor are the crossings ``lam(A) = 1``, and
each carries its Floquet multipliers (the phase multiplier +1 removed).  The
stable, clean ones are the attracting cycles.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pandas as pd

from foilcoeffs import HarmonicSettings, ParameterError
from foilcoeffs import _validate as _v
from foilcoeffs.solvers.autonomous_refine import MAX_DEPTH, branch_folds, refine_branch
from foilcoeffs.solvers.rotor_autonomous import LimitCycle, amplitude_branch, solve_limit_cycle

from . import limitcycle
from .rotor import BumpRing
from .rotor_mhb import rotor_system
from .statespace import SupportedRotor

__all__ = ["WhirlCycle", "WhirlCycles", "limit_cycles", "mode_guess"]

#: Branch grid: from this factor above the smallest ring stick radius (below
#: it no node slides, the ring is lossless and no cycle exists) ...
_GRID_LOW = 1.02
#: ... to this fraction of the smallest lift-off radius (dimensionless).
_GRID_HIGH = 0.95

#: Two cycles are the same when their whirl frequencies and reference
#: amplitudes agree to this relative tolerance (Newton converges to 1e-9).
_SAME_CYCLE_RTOL = 1e-5

#: Doublings of the harmonics tried on a cycle whose phase multiplier is missing.
_MORE_HARMONICS = 2

#: A fold of ``lam(A)`` this close to 1 (dimensionless) is called out in the
#: message as a saddle-node of cycles.
_FOLD_NEAR = 0.02


@dataclass(frozen=True)
class WhirlCycle:
    """One whirl limit cycle of the rotor.

    Attributes
    ----------
    mode : int
        Index of the candidate mode (in ``WhirlCycles.candidates_rad_s``) it was followed from.
    radius_m : dict
        Per ring name: bump amplitude, the mean of the x and y half peak-to-peak
        displacements at the ring (m) (as :meth:`.whirl.WhirlSimulation.settled_amplitude`).
    amplitude_m : dict
        Per DOF name: half peak-to-peak displacement (m).
    whirl_rad_s : float
        Fundamental whirl frequency (rad/s).
    lam : float
        Factor on the cross coupling (1: the rotor as given).
    multipliers : ndarray of complex
        Floquet multipliers without the phase multiplier.
    phase_multiplier : complex
        The removed multiplier (theory: exactly +1).
    stable, attracting : bool
        Stable: every remaining multiplier within ``1 + STABILITY_MARGIN``;
        attracting: stable and no flag.
    converged, lift_off : bool
    flags : tuple of str
        See :class:`foilcoeffs.solvers.rotor_autonomous.LimitCycle`, and
        ``"stability ambiguous"``: the multipliers say stable but ``lam(A)``
        falls through 1 (the averaging criterion says the amplitude grows).
    cycle : LimitCycle
        The solver result (harmonics in ``cycle.result.coefficients``).
    amplitude_stable : bool or None
        The averaging criterion, independent of the multipliers: ``lam(A)``
        rises through 1 on the branch (a slightly larger cycle needs more
        cross coupling than there is, so it decays back).  It covers the
        amplitude direction only; other modes can still be unstable.
    harmonics : int or None
        Harmonics of the reported solution: the requested ones, or 2 or 4
        times them where the phase multiplier was missing at fewer (see
        :func:`limit_cycles`).
    """

    mode: int
    radius_m: dict
    amplitude_m: dict
    whirl_rad_s: float
    lam: float
    multipliers: np.ndarray
    phase_multiplier: complex
    stable: bool
    attracting: bool
    converged: bool
    lift_off: bool
    flags: tuple
    cycle: LimitCycle
    amplitude_stable: bool | None = None
    harmonics: int | None = None

    @property
    def max_multiplier(self) -> float:
        """Largest modulus of the remaining multipliers (dimensionless)."""
        return float(np.abs(self.multipliers).max()) if self.multipliers.size else 0.0


@dataclass(frozen=True)
class WhirlCycles:
    """Every whirl limit cycle found, with the branches behind them.

    Attributes
    ----------
    cycles : tuple of WhirlCycle
        Sorted by mode, then radius.
    candidates_rad_s : tuple of float
        Describing-function frequencies of the modes followed (rad/s).
    branches : tuple of AutonomousBranch
        ``lam(A)``, ``w(A)`` per candidate mode.
    prediction : LimitCyclePrediction
        The equivalent-linear prediction the guesses came from.
    message : str
    """

    cycles: tuple
    candidates_rad_s: tuple
    branches: tuple
    prediction: object
    message: str

    @property
    def folds(self) -> tuple:
        """Per branch, the interior extrema of ``lam(A)`` (tuple of tuples of dict).

        From :func:`foilcoeffs.solvers.autonomous_refine.branch_folds`:
        ``amplitude_m`` (m), ``lam``, ``kind``.  At a maximum a stable and an
        unstable cycle merge: up to that factor on the cross coupling the
        bumps keep a bounded cycle on that branch.
        """
        return tuple(tuple(branch_folds(b)) for b in self.branches)

    @property
    def attracting(self) -> tuple:
        """The attracting cycles."""
        return tuple(c for c in self.cycles if c.attracting)

    def to_dataframe(self) -> pd.DataFrame:
        """One row per cycle: mode, whirl (rad/s), radius per ring (m), lam, multipliers,
        verdicts, harmonics used, flags."""
        rows = []
        for c in self.cycles:
            row = {"mode": c.mode, "whirl_rad_s": c.whirl_rad_s}
            row.update({f"radius_{k}_m": v for k, v in c.radius_m.items()})
            row.update({"lam": c.lam, "max_multiplier": c.max_multiplier,
                        "phase_multiplier": abs(c.phase_multiplier), "stable": c.stable,
                        "attracting": c.attracting, "amplitude_stable": c.amplitude_stable,
                        "converged": c.converged, "lift_off": c.lift_off,
                        "harmonics": c.harmonics, "flags": ", ".join(c.flags)})
            rows.append(row)
        return pd.DataFrame(rows)


def _rings(rotor):
    rings = [s for s in rotor.supports if isinstance(s, BumpRing)]
    if not rings:
        raise ParameterError("supports: the rotor has no BumpRing, so it has no bump-limited whirl")
    return rings


def _candidates(rotor, rings, pred, radius):
    """Whirl frequencies (rad/s) at ``radius`` (m) of every mode that grows while the rings stick.

    The stuck rotor (every ring at half its stick radius) gives the forward
    modes the cross coupling destabilises; each is made self-consistent at
    ``radius`` from its own frequency (:func:`.limitcycle.mode_eigenvalues`),
    and the prediction's marginal modes are added.  (Starting from the
    prediction's whirl alone misses modes whose supports must be evaluated
    far from that frequency.)
    """
    r0 = 0.5 * min(r.stick_radius_m for r in rings)
    # A stuck ring has no loop, so its coefficients do not depend on the frequency used here.
    w0 = float(pred.whirl_rad_s) if np.isfinite(pred.whirl_rad_s) else 1000.0
    c, k = rotor.matrices_at(w0 / (2 * np.pi), [r0])
    ev = np.linalg.eigvals(limitcycle._first_order(rotor.mass, c, k)[0])
    found = list(pred.marginal_whirl_rad_s)
    if pred.status == "limit_cycle" and not found:
        found.append(float(pred.whirl_rad_s))
    for e in ev[(ev.imag > 0) & (ev.real > 0)]:
        lam = limitcycle.mode_eigenvalues(rotor, radius, omega_guess_rad_s=float(e.imag))
        lam = lam[np.isfinite(lam)]
        if lam.size:        # nearest in the complex plane: keeps the backward twin out
            found.append(float(lam[np.argmin(np.abs(lam - e))].imag))
    out = []
    for w in sorted(found):
        if all(abs(w - f) > _SAME_CYCLE_RTOL * f for f in out):
            out.append(w)
    return tuple(out)


def mode_guess(rotor: SupportedRotor, whirl_rad_s: float, radius_m: float):
    """Complex mode shape of the equivalent-linear rotor nearest ``i whirl`` and its reference DOF.

    Parameters
    ----------
    rotor : SupportedRotor
    whirl_rad_s : float
        Mode frequency (rad/s), > 0.
    radius_m : float
        Whirl radius at which the rings are linearised (m), > 0.

    Returns
    -------
    phi : ndarray of complex, shape (n,)
        Displacement part of the eigenvector, scaled so that ``phi[ref] = radius_m``.
    ref : int
        The ring x DOF that moves most.
    """
    w = _v.scalar("whirl_rad_s", whirl_rad_s, low=0.0, low_open=True, unit="rad/s")
    r = _v.scalar("radius_m", radius_m, low=0.0, low_open=True, unit="m")
    c, k = rotor.matrices_at(w / (2 * np.pi), [r])
    ev, vec = np.linalg.eig(limitcycle._first_order(rotor.mass, c, k)[0])
    j = int(np.argmin(np.abs(ev - 1j * w)))
    phi = vec[:rotor.n_dofs, j]
    xs = [rotor.dof_index(s.dofs[0]) for s in _rings(rotor)]
    ref = max(xs, key=lambda i: abs(phi[i]))
    return r * phi / phi[ref], ref


def limit_cycles(rotor: SupportedRotor, *, harmonics: int = 8, samples: int = 256,
                 floquet_samples: int = 4096, n_amplitudes: int = 16, refine_depth: int = MAX_DEPTH,
                 prediction=None, settings: HarmonicSettings | None = None) -> WhirlCycles:
    """Every whirl limit cycle of a cross-coupled rotor on bump rings, with its stability.

    Parameters
    ----------
    rotor : SupportedRotor
        Rotor on :class:`BumpRing` supports with a destabilising
        ``cross_stiffness`` (N/m); ``gyroscopic`` is multiplied by
        ``rotor.speed_rad_s`` (rad/s).
    harmonics, samples : int
        MHB harmonics and AFT samples per period (ignored if ``settings``).
    floquet_samples : int
        Samples of the history the monodromy matrix is built from, >= ``samples``:
        the stick/slip switches are placed to a fraction of a sample, and the
        phase multiplier comes within ~1e-2 of +1 only from about 2048-4096
        (measured on the validation rotors, see docs/guide/rotorhb.md).
    n_amplitudes : int
        Points of each amplitude branch, >= 4, spaced geometrically from just
        above the smallest ring stick radius to just below lift-off.
    refine_depth : int
        Bisections per grid interval where ``lam(A)`` bends towards 1
        (:func:`foilcoeffs.solvers.autonomous_refine.refine_branch`), >= 0: a
        stable and an unstable cycle close to a fold of ``lam(A)`` can lie
        between two grid points; 0 keeps the grid.
    prediction : LimitCyclePrediction, optional
        From :func:`.limitcycle.predict_limit_cycle` (computed if not given):
        its radius is where the branches start, its marginal modes join the
        candidates (every mode that grows while the rings stick).
    settings : HarmonicSettings, optional

    Returns
    -------
    WhirlCycles
        Every crossing ``lam(A) = 1`` of every branch, refined, flagged and with
        its multipliers (a cycle whose phase multiplier misses +1 is re-solved
        with 2, then 4 times the harmonics, which tells truncation from a real
        doubt; ``WhirlCycle.harmonics`` says what was used); the message names every
        branch without a crossing
        (with its range of ``lam``) and says why when no mode grows at all.

    Examples
    --------
    >>> from foilcoeffs.adapters import limitcycle
    >>> out = limit_cycles(limitcycle.validation_rotor(1e6))
    >>> c = out.attracting[0]
    >>> round(c.radius_m["A"] * 1e6, 2), round(c.whirl_rad_s)      # um, rad/s
    (4.03, 1242)
    """
    if not isinstance(rotor, SupportedRotor):
        raise ParameterError(f"rotor must be a SupportedRotor, got {type(rotor).__name__}")
    kd = rotor.cross_stiffness
    if kd is None or not np.any(kd):
        raise ParameterError("rotor.cross_stiffness is None or zero: nothing drives a self-excited "
                             "whirl (give the destabilising cross coupling, N/m)")
    rings = _rings(rotor)
    st = settings or HarmonicSettings(harmonics=_v.integer("harmonics", harmonics, low=1),
                                      samples=_v.integer("samples", samples, low=4))
    nf = _v.integer("floquet_samples", floquet_samples, low=st.samples)
    fst = dataclasses.replace(st, samples=nf)
    na = _v.integer("n_amplitudes", n_amplitudes, low=4)
    depth = _v.integer("refine_depth", refine_depth, low=0, high=20)
    pred = limitcycle.predict_limit_cycle(rotor) if prediction is None else _v.instance(
        "prediction", prediction, limitcycle.LimitCyclePrediction,
        "a LimitCyclePrediction from foilcoeffs.adapters.limitcycle.predict_limit_cycle")
    lo = _GRID_LOW * min(r.stick_radius_m for r in rings)
    hi = _GRID_HIGH * min(r.liftoff_radius_m for r in rings)
    grid = np.geomspace(lo, hi, na)
    # Branches start at the predicted radius, or (no prediction) just above the stick radius.
    r_start = float(pred.radius_m) if pred.status == "limit_cycle" else float(grid[1])
    cands = _candidates(rotor, rings, pred, r_start)
    if not cands:
        return WhirlCycles((), (), (), pred, "no candidate mode: no mode grows while the rings "
                           f"stick (prediction: {pred.message})")
    base = rotor_system(dataclasses.replace(rotor, cross_stiffness=None))
    speed = float(rotor.speed_rad_s)
    cycles, branches, notes, found = [], [], [], []
    for mode, w in enumerate(cands):
        phi, ref = mode_guess(rotor, w, r_start)
        i0 = int(np.argmin(np.abs(np.log(grid / r_start))))
        up = amplitude_branch(base, kd, grid[i0:], phi, w, 1.0, reference_dof=ref, speed=speed,
                              settings=st)
        down = amplitude_branch(base, kd, grid[:i0 + 1][::-1], phi, w, 1.0, reference_dof=ref,
                                speed=speed, settings=st)
        br = refine_branch(base, kd, _join(down, up), 1.0, speed=speed, settings=st,
                           max_depth=depth)
        branches.append(br)
        if not br.converged.all():
            notes.append(f"mode {mode} ({w:.5g} rad/s): {int((~br.converged).sum())} of "
                         f"{br.converged.size} branch points did not converge")
        if not br.crossings(1.0):
            lm = br.lam[br.converged]
            span = f"{lm.min():.3g} to {lm.max():.3g}" if lm.size else "nowhere converged"
            notes.append(f"mode {mode} ({w:.5g} rad/s): lam(A) does not cross 1 on the grid "
                         f"{lo:.3g} to {hi:.3g} m (lam from {span}"
                         + ("; the cross coupling beats the bump damping at every amplitude"
                            if lm.size and lm.max() < 1.0 else "") + ")")
        for i in br.crossings(1.0):
            f = (1.0 - br.lam[i]) / (br.lam[i + 1] - br.lam[i])
            Qg = br.coefficients[i] + f * (br.coefficients[i + 1] - br.coefficients[i])
            wg = br.omega[i] + f * (br.omega[i + 1] - br.omega[i])
            lc = solve_limit_cycle(base, kd, Qg, wg, 1.0, reference_dof=ref, speed=speed,
                                   settings=st, floquet_settings=fst)
            if any(_same(lc, b, ref) for b in found):
                continue
            found.append(lc)
            lc, h_used = _more_harmonics(base, kd, lc, ref, speed, st, fst)
            rising = bool(br.lam[i + 1] > br.lam[i])
            cycles.append(_summary(rotor, rings, mode, lc, rising, h_used))
    for mode, (w, br) in enumerate(zip(cands, branches)):
        for f in branch_folds(br):
            if f["kind"] != "max":
                continue
            near = abs(f["lam"] - 1.0) <= _FOLD_NEAR
            side = ("a stable and an unstable cycle are about to merge there (saddle-node)"
                    if f["lam"] >= 1.0 else "the stable and unstable cycles merged just short of "
                    "the rotor's cross coupling (saddle-node), so none exists")
            notes.append(f"mode {mode} ({w:.5g} rad/s): lam(A) peaks at {f['lam']:.4g} at "
                         f"{f['amplitude_m']:.3g} m (bounded cycles on this branch up to "
                         f"{f['lam']:.4g} x the cross coupling)"
                         + (f"; within {100 * _FOLD_NEAR:g} % of 1: {side}; small changes of the "
                            "cross coupling or the bumps remove or create them" if near else ""))
    n_att = sum(c.attracting for c in cycles)
    msg = (f"{len(cycles)} limit cycle(s) from {len(cands)} candidate mode(s); {n_att} attracting"
           + "".join(f"; mode {c.mode}: {c.whirl_rad_s:.5g} rad/s, "
                     + ("stable" if c.stable else f"unstable (|mu| = {c.max_multiplier:.3g})")
                     + (f" [{', '.join(c.flags)}]" if c.flags else "") for c in cycles)
           + "".join(f"; {t}" for t in notes))
    return WhirlCycles(tuple(cycles), cands, tuple(branches), pred, msg)


def _more_harmonics(base, kd, lc, ref, speed, st, fst):
    """Re-solve a cycle whose phase multiplier is missing with 2, then 4 times the harmonics.

    The phase multiplier is exactly +1 for the exact orbit; its distance from
    +1 measures how far the truncated orbit's monodromy is from the true one
    (3 % at 8 harmonics on the large validation cycles, 0.2-1 % at 16;
    measured).  Returns the first re-solve that finds it (or the last that
    converged) and its harmonics.
    """
    h = st.harmonics
    for _ in range(_MORE_HARMONICS):
        if "no phase multiplier" not in lc.flags:
            break
        h2 = 2 * h
        Q = np.zeros((lc.result.coefficients.shape[1], 2 * h2 + 1))
        Q[:, :2 * h + 1] = lc.result.coefficients[0]
        lc2 = solve_limit_cycle(base, kd, Q, lc.omega, lc.lam, reference_dof=ref, speed=speed,
                                settings=dataclasses.replace(st, harmonics=h2),
                                floquet_settings=dataclasses.replace(fst, harmonics=h2))
        if not lc2.converged:
            break
        lc, h = lc2, h2
    return lc, h


def _join(down, up):
    """One branch in increasing amplitude from a downward and an upward run sharing their start."""
    cat = lambda a, b: np.concatenate([a[::-1][:-1], b])      # noqa: E731
    return type(up)(cat(down.amplitude, up.amplitude), cat(down.lam, up.lam),
                    cat(down.omega, up.omega), cat(down.coefficients, up.coefficients),
                    cat(down.residual, up.residual), cat(down.converged, up.converged),
                    up.reference_dof, up.harmonics, cat(down.lift_off, up.lift_off),
                    cat(down.stuck, up.stuck))


def _same(a, b, ref):
    return (abs(a.omega - b.omega) <= _SAME_CYCLE_RTOL * abs(b.omega)
            and np.allclose(a.result.amplitude[0], b.result.amplitude[0], rtol=_SAME_CYCLE_RTOL,
                            atol=_SAME_CYCLE_RTOL * b.result.amplitude[0].max()))


def _summary(rotor, rings, mode, lc, rising, harmonics):
    """The rotor-level record of a cycle, its multipliers checked against the branch slope.

    A cycle the multipliers call stable while ``lam(A)`` falls through 1 is
    flagged ``"stability ambiguous"`` (the averaging criterion says its
    amplitude grows).
    """
    flags = list(lc.flags)
    if lc.stable and not rising:
        flags.append("stability ambiguous")
    amp = lc.result.amplitude[0]
    radius = {r.name: float(0.5 * sum(amp[rotor.dof_index(d)] for d in r.dofs)) for r in rings}
    return WhirlCycle(mode, radius, dict(zip(rotor.dof_names, map(float, amp))), lc.omega, lc.lam,
                      lc.multipliers, lc.phase_multiplier, lc.stable, bool(lc.stable and not flags),
                      lc.converged, bool(lc.result.lift_off[0].any()), tuple(flags), lc, rising,
                      harmonics)
