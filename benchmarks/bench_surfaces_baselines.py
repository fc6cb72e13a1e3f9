"""Benchmark: the fixed-gearing baselines of a ``[[surface]]`` problem (``optimise/system_baselines.py``).

bench_surfaces.py's six-surface problem (six compliant surfaces, every limit), 200 points, max-lift, in one run
(interleaved, median): (a) ``solve_surfaces(..., baselines=False)`` (the schedule alone); (b) ``solve_surfaces``
with its 7 default baselines (each surface alone, the moment-cancelling gearing); (c) the 7 baselines alone with
``q_margin = 0.1`` (8 samples per point) and between-point rows (the te/le interior sample count), through
``baseline_grid`` + ``fixed_gearing_baseline``. Reported: (b) - (a), (c), and the between-point LPs solved.

Run: ``python benchmarks/bench_surfaces_baselines.py [--points 200] [--repeat 20]``
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_surfaces import six_surfaces  # noqa: E402
from bench_system import _time  # noqa: E402

from gearing_opt.optimise.continuity import interior_samples, pairs_of  # noqa: E402
from gearing_opt.optimise.surfaces_baselines import surfaces_baseline_gearings  # noqa: E402
from gearing_opt.optimise.surfaces_schedule import solve_surfaces, surfaces_system  # noqa: E402
from gearing_opt.optimise.system_baselines import baseline_grid, fixed_gearing_baseline  # noqa: E402
from gearing_opt.optimise.margin import included_points  # noqa: E402
from gearing_opt.surfaces_problem import surfaces_problem_from_dict  # noqa: E402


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
