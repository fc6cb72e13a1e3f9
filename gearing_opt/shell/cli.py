"""The command line ``gearing-opt``: solve | batch | check | init | derivatives | calibrate | flutter | cache.

Exit status: 0 everything worked; 1 some problem (or input file) failed, each named on stderr with
its one-line reason; 2 usage error (bad option, no such path, an unusable ``--out``). No traceback
reaches the user for a bad file, a bad value or an operating-system error (disk full, file-size
limit, read-only folder, a closed pipe); ``--debug`` shows one. Everything printed passes through
:func:`gearing_opt.shell.terminal.printable` (control characters escaped, long values shortened). The
command line holds no physics: it parses arguments, calls the package and prints. Heavy modules
(cvxpy, matplotlib, dask) are imported only by the subcommands that need them, so ``check`` and
``--help`` start fast.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import traceback
from pathlib import Path
from typing import Any, NoReturn, Sequence

from .terminal import printable

__all__ = ["main", "build_parser"]

PROG = "gearing-opt"


class _Parser(argparse.ArgumentParser):
    """argparse with usage errors as one line plus a pointer to ``--help`` (exit status 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def _typed(convert: Any, ok: Any, expect: str, bounds: str = "") -> Any:
    """An argparse type: ``convert(text)`` where ``ok`` accepts it, else "must be <expect>, got 'text'" (out of
    range: "must be <bounds>, got text" where ``bounds`` is given)."""
    def parse(text: str) -> Any:
        try:
            v = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {expect}, got {text!r}") from None
        if not ok(v):
            raise argparse.ArgumentTypeError(f"must be {bounds}, got {text}" if bounds else
                                             f"must be {expect}, got {text!r}")
        return v
    return parse


_positive_int = _typed(int, lambda v: v >= 1, "a positive integer")
_fraction = _typed(float, lambda v: 0.0 < v < 0.5, "a number in (0, 0.5)", "in (0, 0.5)")
_jobs = _typed(lambda text: text if text == "auto" else int(text), lambda v: v == "auto" or v >= 1,
               "a positive integer or 'auto'")


#: the calibration CSV columns (gearing_opt.aero.calibrate: DERIVATIVE_COLUMNS, STIFFNESS_COLUMNS,
#: HINGE_MOMENT_COLUMNS; a test keeps them equal), here so that --help needs no pandas
_CALIBRATE_EPILOG = (
    "Derivative sweeps: columns alpha_deg, beta_deg, gamma_deg (angles [deg], alpha from the zero-lift line), "
    "cl, cm (quarter-chord moment, nose up positive), optional sweep (alpha | beta | gamma: the series of the "
    "row). Servo stiffness: dynamic_pressure_Pa, alpha_deg, beta_cmd_deg, beta_deg, gamma_cmd_deg, gamma_deg "
    "(commanded and measured deflections [deg]), optional te_hinge_moment_Nm, le_hinge_moment_Nm (measured "
    "hinge moments [N m]; without them give --problem). One row per measured point; details in "
    "gearing_opt.aero.calibrate.")


_FILE_EPILOG = ("Each FILE is one problem file; a FILE that does not exist (or is a folder) counts as a failed "
                "problem, named on stderr, and the other files still go on. Exit status 0 when every file is "
                "ok; 1 when some file failed; 2 on a usage error (bad option). To search folders for "
                "*.toml files use 'gearing-opt batch'.")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``gearing-opt`` (all subcommands)."""
    from .. import __version__

    def flags(default: Any) -> _Parser:
        parent = _Parser(add_help=False)
        parent.add_argument("--debug", action="store_true", default=default,
                            help="show the traceback of every failure")
        parent.add_argument("-q", "--quiet", action="store_true", default=default,
                            help="no progress bar, fewer messages")
        return parent

    # the flags work before or after the subcommand; the subcommand's copy must not reset them
    common = flags(argparse.SUPPRESS)
    p = _Parser(prog=PROG, description="Leading-/trailing-edge gearing schedules that suppress control reversal.",
                parents=[flags(False)])
    p.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    s = sub.add_parser("solve", parents=[common], help="solve problem files, write DIR/<name>/",
                       description="Solve each problem file and write DIR/<name>/ (tables, summary, report, figures).",
                       epilog=_FILE_EPILOG)
    s.add_argument("files", nargs="+", metavar="FILE", help="problem files (TOML)")
    s.add_argument("--out", "-o", required=True, metavar="DIR", help="results folder")
    s.add_argument("--no-figures", action="store_true", help="tables and report only")

    b = sub.add_parser("batch", parents=[common], help="solve every *.toml under the paths",
                       description="Solve every *.toml under the paths (recursively), skip results that are up "
                                   "to date, write DIR/index.md and DIR/index.csv.",
                       epilog="Each PATH is a folder to search or a problem file. A PATH that does not exist "
                              "(or no *.toml found at all) is a usage error: nothing is run, exit status 2. "
                              "Exit status 0 when every problem is solved or up to date; 1 when some problem "
                              "failed (each named on stderr with its reason; the others are still solved and "
                              "written).")
    b.add_argument("paths", nargs="+", metavar="PATH", help="problem files or folders")
    b.add_argument("--out", "-o", required=True, metavar="DIR", help="results folder")
    b.add_argument("--jobs", "-j", type=_jobs, default="auto", metavar="N",
                   help="local worker processes, or 'auto' (default): one per 8 problems to run, at most one "
                        "per usable CPU, so a small batch runs in this process (a pool costs more than it saves)")
    b.add_argument("--scheduler", metavar="ADDRESS", help="run on an existing Dask cluster (tcp://host:8786)")
    b.add_argument("--no-figures", action="store_true", help="tables and report only")
    b.add_argument("--force", action="store_true", help="recompute results that are up to date")
    b.add_argument("--timings", metavar="FILE.json", help=argparse.SUPPRESS)  # per-problem timings (benchmarks)

    c = sub.add_parser("check", parents=[common], help="validate problem files only",
                       description="Validate problem files; print one line per file.", epilog=_FILE_EPILOG)
    c.add_argument("files", nargs="+", metavar="FILE")

    from ..options import AERO_HINGE_SOURCES, AERO_METHODS, DEFLECTION_MODELS, INIT_KINDS, TRAILING_EDGES

    i = sub.add_parser("init", parents=[common], help="write a commented starting problem file",
                       description="Write a commented starting problem file of one kind: section (te/le "
                                   "shorthand), surfaces ([[surface]] on a section) or wing. Every key has a "
                                   "comment with its unit and the allowed range. An existing file is never "
                                   "overwritten (exit status 2).")
    i.add_argument("kind", choices=INIT_KINDS, help="the kind of problem file")
    i.add_argument("path", nargs="?", default=None, metavar="PATH", help="the file to write (default my-KIND.toml)")

    d = sub.add_parser("derivatives", parents=[common], help="print a section's aerodynamic derivatives",
                       description="Compute the derivative set of a NACA 4-digit section with LE and TE surfaces.")
    d.add_argument("--airfoil", default="naca0012", help="NACA 4-digit code (default naca0012)")
    d.add_argument("--le", type=_fraction, default=0.15, metavar="F", help="LE surface chord fraction (default 0.15)")
    d.add_argument("--te", type=_fraction, default=0.20, metavar="F", help="TE surface chord fraction (default 0.20)")
    d.add_argument("--method", choices=AERO_METHODS, default="panel",
                   help="source of the lift/moment derivatives (default panel)")
    d.add_argument("--panels", type=_positive_int, default=200, metavar="N",
                   help="panel count, even, 20 <= N <= 2000 (default 200)")
    d.add_argument("--deflection-model", choices=DEFLECTION_MODELS, default="rotate",
                   help="how the panel and neuralfoil geometry of a deflected surface is made: rotate the surface "
                        "about its hinge, or shear it (vertical offsets; the paper's Table 2 panel numbers use "
                        "shear); thin-airfoil ignores it (default rotate)")
    d.add_argument("--trailing-edge", choices=TRAILING_EDGES, default=None,
                   help="NACA trailing edge; default: the method's own, closed for panel (the only one that "
                        "converges with panel count), open for neuralfoil (unreliable on a zero-thickness "
                        "TE); thin-airfoil ignores it")
    d.add_argument("--reynolds", type=float, default=3.0e5, help="Reynolds number for neuralfoil (default 3e5)")
    d.add_argument("--hinge-source", choices=AERO_HINGE_SOURCES, default=None,
                   help="where the hinge-moment coefficients ch_* come from: thin-airfoil (Glauert closed forms), "
                        "panel (the Hess-Smith code) or none (left unknown); default: the --method's own "
                        "(panel for neuralfoil, which gives none)")
    d.add_argument("--json", action="store_true", help="print JSON instead of a table")

    k = sub.add_parser("calibrate", parents=[common], help="fit derivatives or servo stiffness to measurements",
                       description="Fit derivatives (with standard errors and R^2) or actuator stiffness to a CSV "
                                   "of measurements. The fit is chosen by the columns present (see "
                                   "gearing_opt.aero.calibrate). A stiffness CSV without te_/le_hinge_moment_Nm "
                                   "columns (deflections only, as the paper's Fig. 8 data) needs --problem: the "
                                   "hinge moments are then computed from the measured angles with that problem's "
                                   "chord, span, surface chord fractions and hinge-moment coefficients.",
                       epilog=_CALIBRATE_EPILOG)
    k.add_argument("file", metavar="FILE.csv")
    k.add_argument("--problem", metavar="PROBLEM.toml", default=None,
                   help="problem file giving geometry and hinge coefficients for a stiffness fit")
    k.add_argument("--json", action="store_true", help="print JSON instead of a table")

    fl = sub.add_parser("flutter", parents=[common], help="flutter point, V-g and V-f plots (needs [inertia], or a wing's inertia keys)",
                        description="p-k flutter analysis with Theodorsen aerodynamics; writes DIR/<name>/flutter/ "
                                    "(vg.csv, flutter.json, vg.png, vf.png). See docs/dynamics.md.")
    fl.add_argument("file", metavar="FILE")
    fl.add_argument("--out", metavar="DIR", default="results", help="output folder (default: results)")
    fl.add_argument("--lambda", dest="lam_range", nargs=2, type=float, metavar=("LO", "HI"), default=None,
                    help="searched lambda range (default 0.01 to max(3, 2 x the schedule's largest); a wing file: "
                         "a q range [Pa], default q_max/200 to q_max = max(1 kPa, 2 x the schedule's largest q))")
    fl.add_argument("--points", type=_positive_int, default=200, help="p-k sweep points (default 200)")

    ca = sub.add_parser("cache", parents=[common], help="show or clear the derivative cache",
                        description="The panel and NeuralFoil derivative sets are cached on disk, under "
                                    "$GEARING_OPT_CACHE_DIR, else $XDG_CACHE_HOME/gearing-opt, else "
                                    "~/.cache/gearing-opt (GEARING_OPT_CACHE=0 turns the cache off). "
                                    "'clear' deletes the stored sets; 'path' prints the folder.")
    ca.add_argument("action", choices=("clear", "path"), help="clear: delete the cached sets; path: print the folder")
    return p


# ---- helpers -----------------------------------------------------------------------------------

def _err(msg: str) -> None:
    print(printable(msg), file=sys.stderr)


def _out(msg: str) -> None:
    print(printable(msg))


def _expected_error(exc: BaseException, args: argparse.Namespace, prefix: str = PROG) -> None:
    """One line for an expected error; the traceback too with --debug."""
    if getattr(args, "debug", False):
        traceback.print_exception(exc, file=sys.stderr)
    lines = getattr(exc, "errors", None) or [str(exc)]  # a ProblemError carries every error of its file
    for line in lines:
        text = " ".join(str(line).split())
        _err(text if text.startswith(prefix) or prefix == "" else f"{prefix}: {text}")


# ---- subcommands -------------------------------------------------------------------------------

def _cmd_check(args: argparse.Namespace) -> int:
    from .batch import failure_message, not_a_file_message
    from .dispatch import describe, load_any, warnings_any

    bad = 0
    for f in args.files:
        missing = not_a_file_message(f)
        if missing is not None:
            bad += 1
            _err(missing)
            continue
        try:
            p = load_any(f)
        except Exception as exc:  # noqa: BLE001 -- one file's failure (bad value, deep nesting, OS error) is its own
            bad += 1            # line(s), as the batch reports it
            if args.debug:
                traceback.print_exception(exc, file=sys.stderr)
            for line in failure_message(f, exc).splitlines():
                _err(line)
            continue
        if not args.quiet:
            _out(f"{f}: ok ({describe(p)})")
        for warning in warnings_any(p):  # printed, never a failure
            _err(warning)
    return 1 if bad else 0


def _batch_common(args: argparse.Namespace, *, files: list[Path] | None, paths: Sequence[str], jobs: int,
                  scheduler: str | None, force: bool, index: bool) -> int:
    from .batch import BatchError, run_batch

    try:
        rep = run_batch(paths, args.out, jobs=jobs, scheduler=scheduler, figures=not args.no_figures,
                        force=force, quiet=args.quiet, debug=args.debug, index=index, files=files)
    except BatchError as exc:
        _expected_error(exc, args)
        return 2
    if getattr(args, "timings", None):
        import resource

        peak_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        Path(args.timings).write_text(json.dumps({"wall_s": rep.wall_s, "preimport_s": rep.preimport_s,
                                                  "parent_max_rss_mib": peak_kib / 1024.0,
                                                  "problems": rep.timings}, indent=1))
    if not args.quiet:
        out = Path(args.out)
        parts = [f"{len(rep.solved)} solved"]
        if index:
            parts.append(f"{len(rep.skipped)} up to date")
        parts.append(f"{len(rep.failed)} failed")
        tail = f"; index {out / 'index.md'}" if index else ""
        _out(f"{args.command}: {', '.join(parts)}; results in {out}{tail}")
    if rep.failed:
        _err(f"{PROG}: {len(rep.failed)} problem(s) failed: " + ", ".join(f for f, _ in rep.failed))
    return 1 if rep.failed or rep.errors else 0


def _cmd_solve(args: argparse.Namespace) -> int:
    return _batch_common(args, files=[Path(f) for f in args.files], paths=args.files, jobs=1, scheduler=None,
                         force=True, index=False)


def _cmd_batch(args: argparse.Namespace) -> int:
    return _batch_common(args, files=None, paths=args.paths, jobs=args.jobs, scheduler=args.scheduler,
                         force=args.force, index=True)


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.6g}"
    return str(v)


def _cmd_init(args: argparse.Namespace) -> int:
    from ..files.template import write_template

    path = Path(args.path if args.path is not None else f"my-{args.kind}.toml")
    try:
        write_template(args.kind, path)
    except FileExistsError:
        _err(f"{PROG}: init: {path}: exists already; give another PATH (nothing is overwritten)")
        return 2
    except OSError as exc:
        _err(f"{PROG}: init: {path}: cannot write the file: {exc.strerror or exc}")
        return 2
    _out(str(path))
    return 0


def _cmd_derivatives(args: argparse.Namespace) -> int:
    from ..aero.derivatives import DERIVATIVE_FIELDS

    try:
        from ..aero.provider import DEFAULT_TRAILING_EDGE, derivatives

        d = derivatives(airfoil=args.airfoil, le_chord_fraction=args.le, te_chord_fraction=args.te,
                        method=args.method, panels=args.panels, deflection_model=args.deflection_model,
                        trailing_edge=args.trailing_edge, reynolds=args.reynolds, hinge_source=args.hinge_source)
    except ValueError as exc:
        _expected_error(exc, args)
        return 2
    except ImportError as exc:
        _expected_error(exc, args)
        return 1
    if args.json:
        print(json.dumps({k: (None if isinstance(v, float) and math.isnan(v) else v)
                          for k, v in d.as_dict().items()}, indent=2, sort_keys=True))
        return 0
    te = args.trailing_edge or DEFAULT_TRAILING_EDGE.get(args.method, "closed")
    setting = f"{args.airfoil}, LE {args.le:g} c, TE {args.te:g} c, method {args.method}"
    if args.method == "panel":
        setting += f" ({args.panels} panels, {args.deflection_model}, {te} trailing edge)"
    elif args.method == "neuralfoil":
        setting += f" (Re {args.reynolds:g}, {args.deflection_model}, {te} trailing edge)"
    print(setting)
    print(f"{'derivative':<14}{'value [1/rad]':>16}")
    for n in DERIVATIVE_FIELDS:
        print(f"{n:<14}{_fmt(getattr(d, n)):>16}")
    print(f"source: {d.source}; hinge moments: {d.hinge_source}")
    return 0


def _print_table(result: Any, as_json: bool) -> None:
    """Print a calibration result (``DerivativeCalibration`` or ``StiffnessCalibration``) by its ``as_frame()``."""
    frame = result.as_frame()
    print(frame.to_json(orient="records", indent=2) if as_json
          else frame.to_string(index=False, float_format=lambda v: f"{v:.6g}"))


def _cmd_calibrate(args: argparse.Namespace) -> int:
    try:
        from ..aero.calibrate import calibrate

        result = calibrate(args.file, problem=args.problem)
    except ImportError as exc:
        _expected_error(exc, args)
        return 1
    except (ValueError, OSError) as exc:  # CalibrationError is a ValueError; unreadable file
        named = str(exc).startswith(args.file) or (args.problem and str(exc).startswith(args.problem))
        _expected_error(exc, args, prefix="" if named else args.file)
        return 1
    _print_table(result, args.json)
    return 0


def _cmd_flutter(args: argparse.Namespace) -> int:
    from .flutter import run_flutter_command

    lam = None if args.lam_range is None else (args.lam_range[0], args.lam_range[1])
    return run_flutter_command(args.file, args.out, lam, args.points)


def _cmd_cache(args: argparse.Namespace) -> int:
    from ..aero.cache import cache_dir, clear_derivative_cache

    folder = cache_dir() / "derivatives"
    if args.action == "path":
        _out(str(folder))
        return 0
    removed = clear_derivative_cache()
    _out(f"cache: deleted {removed} cached derivative set{'' if removed == 1 else 's'} from {folder}")
    return 0


_COMMANDS = {
    "cache": _cmd_cache,
    "flutter": _cmd_flutter,
    "solve": _cmd_solve,
    "batch": _cmd_batch,
    "check": _cmd_check,
    "init": _cmd_init,
    "derivatives": _cmd_derivatives,
    "calibrate": _cmd_calibrate,
}


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``gearing-opt`` with ``argv`` (default: ``sys.argv[1:]``); return the exit status."""
    for name in ("stdout", "stderr"):  # started with the stream closed (`>&-`): Python sets it to None
        if getattr(sys, name) is None:
            setattr(sys, name, open(os.devnull, "w", encoding="utf-8"))  # noqa: SIM115 -- lives until exit
    try:
        return _main(argv)
    except BrokenPipeError:  # `gearing-opt ... | head`: the reader has gone; say nothing more
        _silence_stdout()
        return 1


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help / --version (0) and usage errors (2)
        sys.stdout.flush()
        return int(exc.code) if isinstance(exc.code, int) else 2
    try:
        status = _COMMANDS[args.command](args)
        sys.stdout.flush()  # a closed pipe shows here, not at exit
        return status
    except KeyboardInterrupt:
        _err(f"{PROG}: interrupted")
        return 130
    except BrokenPipeError:
        raise
    except OSError as exc:  # the last line of defence: disk full, file-size limit, permissions, ...
        from .batch import os_hint

        return _last_resort(args, exc, f"{exc.filename + ': ' if isinstance(exc.filename, str) else ''}"
                                       f"{exc.strerror or exc}{os_hint(exc)}")
    except RecursionError as exc:
        return _last_resort(args, exc, "an input is nested too deeply (RecursionError); simplify it")
    except MemoryError as exc:
        return _last_resort(args, exc, "out of memory; try a smaller problem (fewer points or scenarios)")
    except Exception as exc:  # noqa: BLE001 -- a bug: one line and how to see more, never a traceback
        return _last_resort(args, exc, f"internal error {type(exc).__name__}: {exc} (rerun with --debug for "
                                       "the traceback and report it)")


def _last_resort(args: argparse.Namespace, exc: BaseException, message: str) -> int:
    if getattr(args, "debug", False):
        traceback.print_exception(exc, file=sys.stderr)
    try:
        _err(f"{PROG}: {' '.join(message.split())}")
    except OSError:
        pass
    return 1


def _silence_stdout() -> None:
    """Point stdout at /dev/null so the interpreter's final flush cannot fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):
        pass


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
