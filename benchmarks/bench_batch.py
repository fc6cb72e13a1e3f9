"""``gearing-opt batch`` over 100 generated problem files, end to end (process start-up included).

Run from the repository root: ``python benchmarks/bench_batch.py [--problems 100] [--jobs 2]``.
Targets (issue 6) with 2 jobs: under 20 s with figures, under 5 s with ``--no-figures``.

Reports the wall time of each run, the cost per problem, the start-up of the command (``--version``:
interpreter + package import) and where the time goes, summed over the problems from the batch's
per-problem timings (``--timings``) and each result's ``summary.json``:

- imports   heavy modules (cvxpy/clarabel, matplotlib) -- paid once in the parent, inherited by the
            forked workers
- load      problem file -> validated Problem with its derivative set
- model     the optimiser's own time outside the LP solver (linear maps, formulation, certification)
- solve     the LP solver (Clarabel)
- baselines assembling the result (baselines, summary) after the optimisation
- tables    CSVs, summary.json, report.md
- figures   the PNGs
- write     placing the folder (temporary folder + rename), in the parent
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET_FIGURES_S = 20.0
TARGET_NO_FIGURES_S = 5.0

TEMPLATE = """\
name = "bench-{i:03d}"
description = "benchmark problem {i}: e/c = {e:.5f}, {objective}, servos {servo}"

[section]
chord = 0.3810
span = 0.5945
k_alpha = 7.445
k_h = 2844.0
e_over_c = {e:.5f}

[aero]
source = "{source}"
hinge_source = "thin-airfoil"

[actuators]
te_stiffness = {te_k}
le_stiffness = {le_k}

[limits]
te_deflection_deg = 10.0
le_deflection_deg = 20.0
te_command_deg = 25.0
le_command_deg = 25.0
alpha_deg = 8.0
le_incidence_deg = 12.0

[schedule]
lambda = [0.05, {lam_hi}]
points = 26
objective = "{objective}"
{extra}
[compare]
gearing = [0.0, "reversal-free", "rigid", -2.0]
"""


def generate(folder: Path, n: int) -> list[Path]:
    """``n`` problems cycling through objectives, e/c, derivative sets and servo stiffness."""
    objectives = ["max-lift", "max-control-power", "min-effort", "max-lift"]
    out = []
    for i in range(n):
        e = -0.09 + 0.15 * i / max(n - 1, 1)
        objective = objectives[i % len(objectives)]
        soft = i % 3 == 0
        extra = ""
        if objective in ("max-control-power", "min-effort"):
            extra = "te_deflection_deg = 3.0\n" + ("target = 0.9\n" if objective == "min-effort" else "")
        text = TEMPLATE.format(
            i=i, e=e, objective=objective, servo="compliant" if soft else "rigid",
            source="paper-numerical" if i % 2 == 0 else "paper-experimental",
            te_k="2.0" if soft else '"inf"', le_k="4.0" if soft else '"inf"',
            lam_hi=1.3 if e <= 0 else 1.0, extra=extra,
        )
        path = folder / f"bench-{i:03d}.toml"
        path.write_text(text)
        out.append(path)
    return out


def _command() -> list[str]:
    return [sys.executable, "-m", "gearing_opt"]


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env["MPLBACKEND"] = "Agg"
    return env


def startup(repeats: int = 5) -> float:
    """Median wall time of ``gearing-opt --version`` [s]."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run(_command() + ["--version"], check=True, capture_output=True, env=_env())
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def run_batch(src: Path, out: Path, jobs: int, figures: bool) -> tuple[float, dict]:
    """One cold batch run (``--force``); returns (wall time [s], timings JSON)."""
    timings = out.parent / f"timings-{out.name}.json"
    args = _command() + ["batch", str(src), "--out", str(out), "--jobs", str(jobs), "--force", "--quiet",
                         "--timings", str(timings)]
    if not figures:
        args.append("--no-figures")
    t0 = time.perf_counter()
    proc = subprocess.run(args, capture_output=True, text=True, env=_env())
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"batch failed ({proc.returncode}):\n{proc.stderr}")
    return wall, json.loads(timings.read_text())


def breakdown(timings: dict, out: Path) -> dict[str, float]:
    """Seconds summed over all problems, by stage."""
    tot = {k: 0.0 for k in ("imports", "load", "model", "solve", "baselines", "tables", "figures", "write")}
    tot["imports"] = float(timings.get("preimport_s", 0.0))  # parent, before forking the workers
    for t in timings["problems"]:
        tot["imports"] += t.get("import", 0.0)
        tot["load"] += t.get("load", 0.0)
        tot["tables"] += t.get("tables", 0.0)
        tot["figures"] += t.get("figures", 0.0)
        tot["write"] += t.get("write", 0.0)
        solve_wall = t.get("solve", 0.0)
        summary = json.loads((out / t["name"] / "summary.json").read_text())
        timing = summary.get("timing", {})
        solver = float(timing.get("solver_s", 0.0))
        inside = float(timing.get("solve_s", solve_wall))
        tot["solve"] += solver
        tot["model"] += max(inside - solver, 0.0)
        tot["baselines"] += max(solve_wall - inside, 0.0)
    return tot


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", type=int, default=100)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--json", metavar="FILE", help="also write the numbers as JSON")
    a = ap.parse_args()
    results: dict[str, object] = {"problems": a.problems, "jobs": a.jobs, "cpus": os.cpu_count()}
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / "problems"
        src.mkdir()
        generate(src, a.problems)
        results["startup_s"] = s = startup()
        print(f"start-up (gearing-opt --version): {s * 1e3:.0f} ms")
        for figures in (True, False):
            label = "figures" if figures else "no-figures"
            out = Path(tmp) / f"out-{label}"
            wall, timings = run_batch(src, out, a.jobs, figures)
            parts = breakdown(timings, out)
            target = TARGET_FIGURES_S if figures else TARGET_NO_FIGURES_S
            ok = "ok" if wall < target else "OVER TARGET"
            print(f"\nbatch, {a.problems} problems, --jobs {a.jobs}, {label}: wall {wall:.2f} s "
                  f"(target < {target:.0f} s: {ok}); {wall / a.problems * 1e3:.1f} ms per problem wall, "
                  f"{sum(parts.values()) / a.problems * 1e3:.1f} ms per problem of worker time")
            total = sum(parts.values())
            for k, v in parts.items():
                print(f"  {k:<10}{v:8.2f} s  {100 * v / total if total else 0:5.1f} %   "
                      f"{v / a.problems * 1e3:7.1f} ms/problem")
            results[label] = {"wall_s": wall, "per_problem_ms": wall / a.problems * 1e3, "stages_s": parts,
                              "batch_internal_wall_s": timings["wall_s"]}
    if a.json:
        Path(a.json).write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
