"""The guard of continuous system schedules: no point sacrificed to the total (``continuity_shortfall``).

What these tests guard against:

- a continuous max schedule that maximises the bare sum of the per-point objectives (the optimum may then give
  up a single point almost entirely, or fly it at negative lift): on random 3- and 4-surface sections with tight
  rates and between-point rows, the shortfall s* equals the optimum of a stage-1 LP written here and solved by
  HiGHS (min s with every row and obj_i >= y*_i - s w_i, y*_i each point's own optimum by HiGHS, grid and
  q-margin rows), the total equals HiGHS's stage 2 (the sum on the floors), and every point keeps
  obj_i >= y*_i - s* w_i (1 + 1e-6) to the LP's tolerance (1e-6 w_i);
- a coupling that costs nothing reported or solved as if it cost something: with loose rates and no
  between-point rows, s* = 0 and every point has its own pointwise optimum;
- the reviewer's case (three-surfaces with a 20 deg per unit lambda rate, a tab without a deflection limit, no
  alpha or LE-incidence limit), where the sum alone flew lambda 0.8-0.95 at negative lift: now positive at every
  point, with s* < 1 stated.
"""

from __future__ import annotations

import dataclasses
import tomllib

import numpy as np
import pytest

from gearing_opt.optimise import joint as guard_module
from gearing_opt.optimise import joint as system_joint
from gearing_opt.optimise.pair_rows import Q_SAMPLES
from gearing_opt.optimise.continuity import SystemContinuity
from gearing_opt.optimise.pointwise import solve_system_lp
from gearing_opt.system import LinearAeroelasticSystem

from ._cli_helpers import ROOT
from .test_system_continuity import build_joint, case_kwargs, independent, random_system
from .test_system_lp import random_limits, unit_responses

REL = 1e-6


def objective_rows(J, sys: LinearAeroelasticSystem, q: np.ndarray, objs: list[str], col_t: int) -> None:
    """``t_i <= y_o(u_i)`` for every objective output o at every point (HiGHS's epigraph of the minimum)."""
    m = len(sys.inputs)
    Y = unit_responses(sys, q)
    for i in range(J.npts):
        for o in objs:
            J.rows.append(({**{J.col(i, j): -Y[i, sys.find_output(o), j] for j in range(m)}, J.col(i, col_t): 1.0},
                           0.0))


def own_optima(sys, q, pts, limits, cont, objs, reference, held) -> np.ndarray:
    """y*_i: each point alone, its grid and q-margin rows (no rate, no between-point rows), by HiGHS."""
    m = len(sys.inputs)
    out = []
    alone = dataclasses.replace(cont, rates={}, between=False)
    for i in pts:
        J = build_joint(sys, q[i:i + 1], q[i:i + 1], np.array([0]), limits, alone, 0, 1, reference, held)
        objective_rows(J, sys, q[i:i + 1], objs, m)
        c = np.zeros(m + 1)
        c[m] = -1.0
        st, fun, _ = J.solve(c)
        assert st == 0
        out.append(-fun)
    return np.array(out)


def guarded(sys, q, pts, limits, cont, samples, objs, reference, held, weight_floor: float = 1e-6
            ) -> tuple[np.ndarray, np.ndarray, float, float]:
    """(y*, w, s*, stage-2 total) of the guarded schedule by HiGHS (docs/system.md, "the guard"; w_i =
    max(|y*_i|, weight_floor max_j |y*_j|))."""
    m = len(sys.inputs)
    x = q if cont.x is None else cont.x
    ys = own_optima(sys, q, pts, limits, cont, objs, reference, held)
    w = np.maximum(np.abs(ys), weight_floor * np.max(np.abs(ys)))
    J = build_joint(sys, q, x, pts, limits, cont, samples, 2, reference, held)  # per point: u, t, s
    objective_rows(J, sys, q[pts], objs, m)
    for i in range(pts.size):
        J.rows.append(({J.col(i, m): -1.0, J.col(i, m + 1): -float(w[i])}, -float(ys[i])))
        if i:
            J.eqs.append(({J.col(i, m + 1): 1.0, J.col(0, m + 1): -1.0}, 0.0))
    c = np.zeros(J.npts * J.nv)
    c[m + 1] = 1.0
    st, s_star, _ = J.solve(c)
    assert st == 0
    floor = ys - (s_star * (1 + 1e-6) + 1e-9) * w
    J2 = build_joint(sys, q, x, pts, limits, cont, samples, 1, reference, held)
    objective_rows(J2, sys, q[pts], objs, m)
    for i in range(pts.size):
        J2.rows.append(({J2.col(i, m): -1.0}, -float(floor[i])))
    c2 = np.zeros(J2.npts * J2.nv)
    c2[m::J2.nv] = -1.0
    st, fun, _ = J2.solve(c2)
    assert st == 0
    return ys, w, s_star, -fun


MAXIMISING = ["max-output", "max-output-held", "max-min-output"]


@pytest.mark.parametrize("objective", MAXIMISING)
@pytest.mark.parametrize("n_surf", [3, 4])
def test_shortfall_and_total_equal_the_independent_two_stage_lp(objective: str, n_surf: int) -> None:
    check_random_cases(objective, n_surf, 1e-6)


def test_stage_1_falls_back_to_the_stage_0b_answers_own_shortfall(monkeypatch: pytest.MonkeyPatch) -> None:
    """With weights floored at 5 % of the largest optimum (tried in review), the solver's s* of one random
    4-surface case sat below the stage-0b answer's own worst shortfall by its tolerance and stage 1 raised "found no
    schedule on the stage-0b floors"; the guard now re-solves on the answer's own floors, and s*, the total and
    every floor agree with HiGHS's stages on the same weights."""
    monkeypatch.setattr(guard_module, "WEIGHT_FLOOR", 0.05)
    calls = {"stage": 0, "guarded": 0}
    stage, guarded_fn = system_joint._stage_on, system_joint._solve_guarded

    def count(key, fn):
        def wrapped(*a, **k):
            calls[key] += 1
            return fn(*a, **k)
        return wrapped

    monkeypatch.setattr(system_joint, "_stage_on", count("stage", stage))
    monkeypatch.setattr(system_joint, "_solve_guarded", count("guarded", guarded_fn))
    check_random_cases("max-output-held", 4, 0.05)  # the reported s* holds for the final values (asserted there)
    assert calls["stage"] > calls["guarded"] > 0, "the fallback never ran: the test tests nothing"


def check_random_cases(objective: str, n_surf: int, weight_floor: float) -> None:
    """Three random systems with tight rates: the optimiser's s*, total and floors against :func:`guarded`."""
    rng = np.random.default_rng(300 + n_surf + 10 * MAXIMISING.index(objective))
    costly = 0
    for k in range(3):
        sys = random_system(rng, n_surf, compliant=k % 2 == 1)
        q = np.linspace(0.05, 1.0, 9) * min(sys.divergence_pressure(), 3000.0)
        limits = random_limits(rng, sys, 0.8)
        rates = {s: float(rng.uniform(0.05, 0.5)) / q[-1] for s in sys.inputs}  # tight
        cont = SystemContinuity(rates=rates, between=True, samples=int(rng.integers(1, 3)),
                                q_margin=float(rng.choice([0.0, 0.02])))
        kw = case_kwargs(rng, sys, q, objective)
        res = solve_system_lp(sys, q, limits, objective, continuity=cont, **kw)  # type: ignore[arg-type]
        used = res.between_check
        cont_used = dataclasses.replace(cont, q_samples=used["q_samples"] or Q_SAMPLES)
        status, _, pts, _ = independent(sys, q, limits, objective, cont_used, used["samples"], **kw)  # type: ignore
        assert res.status_values() == tuple(status)
        if pts.size < 2:
            continue
        objs = list(kw["outputs"]) if objective == "max-min-output" else ["lift"]
        ref, held = kw.get("reference"), kw.get("held")
        ys, w, s_star, total = guarded(sys, q, pts, limits, cont_used, used["samples"], objs, ref, held, weight_floor)
        s_mine = res.continuity_shortfall
        assert s_mine is not None
        assert s_mine == pytest.approx(s_star if s_star > 1e-9 else 0.0, abs=1e-6)
        obj = res.objective[pts]
        assert float(np.sum(obj)) == pytest.approx(total, rel=REL, abs=REL * float(np.sum(np.abs(ys))))
        # the floors hold to the LP's tolerance (Clarabel, 1e-9 on the scaled rows): measured 2.5e-7 of w at worst
        assert np.all(obj >= ys - s_mine * w * (1 + 1e-6) - 1e-6 * w)
        if s_mine > 1e-6:
            costly += 1
            j = res.continuity_shortfall_index
            assert j is not None and (ys[list(pts).index(j)] - res.objective[j]) / w[list(pts).index(j)] == \
                pytest.approx(s_mine, abs=1e-5)
    assert costly, "the rates must cost something somewhere, or the test tests nothing"


@pytest.mark.parametrize("objective", MAXIMISING)
def test_a_coupling_that_costs_nothing_keeps_every_pointwise_optimum(objective: str) -> None:
    rng = np.random.default_rng(41 + MAXIMISING.index(objective))
    sys = random_system(rng, 3, compliant=True)
    q = np.linspace(0.05, 1.0, 9) * min(sys.divergence_pressure(), 3000.0)
    limits = random_limits(rng, sys, 0.8)
    cont = SystemContinuity(rates={s: 1e6 / q[-1] for s in sys.inputs}, between=False)
    kw = case_kwargs(rng, sys, q, objective)
    res = solve_system_lp(sys, q, limits, objective, continuity=cont, **kw)  # type: ignore[arg-type]
    status, _, pts, _ = independent(sys, q, limits, objective, cont, 0, **kw)  # type: ignore[arg-type]
    assert pts.size >= 2
    objs = list(kw["outputs"]) if objective == "max-min-output" else ["lift"]
    ys = own_optima(sys, q, pts, limits, cont, objs, kw.get("reference"), kw.get("held"))
    assert res.continuity_shortfall == 0.0 and res.continuity_shortfall_index is None
    np.testing.assert_allclose(res.objective[pts], ys, rtol=REL, atol=REL * float(np.max(np.abs(ys))))


def test_the_reviewers_negative_lift_case_now_lifts_at_every_point() -> None:
    """three-surfaces, 20 deg per unit lambda, the tab without a deflection limit, no alpha or LE-incidence
    limit: the bare sum flew lambda 0.8-0.95 at -4.4 to -16 N; guarded, every solved point lifts (s* < 1), each
    at least (1 - s*) of its own pointwise optimum (HiGHS, per point)."""
    from gearing_opt.optimise.surfaces.schedule import solve_surfaces, surfaces_system
    from gearing_opt.files.surfaces import surfaces_problem_from_dict

    d = tomllib.loads((ROOT / "problems" / "three-surfaces.toml").read_text())
    d["schedule"]["deflection_rate_deg"] = 20.0
    for s in d["surface"]:
        if s["name"] == "tab":
            s.pop("deflection_deg")
    d["limits"].pop("alpha_deg")
    d["limits"].pop("le_incidence_deg")
    p = surfaces_problem_from_dict(d, file="three-surfaces-negative.toml")
    res = solve_surfaces(p, baselines=False)
    ok = np.array([s == "optimal" for s in res.status])
    lam = p.lambdas
    assert ok[(lam > 0.79) & (lam < 0.96)].all()
    lift = res.output("lift")[ok]
    assert np.all(lift > 0.0)
    s_star = res.lp.continuity_shortfall
    assert s_star is not None and 0.0 < s_star < 1.0
    sys = surfaces_system(p)
    pts = np.flatnonzero(ok)
    ys = own_optima(sys, p.q, pts, list(p.limits), SystemContinuity(between=False, q_margin=p.q_margin), ["lift"],
                    None, None)
    assert np.all(lift >= ys * (1 - s_star * (1 + 1e-6) - 1e-6))
    assert np.min(lift / ys) == pytest.approx(1 - s_star, abs=1e-6)


def test_the_summaries_report_the_shortfall_of_the_shipped_schedules() -> None:
    """three-surfaces and wing-uniform-aileron-le: summary.json's continuity_shortfall is 1 - the smallest ratio of
    the schedule's objective to each point's own optimum (HiGHS per point), reached where the summary says, and
    report.md states (1 - s*)."""
    import json
    from pathlib import Path

    from gearing_opt.optimise.surfaces.schedule import solve_surfaces, surfaces_system
    from gearing_opt.optimise.wing.schedule import solve_wing
    from gearing_opt.shell.output import render_surfaces_result
    from gearing_opt.report.wing import continuity_summary, wing_report_markdown
    from gearing_opt.files.surfaces import load_surfaces_problem
    from gearing_opt.wing.builder import wing_system
    from gearing_opt.files.wing import load_wing_problem

    p = load_surfaces_problem(Path(ROOT / "problems" / "three-surfaces.toml"))
    res = solve_surfaces(p, baselines=False)
    files = render_surfaces_result(res, figures=False)
    summary = json.loads(files["summary.json"])
    pts = np.flatnonzero([s == "optimal" for s in res.status])
    ys = own_optima(surfaces_system(p), p.q, pts, list(p.limits), SystemContinuity(between=False,
                    q_margin=p.q_margin), ["lift"], None, None)
    ratio = res.output("lift")[pts] / ys
    s = summary["continuity_shortfall"]
    assert s == pytest.approx(1 - float(np.min(ratio)), abs=1e-6) and s > 0.01
    at = summary["continuity_shortfall_lambda"]
    assert ratio[int(np.argmin(np.abs(p.lambdas[pts] - at)))] == pytest.approx(1 - s, abs=1e-6)
    assert f"(1 - s*) = {1 - s:.4g}" in files["report.md"].decode()

    w = load_wing_problem(ROOT / "problems" / "wing-uniform-aileron-le.toml")
    wr = solve_wing(w)
    c = continuity_summary(wr)
    ok = np.flatnonzero([st == "optimal" for st in wr.schedule.status_values()])
    yw = own_optima(wing_system(w.model), w.q, ok, list(w.limits), SystemContinuity(between=False, q_margin=w.q_margin),
                    ["roll_moment"], None, None)
    rw = wr.schedule.output("roll_moment")[ok] / yw
    assert c["continuity_shortfall"] == pytest.approx(1 - float(np.min(rw)), abs=1e-6)
    k = int(np.argmin(np.abs(w.q[ok] - c["continuity_shortfall_dynamic_pressure_Pa"])))
    assert rw[k] == pytest.approx(1 - c["continuity_shortfall"], abs=1e-6)
    assert f"(1 - s*) = {1 - c['continuity_shortfall']:.4g}" in wing_report_markdown(wr, figures=False)
