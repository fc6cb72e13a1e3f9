"""The n-surface schedule optimiser over a system's output maps (issue 10, "Optimisers over named variables").

What these tests guard against:

- wrong optima or statuses with 3 and 4 surfaces: every objective against an independent per-point HiGHS LP
  (``scipy.optimize.linprog(method="highs")``) whose rows come from ``system.response`` at unit commands (not
  from ``output_maps``), random sections, surfaces, limits and targets: same statuses, objective to 1e-6
  relative (HiGHS's own feasibility tolerance is 1e-7);
- a wrong recession (unboundedness) test: against HiGHS's "unbounded" on random rank-deficient limit sets,
  with and without a held row;
- shadow prices that are not duals (strong duality: sum of price x bound = the optimum for max-output), and
  a certification that does not check (a perturbed solver answer must be refused).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import linprog

import gearing_opt.optimise.pointwise as slp
from gearing_opt.optimise.certify import CertificationError
from gearing_opt.optimise.lp import BlockLP, LPSolution
from gearing_opt.optimise.pointwise import Status, solve_system_lp
from gearing_opt.system import (LinearAeroelasticSystem, OutputLimit, limits_from_problem, pressures_from_problem,
                                section_system, system_from_problem)
from gearing_opt.system.recession import recession

from .conftest import make_problem
from .test_system_section import random_section, random_surfaces

REL = 1e-6  # against HiGHS: its primal feasibility tolerance is 1e-7


# -- the independent reference -------------------------------------------------------------------------------

def unit_responses(sys: LinearAeroelasticSystem, q: np.ndarray) -> np.ndarray:
    """(nq, p, m): every output at each unit command, by the system's own solve (not output_maps)."""
    m = len(sys.inputs)
    return np.stack([sys.response(q, np.eye(m)[j]) for j in range(m)], axis=-1)


def highs_point(Y: np.ndarray, sys: LinearAeroelasticSystem, limits: list[OutputLimit], objective: str,
                reference: str | None, held: float | None, target: float | None) -> tuple[str, float]:
    """One point's LP by HiGHS: (status, optimum) with the optimum of the objective as solve_system_lp reports it."""
    m = Y.shape[1]
    rows = np.array([Y[sys.find_output(lim.output)] for lim in limits]).reshape(-1, m)
    b = np.array([lim.bound for lim in limits])
    a_ub, b_ub = np.vstack([rows, -rows]), np.concatenate([b, b])
    c = Y[sys.find_output("lift")]
    a_eq = b_eq = None
    if reference is not None:
        a_eq, b_eq = Y[sys.find_output(reference)][None, :], np.array([held])
    # presolve off: HiGHS's presolve reports some unbounded LPs as "infeasible or unbounded" (status 2)
    mx = linprog(-c, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=b_eq, bounds=[(None, None)] * m, method="highs",
                 options={"presolve": False})
    if mx.status == 2:
        return "infeasible", math.nan
    if objective != "min-effort":
        return ("unbounded", math.inf) if mx.status == 3 else ("optimal", -mx.fun)
    best = math.inf if mx.status == 3 else -mx.fun
    others = [s for s in sys.inputs if s != reference]
    ne = len(others)
    d = np.array([Y[sys.find_output(s)] for s in others])
    epi = np.zeros((2 * ne, m + ne))
    for k in range(ne):
        epi[2 * k, :m], epi[2 * k + 1, :m] = d[k], -d[k]
        epi[2 * k:2 * k + 2, m + k] = -1.0
    assert target is not None
    floor = min(target, best)
    A = np.vstack([np.hstack([a_ub, np.zeros((a_ub.shape[0], ne))]), epi, np.concatenate([-c, np.zeros(ne)])[None]])
    rhs = np.concatenate([b_ub, np.zeros(2 * ne), [-floor]])
    assert a_eq is not None
    eff = linprog(np.concatenate([np.zeros(m), np.ones(ne)]), A_ub=A, b_ub=rhs,
                  A_eq=np.hstack([a_eq, np.zeros((1, ne))]), b_eq=b_eq, bounds=[(None, None)] * (m + ne),
                  method="highs")
    assert eff.status == 0
    return ("optimal" if best >= target else "target-unreachable"), eff.fun


def random_limits(rng: np.random.Generator, sys: LinearAeroelasticSystem, p_keep: float) -> list[OutputLimit]:
    out = []
    for name, unit in zip(sys.outputs, sys.output_units):
        if name in ("lift", "plunge") or rng.uniform() > p_keep:
            continue
        if unit == "rad":
            bound = math.radians(rng.uniform(3.0, 20.0))
        elif unit == "N m":
            bound = rng.uniform(0.05, 1.0)
        else:
            bound = rng.uniform(0.4, 1.5)
        out.append(OutputLimit(name, bound))
    return out


def random_case(rng: np.random.Generator, n_surf: int, points: int = 9) -> tuple[LinearAeroelasticSystem, np.ndarray]:
    while True:
        sys = section_system(random_section(rng), random_surfaces(rng, n_surf))
        qd = sys.divergence_pressure()
        if qd > 50.0:
            break
    q = np.linspace(20.0, min(1.1 * qd, 4000.0), points)
    return sys, q


@pytest.mark.parametrize("n_surf", [3, 4])
@pytest.mark.parametrize("objective", ["max-output", "max-output-held", "min-effort"])
def test_against_per_point_highs(n_surf: int, objective: str) -> None:
    rng = np.random.default_rng(100 * n_surf + len(objective))
    seen: dict[str, int] = {}
    for case in range(12):
        sys, q = random_case(rng, n_surf, points=30 if case % 2 else 9)  # 30: the working set is used
        limits = random_limits(rng, sys, p_keep=float(rng.uniform(0.1, 0.8)))
        held = math.radians(rng.uniform(2.0, 12.0)) if objective != "max-output" else None
        ref = "s0" if held is not None else None
        Y = unit_responses(sys, q)
        target = None
        if objective == "min-effort":  # a target around the largest held lift, away from the tie at 1
            fac = rng.choice([rng.uniform(0.2, 0.95), rng.uniform(1.05, 1.5)])
            best = np.array([highs_point(Y[i], sys, limits, "max-output-held", ref, held, None)[1]
                             for i in range(q.size)])
            target = np.where(np.isfinite(best), fac * np.nan_to_num(best, nan=1.0, posinf=1.0), 10.0 * q)
        res = solve_system_lp(sys, q, limits, objective, reference=ref, held=held, target=target)  # type: ignore[arg-type]
        qd = sys.divergence_pressure()
        for i in range(q.size):
            st = res.status[i]
            if q[i] > 0.8 * qd:
                assert st is Status.EXCLUDED_DIVERGENCE
                continue
            hs, hv = highs_point(Y[i], sys, limits, objective, ref, held, None if target is None else target[i])
            assert st.value == hs, (i, st, hs)
            seen[hs] = seen.get(hs, 0) + 1
            if hs == "optimal":
                assert res.objective[i] == pytest.approx(hv, rel=REL, abs=REL * 1e-3)
            if hs == "target-unreachable":  # the largest held lift is what is reported
                _, mx = highs_point(Y[i], sys, limits, "max-output-held", ref, held, None)
                assert res.output("lift")[i] == pytest.approx(mx, rel=REL)
    assert seen.get("optimal", 0) > 20  # the comparison is not vacuous
    if objective == "max-output":
        assert seen.get("unbounded", 0) > 0
    else:
        assert seen.get("infeasible", 0) > 0
    if objective == "min-effort":
        assert seen.get("target-unreachable", 0) > 0


def test_returned_points_satisfy_every_limit_by_the_systems_solve() -> None:
    rng = np.random.default_rng(3)
    sys, q = random_case(rng, 4)
    limits = random_limits(rng, sys, 1.0)
    res = solve_system_lp(sys, q, limits)
    ok = [s is Status.OPTIMAL for s in res.status]
    y = sys.response(q[ok], res.commands[ok])
    for lim in limits:
        assert np.all(np.abs(y[:, sys.find_output(lim.output)]) <= lim.bound * (1 + 1e-7))
    np.testing.assert_allclose(res.values[ok], y, rtol=1e-12, atol=1e-15)
    for i in np.flatnonzero(ok):  # the active names are exactly the limits at their bounds
        at = {lim.output for lim in limits if abs(y[list(np.flatnonzero(ok)).index(i), sys.find_output(lim.output)])
              >= lim.bound * (1 - 1e-6)}
        assert set(res.active[i]) == at


def test_shadow_prices_are_duals() -> None:
    """max-output: strong duality, optimum = sum_k price_k bound_k; prices >= 0 and 0 off the bounds."""
    rng = np.random.default_rng(4)
    count = 0
    for _ in range(8):
        sys, q = random_case(rng, 3)
        limits = random_limits(rng, sys, 1.0)
        res = solve_system_lp(sys, q, limits)
        b = np.array([lim.bound for lim in limits])
        for i, st in enumerate(res.status):
            if st is not Status.OPTIMAL:
                continue
            pr = res.prices[i]
            assert float(pr @ b) == pytest.approx(res.objective[i], rel=1e-6, abs=1e-9)
            assert np.all(pr >= -1e-9 * max(1.0, float(np.max(np.abs(pr)))))
            for k, lim in enumerate(limits):
                if lim.output not in res.active[i]:
                    assert abs(pr[k]) <= 1e-6 * max(1.0, float(np.max(np.abs(pr))))
            count += 1
    assert count > 20


def test_certification_refuses_a_perturbed_solver_answer(monkeypatch: pytest.MonkeyPatch) -> None:
    """If the LP solver's commands were 1 % too large, some binding limit would be violated: refused."""
    real = slp.solve_block_lp

    def inflated(lp: BlockLP, backend: str = "clarabel") -> LPSolution:
        sol = real(lp, backend)  # type: ignore[arg-type]
        return dataclasses.replace(sol, x=sol.x * 1.01)

    monkeypatch.setattr(slp, "solve_block_lp", inflated)
    p = make_problem()
    with pytest.raises(CertificationError, match="violates the limit"):
        solve_system_lp(system_from_problem(p), pressures_from_problem(p), limits_from_problem(p))


# -- the recession test ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("held", [False, True])
def test_recession_agrees_with_highs_unbounded(held: bool) -> None:
    """Random limit rows of rank r <= m (rows drawn in a random r-dimensional subspace, so rank deficiency is
    exact), objectives in the row space or not: unbounded iff HiGHS says status 3 (unbounded)."""
    rng = np.random.default_rng(7 + held)
    n_unb = n_bnd = 0
    for _ in range(300):
        m = int(rng.integers(2, 7))
        r = int(rng.integers(0, m + 1))
        basis = np.linalg.qr(rng.normal(size=(m, m)))[0][:, :r]
        k = int(rng.integers(r, 2 * m + 1)) if r else int(rng.integers(0, 3))
        rows = (rng.normal(size=(k, r)) @ basis.T) if r else np.zeros((k, m))
        rows *= rng.uniform(0.01, 100.0, size=(k, 1))  # scales differ, as limits in rad and N m do
        eq = rng.normal(size=(1, m)) if held else np.zeros((0, m))
        in_span = rng.uniform() < 0.5 and (r > 0 or held)
        span = np.vstack([basis.T, eq]) if held else basis.T
        c = rng.normal(size=span.shape[0]) @ span if in_span else rng.normal(size=m)
        b = rng.uniform(0.1, 2.0, size=k)
        res = linprog(-c, A_ub=np.vstack([rows, -rows]) if k else None, b_ub=np.concatenate([b, b]) if k else None,
                      A_eq=eq if held else None, b_eq=np.array([0.05]) if held else None,
                      bounds=[(None, None)] * m, method="highs", options={"presolve": False})
        assert res.status in (0, 2, 3)
        if res.status == 2:  # held row outside the limits: no recession question to ask
            continue
        rec = recession(rows[None], c[None], eq[None] if held else None)
        assert bool(rec.unbounded[0]) == (res.status == 3), (m, r, k, in_span)
        if rec.unbounded[0]:  # the direction is a certificate: limits fixed along it, objective grows
            dvec = rec.direction[0]
            assert np.all(np.abs(rows @ dvec) <= 1e-9 * np.linalg.norm(rows, axis=1).max(initial=1.0))
            assert c @ dvec > 0
            n_unb += 1
        else:
            n_bnd += 1
    assert n_unb > 50 and n_bnd > 50


def test_unbounded_status_names_no_solution() -> None:
    """A section whose limits leave one command free: unbounded everywhere q > 0, no commands reported."""
    rng = np.random.default_rng(8)
    sys, q = random_case(rng, 3)
    res = solve_system_lp(sys, q, [OutputLimit("s0", 0.1), OutputLimit("s1", 0.1)])
    inc = q <= 0.8 * sys.divergence_pressure()
    assert all(s is Status.UNBOUNDED for s, i in zip(res.status, inc) if i)
    assert np.all(np.isnan(res.commands[inc]))
    full = solve_system_lp(sys, q, [OutputLimit(s, 0.1) for s in sys.inputs])
    assert all(s is Status.OPTIMAL for s, i in zip(full.status, inc) if i)


def test_infeasible_held_point_names_the_conflict() -> None:
    """Holding a surface beyond its own deflection limit: infeasible, and the conflict is that limit."""
    rng = np.random.default_rng(9)
    sys, q = random_case(rng, 3)
    lims = [OutputLimit(s, 0.1) for s in sys.inputs]
    res = solve_system_lp(sys, q, lims, "max-output-held", reference="s0", held=0.2)
    inc = q <= 0.8 * sys.divergence_pressure()
    for s, a, i in zip(res.status, res.active, inc):
        if i:
            assert s is Status.INFEASIBLE and "s0" in a


def test_result_by_name_and_argument_checks() -> None:
    p = make_problem()
    sys, q, lims = system_from_problem(p), pressures_from_problem(p), limits_from_problem(p)
    res = solve_system_lp(sys, q, lims)
    np.testing.assert_array_equal(res.command("te"), res.commands[:, 0])
    np.testing.assert_array_equal(res.shadow_price("te"), res.prices[:, 0])
    assert res.output("lift").shape == q.shape
    with pytest.raises(KeyError, match="no limit named 'alpha'"):
        res.shadow_price("alpha")
    with pytest.raises(ValueError, match="objective must be one of max-output, max-output-held, min-effort"):
        solve_system_lp(sys, q, lims, "max-lift")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="needs reference"):
        solve_system_lp(sys, q, lims, "max-output-held")
    with pytest.raises(ValueError, match="needs target"):
        solve_system_lp(sys, q, lims, "min-effort", reference="te", held=0.05)
    with pytest.raises(KeyError, match="no input named 'flap'"):
        solve_system_lp(sys, q, lims, "max-output-held", reference="flap", held=0.05)


# -- the working set ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("objective", ["max-output", "max-output-held"])
def test_working_set_equals_every_row(objective: str) -> None:
    """The working-set solve (coarse points with every row, the rest from their neighbours' active rows, rows
    added until none outside is reached) gives the all-rows LP's statuses, optimum (1e-7, the tie-break's
    loosest floor) and prices."""
    rng = np.random.default_rng(21 + len(objective))
    for n_surf in (2, 3, 4, 6):
        for _ in range(3):
            sys, q = random_case(rng, n_surf, points=120)
            limits = random_limits(rng, sys, 0.9)
            kw: dict[str, object] = {}
            if objective == "max-output-held":
                kw = {"reference": "s0", "held": math.radians(3.0)}
            ws = solve_system_lp(sys, q, limits, objective, working_set=True, **kw)  # type: ignore[arg-type]
            full = solve_system_lp(sys, q, limits, objective, working_set=False, **kw)  # type: ignore[arg-type]
            assert ws.status == full.status
            ok = np.array([s is Status.OPTIMAL for s in ws.status])
            scale = float(np.max(np.abs(full.objective[ok]), initial=1e-12))
            # 1e-6 (the project's agreement standard with HiGHS): all points are ONE Clarabel LP, whose duality-gap
            # tolerance (1e-9) is on the sum of the points' scaled objectives, so one point of 120 may end up to
            # ~1e-6 of its own optimum below it (measured 4.3e-7: 6 surfaces, C_L at its limit, the working-set
            # LP 102.425849 N against 102.425893 N for every row and HiGHS alone at that point); the tie-break slab
            # (formulate.FLOOR_LADDER, 1e-9..1e-7) adds to it
            np.testing.assert_allclose(ws.objective[ok], full.objective[ok], rtol=0, atol=1e-6 * scale)
            pscale = float(np.max(np.abs(full.prices[ok]), initial=1e-12))
            np.testing.assert_allclose(ws.prices[ok], full.prices[ok], rtol=0, atol=1e-5 * pscale)


@pytest.mark.parametrize("n_surf", [2, 3, 4, 6])
def test_polished_vertices_are_exact(n_surf: int) -> None:
    """Without a C_L limit (lift parallel to it makes an optimal edge) the maxima are vertices, polished to
    the exact vertex: the optimum equals HiGHS's dual simplex (an exact basic solution) to 1e-12."""
    rng = np.random.default_rng(60 + n_surf)
    count = 0
    for _ in range(6):
        sys, q = random_case(rng, n_surf, points=40)
        limits = [lim for lim in random_limits(rng, sys, 0.9) if lim.output != "cl"]
        limits += [OutputLimit(s, 0.2) for s in sys.inputs if s not in {lim.output for lim in limits}]
        res = solve_system_lp(sys, q, limits)
        Y = unit_responses(sys, q)
        for i, st in enumerate(res.status):
            if st is not Status.OPTIMAL:
                continue
            rows = np.array([Y[i, sys.find_output(lim.output)] / lim.bound for lim in limits])
            h = linprog(-Y[i, sys.find_output("lift")], A_ub=np.vstack([rows, -rows]), b_ub=np.ones(2 * len(limits)),
                        bounds=[(None, None)] * n_surf, method="highs-ds")
            assert res.objective[i] == pytest.approx(-h.fun, rel=1e-12, abs=1e-12)
            count += 1
    assert count > 100


# -- a system that is not the section (the shape of issue 12's wing) -----------------------------------------

def two_strip_wing(k: float = 40.0) -> LinearAeroelasticSystem:
    """Two torsion springs in series (root-mid k, mid-tip k), strip aerodynamics on two strips, an aileron on
    the outer strip and a LE surface on the inner one (rigid), outputs named as a wing's: roll, lift,
    tip_twist and the surfaces. Built by hand from the matrices, no builder: the optimiser must need only
    names. Strip i at y_i, area S_i, lift slope a, aerodynamic centre e_i ahead of the elastic axis."""
    y, S, a, e, c = np.array([0.4, 1.1]), np.array([0.3, 0.3]), 6.0, np.array([0.03, 0.04]), 0.3
    cl_s = {"ail": (1, 3.0, -0.6), "le": (0, -0.2, -0.1)}  # strip, cl, cm of each surface
    K = np.array([[2 * k, -k], [-k, k]])
    A = np.diag(S * e * a)  # twist moment per unit q per unit twist: q S e a theta
    B1 = np.zeros((2, 2))
    roll_u, lift_u = np.zeros(2), np.zeros(2)
    for j, (strip, cl, cm) in enumerate(cl_s.values()):
        B1[strip, j] = S[strip] * (e[strip] * cl + c * cm)
        roll_u[j], lift_u[j] = S[strip] * cl * y[strip], S[strip] * cl
    C1 = np.array([S * a * y, S * a, [0, 0], [0, 0], [0, 0]])
    D1 = np.array([roll_u, lift_u, [0, 0], [0, 0], [0, 0]])
    C0 = np.array([[0, 0], [0, 0], [0, 1], [0, 0], [0, 0]], dtype=float)
    D0 = np.array([[0, 0], [0, 0], [0, 0], [1, 0], [0, 1]], dtype=float)
    return LinearAeroelasticSystem(K=K, A=A, B0=np.zeros((2, 2)), B1=B1, C0=C0, C1=C1, D0=D0, D1=D1,
                                   states=("theta_mid", "theta_tip"), inputs=("ail", "le"),
                                   outputs=("roll", "lift", "tip_twist", "ail", "le"),
                                   output_units=("N m", "N", "rad", "rad", "rad"))


def test_a_wing_shaped_system_divergence_and_max_roll() -> None:
    """Divergence: det(K - q A) = 0 is a quadratic in q here, solved in closed form; max roll against HiGHS."""
    sys = two_strip_wing()
    k, (a1, a2) = 40.0, np.diag(sys.A)
    # det [[2k - q a1, -k], [-k, k - q a2]] = a1 a2 q^2 - k (a1 + 2 a2) q + k^2 = 0
    roots = np.roots([a1 * a2, -k * (a1 + 2 * a2), k * k])
    assert sys.divergence_pressures() == pytest.approx(np.sort(roots.real), rel=1e-12)
    q = np.linspace(10.0, 0.9 * sys.divergence_pressure(), 30)
    limits = [OutputLimit("ail", math.radians(15.0)), OutputLimit("le", math.radians(15.0)),
              OutputLimit("tip_twist", math.radians(2.0))]
    res = solve_system_lp(sys, q, limits, output="roll", divergence_margin=0.05)
    Y = unit_responses(sys, q)
    for i in range(q.size):
        rows = np.array([Y[i, sys.find_output(lim.output)] / lim.bound for lim in limits])
        h = linprog(-Y[i, sys.find_output("roll")], A_ub=np.vstack([rows, -rows]), b_ub=np.ones(6),
                    bounds=[(None, None)] * 2, method="highs")
        assert res.status[i] is Status.OPTIMAL
        assert res.objective[i] == pytest.approx(-h.fun, rel=1e-9)
    # the aileron alone reverses inside the grid (its roll per unit deflection changes sign), yet the largest
    # roll stays positive everywhere: the two surfaces together keep control power past aileron reversal
    ail = sys.output_maps(q)["roll"][:, sys.find_input("ail")]
    assert ail[0] > 0 > ail[-1]
    assert np.all(res.objective > 0)


@pytest.mark.parametrize("objective", ["max-output", "max-output-held", "min-effort"])
def test_every_point_beyond_divergence(objective: str) -> None:
    sys = two_strip_wing()
    kw: dict[str, object] = {} if objective == "max-output" else {"reference": "ail", "held": 0.1}
    if objective == "min-effort":
        kw["target"] = 1.0
    q = np.array([0.97, 1.5]) * sys.divergence_pressure()
    res = solve_system_lp(sys, q, [OutputLimit("ail", 0.2)], objective, output="roll", divergence_margin=0.05,
                          **kw)  # type: ignore[arg-type]
    assert res.status_values() == ("excluded-divergence", "excluded-divergence")
    assert np.all(np.isnan(res.commands))
