"""Tabulated section aerodynamics: C_L and C_m (about c/4) on an (alpha, beta, gamma) grid.

The table is a CSV file (``#`` starts a comment; blank lines are ignored) with a header line naming
at least the columns ``alpha_deg, beta_deg, gamma_deg, cl, cm`` (other columns are ignored) holding every combination of its three axes exactly once (a full grid). Angles follow
``docs/physics.md``: ``alpha`` from the zero-lift line of the undeflected section (the chord line for a
symmetric section), nose up; ``beta`` TE down; ``gamma`` LE down (nose droop), all in degrees in the
file and in radians here.

Both backends evaluate **one** smooth interpolant, CasADi's cubic B-spline
(``casadi.interpolant(..., "bspline", ...)``), built on the grid in radians: with ``xp = casadi``
the model returns a symbolic call (exact first and second derivatives for IPOPT); with
``xp = numpy`` the same Function is evaluated numerically, so the two backends agree to round-off.

The B-spline is zero outside the grid (it does not extrapolate), so a table model is only valid
inside :attr:`TableLift.domain`; the nonlinear optimiser bounds its variables to it and the
certification rejects a point outside it.
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..aero.derivatives import Derivatives
from ..files.safe_read import InputFileError, read_text

__all__ = ["TableLift", "TableError", "read_table", "TABLE_COLUMNS"]

TABLE_COLUMNS: tuple[str, ...] = ("alpha_deg", "beta_deg", "gamma_deg", "cl", "cm")
_MIN_AXIS_POINTS = 4  # CasADi's cubic B-spline needs at least four values per axis (2 * degree - 2)
_ALLOWED = (f"every {', '.join(TABLE_COLUMNS)} value must be a finite number")


class TableError(ValueError):
    """A lift table that cannot be read or is not a full, finite (alpha, beta, gamma) grid.

    The message is one line starting with the CSV file's path and, where the fault is in one cell or
    row, its line number in the file and the column.
    """


@dataclass(frozen=True)
class _Grid:
    axes_rad: tuple[np.ndarray, np.ndarray, np.ndarray]
    cl: np.ndarray  # (na, nb, ng)
    cm: np.ndarray


def _data_lines(path: Path) -> list[tuple[int, str]]:
    """``(line number, text)`` of the lines that are not blank or ``#`` comments (a ``#`` ends a line)."""
    try:
        text = read_text(path)
    except InputFileError as exc:
        raise TableError(f"{path}: lift table: {exc}") from None
    out = []
    for no, line in enumerate(text.splitlines(), start=1):
        body = line.split("#", 1)[0]
        if body.strip():
            out.append((no, body))
    return out


def _cell_error(path: Path, line: int, column: str, cell: str) -> TableError:
    if not cell:
        what = "empty value"
    else:
        try:
            float(cell)
            what = f"{cell} is not finite"
        except ValueError:
            what = f"{cell!r} is not a number"
    return TableError(f"{path}: line {line}, column {column}: {what}; {_ALLOWED}")


def _csv_rows(path: Path, lines: list[tuple[int, str]]) -> list[list[str]]:
    """The CSV fields of each data line."""
    import csv

    try:
        rows = list(csv.reader(body for _, body in lines))
    except csv.Error as exc:
        raise TableError(f"{path}: cannot read the lift table (bad CSV: {exc})") from None
    if len(rows) != len(lines):  # a quoted field spanning lines; line numbers would be wrong
        raise TableError(f"{path}: cannot read the lift table (a quoted field spans several lines)")
    return rows


def _check_layout(path: Path, header_line: int, header: list[str], body: list[list[str]], numbers: list[int],
                  need: str) -> None:
    """Every column once in the header, at least one data row, each with the header's number of fields."""
    missing = [c for c in TABLE_COLUMNS if c not in header]
    if missing:
        raise TableError(f"{path}: line {header_line}: missing column(s) {', '.join(missing)}; {need}")
    for c in TABLE_COLUMNS:
        if header.count(c) > 1:
            raise TableError(f"{path}: line {header_line}: column {c} appears {header.count(c)} times in the header")
    if not body:
        raise TableError(f"{path}: no data rows after the header on line {header_line}; {need}")
    for lno, r in zip(numbers, body):
        if len(r) != len(header):
            raise TableError(f"{path}: line {lno} has {len(r)} fields, the header (line {header_line}) has "
                             f"{len(header)}")


def _values(path: Path, header: list[str], body: list[list[str]], numbers: list[int]) -> np.ndarray:
    """The table's finite numbers, one column per entry of TABLE_COLUMNS."""
    cols = [header.index(c) for c in TABLE_COLUMNS]
    values = np.empty((len(body), len(cols)))
    for k, (col, name) in enumerate(zip(cols, TABLE_COLUMNS)):
        cells = [r[col].strip() for r in body]
        try:
            values[:, k] = np.array(cells, dtype=float)
        except ValueError:
            for lno, cell in zip(numbers, cells):
                try:
                    float(cell)
                except ValueError:
                    raise _cell_error(path, lno, name, cell) from None
            raise  # pragma: no cover - numpy and float() disagree
        bad = np.flatnonzero(~np.isfinite(values[:, k]))
        if bad.size:
            i = int(bad[0])
            raise _cell_error(path, numbers[i], name, cells[i])
    return values


def _axes(path: Path, values: np.ndarray) -> list[np.ndarray]:
    """The distinct alpha, beta, gamma values [deg], at least _MIN_AXIS_POINTS each."""
    axes = [np.unique(values[:, k]) for k in range(3)]
    for name, ax in zip(TABLE_COLUMNS[:3], axes):
        if ax.size < _MIN_AXIS_POINTS:
            shown = ", ".join(f"{v:g}" for v in ax)
            raise TableError(f"{path}: column {name} has {ax.size} distinct value(s) ({shown}); the cubic "
                             f"B-spline of a lift table needs at least {_MIN_AXIS_POINTS} per axis")
    return axes


def _grid_index(path: Path, values: np.ndarray, axes: list[np.ndarray], numbers: list[int]
                ) -> tuple[np.ndarray, tuple[int, int, int]]:
    """(flat grid index of each row, grid shape); each grid point exactly once."""
    shape = (axes[0].size, axes[1].size, axes[2].size)
    n = shape[0] * shape[1] * shape[2]
    idx = [np.searchsorted(ax, values[:, k]) for k, ax in enumerate(axes)]
    flat = np.ravel_multi_index(idx, shape)
    seen: dict[int, int] = {}
    for i, key in enumerate(flat.tolist()):
        if key in seen:
            point = ", ".join(f"{c}={values[i, k]:g}" for k, c in enumerate(TABLE_COLUMNS[:3]))
            raise TableError(f"{path}: line {numbers[i]} repeats the grid point {point} of line "
                             f"{numbers[seen[key]]}; each (alpha, beta, gamma) must appear exactly once")
        seen[key] = i
    rows = values.shape[0]
    if rows != n:
        present = np.zeros(n, dtype=bool)
        present[flat] = True
        a, b, g = np.unravel_index(int(np.flatnonzero(~present)[0]), shape)
        point = ", ".join(f"{c}={ax[j]:g}" for c, ax, j in zip(TABLE_COLUMNS[:3], axes, (a, b, g)))
        raise TableError(f"{path}: not a full grid: {rows} rows for {shape[0]} x {shape[1]} x {shape[2]} = {n} "
                         f"(alpha, beta, gamma) combinations; missing {point} ({n - rows} missing in all)")
    return flat, shape


def read_table(path: str | Path) -> _Grid:
    """Read and validate a lift table (see the module docstring); axes returned in [rad].

    Cheap (no interpolant is built), so a problem loader can call it to validate the file.

    Raises
    ------
    TableError
        (a ``ValueError``) with a one-line message naming the file and, where it applies, the line
        number and column: unreadable file, no header or no data rows, missing or repeated columns,
        a row with the wrong number of fields, an empty, non-numeric or non-finite value, a repeated
        grid point, a grid that is not full, fewer than four distinct values on an axis.
    """
    path = Path(path)
    lines = _data_lines(path)
    need = f"a lift table needs a header line with the columns {', '.join(TABLE_COLUMNS)} and one row per grid point"
    if not lines:
        raise TableError(f"{path}: the lift table is empty; {need}")
    rows = _csv_rows(path, lines)
    header_line = lines[0][0]
    header = [h.strip() for h in rows[0]]
    body = rows[1:]
    numbers = [lno for lno, _ in lines[1:]]
    _check_layout(path, header_line, header, body, numbers, need)
    values = _values(path, header, body, numbers)
    axes = _axes(path, values)
    flat, shape = _grid_index(path, values, axes, numbers)
    cl_cm = np.empty((2, flat.size))  # a full grid: one row per grid point
    cl_cm[:, flat] = values[:, 3:5].T
    return _Grid(axes_rad=(np.radians(axes[0]), np.radians(axes[1]), np.radians(axes[2])),
                 cl=cl_cm[0].reshape(shape), cm=cl_cm[1].reshape(shape))


@functools.lru_cache(maxsize=16)
def _interpolants(path: str, _mtime_ns: int, _size: int) -> tuple[Any, Any, _Grid]:
    import casadi

    grid = read_table(path)
    axes = [ax.tolist() for ax in grid.axes_rad]
    # CasADi wants the values with the first axis varying fastest (Fortran order)
    f_cl = casadi.interpolant("table_cl", "bspline", axes, grid.cl.ravel(order="F").tolist())
    f_cm = casadi.interpolant("table_cm", "bspline", axes, grid.cm.ravel(order="F").tolist())
    return f_cl, f_cm, grid


@dataclass(frozen=True)
class TableLift:
    """C_L(alpha, beta, gamma) and C_m(alpha, beta, gamma) about c/4 from a lift table.

    Parameters
    ----------
    d : Derivatives
        The problem's derivative set (kept for reference and for the hinge moments, which the
        table does not hold) [1/rad].
    path : str or Path
        The CSV file (see the module docstring).

    Attributes
    ----------
    domain : ndarray (3, 2)
        ``[[alpha_lo, alpha_hi], [beta_lo, beta_hi], [gamma_lo, gamma_hi]]`` of the grid [rad].
    """

    d: Derivatives
    path: Path
    linear: bool = False
    _f_cl: Any = field(init=False, repr=False, compare=False)
    _f_cm: Any = field(init=False, repr=False, compare=False)
    domain: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        path = Path(self.path).resolve()
        try:
            st = os.stat(path)
        except OSError as exc:
            raise TableError(f"{path}: cannot read the lift table ({exc.strerror or exc})") from None
        f_cl, f_cm, grid = _interpolants(str(path), st.st_mtime_ns, st.st_size)
        object.__setattr__(self, "path", path)
        object.__setattr__(self, "_f_cl", f_cl)
        object.__setattr__(self, "_f_cm", f_cm)
        object.__setattr__(self, "domain", np.array([[ax[0], ax[-1]] for ax in grid.axes_rad]))

    def _eval(self, f: Any, alpha: Any, beta: Any, gamma: Any, xp: Any) -> Any:
        if getattr(xp, "__name__", "") == "casadi":
            return f(xp.vertcat(alpha, beta, gamma))
        a, b, g = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (alpha, beta, gamma)))
        return np.asarray(f(np.stack([a.ravel(), b.ravel(), g.ravel()]))).reshape(a.shape)

    def cl(self, alpha: Any, beta: Any, gamma: Any, xp: Any = np) -> Any:
        """Section lift coefficient [-] at angles [rad]."""
        return self._eval(self._f_cl, alpha, beta, gamma, xp)

    def cm(self, alpha: Any, beta: Any, gamma: Any, xp: Any = np) -> Any:
        """Quarter-chord moment coefficient [-] at angles [rad], nose up positive."""
        return self._eval(self._f_cm, alpha, beta, gamma, xp)

    def inside(self, alpha: Any, beta: Any, gamma: Any, tol: float = 1e-12) -> np.ndarray:
        """True where the angles [rad] lie inside the table's grid."""
        a, b, g = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (alpha, beta, gamma)))
        ok = np.ones(a.shape, dtype=bool)
        for v, (lo, hi) in zip((a, b, g), self.domain):
            ok &= (v >= lo - tol) & (v <= hi + tol)
        return ok
