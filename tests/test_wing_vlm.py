"""The vortex lattice (``aerodynamics = "vlm"``, gearing_opt/wing/vlm.py) against independent results.

- Biot-Savart pieces: an infinite bound vortex induces Gamma / (2 pi d) downwash; a semi-infinite leg
  Gamma / (4 pi h) beside its start.
- Rigid elliptic wing, AR = 40: C_L_alpha within 1% of lifting-line theory, 2 pi AR / (AR + 2) (the lifting-
  surface value lies below the lifting-line one by O(1/AR^2): measured 1.2% at AR 20, 0.27% at AR 50).
- Rectangular flat plates of low aspect ratio: within 2% of Helmbold's lifting-surface equation
  2 pi A / (2 + sqrt(A^2 + 4)) (Helmbold 1942; Anderson, *Fundamentals of Aerodynamics*, Sec. 5.3.5), which
  tends to slender-wing theory, pi A / 2 (R. T. Jones 1946), as A -> 0.
- Rigid aileron roll converging as the lattice is refined.
- Very high aspect ratio: the aeroelastic VLM wing's divergence pressure approaches strip theory's.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from numpy.typing import ArrayLike

from gearing_opt.system.section import Surface
from gearing_opt.wing.analysis import divergence_pressure
from gearing_opt.wing.builder import rigid_wing_system
from gearing_opt.wing.geometry import WingGeometry, WingModel, WingSurface
from gearing_opt.wing.vlm import horseshoe_downwash, lattice


@dataclasses.dataclass(frozen=True)
class Elliptic(WingGeometry):
    """Elliptic chord distribution c0 sqrt(1 - eta^2), straight quarter-chord line when elastic_axis = 1/4."""

    def chord(self, s: ArrayLike) -> np.ndarray:
        eta = np.asarray(s, dtype=float) / self.length
        return self.root_chord * np.sqrt(np.clip(1 - eta**2, 0.0, None))

    @property
    def area(self) -> float:
        return math.pi / 4 * self.root_chord * self.semi_span


def model(geometry: WingGeometry, stations: int, chordwise: int, symmetry: str = "symmetric",
          span: tuple[float, float] = (0.5, 1.0)) -> WingModel:
    sf = Surface(name="ail", edge="trailing", chord_fraction=0.25, cl=1.0, cm=0.0)
    return WingModel(geometry=geometry, stations=stations, ei=2000.0, gj=400.0, cl_alpha=2 * math.pi,
                     surfaces=(WingSurface(sf, span),), aerodynamics="vlm", chordwise_panels=chordwise,
                     symmetry=symmetry)


def lift_slope(m: WingModel) -> float:
    """C_L_alpha of the rigid half-wing: sum of the panel loads at unit incidence over its area [1/rad]."""
    lat = lattice(m, m.chordwise_panels, "symmetric")
    return float(np.sum(-2.0 * lat.dy[:, None] * lat.inverse)) / m.geometry.area


def test_biot_savart_pieces() -> None:
    d = np.array([[0.7]])
    w = horseshoe_downwash(d, np.array([[0.0]]), np.array([[0.0]]), np.array([[-1e6]]), np.array([[0.0]]),
                           np.array([[1e6]]))
    assert w[0, 0] == pytest.approx(-1 / (2 * math.pi * 0.7) + 0.0, rel=1e-6)  # legs 1e6 away add ~1e-7
    # a horseshoe seen from far beside its bound vortex is dominated by the near trailing leg
    w = horseshoe_downwash(np.array([[0.0]]), np.array([[0.3]]), np.array([[0.0]]), np.array([[-1e6]]),
                           np.array([[0.0]]), np.array([[0.0]]))
    assert w[0, 0] == pytest.approx(1 / (4 * math.pi * 0.3), rel=1e-5)


def test_elliptic_wing_lift_slope() -> None:
    ar = 40.0
    c0 = 8.0 / (math.pi * ar)  # semi-span 1: AR = 4 / (pi c0 / 2)
    m = model(Elliptic(1.0, c0, c0, 0.25), 160, 1)
    assert lift_slope(m) == pytest.approx(2 * math.pi * ar / (ar + 2), rel=1e-2)


@pytest.mark.parametrize("ar", [0.25, 0.5, 1.0])
def test_rectangular_low_aspect_ratio_against_helmbold(ar: float) -> None:
    c = 2.0 / ar
    m = model(WingGeometry(1.0, c, c, 0.25), 40, 16)
    helmbold = 2 * math.pi * ar / (2 + math.sqrt(ar**2 + 4))
    assert lift_slope(m) == pytest.approx(helmbold, rel=2e-2)


def test_aileron_roll_converges_with_the_lattice() -> None:
    """Rigid roll per unit q and aileron deflection (aileron 0.25 c over the outer half, antisymmetric):
    successive refinements (stations x chordwise doubled) change it by shrinking amounts."""
    rolls = []
    for n, nc in ((10, 4), (20, 8), (40, 16), (80, 32)):
        rig = rigid_wing_system(model(WingGeometry(1.5, 0.3, 0.3, 0.35), n, nc, "antisymmetric"))
        rolls.append(rig.D1[rig.find_output("roll_moment"), 0])
    diffs = np.abs(np.diff(rolls))
    assert np.all(diffs[1:] < 0.7 * diffs[:-1])
    assert diffs[-1] < 0.02 * abs(rolls[-1])
    assert lattice(model(WingGeometry(1.5, 0.3, 0.3, 0.35), 80, 32, "antisymmetric"), 32, "antisymmetric") is \
        lattice(model(WingGeometry(1.5, 0.3, 0.3, 0.35), 80, 32, "antisymmetric"), 32, "antisymmetric")


def test_high_aspect_ratio_divergence_approaches_strip_theory() -> None:
    """AR 100, uniform wing, torsion divergence: the lattice's pressure exceeds strip theory's (the downwash
    unloads the wing) by less than 8%, and by more at AR 30 (the 3-D effect grows as 1/AR)."""
    ratios = []
    for ar in (30.0, 100.0):
        c = 3.0 / ar
        g = WingGeometry(1.5, c, c, 0.35)
        sf = Surface(name="ail", edge="trailing", chord_fraction=0.2, cl=3.455, cm=-0.64)
        base = dict(geometry=g, stations=40, ei=2000.0, gj=400.0 * (c / 0.3) ** 3, cl_alpha=2 * math.pi,
                    surfaces=(WingSurface(sf, (0.0, 1.0)),))
        strip = WingModel(**base)  # type: ignore[arg-type]
        vlm = WingModel(**base, aerodynamics="vlm", chordwise_panels=10, symmetry="symmetric")  # type: ignore[arg-type]
        ratios.append(divergence_pressure(vlm) / divergence_pressure(strip))
    assert 1.0 < ratios[1] < 1.08
    assert ratios[0] > ratios[1]


def test_spanwise_lift_integrates_to_the_lift_output() -> None:
    """The spanwise loading of the figures (strip sums of panel forces over the strip widths) integrates to the
    system's lift."""
    from gearing_opt.wing.analysis import spanwise_distribution
    from gearing_opt.wing.builder import wing_system

    m = model(WingGeometry(1.5, 0.3, 0.3, 0.35), 20, 4, "antisymmetric")
    q = 0.5 * divergence_pressure(m)
    _, _, eta, lift = spanwise_distribution(m, q, np.array([1.0]))
    system = wing_system(m)
    total = system.response(np.array([q]), np.array([1.0]))[0, system.find_output("lift")]
    edges = lattice(m, 4, "antisymmetric").y_edges  # unswept: strip widths along the EA = along y
    assert float(np.sum(lift * np.diff(edges))) == pytest.approx(total, rel=1e-12)
    assert eta.shape == (20,)
    assert np.allclose(eta, 0.5 * (edges[:-1] + edges[1:]) / 1.5)
