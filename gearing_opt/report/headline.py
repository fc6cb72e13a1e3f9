"""The first screen of every ``report.md`` and the kind-independent entries of ``summary.json``.

One :class:`Headline` per result holds the figures that decide a design: the valid range and why it ends,
the divergence, flutter and reference-reversal points, the gain over each baseline (least and most, and
where), the limits that bind (and where) and what continuity costs. A small adapter per kind (te/le section,
``[[surface]]`` section, wing) fills it from its result; :func:`headline_markdown` writes the table,
:func:`headline_summary` the ``headline`` key and :func:`continuity_entry` the ``continuity`` key, with the
same names and meanings for every kind (docs/contract.md, "summary.json: headline and continuity").
The schedule variable is lambda = q S c / k_alpha [-] on a section and the dynamic pressure q [Pa] on a wing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

__all__ = ["fmt", "number", "table", "Axis", "LAMBDA", "PRESSURE", "Gain", "Binding", "RateCost", "Headline",
           "gain_of", "binding_limits", "ends_text", "grid_figures", "headline_markdown", "headline_summary",
           "continuity_entry", "normal_rate_cost", "caveat"]


def fmt(x: Any, digits: int = 4) -> str:
    """A number for a table: ``%.{digits}g``, inf as ``∞``, nan/None as an em dash; strings as they are."""
    if x is None:
        return "—"
    if isinstance(x, str):
        return x
    try:
        v = float(x)
    except (TypeError, ValueError):
        return str(x)
    if math.isnan(v):
        return "—"
    if math.isinf(v):
        return "∞" if v > 0 else "−∞"
    return f"{v:.{digits}g}"


def table(header: Sequence[str], rows: Any, digits: int = 4) -> str:
    """A Markdown table; each cell through :func:`fmt`."""
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(fmt(v, digits) for v in row) + " |" for row in rows]
    return "\n".join(lines)


@dataclass(frozen=True)
class Axis:
    """The schedule variable: its summary name, its symbol in text, its unit and the digits it prints with."""

    variable: str
    symbol: str
    unit: str
    digits: int

    def num(self, x: float | None) -> str:
        """``x`` with the axis' digits and unit ("0.95", "4284.6 Pa")."""
        return fmt(x, self.digits) + (f" {self.unit}" if self.unit != "-" and x is not None
                                      and math.isfinite(float(x)) else "")

    def at(self, x: float | None) -> str:
        """"lambda = 0.95", "q = 4284.6 Pa"."""
        return f"{self.symbol} = {self.num(x)}"


LAMBDA = Axis("lambda", "lambda", "-", 4)
PRESSURE = Axis("dynamic_pressure_Pa", "q", "Pa", 5)

#: why a valid range ends (``ends_by`` -> words); ``{m}``, ``{lim}``, ``{mf}``, ``{flim}`` are the divergence
#: margin and limit, the flutter margin and limit, ``{div}`` and ``{flut}`` their symbols
_ENDS: dict[str, str] = {
    "divergence-margin": "the divergence margin excludes the points above (1 - {m:g}) x {div} = {lim} "
                         "(status excluded-divergence)",
    "flutter-margin": "the flutter margin excludes the points above (1 - {mf:g}) x {flut} = {flim} "
                      "(status excluded-flutter)",
    "last-grid-point": "it is the last grid point (the schedule was asked for no more)",
    "infeasible": "the next point is infeasible (no command set meets every limit)",
    "target-unreachable": "the next point cannot reach the target lift within the limits",
}


def ends_text(ends_by: str, axis: Axis, divergence: tuple[float, float, str], flutter: tuple[float, float, str],
              q_margin: float) -> str:
    """Why the valid range ends, in words. ``divergence`` and ``flutter`` = (margin, limit, symbol); with a
    ``q_margin`` the margins apply at the variable times (1 + q_margin)."""
    (m, lim, div), (mf, flim, flut) = divergence, flutter
    text = _ENDS.get(ends_by, ends_by).format(m=m, lim=axis.num(lim), div=div, mf=mf, flim=axis.num(flim), flut=flut)
    if q_margin > 0 and ends_by in ("divergence-margin", "flutter-margin"):
        edge = (lim if ends_by == "divergence-margin" else flim) / (1 + q_margin)
        text += (f", applied at {axis.symbol} (1 + q_margin) with q_margin = {q_margin:g}: the points above "
                 f"{axis.symbol} = {axis.num(edge)}")
    return text


@dataclass(frozen=True)
class Gain:
    """The schedule against one baseline: the least and largest gain and where (nan where none compared)."""

    baseline: str
    minimum: float
    min_at: float
    maximum: float
    max_at: float


def gain_of(baseline: str, x: np.ndarray, gain: np.ndarray) -> Gain:
    """:class:`Gain` of the per-point ``gain`` (nan where not compared) on the grid ``x``."""
    x, gain = np.asarray(x, float), np.asarray(gain, float)
    ok = np.isfinite(gain)
    if not ok.any():
        return Gain(baseline, math.nan, math.nan, math.nan, math.nan)
    g, at = gain[ok], x[ok]
    lo, hi = int(np.argmin(g)), int(np.argmax(g))
    return Gain(baseline, float(g[lo]), float(at[lo]), float(g[hi]), float(at[hi]))


@dataclass(frozen=True)
class Binding:
    """A limit that binds: its name (as in ``active_constraints``), at how many points, first and last."""

    name: str
    points: int
    first: float
    last: float


def binding_limits(x: Sequence[float] | np.ndarray, active: Sequence[Any]) -> tuple[Binding, ...]:
    """The limits of ``active`` (``active_constraints`` per point, names joined by ";"), most binding first."""
    seen: dict[str, list[float]] = {}
    for xv, names in zip(x, active):
        for n in str(names if isinstance(names, str) else "").split(";"):
            if n:
                seen.setdefault(n, []).append(float(xv))
    out = [Binding(n, len(v), min(v), max(v)) for n, v in seen.items()]
    return tuple(sorted(out, key=lambda b: (-b.points, b.name)))


@dataclass(frozen=True)
class RateCost:
    """What the rate rows cost against the same schedule without them: ``quantity`` (the objective's column
    stem), its ``unit``, the ``total`` and ``maximum`` given up (effort or load: added) and where;
    ``tolerance``: below it a total or maximum is the two solves' disagreement and prints as 0."""

    quantity: str
    unit: str
    total: float
    maximum: float
    at: float | None
    tolerance: float = 0.0


def normal_rate_cost(cost: Any, axis: Axis, tolerance: float = 0.0) -> RateCost | None:
    """:class:`RateCost` of a kind's ``summary["rate_cost"]`` (te/le and ``[[surface]]``:
    ``total_lift_given_up_N``..., min-effort ``total_effort_added_deg``...; wing: ``output``, ``total_given_up``...)."""
    if not isinstance(cost, Mapping):
        return None
    if "output" in cost:
        unit = {"effort_deg": "deg", "lift_N": "N"}.get(str(cost["output"]), "N m")
        return RateCost(str(cost["output"]), unit, number(cost.get("total_given_up")), number(cost.get("max_given_up")),
                        cost.get("dynamic_pressure_at_max_Pa"), tolerance)
    if "total_effort_added_deg" in cost:
        return RateCost("effort_deg", "deg", number(cost.get("total_effort_added_deg")),
                        number(cost.get("max_effort_added_deg")), cost.get("lambda_at_max_effort"), 1e-6)
    return RateCost("lift_N", "N", number(cost.get("total_lift_given_up_N")), number(cost.get("max_lift_given_up_N")),
                    cost.get("lambda_at_max"), tolerance)


@dataclass(frozen=True)
class Headline:
    """The figures that decide a design (module docstring); lambdas [-] or q [Pa] on ``axis``.

    Attributes
    ----------
    low, high : float            the valid range (nan: no valid point)
    ends_by, ends : str          why it ends: the key (``valid_range.ends_by``) and the words
    velocity : (float, float) or None   the airspeeds at ``low`` and ``high`` [m/s]
    divergence : float           the divergence point (inf: none at q > 0); ``divergence_basis`` what it is
    flutter : float or None      the flutter point (None: not known; inf: none found); ``flutter_source``
    flutter_limit : float        (1 - flutter margin) x flutter, where points become static predictions only
    reference : str              the reference surface; ``reversal_reference`` its reversal alone (inf: none)
    gain_quantity, gain_unit : str   the schedule's objective column and what a gain is ("lift", "N")
    schedule_range : (float, float)  its least and largest value over the optimal points (nan: none)
    points : (int, int)          optimal points, all points
    gains : tuple of Gain        one per baseline, in the baselines' order
    binding : tuple of Binding   every limit that binds somewhere
    shortfall : float or None    the continuity guard's s* [-] (None: not guarded); ``shortfall_at`` where
    rate_cost : RateCost or None what the deflection rate costs (None: no rate)
    """

    axis: Axis
    low: float
    high: float
    ends_by: str
    ends: str
    velocity: tuple[float, float] | None
    divergence: float
    divergence_basis: str
    flutter: float | None
    flutter_source: str
    flutter_limit: float
    reference: str
    reversal_reference: float
    reversal_basis: str
    gain_quantity: str
    gain_unit: str
    schedule_range: tuple[float, float]
    points: tuple[int, int]
    gains: tuple[Gain, ...]
    binding: tuple[Binding, ...]
    shortfall: float | None
    shortfall_at: float | None
    rate_cost: RateCost | None

    @property
    def symbols(self) -> tuple[str, str]:
        """The divergence and flutter symbols ("lambda_DIV", "lambda_F" or "q_D", "q_F")."""
        return ("lambda_DIV", "lambda_F") if self.axis.symbol == "lambda" else ("q_D", "q_F")


def number(x: Any, default: float = math.nan) -> float:
    """``x`` as a float (``"inf"`` strings too), ``default`` where it is None or not a number."""
    try:
        return default if x is None else float(x)
    except (TypeError, ValueError):
        return default


def _point(x: float | None, none: str, digits: int) -> str:
    return "unknown" if x is None else none if math.isinf(x) or x <= 0 else fmt(x, digits)


def _small(x: float, tol: float) -> str:
    return "0" if abs(x) <= tol else fmt(x, 4)


def _rows(h: Headline) -> list[tuple[str, str, str]]:
    ax, (div, flut), unit = h.axis, h.symbols, f"[{h.axis.unit}]"
    if math.isnan(h.high):
        valid = ("none", h.ends)
    else:
        speed = "" if h.velocity is None else f"U = {h.velocity[0]:.3g} to {h.velocity[1]:.3g} m/s; "
        valid = (f"{fmt(h.low, ax.digits)} to {fmt(h.high, ax.digits)}", f"{speed}ends because {h.ends}")
    lo, hi = h.schedule_range
    rows = [(f"valid range, {ax.symbol} {unit}", *valid),
            (f"schedule, {h.gain_quantity} [{h.gain_unit}]", "—" if math.isnan(lo) else f"{fmt(lo)} to {fmt(hi)}",
             f"{h.points[0]} of {h.points[1]} points optimal"),
            (f"divergence, {div} {unit}", _point(h.divergence, "none at q > 0", ax.digits), h.divergence_basis)]
    fl_note = h.flutter_source
    if h.flutter is not None and math.isfinite(h.flutter) and not math.isnan(h.high):
        fl_note += ("; points above (1 - margin) x " + flut + f" = {ax.num(h.flutter_limit)} are static predictions "
                    "only" if h.high > h.flutter_limit * (1 + 1e-12) else "; beyond the valid range")
    rows.append((f"flutter, {flut} {unit}", _point(h.flutter, "none found", ax.digits), fl_note))
    rows.append((f"reversal of `{h.reference}` alone, {ax.symbol}_REV {unit}",
                 _point(h.reversal_reference, "none" if ax.symbol == "lambda" else "none below q_D", ax.digits),
                 h.reversal_basis))
    scale = max([1.0] + [abs(v) for v in h.schedule_range if math.isfinite(v)])
    for g in h.gains:
        tol = 1e-9 * scale  # solver noise of the schedule's own size (relative 1e-9)
        value = "—" if math.isnan(g.minimum) else f"{_small(g.minimum, tol)} to {_small(g.maximum, tol)}"
        where = "" if math.isnan(g.minimum) else (
            "the schedule is this baseline (to solver noise)" if max(abs(g.minimum), abs(g.maximum)) <= tol
            else f"least at {ax.at(g.min_at)}, most at {ax.at(g.max_at)}")
        rows.append((f"gain over `{g.baseline}`, {h.gain_quantity} [{h.gain_unit}]", value, where))
    binds = h.binding[:4]
    more = f"; {len(h.binding) - 4} more (`active_constraints`)" if len(h.binding) > 4 else ""
    rows.append(("binding limits (points)", ", ".join(f"`{b.name}` {b.points}" for b in binds) or "none",
                 "; ".join(f"`{b.name}` {ax.symbol} {fmt(b.first, ax.digits)} to {fmt(b.last, ax.digits)}" for b in binds)
                 + more))
    if h.shortfall is None:
        rows.append(("continuity shortfall s* [-]", "—", "not guarded (point by point, or min-effort / min-load)"))
    else:
        at = "" if h.shortfall_at is None else f"at {ax.at(h.shortfall_at)}; "
        rows.append(("continuity shortfall s* [-]", fmt(h.shortfall, 3),
                     f"{at}every point reaches at least (1 - s*) of its own pointwise optimum"))
    rc = h.rate_cost
    if rc is None:
        rows.append(("rate cost", "—", "no deflection rate"))
    else:
        word = "added" if rc.quantity in ("effort_deg", "root_bending_Nm") else "given up"
        at = "" if rc.at is None or abs(rc.maximum) <= rc.tolerance else f" at {ax.at(number(rc.at))}"
        rows.append((f"rate cost, {rc.quantity.rsplit('_', 1)[0]} {word} [{rc.unit}]",
                     f"{_small(rc.total, rc.tolerance)} in total",
                     f"at most {_small(rc.maximum, rc.tolerance)}{at} (against the schedule without the rate)"))
    return rows


def grid_figures(axis: Axis, x: Any, status: Sequence[Any], value: Any, active: Sequence[Any],
                 summary: Mapping[str, Any], at_key: str, tolerance: float) -> dict[str, Any]:
    """The :class:`Headline` fields every kind computes alike from its grid ``x``: ``schedule_range`` and
    ``points`` (of the optimal points with a finite ``value``), ``binding`` (``active``: names joined by ";"),
    ``shortfall`` and ``shortfall_at`` (``summary[at_key]``), ``rate_cost`` (solver ``tolerance``)."""
    value = np.asarray(value, float)
    good = (np.asarray([str(v) for v in status]) == "optimal") & np.isfinite(value)
    s, at = summary.get("continuity_shortfall"), summary.get(at_key)
    return {"schedule_range": (float(value[good].min()), float(value[good].max())) if good.any() else (math.nan,
                                                                                                     math.nan),
            "points": (int(good.sum()), len(good)), "binding": binding_limits(x, active),
            "shortfall": None if s is None else number(s), "shortfall_at": None if at is None else number(at),
            "rate_cost": normal_rate_cost(summary.get("rate_cost"), axis, tolerance)}


def headline_markdown(h: Headline) -> list[str]:
    """The headline table of report.md (the first screen, after the title)."""
    return [table(["figure", "value", "where / why"], _rows(h))]


def caveat(h: Headline, fallback: str) -> str:
    """The one caveat that matters most: no valid point; a weak continuity guarantee; unknown flutter;
    points past the flutter margin; else the kind's ``fallback``."""
    flut = h.symbols[1]
    if math.isnan(h.high):
        return "No grid point has a valid schedule (see Status)."
    if h.shortfall is not None and h.shortfall >= 0.5:
        return (f"**Warning:** the continuity guard's shortfall s* = {h.shortfall:.3g} is large: some point keeps "
                "only (1 - s*) of its own optimum (see Cost of continuity).")
    if h.flutter is None:
        return ("Flutter is unknown: the static model cannot see it, so the whole range is a static prediction that "
                "a flutter analysis must confirm.")
    if math.isfinite(h.flutter) and h.high > h.flutter_limit * (1 + 1e-12):
        return f"Points above (1 - margin) x {flut} are static predictions only, which the static model cannot check."
    return fallback


def headline_summary(h: Headline) -> dict[str, Any]:
    """summary.json's ``headline``: the same keys for every kind, each with its ``variable`` and ``unit``."""
    ax = h.axis
    on = {"variable": ax.variable, "unit": ax.unit}

    def extreme(which: str) -> dict[str, Any]:
        by = {g.baseline: {"value": getattr(g, "minimum" if which == "min" else "maximum"),
                           "at": getattr(g, f"{which}_at")} for g in h.gains}
        ok = [(k, v) for k, v in by.items() if math.isfinite(v["value"])]
        pick: tuple[str | None, dict[str, Any]] = (min if which == "min" else max)(
            ok, key=lambda kv: kv[1]["value"], default=(None, {}))
        return {**on, "quantity": h.gain_quantity, "quantity_unit": h.gain_unit, "baseline": pick[0],
                "value": pick[1].get("value"), "at": pick[1].get("at"), "by_baseline": by}

    rc = h.rate_cost
    lo, hi = h.schedule_range
    return {
        "valid_range": {**on, "low": h.low, "high": h.high, "ends_by": h.ends_by},
        "schedule": {"quantity": h.gain_quantity, "quantity_unit": h.gain_unit, "low": lo, "high": hi,
                     "points_optimal": h.points[0], "points": h.points[1]},
        "divergence": {**on, "value": h.divergence, "basis": h.divergence_basis},
        "flutter": {**on, "value": h.flutter, "source": h.flutter_source},
        "reversal_reference": {**on, "value": h.reversal_reference, "surface": h.reference},
        "gain_min": extreme("min"), "gain_max": extreme("max"),
        "binding_limits": {**on, "limits": {b.name: {"points": b.points, "first": b.first, "last": b.last}
                                            for b in h.binding}},
        "continuity_shortfall": {**on, "value": h.shortfall, "at": h.shortfall_at},
        "rate_cost": None if rc is None else {**on, "quantity": rc.quantity, "quantity_unit": rc.unit,
                                              "total": rc.total, "max": rc.maximum, "at": rc.at},
    }


def continuity_entry(axis: Axis, summary: Mapping[str, Any], rate_deg_per_unit: float | None,
                     rate_cost: RateCost | None, shortfall_at: float | None) -> dict[str, Any]:
    """summary.json's ``continuity``, the same keys for every kind, from the kind's own continuity keys in
    ``summary`` (``between_points``, ``q_margin``, ``between_points_max_violation``, ``contracted_by``,
    ``continuity_shortfall``): ``variable``, ``unit``, ``between_points``, ``q_margin``,
    ``deflection_rate_deg_per_unit`` (deg per unit of ``variable``), ``max_violation``, ``contracted_by`` (None
    where the path does not scale its commands),
    ``rate_cost`` ({"quantity", "unit", "total", "max", "at"}), ``shortfall`` (s*) and ``shortfall_at``."""
    return {"variable": axis.variable, "unit": axis.unit, "between_points": bool(summary.get("between_points")),
            "q_margin": number(summary.get("q_margin")), "deflection_rate_deg_per_unit": rate_deg_per_unit,
            "max_violation": summary.get("between_points_max_violation"),
            "contracted_by": summary.get("contracted_by"),
            "rate_cost": None if rate_cost is None else {"quantity": rate_cost.quantity, "unit": rate_cost.unit,
                                                         "total": rate_cost.total, "max": rate_cost.maximum,
                                                         "at": rate_cost.at},
            "shortfall": summary.get("continuity_shortfall"), "shortfall_at": shortfall_at}
