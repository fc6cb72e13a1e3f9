"""``gearing-opt init section|surfaces|wing [PATH]``: a commented starting problem file of each kind.

Each template lists the keys a first problem needs with a working value; the comment after each key gives
what it is and what the loader allows, taken from the loader's own schema (``SCHEMA`` of
:mod:`gearing_opt.files.section`, :mod:`gearing_opt.files.surfaces`, :mod:`gearing_opt.files.wing`; the text is
:func:`gearing_opt.files.schema.allowed`), and its default where it has one. Keys shown commented out are optional
physical quantities left out (see :mod:`gearing_opt.files.unstated` for what their absence means).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..options import INIT_KINDS as KINDS
from .schema import MISSING, Field, allowed

__all__ = ["KINDS", "template", "write_template"]

#: (table header, [(key, value or None = shown commented out, what it is)]); a header "[[surface]]" repeats
Entry = tuple[str, Any, str]
_SECTION_KIND: list[tuple[str, list[Entry]]] = [
    ("", [("name", "my-section", "names the results folder"),
          ("description", "A typical section with a trailing- and a leading-edge surface.", "free text")]),
    ("[section]", [("chord", 0.381, "chord c [m]"), ("span", 0.5945, "span s [m]"),
                   ("k_alpha", 7.445, "pitch stiffness [N m/rad]"), ("k_h", 2844.0, "plunge stiffness [N/m]"),
                   ("e_over_c", -0.08595, "e/c, > 0 when the aerodynamic centre is ahead of the elastic axis"),
                   ("air_density", 1.225, "[kg/m^3]"),
                   ("le_chord_fraction", 0.15, "LE surface chord / c"), ("te_chord_fraction", 0.20, "TE surface chord / c")]),
    ("[aero]", [("source", "thin-airfoil", "derivative source (thin-airfoil: any geometry)")]),
    ("[actuators]", [("te_stiffness", "inf", "TE servo stiffness at the surface [N m/rad], \"inf\" (or not given) = rigid"),
                     ("le_stiffness", "inf", "LE servo stiffness [N m/rad]"),
                     ("te_torque_limit", 0.654, "TE servo torque [N m] (0.654: FUTABA S9402 at 5 V; not given: not limited)"),
                     ("le_torque_limit", 0.654, "LE servo torque [N m] (not given: not limited)")]),
    ("[limits]", [("te_deflection_deg", 10.0, "|beta| [deg]"), ("le_deflection_deg", 20.0, "|gamma| [deg]"),
                  ("alpha_deg", 8.0, "|alpha| [deg]"), ("le_incidence_deg", 12.0, "|alpha - gamma| [deg]"),
                  ("divergence_margin", 0.2, "points above (1 - margin) lambda_DIV are excluded"),
                  ("flutter_lambda", None, "a known flutter point lambda_F (not given: no flutter limit)")]),
    ("[schedule]", [("lambda", [0.05, 1.3], "lambda = q S c / k_alpha, [low, high] (or velocity_m_s)"),
                    ("points", 14, "grid points"), ("objective", "max-lift", "what the schedule optimises")]),
]
_SURFACES_KIND: list[tuple[str, list[Entry]]] = [
    ("", [("name", "my-surfaces", "names the results folder"),
          ("description", "A typical section with n control surfaces.", "free text")]),
    ("[section]", [(k, v, n) for k, v, n in _SECTION_KIND[1][1] if "fraction" not in k]),
    ("[aero]", [("source", "thin-airfoil", "derivative source"),
                ("hinge_source", "thin-airfoil", "hinge-moment slopes")]),
    ("[[surface]]", [("name", "te", "names the surface's input and output columns"),
                     ("edge", "trailing", "which edge"), ("chord_fraction", 0.20, "surface chord / c"),
                     ("stiffness_Nm_per_rad", "inf", "servo stiffness [N m/rad], \"inf\" (or not given) = rigid"),
                     ("deflection_deg", 10.0, "|deflection| [deg]"),
                     ("torque_limit_Nm", 0.654, "servo torque [N m] (0.654: FUTABA S9402 at 5 V; not given: not limited)")]),
    ("[[surface]]", [("name", "le", ""), ("edge", "leading", ""), ("chord_fraction", 0.15, ""),
                     ("stiffness_Nm_per_rad", "inf", ""), ("deflection_deg", 20.0, ""),
                     ("torque_limit_Nm", 0.654, "")]),
    ("[limits]", [("alpha_deg", 8.0, "|alpha| [deg]"), ("le_incidence_deg", 12.0, "|alpha - delta_LE| [deg]"),
                  ("flutter_lambda", None, "a known flutter point lambda_F (not given: no flutter limit)")]),
    ("[schedule]", [("reference", "te", "the surface the gearings are relative to"),
                    ("lambda", [0.05, 1.3], "lambda = q S c / k_alpha, [low, high] (or velocity_m_s)"),
                    ("points", 14, "grid points"), ("objective", "max-lift", "what the schedule optimises")]),
]
_WING_KIND: list[tuple[str, list[Entry]]] = [
    ("", [("name", "my-wing", "names the results folder"),
          ("description", "A flexible wing with an aileron and a leading-edge surface.", "free text")]),
    ("[wing]", [("semi_span", 1.5, "[m]"), ("chord", 0.3, "[m] (or root_chord and tip_chord)"),
                ("elastic_axis", 0.35, "elastic axis / chord from the leading edge"),
                ("gj", 400.0, "torsional stiffness [N m^2] (or stiffness_csv)"),
                ("ei", 2000.0, "bending stiffness [N m^2]"), ("stations", 20, "beam stations"),
                ("sweep_deg", 0.0, "sweep [deg]"), ("aerodynamics", "strip", "strip theory or a vortex lattice"),
                ("air_density", 1.225, "[kg/m^3]"),
                ("mass_kg_per_m", None, "mass per span [kg/m]: with cg_axis and pitch_inertia_kg_m, the wing's "
                 "flutter bounds the schedule (not given: no flutter limit)"),
                ("cg_axis", None, "centre of gravity / chord from the leading edge"),
                ("pitch_inertia_kg_m", None, "pitch inertia per span about the elastic axis [kg m]")]),
    ("[aero]", [("source", "thin-airfoil", "derivative source")]),
    ("[[surface]]", [("name", "aileron", "names the surface's columns"), ("edge", "trailing", "which edge"),
                     ("chord_fraction", 0.2, "surface chord / local chord"),
                     ("span", [0.6, 1.0], "[eta0, eta1], fractions of the semi-span"),
                     ("stiffness_Nm_per_rad", "inf", "servo stiffness [N m/rad], \"inf\" (or not given) = rigid"),
                     ("deflection_deg", 20.0, "|deflection| [deg]"), ("torque_limit_Nm", 6.0, "servo torque [N m] (not given: not limited)")]),
    ("[[surface]]", [("name", "le_out", ""), ("edge", "leading", ""), ("chord_fraction", 0.15, ""),
                     ("span", [0.6, 1.0], ""), ("stiffness_Nm_per_rad", "inf", ""), ("deflection_deg", 25.0, ""),
                     ("torque_limit_Nm", 8.0, "")]),
    ("[limits]", [("incidence_deg", 12.0, "|local incidence| at every station [deg]"),
                  ("le_incidence_deg", 12.0, "|alpha_n - delta| at the drooped nose of every LE strip [deg]"),
                  ("divergence_margin", 0.1, "points above (1 - margin) q_D are excluded")]),
    ("[schedule]", [("reference", "aileron", "the surface the gearings are relative to"),
                    ("dynamic_pressure_Pa", [100.0, 6500.0], "q [Pa], [low, high] (or velocity_m_s)"),
                    ("points", 12, "grid points"), ("objective", "max-roll", "what the schedule optimises")]),
]


def _schema(kind: str) -> Mapping[str, Mapping[str, Field]]:
    if kind == "section":
        from . import section as module
    elif kind == "surfaces":
        from . import surfaces as module  # type: ignore[no-redef]
    else:
        from . import wing as module  # type: ignore[no-redef]
    schema: Mapping[str, Mapping[str, Field]] = module.SCHEMA
    return schema


def _toml(value: Any) -> str:
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return repr(value)


def _comment(note: str, field: Field) -> str:
    if field.default is MISSING:
        given = "required"
    elif field.default is None:
        given = "optional"
    elif isinstance(field.default, float) and math.isinf(field.default):
        given = 'default "inf"'
    else:
        given = f"default {_toml(field.default)}"
    text = allowed(field.check)
    return "; ".join(p for p in (note, text, given) if p)


def template(kind: str) -> str:
    """The starting file of ``kind`` (one of :data:`KINDS`) as TOML text."""
    if kind not in KINDS:
        raise ValueError(f"kind = {kind!r}: must be one of {', '.join(KINDS)}")
    schema = _schema(kind)
    tables = {"section": _SECTION_KIND, "surfaces": _SURFACES_KIND, "wing": _WING_KIND}[kind]
    lines = [f"# A starting {kind} problem file (gearing-opt init {kind}); docs/contract.md describes every key.",
             "# Check it with 'gearing-opt check FILE', solve it with 'gearing-opt solve FILE --out DIR'.", ""]
    for header, entries in tables:
        if header:
            lines += ["", header]
        fields = schema[header.strip("[]")]
        for key, value, note in entries:
            line = f"{key} = {_toml(value)}" if value is not None else f"# {key} = ..."
            comment = _comment(note, fields[key]) if note else ""
            lines.append(f"{line:<32} # {comment}" if comment else line)
    return "\n".join(lines) + "\n"


def write_template(kind: str, path: Path) -> None:
    """Write :func:`template` to ``path``; ``FileExistsError`` when it exists (never overwritten)."""
    with open(path, "x", encoding="utf-8") as fh:
        fh.write(template(kind))
