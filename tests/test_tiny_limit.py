"""A limit far smaller than the others (a tab held to 0.01 deg beside 10-20 deg surfaces) is certified: the
interior-point answer, 3.3e-7 (relative) past the tab's limit, is scaled into the limits
(``system_lp.CONTRACT_TOL``) and equals HiGHS per point.

Guards against: three-surfaces.toml with the tab at 0.01 deg failing the whole problem with a CertificationError
(|y| = 1.74532983e-4 > 1.74532925e-4 rad at q = 34.5 Pa).
"""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from gearing_opt.optimise.surfaces.schedule import solve_surfaces, surfaces_system
from gearing_opt.files.surfaces import surfaces_problem_from_dict

from .conftest import PROBLEMS
from .test_system_lp import highs_point, unit_responses


def _tab_at(deg: float, continuous: bool) -> dict:
    d = tomllib.loads((PROBLEMS / "three-surfaces.toml").read_text())
    tab = next(s for s in d["surface"] if s["name"] == "tab")
    tab["deflection_deg"] = deg
    if not continuous:
        d["schedule"].pop("deflection_rate_deg", None)
        d["schedule"]["between_points"] = False
        d["limits"].pop("q_margin", None)
    return d


@pytest.mark.parametrize("continuous", [False, True])
def test_a_tab_held_to_a_hundredth_of_a_degree_is_certified(continuous: bool) -> None:
    p = surfaces_problem_from_dict(_tab_at(0.01, continuous), file="tab.toml")
    res = solve_surfaces(p)
    ok = np.array([s == "optimal" for s in res.status])
    assert ok.sum() >= 10
    tab = np.abs(res.output("tab")[ok])
    assert np.all(tab <= math.radians(0.01) * (1 + 1e-7))
    assert np.max(tab) > math.radians(0.01) * (1 - 1e-5)  # the tab limit binds: the case is not vacuous
    lp = res.lp
    assert lp is not None
    # the scaling is on record and small; binding limits are those the LP's answer reached
    assert 1.0 - 1e-5 <= lp.contracted_by <= 1.0
    assert sum("tab" in a for a in lp.active) >= 5
    if continuous:
        assert lp.contracted_by < 1.0  # the case that failed certification
        return
    system = surfaces_system(p)
    q = np.asarray(res.lp.q)
    Y = unit_responses(system, q)
    for i in np.flatnonzero(ok):
        hs, hv = highs_point(Y[i], system, list(p.limits), "max-output", None, None, None)
        assert hs == "optimal"
        assert res.output("lift")[i] == pytest.approx(hv, rel=1e-5)
