"""Benchmark: continuous system schedules (solve_system_lp with a SystemContinuity) against pointwise ones.

A 200-point compliant max-output (max-lift) schedule with every limit, two surfaces (the te/le problem of
bench_system.py as a system) and six surfaces (bench_system.six_surfaces), each solved

(a) pointwise (``continuity=None``), and
(b) continuous: deflection rate rows on every surface's actual deflection (100 deg per unit lambda, as the
    paper problems), limits at interior samples of every interval (default count: 8 on this grid) and an
    airspeed error ``q_margin = 0.02`` (limits also at q (1 + s 0.02), s in +-0.25 ... +-1), x = lambda,
    including the dense check and the pointwise optimum for the cost of continuity.

The runs are interleaved in one process; the ratios (b)/(a) are the targets (< 5x; six surfaces (b) < 150 ms).
Prints median wall and CPU times, the dense check and the lift given up to continuity.

Run: ``python benchmarks/bench_system_continuity.py [--points 200] [--repeat 10]``
"""

from __future__ import annotations

import argparse
import math
import os
import sys as _sys

import numpy as np

_sys.path.insert(0, os.path.dirname(__file__))
from bench_system import PROBLEM, _time, six_surfaces  # noqa: E402

from gearing_opt.optimise.continuity import SystemContinuity  # noqa: E402
from gearing_opt.optimise.pointwise import solve_system_lp  # noqa: E402
from gearing_opt.files.section import problem_from_dict  # noqa: E402
from gearing_opt.system import limits_from_problem, pressures_from_problem, system_from_problem  # noqa: E402

RATE = math.radians(100.0)  # per unit lambda


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--points", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=10)
    args = ap.parse_args()
    p = problem_from_dict({**PROBLEM, "schedule": {**PROBLEM["schedule"], "points": args.points}}, file="<bench>")
    lam, q = p.lambdas(), pressures_from_problem(p)
    sys2, lims2 = system_from_problem(p), limits_from_problem(p)
    sys6, lims6 = six_surfaces()
    q6 = np.linspace(q[0], 0.8 * min(sys6.divergence_pressure(), q[-1] / 0.8), args.points)
    lam6 = q6 * lam[-1] / q[-1]  # the same lambda per Pa as the two-surface section (same geometry and k_alpha)
    cases = []
    for label, sys, qq, ll, lims in (("2 surfaces", sys2, q, lam, lims2), ("6 surfaces", sys6, q6, lam6, lims6)):
        cont = SystemContinuity(rates={s: RATE for s in sys.inputs}, x=ll, between=True, q_margin=0.02)
        pw = (lambda sys=sys, qq=qq, lims=lims: solve_system_lp(sys, qq, lims, divergence_margin=0.2))
        co = (lambda sys=sys, qq=qq, lims=lims, cont=cont: solve_system_lp(sys, qq, lims, divergence_margin=0.2,
                                                                            continuity=cont))
        pw(), co()  # warm-up
        cases.append((label, pw, co))
    fns = [f for _, pw, co in cases for f in (pw, co)]
    times = _time(fns, args.repeat)
    print(f"{args.points}-point compliant max-output, every limit; median of {args.repeat} interleaved runs; "
          f"load average {os.getloadavg()[0]:.1f}")
    for k, (label, _, _) in enumerate(cases):
        (tp, cp, _), (tc, cc, rc) = times[2 * k], times[2 * k + 1]
        ok = np.isfinite(rc.objective)
        gap = float(np.nansum(rc.pointwise_objective[ok] - rc.objective[ok]))
        print(f"{label}: pointwise {1e3 * tp:7.1f} ms wall {1e3 * cp:7.1f} ms CPU | continuous {1e3 * tc:7.1f} ms wall "
              f"{1e3 * cc:7.1f} ms CPU | ratio {tc / tp:4.2f} wall {cc / cp:4.2f} CPU | dense check "
              f"{rc.between_max_violation:.2e} ({rc.between_check['limit'] or '-'}) | samples "
              f"{rc.between_check['samples']} | lift given up {gap:.4g} N of {float(np.nansum(rc.objective)):.4g} N")


if __name__ == "__main__":
    main()
