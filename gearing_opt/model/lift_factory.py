"""The lift model a problem asks for (``[aero] lift_model``): linear, saturating or table."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..aero.derivatives import Derivatives
from ..options import LIFT_MODELS as LIFT_MODEL_KINDS
from .lift_models import LiftModel, LinearLift, SaturatingLift
from .table_lift import TableLift

if TYPE_CHECKING:
    from ..files.spec import Problem

__all__ = ["lift_model_for", "LIFT_MODEL_KINDS"]



def lift_model_for(problem: "Problem", derivatives: Derivatives | None = None) -> LiftModel:
    """The problem's lift model built on ``derivatives`` (default: the problem's own set).

    - ``linear``: :class:`LinearLift` (paper Eqs. 2a, 2b);
    - ``saturating``: :class:`SaturatingLift` with ``[aero] cl_saturation``;
    - ``table``: :class:`TableLift` on ``[aero] table`` (C_L and C_m from the table; the hinge
      moments still come from ``derivatives``).
    """
    d = derivatives if derivatives is not None else problem.derivatives
    kind = problem.aero.lift_model
    if kind == "linear":
        return LinearLift(d)
    if kind == "saturating":
        if problem.aero.cl_saturation is None:
            raise ValueError("lift_model = 'saturating' needs cl_saturation")
        return SaturatingLift(d, float(problem.aero.cl_saturation))
    if kind == "table":
        if problem.aero.table is None:
            raise ValueError("lift_model = 'table' needs a table path")
        return TableLift(d, problem.aero.table)
    raise ValueError(f"lift_model must be one of {', '.join(LIFT_MODEL_KINDS)}, got {kind!r}")
