"""Today's two-surface problem (the te/le keys) as a system, named limits and a q grid.

The edge of the package where a :class:`~gearing_opt.files.section.Problem` is read: the builders and the
system optimiser never see one. ``[limits]`` keys map to outputs as

    te_deflection -> te            le_deflection -> le            te_command -> te_cmd
    le_command    -> le_cmd        alpha         -> alpha         le_incidence -> le_incidence
    cl_max        -> cl            te_torque     -> te_hinge_moment   le_torque -> le_hinge_moment

(the torques only with ``torque = true``), in the order a ``[[surface]]`` file's limits take (alpha, cl, then
each surface's deflection, command, incidence and hinge moment).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..model.conversions import dynamic_pressure_from_lambda
from ..model.equilibrium import SectionModel
from .limits import OutputLimit
from .linear import LinearAeroelasticSystem
from .section import system_from_model

if TYPE_CHECKING:
    from ..files.spec import Problem

__all__ = ["SHORTHAND_OUTPUTS", "system_from_problem", "limits_from_problem", "pressures_from_problem",
           "min_effort_target"]

#: ``[limits]`` name of the two-surface shorthand -> output of the system
SHORTHAND_OUTPUTS: dict[str, str] = {
    "te_deflection": "te", "le_deflection": "le", "te_command": "te_cmd", "le_command": "le_cmd",
    "alpha": "alpha", "le_incidence": "le_incidence", "cl_max": "cl",
    "te_torque": "te_hinge_moment", "le_torque": "le_hinge_moment",
}


def system_from_problem(problem: "Problem", *, rigid: bool = False) -> LinearAeroelasticSystem:
    """The te/le system of a problem (its nominal derivatives and servos; ``rigid`` drops the springs)."""
    act = problem.actuators
    return system_from_model(SectionModel.from_problem(problem, rigid=rigid),
                             te_torque_limit=act.te_torque_limit, le_torque_limit=act.le_torque_limit)


def limits_from_problem(problem: "Problem") -> tuple[OutputLimit, ...]:
    """The problem's ``[limits]`` (and servo torques) as limits on named outputs, SI units."""
    lim, act = problem.limits, problem.actuators
    # in the order a [[surface]] file's limits take (the section's, then each surface's): the same LP
    values: dict[str, float | None] = {
        "alpha": lim.alpha, "cl_max": lim.cl_max,
        "te_deflection": lim.te_deflection, "te_command": lim.te_command,
        "te_torque": act.te_torque_limit if lim.torque else None,
        "le_deflection": lim.le_deflection, "le_command": lim.le_command, "le_incidence": lim.le_incidence,
        "le_torque": act.le_torque_limit if lim.torque else None,
    }
    return tuple(OutputLimit(output=SHORTHAND_OUTPUTS[k], bound=float(v)) for k, v in values.items() if v is not None)


def pressures_from_problem(problem: "Problem") -> np.ndarray:
    """The schedule's dynamic pressures [Pa] (q = lambda k_alpha / (S c), model/conversions.py)."""
    return dynamic_pressure_from_lambda(problem.section, problem.lambdas())


def min_effort_target(problem: "Problem", q: np.ndarray) -> np.ndarray:
    """min-effort's lift target [N]: target * q S C_l_beta beta_held (the rigid wing's TE-only lift)."""
    b = problem.schedule.held_te_deflection()
    return problem.schedule.target * np.asarray(q, float) * problem.section.area * problem.derivatives.cl_beta * b
