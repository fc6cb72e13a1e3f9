"""Benchmark: the n-surface system LP (optimise/pointwise.py) against today's two-surface convex core.

1. A 200-point compliant max-lift schedule with every limit (the problem of bench_convex.py), two surfaces:
   (a) today's core: linear_maps -> limit rows -> stage-1 block LP -> tie-break -> certification
       (``convex._max_lift`` + ``certify``, as bench_convex.py times it);
   (b) the general path: system_from_problem -> output_maps -> rows -> recession test -> block LP ->
       tie-break -> certification by the system's own solve (``solve_system_lp``), system build included.
   Ratio (b)/(a) in the same run (issue 10: "no slower than today").
2. The same schedule with six compliant surfaces (three TE, three LE, hinge cross terms), limits on every
   deflection, command, hinge moment, LE incidence, alpha and C_L (target: under 50 ms).

Prints median wall times of repeated runs and the largest lift difference between (a) and (b).

Run: ``python benchmarks/bench_system.py [--points 200] [--repeat 20]``
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from gearing_opt.model.equilibrium import SectionModel
from gearing_opt.model.response import response_from_model
from gearing_opt.optimise.certify import certify
from gearing_opt.optimise.section.convex import _max_lift
from gearing_opt.optimise.pointwise import solve_system_lp
from gearing_opt.files.section import problem_from_dict
from gearing_opt.system import (OutputLimit, SectionParameters, Surface, limits_from_problem, pressures_from_problem,
                                section_system, system_from_problem)

PROBLEM = {
    "name": "bench-compliant-every-limit",
    "section": {"chord": 0.3810, "span": 0.5945, "k_alpha": 7.445, "k_h": 2844.0, "e_over_c": -0.08595},
    "aero": {"source": "paper-numerical", "hinge_source": "thin-airfoil"},
    "actuators": {"te_stiffness": 1.5, "le_stiffness": 3.0, "te_torque_limit": 0.654, "le_torque_limit": 0.654},
    "limits": {"te_deflection_deg": 10.0, "le_deflection_deg": 20.0, "te_command_deg": 25.0,
               "le_command_deg": 25.0, "alpha_deg": 8.0, "le_incidence_deg": 12.0, "cl_max": 1.0,
               "divergence_margin": 0.2, "torque": True},
    "schedule": {"lambda": [0.05, 1.4], "points": 200, "objective": "max-lift",
                 "between_points": False},  # pointwise: like with like against the general path (no coupling rows)
}


def today_core(problem: Any) -> np.ndarray:
    """Today's max-lift work (bench_convex.py's ``convex_core``); returns u (n, 2)."""
    lam = problem.lambdas()
    m = SectionModel.from_problem(problem)
    out = _max_lift(problem, m, lam, "clarabel")
    certify(problem, response_from_model(m, lam, out.u[:, 0], out.u[:, 1]))
    return out.u


def general_path(problem: Any) -> np.ndarray:
    """The system path from the problem: build, maps, LP, certification; returns u (n, 2)."""
    res = solve_system_lp(system_from_problem(problem), pressures_from_problem(problem), limits_from_problem(problem),
                          divergence_margin=problem.limits.divergence_margin)
    return res.commands


def six_surfaces() -> tuple[Any, list[OutputLimit]]:
    """A section of the paper's geometry with three TE and three LE compliant surfaces, every limit."""
    sec = SectionParameters(chord=0.3810, span=0.5945, k_alpha=7.445, e_over_c=-0.08595, cl_alpha=6.757, k_h=2844.0)
    rng = np.random.default_rng(0)
    names = ["te1", "te2", "te3", "le1", "le2", "le3"]
    surfs = []
    for name in names:
        te = name.startswith("te")
        surfs.append(Surface(name=name, edge="trailing" if te else "leading", chord_fraction=0.2 if te else 0.15,
                             cl=rng.uniform(0.8, 1.4) if te else rng.uniform(-0.08, -0.03),
                             cm=rng.uniform(-0.25, -0.15) if te else rng.uniform(-0.05, -0.02),
                             ch_alpha=rng.uniform(-0.6, -0.2), ch_self=rng.uniform(-0.9, -0.3) if te else 1.0,
                             ch_cross={o: rng.uniform(-0.1, 0.1) for o in names if o != name},
                             stiffness=rng.uniform(1.0, 4.0)))
    sys = section_system(sec, surfs)
    lims = [OutputLimit("alpha", math.radians(8.0)), OutputLimit("cl", 1.0)]
    for s in names:
        lims += [OutputLimit(s, math.radians(10.0 if s.startswith("te") else 20.0)),
                 OutputLimit(f"{s}_cmd", math.radians(25.0)), OutputLimit(f"{s}_hinge_moment", 0.654)]
        if s.startswith("le"):
            lims.append(OutputLimit(f"{s}_incidence", math.radians(12.0)))
    return sys, lims


def _time(fns: list[Callable[[], Any]], repeat: int) -> list[tuple[float, float, Any]]:
    """Median wall and CPU (process) time of each function, the runs interleaved (the machine is shared:
    load drifts; CPU time is the less load-dependent of the two)."""
    wall: list[list[float]] = [[] for _ in fns]
    cpu: list[list[float]] = [[] for _ in fns]
    outs: list[Any] = [None] * len(fns)
    for _ in range(repeat):
        for k, fn in enumerate(fns):
            t0, c0 = time.perf_counter(), time.process_time()
            outs[k] = fn()
            wall[k].append(time.perf_counter() - t0)
            cpu[k].append(time.process_time() - c0)
    return [(statistics.median(w), statistics.median(c), o) for w, c, o in zip(wall, cpu, outs)]


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--points", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=20)
    args = ap.parse_args()
    p = problem_from_dict({**PROBLEM, "schedule": {**PROBLEM["schedule"], "points": args.points}}, file="<bench>")
    today_core(p), general_path(p)  # warm-up
    (t_today, c_today, u_today), (t_gen, c_gen, u_gen) = _time([lambda: today_core(p), lambda: general_path(p)],
                                                                  args.repeat)
    sys2 = system_from_problem(p)
    q = pressures_from_problem(p)
    ok = np.all(np.isfinite(u_gen), axis=1)
    l_today = sys2.response(q[ok], u_today[ok])[:, sys2.find_output("lift")]
    l_gen = sys2.response(q[ok], u_gen[ok])[:, sys2.find_output("lift")]
    sys6, lims6 = six_surfaces()
    q6 = np.linspace(q[0], 0.8 * min(sys6.divergence_pressure(), q[-1] / 0.8), args.points)
    solve_system_lp(sys6, q6, lims6)  # warm-up
    (t6, c6, r6), (t6_build, _, _) = _time([lambda: solve_system_lp(sys6, q6, lims6), six_surfaces], args.repeat)
    print(f"{args.points}-point compliant max-lift schedule; median of {args.repeat} interleaved runs, wall / CPU")
    print(f"  2 surfaces, today's convex core (maps, rows, 2 stages, certify)  {t_today * 1e3:7.2f} / {c_today * 1e3:7.2f} ms")
    print(f"  2 surfaces, system path (build, maps, recession, LP, certify)     {t_gen * 1e3:7.2f} / {c_gen * 1e3:7.2f} ms")
    print(f"  ratio system / today: wall {t_gen / t_today:5.2f}, CPU {c_gen / c_today:5.2f}   (issue 10: <= 1)")
    print(f"  max |lift| rel. difference: {np.max(np.abs(l_gen - l_today) / np.abs(l_today).max()):.2e}")
    statuses = {s: r6.status_values().count(s) for s in set(r6.status_values())}
    print(f"  6 surfaces ({len(lims6)} limits, {2 * len(lims6)} rows per point), solve_system_lp "
          f"{t6 * 1e3:7.2f} / {c6 * 1e3:7.2f} ms   (target < 50 ms; statuses {statuses})")
    print(f"  6 surfaces, building the system                                   {t6_build * 1e3:7.2f} ms")

if __name__ == "__main__":
    main()
