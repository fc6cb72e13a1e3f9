"""Benchmark: a 200-point compliant max-lift schedule with every limit, three ways, in one run.

1. the convex path: linear maps -> limit rows -> one sparse block-diagonal LP -> Clarabel (stage 1),
   the tie-break LP on the degenerate points (stage 2), and certification by the model layer;
   also the same through cvxpy, and the whole ``solve_convex`` (tables, baselines, summary);
2. (a) a per-point loop of ``scipy.optimize.linprog(method="highs")`` on the same rows (given
   prebuilt, which favours it);
3. (b) vectorised vertex enumeration of the per-point two-variable LP (every pair of rows
   intersected, the feasible vertex of largest lift kept), numpy only, on the same rows.

Targets (issue 4): convex >= 10x faster than (a), within 5x of (b). Prints median wall times of
repeated runs and the ratios; also the largest relative lift difference between the methods.

4. (issue 9) the same schedule made continuous: deflection rate rows (100 deg per unit lambda) and the
   limits at 8 interior samples of every interval, ONE coupled LP (both stages, certification), timed
   side by side with the pointwise solve of 1 (``between_points = false``, no rate). Targets: under 5x
   of it and under 50 ms. Also its dense check (>= 20 points per interval).

Run: ``python benchmarks/bench_convex.py [--points 200] [--repeat 20]``
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from scipy.optimize import linprog

from gearing_opt.model.equilibrium import SectionModel
from gearing_opt.model.response import linear_maps, response_from_model
from gearing_opt.optimise.certify import certify
from gearing_opt.optimise.pair_rows import Continuity, dense_check
from gearing_opt.optimise.section.convex import _max_lift, solve_convex
from gearing_opt.optimise.formulate import limit_block
from gearing_opt.optimise.limits import limit_rows
from gearing_opt.files.section import problem_from_dict

PROBLEM = {
    "name": "bench-compliant-every-limit",
    "section": {"chord": 0.3810, "span": 0.5945, "k_alpha": 7.445, "k_h": 2844.0, "e_over_c": -0.08595},
    "aero": {"source": "paper-numerical", "hinge_source": "thin-airfoil"},
    "actuators": {"te_stiffness": 1.5, "le_stiffness": 3.0, "te_torque_limit": 0.654, "le_torque_limit": 0.654},
    "limits": {"te_deflection_deg": 10.0, "le_deflection_deg": 20.0, "te_command_deg": 25.0,
               "le_command_deg": 25.0, "alpha_deg": 8.0, "le_incidence_deg": 12.0, "cl_max": 1.0,
               "divergence_margin": 0.2, "torque": True},
    "schedule": {"lambda": [0.05, 1.4], "points": 200, "objective": "max-lift", "between_points": False},
}


def convex_core(problem, backend: str = "clarabel", cont=None) -> np.ndarray:
    """The optimiser's work for max-lift: maps, rows, both LP stages, certification; returns u (n, 2).
    ``cont``: the schedule's coupling (:class:`~gearing_opt.optimise.pair_rows.Continuity`; default the
    problem's)."""
    lam = problem.lambdas()
    m = SectionModel.from_problem(problem)
    out = _max_lift(problem, m, lam, backend, np.arange(lam.size), cont)
    certify(problem, response_from_model(m, lam, out.u[:, 0], out.u[:, 1]))
    return out.u


def highs_loop(G: np.ndarray, lift: np.ndarray) -> np.ndarray:
    """(a) one HiGHS LP per point on the prebuilt normalised rows G u <= 1."""
    n = G.shape[0]
    u = np.empty((n, 2))
    ones = np.ones(G.shape[1])
    for k in range(n):
        r = linprog(-lift[k], A_ub=G[k], b_ub=ones, bounds=[(None, None)] * 2, method="highs")
        u[k] = r.x
    return u


def vertex_enumeration(G: np.ndarray, lift: np.ndarray) -> np.ndarray:
    """(b) every pair of rows intersected; the feasible vertex of largest lift, all points at once."""
    n, m, _ = G.shape
    i, j = np.triu_indices(m, 1)
    a, b = G[:, i, :], G[:, j, :]
    det = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    ok = np.abs(det) > 1e-12
    safe = np.where(ok, det, 1.0)
    v = np.stack([(b[..., 1] - a[..., 1]) / safe, (a[..., 0] - b[..., 0]) / safe], axis=-1)
    feas = ok & np.all(np.einsum("nmk,npk->npm", G, v) <= 1.0 + 1e-9, axis=-1)
    obj = np.where(feas, np.einsum("nk,npk->np", lift, v), -np.inf)
    return v[np.arange(n), np.argmax(obj, axis=1)]


def _time(fn, repeat: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=20)
    args = ap.parse_args()
    data = {**PROBLEM, "schedule": {**PROBLEM["schedule"], "points": args.points}}
    p = problem_from_dict(data, file="<bench>")
    lam = p.lambdas()
    m = SectionModel.from_problem(p)
    maps = linear_maps(m, lam)
    lb = limit_block(limit_rows(p, maps), lam.shape[0])
    G, lift = lb.G, maps.lift
    convex_core(p)  # warm-up (imports, first-call overheads)
    t_core, u_core = _time(lambda: convex_core(p), args.repeat)
    t_cvx, _ = _time(lambda: convex_core(p, "cvxpy"), max(3, args.repeat // 4))
    t_full, _ = _time(lambda: solve_convex(p), max(3, args.repeat // 4))
    t_highs, u_highs = _time(lambda: highs_loop(G, lift), max(3, args.repeat // 4))
    t_vert, u_vert = _time(lambda: vertex_enumeration(G, lift), args.repeat)
    lc, lh, lv = (np.einsum("nk,nk->n", lift, u) for u in (u_core, u_highs, u_vert))
    rate = float(np.radians(100.0))
    cont = Continuity(rate_te=rate, rate_le=rate, between=True, samples=8, q_margin=0.0)
    convex_core(p, cont=cont)  # warm-up
    # side by side: alternate the pointwise and the continuous solve so that both see the same machine load
    tp, tc = [], []
    u_cont = u_core
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        convex_core(p)
        tp.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        u_cont = convex_core(p, cont=cont)
        tc.append(time.perf_counter() - t0)
    t_pw, t_ct = statistics.median(tp), statistics.median(tc)
    chk = dense_check(p, m, lam, u_cont, np.arange(lam.size - 1))
    lcont = np.einsum("nk,nk->n", lift, u_cont)
    print(f"{args.points}-point compliant max-lift schedule, {len(set(lb.names))} limits "
          f"({G.shape[1]} rows per point); median wall time")
    print(f"  convex (Clarabel API, both stages + certification) {t_core * 1e3:9.2f} ms")
    print(f"  convex through cvxpy (same LPs)                    {t_cvx * 1e3:9.2f} ms")
    print(f"  solve_convex, whole Result (tables, baselines)     {t_full * 1e3:9.2f} ms")
    print(f"  (a) per-point scipy HiGHS loop                     {t_highs * 1e3:9.2f} ms")
    print(f"  (b) vectorised vertex enumeration                  {t_vert * 1e3:9.2f} ms")
    print(f"  speed-up over (a): {t_highs / t_core:6.1f}x   (target >= 10x)")
    print(f"  ratio to (b):      {t_core / t_vert:6.2f}x   (target <= 5x)")
    print(f"  max |lift| rel. difference: convex vs HiGHS {np.max(np.abs(lc - lh) / np.abs(lh)):.2e}, "
          f"convex vs vertex {np.max(np.abs(lc - lv) / np.abs(lv)):.2e}")
    print("continuous schedule (rate 100 deg/unit lambda on both surfaces, 8 interior samples per interval,"
          " one coupled LP):")
    print(f"  pointwise solve (as above, measured alongside)      {t_pw * 1e3:9.2f} ms")
    print(f"  continuous solve                                   {t_ct * 1e3:9.2f} ms")
    print(f"  ratio continuous / pointwise: {t_ct / t_pw:6.2f}x   (target < 5x, and < 50 ms)")
    print(f"  lift given up to continuity: {np.sum(lc - lcont):.4g} N in total "
          f"({np.sum(lc - lcont) / np.sum(lc) * 100:.3g} %); dense check ({chk.points} points) max violation "
          f"{chk.max_violation:.2e} (limit {chk.limit or '-'})")


if __name__ == "__main__":
    main()
