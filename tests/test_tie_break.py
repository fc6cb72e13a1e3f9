"""The tie-break among equal optima (issue 20 item 6): ``[schedule] tie_break = "smallest" | "smoothest"``.

What these tests guard against:

- a "smoothest" schedule that gives up objective or leaves a limit: every point's objective against the default
  schedule's (to the 1e-7 of the floor ladder) and every limit recomputed by ``system.response``, on random
  3-surface sections (every linear objective, pointwise and with between-point rows) and on a constructed section
  whose limits make an optimal edge at every point;
- a smoothing LP that is not the least total variation: never above the default schedule's, and equal to an
  independent dense HiGHS LP written here (rows from ``system.response`` at unit commands, not the output maps);
- a degeneracy report that says nothing: the constructed edge is degenerate at every point, the same section
  without the edge-making limit nowhere;
- a uniqueness certificate that skips a point the range LPs call degenerate: on random sections (every linear
  objective, pointwise and with between-point rows, the commands as solved and perturbed) and the constructed edge,
  every certified point is one the full range test (run on every point) calls not degenerate, and the screened
  answer equals the full one;
- a default that changed: shipped files load as ``"smallest"``, and their default solve never calls the smoothing
  LP and returns bit-identical commands with the degeneracy test removed.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linprog

import gearing_opt as go
import gearing_opt.optimise.pointwise as slp
import gearing_opt.optimise.tie_break as tie_break
from gearing_opt.optimise.tie_break import certified_unique, degenerate_points
from gearing_opt.optimise.continuity import SystemContinuity
from gearing_opt.optimise.pointwise import solve_system_lp
from gearing_opt.options import SOLVED_STATUSES, TIE_BREAKS
from gearing_opt.report.validity import degenerate_sentence
from gearing_opt.system import LinearAeroelasticSystem, OutputLimit

from .test_system_lp import random_case, random_limits, unit_responses

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"
KEEP = 1e-7  # the loosest floor of the ladder (relative)


def edge_section(alpha: float = 1e-3) -> LinearAeroelasticSystem:
    """Two surfaces with the same lift (lift = q (u1 + u2)) under a limit on their sum (|u1 + u2| <= 0.15, the
    ``sum`` output): the optimum is the edge u1 + u2 = 0.15 at every q. Surface 2's actual deflection is
    (0.5 + alpha q) u2, so the smallest |delta_1| + |delta_2| on the edge moves from u2 to u1 where 0.5 + alpha q
    crosses 1 (a jump); one dummy state, no aeroelastic coupling (no divergence)."""
    z = np.zeros((4, 1))
    D0 = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.5]])
    D1 = np.array([[1.0, 1.0], [0.0, 0.0], [0.0, 0.0], [0.0, alpha]])
    return LinearAeroelasticSystem(K=np.eye(1), A=np.zeros((1, 1)), B0=np.zeros((1, 2)), B1=np.zeros((1, 2)),
                                   C0=z, C1=z, D0=D0, D1=D1, states=("x",), inputs=("s1", "s2"),
                                   outputs=("lift", "sum", "s1", "s2"), output_units=("N", "rad", "rad", "rad"))


EDGE_LIMITS = [OutputLimit("sum", 0.15), OutputLimit("s1", 0.1), OutputLimit("s2", 0.1)]


def tilted_section(tilt: float) -> LinearAeroelasticSystem:
    """:func:`edge_section` (alpha 0) with the limited sum tilted: ``sum = u1 + (1 + tilt) u2``. The optimum is the
    vertex u1 = 0.1 (tilt > 0), where the lift gains only ~tilt per unit along the sum row: small tilts make the
    1e-9 face a long thin edge (degenerate from tilt 1e-3 down), large ones a point (unique at 1e-1)."""
    z = np.zeros((4, 1))
    D0 = np.array([[0.0, 0.0], [1.0, 1.0 + tilt], [1.0, 0.0], [0.0, 0.5]])
    D1 = np.array([[1.0, 1.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    return LinearAeroelasticSystem(K=np.eye(1), A=np.zeros((1, 1)), B0=np.zeros((1, 2)), B1=np.zeros((1, 2)),
                                   C0=z, C1=z, D0=D0, D1=D1, states=("x",), inputs=("s1", "s2"),
                                   outputs=("lift", "sum", "s1", "s2"), output_units=("N", "rad", "rad", "rad"))


def deflections(sys: LinearAeroelasticSystem, q: np.ndarray, u: np.ndarray) -> np.ndarray:
    """(n, ns) every surface's actual deflection by the system's own solve."""
    y = sys.response(q, u)
    return y[:, [sys.find_output(s) for s in sys.inputs if s in sys.outputs]]


def tv(sys: LinearAeroelasticSystem, q: np.ndarray, u: np.ndarray) -> float:
    return float(np.sum(np.abs(np.diff(deflections(sys, q, u), axis=0))))


def independent_tv(sys: LinearAeroelasticSystem, q: np.ndarray, limits: list[OutputLimit], floor: np.ndarray,
                   reference: str | None = None, held: float | None = None) -> float:
    """The least total variation by one dense HiGHS LP: variables (u per point, v per surface and interval), rows
    the limits and held rows from the unit responses, lift >= ``floor`` per point, |d(k+1) - d(k)| <= v."""
    n, m = q.size, len(sys.inputs)
    Y = unit_responses(sys, q)  # (n, p, m)
    surf = [sys.find_output(s) for s in sys.inputs if s in sys.outputs]
    ns, nvar = len(surf), n * m + len(surf) * (n - 1)
    A, b, Aeq, beq = [], [], [], []
    for i in range(n):
        for lim in limits:
            for sign in (1.0, -1.0):
                row = np.zeros(nvar)
                row[i * m:(i + 1) * m] = sign * Y[i, sys.find_output(lim.output)]
                A.append(row), b.append(lim.bound)
        row = np.zeros(nvar)
        row[i * m:(i + 1) * m] = -Y[i, sys.find_output("lift")]
        A.append(row), b.append(-floor[i])
        if reference is not None:
            row = np.zeros(nvar)
            row[i * m:(i + 1) * m] = Y[i, sys.find_output(reference)]
            Aeq.append(row), beq.append(held)
    for s, k in enumerate(surf):
        for i in range(n - 1):
            for sign in (1.0, -1.0):
                row = np.zeros(nvar)
                row[(i + 1) * m:(i + 2) * m], row[i * m:(i + 1) * m] = sign * Y[i + 1, k], -sign * Y[i, k]
                row[n * m + s * (n - 1) + i] = -1.0
                A.append(row), b.append(0.0)
    c = np.r_[np.zeros(n * m), np.ones(ns * (n - 1))]
    res = linprog(c, A_ub=np.array(A), b_ub=np.array(b), A_eq=np.array(Aeq) if Aeq else None,
                  b_eq=np.array(beq) if beq else None, bounds=[(None, None)] * nvar, method="highs")
    assert res.status == 0, res.message
    return float(res.fun)


def check_limits(sys: LinearAeroelasticSystem, q: np.ndarray, u: np.ndarray, limits: list[OutputLimit]) -> None:
    y = sys.response(q, u)
    for lim in limits:
        assert np.all(np.abs(y[:, sys.find_output(lim.output)]) <= lim.bound * (1.0 + 1e-7)), lim.output


def both(sys: LinearAeroelasticSystem, q: np.ndarray, limits: list[OutputLimit], objective: str = "max-output",
         between: bool = False, **kw: object) -> tuple[slp.SystemLPResult, slp.SystemLPResult]:
    return tuple(solve_system_lp(sys, q, limits, objective, continuity=SystemContinuity(between=between, tie_break=t),
                                 **kw) for t in TIE_BREAKS)  # type: ignore[return-value, arg-type]


def test_constructed_edge_smoothest_keeps_lift_and_limits_and_is_the_least_variation() -> None:
    sys = edge_section()
    q = np.linspace(100.0, 900.0, 17)  # 0.5 + 1e-3 q crosses 1 at q = 500
    small, smooth = both(sys, q, EDGE_LIMITS)
    assert all(s.value == "optimal" for s in small.status + smooth.status)
    np.testing.assert_allclose(small.objective, 0.15 * q, rtol=1e-7)  # the edge: lift = q (u1 + u2) = 0.15 q
    assert np.all(smooth.objective >= small.objective * (1.0 - KEEP))
    check_limits(sys, q, smooth.commands, EDGE_LIMITS)
    t_small, t_smooth = tv(sys, q, small.commands), tv(sys, q, smooth.commands)
    assert t_smooth <= t_small + 1e-12
    assert t_smooth < 0.9 * t_small  # the default jumps along the edge where the cheaper surface changes
    assert t_smooth == pytest.approx(independent_tv(sys, q, EDGE_LIMITS, 0.15 * q * (1.0 - 1e-9)), rel=1e-6)
    # every point sits on an edge, for both tie-breaks; without the sum limit the optimum is a vertex everywhere
    assert small.degenerate is not None and smooth.degenerate is not None
    assert small.degenerate.all() and smooth.degenerate.all()
    vertex = solve_system_lp(sys, q, EDGE_LIMITS[1:], "max-output", continuity=SystemContinuity(between=False))
    assert vertex.degenerate is not None and not vertex.degenerate.any()


def test_constructed_edge_with_between_point_rows() -> None:
    sys = edge_section()
    q = np.linspace(100.0, 900.0, 9)
    small, smooth = both(sys, q, EDGE_LIMITS, between=True)
    assert np.all(smooth.objective >= small.objective * (1.0 - KEEP))
    check_limits(sys, q, smooth.commands, EDGE_LIMITS)
    assert smooth.between_max_violation is not None and smooth.between_max_violation <= 1e-3
    assert tv(sys, q, smooth.commands) <= tv(sys, q, small.commands) + 1e-12
    assert smooth.degenerate is not None and smooth.degenerate.all()


@pytest.mark.parametrize("objective", ["max-output", "max-output-held", "min-effort"])
def test_random_sections_keep_every_objective_and_limit(objective: str) -> None:
    rng = np.random.default_rng(20 + len(objective))
    checked = 0
    for case in range(6):
        sys, q = random_case(rng, 3, points=9)
        limits = random_limits(rng, sys, p_keep=float(rng.uniform(0.3, 0.8)))
        held = math.radians(float(rng.uniform(2.0, 8.0))) if objective != "max-output" else None
        kw: dict[str, object] = {} if held is None else {"reference": "s0", "held": held}
        if objective == "min-effort":
            kw["target"] = 0.5 * q * 1e-2
        small, smooth = both(sys, q, limits, objective, between=bool(case % 2), **kw)
        ok = np.array([s in SOLVED_STATUSES for s in small.status])
        assert [s.value for s in small.status] == [s.value for s in smooth.status]
        if not ok.any():
            continue
        u0, u1, qq = small.commands[ok], smooth.commands[ok], q[ok]
        check_limits(sys, qq, u1, limits)
        if held is not None:
            np.testing.assert_allclose(sys.response(qq, u1)[:, sys.find_output("s0")], held, rtol=1e-7)
        lift0, lift1 = small.output("lift")[ok], smooth.output("lift")[ok]
        if objective == "min-effort":  # the effort is kept and the output still reaches min(lift, target)
            assert np.all(smooth.objective[ok] <= small.objective[ok] + KEEP * np.maximum(small.objective[ok], 1e-6))
            assert np.all(lift1 >= np.minimum(lift0, kw["target"][ok]) - KEEP * np.abs(lift0) - 1e-12)  # type: ignore[index]
        else:
            assert np.all(lift1 >= lift0 - KEEP * np.maximum(np.abs(lift0), 1e-6))
        pairs = np.flatnonzero(np.diff(np.flatnonzero(ok)) == 1)
        d0, d1 = deflections(sys, qq, u0), deflections(sys, qq, u1)
        tv0 = float(np.sum(np.abs(d0[pairs + 1] - d0[pairs])))
        tv1 = float(np.sum(np.abs(d1[pairs + 1] - d1[pairs])))
        assert tv1 <= tv0 * (1.0 + 1e-7) + 1e-9
        if objective == "max-output" and case % 2 == 0 and ok.all():  # pointwise: the same LP written here
            ref = independent_tv(sys, q, limits, lift0 - 1e-9 * np.abs(lift0))
            assert tv1 == pytest.approx(ref, rel=1e-5, abs=1e-9)
        checked += 1
    assert checked >= 3


def test_the_key_on_every_kind_and_its_sentence(tmp_path: Path) -> None:
    for name in ("paper-ec-0.toml", "three-surfaces.toml", "wing-goland.toml"):
        p = go.load(PROBLEMS / name)
        sch = getattr(p, "schedule", None)
        assert (sch.tie_break if sch is not None else p.tie_break) == "smallest"  # type: ignore[union-attr]
    text = (PROBLEMS / "three-surfaces.toml").read_text()
    f = tmp_path / "smooth.toml"
    f.write_text(text.replace("[schedule]", '[schedule]\ntie_break = "smoothest"', 1))
    assert go.load(f).tie_break == "smoothest"  # type: ignore[union-attr]
    f.write_text(text.replace("[schedule]", '[schedule]\ntie_break = "smoothish"', 1))
    with pytest.raises(go.ProblemError, match="tie_break"):
        go.load(f)
    nl = (PROBLEMS / "nonlinear-saturating.toml").read_text()  # no tie-break among equal optima there: refused
    f.write_text(nl.replace("[schedule]", '[schedule]\ntie_break = "smoothest"', 1))
    with pytest.raises(go.ProblemError, match="tie_break"):
        go.load(f)
    s = degenerate_sentence({"tie_break": "smoothest", "degenerate_points": [0.5, 0.6]}, "lambda")
    assert "lambda = 0.5, 0.6" in s and "smoothest" in s
    assert "unique" in degenerate_sentence({"tie_break": "smallest", "degenerate_points": []}, "q")
    assert degenerate_sentence({}, "q") == ""


@pytest.mark.parametrize("name", ["three-surfaces.toml", "wing-tapered-swept-5-surfaces.toml"])
def test_default_never_smooths_and_its_commands_do_not_depend_on_the_report(name: str,
                                                                            monkeypatch: pytest.MonkeyPatch) -> None:
    p = go.load(PROBLEMS / name)
    first = go.solve(p)

    def refuse(*a: object, **k: object) -> None:
        raise AssertionError("the default tie-break called the smoothing LP")

    monkeypatch.setattr(slp, "smoothest", refuse)
    monkeypatch.setattr(slp, "degenerate_points", lambda d, *a: (np.zeros(d.G.shape[0], dtype=bool), 0))
    again = go.solve(p)
    a, b = first.schedule, again.schedule
    cols = [c for c in a.columns if a[c].dtype.kind == "f"]
    np.testing.assert_array_equal(a[cols].to_numpy(), b[cols].to_numpy())


@pytest.mark.slow
def test_the_certificate_never_skips_a_degenerate_point(monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[tuple[object, np.ndarray, np.ndarray]] = []

    def spy(d: object, tr: np.ndarray, u: np.ndarray, more: tuple[np.ndarray, ...] = ()) -> tuple[np.ndarray, int]:
        calls.append((d, tr, np.array(u, copy=True), more))
        return degenerate_points(d, tr, u, more)  # type: ignore[arg-type]

    monkeypatch.setattr(slp, "degenerate_points", spy)
    rng = np.random.default_rng(2026)
    for objective in ("max-output", "max-output-held", "min-effort"):
        for case in range(5):
            sys, q = random_case(rng, 3, points=9)
            limits = random_limits(rng, sys, p_keep=float(rng.uniform(0.3, 0.8)))
            kw: dict[str, object] = {}
            if objective != "max-output":
                kw = {"reference": "s0", "held": math.radians(float(rng.uniform(2.0, 8.0)))}
            if objective == "min-effort":
                kw["target"] = 0.5 * q * 1e-2
            cont = SystemContinuity(between=bool(case % 2))
            if case == 4:  # the joint path: rate rows and a q margin (points off their own optimum)
                cont = SystemContinuity(between=False, rates={s: 1e-4 for s in sys.inputs if s in sys.outputs},
                                        q_margin=0.05)
            solve_system_lp(sys, q, limits, objective, continuity=cont, **kw)
    q = np.linspace(100.0, 900.0, 9)
    for lims in (EDGE_LIMITS, EDGE_LIMITS[1:]):  # every point on an edge; every point a vertex
        solve_system_lp(edge_section(), q, lims, "max-output", continuity=SystemContinuity(between=False))
    for tilt in (1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6):  # near the threshold: thin faces on either side of it
        solve_system_lp(tilted_section(tilt), q, EDGE_LIMITS, "max-output", continuity=SystemContinuity(between=False))
    certified = degenerate = 0
    for rel in (1e-6, 1e-7, 1e-8):  # the threshold swept across the points' ranges: a loose bound is caught
        monkeypatch.setattr(tie_break, "DEGENERATE_REL", rel)
        for d, tr, u, more in calls:
            full = degenerate_points(d, tr)[0]  # the range LPs at every point
            noisy = u * (1.0 + 1e-3 * rng.standard_normal(u.shape))  # the proof does not rest on u
            for commands in (u, noisy) if rel == 1e-6 else (u,):
                cert = certified_unique(d, commands, tr, more)  # type: ignore[arg-type]
                assert not np.any(cert & full), rel
                np.testing.assert_array_equal(degenerate_points(d, tr, commands, more)[0], full)  # type: ignore[arg-type]
            certified += int(certified_unique(d, u, tr, more).sum())  # type: ignore[arg-type]
            degenerate += int(full.sum())
    assert degenerate >= 90 and certified >= 100  # both kinds of point occur: the test can fail


def test_the_validity_sentence_says_what_was_applied_and_to_what_tolerance() -> None:
    """Review finding: a smoothest request HiGHS could not solve was reported as applied, and the objective
    tolerance actually kept (1e-8 on the shipped swept wing) was not said."""
    from gearing_opt.optimise.tie_break import degenerate_summary
    from gearing_opt.report.validity import degenerate_sentence

    deg = np.array([False, True, True])
    x = np.array([1.0, 2.0, 3.0])
    done = degenerate_sentence(degenerate_summary(deg, x, "smoothest", "smoothest", 1e-8), "q")
    assert "q = 2, 3" in done and "least total variation" in done and "kept to 1e-08 relative" in done
    failed = degenerate_sentence(degenerate_summary(deg, x, "smoothest", "smallest", None), "q")
    assert "smallest deflections" in failed and "HiGHS found no smoothest schedule" in failed
    assert degenerate_summary(deg, x, "smoothest", "smallest", 1e-8)["tie_break_objective_rel"] is None
    plain = degenerate_summary(deg, x, "smallest")
    assert plain["tie_break_applied"] == "smallest" and "HiGHS" not in degenerate_sentence(plain, "q")


@pytest.mark.parametrize("tilt", [1e-3, 1e-4, 1e-5, 1e-6])
def test_thin_edges_are_degenerate_at_every_point(tilt: float) -> None:
    """Review finding: the range LPs' warm-started HiGHS re-solve stopped short (model status unknown, primal
    infeasibility 1.5e-7) at tilt 1e-6 and the report called all 9 points unique; a thin edge is degenerate by
    construction (:func:`tilted_section`) at every point."""
    q = np.linspace(100.0, 900.0, 9)
    res = solve_system_lp(tilted_section(tilt), q, EDGE_LIMITS, "max-output",
                          continuity=SystemContinuity(between=False))
    assert np.all(res.degenerate), (tilt, res.degenerate)


def test_kept_highs_model_equals_linprog_objective_after_objective() -> None:
    """:class:`~gearing_opt.optimise.highs.KeptLP` (one model, each objective from the last basis, rows added
    between) against ``scipy.optimize.linprog(method="highs")`` solving each LP from scratch: the same optimum."""
    from scipy import sparse

    from gearing_opt.optimise.highs import KeptLP

    rng = np.random.default_rng(7)
    for case in range(6):
        nv, k = int(rng.integers(3, 12)), int(rng.integers(20, 80))
        A = rng.normal(size=(k, nv))
        b = rng.uniform(0.5, 1.5, k)  # x = 0 strictly inside: feasible
        Aeq = rng.normal(size=(case % 3, nv))
        beq = Aeq @ rng.uniform(-1e-3, 1e-3, nv)
        A = np.vstack([A, np.eye(nv), -np.eye(nv)])  # bounded
        b = np.r_[b, np.full(2 * nv, 10.0)]
        lp = KeptLP(sparse.csr_matrix(A), b, sparse.csr_matrix(Aeq), beq, 1e-10)
        rows, rhs = A, b
        for step in range(5):
            if step == 3:  # rows added to the kept model
                extra = rng.normal(size=(4, nv))
                lp.add_rows(sparse.csr_matrix(extra), np.full(4, 0.3))
                rows, rhs = np.vstack([rows, extra]), np.r_[rhs, np.full(4, 0.3)]
            c = rng.normal(size=nv)
            x, _ = lp.minimise(c)
            ref = linprog(c, A_ub=rows, b_ub=rhs, A_eq=Aeq if Aeq.shape[0] else None,
                          b_eq=beq if Aeq.shape[0] else None, bounds=(None, None), method="highs")
            assert ref.status == 0 and x is not None
            assert c @ x == pytest.approx(ref.fun, rel=1e-9, abs=1e-12)
            assert np.all(rows @ x <= rhs + 1e-9) and np.allclose(Aeq @ x, beq, atol=1e-9)
