"""Benchmark of the wing schedule end to end (issue 20 item 7): 40 stations, 6 surfaces, 200 dynamic pressures.

``go.solve`` of a wing problem, the way a user's script runs it: the system build, the schedule LP with its
certification and dense check, the refined-mesh check (the wing with 80 stations), the 7 baselines with their
reversal pressures and the tables (``Solution.tables``). Four wings: unswept and swept 15 deg, strip theory and
the vortex lattice (40 x 8 panels). Limits: every surface's deflection and servo torque, every strip's incidence,
root bending and torsion; q from 200 Pa to 9 kPa or 0.75 q_div, whichever is lower (every point solved).
The machine's default BLAS settings (the solve itself runs on one BLAS thread). Best of 5 per wing.

Target (issue 20): under 200 ms with the lattice and with strip theory.

``python benchmarks/bench_wing.py [--against TREE]``: with ``--against`` (a source tree, e.g. another
checkout of main) the same wings are also solved by that tree's code in a subprocess (``PYTHONPATH=TREE``),
alternating with this tree's runs, and the ratio this / that is printed.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

CASES = (("strip", 0.0), ("strip", 15.0), ("vlm", 0.0), ("vlm", 15.0))


def problem(sweep_deg: float, q_hi: float = 9000.0, aerodynamics: str = "strip") -> dict[str, object]:
    te = [("flap_in", 0.05, 0.35), ("ail_mid", 0.35, 0.70), ("ail_out", 0.70, 0.97)]
    le = [("le_in", 0.10, 0.40), ("le_mid", 0.40, 0.70), ("le_out", 0.70, 0.97)]
    surfaces = [{"name": n, "edge": "trailing", "chord_fraction": 0.22, "span": [a, b], "deflection_deg": 20.0,
                 "torque_limit_Nm": 30.0} for n, a, b in te]
    surfaces += [{"name": n, "edge": "leading", "chord_fraction": 0.15, "span": [a, b], "deflection_deg": 25.0,
                  "torque_limit_Nm": 30.0} for n, a, b in le]
    return {"wing": {"semi_span": 2.0, "root_chord": 0.45, "tip_chord": 0.25, "elastic_axis": 0.40, "gj": 900.0,
                     "ei": 6000.0, "stations": 40, "sweep_deg": sweep_deg, "aerodynamics": aerodynamics,
                     "chordwise_panels": 8},
            "surface": surfaces,
            "limits": {"incidence_deg": 12.0, "root_bending_Nm": 4000.0, "root_torsion_Nm": 150.0},
            "schedule": {"dynamic_pressure_Pa": [200.0, q_hi], "points": 200, "objective": "max-roll",
                         "reference": "ail_out"}}


def _problems() -> list[object]:
    from gearing_opt.wing.builder import wing_system
    from gearing_opt.files.wing import wing_problem_from_dict

    out = []
    for aero, sweep in CASES:
        q_div = wing_system(wing_problem_from_dict(problem(sweep, aerodynamics=aero), file="<bench>").model
                            ).divergence_pressure()
        out.append(wing_problem_from_dict(problem(sweep, min(9000.0, 0.75 * q_div), aero), file="<bench>"))
    return out


def timings(repeat: int) -> list[float]:
    """Best of ``repeat`` end-to-end solves [s] of each case, with this process's ``gearing_opt``."""
    import gearing_opt as go

    best = []
    for p in _problems():
        go.solve(p).tables  # noqa: B018  -- warm-up (imports, lattice cache)
        t = math.inf
        for _ in range(repeat):
            t0 = time.perf_counter()
            go.solve(p).tables  # noqa: B018
            t = min(t, time.perf_counter() - t0)
        best.append(t)
    return best


def _other(tree: str, repeat: int) -> list[float]:
    env = {**os.environ, "PYTHONPATH": tree}
    out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--json", "--repeat", str(repeat)],
                         env=env, cwd=tree, capture_output=True, text=True, check=True)
    return [float(x) for x in json.loads(out.stdout.splitlines()[-1])]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--against", help="another source tree to time in a subprocess (PYTHONPATH=TREE)")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.json:
        print(json.dumps(timings(a.repeat)))
        return
    rounds = 2 if a.against else 1  # alternate the trees: a shared machine's load changes by the second
    mine, theirs = [math.inf] * len(CASES), [math.inf] * len(CASES)
    for _ in range(rounds):
        if a.against:
            theirs = [min(x, y) for x, y in zip(theirs, _other(a.against, a.repeat))]
        mine = [min(x, y) for x, y in zip(mine, timings(a.repeat))]
    for k, (aero, sweep) in enumerate(CASES):
        line = f"{aero:5s} sweep {sweep:4.1f} deg, 40 stations x 6 surfaces x 200 points: {1e3 * mine[k]:7.1f} ms"
        if a.against:
            line += f"; {a.against}: {1e3 * theirs[k]:7.1f} ms; ratio {mine[k] / theirs[k]:.3f}"
        print(line)


if __name__ == "__main__":
    main()
