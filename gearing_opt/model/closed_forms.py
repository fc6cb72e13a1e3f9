"""The paper's closed forms: reversal, divergence, lift effectiveness and the two special gearings.

These are checks on the direct equilibrium solve (:mod:`gearing_opt.model.equilibrium`), which is
the engine. Poles and 0/0 points are handled on purpose:

- ``lambda_reversal``: ``C_m_beta + r C_m_gamma = 0`` gives ``inf`` (no reversal at any q). A
  negative value means the lift never reverses at positive dynamic pressure.
- ``lambda_divergence``: ``inf`` for ``e <= 0`` (paper, after Eq. 9: divergence needs e > 0).
- ``lift_effectiveness``: at ``lambda = lambda_DIV`` it is ``+/-inf``, except where
  ``lambda_REV = lambda_DIV`` too (the rigid gearing), where it is its limit 1.
- ``gearing_reversal_free``: a ``ValueError`` when ``C_m_gamma = 0`` (no finite gearing).
- ``gearing_rigid``: written as ``-((e/c) C_l_beta + C_m_beta) / ((e/c) C_l_gamma + C_m_gamma)``,
  Eq. (21) multiplied through by e/c, so ``e = 0`` gives the reversal-free gearing as it should.

References
----------
Platanitis & Strganac, Eqs. (7), (9), (15), (21), and the text after Eq. (5).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ..aero.derivatives import Derivatives
from .conversions import check_lambda

__all__ = [
    "lambda_reversal",
    "reversal_pressure",
    "lambda_divergence",
    "lift_effectiveness",
    "gearing_reversal_free",
    "gearing_rigid",
]


def _ratio(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    """num/den with den = 0 -> +inf where num != 0 keeps its sign, and 0/0 -> inf (pole wins)."""
    num, den = np.broadcast_arrays(np.asarray(num, float), np.asarray(den, float))
    out = np.empty(num.shape)
    zero = den == 0
    np.divide(num, den, out=out, where=~zero)
    out[zero] = np.where(num[zero] < 0, -np.inf, np.inf)
    return out


def _scalar_or_array(x: np.ndarray) -> np.ndarray | float:
    return float(x) if np.ndim(x) == 0 else x


def lambda_reversal(d: Derivatives, r: ArrayLike) -> np.ndarray | float:
    """Reversal dynamic pressure lambda_REV(r) [-] (Eq. 7).

    ``inf`` where ``C_m_beta + r C_m_gamma = 0``; negative where reversal cannot occur at q > 0.
    """
    r = np.asarray(r, dtype=float)
    num = -(d.cl_beta + r * d.cl_gamma)
    moment = d.cm_beta + r * d.cm_gamma
    pole = np.abs(moment) <= 1e-12 * (abs(d.cm_beta) + np.abs(r * d.cm_gamma))  # the reversal-free gearing
    den = np.where(pole, 0.0, d.cl_alpha * moment)
    out = np.divide(num, den, out=np.full(np.broadcast(num, den).shape, np.inf), where=~pole)
    return _scalar_or_array(out)


def reversal_pressure(d: Derivatives, r: float, e_over_c: float | None = None) -> float:
    """The lambda > 0 at which the lift at gearing r reverses (Eq. 7), or inf where it never does at
    q > 0 [-]: Eq. 7 infinite or negative, or (given ``e_over_c``) equal to lambda_DIV, where Eq. 15 is
    0/0 and L_eff is 1 at every lambda (the rigid gearing, Eq. 19). What reports and summaries quote as
    "lambda_REV"."""
    lam = float(lambda_reversal(d, r))
    if e_over_c is not None:
        lam_div = lambda_divergence(d, e_over_c)
        if math.isfinite(lam_div) and abs(lam - lam_div) <= 1e-9 * lam_div:
            return math.inf
    return lam if lam > 0 else math.inf


def lambda_divergence(d: Derivatives, e_over_c: float) -> float:
    """Divergence dynamic pressure lambda_DIV = (c/e) / C_l_alpha [-] (Eq. 9); ``inf`` for e <= 0.

    With C_m_alpha != 0 the pitch stiffness term is (e/c) C_l_alpha + C_m_alpha.
    """
    slope = e_over_c * d.cl_alpha + d.cm_alpha
    return float(1.0 / slope) if slope > 0 else float("inf")


def lift_effectiveness(d: Derivatives, e_over_c: float, lam: ArrayLike, r: ArrayLike) -> np.ndarray | float:
    """L_eff = (1 - lambda/lambda_REV) / (1 - lambda/lambda_DIV) [-] (Eq. 15), rigid actuators.

    Evaluated in the pole-free form ``1 + lambda C_l_alpha [(e/c) + (C_m_beta + r C_m_gamma) /
    (C_l_beta + r C_l_gamma)] / (1 - lambda/lambda_DIV)`` (Eq. 13), which equals Eq. (15) where both
    are defined and stays finite where lambda_REV is infinite.
    """
    lam = np.asarray(lam, dtype=float)
    check_lambda(lam)
    r = np.asarray(r, dtype=float)
    lam, r = np.broadcast_arrays(lam, r)
    slope = e_over_c * d.cl_alpha + d.cm_alpha
    stiff = 1.0 - lam * slope  # = 1 - lambda / lambda_DIV
    moment = e_over_c * (d.cl_beta + r * d.cl_gamma) + (d.cm_beta + r * d.cm_gamma)
    scale = np.abs(e_over_c * (d.cl_beta + r * d.cl_gamma)) + np.abs(d.cm_beta) + np.abs(r * d.cm_gamma)
    moment = np.where(np.abs(moment) <= 1e-12 * scale, 0.0, moment)  # the rigid gearing, up to rounding
    lift = d.cl_beta + r * d.cl_gamma
    # C_L / (rigid C_L) = 1 + lambda C_l_alpha * moment / (lift * stiff)   (Eqs. 10-13)
    num = lam * d.cl_alpha * moment
    den = lift * stiff
    extra = _ratio(num, den)
    out = np.asarray(1.0 + extra, dtype=float).copy()
    # 0/0 at lambda = lambda_DIV with moment = 0 (the rigid gearing): the limit is 1
    both = (den == 0) & (num == 0)
    if np.any(both & (lift == 0)):
        raise ValueError("lift effectiveness undefined: C_l_beta + r C_l_gamma = 0 and C_m_beta + r C_m_gamma = 0")
    out[both] = 1.0
    return _scalar_or_array(out)


def gearing_reversal_free(d: Derivatives) -> float:
    """r at which lambda_REV -> inf: r = -C_m_beta / C_m_gamma [-] (text after Eq. 5)."""
    if d.cm_gamma == 0:
        raise ValueError("no finite reversal-free gearing: cm_gamma = 0 (the LE surface makes no moment)")
    return -d.cm_beta / d.cm_gamma


def gearing_rigid(d: Derivatives, e_over_c: float) -> float:
    """r at which L_eff = 1 at every lambda (Eq. 21); equals the reversal-free gearing for e = 0."""
    den = e_over_c * d.cl_gamma + d.cm_gamma
    if den == 0:
        raise ValueError(f"no finite rigid gearing: (e/c) cl_gamma + cm_gamma = 0 at e/c = {e_over_c:g}")
    return -(e_over_c * d.cl_beta + d.cm_beta) / den
