"""Reading a problem file of any kind (te/le section, ``[[surface]]`` section, wing): bytes -> TOML dictionary,
with every fault of the file itself (unreadable path, NUL byte, symbolic-link loop, not a regular file, larger
than :data:`~gearing_opt.files.safe_read.MAX_PROBLEM_BYTES`, empty, not UTF-8, not TOML, nested too deeply, a
4300-digit integer) as one :class:`~gearing_opt.files.schema.ProblemError` line naming the file
and what to do. Written once for the three loaders.
"""

from __future__ import annotations

import copy
import difflib
import tomllib
from pathlib import Path
from collections.abc import Collection, Mapping
from typing import Any

from . import schema as S
from .safe_read import MAX_PROBLEM_BYTES, InputFileError, os_reason, read_bytes
from .schema import ProblemError

__all__ = ["read_problem_file", "path_problem", "check_tables", "TableReader", "changed_tables"]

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
                 required: Collection[str] = (), arrays: Collection[str] = ("surface",),
                 missing: Mapping[str, str] | None = None) -> None:
    """Every top-level name of a parsed file is a known key (``top``) or a known table (``tables``, the nearest
    name suggested), every table is a table (``arrays``: arrays of tables such as ``[[surface]]``) and every
    ``required`` table is there (``missing``: table -> what its absence says instead of "missing table [t]");
    one :class:`ProblemError` with a line for each that is not (unknown names first)."""
    found: list[ProblemError] = []
    for key, value in data.items():
        if key in top:
            continue
        if key not in tables:
            near = difflib.get_close_matches(str(key), list(tables) + list(top), n=1, cutoff=0.5)
            what = f"unknown table [{S.fmt_key(key)}]" if isinstance(value, dict) else f"unknown key '{S.fmt_key(key)}'"
            hint = f" (did you mean '{near[0]}'?)" if near else f" (valid tables: {', '.join(tables)})"
            found.append(ProblemError(f"{file}: {what}{hint}", file=file, table="", key=str(key)))
        elif key not in arrays and not isinstance(value, dict):
            found.append(ProblemError(f"{file}: '{key}' must be a table ([{key}])", file=file, table=key))
    found += [ProblemError(f"{file}: " + (missing or {}).get(t, f"missing table [{t}]"), file=file, table=t)
              for t in required if t not in data]
    if found:
        raise S.ordered_error(found)


class TableReader:
    """Reads the tables of one file of any kind into a :class:`~gearing_opt.files.schema.Collector`: made, it checks
    the file's top level (:func:`check_tables`); ``reader(name, fields)`` is a table's values (``aliases``: table ->
    its other key names, :func:`~gearing_opt.files.schema.read_table`), or None where it failed, is unusable or is a
    required table the file lacks; ``reader.top()`` the top-level keys (``top``: their fields)."""

    def __init__(self, col: S.Collector, data: Mapping[str, Any], file: str, *, top: Mapping[str, S.Field],
                 tables: Collection[str], required: Collection[str],
                 aliases: Mapping[str, Mapping[str, str]] | None = None, missing: Mapping[str, str] | None = None
                 ) -> None:
        self.col, self.data, self.file, self.required = col, data, file, tuple(required)
        self.fields, self.aliases = top, aliases or {}
        col.stage(check_tables, data, file, top, tables, required, missing=missing)
        # the tables that can be read: one absent reads as {}, one that is not a table is left out (reported above);
        # the [[surface]] array is passed on as given when present (its reader checks it)
        self.raw = {t: data.get(t, {}) for t in tables if t != "surface" and isinstance(data.get(t, {}), dict)}
        self.raw |= {"surface": data["surface"]} if "surface" in tables and "surface" in data else {}

    def __call__(self, name: str, fields: Mapping[str, S.Field], **kw: Any) -> dict[str, Any] | None:
        if name not in self.raw or (name in self.required and name not in self.data):
            return None
        result: dict[str, Any] | None = self.col.stage(S.read_table, self.raw[name], fields, file=self.file,
                                                       table=name, aliases=self.aliases.get(name), **kw)
        return result

    def top(self) -> dict[str, Any] | None:
        result: dict[str, Any] | None = self.col.stage(
            S.read_table, {k: v for k, v in self.data.items() if k in self.fields}, self.fields, file=self.file,
            table="")
        return result


def changed_tables(data: Mapping[str, Any], changes: Mapping[str, Any], *, tables: Collection[str],
                   grid: Collection[str], name: str | None = None, description: str | None = None,
                   arrays: Collection[str] = ("surface",)) -> dict[str, Any]:
    """A copy of a problem's tables ``data`` with ``changes`` (table -> {key: value}) applied, for
    ``go.replace_problem`` (the caller re-validates the result with the kind's loader).

    A value ``None`` removes the key (its default applies again). Giving one key of ``grid`` in
    ``[schedule]`` (the schedule variable's range: ``lambda``, ``velocity_m_s`` ...) removes the others. An array of
    tables (``arrays``: ``[[surface]]``) takes a list (the new tables) or a mapping surface name -> {key: value}.

    Raises
    ------
    ProblemError   one line: an unknown table (naming the valid ones), a change that is not a mapping, a surface
                   name the problem does not have (naming those it has)
    """
    out = copy.deepcopy(dict(data))
    if name is not None:
        out["name"] = name
    if description is not None:
        out["description"] = description
    for table, change in changes.items():
        if table not in tables:
            near = difflib.get_close_matches(table, list(tables), n=1, cutoff=0.5)
            hint = f"did you mean '{near[0]}'? " if near else ""
            raise ProblemError(f"replace_problem: unknown table '{S.fmt_key(table)}' ({hint}valid tables: "
                               f"{', '.join(tables)})", table=table)
        if table in arrays and isinstance(change, list):
            out[table] = copy.deepcopy(change)
            continue
        if not isinstance(change, Mapping):
            allowed = "a list of tables or a mapping of names to changes" if table in arrays else \
                "a mapping of keys to values"
            raise ProblemError(f"replace_problem: {table} must be {allowed}, got {type(change).__name__}",
                               table=table)
        if table in arrays:
            entries = out.get(table)
            named = {e.get("name"): e for e in (entries if isinstance(entries, list) else []) if isinstance(e, dict)}
            for entry_name, entry_change in change.items():
                if entry_name not in named:
                    raise ProblemError(f"replace_problem: {table} has no entry named '{S.fmt_key(entry_name)}' "
                                       f"(names: {', '.join(str(n) for n in named)})", table=table)
                if not isinstance(entry_change, Mapping):
                    raise ProblemError(f"replace_problem: {table} '{entry_name}' must be a mapping of keys to "
                                       f"values, got {type(entry_change).__name__}", table=table)
                _apply(named[entry_name], entry_change, ())
            continue
        target = out.setdefault(table, {})
        _apply(target, change, grid if table == "schedule" else ())
    return out


def _apply(target: dict[str, Any], change: Mapping[str, Any], grid: Collection[str]) -> None:
    if any(k in change for k in grid):
        for k in grid:
            target.pop(k, None)
    for key, value in change.items():
        if value is None:
            target.pop(key, None)
        else:
            target[key] = copy.deepcopy(value)
