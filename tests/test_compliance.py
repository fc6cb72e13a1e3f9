"""Actuator compliance (physics.md, paper Fig. 8 and its text): with thin-airfoil hinge moments and
soft servos the TE falls short of its command, the LE goes beyond it, and a commanded r = -2 reads
more negative as q grows. The shipped compliant problem's stiffnesses were chosen to reproduce the
paper's magnitudes (TE short by 1-2 deg, LE beyond by 2-7 deg); the bands below are the paper's,
widened to where a single stiffness pair can meet them (see the problem's description)."""

from __future__ import annotations

import numpy as np
import pytest

import gearing_opt as go

from .conftest import PROBLEMS


@pytest.fixture(scope="module")
def compliant():
    return go.load_problem(PROBLEMS / "paper-ec-m0.08595-compliant.toml")


def test_hinge_coefficients_are_thin_airfoil(compliant):
    """Issue 2 research notes: C_h_alpha, C_h_beta of the TE (E = 0.20) and C_h_alpha, C_h_gamma of the
    LE (E = 0.15) as printed (3 or 4 significant figures); the LE cross term is large (about -4.14)."""
    d = compliant.derivatives
    assert d.ch_te_alpha == pytest.approx(-0.499, abs=5e-4)
    assert d.ch_te_beta == pytest.approx(-0.923, abs=5e-4)
    assert d.ch_le_alpha == pytest.approx(-13.56, abs=5e-3)
    assert d.ch_le_gamma == pytest.approx(2.64, abs=5e-3)
    assert d.ch_le_beta == pytest.approx(-4.14, abs=5e-3)
    assert d.ch_te_gamma == pytest.approx(-0.008, abs=5e-4)


def test_observed_gearing_drifts(compliant):
    """Commanded gamma/beta = -10/5 deg over lambda 0.2..1.1: TE actual below commanded, LE actual
    beyond commanded, both growing with q; r_obs more negative than -2 and monotonically drifting."""
    lam = np.linspace(0.2, 1.1, 10)
    resp = go.static_response(compliant, lam, np.radians(5.0), np.radians(-10.0))
    te_short = 5.0 - np.degrees(resp.beta)
    le_beyond = np.degrees(-resp.gamma) - 10.0
    assert np.all(te_short > 0) and np.all(np.diff(te_short) > 0)
    assert np.all(le_beyond > 0) and np.all(np.diff(le_beyond) > 0)
    assert 0.3 <= te_short.min() and te_short.max() <= 2.0
    assert 1.0 <= le_beyond.min() and le_beyond.max() <= 7.0
    r_obs = go.observed_gearing(compliant, lam, -2.0)
    assert np.all(r_obs < -2.0) and np.all(np.diff(r_obs) < 0)
    assert r_obs[0] == pytest.approx(-2.2, abs=0.3)  # paper: "-2 ... may actually be -2.2"


def test_rigid_servos_do_not_drift(paper_m):
    r_obs = go.observed_gearing(paper_m, np.linspace(0.1, 1.2, 5), -2.0)
    np.testing.assert_allclose(r_obs, -2.0, rtol=0, atol=1e-15)


def test_precompensation_restores_target(compliant):
    """Commands from commands_for_gearing give the target actual gearing -2 at every lambda; the LE is
    commanded less than it deflects (overbalanced surface)."""
    lam = np.linspace(0.1, 1.2, 8)
    bc, gc = go.commands_for_gearing(compliant, lam, np.radians(5.0), -2.0)
    resp = go.static_response(compliant, lam, bc, gc)
    np.testing.assert_allclose(resp.gamma / resp.beta, -2.0, rtol=1e-12)
    assert np.all(np.abs(gc) < np.abs(resp.gamma)) and np.all(bc > resp.beta)


def test_servo_torque_magnitude(compliant):
    """Hinge moments for -10/5 deg near the top of the range are a fraction of the 0.654 N m servo."""
    resp = go.static_response(compliant, 1.1, np.radians(5.0), np.radians(-10.0))
    assert 0.0 < abs(resp.le_hinge_moment) < 0.654 and 0.0 < abs(resp.te_hinge_moment) < 0.654
