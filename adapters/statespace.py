"""python-control state-space models of rotors on bump-foil supports.

A rotor is described by its mass, damping and stiffness matrices ``M``,
``C``, ``K`` (n x n, symmetric), an optional gyroscopic matrix ``G`` (skew)
multiplied by the rotor speed, and an optional cross-coupled stiffness
(any n x n matrix, e.g. from :func:`cross_coupling`).  Bump-foil supports
add stiffness and damping blocks at chosen degrees of freedom (DOFs)::

    M q'' + (C + Omega G + C_s) q' + (K + K_xy + K_s) q = f

and the first-order form ``x = [q; q']`` is returned as a
:class:`control.StateSpace` with states ``q[<dof>]``, ``dq[<dof>]``, inputs
``f[<dof>]`` and outputs ``q[<dof>]``, so :func:`control.interconnect` can
wire it by name.

Support blocks come from three places:

* fixed matrices (:meth:`Support.fixed`), for instance the 2 x 2 blocks
  returned by ``foilcoeffs.tables.bearing.support_matrices``;
* a *coefficient provider*, any callable
  ``provider(frequency_hz, amplitude_m, static_load_n) -> (K, C)`` giving
  one bump's equivalent stiffness (N/m) and damping (N*s/m), such as a bound
  ``CoefficientTable.lookup`` or :class:`ClosedFormProvider`
  (:class:`ProviderSupport`), evaluated at an operating point;
* a ring of radial bumps (:class:`foilcoeffs.adapters.rotor.BumpRing`).

Models are exported with :func:`save_json` / :func:`save_mat` and read back
with :func:`load_json`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Sequence

import numpy as np

import foilcoeffs
from foilcoeffs import ParameterError

from foilcoeffs import _validate as _v

from ._ss_checks import SYMMETRY_RTOL, _jsonable, _resolve, _scalar, _square, _symmetric
from .supports import ClosedFormProvider, ProviderSupport, Support, call_provider, provider_provenance

__all__ = [
    "Support",
    "ProviderSupport",
    "ClosedFormProvider",
    "call_provider",
    "provider_provenance",
    "SupportedRotor",
    "Assembly",
    "cross_coupling",
    "statespace",
    "save_json",
    "save_mat",
    "load_json",
    "SYMMETRY_RTOL",
]

#: Identifier written into exported JSON files.
JSON_FORMAT = "foilcoeffs.statespace"
JSON_FORMAT_VERSION = 1


# -- rotor + supports ----------------------------------------------------------

@dataclass(frozen=True)
class SupportedRotor:
    """Rotor matrices with supports that may depend on the operating point.

    Parameters
    ----------
    mass : array_like, shape (n, n)
        Mass matrix (kg, kg*m^2 for rotations), symmetric positive definite.
    damping : array_like, shape (n, n)
        Rotor (shaft) damping (N*s/m), symmetric.
    stiffness : array_like, shape (n, n)
        Rotor (shaft) stiffness (N/m), symmetric.
    supports : sequence
        :class:`Support`, :class:`ProviderSupport` or any object with an
        ``evaluate(frequency_hz, amplitude_m) -> Support`` method.
    gyroscopic : array_like, shape (n, n), optional
        Gyroscopic matrix per unit speed (kg*m^2), skew-symmetric.
    speed_rad_s : float
        Rotor speed ``Omega`` multiplying ``gyroscopic`` (rad/s).
    cross_stiffness : array_like, shape (n, n), optional
        Extra stiffness, any structure (N/m), e.g. destabilising cross
        coupling from :func:`cross_coupling`.
    dof_names : sequence of str, optional
        DOF names (default ``"0"``, ``"1"``, ...).
    name : str
        System name given to the :class:`control.StateSpace`.
    """

    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    supports: tuple = ()
    gyroscopic: np.ndarray | None = None
    speed_rad_s: float = 0.0
    cross_stiffness: np.ndarray | None = None
    dof_names: tuple | None = None
    name: str = "rotor"

    def __post_init__(self):
        m = _square("mass", self.mass, "kg")
        n = m.shape[0]
        _symmetric("mass", m, unit="kg")
        try:
            np.linalg.cholesky(m)
        except np.linalg.LinAlgError:
            raise ParameterError(f"mass must be positive definite; its smallest eigenvalue is "
                                 f"{float(np.linalg.eigvalsh(m).min())!r} kg") from None
        c = _square("damping", self.damping, "N*s/m", n)
        k = _square("stiffness", self.stiffness, "N/m", n)
        _symmetric("damping", c, unit="N*s/m")
        _symmetric("stiffness", k, hint="; put non-symmetric cross-coupled stiffness in cross_stiffness", unit="N/m")
        g = None if self.gyroscopic is None else _square("gyroscopic", self.gyroscopic, "kg*m^2", n)
        if g is not None:
            _symmetric("gyroscopic", g, skew=True, unit="N*s/m")
        x = None if self.cross_stiffness is None else _square("cross_stiffness", self.cross_stiffness, "N/m", n)
        speed = _scalar("speed_rad_s", self.speed_rad_s, unit="rad/s")
        names = tuple(str(i) for i in range(n)) if self.dof_names is None else tuple(self.dof_names)
        if len(names) != n or len(set(names)) != n or not all(isinstance(s, str) and s for s in names):
            raise ParameterError(f"dof_names must be {n} distinct non-empty strings (one per row of mass), "
                                 f"got {self.dof_names!r}")
        sup = tuple(self.supports) if isinstance(self.supports, (list, tuple)) else (self.supports,)
        for s in sup:
            if not isinstance(s, Support) and (not callable(getattr(s, "evaluate", None))
                                               or getattr(s, "dofs", None) is None):
                raise ParameterError("supports must be Support, ProviderSupport or BumpRing objects (or have "
                                     f"dofs and evaluate(frequency_hz, amplitude_m)), got {type(s).__name__}")
            _resolve(s.dofs, names, getattr(s, "name", "support"))
        for attr, val in (("mass", m), ("damping", c), ("stiffness", k), ("gyroscopic", g),
                          ("cross_stiffness", x), ("speed_rad_s", speed), ("dof_names", names),
                          ("supports", sup)):
            object.__setattr__(self, attr, val)

    @property
    def n_dofs(self) -> int:
        """Number of DOFs."""
        return self.mass.shape[0]

    def dof_index(self, dof) -> int:
        """Index of a DOF given by name or index."""
        return _resolve((dof,), self.dof_names, "dof")[0]

    def assemble(self, frequency_hz: float | None = None, amplitude_m: float | None = None) -> "Assembly":
        """Evaluate every support at an operating point and add it in.

        Parameters
        ----------
        frequency_hz : float, optional
            Vibration frequency at which provider supports are evaluated (Hz).
            Needed only if some support is not fixed.
        amplitude_m : float, optional
            Tip amplitude of every provider-evaluated bump, half peak-to-peak (m).

        Returns
        -------
        Assembly
        """
        if frequency_hz is not None:
            frequency_hz = _scalar("frequency_hz", frequency_hz, low=0.0, unit="Hz")
        if amplitude_m is not None:
            amplitude_m = _scalar("amplitude_m", amplitude_m, low=0.0, unit="m")
        fixed = []
        for s in self.supports:
            if isinstance(s, Support):
                fixed.append(s)
                continue
            if frequency_hz is None or amplitude_m is None:
                raise ParameterError(f"support {getattr(s, 'name', '?')!r} depends on the operating point: "
                                     "pass frequency_hz (Hz) and amplitude_m (m)")
            fixed.append(s.evaluate(frequency_hz, amplitude_m))
        c_tot, k_tot = self.base_matrices()
        for s in fixed:
            idx = _resolve(s.dofs, self.dof_names, s.name)
            k_tot[np.ix_(idx, idx)] += s.stiffness
            c_tot[np.ix_(idx, idx)] += s.damping
        op = {"frequency_hz": frequency_hz, "amplitude_m": amplitude_m,
              "speed_rad_s": self.speed_rad_s}
        return Assembly(self.mass, c_tot, k_tot, self.dof_names, tuple(fixed), op, self.name)

    @property
    def amplitude_dependent(self) -> bool:
        """True if some support's coefficients depend on the operating point."""
        return any(not isinstance(s, Support) for s in self.supports)

    def base_matrices(self):
        """Damping (N*s/m) and stiffness (N/m) without the supports: ``C + Omega G``, ``K + K_xy``."""
        c = self.damping if self.gyroscopic is None else self.damping + self.speed_rad_s * self.gyroscopic
        k = self.stiffness if self.cross_stiffness is None else self.stiffness + self.cross_stiffness
        return np.array(c), np.array(k)

    def matrices_at(self, frequency_hz: float, amplitudes_m):
        """Total damping and stiffness at one frequency and many amplitudes (vectorised).

        Parameters
        ----------
        frequency_hz : float or array_like, shape (na,)
            Vibration frequency (Hz), one for all amplitudes or one per amplitude.
        amplitudes_m : array_like, shape (na,)
            Support tip amplitudes, half peak-to-peak (m).

        Returns
        -------
        damping : ndarray, shape (na, n, n)
            (N*s/m).
        stiffness : ndarray, shape (na, n, n)
            (N/m).
        """
        a = np.atleast_1d(np.asarray(amplitudes_m, dtype=float))
        c0, k0 = self.base_matrices()
        c = np.repeat(c0[None], a.size, axis=0)
        k = np.repeat(k0[None], a.size, axis=0)
        for s in self.supports:
            idx = _resolve(s.dofs, self.dof_names, getattr(s, "name", "support"))
            if hasattr(s, "blocks"):
                kb, cb = s.blocks(frequency_hz, a)
            else:  # a user template with evaluate() only
                fs = np.broadcast_to(np.asarray(frequency_hz, dtype=float), a.shape)
                ev = [s.evaluate(float(fi), float(ai)) for fi, ai in zip(fs, a)]
                kb = np.stack([e.stiffness for e in ev])
                cb = np.stack([e.damping for e in ev])
            ii, jj = np.ix_(idx, idx)
            k[:, ii, jj] += kb
            c[:, ii, jj] += cb
        return c, k

    def statespace(self, frequency_hz: float | None = None, amplitude_m: float | None = None):
        """:class:`control.StateSpace` at an operating point (see :meth:`assemble`)."""
        return self.assemble(frequency_hz, amplitude_m).statespace()


@dataclass(frozen=True)
class Assembly:
    """Second-order matrices of a supported rotor at one operating point.

    Attributes
    ----------
    mass : ndarray, shape (n, n)
        Mass matrix (kg).
    damping : ndarray, shape (n, n)
        Total damping including ``Omega G`` and supports (N*s/m).
    stiffness : ndarray, shape (n, n)
        Total stiffness including cross coupling and supports (N/m).
    dof_names : tuple of str
        DOF names.
    supports : tuple of Support
        The evaluated supports, with provenance.
    operating_point : dict
        ``frequency_hz`` (Hz), ``amplitude_m`` (m), ``speed_rad_s`` (rad/s).
    name : str
        System name.
    """

    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    dof_names: tuple
    supports: tuple
    operating_point: dict
    name: str = "rotor"

    @property
    def signal_names(self) -> dict:
        """State, input and output names of the state-space form."""
        return {"states": [f"q[{d}]" for d in self.dof_names] + [f"dq[{d}]" for d in self.dof_names],
                "inputs": [f"f[{d}]" for d in self.dof_names],
                "outputs": [f"q[{d}]" for d in self.dof_names]}

    def matrices(self):
        """First-order matrices ``A, B, C, D`` for ``x = [q; q']``, input ``f`` (N), output ``q`` (m)."""
        n = len(self.dof_names)
        minv = np.linalg.solve(self.mass, np.eye(n))
        a = np.block([[np.zeros((n, n)), np.eye(n)],
                      [-minv @ self.stiffness, -minv @ self.damping]])
        b = np.vstack([np.zeros((n, n)), minv])
        c = np.hstack([np.eye(n), np.zeros((n, n))])
        return a, b, c, np.zeros((n, n))

    def statespace(self):
        """The model as a :class:`control.StateSpace` with named signals."""
        import control
        a, b, c, d = self.matrices()
        return control.ss(a, b, c, d, name=self.name, **self.signal_names)

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of ``A`` (1/s), sorted by imaginary part."""
        ev = np.linalg.eigvals(self.matrices()[0])
        return ev[np.argsort(ev.imag)]

    def to_dict(self) -> dict:
        """JSON-serialisable description (matrices, names, operating point, provenance)."""
        a, b, c, d = self.matrices()
        return {"format": JSON_FORMAT, "format_version": JSON_FORMAT_VERSION,
                "foilcoeffs_version": foilcoeffs.__version__, "name": self.name,
                "A": a.tolist(), "B": b.tolist(), "C": c.tolist(), "D": d.tolist(),
                **self.signal_names, "dof_names": list(self.dof_names),
                "second_order": {"M": self.mass.tolist(), "C": self.damping.tolist(),
                                 "K": self.stiffness.tolist()},
                "operating_point": _jsonable(self.operating_point),
                "supports": [{"name": s.name, "dofs": [str(v) for v in s.dofs],
                              "stiffness_n_per_m": s.stiffness.tolist(),
                              "damping_n_s_per_m": s.damping.tolist(),
                              "provenance": _jsonable(s.provenance)} for s in self.supports]}


def statespace(mass, damping, stiffness, supports=(), *, gyroscopic=None, speed_rad_s=0.0,
               cross_stiffness=None, dof_names=None, frequency_hz=None, amplitude_m=None,
               name="rotor"):
    """Build a :class:`control.StateSpace` of a rotor on supports in one call.

    Parameters are those of :class:`SupportedRotor` and
    :meth:`SupportedRotor.assemble`: ``mass`` (kg), ``damping`` (N*s/m),
    ``stiffness`` (N/m), ``gyroscopic`` (kg*m^2), ``speed_rad_s`` (rad/s),
    ``cross_stiffness`` (N/m), ``frequency_hz`` (Hz), ``amplitude_m`` (m).

    Returns
    -------
    control.StateSpace
        States ``q[<dof>]`` (m) and ``dq[<dof>]`` (m/s), inputs ``f[<dof>]``
        (N), outputs ``q[<dof>]`` (m).

    Examples
    --------
    >>> import numpy as np
    >>> sys = statespace(np.eye(1) * 15.0, np.zeros((1, 1)), np.zeros((1, 1)),
    ...                  [Support.fixed(0, 6e6, 0.0)], dof_names=["x"])
    >>> sys.state_labels, sys.input_labels
    (['q[x]', 'dq[x]'], ['f[x]'])
    >>> round(float(abs(sys.poles()[0].imag)), 1)       # sqrt(6e6 / 15) rad/s
    632.5
    """
    rotor = SupportedRotor(mass, damping, stiffness, tuple(supports), gyroscopic, speed_rad_s,
                           cross_stiffness, dof_names, name)
    return rotor.statespace(frequency_hz, amplitude_m)


def cross_coupling(dof_names: Sequence[str], pairs, k_xy: float) -> np.ndarray:
    """Cross-coupled stiffness matrix ``K[x, y] = k_xy``, ``K[y, x] = -k_xy`` at DOF pairs.

    With ``k_xy > 0`` the force ``-K q`` does positive work on forward
    (x towards y) whirl: the destabilising sign of gas-film cross coupling.

    Parameters
    ----------
    dof_names : sequence of str
        All DOF names (defines n).
    pairs : sequence of (x_dof, y_dof)
        DOF pairs by name or index.
    k_xy : float
        Cross-coupled stiffness at each pair (N/m).
    """
    names = tuple(dof_names)
    kxy = _scalar("k_xy", k_xy, unit="N/m")
    out = np.zeros((len(names), len(names)))
    for p in pairs:
        i, j = _resolve(tuple(p), names, "cross_coupling")
        out[i, j] += kxy
        out[j, i] -= kxy
    return out


# -- export / import -----------------------------------------------------------

def save_json(assembly: Assembly, path) -> None:
    """Write a model (A, B, C, D, names, operating point, provenance) to JSON.

    Parameters
    ----------
    assembly : Assembly
        Model at an operating point (see :meth:`SupportedRotor.assemble`).
    path : str or path-like
        Output file.
    """
    _assembly_and_path(assembly, path)
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(assembly.to_dict(), fh, indent=1)


def save_mat(assembly: Assembly, path) -> None:
    """Write a model to a MATLAB .mat file (:func:`scipy.io.savemat`).

    Variables ``A, B, C, D, M, Cd, K`` (SI), cell arrays ``state_names``,
    ``input_names``, ``output_names``, ``dof_names``, a struct
    ``operating_point`` and the full metadata as the JSON string ``metadata_json``.
    In MATLAB: ``s = load(path); sys = ss(s.A, s.B, s.C, s.D, 'StateName', s.state_names)``.

    Parameters
    ----------
    assembly : Assembly
    path : str or path-like
    """
    from scipy.io import savemat
    _assembly_and_path(assembly, path)
    d = assembly.to_dict()
    cell = lambda xs: np.array(list(xs), dtype=object)  # noqa: E731 - MATLAB cell array
    op = {k: (np.nan if v is None else v) for k, v in assembly.operating_point.items()}
    savemat(path, {"A": np.array(d["A"]), "B": np.array(d["B"]), "C": np.array(d["C"]),
                   "D": np.array(d["D"]), "M": assembly.mass, "Cd": assembly.damping,
                   "K": assembly.stiffness, "state_names": cell(d["states"]),
                   "input_names": cell(d["inputs"]), "output_names": cell(d["outputs"]),
                   "dof_names": cell(d["dof_names"]), "operating_point": op,
                   "metadata_json": json.dumps({k: v for k, v in d.items()
                                                if k not in ("A", "B", "C", "D", "second_order")})})


def load_json(path):
    """Read a model written by :func:`save_json`.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    sys : control.StateSpace
        Rebuilt with the stored signal names.
    metadata : dict
        Everything else in the file (operating point, supports, provenance).

    Raises
    ------
    ParameterError
        If the file is not a foilcoeffs state-space export or is inconsistent.
    """
    import control
    _v.path("path", path, what="a JSON file path (str or os.PathLike)")
    with open(path, encoding="utf-8") as fh:
        try:
            d = json.load(fh)
        except json.JSONDecodeError as exc:
            raise ParameterError(f"{path}: not valid JSON ({exc})") from exc
    if not isinstance(d, dict) or d.get("format") != JSON_FORMAT:
        raise ParameterError(f"{path}: not a {JSON_FORMAT} file (format key is "
                             f"{d.get('format') if isinstance(d, dict) else None!r})")
    missing = [k for k in ("A", "B", "C", "D", "states", "inputs", "outputs") if k not in d]
    if missing:
        raise ParameterError(f"{path}: missing keys {missing}")
    a, b, c, dd = (np.array(d[k], dtype=float) for k in ("A", "B", "C", "D"))
    ns, ni, no = len(d["states"]), len(d["inputs"]), len(d["outputs"])
    for key, arr, shape in (("A", a, (ns, ns)), ("B", b, (ns, ni)), ("C", c, (no, ns)), ("D", dd, (no, ni))):
        if arr.shape != shape:
            raise ParameterError(f"{path}: {key} has shape {arr.shape}, expected {shape} from the signal names")
    sys = control.ss(a, b, c, dd, name=d.get("name"), states=d["states"], inputs=d["inputs"],
                     outputs=d["outputs"])
    meta = {k: v for k, v in d.items() if k not in ("A", "B", "C", "D")}
    return sys, meta


def _assembly_and_path(assembly, path):
    _v.instance("assembly", assembly, Assembly, "a foilcoeffs.adapters.statespace.Assembly "
                "(from SupportedRotor.assemble)")
    _v.path("path", path, what="a file path (str or os.PathLike)")
