"""Result folders and reports (``gearing_opt.shell.output``, ``gearing_opt.report``) on a result built
straight from the static model (``_cli_helpers.fake_result``), so they are tested without the optimiser.

Guards against: contract columns missing or reordered, non-deterministic bytes (the contract: same
input, same CSV bytes), invalid JSON (inf/NaN), a failed write leaving a partial or broken folder,
and derived numbers in the report that disagree with the paper's quoted values.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import gearing_opt as go
from gearing_opt.shell.output import BASELINE_COLUMNS, SCHEDULE_COLUMNS, place_files, render_result, write_result
from gearing_opt.report import derived_numbers, first_reversal, gain_rows

from ._cli_helpers import fake_result, good_toml, write


@pytest.fixture(scope="module")
def problem(tmp_path_factory: pytest.TempPathFactory) -> go.Problem:
    d = tmp_path_factory.mktemp("p")
    return go.load_problem(write(d / "fake.toml", good_toml("fake", points=9)))


def test_files_and_contract_columns(problem: go.Problem) -> None:
    files = render_result(fake_result(problem, robust=True), figures=True)
    assert {"schedule.csv", "baselines.csv", "scenarios.csv", "summary.json", "report.md"} <= set(files)
    figs = sorted(k for k in files if k.startswith("figures/"))
    assert figs == ["figures/control_power.png", "figures/control_power_theory.png", "figures/lift.png",
                    "figures/lift_effectiveness.png", "figures/limits.png", "figures/scenarios.png",
                    "figures/schedule.png"]
    for k in figs:
        assert files[k][:8] == b"\x89PNG\r\n\x1a\n"
    header = files["schedule.csv"].decode().splitlines()[0].split(",")
    assert tuple(header[:len(SCHEDULE_COLUMNS)]) == SCHEDULE_COLUMNS  # contract columns first, extras after
    base_header = tuple(files["baselines.csv"].decode().splitlines()[0].split(","))
    assert base_header[:len(BASELINE_COLUMNS)] == BASELINE_COLUMNS
    assert files["scenarios.csv"].decode().splitlines()[0].split(",")[0] == "scenario"


def test_bytes_are_deterministic(problem: go.Problem) -> None:
    """Two renders of the same result give identical bytes for every file, PNGs included."""
    a = render_result(fake_result(problem), figures=True)
    b = render_result(fake_result(problem), figures=True)
    assert a.keys() == b.keys()
    for k in a:
        assert a[k] == b[k], k


def test_summary_is_strict_json(problem: go.Problem) -> None:
    """inf (no divergence for e < 0) must not be written as the non-standard Infinity."""
    raw = render_result(fake_result(problem), figures=False)["summary.json"].decode()
    data = json.loads(raw, parse_constant=lambda c: pytest.fail(f"non-standard JSON constant {c}"))
    assert list(data) == sorted(data)
    assert data["lambda_divergence"] == "inf"
    assert data["gearing_reversal_free"] == pytest.approx(-6.686, abs=5e-4)  # paper text after Eq. 5
    assert data["gearing_rigid"] == pytest.approx(-11.45, abs=5e-3)  # paper, Fig. 4 text
    assert {g["gearing"] for g in data["gains"]} == {"0", "reversal-free", "rigid"}


def test_report_text(problem: go.Problem) -> None:
    md = render_result(fake_result(problem), figures=True)["report.md"].decode()
    assert md.startswith("# fake\n")
    for piece in ("## Derived numbers", "## Gains over the baselines", "-6.686", "-11.45", "0.8313",
                  "figures/lift_effectiveness.png", "excluded-divergence: 1"):
        assert piece in md, piece
    md_nofig = render_result(fake_result(problem), figures=False)["report.md"].decode()
    assert "figures/" not in md_nofig


def test_gains_against_own_gearing(problem: go.Problem) -> None:
    """The fake schedule *is* the rigid-gearing baseline, so its gain over it is 0 to round-off."""
    res = fake_result(problem)
    rows = {g.gearing: g for g in gain_rows(problem, res.schedule, res.baselines)}
    assert rows["rigid"].mean_gain_N == pytest.approx(0.0, abs=1e-9)
    assert rows["rigid"].points == len(res.schedule) - 1  # the excluded point does not count
    assert rows["0"].lambda_reversal == pytest.approx(0.8313, abs=1e-4)  # Eq. 7, r = 0
    assert rows["0"].mean_gain_N > 0


def test_first_reversal_interpolates() -> None:
    lam = np.array([0.0, 1.0, 2.0, 3.0])
    assert first_reversal(lam, np.array([1.0, 0.5, -0.5, -1.0])) == pytest.approx(1.5)
    assert math.isnan(first_reversal(lam, np.array([1.0, 2.0, 3.0, 4.0])))
    assert math.isnan(first_reversal(lam, np.array([np.nan] * 4)))


def test_derived_numbers_without_summary(problem: go.Problem) -> None:
    d = derived_numbers(problem, {})
    assert math.isinf(d.lambda_divergence)
    assert d.gearing_reversal_free == pytest.approx(-6.686, abs=5e-4)


def test_write_replaces_whole_folder(problem: go.Problem, tmp_path: Path) -> None:
    res = fake_result(problem)
    folder = write_result(res, tmp_path, figures=True)
    assert (folder / "figures" / "schedule.png").is_file()
    assert (folder / ".inputs-hash").is_file()
    write_result(res, tmp_path, figures=False)
    assert not (folder / "figures").exists(), "old files must not survive a rewrite"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fake"]


def test_failed_write_keeps_old_folder(problem: go.Problem, tmp_path: Path) -> None:
    """A write that fails half-way leaves the previous result untouched and no temporary folder."""
    folder = write_result(fake_result(problem), tmp_path, figures=False)
    before = (folder / "schedule.csv").read_bytes()
    with pytest.raises(TypeError):
        place_files({"schedule.csv": b"new", "broken.csv": "not bytes"}, tmp_path, "fake")  # type: ignore[dict-item]
    assert (folder / "schedule.csv").read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fake"]


def test_csv_float_format(problem: go.Problem) -> None:
    text = render_result(fake_result(problem), figures=False)["schedule.csv"].decode()
    frame = pd.read_csv(__import__("io").StringIO(text))
    assert frame["lambda"].iloc[0] == 0.1
    assert "\r" not in text
    # NaN cells (excluded point) are written empty
    assert text.splitlines()[-1].split(",")[SCHEDULE_COLUMNS.index("lift_N")] == ""


def test_gain_rows_match_a_pandas_merge(problem: go.Problem) -> None:
    """gain_rows (numpy, issue 13 item 12) against an independent inner merge on lambda, with the baseline
    rows shuffled and one schedule point not optimal: same points, means and minima (1e-12 N)."""
    res = fake_result(problem)
    sched = res.schedule.copy()
    sched.loc[sched.index[2], "status"] = "infeasible"
    base = res.baselines.sample(frac=1.0, random_state=3).reset_index(drop=True)
    rows = {g.gearing: g for g in gain_rows(problem, sched, base)}
    ok = sched[(sched["status"] == "optimal") & sched["lift_N"].notna()]
    for label, b in base.groupby("gearing"):
        m = ok.merge(b[["lambda", "lift_N"]].dropna(), on="lambda", suffixes=("_s", "_b"))
        diff = (m["lift_N_s"] - m["lift_N_b"]).to_numpy()
        assert rows[str(label)].points == diff.size == len(sched) - 2
        assert rows[str(label)].mean_gain_N == pytest.approx(diff.mean(), abs=1e-12)
        assert rows[str(label)].min_gain_N == pytest.approx(diff.min(), abs=1e-12)
