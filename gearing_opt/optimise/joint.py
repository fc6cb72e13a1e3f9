"""One LP over every point of a system schedule: the coupled (continuous) path of ``solve_system_lp``.

Per point the variables are the commands ``u`` (m), an objective variable ``t`` and, in the effort stages,
epigraph variables ``e_s >= |delta_s|``. Rows per point: the normalised limit rows ``G u <= 1`` (grid
point), ``t - Y_r u / S <= 0`` for each objective map ``Y_r`` (one for max-output, several for
max-min-output), min-effort's cap ``t <= target / S``; across points the coupling rows of
:mod:`.continuity` (rate rows always; between-point and q-margin rows lazily,
:class:`~.pair_rows.LazyCoupling`). ``S`` is one scale for all points, so the objective ``sum t`` is the
sum of the per-point objectives.

Stages: (1) maximise ``sum t`` (max-output and max-output-held: the total output; max-min-output: the total
of the per-point minima; min-effort: the total of min(output, target)); (2) the tie-break: the smallest
total sum |delta_s| over every surface with the total objective kept within 1e-9 relative (a row on
every point's ``t``; without coupling, per point), or min-effort's smallest total sum |delta_s| over the
non-reference surfaces with each point's output kept at its stage-1 floor (as the te/le path).

The guard (maximising objectives, whenever pair rows exist: rates or between-point samples; per-point rows
alone couple nothing): a sum alone may sacrifice single points, so stage (1) is preceded by

- (0a) ``y*_i``: each point's own optimum without the pair rows (its grid and q-margin rows kept; the same LP
  without coupling, which decomposes per point);
- (0b) the smallest worst relative shortfall ``s*``: minimise ``s`` subject to every row and
  ``t_i >= (y*_i - s w_i) / S``, ``w_i = max(|y*_i|, 1e-6 max_j |y*_j|)`` (:func:`guard_weights`; ``s`` a variable per point tied
  to point 0's by the coupling rows ``s_i <= s_0``, the objective ``s_0``);

and stage (1) and the tie-break keep ``t_i >= (y*_i - (s* (1 + 1e-6) + 1e-9) w_i) / S`` at every point: each
point reaches at least (1 - s*) of its own pointwise optimum, the sum is maximised among such schedules.
``s* <= 1e-9`` (:data:`ZERO_SHORTFALL`; reported 0.0): the coupling costs nothing and every point keeps its pointwise optimum. The
lazy rows carry over from stage to stage.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import sparse

from ..system.recession import recession
from .pair_rows import LAZY_NEAR, LazyCoupling, PairRows, grow_active
from .formulate import FLOOR_LADDER, floor_values
from .lp import Backend, BlockLP, LPSolution, LPSolverError, solve_block_lp

__all__ = ["JointData", "Coupling", "JointOutcome", "solve_joint", "max_min_unbounded", "chain_breaks",
           "phase_one_feasible", "phase_one_lp", "pad_columns", "compress_rows", "epigraph_rows", "take_points", "reached", "JointGuard", "joint_guard", "GUARD_REL", "GUARD_ABS", "ZERO_SHORTFALL",
           "WEIGHT_FLOOR", "guard_weights"]

#: stage 2 keeps every point within s* (1 + GUARD_REL) + GUARD_ABS of its pointwise optimum (relative)
GUARD_REL = 1e-6
GUARD_ABS = 1e-9
#: s* at or below this: the coupling costs nothing (every point at its pointwise optimum)
ZERO_SHORTFALL = 1e-9
#: a point's weight is at least this fraction of the largest pointwise optimum
WEIGHT_FLOOR = 1e-6


def guard_weights(lstar: np.ndarray) -> np.ndarray:
    """``w_i = max(|L*_i|, 1e-6 max_j |L*_j|)``."""
    a = np.abs(lstar)
    return np.maximum(a, WEIGHT_FLOOR * float(np.max(a, initial=0.0)))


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

    @property
    def c(self) -> np.ndarray:
        """(n, m) the first objective map (the pointwise LPs' only one)."""
        return self.Y[:, 0]


@dataclass(frozen=True, eq=False)
class Coupling:
    """The rows generated lazily: ``rows`` on neighbours (rate and between-point rows, :class:`PairRows`, or
    None), ``start`` which of them are in the LP from the start; per-point rows ``g[i] @ u_i <= 1`` (n, r, m)
    (the grid and q-margin limit rows) named ``names`` (r,), ``g_start`` (n, r) those in from the start."""

    rows: PairRows | None
    start: np.ndarray
    g: np.ndarray
    names: np.ndarray
    g_start: np.ndarray


class JointLazy:
    """Constraint generation on a :class:`Coupling`: the pair rows by :class:`~.pair_rows.LazyCoupling`, the
    per-point rows by a mask; rows the answer violates, or comes within :data:`POINT_NEAR` of (rate rows: 5 % of
    their allowance), join and the LP is re-solved (an LP optimal on a subset of its rows that satisfies the
    others is optimal for all of them)."""

    def __init__(self, c: Coupling, n: int, warm: np.ndarray | None = None) -> None:
        self.c, self.n = c, n
        self.pair = None
        if c.rows is not None and c.rows.m:
            self.pair = LazyCoupling(c.rows, n, near=_near(c.rows))
            self.pair.active[:] = c.start
            if warm is not None:
                self.pair.active |= rate_window(c.rows, warm)
        self.active = c.g_start.copy()
        self.rounds = 0

    def fn(self, nv: int) -> tuple[sparse.csr_matrix, np.ndarray] | None:
        """The active rows on ``nv`` variables per point (pair rows first, then per-point rows, row-major)."""
        mats = []
        if self.pair is not None:
            f = self.pair.fn(nv)
            if f is not None:
                mats.append(f)
        i, j = np.nonzero(self.active)
        if i.size:
            m = self.c.g.shape[2]
            cols = ((i * nv)[:, None] + np.arange(m)[None, :]).ravel()
            mat = sparse.csr_matrix((self.c.g[i, j].ravel(), (np.repeat(np.arange(i.size), m), cols)),
                                    shape=(i.size, self.n * nv))
            mats.append((mat, np.ones(i.size)))
        if not mats:
            return None
        return sparse.vstack([a for a, _ in mats], format="csr"), np.concatenate([b for _, b in mats])

    @property
    def pair_active(self) -> int:
        return int(self.pair.active.sum()) if self.pair is not None else 0

    def slack(self, u: np.ndarray) -> np.ndarray:
        """``1 - g[i] @ u_i`` (n, r)."""
        return 1.0 - (self.c.g @ u[:, :, None])[:, :, 0]

    def update(self, u: np.ndarray) -> bool:
        """Add the rows ``u`` violates (with the nearly binding ones); True if any was added."""
        if not np.all(np.isfinite(u)):
            return False
        changed = self.pair.update(u) if self.pair is not None else False
        self.rounds += 1
        return grow_active(self.active, self.slack(u), 1e-9, POINT_NEAR, self.rounds) or changed

    def point_duals(self, zc: np.ndarray) -> dict[str, np.ndarray]:
        """Duals of the active per-point rows (zc after the pair rows), summed per point and limit name."""
        i, j = np.nonzero(self.active)
        z = zc[self.pair_active:self.pair_active + i.size]
        out: dict[str, np.ndarray] = {}
        names = self.c.names[j]
        for name in np.unique(names):
            hit = (names == name) & (z > 0)
            acc = np.zeros(self.n)
            np.add.at(acc, i[hit], z[hit])
            out[str(name)] = acc
        return out

    def own_rows(self, u: np.ndarray | None, sel: np.ndarray | None = None) -> np.ndarray:
        """The active per-point rows of the points ``sel`` (all), compressed to a common count (zero rows pad):
        (len(sel), w, m); with ``u`` given (not None) only those binding at it (slack <= 1e-6)."""
        sel = np.arange(self.n) if sel is None else sel
        mask = self.active[sel] if u is None else self.active[sel] & (self.slack(u)[sel] <= 1e-6)
        return compress_rows(self.c.g[sel], mask)[0]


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
    shortfall: float | None = None
    shortfall_index: int | None = None


#: lazy generation: per-point (q-margin) rows join at this relative slack (the between-point rows at LAZY_NEAR)
POINT_NEAR = 1e-3


def compress_rows(g: np.ndarray, mask: np.ndarray, pad: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The rows of ``g`` (n, k, m) in ``mask`` (n, k), kept in order and padded to a common count with ``pad`` times
    a kept row (``pad`` in [0, 1): implied by that row, never active; 0: zero rows). Returns the rows (n, w, m), the
    index in ``g`` of each (n, w) and which are not padding."""
    w = max(int(mask.sum(axis=1).max(initial=0)), 1)
    order = np.argsort(~mask, axis=1, kind="stable")[:, :w]
    valid = np.take_along_axis(mask, order, axis=1)
    order = np.where(valid, order, order[:, :1])
    return np.take_along_axis(g, order[:, :, None], axis=1) * np.where(valid, 1.0, pad)[:, :, None], order, valid


def pad_columns(g: np.ndarray, nv: int) -> np.ndarray:
    """Rows ``g`` (..., m) on ``nv >= m`` variables, the commands first (zeros on the others)."""
    out = np.zeros(g.shape[:-1] + (nv,))
    out[..., : g.shape[-1]] = g
    return out


def epigraph_rows(maps: np.ndarray, nv: int, first: int) -> np.ndarray:
    """Rows ``+-maps_s @ u - e_s <= 0`` (both signs per map, interleaved) on ``nv`` variables per point, the
    commands first and ``e_s`` at column ``first + s``."""
    n, ns, m = maps.shape
    ep = np.zeros((n, 2 * ns, nv))
    for s in range(ns):
        ep[:, 2 * s, :m], ep[:, 2 * s + 1, :m] = maps[:, s], -maps[:, s]
        ep[:, 2 * s:2 * s + 2, first + s] = -1.0
    return ep


def phase_one_lp(G: np.ndarray, E: np.ndarray, f: np.ndarray,
                 coupling: tuple[sparse.spmatrix, np.ndarray] | None = None) -> BlockLP:
    """min sum s_i subject to ``G u_i - s_i <= 1``, ``s_i >= 0``, the held rows and the ``coupling`` rows: an
    optimum s_i > 0 marks infeasible rows."""
    n, k, m = G.shape
    g = np.concatenate([pad_columns(G, m + 1), np.zeros((n, 1, m + 1))], axis=1)
    g[:, :, m] = -1.0
    h = np.concatenate([np.ones((n, k)), np.zeros((n, 1))], axis=1)
    c = np.zeros((n, m + 1))
    c[:, m] = 1.0
    return BlockLP(c=c, G=g, h=h, E=pad_columns(E, m + 1), f=f, coupling=coupling)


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
    blocks = [pad_columns(d.G, nv)]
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
    if epi is not None and ne:
        blocks.append(epigraph_rows(epi, nv, m + 1))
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
    return BlockLP(c=c, G=np.concatenate(blocks, axis=1), h=np.concatenate(h, axis=1), E=pad_columns(d.E, nv), f=d.f,
                   coupling=cp)


def _solve_lazy(make: Callable[[], BlockLP], lazy: "JointLazy | None", m: int, backend: Backend) -> tuple[LPSolution, int]:
    """Solve, adding the lazy rows the answer violates, until it violates none; (solution, iterations)."""
    iters = 0
    while True:
        lp = make()
        sol = solve_block_lp(lp, backend)
        iters += sol.iterations
        if sol.status == "infeasible" or lazy is None or not lazy.update(sol.x[:, :m]):
            return sol, iters


def _lazy_fn(lazy: JointLazy | None, nv: int) -> tuple[sparse.spmatrix, np.ndarray] | None:
    return lazy.fn(nv) if lazy is not None else None


def _near(rows: PairRows) -> np.ndarray:
    """Per pair row, the slack (relative to max(1, |rhs|)) below which it joins the LP: between-point rows
    POINT_NEAR, rate rows LAZY_NEAR of their own right-hand side (rate dx / the row's largest coefficient,
    often << 1)."""
    rhs = np.abs(rows.rhs)
    return np.where(rows.is_rate, LAZY_NEAR * rhs / np.maximum(1.0, rhs), POINT_NEAR)


def rate_window(rows: PairRows, u: np.ndarray) -> np.ndarray:
    """The rate rows likely to bind: where the commands ``u`` (each point's own optimum) break a rate row by a
    jump of j times its allowance, every rate row on the intervals up to ceil(j) + 1 either side (a jump spread
    at the full rate takes about j intervals)."""
    out = np.zeros(rows.m, dtype=bool)
    rate = np.flatnonzero(rows.is_rate)
    if rate.size == 0 or not np.all(np.isfinite(u)):
        return out
    sl = rows.slack(u)[rate]
    bad = np.flatnonzero(sl < 0)
    if bad.size == 0:
        return out
    k = rows.k[rate]
    reach = np.zeros(int(k.max()) + 2)  # per interval: how far its largest jump spreads
    np.maximum.at(reach, k[bad], np.ceil(-sl[bad] / np.abs(rows.rhs[rate][bad])) + 1)
    hit = np.zeros(reach.size, dtype=bool)
    for kk in np.flatnonzero(reach):
        w = int(reach[kk])
        hit[max(0, kk - w):kk + w + 1] = True
    out[rate[hit[k]]] = True
    return out


def solve_joint(d: JointData, coupling: Coupling | None, kind: str, backend: Backend,
                warm: np.ndarray | None = None) -> JointOutcome:
    """The stages of the module docstring. ``kind``: "max" (max-output, max-output-held, max-min-output) or
    "effort" (min-effort); ``warm`` (n, m): commands (each point's own optimum) whose violated and nearly
    binding coupling rows join the LP before the first solve. Raises :class:`LPSolverError` where a stage stops
    without an answer."""
    n, _, m = d.G.shape
    lazy = JointLazy(coupling, n, warm) if coupling is not None else None
    effort = kind == "effort"
    if not effort and coupling is not None and lazy is not None and _couples(coupling):
        return _solve_guarded(d, coupling, lazy, backend)
    s1, iters = _solve_lazy(lambda: _stage_lp(d, _lazy_fn(lazy, m + 1), cap=effort), lazy, m, backend)
    if s1.status == "infeasible":
        return JointOutcome("infeasible", np.full((n, m), np.nan), np.full(n, np.nan), np.zeros((n, 0)), {}, iters,
                            s1.solver_status, False)
    value = s1.x[:, m] * d.scale
    if effort and d.cap is not None:
        reach = reached(value, d.cap, d.scale)
        fv = floor_values(value, d.scale)
        floor = np.where(reach, np.minimum(d.cap, fv), fv)
        s2, it2 = _solve_lazy(lambda: _stage_lp(d, _lazy_fn(lazy, m + 1 + d.effort.shape[1]), cap=False,
                                                floor_pt=floor, epi=d.effort), lazy, m, backend)
        iters += it2
        if s2.status == "infeasible":
            raise LPSolverError("the min-effort stage found no command on the stage-1 floor")
        return JointOutcome("solved", s2.x[:, :m], value, s2.z, (lazy.point_duals(s2.zc) if lazy is not None else {}), iters,
                            s2.solver_status, True)
    z1, zp1 = s1.z, (lazy.point_duals(s1.zc) if lazy is not None else {})
    u, status, it2 = _tie_break(d, lazy, s1.x[:, :m], value, backend)
    return JointOutcome("solved", u, value, z1, zp1, iters + it2, s1.solver_status if status else
                        "optimal-not-tie-broken", status, shortfall=0.0 if coupling is not None else None)


def _couples(coupling: Coupling | None) -> bool:
    """Pair rows exist (rates or between-point samples): the points are coupled."""
    return coupling is not None and coupling.rows is not None and coupling.rows.m > 0


def _infeasible(n: int, m: int, iters: int, word: str) -> JointOutcome:
    return JointOutcome("infeasible", np.full((n, m), np.nan), np.full(n, np.nan), np.zeros((n, 0)), {}, iters,
                        word, False)


def _shortfall_lp(d: JointData, coupling: tuple[sparse.spmatrix, np.ndarray] | None, ystar: np.ndarray,
                  w: np.ndarray) -> BlockLP:
    """Stage 0b on variables (u, t, s): the rows of :func:`_stage_lp` and ``-t - (w / S) s <= -y* / S``;
    objective ``s_0``, the coupling rows plus ``s_i - s_0 <= 0`` (i >= 1)."""
    base = _stage_lp(d, None, cap=False)
    n, _, nv0 = base.G.shape
    m, nv = nv0 - 1, nv0 + 1
    row = np.zeros((n, 1, nv))
    row[:, 0, m], row[:, 0, m + 1] = -1.0, -w / d.scale
    G = np.concatenate([pad_columns(base.G, nv), row], axis=1)
    h = np.concatenate([base.h, (-ystar / d.scale)[:, None]], axis=1)
    c = np.zeros((n, nv))
    c[0, m + 1] = 1.0
    k = np.arange(1, n)
    link = sparse.csr_matrix((np.r_[np.ones(k.size), -np.ones(k.size)],
                              (np.r_[k - 1, k - 1], np.r_[k * nv + m + 1, np.full(k.size, m + 1)])),
                             shape=(max(n - 1, 0), n * nv))
    mats = ([coupling] if coupling is not None else []) + [(link, np.zeros(n - 1))]
    cp = (sparse.vstack([a for a, _ in mats], format="csr"), np.concatenate([b for _, b in mats]))
    return BlockLP(c=c, G=G, h=h, E=pad_columns(d.E, nv), f=d.f, coupling=cp)


@dataclass(frozen=True, eq=False)
class JointGuard:
    """The guard of the module docstring: ``ystar`` (n,) each point's own optimum, ``w`` (n,) its weight,
    ``shortfall`` s* (0.0 when <= 1e-9), ``floor`` (n,) the kept objective [output unit]; ``witness`` (n,) the
    floors at the stage-0b answer's realised worst shortfall (>= s* by at most the solver's tolerance), the fallback
    where the solver's s* leaves stage 1 no schedule."""

    ystar: np.ndarray
    w: np.ndarray
    shortfall: float
    floor: np.ndarray
    witness: np.ndarray


def joint_guard(d: JointData, coupling: Coupling, lazy: JointLazy, backend: Backend
                ) -> tuple[JointGuard | None, int]:
    """Stages 0a and 0b (module docstring); (None, iterations) where the rows leave no schedule."""
    n, _, m = d.G.shape
    own = JointLazy(dataclasses.replace(coupling, rows=None), n)
    s0, iters = _solve_lazy(lambda: _stage_lp(d, own.fn(m + 1), cap=False), own, m, backend)
    if s0.status == "infeasible":
        return None, iters
    lazy.active |= own.active  # the per-point rows the pointwise optima reach
    ystar = s0.x[:, m] * d.scale
    w = guard_weights(ystar)
    s_raw = s_wit = 0.0
    if np.any(w > 0):  # else every pointwise optimum is 0: nothing to give up
        s1, it1 = _solve_lazy(lambda: _shortfall_lp(d, lazy.fn(m + 2), ystar, w), lazy, m, backend)
        iters += it1
        if s1.status == "infeasible":
            return None, iters
        s_raw = max(float(s1.x[0, m + 1]), 0.0)
        realised = (ystar - s1.x[:, m] * d.scale) / np.where(w > 0, w, 1.0)
        s_wit = max(s_raw, float(np.max(realised[w > 0], initial=0.0)))
    floor = ystar - (s_raw * (1.0 + GUARD_REL) + GUARD_ABS) * w
    witness = ystar - (s_wit * (1.0 + GUARD_REL) + GUARD_ABS) * w
    return JointGuard(ystar=ystar, w=np.where(w > 0, w, 1.0), shortfall=0.0 if s_raw <= ZERO_SHORTFALL else s_raw,
                      floor=floor, witness=witness), iters


def _stage_on(d: JointData, lazy: JointLazy, backend: Backend, floor: np.ndarray) -> tuple[LPSolution, int]:
    """Stage 1 with every point's objective kept at ``floor``."""
    m = d.G.shape[2]
    return _solve_lazy(lambda: _stage_lp(d, lazy.fn(m + 1), cap=False, floor_pt=floor), lazy, m, backend)


def _solve_guarded(d: JointData, coupling: Coupling, lazy: JointLazy, backend: Backend) -> JointOutcome:
    """The maximising objectives with pair rows: the guard, then stage 1 and the tie-break on its floors."""
    n, _, m = d.G.shape
    g, iters = joint_guard(d, coupling, lazy, backend)
    if g is None:
        return _infeasible(n, m, iters, "infeasible")
    # Clarabel's reduced-accuracy stop is taken as it is (certified afterwards): its careful re-solve, rescaled,
    # stopped further from the HiGHS optimum on a random max-min-output case (1.2e-6 relative against 1e-8)
    s1, it1 = _stage_on(d, lazy, backend, g.floor)
    iters += it1
    if s1.status == "infeasible" and np.any(g.witness < g.floor):
        # the solver's s* sits below the stage-0b answer's own shortfall by its tolerance: use the answer's floors,
        # and report the shortfall they allow (the largest of the floors' own, never the solver's smaller s*)
        s_wit = float(np.max((g.ystar - g.witness) / g.w))
        s_wit = max((s_wit - GUARD_ABS) / (1.0 + GUARD_REL), 0.0)
        g = dataclasses.replace(g, floor=g.witness, shortfall=0.0 if s_wit <= ZERO_SHORTFALL else s_wit)
        s1, it1 = _stage_on(d, lazy, backend, g.floor)
        iters += it1
    for extra in FLOOR_LADDER:  # still none (the interior-point tolerance): floors lowered by 1e-9 .. 1e-7 w
        if s1.status != "infeasible":
            break
        floor = np.minimum(g.floor, g.witness) - extra * g.w
        s1, it1 = _stage_on(d, lazy, backend, floor)
        iters += it1
        if s1.status != "infeasible":
            s_fl = max((float(np.max((g.ystar - floor) / g.w)) - GUARD_ABS) / (1.0 + GUARD_REL), 0.0)
            g = dataclasses.replace(g, floor=floor, shortfall=0.0 if s_fl <= ZERO_SHORTFALL else s_fl)
    if s1.status == "infeasible":
        raise LPSolverError("the guarded stage found no schedule on the stage-0b floors")
    value = s1.x[:, m] * d.scale
    z1, zp1 = s1.z, lazy.point_duals(s1.zc)
    u, status, it2 = _tie_break(d, lazy, s1.x[:, :m], value, backend, g.floor)
    with np.errstate(invalid="ignore"):
        short = (g.ystar - value) / g.w
    idx = int(np.argmax(short)) if g.shortfall > 0.0 else None
    return JointOutcome("solved", u, value, z1, zp1, iters + it2, s1.solver_status if status else
                        "optimal-not-tie-broken", status, shortfall=g.shortfall, shortfall_index=idx)


def _pinned(d: JointData, u: np.ndarray, lazy: JointLazy | None) -> np.ndarray:
    """(n,) bool: the point's own rows active at the stage-1 answer (its limit rows, q-margin rows and held rows)
    span the command space, so its commands are the same on the whole optimal face (an interior-point answer
    lies inside the face: the rows active there are active on all of it)."""
    act = (1.0 - (d.G @ u[:, :, None])[:, :, 0]) <= 1e-6
    rows = [np.where(act[:, :, None], d.G, 0.0), d.E]
    if lazy is not None:
        rows.append(lazy.own_rows(u))
    stack = np.concatenate(rows, axis=1)
    norm = np.linalg.norm(stack, axis=2, keepdims=True)
    unit = np.where(norm > 0, stack / np.where(norm > 0, norm, 1.0), 0.0)
    w = np.linalg.eigvalsh(np.swapaxes(unit, 1, 2) @ unit)
    return w[:, 0] > 1e-9 * np.maximum(w[:, -1], 1e-300)


def take_points(d: JointData, sel: np.ndarray) -> JointData:
    """The data of the points ``sel``."""
    return JointData(G=d.G[sel], names=d.names, Y=d.Y[sel], scale=d.scale[sel], E=d.E[sel], f=d.f[sel],
                     surf=d.surf[sel], effort=d.effort[sel], cap=None if d.cap is None else d.cap[sel])


def _tie_lp(d: JointData, lazy: JointLazy | None, sel: np.ndarray, u: np.ndarray, value: np.ndarray,
            rel: float, floor: np.ndarray | None = None) -> BlockLP:
    """Stage 2 on the points ``sel``: their own rows (grid rows, active per-point rows) dense, the pair rows with
    the other points' commands as constants, the total (coupled) or per-point floor on their objective; ``floor``
    (n,): the guard's per-point floors, kept too."""
    m = d.G.shape[2]
    sub = take_points(d, sel)
    if lazy is None:
        return _stage_lp(sub, None, cap=False, floor_pt=floor_values(value[sel], sub.scale, rel), epi=sub.surf)
    sub = dataclasses.replace(sub, G=np.concatenate([sub.G, lazy.own_rows(None, sel)], axis=1))  # active rows
    nv = m + 1 + d.surf.shape[1]
    tot = float(np.sum(value[sel]))
    ft = float(floor_values(np.array([tot]), np.array([float(d.scale[0]) * sel.size]), rel)[0])
    fixed = lazy.pair.fixed_rows(sel, u, nv) if lazy.pair is not None else None
    return _stage_lp(sub, fixed, cap=False, floor_total=ft, epi=sub.surf, floor_pt=None if floor is None else floor[sel])


def _tie_break(d: JointData, lazy: JointLazy | None, u1: np.ndarray, value: np.ndarray, backend: Backend,
               floor: np.ndarray | None = None) -> tuple[np.ndarray, bool, int]:
    """Stage 2 of the maximising objectives at the points not pinned by their own active rows (the others keep
    their commands, constants in the coupling rows): the least total sum |delta_s| over every surface with the
    selected points' total objective kept within 1e-9 relative (per point when nothing couples them)."""
    m = d.G.shape[2]
    sel = np.flatnonzero(~_pinned(d, u1, lazy))
    u = np.array(u1, copy=True)
    if sel.size == 0:
        return u, True, 0
    iters = 0
    for rel in FLOOR_LADDER:
        try:
            while True:
                s2 = solve_block_lp(_tie_lp(d, lazy, sel, u, value, rel, floor), backend)
                iters += s2.iterations
                if s2.status != "solved":
                    break
                trial = u.copy()
                trial[sel] = s2.x[:, :m]
                if lazy is None or not lazy.update(trial):
                    return trial, True, iters
        except LPSolverError:
            continue
    return u, False, iters


def reached(value: np.ndarray, cap: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """min-effort: the stage-1 value reaches the target, to 1e-9 of it or 1e-8 of the (uniform) objective scale
    per rad (the joint LP's tolerance is on the scaled sum, so a small target at low q sees the solver's
    absolute error)."""
    return value >= cap - np.maximum(1e-9 * np.abs(cap), 1e-8 * scale)


def max_min_unbounded(G: np.ndarray, Y: np.ndarray, E: np.ndarray) -> np.ndarray:
    """(n,) bool: max over the limits of min_r Y_r u has no finite value: some direction d of the recession
    cone (G d = 0, E d = 0; two-sided limits) has Y_r d > 0 for every r (an LP on the null space)."""
    from scipy.optimize import linprog  # here only: a rare check, and scipy.optimize costs ~0.3 s to import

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
    n, _, m = G.shape
    cp = rows.matrix(n, m + 1) if rows is not None and rows.m else None
    sol = solve_block_lp(phase_one_lp(G, E, f, cp), backend)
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
