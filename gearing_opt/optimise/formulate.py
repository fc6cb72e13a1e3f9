"""Pieces of the LPs shared by the optimisers: normalised limit rows, the objective scale and the tie-break floor.

Every limit is a pair of rows ``+-coef/bound @ u <= 1`` (normalised so each row's bound is 1). Objectives are
scaled per point by the size of their map so that all points are solved to the same relative accuracy. The
tie-break stage keeps the objective within :data:`FLOOR_REL` (relative) of its optimum
(:func:`floor_values`; retried along :data:`FLOOR_LADDER`) and minimises the sum of ``|delta|``, so the
reported optimum is unique (contract: "the one with the smallest |beta| + |gamma|").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .limits import LimitRow

__all__ = ["LimitBlock", "limit_block", "objective_scale", "floor_values", "FLOOR_REL", "FLOOR_LADDER"]

#: stage 2 keeps the stage-1 objective within this relative distance of its optimum; where the
#: solver cannot close the gap on that thin slab it is retried with the looser ones that follow
FLOOR_REL = 1e-9
FLOOR_LADDER = (1e-9, 1e-8, 1e-7)


@dataclass(frozen=True)
class LimitBlock:
    """The limit rows of all points: ``G u <= 1``.

    Attributes
    ----------
    G : ndarray (n, 2 R, 2)     rows ``+coef/bound`` then ``-coef/bound`` for each limit, interleaved
    names : tuple[str, ...]     the limit name of each row (length 2 R)
    bounds : ndarray (n, 2 R)   each row's bound in the limit's unit
    """

    G: np.ndarray
    names: tuple[str, ...]
    bounds: np.ndarray

    @property
    def m(self) -> int:
        return self.G.shape[1]


def limit_block(rows: list[LimitRow], n: int) -> LimitBlock:
    """Stack limit rows into normalised inequality blocks (both signs of each limit)."""
    if not rows:
        return LimitBlock(G=np.zeros((n, 0, 2)), names=(), bounds=np.zeros((n, 0)))
    blocks, names, bounds = [], [], []
    for row in rows:
        a = row.coef / row.bound[:, None]
        blocks += [a, -a]
        names += [row.name, row.name]
        bounds += [row.bound, row.bound]
    return LimitBlock(G=np.stack(blocks, axis=1), names=tuple(names), bounds=np.stack(bounds, axis=1))


def objective_scale(lift: np.ndarray, uniform: bool = False) -> np.ndarray:
    """Per-point scale of the lift objective [N/rad] (the largest |coef|; 1 where it is 0)."""
    s = np.max(np.abs(lift.reshape(lift.shape[0], -1)), axis=1)
    s = np.where(s > 0, s, 1.0)
    return np.full_like(s, s.max()) if uniform and s.size else s


def floor_values(best: np.ndarray, scale: np.ndarray, rel: float = FLOOR_REL) -> np.ndarray:
    """The stage-2 floor on an objective that reached ``best``: best - rel max(|best|, 1e-6 scale)."""
    return best - rel * np.maximum(np.abs(best), 1e-6 * scale)

