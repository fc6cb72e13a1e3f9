"""The te/le shorthand to and from the system optimiser: objectives, continuity settings, limit names, statuses.

Shared by the te/le convex path (:mod:`.convex`) and its robust objective (:mod:`.robust`), which desugar a
te/le problem to its two-surface system (:mod:`gearing_opt.system.shorthand`) and solve it with
:func:`~gearing_opt.optimise.pointwise.solve_system_lp`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from ...options import SYSTEM_LP_OBJECTIVE_OF as OBJECTIVE_MAP
from ...options import Status
from ...system.shorthand import SHORTHAND_OUTPUTS
from ..certify import CertificationError
from ..pair_rows import continuity_summary
from ..lp import Backend, LPSolverError
from ..continuity import SystemContinuity
from ..pointwise import SystemLPResult
from ..tie_break import degenerate_summary

if TYPE_CHECKING:
    from ...files.spec import Problem

T = TypeVar("T")

__all__ = ["OBJECTIVE_MAP", "with_other_backend", "section_continuity", "te_le_names", "limit_name", "summary_status", "between_check",
           "solver_status_word", "scatter", "te_le_summary"]

#: output of the two-surface system -> the te/le limit name (the inverse of SHORTHAND_OUTPUTS)
_LIMIT_OF = {v: k for k, v in SHORTHAND_OUTPUTS.items()}


def section_continuity(problem: "Problem", lam: np.ndarray, held: float | None, samples: int | None = None,
                       scenarios: Sequence[str] = ()) -> SystemContinuity:
    """The te/le continuity settings on the included lambdas ``lam`` as a SystemContinuity (:mod:`.convex`'s docstring);
    ``scenarios``: robust-max-lift's scenario names (every scenario's deflections rated, ``<scenario>:te``)."""
    sch = problem.schedule
    rate = sch.deflection_rate
    le = rate
    if held is not None and sch.rate_limit is not None and held > 0:
        r = sch.rate_limit * held
        le = r if le is None else min(le, r)
    te = None if held is not None else rate
    plain = {k: v for k, v in (("te", te), ("le", le)) if v is not None}
    rates = {f"{sc}:{k}": v for sc in scenarios for k, v in plain.items()} if scenarios else plain
    return SystemContinuity(rates=rates, x=lam, between=sch.between_points, samples=samples,
                            q_margin=problem.limits.q_margin, tie_break=sch.tie_break)


def te_le_names(names: Sequence[str]) -> list[str]:
    """Active-limit names of the system (outputs, ``<output>@between``, ``target``, ``rate_limit``) as the te/le
    names; binding limits first (in ``SHORTHAND_OUTPUTS`` order), then ``target_lift``, then the coupling rows' names."""
    out: list[str] = []
    for a in names:
        base, at, where = a.partition("@")
        name = "target_lift" if a == "target" else limit_name(base) + at + where
        if name not in out:
            out.append(name)
    first = sorted((a for a in out if a in SHORTHAND_OUTPUTS), key=list(SHORTHAND_OUTPUTS).index)
    return first + [a for a in out if a == "target_lift"] + [a for a in out if a not in first and a != "target_lift"]


def between_check(res: SystemLPResult | None, scenarios: bool = False) -> dict[str, Any] | None:
    """The system's dense check as the te/le summary reads it (``max_violation``; ``lambda``, the schedule
    variable; ``limit``, the te/le name, of a stacked system's output without its scenario prefix when
    ``scenarios``; ``points``)."""
    if res is None or res.between_check is None or res.between_max_violation is None:
        return None
    c = res.between_check
    x, limit = c.get("x"), str(c.get("limit") or "")
    return {"max_violation": float(res.between_max_violation), "lambda": None if x is None else float(x),  # type: ignore[arg-type]
            "limit": limit_name(limit.partition(":")[2] if scenarios else limit), "points": int(c["points"])}  # type: ignore[call-overload]


def solver_status_word(res: SystemLPResult | None) -> str:
    """The LP's last status in the package vocabulary (``optimal-not-tie-broken`` where the tie-break stopped)."""
    if res is None:
        return "not-solved"
    word = res.solver_status
    if word.endswith("(tie-break not converged)"):
        return "optimal-not-tie-broken"
    return "not-solved" if word == "not solved" else word


def summary_status(point_status: list[str], lp_status: str) -> str:
    """The summary's solver status in the package's vocabulary: the LP's status, or ``solver-failed`` /
    ``partly-solver-failed`` where points failed."""
    failed = sum(1 for s in point_status if s == Status.SOLVER_FAILED)
    if failed and failed == len(point_status):
        return "solver-failed"
    if failed:
        return "partly-solver-failed"
    return lp_status


def te_le_summary(problem: "Problem", lam: np.ndarray, idx: np.ndarray, res: SystemLPResult | None,
                  status: list[str], reasons: list[str], backend: Backend, flutter: tuple[float, str],
                  cost: dict[str, Any] | None, prices: dict[str, np.ndarray], scenarios: bool = False
                  ) -> tuple[dict[str, Any], str]:
    """(the summary keys of the solver, prices and continuity; the summary's solver status) of a te/le schedule
    solved at the points ``idx`` (shared by the convex and robust paths; ``scenarios``: a stacked system's)."""
    chk = between_check(res, scenarios)
    sf_i = None if res is None else res.continuity_shortfall_index
    shortfall = (None if res is None else res.continuity_shortfall, None if sf_i is None else float(lam[idx][sf_i]))
    extra = {"solver_detail": {"backend": backend, "iterations": 0 if res is None else res.iterations},
             "timing": {"solver_s": math.nan if res is None else res.solve_time}, "shadow_prices": prices,
             **continuity_summary(problem, lam, status, flutter[0], flutter[1], chk, cost, reasons, shortfall),
             **degenerate_summary(None if res is None else res.degenerate, lam[idx], problem.schedule.tie_break,
                                  None if res is None else res.tie_break, None if res is None else res.tie_break_rel)}
    lp_status = "solver-failed" if reasons else solver_status_word(res)
    return extra, summary_status([status[i] for i in idx], lp_status) if idx.size else "not-solved"


def limit_name(output: str) -> str:
    """The te/le ``[limits]`` name of an output of the two-surface system (``te`` -> ``te_deflection`` ...)."""
    return _LIMIT_OF.get(output, output)


def scatter(v: np.ndarray, idx: np.ndarray, n: int) -> np.ndarray:
    """``v`` at the points ``idx`` of an ``n``-point grid, NaN elsewhere."""
    out = np.full(n, np.nan)
    out[idx] = v
    return out


def solve_with_rate_cost(run: Callable[[SystemContinuity, Backend], T], cont: SystemContinuity, backend: Backend,
                         idx: np.ndarray, status: list[str], reasons: list[str]) -> tuple[T | None, T | None]:
    """(the schedule, the same schedule without its rate rows or None without rates: what the rates cost), each by
    ``run(continuity, backend)`` through :func:`with_other_backend`. Where either fails (the LP solver, or the
    certification) the points ``idx`` become ``solver-failed`` in ``status``, the reason goes to ``reasons`` and
    both are None."""
    try:
        res = with_other_backend(lambda b: run(cont, b), backend)
        free = dataclasses.replace(cont, rates={})
        return res, (with_other_backend(lambda b: run(free, b), backend) if cont.rates else None)
    except (LPSolverError, CertificationError) as exc:
        reasons.append(str(exc))
        for i in idx:
            status[i] = Status.SOLVER_FAILED
        return None, None


def with_other_backend(solve: Callable[[Backend], T], backend: Backend) -> T:
    """``solve(backend)``; where Clarabel's own API stops without an answer (:class:`LPSolverError`), the same LPs
    once more through cvxpy (its presolve and scaling differ; seen on a random q_margin case whose guarded stage
    found no schedule on its floors)."""
    try:
        return solve(backend)
    except LPSolverError:
        if backend != "clarabel":
            raise
        return solve("cvxpy")
