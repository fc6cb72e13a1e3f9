"""The per-deflection ratios of the outputs (contract.md, "Outputs"), written once for the schedule and
both baseline paths.

- ``L_beta_N_per_deg = lift / beta_deg``: the paper's control power (Fig. 3); negative past reversal.
- ``L_eff = C_L / (C_l_beta beta + C_l_gamma gamma)``: the flexible over the rigid wing at the same actual
  deflections (paper Eqs. 15, 18 generalised); negative past reversal.
- ``control_power_N_per_deg = lift / T_deg``: the lift at full stick within all limits per degree of the
  full-stick TE travel ``T`` (:func:`full_stick_travel`: ``[schedule] te_deflection_deg``, else
  ``[limits] te_deflection_deg``, else ``[limits] te_command_deg``), one reference for every curve
  (schedule and baselines): lift per degree of stick travel. A gearing whose other limits stop its TE
  short of full deflection is not rewarded for the smaller |beta| (lift / |beta| was), and the schedule
  does not spike where its beta passes through 0. Positive when the lift is positive, whichever way the
  TE points; NaN when no TE travel is given.
- ``stick = sign(C_l_beta beta + C_l_gamma gamma)`` (+1 or -1): whether the deflections command upward
  lift on the rigid wing (+1) or the reversed sense, where the wing's twist carries the lift (-1).
- ``L_eff_stick = C_L / |C_l_beta beta + C_l_gamma gamma| = stick * L_eff``: the lift effectiveness
  against the stick direction; a flipped TE that still lifts upward is not drawn as a reversal.

NaN where a ratio is undefined (the TE at rest, a vanishing rigid lift). In ``schedule.csv`` ``r``, ``L_eff`` and
``L_eff_stick`` are also NaN where the reference (TE) deflection is ill-conditioned as a denominator,
``|beta| < REFERENCE_FRACTION x`` the full-stick TE travel (:func:`reference_threshold`): there the schedule is
read as its commands per unit stick (``beta_cmd_deg``, ``gamma_cmd_deg``), not as a ratio.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from typing import TYPE_CHECKING

from ..aero.derivatives import Derivatives

if TYPE_CHECKING:
    from ..files.spec import Problem

__all__ = ["lift_ratios", "control_power_per_deg", "full_stick_travel", "stick_direction", "lift_effectiveness_stick",
           "snap_deflection", "DEFLECTION_NOISE", "REFERENCE_FRACTION", "reference_threshold"]

#: deflections [rad] at or below this are solver noise and are reported as exactly 0 (contract additions)
DEFLECTION_NOISE = 1e-10


def snap_deflection(x: ArrayLike) -> np.ndarray:
    """``x`` [rad] with the magnitudes at or below :data:`DEFLECTION_NOISE` set to exactly 0 (NaN kept)."""
    a = np.asarray(x, dtype=float)
    return np.where(np.abs(a) <= DEFLECTION_NOISE, 0.0, a)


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


def full_stick_travel(problem: "Problem") -> float:
    """The full-stick TE travel [rad] every control-power curve divides by: ``[schedule] te_deflection_deg``
    where given, else ``[limits] te_deflection_deg``, else ``[limits] te_command_deg``; NaN when none is."""
    for v in (problem.schedule.te_deflection, problem.limits.te_deflection, problem.limits.te_command):
        if v is not None and v > 0:
            return float(v)
    return math.nan


#: the reference (TE) deflection below which r, L_eff and L_eff_stick are not tabulated or drawn, as a fraction
#: of the full-stick TE travel: ratios over a TE passing through zero jump where the schedule does not
REFERENCE_FRACTION = 0.1


def reference_threshold(problem: "Problem", at_rest: float) -> float:
    """|beta| [rad] below which the schedule's ratios r, L_eff, L_eff_stick are NaN: ``REFERENCE_FRACTION`` x
    :func:`full_stick_travel`, at least ``at_rest`` [rad] (also when no TE travel is given)."""
    travel = full_stick_travel(problem)
    return max(at_rest, REFERENCE_FRACTION * travel) if math.isfinite(travel) else at_rest


def control_power_per_deg(lift: ArrayLike, travel: float) -> np.ndarray:
    """Control power [N/deg]: lift [N] at full stick over the full-stick TE travel ``travel`` [rad] in
    degrees (:func:`full_stick_travel`, the same for every curve); positive when the lift is positive;
    NaN where the lift is not finite or no travel is given."""
    lift = np.asarray(lift, dtype=float)
    t = math.degrees(travel) if math.isfinite(travel) and travel > 0 else math.nan
    return lift / t


def stick_direction(d: Derivatives, beta: ArrayLike, gamma: ArrayLike) -> np.ndarray:
    """+1.0 where the rigid lift ``C_l_beta beta + C_l_gamma gamma`` of the actual deflections [rad] is
    >= 0, -1.0 where it is negative, NaN where a deflection is NaN."""
    beta, gamma = np.asarray(beta, dtype=float), np.asarray(gamma, dtype=float)
    rigid = d.cl_beta * beta + d.cl_gamma * gamma
    return np.where(np.isfinite(rigid), np.where(rigid < 0, -1.0, 1.0), np.nan)


def lift_effectiveness_stick(d: Derivatives, beta: ArrayLike, gamma: ArrayLike, cl: ArrayLike, *,
                             rigid_rel_tol: float = 1e-12) -> np.ndarray:
    """``C_L / |C_l_beta beta + C_l_gamma gamma|`` [-] (= stick * L_eff); NaN where the rigid lift vanishes
    (relative to ``|C_l_beta beta| + |C_l_gamma gamma|``) or an input is NaN."""
    beta, gamma, cl = (np.asarray(v, dtype=float) for v in (beta, gamma, cl))
    rigid = np.abs(d.cl_beta * beta + d.cl_gamma * gamma)
    scale = np.abs(d.cl_beta * beta) + np.abs(d.cl_gamma * gamma)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(rigid > rigid_rel_tol * scale, cl / rigid, np.nan)
