"""Issue 13 item 4 (warm `solve` under 0.5 s) and issue 21 item 2 (a cold one): a command imports only what it
needs. The heavy packages (pandas ~0.2 s, scipy.optimize ~0.3 s, cvxpy, matplotlib, casadi, dask) stay out of
`check` and out of `solve --no-figures` on the convex path; measured by the modules present after the command."""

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
from gearing_opt.shell.cli import main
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
    assert second == "gearing_opt.files.section gearing_opt.shell.api gearing_opt.shell.api"  # still reachable (go.flutter: any kind)


def test_check_imports_no_heavy_package() -> None:
    rc, loaded = _loaded("check", str(ROOT / "problems" / "paper-ec-m0.08595.toml"))
    assert rc == 0
    assert loaded == set(), loaded


def test_solve_without_figures_of_a_paper_problem_imports_no_pandas(tmp_path: Path) -> None:
    """Issue 21 item 2: the tables are gearing_opt.table.Tables written by csv_bytes (no pandas); the divergence
    pressure of the rigid-servo section (one state) is K / A (no scipy.linalg; compliant servos: the generalised
    eigenproblem); paper-ec-0's baselines cut their magnitudes between points by an LP in highspy (no
    scipy.optimize); no cvxpy, matplotlib."""
    for name in ("paper-ec-m0.08595", "paper-ec-0"):
        rc, loaded = _loaded("solve", str(ROOT / "problems" / f"{name}.toml"), "--out", str(tmp_path),
                             "--no-figures", "--quiet")
        assert rc == 0
        assert loaded == set(), (name, loaded)
        assert (tmp_path / name / "schedule.csv").is_file()


# ---- issue 21 item 2: a cold command line -------------------------------------------------------------

LIGHT_SCRIPT = """
import json, sys
from gearing_opt.shell.cli import main
try:
    rc = main(sys.argv[1:])
finally:
    sys.stdout.flush()
print("\\n" + json.dumps(sorted(m for m in sys.modules if m.split(".")[0] in %r or m == "importlib.metadata")))
"""

NUMERIC = ("numpy", "scipy", "pandas", "matplotlib", "cvxpy", "clarabel", "casadi", "tqdm", "dask")


def _modules(*args: str) -> set[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    p = subprocess.run([sys.executable, "-c", LIGHT_SCRIPT % (NUMERIC,), *args], env=env, capture_output=True,
                       text=True, timeout=300, cwd=ROOT)
    return set(json.loads(p.stdout.strip().splitlines()[-1]))


def test_version_and_help_import_no_numerical_package() -> None:
    """`--version` and `--help` are argparse and the standard library: no numpy (~0.1 s), no pandas, and no
    importlib.metadata (the version is a constant in gearing_opt/__init__.py, which pyproject.toml reads)."""
    for args in (("--version",), ("--help",), ("solve", "--help"), ("init", "--help")):
        assert _modules(*args) == set(), args


def test_check_of_a_section_file_imports_numpy_only() -> None:
    loaded = _modules("check", str(ROOT / "problems" / "paper-ec-m0.08595.toml"))
    assert {m.split(".")[0] for m in loaded} == {"numpy"}, loaded  # no scipy (sparse, linalg), no tqdm, no metadata


def test_quiet_solve_draws_no_progress_bar_and_no_figures(tmp_path: Path) -> None:
    """`solve --no-figures --quiet` loads no matplotlib and no tqdm (no bar is drawn, so none is imported), and no
    pandas (issue 21)."""
    loaded = _modules("solve", str(ROOT / "problems" / "paper-ec-m0.08595.toml"), "--out", str(tmp_path),
                      "--no-figures", "--quiet")
    tops = {m.split(".")[0] for m in loaded}
    assert not {"matplotlib", "tqdm", "cvxpy", "pandas"} & tops, tops
    assert (tmp_path / "paper-ec-m0.08595" / "schedule.csv").is_file()


def test_check_of_surfaces_and_wing_files_imports_no_optimiser() -> None:
    """`check` of a [[surface]] or wing file computes its warnings (divergence, parallel limits) from the
    linear system alone: no LP solver (scipy.optimize, scipy.sparse), no pandas, no matplotlib, no cvxpy."""
    for name in ("three-surfaces.toml", "wing-uniform-aileron-le.toml"):
        loaded = _modules("check", str(ROOT / "problems" / name))
        heavy = {m for m in loaded if m.split(".")[0] in ("pandas", "matplotlib", "cvxpy", "casadi", "tqdm")
                 or m in ("scipy.optimize", "scipy.sparse")}
        assert heavy == set(), (name, heavy)
