"""The two per-deflection ratios of the outputs (contract.md, "Outputs"), written once for the schedule and
both baseline paths.

``L_beta_N_per_deg = lift / beta_deg`` and ``L_eff = C_L / (C_l_beta beta + C_l_gamma gamma)`` (the flexible
over the rigid wing at the same actual deflections, paper Eq. 15 generalised); NaN where undefined.
"""

from __future__ import annotations

import numpy as np

from ..aero.derivatives import Derivatives

__all__ = ["lift_ratios"]


def lift_ratios(d: Derivatives, beta: np.ndarray, gamma: np.ndarray, cl: np.ndarray, lift: np.ndarray, *,
                beta_at_rest: float = 0.0, rigid_rel_tol: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """``(L_beta_N_per_deg, L_eff)`` for actual deflections [rad], C_L [-] and lift [N].

    L_beta is NaN where ``|beta| <= beta_at_rest`` [rad]; L_eff is NaN where the rigid lift
    ``|C_l_beta beta + C_l_gamma gamma| <= rigid_rel_tol (|C_l_beta beta| + |C_l_gamma gamma|)``.
    """
    beta, gamma = np.asarray(beta, dtype=float), np.asarray(gamma, dtype=float)
    rigid_cl = d.cl_beta * beta + d.cl_gamma * gamma
    rigid_scale = np.abs(d.cl_beta * beta) + np.abs(d.cl_gamma * gamma)
    with np.errstate(divide="ignore", invalid="ignore"):
        lbeta = np.where(np.abs(beta) > beta_at_rest, lift / np.degrees(beta), np.nan)
        leff = np.where(np.abs(rigid_cl) > rigid_rel_tol * rigid_scale, cl / rigid_cl, np.nan)
    return lbeta, leff
