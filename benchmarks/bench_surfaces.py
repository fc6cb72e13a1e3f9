"""Benchmark: ``[[surface]]`` problems through the wiring of issue 10 (``solve_surfaces``) against today's te/le path.

1. A 200-point compliant max-lift schedule with every limit (bench_system.py's problem), two surfaces, in one run:
   (a) today's convex core on the te/le problem (``convex._max_lift`` + ``certify``, bench_system.py's
       ``today_core``);
   (b) the same problem written as a ``[[surface]]`` problem (its derivatives as overrides) solved by
       ``solve_surfaces``: system build, divergence/flutter exclusion, ``solve_system_lp`` (recession test,
       block LP, polishing, certification by the system's own solve);
   (a2) (a) plus the te/le dense check between grid points, which ``solve_convex`` and ``solve_surfaces`` both run
       (``between_points_max_violation`` is reported for pointwise schedules too);
   (c) (b) plus the per-surface ``schedule.csv`` table (``surfaces_schedule_frame``).
   Ratio (b)/(a2) (issue 10: "no slower than today", like with like); (b)/(a) for the record. Both pointwise (the te/le core has no coupling rows; the
   [[surface]] file sets ``between_points = false``) and without baselines (``baselines=False``): the optimiser
   alone, like with like.
2. A six-surface ``[[surface]]`` problem (three TE and three LE compliant surfaces, hinge cross terms; every
   deflection, command, torque, LE-incidence, alpha and C_L limit), 200 points, ``solve_surfaces`` pointwise and
   without baselines (target < 50 ms); then the same problem as a user gets it by default (limits between grid
   points, fixed-gearing baselines), for the record.

Run: ``python benchmarks/bench_surfaces.py [--points 200] [--repeat 20]``
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_system import PROBLEM, _time, today_core  # noqa: E402

from gearing_opt.model.equilibrium import SectionModel  # noqa: E402
from gearing_opt.optimise.pair_rows import dense_check, pairs_of  # noqa: E402

from gearing_opt.optimise.surfaces.schedule import solve_surfaces  # noqa: E402
from gearing_opt.files.section import problem_from_dict  # noqa: E402
from gearing_opt.report.surface_columns import surfaces_schedule_frame  # noqa: E402
from gearing_opt.files.surfaces import surfaces_problem_from_dict  # noqa: E402


def as_surfaces(p: Any) -> dict[str, Any]:
    """The te/le problem as a [[surface]] problem dictionary (derivative set as overrides)."""
    d, sec, lim, act, sch = p.derivatives, p.section, p.limits, p.actuators, p.schedule
    surf = []
    for name, edge, f, cl, cm, cha, chs, cross, other, k, tq, defl, cmd in (
            ("te", "trailing", sec.te_chord_fraction, d.cl_beta, d.cm_beta, d.ch_te_alpha, d.ch_te_beta,
             d.ch_te_gamma, "le", act.te_stiffness, act.te_torque_limit, lim.te_deflection, lim.te_command),
            ("le", "leading", sec.le_chord_fraction, d.cl_gamma, d.cm_gamma, d.ch_le_alpha, d.ch_le_gamma,
             d.ch_le_beta, "te", act.le_stiffness, act.le_torque_limit, lim.le_deflection, lim.le_command)):
        surf.append({"name": name, "edge": edge, "chord_fraction": f, "cl": cl, "cm": cm, "ch_alpha": cha,
                     "ch_self": chs, f"ch_{other}": cross, "stiffness_Nm_per_rad": k, "torque_limit_Nm": tq,
                     "deflection_deg": math.degrees(defl), "command_deg": math.degrees(cmd)})
    return {"name": "bench-surfaces",
            "section": {"chord": sec.chord, "span": sec.span, "k_alpha": sec.k_alpha, "k_h": sec.k_h,
                        "e_over_c": sec.e_over_c},
            "aero": {"source": "table", "cl_alpha": d.cl_alpha, "cm_alpha": d.cm_alpha, "hinge_source": "none"},
            "limits": {"alpha_deg": math.degrees(lim.alpha), "le_incidence_deg": math.degrees(lim.le_incidence),
                       "cl_max": lim.cl_max, "divergence_margin": lim.divergence_margin},
            "schedule": {"lambda": [sch.low, sch.high], "points": sch.points, "objective": "max-lift",
                         "reference": "te", "between_points": False},
            "surface": surf}


def six_surfaces(points: int) -> dict[str, Any]:
    """Six compliant surfaces on the paper's section (bench_system.py's six-surface system), every limit."""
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


def today_with_check(problem: Any) -> np.ndarray:
    """(a) plus the dense check between grid points that ``solve_convex`` and ``solve_surfaces`` both run for
    ``between_points_max_violation`` (reported also for a pointwise schedule)."""
    u = today_core(problem)
    lam = problem.lambdas()
    dense_check(problem, SectionModel.from_problem(problem), lam, u, pairs_of(np.arange(lam.size)))
    return u


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--points", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=20)
    args = ap.parse_args()
    p = problem_from_dict({**PROBLEM, "schedule": {**PROBLEM["schedule"], "points": args.points}}, file="<bench>")
    sp = surfaces_problem_from_dict(as_surfaces(p), file="<bench>")
    six = surfaces_problem_from_dict(six_surfaces(args.points), file="<bench>")
    six_default = dataclasses.replace(six, between_points=True)
    today_core(p), solve_surfaces(sp), solve_surfaces(six), solve_surfaces(six_default)  # warm-up
    (t_a, c_a, u_a), (t_a2, c_a2, _), (t_b, c_b, r_b), (t_c, c_c, _), (t_6, c_6, r_6), (t_d, c_d, _) = _time(
        [lambda: today_core(p), lambda: today_with_check(p), lambda: solve_surfaces(sp, baselines=False),
         lambda: surfaces_schedule_frame(solve_surfaces(sp, baselines=False)),
         lambda: solve_surfaces(six, baselines=False), lambda: solve_surfaces(six_default)], args.repeat)
    sysm = r_b.system
    ok = np.all(np.isfinite(r_b.commands), axis=1)
    lift_a = sysm.response(sp.q[ok], u_a[ok])[:, sysm.find_output("lift")]
    lift_b = r_b.output("lift")[ok]
    print(f"{args.points}-point compliant max-lift schedule; median of {args.repeat} interleaved runs, wall / CPU")
    print(f"  (a) 2 surfaces, today's convex core (te/le problem)          {t_a * 1e3:7.2f} / {c_a * 1e3:7.2f} ms")
    print(f"  (a2) (a) + the dense check between points (as solve_surfaces)  {t_a2 * 1e3:7.2f} / {c_a2 * 1e3:7.2f} ms")
    print(f"  (b) 2 surfaces, [[surface]] problem, solve_surfaces           {t_b * 1e3:7.2f} / {c_b * 1e3:7.2f} ms")
    print(f"  (c) (b) + per-surface schedule table                          {t_c * 1e3:7.2f} / {c_c * 1e3:7.2f} ms")
    print(f"  ratio (b)/(a): wall {t_b / t_a:5.2f}, CPU {c_b / c_a:5.2f}   (the optimiser alone: bench_system.py)")
    print(f"  ratio (b)/(a2): wall {t_b / t_a2:5.2f}, CPU {c_b / c_a2:5.2f}   (issue 10: <= 1; like with like)")
    print(f"  max |lift| difference (b) vs (a), relative to the largest: "
          f"{np.max(np.abs(lift_b - lift_a)) / np.max(np.abs(lift_a)):.2e}")
    st = {s: r_6.status.count(s) for s in set(r_6.status)}
    print(f"  6 surfaces ({len(six.limits)} limits), solve_surfaces        {t_6 * 1e3:7.2f} / {c_6 * 1e3:7.2f} ms"
          f"   (target < 50 ms; statuses {st})")
    print(f"  6 surfaces, defaults (between points, 7 baselines)     {t_d * 1e3:7.2f} / {c_d * 1e3:7.2f} ms"
          f"   (for the record: {t_d / t_6:.1f}x the pointwise solve)")


if __name__ == "__main__":
    main()
