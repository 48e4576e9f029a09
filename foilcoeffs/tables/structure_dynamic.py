"""2x2 structural stiffness and damping of a bearing structure about its static state.

Each bump in contact gets ``K_i, C_i`` at its own radial amplitude and the
frequency, from the closed forms (:func:`~foilcoeffs.model.closedform.energy_coefficients`,
with the static bump load as the mean force ``F0``) or from a
:class:`~foilcoeffs.tables.table.CoefficientTable`; the 2x2 matrices are
``K = sum_i K_i n_i n_i^T`` (as in :mod:`foilcoeffs.tables.bearing`).  Bumps out of
contact contribute nothing.  Per unit area (for Reynolds-equation codes): ``K_i / A_i``
with ``A_i`` the foil area the bump supports, and the loss factor ``omega C_i / K_i``.
The static state comes from :func:`foilcoeffs.tables.structure.solve_static`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from ..errors import LiftOffError, ParameterError
from ..model.closedform import energy_coefficients
from .structure import BearingStructure, StaticState, _loaded, _per_bump

__all__ = ["StructureCoefficients", "structure_coefficients"]


@dataclass(frozen=True, eq=False)
class StructureCoefficients:
    """2x2 structural K and C about a static state, and per-bump values.

    Attributes
    ----------
    frequency_hz : ndarray, shape (nf,)
    stiffness : ndarray, shape (nf, 2, 2)
        ``K`` (N/m).
    damping : ndarray, shape (nf, 2, 2)
        ``C`` (N*s/m).
    bump_stiffness : ndarray, shape (nf, N)
        ``K_i`` (N/m), 0 out of contact.
    bump_damping : ndarray, shape (nf, N)
        ``C_i`` (N*s/m).
    stiffness_per_area : ndarray, shape (nf, N)
        ``K_i / A_i`` (N/m^3).
    loss_factor : ndarray, shape (nf, N)
        ``omega C_i / K_i`` (-), 0 out of contact.
    angle_rad : ndarray, shape (N,)
    source : str
        ``"closed_form"`` or ``"table"``.
    dropped : ndarray of bool, shape (N,)
        Bumps in static contact left out because their amplitude lifts them off
        (``on_lift_off="drop"``).
    """

    frequency_hz: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    bump_stiffness: np.ndarray
    bump_damping: np.ndarray
    stiffness_per_area: np.ndarray
    loss_factor: np.ndarray
    angle_rad: np.ndarray
    source: str
    dropped: np.ndarray


def structure_coefficients(structure: BearingStructure, static: StaticState, amplitude_m, frequency_hz,
                           *, table=None, on_lift_off: str = "raise", **lookup_kwargs) -> StructureCoefficients:
    """Bearing structure's 2x2 stiffness and damping about a static state.

    Parameters
    ----------
    structure : BearingStructure
    static : StaticState
        From :func:`solve_static` on the same structure.
    amplitude_m : float or array_like, shape (N,)
        Dynamic radial amplitude at each bump, half peak-to-peak (m), >= 0.
    frequency_hz : float or array_like, shape (nf,)
        Frequency (Hz), > 0.
    table : CoefficientTable, optional
        Take the bump coefficients from this table (one table for every bump)
        instead of the closed forms of each bump's own model.
    on_lift_off : {"raise", "drop"}
        A bump in contact whose amplitude would lift it off its static load
        (closed-form route): raise, or leave it out of K and C and flag it in
        ``StructureCoefficients.dropped``.
    **lookup_kwargs
        Passed to :meth:`CoefficientTable.lookup` (``method``, ``bounds``, ``invalid``).

    Returns
    -------
    StructureCoefficients

    Raises
    ------
    LiftOffError
        If a bump in contact would lift off at its amplitude (message names the bump), if
        no bump carries static load, or if ``on_lift_off="drop"`` would drop every loaded bump.
    """
    if static.bump_load_n.shape != (structure.n_bumps,):
        raise ParameterError(f"static has {static.bump_load_n.size} bumps but the structure has "
                             f"{structure.n_bumps}")
    amp = _per_bump("amplitude_m", amplitude_m, structure.n_bumps, "m")
    if np.any(amp < 0):
        raise ParameterError(f"amplitude_m must be >= 0 m, got {float(amp.min())!r}")
    f = np.atleast_1d(_v.array("frequency_hz", frequency_hz, low=0.0, low_open=True, unit="Hz"))
    if f.ndim != 1:
        raise ParameterError(f"frequency_hz must be a scalar or 1-D, got shape {f.shape}")
    w = 2 * np.pi * f
    nb = structure.n_bumps
    kb = np.zeros((f.size, nb))
    cb = np.zeros((f.size, nb))
    on = _loaded(static)
    idx = np.flatnonzero(on)
    if on_lift_off not in ("raise", "drop"):
        raise ParameterError(f"on_lift_off must be 'raise' or 'drop', got {on_lift_off!r}")
    dropped = np.zeros(nb, bool)
    if idx.size == 0:
        raise LiftOffError(
            f"no bump carries static load (all {nb} bumps are out of contact or at 0 N, largest "
            f"load {float(np.max(static.bump_load_n, initial=0.0))!r} N): the structure has no "
            "stiffness or damping about this state; expected a static state with at least one "
            "loaded bump (more journal load, or a preload)")
    if table is not None:
        tm = getattr(table, "model", None)
        other = [i for i in idx if tm is not None and structure.models[i] != tm]
        if other:
            i = other[0]
            raise ParameterError(
                f"table.model = {tm!r} is not allowed with bump {i}'s model "
                f"{structure.models[i]!r} ({len(other)} of {idx.size} loaded bumps differ): the "
                "static loads come from the bumps' own models, so K and C must too; expected a "
                "table built for the same BumpModel")
    if table is not None and idx.size:
        k, c = table.lookup(f[:, None], amp[None, idx], static.bump_load_n[None, idx], **lookup_kwargs)
        kb[:, idx], cb[:, idx] = k, c
    elif table is None:
        for i in idx:
            m, f0 = structure.models[i], float(static.bump_load_n[i])
            k, c = energy_coefficients(m, f0, amp[i], w, on_lift_off="nan")
            if np.any(np.isnan(k)):
                if on_lift_off == "drop":
                    dropped[i] = True
                    continue
                raise LiftOffError(
                    f"bump {i} (at {np.degrees(structure.angle_rad[i]):.1f} deg) carries {f0:.6g} N, and "
                    f"amplitude_m[{i}] = {float(amp[i])!r} m lifts it off (limit F0 / k_L = "
                    f"{f0 / m.loading_stiffness!r} m); lower the amplitude or pass on_lift_off='drop'")
            kb[:, i], cb[:, i] = k, c
    if dropped[idx].all():
        raise LiftOffError(
            f"every loaded bump ({idx.size} of {nb}) lifts off at its amplitude (largest "
            f"amplitude_m {float(amp[idx].max())!r} m), so on_lift_off='drop' would leave no "
            "support: K = C = 0; expected an amplitude below some bump's lift-off amplitude F0 / k_L")
    n = structure.normals
    proj = n[:, :, None] * n[:, None, :]
    K = np.einsum("fi,iab->fab", kb, proj)
    C = np.einsum("fi,iab->fab", cb, proj)
    with np.errstate(invalid="ignore", divide="ignore"):
        eta = np.where(kb > 0, w[:, None] * cb / np.where(kb > 0, kb, 1.0), 0.0)
    return StructureCoefficients(frequency_hz=f, stiffness=K, damping=C, bump_stiffness=kb, bump_damping=cb,
                                 stiffness_per_area=kb / structure.area_m2[None, :], loss_factor=eta,
                                 angle_rad=structure.angle_rad,
                                 source="table" if table is not None else "closed_form", dropped=dropped)
