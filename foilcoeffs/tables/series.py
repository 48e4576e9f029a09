"""The bearing structure and the gas film in series.

The film and the structure carry the same force and their displacements add,
so for small harmonic perturbations about the static state their complex
impedances ``Z = K + i omega C`` combine like springs in series::

    Z = (Z_film^-1 + Z_struct^-1)^-1 = Z_film (Z_film + Z_struct)^-1 Z_struct

(the second form needs only ``Z_film + Z_struct`` to be invertible, so a
structure or film that is singular in one direction, e.g. a partial arc, is
handled).  ``K = Re Z``, ``C = Im Z / omega``.

Assumptions, written down:

* small perturbation: both parts are linearised about one static state; the
  structure's coefficients are describing-function values at one amplitude,
  the amplitude of the *structure's* motion.  In series the structure moves
  less than the journal: :func:`bearing_with_film` takes the structure as
  given; :func:`bearing_with_film_consistent` solves, per station, for the
  bump amplitude consistent with the film's share of the journal amplitude;
* massless top foil and bumps: no inertia between film and structure;
* **per station** (``per_station=True``): film station ``i`` rests on bump
  ``i`` only, and both act along the bump's normal ``n_i`` (locality: no
  coupling between stations through the top foil or the film; the film's
  cross-coupled terms cannot be represented at one station); the bearing
  matrices are ``sum_i Z_i n_i n_i^T``;
* **lumped**: the film's 2x2 matrices (with any cross-coupling) in series
  with the structure's 2x2 matrices summed over the bumps.

The film's ``K(omega)`` and ``C(omega)`` come from the user's own Reynolds
solver, given at the frequencies of the structure's coefficients.
"""

from __future__ import annotations

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError

__all__ = ["series_impedance", "series_coefficients", "bearing_with_film", "bearing_with_film_consistent"]


def series_impedance(z_a, z_b, *, matrix: bool = False):
    """Two impedances in series, ``(z_a^-1 + z_b^-1)^-1``.

    Parameters
    ----------
    z_a, z_b : complex array_like
        Impedances ``K + i omega C`` (N/m); scalars broadcast, or with
        ``matrix=True`` stacks of ``(..., 2, 2)`` matrices.
    matrix : bool
        Treat the last two axes as matrices.

    Returns
    -------
    ndarray (complex)
        Series impedance (N/m).

    Raises
    ------
    ParameterError
        If ``z_a + z_b`` is singular (scalar: zero), so the series is undefined.
    """
    a = np.asarray(z_a, dtype=complex)
    b = np.asarray(z_b, dtype=complex)
    s = a + b
    if not matrix:
        zero = s == 0
        if np.any(zero):
            raise ParameterError("z_a + z_b is zero at some point: series impedance undefined")
        return a * b / s
    if a.shape[-2:] != (2, 2) or b.shape[-2:] != (2, 2):
        raise ParameterError(f"matrix impedances must end in (2, 2), got {a.shape} and {b.shape}")
    a, b, s = np.broadcast_arrays(a, b, s)
    det = s[..., 0, 0] * s[..., 1, 1] - s[..., 0, 1] * s[..., 1, 0]
    norm = np.max(np.abs(s), axis=(-2, -1)) ** 2
    if np.any(np.abs(det) <= 1e-14 * norm):
        raise ParameterError("Z_film + Z_struct is singular at some frequency: series impedance undefined")
    return a @ np.linalg.solve(s, b)


def series_coefficients(k_a, c_a, k_b, c_b, omega, *, matrix: bool = False):
    """Stiffness and damping of two spring-damper elements in series.

    Parameters
    ----------
    k_a, k_b : array_like
        Stiffness of each element (N/m), shape ``(nf,)`` or ``(nf, 2, 2)``
        with ``matrix=True`` (or broadcastable).
    c_a, c_b : array_like
        Damping of each element (N*s/m), same shapes.
    omega : array_like, shape (nf,)
        Frequency (rad/s), > 0.
    matrix : bool
        Inputs are 2x2 matrices on the last two axes.

    Returns
    -------
    K : ndarray
        Series stiffness (N/m).
    C : ndarray
        Series damping (N*s/m).
    """
    w = _v.array("omega", omega, low=0.0, low_open=True, unit="rad/s")
    wb = w[..., None, None] if matrix else w
    za = np.asarray(k_a, float) + 1j * wb * np.asarray(c_a, float)
    zb = np.asarray(k_b, float) + 1j * wb * np.asarray(c_b, float)
    z = series_impedance(za, zb, matrix=matrix)
    return z.real, z.imag / wb


def bearing_with_film(coefficients, film_stiffness, film_damping, *, per_station: bool):
    """Bearing 2x2 K and C of the structure and the gas film in series, against frequency.

    Parameters
    ----------
    coefficients : StructureCoefficients
        Structure about its static state (:func:`~foilcoeffs.tables.structure_dynamic.structure_coefficients`),
        at frequencies ``f`` (shape ``(nf,)``).
    film_stiffness, film_damping : array_like
        Film coefficients at the same frequencies (N/m, N*s/m): per station,
        shape ``(nf, N)`` or ``(N,)`` (one per bump); lumped, ``(nf, 2, 2)``
        or ``(2, 2)``.
    per_station : bool
        Station-by-station series (locality assumption) or lumped 2x2 series.

    Returns
    -------
    K : ndarray, shape (nf, 2, 2)
        Bearing stiffness (N/m).
    C : ndarray, shape (nf, 2, 2)
        Bearing damping (N*s/m).

    Raises
    ------
    ParameterError
        Shapes that do not match the stations or frequencies; a film station on a
        bump out of contact that carries film stiffness (per station, the
        series with a zero structure is zero, which is returned, not raised).
    """
    c = coefficients
    w = 2 * np.pi * c.frequency_hz
    nf, nb = c.bump_stiffness.shape
    kf = _v.array("film_stiffness", film_stiffness, unit="N/m")
    cf = _v.array("film_damping", film_damping, unit="N*s/m")
    if kf.shape != cf.shape:
        raise ParameterError(f"film_stiffness has shape {kf.shape} but film_damping has {cf.shape}")
    if per_station:
        if kf.shape == (nb,):
            kf, cf = np.broadcast_to(kf, (nf, nb)), np.broadcast_to(cf, (nf, nb))
        if kf.shape != (nf, nb):
            raise ParameterError(f"per-station film coefficients must have shape ({nb},) or ({nf}, {nb}) "
                                 f"(frequencies x bumps), got {kf.shape}")
        zf = kf + 1j * w[:, None] * cf
        zs = c.bump_stiffness + 1j * w[:, None] * c.bump_damping
        s = zf + zs
        z = np.where(s != 0, zf * zs / np.where(s != 0, s, 1.0), 0.0)     # no structure: no series path
        ang = c.angle_rad
        n = np.stack([np.cos(ang), np.sin(ang)], axis=1)
        zm = np.einsum("fi,iab->fab", z, n[:, :, None] * n[:, None, :])
        return zm.real, zm.imag / w[:, None, None]
    if kf.shape == (2, 2):
        kf, cf = np.broadcast_to(kf, (nf, 2, 2)), np.broadcast_to(cf, (nf, 2, 2))
    if kf.shape != (nf, 2, 2):
        raise ParameterError(f"lumped film coefficients must have shape (2, 2) or ({nf}, 2, 2), got {kf.shape}")
    return series_coefficients(kf, cf, c.stiffness, c.damping, w, matrix=True)


def bearing_with_film_consistent(structure, state, film_stiffness, film_damping, frequency_hz,
                                 journal_amplitude_m):
    """Per-station series with each bump's amplitude made consistent with the film's share.

    Station ``i`` is compressed by a harmonic radial amplitude ``A_i`` (film plus
    bump).  In series the bump moves by ``a_i = |Z_f / (Z_f + Z_s(a_i))| A_i``,
    and its describing-function impedance ``Z_s`` depends on ``a_i``; this solves
    that scalar equation per station and frequency (Brent's method on
    ``[0, min(A_i, lift-off)]``: the left side is >= 0 at 0 and <= 0 at ``A_i``),
    then assembles as :func:`bearing_with_film` with ``per_station=True``.
    Closed forms of each bump at its static load (mean force ``F0``).

    Parameters
    ----------
    structure : BearingStructure
    state : StaticState
        Static state of that structure.
    film_stiffness, film_damping : array_like, shape (N,) or (nf, N)
        Film coefficients per station (N/m, N*s/m).
    frequency_hz : float or array_like, shape (nf,)
        Frequency (Hz), > 0.
    journal_amplitude_m : float or array_like, shape (N,)
        Radial amplitude at each station, film plus structure (m), >= 0.

    Returns
    -------
    K : ndarray, shape (nf, 2, 2)
        Bearing stiffness (N/m).
    C : ndarray, shape (nf, 2, 2)
        Bearing damping (N*s/m).
    bump_amplitude : ndarray, shape (nf, N)
        Consistent bump amplitude ``a_i`` (m), 0 out of contact.

    Raises
    ------
    LiftOffError
        If a station's consistent bump amplitude reaches its lift-off amplitude.
    """
    from scipy.optimize import brentq

    from ..errors import LiftOffError
    from ..model.closedform import energy_coefficients
    from .structure import _loaded, _per_bump

    f = np.atleast_1d(_v.array("frequency_hz", frequency_hz, low=0.0, low_open=True, unit="Hz"))
    if f.ndim != 1:
        raise ParameterError(f"frequency_hz must be a scalar or 1-D, got shape {f.shape}")
    nb, nf = structure.n_bumps, f.size
    amp = _per_bump("journal_amplitude_m", journal_amplitude_m, nb, "m")
    if np.any(amp < 0):
        raise ParameterError(f"journal_amplitude_m must be >= 0 m, got {float(amp.min())!r}")
    kf = _v.array("film_stiffness", film_stiffness, unit="N/m")
    cf = _v.array("film_damping", film_damping, unit="N*s/m")
    if kf.shape == (nb,):
        kf, cf = np.broadcast_to(kf, (nf, nb)), np.broadcast_to(cf, (nf, nb))
    if kf.shape != (nf, nb) or cf.shape != kf.shape:
        raise ParameterError(f"film coefficients must have shape ({nb},) or ({nf}, {nb}), got {kf.shape} "
                             f"and {cf.shape}")
    w = 2 * np.pi * f
    z = np.zeros((nf, nb), complex)
    a_out = np.zeros((nf, nb))
    for i in np.flatnonzero(_loaded(state)):
        m, f0 = structure.models[i], float(state.bump_load_n[i])
        a_lift = f0 / m.loading_stiffness
        for j in range(nf):
            zf = kf[j, i] + 1j * w[j] * cf[j, i]

            def zs(a):
                k, c = energy_coefficients(m, f0, a, w[j], on_lift_off="nan")
                return float(k) + 1j * w[j] * float(c)

            def h(a):
                return abs(zf / (zf + zs(a))) * amp[i] - a

            hi = min(amp[i], a_lift * (1.0 - 1e-12))
            if amp[i] == 0.0 or zf == 0:
                a = 0.0
            elif h(hi) > 0.0:
                raise LiftOffError(
                    f"station {i} (bump at {np.degrees(structure.angle_rad[i]):.1f} deg, load {f0:.6g} N) at "
                    f"{f[j]:g} Hz: the bump's share of journal_amplitude_m[{i}] = {float(amp[i])!r} m reaches "
                    f"its lift-off amplitude {a_lift!r} m")
            else:
                a = brentq(h, 0.0, hi, xtol=1e-15 * amp[i], rtol=4 * np.finfo(float).eps)
            s = zs(a)
            z[j, i] = zf * s / (zf + s) if zf != 0 else 0.0
            a_out[j, i] = a
    ang = structure.angle_rad
    n = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    zm = np.einsum("fi,iab->fab", z, n[:, :, None] * n[:, None, :])
    return zm.real, zm.imag / w[:, None, None], a_out
