"""Where a schedule is valid, and the landmarks every figure marks: lambda_DIV (rigid servos, Eq. 9), the
effective one (compliant servos, or the smallest over robust scenarios), the flutter point lambda_F and
lambda_REV of the TE-only wing (Eq. 7).

Read from a result's ``summary`` with ``.get`` (keys ``lambda_flutter``, ``flutter_source``,
``valid_range`` may be absent in older results: flutter is then unknown, the valid range follows from
the points' statuses). ``[limits] flutter_lambda`` is read by the solver only, which writes the summary.
Also the x-axis variables of the figures (lambda, airspeed, dynamic pressure).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, Mapping

import numpy as np

from ..options import Status
from ..table import column
from .headline import number
from .tables import derived_numbers

if TYPE_CHECKING:
    import pandas as pd

    from ..files.spec import Problem
    from ..table import Table

__all__ = ["Landmarks", "ValidRange", "landmarks", "valid_range", "XVariable", "X_VARIABLES", "x_values",
           "x_label", "POINTWISE_NOTE", "BASELINE_RATE_NOTE",
           "continuity_sentence", "degenerate_sentence", "caption_note", "shortfall_sentence", "one_minus", "weak_guard_advice"]

#: the first-paragraph and caption note of a wing or [[surface]] result solved point by point
#: (``[schedule] between_points = false`` and no deflection rate)
POINTWISE_NOTE = ("Pointwise optimum at each q: no continuity between points and no limits between them "
                  "([schedule] between_points = false and no deflection rate); the schedule may jump between "
                  "points.")

def continuity_sentence(summary: Mapping[str, Any], variable: str, rate_text: str) -> str:
    """What a wing or [[surface]] report says about continuity, from its ``summary``: the
    :data:`POINTWISE_NOTE` when ``between_points`` is false and no ``deflection_rate_deg`` (or
    ``..._per_kPa``) is set, else what the schedule's points share; in both cases the dense check's largest
    violation between grid points (``between_points_max_violation``) when present.

    Parameters
    ----------
    variable : str     the schedule variable the commands are interpolated in ("lambda", "q")
    rate_text : str    the rate as the file gives it ("100 deg per unit lambda"); "" when none
    """
    between = bool(summary.get("between_points"))
    parts: list[str] = []
    if not between and not rate_text:
        parts.append(POINTWISE_NOTE)
    else:
        what = ["the limits hold between grid points (sampled)"] if between else \
            ["the limits are enforced at the grid points only ([schedule] between_points = false)"]
        if rate_text:
            what.append(f"every surface's actual deflection moves at most {rate_text}")
        parts.append(f"Continuous schedule: the commands are interpolated linearly in {variable} between grid "
                     f"points; {' and '.join(what)}.")
    qm = number(summary.get("q_margin"), 0.0)
    if qm > 0:
        parts.append(f"Each point's commands also meet every limit at {variable} (1 +/- {qm:g}) (q_margin).")
    viol = summary.get("between_points_max_violation")
    if viol is not None and math.isfinite(number(viol, math.nan)):
        where = "Between grid points and across each point's q-margin range" if qm > 0 else "Between grid points"
        parts.append(f"{where} (commands interpolated linearly, dense check) the largest limit "
                     f"violation is {number(viol, math.nan):.3g} (relative to the limit).")
    factor = number(summary.get("contracted_by"), 1.0)
    if factor < 1.0:
        parts.append(f"The solver's commands left a limit by {1.0 / factor - 1.0:.2g} (relative, its tolerance) and "
                     f"were scaled by {factor:.9g} into the limits before certification (`contracted_by`).")
    degenerate = degenerate_sentence(summary, variable)
    return " ".join(parts + ([degenerate] if degenerate else []))


#: what each tie-break does among equal optima (the report's degeneracy sentence)
_TIE_BREAK_TEXT = {"smallest": "each point's smallest deflections are taken there (`tie_break = \"smallest\"`), "
                               "so the schedule may jump along the optimal face between those points",
                   "smoothest": "the schedule of least total variation of the surfaces' deflections among them is "
                                "taken (`tie_break = \"smoothest\"`, every point's objective kept to {rel:g} relative)"}


def degenerate_sentence(summary: Mapping[str, Any], variable: str) -> str:
    """Where the optimum is degenerate (``summary["degenerate_points"]``, the schedule variable ``variable``) and
    what the tie-break (``summary["tie_break"]``) takes there; "" where the summary has neither (min-load, older
    results)."""
    pts = summary.get("degenerate_points")
    asked = str(summary.get("tie_break") or "smallest")
    tb = str(summary.get("tie_break_applied") or asked)
    if not isinstance(pts, list):
        return ""
    fallback = (" (`tie_break = \"smoothest\"` was asked, but HiGHS found no smoothest schedule)"
                if asked == "smoothest" and tb != "smoothest" else "")
    if not pts:
        return f"The optimum is unique at every solved point (`degenerate_points` is empty; `tie_break = \"{tb}\"`)."
    shown = ", ".join(f"{float(v):.5g}" for v in pts[:8]) + (f", ... ({len(pts)} points)" if len(pts) > 8 else "")
    return (f"The optimum is degenerate (several command sets give the same objective) at {variable} = {shown} "
            f"(`degenerate_points`): {_TIE_BREAK_TEXT.get(tb, tb).format(rel=summary.get('tie_break_objective_rel') or 1e-9)}"
            f"{fallback}.")


#: what every report adds to its baselines' description when the schedule's deflections are rate-limited
BASELINE_RATE_NOTE = ("The baselines are not rate-limited: a fixed gearing's magnitude is chosen point by point "
                      "(under the schedule's limits, between grid points too), so where it reverses its stick it "
                      "does so within one grid interval, which the schedule's deflection rate does not allow; the "
                      "gains credit the baselines with that freedom.")


def weak_guard_advice(summary: Mapping[str, Any]) -> str:
    """What to loosen when the guard's s* is large: the rate where the file sets one, else the between-point
    limits' cost (no rate)."""
    rated = any(summary.get(k) is not None for k in ("deflection_rate_deg", "deflection_rate_deg_per_kPa",
                                                      "rate_cost"))
    return ("loosen the rate" if rated else "no rate is set, so the between-point limits alone cost it (the "
            "interpolated schedule must hold every limit across each grid interval)")


def one_minus(s: float) -> str:
    """1 - s for text, with enough digits that a small s does not print as 1 ("1 - 6.8e-06")."""
    return f"1 - {s:.3g}" if 0.0 < s < 1e-3 else f"{1.0 - s:.4g}"


def shortfall_sentence(summary: Mapping[str, Any], at: str) -> str:
    """The continuity guard in one sentence, from ``summary["continuity_shortfall"]`` (s*; "" where None: not
    guarded); ``at``: where the largest shortfall is reached ("lambda = 0.95"; "" when s* is 0)."""
    s = summary.get("continuity_shortfall")
    if s is None:
        return ""
    s = float(s)
    qm = float(summary.get("q_margin") or 0.0)
    own = (f"its limits at the point and across q (1 +/- q_margin {qm:g})" if qm > 0 else "its limits at the point")
    if s <= 0.0:
        return ("The coupling rows cost no point anything: every point reaches its own pointwise optimum "
                f"({own}, no rate or between-point rows; `continuity_shortfall` = 0).")
    head = "**Warning:** e" if s >= 0.5 else "E"
    tail = (" A shortfall this large (a point whose optimum is near zero, or a rate the surfaces cannot follow) "
            f"makes this guarantee weak: {weak_guard_advice(summary)}." if s >= 0.5 else "")
    return (f"{head}very point reaches at least (1 - s*) = {one_minus(s)} of its own "
            f"pointwise optimum ({own}, no rate or between-point rows; "
            f"`continuity_shortfall` s* = {s:.4g}, the smallest worst shortfall the coupling allows, reached at {at}), "
            "and among such schedules the total is the largest. It bounds the loss against each point's own "
            f"optimum, not the margin over each fixed gearing.{tail}")


def caption_note(continuous: bool) -> str:
    """The note a wing or [[surface]] figure caption ends with: :data:`POINTWISE_NOTE` for a pointwise
    schedule (``between_points`` false and no rate: ``problem.continuous`` false), else nothing."""
    return "" if continuous else POINTWISE_NOTE

XVariable = Literal["lambda", "velocity_m_s", "dynamic_pressure_Pa"]
#: the x-axis variables of :func:`gearing_opt.report.figures.section.make_figure`
X_VARIABLES: tuple[str, ...] = ("lambda", "velocity_m_s", "dynamic_pressure_Pa")
_X_LABELS = {"lambda": "λ = q S c / k_α", "velocity_m_s": "airspeed U [m/s]",
             "dynamic_pressure_Pa": "dynamic pressure q [Pa]"}


@dataclass(frozen=True)
class Landmarks:
    """The lambdas [-] a figure marks and a report states (inf where none).

    Attributes
    ----------
    lambda_divergence : float           Eq. 9, rigid servos, the problem's derivative set
    lambda_divergence_effective : float compliant system (or the smallest over robust scenarios)
    effective_label : str               what the effective value is, for legends and tables
    divergence_margin : float           [-] points above (1 - margin) lambda_divergence_effective are excluded
    lambda_flutter : float              ``summary["lambda_flutter"]`` (the solver's, from ``[limits] flutter_lambda``)
    flutter_source : str                where it comes from ("" when unknown; with lambda_F = inf and a
                                        source, e.g. "computed from [inertia]: no flutter found", the
                                        analysis found none)
    flutter_margin : float              [-] on q, points above (1 - margin) lambda_flutter are excluded
    lambda_reversal_r0 : float          lambda_REV of the TE-only wing (Eq. 7)
    """

    lambda_divergence: float
    lambda_divergence_effective: float
    effective_label: str
    divergence_margin: float
    lambda_flutter: float
    flutter_source: str
    flutter_margin: float
    lambda_reversal_r0: float

    @property
    def divergence_limit(self) -> float:
        """(1 - margin) lambda_DIV,effective [-]: the last lambda the divergence margin allows."""
        return (1.0 - self.divergence_margin) * self.lambda_divergence_effective

    @property
    def flutter_limit(self) -> float:
        """(1 - flutter_margin) lambda_F [-] (inf when lambda_F is unknown)."""
        return (1.0 - self.flutter_margin) * self.lambda_flutter


def effective_divergence_label(problem: "Problem") -> str:
    """What ``lambda_divergence_effective`` is for this problem: the compliant system's, or for
    robust-max-lift the smallest over its scenarios (each with the problem's servos)."""
    servos = "rigid servos" if problem.actuators.rigid else "compliant servos"
    if problem.schedule.objective == "robust-max-lift":
        n = len(problem.scenario_derivatives)
        return f"smallest over the {n} scenarios, {servos}"
    return "compliant servos" if not problem.actuators.rigid else "rigid servos, = Eq. 9"


def landmarks(problem: "Problem", summary: Mapping[str, Any] | None = None) -> Landmarks:
    """The landmarks of a result: ``summary`` values where present, else the problem's own."""
    s = summary or {}
    d = derived_numbers(problem, s)
    lim = problem.limits
    lf = d.lambda_flutter  # the summary's: one reader of [limits] flutter_lambda (optimise/margin.py)
    # kept also when lambda_F is infinite: "computed from [inertia]: no flutter found" is not "unknown"
    source = str(s.get("flutter_source") or "")
    return Landmarks(
        lambda_divergence=d.lambda_divergence, lambda_divergence_effective=d.lambda_divergence_effective,
        effective_label=effective_divergence_label(problem),
        divergence_margin=number(s.get("divergence_margin"), lim.divergence_margin),
        lambda_flutter=lf, flutter_source=source, flutter_margin=float(lim.flutter_margin),
        lambda_reversal_r0=d.lambda_reversal_r0)


@dataclass(frozen=True)
class ValidRange:
    """The lambdas [-] where the schedule is valid and why it ends.

    ``ends_by``: ``divergence-margin``, ``flutter-margin``, ``last-grid-point`` or, derived from the
    statuses only, ``infeasible`` / ``target-unreachable`` (the points after the last optimal one), or
    ``no-valid-point``.
    """

    lambda_low: float
    lambda_high: float
    ends_by: str


def valid_range(schedule: "pd.DataFrame | Table", summary: Mapping[str, Any] | None = None) -> ValidRange:
    """``summary["valid_range"]`` where the solver wrote it, else from the statuses: the first to the last
    ``optimal`` point, ended by the status of the point after it (``excluded-divergence`` -> divergence
    margin, ``excluded-flutter`` -> flutter margin, none -> last grid point)."""
    vr = (summary or {}).get("valid_range")
    if isinstance(vr, Mapping) and "lambda_high" in vr:
        return ValidRange(number(vr.get("lambda_low"), math.nan), number(vr.get("lambda_high"), math.nan),
                          str(vr.get("ends_by", "last-grid-point")))
    lam = column(schedule, "lambda").astype(float)
    status = [str(v) for v in column(schedule, "status").tolist()]
    ok = np.flatnonzero([v == Status.OPTIMAL for v in status])
    if ok.size == 0:
        return ValidRange(math.nan, math.nan, "no-valid-point")
    last = int(ok[-1])
    if last == lam.size - 1:
        ends = "last-grid-point"
    else:
        nxt = status[last + 1]
        ends = {str(Status.EXCLUDED_DIVERGENCE): "divergence-margin", str(Status.EXCLUDED_FLUTTER): "flutter-margin"
                }.get(nxt, nxt)
    return ValidRange(float(lam[ok[0]]), float(lam[last]), ends)


def x_values(problem: "Problem", lam: np.ndarray, x: str) -> np.ndarray:
    """``lam`` [-] in the figure variable ``x``: lambda, airspeed [m/s] or dynamic pressure [Pa]."""
    from ..model.conversions import dynamic_pressure_from_lambda, velocity_from_lambda

    lam = np.asarray(lam, dtype=float)
    if x == "lambda":
        return lam
    if x == "velocity_m_s":
        return np.asarray(velocity_from_lambda(problem.section, np.maximum(lam, 0.0)), dtype=float)
    if x == "dynamic_pressure_Pa":
        return np.asarray(dynamic_pressure_from_lambda(problem.section, lam), dtype=float)
    raise ValueError(f"x must be one of {', '.join(X_VARIABLES)}, got {x!r}")


def x_label(x: str) -> str:
    """The axis label of the figure variable ``x``."""
    return _X_LABELS[x]
