"""What ``gearing-opt check`` reports without failing for a ``[[surface]]`` file (the te/le files' warnings,
:func:`gearing_opt.files.section.problem_warnings`, for n surfaces), one line each:

- grid points that will be ``excluded-divergence`` / ``excluded-flutter`` (the margins applied at
  lambda (1 + q_margin), as the solve applies them);
- a ``[limits] flutter_lambda`` with compliant servos (a published flutter point is normally the rigid-servo
  one; compliant surfaces can flutter lower), or compliant servos and no flutter point at all;
- a surface with neither ``deflection_deg`` nor ``command_deg``: only the other limits (alpha, LE incidence,
  torque, C_L) then bound it, and the linear derivatives are used at whatever deflection they allow;
- each physical key not given (:mod:`gearing_opt.files.unstated`): ``stiffness_Nm_per_rad`` (a rigid servo),
  ``torque_limit_Nm`` (hinge moments not limited), ``[limits] flutter_lambda`` with rigid servos (no flutter
  limit; compliant servos have their own line above).
"""

from __future__ import annotations

import math

from ..margin import exclusion_warnings
from ...files.surfaces import SurfacesProblem
from ...system.section import section_system
from ...files.unstated import NO_GIVEN_FLUTTER, NOT_LIMITED, RIGID, surface_label, unstated_warnings

__all__ = ["surfaces_warnings", "unlimited_surfaces"]


def _margins(problem: SurfacesProblem, file: str) -> list[str]:
    sec = problem.section
    lam_div = section_system(sec, problem.surfaces).divergence_pressure() * sec.area * sec.chord / sec.k_alpha
    lam_f = problem.flutter_lambda if problem.flutter_lambda is not None else math.inf
    return exclusion_warnings(file, problem.lambdas, lam_div, problem.divergence_margin, "lambda_DIV", lam_f,
                              problem.flutter_margin, "[limits] flutter_lambda", problem.q_margin)


def _flutter(problem: SurfacesProblem, file: str) -> list[str]:
    compliant = [s.name for s in problem.surfaces if math.isfinite(s.stiffness)]
    if not compliant:
        return []
    names = ", ".join(compliant)
    if problem.flutter_lambda is not None:
        return [f"{file}: warning: [limits] flutter_lambda = {problem.flutter_lambda:.4g} with compliant servos "
                f"({names}) may be unconservative: a published flutter point is normally the rigid-servo one, and "
                "compliant surfaces can flutter lower (docs/dynamics.md)"]
    return [f"{file}: warning: compliant servos ({names}) and no flutter point ([limits] flutter_lambda): the "
            "schedule is not limited by flutter, which compliant surfaces can bring low (docs/dynamics.md)"]


def unlimited_surfaces(problem: SurfacesProblem) -> tuple[str, ...]:
    """The surfaces with neither a deflection nor a command limit (only the other limits bound them)."""
    limited = {lim.output for lim in problem.limits}
    return tuple(s.name for s in problem.surfaces if s.name not in limited and f"{s.name}_cmd" not in limited)


def _unlimited(problem: SurfacesProblem, file: str) -> list[str]:
    return [f"{file}: warning: [[surface]] \"{name}\" has neither deflection_deg nor command_deg: only the other "
            "limits bound it, and its linear derivatives are used at whatever deflection they allow"
            for name in unlimited_surfaces(problem)]


def _unstated(problem: SurfacesProblem) -> list[tuple[str, str]]:
    free = [s.name for s in problem.surfaces if s.torque_limit is None]
    out = [(surface_label("stiffness_Nm_per_rad", problem.unstated_stiffness), RIGID)] \
        if problem.unstated_stiffness else []
    out += [(surface_label("torque_limit_Nm", free), NOT_LIMITED)] if free else []
    if problem.flutter_lambda is None and all(math.isinf(s.stiffness) for s in problem.surfaces):
        out.append(("[limits] flutter_lambda", NO_GIVEN_FLUTTER))  # a [[surface]] file takes no [inertia] yet
    return out


def surfaces_warnings(problem: SurfacesProblem) -> list[str]:
    """The check's warnings of a ``[[surface]]`` problem (module docstring); [] when there are none."""
    file = problem.file
    return (_margins(problem, file) + _flutter(problem, file) + _unlimited(problem, file)
            + unstated_warnings(file, _unstated(problem)))
