"""Benchmark of the rotor MHB speed sweep against time integration and linearisation.

The case: a rigid 15 kg rotor on two rings of 4 Swanson bumps (nominal
bump, 100 N midpoint preload per bump), a 300 N*s/m linear damper (so the
stuck, linear regime settles in time integration too), unbalance
``m e = 3e-4 kg*m``, 171 speeds from 100 to 900 rad/s.  Rows, each beside a
baseline measured in the same process:

* MHB natural continuation with the cheapest setting (harmonics x AFT
  samples) whose largest amplitude error over the speeds is within
  :data:`ACCURACY` (0.5 %), beside the
  cheapest time integration of the 171 speeds (every bump's exact force law,
  vectorised over speeds) within the same 0.5 % with every speed settled,
  and beside that time integration run one speed at a time;
* the 4-harmonic MHB sweep the issue names, beside the cheapest time
  integration within its own (larger) error;
* the sweep beside the plain one-point-at-a-time loop it replaces (same
  result), and with Floquet stability at every point;
* the self-consistent equivalent linearisation (closed-form loop
  coefficients, circular orbit, amplitude scan) beside the MHB sweep;
* (full run only) the same rotor without its damper, where time integration
  settles only where some bump slides.

Accuracy is stated against a 16-harmonic MHB reference computed in the same
run.  The plain-matrix set-up lives here (solvers layer) so that
``foilcoeffs bench`` can call :func:`rotor_mhb_bench` without the adapters.
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from ..errors import ConvergenceWarning

from ..model.closedform import energy_coefficients
from ..model.forcelaw import BumpModel
from .rotor_continuation import rotor_sweep
from .rotor_system import Excitation, RotorBump, RotorSystem
from .rotor_timeint import integrate_rotor
from .settings import HarmonicSettings
from .._timing import best_of as _best, bench_row as _row

__all__ = ["rotor_mhb_bench", "bench_rotor", "linearised_unbalance_response", "ACCURACY"]

#: Bench case constants (SI).
_MASS_KG, _DAMPING, _PRELOAD_N, _UNBALANCE = 15.0, 300.0, 100.0, 3e-4


def _integrate(*args, **kwargs):
    """:func:`integrate_rotor` without its not-settled warning: the bench counts settled points."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        return integrate_rotor(*args, **kwargs)


def bench_rotor(model: BumpModel | None = None):
    """The bench rotor: ``(RotorSystem, Excitation)`` (see the module docstring)."""
    model = model or BumpModel.swanson2006()
    x0 = 2.0 * _PRELOAD_N / (model.loading_stiffness + model.unloading_stiffness)
    bumps = tuple(RotorBump((0, 1), a, model, x0, name=f"{ring}[{i}]")
                  for ring in "AB" for i, a in enumerate(np.arange(4) * np.pi / 2))
    system = RotorSystem(_MASS_KG * np.eye(2), _DAMPING * np.eye(2), np.zeros((2, 2)), bumps,
                         dof_names=("x", "y"))
    return system, Excitation(unbalance=((0, 1, _UNBALANCE, 0.0),))


def linearised_unbalance_response(model: BumpModel, speeds, *, n_rings: int = 2, n_bumps: int = 4,
                                  grid: int = 240) -> np.ndarray:
    """Largest attracting self-consistent circular-orbit radius of the bench rotor (m).

    Each bump sees amplitude ``r`` with midpoint force
    ``F_pre + (k_L - k_U) r / 2``; the ring is ``(n_bumps / 2) (K + i w C) I``.
    ``r`` solves ``r |K_tot - m w^2 + i w C_tot| = m e w^2``, scanned on a
    geometric grid and refined linearly between sign changes (NaN: none
    below lift-off).

    Parameters
    ----------
    model : BumpModel
    speeds : array_like
        Rotor speeds (rad/s).
    n_rings, n_bumps : int
        Rings and bumps per ring.
    grid : int
        Scan points.
    """
    w = np.asarray(speeds, dtype=float)
    kl, ku = model.loading_stiffness, model.unloading_stiffness
    x0 = 2.0 * _PRELOAD_N / (kl + ku)
    stick = model.gamma_mu * _PRELOAD_N / (model.k1 - 0.5 * model.gamma_mu * (kl - ku))
    r = np.geomspace(1e-3 * stick, (1 - 1e-9) * x0, grid)
    f0 = _PRELOAD_N + 0.5 * (kl - ku) * r
    K, C = energy_coefficients(model, f0[None, :], r[None, :], w[:, None], on_lift_off="nan")
    s = 0.5 * n_bumps * n_rings
    z = np.abs(s * K - _MASS_KG * w[:, None] ** 2 + 1j * w[:, None] * (s * C + _DAMPING))
    g = np.log(_UNBALANCE * w[:, None] ** 2 / z) - np.log(r)
    out = np.full(w.size, np.nan)
    for i in range(w.size):
        gi = g[i]
        if gi[0] < 0:
            out[i] = np.exp(gi[0]) * r[0]
        cross = np.flatnonzero((gi[:-1] > 0) & (gi[1:] <= 0))   # attracting: g falls through 0
        if cross.size:
            j = cross[-1]
            t = gi[j] / (gi[j] - gi[j + 1])
            out[i] = np.exp(np.log(r[j]) + t * np.log(r[j + 1] / r[j]))
    return out


#: The accuracy at which MHB and time integration are compared: the issue's
#: validation bar (MHB within 0.5 % of time integration), as the largest
#: amplitude error over the speeds against a 16-harmonic MHB reference.
ACCURACY = 5e-3

#: MHB settings (harmonics, AFT samples per period) tried for the headline
#: row, cheapest first by harmonics x samples, and the time-integration
#: settings (periods, steps per period) tried, cheapest first by periods x
#: steps.  The 4-harmonic row of the issue runs at the paper's 256 samples.
_MHB_LADDER = ((5, 128), (5, 256), (6, 256), (8, 256))
_MHB_ISSUE = (4, 256)
_TI_LADDER = ((40, 64), (60, 64), (80, 64), (60, 128), (80, 128), (60, 192), (80, 192),
              (60, 256), (80, 256), (100, 256), (150, 256), (200, 512))


def _errors(amp, ref):
    e = np.abs(amp / ref - 1.0)
    return float(np.max(e)), float(np.percentile(e, 95))


def _pairing(ti_runs, err):
    """The cheapest time-integration run as accurate as ``err`` with every speed settled."""
    for run in ti_runs:
        if run["error"] <= err and run["settled"] == run["n"]:
            return run
    return None


def rotor_mhb_bench(quick: bool = False, *, speeds=None, verbose: bool = False) -> list:
    """Rotor MHB sweep in pts/s beside time integration of the same accuracy (same process).

    Pairing rule (same accuracy class): the headline row is MHB with the
    first setting of :data:`_MHB_LADDER` (cheapest first) whose largest
    amplitude error over the speeds is within :data:`ACCURACY` (0.5 %), beside the cheapest
    time-integration setting of :data:`_TI_LADDER` (by periods x steps)
    within the same 0.5 % with every speed settled.  The 4-harmonic row the
    issue names is kept beside the cheapest setting within *its* error.  All
    errors are against a 16-harmonic MHB reference of the same run, and each
    row prints both errors.

    Parameters
    ----------
    quick : bool
        One repeat, and the time-integration ladder stops at the headline
        pairing.
    speeds : array_like, optional
        Rotor speeds (rad/s); default 171 from 100 to 900.
    verbose : bool
        Print the rows as they are measured.

    Returns
    -------
    list of dict
        Rows ``name, value, unit, baseline, baseline_name, ratio, target`` as
        in ``foilcoeffs.app.bench``; ``ratio`` > 1 means MHB is faster.
    """
    w = np.linspace(100.0, 900.0, 171) if speeds is None else np.asarray(speeds, dtype=float)
    n = w.size
    system, ex = bench_rotor()
    model = system.bumps[0].model
    rep = 1 if quick else 3
    rows = []

    def sweep(hs, **kw):
        return rotor_sweep(system, ex, w, settings=HarmonicSettings(harmonics=hs[0], samples=hs[1]),
                           stability=False, **kw)

    ref = rotor_sweep(system, ex, w, settings=HarmonicSettings(harmonics=16, samples=512),
                      stability=False).result.amplitude[:, 0]
    mhb = {}
    for hs in (_MHB_ISSUE,) + _MHB_LADDER:
        t, sw = _best(lambda: sweep(hs), rep)
        emax, e95 = _errors(sw.result.amplitude[:, 0], ref)
        mhb[hs] = dict(time=t, ok=int(sw.result.converged.sum()), error=emax, p95=e95)
        if emax <= ACCURACY and hs != _MHB_ISSUE:
            break
    h_acc = next((hs for hs in _MHB_LADDER if hs in mhb and mhb[hs]["error"] <= ACCURACY),
                 list(mhb)[-1])
    # Time integration, cheapest first, until it is as accurate as the headline MHB row.
    ti_runs = []
    for periods, steps in _TI_LADDER:
        tt, tr = _best(lambda: _integrate(system, ex, w, periods=periods,
                                          steps_per_period=steps), 1)
        emax, _ = _errors(tr.amplitude[:, 0], ref)
        ti_runs.append(dict(time=tt, error=emax, periods=periods, steps=steps,
                            settled=int(tr.settled.sum()), n=n))
        if emax <= ACCURACY and tr.settled.all():
            break
    ti_acc = _pairing(ti_runs, ACCURACY)
    ti4 = _pairing(ti_runs, mhb[_MHB_ISSUE]["error"])
    for run in {id(r): r for r in (ti_acc, ti4) if r is not None}.values():
        if rep > 1:           # the paired settings again: best of ``rep`` like the MHB rows
            tt, _ = _best(lambda: _integrate(system, ex, w, periods=run["periods"],
                                             steps_per_period=run["steps"]), rep - 1)
            run["time"] = min(run["time"], tt)

    def ti_name(run):
        return (f"time integration of the {n} speeds vectorised over speeds, {run['periods']} periods "
                f"x {run['steps']} steps (max error {100 * run['error']:.2f} %, "
                f"{run['settled']}/{n} settled)")

    def mhb_name(hs, extra=""):
        r = mhb[hs]
        return (f"rotor MHB sweep (2 x 4 bumps), {n} speeds, {hs[0]} harmonics, {hs[1]} samples"
                f"{extra}: max error "
                f"{100 * r['error']:.2f} %, 95th pct {100 * r['p95']:.2f} %")

    def rate(hs):
        return mhb[hs]["ok"] / mhb[hs]["time"]

    def ti_rate(run):
        return run["settled"] / run["time"]

    if ti_acc is not None:
        rows.append(_row(mhb_name(h_acc, " (cheapest within 0.5 %)"), rate(h_acc), "pts/s",
                         ti_rate(ti_acc), "cheapest also within 0.5 %: " + ti_name(ti_acc), ">= 100x"))
        rows[-1].update(error=mhb[h_acc]["error"], baseline_error=ti_acc["error"],
                        harmonics=h_acc[0],
                        samples=h_acc[1],
                        baseline_settled=ti_acc["settled"], role="headline")
        # The same setting one speed at a time (how a time-domain sweep is usually run).
        pick = w[np.linspace(0, n, 4, endpoint=False).astype(int)]
        t1 = time.perf_counter()
        for wi in pick:
            _integrate(system, ex, [wi], periods=ti_acc["periods"],
                       steps_per_period=ti_acc["steps"])
        single = pick.size / (time.perf_counter() - t1)
        rows.append(_row(f"  the same MHB sweep ({h_acc[0]} harmonics) beside time integration one "
                         "speed at a time", rate(h_acc), "pts/s", single,
                         f"the same time integration per speed ({pick.size} speeds timed)", ">= 100x"))
    else:
        rows.append(_row(mhb_name(h_acc, " (cheapest within 0.5 %)"), rate(h_acc), "pts/s", None,
                         "no time-integration setting tried reached this accuracy: "
                         + ti_name(ti_runs[-1])))
    if h_acc != _MHB_ISSUE:
        rows.append(_row("  " + mhb_name(_MHB_ISSUE, " (issue's row)"), rate(_MHB_ISSUE), "pts/s",
                         None if ti4 is None else ti_rate(ti4),
                         "cheapest within its error: " + ti_name(ti4) if ti4 is not None else
                         "no time-integration run tried was as accurate with every speed settled"))
        rows[-1].update(error=mhb[_MHB_ISSUE]["error"], harmonics=_MHB_ISSUE[0], role="4 harmonics",
                        baseline_error=None if ti4 is None else ti4["error"])
    # The fast sweep beside the plain one-after-the-other loop (same result, same Newton).
    tl1, _ = _best(lambda: sweep(h_acc, lanes=1), rep)
    rows.append(_row(f"  MHB sweep ({h_acc[0]} harmonics), segments side by side", rate(h_acc),
                     "pts/s",
                     mhb[h_acc]["ok"] / tl1, "the same sweep as a plain one-point-at-a-time loop"))
    tf, swf = _best(lambda: rotor_sweep(system, ex, w, settings=HarmonicSettings(
        harmonics=h_acc[0], samples=h_acc[1]), stability=True), rep)
    rows.append(_row(f"  MHB sweep ({h_acc[0]} harmonics) with Floquet stability at every point",
                     int(swf.result.converged.sum()) / tf, "pts/s",
                     None if ti_acc is None else ti_rate(ti_acc),
                     "the paired time integration, vectorised over speeds"))
    tl, lin = _best(lambda: linearised_unbalance_response(model, w), rep)
    errl = float(np.nanmax(np.abs(lin / ref - 1)))
    rows.append(_row(f"  self-consistent linearisation, {n} speeds (max error {100 * errl:.1f} % "
                     "vs 16-harmonic MHB)", n / tl, "pts/s", rate(h_acc),
                     f"the {h_acc[0]}-harmonic MHB sweep"))
    if not quick:
        rows.append(_undamped_row(system, ex, w, h_acc))
    if verbose:
        for r in rows:
            print(r)
    return rows


#: Time integration of the undamped extra row (periods, steps per period).
_UNDAMPED_TI = (200, 128)


def _undamped_row(system, ex, w, h):
    """Extra row: the bench rotor without its linear damper (full run only).

    Where every bump is stuck the structure has no damping at all, so the
    start-up transient of time integration never decays there; only the
    sliding speeds settle.  The baseline is settled points per second.
    """
    bare = RotorSystem(system.mass, np.zeros_like(system.damping), system.stiffness, system.bumps,
                       dof_names=system.dof_names)
    n = w.size
    t, sw = _best(lambda: rotor_sweep(bare, ex, w, settings=HarmonicSettings(harmonics=h[0],
                                                                             samples=h[1]),
                                      stability=False), 1)
    periods, steps = _UNDAMPED_TI
    tt, tr = _best(lambda: _integrate(bare, ex, w, periods=periods, steps_per_period=steps), 1)
    settled = int(tr.settled.sum())
    return _row(f"  extra: the same rotor WITHOUT the {_DAMPING:.0f} N*s/m damper, MHB {h[0]} "
                "harmonics "
                f"({int(sw.result.converged.sum())}/{n} converged)",
                int(sw.result.converged.sum()) / t, "pts/s", settled / tt if settled else None,
                f"time integration {periods} periods x {steps} steps: only {settled}/{n} speeds "
                "settle (where every bump is stuck nothing damps the start-up transient); "
                "settled pts/s")
