"""One LP over every point of a system schedule: the coupled (continuous) path of ``solve_system_lp``.

Per point the variables are the commands ``u`` (m), an objective variable ``t`` and, in the effort stages,
epigraph variables ``e_s >= |delta_s|``. Rows per point: the normalised limit rows ``G u <= 1`` (grid
point), ``t - Y_r u / S <= 0`` for each objective map ``Y_r`` (one for max-output, several for
max-min-output), min-effort's cap ``t <= target / S``; across points the coupling rows of
:mod:`.system_continuity` (rate rows always; between-point and q-margin rows lazily,
:class:`~.continuity.LazyCoupling`). ``S`` is one scale for all points, so the objective ``sum t`` is the
sum of the per-point objectives.

Stages: (1) maximise ``sum t`` (max-output and max-output-held: the total output; max-min-output: the total
of the per-point minima; min-effort: the total of min(output, target)); (2) the tie-break: the smallest
total sum |delta_s| over every surface with the total objective kept within 1e-9 relative (a row on
every point's ``t``; without coupling, per point), or min-effort's smallest total sum |delta_s| over the
non-reference surfaces with each point's output kept at its stage-1 floor (as the te/le path).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse
from scipy.optimize import linprog

from ..system.recession import recession
from .continuity import LazyCoupling, PairRows
from .formulate import FLOOR_LADDER, floor_values
from .lp import Backend, BlockLP, LPSolution, LPSolverError, solve_block_lp

__all__ = ["JointData", "Coupling", "JointOutcome", "solve_joint", "max_min_unbounded", "chain_breaks",
           "phase_one_feasible"]


@dataclass(frozen=True, eq=False)  # holds arrays: identity equality, hashable
class JointData:
    """The LP data of the points solved together.

    Attributes
    ----------
    G : ndarray (n, k, m)        normalised limit rows (+ and - of each limit), ``G u <= 1``
    names : tuple[str, ...]      the limit of each of the k rows
    Y : ndarray (n, r, m)        objective maps (maximised: their minimum)
    scale : ndarray (n,)         objective scale [output unit per rad]
    E, f : (n, e, m), (n, e)     held rows
    surf : ndarray (n, ns, m)    every surface's actual-deflection map (tie-break)
    effort : ndarray (n, ne, m)  the non-reference surfaces (min-effort)
    cap : ndarray (n,) or None   min-effort's target [output unit]
    """

    G: np.ndarray
    names: tuple[str, ...]
    Y: np.ndarray
    scale: np.ndarray
    E: np.ndarray
    f: np.ndarray
    surf: np.ndarray
    effort: np.ndarray
    cap: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class Coupling:
    """Coupling rows (:class:`PairRows`) and, per row, the point it belongs to (-1: a pair row)."""

    rows: PairRows
    owner: np.ndarray


@dataclass(frozen=True, eq=False)
class JointOutcome:
    """u (n, m); value (n,) the per-point objective (stage 1); z (n, k) and zc (point rows' duals, per point and
    limit name, dict) of the stage whose duals are prices; solver words and iterations."""

    status: str
    u: np.ndarray
    value: np.ndarray
    z: np.ndarray
    zpoint: dict[str, np.ndarray]
    iterations: int
    solver_status: str
    tie_broken: bool


def _pad(g: np.ndarray, nv: int) -> np.ndarray:
    out = np.zeros(g.shape[:-1] + (nv,))
    out[..., : g.shape[-1]] = g
    return out


def _stage_lp(d: JointData, coupling: tuple[sparse.spmatrix, np.ndarray] | None, *, cap: bool,
              floor_pt: np.ndarray | None = None, floor_total: float | None = None,
              epi: np.ndarray | None = None) -> BlockLP:
    """Variables (u, t, e): rows G, ``t - Y u / S <= 0``, cap, per-point floor ``-t <= -floor / S``, epigraph
    ``+-epi_s u - e_s <= 0``; objective ``-t`` (no epigraph) or ``sum e``; coupling plus the total floor."""
    n, k, m = d.G.shape
    r = d.Y.shape[1]
    ne = 0 if epi is None else epi.shape[1]
    nv = m + 1 + ne
    S = d.scale[:, None]
    blocks = [_pad(d.G, nv)]
    h = [np.ones((n, k))]
    ty = np.zeros((n, r, nv))
    ty[:, :, :m], ty[:, :, m] = -d.Y / S[:, :, None], 1.0
    blocks.append(ty)
    h.append(np.zeros((n, r)))
    if cap:
        row = np.zeros((n, 1, nv))
        row[:, 0, m] = 1.0
        blocks.append(row)
        h.append((d.cap / d.scale)[:, None])
    if floor_pt is not None:
        row = np.zeros((n, 1, nv))
        row[:, 0, m] = -1.0
        blocks.append(row)
        h.append((-floor_pt / d.scale)[:, None])
    c = np.zeros((n, nv))
    if ne:
        ep = np.zeros((n, 2 * ne, nv))
        for s in range(ne):
            ep[:, 2 * s, :m], ep[:, 2 * s + 1, :m] = epi[:, s], -epi[:, s]
            ep[:, 2 * s:2 * s + 2, m + 1 + s] = -1.0
        blocks.append(ep)
        h.append(np.zeros((n, 2 * ne)))
        c[:, m + 1:] = 1.0
    else:
        c[:, m] = -1.0
    mats = [coupling] if coupling is not None else []
    if floor_total is not None:
        row = sparse.csr_matrix((-np.ones(n), (np.zeros(n, dtype=int), np.arange(n) * nv + m)), shape=(1, n * nv))
        mats.append((row, np.array([-floor_total / float(d.scale[0])])))
    cp = None
    if mats:
        cp = (sparse.vstack([a for a, _ in mats], format="csr"), np.concatenate([b for _, b in mats]))
    return BlockLP(c=c, G=np.concatenate(blocks, axis=1), h=np.concatenate(h, axis=1), E=_pad(d.E, nv), f=d.f,
                   coupling=cp)


def _solve_lazy(make, lazy: LazyCoupling | None, m: int, backend: Backend) -> tuple[LPSolution, int]:
    """Solve, adding the lazy rows the answer violates, until it violates none; (solution, iterations)."""
    iters = 0
    while True:
        lp = make()
        sol = solve_block_lp(lp, backend)
        iters += sol.iterations
        if sol.status == "infeasible" or lazy is None or not lazy.update(sol.x[:, :m]):
            return sol, iters


def _lazy_fn(lazy: LazyCoupling | None, nv: int) -> tuple[sparse.spmatrix, np.ndarray] | None:
    return lazy.fn(nv) if lazy is not None else None


def _point_duals(lazy: LazyCoupling | None, coupling: Coupling | None, zc: np.ndarray, n: int
                 ) -> dict[str, np.ndarray]:
    """Duals of the active per-point rows (q margin), summed per point and limit name."""
    out: dict[str, np.ndarray] = {}
    if lazy is None or coupling is None:
        return out
    act = np.flatnonzero(lazy.active)
    zz = zc[: act.size]
    own = coupling.owner[act]
    for r in np.flatnonzero((own >= 0) & (zz > 0)):
        name = str(coupling.rows.names[act[r]])
        out.setdefault(name, np.zeros(n))[own[r]] += zz[r]
    return out


def solve_joint(d: JointData, coupling: Coupling | None, kind: str, backend: Backend) -> JointOutcome:
    """The stages of the module docstring. ``kind``: "max" (max-output, max-output-held, max-min-output) or
    "effort" (min-effort). Raises :class:`LPSolverError` where a stage stops without an answer."""
    n, _, m = d.G.shape
    lazy = LazyCoupling(coupling.rows, n) if coupling is not None else None
    effort = kind == "effort"
    s1, iters = _solve_lazy(lambda: _stage_lp(d, _lazy_fn(lazy, m + 1), cap=effort), lazy, m, backend)
    if s1.status == "infeasible":
        return JointOutcome("infeasible", np.full((n, m), np.nan), np.full(n, np.nan), np.zeros((n, 0)), {}, iters,
                            s1.solver_status, False)
    value = s1.x[:, m] * d.scale
    if effort:
        reach = value >= d.cap - 1e-9 * np.abs(d.cap)
        fv = floor_values(value, d.scale)
        floor = np.where(reach, np.minimum(d.cap, fv), fv)
        s2, it2 = _solve_lazy(lambda: _stage_lp(d, _lazy_fn(lazy, m + 1 + d.effort.shape[1]), cap=False,
                                                floor_pt=floor, epi=d.effort), lazy, m, backend)
        iters += it2
        if s2.status == "infeasible":
            raise LPSolverError("the min-effort stage found no command on the stage-1 floor")
        return JointOutcome("solved", s2.x[:, :m], value, s2.z, _point_duals(lazy, coupling, s2.zc, n), iters,
                            s2.solver_status, True)
    z1, zp1 = s1.z, _point_duals(lazy, coupling, s1.zc, n)
    u, broken = s1.x[:, :m], False
    for rel in FLOOR_LADDER:
        try:
            if coupling is not None:
                tot = float(np.sum(value))
                ft = float(floor_values(np.array([tot]), np.array([d.scale[0] * n]), rel)[0])
                make = lambda: _stage_lp(d, _lazy_fn(lazy, m + 1 + d.surf.shape[1]), cap=False, floor_total=ft,
                                         epi=d.surf)
            else:
                fp = floor_values(value, d.scale, rel)
                make = lambda: _stage_lp(d, None, cap=False, floor_pt=fp, epi=d.surf)
            s2, it2 = _solve_lazy(make, lazy, m, backend)
        except LPSolverError:
            continue
        iters += it2
        if s2.status == "solved":
            u, broken = s2.x[:, :m], True
            break
    return JointOutcome("solved", u, value, z1, zp1, iters, s1.solver_status if broken else "optimal-not-tie-broken",
                        broken)


def max_min_unbounded(G: np.ndarray, Y: np.ndarray, E: np.ndarray) -> np.ndarray:
    """(n,) bool: max over the limits of min_r Y_r u has no finite value: some direction d of the recession
    cone (G d = 0, E d = 0; two-sided limits) has Y_r d > 0 for every r (an LP on the null space)."""
    n, _, m = G.shape
    rec = recession(G, Y[:, 0], E)
    out = np.zeros(n, dtype=bool)
    for i in np.flatnonzero(rec.rank < m):
        stack = np.concatenate([G[i], E[i]], axis=0)
        if stack.shape[0]:
            _, s, vt = np.linalg.svd(stack / np.maximum(np.linalg.norm(stack, axis=1, keepdims=True), 1e-300))
            rk = int(np.sum(s > 1e-9 * max(float(s[0]), 1e-300)))
            basis = vt[rk:].T
        else:
            basis = np.eye(m)
        yn = Y[i] / np.maximum(np.linalg.norm(Y[i], axis=1, keepdims=True), 1e-300)
        a = yn @ basis  # (r, dim N): max s with a w >= s, |w| <= 1
        nb = basis.shape[1]
        res = linprog(np.r_[np.zeros(nb), -1.0], A_ub=np.c_[-a, np.ones(a.shape[0])], b_ub=np.zeros(a.shape[0]),
                      bounds=[(-1.0, 1.0)] * nb + [(None, 1.0)], method="highs")
        out[i] = bool(res.status == 0 and -res.fun > 1e-9)
    return out


def phase_one_feasible(G: np.ndarray, E: np.ndarray, f: np.ndarray, rows: PairRows | None, backend: Backend
                       ) -> tuple[bool, int]:
    """Is there a command at every point with the limits, held rows and the coupling ``rows`` (rate rows)?
    A phase-one LP: min sum s_i with ``G u_i - s_i <= 1``, s_i >= 0; feasible iff every s_i <= 1e-7."""
    n, k, m = G.shape
    g = np.concatenate([_pad(G, m + 1), np.zeros((n, 1, m + 1))], axis=1)
    g[:, :, m] = -1.0
    h = np.concatenate([np.ones((n, k)), np.zeros((n, 1))], axis=1)
    c = np.zeros((n, m + 1))
    c[:, m] = 1.0
    cp = rows.matrix(n, m + 1) if rows is not None and rows.m else None
    sol = solve_block_lp(BlockLP(c=c, G=g, h=h, E=_pad(E, m + 1), f=f, coupling=cp), backend)
    ok = sol.status != "infeasible" and bool(np.all(sol.x[:, m] <= 1e-7))
    return ok, sol.iterations


def _segment_rows(rows: PairRows, a: int, b: int) -> PairRows:
    """The rows on intervals inside points a..b (local), re-indexed from a."""
    sel = (rows.k >= a) & (rows.k + 1 <= b)
    return PairRows(rows.left[sel], rows.right[sel], rows.k[sel] - a, rows.rhs[sel], rows.names[sel],
                    rows.is_rate[sel])


def chain_breaks(G: np.ndarray, E: np.ndarray, f: np.ndarray, rows: PairRows, pairs: np.ndarray,
                 backend: Backend) -> tuple[list[int], int]:
    """Points (local) a held chain cannot reach under the rate ``rows``: along each segment (runs of ``pairs``)
    the first point whose prefix is infeasible (bisection on prefixes, phase-one LPs) is dropped and the
    chain restarts after it. Returns (dropped points, iterations)."""
    n = G.shape[0]
    linked = np.zeros(n, dtype=bool)
    linked[pairs] = True  # point k is linked to k + 1
    drop, iters, a = [], 0, 0
    while a < n:
        b = a
        while b < n - 1 and linked[b]:
            b += 1
        start = a
        while start < b:
            ok, it = phase_one_feasible(G[start:b + 1], E[start:b + 1], f[start:b + 1],
                                        _segment_rows(rows, start, b), backend)
            iters += it
            if ok:
                break
            lo, hi = start, b
            while hi - lo > 1:
                mid = (lo + hi) // 2
                ok, it = phase_one_feasible(G[start:mid + 1], E[start:mid + 1], f[start:mid + 1],
                                            _segment_rows(rows, start, mid), backend)
                iters += it
                lo, hi = (mid, hi) if ok else (lo, mid)
            drop.append(hi)
            start = hi + 1
        a = b + 1
    return drop, iters
