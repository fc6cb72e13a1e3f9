"""Batch runs: discover problem files, run them in local processes or on a Dask cluster, write
every result atomically, skip what is up to date, and write an index.

The unit of work is :func:`run_task` (a top-level function, so it pickles to process pools and
Dask workers): load one problem, solve it, *render* its folder to bytes. Workers never touch the
output folder; the parent places each rendered folder with :func:`gearing_opt.output.place_files`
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
import hashlib
import io
import json
import os
import re
import sys
import threading
import time
import tomllib
import traceback
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import IO, Any, Iterable, Iterator, Sequence

# gearing_opt.output (pandas) is imported where it is used, so `check` can share the helpers here cheaply

__all__ = [
    "BatchError",
    "Task",
    "Outcome",
    "BatchReport",
    "discover",
    "inputs_hash",
    "peek_name",
    "run_task",
    "run_batch",
    "INDEX_COLUMNS",
    "failure_message",
    "not_a_file_message",
]

_PROG = "gearing-opt"
_NAME_RE = re.compile(r"[A-Za-z0-9._-]+")
INDEX_COLUMNS: tuple[str, ...] = (
    "name", "status", "file", "objective", "lambda_min", "lambda_max", "optimal_points", "points",
    "lambda_reversal_r0", "schedule_reversal", "mean_gain_over_r0_N", "min_gain_over_r0_N", "reason",
)


class BatchError(Exception):
    """A usage error of a batch as a whole (no such path, no problem files); exit status 2."""


@dataclass(frozen=True)
class Task:
    """One problem to run: its file, where results go and how."""

    file: str
    figures: bool = True
    inputs_hash: str | None = None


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
    rows: list[dict[str, Any]] = field(default_factory=list)
    timings: list[dict[str, Any]] = field(default_factory=list)
    wall_s: float = 0.0
    preimport_s: float = 0.0

    @property
    def ok(self) -> bool:
        return not self.failed


# ---- discovery and hashing ---------------------------------------------------------------------

def discover(paths: Sequence[str | Path]) -> list[Path]:
    """Every ``*.toml`` file under ``paths`` (files as given, folders recursively), sorted, unique.

    Raises
    ------
    BatchError
        A path that does not exist, or no problem file at all.
    """
    found: dict[Path, None] = {}
    for p in paths:
        path = Path(p)
        if path.is_dir():
            for f in sorted(path.rglob("*.toml")):
                if f.is_file() and not any(part.startswith(".") for part in f.relative_to(path).parts):
                    found.setdefault(f, None)
        elif path.is_file():
            found.setdefault(path, None)
        else:
            raise BatchError(f"{p}: no such file or folder")
    if not found:
        raise BatchError(f"no *.toml problem files under {', '.join(str(p) for p in paths)}")
    return sorted(found, key=lambda f: f.as_posix())


@lru_cache(maxsize=1)
def code_digest() -> str:
    """SHA-256 over the package version and its own ``*.py`` and ``data/*.csv`` files."""
    from . import __version__
    from ._paths import DATA_DIR

    h = hashlib.sha256(f"gearing-opt {__version__}\n".encode())
    pkg = Path(__file__).resolve().parent
    files = sorted(pkg.rglob("*.py")) + (sorted(DATA_DIR.glob("*.csv")) if DATA_DIR.is_dir() else [])
    for f in files:
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def _toml(path: Path) -> dict[str, Any] | None:
    try:
        return tomllib.loads(path.read_bytes().decode("utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return None


def inputs_hash(path: str | Path) -> str:
    """SHA-256 of what a result depends on: the file's bytes, its ``[aero] table`` file's bytes
    (when it names one) and :func:`code_digest`."""
    path = Path(path)
    h = hashlib.sha256(code_digest().encode())
    raw = path.read_bytes()
    h.update(len(raw).to_bytes(8, "little"))
    h.update(raw)
    data = _toml(path)
    table = data.get("aero", {}).get("table") if isinstance(data, dict) and isinstance(data.get("aero"), dict) else None
    if isinstance(table, str):
        tpath = path.parent / table
        h.update(b"table")
        h.update(tpath.read_bytes() if tpath.is_file() else b"<missing>")
    return h.hexdigest()


def peek_name(path: str | Path) -> str:
    """The problem's name without validating the file: ``name = ...`` if given, else the stem."""
    path = Path(path)
    data = _toml(path)
    if isinstance(data, dict) and isinstance(data.get("name"), str):
        return data["name"]
    return path.stem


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
    one line naming the file; the traceback travels with it for ``--debug``.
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
    try:
        from .optimise.solve import solve
        from .output import HASH_FILE, hash_record, render_result
        from .problem import load_problem

        problem = load_problem(task.file)
        name = problem.name
        t1 = time.perf_counter()
        timings["load"] = t1 - t0
        result = solve(problem)
        t2 = time.perf_counter()
        timings["solve"] = t2 - t1
        files = render_result(result, figures=task.figures, timings=timings)
        if task.inputs_hash is not None:
            files[HASH_FILE] = hash_record(task.inputs_hash, task.figures)
        return Outcome(task.file, name, True, files=files, timings=timings)
    except Exception as exc:  # noqa: BLE001 -- per-problem isolation, reported with the file name
        return Outcome(task.file, name, False, message=failure_message(task.file, exc),
                       traceback=traceback.format_exc(), timings=timings)


def failure_message(file: str, exc: BaseException) -> str:
    """The one-line reason a problem failed, starting with its file name.

    A :class:`~gearing_opt.schema.ProblemError` (or another ``ValueError`` the loader raises on a bad
    file) is already written for the user; anything else is shown with its type, since it means a
    bug or an environment problem rather than a bad value.
    """
    from .schema import ProblemError

    text = " ".join(str(exc).split()) or "(no message)"
    if isinstance(exc, ProblemError):
        return text if text.startswith(file) else f"{file}: {text}"
    return f"{file}: {type(exc).__name__}: {text}"


def not_a_file_message(file: str | Path) -> str | None:
    """One line for a FILE argument that is not a readable file (None when it is a file)."""
    path = Path(file)
    if path.is_file():
        return None
    if path.is_dir():
        return f"{file}: is a folder, not a problem file ('{_PROG} batch' searches folders)"
    return f"{file}: no such file"


def _load_check(file: str) -> tuple[str | None, str, str]:
    """Load (validate) one problem in this process: ``(name, "", "")`` or ``(None, message, traceback)``."""
    try:
        from .problem import load_problem

        return load_problem(file).name, "", ""
    except Exception as exc:  # noqa: BLE001 -- reported like a worker's failure
        return None, failure_message(file, exc), traceback.format_exc()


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


def _preimport(figures: bool) -> None:
    """Import the heavy modules before forking so every worker inherits them."""
    import importlib

    for mod in ("gearing_opt.optimise.solve", "gearing_opt.optimise.convex", "gearing_opt.output", "pandas"):
        importlib.import_module(mod)
    if figures:
        for mod in ("gearing_opt.report.figures", "matplotlib.figure", "matplotlib.backends.backend_agg"):
            importlib.import_module(mod)


def _run_local(tasks: list[Task], jobs: int) -> Iterator[Outcome]:
    if jobs <= 1:
        for t in tasks:
            yield run_task(t)
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else None
    if ctx is not None:
        t0 = time.perf_counter()
        _preimport(any(t.figures for t in tasks))
        PREIMPORT_S[0] = time.perf_counter() - t0
        global _first_task
        _first_task = False  # forked workers inherit the imports
    with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_watch_parent,
                             initargs=(os.getpid(),)) as pool:
        futures = [pool.submit(run_task, t) for t in tasks]
        for f in as_completed(futures):
            yield f.result()


def _run_dask(tasks: list[Task], address: str) -> Iterator[Outcome]:
    try:
        from distributed import Client, as_completed
    except ImportError as exc:  # pragma: no cover - dask is a dependency
        raise BatchError(f"--scheduler needs dask.distributed ({exc})") from None
    try:
        client = Client(address, timeout=10)
    except (OSError, TimeoutError) as exc:
        raise BatchError(f"--scheduler {address}: cannot connect ({exc})") from None
    try:
        futures = [client.submit(run_task, t, pure=False, key=f"gearing-opt-{i}-{Path(t.file).stem}")
                   for i, t in enumerate(tasks)]
        for f in as_completed(futures):
            yield f.result()
    finally:
        client.close()


# ---- the batch ---------------------------------------------------------------------------------

def _read_summary(folder: Path) -> dict[str, Any]:
    try:
        data = json.loads((folder / "summary.json").read_text())
        return data if isinstance(data, dict) else {}
    except (OSError, ValueError):
        return {}


def _index_row(name: str, file: Path, status: str, folder: Path | None, reason: str = "") -> dict[str, Any]:
    row: dict[str, Any] = {c: None for c in INDEX_COLUMNS}
    row.update(name=name, status=status, file=file.as_posix(), reason=reason)
    if folder is None:
        return row
    s = _read_summary(folder)
    row["objective"] = s.get("objective")
    row["lambda_reversal_r0"] = s.get("lambda_reversal_r0")
    counts = s.get("status_counts") or {}
    row["points"] = sum(int(v) for v in counts.values()) if counts else None
    row["optimal_points"] = int(counts.get("optimal", 0)) if counts else None
    for g in s.get("gains") or []:
        if g.get("gearing") in ("0", "0.0") or g.get("r") == 0:
            row["mean_gain_over_r0_N"] = g.get("mean_gain_N")
            row["min_gain_over_r0_N"] = g.get("min_gain_N")
            break
    try:
        import pandas as pd

        sched = pd.read_csv(folder / "schedule.csv")
        from .report.tables import first_reversal

        row["lambda_min"] = float(sched["lambda"].min())
        row["lambda_max"] = float(sched["lambda"].max())
        rev = first_reversal(sched["lambda"].to_numpy(float), sched["lift_N"].to_numpy(float))
        row["schedule_reversal"] = rev if rev == rev else "none"
    except (OSError, KeyError, ValueError):
        pass
    return row


def _write_index(out: Path, rows: list[dict[str, Any]]) -> None:
    from .report.markdown import index_markdown

    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(INDEX_COLUMNS), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else (f"{r[k]:.10g}" if isinstance(r[k], float) else r[k]))
                    for k in INDEX_COLUMNS})
    for fname, data in (("index.csv", buf.getvalue()), ("index.md", index_markdown(rows, INDEX_COLUMNS[:-1] + ("reason",)))):
        tmp = out / f".{fname}.{os.getpid()}.tmp"
        tmp.write_text(data)
        os.replace(tmp, out / fname)


def run_batch(paths: Sequence[str | Path], out_dir: str | Path, *, jobs: int = 1, scheduler: str | None = None,
              figures: bool = True, force: bool = False, quiet: bool = False, debug: bool = False,
              index: bool = True, stderr: IO[str] | None = None, progress: bool | None = None,
              files: Sequence[Path] | None = None) -> BatchReport:
    """Run every problem under ``paths``; write ``out_dir/<name>/`` for each and an index.

    Parameters
    ----------
    paths : files or folders (folders searched recursively for ``*.toml``)
    out_dir : results folder (created if missing)
    jobs : local worker processes (1 = in this process)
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
    BatchError   on a usage error of the batch as a whole
    """
    from .output import place_files, remove_stale_temporaries

    err = stderr if stderr is not None else sys.stderr
    t_start = time.perf_counter()
    problem_files = list(files) if files is not None else discover(paths)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise BatchError(f"--out {out}: exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(out)
    report = BatchReport()
    rows: dict[str, dict[str, Any]] = {}  # by file, in discovery order
    bar = None
    show = (not quiet) and (progress if progress is not None else err.isatty())

    def say(msg: str) -> None:
        if bar is not None:
            bar.write(msg, file=err)
        else:
            print(msg, file=err)

    def fail(file: str, name: str | None, message: str, tb: str = "") -> None:
        report.failed.append((file, message))
        say(message)
        if debug and tb:
            say(tb.rstrip())
        rows[file] = _index_row(name or Path(file).stem, Path(file), "failed", None, message)

    # A name is claimed only by a file that loads: where several files would give the same name,
    # each of them is validated here first (in discovery order), so a bad file is reported with its
    # own error and never costs a good file its name. Files with a unique name are validated by
    # their worker as usual.
    candidates: list[tuple[Path, str]] = []
    for path in problem_files:
        f = str(path)
        rows[f] = {}
        missing = not_a_file_message(path)
        if missing is not None:
            fail(f, None, missing)
            continue
        candidates.append((path, peek_name(path)))
    peeked: dict[str, int] = {}
    for _, name in candidates:
        peeked[name] = peeked.get(name, 0) + 1

    seen: dict[str, str] = {}
    tasks: list[Task] = []
    for path, name in candidates:
        f = str(path)
        if peeked[name] > 1:
            loaded, message, tb = _load_check(f)
            if loaded is None:
                fail(f, name, message, tb)
                continue
            name = loaded
        valid = bool(_NAME_RE.fullmatch(name))
        if valid and name in seen:
            fail(f, name, f"{f}: problem name \"{name}\" is already used by {seen[name]}; give each problem "
                          "a distinct name")
            continue
        if valid:
            seen[name] = f
        digest = inputs_hash(path)
        if valid and not force and _up_to_date(out / name, digest, figures):
            report.skipped.append(name)
            rows[f] = _index_row(name, path, "up-to-date", out / name)
            continue
        tasks.append(Task(file=f, figures=figures, inputs_hash=digest))

    if tasks:
        from tqdm import tqdm

        bar = tqdm(total=len(tasks), file=err, disable=not show, unit="problem", dynamic_ncols=True,
                   desc="gearing-opt batch")
        try:
            outcomes: Iterable[Outcome] = (_run_dask(tasks, scheduler) if scheduler
                                           else _run_local(tasks, max(1, jobs)))
            for o in outcomes:
                report.timings.append({"file": o.file, "name": o.name, "ok": o.ok, **o.timings})
                if not (o.ok and o.files is not None and o.name is not None):
                    fail(o.file, o.name, o.message, o.traceback)
                elif seen.setdefault(o.name, o.file) != o.file:
                    fail(o.file, o.name, f"{o.file}: problem name \"{o.name}\" is already used by {seen[o.name]}; "
                                         "give each problem a distinct name")
                else:
                    t0 = time.perf_counter()
                    folder = place_files(o.files, out, o.name)
                    report.timings[-1]["write"] = time.perf_counter() - t0
                    report.solved.append(o.name)
                    rows[o.file] = _index_row(o.name, Path(o.file), "solved", folder)
                bar.update(1)
        finally:
            bar.close()
            bar = None
    report.rows = [r for r in rows.values() if r]
    if index:
        _write_index(out, report.rows)
    report.wall_s = time.perf_counter() - t_start
    report.preimport_s = PREIMPORT_S[0]
    return report
