"""Table files: the checksummed CSV and JSON storage of a :class:`~foilcoeffs.tables.table.CoefficientTable`.

Writers (atomic, self-describing, signed with sha256) and :func:`read_table`, whose readers
refuse any truncated, edited or inconsistent file; ``tables/FORMAT.md`` is the specification.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import tempfile
import time
import numpy as np

from .. import _validate as _v
from .._version import __version__
from ..errors import ParameterError, TableFormatError
from ..model.forcelaw import BumpModel
from . import invariants
from .lookup import AXIS_NAMES

__all__ = ["read_parts", "write_csv", "write_json", "to_dataframe", "COLUMNS", "UNITS",
           "SCHEMA_VERSION"]

#: Version of the file layout written by this module (see tables/FORMAT.md).  Version 2
#: added the per-cell ``truncation_error`` and ``harmonics_used``; version 1 files are
#: still read (those two are then NaN / the settings' harmonics).
SCHEMA_VERSION = 2
_READABLE_VERSIONS = (1, 2)
#: Columns of :meth:`CoefficientTable.to_dataframe` and of the CSV file, in order.
COLUMNS = ("frequency_hz", "amplitude_m", "static_load_n", "stiffness_n_per_m",
           "damping_ns_per_m", "converged", "lift_off", "stuck", "residual", "truncation_error",
           "harmonics_used")
#: Units of the stored quantities (written into every file and checked on reading).
UNITS = {"frequency_hz": "Hz", "amplitude_m": "m", "static_load_n": "N",
         "stiffness_n_per_m": "N/m", "damping_ns_per_m": "N*s/m", "residual": "1",
         "truncation_error": "1", "harmonics_used": "1"}
_V1_COLUMNS = COLUMNS[:9]
_V1_UNITS = {k: v for k, v in UNITS.items() if k not in ("truncation_error", "harmonics_used")}

_FORMAT = "foilcoeffs-table"
_CSV_MAGIC = b"# foilcoeffs-table-csv "
_ZEROS = b"0" * 64
_CSV_PREAMBLE = re.compile(rb"# foilcoeffs-table-csv (\d+)\n# shape (\d+) (\d+) (\d+)\n"
                           rb"# sha256 ([0-9a-f]{64})\n")
_JSON_TAIL = re.compile(rb'"sha256": "([0-9a-f]{64})"\}\n\Z')
_NONFINITE = {"nan": np.nan, "inf": np.inf, "-inf": -np.inf}
_FLAG_FIELDS = ("converged", "lift_off", "stuck")
_FILE_NAMES = dict(zip(("stiffness", "damping", "converged", "lift_off", "stuck", "residual",
                        "truncation_error", "harmonics_used"), COLUMNS[3:]))
_INT_FIELDS = ("harmonics_used",)


# -- writing -------------------------------------------------------------------------

def to_dataframe(table):
    """The table in tidy long form (see :meth:`CoefficientTable.to_dataframe`)."""
    import pandas as pd

    grids = np.meshgrid(*(getattr(table, n) for n in AXIS_NAMES), indexing="ij")
    cols = [g.ravel() for g in grids] + [getattr(table, n).ravel().copy() for n in _FILE_NAMES]
    order = list(AXIS_NAMES) + [_FILE_NAMES[n] for n in _FILE_NAMES]
    df = pd.DataFrame(dict(zip(order, cols)), columns=list(COLUMNS))
    df.attrs.update(json.loads(json.dumps(_header(table))))
    return df


def write_csv(table, path) -> str:
    """Write ``table`` as checksummed CSV, atomically; return the path written.

    Raises :class:`~foilcoeffs.errors.ParameterError` (and writes nothing) if the table breaks
    an invariant of tables/FORMAT.md section 1.1, so every file written can be read back.
    """
    _check_storable(table)
    return atomic_write(path, _sign(_csv_bytes(table)))


def write_json(table, path) -> str:
    """Write ``table`` as checksummed JSON, atomically; return the path written.

    Raises :class:`~foilcoeffs.errors.ParameterError` (and writes nothing) if the table breaks
    an invariant of tables/FORMAT.md section 1.1, so every file written can be read back.
    """
    _check_storable(table)
    return atomic_write(path, _sign(_json_bytes(table)))


def _check_storable(table):
    broken = invariants.violation(table)
    if broken:
        raise ParameterError(f"table breaks an invariant of tables/FORMAT.md section 1.1 and "
                             f"cannot be stored (read_table would refuse the file): {broken}")


def _header(table) -> dict:
    return {"format": _FORMAT, "schema_version": SCHEMA_VERSION, "method": table.method,
            "units": UNITS, "model": table.model.to_dict(), "settings": table.settings,
            "metadata": table.metadata}


def _csv_bytes(table) -> bytes:
    nf, na, ns = table.shape
    head = [f"# foilcoeffs-table-csv {SCHEMA_VERSION}", f"# shape {nf} {na} {ns}",
            "# sha256 " + "0" * 64,
            "# header " + json.dumps(_header(table), separators=(",", ":"), allow_nan=False),
            ",".join(COLUMNS)]
    grids = np.meshgrid(*(getattr(table, n) for n in AXIS_NAMES), indexing="ij")
    cols = [list(map(repr, g.ravel().tolist())) for g in grids]
    for name in _FILE_NAMES:
        v = getattr(table, name).ravel()
        cols.append(np.where(v, "1", "0").tolist() if v.dtype == bool
                    else list(map(str, v.tolist())) if name in _INT_FIELDS
                    else list(map(repr, v.tolist())))
    rows = map(",".join, zip(*cols))
    return ("\n".join(head) + "\n" + "\n".join(rows) + "\n").encode("ascii")


def _json_bytes(table) -> bytes:
    parts = [f"{json.dumps(k)}: {json.dumps(v, allow_nan=False)}"
             for k, v in _header(table).items()]
    parts.insert(3, f'"shape": {json.dumps(list(table.shape))}')
    parts.append('"axes": {' + ", ".join(f'"{n}": {_float_list(getattr(table, n))}'
                                         for n in AXIS_NAMES) + "}")
    data = []
    for name, key in _FILE_NAMES.items():
        v = getattr(table, name).ravel()
        data.append(f'"{key}": ' + (json.dumps(v.tolist()) if v.dtype == bool or
                                    name in _INT_FIELDS else _float_list(v)))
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


def atomic_write(path, data: bytes) -> str:
    """Write ``data`` to ``path`` through a temporary file, fsync and rename.

    Parameters
    ----------
    path : str or os.PathLike
        Destination; a reader sees the old file or the new one, never a part.
    data : bytes
        Content.

    Returns
    -------
    str
        The path written.
    """
    path = _v.path("path", path, what="a file path (str or os.PathLike, not empty)")
    if os.path.isdir(path):
        _v.fail("path", repr(path), "a file path; that path is an existing directory")
    folder = os.path.dirname(os.path.abspath(path))
    try:
        mode = os.stat(path).st_mode & 0o7777
    except FileNotFoundError:
        mode = 0o644
    except OSError as exc:               # e.g. a file where a folder of the path should be
        raise type(exc)(exc.errno, f"cannot write {path!r} ({exc.strerror})") from None
    prefix = "." + os.path.basename(path) + "."
    try:
        _remove_stale_temps(folder, prefix)
        fd, tmp = tempfile.mkstemp(prefix=f"{prefix}{os.getpid()}.", suffix=".tmp", dir=folder)
    except OSError as exc:               # name the file asked for, not the temporary one
        raise type(exc)(exc.errno, f"cannot write {path!r} ({exc.strerror}; folder "
                                   f"{folder!r})") from None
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


#: Age (s) after which a temporary file without a writer's pid in its name is stale.
_STALE_AGE_S = 3600.0


def _remove_stale_temps(folder: str, prefix: str) -> None:
    """Delete temporary files left by killed writers of the same target.

    Temporary files are named ``.NAME.<pid>.<random>.tmp``.  One whose pid is no longer a
    running process is stale (its writer died between creating it and the rename) and is
    removed; so is an untagged ``.NAME.<random>.tmp`` (older versions) more than
    :data:`_STALE_AGE_S` old, and on systems without POSIX process probes (Windows, where
    ``os.kill`` would terminate the process) any such file that old.  Files of live writers,
    and of this process, are left alone.
    """
    try:
        names = [n for n in os.listdir(folder) if n.startswith(prefix) and n.endswith(".tmp")]
    except OSError:
        return
    for name in names:
        middle = name[len(prefix):-len(".tmp")]
        pid_text, dot, _ = middle.partition(".")
        full = os.path.join(folder, name)
        if dot and pid_text.isdigit() and os.name == "posix":
            pid = int(pid_text)
            if pid == os.getpid() or _pid_alive(pid):
                continue
        else:
            with contextlib.suppress(OSError):
                if time.time() - os.stat(full).st_mtime < _STALE_AGE_S:
                    continue
        with contextlib.suppress(OSError):
            os.unlink(full)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True                                   # exists (another user's) or unknown
    return True


# -- reading -----------------------------------------------------------------------

def read_parts(path) -> tuple[list, dict]:
    """Decode a table file into the constructor arguments of a ``CoefficientTable``.

    This is the storage half of :func:`foilcoeffs.tables.table.read_table`, which builds the
    table from what this returns (storage never imports the table class).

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
    axes : list of numpy.ndarray
        ``[frequency_hz, amplitude_m, static_load_n]`` (Hz, m, N).
    fields : dict
        Keyword arguments of ``CoefficientTable`` (method, model, settings, metadata and the
        cell arrays).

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
    if type(version) is not int or version not in _READABLE_VERSIONS:
        raise TableFormatError(f"{where}: schema_version {version!r} is not supported; this "
                               f"foilcoeffs {__version__} reads schema_version "
                               f"{' and '.join(map(str, _READABLE_VERSIONS))}")
    return version


def _layout(version):
    """(columns, units, cell fields) of a schema version."""
    if version == 1:
        return _V1_COLUMNS, _V1_UNITS, {k: v for k, v in _FILE_NAMES.items() if v in _V1_COLUMNS}
    return COLUMNS, UNITS, _FILE_NAMES


def _integers(v: np.ndarray, name, where) -> np.ndarray:
    if not (np.isfinite(v).all() and (v == np.round(v)).all() and (v >= 0).all()):
        raise TableFormatError(f"{where}: {name} must hold integers >= 0")
    return v.astype(np.int64)


def _verify(raw: bytes, span, stored: bytes, where: str):
    if _digest(raw, span) != stored.decode("ascii"):
        raise TableFormatError(f"{where}: sha256 checksum mismatch: the file was truncated or "
                               f"edited after it was written")


def _check_header(head, where, units=UNITS):
    if not isinstance(head, dict) or head.get("format") != _FORMAT:
        raise TableFormatError(f"{where}: header does not declare format {_FORMAT!r}")
    if head.get("units") != units:
        raise TableFormatError(f"{where}: units {head.get('units')!r} differ from {units!r}")
    m = head["model"]
    if set(m) != {"k1_n_per_m", "k2_n_per_m", "gamma_mu"}:
        raise TableFormatError(f"{where}: model needs exactly k1_n_per_m, k2_n_per_m, gamma_mu")
    return BumpModel(k1=_number(m["k1_n_per_m"]), k2=_number(m["k2_n_per_m"]),
                     gamma_mu=_number(m["gamma_mu"]))


def _number(v):
    if type(v) not in (int, float):
        raise TypeError(f"expected a number, got {v!r}")
    return float(v)


def _read_csv(raw: bytes, where: str) -> tuple[list, dict]:

    m = re.match(rb"# foilcoeffs-table-csv (\d+)\n", raw)
    if not m:
        crlf = b"\r\n" in raw[:200]
        raise TableFormatError(f"{where}: first line must be '# foilcoeffs-table-csv <version>'"
                               + (" ending in LF; this file has CRLF line endings (converted by an "
                                  "editor or a Windows checkout?)" if crlf else ""))
    version = _check_version(int(m.group(1)), where)
    columns, units, names = _layout(version)
    m = _CSV_PREAMBLE.match(raw)
    if not m:
        raise TableFormatError(f"{where}: lines 2-3 must be '# shape nf na ns' and "
                               f"'# sha256 <64 hex digits>'")
    _verify(raw, m.span(5), m.group(5), where)
    shape = tuple(int(g) for g in m.groups()[1:4])
    lines = raw[m.end():].decode("ascii").split("\n")
    if len(lines) > 1 and lines[0].startswith("# header ") and lines[1] != ",".join(columns):
        found = lines[1] if len(lines[1]) <= 300 else lines[1][:297] + "..."
        moved = [c for c, g in zip(columns, lines[1].split(",")) if c != g]
        raise TableFormatError(
            f"{where}: line 5, the column line, is {found!r}; expected exactly "
            f"{','.join(columns)!r} (schema {version})"
            + (f": columns {', '.join(moved)} are renamed or swapped" if moved else ""))
    if not lines[0].startswith("# header ") or lines[1:2] != [",".join(columns)] or lines[-1] != "":
        raise TableFormatError(f"{where}: expected '# header {{...}}', the column line "
                               f"{','.join(columns)!r}, rows, and a final newline")
    head = _json_loads(lines[0][len("# header "):])
    members = {"format", "schema_version", "method", "units", "model", "settings", "metadata"}
    if not isinstance(head, dict) or set(head) != members:
        raise TableFormatError(f"{where}: header members must be exactly {sorted(members)}")
    if _check_version(head["schema_version"], where) != version:
        raise TableFormatError(f"{where}: header schema_version {head['schema_version']} differs "
                               f"from the first line's {version}")
    model = _check_header(head, where, units)
    rows = lines[2:-1]
    n = shape[0] * shape[1] * shape[2]
    if len(rows) != n:
        raise TableFormatError(f"{where}: {len(rows)} data rows, but shape {shape} needs {n}")
    if any(r.count(",") != len(columns) - 1 for r in rows):
        raise TableFormatError(f"{where}: every data row needs {len(columns)} fields")
    cols = list(zip(*(r.split(",") for r in rows)))
    val = {c: _csv_floats(col, c, where) for c, col in zip(columns, cols)
           if c not in ("converged", "lift_off", "stuck")}
    for c in _INT_FIELDS:
        if c in val:
            val[c] = _integers(val[c], c, where)
    for c, col in zip(columns, cols):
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
    cells = {k: val[c].reshape(shape) for k, c in names.items()}
    return axes, dict(method=head["method"], model=model, settings=head["settings"],
                      metadata=head["metadata"], **cells)


def _no_constant(name):
    raise ValueError(f"non-standard JSON constant {name}")


def _unique_members(pairs):
    obj = {}
    for key, value in pairs:
        if key in obj:
            raise ValueError(f"duplicate JSON member {key!r} (each member may appear once)")
        obj[key] = value
    return obj


def _json_loads(text: str):
    """Strict JSON: no NaN/Infinity constants, no duplicate members (FORMAT.md section 2)."""
    return json.loads(text, parse_constant=_no_constant, object_pairs_hook=_unique_members)


#: A CSV float field (FORMAT.md section 2): optional minus, digits, optional fraction and
#: exponent, or nan / inf / -inf.  No spaces, no '+', no '_', no 'Infinity'.
_CSV_FLOAT = re.compile(r"-?[0-9]+(?:\.[0-9]+)?(?:e[-+]?[0-9]+)?|nan|-?inf")


def _csv_floats(col, name, where) -> np.ndarray:
    for row, text in enumerate(col):
        if not _CSV_FLOAT.fullmatch(text):
            raise TableFormatError(f"{where}: data row {row + 1}, column {name}: {text!r} is not a "
                                   f"number in the table grammar (e.g. 6000000.0, 1e-07, nan, inf)")
    return np.array([float(x) for x in col])


def _read_json(raw: bytes, where: str) -> tuple[list, dict]:

    tail = _JSON_TAIL.search(raw)
    if not tail:
        crlf = b"\r\n" in raw[-200:]
        raise TableFormatError(f"{where}: a JSON table must end with '\"sha256\": \"<64 hex "
                               f"digits>\"}}' and a newline "
                               + ("(this file has CRLF line endings)" if crlf else "(truncated file?)"))
    try:
        _verify(raw, tail.span(1), tail.group(1), where)
    except TableFormatError:
        # A file of another schema version may sign differently: say so if it declares one.
        with contextlib.suppress(ValueError, TypeError, AttributeError):
            version = json.loads(raw.decode("ascii")).get("schema_version")
            if type(version) is int and version != SCHEMA_VERSION:
                _check_version(version, where)
        raise
    doc = _json_loads(raw.decode("ascii"))
    if not isinstance(doc, dict):
        raise TableFormatError(f"{where}: top level must be a JSON object")
    version = _check_version(doc.get("schema_version"), where)
    _, units, names = _layout(version)
    expected = {"format", "schema_version", "method", "shape", "units", "model", "settings",
                "metadata", "axes", "data", "sha256"}
    if set(doc) != expected or doc["sha256"] != tail.group(1).decode("ascii"):
        raise TableFormatError(f"{where}: top-level members must be exactly {sorted(expected)}")
    model = _check_header(doc, where, units)
    shape = doc["shape"]
    if not (isinstance(shape, list) and len(shape) == 3 and all(type(s) is int for s in shape)):
        raise TableFormatError(f"{where}: shape must be three integers, got {shape!r}")
    shape = tuple(shape)
    if set(doc["axes"]) != set(AXIS_NAMES) or set(doc["data"]) != set(names.values()):
        raise TableFormatError(f"{where}: axes or data members do not match the schema")
    axes = [_floats(doc["axes"][n], n, s, where) for n, s in zip(AXIS_NAMES, shape)]
    n = shape[0] * shape[1] * shape[2]
    cells = {}
    for name, key in names.items():
        v = doc["data"][key]
        if name in _INT_FIELDS:
            if not (isinstance(v, list) and len(v) == n and
                    all(type(x) is int and x >= 0 for x in v)):
                raise TableFormatError(f"{where}: data.{key} must be {n} integers >= 0")
            cells[name] = np.array(v, dtype=np.int64).reshape(shape)
        elif name in _FLAG_FIELDS:
            if not (isinstance(v, list) and len(v) == n and all(type(x) is bool for x in v)):
                raise TableFormatError(f"{where}: data.{key} must be {n} booleans")
            cells[name] = np.array(v, dtype=bool).reshape(shape)
        else:
            cells[name] = _floats(v, key, n, where).reshape(shape)
    return axes, dict(method=doc["method"], model=model, settings=doc["settings"],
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

