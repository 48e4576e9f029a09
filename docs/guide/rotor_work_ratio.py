"""How much force-law work the rotor MHB sweep saves over time integration, and at what accuracy.

The ``foilcoeffs bench`` rotor row compares wall time, which depends on how
well each side is implemented.  This script counts the work instead, so the
ratio that any implementation of the two methods could reach is visible:

* MHB: every AFT call is counted (series x samples per analysed period, and
  separately the series x samples whose Jacobian is assembled), over the
  whole 171-speed sweep of the bench rotor, per converged point;
* time integration: steps x bumps per speed for the paired setting (80
  periods x 192 steps, every one of the 8 bumps each step).

It also prints the AFT samples per period against the sweep's amplitude
error (against 16 harmonics, 512 samples), and the force-harmonic error of
one AFT call with exact turning points added to the samples, to show what a
cheaper AFT could and could not buy.  Quoted in docs/guide/rotorhb.md.

Run:  python docs/guide/rotor_work_ratio.py
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import numpy as np                                              # noqa: E402

import foilcoeffs.solvers.rotor_hb as rotor_hb                  # noqa: E402
from foilcoeffs.solvers.aft import aft                          # noqa: E402
from foilcoeffs.solvers.fourier import _basis                   # noqa: E402
from foilcoeffs.solvers.rotor_bench import bench_rotor          # noqa: E402
from foilcoeffs.solvers.rotor_continuation import rotor_sweep   # noqa: E402
from foilcoeffs.solvers.settings import HarmonicSettings        # noqa: E402

SPEEDS = np.linspace(100.0, 900.0, 171)
TI_PERIODS, TI_STEPS = 80, 192


def counted_sweep(system, ex, settings):
    """The bench sweep with every AFT call counted (samples of the analysed period)."""
    count = {"samples": 0, "jacobian_samples": 0}

    def counting(model, z, st=HarmonicSettings(), jacobian=True):
        b = np.atleast_2d(z).shape[0] * st.samples
        count["samples"] += b
        count["jacobian_samples"] += b if jacobian else 0
        return aft(model, z, st, jacobian)

    rotor_hb.aft = counting
    try:
        sw = rotor_sweep(system, ex, SPEEDS, settings=settings, stability=False)
    finally:
        rotor_hb.aft = aft
    return sw, count


def with_turning_points(model, Z, h, N):
    """Force harmonics (N) of AFT on N samples plus the exact extremes of each series.

    Each extreme of the tip motion between two samples (root of the series'
    derivative, two Newton steps) is clipped in before the sample after it
    (two clips compose into one, so the play loop is unchanged).
    """
    b = _basis(h, N)
    k = np.arange(1, h + 1)
    th = b.theta
    x = Z @ b.E.T
    dE = np.zeros_like(b.E)
    dE[:, 1::2] = -k * np.sin(np.outer(th, k))
    dE[:, 2::2] = k * np.cos(np.outer(th, k))
    xd = Z @ dE.T
    cl, cu = model.loading_ratio, model.unloading_ratio
    xp = np.maximum(x, 0.0)
    lo, hi = cl * xp, cu * xp
    prev = np.roll(xd, 1, axis=1)
    bi, j = np.nonzero((np.sign(prev) != np.sign(xd)) & (xd != 0))
    t = th[(j - 1) % N] + (2 * np.pi / N) * prev[bi, j] / (prev[bi, j] - xd[bi, j])
    zz = Z[bi]

    def series(t, order):
        c, s = np.cos(np.outer(t, k)), np.sin(np.outer(t, k))
        if order == 0:
            return zz[:, 0] + (zz[:, 1::2] * c).sum(1) + (zz[:, 2::2] * s).sum(1)
        if order == 1:
            return (zz[:, 1::2] * (-k * s)).sum(1) + (zz[:, 2::2] * (k * c)).sum(1)
        return (zz[:, 1::2] * (-k ** 2 * c)).sum(1) + (zz[:, 2::2] * (-k ** 2 * s)).sum(1)

    for _ in range(2):
        t = t - series(t, 1) / series(t, 2)
    xe = np.maximum(series(t, 0), 0.0)
    a2, c2 = lo[bi, j].copy(), hi[bi, j].copy()
    lo[bi, j], hi[bi, j] = np.clip(cl * xe, a2, c2), np.clip(cu * xe, a2, c2)
    state = np.zeros(Z.shape[0])
    x2 = np.empty_like(x)
    for _ in range(2):
        for jj in range(N):
            state = np.minimum(np.maximum(state, lo[:, jj]), hi[:, jj])
            x2[:, jj] = state
    return (model.k1 * (xp - x2)) @ b.P.T


def main():
    system, ex = bench_rotor()
    nb = len(system.bumps)
    ref = rotor_sweep(system, ex, SPEEDS, settings=HarmonicSettings(harmonics=16, samples=512),
                      stability=False).result.amplitude[:, 0]
    ti = TI_PERIODS * TI_STEPS * nb
    print(f"time integration {TI_PERIODS} x {TI_STEPS}: {ti:,} bump-steps per speed")
    print("MHB 5 harmonics, per converged point (bench sweep):")
    for N in (64, 128, 256):
        sw, c = counted_sweep(system, ex, HarmonicSettings(harmonics=5, samples=N))
        ok = int(sw.result.converged.sum())
        err = float(np.max(np.abs(sw.result.amplitude[:, 0] / ref - 1)))
        s, sj = c["samples"] / ok, c["jacobian_samples"] / ok
        print(f"  {N:4d} samples: {s:8.0f} samples ({sj:6.0f} with Jacobian), max amplitude error "
              f"{100 * err:.3f} %; time integration / MHB = {ti / s:5.1f} (analysed period), "
              f"{ti / (2 * s):5.1f} (with the settling period)")
    # A cheaper AFT: exact turning points on the bench sweep's bump series.
    sw = rotor_sweep(system, ex, SPEEDS, settings=HarmonicSettings(harmonics=5), stability=False)
    mdl, _, D, x0 = system._groups[0]
    X = np.einsum("bi,pij->pbj", D, sw.result.coefficients)
    X[:, :, 0] += x0
    Z = X.reshape(-1, 11)
    G_ref = aft(mdl, Z, HarmonicSettings(harmonics=5, samples=8192), jacobian=False).G
    scale = np.abs(G_ref).max(axis=1, keepdims=True)
    print("force-harmonic error of one AFT call (largest over the sweep's bump series, "
          "relative to each series' largest harmonic; reference 8192 samples):")
    for N in (32, 64, 128, 256):
        plain = aft(mdl, Z, HarmonicSettings(harmonics=5, samples=N), jacobian=False).G
        tp = with_turning_points(mdl, Z, 5, N)
        print(f"  {N:4d} samples: plain {np.abs(plain - G_ref).max() / 1:.2e} N "
              f"({np.max(np.abs(plain - G_ref) / scale):.2e}), with exact turning points "
              f"{np.max(np.abs(tp - G_ref) / scale):.2e}")


if __name__ == "__main__":
    main()
