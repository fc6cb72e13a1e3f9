"""The problem's frozen dataclasses and the physical range of every quantity in them.

A :class:`Problem` is what a problem file (``contract.md``) becomes; :mod:`gearing_opt.files.section` reads
and validates the file and re-exports these names. Each dataclass checks its own fields in
``__post_init__`` with the same :class:`~gearing_opt.files.schema.Range` objects the file schema uses (one
definition of each range, in the ``*_RANGES`` tables below), so a problem changed in code
(``dataclasses.replace``) is held to the file's rules. A change that needs dependent values
re-derived (the derivatives of another surface geometry) goes through
:func:`gearing_opt.files.section.replace_problem`; a :class:`Problem` whose section no longer matches the
geometry its derivatives were resolved for is refused.

SI units and radians inside (angle fields without a ``_deg`` suffix); conventions of
``docs/physics.md``. This module imports nothing above the aero layer (no model, no optimiser).
"""

from __future__ import annotations

import math
import numbers
import re
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Callable, Literal, Mapping

import numpy as np

from ..aero.derivatives import DERIVATIVE_FIELDS, Derivatives
from ..aero.thin_airfoil import MAX_CHORD_FRACTION, MIN_CHORD_FRACTION
from ..options import (DEFLECTION_MODELS, LIFT_MODELS, NAMED_GEARINGS, SOLVERS, TIE_BREAKS, TRAILING_EDGES, DeflectionModel,
                       LiftModelKind, SectionHingeSource, TieBreak, TrailingEdge)
from ..options import SECTION_AERO_SOURCES as AERO_SOURCES
from ..options import SECTION_HINGE_SOURCES as HINGE_SOURCES
from ..options import SECTION_OBJECTIVES as OBJECTIVES
from ..options import SECTION_SCENARIO_SOURCES as SCENARIO_NAMES
from .scenario_spec import ScenarioSpec
from .schema import DegRange, Range

__all__ = [
    "Section", "AeroSpec", "Actuators", "Limits", "Schedule", "Inertia", "Compare", "Problem",
    "SECTION_RANGES", "AERO_RANGES", "ACTUATOR_RANGES", "LIMIT_RANGES", "SCHEDULE_RANGES", "INERTIA_RANGES",
    "AERO_SOURCES", "PAPER_GEOMETRY_SOURCES", "PAPER_CHORD_FRACTIONS", "HINGE_SOURCES", "LIFT_MODELS",
    "OBJECTIVES", "SOLVERS", "NAMED_GEARINGS", "LAMBDA_MAX", "NAME_RE", "NAME_TEXT", "SCENARIO_NAMES",
    "SERVO_STIFFNESS", "TORQUE_LIMIT", "ANGLE_LIMIT",
]

#: sources (and robust scenario sets) whose derivatives belong to the paper's surfaces only
PAPER_GEOMETRY_SOURCES = ("paper-numerical", "paper-experimental", "box")
#: (le, te) chord fractions of the paper's model (Table 1): f_LE = 0.15, f_TE = 0.20
PAPER_CHORD_FRACTIONS = (0.15, 0.20)
#: a problem's name (its results folder): no leading '.' ('.', '..' and the batch's .tmp-/.old- folders), at most
#: 255 characters (gearing_opt.files.work.MAX_NAME_LENGTH: the longest file name of common file systems)
NAME_RE = r"[A-Za-z0-9][A-Za-z0-9._-]{0,254}"
NAME_TEXT = "at most 255 letters, digits, '.', '_' or '-', starting with a letter or digit"
#: the largest lambda a schedule may reach: far beyond any reversal or divergence pressure of a real
#: section, and where the static system is still well conditioned
LAMBDA_MAX = 1000.0

ScheduleVariable = Literal["lambda", "velocity_m_s"]

# ---- physical ranges (one definition each; docs/contract.md, "Validation", lists them) ----------

#: a surface chord fraction below 1 % is no control surface (and 1e-300 reached a division)
_FRACTION = Range(MIN_CHORD_FRACTION, MAX_CHORD_FRACTION, hi_open=True)
SECTION_RANGES: dict[str, Range] = {
    "chord": Range(0.01, 100.0, unit="m"),
    "span": Range(0.01, 1000.0, unit="m"),
    "k_alpha": Range(1e-3, 1e8, unit="N m/rad"),
    "k_h": Range(1e-3, 1e10, unit="N/m"),
    "e_over_c": Range(-0.75, 0.75),
    "air_density": Range(0.01, 5.0, unit="kg/m^3"),
    "le_chord_fraction": _FRACTION,
    "te_chord_fraction": _FRACTION,
}
AERO_RANGES: dict[str, Range] = {
    "reynolds": Range(1e3, 1e9),
    "cl_saturation": Range(0.05, 5.0),
    **{name: Range(-100.0, 100.0, unit="1/rad") for name in DERIVATIVE_FIELDS},
}
#: servo stiffness at the surface; "inf" = rigid
SERVO_STIFFNESS = Range(1e-3, 1e9, unit="N m/rad", inf_ok=True)
#: servo torque: below 1e-6 N m no servo holds anything and the LP loses its scale
TORQUE_LIMIT = Range(1e-6, 1e4, unit="N m")
#: deflection, command and incidence limits: at least 0.01 deg (a smaller limit is no motion at all and
#: leaves the LP without a usable scale), at most 90 deg
ANGLE_LIMIT = DegRange(0.01, 90.0)
ACTUATOR_RANGES: dict[str, Range] = {
    "te_stiffness": SERVO_STIFFNESS, "le_stiffness": SERVO_STIFFNESS,
    "te_torque_limit": TORQUE_LIMIT, "le_torque_limit": TORQUE_LIMIT,
}
LIMIT_RANGES: dict[str, Range] = {
    "te_deflection": ANGLE_LIMIT, "le_deflection": ANGLE_LIMIT, "te_command": ANGLE_LIMIT, "le_command": ANGLE_LIMIT,
    "alpha": ANGLE_LIMIT, "le_incidence": ANGLE_LIMIT,
    "cl_max": Range(0.01, 10.0),
    "divergence_margin": Range(0.0, 1.0, hi_open=True),
    "q_margin": Range(0.0, 0.5),
    "flutter_lambda": Range(0.0, LAMBDA_MAX, lo_open=True),
    "flutter_margin": Range(0.0, 1.0, hi_open=True),
}
SCHEDULE_RANGES: dict[str, Range] = {
    "lambda": Range(0.0, LAMBDA_MAX, lo_open=True),
    "velocity_m_s": Range(0.0, 1000.0, lo_open=True, unit="m/s"),
    "te_deflection": ANGLE_LIMIT,
    "target": Range(0.0, 100.0, lo_open=True),
    # rates at least 1e-6 (a smaller one is a frozen schedule, and 5e-324 divided by zero in the LP rows)
    "rate_limit": Range(1e-6, 1e6),
    "box_sigma": Range(0.0, 10.0, lo_open=True),
    "deflection_rate": DegRange(1e-6, 1e6, unit="deg per unit lambda"),
}
INERTIA_RANGES: dict[str, Range] = {
    "plunge_mass": Range(1e-6, 1e6, unit="kg"),
    "static_moment": Range(-1e3, 1e3, unit="kg m"),
    "pitch_inertia": Range(1e-12, 1e6, unit="kg m^2"),
    "te_inertia": Range(1e-12, 1e3, unit="kg m^2"),
    "le_inertia": Range(1e-12, 1e3, unit="kg m^2"),
    "te_static_moment": Range(-1e3, 1e3, unit="kg m"),
    "le_static_moment": Range(-1e3, 1e3, unit="kg m"),
    "plunge_damping": Range(0.0, 1e6, unit="kg/s"),
    "pitch_damping": Range(0.0, 1e6, unit="N m s"),
    "te_damping": Range(0.0, 1e3, unit="N m s"),
    "le_damping": Range(0.0, 1e3, unit="N m s"),
    "plunge_friction": Range(0.0, 10.0),
    "pitch_friction": Range(0.0, 10.0),
}
#: points of a schedule (the work budget of issue 13.14 is checked by the loader on top of this)
POINTS_MIN = 2


def _check_ranges(obj: Any, ranges: Mapping[str, Range]) -> None:
    """Check (and store as float) every field of ``obj`` that has a range; None passes (not given)."""
    owner = type(obj).__name__
    for name, rng in ranges.items():
        if not hasattr(obj, name):
            continue
        value = getattr(obj, name)
        if value is None:
            continue
        object.__setattr__(obj, name, rng.check_field(owner, name, value))


def _check_choice(owner: str, name: str, value: Any, options: tuple[Any, ...]) -> None:
    if value not in options:
        shown = ", ".join(str(o) for o in options)
        raise ValueError(f"{owner}.{name} = {value!r}: must be one of {shown}")


def _check_choices(obj: Any, **options: tuple[Any, ...]) -> None:
    """Each field ``name`` of ``obj`` is one of ``options[name]``."""
    for name, allowed in options.items():
        _check_choice(type(obj).__name__, name, getattr(obj, name), allowed)


def _check_bool(owner: str, name: str, value: Any) -> None:
    if not isinstance(value, bool):
        raise ValueError(f"{owner}.{name} = {value!r}: must be True or False")


def _check_int(obj: Any, name: str, ok: Callable[[int], bool], allowed: str) -> None:
    """Check (and store as int) a whole-number field of ``obj`` that ``ok`` accepts; None passes where ``allowed``
    says so."""
    value = getattr(obj, name)
    if value is None and allowed.endswith("or None"):
        return
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or not ok(int(value)):
        raise ValueError(f"{type(obj).__name__}.{name} = {value!r}: must be {allowed}")
    object.__setattr__(obj, name, int(value))


@dataclass(frozen=True)
class Section:
    """The typical section (paper Table 1, Fig. 1). SI units; ranges in :data:`SECTION_RANGES`.

    Parameters
    ----------
    chord, span : float   [m]
    k_alpha : float       pitch stiffness [N m/rad]
    k_h : float           plunge stiffness [N/m]
    e_over_c : float      e/c, e > 0 when the aerodynamic centre lies ahead of the elastic axis [-]
    air_density : float   [kg/m^3]
    le_chord_fraction, te_chord_fraction : float  surface chords over c [-], in [0.01, 0.5)
    """

    chord: float
    span: float
    k_alpha: float
    k_h: float
    e_over_c: float
    air_density: float = 1.225
    le_chord_fraction: float = 0.15
    te_chord_fraction: float = 0.20

    def __post_init__(self) -> None:
        _check_ranges(self, SECTION_RANGES)

    @property
    def area(self) -> float:
        """S = c s [m^2]."""
        return self.chord * self.span

    @property
    def e(self) -> float:
        """Eccentricity e [m]."""
        return self.e_over_c * self.chord

    @property
    def geometry(self) -> tuple[float, float]:
        """(le_chord_fraction, te_chord_fraction): what the derivatives depend on [-]."""
        return (self.le_chord_fraction, self.te_chord_fraction)

    def lambda_at_velocity(self, velocity: Any) -> np.ndarray:
        """lambda = q S c / k_alpha with q = rho U^2 / 2 at airspeed ``velocity`` [m/s] (paper Eq. 6)."""
        q = 0.5 * self.air_density * np.asarray(velocity, dtype=float) ** 2
        return q * self.area * self.chord / self.k_alpha


@dataclass(frozen=True)
class AeroSpec:
    """How the aerodynamic derivatives are obtained (``[aero]``).

    ``allow_geometry_mismatch``: the paper's derivative sets (``paper-numerical``,
    ``paper-experimental`` and the robust ``box``) belong to its surfaces, f_LE = 0.15 and f_TE =
    0.20; with other chord fractions they are refused unless this is True (the file says they are
    meant for the other surfaces).
    """

    source: str = "paper-numerical"
    airfoil: str = "naca0012"
    panels: int = 200
    deflection_model: DeflectionModel = "rotate"
    trailing_edge: TrailingEdge | None = None  # None: the method's default (panel closed, neuralfoil open)
    reynolds: float = 3.0e5
    hinge_source: SectionHingeSource | None = None  # None: panel for panel/paper sets, thin-airfoil otherwise
    lift_model: LiftModelKind = "linear"
    cl_saturation: float | None = None
    table: Path | None = None
    overrides: Mapping[str, float] = field(default_factory=dict)
    allow_geometry_mismatch: bool = False

    def __post_init__(self) -> None:
        _check_choices(self, source=AERO_SOURCES, hinge_source=HINGE_SOURCES + (None,), lift_model=LIFT_MODELS,
                       deflection_model=DEFLECTION_MODELS, trailing_edge=TRAILING_EDGES + (None,))
        _check_int(self, "panels", lambda n: 20 <= n <= 2000, "a whole number >= 20 and <= 2000")
        _check_bool("AeroSpec", "allow_geometry_mismatch", self.allow_geometry_mismatch)
        _check_ranges(self, {k: AERO_RANGES[k] for k in ("reynolds", "cl_saturation")})
        for name, value in self.overrides.items():
            if name not in DERIVATIVE_FIELDS:
                raise ValueError(f"AeroSpec.overrides: unknown derivative {name!r} (valid: "
                                 f"{', '.join(DERIVATIVE_FIELDS)})")
            AERO_RANGES[name].check_field("AeroSpec.overrides", name, value)


@dataclass(frozen=True)
class Actuators:
    """Servo compliance and torque (``[actuators]``): stiffness at the surface [N m/rad], inf = rigid (a key
    not given); torque limits [N m], None = not limited (a key not given; the paper's FUTABA S9402 at 5 V is
    0.654 N m). Ranges in :data:`ACTUATOR_RANGES`."""

    te_stiffness: float = math.inf
    le_stiffness: float = math.inf
    te_torque_limit: float | None = None
    le_torque_limit: float | None = None

    def __post_init__(self) -> None:
        _check_ranges(self, ACTUATOR_RANGES)

    @property
    def rigid(self) -> bool:
        return math.isinf(self.te_stiffness) and math.isinf(self.le_stiffness)


@dataclass(frozen=True)
class Limits:
    """Design limits (``[limits]``), angles in [rad]; None = not enforced. Ranges in :data:`LIMIT_RANGES`
    (angle limits 0.01-90 deg)."""

    te_deflection: float | None = None
    le_deflection: float | None = None
    te_command: float | None = None
    le_command: float | None = None
    alpha: float | None = None
    le_incidence: float | None = None
    cl_max: float | None = None
    divergence_margin: float = 0.2
    torque: bool = True
    q_margin: float = 0.0  # limits hold for every q within +/- q_margin (relative) of each schedule point
    flutter_lambda: float | None = None  # a flutter point known from elsewhere [-]; None = unknown
    flutter_margin: float = 0.15  # points above (1 - flutter_margin) * flutter lambda are excluded

    def __post_init__(self) -> None:
        _check_ranges(self, LIMIT_RANGES)
        _check_bool("Limits", "torque", self.torque)


@dataclass(frozen=True)
class Schedule:
    """The dynamic-pressure schedule and objective (``[schedule]``). Ranges in :data:`SCHEDULE_RANGES`."""

    variable: ScheduleVariable
    low: float
    high: float
    points: int
    objective: str = "max-lift"
    te_deflection: float | None = None  # [rad]
    target: float = 1.0
    rate_limit: float | None = None
    scenarios: tuple[str, ...] = ()
    box_sigma: float | None = None
    solver: str = "convex"
    multistart: int | None = None  # nonlinear: extra starts per point (None = the solver's default)
    deflection_rate: float | None = None  # [rad per unit lambda] |delta_s(i+1) - delta_s(i)| <= D dlambda
    between_points: bool = True  # limits hold for the interpolated schedule between grid points
    scenario_specs: tuple[ScenarioSpec, ...] = ()  # robust scenario tables ([[schedule.scenarios]])
    tie_break: TieBreak = "smallest"  # among equal optima: "smallest" deflections per point or "smoothest" schedule

    def __post_init__(self) -> None:
        owner = "Schedule"
        _check_choices(self, variable=("lambda", "velocity_m_s"), objective=OBJECTIVES, solver=SOLVERS,
                       tie_break=TIE_BREAKS)
        rng = SCHEDULE_RANGES[self.variable]
        low = rng.check_field(owner, "low", self.low)
        high = rng.check_field(owner, "high", self.high)
        if not low < high:
            raise ValueError(f"Schedule.low = {low:g}, high = {high:g}: must have low < high")
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)
        _check_int(self, "points", lambda n: n >= POINTS_MIN, f"a whole number >= {POINTS_MIN}")
        _check_int(self, "multistart", lambda n: 0 <= n <= 64, "a whole number in 0..64 or None")
        _check_bool(owner, "between_points", self.between_points)
        _check_ranges(self, {k: SCHEDULE_RANGES[k] for k in ("te_deflection", "target", "rate_limit", "box_sigma",
                                                             "deflection_rate")})

    def held_te_deflection(self) -> float:
        """``te_deflection`` [rad] for the objectives that hold the TE at it (max-control-power,
        min-effort); ValueError when it is not set (the TOML loader rejects that case already)."""
        if self.te_deflection is None:
            raise ValueError(f"objective {self.objective!r} holds the TE at schedule.te_deflection, "
                             "which is not set")
        return float(self.te_deflection)

    def grid(self) -> np.ndarray:
        """The schedule points in the named variable (lambda [-] or velocity [m/s])."""
        return np.linspace(self.low, self.high, self.points)


@dataclass(frozen=True)
class Inertia:
    """Inertia, damping and dry friction of the section (``[inertia]``, optional; paper Table 1 for the
    damping and friction). SI units; surface inertias about their hinges, None where not given.
    Ranges in :data:`INERTIA_RANGES`.

    Parameters
    ----------
    plunge_mass : float            everything that moves in plunge [kg]
    static_moment : float          S_alpha about the elastic axis, > 0 with the c.g. aft of it [kg m]
    pitch_inertia : float          I_alpha about the elastic axis [kg m^2]
    te_inertia, le_inertia : float or None             surface inertias about their hinges [kg m^2]
    te_static_moment, le_static_moment : float or None  surface static moments about their hinges [kg m]
    plunge_damping : float         c_h [kg/s]
    pitch_damping : float          c_alpha [N m s]
    plunge_friction, pitch_friction : float   Coulomb coefficients mu_h, mu_alpha [-]
    te_damping, le_damping : float  viscous servo (surface) damping about the hinges [N m s], default 0
    flutter_with_damping : bool     the schedule's flutter limit is the damped lambda_F (default False: the
                                    smaller of the damped and undamped ones)
    """

    plunge_mass: float
    static_moment: float
    pitch_inertia: float
    te_inertia: float | None = None
    le_inertia: float | None = None
    te_static_moment: float | None = None
    le_static_moment: float | None = None
    plunge_damping: float = 0.0
    pitch_damping: float = 0.0
    plunge_friction: float = 0.0
    pitch_friction: float = 0.0
    te_damping: float = 0.0
    le_damping: float = 0.0
    flutter_with_damping: bool = False

    def __post_init__(self) -> None:
        _check_ranges(self, INERTIA_RANGES)


@dataclass(frozen=True)
class Compare:
    """Fixed-gearing baselines (``[compare]``): numbers in [-1000, 1000] or the names in ``NAMED_GEARINGS``."""

    gearing: tuple[float | str, ...] = (0.0, "reversal-free", "rigid")

    def __post_init__(self) -> None:
        if not self.gearing:
            raise ValueError("Compare.gearing: must hold at least one gearing")
        for g in self.gearing:
            if isinstance(g, str):
                _check_choice("Compare", "gearing", g, NAMED_GEARINGS)
            else:
                Range(-1e3, 1e3).check_field("Compare", "gearing", g)


@dataclass(frozen=True)
class Problem:
    """One validated problem, with its derivative set resolved.

    ``scenario_derivatives`` holds ``(name, Derivatives)`` for robust-max-lift (empty otherwise).
    ``derived_for`` is the section geometry (le, te chord fractions) the derivatives were resolved
    for (None: not recorded, e.g. a Problem built by hand); a Problem whose section has other
    fractions is refused: use :func:`gearing_opt.files.section.replace_problem`, which re-derives them.
    """

    name: str
    description: str
    path: Path | None
    section: Section
    aero: AeroSpec
    actuators: Actuators
    limits: Limits
    schedule: Schedule
    compare: Compare
    derivatives: Derivatives
    scenario_derivatives: tuple[tuple[str, Derivatives], ...] = ()
    inertia: Inertia | None = None
    derived_for: tuple[float, float] | None = field(default=None, compare=False, repr=False)
    #: the servos ("te", "le") whose ``[actuators]`` stiffness the file does not give (rigid; ``check`` warns)
    unstated_stiffness: tuple[str, ...] = field(default=(), compare=False, repr=False)
    #: the keys whose default is the paper's model that the file does not give ("[aero] source", "[section]
    #: le_chord_fraction", ...; ``check`` warns)
    unstated_paper: tuple[str, ...] = field(default=(), compare=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not re.fullmatch(NAME_RE, self.name):
            raise ValueError(f"Problem.name = {self.name!r}: must be {NAME_TEXT}")
        expected = {"section": Section, "aero": AeroSpec, "actuators": Actuators, "limits": Limits,
                    "schedule": Schedule, "compare": Compare, "derivatives": Derivatives}
        for f in fields(self):
            kind = expected.get(f.name)
            if kind is not None and not isinstance(getattr(self, f.name), kind):
                raise TypeError(f"Problem.{f.name} must be a {kind.__name__}, got {type(getattr(self, f.name)).__name__}")
        if self.derived_for is not None and tuple(self.derived_for) != self.section.geometry:
            (le0, te0), (le, te) = self.derived_for, self.section.geometry
            raise ValueError(
                f"Problem.section: chord fractions LE/TE = {le:g}/{te:g}, but the derivatives were resolved for "
                f"{le0:g}/{te0:g}; change the geometry with gearing_opt.replace_problem(problem, section={{...}}), "
                "which re-derives them")

    def lambdas(self) -> np.ndarray:
        """The schedule as nondimensional dynamic pressures lambda = q S c / k_alpha [-]."""
        grid = self.schedule.grid()
        if self.schedule.variable == "lambda":
            return grid
        return self.section.lambda_at_velocity(grid)


#: the nonlinear solver's extra starts per point with a table lift model when ``[schedule] multistart`` is not
#: given (the one definition: :mod:`gearing_opt.optimise.section.nonlinear` and the work budget of the problem loader)
TABLE_MULTISTART = 1


def default_multistart(lift_model: str) -> int:
    """Extra starts per point when ``[schedule] multistart`` is not given: :data:`TABLE_MULTISTART` for a lift
    table, else 0."""
    return TABLE_MULTISTART if lift_model == "table" else 0
