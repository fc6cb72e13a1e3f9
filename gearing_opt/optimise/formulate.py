"""Pieces of the LPs shared by the optimisers: the objective scale and the tie-break floor.

Objectives are scaled per point by the size of their map so that all points are solved to the same relative
accuracy. The tie-break stage keeps the objective within :data:`FLOOR_REL` (relative) of its optimum
(:func:`floor_values`; retried along :data:`FLOOR_LADDER`) and minimises the sum of ``|delta|``, so the
reported optimum is unique (contract: "the one with the smallest |beta| + |gamma|").
"""

from __future__ import annotations

import numpy as np

__all__ = ["objective_scale", "floor_values", "FLOOR_REL", "FLOOR_LADDER"]

#: stage 2 keeps the stage-1 objective within this relative distance of its optimum; where the
#: solver cannot close the gap on that thin slab it is retried with the looser ones that follow
FLOOR_REL = 1e-9
FLOOR_LADDER = (1e-9, 1e-8, 1e-7)


def objective_scale(lift: np.ndarray, uniform: bool = False) -> np.ndarray:
    """Per-point scale of the lift objective [N/rad] (the largest |coef|; 1 where it is 0)."""
    s = np.max(np.abs(lift.reshape(lift.shape[0], -1)), axis=1)
    s = np.where(s > 0, s, 1.0)
    return np.full_like(s, s.max()) if uniform and s.size else s


def floor_values(best: np.ndarray, scale: np.ndarray, rel: float = FLOOR_REL) -> np.ndarray:
    """The stage-2 floor on an objective that reached ``best``: best - rel max(|best|, 1e-6 scale)."""
    return best - rel * np.maximum(np.abs(best), 1e-6 * scale)

