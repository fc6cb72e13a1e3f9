"""The wing's planform, its control surfaces' spans, and the wing model a system is built from.

Axes and signs (docs/physics.md, extended to the wing): ``y`` spanwise from the root chord line, ``s``
along the elastic axis (``y = s cos Lambda``, Lambda the sweep of the elastic axis, aft positive), the
beam of length ``l = semi_span / cos Lambda``. Chords are measured normal to the elastic axis and vary
linearly from ``root_chord`` to ``tip_chord``; the elastic axis lies at ``elastic_axis`` times the chord
from the leading edge, so the aerodynamic centre (quarter chord) is ``e = (elastic_axis - 1/4) c`` ahead
of it (e > 0: ahead). Twist nose up, bending tip up, surfaces TE down / LE down positive.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..options import WING_AERODYNAMICS as AERODYNAMICS
from ..options import WING_LIFT_SLOPES as LIFT_SLOPES
from ..system.linear import NAME_PATTERN
from ..system.section import Surface

__all__ = ["WingGeometry", "WingSurface", "WingModel", "WingInertia", "WING_OUTPUTS", "RESERVED_PATTERN", "AERODYNAMICS",
           "LIFT_SLOPES", "le_incidence_strips"]

#: outputs of every wing system; no surface may be named after them
WING_OUTPUTS: tuple[str, ...] = ("lift", "roll_moment", "root_bending", "root_torsion", "tip_twist")
#: names a surface may not take (they are wing outputs or states)
RESERVED_PATTERN = r"(lift|roll_moment|root_bending|root_torsion|tip_twist|twist|(.+_)?incidence_\d+|mode_\d+|w_\d+|slope_\d+|twist_\d+)"


@dataclass(frozen=True)
class WingGeometry:
    """Planform of one half-wing (module docstring).

    Parameters
    ----------
    semi_span : float      [m], normal to the flow, > 0
    root_chord, tip_chord : float   [m], normal to the elastic axis, > 0
    elastic_axis : float   elastic-axis position, fraction of the chord from the leading edge, in (0, 1) [-]
    sweep : float          sweep of the elastic axis [rad], in (-pi/3, pi/3), aft positive
    """

    semi_span: float
    root_chord: float
    tip_chord: float
    elastic_axis: float
    sweep: float = 0.0

    def __post_init__(self) -> None:
        for label in ("semi_span", "root_chord", "tip_chord"):
            v = getattr(self, label)
            if not (0 < v < math.inf):
                raise ValueError(f"{label} must be finite and > 0 m, got {v!r}")
        if not 0 < self.elastic_axis < 1:
            raise ValueError(f"elastic_axis must be in (0, 1) (fraction of the chord), got {self.elastic_axis!r}")
        if not abs(self.sweep) < math.pi / 3:
            raise ValueError(f"sweep must be within +-60 deg, got {math.degrees(self.sweep)!r} deg")

    @property
    def length(self) -> float:
        """Length of the elastic axis l = semi_span / cos(sweep) [m]."""
        return self.semi_span / math.cos(self.sweep)

    def chord(self, s: ArrayLike) -> np.ndarray:
        """Chord at ``s`` along the elastic axis [m]."""
        eta = np.asarray(s, dtype=float) / self.length
        return self.root_chord + (self.tip_chord - self.root_chord) * eta

    def offset(self, s: ArrayLike) -> np.ndarray:
        """e(s) = (elastic_axis - 1/4) c(s), aerodynamic centre ahead of the elastic axis [m]."""
        return (self.elastic_axis - 0.25) * self.chord(s)

    @property
    def area(self) -> float:
        """Planform area of the half-wing, along the elastic axis [m^2]."""
        return 0.5 * (self.root_chord + self.tip_chord) * self.length


@dataclass(frozen=True)
class WingSurface:
    """A control surface and its spanwise extent.

    Parameters
    ----------
    surface : Surface      name, edge, chord fraction (of the local chord), cl, cm [1/rad] (of the
                           section normal to the elastic axis), hinge slopes, servo stiffness [N m/rad],
                           torque limit [N m]; as the typical section's
    span : (float, float)  (eta0, eta1), fractions of the semi-span, 0 <= eta0 < eta1 <= 1
    """

    surface: Surface
    span: tuple[float, float]

    def __post_init__(self) -> None:
        a, b = (float(v) for v in self.span)
        if not 0.0 <= a < b <= 1.0:
            raise ValueError(f"surface {self.surface.name!r}: span must be [eta0, eta1] with 0 <= eta0 < eta1 <= 1, "
                             f"got {list(self.span)!r}")
        object.__setattr__(self, "span", (a, b))
        if re.fullmatch(RESERVED_PATTERN, self.surface.name):
            raise ValueError(f"surface name {self.surface.name!r} is reserved (a wing output or state)")

    @property
    def name(self) -> str:
        """The surface's name."""
        return self.surface.name

    def overlaps(self, other: WingSurface) -> bool:
        """True when the spans share a finite length."""
        return min(self.span[1], other.span[1]) > max(self.span[0], other.span[0])


@dataclass(frozen=True)
class WingModel:
    """Everything a wing system is built from (SI).

    Parameters
    ----------
    geometry : WingGeometry
    stations : int               beam elements = aerodynamic strips, >= 1
    ei, gj : float or tuple      per element, root to tip [N m^2]; inf = rigid
    cl_alpha : float             section lift slope (normal section) [1/rad], > 0
    surfaces : tuple[WingSurface, ...]   at least one; same-edge surfaces may not overlap in span
    root_torsion_spring : float  [N m/rad]; inf = clamped root (default)
    aerodynamics : "strip" | "vlm"   strip theory (surfaces' cl, cm) or the vortex lattice of ``vlm.py``
                                 (cl_alpha, cl, cm unused: the lattice computes the loads; hinge moments
                                 from the panel loads)
    chordwise_panels : int       vortex-lattice panels along the chord (vlm only), >= 1
    symmetry : "antisymmetric" | "symmetric"   load case of the mirror half-wing (vlm only): roll or lift
    lift_slope : "2d" | "helmbold"   strip theory's section lift slopes as given, or scaled by Helmbold's
                                 finite-aspect-ratio factor (``strip.lift_factor``; strip only)
    """

    geometry: WingGeometry
    stations: int
    ei: float | tuple[float, ...]
    gj: float | tuple[float, ...]
    cl_alpha: float
    surfaces: tuple[WingSurface, ...]
    root_torsion_spring: float = math.inf
    aerodynamics: str = "strip"
    chordwise_panels: int = 8
    symmetry: str = "antisymmetric"
    lift_slope: str = "2d"

    def __post_init__(self) -> None:
        object.__setattr__(self, "surfaces", _check_surfaces(self.surfaces))
        if self.aerodynamics not in AERODYNAMICS:
            raise ValueError(f"aerodynamics must be one of {', '.join(AERODYNAMICS)}, got {self.aerodynamics!r}")
        if self.lift_slope not in LIFT_SLOPES:
            raise ValueError(f"lift_slope must be one of {', '.join(LIFT_SLOPES)}, got {self.lift_slope!r}")
        if self.lift_slope != "2d" and self.aerodynamics != "strip":
            raise ValueError(f"lift_slope = {self.lift_slope!r} corrects strip theory; the vortex lattice computes "
                             "its own finite-wing lift (use lift_slope = \"2d\")")
        if self.symmetry not in ("antisymmetric", "symmetric"):
            raise ValueError(f"symmetry must be antisymmetric or symmetric, got {self.symmetry!r}")
        if not isinstance(self.chordwise_panels, int) or self.chordwise_panels < 1:
            raise ValueError(f"chordwise_panels must be a whole number >= 1, got {self.chordwise_panels!r}")
        if not (0 < self.cl_alpha < math.inf):
            raise ValueError(f"cl_alpha must be finite and > 0 per rad, got {self.cl_alpha!r}")
        if not isinstance(self.stations, int) or self.stations < 1:
            raise ValueError(f"stations must be a whole number >= 1, got {self.stations!r}")
        for label in ("ei", "gj"):
            v = getattr(self, label)
            if not isinstance(v, (int, float)):
                arr = tuple(float(x) for x in v)
                if len(arr) != self.stations:
                    raise ValueError(f"{label}: need one value per station ({self.stations}), got {len(arr)}")
                object.__setattr__(self, label, arr)

    @property
    def names(self) -> tuple[str, ...]:
        """The surfaces' names, in order (the inputs)."""
        return tuple(s.name for s in self.surfaces)

    def surface(self, name: str) -> WingSurface:
        """The surface called ``name`` (KeyError naming the surfaces)."""
        for s in self.surfaces:
            if s.name == name:
                return s
        raise KeyError(f"no surface named {name!r}; the surfaces are: {', '.join(self.names)}")


@dataclass(frozen=True)
class WingInertia:
    """The wing's inertia per unit length, per beam element (root to tip).

    Attributes
    ----------
    mass : tuple[float, ...]           m [kg/m]
    cg_axis : tuple[float, ...]        centre of gravity, fraction of the chord from the leading edge [-]
    pitch_inertia : tuple[float, ...]  I_alpha about the elastic axis [kg m]
    modes : int                        natural modes kept in flutter (``[wing] flutter_modes``)
    """

    mass: tuple[float, ...]
    cg_axis: tuple[float, ...]
    pitch_inertia: tuple[float, ...]
    modes: int = 6


def _check_surfaces(surfaces: Sequence[WingSurface]) -> tuple[WingSurface, ...]:
    surfs = tuple(surfaces)
    if not surfs:
        raise ValueError("a wing needs at least one surface")
    names = [s.name for s in surfs]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"surface names must be unique, repeated: {', '.join(dup)}")
    for i, a in enumerate(surfs):
        if re.fullmatch(NAME_PATTERN, a.name) is None:
            raise ValueError(f"surface name must match {NAME_PATTERN}, got {a.name!r}")
        unknown = sorted(set(a.surface.ch_cross) - set(names))
        if unknown:
            raise ValueError(f"surface {a.name!r}: ch_cross names unknown surfaces {', '.join(unknown)}")
        for b in surfs[i + 1:]:
            if not a.overlaps(b):
                continue
            if a.surface.edge == b.surface.edge:
                raise ValueError(f"surfaces {a.name!r} and {b.name!r} are both on the {a.surface.edge} edge and "
                                 f"overlap in span ({list(a.span)} and {list(b.span)})")
            if a.surface.chord_fraction + b.surface.chord_fraction >= 1.0:
                raise ValueError(f"surfaces {a.name!r} and {b.name!r} overlap in span and their chord fractions "
                                 "sum to 1 or more")
    return surfs


def le_incidence_strips(model: WingModel) -> tuple[tuple[int, int, str], ...]:
    """(surface index j, strip index k from 0, output name ``<name>_incidence_<k+1>``) of every leading-edge
    surface and every strip whose middle, eta = (k + 1/2) / stations, lies in the surface's span: the strips
    on which ``[limits] le_incidence_deg`` bounds the flow angle at the drooped nose (``wing/builder.py``)."""
    eta = (np.arange(model.stations) + 0.5) / model.stations
    return tuple((j, int(k), f"{ws.name}_incidence_{k + 1}") for j, ws in enumerate(model.surfaces)
                 if ws.surface.edge == "leading"
                 for k in np.flatnonzero((eta >= ws.span[0]) & (eta <= ws.span[1])))
