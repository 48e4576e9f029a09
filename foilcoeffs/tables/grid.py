"""Grid specification of a coefficient table: frequency x amplitude x static load.

The default grid (:meth:`TableGrid.default`) is sized for the nominal preset
``BumpModel.swanson2006()``:

* ``frequency_hz``: 40 values, geometric from 5 Hz to 2 kHz (bearing
  whirl and rotor speeds from slow roll to about 120 krpm);
* ``amplitude_m``: 30 values, geometric from 0.1 um to 200 um, which spans,
  at every load, the stuck range (below ``gamma_mu F0 / k1``: 0.37 um at
  10 N, 18 um at 500 N), the friction-active range and, for light loads,
  lift-off (``F0 / k_L``: 9.5 um at 10 N, 0.47 mm at 500 N);
* ``static_load_n``: 15 values, geometric from 10 N to 500 N per bump
  (Swanson's studies use 50-400 N).

Axes are given on the command line as ``START:STOP:N`` (``N`` geometrically
spaced values, the natural spacing for positive quantities spanning
decades), ``lin:START:STOP:N`` (linear), or a comma-separated list.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError

__all__ = ["TableGrid", "parse_axis", "check_grid_size", "AXES"]

#: Axis names, in the order of the table's array dimensions.
AXES = ("frequency_hz", "amplitude_m", "static_load_n")


#: Most values ``parse_axis`` makes from ``START:STOP:N`` (the default grid has 40 at most);
#: a larger N is a typo, and 1e9 values would exhaust the memory before any check ran.
MAX_AXIS_POINTS = 100_000
#: Most cells of a grid given on the command line (the default has 18,000): 1e8 cells hold
#: about 9 GB of results and take days to build by MHB.
MAX_GRID_CELLS = 100_000_000


#: Unit of each axis (Hz, m, N).
AXIS_UNITS = {"frequency_hz": "Hz", "amplitude_m": "m", "static_load_n": "N"}


def check_axis(name: str, values) -> np.ndarray:
    """A table axis: non-empty, 1-D, finite, > 0, strictly increasing in value and in ``ln``.

    The one axis check of the package (:class:`TableGrid` and
    :class:`~foilcoeffs.tables.table.CoefficientTable` both use it).  Returns a read-only array.
    """
    return _v.axis(name, values, unit=AXIS_UNITS.get(name, ""), low=0.0, low_open=True, log=True)


@dataclass(frozen=True, eq=False)
class TableGrid:
    """Validated axes of a coefficient table.

    Parameters
    ----------
    frequency_hz : array_like
        Excitation frequencies (Hz), strictly increasing, positive, finite.
    amplitude_m : array_like
        Displacement amplitudes, half peak-to-peak (m), same rules.
    static_load_n : array_like
        Mean bump forces (N), same rules.
    """

    frequency_hz: np.ndarray
    amplitude_m: np.ndarray
    static_load_n: np.ndarray

    def __post_init__(self):
        for name in AXES:
            object.__setattr__(self, name, check_axis(name, getattr(self, name)))

    @classmethod
    def default(cls) -> "TableGrid":
        """The documented default grid for the nominal preset (40 x 30 x 15)."""
        return cls(np.geomspace(5.0, 2000.0, 40), np.geomspace(1e-7, 2e-4, 30),
                   np.geomspace(10.0, 500.0, 15))

    @property
    def shape(self) -> tuple[int, int, int]:
        """``(n_frequency, n_amplitude, n_static_load)``."""
        return (self.frequency_hz.size, self.amplitude_m.size, self.static_load_n.size)

    @property
    def size(self) -> int:
        """Number of cells."""
        return int(np.prod(self.shape))

    def __eq__(self, other):
        return isinstance(other, TableGrid) and all(
            np.array_equal(getattr(self, a), getattr(other, a)) for a in AXES)

    __hash__ = None


def parse_axis(name: str, text: str) -> np.ndarray:
    """Parse a command-line axis: ``START:STOP:N``, ``lin:START:STOP:N`` or ``a,b,c``.

    Parameters
    ----------
    name : str
        Axis name, for error messages.
    text : str
        The specification.

    Returns
    -------
    ndarray
        Validated axis values (unit of the axis).
    """
    t = text.strip()
    if not isinstance(text, str):
        _v.fail(f"axis {name}", _v.shown(text), "a string START:STOP:N, lin:START:STOP:N or a,b,c",
                type_error=True)
    usage = (f"axis {name} = {text!r} is not allowed (cannot parse it); expected START:STOP:N "
             "(geometric), lin:START:STOP:N, or a comma-separated list")
    if ":" not in t:
        try:
            values = [float(v) for v in t.split(",")]
        except ValueError:
            raise ParameterError(usage) from None
        return check_axis(name, values)
    parts = t.split(":")
    linear = parts[0].lower() == "lin"
    if linear:
        parts = parts[1:]
    try:
        if len(parts) != 3:
            raise ValueError
        start, stop, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise ParameterError(usage) from None
    if n < 1:
        _v.fail(f"axis {name}", f"{text!r} (N = {n})", "N >= 1 values")
    if n > MAX_AXIS_POINTS:
        _v.fail(f"axis {name}", f"{text!r} (N = {n})", f"N <= {MAX_AXIS_POINTS} values per axis")
    if not (np.isfinite(start) and np.isfinite(stop)):
        _v.fail(f"axis {name}", f"{text!r} (a non-finite end)", "finite START and STOP")
    if n == 1 and start != stop:
        _v.fail(f"axis {name}", f"{text!r} (1 value between two different ends)",
                "N >= 2, or START:START:1")
    if stop < start:
        _v.fail(f"axis {name}", f"{text!r} (STOP < START)", "STOP >= START: axes must increase")
    if not linear and start <= 0.0:
        _v.fail(f"axis {name}", f"{text!r} (geometric with START = {start!r})",
                "START > 0 for a geometric axis (or lin:START:STOP:N)")
    values = np.linspace(start, stop, n) if linear else np.geomspace(start, stop, n)
    return check_axis(name, values)


def check_grid_size(*axes) -> int:
    """Number of cells of a command-line grid; refuses more than :data:`MAX_GRID_CELLS`."""
    sizes = [int(np.size(a)) for a in axes]
    cells = int(np.prod(sizes, dtype=object))
    if cells > MAX_GRID_CELLS:
        raise ParameterError(
            f"grid = {' x '.join(map(str, sizes))} = {cells} cells is not allowed; expected at "
            f"most {MAX_GRID_CELLS} cells (build a large grid in parts)")
    return cells
