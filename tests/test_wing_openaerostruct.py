"""The flexible lattice wing (``aerodynamics = "vlm"``) against OpenAeroStruct's aerostructural analysis (issue 20).

Optional: needs the ``oas`` extra (``pip install -e ".[oas]"``); skipped without it (the ``test`` extra, which
CI installs, does not carry it). docs/wing.md, "OpenAeroStruct cross-check", gives the measured agreement.

The same clean half-wing (no control-surface deflection) at a rigid-body angle of attack ALPHA and two dynamic
pressures, in both codes: rectangular, semi-span 1.5 m, chord 0.3 m normal to the elastic axis, elastic axis at
0.35 c, EI = 2000 N m^2 and GJ = 400 N m^2 constant (problems/wing-uniform-aileron-le.toml), clamped at the root,
unswept and swept back 25 deg; 20 spanwise strips x 4 chordwise panels.

- gearing_opt has no angle-of-attack input (its inputs are the surface commands), so the test forms the load of a
  uniform streamwise incidence from the model's own lattice and beam (``lattice``: panel lift per unit incidence
  ``-2 dy a^-1``; ``wing_beam``: force and twist rows), assembled exactly as ``wing_system`` assembles ``A`` (checked
  to 1e-12 on ``A`` itself), and solves it with the wing system's ``K`` and ``A`` and its ``lift`` and ``tip_twist``
  rows: ``(K - q A) x = q f alpha``. The model needs one surface; a full-span TE surface is carried and held at 0
  (it only adds the hinge line to the lattice's chordwise breaks).
- OpenAeroStruct (``AerostructGeometry`` + ``AerostructPoint``, tube spar): the VLM mesh is gearing_opt's lattice
  itself (the same strip edges and chordwise row fractions, streamwise root and tip; checked on the bound-vortex
  lines), so the rigid lift agrees closely (measured 1.5e-5; 7.6e-6 at 0.1 deg and 2.3e-4 at 2 deg: OAS evaluates
  its forces on the full velocity, nonlinear in the angle). Spar at ``fem_origin`` =
  0.35 of the streamwise chord (on the elastic axis of a constant-chord wing), tube radius r = 0.02 m, thickness
  t = 0.004 m, ``I = pi (r^4 - (r - t)^4) / 4``, ``J = 2 I``, ``E = EI / I``, ``G = GJ / J`` (constant: one B-spline
  control point each). Off: gravity and structural weight relief, fuel weight, viscous and wave drag, CL0, CD0,
  compressibility (Mach 0.1 only feeds the range functional, unused); the coupled solver (nonlinear block
  Gauss-Seidel) is tightened from atol 1e-7 to 1e-12. OAS's half-wing mesh runs from the tip
  (y = -b) to the root (y = 0, clamped); its lift is for both halves (symmetry: halved here); the nose-up twist
  about the spar at the tip is ``-rx sin(Lambda) + ry cos(Lambda)`` of the tip node's rotation (x aft, y outboard
  negative, z up; ry > 0 nose up). ALPHA = 0.5 deg: OAS deforms its mesh (geometrically nonlinear); unswept at
  6000 Pa its tip twist departs from ours by 2.0 % at 2 deg, 0.24 % at 0.5 deg, 0.13 % at 0.1 deg (the mesh).

What differs by design (docs/wing.md): gearing_opt's sections normal to the elastic axis are rigid (a panel belongs
to the normal section through it: its incidence is the twist and slope at that station, its load acts there);
OpenAeroStruct's streamwise sections are rigid (a panel moves with, and loads, the spar nodes at its own y). Unswept
the two are the same; swept they differ by O(c tan(Lambda) / l) in where along the beam a chordwise point sees and
loads the structure. The swept test therefore checks (1) that the gap falls with the chord as that order says and is
small for a slender wing, and (2) that the same lattice and beam, coupled with OAS's streamwise idealisation (built
below from the same public pieces), reproduce OAS's swept wing at the full chord.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("openaerostruct")

import openmdao.api as om  # noqa: E402
from openaerostruct.integration.aerostruct_groups import AerostructGeometry, AerostructPoint  # noqa: E402

from gearing_opt.system.linear import LinearAeroelasticSystem  # noqa: E402
from gearing_opt.system.section import Surface  # noqa: E402
from gearing_opt.wing.builder import wing_beam, wing_system  # noqa: E402
from gearing_opt.wing.geometry import WingGeometry, WingModel, WingSurface  # noqa: E402
from gearing_opt.wing.vlm import lattice, vlm_forms  # noqa: E402

SEMI_SPAN, CHORD, ELASTIC_AXIS, EI, GJ = 1.5, 0.3, 0.35, 2000.0, 400.0
STATIONS, CHORDWISE = 20, 4
ALPHA = math.radians(0.5)
RHO = 1.225
#: dynamic pressures [Pa]: ~0 (rigid reference), then 0.19 and 0.57 of the unswept lattice wing's divergence
#: pressure (10576 Pa at 20 x 4; strip theory 7761 Pa); swept back 25 deg it does not diverge
Q = (0.1, 2000.0, 6000.0)
TUBE_RADIUS, TUBE_THICKNESS = 0.02, 0.004


def model(sweep_deg: float, chord: float = CHORD) -> WingModel:
    """The clean lattice wing; its one surface (full span, TE) only shapes the lattice and stays at 0."""
    sf = Surface(name="flap", edge="trailing", chord_fraction=0.25, cl=0.0, cm=0.0)
    return WingModel(geometry=WingGeometry(SEMI_SPAN, chord, chord, ELASTIC_AXIS, math.radians(sweep_deg)),
                     stations=STATIONS, ei=EI, gj=GJ, cl_alpha=2 * math.pi, surfaces=(WingSurface(sf, (0.0, 1.0)),),
                     aerodynamics="vlm", chordwise_panels=CHORDWISE, symmetry="symmetric")


def incidence_system(m: WingModel, streamwise_sections: bool = False) -> LinearAeroelasticSystem:
    """``m``'s wing system with one input ``alpha``, a uniform streamwise incidence [rad], and the outputs ``lift``
    [N] and ``tip_twist`` [rad] (module docstring).

    ``streamwise_sections``: couple the same lattice and beam as OpenAeroStruct does (streamwise sections rigid,
    panel loads transferred to the spar nodes at their own y): each collocation point's incidence is the twist and
    slope at the elastic-axis station of its own y; each panel load enters the beam at the station of its load
    point's y, its torque ``d dL`` there, and loads the bending (slope) rows inboard of that station with its own
    moment arm, the station of the normal section through it (K, the lattice and the torque arms unchanged)."""
    system = wing_system(m)
    beam = wing_beam(m)
    nb, n = len(beam.states), len(system.states)
    forms, _, arm = vlm_forms(m, beam, m.chordwise_panels, "symmetric")
    lat = lattice(m, m.chordwise_panels, "symmetric")
    g = m.geometry
    cos, sin = math.cos(g.sweep), math.sin(g.sweep)
    load = -2.0 * lat.dy[:, None] * lat.inverse  # panel lift over q per unit incidence at each collocation point
    ahead = -(lat.x_load * cos - lat.y_load * sin)  # load point ahead of the elastic axis, normal to it [m]
    _, _, Th = beam.fields(np.clip(arm, 0.0, g.length))
    W, alpha_x = beam.force_rows(arm), forms.alpha_x
    if streamwise_sections:
        node = lat.y_load / cos  # the spar station at the load point's y
        _, wp, th = beam.fields(lat.yc / cos)
        alpha_x = cos * th - sin * wp
        _, _, Th = beam.fields(node)
        slope = [k for k, name in enumerate(beam.states) if name.startswith("slope_")]  # SlopeBeam: moment at
        mid = 0.5 * (beam.nodes[:-1] + beam.nodes[1:])  # each element's midpoint
        W = np.zeros_like(W)  # unswept: no bending states
        if slope:
            W[:, slope] = np.where(node[:, None] > mid[None, :], arm[:, None] - mid[None, :], 0.0)
    lift_x = load @ alpha_x
    A_b = W.T @ lift_x + Th.T @ (ahead[:, None] * lift_x)
    if not streamwise_sections:  # the load assembly below is the builder's: it reproduces the system's A
        assert np.max(np.abs(A_b - system.A[:nb, :nb])) <= 1e-12 * np.max(np.abs(A_b))
    dL = load.sum(axis=1)  # panel lift over q at unit uniform incidence
    A = system.A.copy()
    A[:nb, :nb] = A_b
    B1 = np.zeros((n, 1))
    B1[:nb, 0] = W.T @ dL + Th.T @ (ahead * dL)
    C0, C1 = np.zeros((2, n)), np.zeros((2, n))
    C0[1] = system.C0[system.find_output("tip_twist")]
    C1[0, :nb] = lift_x.sum(axis=0)
    return LinearAeroelasticSystem(K=system.K, A=A, B0=np.zeros((n, 1)), B1=B1, C0=C0, C1=C1, D0=np.zeros((2, 1)),
                                   D1=np.array([[dL.sum()], [0.0]]), states=system.states, inputs=("alpha",),
                                   outputs=("lift", "tip_twist"), output_units=("N", "rad"))


def oas_mesh(m: WingModel) -> np.ndarray:
    """OpenAeroStruct's half-wing mesh (chordwise, spanwise tip to root, xyz) on ``m``'s lattice: its strip edges
    and chordwise row fractions of the streamwise chord; leading edge ``x = |y| tan(Lambda) - x_EA c / cos(Lambda)``,
    streamwise chord ``c / cos(Lambda)`` (constant normal chord c)."""
    lat = lattice(m, m.chordwise_panels, "symmetric")
    g = m.geometry
    fractions = lat.f_edges[0]
    assert np.allclose(lat.f_edges, fractions)  # every strip has the same rows (the surface spans the wing)
    y = -lat.y_edges[::-1]
    chord = g.root_chord / math.cos(g.sweep)
    x_le = np.abs(y) * math.tan(g.sweep) - g.elastic_axis * chord
    mesh = np.zeros((fractions.size, y.size, 3))
    mesh[:, :, 0] = x_le[None, :] + fractions[:, None] * chord
    mesh[:, :, 1] = y[None, :]
    quarter = 0.75 * mesh[:-1, ::-1, 0] + 0.25 * mesh[1:, ::-1, 0]  # bound vortices, root to tip
    assert np.allclose(np.sort(quarter[:, :-1].T.ravel()), np.sort(lat.xa), rtol=0.0, atol=1e-12)
    return mesh


def oas_wing(m: WingModel, q: tuple[float, ...] = Q) -> np.ndarray:
    """OpenAeroStruct's (half-wing lift [N], tip twist [rad]) at ALPHA for each q [Pa] (module docstring)."""
    inertia = math.pi / 4 * (TUBE_RADIUS**4 - (TUBE_RADIUS - TUBE_THICKNESS)**4)
    surface = {"name": "wing", "symmetry": True, "S_ref_type": "projected", "mesh": oas_mesh(m),
               "fem_model_type": "tube", "radius_cp": np.array([TUBE_RADIUS]),
               "thickness_cp": np.array([TUBE_THICKNESS]), "E": EI / inertia, "G": GJ / (2 * inertia),
               "fem_origin": m.geometry.elastic_axis, "yield": 1e30, "mrho": 1.0, "wing_weight_ratio": 1.0,
               "struct_weight_relief": False, "distributed_fuel_weight": False, "exact_failure_constraint": False,
               "CL0": 0.0, "CD0": 0.0, "with_viscous": False, "with_wave": False, "k_lam": 0.05,
               "t_over_c_cp": np.array([0.12]), "c_max_t": 0.3}
    prob = om.Problem(reports=False)
    ivc = om.IndepVarComp()
    for name, val, units in (("v", 1.0, "m/s"), ("alpha", math.degrees(ALPHA), "deg"), ("beta", 0.0, "deg"),
                             ("Mach_number", 0.1, None), ("re", 1e6, "1/m"), ("rho", RHO, "kg/m**3"),
                             ("CT", 1e-5, "1/s"), ("R", 1e6, "m"), ("W0", 1e3, "kg"),
                             ("speed_of_sound", 340.0, "m/s"), ("load_factor", 1.0, None),
                             ("empty_cg", np.zeros(3), "m")):
        ivc.add_output(name, val=val, units=units)
    prob.model.add_subsystem("prob_vars", ivc, promotes=["*"])
    prob.model.add_subsystem("wing", AerostructGeometry(surface=surface))
    prob.model.add_subsystem("point", AerostructPoint(surfaces=[surface]), promotes_inputs=[
        "v", "alpha", "beta", "Mach_number", "re", "rho", "CT", "R", "W0", "speed_of_sound", "empty_cg",
        "load_factor"])
    for src, dst in (("local_stiff_transformed", "coupled.wing.local_stiff_transformed"),
                     ("nodes", "coupled.wing.nodes"), ("mesh", "coupled.wing.mesh"), ("radius", "wing_perf.radius"),
                     ("thickness", "wing_perf.thickness"), ("nodes", "wing_perf.nodes"),
                     ("t_over_c", "wing_perf.t_over_c"), ("cg_location", "total_perf.wing_cg_location"),
                     ("structural_mass", "total_perf.wing_structural_mass")):
        prob.model.connect(f"wing.{src}", f"point.{dst}")
    prob.setup()
    solver = prob.model.point.coupled.nonlinear_solver
    solver.options.update({"iprint": -1, "atol": 1e-12, "rtol": 1e-12, "maxiter": 200})
    sweep = m.geometry.sweep
    out = []
    for qi in q:
        prob["v"] = math.sqrt(2 * qi / RHO)
        prob.run_model()
        rx, ry = prob["point.wing_perf.disp"][0, 3:5]
        out.append((0.5 * float(prob["point.wing_perf.L"][0]), -rx * math.sin(sweep) + ry * math.cos(sweep)))
    return np.array(out)


def ours(m: WingModel, streamwise_sections: bool = False) -> np.ndarray:
    """gearing_opt's (half-wing lift [N], tip twist [rad]) at ALPHA for each q of Q."""
    return incidence_system(m, streamwise_sections).response(np.array(Q), np.array([ALPHA]))


def rel(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(a / b - 1.0)


def test_unswept_lift_and_tip_twist() -> None:
    """Unswept, the two idealisations coincide: the same lattice and the same beam (OAS: frame elements between the
    mesh's spanwise nodes, each panel load split to its strip's two nodes; ours: 20 equal torsion elements loaded
    by virtual work). Measured: rigid lift (q = 0.1 Pa) 1.5e-5; lift 0.03 % and 0.19 %, tip twist 0.03 % and 0.24 %
    at 2000 and 6000 Pa; flexible over rigid lift 1.195 and 2.089 in both. Tolerance 0.5 %: at 6000 Pa the gap is
    the two beams' discretisations (0.15 % at ALPHA = 0.1 deg, 0.04 % on 40 x 8) plus OAS's geometric nonlinearity
    (at 2 deg the twist gap is 2.0 %)."""
    m = model(0.0)
    ref, got = oas_wing(m), ours(m)
    assert rel(got[0, 0], ref[0, 0]) < 1e-4
    assert np.all(rel(got[1:], ref[1:]) < 5e-3)
    flexible_over_rigid = got[1:, 0] / got[0, 0] * Q[0] / np.array(Q[1:])
    assert flexible_over_rigid[1] > 2.0  # the comparison is made where the wing's flexibility matters
    np.testing.assert_allclose(flexible_over_rigid, ref[1:, 0] / ref[0, 0] * Q[0] / np.array(Q[1:]), rtol=5e-3)
    np.testing.assert_allclose(ours(m, streamwise_sections=True), got, rtol=1e-12)  # unswept: the same coupling


def test_swept_gap_is_the_section_idealisation() -> None:
    """Swept back 25 deg. (1) Rigid lift 1.7e-5 apart (the same lattice). (2) The flexible gap falls with the chord
    as O(c tan(Lambda) / l): measured tip twist 12.2 %, 14.4 % (c = 0.3 m) and 2.9 %, 3.0 % (c = 0.075 m) at
    2000 and 6000 Pa, lift 1.7 %, 4.0 % and 0.15 %, 0.39 %, ours below OAS's; tolerance at c = 0.075 m: 0.6 % lift,
    4.5 % twist; the ratio of the twist gaps 3-6 (measured 4.2 and 4.7; 4 is first order in c). (3) OAS's own
    idealisation coupled to our lattice and beam (``streamwise_sections``) matches OAS at c = 0.3 m: measured lift
    and tip twist 0.09 % and 0.24 % (0.02-0.06 % on 40 x 8), tolerance 0.5 % as unswept."""
    full, slender = model(25.0), model(25.0, chord=CHORD / 4)
    ref_full, ref_slender = oas_wing(full), oas_wing(slender)
    got_full, got_slender = ours(full), ours(slender)
    assert rel(got_full[0, 0], ref_full[0, 0]) < 1e-4 and rel(got_slender[0, 0], ref_slender[0, 0]) < 1e-4
    gap_full, gap_slender = rel(got_full[1:], ref_full[1:]), rel(got_slender[1:], ref_slender[1:])
    assert np.all(gap_slender[:, 0] < 6e-3) and np.all(gap_slender[:, 1] < 4.5e-2)
    assert np.all((gap_full[:, 1] > 3 * gap_slender[:, 1]) & (gap_full[:, 1] < 6 * gap_slender[:, 1]))
    assert np.all(rel(ours(full, streamwise_sections=True)[1:], ref_full[1:]) < 5e-3)


if __name__ == "__main__":  # the measured numbers quoted above and in docs/wing.md
    for sweep_deg, chord in ((0.0, CHORD), (25.0, CHORD), (25.0, CHORD / 4)):
        m = model(sweep_deg, chord)
        ref, got, alt = oas_wing(m), ours(m), ours(m, streamwise_sections=True)
        print(f"sweep {sweep_deg} deg, chord {chord} m: rigid lift/q OAS {ref[0, 0] / Q[0]:.6f} ours "
              f"{got[0, 0] / Q[0]:.6f} ({got[0, 0] / ref[0, 0] - 1:+.2e})")
        for k, q in enumerate(Q[1:], start=1):
            print(f"  q {q:6.0f}: lift OAS {ref[k, 0]:9.4f} ours {got[k, 0]:9.4f} ({got[k, 0] / ref[k, 0] - 1:+.4%}) "
                  f"streamwise {alt[k, 0] / ref[k, 0] - 1:+.4%}; tip twist OAS {math.degrees(ref[k, 1]):.5f} ours "
                  f"{math.degrees(got[k, 1]):.5f} deg ({got[k, 1] / ref[k, 1] - 1:+.4%}) streamwise "
                  f"{alt[k, 1] / ref[k, 1] - 1:+.4%}; flexible/rigid lift OAS {ref[k, 0] / ref[0, 0] * Q[0] / q:.5f} "
                  f"ours {got[k, 0] / got[0, 0] * Q[0] / q:.5f}")
