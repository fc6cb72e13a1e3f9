"""Benchmark (issue 21): ``go.solve`` against the LP a user would write with HiGHS, measured side by side.

Every ratio is of medians of interleaved runs in one process (each repeat runs every method once, in turn),
so a busy machine slows all of them alike. For each paper problem (``problems/paper-ec-*.toml``):

(a) a 200-point pointwise schedule (``between_points = false``, no rate): ``go.solve`` (baselines, certification
    and tables included) against a per-point highspy loop (one ``highspy.Highs`` reused, the rows of each point
    built with numpy from :func:`gearing_opt.system.shorthand.system_from_problem` ``.output_maps(q)`` and
    :func:`~gearing_opt.system.shorthand.limits_from_problem`) and against ``scipy.optimize.linprog(method="highs")``
    per point on the same rows;
(b) 200 points with ``between_points = true`` and ``deflection_rate_deg = 100``: ``go.solve`` against ONE joint
    sparse HiGHS LP of the same rows, written here: the grid-point limits, the limits at the interior samples of
    every interval (the commands interpolated linearly in lambda, the command limits left out: they hold by
    convexity) and the rate rows on each surface's actual deflection;
(c) the profile of ``go.solve`` (a): the share of baselines, certification, optimisation and tables.

Both user LPs solve the points ``go.solve`` solves (the others are excluded by the divergence or flutter margin,
which a user would not solve either). :func:`self_check` compares the highspy loop's optimum with ``go.solve``'s
lift at every solved point (``tests/test_highs_crosscheck.py`` runs it). The cold command line is timed by
``benchmarks/bench_cli.py``.

Run: ``python benchmarks/bench_highs.py [--points 200] [--repeat 7]``
"""

from __future__ import annotations

import argparse
import cProfile
import math
import pstats
import statistics
import sys
import time
from pathlib import Path
from typing import Any, Callable

import highspy
import numpy as np
from scipy.optimize import linprog

import gearing_opt as go
from gearing_opt.system.shorthand import limits_from_problem, pressures_from_problem, system_from_problem

ROOT = Path(__file__).resolve().parents[1]
PAPER = sorted((ROOT / "problems").glob("paper-ec-*.toml"))
RATE_DEG = 100.0
#: interior samples per interval, as the convex path chooses them: a spacing of at most 0.006 in lambda,
#: at most 8 (docs/schedule.md)
SAMPLE_SPACING, MAX_SAMPLES = 0.006, 8
#: the output whose limits hold between points by convexity (constant rows: commands)
CONSTANT_OUTPUTS = ("te_cmd", "le_cmd")


def pointwise_problem(path: Path, points: int = 200) -> Any:
    """The paper problem with ``points`` grid points, no rows between points, no rate, no q margin."""
    return go.replace_problem(go.load_problem(path), schedule={"points": points, "between_points": False,
                                                              "deflection_rate_deg": None},
                              limits={"q_margin": 0.0})


def rate_problem(path: Path, points: int = 200) -> Any:
    """The paper problem with ``points`` grid points, rows between points and a 100 deg per unit lambda rate
    (no q margin)."""
    return go.replace_problem(go.load_problem(path), schedule={"points": points, "between_points": True,
                                                              "deflection_rate_deg": RATE_DEG},
                              limits={"q_margin": 0.0})


def solved_points(problem: Any) -> np.ndarray:
    """Indices of the grid points ``go.solve`` solves (not excluded by a margin); an input of the user LPs."""
    status = go.solve(problem).schedule["status"].astype(str).to_numpy()
    return np.flatnonzero(~np.char.startswith(status.astype(str), "excluded"))


# ---- (a) one LP per point --------------------------------------------------------------------------------

def point_rows(problem: Any, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A (n, p, 2), bound (p,), lift (n, 2)): ``|A[k] u| <= bound`` and the lift map at each solved point."""
    system = system_from_problem(problem)
    limits = limits_from_problem(problem)
    maps = system.output_maps(pressures_from_problem(problem)[idx])
    rows = np.stack([maps[lim.output] for lim in limits], axis=1)
    bound = np.array([lim.bound for lim in limits])
    return rows, bound, maps["lift"]


def highs_loop(problem: Any, idx: np.ndarray) -> np.ndarray:
    """The largest lift [N] at each solved point: one ``Highs`` object, one small LP per point."""
    rows, bound, lift = point_rows(problem, idx)
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    p = bound.size
    inf = highspy.kHighsInf
    start = np.arange(0, 2 * p + 1, 2, dtype=np.int32)  # row-wise: every row has both commands
    index = np.tile(np.array([0, 1], dtype=np.int32), p)
    lo, up = np.full(2, -inf), np.full(2, inf)
    continuous = np.zeros(2, dtype=np.int32)
    out = np.empty(idx.size)
    for k in range(idx.size):
        h.passModel(2, p, 2 * p, 2, int(highspy.ObjSense.kMaximize), 0.0, lift[k], lo, up, -bound, bound,
                    start, index, rows[k].ravel(), continuous)
        h.run()
        if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
            raise RuntimeError(f"point {k}: HiGHS {h.modelStatusToString(h.getModelStatus())}")
        out[k] = h.getInfo().objective_function_value
    return out


def linprog_loop(problem: Any, idx: np.ndarray) -> np.ndarray:
    """The same LPs through ``scipy.optimize.linprog(method="highs")``, one call per point."""
    rows, bound, lift = point_rows(problem, idx)
    a = np.concatenate([rows, -rows], axis=1)
    b = np.concatenate([bound, bound])
    out = np.empty(idx.size)
    for k in range(idx.size):
        res = linprog(-lift[k], A_ub=a[k], b_ub=b, bounds=[(None, None)] * 2, method="highs")
        out[k] = -res.fun
    return out


# ---- (b) one joint LP with rows between points and a rate -------------------------------------------------

def joint_rows(problem: Any, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The rows of the continuous schedule on the solved points, ``|row @ u| <= bound`` on the commands
    ``u = (te_0, le_0, te_1, ...)``, row-wise CSR: (start, index, value, bound, lift map (n, 2)). The limits at
    the points and at the interior samples of each interval, and the deflection rate rows."""
    system = system_from_problem(problem)
    limits = limits_from_problem(problem)
    lam = problem.lambdas()[idx]
    q_all = pressures_from_problem(problem)[idx]
    n = idx.size
    pairs = np.flatnonzero(np.diff(idx) == 1)  # intervals between neighbours that are both solved
    dl = float(np.max(lam[pairs + 1] - lam[pairs])) if pairs.size else 0.0
    ns = int(min(MAX_SAMPLES, max(0, math.ceil(dl / SAMPLE_SPACING) - 1))) if pairs.size else 0
    bound = np.array([lim.bound for lim in limits])
    maps = system.output_maps(q_all)
    grid = np.stack([maps[lim.output] for lim in limits], axis=1)  # (n, p, 2)
    p = bound.size
    c_vals: list[np.ndarray] = []  # blocks of rows: values on (u_k, u_k+1) (r, 4), left point k (r,), bound (r,)
    c_left: list[np.ndarray] = []
    c_bnd: list[np.ndarray] = []
    # grid-point rows: values on (u_k, 0)
    c_vals.append(np.concatenate([grid.reshape(n * p, 2), np.zeros((n * p, 2))], axis=1))
    c_left.append(np.repeat(np.arange(n), p))
    c_bnd.append(np.tile(bound, n))
    varying = [j for j, lim in enumerate(limits) if lim.output not in CONSTANT_OUTPUTS]
    if ns and pairs.size:
        t = np.arange(1, ns + 1) / (ns + 1)
        k = np.repeat(pairs, ns)
        tt = np.tile(t, pairs.size)
        q_s = (1 - tt) * q_all[k] + tt * q_all[k + 1]  # q is proportional to lambda
        ms = system.output_maps(q_s)
        g = np.stack([ms[limits[j].output] for j in varying], axis=1)  # (s, v, 2)
        w = tt[:, None, None]
        vals = np.concatenate([(1 - w) * g, w * g], axis=2)  # on (u_k, u_k+1)
        c_vals.append(vals.reshape(-1, 4))
        c_left.append(np.repeat(k, len(varying)))
        c_bnd.append(np.tile(bound[varying], k.size))
    if pairs.size:
        rate = math.radians(RATE_DEG) * (lam[pairs + 1] - lam[pairs])
        for surf in ("te", "le"):
            a, b = maps[surf][pairs], maps[surf][pairs + 1]
            c_vals.append(np.concatenate([-a, b], axis=1))
            c_left.append(pairs)
            c_bnd.append(rate)
    vals = np.concatenate(c_vals)
    left = np.concatenate(c_left)
    bnd = np.concatenate(c_bnd)
    cols = np.stack([2 * left, 2 * left + 1, 2 * left + 2, 2 * left + 3], axis=1)
    keep = vals != 0.0
    counts = keep.sum(axis=1)
    start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int32)
    index = cols[keep].astype(np.int32)
    return start, index, vals[keep], bnd, maps["lift"]


def joint_highs(problem: Any, idx: np.ndarray) -> np.ndarray:
    """The largest total lift of a continuous schedule on the solved points: ONE sparse LP of
    :func:`joint_rows`; returns the lift [N] at each point."""
    start, index, value, bnd, lift = joint_rows(problem, idx)
    n, m = lift.shape[0], bnd.size
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    inf = highspy.kHighsInf
    cost = lift.ravel()
    h.passModel(2 * n, m, int(value.size), 2, int(highspy.ObjSense.kMaximize), 0.0, cost, np.full(2 * n, -inf),
                np.full(2 * n, inf), -bnd, bnd, start, index, value, np.zeros(2 * n, dtype=np.int32))
    h.run()
    if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
        raise RuntimeError(f"joint LP: HiGHS {h.modelStatusToString(h.getModelStatus())}")
    u = np.asarray(h.getSolution().col_value).reshape(n, 2)
    return np.einsum("ni,ni->n", lift, u)


def joint_check(problem: Any, idx: np.ndarray) -> tuple[float, float, float]:
    """``go.solve``'s continuous schedule against :func:`joint_rows`: (its largest violation of a row relative
    to the row's bound, its total lift [N], the joint LP's optimum [N]). The schedule is feasible for the
    rows, so the optimum is at least its lift (the continuity guard gives some up)."""
    from scipy import sparse

    sched = go.solve(problem).schedule
    start, index, value, bnd, lift = joint_rows(problem, idx)
    u = np.radians(sched[["beta_cmd_deg", "gamma_cmd_deg"]].to_numpy(float)[idx]).ravel()
    a = sparse.csr_matrix((value, index, start), shape=(bnd.size, u.size))
    viol = float(np.max((np.abs(a @ u) - bnd) / bnd))
    return viol, float(np.sum(sched["lift_N"].to_numpy(float)[idx])), float(np.sum(joint_highs(problem, idx)))


# ---- timing ---------------------------------------------------------------------------------------------

def interleaved(methods: dict[str, Callable[[], Any]], repeat: int) -> dict[str, float]:
    """Median wall time [s] of each method; each repeat runs every method once, in turn (after one warm-up)."""
    times: dict[str, list[float]] = {k: [] for k in methods}
    for fn in methods.values():
        fn()
    for _ in range(repeat):
        for name, fn in methods.items():
            t = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t)
    return {k: statistics.median(v) for k, v in times.items()}


#: profile categories of go.solve: (module path ending, function name), none called by another of its list (a
#: cumulative time counts once); names of older trees (certify, dense_check) kept so a before/after compares
PROFILE_PARTS: dict[str, tuple[tuple[str, str], ...]] = {
    "baselines": (("optimise/section/baselines.py", "baseline_frame"),),
    "certification": (("optimise/certify.py", "certify_outputs"), ("optimise/continuity.py",
                                                                  "system_dense_check"),
                      ("optimise/certify.py", "certify"), ("optimise/pair_rows.py", "dense_check")),
    "tables": (("gearing_opt/shell/api.py", "from_solved"), ("optimise/assemble.py", "schedule_frame")),
}


def profile_solve(problem: Any, repeat: int = 5) -> dict[str, float]:
    """Shares of ``go.solve``'s time (a deterministic profile, ``repeat`` solves): baselines, certification
    (the limits re-evaluated at the points and the dense check between them), tables (the user's DataFrames and
    the schedule frame) and the rest, the optimisation. Functions that no longer exist under these names count
    as 0 (their time then shows as optimisation)."""
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(repeat):
        go.solve(problem)
    prof.disable()
    stats = pstats.Stats(prof).stats  # type: ignore[attr-defined]
    total = sum(v[3] for (f, _, fn), v in stats.items() if f.endswith("gearing_opt/shell/api.py") and fn == "solve")
    out: dict[str, float] = {}
    for part, keys in PROFILE_PARTS.items():
        out[part] = sum(v[3] for (f, _, fn), v in stats.items() if any(f.endswith(m) and fn == n for m, n in keys))
    out["optimisation"] = total - sum(out.values())
    return {k: v / total for k, v in out.items()} if total > 0 else out


def self_check(problem: Any, idx: np.ndarray | None = None) -> float:
    """The largest difference between the highspy loop's optimum and ``go.solve``'s lift at the solved points,
    relative to the largest |lift| [-]."""
    sched = go.solve(problem).schedule
    idx = solved_points(problem) if idx is None else idx
    mine = highs_loop(problem, idx)
    theirs = sched["lift_N"].to_numpy(float)[idx]
    return float(np.max(np.abs(mine - theirs)) / max(1.0, float(np.max(np.abs(theirs)))))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args(argv)
    print(f"{args.points} points, medians of {args.repeat} interleaved runs [ms]; ratio = go.solve / user LP")
    print(f"{'(a) pointwise':34s} {'go.solve':>9s} {'highspy':>9s} {'linprog':>9s} {'/highspy':>9s} "
          f"{'/linprog':>9s} {'check':>9s}")
    for path in PAPER:
        p = pointwise_problem(path, args.points)
        idx = solved_points(p)
        t = interleaved({"solve": lambda: go.solve(p), "highs": lambda: highs_loop(p, idx),
                         "linprog": lambda: linprog_loop(p, idx)}, args.repeat)
        print(f"{path.stem:34s} {1e3 * t['solve']:9.1f} {1e3 * t['highs']:9.1f} {1e3 * t['linprog']:9.1f} "
              f"{t['solve'] / t['highs']:9.2f} {t['solve'] / t['linprog']:9.2f} {self_check(p, idx):9.1e}")
    print(f"{'(b) between points, rate 100':34s} {'go.solve':>9s} {'joint':>9s} {'/joint':>9s} "
          f"{'lift sum':>9s} {'joint':>9s} {'violation':>9s}")
    for path in PAPER:
        p = rate_problem(path, args.points)
        idx = solved_points(p)
        t = interleaved({"solve": lambda: go.solve(p), "joint": lambda: joint_highs(p, idx)}, args.repeat)
        viol, mine, best = joint_check(p, idx)
        print(f"{path.stem:34s} {1e3 * t['solve']:9.1f} {1e3 * t['joint']:9.1f} {t['solve'] / t['joint']:9.2f} "
              f"{mine:9.2f} {best:9.2f} {viol:9.1e}")
    print("(c) profile of go.solve (a), share of its time")
    for path in PAPER:
        shares = profile_solve(pointwise_problem(path, args.points))
        print(f"{path.stem:34s} " + "  ".join(f"{k} {100 * v:4.0f} %" for k, v in shares.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
