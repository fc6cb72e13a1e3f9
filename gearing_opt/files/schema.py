"""Field validators for the problem-file schema (the TOML boundary).

Each table of a problem file is described by a mapping ``key -> Field``; :func:`read_table`
checks unknown keys first (naming the nearest valid key), then missing ones, then each value,
and raises :class:`ProblemError` naming the file, the table, the key, the value and what is
allowed. Nothing is clipped or defaulted silently: a default is documented in ``contract.md``.
"""

from __future__ import annotations

import difflib
import math
import numbers
import re
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

__all__ = ["ProblemError", "Field", "read_table", "fmt_value", "fmt_key", "MISSING", "Range", "DegRange",
           "MAX_ECHO", "MAX_PATH_ECHO", "Collector", "ordered_error", "allowed", "table_error"]

#: the longest rendering of an input value an error message echoes (longer ones end in an ellipsis)
MAX_ECHO = 80
#: the longest rendering of a file path an error message echoes
MAX_PATH_ECHO = 240
#: how deep :func:`fmt_value` descends into nested lists and tables before writing ``...``
_MAX_DEPTH = 4


class ProblemError(ValueError):
    """A problem file that cannot be used; the message names file, table, key and value.

    One error is one line. A file with several faults raises one ``ProblemError`` holding them all:
    ``errors`` is the list of lines (the first is the most important one: unknown tables and keys,
    then missing ones, then bad values, then combinations), ``str(err)`` is those lines joined by
    newlines, and ``file``/``table``/``key`` describe the first.

    Attributes
    ----------
    errors : list of str
        Every fault found, one line each.
    file, table, key : str or None
        Where the (first) fault is (``table`` is ``""`` for top-level keys).
    """

    def __init__(self, message: str, *, file: str | None = None, table: str | None = None,
                 key: str | None = None, errors: Sequence[str] | None = None) -> None:
        lines = list(errors) if errors else [message]
        super().__init__("\n".join(lines))
        self.errors: list[str] = lines
        self.file = file
        self.table = table
        self.key = key

    @classmethod
    def combine(cls, found: Sequence["ProblemError"]) -> "ProblemError":
        """One error holding every line of ``found`` (in order, duplicates dropped)."""
        lines: list[str] = []
        for exc in found:
            for line in exc.errors:
                if line not in lines:
                    lines.append(line)
        first = found[0]
        return cls(lines[0], file=first.file, table=first.table, key=first.key, errors=lines)


# a table label: [limits], [surface[3]], [schedule.scenarios[2]] (one level of nested brackets)
_LABEL = r"(\[(?:[^\[\]]|\[[^\]]*\])*\] )?"
_UNKNOWN_RE = re.compile(r": " + _LABEL + r"unknown (key|table) ")
_MISSING_RE = re.compile(r": " + _LABEL + r"missing (required key|table) ")


def ordered_error(found: Sequence[ProblemError]) -> ProblemError:
    """One error of all ``found``, the most important first: unknown tables and keys (a misspelling, with
    the nearest name), then missing tables and keys, then bad values and combinations (file order);
    ``file``/``table``/``key`` are the first line's, duplicate lines dropped."""
    lines = [(exc, line) for exc in found for line in exc.errors]

    def rank(line: str) -> int:
        return 0 if _UNKNOWN_RE.search(line) else 1 if _MISSING_RE.search(line) else 2

    lines.sort(key=lambda item: rank(item[1]))
    first = lines[0][0]
    unique = list(dict.fromkeys(line for _, line in lines))
    return ProblemError(unique[0], file=first.file, table=first.table, key=first.key, errors=unique)


def table_error(file: str, table: str, key: str | None, message: str) -> ProblemError:
    """The one-line error ``"<file>: [<table>] <message>"`` (no label for the top level, ``table=""``)."""
    where = f"[{table}] " if table else ""
    return ProblemError(f"{file}: {where}{message}", file=file, table=table, key=key)


class Collector:
    """The faults found so far in one problem file (every loader's one collector): :meth:`stage` runs one
    check and keeps its error; :meth:`raise_found` raises them all as one :func:`ordered_error`."""

    def __init__(self) -> None:
        self.found: list[ProblemError] = []

    def stage(self, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
        """``fn(*args, **kwargs)``, or None with its :class:`ProblemError` kept."""
        try:
            return fn(*args, **kwargs)
        except ProblemError as exc:
            self.found.append(exc)
            return None

    def when(self, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
        """:meth:`stage` when no positional argument is None (every table the stage needs was read), else None."""
        return None if any(a is None for a in args) else self.stage(fn, *args, **kwargs)

    def raise_found(self) -> None:
        """Raise every fault found so far as one :class:`ProblemError` (nothing when there is none)."""
        if self.found:
            raise ordered_error(self.found)


class _Missing:
    def __repr__(self) -> str:
        return "MISSING"


MISSING: Any = _Missing()


def _escape(text: str) -> str:
    """``text`` with control characters (and backslashes, quotes) escaped as in a TOML basic string."""
    out = []
    for ch in text:
        code = ord(ch)
        if ch in ('"', "\\"):
            out.append("\\" + ch)
        elif code < 0x20 or 0x7F <= code < 0xA0 or code in (0x2028, 0x2029):
            out.append(f"\\u{code:04x}")
        else:
            out.append(ch)
    return "".join(out)


def _truncate(text: str, limit: int = MAX_ECHO) -> str:
    return text if len(text) <= limit else text[: limit - 1] + "\u2026"


def _render(value: Any, depth: int, budget: int) -> str:
    if isinstance(value, str):
        return '"' + _escape(value[: budget + 1]) + '"'
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        if depth >= _MAX_DEPTH:
            return "[...]"
        parts: list[str] = []
        used = 0
        for v in value:
            if used > budget:
                parts.append("...")
                break
            text = _render(v, depth + 1, budget - used)
            parts.append(text)
            used += len(text) + 2
        return "[" + ", ".join(parts) + "]"
    if isinstance(value, dict):
        return "{...}"
    if isinstance(value, int) and value.bit_length() > 2000:  # > ~600 digits: not converted to text
        return f"<an integer of {value.bit_length()} bits>"
    return _escape(repr(value))


def fmt_value(value: Any) -> str:
    """TOML-like rendering of an input value for error messages: control characters escaped
    (``"\\u001b"``), nesting shown to a few levels, and at most :data:`MAX_ECHO` characters (an ellipsis
    marks a cut)."""
    return _truncate(_render(value, 0, MAX_ECHO))


def fmt_key(key: Any, limit: int = MAX_ECHO) -> str:
    """A key, table name or path of the input, escaped and truncated like :func:`fmt_value` (no quotes;
    paths with ``limit=MAX_PATH_ECHO``)."""
    return _truncate(_escape(str(key)), limit)


Check = Callable[[Any], Any]  # returns the converted value or raises ValueError("allowed: ...")


@dataclass(frozen=True)
class Field:
    """One key of a table: how to check and convert it, and its default (``MISSING`` = required)."""

    check: Check
    default: Any = MISSING


def allowed(check: Check) -> str:
    """What ``check`` allows, in its own words: the text of its error for a value far outside any range
    (``"a number in [0.01, 100] m"``, ``"one of strip, vlm"``); "" for a check that takes anything."""
    if isinstance(check, Range):
        return check.describe()
    for probe in (-1e300, [-1e300, 1e300]):
        try:
            check(probe)
        except ValueError as exc:
            text = str(exc)
            if text.startswith("must be a list of two") and not isinstance(probe, list):
                continue  # a pair: its range is in the error for a list
            return text.removeprefix("must be ")
        except Exception:  # noqa: BLE001 -- a check that cannot take the probe at all says nothing
            return ""
        if not isinstance(probe, list):
            return ""
    return ""


def read_table(data: Mapping[str, Any], fields: Mapping[str, Field], *, file: str, table: str,
               extra_ok: Sequence[str] = (), aliases: Mapping[str, str] | None = None) -> dict[str, Any]:
    """Validate one table; return ``{key: converted value}`` with defaults filled in.

    ``extra_ok`` names keys that are accepted and returned unconverted (checked by the caller). ``aliases``
    maps another accepted name of a key to the key of ``fields`` (``te_stiffness_Nm_per_rad`` ->
    ``te_stiffness``): a table may give either, not both; errors name the key as the file wrote it.

    Every fault of the table is reported: unknown keys first (with the nearest valid name; a
    missing key that an unknown one is a misspelling of is not reported again), then missing keys,
    then bad values, all in one :class:`ProblemError` (``errors``: one line each).
    """
    found: list[ProblemError] = []
    written: dict[str, str] = {}  # key of ``fields`` -> the name the file gave it by
    if aliases:
        data = dict(data)
        for alias, key in aliases.items():
            if alias not in data:
                continue
            if key in data:
                found.append(table_error(file, table, alias, f"{alias} and {key} are one key (give one of them)"))
                del data[alias]
                continue
            data[key] = data.pop(alias)
            written[key] = alias
    valid = list(fields) + list(extra_ok) + list(aliases or ())
    hinted: set[str] = set()
    for key in data:
        if key not in valid:
            same_case = [v for v in valid if v.lower() == str(key).lower()]  # "GJ" -> "gj"
            near = same_case[:1] or difflib.get_close_matches(str(key), valid, n=1, cutoff=0.6)
            hint = f" (did you mean '{near[0]}'?)" if near else f" (valid keys: {', '.join(valid)})"
            hinted.update(near)
            found.append(table_error(file, table, str(key), f"unknown key '{fmt_key(key)}'{hint}"))
    for key, field in fields.items():
        if field.default is MISSING and key not in data and key not in hinted:
            found.append(table_error(file, table, key, f"missing required key '{key}'"))
    out: dict[str, Any] = {}
    for key, field in fields.items():
        if key not in data:
            out[key] = field.default
            continue
        value = data[key]
        try:
            out[key] = field.check(value)
        except ValueError as exc:
            name = written.get(key, key)
            found.append(table_error(file, table, name, f"{name} = {fmt_value(value)}: {exc}"))
    if found:
        raise ProblemError.combine(found)
    for key in extra_ok:
        if key in data:
            out[key] = data[key]
    return out


# ---- checks ---------------------------------------------------------------------------------

def _real(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"must be a number, got {type(value).__name__}")
    try:
        value = float(value)
    except OverflowError:
        raise ValueError("must be a finite number (this one is beyond the float range)") from None
    if math.isnan(value) or math.isinf(value):
        raise ValueError("must be finite (NaN and inf are not allowed)")
    return value


def _accept(ok: Callable[[Any], Any], text: str, convert: Callable[[Any], Any] = lambda v: v) -> Check:
    """A check: ``convert(value)`` where ``ok`` of it is true, else ``ValueError(text)``."""

    def check(value: Any) -> Any:
        value = convert(value)
        if not ok(value):
            raise ValueError(text)
        return value

    return check


def real(lo: float = -math.inf, hi: float = math.inf, *, lo_open: bool = False,
         hi_open: bool = False) -> Check:
    """A finite number in a range; the message states the range."""
    lb, ub = "(" if lo_open else "[", ")" if hi_open else "]"
    return _accept(lambda x: not (x < lo or x > hi or (lo_open and x == lo) or (hi_open and x == hi)),
                   f"must be a number in {lb}{lo:g}, {hi:g}{ub}", _real)


def positive() -> Check:
    return _accept(lambda x: x > 0, "must be a number > 0", _real)


def positive_or_inf() -> Check:
    """A number > 0, or the string "inf" (rigid)."""
    finite = _accept(lambda x: x > 0, 'must be a number > 0 or "inf"', _real)

    def check(value: Any) -> float:
        if isinstance(value, str):
            if value.strip().lower() == "inf":
                return math.inf
            raise ValueError('must be a number > 0 or "inf"')
        if isinstance(value, float) and math.isinf(value) and value > 0:
            return math.inf
        x: float = finite(value)
        return x

    return check


def integer(lo: int, hi: int | None = None) -> Check:
    return _accept(lambda v: not isinstance(v, bool) and isinstance(v, int) and v >= lo and (hi is None or v <= hi),
                   f"must be a whole number >= {lo}" + (f" and <= {hi}" if hi else ""))


def choice(*options: str) -> Check:
    return _accept(lambda v: isinstance(v, str) and v in options, f"must be one of {', '.join(options)}")


def boolean() -> Check:
    return _accept(lambda v: isinstance(v, bool), "must be true or false")


def text(pattern: str | None = None, what: str = "a string") -> Check:
    return _accept(lambda v: isinstance(v, str) and (pattern is None or re.fullmatch(pattern, v) is not None),
                   f"must be {what}")


def pair(lo: float, hi: float = math.inf, lo_open: bool = True) -> Check:
    """``[a, b]`` with lo < a < b <= hi (increasing, finite)."""

    def check(value: Any) -> tuple[float, float]:
        if not isinstance(value, list) or len(value) != 2:
            raise ValueError("must be a list of two numbers [low, high]")
        a, b = (_real(v) for v in value)
        if (a <= lo if lo_open else a < lo) or b <= a or b > hi:
            raise ValueError(f"must be [low, high] with {lo:g} {'<' if lo_open else '<='} low < high"
                             + (f" <= {hi:g}" if math.isfinite(hi) else ""))
        return (a, b)

    return check


@dataclass(frozen=True)
class Range:
    """The physical range of one quantity, defined once and used by the file schema and by the
    dataclasses' ``__post_init__`` (so a problem changed in code is checked as a file is).

    Calling it checks a value: a finite number (``"inf"`` or ``inf`` too when ``inf_ok``) in
    ``[lo, hi]`` (an end excluded where ``lo_open``/``hi_open``); returns it as a float or raises
    ``ValueError`` whose text states the range and the unit.
    """

    lo: float
    hi: float
    lo_open: bool = False
    hi_open: bool = False
    unit: str = ""
    inf_ok: bool = False

    def describe(self) -> str:
        lb = "(" if self.lo_open else "["
        ub = ")" if self.hi_open else "]"
        unit = f" {self.unit}" if self.unit else ""
        text = f"a number in {lb}{self.lo:g}, {self.hi:g}{ub}{unit}"
        return text + ' or "inf"' if self.inf_ok else text

    def contains(self, x: float) -> bool:
        return not (x < self.lo or x > self.hi or (self.lo_open and x == self.lo) or (self.hi_open and x == self.hi))

    def __call__(self, value: Any) -> float:
        if self.inf_ok:
            if isinstance(value, str) and value.strip().lower() == "inf":
                return math.inf
            if isinstance(value, float) and math.isinf(value) and value > 0:
                return math.inf
            if isinstance(value, str):
                raise ValueError(f"must be {self.describe()}")
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ValueError(f"must be {self.describe()}, got {type(value).__name__}")
        try:
            x = float(value)
        except OverflowError:  # an integer beyond the float range
            raise ValueError(f"must be {self.describe()}") from None
        if math.isnan(x) or math.isinf(x):
            raise ValueError(f"must be finite (NaN and inf are not allowed): {self.describe()}")
        if not self.contains(x):
            raise ValueError(f"must be {self.describe()}")
        return x

    def check_field(self, owner: str, name: str, value: Any) -> float:
        """The dataclass check: ``ValueError("Owner.name = value: must be ...")``."""
        try:
            return self(value)
        except ValueError as exc:
            raise ValueError(f"{owner}.{name} = {fmt_value(value)}: {exc}") from None


@dataclass(frozen=True)
class DegRange(Range):
    """An angle range stated in degrees. In a file (``*_deg`` keys) the value is in degrees and is
    returned in radians; in a dataclass (radians) :meth:`check_field` converts before checking."""

    unit: str = "deg"

    def __call__(self, value: Any) -> float:
        return math.radians(Range.__call__(self, value))

    def check_field(self, owner: str, name: str, value: Any) -> float:
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ValueError(f"{owner}.{name} = {fmt_value(value)}: must be an angle [rad], got "
                             f"{type(value).__name__}")
        try:
            Range.__call__(self, math.degrees(value))
        except ValueError as exc:
            raise ValueError(f"{owner}.{name} = {fmt_value(value)} rad ({math.degrees(value):.6g} deg): {exc}") from None
        return float(value)
