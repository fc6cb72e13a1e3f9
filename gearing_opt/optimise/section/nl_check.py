"""Independent check of a point returned by the nonlinear optimiser, before it is reported.

For the servo commands the NLP returned, the static equilibrium is solved again from scratch by
``scipy.optimize.root`` on :func:`gearing_opt.model.equilibrium.residual` with ``xp = numpy`` (the
same formula IPOPT saw, evaluated by another backend and another algorithm). The point passes when

1. the root solve converges with every residual below :data:`RESIDUAL_TOL` [rad],
2. the root is the state IPOPT returned (no jump to another equilibrium branch),
3. the state lies inside a table lift model's grid (the B-spline does not extrapolate), and
4. every limit holds (:func:`gearing_opt.optimise.limits.check_limits`, relative tolerance
   :data:`~gearing_opt.optimise.limits.CHECK_TOL`).

The reported state is the root solve's, not IPOPT's.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy import optimize

from ...model.equilibrium import SectionModel, residual
from ...model.response import StaticResponse, response_from_state
from ...model.table_lift import TableLift
from ..limits import CHECK_TOL, check_limits

if TYPE_CHECKING:
    from ...files.spec import Problem

__all__ = ["PointCheck", "equilibrium_root", "check_point", "RESIDUAL_TOL", "STATE_TOL"]

#: largest equilibrium residual accepted [rad]
RESIDUAL_TOL = 1e-9
#: largest distance between IPOPT's state and the root solve's [rad]
STATE_TOL = 1e-6


@dataclass(frozen=True)
class PointCheck:
    """Outcome of :func:`check_point`.

    Attributes
    ----------
    ok : bool
    x : ndarray (3,)          (alpha, beta, gamma) from the root solve [rad]
    residual : float          max |residual| at ``x`` [rad]
    violated : list[str]      limit names violated (empty when all hold)
    reason : str              why the point failed ("" when ok)
    resp : StaticResponse     the point's response (1-element arrays) from the root solve's state
    """

    ok: bool
    x: np.ndarray
    residual: float
    violated: list[str] = field(default_factory=list)
    reason: str = ""
    resp: StaticResponse | None = None


def equilibrium_root(m: SectionModel, lam: float, u: tuple[float, float], x0: np.ndarray) -> tuple[np.ndarray, float, bool]:
    """Solve ``residual(m, lam, x, u) = 0`` for x = (alpha, beta, gamma) [rad] from ``x0``.

    Returns the state, the largest |residual| there [rad] and whether scipy reported success.
    """

    def fun(x: np.ndarray) -> np.ndarray:
        return np.array([float(np.asarray(r)) for r in residual(m, lam, (x[0], x[1], x[2]), u, xp=np)])

    sol = optimize.root(fun, np.asarray(x0, dtype=float), method="hybr", options={"xtol": 1e-15})
    x = np.asarray(sol.x, dtype=float)
    if not np.all(np.isfinite(x)):
        return x, float("inf"), False
    return x, float(np.max(np.abs(fun(x)))), bool(sol.success) or float(np.max(np.abs(fun(x)))) < RESIDUAL_TOL


def check_point(problem: "Problem", m: SectionModel, lam: float, u: tuple[float, float], x_nlp: np.ndarray,
                tol: float = CHECK_TOL) -> PointCheck:
    """Check the NLP's commands ``u`` [rad] and state ``x_nlp`` [rad] at ``lam`` (see the module docstring)."""
    x, res, _ = equilibrium_root(m, lam, u, x_nlp)
    if not np.isfinite(res) or res >= RESIDUAL_TOL:
        return PointCheck(False, x, res, reason=f"equilibrium residual {res:.3g} >= {RESIDUAL_TOL:g} after the root solve")
    if float(np.max(np.abs(x - np.asarray(x_nlp)))) > STATE_TOL:
        return PointCheck(False, x, res, reason="the root solve found another equilibrium than the NLP's")
    lift = m.lift
    if isinstance(lift, TableLift) and not bool(lift.inside(x[0], x[1], x[2], tol=1e-9)):
        return PointCheck(False, x, res, reason="the state lies outside the lift table's grid")

    def one(v: Any) -> np.ndarray:
        return np.atleast_1d(np.asarray(v, dtype=float))

    resp = response_from_state(m, one(lam), one(x[0]), one(x[1]), one(x[2]), one(u[0]), one(u[1]))
    bad = check_limits(problem, resp, tol)[0]
    if bad:
        return PointCheck(False, x, res, violated=bad, reason=f"violates {', '.join(bad)}", resp=resp)
    return PointCheck(True, x, res, resp=resp)
