"""The linear aeroelastic model of the typical section with compliant LE and TE surfaces (the dynamic engine).

Coordinates ``x = (h, alpha, beta, gamma)``: plunge h [m] **positive UP** (so that the lift L = k_h h of a static
state is positive, as :func:`gearing_opt.static_response` reports ``plunge = L / k_h``), pitch alpha [rad] nose up
about the elastic axis, TE surface beta [rad] TE down, LE surface gamma [rad] LE down (docs/physics.md). A surface is a
degree of freedom when its servo is compliant; with a rigid servo it is prescribed (zero for flutter).

Equations of motion (Lagrange, per the whole span s):

    M x'' + C x' + K x = s 2 rho U^2 b^2 T G(k) T x  (+ servo commands, friction)

- ``M_ij = int phi_i phi_j dm`` for the upward displacement fields phi (``phi_h = 1``, ``phi_alpha = -(x - x_ea)``,
  ``phi_beta = -(x - x_te)`` on the TE surface, ``phi_gamma = +(x - x_le)`` on the LE surface), from the problem's
  ``[inertia]``: ``M_hh = m``, ``M_h,alpha = -S_alpha``, ``M_alpha,alpha = I_alpha``, ``M_h,beta = -S_beta``,
  ``M_alpha,beta = I_beta + (x_te - x_ea) S_beta``, ``M_h,gamma = S_gamma``,
  ``M_alpha,gamma = -(I_gamma + (x_le - x_ea) S_gamma)``, with the surface static moments S positive when the
  surface's centre of gravity lies aft of its hinge (``te_static_moment_kg_m`` / ``le_static_moment_kg_m``; an LE
  surface's is normally negative) and the surfaces' masses counted in m, S_alpha, I_alpha.
- ``K = diag(k_h, k_alpha, k_te, k_le)``, ``C = diag(c_h, c_alpha, c_te, c_le)`` (Table 1's c_h, c_alpha; the
  servo damping ``te_damping_N_m_s``, ``le_damping_N_m_s``, default 0).
- ``T = diag(1/b, 1, 1, 1)`` maps to the nondimensional ``xhat`` of :mod:`.theodorsen`.

Aerodynamics scaled to the section's own derivatives
----------------------------------------------------
The flat-plate engine (:func:`.theodorsen.unsteady_thin_airfoil`) is exact thin-airfoil theory. The problem's
derivative set (panel, paper tables, ...) differs from it; so that the dynamic model agrees with the static one
at zero frequency *exactly*, the aerodynamic matrix is

    G(k) = R + ik B1 + (ik)^2 B2 + C(k) r_p (q_p + ik q1),

- ``r_p = (C_l_alpha / 2, C_l_alpha e/c, f_te^2 C_h_te_alpha, f_le^2 C_h_le_alpha)``: the circulatory (flat-plate
  shaped) load per unit effective incidence, i.e. Theodorsen's circulatory terms scaled by C_l_alpha / 2 pi, with
  the static hinge slopes of the problem in place of the flat plate's;
- ``q_p = (0, 1, C_l_beta / C_l_alpha, C_l_gamma / C_l_alpha)``: the effective incidence Q/U of a deflection from
  the problem's lift derivatives, and ``q1`` the flat plate's rate terms (``b(1/2 - a)`` for pitch, Theodorsen's
  ``T11 / 2 pi`` for the TE surface and its LE analogue);
- ``R = K_static - r_p q_p``: the steady part that is not circulatory (C_m_beta, C_m_gamma and the hinge moments not
  explained by the flat-plate loading), applied without lag, as Theodorsen's non-circulatory stiffness terms are;
- ``B1, B2``: the flat plate's non-circulatory damping and apparent mass, unscaled.

At k = 0 ``G(0) = K_static``, the static model's matrix (rows C_l/2, C_m about the axis, f^2 C_h; docs/physics.md), so the
dynamic model's zero-frequency root is the static divergence. For the thin-airfoil derivative set ``R`` equals the
flat plate's ``B0`` and ``G`` is the exact Theodorsen matrix (tested).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..aero.derivatives import Derivatives
from .theodorsen import DOF_NAMES, UnsteadyThinAirfoil, unsteady_thin_airfoil

if TYPE_CHECKING:
    from ..files.spec import Problem

__all__ = ["DynamicModel", "static_aero_matrix", "dynamic_model", "GRAVITY",
           "mass_matrix_error"]

GRAVITY = 9.80665  # [m/s^2], for the normal loads of Coulomb friction


def static_aero_matrix(d: Derivatives, e_over_c: float, f_te: float, f_le: float) -> np.ndarray:
    """K_static (4, 4): rows (C_l/2, C_m about the elastic axis, f_te^2 C_h_te, f_le^2 C_h_le), columns xhat.

    The h column is zero (a steady plunge produces no load). [-]
    """
    k = np.zeros((4, 4))
    cl = np.array([0.0, d.cl_alpha, d.cl_beta, d.cl_gamma])
    cm = np.array([0.0, d.cm_alpha, d.cm_beta, d.cm_gamma])
    k[0] = 0.5 * cl
    k[1] = e_over_c * cl + cm
    k[2] = f_te**2 * np.array([0.0, d.ch_te_alpha, d.ch_te_beta, d.ch_te_gamma])
    k[3] = f_le**2 * np.array([0.0, d.ch_le_alpha, d.ch_le_beta, d.ch_le_gamma])
    return k


@dataclass(frozen=True)
class DynamicModel:
    """Mass, damping, stiffness and aerodynamic matrices of the section (all four coordinates).

    Attributes
    ----------
    mass, damping, stiffness : ndarray (4, 4)   [kg, kg m, kg m^2 ...], [N s/m ...], [N/m, N m/rad]
    chord, span, air_density, k_alpha : float   [m], [m], [kg/m^3], [N m/rad]
    free : tuple[int, ...]      indices of the degrees of freedom (h, alpha and the compliant surfaces)
    r_p, q_p, q1 : ndarray (4,) circulatory weights (module docstring) [-]
    residual, b1, b2 : ndarray (4, 4)  non-lagged aerodynamic matrices [-]
    plate : UnsteadyThinAirfoil  the flat-plate engine the rate terms come from
    plunge_friction_force, pitch_friction_moment : float   Coulomb limits [N], [N m]
    """

    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    chord: float
    span: float
    air_density: float
    k_alpha: float
    free: tuple[int, ...]
    r_p: np.ndarray
    q_p: np.ndarray
    q1: np.ndarray
    residual: np.ndarray
    b1: np.ndarray
    b2: np.ndarray
    plate: UnsteadyThinAirfoil
    plunge_friction_force: float = 0.0
    pitch_friction_moment: float = 0.0

    @property
    def semichord(self) -> float:
        return 0.5 * self.chord

    @property
    def dof_names(self) -> tuple[str, ...]:
        return tuple(DOF_NAMES[i] for i in self.free)

    def dynamic_pressure(self, lam: float) -> float:
        """q = lambda k_alpha / (S c) [Pa]."""
        return lam * self.k_alpha / (self.span * self.chord**2)

    def velocity(self, lam: float) -> float:
        """U = sqrt(2 q / rho) [m/s]."""
        return math.sqrt(2.0 * self.dynamic_pressure(lam) / self.air_density)

    def lam_from_velocity(self, u: float) -> float:
        return 0.5 * self.air_density * u * u * self.span * self.chord**2 / self.k_alpha

    def aero_scale(self) -> np.ndarray:
        """``s 4 b^2 T (.) T`` as an elementwise (4, 4) factor: dimensional force = q * factor * G [N, N m per unit]."""
        b = self.semichord
        t = np.array([1.0 / b, 1.0, 1.0, 1.0])
        return 4.0 * b * b * self.span * np.outer(t, t)

    def steady_aero(self) -> np.ndarray:
        """G(0) = K_static (4, 4) [-]."""
        return self.residual + np.outer(self.r_p, self.q_p)


def _nan0(v: float) -> float:
    """Unknown hinge coefficients (NaN) of a rigid surface do not enter: 0."""
    return 0.0 if math.isnan(v) else v


def _mass_matrix(problem: "Problem", require_surfaces: bool = True) -> np.ndarray:
    inertia = problem.inertia
    if inertia is None:
        raise ValueError(f"{problem.name}: the dynamic model needs an [inertia] table (masses and inertias)")
    s, act = problem.section, problem.actuators
    c = s.chord
    x_ea = 0.25 * c + s.e_over_c * c  # from the leading edge: e > 0 puts the axis aft of c/4
    x_te = (1.0 - s.te_chord_fraction) * c
    x_le = s.le_chord_fraction * c
    m = np.zeros((4, 4))
    m[0, 0] = inertia.plunge_mass
    m[0, 1] = m[1, 0] = -inertia.static_moment
    m[1, 1] = inertia.pitch_inertia
    for idx, stiff, i_s, s_s, x_h, name, sign in (
            (2, act.te_stiffness, inertia.te_inertia, inertia.te_static_moment, x_te, "te", -1.0),
            (3, act.le_stiffness, inertia.le_inertia, inertia.le_static_moment, x_le, "le", 1.0)):
        if math.isinf(stiff):
            continue
        if i_s is None:
            if not require_surfaces:
                continue
            raise ValueError(f"{problem.name}: the {name.upper()} servo is compliant, so [inertia] "
                             f"{name}_inertia_kg_m2 (the surface's inertia about its hinge) is needed")
        s_h = 0.0 if s_s is None else s_s
        m[idx, idx] = i_s
        m[0, idx] = m[idx, 0] = sign * s_h
        m[1, idx] = m[idx, 1] = sign * (i_s + (x_h - x_ea) * s_h)
    return m


def mass_matrix_error(problem: "Problem") -> str | None:
    """Why the problem's mass matrix (plunge, pitch and the compliant surfaces with an inertia) is not positive
    definite, naming the ``[inertia]`` keys; None when it is (or there is no ``[inertia]``).

    A real body needs ``M`` positive definite (kinetic energy > 0): for pitch-plunge ``I_alpha > S_alpha^2 / m``;
    for a surface also ``I_s > S_s^2 / m_s`` and its coupling terms. The check is Cholesky's.
    """
    if problem.inertia is None:
        return None
    m = _mass_matrix(problem, require_surfaces=False)
    idx = [i for i in range(4) if m[i, i] != 0.0]
    try:
        np.linalg.cholesky(m[np.ix_(idx, idx)])
        return None
    except np.linalg.LinAlgError:
        pass
    i = problem.inertia
    if i.plunge_mass * i.pitch_inertia <= i.static_moment**2:
        return (f"[inertia] pitch_inertia_kg_m2 = {i.pitch_inertia:.6g} must exceed static_moment_kg_m^2 / "
                f"plunge_mass_kg = {i.static_moment**2 / i.plunge_mass:.6g} (the mass matrix is not positive "
                "definite: no real body has these values)")
    keys = [k for k, v in (("te_inertia_kg_m2", i.te_inertia), ("te_static_moment_kg_m", i.te_static_moment),
                           ("le_inertia_kg_m2", i.le_inertia), ("le_static_moment_kg_m", i.le_static_moment))
            if v is not None]
    return (f"[inertia] the mass matrix with the compliant surfaces is not positive definite: "
            f"{', '.join(keys)} are inconsistent with plunge_mass_kg, static_moment_kg_m, pitch_inertia_kg_m2 "
            "(a surface's inertia about its hinge must exceed its static moment^2 over its mass, and the "
            "surfaces' masses are part of the wing's)")


def dynamic_model(problem: "Problem", n_terms: int = 5000, friction_normal_N: float | None = None,
                  pitch_friction_radius_m: float | None = None) -> DynamicModel:
    """Assemble the :class:`DynamicModel` of a problem (needs ``problem.inertia``).

    Parameters
    ----------
    problem : Problem   section, actuators, derivative set and ``[inertia]``
    n_terms : int       cosine-series length of the flat-plate engine
    friction_normal_N : float, optional
        Normal load N of the Coulomb friction [N]: plunge friction force mu_h N, pitch friction moment
        mu_alpha N r. Default: the weight of the plunging mass, m g (an assumption: Table 1 gives mu only).
    pitch_friction_radius_m : float, optional
        Arm r of the pitch friction [m]; default the semichord b (an assumption).
    """
    for name, v in (("friction_normal_N", friction_normal_N), ("pitch_friction_radius_m", pitch_friction_radius_m)):
        if v is not None and not (v >= 0 and math.isfinite(v)):
            raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
    s, act, d = problem.section, problem.actuators, problem.derivatives
    mass = _mass_matrix(problem)
    inertia = problem.inertia
    assert inertia is not None
    free = [0, 1]
    for idx, stiff, name in ((2, act.te_stiffness, "te"), (3, act.le_stiffness, "le")):
        if not math.isinf(stiff):
            hinge = (d.ch_te_alpha, d.ch_te_beta, d.ch_te_gamma) if idx == 2 else \
                (d.ch_le_alpha, d.ch_le_beta, d.ch_le_gamma)
            if any(math.isnan(v) for v in hinge):
                raise ValueError(f"{problem.name}: the {name.upper()} servo is compliant but the derivative set has "
                                 "no hinge-moment coefficients for it")
            free.append(idx)
    kst = np.diag([s.k_h, s.k_alpha, act.te_stiffness if 2 in free else 0.0,
                   act.le_stiffness if 3 in free else 0.0])
    damp = np.diag([inertia.plunge_damping, inertia.pitch_damping, inertia.te_damping if 2 in free else 0.0,
                    inertia.le_damping if 3 in free else 0.0])
    a = 2.0 * s.e_over_c - 0.5
    c_h = 1.0 - 2.0 * s.te_chord_fraction
    d_h = -1.0 + 2.0 * s.le_chord_fraction
    plate = unsteady_thin_airfoil(a, c_h, d_h, n_terms)
    f_te, f_le = s.te_chord_fraction, s.le_chord_fraction
    r_p = np.array([0.5 * d.cl_alpha, s.e_over_c * d.cl_alpha, f_te**2 * _nan0(d.ch_te_alpha),
                    f_le**2 * _nan0(d.ch_le_alpha)])
    q_p = np.array([0.0, 1.0, d.cl_beta / d.cl_alpha, d.cl_gamma / d.cl_alpha])
    dd = dataclasses.replace(d, ch_te_alpha=_nan0(d.ch_te_alpha), ch_te_beta=_nan0(d.ch_te_beta),
                             ch_te_gamma=_nan0(d.ch_te_gamma), ch_le_alpha=_nan0(d.ch_le_alpha),
                             ch_le_beta=_nan0(d.ch_le_beta), ch_le_gamma=_nan0(d.ch_le_gamma))
    kstat = static_aero_matrix(dd, s.e_over_c, f_te, f_le)
    residual = kstat - np.outer(r_p, q_p)
    weight = inertia.plunge_mass * GRAVITY if friction_normal_N is None else friction_normal_N
    radius = 0.5 * s.chord if pitch_friction_radius_m is None else pitch_friction_radius_m
    return DynamicModel(mass=mass, damping=damp, stiffness=kst, chord=s.chord, span=s.span,
                        air_density=s.air_density, k_alpha=s.k_alpha, free=tuple(free), r_p=r_p, q_p=q_p,
                        q1=plate.q1.copy(), residual=residual, b1=plate.b1.copy(), b2=plate.b2.copy(), plate=plate,
                        plunge_friction_force=inertia.plunge_friction * weight,
                        pitch_friction_moment=inertia.pitch_friction * weight * radius)
