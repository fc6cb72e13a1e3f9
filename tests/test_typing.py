"""The package type-checks: ``python -m mypy gearing_opt`` with the ``[tool.mypy]`` configuration.

mypy's incremental cache is the default ``.mypy_cache/`` at the repository root (git-ignored), so
only the first run is slow (about 18 s on the 2-core machine: third-party packages are not followed,
``[tool.mypy.overrides]``); later runs take about 2 s.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("mypy")

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.slow
def test_mypy_passes() -> None:
    env = dict(os.environ)
    env.pop("MYPYPATH", None)
    proc = subprocess.run([sys.executable, "-m", "mypy", "gearing_opt"], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"mypy failed (exit {proc.returncode}):\n{proc.stdout}\n{proc.stderr}"


def test_ruff_finds_no_errors() -> None:
    """pyflakes-class faults (unused or undefined names, syntax errors): ``[tool.ruff]`` in pyproject."""
    pytest.importorskip("ruff")
    proc = subprocess.run([sys.executable, "-m", "ruff", "check", "gearing_opt", "tests", "benchmarks"], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, f"ruff failed (exit {proc.returncode}):\n{proc.stdout}\n{proc.stderr}"


def test_every_source_file_compiles_on_this_python() -> None:
    """Benchmarks and scripts are not imported by the tests: byte-compile them all with this interpreter
    (Python 3.11 on the machines), which catches newer-only syntax that ruff lets through."""
    files = [p for folder in ("gearing_opt", "tests", "benchmarks") for p in sorted((ROOT / folder).rglob("*.py"))]
    assert len(files) > 40
    for path in files:
        compile(path.read_text(encoding="utf-8"), str(path), "exec")  # SyntaxError on newer-only syntax
