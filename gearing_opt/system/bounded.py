"""Is an output's maximum finite on a system's limits? The load-time boundedness check (model level).

At each dynamic pressure every limit ``|y_k| <= b_k`` of a :class:`LinearAeroelasticSystem` is a two-sided row
``|M_k(q) u| <= b_k`` on the m commands (``M_k`` its output map), and a held output ``y_j = f_j`` an equality
row. The maximum of the objective ``c(q) . u`` is then finite exactly when ``c`` lies in the row space of
the limits and equalities: the exact n-dimensional recession test of :mod:`gearing_opt.system.recession`.
The contract's "a problem whose limits leave the lift unbounded is an error that says which limit is
missing" is this test on the problem's system (``gearing_opt.files.section``: the te/le file's nominal derivatives,
linear lift; the ``[[surface]]`` and wing optimisers run the same test per point before solving).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ..model.conversions import dynamic_pressure_from_lambda
from .limits import OutputLimit
from .linear import LinearAeroelasticSystem
from .recession import recession
from .shorthand import limits_from_problem, system_from_problem

if TYPE_CHECKING:
    from ..files.spec import Problem

__all__ = ["unbounded_points", "unbounded_lambdas"]


def unbounded_points(system: LinearAeroelasticSystem, q: ArrayLike, limits: Sequence[OutputLimit],
                     objective: str, held: Sequence[str] = ()) -> np.ndarray:
    """Per pressure of ``q`` [Pa] (1-D, >= 0, no divergence pressure): does output ``objective`` have no finite
    maximum on ``limits``, with the outputs ``held`` fixed? (nq,) bool.

    Raises
    ------
    KeyError             an output (of a limit, ``objective`` or ``held``) the system does not have
    SingularSystemError  a pressure at which the static system has no equilibrium
    """
    maps = system.output_maps(q)
    nq, m = maps.q.shape[0], len(system.inputs)
    rows = np.stack([maps[lim.output] for lim in limits], axis=1) if limits else np.zeros((nq, 0, m))
    equalities = np.stack([maps[h] for h in held], axis=1) if held else None
    return recession(rows, maps[objective], equalities).unbounded


def unbounded_lambdas(problem: "Problem", lam: ArrayLike) -> list[float]:
    """The lambdas > 0 of ``lam`` at which a te/le problem's lift has no finite maximum: :func:`unbounded_points`
    on its system (nominal derivatives, linear lift, servos as given) with every limit it enforces, the actual TE
    deflection ``te`` held for max-control-power. min-effort (bounded below) is never unbounded."""
    lv = np.atleast_1d(np.asarray(lam, dtype=float))
    lv = lv[lv > 0]
    objective = problem.schedule.objective
    if objective == "min-effort" or lv.size == 0:
        return []
    held = ("te",) if objective == "max-control-power" else ()
    q = dynamic_pressure_from_lambda(problem.section, lv)
    bad = unbounded_points(system_from_problem(problem), q, limits_from_problem(problem), "lift", held)
    return [float(x) for x in lv[bad]]
