"""Section lift and quarter-chord moment as functions of (alpha, beta, gamma), for numpy and CasADi.

Each model is written once, elementwise, with the math module passed in (``xp`` = ``numpy`` or
``casadi``), so the numpy model layer and the CasADi optimiser evaluate one definition.

- :class:`LinearLift`: C_L = C_l_alpha alpha + C_l_beta beta + C_l_gamma gamma (Eq. 2a),
  C_m = C_m_alpha alpha + C_m_beta beta + C_m_gamma gamma (Eq. 2b).
- :class:`SaturatingLift`: C_L = cl_sat tanh(C_L,linear / cl_sat), C_m linear; the pitching moment
  about the elastic axis then carries the saturated lift through e (a smooth stand-in for the flow
  separation the paper blames for its disagreement with experiment).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

from ..aero.derivatives import Derivatives

__all__ = ["LiftModel", "LinearLift", "SaturatingLift"]


class LiftModel(Protocol):
    """C_L and C_m (about c/4) of the section; angles in [rad].

    ``linear`` is read-only (a property here) so frozen dataclasses satisfy the protocol. ``xp`` is
    the math module (``numpy`` or ``casadi``); callers always pass it (linear models ignore it).
    """

    @property
    def linear(self) -> bool: ...

    def cl(self, alpha: Any, beta: Any, gamma: Any, xp: Any) -> Any: ...

    def cm(self, alpha: Any, beta: Any, gamma: Any, xp: Any) -> Any: ...


@dataclass(frozen=True)
class LinearLift:
    """Linear aerodynamics (paper Eqs. 2a, 2b)."""

    d: Derivatives
    linear: bool = True

    def cl(self, alpha: Any, beta: Any, gamma: Any, xp: Any = None) -> Any:
        return self.d.cl_alpha * alpha + self.d.cl_beta * beta + self.d.cl_gamma * gamma

    def cm(self, alpha: Any, beta: Any, gamma: Any, xp: Any = None) -> Any:
        return self.d.cm_alpha * alpha + self.d.cm_beta * beta + self.d.cm_gamma * gamma


@dataclass(frozen=True)
class SaturatingLift:
    """C_L = cl_saturation * tanh(C_L,linear / cl_saturation); C_m linear. ``cl_saturation`` > 0 [-]."""

    d: Derivatives
    cl_saturation: float
    linear: bool = False

    def cl(self, alpha: Any, beta: Any, gamma: Any, xp: Any) -> Any:
        lin = LinearLift(self.d).cl(alpha, beta, gamma)
        return self.cl_saturation * xp.tanh(lin / self.cl_saturation)

    def cm(self, alpha: Any, beta: Any, gamma: Any, xp: Any = None) -> Any:
        return LinearLift(self.d).cm(alpha, beta, gamma)
