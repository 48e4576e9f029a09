"""Interpolation engine behind :meth:`foilcoeffs.CoefficientTable.lookup`.

Interpolation variables (the same for every method; ``tables/FORMAT.md``
spells out the arithmetic so other codes can reproduce it):

* the coordinates are ``ln(frequency_hz)``, ``ln(amplitude_m)`` and
  ``ln(static_load_n)``: table axes are geometric, and the simple bump model
  is positively homogeneous (``K`` and ``C omega`` depend on amplitude and
  static load only through their ratio), so in log coordinates the stick and
  lift-off thresholds are straight lines of slope one;
* the values are ``K`` and ``C omega`` (``omega = 2 pi f``); ``C`` is
  recovered by dividing by the exact ``omega`` of the query.  For the
  massless bump ``C omega`` does not depend on frequency, so an ``"eq10"``
  table is reproduced exactly (to rounding) at any frequency.  In the code
  the product is formed as ``(1 - t) (f_i / f) C_i + t (f_{i+1} / f) C_{i+1}``
  (``C_i`` already interpolated over amplitude and load), which is the same
  number and returns a node's ``C`` bit for bit.

Methods: ``"linear"`` is trilinear in the log coordinates; ``"pchip"`` is
the tensor product of 1-D PCHIP (Fritsch--Butland derivatives with SciPy's
one-sided end rule), applied along static load, then amplitude, then
frequency, which is what ``scipy.interpolate.RegularGridInterpolator(method=
"pchip")`` computes.  Both return table nodes exactly and neither leaves the
range of the eight corners of the cell containing the point.

A lookup *uses* a table cell when the cell is in the point's stencil: on
each axis the nodes ``i, i+1`` of the interval holding the point (only node
``i`` if the point sits on it, only ``i+1`` if on that), widened to
``i-1 .. i+2`` for PCHIP (clamped to the axis).  A stencil containing a cell
that is lifted off or not converged makes the point invalid.
"""

from __future__ import annotations

import math
import warnings
from bisect import bisect_right

import numpy as np

from .. import _validate as _v
from ..errors import ExtrapolationWarning, InvalidCellError, OutOfRangeError, ParameterError

__all__ = ["AXIS_NAMES", "BOUNDS", "INVALID", "METHODS", "CoefficientInterpolator"]

#: Lookup axes, in table order.
AXIS_NAMES = ("frequency_hz", "amplitude_m", "static_load_n")
#: Unit of each axis, for the messages (SI, frequency in Hz).
AXIS_UNITS = {"frequency_hz": "Hz", "amplitude_m": "m", "static_load_n": "N"}
#: Interpolation methods.
METHODS = ("linear", "pchip")
#: Policies for points outside the table.
BOUNDS = ("raise", "clip", "extrapolate")
#: Policies for points whose stencil touches an invalid cell.
INVALID = ("raise", "nan")

#: Points per vectorised block: large enough to amortise per-call overhead,
#: small enough that the block's temporaries (about 300 B per point) stay in
#: cache.  Measured on 10^6 points, each call right after a
#: RegularGridInterpolator call that evicts the caches (as in ``foilcoeffs
#: bench``, and as inside a larger solver), medians of 6 interleaved runs:
#: 6.0 / 7.8 / 5.3 Mpts/s at 4096 / 8192 / 16384 points per block.
_CHUNK = 8192
#: PCHIP gathers 128 values per point; smaller blocks keep them in cache.
_PCHIP_CHUNK = 1024


class _Axis:
    """One table axis with the precomputed data for locating points on it."""

    def __init__(self, name: str, nodes: np.ndarray):
        x = np.array(nodes, dtype=float)
        n = x.size
        self.name, self.x, self.n = name, x, n
        self.unit = AXIS_UNITS.get(name, "")
        self.lo, self.hi = float(x[0]), float(x[-1])
        self.imax = max(n - 2, 0)
        self.u = np.log(x)
        self.h = np.diff(self.u) if n > 1 else np.ones(1)
        self.x_next = x[1:] if n > 1 else x.copy()      # node i+1 of interval i
        self._buckets()
        # Python copies for the scalar path (math.log, not np.log, so that a
        # node maps to its own logarithm bit for bit in either path).
        self.xl = x.tolist()
        ul = [math.log(v) for v in self.xl]
        self.ul = ul
        self.hl = [b - a for a, b in zip(ul, ul[1:])] or [1.0]
        self.xnl = self.x_next.tolist()

    def _buckets(self):
        """Bucket table that locates a point with one comparison.

        The span of ``u`` is cut into ``M`` equal buckets, narrower than half
        the smallest node gap.  Widened by more than the rounding error of the
        bucket computation, each bucket still holds at most one interior node,
        so ``g = below[b] + (u >= split[b])`` is exact: ``below[b]`` counts the
        interior nodes below bucket ``b`` and ``split[b]`` is the interior node
        inside it (``inf`` if none).  Buckets 0 and ``M + 2`` are guards.
        """
        self.below = None
        n, u = self.n, self.u
        if n < 3:
            return
        span = float(u[-1] - u[0])
        m = int(math.ceil(2.0 * span / float(np.diff(u).min()))) + 1
        scale = m / span
        eps = 8.0 * 2.0 ** -52 * (float(np.abs(u).max()) * scale + m + 2.0)
        if m > 1 << 16 or eps > 0.25:
            return                                  # fall back to np.searchsorted
        b = np.arange(m + 3)
        lower = u[0] + (b - 1 - eps) / scale
        upper = u[0] + (b + eps) / scale
        inner = u[1:-1]
        below = np.searchsorted(inner, lower, side="left")
        inside = np.searchsorted(inner, upper, side="right") - below
        if inside.max() > 1:                        # cannot happen with this m; be safe
            return
        self.split = np.where(inside == 1, inner[np.minimum(below, inner.size - 1)], np.inf)
        self.below, self.m = below.astype(np.intp), m
        self.scale, self.offset = scale, 1.0 - float(u[0]) * scale

    def locate(self, q, extrapolate=False):
        """Interval index ``g`` (intp) and fraction ``t`` of each point.

        ``g`` is the largest ``i <= n - 2`` with ``u[i] <= ln(q)`` (0 below the
        axis), and ``t = (ln q - u[g]) / (u[g+1] - u[g])``.
        """
        if self.n == 1:
            return np.zeros(q.shape, np.intp), np.zeros(q.shape)
        u = np.log(q)
        if self.n == 2:
            g = np.zeros(q.shape, np.intp)
        elif self.below is not None:
            s = u * self.scale
            s += self.offset
            if extrapolate:
                np.clip(s, 0.0, self.m + 2.0, out=s)
            b = s.astype(np.intp)
            g = self.below[b]
            g += u >= self.split[b]
        else:
            g = np.searchsorted(self.u, u, side="right") - 1
            np.clip(g, 0, self.imax, out=g)
        u -= self.u[g]
        u /= self.h[g]
        return g, u


class CoefficientInterpolator:
    """Immutable interpolator of ``K`` and ``C`` over a coefficient grid.

    Built once per :class:`~foilcoeffs.CoefficientTable`; every call
    allocates its own work arrays, so one instance may serve many threads.

    Parameters
    ----------
    frequency_hz, amplitude_m, static_load_n : ndarray
        Strictly increasing positive axes (Hz, m, N).
    stiffness : ndarray, shape (nf, na, ns)
        Stiffness (N/m); only valid cells are read.
    damping : ndarray, shape (nf, na, ns)
        Damping (N*s/m); only valid cells are read.
    converged, lift_off : ndarray of bool, shape (nf, na, ns)
        Cell flags; a cell is valid iff converged and not lifted off.
    """

    def __init__(self, frequency_hz, amplitude_m, static_load_n, stiffness, damping,
                 converged, lift_off):
        self.axes = tuple(_Axis(n, a) for n, a in zip(AXIS_NAMES, (frequency_hz, amplitude_m,
                                                                   static_load_n)))
        nf, na, ns = self.shape = tuple(ax.n for ax in self.axes)
        self._converged = np.array(converged, dtype=bool)
        self._lift_off = np.array(lift_off, dtype=bool)
        bad = ~self._converged | self._lift_off
        self._bad = bad
        k = np.where(bad, 0.0, stiffness)
        c = np.where(bad, 0.0, damping)
        self._v = np.ascontiguousarray(np.stack([k.ravel(), c.ravel()]))    # (2, cells)
        self._strides = (na * ns, ns)
        self._steps = (na * ns if nf > 1 else 0, ns if na > 1 else 0, 1 if ns > 1 else 0)
        d0, d1, d2 = self._steps
        self._corners = np.array([o0 + o1 for o0 in (0, d0) for o1 in (0, d2, d1, d1 + d2)],
                                 dtype=np.intp)
        # blockok[b]: every corner of the cell block starting at flat index b is
        # valid (edge padding makes the block of a one-node axis that node).
        pad = np.pad(bad, [(0, 1)] * 3, mode="edge")
        anybad = np.zeros_like(bad)
        for o in np.ndindex(2, 2, 2):
            anybad |= pad[tuple(slice(oi, oi + n) for oi, n in zip(o, bad.shape))]
        self._blockok = (~anybad).ravel()
        # Prefix sums of the invalid indicator, for counting bad cells in a box.
        p = np.zeros((nf + 1, na + 1, ns + 1), dtype=np.int64)
        p[1:, 1:, 1:] = bad.cumsum(0).cumsum(1).cumsum(2)
        self._prefix = p.ravel()
        self._pstrides = ((na + 1) * (ns + 1), ns + 1)
        self.scalar_linear = self._make_scalar()

    # -- scalar fast path ------------------------------------------------------
    def _make_scalar(self):
        fa, aa, sa = self.axes
        fx, fu, fh, fxn, flo, fhi, fim = fa.xl, fa.ul, fa.hl, fa.xnl, fa.lo, fa.hi, fa.imax
        ax, au, ah, alo, ahi, aim = aa.xl, aa.ul, aa.hl, aa.lo, aa.hi, aa.imax
        sx, su, sh, slo, shi, sim = sa.xl, sa.ul, sa.hl, sa.lo, sa.hi, sa.imax
        S0, S1 = self._strides
        d0, d1, d2 = self._steps
        VK, VC = self._v[0].tolist(), self._v[1].tolist()
        OK = bytes(self._blockok)
        log, bis = math.log, bisect_right

        def scalar_linear(f, a, s):
            """Trilinear (K, C) at one in-range point with a fully valid block, else None."""
            if not (flo <= f <= fhi and alo <= a <= ahi and slo <= s <= shi):
                return None
            i = bis(fx, f) - 1
            if i > fim:
                i = fim
            j = bis(ax, a) - 1
            if j > aim:
                j = aim
            k = bis(sx, s) - 1
            if k > sim:
                k = sim
            b = i * S0 + j * S1 + k
            if not OK[b]:
                return None
            t0 = (log(f) - fu[i]) / fh[i]
            t1 = (log(a) - au[j]) / ah[j]
            t2 = (log(s) - su[k]) / sh[k]
            r2 = 1.0 - t2
            r1 = 1.0 - t1
            w0, w1, w2, w3 = r1 * r2, r1 * t2, t1 * r2, t1 * t2
            b1, b2 = b + d1, b + d2
            b3 = b1 + d2
            c0, c1, c2, c3 = b + d0, b1 + d0, b2 + d0, b3 + d0
            kl = VK[b] * w0 + VK[b2] * w1 + VK[b1] * w2 + VK[b3] * w3
            kh = VK[c0] * w0 + VK[c2] * w1 + VK[c1] * w2 + VK[c3] * w3
            cl = VC[b] * w0 + VC[b2] * w1 + VC[b1] * w2 + VC[b3] * w3
            ch = VC[c0] * w0 + VC[c2] * w1 + VC[c1] * w2 + VC[c3] * w3
            r0 = 1.0 - t0
            return (kl * r0 + kh * t0,
                    cl * (r0 * (fx[i] / f)) + ch * (t0 * (fxn[i] / f)))

        return scalar_linear

    # -- general path ----------------------------------------------------------
    def __call__(self, frequency_hz, amplitude_m, static_load_n, method="linear",
                 bounds="raise", invalid="raise"):
        """Interpolated ``(K, C)`` (N/m, N*s/m); see :meth:`CoefficientTable.lookup`."""
        if method == "linear":
            r = self.scalar_linear(frequency_hz, amplitude_m, static_load_n) if (
                type(frequency_hz) is float and type(amplitude_m) is float
                and type(static_load_n) is float) else None
            if r is not None and bounds in BOUNDS and invalid in INVALID:
                return r
        for name, val, allowed in (("method", method, METHODS), ("bounds", bounds, BOUNDS),
                                   ("invalid", invalid, INVALID)):
            _v.choice(name, val, allowed)
        raw = []
        for name, val, unit in zip(AXIS_NAMES, (frequency_hz, amplitude_m, static_load_n),
                                   ("Hz", "m", "N")):
            raw.append(_v.real_array(name, val, unit=unit, expected=f"finite real numbers > 0 {unit}"))
        try:
            shape = np.broadcast_shapes(*(r.shape for r in raw))
        except ValueError:
            raise ParameterError(
                "frequency_hz, amplitude_m and static_load_n have shapes "
                f"{tuple(r.shape for r in raw)}: not allowed together; expected shapes that "
                f"broadcast together (numpy rules)") from None
        q = [np.ascontiguousarray(np.broadcast_to(r, shape)).ravel() for r in raw]
        n = q[0].size
        out = np.empty((2, n))
        chunk, size = ((self._linear_chunk, _CHUNK) if method == "linear"
                       else (self._pchip_chunk, _PCHIP_CHUNK))
        # The range check runs per block, while the block is in cache; the first
        # block with a point outside hands the whole call to _apply_bounds.
        checked, extrapolate, lo = False, False, 0
        while lo < n:
            hi = min(lo + size, n)
            block = [x[lo:hi] for x in q]
            if not checked and not all(ax.lo <= x.min() and x.max() <= ax.hi
                                       for ax, x in zip(self.axes, block)):
                q = self._apply_bounds(q, shape, bounds)
                checked, extrapolate, lo = True, bounds == "extrapolate", 0
                continue
            chunk(block, out[:, lo:hi], invalid, shape, lo, extrapolate)
            lo = hi
        if not shape:
            return float(out[0, 0]), float(out[1, 0])
        return out[0].reshape(shape), out[1].reshape(shape)

    def _apply_bounds(self, q, shape, bounds):
        notes = []
        for n, (ax, x) in enumerate(zip(self.axes, q)):
            if ax.lo <= x.min() and x.max() <= ax.hi:
                continue
            bad = ~np.isfinite(x)
            if bad.any():
                raise ParameterError(f"{ax.name} = {_at(x, bad, shape, ax.unit)} is not allowed; expected "
                                     f"finite real numbers > 0 {ax.unit} (table range "
                                     f"[{ax.lo!r}, {ax.hi!r}] {ax.unit})")
            below, above = x < ax.lo, x > ax.hi
            out = below | above
            if bounds == "raise":
                count = f" ({int(out.sum())} of {x.size} points are outside)" if x.size > 1 else ""
                raise OutOfRangeError(
                    f"{ax.name} = {_at(x, out, shape, ax.unit)} is outside the table range "
                    f"[{ax.lo!r}, {ax.hi!r}] {ax.unit}{count}; pass bounds='clip' or "
                    f"bounds='extrapolate' to allow it")
            if (x <= 0.0).any():
                # A zero or negative frequency, amplitude or load is not a physical point:
                # refused by "clip" as by "extrapolate", not moved silently onto the table.
                raise ParameterError(
                    f"{ax.name} = {_at(x, x <= 0.0, shape, ax.unit)} is not allowed; expected values "
                    f"> 0 {ax.unit} "
                    + (f"(bounds='clip' moves only physical points onto the table range "
                       f"[{ax.lo!r}, {ax.hi!r}] {ax.unit})" if bounds == "clip" else
                       f"to extrapolate in ln({ax.name})"))
            if bounds == "clip":
                q[n] = np.clip(x, ax.lo, ax.hi)
            notes.append(f"{ax.name}: {int(below.sum())} below {ax.lo!r} {ax.unit}, "
                         f"{int(above.sum())} above {ax.hi!r} {ax.unit}")
        if notes:
            how = "clipped to the table range" if bounds == "clip" else "extrapolated"
            warnings.warn(f"lookup points outside the table were {how} ({'; '.join(notes)})",
                          ExtrapolationWarning, stacklevel=4)
        return q

    # -- trilinear -------------------------------------------------------------
    def _linear_chunk(self, q, out, invalid, shape, offset, extrapolate):
        (g0, t0), (g1, t1), (g2, t2) = (ax.locate(x, extrapolate) for ax, x in zip(self.axes, q))
        S0, S1 = self._strides
        base = g0 * S0
        base += g1 * S1
        base += g2
        n = base.size
        r0, r1, r2 = 1.0 - t0, 1.0 - t1, 1.0 - t2
        # Corner weights over (amplitude, load): (j,k), (j,k+1), (j+1,k), (j+1,k+1).
        w = np.empty((4, n))
        np.multiply(r1, r2, out=w[0])
        np.multiply(r1, t2, out=w[1])
        np.multiply(t1, r2, out=w[2])
        np.multiply(t1, t2, out=w[3])
        idx = np.add.outer(self._corners, base)                 # (8, n): sides i, i+1
        p = self._v.take(idx, axis=1, mode="clip").reshape(2, 2, 4, n)
        p *= w
        acc = p[:, :, 0] + p[:, :, 1]                            # (value, side, n)
        acc += p[:, :, 2]
        acc += p[:, :, 3]
        # Frequency: K with (1 - t, t); C with (1 - t) f_i / f and t f_{i+1} / f.
        fa = self.axes[0]
        wf = np.empty((2, 2, n))
        wf[0, 0], wf[0, 1] = r0, t0
        np.multiply(r0, fa.x[g0] / q[0], out=wf[1, 0])
        np.multiply(t0, fa.x_next[g0] / q[0], out=wf[1, 1])
        acc *= wf
        np.add(acc[:, 0], acc[:, 1], out=out)
        ok = self._blockok[base]
        if not ok.all():
            sel = np.flatnonzero(~ok)
            ts = [t0[sel], t1[sel], t2[sel]]
            # Off-node points use all eight corners, so a bad block means a bad
            # point; only points on a node plane need the exact stencil count.
            exact = np.zeros(sel.size, bool)
            for t in ts:
                exact |= (t == 0.0) | (t == 1.0)
            if exact.any():
                keep = ~exact
                e = sel[exact]
                boxes = [_linear_box(g[e], t[exact]) for g, t in zip((g0, g1, g2), ts)]
                hit = self._count(boxes) > 0
                keep[np.flatnonzero(exact)[hit]] = True
                sel = sel[keep]
            if sel.size:
                self._report(sel, out, invalid, q, shape, offset,
                             lambda m: [_linear_box(g[m], t[m]) for g, t in ((g0, t0), (g1, t1), (g2, t2))])

    # -- tensor-product PCHIP --------------------------------------------------
    def _pchip_chunk(self, q, out, invalid, shape, offset, extrapolate):
        geo = [_PchipAxis(ax, x, extrapolate) for ax, x in zip(self.axes, q)]
        S0, S1 = self._strides
        idx = (geo[0].idx[:, None, None, :] * S0 + geo[1].idx[None, :, None, :] * S1
               + geo[2].idx[None, None, :, :])
        y = self._v.take(idx, axis=1)                         # (2, 4, 4, 4, n)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            y = geo[2].evaluate(*(y[:, :, :, m] for m in range(4)))    # (2, 4, 4, n)
            y = geo[1].evaluate(*(y[:, :, m] for m in range(4)))       # (2, 4, n)
            y[1] *= self.axes[0].x[geo[0].idx] / q[0]                  # C -> C omega / omega
            out[...] = geo[0].evaluate(*(y[:, m] for m in range(4)))
        boxes = [gm.box() for gm in geo]
        hit = self._count(boxes) > 0
        if hit.any():
            sel = np.flatnonzero(hit)
            self._report(sel, out, invalid, q, shape, offset,
                         lambda m: [(a[m], b[m]) for a, b in boxes])

    # -- invalid cells ---------------------------------------------------------
    def _count(self, boxes):
        """Number of invalid cells in each box ``[a0..b0] x [a1..b1] x [a2..b2]``."""
        (a0, b0), (a1, b1), (a2, b2) = boxes
        P0, P1 = self._pstrides
        p = self._prefix
        hi0, lo0 = (b0 + 1) * P0, a0 * P0
        hi1, lo1 = (b1 + 1) * P1, a1 * P1
        hi2, lo2 = b2 + 1, a2
        return (p[hi0 + hi1 + hi2] - p[hi0 + hi1 + lo2] - p[hi0 + lo1 + hi2] + p[hi0 + lo1 + lo2]
                - p[lo0 + hi1 + hi2] + p[lo0 + hi1 + lo2] + p[lo0 + lo1 + hi2]
                - p[lo0 + lo1 + lo2])

    def _report(self, sel, out, invalid, q, shape, offset, stencil):
        """Points ``sel`` use an invalid cell: write NaN, or raise naming the first.

        ``stencil(m)`` gives the per-axis ``(lo, hi)`` node range of point ``m``.
        """
        if invalid == "nan":
            out[:, sel] = np.nan
            return
        box = tuple(slice(int(a), int(b) + 1) for a, b in stencil(sel[0]))
        cell = tuple(int(c) + s.start for c, s in zip(np.argwhere(self._bad[box])[0], box))
        flags = [f for f, on in (("lift_off", self._lift_off[cell]),
                                 ("not converged", not self._converged[cell])) if on]
        p_idx = offset + int(sel[0])
        where = f" at index {_index(p_idx, shape)}" if shape else ""
        point = ", ".join(f"{ax.name}={float(x[sel[0]])!r}" for ax, x in zip(self.axes, q))
        coords = ", ".join(f"{ax.name}={ax.xl[c]!r}" for ax, c in zip(self.axes, cell))
        raise InvalidCellError(
            f"lookup point ({point}){where} uses table cell {list(cell)} ({coords}), which is "
            f"flagged {' and '.join(flags)}; pass invalid='nan' to get NaN for such points")


def _linear_box(g, t):
    """Per-axis stencil of a linear lookup: nodes with non-zero weight."""
    lo = np.where(t == 1.0, g + 1, g)
    hi = np.where(t == 0.0, g, g + 1)
    return lo, hi


def _index(flat: int, shape) -> tuple:
    return tuple(int(i) for i in np.unravel_index(flat, shape))


def _at(x, mask, shape, unit=""):
    i = int(np.flatnonzero(mask)[0])
    where = f" (at index {_index(i, shape)})" if shape else ""
    return f"{float(x[i])!r}{' ' + unit if unit else ''}{where}"


class _PchipAxis:
    """Stencil geometry of one axis for a block of points (PCHIP)."""

    def __init__(self, ax: _Axis, x, extrapolate):
        g, t = ax.locate(x, extrapolate)
        n = ax.n
        self.n, self.g, self.t = n, g, t
        self.idx = np.stack([np.maximum(g - 1, 0), g, np.minimum(g + 1, n - 1),
                             np.minimum(g + 2, n - 1)])
        ul, u0, u1, u2 = ax.u[self.idx]
        self.h0, self.hl, self.hr = u1 - u0, u0 - ul, u2 - u1
        self.s = np.log(x) - u0 if n > 1 else t      # local coordinate in ln units
        self.has_left, self.has_right = g > 0, g + 2 <= n - 1

    def box(self):
        lo = np.where(self.t == 0.0, self.g, np.where(self.t == 1.0, self.g + 1, self.idx[0]))
        hi = np.where(self.t == 0.0, self.g, np.where(self.t == 1.0, self.g + 1, self.idx[3]))
        return lo, hi

    def evaluate(self, yl, y0, y1, y2):
        """PCHIP on the interval of each point, from the four stencil values."""
        h0, hl, hr = self.h0, self.hl, self.hr
        m0 = (y1 - y0) / h0
        if self.n <= 2:
            d0 = d1 = m0
        else:
            ml = (y0 - yl) / hl
            mr = (y2 - y1) / hr
            d0 = np.where(self.has_left, _interior(hl, h0, ml, m0), _edge(h0, hr, m0, mr))
            d1 = np.where(self.has_right, _interior(h0, hr, m0, mr), _edge(h0, hl, m0, ml))
        tt = (d0 + d1 - 2.0 * m0) / h0
        c3 = tt / h0
        c2 = (m0 - d0) / h0 - tt
        s = self.s
        p = ((c3 * s + c2) * s + d0) * s + y0
        return np.where(self.t == 0.0, y0, np.where(self.t == 1.0, y1, p))


def _interior(hl, hr, ml, mr):
    """Fritsch--Butland derivative at a node between slopes ``ml`` and ``mr``."""
    w1 = 2.0 * hr + hl
    w2 = hr + 2.0 * hl
    whmean = (w1 / ml + w2 / mr) / (w1 + w2)
    flat = (np.sign(ml) != np.sign(mr)) | (ml == 0.0) | (mr == 0.0)
    return np.where(flat, 0.0, 1.0 / whmean)


def _edge(h0, h1, m0, m1):
    """One-sided three-point end derivative, shape-preserving (SciPy's rule)."""
    d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    big = (np.sign(m0) != np.sign(m1)) & (np.abs(d) > 3.0 * np.abs(m0))
    return np.where(np.sign(d) != np.sign(m0), 0.0, np.where(big, 3.0 * m0, d))
