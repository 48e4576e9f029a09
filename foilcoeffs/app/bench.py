"""``foilcoeffs bench``: throughput of the hot paths beside baselines run in the same process.

Machines here are shared and noisy, so every figure is printed with a
baseline measured in the same run and the ratio between them; quote the
ratios.  Each timing is the best of a few repeats.
"""

from __future__ import annotations

import re
import warnings
import time

import numpy as np

from ..solvers.baseline import baseline_harmonic_balance, baseline_sweep
from ..errors import ConvergenceWarning
from ..tables.build import build_table
from ..solvers.continuation import frequency_response
from ..solvers.guesses import describing_function_guess
from ..model.forcelaw import NOMINAL_MASS_KG, BumpModel
from ..tables.grid import TableGrid
from ..solvers.harmonic import HarmonicSettings, solve_batch
from .studies import PAPER_OMEGA
from ..solvers.rotor_bench import rotor_mhb_bench
from ..solvers.timeint import stuck_periodic_state
from ..solvers.timeint_sweep import sine_sweep, sweep_envelope
from .._timing import best_of as _best, bench_row as _row

__all__ = ["run_bench", "format_rows", "target_verdict"]

#: Participating mass of the mass-table benchmarks (kg).
_TABLE_MASS_KG = 0.5
#: The sequential sweep's speed-up over the baseline in release 0.1.0 (README
#: of 0.1.0: 1,000 pts/s against 91-94 pts/s); the target is three times it.
_SEQUENTIAL_BEFORE = 12.0


def run_bench(quick: bool = False) -> list[dict]:
    """Run every benchmark; returns rows (name, value, unit, baseline, ratio, target).

    Parameters
    ----------
    quick : bool
        Fewer repeats, smaller baselines and grids, and without the with-estimate
        repeats of the table rows (a smoke run of every code path, about 20 s).
    """
    rep = 1 if quick else 3
    model = BumpModel.swanson2006()
    # The throughput targets are for the solve itself, like the baseline: the rows with a
    # target run without the n -> 2n truncation estimate, and a row beside each shows the
    # default (with the estimate, which solves every point once more at 2n harmonics).
    bare = HarmonicSettings(truncation=False)
    m = NOMINAL_MASS_KG
    rows = []

    # Force law: 10,000 histories of 512 samples.
    rng = np.random.default_rng(0)
    x = 5e-5 + 2e-5 * np.sin(np.linspace(0, 4 * np.pi, 512)) * rng.uniform(0.2, 1.0, (10_000, 1))
    t, _ = _best(lambda: model.force(x), rep)
    rows.append(_row("force law, 10,000 x 512 samples", t * 1e3, "ms", target="well under 1000 ms"))

    # Swanson's 171-point sweep: batch, sequential continuation, and the plain baseline.
    w = PAPER_OMEGA
    tb, dfb = _best(lambda: frequency_response(model, m, 100.0, 10.0, w, method="batch",
                                               settings=bare), rep)
    ts, dfs = _best(lambda: frequency_response(model, m, 100.0, 10.0, w, settings=bare), rep)
    tbe, dfbe = _best(lambda: frequency_response(model, m, 100.0, 10.0, w, method="batch"), rep)
    t0 = time.perf_counter()
    _, ok0 = baseline_sweep(model, m, 100.0, 10.0, w[::4] if quick else w)
    base_rate = ok0.sum() / (time.perf_counter() - t0)
    rows.append(_row("MHB sweep 171 pts (batch, solve only), converged pts/s", dfb.converged.sum() / tb, "pts/s",
                     base_rate, "per-point scipy root + FD Jacobian + Python-loop Eq. 4",
                     ">= 10,000 pts/s and >= 75x"))
    rows.append(_row("  the same with the truncation estimate (the default), converged pts/s",
                     dfbe.converged.sum() / tbe, "pts/s", base_rate, "same baseline"))
    rows.append(_row("MHB sweep 171 pts (sequential continuation, solve only), converged pts/s",
                     dfs.converged.sum() / ts, "pts/s", base_rate, "same baseline",
                     f">= {3 * _SEQUENTIAL_BEFORE:.0f}x (3x the {_SEQUENTIAL_BEFORE:.0f}x of 0.1.0)"))

    # 10,000 independent points (omega, F0, F1).
    n = 2_000 if quick else 10_000
    wr = rng.uniform(50.0, 900.0, n)
    f0 = rng.uniform(50.0, 400.0, n)
    f1 = rng.uniform(0.01, 0.15, n) * f0
    def batch():
        guess = describing_function_guess(model, m, f0, f1, wr, 4)
        return solve_batch(model, m, f0, f1, wr, initial=guess, settings=bare)
    tt, sol = _best(batch, 1 if quick else 2)
    nb = 10 if quick else 30
    t0 = time.perf_counter()
    okb = sum(baseline_harmonic_balance(model, m, f0[i], f1[i], wr[i])[2] for i in range(nb))
    base_pts = okb / (time.perf_counter() - t0)
    rows.append(_row(f"MHB batch of {n:,} independent points (solve only), converged pts/s",
                     sol.converged.sum() / tt, "pts/s", base_pts, "same baseline, per point",
                     ">= 10,000 pts/s and >= 75x"))
    rows.append(_row("  converged fraction of the batch", sol.converged.mean(), "-"))

    # MHB sweep against a time-integrated slow sweep of comparable accuracy.
    dur = 20.0 if quick else 40.0
    def timed_sweep():
        init = stuck_periodic_state(model, m, 100.0, 10.0, 50.0)
        return sweep_envelope(sine_sweep(model, m, 100.0, 10.0, 50.0, 900.0, dur, initial=init))
    tsw, env = _best(timed_sweep, 1)
    peak_err = abs(env.amplitude.max() / dfb.amplitude.max() - 1)
    rows.append(_row(f"MHB batch sweep time vs a {dur:.0f} s time-integrated sine sweep "
                     f"(peaks agree to {100 * peak_err:.2f} %)", tb, "s", tsw,
                     "time-integrated slow sine sweep (velocity Verlet)", lower_is_better=True))

    # Tables.
    g = TableGrid.default()
    tm, tab = _best(lambda: build_table(model, g.frequency_hz, g.amplitude_m, g.static_load_n,
                                        method="mhb", progress=False), rep)
    rows.append(_row(f"MHB table {g.shape[0]}x{g.shape[1]}x{g.shape[2]} = {g.size:,} cells", tm, "s",
                     target="<= 2 s"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)     # cells above 0.1 % are counted
        ta, _ = _best(lambda: build_table(model, g.frequency_hz, g.amplitude_m, g.static_load_n,
                                          method="mhb", harmonics="auto", progress=False), rep)
    rows.append(_row(f"MHB table, harmonics='auto' (the shipped table), {g.size:,} cells", ta, "s",
                     target="<= 2 s"))
    def mass_table(settings=None):
        return build_table(model, g.frequency_hz, g.amplitude_m, g.static_load_n, method="mhb",
                           mass=_TABLE_MASS_KG, progress=False, settings=settings)
    tmm, tabm = _best(lambda: mass_table(bare), 1 if quick else 2)
    rows.append(_row(f"MHB table {g.size:,} cells with {_TABLE_MASS_KG} kg (solve only), cells/s "
                     f"({int(tabm.converged.sum()):,} converged)", g.size / tmm, "cells/s",
                     base_pts, "same baseline, per point", ">= 75x"))
    if not quick:       # the smoke run skips the with-estimate repeats (tested elsewhere)
        tme, tabe = _best(mass_table, 1)
        rows.append(_row(f"  the same with the truncation estimate (the default), cells/s "
                         f"({int(tabe.converged.sum()):,} converged)", g.size / tme, "cells/s",
                         base_pts, "same baseline, per point"))
    big_mhb = (np.geomspace(5, 2000, 100), np.geomspace(1e-7, 2e-4, 100), np.geomspace(10, 500, 100))
    tml, _ = _best(lambda: build_table(model, *big_mhb, method="mhb", progress=False,
                                       settings=bare), rep)
    rows.append(_row("MHB table 100x100x100 = 1,000,000 cells, massless (solve only)", tml, "s",
                     target="<= 1 s"))
    if not quick:
        tmle, _ = _best(lambda: build_table(model, *big_mhb, method="mhb", progress=False), 1)
        rows.append(_row("  the same with the truncation estimate (the default)", tmle, "s"))
    # Scale-out of a mass build: 2 worker processes (one BLAS thread each) against serial.
    par = ((np.geomspace(5, 2000, 10), np.geomspace(1e-7, 2e-4, 25), np.geomspace(10, 500, 16))
           if quick else
           (np.geomspace(5, 2000, 40), np.geomspace(1e-7, 2e-4, 50), np.geomspace(10, 500, 50)))
    cells = int(np.prod([a.size for a in par]))
    t1, _ = _best(lambda: build_table(model, *par, method="mhb", mass=_TABLE_MASS_KG,
                                      progress=False), 1)
    t2, _ = _best(lambda: build_table(model, *par, method="mhb", mass=_TABLE_MASS_KG, jobs=2,
                                      progress=False), 1)
    rows.append(_row(f"MHB table {cells:,} cells with {_TABLE_MASS_KG} kg, jobs=2", t2, "s", t1,
                     "the same build, serial", ">= 1.8x", lower_is_better=True))
    big = (np.geomspace(5, 2000, 100), np.geomspace(1e-7, 2e-4, 100), np.geomspace(10, 500, 100))
    te, _ = _best(lambda: build_table(model, *big, method="eq10", progress=False), rep)
    rows.append(_row("Eq. 10 table 100x100x100 = 1,000,000 cells", te, "s", target="<= 0.2 s"))

    # Lookup (single point and batch) beside scipy's RegularGridInterpolator.
    try:
        from ._bench_lookup import run_lookup_bench
    except ImportError:           # pragma: no cover - lookup benchmark not available
        run_lookup_bench = None
    if run_lookup_bench is not None:
        rows.extend(run_lookup_bench(tab, repeat=rep))
    if quick:
        for r in rows:
            if r.get("target"):
                r["target"] = "(targets apply to the full run)"
    # Rotor-level MHB sweep beside time integration and linearisation (issue 11).
    rows.extend(rotor_mhb_bench(quick, speeds=np.linspace(100.0, 900.0, 43) if quick else None))
    return rows


_CLAUSE = re.compile(r"\s*(>=|<=|well under)\s*([0-9][0-9,]*(?:\.[0-9]+)?)\s*(x|\S+)?\s*$")


def target_verdict(row) -> str:
    """``"met"``, ``"MISSED"`` or ``""`` (no target, or one this reader cannot evaluate).

    A target is clauses joined by ``and``: ``>= N unit``, ``<= N unit``, ``well under N unit``
    (read as ``<=``; the unit must be the row's) or ``>= Nx`` (the speed-up over the baseline).
    """
    target = row.get("target") or ""
    if not target or target.startswith("("):
        return ""
    ok = True
    for clause in target.split(" and "):
        m = _CLAUSE.match(clause)
        if not m:
            return ""
        op, num, unit = m.group(1), float(m.group(2).replace(",", "")), m.group(3)
        if unit == "x":
            value = row.get("ratio")
        elif unit in (None, row.get("unit")):
            value = row.get("value")
        else:
            return ""
        if value is None:
            return ""
        ok &= value >= num if op == ">=" else value <= num
    return "met" if ok else "MISSED"


def format_rows(rows) -> str:
    """Plain-text table of benchmark rows, with ``met`` / ``MISSED`` beside each target."""
    lines = [f"{'benchmark':<72} {'value':>12} {'unit':<7} {'baseline':>12} {'speed-up':>9}  target"]
    for r in rows:
        b = "" if r.get("baseline") is None else f"{r['baseline']:12.4g}"
        q = "" if r.get("ratio") is None else f"{r['ratio']:8.1f}x"
        verdict = target_verdict(r)
        lines.append(f"{r['name']:<72} {r['value']:12.4g} {r['unit']:<7} {b:>12} {q:>9}  "
                     f"{r.get('target', '')}{'  -> ' + verdict if verdict else ''}")
        if r.get("baseline_name"):
            lines.append(f"{'':<8}baseline: {r['baseline_name']}")
    return "\n".join(lines)
