"""The aerodynamic derivative set of the typical section.

Conventions (``docs/physics.md``): all derivatives per radian; ``beta`` is the trailing-edge
surface deflection (trailing edge down positive), ``gamma`` the leading-edge surface deflection
(leading edge down, i.e. nose droop, positive); ``alpha`` from the zero-lift line, nose up positive.
Pitching moments about the quarter chord, nose up positive. Hinge-moment coefficients are about each
surface's own hinge, on ``q * s * c_f**2`` with ``c_f`` that surface's chord, positive when the
moment tends to increase that surface's positive deflection.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

__all__ = ["Derivatives", "AERO_FIELDS", "HINGE_FIELDS", "DERIVATIVE_FIELDS", "from_slopes"]

AERO_FIELDS: tuple[str, ...] = ("cl_alpha", "cl_beta", "cm_beta", "cl_gamma", "cm_gamma", "cm_alpha")
HINGE_FIELDS: tuple[str, ...] = (
    "ch_te_alpha",
    "ch_te_beta",
    "ch_te_gamma",
    "ch_le_alpha",
    "ch_le_beta",
    "ch_le_gamma",
)
DERIVATIVE_FIELDS: tuple[str, ...] = AERO_FIELDS + HINGE_FIELDS


@dataclass(frozen=True)
class Derivatives:
    """Lift, moment and hinge-moment derivatives of the section [1/rad].

    Parameters
    ----------
    cl_alpha, cl_beta, cl_gamma : float
        Lift-coefficient slopes with pitch, TE and LE deflection [1/rad].
    cm_beta, cm_gamma : float
        Quarter-chord moment-coefficient slopes with TE and LE deflection [1/rad].
    cm_alpha : float
        Quarter-chord moment slope with pitch [1/rad]; 0 for a symmetric section about its
        aerodynamic centre.
    ch_te_alpha, ch_te_beta, ch_te_gamma : float
        TE hinge-moment coefficient slopes [1/rad] (on ``q s c_te^2``). NaN where unknown.
    ch_le_alpha, ch_le_beta, ch_le_gamma : float
        LE hinge-moment coefficient slopes [1/rad] (on ``q s c_le^2``). NaN where unknown.
    source : str
        Where the lift and moment derivatives came from (``paper-numerical``, ``panel``, ...).
    hinge_source : str
        Where the hinge-moment coefficients came from.

    References
    ----------
    Platanitis & Strganac, Eqs. (2a), (2b) and Table 2.
    """

    cl_alpha: float
    cl_beta: float
    cm_beta: float
    cl_gamma: float
    cm_gamma: float
    cm_alpha: float = 0.0
    ch_te_alpha: float = math.nan
    ch_te_beta: float = math.nan
    ch_te_gamma: float = math.nan
    ch_le_alpha: float = math.nan
    ch_le_beta: float = math.nan
    ch_le_gamma: float = math.nan
    source: str = "unknown"
    hinge_source: str = "none"

    def __post_init__(self) -> None:
        for name in DERIVATIVE_FIELDS:
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                raise TypeError(f"Derivatives.{name} must be a real number, got {value!r}")
            if math.isinf(value) or (name in AERO_FIELDS and math.isnan(value)):
                raise ValueError(f"Derivatives.{name} must be finite, got {value!r}")
            object.__setattr__(self, name, float(value))

    @property
    def has_hinge(self) -> bool:
        """True when all six hinge-moment coefficients are known."""
        return not any(math.isnan(getattr(self, n)) for n in HINGE_FIELDS)

    def replace(self, **changes: float | str) -> "Derivatives":
        """A copy with some fields changed (``dataclasses.replace``)."""
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]

    def with_hinge(self, hinge: "Derivatives", hinge_source: str | None = None) -> "Derivatives":
        """A copy whose six hinge coefficients are taken from ``hinge``."""
        values = {n: getattr(hinge, n) for n in HINGE_FIELDS}
        return dataclasses.replace(
            self, **values, hinge_source=hinge_source or hinge.hinge_source
        )

    def as_dict(self) -> dict[str, float | str]:
        """Plain dictionary (for JSON output)."""
        return dataclasses.asdict(self)


def from_slopes(slopes: dict[str, dict[str, float]], source: str, hinge_source: str) -> Derivatives:
    """The set with ``slopes[angle][coefficient]`` as field ``coefficient_angle`` (``slopes["beta"]["ch_te"]`` is
    ``ch_te_beta``); fields without a slope keep their defaults."""
    values = {n: slopes[a][c] for n in DERIVATIVE_FIELDS for c, a in [n.rsplit("_", 1)] if c in slopes[a]}
    return Derivatives(**values, source=source, hinge_source=hinge_source)
