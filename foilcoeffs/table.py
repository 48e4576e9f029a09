"""Coefficient tables: the immutable grid of K and C, and its CSV/JSON files.

A :class:`CoefficientTable` holds the equivalent stiffness ``K`` (N/m) and
damping ``C`` (N*s/m) of one bump on a grid of frequency (Hz), amplitude
(half the peak-to-peak tip displacement, m) and static load (mean bump
force, N), with per-cell flags and solver residuals.  ``K + i omega C`` is the
first-harmonic bump force over the first-harmonic displacement.

Files are self-describing and checksummed; ``tables/FORMAT.md`` is the
specification (layout, units, flags, checksum recipe, interpolation rules).
Both writers are atomic and both readers refuse, with
:class:`~foilcoeffs.errors.TableFormatError`, any file that is truncated,
edited or inconsistent.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import re
import tempfile
from dataclasses import dataclass, field
from datetime import datetime, timezone
from typing import Mapping

import numpy as np

from ._version import __version__
from .closedform import energy_coefficients, liftoff_amplitude, stick_amplitude
from .errors import ParameterError, TableFormatError
from .forcelaw import BumpModel
from .lookup import AXIS_NAMES, CoefficientInterpolator

__all__ = ["CoefficientTable", "read_table", "COLUMNS", "UNITS", "SCHEMA_VERSION", "TABLE_METHODS"]

#: Version of the file layout written by this module (see tables/FORMAT.md).
SCHEMA_VERSION = 1
#: How a table was computed: harmonic balance, or the closed form (Swanson 2006, Eq. 10).
TABLE_METHODS = ("mhb", "eq10")
#: Columns of :meth:`CoefficientTable.to_dataframe` and of the CSV file, in order.
COLUMNS = ("frequency_hz", "amplitude_m", "static_load_n", "stiffness_n_per_m",
           "damping_ns_per_m", "converged", "lift_off", "stuck", "residual")
#: Units of the stored quantities (written into every file and checked on reading).
UNITS = {"frequency_hz": "Hz", "amplitude_m": "m", "static_load_n": "N",
         "stiffness_n_per_m": "N/m", "damping_ns_per_m": "N*s/m", "residual": "1"}

_FORMAT = "foilcoeffs-table"
_CSV_MAGIC = b"# foilcoeffs-table-csv "
_ZEROS = b"0" * 64
_CSV_PREAMBLE = re.compile(rb"# foilcoeffs-table-csv (\d+)\n# shape (\d+) (\d+) (\d+)\n"
                           rb"# sha256 ([0-9a-f]{64})\n")
_JSON_TAIL = re.compile(rb'"sha256": "([0-9a-f]{64})"\}\n\Z')
_NONFINITE = {"nan": np.nan, "inf": np.inf, "-inf": -np.inf}
_FLOAT_FIELDS = ("stiffness", "damping", "residual")
_FLAG_FIELDS = ("converged", "lift_off", "stuck")
_FILE_NAMES = dict(zip(("stiffness", "damping", "converged", "lift_off", "stuck", "residual"),
                       COLUMNS[3:]))


class _FrozenDict(dict):
    """A dict that refuses mutation (settings and metadata of a table)."""

    __slots__ = ()

    def _readonly(self, *args, **kwargs):
        raise TypeError("table settings and metadata are read-only; "
                        "use dataclasses.replace(table, metadata=...) for a new table")

    __setitem__ = __delitem__ = clear = pop = popitem = setdefault = update = _readonly
    __ior__ = _readonly

    def __reduce__(self):
        return (_FrozenDict, (dict(self),))

    def __copy__(self):
        return self

    def __deepcopy__(self, memo):
        return self


def _freeze(obj):
    if isinstance(obj, dict):
        return _FrozenDict({k: _freeze(v) for k, v in obj.items()})
    if isinstance(obj, list):
        return tuple(_freeze(v) for v in obj)
    return obj


def _json_default(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"{type(obj).__name__} is not JSON-serialisable")


def _plain(name: str, value) -> _FrozenDict:
    """Deep, read-only, JSON-normalised copy of a settings or metadata dict."""
    if not isinstance(value, Mapping):
        raise ParameterError(f"{name} must be a dict, got {type(value).__name__}")
    try:
        text = json.dumps(dict(value), allow_nan=False, default=_json_default)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{name} must be JSON-serialisable (no NaN or inf): {exc}") from None
    return _freeze(json.loads(text))


def _axis(name: str, value) -> np.ndarray:
    try:
        x = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be an array of real numbers") from None
    if x.ndim != 1 or x.size == 0:
        raise ParameterError(f"{name} must be a 1-D array with at least one node, got shape {x.shape}")
    bad = ~(np.isfinite(x) & (x > 0.0))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ParameterError(f"{name}[{i}] = {float(x[i])!r} must be finite and > 0")
    step = np.diff(x) <= 0.0
    if step.any():
        i = int(np.flatnonzero(step)[0]) + 1
        raise ParameterError(f"{name} must be strictly increasing: {name}[{i}] = {float(x[i])!r} "
                             f"does not exceed {name}[{i - 1}] = {float(x[i - 1])!r}")
    # Lookups interpolate in ln(x): the logarithms must be strictly increasing too.
    flat = (np.diff(np.log(x)) <= 0.0) | (np.diff([math.log(v) for v in x.tolist()]) <= 0.0)
    if flat.any():
        i = int(np.flatnonzero(flat)[0]) + 1
        raise ParameterError(f"{name}[{i}] = {float(x[i])!r} is too close to {name}[{i - 1}] = "
                             f"{float(x[i - 1])!r}: their logarithms are equal in floating point, "
                             f"and lookups interpolate in ln({name})")
    x.setflags(write=False)
    return x


def _cells(name: str, value, shape, flags: bool) -> np.ndarray:
    try:
        x = np.array(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be an array") from None
    if x.shape != shape:
        raise ParameterError(f"{name} has shape {x.shape}; the axes need (nf, na, ns) = {shape}")
    if flags:
        if x.dtype != bool:
            if x.dtype.kind not in "iuf" or not np.isin(x, (0, 1)).all():
                raise ParameterError(f"{name} must hold booleans (or 0/1), got dtype {x.dtype}")
            x = x.astype(bool)
    else:
        if x.dtype.kind not in "iuf":
            raise ParameterError(f"{name} must hold real numbers, got dtype {x.dtype}")
        x = x.astype(float)
    x.setflags(write=False)
    return x


def _same_floats(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal bit for bit, except that all NaNs are one value (files store just "nan")."""
    if a.shape != b.shape or not np.array_equal(a, b, equal_nan=True):
        return False
    num = ~np.isnan(a)
    return np.array_equal(np.signbit(a[num]), np.signbit(b[num]))


@dataclass(frozen=True, eq=False, repr=False)
class CoefficientTable:
    """Equivalent stiffness and damping of a bump on a (frequency, amplitude, load) grid.

    Immutable: every array is a private read-only copy, settings and
    metadata are read-only JSON-normalised copies, and the interpolator is
    built once here, so tables and their lookups are safe to share between
    threads.

    Parameters
    ----------
    frequency_hz : array_like, shape (nf,)
        Frequency axis (Hz), positive, strictly increasing.
    amplitude_m : array_like, shape (na,)
        Amplitude axis: half the peak-to-peak tip displacement (m), positive,
        strictly increasing.
    static_load_n : array_like, shape (ns,)
        Static-load axis: mean bump force (N), positive, strictly increasing.
    stiffness : array_like, shape (nf, na, ns)
        Equivalent stiffness ``K`` (N/m); may be NaN in invalid cells.
    damping : array_like, shape (nf, na, ns)
        Equivalent damping ``C`` (N*s/m); may be NaN in invalid cells.
    converged : array_like of bool, shape (nf, na, ns)
        The solver met its tolerance in this cell.
    lift_off : array_like of bool, shape (nf, na, ns)
        The tip lifts off the bump during the cycle; ``K`` and ``C`` are then
        not used.
    stuck : array_like of bool, shape (nf, na, ns)
        The friction node never slides (``K = k1``, ``C = 0``); stuck cells
        are valid.  A cell cannot be both stuck and lifted off.
    residual : array_like, shape (nf, na, ns)
        Solver residual of the cell (dimensionless), ``>= 0`` or NaN; 0 for
        closed-form tables.
    method : {"mhb", "eq10"}
        How the cells were computed: harmonic balance or the closed form.
    model : BumpModel
        Bump parameters the table was computed for.
    settings : dict
        Solver settings (e.g. harmonics, samples, mass_kg, settle_cycles,
        tolerance); JSON-serialisable.
    metadata : dict
        Free-form provenance; ``package_version`` and ``created_utc`` (ISO
        8601) are filled in when absent.

    Raises
    ------
    ParameterError
        Naming the field, the offending entry and the rule it breaks.

    Examples
    --------
    >>> from foilcoeffs import BumpModel, build_table
    >>> t = build_table(BumpModel.swanson2006(), [50.0, 100.0], [1e-6, 1e-5],
    ...                 [100.0, 200.0], method="eq10", progress=False)
    >>> t.shape
    (2, 2, 2)
    >>> k, c = t.lookup(100.0, 1e-5, 200.0)          # a node: exact
    >>> round(k), round(c, 3)
    (4896035, 2032.618)
    """

    frequency_hz: np.ndarray
    amplitude_m: np.ndarray
    static_load_n: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    converged: np.ndarray
    lift_off: np.ndarray
    stuck: np.ndarray
    residual: np.ndarray
    method: str
    model: BumpModel
    settings: Mapping = field(default_factory=dict)
    metadata: Mapping = field(default_factory=dict)

    def __post_init__(self):
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        for name in AXIS_NAMES:
            put(name, _axis(name, getattr(self, name)))
        f = self.frequency_hz
        with np.errstate(over="ignore"):
            ratio_ok = np.isfinite(f[1:] / f[:-1]).all()
        if not ratio_ok:
            raise ParameterError("frequency_hz: the ratio of neighbouring nodes must be a finite "
                                 "double (C is interpolated through f_i / f)")
        shape = tuple(getattr(self, n).size for n in AXIS_NAMES)
        for name in _FLOAT_FIELDS:
            put(name, _cells(name, getattr(self, name), shape, flags=False))
        for name in _FLAG_FIELDS:
            put(name, _cells(name, getattr(self, name), shape, flags=True))
        if self.method not in TABLE_METHODS:
            raise ParameterError(f"method must be one of {TABLE_METHODS}, got {self.method!r}")
        if not isinstance(self.model, BumpModel):
            raise ParameterError(f"model must be a BumpModel, got {type(self.model).__name__}")
        put("settings", _plain("settings", self.settings))
        meta = dict(_plain("metadata", self.metadata))
        meta.setdefault("package_version", __version__)
        meta.setdefault("created_utc", datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"))
        put("metadata", _freeze(meta))
        both = self.stuck & self.lift_off
        if both.any():
            raise ParameterError(f"cell {self._cell_text(both)} is flagged both stuck and lift_off")
        neg = self.residual < 0.0
        if neg.any():
            raise ParameterError(f"residual must be >= 0 (or NaN), got {self._value_text(self.residual, neg)}")
        valid = self.converged & ~self.lift_off
        valid.setflags(write=False)
        put("_valid", valid)
        for name in ("stiffness", "damping"):
            bad = valid & ~np.isfinite(getattr(self, name))
            if bad.any():
                raise ParameterError(
                    f"{name} must be finite in valid (converged, not lifted-off) cells, got "
                    f"{self._value_text(getattr(self, name), bad)}")
        put("_engine", CoefficientInterpolator(
            self.frequency_hz, self.amplitude_m, self.static_load_n, self.stiffness,
            self.damping, self.converged, self.lift_off))

    def _cell_text(self, mask) -> str:
        i = tuple(int(v) for v in np.argwhere(mask)[0])
        coords = ", ".join(f"{n}={float(getattr(self, n)[k])!r}" for n, k in zip(AXIS_NAMES, i))
        return f"{list(i)} ({coords})"

    def _value_text(self, arr, mask) -> str:
        i = tuple(int(v) for v in np.argwhere(mask)[0])
        return f"{float(arr[i])!r} at cell {self._cell_text(mask)}"

    # -- basic protocol --------------------------------------------------------
    @property
    def shape(self) -> tuple:
        """Grid shape ``(nf, na, ns)``."""
        return self.stiffness.shape

    @property
    def valid(self) -> np.ndarray:
        """Read-only mask of cells a lookup may use: converged and not lifted off."""
        return self._valid

    def __eq__(self, other):
        if not isinstance(other, CoefficientTable):
            return NotImplemented
        return (self.method == other.method and self.model == other.model
                and self.settings == other.settings and self.metadata == other.metadata
                and all(_same_floats(getattr(self, n), getattr(other, n))
                        for n in AXIS_NAMES + _FLOAT_FIELDS)
                and all(np.array_equal(getattr(self, n), getattr(other, n)) for n in _FLAG_FIELDS))

    def __hash__(self):
        return hash((self.shape, self.method, self.model))

    def __reduce__(self):
        # Rebuild through the constructor so the copy is validated and read-only too.
        return (type(self), tuple(getattr(self, f) for f in self.__dataclass_fields__))

    def __repr__(self):
        rng = ", ".join(f"{n}=[{float(getattr(self, n)[0])!r} .. {float(getattr(self, n)[-1])!r}]"
                        for n in AXIS_NAMES)
        return (f"CoefficientTable(method={self.method!r}, shape={self.shape}, {rng}, "
                f"valid={int(self._valid.sum())}/{self._valid.size} cells, model={self.model!r})")

    # -- lookup ----------------------------------------------------------------
    def lookup(self, frequency_hz, amplitude_m, static_load_n, method="linear", bounds="raise",
               invalid="raise"):
        """Interpolate ``K`` and ``C`` at arbitrary points (numpy broadcasting).

        Interpolation variables: ``K`` and ``C omega`` (``omega = 2 pi f``)
        are interpolated in ``(ln f, ln amplitude, ln static load)``; ``C``
        is then ``(C omega) / omega`` with the query's exact ``omega``.  The
        axes are geometric, the bump model depends on amplitude and load
        through their ratio only (a straight line in log coordinates), and
        ``C omega`` of the massless bump does not depend on frequency, so an
        ``"eq10"`` table is exact in frequency.  Table nodes come back
        exactly.  Python floats take a pure-Python path (a few microseconds)
        that agrees with the array path to rounding.

        Parameters
        ----------
        frequency_hz : float or array_like
            Frequency (Hz).
        amplitude_m : float or array_like
            Amplitude, half the peak-to-peak tip displacement (m).
        static_load_n : float or array_like
            Static (mean) bump force (N).
        method : {"linear", "pchip"}
            ``"linear"``: trilinear in the log coordinates.  ``"pchip"``:
            tensor product of 1-D monotone cubics (PCHIP), applied along
            static load, then amplitude, then frequency -- the same as
            ``scipy.interpolate.RegularGridInterpolator(method="pchip")`` on
            the log axes; it never leaves the range of the cell's corners.
        bounds : {"raise", "clip", "extrapolate"}
            Points outside the axes: raise :class:`OutOfRangeError` naming
            the axis, value and range; or clamp the coordinates onto the
            table (``K`` and ``C`` of the boundary point); or extend the edge
            interval's interpolant (linear: ``K`` and ``C omega`` linear in
            the log coordinates).  ``"clip"`` and ``"extrapolate"`` issue
            one :class:`ExtrapolationWarning` per call when a point is out.
        invalid : {"raise", "nan"}
            Points whose stencil contains a lifted-off or non-converged cell:
            raise :class:`InvalidCellError` naming the cell, or return NaN
            there.  Stuck cells are valid.

        Returns
        -------
        K : float or ndarray
            Stiffness (N/m), in the broadcast shape of the inputs.
        C : float or ndarray
            Damping (N*s/m).

        Raises
        ------
        OutOfRangeError, InvalidCellError, ParameterError
        """
        return self._engine(frequency_hz, amplitude_m, static_load_n, method, bounds, invalid)

    # -- storage ---------------------------------------------------------------
    def to_dataframe(self):
        """The table in tidy long form: one row per cell, C order over (f, amplitude, load).

        Returns
        -------
        pandas.DataFrame
            Columns :data:`COLUMNS`: ``frequency_hz`` (Hz), ``amplitude_m`` (m),
            ``static_load_n`` (N), ``stiffness_n_per_m`` (N/m),
            ``damping_ns_per_m`` (N*s/m), the three flags (bool) and
            ``residual``.  ``df.attrs`` holds method, model, settings and metadata.
        """
        import pandas as pd

        grids = np.meshgrid(*(getattr(self, n) for n in AXIS_NAMES), indexing="ij")
        cols = [g.ravel() for g in grids] + [getattr(self, n).ravel().copy() for n in _FILE_NAMES]
        order = list(AXIS_NAMES) + [_FILE_NAMES[n] for n in _FILE_NAMES]
        df = pd.DataFrame(dict(zip(order, cols)), columns=list(COLUMNS))
        df.attrs.update(json.loads(json.dumps(self._header())))
        return df

    def to_csv(self, path) -> str:
        """Write the table as checksummed CSV, atomically (see tables/FORMAT.md).

        Parameters
        ----------
        path : str or os.PathLike
            Destination; replaced atomically if it exists.

        Returns
        -------
        str
            The path written.
        """
        return _atomic_write(path, _sign(self._csv_bytes()))

    def to_json(self, path) -> str:
        """Write the table as checksummed JSON, atomically (see tables/FORMAT.md).

        Parameters
        ----------
        path : str or os.PathLike
            Destination; replaced atomically if it exists.

        Returns
        -------
        str
            The path written.
        """
        return _atomic_write(path, _sign(self._json_bytes()))

    def _header(self) -> dict:
        return {"format": _FORMAT, "schema_version": SCHEMA_VERSION, "method": self.method,
                "units": UNITS, "model": self.model.to_dict(), "settings": self.settings,
                "metadata": self.metadata}

    def _csv_bytes(self) -> bytes:
        nf, na, ns = self.shape
        head = [f"# foilcoeffs-table-csv {SCHEMA_VERSION}", f"# shape {nf} {na} {ns}",
                "# sha256 " + "0" * 64,
                "# header " + json.dumps(self._header(), separators=(",", ":"), allow_nan=False),
                ",".join(COLUMNS)]
        grids = np.meshgrid(*(getattr(self, n) for n in AXIS_NAMES), indexing="ij")
        cols = [list(map(repr, g.ravel().tolist())) for g in grids]
        for name in _FILE_NAMES:
            v = getattr(self, name).ravel()
            cols.append(np.where(v, "1", "0").tolist() if v.dtype == bool
                        else list(map(repr, v.tolist())))
        rows = map(",".join, zip(*cols))
        return ("\n".join(head) + "\n" + "\n".join(rows) + "\n").encode("ascii")

    def _json_bytes(self) -> bytes:
        parts = [f"{json.dumps(k)}: {json.dumps(v, allow_nan=False)}"
                 for k, v in self._header().items()]
        parts.insert(3, f'"shape": {json.dumps(list(self.shape))}')
        parts.append('"axes": {' + ", ".join(f'"{n}": {_float_list(getattr(self, n))}'
                                             for n in AXIS_NAMES) + "}")
        data = []
        for name, key in _FILE_NAMES.items():
            v = getattr(self, name).ravel()
            data.append(f'"{key}": ' + (json.dumps(v.tolist()) if v.dtype == bool
                                        else _float_list(v)))
        parts.append('"data": {' + ",\n ".join(data) + "}")
        parts.append('"sha256": "' + "0" * 64 + '"')
        return ("{" + ",\n".join(parts) + "}\n").encode("ascii")


def _float_list(v: np.ndarray) -> str:
    vals = v.ravel().tolist()
    for i in np.flatnonzero(~np.isfinite(v.ravel())):
        vals[i] = repr(vals[i])                     # "nan", "inf", "-inf"
    return json.dumps(vals, allow_nan=False)


# -- checksum and atomic writes --------------------------------------------------

def _digest(raw: bytes, span) -> str:
    a, b = span
    return hashlib.sha256(raw[:a] + _ZEROS + raw[b:]).hexdigest()


def _sign(raw: bytes) -> bytes:
    """Fill in the checksum placeholder (the only 64 zeros after '# sha256 ' or '"sha256": "')."""
    m = _CSV_PREAMBLE.match(raw) or _JSON_TAIL.search(raw)
    a, b = m.span(m.re.groups)
    return raw[:a] + _digest(raw, (a, b)).encode("ascii") + raw[b:]


def _atomic_write(path, data: bytes) -> str:
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    try:
        mode = os.stat(path).st_mode & 0o7777
    except FileNotFoundError:
        mode = 0o644
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    with contextlib.suppress(OSError, AttributeError):     # make the rename durable (POSIX)
        dfd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    return path


# -- reading -----------------------------------------------------------------------

def read_table(path) -> CoefficientTable:
    """Read a table written by :meth:`CoefficientTable.to_csv` or :meth:`~CoefficientTable.to_json`.

    The format is recognised from the content (a CSV table starts with
    ``# foilcoeffs-table-csv``, a JSON table with ``{``), not the extension.
    The checksum is verified before anything is interpreted; the result
    equals the written table exactly (floats bit for bit, flags, settings,
    metadata).

    Parameters
    ----------
    path : str or os.PathLike
        File to read.

    Returns
    -------
    CoefficientTable

    Raises
    ------
    TableFormatError
        If the file is not a foilcoeffs table, is truncated or edited (the
        checksum fails), has an unsupported schema version, or is
        internally inconsistent.
    """
    where = os.fspath(path)
    with open(where, "rb") as fh:
        raw = fh.read()
    try:
        if raw.startswith(_CSV_MAGIC):
            return _read_csv(raw, where)
        if raw.lstrip()[:1] == b"{":
            return _read_json(raw, where)
    except TableFormatError:
        raise
    except (ValueError, KeyError, TypeError, IndexError, AttributeError, OverflowError,
            RecursionError) as exc:
        # ParameterError (a ValueError) lands here too: the content is not a valid table.
        raise TableFormatError(f"{where}: invalid table content: {exc}") from exc
    raise TableFormatError(f"{where}: not a foilcoeffs table (a CSV table starts with "
                           f"'# foilcoeffs-table-csv', a JSON table with '{{')")


def _check_version(version, where):
    if type(version) is not int or version != SCHEMA_VERSION:
        raise TableFormatError(f"{where}: schema_version {version!r} is not supported; this "
                               f"foilcoeffs {__version__} reads schema_version {SCHEMA_VERSION}")


def _verify(raw: bytes, span, stored: bytes, where: str):
    if _digest(raw, span) != stored.decode("ascii"):
        raise TableFormatError(f"{where}: sha256 checksum mismatch: the file was truncated or "
                               f"edited after it was written")


def _check_header(head, where):
    if not isinstance(head, dict) or head.get("format") != _FORMAT:
        raise TableFormatError(f"{where}: header does not declare format {_FORMAT!r}")
    if head.get("units") != UNITS:
        raise TableFormatError(f"{where}: units {head.get('units')!r} differ from {UNITS!r}")
    m = head["model"]
    if set(m) != {"k1_n_per_m", "k2_n_per_m", "gamma_mu"}:
        raise TableFormatError(f"{where}: model needs exactly k1_n_per_m, k2_n_per_m, gamma_mu")
    return BumpModel(k1=_number(m["k1_n_per_m"]), k2=_number(m["k2_n_per_m"]),
                     gamma_mu=_number(m["gamma_mu"]))


def _number(v):
    if type(v) not in (int, float):
        raise TypeError(f"expected a number, got {v!r}")
    return float(v)


def _read_csv(raw: bytes, where: str) -> CoefficientTable:
    m = re.match(rb"# foilcoeffs-table-csv (\d+)\n", raw)
    if not m:
        raise TableFormatError(f"{where}: first line must be '# foilcoeffs-table-csv <version>'")
    _check_version(int(m.group(1)), where)
    m = _CSV_PREAMBLE.match(raw)
    if not m:
        raise TableFormatError(f"{where}: lines 2-3 must be '# shape nf na ns' and "
                               f"'# sha256 <64 hex digits>'")
    _verify(raw, m.span(5), m.group(5), where)
    shape = tuple(int(g) for g in m.groups()[1:4])
    lines = raw[m.end():].decode("ascii").split("\n")
    if not lines[0].startswith("# header ") or lines[1] != ",".join(COLUMNS) or lines[-1] != "":
        raise TableFormatError(f"{where}: expected '# header {{...}}', the column line "
                               f"{','.join(COLUMNS)!r}, rows, and a final newline")
    head = json.loads(lines[0][len("# header "):], parse_constant=_no_constant)
    members = {"format", "schema_version", "method", "units", "model", "settings", "metadata"}
    if not isinstance(head, dict) or set(head) != members:
        raise TableFormatError(f"{where}: header members must be exactly {sorted(members)}")
    _check_version(head["schema_version"], where)
    model = _check_header(head, where)
    rows = lines[2:-1]
    n = shape[0] * shape[1] * shape[2]
    if len(rows) != n:
        raise TableFormatError(f"{where}: {len(rows)} data rows, but shape {shape} needs {n}")
    if any(r.count(",") != len(COLUMNS) - 1 for r in rows):
        raise TableFormatError(f"{where}: every data row needs {len(COLUMNS)} fields")
    cols = list(zip(*(r.split(",") for r in rows)))
    val = {c: np.array([float(x) for x in col]) for c, col in zip(COLUMNS, cols)
           if c not in ("converged", "lift_off", "stuck")}
    for c, col in zip(COLUMNS, cols):
        if c in ("converged", "lift_off", "stuck"):
            if not set(col) <= {"0", "1"}:
                raise TableFormatError(f"{where}: column {c} must hold 0 or 1")
            val[c] = np.array(col) == "1"
    nf, na, ns = shape
    axes = [val["frequency_hz"][::na * ns], val["amplitude_m"][:na * ns:ns], val["static_load_n"][:ns]]
    grids = np.meshgrid(*axes, indexing="ij")
    for name, g in zip(AXIS_NAMES, grids):
        if not np.array_equal(val[name], g.ravel()):
            raise TableFormatError(f"{where}: column {name} does not follow the grid "
                                   f"(rows must be in C order over frequency, amplitude, load)")
    cells = {k: val[c].reshape(shape) for k, c in _FILE_NAMES.items()}
    return CoefficientTable(*axes, method=head["method"], model=model, settings=head["settings"],
                            metadata=head["metadata"], **cells)


def _no_constant(name):
    raise ValueError(f"non-standard JSON constant {name}")


def _read_json(raw: bytes, where: str) -> CoefficientTable:
    tail = _JSON_TAIL.search(raw)
    if not tail:
        raise TableFormatError(f"{where}: a JSON table must end with '\"sha256\": \"<64 hex "
                               f"digits>\"}}' and a newline (truncated file?)")
    try:
        _verify(raw, tail.span(1), tail.group(1), where)
    except TableFormatError:
        # A file of another schema version may sign differently: say so if it declares one.
        with contextlib.suppress(ValueError, TypeError, AttributeError):
            version = json.loads(raw.decode("ascii")).get("schema_version")
            if type(version) is int and version != SCHEMA_VERSION:
                _check_version(version, where)
        raise
    doc = json.loads(raw.decode("ascii"), parse_constant=_no_constant)
    if not isinstance(doc, dict):
        raise TableFormatError(f"{where}: top level must be a JSON object")
    _check_version(doc.get("schema_version"), where)
    expected = {"format", "schema_version", "method", "shape", "units", "model", "settings",
                "metadata", "axes", "data", "sha256"}
    if set(doc) != expected or doc["sha256"] != tail.group(1).decode("ascii"):
        raise TableFormatError(f"{where}: top-level members must be exactly {sorted(expected)}")
    model = _check_header(doc, where)
    shape = doc["shape"]
    if not (isinstance(shape, list) and len(shape) == 3 and all(type(s) is int for s in shape)):
        raise TableFormatError(f"{where}: shape must be three integers, got {shape!r}")
    shape = tuple(shape)
    if set(doc["axes"]) != set(AXIS_NAMES) or set(doc["data"]) != set(_FILE_NAMES.values()):
        raise TableFormatError(f"{where}: axes or data members do not match the schema")
    axes = [_floats(doc["axes"][n], n, s, where) for n, s in zip(AXIS_NAMES, shape)]
    n = shape[0] * shape[1] * shape[2]
    cells = {}
    for name, key in _FILE_NAMES.items():
        v = doc["data"][key]
        if name in _FLAG_FIELDS:
            if not (isinstance(v, list) and len(v) == n and all(type(x) is bool for x in v)):
                raise TableFormatError(f"{where}: data.{key} must be {n} booleans")
            cells[name] = np.array(v, dtype=bool).reshape(shape)
        else:
            cells[name] = _floats(v, key, n, where).reshape(shape)
    return CoefficientTable(*axes, method=doc["method"], model=model, settings=doc["settings"],
                            metadata=doc["metadata"], **cells)


def _floats(v, name, n, where) -> np.ndarray:
    if not isinstance(v, list) or len(v) != n:
        raise TableFormatError(f"{where}: {name} must be a list of {n} numbers")
    kinds = set(map(type, v))
    if not kinds <= {float, int, str}:
        raise TableFormatError(f"{where}: {name} must hold numbers or 'nan', 'inf', '-inf'")
    if str in kinds:
        if not {x for x in v if type(x) is str} <= set(_NONFINITE):
            raise TableFormatError(f"{where}: {name} holds a string other than 'nan', 'inf', '-inf'")
        v = [_NONFINITE[x] if type(x) is str else x for x in v]
    return np.array(v, dtype=float).reshape(n)


# -- closed-form tables (tests and benchmarks) -------------------------------------

def _closed_form_table(model: BumpModel, frequency_hz, amplitude_m, static_load_n, *,
                       settings=None, metadata=None) -> CoefficientTable:
    """Table filled from the closed forms (Swanson 2006, Eq. 10 corrected), ``method="eq10"``.

    ``K, C = energy_coefficients(...)``; stuck where ``amplitude <=
    gamma_mu F0 / k1``; lifted off where ``amplitude >= F0 / k_L`` and not
    stuck (K, C NaN there); every cell converged with residual 0.  Private:
    the public builder is the package's ``build_table``.
    """
    f, a, s = (_axis(n, v) for n, v in zip(AXIS_NAMES, (frequency_hz, amplitude_m, static_load_n)))
    F, A, S = np.meshgrid(f, a, s, indexing="ij")
    k, c = energy_coefficients(model, S, A, 2.0 * np.pi * F, on_lift_off="nan")
    stuck = A <= stick_amplitude(model, S)
    lift = (A >= liftoff_amplitude(model, S)) & ~stuck
    return CoefficientTable(f, a, s, k, c, np.ones(F.shape, bool), lift, stuck, np.zeros(F.shape),
                            "eq10", model, settings or {}, metadata or {})
