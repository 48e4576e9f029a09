"""Where the CPU time of a two-worker mass build goes: each function, alone and in a pair.

Two chunks of the 10^5-cell mass build (40 x 50 x 50 cells, 0.5 kg, the
``foilcoeffs bench`` grid) are solved under cProfile, first one after the
other in fresh processes (alone), then both at once in two processes (a
pair); this is repeated ``ROUNDS`` times.  For every function the ratio of
its own time in the pair to its own time alone is printed, for the ten
functions with the most time.  If the pair's CPU inflation came from
memory traffic it would sit in the large-array kernels (``aft``,
``_compose_clips``); if it is the machine slowing both vCPUs down it is the
same in the interpreter-bound functions (``_newton``, ``fun``).  The
measurements are quoted in docs/guide/parallel.md.

Run:  python docs/guide/jobs_inflation_profile.py [chunk chunk]   (default 0 5)
Env:  ROUNDS (default 2).  Linux (fork start method).
"""

import cProfile
import multiprocessing as mp
import os
import pstats
import sys
import tempfile
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import numpy as np                                        # noqa: E402

from foilcoeffs import BumpModel                          # noqa: E402
from foilcoeffs.solvers.settings import HarmonicSettings  # noqa: E402
from foilcoeffs.tables import build                       # noqa: E402
from foilcoeffs.tables.chunks import _solve_chunk         # noqa: E402
from foilcoeffs.tables.grid import TableGrid              # noqa: E402

MODEL = BumpModel.swanson2006()
GRID = TableGrid(np.geomspace(5, 2000, 40), np.geomspace(1e-7, 2e-4, 50), np.geomspace(10, 500, 50))
MASS_KG = 0.5


def _chunks():
    """The chunk layout build_table uses for this grid (all amplitudes, loads in blocks)."""
    na, ns = GRID.shape[1], GRID.shape[2]
    cl = max(1, build._CHUNK_PAIRS[True] // na)
    return [(0, na, s0, min(s0 + cl, ns)) for s0 in range(0, ns, cl)]


def _job(chunk, path):
    prof = cProfile.Profile()
    t0 = time.process_time()
    prof.enable()
    _solve_chunk(MODEL, GRID, "mhb", MASS_KG, HarmonicSettings(), chunk)
    prof.disable()
    prof.dump_stats(path)
    print(f"  {os.path.basename(path)}: {time.process_time() - t0:.2f} s CPU", flush=True)


def _own_times(path):
    out = {}
    for (fname, line, func), v in pstats.Stats(path).stats.items():
        out[f"{os.path.basename(fname)}:{line}({func})"] = v[2]
    return out


def main(ids):
    chunks = _chunks()
    rounds = int(os.environ.get("ROUNDS", "2"))
    tmp = tempfile.mkdtemp()
    for r in range(rounds):
        print(f"round {r}")
        for i in ids:                                  # alone, one after the other
            p = mp.Process(target=_job, args=(chunks[i], f"{tmp}/alone{r}_{i}"))
            p.start()
            p.join()
        pair = [mp.Process(target=_job, args=(chunks[i], f"{tmp}/pair{r}_{i}")) for i in ids]
        for p in pair:
            p.start()
        for p in pair:
            p.join()
        for i in ids:
            a, b = _own_times(f"{tmp}/alone{r}_{i}"), _own_times(f"{tmp}/pair{r}_{i}")
            print(f" chunk {i}: all functions pair/alone = {sum(b.values()) / sum(a.values()):.3f}")
            for k in sorted(a, key=a.get, reverse=True)[:10]:
                print(f"   {k[:60]:60s} {a[k]:7.3f} s {b.get(k, 0.0) / a[k]:6.3f}")


if __name__ == "__main__":
    mp.set_start_method("fork")
    main([int(a) for a in sys.argv[1:]] or [0, 5])
