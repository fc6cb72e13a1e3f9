"""The result of a schedule optimisation: the contract's tables as DataFrames, and the summary.

Plain data: the optimisers build it, :mod:`gearing_opt.shell.output` renders it, and the Python API wraps
it as :class:`gearing_opt.shell.api.Solution` (``go.Solution``: ``.write``, ``.plot``, ``.shadow_prices``).
Nothing here imports the layers above the optimiser.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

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
    """

    problem: "Problem"
    schedule: pd.DataFrame
    baselines: pd.DataFrame
    scenarios: pd.DataFrame | None
    summary: dict[str, Any]
