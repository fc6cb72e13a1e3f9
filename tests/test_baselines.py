"""Fixed-gearing baselines (baselines.csv) and the limit rows they share with the optimiser.

Guards against: a baseline that breaks a limit or stops short of one, a gearing that is not the
actual gamma/beta (pre-compensation lost), L_beta / L_eff that disagree with the paper's closed
forms, reversal lambdas that are not Eq. (7), and limit rows that are not the model's outputs.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gearing_opt import control_power, lambda_reversal, lift_effectiveness, static_response
from gearing_opt.model.closed_forms import lambda_divergence, gearing_reversal_free, gearing_rigid
from gearing_opt.model.equilibrium import SectionModel
from gearing_opt.model.response import linear_maps
from gearing_opt.optimise.section.baselines import CAP_NAME, baseline_frame, baseline_gearings
from gearing_opt.optimise.section.convex import solve_convex
from gearing_opt.optimise.limits import LIMIT_NAMES, check_limits, limit_rows
from gearing_opt.files.section import problem_from_dict

from .test_convex_reference import random_problem


def _problem(compliant: bool, **sched):
    d = {"section": {"chord": 0.3810, "span": 0.5945, "k_alpha": 7.445, "k_h": 2844.0, "e_over_c": -0.08595},
         "limits": {"te_deflection_deg": 10.0, "le_deflection_deg": 20.0, "alpha_deg": 8.0,
                    "le_incidence_deg": 12.0, "cl_max": 1.0, "torque": True},
         "schedule": {"lambda": [0.1, 1.3], "points": 7, "objective": "max-lift", **sched},
         "compare": {"gearing": [-2.0, "rigid", 0.0, 1.5]}}
    # the paper's servos' torque limits, stated (a file without them has none)
    d["actuators"] = {"te_torque_limit": 0.654, "le_torque_limit": 0.654}
    if compliant:
        d["actuators"].update({"te_stiffness": 1.5, "le_stiffness": 3.0})
    return problem_from_dict(d, file="<baselines>")


def test_gearings_named_and_deduplicated() -> None:
    p = _problem(False)
    names = [n for n, _ in baseline_gearings(p)]
    assert names == ["0", "reversal-free", "rigid", "-2", "1.5"]
    r = dict(baseline_gearings(p))
    assert r["reversal-free"] == pytest.approx(gearing_reversal_free(p.derivatives), rel=1e-15)
    assert r["rigid"] == pytest.approx(gearing_rigid(p.derivatives, p.section.e_over_c), rel=1e-15)


@pytest.mark.parametrize("compliant", [False, True])
def test_baseline_is_feasible_at_its_gearing_and_stops_at_a_limit(compliant: bool) -> None:
    """Each row: the actual gearing is r (1e-10), every limit holds (1e-7) and the named limit is
    reached (1e-9): 0.1 % more TE would break it. Grid-point limits only (``between_points = false``;
    the between-point cut is tested in test_fair_baselines)."""
    p = _problem(compliant, between_points=False)
    lam = p.lambdas()
    bl = baseline_frame(p, lam, np.ones(lam.shape, bool))
    assert list(bl.columns) == ["gearing", "r", "lambda", "beta_deg", "gamma_deg", "lift_N", "L_beta_N_per_deg",
                                "L_eff", "limiting_constraint", "stick", "control_power_N_per_deg"]
    for _, row in bl.iterrows():
        b, g = math.radians(row["beta_deg"]), math.radians(row["gamma_deg"])
        assert b * row["stick"] > 0 and row["lift_N"] >= 0  # the stick is reversed where that lifts more
        assert g == pytest.approx(row["r"] * b, rel=1e-10, abs=1e-14)
        from gearing_opt.model.response import commands_for_gearing

        bc, gc = commands_for_gearing(p, row["lambda"], b, row["r"])
        assert check_limits(p, static_response(p, np.atleast_1d(row["lambda"]), bc, gc)) == [[]]
        over = static_response(p, np.atleast_1d(row["lambda"]), 1.001 * bc, 1.001 * gc)
        names = row["limiting_constraint"].split(";")
        assert set(names) <= set(LIMIT_NAMES) | {CAP_NAME}
        assert any(n in check_limits(p, over)[0] for n in names if n != CAP_NAME) or CAP_NAME in names


def test_rigid_baseline_matches_closed_forms() -> None:
    """Rigid servos: L_beta = q S (C_l_beta + r C_l_gamma) L_eff (paper Eq. 15 and Fig. 3) and
    lift / beta = control_power (1e-9); L_eff = Eq. (15) (1e-9)."""
    p = _problem(False)
    lam = p.lambdas()
    bl = baseline_frame(p, lam, np.ones(lam.shape, bool))
    for name, r in baseline_gearings(p):
        rows = bl[bl["gearing"] == name]
        leff = lift_effectiveness(p.derivatives, p.section.e_over_c, lam, r)
        np.testing.assert_allclose(rows["L_eff"], leff, rtol=1e-9)
        np.testing.assert_allclose(rows["L_beta_N_per_deg"], control_power(p, lam, r) * math.pi / 180, rtol=1e-9)


def test_cap_at_schedule_te_deflection_and_summary_reversal() -> None:
    """te_deflection_deg in [schedule] caps the baseline TE; summary lambda_reversal is Eq. (7) where it is
    positive and inf where the lift never reverses at q > 0 (Eq. 7 infinite, negative, or the 0/0 of the
    rigid gearing at lambda_DIV)."""
    p = _problem(False, te_deflection_deg=2.0)
    res = solve_convex(p)
    assert (res.baselines["beta_deg"].abs() <= 2.0 + 1e-12).all()
    assert (res.baselines["limiting_constraint"].str.contains(CAP_NAME)).any()
    for name, r in baseline_gearings(p):
        expect = lambda_reversal(p.derivatives, r)
        got = res.summary["lambda_reversal"][name]
        lam_div = lambda_divergence(p.derivatives, p.section.e_over_c)
        if not math.isfinite(expect) or expect <= 0 or math.isclose(expect, lam_div, rel_tol=1e-9):
            assert got == math.inf
        else:
            assert got == pytest.approx(expect, rel=1e-12)


def test_excluded_points_are_marked_in_baselines() -> None:
    p = random_problem(np.random.default_rng(5), "max-lift", True, points=10)
    lam = p.lambdas()
    inc = np.arange(lam.size) < 6
    # the schedule's statuses: each excluded point keeps its own reason (issue 19), not one hard-coded label
    status = ["optimal"] * 6 + ["excluded-flutter"] * 2 + ["excluded-divergence"] * (lam.size - 8)
    bl = baseline_frame(p, lam, status)
    ex = bl[~np.tile(inc, len(baseline_gearings(p)))]
    assert (ex["limiting_constraint"].to_numpy() == np.tile(status[6:], len(baseline_gearings(p)))).all()
    assert ex["lift_N"].isna().all()


def test_limit_rows_are_the_models_outputs() -> None:
    """limit_rows' coefficients equal the model's outputs at unit commands (1e-12), one row per
    enforced limit, in LIMIT_NAMES order."""
    p = _problem(True)
    lam = p.lambdas()
    rows = limit_rows(p, linear_maps(SectionModel.from_problem(p), lam))
    assert [r.name for r in rows] == ["te_deflection", "le_deflection", "alpha", "le_incidence", "cl_max",
                                      "te_torque", "le_torque"]
    rb, rg = static_response(p, lam, 1.0, 0.0), static_response(p, lam, 0.0, 1.0)
    attr = {"te_deflection": "beta", "le_deflection": "gamma", "alpha": "alpha", "le_incidence": "le_incidence",
            "cl_max": "cl", "te_torque": "te_hinge_moment", "le_torque": "le_hinge_moment"}
    for r in rows:
        np.testing.assert_allclose(r.coef[:, 0], getattr(rb, attr[r.name]), rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(r.coef[:, 1], getattr(rg, attr[r.name]), rtol=1e-12, atol=1e-14)


def test_check_limits_names_violations() -> None:
    p = _problem(False)
    resp = static_response(p, np.array([0.5, 0.5]), np.radians([5.0, 11.0]), np.radians([0.0, 0.0]))
    out = check_limits(p, resp)
    assert out[0] == [] and "te_deflection" in out[1]
