"""The keys every kind of problem file shares (issue 18): one definition of each, picked by the three loaders.

A te/le section file, a ``[[surface]]`` section file and a wing file give one concept under one key, with one range,
default and message: the top-level ``name`` and ``description``; the ``[limits]`` angle limits, ``cl_max``,
``torque``, ``divergence_margin``, ``q_margin`` and the flutter keys; the ``[schedule]`` keys ``points``, the grid
(``lambda``, ``velocity_m_s``), ``held_deg``, ``target``, ``deflection_rate_deg``, ``between_points`` and ``tie_break``; the
``[section]`` keys of the section kinds and the ``[aero]`` table of the kinds with ``[[surface]]`` tables. Each
loader's schema takes the ones it has (:func:`pick`, in its own order) and adds what only it has; :func:`grid_key`
and :func:`surface_aero` are the checks the kinds with ``[[surface]]`` tables share.
"""

from __future__ import annotations

from collections.abc import Mapping
import dataclasses
from typing import Any

from . import schema as S
from ..options import SURFACES_AERO_SOURCES, SURFACES_HINGE_SOURCES, TIE_BREAKS
from .schema import Field
from .spec import LAMBDA_MAX, LIMIT_RANGES, NAME_RE, NAME_TEXT, SCHEDULE_RANGES, SECTION_RANGES, Limits, Section
from .work import MAX_POINTS

__all__ = ["TOP", "SECTION", "LIMITS", "SCHEDULE", "SURFACE_AERO", "field_default", "pick", "objective", "grid_key",
           "surface_aero"]

def field_default(cls: type, name: str) -> Any:
    """The default of field ``name`` of dataclass ``cls`` as a table's :class:`~gearing_opt.files.schema.Field` takes it
    (``MISSING``: required)."""
    default = next(f.default for f in dataclasses.fields(cls) if f.name == name)
    return S.MISSING if default is dataclasses.MISSING else default


#: the top-level keys of every kind
TOP: Mapping[str, Field] = {"name": Field(S.text(NAME_RE, NAME_TEXT), None),
                            "description": Field(S.text(None, "a string"), "")}
#: ``[section]``: a key per :class:`~gearing_opt.files.spec.Section` field, its default (required where it has none)
SECTION: Mapping[str, Field] = {k: Field(rng, field_default(Section, k)) for k, rng in SECTION_RANGES.items()}
#: ``[limits]``: a key per :class:`~gearing_opt.files.spec.Limits` field (angles in degrees, ``_deg``), its default
LIMITS: Mapping[str, Field] = {
    f.name + ("_deg" if isinstance(LIMIT_RANGES.get(f.name), S.DegRange) else ""):
        Field(LIMIT_RANGES[f.name] if f.name in LIMIT_RANGES else S.boolean(), f.default)  # torque: a boolean
    for f in dataclasses.fields(Limits)}
#: ``[schedule]``
SCHEDULE: Mapping[str, Field] = {
    "points": Field(S.integer(2, MAX_POINTS)),
    "lambda": Field(S.pair(0.0, LAMBDA_MAX), None),
    "velocity_m_s": Field(S.pair(0.0, 1000.0), None),
    "held_deg": Field(SCHEDULE_RANGES["te_deflection"], None),  # [0.01, 90] deg
    "target": Field(SCHEDULE_RANGES["target"], 1.0),
    "deflection_rate_deg": Field(SCHEDULE_RANGES["deflection_rate"], None),  # read in rad per unit lambda
    "between_points": Field(S.boolean(), True),
    "tie_break": Field(S.choice(*TIE_BREAKS), "smallest"),  # among equal optima (optimise/tie_break.py)
}
#: ``[aero]`` of the kinds with ``[[surface]]`` tables
SURFACE_AERO: Mapping[str, Field] = {
    "source": Field(S.choice(*SURFACES_AERO_SOURCES), "thin-airfoil"),
    "cl_alpha": Field(S.real(0.0, 100.0, lo_open=True), None),
    "cm_alpha": Field(S.real(-100.0, 100.0), None),
    "hinge_source": Field(S.choice(*SURFACES_HINGE_SOURCES), "thin-airfoil"),
}


def pick(table: Mapping[str, Field], *keys: str, **more: Field) -> dict[str, Field]:
    """The fields ``keys`` of a shared ``table``, in that order, then ``more`` (a kind's own keys)."""
    return {k: table[k] for k in keys} | more


def objective(options: tuple[str, ...], default: str) -> Field:
    """``[schedule] objective``: one of a kind's objectives."""
    return Field(S.choice(*options), default)


def grid_key(sch: Mapping[str, Any], keys: tuple[str, str], file: str) -> str:
    """The one key of ``keys`` (the schedule variable's ranges) that ``[schedule]`` gives."""
    given = [k for k in keys if sch[k] is not None]
    if len(given) != 1:
        raise S.table_error(file, "schedule", keys[0], f"give exactly one of {keys[0]} = [lo, hi] or {keys[1]} = "
                            "[lo, hi]")
    return given[0]


def surface_aero(aero: dict[str, Any], file: str) -> dict[str, Any]:
    """``[aero]`` of a kind with ``[[surface]]`` tables: ``source = "table"`` needs ``cl_alpha``."""
    if aero["source"] == "table" and aero["cl_alpha"] is None:
        raise S.table_error(file, "aero", "cl_alpha", "missing 'cl_alpha' (required with source = \"table\")")
    return aero
