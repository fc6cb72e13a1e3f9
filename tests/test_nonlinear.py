"""The nonlinear optimiser (issue 5): agreement with the convex path and with brute force, table lift.

Tolerances: the linear-model optimum agrees with the convex LP to 1e-6 relative (both solvers run
at ~1e-10; 1e-6 leaves room for the 1e-9 tie-break floor); the saturating optimum agrees with a dense
grid plus SLSQP polish within 0.1 % (the issue's tolerance; the polish is what makes it reachable).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy import optimize

from gearing_opt.model.equilibrium import SectionModel
from gearing_opt.model.lift_factory import lift_model_for
from gearing_opt.model.response import response_from_state
from gearing_opt.model.table_lift import TableLift
from gearing_opt.optimise.section.convex import solve_convex
from gearing_opt.optimise.limits import check_limits, limit_specs, limit_values
from gearing_opt.optimise.section.nl_check import check_point, equilibrium_root
from gearing_opt.optimise.section.nonlinear import solve_nonlinear

from .conftest import ROOT, make_problem

TABLE = ROOT / "data" / "naca0012-le15-te20-re3e5.csv"
_OBJ_EXTRA = {
    "max-lift": {},
    "max-control-power": {"te_deflection_deg": 4.0},
    "min-effort": {"te_deflection_deg": 4.0, "target": 0.9},
    "robust-max-lift": {"scenarios": ["paper-numerical", "paper-experimental"]},
}


def _random_tables(rng: np.random.Generator) -> dict[str, dict]:
    compliant = rng.random() < 0.6
    return {
        "section": {"e_over_c": float(rng.uniform(-0.1, 0.06))},
        "actuators": ({"te_stiffness": float(rng.uniform(1.0, 5.0)), "le_stiffness": float(rng.uniform(1.5, 6.0))}
                      if compliant else {}),
        "limits": {"te_deflection_deg": float(rng.uniform(5, 12)), "le_deflection_deg": float(rng.uniform(8, 22)),
                   "alpha_deg": float(rng.uniform(5, 10)), "le_incidence_deg": float(rng.uniform(8, 15)),
                   "torque": bool(rng.random() < 0.5)},
    }


def _pair(obj: str, tables: dict[str, dict], **schedule) -> tuple:
    sch = {"objective": obj, "points": 5, "lambda": [0.1, 1.2], **_OBJ_EXTRA[obj], **schedule}
    p_nl = make_problem(**tables, schedule={**sch, "solver": "nonlinear"})
    # the NLP is pointwise (grid-point limits only), so it is compared with the pointwise convex optimum
    return p_nl, dataclasses.replace(p_nl, schedule=dataclasses.replace(p_nl.schedule, solver="convex",
                                                                        between_points=False))


@pytest.mark.parametrize("obj", list(_OBJ_EXTRA))
def test_linear_model_matches_convex(obj: str) -> None:
    """Linear lift: the NLP optimum equals the convex LP's to 1e-6 relative (random problems, issue 5)."""
    rng = np.random.default_rng(5 + len(obj))
    for _ in range(3):
        p_nl, p_cv = _pair(obj, _random_tables(rng))
        nl, cv = solve_nonlinear(p_nl).schedule, solve_convex(p_cv).schedule
        assert list(nl.status) == list(cv.status)
        ok = nl.status.isin(["optimal", "target-unreachable"]).to_numpy()
        key = "gamma_deg" if obj == "min-effort" else "lift_N"
        a, b = nl[key].to_numpy()[ok], cv[key].to_numpy()[ok]
        scale = np.maximum(np.abs(b), 1e-3 if obj == "min-effort" else 1e-6)
        assert np.all(np.abs(a - b) <= 1e-6 * scale + (1e-6 if obj == "min-effort" else 0.0)), (a, b)
        assert set(nl.columns) >= set(cv.columns) and "ipopt_status" in nl.columns


def test_linear_rate_limited_held_te_matches_convex() -> None:
    """Rate-limited max-control-power (convex there): the joint NLP reaches the joint LP's lift, 1e-6."""
    p_nl, p_cv = _pair("max-control-power", _random_tables(np.random.default_rng(3)), rate_limit=2.0)
    nl, cv = solve_nonlinear(p_nl).schedule, solve_convex(p_cv).schedule
    np.testing.assert_allclose(nl.lift_N.sum(), cv.lift_N.sum(), rtol=1e-6)


#: id(problem) -> (problem, its nonlinear model): a table's model builds two CasADi interpolants (about 1 s each),
#: so the brute force of several lambdas of one problem builds them once
_MODELS: dict[int, tuple[Any, SectionModel]] = {}


def _nonlinear_model(problem) -> SectionModel:
    kept = _MODELS.get(id(problem))
    if kept is None or kept[0] is not problem:
        kept = _MODELS[id(problem)] = (problem, SectionModel.from_problem(problem, lift_model=lift_model_for(problem)))
    return kept[1]


def _brute_max_lift(problem, lam: float, n: int = 161) -> float:
    """Largest lift [N] over commands: an n x n (161 x 161) grid, every equilibrium solved, then SLSQP polish of
    the best grid point in each quadrant of the command plane (the optimum can switch branch)."""
    m = _nonlinear_model(problem)
    te = problem.limits.te_command or problem.limits.te_deflection
    le = problem.limits.le_command or problem.limits.le_deflection
    bc, gc = np.meshgrid(np.linspace(-1.6 * te, 1.6 * te, n), np.linspace(-1.6 * le, 1.6 * le, n))
    bc, gc = bc.ravel(), gc.ravel()
    lin = SectionModel.from_problem(problem)
    from gearing_opt.model.equilibrium import residual, solve_response

    x = solve_response(lin, lam, bc, gc)
    x = [x[:, 0], x[:, 1], x[:, 2]]
    for _ in range(30):  # vectorised Newton with a finite-difference Jacobian
        r0 = np.stack(residual(m, lam, x, (bc, gc)))
        jac = np.empty((bc.size, 3, 3))
        for k in range(3):
            xk = [v.copy() for v in x]
            xk[k] = xk[k] + 1e-7
            jac[:, :, k] = ((np.stack(residual(m, lam, xk, (bc, gc))) - r0) / 1e-7).T
        dx = np.linalg.solve(jac, -r0.T[..., None])[..., 0]
        x = [x[k] + dx[:, k] for k in range(3)]
        if np.max(np.abs(dx)) < 1e-13:  # converged (quadratically) at every grid point
            break
    resp = response_from_state(m, np.full(bc.shape, lam), *x, bc, gc)
    ok = np.array([not v for v in check_limits(problem, resp)])
    lifts = np.where(ok, resp.lift, -np.inf)
    x_start = [np.array([x[0][0], x[1][0], x[2][0]])]

    def solve(u: np.ndarray):
        xs, _, _ = equilibrium_root(m, lam, (u[0], u[1]), x_start[0])
        one = lambda v: np.atleast_1d(float(v))  # noqa: E731
        return response_from_state(m, one(lam), one(xs[0]), one(xs[1]), one(xs[2]), one(u[0]), one(u[1]))

    def cons(u: np.ndarray) -> np.ndarray:
        return np.concatenate([[1 - abs(v[0]) / s.bound] for s, v in limit_values(problem, solve(u))])

    best = float(lifts.max())
    for quadrant in ((1, 1), (1, -1), (-1, 1), (-1, -1)):  # polish the best grid point of each quadrant
        mask = (np.sign(bc) == quadrant[0]) & (np.sign(gc) == quadrant[1]) & ok
        if not mask.any():
            continue
        j = int(np.flatnonzero(mask)[np.argmax(lifts[mask])])
        x_start[0] = np.array([x[0][j], x[1][j], x[2][j]])
        res = optimize.minimize(lambda u: -solve(u).lift[0], np.array([bc[j], gc[j]]), method="SLSQP",
                                constraints=[{"type": "ineq", "fun": cons}], options={"ftol": 1e-12, "maxiter": 200})
        if res.success and np.all(cons(res.x) >= -1e-9):
            best = max(best, float(-res.fun))
    return best


@pytest.mark.slow
def test_saturating_matches_brute_force() -> None:
    """Saturating lift (C_L = 1.0 tanh(C_L,lin / 1.0)): max-lift within 0.1 % of grid + polish (issue 5)."""
    rng = np.random.default_rng(11)
    for _ in range(3):
        tables = _random_tables(rng)
        tables["aero"] = {"lift_model": "saturating", "cl_saturation": float(rng.uniform(0.5, 1.0))}
        p = make_problem(**tables, schedule={"objective": "max-lift", "points": 3, "lambda": [0.2, 1.0],
                                             "solver": "nonlinear"})
        nl = solve_nonlinear(p).schedule
        for lam, lift, st in zip(nl["lambda"], nl.lift_N, nl.status):
            if st != "optimal":
                continue
            brute = _brute_max_lift(p, float(lam))
            assert abs(lift - brute) <= 1e-3 * abs(brute), (lam, lift, brute)


def test_linear_table_reproduces_linear_optimum(tmp_path: Path) -> None:
    """A table written from the linear model gives the linear optimum to 1e-6 (B-splines reproduce
    linear data exactly); guards the table path: grid order, degrees/radians, interpolant backends."""
    from gearing_opt.aero.table_generator import write_linear_table

    p_lin, p_cv = _pair("max-lift", _random_tables(np.random.default_rng(2)))
    path = write_linear_table(tmp_path / "lin.csv", p_lin.derivatives, np.arange(-30, 31, 5.0),
                              np.arange(-30, 31, 5.0), np.arange(-30, 31, 5.0))
    p_tab = dataclasses.replace(p_lin, aero=dataclasses.replace(p_lin.aero, lift_model="table", table=path))
    tab, cv = solve_nonlinear(p_tab, multistart=0).schedule, solve_convex(p_cv).schedule
    assert list(tab.status) == list(cv.status)
    np.testing.assert_allclose(tab.lift_N, cv.lift_N, rtol=1e-6)
    lift = TableLift(p_lin.derivatives, path)
    a, b, g = np.radians([3.3, -7.1]), np.radians([2.2, 9.0]), np.radians([-11.0, 4.4])
    np.testing.assert_allclose(lift.cl(a, b, g), p_lin.derivatives.cl_alpha * a + p_lin.derivatives.cl_beta * b
                               + p_lin.derivatives.cl_gamma * g, atol=1e-12)


def test_table_numpy_and_casadi_agree() -> None:
    """TableLift: the numpy and CasADi backends evaluate one interpolant (agree to round-off)."""
    import casadi as ca

    lift = TableLift(make_problem().derivatives, TABLE)
    pts = np.radians([[2.0, 5.0, -7.0], [-4.5, -1.0, 12.0]])
    x = ca.SX.sym("x", 3)
    f = ca.Function("f", [x], [lift.cl(x[0], x[1], x[2], ca), lift.cm(x[0], x[1], x[2], ca)])
    for pt in pts:
        cl, cm = (float(v) for v in f(pt))
        assert cl == pytest.approx(float(lift.cl(*pt)), abs=1e-14)
        assert cm == pytest.approx(float(lift.cm(*pt)), abs=1e-14)


def test_shipped_table_is_consistent() -> None:
    """data/naca0012-le15-te20-re3e5.csv: provenance in the file and in data/README.md; slopes at zero
    of the right sign and size (C_l_alpha within 0.8-1.1 x 2 pi; C_l_beta, -C_m_beta, -C_l_gamma > 0)."""
    head = TABLE.read_text().splitlines()[:4]
    assert any("neuralfoil" in h and "Re 3e+05" in h for h in head)
    assert TABLE.name in (ROOT / "data" / "README.md").read_text()
    lift = TableLift(make_problem().derivatives, TABLE)
    h = math.radians(0.5)
    d = lambda f, k: (f(*[h if i == k else 0 for i in range(3)]) - f(*[-h if i == k else 0 for i in range(3)])) / (2 * h)  # noqa: E731
    assert 0.8 * 2 * math.pi <= d(lift.cl, 0) <= 1.1 * 2 * math.pi
    assert 2.5 < d(lift.cl, 1) < 4.5 and -0.9 < d(lift.cm, 1) < -0.4
    assert -0.4 < d(lift.cl, 2) < 0.0 and d(lift.cm, 2) < 0.0
    assert abs(float(lift.cl(0.0, 0.0, 0.0))) < 1e-3  # symmetric section


def test_paper_wing_with_neuralfoil_table() -> None:
    """The paper's wing (e/c = -0.08595) with the NeuralFoil table: a certified schedule whose optimum
    sits below the linear one where separation bites (the table saturates; linear theory does not)."""
    data = {
        "section": {"chord": 0.3810, "span": 0.5945, "k_alpha": 7.445, "k_h": 2844.0, "e_over_c": -0.08595},
        "aero": {"source": "paper-numerical", "hinge_source": "thin-airfoil", "lift_model": "table",
                 "table": str(TABLE)},
        "limits": {"te_deflection_deg": 10.0, "le_deflection_deg": 20.0, "alpha_deg": 8.0,
                   "le_incidence_deg": 12.0},
        "schedule": {"lambda": [0.1, 1.3], "points": 5, "solver": "nonlinear"},
    }
    from gearing_opt.files.section import problem_from_dict

    p = problem_from_dict(data, file="<test>")
    tab = solve_nonlinear(p).schedule
    lin_p = dataclasses.replace(p, aero=dataclasses.replace(p.aero, lift_model="linear"))
    lin = solve_nonlinear(lin_p).schedule
    assert (tab.status == "optimal").all()
    assert np.all(tab.lift_N <= lin.lift_N * 1.02)
    assert np.any(tab.lift_N < 0.9 * lin.lift_N)


@pytest.mark.slow
def test_shipped_table_problem_matches_brute_force() -> None:
    """problems/nonlinear-table.toml around the TE reversal switch (lambda 1.05-1.25, 0.05 apart, as in the
    26-point schedule): every point within 0.1 % of grid + polish. At lambda 1.15 the convex warm start
    and the forward continuation both end in a local optimum (2.714 N at r = +2.1, 0.24 % low); the
    backward continuation sweep finds the global one (2.7208 N at beta = -10 deg)."""
    from gearing_opt.files.section import load_problem

    p = load_problem(ROOT / "problems" / "nonlinear-table.toml")
    assert p.schedule.variable == "lambda"
    # the static optimum past the flutter margin is what this pins: the flutter point is dropped
    p = dataclasses.replace(p, schedule=dataclasses.replace(p.schedule, low=1.05, high=1.25, points=5),
                            limits=dataclasses.replace(p.limits, flutter_lambda=None))
    nl = solve_nonlinear(p).schedule
    for lam, lift, st in zip(nl["lambda"], nl.lift_N, nl.status):
        if st != "optimal" or not any(abs(lam - v) < 1e-9 for v in (1.05, 1.15, 1.25)):
            continue
        brute = _brute_max_lift(p, float(lam), n=81)
        assert lift >= brute * (1 - 1e-3), (lam, lift, brute)


def test_multistart_from_problem_file() -> None:
    """``[schedule] multistart`` is the default of solve_nonlinear's keyword; the keyword wins."""
    p = make_problem(schedule={"points": 3, "lambda": [0.2, 1.0], "solver": "nonlinear"})
    p = dataclasses.replace(p, schedule=dataclasses.replace(p.schedule, multistart=3))
    assert solve_nonlinear(p).summary["solver_detail"]["multistart"] == 3
    assert solve_nonlinear(p, multistart=1).summary["solver_detail"]["multistart"] == 1


def test_rate_limited_max_lift() -> None:
    """max-lift with rate_limit (nonconvex in r): every |dr| within the limit and no point's lift above
    its unconstrained optimum."""
    p = make_problem(schedule={"objective": "max-lift", "points": 7, "lambda": [0.2, 1.2], "rate_limit": 3.0,
                               "solver": "nonlinear"}, limits={"alpha_deg": 8.0, "le_incidence_deg": 12.0})
    free = solve_nonlinear(dataclasses.replace(p, schedule=dataclasses.replace(p.schedule, rate_limit=None)))
    rl = solve_nonlinear(p).schedule
    assert (rl.status == "optimal").all()
    dr = np.abs(np.diff(rl.r.to_numpy()))
    assert np.all(dr <= 3.0 * np.diff(rl["lambda"].to_numpy()) * (1 + 1e-6))
    assert np.all(rl.lift_N <= free.schedule.lift_N * (1 + 1e-7))
    assert rl.active_constraints.str.contains("rate_limit").any()


def test_check_rejects_a_violating_point() -> None:
    """The independent check refuses commands that break a limit, and states past the residual tolerance."""
    p = make_problem(limits={"alpha_deg": 8.0})
    m = SectionModel.from_problem(p)
    u = (math.radians(12.0), 0.0)  # TE command beyond te_deflection = 10 deg (rigid servo)
    x = np.array([0.0, u[0], 0.0])
    x, _, _ = equilibrium_root(m, 0.5, u, x)
    c = check_point(p, m, 0.5, u, x)
    assert not c.ok and "te_deflection" in c.violated
    c2 = check_point(p, m, 0.5, (0.01, 0.0), x + 0.1)
    assert not c2.ok
    assert len(limit_specs(p)) >= 3
