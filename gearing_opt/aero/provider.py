"""One entry point for derivatives from geometry: ``go.derivatives(...)``.

``method`` chooses where lift and moment derivatives come from (thin-airfoil closed forms, the
Hess-Smith panel method, or NeuralFoil); ``hinge_source`` chooses where the six hinge-moment
coefficients come from (NeuralFoil has none of its own).

``TABLE2_SETTING`` is the panel setting that reproduces the numerical column of the paper's Table 2
(all five values within 3 %, see ``docs/aero.md``): the shear deflection model, the published
(open) NACA 0012 trailing edge and 160 panels. Converged panel values differ; see the docs.
"""

from __future__ import annotations

from typing import Literal, TypeGuard

from gearing_opt.aero.derivatives import HINGE_FIELDS, Derivatives
from gearing_opt.aero.naca import TRAILING_EDGES, parse_naca4
from gearing_opt.aero.panel import DEFLECTION_MODELS, panel_derivatives
from gearing_opt.aero.thin_airfoil import check_chord_fraction, thin_airfoil_derivatives

__all__ = ["derivatives", "METHODS", "HINGE_SOURCES", "TABLE2_SETTING"]

Method = Literal["thin-airfoil", "panel", "neuralfoil"]
HingeSource = Literal["thin-airfoil", "panel", "none"]
METHODS: tuple[str, ...] = ("thin-airfoil", "panel", "neuralfoil")
HINGE_SOURCES: tuple[str, ...] = ("thin-airfoil", "panel", "none")


def is_method(value: str) -> TypeGuard[Method]:
    """True when ``value`` names one of :data:`METHODS` (narrows ``str`` to :data:`Method`)."""
    return value in METHODS


TABLE2_SETTING: dict[str, object] = {
    "airfoil": "naca0012",
    "le_chord_fraction": 0.15,
    "te_chord_fraction": 0.20,
    "method": "panel",
    "panels": 160,
    "deflection_model": "shear",
    "trailing_edge": "open",
}


def derivatives(
    airfoil: str = "naca0012",
    le_chord_fraction: float = 0.15,
    te_chord_fraction: float = 0.20,
    method: Method = "thin-airfoil",
    panels: int = 200,
    deflection_model: Literal["rotate", "shear"] = "rotate",
    trailing_edge: Literal["closed", "open"] = "closed",
    reynolds: float = 3.0e5,
    hinge_source: HingeSource | None = None,
) -> Derivatives:
    """The twelve aerodynamic derivatives of a NACA 4-digit section with LE and TE surfaces.

    Parameters
    ----------
    airfoil : str
        NACA 4-digit code, e.g. ``"naca0012"`` (thickness is ignored by ``"thin-airfoil"`` and
        camber does not change its slopes).
    le_chord_fraction, te_chord_fraction : float
        Surface chord over airfoil chord, each in (0, 0.5) [-].
    method : {"thin-airfoil", "panel", "neuralfoil"}
        Source of the lift and moment derivatives.
    panels : int
        Panel count for ``"panel"`` (and for panel hinge moments) [-], even, >= 20.
    deflection_model : {"rotate", "shear"}
        How deflected geometry is made for ``"panel"`` and ``"neuralfoil"``.
    trailing_edge : {"closed", "open"}
        NACA trailing edge: zero thickness or the published finite thickness.
    reynolds : float
        Chord Reynolds number for ``"neuralfoil"`` [-].
    hinge_source : {"thin-airfoil", "panel", "none"}, optional
        Source of the hinge-moment coefficients. Default: the method itself for ``"thin-airfoil"``
        and ``"panel"``, ``"panel"`` for ``"neuralfoil"``. ``"none"`` leaves them NaN.

    Returns
    -------
    Derivatives
        Slopes [1/rad] with ``source`` = ``method`` and ``hinge_source`` as used. Conventions of
        ``gearing_opt.aero.derivatives`` (beta TE down, gamma LE down, moments nose up about c/4).

    Raises
    ------
    ValueError
        Unknown airfoil code, method, option, chord fraction out of (0, 0.5), too few panels.
    ImportError
        ``method="neuralfoil"`` without the optional ``neuralfoil`` package.

    References
    ----------
    Platanitis & Strganac, Table 2; ``docs/aero.md``.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if hinge_source is None:
        hinge_source = "panel" if method == "neuralfoil" else method
    if hinge_source not in HINGE_SOURCES:
        raise ValueError(f"hinge_source must be one of {HINGE_SOURCES}, got {hinge_source!r}")
    if deflection_model not in DEFLECTION_MODELS:
        raise ValueError(f"deflection_model must be one of {DEFLECTION_MODELS}, got {deflection_model!r}")
    if trailing_edge not in TRAILING_EDGES:
        raise ValueError(f"trailing_edge must be one of {TRAILING_EDGES}, got {trailing_edge!r}")
    parse_naca4(airfoil)  # a bad code is an error whatever the method
    check_chord_fraction("le_chord_fraction", le_chord_fraction)
    check_chord_fraction("te_chord_fraction", te_chord_fraction)

    panel_kw = dict(
        airfoil=airfoil,
        le_chord_fraction=le_chord_fraction,
        te_chord_fraction=te_chord_fraction,
        panels=panels,
        deflection_model=deflection_model,
        trailing_edge=trailing_edge,
    )
    panel_set: Derivatives | None = None
    if method == "thin-airfoil":
        result = thin_airfoil_derivatives(le_chord_fraction, te_chord_fraction)
    elif method == "panel":
        panel_set = result = panel_derivatives(**panel_kw)  # type: ignore[arg-type]
    else:
        from gearing_opt.aero.neuralfoil_provider import neuralfoil_derivatives

        result = neuralfoil_derivatives(
            airfoil,
            le_chord_fraction,
            te_chord_fraction,
            reynolds=reynolds,
            deflection_model=deflection_model,
            trailing_edge=trailing_edge,
        )

    if hinge_source == result.hinge_source:
        return result
    if hinge_source == "none":
        return result.replace(**{n: float("nan") for n in HINGE_FIELDS}, hinge_source="none")
    if hinge_source == "thin-airfoil":
        return result.with_hinge(thin_airfoil_derivatives(le_chord_fraction, te_chord_fraction))
    hinge = panel_set if panel_set is not None else panel_derivatives(**panel_kw)  # type: ignore[arg-type]
    return result.with_hinge(hinge)
