"""Wing problem files (a TOML file with a ``[wing]`` table) -> :class:`WingProblem` (issue 12).

Tables (SI; degrees only in keys ending ``_deg``; see docs/wing.md for every key):

- ``[wing]``: ``semi_span`` [m], ``chord`` or ``root_chord`` + ``tip_chord`` [m], ``elastic_axis``
  (fraction of the chord from the leading edge), ``gj`` and ``ei`` [N m^2] (numbers or "inf") or
  ``stiffness_csv`` (a CSV with columns ``y_over_semi_span, gj, ei``, relative to the problem file,
  linearly interpolated to the strip centres), ``stations`` (40), ``sweep_deg`` (0),
  ``root_torsion_spring_Nm_per_rad`` ("inf"), ``aerodynamics`` ("strip" | "vlm"), ``chordwise_panels`` (8,
  vlm only; the lattice's mirror half-wing is symmetric for max-lift, antisymmetric otherwise),
  ``lift_slope`` ("2d" | "helmbold", strip only: Helmbold's finite-aspect-ratio factor on the lift slopes),
  ``air_density`` [kg/m^3] (1.225); for flutter (``wing/flutter.py``) ``mass_kg_per_m``, ``cg_axis`` (fraction of the
  chord from the leading edge) and ``pitch_inertia_kg_m`` (about the elastic axis, per unit span), all three or none,
  numbers or optional columns of the same names in ``stiffness_csv``, and ``flutter_modes`` (6).
- ``[aero]``: ``source`` = "thin-airfoil" (C_l_alpha = 2 pi and each surface's derivatives by Glauert's
  theory, ``gearing_opt.aero.thin_airfoil``) | "table" (``cl_alpha`` required, each surface's ``cl`` and
  ``cm`` required); ``cl_alpha`` overrides; ``hinge_source`` = "thin-airfoil" | "none".
- ``[[surface]]``: :mod:`gearing_opt.files.surface` plus ``span`` = [eta0, eta1].
- ``[limits]``: ``root_bending_Nm``, ``root_torsion_Nm``, ``tip_twist_deg``, ``incidence_deg`` (every strip),
  ``le_incidence_deg`` (alpha_n - delta on every strip a leading-edge surface covers),
  ``divergence_margin`` (0.2), ``flutter_margin`` (0.15; with inertia keys); per surface its deflection, command and torque limits.
- ``[schedule]``: ``dynamic_pressure_Pa`` = [lo, hi] or ``velocity_m_s`` = [lo, hi], ``points``,
  ``objective`` = "max-roll" | "max-lift" | "min-effort" | "min-load", ``reference`` (default the first
  surface), ``held_deg`` (min-effort / min-load: the reference's held deflection; default its deflection
  limit), ``roll_target_Nm`` (default: the rigid wing's roll of the reference at ``held_deg``),
  ``spanwise_q_Pa`` (pressures of the spanwise figures; default the middle and the last point),
  ``deflection_rate_deg_per_kPa`` (|delta_s(q_j) - delta_s(q_i)| <= D (q_j - q_i) on every surface's actual
  deflection, deg per kPa), ``between_points`` (true: the limits hold for the commands interpolated linearly
  in q between grid points); ``[limits] q_margin`` (0: the limits also hold at q (1 +/- q_margin) with each
  point's commands). docs/wing.md, "Continuity".
- ``[compare]``: ``gearing`` = a list of inline tables ``{surface = ratio, ...}`` (fixed-gearing baselines).
"""

from __future__ import annotations

import copy
import csv
import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from . import schema as S
from .kind import is_wing_file
from .safe_read import InputFileError, header_words, os_reason, read_text
from .reader import TableReader, read_problem_file
from ..options import WING_OBJECTIVES as OBJECTIVES
from ..options import TieBreak
from .schema import Field, ProblemError, table_error
from .keys import LIMITS, SCHEDULE, SURFACE_AERO, TOP, grid_key, objective, pick, surface_aero
from .spec import SCHEDULE_RANGES, SECTION_RANGES
from .surface import (SPAN_FIELD, SURFACE_FIELDS, SurfaceSpec, build_surface, cross_slope, given_names,
                      held_deflection, read_surfaces, staged_reference, surface_limits)
from ..system.limits import OutputLimit
from .unstated import absent_stiffness
from .work import MAX_STATIONS, MAXIMA, check_work, estimate
from ..wing.geometry import (AERODYNAMICS, LIFT_SLOPES, WingGeometry, WingInertia, WingModel, WingSurface,
                             le_incidence_strips)

__all__ = ["WingProblem", "load_wing_problem", "wing_problem_from_dict", "is_wing_file", "OBJECTIVES",
           "AERODYNAMICS", "TABLES", "SCHEMA"]


#: the tables of a file of this kind
TABLES: tuple[str, ...] = ("wing", "aero", "surface", "limits", "schedule", "compare")
_WING = {
    "semi_span": Field(SECTION_RANGES["span"]),  # [0.01, 1000] m, as a section's span and chord
    "chord": Field(SECTION_RANGES["chord"], None),
    "root_chord": Field(SECTION_RANGES["chord"], None),
    "tip_chord": Field(SECTION_RANGES["chord"], None),
    "elastic_axis": Field(S.real(0.0, 1.0, lo_open=True, hi_open=True)),
    "gj": Field(S.positive_or_inf(), None),
    "ei": Field(S.positive_or_inf(), None),
    "stiffness_csv": Field(S.text(None, "a path to a CSV file"), None),
    "stations": Field(S.integer(1, MAX_STATIONS), 40),
    "sweep_deg": Field(S.real(-60.0, 60.0, lo_open=True, hi_open=True), 0.0),
    "root_torsion_spring_Nm_per_rad": Field(S.positive_or_inf(), math.inf),
    "aerodynamics": Field(S.choice(*AERODYNAMICS), "strip"),
    "chordwise_panels": Field(S.integer(1, MAXIMA["chordwise_panels"]), 8),
    "lift_slope": Field(S.choice(*LIFT_SLOPES), "2d"),
    "air_density": Field(S.positive(), 1.225),
    "mass_kg_per_m": Field(S.positive(), None),
    "cg_axis": Field(S.real(0.0, 1.0, lo_open=True, hi_open=True), None),
    "pitch_inertia_kg_m": Field(S.positive(), None),
    "flutter_modes": Field(S.integer(1, 200), 6),
}
#: the inertia keys of [wing] (and optional stiffness_csv columns), WingInertia's fields in order
INERTIA_KEYS: tuple[str, ...] = ("mass_kg_per_m", "cg_axis", "pitch_inertia_kg_m")
_AERO = pick(SURFACE_AERO, "source", "cl_alpha", "hinge_source")  # as [[surface]] section files, without cm_alpha
_LIMITS = {"root_bending_Nm": Field(S.positive(), None), "root_torsion_Nm": Field(S.positive(), None),
           "tip_twist_deg": LIMITS["alpha_deg"], "incidence_deg": LIMITS["alpha_deg"],  # [0.01, 90] deg, as alpha_deg
           "le_incidence_deg": LIMITS["le_incidence_deg"],
           "divergence_margin": Field(S.real(0.0, 1.0, hi_open=True), 0.2),
           **pick(LIMITS, "flutter_margin", "q_margin")}
#: the same keys under the names the section files use: table -> {that name: the wing's key} (the section's
#: ``alpha_deg`` is the wing's strip incidence alpha_n; docs/contract.md, "Keys")
ALIASES: dict[str, Mapping[str, str]] = {"limits": {"alpha_deg": "incidence_deg"}}

_SCHEDULE = {
    "dynamic_pressure_Pa": Field(S.pair(0.0, 1e9, lo_open=False), None),
    "velocity_m_s": Field(S.pair(0.0, 1000.0, lo_open=False), None),
    **pick(SCHEDULE, "points"), "objective": objective(OBJECTIVES, "max-roll"),
    "reference": Field(S.text(None, "a surface name"), None), **pick(SCHEDULE, "held_deg"),
    "roll_target_Nm": Field(S.positive(), None),
    "spanwise_q_Pa": Field(lambda v: _reals(v, 0.0, 1e9), None),
    # the te/le range (deg per unit of the schedule variable), here per kPa; read in rad per kPa
    "deflection_rate_deg_per_kPa": Field(dataclasses.replace(SCHEDULE_RANGES["deflection_rate"], unit="deg per kPa"),
                                         None),
    **pick(SCHEDULE, "between_points", "tie_break"),
}

#: the schema of each table: key -> Field ("surface": one [[surface]] entry)
SCHEMA: Mapping[str, Mapping[str, Field]] = {"": TOP, "wing": _WING, "aero": _AERO,
                                             "surface": dict(SURFACE_FIELDS) | dict(SPAN_FIELD), "limits": _LIMITS,
                                             "schedule": _SCHEDULE}


def _reals(value: Any, lo: float, hi: float) -> tuple[float, ...]:
    if not isinstance(value, list) or not value or len(value) > MAXIMA["spanwise_q_Pa"]:
        raise ValueError(f"must be a non-empty list of at most {MAXIMA['spanwise_q_Pa']} numbers in [{lo:g}, {hi:g}]")
    return tuple(S.real(lo, hi)(v) for v in value)


def _gearings(value: Any) -> tuple[dict[str, float], ...]:
    if not isinstance(value, list) or not value or not all(isinstance(v, dict) and v for v in value):
        raise ValueError("must be a non-empty list of inline tables {surface = ratio, ...}")
    if len(value) > MAXIMA["gearings"]:
        raise ValueError(f"{len(value)} gearings, at most {MAXIMA['gearings']} (docs/contract.md, Limits)")
    return tuple({str(k): S.real(-1e3, 1e3)(x) for k, x in v.items()} for v in value)


@dataclass(frozen=True)
class WingProblem:
    """A validated wing problem (SI units, radians).

    Attributes
    ----------
    file, name, description : str
    model : WingModel
    reference : str                  the surface gearings are relative to
    limits : tuple[OutputLimit, ...]
    q : ndarray (points,)            dynamic pressures [Pa]
    air_density : float              [kg/m^3]
    objective : str                  one of :data:`OBJECTIVES`
    held : float or None             reference's held deflection [rad] (min-effort, min-load)
    roll_target : float or None      [N m]; None = the rigid roll of the reference at ``held``
    divergence_margin : float        [-]
    spanwise_q : tuple[float, ...]   [Pa]
    compare : tuple[mapping, ...]    fixed gearings (surface -> ratio)
    deflection_rate : float or None  ``[schedule] deflection_rate_deg_per_kPa``: |delta_s(q_j) - delta_s(q_i)| <=
                                     rate (q_j - q_i) on every surface's actual deflection (the reference's
                                     rows void when it is held) [rad per Pa]
    between_points : bool            limits also hold between grid points (commands linear in q)
    q_margin : float                 limits also hold at q (1 +/- q_margin) with each point's commands [-]
    path : Path or None              the file it was read from
    source : mapping                 the tables as given (what ``go.replace_problem`` changes and re-validates)
    unstated_stiffness : tuple[str, ...]  surfaces whose ``stiffness_Nm_per_rad`` the file does not give (rigid;
                                     ``check`` warns)
    inertia : WingInertia or None    the inertia keys (flutter); None: no flutter, the schedule is bounded by
                                     divergence only
    flutter_margin : float           points with q (1 + q_margin) > (1 - flutter_margin) q_F are excluded [-]
    """

    file: str
    name: str
    description: str
    model: WingModel
    reference: str
    limits: tuple[OutputLimit, ...]
    q: np.ndarray
    air_density: float
    objective: str
    held: float | None
    roll_target: float | None
    divergence_margin: float
    spanwise_q: tuple[float, ...]
    compare: tuple[Mapping[str, float], ...]
    deflection_rate: float | None = None
    between_points: bool = True
    q_margin: float = 0.0
    tie_break: TieBreak = "smallest"
    path: Path | None = None
    source: Mapping[str, Any] = dataclasses.field(default_factory=dict, repr=False, compare=False)
    unstated_stiffness: tuple[str, ...] = ()
    inertia: WingInertia | None = None
    flutter_margin: float = 0.15

    @property
    def continuous(self) -> bool:
        """True when the schedule's points are coupled (rate rows or limits between points)."""
        return self.deflection_rate is not None or self.between_points

    @property
    def velocity(self) -> np.ndarray:
        """Air speed at each point, sqrt(2 q / rho) [m/s]."""
        return np.asarray(np.sqrt(2.0 * self.q / self.air_density))


def load_wing_problem(path: str | Path) -> WingProblem:
    """Read and validate a wing problem file.

    Raises
    ------
    ProblemError
        every fault of the file, one line each (``err.errors``), naming the file, the table, the key, the value
        and what is allowed.
    """
    data, file, path = read_problem_file(path)
    return wing_problem_from_dict(data, file=file, path=path)


def _stiffness(w: dict[str, Any], stations: int, file: str, base: Path | None) -> tuple[Any, Any, dict[str, Any]]:
    """(gj, ei, the inertia columns given by stiffness_csv or the [wing] inertia keys (key -> per-element values))."""
    given = [k for k in ("gj", "ei") if w[k] is not None]
    if w["stiffness_csv"] is not None:
        if given:
            raise table_error(file, "wing", given[0], f"{given[0]} and stiffness_csv: give one or the other")
        gj, ei, cols = _read_stiffness_csv(w["stiffness_csv"], stations, file, base)
        both = [k for k in INERTIA_KEYS if k in cols and w[k] is not None]
        if both:
            raise table_error(file, "wing", both[0], f"{both[0]} is also a column of stiffness_csv: give one or the "
                              "other")
        return gj, ei, cols | {k: (w[k],) * stations for k in INERTIA_KEYS if w[k] is not None}
    for k in ("gj", "ei"):
        if w[k] is None:
            raise table_error(file, "wing", k, f"missing required key '{k}' (or give stiffness_csv)")
    return w["gj"], w["ei"], {k: (w[k],) * stations for k in INERTIA_KEYS if w[k] is not None}


def _inertia(w: dict[str, Any], cols: dict[str, Any], geometry: WingGeometry, file: str) -> WingInertia | None:
    """The wing's inertia (flutter) from the columns :func:`_stiffness` found; None when none is given."""
    if not cols:
        return None
    missing = [k for k in INERTIA_KEYS if k not in cols]
    if missing:
        raise table_error(file, "wing", missing[0], f"missing '{missing[0]}': wing flutter needs "
                          f"{', '.join(INERTIA_KEYS)} (all three, as keys or stiffness_csv columns), or none of them "
                          "(no flutter)")
    key = next(k for k in INERTIA_KEYS if w[k] is not None) if any(w[k] is not None for k in INERTIA_KEYS) \
        else "stiffness_csv"
    if geometry.sweep != 0.0 or w["aerodynamics"] != "strip":
        raise table_error(file, "wing", key, f"{key}: wing flutter is built for unswept wings with aerodynamics = "
                          f"\"strip\" (got sweep_deg = {w['sweep_deg']:g}, aerodynamics = \"{w['aerodynamics']}\"); "
                          "remove the inertia keys for a schedule bounded by divergence only")
    m, cg, i_a = (np.asarray(cols[k], dtype=float) for k in INERTIA_KEYS)
    stations = m.shape[0]
    mid = geometry.length * (np.arange(stations) + 0.5) / stations
    x_theta = (cg - geometry.elastic_axis) * geometry.chord(mid)
    bad = np.flatnonzero(i_a <= m * x_theta**2)
    if bad.size:
        k = int(bad[0])
        raise table_error(file, "wing", key, f"pitch_inertia_kg_m = {i_a[k]:.6g} must exceed mass_kg_per_m x (cg_axis "
                          f"- elastic_axis)^2 chord^2 = {m[k] * x_theta[k] ** 2:.6g} kg m on element {k + 1} (the mass "
                          "matrix is not positive definite: no real wing has these values)")
    return WingInertia(mass=tuple(m.tolist()), cg_axis=tuple(cg.tolist()), pitch_inertia=tuple(i_a.tolist()),
                       modes=w["flutter_modes"])


def _read_stiffness_csv(name: str, stations: int, file: str, base: Path | None) -> tuple[Any, Any, dict[str, Any]]:
    bad = f"stiffness_csv = {S.fmt_value(name)}"
    try:
        path = Path(name) if Path(name).is_absolute() or base is None else base.parent / name
        text = read_text(path)
        lines = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
        rows = list(csv.reader(lines))
    except (InputFileError, csv.Error, ValueError) as exc:  # ValueError: a NUL byte in the name
        why = exc if isinstance(exc, InputFileError) else ("not a CSV file" if isinstance(exc, csv.Error)
                                                           else os_reason(exc))
        raise table_error(file, "wing", "stiffness_csv", f"{bad}: {why}") from None
    header = [h.strip() for h in rows[0]] if rows else []
    need = ["y_over_semi_span", "gj", "ei"]
    if any(h not in header for h in need):
        raise table_error(file, "wing", "stiffness_csv", f"{bad}: needs columns {', '.join(need)}; the file "
                          f"{header_words(header) if header else 'is empty'}")
    try:
        table = np.array([[float(r[header.index(h)]) for h in need] for r in rows[1:]])
    except (ValueError, IndexError):
        raise table_error(file, "wing", "stiffness_csv", f"{bad}: every row needs three numbers") from None
    eta, gj, ei = table.T if table.size else (np.zeros(0),) * 3
    if eta.size < 2 or eta[0] != 0.0 or eta[-1] != 1.0 or np.any(np.diff(eta) <= 0):
        raise table_error(file, "wing", "stiffness_csv", f"{bad}: y_over_semi_span must rise from 0 to 1 (at least 2 "
                          "rows)")
    if not (np.all(np.isfinite(table)) and np.all(gj > 0) and np.all(ei > 0)):
        raise table_error(file, "wing", "stiffness_csv", f"{bad}: gj and ei must be finite and > 0 N m^2")
    mid = (np.arange(stations) + 0.5) / stations
    extra = [h for h in INERTIA_KEYS if h in header]
    try:
        more = {h: np.array([float(r[header.index(h)]) for r in rows[1:]]) for h in extra}
    except (ValueError, IndexError):
        raise table_error(file, "wing", "stiffness_csv", f"{bad}: every row needs a number in "
                          f"{', '.join(extra)}") from None
    for h, v in more.items():
        if not (np.all(np.isfinite(v)) and np.all(v > 0.0) and (h != "cg_axis" or np.all(v < 1.0))):
            raise table_error(file, "wing", "stiffness_csv", f"{bad}: {h} must be finite and " +
                       ("in (0, 1) (fraction of the chord)" if h == "cg_axis" else "> 0"))
    return (tuple(np.interp(mid, eta, gj)), tuple(np.interp(mid, eta, ei)),
            {h: tuple(np.interp(mid, eta, v)) for h, v in more.items()})


def _geometry(w: dict[str, Any], file: str) -> WingGeometry:
    if w["lift_slope"] != "2d" and w["aerodynamics"] != "strip":
        raise table_error(file, "wing", "lift_slope", f"lift_slope = \"{w['lift_slope']}\" corrects strip theory; with "
                          f"aerodynamics = \"{w['aerodynamics']}\" use \"2d\" (the lattice computes its own 3-D lift)")
    if w["chord"] is not None:
        for k in ("root_chord", "tip_chord"):
            if w[k] is not None:
                raise table_error(file, "wing", k, f"chord and {k}: give chord, or root_chord and tip_chord")
        root = tip = w["chord"]
    else:
        if w["root_chord"] is None or w["tip_chord"] is None:
            raise table_error(file, "wing", "chord", "missing required key 'chord' (or root_chord and tip_chord)")
        root, tip = w["root_chord"], w["tip_chord"]
    return WingGeometry(semi_span=w["semi_span"], root_chord=root, tip_chord=tip, elastic_axis=w["elastic_axis"],
                        sweep=math.radians(w["sweep_deg"]))


def _surfaces(specs: tuple[SurfaceSpec, ...], aero: dict[str, Any], file: str) -> tuple[WingSurface, ...]:
    """Every surface's :class:`WingSurface`; one :class:`ProblemError` with a line for each that fails."""
    col = S.Collector()
    made = [col.stage(_surface, sp, specs, aero, file, k) for k, sp in enumerate(specs)]
    col.raise_found()
    return tuple(made)


def _surface(sp: SurfaceSpec, specs: tuple[SurfaceSpec, ...], aero: dict[str, Any], file: str, k: int
             ) -> WingSurface:
    label = f"surface[{k + 1}]"
    if aero["source"] == "thin-airfoil" and sp.chord_fraction >= 0.5:
        raise table_error(file, label, "chord_fraction", f"chord_fraction = {sp.chord_fraction!r}: thin-airfoil "
                          "derivatives need < 0.5")
    thin = (aero["source"] == "thin-airfoil" or aero["hinge_source"] == "thin-airfoil") and sp.chord_fraction < 0.5
    use_hinge, span = aero["hinge_source"] == "thin-airfoil", sp.span
    assert span is not None
    cross = {o.name: cross_slope(sp, o) if use_hinge and max(sp.chord_fraction, o.chord_fraction) < 0.5 else math.nan
             for o in specs if o is not sp and o.edge != sp.edge and o.span is not None  # overlapping in span
             and min(span[1], o.span[1]) > max(span[0], o.span[0])}
    return build_surface(sp, cross, aero, file, k, thin=thin, hint=False, missing="missing '{key}' (required with "
                         "[aero] source = \"table\")", make=lambda s: WingSurface(surface=s, span=span))


def _limits(specs: tuple[SurfaceSpec, ...], model: WingModel, lim: dict[str, Any], file: str
            ) -> tuple[OutputLimit, ...]:
    out = [OutputLimit(name, lim[key]) for key, name in (("root_bending_Nm", "root_bending"),
                                                          ("root_torsion_Nm", "root_torsion"),
                                                          ("tip_twist_deg", "tip_twist")) if lim[key] is not None]
    if lim["incidence_deg"] is not None:
        out += [OutputLimit(f"incidence_{k + 1}", lim["incidence_deg"]) for k in range(model.stations)]
    if lim["le_incidence_deg"] is not None:
        out += [OutputLimit(name, lim["le_incidence_deg"]) for _, _, name in le_incidence_strips(model)]
    return tuple(out + surface_limits(specs, [ws.surface for ws in model.surfaces], file, no_hinge=lambda s: (
        "torque_limit_Nm needs hinge-moment slopes ([aero] hinge_source or ch_* overrides)")))


def _pressures(sch: dict[str, Any], w: dict[str, Any], file: str) -> np.ndarray:
    key = grid_key(sch, ("dynamic_pressure_Pa", "velocity_m_s"), file)
    lo, hi = sch[key]
    grid = np.linspace(lo, hi, sch["points"])
    return grid if key == "dynamic_pressure_Pa" else 0.5 * w["air_density"] * grid**2


def wing_problem_from_dict(data: Mapping[str, Any], *, file: str = "<dict>", path: Path | None = None) -> WingProblem:
    """Validate an already-parsed wing problem (module docstring).

    Every fault is collected: each table (and each ``[[surface]]``) is checked on its own, a stage that
    needs values of a table that failed is skipped, and one :class:`ProblemError` holds them all."""
    col = S.Collector()
    table = TableReader(col, data, file, top=TOP, tables=TABLES, required=("wing", "surface", "schedule"),
                        aliases=ALIASES, missing={"surface": "missing [[surface]] (a wing needs at least one surface)"})
    raw = table.raw
    top = table.top()
    w = table("wing", _WING)
    aero = table("aero", _AERO)
    if aero is not None:
        aero = col.stage(surface_aero, aero, file)
    lim = table("limits", _LIMITS)
    sch = table("schedule", _SCHEDULE)
    cmp_ = table("compare", {"gearing": Field(_gearings, ())})
    specs = col.stage(read_surfaces, raw["surface"], file=file, with_span=True) if "surface" in raw else None
    fits = col.stage(_work, w, sch, specs, cmp_, file) if None not in (w, sch, specs) else True
    made = col.stage(_model, col, w, aero, sch, specs, file, path) if fits else None  # nothing built past the bound
    model, inertia = made if made is not None else (None, None)
    names = given_names(raw.get("surface"))
    reference = staged_reference(col, sch, raw, file)
    if cmp_ is not None and names is not None:
        col.stage(_compare_names, cmp_["gearing"], names, file)
    limits = col.when(_limits, specs, model, lim, file)
    holds = sch is not None and sch["objective"] in ("min-effort", "min-load")
    if sch is not None and sch["objective"] == "min-load" and sch["tie_break"] != "smallest":
        col.found.append(table_error(file, "schedule", "tie_break", "tie_break = \"smoothest\" needs a linear "
                                     "objective (min-load minimises |root bending| on its own path)"))
    held = col.when(held_deflection, sch, specs, reference, file, holds=holds)
    q = col.when(_pressures, sch, w, file)
    col.raise_found()
    assert top is not None and w is not None and lim is not None and sch is not None and cmp_ is not None
    assert model is not None and reference is not None and limits is not None and q is not None
    spanwise = sch["spanwise_q_Pa"] if sch["spanwise_q_Pa"] is not None else (float(q[len(q) // 2]), float(q[-1]))
    return WingProblem(file=file, name=top["name"] or (path.stem if path else "wing"),
                       description=top["description"], model=model, reference=reference, limits=limits, q=q,
                       air_density=w["air_density"], objective=sch["objective"], held=held,
                       roll_target=sch["roll_target_Nm"], divergence_margin=lim["divergence_margin"],
                       spanwise_q=tuple(spanwise), compare=tuple(MappingProxyType(g) for g in cmp_["gearing"]),
                       deflection_rate=None if sch["deflection_rate_deg_per_kPa"] is None
                       else sch["deflection_rate_deg_per_kPa"] / 1000.0,
                       between_points=sch["between_points"], q_margin=lim["q_margin"], tie_break=sch["tie_break"],
                       path=path,
                       source=copy.deepcopy(dict(data)),
                       unstated_stiffness=absent_stiffness(raw.get("surface", ())), inertia=inertia,
                       flutter_margin=lim["flutter_margin"])


def _work(w: dict[str, Any], sch: dict[str, Any], specs: tuple[SurfaceSpec, ...],
          cmp_: dict[str, Any] | None, file: str) -> bool:
    """The work estimate (:mod:`gearing_opt.files.work`) within its bound, before the model is built."""
    panels = w["chordwise_panels"] if w["aerodynamics"] == "vlm" else 0
    gearings = len(cmp_["gearing"]) if cmp_ is not None else 0
    values = {"points": sch["points"], "surfaces": len(specs), "stations": w["stations"], "chordwise_panels": panels,
              "gearings": gearings}
    work = estimate(sch["points"], surfaces=len(specs), stations=w["stations"], panels=panels, gearings=gearings,
                    continuous=sch["deflection_rate_deg_per_kPa"] is not None or sch["between_points"])
    check_work(work, file=file, values=values, tables={"stations": "wing", "chordwise_panels": "wing"})
    return True


def _model(col: S.Collector, w: dict[str, Any] | None, aero: dict[str, Any] | None, sch: dict[str, Any] | None,
           specs: tuple[SurfaceSpec, ...] | None, file: str, path: Path | None
           ) -> tuple[WingModel, WingInertia | None] | None:
    """The wing model and its inertia, each part when its tables are valid (faults kept in ``col``); None when any
    failed."""
    stiffness = col.stage(_stiffness, w, w["stations"], file, path) if w is not None else None
    geometry, surfaces = col.when(_geometry, w, file), col.when(_surfaces, specs, aero, file)
    if any(x is None for x in (w, aero, sch, stiffness, geometry, surfaces)):
        return None
    assert w is not None and aero is not None and sch is not None and stiffness is not None
    assert geometry is not None and surfaces is not None
    gj, ei, cols = stiffness
    inertia = col.stage(_inertia, w, cols, geometry, file)
    if cols and inertia is None:
        return None
    try:
        return WingModel(geometry=geometry, stations=w["stations"], ei=ei, gj=gj,
                         cl_alpha=aero["cl_alpha"] if aero["cl_alpha"] is not None else 2.0 * math.pi,
                         surfaces=surfaces, root_torsion_spring=w["root_torsion_spring_Nm_per_rad"],
                         aerodynamics=w["aerodynamics"], chordwise_panels=w["chordwise_panels"],
                         lift_slope=w["lift_slope"],
                         symmetry="symmetric" if sch["objective"] == "max-lift" else "antisymmetric"), inertia
    except ValueError as exc:
        raise ProblemError(f"{file}: [[surface]] {exc}", file=file, table="surface") from None


def _compare_names(gearings: tuple[dict[str, float], ...], names: tuple[str, ...], file: str) -> None:
    for k, g in enumerate(gearings):
        unknown = sorted(set(g) - set(names))
        if unknown:
            raise table_error(file, "compare", "gearing", f"gearing entry {k + 1} names unknown surfaces "
                              f"{', '.join(unknown)} (surfaces: {', '.join(names)})")
