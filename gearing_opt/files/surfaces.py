"""Section problem files with a list of surfaces (``[[surface]]`` tables) -> :class:`SurfacesProblem` (issue 10).

A TOML file with ``[[surface]]`` tables and no ``[wing]`` table is an n-surface section problem
(:func:`is_surfaces_file`); the te/le keys of today's files are the two-surface shorthand and may not
be mixed with ``[[surface]]`` in one file. Tables (SI; degrees only in keys ending ``_deg``):

- ``[section]``: ``chord``, ``span`` [m], ``k_alpha`` [N m/rad], ``k_h`` [N/m], ``e_over_c``,
  ``air_density`` (1.225 kg/m^3) -- as today, without ``te_chord_fraction``/``le_chord_fraction``.
- ``[aero]``: ``source`` = "thin-airfoil" (default: C_l_alpha = 2 pi, C_m_alpha = 0 and each surface's
  cl, cm, ch_alpha, ch_self by Glauert's theory for a flap of its chord fraction at its edge, the
  cross slopes between any two surfaces too, on one edge or on opposite edges: ``aero.thin_airfoil.hinge_slope``)
  | "table" (``cl_alpha`` required and every surface's ``cl`` and ``cm``); ``cl_alpha``, ``cm_alpha`` override;
  ``hinge_source`` = "thin-airfoil" | "none". Only overlapping surfaces on opposite edges (chord fractions adding
  to 1 or more) have no thin-airfoil cross slope: such a pair has a hinge-moment output only with
  ``ch_<other>`` overrides. The paper's derivative sets (and panel,
  neuralfoil) belong to the te/le shorthand.
- ``[[surface]]``: :mod:`gearing_opt.files.surface` (name, edge, chord_fraction, deflection_deg,
  command_deg, stiffness_Nm_per_rad, torque_limit_Nm, cl, cm, ch_alpha, ch_self, ch_<other name>).
- ``[limits]``: ``alpha_deg``, ``le_incidence_deg`` (on every leading-edge surface's local incidence
  ``<name>_incidence`` = alpha - delta), ``cl_max``, ``torque`` (true: the surfaces' torque limits apply),
  ``divergence_margin`` (0.2), ``flutter_lambda``, ``flutter_margin`` (0.15), ``q_margin`` (0: the limits
  also hold at lambda (1 +/- q_margin) with each point's commands; [0, 0.5] as the te/le files).
- ``[schedule]``: ``lambda`` = [lo, hi] or ``velocity_m_s`` = [lo, hi], ``points``, ``objective`` =
  "max-lift" | "max-control-power" | "min-effort" | "robust-max-lift" (with ``[[schedule.scenarios]]``
  tables, :mod:`gearing_opt.files.scenarios`), ``reference`` (required: the surface gearings are
  relative to, held by max-control-power and min-effort), ``held_deg`` (the reference's held actual
  deflection; default its ``deflection_deg``), ``target`` (min-effort: lift >= target x the rigid
  section's lift of the reference alone at ``held_deg``; 1.0), ``deflection_rate_deg`` (as the te/le
  files: |delta_s(lambda_j) - delta_s(lambda_i)| <= D (lambda_j - lambda_i) on every surface's actual
  deflection, deg per unit lambda; the reference's rows are void when it is held), ``between_points``
  (true: the limits hold for the commands interpolated linearly in lambda between grid points).
  docs/schedule.md.
- ``[compare]``: ``gearing`` = a list of inline tables ``{surface = ratio, ...}``: fixed-gearing baselines,
  ratios of actual deflections to the reference's (the reference 1, surfaces not named 0; |ratio| <= 1000).

Not available for ``[[surface]]`` files yet (refused with a message naming the key): the ``"box"`` scenarios,
``rate_limit`` on a gearing, ``[inertia]``, ``[actuators]``, the nonlinear solver and non-linear lift models.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
import copy
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import schema as S
from .kind import is_surfaces_file, problem_kind
from .reader import TableReader, read_problem_file
from ..options import SURFACES_AERO_SOURCES as AERO_SOURCES
from ..options import SURFACES_FREE_OBJECTIVES as FREE_OBJECTIVES
from ..options import SURFACES_OBJECTIVES as OBJECTIVES
from ..options import TieBreak
from .schema import Field, ProblemError, table_error
from .keys import LIMITS, SCHEDULE, SECTION, SURFACE_AERO, TOP, grid_key, objective, pick, surface_aero
from .scenarios import SurfaceScenario, read_scenarios
from .surface import (SURFACE_FIELDS, SurfaceSpec, build_surface, cross_slope, given_names, held_deflection,
                      read_surfaces, staged_reference, surface_limits)
from ..system.limits import OutputLimit
from ..system.section import SectionParameters, Surface
from .unstated import absent_stiffness
from .work import MAX_GEARINGS, check_work, estimate

__all__ = ["SurfacesProblem", "load_surfaces_problem", "surfaces_problem_from_dict", "is_surfaces_file",
           "is_surfaces_path", "problem_kind",
           "OBJECTIVES", "FREE_OBJECTIVES", "AERO_SOURCES", "NOT_YET", "TABLES", "SCHEMA"]


#: the tables of a file of this kind
TABLES: tuple[str, ...] = ("section", "aero", "surface", "limits", "schedule", "compare")
_SECTION = pick(SECTION, "chord", "span", "k_alpha", "k_h", "e_over_c", "air_density")
_LIMITS = pick(LIMITS, "alpha_deg", "le_incidence_deg", "cl_max", "torque", "divergence_margin", "flutter_lambda",
               "flutter_margin", "q_margin")
_SCHEDULE = {**pick(SCHEDULE, "points"), "objective": objective(OBJECTIVES, "max-lift"),
             **pick(SCHEDULE, "lambda", "velocity_m_s"), "reference": Field(S.text(None, "a surface name")),
             **pick(SCHEDULE, "held_deg", "target", "deflection_rate_deg", "between_points", "tie_break")}
#: keys of the te/le shorthand, per table: never in a ``[[surface]]`` file
#: the schema of each table: key -> Field ("surface": one [[surface]] entry)
SCHEMA: Mapping[str, Mapping[str, Field]] = {"": TOP, "section": _SECTION, "aero": SURFACE_AERO,
                                             "surface": SURFACE_FIELDS, "limits": _LIMITS, "schedule": _SCHEDULE}
_SHORTHAND = {
    "section": ("te_chord_fraction", "le_chord_fraction"),
    "limits": ("te_deflection_deg", "le_deflection_deg", "te_command_deg", "le_command_deg"),
    "schedule": ("te_deflection_deg",),
    "aero": ("cl_beta", "cl_gamma", "cm_beta", "cm_gamma", "ch_te_alpha", "ch_te_beta", "ch_te_gamma",
             "ch_le_alpha", "ch_le_beta", "ch_le_gamma"),
}
#: keys and tables of the te/le files that the n-surface path does not have yet
NOT_YET: Mapping[str, tuple[str, ...]] = {
    "": ("inertia", "actuators"),
    "schedule": ("rate_limit", "box_sigma", "solver", "multistart"),
    "aero": ("lift_model", "cl_saturation", "airfoil", "panels", "table", "reynolds"),
}


@dataclass(frozen=True, eq=False)  # holds an array
class SurfacesProblem:
    """A validated n-surface section problem (SI units, radians).

    Attributes
    ----------
    file, name, description : str
    section : SectionParameters
    surfaces : tuple[Surface, ...]      in file order
    reference : str                     the surface gearings are relative to
    limits : tuple[OutputLimit, ...]    on the system's named outputs
    lambdas : ndarray (points,)         lambda = q S c / k_alpha [-]
    air_density : float                 [kg/m^3]
    objective : str                     one of :data:`OBJECTIVES`
    held : float or None                reference's held deflection [rad] (max-control-power, min-effort)
    target : float                      min-effort's lift target, relative to the reference-only rigid lift [-]
    divergence_margin, flutter_margin : float   [-]
    flutter_lambda : float or None      [-]
    deflection_rate : float or None     ``[schedule] deflection_rate_deg``: |delta_s(i+1) - delta_s(i)| <=
                                        rate (lambda_i+1 - lambda_i) on every surface's actual deflection
                                        (the reference's rows void when it is held) [rad per unit lambda]
    between_points : bool               limits also hold between grid points (commands linear in lambda)
    q_margin : float                    limits also hold at lambda (1 +/- q_margin) with each point's commands [-]
    compare : tuple[mapping, ...]       ``[compare] gearing``: surface -> ratio of actual deflections to the
                                        reference's (reference 1, surfaces not named 0) [-]
    scenarios : tuple[SurfaceScenario, ...]   robust-max-lift: every scenario, ``"nominal"`` (the file's own
                                        section and surfaces) first; () for the other objectives
    path : Path or None                 the file it was read from
    source : mapping                    the tables as given (what ``go.replace_problem`` changes and re-validates)
    unstated_stiffness : tuple[str, ...]  the surfaces whose ``stiffness_Nm_per_rad`` the file does not give
                                        (rigid; ``check`` warns)
    """

    file: str
    name: str
    description: str
    section: SectionParameters
    surfaces: tuple[Surface, ...]
    reference: str
    limits: tuple[OutputLimit, ...]
    lambdas: np.ndarray
    air_density: float
    objective: str
    held: float | None
    target: float
    divergence_margin: float
    flutter_margin: float
    flutter_lambda: float | None
    deflection_rate: float | None = None
    between_points: bool = True
    q_margin: float = 0.0
    tie_break: TieBreak = "smallest"
    compare: tuple[Mapping[str, float], ...] = ()
    scenarios: tuple[SurfaceScenario, ...] = ()
    path: Path | None = None
    source: Mapping[str, Any] = field(default_factory=dict, repr=False)
    unstated_stiffness: tuple[str, ...] = ()

    @property
    def holds_reference(self) -> bool:
        """True when the objective holds the reference surface's deflection (max-control-power, min-effort)."""
        return self.objective not in FREE_OBJECTIVES

    @property
    def continuous(self) -> bool:
        """True when the schedule's points are coupled (rate rows or limits between points)."""
        return self.deflection_rate is not None or self.between_points

    @property
    def names(self) -> tuple[str, ...]:
        """The surface names, in order."""
        return tuple(s.name for s in self.surfaces)

    @property
    def q(self) -> np.ndarray:
        """Dynamic pressures, q = lambda k_alpha / (S c) [Pa]."""
        return np.asarray(self.lambdas * self.section.k_alpha / (self.section.area * self.section.chord))

    @property
    def velocity(self) -> np.ndarray:
        """Air speeds, sqrt(2 q / rho) [m/s]."""
        return np.asarray(np.sqrt(2.0 * self.q / self.air_density))


def is_surfaces_path(path: str | Path) -> bool:
    """True for a readable TOML file that :func:`is_surfaces_file` accepts."""
    return problem_kind(path) == "surfaces"


def load_surfaces_problem(path: str | Path) -> SurfacesProblem:
    """Read and validate a ``[[surface]]`` problem file; :class:`ProblemError` with every fault, one line each
    (``err.errors``)."""
    data, file, path = read_problem_file(path)
    return surfaces_problem_from_dict(data, file=file, path=path)


def _refuse(data: Mapping[str, Any], file: str, col: S.Collector) -> dict[str, Any]:
    """``data`` without the shorthand's keys (never mixed with ``[[surface]]``) and the keys not available yet,
    each of which is one line of a :class:`ProblemError` kept in ``col`` (not reported again as unknown)."""
    found: list[ProblemError] = []
    out = {k: v for k, v in data.items() if k not in NOT_YET[""]}
    for refused, shorthand in ((_SHORTHAND, True), (NOT_YET, False)):
        for table, keys in refused.items():
            raw = data if table == "" else data.get(table)
            for key in (k for k in keys if isinstance(raw, dict) and k in raw):
                what = f"[{key}]" if table == "" else f"'{key}'"
                found.append(table_error(file, table, key, f"'{key}' belongs to the te/le shorthand and cannot be "
                                         "mixed with [[surface]] tables: give it in the surface's own [[surface]] "
                                         "table" if shorthand else f"{what} is not available for [[surface]] "
                                         "problems; the te/le shorthand has it"))
                if table:
                    out[table] = {k: v for k, v in out[table].items() if k != key}
    if found:
        col.found.append(ProblemError.combine(found))
    return out


def _surface(sp: SurfaceSpec, specs: tuple[SurfaceSpec, ...], aero: dict[str, Any], file: str, k: int) -> Surface:
    label = f"surface[{k + 1}]"
    thin = aero["source"] == "thin-airfoil" or aero["hinge_source"] == "thin-airfoil"
    if thin and sp.chord_fraction >= 0.5:
        raise table_error(file, label, "chord_fraction", f"chord_fraction = {sp.chord_fraction!r}: thin-airfoil "
                          "derivatives need a chord fraction < 0.5 (give cl, cm, ch_* with [aero] source = \"table\" "
                          "and hinge_source = \"none\")")
    hinge = aero["hinge_source"] == "thin-airfoil"
    cross = {o.name: (cross_slope(sp, o) if hinge else math.nan) for o in specs if o is not sp}
    return build_surface(sp, cross, aero, file, k, thin=thin, missing="surface \"{name}\": missing '{key}' (required "
                         "with [aero] source = \"table\": the table source gives no surface derivatives)")


def _limits(specs: tuple[SurfaceSpec, ...], surfaces: tuple[Surface, ...], lim: dict[str, Any],
            file: str) -> tuple[OutputLimit, ...]:
    out = [OutputLimit(name, lim[key]) for key, name in (("alpha_deg", "alpha"), ("cl_max", "cl"))
           if lim[key] is not None]
    def no_hinge(s: Surface) -> str:
        missing = sorted(f"ch_{n}" for n, v in s.ch_cross.items() if not math.isfinite(v))
        return (f"surface \"{s.name}\": torque_limit_Nm needs its hinge-moment slopes, not known: "
                + (", ".join(missing) if missing else "ch_alpha, ch_self"))

    return tuple(out + surface_limits(specs, surfaces, file, no_hinge=no_hinge, torque=lim["torque"],
                                      le_incidence=lim["le_incidence_deg"]))


def _lambdas(sch: dict[str, Any], sec: dict[str, Any], file: str) -> np.ndarray:
    key = grid_key(sch, ("lambda", "velocity_m_s"), file)
    lo, hi = sch[key]
    grid = np.linspace(lo, hi, sch["points"])
    if key == "lambda":
        return grid
    return 0.5 * sec["air_density"] * grid**2 * sec["chord"] ** 2 * sec["span"] / sec["k_alpha"]


def _held(sch: dict[str, Any], specs: tuple[SurfaceSpec, ...], reference: str, file: str) -> float | None:
    free = sch["objective"] in FREE_OBJECTIVES
    return None if free else held_deflection(sch, specs, reference, file, holds=True)


#: the largest |ratio| of a [compare] gearing
COMPARE_RATIO_MAX = 1000.0


def _compare(raw: Any, names: tuple[str, ...], reference: str | None, file: str) -> tuple[Mapping[str, float], ...]:
    """``[compare] gearing``: each entry's ratios by surface name, reference 1 (module docstring)."""
    S.read_table(raw, {"gearing": Field(lambda v: v, ())}, file=file, table="compare")
    entries = raw.get("gearing", [])
    if not isinstance(entries, list) or not all(isinstance(v, dict) for v in entries):
        raise table_error(file, "compare", "gearing", f"gearing = {entries!r}: must be a list of inline tables "
                          "{surface = ratio, ...}")
    if len(entries) > MAX_GEARINGS:
        raise table_error(file, "compare", "gearing", f"{len(entries)} gearings, at most {MAX_GEARINGS} "
                          "(docs/contract.md, Limits)")
    out = []
    for k, entry in enumerate(entries):
        for key, v in entry.items():
            what = f"gearing entry {k + 1}: {key} = {v!r}"
            if key not in names:
                raise table_error(file, "compare", "gearing", f"{what}: not a surface (surfaces: {', '.join(names)})")
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            if not ok or abs(v) > COMPARE_RATIO_MAX:
                raise table_error(file, "compare", "gearing", f"{what}: must be a finite number with |ratio| <= "
                                  f"{COMPARE_RATIO_MAX:g} (actual deflection over the reference's)")
            if key == reference and v != 1:
                raise table_error(file, "compare", "gearing", f"{what}: the reference's own ratio can only be 1")
        if reference is not None and not any(key != reference for key in entry):
            raise table_error(file, "compare", "gearing", f"gearing entry {k + 1} = {entry!r}: names no surface other "
                              f"than the reference \"{reference}\" (the reference alone is a default baseline already)")
        out.append({n: float(entry.get(n, 1.0 if n == reference else 0.0)) for n in names})
    return tuple(out)


def surfaces_problem_from_dict(data: Mapping[str, Any], *, file: str = "<dict>",
                               path: Path | None = None) -> SurfacesProblem:
    """Validate an already-parsed ``[[surface]]`` problem (module docstring).

    Every fault is collected: each table (and each ``[[surface]]``) is checked on its own, a stage that
    needs values of a table that failed is skipped, and one :class:`ProblemError` holds them all."""
    col = S.Collector()
    data = _refuse(data, file, col)
    table = TableReader(col, data, file, top=TOP, tables=TABLES, required=("section", "schedule"))
    raw = table.raw
    top = table.top()
    sec = table("section", _SECTION)
    aero = table("aero", SURFACE_AERO)
    if aero is not None:
        aero = col.stage(surface_aero, aero, file)
    lim = table("limits", _LIMITS)
    sch = table("schedule", _SCHEDULE, extra_ok=("scenarios",))
    specs = col.stage(read_surfaces, raw.get("surface"), file=file)
    col.when(_work, sch, specs, raw, file)
    # the stages that combine tables, each run when the tables it needs are valid
    names, compare_raw = given_names(raw.get("surface")), raw.get("compare")
    reference = staged_reference(col, sch, raw, file, listed="the surfaces ({})")
    surfaces = None
    if specs is not None and aero is not None:
        made = [col.stage(_surface, sp, specs, aero, file, k) for k, sp in enumerate(specs)]
        surfaces = tuple(made) if None not in made else None
    section = col.when(_section, sec, aero)
    limits = col.when(_limits, specs, surfaces, lim, file)
    lambdas, held = col.when(_lambdas, sch, sec, file), col.when(_held, sch, specs, reference, file)
    compare = None
    if compare_raw is not None and names is not None:  # without a valid [schedule], no reference to check
        compare = col.stage(_compare, compare_raw, names, sch["reference"] if sch is not None else None, file)
    elif compare_raw is not None:  # the table's own keys, without the surfaces to check the entries against
        col.stage(S.read_table, compare_raw, {"gearing": Field(lambda v: v, ())}, file=file, table="compare")
    scenarios = col.when(_scenarios, sch, section, surfaces, file)
    col.raise_found()
    assert top is not None and sec is not None and lim is not None and sch is not None and section is not None
    assert surfaces is not None and limits is not None and compare is not None and scenarios is not None
    return SurfacesProblem(file=file, name=top["name"] or (path.stem if path else "surfaces"),
                           description=top["description"], section=section, surfaces=surfaces,
                           reference=sch["reference"], limits=limits, lambdas=lambdas, air_density=sec["air_density"],
                           objective=sch["objective"], held=held, target=sch["target"],
                           divergence_margin=lim["divergence_margin"], flutter_margin=lim["flutter_margin"],
                           flutter_lambda=lim["flutter_lambda"], deflection_rate=sch["deflection_rate_deg"],
                           between_points=sch["between_points"], q_margin=lim["q_margin"],
                           tie_break=sch["tie_break"], compare=compare, scenarios=scenarios, path=path, source=copy.deepcopy(dict(data)),
                           unstated_stiffness=absent_stiffness(raw["surface"]))


def _section(sec: dict[str, Any], aero: dict[str, Any]) -> SectionParameters:
    return SectionParameters(chord=sec["chord"], span=sec["span"], k_alpha=sec["k_alpha"], e_over_c=sec["e_over_c"],
                             k_h=sec["k_h"], cm_alpha=aero["cm_alpha"] if aero["cm_alpha"] is not None else 0.0,
                             cl_alpha=aero["cl_alpha"] if aero["cl_alpha"] is not None else 2.0 * math.pi)


def _work(sch: dict[str, Any], specs: tuple[SurfaceSpec, ...], raw: Mapping[str, Any], file: str) -> None:
    """The work estimate (:mod:`gearing_opt.files.work`) within its bound."""
    scen = sch.get("scenarios")
    n_scen = 1 + len(scen) if sch["objective"] == "robust-max-lift" and isinstance(scen, list) else 1
    cmp_ = raw.get("compare")
    entries = cmp_.get("gearing") if isinstance(cmp_, dict) else None
    gearings = len(entries) if isinstance(entries, list) else 0
    values = {"points": sch["points"], "scenarios": n_scen, "surfaces": len(specs), "gearings": gearings}
    work = estimate(sch["points"], scenarios=n_scen, surfaces=len(specs), gearings=gearings,
                    continuous=sch["deflection_rate_deg"] is not None or sch["between_points"])
    check_work(work, file=file, values=values, tables={})


def _scenarios(sch: dict[str, Any], section: SectionParameters, surfaces: tuple[Surface, ...],
               file: str) -> tuple[SurfaceScenario, ...]:
    """robust-max-lift's scenarios (nominal first); () for the other objectives, which may not have any."""
    robust = sch["objective"] == "robust-max-lift"
    if "scenarios" not in sch:
        if robust:
            raise table_error(file, "schedule", "scenarios", "objective = \"robust-max-lift\" needs scenarios: add "
                              "[[schedule.scenarios]] tables (name = ..., and the overrides of that scenario)")
        return ()
    if not robust:
        raise table_error(file, "schedule", "scenarios", "scenarios are for objective = \"robust-max-lift\", not "
                          f"\"{sch['objective']}\": remove them or change the objective")
    return read_scenarios(sch["scenarios"], file=file, section=section, surfaces=surfaces, points=sch["points"])
