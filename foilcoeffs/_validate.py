"""Private input checks shared by the parameter objects and functions.

Each check raises :class:`foilcoeffs.errors.ParameterError` with a message
that names the quantity, the offending value and the allowed range.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import ParameterError


def _first_bad(arr: np.ndarray, bad: np.ndarray) -> str:
    idx = np.argwhere(bad)[0]
    val = float(arr[tuple(idx)] if arr.ndim else arr[()])
    where = f" at index {tuple(int(i) for i in idx)}" if arr.ndim else ""
    return f"{val!r}{where}"


def scalar(name: str, value, *, low=None, high=None, low_open=False,
           high_open=False, unit: str = "") -> float:
    """Return ``value`` as a finite float inside the given interval."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a real number, got {value!r}") from None
    rng = _range_text(low, high, low_open, high_open, unit)
    if not math.isfinite(v):
        raise ParameterError(f"{name} must be finite, got {v!r}; allowed range {rng}")
    if low is not None and (v < low or (low_open and v == low)):
        raise ParameterError(f"{name} = {v!r} is out of range; allowed range {rng}")
    if high is not None and (v > high or (high_open and v == high)):
        raise ParameterError(f"{name} = {v!r} is out of range; allowed range {rng}")
    return v


def array(name: str, value, *, low=None, high=None, low_open=False,
          high_open=False, unit: str = "") -> np.ndarray:
    """Return ``value`` as a float array whose every entry is finite and in range."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be an array of real numbers") from None
    rng = _range_text(low, high, low_open, high_open, unit)
    bad = ~np.isfinite(arr)
    if bad.any():
        raise ParameterError(
            f"{name} must be finite, got {_first_bad(arr, bad)}; allowed range {rng}")
    if low is not None:
        bad = arr <= low if low_open else arr < low
        if bad.any():
            raise ParameterError(
                f"{name} has value {_first_bad(arr, bad)} out of range; allowed range {rng}")
    if high is not None:
        bad = arr >= high if high_open else arr > high
        if bad.any():
            raise ParameterError(
                f"{name} has value {_first_bad(arr, bad)} out of range; allowed range {rng}")
    return arr


def integer(name: str, value, *, low: int, high: int | None = None) -> int:
    """Return ``value`` as an int with ``low <= value <= high``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ParameterError(f"{name} must be an integer, got {value!r}")
    v = int(value)
    if v < low or (high is not None and v > high):
        hi = "inf" if high is None else str(high)
        raise ParameterError(f"{name} = {v} is out of range; allowed range [{low}, {hi}]")
    return v


def _range_text(low, high, low_open, high_open, unit) -> str:
    lo = "-inf" if low is None else repr(float(low))
    hi = "inf" if high is None else repr(float(high))
    left = "(" if (low is None or low_open) else "["
    right = ")" if (high is None or high_open) else "]"
    return f"{left}{lo}, {hi}{right}" + (f" {unit}" if unit else "")
