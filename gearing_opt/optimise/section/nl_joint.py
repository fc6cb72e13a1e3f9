"""The rate-limited schedule as one joint NLP: ``|r_{i+1} - r_i| <= rate (lambda_{i+1} - lambda_i)``.

``r_i = gamma_i / beta_i`` (nominal actual deflections) is not convex when both deflections are free
(max-lift, robust-max-lift); here it is a variable with the equality ``gamma_i - r_i beta_i = 0``
(degrees), and the point blocks of :func:`gearing_opt.optimise.section.nl_formulation.point_block` are stacked
with lambda fixed at each point. Objectives follow the convex path's joint problems:

- lift objectives: maximise the total lift ``sum q_i S t_i`` (scaled by the largest ``q S``), then the
  tie-break: every point's lift kept within 1e-9 of the joint optimum, minimise ``sum |beta_i| + |gamma_i|``;
- min-effort: minimise ``sum |gamma_i|`` with each point's lift at least min(target, its own largest
  lift without the rate limit).

IPOPT runs with :data:`JOINT_OPTIONS` (optimality tolerance 1e-9). The tie-break stage is degenerate
(every point's lift floor and limit active, multipliers not unique), so IPOPT may still stop at
``Solved_To_Acceptable_Level`` there; the result is the optimum to the acceptable tolerance 1e-8 and
each point is certified independently as in the per-point path.

Warm start: the per-point solutions. A joint problem IPOPT cannot solve makes every participating
point ``infeasible`` with ``rate_limit`` named; otherwise each point is checked as in the per-point path.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from ...options import Status
from ..limits import limit_specs
from .nl_formulation import DEG, IPOPT_OPTIONS, SUCCESS, Block, Layout, point_block
from .nl_setup import PointOutcome, Setup, stage_floor

if TYPE_CHECKING:
    from .nl_formulation import PointNLP

__all__ = ["solve_joint", "R_BOUND", "JOINT_OPTIONS"]

#: bound on the gearing variables [-] (the problem schema's gearing range)
R_BOUND = 1e3
#: IPOPT options of the joint NLP: the per-point ones with the optimality tolerance relaxed to 1e-9 (the
#: constraint tolerance stays 1e-11; every point is then certified by nl_check). At 1e-11 the stacked NLP
#: of a saturating problem could end in Restoration_Failed (e.g. nonlinear-table's limits, saturating
#: lift, rate 3), which made every point infeasible.
JOINT_OPTIONS: dict[str, Any] = {**IPOPT_OPTIONS, "ipopt.tol": 1e-9}


@dataclass(frozen=True)
class _Stacked:
    """The joint NLP: variables ``W`` (each point's block and its gearing r), constraint rows and bounds, the
    warm start, the rows of the lift floors and the objective's terms."""

    W: Any  # CasADi SX
    g: list[Any]
    lbg: list[float]
    ubg: list[float]
    lbw: list[float]
    ubw: list[float]
    w0: list[float]
    floor_rows: list[int]
    t_terms: list[Any]
    eb_terms: list[Any]
    eg_terms: list[Any]


def _warm_start(j: int, w_prev: np.ndarray | None, blk: Block, lay: Layout) -> list[float]:
    """Point ``j``'s start: its per-point solution within the block's bounds, and its gearing."""
    if w_prev is None:  # excluded by `part`
        raise RuntimeError(f"point {j}: no per-point solution to warm-start the joint NLP")
    wk = np.clip(w_prev, blk.lbw, blk.ubw)
    bdeg = wk[lay.x(0)][1]
    r0 = wk[lay.x(0)][2] / bdeg if abs(bdeg) > 1e-9 else 0.0
    return list(wk) + [float(np.clip(r0, -R_BOUND, R_BOUND))]


def _stack(setup: "Setup", lay: Layout, lam: np.ndarray, part: list[int], outcomes: list["PointOutcome"],
           rate: float) -> _Stacked:
    """The point blocks of ``part`` stacked with their gearing equalities, and the rate rows between them."""
    nb = lay.n + 1
    W = ca.SX.sym("W", nb * len(part))
    g: list[Any] = []  # CasADi SX expressions
    lbg: list[float] = []
    ubg: list[float] = []
    lbw: list[float] = []
    ubw: list[float] = []
    w0: list[float] = []
    floor_rows: list[int] = []
    specs = limit_specs(setup.problem)
    qs = np.array([setup.models[0].dynamic_pressure(float(lam[j])) * setup.models[0].area for j in part])
    qscale = qs / qs.max()
    t_terms: list[Any] = []
    eb_terms: list[Any] = []
    eg_terms: list[Any] = []
    rs: list[Any] = []
    for k, j in enumerate(part):
        w = W[k * nb:k * nb + lay.n]
        r = W[k * nb + lay.n]
        blk = point_block(setup.models, specs, float(lam[j]), w, setup.b_held)
        floor_rows.append(len(g) + blk.floor_row)
        g += blk.g
        lbg += blk.lbg
        ubg += blk.ubg
        x0 = w[lay.x(0)]
        g.append(x0[2] - r * x0[1])
        lbg.append(0.0)
        ubg.append(0.0)
        lbw += list(blk.lbw) + [-R_BOUND]
        ubw += list(blk.ubw) + [R_BOUND]
        w0 += _warm_start(j, outcomes[j].w, blk, lay)
        t_terms.append(qscale[k] * w[lay.t])
        eb_terms.append(w[lay.eb])
        eg_terms.append(w[lay.eg])
        rs.append(r)
    for k in range(len(part) - 1):
        dl = rate * float(lam[part[k + 1]] - lam[part[k]])
        g.append((rs[k + 1] - rs[k]) / dl)
        lbg.append(-1.0)
        ubg.append(1.0)
    return _Stacked(W, g, lbg, ubg, lbw, ubw, w0, floor_rows, t_terms, eb_terms, eg_terms)


class _JointSolver:
    """IPOPT on the stacked NLP, objective ``-p0 sum t + 0.1 (p1 sum eb + p2 sum eg)``; counts the iterations."""

    def __init__(self, st: _Stacked) -> None:
        p = ca.SX.sym("p", 3)
        f = -p[0] * ca.sum1(ca.vertcat(*st.t_terms)) + 0.1 * (p[1] * ca.sum1(ca.vertcat(*st.eb_terms))
                                                              + p[2] * ca.sum1(ca.vertcat(*st.eg_terms)))
        self.solver = ca.nlpsol("gearing_joint", "ipopt", {"x": st.W, "p": p, "f": f, "g": ca.vertcat(*st.g)},
                                dict(JOINT_OPTIONS))
        self.lbg_a = np.array(st.lbg)
        self.bounds = dict(lbx=np.array(st.lbw), ubx=np.array(st.ubw), ubg=np.array(st.ubg))
        self.floor_rows = st.floor_rows
        self.iters = 0

    def run(self, x0: np.ndarray, weights: list[float], floors: np.ndarray | None) -> tuple[np.ndarray, str]:
        """(solution, IPOPT return status) from ``x0`` with objective weights and lift floors (None: none)."""
        lb = self.lbg_a.copy()
        if floors is not None:
            lb[self.floor_rows] = floors
        sol = self.solver(x0=x0, p=weights, lbg=lb, **self.bounds)
        st = self.solver.stats()
        self.iters += int(st.get("iter_count", 0))
        return np.asarray(sol["x"]).ravel(), str(st.get("return_status", "unknown"))


def _run_stages(js: _JointSolver, x0: np.ndarray, setup: "Setup", outcomes: list["PointOutcome"],
                part: list[int], nb: int, lay: Layout) -> tuple[np.ndarray, str]:
    """Min-effort's single stage, or the lift objectives' total lift then tie-break: (solution, status)."""
    if setup.problem.schedule.objective == "min-effort":
        best = np.array([outcomes[j].best_t for j in part])
        target_cl = setup.target_cl
        if target_cl is None:
            raise ValueError("min-effort needs the target lift (setup.target_cl is None)")
        floors = np.array([min(target_cl, stage_floor(b)) for b in best])
        return js.run(x0, [0.0, 0.0, 1.0], floors)
    x1, status = js.run(x0, [1.0, 0.0, 0.0], None)
    x, status2 = x1, status
    if status in SUCCESS:
        tj = np.array([x1[k * nb + lay.t] for k in range(len(part))])
        x2, status2 = js.run(x1, [0.0, 1.0, 1.0], np.array([stage_floor(t) for t in tj]))
        if status2 in SUCCESS:
            x, status = x2, status2
    return x, status


def _rate_binding(x: np.ndarray, rate: float, lam: np.ndarray, part: list[int], nb: int, lay: Layout
                  ) -> np.ndarray:
    """Per point of ``part``: is a rate row next to it binding (to 1e-6 relative)?"""
    r_val = np.array([x[k * nb + lay.n] for k in range(len(part))])
    binding = np.zeros(len(part), dtype=bool)
    for k in range(len(part) - 1):
        if abs(r_val[k + 1] - r_val[k]) >= rate * float(lam[part[k + 1]] - lam[part[k]]) * (1 - 1e-6):
            binding[k] = binding[k + 1] = True
    return binding


def _certified(setup: "Setup", lam: np.ndarray, outcomes: list["PointOutcome"], part: list[int], x: np.ndarray,
               status: str, binding: np.ndarray, nb: int, lay: Layout) -> list["PointOutcome"]:
    """The outcomes with the joint solution's points, each certified as in the per-point path."""
    from .nl_check import check_point

    problem = setup.problem
    obj = problem.schedule.objective
    out = list(outcomes)
    for k, j in enumerate(part):
        wv = x[k * nb:k * nb + lay.n]
        u = (wv[0] * DEG, wv[1] * DEG)
        checks = [check_point(problem, m, float(lam[j]), u, wv[lay.x(s)] * DEG) for s, m in enumerate(setup.models)]
        old = outcomes[j]
        notes = [n for n in old.notes if n != "target_lift"]
        # min-effort always has a target_cl (see nonlinear._setup); the None test only narrows
        if (obj == "min-effort" and old.status == Status.OPTIMAL and setup.target_cl is not None
                and wv[lay.t] <= setup.target_cl * (1 + 1e-6) + 1e-12):
            notes.append("target_lift")
        if binding[k]:
            notes.append("rate_limit")
        if not all(c.ok for c in checks):
            out[j] = PointOutcome(None, Status.INFEASIBLE, f"{status}; check failed", notes, iterations=0)
            continue
        out[j] = PointOutcome(wv, old.status, status, notes, checks, old.iterations, old.best_t)
    return out


def solve_joint(setup: "Setup", nlp: "PointNLP", lam: np.ndarray, outcomes: list["PointOutcome"]
                ) -> tuple[list["PointOutcome"], dict[str, Any]]:
    """Re-solve the schedule's solved points jointly under the rate limit (see the module docstring)."""
    problem = setup.problem
    if problem.schedule.rate_limit is None:
        raise ValueError("solve_joint needs [schedule] rate_limit (the joint NLP is the rate-limited schedule)")
    rate = float(problem.schedule.rate_limit)
    part = [j for j, o in enumerate(outcomes) if o.status != Status.INFEASIBLE and o.w is not None]
    if len(part) < 2:
        return outcomes, {"joint": "fewer than two solved points"}
    lay = nlp.layout
    nb = lay.n + 1
    js = _JointSolver(st := _stack(setup, lay, lam, part, outcomes, rate))
    x0 = np.clip(np.array(st.w0), js.bounds["lbx"], js.bounds["ubx"])
    x, status = _run_stages(js, x0, setup, outcomes, part, nb, lay)
    if status not in SUCCESS:
        out = list(outcomes)
        for j in part:
            out[j] = PointOutcome(None, Status.INFEASIBLE, status, ["rate_limit"], iterations=0)
        return out, {"joint": status, "joint_iterations": js.iters}
    binding = _rate_binding(x, rate, lam, part, nb, lay)
    out = _certified(setup, lam, outcomes, part, x, status, binding, nb, lay)
    return out, {"joint": status, "joint_iterations": js.iters}
