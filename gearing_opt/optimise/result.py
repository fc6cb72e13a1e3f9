"""The result of a schedule optimisation: the contract's tables and the summary.

The optimisers store the tables as :class:`~gearing_opt.table.Table` (no pandas); ``result.schedule``,
``.baselines`` and ``.scenarios`` are DataFrames (built on first access, and read through by the table after that);
:meth:`Result.table` gives the table itself, which the writers use (a cold ``solve`` imports no pandas).

Plain data: the optimisers build it, :mod:`gearing_opt.shell.output` renders it, and the Python API wraps
it as :class:`gearing_opt.shell.api.Solution` (``go.Solution``: ``.write``, ``.plot``, ``.shadow_prices``).
Nothing here imports the layers above the optimiser.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..table import Table, as_table

if TYPE_CHECKING:
    import pandas as pd

    from ..files.spec import Problem

__all__ = ["Result", "SCHEDULE_COLUMNS", "BASELINE_COLUMNS"]

#: schedule.csv columns, in order (contract.md, "Outputs")
SCHEDULE_COLUMNS: tuple[str, ...] = (
    "lambda", "velocity_m_s", "dynamic_pressure_Pa", "r", "beta_deg", "gamma_deg", "beta_cmd_deg",
    "gamma_cmd_deg", "alpha_deg", "cl", "lift_N", "L_beta_N_per_deg", "L_eff", "plunge_m",
    "te_hinge_moment_Nm", "le_hinge_moment_Nm", "status", "active_constraints",
)
#: baselines.csv columns, in order
BASELINE_COLUMNS: tuple[str, ...] = (
    "gearing", "r", "lambda", "beta_deg", "gamma_deg", "lift_N", "L_beta_N_per_deg", "L_eff",
    "limiting_constraint",
)


@dataclass(frozen=True)
class Result:
    """A solved schedule (plain data; the user's object is :class:`gearing_opt.shell.api.Solution`).

    Attributes
    ----------
    problem : Problem
    schedule : DataFrame        one row per lambda, :data:`SCHEDULE_COLUMNS` (degrees in ``*_deg``)
    baselines : DataFrame       long format, :data:`BASELINE_COLUMNS`
    scenarios : DataFrame or None   robust-max-lift only: schedule columns plus ``scenario``
    summary : dict              JSON-serialisable; timings under ``"timing"``

    Each table may be given as a :class:`~gearing_opt.table.Table` or a DataFrame; read as an attribute it is a
    DataFrame, through :meth:`table` a Table.
    """

    problem: "Problem"
    schedule: "pd.DataFrame"  # typed as read: a Table given here is read as its DataFrame
    baselines: "pd.DataFrame"
    scenarios: "pd.DataFrame | None"
    summary: dict[str, Any]

    def __getattribute__(self, name: str) -> Any:
        value = object.__getattribute__(self, name)
        if name in _TABLES and isinstance(value, Table):
            return value.frame()
        return value

    def table(self, name: str) -> Table | None:
        """The table ``name`` (``"schedule"``, ``"baselines"``, ``"scenarios"``) without pandas where it was built
        so; a DataFrame is read (and written) through. None where the result has none (``scenarios``)."""
        if name not in _TABLES:
            raise KeyError(name)
        value = object.__getattribute__(self, name)
        return None if value is None else as_table(value)


_TABLES = frozenset({"schedule", "baselines", "scenarios"})
