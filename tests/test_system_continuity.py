"""Continuous schedules over a system (``solve_system_lp(..., continuity=SystemContinuity(...))``).

What these tests guard against:

- a joint LP that is not the one the docs describe (rows on the wrong neighbours, samples in the wrong place,
  a rate on the command instead of the actual deflection, q-margin rows at the wrong pressure, lazily
  generated rows that never come back, a per-point objective where the schedule's total is meant): random
  3- and 4-surface sections, rigid and compliant, against a joint LP written here and solved by HiGHS, its
  rows from ``system.response`` at unit commands (every limit, also the constant ones, at every sample;
  commands interpolated linearly in q): total objective to 1e-6 relative and identical statuses, every
  objective (max-min-output over two outputs too; the maximising ones guarded, as
  tests/test_system_continuity_guard.py's two-stage LP);
- ``continuity=None`` changing today's pointwise answers (identical arrays);
- the n-surface path departing from the te/le path at n = 2 with rate rows, between-point rows and q_margin:
  the shipped problems against ``solve_convex``;
- a schedule that violates its limits between grid points (the dense check, measured here independently);
- a held chain that a rate limit breaks reported as anything but ``infeasible`` with ``rate_limit``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import sparse
from scipy.optimize import linprog

from gearing_opt.optimise.pair_rows import Q_SAMPLES
from gearing_opt.optimise.section.shorthand import section_continuity
from gearing_opt.optimise.section.convex import solve_convex
from gearing_opt.optimise.continuity import SystemContinuity, constant_outputs
from gearing_opt.optimise.pointwise import Status, solve_system_lp
from gearing_opt.files.section import load_problem
from gearing_opt.system import (LinearAeroelasticSystem, OutputLimit, limits_from_problem, min_effort_target,
                                pressures_from_problem, section_system, system_from_problem)

from ._cli_helpers import ROOT
from .test_system_lp import random_limits, unit_responses
from .test_system_section import random_section, random_surfaces

REL = 1e-6


# -- the independent joint LP -----------------------------------------------------------------------------------

@dataclasses.dataclass
class Joint:
    """A joint LP ``min c x`` s.t. ``A x <= b``, ``Aeq x = beq`` over stacked per-point variables."""

    nv: int
    npts: int
    rows: list = dataclasses.field(default_factory=list)   # (dict col -> coef, rhs)
    eqs: list = dataclasses.field(default_factory=list)

    def col(self, i: int, j: int) -> int:
        return i * self.nv + j

    def solve(self, c: np.ndarray) -> tuple[int, float, np.ndarray]:
        n = self.npts * self.nv

        def mat(rows: list) -> tuple[sparse.csr_matrix | None, np.ndarray | None]:
            if not rows:
                return None, None
            r = [k for k, (d, _) in enumerate(rows) for _ in d]
            cc = [j for d, _ in rows for j in d]
            v = [x for d, _ in rows for x in d.values()]
            return sparse.csr_matrix((v, (r, cc)), shape=(len(rows), n)), np.array([b for _, b in rows])

        a, b = mat(self.rows)
        ae, be = mat(self.eqs)
        res = linprog(c, A_ub=a, b_ub=b, A_eq=ae, b_eq=be, bounds=[(None, None)] * n, method="highs")
        return res.status, (res.fun if res.status == 0 else math.nan), (res.x if res.status == 0 else None)


def limit_rows_at(sys: LinearAeroelasticSystem, qs: np.ndarray, limits: list[OutputLimit]) -> np.ndarray:
    """(len(qs), L, m): each limit's output per unit command (system.response, not output_maps), divided by its
    bound."""
    Y = unit_responses(sys, np.asarray(qs, float))
    return np.stack([Y[:, sys.find_output(lim.output)] / lim.bound for lim in limits], axis=1)


def build_joint(sys: LinearAeroelasticSystem, q: np.ndarray, x: np.ndarray, pts: np.ndarray,
                limits: list[OutputLimit], cont: SystemContinuity, samples: int, extra: int,
                reference: str | None, held: float | None) -> Joint:
    """Rows of the points ``pts`` (indices into q): limits at each q and at q (1 + s m), the held row, rate rows
    and limits at ``samples`` interior samples of each interval between consecutive indices. Variables per
    point: m commands then ``extra`` more."""
    m = len(sys.inputs)
    J = Joint(nv=m + extra, npts=pts.size)
    qp = q[pts]
    for i in range(pts.size):
        qs = [qp[i]] + [qp[i] * (1 + s * cont.q_margin) for s in (cont.q_samples if cont.q_margin > 0 else ())]
        for rows in limit_rows_at(sys, np.array(qs), limits):
            for r in rows:
                for sign in (1.0, -1.0):
                    J.rows.append(({J.col(i, j): sign * r[j] for j in range(m)}, 1.0))
        if reference is not None:
            e = unit_responses(sys, qp[i:i + 1])[0, sys.find_output(reference)]
            J.eqs.append(({J.col(i, j): e[j] for j in range(m)}, held))
    for i in range(pts.size - 1):
        if pts[i + 1] != pts[i] + 1:
            continue
        ya, yb = unit_responses(sys, qp[i:i + 1])[0], unit_responses(sys, qp[i + 1:i + 2])[0]
        for name, rate in cont.rates.items():
            k = sys.find_output(name)
            for sign in (1.0, -1.0):
                d = {J.col(i, j): -sign * ya[k, j] for j in range(m)}
                for j in range(m):
                    d[J.col(i + 1, j)] = sign * yb[k, j]
                J.rows.append((d, rate * abs(x[pts[i + 1]] - x[pts[i]])))
        if not cont.between or samples == 0:
            continue
        t = np.arange(1, samples + 1) / (samples + 1)
        rows = limit_rows_at(sys, (1 - t) * qp[i] + t * qp[i + 1], limits)
        for tk, rk in zip(t, rows):
            for r in rk:
                for sign in (1.0, -1.0):
                    d = {J.col(i, j): sign * (1 - tk) * r[j] for j in range(m)}
                    for j in range(m):
                        d[J.col(i + 1, j)] = sign * tk * r[j]
                    J.rows.append((d, 1.0))
    return J


def point_status(sys: LinearAeroelasticSystem, qi: float, limits: list[OutputLimit], q_margin: float,
                 objective: str, output: str, outputs: list[str], reference: str | None, held: float | None) -> str:
    """One point alone by HiGHS (grid and q-margin rows): optimal / infeasible / unbounded."""
    cont = SystemContinuity(between=False, q_margin=q_margin)
    J = build_joint(sys, np.array([qi]), np.array([qi]), np.array([0]), limits, cont, 0, 1, reference, held)
    m = len(sys.inputs)
    Y = unit_responses(sys, np.array([qi]))[0]
    for o in (outputs if objective == "max-min-output" else [output]):
        J.rows.append(({**{j: -Y[sys.find_output(o), j] for j in range(m)}, m: 1.0}, 0.0))
    c = np.zeros(m + 1)
    c[m] = -1.0
    st, _, _ = J.solve(c)
    return {0: "optimal", 2: "infeasible", 3: "unbounded"}[st]


def independent(sys: LinearAeroelasticSystem, q: np.ndarray, limits: list[OutputLimit], objective: str,
                cont: SystemContinuity, samples: int, *, output: str = "lift", outputs: list[str] = (),
                reference: str | None = None, held: float | None = None, target: np.ndarray | None = None,
                margin: float = 0.2) -> tuple[list[str], float, np.ndarray, Joint | None]:
    """Statuses and the total objective (stage 1: min-effort's total of min(output, target)) by HiGHS."""
    m = len(sys.inputs)
    x = q if cont.x is None else cont.x
    qd = sys.divergence_pressure()
    status = ["excluded-divergence" if qi * (1 + cont.q_margin) > (1 - margin) * qd else
              point_status(sys, qi, limits, cont.q_margin, objective, output, list(outputs), reference, held)
              for qi in q]
    pts = np.array([i for i, s in enumerate(status) if s == "optimal"], dtype=int)
    # a held chain the rates break: the first point whose prefix has no command (a linear scan)
    if reference is not None and cont.rates:
        keep, start = [], 0
        while start < pts.size:
            end = start
            while end + 1 < pts.size and pts[end + 1] == pts[end] + 1:
                end += 1
            a = start
            for b in range(start, end + 1):
                J = build_joint(sys, q, x, pts[a:b + 1], limits, dataclasses.replace(cont, between=False), 0, 0,
                                reference, held)
                if J.solve(np.zeros(J.npts * J.nv))[0] == 0:
                    keep.append(pts[b])
                else:
                    status[pts[b]] = "infeasible"
                    a = b + 1
            start = end + 1
        pts = np.array(keep, dtype=int)
    if pts.size == 0:
        return status, 0.0, pts, None
    J = build_joint(sys, q, x, pts, limits, cont, samples, 1, reference, held)
    Y = unit_responses(sys, q[pts])
    objs = outputs if objective == "max-min-output" else [output]
    for i in range(pts.size):
        for o in objs:
            J.rows.append(({**{J.col(i, j): -Y[i, sys.find_output(o), j] for j in range(m)}, J.col(i, m): 1.0}, 0.0))
        if objective == "min-effort":
            J.rows.append(({J.col(i, m): 1.0}, float(target[pts[i]])))
    c = np.zeros(J.npts * J.nv)
    c[m::J.nv] = -1.0
    st, fun, sol = J.solve(c)
    if st == 2:
        for i in pts:
            status[i] = "infeasible"
        return status, 0.0, pts, None
    assert st == 0, st
    if objective == "min-effort":
        for k, i in enumerate(pts):
            lift = float(Y[k, sys.find_output(output)] @ sol[k * J.nv:k * J.nv + m])
            if min(lift, target[i]) < target[i] - 1e-9 * abs(target[i]):
                status[i] = "target-unreachable"
    return status, -fun, pts, J


def independent_effort(sys: LinearAeroelasticSystem, q: np.ndarray, pts: np.ndarray, limits: list[OutputLimit],
                       cont: SystemContinuity, samples: int, reference: str, held: float, floors: np.ndarray) -> float:
    """min-effort's second stage by HiGHS: the least total sum |delta_s| (non-reference surfaces) with every
    coupling row and lift_i >= floors_i."""
    m = len(sys.inputs)
    others = [s for s in sys.inputs if s != reference]
    x = q if cont.x is None else cont.x
    J = build_joint(sys, q, x, pts, limits, cont, samples, len(others), reference, held)
    Y = unit_responses(sys, q[pts])
    for i in range(pts.size):
        J.rows.append(({J.col(i, j): -Y[i, sys.find_output("lift"), j] for j in range(m)}, -float(floors[i])))
        for k, o in enumerate(others):
            for sign in (1.0, -1.0):
                J.rows.append(({**{J.col(i, j): sign * Y[i, sys.find_output(o), j] for j in range(m)},
                                J.col(i, m + k): -1.0}, 0.0))
    c = np.zeros(J.npts * J.nv)
    for i in range(pts.size):
        c[i * J.nv + m:(i + 1) * J.nv] = 1.0
    st, fun, _ = J.solve(c)
    assert st == 0
    return fun


# -- random sections ------------------------------------------------------------------------------------------

def random_system(rng: np.random.Generator, n_surf: int, compliant: bool) -> LinearAeroelasticSystem:
    while True:
        surfs = random_surfaces(rng, n_surf)
        surfs = [dataclasses.replace(s, stiffness=rng.uniform(0.5, 5.0) if compliant else math.inf) for s in surfs]
        sys = section_system(random_section(rng), surfs)
        if sys.divergence_pressure() > 50.0:
            return sys


OBJECTIVES = ["max-output", "max-output-held", "min-effort", "max-min-output"]


def case_kwargs(rng: np.random.Generator, sys: LinearAeroelasticSystem, q: np.ndarray, objective: str
                ) -> dict[str, object]:
    if objective == "max-output":
        return {}
    if objective == "max-min-output":
        return {"outputs": ["lift", "cl"] if rng.uniform() < 0.5 else ["lift", "s0"]}
    kw: dict[str, object] = {"reference": "s0", "held": math.radians(float(rng.uniform(1.0, 4.0)))}
    if objective == "min-effort":
        kw["target"] = q * float(rng.uniform(0.002, 0.02))
    return kw


@pytest.mark.parametrize("objective", OBJECTIVES)
@pytest.mark.parametrize("n_surf", [3, 4])
def test_joint_optimum_equals_an_independent_joint_highs_lp(objective: str, n_surf: int) -> None:
    rng = np.random.default_rng(100 + n_surf + 10 * OBJECTIVES.index(objective))
    seen: set[str] = set()
    binding: set[str] = set()
    for k in range(4):
        sys = random_system(rng, n_surf, compliant=k % 2 == 1)
        qd = sys.divergence_pressure()
        q = np.linspace(0.05, 1.0, 9) * min(qd, 3000.0)
        limits = random_limits(rng, sys, 0.8)
        rates = {s: float(rng.uniform(0.1, 2.0)) / q[-1] for s in sys.inputs if rng.uniform() < 0.7}
        cont = SystemContinuity(rates=rates, between=True, samples=int(rng.integers(1, 4)),
                                q_margin=float(rng.choice([0.0, 0.02, 0.05])))
        kw = case_kwargs(rng, sys, q, objective)
        res = solve_system_lp(sys, q, limits, objective, continuity=cont, **kw)  # type: ignore[arg-type]
        ind = dict(kw)
        tgt = ind.pop("target", None)
        used = res.between_check  # the samples the solve ended with (refined four times where the check asked)
        assert used is not None and (used["samples"] == cont.samples or used["refined"])
        status, total, pts, J = independent(sys, q, limits, objective,
                                            dataclasses.replace(cont, q_samples=used["q_samples"] or Q_SAMPLES),
                                            used["samples"], target=tgt, **ind)  # type: ignore[arg-type]
        assert res.status_values() == tuple(status)
        seen.update(status)
        ok = np.array([s in ("optimal", "target-unreachable") for s in status])
        if not ok.any():
            continue
        binding.update(n for a in res.active for n in a if n == "rate_limit" or n.endswith("@between"))
        if objective == "min-effort":
            mine = float(np.sum(np.minimum(res.output("lift")[ok], tgt[ok])))
            # the second stage: given the lift this schedule keeps at each point, no less effort is possible
            floors = np.minimum(res.output("lift")[ok], tgt[ok]) * (1 - 1e-9)
            eff = independent_effort(sys, q, pts, limits, dataclasses.replace(cont, q_samples=used["q_samples"] or
                                     Q_SAMPLES), used["samples"], ind["reference"], ind["held"], floors)
            assert float(np.sum(res.objective[ok])) == pytest.approx(eff, rel=REL, abs=1e-9)
        elif objective == "max-min-output":
            mine = float(np.sum(res.objective[ok]))
        else:
            mine = float(np.sum(res.output("lift")[ok]))
        if objective != "min-effort" and pts.size >= 2:  # the guarded sum (tests/test_system_continuity_guard.py)
            from .test_system_continuity_guard import guarded

            objs = list(kw["outputs"]) if objective == "max-min-output" else ["lift"]
            total = guarded(sys, q, pts, limits, dataclasses.replace(cont, q_samples=used["q_samples"] or Q_SAMPLES),
                            used["samples"], objs, kw.get("reference"), kw.get("held"))[3]
        assert mine == pytest.approx(total, rel=REL, abs=REL * float(np.sum(np.abs(res.values[ok][:, 0]))))
    assert "optimal" in seen
    if objective != "min-effort":  # the coupling rows bind somewhere, so the comparison tests them
        assert "rate_limit" in binding and any(n.endswith("@between") for n in binding)


# -- continuity=None is today's pointwise path -----------------------------------------------------------------

@pytest.mark.parametrize("objective", ["max-output", "max-output-held", "min-effort"])
def test_no_continuity_is_the_pointwise_path(objective: str) -> None:
    """continuity=None and a SystemContinuity that couples nothing give identical arrays (the pointwise path,
    untouched; tests/test_system_lp.py checks it against HiGHS per point); only the latter is densely checked,
    and its check equals the one written here (system.response on the interpolated commands)."""
    rng = np.random.default_rng(5)
    sys = random_system(rng, 3, compliant=True)
    q = np.linspace(0.05, 1.1, 30) * min(sys.divergence_pressure(), 3000.0)
    limits = random_limits(rng, sys, 0.8)
    kw = case_kwargs(rng, sys, q, objective)
    a = solve_system_lp(sys, q, limits, objective, **kw)  # type: ignore[arg-type]
    b = solve_system_lp(sys, q, limits, objective, continuity=SystemContinuity(between=False),
                        **kw)  # type: ignore[arg-type]
    assert a.status == b.status and a.active == b.active
    for f in ("commands", "values", "objective", "prices"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    assert a.between_max_violation is None and a.between_check is None and a.pointwise_objective is None
    ok = np.array([s in (Status.OPTIMAL, Status.TARGET_UNREACHABLE) for s in b.status])
    worst = 0.0
    t = np.linspace(0, 1, 25)
    for i in range(q.size - 1):
        if ok[i] and ok[i + 1]:
            u = (1 - t)[:, None] * b.commands[i] + t[:, None] * b.commands[i + 1]
            y = sys.response((1 - t) * q[i] + t * q[i + 1], u)
            for lim in limits:
                worst = max(worst, float(np.max(np.abs(y[:, sys.find_output(lim.output)]) / lim.bound - 1.0)))
    assert b.between_max_violation == pytest.approx(max(worst, 0.0), abs=1e-12)


def test_constant_outputs_are_the_command_and_rigid_deflection_maps() -> None:
    """Detected from the matrices, checked here by the maps at two pressures."""
    rng = np.random.default_rng(8)
    sys = random_system(rng, 4, compliant=False)
    surfs = [dataclasses.replace(s, stiffness=2.0 if k == 1 else math.inf)
             for k, s in enumerate(random_surfaces(rng, 3))]
    sys = section_system(random_section(rng), surfs)
    const = constant_outputs(sys)
    mp = sys.output_maps(np.array([10.0, 0.5 * min(sys.divergence_pressure(), 2000.0)]))
    for k, name in enumerate(sys.outputs):
        same = np.allclose(mp.matrix[0, k], mp.matrix[1, k], rtol=0, atol=1e-12)
        assert (name in const) == same, name
    assert {"s0_cmd", "s1_cmd", "s2_cmd", "s0", "s2"} <= const and "s1" not in const


# -- n = 2: the te/le path with rate rows, between-point rows and q_margin ---------------------------------------

SHIPPED = ["paper-ec-m0.08595", "paper-ec-0", "paper-ec-0.06365", "paper-ec-m0.08595-compliant",
           "objective-max-control-power", "objective-min-effort"]


def te_le_case(name: str, q_margin: float | None, rate_deg: float | None = None):
    p = load_problem(ROOT / "problems" / f"{name}.toml")
    if q_margin is not None:
        p = dataclasses.replace(p, limits=dataclasses.replace(p.limits, q_margin=q_margin))
    if rate_deg is not None:
        p = dataclasses.replace(p, schedule=dataclasses.replace(p.schedule, deflection_rate=math.radians(rate_deg)))
    return p


def system_path(p, idx: np.ndarray):
    """The te/le problem through solve_system_lp: its system, limits and q at the te/le path's included points,
    the te/le continuity as a SystemContinuity (x = lambda; with the TE held the LE rate)."""
    lam = p.lambdas()
    obj = p.schedule.objective
    held = p.schedule.held_te_deflection() if obj != "max-lift" else None
    cont = section_continuity(p, lam[idx], held)
    sys, q, lims = system_from_problem(p), pressures_from_problem(p)[idx], limits_from_problem(p)
    kw: dict[str, object] = {} if held is None else {"reference": "te", "held": held}
    if obj == "min-effort":
        kw["target"] = min_effort_target(p, q)
    name = {"max-lift": "max-output", "max-control-power": "max-output-held", "min-effort": "min-effort"}[obj]
    res = solve_system_lp(sys, q, lims, name, divergence_margin=0.0, continuity=cont, **kw)  # type: ignore[arg-type]
    return res, sys, q, list(lims), cont


@pytest.mark.parametrize("q_margin", [None, 0.02])
@pytest.mark.parametrize("name", SHIPPED)
def test_the_te_le_dense_check_equals_the_model_layers(name: str, q_margin: float | None) -> None:
    """The te/le schedule's dense check (the system's own solve, summary ``between_points_max_violation``) equals
    the same check written here on the model layer (linear_maps of the section at the interpolated lambdas and
    at lambda (1 +/- q_margin), every te/le limit): to 1e-9, and < 1e-3; the default sample count is the te/le
    rule (interior_samples) when x is lambda."""
    from gearing_opt.model.equilibrium import SectionModel
    from gearing_opt.model.response import linear_maps
    from gearing_opt.optimise.pair_rows import CHECK_PER_INTERVAL, CHECK_Q_SAMPLES, interior_samples
    from gearing_opt.optimise.limits import limit_specs

    p = te_le_case(name, q_margin)
    sched = solve_convex(p)
    st = np.array(sched.schedule.status)
    idx = np.flatnonzero([not s.startswith("excluded") for s in st])
    res, _, _, _, _ = system_path(p, idx)
    if p.schedule.between_points:
        assert res.between_check["samples"] == interior_samples(p.lambdas()[idx], np.arange(idx.size - 1))
    ok = np.array([s in ("optimal", "target-unreachable") for s in res.status_values()])
    lam, u = p.lambdas()[idx], res.commands
    t = np.linspace(0.0, 1.0, CHECK_PER_INTERVAL + 1)
    ls, us = [], []
    for k in range(idx.size - 1):
        if ok[k] and ok[k + 1]:
            ls.append((1 - t) * lam[k] + t * lam[k + 1])
            us.append((1 - t)[:, None] * u[k] + t[:, None] * u[k + 1])
    qm = p.limits.q_margin
    if qm > 0:
        s = np.linspace(-1.0, 1.0, CHECK_Q_SAMPLES)
        for k in np.flatnonzero(ok):
            ls.append(lam[k] * (1.0 + qm * s))
            us.append(np.repeat(u[k][None, :], s.size, axis=0))
    lv, uv = np.concatenate(ls), np.concatenate(us)
    maps = linear_maps(SectionModel.from_problem(p), lv)
    worst = max(float(np.max(np.abs(np.einsum("ni,ni->n", getattr(maps, sp.output), uv)) / sp.bound - 1.0))
                for sp in limit_specs(p))
    assert max(worst, 0.0) < 1e-3
    assert sched.summary["between_points_max_violation"] == pytest.approx(max(worst, 0.0), abs=1e-9)


# -- a held chain the rate breaks ------------------------------------------------------------------------------

@pytest.mark.parametrize("inc_deg, te_deg, rate_deg", [(0.5, 10.0, 1.0), (1.0, 10.0, 1.0), (0.5, 10.0, 5.0)])
def test_a_rate_broken_held_chain_names_rate_limit(inc_deg: float, te_deg: float, rate_deg: float) -> None:
    """max-control-power with a narrow LE window (le_incidence of 0.5-1 deg) that moves with lambda faster than
    the LE rate allows on a coarse grid: the te/le path drops the points its exact interval propagation cannot
    reach, naming rate_limit; the system path (bisection on prefixes with phase-one LPs) drops the same points
    with the same name, statuses equal a linear scan of prefixes by HiGHS, and the optimum its joint LP."""
    from .conftest import make_problem

    p = make_problem(limits={"le_incidence_deg": inc_deg, "alpha_deg": 10.0},
                     schedule={"objective": "max-control-power", "te_deflection_deg": te_deg, "points": 8,
                               "lambda": [0.05, 1.5], "deflection_rate_deg": rate_deg})
    old = solve_convex(p).schedule
    st = np.array(old.status)
    idx = np.flatnonzero([not s.startswith("excluded") for s in st])
    res, sys, q, lims, cont = system_path(p, idx)
    assert res.status_values() == tuple(st[idx])
    broken = [j for j, s in enumerate(res.status_values()) if s == "infeasible"]
    assert broken, "the case must break the chain"
    for j in broken:
        assert res.active[j] == ("rate_limit",)
        assert "rate_limit" in str(old["active_constraints"].iloc[idx[j]])
    status, total, _, _ = independent(sys, q, lims, "max-output-held", cont, res.between_check["samples"],
                                      reference="te", held=p.schedule.held_te_deflection(), margin=0.0)
    assert res.status_values() == tuple(status)
    ok = np.array([s == "optimal" for s in status])
    assert float(np.sum(res.output("lift")[ok])) == pytest.approx(total, rel=REL)


# -- max-min-output point by point ------------------------------------------------------------------------------

def test_max_min_output_pointwise_equals_highs() -> None:
    """Without continuity max-min-output is per point: status (optimal / unbounded, the recession LP) and the
    largest smallest output equal HiGHS's on the epigraph LP built here from system.response; some limit sets
    leave it unbounded (the limits do not bound one output) and are reported so."""
    rng = np.random.default_rng(77)
    seen = set()
    for k in range(8):
        sys = random_system(rng, 3 + k % 2, compliant=k % 2 == 0)
        q = np.linspace(0.05, 0.75, 7) * min(sys.divergence_pressure(), 3000.0)
        limits = random_limits(rng, sys, 0.9)
        outs = ["lift", "cl"] if k % 2 else ["lift", "s1", "alpha"]
        if k % 4 == 1:  # one deflection limited: lift and C_L grow together without bound
            limits = [OutputLimit("s0", math.radians(10.0))]
        res = solve_system_lp(sys, q, limits, "max-min-output", outputs=outs)
        for i, qi in enumerate(q):
            st = point_status(sys, qi, limits, 0.0, "max-min-output", "lift", outs, None, None)
            assert res.status_values()[i] == st
            seen.add(st)
            if st != "optimal":
                continue
            m = len(sys.inputs)
            J = build_joint(sys, np.array([qi]), np.array([qi]), np.array([0]), limits, SystemContinuity(between=False),
                            0, 1, None, None)
            Y = unit_responses(sys, np.array([qi]))[0]
            for o in outs:
                J.rows.append(({**{j: -Y[sys.find_output(o), j] for j in range(m)}, m: 1.0}, 0.0))
            c = np.zeros(m + 1)
            c[m] = -1.0
            _, fun, _ = J.solve(c)
            assert res.objective[i] == pytest.approx(-fun, rel=REL, abs=1e-9)
            assert res.objective[i] == pytest.approx(min(res.output(o)[i] for o in outs), rel=1e-12)
    assert {"optimal", "unbounded"} <= seen


def test_a_wing_shaped_system_with_q_as_schedule_variable() -> None:
    """No section names and x = q (wings): max roll with a tip-twist limit, a rate on both (rigid) surfaces per
    Pa, between-point rows (default count from 0.006 of the divergence pressure) and q_margin; the joint optimum
    equals the HiGHS joint LP, the commands' maps being constant no deflection limit gets sampled rows, and the
    rate binds (roll reversal makes the aileron swing)."""
    from .test_system_lp import two_strip_wing

    sys = two_strip_wing()
    assert constant_outputs(sys) == {"ail", "le"}
    qd = sys.divergence_pressure()
    q = np.linspace(0.05, 0.75, 15) * qd
    limits = [OutputLimit("tip_twist", math.radians(2.0)), OutputLimit("ail", math.radians(15.0)),
              OutputLimit("le", math.radians(10.0))]
    cont = SystemContinuity(rates={"ail": math.radians(3.0) / (0.1 * qd), "le": math.radians(3.0) / (0.1 * qd)},
                            between=True, q_margin=0.02)
    res = solve_system_lp(sys, q, limits, "max-output", output="roll", continuity=cont)
    used = res.between_check
    assert used is not None and used["samples"] >= 1
    status, total, _, _ = independent(sys, q, limits, "max-output", dataclasses.replace(cont, q_samples=used["q_samples"]
                                      or Q_SAMPLES), used["samples"], output="roll")
    assert res.status_values() == tuple(status)
    ok = np.array([s == "optimal" for s in status])
    from .test_system_continuity_guard import guarded

    total = guarded(sys, q, np.flatnonzero(ok), limits, dataclasses.replace(cont, q_samples=used["q_samples"] or
                    Q_SAMPLES), used["samples"], ["roll"], None, None)[3]  # the guarded sum
    assert float(np.sum(res.output("roll")[ok])) == pytest.approx(total, rel=REL)
    assert any("rate_limit" in a for a in res.active)
    assert res.pointwise_objective is not None and np.nansum(res.pointwise_objective) > np.nansum(res.objective)
