"""Private input checks and the quiet ROSS import shared by the ROSS adapter modules."""

from __future__ import annotations

import numpy as np

from foilcoeffs.errors import ParameterError


def _speeds(speeds):
    w = _array("speeds", speeds, "rad/s", low=0.0, low_open=True).ravel()
    if w.size == 0:
        raise ParameterError("speeds is empty; allowed: at least one speed (rad/s)")
    d = np.diff(w)
    if np.any(d <= 0.0):
        i = int(np.argmax(d <= 0.0))
        raise ParameterError(
            f"speeds must be strictly increasing; speeds[{i + 1}] = {float(w[i + 1])!r} rad/s "
            f"follows speeds[{i}] = {float(w[i])!r} rad/s")
    return w


def _matrix(name, value, unit):
    m = _array(name, value, unit)
    if m.shape != (2, 2):
        raise ParameterError(f"{name} has shape {m.shape}; allowed shape (2, 2) ({unit}) in (x, y)")
    return m


def _array(name, value, unit, low=None, low_open=False):
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be an array of real numbers ({unit})") from None
    bad = ~np.isfinite(a)
    if bad.any():
        raise ParameterError(f"{name} has a non-finite value {float(a[bad].ravel()[0])!r}; "
                             f"allowed: finite values ({unit})")
    if low is not None:
        bad = a <= low if low_open else a < low
        if bad.any():
            br = "(" if low_open else "["
            raise ParameterError(f"{name} has value {float(a[bad].ravel()[0])!r} out of range; allowed "
                                 f"range {br}{low!r}, inf) {unit}")
    return a


def _scalar(name, value, unit, low=None, low_open=False):
    a = _array(name, value, unit, low=low, low_open=low_open)
    if a.ndim != 0:
        raise ParameterError(f"{name} must be a scalar ({unit}), got shape {a.shape}")
    return float(a)


def _ross():
    """Import ROSS, silencing the REFPROP banner its ``ccp`` dependency prints.

    ROSS pulls in ``ccp``, whose import tries to load the proprietary REFPROP
    library and prints an "ERROR: Could not load REFPROP" banner from C even
    though ROSS's rotordynamics do not need it.  The banner is dropped by
    redirecting the process's stdout/stderr file descriptors during the
    first import only; a genuine ImportError is still raised.
    """
    import sys
    if "ross" in sys.modules:
        return sys.modules["ross"]
    import os
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        import ross
    except ImportError as exc:
        raise ImportError("this function needs ROSS: pip install 'ross-rotordynamics==2.3.0' "
                          "'plotly<6'") from exc
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, devnull):
            os.close(fd)
    return ross
