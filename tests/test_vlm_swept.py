"""The streamwise vortex lattice (gearing_opt/wing/vlm.py) on swept, tapered wings (issue 20).

- Conditioning: the influence matrix of a taper-0.45 wing swept 0, 15, 30, 45 deg has a 2-norm condition
  number below 1e4 at the meshes docs/wing.md recommends (20 x 5, 40 x 10, 80 x 20); the earlier lattice,
  cut normal to the swept elastic axis, had 3e10 at 40 x 10 and 1e17 at 80 x 20.
- Mesh independence: divergence (where the wing diverges) and outboard-aileron roll reversal pressures of
  the flexible wing change by less than 1 % from 40 x 10 to 80 x 20.
- Sign and size: the rigid roll moment of an outboard aileron is positive and below strip theory's with the
  thin-airfoil flap slope (the induced downwash and the tip unload the surface).
- Independent lattice: AeroSandbox's VortexLatticeMethod (a test-only cross-check) on the rigid swept,
  tapered wing: lift slope and spanwise loading within 2 %.
- ``lift_slope = "helmbold"`` (strip theory): the rigid wing's lift slope is Helmbold's equation, within 3 % of
  the lattice's (2-D strip theory: 21-23 % above it); refused with the lattice.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse.linalg

from gearing_opt.system.section import Surface
from gearing_opt.wing.analysis import divergence_pressure, reversal_pressure
from gearing_opt.wing.builder import rigid_wing_system
from gearing_opt.wing.geometry import WingGeometry, WingModel, WingSurface
from gearing_opt.wing.vlm import influence_matrix, lattice

from .test_fuzz import dumps

SEMI_SPAN, ROOT_CHORD, TAPER, EA = 2.0, 0.5, 0.45, 0.4
MESHES = ((20, 5), (40, 10), (80, 20))


def thin_airfoil_flap_slope(f: float) -> float:
    th = math.acos(1 - 2 * (1 - f))
    return 2 * (math.pi - th + math.sin(th))


def wing(sweep_deg: float, stations: int, chordwise: int, aerodynamics: str = "vlm",
         symmetry: str = "antisymmetric") -> WingModel:
    """Taper 0.45, outboard aileron (0.22 c, 0.70-0.97) and outboard LE surface (0.15 c, 0.55-0.97)."""
    ail = Surface(name="ail_out", edge="trailing", chord_fraction=0.22, cl=thin_airfoil_flap_slope(0.22), cm=-0.6)
    le = Surface(name="le_out", edge="leading", chord_fraction=0.15, cl=0.2, cm=-0.1)
    g = WingGeometry(SEMI_SPAN, ROOT_CHORD, TAPER * ROOT_CHORD, EA, math.radians(sweep_deg))
    return WingModel(geometry=g, stations=stations, ei=6000.0, gj=900.0, cl_alpha=2 * math.pi,
                     surfaces=(WingSurface(ail, (0.70, 0.97)), WingSurface(le, (0.55, 0.97))),
                     aerodynamics=aerodynamics, chordwise_panels=chordwise, symmetry=symmetry)


def norm2(a: np.ndarray) -> float:
    return float(scipy.sparse.linalg.svds(a, k=1, return_singular_vectors=False, random_state=0)[0])


@pytest.mark.parametrize("mesh", MESHES)
@pytest.mark.parametrize("sweep_deg", [0.0, 15.0, 30.0, 45.0])
def test_influence_matrix_is_well_conditioned(sweep_deg: float, mesh: tuple[int, int]) -> None:
    m = wing(sweep_deg, *mesh)
    a = influence_matrix(m, mesh[1], "antisymmetric")
    cond = norm2(a) * norm2(lattice(m, mesh[1], "antisymmetric").inverse)
    assert cond < 1e4
    assert np.allclose(a @ lattice(m, mesh[1], "antisymmetric").inverse, np.eye(a.shape[0]), atol=1e-9)


def _pressures(sweep_deg: float, what: str) -> list[float]:
    if what == "divergence":
        return [divergence_pressure(wing(sweep_deg, *mesh)) for mesh in MESHES]
    return [reversal_pressure(wing(sweep_deg, *mesh), {"ail_out": 1.0}, "roll") for mesh in MESHES]


@pytest.mark.parametrize(("sweep_deg", "what"), [(-15.0, "divergence"), (0.0, "divergence"), (15.0, "divergence"),
                                                 (0.0, "reversal"), (15.0, "reversal"), (30.0, "reversal"),
                                                 (45.0, "reversal")])
def test_pressures_are_mesh_independent(sweep_deg: float, what: str) -> None:
    coarse, mid, fine = _pressures(sweep_deg, what)
    assert all(math.isfinite(p) and p > 0 for p in (coarse, mid, fine))
    assert abs(fine / mid - 1) < 0.01, (coarse, mid, fine)


@pytest.mark.parametrize("sweep_deg", [0.0, 15.0, 30.0, 45.0])
def test_rigid_roll_of_an_outboard_aileron_is_positive_and_below_strip_theory(sweep_deg: float) -> None:
    vlm, strip = (rigid_wing_system(wing(sweep_deg, 40, 10, aero)) for aero in ("vlm", "strip"))
    roll_vlm, roll_strip = (s.D1[s.find_output("roll_moment"), 0] for s in (vlm, strip))
    assert 0 < roll_vlm < roll_strip


def _streamwise_planform(sweep: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """(x_LE, chord) at the root (y = 0) and the tip (y = semi-span) of the streamwise-cut planform, from the
    normal-chord definition (docs/wing.md): the leading and trailing edges are straight lines."""
    length = SEMI_SPAN / math.cos(sweep)
    ends = []
    for xi in (0.0, 1.0):
        pts = [(s * math.sin(sweep) + (xi - EA) * c * math.cos(sweep), s * math.cos(sweep) - (xi - EA) * c * math.sin(sweep))
               for s, c in ((0.0, ROOT_CHORD), (length, TAPER * ROOT_CHORD))]
        (x0, y0), (x1, y1) = pts
        ends.append([x0 + (x1 - x0) * (y - y0) / (y1 - y0) for y in (0.0, SEMI_SPAN)])
    (le_root, le_tip), (te_root, te_tip) = ends
    return (le_root, te_root - le_root), (le_tip, te_tip - le_tip)


@pytest.mark.parametrize("sweep_deg", [0.0, 30.0])
def test_rigid_wing_against_aerosandbox(sweep_deg: float) -> None:
    asb = pytest.importorskip("aerosandbox")
    anp = pytest.importorskip("aerosandbox.numpy")
    sweep = math.radians(sweep_deg)
    (le0, c0), (le1, c1) = _streamwise_planform(sweep)
    af = asb.Airfoil("naca0012")  # symmetric: a flat camber line
    w = asb.Wing(symmetric=True, xsecs=[asb.WingXSec(xyz_le=[le0, 0.0, 0.0], chord=c0, airfoil=af),
                                        asb.WingXSec(xyz_le=[le1, SEMI_SPAN, 0.0], chord=c1, airfoil=af)])
    op = asb.OperatingPoint(velocity=10.0, alpha=1.0)
    v = asb.VortexLatticeMethod(asb.Airplane(wings=[w], s_ref=w.area(), c_ref=1.0, b_ref=2 * SEMI_SPAN), op,
                                spanwise_resolution=40, chordwise_resolution=10,
                                spanwise_spacing_function=anp.cosspace, chordwise_spacing_function=anp.linspace)
    cl_alpha_asb = v.run()["CL"] / math.radians(1.0)
    y = np.round(v.vortex_centers[:, 1], 12)
    width = np.abs(v.front_right_vertices[:, 1] - v.front_left_vertices[:, 1])
    fz = v.forces_geometry[:, 2] / op.dynamic_pressure() / math.radians(1.0)
    ys = np.unique(y[y > 0])
    load_asb = np.array([fz[y == u].sum() / width[y == u][0] for u in ys])  # lift per unit span, q and alpha

    lat = lattice(wing(sweep_deg, 40, 10, symmetry="symmetric"), 10, "symmetric")
    panel = -2.0 * lat.dy * lat.inverse.sum(axis=1)  # unit streamwise incidence everywhere
    cl_alpha = panel.sum() / lat.area.sum()
    load = np.bincount(lat.strip, panel) / np.diff(lat.y_edges)
    assert lat.area.sum() == pytest.approx(w.area() / 2, rel=1e-9)
    assert cl_alpha == pytest.approx(cl_alpha_asb, rel=0.02)
    eta = np.linspace(0.05, 0.95, 19) * SEMI_SPAN
    ours, theirs = np.interp(eta, 0.5 * (lat.y_edges[:-1] + lat.y_edges[1:]), load), np.interp(eta, ys, load_asb)
    assert np.max(np.abs(ours / theirs - 1)) < 0.02


def _rigid_lift_slope(m: WingModel) -> float:
    """Lift per unit q per unit streamwise incidence of the rigid wing [m^2]: the twist-state column of the
    lift output of a wing rigid in torsion on a root spring (theta uniform), divided by cos(Lambda) (a
    normal-section incidence theta is the streamwise cos(Lambda) theta)."""
    from gearing_opt.wing.builder import wing_system

    rigid = WingModel(geometry=m.geometry, stations=m.stations, ei=math.inf, gj=math.inf, cl_alpha=m.cl_alpha,
                      surfaces=m.surfaces, root_torsion_spring=1.0, aerodynamics=m.aerodynamics,
                      chordwise_panels=m.chordwise_panels, symmetry="symmetric", lift_slope=m.lift_slope)
    s = wing_system(rigid)
    return float(s.C1[s.find_output("lift"), 0] / math.cos(m.geometry.sweep))


@pytest.mark.parametrize("sweep_deg", [0.0, 30.0])
def test_helmbold_strip_lift_slope(sweep_deg: float) -> None:
    """lift_slope = "helmbold": the rigid strip wing's lift slope over its area is Helmbold's
    2 pi A / (2 + sqrt(A^2 (1 + tan^2 Lambda) + 4)) (a = 2 pi), and closer to the lattice's than "2d" is."""
    m = wing(sweep_deg, 40, 10, "strip")
    helm = dataclasses.replace(m, lift_slope="helmbold")
    ar = (2 * SEMI_SPAN) ** 2 / (2 * m.geometry.area)
    expected = 2 * math.pi * ar / (2 + math.sqrt(ar**2 * (1 + math.tan(math.radians(sweep_deg)) ** 2) + 4))
    assert _rigid_lift_slope(helm) / m.geometry.area == pytest.approx(expected, rel=1e-9)
    assert _rigid_lift_slope(m) / m.geometry.area == pytest.approx(2 * math.pi * math.cos(math.radians(sweep_deg)))
    lat = lattice(wing(sweep_deg, 40, 10, symmetry="symmetric"), 10, "symmetric")
    vlm = float(np.sum(-2.0 * lat.dy * lat.inverse.sum(axis=1)) / lat.area.sum())
    assert abs(expected / vlm - 1) < 0.03
    assert abs(expected / vlm - 1) < abs(2 * math.pi * math.cos(math.radians(sweep_deg)) / vlm - 1) / 5


def test_helmbold_refused_with_the_lattice() -> None:
    from gearing_opt.files.wing import wing_problem_from_dict

    with pytest.raises(ValueError, match="corrects strip theory"):
        dataclasses.replace(wing(0.0, 10, 4), lift_slope="helmbold")
    data = {"wing": {"semi_span": 1.5, "chord": 0.3, "elastic_axis": 0.35, "gj": 400.0, "ei": 2000.0,
                     "aerodynamics": "vlm", "lift_slope": "helmbold"},
            "surface": [{"name": "ail", "edge": "trailing", "chord_fraction": 0.25, "span": [0.5, 1.0],
                         "deflection_deg": 20.0}],
            "schedule": {"dynamic_pressure_Pa": [100.0, 1000.0], "points": 3, "objective": "max-roll"}}
    with pytest.raises(ValueError) as exc:
        wing_problem_from_dict(data, file="w.toml")
    line = str(exc.value)
    assert "w.toml" in line and "[wing]" in line and 'lift_slope = "helmbold"' in line and "\n" not in line


def test_an_ill_conditioned_lattice_is_refused_in_one_line(tmp_path: Path) -> None:
    """Issue 20 item 1 (a review found nothing refused): two surface span ends 1e-6 of the span apart make panels
    of almost no width (influence-matrix condition number ~1e6); the lattice is refused with a message naming the
    mesh keys, and `gearing-opt solve` says so in one line naming the file; 1e-2 apart it solves."""
    import tomllib

    from gearing_opt.wing.vlm import MAX_CONDITION, IllConditionedLatticeError

    from ._cli_helpers import ROOT, run_cli

    m = wing(30.0, 40, 10)
    ail, le = m.surfaces
    near = dataclasses.replace(m, surfaces=(ail, WingSurface(le.surface, (0.70 + 1e-6, 0.97))))
    with pytest.raises(IllConditionedLatticeError, match="chordwise_panels"):
        influence_matrix(near, 10, "antisymmetric")
    apart = dataclasses.replace(m, surfaces=(ail, WingSurface(le.surface, (0.70 + 1e-2, 0.97))))
    a = influence_matrix(apart, 10, "antisymmetric")
    assert np.linalg.cond(a, 1) < MAX_CONDITION
    data = tomllib.loads((ROOT / "problems" / "wing-uniform-aileron-le.toml").read_text())
    data["wing"]["aerodynamics"] = "vlm"
    spans = [s["span"] for s in data["surface"]]
    data["surface"][1]["span"] = [spans[0][0] + 1e-6, spans[1][1]]  # starts 1e-6 of the span after the first

    f = tmp_path / "near.toml"
    f.write_text(dumps(data))
    r = run_cli("solve", str(f), "--no-figures", "--out", str(tmp_path / "out"))
    assert r.returncode != 0
    first = r.stderr.strip().splitlines()[0]  # then the CLI's count of failed problems
    assert str(f) in first and "ill-conditioned" in first and "chordwise_panels" in first, r.stderr
    assert "Error" not in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_a_roll_lattice_diverges_where_the_symmetric_wing_does() -> None:
    """Review finding: the roll lattice (antisymmetric mirror) of a 15-deg swept wing diverges at ~11x the
    pressure of the same wing under symmetric load, and only the former was used. Now the divergence pressure
    is the lower of the two (each built on its own here) and the schedule excludes points past it."""
    import tomllib

    import gearing_opt as go
    from gearing_opt.files.wing import wing_problem_from_dict
    from gearing_opt.wing.builder import wing_system

    from ._cli_helpers import ROOT

    m = wing(15.0, 40, 10)
    anti = wing_system(m, symmetric_divergence=False).divergence_pressure()
    sym = wing_system(dataclasses.replace(m, symmetry="symmetric")).divergence_pressure()
    assert sym < 0.2 * anti  # the case the review found
    assert divergence_pressure(m) == pytest.approx(min(sym, anti), rel=1e-12)
    data = tomllib.loads((ROOT / "problems" / "wing-tapered-swept-5-surfaces.toml").read_text())
    data["wing"].update(aerodynamics="vlm")
    p = wing_problem_from_dict(data, file="<test>")
    q_sym = wing_system(dataclasses.replace(p.model, symmetry="symmetric")).divergence_pressure()
    data["schedule"].update(dynamic_pressure_Pa=[0.2 * q_sym, 1.2 * q_sym], points=25)
    data["schedule"].pop("velocity_m_s", None)
    sol = go.solve(wing_problem_from_dict(data, file="<test>"))
    s = sol.schedule
    limit = (1.0 - p.divergence_margin) * q_sym
    excluded = s["status"].astype(str).to_numpy() == "excluded-divergence"
    q = s["dynamic_pressure_Pa"].to_numpy(float)
    assert excluded.any() and np.all(excluded == (q > limit * (1 + 1e-12))), (limit, q[excluded][:3])
