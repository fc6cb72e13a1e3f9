"""Glauert thin-airfoil derivatives of a section with a leading- and a trailing-edge surface.

Derivation (linear thin-airfoil theory, chord ``c = 1``, ``x = (1 - cos th) / 2``)
---------------------------------------------------------------------------------
The TE surface of chord fraction ``E_t`` hinges at ``x_t = 1 - E_t`` (``cos th_t = 2 E_t - 1``);
deflected TE down by ``beta`` it adds the camber slope ``dz/dx = -beta`` for ``x > x_t``. The LE
surface of chord fraction ``E_l`` hinges at ``x_l = E_l`` (``cos th_l = 1 - 2 E_l``); drooped by
``gamma`` (LE down positive) it adds ``dz/dx = +gamma`` for ``x < x_l``. Glauert's coefficients
(Anderson, *Fundamentals of Aerodynamics*, Sec. 4.8) are then

    A0 = alpha + beta (pi - th_t) / pi - gamma th_l / pi,
    An = (2 / (pi n)) [beta sin(n th_t) + gamma sin(n th_l)],  n >= 1,

and, summing ``sum_n 2 sin(n th_s) sin(n th) / n = L(th, th_s)`` with
``L(th, th_s) = ln|sin((th + th_s)/2) / sin((th - th_s)/2)|``, the loading ``dCp = Cp_lower - Cp_upper`` is

    dCp(th) = 4 [A0 cot(th/2) + (beta/pi) L(th, th_t) + (gamma/pi) L(th, th_l)].

Lift and quarter-chord moment follow from ``C_l = pi (2 A0 + A1)`` and ``C_m = (pi/4)(A2 - A1)``:

    C_l_alpha = 2 pi,  C_l_beta = 2 (pi - th_t) + 2 sin th_t,  C_l_gamma = -2 (th_l - sin th_l),
    C_m_beta = (sin th_t / 2)(cos th_t - 1),  C_m_gamma = (sin th_l / 2)(cos th_l - 1).

Hinge moments. An upward load aft of the TE hinge opposes TE-down deflection, one ahead of the LE
hinge opposes LE-down deflection, so with the convention "positive aids positive deflection"

    C_h_te = -(1/E_t^2) int_{x_t}^1 dCp (x - x_t) dx,   C_h_le = -(1/E_l^2) int_0^{x_l} dCp (x_l - x) dx.

The ``cot(th/2)`` term integrates to ``J`` (the ``I`` of the research notes of issue 2):

    J_te = [(pi - th_t)(2 cos th_t - 1) + sin th_t (2 - cos th_t)] / 2,
    J_le = [th_l (1 - 2 cos th_l) + sin th_l (2 - cos th_l)] / 2.

The logarithmic terms are integrated by parts (the moment arm integrates to ``(cos th - cos th_h)^2 / 2``,
which vanishes at the hinge; ``L`` vanishes at ``th = 0`` and ``th = pi``; ``dL/dth = sin th_s / (cos th -
cos th_s)``); with ``a = cos th_h`` (the surface's own hinge) and ``b = cos th_s`` (the step's hinge)

    K_te(th_s) = -(sin th_s / 2 pi) [ -b pi + 2 (b - a) pi - F(th_t) ],
    K_le(th_s) =  (sin th_s / 2 pi) [ F(th_l) ],
    F(th) = sin th - b th + 2 (b - a) th + (b - a)^2 L(th, th_s) / sin th_s,

(the ``(b - a)^2 L`` term is zero for a surface's own step). Then, per radian,

    C_h_te_alpha = -J_te / E_t^2,
    C_h_te_beta  = -[((pi - th_t)/pi) J_te + K_te(th_t)] / E_t^2,
    C_h_te_gamma = -[(-th_l/pi) J_te + K_te(th_l)] / E_t^2,

and likewise for the LE surface with ``J_le`` and ``K_le``. At ``E_t = 0.20``, ``E_l = 0.15`` these are
-0.499, -0.923, -0.008 (TE) and -13.56, -4.14, +2.64 (LE): the LE surface is overbalanced
(``C_h_le_gamma > 0``) and its cross term with the TE surface is large.

References
----------
Platanitis & Strganac, Eqs. (2a), (2b); Glauert, *The Elements of Aerofoil and Airscrew Theory*
(1926), Ch. 7-8; issue 2 research notes (the diagonal hinge terms).
"""

from __future__ import annotations

import math

from gearing_opt.aero.derivatives import Derivatives
from gearing_opt.options import SURFACE_EDGES as EDGES

__all__ = ["thin_airfoil_derivatives", "check_chord_fraction", "hinge_slope", "MIN_CHORD_FRACTION",
           "MAX_CHORD_FRACTION", "EDGES"]

#: the smallest surface chord fraction [-]: below 1 % a surface is no control surface, and the Glauert
#: forms divide by quantities that vanish with the fraction (1e-300 ended in ZeroDivisionError)
MIN_CHORD_FRACTION = 0.01
#: the edges of :func:`hinge_slope`
#: surfaces must not overlap: each is shorter than half the chord (open bound) [-]
MAX_CHORD_FRACTION = 0.5


def check_chord_fraction(name: str, value: float, upper: float = MAX_CHORD_FRACTION) -> float:
    """Validate a control-surface chord fraction.

    Parameters
    ----------
    name : str
        Name used in the error message.
    value : float
        Chord fraction of the surface [-]; must lie in [0.01, upper) (``MIN_CHORD_FRACTION``).
    upper : float
        Open upper bound [-]; ``MAX_CHORD_FRACTION`` (0.5, two surfaces that must not overlap) by default.

    Returns
    -------
    float
        ``value`` as a float.

    Raises
    ------
    ValueError
        If ``value`` is not a finite number in [0.01, upper).
    """
    allowed = f"[{MIN_CHORD_FRACTION:g}, {upper:g})"
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number in {allowed}, got {value!r}") from None
    if not (MIN_CHORD_FRACTION <= v < upper):  # NaN fails it too
        raise ValueError(f"{name} must be in {allowed}, got {value!r}")
    return v


def _log_kernel(th: float, th_s: float) -> float:
    """``L(th, th_s) = ln|sin((th+th_s)/2) / sin((th-th_s)/2)|`` (0 at th = 0 and pi)."""
    return math.log(abs(math.sin(0.5 * (th + th_s)) / math.sin(0.5 * (th - th_s))))


def _f_term(th: float, th_hinge: float, th_s: float) -> float:
    a, b = math.cos(th_hinge), math.cos(th_s)
    value = math.sin(th) - b * th + 2.0 * (b - a) * th
    if th_s != th_hinge:
        value += (b - a) ** 2 * _log_kernel(th, th_s) / math.sin(th_s)
    return value


def _k_te(th_t: float, th_s: float) -> float:
    """Hinge integral over the TE surface of the loading ``(4/pi) L(th, th_s)`` times the arm."""
    a, b = math.cos(th_t), math.cos(th_s)
    bracket = -b * math.pi + 2.0 * (b - a) * math.pi - _f_term(th_t, th_t, th_s)
    return -math.sin(th_s) / (2.0 * math.pi) * bracket


def _k_le(th_l: float, th_s: float) -> float:
    """Hinge integral over the LE surface of the loading ``(4/pi) L(th, th_s)`` times the arm."""
    return math.sin(th_s) / (2.0 * math.pi) * _f_term(th_l, th_l, th_s)


def thin_airfoil_derivatives(le_chord_fraction: float, te_chord_fraction: float) -> Derivatives:
    """All twelve thin-airfoil derivatives of a section with LE and TE surfaces.

    Parameters
    ----------
    le_chord_fraction : float
        LE surface chord over airfoil chord, ``E_l`` in (0, 0.5) [-].
    te_chord_fraction : float
        TE surface chord over airfoil chord, ``E_t`` in (0, 0.5) [-].

    Returns
    -------
    Derivatives
        Lift, quarter-chord moment and hinge-moment slopes [1/rad], ``source`` and
        ``hinge_source`` both ``"thin-airfoil"``. Conventions: beta TE down positive, gamma LE
        down positive, moments nose up positive, hinge moments on ``q s c_f^2`` positive aiding
        the surface's positive deflection. The formulas are derived in the module docstring.

    Raises
    ------
    ValueError
        If a chord fraction is outside (0, 0.5).

    References
    ----------
    Platanitis & Strganac, Eqs. (2a), (2b); Glauert (1926); Anderson, Sec. 4.8.
    """
    e_l = check_chord_fraction("le_chord_fraction", le_chord_fraction)
    e_t = check_chord_fraction("te_chord_fraction", te_chord_fraction)
    th_l, th_t = math.acos(1.0 - 2.0 * e_l), math.acos(2.0 * e_t - 1.0)
    ct, st = math.cos(th_t), math.sin(th_t)
    cl_, sl = math.cos(th_l), math.sin(th_l)
    hinge = {f"ch_{s}_{angle}": _hinge_slope(edge, th_s, e_s, b_edge, th_b)
             for s, edge, th_s, e_s in (("te", "trailing", th_t, e_t), ("le", "leading", th_l, e_l))
             for angle, b_edge, th_b in (("alpha", None, 0.0), ("beta", "trailing", th_t), ("gamma", "leading", th_l))}
    return Derivatives(
        cl_alpha=2.0 * math.pi,
        cl_beta=2.0 * (math.pi - th_t) + 2.0 * st,
        cm_beta=0.5 * st * (ct - 1.0),
        cl_gamma=-2.0 * (th_l - sl),
        cm_gamma=0.5 * sl * (cl_ - 1.0),
        cm_alpha=0.0,
        **hinge,
        source="thin-airfoil",
        hinge_source="thin-airfoil",
    )


def _hinge_slope(a_edge: str, th_a: float, a_cf: float, b_edge: str | None, th_b: float) -> float:
    """``C_h_ab = -[A0_b J_a + K_a(th_b)] / a_cf^2`` for hinge angles [rad]; ``b_edge=None`` is pitch (A0 = 1, no K)."""
    ca, sa = math.cos(th_a), math.sin(th_a)
    if a_edge == "trailing":
        j_a = 0.5 * ((math.pi - th_a) * (2.0 * ca - 1.0) + sa * (2.0 - ca))
    else:
        j_a = 0.5 * (th_a * (1.0 - 2.0 * ca) + sa * (2.0 - ca))
    if b_edge is None:
        return -j_a / a_cf**2
    a0_b = (math.pi - th_b) / math.pi if b_edge == "trailing" else -th_b / math.pi
    k_a = _k_te(th_a, th_b) if a_edge == "trailing" else _k_le(th_a, th_b)
    return -(a0_b * j_a + k_a) / a_cf**2


def _edge_hinge_angle(what: str, edge: str, chord_fraction: float) -> float:
    """Glauert angle of the hinge of a surface of ``chord_fraction`` at ``edge`` (ValueError naming ``what``)."""
    if edge not in EDGES:
        raise ValueError(f"{what}_edge must be one of {', '.join(EDGES)}, got {edge!r}")
    e = check_chord_fraction(f"{what}_cf", chord_fraction, upper=1.0)
    return math.acos(2.0 * e - 1.0) if edge == "trailing" else math.acos(1.0 - 2.0 * e)


def hinge_slope(a_edge: str, a_cf: float, b_edge: str, b_cf: float) -> float:
    """Thin-airfoil slope of surface a's hinge moment with surface b's deflection, any two surfaces.

    Surface a hinges at ``x_a`` (``1 - a_cf`` at the trailing edge, ``a_cf`` at the leading edge); its hinge
    moment is taken about that hinge over its own chord (for a flap, the load on a tab inside its chord
    included). Surface b adds the camber slope ``-delta_b`` aft of its hinge (trailing edge) or ``+delta_b``
    ahead of it (leading edge), at any chord fraction: on the other edge, on the same edge (a tab inside a
    flap's chord, or the flap around a tab), or b = a (the self term).

    Its loading is ``dCp = 4 delta_b [A0_b cot(th/2) + L(th, th_b) / pi]`` with ``A0_b = (pi - th_b)/pi``
    (trailing) or ``-th_b/pi`` (leading); the hinge integral of ``L`` by parts has the antiderivative
    ``F`` of the module docstring wherever ``th_b`` lies, inside a's chord included (there the integral
    after the parts is a principal value, and the antiderivative is continuous across ``th_b``), so

        C_h_ab = -[A0_b J_a + K_a(th_b)] / a_cf^2,

    the same closed form as :func:`thin_airfoil_derivatives`' six hinge slopes (which it reproduces:
    ``ch_te_beta``, ``ch_te_gamma``, ``ch_le_beta``, ``ch_le_gamma``). docs/aero.md gives the derivation.

    Parameters
    ----------
    a_edge, b_edge : "trailing" | "leading"
    a_cf, b_cf : float   chord fractions [-], in [0.01, 1)

    Returns
    -------
    float   [1/rad], on ``q s c_a^2`` (c_a = a_cf c), positive aiding a's positive deflection (trailing edge
            down, leading edge down)

    Raises
    ------
    ValueError   an unknown edge or a chord fraction outside [0.01, 1)
    """
    th_a = _edge_hinge_angle("a", a_edge, a_cf)
    return _hinge_slope(a_edge, th_a, float(a_cf), b_edge, _edge_hinge_angle("b", b_edge, b_cf))
