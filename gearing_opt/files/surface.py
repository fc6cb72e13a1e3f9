"""The ``[[surface]]`` table of a problem file: its fields, defined once (issue 10 and issue 12).

One entry per control surface::

    [[surface]]
    name = "aileron"            # unique, [a-z][a-z0-9_]*; names the input and the output columns
    edge = "trailing"           # "trailing" | "leading"
    chord_fraction = 0.2        # c_s / c, in [0.01, 1)
    span = [0.5, 1.0]           # wing only: fractions of the semi-span
    deflection_deg = 15.0       # optional limit on the actual deflection
    command_deg = 18.0          # optional limit on the command
    stiffness_Nm_per_rad = "inf"   # optional servo stiffness (inf = rigid, the default)
    torque_limit_Nm = 20.0      # optional servo torque limit
    cl = 3.5                    # optional per-rad overrides (C_m about the quarter chord)
    cm = -0.6
    ch_alpha = -0.5             # optional hinge-moment overrides: ch_alpha, ch_self, ch_<other surface>

:func:`read_surfaces` validates the list through :func:`gearing_opt.files.schema.read_table` (errors name the
file, the table ``surface[k]``, the key, the value and what is allowed) and returns
:class:`SurfaceSpec` objects in SI units (radians). Derivatives not given stay ``None``: the caller fills
them from its aerodynamic source.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from . import schema as S
from .schema import Field, ProblemError, Range, table_error
from ..aero.thin_airfoil import MIN_CHORD_FRACTION, hinge_slope, thin_airfoil_derivatives
from .spec import ANGLE_LIMIT, SERVO_STIFFNESS, TORQUE_LIMIT
from ..system.linear import NAME_PATTERN
from ..system.limits import OutputLimit
from ..system.section import EDGES, Surface
from .work import MAX_SURFACES

__all__ = ["SurfaceSpec", "SURFACE_FIELDS", "SPAN_FIELD", "read_surfaces", "given_names", "held_deflection",
           "thin_airfoil_slopes", "cross_slope", "build_surface", "staged_reference", "surface_limits"]


def _span(value: Any) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise ValueError("must be [eta0, eta1], fractions of the semi-span with 0 <= eta0 < eta1 <= 1")
    a, b = (S.real(0.0, 1.0)(v) for v in value)
    if not a < b:
        raise ValueError("must be [eta0, eta1], fractions of the semi-span with 0 <= eta0 < eta1 <= 1")
    return (a, b)


#: the fields every surface entry has (section and wing)
SURFACE_FIELDS: Mapping[str, Field] = MappingProxyType({
    "name": Field(S.text(NAME_PATTERN, "a name of lower-case letters, digits and '_', starting with a letter")),
    "edge": Field(S.choice(*EDGES)),
    # at least 1 % of the chord, as the te/le fractions (a smaller one is no control surface: 1e-300 reached
    # the thin-airfoil theory's own refusal)
    "chord_fraction": Field(Range(MIN_CHORD_FRACTION, 1.0, hi_open=True)),
    "deflection_deg": Field(ANGLE_LIMIT, None),  # the te/le limits' ranges (gearing_opt.files.spec), one definition
    "command_deg": Field(ANGLE_LIMIT, None),
    "stiffness_Nm_per_rad": Field(SERVO_STIFFNESS, math.inf),
    "torque_limit_Nm": Field(TORQUE_LIMIT, None),
    "cl": Field(S.real(-100.0, 100.0), None),
    "cm": Field(S.real(-100.0, 100.0), None),
    "ch_alpha": Field(S.real(-100.0, 100.0), None),
    "ch_self": Field(S.real(-100.0, 100.0), None),
})
#: the wing's extra field
SPAN_FIELD: Mapping[str, Field] = MappingProxyType({"span": Field(_span)})


@dataclass(frozen=True)
class SurfaceSpec:
    """One validated ``[[surface]]`` entry (SI, radians; ``None`` = not given).

    Attributes
    ----------
    name, edge : str
    chord_fraction : float           [-]
    deflection, command : float or None   limits [rad]
    stiffness : float                servo stiffness [N m/rad], inf = rigid
    torque_limit : float or None     [N m]
    cl, cm, ch_alpha, ch_self : float or None   overrides [1/rad]
    ch_cross : mapping str -> float  ``ch_<other>`` overrides [1/rad]
    span : (float, float) or None    fractions of the semi-span (wing files)
    """

    name: str
    edge: str
    chord_fraction: float
    deflection: float | None = None
    command: float | None = None
    stiffness: float = math.inf
    torque_limit: float | None = None
    cl: float | None = None
    cm: float | None = None
    ch_alpha: float | None = None
    ch_self: float | None = None
    ch_cross: Mapping[str, float] = field(default_factory=dict)
    span: tuple[float, float] | None = None


def read_surfaces(raw: Any, *, file: str, with_span: bool = False) -> tuple[SurfaceSpec, ...]:
    """Validate the ``[[surface]]`` array of tables (module docstring).

    Parameters
    ----------
    raw : list of dict       the parsed TOML array
    file : str               for messages
    with_span : bool         require the wing's ``span`` key
    """
    if not isinstance(raw, list) or not raw or not all(isinstance(t, dict) for t in raw):
        raise ProblemError(f"{file}: [[surface]] must be an array of tables with at least one surface",
                           file=file, table="surface")
    if len(raw) > MAX_SURFACES:
        raise ProblemError(f"{file}: [[surface]] {len(raw)} surfaces, at most {MAX_SURFACES} (docs/contract.md, "
                           "Limits)", file=file, table="surface")
    names = [t.get("name") for t in raw]
    fields = dict(SURFACE_FIELDS) | (dict(SPAN_FIELD) if with_span else {})
    col = S.Collector()
    out: list[SurfaceSpec] = []
    for k, table in enumerate(raw):
        spec = col.stage(_read_one, table, names, fields, [s.name for s in out], file, f"surface[{k + 1}]")
        if spec is not None:
            out.append(spec)
    col.raise_found()
    return tuple(out)


def _read_one(table: dict[str, Any], names: list[Any], fields: Mapping[str, Field], seen: list[str], file: str,
              label: str) -> SurfaceSpec:
    """One ``[[surface]]`` table (``seen``: the names of the valid tables before it)."""
    others = {f"ch_{n}": SURFACE_FIELDS["cl"] for n in names if isinstance(n, str) and n != table.get("name")}
    v = S.read_table(table, dict(fields) | others, file=file, table=label)  # ch_<other>: the slopes' range
    if v["name"] in seen:
        raise table_error(file, label, "name", f"name = \"{v['name']}\": surface names must be unique")
    cross = {key[3:]: v[key] for key in others if v[key] is not None}
    return SurfaceSpec(name=v["name"], edge=v["edge"], chord_fraction=v["chord_fraction"],
                       deflection=v["deflection_deg"], command=v["command_deg"],
                       stiffness=v["stiffness_Nm_per_rad"], torque_limit=v["torque_limit_Nm"], cl=v["cl"],
                       cm=v["cm"], ch_alpha=v["ch_alpha"], ch_self=v["ch_self"],
                       ch_cross=MappingProxyType(cross), span=v.get("span"))


def held_deflection(sch: Mapping[str, Any], specs: Sequence[SurfaceSpec], reference: str, file: str, *, holds: bool
                    ) -> float | None:
    """The reference's held deflection [rad]: ``[schedule] held_deg``, which must not exceed the reference surface's
    own ``deflection_deg`` (the schedule could hold it nowhere, every point infeasible, as te/le's
    ``te_deflection_deg`` check), else for an objective that ``holds`` it that ``deflection_deg``, else None."""
    ref = next((sp for sp in specs if sp.name == reference), None)
    held = sch["held_deg"]
    if held is not None:
        if ref is not None and ref.deflection is not None and held > ref.deflection * (1.0 + 1e-12):
            raise table_error(file, "schedule", "held_deg", f"held_deg = {math.degrees(held):g}: must not exceed the "
                              f"reference surface \"{reference}\"'s deflection_deg = {math.degrees(ref.deflection):g}")
        return float(held)
    if holds and (ref is None or ref.deflection is None):
        raise table_error(file, "schedule", "held_deg", f"objective = \"{sch['objective']}\" needs held_deg or a "
                          f"deflection_deg on the reference surface \"{reference}\"")
    return ref.deflection if holds and ref is not None else None


def staged_reference(col: S.Collector, sch: Mapping[str, Any] | None, raw: Mapping[str, Any], file: str, *,
                     listed: str = "{}") -> str | None:
    """``[schedule] reference`` (default: the first surface) checked against the surface names, when every
    ``[[surface]]`` has a valid and unique name; with another ``[schedule]`` key bad (``sch`` None) it is still
    checked when it is a name (None). A fault is kept in ``col``; ``listed`` shows the names in its message."""
    names = given_names(raw.get("surface"))
    given = sch["reference"] if sch is not None else (
        raw["schedule"].get("reference") if isinstance(raw.get("schedule"), dict) else None)
    if names is None or (sch is None and not isinstance(given, str)):
        return None
    known: tuple[str, ...] = names

    def check(reference: str) -> str:
        if reference not in known:
            raise table_error(file, "schedule", "reference", f"reference = \"{reference}\": must be one of "
                              + listed.format(", ".join(known)))
        return reference

    reference = col.stage(check, given if given is not None else names[0])
    return reference if sch is not None else None


def build_surface(sp: SurfaceSpec, cross: Mapping[str, float], aero: Mapping[str, Any], file: str, k: int, *,
                  thin: bool, missing: str, hint: bool = True, make: Callable[[Surface], Any] = lambda s: s) -> Any:
    """``make`` of the :class:`~gearing_opt.system.section.Surface` of ``[[surface]]`` entry ``k`` (from 0): its
    overrides, else its thin-airfoil slopes (``thin``; hinge slopes with ``[aero] hinge_source = "thin-airfoil"``),
    else NaN (unknown). ``cross``: its ``ch_<other>`` slopes before the overrides; ``missing``: the message of a
    ``cl`` or ``cm`` that ``[aero] source = "table"`` needs (``{name}``, ``{key}``); ``hint``: a fault names the
    ``ch_*`` not known."""
    label = f"surface[{k + 1}]"
    if aero["source"] == "table":
        for key in ("cl", "cm"):
            if getattr(sp, key) is None:
                raise table_error(file, label, key, missing.format(name=sp.name, key=key))
    cl, cm, ch_a, ch_s = thin_airfoil_slopes(sp) if thin else (math.nan,) * 4
    if aero["hinge_source"] != "thin-airfoil":
        ch_a = ch_s = math.nan
    cross = dict(cross) | dict(sp.ch_cross)

    def given(value: float | None, default: float) -> float:
        return value if value is not None else default

    try:
        return make(Surface(name=sp.name, edge="trailing" if sp.edge == "trailing" else "leading",
                            chord_fraction=sp.chord_fraction, cl=given(sp.cl, cl), cm=given(sp.cm, cm),
                            ch_alpha=given(sp.ch_alpha, ch_a), ch_self=given(sp.ch_self, ch_s), ch_cross=cross,
                            stiffness=sp.stiffness, torque_limit=sp.torque_limit))
    except ValueError as exc:
        unknown = sorted(f"ch_{n}" for n, v in cross.items() if not math.isfinite(v)) if hint else []
        more = f" (not known: {', '.join(unknown)}; give them in [{label}])" if unknown else ""
        raise table_error(file, label, "name", f"name = \"{sp.name}\": {exc}{more}") from None


def surface_limits(specs: Sequence[SurfaceSpec], surfaces: Sequence[Surface], file: str, *,
                   no_hinge: Callable[[Surface], str], torque: bool = True, le_incidence: float | None = None
                   ) -> list[OutputLimit]:
    """Each surface's limits, in order: its actual deflection, its command, with ``le_incidence`` a leading-edge
    surface's local incidence, with ``torque`` its hinge moment (``no_hinge``: the fault of a torque limit on a
    surface whose hinge-moment slopes are not known)."""
    out = []
    for k, (sp, s) in enumerate(zip(specs, surfaces)):
        out += [OutputLimit(name, v) for name, v in ((s.name, sp.deflection), (f"{s.name}_cmd", sp.command))
                if v is not None]
        if s.edge == "leading" and le_incidence is not None:
            out.append(OutputLimit(f"{s.name}_incidence", le_incidence))
        if sp.torque_limit is not None and torque:
            if not s.has_hinge:
                raise table_error(file, f"surface[{k + 1}]", "torque_limit_Nm", no_hinge(s))
            out.append(OutputLimit(f"{s.name}_hinge_moment", sp.torque_limit))
    return out


def thin_airfoil_slopes(sp: SurfaceSpec) -> tuple[float, float, float, float]:
    """cl, cm, ch_alpha, ch_self of a flap of the surface's chord fraction (< 0.5) at its edge (Glauert)."""
    if sp.edge == "trailing":
        d = thin_airfoil_derivatives(0.15, sp.chord_fraction)
        return d.cl_beta, d.cm_beta, d.ch_te_alpha, d.ch_te_beta
    d = thin_airfoil_derivatives(sp.chord_fraction, 0.2)
    return d.cl_gamma, d.cm_gamma, d.ch_le_alpha, d.ch_le_gamma


def cross_slope(a: SurfaceSpec, b: SurfaceSpec) -> float:
    """Thin-airfoil slope of a's hinge moment with b's deflection (:func:`hinge_slope`: either edge, a tab inside
    a flap's chord included); NaN for surfaces on opposite edges that overlap (chord fractions adding to >= 1)."""
    if a.edge != b.edge and a.chord_fraction + b.chord_fraction >= 1.0:
        return math.nan
    return hinge_slope(a.edge, a.chord_fraction, b.edge, b.chord_fraction)


def given_names(raw: Any) -> tuple[str, ...] | None:
    """The names of a ``[[surface]]`` array when every table has a valid name and they are unique, else None:
    the stages that need only the names (``[schedule] reference``, ``[compare]``) run even when another key of
    a surface is bad."""
    if not isinstance(raw, list) or not raw or not all(isinstance(t, dict) for t in raw):
        return None
    try:
        names = tuple(SURFACE_FIELDS["name"].check(t["name"]) for t in raw)
    except (KeyError, ValueError):
        return None
    return names if len(set(names)) == len(names) else None
