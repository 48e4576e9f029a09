"""Solving one chunk of a coefficient table: the per-chunk solvers of :mod:`.build`.

A chunk is an (amplitude block x load block) over all frequencies.
:func:`_solve_chunk` runs it with one BLAS thread wherever it runs, so the
rounding does not depend on the executor; massless chunks are one batched
solve (large ones warm-started by :func:`_massless_solve`), chunks with a
mass continue every (amplitude, load) pair along frequency.
:func:`_single_blas_thread` is the initializer of ``jobs`` worker processes.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import replace

import numpy as np

from ..errors import ConvergenceWarning
from ..model.closedform import energy_coefficients, liftoff_amplitude, stick_amplitude
from ..model.forcelaw import BumpModel
from ..solvers.amplitude_sweep import _unknowns_of as _unknowns
from ..solvers.amplitude_sweep import _better   # keep the point with the smaller residual
from ..solvers.amplitude_sweep import amplitude_frequency_sweep
from ..solvers.guesses import amplitude_initial_guess
from ..solvers.harmonic import solve_amplitude_batch
from .grid import TableGrid

__all__: list[str] = []

#: Columns of a table and their dtypes (float unless listed).
_FIELDS = ("stiffness", "damping", "converged", "lift_off", "stuck", "residual",
           "truncation_error", "harmonics_used")
_DTYPES = {"converged": bool, "lift_off": bool, "stuck": bool, "harmonics_used": np.int64}

#: Environment variables that cap the thread pools of the common BLAS builds.
_BLAS_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                     "BLIS_NUM_THREADS", "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")


def _single_blas_thread():
    """Worker initializer: one BLAS thread per worker process.

    ``jobs`` workers already occupy ``jobs`` cores; a multi-threaded BLAS in
    each would oversubscribe them (measured: 1.2x instead of 2x at 2 jobs).
    The variables cover workers that load BLAS afresh (spawn, forkserver);
    threadpoolctl also limits a BLAS inherited by fork.
    """
    for var in _BLAS_THREAD_VARS:
        os.environ[var] = "1"
    from threadpoolctl import threadpool_limits
    threadpool_limits(1)


def _solve_chunk(model: BumpModel, grid: TableGrid, method, mass, settings, chunk):
    """Solve one (amplitude block x load block) over all frequencies.

    Every chunk runs with one BLAS thread, wherever it runs (this process, a worker of
    ``jobs``, a Dask worker): the rounding of the batched linear algebra then does not
    depend on the executor, so ``jobs=2`` and Dask builds are bit-identical to serial ones.
    """
    from threadpoolctl import threadpool_limits
    with warnings.catch_warnings(), threadpool_limits(1):
        # The build reports the cells above the truncation tolerance once.
        warnings.simplefilter("ignore", ConvergenceWarning)
        return _solve_chunk_cells(model, grid, method, mass, settings, chunk)


def _solve_chunk_cells(model: BumpModel, grid: TableGrid, method, mass, settings, chunk):
    a0, a1, s0, s1 = chunk
    amp = grid.amplitude_m[a0:a1]
    load = grid.static_load_n[s0:s1]
    omega = 2.0 * np.pi * grid.frequency_hz
    A, F = np.meshgrid(amp, load, indexing="ij")
    shape = (omega.size,) + A.shape
    if method == "eq10":
        k, cw = energy_coefficients(model, F, A, 1.0, on_lift_off="nan")
        stuck = A <= stick_amplitude(model, F)
        lifted = ~stuck & (A >= liftoff_amplitude(model, F))
        res = {"stiffness": np.broadcast_to(k, shape), "damping": cw / omega[:, None, None],
               "converged": np.ones(shape, bool), "lift_off": np.broadcast_to(lifted, shape),
               "stuck": np.broadcast_to(stuck, shape), "residual": np.zeros(shape),
               "truncation_error": np.zeros(shape), "harmonics_used": np.zeros(shape, np.int64)}
        return {f: np.ascontiguousarray(v) for f, v in res.items()}

    res = {f: np.empty(shape, dtype=_DTYPES.get(f, float)) for f in _FIELDS}
    if mass == 0.0:
        # omega does not enter the massless equations: solve once at 1 rad/s,
        # so K and C*omega do not depend on the grid's frequencies at all.
        sol = _massless_solve(model, F.ravel(), A.ravel(), settings)
        k, cw = sol.equivalent_coefficients()
        cw = cw.reshape(A.shape)
        for f, v in (("stiffness", k.reshape(A.shape)), ("converged", sol.converged),
                     ("lift_off", sol.lift_off), ("stuck", sol.stuck), ("residual", sol.residual),
                     ("truncation_error", sol.truncation_error),
                     ("harmonics_used", sol.harmonics_used)):
            res[f][:] = np.reshape(v, A.shape)
        res["damping"][:] = cw / omega[:, None, None]
    else:
        # Every (amplitude, load) pair is continued along frequency as its own
        # chain at the base harmonics, all chains of the chunk in one batch (see
        # amplitude_sweep); then the truncation estimate (and the adaptive
        # harmonics) for every cell at once, from the chains' solutions.
        inner = replace(settings, truncation=False, adaptive=False)
        sol = amplitude_frequency_sweep(model, mass, F.ravel(), A.ravel(), omega, settings=inner)
        if settings.truncation or settings.adaptive:
            P = F.size
            sol = solve_amplitude_batch(model, mass, np.tile(F.ravel(), omega.size),
                                        np.tile(A.ravel(), omega.size), np.repeat(omega, P),
                                        settings=settings,
                                        initial=_unknowns(sol.coefficients, sol.excitation))
        k, c = sol.equivalent_coefficients()
        res["stiffness"][:] = k.reshape(shape)
        res["damping"][:] = c.reshape(shape)
        for f in ("converged", "lift_off", "stuck", "residual", "truncation_error",
                  "harmonics_used"):
            res[f][:] = getattr(sol, f).reshape(shape)
    stuck = res["stuck"]
    res["stiffness"][stuck] = model.k1
    res["damping"][stuck] = 0.0
    return res


#: Massless chunks with at least this many pairs start from solutions
#: interpolated along amplitude / load (see :func:`_massless_solve`).
_WARM_PAIRS = 2048
#: Amplitude-to-load ratios solved for those starting values.
_WARM_RATIOS = 200


def _massless_solve(model, F, A, settings):
    """Massless amplitude-controlled solves of many (load, amplitude) pairs.

    The force law is positively homogeneous (scaling ``x1`` scales ``x2`` and
    the force), so without a mass the solution for ``(lambda F0, lambda a)``
    is ``lambda`` times the one for ``(F0, a)``: it depends on ``a / F0``
    only.  Large chunks first solve ``_WARM_RATIOS`` ratios and start every
    pair from the interpolated, rescaled solution (stuck pairs keep their
    exact closed-form start); a pair that fails from there is solved again
    from the closed-form start, and the better result is kept.  Results agree
    with closed-form starts to the solver tolerance (not bit for bit);
    smaller chunks use the closed-form starts only.
    """
    if F.size < _WARM_PAIRS:
        return solve_amplitude_batch(model, 0.0, F, A, 1.0, settings=settings)
    n = settings.harmonics
    ratio = A / F
    rr = np.geomspace(ratio.min(), ratio.max(), _WARM_RATIOS)
    base = replace(settings, truncation=False, adaptive=False)     # unknowns in the base layout
    ref = solve_amplitude_batch(model, 0.0, 1.0, rr, 1.0, settings=base)
    z = ref.coefficients
    yr = np.concatenate([z[:, :2], z[:, 3:], ref.excitation], axis=1)
    ok = ref.converged
    lr = np.log(ratio)
    y0 = np.stack([np.interp(lr, np.log(rr[ok]), yr[ok, k]) for k in range(yr.shape[1])],
                  axis=1) * F[:, None]
    cold = amplitude_initial_guess(model, 0.0, F, A, 1.0, n)
    stuck = A <= stick_amplitude(model, F)
    y0[stuck] = cold[stuck]
    sol = solve_amplitude_batch(model, 0.0, F, A, 1.0, settings=settings, initial=y0)
    bad = np.nonzero(~sol.converged)[0]
    if bad.size:
        sol = _better(sol, solve_amplitude_batch(model, 0.0, F[bad], A[bad], 1.0,
                                                 settings=settings), bad)
    return sol
