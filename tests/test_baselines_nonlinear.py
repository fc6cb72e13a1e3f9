"""Baselines under nonlinear lift models (scan + bisection on the TE magnitude at fixed actual r).

Guards against: nonlinear problems compared with baselines of another (linear) model; a scan that
stops short of, or beyond, the largest feasible TE magnitude.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gearing_opt.model.equilibrium import SectionModel, residual
from gearing_opt.model.lift_factory import lift_model_for
from gearing_opt.optimise.section.baselines import baseline_frame, gearing_name
from gearing_opt.optimise.section.baselines_nonlinear import nonlinear_baseline, states_at_gearing

from .conftest import make_problem

LIMITS = {"te_deflection_deg": 10.0, "le_deflection_deg": 20.0, "alpha_deg": 6.0, "le_incidence_deg": 12.0}


@pytest.mark.parametrize("r", [0.0, -2.0, -6.0, 1.0])
@pytest.mark.parametrize("compliant", [False, True])
def test_scan_reproduces_closed_form_for_linear_lift(r, compliant):
    """For the linear model the scan-and-bisect baseline equals the closed-form one (outputs linear
    in b; baselines.csv's, through the system baselines) to 1e-8 deg, and names the same limiting constraint."""
    act = {"te_stiffness": 0.8, "le_stiffness": 1.5} if compliant else {}
    p = make_problem(limits=LIMITS, actuators=act, schedule={"between_points": False},  # pointwise, as the scan
                     compare={"gearing": [r]})
    lam = np.linspace(0.1, 1.2, 7)
    full = baseline_frame(p, lam, np.ones(lam.shape, bool))  # the linear baselines' public path
    closed = full[full["gearing"] == gearing_name(r)]
    scanned = nonlinear_baseline(p, lam, r)
    np.testing.assert_allclose(scanned["beta_deg"], closed["beta_deg"], atol=1e-8)
    np.testing.assert_allclose(scanned["lift_N"], closed["lift_N"], rtol=1e-7, atol=1e-10)
    for a, b in zip(scanned["limiting_constraint"], closed["limiting_constraint"]):
        assert set(a.split(";")) <= set(b.split(";")), (a, b)


def test_saturating_baseline_is_the_largest_feasible_magnitude():
    """Saturating lift: the returned b satisfies every limit, b (1 + 1e-6) violates one, the pitch
    equation holds, and |C_L| stays below cl_saturation."""
    p = make_problem(limits=LIMITS, aero={"lift_model": "saturating", "cl_saturation": 0.6},
                     schedule={"solver": "nonlinear"})
    lam = np.array([0.2, 0.6, 1.0])
    out = nonlinear_baseline(p, lam, -2.0)
    m = SectionModel.from_problem(p, lift_model=lift_model_for(p))
    for i, lm in enumerate(lam):
        b = math.radians(out["beta_deg"][i])
        resp, bad = states_at_gearing(p, m, np.array([lm]), np.array([b]), -2.0)
        assert not bad[0]
        _, bad_beyond = states_at_gearing(p, m, np.array([lm]), np.array([b * (1 + 1e-6)]), -2.0)
        if not math.isclose(b, math.radians(10.0)):
            assert bad_beyond[0], "the scan stopped short of the largest feasible TE magnitude"
        x = (resp.alpha[0], resp.beta[0], resp.gamma[0])
        for res in residual(m, float(lm), x, (resp.beta_cmd[0], resp.gamma_cmd[0]), np):
            assert abs(res) < 1e-12
        assert abs(resp.cl[0]) < 0.6  # saturated: |C_L| < cl_saturation
        assert out["lift_N"][i] == pytest.approx(resp.lift[0], rel=1e-12)
