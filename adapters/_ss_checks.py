"""Private input checks shared by the state-space adapter modules.

Every check raises :class:`foilcoeffs.ParameterError` naming the quantity,
the offending value and the allowed range or shape.
"""

from __future__ import annotations

import json
import math

import numpy as np

from foilcoeffs import ParameterError

#: Relative tolerance of the symmetry / skew-symmetry checks (dimensionless):
#: well above round-off of assembled FE matrices, well below any physical asymmetry.
SYMMETRY_RTOL = 1e-9


def _jsonable(obj):
    """Round-trip ``obj`` through JSON, stringifying what JSON cannot hold."""
    def default(o):
        if isinstance(o, np.ndarray):
            return o.tolist()
        if isinstance(o, (np.floating, np.integer)):
            return o.item()
        return str(o)
    return json.loads(json.dumps(obj, default=default))


def _check_dofs(dofs, name):
    dofs = (dofs,) if isinstance(dofs, (str, int, np.integer)) else tuple(dofs)
    if len(dofs) not in (1, 2):
        raise ParameterError(f"support {name!r} must act on 1 DOF or an (x, y) pair of 2 DOFs, "
                             f"got {len(dofs)}: {dofs}")
    if len(set(dofs)) != len(dofs):
        raise ParameterError(f"support {name!r} names the same DOF twice: {dofs}")
    for d in dofs:
        if isinstance(d, bool) or not isinstance(d, (str, int, np.integer)):
            raise ParameterError(f"support {name!r}: DOFs are names (str) or indices (int), got {d!r}")
    return tuple(int(d) if isinstance(d, np.integer) else d for d in dofs)


def _block(value, n, what, unit):
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{what} must be real numbers ({unit}), got {value!r}") from None
    if arr.ndim == 0:
        arr = float(arr) * np.eye(n)
    elif arr.shape == (n,):
        arr = np.diag(arr)
    if arr.shape != (n, n):
        raise ParameterError(f"{what} must be a scalar, a length-{n} diagonal or a {n}x{n} matrix "
                             f"({unit}), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{what} must be finite ({unit}), got {arr.tolist()}")
    arr = arr.copy()
    arr.setflags(write=False)
    return arr


def _square(name, value, unit, n=None):
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a real matrix ({unit}), got {type(value).__name__}") from None
    if arr.ndim != 2 or arr.shape[0] != arr.shape[1] or arr.shape[0] == 0:
        raise ParameterError(f"{name} must be a non-empty square matrix ({unit}), got shape {arr.shape}")
    if n is not None and arr.shape != (n, n):
        raise ParameterError(f"{name} has shape {arr.shape}; it must match mass, shape ({n}, {n})")
    if not np.all(np.isfinite(arr)):
        i = tuple(int(v) for v in np.argwhere(~np.isfinite(arr))[0])
        raise ParameterError(f"{name} must be finite ({unit}); entry {i} is {float(arr[i])!r}")
    arr.setflags(write=False)
    return arr


def _symmetric(name, arr, skew=False, hint=""):
    other = -arr.T if skew else arr.T
    diff = np.abs(arr - other)
    scale = max(float(np.abs(arr).max()), np.finfo(float).tiny)
    if diff.max() > SYMMETRY_RTOL * scale:
        i, j = (int(v) for v in np.unravel_index(np.argmax(diff), diff.shape))
        kind = "skew-symmetric" if skew else "symmetric"
        raise ParameterError(f"{name} must be {kind}: {name}[{i}, {j}] = {float(arr[i, j])!r} but "
                             f"{name}[{j}, {i}] = {float(arr[j, i])!r} (relative tolerance {SYMMETRY_RTOL}){hint}")


def _resolve(dofs, names, who):
    out = []
    for d in dofs:
        if isinstance(d, str):
            if d not in names:
                raise ParameterError(f"{who!r} refers to DOF {d!r}, which does not exist; "
                                     f"DOFs are {list(names)}")
            out.append(names.index(d))
        else:
            i = int(d)
            if not 0 <= i < len(names):
                raise ParameterError(f"{who!r} refers to DOF index {i}, which does not exist; "
                                     f"allowed range [0, {len(names) - 1}]")
            out.append(i)
    if len(set(out)) != len(out):
        raise ParameterError(f"{who!r} names the same DOF twice: {dofs}")
    return out



def _scalar(name, value, *, low=None, low_open=False, unit=""):
    """``value`` as a finite float, ``> low`` (open) or ``>= low``; else ParameterError."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a real number ({unit}), got {value!r}") from None
    bad = not math.isfinite(v) or (low is not None and (v < low or (low_open and v == low)))
    if bad:
        rng = "(-inf, inf)" if low is None else f"{'(' if low_open else '['}{low!r}, inf)"
        raise ParameterError(f"{name} = {v!r} is out of range; allowed range {rng} {unit}".rstrip())
    return v
