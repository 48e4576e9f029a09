"""Bump stations: where a rotor's amplitude-dependent supports act, and their coefficients.

A :class:`Station` is one bump (or one equivalent bump per axis) pushing
along a direction ``d`` at one or two DOFs; its coefficients are a function
of frequency and of *its own* amplitude ``|d . q|``.  A :class:`LinearSystem`
is the rotor without those stations plus the stations, built from a
:class:`~foilcoeffs.adapters.statespace.SupportedRotor`
(:func:`supported_rotor_system`) or from a ``ross.Rotor`` whose foil bearings
are described by :class:`FoilStations` (:func:`ross_system`).  Used by
:mod:`~foilcoeffs.adapters.forced` (unbalance response) and
:mod:`~foilcoeffs.adapters.modal` (amplitude-scaled modes).

Below the table: :class:`StuckAwareTable` takes a station whose amplitude is
below the table's first amplitude from the table's own stuck cells: if every
first-amplitude cell around the point's frequency and load is stuck, the bump
is stuck below it too (the stick amplitude ``gamma_mu F0 / k1`` does not
depend on amplitude), so ``K`` is the stuck cell's ``k1`` and ``C = 0``
exactly; otherwise ``OutOfRangeError``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from foilcoeffs import _validate as _v
from foilcoeffs.errors import OutOfRangeError, ParameterError

from ._ss_checks import _resolve
from .rotor import BumpRing
from .statespace import SupportedRotor
from .supports import ProviderSupport, Support, call_provider

__all__ = ["StuckAwareTable", "Station", "FoilStations", "LinearSystem", "supported_rotor_system",
           "ross_system"]


# -- coefficients ------------------------------------------------------------------------

class StuckAwareTable:
    """``(frequency_hz, amplitude_m, static_load_n) -> (K, C)`` from a table, stuck below it.

    Parameters
    ----------
    table : foilcoeffs.tables.table.CoefficientTable
        The table.
    **lookup_kwargs
        Passed to ``table.lookup``.
    """

    def __init__(self, table, **lookup_kwargs):
        if not callable(getattr(table, "lookup", None)) or not hasattr(table, "stuck"):
            raise ParameterError(f"table must be a CoefficientTable, got {type(table).__name__}")
        self.table = table
        self.lookup_kwargs = lookup_kwargs
        self.a_min = float(table.amplitude_m[0])

    def _stuck_below(self, f, s):
        t = self.table

        def span(nodes, x):
            i = int(np.searchsorted(nodes, x))
            return slice(max(i - 1, 0), min(i + 1, nodes.size)) if not (i < nodes.size and nodes[i] == x) \
                else slice(i, i + 1)
        cells = (span(t.frequency_hz, f), 0, span(t.static_load_n, s))
        if not np.all(t.stuck[cells]):
            return None
        k = np.asarray(t.stiffness[cells], dtype=float)
        return float(k.flat[0]) if np.all(k == k.flat[0]) else float(np.mean(k))

    def __call__(self, frequency_hz, amplitude_m, static_load_n):
        f, a, s = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in
                                        (frequency_hz, amplitude_m, static_load_n)))
        k = np.empty(f.shape)
        c = np.empty(f.shape)
        for idx in np.ndindex(f.shape):
            fi, ai, si = float(f[idx]), float(a[idx]), float(s[idx])
            if ai < 0.0 or ai == -np.inf:
                _v.fail("amplitude_m" + (f"[{', '.join(map(str, idx))}]" if f.ndim else ""), repr(ai),
                        "a finite real number >= 0.0 m (an amplitude is half the peak-to-peak "
                        "motion)", unit="m")
            if ai < self.a_min:
                k_stuck = self._stuck_below(fi, si)
                if k_stuck is None:
                    raise OutOfRangeError(
                        f"amplitude {ai!r} m is below the table's first amplitude {self.a_min!r} m and the "
                        f"table's cells there are not all stuck at frequency {fi!r} Hz, static load {si!r} N; "
                        "the coefficients below the table are unknown")
                self.table.lookup(fi, self.a_min, si, **self.lookup_kwargs)   # range checks on f and load
                k[idx], c[idx] = k_stuck, 0.0
            else:
                kk, cc = self.table.lookup(fi, ai, si, **self.lookup_kwargs)
                k[idx], c[idx] = float(kk), float(cc)
        if f.ndim == 0:
            return float(k), float(c)
        return k, c


@dataclass(frozen=True)
class Station:
    """One bump (or one equivalent bump per axis) acting at some DOFs.

    Attributes
    ----------
    dofs : tuple of int
        Global DOF indices (1 or 2).
    direction : ndarray
        Push direction in those DOFs (unit vector).
    coefficients : callable
        ``(frequency_hz, amplitude_m) -> (K (N/m), C (N*s/m))``.
    name : str
        Label.
    """

    dofs: tuple
    direction: np.ndarray
    coefficients: object = field(compare=False)
    name: str = "station"


@dataclass(frozen=True)
class FoilStations:
    """The bump stations of one foil bearing of a ROSS rotor.

    Parameters
    ----------
    node : int
        ROSS node of the bearing.
    table : CoefficientTable
        Coefficient table of the bumps.
    static_load_n : float or array_like
        Static (mean) force (N): of the equivalent bump per axis
        (``angle_rad=None``), or one per station.  Stations with load <= 0
        have lost contact and are left out.  Per-station loads are what a
        bearing-structure static equilibrium returns for the bearing's static
        load (e.g. ROSS ``run_static``); pass them here with their angles.
    angle_rad : array_like, optional
        Station angles from x towards y (rad); None: one equivalent bump per
        axis (x and y, each at its own amplitude).
    lookup_kwargs : dict, optional
        Passed to ``table.lookup``.
    """

    node: int
    table: object = field(compare=False)
    static_load_n: object = 0.0
    angle_rad: object = None
    lookup_kwargs: dict | None = None

    def stations(self, ix, iy):
        """:class:`Station` list at the bearing's global x, y DOF indices."""
        prov = StuckAwareTable(self.table, **(self.lookup_kwargs or {}))
        if self.angle_rad is None:
            load = float(self.static_load_n)
            if not load > 0:
                raise ParameterError(f"bearing at node {self.node}: static_load_n = {self.static_load_n!r}; "
                                     "allowed range (0, inf) N for the equivalent bump")
            dirs, loads = [np.array([1.0, 0.0]), np.array([0.0, 1.0])], [load, load]
            names = [f"node{self.node}_x", f"node{self.node}_y"]
        else:
            ang = np.atleast_1d(_v.array(f"bearing at node {self.node}: angle_rad", self.angle_rad,
                                         unit="rad"))
            ld = _v.array(f"bearing at node {self.node}: static_load_n", self.static_load_n, unit="N")
            try:
                ld = np.broadcast_to(ld, ang.shape)
            except ValueError:
                _v.fail(f"bearing at node {self.node}: static_load_n", f"an array of shape {ld.shape}",
                        f"one load per angle_rad entry (shape {ang.shape}) or one load (N)")
            keep = ld > 0
            if not keep.any():
                raise ParameterError(f"bearing at node {self.node}: every station has static load <= 0 N "
                                     "(all bumps out of contact)")
            dirs = [np.array([np.cos(a), np.sin(a)]) for a in ang[keep]]
            loads = list(ld[keep])
            names = [f"node{self.node}_bump{i}" for i in np.flatnonzero(keep)]
        return [Station((ix, iy), d, (lambda f, a, p=prov, s=float(s): p(f, a, s)), nm)
                for d, s, nm in zip(dirs, loads, names)]


# -- systems ---------------------------------------------------------------------------

@dataclass(frozen=True)
class LinearSystem:
    """Rotor matrices without the amplitude-dependent stations, plus the stations.

    Attributes
    ----------
    base : callable
        ``speed_rad_s -> (M, C, K)`` with ``C`` including ``Omega G`` and
        every support that is not a station (N*s/m, N/m, kg).
    stations : tuple of Station
        The amplitude-dependent bumps.
    n_dofs : int
        Number of DOFs.
    dof_names : tuple of str
        DOF names.
    """

    base: object = field(compare=False)
    stations: tuple
    n_dofs: int
    dof_names: tuple

    def dof_index(self, dof) -> int:
        """Index of a DOF given by name or index."""
        return _resolve((dof,), self.dof_names, "dof")[0]


def supported_rotor_system(rotor: SupportedRotor) -> LinearSystem:
    """Stations of a SupportedRotor: its ProviderSupport and BumpRing supports.

    A ProviderSupport on one DOF is one station; on an (x, y) pair, one
    equivalent bump per axis, or one per ``bump_angles_rad``; a BumpRing is one
    station per bump (each at ``F_pre + (k_L - k_U) a / 2``, its own amplitude).
    Fixed supports go into the base matrices.
    """
    if not isinstance(rotor, SupportedRotor):
        raise ParameterError(f"rotor must be a SupportedRotor, got {type(rotor).__name__}")
    fixed, stations = [], []
    for s in rotor.supports:
        idx = tuple(_resolve(s.dofs, rotor.dof_names, getattr(s, "name", "support")))
        if isinstance(s, Support):
            fixed.append((idx, s.stiffness, s.damping))
        elif isinstance(s, ProviderSupport):
            if len(idx) == 1:
                dirs = [np.ones(1)]
            elif s.bump_angles_rad is None:
                dirs = [np.array([1.0, 0.0]), np.array([0.0, 1.0])]
            else:
                dirs = [np.array([np.cos(a), np.sin(a)]) for a in s.bump_angles_rad]
            for j, d in enumerate(dirs):
                stations.append(Station(idx, d, (lambda f, a, s=s: tuple(float(v) for v in call_provider(
                    s.provider, f, a, s.static_load_n, context=f"support {s.name!r}"))), f"{s.name}[{j}]"))
        elif isinstance(s, BumpRing):
            for j, d in enumerate(s.directions):
                stations.append(Station(idx, np.array(d), (lambda f, a, s=s: tuple(float(v) for v in call_provider(
                    s.provider, f, a, s.static_load_at(a), context=f"ring {s.name!r}"))), f"{s.name}[{j}]"))
        else:
            raise ParameterError(f"support {getattr(s, 'name', '?')!r} of type {type(s).__name__} has no "
                                 "station description; use Support, ProviderSupport or BumpRing")
    if not stations:
        raise ParameterError("the rotor has no amplitude-dependent support; its response is linear")

    def base(speed):
        from dataclasses import replace
        rot = replace(rotor, supports=(), speed_rad_s=float(speed))
        c, k = rot.base_matrices()
        for idx, kb, cb in fixed:
            ii = np.ix_(idx, idx)
            k[ii] += kb
            c[ii] += cb
        return rotor.mass, c, k
    return LinearSystem(base, tuple(stations), rotor.n_dofs, rotor.dof_names)


def ross_system(rotor, bearings) -> LinearSystem:
    """Stations of a ``ross.Rotor`` whose foil bearings are given as :class:`FoilStations`.

    The ROSS bearing elements at the listed nodes are replaced by the
    stations (their own K and C are not used); other bearings keep
    ``K(Omega)``, ``C(Omega)``.  DOF names are ``"<node>_x"``, ``"<node>_y"`` etc.
    """
    if not getattr(rotor, "bearing_elements", None):
        raise ParameterError("the ROSS rotor has no bearing elements; an unbalance response needs supports")
    specs = list(bearings) if isinstance(bearings, (list, tuple)) else [bearings]
    if not specs or not all(isinstance(b, FoilStations) for b in specs):
        raise ParameterError("bearings must be one or more FoilStations")
    by_node = {int(b.node): b for b in specs}
    elems = {int(e.n): e for e in rotor.bearing_elements}
    missing = sorted(set(by_node) - set(elems))
    if missing:
        raise ParameterError(f"FoilStations at nodes {missing} have no ROSS bearing element there; "
                             f"bearings are at nodes {sorted(elems)}")
    nd = int(rotor.number_dof)
    labels = ["x", "y", "z", "alpha", "beta", "theta"][:nd]
    names = tuple(f"{n}_{lab}" for n in range(len(rotor.nodes)) for lab in labels)
    stations = []
    for node, spec in by_node.items():
        stations.extend(spec.stations(node * nd, node * nd + 1))
    others = [e for n, e in elems.items() if n not in by_node]
    g = np.asarray(rotor.G(), dtype=float)

    def base(speed):
        m = np.asarray(rotor.M(speed), dtype=float)
        k = np.array(rotor.K0, dtype=float)
        c = np.array(rotor.C0, dtype=float) + speed * g
        for e in others:
            dofs = list(e.dof_global_index.values())
            k[np.ix_(dofs, dofs)] += e.K(speed)
            c[np.ix_(dofs, dofs)] += e.C(speed)
        return m, c, k
    return LinearSystem(base, tuple(stations), int(rotor.ndof), names)
