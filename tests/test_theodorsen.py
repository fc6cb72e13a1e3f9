"""Theodorsen's function and the general unsteady thin-airfoil engine (gearing_opt.dynamics.theodorsen).

Guards against: a wrong Hankel-function formula, a sign or factor error in the unsteady loading, and LE-surface
terms that do not follow from the same theory as the TE ones.
"""

import numpy as np
import pytest

from gearing_opt.aero.thin_airfoil import thin_airfoil_derivatives
from gearing_opt.dynamics.model import static_aero_matrix
from gearing_opt.dynamics.theodorsen import jones_approximation, theodorsen_function, unsteady_thin_airfoil

def theodorsen_flap_loads(k: float, a: float, c: float) -> np.ndarray:
    """Theodorsen's closed-form loads for pitch, plunge and a TE flap, in the units of :class:`UnsteadyThinAirfoil`.

    Written separately from the general engine (Theodorsen 1935, Eqs. for P, M_alpha, M_beta with the T-functions
    T1..T13) so that it can check it. Returns the (3, 3) complex matrix G with rows (lift b, moment about the axis,
    hinge moment) and columns ``(h/b, alpha, beta)``, h UP positive, all per ``2 rho U^2 b^2``.

    Parameters
    ----------
    k : float  reduced frequency [-]
    a : float  elastic axis [semichords]
    c : float  hinge [semichords]
    """
    sq, ac = np.sqrt(1 - c * c), np.arccos(c)
    t1 = -sq * (2 + c * c) / 3 + c * ac
    t3 = -(1 / 8 + c * c) * ac**2 + 0.25 * c * sq * ac * (7 + 2 * c * c) - (1 / 8) * (1 - c * c) * (5 * c * c + 4)
    t4 = -ac + c * sq
    t5 = -(1 - c * c) - ac**2 + 2 * c * sq * ac
    t7 = -(1 / 8 + c * c) * ac + c * sq * (7 + 2 * c * c) / 8
    t8 = -sq * (2 * c * c + 1) / 3 + c * ac
    t9 = 0.5 * (sq**3 / 3 + a * t4)
    t10 = sq + ac
    t11 = ac * (1 - 2 * c) + sq * (2 - c)
    t12 = sq * (2 + c) - ac * (2 * c + 1)
    t13 = 0.5 * (-t7 - (c - a) * t1)
    ck = complex(theodorsen_function(k))
    w = k  # nondimensional: U = b = rho = 1
    out = np.zeros((3, 3), dtype=complex)
    pi = np.pi
    for j, (hup, al, be) in enumerate(((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))):
        hd = -hup  # Theodorsen's h is positive down
        hdot, hdd = 1j * w * hd, -w * w * hd
        ad, add = 1j * w * al, -w * w * al
        bd, bdd = 1j * w * be, -w * w * be
        q = al + hdot + (0.5 - a) * ad + t10 / pi * be + t11 / (2 * pi) * bd
        lift = pi * (hdd + ad - a * add) - t4 * bd - t1 * bdd + 2 * pi * ck * q
        mom = -(pi * (0.5 - a) * ad + pi * (1 / 8 + a * a) * add + (t4 + t10) * be
                + (t1 - t8 - (c - a) * t4 + t11 / 2) * bd - (t7 + (c - a) * t1) * bdd - a * pi * hdd) \
            + 2 * pi * (a + 0.5) * ck * q
        hinge = -((-2 * t9 - t1 + t4 * (a - 0.5)) * ad + 2 * t13 * add + (t5 - t4 * t10) * be / pi
                  - t4 * t11 * bd / (2 * pi) - t3 * bdd / pi - t1 * hdd) - t12 * ck * q
        out[:, j] = np.array([lift, mom, hinge]) / 2.0
    return out


# Theodorsen's function tabulated in Bisplinghoff, Ashley & Halfman, Table 5-1 (F, G), 4 decimals.
TABLE = [(0.1, 0.8319, -0.1723), (0.2, 0.7276, -0.1886), (0.5, 0.5979, -0.1507), (1.0, 0.5394, -0.1003),
         (2.0, 0.5129, -0.0577), (10.0, 0.5006, -0.0124)]


@pytest.mark.parametrize("k, f, g", TABLE)
def test_theodorsen_function_matches_published_table(k: float, f: float, g: float) -> None:
    """C(k) to the table's 4 decimals (tolerance 6e-5)."""
    c = complex(theodorsen_function(k))
    assert c.real == pytest.approx(f, abs=6e-5)
    assert c.imag == pytest.approx(g, abs=6e-5)


def test_theodorsen_limits() -> None:
    """C(0) = 1 (steady) and C -> 1/2 as k -> infinity (apparent-mass limit)."""
    assert complex(theodorsen_function(0.0)) == 1.0
    assert abs(complex(theodorsen_function(1e4)) - 0.5) < 1e-4


def test_jones_approximation_error_is_small() -> None:
    """R.T. Jones' two-pole fit is within 0.016 of C(k) on 0 <= k <= 3 (measured 0.0145 at k = 0.41, 2.3 %)."""
    k = np.linspace(0.0, 3.0, 601)
    err = np.abs(jones_approximation(k) - theodorsen_function(k))
    assert err.max() < 0.016


@pytest.mark.parametrize("seed", range(6))
def test_engine_reproduces_theodorsen_flap_terms(seed: int) -> None:
    """Pitch, plunge and TE-flap loads from the Kussner-Schwarz series equal Theodorsen's T-function closed forms.

    Random axis, hinge and reduced frequency; tolerance 1e-7 (series truncation ~1/N^2, ~1e-9 at N = 5000).
    """
    rng = np.random.default_rng(seed)
    a, c, k = rng.uniform(-0.7, 0.4), rng.uniform(0.2, 0.9), rng.uniform(0.01, 3.0)
    eng = unsteady_thin_airfoil(a, c, -0.8)
    np.testing.assert_allclose(eng.matrix(k)[:3, :3], theodorsen_flap_loads(k, a, c), atol=1e-7)


@pytest.mark.parametrize("seed", range(6))
def test_le_surface_terms_equal_pitch_plus_flap_superposition(seed: int) -> None:
    """The LE droop gamma about xi = d is a nose-down pitch about d plus a TE-type flap hinged at d.

    So its lift and moment (column gamma) and its hinge moment (row gamma, against pitch, plunge and itself) follow
    from Theodorsen's closed forms with the flap hinge at c = d: an independent check of the LE terms, 1e-7.
    """
    rng = np.random.default_rng(100 + seed)
    a, d, k = rng.uniform(-0.5, 0.4), rng.uniform(-0.9, -0.5), rng.uniform(0.01, 3.0)
    eng = unsteady_thin_airfoil(a, 0.6, d).matrix(k)
    th = theodorsen_flap_loads(k, a, d)  # axis a, flap hinged at d
    # column: gamma = -alpha about a + plunge (a - d) + flap(d)
    col = -th[:2, 1] + (a - d) * th[:2, 0] + th[:2, 2]
    np.testing.assert_allclose(eng[:2, 3], col, atol=1e-7)
    # row: GF of zeta = (xi - d) on xi < d  =  -(moment about d) + flap hinge moment at d
    thd = theodorsen_flap_loads(k, d, d)  # axis at d: its moment row is the moment about d
    # motions expressed with axis d: pitch about a = pitch about d + an upward plunge (a - d) b per unit alpha
    row_h = -thd[1, 0] + thd[2, 0]
    row_alpha = (-thd[1, 1] + thd[2, 1]) + (a - d) * (-thd[1, 0] + thd[2, 0])
    row_gamma_self = (-(-thd[1, 1] + thd[2, 1]) + (-thd[1, 2] + thd[2, 2]))
    np.testing.assert_allclose(eng[3, 0], row_h, atol=1e-7)
    np.testing.assert_allclose(eng[3, 1], row_alpha, atol=1e-7)
    np.testing.assert_allclose(eng[3, 3], row_gamma_self, atol=1e-7)


@pytest.mark.parametrize("f_le, f_te, a", [(0.15, 0.20, -0.3), (0.1, 0.3, 0.2), (0.25, 0.15, -0.6)])
def test_quasi_steady_limit_is_glauert(f_le: float, f_te: float, a: float) -> None:
    """At k = 0 the engine's loads are Glauert's derivatives (aero/thin_airfoil.py), all 12 of them, to 1e-8."""
    eng = unsteady_thin_airfoil(a, 1 - 2 * f_te, -1 + 2 * f_le)
    d = thin_airfoil_derivatives(f_le, f_te)
    expected = static_aero_matrix(d, 0.5 * (a + 0.5), f_te, f_le)
    np.testing.assert_allclose(eng.steady(), expected, atol=1e-8)
    np.testing.assert_allclose(eng.matrix(0.0), expected, atol=1e-8)


def test_rejects_bad_geometry() -> None:
    with pytest.raises(ValueError, match="must be in"):
        unsteady_thin_airfoil(1.2, 0.6, -0.7)
    with pytest.raises(ValueError, match="ahead of the TE hinge"):
        unsteady_thin_airfoil(0.0, -0.5, -0.2)
    with pytest.raises(ValueError, match=">= 0"):
        theodorsen_function(-1.0)
