"""NeuralFoil provider (optional extra): skipped cleanly when ``neuralfoil`` is not installed."""

from __future__ import annotations

import math

import pytest

pytest.importorskip("neuralfoil")

from gearing_opt.aero.neuralfoil_provider import neuralfoil_derivatives  # noqa: E402
from gearing_opt.aero.provider import derivatives  # noqa: E402
from gearing_opt.aero.thin_airfoil import thin_airfoil_derivatives  # noqa: E402


@pytest.fixture(scope="module")
def nf_set():
    return neuralfoil_derivatives("naca0012", 0.15, 0.20, reynolds=3.0e5)


def test_signs_match_theory_and_paper(nf_set):
    """Five derivatives carry the signs of thin-airfoil theory and of both Table 2 columns.

    In particular dC_m/dbeta < 0, the sign AeroSandbox's ``control_surfaces=`` gets wrong, and
    the LE-down convention makes C_l_gamma and C_m_gamma negative (physics.md)."""
    thin = thin_airfoil_derivatives(0.15, 0.20)
    for name in ("cl_alpha", "cl_beta", "cm_beta", "cl_gamma", "cm_gamma"):
        assert math.copysign(1, getattr(nf_set, name)) == math.copysign(1, getattr(thin, name)), name


def test_magnitudes_are_plausible(nf_set):
    """Viscous values within broad bands around inviscid theory: lift slope 0.8-1.15 x 2 pi, TE
    effectiveness 0.7-1.1 x thin-airfoil, and a symmetric section's C_m_alpha small (|.| < 0.1)."""
    thin = thin_airfoil_derivatives(0.15, 0.20)
    assert 0.8 < nf_set.cl_alpha / (2 * math.pi) < 1.15
    assert 0.7 < nf_set.cl_beta / thin.cl_beta < 1.1
    assert abs(nf_set.cm_alpha) < 0.1
    assert not nf_set.has_hinge and nf_set.source == "neuralfoil"


def test_provider_takes_hinge_moments_from_hinge_source():
    """go.derivatives(method='neuralfoil') gets its hinge coefficients from hinge_source."""
    d = derivatives(method="neuralfoil", hinge_source="thin-airfoil")
    assert d.has_hinge and d.hinge_source == "thin-airfoil" and d.source == "neuralfoil"
    assert d.ch_le_gamma == thin_airfoil_derivatives(0.15, 0.20).ch_le_gamma


@pytest.mark.parametrize("reynolds", [0.0, -1e5, float("nan")])
def test_bad_reynolds_is_error(reynolds):
    with pytest.raises(ValueError, match="reynolds must be a positive"):
        neuralfoil_derivatives(reynolds=reynolds)


def test_provider_default_trailing_edge_is_open_for_neuralfoil(nf_set):
    """go.derivatives(method='neuralfoil') with trailing_edge=None uses the open (published) TE,
    the same setting as neuralfoil_derivatives' default, so docs/aero.md's numbers hold for both."""
    d = derivatives(method="neuralfoil", hinge_source="none")
    for name in ("cl_alpha", "cl_beta", "cm_beta", "cl_gamma", "cm_gamma", "cm_alpha"):
        assert getattr(d, name) == pytest.approx(getattr(nf_set, name), rel=1e-9), name
