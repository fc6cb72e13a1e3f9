"""Solver words never reach a user's table; hard inputs degrade to per-point statuses (issues 13/14).

Guards against: "Solved" / "InsufficientProgress" / class names in the summary or the schedule, a crash on
tiny limits or huge lambda ranges, and timings scattered outside ``summary["timing"]``.
"""

from __future__ import annotations

import copy

import pytest

import gearing_opt as go
from gearing_opt.optimise.assemble import package_versions
from gearing_opt.optimise.lp import STATUS_MAP, package_status
from gearing_opt.files.section import problem_from_dict

from .conftest import BASE

VOCAB = {"optimal", "optimal-inaccurate", "optimal-not-tie-broken", "infeasible", "solver-failed",
         "partly-solver-failed", "not-solved"}
POINT = {"optimal", "excluded-divergence", "excluded-flutter", "target-unreachable", "infeasible", "solver-failed"}


def _p(**tables):
    d = copy.deepcopy(BASE)
    for k, v in tables.items():
        d.setdefault(k, {}).update(v)
    return problem_from_dict(d, file="<t>")


@pytest.mark.parametrize("tables", [
    # issue 14 item 4 (InsufficientProgress at 1e-12 N m and 1e-300 deg): those values are refused at load now,
    # so the solver is driven at the smallest values the schema allows
    {"actuators": {"le_torque_limit": 1e-6}},
    {"limits": {"te_deflection_deg": 0.01}},
    {"schedule": {"objective": "min-effort", "te_deflection_deg": 5.0, "lambda": [0.05, 999.0], "points": 27}},
    {"schedule": {"objective": "max-control-power", "te_deflection_deg": 5.0}},
])
def test_hard_inputs_give_package_statuses(tables: dict) -> None:
    res = go.solve(_p(**tables))
    s = res.summary
    assert s["solver"]["status"] in VOCAB
    assert set(res.schedule["status"]) <= POINT
    assert s["between_points_max_violation"] <= 1e-3
    text = repr(s) + res.schedule.to_csv()
    for word in ("Solved", "InsufficientProgress", "AlmostSolved", "Error", "Solve_Succeeded"):
        assert word not in text


def test_status_map_covers_clarabel_and_ipopt_words() -> None:
    import clarabel

    for name in dir(clarabel.SolverStatus):
        if not name.startswith("_") and name[0].isupper():
            assert name in STATUS_MAP, name
    assert package_status("Solve_Succeeded") == "optimal" and package_status("something new") == "solver-failed"


def test_every_timing_is_under_timing() -> None:
    s = go.solve(_p()).summary
    assert "solve_s" in s["timing"] and "solver_s" in s["timing"]
    for key in ("build_s", "points_s", "ms_per_point", "solve_s"):
        assert key not in s.get("solver_detail", {})
    s = go.solve(_p(schedule={"solver": "nonlinear", "points": 3})).summary
    assert {"build_s", "points_s", "ms_per_point"} <= set(s["timing"])
    assert not {"build_s", "points_s", "ms_per_point"} & set(s["solver_detail"])
    assert s["solver"]["status"] in VOCAB and set(go.solve(_p(schedule={"solver": "nonlinear", "points": 3}))
                                                   .schedule["ipopt_status"]) <= VOCAB


def test_package_versions_is_cached_and_a_copy() -> None:
    a = package_versions()
    a["numpy"] = "changed"
    assert package_versions()["numpy"] != "changed"
