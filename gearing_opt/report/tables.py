"""The numbers a report shows: the derived closed-form values and the gains over each baseline.

Nothing here re-derives the physics: the derived numbers come from the result's ``summary`` where
the optimiser put them, else from :mod:`gearing_opt.model`; the gains are arithmetic on the
result's ``schedule`` and ``baselines`` frames (columns of ``contract.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np
import pandas as pd

if TYPE_CHECKING:
    from ..problem import Problem

__all__ = ["DerivedNumbers", "GainRow", "derived_numbers", "gain_rows", "first_reversal", "gearing_label"]


@dataclass(frozen=True)
class DerivedNumbers:
    """The problem's closed-form landmarks.

    Attributes
    ----------
    lambda_divergence : float       rigid-servo divergence lambda (Eq. 9), inf when e <= 0 [-]
    lambda_divergence_effective : float   divergence lambda of the compliant system, or inf [-]
    gearing_reversal_free : float   r_REV->inf = -C_m_beta / C_m_gamma [-] (nan if undefined)
    gearing_rigid : float           r_Leff=1 (Eq. 21) [-] (nan if undefined)
    lambda_reversal_r0 : float      lambda_REV of the TE-only wing, r = 0 (Eq. 7) [-]
    """

    lambda_divergence: float
    lambda_divergence_effective: float
    gearing_reversal_free: float
    gearing_rigid: float
    lambda_reversal_r0: float


@dataclass(frozen=True)
class GainRow:
    """The schedule against one fixed-gearing baseline.

    Attributes
    ----------
    gearing : str            the baseline's label as in ``baselines.csv`` (``0``, ``reversal-free``, ...)
    r : float                its actual gearing [-]
    lambda_reversal : float  lambda_REV(r) (Eq. 7, rigid servos); inf where it never reverses at q > 0 [-]
    first_reversal : float   first grid lambda where the baseline's lift <= 0, nan if none [-]
    mean_gain_N, min_gain_N : float  mean and minimum of L_schedule - L_baseline over the grid
                                     points where both are defined [N]
    points : int             number of grid points compared
    """

    gearing: str
    r: float
    lambda_reversal: float
    first_reversal: float
    mean_gain_N: float
    min_gain_N: float
    points: int


def gearing_label(value: Any) -> str:
    """The label of a baseline gearing as written in ``baselines.csv`` (numbers as ``%g``)."""
    if isinstance(value, str):
        try:
            return f"{float(value):g}"
        except ValueError:
            return value
    return f"{float(value):g}"


def _num(summary: Mapping[str, Any], key: str) -> float | None:
    v = summary.get(key)
    if v is None:
        return None
    try:
        return float(v)
    except (TypeError, ValueError):
        return None


def derived_numbers(problem: "Problem", summary: Mapping[str, Any] | None = None) -> DerivedNumbers:
    """The closed-form landmarks of a problem, preferring the values in ``summary``.

    Parameters
    ----------
    problem : Problem
    summary : mapping, optional   a result's summary (keys of ``contract.md``)
    """
    from ..model import closed_forms as cf
    from ..model.response import lambda_divergence_effective

    s = summary or {}
    d = problem.derivatives
    lam_div = _num(s, "lambda_divergence")
    if lam_div is None:
        lam_div = cf.lambda_divergence(d, problem.section.e_over_c)
    lam_eff = _num(s, "lambda_divergence_effective")
    if lam_eff is None:
        lam_eff = lambda_divergence_effective(problem)
    r_free = _num(s, "gearing_reversal_free")
    if r_free is None:
        try:
            r_free = cf.gearing_reversal_free(d)
        except ValueError:
            r_free = math.nan
    r_rigid = _num(s, "gearing_rigid")
    if r_rigid is None:
        try:
            r_rigid = cf.gearing_rigid(d, problem.section.e_over_c)
        except ValueError:
            r_rigid = math.nan
    lam_rev0 = cf.reversal_pressure(d, 0.0)
    return DerivedNumbers(lam_div, lam_eff, r_free, r_rigid, lam_rev0)


def first_reversal(lam: np.ndarray, lift: np.ndarray) -> float:
    """First grid lambda at which the lift is <= 0 after being positive, else nan [-].

    Interpolated linearly between the two grid points that bracket the sign change.
    """
    lam = np.asarray(lam, float)
    lift = np.asarray(lift, float)
    ok = np.isfinite(lift)
    lam, lift = lam[ok], lift[ok]
    pos = np.flatnonzero(lift > 0)
    if pos.size == 0:
        return math.nan
    for i in range(pos[0] + 1, lift.size):
        if lift[i] <= 0:
            l0, l1, y0, y1 = lam[i - 1], lam[i], lift[i - 1], lift[i]
            return float(l0 + (l1 - l0) * y0 / (y0 - y1)) if y0 != y1 else float(l1)
    return math.nan


def gain_rows(problem: "Problem", schedule: pd.DataFrame, baselines: pd.DataFrame) -> list[GainRow]:
    """The schedule's lift against every baseline in ``baselines`` (order of first appearance).

    Only grid points where the schedule's status is ``optimal`` and both lifts are finite count.
    """
    from ..model.closed_forms import reversal_pressure

    sched = schedule[["lambda", "lift_N", "status"]].copy()
    sched = sched[(sched["status"] == "optimal") & np.isfinite(sched["lift_N"].astype(float))]
    rows: list[GainRow] = []
    if baselines is None or baselines.empty:
        return rows
    labels = list(dict.fromkeys(baselines["gearing"].map(gearing_label)))
    base = baselines.assign(_label=baselines["gearing"].map(gearing_label))
    for label in labels:
        b = base[base["_label"] == label].sort_values("lambda")
        r = float(b["r"].iloc[0])
        merged = pd.merge(sched, b[["lambda", "lift_N"]], on="lambda", suffixes=("_s", "_b"))
        merged = merged[np.isfinite(merged["lift_N_b"].astype(float))]
        diff = (merged["lift_N_s"] - merged["lift_N_b"]).to_numpy(float)
        rows.append(GainRow(
            gearing=label, r=r, lambda_reversal=reversal_pressure(problem.derivatives, r, problem.section.e_over_c),
            first_reversal=first_reversal(b["lambda"].to_numpy(), b["lift_N"].to_numpy()),
            mean_gain_N=float(diff.mean()) if diff.size else math.nan,
            min_gain_N=float(diff.min()) if diff.size else math.nan,
            points=int(diff.size),
        ))
    return rows
