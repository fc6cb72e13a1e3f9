"""The README's main command on the shipped problems, as a user runs it (issue 6), and what a reader
of those results relies on.

Guards against: a shipped problem that no longer solves or writes no report; baselines that are not
the paper's gearings for the paper's derivative set (-6.686 reversal-free, -11.45 rigid at
e/c = -0.08595: brief, "computed from the problem's own derivatives"); a schedule worse than a fixed
gearing it is compared with; reported points that violate their own limits.
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import gearing_opt as go
from gearing_opt.shell.dispatch import load_any
from gearing_opt.optimise.limits import check_limits

from ._cli_helpers import ROOT, run_cli

SHIPPED = sorted((ROOT / "problems").glob("*.toml"))


def _name(path: Path) -> str:
    """The problem's name, by the loader of its kind (te/le section, [[surface]] section, wing)."""
    return load_any(path).name


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``gearing-opt batch problems/ --out results/`` (README), run on a copy of problems/ and data/."""
    work = tmp_path_factory.mktemp("readme")
    shutil.copytree(ROOT / "problems", work / "problems")
    shutil.copytree(ROOT / "data", work / "data")
    out = work / "results"
    proc = run_cli("batch", str(work / "problems"), "--out", str(out), "--jobs", "2", "--quiet", cwd=ROOT,
                   fresh=True)  # the README's main job in a new process, as a user runs it
    assert proc.returncode == 0, proc.stderr
    return out


@pytest.mark.slow
def test_every_shipped_problem_has_a_report(results: Path) -> None:
    names = {_name(p) for p in SHIPPED}
    assert len(names) == len(SHIPPED) >= 11
    for name in names:
        folder = results / name
        report = (folder / "report.md").read_text()
        assert report.startswith(f"# {name}")
        pngs = sorted((folder / "figures").glob("*.png"))
        assert len(pngs) >= 4 and all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)
        for png in pngs:
            assert f"figures/{png.name}" in report
    index = (results / "index.md").read_text()
    assert all(f"[{n}]({n}/report.md)" in index for n in names)


@pytest.mark.slow
def test_paper_baselines_are_the_paper_gearings(results: Path) -> None:
    """baselines.csv of paper-ec-m0.08595 holds r = 0, -6.686 and -11.45 (paper Figs. 3-4)."""
    base = pd.read_csv(results / "paper-ec-m0.08595" / "baselines.csv")
    r = base.groupby("gearing")["r"].first()
    assert r["0"] == 0.0
    assert round(r["reversal-free"], 3) == -6.686
    assert round(r["rigid"], 2) == -11.45
    summary = json.loads((results / "paper-ec-m0.08595" / "summary.json").read_text())
    assert round(summary["gearing_rigid"], 2) == -11.45
    assert summary["lambda_divergence"] in ("inf", math.inf)


@pytest.mark.parametrize("name", ["paper-ec-m0.08595", "paper-ec-0", "paper-ec-0.06365",
                                  "paper-ec-m0.08595-compliant"])
@pytest.mark.slow
def test_schedule_beats_every_fixed_gearing(results: Path, name: str) -> None:
    """The pointwise optimum is at least every baseline's lift at every scheduled lambda (the baselines
    are feasible points of the same limits, at fixed actual r, with the stick reversed where that lifts
    more, as the schedule may), to 1e-9 N. With rate rows (``pointwise_lift_N`` present) the schedule
    itself trades lift at some points for continuity, so the pointwise optimum is compared."""
    sched = pd.read_csv(results / name / "schedule.csv")
    base = pd.read_csv(results / name / "baselines.csv")
    assert set(base["stick"].dropna()) <= {1.0, -1.0}
    if name != "paper-ec-m0.08595-compliant":  # its flutter limit (0.66) ends the schedule before any reversal
        assert (base["stick"] == -1).any()
    col = "pointwise_lift_N" if "pointwise_lift_N" in sched.columns else "lift_N"
    ok = sched[sched.status == "optimal"].set_index("lambda")[col]
    assert len(ok) >= 10
    for gearing, rows in base.groupby("gearing"):
        rows = rows.dropna(subset=["lift_N"]).set_index("lambda")
        common = ok.index.intersection(rows.index)
        assert len(common) > 0, gearing
        assert np.all(ok[common].to_numpy() >= rows.loc[common, "lift_N"].to_numpy() - 1e-9), gearing


@pytest.mark.parametrize("name", ["paper-ec-m0.08595", "paper-ec-m0.08595-compliant", "paper-ec-0.06365"])
@pytest.mark.slow
def test_reported_points_satisfy_their_limits(results: Path, name: str) -> None:
    """Re-solve the reported commands with the model layer: the actual deflections, lift and hinge
    moments in schedule.csv are reproduced and no limit is violated (independent of the optimiser)."""
    p = go.load_problem(ROOT / "problems" / f"{name}.toml")
    sched = pd.read_csv(results / name / "schedule.csv")
    ok = sched[sched.status == "optimal"]
    resp = go.static_response(p, ok["lambda"].to_numpy(), np.radians(ok["beta_cmd_deg"].to_numpy()),
                              np.radians(ok["gamma_cmd_deg"].to_numpy()))
    np.testing.assert_allclose(np.degrees(resp.beta), ok["beta_deg"], atol=1e-7)
    np.testing.assert_allclose(np.degrees(resp.gamma), ok["gamma_deg"], atol=1e-7)
    np.testing.assert_allclose(resp.lift, ok["lift_N"], rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(resp.le_hinge_moment, ok["le_hinge_moment_Nm"], rtol=1e-8, atol=1e-12)
    assert all(not v for v in check_limits(p, resp))
    excluded = sched[sched.status == "excluded-divergence"]["lambda"]
    lam_eff = go.lambda_divergence_effective(p)
    edge = (1 - p.limits.divergence_margin) * lam_eff / (1 + p.limits.q_margin)  # margins at lambda (1 + q_margin)
    assert np.all(excluded > edge)
    assert np.all(ok["lambda"] <= edge + 1e-12)


@pytest.mark.slow
def test_positive_e_excludes_points_near_divergence(results: Path) -> None:
    """e/c = 0.06365: lambda_DIV = 2.325 with a 20 % margin applied at lambda (1 + q_margin 0.02), so points
    above 0.8 x 2.325 / 1.02 = 1.824 are excluded."""
    sched = pd.read_csv(results / "paper-ec-0.06365" / "schedule.csv")
    assert set(sched[sched["lambda"] > 1.825]["status"]) == {"excluded-divergence"}
    assert set(sched[sched["lambda"] < 1.823]["status"]) == {"optimal"}


def test_console_script_is_installed() -> None:
    """README: ``pip install -e .`` provides the ``gearing-opt`` command (skipped in a bare source tree)."""
    exe = shutil.which("gearing-opt")
    if exe is None:
        pytest.skip("gearing-opt is not installed in this environment (pip install -e .)")
    import subprocess

    proc = subprocess.run([exe, "--version"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and go.__version__ in proc.stdout + proc.stderr


#: schedule.csv and baselines.csv of the te/le problems as the one-path engine wrote them (issue 18: the te/le
#: shorthand solved by the system LP; generated by ``gearing-opt batch problems/ --no-figures``). Against the
#: te/le engine before it (Clarabel, not polished to the vertex) the cells moved by at most 9e-5 relative, on
#: degenerate faces, every status equal and every total lift within 1.5e-9 relative (the note of issue 18).
REFERENCE = ROOT / "tests" / "data" / "reference"


def _columns(text: str) -> tuple[list[str], dict[str, list[str]]]:
    import csv
    import io

    rows = list(csv.reader(io.StringIO(text)))
    header = rows[0]
    return header, {h: [r[k] for r in rows[1:]] for k, h in enumerate(header)}


#: numeric cells may differ by this much (relative) between machines: the references were written on another
#: CPU, and the solvers' iterations (Clarabel, IPOPT) end a few ulps apart there; measured on an AMD EPYC against
#: the reference files: at most 3.3e-9 relative (nonlinear-saturating, a compliant LE command), 5 of 13 problems
#: differing only in the last of the ten printed digits. A refactoring mistake moves a cell far more than this.
CELL_RTOL = 1e-7


def _same_cell(a: str, b: str) -> bool:
    """Equal text, or two numbers within :data:`CELL_RTOL` (1e-9 absolute for cells near zero)."""
    if a == b:
        return True
    try:
        x, y = float(a), float(b)
    except ValueError:
        return False
    return math.isclose(x, y, rel_tol=CELL_RTOL, abs_tol=1e-9)


@pytest.mark.parametrize("name", sorted(p.name for p in REFERENCE.iterdir()) if REFERENCE.is_dir() else [])
@pytest.mark.slow
def test_csvs_are_unchanged_except_for_added_columns(results: Path, name: str) -> None:
    """schedule.csv and baselines.csv against the reference files (:data:`REFERENCE`): every reference column
    has the same text, cell by cell, in the same order (numbers to :data:`CELL_RTOL`: other machines end the
    solvers' iterations a few ulps apart); new columns only follow the old ones."""
    for file in ("schedule.csv", "baselines.csv"):
        old_h, old = _columns((REFERENCE / name / file).read_text())
        new_h, new = _columns((results / name / file).read_text())
        assert new_h[:len(old_h)] == old_h, file
        for col in old_h:
            assert len(new[col]) == len(old[col]), (file, col)
            for k, (a, b) in enumerate(zip(new[col], old[col])):
                assert _same_cell(a, b), (file, col, k, a, b)
