"""Thin-airfoil hinge slope between any two surfaces (``gearing_opt.aero.thin_airfoil.hinge_slope``).

Checked against (i) the te/le closed forms of ``thin_airfoil_derivatives`` (the same theory: 1e-10), and
(ii) an independent lumped-vortex solution written here (vortex at each panel's quarter point, flow tangency
at its three-quarter point, panels split at both hinges), at 800 panels to 1e-2 and, extrapolated from 400 and
800 panels (the method converges at first order), to 1.5e-3: opposite edges, self terms, and two surfaces on
one edge, a tab inside a flap's chord and the flap around the tab included.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import gearing_opt as go
from gearing_opt.aero.thin_airfoil import hinge_slope, thin_airfoil_derivatives

from pathlib import Path

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"


def _hinge_x(edge: str, cf: float) -> float:
    return 1.0 - cf if edge == "trailing" else cf


def lumped_vortex_hinge_slope(a: tuple[str, float], b: tuple[str, float], per_chord: int) -> float:
    """C_h of surface a per radian of surface b (on q c_a^2, positive aiding a's positive deflection),
    from ``per_chord`` equal panels per chord (the hinges fall on panel edges)."""
    xa, xb = _hinge_x(*a), _hinge_x(*b)
    knots = sorted({0.0, 1.0, xa, xb})
    edges = np.unique(np.concatenate([np.linspace(lo, hi, max(4, round(per_chord * (hi - lo))) + 1)
                                      for lo, hi in zip(knots[:-1], knots[1:])]))
    dx = np.diff(edges)
    xv, xc = edges[:-1] + 0.25 * dx, edges[:-1] + 0.75 * dx
    # a clockwise vortex G at xv induces the upwash -G / (2 pi (xc - xv)); tangency: upwash = dz/dx (alpha = 0)
    slope = np.where(xc > xb, -1.0, 0.0) if b[0] == "trailing" else np.where(xc < xb, 1.0, 0.0)
    gamma = np.linalg.solve(-1.0 / (2.0 * np.pi * (xc[:, None] - xv[None, :])), slope)
    load = 2.0 * gamma  # dCp dx of each panel, acting at its vortex
    arm = xv - xa if a[0] == "trailing" else xa - xv
    on_a = arm > 0
    return float(-np.sum(load[on_a] * arm[on_a]) / a[1] ** 2)


PAIRS = [(0.15, 0.20), (0.05, 0.30), (0.25, 0.10), (0.40, 0.45), (0.01, 0.49)]


@pytest.mark.parametrize("e_l,e_t", PAIRS)
def test_equals_the_te_le_closed_forms(e_l: float, e_t: float) -> None:
    d = thin_airfoil_derivatives(e_l, e_t)
    for got, want in ((hinge_slope("trailing", e_t, "trailing", e_t), d.ch_te_beta),
                      (hinge_slope("trailing", e_t, "leading", e_l), d.ch_te_gamma),
                      (hinge_slope("leading", e_l, "trailing", e_t), d.ch_le_beta),
                      (hinge_slope("leading", e_l, "leading", e_l), d.ch_le_gamma)):
        assert got == pytest.approx(want, rel=1e-10, abs=1e-12)


CASES = [
    (("trailing", 0.20), ("trailing", 0.20)),  # self terms
    (("leading", 0.15), ("leading", 0.15)),
    (("trailing", 0.20), ("leading", 0.15)),  # opposite edges
    (("leading", 0.15), ("trailing", 0.20)),
    (("trailing", 0.20), ("trailing", 0.08)),  # flap due to a tab inside its chord (nested)
    (("trailing", 0.08), ("trailing", 0.20)),  # the tab due to the flap around it
    (("trailing", 0.30), ("trailing", 0.15)),
    (("leading", 0.25), ("leading", 0.10)),  # nested leading-edge surfaces
    (("leading", 0.10), ("leading", 0.25)),
    (("leading", 0.10), ("trailing", 0.05)),
]


@pytest.mark.parametrize("a,b", CASES)
def test_agrees_with_a_lumped_vortex_solution(a: tuple[str, float], b: tuple[str, float]) -> None:
    exact = hinge_slope(a[0], a[1], b[0], b[1])
    coarse, fine = (lumped_vortex_hinge_slope(a, b, n) for n in (400, 800))
    assert fine == pytest.approx(exact, rel=1e-2)
    assert 2.0 * fine - coarse == pytest.approx(exact, rel=1.5e-3)  # Richardson, first order


def test_bad_arguments_are_named() -> None:
    with pytest.raises(ValueError, match="a_edge must be one of trailing, leading, got 'te'"):
        hinge_slope("te", 0.2, "trailing", 0.1)
    with pytest.raises(ValueError, match=r"b_cf must be in \[0.01, 1\), got 1.0"):
        hinge_slope("trailing", 0.2, "trailing", 1.0)


def test_three_surfaces_te_and_tab_have_hinge_moments() -> None:
    p = go.load(PROBLEMS / "three-surfaces.toml")
    s = {x.name: x for x in p.surfaces}
    assert all(x.has_hinge for x in p.surfaces)
    assert s["te"].ch_cross["tab"] == hinge_slope("trailing", 0.20, "trailing", 0.08)
    assert s["tab"].ch_cross["te"] == hinge_slope("trailing", 0.08, "trailing", 0.20)
    assert s["tab"].ch_self == pytest.approx(thin_airfoil_derivatives(0.15, 0.08).ch_te_beta, rel=1e-12)
    res = go.solve(p)
    solved = res.schedule["status"] == "optimal"
    for n in ("te", "tab"):
        assert np.isfinite(res.schedule.loc[solved, f"{n}_hinge_moment_Nm"]).all()
    assert math.isfinite(s["te"].ch_cross["le"])
