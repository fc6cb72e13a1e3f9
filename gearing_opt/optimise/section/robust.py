"""robust-max-lift: one set of servo commands per lambda that satisfies every limit in every
scenario and maximises the worst scenario's lift.

Each scenario is the problem with another derivative set (``problem.scenario_derivatives``; hinge
coefficients shared), hence its own two-surface system (:func:`~gearing_opt.system.shorthand.system_from_problem`).
The scenarios are stacked as one system driven by the same commands (:mod:`gearing_opt.system.stack`, through
:func:`~gearing_opt.optimise.surfaces.robust.solve_robust_points`, as ``[[surface]]`` files) and
``max-min-output`` maximises the smallest scenario lift subject to every limit in every scenario::

    maximise t   subject to   t <= lift_s @ u,   |y_s @ u| <= bound   for every scenario s

then the tie-break keeps the optimum t (to 1e-9 relative) and minimises |beta| + |gamma| of the *first*
scenario's actual deflections. The divergence margin uses the smallest effective divergence
lambda of all scenarios. ``schedule.csv``'s response columns are the worst scenario's (the one
with the least lift at that point); its ``active_constraints`` name ``limit@scenario``.
``scenarios.csv`` holds every scenario's response, with that scenario's binding limits.
"""

from __future__ import annotations

import dataclasses
import time
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from ...aero.derivatives import Derivatives
from ...aero.paper import paper_derivatives
from ...model.equilibrium import SectionModel, divergence_eigen_lambda
from ...model.response import response_from_model
from ...options import Status
from ...system.shorthand import limits_from_problem, pressures_from_problem, system_from_problem
from ..assemble import build_result, empty_response, merge_response, schedule_frame
from ..pair_rows import rate_cost
from .shorthand import limit_name, scatter, section_continuity, solve_with_rate_cost, te_le_summary
from ..limits import binding_limits
from ..lp import Backend
from ..margin import exclusion_status, flutter_limit
from ..result import Result
from ..surfaces.robust import RobustSolution, solve_robust_points

if TYPE_CHECKING:
    from ...model.response import StaticResponse
    from ...files.spec import Problem

__all__ = ["solve_robust", "baseline_derivatives", "scenario_problems"]


def scenario_problems(problem: "Problem") -> list[tuple[str, "Problem"]]:
    """``[(name, problem with that scenario's derivatives and servo stiffness)]`` in the problem's order
    (stiffness from a ``[[schedule.scenario]]`` table's ``te_stiffness``/``te_stiffness_scale``, ...)."""
    specs = {sp.name: sp for sp in problem.schedule.scenario_specs}
    out = []
    for name, d in problem.scenario_derivatives:
        q = dataclasses.replace(problem, derivatives=d)
        sp = specs.get(name)
        if sp is not None:
            te, le = sp.stiffness(problem.actuators.te_stiffness, problem.actuators.le_stiffness)
            q = dataclasses.replace(q, actuators=dataclasses.replace(problem.actuators, te_stiffness=te,
                                                                     le_stiffness=le))
        out.append((name, q))
    return out


def baseline_derivatives(problem: "Problem") -> Derivatives:
    """The derivative set of robust-max-lift's baselines: the first scenario's, or for
    ``scenarios = "box"`` the box's centre (paper-experimental, the problem's hinge coefficients)."""
    if problem.schedule.scenarios == ("box",):
        return paper_derivatives("paper-experimental").with_hinge(problem.derivatives,
                                                                  problem.derivatives.hinge_source)
    return problem.scenario_derivatives[0][1]


def _scenario_frames(scen: list[tuple[str, "Problem"]], models: list[SectionModel], lam: np.ndarray,
                     idx: np.ndarray, u: np.ndarray, status: list[str]
                     ) -> tuple[list[pd.DataFrame], list["StaticResponse"], list[list[str]], list[list[str]]]:
    """Every scenario's schedule frame and full response, and per point the binding limits (plain, and as
    ``limit@scenario``)."""
    n_all = lam.shape[0]
    li = lam[idx]
    frames: list[pd.DataFrame] = []
    resps: list["StaticResponse"] = []
    plain_bind: list[list[str]] = [[] for _ in range(n_all)]
    sched_active: list[list[str]] = [[] for _ in range(n_all)]
    for (name, p), m in zip(scen, models):
        r_in = response_from_model(m, li, u[:, 0], u[:, 1])
        bind = binding_limits(p, r_in)
        act: list[list[str]] = [[] for _ in range(n_all)]
        for j, i in enumerate(idx):
            act[i] = bind[j]
            sched_active[i] += [f"{b}@{name}" for b in bind[j]]
            plain_bind[i] += [b for b in bind[j] if b not in plain_bind[i]]
        full = merge_response(empty_response(m, lam), r_in, idx)
        resps.append(full)
        f = schedule_frame(p, full, status, act)
        f.insert(0, "scenario", name)
        frames.append(f)
    return frames, resps, plain_bind, sched_active


def _worst_schedule(frames: list[pd.DataFrame], resps: list["StaticResponse"], sched_active: list[list[str]]
                    ) -> tuple[pd.DataFrame, np.ndarray]:
    """(schedule of the worst scenario per point, that scenario's index per point)."""
    n_all = len(sched_active)
    lifts_all = np.stack([np.nan_to_num(r.lift, nan=np.inf) for r in resps])
    w = np.argmin(lifts_all, axis=0)  # worst scenario per point (first where tied / unsolved)
    sched = pd.concat([frames[w[i]].iloc[[i]] for i in range(n_all)], ignore_index=True)
    sched = sched.drop(columns="scenario")
    sched["active_constraints"] = [";".join(a) for a in sched_active]
    return sched, w


def solve_robust(problem: "Problem", backend: Backend = "clarabel", *, interior_samples: int | None = None
                 ) -> Result:
    """Solve a robust-max-lift problem; see the module docstring. Certified in every scenario.

    With ``between_points`` / ``q_margin`` / ``deflection_rate_deg`` the limit rows between points, at the
    q-margin samples and the rate rows are enforced in every scenario, and the objective is the sum over
    points of the worst scenario's lift, guarded: every point's worst lift within s*
    (``summary["continuity_shortfall"]``) of its own pointwise robust optimum.
    """
    t0 = time.perf_counter()
    scen = scenario_problems(problem)
    names = [n for n, _ in scen]
    models = [SectionModel.from_problem(p) for _, p in scen]
    lam = problem.lambdas()
    lde = min(divergence_eigen_lambda(m) for m in models)
    lam_f, f_src = flutter_limit(problem)
    lim = problem.limits
    excl = exclusion_status(lam, lde, lim.divergence_margin, lam_f, lim.flutter_margin, lim.q_margin)
    idx = np.flatnonzero([e == "" for e in excl])
    n_all = lam.shape[0]
    li = lam[idx]
    # the stack's scenario prefixes are s0, s1, ... (the problem's names, e.g. "box+-+--", need not be names)
    systems = {f"s{k}": system_from_problem(p) for k, (_, p) in enumerate(scen)}
    cont = section_continuity(problem, li, None, interior_samples, scenarios=tuple(systems))
    status = list(excl)
    u = np.full((n_all, 2), np.nan)
    reasons: list[str] = []
    sol: RobustSolution | None = None
    pointwise = None
    if idx.size:
        q, lims = pressures_from_problem(problem)[idx], limits_from_problem(problem)
        sol, pw = solve_with_rate_cost(lambda c, b: solve_robust_points(systems, lims, q, backend=b, continuity=c),
                                       cont, backend, idx, status, reasons)
        if pw is not None:  # what the rate rows cost: the same robust problem without them
            pointwise = np.full(n_all, np.nan)
            pointwise[idx] = pw.lp.objective
        if sol is not None:
            u[idx] = sol.lp.commands
            for j, i in enumerate(idx):
                status[i] = sol.lp.status[j].value
    res = sol.lp if sol is not None else None
    frames, resps, plain_bind, sched_active = _scenario_frames(scen, models, lam, idx, u[idx], status)
    sched, w = _worst_schedule(frames, resps, sched_active)
    prices: dict[str, np.ndarray] = {}
    if res is not None:  # each limit's price summed over the scenarios
        for c, k in enumerate(res.limits):
            name = limit_name(k.partition(":")[2])
            prices[name] = prices.get(name, 0.0) + res.prices[:, c]
        prices = {k: scatter(v, idx, n_all) for k, v in prices.items()}
    cost = None
    if pointwise is not None:
        cost = rate_cost(lam, sched["lift_N"].to_numpy(float), pointwise)
    extra, word = te_le_summary(problem, lam, idx, res, status, reasons, backend, (lam_f, f_src), cost, prices,
                                scenarios=True)
    extra.update(scenarios={name: d.as_dict() for name, d in problem.scenario_derivatives},
                 worst_scenario=[names[w[i]] if status[i] == Status.OPTIMAL else None for i in range(n_all)])
    out = build_result(problem, lam, resps[0], status, sched_active, solver_name="convex", solver_status=word,
                       solve_time=time.perf_counter() - t0, extra_summary=extra,
                       lambda_divergence_effective=lde, scenarios=pd.concat(frames, ignore_index=True),
                       baseline_derivatives=baseline_derivatives(problem), schedule=sched,
                       price_binding=plain_bind)
    if pointwise is not None:
        out.schedule["pointwise_lift_N"] = pointwise
    return out
