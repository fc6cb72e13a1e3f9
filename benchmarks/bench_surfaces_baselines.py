"""Benchmark: the fixed-gearing baselines of a ``[[surface]]`` problem (``optimise/fixed_gearing.py``).

The six-surface problem (six compliant surfaces, every limit), 200 points, max-lift, in one run
(interleaved, median): (a) ``solve_surfaces(..., baselines=False)`` (the schedule alone); (b) ``solve_surfaces``
with its 7 default baselines (each surface alone, the moment-cancelling gearing); (c) the 7 baselines alone with
``q_margin = 0.1`` (8 samples per point) and between-point rows (the te/le interior sample count), through
``baseline_grid`` + ``fixed_gearing_baseline``. Reported: (b) - (a), (c), and the between-point LPs solved.

Run: ``python benchmarks/bench_surfaces_baselines.py [--points 200] [--repeat 20]``
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Any, Callable

import numpy as np

from gearing_opt.optimise.pair_rows import interior_samples, pairs_of
from gearing_opt.optimise.margin import included_points
from gearing_opt.optimise.surfaces.baselines import surfaces_baseline_gearings
from gearing_opt.optimise.surfaces.schedule import solve_surfaces, surfaces_system
from gearing_opt.optimise.fixed_gearing import baseline_grid, fixed_gearing_baseline
from gearing_opt.files.surfaces import surfaces_problem_from_dict


def six_surfaces(points: int) -> dict[str, Any]:
    """Six compliant surfaces on the paper's section, every limit (the problem of the removed bench_surfaces.py, kept here so this
    benchmark runs on its own)."""
    rng = np.random.default_rng(0)
    names = ["te1", "te2", "te3", "le1", "le2", "le3"]
    surf = []
    for name in names:
        te = name.startswith("te")
        surf.append({"name": name, "edge": "trailing" if te else "leading", "chord_fraction": 0.2 if te else 0.15,
                     "cl": rng.uniform(0.8, 1.4) if te else rng.uniform(-0.08, -0.03),
                     "cm": rng.uniform(-0.25, -0.15) if te else rng.uniform(-0.05, -0.02),
                     "ch_alpha": rng.uniform(-0.6, -0.2), "ch_self": rng.uniform(-0.9, -0.3) if te else 1.0,
                     **{f"ch_{o}": rng.uniform(-0.1, 0.1) for o in names if o != name},
                     "stiffness_Nm_per_rad": rng.uniform(1.0, 4.0), "torque_limit_Nm": 0.654,
                     "deflection_deg": 10.0 if te else 20.0, "command_deg": 25.0})
    return {"name": "bench-six", "section": {"chord": 0.3810, "span": 0.5945, "k_alpha": 7.445, "k_h": 2844.0,
                                             "e_over_c": -0.08595},
            "aero": {"source": "table", "cl_alpha": 6.757, "hinge_source": "none"},
            "limits": {"alpha_deg": 8.0, "le_incidence_deg": 12.0, "cl_max": 1.0, "divergence_margin": 0.2},
            "schedule": {"lambda": [0.05, 1.4], "points": points, "objective": "max-lift", "reference": "te1",
                         "between_points": False},
            "surface": surf}


def _time(fns: list[Callable[[], Any]], repeat: int) -> list[tuple[float, float, Any]]:
    """Median wall and CPU (process) time of each function, the runs interleaved (the machine is shared)."""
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


def with_margins(problem, system):  # type: ignore[no-untyped-def]
    inc = included_points(problem.q, system.divergence_pressure(), problem.divergence_margin)
    idx = np.flatnonzero(inc)
    grid = baseline_grid(system, problem.q, problem.limits, inc, q_margin=0.1,
                         between_samples=interior_samples(problem.lambdas[idx], pairs_of(idx)))
    return [fixed_gearing_baseline(grid, np.array([g[n] for n in system.inputs]), label=label)
            for label, g in surfaces_baseline_gearings(problem)]


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--points", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=20)
    args = ap.parse_args()
    six = surfaces_problem_from_dict(six_surfaces(args.points), file="<bench>")
    system = surfaces_system(six)
    solve_surfaces(six), with_margins(six, system)  # warm-up
    (t_a, c_a, _), (t_b, c_b, r_b), (t_c, c_c, bases) = _time(
        [lambda: solve_surfaces(six, baselines=False), lambda: solve_surfaces(six),
         lambda: with_margins(six, system)], args.repeat)
    cut = sum(any(n.endswith("@between") for n in bind) for b in bases for bind in b.binding)
    qm = sum(any(n.endswith("@q_margin") for n in bind) for b in bases for bind in b.binding)
    print(f"{args.points}-point six-surface max-lift ({len(six.limits)} limits, {len(r_b.baselines)} baselines); "
          f"median of {args.repeat} interleaved runs, wall / CPU")
    print(f"  (a) solve_surfaces without baselines           {t_a * 1e3:7.2f} / {c_a * 1e3:7.2f} ms")
    print(f"  (b) solve_surfaces with baselines              {t_b * 1e3:7.2f} / {c_b * 1e3:7.2f} ms"
          f"   (baselines {(t_b - t_a) * 1e3:6.2f} ms)")
    print(f"  (c) baselines alone, q_margin 0.1 + between    {t_c * 1e3:7.2f} / {c_c * 1e3:7.2f} ms"
          f"   (points cut between: {cut}, bound at q_margin: {qm})")


if __name__ == "__main__":
    main()
