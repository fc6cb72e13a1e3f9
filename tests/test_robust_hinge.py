"""Hinge-moment defaults and robust scenario tables (issue 9 item 5).

Guards against: panel-method lift combined with thin-airfoil hinge moments by default, scenario tables whose
hinge source or stiffness is silently ignored, and robust points that violate a limit in some scenario.
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest

import gearing_opt as go
from gearing_opt import static_response
from gearing_opt.aero.thin_airfoil import thin_airfoil_derivatives
from gearing_opt.optimise.limits import check_limits
from gearing_opt.optimise.section.robust import scenario_problems
from gearing_opt.files.section import ProblemError, problem_from_dict

from .conftest import BASE, PROBLEMS


def _base(**aero) -> dict:
    d = copy.deepcopy(BASE)
    d["aero"] = aero
    return d


@pytest.mark.parametrize("source,expected", [("paper-numerical", "panel"), ("paper-experimental", "panel"),
                                             ("thin-airfoil", "thin-airfoil")])
def test_default_hinge_source_follows_the_derivative_source(source: str, expected: str) -> None:
    p = problem_from_dict(_base(source=source), file="<t>")
    assert p.derivatives.hinge_source == expected
    ta = thin_airfoil_derivatives(0.15, 0.20)
    if expected == "panel":  # the panel method's LE hinge moment differs from Glauert's (issue 9: -10.60 vs -13.56)
        assert abs(p.derivatives.ch_le_alpha - ta.ch_le_alpha) > 1.0
    else:
        assert p.derivatives.ch_le_alpha == ta.ch_le_alpha


def test_explicit_thin_airfoil_hinge_source_is_kept() -> None:
    p = problem_from_dict(_base(source="paper-numerical", hinge_source="thin-airfoil"), file="<t>")
    assert p.derivatives.hinge_source == "thin-airfoil"
    assert p.derivatives.ch_le_alpha == thin_airfoil_derivatives(0.15, 0.20).ch_le_alpha


def test_shipped_robust_problem_spans_hinge_and_stiffness() -> None:
    """robust-hinge-stiffness: scenarios with thin-airfoil and panel hinge moments and +/- 30 % stiffness;
    every solved point, re-evaluated by static_response in every scenario's own problem, is within every limit."""
    p = go.load_problem(PROBLEMS / "robust-hinge-stiffness.toml")
    scen = scenario_problems(p)
    hs = {q.derivatives.hinge_source for _, q in scen}
    assert hs == {"panel", "thin-airfoil"}
    te = sorted({q.actuators.te_stiffness for _, q in scen})
    np.testing.assert_allclose(te, [1.5 * 0.7, 1.5, 1.5 * 1.3])
    le = sorted({q.actuators.le_stiffness for _, q in scen})
    np.testing.assert_allclose(le, [3.0 * 0.7, 3.0, 3.0 * 1.3])
    res = go.solve(p)
    sch = res.schedule
    ok = (sch["status"] == "optimal").to_numpy()
    assert ok.sum() >= 10
    lam = sch["lambda"].to_numpy()[ok]
    bc, gc = np.radians(sch["beta_cmd_deg"].to_numpy()[ok]), np.radians(sch["gamma_cmd_deg"].to_numpy()[ok])
    lifts = []
    for _, q in scen:
        r = static_response(q, lam, bc, gc)
        assert check_limits(q, r) == [[] for _ in lam]
        lifts.append(r.lift)
    # the schedule's lift column is the worst scenario's
    np.testing.assert_allclose(sch["lift_N"].to_numpy()[ok], np.min(lifts, axis=0), rtol=1e-9, atol=1e-12)
    assert res.summary["between_points_max_violation"] <= 1e-3


def test_robust_is_at_most_each_scenario_alone() -> None:
    """The robust total lift is at most that of each scenario solved alone (its feasible set is smaller)."""
    p = go.load_problem(PROBLEMS / "robust-hinge-stiffness.toml")
    total = go.solve(p).schedule["lift_N"].sum()
    for _, q in scenario_problems(p)[::3]:
        alone = dataclasses.replace(q, schedule=dataclasses.replace(q.schedule, objective="max-lift", scenarios=(),
                                                                    scenario_specs=()), scenario_derivatives=())
        assert total <= go.solve(alone).schedule["lift_N"].sum() * (1 + 1e-7)


@pytest.mark.parametrize("entry,msg", [({"name": "a", "source": "nope"}, "source"),
                                       ({"name": "a", "source": "panel", "bogus": 1}, "unknown key 'bogus'"),
                                       ({"name": "a", "source": "panel", "te_stiffness_scale": -1}, "te_stiffness_scale"),
                                       ({"name": "a", "source": "panel", "te_stiffness_scale": 1.0,
                                         "te_stiffness": 2.0}, "not both")])
def test_bad_scenario_tables_are_refused(entry: dict, msg: str) -> None:
    d = copy.deepcopy(BASE)
    d["schedule"] |= {"objective": "robust-max-lift", "scenarios": [entry]}
    with pytest.raises(ProblemError, match=msg):
        problem_from_dict(d, file="<t>")


def test_list_of_names_and_box_still_work() -> None:
    for sc, extra in ((["paper-numerical", "paper-experimental"], {}), ("box", {"box_sigma": 1.0})):
        d = copy.deepcopy(BASE)
        d["schedule"] |= {"objective": "robust-max-lift", "scenarios": sc, **extra}
        res = go.solve(problem_from_dict(d, file="<t>"))
        assert set(res.schedule["status"]) == {"optimal"}
