"""robust-max-lift: one set of servo commands per lambda that satisfies every limit in every
scenario and maximises the worst scenario's lift.

Each scenario is the problem with another derivative set (``problem.scenario_derivatives``; hinge
coefficients shared), hence its own linear maps. Per point the LP is::

    maximise t   subject to   t <= lift_s @ u,   |coef_s @ u| <= bound   for every scenario s

then the tie-break (:func:`gearing_opt.optimise.formulate.tie_break_lp`) keeps every scenario's
lift at or above the optimum t (to 1e-9 relative) and minimises |beta| + |gamma| of the *first*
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

from ..aero.derivatives import Derivatives
from ..aero.paper import paper_derivatives
from ..model.equilibrium import SectionModel, divergence_eigen_lambda
from ..model.response import LinearMaps, linear_maps, response_from_model
from ..options import Status
from .assemble import build_result, empty_response, merge_response, schedule_frame
from .continuity import (Continuity, LazyCoupling, continuity_of, continuity_summary, dense_check, grid_block,
                         pairs_of, schedule_coupling)
from .formulate import LimitBlock, floor_values, objective_scale, robust_lp, solve_tie_break, tie_break_lp
from .guard import Guard, shortfall_of, solve_guarded, solve_lazy
from .limits import CHECK_TOL, binding_limits, check_limits
from .lp import Backend, BlockLP, LPSolverError
from .margin import exclusion_status, flutter_limit
from .result import Result

if TYPE_CHECKING:
    from ..model.response import StaticResponse
    from ..spec import Problem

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


@dataclasses.dataclass(frozen=True)
class _Points:
    """The solved points of :func:`solve_robust`: commands [rad] (NaN where failed), solver counters, prices."""

    u: np.ndarray
    iterations: int
    solver_s: float
    solver_status: str
    prices: dict[str, np.ndarray]
    reasons: list[str]
    failed: np.ndarray
    shortfall: tuple[float | None, int | None] = (None, None)


def _robust_blocks(scen: list[tuple[str, "Problem"]], models: list[SectionModel], li: np.ndarray,
                   pairs: np.ndarray, cont: Continuity
                   ) -> tuple[list[LinearMaps], list[LimitBlock], list[np.ndarray], np.ndarray, LazyCoupling | None]:
    """(maps, limit blocks, lift rows, objective scale, lazy coupling rows) of every scenario at the lambdas."""
    maps = [linear_maps(m, li) for m in models]
    blocks = [grid_block(p, m, li, cont.q_margin, mp, cont.q_samples) for (_, p), m, mp in zip(scen, models, maps)]
    lifts = [mp.lift for mp in maps]
    rows = schedule_coupling(scen[0][1], models, li, maps, pairs, cont)
    uniform = rows is not None
    scale = np.max(np.stack([objective_scale(lf, uniform=uniform) for lf in lifts]), axis=0)
    lz = LazyCoupling(rows, li.shape[0]) if rows is not None else None
    return maps, blocks, lifts, scale, lz


def _solve_lps(maps: list[LinearMaps], blocks: list[LimitBlock], lifts: list[np.ndarray], scale: np.ndarray,
               lz: LazyCoupling | None, backend: Backend
               ) -> tuple[np.ndarray, int, float, str, dict[str, np.ndarray], tuple[float, int | None]]:
    """The robust LP (guarded where coupled, :mod:`gearing_opt.optimise.guard`) and its tie-break: (commands,
    iterations, solver time [s], status, prices by limit, (s*, local index where the shortfall is largest))."""

    def make() -> BlockLP:
        return robust_lp(blocks, lifts, scale, lz.fn(3) if lz else None)

    def value(u: np.ndarray) -> np.ndarray:  # the worst scenario's lift [scaled]
        return np.asarray(np.min(np.stack([np.einsum("ni,ni->n", lf, u) for lf in lifts]), axis=0) / scale)

    fl = np.zeros((scale.shape[0], len(lifts), 3))
    for k, lf in enumerate(lifts):
        fl[:, k, :2] = lf / scale[:, None]
    guard = solve_guarded(make, lz, backend, value, fl) if lz is not None else None
    if guard is None:
        s1 = solve_lazy(make, None, backend)
    else:
        s1 = guard.sol if isinstance(guard, Guard) else guard
    guard = guard if isinstance(guard, Guard) else None
    worst = s1.x[:, 2] * scale
    g_all = np.concatenate([b.G for b in blocks], axis=1)

    def build(rel: float) -> BlockLP:
        return tie_break_lp(g_all, np.ones(g_all.shape[:2]), np.stack(lifts, axis=1),
                            np.repeat(floor_values(worst, scale, rel)[:, None], len(lifts), axis=1), scale,
                            maps[0].beta, maps[0].gamma, coupling=lz.fn(4) if lz else None)

    s2, _ = solve_tie_break(build, backend)
    while s2 is not None and lz is not None and lz.update(s2.x[:, :2]):
        s2, _ = solve_tie_break(build, backend)
    if s2 is None:  # optimal but not tie-broken
        u = s1.x[:, :2]
        iters, t_solver, solver_status = s1.iterations, s1.solve_time, "optimal-not-tie-broken"
    else:
        u = s2.x[:, :2]
        iters, t_solver, solver_status = s1.iterations + s2.iterations, s1.solve_time + s2.solve_time, \
            s2.solver_status
    if s1.status == "almost" and solver_status == "optimal":
        solver_status = "optimal-inaccurate"
    prices: dict[str, np.ndarray] = {}
    off = 0
    for b in blocks:
        for j, name in enumerate(b.names):
            v = scale * s1.z[:, off + j] / b.bounds[:, j]
            prices[name] = prices.get(name, 0.0) + v
        off += b.m
    return u, iters, t_solver, solver_status, prices, shortfall_of(guard, value(u))


def _certify(scen: list[tuple[str, "Problem"]], models: list[SectionModel], li: np.ndarray, u: np.ndarray,
             failed: np.ndarray, reasons: list[str]) -> None:
    """Certification in every scenario: a point that fails in any is marked in ``failed`` (not reported)."""
    for (name, p), m in zip(scen, models):
        ok = ~failed
        if not ok.any():
            break
        r_chk = response_from_model(m, li[ok], u[ok, 0], u[ok, 1])
        for jj, bad in zip(np.flatnonzero(ok), check_limits(p, r_chk, CHECK_TOL)):
            j = int(jj)
            if bad:
                failed[j] = True
                reasons.append(f"lambda = {li[j]:.6g}: the solver's point violates {', '.join(bad)} in "
                               f"scenario {name} (beyond {CHECK_TOL:g} relative); not reported")


def _points(scen: list[tuple[str, "Problem"]], models: list[SectionModel], li: np.ndarray, pairs: np.ndarray,
            cont: Continuity, backend: Backend) -> _Points:
    """Solve and certify the robust problem at the admitted lambdas ``li``."""
    n = li.shape[0]
    iters, t_solver, solver_status = 0, 0.0, "not-solved"
    u = np.zeros((0, 2))
    prices: dict[str, np.ndarray] = {}
    reasons: list[str] = []
    failed = np.zeros(n, dtype=bool)
    shortfall: tuple[float | None, int | None] = (None, None)
    if n:
        maps, blocks, lifts, scale, lz = _robust_blocks(scen, models, li, pairs, cont)
        try:
            u, iters, t_solver, solver_status, prices, shortfall = _solve_lps(maps, blocks, lifts, scale, lz,
                                                                              backend)
        except LPSolverError as exc:
            u = np.full((n, 2), np.nan)
            failed[:] = True
            solver_status = "solver-failed"
            reasons.append(str(exc))
        _certify(scen, models, li, u, failed, reasons)
        u = np.where(failed[:, None], np.nan, u)
    return _Points(u, iters, t_solver, solver_status, prices, reasons, failed, shortfall)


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


def _full_prices(prices: dict[str, np.ndarray], idx: np.ndarray, n_all: int) -> dict[str, np.ndarray]:
    """The shadow prices on every lambda (NaN where not solved)."""
    full_prices = {}
    for k, v in prices.items():
        arr = np.full(n_all, np.nan)
        arr[idx] = v
        full_prices[k] = arr
    return full_prices


def _with_rate_cost(res: Result, problem: "Problem", backend: Backend, interior_samples: int | None,
                    lam: np.ndarray) -> Result:
    """The lift given up to the rate rows: the same robust problem without them (same limits)."""
    from .continuity import rate_cost

    free = dataclasses.replace(problem, schedule=dataclasses.replace(problem.schedule, deflection_rate=None))
    pw = solve_robust(free, backend, interior_samples=interior_samples).schedule["lift_N"].to_numpy(float)
    res.schedule["pointwise_lift_N"] = pw
    summary = dict(res.summary)
    summary["rate_cost"] = rate_cost(lam, res.schedule["lift_N"].to_numpy(float), pw)
    return dataclasses.replace(res, summary=summary)


def solve_robust(problem: "Problem", backend: Backend = "clarabel", *, interior_samples: int | None = None
                 ) -> Result:
    """Solve a robust-max-lift problem; see the module docstring. Certified in every scenario.

    With ``between_points`` / ``q_margin`` / ``deflection_rate_deg`` the limit rows between points, at the
    q-margin samples and the rate rows are enforced in every scenario, and the objective is the sum over
    points of the worst scenario's lift, guarded (:mod:`gearing_opt.optimise.guard`): every point's worst lift
    within s* (``summary["continuity_shortfall"]``) of its own pointwise robust optimum.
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
    n_all, n = lam.shape[0], idx.size
    li = lam[idx]
    cont = continuity_of(problem, samples=interior_samples)
    pairs = pairs_of(idx)
    pts = _points(scen, models, li, pairs, cont, backend)
    u, failed = pts.u, pts.failed
    status = list(excl)
    for j, i in enumerate(idx):
        status[i] = Status.SOLVER_FAILED if failed[j] else Status.OPTIMAL
    chk = None
    if n:
        chks = [dense_check(p, m, li, u, pairs, cont.q_margin) for (_, p), m in zip(scen, models)]
        chk = max(chks, key=lambda c: c.max_violation)
    frames, resps, plain_bind, sched_active = _scenario_frames(scen, models, lam, idx, u, status)
    sched, w = _worst_schedule(frames, resps, sched_active)
    extra = {"solver_detail": {"backend": backend, "iterations": pts.iterations},
             "timing": {"solver_s": pts.solver_s},
             "shadow_prices": _full_prices(pts.prices, idx, n_all),
             **continuity_summary(problem, lam, status, lam_f, f_src, chk, None, pts.reasons,
                                 (pts.shortfall[0], None if pts.shortfall[1] is None else float(li[pts.shortfall[1]]))),
             "scenarios": {name: d.as_dict() for name, d in problem.scenario_derivatives},
             "worst_scenario": [names[w[i]] if status[i] == Status.OPTIMAL else None for i in range(n_all)]}
    res = build_result(problem, lam, resps[0], status, sched_active, solver_name="convex",
                       solver_status="partly-solver-failed" if failed.any() and not failed.all()
                       else pts.solver_status,
                       solve_time=time.perf_counter() - t0, extra_summary=extra,
                       lambda_divergence_effective=lde, scenarios=pd.concat(frames, ignore_index=True),
                       baseline_derivatives=baseline_derivatives(problem), schedule=sched,
                       price_binding=plain_bind)
    if cont.has_rate and n:
        res = _with_rate_cost(res, problem, backend, interior_samples, lam)
    return res
