"""The convex schedule optimiser (cvxpy / Clarabel), certified.

At each lambda of the schedule the servo commands ``u = (beta_cmd, gamma_cmd)`` [rad] are chosen;
every output of the compliant static model is linear in them
(:func:`gearing_opt.model.response.linear_maps`), every ``[limits]`` entry is a pair of linear
rows (:mod:`gearing_opt.optimise.limits`), so each objective is a small LP per point. All points
are solved together as one sparse block-diagonal LP by Clarabel (:mod:`gearing_opt.optimise.lp`);
a rate limit adds rows that couple neighbours and the block structure stays.

Objectives (contract.md):

- ``max-lift``: maximise lift, both deflections free. The feasible set is symmetric (u -> -u),
  so the maximum of lift equals that of -lift; the positive-lift optimum is reported.
- ``max-control-power``: actual beta held at ``[schedule] te_deflection_deg``; maximise lift.
- ``min-effort``: actual beta held; minimise |gamma| (actual) subject to
  lift >= target q S C_l_beta beta_held. Where even the largest lift falls short, the point is
  ``target-unreachable`` and reports the largest-lift solution.
- ``robust-max-lift``: see :mod:`gearing_opt.optimise.robust`.

Points with lambda > (1 - margin) lambda_DIV,eff are ``excluded-divergence`` (not solved). Points
where no command satisfies the limits (held TE only: with both deflections free, u = 0 is always
feasible) are ``infeasible`` with the conflicting limits in ``active_constraints``. With
``rate_limit`` the problem is one joint LP: max-control-power then maximises the schedule's total
lift; min-effort minimises the total |gamma| with each point's lift floor min(target, its own
largest lift without the rate limit); a joint problem with no solution makes every solved
point ``infeasible`` with ``rate_limit`` named.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..model.equilibrium import SectionModel, divergence_eigen_lambda
from ..model.response import linear_maps, response_from_model
from .assemble import build_result, empty_response, merge_response
from .certify import CertificationError, certify, held_te_screen
from .formulate import (LimitBlock, floor_values, lift_lp, limit_block, min_gamma_lp, objective_scale, rate_coupling,
                        solve_tie_break, tie_break_lp)
from .margin import included_points
from .limits import binding_limits, limit_rows
from .lp import Backend, BlockLP, LPSolution, solve_block_lp
from .result import Result

if TYPE_CHECKING:
    from ..model.response import StaticResponse
    from ..problem import Problem

#: ``coupling_fn(nv)``: the rate-limit coupling rows for ``nv`` variables per point, or None
CouplingFn = Callable[[int], "tuple[Any, np.ndarray] | None"]

__all__ = ["solve_convex", "SolveOutcome", "included_points", "degenerate", "CertificationError"]


@dataclass(frozen=True)
class SolveOutcome:
    """What an objective's solve returns on the included points (n of them).

    Attributes
    ----------
    u : ndarray (n, 2)             commands [rad] (NaN where infeasible)
    status : list[str]
    notes : list[list[str]]        extra names for active_constraints (conflicts, target_lift, rate_limit)
    prices : dict[str, ndarray]    limit -> objective gained per unit of that limit's bound (n,)
    solver_status : str
    iterations : int
    solver_time : float            [s] inside the solver
    """

    u: np.ndarray
    status: list[str]
    notes: list[list[str]]
    prices: dict[str, np.ndarray] = field(default_factory=dict)
    solver_status: str = "Solved"
    iterations: int = 0
    solver_time: float = 0.0


def _prices(sol: LPSolution, names: tuple[str, ...], bounds: np.ndarray, scale: np.ndarray,
            offset: int = 0) -> dict[str, np.ndarray]:
    """Objective gained per unit of each limit's bound: scale z / bound, summed over its rows."""
    out: dict[str, np.ndarray] = {}
    for j, name in enumerate(names):
        v = scale * sol.z[:, offset + j] / bounds[:, j]
        out[name] = out.get(name, 0.0) + v
    return out


def degenerate(G: np.ndarray, x: np.ndarray, lift: np.ndarray, eq: np.ndarray | None = None) -> np.ndarray:
    """Points whose stage-1 optimum is not unique (so the tie-break stage must choose).

    In the plane of ``u`` the optimum is a vertex unless the lift map is parallel to an active
    limit row (an optimal edge; always so where cl_max binds, since lift = q S C_L), or zero. With
    the TE held (equality row ``eq``) the feasible set is a segment and the optimum is unique unless
    lift does not change along it.
    """
    ln = np.linalg.norm(lift, axis=1)
    if eq is not None:
        proj = lift - (np.einsum("ni,ni->n", lift, eq) / np.einsum("ni,ni->n", eq, eq))[:, None] * eq
        return np.linalg.norm(proj, axis=1) <= 1e-9 * np.maximum(ln, 1e-300)
    slack = 1.0 - np.einsum("nmi,ni->nm", G, x)
    active = slack <= 1e-6
    cross = G[..., 0] * lift[:, None, 1] - G[..., 1] * lift[:, None, 0]
    dot = np.einsum("nmi,ni->nm", G, lift)
    par = (np.abs(cross) <= 1e-7 * np.linalg.norm(G, axis=2) * ln[:, None]) & (dot > 0)
    return (ln == 0) | np.any(active & par, axis=1)


def _tie_break(lb: LimitBlock, lift: np.ndarray, scale: np.ndarray, best: np.ndarray, beta: np.ndarray,
               gamma: np.ndarray, b_held: float | None, backend: Backend, coupling_fn: CouplingFn | None = None,
               x1: np.ndarray | None = None) -> tuple[np.ndarray, int, float, str]:
    """Stage 2 where needed: returns (u, iterations, solver time, solver status).

    Without coupling only the :func:`degenerate` points are re-solved (``x1`` = stage-1 optimum);
    with coupling the whole joint problem is.
    """
    n = lift.shape[0]
    if coupling_fn is None and x1 is not None:
        sel = np.flatnonzero(degenerate(lb.G, x1, lift, beta if b_held is not None else None))
    else:
        sel = np.arange(n)
    u = np.array(x1[:, :2], copy=True) if x1 is not None else np.full((n, 2), np.nan)
    if sel.size == 0:
        return u, 0, 0.0, "Solved"
    coupling = coupling_fn(4) if coupling_fn is not None else None

    def build(rel: float) -> BlockLP:
        return tie_break_lp(lb.G[sel], np.ones((sel.size, lb.m)), lift[sel, None, :],
                            floor_values(best[sel], scale[sel], rel)[:, None], scale[sel], beta[sel], gamma[sel],
                            beta[sel] if b_held is not None else None, b_held, coupling)

    s2, _ = solve_tie_break(build, backend)
    if s2 is None:  # optimal but not tie-broken; recorded in the solver status
        return u, 0, 0.0, "Solved (tie-break not converged)"
    u[sel] = s2.x[:, :2]
    return u, s2.iterations, s2.solve_time, s2.solver_status


def _max_lift(problem: "Problem", m: SectionModel, lam: np.ndarray, backend: Backend) -> SolveOutcome:
    maps = linear_maps(m, lam)
    lb = limit_block(limit_rows(problem, maps), lam.shape[0])
    scale = objective_scale(maps.lift)
    s1 = solve_block_lp(lift_lp(lb, maps.lift, scale), backend)
    best = np.einsum("ni,ni->n", maps.lift, s1.x)
    u, it2, t2, st2 = _tie_break(lb, maps.lift, scale, best, maps.beta, maps.gamma, None, backend, x1=s1.x)
    n = lam.shape[0]
    return SolveOutcome(u=u, status=["optimal"] * n, notes=[[] for _ in range(n)],
                        prices=_prices(s1, lb.names, lb.bounds, scale), solver_status=st2,
                        iterations=s1.iterations + it2, solver_time=s1.solve_time + t2)


def _held_te(problem: "Problem", m: SectionModel, lam: np.ndarray, backend: Backend, objective: str
             ) -> SolveOutcome:
    """max-control-power and min-effort: actual beta held at schedule.te_deflection."""
    b = problem.schedule.held_te_deflection()
    n = lam.shape[0]
    u = np.full((n, 2), np.nan)
    status = ["infeasible"] * n
    notes: list[list[str]] = [[] for _ in range(n)]
    prices: dict[str, np.ndarray] = {}
    maps = linear_maps(m, lam)
    rows = limit_rows(problem, maps)
    screen = held_te_screen(m, lam, rows, b)
    for i in np.flatnonzero(~screen.feasible):
        notes[i] = list(screen.conflicts[i])
    idx = np.flatnonzero(screen.feasible)
    if idx.size == 0:
        return SolveOutcome(u=u, status=status, notes=notes, solver_status="not solved")
    sub = linear_maps(m, lam[idx])
    lb = limit_block(limit_rows(problem, sub), idx.size)
    rate = problem.schedule.rate_limit
    coupled = rate is not None and b > 0 and idx.size > 1
    scale = objective_scale(sub.lift, uniform=coupled)

    def coupling_fn(nv: int) -> tuple[Any, np.ndarray] | None:
        # coupled implies rate is not None; the second test narrows the Optional
        return rate_coupling(sub.gamma, lam[idx], b, rate, nv) if coupled and rate is not None else None

    iters, t = 0, 0.0
    # stage 1: the largest lift (the objective of max-control-power; min-effort's reachability)
    s1 = solve_block_lp(lift_lp(lb, sub.lift, scale, sub.beta, b,
                                coupling_fn(2) if objective == "max-control-power" else None), backend)
    iters, t = iters + s1.iterations, t + s1.solve_time
    if s1.status == "infeasible":
        return _rate_infeasible(u, status, notes, idx, s1)
    best = np.einsum("ni,ni->n", sub.lift, s1.x)
    final_status = np.array(["optimal"] * idx.size, dtype=object)
    if objective == "max-control-power":
        prices = _prices(s1, lb.names, lb.bounds, scale)
        x, it2, t2, solver_status = _tie_break(lb, sub.lift, scale, best, sub.beta, sub.gamma, b, backend,
                                               coupling_fn if coupled else None, x1=s1.x)
        iters, t = iters + it2, t + t2
    else:
        q = m.dynamic_pressure(lam[idx])
        target = problem.schedule.target * q * m.area * m.d.cl_beta * b
        reach = best >= target - 1e-9 * np.abs(target)
        floor = np.where(reach, np.minimum(target, floor_values(best, scale)), floor_values(best, scale))
        s3 = solve_block_lp(min_gamma_lp(lb, sub.lift, scale, sub.gamma, sub.beta, b, floor, coupling_fn(3)),
                            backend)
        iters, t = iters + s3.iterations, t + s3.solve_time
        if s3.status == "infeasible":
            return _rate_infeasible(u, status, notes, idx, s3)
        x = s3.x[:, :2]
        final_status[~reach] = "target-unreachable"
        # |gamma| [rad] saved per unit of each limit (floor row and epigraph rows follow the limits)
        prices = _prices(s3, lb.names, lb.bounds, np.ones(idx.size))
        lift_now = np.einsum("ni,ni->n", sub.lift, x)
        for j, i in enumerate(idx):
            if reach[j] and lift_now[j] <= target[j] + 1e-6 * max(abs(target[j]), 1e-12):
                notes[i].append("target_lift")
        solver_status = s3.solver_status
    u[idx] = x
    for j, i in enumerate(idx):
        status[i] = str(final_status[j])
    if coupled and rate is not None:
        r = np.einsum("ni,ni->n", sub.gamma, x) / b
        slack = np.abs(np.diff(r)) >= rate * np.diff(lam[idx]) * (1 - 1e-6)
        for k in np.flatnonzero(slack):
            for i in (idx[k], idx[k + 1]):
                if "rate_limit" not in notes[i]:
                    notes[i].append("rate_limit")
    full_prices = {k: _scatter(v, idx, n) for k, v in prices.items()}
    return SolveOutcome(u=u, status=status, notes=notes, prices=full_prices, solver_status=solver_status,
                        iterations=iters, solver_time=t)


def _scatter(v: np.ndarray, idx: np.ndarray, n: int) -> np.ndarray:
    out = np.full(n, np.nan)
    out[idx] = v
    return out


def _rate_infeasible(u: np.ndarray, status: list[str], notes: list[list[str]], idx: np.ndarray,
                     sol: LPSolution) -> SolveOutcome:
    for i in idx:
        notes[i] = ["rate_limit"]
    return SolveOutcome(u=u, status=status, notes=notes, solver_status=sol.solver_status,
                        iterations=sol.iterations, solver_time=sol.solve_time)


def solve_convex(problem: "Problem", backend: Backend = "clarabel") -> Result:
    """Optimise a problem's schedule with the convex path; see the module docstring.

    Parameters
    ----------
    problem : Problem          with ``[aero] lift_model = "linear"``
    backend : "clarabel" | "cvxpy"   Clarabel's own API (default) or the same LP through cvxpy

    Returns
    -------
    Result
        Certified: every returned point satisfies every limit to 1e-7 (relative), re-evaluated by
        :func:`gearing_opt.model.response.response_from_model`.

    Raises
    ------
    CertificationError
        If a solver's point fails the re-evaluation (never expected; a solver failure).
    """
    if problem.schedule.objective == "robust-max-lift":
        from .robust import solve_robust

        return solve_robust(problem, backend)
    t0 = time.perf_counter()
    lam = problem.lambdas()
    m = SectionModel.from_problem(problem)
    lam_div_eff = divergence_eigen_lambda(m)
    inc = included_points(lam, lam_div_eff, problem.limits.divergence_margin)
    idx = np.flatnonzero(inc)
    obj = problem.schedule.objective
    if idx.size == 0:
        out = SolveOutcome(u=np.zeros((0, 2)), status=[], notes=[], solver_status="not solved")
    elif obj == "max-lift":
        out = _max_lift(problem, m, lam[idx], backend)
    elif obj in ("max-control-power", "min-effort"):
        out = _held_te(problem, m, lam[idx], backend, obj)
    else:
        raise ValueError(f"objective must be one of max-lift, max-control-power, min-effort, robust-max-lift, "
                         f"got {obj!r}")
    resp_in = response_from_model(m, lam[idx], out.u[:, 0], out.u[:, 1])
    certify(problem, resp_in)
    if obj in ("max-control-power", "min-effort"):
        _certify_held(problem, resp_in, out)
    resp = merge_response(empty_response(m, lam), resp_in, idx)
    status = ["excluded-divergence"] * lam.shape[0]
    active: list[list[str]] = [[] for _ in range(lam.shape[0])]
    binding = binding_limits(problem, resp_in)
    for j, i in enumerate(idx):
        status[i] = out.status[j]
        active[i] = (binding[j] if out.status[j] != "infeasible" else []) + out.notes[j]
    solve_time = time.perf_counter() - t0
    # min-effort's objective is |gamma| and its unreachable points sit at a degenerate vertex (the lift floor
    # pins the one free variable), so its duals are no lift prices: reported for the lift objectives only
    prices = ({} if obj == "min-effort" else {k: _scatter(v, idx, lam.shape[0]) for k, v in out.prices.items()})
    extra = {"solver_detail": {"backend": backend, "iterations": out.iterations},
             "timing": {"solver_s": out.solver_time}, "shadow_prices": prices}
    return build_result(problem, lam, resp, status, active, solver_name="convex",
                        solver_status=out.solver_status, solve_time=solve_time, extra_summary=extra,
                        lambda_divergence_effective=lam_div_eff,
                        shadow_objective_unit="deg" if obj == "min-effort" else "N")


def _certify_held(problem: "Problem", resp: "StaticResponse", out: SolveOutcome) -> None:
    b = problem.schedule.held_te_deflection()
    ok = np.array([s != "infeasible" for s in out.status])
    err = np.abs(resp.beta[ok] - b)
    if np.any(err > 1e-7 * max(b, 1e-3)):
        raise CertificationError(f"{problem.name}: the held TE deflection is off by {err.max():.3g} rad")
