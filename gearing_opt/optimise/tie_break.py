"""Among equal optima: where a schedule's optimum is degenerate, and the smoothest schedule (issue 20 item 6).

Every point's LP may have an optimal edge or face (several command sets give the same objective). The default
tie-break (``"smallest"``, :mod:`.pointwise` / :mod:`.joint`) picks each point's smallest sum of
``|delta_s|`` on it, independently of its neighbours, so the schedule can jump along the face between points.

``"smoothest"``: after the schedule is solved (pointwise or joint), one more LP over all solved points jointly
minimises the total variation ``sum_s sum_k |delta_s(k+1) - delta_s(k)|`` of every surface's actual deflection
[rad] (the output maps, as the rate rows; between grid neighbours that are both solved) subject to every row of
every point (its limit rows, q-margin rows and held rows), the pair rows (rate and between-point rows) when the
problem has them, and each point's objective kept: maximising objectives at least the returned value minus
:data:`~.formulate.FLOOR_LADDER` relative (retried with the looser ones), min-effort's output at least
min(its output, target) and its effort at most its value plus the same tolerance. HiGHS
(highspy, :class:`.highs.KeptLP`) solves it; a status other than optimal keeps the default answer.
The caller certifies the result as every other answer.

Degenerate points (:func:`degenerate_points`, every tie-break): a point whose own optimal face (its own rows, no
pair rows; the objective kept to 1e-9 relative of the point's own optimum) lets some surface's actual deflection
range over more than :data:`DEGENERATE_REL` of its travel (the bound of its deflection limit, else its largest
|delta| over the schedule, at least 1e-3 rad): 2 LPs per surface over all points at once, at the points the
uniqueness certificate (:func:`certified_unique`) leaves, on one HiGHS model (:class:`.highs.KeptLP`: each
objective re-solved from the last optimal basis); highspy is imported only when some point is left.

The certificate (a proof, so it never skips a point the LPs would call degenerate): on variables ``x = (u, t)``
the point's stage-1 LP is ``max t`` subject to ``G u <= 1``, ``t <= Y_r u / S``, (min-effort) ``t <= cap / S`` and
``E u = f``; its optimal face contains the point's own optimal face (min-effort's second stage only shrinks it;
its effort variables do not constrain ``u``). The ``m + 1 - e`` inequality rows nearest binding at the commands
given (only a guess: the proof does not rest on the commands) with the ``e`` held rows must be independent and
carry multipliers ``lambda`` with ``A_S^T lambda = e_t``, every inequality's ``lambda_i > 0``; their vertex ``v``
must satisfy every row (to 1e-12). Then ``v``
is the optimum and, on the face kept to ``eps`` (the floor's tolerance and HiGHS' with the rows relaxed by
``tau`` = :data:`CERT_TAU`), the shifted slacks ``w_i = (A_S (x - v))_i - tau`` satisfy ``w <= 0`` and
``sum_i lambda_i (-w_i) <= B``, ``B = eps + 2 tau sum |lambda|``: a simplex with vertices 0 and ``-B / lambda_i
e_i`` (the held rows within ``tau``), so surface ``s``'s deflection ranges over at most the spread of
``M_si (-B / lambda_i)`` and 0, ``M = m_s A_S^-1``, plus ``2 tau sum_i |M_si|``; a point is certified where that
is at most :data:`CERT_SAFETY` times the degenerate threshold for every surface. min-effort, where the commands
reach the target (stage 1's optimum is then ``cap / S``, its face too wide): the same proof on its second stage,
``max -sum e`` on ``x = (u, t, e)`` with the epigraph rows and the kept row ``-t <= -floor(cap / S)``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy import sparse

from .pair_rows import PairRows
from .formulate import FLOOR_LADDER, floor_values
from .joint import JointData, epigraph_rows, pad_columns, take_points
from .highs import KeptLP
from .lp import block_diag

__all__ = ["degenerate_summary", "DEGENERATE_REL", "HIGHS_TOL", "SmoothOutcome", "degenerate_points", "smoothest", "total_variation",
           "deflection_maps", "travel",
           "certified_unique", "CERT_TAU", "CERT_SAFETY", "CERT_CHOICES"]

#: a surface's deflection range over a point's optimal face above this fraction of its travel: degenerate
DEGENERATE_REL = 1e-6
#: HiGHS primal and dual feasibility tolerance (the rows are normalised to 1; certification is to 1e-7)
HIGHS_TOL = 1e-10
#: the certificate: the rows' and the objective's error it allows the range LPs' answers (a tenth of HiGHS' 1e-10
#: tolerance: a simplex vertex holds its rows to rounding; the 1e-9 floor alone is ~1e-10 at these scales, so
#: the full tolerance would certify nothing near the threshold)
CERT_TAU = 1e-11
#: the certificate: a point is skipped where its bound is at most this fraction of the degenerate threshold
CERT_SAFETY = 0.5
#: the certificate: at a point the nearest rows do not prove, every choice among the rows nearest binding, at most
#: this many choices (a choice costs about 10 us a point; the range LPs it would spare, on one kept HiGHS model,
#: about 1 ms a point: 512 choices proved none of the 31 degenerate points of the benchmark wings in 110 ms)
CERT_CHOICES = 8


def deflection_maps(d: JointData) -> np.ndarray:
    """(n, ns, m) every surface's actual-deflection map; the commands themselves where the system has no output
    named after an input (a stacked robust system's)."""
    if d.surf.shape[1]:
        return d.surf
    n, _, m = d.G.shape
    return np.broadcast_to(np.eye(m)[None], (n, m, m))


def travel(maps: np.ndarray, u: np.ndarray, bounds: np.ndarray | None) -> np.ndarray:
    """(ns,) each surface's travel [rad]: ``bounds`` (its deflection limit; NaN where none), else its largest
    |delta| at the commands ``u`` (n, m), at least 1e-3 rad."""
    big = np.max(np.abs(np.einsum("nsm,nm->ns", maps, u)), axis=0, initial=0.0)
    t = np.maximum(big, 1e-3)
    if bounds is not None:
        t = np.where(np.isfinite(bounds), bounds, t)
    return t


def total_variation(maps: np.ndarray, u: np.ndarray, pairs: np.ndarray) -> float:
    """sum over surfaces and intervals ``pairs`` (k, k+1) of |delta_s(k+1) - delta_s(k)| [rad]."""
    dl = np.einsum("nsm,nm->ns", maps, u)
    return float(np.sum(np.abs(dl[pairs + 1] - dl[pairs]))) if pairs.size else 0.0


def degenerate_summary(degenerate: np.ndarray | None, x: np.ndarray, tie_break: str, applied: str | None = None,
                       rel: float | None = None) -> dict[str, object]:
    """The summary keys ``tie_break`` (asked), ``tie_break_applied`` (what the commands come from: "smallest" where
    "smoothest" found no schedule), ``tie_break_objective_rel`` (with "smoothest": the relative tolerance every
    point's objective was kept to; else None) and ``degenerate_points``: the schedule variable ``x`` (one per
    point of ``degenerate``, (n,) bool) where the optimum is not unique; None where not computed (min-load)."""
    pts = None if degenerate is None else [float(v) for v in np.asarray(x, float)[np.asarray(degenerate, bool)]]
    applied = tie_break if applied is None else applied
    return {"tie_break": tie_break, "tie_break_applied": applied,
            "tie_break_objective_rel": rel if applied == "smoothest" else None, "degenerate_points": pts}


@dataclass(frozen=True, eq=False)
class _Point:
    """The per-point LP on variables (u (m), t, e (ne)): rows ``A x <= b`` and ``Aeq x = beq`` (sparse, block
    diagonal), ``nv`` variables per point."""

    A: sparse.csr_matrix
    b: np.ndarray
    Aeq: sparse.csr_matrix
    beq: np.ndarray
    nv: int
    m: int
    ne: int


def _point_lp(d: JointData) -> _Point:
    """Rows per point: ``G u <= 1``; ``t - Y_r u / S <= 0``; min-effort: ``t <= cap / S`` and
    ``+-effort_s u - e_s <= 0``; ``E u = f``."""
    n, k, m = d.G.shape
    effort = d.cap is not None
    ne = d.effort.shape[1] if effort else 0
    nv = m + 1 + ne
    S = d.scale[:, None, None]
    r = d.Y.shape[1]
    ty = np.zeros((n, r, nv))
    ty[:, :, :m], ty[:, :, m] = -d.Y / S, 1.0
    parts, rhs = [pad_columns(d.G, nv), ty], [np.ones((n, k)), np.zeros((n, r))]
    if effort and d.cap is not None:
        cap = np.zeros((n, 1, nv))
        cap[:, 0, m] = 1.0
        parts += [cap, epigraph_rows(d.effort, nv, m + 1)]
        rhs += [(d.cap / d.scale)[:, None], np.zeros((n, 2 * ne))]
    return _Point(A=block_diag(np.concatenate(parts, axis=1)).tocsr(), b=np.concatenate(rhs, axis=1).ravel(),
                  Aeq=block_diag(pad_columns(d.E, nv)).tocsr(), beq=d.f.ravel(), nv=nv, m=m, ne=ne)


def _column(n: int, nv: int, col: int, values: np.ndarray | float = 1.0) -> sparse.csr_matrix:
    """One row per point with ``values`` on the point's variable ``col``."""
    v = np.broadcast_to(np.asarray(values, dtype=float), (n,))
    return sparse.csr_matrix((v, (np.arange(n), np.arange(n) * nv + col)), shape=(n, n * nv))


def _effort_sum(n: int, p: _Point) -> sparse.csr_matrix:
    """One row per point: the sum of its effort variables ``e``."""
    cols = (np.arange(n)[:, None] * p.nv + p.m + 1 + np.arange(p.ne)[None, :]).ravel()
    return sparse.csr_matrix((np.ones(cols.size), (np.repeat(np.arange(n), p.ne), cols)), shape=(n, n * p.nv))


def _linprog(c: np.ndarray, A: sparse.spmatrix, b: np.ndarray, Aeq: sparse.spmatrix, beq: np.ndarray
             ) -> tuple[np.ndarray | None, int]:
    """HiGHS on free variables, one objective; (x, iterations), x None unless the status is optimal."""
    return KeptLP(A, b, Aeq, beq, HIGHS_TOL).minimise(c)


def _widen(a: sparse.spmatrix, width: int) -> sparse.spmatrix:
    """``a`` with zero columns appended up to ``width``."""
    return a if a.shape[1] == width else sparse.hstack([a, sparse.csr_matrix((a.shape[0], width - a.shape[1]))])


def _with(p: _Point, rows: list[tuple[sparse.spmatrix, np.ndarray]]) -> tuple[sparse.spmatrix, np.ndarray]:
    """The point rows plus ``rows`` (matrices on the same leading columns, widened to the widest)."""
    mats = [p.A] + [a for a, _ in rows]
    width = max(a.shape[1] for a in mats)
    return sparse.vstack([_widen(a, width) for a in mats], format="csr"), np.concatenate([p.b] + [r for _, r in rows])


def _kept_rows(d: JointData, p: _Point, t_floor: np.ndarray, e_cap: np.ndarray | None
               ) -> list[tuple[sparse.spmatrix, np.ndarray]]:
    """Each point's objective kept: ``-t <= -t_floor`` (scaled output) and, min-effort, ``sum e <= e_cap``."""
    n = d.G.shape[0]
    rows = [(_column(n, p.nv, p.m, -1.0), -t_floor)]
    if e_cap is not None and p.ne:
        rows.append((_effort_sum(n, p), e_cap))
    return rows


def _own_face(d: JointData, p: _Point, rel: float) -> tuple[KeptLP | None, int]:
    """The point rows in one HiGHS model with rows added that keep each point at its own optimum (to ``rel``): its
    largest (capped) objective, then for min-effort its least effort there; None where an LP fails."""
    n = d.G.shape[0]
    lp = KeptLP(p.A, p.b, p.Aeq, p.beq, HIGHS_TOL)
    c = np.zeros(n * p.nv)
    c[np.arange(n) * p.nv + p.m] = -1.0
    x, iters = lp.minimise(c)
    if x is None:
        return None, iters
    for a, r in _kept_rows(d, p, floor_values(x.reshape(n, p.nv)[:, p.m], np.ones(n), rel), None):
        lp.add_rows(a, r)
    if d.cap is None or not p.ne:
        return lp, iters
    ce = np.zeros(n * p.nv)
    ce[(np.arange(n)[:, None] * p.nv + p.m + 1 + np.arange(p.ne)).ravel()] = 1.0
    x, it = lp.minimise(ce)
    iters += it
    if x is None:
        return None, iters
    e_star = np.sum(x.reshape(n, p.nv)[:, p.m + 1:], axis=1)
    lp.add_rows(_effort_sum(n, p), e_star + rel * np.maximum(e_star, 1e-6))
    return lp, iters


def _stage_one_rows(d: JointData) -> tuple[np.ndarray, np.ndarray]:
    """(n, k + r (+ 1), m + 1) rows and their right-hand sides of the stage-1 LP on ``x = (u, t)`` (module
    docstring): ``G u <= 1``, ``t - Y_r u / S <= 0``, min-effort's ``t <= cap / S``."""
    n, k, m = d.G.shape
    r = d.Y.shape[1]
    A = [pad_columns(d.G, m + 1)]
    ty = np.zeros((n, r, m + 1))
    ty[:, :, :m], ty[:, :, m] = -d.Y / d.scale[:, None, None], 1.0
    A.append(ty)
    b = [np.ones((n, k)), np.zeros((n, r))]
    if d.cap is not None:
        cap = np.zeros((n, 1, m + 1))
        cap[:, 0, m] = 1.0
        A.append(cap)
        b.append((d.cap / d.scale)[:, None])
    return np.concatenate(A, axis=1), np.concatenate(b, axis=1)


@dataclass(frozen=True, eq=False)
class _Stage:
    """One stage's LP ``max grad @ x`` s.t. ``A x <= b``, ``Aeq x = f`` on ``nv`` variables per point, the
    deflection maps on them (n, ns, nv) and the guessed ``x`` (n, nv)."""

    A: np.ndarray
    b: np.ndarray
    Aeq: np.ndarray
    f: np.ndarray
    grad: np.ndarray
    maps: np.ndarray
    x: np.ndarray

    def take(self, sel: np.ndarray) -> "_Stage":
        return _Stage(self.A[sel], self.b[sel], self.Aeq[sel], self.f[sel], self.grad, self.maps[sel], self.x[sel])


def _stage_one(d: JointData, u: np.ndarray) -> _Stage:
    """Stage 1 on ``x = (u, t)`` at the guess ``u``."""
    m = d.G.shape[2]
    A, b = _stage_one_rows(d)
    t = np.min(np.einsum("nrm,nm->nr", d.Y, u), axis=1) / d.scale
    if d.cap is not None:
        t = np.minimum(t, d.cap / d.scale)
    grad = np.zeros(m + 1)
    grad[m] = 1.0
    maps = deflection_maps(d)
    return _Stage(A, b, pad_columns(d.E, m + 1), d.f, grad, pad_columns(maps, m + 1),
                  np.concatenate([u, t[:, None]], axis=1))


def _stage_two(d: JointData, u: np.ndarray) -> _Stage:
    """min-effort's stage 2 on ``x = (u, t, e)`` where the guess ``u`` reaches the target (then stage 1's optimum
    is ``cap / S`` and its floor known): the stage-1 rows, ``+-effort_s u - e_s <= 0``, ``-t <= -floor``;
    ``max -sum e``."""
    n, _, m = d.G.shape
    ne = d.effort.shape[1]
    nv = m + 1 + ne
    A1, b1 = _stage_one_rows(d)
    cap = d.cap / d.scale
    keep = np.zeros((n, 1, nv))
    keep[:, 0, m] = -1.0
    A = np.concatenate([pad_columns(A1, nv), epigraph_rows(d.effort, nv, m + 1), keep], axis=1)
    b = np.concatenate([b1, np.zeros((n, 2 * ne)), -floor_values(cap, np.ones(n), FLOOR_LADDER[0])[:, None]], axis=1)
    grad = np.r_[np.zeros(m + 1), -np.ones(ne)]
    t = np.minimum(np.min(np.einsum("nrm,nm->nr", d.Y, u), axis=1) / d.scale, cap)
    x = np.concatenate([u, t[:, None], np.abs(np.einsum("nsm,nm->ns", d.effort, u))], axis=1)
    return _Stage(A, b, pad_columns(d.E, nv), d.f, grad, pad_columns(deflection_maps(d), nv), x)


def _proved(st: _Stage, top: np.ndarray, tr: np.ndarray) -> np.ndarray:
    """(n,) bool: the certificate (module docstring) of the stage ``st`` on its inequality rows ``top``
    (n, nv - e) with the equality rows."""
    n, _, nv = st.A.shape
    e = st.Aeq.shape[1]
    ok = np.zeros(n, dtype=bool)
    AS = np.concatenate([np.take_along_axis(st.A, top[:, :, None], axis=1), st.Aeq], axis=1)
    bS = np.concatenate([np.take_along_axis(st.b, top, axis=1), st.f], axis=1)
    sv = np.linalg.svd(AS, compute_uv=False)
    sel = np.flatnonzero(sv[:, -1] > 1e-9 * sv[:, 0])
    if sel.size == 0:
        return ok
    AS, AT = AS[sel], np.swapaxes(AS[sel], 1, 2)
    lam = np.linalg.solve(AT, np.broadcast_to(st.grad[:, None], (sel.size, nv, 1)))[..., 0]  # A_S^T lam = grad
    v = np.linalg.solve(AS, bS[sel][..., None])[..., 0]
    M = np.swapaxes(np.linalg.solve(AT, np.swapaxes(st.maps[sel], 1, 2)), 1, 2)  # m_s A_S^-1
    val = v @ st.grad
    bnd = (FLOOR_LADDER[0] * np.maximum(np.abs(val) + CERT_TAU, 1e-6) * (1.0 + 1e-6) + CERT_TAU
           + 2.0 * CERT_TAU * np.sum(np.abs(lam), axis=1))
    li = lam[:, : nv - e]
    pos = np.all(li > 0.0, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ends = -M[:, :, : nv - e] * np.where(pos[:, None], bnd[:, None] / li, 0.0)[:, None, :]  # the simplex' vertices
    rng = (np.maximum(ends.max(axis=2, initial=0.0), 0.0) - np.minimum(ends.min(axis=2, initial=0.0), 0.0)
           + 2.0 * CERT_TAU * np.sum(np.abs(M), axis=2))
    feas = np.all(st.b[sel] - (st.A[sel] @ v[:, :, None])[:, :, 0] >= -1e-12, axis=1)
    ok[sel] = feas & pos & np.all(rng <= CERT_SAFETY * DEGENERATE_REL * tr[None, :], axis=1)
    return ok


def certified_unique(d: JointData, u: np.ndarray, tr: np.ndarray, more: tuple[np.ndarray, ...] = ()) -> np.ndarray:
    """(n,) bool: the points the uniqueness certificate (module docstring) proves not degenerate, from the
    commands ``u`` (n, m) (and ``more`` such guesses, NaN where none) and the travel ``tr`` (ns,); False where it
    cannot tell (then the range LPs decide). At each guess the rows nearest binding are tried first; at the points
    they do not prove (a joint schedule's point off its own optimum), every choice of ``nv - e`` rows among the
    nearest few (at most :data:`CERT_CHOICES` choices)."""
    n, _, m = d.G.shape
    out = np.zeros(n, dtype=bool)
    if n == 0:
        return out
    for g in (u, *more):
        left = np.flatnonzero(~out & np.all(np.isfinite(g), axis=1))
        if left.size:
            sub = take_points(d, left)
            out[left] = _from_guess(_stage_one(sub, g[left]), tr)
        left = np.flatnonzero(~out & np.all(np.isfinite(g), axis=1))
        if d.cap is not None and d.effort.shape[1] and left.size:  # min-effort: its second stage where reached
            sub = take_points(d, left)
            st = _stage_two(sub, g[left])
            reached = st.x[:, m] >= sub.cap / sub.scale * (1.0 - 1e-9) - 1e-12
            fine = np.all((sub.G @ g[left][:, :, None])[:, :, 0] <= 1.0 + 1e-12, axis=1)  # the guess feasible
            pick = np.flatnonzero(reached & fine)
            if pick.size:
                out[left[pick]] = _from_guess(st.take(pick), tr)
    return out


def _from_guess(st: _Stage, tr: np.ndarray) -> np.ndarray:
    """:func:`certified_unique` of the stage ``st`` from its guessed ``x`` at every point."""
    n, K, nv = st.A.shape
    e = st.Aeq.shape[1]
    if nv - e <= 0 or n == 0:
        return np.zeros(n, dtype=bool)
    slack = st.b - (st.A @ st.x[:, :, None])[:, :, 0]
    order = np.argsort(slack, axis=1, kind="stable")  # the rows nearest binding: a guess, then proved
    out = _proved(st, order[:, : nv - e], tr)
    left = np.flatnonzero(~out)
    near = max((r for r in range(nv - e, K + 1) if math.comb(r, nv - e) <= CERT_CHOICES), default=0)
    if left.size == 0 or near <= nv - e:
        return out
    combos = np.array(list(itertools.combinations(range(near), nv - e)), dtype=int)
    c, rep = combos.shape[0], np.repeat(left, combos.shape[0])
    rows = np.take_along_axis(np.repeat(order[left, :near], c, axis=0), np.tile(combos, (left.size, 1)), axis=1)
    out[left] = _proved(st.take(rep), rows, tr).reshape(left.size, c).any(axis=1)
    return out


def degenerate_points(d: JointData, tr: np.ndarray, u: np.ndarray | None = None, more: tuple[np.ndarray, ...] = ()
                      ) -> tuple[np.ndarray, int]:
    """(n,) bool: the points whose own optimal face (module docstring) lets some surface's actual deflection range
    over more than :data:`DEGENERATE_REL` of its travel ``tr`` (ns,); all False where an LP fails. Also the
    iterations. With the commands ``u`` (n, m) (and the guesses ``more``), the points :func:`certified_unique` proves
    unique are skipped (the LPs run only on the others, none where none is left)."""
    n = d.G.shape[0]
    out = np.zeros(n, dtype=bool)
    if n == 0:
        return out, 0
    if u is not None:
        left = np.flatnonzero(~certified_unique(d, u, tr, more))
        if left.size < n:
            sub, iters = _range_test(take_points(d, left), tr) if left.size else (np.zeros(0, bool), 0)
            out[left] = sub
            return out, iters
    return _range_test(d, tr)


def _range_test(d: JointData, tr: np.ndarray) -> tuple[np.ndarray, int]:
    """:func:`degenerate_points` by the range LPs at every point of ``d`` (n > 0)."""
    n, _, m = d.G.shape
    out = np.zeros(n, dtype=bool)
    p = _point_lp(d)
    face, iters = _own_face(d, p, FLOOR_LADDER[0])  # one model: each objective from the last optimal basis
    if face is None:
        return out, iters
    maps = deflection_maps(d)
    for s in range(maps.shape[1]):
        ends = []
        for sign in (1.0, -1.0):
            c = np.zeros((n, p.nv))
            c[:, :m] = sign * maps[:, s] / tr[s]
            x, it = face.minimise(c.ravel())
            iters += it
            if x is None:
                return np.zeros(n, dtype=bool), iters
            ends.append(np.einsum("nm,nm->n", maps[:, s], x.reshape(n, p.nv)[:, :m]))
        out |= (ends[1] - ends[0]) > DEGENERATE_REL * tr[s]
    return out, iters


@dataclass(frozen=True, eq=False)
class SmoothOutcome:
    """The smoothest schedule: ``u`` (n, m) or None where HiGHS found none (the default answer is kept), the
    tolerance it kept the objectives to, HiGHS iterations."""

    u: np.ndarray | None
    rel: float
    iterations: int


def smoothest(d: JointData, u: np.ndarray, pairs: np.ndarray, coupling: PairRows | None = None) -> SmoothOutcome:
    """The least total variation of every surface's actual deflection over the intervals ``pairs`` (local
    k, k+1) with every point's rows, the ``coupling`` rows (rate, between-point; local indices) and each point's
    objective at the commands ``u`` (n, m) kept (module docstring)."""
    n, _, m = d.G.shape
    maps = deflection_maps(d)
    ns, npair = maps.shape[1], pairs.size
    p = _point_lp(d)
    ncol = n * p.nv + ns * npair
    t_ret = np.min(np.einsum("nrm,nm->nr", d.Y, u), axis=1) / d.scale
    if d.cap is not None:
        t_ret = np.minimum(t_ret, d.cap / d.scale)
    e_ret = np.sum(np.abs(np.einsum("nsm,nm->ns", d.effort, u)), axis=1) if d.cap is not None and p.ne else None
    # |delta_s(k+1) - delta_s(k)| <= v_sk: two rows per surface and interval, v after the point variables
    tv = []
    for s in range(ns):
        for sign in (1.0, -1.0):
            r = np.arange(npair)
            cols_l = (pairs[:, None] * p.nv + np.arange(m)).ravel()
            cols_r = ((pairs[:, None] + 1) * p.nv + np.arange(m)).ravel()
            vals_l, vals_r = (-sign * maps[pairs, s]).ravel(), (sign * maps[pairs + 1, s]).ravel()
            rows = np.r_[np.repeat(r, m), np.repeat(r, m), r]
            cols = np.r_[cols_l, cols_r, n * p.nv + s * npair + r]
            vals = np.r_[vals_l, vals_r, -np.ones(npair)]
            tv.append((sparse.csr_matrix((vals, (rows, cols)), shape=(npair, ncol)), np.zeros(npair)))
    extra = [] if coupling is None or coupling.m == 0 else [coupling.matrix(n, p.nv)]
    c = np.r_[np.zeros(n * p.nv), np.ones(ns * npair)]
    iters = 0
    for rel in FLOOR_LADDER:
        kept = _kept_rows(d, p, floor_values(t_ret, np.ones(n), rel),
                          None if e_ret is None else e_ret + rel * np.maximum(e_ret, 1e-6))
        A, b = _with(p, kept + extra + tv)
        x, it = _linprog(c, A, b, _widen(p.Aeq, ncol), p.beq)
        iters += it
        if x is not None:
            return SmoothOutcome(u=x[: n * p.nv].reshape(n, p.nv)[:, :m], rel=rel, iterations=iters)
    return SmoothOutcome(u=None, rel=FLOOR_LADDER[-1], iterations=iters)
