"""The continuity guard: a coupled schedule never sacrifices single points for the sum.

With coupling rows (deflection rates, limits between grid points) the schedule is one LP. Maximising the sum
of the per-point objectives alone may give up most of the lift at one or two points. The guard solves it in
two stages (docs/schedule.md, "The continuity guard"):

- ``L*_i``: each point's own optimum without the coupling rows (its grid-point and q_margin rows kept);
- stage 1: minimise ``s`` subject to every row and ``L_i >= L*_i - s w_i`` at every point, with
  ``w_i = max(|L*_i|, 1e-6 max_j |L*_j|)``: ``s*`` is the smallest worst relative shortfall;
- stage 2: the sum objective with ``L_i >= L*_i - (s* (1 + GUARD_REL) + GUARD_ABS) w_i``.

It works on any maximising :class:`~gearing_opt.optimise.lp.BlockLP` whose per-point objective is
``-c_i @ x_i = L_i / scale`` (``lift_lp``: the lift; ``robust_lp``: the worst scenario's lift) with a uniform
scale (the coupled LPs use one: ``objective_scale(uniform=True)``), so relative shortfalls are unit-free.
Stage 1 adds one variable ``s_i`` per point, the chain rows ``s_{i+1} <= s_i`` and ``s_{n-1} >= 0``, and
minimises ``s_0`` (so ``s_0 = max_i`` of the shortfall). Coupling rows are generated lazily in both stages
(:class:`~gearing_opt.optimise.continuity.LazyCoupling`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import sparse

from .continuity import LazyCoupling
from .lp import Backend, BlockLP, LPSolution, solve_block_lp

__all__ = ["GUARD_REL", "GUARD_ABS", "ZERO_SHORTFALL", "WEIGHT_FLOOR", "Guard", "guard_weights", "shortfall_lp",
           "floored_lp", "solve_lazy", "solve_guarded", "realised_shortfall", "shortfall_of"]

#: stage 2 keeps every point within s* (1 + GUARD_REL) + GUARD_ABS of its pointwise optimum (relative)
GUARD_REL = 1e-6
GUARD_ABS = 1e-9
#: s* at or below this: the coupling costs nothing (every point at its pointwise optimum)
ZERO_SHORTFALL = 1e-9
#: a point's weight is at least this fraction of the largest pointwise optimum
WEIGHT_FLOOR = 1e-6


@dataclass(frozen=True)
class Guard:
    """Stage 1's outcome: pointwise optima ``lstar`` and weights ``w`` (scaled objective units, (n,)), the
    smallest worst relative shortfall ``s`` [-] (clipped at 0) and the stage-2 solution ``sol``."""

    lstar: np.ndarray
    w: np.ndarray
    s: float
    sol: LPSolution


def guard_weights(lstar: np.ndarray) -> np.ndarray:
    """``w_i = max(|L*_i|, 1e-6 max_j |L*_j|)``."""
    a = np.abs(lstar)
    return np.maximum(a, WEIGHT_FLOOR * float(np.max(a, initial=0.0)))


def _objective_value(lp: BlockLP, x: np.ndarray) -> np.ndarray:
    """Per point ``L_i / scale = -c_i @ x_i``."""
    return -np.einsum("ni,ni->n", lp.c, x[:, :lp.c.shape[1]])


def _widen(cmat: sparse.spmatrix, n: int, nv: int) -> sparse.csr_matrix:
    """Coupling rows on ``nv`` variables per point re-indexed for ``nv + 1`` (the new variable last)."""
    c = sparse.coo_matrix(cmat)
    col = (c.col // nv) * (nv + 1) + c.col % nv
    return sparse.csr_matrix((c.data, (c.row, col)), shape=(c.shape[0], n * (nv + 1)))


def _chain(n: int, nv1: int) -> tuple[sparse.csr_matrix, np.ndarray]:
    """``s_{i+1} - s_i <= 0`` (i < n-1) and ``-s_{n-1} <= 0``; ``s`` is the last of ``nv1`` variables."""
    r = np.arange(n - 1)
    last = nv1 - 1
    rows = np.concatenate([r, r, [n - 1]])
    cols = np.concatenate([(r + 1) * nv1 + last, r * nv1 + last, [(n - 1) * nv1 + last]])
    vals = np.concatenate([np.ones(n - 1), -np.ones(n - 1), [-1.0]])
    return sparse.csr_matrix((vals, (rows, cols)), shape=(n, n * nv1)), np.zeros(n)


def _pad1(a: np.ndarray) -> np.ndarray:
    """``a`` with one zero column more on its last axis."""
    return np.concatenate([a, np.zeros(a.shape[:-1] + (1,))], axis=-1)


def shortfall_lp(lp: BlockLP, lstar: np.ndarray, w: np.ndarray) -> BlockLP:
    """Stage 1: minimise ``s`` with ``-c_i @ x_i >= L*_i - s w_i`` at every point, all of ``lp``'s rows kept.

    Variables ``(x, s)`` (nv + 1); the guard row follows ``lp``'s inequality rows."""
    n, nv, mi, me = lp.shape
    row = np.concatenate([lp.c, -w[:, None]], axis=1)[:, None, :]
    G = np.concatenate([_pad1(lp.G), row], axis=1)
    h = np.concatenate([lp.h, -lstar[:, None]], axis=1)
    c = np.zeros((n, nv + 1))
    c[0, nv] = 1.0
    chain, d = _chain(n, nv + 1)
    if lp.coupling is not None:
        chain = sparse.vstack([_widen(lp.coupling[0], n, nv), chain], format="csr")
        d = np.concatenate([np.asarray(lp.coupling[1], float), d])
    return BlockLP(c=c, G=G, h=h, E=_pad1(lp.E), f=lp.f, coupling=(chain, d))


def floored_lp(lp: BlockLP, lstar: np.ndarray, w: np.ndarray, s: float, maps: np.ndarray | None = None
               ) -> BlockLP:
    """Stage 2: ``lp`` with ``-c_i @ x_i >= L*_i - (s (1 + GUARD_REL) + GUARD_ABS) w_i`` after its rows; with
    ``maps`` (n, k, nv) each ``maps[i, j] @ x_i`` is floored instead (robust: every scenario's lift, so the
    worst lift itself holds the floor, not only its epigraph variable)."""
    floor = lstar - (s * (1.0 + GUARD_REL) + GUARD_ABS) * w
    rows = lp.c[:, None, :] if maps is None else -maps
    return dataclasses.replace(lp, G=np.concatenate([lp.G, rows], axis=1),
                               h=np.concatenate([lp.h, np.repeat(-floor[:, None], rows.shape[1], axis=1)], axis=1))


def solve_lazy(make: Callable[[], BlockLP], lz: LazyCoupling | None, backend: Backend,
               retry_almost: bool = False) -> LPSolution:
    """Solve ``make()``, adding the coupling rows its commands (the first two variables) violate until none
    is (``make`` reads the active rows each call); iterations and solver time summed over the rounds."""
    iters, t = 0, 0.0
    while True:
        sol = solve_block_lp(make(), backend, retry_almost)
        iters, t = iters + sol.iterations, t + sol.solve_time
        if lz is None or sol.status == "infeasible" or not lz.update(sol.x[:, :2]):
            return dataclasses.replace(sol, iterations=iters, solve_time=t)


def solve_guarded(make: Callable[[], BlockLP], lz: LazyCoupling, backend: Backend,
                  value: Callable[[np.ndarray], np.ndarray] | None = None,
                  maps: np.ndarray | None = None) -> Guard | LPSolution:
    """The two guarded stages of the coupled LP ``make()`` (coupling rows from ``lz``).

    ``value(u)``: the per-point objective [scaled units] at commands ``u`` (n, 2), exact where the LP's
    objective is an epigraph variable (robust: the worst scenario's lift; default ``-c_i @ x_i``), so L*_i is
    the value the pointwise solution reaches, not the solver's lower bound on it; ``maps``: the rows floored
    in stage 2 (:func:`floored_lp`).

    Returns a :class:`Guard` (its ``sol`` is stage 2's solution, iterations and time summed over the three
    solves), or the infeasible :class:`LPSolution` where the coupled rows admit no schedule."""
    pw = solve_block_lp(dataclasses.replace(make(), coupling=None), backend)
    if pw.status == "infeasible":
        return pw
    lstar = _objective_value(make(), pw.x) if value is None else value(pw.x[:, :2])
    w = guard_weights(lstar)
    if not np.any(w > 0):  # every pointwise optimum is 0: nothing to give up
        s = 0.0
        s1 = pw
    else:
        s1 = solve_lazy(lambda: shortfall_lp(make(), lstar, w), lz, backend)
        if s1.status == "infeasible":
            return s1
        got = _objective_value(make(), s1.x) if value is None else value(s1.x[:, :2])
        s = max(0.0, float(np.max(realised_shortfall(lstar, w, got))))
    s2 = solve_lazy(lambda: floored_lp(make(), lstar, w, s, maps), lz, backend, retry_almost=True)
    s2 = dataclasses.replace(s2, iterations=pw.iterations + s1.iterations + s2.iterations,
                             solve_time=pw.solve_time + s1.solve_time + s2.solve_time)
    return s2 if s2.status == "infeasible" else Guard(lstar=lstar, w=w, s=s, sol=s2)


def realised_shortfall(lstar: np.ndarray, w: np.ndarray, value: np.ndarray) -> np.ndarray:
    """Per point ``(L*_i - L_i) / w_i`` (0 where ``w_i`` is 0) [-]."""
    return np.where(w > 0, (lstar - value) / np.where(w > 0, w, 1.0), 0.0)


def shortfall_of(guard: Guard | None, value: np.ndarray) -> tuple[float, int | None]:
    """(s*, index of the point with the largest relative shortfall of the final objective values ``value``
    (scaled units), or None where s* <= :data:`ZERO_SHORTFALL`); (0, None) without a guard (no coupling)."""
    if guard is None or guard.s <= ZERO_SHORTFALL:
        return 0.0, None
    return guard.s, int(np.argmax(realised_shortfall(guard.lstar, guard.w, value)))
