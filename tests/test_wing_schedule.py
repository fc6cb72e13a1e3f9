"""The wing schedules against an independent per-point LP (issue 12, "Must show").

On seeds 3 and 4 of the max-roll test (5 and 6 surfaces, many near-parallel strip-incidence rows) Clarabel
stops at ``AlmostSolved`` inside ``solve_system_lp``; ``solve_wing_lp`` then retries with the cvxpy backend,
and the answer agrees with HiGHS too.

Random wings (tapered, swept either way, 2-6 surfaces on both edges with partial, non-overlapping
same-edge spans, compliant and rigid servos, limits on deflections, commands, hinge moments, strip
incidences, root loads and tip twist). The reference LP at each q is built here from the system's
own solve at unit commands (``system.response(q, e_j)``, columns of the output map), not from
``output_maps``, and solved by HiGHS (``scipy.optimize.linprog``); the package solves all points in
one block LP (Clarabel, working set, polishing). Objectives agree to 1e-6 relative, statuses match.
min-load (solved by HiGHS in the package) is checked against cvxpy/Clarabel.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.optimize

from gearing_opt.optimise.pointwise import Status
from gearing_opt.optimise.wing.schedule import fixed_gearing, min_load_schedule, solve_wing_lp
from gearing_opt.system.limits import OutputLimit
from gearing_opt.system.linear import LinearAeroelasticSystem
from gearing_opt.system.section import Surface
from gearing_opt.wing.builder import wing_system
from gearing_opt.wing.geometry import WingGeometry, WingModel, WingSurface


def _segments(rng: np.random.Generator, k: int) -> list[tuple[float, float]]:
    """k adjacent spans, each at least 0.05 wide, covering a random part of the semi-span."""
    if k == 0:
        return []
    total = rng.uniform(0.5, 1.0)
    widths = 0.05 + (total - 0.05 * k) * rng.dirichlet(np.ones(k))
    start = rng.uniform(0.0, 1.0 - total)
    cuts = np.concatenate([[start], start + np.cumsum(widths)])
    return [(float(cuts[i]), float(min(cuts[i + 1], 1.0))) for i in range(k)]


def random_wing(rng: np.random.Generator, n_surfaces: int) -> tuple[LinearAeroelasticSystem, tuple[OutputLimit, ...]]:
    n_te = max(1, min(3, n_surfaces - rng.integers(0, 4)))
    n_le = n_surfaces - n_te
    surfs: list[WingSurface] = []
    for edge, count in (("trailing", n_te), ("leading", n_le)):
        for span in _segments(rng, count):
            k = len(surfs)
            te = edge == "trailing"
            compliant = rng.random() < 0.3
            sf = Surface(name=f"s{k}", edge="trailing" if te else "leading",
                         chord_fraction=float(rng.uniform(0.15, 0.3) if te else rng.uniform(0.1, 0.2)),
                         cl=float(rng.uniform(2.0, 4.0) if te else rng.uniform(-0.3, -0.05)),
                         cm=float(rng.uniform(-0.8, -0.3) if te else rng.uniform(-0.15, -0.05)),
                         ch_alpha=float(rng.uniform(-0.6, -0.2)), ch_self=float(rng.uniform(-1.0, -0.3)),
                         stiffness=float(rng.uniform(200.0, 2000.0)) if compliant else math.inf,
                         torque_limit=float(rng.uniform(2.0, 10.0)) if rng.random() < 0.5 else None)
            surfs.append(WingSurface(sf, span))
    root = float(rng.uniform(0.25, 0.4))
    geom = WingGeometry(semi_span=float(rng.uniform(1.0, 2.5)), root_chord=root,
                        tip_chord=root * float(rng.uniform(0.5, 1.0)), elastic_axis=float(rng.uniform(0.3, 0.45)),
                        sweep=float(rng.uniform(-0.3, 0.4)))
    model = WingModel(geometry=geom, stations=int(rng.integers(6, 16)), ei=float(rng.uniform(1e3, 5e3)),
                      gj=float(rng.uniform(200.0, 800.0)), cl_alpha=2 * math.pi, surfaces=tuple(surfs))
    system = wing_system(model)
    lims: list[OutputLimit] = []
    for ws in surfs:
        lims.append(OutputLimit(ws.name, math.radians(float(rng.uniform(8.0, 25.0)))))
        if ws.surface.compliant:
            lims.append(OutputLimit(f"{ws.name}_cmd", math.radians(float(rng.uniform(10.0, 30.0)))))
        if ws.surface.torque_limit is not None:
            lims.append(OutputLimit(f"{ws.name}_hinge_moment", ws.surface.torque_limit))
    if rng.random() < 0.7:
        lims += [OutputLimit(f"incidence_{k + 1}", math.radians(10.0)) for k in range(model.stations)]
    for name, lo, hi in (("root_torsion", 2.0, 20.0), ("tip_twist", 0.02, 0.1), ("root_bending", 50.0, 400.0)):
        if rng.random() < 0.5:
            lims.append(OutputLimit(name, float(rng.uniform(lo, hi))))
    return system, tuple(lims)


def grid(system: LinearAeroelasticSystem) -> np.ndarray:
    qd = system.divergence_pressure()
    top = min(0.95 * qd, 8000.0)  # up to about 115 m/s at sea level
    return np.linspace(0.02 * top, top, 9)


def unit_maps(system: LinearAeroelasticSystem, q: float) -> np.ndarray:
    """(p, m) output map from the system's solve at each unit command (independent of output_maps)."""
    m = len(system.inputs)
    return np.stack([system.response(np.array([q]), np.eye(m)[j])[0] for j in range(m)], axis=1)


def highs_max(M: np.ndarray, c: np.ndarray, lims: tuple[OutputLimit, ...], sys_: LinearAeroelasticSystem
              ) -> tuple[int, float]:
    rows = [M[sys_.find_output(lim.output)] / lim.bound for lim in lims]
    A = np.array([r for row in rows for r in (row, -row)])
    res = scipy.optimize.linprog(-c, A_ub=A, b_ub=np.ones(A.shape[0]), bounds=[(None, None)] * M.shape[1],
                                 method="highs")
    return res.status, (-res.fun if res.status == 0 else math.nan)


@pytest.mark.parametrize("seed", range(10))
def test_max_roll_matches_highs(seed: int) -> None:
    """max roll: statuses and optimum roll moment agree with per-point HiGHS to 1e-6 (2-6 surfaces)."""
    rng = np.random.default_rng(100 + seed)
    system, lims = random_wing(rng, 2 + seed % 5)
    assert len(system.inputs) == 2 + seed % 5
    q = grid(system)
    res = solve_wing_lp(system, q, lims, "max-output", output="roll_moment", divergence_margin=0.02)
    roll = system.find_output("roll_moment")
    for i, qi in enumerate(q):
        if res.status[i] is Status.EXCLUDED_DIVERGENCE:
            assert qi > 0.97 * system.divergence_pressure()
            continue
        M = unit_maps(system, qi)
        status, best = highs_max(M, M[roll], lims, system)
        assert status == 0 and res.status[i] is Status.OPTIMAL
        assert res.objective[i] == pytest.approx(best, rel=1e-6, abs=1e-9 * max(1.0, abs(best)))


@pytest.mark.parametrize("seed", range(6))
def test_min_effort_matches_highs(seed: int) -> None:
    """min-effort: reference held, roll >= target; the least sum of |delta| of the others agrees with
    HiGHS (variables u and |delta| bounds) to 1e-6; target-unreachable exactly where HiGHS is infeasible."""
    rng = np.random.default_rng(300 + seed)
    system, lims = random_wing(rng, 6 - seed % 5)
    q = grid(system)
    ref = system.inputs[0]
    held = 0.5 * next(lim.bound for lim in lims if lim.output == ref)
    roll = system.find_output("roll_moment")
    scale = rng.uniform(0.3, 1.5)
    target = np.array([scale * abs(unit_maps(system, qi)[roll, 0]) * held for qi in q])
    res = solve_wing_lp(system, q, lims, "min-effort", output="roll_moment", reference=ref, held=held,
                        target=target, divergence_margin=0.02)
    m = len(system.inputs)
    for i, qi in enumerate(q):
        if res.status[i] is Status.EXCLUDED_DIVERGENCE:
            continue
        M = unit_maps(system, qi)
        others = [system.find_output(s) for s in system.inputs[1:]]
        # variables (u (m), a (m-1)): min sum a, a >= +-delta_s, |limits| <= 1, roll >= target, delta_ref = held
        rows, rhs = [], []
        for k, o in enumerate(others):
            e = np.zeros(m - 1)
            e[k] = -1.0
            rows += [np.r_[M[o], e], np.r_[-M[o], e]]
            rhs += [0.0, 0.0]
        for lim in lims:
            g = M[system.find_output(lim.output)] / lim.bound
            rows += [np.r_[g, np.zeros(m - 1)], np.r_[-g, np.zeros(m - 1)]]
            rhs += [1.0, 1.0]
        rows.append(np.r_[-M[roll], np.zeros(m - 1)])
        rhs.append(-target[i])
        A_eq = np.r_[M[system.find_output(ref)], np.zeros(m - 1)][None, :]
        sol = scipy.optimize.linprog(np.r_[np.zeros(m), np.ones(m - 1)], A_ub=np.array(rows), b_ub=np.array(rhs),
                                     A_eq=A_eq, b_eq=[held], bounds=[(None, None)] * (2 * m - 1), method="highs")
        if sol.status == 2:
            assert res.status[i] in (Status.TARGET_UNREACHABLE, Status.INFEASIBLE)
            continue
        assert sol.status == 0 and res.status[i] is Status.OPTIMAL
        assert res.objective[i] == pytest.approx(sol.fun, rel=1e-6, abs=1e-8)


def test_fixed_gearing_scales_to_the_first_limit() -> None:
    """A baseline's scale t makes its worst limit exactly active and no limit exceeded (system's solve)."""
    rng = np.random.default_rng(7)
    system, lims = random_wing(rng, 4)
    q = grid(system)[:5]
    u = rng.normal(size=len(system.inputs))
    scale, roll, binding = fixed_gearing(system, q, lims, u, np.ones(q.shape, dtype=bool))
    for i, qi in enumerate(q):
        y = system.response(np.array([qi]), scale[i] * u)[0]
        ratios = [abs(y[system.find_output(lim.output)]) / lim.bound for lim in lims]
        assert max(ratios) == pytest.approx(1.0, rel=1e-10)
        assert lims[int(np.argmax(ratios))].output == binding[i]
        assert roll[i] == pytest.approx(abs(y[system.find_output("roll_moment")]), rel=1e-10)


def test_min_load_against_cvxpy() -> None:
    """min-load (HiGHS in the package) equals cvxpy/Clarabel's min |root_bending| s.t. roll >= target."""
    cp = pytest.importorskip("cvxpy")
    rng = np.random.default_rng(11)
    system, lims = random_wing(rng, 5)
    q = grid(system)[:6]
    target = np.full(q.shape, 5.0)
    res = min_load_schedule(system, q, lims, target, 0.02)
    for i, qi in enumerate(q):
        M = unit_maps(system, qi)
        u = cp.Variable(M.shape[1])
        cons = [M[system.find_output("roll_moment")] @ u >= target[i]]
        cons += [cp.abs(M[system.find_output(lim.output)] @ u) <= lim.bound for lim in lims]
        prob = cp.Problem(cp.Minimize(cp.abs(M[system.find_output("root_bending")] @ u)), cons)
        prob.solve(solver=cp.CLARABEL)
        if prob.status == "infeasible":
            assert res.status[i] is Status.TARGET_UNREACHABLE
            continue
        assert res.status[i] is Status.OPTIMAL
        assert res.objective[i] == pytest.approx(prob.value, rel=1e-6, abs=1e-6)
