"""Continuous wing schedules: deflection rate per kPa, limits between points and under an airspeed error.

What these tests guard against:

- a wing schedule that breaks a limit between grid points or under the airspeed error: the solved commands
  interpolated here (39 interior samples per interval, linear in q) and 41 points across each point's q-margin
  range, evaluated by ``system.response``: every limit holds to 1e-3 relative, and the reported
  ``between_points_max_violation`` equals this test's own on the package's check grid (24 per interval);
- rate rows that do not hold: |delta_s(i+1) - delta_s(i)| <= rate (q_i+1 - q_i) (1 + 1e-7), rate in rad per Pa
  from ``deflection_rate_deg_per_kPa``, for every surface (min-effort's held reference stays held) and interval;
- the shipped wing problems still jumping between neighbouring points (pointwise 35-39 deg steps);
- min-load with continuity (its own joint HiGHS LP): the same two checks, the roll target, and a total |root
  bending| no smaller than the pointwise optimum's (which is a lower bound of any schedule);
- reports that keep the pointwise note with continuity on, or drop it without;
- bad values of the new keys accepted, or reported without the file, key and value.
"""

from __future__ import annotations

import io
import json
import math
import tomllib
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

from gearing_opt.optimise.wing.schedule import WingResult, solve_wing
from gearing_opt.report.wing import render_wing_result
from gearing_opt.files.schema import ProblemError
from gearing_opt.wing.builder import wing_system
from gearing_opt.files.wing import load_wing_problem, wing_problem_from_dict

from ._cli_helpers import ROOT
from .test_surfaces_continuity import dense_violation, intervals

SHIPPED = sorted((ROOT / "problems").glob("wing-*.toml"))
UNIFORM = ROOT / "problems" / "wing-uniform-aileron-le.toml"


@lru_cache(maxsize=None)
def shipped(name: str) -> WingResult:
    return solve_wing(load_wing_problem(ROOT / "problems" / f"{name}.toml"))


def variant(path: Path, **schedule: Any) -> WingResult:
    """The file with ``schedule`` keys replaced (None: removed) and ``limits`` from a ``limits`` dict."""
    data = tomllib.loads(path.read_text())
    lim = schedule.pop("limits", {})
    for k, v in schedule.items():
        if v is None:
            data["schedule"].pop(k, None)
        else:
            data["schedule"][k] = v
    data.setdefault("limits", {}).update(lim)
    return solve_wing(wing_problem_from_dict(data, file=str(path), path=path))


def check_continuity(res: WingResult) -> None:
    """(b) limits between points and under the q margin by system.response; (c) the rate rows."""
    p, s = res.problem, res.schedule
    ok = [st in ("optimal", "target-unreachable") for st in s.status_values()]
    assert sum(ok) >= 5
    u = np.where(np.array(ok)[:, None], s.commands, np.nan)
    system = wing_system(p.model)
    assert dense_violation(system, p.q, u, p.limits, p.q_margin, per_interval=40) <= 1e-3
    ours = dense_violation(system, p.q, u, p.limits, p.q_margin, per_interval=24)
    assert s.between_max_violation is not None
    assert s.between_max_violation == pytest.approx(ours, rel=1e-6, abs=1e-9)
    if p.deflection_rate is None:
        return
    pairs = intervals((), u)
    assert pairs.size >= 4
    dq = p.q[pairs + 1] - p.q[pairs]
    for n in p.model.names:
        d = s.output(n)
        if p.objective == "min-effort" and n == p.reference:
            np.testing.assert_allclose(d[np.isfinite(d)], p.held, rtol=1e-7)
            continue
        assert np.all(np.abs(d[pairs + 1] - d[pairs]) <= p.deflection_rate * dq * (1 + 1e-7) + 1e-12), n


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_wings_are_continuous(path: Path) -> None:
    res = shipped(path.stem)
    assert res.problem.deflection_rate == pytest.approx(math.radians(20.0) / 1000.0)
    check_continuity(res)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_wings_with_a_q_margin(path: Path) -> None:
    check_continuity(variant(path, limits={"q_margin": 0.04}))


def largest_step_deg(res: WingResult) -> float:
    u = res.schedule.commands
    pairs = intervals((), u)
    return max(float(np.max(np.abs(np.diff(np.degrees(res.schedule.output(n)))[pairs])))
               for n in res.problem.model.names)


# (swept: 32.6 deg pointwise with the LE surfaces held to 12 deg at the nose; 35.4 deg without that limit)
@pytest.mark.parametrize("name,jump", [("wing-uniform-aileron-le", 38.0), ("wing-tapered-swept-5-surfaces", 30.0)])
def test_the_max_roll_wings_no_longer_jump(name: str, jump: float) -> None:
    """Pointwise (between_points = false, no rate) a surface jumps by more than ``jump`` deg between two
    neighbouring points; the shipped rate limits every step to 20 deg per kPa times the spacing."""
    path = ROOT / "problems" / f"{name}.toml"
    pointwise = variant(path, between_points=False, deflection_rate_deg_per_kPa=None)
    assert largest_step_deg(pointwise) > jump
    res = shipped(name)
    assert largest_step_deg(res) <= 20.0 * float(np.max(np.diff(res.problem.q))) / 1000.0 * (1 + 1e-7)


def test_min_load_with_continuity() -> None:
    """min-load (its own joint LP): limits between points, the rate rows, the roll target; the total |root
    bending| is no smaller than the pointwise optimum's (the continuous schedule is feasible for it)."""
    base = dict(objective="min-load", held_deg=10.0)
    res = variant(UNIFORM, **base)
    check_continuity(res)
    s = res.schedule
    ok = np.array([st == "optimal" for st in s.status_values()])
    assert ok.sum() >= 5
    assert res.target is not None
    assert np.all(s.output("roll_moment")[ok] >= res.target[ok] * (1 - 1e-7))
    pointwise = variant(UNIFORM, between_points=False, deflection_rate_deg_per_kPa=None, **base)
    same = ok & np.array([st == "optimal" for st in pointwise.schedule.status_values()])
    assert np.sum(s.objective[same]) >= np.sum(pointwise.schedule.objective[same]) * (1 - 1e-9)


def test_summary_and_report_say_what_holds() -> None:
    res = shipped("wing-uniform-aileron-le")
    files = render_wing_result(res, figures=False)
    summary = json.loads(files["summary.json"])
    for key in ("between_points", "q_margin", "deflection_rate_deg_per_kPa", "between_points_max_violation",
                "between_points_check", "rate_cost", "valid_range"):
        assert key in summary, key
    assert summary["between_points"] is True and summary["deflection_rate_deg_per_kPa"] == pytest.approx(20.0)
    sched = pd.read_csv(io.BytesIO(files["schedule.csv"]))
    gap = (sched["pointwise_roll_moment_Nm"] - sched["roll_moment_Nm"]).to_numpy(float)
    # without the rate rows the total is no smaller (the rate only removes schedules; points may trade, as the
    # between-point rows couple them too)
    assert np.nansum(gap) >= -1e-6 * np.nanmax(np.abs(sched["roll_moment_Nm"]))
    assert summary["rate_cost"]["total_given_up"] == pytest.approx(np.nansum(gap), rel=1e-6)
    first = files["report.md"].decode().split("## Validity\n\n")[1].split("\n\n")[0]
    assert "Continuous schedule" in first and "no continuity between points" not in first
    assert f"{summary['between_points_max_violation']:.3g}" in first


@pytest.mark.parametrize("table,key,value,allowed", [
    ("schedule", "deflection_rate_deg_per_kPa", 0.0, "[1e-06, 1e+06] deg per kPa"),
    ("schedule", "deflection_rate_deg_per_kPa", -1.0, "[1e-06, 1e+06] deg per kPa"),
    ("schedule", "deflection_rate_deg_per_kPa", "20", "[1e-06, 1e+06] deg per kPa"),
    ("schedule", "between_points", 0, "true or false"), ("limits", "q_margin", 0.51, "[0, 0.5]"),
    ("limits", "q_margin", -1e-3, "[0, 0.5]"), ("limits", "q_margin", math.inf, "[0, 0.5]")])
def test_bad_continuity_values_are_one_line(table: str, key: str, value: Any, allowed: str) -> None:
    data = tomllib.loads(UNIFORM.read_text())
    data.setdefault(table, {})[key] = value
    with pytest.raises(ProblemError) as exc:
        wing_problem_from_dict(data, file="w.toml")
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith(f"w.toml: [{table}] {key} = ") and allowed in msg
