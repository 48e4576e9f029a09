"""Solver settings of the harmonic balance (validated, frozen)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _validate as _v

__all__ = ["HarmonicSettings"]

_JACOBIANS = ("analytic", "fd")

#: Harmonics a ``harmonics="auto"`` solve starts from.
AUTO_START_HARMONICS = 4

#: Largest ``harmonics`` accepted (the truncation check solves at twice
#: ``max_harmonics``, so this bounds the check too).
_MAX_HARMONICS = 256

#: Largest ``samples`` (AFT samples per period) accepted: 2**20, 4096 times the
#: default 256.  Each AFT array of one point is then 8 MB; a batch of points holds
#: several of them, so far more would exhaust the memory, while the sampling
#: error of the non-smooth force is long below the solver tolerance there.
#: Scaled samples (truncation check, adaptive levels) are capped at it too.
MAX_SAMPLES = 2 ** 20


@dataclass(frozen=True)
class HarmonicSettings:
    """Solver settings of the harmonic balance.

    Parameters
    ----------
    harmonics : int or "auto"
        Number of harmonics ``n`` kept besides the static offset, >= 1.
        ``"auto"`` starts from 4 and doubles ``n`` per point until the
        change n -> 2n is at most ``truncation_tolerance``, and returns the
        ``2 n`` solution (stored as ``harmonics=4, adaptive=True``).
    samples : int
        AFT samples per period, >= ``2 n + 2`` so the highest harmonic is
        below the Nyquist limit (more reduce aliasing of the non-smooth force),
        and <= :data:`MAX_SAMPLES` (2**20).
    settle_cycles : int
        Periods run through the force law before the one analysed, >= 1.
    tolerance : float
        Convergence limit on the normalised residual (dimensionless), > 0.
    max_iterations : int
        Newton iterations per solve, >= 1.
    jacobian : {"analytic", "fd"}
        Exact Jacobian, or forward differences (fallback, test oracle).
    truncation : bool
        Estimate the truncation error of every point by solving it again
        with ``2 n`` harmonics from its own solution (see
        :mod:`foilcoeffs.solvers.truncation`); False skips the check and
        stores NaN.
    adaptive : bool
        Double ``n`` per point until the estimate is at most
        ``truncation_tolerance`` (set by ``harmonics="auto"``).
    truncation_tolerance : float
        Target of the adaptive mode (dimensionless relative change), > 0;
        default 1e-3 (0.1 %).
    max_harmonics : int
        Largest ``n`` the adaptive mode may return, in [``2 harmonics``, 64];
        points still above the tolerance there are reported with a
        :class:`~foilcoeffs.errors.ConvergenceWarning`.
    """

    harmonics: int = 4
    samples: int = 256
    settle_cycles: int = 1
    tolerance: float = 1e-9
    max_iterations: int = 40
    jacobian: str = "analytic"
    truncation: bool = True
    adaptive: bool = False
    truncation_tolerance: float = 1e-3
    max_harmonics: int = 32

    def __post_init__(self):
        if isinstance(self.harmonics, str):
            if self.harmonics != "auto":
                _v.fail("harmonics", repr(self.harmonics),
                        f"an integer in [1, {_MAX_HARMONICS}] or 'auto'")
            object.__setattr__(self, "harmonics", AUTO_START_HARMONICS)
            object.__setattr__(self, "adaptive", True)
        n = _v.integer("harmonics", self.harmonics, low=1, high=_MAX_HARMONICS)
        _v.integer("samples", self.samples, low=2 * n + 2, high=MAX_SAMPLES)
        _v.integer("settle_cycles", self.settle_cycles, low=1, high=100)
        _v.scalar("tolerance", self.tolerance, low=0.0, low_open=True, high=1.0)
        _v.integer("max_iterations", self.max_iterations, low=1, high=10000)
        if self.jacobian not in _JACOBIANS:
            _v.choice("jacobian", self.jacobian, _JACOBIANS)
        for name in ("truncation", "adaptive"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                _v.fail(name, _v.shown(getattr(self, name)), "True or False", type_error=True)
        _v.scalar("truncation_tolerance", self.truncation_tolerance, low=0.0, low_open=True,
                  high=1.0)
        _v.integer("max_harmonics", self.max_harmonics, low=1, high=64)
        if self.adaptive and self.max_harmonics < 2 * n:
            _v.fail("max_harmonics", str(self.max_harmonics),
                    f"an integer >= 2 harmonics = {2 * n} (the adaptive mode returns at least "
                    f"2 harmonics)")

    @property
    def size(self) -> int:
        """Number of harmonic coefficients ``2 n + 1``."""
        return 2 * self.harmonics + 1

    def to_dict(self) -> dict:
        """Settings as a plain, JSON-serialisable dict."""
        return {"harmonics": self.harmonics, "samples": self.samples,
                "settle_cycles": self.settle_cycles, "tolerance": self.tolerance,
                "max_iterations": self.max_iterations, "jacobian": self.jacobian,
                "truncation": self.truncation, "adaptive": self.adaptive,
                "truncation_tolerance": self.truncation_tolerance,
                "max_harmonics": self.max_harmonics}
