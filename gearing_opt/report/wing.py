"""Tables, report and files of a wing result (issue 12): ``schedule.csv``, ``baselines.csv``,
``gains.csv``, ``summary.json``, ``report.md`` and ``figures/*.png``, written whole or not at all.

``schedule.csv`` columns: ``dynamic_pressure_Pa, velocity_m_s, roll_moment_Nm, lift_N, tip_twist_deg,
root_bending_Nm, root_torsion_Nm, status, active_constraints``, then per surface ``<name>_deg`` (actual),
``<name>_cmd_deg``, ``<name>_gearing`` (actual over the reference's) and ``<name>_hinge_moment_Nm`` (when
its hinge slopes are known), then per leading-edge surface ``<name>_incidence_deg`` (alpha_n - delta, signed, on
the strip of its span where its magnitude is largest: what ``[limits] le_incidence_deg`` bounds);
``roll_target_Nm`` for min-effort and min-load. Active constraints are the
limit (output) names joined by ``;``. ``baselines.csv`` (long): ``baseline, dynamic_pressure_Pa,
reference_command_deg, stick, roll_moment_Nm, binding``, then ``<name>_deg`` per surface (its actual deflection):
the signed command of the reference surface (every surface at command times its gearing) and ``stick`` = -1 where
the baseline flies the stick reversed (past its reversal, as the section's fair baselines do), +1 otherwise. ``gains.csv``: the schedule's roll over the best
baseline's at each point; for min-effort the best baseline's effort (sum |delta|, rad) at the same roll target
over the schedule's (:func:`gains_table`). CSV floats ``%.10g``; degrees only in columns ending ``_deg``.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import uuid
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import pandas as pd

from ..blas import single_blas_thread
from ..optimise.margin import valid_range
from ..optimise.tie_break import degenerate_summary
from ..optimise.wing.schedule import WingResult
from ..wing.geometry import le_incidence_strips
from ..wing.strip import lift_factor
from .document import Document, SurfaceRow, frame_table, rate_cost_text, render, section
from .headline import (PRESSURE, Headline, caveat, continuity_entry, ends_text, fmt, gain_of,
                       grid_figures, headline_summary, table)
from .validity import BASELINE_RATE_NOTE, caption_note, continuity_sentence, shortfall_sentence

Section = tuple[str, tuple[str, ...]]

__all__ = ["validity_sentence", "flutter_sentence", "continuity_summary", "rate_cost", "schedule_table",
           "baseline_table", "gains_table", "wing_report_markdown", "wing_headline", "render_wing_result", "wing_tables",
           "wing_summary", "refined_summary", "refined_sentence",
           "write_wing_result", "SCHEDULE_FIRST_COLUMNS"]

#: the aerodynamic model of each ``[wing] aerodynamics`` (and strip theory's ``lift_slope``) and what it
#: neglects, one sentence each
_AERO_SENTENCE = {
    "strip": "strip theory (C_l_alpha {m.cl_alpha:.4g} /rad on {m.stations} strips normal to the elastic axis; it "
             "neglects the spanwise induced downwash, so for moderate aspect ratio it over-predicts the lift slope "
             "and puts reversal and divergence low)",
    "strip-helmbold": "strip theory with Helmbold's finite-aspect-ratio factor {k:.4g} on the lift slopes (C_l_alpha "
                      "{m.cl_alpha:.4g} /rad, {m.stations} strips normal to the elastic axis; one factor for the "
                      "whole wing: it neglects how the induced downwash varies along the span, towards the tip and "
                      "at surface edges)",
    "vlm": "vortex lattice ({m.stations} x {m.chordwise_panels} panels, streamwise; it neglects thickness, "
           "viscosity and wake roll-up (small angles, planar wake) and uses no section cl, cm or C_l_alpha)",
}

#: the first columns of schedule.csv, in order
SCHEDULE_FIRST_COLUMNS: tuple[str, ...] = ("dynamic_pressure_Pa", "velocity_m_s", "roll_moment_Nm", "lift_N",
                                           "tip_twist_deg", "root_bending_Nm", "root_torsion_Nm", "status",
                                           "active_constraints")


def schedule_table(res: WingResult) -> pd.DataFrame:
    """The schedule, one row per dynamic pressure (module docstring)."""
    s, p = res.schedule, res.problem
    cols: dict[str, object] = {
        "dynamic_pressure_Pa": p.q, "velocity_m_s": p.velocity, "roll_moment_Nm": s.output("roll_moment"),
        "lift_N": s.output("lift"), "tip_twist_deg": np.degrees(s.output("tip_twist")),
        "root_bending_Nm": s.output("root_bending"), "root_torsion_Nm": s.output("root_torsion"),
        "status": list(s.status_values()), "active_constraints": [";".join(a) for a in s.active]}
    for n in p.model.names:
        cols[f"{n}_deg"] = np.degrees(s.output(n))
        cols[f"{n}_cmd_deg"] = np.degrees(s.output(f"{n}_cmd"))
        cols[f"{n}_gearing"] = res.gearing(n)
        if f"{n}_hinge_moment" in res.system.outputs:
            cols[f"{n}_hinge_moment_Nm"] = s.output(f"{n}_hinge_moment")
    for n, names in _le_incidence_outputs(res).items():
        y = np.stack([s.output(o) for o in names], axis=1)
        cols[f"{n}_incidence_deg"] = np.degrees(y[np.arange(y.shape[0]), np.argmax(np.abs(y), axis=1)])
    if res.target is not None:
        cols["roll_target_Nm"] = res.target
    pw = res.pointwise
    if pw is not None:
        name, unit = _objective(res)
        cols[f"pointwise_{name}"] = np.degrees(pw) if unit == "deg" else pw
    return pd.DataFrame(cols)


def _le_incidence_outputs(res: WingResult) -> dict[str, list[str]]:
    """Leading-edge surface name -> its ``<name>_incidence_<k>`` outputs (alpha_n - delta on each strip it covers)."""
    out: dict[str, list[str]] = {}
    for j, _, name in le_incidence_strips(res.problem.model):
        out.setdefault(res.problem.model.names[j], []).append(name)
    return out


#: objective -> (column stem of its value, unit, maximised): roll, lift, min-effort's effort (sum of |delta| over the
#: surfaces other than the held reference) and min-load's |root bending|
_OBJECTIVE_VALUE = {"max-roll": ("roll_moment_Nm", "N m", True), "max-lift": ("lift_N", "N", True),
                    "min-effort": ("effort_deg", "deg", False), "min-load": ("root_bending_Nm", "N m", False)}


def _objective(res: WingResult) -> tuple[str, str]:
    """The schedule objective's column stem and unit (:data:`_OBJECTIVE_VALUE`)."""
    name, unit, _ = _OBJECTIVE_VALUE[res.problem.objective]
    return name, unit


def rate_cost(res: WingResult) -> dict[str, object] | None:
    """What the rate rows cost against the same schedule without them (None without a rate): ``output``
    (the objective's column stem), ``total_given_up`` and ``max_given_up`` (roll [N m] or lift [N] given up;
    min-effort: effort [deg] added; min-load: |root bending| [N m] added) and ``dynamic_pressure_at_max_Pa``."""
    s, pw = res.schedule, res.pointwise
    if pw is None:
        return None
    name, unit, up = _OBJECTIVE_VALUE[res.problem.objective]
    gap = pw - s.objective if up else s.objective - pw
    gap = np.degrees(gap) if unit == "deg" else gap
    ok = np.isfinite(gap)
    if not ok.any():
        return {"output": name, "total_given_up": 0.0, "max_given_up": 0.0, "dynamic_pressure_at_max_Pa": None}
    k = int(np.argmax(np.where(ok, gap, -np.inf)))
    return {"output": name, "total_given_up": float(np.sum(gap[ok])), "max_given_up": float(gap[k]),
            "dynamic_pressure_at_max_Pa": float(res.problem.q[k])}


def continuity_summary(res: WingResult) -> dict[str, object]:
    """The te/le summary keys of continuity (same names, docs/contract.md; the schedule variable is q):
    ``valid_range`` ({"dynamic_pressure_low_Pa", "dynamic_pressure_high_Pa", "ends_by"}), ``between_points``,
    ``q_margin``, ``deflection_rate_deg_per_kPa`` (None without), ``between_points_max_violation`` (the dense
    check, relative to each limit; None for min-load, solved point by point), ``between_points_check``
    ({"dynamic_pressure_Pa", "limit", "points"}), ``rate_cost`` (:func:`rate_cost`), the guard's
    ``continuity_shortfall`` (s* [-], :class:`~gearing_opt.optimise.pointwise.SystemLPResult`; None for
    min-effort and min-load) and ``continuity_shortfall_dynamic_pressure_Pa`` (where the schedule's relative
    shortfall is largest; None when s* is 0 or None)."""
    p, s = res.problem, res.schedule
    vr = valid_range(p.q, list(s.status_values()))
    chk = s.between_check
    return {"valid_range": {"dynamic_pressure_low_Pa": vr["lambda_low"], "dynamic_pressure_high_Pa": vr["lambda_high"],
                            "ends_by": vr["ends_by"]},
            "between_points": p.between_points, "q_margin": p.q_margin,
            "deflection_rate_deg_per_kPa": None if p.deflection_rate is None
            else float(f"{math.degrees(p.deflection_rate) * 1e3:.12g}"),
            "between_points_max_violation": s.between_max_violation,
            "contracted_by": s.contracted_by,
            "between_points_check": None if chk is None else {"dynamic_pressure_Pa": chk["q"], "limit": chk["limit"],
                                                              "points": chk["points"]},
            "rate_cost": rate_cost(res),
            "continuity_shortfall": s.continuity_shortfall,
            "continuity_shortfall_dynamic_pressure_Pa": None if s.continuity_shortfall_index is None
            else float(s.q[s.continuity_shortfall_index]),
            **degenerate_summary(s.degenerate, s.q, p.tie_break, s.tie_break, s.tie_break_rel)}


def refined_summary(res: WingResult) -> dict[str, object]:
    """The summary keys of the refined-mesh check (docs/contract.md): ``refined_mesh_max_violation`` (relative to
    each limit, clipped at 0), ``refined_mesh`` ({"stations", "chordwise_panels"}) and ``refined_mesh_check``
    ({"dynamic_pressure_Pa", "limit", "points"}); None where the result has no check."""
    r = res.refined
    return {"refined_mesh_max_violation": None if r is None else r.max_violation,
            "refined_mesh": None if r is None else {"stations": r.stations, "chordwise_panels": r.chordwise_panels},
            "refined_mesh_check": None if r is None else r.as_dict()}


def refined_sentence(res: WingResult) -> str:
    """The report's line on the refined-mesh check ("" without one)."""
    r = res.refined
    if r is None:
        return ""
    own = res.schedule.between_max_violation
    where = f" ({r.limit} at q = {r.q:.5g} Pa)" if r.q is not None else " (no limit exceeded)"
    return (f"On the same wing with twice the stations ({r.stations}; per-strip limits from the coarse strip "
            f"containing each strip) the schedule's largest limit violation is {r.max_violation:.3g}{where}"
            + ("" if own is None else f", against {own:.3g} on the model's own {res.problem.model.stations} stations")
            + (": the limits are met to the model's discretisation, not beyond it." if r.max_violation > 1e-3 else "."))


def baseline_table(res: WingResult) -> pd.DataFrame:
    """Every baseline at every point (long format), with each surface's actual deflection ``<name>_deg`` last
    (the system's response to the baseline's commands, kept from its certification where the result has it;
    NaN where the point is excluded)."""
    q, names = res.problem.q, res.problem.model.names
    frames = []
    for b in res.baselines:
        cmd = np.asarray(b.command, float)
        ok = np.isfinite(cmd)
        u = np.where(ok, cmd, 0.0)[:, None] * np.array([b.gearing[n] for n in names])[None, :]
        y = res.system.response(q, u) if b.values is None else b.values
        cols: dict[str, object] = {"baseline": b.label, "dynamic_pressure_Pa": q,
                                   "reference_command_deg": np.degrees(cmd), "stick": b.stick,
                                   "roll_moment_Nm": b.roll, "binding": list(b.binding)}
        for n in names:
            cols[f"{n}_deg"] = np.where(ok, np.degrees(y[:, res.system.find_output(n)]), np.nan)
        frames.append(pd.DataFrame(cols))
    return pd.concat(frames, ignore_index=True)


def gains_table(res: WingResult) -> pd.DataFrame:
    """The schedule's roll over the best baseline's (and which baseline) at each point.

    min-effort (the roll is the target, not a maximum): the effort, sum of |delta| over every surface [rad],
    of the schedule and of each baseline scaled to the same target where it reaches it within its limits;
    ``gain`` is the best baseline's effort over the schedule's (> 1: the schedule needs less deflection), NaN where
    no baseline reaches the target. The schedule holds the reference at ``held``; a baseline may deflect it further
    (within its limit), so ``gain`` < 1 is the deflection the held reference costs. ``gain_reference_held`` (with
    ``best_baseline_reference_held``, ``best_baseline_reference_held_effort_rad``) counts only baselines that deflect
    the reference no more than ``held`` (the schedule holds it at exactly ``held``; a baseline may fly it lower):
    an upper cap on the baselines, not a like-for-like comparison (>= ``gain``)."""
    if res.problem.objective == "min-effort" and res.target is not None:
        return _effort_table(res)
    rolls = np.stack([b.roll for b in res.baselines], axis=1)
    ok = np.isfinite(rolls).any(axis=1)
    best = np.where(ok, np.nanmax(np.where(np.isfinite(rolls), rolls, -np.inf), axis=1), np.nan)
    arg = np.argmax(np.where(np.isfinite(rolls), rolls, -np.inf), axis=1)
    roll = res.schedule.output("roll_moment")
    with np.errstate(all="ignore"):
        gain = np.where(best > 0, roll / best, np.nan)
    return pd.DataFrame({"dynamic_pressure_Pa": res.problem.q, "roll_moment_Nm": roll, "best_baseline_roll_Nm": best,
                         "best_baseline": [res.baselines[k].label if ok[i] else "" for i, k in enumerate(arg)],
                         "gain": gain})


def _baseline_efforts(res: WingResult) -> tuple[np.ndarray, np.ndarray]:
    """(nq, baselines) each baseline's effort at the roll target [rad] (NaN where it does not reach it within its
    limits), and its reference's |actual deflection| there [rad]."""
    p, names = res.problem, res.problem.model.names
    assert res.target is not None
    nq = p.q.shape[0]
    base, ref = np.full((nq, len(res.baselines)), np.nan), np.full((nq, len(res.baselines)), np.nan)
    idx = np.flatnonzero(np.isfinite(res.baselines[0].scale)) if res.baselines else np.array([], dtype=int)
    if idx.size:
        maps = res.system.output_maps(p.q[idx])
        for k, b in enumerate(res.baselines):
            u = np.array([b.gearing[n] for n in names])
            r = np.abs(maps["roll_moment"] @ u)
            unit = np.sum(np.abs(np.stack([maps[n] @ u for n in names], axis=1)), axis=1)
            with np.errstate(all="ignore"):
                s = res.target[idx] / r
            reach = (r > 0) & (s <= b.scale[idx] * (1 + 1e-9))
            base[idx, k] = np.where(reach, s * unit, np.nan)
            ref[idx, k] = np.where(reach, s * np.abs(maps[p.reference] @ u), np.nan)
    return base, ref


def _best(base: np.ndarray, labels: list[str], effort: np.ndarray) -> tuple[np.ndarray, list[str], np.ndarray]:
    """(best effort, its baseline's label, gain = best / schedule effort) per point, NaN / "" where none reaches."""
    ok = np.isfinite(base).any(axis=1)
    best = np.where(ok, np.nanmin(np.where(np.isfinite(base), base, np.inf), axis=1), np.nan)
    arg = np.argmin(np.where(np.isfinite(base), base, np.inf), axis=1)
    with np.errstate(all="ignore"):
        gain = np.where(ok & (effort > 0), best / effort, np.nan)
    return best, [labels[k] if ok[i] else "" for i, k in enumerate(arg)], gain


def _effort(res: WingResult) -> np.ndarray:
    """The schedule's effort at each point: the sum of |actual deflection| over every surface [rad]."""
    return np.sum(np.abs(np.stack([res.schedule.output(n) for n in res.problem.model.names], axis=1)), axis=1)


def _effort_table(res: WingResult) -> pd.DataFrame:
    p, effort = res.problem, _effort(res)
    base, ref = _baseline_efforts(res)
    held = math.inf if p.held is None else abs(float(p.held))
    labels = [b.label for b in res.baselines]
    best, label, gain = _best(base, labels, effort)
    with np.errstate(invalid="ignore"):
        capped = np.where(ref <= held * (1 + 1e-9), base, np.nan)
    best_h, label_h, gain_h = _best(capped, labels, effort)
    return pd.DataFrame({"dynamic_pressure_Pa": p.q, "roll_moment_Nm": res.schedule.output("roll_moment"),
                         "roll_target_Nm": res.target, "effort_rad": effort, "best_baseline_effort_rad": best,
                         "best_baseline": label, "gain": gain,
                         "best_baseline_reference_held_effort_rad": best_h, "best_baseline_reference_held": label_h,
                         "gain_reference_held": gain_h})


def _reversal(x: float) -> str:
    """A reversal pressure: "none below q_D" where it lies beyond divergence (or nowhere)."""
    return "none below q_D" if math.isinf(x) else fmt(x, 5)


def validity_sentence(res: WingResult) -> str:
    """The roll reversal of each surface alone ("none below q_D" where it lies beyond divergence)."""
    rev = "; ".join(f"{b.label[:-6]} {_reversal(b.reversal_pressure)}" + (" Pa" if math.isfinite(b.reversal_pressure)
                                                                           else "")
                    for b in res.baselines if b.label.endswith(" alone"))
    return f"Roll reversal of each surface alone: {rev}." if rev else ""


def _baseline_gains(res: WingResult) -> tuple[str, str, list[np.ndarray]]:
    """(quantity, unit, per baseline the gain at each point): the schedule's roll minus the baseline's [N m]
    (max-roll, max-lift, min-load: the roll gains.csv compares); min-effort: the baseline's effort at the roll
    target minus the schedule's [deg] (NaN where it does not reach it)."""
    ok = np.array([st == "optimal" for st in res.schedule.status_values()])
    if res.problem.objective == "min-effort" and res.target is not None:
        base, _ = _baseline_efforts(res)
        return "effort", "deg", [np.where(ok, np.degrees(base[:, k] - _effort(res)), np.nan)
                                 for k in range(len(res.baselines))]
    roll = res.schedule.output("roll_moment")
    return "roll", "N m", [np.where(ok & np.isfinite(b.roll), roll - b.roll, np.nan) for b in res.baselines]


def wing_headline(res: WingResult, summary: Mapping[str, Any]) -> Headline:
    """The headline figures of a wing result (:mod:`.headline`): q [Pa]; ``summary`` the wing summary
    (its ``q_flutter_Pa``, ``flutter_source`` and ``flutter_margin`` where a flutter point is known)."""
    p, qd = res.problem, res.divergence_pressure
    vr = summary["valid_range"]
    lo, hi = vr["dynamic_pressure_low_Pa"], vr["dynamic_pressure_high_Pa"]
    ok = hi is not None
    u = dict(zip(p.q.tolist(), p.velocity.tolist()))
    qf = summary.get("q_flutter_Pa")
    qf = None if qf is None else float(qf)
    mf = float(summary.get("flutter_margin", 0.0) or 0.0)
    flim = math.inf if qf is None else (1.0 - mf) * qf
    quantity, unit, gains = _baseline_gains(res)
    value = np.degrees(_effort(res)) if quantity == "effort" else res.schedule.output("roll_moment")
    ref = next((b for b in res.baselines if b.label == f"{p.reference} alone"), None)
    roll = res.schedule.output("roll_moment")
    return Headline(
        axis=PRESSURE, low=float(lo) if ok else math.nan, high=float(hi) if ok else math.nan, ends_by=vr["ends_by"],
        ends=ends_text(vr["ends_by"], PRESSURE, (p.divergence_margin, (1 - p.divergence_margin) * qd, "q_D"),
                       (mf, flim, "q_F"), p.q_margin) if ok else f"every point is excluded ({vr['ends_by']})",
        velocity=(u[lo], u[hi]) if ok else None, divergence=qd,
        divergence_basis="the wing's system, servos as given" + (f" (U = {math.sqrt(2 * qd / p.air_density):.4g} m/s"
                                                                 f" at rho = {p.air_density:g}); points above (1 - "
                                                                 f"{p.divergence_margin:g}) q_D = "
                                                                 f"{PRESSURE.num((1 - p.divergence_margin) * qd)} are "
                                                                 "excluded" if math.isfinite(qd) else ""),
        flutter=qf, flutter_source=str(summary.get("flutter_source") or "") if qf is not None else
        "the static model cannot see flutter: no flutter point is given",
        flutter_limit=flim, reference=p.reference,
        reversal_reference=math.inf if ref is None else float(ref.reversal_pressure),
        reversal_basis="roll reversal, every other surface at rest", gain_quantity=quantity, gain_unit=unit,
        gains=tuple(gain_of(b.label, p.q, g) for b, g in zip(res.baselines, gains)),
        **grid_figures(PRESSURE, p.q, list(res.schedule.status_values()), value,
                       [";".join(a) for a in res.schedule.active], summary, "continuity_shortfall_dynamic_pressure_Pa",
                       1e-6 * max(float(np.nanmax(np.abs(roll), initial=0.0)), 1e-9)))


def flutter_sentence(res: WingResult) -> str:
    """The flutter point beside divergence (wings with inertia keys; "" without)."""
    f, p = res.flutter, res.problem
    if f is None:
        return ""
    qm = f" (1 + q_margin {p.q_margin:g})" if p.q_margin > 0 else ""
    return (f"Flutter at q_F = {fmt(f.dynamic_pressure_Pa, 5)} Pa (U = {f.velocity_m_s:.4g} m/s, omega = "
            f"{f.frequency_rad_s:.4g} rad/s; {len(f.natural_frequencies_rad_s)} natural modes, Theodorsen strip theory, "
            f"p-k, control surfaces held): points with q{qm} above (1 - {p.flutter_margin:g}) q_F = "
            f"{(1 - p.flutter_margin) * f.dynamic_pressure_Pa:.5g} Pa are excluded-flutter." if f.found else
            f"No flutter up to q = {f.lam_range[1]:.5g} Pa (natural modes, Theodorsen strip theory, p-k).")


def _wing_limits(p: Any) -> str:
    """The wing's own limits (root loads, twist, incidence; the surfaces' are in their table)."""
    units = {"root_bending": "N m", "root_torsion": "N m", "tip_twist": "deg", "incidence": "deg", "le_incidence": "deg"}
    seen: dict[str, str] = {}
    for lim in p.limits:
        kind = lim.output.rstrip("0123456789").rstrip("_")
        if kind.endswith("_incidence"):  # <le surface>_incidence_<k>: the LE incidence limit on its strips
            kind = "le_incidence"
        if kind in units and kind not in seen:
            v = math.degrees(lim.bound) if units[kind] == "deg" else lim.bound
            seen[kind] = f"|{kind}| {v:.4g} {units[kind]}"
    return "- Limits: " + (", ".join(seen.values()) or "none on the wing's loads and angles") + \
        f"; divergence margin {p.divergence_margin:g}; the surfaces' limits in the table."


def _wing_problem(res: WingResult) -> tuple[str, ...]:
    p, m = res.problem, res.problem.model
    g = m.geometry
    aero = _AERO_SENTENCE[m.aerodynamics if m.lift_slope == "2d" else f"{m.aerodynamics}-{m.lift_slope}"]
    return (p.description.strip(),
            f"- semi-span {g.semi_span:g} m, chord {g.root_chord:g} (root) to {g.tip_chord:g} m (tip), sweep "
            f"{math.degrees(g.sweep):g} deg, elastic axis at {g.elastic_axis:g} c, {m.stations} beam elements, "
            + aero.format(m=m, k=lift_factor(m)) + "\n" + _wing_limits(p))


def _wing_surfaces(res: WingResult) -> tuple[SurfaceRow, ...]:
    bounds = {lim.output: lim.bound for lim in res.problem.limits}
    return tuple(SurfaceRow(ws.name + (" (reference)" if ws.name == res.problem.reference else ""), ws.surface.edge,
                            ws.surface.chord_fraction, ws.surface.cl, ws.surface.cm,
                            "rigid" if not ws.surface.compliant else fmt(ws.surface.stiffness),
                            (bounds.get(ws.name), bounds.get(f"{ws.name}_cmd"), ws.surface.torque_limit),
                            (f"{ws.span[0]:g}-{ws.span[1]:g}",)) for ws in res.problem.model.surfaces)


def _baselines_section(res: WingResult) -> Section:
    q = res.problem.q
    rows = []
    for b in res.baselines:
        rev = np.flatnonzero(b.stick < 0)
        rows.append((b.label, ", ".join(f"{k} {v:.4g}" for k, v in b.gearing.items() if v != 0),
                     _reversal(b.reversal_pressure), "no" if rev.size == 0 else f"yes, from {q[rev[0]]:.5g} Pa"))
    return section("Fixed gearings (baselines)",
                   "Each gearing is scaled at each q to the largest deflection every limit allows. Above its roll "
                   "reversal a baseline is flown with the stick reversed (commands -t g, `stick` = -1 in "
                   "baselines.csv), as the section's fair baselines are."
                   + (f" {BASELINE_RATE_NOTE}" if res.problem.deflection_rate is not None else ""),
                   table(("baseline", "gearing", "roll reversal [Pa]", "stick reversed"), rows))


_EFFORT_NOTE = ("min-effort holds the roll at its target, so the gain is in effort: the sum of |delta| over every "
                "surface of the best baseline scaled to the same target (where it reaches it within its limits) over "
                "the schedule's; > 1: the schedule deflects less. Blank where no baseline reaches it. The schedule "
                "holds the reference at held_deg, a baseline may deflect it further, so a gain below 1 is the "
                "deflection the held reference costs against the best fixed gearing. \"held\": only baselines that "
                "deflect the reference no more than held_deg (the schedule holds it at exactly held_deg, a baseline "
                "may fly it lower), an upper cap on the baselines rather than a like-for-like comparison "
                "(`gain_reference_held` in gains.csv).")


def _schedule_section(res: WingResult, cont: Mapping[str, Any], head: Headline) -> Section:
    """Every ~10th point of the schedule with its gain over the best baseline; the cost of continuity."""
    p, gains = res.problem, gains_table(res)
    effort = "effort_rad" in gains.columns
    extra = ({"effort_deg": np.degrees(gains["effort_rad"]),
              "best_effort_deg": np.degrees(gains["best_baseline_effort_rad"]),
              "gain_reference_held": gains["gain_reference_held"],
              "held_baseline": gains["best_baseline_reference_held"].replace("", "—")}
             if effort else {"best_baseline_roll_Nm": gains["best_baseline_roll_Nm"]})
    frame = schedule_table(res).assign(best_baseline=gains["best_baseline"].replace("", "—"), gain=gains["gain"],
                                       **extra)
    n = p.q.shape[0]
    step = max(1, n // 10)
    rows = list(range(0, n, step)) + ([n - 1] if (n - 1) % step else [])
    columns = {"dynamic_pressure_Pa": "q [Pa]", "status": "status", "roll_moment_Nm": "roll [N m]",
               "effort_deg": "effort [deg]", "best_effort_deg": "best baseline effort [deg]",
               "best_baseline_roll_Nm": "best baseline [N m]", "best_baseline": "best baseline", "gain": "gain",
               "gain_reference_held": "gain (held)", "held_baseline": "best baseline (held)",
               "active_constraints": "active"}
    rate = cont["deflection_rate_deg_per_kPa"]
    text = rate_cost_text(head.rate_cost, PRESSURE, f"`deflection_rate_deg_per_kPa` = {fmt(rate)}")
    at_q = cont["continuity_shortfall_dynamic_pressure_Pa"]
    guard = shortfall_sentence(cont, "" if at_q is None else f"q = {float(at_q):.5g} Pa")
    return section("Schedule", _EFFORT_NOTE if effort else "", frame_table(frame, columns, rows, 5), text,
                   guard if p.between_points or rate is not None else "",
                   "Roll moments are for one half-wing, about the root chord line, for an antisymmetric deflection "
                   "(the aircraft's rolling moment is twice this). Strip theory ignores the spanwise induced downwash "
                   "(docs/wing.md).")


def wing_report_markdown(res: WingResult, figures: bool = True) -> str:
    """report.md (:func:`~.document.render`): the wing, its surfaces and limits, the baselines, the schedule."""
    p, m = res.problem, res.problem.model
    cont = continuity_summary(res)
    rate = cont["deflection_rate_deg_per_kPa"]
    head = wing_headline(res, _summary_core(res))
    prose = (f"A {m.stations}-element beam wing ({'strip theory' if m.aerodynamics == 'strip' else m.aerodynamics}) "
             f"with {len(m.surfaces)} control surfaces, gearings relative to `{p.reference}`, scheduled over the "
             f"dynamic pressure q: objective `{p.objective}`, {p.q.shape[0]} points; roll moments of one half-wing. "
             + caveat(head, "Strip theory ignores the spanwise induced downwash (docs/wing.md)." if m.aerodynamics
                      == "strip" else "The aerodynamics are linear (attached flow, small angles)."))
    validity = " ".join(t for t in (validity_sentence(res), flutter_sentence(res) if res.flutter else "",
                                    continuity_sentence(cont, "q", "" if rate is None else
                                                        f"{rate:.4g} deg per kPa of q"), refined_sentence(res)) if t)
    caps: tuple[tuple[str, str], ...] = ()
    if figures:
        from .figures.wing import WING_FIGURE_CAPTIONS, WING_FIGURES

        note = caption_note(p.continuous)
        caps = tuple((f, WING_FIGURE_CAPTIONS[f] + (f". {note}" if note and f != "spanwise.png" else "")) for f in
                     WING_FIGURES)
    return render(Document(p.name, head, prose, validity, _wing_problem(res), _wing_surfaces(res),
                           (_baselines_section(res), _schedule_section(res, cont, head)), caps,
                           surface_extra=("span (eta)",)))


def _csv(df: pd.DataFrame) -> bytes:
    return df.to_csv(index=False, float_format="%.10g", lineterminator="\n").encode("utf-8")


def _json(value: object) -> bytes:
    def clean(v: object) -> object:
        if isinstance(v, float):
            return v if math.isfinite(v) else str(v)
        if isinstance(v, dict):
            return {str(k): clean(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        return v

    return (json.dumps(clean(value), indent=2, sort_keys=True) + "\n").encode("utf-8")


@single_blas_thread()
def wing_tables(res: WingResult) -> dict[str, pd.DataFrame]:
    """The CSV tables of a wing result folder, file name -> frame: ``schedule.csv``, ``baselines.csv``,
    ``gains.csv`` (module docstring). The writer and the Python API (:mod:`gearing_opt.shell.api`) both take their
    tables from here."""
    return {"schedule.csv": schedule_table(res), "baselines.csv": baseline_table(res), "gains.csv": gains_table(res)}


def wing_summary(res: WingResult) -> dict[str, object]:
    """``summary.json`` of a wing result (SI; non-finite floats as floats here, as strings in the file), with the
    ``headline`` and ``continuity`` entries every kind has (:mod:`.headline`)."""
    core = _summary_core(res)
    rate = core["deflection_rate_deg_per_kPa"]
    head = wing_headline(res, core)
    return {**core, "headline": headline_summary(head),
            "continuity": continuity_entry(PRESSURE, core, None if rate is None else float(rate) * 1e-3,
                                           head.rate_cost, head.shortfall_at)}


def _summary_core(res: WingResult) -> dict[str, Any]:
    """The wing's own summary keys."""
    statuses = res.schedule.status_values()
    return {"name": res.problem.name, "objective": res.problem.objective,
            "divergence_pressure_Pa": float(res.divergence_pressure), "reference": res.problem.reference,
            **continuity_summary(res), **refined_summary(res),
            "statuses": {s: int(sum(1 for x in statuses if x == s)) for s in sorted(set(statuses))},
            # the same counts under the name every kind's summary uses (`statuses` stays for the scripts that read it)
            "status_counts": {s: int(sum(1 for x in statuses if x == s)) for s in sorted(set(statuses))},
            "baselines": {b.label: {"gearing": dict(b.gearing), "roll_reversal_pressure_Pa": float(b.reversal_pressure)}
                          for b in res.baselines},
            **({} if res.flutter is None else {"flutter": {
                "found": res.flutter.found, "basis": res.flutter.basis, "dynamic_pressure_Pa": res.flutter.dynamic_pressure_Pa,
                "velocity_m_s": res.flutter.velocity_m_s, "frequency_rad_s": res.flutter.frequency_rad_s,
                "flutter_margin": res.problem.flutter_margin, "modes": len(res.flutter.natural_frequencies_rad_s)}}),
            **({} if res.flutter is None or not res.flutter.found else {  # the headline's flutter row
                "q_flutter_Pa": res.flutter.dynamic_pressure_Pa, "flutter_margin": res.problem.flutter_margin,
                "flutter_source": "the wing's inertia (natural modes, Theodorsen strip theory, p-k)"})}


@single_blas_thread()
def render_wing_result(res: WingResult, figures: bool = True) -> dict[str, bytes]:
    """Every file of the result folder as bytes (pure: no file is written)."""
    files = {name: _csv(df) for name, df in wing_tables(res).items()}
    files["summary.json"] = _json(wing_summary(res))
    files["report.md"] = wing_report_markdown(res, figures).encode("utf-8")
    if figures:
        from .figures.wing import render_wing_figures

        files.update(render_wing_figures(res))
    return files


def write_wing_result(result: WingResult, out_dir: str | Path, figures: bool = True) -> Path:
    """Write the result folder ``out_dir`` whole or not at all: every file goes to a temporary folder
    beside it, which is renamed into place (an old folder is moved aside first and removed after).

    Returns
    -------
    Path   ``out_dir``
    """
    files = render_wing_result(result, figures)
    final = Path(out_dir)
    final.parent.mkdir(parents=True, exist_ok=True)
    tag = f"{os.getpid()}-{uuid.uuid4().hex[:8]}-{final.name}"
    tmp = final.parent / f".tmp-{tag}"
    tmp.mkdir()
    old = None
    try:
        for rel, data in files.items():
            path = tmp / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(data)
        if final.exists():
            old = final.parent / f".old-{tag}"
            os.rename(final, old)
        os.rename(tmp, final)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        if old is not None and not final.exists():
            os.rename(old, final)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
    return final
