"""Building coefficient tables over frequency x amplitude x static load.

Definition of a cell: ``K + i omega C = G1 / X1``, the first-harmonic bump
force over the first-harmonic tip displacement, at displacement amplitude
``amplitude_m`` (half peak-to-peak) and mean bump force ``static_load_n``.

* ``method="mhb"``: amplitude-controlled harmonic balance
  (:func:`foilcoeffs.solvers.harmonic.solve_amplitude_batch`); the excitation force
  is the unknown that produces the requested amplitude.  With no
  participating mass the harmonic-balance equations do not contain
  ``omega`` at all, so each (amplitude, load) pair is solved once and
  ``K`` and ``C omega`` are the same at every frequency (bit for bit what a
  per-frequency solve returns); large chunks start from solutions
  interpolated in amplitude / load
  (:func:`foilcoeffs.tables.chunks._massless_solve`).  With a mass,
  frequencies are solved in increasing order, each from the previous one's
  solution (continuation), every (amplitude, load) pair as its own chain in
  one batch (:func:`foilcoeffs.solvers.amplitude_sweep.amplitude_frequency_sweep`).
* ``method="eq10"``: the closed forms (:func:`foilcoeffs.energy_coefficients`,
  Eq. 10 corrected), which are frequency-independent in ``K`` and ``C omega``.

Work is cut into chunks along static load and amplitude (frequency
continuation stays inside a chunk).  The chunk layout does not depend on
``jobs`` or the executor, so serial, multi-process and Dask builds give
identical bits.  Worker processes (``jobs > 1``) run one BLAS thread each
(:func:`foilcoeffs.tables.chunks._single_blas_thread`).  With ``checkpoint=DIR``
every finished chunk is stored atomically, and a rerun with the same
arguments reuses it.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import sys
import time
import warnings
import zipfile
from concurrent.futures import ProcessPoolExecutor
from datetime import datetime, timezone

import numpy as np

from .. import _validate as _v
from .._version import __version__
from ..errors import ConvergenceWarning
from ..model.forcelaw import BumpModel
from .grid import TableGrid
from ..solvers.harmonic import HarmonicSettings
from .chunks import _DTYPES, _FIELDS, _single_blas_thread, _solve_chunk
from .storage import atomic_write

__all__ = ["build_table", "cross_check", "METHODS"]

METHODS = ("mhb", "eq10")

#: What a cell means, stored in every table's metadata.
_DEFINITIONS = {
    "mhb": ("K + i*omega*C = G1/X1 of the amplitude-controlled harmonic balance (harmonic "
            "excitation force); amplitude = half peak-to-peak tip displacement; static load = "
            "mean bump force; lift-off cells hold the lifted-off periodic solution (flagged)"),
    "eq10": ("K = in-phase first harmonic, C = W/(pi*omega*x^2) (Swanson 2006 Eq. 10, corrected) "
             "of the loop traced by a harmonic tip displacement; amplitude = half peak-to-peak "
             "tip displacement; static load = midpoint of the force range; lift-off cells are NaN "
             "(flagged)"),
}
#: Target (amplitude, load) pairs per chunk: (massless, with mass).  A
#: massless chunk is one batched solve, so bigger is faster; a chunk with a
#: mass is a batch of frequency chains whose tail (the hardest chain) costs
#: the same whatever the chunk size, but chunks must stay many enough to
#: share out between workers.
_CHUNK_PAIRS = (4096, 256)

def build_table(model: BumpModel, frequency_hz, amplitude_m, static_load_n, method: str = "mhb",
                mass: float = 0.0, harmonics: int = 4, samples: int = 256, jobs: int = 1,
                executor=None, progress: bool = True, checkpoint=None, *,
                chunk_loads: int | None = None, chunk_amplitudes: int | None = None,
                settings: HarmonicSettings | None = None):
    """Precompute equivalent stiffness and damping over a grid.

    Parameters
    ----------
    model : BumpModel
    frequency_hz : array_like
        Frequencies (Hz), strictly increasing, positive.
    amplitude_m : array_like
        Displacement amplitudes, half peak-to-peak (m), strictly increasing, positive.
    static_load_n : array_like
        Mean bump forces (N), strictly increasing, positive.
    method : {"mhb", "eq10"}
        Harmonic balance, or the closed forms of Eq. 10.
    mass : float
        Participating mass moving with the bump tip (kg), >= 0; MHB only.
    harmonics : int or "auto"
        Harmonics kept (MHB only; ignored if ``settings``).  ``"auto"``
        raises them per cell until the n -> 2n change of K and C omega is
        at most 0.1 % (or up to 32 harmonics, see
        :mod:`foilcoeffs.solvers.truncation`); every cell stores its
        estimate and the harmonics used.
    samples : int
        AFT samples per period (MHB only; ignored if ``settings``).
    jobs : int
        Worker processes on this machine, >= 1.
    executor : object, optional
        Anything with ``submit(fn, *args)`` returning futures with
        ``result()``: a ``concurrent.futures`` executor or a
        ``dask.distributed.Client``.  Overrides ``jobs``.
    progress : bool
        Draw a progress bar on stderr when it is a terminal.
    checkpoint : str or path-like, optional
        Directory for finished chunks; a rerun with the same arguments
        reuses them and computes only the rest.
    chunk_loads, chunk_amplitudes : int, optional
        Chunk size along static load and amplitude.  Default: all
        amplitudes, and as many loads as keep a chunk near
        ``_CHUNK_PAIRS`` (amplitude, load) pairs (more for massless
        builds, which are one batched solve per chunk).  The layout depends
        on the grid only, never on ``jobs``.
    settings : HarmonicSettings, optional

    Returns
    -------
    CoefficientTable
        Every cell carries ``converged``, ``lift_off``, ``stuck``,
        ``residual``, ``truncation_error`` and ``harmonics_used``; stuck
        cells hold exactly ``K = k1``, ``C = 0``.
    """
    from .table import CoefficientTable

    _v.instance("model", model, BumpModel, "a foilcoeffs.BumpModel")
    _v.choice("method", method, METHODS)
    grid = TableGrid(frequency_hz, amplitude_m, static_load_n)
    mass = _v.scalar("mass", mass, low=0.0, unit="kg")
    jobs = _v.integer("jobs", jobs, low=1, high=1024)
    if settings is not None:
        _v.instance("settings", settings, HarmonicSettings, "a foilcoeffs.HarmonicSettings or None")
    settings = settings or HarmonicSettings(harmonics=harmonics, samples=samples)
    if executor is not None and not callable(getattr(executor, "submit", None)):
        _v.fail("executor", _v.shown(executor), "None or an object with a submit(fn, *args) "
                "method (a concurrent.futures executor or a dask.distributed.Client)", type_error=True)
    if checkpoint is not None:
        if not isinstance(checkpoint, (str, os.PathLike)) or os.fspath(checkpoint) in ("", b""):
            _v.fail("checkpoint", _v.shown(checkpoint), "None or a directory path (str or os.PathLike)",
                    type_error=not isinstance(checkpoint, (str, os.PathLike)))
        if os.path.exists(checkpoint) and not os.path.isdir(checkpoint):
            _v.fail("checkpoint", repr(os.fspath(checkpoint)), "a directory (or a path that does "
                    "not exist yet); that path is an existing file")
    if method == "eq10" and mass != 0.0:
        _v.fail("mass", repr(mass), "0.0 kg with method='eq10' (the Eq. 10 path is massless; "
                "a mass needs method='mhb')", unit="kg")
    nf, na, ns = grid.shape
    ca = na if chunk_amplitudes is None else _v.integer("chunk_amplitudes", chunk_amplitudes, low=1)
    if chunk_loads is None:
        target = _CHUNK_PAIRS[method == "mhb" and mass > 0.0]
        cl = max(1, target // ca)
    else:
        cl = _v.integer("chunk_loads", chunk_loads, low=1)
    chunks = [(a0, min(a0 + ca, na), s0, min(s0 + cl, ns))
              for s0 in range(0, ns, cl) for a0 in range(0, na, ca)]
    spec = {"model": model.to_dict(), "method": method, "mass_kg": mass,
            "settings": settings.to_dict(), "frequency_hz": grid.frequency_hz.tolist(),
            "amplitude_m": grid.amplitude_m.tolist(), "static_load_n": grid.static_load_n.tolist(),
            "chunks": chunks, "version": __version__}
    key = hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()
    store = _Checkpoint(checkpoint, key) if checkpoint is not None else None
    created = _creation_time(store)

    out = {f: np.empty(grid.shape, dtype=_DTYPES.get(f, float)) for f in _FIELDS}
    results = {}
    todo = []
    for i, c in enumerate(chunks):
        got = store.load(i) if store else None
        if got is not None:
            results[i] = got
        else:
            todo.append(i)
    bar = _Progress(len(chunks), enabled=progress)
    bar.update(len(results))
    bar.preloaded = len(results)
    args = [(i, model, grid, method, mass, settings, chunks[i]) for i in todo]

    def finish(i, res):
        results[i] = res
        if store:
            store.save(i, res)
        bar.update(1)
        _test_pause(len(results) - bar.preloaded)

    if executor is not None:
        futures = [(a[0], executor.submit(_solve_chunk, *a[1:])) for a in args]
        for i, fut in futures:
            finish(i, fut.result())
    elif jobs > 1 and len(args) > 1:
        with ProcessPoolExecutor(max_workers=jobs, initializer=_single_blas_thread) as pool:
            futures = [(a[0], pool.submit(_solve_chunk, *a[1:])) for a in args]
            for i, fut in futures:
                finish(i, fut.result())
    else:
        for a in args:
            finish(a[0], _solve_chunk(*a[1:]))
    bar.close()

    for i, (a0, a1, s0, s1) in enumerate(chunks):
        for f in _FIELDS:
            out[f][:, a0:a1, s0:s1] = results[i][f]
    st = settings.to_dict() if method == "mhb" else {}
    st["mass_kg"] = mass
    meta = {"package": "foilcoeffs", "package_version": __version__, "created_utc": created,
            "build_key": key, "definition": _DEFINITIONS[method]}
    if method == "mhb" and settings.adaptive:
        meta["truncation"] = _truncation_summary(out, settings)
    return CoefficientTable(frequency_hz=grid.frequency_hz, amplitude_m=grid.amplitude_m,
                            static_load_n=grid.static_load_n, method=method, model=model,
                            settings=st, metadata=meta, **out)


def _truncation_summary(out, settings) -> dict:
    """One warning and a metadata record for the cells above the truncation tolerance."""
    ok = out["converged"] & ~out["lift_off"]
    above = ok & ~(out["truncation_error"] <= settings.truncation_tolerance)
    est = out["truncation_error"][ok]
    summary = {"tolerance": settings.truncation_tolerance,
               "max_harmonics": settings.max_harmonics,
               "cells_above_tolerance": int(above.sum()),
               "max_estimate": float(np.nanmax(est)) if np.isfinite(est).any() else None}
    if above.any():
        warnings.warn(ConvergenceWarning(
            f"build_table(harmonics='auto'): {int(above.sum())} of {int(ok.sum())} valid cells "
            f"did not reach the truncation tolerance {settings.truncation_tolerance:g} within "
            f"{settings.max_harmonics} harmonics (largest estimate "
            f"{summary['max_estimate']:.3g}); their truncation_error column says by how much"),
            stacklevel=3)
    return summary


def cross_check(mhb, eq10):
    """Compare an MHB and an Eq. 10 table where both apply.

    Cells count where the MHB table is massless and converged, and both are
    friction-active and clear of lift-off.  Relative deviations of ``K`` and
    ``C`` (MHB over Eq. 10 minus one).

    Parameters
    ----------
    mhb, eq10 : CoefficientTable
        Tables on the same grid.

    Returns
    -------
    dict
        ``cells``, ``max_abs_dev_k``, ``max_abs_dev_c``, ``median_abs_dev_k``,
        ``median_abs_dev_c`` and the coordinates of the worst C cell.
    """
    from .table import CoefficientTable

    for name, t, method in (("mhb", mhb, "mhb"), ("eq10", eq10, "eq10")):
        _v.instance(name, t, CoefficientTable, f"a foilcoeffs.CoefficientTable with method '{method}'")
        if t.method != method:
            _v.fail(name, f"a table with method {t.method!r}", f"a table with method {method!r}")
    for ax in ("frequency_hz", "amplitude_m", "static_load_n"):
        if not np.array_equal(getattr(mhb, ax), getattr(eq10, ax)):
            _v.fail(f"eq10.{ax}", "an axis that differs from mhb." + ax,
                    f"the same axis as mhb.{ax} (cross_check needs the same grid)")
    if mhb.settings.get("mass_kg", 0.0) != 0.0:
        _v.fail("mhb.settings['mass_kg']", repr(float(mhb.settings['mass_kg'])),
                "0.0 kg (cross_check needs a massless MHB table)", unit="kg")
    ok = (mhb.converged & ~mhb.lift_off & ~mhb.stuck & ~eq10.lift_off & ~eq10.stuck)
    with np.errstate(invalid="ignore", divide="ignore"):
        dk = np.abs(mhb.stiffness / eq10.stiffness - 1.0)
        dc = np.abs(mhb.damping / eq10.damping - 1.0)
    if not ok.any():
        return {"cells": 0}
    worst = np.unravel_index(np.argmax(np.where(ok, dc, -1.0)), ok.shape)
    return {"cells": int(ok.sum()), "max_abs_dev_k": float(dk[ok].max()),
            "max_abs_dev_c": float(dc[ok].max()), "median_abs_dev_k": float(np.median(dk[ok])),
            "median_abs_dev_c": float(np.median(dc[ok])),
            "worst_c_cell": {"frequency_hz": float(mhb.frequency_hz[worst[0]]),
                             "amplitude_m": float(mhb.amplitude_m[worst[1]]),
                             "static_load_n": float(mhb.static_load_n[worst[2]])}}


# -- checkpoints, progress, reproducible time stamps ------------------------------------

#: Test hook: ``"k:PATH"`` makes a build create PATH and block after its k-th newly computed
#: chunk (after that chunk is checkpointed), so a test can kill it at a known point.
_PAUSE_ENV = "FOILCOEFFS_TEST_PAUSE_AFTER_CHUNK"


def _test_pause(done: int) -> None:
    spec = os.environ.get(_PAUSE_ENV)
    if not spec:
        return
    k, _, marker = spec.partition(":")
    if done == int(k):
        with open(marker, "w") as fh:
            fh.write(str(os.getpid()))
        while True:                     # until the test's signal ends the process
            time.sleep(0.05)


def _creation_time(store):
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    if epoch is not None:
        t = datetime.fromtimestamp(int(epoch), tz=timezone.utc)
        return t.strftime("%Y-%m-%dT%H:%M:%SZ")
    if store is not None:
        return store.created
    return datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


class _Checkpoint:
    """Directory of finished chunks keyed by the hash of the build arguments."""

    def __init__(self, path, key):
        self.path = os.fspath(path)
        os.makedirs(self.path, exist_ok=True)
        manifest = os.path.join(self.path, "manifest.json")
        if os.path.exists(manifest):
            try:
                with open(manifest) as fh:
                    info = json.load(fh)
                if not isinstance(info, dict) or "created_utc" not in info:
                    raise ValueError("no created_utc member")
            except (ValueError, UnicodeDecodeError) as exc:
                _v.fail("checkpoint", repr(self.path),
                        f"a checkpoint directory with a readable manifest.json; its manifest is "
                        f"damaged ({exc}): delete the directory or pass --no-checkpoint")
            if info.get("build_key") != key:
                _v.fail("checkpoint", repr(self.path),
                        f"a directory of this build (key {key[:12]}...); that directory belongs "
                        f"to a different build (key {str(info.get('build_key', '?'))[:12]}...): "
                        "use another directory, delete it, or pass --no-checkpoint")
            self.created = info["created_utc"]
        else:
            self.created = datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
            atomic_write(manifest, json.dumps({"build_key": key, "created_utc": self.created},
                                                    indent=1).encode())

    def _file(self, i):
        return os.path.join(self.path, f"chunk_{i:05d}.npz")

    def load(self, i):
        f = self._file(i)
        if not os.path.exists(f):
            return None
        try:
            with np.load(f) as z:
                return {k: z[k] for k in _FIELDS}
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
            # A chunk is a cache of work done: a damaged one is computed again, not trusted.
            warnings.warn(f"checkpoint chunk {f} is damaged ({type(exc).__name__}: {exc}); "
                          "computing that chunk again", UserWarning, stacklevel=2)
            return None

    def save(self, i, res):
        import io
        buf = io.BytesIO()
        np.savez(buf, **{k: res[k] for k in _FIELDS})
        atomic_write(self._file(i), buf.getvalue())


class _Progress:
    """Progress on stderr: a bar on a terminal; otherwise (a pipe, a log file) one ``logging``
    line (logger ``foilcoeffs.build``, level INFO) at every 10 % of the chunks."""

    def __init__(self, total, enabled=True):
        self.total, self.done = total, 0
        self.enabled = enabled
        self.on = enabled and hasattr(sys.stderr, "isatty") and sys.stderr.isatty()
        self.t0 = time.perf_counter()
        self.logged = 0                  # tenths already reported

    def update(self, n):
        self.done += n
        if self.on:
            frac = self.done / max(self.total, 1)
            bar = "#" * int(30 * frac)
            sys.stderr.write(f"\r  [{bar:<30}] {self.done}/{self.total} chunks "
                             f"{time.perf_counter() - self.t0:6.1f} s")
            sys.stderr.flush()
        elif self.enabled and n:
            tenth = (10 * self.done) // max(self.total, 1)
            if tenth > self.logged:
                self.logged = tenth
                logging.getLogger("foilcoeffs.build").info(
                    "build progress: %d/%d chunks (%d %%), %.1f s", self.done, self.total,
                    100 * self.done // max(self.total, 1), time.perf_counter() - self.t0)

    def close(self):
        if self.on:
            sys.stderr.write("\n")
            sys.stderr.flush()
