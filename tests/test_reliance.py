"""What a schedule relies on near its limits (model/reliance.py): the response of the flown commands under a q
error and under the paper's other derivative set, against the closed form of the rigid section."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

import gearing_opt as go
from gearing_opt.model.reliance import REPORTED_Q_ERROR, reliance
from gearing_opt.shell.output import result_tables

ROOT = Path(__file__).resolve().parent.parent
FILE = ROOT / "problems" / "paper-ec-0.06365.toml"


def _table2(column: str) -> dict[str, float]:
    """Table 2 of the paper from data/ (not through the package's reader)."""
    with open(ROOT / "data" / "table2_aero_derivatives.csv", newline="") as fh:
        return {row["derivative"]: float(row[column]) for row in csv.DictReader(fh)}


def _alpha_closed_form(d: dict[str, float], e_over_c: float, lam: np.ndarray, beta: np.ndarray,
                       gamma: np.ndarray) -> np.ndarray:
    """Rigid servos, C_m_alpha = 0 (docs/physics.md): k_alpha alpha = q S (e C_L + c C_m) solved for alpha."""
    num = (d["cl_beta"] * beta + d["cl_gamma"] * gamma) * e_over_c + d["cm_beta"] * beta + d["cm_gamma"] * gamma
    return lam * num / (1.0 - lam * e_over_c * d["cl_alpha"])


@pytest.fixture(scope="module")
def bare() -> go.Solution:
    """The shipped file without its q_margin (what the margin protects against)."""
    return go.solve(go.replace_problem(go.load_problem(FILE), limits={"q_margin": 0.0}))


def test_response_under_q_error_and_other_set_is_the_closed_form(bare: go.Solution) -> None:
    p = bare.problem
    rel = reliance(p, bare.schedule)
    assert rel is not None and not rel.q_error_stated and rel.q_error == REPORTED_Q_ERROR
    t = rel.table
    sched = bare.schedule.set_index("lambda").loc[t["lambda"]]
    b, g = np.radians(sched["beta_cmd_deg"].to_numpy()), np.radians(sched["gamma_cmd_deg"].to_numpy())
    lam, e, ec = t["lambda"].to_numpy(), rel.q_error, p.section.e_over_c
    num, exp = _table2("numerical_per_rad"), _table2("experimental_per_rad")
    lo, hi = (np.degrees(_alpha_closed_form(num, ec, lam * f, b, g)) for f in (1 - e, 1 + e))
    np.testing.assert_allclose(t["alpha_deg_q_error"], np.where(np.abs(hi) >= np.abs(lo), hi, lo), rtol=1e-9)
    alpha_x = _alpha_closed_form(exp, ec, lam, b, g)
    np.testing.assert_allclose(t["alpha_deg_other_set"], np.degrees(alpha_x), rtol=1e-9)
    np.testing.assert_allclose(t["le_incidence_deg_other_set"], np.degrees(alpha_x - g), rtol=1e-9, atol=1e-12)
    lift_x = lam * p.section.k_alpha / p.section.chord * (  # L = q S C_L, q S = lambda k_alpha / c
        exp["cl_alpha"] * alpha_x + exp["cl_beta"] * b + exp["cl_gamma"] * g)
    np.testing.assert_allclose(t["lift_N_other_set"], lift_x, rtol=1e-9)


def test_the_issues_numbers_near_divergence(bare: go.Solution) -> None:
    """Issue 19: at lambda 1.85 (0.8 lambda_DIV) the schedule flies alpha = 7.993 deg against 8; 1 % more q gives
    8.40 deg; with the experimental set it lifts 24.0 N instead of 32.0 N."""
    rel = reliance(bare.problem, bare.schedule)
    assert rel is not None
    row = rel.table[np.isclose(rel.table["lambda"], 1.85)].iloc[0]
    assert row["alpha_deg"] == pytest.approx(7.993, abs=5e-4)
    assert row["lift_N"] == pytest.approx(32.0, abs=0.05) and row["lift_N_other_set"] == pytest.approx(24.0, abs=0.05)
    # 2 % in q: beyond the 1 % figure (8.40), below the 3 % one (9.32)
    assert 8.40 < row["alpha_deg_q_error"] < 9.32
    w = rel.worst()
    assert w["quantities"]["alpha"]["q_error"]["points_over_limit"] > 0  # the fragility the margin removes


def test_with_the_stated_q_margin_no_limit_is_exceeded_over_it() -> None:
    res = go.solve(go.load_problem(FILE))
    assert res.problem.limits.q_margin == 0.02
    w = res.summary["reliance"]
    assert w["q_error_stated"] and w["q_error"] == 0.02 and w["other_set"] == "paper-experimental"
    for name, q in w["quantities"].items():
        if q["limit"] is not None:
            assert q["q_error"]["points_over_limit"] == 0, name
            assert abs(q["q_error"]["value"]) <= q["limit"] * (1 + 1e-4), name
    assert w["airspeed_error"] == pytest.approx(math.sqrt(1.02) - 1)
    tables = result_tables(res)
    assert len(tables["reliance.csv"]) == w["points"] > 0
    assert "reliance.csv" in res.tables  # the API's tables are the written ones


def test_report_shows_it_and_robust_or_nonlinear_have_none(tmp_path: Path) -> None:
    res = go.solve(go.load_problem(ROOT / "problems" / "paper-ec-m0.08595-compliant.toml"))
    res.write(tmp_path / "out")
    folder = next((tmp_path / "out").iterdir()) if not (tmp_path / "out" / "report.md").exists() else tmp_path / "out"
    report = (folder / "report.md").read_text()
    assert "## What the schedule relies on" in report and "no q_margin is stated" in report
    assert (folder / "reliance.csv").is_file()
    for name in ("robust-box.toml", "nonlinear-saturating.toml"):
        p = go.load_problem(ROOT / "problems" / name)
        assert "reliance" not in go.solve(p).summary, name


def test_compliant_servos_report_the_actual_deflections_they_let_through() -> None:
    """With compliant servos the actual deflection moves with q at a held command: the soft-servo problem's TE,
    held at its 10 deg limit, passes it under the q error (review finding: 10.06 deg at 2 % less q)."""
    res = go.solve(go.load_problem(ROOT / "problems" / "compliance-soft-servos.toml"))
    w = res.summary["reliance"]
    te = w["quantities"]["te_deflection"]
    assert te["limit"] == pytest.approx(10.0) and abs(te["nominal"]["value"]) <= 10.0 * (1 + 1e-9)
    assert abs(te["q_error"]["value"]) > 10.0 and te["q_error"]["points_over_limit"] >= 1
    t = res.tables["reliance.csv"]
    k = int(np.argmax(np.abs(t["beta_deg_q_error"].to_numpy())))
    lam = float(t["lambda"].iloc[k])
    row = res.schedule[np.isclose(res.schedule["lambda"], lam)].iloc[0]
    worst = max((go.static_response(res.problem, lam * f, math.radians(row["beta_cmd_deg"]),
                                    math.radians(row["gamma_cmd_deg"])) for f in (0.98, 1.02)),
                key=lambda r: abs(float(r.beta)))
    assert math.degrees(float(worst.beta)) == pytest.approx(te["q_error"]["value"], rel=1e-9)
    rigid = go.solve(go.load_problem(FILE)).summary["reliance"]["quantities"]
    assert "te_deflection" not in rigid and "alpha" in rigid
