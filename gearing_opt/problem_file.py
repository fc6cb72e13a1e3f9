"""Reading a problem file of any kind (te/le section, ``[[surface]]`` section, wing): bytes -> TOML dictionary,
with every fault of the file itself (unreadable path, NUL byte, symbolic-link loop, not a regular file, larger
than :data:`~gearing_opt.input_file.MAX_PROBLEM_BYTES`, empty, not UTF-8, not TOML, nested too deeply, a
4300-digit integer) as one :class:`~gearing_opt.schema.ProblemError` line naming the file
and what to do. Written once for the three loaders.
"""

from __future__ import annotations

import difflib
import tomllib
from pathlib import Path
from collections.abc import Collection, Mapping
from typing import Any

from . import schema as S
from .input_file import MAX_PROBLEM_BYTES, InputFileError, os_reason, read_bytes
from .schema import ProblemError

__all__ = ["read_problem_file", "path_problem", "check_tables", "usable_tables", "TableReader"]

#: one phrase for an operating-system error on a path and what to do (the input reader's, one definition)
path_problem = os_reason


def read_problem_file(path: str | Path) -> tuple[dict[str, Any], str, Path]:
    """``(data, file, path)``: the parsed TOML of a problem file, the name to show in messages (escaped and
    shortened) and the path; :class:`ProblemError` (one line) on a fault of the file itself."""
    file = S.fmt_key(path, S.MAX_PATH_ECHO)
    try:
        path = Path(path)
        raw = read_bytes(path, MAX_PROBLEM_BYTES)
    except InputFileError as exc:
        raise ProblemError(f"{file}: {exc}", file=file) from None
    if not raw.strip():
        raise ProblemError(f"{file}: the file is empty (a problem needs at least [section] or [wing], and "
                           "[schedule])", file=file)
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise ProblemError(f"{file}: not UTF-8 text", file=file) from None
    except tomllib.TOMLDecodeError as exc:
        raise ProblemError(f"{file}: not valid TOML: {S.fmt_key(exc, S.MAX_PATH_ECHO)}", file=file) from None
    except RecursionError:
        raise ProblemError(f"{file}: not usable TOML: arrays or inline tables nested too deeply (a problem file "
                           "needs at most 2 levels)", file=file) from None
    except ValueError as exc:  # an integer of more than 4300 digits: int() refuses to convert it
        what = ("an integer with more than 4300 digits (no value of a problem needs that many)"
                if "digits" in str(exc) else S.fmt_key(exc, S.MAX_PATH_ECHO))
        raise ProblemError(f"{file}: not usable TOML: {what}", file=file) from None
    return data, file, path


def check_tables(data: Mapping[str, Any], file: str, top: Collection[str], tables: Collection[str],
                 arrays: Collection[str] = ("surface",)) -> None:
    """Every top-level name of a parsed file is a known key (``top``) or a known table (``tables``, the nearest
    one suggested), and every table is a table (``arrays``: arrays of tables such as ``[[surface]]``);
    one :class:`ProblemError` with a line for each that is not (unknown names first)."""
    found: list[ProblemError] = []
    for key, value in data.items():
        if key in top:
            continue
        if key not in tables:
            near = difflib.get_close_matches(key, list(tables), n=1, cutoff=0.5)
            hint = f" (did you mean '{near[0]}'?)" if near else f" (valid tables: {', '.join(tables)})"
            found.append(ProblemError(f"{file}: unknown table [{key}]{hint}", file=file, table="", key=key))
        elif key not in arrays and not isinstance(value, dict):
            found.append(ProblemError(f"{file}: '{key}' must be a table ([{key}])", file=file, table=key))
    if found:
        raise S.ordered_error(found)


def usable_tables(data: Mapping[str, Any], tables: Collection[str], arrays: Collection[str] = ("surface",)
                  ) -> dict[str, Any]:
    """The tables of ``data`` that can be read: a table that is absent reads as ``{}``, one that is not a
    table is left out (:func:`check_tables` reports it); an array (``arrays``) is passed on as given when
    present (its reader checks it)."""
    out: dict[str, Any] = {}
    for t in tables:
        if t in arrays:
            if t in data:
                out[t] = data[t]
        elif isinstance(data.get(t, {}), dict):
            out[t] = data.get(t, {})
    return out


class TableReader:
    """Reads the tables of one file into a :class:`~gearing_opt.schema.Collector` (the ``[[surface]]`` and wing
    loaders): ``reader(name, fields)`` is the table's values, or None where it failed, is unusable or is a
    required table (``required``) the file lacks (``check_tables`` reports that); ``reader.top(fields)`` the
    top-level keys."""

    def __init__(self, col: S.Collector, data: Mapping[str, Any], tables: Collection[str], required: Collection[str],
                 file: str) -> None:
        self.col, self.data, self.file, self.required = col, data, file, tuple(required)
        self.raw = usable_tables(data, tables)

    def __call__(self, name: str, fields: Mapping[str, S.Field], **kw: Any) -> dict[str, Any] | None:
        if name not in self.raw or (name in self.required and name not in self.data):
            return None
        result: dict[str, Any] | None = self.col.stage(S.read_table, self.raw[name], fields, file=self.file,
                                                       table=name, **kw)
        return result

    def top(self, fields: Mapping[str, S.Field]) -> dict[str, Any] | None:
        result: dict[str, Any] | None = self.col.stage(
            S.read_table, {k: v for k, v in self.data.items() if k in fields}, fields, file=self.file, table="")
        return result
