"""Conversions between airspeed U [m/s], dynamic pressure q [Pa] and lambda = q S c / k_alpha [-].

References
----------
Platanitis & Strganac, Eq. (6): lambda = q S c / k_alpha, with S = c s.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from ..files.spec import Section

__all__ = [
    "dynamic_pressure",
    "velocity_from_dynamic_pressure",
    "lambda_from_dynamic_pressure",
    "dynamic_pressure_from_lambda",
    "lambda_from_velocity",
    "velocity_from_lambda",
    "check_lambda",
]


def dynamic_pressure(section: "Section", velocity: ArrayLike) -> np.ndarray:
    """q = rho U^2 / 2 [Pa] for airspeed ``velocity`` [m/s]."""
    return 0.5 * section.air_density * np.asarray(velocity, dtype=float) ** 2


def velocity_from_dynamic_pressure(section: "Section", q: ArrayLike) -> np.ndarray:
    """U = sqrt(2 q / rho) [m/s]; q must be >= 0 [Pa]."""
    q = np.asarray(q, dtype=float)
    if np.any(q < 0):
        raise ValueError(f"dynamic pressure must be >= 0 Pa, got {q.min():g}")
    return np.sqrt(2.0 * q / section.air_density)


def lambda_from_dynamic_pressure(section: "Section", q: ArrayLike) -> np.ndarray:
    """lambda = q S c / k_alpha [-] (Eq. 6)."""
    return np.asarray(q, dtype=float) * section.area * section.chord / section.k_alpha


def dynamic_pressure_from_lambda(section: "Section", lam: ArrayLike) -> np.ndarray:
    """q = lambda k_alpha / (S c) [Pa]."""
    return np.asarray(lam, dtype=float) * section.k_alpha / (section.area * section.chord)


def lambda_from_velocity(section: "Section", velocity: ArrayLike) -> np.ndarray:
    """lambda at airspeed ``velocity`` [m/s]."""
    return lambda_from_dynamic_pressure(section, dynamic_pressure(section, velocity))


def velocity_from_lambda(section: "Section", lam: ArrayLike) -> np.ndarray:
    """Airspeed [m/s] at nondimensional dynamic pressure ``lam`` >= 0."""
    return velocity_from_dynamic_pressure(section, dynamic_pressure_from_lambda(section, lam))


def check_lambda(lam: ArrayLike) -> None:
    """Raise ``ValueError`` unless every lambda is finite and >= 0 (a dynamic pressure)."""
    arr = np.asarray(lam, dtype=float)
    if arr.size and not (np.all(np.isfinite(arr)) and np.all(arr >= 0)):
        bad = arr[~(np.isfinite(arr) & (arr >= 0))].flat[0]
        raise ValueError(f"lambda must be finite and >= 0 (a dynamic pressure), got {bad:g}")
