"""Robust scenarios as tables: a derivative set, hinge moments and servo stiffness per scenario.

``[schedule] scenarios`` of ``robust-max-lift`` is either a list of derivative-set names, ``"box"``, or a list
of tables (``[[schedule.scenarios]]`` or inline ``{ name = ..., source = ... }``)::

    [[schedule.scenarios]]
    name = "panel-hinge-soft"          # letters, digits, . _ -; distinct
    source = "paper-numerical"         # paper-numerical | paper-experimental | thin-airfoil | panel
    hinge_source = "panel"             # optional: thin-airfoil | panel (default: the problem's)
    ch_le_gamma = 2.2                  # optional ch_* overrides [1/rad]
    te_stiffness_scale = 0.7           # optional, (0, 100]: the problem's stiffness times this
    le_stiffness = 3.0                 # optional absolute stiffness [N m/rad] (not with the scale)
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any, Mapping

from ..options import SECTION_HINGE_SOURCES
from ..options import SECTION_SCENARIO_SOURCES as SCENARIO_SOURCES
from .schema import fmt_value

__all__ = ["ScenarioSpec", "parse_scenario_table", "SCENARIO_SOURCES", "SCENARIO_KEYS"]

_CH = ("ch_te_alpha", "ch_te_beta", "ch_te_gamma", "ch_le_alpha", "ch_le_beta", "ch_le_gamma")
SCENARIO_KEYS = ("name", "source", "hinge_source", *_CH, "te_stiffness_scale", "le_stiffness_scale",
                 "te_stiffness", "le_stiffness")


@dataclass(frozen=True)
class ScenarioSpec:
    """One robust scenario.

    Parameters
    ----------
    name : str
    source : str                      derivative set (:data:`SCENARIO_SOURCES`)
    hinge_source : str or None        None: the problem's hinge coefficients
    ch_overrides : mapping            hinge coefficients [1/rad] replacing the set's
    te_stiffness_scale, le_stiffness_scale : float or None    [-] on the problem's stiffness
    te_stiffness, le_stiffness : float or None                [N m/rad], inf = rigid
    """

    name: str
    source: str
    hinge_source: str | None = None
    ch_overrides: Mapping[str, float] = field(default_factory=dict)
    te_stiffness_scale: float | None = None
    le_stiffness_scale: float | None = None
    te_stiffness: float | None = None
    le_stiffness: float | None = None

    def to_table(self) -> dict[str, Any]:
        """The ``[[schedule.scenarios]]`` table this scenario was read from (``parse_scenario_table``'s
        inverse; keys left unset are omitted)."""
        out: dict[str, Any] = {"name": self.name, "source": self.source}
        if self.hinge_source is not None:
            out["hinge_source"] = self.hinge_source
        out.update(dict(self.ch_overrides))
        for key in ("te_stiffness_scale", "le_stiffness_scale", "te_stiffness", "le_stiffness"):
            value = getattr(self, key)
            if value is not None:
                out[key] = value
        return out

    def stiffness(self, te_base: float, le_base: float) -> tuple[float, float]:
        """(TE, LE) servo stiffness [N m/rad] of this scenario from the problem's (a scale of an infinite
        stiffness stays rigid)."""
        te = te_base if self.te_stiffness is None else self.te_stiffness
        le = le_base if self.le_stiffness is None else self.le_stiffness
        if self.te_stiffness_scale is not None and math.isfinite(te):
            te = te * self.te_stiffness_scale
        if self.le_stiffness_scale is not None and math.isfinite(le):
            le = le * self.le_stiffness_scale
        return te, le


def _real(v: Any, lo: float, hi: float, what: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)) \
            or not lo < float(v) <= hi:
        raise ValueError(f"{what} = {fmt_value(v)}: must be a number in ({lo:g}, {hi:g}]")
    return float(v)


def parse_scenario_table(k: int, t: Mapping[str, Any]) -> ScenarioSpec:
    """One ``[[schedule.scenarios]]`` table (entry ``k``, from 1); ValueError naming the bad key and value."""
    for key in t:
        if key not in SCENARIO_KEYS:
            raise ValueError(f"entry {k}: unknown key '{key}' (valid: {', '.join(SCENARIO_KEYS)})")
    name = t.get("name")
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9._@+-]*", name):
        raise ValueError(f"entry {k}: name = {fmt_value(name)}: must be letters, digits, '.', '_', '-'")
    src = t.get("source")
    if src not in SCENARIO_SOURCES:
        raise ValueError(f"entry {k} ({name}): source = {fmt_value(src)}: must be one of {', '.join(SCENARIO_SOURCES)}")
    hs = t.get("hinge_source")
    if hs is not None and hs not in SECTION_HINGE_SOURCES:
        raise ValueError(f"entry {k} ({name}): hinge_source = {fmt_value(hs)}: must be one of {', '.join(SECTION_HINGE_SOURCES)}")
    ch = {c: _real(t[c], -100.0, 100.0, f"entry {k} ({name}): {c}") for c in _CH if c in t}
    vals: dict[str, float | None] = {}
    for s in ("te", "le"):
        scale, absolute = t.get(f"{s}_stiffness_scale"), t.get(f"{s}_stiffness")
        if scale is not None and absolute is not None:
            raise ValueError(f"entry {k} ({name}): give {s}_stiffness_scale or {s}_stiffness, not both")
        vals[f"{s}_stiffness_scale"] = None if scale is None else _real(scale, 0.0, 100.0,
                                                                        f"entry {k} ({name}): {s}_stiffness_scale")
        if absolute is not None and not (isinstance(absolute, float) and math.isinf(absolute) and absolute > 0):
            absolute = _real(absolute, 0.0, 1e9, f"entry {k} ({name}): {s}_stiffness")
        vals[f"{s}_stiffness"] = absolute
    return ScenarioSpec(name=name, source=src, hinge_source=hs, ch_overrides=ch,
                        te_stiffness_scale=vals["te_stiffness_scale"], le_stiffness_scale=vals["le_stiffness_scale"],
                        te_stiffness=vals["te_stiffness"], le_stiffness=vals["le_stiffness"])
