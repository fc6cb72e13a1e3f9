"""The design limits of ``[limits]`` as rows of the optimisers, and their check on a response.

Every limit is a symmetric bound ``|y| <= bound`` on one output ``y`` of the static model. For the
linear model each output is ``y = coef @ u`` with ``u = (beta_cmd, gamma_cmd)`` [rad], so a limit is
a :class:`LimitRow`. :func:`check_limits` evaluates the same limits on any
:class:`~gearing_opt.model.response.StaticResponse` (linear or not), which is how every returned
point is certified.

Names (used in ``active_constraints``, ``limiting_constraint`` and the shadow prices):
``te_deflection`` |beta|, ``le_deflection`` |gamma| (actual), ``te_command`` |beta_cmd|,
``le_command`` |gamma_cmd|, ``alpha`` |alpha|, ``le_incidence`` |alpha - gamma|, ``cl_max`` |C_L|,
``te_torque`` |H_te|, ``le_torque`` |H_le| (only with ``torque = true``).

References
----------
docs/physics.md, "Limits the design must respect".
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from ..model.response import LinearMaps, StaticResponse
    from ..files.spec import Problem

__all__ = ["LIMIT_NAMES", "LimitRow", "LimitSpec", "limit_specs", "limit_rows", "limit_values", "check_limits",
           "binding_limits", "CHECK_TOL"]

Unit = Literal["rad", "-", "N m"]

#: every limit name, in the order rows are built and names are reported
LIMIT_NAMES: tuple[str, ...] = ("te_deflection", "le_deflection", "te_command", "le_command", "alpha",
                                "le_incidence", "cl_max", "te_torque", "le_torque")

#: relative tolerance of the certification (|y| <= bound (1 + tol))
CHECK_TOL = 1e-7

# limit name -> (output attribute of LinearMaps / StaticResponse, unit)
_OUTPUT: dict[str, tuple[str, Unit]] = {
    "te_deflection": ("beta", "rad"),
    "le_deflection": ("gamma", "rad"),
    "te_command": ("beta_cmd", "rad"),
    "le_command": ("gamma_cmd", "rad"),
    "alpha": ("alpha", "rad"),
    "le_incidence": ("le_incidence", "rad"),
    "cl_max": ("cl", "-"),
    "te_torque": ("te_hinge_moment", "N m"),
    "le_torque": ("le_hinge_moment", "N m"),
}


@dataclass(frozen=True)
class LimitSpec:
    """One enforced limit: ``|output| <= bound``.

    Parameters
    ----------
    name : str      one of :data:`LIMIT_NAMES`
    output : str    attribute of LinearMaps / StaticResponse it bounds
    bound : float   [rad], [-] or [N m] (see ``unit``), > 0
    unit : str      ``"rad"``, ``"-"`` or ``"N m"``
    """

    name: str
    output: str
    bound: float
    unit: Unit


@dataclass(frozen=True)
class LimitRow:
    """A limit as a row of the convex problem: ``|coef @ u| <= bound`` at each lambda.

    Parameters
    ----------
    name : str
    coef : ndarray (n, 2)   output per unit (beta_cmd, gamma_cmd) [unit/rad]
    bound : ndarray (n,)    [unit]
    unit : str
    """

    name: str
    coef: np.ndarray
    bound: np.ndarray
    unit: Unit


def limit_specs(problem: "Problem") -> list[LimitSpec]:
    """The limits a problem enforces, in :data:`LIMIT_NAMES` order (omitted ones are absent)."""
    lim, act = problem.limits, problem.actuators
    values: dict[str, float | None] = {
        "te_deflection": lim.te_deflection, "le_deflection": lim.le_deflection,
        "te_command": lim.te_command, "le_command": lim.le_command, "alpha": lim.alpha,
        "le_incidence": lim.le_incidence, "cl_max": lim.cl_max,
        "te_torque": act.te_torque_limit if lim.torque else None,
        "le_torque": act.le_torque_limit if lim.torque else None,
    }
    out = []
    for name in LIMIT_NAMES:
        bound = values[name]
        if bound is None:
            continue
        output, unit = _OUTPUT[name]
        out.append(LimitSpec(name=name, output=output, bound=float(bound), unit=unit))
    return out


def limit_rows(problem: "Problem", maps: "LinearMaps", lam: ArrayLike | None = None) -> list[LimitRow]:
    """The problem's limits as rows ``|coef @ u| <= bound`` of the linear maps.

    Parameters
    ----------
    problem : Problem
    maps : LinearMaps       from :func:`gearing_opt.model.response.linear_maps` at the lambdas
    lam : array_like, optional  the lambdas [-] (unused: the maps carry them; kept for the interface)
    """
    n = maps.lam.shape[0]
    return [LimitRow(name=s.name, coef=np.asarray(getattr(maps, s.output), dtype=float),
                     bound=np.full(n, s.bound), unit=s.unit) for s in limit_specs(problem)]


def limit_values(problem: "Problem", resp: "StaticResponse") -> list[tuple[LimitSpec, np.ndarray]]:
    """Each enforced limit with the bounded output's value in ``resp`` (same shape as ``resp.lam``)."""
    return [(s, np.asarray(getattr(resp, s.output), dtype=float)) for s in limit_specs(problem)]


def check_limits(problem: "Problem", resp: "StaticResponse", tol: float = CHECK_TOL) -> list[list[str]]:
    """Names of the limits each point of a (1-D) response violates; ``[]`` where all hold.

    A limit holds when ``|y| <= bound (1 + tol)``. Points whose response is NaN (not solved)
    pass. Model-agnostic: works for any lift model's :class:`StaticResponse`.
    """
    n = np.atleast_1d(resp.lam).shape[0]
    out: list[list[str]] = [[] for _ in range(n)]
    for spec, y in limit_values(problem, resp):
        bad = np.atleast_1d(np.abs(y) > spec.bound * (1.0 + tol))
        for i in np.flatnonzero(bad):
            out[i].append(spec.name)
    return out


def binding_limits(problem: "Problem", resp: "StaticResponse", rel: float = 1e-6) -> list[list[str]]:
    """Names of the limits that bind at each point: ``|y| >= bound (1 - rel)``."""
    n = np.atleast_1d(resp.lam).shape[0]
    out: list[list[str]] = [[] for _ in range(n)]
    for spec, y in limit_values(problem, resp):
        hit = np.atleast_1d(np.abs(y) >= spec.bound * (1.0 - rel))
        for i in np.flatnonzero(hit):
            out[i].append(spec.name)
    return out
