"""The declared minimum versions are true (issue 13.1).

With the floors of pyproject.toml installed (numpy 1.26.4 ... casadi 3.6.5, clarabel 0.9.0) every shipped
problem failed: Clarabel < 0.10 has no ``DefaultSettings.max_threads`` (optimise/lp.py) and CasADi < 3.7
cannot evaluate a B-spline interpolant on SX (the table lift model). The floors are now the versions
``constraints/lowest.txt`` pins, and ``.ci/run`` installs exactly those in a second venv and runs the
tests marked ``floors``: a fast subset that exercises every runtime dependency (numpy, scipy, pandas,
cvxpy, clarabel, casadi, matplotlib, tqdm, dask/distributed) through the features that use it.
"""

from __future__ import annotations

import os
import shutil
import tomllib
from importlib.metadata import version
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.version import Version

import gearing_opt as go

from ._cli_helpers import ROOT, run_cli

pytestmark = pytest.mark.floors

PROBLEMS = ROOT / "problems"


def _floors() -> dict[str, Version]:
    """Direct runtime dependencies (and the ``dask`` extra the floors job installs) -> their declared floor
    (``>=``) in pyproject.toml."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    deps = project["dependencies"] + project["optional-dependencies"]["dask"]
    out = {}
    for text in deps:
        req = Requirement(text)
        lows = [Version(s.version) for s in req.specifier if s.operator == ">="]
        assert lows, f"{text}: every runtime dependency declares a floor"
        out[req.name.lower()] = lows[0]
    return out


def _pins() -> dict[str, Version]:
    out = {}
    for line in (ROOT / "constraints" / "lowest.txt").read_text().splitlines():
        line = line.split("#")[0].strip()
        if line:
            name, _, ver = line.partition("==")
            out[name.strip().lower()] = Version(ver.strip())
    return out


def test_constraints_pin_exactly_the_declared_floors() -> None:
    floors, pins = _floors(), _pins()
    for name, floor in floors.items():
        assert name in pins, f"constraints/lowest.txt must pin {name}"
        assert pins[name] == floor, f"{name}: pyproject floor {floor}, constraints/lowest.txt {pins[name]}"


@pytest.mark.skipif(os.environ.get("GEARING_OPT_FLOORS") != "1", reason="only in the floors job (.ci/run)")
def test_the_floors_job_runs_on_the_floors() -> None:
    for name, pin in _pins().items():
        assert Version(version(name)) == pin, f"{name} {version(name)} installed, {pin} pinned"


def test_convex_solve_both_backends() -> None:
    """numpy, scipy, pandas, clarabel (own API: DefaultSettings.max_threads needs >= 0.10) and cvxpy."""
    p = go.load_problem(PROBLEMS / "paper-ec-m0.08595-compliant.toml")
    a = go.solve(p)
    b = go.solve(p, backend="cvxpy")
    solved = ~a.schedule["status"].str.startswith("excluded-")  # its flutter point excludes the last points
    assert solved.sum() >= 10 and set(a.schedule["status"][solved]) == {"optimal"}
    assert (a.schedule["lift_N"] - b.schedule["lift_N"]).abs().max() < 1e-5 * a.schedule["lift_N"].abs().max()


def test_nonlinear_table_lift() -> None:
    """casadi: the table lift model's B-spline evaluated on SX needs CasADi >= 3.7."""
    p = go.load_problem(PROBLEMS / "nonlinear-table.toml")
    res = go.solve(p)
    solved = res.schedule[~res.schedule["status"].str.startswith("excluded-")]
    assert len(solved) >= 4 and (solved["status"] == "optimal").sum() >= len(solved) - 1


def test_panel_derivatives() -> None:
    """scipy (the panel method's linear algebra)."""
    d = go.derivatives(method="panel", panels=40)
    assert 5.5 < d.cl_alpha < 7.5 and d.has_hinge


def test_batch_with_figures_and_a_dask_scheduler(tmp_path: Path) -> None:
    """matplotlib (figures), tqdm (the progress bar) and dask/distributed (--scheduler)."""
    distributed = pytest.importorskip("distributed")
    src = tmp_path / "problems"
    src.mkdir()
    shutil.copy(PROBLEMS / "paper-ec-0.toml", src / "paper-ec-0.toml")
    local = run_cli("batch", str(src), "--out", str(tmp_path / "local"), "--jobs", "1", cwd=ROOT)
    assert local.returncode == 0, local.stderr
    assert any(p.read_bytes()[:4] == b"\x89PNG" for p in (tmp_path / "local" / "paper-ec-0" / "figures").iterdir())
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp",
                                  dashboard_address=None) as cluster:
        remote = run_cli("batch", str(src), "--out", str(tmp_path / "dask"), "--no-figures", "--quiet",
                         "--scheduler", cluster.scheduler_address, cwd=ROOT)
    assert remote.returncode == 0, remote.stderr
    assert (tmp_path / "dask" / "paper-ec-0" / "schedule.csv").read_bytes() == \
        (tmp_path / "local" / "paper-ec-0" / "schedule.csv").read_bytes()


def test_highs_kept_model() -> None:
    """highspy (the degeneracy range LPs' kept model: passModel, changeColsCost, addRows, clearSolver)."""
    import numpy as np
    from scipy import sparse

    from gearing_opt.optimise.highs import KeptLP

    A = sparse.csr_matrix(np.vstack([np.eye(2), -np.eye(2), [[1.0, 1.0]]]))
    lp = KeptLP(A, np.array([1.0, 1.0, 1.0, 1.0, 1.5]), sparse.csr_matrix((0, 2)), np.zeros(0), 1e-10)
    x, _ = lp.minimise(np.array([-1.0, -1.0]))
    assert x is not None and abs(x.sum() - 1.5) < 1e-12  # max x + y on the box cut by x + y <= 1.5
    lp.add_rows(sparse.csr_matrix([[1.0, 0.0]]), np.array([0.25]))
    x, _ = lp.minimise(np.array([-1.0, -1.0]))
    assert x is not None and abs(x.sum() - 1.25) < 1e-12 and abs(x[0] - 0.25) < 1e-12
    x, _ = lp.minimise(np.array([0.0, 1.0]))  # min y: -1
    assert x is not None and abs(x[1] + 1.0) < 1e-12
