"""min-load wing schedules with continuity: one HiGHS LP over every point (issue 12 + continuity).

The pointwise min-load schedule (:func:`~gearing_opt.optimise.wing_schedule.min_load_schedule`) solves
``min |root_bending|`` subject to ``roll_moment >= target`` and every limit, one LP per point. With a
:class:`~gearing_opt.optimise.system_continuity.SystemContinuity` the points that are optimal on their own are
solved together: variables ``(u_i, t_i)`` per point, objective ``sum t_i`` (the total |root bending|, one
scale), per point ``-t_i <= M_bend u_i <= t_i``, ``M_roll u_i >= target_i`` and the limit rows (at the point
and at q (1 + s q_margin)); across neighbours the between-point and rate rows of
:mod:`~gearing_opt.optimise.system_continuity` (all rows given to HiGHS at once). Points not optimal alone keep
their pointwise status and split the schedule into segments. Certified like every schedule (the system's own
solve, limits to 1e-7 relative), then densely checked; the samples are made four times denser once when the
check exceeds :data:`~gearing_opt.optimise.continuity.VIOLATION_TOL`.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import scipy.optimize
from scipy import sparse

from ..system.limits import OutputLimit
from ..system.linear import LinearAeroelasticSystem
from .certify import CertificationError
from .continuity import VIOLATION_TOL, join_rows, pairs_of
from .system_continuity import (SystemContinuity, between_pair_rows, default_spacing, margin_point_rows,
                                output_rate_rows, sample_count, system_dense_check)
from .limits import CHECK_TOL
from .system_lp import Status, SystemLPResult

__all__ = ["min_load_continuous"]


def _joint(system: LinearAeroelasticSystem, q: np.ndarray, limits: tuple[OutputLimit, ...], target: np.ndarray,
           cont: SystemContinuity, spacing: float) -> tuple[np.ndarray | None, int]:
    """The commands (n, m) of the joint LP at the points ``q`` (one segment or several), None if infeasible."""
    n, m = q.shape[0], len(system.inputs)
    nv = m + 1
    maps = system.output_maps(q)
    bend, roll = maps["root_bending"], maps["roll_moment"]
    g = np.concatenate([np.stack([maps[lim.output] / lim.bound for lim in limits], axis=1),
                        margin_point_rows(system, q, limits, cont.q_margin, cont.q_samples)[0]], axis=1) \
        if limits else np.zeros((n, 0, m))
    blocks, rhs = [], []
    for i in range(n):
        a = np.vstack([np.c_[bend[i][None, :], [[-1.0]]], np.c_[-bend[i][None, :], [[-1.0]]],
                       np.c_[-roll[i][None, :], [[0.0]]], np.c_[g[i], np.zeros((g.shape[1], 1))],
                       np.c_[-g[i], np.zeros((g.shape[1], 1))]])
        blocks.append(sparse.csr_matrix(a))
        rhs.append(np.r_[0.0, 0.0, -target[i], np.ones(2 * g.shape[1])])
    a_ub, b_ub = sparse.block_diag(blocks, format="csr"), np.concatenate(rhs)
    x = q if cont.x is None else np.asarray(cont.x, float)
    pairs = np.arange(n - 1)
    k = sample_count(cont, x, pairs, spacing) if cont.between else 0
    rows = join_rows([between_pair_rows(system, q, pairs, limits, k), output_rate_rows(maps, x, pairs, cont.rates)])
    if rows is not None and rows.m:
        c_mat, c_rhs = rows.matrix(n, nv)
        a_ub, b_ub = sparse.vstack([a_ub, c_mat], format="csr"), np.r_[b_ub, c_rhs]
    scale = max(float(np.max(np.abs(bend))), 1e-300)
    cost = np.tile(np.r_[np.zeros(m), 1.0 / scale], n)
    res = scipy.optimize.linprog(cost, A_ub=a_ub, b_ub=b_ub, bounds=[(None, None)] * (n * nv), method="highs")
    if res.status != 0:
        return None, int(getattr(res, "nit", 0))
    return res.x.reshape(n, nv)[:, :m], int(getattr(res, "nit", 0))


def _certify(system: LinearAeroelasticSystem, q: np.ndarray, u: np.ndarray, limits: tuple[OutputLimit, ...],
             target: np.ndarray) -> np.ndarray:
    y = system.response(q, u)
    for lim in limits:
        v = np.abs(y[:, system.find_output(lim.output)])
        bad = np.flatnonzero(v > lim.bound * (1 + CHECK_TOL) + 1e-12)
        if bad.size:
            raise CertificationError(f"min-load at q = {q[bad[0]]:g} Pa violates the limit on {lim.output}")
    r = y[:, system.find_output("roll_moment")]
    if np.any(r < target - CHECK_TOL * np.maximum(np.abs(target), 1.0)):
        raise CertificationError("min-load misses the roll target")
    return y


def min_load_continuous(pointwise: SystemLPResult, system: LinearAeroelasticSystem, limits: tuple[OutputLimit, ...],
                        target: np.ndarray, cont: SystemContinuity) -> SystemLPResult:
    """The min-load schedule with continuity (module docstring), from the pointwise result ``pointwise``
    (its statuses)."""
    t0 = time.perf_counter()
    q = pointwise.q
    n = q.shape[0]
    idx = np.flatnonzero([s is Status.OPTIMAL for s in pointwise.status])
    status, active = list(pointwise.status), list(pointwise.active)
    spacing = default_spacing(cont, system, q)
    cur, iters, chk = cont, pointwise.iterations, None
    for attempt in range(2):
        status = list(pointwise.status)
        u, it = _segments(system, q, idx, limits, target, cur, spacing)
        iters += it
        for i in np.flatnonzero(~np.all(np.isfinite(u), axis=1)):
            if status[i] is Status.OPTIMAL:
                status[i] = Status.INFEASIBLE
                active[i] = (("rate_limit",) if cur.rates else ()) + (("between_points",) if cur.between else ()) \
                    + (("q_margin",) if cur.q_margin > 0 else ())
        ok = np.flatnonzero([s is Status.OPTIMAL for s in status])
        x = q if cur.x is None else np.asarray(cur.x, float)
        chk = system_dense_check(system, q, x, np.where(np.isin(np.arange(n), ok)[:, None], u, np.nan),
                                 pairs_of(ok), limits, cur.q_margin)
        if chk.max_violation <= VIOLATION_TOL or attempt == 1 or not (cur.between or cur.q_margin > 0):
            break
        cur = cur.refined(x[idx], pairs_of(idx), spacing)
    values = np.full_like(pointwise.values, np.nan)
    objective = np.full(n, np.nan)
    if ok.size:
        values[ok] = _certify(system, q[ok], u[ok], limits, target[ok])
        objective[ok] = np.abs(values[ok, system.find_output("root_bending")])
        for i in ok:
            y = values[i]
            act = [lim.output for lim in limits if abs(y[system.find_output(lim.output)]) >= lim.bound * (1 - 1e-6)]
            hit = y[system.find_output("roll_moment")] <= target[i] * (1 + 1e-6)
            active[i] = tuple(act + (["target"] if hit else []))
    return SystemLPResult(q=q, status=tuple(status), inputs=system.inputs, outputs=system.outputs,
                          limits=tuple(lim.output for lim in limits), commands=u, values=values, objective=objective,
                          prices=np.full_like(pointwise.prices, np.nan), active=tuple(active), solver_status="highs",
                          iterations=iters, solve_time=pointwise.solve_time + time.perf_counter() - t0,
                          between_max_violation=chk.max_violation if chk is not None else None,
                          between_check=chk.as_dict() if chk is not None else None,
                          pointwise_objective=None)


def _segments(system: LinearAeroelasticSystem, q: np.ndarray, idx: np.ndarray, limits: tuple[OutputLimit, ...],
              target: np.ndarray, cont: SystemContinuity, spacing: float) -> tuple[np.ndarray, int]:
    """The joint LP on each run of consecutive points of ``idx``: commands (n, m), NaN where not solved."""
    u = np.full((q.shape[0], len(system.inputs)), np.nan)
    iters = 0
    for seg in np.split(idx, np.flatnonzero(np.diff(idx) != 1) + 1) if idx.size else []:
        sub = dataclasses.replace(cont, x=None if cont.x is None else np.asarray(cont.x)[seg])
        us, it = _joint(system, q[seg], limits, target[seg], sub, spacing)
        iters += it
        if us is not None:
            u[seg] = us
    return u, iters

