"""``report.md``, ``summary.json`` content and figure landmarks of an n-surface result (issue 10).

The tables are generated from the problem's surface list: one row per surface (its edge, chord
fraction, derivatives, servo and limits), and the schedule with each surface's deflection and gearing.
Degrees appear only here and in columns ending ``_deg``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import pandas as pd

from ..optimise.surfaces_schedule import SurfacesResult
from .markdown import fmt
from .validity import POINTWISE_NOTE, Landmarks

__all__ = ["surfaces_landmarks", "robust_summary", "reversal_lambda_reference_only", "surfaces_summary", "surfaces_report_markdown"]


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


def _count(values: Iterable[str]) -> dict[str, int]:
    out: dict[str, int] = {}
    for v in values:
        out[v] = out.get(v, 0) + 1
    return out


def surfaces_summary(res: SurfacesResult) -> dict[str, Any]:
    """``summary.json`` of an n-surface result (SI; lambdas [-])."""
    p = res.problem
    marks = surfaces_landmarks(res)
    lp = res.lp
    return {"name": p.name, "objective": p.objective, "surfaces": list(p.names), "reference": p.reference,
            "lambda_divergence": res.lambda_divergence, "lambda_flutter": marks.lambda_flutter,
            "lambda_reversal_reference_only": marks.lambda_reversal_r0,
            "lambda_reversal_r0": marks.lambda_reversal_r0,  # the same: every other surface at rest (index.csv)
            "divergence_margin": p.divergence_margin, "flutter_margin": p.flutter_margin,
            "limits": {lim.output: lim.bound for lim in p.limits},
            "status_counts": _count(res.status), "solver_status": lp.solver_status if lp else "",
            "iterations": lp.iterations if lp else 0, "solve_time_s": lp.solve_time if lp else 0.0,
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
            "worst_scenario_counts": _count(w for w in res.worst_scenario if w is not None),
            "scenario_changes": changes}


def _table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return out


def _deg(x: float | None) -> str:
    return "-" if x is None else fmt(math.degrees(x))


def _surfaces_section(res: SurfacesResult) -> list[str]:
    p = res.problem
    bounds = {lim.output: lim.bound for lim in p.limits}
    rows = []
    for s in p.surfaces:
        rows.append((f"`{s.name}`" + (" (reference)" if s.name == p.reference else ""), s.edge,
                     fmt(s.chord_fraction), fmt(s.cl), fmt(s.cm), fmt(s.ch_alpha), fmt(s.ch_self),
                     "rigid" if not s.compliant else fmt(s.stiffness), _deg(bounds.get(s.name)),
                     _deg(bounds.get(f"{s.name}_cmd")), fmt(bounds.get(f"{s.name}_hinge_moment", math.nan))))
    header = ("surface", "edge", "c_s/c", "cl [1/rad]", "cm [1/rad]", "ch_alpha", "ch_self", "servo [N m/rad]",
              "deflection limit [deg]", "command limit [deg]", "torque limit [N m]")
    return ["## Surfaces", "", *_table(header, rows), ""]


def _landmarks_section(res: SurfacesResult) -> list[str]:
    m = surfaces_landmarks(res)
    p = res.problem
    sec = p.section
    lines = ["## Section and landmarks", "",
             f"chord {fmt(sec.chord)} m, span {fmt(sec.span)} m, k_alpha {fmt(sec.k_alpha)} N m/rad, "
             f"e/c {fmt(sec.e_over_c)}, C_l_alpha {fmt(sec.cl_alpha)} /rad, C_m_alpha {fmt(sec.cm_alpha)} /rad.", "",
             f"- lambda_DIV ({m.effective_label if res.scenarios else 'the section' + chr(39) + 's system'}, servos as "
             f"given): {fmt(m.lambda_divergence)}",
             f"- lambda_REV of `{p.reference}` alone (rigid servo): {fmt(m.lambda_reversal_r0)}",
             f"- lambda_F ([limits] flutter_lambda): {fmt(m.lambda_flutter)}",
             f"- statuses: {', '.join(f'{k} {v}' for k, v in _count(res.status).items())}", ""]
    return lines


def _schedule_section(res: SurfacesResult, schedule: pd.DataFrame) -> list[str]:
    names = res.problem.names
    header = ["lambda", "lift [N]", *(f"{n} [deg]" for n in names),
              *(f"{n} gearing" for n in names if n != res.problem.reference), "status", "binding"]
    rows = []
    for _, r in schedule.iterrows():
        rows.append([fmt(r["lambda"]), fmt(r["lift_N"]), *(fmt(r[f"{n}_deg"]) for n in names),
                     *(fmt(r[f"{n}_gearing"]) for n in names if n != res.problem.reference), r["status"],
                     str(r["active_constraints"]).replace(";", ", ") or "-"])
    return ["## Schedule", "", *_table(header, rows), ""]


def _scenarios_section(res: SurfacesResult) -> list[str]:
    """robust-max-lift: the scenarios and, per lambda, each scenario's lift at the robust commands."""
    if not res.scenarios:
        return []
    changes = {sc.name: sc.changes for sc in res.problem.scenarios}
    worst = _count(w for w in res.worst_scenario if w is not None)
    rows = [(f"`{sc.name}`", "; ".join(changes.get(sc.name, ())) or "the file's section and surfaces",
             fmt(sc.lambda_divergence), worst.get(sc.name, 0)) for sc in res.scenarios]
    out = ["## Scenarios", "",
           f"robust-max-lift: one set of commands per lambda satisfies every limit in all {len(res.scenarios)} "
           "scenarios and maximises the smallest scenario lift (each scenario's own system re-solved at the "
           "commands and certified). The schedule's columns are the nominal scenario's; `worst_lift_N` and "
           "`worst_scenario` in schedule.csv, every scenario's response in scenarios.csv.", "",
           *_table(("scenario", "changes from the nominal", "lambda_DIV", "points where it is the worst"), rows), ""]
    lam, w, ws = res.problem.lambdas, res.worst_lift, res.worst_scenario
    body = [[fmt(lam[i]), fmt(w[i]), ws[i] or "-", *(fmt(sc.output("lift")[i]) for sc in res.scenarios),
             res.status[i]] for i in range(lam.shape[0])]
    header = ["lambda", "worst lift [N]", "worst scenario", *(f"lift `{sc.name}` [N]" for sc in res.scenarios), "status"]
    return out + _table(header, body) + [""]


def surfaces_report_markdown(res: SurfacesResult, schedule: pd.DataFrame,
                             captions: Sequence[tuple[str, str]] = ()) -> str:
    """``report.md`` of an n-surface result; ``captions`` = (file name, caption) of ``figures/*.png``."""
    p = res.problem
    lift = schedule["lift_N"].to_numpy(float)
    ok = np.isfinite(lift)
    best = f"largest lift {fmt(float(np.max(lift[ok])))} N" if ok.any() else "no solved point"
    out = [f"# {p.name}", "", POINTWISE_NOTE, "", p.description, "",
           f"Objective `{p.objective}`, {len(p.surfaces)} surfaces, gearings relative to `{p.reference}`; {best}.", "",
           *_surfaces_section(res), *_landmarks_section(res)]
    if captions:
        out += ["## Figures", ""]
        out += [f"![{c}](figures/{n})\n\n*{c}*\n" for n, c in captions]
    out += _scenarios_section(res)
    out += _schedule_section(res, schedule)
    return "\n".join(out)

