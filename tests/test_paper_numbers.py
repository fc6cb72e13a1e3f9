"""Every number of physics.md ("Numbers the paper gives") reproduced to the precision the paper prints.

The tolerance is half a unit in the paper's last printed digit, so a test fails when the model
rounds to another printed value.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import gearing_opt as go
from gearing_opt.aero.paper import paper_derivatives, paper_standard_errors, paper_system_parameters


def half_ulp(printed: str) -> float:
    """Half a unit in the last printed digit of ``printed``."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return 0.5 * 10.0 ** (-decimals)


def assert_printed(value: float, printed: str) -> None:
    assert abs(value - float(printed)) <= half_ulp(printed) + 1e-12, f"{value} does not print as {printed}"


def test_table1_read_from_data():
    """Table 1 values are read from data/, as the paper prints them."""
    t1 = paper_system_parameters()
    assert t1["chord_m"] == 0.3810 and t1["span_m"] == 0.5945
    assert t1["k_h_N_per_m"] == 2844 and t1["k_alpha_Nm_per_rad"] == 7.445
    assert t1["f_le"] == 0.15 and t1["f_te"] == 0.20


def test_table2_both_columns():
    """Table 2, numerical and experimental columns with standard errors (per rad)."""
    num = paper_derivatives("paper-numerical")
    exp = paper_derivatives("paper-experimental")
    assert (num.cl_alpha, num.cl_beta, num.cm_beta, num.cl_gamma, num.cm_gamma) == (6.757, 3.774, -0.6719, -0.1566, -0.1005)
    assert (exp.cl_alpha, exp.cl_beta, exp.cm_beta, exp.cl_gamma, exp.cm_gamma) == (6.441, 3.051, -0.5133, -0.1717, -0.1126)
    se = paper_standard_errors()
    assert se.std_error["cl_alpha"] == 0.03290 and se.r_squared["cm_gamma"] == 0.8979


def test_reversal_free_gearing(paper_m):
    """r_REV->inf = -C_m_beta / C_m_gamma = -6.686 (text after Eq. 5, Fig. 3)."""
    assert_printed(go.gearing_reversal_free(paper_m.derivatives), "-6.686")


@pytest.mark.parametrize("e_over_c, printed", [(-0.08595, "-11.45"), (0.0, "-6.686"), (0.06365, "-3.908")])
def test_rigid_gearing(e_over_c, printed):
    """r_Leff=1 (Eq. 21): -11.45, -6.686, -3.908 for the three elastic-axis positions (Figs. 4-6)."""
    d = paper_derivatives("paper-numerical")
    assert_printed(go.gearing_rigid(d, e_over_c), printed)


def test_divergence_lambda_and_speed(paper_p):
    """lambda_DIV = 2.325 at U = 18.1 m/s for e/c = 0.06365 (Eq. 9, Fig. 6)."""
    lam_div = go.lambda_divergence(paper_p.derivatives, paper_p.section.e_over_c)
    assert_printed(lam_div, "2.325")
    assert_printed(float(go.velocity_from_lambda(paper_p.section, lam_div)), "18.1")
    # the direct solve agrees: the rigid system's divergence eigenvalue
    assert go.lambda_divergence_effective(paper_p) == pytest.approx(lam_div, rel=1e-12)


@pytest.mark.parametrize("u, printed", [(12.7, "1.145"), (13.4, "1.275")])
def test_flutter_speeds_as_lambda(paper_m, u, printed):
    """U_FLUT = 12.7 m/s <-> lambda = 1.145 and 13.4 m/s <-> 1.275 with rho = 1.225 (Eq. 6)."""
    assert_printed(float(go.lambda_from_velocity(paper_m.section, u)), printed)


def test_no_divergence_for_e_le_zero(paper_m, paper_0):
    """Divergence needs e > 0 (text after Eq. 9): lambda_DIV is inf for e <= 0."""
    assert math.isinf(go.lambda_divergence(paper_m.derivatives, -0.08595))
    assert math.isinf(go.lambda_divergence(paper_0.derivatives, 0.0))
    assert math.isinf(go.lambda_divergence_effective(paper_0))


def test_reversal_independent_of_elastic_axis(paper_m, paper_0):
    """Fig. 5 text: the same reversal pressures for e/c = -0.08595 and 0 (Eq. 7 has no e)."""
    for r in (0.0, -2.0, -6.0, 1.0):
        lam = go.lambda_reversal(paper_m.derivatives, r)
        assert go.lambda_reversal(paper_0.derivatives, r) == lam
        assert go.lift_effectiveness(paper_m.derivatives, -0.08595, lam, r) == pytest.approx(0.0, abs=1e-12)
        assert go.lift_effectiveness(paper_0.derivatives, 0.0, lam, r) == pytest.approx(0.0, abs=1e-12)


def test_lbeta_reverses_at_lambda_rev(paper_m):
    """Fig. 3: L_beta = 0 at lambda_REV for r = 0, -2, -6; positive below it."""
    for r in (0.0, -2.0, -6.0):
        lam_rev = go.lambda_reversal(paper_m.derivatives, r)
        lb = go.control_power(paper_m, np.array([0.5 * lam_rev, lam_rev]), r)
        assert lb[0] > 0 and abs(lb[1]) < 1e-9
