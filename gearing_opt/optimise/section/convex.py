"""The convex schedule optimiser of a te/le problem: its two-surface system through :func:`solve_system_lp`.

The te/le keys are the paper's shorthand for a section with two surfaces (:mod:`gearing_opt.system.shorthand`):
the problem desugars to a :class:`~gearing_opt.system.linear.LinearAeroelasticSystem` with inputs ``te``,
``le`` (the servo commands beta_cmd, gamma_cmd [rad]), its ``[limits]`` to limits on named outputs and its
lambda grid to dynamic pressures. The one optimiser stack of every kind (:mod:`gearing_opt.optimise.pointwise`:
pointwise LP, joint LP with continuity rows, guard, tie-break, certification) then solves it; this module maps
the objectives and the continuity settings in and the answer back to the te/le tables and names.

Objectives (contract.md) -> :func:`solve_system_lp`:

- ``max-lift`` -> ``max-output`` of ``lift``, both commands free (the positive-lift optimum of a symmetric
  feasible set);
- ``max-control-power`` -> ``max-output-held``: actual beta (output ``te``) held at ``[schedule]
  te_deflection_deg``, lift maximised;
- ``min-effort`` -> ``min-effort``: beta held; least |gamma| (actual) with lift >= target q S C_l_beta beta_held;
  where even the largest lift falls short the point is ``target-unreachable`` (the largest-lift solution);
- ``robust-max-lift``: :mod:`gearing_opt.optimise.section.robust` (``max-min-output`` over the stacked scenarios).

Points past the divergence or flutter margin are ``excluded-divergence`` / ``excluded-flutter``
(:mod:`gearing_opt.optimise.margin`; a mask before the LP, not solved). Held-TE points where no command
satisfies the limits are ``infeasible``, the conflicting limits in ``active_constraints``.

Continuity (docs/schedule.md) -> :class:`~gearing_opt.optimise.continuity.SystemContinuity` with the
schedule variable lambda: ``between_points`` (samples as ``continuity.interior_samples``), ``q_margin``, and
``deflection_rate_deg`` on both actual deflections (with the TE held only on gamma; ``rate_limit`` on r is then
the LE rate ``rate_limit * beta_held``, the stricter of the two). Held chains the rate breaks: the first point a
chain cannot reach is ``infeasible`` naming ``rate_limit``. Limit names map back through
:data:`~gearing_opt.system.shorthand.SHORTHAND_OUTPUTS` (``te`` -> ``te_deflection`` ..., ``target`` ->
``target_lift``). Where the solver stops without an answer, or its answer fails certification, every point
solved is ``solver-failed`` (the reason in ``summary["solver_failures"]``).
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

import numpy as np

from ...model.equilibrium import SectionModel, divergence_eigen_lambda
from ...model.response import response_from_model
from ...system.linear import LinearAeroelasticSystem
from ...system.shorthand import limits_from_problem, min_effort_target, pressures_from_problem, system_from_problem
from ..assemble import build_result, empty_response, merge_response
from ..pair_rows import rate_cost
from ..lp import Backend
from ..margin import exclusion_status, flutter_limit
from ..result import Result
from ..continuity import SystemContinuity
from ..pointwise import SystemLPResult, solve_system_lp
from .shorthand import (OBJECTIVE_MAP, limit_name, scatter, section_continuity, solve_with_rate_cost,
                        te_le_names, te_le_summary)

if TYPE_CHECKING:
    from ...files.spec import Problem

__all__ = ["solve_convex"]

def _solve(problem: "Problem", system: LinearAeroelasticSystem, idx: np.ndarray, cont: SystemContinuity,
           held: float | None, backend: Backend) -> SystemLPResult:
    obj = problem.schedule.objective
    q = pressures_from_problem(problem)[idx]
    kw: dict[str, Any] = {} if held is None else {"reference": "te", "held": held}
    if obj == "min-effort":
        kw["target"] = min_effort_target(problem, q)
    return solve_system_lp(system, q, limits_from_problem(problem), OBJECTIVE_MAP[obj],
                           divergence_margin=0.0, backend=backend, continuity=cont, **kw)


def solve_convex(problem: "Problem", backend: Backend = "clarabel", *, interior_samples: int | None = None
                 ) -> Result:
    """Optimise a problem's schedule with the convex path; see the module docstring.

    Parameters
    ----------
    problem : Problem          with ``[aero] lift_model = "linear"``
    backend : "clarabel" | "cvxpy"   Clarabel's own API (default) or the same LP through cvxpy
    interior_samples : int, optional  interior samples per interval (default: enough for a lambda spacing
                                      of 0.006, at most 8; :mod:`gearing_opt.optimise.pair_rows`)

    Returns
    -------
    Result
        Certified: every returned point satisfies every limit to 1e-7 (relative) by the system's own solve.
        ``summary["between_points_max_violation"]`` is the dense check's largest violation (relative to each
        limit) of the interpolated schedule.
    """
    if problem.schedule.objective == "robust-max-lift":
        from .robust import solve_robust

        return solve_robust(problem, backend, interior_samples=interior_samples)
    t0 = time.perf_counter()
    lam = problem.lambdas()
    nall = lam.shape[0]
    m = SectionModel.from_problem(problem)
    lam_div_eff = divergence_eigen_lambda(m)
    lam_f, f_src = flutter_limit(problem)
    lim = problem.limits
    excl = exclusion_status(lam, lam_div_eff, lim.divergence_margin, lam_f, lim.flutter_margin, lim.q_margin)
    idx = np.flatnonzero([e == "" for e in excl])
    obj = problem.schedule.objective
    held = problem.schedule.held_te_deflection() if obj in ("max-control-power", "min-effort") else None
    cont = section_continuity(problem, lam[idx], held, interior_samples)
    status: list[str] = list(excl)
    active: list[list[str]] = [[] for _ in range(nall)]
    u, prices = np.full((nall, 2), np.nan), {}
    reasons: list[str] = []
    res: SystemLPResult | None = None
    pointwise, p_gamma = None, None
    system = system_from_problem(problem)
    if idx.size:
        res, pw = solve_with_rate_cost(lambda c, b: _solve(problem, system, idx, c, held, b), cont, backend, idx, status,
                                       reasons)
        if pw is not None:  # what the rate rows cost: the same schedule without them
            pointwise, p_gamma = scatter(pw.output("lift"), idx, nall), scatter(np.abs(pw.output("le")), idx, nall)
        if res is not None:
            u[idx] = res.commands
            for j, i in enumerate(idx):
                status[i], active[i] = res.status[j].value, te_le_names(res.active[j])
            if obj != "min-effort":  # min-effort's duals are no lift prices
                prices = {limit_name(k): scatter(res.prices[:, c], idx, nall) for c, k in enumerate(res.limits)}
    resp_in = response_from_model(m, lam[idx], u[idx, 0], u[idx, 1])
    resp = merge_response(empty_response(m, lam), resp_in, idx)
    cost = None
    if pointwise is not None and p_gamma is not None:
        cost = rate_cost(lam, np.asarray(resp.lift, float), pointwise,
                         (np.abs(np.asarray(resp.gamma, float)), p_gamma) if obj == "min-effort" else None)
    extra, word = te_le_summary(problem, lam, idx, res, status, reasons, backend, (lam_f, f_src), cost, prices)
    out = build_result(problem, lam, resp, status, active, solver_name="convex", solver_status=word, solve_time=time.perf_counter() - t0, extra_summary=extra, lambda_divergence_effective=lam_div_eff,
                       shadow_objective_unit="deg" if obj == "min-effort" else "N",
                       linear=(system, None if res is None else res.maps))
    if pointwise is not None:
        sched = out.table("schedule")
        assert sched is not None
        sched["pointwise_lift_N"] = pointwise  # the table: no DataFrame built
    return out

