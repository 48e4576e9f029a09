"""Coefficient providers and support blocks for the state-space adapter.

A *coefficient provider* is any callable
``provider(frequency_hz, amplitude_m, static_load_n) -> (K, C)`` returning
one bump's equivalent stiffness (N/m) and damping (N*s/m): a bound
``CoefficientTable.lookup``, or :class:`ClosedFormProvider` around
:func:`foilcoeffs.energy_coefficients`.  :func:`call_provider` evaluates one
on arrays and, when it raises a ``ValueError``, re-raises the same type with
the operating point in the message.

A :class:`Support` is a fixed stiffness/damping block on one DOF or an
(x, y) pair; a :class:`ProviderSupport` produces one at an operating point.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

import foilcoeffs
from foilcoeffs import BumpModel, LiftOffError, ParameterError

from foilcoeffs import _validate as _v

from ._ss_checks import _block, _check_dofs, _jsonable, _scalar

__all__ = ["ClosedFormProvider", "provider_provenance", "call_provider", "Support", "ProviderSupport"]


@dataclass(frozen=True)
class ClosedFormProvider:
    """Coefficient provider from the closed-form loop coefficients.

    Wraps :func:`foilcoeffs.energy_coefficients` in the provider signature
    ``(frequency_hz, amplitude_m, static_load_n) -> (K, C)``.

    Parameters
    ----------
    model : BumpModel
        Bump parameters (k1, k2 in N/m, gamma_mu dimensionless).
    on_lift_off : {"raise", "nan"}
        ``"raise"``: a lift-off point raises :class:`foilcoeffs.LiftOffError`;
        ``"nan"``: it returns NaN (used by the amplitude scans).

    Examples
    --------
    >>> p = ClosedFormProvider(BumpModel.swanson2006())
    >>> k, c = p(50.0, 1e-6, 100.0)       # stuck: K = k1, C = 0
    >>> float(k), float(c)
    (6000000.0, 0.0)
    """

    model: BumpModel
    on_lift_off: str = "raise"

    def __post_init__(self):
        _v.instance("model", self.model, BumpModel, "a foilcoeffs.BumpModel")
        _v.choice("on_lift_off", self.on_lift_off, ("raise", "nan"))

    def __call__(self, frequency_hz, amplitude_m, static_load_n):
        """Equivalent stiffness (N/m) and damping (N*s/m) of one bump.

        Parameters
        ----------
        frequency_hz : array_like
            Vibration frequency (Hz), > 0.
        amplitude_m : array_like
            Half the peak-to-peak tip displacement (m), >= 0.
        static_load_n : array_like
            Midpoint of the bump-force range (N), > 0.
        """
        omega = 2.0 * np.pi * np.asarray(frequency_hz, dtype=float)
        return foilcoeffs.energy_coefficients(self.model, static_load_n, amplitude_m, omega,
                                              on_lift_off=self.on_lift_off)

    @property
    def metadata(self) -> dict:
        """Provenance of the coefficients (JSON-serialisable dict)."""
        return {"source": "foilcoeffs.energy_coefficients (closed form; Swanson 2006 Eq. 10 corrected)",
                "foilcoeffs_version": foilcoeffs.__version__, "model": self.model.to_dict()}


def provider_provenance(provider) -> dict:
    """Best-effort, JSON-serialisable description of where a provider's numbers come from.

    Uses ``provider.metadata`` (or that of the object a bound method belongs
    to, e.g. a table's metadata for ``table.lookup``) when present.
    """
    out = {"provider": getattr(provider, "__qualname__", type(provider).__name__)}
    owner = getattr(provider, "__self__", None)
    for obj in (provider, owner):
        meta = getattr(obj, "metadata", None) if obj is not None else None
        if meta is not None and not callable(meta):
            out["metadata"] = _jsonable(meta)
            break
    return out


def _with_context(exc: ValueError, context: str) -> ValueError:
    """Same exception type as ``exc`` (when constructible) with ``context`` prepended."""
    msg = f"{context}: {exc}"
    try:
        return type(exc)(msg)
    except TypeError:  # a constructor that wants more than a message
        return ParameterError(msg)


def call_provider(provider: Callable, frequency_hz, amplitude_m, static_load_n, *,
                  context: str = "", lift_off: str = "raise"):
    """Evaluate a coefficient provider on (broadcast) arrays.

    Tries one vectorised call; if the provider only takes scalars, loops.
    A ``ValueError`` raised by the provider propagates with the same type and
    the operating point (and ``context``) prepended to its message.

    Parameters
    ----------
    provider : callable
        ``provider(frequency_hz, amplitude_m, static_load_n) -> (K, C)``.
    frequency_hz : array_like
        Frequency (Hz).
    amplitude_m : array_like
        Tip amplitude, half peak-to-peak (m).
    static_load_n : array_like
        Static load per bump (N).
    context : str
        Who is asking (e.g. the support name), for error messages.
    lift_off : {"raise", "nan"}
        With ``"nan"``, points where the provider raises
        :class:`foilcoeffs.LiftOffError` become NaN instead of raising.

    Returns
    -------
    K : ndarray
        Stiffness per bump (N/m), broadcast shape of the inputs.
    C : ndarray
        Damping per bump (N*s/m).

    Raises
    ------
    ParameterError
        The provider returned an infinity, NaN in only one of K and C, or
        ``C < 0``, naming the provider and the operating point (NaN in both K
        and C marks a point without coefficients and is returned as it is).
    """
    if not callable(provider):
        _v.fail("provider", _v.shown(provider), "a callable provider(frequency_hz, amplitude_m, "
                "static_load_n) -> (K, C)", type_error=True)
    _v.choice("lift_off", lift_off, ("raise", "nan"))
    f, a, s = _v.broadcast(
        frequency_hz=_v.array("frequency_hz", frequency_hz, low=0.0, unit="Hz"),
        amplitude_m=_v.array("amplitude_m", amplitude_m, low=0.0, unit="m"),
        static_load_n=_v.array("static_load_n", static_load_n, low=0.0, low_open=True, unit="N"))
    where = (f"coefficient provider {provider_provenance(provider)['provider']}"
             + (f" ({context})" if context else ""))
    if f.ndim:
        try:
            k, c = provider(f, a, s)
            k, c = np.asarray(k, dtype=float), np.asarray(c, dtype=float)
            if k.shape == f.shape and c.shape == f.shape:
                return _checked(k, c, f, a, s, where)
        except LiftOffError:
            if lift_off == "raise":
                k = None  # fall through to the point loop, which names the point
        except (TypeError, ValueError):
            pass  # scalar-only provider or a point-specific error: find it point by point
    k = np.empty(f.shape)
    c = np.empty(f.shape)
    for idx in np.ndindex(f.shape):
        fi, ai, si = float(f[idx]), float(a[idx]), float(s[idx])
        try:
            kk, cc = provider(fi, ai, si)
        except LiftOffError as exc:
            if lift_off == "nan":
                k[idx] = c[idx] = np.nan
                continue
            raise _with_context(exc, f"{where} at frequency {fi!r} Hz, amplitude {ai!r} m, "
                                     f"static load {si!r} N") from exc
        except ValueError as exc:
            raise _with_context(exc, f"{where} at frequency {fi!r} Hz, amplitude {ai!r} m, "
                                     f"static load {si!r} N") from exc
        k[idx], c[idx] = float(np.asarray(kk)), float(np.asarray(cc))
    return _checked(k, c, f, a, s, where)


def _checked(k, c, f, a, s, where):
    """``(k, c)`` after checking a provider's output: finite, ``C >= 0``.

    NaN in *both* K and C at a point is the library's mark of a point without
    coefficients (``ClosedFormProvider(on_lift_off="nan")``, a table lookup with
    ``invalid="nan"``, ``lift_off="nan"`` here) and passes; NaN in only one of
    them, an infinity, or a negative damping is a provider defect and raises
    :class:`~foilcoeffs.errors.ParameterError` naming the operating point.
    """
    marked = np.isnan(k) & np.isnan(c)
    bad = ~marked & ~(np.isfinite(k) & np.isfinite(c) & (c >= 0.0))
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0]) if bad.ndim else ()
        ki, ci = float(k[idx]), float(c[idx])
        what = "negative damping" if np.isfinite(ki) and ci < 0.0 else "a non-finite coefficient"
        count = f" ({int(bad.sum())} of {bad.size} points)" if bad.size > 1 else ""
        raise ParameterError(
            f"{where} returned {what}: K = {ki!r} N/m, C = {ci!r} N*s/m at frequency "
            f"{float(f[idx])!r} Hz, amplitude {float(a[idx])!r} m, static load {float(s[idx])!r} N"
            f"{count}; expected finite K (N/m) and finite C >= 0 N*s/m (a bump only dissipates), "
            "or NaN in both K and C for a point without coefficients (lift-off)")
    return k, c


@dataclass(frozen=True)
class Support:
    """Fixed stiffness and damping block at one DOF or an (x, y) pair of DOFs.

    Parameters
    ----------
    dofs : tuple of (str or int)
        One DOF or two DOFs (x, y), by name or index.
    stiffness : ndarray, shape (len(dofs), len(dofs))
        Support stiffness (N/m); need not be symmetric (cross-coupled terms).
    damping : ndarray, shape (len(dofs), len(dofs))
        Support damping (N*s/m).
    name : str
        Label used in messages and exports.
    provenance : dict
        Where the numbers came from (JSON-serialisable).
    """

    dofs: tuple
    stiffness: np.ndarray
    damping: np.ndarray
    name: str = "support"
    provenance: dict = field(default_factory=dict)

    def __post_init__(self):
        dofs = _check_dofs(self.dofs, self.name)
        n = len(dofs)
        object.__setattr__(self, "dofs", dofs)
        object.__setattr__(self, "stiffness", _block(self.stiffness, n, f"support {self.name!r} stiffness", "N/m"))
        object.__setattr__(self, "damping", _block(self.damping, n, f"support {self.name!r} damping", "N*s/m"))

    def blocks(self, frequency_hz, amplitudes_m):
        """The fixed blocks repeated for each amplitude: ``K``, ``C`` of shape (na, d, d)."""
        na = np.atleast_1d(amplitudes_m).size
        return (np.broadcast_to(self.stiffness, (na,) + self.stiffness.shape),
                np.broadcast_to(self.damping, (na,) + self.damping.shape))

    @classmethod
    def fixed(cls, dofs, stiffness, damping, name: str = "support", provenance: dict | None = None):
        """Support from given matrices or scalars.

        Parameters
        ----------
        dofs : str, int or tuple
            One DOF, or an (x, y) pair, by name or index.
        stiffness : float, array_like (2,) or array_like (2, 2)
            Stiffness (N/m): a scalar (isotropic, i.e. the same on each DOF),
            the diagonal, or the full block such as ``support_matrices`` returns.
        damping : float, array_like (2,) or array_like (2, 2)
            Damping (N*s/m), same forms.
        name : str
            Label.
        provenance : dict, optional
            Origin of the numbers (e.g. a table's metadata).
        """
        return cls(dofs, stiffness, damping, name, dict(provenance or {}))


@dataclass(frozen=True)
class ProviderSupport:
    """Support whose coefficients a provider gives at an operating point.

    For one DOF the block is one bump's ``K`` and ``C``.  For an (x, y) pair:
    with ``bump_angles_rad`` given, bumps pushing radially at those angles
    (from the x axis) give ``sum_i K n_i n_i^T``; without, the block is
    ``K I`` (one bump's coefficients on each direction).

    Parameters
    ----------
    dofs : tuple of (str or int)
        One DOF or an (x, y) pair.
    provider : callable
        ``provider(frequency_hz, amplitude_m, static_load_n) -> (K, C)``, per bump.
    static_load_n : float
        Static load of each bump (N), > 0.
    bump_angles_rad : tuple of float, optional
        Angles of the bumps' push directions (rad), only for DOF pairs.
    name : str
        Label.
    """

    dofs: tuple
    provider: Callable
    static_load_n: float
    bump_angles_rad: tuple | None = None
    name: str = "support"

    def __post_init__(self):
        object.__setattr__(self, "dofs", _check_dofs(self.dofs, self.name))
        if not callable(self.provider):
            raise ParameterError(f"support {self.name!r}: provider must be callable "
                                 "(frequency_hz, amplitude_m, static_load_n) -> (K, C)")
        object.__setattr__(self, "static_load_n", _scalar(
            "static_load_n", self.static_load_n, low=0.0, low_open=True, unit="N"))
        if self.bump_angles_rad is not None:
            if len(self.dofs) != 2:
                raise ParameterError(f"support {self.name!r}: bump_angles_rad needs an (x, y) DOF pair, "
                                     f"got dofs {self.dofs}")
            ang = np.atleast_1d(_v.array(f"support {self.name!r} bump_angles_rad",
                                         self.bump_angles_rad, unit="rad", allow_empty=False))
            object.__setattr__(self, "bump_angles_rad", tuple(float(v) for v in ang))

    def _geometry(self):
        if len(self.dofs) == 1:
            return np.ones((1, 1))
        if self.bump_angles_rad is None:
            return np.eye(2)
        n = np.column_stack([np.cos(self.bump_angles_rad), np.sin(self.bump_angles_rad)])
        return n.T @ n

    def blocks(self, frequency_hz, amplitudes_m):
        """Blocks at many amplitudes (m): ``K`` (N/m), ``C`` (N*s/m), each shape (na, d, d)."""
        a = np.atleast_1d(np.asarray(amplitudes_m, dtype=float))
        k, c = call_provider(self.provider, frequency_hz, a, self.static_load_n,
                             context=f"support {self.name!r}")
        g = self._geometry()
        return k[:, None, None] * g, c[:, None, None] * g

    def evaluate(self, frequency_hz: float, amplitude_m: float) -> Support:
        """Fixed :class:`Support` at an operating point.

        Parameters
        ----------
        frequency_hz : float
            Vibration frequency (Hz).
        amplitude_m : float
            Tip amplitude of each bump, half peak-to-peak (m).
        """
        k, c = call_provider(self.provider, frequency_hz, amplitude_m, self.static_load_n,
                             context=f"support {self.name!r}")
        k, c = float(k), float(c)
        g = self._geometry()
        kb, cb = k * g, c * g
        prov = {"kind": "provider", **provider_provenance(self.provider),
                "frequency_hz": float(frequency_hz), "amplitude_m": float(amplitude_m),
                "static_load_n": self.static_load_n, "bump_angles_rad": self.bump_angles_rad,
                "bump_stiffness_n_per_m": k, "bump_damping_n_s_per_m": c}
        return Support(self.dofs, kb, cb, self.name, prov)
