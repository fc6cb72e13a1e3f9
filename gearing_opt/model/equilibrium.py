"""Static equilibrium of the typical section with compliant LE and TE actuators (the engine).

Unknowns ``x = (alpha, beta, gamma)`` (pitch and the two *actual* deflections [rad]); inputs
``u = (beta_cmd, gamma_cmd)`` (servo commands [rad]). With ``lambda = q S c / k_alpha`` the three
equations, divided through by ``k_alpha`` or the servo stiffness, read

    pitch:  alpha - lambda [ (e/c) C_L + C_m ]                              = 0
    TE:     beta  - kappa_te (Ch_te_alpha alpha + Ch_te_beta beta + Ch_te_gamma gamma) = beta_cmd
    LE:     gamma - kappa_le (Ch_le_alpha alpha + Ch_le_beta beta + Ch_le_gamma gamma) = gamma_cmd

with ``kappa = q s c_f^2 / k_s = lambda f^2 k_alpha / k_s`` (0 for a rigid servo), from
``beta = beta_cmd + H_te / k_te`` and ``H = q s c_f^2 C_h`` (docs/physics.md, "Actuator compliance").
The paper's rigid case (its Eqs. 1-2 and 10) is ``kappa = 0``.

:func:`residual` is the one definition of these equations. It is elementwise, takes the math
module (numpy or casadi), and serves the CasADi optimiser directly. For the linear lift model
the system is affine, ``A(lambda) x = B u``; :func:`system_matrices` reads ``A`` and ``B`` off
:func:`residual` by evaluating it on unit vectors, so the numpy solve uses the same formula.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..aero.derivatives import Derivatives
from .conversions import check_lambda
from .lift_models import LiftModel, LinearLift

if TYPE_CHECKING:
    from ..files.spec import Problem

__all__ = ["SectionModel", "residual", "system_matrices", "solve_response", "divergence_eigen_lambda",
           "check_lambda"]


@dataclass(frozen=True)
class SectionModel:
    """Everything the equilibrium needs, in SI units.

    Parameters
    ----------
    d : Derivatives          the derivative set [1/rad]
    e_over_c : float         [-], positive with the aerodynamic centre ahead of the elastic axis
    chord, span : float      [m]
    k_alpha : float          [N m/rad]
    k_h : float              [N/m]
    le_chord_fraction, te_chord_fraction : float  [-]
    te_stiffness, le_stiffness : float  servo stiffness at the surface [N m/rad], inf = rigid
    lift_model : LiftModel or None      None = linear (Eqs. 2a, 2b)
    """

    d: Derivatives
    e_over_c: float
    chord: float
    span: float
    k_alpha: float
    k_h: float
    le_chord_fraction: float
    te_chord_fraction: float
    te_stiffness: float = math.inf
    le_stiffness: float = math.inf
    lift_model: LiftModel | None = None

    @classmethod
    def from_problem(cls, problem: "Problem", derivatives: Derivatives | None = None,
                     lift_model: LiftModel | None = None, *, rigid: bool = False) -> "SectionModel":
        """The model of a problem (optionally with another derivative set, or rigid servos)."""
        s, a = problem.section, problem.actuators
        return cls(d=derivatives or problem.derivatives, e_over_c=s.e_over_c, chord=s.chord, span=s.span,
                   k_alpha=s.k_alpha, k_h=s.k_h, le_chord_fraction=s.le_chord_fraction,
                   te_chord_fraction=s.te_chord_fraction,
                   te_stiffness=math.inf if rigid else a.te_stiffness,
                   le_stiffness=math.inf if rigid else a.le_stiffness, lift_model=lift_model)

    @property
    def area(self) -> float:
        return self.chord * self.span

    @property
    def lift(self) -> LiftModel:
        return self.lift_model if self.lift_model is not None else LinearLift(self.d)

    @property
    def rigid(self) -> bool:
        return math.isinf(self.te_stiffness) and math.isinf(self.le_stiffness)

    def compliance(self) -> tuple[float, float]:
        """(rho_te, rho_le) with kappa = lambda rho: rho = f^2 k_alpha / k_s [-] (0 when rigid)."""
        rte = 0.0 if math.isinf(self.te_stiffness) else self.te_chord_fraction**2 * self.k_alpha / self.te_stiffness
        rle = 0.0 if math.isinf(self.le_stiffness) else self.le_chord_fraction**2 * self.k_alpha / self.le_stiffness
        return rte, rle

    def dynamic_pressure(self, lam: Any) -> Any:
        """q = lambda k_alpha / (S c) [Pa]."""
        return lam * (self.k_alpha / (self.area * self.chord))

    def hinge_coefficient_te(self, alpha: Any, beta: Any, gamma: Any) -> Any:
        """C_h of the TE surface [-] (on q s c_te^2)."""
        d = self.d
        return d.ch_te_alpha * alpha + d.ch_te_beta * beta + d.ch_te_gamma * gamma

    def hinge_coefficient_le(self, alpha: Any, beta: Any, gamma: Any) -> Any:
        """C_h of the LE surface [-] (on q s c_le^2)."""
        d = self.d
        return d.ch_le_alpha * alpha + d.ch_le_beta * beta + d.ch_le_gamma * gamma

    def hinge_scale_te(self, lam: Any) -> Any:
        """q s c_te^2 [N m] at lambda."""
        return self.dynamic_pressure(lam) * self.span * (self.te_chord_fraction * self.chord) ** 2

    def hinge_scale_le(self, lam: Any) -> Any:
        """q s c_le^2 [N m] at lambda."""
        return self.dynamic_pressure(lam) * self.span * (self.le_chord_fraction * self.chord) ** 2


def residual(m: SectionModel, lam: Any, x: tuple[Any, Any, Any], u: tuple[Any, Any], xp: Any = np) -> tuple[Any, Any, Any]:
    """The three equilibrium residuals (pitch, TE, LE) [rad]; zero at equilibrium.

    Elementwise in numpy arrays or CasADi symbols (``xp`` = ``numpy`` or ``casadi``).
    """
    alpha, beta, gamma = x
    beta_cmd, gamma_cmd = u
    lift = m.lift
    cl = lift.cl(alpha, beta, gamma, xp)
    cm = lift.cm(alpha, beta, gamma, xp)
    r_pitch = alpha - lam * (m.e_over_c * cl + cm)
    rte, rle = m.compliance()
    r_te = beta - beta_cmd
    r_le = gamma - gamma_cmd
    if rte:
        r_te = r_te - lam * rte * m.hinge_coefficient_te(alpha, beta, gamma)
    if rle:
        r_le = r_le - lam * rle * m.hinge_coefficient_le(alpha, beta, gamma)
    return r_pitch, r_te, r_le


def system_matrices(m: SectionModel, lam: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """``A`` (..., 3, 3) and ``B`` (..., 3, 2) with ``A x = B u`` (linear lift model only).

    Read off :func:`residual` on unit vectors: column j of A is R(e_j, 0) - R(0, 0), column k
    of B is -(R(0, e_k) - R(0, 0)).
    """
    if not m.lift.linear:
        raise ValueError("system_matrices needs the linear lift model")
    lam = np.asarray(lam, dtype=float)
    zero = np.zeros_like(lam)
    one = np.ones_like(lam)

    def col(x: tuple[Any, Any, Any], u: tuple[Any, Any]) -> np.ndarray:
        r0 = residual(m, lam, (zero, zero, zero), (zero, zero))
        r1 = residual(m, lam, x, u)
        return np.stack([np.broadcast_to(b - a, lam.shape) for a, b in zip(r0, r1)], axis=-1)

    a = np.stack([col((one, zero, zero), (zero, zero)), col((zero, one, zero), (zero, zero)),
                  col((zero, zero, one), (zero, zero))], axis=-1)
    b = -np.stack([col((zero, zero, zero), (one, zero)), col((zero, zero, zero), (zero, one))], axis=-1)
    return a, b


def solve_response(m: SectionModel, lam: ArrayLike, beta_cmd: ArrayLike, gamma_cmd: ArrayLike) -> np.ndarray:
    """Actual ``(alpha, beta, gamma)`` [rad] stacked on the last axis, for commands [rad].

    Broadcasts ``lam``, ``beta_cmd`` and ``gamma_cmd``. Raises ``ValueError`` where the system is
    singular (the compliant system's divergence pressure).
    """
    lam, bc, gc = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (lam, beta_cmd, gamma_cmd)))
    check_lambda(lam)
    a, b = system_matrices(m, lam)
    u = np.stack([bc, gc], axis=-1)[..., None]
    rhs = (b @ u)[..., 0]
    det = np.linalg.det(a)
    scale = np.max(np.abs(a), axis=(-2, -1)) ** 3
    if np.any(np.abs(det) <= 1e-13 * scale):
        bad = lam[np.abs(det) <= 1e-13 * scale]
        raise ValueError(f"the static system is singular at lambda = {bad.flat[0]:.6g}: at the compliant "
                         "section's divergence pressure, or too ill-conditioned to solve (no static equilibrium)")
    return np.linalg.solve(a, rhs[..., None])[..., 0]


def divergence_eigen_lambda(m: SectionModel) -> float:
    """Smallest lambda > 0 where ``A(lambda) = I - lambda M`` is singular, else inf.

    A is affine in lambda, ``A = I - lambda M``; det A = 0 exactly where 1/lambda is a real
    eigenvalue of M, so the divergence lambda is 1 / (largest positive real eigenvalue of M).
    """
    a0, _ = system_matrices(m, np.asarray(0.0))
    a1, _ = system_matrices(m, np.asarray(1.0))
    mm = a0 - a1  # M = A(0) - A(1), with A(0) = I
    eig = np.linalg.eigvals(mm)
    real = eig[np.abs(eig.imag) <= 1e-12 * max(1.0, float(np.max(np.abs(eig))))].real
    pos = real[real > 1e-14]
    return float(1.0 / pos.max()) if pos.size else math.inf
