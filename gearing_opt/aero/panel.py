"""Hess-Smith panel method and the derivative set it gives for a section with two surfaces.

Method (Hess & Smith 1967; Moran, *An Introduction to Theoretical and Computational Aerodynamics*,
Sec. 4.4): ``N`` straight panels, each with a constant source density ``q_j``, and one vortex density
``g`` common to all panels. Flow tangency at the ``N`` panel midpoints plus the Kutta condition
(equal tangential speed on the first and last panel) give ``N + 1`` linear equations. Influence
coefficients, with ``r`` the distances from a control point to a panel's end nodes and ``b`` the
(signed) angle that panel subtends there (``b_ii = pi``):

    A_ij = [sin(t_i - t_j) ln(r_ij+1 / r_ij) + cos(t_i - t_j) b_ij] / 2 pi   (normal, source)
    B_ij = [sin(t_i - t_j) b_ij - cos(t_i - t_j) ln(r_ij+1 / r_ij)] / 2 pi   (tangential, source)

and the vortex gives ``-B`` normal and ``A`` tangential. The solution is linear in the free-stream
components, so one LU factorisation serves every incidence. ``C_p = 1 - V_t^2 / V^2`` on each panel;
``C_l``, ``C_m`` about the quarter chord (nose up positive) and the hinge moments about each hinge on
the mean line (positive aiding the surface's positive deflection, on ``q c_f^2``) are pressure
integrals over the deflected geometry.

Derivatives are central differences about the undeflected section at zero incidence: in ``alpha``
(free-stream rotation, same matrix) and in ``beta`` and ``gamma`` (deflected geometry, one matrix each
for ``+step`` and ``-step``). ``deflection_model="rotate"`` rotates the surface's nodes rigidly about
the hinge on the mean line; ``"shear"`` displaces them vertically by the deflected mean line,
``dy = -(x - x_h) tan(beta)`` aft of the TE hinge and ``dy = -(x_h - x) tan(gamma)`` ahead of the LE
hinge (thickness kept vertical).

Trailing edge: with ``trailing_edge="closed"`` (zero TE thickness) the values converge with panel
count (first order, ``docs/aero.md``). With ``"open"`` (the published NACA base, 0.25 % c thick for
NACA 0012) the base is left unpanelled and the Kutta condition is applied on the first and last
panels, whose length shrinks like ``1/N^2`` against a fixed base height; the flow round each base
corner is then resolved ever more finely and the open-TE values **do not converge**: C_l_alpha of
NACA 0012 is 6.889, 6.854, 6.837, 6.788, 6.735, 6.677 at 100, 160, 200, 400, 800, 1600 panels
(closing the base with a panel and applying the Kutta condition on the two corner panels does not
cure this; tried). Open-TE results are tied to their panel count: use them only to reproduce a
setting such as ``provider.TABLE2_SETTING``, not as converged values.

References
----------
Hess & Smith, Prog. Aerospace Sci. 8 (1967); Platanitis & Strganac, Table 2 ("Smith-Hess" panel
method after Anderson, *Fundamentals of Aerodynamics*).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np

from gearing_opt.aero.derivatives import DERIVATIVE_FIELDS, Derivatives, from_slopes
from gearing_opt.aero.naca import Naca4, SectionNodes, section_nodes
from gearing_opt.aero.thin_airfoil import check_chord_fraction
from gearing_opt.options import DEFLECTION_MODELS, DeflectionModel, TrailingEdge

__all__ = [
    "PanelSolution",
    "solve_panels",
    "section_loads",
    "deflect_nodes",
    "panel_derivatives",
    "central_slopes",
    "richardson_extrapolate",
    "DEFLECTION_MODELS",
]

_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class PanelSolution:
    """Surface speeds of a solved panel geometry, linear in the free stream.

    Attributes
    ----------
    x, y : numpy.ndarray
        Nodes [chords].
    vt_x, vt_y : numpy.ndarray
        Tangential speed on each panel over the free-stream speed, for a unit free stream along
        ``x`` and along ``y`` [-]; at incidence ``alpha``, ``V_t = cos(alpha) vt_x + sin(alpha) vt_y``.
    circulation_x, circulation_y : float
        Total circulation (clockwise positive) for the two unit free streams [chords].
    """

    x: np.ndarray
    y: np.ndarray
    vt_x: np.ndarray
    vt_y: np.ndarray
    circulation_x: float
    circulation_y: float

    def tangential_speed(self, alpha: float) -> np.ndarray:
        """Tangential speed over free-stream speed at incidence ``alpha`` [rad]."""
        return math.cos(alpha) * self.vt_x + math.sin(alpha) * self.vt_y


def _influence(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Source influence matrices ``A`` (normal) and ``B`` (tangential), panel angles and lengths.

    Vectorised: the angle and the log distance from every control point to every node are computed
    once (``N (N + 1)`` each) and differenced, and ``sin``/``cos`` of angle differences come from
    outer products of the panels' unit vectors.
    """
    dx, dy = np.diff(x), np.diff(y)
    length = np.hypot(dx, dy)
    if np.any(length <= 0.0):
        raise ValueError("panel geometry has a zero-length panel (coincident nodes)")
    theta = np.arctan2(dy, dx)
    ct, st = dx / length, dy / length
    xm, ym = 0.5 * (x[:-1] + x[1:]), 0.5 * (y[:-1] + y[1:])
    rx = x[None, :] - xm[:, None]  # control point i -> node j
    ry = y[None, :] - ym[:, None]
    phi = np.arctan2(ry, rx)
    beta = np.diff(phi, axis=1)  # angle subtended by panel j at control point i, wrapped to (-pi, pi]
    beta[beta > math.pi] -= 2.0 * math.pi
    beta[beta <= -math.pi] += 2.0 * math.pi
    np.fill_diagonal(beta, math.pi)
    half_log_r2 = 0.5 * np.log(rx * rx + ry * ry)
    log_ratio = np.diff(half_log_r2, axis=1)  # ln(r_i,j+1 / r_i,j)
    np.fill_diagonal(log_ratio, 0.0)
    s = st[:, None] * ct[None, :] - ct[:, None] * st[None, :]  # sin(t_i - t_j)
    c = ct[:, None] * ct[None, :] + st[:, None] * st[None, :]  # cos(t_i - t_j)
    a = (s * log_ratio + c * beta) * (1.0 / _TWO_PI)
    b = (s * beta - c * log_ratio) * (1.0 / _TWO_PI)
    return a, b, theta, length


def solve_panels(x: np.ndarray, y: np.ndarray) -> PanelSolution:
    """Solve the Hess-Smith problem on nodes ``(x, y)`` for unit free streams along x and y.

    Parameters
    ----------
    x, y : numpy.ndarray
        Nodes [chords], clockwise from the trailing edge along the lower surface.

    Returns
    -------
    PanelSolution
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    a, b, theta, length = _influence(x, y)
    n = theta.size
    m = np.empty((n + 1, n + 1))
    m[:n, :n] = a
    m[:n, n] = -b.sum(axis=1)
    m[n, :n] = b[0] + b[-1]  # Kutta: V_t,1 + V_t,N = 0
    m[n, n] = a[0].sum() + a[-1].sum()
    # free stream (cos a, sin a): normal comp. sin(a - t) = sin a cos t - cos a sin t
    rhs = np.empty((n + 1, 2))
    rhs[:n, 0] = np.sin(theta)
    rhs[:n, 1] = -np.cos(theta)
    rhs[n, 0] = -(np.cos(theta[0]) + np.cos(theta[-1]))
    rhs[n, 1] = -(np.sin(theta[0]) + np.sin(theta[-1]))
    import scipy.linalg  # deferred: a cached derivative set needs no panel solve (and no scipy.linalg)

    sol = scipy.linalg.lu_solve(scipy.linalg.lu_factor(m, check_finite=False), rhs, check_finite=False)
    q, g = sol[:n], sol[n]
    vt = b @ q + np.outer(a.sum(axis=1), g)
    vt[:, 0] += np.cos(theta)
    vt[:, 1] += np.sin(theta)
    perimeter = float(length.sum())
    return PanelSolution(x, y, vt[:, 0], vt[:, 1], float(g[0] * perimeter), float(g[1] * perimeter))


def section_loads(
    solution: PanelSolution,
    alpha: float,
    hinge_points: dict[str, tuple[float, float]] | None = None,
    surface_panels: dict[str, np.ndarray] | None = None,
    chord_fractions: dict[str, float] | None = None,
) -> dict[str, float]:
    """Pressure-integrated coefficients at incidence ``alpha``.

    Parameters
    ----------
    solution : PanelSolution
    alpha : float
        Incidence of the free stream to the x axis [rad], nose up positive.
    hinge_points, surface_panels, chord_fractions : dict, optional
        Keyed by ``"te"`` / ``"le"``: hinge point [chords], boolean mask of the panels that belong
        to that surface, and its chord fraction [-].

    Returns
    -------
    dict
        ``cl``, ``cm`` (about (0.25, 0), nose up positive), and ``ch_te`` / ``ch_le`` (on ``q c_f^2``,
        positive aiding TE-down / LE-down deflection) where a surface is given.
    """
    x, y = solution.x, solution.y
    dx, dy = np.diff(x), np.diff(y)
    cp = 1.0 - solution.tangential_speed(alpha) ** 2
    # force = -cp * n * length, outward normal n = (-dy, dx)/length
    fx, fy = cp * dy, -cp * dx
    xm, ym = 0.5 * (x[:-1] + x[1:]), 0.5 * (y[:-1] + y[1:])
    ca, sa = math.cos(alpha), math.sin(alpha)
    out = {
        "cl": float(np.sum(fy * ca - fx * sa)),
        "cm": float(-np.sum((xm - 0.25) * fy - ym * fx)),
    }
    for name, sign in (("te", -1.0), ("le", 1.0)):
        if hinge_points and name in hinge_points:
            hx, hy = hinge_points[name]
            mask = surface_panels[name]  # type: ignore[index]
            mz = np.sum((xm[mask] - hx) * fy[mask] - (ym[mask] - hy) * fx[mask])
            out["ch_" + name] = float(sign * mz / chord_fractions[name] ** 2)  # type: ignore[index]
    return out


def deflect_nodes(
    nodes: SectionNodes, surface: str, angle: float, model: DeflectionModel = "rotate"
) -> tuple[np.ndarray, np.ndarray]:
    """Nodes with one surface deflected.

    Parameters
    ----------
    nodes : SectionNodes
        Undeflected nodes with hinge points.
    surface : {"te", "le"}
        Which surface to deflect.
    angle : float
        Deflection [rad]: TE down positive for ``"te"``, LE down positive for ``"le"``.
    model : {"rotate", "shear"}
        Rigid rotation about the hinge on the mean line, or vertical shear by the deflected mean line.

    Returns
    -------
    x, y : numpy.ndarray
        Deflected nodes [chords].
    """
    if model not in DEFLECTION_MODELS:
        raise ValueError(f"deflection_model must be one of {DEFLECTION_MODELS}, got {model!r}")
    hx, hy = nodes.hinge_points[surface]
    x, y = nodes.x.copy(), nodes.y.copy()
    moving = nodes.station > hx if surface == "te" else nodes.station < hx
    # TE down is a clockwise rotation, LE down counter-clockwise
    phi = -angle if surface == "te" else angle
    if model == "rotate":
        c, s = math.cos(phi), math.sin(phi)
        px, py = x[moving] - hx, y[moving] - hy
        x[moving] = hx + c * px - s * py
        y[moving] = hy + s * px + c * py
    else:
        y[moving] += (x[moving] - hx) * math.tan(phi)
    return x, y


def _surface_masks(nodes: SectionNodes) -> dict[str, np.ndarray]:
    s0, s1 = nodes.station[:-1], nodes.station[1:]
    masks = {}
    if "te" in nodes.hinge_points:
        h = nodes.hinge_points["te"][0]
        masks["te"] = (s0 >= h) & (s1 >= h)
    if "le" in nodes.hinge_points:
        h = nodes.hinge_points["le"][0]
        masks["le"] = (s0 <= h) & (s1 <= h)
    return masks


def panel_derivatives(
    airfoil: str | Naca4 = "naca0012",
    le_chord_fraction: float = 0.15,
    te_chord_fraction: float = 0.20,
    panels: int = 200,
    deflection_model: DeflectionModel = "rotate",
    trailing_edge: TrailingEdge = "closed",
    step: float = 1e-3,
) -> Derivatives:
    """All twelve derivatives of a NACA 4-digit section by the Hess-Smith panel method.

    Parameters
    ----------
    airfoil : str or Naca4
        NACA 4-digit code, e.g. ``"naca0012"``.
    le_chord_fraction, te_chord_fraction : float
        Surface chords over airfoil chord, each in (0, 0.5) [-].
    panels : int
        Number of panels (even, >= 20); hinges are placed on nodes. No upper bound here (for
        convergence studies); ``go.derivatives`` caps it at ``naca.MAX_PANELS`` = 2000.
    deflection_model : {"rotate", "shear"}
        How deflected-surface geometry is made (module docstring).
    trailing_edge : {"closed", "open"}
        NACA thickness with zero or with the published finite trailing-edge thickness. Only
        ``"closed"`` converges with panel count; ``"open"`` values depend on ``panels`` (module
        docstring).
    step : float
        Central-difference step in alpha, beta and gamma [rad], in (0, 0.1].

    Returns
    -------
    Derivatives
        Slopes about the undeflected section at zero geometric incidence [1/rad], ``source`` and
        ``hinge_source`` ``"panel"``. Sign conventions as in ``gearing_opt.aero.derivatives``.

    Raises
    ------
    ValueError
        Unknown airfoil, chord fraction outside (0, 0.5), too few or odd panels, unknown option.

    References
    ----------
    Hess & Smith (1967); Platanitis & Strganac, Table 2.
    """
    e_l = check_chord_fraction("le_chord_fraction", le_chord_fraction)
    e_t = check_chord_fraction("te_chord_fraction", te_chord_fraction)
    if not (0.0 < step <= 0.1):
        raise ValueError(f"step must be in (0, 0.1] rad, got {step!r}")
    nodes = section_nodes(airfoil, panels, trailing_edge, le_hinge=e_l, te_hinge=1.0 - e_t)
    masks = _surface_masks(nodes)
    fractions = {"te": e_t, "le": e_l}

    def loads(x: np.ndarray, y: np.ndarray, signs: tuple[float, ...]) -> dict[str, list[float]]:
        sol = solve_panels(x, y)
        rows = [section_loads(sol, sign * step, nodes.hinge_points, masks, fractions) for sign in signs]
        return {k: [r[k] for r in rows] for k in rows[0]}

    return from_slopes(central_slopes(nodes, step, deflection_model, loads), "panel", "panel")


def central_slopes(nodes: SectionNodes, step: float, model: DeflectionModel,
                   evaluate: Callable[[np.ndarray, np.ndarray, tuple[float, ...]], Mapping[str, Any]]
                   ) -> dict[str, dict[str, float]]:
    """Central differences ``slopes[angle][coefficient]`` [1/rad] about the undeflected section at zero incidence.

    ``evaluate(x, y, signs)`` gives each coefficient of the section with nodes ``(x, y)`` at the incidences
    ``sign * step`` (one value per sign); ``beta`` and ``gamma`` deflect the TE and LE surface by ``+/-step``
    [rad] (:func:`deflect_nodes`, ``model``), ``alpha`` turns the free stream.
    """
    both = evaluate(nodes.x, nodes.y, (-1.0, 1.0))
    slopes = {"alpha": {k: (v[1] - v[0]) / (2 * step) for k, v in both.items()}}
    for name, surface in (("beta", "te"), ("gamma", "le")):
        plus = evaluate(*deflect_nodes(nodes, surface, step, model), (0.0,))
        minus = evaluate(*deflect_nodes(nodes, surface, -step, model), (0.0,))
        slopes[name] = {k: (plus[k][0] - minus[k][0]) / (2 * step) for k in plus}
    return slopes


def richardson_extrapolate(coarse: Derivatives, fine: Derivatives, ratio: float = 2.0) -> Derivatives:
    """Panel-count extrapolation of two derivative sets, assuming an error ``O(1/N)``.

    The constant-strength Hess-Smith method is first order on the smoothly stretched (cosine)
    grids used here: its error falls like ``1/N`` (checked against the Karman-Trefftz solution in
    ``tests/test_panel.py``), so ``f_inf ~ (r f_fine - f_coarse) / (r - 1)`` with ``r`` the panel
    ratio.

    Parameters
    ----------
    coarse, fine : Derivatives
        Sets at ``N`` and ``ratio * N`` panels.
    ratio : float
        Panel-count ratio, > 1.

    Returns
    -------
    Derivatives
        The extrapolated set (``source`` of ``fine`` with ``"-extrapolated"`` appended).
    """
    if not ratio > 1.0:
        raise ValueError(f"ratio must be > 1, got {ratio!r}")
    values = {
        n: (ratio * getattr(fine, n) - getattr(coarse, n)) / (ratio - 1.0) for n in DERIVATIVE_FIELDS
    }
    return fine.replace(**values, source=fine.source + "-extrapolated")
