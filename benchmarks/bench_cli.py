"""Benchmark (issue 21): the cold command line, a fresh interpreter per run.

For each command: the median wall time of ``--repeat`` runs (interleaved: each repeat runs every command once) and
the median CPU time (user + system) of the process, which a busy machine inflates much less than the wall time,
and from one ``python -X importtime`` run the time spent importing, in total and by top-level package
(self times summed; gearing_opt by subpackage). The problem is ``problems/paper-ec-m0.08595.toml`` (26
points, paper derivatives: no derivative cache involved), and ``paper-ec-0.toml`` without figures (its baselines'
between-point cut is an LP). Target: ``solve --no-figures`` under 0.5 s on an idle
machine; the load average is printed, since a busy machine slows a cold start most.

Bytecode: with ``PYTHONDONTWRITEBYTECODE=1`` in the environment (this machine's default) every gearing_opt module
is compiled from source in every run (~0.1 s); ``--bytecode`` caches it in a temporary ``PYTHONPYCACHEPREFIX``
(as an installed package has its ``.pyc`` files), after one uncounted warm-up run of each command.

Run: ``python benchmarks/bench_cli.py [--repeat 5] [--bytecode] [--tree DIR ...]`` (``--tree``: the source trees
to compare, run interleaved; default this one; with two or more, the ratios to the first are printed too)
"""

from __future__ import annotations

import argparse
import collections
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PROBLEM = str(ROOT / "problems" / "paper-ec-m0.08595.toml")
#: paper-ec-0: its fixed-gearing baselines are cut between points by an LP (highspy)
PROBLEM_CUT = str(ROOT / "problems" / "paper-ec-0.toml")
COMMANDS: dict[str, list[str]] = {
    "--version": ["--version"],
    "--help": ["--help"],
    "check": ["check", PROBLEM],
    "solve --no-figures": ["solve", PROBLEM, "--no-figures", "--quiet", "--out", "{out}"],
    "  paper-ec-0": ["solve", PROBLEM_CUT, "--no-figures", "--quiet", "--out", "{out}"],
    "solve (figures)": ["solve", PROBLEM, "--quiet", "--out", "{out}"],
}


#: where ``--bytecode`` caches the compiled modules (None: the environment's own setting)
PYCACHE: list[str | None] = [None]


def _env(tree: Path) -> dict[str, str]:
    # run in ``tree`` too: ``python -m`` puts the working folder ahead of PYTHONPATH
    env = {**os.environ, "PYTHONPATH": str(tree), "MPLBACKEND": "Agg"}
    if PYCACHE[0] is not None:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = str(Path(PYCACHE[0]) / str(abs(hash(str(tree)))))
    return env


def _bytecode() -> str:
    if PYCACHE[0] is not None:
        return "bytecode cached (PYTHONPYCACHEPREFIX)"
    if os.environ.get("PYTHONDONTWRITEBYTECODE"):
        return "bytecode NOT cached (PYTHONDONTWRITEBYTECODE set: every module compiled each run)"
    return "bytecode cached where the tree is writable"


def _argv(args: list[str], out: str) -> list[str]:
    return [sys.executable, "-m", "gearing_opt", *(a.replace("{out}", out) for a in args)]


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def wall_times(repeat: int, trees: list[Path]) -> dict[tuple[Path, str], tuple[float, float]]:
    """(median wall time, median CPU time) [s] of each command of each source tree in a fresh process."""
    times: dict[tuple[Path, str], list[tuple[float, float]]] = {(t, k): [] for t in trees for k in COMMANDS}
    with tempfile.TemporaryDirectory() as out:
        for i in range(repeat + 1):  # the first round warms the file cache (and the bytecode cache) up, uncounted
            for name, args in COMMANDS.items():
                for tree in trees:
                    t, c = time.perf_counter(), _cpu()
                    p = subprocess.run(_argv(args, out), env=_env(tree), capture_output=True, cwd=tree)
                    if i:
                        times[tree, name].append((time.perf_counter() - t, _cpu() - c))
                    if p.returncode != 0:
                        raise RuntimeError(f"{tree} {name}: exit {p.returncode}: {p.stderr.decode()[-400:]}")
    return {k: (statistics.median(w for w, _ in v), statistics.median(c for _, c in v)) for k, v in times.items()}


def import_times(args: list[str], tree: Path = ROOT) -> tuple[float, int, list[tuple[str, float]]]:
    """(total import time [s], modules imported, [(package, self time [s])] largest first) of one command."""
    with tempfile.TemporaryDirectory() as out:
        p = subprocess.run([sys.executable, "-X", "importtime", *_argv(args, out)[1:]], env=_env(tree),
                           capture_output=True, text=True, cwd=tree)
    by: collections.Counter[str] = collections.Counter()
    count = 0
    for line in p.stderr.splitlines():
        if not line.startswith("import time:") or "self [us]" in line:
            continue
        count += 1
        own, _, name = line[len("import time:"):].split("|")
        mod = name.strip()
        parts = mod.split(".")
        key = ".".join(parts[:2]) if parts[0] == "gearing_opt" and len(parts) > 1 else parts[0]
        by[key] += int(own) * 1e-6
    return sum(by.values()), count, by.most_common()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--tree", type=Path, action="append", help="a source tree to time (repeatable)")
    ap.add_argument("--bytecode", action="store_true", help="cache the compiled modules, as an installed package")
    args = ap.parse_args(argv)
    trees = [t.resolve() for t in args.tree] if args.tree else [ROOT]
    with tempfile.TemporaryDirectory() as cache:
        PYCACHE[0] = cache if args.bytecode else None
        print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs; medians of {args.repeat} cold runs; "
              f"{_bytecode()}")
        walls = wall_times(args.repeat, trees)
        rows: dict[tuple[Path, str], tuple[float, float, float, int]] = {}
        for tree in trees:
            print(f"{'command':20s} {'wall [s]':>8s} {'cpu [s]':>8s} {'imports [s]':>11s} {'modules':>7s}  "
                  f"largest imports [ms]   ({tree})")
            for name, cmd in COMMANDS.items():
                total, count, parts = import_times(cmd, tree)
                top = ", ".join(f"{k} {1e3 * v:.0f}" for k, v in parts[:5])
                wall, cpu = walls[tree, name]
                rows[tree, name] = (wall, cpu, total, count)
                print(f"{name:20s} {wall:8.3f} {cpu:8.3f} {total:11.3f} {count:7d}  {top}")
    for tree in trees[1:]:  # before and after, side by side
        print(f"{'ratio to the first':20s} {'wall':>8s} {'cpu':>8s} {'imports':>11s} {'modules':>7s}   ({tree} / "
              f"{trees[0]})")
        for name in COMMANDS:
            new, old = rows[tree, name], rows[trees[0], name]
            print(f"{name:20s} " + " ".join(f"{n / o:{w}.2f}" for n, o, w in zip(new, old, (8, 8, 11, 7))))
    return 0


if __name__ == "__main__":
    sys.exit(main())
