"""Write a result to ``DIR/<name>/``, whole or not at all.

A result is first *rendered* to a mapping ``{relative path: bytes}`` (:func:`render_result`; pure,
so batch workers on other machines can do it and send the bytes back), then *placed*
(:func:`place_files`): written to a temporary folder inside ``DIR`` and renamed into place, the old
folder moved aside first and removed after. A run killed at any moment leaves either the old
complete folder, the new complete folder, or nothing under ``DIR/<name>`` -- never a partial one
(stale ``DIR/.tmp-*`` folders of dead runs are removed by the next batch).

Concurrent writers of one result (two batches with the same ``--out``) are serialised by an
exclusive ``flock`` on the ``DIR`` folder itself, held only for the two renames; every file and
folder is ``fsync``ed before the rename, so a power cut cannot leave an empty folder that looks
complete.

Determinism: CSVs use a fixed float format (``%.10g``, written by :func:`csv_bytes` from a
:class:`~gearing_opt.table.Table` or a DataFrame, byte for byte what pandas' ``to_csv(float_format="%.10g")``
writes, about twice as fast; a te/le result's tables are written without importing pandas) and ``\\n`` line ends; ``summary.json`` has
sorted keys and floats rounded to 10 significant digits, non-finite floats written as the strings
``"inf"``, ``"-inf"``, ``"nan"``; ``report.md`` carries no timings; PNGs carry no time stamp. Only
the solve time in ``summary.json`` differs between two runs of the same input (the contract puts it
there); every other file has the same bytes.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import io
import json
import math
import os
import shutil
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Iterator, Mapping, TypeVar

from ..jsonutil import to_jsonable
from ..optimise.result import BASELINE_COLUMNS, SCHEDULE_COLUMNS
from ..table import Table, as_table

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no lock between concurrent writers
    fcntl = None  # type: ignore[assignment]

if TYPE_CHECKING:
    import numpy as np
    import pandas as pd

    from ..optimise.result import Result
    from ..optimise.surfaces.schedule import SurfacesResult
    from ..report.tables import DerivedNumbers, GainRow

# pandas, numpy and the report modules are imported where they are used: a batch whose results are all up to date,
# and the placing of files, need none of them

__all__ = ["SCHEDULE_COLUMNS", "BASELINE_COLUMNS", "FLOAT_FORMAT", "HASH_FILE", "render_result", "result_tables",
           "result_summary", "place_files", "write_result", "to_json", "csv_bytes", "hash_record",
           "remove_stale_temporaries", "write_file_atomic", "render_surfaces_result", "write_surfaces_result",
           "surfaces_tables", "surfaces_summary_dict", "render_files", "place_result"]

FLOAT_FORMAT = "%.10g"
#: file in each result folder: the hash of the problem's inputs (see :mod:`gearing_opt.shell.batch`)
HASH_FILE = ".inputs-hash"
_TMP_PREFIX = ".tmp-"
_OLD_PREFIX = ".old-"


_Frame = TypeVar("_Frame", "pd.DataFrame", Table)


def _ordered(df: _Frame, first: tuple[str, ...]) -> _Frame:
    cols = [c for c in first if c in df.columns] + [c for c in df.columns if c not in first]
    return df.select(cols) if isinstance(df, Table) else df.loc[:, cols]


def _column_text(col: "pd.Series | np.ndarray") -> list[str] | None:
    """One column's cells (a Series or a Table's array) as pandas' ``to_csv(float_format=FLOAT_FORMAT,
    na_rep="")`` writes them, or None for a dtype this writer does not handle (the caller then uses pandas)."""
    import numpy as np

    dtype = col.dtype
    kind = dtype.kind
    if kind == "f" and isinstance(dtype, np.dtype):
        arr = np.asarray(col)
        fmt = FLOAT_FORMAT
        text = [fmt % v for v in arr.tolist()]
        if np.isnan(arr).any():
            for i in np.flatnonzero(np.isnan(arr)).tolist():
                text[i] = ""
        return text
    if kind in "iu" and isinstance(dtype, np.dtype):
        return [str(v) for v in np.asarray(col).tolist()]
    if kind == "b" and isinstance(dtype, np.dtype):
        return ["True" if v else "False" for v in np.asarray(col).tolist()]
    if dtype == object or (not isinstance(dtype, np.dtype) and type(dtype).__name__ == "StringDtype"):
        text = []
        for v in col.tolist():
            if isinstance(v, str):
                text.append(v)
            elif v is None or (isinstance(v, float) and math.isnan(v)):
                text.append("")
            else:
                return None
        return text
    return None


def csv_bytes(df: "pd.DataFrame | Table", first: tuple[str, ...] = ()) -> bytes:
    """A frame or a :class:`~gearing_opt.table.Table` as CSV bytes: contract columns first, ``%.10g`` floats,
    empty cells for NaN.

    The same bytes as ``df.to_csv(index=False, float_format="%.10g", lineterminator="\\n")`` (pandas
    is used for a column of another dtype, or with repeated column names), written by the
    ``csv`` module from per-column text.
    """
    names = [c for c in first if c in df.columns] + [c for c in df.columns if c not in first]
    cols = [_column_text(df[c]) for c in names] if names and len(set(names)) == len(names) else [None]
    if any(c is None for c in cols):
        if isinstance(df, Table):
            df = df.frame()
        text = _ordered(df, first).to_csv(index=False, float_format=FLOAT_FORMAT, lineterminator="\n")
        return text.encode("utf-8")
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([str(c) for c in names])
    w.writerows(zip(*cols))
    return buf.getvalue().encode("utf-8")


def to_json(value: Any) -> bytes:
    """Deterministic JSON bytes (sorted keys, rounded floats, 2-space indent, final newline)."""
    return (json.dumps(to_jsonable(value, 10), sort_keys=True, indent=2, allow_nan=False) + "\n").encode("utf-8")


def _table(result: "Result", name: str) -> Table | None:
    """The result's table ``name`` (:meth:`~gearing_opt.optimise.result.Result.table`; of anything with the
    DataFrame attributes, e.g. a :class:`~gearing_opt.shell.api.Solution`, read through)."""
    if hasattr(result, "table"):
        return result.table(name)
    frame = getattr(result, name)
    return None if frame is None else as_table(frame)


def result_tables(result: "Result") -> dict[str, Table]:
    """The CSV tables of a te/le result folder, file name -> :class:`~gearing_opt.table.Table` (columns in the
    written order; no pandas where the result's tables are Tables):
    ``schedule.csv`` (the schedule with the per-surface columns appended,
    :func:`~gearing_opt.report.surface_columns.with_shorthand_surface_columns`), ``baselines.csv`` and for a robust
    result ``scenarios.csv``; ``reliance.csv`` where :func:`~gearing_opt.model.reliance.reliance` applies (the
    binding points' response under a q error and the other derivative set). The writer and the Python API
    (:mod:`gearing_opt.shell.api`, as DataFrames) both take their tables from here."""
    from ..model.reliance import reliance
    from ..report.surface_columns import with_shorthand_surface_columns

    schedule, baselines, scenarios = (_table(result, k) for k in ("schedule", "baselines", "scenarios"))
    assert schedule is not None and baselines is not None
    tables = {"schedule.csv": _ordered(with_shorthand_surface_columns(schedule), SCHEDULE_COLUMNS),
              "baselines.csv": _ordered(baselines, BASELINE_COLUMNS)}
    if scenarios is not None:
        tables["scenarios.csv"] = _ordered(with_shorthand_surface_columns(scenarios),
                                           ("scenario",) + SCHEDULE_COLUMNS)
    rel = reliance(result.problem, schedule)
    if rel is not None and rel.columns["lambda"].size:
        tables["reliance.csv"] = Table(rel.columns)
    return tables


def _summary_parts(result: "Result") -> tuple[dict[str, Any], "DerivedNumbers", list["GainRow"]]:
    from ..optimise.assemble import package_versions
    from ..report import derived_numbers, gain_rows, section_summary_entries
    from ..report.document import count

    problem, schedule, baselines = result.problem, _table(result, "schedule"), _table(result, "baselines")
    assert schedule is not None
    summary = dict(result.summary)
    derived = derived_numbers(problem, summary)
    gains = gain_rows(problem, schedule, baselines)
    summary.setdefault("name", problem.name)
    summary.setdefault("objective", problem.schedule.objective)
    summary.setdefault("versions", package_versions())
    for f in dataclasses.fields(derived):
        summary.setdefault(f.name, getattr(derived, f.name))
    summary["gains"] = [dataclasses.asdict(g) for g in gains]
    summary["status_counts"] = count(str(v) for v in schedule["status"].tolist())
    summary.update(section_summary_entries(problem, summary, schedule, gains))
    return summary, derived, gains


def result_summary(result: "Result") -> dict[str, Any]:
    """What ``summary.json`` of a te/le result holds (the solver's summary, the derived numbers, the gains and
    the status counts; non-finite floats as floats)."""
    return _summary_parts(result)[0]


def render_files(tables: Mapping[str, "pd.DataFrame | Table"], summary: Mapping[str, Any],
                 draw: Callable[[], Mapping[str, tuple[str, bytes]]] | None,
                 report: Callable[[list[tuple[str, str]]], str], timings: dict[str, float] | None = None,
                 since: float | None = None) -> dict[str, bytes]:
    """A result folder's files as ``{relative path: bytes}``, in the order every kind writes them: the tables
    (:func:`csv_bytes`), ``summary.json`` (:func:`to_json`), ``figures/<name>`` from ``draw()`` (``{name: (caption,
    png)}``; None: no figures) and ``report.md`` from ``report(captions)``; ``timings`` receives the seconds
    spent on ``tables`` (from ``since``, where the caller started building them) and ``figures``."""
    t0 = time.perf_counter() if since is None else since
    files: dict[str, bytes] = {name: csv_bytes(df) for name, df in tables.items()}
    files["summary.json"] = to_json(summary)
    captions: list[tuple[str, str]] = []
    t1 = time.perf_counter()
    for name, (caption, png) in (draw() if draw is not None else {}).items():
        files[f"figures/{name}"] = png
        captions.append((name, caption))
    t2 = time.perf_counter()
    files["report.md"] = report(captions).encode("utf-8")
    if timings is not None:
        timings["tables"] = (t1 - t0) + (time.perf_counter() - t2)
        timings["figures"] = t2 - t1
    return files


def render_result(result: "Result", figures: bool = True, timings: dict[str, float] | None = None
                  ) -> dict[str, bytes]:
    """Every file of a result folder as ``{relative path: bytes}`` (nothing is written).

    Parameters
    ----------
    result : Result   a solved problem (``problem``, ``schedule``, ``baselines``, ``scenarios``, ``summary``)
    figures : bool    draw ``figures/*.png`` (matplotlib is imported only then)
    timings : dict, optional   receives the seconds spent on ``tables`` and ``figures``
    """
    from ..report import report_markdown

    t0 = time.perf_counter()
    problem, schedule = result.problem, _table(result, "schedule")
    assert schedule is not None
    tables = result_tables(result)
    summary, derived, gains = _summary_parts(result)

    def draw() -> Mapping[str, tuple[str, bytes]]:  # the figures take DataFrames (pandas only with figures)
        from ..report.figures.section import render_figures

        return render_figures(problem, result.schedule, result.baselines, result.scenarios, derived, summary=summary)

    return render_files(tables, summary, draw if figures else None,
                        lambda captions: report_markdown(problem, summary, schedule, derived, gains, captions),
                        timings, t0)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_temporaries(out_dir: str | Path) -> list[Path]:
    """Remove ``DIR/.tmp-<pid>-*`` and ``DIR/.old-<pid>-*`` folders and files whose process is gone."""
    removed: list[Path] = []
    out = Path(out_dir)
    if not out.is_dir():
        return removed
    for p in out.iterdir():
        if not (p.name.startswith(_TMP_PREFIX) or p.name.startswith(_OLD_PREFIX)):
            continue
        try:
            pid = int(p.name.split("-")[1])
        except (IndexError, ValueError):
            continue
        if not _pid_alive(pid):
            _remove(p)
            removed.append(p)
    return removed


def _write_synced(path: Path, data: bytes) -> None:
    """Create ``path`` (it must not exist), write all of ``data`` and ``fsync`` it."""
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise TypeError(f"{path.name}: file contents must be bytes, got {type(data).__name__}")
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view):]
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_dir(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    except OSError:  # some file systems cannot sync a folder; the data files are synced
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def _locked(folder: Path) -> Iterator[None]:
    """An exclusive ``flock`` on ``folder`` (no lock file is left behind), released on exit."""
    if fcntl is None:  # pragma: no cover
        yield
        return
    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # releases the lock


def _tag() -> str:
    return f"{os.getpid()}-{os.urandom(6).hex()}"  # 12 random hex digits (no uuid import: ~5 ms)


def write_file_atomic(path: str | Path, data: bytes) -> None:
    """Write one file whole or not at all: a synced temporary file in the same folder, renamed over ``path``."""
    target = Path(path)
    tmp = target.parent / f"{_TMP_PREFIX}{_tag()}"
    try:
        _write_synced(tmp, data)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    _fsync_dir(target.parent)


def place_files(files: Mapping[str, bytes], out_dir: str | Path, name: str) -> Path:
    """Write ``files`` as the folder ``out_dir/name``, atomically replacing any old one.

    The files go to ``out_dir/.tmp-<pid>-<random>/`` (a short name, whatever the length of ``name``)
    and are synced; then, holding an exclusive lock on ``out_dir`` so that concurrent writers of the
    same name take turns, an old folder is renamed aside and the new one renamed into place. On any
    error (disk full, file-size limit, read-only folder) the temporary folder is removed, the old
    folder stays, and the ``OSError`` is raised for the caller to report.

    Returns
    -------
    Path   the result folder
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    final = out / name
    tag = _tag()
    tmp = out / f"{_TMP_PREFIX}{tag}"
    old: Path | None = None
    tmp.mkdir()
    try:
        folders = {tmp}
        for rel, data in files.items():
            path = tmp / rel
            if path.parent not in folders:
                path.parent.mkdir(parents=True, exist_ok=True)
                folders.add(path.parent)
            _write_synced(path, data)
        for folder in sorted(folders, key=lambda p: len(p.parts), reverse=True):
            _fsync_dir(folder)
        with _locked(out):
            if os.path.lexists(final):
                old = out / f"{_OLD_PREFIX}{tag}"
                os.rename(final, old)
            try:
                os.rename(tmp, final)
            except BaseException:
                if old is not None and not os.path.lexists(final):
                    os.rename(old, final)  # put the old result back
                    old = None
                raise
        _fsync_dir(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if old is not None:
        _remove(old)
    return final


def _remove(path: Path) -> None:
    """Remove a folder (not one a symbolic link points at) or a file, quietly."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        with contextlib.suppress(OSError):
            path.unlink()


def write_result(result: "Result", out_dir: str | Path, figures: bool = True, *,
                 inputs_hash: str | None = None) -> Path:
    """Write ``out_dir/<problem name>/`` whole or not at all (:func:`place_result`).

    Parameters
    ----------
    result : Result
    out_dir : path       the parent folder (created if missing)
    figures : bool       also write ``figures/*.png`` (``False``: tables and report only)
    inputs_hash : str, optional   recorded in ``.inputs-hash`` so a batch can skip up-to-date results;
                         computed from the problem file when not given

    Returns
    -------
    Path   ``out_dir/<name>``
    """
    return place_result(render_result(result, figures=figures), result.problem, out_dir, figures,
                        inputs_hash=inputs_hash)


def place_result(files: dict[str, bytes], problem: Any, out_dir: str | Path, figures: bool, *,
                 inputs_hash: str | None = None) -> Path:
    """Place a rendered result folder as ``out_dir/<problem.name>`` (:func:`place_files`) with its
    ``.inputs-hash``: ``inputs_hash``, else the hash of the problem's file (``path`` or ``file``) while that file
    is still there (none otherwise)."""
    source = getattr(problem, "path", None) or getattr(problem, "file", None)
    if inputs_hash is None and source is not None and Path(source).is_file():
        from ..files.inputs import inputs_hash as hash_of

        inputs_hash = hash_of(source)
    if inputs_hash is not None:
        files[HASH_FILE] = hash_record(inputs_hash, figures)
    return place_files(files, out_dir, problem.name)


def hash_record(inputs_hash: str, figures: bool) -> bytes:
    """Contents of ``.inputs-hash``: the hash and whether figures were drawn."""
    return to_json({"inputs": inputs_hash, "figures": bool(figures)})


def surfaces_tables(result: "SurfacesResult") -> dict[str, pd.DataFrame]:
    """The CSV tables of an n-surface result folder, file name -> frame (columns in the written order):
    ``schedule.csv`` (:func:`gearing_opt.report.surface_columns.surfaces_schedule_frame`), when the result has
    baselines ``baselines.csv`` (:func:`~gearing_opt.report.surface_columns.surfaces_baselines_frame`) and for
    robust-max-lift ``scenarios.csv`` (:func:`~gearing_opt.report.surface_columns.surfaces_scenarios_frame`). The
    writer and the Python API (:mod:`gearing_opt.shell.api`) both take their tables from here."""
    from ..report.surface_columns import (BASELINES_FIRST_COLUMNS, SURFACES_FIRST_COLUMNS, surfaces_baselines_frame,
                                          surfaces_scenarios_frame, surfaces_schedule_frame)

    tables = {"schedule.csv": _ordered(surfaces_schedule_frame(result), SURFACES_FIRST_COLUMNS)}
    if result.baselines:
        tables["baselines.csv"] = _ordered(surfaces_baselines_frame(result), BASELINES_FIRST_COLUMNS)
    if result.scenarios:
        tables["scenarios.csv"] = _ordered(surfaces_scenarios_frame(result), ("scenario", *SURFACES_FIRST_COLUMNS))
    return tables


def surfaces_summary_dict(result: "SurfacesResult") -> dict[str, Any]:
    """``summary.json`` of an n-surface result (:func:`gearing_opt.report.surfaces.surfaces_summary`
    and the package versions)."""
    from ..optimise.assemble import package_versions
    from ..report.surfaces import surfaces_summary

    summary = surfaces_summary(result)
    summary["versions"] = package_versions()
    return summary


def render_surfaces_result(result: "SurfacesResult", figures: bool = True) -> dict[str, bytes]:
    """Every file of an n-surface result folder (``[[surface]]`` problems) as ``{relative path: bytes}``:
    the tables of :func:`surfaces_tables`, ``summary.json``, ``report.md`` and, with ``figures``,
    ``figures/lift.png, deflections.png, gearings.png, limits.png``."""
    from ..report.surfaces import surfaces_landmarks, surfaces_report_markdown

    tables = surfaces_tables(result)
    schedule = tables["schedule.csv"]

    def draw() -> Mapping[str, tuple[str, bytes]]:
        from ..report.figures.section import render_surfaces_figures

        return render_surfaces_figures(result.problem, schedule, surfaces_landmarks(result),
                                       tables.get("baselines.csv"))

    return render_files(tables, surfaces_summary_dict(result), draw if figures else None,
                        lambda captions: surfaces_report_markdown(result, schedule, captions))


def write_surfaces_result(result: "SurfacesResult", out_dir: str | Path, figures: bool = True) -> Path:
    """Write ``out_dir/<problem name>/`` of an n-surface result whole or not at all (:func:`place_files`)."""
    return place_files(render_surfaces_result(result, figures=figures), out_dir, result.problem.name)
