"""One report and one summary schema for every kind (issue 18 part 4): report.md opens with the headline table
(report/headline.py) and at most ~80 words of prose; summary.json's ``headline`` and ``continuity`` have the same
keys for a te/le section, a ``[[surface]]`` section and a wing.

The gains and binding limits are recomputed here from the written schedule.csv and baselines.csv (an independent
reading of the files, not of the report code); the continuity entry must agree with each kind's own keys.
Guards against: three report layouts drifting apart again, headline numbers that disagree with the tables,
key names or units that change by kind.
"""

from __future__ import annotations

import io
import json
import math
import re
from functools import lru_cache

import numpy as np
import pandas as pd
import pytest

from gearing_opt.shell.dispatch import load_any, render_any, solve_any
from gearing_opt.report.wing import wing_headline, wing_summary
from gearing_opt.report.headline import headline_markdown

from .conftest import PROBLEMS

#: (problem, schedule variable, its unit, the objective column the gains compare, the baselines' label column)
KINDS = [("paper-ec-m0.08595", "lambda", "-", "lift_N", "gearing"),
         ("three-surfaces", "lambda", "-", "lift_N", "baseline"),
         ("wing-uniform-aileron-le", "dynamic_pressure_Pa", "Pa", "roll_moment_Nm", "baseline")]


@lru_cache(maxsize=None)
def _files(name: str) -> dict[str, bytes]:
    return render_any(solve_any(load_any(PROBLEMS / f"{name}.toml")), figures=False)


def _summary(name: str) -> dict:  # type: ignore[type-arg]
    return json.loads(_files(name)["summary.json"])  # type: ignore[no-any-return]


def _csv(name: str, f: str) -> pd.DataFrame:
    return pd.read_csv(io.BytesIO(_files(name)[f]))


def test_same_headline_and_continuity_keys_for_every_kind() -> None:
    heads = [_summary(k[0])["headline"] for k in KINDS]
    conts = [_summary(k[0])["continuity"] for k in KINDS]
    assert all(set(h) == set(heads[0]) for h in heads)
    assert {"valid_range", "divergence", "flutter", "reversal_reference", "gain_min", "gain_max", "binding_limits",
            "continuity_shortfall", "rate_cost"} <= set(heads[0])
    assert all(set(c) == set(conts[0]) for c in conts)
    for (name, var, unit, *_), h, c in zip(KINDS, heads, conts):
        for key, entry in h.items():
            if key != "schedule":
                assert entry["variable"] == var and entry["unit"] == unit, (name, key)
        assert c["variable"] == var and c["unit"] == unit


@pytest.mark.parametrize("name, var, unit, column, label", KINDS)
def test_gains_agree_with_the_written_tables(name: str, var: str, unit: str, column: str, label: str) -> None:
    """gain_min / gain_max by baseline = the least / largest schedule - baseline difference of the objective
    column at the points where the schedule is optimal, read from schedule.csv and baselines.csv (written with 10
    significant digits, so a difference agrees to ~1e-10 of the column's scale)."""
    sched, base = _csv(name, "schedule.csv"), _csv(name, "baselines.csv")
    tol = 1e-9 * float(np.nanmax(np.abs(sched[column])))
    head = _summary(name)["headline"]
    ok = sched[sched["status"] == "optimal"].set_index(var)[column]
    lows, highs = {}, {}
    for b, rows in base.groupby(label, sort=False):
        d = (ok - rows.set_index(var)[column]).dropna()
        lows[str(b)], highs[str(b)] = (d.min(), d.idxmin()), (d.max(), d.idxmax())
    by_min, by_max = head["gain_min"]["by_baseline"], head["gain_max"]["by_baseline"]
    assert set(by_min) == set(lows)
    for b in lows:
        assert by_min[b]["value"] == pytest.approx(lows[b][0], rel=1e-8, abs=tol)
        assert by_min[b]["at"] == pytest.approx(lows[b][1], rel=1e-9)
        assert by_max[b]["value"] == pytest.approx(highs[b][0], rel=1e-8, abs=tol)
    assert head["gain_min"]["value"] == pytest.approx(min(v for v, _ in lows.values()), rel=1e-8, abs=tol)
    assert head["gain_max"]["value"] == pytest.approx(max(v for v, _ in highs.values()), rel=1e-8)


@pytest.mark.parametrize("name, var, unit, column, label", KINDS)
def test_binding_limits_count_the_active_constraints(name: str, var: str, unit: str, column: str,
                                                     label: str) -> None:
    sched = _csv(name, "schedule.csv")
    count: dict[str, list[float]] = {}
    for x, a in zip(sched[var], sched["active_constraints"].fillna("")):
        for n in filter(None, str(a).split(";")):
            count.setdefault(n, []).append(float(x))
    got = _summary(name)["headline"]["binding_limits"]["limits"]
    assert set(got) == set(count) and count
    for n, xs in count.items():
        assert got[n]["points"] == len(xs)
        assert got[n]["first"] == pytest.approx(min(xs), rel=1e-9)
        assert got[n]["last"] == pytest.approx(max(xs), rel=1e-9)


@pytest.mark.parametrize("name, own_at", [("paper-ec-m0.08595", "continuity_shortfall_lambda"),
                                          ("three-surfaces", "continuity_shortfall_lambda"),
                                          ("wing-uniform-aileron-le", "continuity_shortfall_dynamic_pressure_Pa")])
def test_continuity_entry_restates_each_kinds_own_keys(name: str, own_at: str) -> None:
    s = _summary(name)
    c = s["continuity"]
    assert c["shortfall"] == s["continuity_shortfall"] and c["shortfall_at"] == s[own_at]
    assert c["between_points"] == s["between_points"] and c["max_violation"] == s["between_points_max_violation"]
    own = s["rate_cost"]
    assert c["rate_cost"]["total"] == own.get("total_lift_given_up_N", own.get("total_given_up"))
    rate = s.get("deflection_rate_deg", s.get("deflection_rate_deg_per_kPa"))
    per_unit = 1.0 if c["unit"] == "-" else 1e-3  # deg per kPa -> deg per Pa
    assert c["deflection_rate_deg_per_unit"] == pytest.approx(rate * per_unit, rel=1e-12)
    assert s["headline"]["continuity_shortfall"]["value"] == s["continuity_shortfall"]


@pytest.mark.parametrize("name", [k[0] for k in KINDS])
def test_first_screen_is_the_table_and_at_most_80_words(name: str) -> None:
    md = _files(name)["report.md"].decode()
    title, table, prose, rest = md.split("\n\n", 3)
    assert title == f"# {name}" and rest.startswith("## Validity")
    rows = table.splitlines()
    assert rows[0] == "| figure | value | where / why |"
    labels = [r.split("|")[1].strip() for r in rows[2:]]
    for start in ("valid range", "divergence", "flutter", "reversal of", "gain over", "binding limits",
                  "continuity shortfall s* [-]", "rate cost"):
        assert any(lab.startswith(start) for lab in labels), start
    unit = "[Pa]" if name.startswith("wing") else "[-]"
    assert all(unit in lab for lab in labels if lab.split(",")[0] in ("valid range", "divergence", "flutter"))
    assert len(re.findall(r"\S+", prose)) <= 80


def test_the_flutter_row_reads_a_wing_flutter_point_when_the_summary_has_one() -> None:
    """q_F from ``q_flutter_Pa`` (blank 'unknown' without): 15 % margin on q_F = 5000 Pa puts the limit at 4250 Pa,
    below the shipped range's last point (6500 Pa), so the row says those points are static predictions only."""
    res = solve_any(load_any(PROBLEMS / "wing-uniform-aileron-le.toml"))
    core = {k: v for k, v in wing_summary(res).items() if k not in ("headline", "continuity")}  # type: ignore[union-attr]
    plain = "\n".join(headline_markdown(wing_headline(res, core)))  # type: ignore[arg-type]
    assert "| flutter, q_F [Pa] | unknown |" in plain
    given = "\n".join(headline_markdown(wing_headline(res, {**core, "q_flutter_Pa": 5000.0, "flutter_margin": 0.15,  # type: ignore[arg-type]
                                                              "flutter_source": "test"})))
    row = next(r for r in given.splitlines() if r.startswith("| flutter, q_F [Pa]"))
    assert "| 5000 |" in row and "4250 Pa are static predictions only" in row
    assert math.isclose(0.85 * 5000.0, 4250.0) and np.isfinite(res.divergence_pressure)
