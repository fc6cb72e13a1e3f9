"""The continuity guard (docs/schedule.md, "The continuity guard"): a coupled schedule never sacrifices single
points for the sum.

Independent method: every row is built from :func:`gearing_opt.static_response` at unit commands (as in
tests/test_continuity.py, not from ``linear_maps``, ``optimise.limits``, ``optimise.continuity`` or
``optimise.guard``) and the three LPs are solved by ``scipy.optimize.linprog(method="highs")``: each point's
own optimum L*_i (its grid-point and q_margin rows only), stage 1 (minimise s with L_i >= L*_i - s w_i and
every coupling row) and stage 2 (the largest total lift with L_i >= L*_i - (s* (1 + 1e-6) + 1e-9) w_i).
Guards against: a sum objective that sacrifices single points, weights that are not max(|L*_i|, 1e-6 max|L*|),
a pointwise optimum that keeps the coupling rows, and a stage 2 that drops the floors.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import linprog

import gearing_opt as go
from gearing_opt.optimise.pair_rows import Q_SAMPLES
from gearing_opt.optimise.section.convex import solve_convex
from gearing_opt.optimise.section.robust import scenario_problems
from .test_convex_reference import _bounded_outputs, _unit_maps, included, random_continuity_problem

K = 8  # interior samples per interval, passed to the optimiser and rebuilt here
CONSTANT = ("te_command", "le_command")
TOL = 1e-6


_problem = random_continuity_problem


class _Rows:
    """Rows ``A x <= b`` on x = (u_0, ..., u_{n-1}, t_0, ..., t_{n-1}) (t: each point's worst lift [N]),
    per point (``own[j]``) and coupling (``pair``)."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.own: list[list[tuple[np.ndarray, float]]] = [[] for _ in range(n)]
        self.pair: list[tuple[np.ndarray, float]] = []

    def row(self, coef: dict[int, np.ndarray], t: dict[int, float] | None = None) -> np.ndarray:
        r = np.zeros(3 * self.n)
        for j, c in coef.items():
            r[2 * j:2 * j + 2] += c
        for j, v in (t or {}).items():
            r[2 * self.n + j] += v
        return r


def _reference_rows(p, problems, rate: float | None):
    """The rows of the te/le schedule in every scenario problem (one for te/le objectives)."""
    lam = p.lambdas()
    inc = included(p, lam, problems) & (lam * (1 + p.limits.q_margin) <= (1 - p.limits.divergence_margin) * min(
        go.lambda_divergence_effective(q) if math.isfinite(go.lambda_divergence_effective(q)) else np.inf
        for q in problems))
    idx = np.flatnonzero(inc)
    n = idx.size
    held = p.schedule.objective == "max-control-power"
    rs = _Rows(n)
    pairs = [j for j in range(n - 1) if idx[j + 1] == idx[j] + 1]
    for q in problems:
        for j, i in enumerate(idx):
            lams = [lam[i]] + [lam[i] * (1 + s * q.limits.q_margin) for s in Q_SAMPLES if q.limits.q_margin > 0]
            for ll in lams:
                for name, coef, bound in _bounded_outputs(q, np.array([ll])):
                    if ll != lam[i] and name in CONSTANT:
                        continue
                    for sg in (1.0, -1.0):
                        rs.own[j].append((rs.row({j: sg * coef[0]}), bound))
            maps = _unit_maps(q, lam[idx])
            rs.own[j].append((rs.row({j: -maps["lift"][j]}, {j: 1.0}), 0.0))  # t_j <= lift_j
        if p.schedule.between_points:
            for j in pairs:
                for tt in np.arange(1, K + 1) / (K + 1):
                    ll = (1 - tt) * lam[idx[j]] + tt * lam[idx[j + 1]]
                    for name, coef, bound in _bounded_outputs(q, np.array([ll])):
                        if name in CONSTANT:
                            continue
                        for sg in (1.0, -1.0):
                            rs.pair.append((rs.row({j: sg * (1 - tt) * coef[0], j + 1: sg * tt * coef[0]}), bound))
        if rate is not None:
            maps = _unit_maps(q, lam[idx])
            for j in pairs:
                d = rate * (lam[idx[j + 1]] - lam[idx[j]])
                for key in (("gamma",) if held else ("beta", "gamma")):
                    mp = maps[key]
                    for sg in (1.0, -1.0):
                        rs.pair.append((rs.row({j: -sg * mp[j], j + 1: sg * mp[j + 1]}), d))
    eq = None
    if held:
        beta = _unit_maps(p, lam[idx])["beta"]
        eq = (np.array([rs.row({j: beta[j]}) for j in range(n)]), np.full(n, p.schedule.te_deflection))
    return inc, idx, rs, eq


def _lp(c, rows, eq, extra=()):
    a = np.array([r for r, _ in rows] + [r for r, _ in extra])
    b = np.array([v for _, v in rows] + [v for _, v in extra])
    kw = {} if eq is None else {"A_eq": eq[0], "b_eq": eq[1]}
    res = linprog(c, A_ub=a, b_ub=b, bounds=[(None, None)] * c.size, method="highs", **kw)
    assert res.status == 0, res.message
    return res


def _guard_reference(p, problems, rate):
    """(included mask, L* [N], w, s*, stage-2 total lift [N]) by HiGHS."""
    inc, idx, rs, eq = _reference_rows(p, problems, rate)
    n = idx.size
    lstar = np.zeros(n)
    for j in range(n):  # each point alone: its own rows, the others' variables fixed at 0 by an equality
        c = np.zeros(3 * n)
        c[2 * n + j] = -1.0
        others = [k for k in range(n) if k != j]
        fix = np.zeros((3 * len(others), 3 * n))
        for r, k in enumerate(others):
            fix[3 * r, 2 * k], fix[3 * r + 1, 2 * k + 1], fix[3 * r + 2, 2 * n + k] = 1.0, 1.0, 1.0
        e = (fix, np.zeros(fix.shape[0]))
        if eq is not None:
            e = (np.vstack([fix, eq[0][j:j + 1]]), np.concatenate([e[1], eq[1][j:j + 1]]))
        lstar[j] = -_lp(c, rs.own[j], e).fun
    w = np.maximum(np.abs(lstar), 1e-6 * np.abs(lstar).max())
    own = [r for rows in rs.own for r in rows]
    # stage 1: variables (x, s)
    widen = lambda rows: [(np.append(r, 0.0), v) for r, v in rows]  # noqa: E731
    guard = []
    for j in range(n):
        r = np.zeros(3 * n + 1)
        r[2 * n + j], r[-1] = -1.0, -w[j]
        guard.append((r, -lstar[j]))
    c1 = np.zeros(3 * n + 1)
    c1[-1] = 1.0
    eq1 = None if eq is None else (np.hstack([eq[0], np.zeros((n, 1))]), eq[1])
    s = _lp(c1, widen(own) + widen(rs.pair), eq1, guard).fun
    floors = []
    for j in range(n):
        r = np.zeros(3 * n)
        r[2 * n + j] = -1.0
        floors.append((r, -(lstar[j] - (max(s, 0.0) * (1 + 1e-6) + 1e-9) * w[j])))
    c2 = np.zeros(3 * n)
    c2[2 * n:] = -1.0
    total = -_lp(c2, own + rs.pair, eq, floors).fun
    return inc, lstar, w, s, total


def _worst_lift(p, problems, sch, ok):
    lam = sch["lambda"].to_numpy()[ok]
    bc, gc = np.radians(sch["beta_cmd_deg"].to_numpy()[ok]), np.radians(sch["gamma_cmd_deg"].to_numpy()[ok])
    return np.min([go.static_response(q, lam, bc, gc).lift for q in problems], axis=0)


CASES = [(s, obj, rate, qm) for s in range(3) for obj in ("max-lift", "max-control-power", "robust-max-lift")
         for rate, qm in ((20.0, 0.0), (40.0, 0.01))]


@pytest.mark.parametrize("seed,objective,rate,qm", CASES)
def test_guard_matches_highs_stages(seed: int, objective: str, rate: float, qm: float) -> None:
    """Tight rates on random compliant problems: s* equals HiGHS's stage 1 to 1e-6, the total lift HiGHS's
    stage 2 to 1e-6 (relative), and every point's (worst-scenario) lift, re-evaluated by static_response, is at
    least L*_i - s* w_i (1 + 1e-6) (to the solver's tolerance); the reported lambda is where the schedule's
    relative shortfall reaches s*."""
    robust = objective == "robust-max-lift"
    p = _problem(300 + seed, objective, rate, qm,
                 scenarios=["paper-numerical", "paper-experimental"] if robust else None)
    problems = [q for _, q in scenario_problems(p)] if robust else [p]
    res = solve_convex(p, interior_samples=K)
    inc, lstar, w, s, total = _guard_reference(p, problems, math.radians(rate))
    sch = res.schedule
    ok = (sch["status"] == "optimal").to_numpy()
    assert np.array_equal(ok, inc), sch[["lambda", "status", "active_constraints"]]
    got_s = res.summary["continuity_shortfall"]
    assert abs(got_s - max(s, 0.0)) <= TOL, (got_s, s)
    lift = _worst_lift(p, problems, sch, ok)
    assert abs(lift.sum() - total) <= TOL * max(abs(total), 1e-3), (lift.sum(), total)
    # the solver's feasibility tolerance (1e-9 on rows scaled by the largest lift coefficient): 2e-8 of the
    # largest pointwise optimum; measured at most 1.4e-8 (robust-max-lift: the stacked max-min-output LP)
    assert np.all(lift >= lstar - max(s, 0.0) * w * (1 + 1e-6) - 2e-8 * np.abs(lstar).max())
    if s > 1e-9:  # where the schedule's relative shortfall is largest
        k = int(np.argmax((lstar - lift) / w))
        at = res.summary["continuity_shortfall_lambda"]
        assert at is not None and ((lstar - lift) / w)[k] >= s * (1 - 1e-3)
        j = int(np.flatnonzero(np.isclose(sch["lambda"].to_numpy()[ok], at))[0])
        assert (lstar[j] - lift[j]) / w[j] >= s * (1 - 1e-3)


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("objective", ["max-lift", "max-control-power"])
def test_loose_rate_gives_the_pointwise_optimum(seed: int, objective: str) -> None:
    """A loose rate (1e5 deg per unit lambda) and no between-point rows: s* = 0 (to 1e-9) and every point's
    lift equals its own pointwise optimum (HiGHS) to 1e-6 relative."""
    p = _problem(400 + seed, objective, 1e5, 0.01, between=False)
    res = solve_convex(p, interior_samples=K)
    inc, lstar, w, s, _ = _guard_reference(p, [p], math.radians(1e5))
    sch = res.schedule
    ok = (sch["status"] == "optimal").to_numpy()
    assert np.array_equal(ok, inc)
    assert abs(s) <= 1e-9 and 0.0 <= res.summary["continuity_shortfall"] <= 1e-9
    assert res.summary["continuity_shortfall_lambda"] is None
    lift = _worst_lift(p, [p], sch, ok)
    np.testing.assert_allclose(lift, lstar, rtol=TOL, atol=TOL * np.abs(lstar).max())


def test_no_coupling_rows_reports_zero_and_min_effort_null() -> None:
    """No rate and between_points = false: continuity_shortfall = 0 (nothing couples); min-effort: null."""
    p = _problem(500, "max-lift", None, 0.02, between=False)
    s = solve_convex(p).summary
    assert s["continuity_shortfall"] == 0.0 and s["continuity_shortfall_lambda"] is None
    q = _problem(501, "min-effort", 30.0, 0.0)
    assert solve_convex(q).summary["continuity_shortfall"] is None


def test_paper_problem_no_longer_sacrifices_one_point(tmp_path) -> None:
    """The review's case: paper-ec-m0.08595 (rate 100) gave up 0.234 N at lambda 0.95 alone (its whole cost).
    Guarded, no point gives up more than s* of its own pointwise optimum (pointwise_lift_N here keeps the
    between-point rows, so it is at most that optimum) and the largest single loss is smaller."""
    p = go.load_problem("problems/paper-ec-m0.08595.toml")
    res = go.solve(p)
    sch = res.schedule[res.schedule["status"] == "optimal"]
    s = res.summary["continuity_shortfall"]
    assert 0.0 < s < 0.2
    gap = (sch["pointwise_lift_N"] - sch["lift_N"]).to_numpy()
    assert gap.max() < 0.2
    assert np.all(sch["lift_N"].to_numpy() >= (1 - s) * sch["pointwise_lift_N"].to_numpy() - 1e-6)
    # summary.json and report.md say it, with the number
    from gearing_opt.shell.output import write_result

    import json

    folder = write_result(res, tmp_path / "out", figures=False)
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["continuity_shortfall"] == pytest.approx(s, rel=1e-9)
    assert summary["continuity_shortfall_lambda"] == pytest.approx(0.95)
    md = (folder / "report.md").read_text()
    cost = md.split("## Cost of continuity")[1]
    assert f"Every point reaches at least (1 - s*) = {1 - s:.4g} of its own pointwise optimum" in cost
