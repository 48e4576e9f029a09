"""The mass-build fast paths of issue 10 (part 2) against what they replace.

* the time-major extremes used by every amplitude-controlled solve against
  :func:`foilcoeffs.solvers.fourier._peak` (bit for bit, ties and wrap-around included).
"""

import numpy as np
import pytest

from foilcoeffs.solvers.fourier import _basis, _peak
from foilcoeffs.solvers.harmonic import _extremes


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
