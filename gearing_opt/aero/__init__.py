"""Aerodynamic derivative providers: the paper's tables, thin-airfoil theory, panel method, NeuralFoil."""

from .derivatives import DERIVATIVE_FIELDS, HINGE_FIELDS, Derivatives
from .paper import paper_derivatives, paper_standard_errors, paper_system_parameters

__all__ = ["DERIVATIVE_FIELDS", "HINGE_FIELDS", "Derivatives", "paper_derivatives", "paper_standard_errors",
           "paper_system_parameters"]
