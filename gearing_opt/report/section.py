"""The te/le section's ``report.md`` (its :class:`~.document.Document`) and a batch's ``index.md``: plain
Markdown, no timings (so the same result gives the same bytes)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np

from ..options import Status
from ..optimise.ratios import REFERENCE_FRACTION
from .document import (GAINS_TEXT, Document, frame_table, rate_cost_text, SurfaceRow, count,
                       gain_table, newton, number, render, section)
from .headline import (LAMBDA, Headline, caveat, continuity_entry, ends_text, fmt,
                       grid_figures, headline_summary, table)
from ..model.reliance import reliance
from .tables import DerivedNumbers, GainRow, first_reversal
from ..table import column, numbers
from .validity import BASELINE_RATE_NOTE, Landmarks, continuity_sentence, landmarks, shortfall_sentence, valid_range

if TYPE_CHECKING:
    import pandas as pd

    from ..files.spec import Problem
    from ..table import Table

    Frame = pd.DataFrame | Table

__all__ = ["report_markdown", "index_markdown", "fmt", "section_headline", "section_summary_entries"]

Section = tuple[str, tuple[str, ...]]
_f = number


def _problem(p: "Problem") -> tuple[list[str], tuple[SurfaceRow, ...]]:
    """The problem's lines and its two surfaces (``beta`` TE, ``gamma`` LE) with their limits."""
    s, a, lim, sch, d = p.section, p.actuators, p.limits, p.schedule, p.derivatives
    unit = "" if sch.variable == "lambda" else " m/s"
    var = "lambda" if sch.variable == "lambda" else "velocity"
    lines = [
        f"- File: `{p.path.name if p.path else '—'}`; objective **{sch.objective}**, solver `{sch.solver}`.",
        f"- Schedule: {sch.points} points, {var} from {sch.low:g} to {sch.high:g}{unit}.",
        f"- Section: c = {s.chord:g} m, s = {s.span:g} m, k_alpha = {s.k_alpha:g} N m/rad, k_h = {s.k_h:g} N/m, "
        f"e/c = {s.e_over_c:g}.",
        f"- Aerodynamics: `{d.source}` (hinge moments: `{d.hinge_source}`), lift model `{p.aero.lift_model}`.",
        f"- Limits: |alpha| {_deg(lim.alpha)}, |alpha - gamma| {_deg(lim.le_incidence)}, |C_L| "
        f"{'not enforced' if lim.cl_max is None else f'{lim.cl_max:g}'}, divergence margin "
        f"{lim.divergence_margin:g}; the surfaces' limits in the table"
        + ("" if lim.torque else " (torque limits not enforced)") + "."]
    if sch.te_deflection is not None:
        lines.append(f"- TE deflection held at / capped at {math.degrees(sch.te_deflection):g} deg.")
    if sch.objective == "min-effort":
        lines.append(f"- Target: lift >= {sch.target:g} x the rigid wing's TE-only lift.")
    if sch.rate_limit is not None:
        lines.append(f"- Rate limit on r: {sch.rate_limit:g} per unit lambda.")
    if sch.objective == "robust-max-lift":
        names = ", ".join(n for n, _ in p.scenario_derivatives[:6])
        more = "" if len(p.scenario_derivatives) <= 6 else f", ... ({len(p.scenario_derivatives)} in all)"
        lines.append(f"- Scenarios: {names}{more}.")

    def servo(k: float) -> str:
        return "rigid" if math.isinf(k) else fmt(k)

    rows = (SurfaceRow("`beta` TE (reference)", "trailing", s.te_chord_fraction, d.cl_beta, d.cm_beta,
                       servo(a.te_stiffness), (lim.te_deflection, lim.te_command, a.te_torque_limit)),
            SurfaceRow("`gamma` LE", "leading", s.le_chord_fraction, d.cl_gamma, d.cm_gamma, servo(a.le_stiffness),
                       (lim.le_deflection, lim.le_command, a.le_torque_limit)))
    return ([p.description] if p.description else []) + ["\n".join(lines)], rows


def _deg(x: float | None) -> str:
    return "not enforced" if x is None else f"{math.degrees(x):g} deg"


def _derived(d: DerivedNumbers, problem: "Problem") -> Section:
    """The closed forms the headline table does not show (lambda_DIV effective, lambda_F and lambda_REV at r = 0
    are its rows)."""
    rows = [(f"lambda_DIV (rigid servos, `{problem.derivatives.source}` set)", d.lambda_divergence,
             "Eq. 9; ∞ = no divergence (e <= 0)"),
            ("r_REV->inf (reversal-free gearing)", d.gearing_reversal_free, "-C_m_beta / C_m_gamma"),
            ("r_Leff=1 (rigid gearing)", d.gearing_rigid, "Eq. 21")]
    return section("Derived numbers", table(["quantity", "value", "source"], rows))


def _gains(problem: "Problem", schedule: "Frame", gains: Sequence[GainRow], summary: Mapping[str, Any]
           ) -> Section:
    lam = column(schedule, "lambda").astype(float)
    sched_rev = first_reversal(lam, column(schedule, "lift_N").astype(float))
    ok = column(schedule, "status") == Status.OPTIMAL
    lam_max = float(np.nanmax(lam[ok])) if ok.any() else float(np.nanmax(lam))
    note = (f"The schedule's lift does not reverse on the grid (lambda <= {lam_max:.4g})."
            if math.isnan(sched_rev) else f"The schedule's lift reverses at lambda = {sched_rev:.4g}.")
    te_reversed = lam[ok & (numbers(schedule, "beta_deg") < 0)]
    if te_reversed.size:
        note += (f" From lambda = {fmt(float(np.nanmin(te_reversed)))} the optimum deflects the TE up "
                 "(beta < 0) so that the wing's twist carries the lift: the paper's L_eff (C_L over the rigid lift at "
                 "the same deflections) is then negative while the lift stays positive, so the L_eff figure draws "
                 "the schedule against its stick direction (`L_eff_stick` = C_L / |rigid C_L|), and control power is "
                 "the lift per degree of full-stick TE travel (`control_power_N_per_deg`), not lift / beta.")
    text = GAINS_TEXT.format(what="r = gamma / beta")
    if problem.schedule.deflection_rate is not None:
        text += f" {BASELINE_RATE_NOTE}"
    if problem.schedule.objective == "robust-max-lift":
        text += (f" Robust schedule: its lift is the worst scenario's, while the baselines are evaluated with one "
                 f"derivative set (`{summary.get('baseline_derivatives_source', '?')}`) only and are not robust, so "
                 "a negative gain does not mean that a fixed gearing does better in the worst case.")
    rows = [(g.gearing, g.r, g.lambda_reversal, g.first_reversal, g.stick_reversed_from, g.mean_gain_N,
             g.min_gain_N, g.points) for g in gains]
    return section("Gains over the baselines", text, gain_table(rows), note)


def _status(schedule: "Frame", summary: Mapping[str, Any]) -> Section:
    counts = count(str(v) for v in column(schedule, "status").tolist())
    solver, status = summary.get("solver", "—"), summary.get("solver_status", "—")
    if isinstance(solver, Mapping):
        solver, status = solver.get("name", "—"), solver.get("status", status)
    return section("Status", f"- Solver: `{solver}`, status `{status}`.\n- Grid points by status: "
                   + ", ".join(f"{k}: {counts[k]}" for k in sorted(counts)) + ".")


#: above this s* the floors hold points enough for the shadow-price caveat (below it the floors are within
#: 0.1 % of each point's optimum and the prices are the pointwise ones to that order)
SHADOW_CAVEAT = 1e-3


def _rate_key(problem: "Problem") -> str:
    """The file's rate key(s) as the report names them."""
    sch = problem.schedule
    keys = ([f"`deflection_rate_deg` = {fmt(math.degrees(sch.deflection_rate))} deg per unit lambda"]
            if sch.deflection_rate is not None else [])
    keys += [f"`rate_limit` = {fmt(sch.rate_limit)} per unit lambda on r"] if sch.rate_limit is not None else []
    return " and ".join(keys) or "the rate"


def _rate_cost(problem: "Problem", schedule: "Frame", summary: Mapping[str, Any], head: Headline) -> Section:
    """With a rate (``deflection_rate_deg`` or ``rate_limit``): what the rate costs against the schedule without
    the rate rows (lift; min-effort: LE deflection, its lift being held at the target); with any coupling rows the
    continuity guard's sentence (:func:`~.validity.shortfall_sentence`, where s* > 0)."""
    cost = summary.get("rate_cost")
    s_star, at = _f(summary.get("continuity_shortfall")), _f(summary.get("continuity_shortfall_lambda"))
    guard = (shortfall_sentence(summary, f"lambda = {fmt(at)}" if math.isfinite(at) else "its worst point")
             if math.isfinite(s_star) and s_star > 1e-9 else "")
    if not isinstance(cost, Mapping):
        return section("Cost of continuity", guard)
    ok = np.array([str(v) == Status.OPTIMAL for v in column(schedule, "status").tolist()], dtype=bool)
    lam = column(schedule, "lambda").astype(float)[ok]
    lift = numbers(schedule, "lift_N")
    given = ((numbers(schedule, "pointwise_lift_N") - lift)[ok]
             if "pointwise_lift_N" in schedule.columns else np.full(lam.shape, np.nan))
    floor = max(1e-5 * float(np.nanmax(np.abs(lift), initial=0.0)), 1e-9)  # the two LPs agree to ~1e-6 relative
    rate = _rate_key(problem)
    text = rate_cost_text(head.rate_cost, LAMBDA, rate)
    if "total_effort_added_deg" in cost:
        total, most = _f(cost.get("total_lift_given_up_N")), _f(cost.get("max_lift_given_up_N"))
        total = 0.0 if abs(total) <= floor * max(len(lam), 1) else total  # solver noise, either sign
        where = f", at most {newton(most)} N at lambda = {fmt(_f(cost.get('lambda_at_max')))}"
        e_total, e_most = _f(cost.get("total_effort_added_deg")), _f(cost.get("max_effort_added_deg"))
        e_tol = 1e-6  # deg: the two LPs' agreement
        e_total = 0.0 if abs(e_total) <= e_tol * max(len(lam), 1) else e_total
        effort = (f"needs {fmt(e_total)} deg more |LE deflection| in total, at most {fmt(e_most)} deg at lambda = "
                  f"{fmt(_f(cost.get('lambda_at_max_effort')))}," if math.isfinite(e_most) and e_most > e_tol
                  else "needs no more |LE deflection|")
        lifted = f"gives up {newton(total)} N of lift{where}" if math.isfinite(most) and most > floor else \
            "gives up no lift"
        text = (f"With {rate} the min-effort schedule (lift at least the target where reachable) {effort} and "
                f"{lifted} against the same schedule without the rate rows (sums over the grid points; differences "
                "within the solver's tolerance count as none).")
    rows = [(lv, g) for lv, g in zip(lam, given) if math.isfinite(g) and g > floor]
    per = (f"Grid points that give up more than {floor:.2g} N (solver tolerance):\n\n"
           + table(["lambda", "lift given up [N]"], rows) if 0 < len(rows) <= 60 else
           f"{len(rows)} grid points give up lift; per point: `pointwise_lift_N - lift_N` in schedule.csv."
           if rows else "No grid point gives up lift." if np.isfinite(given).any() else "")
    return section("Cost of continuity", text + (f" {guard}" if guard else ""), per)


def _schedule(schedule: "Frame") -> Section:
    if len(schedule) > 60:
        return section("Schedule")
    quiet = (int(((column(schedule, "status") == "optimal") & np.isnan(numbers(schedule, "r"))).sum())
             if "r" in schedule.columns else 0)
    note = (f"`r`, `L_eff` and `L_eff_stick` are — at {quiet} solved point(s) where the TE deflection |beta| is "
            f"below {REFERENCE_FRACTION:.0%} of its full-stick travel: a ratio over it would jump where the "
            "schedule does not; read the schedule there as its commands per unit stick (`beta_cmd_deg`, "
            "`gamma_cmd_deg`)." if quiet else "")
    cols = ("lambda", "velocity_m_s", "r", "beta_deg", "gamma_deg", "beta_cmd_deg", "gamma_cmd_deg", "lift_N",
            "pointwise_lift_N", "L_eff", "L_eff_stick", "status", "active_constraints")
    return section("Schedule", note, frame_table(schedule, {c: c for c in cols}))


def report_markdown(problem: "Problem", summary: Mapping[str, Any], schedule: "Frame",
                    derived: DerivedNumbers, gains: Sequence[GainRow],
                    figures: Sequence[tuple[str, str]]) -> str:
    """The text of ``report.md`` (:func:`~.document.render` of the te/le :class:`~.document.Document`).

    Parameters
    ----------
    figures : sequence of (file name under ``figures/``, caption); empty with ``--no-figures``
    """
    marks = landmarks(problem, {**derived.summary(), **summary})
    head = section_headline(problem, summary, schedule, gains, marks)
    sch = problem.schedule
    prose = (f"A typical section with a trailing- and a leading-edge surface "
             f"({'rigid' if problem.actuators.rigid else 'compliant'} servos, `{problem.derivatives.source}` "
             f"derivatives, `{problem.aero.lift_model}` lift), scheduled over lambda = q S c / k_alpha: objective "
             f"`{sch.objective}`, solver `{sch.solver}`, {sch.points} points. "
             + caveat(head, "The model is static and quasi-steady: it holds for slow changes of q, its derivatives "
                            "only where the flow stays attached (the |alpha| and incidence limits)."))
    rate = sch.deflection_rate
    validity = continuity_sentence(summary, "lambda", "" if rate is None else
                                   f"{fmt(math.degrees(rate))} deg per unit lambda")
    if marks.flutter_source:
        validity += _flutter_basis_sentence(problem, summary.get("flutter"))
    lines, rows = _problem(problem)
    files = ("`schedule.csv` (one row per lambda), `baselines.csv` (fixed-gearing baselines, long format), "
             + ("`scenarios.csv` (each robust scenario), " if sch.objective == "robust-max-lift" else "")
             + "`summary.json` (derived numbers, solver status, versions).")
    return render(Document(
        problem.name, head, prose, validity.strip(), tuple(lines), rows,
        (_derived(derived, problem), _gains(problem, schedule, gains, summary), _status(schedule, summary),
         _shadow_prices(schedule, summary), _rate_cost(problem, schedule, summary, head), _friction(schedule, summary),
         _linear_comparison(schedule, summary), _reliance(problem, summary)),
        tuple((n, f"{c}.") for n, c in figures), (_schedule(schedule), section("Files", files))))


def _no_flutter_found(problem: "Problem", source: str) -> str:
    """The words for lambda_F = inf with a known ``source`` (summary ``flutter_source``): none was found by
    the p-k analysis of ``[inertia]`` up to the searched lambda, not "unknown"."""
    if problem.inertia is None:
        return f"none found ({source})"
    from ..dynamics.flutter import default_lambda_range

    lo, hi = default_lambda_range(problem)
    return (f"none found by the p-k analysis of `[inertia]` (Theodorsen aerodynamics) on the searched range "
            f"lambda = {fmt(lo)} to {fmt(hi)} ({source})")


def _flutter_basis_sentence(problem: "Problem", basis: Any) -> str:
    """The report's words for ``summary["flutter"]`` of a computed flutter point: undamped, with the stated
    damping, at every sampled damping scale, and which is in force ("" for a given or unknown one)."""
    if not isinstance(basis, Mapping) or not isinstance(basis.get("lambda_by_damping_scale"), Mapping):
        return ""
    from ..model.conversions import velocity_from_lambda

    def at(lam: Any) -> str:
        v = float(lam) if lam is not None else math.inf
        if not math.isfinite(v):
            return "none on the searched range"
        return f"{fmt(v)} (U = {float(velocity_from_lambda(problem.section, v)):.3g} m/s)"

    kind = basis.get("basis")
    if kind == "no-damping-stated":
        return " Flutter basis: the model states no viscous damping; the limit is its flutter point."
    scales = basis["lambda_by_damping_scale"]
    sens = ", ".join(f"{k} x: {fmt(float(v)) if v is not None else '—'}" for k, v in scales.items())
    text = (f" Flutter basis: undamped the section flutters at lambda {at(basis.get('lambda_undamped'))}, with the "
            f"stated viscous damping at {at(basis.get('lambda_damped'))}; at multiples of the stated damping {sens}.")
    if kind == "damped":
        low = min((float(v) for v in scales.values() if v is not None), default=math.inf)
        return text + (" The limit in force is the damped point (`[inertia] flutter_with_damping = true`): the "
                       "schedule relies on the stated damping" + (f"; with less of it (down to none) the limit "
                                                                  f"would be {fmt(low)}." if low < float(
                           basis.get("lambda_in_force") or math.inf) else "."))
    return text + (f" The limit in force is the lowest of these (at {float(basis.get('scale_in_force') or 0.0):g} x the stated "
                   "damping; conservative: the damping of a rig is rarely known well).")


def _linear_comparison(schedule: "Frame", summary: Mapping[str, Any]) -> Section:
    """Nonlinear lift models: where the linear-lift schedule of the same problem differs, and by how much."""
    lin = summary.get("linear_schedule")
    if not lin:
        return section("Nonlinear against linear lift")
    rows, ratios, moved = [], [], []
    lam_col, r_col = column(schedule, "lambda").astype(float), column(schedule, "r").astype(float)
    lift_col, status_col = column(schedule, "lift_N").astype(float), column(schedule, "status").tolist()
    for i in range(min(len(schedule), len(lin["lambda"]))):
        if status_col[i] != Status.OPTIMAL or lin["status"][i] != Status.OPTIMAL:
            continue
        lift_lin = float(lin["lift_N"][i])
        ratio = lift_col[i] / lift_lin if lift_lin else float("nan")
        ratios.append(ratio)
        r_lin = float(lin["r"][i])
        if abs(r_col[i] - r_lin) > 0.05 * max(1.0, abs(r_lin)):
            moved.append(float(lam_col[i]))
        rows.append([lam_col[i], r_lin, r_col[i], lift_lin, lift_col[i], ratio])
    if not rows:
        return section("Nonlinear against linear lift")
    return section("Nonlinear against linear lift",
           f"The same problem solved with the linear lift model (convex path) against this schedule "
           f"(lift model `{summary.get('solver_detail', {}).get('lift_model', '?')}`). Lift ratio nonlinear/linear: "
           f"mean {fmt(sum(ratios) / len(ratios))}, min {fmt(min(ratios))}, max {fmt(max(ratios))}. "
           + (f"The gearing moves by more than 5 % at {len(moved)} of {len(rows)} points "
              f"(lambda {fmt(min(moved))} to {fmt(max(moved))})." if moved
              else "The gearing moves by less than 5 % at every point."),
           table(["lambda", "r linear", "r nonlinear", "lift_N linear", "lift_N nonlinear", "ratio"], rows))


def _shadow_prices(schedule: "Frame", summary: Mapping[str, Any]) -> Section:
    """The shadow price of each binding limit: objective gained per unit of the limit, over the points where
    it binds (``summary["shadow_prices"]``)."""
    prices = summary.get("shadow_prices")
    if not isinstance(prices, Mapping) or not prices:
        return section("What binds and what it costs")
    lam = column(schedule, "lambda").astype(float)
    rows = []
    for name in sorted(prices):
        entry = prices[name]
        if not isinstance(entry, Mapping):
            continue
        vals = np.array([_f(v) for v in entry.get("values", [])], dtype=float)
        n = min(vals.size, lam.size)
        vals, lv = vals[:n], lam[:n]
        ok = np.isfinite(vals)
        if not ok.any():
            continue
        v, at = vals[ok], lv[ok]
        k = int(np.argmax(np.abs(v)))
        rows.append((f"`{name}`", str(entry.get("unit", "")), int(ok.sum()), f"{fmt(at.min())} to {fmt(at.max())}",
                     float(v.mean()), float(v.min()), float(v.max()), float(at[k])))
    if not rows:
        return section("What binds and what it costs")
    text = ("Shadow price of each binding limit: the objective gained per unit the limit is relaxed (dual of the "
            "LP), at the grid points where it binds; for lift objectives in N per deg (angle limits), per N m "
            "(servo torque) or per unit of C_L."
            + (" Continuous schedule: at a point held by the continuity guard's floor the price is the gain with "
               "every point's floor held fixed, and can overstate what relaxing the limit there gains once the "
               "guard is re-run." if _f(summary.get("continuity_shortfall")) > SHADOW_CAVEAT else ""))
    return section("What binds and what it costs", text, table(
        ["limit", "unit", "points binding", "lambda", "mean", "min", "max", "lambda at the largest price"], rows))


def _friction(schedule: "Frame", summary: Mapping[str, Any]) -> Section:
    """With ``[inertia]``: the points whose control power the friction dead band can hide
    (``summary["friction_band"]``, schedule columns ``friction_*``; :mod:`gearing_opt.optimise.section.friction`)."""
    band = summary.get("friction_band")
    if not isinstance(band, Mapping) or "friction_masked" not in schedule.columns:
        return section("Friction (static measurements)")
    masked = numbers(schedule, "friction_masked")
    judged = int(np.isfinite(masked).sum())
    n_masked = int((masked == 1.0).sum())
    hidden = band.get("hidden_lift_N") or [math.nan, math.nan]
    text = (f"Coulomb friction on plunge ({fmt(_f(band.get('plunge_friction_force_N')))} N) and pitch "
           f"({fmt(_f(band.get('pitch_friction_moment_Nm')))} N m) can hold the measured lift (k_h h) anywhere within "
           f"+/- {fmt(_f(hidden[0]))} to {fmt(_f(hidden[1]))} N of its frictionless value. "
           f"{n_masked} of {judged} scheduled points have a control power (lift per degree of stick, N/deg) below "
           "the lift that band hides per degree of the point's TE travel, so a single static measurement cannot "
           "tell their lift from friction (the paper's low-q measurement problem); the schedule itself is not "
           "changed. The friction normal loads are the default upper bound (mu m g, pitch arm b: docs/dynamics.md, "
           "\"Friction normal loads\").")
    rows = [row[:3] for row in zip(*(column(schedule, c).tolist() for c in (
        "lambda", "control_power_N_per_deg", "friction_hidden_lift_N_per_deg", "friction_masked")))
        if _f(row[3]) == 1.0] if 0 < n_masked <= 60 else []
    return section("Friction (static measurements)", text,
                   table(["lambda", "control power [N/deg]", "friction can hide [N/deg]"], rows) if rows else "")


def section_headline(problem: "Problem", summary: Mapping[str, Any], schedule: "Frame",
                     gains: Sequence[GainRow], marks: Landmarks | None = None) -> Headline:
    """The headline figures of a te/le result (:mod:`.headline`): lambda [-], lift gains [N]."""
    from ..model.conversions import velocity_from_lambda

    marks = marks or landmarks(problem, summary)
    vr = valid_range(schedule, summary)
    ok = vr.ends_by != "no-valid-point" and math.isfinite(vr.lambda_high)
    speed = (tuple(float(v) for v in velocity_from_lambda(problem.section, [vr.lambda_low, vr.lambda_high]))
             if ok else None)
    ends = (ends_text(vr.ends_by, LAMBDA, (marks.divergence_margin, marks.divergence_limit, "lambda_DIV effective"),
                      (marks.flutter_margin, marks.flutter_limit, "lambda_F"), problem.limits.q_margin)
            if ok else "no grid point has an optimal schedule (see Status)")
    known = bool(marks.flutter_source) or math.isfinite(marks.lambda_flutter)
    source = (_no_flutter_found(problem, marks.flutter_source) if marks.flutter_source
              and not math.isfinite(marks.lambda_flutter) else marks.flutter_source or "given")
    basis = (summary.get("flutter") or {}) if problem.inertia is not None else {}  # a computed point's basis only
    if basis.get("basis") == "damped":
        source += (f"; with the stated damping: the schedule relies on it (undamped "
                   f"{LAMBDA.num(basis['lambda_undamped'])})")
    elif basis.get("basis") == "lowest-over-damping":
        source += (f"; the lowest over 0-1 x the stated damping (damped {LAMBDA.num(basis['lambda_damped'])})")
    elif basis.get("basis"):
        source += "; no viscous damping stated"
    lift = numbers(schedule, "lift_N")
    tol = max(1e-5 * float(np.nanmax(np.abs(lift), initial=0.0)), 1e-9)
    return Headline(
        axis=LAMBDA, low=vr.lambda_low if ok else math.nan, high=vr.lambda_high if ok else math.nan,
        ends_by=vr.ends_by, ends=ends, velocity=speed,  # type: ignore[arg-type]
        divergence=marks.lambda_divergence_effective, divergence_basis=f"effective: {marks.effective_label}",
        flutter=marks.lambda_flutter if known else None,
        flutter_source=source if known else "the static model cannot see flutter: no flutter point is given "
                                            "(`[limits] flutter_lambda`, `[inertia]`)",
        flutter_limit=marks.flutter_limit, reference="te", reversal_reference=marks.lambda_reversal_r0,
        reversal_basis="Eq. 7, the TE-only wing (r = 0), rigid servos", gain_quantity="lift", gain_unit="N",
        gains=tuple(g.gain(g.gearing) for g in gains),
        **grid_figures(LAMBDA, column(schedule, "lambda").astype(float), column(schedule, "status").tolist(), lift,
                       column(schedule, "active_constraints").tolist(), summary, "continuity_shortfall_lambda", tol))


def section_summary_entries(problem: "Problem", summary: Mapping[str, Any], schedule: "Frame",
                            gains: Sequence[GainRow]) -> dict[str, Any]:
    """summary.json's ``headline`` and ``continuity`` of a te/le result (the keys every kind has, :mod:`.headline`)
    and, where :func:`~gearing_opt.model.reliance.reliance` applies, ``reliance``."""
    head = section_headline(problem, summary, schedule, gains)
    rate = problem.schedule.deflection_rate
    out = {"headline": headline_summary(head),
           "continuity": continuity_entry(LAMBDA, summary, None if rate is None else math.degrees(rate),
                                          head.rate_cost, head.shortfall_at)}
    rel = reliance(problem, schedule)
    if rel is not None:
        out["reliance"] = rel.worst()
    return out


#: (summary name, label, unit) of the quantities the reliance table shows (those the summary has)
_RELIANCE_ROWS = (("alpha", "alpha", "deg"), ("le_incidence", "LE incidence alpha - gamma", "deg"),
                  ("te_deflection", "TE deflection beta (actual)", "deg"),
                  ("le_deflection", "LE deflection gamma (actual)", "deg"), ("cl", "C_L", "-"),
                  ("te_hinge_moment", "TE hinge moment", "N m"), ("le_hinge_moment", "LE hinge moment", "N m"))


def _reliance(problem: "Problem", summary: Mapping[str, Any]) -> Section:
    """What the schedule relies on (summary ``reliance``, :mod:`gearing_opt.model.reliance`): its commands'
    response under the q error and the other derivative set."""
    w = summary.get("reliance")
    if not isinstance(w, Mapping) or not w.get("points"):
        return section("What the schedule relies on")
    e = 100 * w["q_error"]
    basis = ("the file's q_margin, over which every limit is certified" if w["q_error_stated"] else
             "no q_margin is stated, so the schedule is certified at the measured q only")
    other = w["other_set"]
    head = ["quantity", "limit", "nominal: largest", f"q -/+ {e:g} %: largest", "over the limit"]
    if other:
        head += [f"`{other}`: largest", "over the limit"]

    def cell(entry: Mapping[str, Any] | None) -> str:
        return "—" if entry is None else f"{fmt(entry['value'])} at {fmt(entry['lambda'])}"

    rows = []
    for name, label, unit in _RELIANCE_ROWS:
        q = w["quantities"].get(name)
        if q is None:
            continue
        lim = "not enforced" if q["limit"] is None else fmt(q["limit"])
        row = [f"{label} [{unit}]", lim, cell(q.get("nominal")), cell(q.get("q_error")),
               fmt((q.get("q_error") or {}).get("points_over_limit"))]
        if other:
            row += [cell(q.get("other_set")), fmt((q.get("other_set") or {}).get("points_over_limit"))]
        rows.append(row)
    lift = ["lift flown / lift scheduled, smallest", "—", "1", cell(w.get("lift_ratio_q_error")), "—"]
    if other:
        lift += [cell(w.get("lift_ratio_other_set")), "—"]
    rows.append(lift)
    text = (f"The commands of the {w['points']} optimal points, flown at a q {e:g} % below and above the measured "
            f"one (about {100 * w['airspeed_error']:.2g} % in airspeed; {basis})"
            + (f" and with the `{other}` derivatives instead of `{problem.derivatives.source}` (every lift and "
               f"moment derivative replaced, the hinge coefficients kept)" if other else "")
            + ": the response, largest magnitude and where (lambda), and how many points then exceed the limit. "
              f"The lift ratio is the lift at the true q (the worse side, so it includes the plain {e:g} % loss of a "
              f"{e:g} % lower q) over the lift the schedule was solved for. Point by point in `reliance.csv`.")
    return section("What the schedule relies on", text, table(head, rows))


def index_markdown(rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> str:
    """The text of a batch's ``index.md``: one row per problem, linking to its report."""
    lines = ["# Batch index", "", f"{len(rows)} problems: "
             + ", ".join(f"{k} {v}" for k, v in sorted(count(r['status'] for r in rows).items())) + ".", ""]
    header = list(columns)
    lines.append("| " + " | ".join(header) + " |")
    lines.append("|" + "|".join("---" for _ in header) + "|")
    for r in rows:
        cells = []
        for c in header:
            v = r.get(c)
            if c == "name" and r.get("status") != "failed":
                cells.append(f"[{v}]({v}/report.md)")
            else:
                cells.append(fmt(v).replace("|", "\\|"))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
