"""gearing_opt: leading-/trailing-edge control-surface gearing schedules that suppress control reversal.

The public names of ``contract.md``, re-exported explicitly. SI units and radians throughout;
degrees only in problem files, tables and figures, in names ending ``_deg``.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the same names, for type checkers; at run time they are imported on first use
    from .aero.derivatives import Derivatives
    from .api import Result, Solution, SurfacesSolution, WingSolution, flutter, load, solve
    from .model import (
        SectionModel,
        StaticResponse,
        commands_for_gearing,
        control_derivatives,
        control_power,
        dynamic_pressure,
        gearing_reversal_free,
        gearing_rigid,
        lambda_divergence,
        lambda_divergence_effective,
        lambda_from_velocity,
        lambda_reversal,
        lift_effectiveness,
        linear_maps,
        observed_gearing,
        static_response,
        velocity_from_lambda,
    )
    from .aero.cache import clear_derivative_cache
    from .dynamics import (
        FlutterResult,
        FrictionBand,
        computed_flutter_lambda,
        friction_band,
        incremental_steps,
        simulate,
        step_command,
    )
    from .problem import (
        Problem,
        ProblemError,
        load_problem,
        problem_from_dict,
        problem_to_dict,
        problem_warnings,
        replace_problem,
    )
    from .system import (
        LinearAeroelasticSystem,
        OutputLimit,
        SectionParameters,
        Surface,
        section_system,
        system_from_problem,
    )
    from .optimise.surfaces_schedule import SurfacesResult, solve_surfaces
    from .surfaces_problem import SurfacesProblem, load_surfaces_problem
    from .wing.analysis import control_effectiveness, divergence_pressure, reversal_free_gearing, reversal_pressure
    from .wing.problem import WingProblem, load_wing_problem
    from .aero.calibrate import calibrate
    from .aero.provider import derivatives

#: public name -> the module that defines it. Imported on first use (PEP 562): ``import gearing_opt`` and the
#: command line stay light (pandas, scipy.optimize, cvxpy, matplotlib only when a command needs them).
_LAZY: dict[str, str] = {
    "Derivatives": ".aero.derivatives",
    "Result": ".api",
    "Solution": ".api",
    "SurfacesSolution": ".api",
    "WingSolution": ".api",
    "load": ".api",
    "solve": ".api",
    "SectionModel": ".model",
    "StaticResponse": ".model",
    "commands_for_gearing": ".model",
    "control_derivatives": ".model",
    "control_power": ".model",
    "dynamic_pressure": ".model",
    "gearing_reversal_free": ".model",
    "gearing_rigid": ".model",
    "lambda_divergence": ".model",
    "lambda_divergence_effective": ".model",
    "lambda_from_velocity": ".model",
    "lambda_reversal": ".model",
    "lift_effectiveness": ".model",
    "linear_maps": ".model",
    "observed_gearing": ".model",
    "static_response": ".model",
    "velocity_from_lambda": ".model",
    "clear_derivative_cache": ".aero.cache",
    "FlutterResult": ".dynamics",
    "FrictionBand": ".dynamics",
    "computed_flutter_lambda": ".dynamics",
    "flutter": ".api",
    "friction_band": ".dynamics",
    "incremental_steps": ".dynamics",
    "simulate": ".dynamics",
    "step_command": ".dynamics",
    "Problem": ".problem",
    "ProblemError": ".problem",
    "load_problem": ".problem",
    "problem_from_dict": ".problem",
    "problem_to_dict": ".problem",
    "problem_warnings": ".problem",
    "replace_problem": ".problem",
    "LinearAeroelasticSystem": ".system",
    "OutputLimit": ".system",
    "SectionParameters": ".system",
    "Surface": ".system",
    "section_system": ".system",
    "system_from_problem": ".system",
    "SurfacesProblem": ".surfaces_problem",
    "load_surfaces_problem": ".surfaces_problem",
    "SurfacesResult": ".optimise.surfaces_schedule",
    "solve_surfaces": ".optimise.surfaces_schedule",
    "WingProblem": ".wing.problem",
    "load_wing_problem": ".wing.problem",
    "divergence_pressure": ".wing.analysis",
    "control_effectiveness": ".wing.analysis",
    "reversal_pressure": ".wing.analysis",
    "reversal_free_gearing": ".wing.analysis",
    "derivatives": ".aero.provider",
    "calibrate": ".aero.calibrate",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        try:  # a submodule: gearing_opt.optimise, ...
            return importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


#: the one place the version is written (pyproject.toml reads it: ``[tool.setuptools.dynamic]``); a constant, so
#: ``gearing-opt --version`` needs no ``importlib.metadata`` (~40 ms of imports)
__version__ = "0.1.0"

__all__ = [
    "__version__",
    "Derivatives",
    "Problem",
    "ProblemError",
    "load",
    "load_problem",
    "problem_from_dict",
    "problem_to_dict",
    "replace_problem",
    "problem_warnings",
    "clear_derivative_cache",
    "flutter",
    "computed_flutter_lambda",
    "FlutterResult",
    "simulate",
    "friction_band",
    "FrictionBand",
    "step_command",
    "incremental_steps",
    "LinearAeroelasticSystem",
    "Surface",
    "SectionParameters",
    "section_system",
    "system_from_problem",
    "OutputLimit",
    "SectionModel",
    "StaticResponse",
    "static_response",
    "commands_for_gearing",
    "control_derivatives",
    "control_power",
    "dynamic_pressure",
    "gearing_reversal_free",
    "gearing_rigid",
    "lambda_divergence",
    "lambda_divergence_effective",
    "lambda_from_velocity",
    "lambda_reversal",
    "lift_effectiveness",
    "linear_maps",
    "observed_gearing",
    "velocity_from_lambda",
    "derivatives",
    "solve",
    "calibrate",
    "Solution",
    "Result",
    "SurfacesSolution",
    "WingSolution",
    "SurfacesProblem",
    "load_surfaces_problem",
    "SurfacesResult",
    "solve_surfaces",
    "WingProblem",
    "load_wing_problem",
    "divergence_pressure",
    "control_effectiveness",
    "reversal_pressure",
    "reversal_free_gearing",
]
