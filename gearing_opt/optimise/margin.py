"""Which schedule points lie inside the divergence margin (one rule for every optimiser and check)."""

from __future__ import annotations

import numpy as np

__all__ = ["included_points", "MIN_MARGIN"]

#: points closer than this (relative) to the compliant divergence pressure are always excluded, whatever
#: ``divergence_margin`` says: the static system is singular to working precision there (a response
#: amplified 1e4-fold and an LP too ill-conditioned to name its binding limits)
MIN_MARGIN = 1e-4


def included_points(lam: np.ndarray, lam_div_eff: float, margin: float) -> np.ndarray:
    """Mask of the points inside the divergence margin: lambda <= (1 - max(margin, MIN_MARGIN)) lambda_DIV,eff."""
    if not np.isfinite(lam_div_eff):
        return np.ones(np.shape(lam), dtype=bool)
    return np.asarray(lam) <= (1.0 - max(margin, MIN_MARGIN)) * lam_div_eff
