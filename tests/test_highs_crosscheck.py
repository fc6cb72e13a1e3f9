"""Issue 21: the benchmark's user LPs (``benchmarks/bench_highs.py``) as an independent cross-check of ``go.solve``.

The rows are built from the system's output maps (``system_from_problem(...).output_maps(q)``) and the named
limits, not from the optimiser's limit rows, and solved by HiGHS instead of Clarabel:

- pointwise: the per-point HiGHS optimum equals ``go.solve``'s lift at every solved point (1e-7 relative);
- continuous (rows between points, a 100 deg per unit lambda rate): ``go.solve``'s schedule satisfies every row of
  the joint LP written in the benchmark, so the joint optimum is at least its total lift, and the continuity
  guard gives up only a little of it.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pytest

pytest.importorskip("highspy")

ROOT = Path(__file__).resolve().parents[1]


def _bench(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


bench = _bench("bench_highs")
PAPER = [p.stem for p in bench.PAPER]


def test_the_benchmarks_cover_every_paper_problem_and_import() -> None:
    assert PAPER == ["paper-ec-0.06365", "paper-ec-0", "paper-ec-m0.08595-compliant", "paper-ec-m0.08595"]
    cli = _bench("bench_cli")
    assert set(cli.COMMANDS) >= {"--version", "check", "solve --no-figures"}


@pytest.mark.parametrize("stem", PAPER)
def test_per_point_highs_optimum_equals_go_solve(stem: str) -> None:
    problem = bench.pointwise_problem(ROOT / "problems" / f"{stem}.toml", points=60)
    idx = bench.solved_points(problem)
    assert idx.size >= 20  # the margins exclude some points, not most
    assert bench.self_check(problem, idx) <= 1e-7


@pytest.mark.parametrize("stem", ["paper-ec-m0.08595", "paper-ec-m0.08595-compliant"])
def test_continuous_schedule_satisfies_the_joint_lp_rows(stem: str) -> None:
    problem = bench.rate_problem(ROOT / "problems" / f"{stem}.toml", points=60)
    idx = bench.solved_points(problem)
    violation, lift, best = bench.joint_check(problem, idx)
    assert violation <= 1e-6  # every limit at the points and between them, and the rate
    assert best >= lift - 1e-6 * abs(lift)
    assert lift >= 0.95 * best  # the guard's floors cost at most a few per cent of the total
