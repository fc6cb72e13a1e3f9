"""Field validators for the problem-file schema (the TOML boundary).

Each table of a problem file is described by a mapping ``key -> Field``; :func:`read_table`
checks unknown keys first (naming the nearest valid key), then missing ones, then each value,
and raises :class:`ProblemError` naming the file, the table, the key, the value and what is
allowed. Nothing is clipped or defaulted silently: a default is documented in ``contract.md``.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

__all__ = ["ProblemError", "Field", "read_table", "fmt_value", "MISSING"]


class ProblemError(ValueError):
    """A problem file that cannot be used; the message names file, table, key and value.

    Attributes
    ----------
    file, table, key : str or None
        Where the fault is (``table`` is ``""`` for top-level keys).
    """

    def __init__(self, message: str, *, file: str | None = None, table: str | None = None,
                 key: str | None = None) -> None:
        super().__init__(message)
        self.file = file
        self.table = table
        self.key = key


class _Missing:
    def __repr__(self) -> str:
        return "MISSING"


MISSING: Any = _Missing()


def fmt_value(value: Any) -> str:
    """TOML-like rendering of a value for error messages."""
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "[" + ", ".join(fmt_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{...}"
    return repr(value)


Check = Callable[[Any], Any]  # returns the converted value or raises ValueError("allowed: ...")


@dataclass(frozen=True)
class Field:
    """One key of a table: how to check and convert it, and its default (``MISSING`` = required)."""

    check: Check
    default: Any = MISSING


def read_table(data: Mapping[str, Any], fields: Mapping[str, Field], *, file: str, table: str,
               extra_ok: Sequence[str] = ()) -> dict[str, Any]:
    """Validate one table; return ``{key: converted value}`` with defaults filled in.

    ``extra_ok`` names keys that are accepted and returned unconverted (checked by the caller).
    """
    where = f"[{table}] " if table else ""
    valid = list(fields) + list(extra_ok)
    for key in data:
        if key not in valid:
            near = difflib.get_close_matches(key, valid, n=1, cutoff=0.5)
            hint = f" (did you mean '{near[0]}'?)" if near else f" (valid keys: {', '.join(valid)})"
            raise ProblemError(f"{file}: {where}unknown key '{key}'{hint}", file=file, table=table, key=key)
    for key, field in fields.items():
        if field.default is MISSING and key not in data:
            raise ProblemError(f"{file}: {where}missing required key '{key}'", file=file, table=table, key=key)
    out: dict[str, Any] = {}
    for key, field in fields.items():
        if key not in data:
            out[key] = field.default
            continue
        value = data[key]
        try:
            out[key] = field.check(value)
        except ValueError as exc:
            raise ProblemError(
                f"{file}: {where}{key} = {fmt_value(value)}: {exc}", file=file, table=table, key=key
            ) from None
    for key in extra_ok:
        if key in data:
            out[key] = data[key]
    return out


# ---- checks ---------------------------------------------------------------------------------

def _real(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"must be a number, got {type(value).__name__}")
    value = float(value)
    if math.isnan(value) or math.isinf(value):
        raise ValueError("must be finite (NaN and inf are not allowed)")
    return value


def real(lo: float = -math.inf, hi: float = math.inf, *, lo_open: bool = False,
         hi_open: bool = False) -> Check:
    """A finite number in a range; the message states the range."""
    lb = "(" if lo_open else "["
    ub = ")" if hi_open else "]"
    text = f"must be a number in {lb}{lo:g}, {hi:g}{ub}"

    def check(value: Any) -> float:
        x = _real(value)
        if x < lo or x > hi or (lo_open and x == lo) or (hi_open and x == hi):
            raise ValueError(text)
        return x

    return check


def positive() -> Check:
    def check(value: Any) -> float:
        x = _real(value)
        if x <= 0:
            raise ValueError("must be a number > 0")
        return x

    return check


def positive_or_inf() -> Check:
    """A number > 0, or the string "inf" (rigid)."""

    def check(value: Any) -> float:
        if isinstance(value, str):
            if value.strip().lower() == "inf":
                return math.inf
            raise ValueError('must be a number > 0 or "inf"')
        if isinstance(value, float) and math.isinf(value) and value > 0:
            return math.inf
        x = _real(value)
        if x <= 0:
            raise ValueError('must be a number > 0 or "inf"')
        return x

    return check


def integer(lo: int, hi: int | None = None) -> Check:
    def check(value: Any) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"must be a whole number >= {lo}" + (f" and <= {hi}" if hi else ""))
        if value < lo or (hi is not None and value > hi):
            raise ValueError(f"must be a whole number >= {lo}" + (f" and <= {hi}" if hi else ""))
        return value

    return check


def choice(*options: str) -> Check:
    def check(value: Any) -> str:
        if not isinstance(value, str) or value not in options:
            raise ValueError(f"must be one of {', '.join(options)}")
        return value

    return check


def boolean() -> Check:
    def check(value: Any) -> bool:
        if not isinstance(value, bool):
            raise ValueError("must be true or false")
        return value

    return check


def text(pattern: str | None = None, what: str = "a string") -> Check:
    import re

    def check(value: Any) -> str:
        if not isinstance(value, str):
            raise ValueError(f"must be {what}")
        if pattern is not None and not re.fullmatch(pattern, value):
            raise ValueError(f"must be {what}")
        return value

    return check


def degrees(lo_open: float = 0.0, hi: float = 90.0) -> Check:
    """An angle in degrees in (lo_open, hi], returned in RADIANS."""
    inner = real(lo_open, hi, lo_open=True)

    def check(value: Any) -> float:
        return math.radians(inner(value))

    return check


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
