"""Viscous lift and moment derivatives from NeuralFoil (optional extra ``neuralfoil``).

The surfaces are deflected by moving the coordinates ourselves (the same ``rotate`` / ``shear``
geometry as the panel method, :func:`gearing_opt.aero.panel.deflect_nodes`) and NeuralFoil is run on
the deflected section. AeroSandbox's ``control_surfaces=`` option is deliberately not used: it is
not a flap model (it ignores LE surfaces and gets the sign of dC_m/d delta wrong). NeuralFoil gives
no hinge moments; ``go.derivatives`` takes those from ``hinge_source``. Derivatives are central
differences with a step of ``step_deg`` (a network output is not smooth on the scale of 1e-3 rad).

References
----------
Sharpe & Hansman, "NeuralFoil: an airfoil aerodynamics analysis tool using physics-informed
machine learning" (2025); Platanitis & Strganac, Table 2.
"""

from __future__ import annotations

import math
from types import ModuleType

import numpy as np

from gearing_opt.aero.derivatives import Derivatives, from_slopes
from gearing_opt.aero.naca import section_nodes
from gearing_opt.aero.panel import central_slopes
from gearing_opt.aero.thin_airfoil import check_chord_fraction
from gearing_opt.options import DEFLECTION_MODELS, DeflectionModel, TrailingEdge

__all__ = ["neuralfoil_derivatives", "selig_coordinates"]


def _import_neuralfoil() -> ModuleType:
    try:
        import neuralfoil  # noqa: PLC0415
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(
            "method='neuralfoil' needs the optional package 'neuralfoil'; install it with "
            "`pip install gearing_opt[neuralfoil]` (or `pip install neuralfoil`)"
        ) from exc
    return neuralfoil


def selig_coordinates(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Clockwise panel nodes (TE lower first) as Selig-ordered ``(N, 2)`` coordinates [chords]."""
    return np.column_stack([x[::-1], y[::-1]])


def neuralfoil_derivatives(
    airfoil: str = "naca0012",
    le_chord_fraction: float = 0.15,
    te_chord_fraction: float = 0.20,
    reynolds: float = 3.0e5,
    deflection_model: DeflectionModel = "rotate",
    trailing_edge: TrailingEdge = "open",
    step_deg: float = 2.0,
    points: int = 200,
    model_size: str = "xlarge",
) -> Derivatives:
    """Lift and moment derivatives from NeuralFoil on deflected coordinates.

    Parameters
    ----------
    airfoil : str
        NACA 4-digit code.
    le_chord_fraction, te_chord_fraction : float
        Surface chords over airfoil chord, in (0, 0.5) [-].
    reynolds : float
        Chord Reynolds number [-], > 0.
    deflection_model : {"rotate", "shear"}
        How the surfaces' coordinates are deflected.
    trailing_edge : {"closed", "open"}
        NACA trailing edge. Default ``"open"`` (the published sections): NeuralFoil is unreliable on
        a zero-thickness trailing edge (going from 0 to 0.25 % c TE thickness moves C_l_beta by
        ~16 %), so ``go.derivatives(method="neuralfoil")`` also defaults to ``"open"``.
    step_deg : float
        Central-difference step [deg], in (0, 5].
    points : int
        Number of coordinate intervals handed to NeuralFoil (even, >= 20).
    model_size : str
        NeuralFoil network size.

    Returns
    -------
    Derivatives
        ``cl_*`` and ``cm_*`` [1/rad] (C_m about c/4), hinge coefficients NaN,
        ``source="neuralfoil"``, ``hinge_source="none"``.

    Raises
    ------
    ImportError
        Without the ``neuralfoil`` package.
    ValueError
        Bad geometry or options.
    """
    e_l = check_chord_fraction("le_chord_fraction", le_chord_fraction)
    e_t = check_chord_fraction("te_chord_fraction", te_chord_fraction)
    if deflection_model not in DEFLECTION_MODELS:
        raise ValueError(f"deflection_model must be one of {DEFLECTION_MODELS}, got {deflection_model!r}")
    if not (isinstance(reynolds, (int, float)) and math.isfinite(reynolds) and reynolds > 0):
        raise ValueError(f"reynolds must be a positive finite number, got {reynolds!r}")
    if not (0.0 < step_deg <= 5.0):
        raise ValueError(f"step_deg must be in (0, 5], got {step_deg!r}")
    nodes = section_nodes(airfoil, points, trailing_edge, le_hinge=e_l, te_hinge=1.0 - e_t)
    nf = _import_neuralfoil()

    def run(x: np.ndarray, y: np.ndarray, signs: tuple[float, ...]) -> dict[str, np.ndarray]:
        out = nf.get_aero_from_coordinates(selig_coordinates(x, y), alpha=np.array([s * step_deg for s in signs]),
                                           Re=float(reynolds), model_size=model_size)
        return {"cl": np.atleast_1d(out["CL"]).astype(float), "cm": np.atleast_1d(out["CM"]).astype(float)}

    return from_slopes(central_slopes(nodes, math.radians(step_deg), deflection_model, run), "neuralfoil", "none")
