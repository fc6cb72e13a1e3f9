"""A table without pandas: an ordered mapping column name -> 1-D numpy array (issue 21: a cold ``solve`` imports
no pandas, ~0.2 s).

:class:`Table` holds float, integer and boolean columns as numpy arrays of those dtypes and every other column
(text, mixed) as an ``object`` array: the dtypes ``pandas.DataFrame`` infers from the same columns (numpy's
inference decides a list mixing bools and numbers, or integers past int64: not pandas' object column; no optimiser
writes such a column), so
:meth:`Table.frame` (the DataFrame, built on first call and cached) is the frame the optimisers built before, and
:mod:`gearing_opt.shell.output` writes the same CSV bytes from either. Once its frame is built the table reads
through it (a change made to the frame is seen by the table). :func:`column` and :func:`numbers` read a column
of a Table or of a DataFrame alike (the report's code takes both).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Iterator, Mapping, Sequence

import numpy as np

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["Table", "column", "numbers", "as_table"]


def _as_column(values: Any, n: int | None) -> np.ndarray:
    """One column as the array ``pandas.DataFrame`` would hold it (scalars repeated ``n`` times)."""
    if isinstance(values, np.ndarray):
        arr = values
    elif isinstance(values, (str, bytes)) or np.ndim(values) == 0:
        if n is None:
            raise ValueError("a scalar column needs a table with rows")
        arr = np.full(n, values, dtype=object if isinstance(values, (str, bytes)) or values is None else None)
    else:
        items = list(values)
        arr = np.asarray(items) if items else np.zeros(0)  # pandas: an empty list among arrays is float
        if arr.ndim != 1 or arr.dtype.kind not in "biufc":
            arr = np.empty(len(items), dtype=object)
            arr[:] = items
            if items and all(v is None or (isinstance(v, (int, float)) and not isinstance(v, bool)) for v in items) \
                    and any(v is not None for v in items):
                arr = np.array([math.nan if v is None else v for v in items], dtype=float)
    if arr.ndim != 1:
        raise ValueError(f"a column must be one-dimensional, got shape {arr.shape}")
    if arr.dtype.kind in "USM":  # numpy text: pandas keeps it as object
        out = np.empty(arr.shape[0], dtype=object)
        out[:] = arr.tolist()
        arr = out
    return arr


class Table:
    """Named columns of equal length, in order (module docstring). ``t[name]`` is the column's array, ``t[name] =
    values`` sets or appends one (a scalar is repeated), ``len(t)`` the rows, ``t.columns`` the names."""

    __slots__ = ("_cols", "_frame")

    def __init__(self, columns: Mapping[str, Any] | None = None, names: Sequence[str] | None = None) -> None:
        self._cols: dict[str, np.ndarray] = {}
        self._frame: "pd.DataFrame | None" = None
        columns = columns or {}
        for name in (list(columns) if names is None else names):
            self[name] = columns[name]

    @classmethod
    def of_frame(cls, frame: "pd.DataFrame") -> "Table":
        """A table that reads and writes through ``frame`` (no copy)."""
        t = cls()
        t._frame = frame
        return t

    # -- reading -------------------------------------------------------------------------------------------
    @property
    def columns(self) -> tuple[str, ...]:
        return tuple(self._frame.columns) if self._frame is not None else tuple(self._cols)

    def __len__(self) -> int:
        if self._frame is not None:
            return len(self._frame)
        return next(iter(self._cols.values())).shape[0] if self._cols else 0

    def __contains__(self, name: object) -> bool:
        return name in self.columns

    def __iter__(self) -> Iterator[str]:
        return iter(self.columns)

    def __getitem__(self, name: str) -> np.ndarray:
        if self._frame is not None:
            return self._frame[name].to_numpy()
        return self._cols[name]

    def items(self) -> Iterator[tuple[str, np.ndarray]]:
        for name in self.columns:
            yield name, self[name]

    def select(self, names: Sequence[str]) -> "Table":
        """The columns ``names`` (in that order) as a new table (the arrays are shared)."""
        return Table({n: self[n] for n in names}, names)

    def copy(self) -> "Table":
        return Table({n: np.array(v, copy=True) for n, v in self.items()})

    @property
    def empty(self) -> bool:
        return len(self) == 0 or not self.columns

    def __repr__(self) -> str:
        return f"Table({len(self)} rows: {', '.join(self.columns)})"

    # -- writing -------------------------------------------------------------------------------------------
    def __setitem__(self, name: str, values: Any) -> None:
        if self._frame is not None:
            self._frame[name] = values
            return
        arr = _as_column(values, len(self) if self._cols else None)
        if self._cols and arr.shape[0] != len(self):
            raise ValueError(f"column {name!r} has {arr.shape[0]} rows, the table {len(self)}")
        self._cols[name] = arr

    # -- pandas --------------------------------------------------------------------------------------------
    def frame(self) -> "pd.DataFrame":
        """The columns as a ``pandas.DataFrame`` (built once; from then on the table reads through it)."""
        if self._frame is None:
            import pandas as pd

            self._frame = pd.DataFrame(dict(self._cols), columns=list(self._cols))
            self._cols = {}
        return self._frame


def as_table(frame: "Table | pd.DataFrame") -> Table:
    """``frame`` as a :class:`Table` (a DataFrame is read through, not copied)."""
    return frame if isinstance(frame, Table) else Table.of_frame(frame)


def column(frame: "Table | pd.DataFrame", name: str) -> np.ndarray:
    """The column ``name`` of a Table or a DataFrame as a numpy array."""
    return frame[name] if isinstance(frame, Table) else frame[name].to_numpy()


def numbers(frame: "Table | pd.DataFrame", name: str) -> np.ndarray:
    """The column ``name`` as floats, a cell that is no number NaN (``pandas.to_numeric(errors="coerce")``)."""
    arr = column(frame, name)
    if arr.dtype.kind in "biuf":
        return arr.astype(float)
    out = np.full(arr.shape[0], math.nan)
    for i, v in enumerate(arr.tolist()):
        try:
            out[i] = float(v)
        except (TypeError, ValueError):
            pass
    return out
