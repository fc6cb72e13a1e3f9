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

Points past the divergence or flutter margin are ``excluded-divergence`` / ``excluded-flutter``
(:mod:`gearing_opt.optimise.margin`; not solved). Points where no command satisfies the limits
(held TE only: with both deflections free, u = 0 is always feasible) are ``infeasible`` with the
conflicting limits in ``active_constraints``.

Continuity (:mod:`gearing_opt.optimise.continuity`, docs/schedule.md): limits between grid points
(``between_points``, default on), under an airspeed error (``q_margin``) and deflection rate rows
(``deflection_rate_deg``; ``rate_limit`` on r with the TE held) couple neighbouring points, and the
schedule is then ONE LP: max-lift and max-control-power guarded (:mod:`gearing_opt.optimise.guard`: the
smallest worst relative shortfall s* against each point's pointwise optimum, then the total lift with every
point held there; ``summary["continuity_shortfall"]``); min-effort first the total of min(lift, target) (the
schedule that falls least short of the target), then the total |gamma|. Where the rate rows alone make a held-TE
chain infeasible (the LE cannot move fast enough between two points' feasible intervals) the later
point is ``infeasible`` with ``rate_limit`` named and the chain restarts after it. Where the solver
stops without an answer, or a returned point fails certification, the points are ``solver-failed``.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..model.equilibrium import SectionModel, divergence_eigen_lambda
from ..model.response import LinearMaps, linear_maps, response_from_model
from ..options import SECTION_HELD_OBJECTIVES, SECTION_OBJECTIVES, SOLVED_STATUSES, Status
from .assemble import build_result, empty_response, merge_response
from .certify import CertificationError, held_te_basis, held_te_screen
from .continuity import rate_cost as lift_given_up
from .continuity import (VIOLATION_TOL, BetweenCheck, Continuity, LazyCoupling, PairRows, continuity_of,
                         continuity_summary, dense_check, grid_block, pairs_of, schedule_coupling)
from .formulate import (LimitBlock, capped_lift_lp, floor_values, lift_lp, min_gamma_lp, objective_scale,
                        solve_tie_break, tie_break_lp)
from .margin import exclusion_status, flutter_limit, included_points
from .limits import CHECK_TOL, binding_limits, check_limits
from .guard import Guard, shortfall_of, solve_guarded
from .lp import Backend, BlockLP, LPSolution, LPSolverError, solve_block_lp
from .result import Result

if TYPE_CHECKING:
    from ..spec import Problem

#: re-solves with four times denser sampling where the dense check exceeds VIOLATION_TOL (coarse grids)
REFINE_ROUNDS = 2


__all__ = ["solve_convex", "SolveOutcome", "included_points", "degenerate", "CertificationError", "optimise_points",
           "summary_status"]


@dataclass(frozen=True)
class SolveOutcome:
    """What an objective's solve returns on the included points (n of them).

    Attributes
    ----------
    u : ndarray (n, 2)             commands [rad] (NaN where infeasible)
    status : list[str]
    notes : list[list[str]]        extra names for active_constraints (conflicts, target_lift, rate_limit)
    prices : dict[str, ndarray]    limit -> objective gained per unit of that limit's bound (n,)
    solver_status : str            package vocabulary (:data:`~gearing_opt.optimise.lp.STATUS_MAP`)
    iterations : int
    solver_time : float            [s] inside the solver
    shortfall : float or None      the continuity guard's s* [-] (0 without coupling rows; None: not guarded)
    shortfall_at : int or None     local index of the point where the final schedule's relative shortfall
                                   is largest (None where s* <= ZERO_SHORTFALL)
    """

    u: np.ndarray
    status: list[str]
    notes: list[list[str]]
    prices: dict[str, np.ndarray] = field(default_factory=dict)
    solver_status: str = "optimal"
    iterations: int = 0
    solver_time: float = 0.0
    reason: str = ""
    shortfall: float | None = None
    shortfall_at: int | None = None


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
               gamma: np.ndarray, b_held: float | None, backend: Backend, lazy: LazyCoupling | None = None,
               x1: np.ndarray | None = None) -> tuple[np.ndarray, int, float, str]:
    """Stage 2 where needed: returns (u, iterations, solver time, solver status).

    Without coupling only the :func:`degenerate` points are re-solved (``x1`` = stage-1 optimum);
    with coupling the whole joint problem is (rows generated lazily, :class:`LazyCoupling`).
    """
    n = lift.shape[0]
    eq = beta if b_held is not None else None
    if x1 is not None:
        sel = np.flatnonzero(degenerate(lb.G, x1, lift, eq) |
                             (_underdetermined(lb.G, x1, eq) if lazy is not None else False))
    else:
        sel = np.arange(n)
    u = np.array(x1[:, :2], copy=True) if x1 is not None else np.full((n, 2), np.nan)
    if sel.size == 0:
        return u, 0, 0.0, "optimal"

    def build(rel: float) -> BlockLP:
        # coupled: the points not selected keep their stage-1 commands (constants in the coupling rows)
        cp = lazy.fixed_rows(sel, u, 4) if lazy is not None else None
        return tie_break_lp(lb.G[sel], np.ones((sel.size, lb.m)), lift[sel, None, :],
                            floor_values(best[sel], scale[sel], rel)[:, None], scale[sel], beta[sel], gamma[sel],
                            beta[sel] if b_held is not None else None, b_held, cp)

    iters, t = 0, 0.0
    while True:
        s2, _ = solve_tie_break(build, backend)
        if s2 is None:  # optimal but not tie-broken; recorded in the solver status
            return u, iters, t, "optimal-not-tie-broken"
        iters, t = iters + s2.iterations, t + s2.solve_time
        trial = u.copy()
        trial[sel] = s2.x[:, :2]
        if lazy is None or not lazy.update(trial):
            break
    u[sel] = s2.x[:, :2]
    return u, iters, t, s2.solver_status


def _underdetermined(G: np.ndarray, x: np.ndarray, eq: np.ndarray | None) -> np.ndarray:
    """Points whose own active rows do not fix their optimum (fewer than 2 in the plane, or than 1 besides
    the held-TE equality): their optimum is set through the coupling rows, so the tie-break must see them."""
    active = (1.0 - np.einsum("nmi,ni->nm", G, x[:, :2])) <= 1e-6
    return active.sum(axis=1) < (1 if eq is not None else 2)


def _solve_lazy(make: Callable[[], BlockLP], lazy: LazyCoupling | None, backend: Backend) -> LPSolution:
    """Solve, adding the coupling rows the solution violates until it violates none (:class:`LazyCoupling`);
    iterations and solver time are summed over the rounds."""
    iters, t = 0, 0.0
    while True:
        sol = solve_block_lp(make(), backend)
        iters, t = iters + sol.iterations, t + sol.solve_time
        if lazy is None or sol.status == "infeasible" or not lazy.update(sol.x[:, :2]):
            return dataclasses.replace(sol, iterations=iters, solve_time=t)



def _lazy(rows: PairRows | None, n: int) -> LazyCoupling | None:
    return None if rows is None else LazyCoupling(rows, n)


def _pair_notes(rows: PairRows | None, u: np.ndarray, notes: list[list[str]], local: np.ndarray) -> None:
    """Name the coupling rows that bind: ``rate_limit`` and ``<limit>@between`` on both neighbours."""
    if rows is None:
        return
    sl = rows.slack(u)
    tight = np.abs(sl) <= 1e-6 * np.maximum(1.0, np.abs(rows.rhs))
    for r in np.flatnonzero(tight):
        name = "rate_limit" if rows.is_rate[r] else f"{rows.names[r]}@between"
        for j in (int(rows.k[r]), int(rows.k[r]) + 1):
            if name not in notes[local[j]]:
                notes[local[j]].append(name)


def _max_lift(problem: "Problem", m: SectionModel, lam: np.ndarray, backend: Backend,
              gidx: np.ndarray | None = None, cont: Continuity | None = None) -> SolveOutcome:
    n = lam.shape[0]
    cont = cont if cont is not None else continuity_of(problem)
    pairs = pairs_of(gidx if gidx is not None else np.arange(n))
    maps = linear_maps(m, lam)
    lb = grid_block(problem, m, lam, cont.q_margin, maps, cont.q_samples)
    rows = schedule_coupling(problem, [m], lam, [maps], pairs, cont)
    lz = _lazy(rows, n)
    scale = objective_scale(maps.lift, uniform=rows is not None)
    s1, guard = _stage_one(lambda: lift_lp(lb, maps.lift, scale, coupling=lz.fn(2) if lz else None), lz, backend)
    best = np.einsum("ni,ni->n", maps.lift, s1.x)
    u, it2, t2, st2 = _tie_break(lb, maps.lift, scale, best, maps.beta, maps.gamma, None, backend, lz, x1=s1.x)
    if s1.status == "almost" and st2 == "optimal":
        st2 = "optimal-inaccurate"
    notes: list[list[str]] = [[] for _ in range(n)]
    _pair_notes(rows, u, notes, np.arange(n))
    sf, at = shortfall_of(guard, np.einsum("ni,ni->n", maps.lift, u) / scale)
    return SolveOutcome(u=u, status=[Status.OPTIMAL] * n, notes=notes,
                        prices=_prices(s1, lb.names, lb.bounds, scale), solver_status=st2,
                        iterations=s1.iterations + it2, solver_time=s1.solve_time + t2, shortfall=sf,
                        shortfall_at=at)


def _stage_one(make: Callable[[], BlockLP], lz: LazyCoupling | None, backend: Backend
               ) -> tuple[LPSolution, Guard | None]:
    """The maximising objective's optimum: per point without coupling; with coupling rows the guarded
    stages (:func:`gearing_opt.optimise.guard.solve_guarded`). (solution, guard or None)."""
    if lz is None:
        return _solve_lazy(make, None, backend), None
    g = solve_guarded(make, lz, backend)
    return (g.sol, g) if isinstance(g, Guard) else (g, None)



def _rate_breaks(screen_lo: np.ndarray, screen_hi: np.ndarray, lam: np.ndarray, pairs: np.ndarray,
                 rate: float) -> list[int]:
    """Points (local) a held-TE chain cannot reach under the LE rate: forward propagation of the feasible
    actual-LE interval, ``F[k+1] = [lo, hi][k+1] & (F[k] +/- rate dlambda)``; where it empties, the point
    is dropped and the chain restarts at the next one (exact for the grid-point limits and rate rows)."""
    drop: list[int] = []
    pair_set = set(int(k) for k in pairs)
    cur: tuple[float, float] | None = (float(screen_lo[0]), float(screen_hi[0])) if lam.size else None
    for k in range(lam.size - 1):
        lo, hi = float(screen_lo[k + 1]), float(screen_hi[k + 1])
        if k not in pair_set or cur is None:
            cur = (lo, hi)
            continue
        d = rate * float(lam[k + 1] - lam[k])
        nlo, nhi = max(lo, cur[0] - d), min(hi, cur[1] + d)
        if nlo > nhi + 1e-12 * max(1.0, abs(nlo)):
            drop.append(k + 1)
            cur = None
        else:
            cur = (nlo, nhi)
    return drop


@dataclass(frozen=True)
class _HeldSub:
    """The held-TE problem on its screened-feasible points ``idx``: maps, limit block, coupling rows (lazy),
    objective scale and min-effort's lift target [N] per point."""

    idx: np.ndarray
    sub: LinearMaps
    lb: LimitBlock
    crow: PairRows | None
    lz: LazyCoupling | None
    coupled: bool
    scale: np.ndarray
    target: np.ndarray


def _held_te_feasible(problem: "Problem", m: SectionModel, lam: np.ndarray, b: float, gidx: np.ndarray,
                      cont: Continuity, notes: list[list[str]]) -> np.ndarray:
    """Per point: can the limits (and the LE rate between neighbours) hold with the TE at ``b``? The conflicts
    of the others go to ``notes``."""
    maps = linear_maps(m, lam)
    lb_all = grid_block(problem, m, lam, cont.q_margin, maps, cont.q_samples)
    rows_all = [r for r in _block_rows(lb_all)]
    screen = held_te_screen(m, lam, rows_all, b)
    for i in np.flatnonzero(~screen.feasible):
        notes[i] = list(screen.conflicts[i])
    feasible = screen.feasible.copy()
    if cont.rate_le is not None:
        idx0 = np.flatnonzero(feasible)
        for j in _rate_breaks(screen.lo[idx0], screen.hi[idx0], lam[idx0], pairs_of(gidx[idx0]), cont.rate_le):
            feasible[idx0[j]] = False
            notes[idx0[j]] = ["rate_limit"]
    return feasible


def _held_sub(problem: "Problem", m: SectionModel, lam: np.ndarray, idx: np.ndarray, gidx: np.ndarray,
              cont: Continuity, b: float) -> _HeldSub:
    sub = linear_maps(m, lam[idx])
    lb = grid_block(problem, m, lam[idx], cont.q_margin, sub, cont.q_samples)
    pairs = pairs_of(gidx[idx])
    crow = schedule_coupling(problem, [m], lam[idx], [sub], pairs, cont)
    lz = _lazy(crow, idx.size)
    coupled = crow is not None
    scale = objective_scale(sub.lift, uniform=coupled)
    q = m.dynamic_pressure(lam[idx])
    target = problem.schedule.target * q * m.area * m.d.cl_beta * b
    return _HeldSub(idx, sub, lb, crow, lz, coupled, scale, target)


def _largest_lift(hs: _HeldSub, objective: str, b: float, backend: Backend) -> tuple[LPSolution, Guard | None]:
    """Stage 1: the largest lift (max-control-power's objective, guarded where coupled; min-effort's
    reachability); coupled min-effort: the largest total of min(lift, target). (solution, guard or None)."""
    lb, sub, scale, lz = hs.lb, hs.sub, hs.scale, hs.lz
    if objective == "min-effort" and hs.coupled:
        return _solve_lazy(lambda: capped_lift_lp(lb, sub.lift, scale, sub.beta, b, hs.target,
                                                  lz.fn(3) if lz else None), lz, backend), None

    def make() -> BlockLP:
        return lift_lp(lb, sub.lift, scale, sub.beta, b, lz.fn(2) if lz else None)

    if objective == "max-control-power":
        return _stage_one(make, lz, backend)
    return _solve_lazy(make, lz, backend), None


def _least_gamma(hs: _HeldSub, best: np.ndarray, b: float, backend: Backend) -> tuple[LPSolution, np.ndarray]:
    """min-effort's stage 2: the least |gamma| with each lift at least min(target, its largest lift);
    (solution, target reachable per point)."""
    lb, sub, scale, lz, target = hs.lb, hs.sub, hs.scale, hs.lz, hs.target
    reach = best >= target - 1e-9 * np.abs(target)
    floor = np.where(reach, np.minimum(target, floor_values(best, scale)), floor_values(best, scale))
    s3 = _solve_lazy(lambda: min_gamma_lp(lb, sub.lift, scale, sub.gamma, sub.beta, b, floor,
                                          lz.fn(3) if lz else None), lz, backend)
    return s3, reach


def _target_notes(hs: _HeldSub, x: np.ndarray, reach: np.ndarray, notes: list[list[str]]) -> None:
    """``target_lift`` on every reachable point whose lift sits at the target."""
    target = hs.target
    lift_now = np.einsum("ni,ni->n", hs.sub.lift, x)
    for j, i in enumerate(hs.idx):
        if reach[j] and lift_now[j] <= target[j] + 1e-6 * max(abs(target[j]), 1e-12):
            notes[i].append("target_lift")


def _held_exactly(m: SectionModel, lam: np.ndarray, hs: _HeldSub, b: float, x: np.ndarray) -> np.ndarray:
    """The held TE exactly: commands re-derived from (b, actual gamma) through the model (removes the
    solver's ~1e-9 residual on the equality row, which would otherwise grow with the problem's size)."""
    ub, ug = held_te_basis(m, lam[hs.idx])
    g_act = np.einsum("ni,ni->n", hs.sub.gamma, x)
    return ub * b + ug * g_act[:, None]


def _held_te(problem: "Problem", m: SectionModel, lam: np.ndarray, backend: Backend, objective: str,
             gidx: np.ndarray | None = None, cont: Continuity | None = None) -> SolveOutcome:
    """max-control-power and min-effort: actual beta held at schedule.te_deflection."""
    b = problem.schedule.held_te_deflection()
    n = lam.shape[0]
    gidx = gidx if gidx is not None else np.arange(n)
    cont = cont if cont is not None else continuity_of(problem, held_te=b)
    u = np.full((n, 2), np.nan)
    status: list[str] = [Status.INFEASIBLE] * n
    notes: list[list[str]] = [[] for _ in range(n)]
    idx = np.flatnonzero(_held_te_feasible(problem, m, lam, b, gidx, cont, notes))
    if idx.size == 0:
        return SolveOutcome(u=u, status=status, notes=notes, solver_status="infeasible")
    hs = _held_sub(problem, m, lam, idx, gidx, cont, b)
    sub, scale = hs.sub, hs.scale
    iters, t = 0, 0.0
    s1, guard = _largest_lift(hs, objective, b, backend)
    iters, t = iters + s1.iterations, t + s1.solve_time
    if s1.status == "infeasible":
        return _coupling_infeasible(u, status, notes, idx, s1, cont)
    best = np.einsum("ni,ni->n", sub.lift, s1.x[:, :2])
    if objective == "min-effort" and hs.coupled:
        best = np.minimum(best, s1.x[:, 2] * scale)
    final_status = np.array([Status.OPTIMAL] * idx.size, dtype=object)
    inaccurate = s1.status == "almost"
    if objective == "max-control-power":
        prices = _prices(s1, hs.lb.names, hs.lb.bounds, scale)
        x, it2, t2, solver_status = _tie_break(hs.lb, sub.lift, scale, best, sub.beta, sub.gamma, b, backend,
                                               hs.lz, x1=s1.x)
        iters, t = iters + it2, t + t2
    else:
        s3, reach = _least_gamma(hs, best, b, backend)
        iters, t = iters + s3.iterations, t + s3.solve_time
        if s3.status == "infeasible":
            return _coupling_infeasible(u, status, notes, idx, s3, cont)
        inaccurate = inaccurate or s3.status == "almost"
        x = s3.x[:, :2]
        final_status[~reach] = Status.TARGET_UNREACHABLE
        # |gamma| [rad] saved per unit of each limit (floor row and epigraph rows follow the limits)
        prices = _prices(s3, hs.lb.names, hs.lb.bounds, np.ones(idx.size))
        _target_notes(hs, x, reach, notes)
        solver_status = s3.solver_status
    if inaccurate and solver_status == "optimal":
        solver_status = "optimal-inaccurate"
    x = _held_exactly(m, lam, hs, b, x)
    u[idx] = x
    for j, i in enumerate(idx):
        status[i] = str(final_status[j])
    _pair_notes(hs.crow, x, notes, idx)
    full_prices = {k: _scatter(v, idx, n) for k, v in prices.items()}
    sf, at = (None, None) if objective == "min-effort" else \
        shortfall_of(guard, np.einsum("ni,ni->n", sub.lift, x) / scale)
    return SolveOutcome(u=u, status=status, notes=notes, prices=full_prices, solver_status=solver_status,
                        iterations=iters, solver_time=t, shortfall=sf,
                        shortfall_at=None if at is None else int(idx[at]))


def _block_rows(lb: LimitBlock) -> list[Any]:
    """The rows of a normalised :class:`LimitBlock` as unit-bound LimitRows (for the held-TE screen); each
    limit's +/- pair becomes one row |a @ u| <= 1."""
    from .limits import LimitRow

    out = []
    for r in range(0, lb.m, 2):
        out.append(LimitRow(name=lb.names[r], coef=lb.G[:, r, :], bound=np.ones(lb.G.shape[0]), unit="-"))
    return out


def _scatter(v: np.ndarray, idx: np.ndarray, n: int) -> np.ndarray:
    out = np.full(n, np.nan)
    out[idx] = v
    return out


def _coupling_infeasible(u: np.ndarray, status: list[str], notes: list[list[str]], idx: np.ndarray,
                         sol: LPSolution, cont: Continuity) -> SolveOutcome:
    """The joint problem has no solution although every point alone has: the coupling rows conflict."""
    names = (["rate_limit"] if cont.has_rate else []) + (["between_points"] if cont.between else []) + \
        (["q_margin"] if cont.q_margin > 0 else [])
    for i in idx:
        notes[i] = list(names)
    return SolveOutcome(u=u, status=status, notes=notes, solver_status="infeasible",
                        iterations=sol.iterations, solver_time=sol.solve_time)


def optimise_points(problem: "Problem", m: SectionModel, lam: np.ndarray, gidx: np.ndarray, backend: Backend,
                    cont: Continuity | None = None) -> SolveOutcome:
    """The objective's solve on the included points ``lam`` (global indices ``gidx``); solver failures
    become per-point ``solver-failed`` statuses (never an exception)."""
    obj = problem.schedule.objective
    n = lam.shape[0]
    if n == 0:
        return SolveOutcome(u=np.zeros((0, 2)), status=[], notes=[], solver_status="not-solved")
    try:
        if obj == "max-lift":
            return _max_lift(problem, m, lam, backend, gidx, cont)
        if obj in SECTION_HELD_OBJECTIVES:
            if cont is None:
                cont = continuity_of(problem, held_te=problem.schedule.held_te_deflection())
            return _held_te(problem, m, lam, backend, obj, gidx, cont)
    except LPSolverError as exc:
        return _failed(n, str(exc))
    raise ValueError(f"objective must be one of {', '.join(SECTION_OBJECTIVES)}, got {obj!r}")


def _failed(n: int, reason: str) -> SolveOutcome:
    return SolveOutcome(u=np.full((n, 2), np.nan), status=[Status.SOLVER_FAILED] * n, notes=[[] for _ in range(n)],
                        solver_status="solver-failed", reason=reason)


def summary_status(point_status: list[str], lp_status: str) -> str:
    """The summary's solver status in the package's vocabulary: the LP's status, or ``solver-failed`` /
    ``partly-solver-failed`` where points failed."""
    failed = sum(1 for s in point_status if s == Status.SOLVER_FAILED)
    if failed and failed == len(point_status):
        return "solver-failed"
    if failed:
        return "partly-solver-failed"
    return lp_status


def _certify_points(problem: "Problem", m: SectionModel, lam: np.ndarray, out: SolveOutcome,
                    held: float | None) -> tuple[np.ndarray, list[str], list[str]]:
    """Re-evaluate every returned point with the model layer (limits to CHECK_TOL relative, the held TE
    to CHECK_TOL of its value); a point that fails becomes ``solver-failed`` with NaN commands.

    Returns (commands, statuses, reasons)."""
    u = np.array(out.u, dtype=float, copy=True)
    status = list(out.status)
    reasons: list[str] = []
    ok = np.array([s in SOLVED_STATUSES for s in status], dtype=bool) & \
        np.all(np.isfinite(u), axis=1)
    if not ok.any():
        return u, status, reasons
    k = np.flatnonzero(ok)
    resp = response_from_model(m, lam[k], u[k, 0], u[k, 1])
    bad = check_limits(problem, resp, CHECK_TOL)
    for j, names in enumerate(bad):
        if held is not None and abs(float(resp.beta[j]) - held) > CHECK_TOL * held + 1e-15:
            names = names + ["held te_deflection"]
        if names:
            i = int(k[j])
            status[i] = Status.SOLVER_FAILED
            u[i] = np.nan
            reasons.append(f"lambda = {lam[i]:.6g}: the solver's point violates {', '.join(names)} "
                           f"(beyond {CHECK_TOL:g} relative); not reported")
    return u, status, reasons


def _solve_refined(problem: "Problem", m: SectionModel, lam: np.ndarray, idx: np.ndarray, backend: Backend,
                   cont: Continuity, held: float | None
                   ) -> tuple[SolveOutcome, np.ndarray, list[str], list[str], BetweenCheck, Continuity]:
    """Solve and certify the included points ``lam[idx]``, re-solving on denser samples (at most REFINE_ROUNDS
    times) while the dense check between points exceeds VIOLATION_TOL: (outcome, certified commands,
    statuses, reasons, dense check, continuity used)."""
    lim = problem.limits
    for attempt in range(REFINE_ROUNDS + 1):
        out = optimise_points(problem, m, lam[idx], idx, backend, cont)
        u_in, st_in, reasons = _certify_points(problem, m, lam[idx], out, held)
        solved = np.array([s in SOLVED_STATUSES for s in st_in], dtype=bool)
        # the schedule's continuity: the dense check of the interpolated schedule between solved points
        chk = dense_check(problem, m, lam[idx], np.where(solved[:, None], u_in, np.nan), pairs_of(idx),
                          lim.q_margin)
        if chk.max_violation <= VIOLATION_TOL or not (cont.between or cont.q_margin > 0) or attempt == REFINE_ROUNDS:
            break
        cont = cont.refined(lam[idx], pairs_of(idx))  # a coarse grid: sample four times denser and re-solve
    return out, u_in, st_in, reasons, chk, cont


def _point_status(excl: list[str], idx: np.ndarray, st_in: list[str], binding: list[list[str]],
                  notes: list[list[str]]) -> tuple[list[str], list[list[str]]]:
    """(status, active constraints) of every point of the schedule."""
    status = [e for e in excl]
    active: list[list[str]] = [[] for _ in range(len(excl))]
    for j, i in enumerate(idx):
        status[i] = st_in[j]
        here = binding[j] if st_in[j] in SOLVED_STATUSES else []
        # "<limit>@between": the limit binds between this point and a neighbour (not already at the point)
        active[i] = here + [a for a in notes[j] if not (a.endswith("@between") and a[:-8] in here)]
    return status, active


def _pointwise(problem: "Problem", m: SectionModel, lam: np.ndarray, idx: np.ndarray, backend: Backend,
               cont: Continuity, held: float | None) -> tuple[np.ndarray, np.ndarray]:
    """Each point's lift [N] and |actual gamma| [rad] without the rate rows (NaN where not solved)."""
    nall = lam.shape[0]
    pw = optimise_points(problem, m, lam[idx], idx, backend, cont.without_rate())
    pu, pst, _ = _certify_points(problem, m, lam[idx], pw, held)
    plift, pgamma = np.full(nall, np.nan), np.full(nall, np.nan)
    okp = np.array([s in SOLVED_STATUSES for s in pst]) & np.all(np.isfinite(pu), axis=1)
    if okp.any():
        r = response_from_model(m, lam[idx][okp], pu[okp, 0], pu[okp, 1])
        plift[idx[okp]], pgamma[idx[okp]] = r.lift, np.abs(r.gamma)
    return plift, pgamma


def solve_convex(problem: "Problem", backend: Backend = "clarabel", *, interior_samples: int | None = None
                 ) -> Result:
    """Optimise a problem's schedule with the convex path; see the module docstring.

    Parameters
    ----------
    problem : Problem          with ``[aero] lift_model = "linear"``
    backend : "clarabel" | "cvxpy"   Clarabel's own API (default) or the same LP through cvxpy
    interior_samples : int, optional  interior samples per interval (default: enough for a lambda spacing
                                      of 0.006, at most 8; :mod:`gearing_opt.optimise.continuity`)

    Returns
    -------
    Result
        Certified: every returned point satisfies every limit to 1e-7 (relative), re-evaluated by
        :func:`gearing_opt.model.response.response_from_model`; points that do not are
        ``solver-failed``. ``summary["between_points_max_violation"]`` is the dense check's largest
        violation (relative to each limit) of the interpolated schedule.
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
    cont = continuity_of(problem, samples=interior_samples, held_te=held)
    out, u_in, st_in, reasons, chk, cont = _solve_refined(problem, m, lam, idx, backend, cont, held)
    if out.reason:
        reasons.insert(0, out.reason)
    resp_in = response_from_model(m, lam[idx], u_in[:, 0], u_in[:, 1])
    resp = merge_response(empty_response(m, lam), resp_in, idx)
    status, active = _point_status(excl, idx, st_in, binding_limits(problem, resp_in), out.notes)
    shortfall = (out.shortfall, None if out.shortfall_at is None else float(lam[idx][out.shortfall_at]))
    rate_cost = None
    pointwise = None
    if cont.has_rate and idx.size:
        pointwise, p_gamma = _pointwise(problem, m, lam, idx, backend, cont, held)
        rate_cost = lift_given_up(lam, np.asarray(resp.lift, float), pointwise,
                                  (np.abs(np.asarray(resp.gamma, float)), p_gamma) if obj == "min-effort" else None)
    solve_time = time.perf_counter() - t0
    # min-effort's objective is |gamma| and its unreachable points sit at a degenerate vertex (the lift floor
    # pins the one free variable), so its duals are no lift prices: reported for the lift objectives only
    prices = ({} if obj == "min-effort" else {k: _scatter(v, idx, nall) for k, v in out.prices.items()})
    extra = {"solver_detail": {"backend": backend, "iterations": out.iterations},
             "timing": {"solver_s": out.solver_time}, "shadow_prices": prices,
             **continuity_summary(problem, lam, status, lam_f, f_src, chk, rate_cost, reasons, shortfall)}
    res = build_result(problem, lam, resp, status, active, solver_name="convex",
                       solver_status=summary_status([status[i] for i in idx], out.solver_status) if idx.size else "not-solved",
                       solve_time=solve_time, extra_summary=extra, lambda_divergence_effective=lam_div_eff,
                       shadow_objective_unit="deg" if obj == "min-effort" else "N")
    if pointwise is not None:
        res.schedule["pointwise_lift_N"] = pointwise
    return res
