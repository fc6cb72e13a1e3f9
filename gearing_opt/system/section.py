"""The typical section with any number of control surfaces, as a :class:`LinearAeroelasticSystem`.

States ``x = (alpha, delta_s for each compliant surface s)``; inputs ``u = (command of each surface)``,
named by the surface; a rigidly driven surface (infinite servo stiffness) is no state, its deflection
is its command. Dimensional equations (docs/physics.md; paper Eqs. 1b, 2a, 2b; "Actuator compliance"):

    pitch:        k_alpha alpha - q S c [ (e/c) C_L + C_m ]              = 0
    surface s:    k_s delta_s  - q s c_s^2 C_h,s                         = k_s u_s     (compliant only)

    C_L    = C_l_alpha alpha + sum_s cl_s delta_s
    C_m    = C_m_alpha alpha + sum_s cm_s delta_s                         (about the quarter chord)
    C_h,s  = ch_alpha,s alpha + ch_self,s delta_s + sum_{o != s} ch_o,s delta_o   (on q s c_s^2)

with S = c s, c_s = f_s c the surface's chord, e > 0 with the aerodynamic centre ahead of the
elastic axis, alpha nose up, TE surfaces trailing edge down and LE surfaces leading edge down
positive, hinge moments positive when they aid the surface's positive deflection. Divided by
``k_alpha`` and ``k_s`` these are the rows of :func:`gearing_opt.model.equilibrium.residual` with
``lambda = q S c / k_alpha`` (the two-surface case te/le reproduces ``system_matrices`` exactly).

Outputs (name: unit): ``lift`` = q S C_L [N], ``cl`` [-], ``alpha`` [rad], ``plunge`` = L / k_h [m]
(when k_h is finite), and per surface ``<name>`` (actual deflection) [rad], ``<name>_cmd`` [rad],
``<name>_hinge_moment`` = q s c_s^2 C_h,s [N m] (when its hinge coefficients are known) and, for a
leading-edge surface, ``<name>_incidence`` = alpha - delta [rad] (the LE's local incidence).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from ..aero.derivatives import Derivatives
from ..model.equilibrium import SectionModel
from ..options import SURFACE_EDGES as EDGES
from ..options import SurfaceEdge as Edge
from .limits import OutputLimit
from .linear import NAME_PATTERN, LinearAeroelasticSystem

__all__ = ["Surface", "SectionParameters", "EDGES", "RESERVED_OUTPUTS", "section_system", "two_surfaces",
           "system_from_model", "torque_limits"]

#: the hinge-line positions a surface may have
#: section outputs a surface may not be named after
RESERVED_OUTPUTS: tuple[str, ...] = ("alpha", "lift", "cl", "plunge")


@dataclass(frozen=True)
class Surface:
    """One control surface of the section.

    Parameters
    ----------
    name : str              unique, ``[a-z][a-z0-9_]*``; names the input and the outputs
    edge : "trailing" | "leading"
    chord_fraction : float  c_s / c, in (0, 1) [-]
    cl, cm : float          dC_L/d delta and dC_m/d delta (quarter chord) [1/rad]
    ch_alpha, ch_self : float   hinge-moment slopes with alpha and with the surface's own deflection
                            [1/rad] (on q s c_s^2); NaN = unknown (then no hinge-moment output)
    ch_cross : mapping str -> float   slopes with other surfaces' deflections, by their names [1/rad];
                            a surface not named contributes 0
    stiffness : float       servo stiffness at the surface [N m/rad], > 0; inf = rigid (default)
    torque_limit : float or None    servo torque limit [N m], > 0
    """

    name: str
    edge: Edge
    chord_fraction: float
    cl: float
    cm: float
    ch_alpha: float = math.nan
    ch_self: float = math.nan
    ch_cross: Mapping[str, float] = field(default_factory=dict, hash=False)
    stiffness: float = math.inf
    torque_limit: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or re.fullmatch(NAME_PATTERN, self.name) is None:
            raise ValueError(f"surface name must match {NAME_PATTERN}, got {self.name!r}")
        if self.name in RESERVED_OUTPUTS:
            raise ValueError(f"surface name {self.name!r} is reserved (section outputs: {', '.join(RESERVED_OUTPUTS)})")
        if self.edge not in EDGES:
            raise ValueError(f"surface {self.name!r}: edge must be one of {', '.join(EDGES)}, got {self.edge!r}")
        if not 0.0 < self.chord_fraction < 1.0:
            raise ValueError(f"surface {self.name!r}: chord_fraction must be in (0, 1), got {self.chord_fraction!r}")
        for label in ("cl", "cm"):
            if not math.isfinite(getattr(self, label)):
                raise ValueError(f"surface {self.name!r}: {label} must be finite, got {getattr(self, label)!r}")
        if not (self.stiffness > 0):
            raise ValueError(f"surface {self.name!r}: stiffness must be > 0 N m/rad (inf = rigid), "
                             f"got {self.stiffness!r}")
        if self.torque_limit is not None and not (0 < self.torque_limit < math.inf):
            raise ValueError(f"surface {self.name!r}: torque_limit must be > 0 N m, got {self.torque_limit!r}")
        cross = {str(k): float(v) for k, v in self.ch_cross.items()}
        if self.name in cross:
            raise ValueError(f"surface {self.name!r}: ch_cross names the surface itself (use ch_self)")
        object.__setattr__(self, "ch_cross", MappingProxyType(cross))
        if self.compliant and not self.has_hinge:
            raise ValueError(f"surface {self.name!r}: a compliant servo (stiffness {self.stiffness:g} N m/rad) needs "
                             "finite ch_alpha, ch_self and ch_cross")

    @property
    def compliant(self) -> bool:
        """True for a finite servo stiffness (the surface is then a state)."""
        return math.isfinite(self.stiffness)

    @property
    def has_hinge(self) -> bool:
        """True when every hinge-moment slope is known (finite)."""
        values = [self.ch_alpha, self.ch_self, *self.ch_cross.values()]
        return all(math.isfinite(v) for v in values)


@dataclass(frozen=True)
class SectionParameters:
    """The section without its surfaces, SI units.

    Parameters
    ----------
    chord, span : float   [m], > 0
    k_alpha : float       pitch stiffness [N m/rad], > 0
    e_over_c : float      e/c, > 0 with the aerodynamic centre ahead of the elastic axis [-]
    cl_alpha : float      [1/rad]
    cm_alpha : float      quarter-chord moment slope [1/rad] (0 for a symmetric section)
    k_h : float           plunge stiffness [N/m], > 0; inf = no plunge output
    """

    chord: float
    span: float
    k_alpha: float
    e_over_c: float
    cl_alpha: float
    cm_alpha: float = 0.0
    k_h: float = math.inf

    def __post_init__(self) -> None:
        for label in ("chord", "span", "k_alpha", "k_h"):
            v = getattr(self, label)
            if not (v > 0) or (label != "k_h" and not math.isfinite(v)):
                raise ValueError(f"{label} must be finite and > 0, got {v!r}")
        for label in ("e_over_c", "cl_alpha", "cm_alpha"):
            if not math.isfinite(getattr(self, label)):
                raise ValueError(f"{label} must be finite, got {getattr(self, label)!r}")

    @property
    def area(self) -> float:
        """S = c s [m^2]."""
        return self.chord * self.span


def _check_surfaces(surfaces: Sequence[Surface]) -> tuple[Surface, ...]:
    surfs = tuple(surfaces)
    if not surfs:
        raise ValueError("a section needs at least one surface")
    names = [s.name for s in surfs]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"surface names must be unique, repeated: {', '.join(dup)}")
    for s in surfs:
        unknown = sorted(set(s.ch_cross) - set(names))
        if unknown:
            raise ValueError(f"surface {s.name!r}: ch_cross names unknown surfaces {', '.join(unknown)} "
                             f"(surfaces: {', '.join(names)})")
    return surfs


#: a linear form in (x, u): (coefficients on the states, coefficients on the commands)
_Form = tuple[np.ndarray, np.ndarray]
#: an output row: name, unit, proportional to q?, its form
_Output = tuple[str, str, bool, _Form]


def _combine(terms: list[tuple[float, _Form]], n: int, m: int) -> _Form:
    """sum_k w_k f_k of linear forms."""
    return (sum((w * f[0] for w, f in terms), np.zeros(n)), sum((w * f[1] for w, f in terms), np.zeros(m)))


def _deflections(surfs: tuple[Surface, ...], states: tuple[str, ...]) -> dict[str, _Form]:
    """Each surface's actual deflection: its state if compliant, its command if rigid."""
    n, m = len(states), len(surfs)
    out: dict[str, _Form] = {}
    for j, s in enumerate(surfs):
        cx, cu = np.zeros(n), np.zeros(m)
        if s.compliant:
            cx[states.index(s.name)] = 1.0
        else:
            cu[j] = 1.0
        out[s.name] = (cx, cu)
    return out


def _outputs(section: SectionParameters, surfs: tuple[Surface, ...], alpha: _Form, defl: dict[str, _Form],
             c_l: _Form, hinge: dict[str, _Form]) -> list[_Output]:
    """The output rows, in order: lift, cl, alpha, plunge, then per surface (module docstring)."""
    n, m = alpha[0].shape[0], alpha[1].shape[0]
    out: list[_Output] = [("lift", "N", True, (section.area * c_l[0], section.area * c_l[1])),
                          ("cl", "-", False, c_l), ("alpha", "rad", False, alpha)]
    if math.isfinite(section.k_h):
        out.append(("plunge", "m", True, (section.area * c_l[0] / section.k_h, section.area * c_l[1] / section.k_h)))
    for j, s in enumerate(surfs):
        out.append((s.name, "rad", False, defl[s.name]))
        out.append((f"{s.name}_cmd", "rad", False, (np.zeros(n), np.eye(m)[j])))
        if s.name in hinge:
            out.append((f"{s.name}_hinge_moment", "N m", True, hinge[s.name]))
        if s.edge == "leading":
            out.append((f"{s.name}_incidence", "rad", False, _combine([(1.0, alpha), (-1.0, defl[s.name])], n, m)))
    return out


def section_system(section: SectionParameters, surfaces: Sequence[Surface]) -> LinearAeroelasticSystem:
    """The typical section with ``surfaces`` as a linear aeroelastic system (module docstring).

    Parameters
    ----------
    section : SectionParameters
    surfaces : sequence of Surface   inputs in this order; states alpha then the compliant ones in order

    Returns
    -------
    LinearAeroelasticSystem
        in SI: K [N m/rad], A [N m/(Pa rad)], B0 [N m/rad], B1 [N m/(Pa rad)].
    """
    surfs = _check_surfaces(surfaces)
    states = ("alpha",) + tuple(s.name for s in surfs if s.compliant)
    n, m = len(states), len(surfs)
    defl = _deflections(surfs, states)
    alpha: _Form = (np.eye(n)[0], np.zeros(m))
    c_l = _combine([(section.cl_alpha, alpha)] + [(s.cl, defl[s.name]) for s in surfs], n, m)
    c_m = _combine([(section.cm_alpha, alpha)] + [(s.cm, defl[s.name]) for s in surfs], n, m)
    K, A, B0, B1 = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, m)), np.zeros((n, m))
    sc, e_c = section.area * section.chord, section.e_over_c
    K[0, 0] = section.k_alpha  # pitch: k_alpha alpha - q S c [(e/c) C_L + C_m] = 0
    A[0], B1[0] = sc * (e_c * c_l[0] + c_m[0]), sc * (e_c * c_l[1] + c_m[1])
    hinge: dict[str, _Form] = {}
    for j, s in enumerate(surfs):
        if not s.has_hinge:
            continue
        ch = _combine([(s.ch_alpha, alpha), (s.ch_self, defl[s.name])]
                      + [(v, defl[o]) for o, v in s.ch_cross.items()], n, m)
        scale = section.span * (s.chord_fraction * section.chord) ** 2  # H = q s c_s^2 C_h
        hinge[s.name] = (scale * ch[0], scale * ch[1])
        if s.compliant:  # k_s delta - q s c_s^2 C_h = k_s u
            i = states.index(s.name)
            K[i, i], B0[i, j] = s.stiffness, s.stiffness
            A[i], B1[i] = hinge[s.name]
    outputs = _outputs(section, surfs, alpha, defl, c_l, hinge)
    p = len(outputs)
    C0, C1, D0, D1 = np.zeros((p, n)), np.zeros((p, n)), np.zeros((p, m)), np.zeros((p, m))
    for k, (_, _, per_q, (cx, cu)) in enumerate(outputs):
        (C1 if per_q else C0)[k], (D1 if per_q else D0)[k] = cx, cu
    return LinearAeroelasticSystem(K=K, A=A, B0=B0, B1=B1, C0=C0, C1=C1, D0=D0, D1=D1, states=states,
                                   inputs=tuple(s.name for s in surfs), outputs=tuple(o[0] for o in outputs),
                                   output_units=tuple(o[1] for o in outputs))


def two_surfaces(d: Derivatives, te_chord_fraction: float, le_chord_fraction: float, *,
                 te_stiffness: float = math.inf, le_stiffness: float = math.inf,
                 te_torque_limit: float | None = None, le_torque_limit: float | None = None
                 ) -> tuple[Surface, Surface]:
    """Today's two surfaces, ``te`` (beta) and ``le`` (gamma), from a :class:`Derivatives` set.

    Stiffnesses [N m/rad] (inf = rigid), torque limits [N m]; derivatives [1/rad].
    """
    te = Surface(name="te", edge="trailing", chord_fraction=te_chord_fraction, cl=d.cl_beta, cm=d.cm_beta,
                 ch_alpha=d.ch_te_alpha, ch_self=d.ch_te_beta, ch_cross={"le": d.ch_te_gamma},
                 stiffness=te_stiffness, torque_limit=te_torque_limit)
    le = Surface(name="le", edge="leading", chord_fraction=le_chord_fraction, cl=d.cl_gamma, cm=d.cm_gamma,
                 ch_alpha=d.ch_le_alpha, ch_self=d.ch_le_gamma, ch_cross={"te": d.ch_le_beta},
                 stiffness=le_stiffness, torque_limit=le_torque_limit)
    return te, le


def system_from_model(m: SectionModel, *, te_torque_limit: float | None = None,
                      le_torque_limit: float | None = None) -> LinearAeroelasticSystem:
    """The two-surface system (te, le) of a :class:`SectionModel` with the linear lift model.

    Reproduces :func:`gearing_opt.model.equilibrium.system_matrices` (rows scaled by k_alpha and the
    servo stiffnesses, q = lambda k_alpha / (S c)) and hence ``response_from_model``.
    """
    if not m.lift.linear:
        raise ValueError("system_from_model needs the linear lift model (lift_model = 'linear')")
    d = m.d
    section = SectionParameters(chord=m.chord, span=m.span, k_alpha=m.k_alpha, e_over_c=m.e_over_c,
                                cl_alpha=d.cl_alpha, cm_alpha=d.cm_alpha, k_h=m.k_h)
    return section_system(section, two_surfaces(d, m.te_chord_fraction, m.le_chord_fraction,
                                                te_stiffness=m.te_stiffness, le_stiffness=m.le_stiffness,
                                                te_torque_limit=te_torque_limit, le_torque_limit=le_torque_limit))


def torque_limits(surfaces: Sequence[Surface]) -> tuple[OutputLimit, ...]:
    """``|<name>_hinge_moment| <= torque_limit`` [N m] for every surface that has a torque limit."""
    return tuple(OutputLimit(f"{s.name}_hinge_moment", s.torque_limit) for s in surfaces if s.torque_limit is not None)
