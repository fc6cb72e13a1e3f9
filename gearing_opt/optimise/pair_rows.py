"""Continuous schedules: the pieces every path shares (sample counts, pair rows, lazy rows, summary keys).

A schedule is piecewise linear in its variable: between neighbouring grid points ``i, j = i + 1`` the
commands are ``u(t) = (1 - t) u_i + t u_j``. A limit enforced at an interior sample ``t_k``, a rate row and
a q-margin row are then LP rows on ``(u_i, u_j)`` (:class:`PairRows`; built for any system by
:mod:`.continuity`), generated lazily (:class:`LazyCoupling`); between samples a limit can be exceeded
by a second-order amount, measured by the dense check (:func:`.continuity.system_dense_check`) and
bounded by :data:`VIOLATION_TOL`. Intervals exist only between consecutive grid points that are both
solved: an excluded or infeasible point breaks the schedule into segments.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np
from scipy import sparse

from .margin import flutter_basis, valid_range

if TYPE_CHECKING:
    from ..files.spec import Problem

__all__ = ["INTERIOR_SAMPLES", "SAMPLE_SPACING", "Q_SAMPLES", "CHECK_PER_INTERVAL", "CHECK_Q_SAMPLES",
           "VIOLATION_TOL", "PairRows", "pairs_of", "interior_samples", "join_rows",
           "continuity_summary", "rate_cost", "LazyCoupling", "empty_rows", "LAZY_NEAR",
           "LAZY_MAX_ROUNDS", "grow_active"]

#: interior samples per interval (at most; the issue's benchmark number)
INTERIOR_SAMPLES = 8
#: sampled rows closer than this in lambda are not needed: with samples every 0.006 the violation between
#: them stays below 1e-5 relative on the shipped problems (second order in the spacing, docs/schedule.md)
SAMPLE_SPACING = 0.006
#: q_margin samples, as fractions s of the margin: the limits hold at lambda (1 + s q_margin)
Q_SAMPLES = (-1.0, -0.75, -0.5, -0.25, 0.25, 0.5, 0.75, 1.0)
#: the dense check: points per interval (>= 20, issue 9) and across each point's q_margin range
CHECK_PER_INTERVAL = 24
CHECK_Q_SAMPLES = 41
#: the largest limit violation (relative to the limit) allowed on the dense check
VIOLATION_TOL = 1e-3


def pairs_of(gidx: np.ndarray) -> np.ndarray:
    """Local indices ``k`` of the intervals (k, k+1) whose points are neighbours on the full grid."""
    g = np.asarray(gidx)
    return np.flatnonzero(np.diff(g) == 1) if g.size > 1 else np.zeros(0, dtype=int)


def interior_samples(lam: np.ndarray, pairs: np.ndarray, cap: int = INTERIOR_SAMPLES) -> int:
    """Interior samples per interval: enough for a spacing <= :data:`SAMPLE_SPACING`, at most ``cap``."""
    if pairs.size == 0:
        return 0
    dl = float(np.max(lam[pairs + 1] - lam[pairs]))
    return int(min(cap, max(0, math.ceil(dl / SAMPLE_SPACING) - 1)))


@dataclass(frozen=True)
class PairRows:
    """Rows ``left[r] @ u[k[r]] + right[r] @ u[k[r] + 1] <= rhs[r]`` on the commands of neighbours.

    Attributes
    ----------
    left, right : ndarray (m, w)   w commands per point (2 on the te/le path; any number on a system)
    k : ndarray (m,) int       local index of the left point
    rhs : ndarray (m,)
    names : ndarray (m,) str   the limit (or ``rate_limit``) of each row
    is_rate : ndarray (m,) bool  rate rows (the others are limits at interior samples)
    """

    left: np.ndarray
    right: np.ndarray
    k: np.ndarray
    rhs: np.ndarray
    names: np.ndarray
    is_rate: np.ndarray

    @property
    def m(self) -> int:
        return int(self.k.shape[0])

    def matrix(self, n: int, nv: int, keep: np.ndarray | None = None) -> tuple[sparse.csr_matrix, np.ndarray]:
        """The rows (all, or those ``keep`` indexes) on the flattened variables (point-major, ``nv`` per point,
        ``u`` first)."""
        sel = np.arange(self.m) if keep is None else np.asarray(keep)
        k, lf, rt = self.k[sel], self.left[sel], self.right[sel]
        r = np.arange(sel.size)
        w = self.left.shape[1]  # commands per point (2 on the te/le path)
        rows = np.concatenate([r] * (2 * w))
        cols = np.concatenate([k * nv + j for j in range(w)] + [(k + 1) * nv + j for j in range(w)])
        vals = np.concatenate([lf[:, j] for j in range(w)] + [rt[:, j] for j in range(w)])
        nz = vals != 0.0
        mat = sparse.csr_matrix((vals[nz], (rows[nz], cols[nz])), shape=(sel.size, n * nv))
        return mat, self.rhs[sel]

    def slack(self, u: np.ndarray) -> np.ndarray:
        """``rhs - row @ (u_k, u_k+1)`` at commands ``u`` (n, w)."""
        return self.rhs - (np.einsum("mi,mi->m", self.left, u[self.k]) +
                           np.einsum("mi,mi->m", self.right, u[self.k + 1]))


def empty_rows(width: int = 2) -> PairRows:
    """No rows, on ``width`` commands per point."""
    z = np.zeros((0, width))
    return PairRows(z, z, np.zeros(0, dtype=int), np.zeros(0), np.zeros(0, dtype=str), np.zeros(0, dtype=bool))


def join_rows(parts: Sequence[PairRows]) -> PairRows | None:
    """All rows of ``parts`` in one :class:`PairRows`, or None when there are none."""
    parts = [p for p in parts if p.m]
    if not parts:
        return None
    return PairRows(*(np.concatenate([getattr(p, f) for p in parts])
                      for f in ("left", "right", "k", "rhs", "names", "is_rate")))


def continuity_summary(problem: "Problem", lam: np.ndarray, status: list[str], lam_f: float, f_src: str,
                       chk: dict[str, Any] | None, rate_cost: dict[str, Any] | None, reasons: list[str],
                       shortfall: tuple[float | None, float | None] = (None, None)) -> dict[str, Any]:
    """The summary keys of continuity and validity (shared by the convex and robust paths); ``chk``: the dense
    check (``max_violation``, ``lambda``, ``limit``, ``points``; :func:`.shorthand.between_check`) or None.

    ``shortfall = (s*, lambda)``: the continuity guard's smallest worst relative shortfall against each
    point's pointwise optimum [-] (0 without coupling rows, None where not guarded: min-effort, the
    nonlinear path) and the lambda where the schedule's relative shortfall is largest (None where s* is
    within 1e-9 of 0) (``continuity_shortfall``, ``continuity_shortfall_lambda``)."""
    sch = problem.schedule
    return {
        "lambda_flutter": lam_f,
        "flutter_source": f_src,
        "flutter": flutter_basis(problem),
        "flutter_margin": problem.limits.flutter_margin,
        "valid_range": valid_range(lam, status),
        "between_points": sch.between_points,
        "q_margin": problem.limits.q_margin,
        "deflection_rate_deg": None if sch.deflection_rate is None else float(np.degrees(sch.deflection_rate)),
        "between_points_max_violation": chk["max_violation"] if chk is not None else None,
        "between_points_check": None if chk is None else {k: chk[k] for k in ("lambda", "limit", "points")},
        "rate_cost": rate_cost,
        "continuity_shortfall": shortfall[0],
        "continuity_shortfall_lambda": shortfall[1],
        "solver_failures": reasons,
    }


class LazyCoupling:
    """Constraint generation on the coupling rows: the rate rows always, the between-point rows only where
    the current solution comes near them (slack < :data:`LAZY_NEAR`) or violates them.

    An LP solved with a subset of its rows whose optimum satisfies every omitted row is optimal for the
    whole LP, so the result equals the full LP's (the 8 samples per interval of a 200-point schedule give
    ~23,000 rows, of which a few hundred come near binding). :meth:`update` adds the rows the commands
    ``u`` violate and returns whether any was added; the caller re-solves until none is.
    """

    def __init__(self, rows: PairRows, n: int, near: np.ndarray | float | None = None) -> None:
        self.rows = rows
        self.n = n
        self.active = rows.is_rate.copy()
        self.rounds = 0
        #: per row (or one value): a row joins when its slack falls below this (relative); default LAZY_NEAR
        self.near = LAZY_NEAR if near is None else near

    def fn(self, nv: int) -> tuple[sparse.csr_matrix, np.ndarray] | None:
        """The active rows for ``nv`` variables per point (None when no row is active)."""
        if not self.active.any():
            return None
        return self.rows.matrix(self.n, nv, np.flatnonzero(self.active))

    def fixed_rows(self, sel: np.ndarray, u: np.ndarray, nv: int) -> tuple[sparse.csr_matrix, np.ndarray] | None:
        """The active rows touching the points ``sel``, on their variables only (``nv`` per point, the commands
        first), the other points' commands ``u`` (n, m) moved to the right-hand side; None when no active row
        touches ``sel`` (the tie-break stages, which re-solve some points with their neighbours fixed)."""
        rows = self.rows
        act = np.flatnonzero(self.active)
        pos = np.full(self.n, -1)
        pos[sel] = np.arange(sel.size)
        k, lf, rt, rhs = rows.k[act], rows.left[act], rows.right[act], rows.rhs[act]
        a, b = pos[k] >= 0, pos[k + 1] >= 0
        keep = a | b
        if not keep.any():
            return None
        k, lf, rt, rhs, a, b = k[keep], lf[keep], rt[keep], rhs[keep], a[keep], b[keep]
        uu = np.nan_to_num(u)
        rhs = rhs - np.where(a, 0.0, np.einsum("ri,ri->r", lf, uu[k])) \
            - np.where(b, 0.0, np.einsum("ri,ri->r", rt, uu[k + 1]))
        m = lf.shape[1]
        r = np.arange(k.size)
        ra, rb = np.repeat(r[a], m), np.repeat(r[b], m)
        ca = (pos[k[a]] * nv)[:, None] + np.arange(m)[None, :]
        cb = (pos[k[b] + 1] * nv)[:, None] + np.arange(m)[None, :]
        vals = np.concatenate([lf[a].ravel(), rt[b].ravel()])
        rows_i, cols = np.concatenate([ra, rb]), np.concatenate([ca.ravel(), cb.ravel()])
        nz = vals != 0.0
        mat = sparse.csr_matrix((vals[nz], (rows_i[nz], cols[nz])), shape=(k.size, sel.size * nv))
        return mat, rhs

    def update(self, u: np.ndarray) -> bool:
        if not np.all(np.isfinite(u)):
            return False
        self.rounds += 1
        size = np.maximum(1.0, np.abs(self.rows.rhs))
        return grow_active(self.active, self.rows.slack(u), 1e-9 * size, self.near * size, self.rounds)


def grow_active(active: np.ndarray, slack: np.ndarray, tol: np.ndarray | float, near: np.ndarray | float,
                rounds: int) -> bool:
    """Constraint generation's step: the rows outside ``active`` (changed in place) whose ``slack`` is below
    ``-tol`` join it with those below ``near`` (every row from round :data:`LAZY_MAX_ROUNDS`); whether any joined."""
    viol = ~active & (slack < -tol)
    if not viol.any():
        return False
    if rounds >= LAZY_MAX_ROUNDS:
        active[:] = True
    else:
        active |= viol | (~active & (slack < near))
    return True


#: rows whose slack falls below this (relative) join the active set with the violated ones (fewer rounds)
LAZY_NEAR = 0.05
#: after this many rounds every row is enforced (a guard; two or three rounds are typical)
LAZY_MAX_ROUNDS = 12


def _largest(lam: np.ndarray, gap: np.ndarray) -> tuple[float, float, float | None]:
    """(sum, largest, lambda at the largest) of the finite entries of ``gap``; (0, 0, None) when none."""
    ok = np.isfinite(gap)
    if not ok.any():
        return 0.0, 0.0, None
    k = int(np.nanargmax(np.where(ok, gap, -np.inf)))
    return float(np.sum(gap[ok])), float(gap[k]), float(lam[k])


def rate_cost(lam: np.ndarray, lift: np.ndarray, pointwise: np.ndarray,
              effort: tuple[np.ndarray, np.ndarray] | None = None) -> dict[str, Any]:
    """Lift given up to the rate rows against the pointwise optimum (same limits, no rate rows) [N]; with
    ``effort`` = (schedule |gamma|, pointwise |gamma|) [rad] (min-effort, whose lift is held at the target) also
    the LE deflection the rate adds, ``total_effort_added_deg`` / ``max_effort_added_deg`` / ``lambda_at_max_effort``."""
    total, most, at = _largest(lam, pointwise - lift)
    out: dict[str, Any] = {"total_lift_given_up_N": total, "max_lift_given_up_N": most, "lambda_at_max": at}
    if effort is not None:
        e_total, e_most, e_at = _largest(lam, np.degrees(effort[0] - effort[1]))
        out.update(total_effort_added_deg=e_total, max_effort_added_deg=e_most, lambda_at_max_effort=e_at)
    return out
