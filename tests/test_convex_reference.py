"""The independent reference of the convex-optimiser tests: random problems and a per-point HiGHS LP.

The reference builds each point's LP from :func:`gearing_opt.static_response` evaluated at unit
commands (not from ``linear_maps`` or ``optimise.limits``), with the bounds read straight from
``problem.limits``, and solves it point by point with ``scipy.optimize.linprog(method="highs")``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.optimize import linprog

from gearing_opt import static_response
from gearing_opt.model.equilibrium import SectionModel, divergence_eigen_lambda
from gearing_opt.files.section import problem_from_dict

SOURCES = ("paper-numerical", "paper-experimental", "thin-airfoil")


def random_problem_dict(rng: np.random.Generator, objective: str, compliant: bool, points: int = 15,
                        weak_servos: bool = False, between_points: bool = False) -> dict:
    """A random but physically sensible problem (the NATA section with perturbed parameters).

    ``between_points`` is off by default: the per-point reference below is a pointwise optimum (the
    coupled schedule is compared with a joint HiGHS LP in tests/test_continuity.py).

    ``weak_servos``: torque limits of 0.002-0.05 N m, enforced, so held-TE points can be infeasible.
    """
    te_lim = float(rng.uniform(6.0, 15.0))
    limits: dict = {"te_deflection_deg": te_lim, "le_deflection_deg": float(rng.uniform(8.0, 25.0)),
                    "torque": bool(rng.random() < 0.6), "divergence_margin": float(rng.uniform(0.05, 0.3))}
    optional = {"te_command_deg": (8.0, 30.0), "le_command_deg": (8.0, 30.0), "alpha_deg": (3.0, 10.0),
                "le_incidence_deg": (6.0, 16.0), "cl_max": (0.4, 1.3)}
    for key, (lo, hi) in optional.items():
        if rng.random() < 0.6:
            limits[key] = float(rng.uniform(lo, hi))
    act = {"te_torque_limit": float(rng.uniform(0.05, 1.0)), "le_torque_limit": float(rng.uniform(0.05, 1.0))}
    if weak_servos:
        limits["torque"] = True
        act = {k: float(rng.uniform(0.002, 0.05)) for k in act}
    if compliant:
        act |= {"te_stiffness": float(rng.uniform(1.0, 6.0)), "le_stiffness": float(rng.uniform(2.0, 10.0))}
    sched: dict = {"lambda": [float(rng.uniform(0.01, 0.1)), float(rng.uniform(1.0, 2.2))],
                   "points": points, "objective": objective, "between_points": between_points}
    if objective in ("max-control-power", "min-effort"):
        sched["te_deflection_deg"] = float(rng.uniform(1.0, te_lim))
    if objective == "min-effort":
        sched["target"] = float(rng.uniform(0.2, 1.2))
    if objective == "robust-max-lift":
        if rng.random() < 0.5:
            sched["scenarios"] = ["paper-numerical", "paper-experimental"]
        else:
            sched["scenarios"], sched["box_sigma"] = "box", float(rng.uniform(0.5, 3.0))
    return {
        "section": {"chord": 0.3810, "span": 0.5945, "k_alpha": float(7.445 * rng.uniform(0.7, 1.4)),
                    "k_h": 2844.0, "e_over_c": float(rng.uniform(-0.1, 0.07))},
        "aero": {"source": SOURCES[int(rng.integers(len(SOURCES)))]},
        "actuators": act, "limits": limits, "schedule": sched,
    }



def random_continuity_problem(seed: int, objective: str, rate_deg: float | None, q_margin: float = 0.0,
                              compliant: bool = True, between: bool = True, scenarios: list | None = None):
    """A random 12-point problem (:func:`random_problem_dict`) with q_margin, an optional deflection rate
    [deg per unit lambda], between-point rows and robust scenarios (test_continuity, test_continuity_guard)."""
    rng = np.random.default_rng(seed)
    d = random_problem_dict(rng, objective, compliant, points=12, between_points=between)
    d["limits"]["q_margin"] = q_margin
    if scenarios is not None:
        d["schedule"]["scenarios"] = scenarios
        d["schedule"].pop("box_sigma", None)
    if rate_deg is not None:
        d["schedule"]["deflection_rate_deg"] = rate_deg
    return problem_from_dict(d, file="<random>")

def random_problem(rng: np.random.Generator, objective: str, compliant: bool, points: int = 15,
                   weak_servos: bool = False, between_points: bool = False):
    return problem_from_dict(random_problem_dict(rng, objective, compliant, points, weak_servos, between_points),
                             file="<random>")


def _bounded_outputs(p, lam: np.ndarray) -> list[tuple[str, np.ndarray, float]]:
    """(name, coefficients (n, 2), bound) of every enforced limit, from unit-command responses."""
    rb = static_response(p, lam, 1.0, 0.0)
    rg = static_response(p, lam, 0.0, 1.0)
    lim, act = p.limits, p.actuators
    spec = [("te_deflection", "beta", lim.te_deflection), ("le_deflection", "gamma", lim.le_deflection),
            ("te_command", "beta_cmd", lim.te_command), ("le_command", "gamma_cmd", lim.le_command),
            ("alpha", "alpha", lim.alpha), ("le_incidence", "le_incidence", lim.le_incidence),
            ("cl_max", "cl", lim.cl_max),
            ("te_torque", "te_hinge_moment", act.te_torque_limit if lim.torque else None),
            ("le_torque", "le_hinge_moment", act.le_torque_limit if lim.torque else None)]
    out = []
    for name, attr, bound in spec:
        if bound is None:
            continue
        coef = np.stack([np.broadcast_to(getattr(rb, attr), lam.shape),
                         np.broadcast_to(getattr(rg, attr), lam.shape)], axis=-1)
        out.append((name, coef, float(bound)))
    return out


def _unit_maps(p, lam):
    rb = static_response(p, lam, 1.0, 0.0)
    rg = static_response(p, lam, 0.0, 1.0)
    return {k: np.stack([getattr(rb, k), getattr(rg, k)], axis=-1) for k in ("lift", "beta", "gamma")}


def _rows(outs, k):
    a = np.concatenate([np.stack([c[k] for _, c, _ in outs]), -np.stack([c[k] for _, c, _ in outs])])
    b = np.concatenate([[bd for *_, bd in outs]] * 2)
    return a, b


def included(p, lam, problems=None) -> np.ndarray:
    ps = problems or [p]
    lde = min(divergence_eigen_lambda(SectionModel.from_problem(q)) for q in ps)
    if not math.isfinite(lde):
        return np.ones(lam.shape, bool)
    return (lam <= (1 - p.limits.divergence_margin) * lde) & (lam < lde)


def highs_reference(p) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Per-point HiGHS solve: (status, lift [N], |gamma| [rad] or NaN) at each lambda."""
    lam = p.lambdas()
    obj = p.schedule.objective
    n = lam.shape[0]
    status, lift, gam = ["excluded-divergence"] * n, np.full(n, np.nan), np.full(n, np.nan)
    if obj == "robust-max-lift":
        probs = [dataclasses.replace(p, derivatives=d) for _, d in p.scenario_derivatives]
    else:
        probs = [p]
    inc = included(p, lam, probs)
    free = [(None, None)] * 3
    for k in np.flatnonzero(inc):
        lk = lam[k:k + 1]
        if obj == "robust-max-lift":
            a_rows, b_rows = [], []
            for q in probs:
                a, b = _rows(_bounded_outputs(q, lk), 0)
                a_rows.append(np.hstack([a, np.zeros((a.shape[0], 1))]))
                b_rows.append(b)
                lq = _unit_maps(q, lk)["lift"][0]
                a_rows.append(np.array([[-lq[0], -lq[1], 1.0]]))
                b_rows.append(np.zeros(1))
            res = linprog([0, 0, -1.0], A_ub=np.vstack(a_rows), b_ub=np.concatenate(b_rows), bounds=free,
                          method="highs")
            status[k], lift[k] = "optimal", -res.fun
            continue
        a, b = _rows(_bounded_outputs(p, lk), 0)
        mp = {kk: v[0] for kk, v in _unit_maps(p, lk).items()}
        eq = {}
        if obj != "max-lift":
            eq = {"A_eq": mp["beta"][None, :], "b_eq": [p.schedule.te_deflection]}
        res = linprog(-mp["lift"], A_ub=a, b_ub=b, bounds=free[:2], method="highs", **eq)
        if res.status == 2:
            status[k] = "infeasible"
            continue
        assert res.status == 0, res.message
        best = -res.fun
        status[k], lift[k] = "optimal", best
        if obj == "min-effort":
            q = SectionModel.from_problem(p).dynamic_pressure(lk)[0]
            target = p.schedule.target * q * p.section.area * p.derivatives.cl_beta * p.schedule.te_deflection
            if best < target - 1e-9 * abs(target):
                status[k] = "target-unreachable"
                continue
            a3 = np.vstack([np.hstack([a, np.zeros((a.shape[0], 1))]),
                            [mp["gamma"][0], mp["gamma"][1], -1.0], [-mp["gamma"][0], -mp["gamma"][1], -1.0],
                            [-mp["lift"][0], -mp["lift"][1], 0.0]])
            b3 = np.concatenate([b, [0.0, 0.0, -min(target, best)]])
            r3 = linprog([0, 0, 1.0], A_ub=a3, b_ub=b3, A_eq=np.hstack([mp["beta"], [0.0]])[None, :],
                         b_eq=[p.schedule.te_deflection], bounds=free, method="highs")
            assert r3.status == 0, r3.message
            gam[k], lift[k] = r3.fun, mp["lift"] @ r3.x[:2]
    return status, lift, gam


def test_reference_matches_closed_form_on_a_rigid_te_only_box():
    """The reference itself, on a case solvable by hand: rigid servos, only |beta|, |gamma| limited,
    e/c = 0 and lambda small enough that no reversal occurs. Then max lift = max over the box's four
    corners of lift_b beta + lift_g gamma (a 2-D LP over a box), to 1e-9 relative."""
    d = {"section": {"chord": 0.381, "span": 0.5945, "k_alpha": 7.445, "k_h": 2844.0, "e_over_c": 0.0},
         "limits": {"te_deflection_deg": 10.0, "le_deflection_deg": 20.0, "torque": False},
         "schedule": {"lambda": [0.1, 0.5], "points": 3, "objective": "max-lift"}}
    p = problem_from_dict(d, file="<box>")
    status, lift, _ = highs_reference(p)
    mp = _unit_maps(p, p.lambdas())
    corners = np.array([[s * math.radians(10.0), t * math.radians(20.0)] for s in (1, -1) for t in (1, -1)])
    expect = np.max(mp["lift"] @ corners.T, axis=1)
    assert status == ["optimal"] * 3
    np.testing.assert_allclose(lift, expect, rtol=1e-9)
