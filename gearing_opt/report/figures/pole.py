"""Ratios such as a gearing delta_s / delta_reference have a pole where the reference passes through zero:
a straight line drawn across it (e.g. from -2.8 to +1.5) is no schedule value, so figures break it there."""

from __future__ import annotations

import numpy as np

__all__ = ["broken_at_pole"]


def broken_at_pole(x: np.ndarray, y: np.ndarray, reference: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) without the points where any of the three is NaN, and with a NaN inserted between neighbours
    where ``reference`` (the ratio's denominator) changes sign or is zero, so a plotted line breaks there."""
    x, y, ref = (np.asarray(a, float) for a in (x, y, reference))
    ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(ref)
    x, y, ref = x[ok], y[ok], ref[ok]
    if x.size > 1:
        cross = np.flatnonzero((np.sign(ref[:-1]) != np.sign(ref[1:])) | (ref[:-1] == 0) | (ref[1:] == 0)) + 1
        x, y = np.insert(x, cross, np.nan), np.insert(y, cross, np.nan)
    return x, y
