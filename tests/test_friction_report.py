"""Issue 11 item 4: the friction dead band in the schedule and the report, and the computed flutter point in
the report of a problem with [inertia]."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import gearing_opt as go

ROOT = Path(__file__).resolve().parents[1]
FLUTTER_FILE = ROOT / "problems" / "flutter-paper-ec-m0.08595.toml"
G = 9.80665


@pytest.fixture(scope="module")
def problem() -> go.Problem:
    """The shipped flutter problem opted in to the damped flutter point (1.145, the paper's), the file itself
    taking the conservative undamped 0.706."""
    return go.replace_problem(go.load_problem(FLUTTER_FILE), inertia={"flutter_with_damping": True})


def test_without_pitch_friction_the_hidden_lift_is_the_plunge_friction_force(problem: go.Problem) -> None:
    """Statics: the plunge spring alone carries a plunge force (a static plunge changes no angle), so with pitch
    friction off the measured lift k_h h can be off by exactly the plunge friction force mu_h m g at every lambda."""
    p = go.replace_problem(problem, inertia={"pitch_friction": 0.0})
    res = go.solve(p)
    s = res.schedule[res.schedule["status"] == "optimal"]
    assert len(s) > 5
    expected = 0.02524 * 12.387 * G  # Table 1 mu_h, the file's plunge mass
    np.testing.assert_allclose(s["friction_hidden_lift_N"].to_numpy(float), expected, rtol=1e-9)
    travel_deg = 10.0  # the file's [limits] te_deflection_deg: the full-stick travel of every control-power curve
    np.testing.assert_allclose(s["friction_hidden_lift_N_per_deg"].to_numpy(float), expected / travel_deg, rtol=1e-9)


def test_masked_points_are_those_whose_lift_the_band_can_hide(problem: go.Problem) -> None:
    """Friction scaled down 4x: the low-q points (small lift) are masked and the others are not; a point is
    masked exactly where its control power (lift per degree of the full-stick travel) is below the hidden lift per
    degree of that travel, i.e. where its lift is below the hidden lift."""
    p = go.replace_problem(problem, inertia={"plunge_friction": 0.02524 / 4, "pitch_friction": 0.01253 / 4})
    res = go.solve(p)
    s = res.schedule
    ok = s["status"] == "optimal"
    cp = s.loc[ok, "control_power_N_per_deg"].abs()
    np.testing.assert_array_equal(cp < s.loc[ok, "friction_hidden_lift_N_per_deg"],
                                  s.loc[ok, "lift_N"].abs() < s.loc[ok, "friction_hidden_lift_N"])
    masked = s.loc[ok, "friction_masked"].to_numpy(float)
    np.testing.assert_array_equal(masked, (cp < s.loc[ok, "friction_hidden_lift_N_per_deg"]).to_numpy(float))
    assert 0 < masked.sum() < ok.sum()
    lam = s.loc[ok, "lambda"].to_numpy(float)
    assert lam[masked == 1].max() < lam[masked == 0].min()  # masked at low q only
    band = res.summary["friction_band"]
    assert band["points_masked"] == int(masked.sum())
    assert band["lambda_masked"] == [lam[masked == 1].min(), lam[masked == 1].max()]
    assert band["plunge_friction_force_N"] == pytest.approx(0.02524 / 4 * 12.387 * G, rel=1e-12)
    # excluded points have no band
    assert s.loc[~ok, "friction_masked"].isna().all()


def test_report_shows_flutter_point_and_friction_section(problem: go.Problem, tmp_path: Path) -> None:
    res = go.solve(problem)
    assert res.summary["flutter_source"].startswith("computed from [inertia]")
    fl = go.flutter(problem)
    assert fl.found and res.summary["lambda_flutter"] == pytest.approx(fl.lambda_, rel=1e-9)
    assert abs(fl.lambda_ - 1.145) < 0.01  # the paper's prediction the file's inertias were fitted to
    lam = res.schedule["lambda"].to_numpy(float)
    excluded = res.schedule["status"] == "excluded-flutter"
    np.testing.assert_array_equal(excluded.to_numpy(), lam > 0.85 * fl.lambda_)
    out = res.write(tmp_path, figures=False)
    text = (out / "report.md").read_text()
    assert "| flutter, lambda_F [-] | 1.145 | computed from [inertia]" in text
    assert "## Friction (static measurements)" in text
    n_ok = int((res.schedule["status"] == "optimal").sum())
    n_masked = res.summary["friction_band"]["points_masked"]
    assert f"{n_masked} of {n_ok} scheduled points" in text
    csv = pd.read_csv(out / "schedule.csv")
    cols = list(csv.columns)  # together, after the schedule's own columns (the per-surface te_*/le_* follow)
    k = cols.index("friction_hidden_lift_N")
    assert cols[k:k + 3] == ["friction_hidden_lift_N", "friction_hidden_lift_N_per_deg", "friction_masked"]
    assert cols.index("lift_N") < k < cols.index("te_deg")


def test_no_friction_columns_without_inertia() -> None:
    res = go.solve(go.load_problem(ROOT / "problems" / "paper-ec-m0.08595.toml"))
    assert "friction_masked" not in res.schedule.columns
    assert "friction_band" not in res.summary
    assert math.isfinite(res.summary["lambda_flutter"])  # from [limits] flutter_lambda
