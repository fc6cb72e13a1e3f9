"""Resolve a problem's ``[aero]`` table into the :class:`Derivatives` the model uses.

Lift and moment derivatives come from ``source``; hinge-moment coefficients, where the source has
none (the paper's tables, NeuralFoil), from ``hinge_source``; any derivative key given in
``[aero]`` overrides that one value. ``hinge_source`` unset means the source's own default
(:func:`default_hinge_source`): the panel method at the problem's geometry for panel and the paper's sets
(so hinge moments come from the same kind of theory as the panel lift the paper's numerical
column was computed with, issue 9 item 5); thin-airfoil for thin-airfoil derivatives, tables and NeuralFoil.
Robust scenarios share the hinge coefficients of the nominal set unless a scenario table names its own
(:mod:`gearing_opt.files.scenario_spec`).
"""

from __future__ import annotations

import functools
import itertools
from typing import TYPE_CHECKING

from .derivatives import HINGE_FIELDS, Derivatives
from .paper import PAPER_SOURCES, TABLE2_DERIVATIVES, paper_derivatives, paper_standard_errors

if TYPE_CHECKING:
    from ..files.spec import AeroSpec, Schedule, Section

__all__ = ["resolve_derivatives", "resolve_scenarios", "source_derivatives", "box_scenarios",
           "default_hinge_source", "hinge_source_of"]


def default_hinge_source(source: str) -> str:
    """The hinge source used when ``[aero] hinge_source`` is not given: ``"thin-airfoil"`` for thin-airfoil
    derivatives, tables and NeuralFoil, ``"panel"`` for panel, paper-numerical and paper-experimental."""
    return "panel" if source in ("panel", "paper-numerical", "paper-experimental") else "thin-airfoil"


def hinge_source_of(aero: "AeroSpec") -> str:
    """``aero.hinge_source``, or the source's default where it is None."""
    return aero.hinge_source if aero.hinge_source is not None else default_hinge_source(aero.source)


@functools.lru_cache(maxsize=64)
def _panel_hinge(airfoil: str, le: float, te: float, panels: int, deflection_model: str,
                 trailing_edge: str | None) -> Derivatives:
    """Panel-method hinge coefficients, rounded to :data:`HINGE_DIGITS` significant digits: the panel solve's
    last bits depend on the BLAS thread count (a Dask worker runs with one thread), and results must be
    byte-identical wherever they are computed; the method itself is good to ~1e-3."""
    from .provider import derivatives

    d = derivatives(airfoil=airfoil, le_chord_fraction=le, te_chord_fraction=te, method="panel",
                    panels=panels, deflection_model=deflection_model,  # type: ignore[arg-type]
                    trailing_edge=trailing_edge)  # type: ignore[arg-type]
    return d.replace(**{f: float(f"{getattr(d, f):.{HINGE_DIGITS}g}") for f in HINGE_FIELDS})


#: significant digits kept of panel-method hinge coefficients (see :func:`_panel_hinge`)
HINGE_DIGITS = 10


def _hinge_set(aero: "AeroSpec", section: "Section", hinge_source: str) -> Derivatives:
    if hinge_source == "thin-airfoil":
        from .thin_airfoil import thin_airfoil_derivatives

        return thin_airfoil_derivatives(section.le_chord_fraction, section.te_chord_fraction)
    return _panel_hinge(aero.airfoil, section.le_chord_fraction, section.te_chord_fraction, aero.panels,
                        aero.deflection_model, aero.trailing_edge)


def source_derivatives(source: str, aero: "AeroSpec", section: "Section", hinge_source: str | None = None
                       ) -> Derivatives:
    """The derivative set named ``source`` for this section, hinge coefficients filled from
    ``hinge_source`` (default: the problem's, :func:`hinge_source_of`) where the source has none. No
    overrides applied."""
    hs = hinge_source or hinge_source_of(aero)
    if source in PAPER_SOURCES or source == "table":
        # a table's lift/moment values all come from the [aero] keys (checked at load); hinge ones may too
        base = paper_derivatives(source) if source != "table" else Derivatives(0.0, 0.0, 0.0, 0.0, 0.0, source="table")
        return base.with_hinge(_hinge_set(aero, section, hs), hs)
    from .provider import derivatives

    d = derivatives(airfoil=aero.airfoil, le_chord_fraction=section.le_chord_fraction,
                    te_chord_fraction=section.te_chord_fraction, method=source, panels=aero.panels,  # type: ignore[arg-type]
                    deflection_model=aero.deflection_model, trailing_edge=aero.trailing_edge,
                    reynolds=aero.reynolds)
    if not d.has_hinge:
        d = d.with_hinge(_hinge_set(aero, section, hs), hs)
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
    specs = schedule.scenario_specs
    if specs:
        out = []
        for sp in specs:
            d = source_derivatives(sp.source, aero, section, sp.hinge_source)
            if sp.hinge_source is None:  # the nominal set's hinge coefficients (with the [aero] ch_* overrides)
                d = d.with_hinge(nominal, nominal.hinge_source)
            if sp.ch_overrides:
                d = d.replace(**dict(sp.ch_overrides), hinge_source=f"{d.hinge_source}+overrides")
            out.append((sp.name, d))
        return tuple(out)
    if schedule.scenarios == ("box",):
        assert schedule.box_sigma is not None
        raw = box_scenarios(schedule.box_sigma)
    else:
        raw = tuple((name, source_derivatives(name, aero, section)) for name in schedule.scenarios)
    # lift/moment overrides belong to the nominal set only; hinge ones travel with `nominal`
    return tuple((name, d.with_hinge(nominal, nominal.hinge_source)) for name, d in raw)
