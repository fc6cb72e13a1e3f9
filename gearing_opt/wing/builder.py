"""The flexible wing as a :class:`LinearAeroelasticSystem`: beam (``beam.py``) plus strip loads (``strip.py``).

States ``x = (torsion modes mode_k (stiffness-normalised, all of them), nodal slopes slope_k (swept wings), the actual deflection of each compliant surface)``; inputs the surface
commands, named by the surface. By virtual work the strip loads give the generalised forces on the
beam states, ``f = int (W^T L' + Theta^T T') ds`` (Theta the rows giving theta, W the force rows: w for
Hermite bending, the element moments for the slope formulation), so that

    beam rows:       K_b x_b - q A_b x_b - q B_delta delta = 0
    compliant j:     k_j delta_j - H_j(x, delta) = k_j u_j,    H_j = int H'_j ds
    delta = (compliant states, rigid commands)

Outputs (name: unit; for one half-wing; the integrals are over the elastic axis):

- ``lift`` = int L' ds [N];
- ``roll_moment`` = int y L' ds [N m], about the root chord line (the x axis), y = s cos Lambda; positive
  when the half-wing's lift is up; an antisymmetric deflection of a symmetric wing rolls it with twice this;
- ``root_bending`` = int s L' ds [N m] (tip up positive), ``root_torsion`` = int T' ds [N m] (nose up),
  the beam's root moments (global equilibrium of the half-wing);
- ``tip_twist`` = theta(l) [rad] (about the elastic axis, nose up);
- ``incidence_<k>`` = alpha_n at the middle of strip k = 1..stations [rad] (stall limits);
- ``<name>_incidence_<k>`` = alpha_n - delta_name at the middle of strip k, for every leading-edge surface on the
  strips it covers [rad] (the flow angle at the drooped nose: ``[limits] le_incidence_deg``);
- per surface ``<name>`` (actual deflection) [rad], ``<name>_cmd`` [rad], ``<name>_hinge_moment`` [N m]
  (when its hinge slopes are known).

The integrals use :func:`gearing_opt.wing.strip.quadrature` (exact for these polynomial integrands); with
``aerodynamics = "vlm"`` the loads are the lattice's panel forces (:mod:`gearing_opt.wing.vlm`), applied at
each bound vortex's middle: its station along the EA (bending arm, force rows), its offset from the EA
(torque on the twist there) and its y (roll arm).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..system.linear import LinearAeroelasticSystem
from ..system.section import Surface
from .beam import StructuralBeam, assemble_beam, modal_beam, slope_beam
from .geometry import WingModel, WingSurface, le_incidence_strips
from .strip import quadrature, section_forms
from .vlm import vlm_forms

__all__ = ["wing_beam", "wing_system", "rigid_wing_system", "deflection_maps", "le_incidence_rows"]


def wing_beam(model: WingModel) -> StructuralBeam:
    """The model's beam (elements = strips): torsion on its stiffness-normalised modes (:func:`~.beam.modal_beam`).

    Unswept, bending feeds nothing back (alpha_n = theta) and no output observes the deflection (the root
    bending moment is the integral of the loads), so the bending states are dropped: exact, and the
    system has a third of the states. Swept, bending is carried by the nodal slopes of the statically
    determinate cantilever (:class:`~.beam.SlopeBeam`, N states instead of Hermite elements' 2N)."""
    g = model.geometry
    bending = g.sweep != 0.0 and not (isinstance(model.ei, (int, float)) and math.isinf(model.ei))
    if bending:
        return slope_beam(g.length, model.stations, model.ei, model.gj, model.root_torsion_spring)
    return modal_beam(assemble_beam(g.length, model.stations, math.inf, model.gj, model.root_torsion_spring))


def deflection_maps(model: WingModel, n_beam: int) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """``delta = Dx x + Du u``: (Dx (m, n), Du (m, m), the compliant surfaces' names, the extra states)."""
    comp = tuple(ws.name for ws in model.surfaces if ws.surface.compliant)
    m, n = len(model.surfaces), n_beam + len(comp)
    Dx, Du = np.zeros((m, n)), np.zeros((m, m))
    for j, ws in enumerate(model.surfaces):
        if ws.surface.compliant:
            Dx[j, n_beam + comp.index(ws.name)] = 1.0
        else:
            Du[j, j] = 1.0
    return Dx, Du, comp


def wing_system(model: WingModel, symmetric_divergence: bool = True) -> LinearAeroelasticSystem:
    """The wing of ``model`` as a linear aeroelastic system (module docstring).

    A lattice of the roll case (``symmetry = "antisymmetric"``, the default) also carries the divergence
    pressures of the same wing under symmetric load (``other_divergence``: the symmetric lattice's, with
    ``symmetric_divergence``): the wing flies with symmetric lift too, and on a swept wing its symmetric
    divergence can be far below the antisymmetric one (27 kPa against 292 kPa on the shipped swept wing at
    40 x 10 panels). Strip theory has no interaction between the halves: both cases are the same.

    Returns
    -------
    LinearAeroelasticSystem
        K [N m per state unit], A per unit q [Pa^-1 ...], B0 (servo springs), B1 (rigid surfaces' loads).
    """
    beam = wing_beam(model)
    nb, m = len(beam.states), len(model.surfaces)
    Dx, Du, comp = deflection_maps(model, nb)
    n = nb + len(comp)
    if model.aerodynamics == "vlm":
        F, y, arm = vlm_forms(model, beam, model.chordwise_panels, "symmetric" if model.symmetry == "symmetric"
                              else "antisymmetric")
        weight = np.ones(F.s.shape[0])
    else:
        quad = quadrature(model)
        F, weight, arm = section_forms(model, beam, quad.s), quad.weight, quad.s
        y = quad.s * math.cos(model.geometry.sweep)
    _, _, Th = beam.fields(F.s)
    W = beam.force_rows(arm)
    w = weight[:, None]
    A_b = W.T @ (w * F.lift_x) + Th.T @ (w * F.torque_x)
    B_d = W.T @ (w * F.lift_d) + Th.T @ (w * F.torque_d)

    def lift_to(rb: np.ndarray, rd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(row on beam states, row on deflections) -> (row on x, row on u)."""
        return np.concatenate([rb, np.zeros(n - nb)]) + rd @ Dx, rd @ Du

    K, A, B0, B1 = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, m)), np.zeros((n, m))
    K[:nb, :nb] = beam.K
    A[:nb, :nb] = A_b
    A[:nb] += B_d @ Dx
    B1[:nb] = B_d @ Du
    hinge: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for j, ws in enumerate(model.surfaces):
        if not ws.surface.has_hinge:
            continue
        hinge[ws.name] = lift_to(weight @ F.hinge_x[j], weight @ F.hinge_d[j])
        if ws.surface.compliant:
            i = nb + comp.index(ws.name)
            K[i, i], B0[i, j] = ws.surface.stiffness, ws.surface.stiffness
            A[i], B1[i] = hinge[ws.name]
    per_q = [("lift", weight), ("roll_moment", weight * y), ("root_bending", weight * arm)]
    rows: list[tuple[str, str, bool, tuple[np.ndarray, np.ndarray]]] = [
        (name, "N" if name == "lift" else "N m", True, lift_to(wt @ F.lift_x, wt @ F.lift_d)) for name, wt in per_q]
    rows.append(("root_torsion", "N m", True, lift_to(weight @ F.torque_x, weight @ F.torque_d)))
    _, _, th_tip = beam.fields([model.geometry.length])
    rows.append(("tip_twist", "rad", False, (np.concatenate([th_tip[0], np.zeros(n - nb)]), np.zeros(m))))
    mid = section_forms(model, beam, 0.5 * (beam.nodes[:-1] + beam.nodes[1:]))
    for k in range(model.stations):
        rows.append((f"incidence_{k + 1}", "rad", False, (np.concatenate([mid.alpha_x[k], np.zeros(n - nb)]),
                                                           np.zeros(m))))
    rows += le_incidence_rows(model, mid.alpha_x, Dx, Du)
    for j, ws in enumerate(model.surfaces):
        rows.append((ws.name, "rad", False, (Dx[j], Du[j])))
        rows.append((f"{ws.name}_cmd", "rad", False, (np.zeros(n), np.eye(m)[j])))
        if ws.name in hinge:
            rows.append((f"{ws.name}_hinge_moment", "N m", True, hinge[ws.name]))
    p = len(rows)
    C0, C1, D0, D1 = np.zeros((p, n)), np.zeros((p, n)), np.zeros((p, m)), np.zeros((p, m))
    for k, (_, _, prop, (cx, cu)) in enumerate(rows):
        (C1 if prop else C0)[k], (D1 if prop else D0)[k] = cx, cu
    other: tuple[float, ...] = ()
    if symmetric_divergence and model.aerodynamics == "vlm" and model.symmetry != "symmetric" and nb:
        other = tuple(wing_system(replace(model, symmetry="symmetric"), False).divergence_pressures().tolist())
    return LinearAeroelasticSystem(K=K, A=A, B0=B0, B1=B1, C0=C0, C1=C1, D0=D0, D1=D1,
                                   states=beam.states + comp, inputs=model.names,
                                   outputs=tuple(r[0] for r in rows), output_units=tuple(r[1] for r in rows),
                                   reuse_maps=True, other_divergence=other)


def le_incidence_rows(model: WingModel, alpha_x: np.ndarray, Dx: np.ndarray, Du: np.ndarray
                      ) -> list[tuple[str, str, bool, tuple[np.ndarray, np.ndarray]]]:
    """Output rows ``<name>_incidence_<k>`` = alpha_n(strip k) - delta [rad] of every leading-edge surface on the
    strips it covers (:func:`~.geometry.le_incidence_strips`): the flow angle at the drooped nose, the section's
    ``le_incidence`` (``system/section.py``: alpha - delta, positive droop lowers it) strip by strip.

    ``alpha_x`` (stations, n_beam): alpha_n at the strip middles on the beam states."""
    nb = alpha_x.shape[1]
    return [(name, "rad", False, (np.concatenate([alpha_x[k], np.zeros(Dx.shape[1] - nb)]) - Dx[j], -Du[j]))
            for j, k, name in le_incidence_strips(model)]


def _rigid_surface(ws: WingSurface) -> WingSurface:
    sf: Surface = replace(ws.surface, stiffness=math.inf)
    return WingSurface(surface=sf, span=ws.span)


def rigid_wing_system(model: WingModel) -> LinearAeroelasticSystem:
    """The same wing with a rigid structure and rigid servos (no states): the reference of the
    effectiveness ratios (flexible over rigid). Same outputs as :func:`wing_system`."""
    rigid = replace(model, ei=math.inf, gj=math.inf, root_torsion_spring=math.inf,
                    surfaces=tuple(_rigid_surface(ws) for ws in model.surfaces))
    return wing_system(rigid)
