"""The convex schedule optimiser against an independent per-point HiGHS LP, and its properties.

Guards against: a wrong formulation (sign of an objective, a missing limit row, the held-TE
equality on the wrong deflection), solver inaccuracy beyond what the contract tolerates, a point
reported that violates a limit, statuses that disagree with an exact LP solver, a tie-break that
is not deterministic, and results that depend on data they must not depend on (issue 4,
"Must show").
"""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np

from gearing_opt.jsonutil import to_jsonable
import pandas as pd
import pytest

import gearing_opt as go
from gearing_opt import static_response
from gearing_opt.optimise.section.convex import solve_convex
from gearing_opt.optimise.limits import check_limits
from gearing_opt.files.section import problem_from_dict
from .test_convex_reference import highs_reference, random_problem, random_problem_dict

OBJECTIVES = ("max-lift", "max-control-power", "min-effort", "robust-max-lift")
CASES = [(obj, compliant, seed, False) for obj in OBJECTIVES for compliant in (False, True) for seed in (0, 1)]
# weak servos: held-TE points that no command can reach (status infeasible) are compared too
CASES += [(obj, compliant, 2, True) for obj in ("max-control-power", "min-effort") for compliant in (False, True)]

#: agreement with HiGHS on the optimal lift: 1e-6 relative (issue 4), with the relative error
#: taken against max(|lift|, 1e-3 N) so that points where the optimum is ~0 (lambda = 0, or
#: the held-TE lift passing through reversal) are not judged on noise
RTOL = 1e-6
FLOOR_N = 1e-3


def _solve(p, backend="clarabel"):
    return solve_convex(p, backend=backend)


@pytest.mark.parametrize("objective,compliant,seed,weak", CASES)
def test_agrees_with_per_point_highs(objective: str, compliant: bool, seed: int, weak: bool) -> None:
    """20 random problems x 15 points = 300 points: statuses equal, optimal lift to 1e-6 relative,
    min-effort's |gamma| to 1e-6 relative, and every returned point inside every limit when
    re-evaluated by ``static_response`` (the model layer, 1e-7 relative)."""
    rng = np.random.default_rng(1000 * OBJECTIVES.index(objective) + 10 * compliant + seed)
    p = random_problem(rng, objective, compliant, weak_servos=weak)
    res = _solve(p)
    status, lift, gam = highs_reference(p)
    sch = res.schedule
    assert list(sch["status"]) == status
    ok = np.array([s in ("optimal", "target-unreachable") for s in status])
    err = np.abs(sch["lift_N"].to_numpy()[ok] - lift[ok]) / np.maximum(np.abs(lift[ok]), FLOOR_N)
    assert np.all(err <= RTOL), (err.max(), sch[ok])
    if objective == "min-effort":
        opt = np.array([s == "optimal" for s in status])
        g = np.abs(np.radians(sch["gamma_deg"].to_numpy()[opt]))
        np.testing.assert_allclose(g, gam[opt], rtol=RTOL, atol=1e-9)
    # certification, independently: commands -> model layer -> limits
    lam = p.lambdas()
    solved = np.array([s in ("optimal", "target-unreachable") for s in status])
    bc, gc = np.radians(sch["beta_cmd_deg"].to_numpy()), np.radians(sch["gamma_cmd_deg"].to_numpy())
    probs = [p] if objective != "robust-max-lift" else \
        [dataclasses.replace(p, derivatives=d) for _, d in p.scenario_derivatives]
    for q in probs:
        resp = static_response(q, lam[solved], bc[solved], gc[solved])
        assert check_limits(q, resp) == [[] for _ in range(int(solved.sum()))]
    assert set(sch["status"]) <= {"optimal", "excluded-divergence", "target-unreachable", "infeasible"}


def test_cvxpy_backend_agrees_with_clarabel_api() -> None:
    """The same LPs through cvxpy (Clarabel underneath) give the same schedule to 1e-7."""
    p = random_problem(np.random.default_rng(7), "max-lift", True)
    a, b = _solve(p, "clarabel").schedule, _solve(p, "cvxpy").schedule
    assert list(a["status"]) == list(b["status"])
    np.testing.assert_allclose(a["lift_N"], b["lift_N"], rtol=1e-7, atol=1e-9)


def test_deterministic_to_the_byte() -> None:
    """Two solves of one problem give byte-identical tables (contract: deterministic results)."""
    p = random_problem(np.random.default_rng(3), "robust-max-lift", True)
    r1, r2 = _solve(p), _solve(p)
    assert r1.schedule.to_csv(index=False) == r2.schedule.to_csv(index=False)
    assert r1.baselines.to_csv(index=False) == r2.baselines.to_csv(index=False)
    s1 = to_jsonable({k: v for k, v in r1.summary.items() if k != "timing"})  # NaN != NaN: compare encoded
    s2 = to_jsonable({k: v for k, v in r2.summary.items() if k != "timing"})
    assert s1 == s2


def _cl_max_bound_problem() -> dict:
    """cl_max binds over the whole schedule, so every optimum is an edge (lift = q S C_L)."""
    return {"section": {"chord": 0.381, "span": 0.5945, "k_alpha": 7.445, "k_h": 2844.0, "e_over_c": -0.08595},
            "limits": {"te_deflection_deg": 20.0, "le_deflection_deg": 25.0, "cl_max": 0.3, "torque": False},
            # the pointwise tie-break is what this pins (the edge is scanned point by point)
            "schedule": {"lambda": [0.1, 0.6], "points": 6, "objective": "max-lift", "between_points": False}}


def test_tie_break_gives_smallest_deflections_on_an_optimal_edge() -> None:
    """Where C_L,max binds, lift is the same along an edge; the reported point must be the one with
    the least |beta| + |gamma|. Checked against a brute-force scan of the edge (1e-6 rad)."""
    p = problem_from_dict(_cl_max_bound_problem(), file="<edge>")
    res = _solve(p)
    sch = res.schedule
    assert all("cl_max" in a for a in sch["active_constraints"])
    np.testing.assert_allclose(sch["cl"], 0.3, rtol=1e-8)
    lam = p.lambdas()
    for k, lk in enumerate(lam):
        # on the edge C_L = 0.3, parametrise by actual beta and scan
        rb, rg = static_response(p, lk, 1.0, 0.0), static_response(p, lk, 0.0, 1.0)
        bc = np.linspace(-math.radians(20), math.radians(20), 400001)
        gc = (0.3 - rb.cl * bc) / rg.cl
        keep = np.abs(gc) <= np.pi / 2  # static_response takes commands up to pi/2 rad
        bc, gc = bc[keep], gc[keep]
        r = static_response(p, lk, bc, gc)
        ok = (np.abs(r.beta) <= math.radians(20)) & (np.abs(r.gamma) <= math.radians(25))
        best = float(np.min(np.abs(r.beta[ok]) + np.abs(r.gamma[ok])))
        got = math.radians(abs(sch["beta_deg"][k]) + abs(sch["gamma_deg"][k]))
        assert got <= best + 1e-6


@pytest.mark.parametrize("objective", ["max-lift", "max-control-power"])
def test_optimum_at_least_every_feasible_baseline(objective: str) -> None:
    """The optimum is at least every fixed-gearing baseline the same limits allow, at every lambda
    (max-lift: |baseline lift|, since -b is feasible too; max-control-power: baselines whose TE
    reached the held deflection). 1e-9 relative slack for the solver."""
    for seed in range(4):
        rng = np.random.default_rng(500 + seed)
        d = random_problem_dict(rng, objective, compliant=bool(seed % 2), points=12)
        d["compare"] = {"gearing": [0.0, "reversal-free", "rigid", -2.0, 1.0]}
        p = problem_from_dict(d, file="<random>")
        res = _solve(p)
        sch = res.schedule.set_index("lambda")
        for _, row in res.baselines.iterrows():
            if not np.isfinite(row["lift_N"]) or sch.loc[row["lambda"], "status"] != "optimal":
                continue
            opt = sch.loc[row["lambda"], "lift_N"]
            if objective == "max-lift":
                assert opt >= abs(row["lift_N"]) - 1e-9 * max(abs(opt), 1.0)
            elif abs(math.radians(row["beta_deg"]) - p.schedule.te_deflection) <= 1e-9:
                assert opt >= row["lift_N"] - 1e-9 * max(abs(opt), 1.0)


def test_rigid_without_torque_limit_ignores_hinge_coefficients() -> None:
    """With infinite servo stiffness and no torque limit the hinge moments enter nothing the
    optimiser sees: changing every ch_* leaves the commands and the lift unchanged (to 1e-12)."""
    base = random_problem_dict(np.random.default_rng(11), "max-lift", compliant=False)
    base["limits"]["torque"] = False
    other = copy.deepcopy(base)
    other["aero"] |= {"ch_te_alpha": -2.0, "ch_te_beta": 0.5, "ch_te_gamma": 0.3, "ch_le_alpha": 4.0,
                      "ch_le_beta": -1.0, "ch_le_gamma": -3.0}
    a = _solve(problem_from_dict(base, file="<a>")).schedule
    b = _solve(problem_from_dict(other, file="<b>")).schedule
    for col in ("beta_cmd_deg", "gamma_cmd_deg", "lift_N", "alpha_deg"):
        np.testing.assert_allclose(a[col], b[col], rtol=1e-12, atol=1e-12)
    assert list(a["status"]) == list(b["status"])


def test_robust_lift_at_most_each_scenarios_own_optimum() -> None:
    """The worst-case lift of one command set cannot beat any scenario's own max-lift optimum."""
    d = random_problem_dict(np.random.default_rng(21), "robust-max-lift", compliant=True)
    d["schedule"]["scenarios"] = ["paper-numerical", "paper-experimental"]
    d["schedule"].pop("box_sigma", None)
    d["aero"]["source"] = "paper-numerical"
    rob = _solve(problem_from_dict(d, file="<robust>"))
    for name in ("paper-numerical", "paper-experimental"):
        own = copy.deepcopy(d)
        own["schedule"]["objective"] = "max-lift"
        own["schedule"].pop("scenarios")
        own["aero"]["source"] = name
        res = _solve(problem_from_dict(own, file="<own>")).schedule
        both = (rob.schedule["status"] == "optimal") & (res["status"] == "optimal")
        assert both.any()
        assert np.all(rob.schedule["lift_N"][both] <= res["lift_N"][both] * (1 + 1e-9) + 1e-12)
        sc = rob.scenarios[rob.scenarios["scenario"] == name].reset_index(drop=True)
        assert np.all(rob.schedule["lift_N"][both] <= sc["lift_N"][both] * (1 + 1e-9) + 1e-12)


def _held_problem(torque_limit: float) -> dict:
    return {"section": {"chord": 0.381, "span": 0.5945, "k_alpha": 7.445, "k_h": 2844.0, "e_over_c": 0.0},
            "actuators": {"te_stiffness": 2.0, "le_stiffness": 4.0, "te_torque_limit": torque_limit},
            "limits": {"te_deflection_deg": 10.0, "le_deflection_deg": 20.0, "torque": True},
            "schedule": {"lambda": [0.2, 1.0], "points": 5, "objective": "max-control-power",
                         "te_deflection_deg": 8.0}}


def test_torque_below_held_te_is_infeasible_and_named() -> None:
    """A TE torque limit below what the held TE deflection needs: status infeasible at every point
    with te_torque named in active_constraints; no exception reaches the user."""
    res = go.solve(problem_from_dict(_held_problem(1e-4), file="<weak servo>"))
    assert set(res.schedule["status"]) == {"infeasible"}
    assert all("te_torque" in a.split(";") for a in res.schedule["active_constraints"])
    assert res.schedule["lift_N"].isna().all()
    assert res.summary["status_counts"]["infeasible"] == 5


def test_points_beyond_the_divergence_margin_are_excluded() -> None:
    """lambda > (1 - margin) lambda_DIV,eff: excluded-divergence, empty response, not solved."""
    d = random_problem_dict(np.random.default_rng(5), "max-lift", compliant=True, points=30)
    d["section"]["e_over_c"] = 0.06
    d["schedule"]["lambda"] = [0.1, 3.0]
    p = problem_from_dict(d, file="<div>")
    res = _solve(p)
    lde = res.summary["lambda_divergence_effective"]
    lim = (1 - p.limits.divergence_margin) * lde
    lam = res.schedule["lambda"].to_numpy()
    assert np.array_equal(res.schedule["status"] == "excluded-divergence", lam > lim)
    assert res.schedule.loc[lam > lim, "lift_N"].isna().all()
    np.testing.assert_allclose(res.summary["lambda_limit"], lim)


def test_rate_limit_holds_and_binds() -> None:
    """max-control-power with a tight rate limit: |r[i+1] - r[i]| <= rate dlambda everywhere (to
    1e-7), the limit binds somewhere and is named, and the total lift is at most the unlimited one."""
    d = _held_problem(0.654)
    d["schedule"] |= {"points": 12, "lambda": [0.1, 1.5], "te_deflection_deg": 5.0}
    d["section"]["e_over_c"] = -0.08
    d["limits"] |= {"le_deflection_deg": 25.0, "le_incidence_deg": 12.0}
    free = _solve(problem_from_dict(d, file="<free>")).schedule
    slope = np.abs(np.diff(free["r"]) / np.diff(free["lambda"])).max()
    assert slope > 0.1  # r varies, so a rate limit can bind
    d["schedule"]["rate_limit"] = 0.3 * slope
    res = _solve(problem_from_dict(d, file="<rate>")).schedule
    assert set(res["status"]) == {"optimal"}
    dr = np.abs(np.diff(res["r"])) / np.diff(res["lambda"])
    assert np.all(dr <= 0.3 * slope * (1 + 1e-7))
    assert any("rate_limit" in a for a in res["active_constraints"])
    assert res["lift_N"].sum() <= free["lift_N"].sum() * (1 + 1e-9)


def test_min_effort_meets_target_with_least_le() -> None:
    """min-effort, reachable target: lift >= target q S C_l_beta beta_held (to 1e-7), status optimal,
    the target named as binding; a larger target beyond reach gives target-unreachable and the
    largest lift (equal to max-control-power's)."""
    d = _held_problem(0.654)
    d["limits"]["torque"] = False
    d["schedule"] |= {"objective": "min-effort", "target": 0.8, "te_deflection_deg": 3.0}
    p = problem_from_dict(d, file="<effort>")
    sch = _solve(p).schedule
    q, b = sch["dynamic_pressure_Pa"], math.radians(3.0)
    target = 0.8 * q * p.section.area * p.derivatives.cl_beta * b
    ok = sch["status"] == "optimal"
    assert ok.any()
    assert np.all(sch["lift_N"][ok] >= target[ok] * (1 - 1e-7))
    assert all("target_lift" in a for a in sch["active_constraints"][ok])
    d2 = copy.deepcopy(d)
    d2["schedule"]["target"] = 50.0
    un = _solve(problem_from_dict(d2, file="<unreachable>")).schedule
    assert set(un["status"]) == {"target-unreachable"}
    d3 = copy.deepcopy(d)
    d3["schedule"]["objective"] = "max-control-power"
    d3["schedule"].pop("target")
    mcp = _solve(problem_from_dict(d3, file="<mcp>")).schedule
    # coupled (between_points): min-effort's largest total of min(lift, target) is the unguarded sum, which
    # max-control-power's guarded schedule (docs/schedule.md, "The continuity guard") cannot exceed
    assert mcp["lift_N"].sum() <= un["lift_N"].sum() * (1 + 1e-8)
    for dd in (d2, d3):  # pointwise: the same largest lift at every point
        dd["schedule"]["between_points"] = False
    un = _solve(problem_from_dict(d2, file="<unreachable>")).schedule
    mcp = _solve(problem_from_dict(d3, file="<mcp>")).schedule
    np.testing.assert_allclose(un["lift_N"], mcp["lift_N"], rtol=1e-8)


def test_summary_is_json_and_has_the_contract_keys() -> None:
    import json

    res = _solve(random_problem(np.random.default_rng(2), "max-lift", True))
    assert isinstance(res.summary["lambda_divergence"], float)  # floats in the API (inf stays inf) ...
    text = json.dumps(to_jsonable(res.summary), allow_nan=False)  # ... strict JSON in summary.json
    for key in ("derivatives", "derivatives_source", "lambda_divergence", "lambda_divergence_effective",
                "gearing_reversal_free", "gearing_rigid", "lambda_reversal", "objective", "solver", "timing",
                "versions", "shadow_prices"):
        assert key in res.summary, key
    assert "solve_s" in res.summary["timing"] and text


def test_shadow_price_matches_finite_difference() -> None:
    """The reported shadow price of a binding limit equals the lift gained by loosening that limit by
    a small amount (finite difference, 1e-4 deg; agreement 1e-4 relative)."""
    d = random_problem_dict(np.random.default_rng(9), "max-lift", compliant=True, points=4)
    res = _solve(problem_from_dict(d, file="<sp>"))
    prices = res.summary["shadow_prices"]
    assert prices
    name, entry = sorted(prices.items())[0]
    k = next(i for i, v in enumerate(entry["values"]) if v is not None)
    key = f"{name}_deg" if entry["unit"].endswith("deg") else name
    d2 = copy.deepcopy(d)
    if name in ("te_torque", "le_torque"):
        d2["actuators"][f"{name}_limit"] = d2["actuators"][f"{name}_limit"] + 1e-4
        step = 1e-4
    else:
        d2["limits"][key] = d2["limits"][key] + 1e-4
        step = 1e-4
    res2 = _solve(problem_from_dict(d2, file="<sp2>"))
    fd = (res2.schedule["lift_N"][k] - res.schedule["lift_N"][k]) / step
    assert fd == pytest.approx(entry["values"][k], rel=1e-4, abs=1e-6)


def test_schedule_columns_are_the_contract() -> None:
    res = _solve(random_problem(np.random.default_rng(4), "min-effort", True))
    assert list(res.schedule.columns)[:18] == [  # the contract's columns first; extras (stick, ...) after
        "lambda", "velocity_m_s", "dynamic_pressure_Pa", "r", "beta_deg", "gamma_deg", "beta_cmd_deg",
        "gamma_cmd_deg", "alpha_deg", "cl", "lift_N", "L_beta_N_per_deg", "L_eff", "plunge_m",
        "te_hinge_moment_Nm", "le_hinge_moment_Nm", "status", "active_constraints"]
    assert isinstance(res.schedule, pd.DataFrame)
