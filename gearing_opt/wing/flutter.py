"""Bending-torsion flutter of the flexible wing: natural modes of the beam, Theodorsen strip theory, p-k.

Structure: the cantilever of :func:`~.beam.assemble_beam` (Hermite bending w, linear torsion theta, EI and GJ per
element) with its consistent mass matrix (:func:`~.beam.mass_matrix`): per unit length the mass m [kg/m], the
static moment S = m x_theta (x_theta = (cg_axis - elastic_axis) c, the centre of gravity aft of the elastic axis)
and the pitch inertia I_alpha [kg m] about the elastic axis (``[wing]`` mass_kg_per_m, cg_axis, pitch_inertia_kg_m).
``K phi = omega^2 M phi`` gives the natural (coupled) modes; the lowest ``modes`` of them, mass-normalised, are the
coordinates (docs/dynamics.md tabulates the convergence in their number).

Aerodynamics: on every strip the section's unsteady loads (:mod:`gearing_opt.dynamics.theodorsen`, the typical
section's method of :mod:`gearing_opt.dynamics.model`): with x = (w, theta) at s, the lift L' [N/m] and the nose-up
moment T' about the elastic axis [N m/m] are ``q 4 b^2 T G(k_s) T x``, T = diag(1/b, 1), b(s) the semichord,
k_s = omega b(s) / U, G(k) = ik B1 + (ik)^2 B2 + C(k) r (q_p + ik q1): the flat plate's apparent mass and damping
and its circulatory loading scaled to C_l_alpha (times strip theory's ``lift_slope`` factor), r = (a/2, a e/c),
q_p = (0, 1). At k = 0 these are the static wing's strip loads (lift a theta at the quarter chord), so the system's
zero-frequency root is the static wing's divergence (with every mode kept). The generalised forces are
``int (W^T L' + Theta^T T') ds`` by :func:`~.strip.quadrature`; C(k) is evaluated at each element's middle chord.

The control surfaces are rigid in flutter (their commands held: no surface degrees of freedom, whatever their
servo stiffness); sweep and the vortex lattice are not modelled (the loader refuses inertia keys with either).
The p-k sweep, its refinement to the exact (k-method) flutter point and the V-g table are the section's
(:func:`gearing_opt.dynamics.flutter.flutter_of_model` on a :class:`~gearing_opt.dynamics.flutter.PkSystem`), with
lambda = q [Pa] as the sweep variable.

References
----------
Goland, M., "The flutter of a uniform cantilever wing", J. Appl. Mech. 12 (1945) A197-A208; Theodorsen, NACA
Report 496 (1935); Hodges & Pierce, *Introduction to Structural Dynamics and Aeroelasticity*, Sec. 5.5.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from ..dynamics.flutter import FlutterResult, PkSystem, flutter_of_model, sweep_grid
from ..dynamics.theodorsen import unsteady_thin_airfoil
from .beam import Beam, assemble_beam, mass_matrix
from .geometry import WingInertia, WingModel
from .strip import lift_factor, quadrature

if TYPE_CHECKING:
    from ..files.wing import WingProblem

__all__ = ["NaturalModes", "natural_modes", "wing_pk_system", "wing_flutter", "default_q_range"]


@dataclass(frozen=True)
class NaturalModes:
    """In-vacuo modes of the beam: ``K phi = omega^2 M phi``, ``phi^T M phi = 1``, by increasing frequency.

    Attributes
    ----------
    beam : Beam
    mass : ndarray (n, n)              consistent mass on the beam's states
    frequencies : ndarray (n,)         omega [rad/s]
    shapes : ndarray (n, n)            columns phi (states)
    names : tuple[str, ...]            ``bending-<k>`` / ``torsion-<k>``: the part (w or theta) with the larger
                                       share of the mode's kinetic energy, numbered in order
    """

    beam: Beam
    mass: np.ndarray
    frequencies: np.ndarray
    shapes: np.ndarray
    names: tuple[str, ...]


def natural_modes(model: WingModel, inertia: WingInertia) -> NaturalModes:
    """The natural modes of the model's beam with ``inertia`` (module docstring)."""
    g = model.geometry
    beam = assemble_beam(g.length, model.stations, model.ei, model.gj, model.root_torsion_spring)
    mid = 0.5 * (beam.nodes[:-1] + beam.nodes[1:])
    m = np.asarray(inertia.mass)
    static = m * (np.asarray(inertia.cg_axis) - g.elastic_axis) * g.chord(mid)
    M = mass_matrix(beam, m, static, inertia.pitch_inertia)
    w2, phi = scipy.linalg.eigh(beam.K, M)
    xg = np.polynomial.legendre.leggauss(4)
    s = (beam.nodes[:-1, None] + 0.5 * (g.length / model.stations) * (xg[0][None, :] + 1.0)).ravel()
    wt = np.repeat(0.5 * (g.length / model.stations) * xg[1][None, :], model.stations, axis=0).ravel()
    rows_w, _, rows_t = beam.fields(s)
    e_w = np.sum(np.repeat(m, 4)[:, None] * wt[:, None] * (rows_w @ phi) ** 2, axis=0)
    e_t = np.sum(np.repeat(np.asarray(inertia.pitch_inertia), 4)[:, None] * wt[:, None] * (rows_t @ phi) ** 2, axis=0)
    count = {"bending": 0, "torsion": 0}
    names = []
    for bw, bt in zip(e_w, e_t):
        kind = "bending" if bw >= bt else "torsion"
        count[kind] += 1
        names.append(f"{kind}-{count[kind]}")
    return NaturalModes(beam=beam, mass=M, frequencies=np.sqrt(np.maximum(w2, 0.0)), shapes=phi, names=tuple(names))


def wing_pk_system(model: WingModel, inertia: WingInertia, air_density: float, modes: int | None = None
                   ) -> PkSystem:
    """The wing's flutter equations on its lowest ``modes`` natural modes (default ``inertia.modes``; at most all
    of them), lambda = q [Pa] (module docstring)."""
    nm = natural_modes(model, inertia)
    n = min(inertia.modes if modes is None else int(modes), nm.frequencies.shape[0])
    if n < 1:
        raise ValueError(f"modes must be >= 1, got {modes!r}")
    phi = nm.shapes[:, :n]
    g = model.geometry
    quad = quadrature(model)
    rows_w, _, rows_t = nm.beam.fields(quad.s)
    pw, pt = rows_w @ phi, rows_t @ phi  # (points, modes)
    b = 0.5 * g.chord(quad.s)
    b_ref = 0.25 * (g.root_chord + g.tip_chord)
    ea = g.elastic_axis
    plate = unsteady_thin_airfoil(2.0 * ea - 1.0, 0.6, -0.7, 100)
    a_l = lift_factor(model) * model.cl_alpha
    r_p = np.array([0.5 * a_l, (ea - 0.25) * a_l])
    q_p, q1 = np.array([0.0, 1.0]), plate.q1[:2]
    b1, b2 = plate.b1[:2, :2], plate.b2[:2, :2]

    def gen(mat: np.ndarray, weight: np.ndarray) -> np.ndarray:
        """sum_points weight 4 b^2 P^T T mat T P (P = (w, theta) rows of the modes)."""
        t = np.stack([pw / b[:, None], pt], axis=1)  # (points, 2, modes) = T P
        return np.asarray(np.einsum("p,pim,ij,pjn->mn", weight * 4.0 * b * b, t, mat, t))

    r = b / b_ref
    res = np.zeros((n, n))
    B1, B2 = gen(b1, quad.weight * r), gen(b2, quad.weight * r * r)
    element = np.clip(np.floor(quad.s / (g.length / model.stations)).astype(int), 0, model.stations - 1)
    r_el = 0.5 * g.chord((element + 0.5) * g.length / model.stations) / b_ref
    lags = []
    for re_ in np.unique(r_el):
        sel = np.where(r_el == re_, quad.weight, 0.0)
        lags.append((float(re_), gen(np.outer(r_p, q_p), sel), gen(np.outer(r_p, q1), sel * re_)))
    return PkSystem(mass=np.eye(n), damping=np.zeros((n, n)), stiffness=np.diag(nm.frequencies[:n] ** 2), res=res,
                    b1=B1, b2=B2, lags=tuple(lags), semichord=b_ref, air_density=air_density, q_per_lambda=1.0,
                    dof_names=nm.names[:n], unit=np.ones(n))


def default_q_range(problem: "WingProblem") -> tuple[float, float]:
    """The searched dynamic pressures [Pa]: (1/200, 2) x the schedule's largest (and 1 kPa at least)."""
    hi = max(1000.0, 2.0 * float(np.max(problem.q)))
    return hi / 200.0, hi


def wing_flutter(problem: "WingProblem", q_range: tuple[float, float] | None = None, points: int = 200,
                 modes: int | None = None) -> FlutterResult:
    """The lowest flutter point of a wing problem with inertia keys (module docstring).

    Returns the section's :class:`FlutterResult`, with lambda = q [Pa] (``lambda_ == dynamic_pressure_Pa``,
    ``limit_lambda`` the q_F of the schedule's limit, ``divergence_lambda`` the system's q_D [Pa]), the mode by
    natural mode (``bending-1``, ``torsion-1``, ...) and ``natural_frequencies_rad_s`` of the modes kept; no
    viscous damping (basis ``no-damping-stated``).
    """
    if problem.inertia is None:
        raise ValueError(f"{problem.file}: wing flutter needs [wing] mass_kg_per_m, cg_axis and pitch_inertia_kg_m")
    grid = sweep_grid(q_range, default_q_range(problem), points, "q_range", " [Pa]")
    ps = wing_pk_system(problem.model, problem.inertia, problem.air_density, modes)
    res = flutter_of_model(ps, grid)
    return dataclasses.replace(res, by_damping_scale=((1.0, res.lambda_),), basis="no-damping-stated",
                               natural_frequencies_rad_s=tuple(float(w) for w in np.sqrt(np.diag(ps.stiffness))))
