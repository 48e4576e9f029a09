"""Command line: ``foilcoeffs build | plot | bench | point | fit | bearing``.

``foilcoeffs build --preset swanson2006 --method both --out tables`` is the
main job: it builds the nominal K/C tables by both paths and writes them as
CSV and JSON, with a checkpoint directory so an interrupted build resumes.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

from .._version import __version__
from ..errors import FoilcoeffsError
from ..model.forcelaw import BumpModel

PRESETS = {"swanson2006": BumpModel.swanson2006}
#: Default output directory of ``foilcoeffs plot``, relative to the working directory (not
#: docs/figures, so a run inside a source tree does not replace the shipped figures).
DEFAULT_FIGURES = "foilcoeffs-figures"


def _model(args) -> BumpModel:
    base = PRESETS[args.preset]()
    return BumpModel(args.k1 if args.k1 is not None else base.k1,
                     args.k2 if args.k2 is not None else base.k2,
                     args.gamma_mu if args.gamma_mu is not None else base.gamma_mu)


def _add_model_args(p):
    p.add_argument("--preset", choices=sorted(PRESETS), default="swanson2006",
                   help="bump parameter preset (default: swanson2006: k1 = 6 MN/m, k2 = 1 MN/m, "
                        "gamma_mu = 0.22)")
    p.add_argument("--k1", type=float, help="override k1 (N/m)")
    p.add_argument("--k2", type=float, help="override k2 (N/m)")
    p.add_argument("--gamma-mu", type=float, help="override gamma_mu (-)")


def cmd_build(args) -> int:
    from ..tables.build import build_table, cross_check
    from ..tables.grid import TableGrid, check_grid_size, parse_axis

    model = _model(args)
    g = TableGrid.default()
    f = parse_axis("frequency_hz", args.frequency_hz) if args.frequency_hz else g.frequency_hz
    a = parse_axis("amplitude_m", args.amplitude_m) if args.amplitude_m else g.amplitude_m
    s = parse_axis("static_load_n", args.static_load_n) if args.static_load_n else g.static_load_n
    check_grid_size(f, a, s)
    formats = [f.strip() for f in args.formats.split(",") if f.strip()]
    bad = [f for f in formats if f not in ("csv", "json")]
    if bad or not formats:
        print(f"error: --formats takes a comma list of csv, json; got {args.formats!r}",
              file=sys.stderr)
        return 2
    if not args.quiet and not (hasattr(sys.stderr, "isatty") and sys.stderr.isatty()):
        # Not a terminal (a pipe or a log file): progress comes as periodic log lines.
        import logging
        log = logging.getLogger("foilcoeffs.build")
        if not log.handlers:
            handler = logging.StreamHandler(sys.stderr)
            handler.setFormatter(logging.Formatter("%(asctime)s %(message)s", "%H:%M:%S"))
            log.addHandler(handler)
            log.setLevel(logging.INFO)
    methods = ["mhb", "eq10"] if args.method == "both" else [args.method]
    if args.method == "eq10" and args.mass != 0.0:
        print(f"error: --mass = {args.mass!r} kg is not allowed with --method eq10; the Eq. 10 "
              "path is massless (use --method mhb or both, or drop --mass)", file=sys.stderr)
        return 2
    _out_dir(args.out)
    executor = None
    if args.scheduler:
        try:
            from dask.distributed import Client
        except ImportError:
            print("error: --scheduler needs the dask extra: pip install 'foilcoeffs[dask]'",
                  file=sys.stderr)
            return 2
        try:
            executor = Client(args.scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            # distributed raises ValueError for an unknown address scheme (e.g. zzz://x)
            print(f"error: cannot reach the Dask scheduler at --scheduler {args.scheduler!r}: {exc}",
                  file=sys.stderr)
            return 2
    tables = {}
    try:
        for method in methods:
            ck = None if args.no_checkpoint else os.path.join(args.out, f".checkpoint-{_stem(args, method)}")
            resumed = len([f for f in os.listdir(ck) if f.startswith("chunk_")]) \
                if ck and os.path.isdir(ck) else 0
            if resumed:
                print(f"{method}: resuming, {resumed} finished chunks found in {ck}")
            t0 = time.perf_counter()
            table = build_table(model, f, a, s, method=method,
                                mass=args.mass if method == "mhb" else 0.0,
                                harmonics=args.harmonics, samples=args.samples, jobs=args.jobs,
                                executor=executor, progress=not args.quiet, checkpoint=ck,
                                chunk_loads=args.chunk_loads)
            dt = time.perf_counter() - t0
            stem = os.path.join(args.out, _stem(args, method))
            for fmt in formats:
                getattr(table, f"to_{fmt}")(f"{stem}.{fmt}")
            tables[method] = table
            bad = int((~table.converged).sum())
            files = f"{stem}.{formats[0]}" if len(formats) == 1 else f"{stem}.{{{','.join(formats)}}}"
            print(f"{method}: {table.stiffness.size} cells in {dt:.2f} s -> {files}; "
                  f"stuck {int(table.stuck.sum())}, lift-off {int(table.lift_off.sum())}, "
                  f"not converged {bad}")
            if ck and os.path.isdir(ck) and not args.keep_checkpoint:
                _remove_tree(ck)
    finally:
        if executor is not None:
            executor.close()
    if len(tables) == 2 and args.mass == 0.0:
        cc = cross_check(tables["mhb"], tables["eq10"])
        print("cross-check MHB vs Eq. 10 (massless, friction active, no lift-off): "
              + json.dumps(cc))
    return 0


def _stem(args, method) -> str:
    """File stem naming what was built: preset (or "custom"), method, mass."""
    custom = any(v is not None for v in (args.k1, args.k2, args.gamma_mu))
    stem = f"{args.preset}{'-custom' if custom else ''}_{method}"
    if method == "mhb" and args.mass:
        stem += f"_mass{args.mass:g}kg"
    return stem


def _out_dir(path):
    """Create the output directory; refuse '' and an existing file with a clear message."""
    from .. import _validate as _v
    _v.path("--out", path, what="a directory path (not empty)")
    if os.path.exists(path) and not os.path.isdir(path):
        _v.fail("--out", repr(path), "a directory (or a path that does not exist yet); that "
                "path is an existing file")
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as exc:              # a file on the way, a read-only or missing mount, ...
        _v.fail("--out", repr(path), f"a directory that can be created ({exc.strerror or exc})")
    if not os.access(path, os.W_OK | os.X_OK):
        _v.fail("--out", repr(path), "a directory you can write to (this one is not writable)")


def _remove_tree(path):
    for name in os.listdir(path):
        os.unlink(os.path.join(path, name))
    os.rmdir(path)


def cmd_plot(args) -> int:
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        print("error: plotting needs matplotlib: pip install matplotlib (or, from a source "
              "checkout, pip install '.[plot]')", file=sys.stderr)
        return 2
    from .plotting import plot_all
    _out_dir(args.out)
    table = None
    if args.table:
        from ..tables.table import read_table
        table = read_table(args.table)
    paths = plot_all(args.out, table)
    # Figures contributed by installed plug-ins (e.g. foilcoeffs.adapters), found
    # through the "foilcoeffs.figures" entry-point group.
    from importlib.metadata import entry_points
    for ep in entry_points(group="foilcoeffs.figures"):
        try:
            paths += list(ep.load()(args.out))
        except ImportError as exc:
            print(f"skipped figures of {ep.name}: {exc}", file=sys.stderr)
    for p in paths:
        print(p)
    return 0


def cmd_bench(args) -> int:
    from .bench import format_rows, run_bench
    if args.json is not None:
        # Fail now, not after the benchmark, if the file cannot be written; but do not
        # truncate an existing file before there is something to replace it with.
        from .. import _validate as _v
        _v.path("--json", args.json, what="a file path (not empty)")
        folder = os.path.dirname(os.path.abspath(args.json))
        if os.path.isdir(args.json):
            _v.fail("--json", repr(args.json), "a file path; that path is an existing directory")
        if not os.path.isdir(folder):
            _v.fail("--json", repr(args.json), f"a path in an existing directory ({folder} is not one)")
        target = args.json if os.path.exists(args.json) else folder
        if not os.access(target, os.W_OK):
            _v.fail("--json", repr(args.json), f"a file you can write ({target} is not writable)")
    rows = run_bench(quick=args.quick)
    print(format_rows(rows))
    if args.json:
        from ..tables.storage import atomic_write
        atomic_write(args.json, json.dumps(rows, indent=1, default=float).encode())
    return 0


def cmd_point(args) -> int:
    from ..model.closedform import energy_coefficients
    from ..solvers.harmonic import solve_amplitude_batch
    from .. import _validate as _v
    from ..errors import LiftOffError
    model = _model(args)
    f = _v.scalar("--frequency-hz", args.frequency_hz, low=0.0, low_open=True, unit="Hz")
    a = _v.scalar("--amplitude-m", args.amplitude_m, low=0.0, low_open=True, unit="m")
    f0 = _v.scalar("--static-load-n", args.static_load_n, low=0.0, low_open=True, unit="N")
    _v.scalar("--mass", args.mass, low=0.0, unit="kg")   # before any output, not after the Eq. 10 line
    w = 2 * np.pi * f
    try:
        k, c = energy_coefficients(model, f0, a, w)
        print(f"Eq. 10 path: K = {float(k):.6g} N/m, C = {float(c):.6g} N*s/m")
    except LiftOffError:
        a_lift = f0 / model.loading_stiffness
        print(f"Eq. 10 path: no coefficients: amplitude {a!r} m lifts the tip off the bump at "
              f"static load {f0!r} N (lift-off from {a_lift:.4g} m = F0 / k_L); use "
              f"--amplitude-m below {a_lift:.4g} or --static-load-n above "
              f"{a * model.loading_stiffness:.4g}")
    sol = solve_amplitude_batch(model, args.mass, f0, a, w)
    km, cm = sol.equivalent_coefficients()
    state = ("INVALID: the tip lifts off" if sol.lift_off[0] else
             "INVALID: not converged" if not sol.converged[0] else
             "stuck (K = k1, C = 0 exactly)" if sol.stuck[0] else "friction active")
    print(f"MHB path:    K = {float(km[0]):.6g} N/m, C = {float(cm[0]):.6g} N*s/m; {state} "
          f"(residual {float(sol.residual[0]):.2g}, {int(sol.harmonics_used[0])} harmonics, "
          f"truncation estimate {float(sol.truncation_error[0]):.2g})")
    return 0


def _harmonics_arg(text: str):
    if text == "auto":
        return text
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer or 'auto', got {text!r}") from None


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="foilcoeffs", description="Equivalent stiffness and damping "
                                "of bump-foil structures (Swanson 2006 simple bump model).")
    p.add_argument("--version", action="version", version=f"foilcoeffs {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    b = sub.add_parser("build", help="build K/C tables over frequency x amplitude x static load")
    _add_model_args(b)
    b.add_argument("--method", choices=["mhb", "eq10", "both"], default="both",
                   help="mhb: harmonic balance (harmonic force); eq10: closed form, Swanson 2006 "
                        "Eq. 10 corrected (harmonic displacement); both: the two, and their "
                        "cross-check (default: both)")
    b.add_argument("--out", default="tables", help="output directory (default: tables)")
    b.add_argument("--frequency-hz", help="frequency axis (Hz): START:STOP:N (geometric), "
                                          "lin:START:STOP:N or a,b,c (default: 5:2000:40)")
    b.add_argument("--amplitude-m", help="amplitude axis, half peak-to-peak tip displacement (m), "
                                         "same forms (default: 1e-7:2e-4:30)")
    b.add_argument("--static-load-n", help="static-load axis, mean bump force (N), same forms "
                                           "(default: 10:500:15)")
    b.add_argument("--mass", type=float, default=0.0,
                   help="participating mass moving with the bump tip, kg; MHB only "
                        "(default: 0.0, massless)")
    b.add_argument("--harmonics", type=_harmonics_arg, default="auto",
                   help="harmonics kept by the harmonic balance, MHB only: an integer, or auto "
                        "(raised per cell until the n -> 2n change of K and C*omega is <= 0.1 %%, "
                        "up to 32) (default: auto)")
    b.add_argument("--samples", type=int, default=256,
                   help="time samples per period of the AFT, >= 2 harmonics + 2 and <= 2**20, MHB only; "
                        "with auto these are the samples at the starting 4 harmonics, scaled "
                        "with the harmonics (default: 256)")
    b.add_argument("--jobs", type=int, default=1,
                   help="worker processes on this machine (default: 1)")
    b.add_argument("--scheduler", help="address of a running dask.distributed scheduler, e.g. "
                                       "tcp://host:8786 (default: none, run locally)")
    b.add_argument("--chunk-loads", type=int, default=None,
                   help="static loads per chunk (default: automatic, from the grid only)")
    b.add_argument("--formats", default="csv,json",
                   help="comma list of csv, json (default: csv,json)")
    b.epilog = ("Output files are OUT/<preset>_<method>.{csv,json} (\"-custom\" after the preset "
                "when --k1/--k2/--gamma-mu override it, \"_mass<M>kg\" for an MHB build with a "
                "mass). Negative-looking values need '=': --frequency-hz=-1:... (and are "
                "rejected).")
    b.add_argument("--no-checkpoint", action="store_true", help="do not keep finished chunks")
    b.add_argument("--keep-checkpoint", action="store_true",
                   help="keep the checkpoint directory after a successful build")
    b.add_argument("--quiet", action="store_true",
                   help="no progress (a bar on a terminal, a log line every 10 %% otherwise)")
    b.set_defaults(func=cmd_build)

    pl = sub.add_parser("plot", help="write PNG figures")
    pl.add_argument("--out", default=DEFAULT_FIGURES,
                    help=f"directory for the PNG files, created if needed; existing figures of "
                         f"the same name are replaced (default: ./{DEFAULT_FIGURES})")
    pl.add_argument("--table", help="table file for the coefficient maps (default: build a small one)")
    pl.set_defaults(func=cmd_plot)

    be = sub.add_parser("bench", help="benchmarks beside same-process baselines")
    be.add_argument("--quick", action="store_true",
                    help="smoke run: one repeat and smaller baselines, about a minute; its "
                         "timings are not compared with the targets")
    be.add_argument("--json", help="also write the rows to this JSON file")
    be.set_defaults(func=cmd_bench)

    pt = sub.add_parser("point", help="K and C at one operating point, by both paths")
    _add_model_args(pt)
    pt.add_argument("--frequency-hz", type=float, required=True,
                    help="excitation frequency (Hz), > 0")
    pt.add_argument("--amplitude-m", type=float, required=True,
                    help="tip displacement amplitude, half peak-to-peak (m), > 0")
    pt.add_argument("--static-load-n", type=float, required=True,
                    help="static load, the mean bump force (N), > 0")
    pt.add_argument("--mass", type=float, default=0.0,
                    help="participating mass moving with the tip, for the MHB path (kg, "
                         "default: 0.0)")
    pt.set_defaults(func=cmd_point)

    from .cli_hardware import add_subcommands as _add_hardware   # fit, bearing (issue 13)
    _add_hardware(sub, _add_model_args, _model)
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except FoilcoeffsError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("\ninterrupted; finished chunks are kept in the checkpoint directory, "
              "rerun the same command to resume", file=sys.stderr)
        return 130


if __name__ == "__main__":   # pragma: no cover
    sys.exit(main())
