"""The wing schedule's limits on a finer mesh of the same wing (issue 20 item 5): gearing_opt.optimise.wing.refined.

The reported refined-mesh violation is recomputed here independently: the wing rebuilt with 80 stations by
``dataclasses.replace``, the per-strip limits mapped by index (refined strips 2k-1 and 2k lie in coarse strip k),
the schedule's commands (interpolated linearly between solved neighbours, 24 sub-intervals as the dense check)
solved directly by the refined system's ``response``.
"""

from __future__ import annotations

import dataclasses
import json
import re

import numpy as np
import pytest

import gearing_opt as go
from gearing_opt.optimise.pair_rows import CHECK_PER_INTERVAL
from gearing_opt.optimise.wing.refined import refined_limits, refined_model
from gearing_opt.optimise.wing.schedule import solve_wing
from gearing_opt.report.wing import render_wing_result
from gearing_opt.system.limits import OutputLimit
from gearing_opt.wing.builder import wing_system

from ._cli_helpers import ROOT

UNIFORM = ROOT / "problems" / "wing-uniform-aileron-le.toml"
WINGS = ("wing-uniform-aileron-le", "wing-tapered-swept-5-surfaces", "wing-csv-stiffness")


@pytest.fixture(scope="module")
def uniform() -> object:
    return solve_wing(go.load(UNIFORM))


def _fine_bound(name: str, coarse: dict[str, float]) -> float | None:
    """The bound of a refined output by index: strips 2k-1, 2k of the refined mesh -> strip k of the coarse."""
    m = re.fullmatch(r"(.*incidence_)(\d+)", name)
    if m is None:
        return coarse.get(name)
    return coarse.get(f"{m.group(1)}{(int(m.group(2)) + 1) // 2}")


def test_the_uniform_wing_refined_violation_is_small_and_recomputed(uniform: object) -> None:
    res = uniform
    p = res.problem  # type: ignore[attr-defined]
    r = res.refined  # type: ignore[attr-defined]
    assert (r.stations, r.chordwise_panels) == (80, None)
    assert 0.0 < r.max_violation < 5e-3  # measured 2.27e-3 (le_out_incidence_49 at 3539 Pa)
    fine = wing_system(dataclasses.replace(p.model, stations=2 * p.model.stations))
    coarse = {lim.output: lim.bound for lim in p.limits}
    lims = [(k, b) for k, name in enumerate(fine.outputs) if (b := _fine_bound(name, coarse)) is not None]
    u = res.schedule.commands  # type: ignore[attr-defined]
    ok = np.all(np.isfinite(u), axis=1)
    assert ok.all() and p.q_margin == 0.0
    t = np.linspace(0.0, 1.0, CHECK_PER_INTERVAL + 1)[:-1]
    qs = np.concatenate([(1 - t) * p.q[i] + t * p.q[i + 1] for i in range(p.q.size - 1)] + [p.q[-1:]])
    us = np.concatenate([(1 - t)[:, None] * u[i] + t[:, None] * u[i + 1] for i in range(p.q.size - 1)] + [u[-1:]])
    y = fine.response(qs, us)
    v = np.stack([np.abs(y[:, k]) / b - 1.0 for k, b in lims], axis=1)
    j, c = np.unravel_index(int(np.argmax(v)), v.shape)
    assert r.max_violation == pytest.approx(v[j, c], rel=1e-7)
    assert r.limit == fine.outputs[lims[c][0]] and r.q == pytest.approx(qs[j], rel=1e-12)
    assert r.points == qs.size


def test_summary_and_report_say_it(uniform: object) -> None:
    files = render_wing_result(uniform, figures=False)  # type: ignore[arg-type]
    s = json.loads(files["summary.json"])
    r = uniform.refined  # type: ignore[attr-defined]
    assert s["refined_mesh_max_violation"] == r.max_violation
    assert s["refined_mesh"] == {"stations": 80, "chordwise_panels": None}
    assert s["refined_mesh_check"] == {"dynamic_pressure_Pa": r.q, "limit": r.limit, "points": r.points}
    lines = [ln for ln in files["report.md"].decode().splitlines() if "twice the stations" in ln]
    assert len(lines) == 1 and f"{r.max_violation:.3g}" in lines[0] and r.limit in lines[0]


def test_per_strip_limits_take_the_bound_of_the_coarse_strip_containing_them() -> None:
    m = dataclasses.replace(go.load(UNIFORM).model, stations=3)
    fine = refined_model(m)
    lims = (OutputLimit("incidence_1", 0.1), OutputLimit("incidence_2", 0.2), OutputLimit("incidence_3", 0.3),
            OutputLimit("root_bending", 50.0))
    got = {lim.output: lim.bound for lim in refined_limits(m, fine, lims)}
    assert got == {"root_bending": 50.0, "incidence_1": 0.1, "incidence_2": 0.1, "incidence_3": 0.2,
                   "incidence_4": 0.2, "incidence_5": 0.3, "incidence_6": 0.3}


@pytest.mark.parametrize("name", WINGS)
def test_the_refined_wing_is_the_same_wing(name: str) -> None:
    """The divergence pressures of 40, 80 and 160 stations converge as h^2 (successive differences in the ratio
    1/4: the refined wing is the same wing on a finer mesh, its stiffness held on each element's halves), and the
    80-station wing is within 0.3 % of the 40-station one."""
    m = go.load(ROOT / "problems" / f"{name}.toml").model
    fine = refined_model(m)
    assert fine.stations == 2 * m.stations
    for a, b in ((m.gj, fine.gj), (m.ei, fine.ei)):
        assert b == a if isinstance(a, float) else b == tuple(np.repeat(a, 2))
    q0, q1, q2 = (wing_system(x).divergence_pressure() for x in (m, fine, refined_model(m, 4)))
    assert (q2 - q1) / (q1 - q0) == pytest.approx(0.25, rel=1e-2)
    assert q1 == pytest.approx(q0, rel=3e-3)
