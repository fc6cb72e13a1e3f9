"""``report.md`` of one result and ``index.md`` of a batch: plain Markdown, no timings (so the
same result gives the same bytes)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Iterable, Mapping, Sequence

import pandas as pd

from .tables import DerivedNumbers, GainRow, first_reversal

if TYPE_CHECKING:
    from ..problem import Problem

__all__ = ["report_markdown", "index_markdown", "fmt"]


def fmt(x: Any, digits: int = 4) -> str:
    """A number for a table: ``%.{digits}g``, inf as ``inf``, nan/None as an em dash."""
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


def _table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    for row in rows:
        lines.append("| " + " | ".join(fmt(v) for v in row) + " |")
    return "\n".join(lines)


def _deg(x: float | None) -> str:
    return "not enforced" if x is None else f"{math.degrees(x):g} deg"


def _problem_section(p: "Problem") -> list[str]:
    s, a, lim, sch = p.section, p.actuators, p.limits, p.schedule
    unit = "" if sch.variable == "lambda" else " m/s"
    var = "lambda" if sch.variable == "lambda" else "velocity"
    stiff = "rigid servos" if a.rigid else (f"servo stiffness TE {a.te_stiffness:g}, LE {a.le_stiffness:g} "
                                            "N m/rad (at the surface)")
    out = [
        "## The problem",
        "",
        f"- File: `{p.path.name if p.path else '—'}`; objective **{sch.objective}**, solver `{sch.solver}`.",
        f"- Schedule: {sch.points} points, {var} from {sch.low:g} to {sch.high:g}{unit}.",
        f"- Section: c = {s.chord:g} m, s = {s.span:g} m, k_alpha = {s.k_alpha:g} N m/rad, k_h = {s.k_h:g} N/m, "
        f"e/c = {s.e_over_c:g}, LE/TE chord fractions {s.le_chord_fraction:g}/{s.te_chord_fraction:g}.",
        f"- Aerodynamics: `{p.derivatives.source}` (hinge moments: `{p.derivatives.hinge_source}`), "
        f"lift model `{p.aero.lift_model}`.",
        f"- Actuators: {stiff}; torque limits TE {a.te_torque_limit:g} N m, LE {a.le_torque_limit:g} N m"
        + ("" if lim.torque else " (not enforced)") + ".",
        f"- Limits: |beta| {_deg(lim.te_deflection)}, |gamma| {_deg(lim.le_deflection)}, "
        f"|beta_cmd| {_deg(lim.te_command)}, |gamma_cmd| {_deg(lim.le_command)}, |alpha| {_deg(lim.alpha)}, "
        f"|alpha - gamma| {_deg(lim.le_incidence)}, |C_L| "
        f"{'not enforced' if lim.cl_max is None else f'{lim.cl_max:g}'}, divergence margin "
        f"{lim.divergence_margin:g}.",
    ]
    if sch.te_deflection is not None:
        out.append(f"- TE deflection held at / capped at {math.degrees(sch.te_deflection):g} deg.")
    if sch.objective == "min-effort":
        out.append(f"- Target: lift >= {sch.target:g} x the rigid wing's TE-only lift.")
    if sch.rate_limit is not None:
        out.append(f"- Rate limit on r: {sch.rate_limit:g} per unit lambda.")
    if sch.objective == "robust-max-lift":
        names = ", ".join(n for n, _ in p.scenario_derivatives[:6])
        more = "" if len(p.scenario_derivatives) <= 6 else f", ... ({len(p.scenario_derivatives)} in all)"
        out.append(f"- Scenarios: {names}{more}.")
    return out


def _derived_section(d: DerivedNumbers) -> list[str]:
    return [
        "## Derived numbers",
        "",
        _table(["quantity", "value", "source"], [
            ("lambda_DIV (rigid servos)", d.lambda_divergence, "Eq. 9; ∞ = no divergence (e <= 0)"),
            ("lambda_DIV effective (compliant servos)", d.lambda_divergence_effective, "singular system matrix"),
            ("r_REV->inf (reversal-free gearing)", d.gearing_reversal_free, "-C_m_beta / C_m_gamma"),
            ("r_Leff=1 (rigid gearing)", d.gearing_rigid, "Eq. 21"),
            ("lambda_REV at r = 0 (TE only)", d.lambda_reversal_r0, "Eq. 7"),
        ]),
    ]


def _gains_section(schedule: pd.DataFrame, gains: Sequence[GainRow]) -> list[str]:
    sched_rev = first_reversal(schedule["lambda"].to_numpy(float), schedule["lift_N"].to_numpy(float))
    solved = schedule[schedule["status"] == "optimal"]["lambda"]
    lam_max = float(solved.max()) if len(solved) else float(schedule["lambda"].max())
    rows = [(g.gearing, g.r, _reversal(g.lambda_reversal), _reversal(g.first_reversal, "none on grid"),
             _newton(g.mean_gain_N), _newton(g.min_gain_N), g.points) for g in gains]
    note = (f"The schedule's lift does not reverse on the grid (lambda <= {lam_max:.4g})."
            if math.isnan(sched_rev) else f"The schedule's lift reverses at lambda = {sched_rev:.4g}.")
    ok = schedule[schedule["status"] == "optimal"]
    te_reversed = ok[pd.to_numeric(ok["beta_deg"], errors="coerce") < 0]
    if not te_reversed.empty:
        note += (f" From lambda = {fmt(float(te_reversed['lambda'].min()))} the optimum deflects the TE up "
                 "(beta < 0) so that the wing's twist carries the lift: L_eff (C_L over the rigid lift at the same "
                 "deflections) is then negative while the lift stays positive.")

    return [
        "## Gains over the baselines",
        "",
        "Lift gain = L(schedule) - L(baseline) [N] at each grid lambda where the schedule is optimal "
        "(mean and minimum over those points). lambda_REV is the closed form (Eq. 7; 'never' where it is "
        "infinite or negative, i.e. no reversal at q > 0); 'reverses on grid' is where the baseline's computed "
        "lift (limits applied) first reaches zero.",
        "",
        _table(["baseline", "r", "lambda_REV", "reverses on grid", "mean gain [N]", "min gain [N]", "points"], rows),
        "",
        note,
    ]


def _newton(x: float) -> str:
    """A force [N] for text: solver-noise magnitudes (below 1e-9 N) print as 0."""
    return fmt(0.0 if abs(x) < 1e-9 else x)


def _headline(schedule: pd.DataFrame, gains: Sequence[GainRow]) -> list[str]:
    """Two sentences a reader takes away: the lift the schedule reaches, what it gains over the TE-only
    wing, and where that wing and the schedule reverse."""
    ok = schedule[schedule["status"] == "optimal"]
    if ok.empty:
        return ["**In short:** no grid point has an optimal schedule (see Status)."]
    lam = ok["lambda"].to_numpy(float)
    lift = ok["lift_N"].to_numpy(float)
    text = (f"**In short:** over lambda {fmt(lam.min())} to {fmt(lam.max())} ({len(ok)} of {len(schedule)} points "
            f"optimal) the schedule's lift is {_newton(lift.min())} to {_newton(lift.max())} N.")
    te_only = next((g for g in gains if g.r == 0.0), None)
    if te_only is not None:
        text += (f" Against the TE-only wing (r = 0) it gains {fmt(te_only.mean_gain_N)} N on average "
                 f"(at least {_newton(te_only.min_gain_N)} N); that wing reverses at lambda = "
                 f"{_reversal(te_only.lambda_reversal)}")
        sched_rev = first_reversal(schedule["lambda"].to_numpy(float), schedule["lift_N"].to_numpy(float))
        text += (", the schedule not on the grid." if math.isnan(sched_rev)
                 else f", the schedule at lambda = {fmt(sched_rev)}.")
    return [text]


def _reversal(x: float, none: str = "never") -> str:
    v = float(x)
    return none if (math.isnan(v) or math.isinf(v) or v <= 0) else fmt(v)


def _status_section(schedule: pd.DataFrame, summary: Mapping[str, Any]) -> list[str]:
    counts = schedule["status"].astype(str).value_counts()
    parts = ", ".join(f"{k}: {int(counts[k])}" for k in sorted(counts.index))
    active = schedule["active_constraints"].fillna("").astype(str)
    binds: dict[str, int] = {}
    for a in active:
        for n in a.split(";"):
            if n:
                binds[n] = binds.get(n, 0) + 1
    solver = summary.get("solver", "—")
    status = summary.get("solver_status", "—")
    if isinstance(solver, Mapping):
        solver, status = solver.get("name", "—"), solver.get("status", status)
    out = ["## Status", "",
           f"- Solver: `{solver}`, status `{status}`.",
           f"- Grid points by status: {parts}."]
    if binds:
        out.append("- Binding limits (number of grid points): "
                   + ", ".join(f"{k} {binds[k]}" for k in sorted(binds)) + ".")
    return out


def _linear_comparison_section(schedule: pd.DataFrame, summary: Mapping[str, Any]) -> list[str]:
    """Nonlinear lift models: where the linear-lift schedule of the same problem differs, and by how much."""
    lin = summary.get("linear_schedule")
    if not lin:
        return []
    rows, ratios, moved = [], [], []
    lam_col, r_col = schedule["lambda"].to_numpy(float), schedule["r"].to_numpy(float)
    lift_col, status_col = schedule["lift_N"].to_numpy(float), schedule["status"].tolist()
    for i in range(min(len(schedule), len(lin["lambda"]))):
        if status_col[i] != "optimal" or lin["status"][i] != "optimal":
            continue
        lift_lin = float(lin["lift_N"][i])
        ratio = lift_col[i] / lift_lin if lift_lin else float("nan")
        ratios.append(ratio)
        r_lin = float(lin["r"][i])
        if abs(r_col[i] - r_lin) > 0.05 * max(1.0, abs(r_lin)):
            moved.append(float(lam_col[i]))
        rows.append([lam_col[i], r_lin, r_col[i], lift_lin, lift_col[i], ratio])
    if not rows:
        return []
    out = ["## Nonlinear against linear lift", "",
           f"The same problem solved with the linear lift model (convex path) against this schedule "
           f"(lift model `{summary.get('solver_detail', {}).get('lift_model', '?')}`). Lift ratio nonlinear/linear: "
           f"mean {fmt(sum(ratios) / len(ratios))}, min {fmt(min(ratios))}, max {fmt(max(ratios))}. "
           + (f"The gearing moves by more than 5 % at {len(moved)} of {len(rows)} points "
              f"(lambda {fmt(min(moved))} to {fmt(max(moved))})." if moved
              else "The gearing moves by less than 5 % at every point."), ""]
    out.append(_table(["lambda", "r linear", "r nonlinear", "lift_N linear", "lift_N nonlinear", "ratio"], rows))
    return out


def _schedule_table(schedule: pd.DataFrame) -> list[str]:
    cols = ["lambda", "velocity_m_s", "r", "beta_deg", "gamma_deg", "beta_cmd_deg", "gamma_cmd_deg", "lift_N",
            "L_eff", "status", "active_constraints"]
    cols = [c for c in cols if c in schedule.columns]
    rows = [[row[c] for c in cols] for _, row in schedule.iterrows()]
    return ["## Schedule", "", _table(cols, rows)]


def report_markdown(problem: "Problem", summary: Mapping[str, Any], schedule: pd.DataFrame,
                    derived: DerivedNumbers, gains: Sequence[GainRow],
                    figures: Sequence[tuple[str, str]]) -> str:
    """The text of ``report.md``.

    Parameters
    ----------
    figures : sequence of (file name under ``figures/``, caption); empty with ``--no-figures``
    """
    lines = [f"# {problem.name}", ""]
    if problem.description:
        lines += [problem.description, ""]
    lines += _headline(schedule, gains) + [""]
    lines += _problem_section(problem) + [""] + _derived_section(derived) + [""]
    lines += _gains_section(schedule, gains) + [""]
    if problem.schedule.objective == "robust-max-lift":
        lines += [f"Robust schedule: its lift is the worst scenario's, while the baselines are evaluated with one "
                  f"derivative set (`{summary.get('baseline_derivatives_source', '?')}`) only and are not robust, so "
                  "a negative gain does not mean that a fixed gearing does better in the worst case.", ""]
    lines += _status_section(schedule, summary) + [""]
    comparison = _linear_comparison_section(schedule, summary)
    if comparison:
        lines += comparison + [""]
    if figures:
        lines += ["## Figures", ""]
        for name, caption in figures:
            lines += [f"![{caption}](figures/{name})", "", f"*{caption}.*", ""]
    if len(schedule) <= 60:
        lines += _schedule_table(schedule) + [""]
    lines += ["## Files", "",
              "`schedule.csv` (one row per lambda), `baselines.csv` (fixed-gearing baselines, long format), "
              + ("`scenarios.csv` (each robust scenario), " if problem.schedule.objective == "robust-max-lift" else "")
              + "`summary.json` (derived numbers, solver status, versions).", ""]
    return "\n".join(lines)


def index_markdown(rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> str:
    """The text of a batch's ``index.md``: one row per problem, linking to its report."""
    lines = ["# Batch index", "", f"{len(rows)} problems: "
             + ", ".join(f"{k} {v}" for k, v in sorted(_count(r['status'] for r in rows).items())) + ".", ""]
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


def _count(values: Iterable[str]) -> dict[str, int]:
    out: dict[str, int] = {}
    for v in values:
        out[v] = out.get(v, 0) + 1
    return out
