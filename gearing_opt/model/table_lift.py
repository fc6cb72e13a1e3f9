"""Tabulated section aerodynamics: C_L and C_m (about c/4) on an (alpha, beta, gamma) grid.

The table is a CSV file with the columns ``alpha_deg, beta_deg, gamma_deg, cl, cm`` (other columns
are ignored) holding every combination of its three axes exactly once (a full grid). Angles follow
``physics.md``: ``alpha`` from the zero-lift line of the undeflected section (the chord line for a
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

__all__ = ["TableLift", "TableError", "read_table", "TABLE_COLUMNS"]

TABLE_COLUMNS: tuple[str, ...] = ("alpha_deg", "beta_deg", "gamma_deg", "cl", "cm")
_MIN_AXIS_POINTS = 4  # a cubic B-spline needs at least four knots per axis


class TableError(ValueError):
    """A lift table that is not a full, finite (alpha, beta, gamma) grid; the message names the file."""


@dataclass(frozen=True)
class _Grid:
    axes_rad: tuple[np.ndarray, np.ndarray, np.ndarray]
    cl: np.ndarray  # (na, nb, ng)
    cm: np.ndarray


def read_table(path: str | Path) -> _Grid:
    """Read and validate a lift table (see the module docstring); axes returned in [rad]."""
    import pandas as pd

    path = Path(path)
    try:
        df = pd.read_csv(path, comment="#")
    except (OSError, ValueError) as exc:
        raise TableError(f"{path}: cannot read the lift table ({exc})") from None
    missing = [c for c in TABLE_COLUMNS if c not in df.columns]
    if missing:
        raise TableError(f"{path}: missing column(s) {', '.join(missing)}; a lift table needs "
                         f"{', '.join(TABLE_COLUMNS)}")
    values = df[list(TABLE_COLUMNS)].to_numpy(dtype=float)
    if not np.all(np.isfinite(values)):
        row = int(np.flatnonzero(~np.all(np.isfinite(values), axis=1))[0])
        raise TableError(f"{path}: row {row + 2} has a missing or non-finite value")
    axes = [np.unique(values[:, k]) for k in range(3)]
    for name, ax in zip(TABLE_COLUMNS[:3], axes):
        if ax.size < _MIN_AXIS_POINTS:
            raise TableError(f"{path}: column {name} has {ax.size} distinct values; a cubic B-spline "
                             f"needs at least {_MIN_AXIS_POINTS}")
    n = axes[0].size * axes[1].size * axes[2].size
    idx = [np.searchsorted(ax, values[:, k]) for k, ax in enumerate(axes)]
    flat = np.ravel_multi_index(idx, tuple(ax.size for ax in axes))
    if values.shape[0] != n or np.unique(flat).size != n:
        raise TableError(f"{path}: not a full grid: {values.shape[0]} rows for {axes[0].size} x "
                         f"{axes[1].size} x {axes[2].size} = {n} (alpha, beta, gamma) combinations "
                         "(each must appear exactly once)")
    shape = tuple(ax.size for ax in axes)
    cl = np.empty(n)
    cm = np.empty(n)
    cl[flat] = values[:, 3]
    cm[flat] = values[:, 4]
    return _Grid(axes_rad=(np.radians(axes[0]), np.radians(axes[1]), np.radians(axes[2])),
                 cl=cl.reshape(shape), cm=cm.reshape(shape))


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
        if xp is not None and xp is not np and getattr(xp, "__name__", "") == "casadi":
            return f(xp.vertcat(alpha, beta, gamma))
        a, b, g = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (alpha, beta, gamma)))
        pts = np.stack([a.ravel(), b.ravel(), g.ravel()])
        out = np.asarray(f(pts)).reshape(a.shape)
        return out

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
