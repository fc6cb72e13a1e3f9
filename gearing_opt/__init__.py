"""gearing_opt: leading-/trailing-edge control-surface gearing schedules that suppress control reversal.

The public names of ``contract.md``, re-exported explicitly. SI units and radians throughout;
degrees only in problem files, tables and figures, in names ending ``_deg``.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the same names, for type checkers; at run time they are imported on first use
    from .aero.cache import clear_derivative_cache
    from .aero.calibrate import calibrate
    from .aero.derivatives import Derivatives
    from .aero.provider import derivatives
    from .shell.api import Result, Solution, SurfacesSolution, WingSolution, flutter, load, solve
    from .dynamics import (FlutterResult, FrictionBand, computed_flutter_lambda, friction_band, incremental_steps,
                           simulate, step_command)
    from .model import (SectionModel, StaticResponse, commands_for_gearing, control_derivatives, control_power,
                        dynamic_pressure, gearing_reversal_free, gearing_rigid, lambda_divergence,
                        lambda_divergence_effective, lambda_from_velocity, lambda_reversal, lift_effectiveness,
                        linear_maps, observed_gearing, static_response, velocity_from_lambda)
    from .optimise.surfaces.schedule import SurfacesResult, solve_surfaces
    from .files.section import (Problem, ProblemError, load_problem, problem_from_dict, problem_to_dict, problem_warnings,
                                replace_problem)
    from .files.surfaces import SurfacesProblem, load_surfaces_problem
    from .system import (LinearAeroelasticSystem, OutputLimit, SectionParameters, Surface, section_system,
                         system_from_problem)
    from .wing.analysis import control_effectiveness, divergence_pressure, reversal_free_gearing, reversal_pressure
    from .files.wing import WingProblem, load_wing_problem

#: module -> the public names it defines (the names above). Imported on first use (PEP 562): ``import gearing_opt``
#: and the command line stay light (pandas, scipy.optimize, cvxpy, matplotlib only when a command needs them).
_PUBLIC: dict[str, str] = {
    ".aero.derivatives": "Derivatives",
    ".shell.api": "Result Solution SurfacesSolution WingSolution load solve flutter",
    ".model": "SectionModel StaticResponse commands_for_gearing control_derivatives control_power dynamic_pressure "
              "gearing_reversal_free gearing_rigid lambda_divergence lambda_divergence_effective lambda_from_velocity "
              "lambda_reversal lift_effectiveness linear_maps observed_gearing static_response velocity_from_lambda",
    ".aero.cache": "clear_derivative_cache",
    ".dynamics": "FlutterResult FrictionBand computed_flutter_lambda friction_band incremental_steps simulate "
                 "step_command",
    ".files.section": "Problem ProblemError load_problem problem_from_dict problem_to_dict problem_warnings replace_problem",
    ".system": "LinearAeroelasticSystem OutputLimit SectionParameters Surface section_system system_from_problem",
    ".files.surfaces": "SurfacesProblem load_surfaces_problem",
    ".optimise.surfaces.schedule": "SurfacesResult solve_surfaces",
    ".files.wing": "WingProblem load_wing_problem",
    ".wing.analysis": "divergence_pressure control_effectiveness reversal_pressure reversal_free_gearing",
    ".aero.provider": "derivatives",
    ".aero.calibrate": "calibrate",
}
#: public name -> the module that defines it
_LAZY: dict[str, str] = {name: module for module, names in _PUBLIC.items() for name in names.split()}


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

#: the public names (the keys of _LAZY and the version; a literal, for type checkers and linters)
__all__ = ["__version__", "Derivatives", "Problem", "ProblemError", "load", "load_problem", "problem_from_dict",
           "problem_to_dict", "replace_problem", "problem_warnings", "clear_derivative_cache", "flutter",
           "computed_flutter_lambda", "FlutterResult", "simulate", "friction_band", "FrictionBand", "step_command",
           "incremental_steps", "LinearAeroelasticSystem", "Surface", "SectionParameters", "section_system",
           "system_from_problem", "OutputLimit", "SectionModel", "StaticResponse", "static_response",
           "commands_for_gearing", "control_derivatives", "control_power", "dynamic_pressure", "gearing_reversal_free",
           "gearing_rigid", "lambda_divergence", "lambda_divergence_effective", "lambda_from_velocity",
           "lambda_reversal", "lift_effectiveness", "linear_maps", "observed_gearing", "velocity_from_lambda",
           "derivatives", "solve", "calibrate", "Solution", "Result", "SurfacesSolution", "WingSolution",
           "SurfacesProblem", "load_surfaces_problem", "SurfacesResult", "solve_surfaces", "WingProblem",
           "load_wing_problem", "divergence_pressure", "control_effectiveness", "reversal_pressure",
           "reversal_free_gearing"]
