"""``report.md``, ``summary.json`` content and figure landmarks of an n-surface result (issue 10).

The tables are generated from the problem's surface list: one row per surface (its edge, chord
fraction, derivatives, servo and limits), the gains over the fixed-gearing baselines
(:func:`surfaces_gains`: the schedule's lift minus each baseline's at the points both solve), and the
schedule with each surface's deflection and gearing.
Degrees appear only here and in columns ending ``_deg``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import pandas as pd

from ..options import Status
from ..optimise.pair_rows import rate_cost
from ..optimise.margin import valid_range
from ..optimise.surfaces.baselines import HELD_CAP_NAME, gearing_reversal_lambda
from ..optimise.surfaces.schedule import SurfacesResult
from ..optimise.surfaces.check import unlimited_surfaces
from ..optimise.tie_break import degenerate_summary
from .document import GAINS_TEXT, Document, frame_table, SurfaceRow, count, gain_table, rate_cost_text, render, section
from .headline import (LAMBDA, Headline, caveat, continuity_entry, ends_text, fmt, grid_figures,
                       headline_summary, table)
from .tables import GainFigures, gain_stats
from .validity import BASELINE_RATE_NOTE, Landmarks, continuity_sentence, shortfall_sentence

Section = tuple[str, tuple[str, ...]]

__all__ = ["surfaces_landmarks", "reversal_lambda_reference_only", "surfaces_summary", "surfaces_report_markdown",
           "continuity_summary", "surfaces_headline", "SurfacesGain", "surfaces_gains", "robust_summary", "shortfall_summary"]


@dataclass(frozen=True, kw_only=True)
class SurfacesGain(GainFigures):
    """An n-surface baseline's gains: ``baseline`` its label (``baselines.csv``), ``gearing`` its actual-deflection
    ratios by surface [-], ``r`` 0.0 for the reference alone (index.csv's r = 0 gains), else None."""

    baseline: str
    gearing: dict[str, float]
    r: float | None


def surfaces_gains(res: SurfacesResult) -> list[SurfacesGain]:
    """The schedule's lift against every baseline of ``res``, in the baselines' order."""
    p = res.problem
    lam = p.lambdas
    lift = np.where([st == Status.OPTIMAL for st in res.status], res.output("lift"), np.nan)
    out = []
    for b in res.baselines:
        g = dict(zip(b.inputs, (float(v) for v in b.direction)))
        out.append(SurfacesGain(baseline=b.label, gearing=g, r=0.0 if b.label == f"{p.reference} alone" else None,
                                lambda_reversal=gearing_reversal_lambda(p, g, res.lambda_divergence),
                                **gain_stats(lam, lift, b.output("lift"), b.stick)))
    return out


def reversal_lambda_reference_only(res: SurfacesResult) -> float:
    """lambda_REV of the reference surface alone on the section (rigid servo), inf if it does not reverse.

    Lift of a unit deflection vanishes where C_l,ref (1 - lambda (e/c C_l_alpha + C_m_alpha)) + lambda
    C_l_alpha (e/c C_l,ref + C_m,ref) = 0, i.e. lambda = -C_l,ref / (C_l_alpha C_m,ref - C_l,ref C_m_alpha)
    (Eq. 7 of the paper for the TE surface; independent of e/c). NaN for a compliant reference servo.
    """
    p = res.problem
    ref = p.surfaces[p.names.index(p.reference)]
    if ref.compliant:
        return math.nan
    den = p.section.cl_alpha * ref.cm - ref.cl * p.section.cm_alpha
    lam = -ref.cl / den if den != 0 else math.inf
    return lam if lam > 0 else math.inf


def surfaces_landmarks(res: SurfacesResult) -> Landmarks:
    """The marks of the figures: the system's divergence lambda (servos as given), lambda_F, the margins."""
    p = res.problem
    lf = p.flutter_lambda if p.flutter_lambda is not None else math.inf
    label = f"smallest over the {len(res.scenarios)} scenarios" if res.scenarios else "the section's system"
    return Landmarks(lambda_divergence=res.lambda_divergence, lambda_divergence_effective=res.lambda_divergence,
                     effective_label=label, divergence_margin=p.divergence_margin,
                     lambda_flutter=lf, flutter_source="[limits] flutter_lambda" if math.isfinite(lf) else "",
                     flutter_margin=p.flutter_margin, lambda_reversal_r0=reversal_lambda_reference_only(res))


def continuity_summary(res: SurfacesResult) -> dict[str, Any]:
    """The te/le summary keys of continuity and validity (same names, docs/contract.md): ``valid_range``,
    ``between_points``, ``q_margin``, ``deflection_rate_deg`` [deg per unit lambda] or None,
    ``between_points_max_violation`` (the dense check of the interpolated schedule, relative to each limit) and
    ``between_points_check = {"lambda", "limit", "points"}``, ``rate_cost`` (lift given up to the rate rows
    against the same schedule without them [N]) or None; the guard's ``continuity_shortfall`` and
    ``continuity_shortfall_lambda`` (:func:`shortfall_summary`)."""
    p = res.problem
    lp = res.lp
    chk = lp.between_check if lp is not None else None
    lift = res.output("lift")
    return {"valid_range": valid_range(p.lambdas, res.status), "between_points": p.between_points,
            "q_margin": p.q_margin,
            "deflection_rate_deg": None if p.deflection_rate is None else math.degrees(p.deflection_rate),
            "between_points_max_violation": None if lp is None else lp.between_max_violation,
            "contracted_by": 1.0 if lp is None else lp.contracted_by,
            "between_points_check": None if chk is None else {"lambda": chk["x"], "limit": chk["limit"],
                                                              "points": chk["points"]},
            "rate_cost": None if res.pointwise_lift is None else rate_cost(p.lambdas, lift, res.pointwise_lift),
            **shortfall_summary(res), **degenerate_summary(None if lp is None else lp.degenerate,
                                                           p.lambdas[np.isin(p.q, lp.q)] if lp is not None else p.lambdas,
                                                           p.tie_break, None if lp is None else lp.tie_break,
                                                           None if lp is None else lp.tie_break_rel)}


def shortfall_summary(res: SurfacesResult) -> dict[str, Any]:
    """``continuity_shortfall`` (the guard's s* [-], :class:`~gearing_opt.optimise.pointwise.SystemLPResult`;
    None for min-effort and where nothing is solved) and ``continuity_shortfall_lambda`` (where the schedule's
    relative shortfall is largest; None when s* is 0 or None)."""
    lp = res.lp
    if lp is None:
        return {"continuity_shortfall": None, "continuity_shortfall_lambda": None}
    s, k = lp.continuity_shortfall, lp.continuity_shortfall_index
    lam = None if k is None else float(res.problem.lambdas[int(np.argmin(np.abs(res.problem.q - lp.q[k])))])
    return {"continuity_shortfall": s, "continuity_shortfall_lambda": lam}


def surfaces_summary(res: SurfacesResult) -> dict[str, Any]:
    """``summary.json`` of an n-surface result (SI; lambdas [-]), with the ``headline`` and ``continuity`` entries
    every kind has (:mod:`.headline`)."""
    p = res.problem
    marks = surfaces_landmarks(res)
    lp = res.lp
    cont = continuity_summary(res)
    head = surfaces_headline(res, cont)
    return {**cont, "headline": headline_summary(head),
            "continuity": continuity_entry(LAMBDA, cont, cont["deflection_rate_deg"], head.rate_cost, head.shortfall_at),
            "name": p.name, "objective": p.objective, "surfaces": list(p.names), "reference": p.reference,
            "lambda_divergence": res.lambda_divergence, "lambda_flutter": marks.lambda_flutter,
            "lambda_reversal_reference_only": marks.lambda_reversal_r0,
            "lambda_reversal_r0": marks.lambda_reversal_r0,  # the same: every other surface at rest (index.csv)
            "divergence_margin": p.divergence_margin, "flutter_margin": p.flutter_margin,
            "limits": {lim.output: lim.bound for lim in p.limits},
            "status_counts": count(res.status), "solver_status": lp.solver_status if lp else "",
            "iterations": lp.iterations if lp else 0, "solve_time_s": lp.solve_time if lp else 0.0,
            "gains": [asdict(g) for g in surfaces_gains(res)],
            **robust_summary(res)}


def robust_summary(res: SurfacesResult) -> dict[str, Any]:
    """robust-max-lift's ``summary.json`` keys ({} for the other objectives): ``scenarios`` (names, nominal
    first), ``lambda_divergence_scenarios`` {name: lambda_DIV} (``lambda_divergence`` is the smallest),
    ``worst_scenario_counts`` {name: solved points where it has the smallest lift}, ``scenario_changes``
    {name: [what differs from the nominal]}."""
    if not res.scenarios:
        return {}
    changes = {sc.name: list(sc.changes) for sc in res.problem.scenarios}
    return {"scenarios": [sc.name for sc in res.scenarios],
            "lambda_divergence_scenarios": {sc.name: sc.lambda_divergence for sc in res.scenarios},
            "worst_scenario_counts": count(w for w in res.worst_scenario if w is not None),
            "scenario_changes": changes}


def _surface_rows(res: SurfacesResult) -> tuple[SurfaceRow, ...]:
    p = res.problem
    bounds = {lim.output: lim.bound for lim in p.limits}
    return tuple(SurfaceRow(f"`{s.name}`" + (" (reference)" if s.name == p.reference else ""), s.edge,
                            s.chord_fraction, s.cl, s.cm, "rigid" if not s.compliant else fmt(s.stiffness),
                            (bounds.get(s.name), bounds.get(f"{s.name}_cmd"), bounds.get(f"{s.name}_hinge_moment")),
                            (s.ch_alpha, s.ch_self)) for s in p.surfaces)


def _schedule_section(res: SurfacesResult, schedule: pd.DataFrame) -> Section:
    names, ref = res.problem.names, res.problem.reference
    binding = [str(a).replace(";", ", ") or "-" for a in schedule["active_constraints"]]
    return section("Schedule", frame_table(schedule.assign(binding=binding), {
        "lambda": "lambda", "lift_N": "lift [N]", **{f"{n}_deg": f"{n} [deg]" for n in names},
        **{f"{n}_gearing": f"{n} gearing" for n in names if n != ref}, "status": "status", "binding": "binding"}))


def surfaces_headline(res: SurfacesResult, summary: Mapping[str, Any]) -> Headline:
    """The headline figures of an n-surface result (:mod:`.headline`): lambda [-], lift gains [N]."""
    p, m = res.problem, surfaces_landmarks(res)
    vr = summary["valid_range"]
    ok = vr["lambda_high"] is not None
    u = {float(lv): float(v) for lv, v in zip(p.lambdas, p.velocity)}
    lift = res.output("lift")
    lf = m.lambda_flutter
    return Headline(
        axis=LAMBDA, low=float(vr["lambda_low"]) if ok else math.nan, high=float(vr["lambda_high"]) if ok else math.nan,
        ends_by=vr["ends_by"], velocity=(u[vr["lambda_low"]], u[vr["lambda_high"]]) if ok else None,
        ends=ends_text(vr["ends_by"], LAMBDA, (m.divergence_margin, m.divergence_limit, "lambda_DIV"),
                       (m.flutter_margin, m.flutter_limit, "lambda_F"), p.q_margin)
        if ok else f"every grid point is excluded ({vr['ends_by']})",
        divergence=m.lambda_divergence, divergence_basis=m.effective_label + ", servos as given",
        flutter=lf if math.isfinite(lf) else None,
        flutter_source=m.flutter_source if math.isfinite(lf) else "the static model cannot see flutter: no flutter "
                                                                 "point is given (`[limits] flutter_lambda`)",
        flutter_limit=m.flutter_limit, reference=p.reference, reversal_reference=m.lambda_reversal_r0,
        reversal_basis="every other surface at rest, rigid servo (Eq. 7 for a TE reference)",
        gain_quantity="lift", gain_unit="N",
        gains=tuple(g.gain(g.baseline) for g in surfaces_gains(res)),
        **grid_figures(LAMBDA, p.lambdas, res.status, lift, [";".join(a) for a in res.active], summary,
                       "continuity_shortfall_lambda", 1e-6 * max(float(np.nanmax(np.abs(lift), initial=0.0)), 1e-9)))


def _unlimited_sentence(res: SurfacesResult) -> str:
    """" **Unlimited surface:** ..." for each surface without a deflection or command limit that the schedule
    deflects: how far, where; the linear derivatives are used there ("" when there is none)."""
    out = ""
    for name in unlimited_surfaces(res.problem):
        d = np.abs(np.degrees(res.output(name)))
        if not np.any(np.isfinite(d)):
            continue
        k = int(np.nanargmax(d))
        out += (f" **Unlimited surface:** `{name}` has no `deflection_deg` or `command_deg`; the schedule deflects it "
                f"up to {d[k]:.3g} deg (lambda = {fmt(float(res.problem.lambdas[k]))}), where its linear derivatives "
                "are used as they are.")
    return out


def _rate_cost_section(summary: dict[str, Any], head: Headline) -> Section:
    """The "Cost of continuity" section: the rate's cost and, with coupling rows, the continuity guard."""
    coupled = summary.get("between_points") or summary.get("deflection_rate_deg") is not None
    lam = summary.get("continuity_shortfall_lambda")
    rate = f"`deflection_rate_deg` = {fmt(summary['deflection_rate_deg'])} deg per unit lambda"
    return section("Cost of continuity", rate_cost_text(head.rate_cost, LAMBDA, rate),
                   shortfall_sentence(summary, "" if lam is None else f"lambda = {fmt(lam)}") if coupled else "")


def _gains_section(res: SurfacesResult) -> Section:
    gains = surfaces_gains(res)
    text = GAINS_TEXT.format(what="ratios of actual deflections")
    if res.problem.holds_reference:
        text += (f" Held objective: every baseline's reference deflection is also capped at the held "
                 f"{fmt(math.degrees(res.problem.held or 0.0))} deg (`{HELD_CAP_NAME}`), so it flies the reference "
                 "as the schedule does wherever its other limits allow: like with like.")
    if res.problem.deflection_rate is not None:
        text += f" {BASELINE_RATE_NOTE}"
    if res.scenarios:
        text += (" Robust schedule: the baselines fly the nominal scenario under the nominal limits only (a "
                 "baseline may break another scenario's limits) and the gains compare nominal lifts, which favours "
                 "the baselines.")
    rows = [(g.baseline, ", ".join(f"{n} {fmt(v)}" for n, v in g.gearing.items() if v != 0.0), g.lambda_reversal,
             g.first_reversal, g.stick_reversed_from, g.mean_gain_N, g.min_gain_N, g.points) for g in gains]
    return section("Gains over the baselines", text, gain_table(rows)) if gains else section("Gains")


def _scenarios_section(res: SurfacesResult) -> Section:
    """robust-max-lift: the scenarios and, per lambda, each scenario's lift at the robust commands."""
    if not res.scenarios:
        return section("Scenarios")
    changes = {sc.name: sc.changes for sc in res.problem.scenarios}
    worst = count(w for w in res.worst_scenario if w is not None)
    rows = [(f"`{sc.name}`", "; ".join(changes.get(sc.name, ())) or "the file's section and surfaces",
             sc.lambda_divergence, worst.get(sc.name, 0)) for sc in res.scenarios]
    lam, w, ws = res.problem.lambdas, res.worst_lift, res.worst_scenario
    body = [[lam[i], w[i], ws[i] or "-", *(sc.output("lift")[i] for sc in res.scenarios), res.status[i]]
            for i in range(lam.shape[0])]
    header = ["lambda", "worst lift [N]", "worst scenario", *(f"lift `{sc.name}` [N]" for sc in res.scenarios), "status"]
    return section("Scenarios",
                   f"robust-max-lift: one set of commands per lambda satisfies every limit in all {len(res.scenarios)} "
                   "scenarios and maximises the smallest scenario lift (each scenario's own system re-solved at the "
                   "commands and certified). The schedule's columns are the nominal scenario's; `worst_lift_N` and "
                   "`worst_scenario` in schedule.csv, every scenario's response in scenarios.csv.",
                   table(("scenario", "changes from the nominal", "lambda_DIV", "points where it is the worst"), rows),
                   table(header, body))


def surfaces_report_markdown(res: SurfacesResult, schedule: pd.DataFrame,
                             captions: Sequence[tuple[str, str]] = ()) -> str:
    """``report.md`` of an n-surface result (:func:`~.document.render`); ``captions`` = (file name, caption) of
    ``figures/*.png``."""
    p, sec = res.problem, res.problem.section
    summary = continuity_summary(res)
    head = surfaces_headline(res, summary)
    prose = (f"{len(p.surfaces)} control surfaces ({', '.join(f'`{n}`' for n in p.names)}) on one typical section, "
             f"gearings relative to `{p.reference}`, scheduled over lambda = q S c / k_alpha: objective "
             f"`{p.objective}`, {len(p.lambdas)} points. "
             + caveat(head, "The derivatives superpose linearly (attached flow): the |alpha|, incidence and deflection "
                            "limits are what keep them valid."))
    rate = summary["deflection_rate_deg"]
    validity = continuity_sentence(summary, "lambda", "" if rate is None else f"{fmt(rate)} deg per unit lambda")
    problem = (p.description, f"- Section: chord {fmt(sec.chord)} m, span {fmt(sec.span)} m, k_alpha "
               f"{fmt(sec.k_alpha)} N m/rad, e/c {fmt(sec.e_over_c)}, C_l_alpha {fmt(sec.cl_alpha)} /rad, C_m_alpha "
               f"{fmt(sec.cm_alpha)} /rad.\n- Statuses: {', '.join(f'{k} {v}' for k, v in count(res.status).items())}.")
    return render(Document(p.name, head, prose, validity + _unlimited_sentence(res), problem, _surface_rows(res),
                           (_rate_cost_section(summary, head),), tuple(captions),
                           (_gains_section(res), _scenarios_section(res), _schedule_section(res, schedule)),
                           ("ch_alpha", "ch_self")))
