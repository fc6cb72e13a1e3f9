"""The cost-of-continuity wording follows the file (third review): the rate key the file uses, min-effort's cost
in LE deflection (its lift is held at the target), no "refine the grid" advice (refining raised s*), (1 - s*)
printed with the digits a small s* needs, and no "no point is sacrificed" at a large s*.

Guards against: an objective-min-effort report saying the schedule is "deflection rate limited
(`deflection_rate_deg`)" and "gives up -1.6e-09 N of lift" when the file sets `rate_limit` and holds the lift;
"(1 - s*) = 1" for s* = 6.8e-6; "No point is sacrificed to the total" at s* = 0.44.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np

import gearing_opt as go
from gearing_opt.report.validity import one_minus, shortfall_sentence

from .conftest import PROBLEMS


def _min_effort(rate_limit: float | None) -> go.Result:
    d = tomllib.loads((PROBLEMS / "objective-min-effort.toml").read_text())
    if rate_limit is None:
        d["schedule"].pop("rate_limit")
    else:
        d["schedule"]["rate_limit"] = rate_limit
    return go.solve(go.problem_from_dict(d))


def test_min_effort_rate_cost_is_the_le_deflection_a_separate_solve_without_the_rate_needs(tmp_path: Path) -> None:
    """rate_limit = 2 per unit lambda binds; the LE deflection it adds equals the difference to the same problem
    solved again without rate_limit (an independent solve), and the report names `rate_limit`, not
    `deflection_rate_deg`."""
    tight, free = _min_effort(2.0), _min_effort(None)
    g1 = np.abs(tight.schedule["gamma_deg"].to_numpy(float))
    g2 = np.abs(free.schedule["gamma_deg"].to_numpy(float))
    ok = np.isfinite(g1) & np.isfinite(g2)
    cost = tight.summary["rate_cost"]
    assert cost["total_effort_added_deg"] > 1.0  # the rate binds
    assert np.isclose(cost["total_effort_added_deg"], np.sum(g1[ok] - g2[ok]), rtol=1e-5, atol=1e-6)
    assert np.isclose(cost["max_effort_added_deg"], np.max(g1[ok] - g2[ok]), rtol=1e-5, atol=1e-6)
    # the lift is held: the rate costs no lift beyond the solver's tolerance at any point
    lift_gap = (tight.schedule["pointwise_lift_N"] - tight.schedule["lift_N"]).to_numpy(float)
    assert np.nanmax(lift_gap) < 1e-6
    report = (tight.write(tmp_path / "out", figures=False) / "report.md").read_text()
    section = report[report.index("## Cost of continuity"):]
    section = section[:section.index("\n## ") if "\n## " in section else None]
    assert "`rate_limit` = 2 per unit lambda on r" in section and "deflection_rate_deg" not in section
    assert "more |LE deflection| in total" in section and "gives up no lift" in section
    assert "lift at least the target where reachable" in section
    assert "-1." not in section and "e-09" not in section


def test_one_minus_keeps_the_digits_of_a_small_shortfall() -> None:
    assert one_minus(6.8e-6) == "1 - 6.8e-06"
    assert one_minus(1.02e-4) == "1 - 0.000102" and one_minus(1.06e-4) == "1 - 0.000106"
    assert one_minus(0.0693) == "0.9307"
    assert one_minus(0.0) == "1"


def test_the_guard_sentence_neither_oversells_nor_advises_a_finer_grid() -> None:
    small = shortfall_sentence({"continuity_shortfall": 6.8e-6}, "lambda = 0.5")
    assert "(1 - s*) = 1 - 6.8e-06" in small and small.startswith("Every point reaches")
    large = shortfall_sentence({"continuity_shortfall": 0.44}, "lambda = 0.5")
    assert "sacrificed" not in large and "(1 - s*) = 0.56" in large and large.startswith("Every point")
    weak = shortfall_sentence({"continuity_shortfall": 0.6, "deflection_rate_deg": 100.0}, "lambda = 0.5")
    assert weak.startswith("**Warning:** every point reaches at least (1 - s*) = 0.4")
    assert "refine the grid" not in weak and "loosen the rate" in weak
    # without a rate in the file the advice does not name one
    no_rate = shortfall_sentence({"continuity_shortfall": 0.6}, "lambda = 0.5")
    assert "loosen the rate" not in no_rate and "between-point limits alone" in no_rate
    assert "refine" not in small + large
    # the airspeed error is claimed only where the file sets q_margin
    assert "airspeed" not in small and "q_margin" not in small
    with_qm = shortfall_sentence({"continuity_shortfall": 0.05, "q_margin": 0.02}, "lambda = 0.5")
    assert "its limits at the point and across q (1 +/- q_margin 0.02)" in with_qm
