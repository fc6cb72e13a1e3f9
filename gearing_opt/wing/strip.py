"""Strip-theory section loads on the elastic beam, and the quadrature that integrates them.

Each section normal to the elastic axis sees the normal component of the dynamic pressure,
``q_n = q cos^2 Lambda``, and the normal-section incidence of the deformed wing,

    alpha_n(s) = theta(s) - tan(Lambda) w'(s)

(bending slope w' of a swept-back wing lowers the incidence: the classical bending-torsion coupling of
sweep; Bisplinghoff, Ashley & Halfman, *Aeroelasticity* (1955), Sec. 8-3). Per unit length of the
elastic axis, at dynamic pressure q [Pa] and surface deflections delta_j [rad] (chi_j(s) = 1 where
surface j is):

    lift    L'(s) = q cos^2 Lambda  c [ a alpha_n + sum_j chi_j cl_j delta_j ]                      [N/m]
    torque  T'(s) = e L'(s) + q cos^2 Lambda c^2 sum_j chi_j cm_j delta_j    (nose up, about the EA) [N m/m]
    hinge   H'_j(s) = q cos^2 Lambda chi_j c_j^2 [ ch_alpha,j alpha_n + ch_self,j delta_j
                                                  + sum_o chi_o ch_o,j delta_o ]                      [N m/m]

with a = C_l_alpha, C_m = 0 at the quarter chord for the clean section, e = (elastic_axis - 1/4) c,
c_j = f_j c. These are the typical section's loads (``system/section.py``) per unit span; strip theory
ignores the spanwise induced downwash (valid for large aspect ratio; docs/wing.md).

The forms here are per unit q: linear maps of the beam states ``x`` and the deflections ``delta``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .beam import StructuralBeam
from .geometry import WingModel

__all__ = ["SectionForms", "section_forms", "lift_factor", "Quadrature", "quadrature", "GAUSS_POINTS"]

#: Gauss-Legendre points per sub-interval: exact for the polynomial integrands (degree <= 7)
GAUSS_POINTS = 4


@dataclass(frozen=True)
class SectionForms:
    """Section quantities at points ``s`` as linear maps of the beam states and the deflections.

    Attributes (np = number of points, n states, m surfaces)
    ----------
    s : (np,)                 positions along the elastic axis [m]
    alpha_x : (np, n)         alpha_n from the states [rad per state unit]
    chi : (np, m)             1 where surface j covers the point
    lift_x, lift_d : (np, n), (np, m)       L'/q [m per state unit], [m/rad]
    torque_x, torque_d : (np, n), (np, m)   T'/q [m^2 ...]
    hinge_x, hinge_d : (m, np, n), (m, np, m)   H'_j / q [m^2 ...]
    """

    s: np.ndarray
    alpha_x: np.ndarray
    chi: np.ndarray
    lift_x: np.ndarray
    lift_d: np.ndarray
    torque_x: np.ndarray
    torque_d: np.ndarray
    hinge_x: np.ndarray
    hinge_d: np.ndarray


def lift_factor(model: WingModel) -> float:
    """The factor on the section lift slopes (``cl_alpha`` and the surfaces' ``cl``) [-]: 1 for ``lift_slope =
    "2d"``; for "helmbold" Helmbold's lifting-surface slope, as extended to sweep (Diederich; DATCOM 4.1.3.2,
    incompressible), C_L_alpha = 2 pi A / (2 + sqrt(A^2 (1 + tan^2 Lambda) / kappa^2 + 4)), kappa = a / (2 pi),
    over strip theory's a cos(Lambda); A = (2 semi-span)^2 / (2 area), Lambda the EA's sweep. 1 as A -> inf."""
    if model.lift_slope == "2d":
        return 1.0
    g = model.geometry
    ar = 2.0 * g.semi_span**2 / g.area
    kappa = model.cl_alpha / (2.0 * math.pi)
    cla = 2.0 * math.pi * ar / (2.0 + math.sqrt(ar**2 * (1.0 + math.tan(g.sweep) ** 2) / kappa**2 + 4.0))
    return cla / (model.cl_alpha * math.cos(g.sweep))


def section_forms(model: WingModel, beam: StructuralBeam, s: ArrayLike) -> SectionForms:
    """The strip loads per unit q at points ``s`` [m] (module docstring); with ``lift_slope = "helmbold"``
    the lift terms (a alpha_n, cl_j delta_j, not cm or the hinge slopes) times :func:`lift_factor`."""
    sv = np.atleast_1d(np.asarray(s, dtype=float))
    g = model.geometry
    lam = g.sweep
    qn = math.cos(lam) ** 2
    k = lift_factor(model)
    _, wp, th = beam.fields(sv)
    alpha_x = th - math.tan(lam) * wp
    eta = sv / g.length
    chi = np.stack([(eta >= ws.span[0]) & (eta <= ws.span[1]) for ws in model.surfaces], axis=1).astype(float)
    c, e = g.chord(sv), g.offset(sv)
    cl = np.array([ws.surface.cl for ws in model.surfaces])
    cm = np.array([ws.surface.cm for ws in model.surfaces])
    lift_x = (k * qn * c * model.cl_alpha)[:, None] * alpha_x
    lift_d = (k * qn * c)[:, None] * chi * cl
    torque_x = e[:, None] * lift_x
    torque_d = e[:, None] * lift_d + (qn * c**2)[:, None] * chi * cm
    m = len(model.surfaces)
    hinge_x = np.zeros((m, sv.shape[0], alpha_x.shape[1]))
    hinge_d = np.zeros((m, sv.shape[0], m))
    names = model.names
    for j, ws in enumerate(model.surfaces):
        sf = ws.surface
        if not sf.has_hinge:
            continue
        scale = qn * chi[:, j] * (sf.chord_fraction * c) ** 2
        hinge_x[j] = (scale * sf.ch_alpha)[:, None] * alpha_x
        hinge_d[j, :, j] = scale * sf.ch_self
        for other, value in sf.ch_cross.items():
            o = names.index(other)
            hinge_d[j, :, o] += scale * chi[:, o] * value
    return SectionForms(s=sv, alpha_x=alpha_x, chi=chi, lift_x=lift_x, lift_d=lift_d, torque_x=torque_x,
                        torque_d=torque_d, hinge_x=hinge_x, hinge_d=hinge_d)


@dataclass(frozen=True)
class Quadrature:
    """Points and weights along the elastic axis [m], [m]; sub-intervals split at nodes and surface edges."""

    s: np.ndarray
    weight: np.ndarray


def quadrature(model: WingModel) -> Quadrature:
    """Gauss-Legendre quadrature over the beam, split at every node and every surface edge, so that each
    sub-interval sees polynomial shape functions and a constant chi (the integrals are then exact)."""
    length = model.geometry.length
    breaks = np.linspace(0.0, length, model.stations + 1)
    edges = [eta * length for ws in model.surfaces for eta in ws.span]
    cuts = np.unique(np.concatenate([breaks, np.clip(edges, 0.0, length)]))
    cuts = cuts[np.concatenate([[True], np.diff(cuts) > 1e-12 * length])]
    xg, wg = np.polynomial.legendre.leggauss(GAUSS_POINTS)
    a, b = cuts[:-1], cuts[1:]
    s = (0.5 * (a + b))[:, None] + (0.5 * (b - a))[:, None] * xg[None, :]
    w = (0.5 * (b - a))[:, None] * wg[None, :]
    return Quadrature(s=s.ravel(), weight=w.ravel())
