"""report.md findings of issue 9 (items 6, 7, 9): the first screen (the headline table, issue 18) states where
the schedule is valid and why it ends there; shadow prices of the binding limits as a table; the lift given up for continuity; the
effective-divergence row says what it is (robust-box: the smallest over the box scenarios, rigid servos).

Guards against: a report that oversells its range (every point "optimal" past a flutter point nobody
mentions), a row labelled "compliant servos" that is a minimum over rigid-servo scenarios, and the
shadow prices left as nested lists in summary.json only.
"""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest

import gearing_opt as go
from gearing_opt.shell.output import render_result
from gearing_opt.report.validity import valid_range

from ._cli_helpers import fake_result, good_toml, write
from .conftest import PROBLEMS


def _md(res: object) -> str:
    return render_result(res, figures=False)["report.md"].decode()  # type: ignore[arg-type]


def _first_paragraph(md: str) -> str:
    """The first screen (headline table and prose) and the Validity section: everything before the second heading."""
    return "\n## ".join(md.split("\n## ")[:2])


@pytest.fixture(scope="module")
def paper_p() -> go.Result:
    return go.solve(go.load_problem(PROBLEMS / "paper-ec-0.06365.toml"))


def test_first_paragraph_divergence_margin(paper_p: go.Result) -> None:
    """e/c = 0.06365: valid to the last point whose lambda (1 + q_margin) is below (1 - 0.2) x 2.325 = 1.86
    (paper's lambda_DIV), ended by the divergence margin; flutter unknown is said, not hidden."""
    para = _first_paragraph(_md(paper_p))
    assert "\n| valid range, lambda [-] | 0.05 to " in para
    lam = paper_p.schedule["lambda"].to_numpy()
    last = lam[lam * (1 + paper_p.problem.limits.q_margin) <= 0.8 * 2.325].max()
    assert f"to {last:.4g}" in para and "divergence margin" in para and "1.86" in para
    assert "| flutter, lambda_F [-] | unknown |" in para and "Flutter is unknown" in para


def test_first_paragraph_flutter_past_the_margin(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """With lambda_F = 1.145 (paper, e/c = -0.08595) in the summary and points left above (1 - 0.15) x 1.145
    = 0.973 (a solver that did not exclude them), the paragraph names lambda_F and flags those points."""
    p = go.load_problem(write(tmp_path / "f.toml", good_toml("f", points=9)))
    res = fake_result(p)
    res = dataclasses.replace(res, summary={**res.summary, "lambda_flutter": 1.145, "flutter_source": "paper"})
    para = _first_paragraph(_md(res))
    assert "| flutter, lambda_F [-] | 1.145 | paper;" in para
    assert "0.973" in para and "static predictions only" in para


@pytest.mark.parametrize("next_status, ends", [("excluded-flutter", "flutter margin"),
                                               ("excluded-divergence", "divergence margin"),
                                               ("infeasible", "infeasible")])
def test_valid_range_from_statuses(tmp_path, next_status: str, ends: str) -> None:  # type: ignore[no-untyped-def]
    p = go.load_problem(write(tmp_path / "v.toml", good_toml("v", points=9)))
    res = fake_result(p)
    sched = res.schedule.copy()
    sched.loc[sched.index[-3:], "status"] = next_status
    vr = valid_range(sched, {})
    assert vr.lambda_high == pytest.approx(sched["lambda"].iloc[-4])
    para = _first_paragraph(_md(dataclasses.replace(res, schedule=sched)))
    assert ends in para, para


def test_valid_range_from_summary_wins(tmp_path) -> None:  # type: ignore[no-untyped-def]
    p = go.load_problem(write(tmp_path / "s.toml", good_toml("s", points=9)))
    res = fake_result(p)
    summary = {**res.summary, "valid_range": {"lambda_low": 0.1, "lambda_high": 0.9, "ends_by": "flutter-margin"},
               "lambda_flutter": 1.145, "flutter_source": "paper, Fig. 9", "between_points_max_violation": 2e-4}
    para = _first_paragraph(_md(dataclasses.replace(res, summary=summary)))
    assert "| valid range, lambda [-] | 0.1 to 0.9 |" in para and "flutter margin" in para
    assert "| 1.145 | paper, Fig. 9" in para
    assert "largest limit violation is 0.0002 (relative to the limit)" in para


def test_robust_box_effective_divergence_row() -> None:
    """robust-box: the row is the smallest lambda_DIV over the 32 box vertices with rigid servos, which for
    rigid servos is Eq. 9 (c/e)/C_l_alpha at the vertex of largest C_l_alpha; labelled so."""
    p = go.load_problem(PROBLEMS / "robust-box.toml")
    res = go.solve(p)
    md = _md(res)
    expect = min(go.lambda_divergence(d, p.section.e_over_c) for _, d in p.scenario_derivatives)
    row = next(line for line in md.splitlines() if line.startswith("| divergence, lambda_DIV [-]"))
    assert "effective: smallest over the 32 scenarios, rigid servos" in row
    value = float(row.split("|")[2])
    assert value == pytest.approx(expect, rel=5e-4)  # printed to 4 significant digits
    assert "compliant servos" not in row


def test_shadow_price_table(paper_p: go.Result) -> None:
    """Each binding limit of summary["shadow_prices"] is a row: points binding, mean/min/max of the values
    where it binds (recomputed here from the summary's per-point lists) in N per deg."""
    md = _md(paper_p)
    assert "## What binds and what it costs" in md
    prices = paper_p.summary["shadow_prices"]
    assert prices
    for name, entry in prices.items():
        v = np.array([np.nan if x is None else x for x in entry["values"]], dtype=float)
        v = v[np.isfinite(v)]
        row = next(line for line in md.splitlines() if line.startswith(f"| `{name}` |"))
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert cells[1] == entry["unit"] == "N per deg"
        assert int(cells[2]) == v.size
        for cell, value in zip(cells[4:7], (v.mean(), v.min(), v.max())):
            assert float(cell) == pytest.approx(value, rel=5e-4, abs=1e-12)


def test_rate_cost_stated(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """With rate rows: the total and largest lift given up and, per point, pointwise_lift_N - lift_N."""
    p = go.load_problem(write(tmp_path / "r.toml", good_toml("r", points=9)))
    res = fake_result(p)
    sched = res.schedule.copy()
    given = np.linspace(0.0, 0.4, len(sched))
    given[1], given[2] = 1e-7, -2e-6  # solver noise between the two LPs: not listed as a cost
    sched["pointwise_lift_N"] = sched["lift_N"] + given
    ok = (sched["status"] == "optimal").to_numpy()
    total = float(given[ok].sum())
    summary = {**res.summary, "rate_cost": {"total_lift_given_up_N": total, "max_lift_given_up_N": float(given[ok].max()),
                                            "lambda_at_max": float(sched["lambda"][ok].max())}}
    md = _md(dataclasses.replace(res, schedule=sched, summary=summary))
    assert "## Cost of continuity" in md
    assert f"gives up {total:.4g} N of lift in total" in md
    table = md.split("## Cost of continuity")[1].split("\n\n")[3]
    rows = [line.strip("|").split("|") for line in table.splitlines()[2:]]
    got = [(float(a), float(b)) for a, b in rows]
    floor = 1e-5 * float(np.nanmax(np.abs(sched["lift_N"])))
    expect = [(lam, g) for lam, g in zip(sched["lambda"][ok], given[ok]) if g > floor]
    assert len(got) == len(expect)
    for (la, ga), (le, ge) in zip(got, expect):
        assert la == pytest.approx(le, rel=5e-4) and ga == pytest.approx(ge, rel=5e-4)


def test_gains_table_says_stick_reversed(paper_p: go.Result) -> None:
    """The r = 0 row: 'stick reversed from' = the first grid lambda above lambda_REV = 0.8313 (Eq. 7)."""
    md = _md(paper_p)
    row = next(line for line in md.splitlines() if line.startswith("| 0 | 0 |"))
    lam = paper_p.schedule["lambda"].to_numpy()
    first = lam[lam > go.lambda_reversal(paper_p.problem.derivatives, 0.0)].min()
    assert re.search(rf"\| {first:.4g} \|", row), row
    assert math.isfinite(first)


def test_inertia_without_flutter_says_none_found() -> None:
    """Defect: with an [inertia] table whose p-k analysis finds no flutter (c.g. on the elastic axis,
    S_alpha = 0) the report said "Flutter: unknown ... no flutter point is given"; it follows the
    summary's flutter_source now: none found, up to the searched lambda (0.01 to max(3, 2 x 1.3) = 3)."""
    p = go.replace_problem(go.load_problem(PROBLEMS / "flutter-paper-ec-m0.08595.toml"),
                           inertia={"static_moment_kg_m": 0.0})
    res = go.solve(p)
    assert math.isinf(res.summary["lambda_flutter"])
    assert res.summary["flutter_source"] == "computed from [inertia]: no flutter found"
    md = _md(res)
    para = _first_paragraph(md)
    assert "Flutter: unknown" not in para and "no flutter point is given" not in para
    assert "| flutter, lambda_F [-] | none found | none found by the p-k analysis of `[inertia]`" in para
    assert "lambda = 0.01 to 3" in para
    row = next(line for line in md.splitlines() if line.startswith("| flutter, lambda_F [-]"))
    assert "none found" in row and "unknown" not in row
