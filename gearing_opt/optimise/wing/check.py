"""What ``gearing-opt check`` reports without failing for a wing file (:func:`wing_warnings`), apart from the
wing optimiser so that ``check`` imports no LP solver (scipy.optimize, scipy.sparse)."""

from __future__ import annotations

import math

import numpy as np

from ...system.linear import LinearAeroelasticSystem
from ...files.unstated import NO_WING_FLUTTER, NOT_LIMITED, RIGID, surface_label, unstated_warnings
from ...wing.builder import wing_system
from ...wing.geometry import le_incidence_strips
from ...files.wing import WingProblem
from ..margin import exclusion_warnings, included_points

__all__ = ["wing_warnings"]


def wing_warnings(problem: WingProblem) -> list[str]:
    """What ``gearing-opt check`` reports without failing for a wing file: a limit whose output map is
    parallel to the objective's at every included point (|cos| >= 1 - 1e-9 between the rows of the output
    maps), so the limit caps the objective itself and the LP picks an arbitrary vertex among equal optima
    (an unswept wing's root_bending and roll_moment, for instance; max-roll and max-lift only); a leading-edge
    surface whose nose incidence no ``[limits] le_incidence_deg`` bounds; and each physical key not given
    (:mod:`gearing_opt.files.unstated`: a servo stiffness -> rigid, a torque limit -> none)."""
    system = wing_system(problem.model)
    q_d = system.divergence_pressure()
    q_f = math.inf
    if problem.inertia is not None:
        from ...wing.flutter import wing_flutter  # the unsteady model only for a wing that has inertia keys

        q_f = wing_flutter(problem).limit_lambda
    out = exclusion_warnings(problem.file, problem.q, q_d, problem.divergence_margin, "q_D", q_f,
                             problem.flutter_margin if math.isfinite(q_f) else 0.0,
                             "from the wing's inertia (natural modes, Theodorsen, p-k)" if math.isfinite(q_f)
                             else "", q_margin=problem.q_margin, variable="q", unit=" Pa")
    limited = {lim.output for lim in problem.limits}
    nose_free = sorted({problem.model.names[j] for j, _, name in le_incidence_strips(problem.model)
                        if name not in limited})
    if nose_free:
        out.append(f"{problem.file}: warning: [limits] no le_incidence_deg: the flow angle at the drooped nose of "
                   f"{', '.join(nose_free)} (alpha_n - delta on its strips) is not limited, so the schedule may droop it "
                   "past leading-edge separation (the section problems take 12 deg)")
    free = [ws.name for ws in problem.model.surfaces if ws.surface.torque_limit is None]
    unstated = [(surface_label("stiffness_Nm_per_rad", problem.unstated_stiffness), RIGID)] \
        if problem.unstated_stiffness else []
    unstated += [(surface_label("torque_limit_Nm", free), NOT_LIMITED)] if free else []
    if problem.inertia is None:
        unstated.append(("[wing] mass_kg_per_m, cg_axis, pitch_inertia_kg_m", NO_WING_FLUTTER))
    return out + _parallel_limits(problem, system, q_d) + unstated_warnings(problem.file, unstated)


def _parallel_limits(problem: WingProblem, system: LinearAeroelasticSystem, q_d: float) -> list[str]:
    """The lines of :func:`wing_warnings` for limits parallel to the objective."""
    out: list[str] = []
    out_name = {"max-roll": "roll_moment", "max-lift": "lift"}.get(problem.objective)
    if out_name is None or len(problem.model.names) < 2:  # one surface: every map is parallel, the optimum unique
        return out
    inc = included_points(problem.q, q_d, problem.divergence_margin, problem.q_margin)
    if not np.any(inc):
        return out
    maps = system.output_maps(problem.q[inc])
    obj = maps[out_name]
    for lim in problem.limits:
        row = maps[lim.output]
        num = np.abs(np.sum(row * obj, axis=1))
        den = np.linalg.norm(row, axis=1) * np.linalg.norm(obj, axis=1)
        if np.all(den > 0) and np.all(num >= (1.0 - 1e-9) * den):
            out.append(f"{problem.file}: warning: [limits] the limit on {lim.output} is parallel to the objective "
                       f"({out_name}) at every point: it caps the objective itself ({lim.output} <= {lim.bound:g} "
                       "fixes it), so the optimum gains nothing over a baseline once it binds and the commands "
                       "are an arbitrary vertex among equal optima")
    return out
