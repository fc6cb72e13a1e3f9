"""min-load wing schedules: one HiGHS LP per point, or with continuity one over every point (issue 12).

The pointwise min-load schedule (:func:`min_load_schedule`) solves ``min |root_bending|`` subject to
``roll_moment >= target`` and every limit, one LP per point, in variables (u, t): min t,
``-t <= M_bend u <= t``, ``-M_roll u <= -target``, ``|M_k u| <= b_k``; points with q (1 + q_margin) beyond the
divergence margin are excluded. With a
:class:`~gearing_opt.optimise.continuity.SystemContinuity` the points that are optimal on their own are
solved together: variables ``(u_i, t_i)`` per point, objective ``sum t_i`` (the total |root bending|, one
scale), per point ``-t_i <= M_bend u_i <= t_i``, ``M_roll u_i >= target_i`` and the limit rows (at the point
and at q (1 + s q_margin)); across neighbours the between-point and rate rows of
:mod:`~gearing_opt.optimise.continuity` (all rows given to HiGHS at once). Points not optimal alone keep
their pointwise status and split the schedule into segments. Certified like every schedule (the system's own
solve, limits to 1e-7 relative), then densely checked; the samples are made four times denser once when the
check exceeds :data:`~gearing_opt.optimise.pair_rows.VIOLATION_TOL`.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import scipy.optimize
from scipy import sparse

from ...system.limits import OutputLimit
from ...system.linear import LinearAeroelasticSystem, OutputMaps
from ..certify import CertificationError
from ..pair_rows import VIOLATION_TOL, join_rows, pairs_of
from ..continuity import (SystemContinuity, between_pair_rows, default_spacing, margin_point_rows,
                          output_rate_rows, sample_count, system_dense_check)
from ..limits import CHECK_TOL
from ..margin import included_points
from ..pointwise import Status, SystemLPResult

__all__ = ["min_load_schedule", "min_load_continuous"]


def min_load_schedule(system: LinearAeroelasticSystem, q: np.ndarray, limits: tuple[OutputLimit, ...],
                      target: np.ndarray, margin: float, q_margin: float = 0.0) -> SystemLPResult:
    """The pointwise min-load schedule (module docstring), certified by the system's own solve."""
    t0 = time.perf_counter()
    idx = np.flatnonzero(included_points(q, system.divergence_pressure(), margin, q_margin))
    m, nq = len(system.inputs), q.shape[0]
    commands, values = np.full((nq, m), np.nan), np.full((nq, len(system.outputs)), np.nan)
    objective, prices = np.full(nq, np.nan), np.full((nq, len(limits)), np.nan)
    status = [Status.EXCLUDED_DIVERGENCE] * nq
    active: list[tuple[str, ...]] = [()] * nq
    maps = system.output_maps(q[idx])
    g = _limit_rows(maps, limits)
    g = np.stack([g, -g], axis=2).reshape(idx.size, 2 * len(limits), m)  # +row, -row of each limit in turn
    iters = 0
    for k, i in enumerate(idx):
        bend, roll = maps["root_bending"][k], maps["roll_moment"][k]
        a = np.vstack([np.r_[bend, -1.0], np.r_[-bend, -1.0], np.r_[-roll, 0.0], np.c_[g[k], np.zeros(g.shape[1])]])
        res = scipy.optimize.linprog(np.r_[np.zeros(m), 1.0], A_ub=a, b_ub=np.r_[0.0, 0.0, -target[i],
                                                                                   np.ones(g.shape[1])],
                                     bounds=[(None, None)] * (m + 1), method="highs")
        iters += int(getattr(res, "nit", 0))
        if res.status != 0:
            status[i] = Status.TARGET_UNREACHABLE if res.status == 2 else Status.UNBOUNDED
            continue
        commands[i], status[i] = res.x[:m], Status.OPTIMAL
        marg = np.asarray(res.ineqlin.marginals)[3:]
        prices[i] = -(marg[0::2] + marg[1::2]) if limits else prices[i]
    ok = np.flatnonzero([s is Status.OPTIMAL for s in status])
    _certified(system, q, ok, commands, limits, target, values, objective, active)
    return SystemLPResult(q=q, status=tuple(status), inputs=system.inputs, outputs=system.outputs,
                          limits=tuple(lim.output for lim in limits), commands=commands, values=values,
                          objective=objective, prices=prices, active=tuple(active), solver_status="highs",
                          iterations=iters, solve_time=time.perf_counter() - t0)


def _limit_rows(maps: OutputMaps, limits: tuple[OutputLimit, ...]) -> np.ndarray:
    """Each limit's map over its bound at each q of ``maps``, (nq, len(limits), m)."""
    nq, m = maps.q.shape[0], len(maps.inputs)
    return np.stack([maps[lim.output] / lim.bound for lim in limits], axis=1) if limits else np.zeros((nq, 0, m))


def _certified(system: LinearAeroelasticSystem, q: np.ndarray, ok: np.ndarray, u: np.ndarray,
               limits: tuple[OutputLimit, ...], target: np.ndarray, values: np.ndarray, objective: np.ndarray,
               active: list[tuple[str, ...]]) -> None:
    """At the optimal points ``ok``: the certified outputs, |root bending| and the active limits, in place."""
    if not ok.size:
        return
    values[ok] = _certify(system, q[ok], u[ok], limits, target[ok])
    objective[ok] = np.abs(values[ok, system.find_output("root_bending")])
    for i in ok:
        active[i] = _active(system, limits, values[i], target[i])


def _active(system: LinearAeroelasticSystem, limits: tuple[OutputLimit, ...], y: np.ndarray,
            target: float) -> tuple[str, ...]:
    """The limits at their bound (1e-6 relative) at outputs ``y`` (p,), and ``target`` where the roll is on it."""
    act = [lim.output for lim in limits if abs(y[system.find_output(lim.output)]) >= lim.bound * (1 - 1e-6)]
    return tuple(act + (["target"] if y[system.find_output("roll_moment")] <= target * (1 + 1e-6) else []))


def _joint(system: LinearAeroelasticSystem, q: np.ndarray, limits: tuple[OutputLimit, ...], target: np.ndarray,
           cont: SystemContinuity, spacing: float) -> tuple[np.ndarray | None, int]:
    """The commands (n, m) of the joint LP at the points ``q`` (one segment or several), None if infeasible."""
    n, m = q.shape[0], len(system.inputs)
    nv = m + 1
    maps = system.output_maps(q)
    bend, roll = maps["root_bending"], maps["roll_moment"]
    g = np.concatenate([_limit_rows(maps, limits), margin_point_rows(system, q, limits, cont.q_margin,
                                                                    cont.q_samples)[0]], axis=1) \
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
    """The outputs (len(q), p) at the commands ``u`` by the system's own solve; raises where a limit or the roll
    target (1e-7 relative) fails."""
    y = system.response(q, u)
    for lim in limits:
        v = np.abs(y[:, system.find_output(lim.output)])
        bad = np.flatnonzero(v > lim.bound * (1 + CHECK_TOL) + 1e-12)
        if bad.size:
            raise CertificationError(f"min-load at q = {q[bad[0]]:g} Pa violates the limit on {lim.output}")
    bad = np.flatnonzero(y[:, system.find_output("roll_moment")] < target - CHECK_TOL * np.maximum(np.abs(target), 1.0))
    if bad.size:
        raise CertificationError(f"min-load at q = {q[bad[0]]:g} Pa misses the roll target")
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
    _certified(system, q, ok, u, limits, target, values, objective, active)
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

