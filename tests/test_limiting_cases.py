"""Limiting cases handled on purpose (issue 2): e = 0, C_m_beta + r C_m_gamma = 0, lambda at
lambda_DIV. Each gives a defined result (inf, or the analytic limit) or a clear error, never NaN."""

from __future__ import annotations

import math

import numpy as np
import pytest

import gearing_opt as go

from .conftest import make_problem


def test_e_zero_divergence_inf_and_rigid_equals_reversal_free():
    p = make_problem(section={"e_over_c": 0.0})
    d = p.derivatives
    assert math.isinf(go.lambda_divergence(d, 0.0))
    assert go.gearing_rigid(d, 0.0) == go.gearing_reversal_free(d)


def test_reversal_free_gearing_gives_infinite_reversal_lambda():
    """C_m_beta + r C_m_gamma = 0 -> lambda_REV = inf (not a division error), L_eff finite."""
    d = make_problem().derivatives
    r = go.gearing_reversal_free(d)
    assert go.lambda_reversal(d, r) == math.inf
    assert go.lambda_reversal(d, np.array([0.0, r]))[1] == math.inf
    exact = -d.cm_beta / d.cm_gamma
    leff = go.lift_effectiveness(d, -0.08595, np.array([0.0, 0.5, 1.0]), exact)
    assert np.all(np.isfinite(leff))
    # with e < 0 and reversal suppressed, L_eff still decays with q (text after Eq. 19)
    assert leff[0] == 1.0 and leff[2] < leff[1] < 1.0


def test_lambda_at_divergence_is_inf_or_limit():
    """At lambda = lambda_DIV: L_eff is +/-inf for an ordinary gearing, 1 at the rigid gearing."""
    d = make_problem().derivatives
    e = 0.06365
    lam_div = go.lambda_divergence(d, e)
    assert math.isinf(go.lift_effectiveness(d, e, lam_div, 0.0))
    assert go.lift_effectiveness(d, e, lam_div, go.gearing_rigid(d, e)) == pytest.approx(1.0)


def test_direct_solve_at_divergence_raises_clear_error():
    p = make_problem(section={"e_over_c": 0.06365})
    lam_div = go.lambda_divergence(p.derivatives, 0.06365)
    with pytest.raises(ValueError, match="singular at lambda"):
        go.static_response(p, lam_div, 0.01, 0.0)


def test_no_finite_reversal_free_gearing_when_cm_gamma_zero():
    d = make_problem().derivatives.replace(cm_gamma=0.0)
    with pytest.raises(ValueError, match="cm_gamma = 0"):
        go.gearing_reversal_free(d)
    assert math.isfinite(go.lambda_reversal(d, 0.0))  # r = 0 still has a reversal pressure


def test_effective_divergence_with_overbalanced_le_even_for_negative_e():
    """physics.md: with C_h_gamma > 0 (thin-airfoil, f_LE = 0.15) the compliant system can diverge
    even where e <= 0; the rigid-servo system cannot."""
    rigid = make_problem()
    soft = make_problem(actuators={"te_stiffness": 0.5, "le_stiffness": 1.0})
    assert soft.derivatives.ch_le_gamma > 0
    assert math.isinf(go.lambda_divergence_effective(rigid))
    lam_eff = go.lambda_divergence_effective(soft)
    assert 0 < lam_eff < 5
    # the system really is singular there: the response grows without bound approaching it
    r1 = go.static_response(soft, 0.9 * lam_eff, 0.01, -0.02)
    r2 = go.static_response(soft, 0.999 * lam_eff, 0.01, -0.02)
    assert abs(r2.gamma) > 20 * abs(r1.gamma)


@pytest.mark.parametrize("kte, kle, e_over_c", [(0.5, 1.2, -0.08595), (0.3, 0.6, 0.0), (2.0, 0.8, 0.06365),
                                                (0.8, "inf", 0.06365)])
def test_effective_divergence_is_smallest_root_of_determinant(kte, kle, e_over_c):
    """lambda_divergence_effective (eigenvalues of M) equals the smallest positive root of
    det A(lambda), found independently by a sign scan plus Brent's method."""
    from scipy.optimize import brentq

    from gearing_opt.model import SectionModel, system_matrices

    p = make_problem(section={"e_over_c": e_over_c}, actuators={"te_stiffness": kte, "le_stiffness": kle})
    m = SectionModel.from_problem(p)
    det = lambda lam: float(np.linalg.det(system_matrices(m, np.asarray(lam))[0]))  # noqa: E731
    grid = np.linspace(0.0, 6.0, 6001)
    values = np.linalg.det(system_matrices(m, grid)[0])
    change = np.nonzero(np.sign(values[1:]) != np.sign(values[:-1]))[0]
    expected = brentq(det, grid[change[0]], grid[change[0] + 1], xtol=1e-14) if change.size else math.inf
    got = go.lambda_divergence_effective(p)
    assert got == pytest.approx(expected, rel=1e-9)
    if e_over_c == 0.06365 and kle == "inf":
        # a soft TE alone moves divergence away from the rigid value 2.325
        assert got != pytest.approx(go.lambda_divergence(p.derivatives, e_over_c), rel=1e-3)


def test_negative_or_nonfinite_lambda_is_an_error():
    p = make_problem()
    for bad in (-1.0, np.nan, np.inf):
        with pytest.raises(ValueError, match="lambda must be finite and >= 0"):
            go.static_response(p, bad, 0.01, 0.0)
        with pytest.raises(ValueError, match="lambda must be finite and >= 0"):
            go.lift_effectiveness(p.derivatives, -0.08595, bad, 0.0)


def test_rigid_gearing_never_reverses_even_where_eq7_gives_lambda_div():
    """At the rigid gearing Eq. (7)'s root equals lambda_DIV (a 0/0 of Eq. 15, L_eff = 1 throughout):
    reports quote no reversal there (third review)."""
    from gearing_opt.model.closed_forms import reversal_pressure

    d = make_problem().derivatives
    e = 0.06365
    r = go.gearing_rigid(d, e)
    assert go.lambda_reversal(d, r) == pytest.approx(go.lambda_divergence(d, e), rel=1e-12)
    assert math.isinf(reversal_pressure(d, r, e))
    assert reversal_pressure(d, 0.0, e) == pytest.approx(go.lambda_reversal(d, 0.0))
    np.testing.assert_allclose(go.lift_effectiveness(d, e, np.array([0.5, 2.0, 2.3]), r), 1.0, rtol=1e-12)
