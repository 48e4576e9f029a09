"""What the mass-build speed-ups of issue 10 (part 2) change, against what they replace.

* the time-major extremes used by every amplitude-controlled solve against
  :func:`foilcoeffs.solvers.fourier._peak` (bit for bit, ties and wrap-around included);
* a chunk solved on the retained C heap against the same chunk without it (bit for bit),
  and the page faults that the retained heap removes (an independent count from the kernel).
"""

import resource
import sys

import numpy as np
import pytest

from foilcoeffs import BumpModel
from foilcoeffs.solvers.fourier import _basis, _peak
from foilcoeffs.solvers.harmonic import HarmonicSettings, _extremes
from foilcoeffs.tables import chunks
from foilcoeffs.tables.grid import TableGrid

NOMINAL = BumpModel.swanson2006()
#: Array freshly mapped by glibc outside the retained heap: larger than the
#: 32 MiB mmap threshold set when the outermost retained heap ends (m).
BIG_WORDS = 5_000_000
#: Allocations counted per case.
ALLOCATIONS = 8
#: Inside the retained heap the allocations reuse one heap block: at most
#: this fraction of the page faults taken outside (measured ~0.1 %).
FAULT_RATIO_MAX = 0.2


def _series(rng, b, n):
    z = np.zeros((b, 2 * n + 1))
    z[:, 0] = rng.uniform(-1e-5, 8e-5, b)
    z[:, 1:] = rng.normal(0.0, 1.0, (b, 2 * n)) * rng.uniform(1e-7, 5e-5, (b, 1)) \
        / np.repeat(np.arange(1, n + 1), 2) ** 2
    return z


@pytest.mark.parametrize("n", [1, 4, 8], ids=["n1", "n4", "n8"])
def test_extremes_equal_peak_bit_for_bit(n):
    rng = np.random.default_rng(10 + n)
    b = _basis(n, 256)
    z = _series(rng, 300, n)
    z[0] = 0.0                               # flat series: every sample ties
    z[1, 1:] = 0.0
    z[1, 1] = 1e-5                           # maximum exactly at sample 0 (wrap-around)
    z[2, 1:] = 0.0
    z[2, 2] = 1e-5                           # a sine: extremes between samples
    x = z @ b.E.T
    (hi, rhi), (lo, rlo) = _extremes(b, z, np.ascontiguousarray(x.T))
    hi_ref, rhi_ref = _peak(b, z, x)
    lo_ref, rlo_ref = _peak(b, -z, -x)
    assert np.array_equal(hi, hi_ref) and np.array_equal(lo, lo_ref)
    assert np.array_equal(rhi, rhi_ref) and np.array_equal(rlo, rlo_ref)


@pytest.mark.skipif(not sys.platform.startswith("linux") or chunks._glibc() is None,
                    reason="the retained heap acts through glibc's mallopt")
def test_retained_heap_removes_page_faults_and_nests():
    def faults():
        before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        for _ in range(ALLOCATIONS):
            a = np.ones(BIG_WORDS)           # touched: every fresh page faults
            del a
        return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before

    with chunks._retained_heap():            # leaves the thresholds at _HEAP_AFTER
        pass
    outside = faults()
    with chunks._retained_heap():
        with chunks._retained_heap():        # nested: the inner exit keeps the heap
            pass
        faults()                             # the first allocation grows the heap
        inside = faults()
    assert chunks._heap_depth == 0
    assert outside >= ALLOCATIONS            # each fresh mapping faults (pages or huge pages)
    assert inside <= FAULT_RATIO_MAX * outside, (inside, outside)


def test_chunk_on_retained_heap_is_bit_identical():
    grid = TableGrid(np.geomspace(20, 1500, 6), np.geomspace(1e-6, 1e-4, 5),
                     np.geomspace(20, 300, 3))
    settings = HarmonicSettings()
    chunk = (0, 5, 0, 3)
    from threadpoolctl import threadpool_limits
    with threadpool_limits(1):
        plain = chunks._solve_chunk_cells(NOMINAL, grid, "mhb", 0.5, settings, chunk)
    kept = chunks._solve_chunk(NOMINAL, grid, "mhb", 0.5, settings, chunk)
    for field in chunks._FIELDS:
        assert np.array_equal(plain[field], kept[field], equal_nan=True), field
