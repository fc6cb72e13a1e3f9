"""The static response and what follows from it: linear maps from commands to every output,
observed gearing, pre-compensation, control derivatives, L_beta and the compliant divergence.

All angles in [rad], forces [N], moments [N m]. Every function solves the equilibrium of
:mod:`gearing_opt.model.equilibrium`; none re-derives it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from .equilibrium import SectionModel, divergence_eigen_lambda, solve_response, system_matrices

if TYPE_CHECKING:
    from ..files.spec import Problem

#: the largest surface deflection or servo command the static model accepts, pi/2 rad (90 deg): a
#: surface turned further is no longer a flap of the section (and a value in degrees passed by mistake,
#: 5.0 for 5 deg, is refused instead of being taken as 286 deg)
MAX_DEFLECTION = float(np.pi / 2)

__all__ = [
    "StaticResponse",
    "LinearMaps",
    "MAX_DEFLECTION",
    "check_deflection",
    "bounded_static_response",
    "static_response",
    "response_from_model",
    "response_from_state",
    "linear_maps",
    "observed_gearing",
    "commands_for_gearing",
    "control_derivatives",
    "control_power",
    "lambda_divergence_effective",
]


@dataclass(frozen=True)
class StaticResponse:
    """Static response at given commands (arrays broadcast over the inputs).

    Attributes
    ----------
    lam : nondimensional dynamic pressure [-]
    q : dynamic pressure [Pa]
    alpha, beta, gamma : pitch and actual TE, LE deflections [rad]
    beta_cmd, gamma_cmd : servo commands [rad]
    cl : section lift coefficient [-]
    lift : L = q S C_L [N]
    plunge : h = L / k_h [m]
    te_hinge_moment, le_hinge_moment : H = q s c_f^2 C_h [N m], positive aiding positive deflection
    """

    lam: np.ndarray
    q: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    beta_cmd: np.ndarray
    gamma_cmd: np.ndarray
    cl: np.ndarray
    lift: np.ndarray
    plunge: np.ndarray
    te_hinge_moment: np.ndarray
    le_hinge_moment: np.ndarray

    @property
    def le_incidence(self) -> np.ndarray:
        """Local incidence of the LE surface, alpha - gamma [rad]."""
        return self.alpha - self.gamma


def response_from_model(m: SectionModel, lam: ArrayLike, beta_cmd: ArrayLike, gamma_cmd: ArrayLike) -> StaticResponse:
    """:class:`StaticResponse` of a :class:`SectionModel` (linear lift model)."""
    lam, bc, gc = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (lam, beta_cmd, gamma_cmd)))
    x = solve_response(m, lam, bc, gc)
    return response_from_state(m, lam, x[..., 0], x[..., 1], x[..., 2], bc, gc)


def response_from_state(m: SectionModel, lam: np.ndarray, alpha: np.ndarray, beta: np.ndarray, gamma: np.ndarray,
                        bc: np.ndarray, gc: np.ndarray) -> StaticResponse:
    """The :class:`StaticResponse` of given states (alpha and the actual deflections [rad]) and commands [rad]:
    q, C_L (the model's lift model, linear or not), lift, plunge and hinge moments. No equilibrium is solved:
    the caller's states are used as they are (the optimisers' own equilibria, the unit responses of
    :func:`linear_maps`)."""
    q = m.dynamic_pressure(lam)
    cl = m.lift.cl(alpha, beta, gamma, np)
    lift = q * m.area * cl
    return StaticResponse(
        lam=lam, q=q, alpha=alpha, beta=beta, gamma=gamma, beta_cmd=bc, gamma_cmd=gc, cl=cl, lift=lift,
        plunge=lift / m.k_h,
        te_hinge_moment=m.hinge_scale_te(lam) * m.hinge_coefficient_te(alpha, beta, gamma),
        le_hinge_moment=m.hinge_scale_le(lam) * m.hinge_coefficient_le(alpha, beta, gamma),
    )


def check_deflection(name: str, value: ArrayLike) -> np.ndarray:
    """``value`` as a float array; ValueError unless every entry is finite with |value| <= pi/2 [rad]."""
    arr = np.asarray(value, dtype=float)
    bad = ~np.isfinite(arr) | (np.abs(arr) > MAX_DEFLECTION)
    if np.any(bad):
        x = float(arr[bad].flat[0])
        raise ValueError(f"{name} = {x:g} rad ({np.degrees(x):.4g} deg): must be finite with |{name}| <= pi/2 rad "
                         "(90 deg); angles are in radians (np.radians converts degrees)")
    return arr


def bounded_static_response(problem: "Problem", lam: ArrayLike, beta_cmd: ArrayLike,
                            gamma_cmd: ArrayLike) -> StaticResponse:
    """Solve the compliant static equilibrium of a problem for servo commands [rad] (``go.static_response``).

    Parameters
    ----------
    problem : Problem
    lam : array_like      lambda = q S c / k_alpha [-]
    beta_cmd, gamma_cmd : array_like  TE and LE servo commands [rad] (TE down, LE down positive),
                          each with |delta| <= pi/2 rad (:data:`MAX_DEFLECTION`)

    Returns
    -------
    StaticResponse
        alpha, actual beta and gamma, C_L, lift, plunge h = L / k_h and both hinge moments. Beyond the
        (compliant) divergence pressure the equilibrium still exists but is statically unstable: compare
        ``lam`` with :func:`lambda_divergence_effective`.

    Raises
    ------
    ValueError
        lambda < 0 or at divergence; a command that is not finite or beyond pi/2 rad (90 deg: no flap
        turns further, and 5.0 meant as 5 deg would be 286 deg).

    References
    ----------
    Paper Eqs. (1)-(2); actuator compliance as in docs/physics.md.
    """
    check_deflection("beta_cmd", beta_cmd)
    check_deflection("gamma_cmd", gamma_cmd)
    return static_response(problem, lam, beta_cmd, gamma_cmd)


def static_response(problem: "Problem", lam: ArrayLike, beta_cmd: ArrayLike, gamma_cmd: ArrayLike) -> StaticResponse:
    """The linear model's response at any command scale (no bound on the commands), for the optimisers'
    unit responses. The public ``go.static_response`` is :func:`bounded_static_response`, which refuses
    commands beyond pi/2 rad. Parameters, returns and references as there.
    """
    return response_from_model(SectionModel.from_problem(problem), lam, beta_cmd, gamma_cmd)


@dataclass(frozen=True)
class LinearMaps:
    """Each output as ``coef @ (beta_cmd, gamma_cmd)``; every array has shape (n, 2).

    Units: angles [rad per rad], cl [1/rad], lift [N/rad], hinge moments [N m/rad].
    """

    lam: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    cl: np.ndarray
    lift: np.ndarray
    te_hinge_moment: np.ndarray
    le_hinge_moment: np.ndarray

    @property
    def le_incidence(self) -> np.ndarray:
        return self.alpha - self.gamma

    @property
    def beta_cmd(self) -> np.ndarray:
        return np.broadcast_to(np.array([1.0, 0.0]), self.alpha.shape)

    @property
    def gamma_cmd(self) -> np.ndarray:
        return np.broadcast_to(np.array([0.0, 1.0]), self.alpha.shape)


def linear_maps(m: SectionModel, lam: ArrayLike) -> LinearMaps:
    """The linear maps from commands to outputs at each lambda (1-D), for the optimisers."""
    lam = np.atleast_1d(np.asarray(lam, dtype=float))
    a, b = system_matrices(m, lam)
    g = np.linalg.solve(a, b)  # (n, 3, 2): x = G u
    # outputs are linear in x, so each is the same formula applied to the rows of G
    r = response_from_state(m, lam[:, None], g[:, 0, :], g[:, 1, :], g[:, 2, :], 0.0 * g[:, 0, :], 0.0 * g[:, 0, :])
    return LinearMaps(lam=lam, alpha=r.alpha, beta=r.beta, gamma=r.gamma, cl=r.cl, lift=r.lift,
                      te_hinge_moment=r.te_hinge_moment, le_hinge_moment=r.le_hinge_moment)


def observed_gearing(problem: "Problem", lam: ArrayLike, r_commanded: float, beta_cmd: float = np.radians(5.0)) -> np.ndarray:
    """Observed gearing gamma/beta of the actual deflections when r is commanded (paper Fig. 8).

    ``beta_cmd`` [rad] sets the scale only (the response is linear).
    """
    resp = response_from_model(SectionModel.from_problem(problem), lam, beta_cmd, r_commanded * beta_cmd)
    return resp.gamma / resp.beta


def commands_for_gearing(problem: "Problem", lam: ArrayLike, beta: ArrayLike, r_target: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Servo commands (beta_cmd, gamma_cmd) [rad] giving actual beta [rad] and actual gamma = r beta.

    Pre-compensation: with the actual deflections fixed, the pitch row gives alpha and the two
    actuator rows give the commands (``B`` is the identity on those rows).
    """
    m = SectionModel.from_problem(problem)
    lam, beta, r = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (lam, beta, r_target)))
    a, _ = system_matrices(m, lam)
    gamma = r * beta
    alpha = -(a[..., 0, 1] * beta + a[..., 0, 2] * gamma) / a[..., 0, 0]
    x = np.stack([alpha, beta, gamma], axis=-1)
    u = np.einsum("...ij,...j->...i", a, x)
    return u[..., 1], u[..., 2]


def control_derivatives(problem: "Problem", lam: ArrayLike, *, wrt: str = "actual") -> tuple[np.ndarray, np.ndarray]:
    """The flexible wing's dC_L/dbeta and dC_L/dgamma [1/rad] at lambda.

    ``wrt="actual"``: per unit actual deflection (pitch free, deflections held, e.g. by a stiff
    servo loop); ``wrt="command"``: per unit servo command, compliance included.
    """
    if wrt not in ("actual", "command"):
        raise ValueError(f"wrt must be 'actual' or 'command', got {wrt!r}")
    maps = linear_maps(SectionModel.from_problem(problem, rigid=wrt == "actual"), lam)
    return maps.cl[:, 0], maps.cl[:, 1]


def control_power(problem: "Problem", lam: ArrayLike, r: ArrayLike) -> np.ndarray:
    """L_beta = dL/dbeta at fixed actual gearing r [N/rad] (rigid servos; paper Fig. 3 plots N/deg).

    Equals q S (C_l_beta + r C_l_gamma) L_eff.
    """
    m = SectionModel.from_problem(problem, rigid=True)
    lam, r = np.broadcast_arrays(np.asarray(lam, float), np.asarray(r, float))
    return response_from_model(m, lam, 1.0, r).lift


def lambda_divergence_effective(problem: "Problem") -> float:
    """Divergence lambda of the compliant system (smallest lambda > 0 with a singular system), or inf."""
    return divergence_eigen_lambda(SectionModel.from_problem(problem))
