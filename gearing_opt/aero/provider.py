"""One entry point for derivatives from geometry: ``go.derivatives(...)``.

``method`` chooses where lift and moment derivatives come from (thin-airfoil closed forms, the
Hess-Smith panel method, or NeuralFoil); ``hinge_source`` chooses where the six hinge-moment
coefficients come from (NeuralFoil has none of its own).

``TABLE2_SETTING`` is the panel setting that reproduces the numerical column of the paper's Table 2
(all five values within 3 %, see ``docs/aero.md``): the shear deflection model, the published
(open) NACA 0012 trailing edge and 160 panels. **It is not a converged setting.** With an open
(blunt) trailing edge the Hess-Smith Kutta condition is applied on the two ever-shorter panels at
the base corners, and the open-TE values drift with panel count without a limit (C_l_alpha 6.889,
6.854, 6.837, 6.788, 6.735, 6.677 at 100, 160, 200, 400, 800, 1600 panels); only the closed
(zero-thickness) trailing edge converges. The converged closed-TE shear values, and how far they are
from Table 2, are in ``docs/aero.md``.

``trailing_edge=None`` (the default of :func:`derivatives`) means the method's own default:
``"closed"`` for ``"panel"`` (the only one that converges with panel count), ``"open"`` for
``"neuralfoil"`` (the network is unreliable on a zero-thickness trailing edge); ``"thin-airfoil"``
ignores it. ``DEFAULT_TRAILING_EDGE`` holds that rule.
"""

from __future__ import annotations

import functools

from gearing_opt.aero.cache import cached_derivatives
from gearing_opt.aero.derivatives import HINGE_FIELDS, Derivatives
from gearing_opt.aero.naca import MAX_PANELS, check_panels, parse_naca4
from gearing_opt.aero.panel import panel_derivatives
from gearing_opt.aero.thin_airfoil import check_chord_fraction, thin_airfoil_derivatives
from gearing_opt.options import AERO_HINGE_SOURCES as HINGE_SOURCES
from gearing_opt.options import AERO_METHODS as METHODS
from gearing_opt.options import DEFLECTION_MODELS, TRAILING_EDGES, DeflectionModel, TrailingEdge
from gearing_opt.options import AeroHingeSource as HingeSource
from gearing_opt.options import AeroMethod as Method

__all__ = ["derivatives", "METHODS", "HINGE_SOURCES", "TABLE2_SETTING", "DEFAULT_TRAILING_EDGE", "check_panels"]



#: ``trailing_edge=None`` resolves to this per method (thin-airfoil has no thickness; the entry is
#: only what a panel hinge set computed for it uses).
DEFAULT_TRAILING_EDGE: dict[str, TrailingEdge] = {"panel": "closed", "neuralfoil": "open", "thin-airfoil": "closed"}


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
    method: Method = "panel",
    panels: int = 200,
    deflection_model: DeflectionModel = "rotate",
    trailing_edge: TrailingEdge | None = None,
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
        Surface chord over airfoil chord, each in [0.01, 0.5) [-].
    method : {"panel", "thin-airfoil", "neuralfoil"}
        Source of the lift and moment derivatives (default ``"panel"``).
    panels : int
        Panel count for ``"panel"`` (and for panel hinge moments) [-], even, 20 <= panels <= 2000
        (the problem file's bound; checked for every method).
    deflection_model : {"rotate", "shear"}
        How deflected geometry is made for ``"panel"`` and ``"neuralfoil"``.
    trailing_edge : {"closed", "open"} or None
        NACA trailing edge: zero thickness or the published finite thickness. ``None`` (default)
        means the method's default, :data:`DEFAULT_TRAILING_EDGE`: ``"closed"`` for ``"panel"``,
        ``"open"`` for ``"neuralfoil"``; ``"thin-airfoil"`` ignores it. Panel hinge moments computed
        for another method (``hinge_source="panel"``) use the value given, or ``"closed"`` when None.
        Open-TE panel values depend on the panel count and do not converge (module docstring).
    reynolds : float
        Chord Reynolds number for ``"neuralfoil"`` [-].
    hinge_source : {"thin-airfoil", "panel", "none"}, optional
        Source of the hinge-moment coefficients. Default: the method itself for ``"thin-airfoil"``
        and ``"panel"``, ``"panel"`` for ``"neuralfoil"``. ``"none"`` leaves them NaN.

    Panel and NeuralFoil sets are cached by their inputs and the package version, in memory and on
    disk (:mod:`gearing_opt.aero.cache`: ``GEARING_OPT_CACHE_DIR``, ``GEARING_OPT_CACHE=0``;
    :func:`gearing_opt.aero.cache.clear_derivative_cache`).

    Returns
    -------
    Derivatives
        Slopes [1/rad] with ``source`` = ``method`` and ``hinge_source`` as used. Conventions of
        ``gearing_opt.aero.derivatives`` (beta TE down, gamma LE down, moments nose up about c/4).

    Raises
    ------
    ValueError
        Unknown airfoil code, method, option, chord fraction out of [0.01, 0.5), panel count not an
        even integer in [20, 2000].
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
    if trailing_edge is not None and trailing_edge not in TRAILING_EDGES:
        raise ValueError(f"trailing_edge must be one of {TRAILING_EDGES} or None, got {trailing_edge!r}")
    panels = check_panels(panels, MAX_PANELS)
    parse_naca4(airfoil)  # a bad code is an error whatever the method
    check_chord_fraction("le_chord_fraction", le_chord_fraction)
    check_chord_fraction("te_chord_fraction", te_chord_fraction)

    compute = functools.partial(_compute, airfoil, le_chord_fraction, te_chord_fraction, method, panels,
                                deflection_model, trailing_edge, reynolds, hinge_source)
    if method == "thin-airfoil" and hinge_source in ("thin-airfoil", "none"):
        return compute()
    inputs = {"airfoil": airfoil.lower(), "le_chord_fraction": float(le_chord_fraction),
              "te_chord_fraction": float(te_chord_fraction), "method": method, "panels": panels,
              "deflection_model": deflection_model, "trailing_edge": trailing_edge,
              "reynolds": float(reynolds) if method == "neuralfoil" else None, "hinge_source": hinge_source}
    return cached_derivatives(inputs, compute)


def _compute(airfoil: str, le_chord_fraction: float, te_chord_fraction: float, method: Method, panels: int,
             deflection_model: DeflectionModel, trailing_edge: TrailingEdge | None, reynolds: float,
             hinge_source: HingeSource) -> Derivatives:
    """The set :func:`derivatives` returns, computed (arguments checked there)."""
    def panel() -> Derivatives:
        return panel_derivatives(airfoil, le_chord_fraction, te_chord_fraction, panels, deflection_model,
                                 trailing_edge or DEFAULT_TRAILING_EDGE["panel"])

    if method == "thin-airfoil":
        result = thin_airfoil_derivatives(le_chord_fraction, te_chord_fraction)
    elif method == "panel":
        result = panel()
    else:
        from gearing_opt.aero.neuralfoil_provider import neuralfoil_derivatives

        result = neuralfoil_derivatives(airfoil, le_chord_fraction, te_chord_fraction, reynolds, deflection_model,
                                        trailing_edge or DEFAULT_TRAILING_EDGE["neuralfoil"])

    if hinge_source == result.hinge_source:
        return result
    if hinge_source == "none":
        return result.replace(**{n: float("nan") for n in HINGE_FIELDS}, hinge_source="none")
    if hinge_source == "thin-airfoil":
        return result.with_hinge(thin_airfoil_derivatives(le_chord_fraction, te_chord_fraction))
    return result.with_hinge(panel())  # method is not "panel": its own hinge source would have returned above
