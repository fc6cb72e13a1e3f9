"""Thin-airfoil derivatives: closed forms against independent numerical integration.

The closed forms of ``gearing_opt.aero.thin_airfoil`` come from integrating the Glauert loading by
parts. Here the same loading is (a) checked to be *the* thin-airfoil solution (flow tangency on the
deflected mean line, evaluated as a Cauchy principal-value integral by QUADPACK) and (b) integrated
numerically for lift, moment and both hinge moments. Agreement to 1e-6 (issue 3, "Must show")
guards against algebra slips in the by-parts integration, in particular the two cross terms.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate

from gearing_opt.aero.thin_airfoil import thin_airfoil_derivatives

FRACTIONS = [(0.15, 0.20), (0.10, 0.30), (0.25, 0.10), (0.05, 0.45), (0.40, 0.40)]


def _angles(e_l: float, e_t: float) -> tuple[float, float]:
    return math.acos(1 - 2 * e_l), math.acos(2 * e_t - 1)


def _loading_sin(th: float, alpha: float, beta: float, gamma: float, e_l: float, e_t: float) -> float:
    """Glauert loading dCp(theta) (lower minus upper) times sin(theta), finite at the leading edge."""
    th_l, th_t = _angles(e_l, e_t)
    a0 = alpha + beta * (math.pi - th_t) / math.pi - gamma * th_l / math.pi

    def kern(ths: float) -> float:
        return math.log(abs(math.sin((th + ths) / 2) / math.sin((th - ths) / 2)))

    # cot(th/2) sin(th) = 1 + cos(th)
    return 4 * (
        a0 * (1 + math.cos(th))
        + math.sin(th) * (beta / math.pi * kern(th_t) + gamma / math.pi * kern(th_l))
    )


def _slope(x: float, alpha: float, beta: float, gamma: float, e_l: float, e_t: float) -> float:
    """Mean-line slope dz/dx of the section with deflected surfaces (x in chords)."""
    s = 0.0
    if x > 1 - e_t:
        s -= beta
    if x < e_l:
        s += gamma
    return s


def _integrate_theta(f, breaks) -> float:
    total = 0.0
    for lo, hi in zip(breaks[:-1], breaks[1:]):
        total += integrate.quad(f, lo, hi, epsabs=1e-13, epsrel=1e-12, limit=400)[0]
    return total


def _numerical_coefficients(alpha, beta, gamma, e_l, e_t):
    """C_l, C_m(c/4), C_h_te, C_h_le by quadrature of the loading over x = (1 - cos th)/2."""
    th_l, th_t = _angles(e_l, e_t)

    def dcp_dx(th):  # dCp dx/dth; the sin(th) removes the leading-edge singularity
        return _loading_sin(th, alpha, beta, gamma, e_l, e_t) / 2

    def x(th):
        return (1 - math.cos(th)) / 2

    cl = _integrate_theta(dcp_dx, [0, th_l, th_t, math.pi])
    cm = -_integrate_theta(lambda t: dcp_dx(t) * (x(t) - 0.25), [0, th_l, th_t, math.pi])
    ch_te = -_integrate_theta(lambda t: dcp_dx(t) * (x(t) - (1 - e_t)), [th_t, math.pi]) / e_t**2
    ch_le = -_integrate_theta(lambda t: dcp_dx(t) * (e_l - x(t)), [0, th_l]) / e_l**2
    return cl, cm, ch_te, ch_le


@pytest.mark.parametrize("e_l,e_t", FRACTIONS)
@pytest.mark.parametrize("unit", ["alpha", "beta", "gamma"])
def test_loading_is_thin_airfoil_solution(e_l, e_t, unit):
    """Flow tangency (1/4pi) PV int dCp/(x0 - x) dx = alpha - dz/dx at interior points, to 1e-6.

    The principal value is taken in theta by subtracting the pole analytically.

    Guards the loading that the closed forms integrate (Anderson Eq. 4.18 with dCp = 2 gamma/V).
    """
    alpha, beta, gamma = (float(unit == n) for n in ("alpha", "beta", "gamma"))
    th_l, th_t = _angles(e_l, e_t)
    for th0 in np.linspace(0.3, math.pi - 0.3, 7):
        if min(abs(th0 - th_l), abs(th0 - th_t)) < 0.05:
            continue
        x0 = (1 - math.cos(th0)) / 2

        # x0 - x = (cos th - cos th0)/2; write the kernel as g(th) / (th - th0) .
        def g(th):
            ratio = (th - th0) / (math.cos(th) - math.cos(th0)) if th != th0 else -1 / math.sin(th0)
            return _loading_sin(th, alpha, beta, gamma, e_l, e_t) / 2 * 2 * ratio

        breaks = sorted({0.0, th_l, th_t, math.pi})
        pv = 0.0
        for lo, hi in zip(breaks[:-1], breaks[1:]):
            if lo < th0 < hi:  # subtract the pole: PV int g/(t - t0) = int (g - g0)/(t - t0) + g0 ln
                g0 = g(th0)
                pv += integrate.quad(
                    lambda t: (g(t) - g0) / (t - th0) if t != th0 else 0.0,
                    lo, hi, points=[th0], epsabs=1e-12, limit=400,
                )[0]
                pv += g0 * math.log((hi - th0) / (th0 - lo))
            else:
                pv += integrate.quad(lambda t: g(t) / (t - th0), lo, hi, epsabs=1e-12, limit=400)[0]
        lhs = pv / (4 * math.pi)
        rhs = alpha - _slope(x0, alpha, beta, gamma, e_l, e_t)
        assert lhs == pytest.approx(rhs, abs=1e-6)


@pytest.mark.parametrize("e_l,e_t", FRACTIONS)
def test_closed_forms_equal_numerical_integration(e_l, e_t):
    """All twelve derivatives equal quadrature of the loading to 1e-6 (issue 3 "Must show")."""
    d = thin_airfoil_derivatives(e_l, e_t)
    for unit in ("alpha", "beta", "gamma"):
        args = tuple(float(unit == n) for n in ("alpha", "beta", "gamma"))
        cl, cm, ch_te, ch_le = _numerical_coefficients(*args, e_l, e_t)
        cl_name = "cl_" + unit
        assert getattr(d, cl_name) == pytest.approx(cl, abs=1e-6), cl_name
        cm_name = "cm_" + unit
        assert getattr(d, cm_name) == pytest.approx(cm, abs=1e-6), cm_name
        assert getattr(d, "ch_te_" + unit) == pytest.approx(ch_te, abs=1e-6), "ch_te_" + unit
        assert getattr(d, "ch_le_" + unit) == pytest.approx(ch_le, abs=1e-6), "ch_le_" + unit


def test_values_of_issue_research_notes():
    """Issue 2 research notes, to the digits printed: TE (E=0.20) -0.499, -0.923, ~-0.008;
    LE (E=0.15) -13.56, +2.64, ~-4.14. Also the textbook lift slope 2 pi and C_m_alpha = 0."""
    d = thin_airfoil_derivatives(0.15, 0.20)
    assert d.ch_te_alpha == pytest.approx(-0.499, abs=5e-4)
    assert d.ch_te_beta == pytest.approx(-0.923, abs=5e-4)
    assert d.ch_te_gamma == pytest.approx(-0.008, abs=5e-4)
    assert d.ch_le_alpha == pytest.approx(-13.56, abs=5e-3)
    assert d.ch_le_gamma == pytest.approx(2.64, abs=5e-3)
    assert d.ch_le_beta == pytest.approx(-4.14, abs=5e-3)
    assert d.cl_alpha == pytest.approx(2 * math.pi)
    assert d.cm_alpha == 0.0
    assert d.source == "thin-airfoil" and d.hinge_source == "thin-airfoil"


def test_signs_follow_conventions():
    """physics.md: with gamma LE-down positive, C_l_gamma and C_m_gamma are negative (paper Table 2)."""
    d = thin_airfoil_derivatives(0.15, 0.20)
    assert d.cl_beta > 0 and d.cm_beta < 0
    assert d.cl_gamma < 0 and d.cm_gamma < 0
    assert d.ch_le_gamma > 0  # overbalanced LE surface


@pytest.mark.parametrize("bad", [0.0, 0.5, -0.1, 0.7, float("nan"), "x"])
def test_fraction_out_of_range_is_error(bad):
    """Chord fractions outside (0, 0.5) raise ValueError naming the value."""
    with pytest.raises(ValueError, match="le_chord_fraction"):
        thin_airfoil_derivatives(bad, 0.2)
    with pytest.raises(ValueError, match="te_chord_fraction"):
        thin_airfoil_derivatives(0.15, bad)
