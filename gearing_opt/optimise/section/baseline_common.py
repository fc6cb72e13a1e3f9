"""What the linear (:mod:`~gearing_opt.optimise.section.baselines`) and nonlinear-lift
(:mod:`~gearing_opt.optimise.section.baselines_nonlinear`) baselines share: the cap's name, the choice of the
stick direction, and the columns of ``baselines.csv`` from the chosen response.

A fixed-gearing baseline flies ``beta = stick * b``, ``gamma = r beta`` with ``b >= 0`` the largest TE
magnitude the limits allow in that direction and ``stick = +1`` (TE down) or ``-1`` (both deflections
reversed), whichever gives the larger lift, as the schedule may (ties: +1). Deflections at or below
:data:`~gearing_opt.optimise.ratios.DEFLECTION_NOISE` are reported as 0.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...aero.derivatives import Derivatives
from ..ratios import control_power_per_deg, lift_ratios, snap_deflection

__all__ = ["CAP_NAME", "STICK_COLUMN", "choose_stick", "baseline_columns"]

#: the limiting_constraint name when the cap [schedule] te_deflection_deg binds
CAP_NAME = "schedule_te_deflection"
#: the extra baselines.csv column: +1 TE down (as the paper's Fig. 3), -1 stick reversed
STICK_COLUMN = "stick"


def choose_stick(lift_up: np.ndarray, lift_down: np.ndarray, rel_tol: float = 1e-12) -> np.ndarray:
    """+1.0 where the TE-down lift [N] is at least the reversed-stick one (within ``rel_tol`` of their
    magnitudes, so a symmetric model keeps +1 at reversal), else -1.0; NaN where both are NaN."""
    up = np.where(np.isfinite(lift_up), lift_up, -np.inf)
    down = np.where(np.isfinite(lift_down), lift_down, -np.inf)
    tol = rel_tol * (np.abs(np.where(np.isfinite(up), up, 0.0)) + np.abs(np.where(np.isfinite(down), down, 0.0)))
    with np.errstate(invalid="ignore"):
        out = np.where(down > up + tol, -1.0, 1.0)
    return np.where(np.isfinite(lift_up) | np.isfinite(lift_down), out, np.nan)


def baseline_columns(d: Derivatives, beta: np.ndarray, gamma: np.ndarray, cl: np.ndarray, lift: np.ndarray,
                     stick: np.ndarray, travel: float, ok: np.ndarray | None = None) -> dict[str, Any]:
    """The numeric columns of ``baselines.csv`` (degrees in ``*_deg``) from the actual deflections [rad], C_L [-]
    and lift [N] at the chosen stick, NaN where ``ok`` is False; ``limiting_constraint`` is added by the caller.
    ``travel`` [rad]: the full-stick TE travel of the control power (:func:`~gearing_opt.optimise.ratios.full_stick_travel`)."""
    n = np.asarray(lift).shape[0]
    ok = np.ones(n, dtype=bool) if ok is None else np.asarray(ok, dtype=bool)
    beta, gamma = snap_deflection(beta), snap_deflection(gamma)
    lbeta, leff = lift_ratios(d, beta, gamma, cl, lift)
    cp = np.where(np.isfinite(beta), control_power_per_deg(lift, travel), np.nan)

    def keep(x: np.ndarray) -> np.ndarray:
        return np.where(ok, x, np.nan)

    return {"beta_deg": keep(np.degrees(beta)), "gamma_deg": keep(np.degrees(gamma)), "lift_N": keep(lift),
            "L_beta_N_per_deg": keep(lbeta), "L_eff": keep(leff), STICK_COLUMN: keep(stick),
            "control_power_N_per_deg": keep(cp)}
