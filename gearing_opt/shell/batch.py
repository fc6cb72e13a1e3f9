"""Batch runs: discover problem files, run them in local processes or on a Dask cluster, write
every result atomically, skip what is up to date, and write an index.

The unit of work is :func:`run_task` (a top-level function, so it pickles to process pools and
Dask workers): load one problem, solve it, *render* its folder to bytes. Workers never touch the
output folder; the parent places each rendered folder with :func:`gearing_opt.shell.output.place_files`
(temporary folder + rename), so a killed run leaves no partial result and workers on other
machines need no shared file system.

A problem that fails is reported as one line naming its file and the reason, and the batch goes
on (:func:`run_task` catches every exception of its problem on purpose and returns it as data;
the traceback is kept for ``--debug``). Good results are never lost because of a bad problem.

Up to date: ``DIR/<name>/.inputs-hash`` records a SHA-256 of the problem file's bytes, the bytes
of the table file it references, the package version and a digest of the package's own source
and data files. A result whose hash matches (and that has figures if figures are asked for) is
not recomputed.
"""

from __future__ import annotations

import csv
import dataclasses
import errno
import io
import json
import math
import os
import re
import sys
import tempfile
import threading
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace
from typing import IO, Any, Iterable, Iterator, Mapping, Sequence

from ..files.inputs import Inputs, code_digest, inputs_hash, peek_name, read_inputs, read_toml
from .terminal import printable

# gearing_opt.shell.output (pandas) is imported where it is used, so `check` can share the helpers here cheaply

__all__ = ["AUTO_PROBLEMS_PER_JOB", "BatchError", "RESERVED_NAMES", "Task", "Outcome", "BatchReport",
           "check_out_dir", "code_digest", "discover", "find_problems", "index_row", "inputs_hash", "name_max",
           "name_problem", "os_hint", "peek_name", "resolve_jobs", "usable_cpus", "run_task", "run_batch",
           "INDEX_COLUMNS", "failure_message", "not_a_file_message"]

_PROG = "gearing-opt"
_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")
#: names a problem may not take: the batch's own files in ``DIR``
RESERVED_NAMES: tuple[str, ...] = ("index.md", "index.csv")
#: the columns of ``index.csv`` (docs/contract.md, "index.csv"): ``lambda_*`` and ``schedule_reversal`` are
#: lambda = q S c / k_alpha, on section rows only (blank on wing rows); ``q_*_Pa`` are dynamic pressures [Pa] on
#: every row where they are defined
INDEX_COLUMNS: tuple[str, ...] = (
    "name", "status", "file", "objective", "lambda_min", "lambda_max", "optimal_points", "points",
    "lambda_reversal_r0", "schedule_reversal", "mean_gain_over_r0_N", "min_gain_over_r0_N",
    "q_min_Pa", "q_max_Pa", "q_divergence_Pa", "q_reversal_r0_Pa", "q_reversal_schedule_Pa", "reason",
)


class BatchError(Exception):
    """A usage error of a batch as a whole (no such path, no problem files); exit status 2."""


@dataclass(frozen=True)
class Task:
    """One problem to run: its file, where results go and how."""

    file: str
    figures: bool = True
    inputs_hash: str | None = None
    inputs: Inputs | None = None  # the file's bytes, sent to a Dask worker (it needs no shared file system)


@dataclass(frozen=True)
class Outcome:
    """What a worker sends back: the rendered folder, or the one-line reason it failed.

    Attributes
    ----------
    files : ``{relative path: bytes}`` of the result folder, None on failure
    timings : seconds spent in ``load``, ``solve``, ``tables``, ``figures`` (and ``import`` on a
              worker's first task)
    """

    file: str
    name: str | None
    ok: bool
    message: str = ""
    traceback: str = ""
    files: dict[str, bytes] | None = None
    timings: dict[str, float] = field(default_factory=dict)


@dataclass
class BatchReport:
    """Every problem of a batch by what happened to it."""

    solved: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: list[tuple[str, str]] = field(default_factory=list)  # (file, one-line reason)
    errors: list[str] = field(default_factory=list)  # failures of the batch's own files (the index)
    rows: list[dict[str, Any]] = field(default_factory=list)
    timings: list[dict[str, Any]] = field(default_factory=list)
    wall_s: float = 0.0
    preimport_s: float = 0.0

    @property
    def ok(self) -> bool:
        return not self.failed and not self.errors


# ---- discovery and names ----------------------------------------------------------------------

def discover(paths: Sequence[str | Path]) -> list[Path]:
    """Every ``*.toml`` file under ``paths`` (files as given, folders recursively), sorted, unique; the
    paths :func:`find_problems` skips are left out.

    Raises
    ------
    BatchError
        A path that does not exist, or no problem file at all.
    """
    return find_problems(paths)[0]


def find_problems(paths: Sequence[str | Path]) -> tuple[list[Path], list[tuple[str, str]]]:
    """(every ``*.toml`` under ``paths``, sorted and unique; ``(path, reason)`` of each path that cannot be
    one: a folder named ``*.toml``, a symbolic-link loop, a dangling link, a folder that cannot be searched).
    Hidden names (``.x``) are not searched.

    Raises
    ------
    BatchError
        A path that does not exist, or nothing found at all.
    """
    found: dict[Path, None] = {}
    skipped: list[tuple[str, str]] = []
    for p in paths:
        path = Path(p)
        try:
            if path.is_dir():
                _walk(path, found, skipped)
            elif path.is_file():
                found.setdefault(path, None)
            else:
                raise BatchError(f"{printable(str(p))}: no such file or folder")
        except (OSError, ValueError, RuntimeError) as exc:  # unreadable folder, NUL byte, link loop
            raise BatchError(f"{printable(str(p))}: cannot search it ({_reason(exc)})") from None
    if not found and not skipped:
        raise BatchError(f"no *.toml problem files under {', '.join(printable(str(p)) for p in paths)}")
    return sorted(found, key=lambda f: f.as_posix()), sorted(skipped)


def _walk(root: Path, found: dict[Path, None], skipped: list[tuple[str, str]]) -> None:
    """The ``*.toml`` under ``root`` into ``found``; ``(path, one-line reason)`` of those that cannot be read and
    of the folders that cannot be searched into ``skipped``."""
    def unreadable(exc: OSError) -> None:
        shown = printable(str(exc.filename))
        skipped.append((shown, f"{shown}: cannot search this folder ({_reason(exc)}); its problem files are "
                               "skipped"))

    for folder, dirs, files in os.walk(root, onerror=unreadable):
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        for name in sorted(files) + [d for d in dirs if d.endswith(".toml")]:
            if name.endswith(".toml") and not name.startswith("."):
                f = Path(folder) / name
                why = not_a_file_message(f)
                if why is None:
                    found.setdefault(f, None)
                else:
                    skipped.append((str(f), why))


def _reason(exc: BaseException) -> str:
    """An exception as a short reason, without the path the caller already names."""
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    return " ".join(str(exc).split()) or type(exc).__name__


def name_max(folder: Path) -> int:
    """The longest file name [bytes] the file system of ``folder`` allows (255 where it does not say)."""
    try:
        return int(os.pathconf(folder, "PC_NAME_MAX"))
    except (OSError, ValueError, AttributeError):
        return 255


def name_problem(name: str, limit: int = 255) -> str | None:
    """Why ``name`` cannot name a result folder (None when it can): the contract's characters, starting
    with a letter or digit (so never ``.``, ``..`` or a hidden or temporary folder), not the batch's own
    ``index.md``/``index.csv``, and short enough for the file system."""
    if not _NAME_RE.fullmatch(name):
        return (f"name = \"{printable(name, 120)}\": must be letters, digits, '.', '_' or '-', starting with a "
                "letter or digit; set name = \"...\" in the file")
    if name in RESERVED_NAMES:
        return f"name = \"{name}\": reserved for the batch index; set another name in the file"
    size = len(name.encode("utf-8"))
    if size > limit:
        return (f"name = \"{name[:40]}...\" is {size} characters; the results folder's file system allows at "
                f"most {limit}: set a shorter name in the file")
    return None


def _up_to_date(folder: Path, digest: str, figures: bool) -> bool:
    from .output import HASH_FILE

    try:
        rec = json.loads((folder / HASH_FILE).read_text())
    except (OSError, ValueError):
        return False
    if not isinstance(rec, dict) or rec.get("inputs") != digest:
        return False
    return bool(rec.get("figures")) or not figures


# ---- the unit of work --------------------------------------------------------------------------

_first_task = True


def run_task(task: Task) -> Outcome:
    """Load, solve and render one problem; every failure comes back as an :class:`Outcome`.

    The broad ``except`` is deliberate: one bad problem must not stop a batch. The reason is
    one line naming the file; the traceback travels with it for ``--debug``. A task that carries its
    :class:`~gearing_opt.files.inputs.Inputs` (a Dask task) is loaded from those bytes, never from the
    worker's own file system.
    """
    global _first_task

    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    if _first_task:
        _first_task = False
        _preimport(task.figures)  # counted once per worker
        timings["import"] = time.perf_counter() - t0
        t0 = time.perf_counter()
    name: str | None = None
    scratch: tempfile.TemporaryDirectory[str] | None = None
    try:
        from .dispatch import load_any, render_any, solve_any
        from .output import HASH_FILE, hash_record

        path: str | Path = task.file
        if task.inputs is not None:
            scratch = tempfile.TemporaryDirectory(prefix="gearing-opt-task-")
            path = _materialise(task.inputs, Path(scratch.name))
        problem = load_any(path)
        name = problem.name
        t1 = time.perf_counter()
        timings["load"] = t1 - t0
        result = solve_any(problem)
        t2 = time.perf_counter()
        timings["solve"] = t2 - t1
        files = render_any(result, figures=task.figures, timings=timings)
        if task.inputs_hash is not None:
            files[HASH_FILE] = hash_record(task.inputs_hash, task.figures)
        return Outcome(task.file, name, True, files=files, timings=timings)
    except Exception as exc:  # noqa: BLE001 -- per-problem isolation, reported with the file name
        message = failure_message(task.file, exc)
        if scratch is not None:  # name the user's files, not the worker's copies
            assert task.inputs is not None
            message = message.replace(scratch.name + task.inputs.problem_path, task.file)
            message = message.replace(scratch.name, "")
        return Outcome(task.file, name, False, message=message, traceback=_short_traceback(), timings=timings)
    finally:
        if scratch is not None:
            scratch.cleanup()


def _materialise(inputs: Inputs, root: Path) -> Path:
    """Write a problem's bytes (and its table's) under ``root`` at their absolute paths, so the loader
    finds the table where the parent found it; returns the problem file's copy. An absolute table path
    in the file is pointed at the copy (where it is written as a plain TOML string)."""
    def place(abs_path: str, data: bytes) -> Path:
        target = root / abs_path.lstrip(os.sep)
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(data)
        return target

    copy = place(inputs.problem_path, inputs.problem)
    if inputs.table_path is not None and inputs.table is not None:
        table = place(inputs.table_path, inputs.table)
        data = read_toml(inputs.problem)
        aero = data.get("aero") if isinstance(data, dict) else None
        raw = aero.get("table") if isinstance(aero, dict) else None
        if isinstance(raw, str) and os.path.isabs(raw):
            text = inputs.problem.decode("utf-8")
            for quoted in (json.dumps(raw), f"'{raw}'"):
                text = text.replace(quoted, json.dumps(str(table)))
            copy.write_text(text, encoding="utf-8")
    return copy


def _short_traceback(limit: int = 20_000) -> str:
    """The current traceback for ``--debug``, at most ``limit`` characters (a RecursionError's is huge)."""
    text = traceback.format_exc()
    return text if len(text) <= limit else text[:limit // 2] + "\n[...]\n" + text[-limit // 2:]


def failure_message(file: str, exc: BaseException) -> str:
    """The reason a problem failed, starting with its file name: one line, or one line per error where a
    problem file has several (``ProblemError.errors``).

    A :class:`~gearing_opt.files.schema.ProblemError` (or another ``ValueError`` the loader raises on a bad
    file) is already written for the user; anything else is shown with its type, since it means a
    bug or an environment problem rather than a bad value.
    """
    from ..files.safe_read import InputFileError
    from ..files.schema import ProblemError

    text = " ".join(str(exc).split()) or "(no message)"
    if isinstance(exc, ProblemError):  # every error of the file, one line each
        lines = [" ".join(line.split()) for line in exc.errors] or [text]
        return "\n".join(line if line.startswith(file) else f"{file}: {line}" for line in lines)
    if isinstance(exc, InputFileError):  # the reader's phrase is written for the user
        return f"{file}: {text}"
    if type(exc).__name__ == "SingularSystemError":  # written for the user too (system.linear; numpy not imported)
        return f"{file}: cannot solve: {text}"
    if type(exc).__name__ == "IllConditionedLatticeError":  # wing.vlm: names the mesh keys
        return f"{file}: {text}"
    if isinstance(exc, RecursionError):
        return (f"{file}: nested too deeply to read (RecursionError); a problem file needs at most a few "
                "levels of tables and arrays")
    if isinstance(exc, OSError):
        where = f" {exc.filename}" if exc.filename else ""
        return f"{file}: cannot use{where}: {_reason(exc)}{os_hint(exc)}"
    return f"{file}: {type(exc).__name__}: {text}"


def os_hint(exc: OSError) -> str:
    """What to do about an operating-system error, as a tail for a one-line message."""
    hints = {
        errno.ENOSPC: "free some disk space or choose another --out",
        errno.EDQUOT: "free some space within your disk quota or choose another --out",
        errno.EFBIG: "the file-size limit is too small ('ulimit -f'): raise it",
        errno.EROFS: "the file system is read-only: choose another --out",
        errno.EACCES: "no permission: make the folder writable or choose another --out",
        errno.EPERM: "not permitted: make the folder writable or choose another --out",
        errno.ENAMETOOLONG: "a file name or path is too long: use a shorter name or folder",
        errno.ENOTDIR: "a part of the path is a file, not a folder: choose another --out",
        errno.ELOOP: "too many levels of symbolic links: fix the links",
        errno.EMFILE: "too many open files: raise 'ulimit -n'",
    }
    hint = hints.get(exc.errno or 0)
    return f" ({hint})" if hint else ""


def not_a_file_message(file: str | Path) -> str | None:
    """One line for a FILE argument that is not a readable file (None when it is a file)."""
    path = Path(file)
    shown = printable(str(file))
    try:
        if path.is_file():
            return None
        if path.is_dir():
            return f"{shown}: is a folder, not a problem file ('{_PROG} batch' searches folders)"
        if os.path.lexists(path):
            path.stat()  # a dangling link or a loop: say which
            return None  # a device, FIFO or socket: the reader says which
    except (OSError, ValueError) as exc:
        return f"{shown}: cannot read it ({_reason(exc)})"
    return f"{shown}: no such file"


def _load_check(file: str) -> tuple[str | None, str, str]:
    """Load (validate) one problem in this process: ``(name, "", "")`` or ``(None, message, traceback)``."""
    try:
        from .dispatch import load_any

        return load_any(file).name, "", ""
    except Exception as exc:  # noqa: BLE001 -- reported like a worker's failure
        return None, failure_message(file, exc), _short_traceback()


# ---- executors ---------------------------------------------------------------------------------

def _watch_parent(parent: int) -> None:
    """Worker initializer: exit when the batch process that started us is gone (e.g. SIGKILLed)."""
    def loop() -> None:
        while True:
            time.sleep(0.5)
            if os.getppid() != parent:
                os._exit(0)

    threading.Thread(target=loop, daemon=True).start()


#: seconds the parent spent importing heavy modules before forking workers (benchmarks read it)
PREIMPORT_S = [0.0]


def _preimport(figures: bool, forking: bool = False) -> None:
    """Import the heavy modules before forking so every worker inherits them (``forking``; pandas too, which the
    te/le kind does not need but the others do), or before a process's first task (its import time counted)."""
    import importlib

    for mod in ("gearing_opt.optimise.solve", "gearing_opt.optimise.section.convex", "gearing_opt.shell.output",
                *(("pandas",) if forking else ())):
        importlib.import_module(mod)
    if figures:
        for mod in ("gearing_opt.report.figures.section", "matplotlib.figure", "matplotlib.backends.backend_agg"):
            importlib.import_module(mod)


#: with ``jobs="auto"``, one worker process per this many problems to run (at most one per usable CPU):
#: below it the pool's start-up and the figures' imports in the parent cost more than the second core saves
AUTO_PROBLEMS_PER_JOB = 8


def usable_cpus() -> int:
    """CPUs this process may run on (its affinity mask, else ``os.cpu_count()``)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def resolve_jobs(jobs: int | str, tasks: int) -> int:
    """Worker processes for ``tasks`` problems: ``jobs`` as given, or for ``"auto"`` one per
    :data:`AUTO_PROBLEMS_PER_JOB` problems, at most :func:`usable_cpus` (1 = in this process)."""
    if jobs == "auto":
        return max(1, min(usable_cpus(), tasks // AUTO_PROBLEMS_PER_JOB))
    if isinstance(jobs, str):
        raise ValueError(f"jobs must be a positive integer or 'auto', got {jobs!r}")
    return max(1, min(int(jobs), max(tasks, 1)))


def _run_local(tasks: list[Task], jobs: int) -> Iterator[tuple[Task, Outcome]]:
    """Each task's outcome as it arrives. At most ``2 * jobs`` tasks are in flight, and an outcome is
    dropped by this generator as soon as it is handed on, so memory does not grow with the batch."""
    if jobs <= 1:
        for t in tasks:
            yield t, run_task(t)
        return
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait

    ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else None
    if ctx is not None:
        t0 = time.perf_counter()
        _preimport(any(t.figures for t in tasks), forking=True)
        PREIMPORT_S[0] = time.perf_counter() - t0
        global _first_task
        _first_task = False  # forked workers inherit the imports
    with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_watch_parent,
                             initargs=(os.getpid(),)) as pool:
        queue = iter(tasks)
        running: dict[Future[Outcome], Task] = {}

        def top_up() -> None:
            while len(running) < 2 * jobs:
                t = next(queue, None)
                if t is None:
                    return
                running[pool.submit(run_task, t)] = t

        top_up()
        while running:
            done, _ = wait(running, return_when=FIRST_COMPLETED)
            while done:
                f = done.pop()  # a done future holds its result: drop each one as it is handed on
                t = running.pop(f)
                outcome = _outcome_of(f, t, "the worker process")  # a worker may have died (killed, out of memory)
                del f
                yield t, outcome
                del outcome
            top_up()


def _outcome_of(future: Any, task: Task, worker: str) -> Outcome:
    """A finished future's outcome, or the failure of the ``worker`` that ran it (it died, it could not run it)."""
    try:
        outcome: Outcome = future.result()
        return outcome
    except Exception as exc:  # noqa: BLE001 -- reported as the task's failure
        return Outcome(task.file, None, False, message=f"{task.file}: {worker} failed "
                       f"({type(exc).__name__}: {' '.join(str(exc).split())})")


#: seconds a ``--scheduler`` address has to accept the connection: a reachable scheduler answers in well under a
#: second; a typo (refused or unreachable address) is reported after this wait (distributed retries until then)
DASK_CONNECT_TIMEOUT_S = 5.0


def _dask_client(address: str) -> Any:
    """A client of the Dask scheduler at ``address`` (``BatchError`` when dask is missing or it cannot connect)."""
    try:
        from distributed import Client
    except ImportError:
        raise BatchError(f"--scheduler {printable(address)}: needs the optional Dask packages; install them with "
                         "pip install 'gearing-opt[dask]'") from None
    try:
        return Client(address, timeout=DASK_CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as exc:
        raise BatchError(f"--scheduler {printable(address)}: cannot connect ({printable(_reason(exc), 200)})") from None


def _run_dask(tasks: list[Task], client: Any) -> Iterator[tuple[Task, Outcome]]:
    """Each task's outcome as it arrives from the cluster. The problem's bytes (and its table's) travel
    with the task; a result is released on the cluster once it is here."""
    from distributed import as_completed

    try:
        futures = {}
        for i, t in enumerate(tasks):
            shipped = t
            try:
                shipped = dataclasses.replace(t, inputs=read_inputs(t.file))
            except (OSError, ValueError):
                pass  # the worker reports that it cannot read the file
            futures[client.submit(run_task, shipped, pure=False, key=f"gearing-opt-{i}-{Path(t.file).stem}")] = t
        for f in as_completed(list(futures)):
            t = futures.pop(f)
            outcome = _outcome_of(f, t, "the Dask worker")  # a worker died or the task could not run there
            f.release()
            yield t, outcome
            del outcome
    finally:
        client.close()


# ---- the batch ---------------------------------------------------------------------------------

def _read_csv_columns(data: bytes, names: Sequence[str]) -> dict[str, list[float]]:
    rows = csv.reader(io.StringIO(data.decode("utf-8")))
    header = next(rows, [])
    idx = {n: header.index(n) for n in names if n in header}
    cols: dict[str, list[float]] = {n: [] for n in idx}
    for r in rows:
        for n, i in idx.items():
            cell = r[i] if i < len(r) else ""
            cols[n].append(float(cell) if cell else math.nan)
    return cols


def _wing_pressures(summary: Mapping[str, Any], cols: dict[str, list[float]], row: dict[str, Any]) -> None:
    """A wing row's ``q_*_Pa`` cells: the divergence pressure (``summary["divergence_pressure_Pa"]``), the
    reference surface alone's roll reversal (its baseline, "<reference> alone"); ``cols`` gains ``q`` and
    ``lift_N`` becomes the roll moment (max-roll, min-effort, min-load: the schedule's reversal is its roll's)."""
    qd = _finite(summary.get("divergence_pressure_Pa"))
    row["q_divergence_Pa"] = qd if qd == qd else None
    base = (summary.get("baselines") or {}).get(f"{summary.get('reference')} alone") or {}
    rev = _finite(base.get("roll_reversal_pressure_Pa")) if isinstance(base, Mapping) else math.nan
    row["q_reversal_r0_Pa"] = rev if rev == rev else None  # inf: the reference alone never reverses
    if "roll_moment_Nm" in cols and summary.get("objective") != "max-lift":
        cols["lift_N"] = cols["roll_moment_Nm"]


def _section_pressures(summary: Mapping[str, Any], cols: dict[str, list[float]], row: dict[str, Any]) -> None:
    """A section row's ``q_*_Pa`` cells from its lambda cells, q = lambda k_alpha / (S c) (the ratio of the
    schedule's ``dynamic_pressure_Pa`` and ``lambda`` columns); the divergence is the effective one (with
    compliant servos) where the summary has it."""
    pairs = [(q, lam) for q, lam in zip(cols.get("dynamic_pressure_Pa", []), cols["lambda"]) if lam > 0 and q == q]
    if not pairs:
        return
    per_lambda = pairs[-1][0] / pairs[-1][1]
    div = summary.get("lambda_divergence_effective", summary.get("lambda_divergence"))
    for key, lam in (("q_divergence_Pa", _finite(div)), ("q_reversal_r0_Pa", _finite(row["lambda_reversal_r0"]))):
        row[key] = lam * per_lambda if lam == lam else None
    cols["q"] = [lam * per_lambda for lam in cols["lambda"]]


def _finite(v: Any) -> float:
    """``v`` as a float (``"inf"`` too), NaN where it is no number."""
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def index_row(name: str, file: Path, status: str, files: Mapping[str, bytes] | None = None,
              reason: str = "") -> dict[str, Any]:
    """One row of ``index.csv`` (:data:`INDEX_COLUMNS`) from a result folder's ``summary.json`` and
    ``schedule.csv`` bytes (None: a failed problem)."""
    row: dict[str, Any] = {c: None for c in INDEX_COLUMNS}
    row.update(name=name, status=status, file=file.as_posix(), reason=reason)
    if files is None:
        return row
    try:
        s = json.loads(files.get("summary.json", b"{}"))
    except ValueError:
        s = {}
    if not isinstance(s, dict):
        s = {}
    row["objective"] = s.get("objective")
    row["lambda_reversal_r0"] = s.get("lambda_reversal_r0")
    counts = s.get("status_counts") or s.get("statuses") or {}  # te/le and [[surface]]: status_counts; wings
    row["points"] = sum(int(v) for v in counts.values()) if counts else None
    row["optimal_points"] = int(counts.get("optimal", 0)) if counts else None
    for g in s.get("gains") or []:
        if g.get("gearing") in ("0", "0.0") or g.get("r") == 0:
            row["mean_gain_over_r0_N"] = g.get("mean_gain_N")
            row["min_gain_over_r0_N"] = g.get("min_gain_N")
            break
    try:
        cols = _read_csv_columns(files["schedule.csv"], ("lambda", "lift_N", "dynamic_pressure_Pa", "roll_moment_Nm"))
        import numpy as np

        from ..report.tables import first_reversal

        if "lambda" in cols:  # a section: its lambda cells, then the same in Pa
            lam, lift = np.asarray(cols["lambda"], float), np.asarray(cols["lift_N"], float)
            row["lambda_min"], row["lambda_max"] = float(lam.min()), float(lam.max())
            rev = first_reversal(lam, lift)
            row["schedule_reversal"] = rev if rev == rev else "none"
            _section_pressures(s, cols, row)
        else:  # a wing: no lambda; the reversal of its roll moment
            row["lambda_reversal_r0"] = None
            cols["q"] = cols["dynamic_pressure_Pa"]
            _wing_pressures(s, cols, row)
        q, lift = np.asarray(cols["q"], float), np.asarray(cols["lift_N"], float)
        row["q_min_Pa"], row["q_max_Pa"] = float(q.min()), float(q.max())
        rev = first_reversal(q, lift)
        row["q_reversal_schedule_Pa"] = rev if rev == rev else "none"
    except (KeyError, ValueError, IndexError, UnicodeDecodeError):
        pass
    return row


def _folder_files(folder: Path) -> dict[str, bytes]:
    files = {}
    for n in ("summary.json", "schedule.csv"):
        try:
            files[n] = (folder / n).read_bytes()
        except OSError:
            pass
    return files


def _write_index(out: Path, rows: list[dict[str, Any]]) -> None:
    from .output import write_file_atomic
    from ..report.section import index_markdown

    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(INDEX_COLUMNS), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else (f"{r[k]:.10g}" if isinstance(r[k], float) else r[k]))
                    for k in INDEX_COLUMNS})
    write_file_atomic(out / "index.csv", buf.getvalue().encode("utf-8"))
    write_file_atomic(out / "index.md", index_markdown(rows, INDEX_COLUMNS[:-1] + ("reason",)).encode("utf-8"))


def check_out_dir(out: Path) -> None:
    """Make sure ``--out`` is a folder this process can write to, creating it if needed.

    Raises
    ------
    BatchError   naming the folder and what to do (exit status 2; nothing has been run)
    """
    shown = printable(str(out))
    try:
        if out.exists() and not out.is_dir():
            raise BatchError(f"--out {shown}: exists and is not a folder; choose a folder")
        out.mkdir(parents=True, exist_ok=True)
        probe = out / f".tmp-{os.getpid()}-probe"
        fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        try:
            os.write(fd, b"probe")
        finally:
            os.close(fd)
            probe.unlink()
    except BatchError:
        raise
    except (OSError, ValueError, RuntimeError) as exc:
        hint = os_hint(exc) if isinstance(exc, OSError) else ""
        raise BatchError(f"--out {shown}: cannot write there ({_reason(exc)}){hint or '; choose another folder'}"
                         ) from None


class _BatchRun:
    """The state of one :func:`run_batch`: its report, the index rows (by file, in discovery order), the names
    claimed so far and the progress bar its messages are written around."""

    def __init__(self, out: Path, err: IO[str], debug: bool) -> None:
        self.out = out
        self.err = err
        self.debug = debug
        self.limit = name_max(out)
        self.report = BatchReport()
        self.rows: dict[str, dict[str, Any]] = {}
        self.seen: dict[str, str] = {}
        self.bar: Any = None

    def say(self, msg: str) -> None:
        text = printable(msg)
        if self.bar is not None:
            self.bar.write(text, file=self.err)
        else:
            print(text, file=self.err)

    def fail(self, file: str, name: str | None, message: str, tb: str = "") -> None:
        self.report.failed.append((file, message))
        for line in message.splitlines() or [""]:  # every error of a file on its own line, as `check` prints them
            self.say(line)
        if self.debug and tb:
            for line in tb.rstrip().splitlines():
                self.say(line)
        first, *more = message.splitlines() or [""]
        reason = first + (f" (and {len(more)} more: see the batch's stderr)" if more else "")
        self.rows[file] = index_row(name or Path(file).stem, Path(file), "failed", None, printable(reason))


def _candidates(run: _BatchRun, problem_files: list[Path]) -> list[tuple[Path, str, str]]:
    """(file, peeked name, inputs hash) of every file that is a readable file with a usable name."""
    candidates: list[tuple[Path, str, str]] = []
    for path in problem_files:
        f = str(path)
        run.rows[f] = {}
        missing = not_a_file_message(path)
        if missing is not None:
            run.fail(f, None, missing)
            continue
        try:
            got = read_inputs(path)
            name = peek_name(path, got.problem)
            digest = inputs_hash(path, got)
        except (OSError, ValueError, RuntimeError) as exc:
            run.fail(f, None, failure_message(f, exc))
            continue
        del got
        bad_name = name_problem(name, run.limit)
        if bad_name is not None:
            run.fail(f, None, f"{f}: {bad_name}")
            continue
        candidates.append((path, name, digest))
    return candidates


def _name_taken(file: str, name: str, owner: str) -> str:
    return f"{file}: problem name \"{name}\" is already used by {owner}; give each problem a distinct name"


def _tasks(run: _BatchRun, candidates: list[tuple[Path, str, str]], force: bool, figures: bool) -> list[Task]:
    """The tasks to run: each candidate that claims its name and is not up to date (those are skipped)."""
    peeked: dict[str, int] = {}
    for _, name, _ in candidates:
        peeked[name] = peeked.get(name, 0) + 1
    tasks: list[Task] = []
    for path, name, digest in candidates:
        f = str(path)
        if peeked[name] > 1:
            loaded, message, tb = _load_check(f)
            if loaded is None:
                run.fail(f, name, message, tb)
                continue
            name = loaded
        if name in run.seen:
            run.fail(f, name, _name_taken(f, name, run.seen[name]))
            continue
        run.seen[name] = f
        if not force and _up_to_date(run.out / name, digest, figures):
            run.report.skipped.append(name)
            run.rows[f] = index_row(name, path, "up-to-date", _folder_files(run.out / name))
            continue
        tasks.append(Task(file=f, figures=figures, inputs_hash=digest))
    return tasks


def _take(run: _BatchRun, o: Outcome) -> None:
    """Record one worker's outcome: place its files under the results folder, or report why not."""
    from .output import place_files

    out, seen, report = run.out, run.seen, run.report
    report.timings.append({"file": o.file, "name": o.name, "ok": o.ok, **o.timings})
    if not (o.ok and o.files is not None and o.name is not None):
        run.fail(o.file, o.name, o.message, o.traceback)
    elif seen.setdefault(o.name, o.file) != o.file:
        run.fail(o.file, o.name, _name_taken(o.file, o.name, seen[o.name]))
    elif (bad := name_problem(o.name, run.limit)) is not None:
        run.fail(o.file, o.name, f"{o.file}: {bad}")
    else:
        t0 = time.perf_counter()
        row = index_row(o.name, Path(o.file), "solved", o.files)
        try:
            place_files(o.files, out, o.name)
        except OSError as exc:
            run.fail(o.file, o.name, f"{o.file}: cannot write {out / o.name}: {_reason(exc)}{os_hint(exc)}")
        else:
            report.timings[-1]["write"] = time.perf_counter() - t0
            report.solved.append(o.name)
            run.rows[o.file] = row


def _run_tasks(run: _BatchRun, tasks: list[Task], client: Any, jobs: int | str, show: bool) -> None:
    """Run the tasks (on the Dask ``client`` if given, else in ``jobs`` local workers) and take their outcomes
    as they arrive; the client is closed."""
    if not tasks:
        if client is not None:
            client.close()
        return
    bar: Any = SimpleNamespace(update=lambda n: None, close=lambda: None)  # no bar is drawn
    if show:  # tqdm only for a bar that is drawn
        from tqdm import tqdm

        run.bar = bar = tqdm(total=len(tasks), file=run.err, unit="problem", dynamic_ncols=True,
                             desc="gearing-opt batch")
    try:
        outcomes: Iterable[tuple[Task, Outcome]] = (
            _run_dask(tasks, client) if client is not None
            else _run_local(tasks, resolve_jobs(jobs, len(tasks))))
        client = None
        for task, o in outcomes:
            _take(run, o)
            del o, task
            bar.update(1)
    finally:
        bar.close()
        run.bar = None
        if client is not None:
            client.close()


def _index(run: _BatchRun) -> None:
    """Write ``index.md`` and ``index.csv``, or say why they cannot be written."""
    try:
        _write_index(run.out, run.report.rows)
    except OSError as exc:
        msg = f"{run.out / 'index.csv'}: cannot write the index: {_reason(exc)}{os_hint(exc)}"
        run.report.errors.append(msg)
        run.say(msg)


def run_batch(paths: Sequence[str | Path], out_dir: str | Path, *, jobs: int | str = 1, scheduler: str | None = None,
              figures: bool = True, force: bool = False, quiet: bool = False, debug: bool = False,
              index: bool = True, stderr: IO[str] | None = None, progress: bool | None = None,
              files: Sequence[Path] | None = None) -> BatchReport:
    """Run every problem under ``paths``; write ``out_dir/<name>/`` for each and an index.

    Each result is written as it arrives (memory stays flat in the number of problems). A problem that
    fails -- to load, to solve, or to be written (full disk, file-size limit, read-only folder) -- is
    reported in one line and the others go on; the index is written if it can be.

    Parameters
    ----------
    paths : files or folders (folders searched recursively for ``*.toml``)
    out_dir : results folder (created if missing)
    jobs : local worker processes (1 = in this process), or ``"auto"`` (:func:`resolve_jobs`)
    scheduler : address of an existing Dask scheduler (``tcp://host:8786``); overrides ``jobs``
    figures : draw ``figures/*.png``
    force : recompute results that are up to date
    quiet : no progress bar
    debug : print the traceback of each failure
    index : write ``index.md`` and ``index.csv``
    files : already-discovered files (``paths`` is then only used in messages)

    Returns
    -------
    BatchReport

    Raises
    ------
    BatchError   on a usage error of the batch as a whole (before any problem is run)
    """
    from .output import remove_stale_temporaries

    err = stderr if stderr is not None else sys.stderr
    t_start = time.perf_counter()
    problem_files, skipped = (list(files), []) if files is not None else find_problems(paths)
    out = Path(out_dir)
    check_out_dir(out)
    client = _dask_client(scheduler) if scheduler else None
    try:
        remove_stale_temporaries(out)
    except OSError:
        pass  # leftovers of dead runs are only clutter
    run = _BatchRun(out, err, debug)
    for where, why in skipped:  # named and counted as failed, never skipped without a word
        run.rows[where] = {}
        run.fail(where, None, why)
    show = (not quiet) and (progress if progress is not None else err.isatty())

    # A name is claimed only by a file that loads: where several files would give the same name,
    # each of them is validated here first (in discovery order), so a bad file is reported with its
    # own error and never costs a good file its name. Files with a unique name are validated by
    # their worker as usual. A name that cannot be a folder of DIR ('..', too long) is refused here,
    # before anything under DIR is read for it.
    tasks = _tasks(run, _candidates(run, problem_files), force, figures)
    _run_tasks(run, tasks, client, jobs, show)
    report = run.report
    report.rows = [r for r in run.rows.values() if r]
    if index:
        _index(run)
    report.wall_s = time.perf_counter() - t_start
    report.preimport_s = PREIMPORT_S[0]
    return report
