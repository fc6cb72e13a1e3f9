"""Flutter exclusion and the valid range (issue 9 item 6, optimiser side).

Guards against: points above the flutter margin solved and reported optimal, the margin applied to the
wrong side, a summary that hides why the schedule ends, and a second reader of ``[limits] flutter_lambda``.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

import gearing_opt as go
from gearing_opt.optimise.margin import flutter_limit, valid_range

from .conftest import PROBLEMS, make_problem

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("objective,extra", [("max-lift", {}), ("max-control-power", {"te_deflection_deg": 5.0}),
                                             ("min-effort", {"te_deflection_deg": 5.0}),
                                             ("robust-max-lift", {"scenarios": ["paper-numerical",
                                                                                "paper-experimental"]})])
def test_points_above_the_flutter_margin_are_excluded(objective: str, extra: dict) -> None:
    """lambda_F = 1.0, margin 0.15: exactly the points with lambda > 0.85 are excluded-flutter (NaN response),
    the others solved; the summary names lambda_F, its source and the valid range ending by the flutter margin."""
    p = make_problem(limits={"flutter_lambda": 1.0}, schedule={"lambda": [0.1, 1.2], "points": 12,
                                                                 "objective": objective, **extra})
    res = go.solve(p)
    sch = res.schedule
    lam = sch["lambda"].to_numpy()
    above = lam > 0.85
    assert np.array_equal(sch["status"].to_numpy() == "excluded-flutter", above)
    assert sch.loc[above, "lift_N"].isna().all()
    assert not sch.loc[~above, "status"].str.startswith("excluded").any()
    s = res.summary
    assert s["lambda_flutter"] == 1.0 and s["flutter_source"] == "[limits] flutter_lambda"
    vr = s["valid_range"]
    assert vr["ends_by"] == "flutter-margin"
    assert vr["lambda_high"] == pytest.approx(lam[~above].max()) and vr["lambda_low"] == pytest.approx(lam[0])
    assert s["status_counts"]["excluded-flutter"] == int(above.sum())


def test_nonlinear_path_excludes_flutter_points_too() -> None:
    p = make_problem(limits={"flutter_lambda": 1.0, "flutter_margin": 0.35},
                     schedule={"lambda": [0.1, 1.0], "points": 4, "solver": "nonlinear"})
    sch = go.solve(p).schedule
    assert list(sch["status"]) == ["optimal", "optimal", "excluded-flutter", "excluded-flutter"]


def test_without_a_flutter_point_the_range_ends_at_the_grid_or_divergence() -> None:
    p = make_problem(schedule={"lambda": [0.1, 1.2], "points": 5})
    s = go.solve(p).summary
    assert math.isinf(s["lambda_flutter"]) and s["flutter_source"] == ""
    assert s["valid_range"] == {"lambda_low": 0.1, "lambda_high": 1.2, "ends_by": "last-grid-point"}
    pp = go.load_problem(PROBLEMS / "paper-ec-0.06365.toml")  # divergence at 2.325, 20 % margin
    assert go.solve(pp).summary["valid_range"]["ends_by"] == "divergence-margin"


def test_valid_range_all_excluded() -> None:
    assert valid_range(np.array([1.0, 2.0]), ["excluded-flutter", "excluded-divergence"]) == {
        "lambda_low": None, "lambda_high": None, "ends_by": "flutter-margin"}


@pytest.mark.parametrize("name,lam_f", [("paper-ec-m0.08595", 1.145), ("paper-ec-0", 1.275),
                                        ("paper-ec-0.06365", None)])
def test_paper_problems_carry_the_papers_flutter_points(name: str, lam_f: float | None) -> None:
    """Paper, section "Results": lambda_FLUT = 1.145 (e/c = -0.08595) and 1.275 (e/c = 0); none for
    e/c = 0.06365 ("divergence is the limiting case"). The description states the source."""
    p = go.load_problem(PROBLEMS / f"{name}.toml")
    got, _ = flutter_limit(p)
    if lam_f is None:
        assert math.isinf(got)
    else:
        assert got == lam_f and str(lam_f) in p.description and "flutter" in p.description.lower()


def test_flutter_lambda_has_one_reader() -> None:
    """``limits.flutter_lambda`` is read in optimise/margin.py only (a computed flutter point will enter there)."""
    hits = [f for f in (ROOT / "gearing_opt").rglob("*.py")
            if re.search(r"limits\.flutter_lambda", f.read_text()) and f != ROOT / "gearing_opt" / "files" / "section.py"]
    assert [h.name for h in hits] == ["margin.py"]
