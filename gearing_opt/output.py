"""Write a result to ``DIR/<name>/``, whole or not at all.

A result is first *rendered* to a mapping ``{relative path: bytes}`` (:func:`render_result`; pure,
so batch workers on other machines can do it and send the bytes back), then *placed*
(:func:`place_files`): written to a temporary folder inside ``DIR`` and renamed into place, the old
folder moved aside first and removed after. A run killed at any moment leaves either the old
complete folder, the new complete folder, or nothing under ``DIR/<name>`` -- never a partial one
(stale ``DIR/.tmp-*`` folders of dead runs are removed by the next batch).

Determinism: CSVs use a fixed float format (``%.10g``) and ``\\n`` line ends; ``summary.json`` has
sorted keys and floats rounded to 10 significant digits, non-finite floats written as the strings
``"inf"``, ``"-inf"``, ``"nan"``; ``report.md`` carries no timings; PNGs carry no time stamp. Only
the solve time in ``summary.json`` differs between two runs of the same input (the contract puts it
there); every other file has the same bytes.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import uuid
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping

import pandas as pd

from .jsonutil import to_jsonable
from .optimise.assemble import package_versions
from .optimise.result import BASELINE_COLUMNS, SCHEDULE_COLUMNS

if TYPE_CHECKING:
    from .optimise.result import Result

__all__ = [
    "SCHEDULE_COLUMNS",
    "BASELINE_COLUMNS",
    "FLOAT_FORMAT",
    "HASH_FILE",
    "render_result",
    "place_files",
    "write_result",
    "to_json",
    "csv_bytes",
]

FLOAT_FORMAT = "%.10g"
#: file in each result folder: the hash of the problem's inputs (see :mod:`gearing_opt.batch`)
HASH_FILE = ".inputs-hash"
_TMP_PREFIX = ".tmp-"
_OLD_PREFIX = ".old-"


def _ordered(df: pd.DataFrame, first: tuple[str, ...]) -> pd.DataFrame:
    cols = [c for c in first if c in df.columns] + [c for c in df.columns if c not in first]
    return df.loc[:, cols]


def csv_bytes(df: pd.DataFrame, first: tuple[str, ...] = ()) -> bytes:
    """A frame as CSV bytes: contract columns first, ``%.10g`` floats, empty cells for NaN."""
    text = _ordered(df, first).to_csv(index=False, float_format=FLOAT_FORMAT, lineterminator="\n")
    return text.encode("utf-8")


def to_json(value: Any) -> bytes:
    """Deterministic JSON bytes (sorted keys, rounded floats, 2-space indent, final newline)."""
    return (json.dumps(to_jsonable(value, 10), sort_keys=True, indent=2, allow_nan=False) + "\n").encode("utf-8")


def render_result(result: "Result", figures: bool = True, timings: dict[str, float] | None = None
                  ) -> dict[str, bytes]:
    """Every file of a result folder as ``{relative path: bytes}`` (nothing is written).

    Parameters
    ----------
    result : Result   a solved problem (``problem``, ``schedule``, ``baselines``, ``scenarios``, ``summary``)
    figures : bool    draw ``figures/*.png`` (matplotlib is imported only then)
    timings : dict, optional   receives the seconds spent on ``tables`` and ``figures``
    """
    import time

    from .report import derived_numbers, gain_rows, report_markdown

    t0 = time.perf_counter()

    problem = result.problem
    schedule = result.schedule
    baselines = result.baselines
    scenarios = result.scenarios
    files: dict[str, bytes] = {
        "schedule.csv": csv_bytes(schedule, SCHEDULE_COLUMNS),
        "baselines.csv": csv_bytes(baselines, BASELINE_COLUMNS),
    }
    if scenarios is not None:
        files["scenarios.csv"] = csv_bytes(scenarios, ("scenario",) + SCHEDULE_COLUMNS)

    summary = dict(result.summary)
    derived = derived_numbers(problem, summary)
    gains = gain_rows(problem, schedule, baselines)
    summary.setdefault("name", problem.name)
    summary.setdefault("objective", problem.schedule.objective)
    summary.setdefault("versions", package_versions())
    for f in dataclasses.fields(derived):
        summary.setdefault(f.name, getattr(derived, f.name))
    summary["gains"] = [dataclasses.asdict(g) for g in gains]
    summary["status_counts"] = {k: int(v) for k, v in schedule["status"].astype(str).value_counts().items()}
    files["summary.json"] = to_json(summary)

    captions: list[tuple[str, str]] = []
    t1 = time.perf_counter()
    if figures:
        from .report.figures import render_figures

        for name, (caption, png) in render_figures(problem, schedule, baselines, scenarios, derived).items():
            files[f"figures/{name}"] = png
            captions.append((name, caption))
    t2 = time.perf_counter()
    files["report.md"] = report_markdown(problem, summary, schedule, derived, gains, captions).encode("utf-8")
    if timings is not None:
        timings["tables"] = (t1 - t0) + (time.perf_counter() - t2)
        timings["figures"] = t2 - t1
    return files


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_temporaries(out_dir: str | Path) -> list[Path]:
    """Remove ``DIR/.tmp-<pid>-*`` and ``DIR/.old-<pid>-*`` folders whose process is gone."""
    removed: list[Path] = []
    out = Path(out_dir)
    if not out.is_dir():
        return removed
    for p in out.iterdir():
        if not (p.name.startswith(_TMP_PREFIX) or p.name.startswith(_OLD_PREFIX)) or not p.is_dir():
            continue
        try:
            pid = int(p.name.split("-")[1])
        except (IndexError, ValueError):
            continue
        if not _pid_alive(pid):
            shutil.rmtree(p, ignore_errors=True)
            removed.append(p)
    return removed


def place_files(files: Mapping[str, bytes], out_dir: str | Path, name: str) -> Path:
    """Write ``files`` as the folder ``out_dir/name``, atomically replacing any old one.

    Returns
    -------
    Path   the result folder
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    final = out / name
    tag = f"{os.getpid()}-{uuid.uuid4().hex[:8]}-{name}"
    tmp = out / f"{_TMP_PREFIX}{tag}"
    tmp.mkdir()
    try:
        for rel, data in files.items():
            path = tmp / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            with open(path, "wb") as fh:
                fh.write(data)
        old = None
        if final.exists():
            old = out / f"{_OLD_PREFIX}{tag}"
            os.rename(final, old)
        os.rename(tmp, final)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
    return final


def write_result(result: "Result", out_dir: str | Path, figures: bool = True, *,
                 inputs_hash: str | None = None) -> Path:
    """Write ``out_dir/<problem name>/`` whole or not at all.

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
    files = render_result(result, figures=figures)
    if inputs_hash is None and result.problem.path is not None and Path(result.problem.path).is_file():
        from .batch import inputs_hash as _hash

        inputs_hash = _hash(result.problem.path)
    if inputs_hash is not None:
        files[HASH_FILE] = hash_record(inputs_hash, figures)
    return place_files(files, out_dir, result.problem.name)


def hash_record(inputs_hash: str, figures: bool) -> bytes:
    """Contents of ``.inputs-hash``: the hash and whether figures were drawn."""
    return to_json({"inputs": inputs_hash, "figures": bool(figures)})
