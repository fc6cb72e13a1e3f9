"""Dynamic aeroelasticity of the section: Theodorsen aerodynamics, flutter, divergence and time response.

Reads only downward (problem types, aero, model); nothing here imports the optimiser, the report or the CLI
(the CLI's ``flutter`` subcommand is :mod:`gearing_opt.shell.flutter`, in the shell).
"""

from .commands import StepCommands, incremental_steps, step_command
from .flutter import FlutterResult, computed_flutter_lambda, dynamic_divergence_lambda, flutter
from .model import DynamicModel, dynamic_model
from .simulate import FrictionBand, friction_band, simulate
from .theodorsen import jones_approximation, theodorsen_function, unsteady_thin_airfoil

__all__ = ["FlutterResult", "flutter", "computed_flutter_lambda", "dynamic_divergence_lambda", "DynamicModel",
           "dynamic_model", "theodorsen_function", "jones_approximation", "unsteady_thin_airfoil", "simulate",
           "friction_band", "FrictionBand", "StepCommands", "step_command", "incremental_steps"]
