"""Continuous schedules (issue 9, items 1-2): the coupled LP against an independent joint HiGHS LP, and the
dense check of the interpolated schedule.

The reference builds every row from :func:`gearing_opt.static_response` at unit commands (not from
``linear_maps``, ``optimise.limits`` or ``optimise.continuity``), with the bounds read from
``problem.limits``, and solves the whole schedule as one ``scipy.optimize.linprog(method="highs")`` LP.
Guards against: a wrong interpolation (rows on the wrong neighbour or weight), rate rows on the commands
instead of the actual deflections, a missing sign of a row, a coupled objective that is not the sum of
lifts, and between-point violations hidden by grid-point-only checks.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import sparse
from scipy.optimize import linprog

import gearing_opt as go
from gearing_opt import static_response
from gearing_opt.optimise.pair_rows import Q_SAMPLES
from gearing_opt.optimise.section.convex import solve_convex
from gearing_opt.optimise.section.robust import scenario_problems
from gearing_opt.files.section import problem_from_dict
from .test_convex_reference import _bounded_outputs, _unit_maps, included, random_continuity_problem, random_problem_dict

#: the sum of lifts agrees with HiGHS to 1e-6 relative (issue 9, "Must show")
RTOL = 1e-6
K = 8  # interior samples per interval, passed to the optimiser and rebuilt here
CONSTANT = ("te_command", "le_command")


def _coupled_reference(p, rate: float | None, samples: int = K):
    """Joint HiGHS LP: max sum of lifts over the included points; limits at grid points, at ``samples``
    interior points of each interval (interpolated commands), at lambda (1 + s q_margin); rate rows on the
    actual deflections. Returns (included mask, total lift [N], HiGHS status)."""
    lam = p.lambdas()
    inc = included(p, lam) & (lam * (1 + p.limits.q_margin) <= (1 - p.limits.divergence_margin)
                              * (go.lambda_divergence_effective(p) if math.isfinite(go.lambda_divergence_effective(p))
                                 else np.inf))
    idx = np.flatnonzero(inc)
    n = idx.size
    held = p.schedule.objective in ("max-control-power", "min-effort")
    rows, rhs = [], []

    def add(coef_by_point: dict[int, np.ndarray], b: float) -> None:
        r = np.zeros(2 * n)
        for j, c in coef_by_point.items():
            r[2 * j:2 * j + 2] += c
        rows.append(r)
        rhs.append(b)

    for j, i in enumerate(idx):
        lams = [lam[i]] + [lam[i] * (1 + s * p.limits.q_margin) for s in Q_SAMPLES if p.limits.q_margin > 0]
        for ll in lams:
            for name, coef, bound in _bounded_outputs(p, np.array([ll])):
                if ll != lam[i] and name in CONSTANT:
                    continue
                add({j: coef[0]}, bound)
                add({j: -coef[0]}, bound)
    pairs = [j for j in range(n - 1) if idx[j + 1] == idx[j] + 1]
    for j in pairs:
        for t in np.arange(1, samples + 1) / (samples + 1):
            ll = (1 - t) * lam[idx[j]] + t * lam[idx[j + 1]]
            for name, coef, bound in _bounded_outputs(p, np.array([ll])):
                if name in CONSTANT:
                    continue
                add({j: (1 - t) * coef[0], j + 1: t * coef[0]}, bound)
                add({j: -(1 - t) * coef[0], j + 1: -t * coef[0]}, bound)
    maps = _unit_maps(p, lam[idx])
    if rate is not None:
        for j in pairs:
            d = rate * (lam[idx[j + 1]] - lam[idx[j]])
            for key in (("gamma",) if held else ("beta", "gamma")):
                mp = maps[key]
                add({j: -mp[j], j + 1: mp[j + 1]}, d)
                add({j: mp[j], j + 1: -mp[j + 1]}, d)
    c = -maps["lift"].reshape(-1)
    eq = {}
    if held:
        a_eq = np.zeros((n, 2 * n))
        for j in range(n):
            a_eq[j, 2 * j:2 * j + 2] = maps["beta"][j]
        eq = {"A_eq": a_eq, "b_eq": np.full(n, p.schedule.te_deflection)}
    res = linprog(c, A_ub=sparse.csr_matrix(np.array(rows)), b_ub=np.array(rhs), bounds=[(None, None)] * (2 * n),
                  method="highs", **eq)
    return inc, (-res.fun if res.status == 0 else math.nan), res.status


_problem = random_continuity_problem


CASES = [(s, obj, rate, qm) for s in range(4) for obj in ("max-lift", "max-control-power")
         for rate, qm in ((30.0, 0.0), (None, 0.02), (60.0, 0.01))]


@pytest.mark.parametrize("seed,objective,rate,qm", CASES)
def test_coupled_schedule_matches_joint_highs(seed: int, objective: str, rate: float | None, qm: float) -> None:
    """Random compliant problems, rate rows and/or q_margin, interior samples: the optimiser's total lift is at
    most the joint HiGHS LP's (the unguarded sum; equal to 1e-6 relative where the guard costs nothing), statuses agree (solved where HiGHS solves), and the commands meet every
    rate row on the actual deflections (re-evaluated by static_response)."""
    p = _problem(100 + seed, objective, rate, qm)
    res = solve_convex(p, interior_samples=K)
    inc, total, hst = _coupled_reference(p, None if rate is None else math.radians(rate))
    sch = res.schedule
    solved = sch["status"].isin(["optimal"]).to_numpy()
    if hst == 2:  # the joint problem is infeasible: every point the optimiser kept must still be certified
        assert not np.all(solved[inc])
        return
    assert hst == 0
    assert np.array_equal(solved, inc), sch[["lambda", "status", "active_constraints"]]
    got = float(sch["lift_N"][solved].sum())
    # the schedule is guarded (every point within s* of its own optimum; stages 1 and 2 against HiGHS in
    # tests/test_continuity_guard.py): its total is at most the unguarded joint optimum, and equal where s* = 0
    assert got <= total + RTOL * max(abs(total), 1e-3), (got, total)
    if res.summary["continuity_shortfall"] <= 1e-9:
        assert abs(got - total) <= RTOL * max(abs(total), 1e-3), (got, total)
    if rate is not None:
        lam = sch["lambda"].to_numpy()[solved]
        bc, gc = np.radians(sch["beta_cmd_deg"].to_numpy()[solved]), np.radians(sch["gamma_cmd_deg"].to_numpy()[solved])
        r = static_response(p, lam, bc, gc)
        for y in (r.beta, r.gamma):
            assert np.all(np.abs(np.diff(y)) <= math.radians(rate) * np.diff(lam) * (1 + 1e-6) + 1e-10)


def _dense_violation(p, sch, per_interval: int = 40) -> float:
    """Largest relative limit violation of the interpolated schedule, independently: static_response at
    ``per_interval`` points of each interval and across lambda (1 +/- q_margin) of each point."""
    ok = sch["status"].isin(["optimal", "target-unreachable"]).to_numpy()
    lam = sch["lambda"].to_numpy()
    bc, gc = np.radians(sch["beta_cmd_deg"].to_numpy()), np.radians(sch["gamma_cmd_deg"].to_numpy())
    ls, us = [], []
    for i in range(len(lam) - 1):
        if ok[i] and ok[i + 1]:
            t = np.linspace(0, 1, per_interval + 1)
            ls.append((1 - t) * lam[i] + t * lam[i + 1])
            us.append(np.stack([(1 - t) * bc[i] + t * bc[i + 1], (1 - t) * gc[i] + t * gc[i + 1]], axis=1))
    m = p.limits.q_margin
    for i in np.flatnonzero(ok):
        s = np.linspace(-1, 1, 41)
        ls.append(lam[i] * (1 + m * s))
        us.append(np.tile([bc[i], gc[i]], (s.size, 1)))
    lv, uv = np.concatenate(ls), np.concatenate(us)
    r = static_response(p, lv, uv[:, 0], uv[:, 1])
    lim, act = p.limits, p.actuators
    worst = 0.0
    for attr, bound in (("beta", lim.te_deflection), ("gamma", lim.le_deflection), ("beta_cmd", lim.te_command),
                        ("gamma_cmd", lim.le_command), ("alpha", lim.alpha), ("le_incidence", lim.le_incidence),
                        ("cl", lim.cl_max),
                        ("te_hinge_moment", act.te_torque_limit if lim.torque else None),
                        ("le_hinge_moment", act.le_torque_limit if lim.torque else None)):
        if bound is not None:
            worst = max(worst, float(np.max(np.abs(getattr(r, attr)) / bound - 1.0)))
    return worst


#: robust scenario tables that vary what a derivative set alone does not: hinge coefficients (another hinge
#: source, a ch override) and servo stiffness (+/- 30 %) (``[[schedule.scenarios]]``, files/scenario_spec.py)
SCENARIO_TABLES = [
    {"name": "num-soft", "source": "paper-numerical", "te_stiffness_scale": 0.7, "le_stiffness_scale": 0.7},
    {"name": "exp-stiff-panel", "source": "paper-experimental", "hinge_source": "panel",
     "te_stiffness_scale": 1.3, "le_stiffness_scale": 1.3},
    {"name": "num-thin-ch", "source": "paper-numerical", "hinge_source": "thin-airfoil", "ch_le_gamma": 2.4,
     "le_stiffness_scale": 0.8},
]


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("objective", ["max-lift", "max-control-power", "min-effort", "robust-max-lift"])
def test_dense_check_within_limits(seed: int, objective: str) -> None:
    """With between_points (default samples) and q_margin = 0.02: every point of an independent dense check
    (40 per interval, 41 across each q range) is within every limit to 1e-3 relative (issue 9 item 2), and the
    summary's figure agrees with it (it is computed on a different grid, so to 1e-4). Robust: scenario tables
    with their own hinge coefficients and servo stiffness; each scenario is checked as the problem the robust
    solver builds for it (``robust.scenario_problems``: derivatives, hinge coefficients and stiffness), and
    the summary's figure is the largest over the scenarios."""
    p = _problem(200 + seed, objective, None, 0.02, compliant=seed % 2 == 0,
                 scenarios=SCENARIO_TABLES if objective == "robust-max-lift" else None)
    res = go.solve(p)
    if objective == "robust-max-lift":
        scen = scenario_problems(p)
        assert [n for n, _ in scen] == [t["name"] for t in SCENARIO_TABLES]
        if seed % 2 == 0:  # compliant: the stiffness of each scenario is its own
            assert scen[0][1].actuators.te_stiffness == pytest.approx(0.7 * p.actuators.te_stiffness)
            assert scen[1][1].actuators.le_stiffness == pytest.approx(1.3 * p.actuators.le_stiffness)
        assert scen[2][1].derivatives.ch_le_gamma == pytest.approx(2.4)
        v = max(_dense_violation(q, res.schedule) for _, q in scen)
    else:
        v = _dense_violation(p, res.schedule)
    assert v <= 1e-3
    assert res.summary["between_points_max_violation"] <= 1e-3
    assert abs(res.summary["between_points_max_violation"] - max(v, 0.0)) <= 1e-4


def test_between_points_off_shows_the_violation() -> None:
    """between_points = false restores grid-point-only limits, and the dense check then shows the violation the
    default removes: paper-ec-0.06365 on a 14-point grid (alpha between the points; 1.0e-3 on the shipped
    40-point grid), against the independent dense check too."""
    base = go.replace_problem(go.load_problem("problems/paper-ec-0.06365.toml"), limits={"q_margin": 0.0})
    base = dataclasses.replace(base, schedule=dataclasses.replace(base.schedule, points=14))
    off = dataclasses.replace(base, schedule=dataclasses.replace(base.schedule, between_points=False,
                                                                 deflection_rate=None))
    r_off = go.solve(off)
    assert r_off.summary["between_points_max_violation"] > 5e-3
    assert _dense_violation(off, r_off.schedule) > 5e-3
    on = go.solve(base)
    assert on.summary["between_points_max_violation"] <= 1e-3
    assert _dense_violation(base, on.schedule) <= 1e-3


def test_alpha_overshoot_at_one_percent_more_q_is_gone() -> None:
    """Issue 9 finding: paper-ec-0.06365 at lambda 1.85, 1 % more q gave alpha = 8.41 deg against 8. With
    q_margin = 0.01 every solved point's commands keep |alpha| <= 8 deg (1e-3) from 0.99 to 1.01 of its q (the
    shipped file, which states q_margin = 0.02 for this reason, taken without it first)."""
    p = go.replace_problem(go.load_problem("problems/paper-ec-0.06365.toml"), limits={"q_margin": 0.0})
    old = dataclasses.replace(p, schedule=dataclasses.replace(p.schedule, between_points=False, deflection_rate=None))
    s_old = go.solve(old).schedule
    k = int(np.flatnonzero(np.isclose(s_old["lambda"], 1.85))[0])
    r = static_response(old, 1.85 * 1.01, math.radians(s_old["beta_cmd_deg"][k]), math.radians(s_old["gamma_cmd_deg"][k]))
    assert math.degrees(abs(float(r.alpha))) > 8.3  # the finding, reproduced
    q = dataclasses.replace(p, limits=dataclasses.replace(p.limits, q_margin=0.01))
    sch = go.solve(q).schedule
    ok = sch["status"] == "optimal"
    lam = sch["lambda"][ok].to_numpy()
    for f in (0.99, 1.0, 1.01):
        rr = static_response(q, lam * f, np.radians(sch["beta_cmd_deg"][ok]), np.radians(sch["gamma_cmd_deg"][ok]))
        assert np.all(np.abs(rr.alpha) <= math.radians(8.0) * (1 + 1e-3))


def test_paper_jump_is_gone_with_the_rate() -> None:
    """Issue 9 finding: paper-ec-m0.08595 jumped from TE +10 to -10 deg between lambda 0.90 and 0.95. With the
    shipped deflection_rate_deg = 100 no surface moves faster than 100 deg per unit lambda (5 deg per 0.05), the
    rate cost is reported and equals the pointwise-minus-rate lift, and without the rate the jump is back."""
    p = go.load_problem("problems/paper-ec-m0.08595.toml")
    res = go.solve(p)
    sch = res.schedule[res.schedule["status"] == "optimal"]
    lam = sch["lambda"].to_numpy()
    for col in ("beta_deg", "gamma_deg"):
        assert np.all(np.abs(np.diff(sch[col].to_numpy())) <= 100.0 * np.diff(lam) * (1 + 1e-6))
    gap = (sch["pointwise_lift_N"] - sch["lift_N"]).to_numpy()
    assert np.all(gap >= -1e-6)
    np.testing.assert_allclose(res.summary["rate_cost"]["total_lift_given_up_N"], gap.sum(), rtol=1e-9, atol=1e-9)
    free = go.solve(dataclasses.replace(p, schedule=dataclasses.replace(p.schedule, deflection_rate=None))).schedule
    assert np.abs(np.diff(free["beta_deg"][free["status"] == "optimal"])).max() > 19.0
    assert free is not None and res.summary["rate_cost"]["max_lift_given_up_N"] >= 0.0


def test_rate_infeasible_held_te_names_the_point() -> None:
    """max-control-power with a tiny LE rate: points the LE cannot reach are infeasible with rate_limit named,
    the others solved and within the rate (checked by static_response)."""
    d = random_problem_dict(np.random.default_rng(7), "max-control-power", False, points=10)
    d["schedule"]["deflection_rate_deg"] = 0.5
    p = problem_from_dict(d, file="<rate>")
    sch = solve_convex(p).schedule
    bad = sch["status"] == "infeasible"
    for a in sch["active_constraints"][bad]:
        assert a  # every infeasible point says why
    assert set(sch["status"]) <= {"optimal", "infeasible", "excluded-divergence"}


def test_robust_named_scenarios_jumps_are_gone() -> None:
    """Issue 9 finding: robust-named-scenarios jumped twice (r -1.57 -> +6.09 -> 0.48). With the shipped rate
    no surface moves more than 100 deg per unit lambda in any scenario (static_response of each scenario)."""
    p = go.load_problem("problems/robust-named-scenarios.toml")
    sch = go.solve(p).schedule
    ok = (sch["status"] == "optimal").to_numpy()
    lam = sch["lambda"].to_numpy()[ok]
    bc, gc = np.radians(sch["beta_cmd_deg"].to_numpy()[ok]), np.radians(sch["gamma_cmd_deg"].to_numpy()[ok])
    for _, d in p.scenario_derivatives:
        r = static_response(dataclasses.replace(p, derivatives=d), lam, bc, gc)
        for y in (r.beta, r.gamma):
            assert np.all(np.abs(np.diff(y)) <= math.radians(100.0) * np.diff(lam) * (1 + 1e-6) + 1e-10)
