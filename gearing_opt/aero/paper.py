"""The paper's derivative sets and system parameters, read from ``data/`` (Tables 1 and 2).

References
----------
Platanitis & Strganac, Table 1 (system parameters) and Table 2 (aerodynamic derivatives).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from functools import lru_cache

from .._paths import DATA_DIR
from ..options import PAPER_SOURCES
from ..options import PaperSource as PaperColumn
from .derivatives import Derivatives

__all__ = [
    "PaperColumn",
    "PAPER_SOURCES",
    "TABLE2_DERIVATIVES",
    "StandardErrors",
    "paper_derivatives",
    "paper_standard_errors",
    "paper_system_parameters",
]

TABLE2_DERIVATIVES: tuple[str, ...] = ("cl_alpha", "cl_beta", "cm_beta", "cl_gamma", "cm_gamma")


@dataclass(frozen=True)
class StandardErrors:
    """Standard errors and R^2 of the experimental column of Table 2 [1/rad]."""

    std_error: dict[str, float]
    r_squared: dict[str, float]


@lru_cache(maxsize=None)
def _table2() -> dict[str, dict[str, float]]:
    with open(DATA_DIR / "table2_aero_derivatives.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    return {row["derivative"]: {k: float(v) for k, v in row.items() if k != "derivative"} for row in rows}


def paper_derivatives(column: str) -> Derivatives:
    """One column of Table 2 as a :class:`Derivatives` (no hinge coefficients: NaN).

    Parameters
    ----------
    column : {"paper-numerical", "paper-experimental"}
        ``paper-numerical`` is the Smith-Hess panel column, ``paper-experimental`` the wind-tunnel fit.
    """
    key = {"paper-numerical": "numerical_per_rad", "paper-experimental": "experimental_per_rad"}.get(column)
    if key is None:
        raise ValueError(f"paper derivative column must be one of {PAPER_SOURCES}, got {column!r}")
    table = _table2()
    return Derivatives(**{name: table[name][key] for name in TABLE2_DERIVATIVES}, cm_alpha=0.0,  # type: ignore[arg-type]
                       source=column)


def paper_standard_errors() -> StandardErrors:
    """Standard errors and R^2 of Table 2's experimental column."""
    table = _table2()
    return StandardErrors(
        std_error={n: table[n]["experimental_std_error_per_rad"] for n in TABLE2_DERIVATIVES},
        r_squared={n: table[n]["experimental_r_squared"] for n in TABLE2_DERIVATIVES},
    )


@lru_cache(maxsize=None)
def paper_system_parameters() -> dict[str, float]:
    """Table 1 as ``{name_with_unit: value}`` (SI), e.g. ``chord_m``, ``k_alpha_Nm_per_rad``."""
    with open(DATA_DIR / "table1_system_parameters.csv", newline="") as fh:
        return {row["parameter"]: float(row["value"]) for row in csv.DictReader(fh)}
