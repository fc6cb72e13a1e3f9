"""Issue 13 item 4 (warm `solve` under 0.5 s): a command imports only what it needs. The heavy packages
(pandas ~0.2 s, scipy.optimize ~0.3 s, cvxpy, matplotlib, casadi, dask) stay out of `check` and out of
`solve --no-figures` on the convex path; measured by the modules present after the command."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("pandas", "scipy.optimize", "scipy.linalg", "cvxpy", "matplotlib", "casadi", "dask", "distributed")

SCRIPT = """
import json, sys
from gearing_opt.cli import main
rc = main(sys.argv[1:])
print(json.dumps({"rc": rc, "loaded": [m for m in %r if m in sys.modules]}))
""" % (HEAVY,)


def _loaded(*args: str) -> tuple[int, set[str]]:
    """The heavy modules loaded by a command run with a warm derivative cache (a first run fills it)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    subprocess.run([sys.executable, "-c", SCRIPT, *args], env=env, capture_output=True, timeout=300, cwd=ROOT)
    p = subprocess.run([sys.executable, "-c", SCRIPT, *args], env=env, capture_output=True, text=True, timeout=300,
                       cwd=ROOT)
    out = json.loads(p.stdout.strip().splitlines()[-1])
    return out["rc"], set(out["loaded"])


def test_import_gearing_opt_is_light() -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    code = ("import sys, gearing_opt as go; print([m for m in %r if m in sys.modules]); "
            "print(go.load_problem.__module__, go.flutter.__module__, go.solve.__module__)" % (HEAVY,))
    p = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    first, second = p.stdout.splitlines()
    assert first == "[]"
    assert second == "gearing_opt.problem gearing_opt.api gearing_opt.api"  # still reachable (go.flutter: any kind)


def test_check_imports_no_heavy_package() -> None:
    rc, loaded = _loaded("check", str(ROOT / "problems" / "paper-ec-m0.08595.toml"))
    assert rc == 0
    assert loaded == set(), loaded


def test_solve_without_figures_imports_only_pandas(tmp_path: Path) -> None:
    rc, loaded = _loaded("solve", str(ROOT / "problems" / "paper-ec-m0.08595.toml"), "--out", str(tmp_path),
                         "--no-figures", "--quiet")
    assert rc == 0
    assert loaded == {"pandas"}, loaded  # the tables are DataFrames; no cvxpy, matplotlib, scipy.optimize
    assert (tmp_path / "paper-ec-m0.08595" / "schedule.csv").is_file()
