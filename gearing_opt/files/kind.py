"""Which kind of problem a file holds, from its tables alone (standard library only, so that telling the kind
costs nothing): a te/le section, a section with ``[[surface]]`` tables, or a flexible wing (``[wing]``)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

from .safe_read import MAX_PROBLEM_BYTES, read_bytes
from .inputs import read_toml

__all__ = ["ProblemKind", "is_surfaces_file", "is_wing_file", "problem_kind"]

ProblemKind = Literal["section", "surfaces", "wing"]


def is_wing_file(data: Mapping[str, Any]) -> bool:
    """True for a parsed problem with a ``[wing]`` table."""
    return isinstance(data.get("wing"), dict)


def is_surfaces_file(data: Mapping[str, Any]) -> bool:
    """True for a parsed section problem with ``[[surface]]`` tables (and no ``[wing]``)."""
    return "surface" in data and "wing" not in data


def problem_kind(path: str | Path) -> ProblemKind:
    """``"surfaces"`` (``[[surface]]`` tables), ``"wing"`` (a ``[wing]`` table) or ``"section"`` (the te/le
    file, also for a file that cannot be read or parsed: the te/le loader then reports why)."""
    try:
        data = read_toml(read_bytes(path, MAX_PROBLEM_BYTES)) or {}  # the bounded reader; {}: not TOML
    except (OSError, ValueError, MemoryError):
        return "section"
    if is_wing_file(data):
        return "wing"
    return "surfaces" if is_surfaces_file(data) else "section"
