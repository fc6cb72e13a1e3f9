"""What a result depends on: the problem file's bytes, the lift table it names, the package's code.

Standard library only, so the command line's cheap paths (``check``, the batch's bookkeeping) can
use it without pandas. :func:`inputs_hash` is what ``DIR/<name>/.inputs-hash`` records;
:func:`read_inputs` collects the same bytes to send to a Dask worker, which then needs no shared
file system (:mod:`gearing_opt.shell.batch`).
"""

from __future__ import annotations

import hashlib
import os
import tomllib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

from .safe_read import MAX_PROBLEM_BYTES, InputFileError, read_bytes

__all__ = ["Inputs", "code_digest", "inputs_hash", "peek_name", "read_inputs", "read_toml"]


@lru_cache(maxsize=1)
def code_digest() -> str:
    """SHA-256 over the package version and its own ``*.py`` and ``data/*.csv`` files."""
    from .. import __version__
    from .._paths import DATA_DIR

    h = hashlib.sha256(f"gearing-opt {__version__}\n".encode())
    pkg = Path(__file__).resolve().parent
    files = sorted(pkg.rglob("*.py")) + (sorted(DATA_DIR.glob("*.csv")) if DATA_DIR.is_dir() else [])
    for f in files:
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def read_toml(raw: bytes) -> dict[str, Any] | None:
    """The TOML document in ``raw``, or None when it is not one (not UTF-8, not TOML, nested too deeply
    for the parser). Never raises: the loader reports what is wrong with the file."""
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError, MemoryError, ValueError):
        return None


def _table_name(data: dict[str, Any] | None) -> str | None:
    """The one data file a problem names: ``[aero] table`` (a section's lift table) or ``[wing]
    stiffness_csv`` (a wing's stiffness table)."""
    for table_name, key in (("aero", "table"), ("wing", "stiffness_csv")):
        t = data.get(table_name) if isinstance(data, dict) else None
        value = t.get(key) if isinstance(t, dict) else None
        if isinstance(value, str) and value and "\0" not in value:
            return value
    return None


@dataclass(frozen=True)
class Inputs:
    """The bytes a problem's result depends on, and where they came from.

    Attributes
    ----------
    problem_path : absolute, normalised path of the problem file (no symbolic links resolved)
    problem : the file's bytes
    table_path : absolute, normalised path of the ``[aero] table`` file it names (as written, relative to the
                 problem file's folder, no links resolved), or None
    table : that file's bytes, or None when it names none or it cannot be read (the loader says why)
    """

    problem_path: str
    problem: bytes
    table_path: str | None = None
    table: bytes | None = None


def read_inputs(path: str | Path) -> Inputs:
    """Read a problem file and the table it names (:class:`~gearing_opt.files.safe_read.InputFileError` when the
    problem file cannot be read: the bounded reader of every loader)."""
    abs_path = os.path.normpath(os.path.abspath(path))
    raw = read_bytes(abs_path, MAX_PROBLEM_BYTES)
    name = _table_name(read_toml(raw))
    if name is None:
        return Inputs(abs_path, raw)
    tpath = os.path.normpath(os.path.join(os.path.dirname(abs_path), name))
    try:  # what the loader reads: the path with its links resolved
        data: bytes | None = read_bytes((Path(os.path.dirname(abs_path)) / name).resolve())
    except (InputFileError, OSError, ValueError, RuntimeError):  # RuntimeError: a link loop (Python 3.11)
        data = None
    return Inputs(abs_path, raw, tpath, data)


def inputs_hash(path: str | Path, inputs: Inputs | None = None) -> str:
    """SHA-256 of what a result depends on: the file's bytes, its ``[aero] table`` file's bytes
    (when it names one) and :func:`code_digest`."""
    got = inputs if inputs is not None else read_inputs(path)
    h = hashlib.sha256(code_digest().encode())
    h.update(len(got.problem).to_bytes(8, "little"))
    h.update(got.problem)
    if got.table_path is not None:
        h.update(b"table")
        h.update(got.table if got.table is not None else b"<missing>")
    return h.hexdigest()


def peek_name(path: str | Path, raw: bytes | None = None) -> str:
    """The problem's name without validating the file: ``name = ...`` if given, else the stem.
    Never raises on a file's contents (deep nesting, bad TOML); ``OSError`` when it cannot be read."""
    data = read_toml(raw if raw is not None else Path(path).read_bytes())
    if isinstance(data, dict) and isinstance(data.get("name"), str):
        return str(data["name"])
    return Path(path).stem
