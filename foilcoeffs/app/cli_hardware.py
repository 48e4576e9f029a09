"""Command-line subcommands ``foilcoeffs fit`` and ``foilcoeffs bearing`` (issue 13).

Kept out of :mod:`foilcoeffs.app.cli` so that module only registers them
(:func:`add_subcommands`).

``foilcoeffs fit LOOP.csv``: a quasi-static loop with a displacement and a
force column whose names carry their units (``displacement_m``,
``displacement_mm``, ``displacement_um``; ``force_n``, ``force_kn``), or
dynamic data (``amplitude_m``/``_um``, ``stiffness_n_per_m``, and
``damping_n_s_per_m`` or ``loss_factor``) with ``--static-load-n`` and
``--frequency-hz``.  Prints the parameters with standard errors; ``--figure``
writes data, fit and residual.

``foilcoeffs bearing --load-n FX,FY``: a ring of bumps; prints the
per-bump static loads and the bearing's 2x2 K and C at an amplitude and
frequency (closed forms, or ``--table``).
"""

from __future__ import annotations

import csv
import sys

import numpy as np

from ..errors import ParameterError

__all__ = ["add_subcommands", "read_columns"]

#: Recognised unit suffixes -> factor to SI.
_UNITS = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "n": 1.0, "kn": 1e3, "n_per_m": 1.0,
          "n_s_per_m": 1.0, "": 1.0}
_QUANTITIES = {"displacement": ("m", "mm", "um"), "force": ("n", "kn"), "amplitude": ("m", "mm", "um"),
               "stiffness": ("n_per_m",), "damping": ("n_s_per_m",), "loss_factor": ("",)}


def read_columns(path) -> dict:
    """Read a CSV with a header row; return ``{quantity: SI ndarray}`` for recognised columns.

    Raises
    ------
    ParameterError
        A non-numeric cell (names the row and column), a column with an
        unknown unit suffix, or a row of the wrong length.
    """
    try:
        with open(path, newline="") as fh:
            rows = [r for r in csv.reader(fh) if r and not r[0].lstrip().startswith("#")]
    except UnicodeDecodeError as exc:
        raise ParameterError(f"{path}: not a text CSV file (byte {exc.start} is not UTF-8 text); "
                             "expected a header row such as displacement_m,force_n and rows of "
                             "numbers") from None
    except csv.Error as exc:
        raise ParameterError(f"{path}: not a readable CSV file ({exc})") from None
    if len(rows) < 2:
        raise ParameterError(f"{path}: needs a header row and data rows")
    header = [h.strip().lower() for h in rows[0]]
    out, seen = {}, {}
    for j, name in enumerate(header):
        for q, units in _QUANTITIES.items():
            for u in units:
                if name == (f"{q}_{u}" if u else q):
                    col = []
                    for i, r in enumerate(rows[1:], start=2):
                        if len(r) != len(header):
                            raise ParameterError(f"{path}: line {i} has {len(r)} fields, the header {len(header)}")
                        try:
                            v = float(r[j])
                        except ValueError:
                            raise ParameterError(f"{path}: line {i}, column {name!r}: {r[j]!r} is not a number") from None
                        if not np.isfinite(v):
                            raise ParameterError(f"{path}: line {i}, column {name!r}: {r[j].strip()!r} is not "
                                                 "allowed; expected a finite number (drop or fill the sample)")
                        col.append(v)
                    if q in out:
                        raise ParameterError(
                            f"{path}: two columns give the {q} ({seen[q]!r} and {name!r}); "
                            "expected one column per quantity")
                    seen[q] = name
                    out[q] = np.array(col) * _UNITS[u]
    if not out:
        raise ParameterError(f"{path}: no recognised column in {header}; name columns with their units, "
                             "e.g. displacement_m,force_n")
    return out


def cmd_fit(args) -> int:
    from ..model.fit import fit_bump_model
    from ..model.fit_dynamic import fit_bump_dynamic
    if args.figure:
        _check_figure(args.figure, args.csv)
    cols = read_columns(args.csv)
    if "displacement" in cols and "force" in cols:
        given = [f"{o} = {v!r} {u}" for o, v, u in (("--static-load-n", args.static_load_n, "N"),
                                                    ("--frequency-hz", args.frequency_hz, "Hz"))
                 if v is not None]
        if given:       # refused rather than ignored, like --mass with --method eq10
            raise ParameterError(f"{' and '.join(given)} is not allowed with a loop ({args.csv} has "
                                 "displacement and force columns); expected --static-load-n and "
                                 "--frequency-hz only with dynamic K/C data")
        fit = fit_bump_model(cols["displacement"], cols["force"], offset=not args.no_offset)
        print(f"loop fit of {args.csv}: {cols['force'].size} samples")
    elif {"amplitude", "stiffness"} <= set(cols):
        if args.figure or args.no_offset:
            raise ParameterError(f"{'--figure' if args.figure else '--no-offset'} is not allowed "
                                 f"with dynamic K/C data ({args.csv}); expected it only with a loop "
                                 "(displacement and force columns)")
        if args.static_load_n is None or args.frequency_hz is None:
            raise ParameterError("dynamic data need --static-load-n (N) and --frequency-hz (Hz)")
        fit = fit_bump_dynamic(cols["amplitude"], cols["stiffness"], cols.get("damping"),
                               loss_factor=cols.get("loss_factor"), static_load_n=args.static_load_n,
                               frequency_hz=args.frequency_hz)
        print(f"dynamic fit of {args.csv}: {cols['amplitude'].size} amplitudes")
    else:
        raise ParameterError(f"{args.csv}: found columns {sorted(cols)}; a loop needs displacement_* and "
                             "force_*, dynamic data amplitude_*, stiffness_n_per_m and damping_n_s_per_m "
                             "or loss_factor")
    print(fit.summary())
    if args.figure:
        if fit.kind != "loop":
            print("--figure: only loop fits have a figure", file=sys.stderr)
        else:
            from .hardware_figures import plot_fit
            print(f"figure: {plot_fit(args.figure, cols['displacement'], cols['force'], fit)}")
    return 0 if fit.identified else 3


def _check_figure(figure, data):
    """Refuse a --figure path before the fit: wrong suffix, the input file, a missing folder."""
    import os

    from .. import _validate as _v
    fig = _v.path("--figure", figure, what="a PNG file path (not empty)")
    if not fig.lower().endswith(".png"):
        _v.fail("--figure", repr(fig), "a file name ending in .png")
    if os.path.exists(fig) and os.path.exists(data) and os.path.samefile(fig, data):
        _v.fail("--figure", repr(fig), "a file other than the data file it would overwrite")
    folder = os.path.dirname(os.path.abspath(fig))
    if not os.path.isdir(folder):
        _v.fail("--figure", repr(fig), f"a path in an existing directory ({folder} does not exist)")
    if os.path.isdir(fig):
        _v.fail("--figure", repr(fig), "a file path (this is a directory)")


def _pair(name, text):
    try:
        v = [float(t) for t in text.split(",")]
    except ValueError:
        v = []
    if len(v) != 2:
        raise ParameterError(f"{name} takes two comma-separated numbers FX,FY, got {text!r}")
    return np.array(v)


def cmd_bearing(args) -> int:
    from ..tables.structure import BearingStructure, solve_static
    from ..tables.structure_dynamic import structure_coefficients
    model = args.model_factory(args)
    load = _pair("--load-n", args.load_n)
    kw = {"preload_m": args.preload_m} if args.preload_m is not None else {"clearance_m": args.clearance_m}
    s = BearingStructure.ring(args.bumps, model, radius_m=args.radius_m, axial_length_m=args.length_m,
                              start_angle_rad=np.radians(args.start_angle_deg), **kw)
    st = solve_static(s, load, load_steps=args.load_steps)
    table = None
    if args.table:
        from ..tables.table import read_table
        table = read_table(args.table)
    sc = structure_coefficients(s, st, args.amplitude_m, args.frequency_hz, table=table,
                                on_lift_off="drop" if args.drop_lifted else "raise")
    print(f"load ({load[0]:g}, {load[1]:g}) N on {s.n_bumps} bumps: journal displacement "
          f"({st.displacement_m[0]:.6g}, {st.displacement_m[1]:.6g}) m; {int(st.in_contact.sum())} in contact; "
          f"force balance {st.relative_residual:.1e} relative")
    print(f"{'bump':>4} {'angle_deg':>9} {'deflection_m':>13} {'load_n':>10} {'K_n_per_m':>11} "
          f"{'C_n_s_per_m':>11} {'K_per_area_n_per_m3':>19} {'loss_factor':>11}")
    for i in range(s.n_bumps):
        print(f"{i:>4} {np.degrees(s.angle_rad[i]):9.2f} {st.deflection_m[i]:13.4e} {st.bump_load_n[i]:10.4f} "
              f"{sc.bump_stiffness[0, i]:11.4e} {sc.bump_damping[0, i]:11.4e} "
              f"{sc.stiffness_per_area[0, i]:19.4e} {sc.loss_factor[0, i]:11.4f}"
              + ("  (dropped: lifts off dynamically)" if sc.dropped[i] else ""))
    k, c = sc.stiffness[0], sc.damping[0]
    print(f"K (N/m)     = [[{k[0, 0]:.6g}, {k[0, 1]:.6g}], [{k[1, 0]:.6g}, {k[1, 1]:.6g}]]")
    print(f"C (N*s/m)   = [[{c[0, 0]:.6g}, {c[0, 1]:.6g}], [{c[1, 0]:.6g}, {c[1, 1]:.6g}]]")
    print(f"at amplitude {args.amplitude_m:g} m, {args.frequency_hz:g} Hz ({sc.source})")
    return 0


def add_subcommands(sub, add_model_args, model_from_args) -> None:
    """Register ``fit`` and ``bearing`` on an argparse sub-parser collection.

    ``add_model_args(parser)`` adds the bump-model options and
    ``model_from_args(args)`` turns them into a BumpModel (both from
    :mod:`foilcoeffs.app.cli`, passed in so this module does not import it).
    """
    f = sub.add_parser("fit", help="fit k1, k2, gamma_mu to a measured loop or to K/C against amplitude")
    f.add_argument("csv", help="CSV with unit-named columns, e.g. displacement_m,force_n")
    f.add_argument("--no-offset", action="store_true", help="do not fit a displacement offset")
    f.add_argument("--figure", help="write data, fit and residual to this PNG")
    f.add_argument("--static-load-n", type=float, help="dynamic data: static bump load (N)")
    f.add_argument("--frequency-hz", type=float, help="dynamic data: test frequency (Hz)")
    f.epilog = "Exit status 3 when the fit runs but a parameter is not identified (see the message)."
    f.set_defaults(func=cmd_fit)

    b = sub.add_parser("bearing", help="per-bump static loads and bearing K/C for a journal load")
    add_model_args(b)
    b.add_argument("--load-n", required=True, help="journal load on the bearing FX,FY (N), e.g. 0,-432")
    b.add_argument("--bumps", type=int, default=30, help="bumps on a ring all round (default 30)")
    b.add_argument("--radius-m", type=float, default=0.025)
    b.add_argument("--length-m", type=float, default=0.04, help="axial length (m)")
    b.add_argument("--clearance-m", type=float, default=0.0, help="radial clearance to the bumps (m)")
    b.add_argument("--preload-m", type=float, help="assembly preload instead of a clearance (m)")
    b.add_argument("--start-angle-deg", type=float, default=6.0, help="angle of bump 0 (deg)")
    b.add_argument("--amplitude-m", type=float, default=1e-6, help="radial amplitude at each bump (m)")
    b.add_argument("--frequency-hz", type=float, default=100.0)
    b.add_argument("--load-steps", type=int, default=8)
    b.add_argument("--table", help="take bump K/C from this table file instead of the closed forms")
    b.add_argument("--drop-lifted", action="store_true",
                   help="leave out bumps whose amplitude lifts them off (flagged) instead of failing")
    b.set_defaults(func=cmd_bearing, model_factory=model_from_args)
