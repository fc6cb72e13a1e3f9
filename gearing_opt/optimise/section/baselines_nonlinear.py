"""Fixed-gearing baselines under a nonlinear lift model (``saturating`` or ``table``).

At a fixed actual gearing r the actual deflections are ``beta = b``, ``gamma = r b``; the pitch
equation of :func:`gearing_opt.model.equilibrium.residual` is then one scalar equation in alpha per
point, solved by Newton's method with a bisection fallback (vectorised over all points), and the commands follow from the two actuator rows (the residual evaluated with zero
commands). The outputs are no longer ``b`` times a unit response, so the largest TE magnitude the
limits allow is found by a scan of ``b`` (32 steps up to the geometric bound: the deflection limits
and the schedule cap) and bisection to 1e-10 rad on the first step that violates a limit or leaves a
lift table's grid; in both stick directions (TE down and reversed), the larger lift kept. This is the
definition of the linear baselines
(:mod:`gearing_opt.optimise.section.baselines`), which it reproduces for the linear model (tested).

The limits are held at the grid points only, without the ``q_margin`` samples and the between-point
rows of the linear baselines: the nonlinear schedule (:mod:`gearing_opt.optimise.section.nonlinear`) holds them
at its grid points only too (docs/nonlinear.md), and a baseline must meet the same limits as the schedule
it is compared with.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ...model.equilibrium import SectionModel, residual
from ...model.lift_factory import lift_model_for
from ...model.response import StaticResponse, response_from_state
from ...model.table_lift import TableLift
from .baseline_common import CAP_NAME, baseline_columns, choose_stick
from ..limits import check_limits
from ..ratios import full_stick_travel

if TYPE_CHECKING:
    from ...files.spec import Problem

__all__ = ["nonlinear_baseline", "states_at_gearing"]

_SCAN = 32
_OUTSIDE = "outside-lift-table"
_NO_EQUILIBRIUM = "no-equilibrium"


def _pitch(m: SectionModel, lam: np.ndarray, beta: np.ndarray, gamma: np.ndarray) -> np.ndarray:
    """alpha [rad] of the pitch equation at fixed actual deflections (arrays); NaN where no root is found.

    Newton's method with a central-difference slope (a few residual evaluations) from alpha = 0; the
    points where it does not converge to |residual| <= 1e-13 fall back to bisection on a bracket grown
    until the residual changes sign within |alpha| < 3.2 rad.
    """
    def f(a: np.ndarray, sel: np.ndarray | slice = slice(None)) -> np.ndarray:
        return np.asarray(residual(m, lam[sel], (a, beta[sel], gamma[sel]), (0.0, 0.0), np)[0], dtype=float)

    a = np.zeros(lam.shape)
    h = 1e-6
    for _ in range(8):
        fa = f(a)
        slope = (f(a + h) - f(a - h)) / (2 * h)
        step = np.where(np.abs(slope) > 1e-12, fa / np.where(slope == 0, 1.0, slope), 0.0)
        a = a - np.clip(step, -0.2, 0.2)
    done = np.abs(f(a)) <= 1e-13
    if np.all(done):
        return a
    idx = np.flatnonzero(~done)
    lo, hi = np.full(idx.shape, -0.05), np.full(idx.shape, 0.05)
    flo, fhi = f(lo, idx), f(hi, idx)
    for _ in range(7):  # 0.05 * 2^6 = 3.2 rad
        grow = flo * fhi > 0
        if not grow.any():
            break
        lo, hi = np.where(grow, 2 * lo, lo), np.where(grow, 2 * hi, hi)
        flo, fhi = f(lo, idx), f(hi, idx)
    found = flo * fhi <= 0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        fm = f(mid, idx)
        left = np.sign(fm) == np.sign(flo)
        lo, flo = np.where(left, mid, lo), np.where(left, fm, flo)
        hi = np.where(left, hi, mid)
    a[idx] = np.where(found, 0.5 * (lo + hi), np.nan)
    return a


def states_at_gearing(problem: "Problem", m: SectionModel, lam: np.ndarray, b: np.ndarray,
                      r: float) -> tuple[StaticResponse, list[list[str]]]:
    """The responses with actual beta = b, gamma = r b [rad] (arrays) and the limits each violates."""
    beta, gamma = b, r * b
    alpha = _pitch(m, lam, beta, gamma)
    a0 = np.where(np.isfinite(alpha), alpha, 0.0)
    _, bc, gc = residual(m, lam, (a0, beta, gamma), (0.0, 0.0), np)
    # rows 2-3 of the residual with zero commands are beta - kappa C_h = beta_cmd (and likewise for gamma)
    resp = response_from_state(m, lam, a0, beta, gamma, np.asarray(bc, float), np.asarray(gc, float))
    bad = check_limits(problem, resp)
    outside = np.zeros(lam.shape, dtype=bool)
    if isinstance(m.lift, TableLift):
        outside = ~np.asarray(m.lift.inside(a0, beta, gamma, tol=1e-12))
    for i in np.flatnonzero(outside):
        bad[i].append(_OUTSIDE)
    for i in np.flatnonzero(~np.isfinite(alpha)):
        bad[i] = [_NO_EQUILIBRIUM]
    return resp, bad


def _upper(problem: "Problem", r: float) -> tuple[float, str]:
    """A geometric bound on b [rad] and its name: the deflection limits and the schedule cap, else 90 deg."""
    lim, cap = problem.limits, problem.schedule.te_deflection
    cands = [(v, name) for v, name in ((lim.te_deflection, "te_deflection"), (cap, CAP_NAME)) if v is not None]
    if lim.le_deflection is not None and r != 0:
        cands.append((lim.le_deflection / abs(r), "le_deflection"))
    return min(cands) if cands else (math.pi / 2, "unbounded")


def _largest(problem: "Problem", m: SectionModel, lam: np.ndarray, r: float,
             sign: float) -> tuple[np.ndarray, list[list[str]]]:
    """The largest magnitude b [rad] with every limit met at ``beta = sign * b``, ``gamma = r beta``, and
    the limits that stop it: a scan of 32 steps up to the geometric bound, then bisection to 1e-10 rad."""
    n = lam.shape[0]
    hi, hi_name = _upper(problem, r)
    # scan: every lambda against every step at once
    steps = hi * np.arange(1, _SCAN + 1) / _SCAN
    lam_grid, b_grid = np.meshgrid(lam, steps, indexing="ij")
    _, bad = states_at_gearing(problem, m, lam_grid.ravel(), sign * b_grid.ravel(), r)
    bad_grid = np.array([bool(v) for v in bad]).reshape(n, _SCAN)
    first = np.where(bad_grid.any(axis=1), bad_grid.argmax(axis=1), _SCAN)
    good = np.where(first > 0, steps[np.maximum(first - 1, 0)], 0.0)
    bounded = first < _SCAN
    # bisection where a step failed: [last feasible, first infeasible]
    lo = good.copy()
    up = np.where(bounded, steps[np.minimum(first, _SCAN - 1)], good)
    names: list[list[str]] = [[hi_name] for _ in range(n)]
    for i in np.flatnonzero(bounded):
        names[i] = bad[i * _SCAN + int(first[i])]
    idx = np.flatnonzero(bounded)
    while idx.size and np.max(up[idx] - lo[idx]) > 1e-10:
        mid = 0.5 * (lo[idx] + up[idx])
        _, bad_mid = states_at_gearing(problem, m, lam[idx], sign * mid, r)
        for j, i in enumerate(idx):
            if bad_mid[j]:
                up[i], names[i] = mid[j], bad_mid[j]
            else:
                lo[i] = mid[j]
    return lo, names


def nonlinear_baseline(problem: "Problem", lam: np.ndarray, r: float) -> dict[str, Any]:
    """Baseline columns (as :func:`gearing_opt.optimise.section.baselines.baseline_frame` needs them) at fixed
    actual gearing ``r`` [-] for the problem's lift model, at each lambda of ``lam`` (1-D).

    Both stick directions are searched (the lift model need not be odd, e.g. a measured table) and the
    one with the larger lift is kept (ties: TE down); ``stick`` says which.
    """
    m = SectionModel.from_problem(problem, lift_model=lift_model_for(problem))
    lam = np.asarray(lam, dtype=float)
    found = {}
    for sign in (1.0, -1.0):
        b, names = _largest(problem, m, lam, r, sign)
        resp, _ = states_at_gearing(problem, m, lam, sign * b, r)
        found[sign] = (b, names, resp, np.where(b > 0, resp.lift, np.nan))
    stick = choose_stick(found[1.0][3], found[-1.0][3])
    pick = np.where(stick < 0, -1.0, 1.0)
    b = np.where(pick > 0, found[1.0][0], found[-1.0][0])
    up, down = found[1.0][2], found[-1.0][2]
    resp = StaticResponse(**{f.name: np.where(pick > 0, getattr(up, f.name), getattr(down, f.name))
                             for f in dataclasses.fields(StaticResponse)})
    out = baseline_columns(problem.derivatives, resp.beta, resp.gamma, resp.cl, resp.lift, np.where(b > 0, pick, np.nan),
                           full_stick_travel(problem), ok=b > 0)
    out["limiting_constraint"] = [";".join(found[float(pick[i])][1][i]) for i in range(lam.shape[0])]
    return out
