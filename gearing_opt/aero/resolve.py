"""Resolve a problem's ``[aero]`` table into the :class:`Derivatives` the model uses.

Lift and moment derivatives come from ``source``; hinge-moment coefficients, where the source has
none (the paper's tables, NeuralFoil), from ``hinge_source``; any derivative key given in
``[aero]`` overrides that one value. Robust scenarios share the hinge coefficients of the nominal set.
"""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING

from .derivatives import HINGE_FIELDS, Derivatives
from .paper import PAPER_SOURCES, TABLE2_DERIVATIVES, paper_derivatives, paper_standard_errors

if TYPE_CHECKING:
    from ..problem import AeroSpec, Schedule, Section

__all__ = ["resolve_derivatives", "resolve_scenarios", "source_derivatives", "box_scenarios"]


def _hinge_set(aero: "AeroSpec", section: "Section") -> Derivatives:
    if aero.hinge_source == "thin-airfoil":
        from .thin_airfoil import thin_airfoil_derivatives

        return thin_airfoil_derivatives(section.le_chord_fraction, section.te_chord_fraction)
    from .provider import derivatives

    return derivatives(airfoil=aero.airfoil, le_chord_fraction=section.le_chord_fraction,
                       te_chord_fraction=section.te_chord_fraction, method=aero.hinge_source,
                       panels=aero.panels, deflection_model=aero.deflection_model,
                       trailing_edge=aero.trailing_edge)


def source_derivatives(source: str, aero: "AeroSpec", section: "Section") -> Derivatives:
    """The derivative set named ``source`` for this section, hinge coefficients filled from
    ``hinge_source`` where the source has none. No overrides applied."""
    if source in PAPER_SOURCES:
        return paper_derivatives(source).with_hinge(_hinge_set(aero, section), aero.hinge_source)
    if source == "table":
        # every lift/moment value comes from the [aero] keys (checked at load); hinge ones may too
        base = Derivatives(cl_alpha=0.0, cl_beta=0.0, cm_beta=0.0, cl_gamma=0.0, cm_gamma=0.0, source="table")
        return base.with_hinge(_hinge_set(aero, section), aero.hinge_source)
    from .provider import METHODS, derivatives, is_method

    if not is_method(source):
        raise ValueError(f"method must be one of {METHODS}, got {source!r}")
    d = derivatives(airfoil=aero.airfoil, le_chord_fraction=section.le_chord_fraction,
                    te_chord_fraction=section.te_chord_fraction, method=source, panels=aero.panels,
                    deflection_model=aero.deflection_model, trailing_edge=aero.trailing_edge,
                    reynolds=aero.reynolds)
    if not d.has_hinge:
        d = d.with_hinge(_hinge_set(aero, section), aero.hinge_source)
    return d


def _apply_overrides(d: Derivatives, overrides: dict[str, float], source: str) -> Derivatives:
    if not overrides:
        return d
    changes: dict[str, float | str] = dict(overrides)
    if source != "table" and any(k not in HINGE_FIELDS for k in overrides):
        changes["source"] = f"{d.source}+overrides"
    if any(k in HINGE_FIELDS for k in overrides):
        changes["hinge_source"] = f"{d.hinge_source}+overrides" if source != "table" else "table"
    return d.replace(**changes)


def resolve_derivatives(aero: "AeroSpec", section: "Section") -> Derivatives:
    """The problem's nominal derivative set (source, hinge_source and overrides applied)."""
    d = source_derivatives(aero.source, aero, section)
    return _apply_overrides(d, dict(aero.overrides), aero.source)


def box_scenarios(sigma: float) -> tuple[tuple[str, Derivatives], ...]:
    """The 2^5 vertices of +/- ``sigma`` standard errors around Table 2's experimental column.

    Names read ``box`` plus one sign per derivative in the order cl_alpha, cl_beta, cm_beta,
    cl_gamma, cm_gamma, e.g. ``box+-+--``. Hinge coefficients are NaN (the caller shares its own).
    """
    centre = paper_derivatives("paper-experimental")
    se = paper_standard_errors().std_error
    out = []
    for signs in itertools.product((1.0, -1.0), repeat=len(TABLE2_DERIVATIVES)):
        values = {n: getattr(centre, n) + s * sigma * se[n] for n, s in zip(TABLE2_DERIVATIVES, signs)}
        name = "box" + "".join("+" if s > 0 else "-" for s in signs)
        out.append((name, centre.replace(**values, source=f"paper-experimental {name} ({sigma:g} sigma)")))
    return tuple(out)


def resolve_scenarios(schedule: "Schedule", aero: "AeroSpec", section: "Section",
                      nominal: Derivatives) -> tuple[tuple[str, Derivatives], ...]:
    """Scenario derivative sets of robust-max-lift; each carries the nominal hinge coefficients."""
    if schedule.scenarios == ("box",):
        assert schedule.box_sigma is not None
        raw = box_scenarios(schedule.box_sigma)
    else:
        raw = tuple((name, source_derivatives(name, aero, section)) for name in schedule.scenarios)
    # lift/moment overrides belong to the nominal set only; hinge ones travel with `nominal`
    return tuple((name, d.with_hinge(nominal, nominal.hinge_source)) for name, d in raw)
