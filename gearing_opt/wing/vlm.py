"""A vortex lattice on the half-wing for the spanwise induced downwash (``aerodynamics = "vlm"``).

Why written here: AeroSandbox's ``VortexLatticeMethod`` (the maintained Python VLM) meshes an ``Airplane``
and solves one operating point inside ``run()``; its influence matrix is neither returned nor reusable, it
has no control surfaces (a deflection is a remeshed, cambered geometry) and no structural coupling, and it
is not differentiable into our linear system: the aeroelastic system needs the loads per unit structural
twist, bending slope and surface deflection, once per geometry. It serves as the tests' cross-check.

Planform: the beam's wing (chords ``c(s)`` normal to the elastic axis, EA at ``(x, y) = s (sin Lambda,
cos Lambda)``, x aft) between its leading- and trailing-edge lines, cut streamwise at the root (y = 0) and
the tip (y = semi-span). Lattice (Katz & Plotkin, *Low-Speed Aerodynamics*, 2nd ed., Sec. 12.3): streamwise
strips (``stations`` of them) and chordwise rows at constant fractions of the local streamwise chord
(``chordwise``); strip edges at every surface's span ends (eta = y / semi-span) and row edges at every
hinge line when there are enough panels (a straight-tapered wing's hinge line, at a constant fraction of
the normal chord, is at a constant fraction of the streamwise chord too: both are lines through the apex),
panels equal within each piece. One horseshoe per panel: bound vortex on the panel's quarter-chord line,
trailing legs along the strip edges to x = +inf, collocation point at the three-quarter chord mid-strip.
The other half-wing is the mirror image with the same circulation (``symmetric``: lift) or the opposite
(``antisymmetric``: roll). Flow tangency at the collocation points (small angles, planar wake):

    sum_j a_ij G_j = -alpha_i,   G = Gamma / V,   alpha_i = cos(Lambda) theta(s_i) - sin(Lambda) w'(s_i)
                                                           + sum_j (+-) cos(Lambda_hinge,j) delta_j

the streamwise incidence of the normal section through the collocation point (station s_i = its
projection on the EA, clipped to [0, l]: the root and tip triangles move with the end sections), i.e.
cos(Lambda) times strip theory's alpha_n = theta - tan(Lambda) w' (the chordwise twist-rate term of a
swept section, (x - x_EA) theta' sin(Lambda), is neglected as in strip theory); a TE (LE) surface's
deflection about its hinge line (sweep Lambda_hinge) adds +(-) cos(Lambda_hinge) delta on its panels.
Panel lift (Kutta-Joukowski) ``dL = rho V Gamma dy = 2 q G dy`` acts at the middle of the bound vortex,
station s_P (the same projection, unclipped for the bending moment arm) and ``d = -(x, y) . (cos Lambda,
-sin Lambda)`` ahead of the EA: by virtual work it loads the beam with the force rows at s_P and the
torque ``d dL`` on the twist at s_P (clipped), as strip theory's ``e L'``; a surface's hinge moment is
``-r dL`` summed over its panels, r the distance from the hinge line (positive aiding positive
deflection). ``G = -a^-1 alpha`` is linear in alpha, so every load is q times a linear map of the states
and deflections; ``a^-1`` is cached per lattice.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .beam import StructuralBeam
from .geometry import WingGeometry, WingModel
from .strip import SectionForms

__all__ = ["Lattice", "lattice", "influence_matrix", "vlm_forms", "Symmetry", "SYMMETRIES", "horseshoe_downwash",
           "MAX_CONDITION", "IllConditionedLatticeError"]

Symmetry = Literal["symmetric", "antisymmetric"]
#: load cases of the mirror half-wing
SYMMETRIES: tuple[str, ...] = ("symmetric", "antisymmetric")


def _segment(px: np.ndarray, py: np.ndarray, ax: np.ndarray, ay: np.ndarray, bx: np.ndarray, by: np.ndarray
             ) -> np.ndarray:
    """z velocity at (px, py) of a unit vortex segment A -> B in the plane z = 0 (Biot-Savart)."""
    r1x, r1y, r2x, r2y = px - ax, py - ay, px - bx, py - by
    cross = r1x * r2y - r1y * r2x
    r1, r2 = np.hypot(r1x, r1y), np.hypot(r2x, r2y)
    r0x, r0y = bx - ax, by - ay
    dot = r0x * (r1x / r1 - r2x / r2) + r0y * (r1y / r1 - r2y / r2)
    with np.errstate(divide="ignore", invalid="ignore"):
        w = np.where(np.abs(cross) > 1e-14 * (r1 * r2 + 1e-300), cross / (cross**2 + 1e-300) * dot, 0.0)
    return w / (4 * math.pi)


def _trailing(px: np.ndarray, py: np.ndarray, ax: np.ndarray, ay: np.ndarray) -> np.ndarray:
    """z velocity of a unit semi-infinite vortex from A to x = +inf (direction +x)."""
    r1x, r1y = px - ax, py - ay
    r1 = np.hypot(r1x, r1y)
    cross = r1y  # (x_hat x r1)_z
    with np.errstate(divide="ignore", invalid="ignore"):
        w = np.where(np.abs(r1y) > 1e-14 * (r1 + 1e-300), cross / (r1y**2 + 1e-300) * (1 + r1x / r1), 0.0)
    return w / (4 * math.pi)


def horseshoe_downwash(px: np.ndarray, py: np.ndarray, ax: np.ndarray, ay: np.ndarray, bx: np.ndarray,
                       by: np.ndarray) -> np.ndarray:
    """z velocity at points P (column vectors) of unit horseshoes A -> B (row vectors), legs to +x."""
    return _segment(px, py, ax, ay, bx, by) + _trailing(px, py, bx, by) - _trailing(px, py, ax, ay)


@dataclass(frozen=True)
class Lattice:
    """Panels of the half-wing (np = stations x chordwise, module docstring) and the inverse influence matrix.

    Attributes
    ----------
    y_edges : (stations + 1,)     strip edges [m]
    f_edges : (stations, chordwise + 1)   each strip's row edges, fractions of the streamwise chord [-]
    strip : (np,) int             strip of each panel
    xa, ya, xb, yb : (np,)        ends of the bound vortex [m]
    xc, yc : (np,)                collocation point [m]
    dy : (np,)                    spanwise extent of the bound vortex [m]
    area : (np,)                  panel area [m^2]
    member : (np, m)              1 on the panels of surface j
    camber : (np, m)              streamwise incidence per unit deflection of surface j [-]
    hinge_arm : (m, np)           hinge moment per unit panel lift [m] (-r, r from the hinge line)
    inverse : (np, np)            a^-1 [-]
    """

    y_edges: np.ndarray
    f_edges: np.ndarray
    strip: np.ndarray
    xa: np.ndarray
    ya: np.ndarray
    xb: np.ndarray
    yb: np.ndarray
    xc: np.ndarray
    yc: np.ndarray
    dy: np.ndarray
    area: np.ndarray
    member: np.ndarray
    camber: np.ndarray
    hinge_arm: np.ndarray
    inverse: np.ndarray

    @property
    def x_load(self) -> np.ndarray:
        """x of the middle of each bound vortex, where its lift acts [m]."""
        return 0.5 * (self.xa + self.xb)

    @property
    def y_load(self) -> np.ndarray:
        """y of the middle of each bound vortex [m]."""
        return 0.5 * (self.ya + self.yb)


#: one surface as the lattice sees it: (edge, chord fraction, eta0, eta1)
_SurfaceKey = tuple[str, float, float, float]


def _divide(breaks: np.ndarray, n: int, kinks: int = 0) -> np.ndarray:
    """n + 1 points from breaks[0] to breaks[-1], equal panels in each piece between breaks, about as long as
    those of the others (n >= pieces; else n equal panels). Every break is a panel edge except a kink (a hinge
    line: inner breaks when ``kinks``), which lies on the quarter line of the panel aft of it, its bound
    vortex: a 2-D lumped-vortex flap's lift is then 0.3 % low at 10 panels (hinge on an edge: 5 %, first order)."""
    lengths = np.diff(breaks)
    if n < lengths.shape[0]:
        return np.linspace(breaks[0], breaks[-1], n + 1)
    counts = np.ones(lengths.shape[0], dtype=int)
    for _ in range(n - lengths.shape[0]):
        counts[np.argmax(lengths / counts)] += 1
    pos = breaks.astype(float).copy()
    for i in range(len(breaks) - 2, 0, -1) if kinks else ():
        panel = (pos[i + 1] - breaks[i]) / (counts[i] - 0.25)  # the aft piece's panels, the first from pos[i]
        pos[i] = max(breaks[i] - 0.25 * panel, 0.5 * (pos[i - 1] + breaks[i]))
    pieces = [np.linspace(a, b, c, endpoint=False) for a, b, c in zip(pos[:-1], pos[1:], counts)]
    return np.concatenate(pieces + [breaks[-1:]])


def _breaks(values: list[float]) -> np.ndarray:
    v = np.unique(np.clip(values, 0.0, 1.0))
    return v[np.concatenate([[True], np.diff(v) > 1e-9])]


class _Planform:
    """x of the line at a fraction xi of the normal chord as a function of y (tabulated along the EA:
    exact for a straight-tapered wing, whose chord-fraction lines are straight)."""

    def __init__(self, g: WingGeometry) -> None:
        self.g = g
        pad = g.length + g.root_chord + g.tip_chord
        self.s = np.linspace(-pad, g.length + pad, 4001)

    def x(self, xi: float, y: np.ndarray) -> np.ndarray:
        g, lam = self.g, self.g.sweep
        off = (xi - g.elastic_axis) * g.chord(self.s)
        return np.interp(y, self.s * math.cos(lam) - off * math.sin(lam), self.s * math.sin(lam) + off * math.cos(lam))

    def point(self, f: np.ndarray, y: np.ndarray) -> np.ndarray:
        """x at the fraction f of the streamwise chord at y."""
        le = self.x(0.0, y)
        return le + f * (self.x(1.0, y) - le)

    def streamwise_fraction(self, xi: float, y: float) -> float:
        """The streamwise-chord fraction of the normal-chord fraction xi's line at y."""
        yy = np.array([y])
        le = self.x(0.0, yy)
        return float(((self.x(xi, yy) - le) / (self.x(1.0, yy) - le))[0])


#: the largest influence-matrix condition number (1-norm) a lattice may have: the meshes docs/wing.md recommends
#: stay below 1e4 (2-norm below 2e3, tests/test_vlm_swept.py; 120 x 30 at 45 deg: 2.6e4); a surface span end 1e-6
#: of the span from another's gives 1.1e6, and the lattice of issue 20's report 3e10 to 1e17
MAX_CONDITION = 1e6


class IllConditionedLatticeError(ValueError):
    """A mesh whose influence matrix is too ill-conditioned to solve (:data:`MAX_CONDITION`); the message is written
    for the user (it names the mesh keys)."""


def lattice(model: WingModel, chordwise: int, symmetry: Symmetry) -> Lattice:
    """The lattice of ``model``'s planform and surfaces (module docstring); cached per (geometry, stations,
    chordwise, symmetry, surfaces), so schedules, baselines and analyses of one wing share one inverse."""
    if symmetry not in SYMMETRIES:
        raise ValueError(f"symmetry must be one of {', '.join(SYMMETRIES)}, got {symmetry!r}")
    if not isinstance(chordwise, int) or chordwise < 1:
        raise ValueError(f"chordwise panels must be a whole number >= 1, got {chordwise!r}")
    return _lattice(model.geometry, model.stations, chordwise, symmetry, _surface_key(model))


def influence_matrix(model: WingModel, chordwise: int, symmetry: Symmetry) -> np.ndarray:
    """The influence matrix a (z velocity at the collocation points per unit G) of :func:`lattice` [-]."""
    lat = lattice(model, chordwise, symmetry)
    return _influence(lat.xa, lat.ya, lat.xb, lat.yb, lat.xc, lat.yc, symmetry)


def _influence(xa: np.ndarray, ya: np.ndarray, xb: np.ndarray, yb: np.ndarray, xc: np.ndarray, yc: np.ndarray,
               symmetry: str) -> np.ndarray:
    P = (xc[:, None], yc[:, None])
    a = horseshoe_downwash(*P, xa[None, :], ya[None, :], xb[None, :], yb[None, :])
    image = horseshoe_downwash(*P, xb[None, :], -yb[None, :], xa[None, :], -ya[None, :])
    return a + image if symmetry == "symmetric" else a - image


def _surface_key(model: WingModel) -> tuple[_SurfaceKey, ...]:
    return tuple((ws.surface.edge, ws.surface.chord_fraction, ws.span[0], ws.span[1]) for ws in model.surfaces)


@functools.lru_cache(maxsize=32)
def _lattice(g: WingGeometry, stations: int, chordwise: int, symmetry: str,
             surfaces: tuple[_SurfaceKey, ...]) -> Lattice:
    plan = _Planform(g)
    b = g.semi_span
    u = _divide(_breaks([0.0, 1.0] + [2 / math.pi * math.asin(e) for sf in surfaces for e in sf[2:]]), stations)
    y_edges = b * np.sin(0.5 * math.pi * u)  # strips equal in u, narrowing towards the tip as cos(pi u / 2)
    hinge = [plan.streamwise_fraction(1.0 - f if edge == "trailing" else f, 0.5 * (e0 + e1) * b)
             for edge, f, e0, e1 in surfaces]
    y_mid = 0.5 * (y_edges[:-1] + y_edges[1:])
    f_edges = np.stack([_divide(_breaks([0.0, 1.0] + [h for h, (_, _, e0, e1) in zip(hinge, surfaces)
                                                      if e0 * b <= y <= e1 * b]), chordwise, kinks=1)
                        for y in y_mid])
    k = np.repeat(np.arange(stations), chordwise)
    i = np.tile(np.arange(chordwise), stations)
    f0, df = f_edges[k, i], np.diff(f_edges, axis=1)[k, i]
    ya, yb = y_edges[k], y_edges[k + 1]
    yc = 0.5 * (ya + yb)
    xa, xb = plan.point(f0 + 0.25 * df, ya), plan.point(f0 + 0.25 * df, yb)
    xc = plan.point(f0 + 0.75 * df, yc)
    chord_a, chord_b = plan.x(1.0, ya) - plan.x(0.0, ya), plan.x(1.0, yb) - plan.x(0.0, yb)
    area = df * 0.5 * (chord_a + chord_b) * (yb - ya)
    m = len(surfaces)
    member, camber, arm = np.zeros((k.shape[0], m)), np.zeros((k.shape[0], m)), np.zeros((m, k.shape[0]))
    for j, (edge, _, e0, e1) in enumerate(surfaces):
        fc = f0 + 0.75 * df  # collocation point
        member[:, j] = (yc >= e0 * b) & (yc <= e1 * b) & ((fc > hinge[j]) if edge == "trailing" else (fc < hinge[j]))
        yh = np.array([e0 * b, e1 * b])
        xh = plan.point(np.full(2, hinge[j]), yh)
        t = np.array([xh[1] - xh[0], yh[1] - yh[0]]) / math.hypot(xh[1] - xh[0], yh[1] - yh[0])  # (sin, cos) sweep
        aft = (0.5 * (xa + xb) - xh[0]) * t[1] - (0.5 * (ya + yb) - yh[0]) * t[0]  # distance aft of the hinge line
        sign = 1.0 if edge == "trailing" else -1.0
        camber[:, j] = sign * t[1] * member[:, j]
        arm[j] = -sign * aft * member[:, j]
    a = _influence(xa, ya, xb, yb, xc, yc, symmetry)
    inv = np.linalg.inv(a)
    cond = float(np.linalg.norm(a, 1) * np.linalg.norm(inv, 1))  # 1-norm condition number: the inverse is at hand
    if not cond <= MAX_CONDITION:
        raise IllConditionedLatticeError(
            f"the vortex lattice of [wing] stations = {stations}, chordwise_panels = {chordwise} is ill-conditioned "
            f"(influence-matrix condition number {cond:.3g}, at most {MAX_CONDITION:.0e}): panels of almost no width "
            "where surface span ends or hinge lines nearly coincide; move them apart or change stations or "
            "chordwise_panels")
    arrays = dict(y_edges=y_edges, f_edges=f_edges, strip=k, xa=xa, ya=ya, xb=xb, yb=yb, xc=xc, yc=yc, dy=yb - ya,
                  area=area, member=member, camber=camber, hinge_arm=arm, inverse=inv)
    for arr in arrays.values():
        arr.setflags(write=False)
    return Lattice(**arrays)


def vlm_forms(model: WingModel, beam: StructuralBeam, chordwise: int, symmetry: Symmetry
              ) -> tuple[SectionForms, np.ndarray, np.ndarray]:
    """Panel loads per unit q as :class:`SectionForms` at the panels' load stations (clipped to the beam;
    weights 1), the spanwise position y of each panel's load [m] (roll arm) and its unclipped station [m]
    (bending arm)."""
    lat = lattice(model, chordwise, symmetry)
    g = model.geometry
    sin, cos = math.sin(g.sweep), math.cos(g.sweep)
    arm = lat.x_load * sin + lat.y_load * cos
    s = np.clip(arm, 0.0, g.length)
    _, wp, th = beam.fields(np.clip(lat.xc * sin + lat.yc * cos, 0.0, g.length))
    alpha_x = cos * th - sin * wp  # streamwise incidence at the collocation points per state
    load = -2.0 * lat.dy[:, None] * lat.inverse  # dL/q per unit streamwise incidence at each collocation point
    lift_x, lift_d = load @ alpha_x, load @ lat.camber
    d = -(lat.x_load * cos - lat.y_load * sin)  # ahead of the EA
    hinge_x, hinge_d = lat.hinge_arm[:, :, None] * lift_x, lat.hinge_arm[:, :, None] * lift_d
    forms = SectionForms(s=s, alpha_x=alpha_x, chi=lat.member, lift_x=lift_x, lift_d=lift_d,
                         torque_x=d[:, None] * lift_x, torque_d=d[:, None] * lift_d, hinge_x=hinge_x, hinge_d=hinge_d)
    return forms, lat.y_load, arm
