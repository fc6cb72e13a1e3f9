"""The nonlinear schedule optimiser (CasADi + IPOPT): saturating and tabulated lift, rate-limited max-lift.

Same objectives, limits and outputs as the convex path (:mod:`gearing_opt.optimise.section.convex`), on any
lift model of :func:`gearing_opt.model.lift_factory.lift_model_for`. At each lambda the NLP of
:mod:`gearing_opt.optimise.section.nl_formulation` (built once per problem, lambda a parameter) is solved in
two stages, as the convex path does:

1. maximise the lift (the worst scenario's for robust-max-lift; with the TE held for
   max-control-power and min-effort);
2. max-lift, max-control-power, robust-max-lift: keep the lift within 1e-9 (relative) of stage 1 and
   minimise ``|beta| + |gamma|`` (the contract's tie-break); min-effort: minimise ``|gamma|`` with
   the lift at least ``target q S C_l_beta beta`` (or, where stage 1 falls short, at its largest
   lift: ``target-unreachable``).

Stage 1 is warm-started from the convex solution of the linearised problem (lift_model = linear, no
rate limit), optionally from ``multistart`` random commands as well (the best certified optimum is
kept). With ``rate_limit`` (any objective) the points are then re-solved as one joint NLP with
``r_i = gamma_i / beta_i`` variables and ``|r_{i+1} - r_i| <= rate (lambda_{i+1} - lambda_i)``; its
objective is the convex path's: the total lift (lift objectives) or the total |gamma| above each
point's floor min(target, own largest lift) (min-effort).

Every reported point is checked independently by :func:`gearing_opt.optimise.section.nl_check.check_point`
(scipy root solve of the numpy residual below 1e-9, every limit) and the reported state is that
root solve's. IPOPT's status per point is in the schedule's extra column ``ipopt_status`` and
counted in ``summary["solver_detail"]``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from ...model.equilibrium import divergence_eigen_lambda, solve_response
from ...model.response import StaticResponse
from ...options import EXCLUDED_STATUSES, WARM_STARTS, Status, WarmStart
from ..assemble import build_result, empty_response, merge_response, schedule_frame
from ..certify import CertificationError
from ..pair_rows import continuity_summary
from ..lp import package_status
from ..margin import exclusion_status, flutter_limit
from ..limits import binding_limits, limit_specs
from .nl_check import PointCheck, check_point
from .nl_formulation import DEG, NLPSolution, PointNLP
from .nl_joint import solve_joint
from .nl_setup import PointOutcome, Setup, make_setup, stage_floor
from ..result import Result
from ...files.spec import TABLE_MULTISTART  # default extra starts with a table lift model (the one definition)

if TYPE_CHECKING:
    import pandas as pd

    from ...files.spec import Problem

__all__ = ["solve_nonlinear", "PointOutcome", "WarmStart", "TABLE_MULTISTART", "NEAR_DEG"]

#: a start whose commands lie within this of an optimum already found is skipped [deg]
NEAR_DEG = 0.5


def _linearised(problem: "Problem") -> "Problem":
    aero = dataclasses.replace(problem.aero, lift_model="linear")
    # the NLP is solved point by point at the grid points: its warm start is the pointwise convex optimum
    sch = dataclasses.replace(problem.schedule, solver="convex", rate_limit=None, between_points=False,
                              deflection_rate=None)
    return dataclasses.replace(problem, aero=aero, schedule=sch)


def _convex_commands(problem: "Problem", lam: np.ndarray) -> tuple[np.ndarray | None, dict[str, list[float]]]:
    """Commands [rad] (n, 2) of the convex solution of the linearised problem (NaN where none), and that
    linear schedule's gearing and lift at every grid point (for the report's linear-vs-nonlinear table)."""
    from .convex import solve_convex

    try:
        res = solve_convex(_linearised(problem))
    except (CertificationError, ImportError, ValueError, RuntimeError):
        return None, {}
    s = res.schedule
    u = np.radians(np.column_stack([s["beta_cmd_deg"].to_numpy(float), s["gamma_cmd_deg"].to_numpy(float)]))
    full = problem.lambdas()
    linear = {"lambda": full.tolist(), "r": s["r"].to_numpy(float).tolist(),
              "lift_N": s["lift_N"].to_numpy(float).tolist(), "status": s["status"].tolist()}
    return np.array([u[int(np.argmin(np.abs(full - v)))] for v in lam]), linear


def _start(setup: Setup, nlp: PointNLP, lam: float, u: np.ndarray, xs: np.ndarray | None = None) -> np.ndarray:
    """Initial scaled variables from commands [rad], states ``xs`` (3 ns,) [rad] or else each scenario's
    linear response."""
    lay = nlp.layout
    w = np.zeros(lay.n)
    w[:2] = np.degrees(u)
    cls = []
    for s, (m, ml) in enumerate(zip(setup.models, setup.linear)):
        if xs is not None:
            x = np.asarray(xs[3 * s:3 * s + 3], dtype=float)
        else:
            try:
                x = solve_response(ml, lam, u[0], u[1])
            except ValueError:
                x = np.array([0.0, u[0], u[1]])
        if setup.b_held is not None and s == 0:
            x = np.array([x[0], setup.b_held, x[2]])
        w[lay.x(s)] = np.degrees(x)
        cls.append(float(np.asarray((m if xs is not None else ml).lift.cl(x[0], x[1], x[2], np))))
    w[lay.t] = min(cls)
    w[lay.eb], w[lay.eg] = abs(w[lay.x(0)][1]), abs(w[lay.x(0)][2])
    return w


def _command_box(problem: "Problem") -> tuple[float, float]:
    lim = problem.limits
    te = lim.te_command or lim.te_deflection or math.radians(20.0)
    le = lim.le_command or lim.le_deflection or math.radians(20.0)
    return float(te), float(le)


def _check(setup: Setup, lam: float, w: np.ndarray, nlp: PointNLP) -> list[PointCheck]:
    u = (w[0] * DEG, w[1] * DEG)
    return [check_point(setup.problem, m, lam, u, w[nlp.layout.x(s)] * DEG) for s, m in enumerate(setup.models)]


def _stage1(setup: Setup, nlp: PointNLP, lam: float, starts: Sequence[np.ndarray],
            near_deg: tuple[float, float] = (0.0, 0.0)) -> tuple[NLPSolution | None, list[str], int]:
    """Stage 1 from every start; the best IPOPT optimum that passes the check (checked best first).

    A start after the first whose commands lie within ``near_deg`` (TE, LE) [deg] of an optimum already
    found is skipped (it would converge to that optimum)."""
    sols: list[NLPSolution] = []
    statuses, iters = [], 0
    near = np.asarray(near_deg, dtype=float)
    for w0 in starts:
        if sols and any(np.all(np.abs(w0[:2] - s.w[:2]) <= near) for s in sols):
            continue
        sol = nlp.solve(lam, w0, (1.0, 0.0, 0.0))
        statuses.append(sol.status)
        iters += sol.iterations
        if sol.success:
            sols.append(sol)
    for sol in sorted(sols, key=lambda s: -s.w[nlp.layout.t]):
        if all(c.ok for c in _check(setup, lam, sol.w, nlp)):
            return sol, statuses, iters
    return None, statuses, iters


def _backward_sweep(setup: Setup, nlp: PointNLP, lam: np.ndarray, outcomes: list[PointOutcome],
                    near_deg: tuple[float, float]) -> tuple[list[PointOutcome], int]:
    """Continuation from the other side: from the last point down, start each point from its right
    neighbour's optimum (commands and states) where that lies more than ``near_deg`` away from the point's
    own, and keep the result if its stage-1 lift is larger. Returns the outcomes and the starts tried."""
    out = list(outcomes)
    tried = 0
    lay = nlp.layout
    for j in range(len(out) - 2, -1, -1):
        nb, own = out[j + 1].w, out[j].w
        if nb is None or (own is not None and np.all(np.abs(nb[:2] - own[:2]) <= np.asarray(near_deg))):
            continue
        xs = np.concatenate([nb[lay.x(s)] * DEG for s in range(lay.ns)])
        tried += 1
        cand = _solve_point(setup, nlp, float(lam[j]), [_start(setup, nlp, float(lam[j]), nb[:2] * DEG, xs)])
        old = out[j]
        if cand.w is not None and (old.w is None or cand.best_t > old.best_t + 1e-9 * max(abs(old.best_t), 1e-6)):
            cand.iterations += old.iterations
            out[j] = cand
        else:
            old.iterations += cand.iterations
    return out, tried


def _solve_point(setup: Setup, nlp: PointNLP, lam: float, starts: Sequence[np.ndarray],
                 near_deg: tuple[float, float] = (0.0, 0.0)) -> PointOutcome:
    obj = setup.problem.schedule.objective
    lay = nlp.layout
    a, statuses, iters = _stage1(setup, nlp, lam, starts, near_deg)
    if a is None:
        return PointOutcome(None, Status.INFEASIBLE, statuses[0] if statuses else "not solved", iterations=iters)
    best = float(a.w[lay.t])
    status, notes = Status.OPTIMAL, []
    if obj == "min-effort":
        assert setup.target_cl is not None
        reach = best >= setup.target_cl - 1e-9 * abs(setup.target_cl)
        floor = min(setup.target_cl, stage_floor(best)) if reach else stage_floor(best)
        b = nlp.solve(lam, a.w, (0.0, 0.0, 1.0), floor)
        if not reach:
            status = Status.TARGET_UNREACHABLE
    else:
        b = nlp.solve(lam, a.w, (0.0, 1.0, 1.0), stage_floor(best))
    iters += b.iterations
    final = b
    checks = _check(setup, lam, b.w, nlp) if b.success else []
    if not b.success or not all(c.ok for c in checks):
        final, checks = a, _check(setup, lam, a.w, nlp)  # stage 1's point is certified
        if obj == "min-effort" and status is Status.OPTIMAL:
            status = Status.TARGET_UNREACHABLE if best < setup.target_cl else status  # type: ignore[operator]
    if obj == "min-effort" and status is Status.OPTIMAL:
        t_now = float(final.w[lay.t])
        if t_now <= setup.target_cl * (1 + 1e-6) + 1e-12:  # type: ignore[operator]
            notes.append("target_lift")
    return PointOutcome(final.w, status, final.status, notes, checks, iters, best)


def solve_nonlinear(problem: "Problem", *, multistart: int | None = None, seed: int = 0,
                    warm_start: WarmStart = "convex") -> Result:
    """Optimise a problem's schedule with CasADi + IPOPT; see the module docstring.

    Parameters
    ----------
    problem : Problem         any lift model; any objective; rate_limit allowed
    multistart : int, optional  extra starts per point: the previous point's optimum (continuation), then
                              random commands uniform in the command box; >= 0; default
                              ``problem.schedule.multistart`` (``[schedule] multistart``), else 0, or
                              :data:`TABLE_MULTISTART` for a table lift model
    seed : int                seed of the random starts
    warm_start : "convex" | "zero"   start from the convex solution of the linearised problem, or
                              from zero commands

    Returns
    -------
    Result
        Contract columns plus ``ipopt_status`` (and ``scenario`` in ``scenarios``); every point
        that is not ``infeasible`` or ``excluded-divergence`` passed :func:`check_point`.
    """
    table = problem.aero.lift_model == "table"
    if multistart is None:
        multistart = getattr(problem.schedule, "multistart", None)
    if multistart is None:
        multistart = TABLE_MULTISTART if table else 0
    if multistart < 0:
        raise ValueError(f"multistart must be >= 0, got {multistart}")
    if warm_start not in WARM_STARTS:
        raise ValueError(f"warm_start must be 'convex' or 'zero', got {warm_start!r}")
    t0 = time.perf_counter()
    setup = make_setup(problem)
    lam = problem.lambdas()
    lam_div_eff = min(divergence_eigen_lambda(m) for m in setup.linear)
    lim = problem.limits
    lam_f, _ = flutter_limit(problem)
    excl = exclusion_status(lam, lam_div_eff, lim.divergence_margin, lam_f, lim.flutter_margin)
    idx = np.flatnonzero([e == "" for e in excl])
    t_build = time.perf_counter()
    nlp = PointNLP(setup.models, limit_specs(problem), setup.b_held)
    t_build = time.perf_counter() - t_build
    u_convex, linear_schedule = (_convex_commands(problem, lam[idx]) if warm_start == "convex" and idx.size
                                 else (None, {}))
    rng = np.random.default_rng(seed)
    box = _command_box(problem)
    t_points = time.perf_counter()
    near = (NEAR_DEG, NEAR_DEG)
    outcomes: list[PointOutcome] = []
    for j, i in enumerate(idx):
        u0 = np.zeros(2)
        if u_convex is not None and np.all(np.isfinite(u_convex[j])):
            u0 = u_convex[j]
        elif setup.b_held is not None:
            u0 = np.array([setup.b_held, 0.0])
        starts = [_start(setup, nlp, float(lam[i]), u0)]
        if multistart and outcomes and outcomes[-1].w is not None:  # continuation: the previous optimum
            starts.append(_start(setup, nlp, float(lam[i]), outcomes[-1].w[:2] * DEG))
        for _ in range(multistart - (len(starts) - 1)):
            starts.append(_start(setup, nlp, float(lam[i]), rng.uniform(-1, 1, 2) * np.array(box)))
        outcomes.append(_solve_point(setup, nlp, float(lam[i]), starts, near))
    n_back = 0
    if multistart and problem.schedule.objective != "min-effort":
        outcomes, n_back = _backward_sweep(setup, nlp, lam[idx], outcomes, near)
    t_points = time.perf_counter() - t_points
    joint_info: dict[str, Any] = {}
    if problem.schedule.rate_limit is not None and idx.size > 1:
        outcomes, joint_info = solve_joint(setup, nlp, lam[idx], outcomes)
    return _result(setup, lam, idx, excl, outcomes, lam_div_eff, t0,
                   {"build_s": t_build, "points_s": t_points, "multistart": multistart, "backward_starts": n_back, "warm_start":
                    warm_start if u_convex is not None or warm_start == "zero" else "zero (convex unavailable)",
                    **joint_info}, linear_schedule)


def _per_point(setup: Setup, lam: np.ndarray, idx: np.ndarray, excl: list[str], outcomes: list[PointOutcome]
               ) -> tuple[list[str], list[str], list[list[str]], list[StaticResponse], int]:
    """(status, IPOPT status, notes of the infeasible points, each scenario's response, total iterations)."""
    n = lam.shape[0]
    status = list(excl)
    ipopt = ["not-solved"] * n
    active: list[list[str]] = [[] for _ in range(n)]
    per_scen = [empty_response(m, lam) for m in setup.models]
    iters = 0
    for j, i in enumerate(idx):
        o = outcomes[j]
        iters += o.iterations
        status[i], ipopt[i] = o.status, package_status(o.ipopt_status.split(";")[0].strip())
        if o.status == Status.INFEASIBLE or not o.checks:
            status[i] = Status.INFEASIBLE
            active[i] = list(o.notes)
            continue
        for s, c in enumerate(o.checks):
            assert c.resp is not None
            per_scen[s] = merge_response(per_scen[s], c.resp, np.array([i]))
    return status, ipopt, active, per_scen, iters


def _worst_response(per_scen: list[StaticResponse], n: int) -> StaticResponse:
    """The reported response: the worst scenario's (lowest lift) at each point."""
    worst = np.zeros(n, dtype=int)
    if len(per_scen) > 1:
        lifts = np.stack([np.where(np.isfinite(r.lift), r.lift, np.inf) for r in per_scen])
        worst = np.argmin(lifts, axis=0)
    return _pick(per_scen, worst)


def _binding(setup: Setup, per_scen: list[StaticResponse], n: int) -> list[list[str]]:
    """The limits binding at each point in any scenario (robust-max-lift, as the convex path: limit@scenario)."""
    problem = setup.problem
    binding: list[list[str]] = [[] for _ in range(n)]
    if problem.schedule.objective == "robust-max-lift":
        for name, r in zip(setup.names, per_scen):
            b = binding_limits(problem, r)
            for i in range(n):
                binding[i] += [f"{x}@{name}" for x in b[i]]
        return binding
    for r in per_scen:
        b = binding_limits(problem, r)
        for i in range(n):
            binding[i] += [x for x in b[i] if x not in binding[i]]
    return binding


def _scenario_frame(setup: Setup, per_scen: list[StaticResponse], status: list[str], n: int
                    ) -> "pd.DataFrame | None":
    """robust-max-lift's ``scenarios.csv`` frame (every scenario's response), else None."""
    problem = setup.problem
    if problem.schedule.objective != "robust-max-lift":
        return None
    frames = []
    for name, r, (_, d) in zip(setup.names, per_scen, problem.scenario_derivatives):
        f = schedule_frame(problem, r, status, [binding_limits(problem, r)[i] for i in range(n)], derivatives=d)
        f.insert(0, "scenario", name)
        frames.append(f)
    import pandas as pd

    return pd.concat(frames, ignore_index=True)


def _overall_status(ipopt: list[str], status: list[str]) -> tuple[dict[str, int], str]:
    """(count of each IPOPT status, the summary's solver status)."""
    counts: dict[str, int] = {}
    for ist in ipopt:
        counts[ist] = counts.get(ist, 0) + 1
    solved = [s for s, st in zip(ipopt, status) if st not in EXCLUDED_STATUSES]
    overall = "not-solved" if not solved else (
        "optimal" if all(s == "optimal" for s in solved) else
        "optimal-inaccurate" if all(s in ("optimal", "optimal-inaccurate") for s in solved) else "partly-solver-failed")
    return counts, overall


def _extra_summary(problem: "Problem", lam: np.ndarray, status: list[str], ipopt: list[str], iters: int,
                   n_solved: int, info: dict[str, Any], linear_schedule: dict[str, list[float]] | None
                   ) -> tuple[dict[str, Any], str]:
    """(the summary's nonlinear-path entries, the summary's solver status)."""
    counts, overall = _overall_status(ipopt, status)
    info = dict(info)
    timing = {"build_s": float(info.pop("build_s", 0.0)), "points_s": float(info.pop("points_s", 0.0))}
    timing["ms_per_point"] = 1e3 * timing["points_s"] / n_solved
    lam_f, f_src = flutter_limit(problem)
    extra: dict[str, Any] = {"solver_detail": {"backend": "casadi+ipopt", "lift_model": problem.aero.lift_model,
                               "ipopt_status_counts": counts, "iterations": iters, **info},
                             "timing": timing,
                             **continuity_summary(problem, lam, status, lam_f, f_src, None, None, []),
                             # the nonlinear path enforces the limits at the grid points only (docs/nonlinear.md)
                             "between_points": False}
    if linear_schedule and problem.aero.lift_model != "linear":
        extra["linear_schedule"] = linear_schedule  # the same problem with linear lift, for the report
    return extra, overall


def _result(setup: Setup, lam: np.ndarray, idx: np.ndarray, excl: list[str], outcomes: list[PointOutcome],
            lam_div_eff: float, t0: float, info: dict[str, Any], linear_schedule: dict[str, list[float]] | None = None
            ) -> Result:
    problem = setup.problem
    n = lam.shape[0]
    status, ipopt, active, per_scen, iters = _per_point(setup, lam, idx, excl, outcomes)
    resp = _worst_response(per_scen, n)
    binding = _binding(setup, per_scen, n)
    for j, i in enumerate(idx):
        if status[i] != Status.INFEASIBLE:
            active[i] = binding[i] + [x for x in outcomes[j].notes if x not in binding[i]]
    scen_frame = _scenario_frame(setup, per_scen, status, n)
    extra, overall = _extra_summary(problem, lam, status, ipopt, iters, max(1, len(idx)), info, linear_schedule)
    result = build_result(problem, lam, resp, status, active, solver_name="nonlinear", solver_status=overall,
                          solve_time=time.perf_counter() - t0, extra_summary=extra,
                          lambda_divergence_effective=lam_div_eff, scenarios=scen_frame,
                          baseline_derivatives=problem.scenario_derivatives[0][1]
                          if problem.schedule.objective == "robust-max-lift" else None)
    sched = result.schedule.copy()
    sched["ipopt_status"] = ipopt
    return dataclasses.replace(result, schedule=sched)


def _pick(resps: list[StaticResponse], which: np.ndarray) -> StaticResponse:
    if len(resps) == 1:
        return resps[0]
    vals = {}
    for f in dataclasses.fields(StaticResponse):
        stack = np.stack([np.asarray(getattr(r, f.name), dtype=float) for r in resps])
        vals[f.name] = np.take_along_axis(stack, which[None, :], axis=0)[0]
    return StaticResponse(**vals)
