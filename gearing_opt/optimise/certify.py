"""Certification of optimiser output: :func:`certify_outputs` re-evaluates returned commands by the system's own
solve and raises :class:`CertificationError` unless every limit holds to
:data:`~gearing_opt.optimise.limits.CHECK_TOL` (relative to its bound)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .limits import CHECK_TOL

if TYPE_CHECKING:
    from collections.abc import Sequence

    from ..system.limits import OutputLimit
    from ..system.linear import LinearAeroelasticSystem

__all__ = ["CertificationError", "certify_outputs"]


class CertificationError(RuntimeError):
    """A returned point violates a limit (a solver failure, never silently passed on)."""


def certify_outputs(system: "LinearAeroelasticSystem", q: np.ndarray, y: np.ndarray,
                    limits: "Sequence[OutputLimit]", what: str = "the LP's point") -> None:
    """Raise :class:`CertificationError` where an output ``y`` (n, p) of ``system`` at pressures ``q`` [Pa]
    breaks its limit by more than :data:`CHECK_TOL` (relative); ``what`` names the point in the message."""
    for lim in limits:
        v = np.abs(y[:, system.find_output(lim.output)])
        bad = np.flatnonzero(v > lim.bound * (1.0 + CHECK_TOL))
        if bad.size:
            i = bad[0]
            raise CertificationError(f"{what} at q = {q[i]:.6g} Pa violates the limit on {lim.output!r}: "
                                     f"|y| = {v[i]:.9g} > {lim.bound:.9g} (relative tolerance {CHECK_TOL:g})")

