"""Time per lambda point of the nonlinear path (issue 5 target: under 20 ms per point).

Runs the paper's wing (problems/paper-ec-m0.08595.toml, max-lift) with each lift model and prints
two times per point: the per-point solves (both IPOPT stages, the independent check of every start,
the backward continuation sweep; ``summary["solver_detail"]["ms_per_point"]``), and the whole
``solve_nonlinear`` call (NLP build, convex warm start of the linearised problem, joint NLP, result
assembly with its baselines) divided by the number of points.

    python benchmarks/bench_nonlinear.py [--points N] [--repeat R]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import gearing_opt as go  # noqa: E402
from gearing_opt.optimise.section.nonlinear import solve_nonlinear  # noqa: E402


def variants(points: int):
    base = go.load_problem(ROOT / "problems" / "paper-ec-m0.08595.toml")
    sch = dataclasses.replace(base.schedule, solver="nonlinear", points=points)
    table = ROOT / "data" / "naca0012-le15-te20-re3e5.csv"
    for label, aero, ms in (
        ("linear", dict(lift_model="linear"), 0),
        ("saturating (cl_sat 1.0)", dict(lift_model="saturating", cl_saturation=1.0), 0),
        ("table, 1 start", dict(lift_model="table", table=table), 0),
        ("table, default (continuation both ways)", dict(lift_model="table", table=table), None),
        ("table, 1 + 8 starts", dict(lift_model="table", table=table), 8),
    ):
        yield label, dataclasses.replace(base, aero=dataclasses.replace(base.aero, **aero), schedule=sch), ms
    rl = dataclasses.replace(sch, rate_limit=3.0)
    yield "linear + rate_limit 3 (joint NLP)", dataclasses.replace(base, schedule=rl), 0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=26)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(f"{'variant':40s} {'ms/point (solves)':>18s} {'ms/point (total)':>17s} {'IPOPT iters':>12s}")
    for label, problem, ms in variants(args.points):
        solve_nonlinear(problem, multistart=ms)  # warm-up: table load, JIT-free but first-call costs
        best_pt, best_tot = float("inf"), float("inf")
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            res = solve_nonlinear(problem, multistart=ms)
            tot = time.perf_counter() - t0
            det = res.summary["solver_detail"]
            best_pt = min(best_pt, det["ms_per_point"])
            best_tot = min(best_tot, 1e3 * tot / args.points)
        print(f"{label:40s} {best_pt:18.2f} {best_tot:17.2f} {det['iterations']:12d}")


if __name__ == "__main__":
    main()
