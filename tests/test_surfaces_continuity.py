"""Continuous ``[[surface]]`` schedules: deflection rate, limits between points and under an airspeed error.

What these tests guard against:

- the n-surface path departing from the te/le path WITH continuity: shipped te/le problems (their rate, and
  ``between_points`` and ``q_margin`` set) written as two-surface ``[[surface]]`` files against ``solve_convex``
  on the te/le files: same statuses, lift to 1e-6 of the largest lift;
- a schedule that breaks a limit between grid points or under the airspeed error: the solved commands
  interpolated here (39 interior samples per interval, 41 points across each point's q-margin range) and
  evaluated by ``system.response`` of a system built here from the problem's section and surfaces; every limit
  holds to 1e-3 relative, and the reported ``between_points_max_violation`` equals this test's own on the same
  grid as the package's check (24 per interval);
- rate rows that do not hold: |delta_s(i+1) - delta_s(i)| <= rate dlambda (1 + 1e-7) for every surface (the
  held reference excluded) and interval;
- the shipped three-surfaces problem still jumping (its tab went +13.5 -> -15 deg between two grid points);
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

from gearing_opt.optimise.section.convex import solve_convex
from gearing_opt.optimise.surfaces.schedule import SurfacesResult, solve_surfaces
from gearing_opt.shell.output import render_surfaces_result
from gearing_opt.files.section import problem_from_dict
from gearing_opt.files.schema import ProblemError
from gearing_opt.files.surfaces import load_surfaces_problem, surfaces_problem_from_dict
from gearing_opt.system import section_system
from gearing_opt.system.linear import LinearAeroelasticSystem
from gearing_opt.system.limits import OutputLimit

from ._cli_helpers import ROOT
from .test_surfaces_problem import as_surfaces_file, toml_text

THREE = ROOT / "problems" / "three-surfaces.toml"
#: te/le problems (linear lift, convex, no [inertia]) and the q_margin added to them
N2_FILES = ["paper-ec-0", "paper-ec-0.06365", "paper-ec-m0.08595", "paper-ec-m0.08595-compliant",
            "compliance-soft-servos", "objective-max-control-power", "objective-min-effort"]
Q_MARGIN = 0.05


def continuous_te_le(name: str) -> dict[str, Any]:
    """The shipped te/le file with a deflection rate (100 deg per unit lambda where it has none), between
    points on and q_margin = 0.05."""
    data = tomllib.loads((ROOT / "problems" / f"{name}.toml").read_text())
    data["schedule"].setdefault("deflection_rate_deg", 100.0)
    data["schedule"].pop("rate_limit", None)
    data["schedule"]["between_points"] = True
    data.setdefault("limits", {})["q_margin"] = Q_MARGIN
    return data


@pytest.mark.parametrize("name", N2_FILES)
def test_two_surfaces_with_continuity_equal_the_shorthand(name: str, tmp_path: Path) -> None:
    path = ROOT / "problems" / f"{name}.toml"
    p = problem_from_dict(continuous_te_le(name), file=str(path), path=path)
    old = solve_convex(p)
    f = tmp_path / f"{name}.toml"
    f.write_text(toml_text(as_surfaces_file(p)))
    sp = load_surfaces_problem(f)
    assert sp.between_points and sp.q_margin == Q_MARGIN and sp.deflection_rate == pytest.approx(p.schedule.deflection_rate)
    new = solve_surfaces(sp)
    assert list(new.status) == old.schedule["status"].astype(str).tolist()
    lift = old.schedule["lift_N"].to_numpy(float)
    scale = np.nanmax(np.abs(lift))
    np.testing.assert_allclose(new.output("lift"), lift, rtol=0, atol=1e-6 * scale, equal_nan=True)


# -- an independent dense check and the rate rows ------------------------------------------------------------

def own_system(res: SurfacesResult) -> LinearAeroelasticSystem:
    """The section's system built here from the problem's section and surfaces."""
    return section_system(res.problem.section, res.problem.surfaces)


def intervals(status: tuple[str, ...], u: np.ndarray) -> np.ndarray:
    """Left indices of neighbouring grid points that are both solved (finite commands)."""
    ok = np.all(np.isfinite(u), axis=1)
    return np.flatnonzero(ok[:-1] & ok[1:])


def dense_violation(system: LinearAeroelasticSystem, q: np.ndarray, u: np.ndarray, limits: tuple[OutputLimit, ...],
                    q_margin: float, per_interval: int) -> float:
    """max over limits of |y| / bound - 1 (clipped at 0) on the grid points, ``per_interval - 1`` interior
    samples of every interval (commands interpolated linearly in q) and 41 points across q (1 +/- q_margin)."""
    ok = np.all(np.isfinite(u), axis=1)
    pairs = intervals((), u)
    t = np.arange(1, per_interval) / per_interval
    qs = [q[ok], ((1 - t)[None, :] * q[pairs, None] + t[None, :] * q[pairs + 1, None]).ravel()]
    us = [u[ok], ((1 - t)[None, :, None] * u[pairs, None, :] + t[None, :, None] * u[pairs + 1, None, :])
          .reshape(-1, u.shape[1])]
    if q_margin > 0:
        s = np.linspace(-1.0, 1.0, 41)
        qs.append((q[ok][:, None] * (1 + q_margin * s[None, :])).ravel())
        us.append(np.repeat(u[ok], s.size, axis=0))
    qq, uu = np.concatenate(qs), np.concatenate(us)
    y = system.response(qq, uu)
    worst = 0.0
    for lim in limits:
        worst = max(worst, float(np.max(np.abs(y[:, system.find_output(lim.output)]) / lim.bound - 1.0)))
    return worst


@lru_cache(maxsize=None)
def three_result() -> SurfacesResult:
    return solve_surfaces(load_surfaces_problem(THREE))


def _continuous_cases() -> list[str]:
    return ["three-surfaces", "paper-ec-m0.08595-compliant", "objective-max-control-power", "objective-min-effort"]


@lru_cache(maxsize=None)
def case(name: str) -> SurfacesResult:
    if name == "three-surfaces":
        return three_result()
    path = ROOT / "problems" / f"{name}.toml"
    p = problem_from_dict(continuous_te_le(name), file=str(path), path=path)
    return solve_surfaces(surfaces_problem_from_dict(as_surfaces_file(p), file=f"{name}.toml"))


@pytest.mark.parametrize("name", _continuous_cases())
def test_limits_hold_between_points_and_under_the_airspeed_error(name: str) -> None:
    res = case(name)
    p = res.problem
    assert sum(s == "optimal" for s in res.status) >= 5
    system = own_system(res)
    fine = dense_violation(system, p.q, res.commands, p.limits, p.q_margin, per_interval=40)
    assert fine <= 1e-3
    ours = dense_violation(system, p.q, res.commands, p.limits, p.q_margin, per_interval=24)
    assert res.lp is not None and res.lp.between_max_violation is not None
    assert res.lp.between_max_violation == pytest.approx(ours, rel=1e-6, abs=1e-9)


@pytest.mark.parametrize("name", _continuous_cases())
def test_rate_rows_hold(name: str) -> None:
    res = case(name)
    p = res.problem
    assert p.deflection_rate is not None
    pairs = intervals(res.status, res.commands)
    assert pairs.size >= 4
    dl = p.lambdas[pairs + 1] - p.lambdas[pairs]
    held = p.objective != "max-lift"
    for s in p.names:
        d = res.output(s)
        step = np.abs(d[pairs + 1] - d[pairs])
        if held and s == p.reference:
            np.testing.assert_allclose(d[np.isfinite(d)], p.held, rtol=1e-7)
            continue
        assert np.all(step <= p.deflection_rate * dl * (1 + 1e-7) + 1e-12), s


def largest_step_deg(res: SurfacesResult) -> float:
    pairs = intervals(res.status, res.commands)
    return max(float(np.max(np.abs(np.diff(np.degrees(res.output(s)))[pairs]))) for s in res.problem.names)


def test_three_surfaces_no_longer_jumps_and_reports_its_cost() -> None:
    """Pointwise the tab jumps by 28.5 deg between two grid points (+13.5 -> -15); with the shipped rate (100 deg
    per unit lambda, dlambda = 0.05) no surface moves more than 5 deg between neighbours. The summary's cost is
    the pointwise lift minus the lift, and the report's first paragraph is the validity sentence."""
    res = three_result()
    p = res.problem
    data = tomllib.loads(THREE.read_text())
    data["schedule"].pop("deflection_rate_deg")
    data["schedule"]["between_points"] = False
    pointwise = solve_surfaces(surfaces_problem_from_dict(data, file="three-surfaces.toml"))
    assert largest_step_deg(pointwise) >= 25.0
    dl = float(np.diff(p.lambdas)[0])
    assert largest_step_deg(res) <= math.degrees(p.deflection_rate) * dl * (1 + 1e-7)
    files = render_surfaces_result(res, figures=False)
    summary = json.loads(files["summary.json"])
    sched = pd.read_csv(io.BytesIO(files["schedule.csv"]))
    for key in ("between_points", "q_margin", "deflection_rate_deg", "between_points_max_violation",
                "between_points_check", "rate_cost", "valid_range"):
        assert key in summary, key
    assert summary["deflection_rate_deg"] == pytest.approx(100.0)
    gap = (sched["pointwise_lift_N"] - sched["lift_N"]).to_numpy(float)
    # without the rate rows the total is no smaller (the between-point rows couple those points too)
    assert np.nansum(gap) >= -1e-6 * np.nanmax(np.abs(sched["lift_N"]))
    assert summary["rate_cost"]["total_lift_given_up_N"] == pytest.approx(np.nansum(gap), rel=1e-6, abs=1e-9)
    assert summary["rate_cost"]["total_lift_given_up_N"] > 0
    md = files["report.md"].decode()
    assert "\n| valid range, lambda [-] | 0.05 to 0.95 |" in md.split("\n## ")[0]
    first = md.split("## Validity\n\n")[1].split("\n\n")[0]
    assert "Continuous schedule" in first
    assert "no continuity between points" not in first
    assert f"{summary['between_points_max_violation']:.3g}" in first


def test_pointwise_note_only_without_continuity() -> None:
    data = tomllib.loads(THREE.read_text())
    data["schedule"].pop("deflection_rate_deg")
    data["schedule"]["between_points"] = False
    res = solve_surfaces(surfaces_problem_from_dict(data, file="three-surfaces.toml"))
    files = render_surfaces_result(res, figures=True)
    md = files["report.md"].decode()
    assert "no continuity between points" in md.split("## Validity\n\n")[1].split("\n\n")[0]
    assert "pointwise_lift_N" not in pd.read_csv(io.BytesIO(files["schedule.csv"])).columns
    for f in ("lift.png", "deflections.png", "gearings.png", "limits.png"):
        caption = md.split(f"](figures/{f})", 1)[1].split("\n\n", 2)[1]
        assert "no continuity between points" in caption, f
    cont = render_surfaces_result(three_result(), figures=True)["report.md"].decode()
    for f in ("lift.png", "deflections.png", "gearings.png", "limits.png"):
        caption = cont.split(f"](figures/{f})", 1)[1].split("\n\n", 2)[1]
        assert "no continuity between points" not in caption, f


# -- bad values ---------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("table,key,value,allowed", [
    ("schedule", "deflection_rate_deg", 0.0, "[1e-06, 1e+06] deg"), ("schedule", "deflection_rate_deg", -5.0, "[1e-06"),
    ("schedule", "deflection_rate_deg", "fast", "[1e-06, 1e+06] deg"), ("schedule", "between_points", 1, "true or false"),
    ("schedule", "between_points", "yes", "true or false"), ("limits", "q_margin", 0.6, "[0, 0.5]"),
    ("limits", "q_margin", -0.01, "[0, 0.5]"), ("limits", "q_margin", math.nan, "[0, 0.5]")])
def test_bad_continuity_values_are_one_line(table: str, key: str, value: Any, allowed: str) -> None:
    data = tomllib.loads(THREE.read_text())
    data.setdefault(table, {})[key] = value
    with pytest.raises(ProblemError) as exc:
        surfaces_problem_from_dict(data, file="three-surfaces.toml")
    msg = str(exc.value)
    assert "\n" not in msg
    assert msg.startswith(f"three-surfaces.toml: [{table}] {key} = ") and allowed in msg
    shown = {1: "1", "yes": '"yes"', "fast": '"fast"'}.get(value, repr(value) if not (isinstance(value, float)
                                                                                      and math.isnan(value)) else "nan")
    assert f"{key} = {shown}" in msg

