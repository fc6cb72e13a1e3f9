"""``solve(problem)``: dispatch to the convex or the nonlinear optimiser (``[schedule] solver``)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..options import SOLVERS

if TYPE_CHECKING:
    from ..files.spec import Problem
    from .result import Result

__all__ = ["solve"]


def solve(problem: "Problem", solver: str | None = None, **kwargs: Any) -> "Result":
    """Optimise a problem's schedule.

    Parameters
    ----------
    problem : Problem
    solver : "convex" | "nonlinear", optional
        Overrides ``[schedule] solver``. ``"convex"``: cvxpy/Clarabel LPs on the linear model
        (:func:`gearing_opt.optimise.section.convex.solve_convex`; keyword ``backend="clarabel"|"cvxpy"``);
        ``"nonlinear"``: CasADi/IPOPT (:func:`gearing_opt.optimise.section.nonlinear.solve_nonlinear`).

    Returns
    -------
    Result
    """
    solver = solver or problem.schedule.solver
    if solver == "convex":
        if problem.aero.lift_model != "linear":
            raise ValueError(f"solver 'convex' needs lift_model 'linear', got {problem.aero.lift_model!r}; "
                             "use solver 'nonlinear'")
        from .section.convex import solve_convex

        return _with_friction(solve_convex(problem, **kwargs))
    if solver == "nonlinear":
        from .section.nonlinear import solve_nonlinear

        return _with_friction(solve_nonlinear(problem, **kwargs))
    raise ValueError(f"solver must be one of {', '.join(SOLVERS)}, got {solver!r}")


def _with_friction(result: "Result") -> "Result":
    """With ``[inertia]``: the friction dead band's columns and summary entry (:mod:`.friction`)."""
    if getattr(result.problem, "inertia", None) is None:
        return result
    from .section.friction import add_friction_columns

    return add_friction_columns(result)
