"""Problem files: TOML -> the frozen dataclasses of :mod:`gearing_opt.files.spec` (the schema of ``contract.md``),
and :class:`ProblemError`.

Angles are given in degrees in the file (keys ending ``_deg``) and held in radians here (fields
without the suffix). Every check names the file, the table, the key, the value and what is allowed;
a file's faults are all reported at once, one line each (``ProblemError.errors``). The dataclasses are
re-exported here (``from gearing_opt.files.section import Problem`` keeps working); :func:`replace_problem`
changes a problem in code and re-validates it as a file, re-deriving its derivatives.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, TypeVar

import numpy as np

from . import schema as S
from ..aero.derivatives import DERIVATIVE_FIELDS, Derivatives
from ..aero.resolve import resolve_derivatives, resolve_scenarios
from ..model.equilibrium import SectionModel, divergence_eigen_lambda
from ..model.margin import exclusion_warnings, flutter_limit, included_points
from .scenario_spec import parse_scenario_table
from .reader import TableReader, changed_tables, path_problem, read_problem_file
from ..options import DEFLECTION_MODELS, TRAILING_EDGES
from .schema import Field, ProblemError, table_error
from .keys import LIMITS, SCHEDULE, SECTION, TOP, field_default, objective, pick
from .unstated import NO_FLUTTER, NOT_LIMITED, RIGID, unstated_warnings
from .work import MAX_GEARINGS, MAX_SCENARIOS, check_work, estimate
from .spec import (ACTUATOR_RANGES, AERO_RANGES, AERO_SOURCES, HINGE_SOURCES, INERTIA_RANGES, LAMBDA_MAX,
                   LIFT_MODELS, NAME_RE, NAME_TEXT, NAMED_GEARINGS, OBJECTIVES, PAPER_CHORD_FRACTIONS,
                   PAPER_GEOMETRY_SOURCES, SCENARIO_NAMES, SCHEDULE_RANGES, SOLVERS, Actuators,
                   AeroSpec, Compare, Inertia, Limits, Problem, Schedule, ScheduleVariable, Section, default_multistart)

if TYPE_CHECKING:
    from .surfaces import SurfacesProblem
    from .wing import WingProblem

#: a problem of any kind (``replace_problem`` returns the kind it is given)
AnyProblemT = TypeVar("AnyProblemT", "Problem", "SurfacesProblem", "WingProblem")
_T = TypeVar("_T")

__all__ = ["Section", "AeroSpec", "Actuators", "Limits", "Schedule", "Compare", "Inertia", "Problem", "ProblemError",
           "load_problem", "problem_from_dict", "problem_to_dict", "replace_problem", "problem_warnings", "work_size",
           "SCHEMA", "path_problem", "AERO_SOURCES", "OBJECTIVES"]

#: names a batch uses for its own files in the results folder
RESERVED_NAMES = ("index.md", "index.csv")


# ---- tables -----------------------------------------------------------------------------------

def _attr(key: str) -> str:
    """The dataclass field a key of ``[limits]`` or ``[inertia]`` is read into: the key without its unit."""
    return re.sub(r"_(deg|kg(_m2?|_s)?|N_m_s)$", "", key)


_AERO = {
    "source": Field(S.choice(*AERO_SOURCES), "paper-numerical"),
    "airfoil": Field(S.text(r"(?i)naca\d{4}", "a NACA 4-digit code such as \"naca0012\""), "naca0012"),
    "panels": Field(S.integer(20, 2000), 200),
    "deflection_model": Field(S.choice(*DEFLECTION_MODELS), "rotate"),
    "trailing_edge": Field(S.choice(*TRAILING_EDGES), None),
    "reynolds": Field(AERO_RANGES["reynolds"], 3.0e5),
    "hinge_source": Field(S.choice(*HINGE_SOURCES), None),  # None: the source's default (aero/resolve.py)
    "lift_model": Field(S.choice(*LIFT_MODELS), "linear"),
    "cl_saturation": Field(AERO_RANGES["cl_saturation"], None),
    "table": Field(S.text(None, "a path to a CSV file"), None),
    "allow_geometry_mismatch": Field(S.boolean(), False),
    **{name: Field(AERO_RANGES[name], None) for name in DERIVATIVE_FIELDS},
}
# stiffness inf (rigid) and torque limits None (hinge moments not limited) when not given
_ACTUATORS = {k: Field(rng, field_default(Actuators, k)) for k, rng in ACTUATOR_RANGES.items()}
_SCHEDULE = pick(SCHEDULE, "points", objective=objective(OBJECTIVES, "max-lift"),
                 te_deflection_deg=SCHEDULE["held_deg"], target=SCHEDULE["target"],
                 rate_limit=Field(SCHEDULE_RANGES["rate_limit"], None),
                 box_sigma=Field(SCHEDULE_RANGES["box_sigma"], None), solver=Field(S.choice(*SOLVERS), "convex"),
                 multistart=Field(S.integer(0, 64), None)) | pick(SCHEDULE, "lambda", "velocity_m_s",
                                                                  "deflection_rate_deg", "between_points", "tie_break")
#: the key of each Inertia field: its name with its unit
_INERTIA_KEYS = ("plunge_mass_kg", "static_moment_kg_m", "pitch_inertia_kg_m2", "te_inertia_kg_m2", "le_inertia_kg_m2",
                 "te_static_moment_kg_m", "le_static_moment_kg_m", "plunge_damping_kg_s", "pitch_damping_N_m_s",
                 "plunge_friction", "pitch_friction", "te_damping_N_m_s", "le_damping_N_m_s")
_INERTIA = {k: Field(INERTIA_RANGES[_attr(k)], field_default(Inertia, _attr(k))) for k in _INERTIA_KEYS} | {
    "flutter_with_damping": Field(S.boolean(), False)}
_TABLES = ("section", "aero", "actuators", "limits", "schedule", "compare", "inertia")
#: the same keys under the names every kind of file uses (unit in the name, as ``[[surface]]`` and wing files):
#: table -> {that name: the te/le shorthand's key}; a file gives either name of a key, not both (docs/contract.md,
#: "Keys")
ALIASES: dict[str, Mapping[str, str]] = {
    "actuators": {"te_stiffness_Nm_per_rad": "te_stiffness", "le_stiffness_Nm_per_rad": "le_stiffness",
                  "te_torque_limit_Nm": "te_torque_limit", "le_torque_limit_Nm": "le_torque_limit"},
    "schedule": {"held_deg": "te_deflection_deg"},
}
#: the schema of each table: key -> Field (the checks are the Range objects of gearing_opt.files.spec)
SCHEMA: dict[str, Mapping[str, Field]] = {"": TOP, "section": SECTION, "aero": _AERO, "actuators": _ACTUATORS,
                                          "limits": LIMITS, "schedule": _SCHEDULE, "inertia": _INERTIA}


def load_problem(path: str | Path) -> Problem:
    """Read and validate one problem file.

    Raises
    ------
    ProblemError
        Every fault of the file, one line each (``err.errors``; ``str(err)`` joins them with newlines),
        each naming the file, the table, the key, the value and what is allowed.
    """
    data, file, path = read_problem_file(path)
    return problem_from_dict(data, file=file, path=path)


def problem_from_dict(data: Mapping[str, Any], *, file: str = "<dict>", path: Path | None = None) -> Problem:
    """Validate an already-parsed problem (the dictionary of a TOML file); the documented way to build a
    problem in code (see also :func:`replace_problem`).

    Every fault is collected: each table is checked on its own, and a stage that needs values of a table
    that failed is skipped. One :class:`ProblemError` then holds them all (one line each).
    """
    if isinstance(data, Mapping) and isinstance(data.get("wing"), dict):
        raise ProblemError(f"{file}: a flexible-wing problem ([wing]): `gearing-opt check | solve | batch | flutter` "
                           "take it, and go.load (or go.load_wing_problem) in Python; this loader is for section "
                           "problems", file=file, table="wing")
    try:
        return _from_dict(data, file, path)
    except RecursionError:
        raise ProblemError(f"{file}: values nested too deeply (a problem file needs at most 2 levels)",
                           file=file) from None


def _read_parts(data: Mapping[str, Any], file: str, path: Path | None, col: S.Collector
                ) -> tuple[Any, Section | None, AeroSpec | None, Actuators | None, Limits | None, Schedule | None,
                           Compare | None, Inertia | None]:
    """(top-level keys, section, aero, actuators, limits, schedule, compare, inertia), each None where it fails
    (its faults kept in ``col``) or its table is not usable."""
    table = TableReader(col, data, file, top=TOP, tables=_TABLES, required=("section", "schedule"),
                        aliases=ALIASES)
    top, sec_raw, aero_raw = table.top(), table("section", SECTION), table("aero", _AERO)
    act_raw, lim_raw = table("actuators", _ACTUATORS), table("limits", LIMITS)
    sch_raw = table("schedule", _SCHEDULE, extra_ok=("scenarios",))
    cmp_raw = table("compare", {"gearing": Field(_check_gearings, None)})
    inertia_raw = table("inertia", _INERTIA) if "inertia" in data else None
    if sch_raw is not None and aero_raw is not None:
        col.stage(_unused_keys, file, data, sch_raw["objective"], aero_raw["lift_model"])
    aero, schedule = col.when(_aero_spec, aero_raw, file, path=path), col.when(_schedule, sch_raw, file)
    compare = (Compare(tuple(cmp_raw["gearing"])) if cmp_raw["gearing"] is not None else Compare()) \
        if cmp_raw is not None else None
    section, actuators = _built(Section, sec_raw), _built(Actuators, act_raw)
    return top, section, aero, actuators, _built(Limits, lim_raw), schedule, compare, _built(Inertia, inertia_raw)


def _built(cls: type[_T], raw: dict[str, Any] | None) -> _T | None:
    """The dataclass of a table's values (None when the table failed); each key is the field of its name without
    the unit (:func:`_attr`)."""
    return cls(**{_attr(k): v for k, v in raw.items()}) if raw is not None else None


def _derivatives(file: str, aero: AeroSpec, section: Section, schedule: Schedule, actuators: Actuators,
                 limits: Limits) -> tuple[Derivatives, tuple[tuple[str, Derivatives], ...]]:
    """(the problem's derivative set, robust-max-lift's scenario sets); hinge coefficients where needed."""
    try:
        derivs = resolve_derivatives(aero, section)
        scen = resolve_scenarios(schedule, aero, section, derivs) if schedule.objective == "robust-max-lift" else ()
    except (ValueError, ImportError) as exc:
        raise table_error(file, "aero", None, str(exc)) from None
    limited = actuators.te_torque_limit is not None or actuators.le_torque_limit is not None
    needs_hinge = (not actuators.rigid) or (limits.torque and limited)
    if needs_hinge and not derivs.has_hinge:
        raise table_error(file, "aero", None, "hinge-moment coefficients are unknown; give ch_* keys or a hinge_source")
    return derivs, scen


def _check_mass_matrix(problem: Problem, file: str) -> None:
    """A problem with [inertia]: its mass matrix is positive definite."""
    from ..dynamics.model import mass_matrix_error  # the dynamics (scipy.optimize, pandas) only with [inertia]

    if (why := mass_matrix_error(problem)) is not None:
        raise ProblemError(f"{file}: {why}", file=file, table="inertia", key="pitch_inertia_kg_m2")


def _from_dict(data: Mapping[str, Any], file: str, path: Path | None) -> Problem:
    if not isinstance(data, Mapping):
        raise ProblemError(f"{file}: a problem must be a table of tables, got {type(data).__name__}", file=file)
    if "surface" in data and "wing" not in data:
        raise ProblemError(f"{file}: [[surface]] tables make an n-surface problem: load it with "
                           "gearing_opt.files.surfaces.load_surfaces_problem (the CLI does); the te/le keys are the "
                           "two-surface shorthand and cannot be mixed with [[surface]]", file=file,
                           table="surface")
    col = S.Collector()
    top, section, aero, actuators, limits, schedule, compare, inertia = _read_parts(data, file, path, col)
    col.when(_cross_checks, file, aero, limits, schedule)
    col.when(_geometry_check, file, aero, section, schedule)
    col.when(_work_budget, file, aero, schedule, compare=compare)
    name = col.stage(_problem_name, top["name"], file, path) if top is not None else None
    if col.found or None in (top, section, aero, actuators, limits, schedule, compare, name):
        raise S.ordered_error(col.found)
    assert section is not None and aero is not None and actuators is not None and limits is not None
    assert schedule is not None and compare is not None and top is not None and name is not None

    derivs, scen = _derivatives(file, aero, section, schedule, actuators, limits)
    _physical_checks(file, derivs, section, schedule)
    problem = Problem(name=name, description=top["description"], path=path, section=section, aero=aero,
                      actuators=actuators, limits=limits, schedule=schedule, compare=compare,
                      derivatives=derivs, scenario_derivatives=scen, inertia=inertia,
                      derived_for=section.geometry,
                      unstated_stiffness=tuple(s for s in ("te", "le")
                                               if not _given(data, "actuators", f"{s}_stiffness")),
                      unstated_paper=tuple(f"[{t}] {k}" for t, k in _PAPER_DEFAULTS if not _given(data, t, k)
                                           and not (k == "source" and all(_given(data, "aero", d)
                                                                          for d in DERIVATIVE_FIELDS))))
    if inertia is not None:
        _check_mass_matrix(problem, file)
    _check_bounded(problem, file)
    return problem


def _problem_name(given: str | None, file: str, path: Path | None) -> str:
    name = given if given is not None else (path.stem if path is not None else "problem")
    if not re.fullmatch(NAME_RE, name):
        raise ProblemError(f"{file}: name = {S.fmt_value(name)} (the file's stem): must be {NAME_TEXT}; set name = "
                           "\"...\"", file=file, table="", key="name")
    if name in RESERVED_NAMES:
        raise ProblemError(f"{file}: name = \"{name}\": reserved for the batch index; choose another name",
                           file=file, table="", key="name")
    return name


def _geometry_check(file: str, aero: AeroSpec, section: Section, schedule: Schedule) -> None:
    """The paper's derivative sets belong to its surfaces (f_LE = 0.15, f_TE = 0.20, Table 1)."""
    paper = [aero.source] if aero.source in PAPER_GEOMETRY_SOURCES else []
    paper += [s for s in schedule.scenarios if s in PAPER_GEOMETRY_SOURCES and s not in paper]
    if not paper:
        if aero.allow_geometry_mismatch:
            raise table_error(file, "aero", "allow_geometry_mismatch", "allow_geometry_mismatch = true: only used when "
                              "a paper derivative set (source or scenarios paper-numerical, paper-experimental, box) "
                              "is used; remove it")
        return
    le, te = section.geometry
    le0, te0 = PAPER_CHORD_FRACTIONS
    if aero.allow_geometry_mismatch or (math.isclose(le, le0, abs_tol=1e-9) and math.isclose(te, te0, abs_tol=1e-9)):
        return
    which = f'[aero] source = "{aero.source}"' if aero.source in paper else f"[schedule] scenarios {paper[0]}"
    raise ProblemError(
        f"{file}: {which}: the paper's derivatives belong to LE/TE chord fractions {le0:g}/{te0:g}, but [section] "
        f"le_chord_fraction = {le:g}, te_chord_fraction = {te:g}; use a source computed for this geometry "
        "(thin-airfoil, panel, neuralfoil, table) or set [aero] allow_geometry_mismatch = true if the derivatives are "
        "meant for these surfaces", file=file, table="aero" if aero.source in paper else "schedule",
        key="source" if aero.source in paper else "scenarios")


#: the work one file may ask for (issue 13.14), sized so one problem stays near 1 GB of memory and about a
#: minute on one core (measured: robust-box 625 points x 32 scenarios, 5.1 s and 258 MB; nonlinear-table
#: 100 points x 2 starts, 5.2 s; 1e5 points x 32 scenarios needed 24 GB): LP points x scenarios for the
#: convex solver, NLP solves (points x starts x scenarios) for the nonlinear one
MAX_CONVEX_POINT_SCENARIOS = 100_000
MAX_NONLINEAR_SOLVES = 2_000


def work_size(aero: AeroSpec, schedule: Schedule) -> tuple[str, int, int]:
    """(what, size, budget) of the work a problem asks for: the convex solver solves ``points x scenarios``
    LP blocks, the nonlinear one ``points x (1 + multistart) x scenarios`` NLPs (box: 32 scenarios)."""
    n_scen = 32 if schedule.scenarios == ("box",) else max(1, len(schedule.scenarios))
    if schedule.solver == "nonlinear":
        extra = schedule.multistart if schedule.multistart is not None else default_multistart(aero.lift_model)
        return ("nonlinear solves (points x starts x scenarios)", schedule.points * (1 + extra) * n_scen,
                MAX_NONLINEAR_SOLVES)
    return "LP points x scenarios", schedule.points * n_scen, MAX_CONVEX_POINT_SCENARIOS


def _work_budget(file: str, aero: AeroSpec, schedule: Schedule, compare: Compare | None) -> None:
    what, size, budget = work_size(aero, schedule)
    if size <= budget:  # the one estimate of every kind of file (gearing_opt.files.work), the convex solver's
        n_scen = size // schedule.points if schedule.solver != "nonlinear" else 1
        gearings = len(compare.gearing) if compare is not None else 0
        values = {"points": schedule.points, "scenarios": n_scen, "surfaces": 2, "gearings": gearings}
        check_work(estimate(schedule.points, scenarios=n_scen, gearings=gearings,
                            continuous=schedule.deflection_rate is not None or schedule.between_points),
                   file=file, values=values, tables={})
        return
    per_point = size // schedule.points
    largest = max(budget // per_point, 0)
    raise table_error(file, "schedule", "points", f"points = {schedule.points}: {size} {what} exceeds the budget of "
                      f"{budget} one problem may use; the largest points that fits is {largest} (or split the lambda "
                      "range over several files)")


#: the [limits] keys that bound the servo commands, in the order the unbounded-lift error names them
_BOUNDING_KEYS = ("te_deflection_deg", "le_deflection_deg", "te_command_deg", "le_command_deg", "cl_max")


def _check_bounded(problem: Problem, file: str) -> None:
    """The lift must be bounded at every scheduled lambda > 0 inside the divergence margin: the recession test of
    the problem's system (:func:`gearing_opt.system.bounded.unbounded_lambdas`; nominal derivatives, linear lift,
    every limit the schedule enforces, the actual TE deflection held for max-control-power)."""
    from ..system.bounded import unbounded_lambdas

    lam = problem.lambdas()
    lam_eff = divergence_eigen_lambda(SectionModel.from_problem(problem))
    bad = unbounded_lambdas(problem, lam[included_points(lam, lam_eff, problem.limits.divergence_margin)])
    if not bad:
        return
    unset = [k for k in _BOUNDING_KEYS if getattr(problem.limits, _attr(k)) is None]
    raise table_error(file, "limits", unset[0] if unset else None, f"the lift is unbounded at lambda = {bad[0]:.4g} "
                      f"(objective = \"{problem.schedule.objective}\"): the limits given leave the servo commands free "
                      f"in one direction; set one of {', '.join(unset)}")


def _check_gearings(value: Any) -> list[float | str]:
    if not isinstance(value, list) or not value:
        raise ValueError('must be a non-empty list of numbers or "reversal-free" / "rigid"')
    if len(value) > MAX_GEARINGS:
        raise ValueError(f"{len(value)} gearings, at most {MAX_GEARINGS} (docs/contract.md, Limits)")
    out: list[float | str] = []
    for k, v in enumerate(value):
        if isinstance(v, str):
            if v not in NAMED_GEARINGS:
                raise ValueError(f'entry {k + 1} ("{v}") must be a number or one of {", ".join(NAMED_GEARINGS)}')
            out.append(v)
        else:
            try:
                out.append(S.real(-1e3, 1e3)(v))
            except ValueError as exc:
                raise ValueError(f"entry {k + 1} ({S.fmt_value(v)}) {exc}") from None
    return out


def _unused_keys(file: str, data: Mapping[str, Any], objective: str, lift_model: str) -> None:
    """Keys that the chosen objective or lift model would ignore are errors, not silently dropped."""
    solver = data["schedule"].get("solver", "convex")
    used_with = (("schedule", "target", objective == "min-effort", 'objective = "min-effort"'),
                 ("schedule", "multistart", solver == "nonlinear", 'solver = "nonlinear"'),
                 ("aero", "cl_saturation", lift_model == "saturating", 'lift_model = "saturating"'),
                 ("aero", "table", lift_model == "table", 'lift_model = "table"'))
    found = [ProblemError(f"{file}: [{table}] {key} = {S.fmt_value(data[table][key])}: only used with {needs}; remove "
                          "it", file=file, table=table, key=key)
             for table, key, used, needs in used_with if key in data.get(table, {}) and not used]
    if found:
        raise ProblemError.combine(found)


def _physical_checks(file: str, d: Derivatives, section: Section, schedule: Schedule) -> None:
    """Values each valid alone that make no physical sense together."""
    if d.cl_alpha <= 0:
        raise table_error(file, "aero", "cl_alpha", f"cl_alpha = {d.cl_alpha:g} ({d.source}): must be > 0 (a lifting "
                          "section)")
    if schedule.variable == "velocity_m_s":
        from ..model.conversions import lambda_from_velocity

        lam_hi = float(lambda_from_velocity(section, schedule.high))
        if lam_hi > LAMBDA_MAX:
            raise table_error(file, "schedule", "velocity_m_s", f"velocity_m_s = [{schedule.low:g}, "
                              f"{schedule.high:g}]: reaches lambda = {lam_hi:.4g}; must stay <= {LAMBDA_MAX:g}")


#: |C_L| a lift table may have at alpha = beta = gamma = 0 (alpha is measured from the zero-lift line)
ZERO_LIFT_TOL = 0.02


def _value_at_origin(axes: tuple[np.ndarray, np.ndarray, np.ndarray], values: np.ndarray) -> float | None:
    """The table value at (0, 0, 0) where that is a grid point, else None."""
    idx = []
    for ax in axes:
        hit = np.flatnonzero(np.abs(ax) <= 1e-12)
        if hit.size == 0:
            return None
        idx.append(int(hit[0]))
    return float(values[idx[0], idx[1], idx[2]])


def _aero_spec(raw: dict[str, Any], file: str, path: Path | None) -> AeroSpec:
    overrides = {n: raw[n] for n in DERIVATIVE_FIELDS if raw[n] is not None}
    table = None
    if raw["table"] is not None:
        base = path.parent if path is not None else Path.cwd()
        try:
            table = (base / raw["table"]).resolve()
        except (OSError, ValueError, RuntimeError) as exc:
            raise table_error(file, "aero", "table", f"table = {S.fmt_value(raw['table'])}: cannot use the path "
                              f"({path_problem(exc)})") from None
    if raw["source"] == "table":
        for n in ("cl_alpha", "cl_beta", "cm_beta", "cl_gamma", "cm_gamma"):
            if n not in overrides:
                raise table_error(file, "aero", n, f"missing required key '{n}' (source = \"table\")")
    if raw["lift_model"] == "saturating" and raw["cl_saturation"] is None:
        raise table_error(file, "aero", "cl_saturation", "missing required key 'cl_saturation' (lift_model = "
                          "\"saturating\")")
    if raw["lift_model"] == "table":
        if table is None:
            raise table_error(file, "aero", "table", "missing required key 'table' (lift_model = \"table\")")
        from ..model.table_lift import TableError, read_table

        try:
            grid = read_table(table)  # the whole grid is checked now (fast), the interpolant is built when solving
        except TableError as exc:  # its message starts with the table's path: the key's value names it already
            why = str(exc).removeprefix(f"{table}: ")
            raise table_error(file, "aero", "table", f"table = {S.fmt_value(raw['table'])}: {why}") from None
        cl0 = _value_at_origin(grid.axes_rad, grid.cl)
        if cl0 is not None and abs(cl0) > ZERO_LIFT_TOL:
            raise table_error(file, "aero", "table", f"table = {S.fmt_value(raw['table'])}: cl = {cl0:.4g} at alpha = "
                              "beta = gamma = 0; alpha_deg must be measured from the zero-lift line (|cl| <= "
                              f"{ZERO_LIFT_TOL:g} there), as the model's alpha is (shift the table's alpha axis)")
    return AeroSpec(source=raw["source"], airfoil=raw["airfoil"].lower(), panels=raw["panels"],
                    deflection_model=raw["deflection_model"], trailing_edge=raw["trailing_edge"],
                    reynolds=raw["reynolds"],
                    hinge_source=raw["hinge_source"], lift_model=raw["lift_model"],
                    cl_saturation=raw["cl_saturation"], table=table, overrides=overrides,
                    allow_geometry_mismatch=raw["allow_geometry_mismatch"])


def _scenario_tables(value: list[dict[str, Any]], file: str) -> tuple[Any, ...]:
    """The ``[[schedule.scenario]]``-style tables of ``scenarios``, with distinct names."""
    if len(value) + 1 > MAX_SCENARIOS:
        raise table_error(file, "schedule", "scenarios", f"scenarios: {len(value)} tables, at most {MAX_SCENARIOS - 1} "
                          f"(with the nominal {MAX_SCENARIOS} scenarios; docs/contract.md, Limits)")
    try:
        specs = tuple(parse_scenario_table(k + 1, v) for k, v in enumerate(value))
    except ValueError as exc:
        raise table_error(file, "schedule", "scenarios", f"scenarios {exc}") from None
    if len({sp.name for sp in specs}) != len(specs):
        raise table_error(file, "schedule", "scenarios", "scenarios: names must be distinct")
    return specs


def _scenario_names(value: list[str], file: str) -> tuple[str, ...]:
    """A ``scenarios`` list of distinct derivative-set names."""
    for v in value:
        if v not in SCENARIO_NAMES:
            raise table_error(file, "schedule", "scenarios", f"scenarios = {S.fmt_value(value)}: entry "
                              f"{S.fmt_value(v)} must be one of {', '.join(SCENARIO_NAMES)}")
    if len(set(value)) != len(value):
        raise table_error(file, "schedule", "scenarios", f"scenarios = {S.fmt_value(value)}: names must be distinct")
    return tuple(value)


def _scenarios(raw: dict[str, Any], file: str, objective: str, box_sigma: Any
               ) -> tuple[tuple[str, ...], tuple[Any, ...]]:
    """(scenario names, scenario tables) of ``[schedule] scenarios`` (required by robust-max-lift only)."""
    if "scenarios" not in raw:
        if objective == "robust-max-lift":
            raise table_error(file, "schedule", "scenarios", "missing required key 'scenarios' (objective = "
                              "\"robust-max-lift\")")
        return (), ()
    value = raw["scenarios"]
    specs: tuple[Any, ...] = ()
    if value == "box":
        scenarios: tuple[str, ...] = ("box",)
        if box_sigma is None:
            raise table_error(file, "schedule", "box_sigma", "missing required key 'box_sigma' (scenarios = \"box\")")
    elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
        specs = _scenario_tables(value, file)
        scenarios = tuple(sp.name for sp in specs)
    elif isinstance(value, list) and value and all(isinstance(v, str) for v in value):
        scenarios = _scenario_names(value, file)
    else:
        raise table_error(file, "schedule", "scenarios", f"scenarios = {S.fmt_value(value)}: must be \"box\", a "
                          "non-empty list of derivative-set names or of scenario tables")
    if objective != "robust-max-lift":
        raise table_error(file, "schedule", "scenarios", "scenarios is only used with objective = \"robust-max-lift\"")
    return scenarios, specs


def _schedule(raw: dict[str, Any], file: str) -> Schedule:
    lam, vel = raw["lambda"], raw["velocity_m_s"]
    if (lam is None) == (vel is None):
        raise ProblemError(f"{file}: [schedule] give exactly one of 'lambda' or 'velocity_m_s'"
                           + (" (both given)" if lam is not None else " (neither given)"),
                           file=file, table="schedule", key="lambda")
    variable: ScheduleVariable = "lambda" if lam is not None else "velocity_m_s"
    low, high = lam if lam is not None else vel
    objective = raw["objective"]
    box_sigma = raw["box_sigma"]
    scenarios, specs = _scenarios(raw, file, objective, box_sigma)
    if box_sigma is not None and scenarios != ("box",):
        raise table_error(file, "schedule", "box_sigma", "box_sigma is only used with scenarios = \"box\"")
    if objective in ("max-control-power", "min-effort") and raw["te_deflection_deg"] is None:
        raise table_error(file, "schedule", "te_deflection_deg", "missing required key 'te_deflection_deg' (objective "
                          f"= \"{objective}\" holds the TE at it)")
    return Schedule(variable=variable, low=low, high=high, points=raw["points"], objective=objective,
                    te_deflection=raw["te_deflection_deg"], target=raw["target"], rate_limit=raw["rate_limit"],
                    scenarios=scenarios, box_sigma=box_sigma, solver=raw["solver"], multistart=raw["multistart"],
                    deflection_rate=raw["deflection_rate_deg"],
                    between_points=raw["between_points"], scenario_specs=specs, tie_break=raw["tie_break"])


def _cross_checks(file: str, aero: AeroSpec, lim: Limits, sch: Schedule) -> None:
    """Combinations that no single key can reject."""
    if aero.lift_model != "linear" and sch.solver != "nonlinear":
        raise table_error(file, "aero", "lift_model", f"lift_model = \"{aero.lift_model}\" needs [schedule] solver = "
                          "\"nonlinear\"")
    if sch.rate_limit is not None and sch.solver == "convex" and sch.objective in ("max-lift", "robust-max-lift"):
        raise table_error(file, "schedule", "rate_limit", f"rate_limit with objective = \"{sch.objective}\" constrains "
                          "r = gamma/beta with both deflections free, which is not convex; use deflection_rate_deg (a "
                          "rate on each surface's deflection) or solver = \"nonlinear\"")
    if sch.solver == "nonlinear" and sch.tie_break != "smallest":
        raise table_error(file, "schedule", "tie_break", f"tie_break = \"{sch.tie_break}\" needs solver = \"convex\" "
                          "(the nonlinear solver has no tie-break among equal optima)")
    if sch.solver == "nonlinear" and sch.deflection_rate is not None:
        raise table_error(file, "schedule", "deflection_rate_deg", "deflection_rate_deg needs solver = \"convex\" (the "
                          "nonlinear solver has rate_limit on r)")
    if sch.solver == "nonlinear" and lim.q_margin > 0:
        raise table_error(file, "limits", "q_margin", f"q_margin = {lim.q_margin:g} needs [schedule] solver = "
                          "\"convex\" (the nonlinear solver enforces the limits at the grid points only)")
    if sch.te_deflection is not None and lim.te_deflection is not None and sch.te_deflection > lim.te_deflection \
            and sch.objective in ("max-control-power", "min-effort"):
        raise table_error(file, "schedule", "te_deflection_deg", "te_deflection_deg = "
                          f"{math.degrees(sch.te_deflection):g}: must not exceed [limits] te_deflection_deg = "
                          f"{math.degrees(lim.te_deflection):g}")


# ---- problems in code: back to a dictionary, changed and re-validated; warnings --------------------

def problem_to_dict(problem: Problem) -> dict[str, Any]:
    """The problem as the dictionary of a TOML file (degrees in the ``*_deg`` keys), such that
    ``problem_from_dict(problem_to_dict(p))`` gives ``p`` back (derivatives re-resolved; an angle limit
    may differ by one rounding of the radians -> degrees -> radians conversion)."""
    s, a, act, lim, sch = problem.section, problem.aero, problem.actuators, problem.limits, problem.schedule
    deg = math.degrees
    aero = {k: str(v) if k == "table" else v for k in _AERO if k not in DERIVATIVE_FIELDS
            and (v := getattr(a, k)) is not None and v is not False  # the default again where the file left it out
            and f"[aero] {k}" not in problem.unstated_paper} | dict(a.overrides)  # (replace_problem keeps the warning)
    limits = {k: deg(v) if k.endswith("_deg") else v for k in LIMITS if (v := getattr(lim, _attr(k))) is not None}
    schedule: dict[str, Any] = {sch.variable: [sch.low, sch.high], "points": sch.points, "objective": sch.objective,
                                "solver": sch.solver, "between_points": sch.between_points}
    if sch.tie_break != "smallest":
        schedule["tie_break"] = sch.tie_break
    optional_sch = {"te_deflection_deg": None if sch.te_deflection is None else deg(sch.te_deflection),
                    "target": sch.target if sch.objective == "min-effort" else None,
                    "rate_limit": sch.rate_limit, "box_sigma": sch.box_sigma, "multistart": sch.multistart,
                    "deflection_rate_deg": None if sch.deflection_rate is None else deg(sch.deflection_rate),
                    "scenarios": None if not sch.scenarios else (
                        "box" if sch.scenarios == ("box",) else [sp.to_table() for sp in sch.scenario_specs]
                        if sch.scenario_specs else list(sch.scenarios))}
    schedule.update({k: v for k, v in optional_sch.items() if v is not None})
    out: dict[str, Any] = {
        "name": problem.name, "description": problem.description,
        "section": {k: getattr(s, k) for k in SECTION if f"[section] {k}" not in problem.unstated_paper},
        "aero": aero,
        "actuators": {k: getattr(act, k) for k in _ACTUATORS if getattr(act, k) is not None
                      and k not in {f"{s}_stiffness" for s in problem.unstated_stiffness}},
        "limits": limits, "schedule": schedule,
        "compare": {"gearing": list(problem.compare.gearing)},
    }
    if problem.inertia is not None:
        out["inertia"] = {k: v for k in _INERTIA if (v := getattr(problem.inertia, _attr(k))) is not None}
    return out


def replace_problem(problem: AnyProblemT, *, name: str | None = None, description: str | None = None,
                    **tables: Any) -> AnyProblemT:
    """A copy of ``problem`` (any kind: te/le ``Problem``, ``SurfacesProblem``, ``WingProblem``) with some keys
    changed, validated as a file is (by the kind's loader) and with every dependent value re-derived (the
    derivatives of a changed geometry, the boundedness check).

    Keys are those of the problem file, in its units (degrees in ``*_deg`` keys); a value ``None``
    removes the key (its default applies again)::

        p2 = go.replace_problem(p, section={"chord": 0.4, "te_chord_fraction": 0.25},
                                aero={"source": "thin-airfoil"}, limits={"cl_max": None})

    ``[[surface]]`` tables (n-surface and wing files) take a mapping surface name -> {key: value}, or a list of
    tables that replaces them all: ``go.replace_problem(s, surface={"te": {"deflection_deg": 12.0}})``.

    Raises
    ------
    ProblemError
        Every fault of the changed problem, one line each, as for a file; an unknown table (one line naming the
        valid ones).
    TypeError
        ``problem`` is none of the three kinds.
    """
    from .surfaces import TABLES as SURFACES_TABLES, SurfacesProblem, surfaces_problem_from_dict
    from .wing import TABLES as WING_TABLES, WingProblem, wing_problem_from_dict

    kinds: dict[type, tuple[Any, tuple[str, ...], tuple[str, str]]] = {  # loader, tables, the grid's keys
        Problem: (problem_from_dict, _TABLES, ("lambda", "velocity_m_s")),
        SurfacesProblem: (surfaces_problem_from_dict, SURFACES_TABLES, ("lambda", "velocity_m_s")),
        WingProblem: (wing_problem_from_dict, WING_TABLES, ("dynamic_pressure_Pa", "velocity_m_s"))}
    kind = next((k for k in kinds if isinstance(problem, k)), None)
    if kind is None:
        raise TypeError(f"replace_problem takes a Problem, SurfacesProblem or WingProblem (go.load), got "
                        f"{type(problem).__name__}")
    loader, kind_tables, grid = kinds[kind]
    source = problem_to_dict(problem) if isinstance(problem, Problem) else problem.source
    data = changed_tables(source, tables, tables=kind_tables, grid=grid, name=name, description=description,
                          arrays=() if isinstance(problem, Problem) else ("surface",))
    file = str(problem.path) if problem.path is not None else f"<{problem.name}>"
    out: AnyProblemT = loader(data, file=file, path=problem.path)
    return out


def problem_warnings(problem: Problem) -> list[str]:
    """What ``gearing-opt check`` reports without failing, one line each: schedule points past the
    divergence margin (they will be ``excluded-divergence``), points past the ``[limits]``
    flutter margin (above ``(1 - flutter_margin) * flutter_lambda``), and a ``[limits] flutter_lambda``
    given with compliant servos and no ``[inertia]`` (probably a rigid-servo value, maybe unconservative), and
    each physical key not given (:mod:`gearing_opt.files.unstated`: a servo stiffness -> rigid, a torque limit -> none,
    no flutter point -> no flutter limit)."""
    file = str(problem.path) if problem.path is not None else problem.name
    lam = problem.lambdas()
    out: list[str] = []
    lim = problem.limits
    lam_eff = divergence_eigen_lambda(SectionModel.from_problem(problem))
    lam_f, source = flutter_limit(problem)
    out += exclusion_warnings(file, lam, lam_eff, lim.divergence_margin, "lambda_DIV,eff", lam_f,
                              lim.flutter_margin, source, lim.q_margin)
    if lim.flutter_lambda is not None and not problem.actuators.rigid and problem.inertia is None:
        out.append(f"{file}: warning: [limits] flutter_lambda = {lim.flutter_lambda:.4g} with compliant servos "
                   "and no [inertia] may be unconservative: a published flutter point is normally the rigid-servo "
                   "one, and compliant surfaces can flutter lower (give [inertia] to compute it; docs/dynamics.md)")
    elif lim.flutter_lambda is None and not problem.actuators.rigid and problem.inertia is None:
        out.append(f"{file}: warning: compliant servos and no flutter point ([limits] flutter_lambda or [inertia]): "
                   "the schedule is not limited by flutter, which compliant surfaces can bring low "
                   "(docs/dynamics.md)")
    return out + unstated_warnings(file, _unstated(problem))


#: keys whose default is the paper's wind-tunnel model (Tables 1-2): a file that leaves them out gets its
#: derivatives or surface sizes, which ``check`` says (table, key)
_PAPER_DEFAULTS = (("aero", "source"), ("section", "le_chord_fraction"), ("section", "te_chord_fraction"))
_PAPER_MEANING = {"[aero] source": "the paper's numerical derivatives (Table 2, paper-numerical) are used where [aero] "
                                   "gives none",
                  "[section] le_chord_fraction": "the paper's LE surface, 0.15 of the chord",
                  "[section] te_chord_fraction": "the paper's TE surface, 0.20 of the chord"}


def _given(data: Mapping[str, Any], table: str, key: str) -> bool:
    """True when the file gives ``[table] key`` under its name or an alias (:data:`ALIASES`)."""
    given = data.get(table, {})
    names = {key} | {a for a, k in (ALIASES.get(table) or {}).items() if k == key}
    return isinstance(given, Mapping) and any(n in given for n in names)


def _unstated(problem: Problem) -> list[tuple[str, str]]:
    """(key label, meaning) of each physical key the problem leaves out (see :func:`problem_warnings`)."""
    act, lim = problem.actuators, problem.limits
    out = [(label, _PAPER_MEANING[label]) for label in problem.unstated_paper]
    out += [(f"[actuators] {s}_stiffness", RIGID) for s in problem.unstated_stiffness]
    out += [(f"[actuators] {s}_torque_limit", NOT_LIMITED) for s, v in
            (("te", act.te_torque_limit), ("le", act.le_torque_limit)) if v is None]
    if lim.flutter_lambda is None and problem.inertia is None and act.rigid:
        out.append(("[limits] flutter_lambda (nor [inertia])", NO_FLUTTER))
    return out
