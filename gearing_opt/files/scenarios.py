"""Robust scenarios of a ``[[surface]]`` section file: ``[[schedule.scenarios]]`` tables (issue 10).

With ``[schedule] objective = "robust-max-lift"`` each table is one scenario, the file's own section and
surfaces with some values replaced::

    [[schedule.scenarios]]
    name = "tab-weak"              # unique, [a-z0-9][a-z0-9_-]*, not "nominal"
    cl_alpha = 5.65                # optional section overrides: cl_alpha, cm_alpha [1/rad], e_over_c [-]
    [schedule.scenarios.surface.tab]   # or inline: surface = {tab = {cl = 1.43, cm = -0.32}}
    cl = 1.43                      # optional per-surface overrides [1/rad]: cl, cm, ch_alpha, ch_self,
    cm = -0.32                     #   ch_<other surface name>
    # stiffness_Nm_per_rad = 2.0   # the servo stiffness [N m/rad] ("inf" = rigid), or
    # stiffness_scale = 0.7        # the file's (finite) stiffness times this, in (0, 100]; not both

The file's own section and surfaces are always the first scenario, ``"nominal"``. :func:`read_scenarios`
returns every scenario (nominal first) as a :class:`SurfaceScenario` with its section and surfaces built; a
fault is one :class:`~gearing_opt.files.schema.ProblemError` line naming the file, the table
(``[schedule.scenarios[2].surface.te]``), the key, the value and what is allowed.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from . import schema as S
from .schema import Field, ProblemError
from .spec import SECTION_RANGES
from ..system.section import SectionParameters, Surface
from .work import MAX_SCENARIOS  # the most scenarios one file may have (the nominal included)

__all__ = ["SurfaceScenario", "read_scenarios", "NOMINAL", "SCENARIO_NAME", "MAX_SCENARIOS", "SCENARIO_KEYS",
           "SURFACE_OVERRIDE_KEYS"]

#: the name of the file's own section and surfaces, always the first scenario
NOMINAL = "nominal"
#: a scenario's name in a file: a stacked system's prefix, at most 64 characters
SCENARIO_NAME = r"[a-z0-9][a-z0-9_-]{0,63}"


def _table(value: Any) -> dict[str, Any]:
    if not isinstance(value, dict) or not all(isinstance(v, dict) for v in value.values()):
        raise ValueError("must be a table of tables keyed by surface name ([schedule.scenarios.surface.<name>])")
    return value


_SCENARIO = {
    "name": Field(S.text(SCENARIO_NAME, "a name of lower-case letters, digits, '_' and '-' (at most 64, starting "
                                        f"with a letter or digit), not \"{NOMINAL}\"")),
    "cl_alpha": Field(S.real(0.0, 100.0, lo_open=True), None),
    "cm_alpha": Field(S.real(-100.0, 100.0), None),
    "e_over_c": Field(SECTION_RANGES["e_over_c"], None),
    "surface": Field(_table, None),
}
_SLOPE = S.real(-100.0, 100.0)
_SURFACE = {
    "cl": Field(_SLOPE, None), "cm": Field(_SLOPE, None), "ch_alpha": Field(_SLOPE, None),
    "ch_self": Field(_SLOPE, None),
    "stiffness_Nm_per_rad": Field(S.positive_or_inf(), None),
    "stiffness_scale": Field(S.real(0.0, 100.0, lo_open=True), None),
}
#: keys of a ``[[schedule.scenarios]]`` table
SCENARIO_KEYS: tuple[str, ...] = tuple(_SCENARIO)
#: keys of a ``[schedule.scenarios.surface.<name>]`` table (and ``ch_<other surface name>``)
SURFACE_OVERRIDE_KEYS: tuple[str, ...] = tuple(_SURFACE)


@dataclass(frozen=True)
class SurfaceScenario:
    """One scenario: the section and surfaces it stands for (SI, radians).

    Attributes
    ----------
    name : str                      ``"nominal"`` for the file's own
    section : SectionParameters
    surfaces : tuple[Surface, ...]  in the file's order, the file's limits and torque limits
    changes : tuple[str, ...]       what differs from the nominal, e.g. ``"tab.cl = 1.43 (nominal 1.786)"``
    """

    name: str
    section: SectionParameters
    surfaces: tuple[Surface, ...]
    changes: tuple[str, ...] = ()


def _err(file: str, table: str, key: str, value: Any, message: str) -> ProblemError:
    return ProblemError(f"{file}: [{table}] {key} = {S.fmt_value(value)}: {message}", file=file, table=table, key=key)


def _change(what: str, new: float, old: float) -> str:
    return f"{what} = {new:.6g} (nominal {old:.6g})"


def _stiffness(s: Surface, v: dict[str, Any], raw: Mapping[str, Any], file: str, label: str) -> float:
    if v["stiffness_Nm_per_rad"] is not None and v["stiffness_scale"] is not None:
        raise _err(file, label, "stiffness_scale", raw["stiffness_scale"],
                   "give stiffness_Nm_per_rad or stiffness_scale, not both")
    if v["stiffness_scale"] is None:
        return s.stiffness if v["stiffness_Nm_per_rad"] is None else v["stiffness_Nm_per_rad"]
    if not s.compliant:
        raise _err(file, label, "stiffness_scale", raw["stiffness_scale"], f"surface \"{s.name}\" is rigid "
                   "(stiffness_Nm_per_rad = inf) and a scale of it changes nothing: give stiffness_Nm_per_rad")
    return s.stiffness * v["stiffness_scale"]


def _surface(s: Surface, raw: Any, names: tuple[str, ...], file: str, label: str) -> tuple[Surface, list[str]]:
    """Surface ``s`` with the overrides of its ``[schedule.scenarios[k].surface.<name>]`` table."""
    others = {f"ch_{n}": Field(_SLOPE, None) for n in names if n != s.name}
    v = S.read_table(raw, _SURFACE | others, file=file, table=label)
    changes, values = [], {}
    for key in ("cl", "cm", "ch_alpha", "ch_self"):
        if v[key] is not None:
            values[key] = v[key]
            changes.append(_change(f"{s.name}.{key}", v[key], getattr(s, key)))
    cross = dict(s.ch_cross)
    for key in (k for k in others if v[k] is not None):
        cross[key[3:]] = v[key]
        changes.append(_change(f"{s.name}.{key}", cross[key[3:]], s.ch_cross.get(key[3:], math.nan)))
    stiffness = _stiffness(s, v, raw, file, label)
    if stiffness != s.stiffness:
        changes.append(_change(f"{s.name}.stiffness_Nm_per_rad", stiffness, s.stiffness))
    key = "stiffness_scale" if v["stiffness_scale"] is not None else "stiffness_Nm_per_rad"
    try:
        return dataclasses.replace(s, **values, ch_cross=cross, stiffness=stiffness), changes
    except ValueError as exc:
        missing = sorted(f"ch_{n}" for n, c in cross.items() if not math.isfinite(c))
        missing += [k for k in ("ch_alpha", "ch_self") if not math.isfinite(values.get(k, getattr(s, k)))]
        hint = f" (not known: {', '.join(missing)}; give them in this table)" if missing else ""
        raise _err(file, label, key, raw.get(key, stiffness), f"{exc}{hint}") from None


def _surfaces(raw: dict[str, Any] | None, surfaces: tuple[Surface, ...], file: str,
              label: str) -> tuple[tuple[Surface, ...], list[str]]:
    names = tuple(s.name for s in surfaces)
    raw = raw or {}
    for name in raw:
        if name not in names:
            raise ProblemError(f"{file}: [{label}.surface] unknown surface '{S.fmt_key(name)}' (the surfaces: "
                               f"{', '.join(names)})", file=file, table=f"{label}.surface", key=str(name))
    out, changes = [], []
    for s in surfaces:
        if s.name in raw:
            new, ch = _surface(s, raw[s.name], names, file, f"{label}.surface.{s.name}")
            out.append(new)
            changes += ch
        else:
            out.append(s)
    return tuple(out), changes


def _one(k: int, raw: Any, section: SectionParameters, surfaces: tuple[Surface, ...], file: str,
         seen: list[str]) -> SurfaceScenario:
    label = f"schedule.scenarios[{k}]"
    if not isinstance(raw, dict):
        raise ProblemError(f"{file}: [{label}] must be a table (name = ..., overrides), got {S.fmt_value(raw)}",
                           file=file, table=label)
    v = S.read_table(raw, _SCENARIO, file=file, table=label)
    if v["name"] == NOMINAL or v["name"] in seen:
        why = "is the file's own section and surfaces" if v["name"] == NOMINAL else "is given twice"
        raise _err(file, label, "name", v["name"], f"the scenario name {why}; scenario names are unique and not "
                   f"\"{NOMINAL}\"")
    values, changes = {}, []
    for key in ("cl_alpha", "cm_alpha", "e_over_c"):
        if v[key] is not None:
            values[key] = v[key]
            changes.append(_change(key, v[key], getattr(section, key)))
    surfs, more = _surfaces(v["surface"], surfaces, file, label)
    return SurfaceScenario(name=v["name"], section=dataclasses.replace(section, **values), surfaces=surfs,
                           changes=tuple(changes + more))


def read_scenarios(raw: Any, *, file: str, section: SectionParameters, surfaces: tuple[Surface, ...],
                   points: int) -> tuple[SurfaceScenario, ...]:
    """The nominal and every ``[[schedule.scenarios]]`` table of ``raw`` (module docstring), in file order;
    ``points`` is the schedule's (the work of points x scenarios is bounded at load by the one estimate of
    :mod:`gearing_opt.files.work`)."""
    if not isinstance(raw, list) or not raw or any(isinstance(t, str) for t in raw):
        raise ProblemError(f"{file}: [schedule] scenarios = {S.fmt_value(raw)}: must be an array of tables "
                           "[[schedule.scenarios]] (name = ..., and the overrides) with at least one scenario; "
                           "derivative-set names and \"box\" belong to the te/le shorthand",
                           file=file, table="schedule", key="scenarios")
    if len(raw) + 1 > MAX_SCENARIOS:
        raise ProblemError(f"{file}: [schedule] scenarios: {len(raw)} tables, at most {MAX_SCENARIOS - 1} (with the "
                           f"nominal {MAX_SCENARIOS} scenarios)", file=file, table="schedule", key="scenarios")
    out = [SurfaceScenario(name=NOMINAL, section=section, surfaces=surfaces)]
    for k, table in enumerate(raw, start=1):
        out.append(_one(k, table, section, surfaces, file, [s.name for s in out]))
    return tuple(out)
