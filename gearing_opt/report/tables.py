"""The numbers a report shows: the derived closed-form values and the gains over each baseline.

Nothing here re-derives the physics: the derived numbers come from the result's ``summary`` where
the optimiser put them, else from :mod:`gearing_opt.model`; the gains are arithmetic on the
result's ``schedule`` and ``baselines`` frames (columns of ``contract.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Mapping

import numpy as np

from ..options import Status
from ..table import column, numbers
from .headline import Gain, gain_of
if TYPE_CHECKING:
    import pandas as pd

    from ..files.spec import Problem
    from ..table import Table

__all__ = ["DerivedNumbers", "GainFigures", "GainRow", "derived_numbers", "gain_rows", "gain_stats", "first_reversal", "gearing_label"]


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
    lambda_flutter : float          the flutter point of ``summary["lambda_flutter"]`` (the solver's, from
                                    ``[limits] flutter_lambda``), inf when unknown or absent [-]
    """

    lambda_divergence: float
    lambda_divergence_effective: float
    gearing_reversal_free: float
    gearing_rigid: float
    lambda_reversal_r0: float
    lambda_flutter: float = math.inf

    def summary(self) -> dict[str, float]:
        """The summary keys these numbers are read back from (:func:`derived_numbers`)."""
        return {k: getattr(self, k) for k in ("lambda_divergence", "lambda_divergence_effective",
                                              "gearing_reversal_free", "gearing_rigid", "lambda_flutter")}


@dataclass(frozen=True, kw_only=True)
class GainFigures:
    """The schedule against one fixed-gearing baseline (:func:`gain_stats`), every kind's fields.

    Attributes
    ----------
    lambda_reversal : float  the gearing's closed-form lambda_REV (Eq. 7 on a te/le section, rigid servos); inf
                             where it never reverses at q > 0 (below divergence) [-]
    first_reversal : float   first grid lambda where the baseline's lift in its rigid sense (``stick * lift_N``)
                             is <= 0 after positive, interpolated, nan if none [-]
    stick_reversed_from : float  first grid lambda flown with the stick reversed (``stick = -1``), nan if never [-]
    mean_gain_N, min_gain_N, max_gain_N : float   mean, least and largest L_schedule - L_baseline over the grid
                                                  points where the schedule is optimal and both lifts finite [N]
    points : int             number of grid points compared
    lambda_min_gain, lambda_max_gain : float   the grid lambdas of the least and largest gain [-]
    """

    lambda_reversal: float
    first_reversal: float
    mean_gain_N: float
    min_gain_N: float
    points: int
    stick_reversed_from: float = math.nan
    max_gain_N: float = math.nan
    lambda_min_gain: float = math.nan
    lambda_max_gain: float = math.nan

    def gain(self, baseline: str) -> Gain:
        """The headline's :class:`~.headline.Gain` of these figures."""
        return Gain(baseline, self.min_gain_N, self.lambda_min_gain, self.max_gain_N, self.lambda_max_gain)


@dataclass(frozen=True, kw_only=True)
class GainRow(GainFigures):
    """A te/le baseline's gains: ``gearing`` its label as in ``baselines.csv`` (``0``, ``reversal-free``, ...),
    ``r`` its actual gearing [-]."""

    gearing: str
    r: float


def gearing_label(value: Any) -> str:
    """The label of a baseline gearing as written in ``baselines.csv`` (numbers as ``%g``)."""
    if isinstance(value, str):
        try:
            return f"{float(value):g}"
        except ValueError:
            return value
    return f"{float(value):g}"


def derived_numbers(problem: "Problem", summary: Mapping[str, Any] | None = None) -> DerivedNumbers:
    """The closed-form landmarks of a problem, preferring the values in ``summary``.

    Parameters
    ----------
    problem : Problem
    summary : mapping, optional   a result's summary (keys of ``contract.md``)
    """
    from ..model import closed_forms as cf
    from ..model.response import lambda_divergence_effective

    s, d, e_over_c = summary or {}, problem.derivatives, problem.section.e_over_c

    def given(key: str, compute: Callable[[], float], undefined: bool = False) -> float:
        """``summary[key]`` where it is a number, else ``compute()`` (nan where ``undefined`` and it raises)."""
        try:
            return float(s.get(key))  # type: ignore[arg-type]
        except (TypeError, ValueError):  # absent (None) or unreadable: computed
            pass
        try:
            return compute()
        except ValueError:
            if undefined:
                return math.nan
            raise

    return DerivedNumbers(
        given("lambda_divergence", lambda: cf.lambda_divergence(d, e_over_c)),
        given("lambda_divergence_effective", lambda: lambda_divergence_effective(problem)),
        given("gearing_reversal_free", lambda: cf.gearing_reversal_free(d), True),
        given("gearing_rigid", lambda: cf.gearing_rigid(d, e_over_c), True),
        cf.reversal_pressure(d, 0.0),
        given("lambda_flutter", lambda: math.inf))  # the solver's (optimise/margin.py reads [limits] flutter_lambda)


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


def gain_stats(lam: np.ndarray, lift: np.ndarray, base_lift: np.ndarray, stick: np.ndarray) -> dict[str, Any]:
    """The :class:`GainRow` fields of one baseline on the grid ``lam`` (sorted): ``lift`` the schedule's (nan where
    it does not count), ``base_lift`` and ``stick`` the baseline's; gains where both lifts are finite."""
    both = np.isfinite(lift) & np.isfinite(base_lift)
    diff, rev = lift[both] - base_lift[both], lam[stick < 0]
    ext = gain_of("", lam[both], diff)
    return {"first_reversal": first_reversal(lam, np.where(np.isfinite(stick), stick, 1.0) * base_lift),
            "stick_reversed_from": float(rev.min()) if rev.size else math.nan,
            "mean_gain_N": float(diff.mean()) if diff.size else math.nan, "min_gain_N": ext.minimum,
            "points": int(diff.size), "max_gain_N": ext.maximum, "lambda_min_gain": ext.min_at,
            "lambda_max_gain": ext.max_at}


def gain_rows(problem: "Problem", schedule: "pd.DataFrame | Table", baselines: "pd.DataFrame | Table | None"
              ) -> list[GainRow]:
    """The schedule's lift against every baseline in ``baselines`` (order of first appearance).

    Only grid points where the schedule's status is ``optimal`` and both lifts are finite count; a
    baseline row is matched to the schedule row of the same lambda (exact equality, as the frames are
    built on one grid). numpy only: no pandas merge per baseline.
    """
    from ..model.closed_forms import reversal_pressure

    rows: list[GainRow] = []
    if baselines is None or baselines.empty:
        return rows
    s_lam = column(schedule, "lambda").astype(float)
    s_lift = numbers(schedule, "lift_N")
    s_ok = np.array([str(v) == Status.OPTIMAL for v in column(schedule, "status").tolist()], dtype=bool)
    s_lift = np.where(s_ok, s_lift, np.nan)
    order = np.argsort(s_lam, kind="stable")
    s_sorted = s_lam[order]
    labels = np.array([gearing_label(g) for g in column(baselines, "gearing").tolist()], dtype=object)
    b_lam_all = column(baselines, "lambda").astype(float)
    b_lift_all = numbers(baselines, "lift_N")
    b_r_all = numbers(baselines, "r")
    b_stick_all = numbers(baselines, "stick") if "stick" in baselines.columns else np.ones(b_lam_all.shape)
    d, e_over_c = problem.derivatives, problem.section.e_over_c
    for label in dict.fromkeys(labels.tolist()):
        sel = np.flatnonzero(labels == label)
        sel = sel[np.argsort(b_lam_all[sel], kind="stable")]
        b_lam, b_lift = b_lam_all[sel], b_lift_all[sel]
        r = float(b_r_all[sel[0]])
        pos = np.clip(np.searchsorted(s_sorted, b_lam), 0, max(s_sorted.size - 1, 0))
        j = order[pos] if s_sorted.size else np.zeros(0, dtype=int)
        at = np.where(s_lam[j] == b_lam, s_lift[j], np.nan) if s_sorted.size else np.full(b_lam.shape, np.nan)
        rows.append(GainRow(gearing=str(label), r=r, lambda_reversal=reversal_pressure(d, r, e_over_c),
                            **gain_stats(b_lam, at, b_lift, b_stick_all[sel])))
    return rows
