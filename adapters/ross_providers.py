"""Coefficient providers for the ROSS adapter: ``provider(frequency_hz) -> (K, C)``.

Each provider returns the 2 x 2 support stiffness (N/m) and damping
(N*s/m) at one excitation frequency (Hz): from the closed form of one bump
per axis, from a table (one equivalent bump per axis, or a ring of
stations through :func:`foilcoeffs.tables.bearing.support_matrices`), or constant.
"""

from __future__ import annotations

import numpy as np

import foilcoeffs as fc

from foilcoeffs import _validate as _v
from ._ross_checks import _matrix, _scalar

__all__ = ["table_route_provider", "closed_form_provider", "constant_provider", "table_provider", "isotropic_table_provider"]


def closed_form_provider(model, static_load_n, amplitude_m):
    """Isotropic support from the closed-form bump coefficients.

    Each axis is backed by one equivalent bump at the same operating point:
    ``K = diag(K_b, K_b)``, ``C = diag(C_b, C_b)`` with
    ``(K_b, C_b) = foilcoeffs.energy_coefficients(model, static_load_n,
    amplitude_m, 2 pi f)``.  A modelling shortcut for tests and examples;
    a bearing with many bumps at different loads is what
    :func:`table_provider` is for.

    Parameters
    ----------
    model : foilcoeffs.BumpModel
        Bump parameters.
    static_load_n : float
        Static load of the equivalent bump (N), > 0.
    amplitude_m : float
        Vibration amplitude (m), ``0 <= amplitude_m <`` lift-off amplitude.

    Returns
    -------
    callable
        ``provider(frequency_hz) -> (K (N/m), C (N*s/m))``, 2x2 arrays.

    Raises
    ------
    LiftOffError
        If the amplitude lifts the tip off at this static load.
    """
    _v.instance("model", model, fc.BumpModel, "a foilcoeffs.BumpModel")
    f0 = _scalar("static_load_n", static_load_n, "N", low=0.0, low_open=True)
    amp = _scalar("amplitude_m", amplitude_m, "m", low=0.0)
    fc.energy_coefficients(model, f0, amp, 1.0)          # raises LiftOffError early

    def provider(frequency_hz):
        w = 2.0 * np.pi * _scalar("frequency_hz", frequency_hz, "Hz", low=0.0, low_open=True)
        k, c = (float(v) for v in fc.energy_coefficients(model, f0, amp, w))
        return np.diag([k, k]), np.diag([c, c])

    return provider


def constant_provider(K, C):
    """Frequency-independent support matrices.

    Parameters
    ----------
    K : array_like, shape (2, 2)
        Stiffness matrix (N/m) in (x, y).
    C : array_like, shape (2, 2)
        Damping matrix (N*s/m) in (x, y).

    Returns
    -------
    callable
        ``provider(frequency_hz) -> (K, C)``.
    """
    k = _matrix("K", K, "N/m")
    c = _matrix("C", C, "N*s/m")
    return lambda frequency_hz: (k.copy(), c.copy())


def table_provider(table, angle_rad, static_load_n, amplitude_m, **lookup_kwargs):
    """Support matrices of a CoefficientTable through ``foilcoeffs.tables.bearing.support_matrices``.

    Parameters
    ----------
    table : foilcoeffs.tables.table.CoefficientTable
        Coefficient table with a ``frequency_hz`` axis (Hz).
    angle_rad : array_like, shape (N,)
        Angles of the bump stations (rad); station ``i`` acts along
        ``(cos, sin)`` of its angle in ROSS's (x, y), i.e. measured from the
        horizontal x axis towards the vertical y axis.
    static_load_n : float or array_like, shape (N,)
        Static (mean) bump force at each station (N); a scalar applies to all.
    amplitude_m : float or array_like, shape (N,)
        Vibration amplitude at each station (m); a scalar applies to all.
    **lookup_kwargs
        ``method``, ``bounds``, ``invalid``: passed on to
        :meth:`CoefficientTable.lookup` for every station.

    Returns
    -------
    callable
        ``provider(frequency_hz) -> (K (N/m), C (N*s/m))``, the sums
        ``sum_i K_i n_i n_i^T`` and ``sum_i C_i n_i n_i^T``.

    Raises
    ------
    ImportError
        If this installation has no ``foilcoeffs.tables.bearing``.
    """
    try:
        from foilcoeffs.tables.bearing import support_matrices
    except ImportError as exc:
        raise ImportError("table_provider needs foilcoeffs.tables.bearing.support_matrices, which "
                          "this foilcoeffs installation does not provide; "
                          "isotropic_table_provider needs only the table") from exc

    _table(table)
    # checked now, not at the first speed ROSS asks for
    _v.array("angle_rad", angle_rad, unit="rad", allow_empty=False)
    _v.array("static_load_n", static_load_n, low=0.0, low_open=True, unit="N", allow_empty=False)
    _v.array("amplitude_m", amplitude_m, low=0.0, low_open=True, unit="m", allow_empty=False)
    _v.keywords("table_provider", lookup_kwargs, ("method", "bounds", "invalid"))

    def provider(frequency_hz):
        return support_matrices(table, angle_rad, static_load_n, amplitude_m, frequency_hz,
                                **lookup_kwargs)

    return provider


def isotropic_table_provider(table, static_load_n, amplitude_m, **lookup_kwargs):
    """Isotropic support from ``table.lookup``: one equivalent bump per axis.

    The table analogue of :func:`closed_form_provider`:
    ``K = diag(K_b, K_b)``, ``C = diag(C_b, C_b)`` with
    ``(K_b, C_b) = table.lookup(frequency_hz, amplitude_m, static_load_n)``.

    Parameters
    ----------
    table : foilcoeffs.tables.table.CoefficientTable
        Coefficient table (any object with that ``lookup`` signature).
    static_load_n : float
        Static load of the equivalent bump (N), > 0.
    amplitude_m : float
        Vibration amplitude (m), > 0.
    **lookup_kwargs
        Passed to ``table.lookup`` (e.g. ``method``, ``bounds``, ``invalid``).

    Returns
    -------
    callable
        ``provider(frequency_hz) -> (K (N/m), C (N*s/m))``, 2x2 arrays.
    """
    _table(table)
    _v.keywords("isotropic_table_provider", lookup_kwargs, ("method", "bounds", "invalid"))
    f0 = _scalar("static_load_n", static_load_n, "N", low=0.0, low_open=True)
    amp = _scalar("amplitude_m", amplitude_m, "m", low=0.0, low_open=True)

    def provider(frequency_hz):
        f = _scalar("frequency_hz", frequency_hz, "Hz", low=0.0, low_open=True)
        k, c = (float(np.asarray(v)) for v in table.lookup(f, amp, f0, **lookup_kwargs))
        return np.diag([k, k]), np.diag([c, c])

    return provider


def _table(table):
    if not callable(getattr(table, "lookup", None)):
        _v.fail("table", _v.shown(table), "a foilcoeffs.CoefficientTable (an object with a "
                "lookup(frequency_hz, amplitude_m, static_load_n) method)", type_error=True)


def table_route_provider(table, static_load_n, amplitude_m, angle_rad=None, lookup_kwargs=None):
    """The provider of a table bearing: the ring of stations, or one equivalent bump per axis.

    Parameters
    ----------
    table : foilcoeffs.tables.table.CoefficientTable
        Coefficient table (``frequency_hz`` axis in Hz).
    static_load_n, amplitude_m : float or array_like
        Static bump force (N) and vibration amplitude (m), per station when ``angle_rad`` is
        given.
    angle_rad : array_like, optional
        Station angles (rad): :func:`table_provider`; None: :func:`isotropic_table_provider`.
    lookup_kwargs : dict, optional
        ``method``, ``bounds``, ``invalid`` for ``table.lookup``, on either route.
    """
    if angle_rad is None:
        inner = isotropic_table_provider(table, static_load_n, amplitude_m, **(lookup_kwargs or {}))
    else:
        inner = table_provider(table, angle_rad, static_load_n, amplitude_m, **(lookup_kwargs or {}))
    return _at_table_edges(table, inner)


#: ROSS asks at a speed, the table is in Hz: a table edge ``f`` comes back as
#: ``(2 pi f) / (2 pi)``, which differs from ``f`` by an ulp for about one node in six.
#: A frequency this close (relative) outside an edge is that edge, not "out of range".
EDGE_RTOL = 8 * np.finfo(float).eps


def _at_table_edges(table, provider):
    """``provider`` with frequencies within :data:`EDGE_RTOL` outside the table's edges moved onto them."""
    axis = getattr(table, "frequency_hz", None)
    if axis is None or np.size(axis) == 0:
        return provider
    lo, hi = float(np.min(axis)), float(np.max(axis))

    def snapped(frequency_hz):
        f = frequency_hz
        if isinstance(f, (float, np.floating)):
            if hi < f <= hi * (1.0 + EDGE_RTOL):
                f = hi
            elif lo * (1.0 - EDGE_RTOL) <= f < lo:
                f = lo
        return provider(f)

    return snapped
